//! Cross-checks of the QP backends: agreement on random and degenerate problems,
//! infeasibility, analytic cases, KKT conditions, warm starts and the JSON format.

use nalgebra::{DMatrix, DVector};
use proptest::prelude::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use tact_framework::qp::generate::{whole_body_like, whole_body_sequence};
use tact_framework::qp::{
    ActiveSetSettings, ActiveSetSolver, ClarabelSolver, ConstraintId, QpError, QpProblem,
    QpSolution, QpSolver, QpStatus,
};

const INF: f64 = f64::INFINITY;

/// Agreement between the two backends on x, relative to the size of x (the brief's 1e-6).
const AGREE_TOL: f64 = 1e-6;
/// KKT residual tolerance (the brief's 1e-7), relative to the problem's scale.
const KKT_TOL: f64 = 1e-7;

fn uniform(rng: &mut ChaCha8Rng, lo: f64, hi: f64) -> f64 {
    rng.random_range(lo..hi)
}

/// A random feasible QP built around a known point `x0`; `case` selects a degeneracy.
///
/// Cases: 0 plain, 1 duplicated rows, 2 rows that are linear combinations of others,
/// 3 an equality repeated as an inequality row, 4 many constraints active (the unconstrained
/// minimiser lies far outside, constraints tight at x0), 5 pinned bounds and identity rows
/// duplicating bounds, 6 zero-width rows.
fn random_feasible(seed: u64, case: u64) -> (QpProblem, DVector<f64>) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let n = rng.random_range(2..=10usize);
    let m_raw = DMatrix::from_fn(n, n, |_, _| uniform(&mut rng, -1.0, 1.0));
    let h = m_raw.transpose() * &m_raw + DMatrix::identity(n, n) * uniform(&mut rng, 0.1, 1.0);
    let x0 = DVector::from_fn(n, |_, _| uniform(&mut rng, -1.0, 1.0));
    let mut g = DVector::from_fn(n, |_, _| uniform(&mut rng, -5.0, 5.0));
    if case == 4 {
        // Minimiser pulled far from x0 so that many of the rows tight at x0 bind.
        let dir = DVector::from_fn(n, |_, _| uniform(&mut rng, -10.0, 10.0));
        g = -(&h * (&x0 + dir));
    }

    let m_eq = rng.random_range(0..=(n - 1).min(3));
    let a_eq = DMatrix::from_fn(m_eq, n, |_, _| uniform(&mut rng, -1.0, 1.0));
    let b_eq = &a_eq * &x0;

    let m = rng.random_range(0..=2 * n);
    let mut rows: Vec<DVector<f64>> = (0..m)
        .map(|_| DVector::from_fn(n, |_, _| uniform(&mut rng, -1.0, 1.0)))
        .collect();
    match case {
        1 if !rows.is_empty() => {
            for _ in 0..3 {
                let i = rng.random_range(0..rows.len());
                rows.push(rows[i].clone());
            }
        }
        2 if rows.len() >= 2 => {
            for _ in 0..3 {
                let i = rng.random_range(0..rows.len());
                let j = rng.random_range(0..rows.len());
                let (a, b) = (uniform(&mut rng, -2.0, 2.0), uniform(&mut rng, -2.0, 2.0));
                rows.push(&rows[i] * a + &rows[j] * b);
            }
        }
        3 if m_eq > 0 => {
            for k in 0..m_eq {
                rows.push(a_eq.row(k).transpose());
            }
        }
        5 => {
            for _ in 0..2 {
                let i = rng.random_range(0..n);
                rows.push(DVector::from_fn(n, |k, _| if k == i { 1.0 } else { 0.0 }));
            }
        }
        _ => {}
    }
    let mtot = rows.len();
    let c = DMatrix::from_fn(mtot, n, |i, j| rows[i][j]);
    let cx = &c * &x0;
    let mut l = DVector::zeros(mtot);
    let mut u = DVector::zeros(mtot);
    for i in 0..mtot {
        let kind = if case == 4 {
            // Mostly tight at x0, so the solution has many active rows.
            [3, 5, 3, 5, 0][rng.random_range(0..5usize)]
        } else if case == 6 {
            [4, 0, 1, 2][rng.random_range(0..4usize)]
        } else {
            rng.random_range(0..6usize)
        };
        let (a, b) = (uniform(&mut rng, 0.0, 1.0), uniform(&mut rng, 0.0, 1.0));
        let (lo, hi) = match kind {
            0 => (cx[i] - a, cx[i] + b),
            1 => (cx[i] - 0.5 * a, INF),
            2 => (-INF, cx[i] + 0.5 * b),
            3 => (cx[i], if b < 0.5 { INF } else { cx[i] + b }),
            4 => (cx[i], cx[i]),
            _ => (if a < 0.5 { -INF } else { cx[i] - a }, cx[i]),
        };
        l[i] = lo;
        u[i] = hi;
    }
    let mut lb = DVector::from_element(n, -INF);
    let mut ub = DVector::from_element(n, INF);
    for i in 0..n {
        let r = rng.random_range(0..10usize);
        let (a, b) = (uniform(&mut rng, 0.0, 2.0), uniform(&mut rng, 0.0, 2.0));
        match r {
            0..=2 => {}
            3..=5 => {
                lb[i] = x0[i] - a;
                ub[i] = x0[i] + b;
            }
            6 => lb[i] = x0[i] - a,
            7 => ub[i] = x0[i] + b,
            _ => {
                if case == 5 {
                    lb[i] = x0[i];
                    ub[i] = x0[i];
                } else {
                    lb[i] = x0[i] - 0.1 * a;
                    ub[i] = x0[i] + 0.1 * b;
                }
            }
        }
    }
    let p = QpProblem::new(h, g)
        .with_equalities(a_eq, b_eq)
        .with_inequalities(c, l, u)
        .with_bounds(lb, ub);
    (p, x0)
}

