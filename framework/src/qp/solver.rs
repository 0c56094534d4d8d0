//! The solver interface shared by the QP backends, and what a solve returns.

use nalgebra::DVector;
use thiserror::Error;

use super::problem::{ProblemError, QpProblem};

/// How a solve ended.
///
/// Only [`QpStatus::Solved`] and [`QpStatus::SolvedInaccurate`] give a usable `x`
/// ([`QpStatus::is_solved`]); every other status means "do not apply this solution".
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum QpStatus {
    /// Optimal to the backend's tolerances; `x` is finite.
    Solved,
    /// The backend stopped close to optimal but short of its full tolerances (clarabel's "almost solved").
    SolvedInaccurate,
    /// The constraints admit no point.
    Infeasible,
    /// The objective is unbounded below on the feasible set (only possible when H is singular).
    Unbounded,
    /// `H` is not positive semidefinite: the problem is not a convex QP and is not solved.
    NonConvex,
    /// The iteration cap was reached.
    IterationLimit,
    /// The time budget of the solve was used up.
    TimeLimit,
    /// The backend failed numerically (breakdown, lack of progress, non-finite iterate).
    NumericalError,
}

impl QpStatus {
    /// Every status, in declaration order.
    pub const ALL: [QpStatus; 8] = [
        QpStatus::Solved,
        QpStatus::SolvedInaccurate,
        QpStatus::Infeasible,
        QpStatus::Unbounded,
        QpStatus::NonConvex,
        QpStatus::IterationLimit,
        QpStatus::TimeLimit,
        QpStatus::NumericalError,
    ];

    /// True for [`QpStatus::Solved`] and [`QpStatus::SolvedInaccurate`]: `x` is usable.
    pub fn is_solved(self) -> bool {
        matches!(self, QpStatus::Solved | QpStatus::SolvedInaccurate)
    }

    /// The status's name as written in dumps and `tact qp replay` output (`"IterationLimit"`).
    pub fn name(self) -> &'static str {
        match self {
            QpStatus::Solved => "Solved",
            QpStatus::SolvedInaccurate => "SolvedInaccurate",
            QpStatus::Infeasible => "Infeasible",
            QpStatus::Unbounded => "Unbounded",
            QpStatus::NonConvex => "NonConvex",
            QpStatus::IterationLimit => "IterationLimit",
            QpStatus::TimeLimit => "TimeLimit",
            QpStatus::NumericalError => "NumericalError",
        }
    }
}

impl std::fmt::Display for QpStatus {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// Which constraint of a [`QpProblem`] a multiplier belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum ConstraintId {
    /// Row `i` of `A_eq x = b_eq`.
    Equality(usize),
    /// The lower side `l_i ≤ (C x)_i` of row `i`.
    RowLower(usize),
    /// The upper side `(C x)_i ≤ u_i` of row `i`.
    RowUpper(usize),
    /// The lower bound `lb_i ≤ x_i`.
    BoundLower(usize),
    /// The upper bound `x_i ≤ ub_i`.
    BoundUpper(usize),
}

impl ConstraintId {
    /// True for the one-sided inequalities (rows and bounds), false for equalities.
    pub fn is_inequality(self) -> bool {
        !matches!(self, ConstraintId::Equality(_))
    }

    /// The inward normal n of the constraint written `nᵀx ≥ β` (or `= β` for equalities):
    /// `A_eq` row, `C` row, −`C` row, `e_i`, −`e_i`.
    pub fn normal(self, p: &QpProblem) -> DVector<f64> {
        let n = p.num_vars();
        match self {
            ConstraintId::Equality(i) => p.a_eq.row(i).transpose(),
            ConstraintId::RowLower(i) => p.c.row(i).transpose(),
            ConstraintId::RowUpper(i) => -p.c.row(i).transpose(),
            ConstraintId::BoundLower(i) => {
                DVector::from_fn(n, |k, _| if k == i { 1.0 } else { 0.0 })
            }
            ConstraintId::BoundUpper(i) => {
                DVector::from_fn(n, |k, _| if k == i { -1.0 } else { 0.0 })
            }
        }
    }
}

/// One constraint active at the solution, with its Lagrange multiplier.
///
/// Sign convention: at the optimum `H x + g = Σ multiplier · normal` over the active set,
/// with the normals of [`ConstraintId::normal`]; inequality multipliers are ≥ 0, equality
/// multipliers have either sign.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ActiveConstraint {
    /// Which constraint.
    pub id: ConstraintId,
    /// Its Lagrange multiplier.
    pub multiplier: f64,
}

