//! Relative pose of two frames (of one robot, or of two robots of the QP).
//!
//! With `a` the controlled frame and `b` the reference frame (world poses `p_a, R_a`,
//! `p_b, R_b`, `d = p_a − p_b`), the task controls `p = R_bᵀ d` and `R = R_bᵀ R_a`:
//! error `[p* − p; log(R* Rᵀ)]` in `b`'s axes (linear first). Differentiating,
//! `ṗ = R_bᵀ (v_a − v_b − ω_b × d)` and `Ṙ = [ω]× R` with `ω = R_bᵀ (ω_a − ω_b)`, so the
//! Jacobian has a block in each robot's columns (summed when both frames are on one robot):
//! `[R_bᵀ J_va; L R_bᵀ J_ωa]` and `[R_bᵀ (−J_vb + [d]× J_ωb); −L R_bᵀ J_ωb]` with
//! `L = J_r⁻¹(e)`.

use super::common::{
    apply_mask, point_kinematics, read_control_frame, read_gains, read_target_pose, robot_index,
    ControlFrame, JointSelection, OrientationError,
};
use crate::config::{Config, ConfigError};
use crate::qp::task::{QpContext, Task, TaskGains, TaskRows, UpdateError};
use crate::spatial::{skew, Transform};
use nalgebra::{DMatrix, Matrix3, Vector3};

/// Drives the pose of `frame` expressed in `relative_to` to a target (mc_rtc's
/// `relBody6d`): `e = [p* − p; log(R* Rᵀ)]` in the reference frame's axes, stiffness 2,
/// weight 1000.
#[derive(Clone, Debug)]
pub struct RelativeTransformTask {
    name: String,
    robot: String,
    frame: ControlFrame,
    offset: Transform,
    relative_robot: String,
    relative_to: ControlFrame,
    relative_offset: Transform,
    joints: JointSelection,
    target_position: Option<Vector3<f64>>,
    target_rotation: Option<Matrix3<f64>>,
    gains: TaskGains,
    jac_a: DMatrix<f64>,
    jac_b: DMatrix<f64>,
    /// The four 3-row Jacobian blocks and a scratch block, kept between steps.
    blocks: [nalgebra::Matrix3xX<f64>; 5],
    /// The joint selection's column mask, kept between steps.
    mask: Vec<bool>,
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
            robot: robot.into(),
            frame,
            offset: Transform::identity(),
            relative_robot: relative_robot.into(),
            relative_to,
            relative_offset: Transform::identity(),
            joints: JointSelection::default(),
            target_position: None,
            target_rotation: None,
            gains: TaskGains::new(6, 2.0, 1000.0),
            jac_a: DMatrix::zeros(0, 0),
            jac_b: DMatrix::zeros(0, 0),
            blocks: std::array::from_fn(|_| nalgebra::Matrix3xX::zeros(0)),
            mask: Vec::new(),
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
        self.offset = offset;
        self.relative_offset = relative_offset;
        self
    }

    /// Restricts the task to these joints of `robot` (mc_rtc's `selectActiveJoints`); when
    /// both frames are on one robot the selection applies to both.
    pub fn with_joints(mut self, joints: &[&str]) -> Self {
        self.joints.names = Some(joints.iter().map(|s| s.to_string()).collect());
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
    fn name(&self) -> &str {
        &self.name
    }

    fn type_name(&self) -> &'static str {
        "relative_transform"
    }

    fn dim(&self) -> usize {
        6
    }

    fn gains(&self) -> &TaskGains {
        &self.gains
    }

    fn gains_mut(&mut self) -> &mut TaskGains {
        &mut self.gains
    }

    fn update(&mut self, ctx: &QpContext, rows: &mut TaskRows) -> Result<(), UpdateError> {
        let ra = robot_index(ctx, &self.robot, &self.name)?;
        let rb = robot_index(ctx, &self.relative_robot, &self.name)?;
        let (robot_a, robot_b) = (&ctx.robots[ra], &ctx.robots[rb]);
        let (fa, oa) = self.frame.resolve(robot_a, &self.offset, &self.name)?;
        let (fb, ob) = self
            .relative_to
            .resolve(robot_b, &self.relative_offset, &self.name)?;
        let a = point_kinematics(robot_a, fa, &oa, &mut self.jac_a);
        let b = point_kinematics(robot_b, fb, &ob, &mut self.jac_b);
        let masked = self.joints.mask_into(robot_a, &self.name, &mut self.mask)?;
        let mask = masked.then_some(&self.mask[..]);
        apply_mask(&mut self.jac_a, 0, mask);
        if ra == rb {
            apply_mask(&mut self.jac_b, 0, mask);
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
        let (na, nb) = (self.jac_a.ncols(), self.jac_b.ncols());
        for (k, block) in self.blocks.iter_mut().enumerate() {
            let n = if k < 2 { na } else { nb };
            if block.ncols() != n {
                *block = nalgebra::Matrix3xX::zeros(n);
            }
        }
        let [ja_lin, ja_ang, jb_lin, jb_ang, scratch] = &mut self.blocks;
        // Products into the kept blocks (gemm with β = 0), so that nothing is allocated.
        ja_lin.gemm(1.0, &rbt, &self.jac_a.rows(0, 3), 0.0);
        ja_ang.gemm(1.0, &lrb, &self.jac_a.rows(3, 3), 0.0);
        scratch.gemm(1.0, &skew(&d), &self.jac_b.rows(3, 3), 0.0);
        *scratch -= self.jac_b.rows(0, 3);
        jb_lin.gemm(1.0, &rbt, &*scratch, 0.0);
        jb_ang.gemm(-1.0, &lrb, &self.jac_b.rows(3, 3), 0.0);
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

/// Builds a relative transform task from TOML: `robot`, `frame` or `surface`, `offset`,
/// `relative_robot` (default `robot`), `relative_to` (frame) or `relative_surface`,
/// `relative_offset`, `target_position`, `target_rpy` or `target_quaternion` (in the
/// reference frame; default: current), `stiffness` (2), `damping`, `weight` (1000),
/// `dim_weight` [6], `joints`.
fn from_config(name: &str, table: &toml::Table) -> Result<Box<dyn Task>, ConfigError> {
    let c = Config::new(format!("task '{name}'"), table);
    c.check_keys(&[
        "type",
        "robot",
        "frame",
        "surface",
        "offset",
        "relative_robot",
        "relative_to",
        "relative_surface",
        "relative_offset",
        "target_position",
        "target_rpy",
        "target_quaternion",
        "stiffness",
        "damping",
        "weight",
        "dim_weight",
        "joints",
        "completion",
    ])?;
    let robot = c.str("robot")?;
    let (frame, offset) = read_control_frame(&c, "frame", "surface", "offset")?;
    let (relative_to, relative_offset) =
        read_control_frame(&c, "relative_to", "relative_surface", "relative_offset")?;
    let relative_robot = c.opt_str("relative_robot")?.unwrap_or(robot);
    let mut task = RelativeTransformTask::new(name, robot, frame, relative_robot, relative_to)
        .with_offsets(offset, relative_offset);
    let (p, r) = read_target_pose(&c)?;
    task.target_position = p;
    task.target_rotation = r;
    task.joints.names = c.opt_string_list("joints")?;
    read_gains(&c, &mut task.gains)?;
    Ok(Box::new(task))
}

/// Registers this file's types.
pub(crate) fn register(r: &mut crate::plugin::Registrar) {
    r.task_fn("relative_transform", from_config);
}
