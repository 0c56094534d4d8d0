//! `Pause`: waits for a duration.

use schemars::JsonSchema;
use serde::Deserialize;
use toml::Table;

use crate::config::typed::{bounds, Num};
use crate::fsm::{FsmContext, State, StateConfig, StateError};

/// The keys of a `Pause` state.
#[derive(Debug, Clone, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct PauseConfig {
    /// How long to wait (may come from a later `configure`, required by `start`).
    #[serde(default)]
    pub duration: Option<Num<bounds::Duration>>,
}

/// Waits `duration` seconds (config key `duration`, in [0, 1e6]), then outputs `"OK"`.
///
/// It runs [`pause_steps`]`(duration, dt)` times: the first run that reaches or passes the
/// duration finishes it.
#[derive(Debug, Clone)]
pub struct Pause {
    name: String,
    config: StateConfig,
    remaining: u64,
}

/// The number of run steps a pause of `duration` lasts at period `dt`: `ceil(duration/dt)`,
/// at least 1.
///
/// A ratio within 1e-9 (relative) of an integer counts as that integer: 0.036 / 0.012 is
/// 3.0000000000000004 in floating point, and a plain `ceil` would add a spurious step.
pub fn pause_steps(duration: f64, dt: f64) -> u64 {
    let ratio = duration / dt;
    let nearest = ratio.round();
    let steps = if (ratio - nearest).abs() <= 1e-9 * nearest.max(1.0) {
        nearest
    } else {
        ratio.ceil()
    };
    (steps as u64).max(1)
}

impl Pause {
    /// A pause named `name`; its duration comes from `configure`.
    pub fn new(name: &str) -> Self {
        Self {
            name: name.to_string(),
            config: StateConfig::new(name),
            remaining: 0,
        }
    }

    fn duration(&self) -> Result<f64, StateError> {
        let c: PauseConfig = self.config.parse()?;
        c.duration.map(Num::get).ok_or_else(|| {
            let range = <bounds::Duration as crate::config::typed::Bound>::RANGE;
            self.config
                .error("duration", format!("missing ({range} is required)"))
        })
    }
}

impl<C: FsmContext> State<C> for Pause {
    fn name(&self) -> &str {
        &self.name
    }

    fn configure(&mut self, config: &Table) -> Result<(), StateError> {
        self.config.merge(config);
        // `duration` may arrive in a later configure call: only `start` requires it.
        self.config.parse::<PauseConfig>().map(|_| ())
    }

    fn start(&mut self, ctx: &mut C) -> Result<(), StateError> {
        let duration = self.duration()?;
        let dt = ctx.dt();
        if !(dt.is_finite() && dt > 0.0) {
            return Err(StateError::failed(
                &self.name,
                format!("the control period must be > 0, got {dt}"),
            ));
        }
        self.remaining = pause_steps(duration, dt);
        Ok(())
    }

    fn run(&mut self, _ctx: &mut C) -> Result<Option<String>, StateError> {
        self.remaining = self.remaining.saturating_sub(1);
        Ok((self.remaining == 0).then(|| "OK".to_string()))
    }
}
