//! `CompliantPosture`: a posture motion that yields to contact (thesis §2.4, Algorithm 1).
//!
//! The state moves joints of a posture task to a target, optionally along a ramp of bounded
//! speed, and every step applies eq. 2.1 to the joints with gains that the robot's
//! [`ContactReport`] flags in contact:
//!
//! - `mode = "comply"` (default): a joint in contact gets the target
//!   q_d(t − Δt) − K_c r + K_v q̇_d(t − Δt); that target also replaces the state's own goal
//!   for the joint, so the arm stays where it was pushed. Outputs `"OK"` once every goal is
//!   within `threshold` of the command.
//! - `mode = "stop"` (K_c = K_v = 0): on the first contact every joint the state moves
//!   (goals and gains) is frozen at its last command q_d(t − Δt) and the state outputs
//!   `"Contact"`. The frozen targets stay on the task after the state ends, so the arm
//!   rests where it touched. Without contact it outputs `"OK"` at the goal.
//!
//! Without `posture` the state moves nothing of its own and only applies compliance to
//! whatever targets other states set: run it in a `Parallel` listed *after* the motion
//! state (sub-states run in list order, so its retargeting comes last in the step), e.g.
//! with `RandomJointMotion` and `until = "any"`. In that use it never outputs `"OK"`; in
//! stop mode it still outputs `"Contact"`.
//!
//! Keys: `robot` (default: the controller's first robot), `task` (default
//! `<robot>_posture`), `posture` (table joint → rad, optional), `speed` (rad/s, optional:
//! the targets ramp from the command at start to the goal at this speed; without it they
//! step), `threshold` (rad, default 0.05), `stiffness` (optional, restored at the end),
//! `gains` (`{ joint = [K_c, K_v] }`, default Table 2.1), `mode`.
//!
//! The state reads `contact.<robot>` (published by a `ContactObserver` on the robot, which
//! runs before the FSM each cycle) and fails, naming it, when the report is missing.

use tact_framework::config::{Config, ConfigError};
use tact_framework::controller::Controller;
use tact_framework::fsm::{State, StateConfig, StateError};
use tact_framework::tasks::{PostureTask, SavedStiffness};
use toml::{Table, Value};

use crate::compliance::{compliant_target, read_gains, ComplianceGains, ComplianceMode, TABLE_2_1};
use crate::observer::{ContactObserver, ContactReport};

/// One joint the state moves.
#[derive(Clone, Debug, PartialEq)]
struct Goal {
    name: String,
    q_index: usize,
    /// Where the joint should end (rad); replaced by the compliant target after a push.
    goal: f64,
    /// The ramp's current target (rad); equals `goal` once the ramp is done.
    ramp: f64,
}

/// The `CompliantPosture` FSM state (see the module docs).
#[derive(Debug)]
pub struct CompliantPosture {
    name: String,
    config: StateConfig,
    task: String,
    robot: String,
    goals: Vec<Goal>,
    /// Joints with gains: (name, q index, v index, gains).
    compliant: Vec<(String, usize, usize, ComplianceGains)>,
    mode: ComplianceMode,
    speed: Option<f64>,
    threshold: f64,
    dt: f64,
    previous_gains: Option<SavedStiffness>,
    /// Controller time of the first contact seen, if any.
    contact_time: Option<f64>,
    /// Joints retargeted by compliance so far (names, in first-contact order).
    yielded: Vec<String>,
}

impl CompliantPosture {
    /// The type name used in manifests (`base = "CompliantPosture"`).
    pub const TYPE_NAME: &'static str = "CompliantPosture";

    /// Output when contact stopped the motion (stop mode).
    pub const CONTACT: &'static str = "Contact";

    /// The configuration keys this state accepts.
    pub const KEYS: [&'static str; 8] = [
        "robot",
        "task",
        "posture",
        "speed",
        "threshold",
        "stiffness",
        "gains",
        "mode",
    ];

    /// A state named `name`.
    pub fn new(name: &str) -> Self {
        Self {
            name: name.into(),
            config: StateConfig::new(name),
            task: String::new(),
            robot: String::new(),
            goals: Vec::new(),
            compliant: Vec::new(),
            mode: ComplianceMode::Comply,
            speed: None,
            threshold: 0.05,
            dt: 0.0,
            previous_gains: None,
            contact_time: None,
            yielded: Vec::new(),
        }
    }

    /// When the first contact was seen (controller time, s).
    pub fn contact_time(&self) -> Option<f64> {
        self.contact_time
    }

    /// The joints compliance retargeted so far.
    pub fn yielded(&self) -> &[String] {
        &self.yielded
    }

    fn config_error(&self, e: ConfigError) -> StateError {
        StateError::config(&self.name, e.key, e.message)
    }

