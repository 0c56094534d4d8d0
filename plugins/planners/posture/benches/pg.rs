//! The pipeline after perception, per scenario: surface and trim fits, hulls, posture
//! generator from the task-aware guess (the target: ≤ 100 ms). The synthetic view is
//! rendered once, outside the timed part.

use std::path::Path;
use tact_posture_generation::problem::PgProblem;
use tact_posture_generation::solve;

fn main() {
    divan::main();
}

#[divan::bench(args = ["seated_left_arm.toml", "sit_to_stand.toml", "bed_right_arm.toml"], sample_count = 5, sample_size = 1)]
fn fit_hulls_pg(bencher: divan::Bencher, manifest: &str) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../../examples/posture")
        .join(manifest);
    let problem = PgProblem::from_file(&path).unwrap();
    let (clouds, eye) = solve::synthetic_view(&problem).unwrap();
    bencher.bench(|| solve::solve(&problem, &clouds, eye).unwrap());
}