fn scale_of(x: &DVector<f64>) -> f64 {
    1.0 + x.amax()
}

/// Stationarity, primal feasibility, dual feasibility and complementary slackness.
fn assert_kkt(p: &QpProblem, s: &QpSolution, what: &str) {
    let x = &s.x;
    let hs = (&p.h + p.h.transpose()) * 0.5;
    let mut res = &hs * x + &p.g;
    for a in &s.active_set {
        res -= a.id.normal(p) * a.multiplier;
    }
    // Residuals compared with the size of the terms that cancel in them.
    let scale = 1.0
        + (&hs * x).amax()
        + p.g.amax()
        + s.active_set
            .iter()
            .fold(0.0f64, |m, a| m.max(a.multiplier.abs()));
    assert!(
        res.amax() <= KKT_TOL * scale,
        "{what}: stationarity residual {:e} (scale {scale})",
        res.amax()
    );
    let viol = p.max_violation(x);
    assert!(
        viol <= KKT_TOL * scale_of(x),
        "{what}: primal violation {viol:e}"
    );
    for a in &s.active_set {
        let n = a.id.normal(p);
        let nx = n.dot(x);
        let beta = match a.id {
            ConstraintId::Equality(i) => p.b_eq[i],
            ConstraintId::RowLower(i) => p.l[i],
            ConstraintId::RowUpper(i) => -p.u[i],
            ConstraintId::BoundLower(i) => p.lb[i],
            ConstraintId::BoundUpper(i) => -p.ub[i],
        };
        assert!(
            beta.is_finite(),
            "{what}: active constraint {:?} has an infinite side",
            a.id
        );
        if a.id.is_inequality() {
            assert!(
                a.multiplier >= -KKT_TOL * scale,
                "{what}: negative multiplier {:?}",
                a
            );
        }
        let slack = nx - beta;
        assert!(
            (slack * a.multiplier).abs() <= KKT_TOL * scale * scale_of(x),
            "{what}: complementarity {:e} for {:?}",
            slack * a.multiplier,
            a.id
        );
    }
}

fn assert_finite_if_solved(s: &QpSolution, what: &str) {
    if s.status.is_solved() {
        assert!(
            s.x.iter().all(|v| v.is_finite()),
            "{what}: non-finite x with status {:?}",
            s.status
        );
    }
}

