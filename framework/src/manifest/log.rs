//! The `[log]` section: datastore entries logged as extra columns.

use std::collections::HashSet;

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};
use toml::Value;

use super::{Manifest, ManifestError};
use crate::config::typed;
use crate::controller::Controller;

/// The `[log]` section as written.
#[derive(Debug, Clone, Default, Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct LogConfig {
    /// Keys of `f64`/`bool` datastore entries, each logged as a column named by the key.
    #[serde(default)]
    pub datastore: Vec<String>,
    /// Every `f64`/`bool` entry whose key starts with one of these, as present at the
    /// first logged step, is logged too.
    #[serde(default)]
    pub datastore_prefixes: Vec<String>,
}

/// The `[log]` section: datastore entries to log as numeric columns.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct LogSpec {
    /// Keys of `f64` or `bool` entries, each logged as a column named by the key.
    pub datastore: Vec<String>,
    /// Prefixes: every `f64`/`bool` entry whose key starts with one, as present at the
    /// first logged step, is logged too (sorted by key).
    pub datastore_prefixes: Vec<String>,
}

impl Manifest {
    /// Reads and checks the `[log]` section (empty when absent).
    pub fn log_spec(&self) -> Result<LogSpec, ManifestError> {
        let t = match self.table.get("log") {
            None => return Ok(LogSpec::default()),
            Some(Value::Table(t)) => t,
            Some(other) => {
                return Err(self.error(
                    "log",
                    format!("expected a table ([log]), found {}", other.type_str()),
                ))
            }
        };
        let c: LogConfig =
            typed::from_table("[log]", t).map_err(|e| self.config_error("log", e))?;
        let check = |key: &str, items: &[String]| -> Result<(), ManifestError> {
            // A set: the check stays linear for generated lists of many keys.
            let mut seen: HashSet<&str> = HashSet::with_capacity(items.len());
            for (i, item) in items.iter().enumerate() {
                let at = format!("log.{key}[{i}]");
                if !seen.insert(item.as_str()) {
                    return Err(self.error(&at, format!("\"{item}\" is listed twice")));
                }
                if key == "datastore" {
                    // The key becomes a column name: the log's naming rules apply.
                    if let Err(e) = crate::log::LogSchema::new().number(item, "") {
                        return Err(self.error(&at, format!("not a valid log column: {e}")));
                    }
                } else if item.is_empty()
                    || item.contains('*')
                    || item.chars().any(char::is_control)
                {
                    return Err(self.error(
                        &at,
                        "a prefix must be non-empty, without `*` or control characters",
                    ));
                }
            }
            Ok(())
        };
        check("datastore", &c.datastore)?;
        check("datastore_prefixes", &c.datastore_prefixes)?;
        Ok(LogSpec {
            datastore: c.datastore,
            datastore_prefixes: c.datastore_prefixes,
        })
    }

    /// Refuses a `datastore` key that names a column the run log has anyway (a joint
    /// angle, a task error, `fsm.state`…): the run would fail when it creates the log.
    pub(super) fn check_log_columns(
        &self,
        spec: &LogSpec,
        controller: &Controller,
    ) -> Result<(), ManifestError> {
        let builtin = crate::runner::builtin_log_columns(controller, &self.declared_tasks());
        for (i, key) in spec.datastore.iter().enumerate() {
            if builtin.contains(key) {
                return Err(self.error(
                    &format!("log.datastore[{i}]"),
                    format!("\"{key}\" is already a column of the run log"),
                ));
            }
        }
        Ok(())
    }

    /// The tasks the FSM's states may add (`[states.X.tasks]`), which the run log has
    /// columns for from the start.
    pub fn declared_tasks(&self) -> Vec<String> {
        let mut out = Vec::new();
        if let Some(Value::Table(states)) = self.table.get("states") {
            for (_, s) in states {
                if let Some(Value::Table(tasks)) = s.get("tasks") {
                    out.extend(tasks.keys().cloned());
                }
            }
        }
        out
    }
}
