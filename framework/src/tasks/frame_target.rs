//! The shape every frame task shares: a point on a frame (or surface) of a controlled
//! robot, its names resolved to handles once, and its 6-row Jacobian computed into a
//! buffer kept between steps, the joint selection applied.

use nalgebra::DMatrix;

use super::common::{
    apply_mask, point_kinematics, ControlFrame, HandleCache, Handles, JointSelection,
    PointKinematics,
};
use crate::qp::task::{QpContext, UpdateError};
use crate::spatial::Transform;

/// A point rigidly attached to a frame of a controlled robot, as a frame task names it
/// (robot, frame, offset, joint selection), with what those names resolve to.
#[derive(Clone, Debug)]
pub(crate) struct ControlledPoint {
    /// The robot's name.
    pub robot: String,
    /// The frame the point is attached to.
    pub frame: ControlFrame,
    offset: Transform,
    joints: JointSelection,
    /// The point's Jacobian `[J_v; J_ω]` over the robot's velocities after the last
    /// [`ControlledPoint::kinematics`], columns outside the joint selection zeroed.
    pub jac: DMatrix<f64>,
    /// The joint selection's column mask, kept between steps.
    mask: Vec<bool>,
    /// Robot, frame and mask resolved from the names on the first update.
    handles: HandleCache,
}

/// What [`ControlledPoint::kinematics`] computed.
pub(crate) struct PointState {
    /// Index of the robot in the context (and in the QP layout).
    pub robot: usize,
    /// World pose, twist and bias of the point.
    pub point: PointKinematics,
}

impl ControlledPoint {
    /// The origin of `frame` of `robot`, every joint selected.
    pub fn new(robot: &str, frame: ControlFrame) -> Self {
        Self {
            robot: robot.into(),
            frame,
            offset: Transform::identity(),
            joints: JointSelection::default(),
            jac: DMatrix::zeros(0, 0),
            mask: Vec::new(),
            handles: HandleCache::default(),
        }
    }

    /// Moves the point to `offset` in the control frame.
    pub fn set_offset(&mut self, offset: Transform) {
        self.offset = offset;
        self.handles.clear();
    }

    /// Restricts the point's Jacobian to these joints (`None`: all).
    pub fn set_joints(&mut self, names: Option<Vec<String>>) {
        self.joints.names = names;
        self.handles.clear();
    }

    /// What the names resolve to (looked up on the first update, or after a change).
    fn handles(&mut self, ctx: &QpContext, task: &str) -> Result<Handles, UpdateError> {
        self.handles.get(
            ctx,
            &self.robot,
            &self.frame,
            &self.offset,
            &self.joints,
            &mut self.mask,
            task,
        )
    }

    /// Resolves the names and returns the robot's index; errors name `task`.
    pub fn resolve(&mut self, ctx: &QpContext, task: &str) -> Result<usize, UpdateError> {
        self.handles(ctx, task).map(|h| h.robot)
    }

    /// The point's kinematics now, its Jacobian written into `self.jac` with the joint
    /// selection applied; errors name `task`.
    pub fn kinematics(&mut self, ctx: &QpContext, task: &str) -> Result<PointState, UpdateError> {
        let h = self.handles(ctx, task)?;
        let point = point_kinematics(&ctx.robots[h.robot], h.frame, &h.point, &mut self.jac);
        apply_mask(&mut self.jac, 0, h.masked.then_some(&self.mask[..]));
        Ok(PointState {
            robot: h.robot,
            point,
        })
    }

    /// The joint selection's column mask over the robot's velocities, if it restricts them
    /// (valid after [`ControlledPoint::resolve`] or [`ControlledPoint::kinematics`]).
    pub fn mask(&self) -> Option<&[bool]> {
        self.joints.names.as_ref().map(|_| &self.mask[..])
    }
}
