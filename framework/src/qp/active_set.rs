//! A dense dual active-set QP solver: the Goldfarb–Idnani method.
//!
//! Reference: D. Goldfarb and A. Idnani, "A numerically stable dual method for solving
//! strictly convex quadratic programs", Mathematical Programming 27 (1983) 1–33. This is
//! our implementation of the algorithm as stated in that paper:
//!
//! * Factor `H = L Lᵀ` (Cholesky) and start from the unconstrained minimiser
//!   `x = −H⁻¹ g` with an empty active set — a point that is *dual* feasible.
//! * Keep `J = L⁻ᵀ Q` and an upper-triangular `R` with `Jᵀ N = [R; 0]`, where the columns
//!   of `N` are the normals of the active constraints. Then `J Jᵀ = H⁻¹` always, the
//!   first `q` columns `J₁` span the active normals and `J₂` the rest.
//! * Repeatedly pick a violated constraint `p` with normal `n`, take `d = Jᵀ n`, the primal
//!   direction `z = J₂ d₂` and the dual direction `r = R⁻¹ d₁`, and step: the full step
//!   makes `p` active, a partial step drops the active inequality whose multiplier reaches
//!   zero first. When `z = 0` and no multiplier limits the dual step, no primal point
//!   satisfies `p` together with the active constraints: the problem is infeasible.
//! * Adding a constraint applies one Householder reflection to `J₂` (the paper allows any
//!   orthogonal transformation; one reflection is cheaper than a chain of Givens
//!   rotations); removing one restores `R`'s triangle with Givens rotations.
//!
//! Constraint handling: equalities (and rows with `l = u`, and bounds with `lb = ub`) are
//! added first and never dropped; each side of a two-sided row and each finite bound is a
//! one-sided inequality `nᵀx ≥ β` (a bound's normal is ±eᵢ, handled without forming it).
//! The two sides of one row are never active together.
//!
//! Start: the equality normals are factored in first (QR updates only), and the starting
//! point is the minimiser on their affine set, computed directly from the factors:
//! `x = x₀ + J₁ R⁻ᵀ (β − Nᵀx₀)` with multipliers `u = R⁻¹ R⁻ᵀ (β − Nᵀx₀)`, `x₀ = −H⁻¹g`.
//! Equalities whose normals are dependent on earlier ones are skipped, and must then hold
//! at that point (else the problem is infeasible).
//!
//! Warm start: when the dimensions match the previous solve, the previous active
//! inequalities are factored in the same way (as if they were equalities), the minimiser
//! on that set is computed directly, and inequalities whose multipliers come out negative
//! are dropped one at a time (most negative first, recomputing the minimiser each time).
//! What remains is a valid starting pair of the dual method — the minimiser on a set of
//! independent constraints with nonnegative inequality multipliers — so the dual
//! iterations then run as usual and only repair what changed since the last step. Each
//! constraint so added costs about half of a dual iteration (no step directions). If the
//! warm solve ends in trouble (iteration cap, numerical failure) it is repeated cold.
//!
//! H must be positive definite. If the Cholesky factorisation meets a pivot below
//! `1e-14 · max diag`, it is repeated on `H + δI` with
//! `δ = regularization · max(1, max diag H)` (`regularization` defaults to `1e-12`), and
//! [`ActiveSetSolver::regularization_used`] reports δ. `H` is symmetrised as `(H + Hᵀ)/2`.
//! If `H + δI` does not factor either, `H` has an eigenvalue below about `−δ`: the problem
//! is not convex and the solve ends as [`QpStatus::NonConvex`], naming the failed pivot in
//! [`QpSolver::diagnostic`].
//!
//! A regularised solve (`δ > 0`) is checked against the original problem: its minimiser
//! leaves the stationarity residual `−δx`. If that is negligible the answer stands; if not,
//! the regularisation is all that held `x`, and `d = x/‖x‖∞` is tested as a certificate of
//! unboundedness (`H d ≈ 0`, `gᵀd < 0`, `A_eq d ≈ 0`, and `d` points into every finite
//! side): [`QpStatus::Unbounded`] if it is one, [`QpStatus::NumericalError`] otherwise.
//!
//! Termination: every iteration (an addition or a removal) counts toward the cap
//! [`ActiveSetSettings::max_iter`], and the wall clock is read every 16 iterations against
//! [`ActiveSetSettings::time_limit`]; running out of either ends the solve as
//! [`QpStatus::IterationLimit`] or [`QpStatus::TimeLimit`]. No loop runs without
//! counting: a scan for violated constraints is always followed by a step (its first
//! candidate is taken without a second, differently rounded evaluation of its slack, and
//! active pairs are left out of the scan). A slack counts as a violation only beyond the
//! tolerance plus the rounding error of a dot product at the current magnitude of `x`
//! (`1024 ε ‖x‖∞` per unit normal), so that problems with huge entries (a task gain of
//! 1e20 makes `‖x‖ ~ 1e20`) do not take rounding noise for violations. A problem without
//! variables is solved directly: its rows hold at `x = []` or the problem is infeasible.

use std::time::{Duration, Instant};

use nalgebra::DVector;

use super::problem::QpProblem;
use super::solver::{
    solve_without_variables, ActiveConstraint, ConstraintId, QpError, QpSolution, QpSolver,
    QpStatus,
};

/// Tuning of [`ActiveSetSolver`].
#[derive(Debug, Clone, PartialEq)]
pub struct ActiveSetSettings {
    /// A constraint `nᵀx ≥ β` counts as violated when `nᵀx − β < −feas_tol · ‖n‖`.
    pub feas_tol: f64,
    /// A new normal is linearly dependent on the active ones when `‖d₂‖ ≤ dep_tol · ‖d‖`.
    pub dep_tol: f64,
    /// Relative diagonal shift used when `H` is not numerically positive definite.
    pub regularization: f64,
    /// Iteration cap (additions + removals, counted from the start; the equalities are always
    /// factored in before it is checked); `None` means `50 + 5 · (n + constraint slots)`,
    /// with `m_eq + 2m + 2n` constraint slots. Reaching it ends the solve as
    /// [`QpStatus::IterationLimit`].
    pub max_iter: Option<usize>,
    /// Wall-time budget of one [`QpSolver::solve`] call (both runs when a warm start is
    /// retried cold), checked every 16 iterations; `None` means no budget. Running out ends
    /// the solve as [`QpStatus::TimeLimit`]. Default: 1 s.
    pub time_limit: Option<Duration>,
    /// Reuse the previous active set when the next problem has the same dimensions.
    pub warm_start: bool,
}

impl Default for ActiveSetSettings {
    fn default() -> Self {
        ActiveSetSettings {
            // Far below the 1e-7 feasibility asked of solutions, far above rounding noise.
            feas_tol: 1e-9,
            // Rounding leaves ‖d₂‖/‖d‖ ≈ ε·√κ(H) for dependent rows: 1e-10 admits κ(H) ≤ ~1e12.
            dep_tol: 1e-10,
            // Small enough not to move a well-posed solution beyond 1e-10 relative.
            regularization: 1e-12,
            max_iter: None,
            // ~10⁵ times a 50-variable whole-body solve, ~100 control periods: a solve that
            // takes this long is useless to the controller, and ending it keeps Ctrl-C alive.
            time_limit: Some(Duration::from_secs(1)),
            warm_start: true,
        }
    }
}

