//! Relative pose of two frames (of one robot, or of two robots of the QP).
//!
//! With `a` the controlled frame and `b` the reference frame (world poses `p_a, R_a`,
//! `p_b, R_b`, `d = p_a − p_b`), the task controls `p = R_bᵀ d` and `R = R_bᵀ R_a`:
//! error `[p* − p; log(R* Rᵀ)]` in `b`'s axes (linear first). Differentiating,
//! `ṗ = R_bᵀ (v_a − v_b − ω_b × d)` and `Ṙ = [ω]× R` with `ω = R_bᵀ (ω_a − ω_b)`, so the
//! Jacobian has a block in each robot's columns (summed when both frames are on one robot):
//! `[R_bᵀ J_va; L R_bᵀ J_ωa]` and `[R_bᵀ (−J_vb + [d]× J_ωb); −L R_bᵀ J_ωb]` with
//! `L = J_r⁻¹(e)`.

use schemars::JsonSchema;
use serde::Deserialize;

use super::common::{
    apply_mask, control_frame, target_pose, ControlFrame, OffsetConfig, OrientationError,
};
use super::frame_target::ControlledPoint;
use crate::config::gains::{GainDefaults, GainsConfig};
use crate::config::typed::{bounds, Num};
use crate::config::ConfigError;
use crate::plugin::TaskType;
use crate::qp::task::{QpContext, Task, TaskGains, TaskRows, UpdateError};
use crate::spatial::{skew, Transform};
use nalgebra::{Matrix3, Vector3};

/// Drives the pose of `frame` expressed in `relative_to` to a target (mc_rtc's
/// `relBody6d`): `e = [p* − p; log(R* Rᵀ)]` in the reference frame's axes, stiffness 2,
/// weight 1000.
#[derive(Clone, Debug)]
pub struct RelativeTransformTask {
    name: String,
    /// The controlled point (its joint selection is the task's).
    point: ControlledPoint,
    /// The reference point.
    reference: ControlledPoint,
    target_position: Option<Vector3<f64>>,
    target_rotation: Option<Matrix3<f64>>,
    gains: TaskGains,
    /// The four 3-row Jacobian blocks and a scratch block, kept between steps.
    blocks: [nalgebra::Matrix3xX<f64>; 5],
}

impl RelativeTransformTask {
    /// Controls `frame` of `robot` relative to `relative_to` of `relative_robot`; the target
    /// is the current relative pose at the first update.
    pub fn new(
        name: &str,
        robot: &str,
        frame: ControlFrame,
        relative_robot: &str,
        relative_to: ControlFrame,
    ) -> Self {
        Self {
            name: name.into(),
            point: ControlledPoint::new(robot, frame),
            reference: ControlledPoint::new(relative_robot, relative_to),
            target_position: None,
            target_rotation: None,
            gains: TaskGains::new(6, 2.0, 1000.0),
            blocks: std::array::from_fn(|_| nalgebra::Matrix3xX::zeros(0)),
        }
    }

    /// Sets stiffness (damping 2√K) and weight.
    pub fn with_gains(mut self, stiffness: f64, weight: f64) -> Self {
        self.gains.set_stiffness(stiffness);
        self.gains.weight = weight;
        self
    }

    /// Offsets of the controlled and of the reference point in their frames.
    pub fn with_offsets(mut self, offset: Transform, relative_offset: Transform) -> Self {
        self.point.set_offset(offset);
        self.reference.set_offset(relative_offset);
        self
    }

    /// Restricts the task to these joints of `robot` (mc_rtc's `selectActiveJoints`); when
    /// both frames are on one robot the selection applies to both.
    pub fn with_joints(mut self, joints: &[&str]) -> Self {
        self.point
            .set_joints(Some(joints.iter().map(|s| s.to_string()).collect()));
        self
    }

    /// The target relative pose (pose of the frame in the reference frame), once known.
    pub fn target(&self) -> Option<Transform> {
        Some(Transform::new(self.target_rotation?, self.target_position?))
    }

    /// Sets the target relative pose.
    pub fn set_target(&mut self, pose: Transform) {
        self.target_position = Some(pose.translation);
        self.target_rotation = Some(pose.rotation);
    }
}

