//! A line-search SQP (Han–Powell) for [`Nlp`]: Gauss–Newton Hessian of the least-squares
//! cost, linearised constraints, a box trust region, QP subproblems solved by tact's own QP
//! backends, and backtracking on the ℓ1 merit φ = f + ν Σ|violations|.
//!
//! Convergence: the step ‖d‖∞ ≤ `step_tol`, the constraint violation ≤ `violation_tol` and
//! the KKT residual ‖∇f − Σλ∇c‖∞ ≤ `kkt_tol` (with the QP's multipliers; at the QP optimum it
//! equals ‖H d‖∞ when the trust box is inactive); or, at a point within `violation_tol`, a
//! line search that cannot lower the merit along a step ≤ 1e-4 (the distance queries' own
//! resolution is reached). A QP subproblem without solution means the
//! linearised constraints admit no step: the program is reported infeasible from this guess.

use super::{Eval, Nlp};
use nalgebra::{DMatrix, DVector};
use tact_framework::qp::{
    ActiveSetSolver, ClarabelSolver, ConstraintId, QpProblem, QpSolver, QpStatus,
};

/// SQP settings.
#[derive(Debug, Clone, PartialEq)]
pub struct SqpOptions {
    /// Iteration cap.
    pub max_iterations: usize,
    /// Step tolerance (∞-norm of d).
    pub step_tol: f64,
    /// Violation tolerance (largest equality residual or inequality violation).
    pub violation_tol: f64,
    /// KKT residual tolerance.
    pub kkt_tol: f64,
    /// Half-width of the trust box on every variable per iteration.
    pub trust: f64,
    /// QP backend: `active-set` or `clarabel`.
    pub backend: String,
}

impl Default for SqpOptions {
    fn default() -> Self {
        SqpOptions {
            max_iterations: 100,
            // 1e-9 rad / m / N: far below what the robot can realise.
            step_tol: 1e-9,
            // Two orders below the 1e-6 the independent check asks for.
            violation_tol: 1e-8,
            kkt_tol: 1e-5,
            // 0.3 rad or m: the linearisation of the kinematics stays good over such a step.
            trust: 0.3,
            backend: "active-set".into(),
        }
    }
}

/// How an SQP run ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SqpStatus {
    /// Step, violation and KKT residual under their tolerances.
    Converged,
    /// The iteration cap was reached first.
    IterationLimit,
    /// A QP subproblem had no feasible step: no posture satisfies the linearised constraints.
    Infeasible,
    /// No step length decreased the merit function.
    LineSearchFailed,
    /// The QP backend failed.
    QpFailure,
}

impl SqpStatus {
    /// The name written in RESULT.json.
    pub fn name(self) -> &'static str {
        match self {
            SqpStatus::Converged => "converged",
            SqpStatus::IterationLimit => "iteration_limit",
            SqpStatus::Infeasible => "infeasible",
            SqpStatus::LineSearchFailed => "line_search_failed",
            SqpStatus::QpFailure => "qp_failure",
        }
    }
}

/// The result of an SQP run.
#[derive(Debug, Clone)]
pub struct SqpResult {
    /// How it ended.
    pub status: SqpStatus,
    /// Last iterate.
    pub x: DVector<f64>,
    /// Iterations done.
    pub iterations: usize,
    /// Cost per iteration (the thesis' convergence plots).
    pub cost_history: Vec<f64>,
    /// Largest equality residual at x.
    pub eq_violation: f64,
    /// Largest inequality violation at x.
    pub ineq_violation: f64,
    /// Last KKT residual.
    pub kkt: f64,
    /// Last step norm.
    pub step: f64,
    /// Words on a failure (the QP's diagnostic, the most violated row).
    pub message: Option<String>,
}