/// How a constraint slot of the internal list is used in the current problem.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Kind {
    /// Infinite side (or the upper slot of a row/bound that became an equality): ignored.
    Skip,
    /// Equality: factored in first, never dropped, multiplier of either sign.
    Eq,
    /// One-sided inequality.
    Ineq,
}

/// Outcome of the dual step for one violated constraint.
enum Step {
    Added,
    Infeasible,
    /// The iteration cap or the time budget ran out (the status says which).
    OutOfBudget(QpStatus),
    Breakdown,
}

/// The iteration cap and wall-time deadline of one solve.
#[derive(Debug, Clone, Copy)]
struct Budget {
    max_iter: usize,
    deadline: Option<Instant>,
    /// The iteration count at which the clock is read next.
    next_clock: usize,
}

impl Budget {
    /// Iterations between two readings of the clock: a reading costs about as much as a
    /// few dozen flops, an iteration at least O(n²).
    const CLOCK_EVERY: usize = 16;

    fn new(max_iter: usize, deadline: Option<Instant>) -> Self {
        Budget {
            max_iter,
            deadline,
            next_clock: Self::CLOCK_EVERY,
        }
    }

    /// The status to stop with once `iter` iterations are done, if the budget is used up.
    #[inline]
    fn exhausted(&mut self, iter: usize) -> Option<QpStatus> {
        if iter >= self.max_iter {
            return Some(QpStatus::IterationLimit);
        }
        if iter >= self.next_clock {
            self.next_clock = iter + Self::CLOCK_EVERY;
            if self.deadline.is_some_and(|d| Instant::now() >= d) {
                return Some(QpStatus::TimeLimit);
            }
        }
        None
    }
}

/// The warm-start memory: problem dimensions and the active inequalities of the last solve.
#[derive(Debug, Clone, Default)]
struct WarmState {
    dims: (usize, usize, usize),
    active: Vec<usize>,
}

/// Preallocated buffers; resized only when the problem dimensions change.
///
/// Internal constraint slots: `0..m_eq` the equalities, then `m_eq + 2i` / `m_eq + 2i + 1`
/// the lower / upper side of row `i`, then `m_eq + 2m + 2i` / `+1` the bounds of `x_i`.
/// Matrices are column-major `n×n` flat vectors.
#[derive(Debug, Clone, Default)]
struct Workspace {
    n: usize,
    m_eq: usize,
    m: usize,
    lfac: Vec<f64>,
    j: Vec<f64>,
    r: Vec<f64>,
    /// `A_eqᵀ` and `Cᵀ`, so that each constraint normal is a contiguous column.
    at: Vec<f64>,
    ct: Vec<f64>,
    eq_norm: Vec<f64>,
    c_norm: Vec<f64>,
    kind: Vec<Kind>,
    beta: Vec<f64>,
    is_active: Vec<bool>,
    x: Vec<f64>,
    x_unc: Vec<f64>,
    cx: Vec<f64>,
    d: Vec<f64>,
    z: Vec<f64>,
    rr: Vec<f64>,
    w: Vec<f64>,
    act: Vec<usize>,
    u: Vec<f64>,
    /// Violated inequalities found by the last scan, as (distance, slot).
    cand: Vec<(f64, usize)>,
}

/// The dense Goldfarb–Idnani dual active-set solver (the fast default backend).
#[derive(Debug, Clone, Default)]
pub struct ActiveSetSolver {
    /// Tolerances, iteration cap and warm-start switch.
    pub settings: ActiveSetSettings,
    ws: Workspace,
    warm: Option<WarmState>,
    regularization_used: f64,
    last_was_warm: bool,
    /// Why the last solve ended as it did, when the status alone does not say.
    diagnostic: Option<String>,
}

#[inline]
fn dot(a: &[f64], b: &[f64]) -> f64 {
    // Four accumulators let the compiler vectorise without reassociation licence.
    let mut acc = [0.0f64; 4];
    let ca = a.chunks_exact(4);
    let cb = b.chunks_exact(4);
    let (ra, rb) = (ca.remainder(), cb.remainder());
    for (x, y) in ca.zip(cb) {
        acc[0] += x[0] * y[0];
        acc[1] += x[1] * y[1];
        acc[2] += x[2] * y[2];
        acc[3] += x[3] * y[3];
    }
    let mut s = (acc[0] + acc[2]) + (acc[1] + acc[3]);
    for (x, y) in ra.iter().zip(rb) {
        s += x * y;
    }
    s
}

#[inline]
fn axpy(alpha: f64, x: &[f64], y: &mut [f64]) {
    for (yi, xi) in y.iter_mut().zip(x) {
        *yi += alpha * xi;
    }
}

/// Four dot products with a shared right-hand side: `[x₀·y, x₁·y, x₂·y, x₃·y]`.
///
/// Loading `y` once for four columns cuts memory traffic almost in half compared with
/// four separate dots; these kernels carry most of the solver's work.
#[inline]
fn dot4(x0: &[f64], x1: &[f64], x2: &[f64], x3: &[f64], y: &[f64]) -> [f64; 4] {
    let n = y.len();
    let (x0, x1, x2, x3) = (&x0[..n], &x1[..n], &x2[..n], &x3[..n]);
    let mut a = [[0.0f64; 2]; 4];
    let pairs = n / 2;
    for p in 0..pairs {
        let i = 2 * p;
        let (y0, y1) = (y[i], y[i + 1]);
        a[0][0] += x0[i] * y0;
        a[0][1] += x0[i + 1] * y1;
        a[1][0] += x1[i] * y0;
        a[1][1] += x1[i + 1] * y1;
        a[2][0] += x2[i] * y0;
        a[2][1] += x2[i + 1] * y1;
        a[3][0] += x3[i] * y0;
        a[3][1] += x3[i + 1] * y1;
    }
    let mut out = [
        a[0][0] + a[0][1],
        a[1][0] + a[1][1],
        a[2][0] + a[2][1],
        a[3][0] + a[3][1],
    ];
    if n % 2 == 1 {
        let i = n - 1;
        out[0] += x0[i] * y[i];
        out[1] += x1[i] * y[i];
        out[2] += x2[i] * y[i];
        out[3] += x3[i] * y[i];
    }
    out
}

/// `y += a₀x₀ + a₁x₁ + a₂x₂ + a₃x₃` in one pass over `y`.
#[inline]
fn axpy4(a: [f64; 4], x0: &[f64], x1: &[f64], x2: &[f64], x3: &[f64], y: &mut [f64]) {
    let n = y.len();
    let (x0, x1, x2, x3) = (&x0[..n], &x1[..n], &x2[..n], &x3[..n]);
    for i in 0..n {
        y[i] += (a[0] * x0[i] + a[1] * x1[i]) + (a[2] * x2[i] + a[3] * x3[i]);
    }
}