impl Task for RelativeTransformTask {
    crate::task_common!();

    fn dim(&self) -> usize {
        6
    }

    fn update(&mut self, ctx: &QpContext, rows: &mut TaskRows) -> Result<(), UpdateError> {
        let (a, b) = (
            self.point.kinematics(ctx, &self.name)?,
            self.reference.kinematics(ctx, &self.name)?,
        );
        let (ra, rb, a, b) = (a.robot, b.robot, a.point, b.point);
        // On one robot the task's joint selection restricts the reference point's columns
        // too (they are the same variables).
        if ra == rb {
            apply_mask(&mut self.reference.jac, 0, self.point.mask());
        }

        let rbt = b.pose.rotation.transpose();
        let d = a.pose.translation - b.pose.translation;
        let p = rbt * d;
        let r = rbt * a.pose.rotation;
        let tp = *self.target_position.get_or_insert(p);
        let tr = *self.target_rotation.get_or_insert(r);

        let lin = |v: &nalgebra::Vector6<f64>| v.fixed_rows::<3>(0).into_owned();
        let ang = |v: &nalgebra::Vector6<f64>| v.fixed_rows::<3>(3).into_owned();
        let (va, wa, vb, wb) = (lin(&a.twist), ang(&a.twist), lin(&b.twist), ang(&b.twist));
        let (aa, alpha_a, ab, alpha_b) = (lin(&a.bias), ang(&a.bias), lin(&b.bias), ang(&b.bias));

        // Linear part: w = v_a − v_b − ω_b × d and ṗ = R_bᵀ w; its q̈-free derivative is
        // R_bᵀ (a_a − a_b − α_b × d − ω_b × (v_a − v_b) − ω_b × w).
        let w = va - vb - wb.cross(&d);
        let lin_bias = rbt * (aa - ab - alpha_b.cross(&d) - wb.cross(&(va - vb)) - wb.cross(&w));
        // Angular part: ω = R_bᵀ (ω_a − ω_b), ω̇ (q̈ = 0) = R_bᵀ (α_a − α_b − ω_b × (ω_a − ω_b)).
        let omega = rbt * (wa - wb);
        let alpha = rbt * (alpha_a - alpha_b - wb.cross(&(wa - wb)));
        let o = OrientationError::new(&tr, &r, &omega, &alpha);

        rows.reshape(6, ctx.layout.len());
        rows.error.rows_mut(0, 3).copy_from(&(tp - p));
        rows.error.rows_mut(3, 3).copy_from(&o.error);
        rows.speed.rows_mut(0, 3).copy_from(&(rbt * w));
        rows.speed.rows_mut(3, 3).copy_from(&o.speed);
        rows.bias.rows_mut(0, 3).copy_from(&lin_bias);
        rows.bias.rows_mut(3, 3).copy_from(&o.bias);

        let (ca, cb) = (ctx.layout.robot(ra), ctx.layout.robot(rb));
        let lrb = o.l * rbt;
        let (na, nb) = (self.point.jac.ncols(), self.reference.jac.ncols());
        for (k, block) in self.blocks.iter_mut().enumerate() {
            let n = if k < 2 { na } else { nb };
            if block.ncols() != n {
                *block = nalgebra::Matrix3xX::zeros(n);
            }
        }
        let [ja_lin, ja_ang, jb_lin, jb_ang, scratch] = &mut self.blocks;
        // Products into the kept blocks (gemm with β = 0), so that nothing is allocated.
        ja_lin.gemm(1.0, &rbt, &self.point.jac.rows(0, 3), 0.0);
        ja_ang.gemm(1.0, &lrb, &self.point.jac.rows(3, 3), 0.0);
        scratch.gemm(1.0, &skew(&d), &self.reference.jac.rows(3, 3), 0.0);
        *scratch -= self.reference.jac.rows(0, 3);
        jb_lin.gemm(1.0, &rbt, &*scratch, 0.0);
        jb_ang.gemm(-1.0, &lrb, &self.reference.jac.rows(3, 3), 0.0);
        // Add, not copy: on one robot both blocks share the same columns.
        let mut add = |row: usize, start: usize, m: &nalgebra::Matrix3xX<f64>| {
            let mut dst = rows.jacobian.view_mut((row, start), m.shape());
            dst += m;
        };
        add(0, ca.start, ja_lin);
        add(3, ca.start, ja_ang);
        add(0, cb.start, jb_lin);
        add(3, cb.start, jb_ang);
        rows.columns = ca.start.min(cb.start)..ca.end.max(cb.end);
        Ok(())
    }

