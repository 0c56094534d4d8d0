//! A third-party tact plugin, built as a `cdylib` and loaded at run time, with one type of
//! each kind and typed configurations (`tact plugins list --schema NAME` lists the keys):
//! `Waver` (state) swings a joint with a `joint_target` task (task) and counts its swings
//! in the datastore (`<state>.swings`); `JointAngle` (observer) publishes a joint's measured
//! angle in degrees; `joint_speed_cap` (constraint) bounds a joint's speed.

mod crash;

use schemars::JsonSchema;
use serde::Deserialize;
use tact_framework::config::{typed::bounds, typed::Num, ConfigError};
use tact_framework::controller::Controller;
use tact_framework::fsm::{pause_steps, State, StateConfig, StateError, StateSpec};
use tact_framework::observers::{Observer, ObserverError};
use tact_framework::plugin::{info, ConstraintType, ObserverType, Registrar, StateType, TaskType};
use tact_framework::qp::constraint::{Constraint, ConstraintRows};
use tact_framework::qp::task::{QpContext, Task, TaskGains, TaskRows, UpdateError};
use tact_framework::robot::Robot;

/// One joint of one robot (the keys of `joint_target`, `joint_speed_cap` and `JointAngle`).
#[derive(Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct JointConfig {
    /// The robot.
    pub robot: String,
    /// The joint.
    pub joint: String,
    /// `joint_speed_cap` only (required there): the largest joint speed.
    pub max_speed: Option<Num<bounds::Speed>>,
    /// `JointAngle` only: the datastore key (default `<robot>.<joint>.angle_deg`).
    pub key: Option<String>,
}

impl JointConfig {
    /// (robot index, q index, v index) of the joint in `robots`, or what is missing.
    fn find(&self, robots: &[Robot]) -> Result<(usize, usize, usize), String> {
        let no = || format!("robot '{}' has no joint '{}'", self.robot, self.joint);
        let r = robots.iter().position(|r| r.name == self.robot).ok_or_else(no)?;
        let j = &robots[r].model.joints[robots[r].joint(&self.joint).ok_or_else(no)?];
        Ok((r, j.q_index, j.v_index))
    }
}

/// Drives one joint to `target` (rad): `e = target − q`, stiffness 10, weight 1000.
pub struct JointTarget {
    name: String,
    gains: TaskGains,
    joint: JointConfig,
    /// The angle to reach.
    pub target: f64,
}

impl TaskType for JointTarget {
    const TYPE_NAME: &'static str = "joint_target";
    type Config = JointConfig;
    fn build(name: &str, joint: JointConfig) -> Result<Self, ConfigError> {
        Ok(Self { name: name.into(), gains: TaskGains::new(1, 10.0, 1000.0), joint, target: 0.0 })
    }
}

impl Task for JointTarget {
    tact_framework::task_common!();
    fn dim(&self) -> usize {
        1
    }
    fn update(&mut self, ctx: &QpContext, rows: &mut TaskRows) -> Result<(), UpdateError> {
        let (r, q, v) =
            self.joint.find(ctx.robots).map_err(|m| UpdateError::task(&self.name, m))?;
        rows.reshape(1, ctx.layout.len());
        rows.error[0] = self.target - ctx.robots[r].q[q];
        rows.speed[0] = ctx.robots[r].v[v];
        rows.jacobian[(0, ctx.layout.robot(r).start + v)] = 1.0;
        Ok(())
    }
    fn reset(&mut self, _: &QpContext) -> Result<(), UpdateError> {
        Ok(())
    }
}

/// Keeps one joint's speed after each step within `±max_speed` (rad/s).
pub struct JointSpeedCap {
    name: String,
    joint: JointConfig,
    max_speed: f64,
}

impl ConstraintType for JointSpeedCap {
    const TYPE_NAME: &'static str = "joint_speed_cap";
    type Config = JointConfig;
    fn build(name: &str, joint: JointConfig) -> Result<Self, ConfigError> {
        let Some(max_speed) = joint.max_speed.map(|s| *s) else {
            let (owner, key) = (format!("constraint '{name}'"), "max_speed".into());
            return Err(ConfigError { owner, key, message: "missing (required)".into() });
        };
        Ok(Self { name: name.into(), joint, max_speed })
    }
}

impl Constraint for JointSpeedCap {
    tact_framework::constraint_common!();
    fn update(&mut self, ctx: &QpContext, rows: &mut ConstraintRows) -> Result<(), UpdateError> {
        let (r, _, v) =
            self.joint.find(ctx.robots).map_err(|m| UpdateError::constraint(&self.name, m))?;
        let (col, speed) = (ctx.layout.robot(r).start + v, ctx.robots[r].v[v]);
        // The next speed is v + dt·a: bound the joint's acceleration variable a.
        rows.bound(col, (-self.max_speed - speed) / ctx.dt, (self.max_speed - speed) / ctx.dt);
        Ok(())
    }
}

/// Publishes one joint's measured angle in degrees, as an `f64` (a std type crosses the
/// library boundary; tact's `DVector`s do not).
pub struct JointAngle {
    name: String,
    joint: JointConfig,
    key: String,
}

