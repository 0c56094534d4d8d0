//! Small numerical helpers of the simulator: the core's Cholesky solve and the
//! mapping of a world point force to joint torques (`τ = Jᵀ f`).

use nalgebra::{DVector, Vector3};
use tact_framework::dynamics::{tree_dofs, Data};
use tact_framework::model::Model;

/// The core's Cholesky solve (a kinematic tree's mass matrix keeps most of its sparsity).
pub(crate) use tact_framework::linalg::cholesky_solve_in_place;

/// Adds `Jᵀ f` to `tau`: the joint torques of a force `f` (world axes) applied at the world
/// point `p` of body `body`. `J` is the point's linear Jacobian (world-aligned), so this is
/// the same map as `Robot::point_jacobian` transposed; `data` needs
/// [`compute_joint_jacobians`](tact_framework::dynamics::compute_joint_jacobians) for the current
/// configuration. Mimic joints add to their master's column with their multiplier.
pub(crate) fn add_point_force(
    model: &Model,
    data: &Data,
    body: usize,
    p: &Vector3<f64>,
    f: &Vector3<f64>,
    tau: &mut DVector<f64>,
) {
    for b in model.supports(body) {
        let j = &model.joints[b];
        let m = j.multiplier();
        let start = data.dof_start[b];
        for k in 0..tree_dofs(&j.kind) {
            let s = &data.joint_subspaces[start + k];
            // The column's velocity at p is s_lin + s_ang × p; its power with f is the torque.
            let lin = s.linear + s.angular.cross(p);
            tau[j.v_index + k] += m * lin.dot(f);
        }
    }
}

/// Velocity (world axes) of the material point of body `body` currently at world point
/// `p`; `data` needs body twists from `forward_kinematics_full`.
pub(crate) fn point_velocity(data: &Data, body: usize, p: &Vector3<f64>) -> Vector3<f64> {
    let pose = &data.o_mi[body];
    let local = pose.inverse_transform_point(p);
    let tw = &data.v[body];
    pose.rotation * (tw.linear + tw.angular.cross(&local))
}