fn agree(p: &QpProblem, what: &str) -> (QpSolution, QpSolution) {
    let mut a = ActiveSetSolver::new();
    let mut c = ClarabelSolver::new();
    let sa = a.solve(p).unwrap();
    let sc = c.solve(p).unwrap();
    assert_finite_if_solved(&sa, what);
    assert_finite_if_solved(&sc, what);
    assert_eq!(sa.status, QpStatus::Solved, "{what}: active-set status");
    assert_eq!(sc.status, QpStatus::Solved, "{what}: clarabel status");
    let diff = (&sa.x - &sc.x).amax();
    assert!(
        diff <= AGREE_TOL * scale_of(&sa.x),
        "{what}: backends differ by {diff:e}\nactive-set {}\nclarabel {}\nproblem {}",
        sa.x,
        sc.x,
        p.to_json_string().unwrap()
    );
    assert_kkt(p, &sa, what);
    (sa, sc)
}

#[test]
fn backends_agree_on_1400_random_feasible_problems() {
    // 200 seeds for each of the 7 cases: ≥ 1000 problems with every degeneracy well covered.
    let mut total_active = 0usize;
    for seed in 0..1400u64 {
        let case = seed % 7;
        let (p, x0) = random_feasible(seed, case);
        assert!(
            p.max_violation(&x0) <= 1e-12,
            "generator must produce a feasible point"
        );
        let (sa, _) = agree(&p, &format!("seed {seed} case {case}"));
        total_active += sa.active_set.len();
    }
    // The suite must actually exercise constraints: on average more than one active each.
    assert!(
        total_active > 1400,
        "only {total_active} active constraints in total"
    );
}

#[test]
fn many_active_constraints_case_really_has_many_active() {
    // Case 4 is meant to bind several constraints: check that it does on average.
    let mut sum = 0usize;
    let mut count = 0usize;
    for seed in 0..100u64 {
        let (p, _) = random_feasible(seed * 7 + 4, 4);
        let s = ActiveSetSolver::new().solve(&p).unwrap();
        assert_eq!(s.status, QpStatus::Solved);
        sum += s.active_set.len();
        count += 1;
    }
    // Two per problem on average is already "many" for n between 2 and 10.
    assert!(
        sum as f64 / count as f64 >= 2.0,
        "mean active {}",
        sum as f64 / count as f64
    );
}

fn infeasible_status(p: &QpProblem) -> (QpStatus, QpStatus) {
    let sa = ActiveSetSolver::new().solve(p).unwrap();
    let sc = ClarabelSolver::new().solve(p).unwrap();
    (sa.status, sc.status)
}

#[test]
fn contradictory_bound_and_row_are_infeasible() {
    // x1 ≥ 1 (row) and x1 ≤ 0 (bound).
    let p = QpProblem::new(DMatrix::identity(2, 2), DVector::from_vec(vec![0.3, -0.2]))
        .with_inequalities(
            DMatrix::from_row_slice(1, 2, &[1.0, 0.0]),
            DVector::from_vec(vec![1.0]),
            DVector::from_vec(vec![INF]),
        )
        .with_bounds(
            DVector::from_vec(vec![-INF, -INF]),
            DVector::from_vec(vec![0.0, INF]),
        );
    assert_eq!(
        infeasible_status(&p),
        (QpStatus::Infeasible, QpStatus::Infeasible)
    );
}

#[test]
fn inconsistent_equalities_are_infeasible() {
    // x1 + x2 = 1 and x1 + x2 = 2.
    let p = QpProblem::new(DMatrix::identity(3, 3), DVector::zeros(3)).with_equalities(
        DMatrix::from_row_slice(2, 3, &[1.0, 1.0, 0.0, 1.0, 1.0, 0.0]),
        DVector::from_vec(vec![1.0, 2.0]),
    );
    assert_eq!(
        infeasible_status(&p),
        (QpStatus::Infeasible, QpStatus::Infeasible)
    );
}

#[test]
fn equality_against_row_and_bound_is_infeasible() {
    // x1 = 5 but the row x1 + 0·x2 ≤ 1 and, separately, the bound x1 ≤ 1.
    let base = QpProblem::new(DMatrix::identity(2, 2), DVector::zeros(2)).with_equalities(
        DMatrix::from_row_slice(1, 2, &[1.0, 0.0]),
        DVector::from_vec(vec![5.0]),
    );
    let p1 = base.clone().with_inequalities(
        DMatrix::from_row_slice(1, 2, &[1.0, 0.0]),
        DVector::from_vec(vec![-INF]),
        DVector::from_vec(vec![1.0]),
    );
    let p2 = base.with_bounds(
        DVector::from_vec(vec![-INF, -INF]),
        DVector::from_vec(vec![1.0, INF]),
    );
    assert_eq!(
        infeasible_status(&p1),
        (QpStatus::Infeasible, QpStatus::Infeasible)
    );
    assert_eq!(
        infeasible_status(&p2),
        (QpStatus::Infeasible, QpStatus::Infeasible)
    );
}