/// Applies the plane rotation `(a, b) ← (c a + s b, −s a + c b)` to two slices.
#[inline]
fn rotate(c: f64, s: f64, a: &mut [f64], b: &mut [f64]) {
    for (ai, bi) in a.iter_mut().zip(b.iter_mut()) {
        let (p, q) = (*ai, *bi);
        *ai = c * p + s * q;
        *bi = -s * p + c * q;
    }
}

/// Two distinct columns `i < k` of a column-major matrix with `n` rows, mutably.
#[inline]
fn two_columns(m: &mut [f64], n: usize, i: usize, k: usize) -> (&mut [f64], &mut [f64]) {
    debug_assert!(i < k);
    let (lo, hi) = m.split_at_mut(k * n);
    (&mut lo[i * n..(i + 1) * n], &mut hi[..n])
}

impl ActiveSetSolver {
    /// A solver with default settings and no warm-start state.
    pub fn new() -> Self {
        Self::default()
    }

    /// A solver with the given settings.
    pub fn with_settings(settings: ActiveSetSettings) -> Self {
        ActiveSetSolver {
            settings,
            ..Self::default()
        }
    }

    /// This solver with the iteration cap `cap` (see [`ActiveSetSettings::max_iter`]).
    pub fn with_max_iterations(mut self, cap: usize) -> Self {
        self.settings.max_iter = Some(cap);
        self
    }

    /// This solver with the wall-time budget `limit` per solve, `None` for no budget (see
    /// [`ActiveSetSettings::time_limit`]).
    pub fn with_time_limit(mut self, limit: Option<Duration>) -> Self {
        self.settings.time_limit = limit;
        self
    }

    /// The diagonal shift δ added to H in the last solve (0 when H was positive definite).
    pub fn regularization_used(&self) -> f64 {
        self.regularization_used
    }

    /// Whether the last solve started from the previous active set.
    pub fn last_was_warm(&self) -> bool {
        self.last_was_warm
    }

    /// Sizes the workspace for a problem (allocating only when the dimensions change) and
    /// loads the constraint data.
    fn prepare(&mut self, p: &QpProblem) {
        let (n, m_eq, m) = (p.num_vars(), p.num_eq(), p.num_ineq());
        let ws = &mut self.ws;
        if ws.n != n || ws.m_eq != m_eq || ws.m != m || ws.j.len() != n * n {
            let total = m_eq + 2 * m + 2 * n;
            *ws = Workspace {
                n,
                m_eq,
                m,
                lfac: vec![0.0; n * n],
                j: vec![0.0; n * n],
                r: vec![0.0; n * n],
                at: vec![0.0; n * m_eq],
                ct: vec![0.0; n * m],
                eq_norm: vec![0.0; m_eq],
                c_norm: vec![0.0; m],
                kind: vec![Kind::Skip; total],
                beta: vec![0.0; total],
                is_active: vec![false; total],
                x: vec![0.0; n],
                x_unc: vec![0.0; n],
                cx: vec![0.0; m],
                d: vec![0.0; n],
                z: vec![0.0; n],
                rr: vec![0.0; n],
                w: vec![0.0; n],
                act: Vec::with_capacity(n),
                u: Vec::with_capacity(n),
                cand: Vec::with_capacity(total),
            };
        }
        // nalgebra stores column-major: entry (row k, column i) of an r-row matrix is at k + i·r.
        let a = p.a_eq.as_slice();
        for k in 0..m_eq {
            let col = &mut ws.at[k * n..(k + 1) * n];
            for (i, v) in col.iter_mut().enumerate() {
                *v = a[k + i * m_eq];
            }
            ws.eq_norm[k] = dot(col, col).sqrt();
            ws.kind[k] = Kind::Eq;
            ws.beta[k] = p.b_eq[k];
        }
        let c = p.c.as_slice();
        for k in 0..m {
            let col = &mut ws.ct[k * n..(k + 1) * n];
            for (i, v) in col.iter_mut().enumerate() {
                *v = c[k + i * m];
            }
            ws.c_norm[k] = dot(col, col).sqrt();
            set_pair(&mut ws.kind, &mut ws.beta, m_eq + 2 * k, p.l[k], p.u[k]);
        }
        for i in 0..n {
            set_pair(
                &mut ws.kind,
                &mut ws.beta,
                m_eq + 2 * m + 2 * i,
                p.lb[i],
                p.ub[i],
            );
        }
        ws.is_active.iter_mut().for_each(|a| *a = false);
        ws.act.clear();
        ws.u.clear();
    }

    /// Cholesky of `sym(H) + shift·I` into `lfac` (lower, column-major); Err(pivot, value) on failure.
    fn cholesky(&mut self, p: &QpProblem, shift: f64) -> Result<(), (usize, f64)> {
        cholesky_into(p.h.as_slice(), self.ws.n, shift, &mut self.ws.lfac)
    }

    /// `J = L⁻ᵀ` (upper triangular): column c of `L⁻¹` by forward substitution, stored as row c of J.
    fn invert_factor(&mut self) {
        let n = self.ws.n;
        let ws = &mut self.ws;
        let (lf, j, y) = (&ws.lfac, &mut ws.j, &mut ws.w);
        j.iter_mut().for_each(|v| *v = 0.0);
        for c in 0..n {
            y[c..].iter_mut().for_each(|v| *v = 0.0);
            y[c] = 1.0;
            for i in c..n {
                let yi = y[i] / lf[i + i * n];
                y[i] = yi;
                if yi != 0.0 {
                    let (_, tail) = y.split_at_mut(i + 1);
                    axpy(-yi, &lf[i * n + i + 1..(i + 1) * n], tail);
                }
            }
            for i in c..n {
                j[c + i * n] = y[i];
            }
        }
    }

    /// `nᵀ v` for the normal of slot `k`.
    #[inline]
    fn normal_dot(&self, k: usize, v: &[f64]) -> f64 {
        let ws = &self.ws;
        let (n, m_eq, m) = (ws.n, ws.m_eq, ws.m);
        if k < m_eq {
            dot(&ws.at[k * n..(k + 1) * n], v)
        } else if k < m_eq + 2 * m {
            let row = (k - m_eq) / 2;
            let s = dot(&ws.ct[row * n..(row + 1) * n], v);
            if lower_side(k, m_eq) {
                s
            } else {
                -s
            }
        } else {
            let i = (k - m_eq - 2 * m) / 2;
            if lower_side(k, m_eq) {
                v[i]
            } else {
                -v[i]
            }
        }
    }

    /// Norm of the normal of slot `k`.
    #[inline]
    fn normal_norm(&self, k: usize) -> f64 {
        let ws = &self.ws;
        if k < ws.m_eq {
            ws.eq_norm[k]
        } else if k < ws.m_eq + 2 * ws.m {
            ws.c_norm[(k - ws.m_eq) / 2]
        } else {
            1.0
        }
    }

