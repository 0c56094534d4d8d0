//! An example third-party tact plugin, exported from a `cdylib`: one thing of each kind a
//! plugin can add, each using tact's controller and datastore across the library boundary.
//!
//! - `Waver` (FSM state) swings one joint of a robot back and forth around its current
//!   angle, `waves` times, with a posture task of its own, then outputs `"OK"`.
//!   Config: `joint` (required), `robot` (default: the controller's first robot),
//!   `amplitude` (rad, default 0.3), `waves` (default 2), `period` (s per back-and-forth,
//!   default 1.0), `stiffness` (default 10), `weight` (default 1000). It counts the swings it has
//!   finished in the datastore, as an `f64` under `<state name>.swings`.
//! - `JointAngle` (observer) publishes one joint's measured angle (what the interface read
//!   from the encoders) in degrees, as an `f64` under `key` (default
//!   `<robot>.<joint>.angle_deg`), for `[log] datastore` to log. Config: `robot`, `joint`
//!   (both required), `key`.
//! - `joint_speed_cap` (constraint) keeps one joint's speed after each step within
//!   `±max_speed` (rad/s). Config: `robot`, `joint`, `max_speed` (all required).
//! - `Crash` (FSM state) panics in `run` (config `message`): tact's own tests use it to
//!   check that a panic inside a plugin is reported as an error naming the state and the
//!   plugin, not a process abort.
//!
//! Everything a plugin shares with tact goes through types of tact-framework: the
//! controller's robots, the datastore (`insert`, `get_mut`), tasks and constraints added
//! to the controller. The plugin guide in tact's README says what keeps that sound (same
//! compiler, same framework, tact's `Cargo.lock`) and what does not cross: a value tact
//! stored in the datastore can be read here only if its type is the standard library's
//! (`f64`, `bool`, `String`, `Vec<f64>`…); `DVector`s and tact's `DeviceSet` have another
//! `TypeId` in this library's copies of nalgebra and the framework.

use tact_framework::config::{Config, ConfigError};
use tact_framework::controller::Controller;
use tact_framework::fsm::{pause_steps, State, StateConfig, StateError, StateSpec};
use tact_framework::observers::{Observer, ObserverError};
use tact_framework::plugin::{self, Registrar};
use tact_framework::qp::constraint::{Constraint, ConstraintRows};
use tact_framework::qp::task::{QpContext, UpdateError};
use tact_framework::tasks::PostureTask;
use toml::Table;

/// Swings one joint back and forth, then outputs "OK"; see the crate docs.
pub struct Waver {
    name: String,
    config: StateConfig,
    task: String,
    joint: String,
    centre: f64,
    amplitude: f64,
    /// Control steps per swing (half a period).
    swing_steps: u64,
    /// Swings to do (two per wave).
    swings: u64,
    /// Steps into the current swing.
    steps: u64,
    done_swings: u64,
    /// Whether the current swing goes to the upper side.
    up: bool,
    /// The datastore key of the swing count, `<name>.swings`.
    swings_key: String,
}

impl Waver {
    /// A waver named `name`; its joint comes from `configure`.
    pub fn new(name: &str) -> Self {
        Self {
            name: name.to_string(),
            config: StateConfig::new(name),
            task: format!("{name}_posture"),
            joint: String::new(),
            centre: 0.0,
            amplitude: 0.0,
            swing_steps: 1,
            swings: 0,
            steps: 0,
            done_swings: 0,
            up: true,
            swings_key: format!("{name}.swings"),
        }
    }

    fn number(&self, key: &str, default: f64) -> Result<f64, StateError> {
        let v = self.config.opt_f64(key)?.unwrap_or(default);
        if !v.is_finite() {
            return Err(self.config.error(key, format!("must be finite, got {v}")));
        }
        Ok(v)
    }

    /// Points the posture task to one side of the centre (or back to it).
    fn retarget(&self, ctl: &mut Controller, target: f64) -> Result<(), StateError> {
        // The task was created by this library, so downcasting it here is sound: the
        // `TypeId` of `PostureTask` is this library's own.
        let task = ctl
            .task_mut::<PostureTask>(&self.task)
            .map_err(|e| StateError::failed(&self.name, e.to_string()))?;
        task.set_target(&self.joint, target);
        Ok(())
    }
}

impl State<Controller> for Waver {
    fn name(&self) -> &str {
        &self.name
    }

    fn configure(&mut self, config: &Table) -> Result<(), StateError> {
        self.config.merge(config);
        self.config.check_keys(&[
            "joint",
            "robot",
            "amplitude",
            "waves",
            "period",
            "stiffness",
            "weight",
        ])
    }

