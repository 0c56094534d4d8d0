//! The clarabel interior-point backend: the robust reference solver.
//!
//! Clarabel solves `min ½xᵀPx + qᵀx  s.t.  A x + s = b, s ∈ K`. The conversion:
//!
//! * `P` = upper triangle of `(H + Hᵀ)/2` in CSC form, `q = g`;
//! * zero cone: the rows of `A_eq` (`A = A_eq`, `b = b_eq`), rows with `l = u` and bounds
//!   with `lb = ub` (interior-point methods dislike the empty interior of two opposite
//!   inequalities, so pinned rows are equalities);
//! * nonnegative cone: `C x ≥ l` as `−C x + s = −l`, `C x ≤ u` as `C x + s = u`, and the
//!   bounds likewise with rows of ±I; infinite sides are dropped.
//!
//! Before calling clarabel, the zero-cone rows are reduced to a linearly independent set
//! (modified Gram–Schmidt with reorthogonalisation): an interior-point method needs full
//! row rank there and stalls when dependent rows are also inconsistent. A dependent row
//! whose right-hand side disagrees with the rows it depends on (by more than
//! `eq_consistency_tol · (1 + |b|)`) proves the problem infeasible, and is reported as
//! [`QpStatus::Infeasible`] without running clarabel; a consistent one is dropped and
//! reported with multiplier 0.
//!
//! Multipliers are mapped back to the convention of [`ActiveConstraint`]
//! (`H x + g = Σ multiplier · normal`): for an inequality row the multiplier is clarabel's
//! `z`, for an equality row it is `−z`. A one-sided inequality is reported active when its
//! multiplier exceeds `active_tol · max(1, max |z|)`.
//!
//! Clarabel builds a fresh solver each call: there is no warm start, and `reset` does nothing.
//!
//! What clarabel cannot be given is settled before it is called: a problem without variables
//! is solved (or found infeasible) directly, since clarabel's factorisation fails on an empty
//! system; and `H` is checked to be positive semidefinite with the same Cholesky test as the
//! active-set solver (`H + δI` with `δ = convexity_tol · max(1, max diag H)` must factor),
//! since clarabel assumes it and would return a meaningless "solution" otherwise
//! ([`QpStatus::NonConvex`]). Clarabel's own iteration cap and time limit end a solve as
//! [`QpStatus::IterationLimit`] / [`QpStatus::TimeLimit`]. An "unbounded" verdict for a
//! positive definite `H` (impossible: the objective is then bounded below) is reported as
//! [`QpStatus::NumericalError`].

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettings, DefaultSolver, IPSolver, SolverStatus, SupportedConeT::NonnegativeConeT,
    SupportedConeT::ZeroConeT,
};
use std::time::Duration;

use nalgebra::DVector;

use super::active_set::{cholesky_into, convexity_shift};
use super::problem::QpProblem;
use super::solver::{
    solve_without_variables, ActiveConstraint, ConstraintId, QpError, QpSolution, QpSolver,
    QpStatus,
};

/// The clarabel backend with tight tolerances (agrees with the active-set solver to ~1e-6).
#[derive(Debug, Clone)]
pub struct ClarabelSolver {
    /// Clarabel's settings (verbose off; absolute gap, feasibility and infeasibility
    /// tolerances 1e-10, relative gap 1e-14 by default).
    pub settings: DefaultSettings<f64>,
    /// Relative multiplier threshold above which an inequality is reported active.
    pub active_tol: f64,
    /// A zero-cone row is dependent when its Gram–Schmidt residual is below this times its norm.
    pub eq_dependency_tol: f64,
    /// Dependent equality rows must reproduce their right-hand side to this (relative) accuracy.
    pub eq_consistency_tol: f64,
    /// Relative diagonal shift of the convexity test of `H` (see the module documentation).
    pub convexity_tol: f64,
    /// Why the last solve ended as it did, when the status alone does not say.
    diagnostic: Option<String>,
}

impl Default for ClarabelSolver {
    fn default() -> Self {
        let settings = DefaultSettings {
            verbose: false,
            // Tight gaps/residuals: the IPM's x error scales with them, and the tests compare
            // x to 1e-6 against the active-set solver, including degenerate problems where
            // that error behaves like √gap.
            tol_gap_abs: 1e-10,
            // Effectively off, so that the absolute gap governs: whole-body objectives are
            // ~1e4 and a 1e-10 *relative* gap left x wrong by ~1e-3 in their flattest
            // directions. Problems whose gap cannot reach 1e-10 end as "almost solved".
            tol_gap_rel: 1e-14,
            tol_feas: 1e-10,
            tol_infeas_abs: 1e-10,
            tol_infeas_rel: 1e-10,
            tol_ktratio: 1e-8,
            max_iter: 200,
            // The same budget as the active-set solver's (clarabel's default is none).
            time_limit: 1.0,
            ..DefaultSettings::default()
        };
        ClarabelSolver {
            settings,
            // IPM multipliers of inactive rows are ~gap/slack, far below this at convergence.
            active_tol: 1e-7,
            // Same choices as the active-set solver's dependency and feasibility tolerances.
            eq_dependency_tol: 1e-10,
            eq_consistency_tol: 1e-9,
            // The active-set solver's regularisation: both backends call the same H convex.
            convexity_tol: 1e-12,
            diagnostic: None,
        }
    }
}

