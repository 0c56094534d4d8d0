//! Position-based visual servoing (SPEC eq. 4.2–4.3, mc_rtc's `PositionBasedVisServoTask`).
//!
//! Every iteration the user feeds `X_t_s`, the pose of the controlled frame `s` in the target
//! frame `t` (`p_t = R_ts p_s + t_ts`), typically measured by a camera. The task drives it to
//! the identity. Our convention, linear first: `e = −[t_ts; θu]` with `θu = log R_ts`.
//! (mc_rtc orders the same quantities angular first.) With the twist `(v_s, ω_s)` of `s` in
//! its own axes and the target fixed in the world, `ṫ_ts = R_ts v_s` and
//! `d(θu)/dt = J_r⁻¹(θu) ω_s = L_ω R_ts ω_s` where
//! `L_ω = I − θ/2 [u]× + (1 − sinc θ / sinc²(θ/2)) [u]×²` is the pose Jacobian of θu, so
//! `J = [R_ts R_sᵀ J_v; J_r⁻¹(θu) R_sᵀ J_ω]` with `J_v, J_ω` the world point Jacobian.
//!
//! A planar base is driven by masking the other dimensions: `dim_weight = [1, 1, 0, 0, 0, 1]`
//! keeps x, y (linear) and the rotation about z.

use schemars::JsonSchema;
use serde::Deserialize;

use super::common::{
    control_frame, log_jacobian, log_jacobian_dot, rotation_log, ControlFrame, OffsetConfig,
};
use super::frame_target::ControlledPoint;
use crate::config::gains::{GainDefaults, GainsConfig};
use crate::config::ConfigError;
use crate::plugin::TaskType;
use crate::qp::task::{QpContext, Task, TaskGains, TaskRows, UpdateError};
use crate::spatial::Transform;

/// Drives a frame to a target pose given relative to it (PBVS): `e = −[t_ts; log R_ts]`
/// from the fed `X_t_s`, stiffness 2, weight 500.
#[derive(Clone, Debug)]
pub struct PbvsTask {
    name: String,
    /// The controlled point.
    point: ControlledPoint,
    measurement: Option<Transform>,
    gains: TaskGains,
}

impl PbvsTask {
    /// A PBVS task on `frame` of `robot`; it does nothing until the first
    /// [`PbvsTask::set_error`].
    pub fn new(name: &str, robot: &str, frame: ControlFrame) -> Self {
        Self {
            name: name.into(),
            point: ControlledPoint::new(robot, frame),
            measurement: None,
            gains: TaskGains::new(6, 2.0, 500.0),
        }
    }

    /// Sets stiffness (damping 2√K) and weight.
    pub fn with_gains(mut self, stiffness: f64, weight: f64) -> Self {
        self.gains.set_stiffness(stiffness);
        self.gains.weight = weight;
        self
    }

    /// Controls the point at `offset` in the frame.
    pub fn with_offset(mut self, offset: Transform) -> Self {
        self.point.set_offset(offset);
        self
    }

    /// Restricts the task to these joints (mc_rtc's `selectActiveJoints`).
    pub fn with_joints(mut self, joints: &[&str]) -> Self {
        self.point
            .set_joints(Some(joints.iter().map(|s| s.to_string()).collect()));
        self
    }

    /// Feeds this iteration's `X_t_s`: the pose of the controlled frame in the target frame
    /// (mc_rtc's `error(X_t_s)`); kept until the next call.
    pub fn set_error(&mut self, x_t_s: Transform) {
        self.measurement = Some(x_t_s);
    }

    /// The last fed `X_t_s`.
    pub fn measurement(&self) -> Option<Transform> {
        self.measurement
    }
}

impl Task for PbvsTask {
    crate::task_common!();

    fn dim(&self) -> usize {
        6
    }

