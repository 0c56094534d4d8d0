//! Forward dynamics: the articulated-body algorithm (Featherstone, ch. 7), or a Cholesky
//! solve of `M a = τ − c` when mimic joints couple the tree.

use super::crba::crba_after_kinematics;
use super::{
    joint_motion, joint_placement, nonlinear_effects, subspace, subspace_matrix, tree_dofs, Data,
};
use crate::model::Model;
use crate::spatial::Motion;
use nalgebra::{DMatrix, DVector, Matrix6, Vector6};

/// Buffers of the articulated-body recursion.
#[derive(Clone, Debug)]
pub(crate) struct Workspace {
    ia: Vec<Matrix6<f64>>,
    pa: Vec<Vector6<f64>>,
    c: Vec<Motion>,
    u_mat: Vec<Matrix6<f64>>,
    d_inv: Vec<Matrix6<f64>>,
    u_vec: Vec<Vector6<f64>>,
    chol: DMatrix<f64>,
    rhs: DVector<f64>,
    /// Parent column of each velocity column when the mass matrix has the tree's sparsity
    /// (every mimic joint lies below its master); `None` otherwise.
    lambda: Option<Vec<usize>>,
}

/// The parent-column array of the velocity coordinates, if `M` keeps branch sparsity.
///
/// Mimic joints move a master's column into other branches; the factorisation stays free of
/// fill-in when every body's column and each of its ancestors' columns lie on one root path
/// of the column tree.
fn column_parents(model: &Model) -> Option<Vec<usize>> {
    let mut lambda = vec![usize::MAX; model.nv];
    // Last owned column on the path from the root to each body.
    let mut last_col = vec![usize::MAX; model.nbodies()];
    for (b, j) in model.joints.iter().enumerate() {
        let p = model.parents[b];
        let above = if p == usize::MAX {
            usize::MAX
        } else {
            last_col[p]
        };
        if j.nv == 0 {
            last_col[b] = above;
            continue;
        }
        for k in 0..j.nv {
            lambda[j.v_index + k] = if k == 0 { above } else { j.v_index + k - 1 };
        }
        last_col[b] = j.v_index + j.nv - 1;
    }
    let is_ancestor = |anc: usize, mut c: usize| {
        while c != usize::MAX {
            if c == anc {
                return true;
            }
            c = lambda[c];
        }
        false
    };
    // Every entry of M that can be nonzero pairs the columns of a body and of one of its
    // ancestors; each such pair must lie on one root path of the column tree.
    for (b, j) in model.joints.iter().enumerate() {
        if j.nv == 0 && j.mimic.is_none() {
            continue;
        }
        for a in model.supports(b) {
            let ja = &model.joints[a];
            if a == b || (ja.nv == 0 && ja.mimic.is_none()) {
                continue;
            }
            let (c1, c2) = (j.v_index, ja.v_index);
            if !is_ancestor(c1, c2) && !is_ancestor(c2, c1) {
                return None;
            }
        }
    }
    Some(lambda)
}

impl Workspace {
    pub(crate) fn new(model: &Model) -> Self {
        let n = model.nbodies();
        Workspace {
            ia: vec![Matrix6::zeros(); n],
            pa: vec![Vector6::zeros(); n],
            c: vec![Motion::zero(); n],
            u_mat: vec![Matrix6::zeros(); n],
            d_inv: vec![Matrix6::zeros(); n],
            u_vec: vec![Vector6::zeros(); n],
            chol: DMatrix::zeros(model.nv, model.nv),
            rhs: DVector::zeros(model.nv),
            lambda: if model.has_mimic {
                column_parents(model)
            } else {
                None
            },
        }
    }
}

/// Joint accelerations `a = M(q)⁻¹ (τ − c(q, v))` (size nv), stored in `data.ddq`.
pub fn aba<'d>(
    model: &Model,
    data: &'d mut Data,
    q: &DVector<f64>,
    v: &DVector<f64>,
    tau: &DVector<f64>,
) -> &'d DVector<f64> {
    // τ has the size of a velocity, so it is checked in `a`'s place.
    super::check_sizes("aba", model, data, q, Some(v), Some(tau));
    if model.has_mimic {
        cholesky_forward_dynamics(model, data, q, v, tau);
    } else {
        articulated_body(model, data, q, v, tau);
    }
    &data.ddq
}

