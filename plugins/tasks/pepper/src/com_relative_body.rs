//! The centre of mass relative to a body, in world-aligned axes (mc_pepper's
//! `CoMRelativeBodyTask`).
//!
//! With `c` the robot's centre of mass and `p` the origin of `body`, both in the world:
//!
//! ```text
//! x = c − p                      (world axes; no rotation into the body frame)
//! e = target − x
//! ẋ = (J_com − J_body,lin) q̇
//! J̇q̇ = J̇_com q̇ − J̇_body,lin q̇
//! ```
//!
//! Sign convention: mc_pepper's code is inconsistent here (its actual value is `p − c`, its
//! error `c − p − target`, its constructor's initial target `p − c` and its `reset()`
//! `p + c`). We define the target as the CoM *minus* the body origin, so `target = [0.1,
//! 0, 0]` puts the CoM 10 cm ahead of the body along world x, and `reset` sets the target
//! to the current `c − p`, giving a zero error.

use nalgebra::{DMatrix, DVector, Vector3};
use tact_framework::config::{Config, ConfigError};
use tact_framework::qp::task::{QpContext, Task, TaskGains, TaskRows, UpdateError};
use tact_framework::robot::Robot;
use tact_framework::spatial::Transform;
use tact_framework::tasks::read_gains;

/// Holds `c − p_body` (world axes) at a target; mc_pepper keeps the CoM xy above the base.
#[derive(Clone, Debug)]
pub struct CoMRelativeBodyTask {
    name: String,
    robot: String,
    body: String,
    target: Vector3<f64>,
    gains: TaskGains,
    /// 6 × nv frame Jacobian of the body, kept between steps to avoid an allocation.
    body_jacobian: DMatrix<f64>,
}

/// The CoM relative to frame `frame` of `robot`, `c − p_frame` in world axes (needs fresh
/// kinematics).
pub fn relative_com(robot: &Robot, frame: usize) -> Vector3<f64> {
    robot.com() - robot.frame_pose(frame).translation
}

impl CoMRelativeBodyTask {
    /// The task on `robot` relative to `base_link`, target zero (CoM above the base
    /// origin), mc_pepper's gains: stiffness 3, weight 1e4, dimension weights `[1, 1, 0]`.
    pub fn new(name: &str, robot: &str) -> Self {
        let mut gains = TaskGains::new(3, 3.0, 1e4);
        gains.dim_weight = DVector::from_column_slice(&[1.0, 1.0, 0.0]);
        Self {
            name: name.into(),
            robot: robot.into(),
            body: "base_link".into(),
            target: Vector3::zeros(),
            gains,
            body_jacobian: DMatrix::zeros(6, 0),
        }
    }

    /// Makes the CoM relative to `body` (a frame/link name of the robot).
    pub fn with_body(mut self, body: &str) -> Self {
        self.body = body.into();
        self
    }

    /// Sets the target `c − p_body` (world axes, m).
    pub fn with_target(mut self, target: Vector3<f64>) -> Self {
        self.target = target;
        self
    }

    /// Sets a uniform stiffness (damping 2√K) and the weight.
    pub fn with_gains(mut self, stiffness: f64, weight: f64) -> Self {
        self.gains.set_stiffness(stiffness);
        self.gains.weight = weight;
        self
    }

    /// Sets the per-dimension weights (0 frees a world axis; `[1, 1, 0]` leaves z free).
    pub fn with_dim_weight(mut self, w: Vector3<f64>) -> Self {
        self.gains.dim_weight = DVector::from_column_slice(w.as_slice());
        self
    }

    /// The robot this task acts on.
    pub fn robot(&self) -> &str {
        &self.robot
    }

    /// The body the CoM is expressed relative to.
    pub fn body(&self) -> &str {
        &self.body
    }

    /// The target `c − p_body` (world axes, m).
    pub fn target(&self) -> Vector3<f64> {
        self.target
    }

    /// Sets the target `c − p_body` (world axes, m).
    pub fn set_target(&mut self, target: Vector3<f64>) {
        self.target = target;
    }

    fn resolve<'c>(&self, ctx: &'c QpContext) -> Result<(usize, &'c Robot, usize), UpdateError> {
        let r = ctx.robot_index(&self.robot).ok_or_else(|| {
            UpdateError::task(&self.name, format!("no robot named '{}'", self.robot))
        })?;
        let robot = &ctx.robots[r];
        let frame = robot.frame(&self.body).ok_or_else(|| {
            UpdateError::task(
                &self.name,
                format!(
                    "robot '{}' has no body or frame '{}'",
                    self.robot, self.body
                ),
            )
        })?;
        Ok((r, robot, frame))
    }
}

/// `J̇_com q̇`: the mass-weighted classical acceleration (q̈ = 0) of every body's centre of
/// mass, from the body twists and bias accelerations the kinematics left in `robot.data`.
fn com_bias_acceleration(robot: &Robot) -> Vector3<f64> {
    let model = &robot.model;
    let data = &robot.data;
    let mut sum = Vector3::zeros();
    let mut mass = 0.0;
    for (b, inertia) in model.inertias.iter().enumerate() {
        if inertia.mass == 0.0 {
            continue;
        }
        let (v, a) = (&data.v[b], &data.a[b]);
        let c = &inertia.com;
        // Body-frame twist and acceleration: a_c = a + α × c + ω × (v + ω × c).
        let v_c = v.linear + v.angular.cross(c);
        let a_c = a.linear + a.angular.cross(c) + v.angular.cross(&v_c);
        sum += (data.o_mi[b].rotation * a_c) * inertia.mass;
        mass += inertia.mass;
    }
    if mass > 0.0 {
        sum / mass
    } else {
        sum
    }
}