    /// Slack `nᵀx − β` of an inequality slot `k` at the current x, using the cached `C x`.
    #[inline]
    fn slack_cached(&self, k: usize) -> f64 {
        let ws = &self.ws;
        let (m_eq, m) = (ws.m_eq, ws.m);
        let v = if k < m_eq + 2 * m {
            ws.cx[(k - m_eq) / 2]
        } else {
            ws.x[(k - m_eq - 2 * m) / 2]
        };
        let nx = if lower_side(k, m_eq) { v } else { -v };
        nx - ws.beta[k]
    }

    /// `d = Jᵀ n_k`.
    fn compute_d(&mut self, k: usize) {
        let ws = &mut self.ws;
        let (n, m_eq, m) = (ws.n, ws.m_eq, ws.m);
        if k < m_eq + 2 * m {
            let (col, sg) = if k < m_eq {
                (&ws.at[k * n..(k + 1) * n], 1.0)
            } else {
                let row = (k - m_eq) / 2;
                let sg = if lower_side(k, m_eq) { 1.0 } else { -1.0 };
                (&ws.ct[row * n..(row + 1) * n], sg)
            };
            let jm = &ws.j;
            let colj = |c: usize| &jm[c * n..(c + 1) * n];
            let mut c = 0;
            while c + 4 <= n {
                let r = dot4(colj(c), colj(c + 1), colj(c + 2), colj(c + 3), col);
                for (t, v) in r.iter().enumerate() {
                    ws.d[c + t] = sg * v;
                }
                c += 4;
            }
            for c in c..n {
                ws.d[c] = sg * dot(colj(c), col);
            }
        } else {
            // A bound's normal is ±e_i, so Jᵀn is (±) row i of J.
            let i = (k - m_eq - 2 * m) / 2;
            let sg = if lower_side(k, m_eq) { 1.0 } else { -1.0 };
            for c in 0..n {
                ws.d[c] = sg * ws.j[i + c * n];
            }
        }
    }

    /// `(‖d₂‖², dependent)` for the current `d`: is the new normal in the span of the active ones?
    fn dependency(&self) -> (f64, bool) {
        let ws = &self.ws;
        let q = ws.act.len();
        let d2sq = dot(&ws.d[q..], &ws.d[q..]);
        let dsq = d2sq + dot(&ws.d[..q], &ws.d[..q]);
        let tol = self.settings.dep_tol;
        (d2sq, d2sq <= tol * tol * dsq)
    }

    /// `z = J₂ d₂`, the step direction of the dual method (also half of a Householder update).
    fn compute_z(&mut self) {
        let ws = &mut self.ws;
        let (n, q) = (ws.n, ws.act.len());
        ws.z.iter_mut().for_each(|v| *v = 0.0);
        let jm = &ws.j;
        let colj = |c: usize| &jm[c * n..(c + 1) * n];
        let mut c = q;
        while c + 4 <= n {
            let a = [ws.d[c], ws.d[c + 1], ws.d[c + 2], ws.d[c + 3]];
            axpy4(a, colj(c), colj(c + 1), colj(c + 2), colj(c + 3), &mut ws.z);
            c += 4;
        }
        for c in c..n {
            axpy(ws.d[c], colj(c), &mut ws.z);
        }
    }

    /// Makes slot `k` active with multiplier `mult`, using `d = Jᵀn_k` (must be independent)
    /// and `z = J₂ d₂` (both for the current factors).
    fn add_active(&mut self, k: usize, mult: f64) {
        let ws = &mut self.ws;
        let n = ws.n;
        let q = ws.act.len();
        let len = n - q;
        if len > 1 {
            // Householder reflection P = I − β v vᵀ with P d₂ = α e₁, applied as J₂ ← J₂ P.
            let y = &ws.d[q..n];
            let ny = dot(y, y).sqrt();
            let alpha = if y[0] >= 0.0 { -ny } else { ny };
            let v = &mut ws.rr[..len];
            v.copy_from_slice(y);
            v[0] -= alpha;
            let vtv = dot(v, v);
            if vtv > 0.0 {
                let beta = 2.0 / vtv;
                // w = J₂ v = J₂ d₂ − α J₂ e₁ = z − α J[:, q]: z is already known.
                let w = &mut ws.w;
                w.copy_from_slice(&ws.z);
                axpy(-alpha, &ws.j[q * n..(q + 1) * n], w);
                for (jj, &vj) in v.iter().enumerate() {
                    axpy(-beta * vj, w, &mut ws.j[(q + jj) * n..(q + jj + 1) * n]);
                }
            }
            ws.d[q] = alpha;
            ws.d[q + 1..n].iter_mut().for_each(|x| *x = 0.0);
        }
        ws.r[q * n..q * n + q + 1].copy_from_slice(&ws.d[..q + 1]);
        ws.act.push(k);
        ws.u.push(mult);
        ws.is_active[k] = true;
    }

    /// Removes the active constraint at position `pos`; false if the update broke down.
    fn drop_active(&mut self, pos: usize) -> bool {
        let ws = &mut self.ws;
        let n = ws.n;
        let q = ws.act.len();
        // Shift R's columns left over the removed one: R becomes upper Hessenberg.
        for c in pos + 1..q {
            let (lo, hi) = ws.r.split_at_mut(c * n);
            lo[(c - 1) * n..(c - 1) * n + c + 1].copy_from_slice(&hi[..c + 1]);
        }
        // Givens rotations on rows (i, i+1) restore the triangle; J's columns follow.
        let mut ok = true;
        for i in pos..q - 1 {
            let a = ws.r[i + i * n];
            let b = ws.r[i + 1 + i * n];
            let h = a.hypot(b);
            if h == 0.0 || !h.is_finite() {
                ok = false;
                continue;
            }
            let (c, s) = (a / h, b / h);
            ws.r[i + i * n] = h;
            ws.r[i + 1 + i * n] = 0.0;
            for col in i + 1..q - 1 {
                let (p0, p1) = (ws.r[i + col * n], ws.r[i + 1 + col * n]);
                ws.r[i + col * n] = c * p0 + s * p1;
                ws.r[i + 1 + col * n] = -s * p0 + c * p1;
            }
            let (ja, jb) = two_columns(&mut ws.j, n, i, i + 1);
            rotate(c, s, ja, jb);
        }
        let k = ws.act.remove(pos);
        ws.u.remove(pos);
        ws.is_active[k] = false;
        ok
    }

    /// Sets x and u to the minimiser on the active set taken as equalities, from the factors.
    fn solve_on_active_set(&mut self) {
        let q = self.ws.act.len();
        // v = β − Nᵀx₀
        for jpos in 0..q {
            let k = self.ws.act[jpos];
            self.ws.rr[jpos] = self.ws.beta[k] - self.normal_dot(k, &self.ws.x_unc);
        }
        let ws = &mut self.ws;
        let n = ws.n;
        // y = R⁻ᵀ v (forward substitution; column jpos of R holds row jpos of Rᵀ).
        for jpos in 0..q {
            let s = dot(&ws.r[jpos * n..jpos * n + jpos], &ws.rr[..jpos]);
            ws.rr[jpos] = (ws.rr[jpos] - s) / ws.r[jpos + jpos * n];
        }
        // x = x₀ + J₁ y
        ws.x.copy_from_slice(&ws.x_unc);
        for jpos in 0..q {
            axpy(ws.rr[jpos], &ws.j[jpos * n..(jpos + 1) * n], &mut ws.x);
        }
        // u = R⁻¹ y (column-oriented back substitution)
        ws.u[..q].copy_from_slice(&ws.rr[..q]);
        for c in (0..q).rev() {
            let uc = ws.u[c] / ws.r[c + c * n];
            ws.u[c] = uc;
            let (lo, _) = ws.u.split_at_mut(c);
            axpy(-uc, &ws.r[c * n..c * n + c], lo);
        }
    }

