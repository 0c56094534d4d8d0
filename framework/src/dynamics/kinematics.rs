//! Forward kinematics, frame placements and velocities, Jacobians and J̇q̇.

use super::{check_sizes, joint_motion, joint_placement, subspace, tree_dofs, Data};
use crate::model::Model;
use crate::spatial::{Motion, Transform};
use nalgebra::{DMatrix, DVector, Vector6};

/// Places every body for configuration `q` (size nq): fills `data.li_mi`, `data.o_mi`.
pub fn forward_kinematics<'d>(
    model: &Model,
    data: &'d mut Data,
    q: &DVector<f64>,
) -> &'d [Transform] {
    check_sizes("forward_kinematics", model, data, q, None, None);
    for i in 0..model.nbodies() {
        let li = joint_placement(model, i, q);
        data.li_mi[i] = li;
        let p = model.parents[i];
        data.o_mi[i] = if p == usize::MAX {
            li
        } else {
            data.o_mi[p].compose(&li)
        };
    }
    &data.o_mi
}

/// Placements, body twists and body accelerations for `(q, v, a)`: fills `li_mi`, `o_mi`,
/// `v`, `a` (body frame, gravity not included).
pub fn forward_kinematics_full(
    model: &Model,
    data: &mut Data,
    q: &DVector<f64>,
    v: &DVector<f64>,
    a: &DVector<f64>,
) {
    check_sizes("forward_kinematics_full", model, data, q, Some(v), Some(a));
    kinematics_impl(model, data, q, v, Some(a));
}

/// [`forward_kinematics_full`] with `a = 0`: `data.a` then holds the bias accelerations
/// (what [`frame_bias_acceleration`] reads), and no zero vector is needed.
pub fn forward_kinematics_bias(model: &Model, data: &mut Data, q: &DVector<f64>, v: &DVector<f64>) {
    check_sizes("forward_kinematics_bias", model, data, q, Some(v), None);
    kinematics_impl(model, data, q, v, None);
}

fn kinematics_impl(
    model: &Model,
    data: &mut Data,
    q: &DVector<f64>,
    v: &DVector<f64>,
    a: Option<&DVector<f64>>,
) {
    for i in 0..model.nbodies() {
        let li = joint_placement(model, i, q);
        data.li_mi[i] = li;
        let vj = joint_motion(model, i, v);
        let aj = a.map_or(Motion::zero(), |a| joint_motion(model, i, a));
        let p = model.parents[i];
        if p == usize::MAX {
            data.o_mi[i] = li;
            data.v[i] = vj;
            data.a[i] = aj;
        } else {
            data.o_mi[i] = data.o_mi[p].compose(&li);
            let vi = li.inv_act_motion(&data.v[p]) + vj;
            data.a[i] = li.inv_act_motion(&data.a[p]) + aj + vi.cross_motion(&vj);
            data.v[i] = vi;
        }
    }
}

/// Pose of frame `frame` in the world; needs [`forward_kinematics`] first.
#[inline]
pub fn frame_placement(model: &Model, data: &Data, frame: usize) -> Transform {
    let f = &model.frames[frame];
    data.o_mi[f.body].compose(&f.placement)
}

/// Twist of frame `frame` at its origin, world-aligned axes `[v; ω]`; needs
/// [`forward_kinematics_full`] first.
pub fn frame_velocity(model: &Model, data: &Data, frame: usize) -> Motion {
    let f = &model.frames[frame];
    let vb = &data.v[f.body];
    let r = &data.o_mi[f.body].rotation;
    let lin = vb.linear + vb.angular.cross(&f.placement.translation);
    Motion::new(r * lin, r * vb.angular)
}

/// World-frame motion subspace of every tree DoF (the columns of the joint Jacobians);
/// needs [`forward_kinematics`] first. Fills `data.joint_subspaces`.
pub fn compute_joint_jacobians<'d>(model: &Model, data: &'d mut Data) -> &'d [Motion] {
    for i in 0..model.nbodies() {
        let kind = &model.joints[i].kind;
        let start = data.dof_start[i];
        for k in 0..tree_dofs(kind) {
            data.joint_subspaces[start + k] = data.o_mi[i].act_motion(&subspace(kind, k));
        }
    }
    &data.joint_subspaces
}

/// Writes the 6 × nv Jacobian of frame `frame` (world-aligned at the frame origin, linear
/// rows first) into `jac`, zeroing it first; needs [`compute_joint_jacobians`] first.
pub fn frame_jacobian(model: &Model, data: &Data, frame: usize, jac: &mut DMatrix<f64>) {
    assert_eq!(jac.shape(), (6, model.nv), "frame Jacobian must be 6 × nv");
    jac.fill(0.0);
    let f = &model.frames[frame];
    let p = data.o_mi[f.body].transform_point(&f.placement.translation);
    for b in model.supports(f.body) {
        let j = &model.joints[b];
        let m = j.multiplier();
        let start = data.dof_start[b];
        for k in 0..tree_dofs(&j.kind) {
            let s = &data.joint_subspaces[start + k];
            let lin = (s.linear + s.angular.cross(&p)) * m;
            let col = j.v_index + k;
            for r in 0..3 {
                jac[(r, col)] += lin[r];
                jac[(r + 3, col)] += m * s.angular[r];
            }
        }
    }
}

/// `J̇ q̇` of frame `frame`: its classical acceleration `[p̈; ω̇]` (world axes) when `q̈ = 0`.
///
/// Needs [`forward_kinematics_full`] with `a = 0` first (then `data.a` holds the bias
/// accelerations of the bodies).
pub fn frame_bias_acceleration(model: &Model, data: &Data, frame: usize) -> Vector6<f64> {
    let f = &model.frames[frame];
    let vb = &data.v[f.body];
    let ab = &data.a[f.body];
    let p = &f.placement.translation;
    let v_point = vb.linear + vb.angular.cross(p);
    let a_point = ab.linear + ab.angular.cross(p) + vb.angular.cross(&v_point);
    let r = &data.o_mi[f.body].rotation;
    let lin = r * a_point;
    let ang = r * ab.angular;
    Vector6::new(lin.x, lin.y, lin.z, ang.x, ang.y, ang.z)
}