/// Runs the SQP from `x0` (clamped into the variable bounds).
pub fn solve(nlp: &mut Nlp, x0: &DVector<f64>, opts: &SqpOptions) -> SqpResult {
    let n = nlp.n();
    let mut x = x0.clone();
    for i in 0..n {
        x[i] = x[i].clamp(nlp.lb[i], nlp.ub[i]);
    }
    let mut solver: Box<dyn QpSolver> = if opts.backend == "clarabel" {
        Box::new(ClarabelSolver::new())
    } else {
        Box::new(ActiveSetSolver::new())
    };
    let mut nu: f64 = 10.0;
    let mut history = Vec::new();
    let mut kkt = f64::INFINITY;
    let mut step = f64::INFINITY;
    let mut e = nlp.eval(&x, true);
    let finish = |status, x: DVector<f64>, e: &Eval, it, hist, kkt, step, msg, nlp: &Nlp| {
        let (eq, ineq) = e.violations(nlp, &x);
        SqpResult {
            status,
            x,
            iterations: it,
            cost_history: hist,
            eq_violation: eq,
            ineq_violation: ineq,
            kkt,
            step,
            message: msg,
        }
    };
    for it in 0..opts.max_iterations {
        history.push(e.cost);
        let grad = e.jr.transpose() * &e.residual;
        let h = e.jr.transpose() * &e.jr;
        // The trust box holds the robot variables and (u, v), where the linearisation of the
        // kinematics and the surface is only local; forces enter the rows (nearly) linearly.
        let boxed = |i: usize| {
            i < nlp.layout.robot || (i < nlp.layout.wheel(0) && (i - nlp.layout.robot) % 5 < 2)
        };
        // Wheel forces (~100 N) get a box of their own: their curvature is small.
        let trust = |i: usize| {
            if boxed(i) {
                opts.trust
            } else if i >= nlp.layout.wheel(0) {
                WHEEL_FORCE_TRUST
            } else {
                f64::INFINITY
            }
        };
        let lb = DVector::from_fn(n, |i, _| {
            let t = trust(i);
            (nlp.lb[i] - x[i]).max(-t)
        });
        let ub = DVector::from_fn(n, |i, _| {
            let t = trust(i);
            (nlp.ub[i] - x[i]).min(t)
        });
        // Rows that cannot reach their bound within the trust box stay satisfied by any
        // step: they are left out of the subproblem (most distance pairs are far apart).
        let reach = |i: usize| -> f64 {
            (0..n)
                .map(|k| e.ji[(i, k)].abs() * (ub[k] - lb[k]).min(2.0 * opts.trust))
                .sum()
        };
        let kept: Vec<usize> = (0..e.ci.len())
            .filter(|&i| {
                let slack = (e.ci[i] - e.il[i]).min(e.iu[i] - e.ci[i]);
                slack <= reach(i) + 1e-3
            })
            .collect();
        let ji = DMatrix::from_fn(kept.len(), n, |r, k| e.ji[(kept[r], k)]);
        let il = DVector::from_fn(kept.len(), |r, _| e.il[kept[r]] - e.ci[kept[r]]);
        let iu = DVector::from_fn(kept.len(), |r, _| e.iu[kept[r]] - e.ci[kept[r]]);
        let qp = QpProblem::new(h.clone(), grad.clone())
            .with_equalities(e.je.clone(), -&e.ce)
            .with_inequalities(ji, il, iu)
            .with_bounds(lb.clone(), ub.clone());
        let mut sol = match solver.solve(&qp) {
            Ok(s) => s,
            Err(err) => {
                return finish(
                    SqpStatus::QpFailure,
                    x,
                    &e,
                    it,
                    history,
                    kkt,
                    step,
                    Some(err.to_string()),
                    nlp,
                )
            }
        };
        solver.reset();
        let mut elastic = false;
        if sol.status == QpStatus::Infeasible {
            // Elastic mode: the linearised rows may be violated at an ℓ1 price, so the step
            // still lowers the violation; an infeasible program ends with violation > 0.
            elastic = true;
            sol = match solver.solve(&elastic_qp(&qp, nu.max(ELASTIC_PENALTY))) {
                Ok(s) => s,
                Err(err) => {
                    return finish(
                        SqpStatus::QpFailure,
                        x,
                        &e,
                        it,
                        history,
                        kkt,
                        step,
                        Some(err.to_string()),
                        nlp,
                    )
                }
            };
            solver.reset();
            sol.x = sol.x.rows(0, n).into_owned();
        }
        match sol.status {
            QpStatus::Solved | QpStatus::SolvedInaccurate => {}
            QpStatus::Infeasible => {
                let msg = most_violated(nlp, &e);
                return finish(
                    SqpStatus::Infeasible,
                    x,
                    &e,
                    it,
                    history,
                    kkt,
                    step,
                    Some(msg),
                    nlp,
                );
            }
            other => {
                let msg = format!(
                    "QP subproblem ended {other}{}",
                    solver
                        .diagnostic()
                        .map(|d| format!(": {d}"))
                        .unwrap_or_default()
                );
                return finish(
                    SqpStatus::QpFailure,
                    x,
                    &e,
                    it,
                    history,
                    kkt,
                    step,
                    Some(msg),
                    nlp,
                );
            }
        }
        let d = sol.x;
        // KKT residual of the program at x with the QP's multipliers, the trust box left out.
        let mut lag = grad.clone();
        let mut max_lambda: f64 = 0.0;
        for a in sol.active_set.iter().filter(|_| !elastic) {
            let box_side = match a.id {
                ConstraintId::BoundLower(i) => lb[i] > nlp.lb[i] - x[i],
                ConstraintId::BoundUpper(i) => ub[i] < nlp.ub[i] - x[i],
                _ => false,
            };
            if box_side {
                continue;
            }
            lag -= a.id.normal(&qp) * a.multiplier;
            max_lambda = max_lambda.max(a.multiplier.abs());
        }
        kkt = lag.amax();
        step = d.amax();
        if elastic {
            kkt = f64::INFINITY;
        }
        let (eqv, inv) = e.violations(nlp, &x);
        if step <= opts.step_tol && eqv.max(inv) > opts.violation_tol && elastic {
            let msg = most_violated(nlp, &e);
            return finish(
                SqpStatus::Infeasible,
                x,
                &e,
                it,
                history,
                kkt,
                step,
                Some(msg),
                nlp,
            );
        }
        if step <= opts.step_tol && eqv.max(inv) <= opts.violation_tol {
            return finish(
                SqpStatus::Converged,
                x,
                &e,
                it,
                history,
                kkt,
                step,
                None,
                nlp,
            );
        }
        if kkt <= opts.kkt_tol && eqv.max(inv) <= opts.violation_tol && step <= 1e-6 {
            return finish(
                SqpStatus::Converged,
                x,
                &e,
                it,
                history,
                kkt,
                step,
                None,
                nlp,
            );
        }
        nu = nu.max(1.5 * max_lambda);
        if elastic {
            nu = nu.max(ELASTIC_PENALTY);
        }
        if std::env::var_os("TACT_PG_TRACE").is_some() {
            eprintln!(
                "sqp {it}: cost {:.6e} eq {eqv:.3e} ineq {inv:.3e} |d| {step:.3e} kkt {kkt:.3e} nu {nu:.1e} elastic {elastic}",
                e.cost
            );
        }
        let phi0 = e.cost + nu * e.l1_violation();
        // Directional derivative of the merit along d: the cost's, and the drop of the ℓ1
        // violation from its value at x to that of the linearised rows at x + d.
        let lin = linear_violation(&e, &d);
        let slope = grad.dot(&d) - nu * (e.l1_violation() - lin);
        let mut alpha = 1.0;
        let accepted = loop {
            let xt = &x + &d * alpha;
            let et = nlp.eval(&xt, false);
            let phi = et.cost + nu * et.l1_violation();
            if phi <= phi0 + 1e-4 * alpha * slope.min(0.0)
                || (alpha == 1.0 && phi <= phi0 && slope >= 0.0)
            {
                break Some(xt);
            }
            alpha *= 0.5;
            if alpha < 1e-10 {
                break None;
            }
        };
        let Some(xn) = accepted else {
            // A stalled line search at a feasible point with a tiny step: the merit cannot
            // be lowered within the resolution of the distance queries (GJK, ~1e-7 m).
            if eqv.max(inv) <= opts.violation_tol && step <= STALL_STEP {
                return finish(
                    SqpStatus::Converged,
                    x,
                    &e,
                    it + 1,
                    history,
                    kkt,
                    step,
                    None,
                    nlp,
                );
            }
            return finish(
                SqpStatus::LineSearchFailed,
                x,
                &e,
                it + 1,
                history,
                kkt,
                step,
                Some(format!(
                    "no step along d (|d| = {step:.3e}) lowers the merit function"
                )),
                nlp,
            );
        };
        x = xn;
        e = nlp.eval(&x, true);
    }
    let (eqv, inv) = e.violations(nlp, &x);
    let msg = format!(
        "{} iterations: violation {:.3e}, step {step:.3e}, KKT {kkt:.3e}",
        opts.max_iterations,
        eqv.max(inv)
    );
    finish(
        SqpStatus::IterationLimit,
        x,
        &e,
        opts.max_iterations,
        history,
        kkt,
        step,
        Some(msg),
        nlp,
    )
}