#[test]
fn random_infeasible_problems_are_reported_by_both() {
    // 60 random problems made infeasible in three different ways (20 each).
    for seed in 0..60u64 {
        let (mut p, x0) = random_feasible(10_000 + seed, seed % 7);
        let n = p.num_vars();
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let c = DVector::from_fn(n, |_, _| uniform(&mut rng, -1.0, 1.0));
        let v = c.dot(&x0);
        match seed % 3 {
            0 => {
                // Two rows: cᵀx ≥ v + 1 and cᵀx ≤ v.
                let m = p.num_ineq();
                let mut cm = p.c.clone().insert_rows(m, 2, 0.0);
                cm.row_mut(m).copy_from(&c.transpose());
                cm.row_mut(m + 1).copy_from(&c.transpose());
                p.c = cm;
                p.l = p.l.clone().push(v + 1.0).push(-INF);
                p.u = p.u.clone().push(INF).push(v);
            }
            1 => {
                // Two inconsistent equalities along c.
                let m = p.num_eq();
                let mut am = p.a_eq.clone().insert_rows(m, 2, 0.0);
                am.row_mut(m).copy_from(&c.transpose());
                am.row_mut(m + 1).copy_from(&(c.transpose() * 2.0));
                p.a_eq = am;
                p.b_eq = p.b_eq.clone().push(v).push(2.0 * v + 0.5);
            }
            _ => {
                // A pinned variable outside a row's range: x_0 = x0_0 + 2 with |x_0 − x0_0| ≤ 1.
                let m = p.num_ineq();
                let mut cm = p.c.clone().insert_rows(m, 1, 0.0);
                cm[(m, 0)] = 1.0;
                p.c = cm;
                p.l = p.l.clone().push(x0[0] - 1.0);
                p.u = p.u.clone().push(x0[0] + 1.0);
                p.lb[0] = x0[0] + 2.0;
                p.ub[0] = x0[0] + 2.0;
            }
        }
        p.validate().unwrap();
        assert_eq!(
            infeasible_status(&p),
            (QpStatus::Infeasible, QpStatus::Infeasible),
            "seed {seed}: {}",
            p.to_json_string().unwrap()
        );
    }
}

#[test]
fn unconstrained_minimiser_is_minus_h_inverse_g() {
    let (p0, _) = random_feasible(77, 0);
    let p = QpProblem::new(p0.h.clone(), p0.g.clone());
    let expected = -p.h.clone().cholesky().unwrap().solve(&p.g);
    for mut s in [
        Box::new(ActiveSetSolver::new()) as Box<dyn QpSolver>,
        Box::new(ClarabelSolver::new()),
    ] {
        let r = s.solve(&p).unwrap();
        assert_eq!(r.status, QpStatus::Solved);
        // 1e-9: the active-set solver is exact here; clarabel converges in one Newton step.
        assert!((&r.x - &expected).amax() < 1e-9, "{}: {}", s.name(), r.x);
        assert!(r.active_set.is_empty());
    }
}

#[test]
fn identity_hessian_projects_onto_the_box() {
    // min ½‖x − y‖² over lb ≤ x ≤ ub is clamp(y, lb, ub).
    let y = DVector::from_vec(vec![3.0, -2.0, 0.5, 10.0, -0.25]);
    let lb = DVector::from_vec(vec![-1.0, -1.0, -1.0, -INF, 0.0]);
    let ub = DVector::from_vec(vec![1.0, 1.0, 1.0, 4.0, INF]);
    let p = QpProblem::new(DMatrix::identity(5, 5), -&y).with_bounds(lb.clone(), ub.clone());
    let expected = DVector::from_fn(5, |i, _| y[i].max(lb[i]).min(ub[i]));
    let sa = ActiveSetSolver::new().solve(&p).unwrap();
    // 1e-12: exact arithmetic on unit bounds.
    assert!((&sa.x - &expected).amax() < 1e-12, "{}", sa.x);
    let mut ids: Vec<ConstraintId> = sa.active_set.iter().map(|a| a.id).collect();
    ids.sort();
    assert_eq!(
        ids,
        vec![
            ConstraintId::BoundLower(1),
            ConstraintId::BoundLower(4),
            ConstraintId::BoundUpper(0),
            ConstraintId::BoundUpper(3)
        ]
    );
    let sc = ClarabelSolver::new().solve(&p).unwrap();
    // 1e-7: interior-point accuracy at the default tolerances.
    assert!((&sc.x - &expected).amax() < 1e-7, "{}", sc.x);
}