impl ObserverType for JointAngle {
    const TYPE_NAME: &'static str = "JointAngle";
    type Config = JointConfig;
    fn build(name: &str, c: JointConfig) -> Result<Self, ConfigError> {
        let key = c.key.clone().unwrap_or_else(|| format!("{}.{}.angle_deg", c.robot, c.joint));
        Ok(Self { name: name.into(), joint: c, key })
    }
}

impl Observer for JointAngle {
    tact_framework::observer_common!();
    fn run(&mut self, ctl: &mut Controller) -> Result<(), ObserverError> {
        let (r, q, _) =
            self.joint.find(&ctl.robots).map_err(|m| ObserverError::new(&self.name, m))?;
        let degrees = ctl.robots[r].q_measured[q].to_degrees();
        match ctl.datastore.get_mut::<f64>(&self.key) {
            Ok(d) => *d = degrees, // in place: no allocation once the entry exists
            Err(_) => {
                ctl.datastore.insert(self.key.clone(), degrees);
            }
        }
        Ok(())
    }
}

/// The keys of `Waver`.
#[derive(Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct WaverConfig {
    /// The robot (default: the controller's first).
    pub robot: Option<String>,
    /// The joint to swing.
    pub joint: String,
    /// How far to each side of the joint's angle at start (rad).
    pub amplitude: Num<bounds::Length>,
    /// Back-and-forth swings to make.
    pub waves: std::num::NonZeroU32,
    /// Duration of one back-and-forth.
    pub period: Num<bounds::Period>,
}

/// Swings a joint `waves` times around its angle at start, then outputs "OK".
pub struct Waver {
    config: StateConfig,
    /// The names of its task and of its datastore entry.
    task: String,
    key: String,
    /// The joint's angle at start, the amplitude, steps per swing, swings to make, steps.
    centre: f64,
    amplitude: f64,
    swing: u64,
    swings: u64,
    steps: u64,
}

impl StateType for Waver {
    const TYPE_NAME: &'static str = "Waver";
    type Config = WaverConfig;
    fn from_spec(spec: &StateSpec<Controller>) -> Result<Self, StateError> {
        let (task, key) = (format!("{}_posture", spec.name), format!("{}.swings", spec.name));
        let config = StateConfig::new(&spec.name);
        Ok(Self { config, task, key, centre: 0.0, amplitude: 0.0, swing: 1, swings: 0, steps: 0 })
    }
}

impl State<Controller> for Waver {
    fn name(&self) -> &str {
        self.config.state()
    }
    fn configure(&mut self, config: &toml::Table) -> Result<(), StateError> {
        self.config.merge(config);
        self.config.parse::<WaverConfig>().map(drop)
    }
    fn start(&mut self, ctl: &mut Controller) -> Result<(), StateError> {
        let c: WaverConfig = self.config.parse()?;
        let fail = |m: String| StateError::failed(self.config.state(), m);
        let robot = c.robot.or_else(|| Some(ctl.robots.first()?.name.clone()));
        let robot = robot.ok_or_else(|| fail("the controller has no robot".into()))?;
        let joint = JointConfig { robot, joint: c.joint, max_speed: None, key: None };
        let (r, q, _) = joint.find(&ctl.robots).map_err(fail)?;
        (self.centre, self.amplitude, self.steps) = (ctl.robots[r].q[q], *c.amplitude, 0);
        (self.swing, self.swings) =
            (pause_steps(*c.period / 2.0, ctl.dt), 2 * u64::from(c.waves.get()));
        let what = format!(
            "{} of {} {} times (±{} rad)",
            joint.joint, joint.robot, c.waves, self.amplitude
        );
        info(&format!("{}: waving {what}", self.name()));
        let task = JointTarget::build(&self.task, joint).map_err(|e| fail(e.to_string()))?;
        let task = JointTarget { target: self.centre + self.amplitude, ..task };
        ctl.add_task(Box::new(task), None).map_err(|e| fail(e.to_string()))?;
        ctl.datastore.insert(self.key.clone(), 0.0_f64);
        Ok(())
    }
    fn run(&mut self, ctl: &mut Controller) -> Result<Option<String>, StateError> {
        self.steps += 1;
        let done = self.steps / self.swing;
        if self.steps % self.swing != 0 {
            return Ok(None);
        } else if let Ok(count) = ctl.datastore.get_mut::<f64>(&self.key) {
            *count = done as f64;
        }
        if done >= self.swings {
            return Ok(Some("OK".into()));
        }
        // The first swing went up; every later one crosses to the other side.
        let side = if done % 2 == 0 { 1.0 } else { -1.0 };
        let task = ctl.task_mut::<JointTarget>(&self.task);
        task.map_err(|e| StateError::failed(self.config.state(), e.to_string()))?.target =
            self.centre + side * self.amplitude;
        Ok(None)
    }
    fn teardown(&mut self, ctl: &mut Controller) {
        let _ = ctl.remove_task(&self.task); // absent only if `start` failed half-way
    }
}

fn register(r: &mut Registrar) {
    r.state::<Waver>();
    r.state::<crash::Crash>();
    r.task::<JointTarget>();
    r.observer::<JointAngle>();
    r.constraint::<JointSpeedCap>();
    info("registered states Waver, Crash, task joint_target, observer JointAngle, constraint joint_speed_cap");
}

tact_framework::export_plugin!(register);
