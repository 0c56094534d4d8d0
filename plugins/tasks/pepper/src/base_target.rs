//! The planar base's pose task (`type = "base_target"`).

use tact_framework::config::{Config, ConfigError};
use tact_framework::model::RootJoint;
use tact_framework::qp::task::{QpContext, Task, TaskGains, TaskRows, UpdateError};
use tact_framework::tasks::read_gains;

/// Drives a planar root to a pose `(x, y, yaw)` in the world: a minimal stand-in for
/// mc_pepper's `body6d` base task (dim weights x, y, yaw).
///
/// The error is the world position error rotated into the base frame, and the yaw error
/// wrapped to (−π, π]; the Jacobian selects the root columns `[vx, vy, ω]`. The frame
/// rotation's `J̇q̇` term is neglected, which is harmless for a pose servo.
#[derive(Clone, Debug)]
pub struct BaseTargetTask {
    name: String,
    robot: String,
    target: [f64; 3],
    gains: TaskGains,
}

impl BaseTargetTask {
    /// A base task on `robot` with target `[x, y, yaw]`, stiffness 3 and weight 1e4.
    pub fn new(name: &str, robot: &str, target: [f64; 3]) -> Self {
        Self {
            name: name.into(),
            robot: robot.into(),
            target,
            gains: TaskGains::new(3, 3.0, 1e4),
        }
    }

    /// Sets stiffness (damping 2√K) and weight.
    pub fn with_gains(mut self, stiffness: f64, weight: f64) -> Self {
        self.gains.set_stiffness(stiffness);
        self.gains.weight = weight;
        self
    }

    /// Sets the target `[x, y, yaw]` (m, m, rad, world).
    pub fn set_target(&mut self, target: [f64; 3]) {
        self.target = target;
    }

    /// The target `[x, y, yaw]`.
    pub fn target(&self) -> [f64; 3] {
        self.target
    }
}

impl Task for BaseTargetTask {
    fn name(&self) -> &str {
        &self.name
    }

    fn type_name(&self) -> &'static str {
        "base_target"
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
        let r = ctx.robot_index(&self.robot).ok_or_else(|| {
            UpdateError::task(&self.name, format!("no robot named '{}'", self.robot))
        })?;
        let robot = &ctx.robots[r];
        if robot.model.root() != RootJoint::Planar {
            return Err(UpdateError::task(
                &self.name,
                format!("robot '{}' does not have a planar root", self.robot),
            ));
        }
        let (x, y, c, s) = (robot.q[0], robot.q[1], robot.q[2], robot.q[3]);
        let (ex, ey) = (self.target[0] - x, self.target[1] - y);
        let yaw_error = (self.target[2] - s.atan2(c) + std::f64::consts::PI)
            .rem_euclid(2.0 * std::f64::consts::PI)
            - std::f64::consts::PI;
        let error = [c * ex + s * ey, -s * ex + c * ey, yaw_error];
        let offset = ctx.layout.robot(r).start;
        for (k, e) in error.into_iter().enumerate() {
            rows.error[k] = e;
            rows.speed[k] = robot.v[k];
        }
        rows.select().extend([offset, offset + 1, offset + 2]);
        Ok(())
    }

    fn reset(&mut self, ctx: &QpContext) -> Result<(), UpdateError> {
        let r = ctx.robot_index(&self.robot).ok_or_else(|| {
            UpdateError::task(&self.name, format!("no robot named '{}'", self.robot))
        })?;
        let q = &ctx.robots[r].q;
        self.target = [q[0], q[1], q[3].atan2(q[2])];
        Ok(())
    }
}

/// A robot from a registered module, with the module's default root.
/// Builds a base task from TOML: `robot`, `target` `[x, y, yaw]` (m, m, rad, world;
/// default the origin), `stiffness` (3), `damping`, `weight` (1e4), `dim_weight` [3].
fn from_config(name: &str, table: &toml::Table) -> Result<Box<dyn Task>, ConfigError> {
    let c = Config::new(format!("task '{name}'"), table);
    c.check_keys(&[
        "type",
        "robot",
        "target",
        "stiffness",
        "damping",
        "weight",
        "dim_weight",
        "completion",
    ])?;
    let target = c.opt_finite_vector3("target")?.unwrap_or_default();
    let mut task = BaseTargetTask::new(name, c.str("robot")?, [target.x, target.y, target.z]);
    read_gains(&c, &mut task.gains)?;
    Ok(Box::new(task))
}

/// Registers the base-target task.
pub(crate) fn register(r: &mut tact_framework::plugin::Registrar) {
    r.task_fn("base_target", from_config);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn config_reads_target_and_gains() {
        let t: toml::Table =
            toml::from_str("robot = \"pepper\"\ntarget = [0.5, -0.2, 1.0]\nweight = 10").unwrap();
        let t = from_config("base", &t).unwrap();
        let t = t.downcast_ref::<BaseTargetTask>().unwrap();
        assert_eq!(t.target(), [0.5, -0.2, 1.0]);
        assert_eq!(t.gains().weight, 10.0);
        // The default stiffness of `BaseTargetTask::new`.
        assert_eq!(t.gains().stiffness.as_slice(), &[3.0; 3]);
        let bad: toml::Table = toml::from_str("robot = \"p\"\ntarget = [1, 2]").unwrap();
        assert_eq!(from_config("base", &bad).err().unwrap().key, "target");
    }
}
