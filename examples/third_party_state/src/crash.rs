//! `Crash`: a state that panics in `run` (key `message`), with which tact's tests check
//! that a panic inside a plugin is reported as an error naming the state and the plugin.

use schemars::JsonSchema;
use serde::Deserialize;
use tact_framework::controller::Controller;
use tact_framework::fsm::{State, StateConfig, StateError, StateSpec};
use tact_framework::plugin::StateType;

/// The keys of `Crash`.
#[derive(Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct CrashConfig {
    /// What the panic says.
    #[serde(default = "deliberate")]
    pub message: String,
}

fn deliberate() -> String {
    "deliberate crash".into()
}

/// Panics in `run`.
pub struct Crash(StateConfig);

impl StateType for Crash {
    const TYPE_NAME: &'static str = "Crash";
    type Config = CrashConfig;
    fn from_spec(spec: &StateSpec<Controller>) -> Result<Self, StateError> {
        Ok(Self(StateConfig::new(&spec.name)))
    }
}

impl State<Controller> for Crash {
    fn name(&self) -> &str {
        self.0.state()
    }
    fn configure(&mut self, config: &toml::Table) -> Result<(), StateError> {
        self.0.merge(config);
        self.0.parse::<CrashConfig>().map(drop)
    }
    fn start(&mut self, _: &mut Controller) -> Result<(), StateError> {
        Ok(())
    }
    fn run(&mut self, _: &mut Controller) -> Result<Option<String>, StateError> {
        panic!("{}", self.0.parse::<CrashConfig>()?.message)
    }
    fn teardown(&mut self, _: &mut Controller) {}
}
