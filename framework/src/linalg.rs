//! Dense linear algebra the core shares: a Cholesky solve that allocates nothing.

use nalgebra::{DMatrix, DVector};

/// Solves `A x = b` for a symmetric positive definite `A` in place.
///
/// Only the lower triangle of `a` is read; it is overwritten by the Cholesky factor `L`
/// and `b` by the solution. Returns `false` (leaving garbage) if `A` is not positive
/// definite or a pivot is not finite.
///
/// Column-oriented (left-looking) so that the inner loops run over contiguous memory, and
/// zero entries of `L` are skipped: a kinematic tree's mass matrix keeps most of its branch
/// sparsity in `L` (two arms, four limbs), which roughly halves the work against a plain
/// dense factorisation.
///
/// # Panics
/// If `a` is not square or `b`'s length is not `a`'s size.
pub fn cholesky_solve_in_place(a: &mut DMatrix<f64>, b: &mut DVector<f64>) -> bool {
    let n = a.nrows();
    assert_eq!(
        a.ncols(),
        n,
        "cholesky_solve_in_place: the matrix must be square"
    );
    assert_eq!(
        b.len(),
        n,
        "cholesky_solve_in_place: the right-hand side must have the matrix's size"
    );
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

#[cfg(test)]
mod tests {
    use super::*;

    /// A 6 × 6 SPD matrix with structural zeros (two branches sharing the first column),
    /// both triangles filled.
    fn branched() -> DMatrix<f64> {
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
        a
    }

    #[test]
    fn solves_like_nalgebra_and_leaves_the_factor() {
        let a = branched();
        let b = DVector::from_vec(vec![1.0, -2.0, 0.5, 3.0, 0.0, 1.5]);
        let expected = a.clone().cholesky().unwrap().solve(&b);
        let (mut l, mut x) = (a.clone(), b.clone());
        assert!(cholesky_solve_in_place(&mut l, &mut x));
        // Diagonal 4 and off-diagonals ≤ 1: condition number < 10, so 1e-12 is ~1e3 ulp.
        assert!((&x - expected).norm() < 1e-12);
        // The lower triangle holds L with L Lᵀ = A.
        let lower = l.lower_triangle();
        assert!((&lower * lower.transpose() - &a).norm() < 1e-12);
    }

    #[test]
    fn reads_only_the_lower_triangle() {
        let a = branched();
        let b = DVector::from_vec(vec![1.0, 2.0, 3.0, 4.0, 5.0, 6.0]);
        let (mut full, mut x_full) = (a.clone(), b.clone());
        assert!(cholesky_solve_in_place(&mut full, &mut x_full));
        // Garbage above the diagonal must not change the result.
        let mut lower = a.lower_triangle();
        for j in 1..6 {
            for i in 0..j {
                lower[(i, j)] = 1e6;
            }
        }
        let mut x_lower = b;
        assert!(cholesky_solve_in_place(&mut lower, &mut x_lower));
        assert_eq!(x_full, x_lower);
    }

    #[test]
    fn refuses_matrices_that_are_not_positive_definite() {
        let b = DVector::from_vec(vec![1.0; 6]);
        // −A: the first pivot is −4.
        assert!(!cholesky_solve_in_place(&mut -branched(), &mut b.clone()));
        // Singular: rank 1 (every entry 1), the second pivot is 0.
        assert!(!cholesky_solve_in_place(
            &mut DMatrix::from_element(6, 6, 1.0),
            &mut b.clone()
        ));
        // A NaN on the diagonal is not a pivot.
        let mut nan = branched();
        nan[(2, 2)] = f64::NAN;
        assert!(!cholesky_solve_in_place(&mut nan, &mut b.clone()));
        // The empty system is solved (nothing to do).
        assert!(cholesky_solve_in_place(
            &mut DMatrix::zeros(0, 0),
            &mut DVector::zeros(0)
        ));
    }
}
