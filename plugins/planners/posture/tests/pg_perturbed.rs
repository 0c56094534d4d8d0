//! Convergence of scenario 1 from 20 randomly perturbed guesses (seeded): joints ±0.15 rad,
//! base ±0.05 m and ±0.1 rad, (u, v) ±0.15 around the task-aware guess. Each run also passes
//! the independent check (≈ 5 s for the 20 solves in the test profile).

use nalgebra::DVector;
use rand::{Rng, SeedableRng};
use std::path::Path;
use tact_posture_generation::problem::PgProblem;
use tact_posture_generation::solve;

#[test]
fn twenty_perturbed_guesses_converge() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../../examples/posture/seated_left_arm.toml");
    let problem = PgProblem::from_file(&path).unwrap();
    let (clouds, eye) = solve::synthetic_view(&problem).unwrap();
    let (mut nlp, _, x0) = solve::build(&problem, &clouds, eye).unwrap();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(20);
    let mut converged = 0;
    let runs = 20;
    for run in 0..runs {
        let mut x: DVector<f64> = x0.clone();
        x[0] += rng.random_range(-0.05..0.05);
        x[1] += rng.random_range(-0.05..0.05);
        x[2] += rng.random_range(-0.1..0.1);
        for i in 3..nlp.layout.robot {
            x[i] += rng.random_range(-0.15..0.15);
        }
        let k = nlp.layout.contact(0);
        x[k] += rng.random_range(-0.15..0.15);
        x[k + 1] += rng.random_range(-0.15..0.15);
        let r = solve::solve_from(&mut nlp, &x, &problem);
        let result = solve::result_of(&nlp, &r, &problem, Vec::new());
        let ok = result.status == "converged"
            && result.check.equality <= 1e-6
            && result.check.inequality <= 1e-6;
        eprintln!(
            "run {run}: {} in {} it, check {:.2e}/{:.2e}",
            result.status, result.iterations, result.check.equality, result.check.inequality
        );
        converged += ok as usize;
    }
    eprintln!("converged and checked: {converged}/{runs}");
    // The target: ≥ 95 % of perturbed guesses.
    assert!(converged * 100 >= 95 * runs, "{converged}/{runs} converged");
}