#[test]
fn two_dimensional_textbook_example() {
    // min (x1 − 1)² + (x2 − 2.5)² s.t. x1 − 2x2 + 2 ≥ 0, −x1 − 2x2 + 6 ≥ 0, −x1 + 2x2 + 2 ≥ 0,
    // x ≥ 0. By hand: the unconstrained minimiser (1, 2.5) violates only the first row;
    // projecting it onto x1 − 2x2 = −2 gives (1, 2.5) + 0.4·(1, −2) = (1.4, 1.7), with
    // multiplier λ = 0.8 from ∇f = (0.8, −1.6) = λ·(1, −2), and it satisfies the others.
    let p = QpProblem::new(
        DMatrix::identity(2, 2) * 2.0,
        DVector::from_vec(vec![-2.0, -5.0]),
    )
    .with_inequalities(
        DMatrix::from_row_slice(3, 2, &[1.0, -2.0, -1.0, -2.0, -1.0, 2.0]),
        DVector::from_vec(vec![-2.0, -6.0, -2.0]),
        DVector::from_vec(vec![INF, INF, INF]),
    )
    .with_bounds(DVector::zeros(2), DVector::from_vec(vec![INF, INF]));
    let (sa, sc) = agree(&p, "textbook");
    // 1e-12 / 1e-7: exact method vs interior point.
    assert!(
        (sa.x[0] - 1.4).abs() < 1e-12 && (sa.x[1] - 1.7).abs() < 1e-12,
        "{}",
        sa.x
    );
    assert!(
        (sc.x[0] - 1.4).abs() < 1e-7 && (sc.x[1] - 1.7).abs() < 1e-7,
        "{}",
        sc.x
    );
    assert_eq!(sa.active_set.len(), 1);
    assert_eq!(sa.active_set[0].id, ConstraintId::RowLower(0));
    assert!((sa.active_set[0].multiplier - 0.8).abs() < 1e-12);
    // Objective (1.4−1)² + (1.7−2.5)² − (1 + 6.25) = 0.16 + 0.64 − 7.25.
    assert!((sa.objective - (0.8 - 7.25)).abs() < 1e-12);
}

#[test]
fn minimum_norm_point_on_a_hyperplane() {
    // min ½‖x‖² s.t. aᵀx = b has x = a b / ‖a‖² and multiplier b / ‖a‖².
    let a = DVector::from_vec(vec![1.0, -2.0, 2.0]);
    let p = QpProblem::new(DMatrix::identity(3, 3), DVector::zeros(3)).with_equalities(
        DMatrix::from_row_slice(1, 3, a.as_slice()),
        DVector::from_vec(vec![3.0]),
    );
    let (sa, _) = agree(&p, "hyperplane");
    let expected = &a * (3.0 / 9.0);
    assert!((&sa.x - &expected).amax() < 1e-14);
    assert!((sa.active_set[0].multiplier - 1.0 / 3.0).abs() < 1e-14);
}

#[test]
fn pinned_rows_and_bounds_report_the_side_with_nonnegative_multiplier() {
    // min ½‖x − (2, −2)‖² with x1 + 0 = 1 as a zero-width row, x2 pinned at 0 by its bounds.
    let p = QpProblem::new(DMatrix::identity(2, 2), DVector::from_vec(vec![-2.0, 2.0]))
        .with_inequalities(
            DMatrix::from_row_slice(1, 2, &[1.0, 0.0]),
            DVector::from_vec(vec![1.0]),
            DVector::from_vec(vec![1.0]),
        )
        .with_bounds(
            DVector::from_vec(vec![-INF, 0.0]),
            DVector::from_vec(vec![INF, 0.0]),
        );
    let (sa, sc) = agree(&p, "pinned");
    for s in [&sa, &sc] {
        let mut ids: Vec<_> = s
            .active_set
            .iter()
            .map(|a| (a.id, (a.multiplier * 1e6).round() / 1e6))
            .collect();
        ids.sort_by_key(|a| a.0);
        // x1 wants to be 2 but is held at 1 from above; x2 wants −2 but is held at 0 from below.
        assert_eq!(
            ids,
            vec![
                (ConstraintId::RowUpper(0), 1.0),
                (ConstraintId::BoundLower(1), 2.0)
            ]
        );
    }
}

