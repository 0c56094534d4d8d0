//! `Pause`: waits for a duration.

use toml::Table;

use crate::config::ranges;
use crate::fsm::{FsmContext, State, StateConfig, StateError};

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
        self.config.required_f64_in("duration", ranges::DURATION)
    }
}

impl<C: FsmContext> State<C> for Pause {
    fn name(&self) -> &str {
        &self.name
    }

    fn configure(&mut self, config: &Table) -> Result<(), StateError> {
        self.config.merge(config);
        self.config.check_keys(&["duration"])?;
        // `duration` may arrive in a later configure call; check it only if present.
        if self.config.get("duration").is_some() {
            self.duration()?;
        }
        Ok(())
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

    fn teardown(&mut self, _ctx: &mut C) {}
}