    fn failed(&self, message: impl Into<String>) -> StateError {
        StateError::failed(&self.name, message)
    }

    /// Resolves a joint name to its (q, v) indices on the state's robot.
    fn indices(
        &self,
        ctl: &Controller,
        key: &str,
        joint: &str,
    ) -> Result<(usize, usize), StateError> {
        let r = ctl
            .robot(&self.robot)
            .map_err(|e| self.config.error("robot", e.to_string()))?;
        let b = r.joint(joint).ok_or_else(|| {
            self.config.error(
                key,
                format!("robot '{}' has no joint '{joint}'", self.robot),
            )
        })?;
        let j = &r.model.joints[b];
        if j.nq != 1 || j.is_mimic() {
            return Err(self.config.error(
                key,
                format!("joint '{joint}' is not an actuated one-axis joint"),
            ));
        }
        Ok((j.q_index, j.v_index))
    }

    fn read_goals(&self, ctl: &Controller) -> Result<Vec<Goal>, StateError> {
        let Some(value) = self.config.get("posture") else {
            return Ok(Vec::new());
        };
        let Value::Table(t) = value else {
            return Err(self.config.error(
                "posture",
                format!("expected a table joint → rad, found {}", value.type_str()),
            ));
        };
        let q = &ctl
            .robot(&self.robot)
            .map_err(|e| self.config.error("robot", e.to_string()))?
            .q;
        let mut goals = Vec::with_capacity(t.len());
        for (joint, v) in t {
            let key = format!("posture.{joint}");
            let goal = v
                .as_float()
                .or_else(|| v.as_integer().map(|i| i as f64))
                .filter(|x| x.is_finite())
                .ok_or_else(|| self.config.error(&key, "expected a number (rad)"))?;
            let (q_index, _) = self.indices(ctl, &key, joint)?;
            goals.push(Goal {
                name: joint.clone(),
                q_index,
                goal,
                // Ramps start at the command the state inherits, so nothing jumps.
                ramp: if self.speed.is_some() {
                    q[q_index]
                } else {
                    goal
                },
            });
        }
        Ok(goals)
    }

    /// Advances every ramp by one period; returns the targets to send.
    fn ramp_targets(&mut self) -> Vec<(String, f64)> {
        let step = self.speed.map(|s| s * self.dt);
        self.goals
            .iter_mut()
            .map(|g| {
                g.ramp = match step {
                    Some(s) => g.ramp + (g.goal - g.ramp).clamp(-s, s),
                    None => g.goal,
                };
                (g.name.clone(), g.ramp)
            })
            .collect()
    }
}

impl State<Controller> for CompliantPosture {
    fn name(&self) -> &str {
        &self.name
    }

    fn configure(&mut self, config: &Table) -> Result<(), StateError> {
        self.config.merge(config);
        self.config.check_keys(&Self::KEYS)
    }

    fn start(&mut self, ctl: &mut Controller) -> Result<(), StateError> {
        self.robot = match self.config.opt_str("robot")? {
            Some(r) => r.to_string(),
            None => ctl
                .robots
                .first()
                .map(|r| r.name.clone())
                .ok_or_else(|| self.failed("the controller has no robot"))?,
        };
        ctl.robot(&self.robot)
            .map_err(|e| self.config.error("robot", e.to_string()))?;
        self.task = self
            .config
            .opt_str("task")?
            .map(str::to_string)
            .unwrap_or_else(|| format!("{}_posture", self.robot));
        let task_robot = ctl
            .task_mut::<PostureTask>(&self.task)
            .map_err(|e| self.config.error("task", e.to_string()))?
            .robot()
            .to_string();
        if task_robot != self.robot {
            return Err(self.config.error(
                "task",
                format!(
                    "task '{}' drives robot '{task_robot}', not '{}'",
                    self.task, self.robot
                ),
            ));
        }
        let c = Config::new(format!("state '{}'", self.name), self.config.table());
        self.mode = ComplianceMode::read(&c, "mode").map_err(|e| self.config_error(e))?;
        let gains = read_gains(&c, "gains")
            .map_err(|e| self.config_error(e))?
            .unwrap_or_else(|| TABLE_2_1.iter().map(|(j, g)| (j.to_string(), *g)).collect());
        self.compliant.clear();
        for (joint, g) in gains {
            let (qi, vi) = self.indices(ctl, &format!("gains.{joint}"), &joint)?;
            let g = match self.mode {
                ComplianceMode::Comply => g,
                ComplianceMode::Stop => ComplianceGains::STOP,
            };
            self.compliant.push((joint, qi, vi, g));
        }
        self.speed = match self.config.opt_f64("speed")? {
            Some(s) if s > 0.0 && s.is_finite() => Some(s),
            Some(s) => {
                return Err(self
                    .config
                    .error("speed", format!("must be > 0 rad/s, got {s}")))
            }
            None => None,
        };
        self.threshold = match self.config.opt_f64("threshold")? {
            Some(t) if t > 0.0 && t.is_finite() => t,
            Some(t) => {
                return Err(self
                    .config
                    .error("threshold", format!("must be > 0 rad, got {t}")))
            }
            None => 0.05,
        };
        self.dt = ctl.dt;
        self.goals = self.read_goals(ctl)?;
        self.contact_time = None;
        self.yielded.clear();
        if let Some(k) = self.config.opt_f64("stiffness")? {
            if !(k > 0.0 && k.is_finite()) {
                return Err(self
                    .config
                    .error("stiffness", format!("must be > 0, got {k}")));
            }
            self.previous_gains = ctl
                .task_mut::<PostureTask>(&self.task)
                .map_err(|e| self.config.error("task", e.to_string()))?
                .override_stiffness(k);
        }
        if !self.goals.is_empty() {
            let targets = self.ramp_targets();
            ctl.task_mut::<PostureTask>(&self.task)
                .map_err(|e| self.failed(e.to_string()))?
                .set_targets(&targets);
        }
        Ok(())
    }