/// The result of a solve.
#[derive(Debug, Clone, PartialEq)]
pub struct QpSolution {
    /// How the solve ended.
    pub status: QpStatus,
    /// The primal point (finite whenever `status` is solved; the last iterate otherwise).
    pub x: DVector<f64>,
    /// ½xᵀHx + gᵀx at `x`.
    pub objective: f64,
    /// Backend iterations (active-set: constraint additions + removals; clarabel: IPM iterations).
    pub iterations: usize,
    /// The constraints active at `x` with their multipliers (equalities always listed).
    pub active_set: Vec<ActiveConstraint>,
}

impl QpSolution {
    /// A solution of no variables with status `NumericalError`: a buffer for
    /// [`QpSolver::solve_into`] to fill.
    pub fn empty() -> Self {
        QpSolution {
            status: QpStatus::NumericalError,
            x: DVector::zeros(0),
            objective: 0.0,
            iterations: 0,
            active_set: Vec::new(),
        }
    }
}

/// Why a solver refused a problem (as opposed to a solve that ended badly, see [`QpStatus`]).
#[derive(Debug, Clone, PartialEq, Error)]
pub enum QpError {
    /// The problem data are malformed.
    #[error(transparent)]
    Invalid(#[from] ProblemError),
    /// The backend library rejected the problem.
    #[error("QP backend `{backend}`: {message}")]
    Backend {
        /// Backend name.
        backend: &'static str,
        /// The library's message.
        message: String,
    },
}

/// A QP backend.
pub trait QpSolver {
    /// Short backend name ("active-set", "clarabel").
    fn name(&self) -> &'static str;

    /// Solves `p`; may use state from the previous solve as a warm start.
    fn solve(&mut self, p: &QpProblem) -> Result<QpSolution, QpError>;

    /// Solves `p` into `out`, reusing its buffers: a backend that overrides this solves a
    /// problem of unchanged size without allocating (the active-set solver does; the
    /// default, used by clarabel, allocates a fresh solution).
    fn solve_into(&mut self, p: &QpProblem, out: &mut QpSolution) -> Result<(), QpError> {
        *out = self.solve(p)?;
        Ok(())
    }

    /// Forgets warm-start state, so the next solve is a cold start.
    fn reset(&mut self);

    /// Why the last solve ended as it did, in words, when the status alone does not say
    /// (which pivot of `H` is negative, which limit was hit); `None` after a clean solve.
    fn diagnostic(&self) -> Option<&str> {
        None
    }
}

/// The solution of a problem with no variables (n = 0), the same for every backend.
///
/// With `x = []` every row evaluates to 0, so the problem is solved exactly when
/// `|b_eq| ≤ tol`, `l ≤ tol` and `u ≥ −tol` hold row by row, and infeasible otherwise. The
/// equalities, and the rows whose violated-or-touching side is zero, are reported active
/// with multiplier 0 (stationarity has no components to balance).
pub(crate) fn solve_without_variables(p: &QpProblem, tol: f64) -> QpSolution {
    debug_assert_eq!(p.num_vars(), 0);
    let mut feasible = p.b_eq.iter().all(|b| b.abs() <= tol);
    let mut active_set: Vec<ActiveConstraint> = (0..p.num_eq())
        .map(|i| ActiveConstraint {
            id: ConstraintId::Equality(i),
            multiplier: 0.0,
        })
        .collect();
    for i in 0..p.num_ineq() {
        let (l, u) = (p.l[i], p.u[i]);
        feasible &= l <= tol && u >= -tol;
        let id = if l.abs() <= tol {
            Some(ConstraintId::RowLower(i))
        } else if u.abs() <= tol {
            Some(ConstraintId::RowUpper(i))
        } else {
            None
        };
        active_set.extend(id.map(|id| ActiveConstraint {
            id,
            multiplier: 0.0,
        }));
    }
    QpSolution {
        status: if feasible {
            QpStatus::Solved
        } else {
            QpStatus::Infeasible
        },
        x: DVector::zeros(0),
        objective: 0.0,
        iterations: 0,
        active_set: if feasible { active_set } else { Vec::new() },
    }
}
