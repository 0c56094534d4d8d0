//! End-effector tasks on one frame of one robot: full pose, position, orientation.
//!
//! Conventions (world frame, linear first):
//! - position error `p* − p`, speed `ṗ`, Jacobian the world-aligned point Jacobian;
//! - orientation error `e = log(R* Rᵀ)` (a world-frame rotation vector), speed
//!   `J_r⁻¹(e) ω` and Jacobian `J_r⁻¹(e) J_ω`: the exact derivative of `−e`, which equals
//!   mc_rtc's `J_ω` at zero error (`J_r⁻¹(0) = I`);
//! - transform error `[p* − p; log(R* Rᵀ)]`.

use super::common::{
    apply_mask, point_kinematics, read_control_frame, read_gains, read_target_pose, robot_index,
    ControlFrame, JointSelection, OrientationError, PointKinematics,
};
use crate::config::{Config, ConfigError};
use crate::qp::task::{QpContext, Task, TaskGains, TaskRows, UpdateError};
use crate::spatial::Transform;
use nalgebra::{DMatrix, Matrix3, Vector3};

/// Which part of the pose a [`FrameTarget`] controls.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Part {
    /// Position and orientation (6-D).
    Pose,
    /// Position only.
    Position,
    /// Orientation only.
    Orientation,
}

/// The shared state of the end-effector tasks: the controlled frame and its target.
#[derive(Clone, Debug)]
pub(crate) struct FrameTarget {
    pub robot: String,
    pub frame: ControlFrame,
    pub offset: Transform,
    pub joints: JointSelection,
    pub target_position: Option<Vector3<f64>>,
    pub target_rotation: Option<Matrix3<f64>>,
    jac: DMatrix<f64>,
    /// The joint selection's column mask, kept between steps.
    mask: Vec<bool>,
}

/// What [`FrameTarget::kinematics`] computed: robot index and point kinematics.
pub(crate) struct FrameState {
    pub robot: usize,
    pub point: PointKinematics,
}

impl FrameTarget {
    pub fn new(robot: &str, frame: ControlFrame) -> Self {
        Self {
            robot: robot.into(),
            frame,
            offset: Transform::identity(),
            joints: JointSelection::default(),
            target_position: None,
            target_rotation: None,
            jac: DMatrix::zeros(0, 0),
            mask: Vec::new(),
        }
    }

    /// Kinematics of the controlled point (its Jacobian in `self.jac`); unset targets
    /// become the current pose.
    pub fn kinematics(&mut self, ctx: &QpContext, task: &str) -> Result<FrameState, UpdateError> {
        let r = robot_index(ctx, &self.robot, task)?;
        let robot = &ctx.robots[r];
        let (frame, offset) = self.frame.resolve(robot, &self.offset, task)?;
        let point = point_kinematics(robot, frame, &offset, &mut self.jac);
        let masked = self.joints.mask_into(robot, task, &mut self.mask)?;
        apply_mask(&mut self.jac, 0, masked.then_some(&self.mask[..]));
        self.target_position.get_or_insert(point.pose.translation);
        self.target_rotation.get_or_insert(point.pose.rotation);
        Ok(FrameState { robot: r, point })
    }

    /// Sets the targets to the current pose.
    pub fn reset(&mut self, ctx: &QpContext, task: &str) -> Result<(), UpdateError> {
        self.target_position = None;
        self.target_rotation = None;
        self.kinematics(ctx, task).map(|_| ())
    }

    /// The target pose, where known.
    pub fn target(&self) -> Option<Transform> {
        Some(Transform::new(self.target_rotation?, self.target_position?))
    }

    /// Writes the rows of `part` (error, speed, Jacobian, bias) for the current state.
    pub fn write(
        &mut self,
        ctx: &QpContext,
        task: &str,
        part: Part,
        rows: &mut TaskRows,
    ) -> Result<(), UpdateError> {
        let s = self.kinematics(ctx, task)?;
        let (tp, tr) = (
            self.target_position.unwrap_or(s.point.pose.translation),
            self.target_rotation.unwrap_or(s.point.pose.rotation),
        );
        let cols = ctx.layout.robot(s.robot);
        let nv = cols.len();
        let dim = if part == Part::Pose { 6 } else { 3 };
        rows.reshape(dim, ctx.layout.len());
        let mut row = 0;
        if part != Part::Orientation {
            rows.error
                .rows_mut(0, 3)
                .copy_from(&(tp - s.point.pose.translation));
            rows.speed
                .rows_mut(0, 3)
                .copy_from(&s.point.twist.fixed_rows::<3>(0));
            rows.bias
                .rows_mut(0, 3)
                .copy_from(&s.point.bias.fixed_rows::<3>(0));
            rows.jacobian
                .view_mut((0, cols.start), (3, nv))
                .copy_from(&self.jac.rows(0, 3));
            row = 3;
        }
        if part != Part::Position {
            let o = OrientationError::new(
                &tr,
                &s.point.pose.rotation,
                &s.point.twist.fixed_rows::<3>(3).into_owned(),
                &s.point.bias.fixed_rows::<3>(3).into_owned(),
            );
            rows.error.rows_mut(row, 3).copy_from(&o.error);
            rows.speed.rows_mut(row, 3).copy_from(&o.speed);
            rows.bias.rows_mut(row, 3).copy_from(&o.bias);
            // L J_ω straight into the rows (gemm with β = 0: no temporary).
            rows.jacobian.view_mut((row, cols.start), (3, nv)).gemm(
                1.0,
                &o.l,
                &self.jac.rows(3, 3),
                0.0,
            );
        }
        rows.columns = cols;
        Ok(())
    }