    /// Step 2 of the dual method for the violated inequality `p`.
    fn add_constraint(&mut self, p: usize, iter: &mut usize, budget: &mut Budget) -> Step {
        let mut u_plus = 0.0;
        loop {
            if let Some(status) = budget.exhausted(*iter) {
                return Step::OutOfBudget(status);
            }
            self.compute_d(p);
            let n = self.ws.n;
            let q = self.ws.act.len();
            self.compute_z();
            {
                let ws = &mut self.ws;
                // r = R⁻¹ d₁ by column-oriented back substitution.
                ws.rr[..q].copy_from_slice(&ws.d[..q]);
                for c in (0..q).rev() {
                    let rc = ws.rr[c] / ws.r[c + c * n];
                    ws.rr[c] = rc;
                    let (rr_lo, _) = ws.rr.split_at_mut(c);
                    axpy(-rc, &ws.r[c * n..c * n + c], rr_lo);
                }
            }
            let (d2sq, dependent) = self.dependency();
            let s_p = self.normal_dot(p, &self.ws.x) - self.ws.beta[p];
            // Largest dual step keeping the active inequality multipliers nonnegative.
            let (mut t1, mut kdrop) = (f64::INFINITY, usize::MAX);
            for jpos in 0..q {
                let rj = self.ws.rr[jpos];
                if rj > 0.0 && self.ws.kind[self.ws.act[jpos]] == Kind::Ineq {
                    let t = self.ws.u[jpos].max(0.0) / rj;
                    if t < t1 {
                        t1 = t;
                        kdrop = jpos;
                    }
                }
            }
            if dependent && kdrop == usize::MAX {
                // No primal direction reaches p and no multiplier bounds the dual ray.
                return Step::Infeasible;
            }
            let t2 = if dependent {
                f64::INFINITY
            } else {
                (-s_p / d2sq).max(0.0)
            };
            let full = t2 <= t1;
            let t = if full { t2 } else { t1 };
            if !t.is_finite() {
                return Step::Breakdown;
            }
            {
                let ws = &mut self.ws;
                if !dependent && t > 0.0 {
                    axpy(t, &ws.z, &mut ws.x);
                }
                for jpos in 0..q {
                    ws.u[jpos] -= t * ws.rr[jpos];
                }
            }
            u_plus += t;
            *iter += 1;
            if full {
                self.add_active(p, u_plus);
                return Step::Added;
            }
            self.ws.u[kdrop] = 0.0;
            if !self.drop_active(kdrop) {
                return Step::Breakdown;
            }
        }
    }

    fn update_cx(&mut self) {
        let ws = &mut self.ws;
        let n = ws.n;
        let ct = &ws.ct;
        let row = |i: usize| &ct[i * n..(i + 1) * n];
        let mut i = 0;
        while i + 4 <= ws.m {
            let r = dot4(row(i), row(i + 1), row(i + 2), row(i + 3), &ws.x);
            ws.cx[i..i + 4].copy_from_slice(&r);
            i += 4;
        }
        for i in i..ws.m {
            ws.cx[i] = dot(row(i), &ws.x);
        }
    }

