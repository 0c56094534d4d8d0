//! Turning task rows and constraint rows into one [`QpProblem`].

use super::constraint::ConstraintRows;
use super::problem::QpProblem;
use super::task::{TaskGains, TaskRows};
use nalgebra::{DMatrix, DVector};

/// Accumulates the cost `½ xᵀ H x + gᵀ x` from task rows.
#[derive(Clone, Debug)]
pub struct CostAccumulator {
    /// Hessian.
    pub h: DMatrix<f64>,
    /// Linear term.
    pub g: DVector<f64>,
    scratch: DVector<f64>,
    targets: DVector<f64>,
}

impl CostAccumulator {
    /// A zero cost over `n` variables.
    pub fn new(n: usize) -> Self {
        Self {
            h: DMatrix::zeros(n, n),
            g: DVector::zeros(n),
            scratch: DVector::zeros(0),
            targets: DVector::zeros(0),
        }
    }

    /// Zeroes the cost, resizing to `n` variables.
    pub fn clear(&mut self, n: usize) {
        if self.g.len() != n {
            self.h = DMatrix::zeros(n, n);
            self.g = DVector::zeros(n);
        } else {
            self.h.fill(0.0);
            self.g.fill(0.0);
        }
    }

    /// Adds `½ ε ‖x‖²` so that the Hessian is positive definite.
    pub fn regularize(&mut self, epsilon: f64) {
        for i in 0..self.g.len() {
            self.h[(i, i)] += epsilon;
        }
    }

    /// Adds a task: `½ w Σᵢ Wᵢ (Jᵢ x − rᵢ)²` with `rᵢ` its desired acceleration.
    pub fn add_task(&mut self, rows: &TaskRows, gains: &TaskGains) {
        let dim = rows.error.len();
        if let Some(sel) = &rows.selection {
            for (i, &c) in sel.iter().enumerate() {
                let wi = gains.weight * gains.dim_weight[i];
                if wi == 0.0 {
                    continue;
                }
                self.h[(c, c)] += wi;
                self.g[c] -= wi * rows.target(gains, i);
            }
            return;
        }
        let cols = rows.columns.clone();
        // H += Jᵀ (w W) J and g −= Jᵀ (w W) r over the touched columns only.
        // Sized for the largest task seen (tasks of several sizes share them).
        if self.scratch.len() < dim {
            self.scratch = DVector::zeros(dim);
            self.targets = DVector::zeros(dim);
        }
        for i in 0..dim {
            self.scratch[i] = gains.weight * gains.dim_weight[i];
            self.targets[i] = rows.target(gains, i);
        }
        for a in cols.clone() {
            let mut ga = 0.0;
            for i in 0..dim {
                ga += rows.jacobian[(i, a)] * self.scratch[i] * self.targets[i];
            }
            self.g[a] -= ga;
            for b in cols.start..=a {
                let mut hab = 0.0;
                for i in 0..dim {
                    hab += rows.jacobian[(i, a)] * self.scratch[i] * rows.jacobian[(i, b)];
                }
                if hab != 0.0 {
                    self.h[(a, b)] += hab;
                    if a != b {
                        self.h[(b, a)] += hab;
                    }
                }
            }
        }
    }

    /// The QP with this cost and the constraint rows.
    pub fn problem(&self, rows: &ConstraintRows) -> QpProblem {
        let mut p = QpProblem::new(DMatrix::zeros(0, 0), DVector::zeros(0));
        self.fill(rows, &mut p);
        p
    }

    /// Writes the QP with this cost and the constraint rows into `p`, reusing its buffers
    /// (a part is reallocated only when its size changed).
    pub fn fill(&self, rows: &ConstraintRows, p: &mut QpProblem) {
        let n = self.g.len();
        copy_matrix(&mut p.h, &self.h);
        copy_vector(&mut p.g, self.g.as_slice());
        // The rows are stored row-major, the problem's matrices column-major.
        transpose_into(&mut p.a_eq, rows.num_eq(), n, &rows.eq);
        copy_vector(&mut p.b_eq, &rows.b_eq);
        transpose_into(&mut p.c, rows.num_ineq(), n, &rows.ineq);
        copy_vector(&mut p.l, &rows.l);
        copy_vector(&mut p.u, &rows.u);
        copy_vector(&mut p.lb, rows.lb.as_slice());
        copy_vector(&mut p.ub, rows.ub.as_slice());
    }
}

fn copy_matrix(dst: &mut DMatrix<f64>, src: &DMatrix<f64>) {
    if dst.shape() != src.shape() {
        *dst = src.clone();
    } else {
        dst.copy_from(src);
    }
}

fn copy_vector(dst: &mut DVector<f64>, src: &[f64]) {
    if dst.len() != src.len() {
        *dst = DVector::from_column_slice(src);
    } else {
        dst.as_mut_slice().copy_from_slice(src);
    }
}

/// `dst` ← the `rows × n` matrix stored row-major in `src`.
fn transpose_into(dst: &mut DMatrix<f64>, rows: usize, n: usize, src: &[f64]) {
    if dst.shape() != (rows, n) {
        *dst = DMatrix::zeros(rows, n);
    }
    let d = dst.as_mut_slice();
    for i in 0..rows {
        let row = &src[i * n..(i + 1) * n];
        for (j, &v) in row.iter().enumerate() {
            d[i + j * rows] = v;
        }
    }
}