#[test]
fn whole_body_like_problem_is_solved_by_both_with_about_ten_active() {
    for seed in 0..20u64 {
        let p = whole_body_like(seed, 0.3 * seed as f64);
        assert_eq!(p.num_vars(), 50);
        let (sa, _) = agree(&p, &format!("whole-body seed {seed}"));
        let ineq = sa
            .active_set
            .iter()
            .filter(|a| a.id.is_inequality())
            .count();
        // The generator cuts ten rows; interactions may free or bind a few more.
        assert!(
            (5..=20).contains(&ineq),
            "seed {seed}: {ineq} active inequalities"
        );
    }
}

#[test]
fn warm_start_matches_cold_start_with_fewer_iterations() {
    // 200 control steps of 10 ms along a smooth trajectory.
    for seed in [1u64, 2, 3] {
        let seq = whole_body_sequence(seed, 0.0, 0.01, 200);
        let mut warm = ActiveSetSolver::new();
        let mut cold = ActiveSetSolver::with_settings(ActiveSetSettings {
            warm_start: false,
            ..ActiveSetSettings::default()
        });
        let (mut it_warm, mut it_cold) = (0usize, 0usize);
        for (k, p) in seq.iter().enumerate() {
            let sw = warm.solve(p).unwrap();
            let sc = cold.solve(p).unwrap();
            assert_eq!(sw.status, QpStatus::Solved);
            assert_eq!(sc.status, QpStatus::Solved);
            assert_eq!(warm.last_was_warm(), k > 0, "step {k}");
            // Same unique minimiser; both are exact up to rounding.
            assert!((&sw.x - &sc.x).amax() <= 1e-8 * scale_of(&sc.x), "step {k}");
            it_warm += sw.iterations;
            it_cold += sc.iterations;
        }
        assert!(
            it_warm <= it_cold,
            "seed {seed}: warm {it_warm} vs cold {it_cold} iterations"
        );
        eprintln!("seed {seed}: warm {it_warm} vs cold {it_cold} iterations over 200 steps");
    }
}

#[test]
fn reset_makes_the_next_solve_cold() {
    let seq = whole_body_sequence(5, 0.0, 0.01, 3);
    let mut s = ActiveSetSolver::new();
    s.solve(&seq[0]).unwrap();
    s.solve(&seq[1]).unwrap();
    assert!(s.last_was_warm());
    s.reset();
    s.solve(&seq[2]).unwrap();
    assert!(!s.last_was_warm());
}

#[test]
fn changing_dimensions_between_solves_is_handled() {
    let mut s = ActiveSetSolver::new();
    for seed in [3u64, 4, 3, 11, 4] {
        let (p, _) = random_feasible(seed, 0);
        let cold = ActiveSetSolver::new().solve(&p).unwrap();
        let r = s.solve(&p).unwrap();
        // Same problem, same exact method: only rounding may differ.
        assert!((&r.x - &cold.x).amax() < 1e-10);
    }
}

#[test]
fn singular_hessian_is_regularised() {
    // H = diag(1, 0): x2 is held only by its bound x2 ≤ 3 (g pulls it up).
    let p = QpProblem::new(
        DMatrix::from_row_slice(2, 2, &[1.0, 0.0, 0.0, 0.0]),
        DVector::from_vec(vec![0.5, -1.0]),
    )
    .with_bounds(
        DVector::from_vec(vec![-INF, -INF]),
        DVector::from_vec(vec![INF, 3.0]),
    );
    let mut a = ActiveSetSolver::new();
    let s = a.solve(&p).unwrap();
    assert_eq!(s.status, QpStatus::Solved);
    assert!(a.regularization_used() > 0.0 && a.regularization_used() <= 1e-11);
    // 1e-9: the 1e-12 shift moves the minimiser by about 1e-12 here.
    assert!(
        (s.x[0] + 0.5).abs() < 1e-9 && (s.x[1] - 3.0).abs() < 1e-9,
        "{}",
        s.x
    );
    let c = ClarabelSolver::new().solve(&p).unwrap();
    assert!((&c.x - &s.x).amax() < 1e-6);
}