    /// One full solve into `out` (its buffers reused); `warm` lists the inequality slots
    /// active in the previous solve.
    fn run(
        &mut self,
        p: &QpProblem,
        warm: Option<&[usize]>,
        deadline: Option<Instant>,
        out: &mut QpSolution,
    ) {
        self.prepare(p);
        let (n, m_eq, m) = (self.ws.n, self.ws.m_eq, self.ws.m);
        let total = m_eq + 2 * m + 2 * n;
        let max_iter = self
            .settings
            .max_iter
            .unwrap_or(50 + 5 * (n + m_eq + 2 * m + 2 * n));
        let mut budget = Budget::new(max_iter, deadline);

        self.regularization_used = 0.0;
        if let Err((pivot, value)) = self.cholesky(p, 0.0) {
            let delta = convexity_shift(&p.h, self.settings.regularization);
            if let Err((pivot2, value2)) = self.cholesky(p, delta) {
                self.diagnostic = Some(format!(
                    "`H` is not positive semidefinite: Cholesky pivot {pivot2} of H + {delta:e}·I \
                     is {value2:e} (pivot {pivot} of H was {value:e})"
                ));
                out.status = QpStatus::NonConvex;
                out.x = DVector::zeros(n);
                out.objective = 0.0;
                out.iterations = 0;
                out.active_set.clear();
                return;
            }
            self.regularization_used = delta;
        }
        self.invert_factor();

        // Unconstrained minimiser x₀ = −J Jᵀ g (J is still upper triangular here).
        {
            let ws = &mut self.ws;
            ws.x_unc.iter_mut().for_each(|v| *v = 0.0);
            for c in 0..n {
                let col = &ws.j[c * n..c * n + c + 1];
                let wc = dot(col, &p.g.as_slice()[..c + 1]);
                axpy(-wc, col, &mut ws.x_unc[..c + 1]);
            }
        }

        let mut iter = 0usize;
        let mut status = QpStatus::Solved;
        let tol = self.settings.feas_tol;

        // Equality normals first (they are never dropped), skipping dependent ones.
        for k in 0..m_eq + 2 * m + 2 * n {
            if self.ws.kind[k] != Kind::Eq {
                continue;
            }
            self.compute_d(k);
            if !self.dependency().1 {
                self.compute_z();
                self.add_active(k, 0.0);
                iter += 1;
            }
        }
        // Warm start: the previous active inequalities, as if they were equalities.
        if let Some(list) = warm {
            for &k in list {
                if iter >= max_iter {
                    break;
                }
                if k >= total || self.ws.kind[k] != Kind::Ineq || self.ws.is_active[k] {
                    continue;
                }
                let companion = if lower_side(k, m_eq) { k + 1 } else { k - 1 };
                if self.ws.is_active[companion] {
                    continue;
                }
                self.compute_d(k);
                if !self.dependency().1 {
                    self.compute_z();
                    self.add_active(k, 0.0);
                    iter += 1;
                }
            }
        }
        // Minimiser on the active set; drop inequalities with negative multipliers until
        // the pair is dual feasible (only warm-started inequalities can be dropped here, so
        // this ends after at most one pass per warm-started constraint).
        loop {
            self.solve_on_active_set();
            let ws = &self.ws;
            let mut worst = (usize::MAX, 0.0);
            for (pos, &k) in ws.act.iter().enumerate() {
                if ws.kind[k] == Kind::Ineq && ws.u[pos] < worst.1 {
                    worst = (pos, ws.u[pos]);
                }
            }
            if worst.0 == usize::MAX {
                break;
            }
            if !self.drop_active(worst.0) {
                status = QpStatus::NumericalError;
                break;
            }
            iter += 1;
        }
        // Skipped (dependent) equalities must hold already: they stay in the span of the rest.
        let noise = rounding_noise(&self.ws.x);
        for k in 0..total {
            if self.ws.kind[k] == Kind::Eq && !self.ws.is_active[k] {
                let s = self.normal_dot(k, &self.ws.x) - self.ws.beta[k];
                if s.abs() > (tol + noise) * self.normal_norm(k).max(1.0) {
                    status = QpStatus::Infeasible;
                }
            }
        }

        // The dual iterations. A full scan of C x costs as much as a whole step, so one scan
        // lists all violated inequalities, most violated first (as distances), and they are
        // taken in that order, each re-checked against the current x, until the list runs
        // out; then the next scan. Any violated constraint is a valid choice in the dual
        // method; the ordering is only a heuristic.
        //
        // Termination: the first candidate of a scan is taken without a re-check (x has not
        // moved since the scan, and a second evaluation of its slack, rounded differently,
        // could disagree with the first and send the loop back to an identical scan
        // forever); the scan leaves out active slots and the other side of an active pair,
        // so every scan is followed by a counted iteration, and the budget bounds those.
        let mut cand = std::mem::take(&mut self.ws.cand);
        cand.clear();
        let mut next = 0usize;
        // Violation threshold per unit normal: the tolerance plus the rounding error of a
        // slack at the current magnitude of x (refreshed at each scan).
        let mut thresh = tol;
        let mut refinements = 0usize;
        while status == QpStatus::Solved {
            if let Some(s) = budget.exhausted(iter) {
                status = s;
                break;
            }
            let fresh = next == cand.len();
            if fresh {
                self.update_cx();
                cand.clear();
                next = 0;
                thresh = tol + rounding_noise(&self.ws.x);
                for k in m_eq..total {
                    if self.ws.kind[k] != Kind::Ineq || self.ws.is_active[k] {
                        continue;
                    }
                    let companion = if lower_side(k, m_eq) { k + 1 } else { k - 1 };
                    if self.ws.is_active[companion] {
                        continue;
                    }
                    let s = self.slack_cached(k);
                    let nn = self.normal_norm(k);
                    if s < -thresh * nn {
                        cand.push((if nn > 0.0 { s / nn } else { f64::NEG_INFINITY }, k));
                    }
                }
                if cand.is_empty() {
                    // Rounding at large |x| (a step from x₀ ~ 1e20 onto a bound of 1e3 keeps
                    // no digit of the bound) can leave the active constraints off; one step
                    // of iterative refinement puts x back on them, then scan again.
                    if refinements < MAX_REFINEMENTS && self.active_residual() > tol {
                        self.refine();
                        refinements += 1;
                        iter += 1;
                        continue;
                    }
                    break;
                }
                cand.sort_unstable_by(|a, b| a.0.total_cmp(&b.0));
            }
            let k = cand[next].1;
            next += 1;
            if !fresh {
                let companion = if lower_side(k, m_eq) { k + 1 } else { k - 1 };
                if self.ws.is_active[k] || self.ws.is_active[companion] {
                    continue;
                }
                let s = self.normal_dot(k, &self.ws.x) - self.ws.beta[k];
                if s >= -thresh * self.normal_norm(k) {
                    continue;
                }
            }
            status = match self.add_constraint(k, &mut iter, &mut budget) {
                Step::Added => QpStatus::Solved,
                Step::Infeasible => QpStatus::Infeasible,
                Step::OutOfBudget(s) => s,
                Step::Breakdown => QpStatus::NumericalError,
            };
        }
        self.ws.cand = cand;

        if out.x.len() != n {
            out.x = DVector::zeros(n);
        }
        out.x.as_mut_slice().copy_from_slice(&self.ws.x);
        let x = &out.x;
        if status == QpStatus::Solved && x.iter().any(|v| !v.is_finite()) {
            status = QpStatus::NumericalError;
            self.diagnostic = Some("the iterate became non-finite".into());
        }
        if status == QpStatus::Solved {
            // The scan's threshold allows for rounding at the magnitude of x; the answer
            // must still hold at the scale of each constraint's own data.
            if let Some((k, v)) = self.worst_violation() {
                status = QpStatus::NumericalError;
                self.diagnostic = Some(format!(
                    "the solution violates {:?} by {v:e} (‖x‖∞ = {:e}: precision lost to the \
                     magnitude of the data)",
                    self.slot_id(k),
                    x.amax()
                ));
            }
        }
        if status == QpStatus::Solved && self.regularization_used > 0.0 {
            status = self.check_regularised(p, x);
        }
        match status {
            QpStatus::IterationLimit => {
                self.diagnostic = Some(format!("iteration cap {max_iter} reached"));
            }
            QpStatus::TimeLimit => {
                let limit = self.settings.time_limit.unwrap_or_default();
                self.diagnostic = Some(format!(
                    "time budget {limit:?} used up after {iter} iterations"
                ));
            }
            _ => {}
        }
        out.objective = p.objective(&out.x);
        out.status = status;
        out.iterations = iter;
        self.report_active(&mut out.active_set);
    }

    /// The largest `|nᵀx − β| / ‖n‖` over the active constraints.
    fn active_residual(&self) -> f64 {
        let ws = &self.ws;
        ws.act.iter().fold(0.0f64, |a, &k| {
            let r = (self.normal_dot(k, &ws.x) - ws.beta[k]).abs();
            a.max(r / self.normal_norm(k).max(f64::MIN_POSITIVE))
        })
    }

    /// One step of iterative refinement on the active set: `x += J₁ R⁻ᵀ (β − Nᵀx)` and
    /// `u += R⁻¹ R⁻ᵀ (β − Nᵀx)`, which puts x back on the active constraints and keeps
    /// `H x + g = N u` (because `H J₁ = N R⁻¹`).
    fn refine(&mut self) {
        let q = self.ws.act.len();
        for jpos in 0..q {
            let k = self.ws.act[jpos];
            self.ws.rr[jpos] = self.ws.beta[k] - self.normal_dot(k, &self.ws.x);
        }
        let ws = &mut self.ws;
        let n = ws.n;
        for jpos in 0..q {
            let s = dot(&ws.r[jpos * n..jpos * n + jpos], &ws.rr[..jpos]);
            ws.rr[jpos] = (ws.rr[jpos] - s) / ws.r[jpos + jpos * n];
        }
        for jpos in 0..q {
            axpy(ws.rr[jpos], &ws.j[jpos * n..(jpos + 1) * n], &mut ws.x);
        }
        for c in (0..q).rev() {
            let dc = ws.rr[c] / ws.r[c + c * n];
            ws.u[c] += dc;
            let (lo, _) = ws.rr.split_at_mut(c);
            axpy(-dc, &ws.r[c * n..c * n + c], lo);
        }
    }

