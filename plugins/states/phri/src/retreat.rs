//! `MoveAway` and `ThankYou`: the end of the assistance (thesis Fig. 4.1: "thank the person,
//! move away").
//!
//! `MoveAway` moves the mobile base through a sequence of targets, each given relative to
//! the base pose at the moment it begins (mc_rtc's `MoveMobileBase`: back off 0.2 m, then
//! turn), by retargeting the manifest's base task (a `transform` task on the base frame).
//! The base's speed and acceleration are bounded by the `bounded_base_acceleration`
//! constraint (the manifest's, or one added with `base_limits`).
//!
//! # `MoveAway` config
//! | key | default | meaning |
//! |---|---|---|
//! | `robot` | first robot | |
//! | `base_task` | `"<robot>_base"` | the base task to retarget |
//! | `base_frame` | `"base_link"` | the frame that task drives |
//! | `targets` | `[{ translation = [-0.3, 0.0] }]` | each `{ translation = [x, y] (m), yaw (rad) }` in the base frame when it begins |
//! | `threshold` | `0.05` | a target is reached when ‖(x, y, yaw)‖ of the error ≤ this |
//! | `base_limits` | thesis' values | used if the manifest has none |
//! | `timeout` | none | give up with `"Timeout"` after this long (s) |
//!
//! Output `"OK"` after the last target. Publishes `retreat.error_norm` (f64) every step.
//!
//! # `ThankYou` config
//! `robot`, `text` (`"Thank you!"`), `image` (optional, shown on the tablet), `duration`
//! (`2.0` s); output `"OK"` after `duration`.

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};
use tact_framework::config::typed::{bounds, Num};
use tact_framework::config::Range;
use tact_framework::controller::Controller;
use tact_framework::fsm::{State, StateConfig, StateError};
use tact_framework::spatial::Transform;
use tact_pepper_tasks::{BaseLimits, BaseLimitsConfig};
use toml::Table;

use crate::navigation::{PlanarThreshold, Yaw};
use crate::support::{
    angle_diff, default_config, ensure_base_limits, frame_index, frame_pose, parse_config, planar,
    robot_or_first, say, set_base_target, show, yaw_of,
};

tact_framework::bound!(
    /// A relative base translation (m): 100 m either way is beyond any room.
    pub StepLength = Range::closed(-100.0, 100.0, "m")
);

/// `MoveAway`'s table.
#[derive(Debug, Clone, Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct MoveAwayConfig {
    /// The mobile robot (default: the controller's first robot).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub robot: Option<String>,
    /// The base task to retarget (a `transform` task; default `<robot>_base`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub base_task: Option<String>,
    /// The frame that task drives.
    #[serde(default = "default_base_frame")]
    pub base_frame: String,
    /// The targets, each relative to the base pose when it begins (at least one).
    #[serde(default = "default_targets")]
    pub targets: Vec<RelativeTargetConfig>,
    /// A target is reached when ‖(x, y, yaw)‖ of the error is ≤ this (m, rad).
    #[serde(default = "default_threshold")]
    pub threshold: Num<PlanarThreshold>,
    /// Base limits if the manifest has no `bounded_base_acceleration` on the robot.
    #[serde(default)]
    pub base_limits: BaseLimitsConfig,
    /// Give up with `"Timeout"` after this long (s).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub timeout: Option<Num<bounds::Period>>,
}

/// One `MoveAway` target, in the base frame at the moment it begins.
#[derive(Debug, Clone, Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RelativeTargetConfig {
    /// Translation `[x, y]` (m).
    #[serde(default = "zero_step")]
    pub translation: [Num<StepLength>; 2],
    /// Heading change (rad).
    #[serde(default = "zero_yaw")]
    pub yaw: Num<Yaw>,
}

fn default_base_frame() -> String {
    "base_link".into()
}
fn default_targets() -> Vec<RelativeTargetConfig> {
    // mc_rtc's `MoveMobileBase` default: back off 0.3 m.
    vec![RelativeTargetConfig {
        translation: [Num::constant(-0.3), Num::constant(0.0)],
        yaw: Num::constant(0.0),
    }]
}
fn default_threshold() -> Num<PlanarThreshold> {
    Num::constant(0.05)
}
fn zero_step() -> [Num<StepLength>; 2] {
    [Num::constant(0.0); 2]
}
fn zero_yaw() -> Num<Yaw> {
    Num::constant(0.0)
}

/// `ThankYou`'s table.
#[derive(Debug, Clone, Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ThankYouConfig {
    /// The robot that speaks (default: the controller's first robot).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub robot: Option<String>,
    /// What the robot says.
    #[serde(default = "default_text")]
    pub text: String,
    /// Image shown on the tablet (none by default).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub image: Option<String>,
    /// How long the state lasts (s).
    #[serde(default = "default_duration")]
    pub duration: Num<bounds::Duration>,
}

fn default_text() -> String {
    "Thank you!".into()
}
fn default_duration() -> Num<bounds::Duration> {
    Num::constant(2.0)
}

/// One relative base motion: translation (x, y) and heading change in the base frame.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Step {
    x: f64,
    y: f64,
    yaw: f64,
}

#[derive(Clone, Debug)]
struct Settings {
    robot: String,
    base_task: String,
    base_frame: usize,
    steps: Vec<Step>,
    threshold: f64,
    timeout: Option<f64>,
}

/// Moves the base through relative targets with bounded speed; see the module docs.
#[derive(Debug)]
pub struct MoveAway {
    name: String,
    config: StateConfig,
    cfg: MoveAwayConfig,
    settings: Option<Settings>,
    current: usize,
    target: Transform,
    started_at: f64,
    added_constraint: Option<String>,
}

