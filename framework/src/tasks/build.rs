//! Building tasks and constraints from TOML tables by registered type name.

use crate::config::{unknown_tail, ConfigError};
use crate::plugin::{constraint_factory, constraint_types, task_factory, task_types};
use crate::qp::completion::Completion;
use crate::qp::constraint::Constraint;
use crate::qp::task::Task;
use toml::Table;

fn unknown(owner: &str, kind: &str, name: &str, known: Vec<&str>) -> ConfigError {
    error(
        owner,
        "type",
        format!("unknown {kind} type `{name}`{}", unknown_tail(name, &known)),
    )
}

fn error(owner: &str, key: &str, message: String) -> ConfigError {
    ConfigError {
        owner: owner.to_string(),
        key: key.to_string(),
        message,
    }
}

/// The `type` key every task and constraint table names its type with.
fn type_name<'a>(owner: &str, table: &'a Table) -> Result<&'a str, ConfigError> {
    match table.get("type") {
        Some(toml::Value::String(s)) => Ok(s),
        Some(v) => Err(error(
            owner,
            "type",
            format!("expected a string, found {}", v.type_str()),
        )),
        None => Err(error(owner, "type", "missing (expected a string)".into())),
    }
}

/// `table` without the keys the manifest reads itself: the factory sees only its own.
fn own_keys(table: &Table, manifest_keys: &[&str]) -> Table {
    let mut t = table.clone();
    for k in manifest_keys {
        t.remove(*k);
    }
    t
}

/// A task from `{ type = "...", ..., completion = {...} }`, and its completion criterion.
///
/// The task's factory gets the table without `type` and `completion`.
pub fn task_from_config(
    name: &str,
    table: &Table,
) -> Result<(Box<dyn Task>, Option<Completion>), ConfigError> {
    let owner = format!("task '{name}'");
    let type_name = type_name(&owner, table)?;
    let reg =
        task_factory(type_name).ok_or_else(|| unknown(&owner, "task", type_name, task_types()))?;
    let completion = match table.get("completion") {
        None => None,
        Some(v) => Some(Completion::from_toml(v).map_err(|(k, m)| {
            let key = if k.is_empty() {
                "completion".to_string()
            } else {
                format!("completion.{k}")
            };
            error(&owner, &key, m)
        })?),
    };
    let task = (reg.make)(name, &own_keys(table, &["type", "completion"]))?;
    Ok((task, completion))
}

/// A constraint from `{ type = "...", ... }`; its factory gets the table without `type`.
pub fn constraint_from_config(
    name: &str,
    table: &Table,
) -> Result<Box<dyn Constraint>, ConfigError> {
    let owner = format!("constraint '{name}'");
    let type_name = type_name(&owner, table)?;
    let reg = constraint_factory(type_name)
        .ok_or_else(|| unknown(&owner, "constraint", type_name, constraint_types()))?;
    (reg.make)(name, &own_keys(table, &["type"]))
}
