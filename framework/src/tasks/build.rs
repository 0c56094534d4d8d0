//! Building tasks and constraints from TOML tables by registered type name.

use crate::config::{unknown_tail, Config, ConfigError};
use crate::plugin::{constraint_factory, constraint_types, task_factory, task_types};
use crate::qp::completion::Completion;
use crate::qp::constraint::Constraint;
use crate::qp::task::Task;
use toml::Table;

fn unknown(c: &Config, kind: &str, name: &str, known: Vec<&str>) -> ConfigError {
    c.error(
        "type",
        format!("unknown {kind} type `{name}`{}", unknown_tail(name, &known)),
    )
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
    let c = Config::new(format!("task '{name}'"), table);
    let type_name = c.str("type")?;
    let reg =
        task_factory(type_name).ok_or_else(|| unknown(&c, "task", type_name, task_types()))?;
    let completion = match table.get("completion") {
        None => None,
        Some(v) => Some(Completion::from_toml(v).map_err(|(k, m)| {
            let key = if k.is_empty() {
                "completion".to_string()
            } else {
                format!("completion.{k}")
            };
            c.error(&key, m)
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
    let c = Config::new(format!("constraint '{name}'"), table);
    let type_name = c.str("type")?;
    let reg = constraint_factory(type_name)
        .ok_or_else(|| unknown(&c, "constraint", type_name, constraint_types()))?;
    (reg.make)(name, &own_keys(table, &["type"]))
}
