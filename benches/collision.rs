//! Cost of phri_init's three collision constraints (Pepper's self-collisions, Pepper–person
//! and Pepper–chair pairs) in one control step, with the broad phase (as phri_init runs)
//! and without it (every pair through the exact distance queries). Two states: the start
//! (Pepper 1.2 m in front of the person) and the navigation's goal at the person's right
//! side. Run with `cargo bench --bench collision`.

use std::path::Path;
use tact_framework::constraints::CollisionConstraint;
use tact_framework::qp::constraint::{Constraint, ConstraintRows};
use tact_framework::qp::layout::VariableLayout;
use tact_framework::qp::task::QpContext;
use tact_framework::robot::Robot;
use tact_framework::runner::{Session, SessionOptions};

// Named so that the plugins' registrations are linked into the benchmark.
use tact_contact_observer as _;
use tact_human as _;
use tact_pepper as _;
use tact_pepper_tasks as _;
use tact_phri as _;
// The simulator interface phri_init's manifest names.
use tact_sim as _;

fn main() {
    divan::main();
}

/// phri_init's robots and collision constraints (broad phase as given).
fn scene(at_goal: bool, broad_phase: bool) -> (Vec<Robot>, Vec<CollisionConstraint>) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/phri_init.toml");
    let options = SessionOptions {
        kinematic: true,
        ..Default::default()
    };
    let mut c = Session::open(&path, &options)
        .expect("phri_init opens")
        .runner
        .controller;
    let constraints = [
        "pepper_self_collisions",
        "pepper_human_collisions",
        "pepper_chair_collisions",
    ]
    .iter()
    .map(|n| {
        let mut k = c.constraint_mut::<CollisionConstraint>(n).unwrap().clone();
        k.broad_phase = broad_phase;
        k
    })
    .collect();
    let mut robots = c.robots;
    if at_goal {
        // The navigation's goal (0.1, −0.45 m, 1.3 rad in the pelvis frame, the pelvis at
        // (1.2, 0) facing −x): world (1.1, 0.45), yaw π + 1.3, driving in at 0.05 m/s.
        let p = &mut robots[0];
        let mut q = p.q.clone();
        let yaw = std::f64::consts::PI + 1.3;
        q[0] = 1.1;
        q[1] = 0.45;
        q[2] = yaw.cos();
        q[3] = yaw.sin();
        p.set_configuration(&q);
        p.v[0] = 0.05;
    }
    for r in &mut robots {
        r.update_kinematics();
    }
    (robots, constraints)
}

fn run(bencher: divan::Bencher, at_goal: bool, broad_phase: bool) {
    let (robots, mut constraints) = scene(at_goal, broad_phase);
    let nv: Vec<usize> = robots.iter().map(|r| r.qp_nv()).collect();
    let layout = VariableLayout::new(&nv, &[]);
    let ctx = QpContext {
        robots: &robots,
        layout: &layout,
        dt: 0.012,
        time: 0.0,
        contacts: &[],
        free_motion: &Default::default(),
    };
    let mut rows = ConstraintRows::new(layout.len());
    bencher.bench_local(|| {
        rows.clear(layout.len());
        for k in &mut constraints {
            k.update(&ctx, &mut rows).unwrap();
        }
        divan::black_box(rows.num_ineq())
    });
}

/// At the start, every pair through the exact queries.
#[divan::bench]
fn start_exact(bencher: divan::Bencher) {
    run(bencher, false, false);
}

/// At the start, with the broad phase.
#[divan::bench]
fn start_broad_phase(bencher: divan::Bencher) {
    run(bencher, false, true);
}

/// At the navigation's goal, every pair through the exact queries.
#[divan::bench]
fn goal_exact(bencher: divan::Bencher) {
    run(bencher, true, false);
}

/// At the navigation's goal, with the broad phase.
#[divan::bench]
fn goal_broad_phase(bencher: divan::Bencher) {
    run(bencher, true, true);
}
