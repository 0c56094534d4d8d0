//! State configuration: the merge rule, and typed reads that name the state and key.
//!
//! A state reads its merged table with [`StateConfig::parse`] (through
//! [`crate::config::typed`]): the keys it accepts are the fields of its config struct.

use toml::{Table, Value};

use super::StateError;

/// Deep-merges `src` into `dst`: tables merge recursively, every other value (arrays
/// included) replaces the destination's, and on a type mismatch the source wins.
///
/// This is mc_rtc's `Configuration::load` rule, used for base-state inheritance, for
/// repeated `configure` calls and for an FSM's `configs` section alike.
pub fn merge_config(dst: &mut Table, src: &Table) {
    for (key, value) in src {
        match (dst.get_mut(key), value) {
            (Some(Value::Table(d)), Value::Table(s)) => merge_config(d, s),
            _ => {
                dst.insert(key.clone(), value.clone());
            }
        }
    }
}

/// A state's accumulated configuration, with reads whose errors name the state and key.
#[derive(Debug, Clone, Default)]
pub struct StateConfig {
    state: String,
    table: Table,
}

impl StateConfig {
    /// An empty configuration of state `state`.
    pub fn new(state: impl Into<String>) -> Self {
        Self {
            state: state.into(),
            table: Table::new(),
        }
    }

    /// The state's name, used in error messages.
    pub fn state(&self) -> &str {
        &self.state
    }

    /// Merges `config` in (see [`merge_config`]).
    pub fn merge(&mut self, config: &Table) {
        merge_config(&mut self.table, config);
    }

    /// The merged table.
    pub fn table(&self) -> &Table {
        &self.table
    }

    /// The merged table read as `T` (see [`crate::config::typed::read`]): errors name
    /// this state and the key path.
    pub fn parse<T: serde::de::DeserializeOwned + schemars::JsonSchema>(
        &self,
    ) -> Result<T, StateError> {
        crate::config::typed::read(&format!("state '{}'", self.state), &self.table)
            .map_err(|e| self.error(&e.key, e.message))
    }

    /// The raw value of `key`.
    pub fn get(&self, key: &str) -> Option<&Value> {
        self.table.get(key)
    }

    /// A configuration error on `key` of this state.
    pub fn error(&self, key: &str, message: impl Into<String>) -> StateError {
        StateError::config(&self.state, key, message)
    }

    /// A failure of this state, described by `message` (any error or text).
    pub fn failed(&self, message: impl std::fmt::Display) -> StateError {
        StateError::failed(&self.state, message.to_string())
    }
}