    fn run(&mut self, ctl: &mut Controller) -> Result<Option<String>, StateError> {
        let key = ContactObserver::report_key(&self.robot);
        let report = ctl.datastore.get::<ContactReport>(&key).map_err(|e| {
            self.failed(format!(
                "{e}: a ContactObserver on robot '{}' must run (add one to [[observers]])",
                self.robot
            ))
        })?;
        let in_contact: Vec<(usize, f64)> = self
            .compliant
            .iter()
            .enumerate()
            .filter_map(|(i, (j, ..))| {
                report
                    .joint(j)
                    .filter(|jc| jc.contact)
                    .map(|jc| (i, jc.filtered))
            })
            .collect();
        if !in_contact.is_empty() && self.contact_time.is_none() {
            self.contact_time = Some(ctl.time);
        }
        let robot = ctl
            .robot(&self.robot)
            .map_err(|e| self.failed(e.to_string()))?;
        // q, v of the control state before this cycle's step: the last command.
        let (q, v) = (&robot.q, &robot.v);
        let stop = self.mode == ComplianceMode::Stop && !in_contact.is_empty();
        let mut targets = Vec::new();
        for &(i, _) in &in_contact {
            let j = &self.compliant[i].0;
            if !self.yielded.contains(j) {
                self.yielded.push(j.clone());
            }
        }
        if stop {
            for g in &mut self.goals {
                g.goal = q[g.q_index];
                g.ramp = g.goal;
                targets.push((g.name.clone(), g.goal));
            }
            for (j, qi, ..) in &self.compliant {
                if !targets.iter().any(|(n, _)| n == j) {
                    targets.push((j.clone(), q[*qi]));
                }
            }
        } else {
            // Compliant joints first: their eq. 2.1 target replaces the goal, so the ramp
            // below sends it too (and the arm stays there after the push).
            let mut pushed = Vec::with_capacity(in_contact.len());
            for &(i, r) in &in_contact {
                let (j, qi, vi, gains) = &self.compliant[i];
                let t = compliant_target(q[*qi], v[*vi], r, *gains);
                if let Some(g) = self.goals.iter_mut().find(|g| g.name == *j) {
                    g.goal = t;
                    g.ramp = t;
                }
                pushed.push((j.clone(), t));
            }
            if self.speed.is_some() || !pushed.is_empty() {
                targets = self.ramp_targets();
                for (j, t) in pushed {
                    match targets.iter_mut().find(|(n, _)| *n == j) {
                        Some(slot) => slot.1 = t,
                        None => targets.push((j, t)),
                    }
                }
            }
        }
        let reached = !self.goals.is_empty()
            && self
                .goals
                .iter()
                .all(|g| g.ramp == g.goal && (g.goal - q[g.q_index]).abs() <= self.threshold);
        if !targets.is_empty() {
            ctl.task_mut::<PostureTask>(&self.task)
                .map_err(|e| self.failed(e.to_string()))?
                .set_targets(&targets);
        }
        Ok(if stop {
            Some(Self::CONTACT.into())
        } else {
            reached.then(|| "OK".to_string())
        })
    }

    fn teardown(&mut self, ctl: &mut Controller) {
        if let Some(saved) = self.previous_gains.take() {
            if let Ok(task) = ctl.task_mut::<PostureTask>(&self.task) {
                task.restore_stiffness(saved);
            }
        }
    }
}

tact_framework::register_state!(CompliantPosture::TYPE_NAME, |spec| Ok(Box::new(
    CompliantPosture::new(&spec.name)
)));
