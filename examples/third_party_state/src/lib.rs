//! A third-party tact plugin, built as a `cdylib` and loaded at run time: `Waver` (state)
//! swings a joint with a `joint_target` task and counts its swings in the datastore
//! (`<state>.swings`); `JointAngle` (observer) publishes a joint's measured angle in
//! degrees; `joint_speed_cap` (constraint) bounds a joint's speed; `Crash` (state) panics,
//! for tact's tests of panics inside plugins. `tact plugins list --schema NAME` lists keys.

// guide: task
use tact_framework::plugin::prelude::*;

/// One joint of one robot (the keys of `joint_target`, `joint_speed_cap` and `JointAngle`).
#[derive(Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Joint {
    /// The robot.
    pub robot: String,
    /// The joint.
    pub joint: String,
    /// `joint_speed_cap` only (required there): the largest joint speed.
    pub max_speed: Option<Num<bounds::Speed>>,
    /// `JointAngle` only: the datastore key (default `<robot>.<joint>.angle_deg`).
    pub key: Option<String>,
}

/// Drives one joint to `target` (rad): `e = target − q`, stiffness 10, weight 1000.
pub struct JointTarget {
    name: String,
    gains: TaskGains,
    at: Joint,
    /// The angle to reach.
    pub target: f64,
}

impl TaskType for JointTarget {
    const TYPE_NAME: &'static str = "joint_target";
    type Config = Joint;
    fn build(name: &str, at: Joint) -> Result<Self, ConfigError> {
        Ok(Self { name: name.into(), gains: TaskGains::new(1, 10.0, 1000.0), at, target: 0.0 })
    }
}

impl Task for JointTarget {
    task_common!();
    fn dim(&self) -> usize {
        1
    }
    fn update(&mut self, ctx: &QpContext, rows: &mut TaskRows) -> Result<(), UpdateError> {
        let j = joint_at(ctx.robots, &self.at.robot, &self.at.joint)
            .map_err(|m| UpdateError::task(&self.name, m))?;
        rows.error[0] = self.target - ctx.robots[j.robot].q[j.q];
        rows.speed[0] = ctx.robots[j.robot].v[j.v];
        rows.jacobian[(0, ctx.layout.robot(j.robot).start + j.v)] = 1.0;
        Ok(())
    }
}
// guide: end

/// Keeps one joint's speed after each step within `±max_speed` (rad/s).
pub struct JointSpeedCap {
    name: String,
    at: Joint,
    max_speed: f64,
}

impl ConstraintType for JointSpeedCap {
    const TYPE_NAME: &'static str = "joint_speed_cap";
    type Config = Joint;
    fn build(name: &str, at: Joint) -> Result<Self, ConfigError> {
        let Some(max_speed) = at.max_speed.map(|s| *s) else {
            let (owner, key) = (format!("constraint '{name}'"), "max_speed".into());
            return Err(ConfigError { owner, key, message: "missing (required)".into() });
        };
        Ok(Self { name: name.into(), max_speed, at })
    }
}

impl Constraint for JointSpeedCap {
    constraint_common!();
    fn update(&mut self, ctx: &QpContext, rows: &mut ConstraintRows) -> Result<(), UpdateError> {
        let j = joint_at(ctx.robots, &self.at.robot, &self.at.joint)
            .map_err(|m| UpdateError::constraint(&self.name, m))?;
        let (col, v) = (ctx.layout.robot(j.robot).start + j.v, ctx.robots[j.robot].v[j.v]);
        // The next speed is v + dt·a: bound the joint's acceleration variable a.
        rows.bound(col, (-self.max_speed - v) / ctx.dt, (self.max_speed - v) / ctx.dt);
        Ok(())
    }
}

// guide: observer
/// Publishes one joint's measured angle in degrees, as an `f64` (a std type crosses the library boundary; tact's `DVector`s do not).
pub struct JointAngle {
    name: String,
    at: Joint,
}

impl ObserverType for JointAngle {
    const TYPE_NAME: &'static str = "JointAngle";
    type Config = Joint;
    fn build(name: &str, mut at: Joint) -> Result<Self, ConfigError> {
        at.key.get_or_insert_with(|| format!("{}.{}.angle_deg", at.robot, at.joint));
        Ok(Self { name: name.into(), at })
    }
}