    fn start(&mut self, ctl: &mut Controller) -> Result<(), StateError> {
        let fail = |m: String| StateError::failed(&self.name, m);
        self.joint = self
            .config
            .opt_str("joint")?
            .ok_or_else(|| self.config.error("joint", "missing (the joint to swing)"))?
            .to_string();
        let robot = match self.config.opt_str("robot")? {
            Some(r) => r.to_string(),
            None => ctl
                .robots
                .first()
                .map(|r| r.name.clone())
                .ok_or_else(|| fail("the controller has no robot".into()))?,
        };
        let r = ctl.robot(&robot).map_err(|e| fail(e.to_string()))?;
        let body = r
            .joint(&self.joint)
            .ok_or_else(|| fail(format!("robot '{robot}' has no joint '{}'", self.joint)))?;
        self.centre = r.q[r.model.joints[body].q_index];
        self.amplitude = self.number("amplitude", 0.3)?;
        let waves = self.config.opt_i64("waves")?.unwrap_or(2);
        let period = self.number("period", 1.0)?;
        if waves < 1 {
            return Err(self
                .config
                .error("waves", format!("must be ≥ 1, got {waves}")));
        }
        if period <= 0.0 {
            return Err(self
                .config
                .error("period", format!("must be > 0 s, got {period}")));
        }
        self.swings = 2 * waves as u64;
        self.swing_steps = pause_steps(period / 2.0, ctl.dt);
        self.steps = 0;
        self.done_swings = 0;
        self.up = true;
        let task = PostureTask::new(&self.task, &robot)
            .with_joints(&[self.joint.as_str()])
            .with_gains(
                self.number("stiffness", 10.0)?,
                self.number("weight", 1000.0)?,
            );
        ctl.add_task(Box::new(task), None)
            .map_err(|e| fail(e.to_string()))?;
        self.retarget(ctl, self.centre + self.amplitude)?;
        ctl.datastore.insert(self.swings_key.clone(), 0.0_f64);
        // Goes through the host's logger: this library's own copy of the framework has
        // no logger of its own.
        plugin::info(&format!(
            "{}: waving {} of {robot} {} times (±{} rad)",
            self.name,
            self.joint,
            self.swings / 2,
            self.amplitude
        ));
        Ok(())
    }

    fn run(&mut self, ctl: &mut Controller) -> Result<Option<String>, StateError> {
        self.steps += 1;
        if self.steps < self.swing_steps {
            return Ok(None);
        }
        self.steps = 0;
        self.done_swings += 1;
        // `get_mut` updates the entry in place: no allocation on the control path.
        if let Ok(count) = ctl.datastore.get_mut::<f64>(&self.swings_key) {
            *count = self.done_swings as f64;
        }
        if self.done_swings >= self.swings {
            return Ok(Some("OK".to_string()));
        }
        // The first swing went up; from then on every swing crosses to the other side.
        self.up = !self.up;
        let side = if self.up { 1.0 } else { -1.0 };
        self.retarget(ctl, self.centre + side * self.amplitude)?;
        Ok(None)
    }

    fn teardown(&mut self, ctl: &mut Controller) {
        // Absent only if start failed half-way; nothing to undo then.
        let _ = ctl.remove_task(&self.task);
    }
}

/// Panics in `run` (config `message`); for testing how a host reports plugin panics.
pub struct Crash {
    name: String,
    config: StateConfig,
}

impl State<Controller> for Crash {
    fn name(&self) -> &str {
        &self.name
    }

    fn configure(&mut self, config: &Table) -> Result<(), StateError> {
        self.config.merge(config);
        self.config.check_keys(&["message"])
    }

    fn start(&mut self, _: &mut Controller) -> Result<(), StateError> {
        Ok(())
    }

    fn run(&mut self, _: &mut Controller) -> Result<Option<String>, StateError> {
        let message = self
            .config
            .opt_str("message")?
            .unwrap_or("deliberate crash");
        panic!("{message}")
    }

    fn teardown(&mut self, _: &mut Controller) {}
}

/// Publishes one joint's measured angle in degrees; see the crate docs.
pub struct JointAngle {
    name: String,
    robot: String,
    joint: String,
    /// Where the angle goes.
    key: String,
    /// The joint's coordinate in the configuration, found at `reset`.
    q_index: usize,
}

impl JointAngle {
    /// Builds the observer from its `[[observers]]` table.
    fn from_config(name: &str, config: &Table) -> Result<Box<dyn Observer>, ConfigError> {
        let c = Config::new(format!("observer '{name}'"), config);
        c.check_keys(&["type", "name", "robot", "joint", "key"])?;
        let robot = c.str("robot")?.to_string();
        let joint = c.str("joint")?.to_string();
        let key = match c.opt_str("key")? {
            Some(k) => k.to_string(),
            None => format!("{robot}.{joint}.angle_deg"),
        };
        Ok(Box::new(JointAngle {
            name: name.to_string(),
            robot,
            joint,
            key,
            q_index: 0,
        }))
    }
}

