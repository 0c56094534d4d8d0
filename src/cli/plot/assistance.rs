//! The `assistance-*` figures (thesis Fig. 5.5–5.10 as far as a run log of
//! examples/assistance/scaption.toml holds them), over the run's time axis with the FSM
//! states shaded (Unassisted, Trial1, Trial2):
//!
//! * `assistance-positions`: the person's elevation `R.q.J` (deg), R and J the
//!   `human_torque` observer's `robot` and `joint`;
//! * `assistance-torques`: the task torque `assist.tau_task`, the observation
//!   `assist.tau_obs` (the initial guess at each trial's onset), the prediction
//!   `assist.tau_pred`, the fused estimate `assist.tau_hat` and the target assistive torque
//!   `assist.tau_a` (N·m);
//! * `assistance-force`: the contact force that produces τ_a*, `assist.force_n` (N), over
//!   the confidence weight `assist.w`.

use super::{Context, Panel};
use anyhow::Result;
use toml::Value;

/// The presets of this module.
pub(super) const NAMES: [&str; 3] = [
    "assistance-positions",
    "assistance-torques",
    "assistance-force",
];

const PRODUCER: &str = "the human_torque observer publishes it during AssistTrial states";

impl Context<'_> {
    /// The observer's (robot, joint), from the manifest; ("human", "RArm_2") by default.
    fn assisted_joint(&self) -> (String, String) {
        let observer = self
            .array("observers")
            .iter()
            .filter_map(Value::as_table)
            .find(|o| o.get("type").and_then(Value::as_str) == Some("human_torque"));
        let get = |k: &str, d: &str| {
            observer
                .and_then(|o| o.get(k))
                .and_then(Value::as_str)
                .unwrap_or(d)
                .to_string()
        };
        let robot = self
            .args
            .robot
            .clone()
            .unwrap_or_else(|| get("robot", "human"));
        let joint = match self.args.joints.as_slice() {
            [j] => j.clone(),
            _ => get("joint", "RArm_2"),
        };
        (robot, joint)
    }

    fn assist_column(&self, key: &str) -> Result<&[f64]> {
        self.column(key, &Self::datastore_hint(key, PRODUCER))
    }

    /// Builds the `assistance-*` figure `name`.
    pub(super) fn assistance(&self, name: &str) -> Result<Vec<Panel>> {
        match name {
            "assistance-positions" => {
                let (robot, joint) = self.assisted_joint();
                let column = format!("{robot}.q.{joint}");
                let q = self.column(
                    &column,
                    &format!("the log has no joint '{joint}' of robot '{robot}'"),
                )?;
                let mut p = self.panel("elevation (deg)");
                p.line(&format!("{robot} {joint}"), &column, q, true);
                p.fsm_states();
                Ok(vec![p.finish()?])
            }
            "assistance-torques" => {
                let mut p = self.panel("torque (N·m)");
                for (label, key) in [
                    ("τ_task (network)", "assist.tau_task"),
                    ("τ_h obs", "assist.tau_obs"),
                    ("τ_h pred", "assist.tau_pred"),
                    ("τ̂_h fused", "assist.tau_hat"),
                    ("τ_a* target", "assist.tau_a"),
                ] {
                    p.line(label, key, self.assist_column(key)?, false);
                }
                p.fsm_states();
                Ok(vec![p.finish()?])
            }
            _ => {
                let mut force = self.panel("contact force (N)");
                force.line(
                    "force for τ_a*",
                    "assist.force_n",
                    self.assist_column("assist.force_n")?,
                    false,
                );
                force.fsm_states();
                let mut w = self.panel("confidence weight w");
                w.line("w", "assist.w", self.assist_column("assist.w")?, false);
                w.fsm_states();
                Ok(vec![force.finish()?, w.finish()?])
            }
        }
    }
}