    /// The constraint violated worst beyond `FINAL_TOL · max(1, |β|/‖n‖)` (as a distance),
    /// with that distance; uses the `C x` of the last scan, which is of the current x.
    fn worst_violation(&self) -> Option<(usize, f64)> {
        let ws = &self.ws;
        let mut worst: Option<(usize, f64)> = None;
        for k in 0..ws.kind.len() {
            let nn = self.normal_norm(k).max(f64::MIN_POSITIVE);
            let s = match ws.kind[k] {
                Kind::Skip => continue,
                Kind::Eq if k < ws.m_eq => (self.normal_dot(k, &ws.x) - ws.beta[k]).abs(),
                Kind::Eq => self.slack_cached(k).abs(),
                Kind::Ineq => -self.slack_cached(k),
            } / nn;
            if s > FINAL_TOL * (ws.beta[k].abs() / nn).max(1.0) && worst.is_none_or(|w| s > w.1) {
                worst = Some((k, s));
            }
        }
        worst
    }

    /// The problem's name for internal slot `k`.
    fn slot_id(&self, k: usize) -> ConstraintId {
        let (m_eq, m) = (self.ws.m_eq, self.ws.m);
        let lower = k >= m_eq && lower_side(k, m_eq);
        if k < m_eq {
            ConstraintId::Equality(k)
        } else if k < m_eq + 2 * m {
            let i = (k - m_eq) / 2;
            if lower {
                ConstraintId::RowLower(i)
            } else {
                ConstraintId::RowUpper(i)
            }
        } else {
            let i = (k - m_eq - 2 * m) / 2;
            if lower {
                ConstraintId::BoundLower(i)
            } else {
                ConstraintId::BoundUpper(i)
            }
        }
    }

    /// The verdict on a solution of the regularised problem `H + δI` (H singular).
    ///
    /// The regularised minimiser `x` leaves the stationarity residual `−δ x` in the original
    /// problem. When that is negligible `x` solves the original problem. Otherwise the
    /// regularisation is what held `x`: either the objective decreases without bound along
    /// `d = x/‖x‖` (H d ≈ 0, gᵀd < 0, and d moves into every constraint's recession cone),
    /// which is [`QpStatus::Unbounded`], or the true minimiser lies beyond what δ lets x
    /// reach, which is a [`QpStatus::NumericalError`].
    fn check_regularised(&mut self, p: &QpProblem, x: &DVector<f64>) -> QpStatus {
        let delta = self.regularization_used;
        let xmax = x.amax();
        let hx = (&p.h + p.h.transpose()) * x * 0.5;
        let umax = self.ws.u.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        // The same scale as the KKT residual check of the tests: the terms that cancel.
        let scale = 1.0 + hx.amax() + p.g.amax() + umax;
        if delta * xmax <= STATIONARITY_TOL * scale {
            return QpStatus::Solved;
        }
        let d = x / xmax;
        let hd = &hx / xmax;
        let hmax = convexity_shift(&p.h, 1.0);
        let gd = p.g.dot(&d);
        let mut ray = hd.amax() <= RAY_TOL * hmax && gd < -RAY_TOL * p.g.amax();
        for i in 0..p.num_eq() {
            let a = p.a_eq.row(i);
            ray &= a.dot(&d.transpose()).abs() <= RAY_TOL * a.norm();
        }
        for i in 0..p.num_ineq() {
            let c = p.c.row(i);
            let cd = c.dot(&d.transpose());
            let cn = c.norm();
            ray &= !(p.l[i].is_finite() && cd < -RAY_TOL * cn);
            ray &= !(p.u[i].is_finite() && cd > RAY_TOL * cn);
        }
        for i in 0..p.num_vars() {
            ray &= !(p.lb[i].is_finite() && d[i] < -RAY_TOL);
            ray &= !(p.ub[i].is_finite() && d[i] > RAY_TOL);
        }
        if ray {
            self.diagnostic = Some(format!(
                "`H` is singular and the objective decreases without bound along a direction \
                 no constraint limits (slope gᵀd = {gd:e} along d = x/‖x‖∞, ‖x‖∞ = {xmax:e} \
                 under the regularisation H + {delta:e}·I)"
            ));
            QpStatus::Unbounded
        } else {
            self.diagnostic = Some(format!(
                "`H` is singular and the minimiser of H + {delta:e}·I (‖x‖∞ = {xmax:e}) leaves \
                 a stationarity residual {:e} against a scale {scale:e}: the minimiser lies \
                 beyond what the regularisation lets x reach",
                delta * xmax
            ));
            QpStatus::NumericalError
        }
    }

    /// The active set in the problem's terms, with the documented multiplier signs, into
    /// `out` (cleared first; its allocation kept).
    fn report_active(&self, out: &mut Vec<ActiveConstraint>) {
        let ws = &self.ws;
        let (m_eq, m) = (ws.m_eq, ws.m);
        out.clear();
        for (pos, &k) in ws.act.iter().enumerate() {
            let mult = ws.u[pos];
            if k < m_eq {
                out.push(ActiveConstraint {
                    id: ConstraintId::Equality(k),
                    multiplier: mult,
                });
                continue;
            }
            let (lo_id, hi_id) = if k < m_eq + 2 * m {
                let i = (k - m_eq) / 2;
                (ConstraintId::RowLower(i), ConstraintId::RowUpper(i))
            } else {
                let i = (k - m_eq - 2 * m) / 2;
                (ConstraintId::BoundLower(i), ConstraintId::BoundUpper(i))
            };
            let (id, multiplier) = if ws.kind[k] == Kind::Eq {
                // A pinned row or bound: report the side whose multiplier is nonnegative.
                if mult >= 0.0 {
                    (lo_id, mult)
                } else {
                    (hi_id, -mult)
                }
            } else if lower_side(k, m_eq) {
                (lo_id, mult)
            } else {
                (hi_id, mult)
            };
            out.push(ActiveConstraint { id, multiplier });
        }
        // Dependent equalities that were skipped still belong to the active set (multiplier 0).
        for k in 0..ws.kind.len() {
            if ws.kind[k] != Kind::Eq || ws.is_active[k] {
                continue;
            }
            let id = if k < m_eq {
                ConstraintId::Equality(k)
            } else if k < m_eq + 2 * m {
                ConstraintId::RowLower((k - m_eq) / 2)
            } else {
                ConstraintId::BoundLower((k - m_eq - 2 * m) / 2)
            };
            out.push(ActiveConstraint {
                id,
                multiplier: 0.0,
            });
        }
    }
}