/// The most violated row at the current point, in words.
fn most_violated(nlp: &Nlp, e: &Eval) -> String {
    let mut worst = (0.0, String::from("none"));
    for i in 0..e.ce.len() {
        if e.ce[i].abs() > worst.0 {
            worst = (e.ce[i].abs(), nlp.eq_names[i].clone());
        }
    }
    for i in 0..e.ci.len() {
        let v = (e.il[i] - e.ci[i]).max(e.ci[i] - e.iu[i]);
        if v > worst.0 {
            worst = (v, nlp.ineq_names[i].clone());
        }
    }
    format!(
        "the linearised constraints admit no step within the trust box; most violated: {} ({:.3e})",
        worst.1, worst.0
    )
}

/// Half-width of the trust box on the wheel forces per iteration (N, a third of Pepper's weight).
const WHEEL_FORCE_TRUST: f64 = 100.0;
/// Largest step (∞-norm) accepted as converged when the line search stalls at a feasible point.
const STALL_STEP: f64 = 1e-4;

/// ℓ1 penalty of the elastic QP's slacks, at least (per unit of violation, against a cost of
/// order 1): large enough that the step removes the violation whenever it can.
const ELASTIC_PENALTY: f64 = 1e3;

/// The QP with a slack on every row: A d + c = s⁺ − s⁻, and each inequality side relaxed by
/// its own s ≥ 0, at the price `penalty` per unit (plus a tiny curvature for the backends).
fn elastic_qp(qp: &QpProblem, penalty: f64) -> QpProblem {
    let n = qp.num_vars();
    let me = qp.num_eq();
    let mi = qp.num_ineq();
    let ns = 2 * me + 2 * mi;
    let m = n + ns;
    let mut h = DMatrix::zeros(m, m);
    h.view_mut((0, 0), (n, n)).copy_from(&qp.h);
    for i in n..m {
        h[(i, i)] = 1e-8;
    }
    let mut g = DVector::from_element(m, penalty);
    g.rows_mut(0, n).copy_from(&qp.g);
    let mut a = DMatrix::zeros(me, m);
    a.view_mut((0, 0), (me, n)).copy_from(&qp.a_eq);
    for i in 0..me {
        a[(i, n + 2 * i)] = 1.0;
        a[(i, n + 2 * i + 1)] = -1.0;
    }
    // Row i becomes two one-sided rows: C d + s_l ≥ l and C d − s_u ≤ u.
    let mut c = DMatrix::zeros(2 * mi, m);
    let mut l = DVector::from_element(2 * mi, f64::NEG_INFINITY);
    let mut u = DVector::from_element(2 * mi, f64::INFINITY);
    for i in 0..mi {
        let (sl, su) = (n + 2 * me + 2 * i, n + 2 * me + 2 * i + 1);
        c.view_mut((2 * i, 0), (1, n)).copy_from(&qp.c.row(i));
        c[(2 * i, sl)] = 1.0;
        l[2 * i] = if qp.l[i].is_finite() {
            qp.l[i]
        } else {
            f64::NEG_INFINITY
        };
        c.view_mut((2 * i + 1, 0), (1, n)).copy_from(&qp.c.row(i));
        c[(2 * i + 1, su)] = -1.0;
        u[2 * i + 1] = if qp.u[i].is_finite() {
            qp.u[i]
        } else {
            f64::INFINITY
        };
    }
    let mut lb = DVector::zeros(m);
    let mut ub = DVector::from_element(m, f64::INFINITY);
    lb.rows_mut(0, n).copy_from(&qp.lb);
    ub.rows_mut(0, n).copy_from(&qp.ub);
    QpProblem::new(h, g)
        .with_equalities(a, qp.b_eq.clone())
        .with_inequalities(c, l, u)
        .with_bounds(lb, ub)
}

/// ℓ1 violation of the rows linearised at the current point, after the step d.
fn linear_violation(e: &Eval, d: &DVector<f64>) -> f64 {
    let ce = &e.ce + &e.je * d;
    let ci = &e.ci + &e.ji * d;
    let mut s: f64 = ce.iter().map(|c| c.abs()).sum();
    for i in 0..ci.len() {
        s += (e.il[i] - ci[i]).max(0.0) + (ci[i] - e.iu[i]).max(0.0);
    }
    s
}