    fn update(&mut self, ctx: &QpContext, rows: &mut TaskRows) -> Result<(), UpdateError> {
        let r = self.point.resolve(ctx, &self.name)?;
        let cols = ctx.layout.robot(r);
        rows.reshape(6, ctx.layout.len());
        rows.columns = cols.clone();
        let Some(x) = self.measurement else {
            // No measurement yet: zero rows, the task neither pulls nor reports an error.
            return Ok(());
        };
        let s = self.point.kinematics(ctx, &self.name)?.point;

        let rst = s.pose.rotation.transpose();
        let (v, w) = (
            s.twist.fixed_rows::<3>(0).into_owned(),
            s.twist.fixed_rows::<3>(3).into_owned(),
        );
        let (a, alpha) = (
            s.bias.fixed_rows::<3>(0).into_owned(),
            s.bias.fixed_rows::<3>(3).into_owned(),
        );
        let (vs, ws) = (rst * v, rst * w);
        let theta_u = rotation_log(&x.rotation);
        let l = log_jacobian(&theta_u);
        let lin_map = x.rotation * rst;
        let speed_ang = l * ws;

        rows.error.rows_mut(0, 3).copy_from(&(-x.translation));
        rows.error.rows_mut(3, 3).copy_from(&(-theta_u));
        rows.speed.rows_mut(0, 3).copy_from(&(x.rotation * vs));
        rows.speed.rows_mut(3, 3).copy_from(&speed_ang);
        // With the target fixed in the world R_ts R_sᵀ is constant, so the linear bias is
        // R_ts R_sᵀ a; the angular one is L̇ ω_s + L R_sᵀ α (ω_s × ω_s vanishes).
        rows.bias.rows_mut(0, 3).copy_from(&(lin_map * a));
        let l_dot = log_jacobian_dot(&theta_u, &speed_ang);
        rows.bias
            .rows_mut(3, 3)
            .copy_from(&(l_dot * ws + l * rst * alpha));
        // [R_ts R_sᵀ J_v; L R_sᵀ J_ω], a column at a time: no 3 × nv temporaries per step.
        let ang_map = l * rst;
        for (k, c) in cols.enumerate() {
            let j_lin = lin_map * self.point.jac.fixed_view::<3, 1>(0, k);
            let j_ang = ang_map * self.point.jac.fixed_view::<3, 1>(3, k);
            for i in 0..3 {
                rows.jacobian[(i, c)] = j_lin[i];
                rows.jacobian[(i + 3, c)] = j_ang[i];
            }
        }
        Ok(())
    }

    fn reset(&mut self, _ctx: &QpContext) -> Result<(), UpdateError> {
        // The target is only known through the measurement: forget it (error zero).
        self.measurement = None;
        Ok(())
    }
}

/// The keys of a `pbvs` task; the error transform is fed at run time.
#[derive(Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct PbvsTaskConfig {
    /// The robot whose frame is driven.
    pub robot: String,
    /// The model frame (link) driven; or give `surface`.
    #[serde(default)]
    pub frame: Option<String>,
    /// The robot surface driven (its frame), instead of `frame`.
    #[serde(default)]
    pub surface: Option<String>,
    /// The controlled point in the control frame (default: its origin).
    #[serde(default)]
    pub offset: OffsetConfig,
    /// The joints the task may move (default: all).
    #[serde(default)]
    pub joints: Option<Vec<String>>,
    /// Stiffness, damping, weight and per-dimension weights (6, linear first:
    /// `dim_weight = [1, 1, 0, 0, 0, 1]` for a planar base).
    #[serde(flatten)]
    pub gains: GainsConfig<PbvsTask>,
}

/// mc_rtc's PBVS task gains.
impl GainDefaults for PbvsTask {
    const STIFFNESS: f64 = 2.0;
    const WEIGHT: f64 = 500.0;
}

impl TaskType for PbvsTask {
    const TYPE_NAME: &'static str = "pbvs";
    type Config = PbvsTaskConfig;

    fn build(name: &str, c: PbvsTaskConfig) -> Result<Self, ConfigError> {
        let owner = format!("task '{name}'");
        let frame = control_frame(
            &owner,
            c.frame.as_deref(),
            c.surface.as_deref(),
            ("frame", "surface"),
        )?;
        let mut task = PbvsTask::new(name, &c.robot, frame).with_offset(c.offset.transform());
        task.point.set_joints(c.joints);
        task.gains = c.gains.build(&owner, 6)?;
        Ok(task)
    }
}

/// Registers this file's types.
pub(crate) fn register(r: &mut crate::plugin::Registrar) {
    r.task::<PbvsTask>();
}