impl ClarabelSolver {
    /// A clarabel backend with the default (tight) settings.
    pub fn new() -> Self {
        Self::default()
    }

    /// This solver with clarabel's iteration cap set to `cap` (default 200).
    pub fn with_max_iterations(mut self, cap: u32) -> Self {
        self.settings.max_iter = cap;
        self
    }

    /// This solver with the wall-time budget `limit` per solve, `None` for no budget
    /// (default 1 s).
    pub fn with_time_limit(mut self, limit: Option<Duration>) -> Self {
        self.settings.time_limit = limit.map_or(f64::INFINITY, |t| t.as_secs_f64());
        self
    }

    /// Whether `sym(H)` is positive definite (`Ok(true)`) or semidefinite (`Ok(false)`), or
    /// else the reason it is neither.
    fn convexity(&self, p: &QpProblem) -> Result<bool, String> {
        let n = p.num_vars();
        let mut lf = vec![0.0; n * n];
        let h = p.h.as_slice();
        let (pivot, value) = match cholesky_into(h, n, 0.0, &mut lf) {
            Ok(()) => return Ok(true),
            Err(e) => e,
        };
        let delta = convexity_shift(&p.h, self.convexity_tol);
        match cholesky_into(h, n, delta, &mut lf) {
            Ok(()) => Ok(false),
            Err((pivot2, value2)) => Err(format!(
                "`H` is not positive semidefinite: Cholesky pivot {pivot2} of H + {delta:e}·I \
                 is {value2:e} (pivot {pivot} of H was {value:e})"
            )),
        }
    }
}

/// A solution that carries only a status (no iterate was computed).
fn verdict(status: QpStatus, n: usize) -> QpSolution {
    QpSolution {
        status,
        x: DVector::zeros(n),
        objective: 0.0,
        iterations: 0,
        active_set: Vec::new(),
    }
}

/// What a conic row stands for, to map its multiplier back.
#[derive(Clone, Copy)]
enum RowMeaning {
    /// `A_eq` row.
    Eq(usize),
    /// Row `i` of `C` with `l = u`, as an equality.
    PinnedRow(usize),
    /// Bound `i` with `lb = ub`, as an equality.
    PinnedBound(usize),
    /// A one-sided inequality.
    Ineq(ConstraintId),
}

/// Result of reducing the zero-cone rows.
enum EqReduction {
    /// Which rows to keep.
    Keep(Vec<bool>),
    /// The rows are inconsistent.
    Inconsistent,
}

/// Keeps a linearly independent subset of `rows` (in order) and checks the others' consistency.
fn reduce_equalities(rows: &[Vec<f64>], b: &[f64], dep_tol: f64, cons_tol: f64) -> EqReduction {
    // Orthonormal basis of the kept rows, each with the value it takes on the feasible set.
    let mut basis: Vec<(Vec<f64>, f64)> = Vec::new();
    let mut keep = Vec::with_capacity(rows.len());
    for (a, &ba) in rows.iter().zip(b) {
        let norm = a.iter().map(|v| v * v).sum::<f64>().sqrt();
        let mut r = a.clone();
        let mut beta = ba;
        // Two Gram–Schmidt passes: one pass loses orthogonality on nearly dependent rows.
        for _ in 0..2 {
            for (q, bq) in &basis {
                let c: f64 = q.iter().zip(&r).map(|(x, y)| x * y).sum();
                for (ri, qi) in r.iter_mut().zip(q) {
                    *ri -= c * qi;
                }
                beta -= c * bq;
            }
        }
        let rn = r.iter().map(|v| v * v).sum::<f64>().sqrt();
        if rn <= dep_tol * norm || norm == 0.0 {
            // `beta` is now b_a minus the value the kept rows force on aᵀx.
            if beta.abs() > cons_tol * (1.0 + ba.abs()) {
                return EqReduction::Inconsistent;
            }
            keep.push(false);
        } else {
            r.iter_mut().for_each(|v| *v /= rn);
            basis.push((r, beta / rn));
            keep.push(true);
        }
    }
    EqReduction::Keep(keep)
}

