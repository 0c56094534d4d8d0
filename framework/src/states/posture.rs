//! `Posture`: retargets a robot's posture task and waits until the joints get there.

use crate::config::ranges;
use crate::controller::Controller;
use crate::fsm::{State, StateConfig, StateError};
use crate::tasks::PostureTask;
use toml::Table;

/// Sets joint targets on a posture task and outputs `"OK"` when every targeted joint is
/// within `threshold` rad (default 0.05) of its target.
///
/// Config: `robot` (the controller's first robot if absent), `task` (default
/// `<robot>_posture`), `posture` (table joint → rad, each inside the joint's limits;
/// `"stance"` string for the module's stance), `threshold` (rad, in (0, 2π]),
/// `stiffness` (optional, in [0, 1e6] 1/s², applied while the state runs).
#[derive(Debug)]
pub struct PostureState {
    name: String,
    config: StateConfig,
    task: String,
    targets: Vec<(String, f64)>,
    threshold: f64,
    previous_stiffness: Option<nalgebra::DVector<f64>>,
}

impl PostureState {
    /// A posture state named `name`.
    pub fn new(name: &str) -> Self {
        Self {
            name: name.into(),
            config: StateConfig::new(name),
            task: String::new(),
            targets: Vec::new(),
            threshold: 0.05,
            previous_stiffness: None,
        }
    }

    /// The largest |target − q| over the targeted joints (rad).
    fn max_error(&self, ctl: &Controller, robot: &str) -> Result<f64, StateError> {
        let r = ctl
            .robot(robot)
            .map_err(|e| StateError::failed(&self.name, e.to_string()))?;
        let mut worst: f64 = 0.0;
        for (joint, target) in &self.targets {
            let b = r.joint(joint).ok_or_else(|| {
                self.config
                    .error("posture", format!("robot '{robot}' has no joint '{joint}'"))
            })?;
            let j = &r.model.joints[b];
            worst = worst.max((target - r.q[j.q_index]).abs());
        }
        Ok(worst)
    }

    /// The targets of `posture` on the robot, every joint known, actuated and its target
    /// inside the joint's limits (a target the joint-limit constraint keeps out of reach
    /// would leave the state waiting forever).
    fn resolve_targets(&self, ctl: &Controller) -> Result<Vec<(String, f64)>, StateError> {
        let robot = self.robot_name(ctl)?;
        let r = ctl
            .robot(robot)
            .map_err(|e| self.config.error("robot", e.to_string()))?;
        match self.config.get("posture") {
            Some(toml::Value::String(s)) if s == "stance" => Ok(r
                .model
                .actuated_joints()
                .map(|j| (j.name.clone(), r.stance[j.q_index]))
                .collect()),
            Some(toml::Value::Table(t)) => {
                let mut out = Vec::new();
                for (k, v) in t {
                    let key = format!("posture.{k}");
                    let value = v
                        .as_float()
                        .or_else(|| v.as_integer().map(|i| i as f64))
                        .ok_or_else(|| self.config.error(&key, "expected a number (rad)"))?;
                    let b = r.joint(k).ok_or_else(|| {
                        let hint = crate::names::closest_name(
                            k,
                            r.model.actuated_joints().map(|j| j.name.as_str()),
                        )
                        .map(|c| format!(" (did you mean '{c}'?)"))
                        .unwrap_or_default();
                        self.config
                            .error(&key, format!("robot '{robot}' has no joint '{k}'{hint}"))
                    })?;
                    if !r.is_actuated(b) {
                        return Err(self.config.error(
                            &key,
                            format!("joint '{k}' is a mimic or root joint: target its master"),
                        ));
                    }
                    let j = &r.model.joints[b];
                    if !(value.is_finite() && value >= j.lower && value <= j.upper) {
                        return Err(self.config.error(
                            &key,
                            format!(
                                "target {value} rad is outside joint '{k}''s limits [{}, {}] rad",
                                j.lower, j.upper
                            ),
                        ));
                    }
                    out.push((k.clone(), value));
                }
                Ok(out)
            }
            Some(other) => Err(self.config.error(
                "posture",
                format!(
                    "expected a table of joint angles or \"stance\", found {}",
                    other.type_str()
                ),
            )),
            None => Err(self.config.error("posture", "missing")),
        }
    }

