//! End-effector tasks on one frame of one robot: full pose, position, orientation.
//!
//! Conventions (world frame, linear first):
//! - position error `p* − p`, speed `ṗ`, Jacobian the world-aligned point Jacobian;
//! - orientation error `e = log(R* Rᵀ)` (a world-frame rotation vector), speed
//!   `J_r⁻¹(e) ω` and Jacobian `J_r⁻¹(e) J_ω`: the exact derivative of `−e`, which equals
//!   mc_rtc's `J_ω` at zero error (`J_r⁻¹(0) = I`);
//! - transform error `[p* − p; log(R* Rᵀ)]`.

use schemars::JsonSchema;
use serde::Deserialize;

use super::common::{control_frame, target_pose, ControlFrame, OffsetConfig, OrientationError};
use super::frame_target::{ControlledPoint, PointState};
use crate::config::gains::{GainDefaults, GainsConfig};
use crate::config::typed::{bounds, Num};
use crate::config::ConfigError;
use crate::plugin::TaskType;
use crate::qp::task::{QpContext, Task, TaskGains, TaskRows, UpdateError};
use crate::spatial::Transform;
use nalgebra::{Matrix3, Vector3};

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
    /// The controlled point.
    pub point: ControlledPoint,
    pub target_position: Option<Vector3<f64>>,
    pub target_rotation: Option<Matrix3<f64>>,
}

impl FrameTarget {
    pub fn new(robot: &str, frame: ControlFrame) -> Self {
        Self {
            point: ControlledPoint::new(robot, frame),
            target_position: None,
            target_rotation: None,
        }
    }

    /// Sets the controlled point's offset in the control frame.
    pub fn set_offset(&mut self, offset: Transform) {
        self.point.set_offset(offset);
    }

    /// Restricts the task to these joints (`None`: all).
    pub fn set_joints(&mut self, names: Option<Vec<String>>) {
        self.point.set_joints(names);
    }

    /// Kinematics of the controlled point (its Jacobian in `self.point.jac`); unset
    /// targets become the current pose.
    pub fn kinematics(&mut self, ctx: &QpContext, task: &str) -> Result<PointState, UpdateError> {
        let s = self.point.kinematics(ctx, task)?;
        self.target_position.get_or_insert(s.point.pose.translation);
        self.target_rotation.get_or_insert(s.point.pose.rotation);
        Ok(s)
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
                .copy_from(&self.point.jac.rows(0, 3));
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
                &self.point.jac.rows(3, 3),
                0.0,
            );
        }
        rows.columns = cols;
        Ok(())
    }

    /// The frame target of `c` (errors on behalf of `owner`).
    pub fn from_config<D: GainDefaults>(
        owner: &str,
        c: &FrameTaskConfig<D>,
    ) -> Result<Self, ConfigError> {
        let frame = control_frame(
            owner,
            c.frame.as_deref(),
            c.surface.as_deref(),
            ("frame", "surface"),
        )?;
        let mut t = FrameTarget::new(&c.robot, frame);
        t.point.set_offset(c.offset.transform());
        (t.target_position, t.target_rotation) = target_pose(
            owner,
            c.target_position.as_ref(),
            c.target_rpy.as_ref(),
            c.target_quaternion.as_ref(),
        )?;
        t.point.set_joints(c.joints.clone());
        Ok(t)
    }
}

/// The keys of the `transform`, `position` and `orientation` tasks (`D` gives the type's
/// default gains); `admittance` adds its own to these.
#[derive(Deserialize, JsonSchema)]
#[serde(bound = "")]
#[schemars(bound = "D: GainDefaults")]
pub struct FrameTaskConfig<D: GainDefaults> {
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
    /// Target position [x, y, z] in the world (m; default: the position at the first
    /// update).
    #[serde(default)]
    pub target_position: Option<[Num<bounds::Finite>; 3]>,
    /// Target rotation as world roll, pitch, yaw (rad; default: the rotation at the first
    /// update).
    #[serde(default)]
    pub target_rpy: Option<[Num<bounds::Finite>; 3]>,
    /// Target rotation as a quaternion [x, y, z, w], instead of `target_rpy`.
    #[serde(default)]
    pub target_quaternion: Option<[Num<bounds::Finite>; 4]>,
    /// The joints the task may move (mc_rtc's `selectActiveJoints`; default: all).
    #[serde(default)]
    pub joints: Option<Vec<String>>,
    /// Stiffness, damping, weight and per-dimension weights.
    #[serde(flatten)]
    pub gains: GainsConfig<D>,
}

macro_rules! frame_task {
    ($(#[$doc:meta])* $ty:ident, $type_name:literal, $part:expr, $dim:literal, $k:literal, $w:literal) => {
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
                self.target.set_offset(offset);
                self
            }

            /// Restricts the task to these joints (mc_rtc's `selectActiveJoints`).
            pub fn with_joints(mut self, joints: &[&str]) -> Self {
                self.target
                    .set_joints(Some(joints.iter().map(|s| s.to_string()).collect()));
                self
            }

            /// The robot this task acts on.
            pub fn robot(&self) -> &str {
                &self.target.point.robot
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
            crate::task_common!();

            fn dim(&self) -> usize {
                $dim
            }

            fn update(&mut self, ctx: &QpContext, rows: &mut TaskRows) -> Result<(), UpdateError> {
                self.target.write(ctx, &self.name, $part, rows)
            }

            fn reset(&mut self, ctx: &QpContext) -> Result<(), UpdateError> {
                self.target.reset(ctx, &self.name)
            }
        }

        impl GainDefaults for $ty {
            const STIFFNESS: f64 = $k;
            const WEIGHT: f64 = $w;
        }

        impl TaskType for $ty {
            const TYPE_NAME: &'static str = $type_name;
            type Config = FrameTaskConfig<$ty>;

            fn build(name: &str, c: FrameTaskConfig<$ty>) -> Result<Self, ConfigError> {
                let owner = format!("task '{name}'");
                Ok($ty {
                    name: name.into(),
                    target: FrameTarget::from_config(&owner, &c)?,
                    gains: c.gains.build(&owner, $dim)?,
                })
            }
        }
    };
}

frame_task!(
    /// Drives a frame's pose to a world target: `e = (p* − p, log(R* Rᵀ))` (linear first),
    /// stiffness 2, weight 1000 (mc_rtc's `body6d`). Keys: [`FrameTaskConfig`] (`dim_weight`
    /// of 6 numbers).
    TransformTask, "transform", Part::Pose, 6, 2.0, 1000.0
);

frame_task!(
    /// Drives a frame's origin (or offset point) to a world point: `e = p* − p`,
    /// stiffness 2, weight 500. Keys as for `transform` (`dim_weight` of 3 numbers).
    PositionTask, "position", Part::Position, 3, 2.0, 500.0
);

frame_task!(
    /// Drives a frame's orientation to a world target: `e = log(R* Rᵀ)` (world axes),
    /// stiffness 2, weight 500. Keys as for `transform` (`dim_weight` of 3 numbers).
    OrientationTask, "orientation", Part::Orientation, 3, 2.0, 500.0
);

/// Registers this file's types.
pub(crate) fn register(r: &mut crate::plugin::Registrar) {
    r.task::<TransformTask>();
    r.task::<PositionTask>();
    r.task::<OrientationTask>();
}