impl Task for CoMRelativeBodyTask {
    fn name(&self) -> &str {
        &self.name
    }

    fn type_name(&self) -> &'static str {
        "com_relative_body"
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
        let (r, robot, frame) = self.resolve(ctx)?;
        let nv = robot.model.nv;
        let cols = ctx.layout.robot(r);
        if self.body_jacobian.ncols() != nv {
            self.body_jacobian = DMatrix::zeros(6, nv);
        }
        let origin = Transform::identity();
        robot.point_jacobian(frame, &origin, &mut self.body_jacobian);
        let j_com = robot.com_jacobian();
        let x = relative_com(robot, frame);
        let body_bias = robot.point_bias_acceleration(frame, &origin);
        let bias = com_bias_acceleration(robot) - body_bias.fixed_rows::<3>(0);
        for i in 0..3 {
            let mut speed = 0.0;
            for k in 0..nv {
                let jik = j_com[(i, k)] - self.body_jacobian[(i, k)];
                rows.jacobian[(i, cols.start + k)] = jik;
                speed += jik * robot.v[k];
            }
            rows.error[i] = self.target[i] - x[i];
            rows.speed[i] = speed;
            rows.bias[i] = bias[i];
        }
        rows.columns = cols;
        Ok(())
    }

    fn reset(&mut self, ctx: &QpContext) -> Result<(), UpdateError> {
        let (_, robot, frame) = self.resolve(ctx)?;
        if !robot.kinematics_fresh() {
            return Err(UpdateError::task(
                &self.name,
                format!(
                    "robot '{}' kinematics are stale; reset during an update",
                    self.robot
                ),
            ));
        }
        self.target = relative_com(robot, frame);
        Ok(())
    }
}

/// Builds the task from TOML: `robot`, `body` ("base_link"), `target` ([0, 0, 0], m,
/// world axes, `c − p_body`), `stiffness` (3, scalar or [3]), `damping` (2√K, scalar or
/// [3]), `weight` (1e4), `dim_weight` ([1, 1, 0]).
fn from_config(name: &str, table: &toml::Table) -> Result<Box<dyn Task>, ConfigError> {
    let c = Config::new(format!("task '{name}'"), table);
    c.check_keys(&[
        "type",
        "robot",
        "body",
        "target",
        "stiffness",
        "damping",
        "weight",
        "dim_weight",
        "completion",
    ])?;
    let mut task = CoMRelativeBodyTask::new(name, c.str("robot")?);
    if let Some(body) = c.opt_str("body")? {
        task.body = body.to_string();
    }
    if let Some(t) = c.opt_finite_vector3("target")? {
        task.target = t;
    }
    read_gains(&c, &mut task.gains)?;
    Ok(Box::new(task))
}

/// Registers this file's types.
pub(crate) fn register(r: &mut tact_framework::plugin::Registrar) {
    r.task_fn("com_relative_body", from_config);
}

#[cfg(test)]
mod tests {
    use super::*;

    fn table(s: &str) -> toml::Table {
        toml::from_str(s).unwrap()
    }

    #[test]
    fn config_defaults_are_mc_pepper_s() {
        let t = from_config("com", &table("robot = \"pepper\"")).unwrap();
        let t = t.downcast_ref::<CoMRelativeBodyTask>().unwrap();
        assert_eq!(t.body(), "base_link");
        assert_eq!(t.target(), Vector3::zeros());
        assert_eq!(t.gains().weight, 1e4);
        assert_eq!(t.gains().stiffness.as_slice(), &[3.0; 3]);
        assert!((t.gains().damping[0] - 2.0 * 3f64.sqrt()).abs() < 1e-15);
        assert_eq!(t.gains().dim_weight.as_slice(), &[1.0, 1.0, 0.0]);
    }

    #[test]
    fn config_reads_every_key_and_rejects_bad_ones() {
        let t = from_config(
            "com",
            &table(
                "robot = \"pepper\"\nbody = \"Tibia\"\ntarget = [0.01, 0, 0.5]\n\
                 stiffness = [1, 2, 3]\nweight = 100\ndim_weight = 1",
            ),
        )
        .unwrap();
        let t = t.downcast_ref::<CoMRelativeBodyTask>().unwrap();
        assert_eq!(t.body(), "Tibia");
        assert_eq!(t.target(), Vector3::new(0.01, 0.0, 0.5));
        assert_eq!(t.gains().stiffness.as_slice(), &[1.0, 2.0, 3.0]);
        assert_eq!(t.gains().dim_weight.as_slice(), &[1.0; 3]);
        let e = from_config("com", &table("robot = \"p\"\ntarget = [1, 2]"))
            .err()
            .unwrap();
        assert_eq!(e.key, "target");
        let e = from_config("com", &table("robot = \"p\"\ntargte = [1, 2, 3]"))
            .err()
            .unwrap();
        assert!(e.to_string().contains("did you mean `target`"), "{e}");
        let e = from_config("com", &table("robot = \"p\"\nstiffness = -1"))
            .err()
            .unwrap();
        assert_eq!(e.key, "stiffness");
        // The framework's gain ranges apply: 1e18 is above the 1e6 1/s² stiffness cap,
        // 1e9 above the 1e8 weight cap.
        let e = from_config("com", &table("robot = \"p\"\nstiffness = 1e18"))
            .err()
            .unwrap();
        assert_eq!(e.key, "stiffness");
        assert!(e.message.contains("[0, 1e6] 1/s²"), "{e}");
        let e = from_config("com", &table("robot = \"p\"\ndim_weight = [1, 1e9, 0]"))
            .err()
            .unwrap();
        assert_eq!(e.key, "dim_weight[1]");
        assert!(from_config("com", &table("body = \"base_link\"")).is_err());
    }
}
