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

use tact_framework::config::{ranges, Range};
use tact_framework::controller::Controller;
use tact_framework::fsm::{State, StateConfig, StateError};
use tact_framework::spatial::Transform;
use toml::{Table, Value};

use crate::support::{
    angle_diff, base_limits, ensure_base_limits, frame_index, frame_pose, planar, robot_name, say,
    set_base_target, show, yaw_of,
};

/// A relative base translation (m): 100 m either way is beyond any room.
const STEP: Range = Range::closed(-100.0, 100.0, "m");
/// A relative heading change (rad): a whole turn either way at most.
const YAW: Range = Range::closed(-std::f64::consts::TAU, std::f64::consts::TAU, "rad");
/// Arrival threshold on √(x² + y² + yaw²) (m and rad): > 0, as the error never reaches
/// exactly 0, and ≤ 10 (larger than the rooms the robot drives in).
const THRESHOLD: Range = Range::above(0.0, 10.0, "(m, rad)");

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
            settings: None,
            current: 0,
            target: Transform::identity(),
            started_at: 0.0,
            added_constraint: None,
        }
    }

    fn read_steps(&self) -> Result<Vec<Step>, StateError> {
        let c = &self.config;
        let Some(v) = c.get("targets") else {
            return Ok(vec![Step {
                x: -0.3,
                y: 0.0,
                yaw: 0.0,
            }]);
        };
        let Value::Array(items) = v else {
            return Err(c.error("targets", "expected an array of tables"));
        };
        if items.is_empty() {
            return Err(c.error("targets", "needs at least one target"));
        }
        let number = |v: &Value, key: &str, range: Range| -> Result<f64, StateError> {
            let x = v
                .as_float()
                .or_else(|| v.as_integer().map(|i| i as f64))
                .ok_or_else(|| c.error(key, "expected a number"))?;
            range.check(x).map_err(|m| c.error(key, m))
        };
        let mut out = Vec::new();
        for (i, item) in items.iter().enumerate() {
            let key = format!("targets[{i}]");
            let t = item
                .as_table()
                .ok_or_else(|| c.error(&key, "expected a table { translation, yaw }"))?;
            let mut step = Step {
                x: 0.0,
                y: 0.0,
                yaw: 0.0,
            };
            for (k, v) in t {
                match k.as_str() {
                    "translation" => {
                        let a = v.as_array().filter(|a| a.len() == 2).ok_or_else(|| {
                            c.error(&format!("{key}.translation"), "expected [x, y] (m)")
                        })?;
                        step.x = number(&a[0], &format!("{key}.translation[0]"), STEP)?;
                        step.y = number(&a[1], &format!("{key}.translation[1]"), STEP)?;
                    }
                    "yaw" => step.yaw = number(v, &format!("{key}.yaw"), YAW)?,
                    other => {
                        return Err(c.error(
                            &format!("{key}.{other}"),
                            "unknown key; allowed keys: translation, yaw",
                        ))
                    }
                }
            }
            out.push(step);
        }
        Ok(out)
    }

    fn read_settings(&self, ctl: &Controller) -> Result<Settings, StateError> {
        let c = &self.config;
        let robot = robot_name(c, ctl)?;
        let base_task = c
            .opt_str("base_task")?
            .map(str::to_string)
            .unwrap_or_else(|| format!("{robot}_base"));
        if !ctl.has_task(&base_task) {
            return Err(c.error(
                "base_task",
                format!("no task named '{base_task}' (a `transform` task on the base frame)"),
            ));
        }
        let frame = c.opt_str("base_frame")?.unwrap_or("base_link").to_string();
        let threshold = c.f64_in("threshold", 0.05, THRESHOLD)?;
        let timeout = c.opt_f64_in("timeout", ranges::PERIOD)?;
        Ok(Settings {
            base_frame: frame_index(c, ctl, &robot, "base_frame", &frame)?,
            steps: self.read_steps()?,
            robot,
            base_task,
            threshold,
            timeout,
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
        self.config.check_keys(&[
            "robot",
            "base_task",
            "base_frame",
            "targets",
            "threshold",
            "base_limits",
            "timeout",
        ])
    }

    fn validate(&self, ctl: &Controller) -> Result<(), StateError> {
        self.read_settings(ctl)?;
        base_limits(&self.config, "base_limits").map(|_| ())
    }

    fn start(&mut self, ctl: &mut Controller) -> Result<(), StateError> {
        let s = self.read_settings(ctl)?;
        let limits = base_limits(&self.config, "base_limits")?;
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
    remaining: f64,
}

impl ThankYou {
    /// A thank-you state named `name`.
    pub fn new(name: &str) -> Self {
        Self {
            name: name.into(),
            config: StateConfig::new(name),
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
        self.config
            .check_keys(&["robot", "text", "image", "duration"])?;
        // Read here so that a bad duration is reported at load, not at entry.
        self.remaining = self.config.f64_in("duration", 2.0, ranges::DURATION)?;
        Ok(())
    }

    fn start(&mut self, ctl: &mut Controller) -> Result<(), StateError> {
        let robot = robot_name(&self.config, ctl)?;
        let text = self
            .config
            .opt_str("text")?
            .unwrap_or("Thank you!")
            .to_string();
        self.remaining = self.config.f64_in("duration", 2.0, ranges::DURATION)?;
        say(ctl, &self.name, &robot, &text)?;
        if let Some(image) = self.config.opt_str("image")? {
            let image = image.to_string();
            show(ctl, &self.name, &robot, &image)?;
        }
        Ok(())
    }

    fn run(&mut self, ctl: &mut Controller) -> Result<Option<String>, StateError> {
        self.remaining -= ctl.dt;
        Ok((self.remaining <= 1e-9).then(|| "OK".to_string()))
    }

    fn teardown(&mut self, _ctl: &mut Controller) {}
}

/// Registers this file's types.
pub(crate) fn register(r: &mut tact_framework::plugin::Registrar) {
    r.state_fn("MoveAway", |spec| Ok(Box::new(MoveAway::new(&spec.name))));
    r.state_fn("ThankYou", |spec| Ok(Box::new(ThankYou::new(&spec.name))));
}
