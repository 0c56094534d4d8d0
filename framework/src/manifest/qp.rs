//! The `[[constraints]]` and `[[tasks]]` sections, and the dry update that checks them
//! against the robots.

use toml::Value;

use super::{without_name, Manifest, ManifestError};
use crate::controller::Controller;
use crate::tasks::{constraint_from_config, task_from_config};

impl Manifest {
    /// Adds every constraint, then every task, to `controller`.
    pub(super) fn add_qp_entries(&self, controller: &mut Controller) -> Result<(), ManifestError> {
        for (path, t) in self.array_of_tables("constraints")? {
            let name = self.name_of(&path, t)?;
            let k = constraint_from_config(&name, &without_name(t))
                .map_err(|e| self.config_error(&path, e))?;
            controller
                .add_constraint(k)
                .map_err(|e| self.error(&format!("{path}.name"), e.to_string()))?;
        }
        for (path, t) in self.array_of_tables("tasks")? {
            let name = self.name_of(&path, t)?;
            let (task, completion) = task_from_config(&name, &without_name(t))
                .map_err(|e| self.config_error(&path, e))?;
            controller
                .add_task(task, completion)
                .map_err(|e| self.error(&format!("{path}.name"), e.to_string()))?;
        }
        Ok(())
    }

    /// Updates the tasks and constraints once without solving, so that the names only they
    /// can check (robots, frames, joints) are checked before anything runs.
    pub(super) fn dry_check(&self, controller: &mut Controller) -> Result<(), ManifestError> {
        // A geometry library can panic on absurd but finite input (a shape at 1e300 m):
        // that is a manifest error, not a crash of `check` or `run`.
        let checked = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| controller.check()))
            .map_err(|p| {
                self.error(
                    "constraints",
                    format!(
                        "checking the tasks and constraints against the robots panicked ({}): \
                         look for absurd positions, sizes or gains",
                        crate::plugin::panic_message(p.as_ref())
                    ),
                )
            })?;
        if let Err(e) = checked {
            let key = match &e {
                crate::controller::StepError::Update(u) => {
                    let section = if u.kind == "task" {
                        "tasks"
                    } else {
                        "constraints"
                    };
                    self.array_of_tables(section)?
                        .iter()
                        .find(|(_, t)| {
                            t.get("name").and_then(Value::as_str) == Some(u.name.as_str())
                        })
                        .map(|(p, _)| p.clone())
                        .unwrap_or_default()
                }
                _ => String::new(),
            };
            return Err(self.entry_error(&key, e.to_string()));
        }
        Ok(())
    }
}
