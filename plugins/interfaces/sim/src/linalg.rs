//! Small numerical helpers of the simulator: an allocation-free Cholesky solve and the
//! mapping of a world point force to joint torques (`τ = Jᵀ f`).

use nalgebra::{DMatrix, DVector, Vector3};
use tact_framework::dynamics::{tree_dofs, Data};
use tact_framework::model::Model;

/// Solves `A x = b` for a symmetric positive definite `A` in place.
///
/// Only the lower triangle of `a` is read; it is overwritten by the Cholesky factor `L`
/// and `b` by the solution. Returns `false` (leaving garbage) if `A` is not positive
/// definite. Column-oriented (left-looking) so that the inner loops run over contiguous
/// memory, and zero entries of `L` are skipped: a kinematic tree's mass matrix keeps most
/// of its branch sparsity in `L` (Pepper's two arms, the human's limbs), which roughly
/// halves the work against a dense factorisation.
pub(crate) fn cholesky_solve_in_place(a: &mut DMatrix<f64>, b: &mut DVector<f64>) -> bool {
    let n = a.nrows();
    debug_assert_eq!(a.ncols(), n);
    debug_assert_eq!(b.len(), n);
    let m = a.as_mut_slice();
    for j in 0..n {
        for k in 0..j {
            let ljk = m[j + k * n];
            if ljk != 0.0 {
                let (left, right) = m.split_at_mut(j * n);
                let col_k = &left[k * n + j..k * n + n];
                let col_j = &mut right[j..n];
                for (x, y) in col_j.iter_mut().zip(col_k) {
                    *x -= ljk * y;
                }
            }
        }
        let d = m[j + j * n];
        if !(d > 0.0 && d.is_finite()) {
            return false;
        }
        let s = d.sqrt();
        for x in &mut m[j * n + j..j * n + n] {
            *x /= s;
        }
    }
    let x = b.as_mut_slice();
    // Forward substitution L y = b (column sweep: contiguous columns of L).
    for j in 0..n {
        x[j] /= m[j + j * n];
        let xj = x[j];
        if xj != 0.0 {
            for i in j + 1..n {
                x[i] -= m[i + j * n] * xj;
            }
        }
    }
    // Back substitution Lᵀ x = y (row i of Lᵀ is column i of L).
    for i in (0..n).rev() {
        let mut s = x[i];
        for k in i + 1..n {
            s -= m[k + i * n] * x[k];
        }
        x[i] = s / m[i + i * n];
    }
    true
}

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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cholesky_matches_nalgebra() {
        // A 6 × 6 SPD matrix with structural zeros (two branches sharing the first column).
        let mut a = DMatrix::<f64>::identity(6, 6) * 4.0;
        for (i, j, v) in [
            (1, 0, 1.0),
            (2, 1, 0.5),
            (3, 0, -1.0),
            (4, 3, 0.7),
            (5, 4, 0.2),
        ] {
            a[(i, j)] = v;
            a[(j, i)] = v;
        }
        let b = DVector::from_vec(vec![1.0, -2.0, 0.5, 3.0, 0.0, 1.5]);
        let expected = a.clone().cholesky().unwrap().solve(&b);
        let (mut l, mut x) = (a.clone(), b.clone());
        assert!(cholesky_solve_in_place(&mut l, &mut x));
        assert!((x - expected).norm() < 1e-12);
        let mut bad = -a;
        let mut x = b;
        assert!(!cholesky_solve_in_place(&mut bad, &mut x));
    }
}