fn articulated_body(
    model: &Model,
    data: &mut Data,
    q: &DVector<f64>,
    v: &DVector<f64>,
    tau: &DVector<f64>,
) {
    let n = model.nbodies();
    let ws = &mut data.aba;
    for i in 0..n {
        let li = joint_placement(model, i, q);
        data.li_mi[i] = li;
        let vj = joint_motion(model, i, v);
        let p = model.parents[i];
        let vi = if p == usize::MAX {
            data.o_mi[i] = li;
            ws.c[i] = Motion::zero();
            vj
        } else {
            data.o_mi[i] = data.o_mi[p].compose(&li);
            let vi = li.inv_act_motion(&data.v[p]) + vj;
            ws.c[i] = vi.cross_motion(&vj);
            vi
        };
        data.v[i] = vi;
        let y = &model.inertias[i];
        ws.ia[i] = y.to_matrix();
        ws.pa[i] = vi.cross_force(&y.mul_motion(&vi)).to_vector();
    }
    for i in (0..n).rev() {
        let j = &model.joints[i];
        let d = tree_dofs(&j.kind);
        let p = model.parents[i];
        if d == 0 {
            // A welded root: nothing moves, nothing to propagate.
            continue;
        }
        let s = subspace_matrix(&j.kind);
        let u_mat = ws.ia[i] * s;
        let mut dmat = Matrix6::identity();
        let mut uvec = Vector6::zeros();
        for r in 0..d {
            for c in 0..d {
                dmat[(r, c)] = s.column(r).dot(&u_mat.column(c));
            }
            uvec[r] = tau[j.v_index + r] - s.column(r).dot(&ws.pa[i]);
        }
        let d_inv = invert_leading(&dmat, d);
        ws.u_mat[i] = u_mat;
        ws.d_inv[i] = d_inv;
        ws.u_vec[i] = uvec;
        if p != usize::MAX {
            let udinv = u_mat * d_inv;
            let ia = ws.ia[i] - udinv * u_mat.transpose();
            let pa = ws.pa[i] + ia * ws.c[i].to_vector() + udinv * uvec;
            let li = &data.li_mi[i];
            let b = li.inverse().motion_matrix();
            let ia_parent = b.transpose() * ia * b;
            ws.ia[p] += ia_parent;
            let fp = li.act_force(&crate::spatial::Force::from_vector(&pa));
            ws.pa[p] += fp.to_vector();
        }
    }
    let a_world = Motion::new(-model.gravity, nalgebra::Vector3::zeros());
    for i in 0..n {
        let j = &model.joints[i];
        let d = tree_dofs(&j.kind);
        let p = model.parents[i];
        let parent_acc = if p == usize::MAX {
            a_world
        } else {
            data.a_gf[p]
        };
        let a_prime = data.li_mi[i].inv_act_motion(&parent_acc) + ws.c[i];
        let mut ai = a_prime;
        if d > 0 {
            let ap = a_prime.to_vector();
            let rhs = ws.u_vec[i] - ws.u_mat[i].transpose() * ap;
            let qdd = ws.d_inv[i] * rhs;
            for k in 0..d {
                data.ddq[j.v_index + k] = qdd[k];
                ai += subspace(&j.kind, k).scale(qdd[k]);
            }
        }
        data.a_gf[i] = ai;
    }
}

/// Inverse of the leading `d × d` block of `m` (zero elsewhere).
fn invert_leading(m: &Matrix6<f64>, d: usize) -> Matrix6<f64> {
    let mut out = Matrix6::zeros();
    match d {
        1 => out[(0, 0)] = 1.0 / m[(0, 0)],
        _ => {
            let block = m.view((0, 0), (d, d)).clone_owned();
            if let Some(inv) = block.try_inverse() {
                out.view_mut((0, 0), (d, d)).copy_from(&inv);
            } else {
                out.fill(f64::NAN);
            }
        }
    }
    out
}

fn cholesky_forward_dynamics(
    model: &Model,
    data: &mut Data,
    q: &DVector<f64>,
    v: &DVector<f64>,
    tau: &DVector<f64>,
) {
    // RNEA leaves the placements in `data`, so CRBA needs no second kinematics pass.
    nonlinear_effects(model, data, q, v);
    crba_after_kinematics(model, data);
    let ws = &mut data.aba;
    ws.chol.copy_from(&data.mass_matrix);
    ws.rhs.copy_from(tau);
    ws.rhs -= &data.nle;
    let ok = match &ws.lambda {
        Some(lambda) => ltdl_solve(ws.chol.as_mut_slice(), lambda, ws.rhs.as_mut_slice()),
        None => crate::linalg::cholesky_solve_in_place(&mut ws.chol, &mut ws.rhs),
    };
    if ok {
        data.ddq.copy_from(&ws.rhs);
    } else {
        data.ddq.fill(f64::NAN);
    }
}

/// Solves `H x = b` in place by the branch-sparse factorisation `H = Lᵀ D L`
/// (Featherstone, RBDA §6.5); `h` is column-major, `lambda[k]` the parent column of `k`.
fn ltdl_solve(h: &mut [f64], lambda: &[usize], b: &mut [f64]) -> bool {
    let n = lambda.len();
    let at = |r: usize, c: usize| c * n + r;
    for k in (0..n).rev() {
        let hkk = h[at(k, k)];
        if hkk <= 0.0 {
            return false;
        }
        let mut i = lambda[k];
        while i != usize::MAX {
            let a = h[at(k, i)] / hkk;
            let mut j = i;
            while j != usize::MAX {
                h[at(i, j)] -= a * h[at(k, j)];
                j = lambda[j];
            }
            h[at(k, i)] = a;
            i = lambda[i];
        }
    }
    // Lᵀ y = b, leaves first.
    for i in (0..n).rev() {
        let mut j = lambda[i];
        while j != usize::MAX {
            b[j] -= h[at(i, j)] * b[i];
            j = lambda[j];
        }
    }
    for (i, bi) in b.iter_mut().enumerate() {
        *bi /= h[at(i, i)];
    }
    // L x = z, root first.
    for i in 0..n {
        let mut j = lambda[i];
        while j != usize::MAX {
            b[i] -= h[at(i, j)] * b[j];
            j = lambda[j];
        }
    }
    true
}