/// Dense-to-CSC conversion of row-major coefficient rows (skipping exact zeros).
fn csc_from_rows(rows: &[Vec<f64>], n: usize) -> CscMatrix<f64> {
    let m = rows.len();
    let mut colptr = Vec::with_capacity(n + 1);
    let mut rowval = Vec::new();
    let mut nzval = Vec::new();
    colptr.push(0);
    for j in 0..n {
        for (i, r) in rows.iter().enumerate() {
            let v = r[j];
            if v != 0.0 {
                rowval.push(i);
                nzval.push(v);
            }
        }
        colptr.push(rowval.len());
    }
    CscMatrix::new(m, n, colptr, rowval, nzval)
}

impl QpSolver for ClarabelSolver {
    fn name(&self) -> &'static str {
        "clarabel"
    }

    fn solve(&mut self, p: &QpProblem) -> Result<QpSolution, QpError> {
        self.diagnostic = None;
        p.validate()?;
        let n = p.num_vars();
        if n == 0 {
            // clarabel's factorisation has nothing to work on; the rows decide alone, to the
            // active-set solver's default feasibility tolerance so that both backends agree.
            let sol = solve_without_variables(p, 1e-9);
            if sol.status == QpStatus::Infeasible {
                self.diagnostic = Some("no variables, and a row does not hold at x = []".into());
            }
            return Ok(sol);
        }
        let definite = match self.convexity(p) {
            Ok(definite) => definite,
            Err(why) => {
                self.diagnostic = Some(why);
                return Ok(verdict(QpStatus::NonConvex, n));
            }
        };

        // P: upper triangle of sym(H).
        let mut colptr = Vec::with_capacity(n + 1);
        let mut rowval = Vec::new();
        let mut nzval = Vec::new();
        colptr.push(0);
        for j in 0..n {
            for i in 0..=j {
                let v = 0.5 * (p.h[(i, j)] + p.h[(j, i)]);
                if v != 0.0 {
                    rowval.push(i);
                    nzval.push(v);
                }
            }
            colptr.push(rowval.len());
        }
        let pm = CscMatrix::new(n, n, colptr, rowval, nzval);
        let q: Vec<f64> = p.g.iter().copied().collect();

        let unit = |i: usize, s: f64| {
            let mut r = vec![0.0; n];
            r[i] = s;
            r
        };
        let crow = |i: usize, s: f64| -> Vec<f64> { (0..n).map(|j| s * p.c[(i, j)]).collect() };

        let mut rows: Vec<Vec<f64>> = Vec::new();
        let mut b: Vec<f64> = Vec::new();
        let mut meaning: Vec<RowMeaning> = Vec::new();
        // Zero cone first.
        for i in 0..p.num_eq() {
            rows.push((0..n).map(|j| p.a_eq[(i, j)]).collect());
            b.push(p.b_eq[i]);
            meaning.push(RowMeaning::Eq(i));
        }
        for i in 0..p.num_ineq() {
            if p.l[i] == p.u[i] {
                rows.push(crow(i, 1.0));
                b.push(p.l[i]);
                meaning.push(RowMeaning::PinnedRow(i));
            }
        }
        for i in 0..n {
            if p.lb[i] == p.ub[i] {
                rows.push(unit(i, 1.0));
                b.push(p.lb[i]);
                meaning.push(RowMeaning::PinnedBound(i));
            }
        }
        let keep =
            match reduce_equalities(&rows, &b, self.eq_dependency_tol, self.eq_consistency_tol) {
                EqReduction::Keep(k) => k,
                EqReduction::Inconsistent => {
                    self.diagnostic = Some("the equality rows are inconsistent".into());
                    return Ok(verdict(QpStatus::Infeasible, n));
                }
            };
        // Dropped rows are kept aside to be reported with multiplier 0.
        let mut dropped: Vec<RowMeaning> = Vec::new();
        {
            let mut k = 0;
            rows.retain(|_| {
                k += 1;
                keep[k - 1]
            });
            let mut k = 0;
            b.retain(|_| {
                k += 1;
                keep[k - 1]
            });
            let mut kept_meaning = Vec::with_capacity(meaning.len());
            for (m, &kp) in meaning.iter().zip(&keep) {
                if kp {
                    kept_meaning.push(*m);
                } else {
                    dropped.push(*m);
                }
            }
            meaning = kept_meaning;
        }
        let n_zero = rows.len();
        // Then the nonnegative cone: A x + s = b with s ≥ 0.
        for i in 0..p.num_ineq() {
            if p.l[i] == p.u[i] {
                continue;
            }
            if p.l[i].is_finite() {
                rows.push(crow(i, -1.0));
                b.push(-p.l[i]);
                meaning.push(RowMeaning::Ineq(ConstraintId::RowLower(i)));
            }
            if p.u[i].is_finite() {
                rows.push(crow(i, 1.0));
                b.push(p.u[i]);
                meaning.push(RowMeaning::Ineq(ConstraintId::RowUpper(i)));
            }
        }
        for i in 0..n {
            if p.lb[i] == p.ub[i] {
                continue;
            }
            if p.lb[i].is_finite() {
                rows.push(unit(i, -1.0));
                b.push(-p.lb[i]);
                meaning.push(RowMeaning::Ineq(ConstraintId::BoundLower(i)));
            }
            if p.ub[i].is_finite() {
                rows.push(unit(i, 1.0));
                b.push(p.ub[i]);
                meaning.push(RowMeaning::Ineq(ConstraintId::BoundUpper(i)));
            }
        }
        let n_nonneg = rows.len() - n_zero;
        let a = csc_from_rows(&rows, n);
        let mut cones = Vec::new();
        if n_zero > 0 {
            cones.push(ZeroConeT(n_zero));
        }
        if n_nonneg > 0 {
            cones.push(NonnegativeConeT(n_nonneg));
        }

        let mut solver = DefaultSolver::new(&pm, &q, &a, &b, &cones, self.settings.clone())
            .map_err(|e| QpError::Backend {
                backend: "clarabel",
                message: e.to_string(),
            })?;
        solver.solve();
        let sol = &solver.solution;

        let mut status = match sol.status {
            SolverStatus::Solved => QpStatus::Solved,
            SolverStatus::AlmostSolved => QpStatus::SolvedInaccurate,
            SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => {
                QpStatus::Infeasible
            }
            SolverStatus::DualInfeasible | SolverStatus::AlmostDualInfeasible => {
                QpStatus::Unbounded
            }
            SolverStatus::MaxIterations => QpStatus::IterationLimit,
            SolverStatus::MaxTime => QpStatus::TimeLimit,
            SolverStatus::Unsolved
            | SolverStatus::NumericalError
            | SolverStatus::InsufficientProgress
            | SolverStatus::CallbackTerminated => QpStatus::NumericalError,
        };
        let x = DVector::from_column_slice(&sol.x);
        if status.is_solved() && x.iter().any(|v| !v.is_finite()) {
            status = QpStatus::NumericalError;
        }
        if status != QpStatus::Solved {
            self.diagnostic = Some(format!(
                "clarabel ended with {:?} after {} iterations",
                sol.status, sol.iterations
            ));
        }
        if status == QpStatus::Unbounded && definite {
            // A positive definite H bounds the objective below: clarabel's certificate is an
            // artefact of badly scaled data (seen with a posture gain of 1e20), not a verdict.
            status = QpStatus::NumericalError;
            self.diagnostic = Some(format!(
                "clarabel reported {:?} although `H` is positive definite (so the objective is \
                 bounded): the data are too badly scaled for it",
                sol.status
            ));
        }

        let zmax = sol.z.iter().fold(1.0f64, |a, z| a.max(z.abs()));
        let thresh = self.active_tol * zmax;
        let mut active_set = Vec::new();
        if status.is_solved() {
            let zs = sol.z.iter().copied().chain(std::iter::repeat(0.0));
            for (m, z) in meaning.iter().chain(dropped.iter()).zip(zs) {
                // Zero-cone rows: H x + g + aᵀz = 0, so the multiplier of normal a is −z.
                let pinned = |lo: ConstraintId, hi: ConstraintId| {
                    if -z >= 0.0 {
                        ActiveConstraint {
                            id: lo,
                            multiplier: -z,
                        }
                    } else {
                        ActiveConstraint {
                            id: hi,
                            multiplier: z,
                        }
                    }
                };
                match *m {
                    RowMeaning::Eq(i) => active_set.push(ActiveConstraint {
                        id: ConstraintId::Equality(i),
                        multiplier: -z,
                    }),
                    RowMeaning::PinnedRow(i) => active_set
                        .push(pinned(ConstraintId::RowLower(i), ConstraintId::RowUpper(i))),
                    RowMeaning::PinnedBound(i) => active_set.push(pinned(
                        ConstraintId::BoundLower(i),
                        ConstraintId::BoundUpper(i),
                    )),
                    RowMeaning::Ineq(id) => {
                        if z > thresh {
                            active_set.push(ActiveConstraint { id, multiplier: z });
                        }
                    }
                }
            }
        }
        let objective = if x.iter().all(|v| v.is_finite()) {
            p.objective(&x)
        } else {
            f64::NAN
        };
        Ok(QpSolution {
            status,
            x,
            objective,
            iterations: sol.iterations as usize,
            active_set,
        })
    }

    fn reset(&mut self) {}

    fn diagnostic(&self) -> Option<&str> {
        self.diagnostic.as_deref()
    }
}