/// Cholesky factor of `sym(H) + shift·I` (H column-major n×n) into `lf` (lower triangle,
/// column-major); `Err((pivot, value))` when a pivot is NaN or below `1e-14 · max diag`.
pub(crate) fn cholesky_into(
    h: &[f64],
    n: usize,
    shift: f64,
    lf: &mut [f64],
) -> Result<(), (usize, f64)> {
    let mut maxdiag: f64 = 0.0;
    for jc in 0..n {
        for i in jc..n {
            lf[i + jc * n] = 0.5 * (h[i + jc * n] + h[jc + i * n]);
        }
        lf[jc + jc * n] += shift;
        maxdiag = maxdiag.max(lf[jc + jc * n]);
    }
    // A pivot this small relative to the diagonal means H is singular to working precision.
    let floor = 1e-14 * maxdiag;
    for jc in 0..n {
        // Left-looking: subtract the contributions of the finished columns k < jc.
        let (lo, hi) = lf.split_at_mut(jc * n);
        let target = &mut hi[jc..n];
        let seg = |k: usize| &lo[k * n + jc..(k + 1) * n];
        let mut k = 0;
        while k + 4 <= jc {
            let a = [
                -lo[jc + k * n],
                -lo[jc + (k + 1) * n],
                -lo[jc + (k + 2) * n],
                -lo[jc + (k + 3) * n],
            ];
            axpy4(a, seg(k), seg(k + 1), seg(k + 2), seg(k + 3), target);
            k += 4;
        }
        for k in k..jc {
            axpy(-lo[jc + k * n], seg(k), target);
        }
        let piv = target[0];
        if piv.is_nan() || piv <= floor {
            return Err((jc, piv));
        }
        let s = piv.sqrt();
        let inv = 1.0 / s;
        target[0] = s;
        for v in &mut target[1..] {
            *v *= inv;
        }
    }
    Ok(())
}

/// The diagonal shift `regularization · max(1, max diag H)` tried when `H` is singular; a
/// Cholesky failure of `H + shift·I` proves `H` has an eigenvalue below about `−shift`.
pub(crate) fn convexity_shift(h: &nalgebra::DMatrix<f64>, regularization: f64) -> f64 {
    let n = h.nrows().min(h.ncols());
    let maxdiag = (0..n).map(|i| h[(i, i)]).fold(0.0f64, f64::max);
    regularization * maxdiag.max(1.0)
}

/// Refinement steps per solve (one is enough for the magnitudes a double can hold; the
/// second covers a refinement that itself makes a new constraint active).
const MAX_REFINEMENTS: usize = 2;

/// Largest violation of a returned solution, relative to the constraint's own scale
/// `max(1, |β|/‖n‖)`: 1000× the feasibility tolerance, so only precision lost to the
/// magnitude of the data (not the tolerances of the method) can exceed it.
const FINAL_TOL: f64 = 1e-6;

/// Relative stationarity residual below which a solution of the regularised problem also
/// solves the original one: the KKT tolerance asked of every solution (1e-7).
const STATIONARITY_TOL: f64 = 1e-7;

/// Relative tolerance of the unboundedness certificate `d`: far above the `O(δ‖x_b‖)` error
/// that the bounded part `x_b` of a regularised minimiser leaves in `d = x/‖x‖`, far below the
/// O(1) entries of a real direction of descent.
const RAY_TOL: f64 = 1e-6;

/// Rounding error of a slack `nᵀx − β` per unit of `‖n‖` at the magnitude of `x`.
///
/// A dot product of n terms errs by up to ~n·ε·Σ|nᵢxᵢ| in the worst case and ~√n·ε in
/// practice; 1024·ε·‖x‖∞ covers that for the sizes solved here. For ‖x‖∞ ≲ 10³ it is below
/// 1e-9 and changes nothing; at ‖x‖∞ ~ 10²⁰ (a gain of 1e20) it keeps rounding noise from
/// reading as a violation, which would otherwise add and drop the same constraints until
/// the iteration cap.
#[inline]
fn rounding_noise(x: &[f64]) -> f64 {
    let xmax = x.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    1024.0 * f64::EPSILON * xmax
}

/// Whether slot `k` (a row or bound slot) is the lower side of its pair.
#[inline]
fn lower_side(k: usize, m_eq: usize) -> bool {
    (k - m_eq) & 1 == 0
}

/// Classifies the two sides (slots `lo`, `lo + 1`) of a row or bound: `l = u` is one
/// equality, infinite sides vanish.
fn set_pair(kind: &mut [Kind], beta: &mut [f64], lo: usize, l: f64, u: f64) {
    let hi = lo + 1;
    if l == u {
        kind[lo] = Kind::Eq;
        beta[lo] = l;
        kind[hi] = Kind::Skip;
        beta[hi] = 0.0;
        return;
    }
    // Lower side: nᵀx = cᵀx ≥ l. Upper side: nᵀx = −cᵀx ≥ −u.
    kind[lo] = if l.is_finite() {
        Kind::Ineq
    } else {
        Kind::Skip
    };
    beta[lo] = if l.is_finite() { l } else { 0.0 };
    kind[hi] = if u.is_finite() {
        Kind::Ineq
    } else {
        Kind::Skip
    };
    beta[hi] = if u.is_finite() { -u } else { 0.0 };
}

impl QpSolver for ActiveSetSolver {
    fn name(&self) -> &'static str {
        "active-set"
    }

    fn solve(&mut self, p: &QpProblem) -> Result<QpSolution, QpError> {
        let mut out = QpSolution::empty();
        self.solve_into(p, &mut out)?;
        Ok(out)
    }

    fn solve_into(&mut self, p: &QpProblem, out: &mut QpSolution) -> Result<(), QpError> {
        self.diagnostic = None;
        p.validate()?;
        let dims = (p.num_vars(), p.num_eq(), p.num_ineq());
        if dims.0 == 0 {
            // Nothing to factor: the rows either hold at x = [] or not.
            self.warm = None;
            self.last_was_warm = false;
            self.regularization_used = 0.0;
            *out = solve_without_variables(p, self.settings.feas_tol);
            if out.status == QpStatus::Infeasible {
                self.diagnostic = Some("no variables, and a row does not hold at x = []".into());
            }
            return Ok(());
        }
        let deadline = self.settings.time_limit.map(|t| Instant::now() + t);
        // Take the previous active list out of `self` (no copy) while the solve runs.
        let mut warm_list = match self.warm.as_mut() {
            Some(w) if self.settings.warm_start && w.dims == dims => std::mem::take(&mut w.active),
            _ => Vec::new(),
        };
        let use_warm =
            self.warm.as_ref().is_some_and(|w| w.dims == dims) && self.settings.warm_start;
        self.run(p, use_warm.then_some(&warm_list[..]), deadline, out);
        self.last_was_warm = use_warm;
        if use_warm
            && matches!(
                out.status,
                QpStatus::IterationLimit | QpStatus::NumericalError
            )
        {
            // The warm start led somewhere bad: start again from scratch (same deadline).
            self.diagnostic = None;
            self.run(p, None, deadline, out);
            self.last_was_warm = false;
        }
        if out.status == QpStatus::Solved {
            warm_list.clear();
            let ws = &self.ws;
            warm_list.extend(ws.act.iter().copied().filter(|&k| ws.kind[k] == Kind::Ineq));
            self.warm = Some(WarmState {
                dims,
                active: warm_list,
            });
        } else {
            self.warm = None;
        }
        Ok(())
    }

    fn diagnostic(&self) -> Option<&str> {
        self.diagnostic.as_deref()
    }

    fn reset(&mut self) {
        self.warm = None;
    }
}
