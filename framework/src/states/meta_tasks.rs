//! `MetaTasks`: adds the tasks listed in its config and finishes when they complete.

use std::collections::BTreeMap;

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};
use toml::Table;

use crate::controller::Controller;
use crate::fsm::{State, StateConfig, StateError, StateSpec};
use crate::plugin::StateType;
use crate::tasks::task_from_config;

/// The keys of a `MetaTasks` state.
#[derive(Debug, Clone, Default, Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct MetaTasksConfig {
    /// The tasks to add, by name: each a task table (`type`, the type's keys and an
    /// optional `completion`), read by the task's type when the state starts.
    #[serde(default)]
    #[schemars(with = "BTreeMap<String, serde_json::Map<String, serde_json::Value>>")]
    pub tasks: BTreeMap<String, Table>,
}

/// Adds tasks declared in its config (`[states.X.tasks.<name>]` tables, each with a `type`
/// and an optional `completion`), outputs `"OK"` when every task that has a completion
/// criterion meets it, and removes the tasks on teardown.
#[derive(Debug)]
pub struct MetaTasks {
    config: StateConfig,
    added: Vec<String>,
}

impl MetaTasks {
    /// A MetaTasks state named `name`.
    pub fn new(name: &str) -> Self {
        Self {
            config: StateConfig::new(name),
            added: Vec::new(),
        }
    }
}

impl StateType for MetaTasks {
    const TYPE_NAME: &'static str = "MetaTasks";
    type Config = MetaTasksConfig;
    fn from_spec(spec: &StateSpec<Controller>) -> Result<Self, StateError> {
        Ok(Self::new(&spec.name))
    }
}

impl State<Controller> for MetaTasks {
    crate::state_common!();

    fn start(&mut self, ctl: &mut Controller) -> Result<(), StateError> {
        let MetaTasksConfig { tasks } = self.config.parse()?;
        for (task_name, table) in tasks {
            let (task, completion) = task_from_config(&task_name, &table).map_err(|e| {
                self.config
                    .error(&format!("tasks.{task_name}.{}", e.key), e.message)
            })?;
            ctl.add_task(task, completion)
                .map_err(|e| self.config.failed(e))?;
            self.added.push(task_name);
        }
        Ok(())
    }

    fn run(&mut self, ctl: &mut Controller) -> Result<Option<String>, StateError> {
        let now = ctl.time;
        let done = self.added.iter().all(|t| match ctl.task_entry(t) {
            Ok(e) => e.completion.is_none() || e.is_complete(now),
            Err(_) => true,
        });
        Ok(done.then(|| "OK".to_string()))
    }

    fn teardown(&mut self, ctl: &mut Controller) {
        for t in self.added.drain(..) {
            let _ = ctl.remove_task(&t);
        }
    }
}