    fn reset(&mut self, ctx: &QpContext) -> Result<(), UpdateError> {
        self.target_position = None;
        self.target_rotation = None;
        let mut rows = TaskRows::new(6, ctx.layout.len());
        self.update(ctx, &mut rows)
    }
}

/// The keys of a `relative_transform` task.
#[derive(Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RelativeTransformTaskConfig {
    /// The robot whose frame is driven.
    pub robot: String,
    /// The model frame (link) driven; or give `surface`.
    #[serde(default)]
    pub frame: Option<String>,
    /// The robot surface driven (its frame), instead of `frame`.
    #[serde(default)]
    pub surface: Option<String>,
    /// The controlled point in its frame (default: the frame's origin).
    #[serde(default)]
    pub offset: OffsetConfig,
    /// The robot of the reference frame (default: `robot`).
    #[serde(default)]
    pub relative_robot: Option<String>,
    /// The reference model frame; or give `relative_surface`.
    #[serde(default)]
    pub relative_to: Option<String>,
    /// A robot surface as the reference frame, instead of `relative_to`.
    #[serde(default)]
    pub relative_surface: Option<String>,
    /// The reference point in its frame (default: the frame's origin).
    #[serde(default)]
    pub relative_offset: OffsetConfig,
    /// Target position [x, y, z] in the reference frame (m; default: the relative position
    /// at the first update).
    #[serde(default)]
    pub target_position: Option<[Num<bounds::Finite>; 3]>,
    /// Target rotation as roll, pitch, yaw in the reference frame (rad; default: the
    /// relative rotation at the first update).
    #[serde(default)]
    pub target_rpy: Option<[Num<bounds::Finite>; 3]>,
    /// Target rotation as a quaternion [x, y, z, w], instead of `target_rpy`.
    #[serde(default)]
    pub target_quaternion: Option<[Num<bounds::Finite>; 4]>,
    /// The joints of `robot` the task may move (default: all).
    #[serde(default)]
    pub joints: Option<Vec<String>>,
    /// Stiffness, damping, weight and per-dimension weights.
    #[serde(flatten)]
    pub gains: GainsConfig<RelativeTransformTask>,
}

/// mc_rtc's `relBody6d` gains.
impl GainDefaults for RelativeTransformTask {
    const STIFFNESS: f64 = 2.0;
    const WEIGHT: f64 = 1000.0;
}

impl TaskType for RelativeTransformTask {
    const TYPE_NAME: &'static str = "relative_transform";
    type Config = RelativeTransformTaskConfig;

    fn build(name: &str, c: RelativeTransformTaskConfig) -> Result<Self, ConfigError> {
        let owner = format!("task '{name}'");
        let frame = control_frame(
            &owner,
            c.frame.as_deref(),
            c.surface.as_deref(),
            ("frame", "surface"),
        )?;
        let relative_to = control_frame(
            &owner,
            c.relative_to.as_deref(),
            c.relative_surface.as_deref(),
            ("relative_to", "relative_surface"),
        )?;
        let relative_robot = c.relative_robot.as_deref().unwrap_or(&c.robot);
        let mut task =
            RelativeTransformTask::new(name, &c.robot, frame, relative_robot, relative_to)
                .with_offsets(c.offset.transform(), c.relative_offset.transform());
        (task.target_position, task.target_rotation) = target_pose(
            &owner,
            c.target_position.as_ref(),
            c.target_rpy.as_ref(),
            c.target_quaternion.as_ref(),
        )?;
        task.point.set_joints(c.joints);
        task.gains = c.gains.build(&owner, 6)?;
        Ok(task)
    }
}

/// Registers this file's types.
pub(crate) fn register(r: &mut crate::plugin::Registrar) {
    r.task::<RelativeTransformTask>();
}