    /// The posture task's name, checked to be a posture task of the controller.
    fn check_task(&self, ctl: &Controller, task: &str) -> Result<(), StateError> {
        let entry = ctl
            .task_entry(task)
            .map_err(|e| self.config.error("task", e.to_string()))?;
        if entry.task.downcast_ref::<PostureTask>().is_none() {
            return Err(self.config.error(
                "task",
                format!(
                    "task '{task}' is a {} task, not a posture task",
                    entry.task.type_name()
                ),
            ));
        }
        Ok(())
    }

    fn task_name(&self, ctl: &Controller) -> Result<String, StateError> {
        Ok(match self.config.opt_str("task")? {
            Some(t) => t.to_string(),
            None => format!("{}_posture", self.robot_name(ctl)?),
        })
    }

    /// The robot's name, borrowed (the state's `run` asks every cycle).
    fn robot_name<'a>(&'a self, ctl: &'a Controller) -> Result<&'a str, StateError> {
        match self.config.opt_str("robot")? {
            Some(r) => Ok(r),
            None => ctl
                .robots
                .first()
                .map(|r| r.name.as_str())
                .ok_or_else(|| StateError::failed(&self.name, "the controller has no robot")),
        }
    }
}

impl State<Controller> for PostureState {
    fn name(&self) -> &str {
        &self.name
    }

    fn configure(&mut self, config: &Table) -> Result<(), StateError> {
        self.config.merge(config);
        self.config
            .check_keys(&["robot", "task", "posture", "threshold", "stiffness"])?;
        // Read here so that a bad value is reported at load, not at entry.
        self.threshold = self
            .config
            .f64_in("threshold", 0.05, ranges::ANGLE_THRESHOLD)?;
        self.config.opt_f64_in("stiffness", ranges::STIFFNESS)?;
        Ok(())
    }

    fn validate(&self, ctl: &Controller) -> Result<(), StateError> {
        self.check_task(ctl, &self.task_name(ctl)?)?;
        self.resolve_targets(ctl).map(|_| ())
    }

    fn start(&mut self, ctl: &mut Controller) -> Result<(), StateError> {
        self.task = self.task_name(ctl)?;
        self.check_task(ctl, &self.task)?;
        self.targets = self.resolve_targets(ctl)?;
        let stiffness = self.config.opt_f64_in("stiffness", ranges::STIFFNESS)?;
        let task = ctl
            .task_mut::<PostureTask>(&self.task)
            .map_err(|e| StateError::failed(&self.name, e.to_string()))?;
        task.set_targets(&self.targets);
        if let Some(k) = stiffness {
            self.previous_stiffness = Some(task_stiffness(ctl, &self.task));
            set_stiffness(ctl, &self.task, k);
        }
        Ok(())
    }

    fn run(&mut self, ctl: &mut Controller) -> Result<Option<String>, StateError> {
        let robot = self.robot_name(ctl)?;
        if self.max_error(ctl, robot)? <= self.threshold {
            return Ok(Some("OK".into()));
        }
        Ok(None)
    }

    fn teardown(&mut self, ctl: &mut Controller) {
        if let Some(k) = self.previous_stiffness.take() {
            if let Ok(t) = ctl.task_entry_mut(&self.task) {
                let g = t.task.gains_mut();
                if g.stiffness.len() == k.len() {
                    g.damping = k.map(|x| 2.0 * x.sqrt());
                    g.stiffness = k;
                }
            }
        }
    }
}

fn task_stiffness(ctl: &Controller, task: &str) -> nalgebra::DVector<f64> {
    ctl.task_entry(task)
        .map(|t| t.task.gains().stiffness.clone())
        .unwrap_or_else(|_| nalgebra::DVector::zeros(0))
}

fn set_stiffness(ctl: &mut Controller, task: &str, k: f64) {
    if let Ok(t) = ctl.task_entry_mut(task) {
        t.task.gains_mut().set_stiffness(k);
    }
}