impl Observer for JointAngle {
    fn name(&self) -> &str {
        &self.name
    }

    fn type_name(&self) -> &'static str {
        "JointAngle"
    }

    fn reset(&mut self, ctl: &mut Controller) -> Result<(), ObserverError> {
        let fail = |m: String| ObserverError::new(&self.name, m);
        let r = ctl.robot(&self.robot).map_err(|e| fail(e.to_string()))?;
        let body = r.joint(&self.joint).ok_or_else(|| {
            fail(format!(
                "robot '{}' has no joint '{}'",
                self.robot, self.joint
            ))
        })?;
        self.q_index = r.model.joints[body].q_index;
        self.run(ctl)
    }

    fn run(&mut self, ctl: &mut Controller) -> Result<(), ObserverError> {
        // The measured configuration, which the built-in `Encoder` observer also copies to
        // `<robot>.encoders.q`: that `DVector` is tact's, and cannot be downcast here.
        let r = ctl
            .robot(&self.robot)
            .map_err(|e| ObserverError::new(&self.name, e.to_string()))?;
        let degrees = r.q_measured[self.q_index].to_degrees();
        // In place after the first step; `insert` only creates the entry.
        match ctl.datastore.get_mut::<f64>(&self.key) {
            Ok(v) => *v = degrees,
            Err(_) => {
                ctl.datastore.insert(self.key.clone(), degrees);
            }
        }
        Ok(())
    }
}

/// Keeps one joint's speed after the step within `±max_speed`; see the crate docs.
pub struct JointSpeedCap {
    name: String,
    robot: String,
    joint: String,
    max_speed: f64,
}

impl JointSpeedCap {
    /// Builds the constraint from its `[[constraints]]` table.
    fn from_config(name: &str, config: &Table) -> Result<Box<dyn Constraint>, ConfigError> {
        let c = Config::new(format!("constraint '{name}'"), config);
        c.check_keys(&["type", "robot", "joint", "max_speed"])?;
        let max_speed = c.f64("max_speed")?;
        if !(max_speed.is_finite() && max_speed > 0.0) {
            return Err(c.error(
                "max_speed",
                format!("must be a finite speed > 0 rad/s, got {max_speed}"),
            ));
        }
        Ok(Box::new(JointSpeedCap {
            name: name.to_string(),
            robot: c.str("robot")?.to_string(),
            joint: c.str("joint")?.to_string(),
            max_speed,
        }))
    }
}

impl Constraint for JointSpeedCap {
    fn name(&self) -> &str {
        &self.name
    }

    fn type_name(&self) -> &'static str {
        "joint_speed_cap"
    }

    fn update(&mut self, ctx: &QpContext, rows: &mut ConstraintRows) -> Result<(), UpdateError> {
        let fail = |m: String| UpdateError::constraint(&self.name, m);
        let r = ctx
            .robot_index(&self.robot)
            .ok_or_else(|| fail(format!("no robot named '{}'", self.robot)))?;
        let robot = &ctx.robots[r];
        let body = robot.joint(&self.joint).ok_or_else(|| {
            fail(format!(
                "robot '{}' has no joint '{}'",
                self.robot, self.joint
            ))
        })?;
        let v_index = robot.model.joints[body].v_index;
        let speed = robot.v[v_index];
        // The next speed is q̇ + dt q̈: bound the joint's acceleration variable so that it
        // stays within ±max_speed.
        let column = ctx.layout.robot(r).start + v_index;
        rows.bound(
            column,
            (-self.max_speed - speed) / ctx.dt,
            (self.max_speed - speed) / ctx.dt,
        );
        Ok(())
    }
}

fn waver(spec: &StateSpec<Controller>) -> Result<Box<dyn State<Controller>>, StateError> {
    Ok(Box::new(Waver::new(&spec.name)))
}

fn crash(spec: &StateSpec<Controller>) -> Result<Box<dyn State<Controller>>, StateError> {
    Ok(Box::new(Crash {
        name: spec.name.clone(),
        config: StateConfig::new(&spec.name),
    }))
}

/// Registers this plugin's state types into the host.
fn register(registrar: &mut Registrar) {
    registrar.state("Waver", waver);
    registrar.state("Crash", crash);
    registrar.observer("JointAngle", JointAngle::from_config);
    registrar.constraint("joint_speed_cap", JointSpeedCap::from_config);
    plugin::info("registered states Waver, Crash, observer JointAngle, constraint joint_speed_cap");
}

tact_framework::export_plugin!(register);