impl MoveAway {
    /// A retreat state named `name`.
    pub fn new(name: &str) -> Self {
        Self {
            name: name.into(),
            config: StateConfig::new(name),
            cfg: default_config(),
            settings: None,
            current: 0,
            target: Transform::identity(),
            started_at: 0.0,
            added_constraint: None,
        }
    }

    fn read_settings(&self, ctl: &Controller) -> Result<Settings, StateError> {
        let c = &self.config;
        let k = &self.cfg;
        let robot = robot_or_first(&self.name, k.robot.as_deref(), ctl)?;
        let base_task = k
            .base_task
            .clone()
            .unwrap_or_else(|| format!("{robot}_base"));
        if !ctl.has_task(&base_task) {
            return Err(c.error(
                "base_task",
                format!("no task named '{base_task}' (a `transform` task on the base frame)"),
            ));
        }
        let steps = k
            .targets
            .iter()
            .map(|t| Step {
                x: t.translation[0].get(),
                y: t.translation[1].get(),
                yaw: t.yaw.get(),
            })
            .collect();
        Ok(Settings {
            base_frame: frame_index(c, ctl, &robot, "base_frame", &k.base_frame)?,
            steps,
            robot,
            base_task,
            threshold: k.threshold.get(),
            timeout: k.timeout.map(Num::get),
        })
    }

    /// Targets step `i` relative to the base pose now.
    fn begin(&mut self, ctl: &mut Controller, s: &Settings, i: usize) -> Result<(), StateError> {
        self.current = i;
        let here = frame_pose(ctl, &s.robot, s.base_frame);
        let st = s.steps[i];
        self.target = here.compose(&planar(st.x, st.y, st.yaw, 0.0));
        set_base_target(ctl, &self.name, &s.base_task, self.target)
    }
}

impl State<Controller> for MoveAway {
    fn name(&self) -> &str {
        &self.name
    }

    fn configure(&mut self, config: &Table) -> Result<(), StateError> {
        self.config.merge(config);
        self.cfg = parse_config(&self.config)?;
        if self.cfg.targets.is_empty() {
            return Err(self.config.error("targets", "needs at least one target"));
        }
        Ok(())
    }

    fn validate(&self, ctl: &Controller) -> Result<(), StateError> {
        self.read_settings(ctl).map(|_| ())
    }

    fn start(&mut self, ctl: &mut Controller) -> Result<(), StateError> {
        let s = self.read_settings(ctl)?;
        let limits = BaseLimits::from(&self.cfg.base_limits);
        self.added_constraint = ensure_base_limits(ctl, &self.name, &s.robot, limits)?;
        self.started_at = ctl.time;
        self.begin(ctl, &s, 0)?;
        self.settings = Some(s);
        Ok(())
    }

    fn run(&mut self, ctl: &mut Controller) -> Result<Option<String>, StateError> {
        let s = self.settings.clone().expect("started");
        let here = frame_pose(ctl, &s.robot, s.base_frame);
        let d = here.translation - self.target.translation;
        let e = (d.x * d.x + d.y * d.y + angle_diff(yaw_of(&here), yaw_of(&self.target)).powi(2))
            .sqrt();
        ctl.datastore.insert("retreat.error_norm", e);
        if s.timeout.is_some_and(|t| ctl.time - self.started_at >= t) {
            return Ok(Some("Timeout".into()));
        }
        if e <= s.threshold {
            if self.current + 1 == s.steps.len() {
                return Ok(Some("OK".into()));
            }
            self.begin(ctl, &s, self.current + 1)?;
        }
        Ok(None)
    }

    fn teardown(&mut self, ctl: &mut Controller) {
        if let Some(c) = self.added_constraint.take() {
            let _ = ctl.remove_constraint(&c);
        }
    }
}

/// Thanks the person: says `text`, optionally shows `image`, waits `duration`.
#[derive(Debug)]
pub struct ThankYou {
    name: String,
    config: StateConfig,
    cfg: ThankYouConfig,
    remaining: f64,
}

impl ThankYou {
    /// A thank-you state named `name`.
    pub fn new(name: &str) -> Self {
        Self {
            name: name.into(),
            config: StateConfig::new(name),
            cfg: default_config(),
            remaining: 0.0,
        }
    }
}

impl State<Controller> for ThankYou {
    fn name(&self) -> &str {
        &self.name
    }

    fn configure(&mut self, config: &Table) -> Result<(), StateError> {
        self.config.merge(config);
        self.cfg = parse_config(&self.config)?;
        Ok(())
    }

    fn start(&mut self, ctl: &mut Controller) -> Result<(), StateError> {
        let k = self.cfg.clone();
        let robot = robot_or_first(&self.name, k.robot.as_deref(), ctl)?;
        self.remaining = k.duration.get();
        say(ctl, &self.name, &robot, &k.text)?;
        if let Some(image) = &k.image {
            show(ctl, &self.name, &robot, image)?;
        }
        Ok(())
    }

    fn run(&mut self, ctl: &mut Controller) -> Result<Option<String>, StateError> {
        self.remaining -= ctl.dt;
        Ok((self.remaining <= 1e-9).then(|| "OK".to_string()))
    }
}

crate::support::state_type!(MoveAway, "MoveAway", MoveAwayConfig);
crate::support::state_type!(ThankYou, "ThankYou", ThankYouConfig);

/// Registers this file's types.
pub(crate) fn register(r: &mut tact_framework::plugin::Registrar) {
    r.state::<MoveAway>();
    r.state::<ThankYou>();
}