    /// Reads `frame`/`surface`, `offset`, targets and `joints`.
    pub fn from_config(c: &Config) -> Result<Self, ConfigError> {
        let (frame, offset) = read_control_frame(c, "frame", "surface", "offset")?;
        let mut t = FrameTarget::new(c.str("robot")?, frame);
        t.offset = offset;
        let (p, r) = read_target_pose(c)?;
        t.target_position = p;
        t.target_rotation = r;
        t.joints.names = c.opt_string_list("joints")?;
        Ok(t)
    }
}

/// Keys accepted by the end-effector task factories.
const KEYS: &[&str] = &[
    "type",
    "robot",
    "frame",
    "surface",
    "offset",
    "target_position",
    "target_rpy",
    "target_quaternion",
    "stiffness",
    "damping",
    "weight",
    "dim_weight",
    "joints",
    "completion",
];

macro_rules! frame_task {
    ($(#[$doc:meta])* $ty:ident, $type_name:literal, $part:expr, $dim:literal, $k:literal, $w:literal, $factory:ident) => {
        $(#[$doc])*
        #[derive(Clone, Debug)]
        pub struct $ty {
            name: String,
            target: FrameTarget,
            gains: TaskGains,
        }

        impl $ty {
            /// A task on `frame` of `robot`, target = current pose at the first update.
            pub fn new(name: &str, robot: &str, frame: ControlFrame) -> Self {
                Self {
                    name: name.into(),
                    target: FrameTarget::new(robot, frame),
                    gains: TaskGains::new($dim, $k, $w),
                }
            }

            /// Sets stiffness (damping 2√K) and weight.
            pub fn with_gains(mut self, stiffness: f64, weight: f64) -> Self {
                self.gains.set_stiffness(stiffness);
                self.gains.weight = weight;
                self
            }

            /// Controls the point at `offset` in the control frame instead of its origin.
            pub fn with_offset(mut self, offset: Transform) -> Self {
                self.target.offset = offset;
                self
            }

            /// Restricts the task to these joints (mc_rtc's `selectActiveJoints`).
            pub fn with_joints(mut self, joints: &[&str]) -> Self {
                self.target.joints.names = Some(joints.iter().map(|s| s.to_string()).collect());
                self
            }

            /// The robot this task acts on.
            pub fn robot(&self) -> &str {
                &self.target.robot
            }

            /// The target pose (world), once set or resolved.
            pub fn target(&self) -> Option<Transform> {
                self.target.target()
            }

            /// Sets the target position (world).
            pub fn set_target_position(&mut self, p: Vector3<f64>) {
                self.target.target_position = Some(p);
            }

            /// Sets the target orientation (world).
            pub fn set_target_rotation(&mut self, r: Matrix3<f64>) {
                self.target.target_rotation = Some(r);
            }

            /// Sets the target pose (world).
            pub fn set_target(&mut self, pose: Transform) {
                self.target.target_position = Some(pose.translation);
                self.target.target_rotation = Some(pose.rotation);
            }
        }

        impl Task for $ty {
            fn name(&self) -> &str {
                &self.name
            }

            fn type_name(&self) -> &'static str {
                $type_name
            }

            fn dim(&self) -> usize {
                $dim
            }

            fn gains(&self) -> &TaskGains {
                &self.gains
            }

            fn gains_mut(&mut self) -> &mut TaskGains {
                &mut self.gains
            }

            fn update(&mut self, ctx: &QpContext, rows: &mut TaskRows) -> Result<(), UpdateError> {
                self.target.write(ctx, &self.name, $part, rows)
            }

            fn reset(&mut self, ctx: &QpContext) -> Result<(), UpdateError> {
                self.target.reset(ctx, &self.name)
            }
        }

        fn $factory(name: &str, table: &toml::Table) -> Result<Box<dyn Task>, ConfigError> {
            let c = Config::new(format!("task '{name}'"), table);
            c.check_keys(KEYS)?;
            let mut task = $ty {
                name: name.into(),
                target: FrameTarget::from_config(&c)?,
                gains: TaskGains::new($dim, $k, $w),
            };
            read_gains(&c, &mut task.gains)?;
            Ok(Box::new(task))
        }

    };
}

frame_task!(
    /// Drives a frame's pose to a world target: `e = (p* − p, log(R* Rᵀ))` (linear first),
    /// stiffness 2, weight 1000 (mc_rtc's `body6d`). TOML: `robot`, `frame` or `surface`,
    /// `offset {xyz, rpy}`, `target_position`, `target_rpy` or `target_quaternion`
    /// `[x, y, z, w]`, `stiffness`, `damping`, `weight`, `dim_weight` (6 numbers), `joints`.
    TransformTask, "transform", Part::Pose, 6, 2.0, 1000.0, transform_from_config
);

frame_task!(
    /// Drives a frame's origin (or offset point) to a world point: `e = p* − p`,
    /// stiffness 2, weight 500. TOML keys as for `transform` (`dim_weight` of 3 numbers).
    PositionTask, "position", Part::Position, 3, 2.0, 500.0, position_from_config
);

frame_task!(
    /// Drives a frame's orientation to a world target: `e = log(R* Rᵀ)` (world axes),
    /// stiffness 2, weight 500. TOML keys as for `transform` (`dim_weight` of 3 numbers).
    OrientationTask, "orientation", Part::Orientation, 3, 2.0, 500.0, orientation_from_config
);

/// Registers this file's types.
pub(crate) fn register(r: &mut crate::plugin::Registrar) {
    r.task_fn("transform", transform_from_config);
    r.task_fn("position", position_from_config);
    r.task_fn("orientation", orientation_from_config);
}