#[test]
fn indefinite_hessian_is_reported_non_convex_by_both() {
    // Eigenvalues 1 and −1: the second Cholesky pivot is −1 with or without the 1e-12 shift.
    let p = QpProblem::new(
        DMatrix::from_row_slice(2, 2, &[1.0, 0.0, 0.0, -1.0]),
        DVector::zeros(2),
    );
    for mut s in [
        Box::new(ActiveSetSolver::new()) as Box<dyn QpSolver>,
        Box::new(ClarabelSolver::new()),
    ] {
        let r = s.solve(&p).unwrap();
        assert_eq!(r.status, QpStatus::NonConvex, "{}", s.name());
        assert!(!r.status.is_solved());
        let why = s.diagnostic().expect("a non-convex verdict says why");
        assert!(why.contains("pivot 1"), "{}: {why}", s.name());
    }
}

#[test]
fn invalid_problems_are_refused_by_both() {
    let mut p = QpProblem::new(DMatrix::identity(2, 2), DVector::zeros(2));
    p.lb[0] = 1.0;
    p.ub[0] = 0.0;
    assert!(matches!(
        ActiveSetSolver::new().solve(&p),
        Err(QpError::Invalid(_))
    ));
    assert!(matches!(
        ClarabelSolver::new().solve(&p),
        Err(QpError::Invalid(_))
    ));
}

#[test]
fn iteration_cap_is_reported() {
    let p = whole_body_like(0, 0.0);
    let mut s = ActiveSetSolver::with_settings(ActiveSetSettings {
        // The 12 equalities are always factored in; 3 more steps cannot finish (~28 needed).
        max_iter: Some(15),
        ..ActiveSetSettings::default()
    });
    let r = s.solve(&p).unwrap();
    assert_eq!(r.status, QpStatus::IterationLimit);
    assert!(r.iterations <= 15);
}

#[test]
fn backend_names() {
    assert_eq!(ActiveSetSolver::new().name(), "active-set");
    assert_eq!(ClarabelSolver::new().name(), "clarabel");
}

#[test]
fn json_round_trip_gives_the_same_solution() {
    let p = whole_body_like(9, 1.0);
    let s = p.to_json_string().unwrap();
    let q = QpProblem::from_json_str(&s).unwrap();
    assert_eq!(p, q);
    let mut solver = ActiveSetSolver::new();
    let a = solver.solve(&p).unwrap();
    solver.reset();
    let b = solver.solve(&q).unwrap();
    assert_eq!(a.x, b.x);
    // The friction rows have no lower side: they must come back as −∞.
    assert!(q.l.iter().any(|v| *v == -INF));
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    /// Any random feasible problem: the backends agree and the active-set answer is a KKT point.
    #[test]
    fn prop_backends_agree_and_kkt_holds(seed in any::<u64>(), case in 0u64..7) {
        let (p, _) = random_feasible(seed, case);
        agree(&p, &format!("proptest seed {seed} case {case}"));
    }

    /// A warm start from an unrelated problem of the same size never changes the answer.
    #[test]
    fn prop_warm_start_from_any_state_is_harmless(seed in any::<u64>(), other in any::<u64>()) {
        let (p, _) = random_feasible(seed, 4);
        let n = p.num_vars();
        let mut warm = ActiveSetSolver::new();
        // Find a different problem with the same dimensions to prime the warm state with.
        for k in 0..50u64 {
            let (q, _) = random_feasible(other.wrapping_add(k), 4);
            if q.num_vars() == n && q.num_eq() == p.num_eq() && q.num_ineq() == p.num_ineq() {
                warm.solve(&q).unwrap();
                break;
            }
        }
        let sw = warm.solve(&p).unwrap();
        let sc = ActiveSetSolver::new().solve(&p).unwrap();
        prop_assert_eq!(sw.status, sc.status);
        // Both runs are exact up to rounding (different pivot orders).
        prop_assert!((&sw.x - &sc.x).amax() <= 1e-9 * scale_of(&sc.x));
    }
}
