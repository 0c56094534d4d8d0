//! Centre-of-mass task.

use super::common::{apply_mask, read_gains, robot_index, JointSelection};
use crate::qp::task::{QpContext, Task, TaskGains, TaskRows, UpdateError};
use crate::robot::Robot;
use nalgebra::{DMatrix, Vector3};

/// Drives a robot's centre of mass to a world point: `e = c* − c`, `ẋ = J_com q̇`.
#[derive(Clone, Debug)]
pub struct CoMTask {
    name: String,
    robot: String,
    target: Option<Vector3<f64>>,
    joints: JointSelection,
    gains: TaskGains,
    jac: DMatrix<f64>,
    /// The joint selection's column mask, kept between steps.
    mask: Vec<bool>,
}

impl CoMTask {
    /// A CoM task on `robot`, target = current CoM at the first update (mc_rtc's defaults:
    /// stiffness 5, weight 100).
    pub fn new(name: &str, robot: &str) -> Self {
        Self {
            name: name.into(),
            robot: robot.into(),
            target: None,
            joints: JointSelection::default(),
            gains: TaskGains::new(3, 5.0, 100.0),
            jac: DMatrix::zeros(0, 0),
            mask: Vec::new(),
        }
    }

    /// Sets stiffness (damping 2√K) and weight.
    pub fn with_gains(mut self, stiffness: f64, weight: f64) -> Self {
        self.gains.set_stiffness(stiffness);
        self.gains.weight = weight;
        self
    }

    /// Restricts the task to these joints (mc_rtc's `selectActiveJoints`).
    pub fn with_joints(mut self, joints: &[&str]) -> Self {
        self.joints.names = Some(joints.iter().map(|s| s.to_string()).collect());
        self
    }

    /// The robot this task acts on.
    pub fn robot(&self) -> &str {
        &self.robot
    }

    /// The target (world frame), once set or resolved.
    pub fn target(&self) -> Option<Vector3<f64>> {
        self.target
    }

    /// Sets the target CoM (world frame).
    pub fn set_target(&mut self, target: Vector3<f64>) {
        self.target = Some(target);
    }

    /// Moves the target by `delta` (mc_rtc's `move_com`); before the first update this
    /// has no effect, as the target is not yet known.
    pub fn move_target(&mut self, delta: Vector3<f64>) {
        if let Some(t) = &mut self.target {
            *t += delta;
        }
    }
}

/// `J̇_com q̇`: the mass-weighted classical acceleration of every body's CoM with q̈ = 0.
pub(crate) fn com_bias(robot: &Robot) -> Vector3<f64> {
    let model = &robot.model;
    let data = &robot.data;
    let mut sum = Vector3::zeros();
    let mut mass = 0.0;
    for (i, y) in model.inertias.iter().enumerate() {
        if y.mass <= 0.0 {
            continue;
        }
        // Body-frame twist and spatial acceleration: the classical acceleration of a
        // body-fixed point p is a + α × p + ω × (v + ω × p).
        let (v, a) = (&data.v[i], &data.a[i]);
        let vp = v.linear + v.angular.cross(&y.com);
        let ap = a.linear + a.angular.cross(&y.com) + v.angular.cross(&vp);
        sum += data.o_mi[i].rotation * ap * y.mass;
        mass += y.mass;
    }
    if mass > 0.0 {
        sum / mass
    } else {
        sum
    }
}

impl Task for CoMTask {
    fn name(&self) -> &str {
        &self.name
    }

    fn type_name(&self) -> &'static str {
        "com"
    }

    fn dim(&self) -> usize {
        3
    }

    fn gains(&self) -> &TaskGains {
        &self.gains
    }

    fn gains_mut(&mut self) -> &mut TaskGains {
        &mut self.gains
    }

    fn update(&mut self, ctx: &QpContext, rows: &mut TaskRows) -> Result<(), UpdateError> {
        let r = robot_index(ctx, &self.robot, &self.name)?;
        let robot = &ctx.robots[r];
        if robot.model.total_mass() <= 0.0 {
            return Err(UpdateError::task(
                &self.name,
                format!("robot '{}' has no mass", self.robot),
            ));
        }
        let com = robot.com();
        let target = *self.target.get_or_insert(com);
        let cols = ctx.layout.robot(r);
        rows.reshape(3, ctx.layout.len());
        let jcom = robot.com_jacobian();
        let v = &robot.v;
        rows.error.copy_from(&(target - com));
        rows.speed.copy_from(&(jcom * v));
        rows.bias.copy_from(&com_bias(robot));
        let masked = self.joints.mask_into(robot, &self.name, &mut self.mask)?;
        if self.jac.shape() != (3, jcom.ncols()) {
            self.jac = DMatrix::zeros(3, jcom.ncols());
        }
        self.jac.copy_from(jcom);
        apply_mask(&mut self.jac, 0, masked.then_some(&self.mask[..]));
        rows.jacobian
            .view_mut((0, cols.start), (3, cols.len()))
            .copy_from(&self.jac);
        rows.columns = cols;
        Ok(())
    }

    fn reset(&mut self, ctx: &QpContext) -> Result<(), UpdateError> {
        let r = robot_index(ctx, &self.robot, &self.name)?;
        self.target = Some(ctx.robots[r].com());
        Ok(())
    }
}

/// Builds a CoM task from TOML: `robot`, `target` [3] (default: current CoM),
/// `stiffness` (5, scalar or [3]), `damping`, `weight` (100), `dim_weight` [3], `joints`.
fn from_config(
    name: &str,
    table: &toml::Table,
) -> Result<Box<dyn Task>, crate::config::ConfigError> {
    let c = crate::config::Config::new(format!("task '{name}'"), table);
    c.check_keys(&[
        "type",
        "robot",
        "target",
        "stiffness",
        "damping",
        "weight",
        "dim_weight",
        "joints",
        "completion",
    ])?;
    let mut task = CoMTask::new(name, c.str("robot")?);
    read_gains(&c, &mut task.gains)?;
    task.target = c.opt_finite_vector3("target")?;
    task.joints.names = c.opt_string_list("joints")?;
    Ok(Box::new(task))
}

/// Registers this file's types.
pub(crate) fn register(r: &mut crate::plugin::Registrar) {
    r.task_fn("com", from_config);
}
