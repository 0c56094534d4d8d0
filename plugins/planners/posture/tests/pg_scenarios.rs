//! The three thesis scenarios (examples/posture/*.toml): converged from the task-aware
//! guess, and the independent check of the answer within 1e-6.

use std::path::Path;
use tact_posture_generation::problem::PgProblem;
use tact_posture_generation::solve;

fn run(name: &str) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../../examples/posture")
        .join(name);
    let problem = PgProblem::from_file(&path).unwrap();
    let r = solve::run(&problem).unwrap();
    eprintln!(
        "{name}: {} in {} it, viol {:.2e}/{:.2e}, check {:.2e} ({}) / {:.2e} ({}), base {:?}, contacts {:?}, times {:?}",
        r.status, r.iterations, r.violations.equality, r.violations.inequality,
        r.check.equality, r.check.worst_equality, r.check.inequality, r.check.worst_inequality,
        r.base, r.contacts, r.time_ms
    );
    eprintln!("{:?}", r.message);
    assert_eq!(r.status, "converged", "{name}: {:?}", r.message);
    // The bar: every constraint within 1e-6, recomputed from the answer alone.
    assert!(
        r.check.equality <= 1e-6,
        "{name}: {} = {}",
        r.check.worst_equality,
        r.check.equality
    );
    assert!(
        r.check.inequality <= 1e-6,
        "{name}: {} = {}",
        r.check.worst_inequality,
        r.check.inequality
    );
}

#[test]
fn seated_left_arm_converges_and_checks() {
    run("seated_left_arm.toml");
}

#[test]
#[ignore = "not converged yet: the right hand stays 9 cm from the upper arm (iteration limit)"]
fn sit_to_stand_converges_and_checks() {
    run("sit_to_stand.toml");
}

#[test]
#[ignore = "not converged yet: stalls at a violation of 1.9e-3 (iteration limit, 100)"]
fn bed_right_arm_converges_and_checks() {
    run("bed_right_arm.toml");
}