impl Observer for JointAngle {
    observer_common!();
    fn run(&mut self, ctl: &mut Controller) -> Result<(), ObserverError> {
        let j = joint_at(&ctl.robots, &self.at.robot, &self.at.joint)
            .map_err(|m| ObserverError::new(&self.name, m))?;
        let degrees = ctl.robots[j.robot].q_measured[j.q].to_degrees();
        publish(&mut ctl.datastore, self.at.key.as_deref().unwrap_or_default(), degrees); // in place after the first
        Ok(())
    }
}
// guide: end

// guide: state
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
#[derive(Default)]
pub struct Waver {
    config: StateConfig,
    /// Its task's name and its datastore key.
    task: String,
    key: String,
    /// The joint's angle at start, the amplitude; steps per swing, swings to make, steps so far.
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
        Ok(Self { config: StateConfig::new(&spec.name), task, key, ..Self::default() })
    }
}

impl State<Controller> for Waver {
    state_common!();
    fn start(&mut self, ctl: &mut Controller) -> Result<(), StateError> {
        let c: WaverConfig = self.config.parse()?;
        let robot = robot_or_first(self.name(), c.robot.as_deref(), ctl)?;
        let j = joint_at(&ctl.robots, &robot, &c.joint).map_err(|m| self.config.failed(m))?;
        (self.centre, self.amplitude, self.steps) = (ctl.robots[j.robot].q[j.q], *c.amplitude, 0);
        (self.swing, self.swings) =
            (pause_steps(*c.period / 2.0, ctl.dt), 2 * u64::from(c.waves.get()));
        info(&format!(
            "{}: waving {} of {robot} {} times (±{} rad)",
            self.name(),
            c.joint,
            c.waves,
            self.amplitude
        ));
        let at = Joint { robot, joint: c.joint, max_speed: None, key: None };
        let task = JointTarget {
            target: self.centre + self.amplitude,
            ..JointTarget::build(&self.task, at).map_err(|e| self.config.failed(e))?
        };
        ctl.add_task(Box::new(task), None).map_err(|e| self.config.failed(e))?;
        publish(&mut ctl.datastore, &self.key, 0.0_f64);
        Ok(())
    }
    fn run(&mut self, ctl: &mut Controller) -> Result<Option<String>, StateError> {
        self.steps += 1;
        let done = self.steps / self.swing;
        if self.steps.is_multiple_of(self.swing) {
            publish(&mut ctl.datastore, &self.key, done as f64);
            // The first swing went up; every later one crosses to the other side.
            let side = if done.is_multiple_of(2) { 1.0 } else { -1.0 };
            let task =
                ctl.task_mut::<JointTarget>(&self.task).map_err(|e| self.config.failed(e))?;
            task.target = self.centre + side * self.amplitude;
        }
        Ok((done >= self.swings).then(|| "OK".into()))
    }
    fn teardown(&mut self, ctl: &mut Controller) {
        let _ = ctl.remove_task(&self.task); // absent only if `start` failed half-way
    }
}
// guide: end

/// The keys of `Crash`.
#[derive(Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct CrashConfig {
    /// What the panic says.
    pub message: String,
}

/// Panics in `run` with its `message`.
pub struct Crash {
    config: StateConfig,
}

impl StateType for Crash {
    const TYPE_NAME: &'static str = "Crash";
    type Config = CrashConfig;
    fn from_spec(spec: &StateSpec<Controller>) -> Result<Self, StateError> {
        Ok(Self { config: StateConfig::new(&spec.name) })
    }
}

impl State<Controller> for Crash {
    state_common!();
    fn run(&mut self, _: &mut Controller) -> Result<Option<String>, StateError> {
        panic!("{}", self.config.parse::<CrashConfig>()?.message)
    }
}

// guide: register
fn register(r: &mut Registrar) {
    r.state::<Waver>();
    r.state::<Crash>();
    r.task::<JointTarget>();
    r.observer::<JointAngle>();
    r.constraint::<JointSpeedCap>();
    info("registered states Waver, Crash, task joint_target, observer JointAngle, constraint joint_speed_cap");
}

export_plugin!(register);
// guide: end
