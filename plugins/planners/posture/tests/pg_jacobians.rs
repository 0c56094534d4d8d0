//! Finite-difference checks of every analytic Jacobian of the posture generator's program
//! (cost residuals, equalities, inequalities) on scenario 2 (two contacts), at the guess and
//! at a perturbed point.

use nalgebra::DVector;
use rand::{Rng, SeedableRng};
use std::path::Path;
use tact_posture_generation::pg::{Nlp, BROAD_PHASE};
use tact_posture_generation::problem::PgProblem;
use tact_posture_generation::solve;

fn nlp() -> (Nlp, DVector<f64>) {
    let path =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../examples/posture/sit_to_stand.toml");
    let problem = PgProblem::from_file(&path).unwrap();
    let (clouds, eye) = solve::synthetic_view(&problem).unwrap();
    let (nlp, _, x0) = solve::build(&problem, &clouds, eye).unwrap();
    (nlp, x0)
}

/// Compares analytic and central-difference Jacobians; returns the worst relative error.
fn compare(nlp: &mut Nlp, x: &DVector<f64>) -> (f64, String) {
    let e = nlp.eval(x, true);
    let n = x.len();
    // h = 1e-6: central differences err by O(h²·f''') ≈ 1e-12 plus rounding ≈ 1e-16 / h.
    let h = 1e-6;
    let mut worst = (0.0, String::new());
    let npairs = nlp.pairs.len();
    let drow = e.ci.len() - npairs;
    for j in 0..n {
        let mut xp = x.clone();
        let mut xm = x.clone();
        xp[j] += h;
        xm[j] -= h;
        let ep = nlp.eval(&xp, false);
        let em = nlp.eval(&xm, false);
        let mut cmp = |what: &str, i: usize, a: f64, p: f64, m: f64| {
            let fd = (p - m) / (2.0 * h);
            let err = (a - fd).abs() / (1.0 + a.abs());
            if err > worst.0 {
                worst = (
                    err,
                    format!("{what} row {i} var {j}: analytic {a}, fd {fd}"),
                );
            }
        };
        for i in 0..e.residual.len() {
            cmp("residual", i, e.jr[(i, j)], ep.residual[i], em.residual[i]);
        }
        for i in 0..e.ce.len() {
            cmp(
                &nlp.eq_names[i].clone(),
                i,
                e.je[(i, j)],
                ep.ce[i],
                em.ce[i],
            );
        }
        for i in 0..e.ci.len() {
            // Pairs answered by the broad phase carry no gradient (their rows are inactive).
            if i >= drow {
                let (_, clearance) = nlp.pairs[i - drow];
                if e.ci[i] > clearance + BROAD_PHASE - 0.05 {
                    continue;
                }
            }
            cmp(
                &nlp.ineq_names[i].clone(),
                i,
                e.ji[(i, j)],
                ep.ci[i],
                em.ci[i],
            );
        }
    }
    worst
}

#[test]
fn every_jacobian_matches_central_differences() {
    let (mut nlp, x0) = nlp();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
    let mut x1 = x0.clone();
    for i in 0..nlp.layout.robot {
        x1[i] += rng.random_range(-0.05..0.05);
    }
    for c in 0..nlp.layout.contacts {
        let k = nlp.layout.contact(c);
        x1[k] += 0.1;
        x1[k + 1] -= 0.1;
    }
    for x in [x0, x1] {
        let (err, what) = compare(&mut nlp, &x);
        // 1e-5 relative: a wrong term (a missed base rotation, a sign) errs by O(1); the
        // distance rows, with witness points from GJK, by up to ~1e-6.
        assert!(err < 1e-5, "worst: {what} (relative error {err:.3e})");
    }
}
