//! phri_init's person as an observed robot (issue 15 §6), and the collision constraint's
//! broad phase on that scene: the rows with and without it are the same.

use proptest::prelude::*;
use proptest::test_runner::{Config, TestRunner};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::cell::RefCell;
use std::path::Path;
use tact_framework::constraints::CollisionConstraint;
use tact_framework::controller::Controller;
use tact_framework::qp::assembly::CostAccumulator;
use tact_framework::qp::constraint::{Constraint, ConstraintRows};
use tact_framework::qp::layout::VariableLayout;
use tact_framework::qp::task::QpContext;
use tact_framework::qp::QpProblem;
use tact_framework::robot::Robot;
use tact_framework::runner::{Session, SessionOptions};
use tact_framework::RootJoint;

// Linked so that every robot module, task, state and observer type registers.
use tact_contact_observer as _;
use tact_human as _;
use tact_pepper as _;
use tact_pepper_tasks as _;
use tact_person as _;
use tact_phri as _;
use tact_sim as _;

/// phri_init's controller (kinematic feedback: nothing here steps the simulator).
fn phri_init() -> Controller {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/phri_init.toml");
    let options = SessionOptions {
        kinematic: true,
        ..Default::default()
    };
    match Session::open(&path, &options) {
        Ok(s) => s.runner.controller,
        Err(e) => panic!("phri_init does not open: {e}"),
    }
}

/// Opens `text` as a manifest; the error message if it fails.
fn open_error(text: &str) -> String {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("m.toml");
    std::fs::write(&path, text).unwrap();
    match Session::open(&path, &SessionOptions::default()) {
        Ok(_) => panic!("the manifest opened:\n{text}"),
        Err(e) => e.to_string(),
    }
}

/// Pepper and the person, observed, plus `extra`.
fn with_observed_person(extra: &str) -> String {
    format!(
        "[controller]\ndt = 0.012\ninterface = \"kinematic\"\n\
         [[robots]]\nname = \"pepper\"\nmodule = \"pepper\"\n\
         [[robots]]\nname = \"human\"\nmodule = \"human\"\ncontrol = \"observed\"\n\
         root = \"fixed\"\nposition = [1.2, 0.0, 0.68]\n{extra}"
    )
}

#[test]
fn phri_init_person_is_observed_with_no_variables() {
    let mut c = phri_init();
    let h = c.robot_index("human").unwrap();
    assert!(c.robots[h].is_observed());
    c.step().unwrap();
    // Pepper's 20 velocity coordinates (3 for the planar base, 17 joints) and nothing of
    // the person's 40 (they were variables before: 60 in all).
    assert_eq!(c.layout().len(), 20);
    assert!(c.layout().robot(h).is_empty());
}

#[test]
fn tasks_constraints_and_contacts_on_an_observed_robot_are_refused() {
    for (extra, owner) in [
        (
            "[[tasks]]\nname = \"human_posture\"\ntype = \"posture\"\nrobot = \"human\"\n",
            "task 'human_posture'",
        ),
        (
            "[[constraints]]\nname = \"human_held\"\ntype = \"joint_limits\"\nrobot = \"human\"\n",
            "constraint 'human_held'",
        ),
        (
            "[[contacts]]\nfirst = \"pepper::MobileBase\"\nsecond = \"human::Back\"\n\
             kind = \"fixed\"\n",
            "contact pepper::MobileBase",
        ),
    ] {
        let e = open_error(&with_observed_person(extra));
        assert!(
            e.contains(owner) && e.contains("robot 'human' is observed"),
            "{owner}: {e}"
        );
    }
    // A collision constraint with the person is accepted (phri_init has one); a typo in
    // `control` is named with its key.
    let e = open_error(&with_observed_person("").replace("\"observed\"", "\"observd\""));
    assert!(
        e.contains("robots[1].control") && e.contains("observd"),
        "{e}"
    );
}

/// Random states of the phri scene, drawn around the person: Pepper's base within 1.3 m
/// of its start (0 … 1.3 m ahead, −0.8 … 0.4 m aside: up to the person, 1.2 m ahead, and
/// past them), any heading, joints anywhere within their limits, joint speeds up to
/// 0.5 rad/s and base speeds up to 0.1 m/s (its limit); the person's joints within
/// 0.3 rad of the seated posture and moving at up to 0.5 rad/s.
fn randomize(robots: &mut [Robot], rng: &mut ChaCha8Rng, seated: &[nalgebra::DVector<f64>]) {
    for (r, seat) in robots.iter_mut().zip(seated) {
        let mut q = seat.clone();
        let mut v = nalgebra::DVector::zeros(r.model.nv);
        let person = r.is_observed();
        for j in r.model.actuated_joints() {
            let (lo, hi) = if person {
                (
                    (seat[j.q_index] - 0.3).max(j.lower),
                    (seat[j.q_index] + 0.3).min(j.upper),
                )
            } else {
                (j.lower, j.upper)
            };
            q[j.q_index] = rng.random_range(lo..=hi);
            v[j.v_index] = rng.random_range(-0.5..=0.5);
        }
        if r.model.root() == RootJoint::Planar {
            let yaw: f64 = rng.random_range(-std::f64::consts::PI..std::f64::consts::PI);
            q[0] = rng.random_range(0.0..1.3);
            q[1] = rng.random_range(-0.8..0.4);
            q[2] = yaw.cos();
            q[3] = yaw.sin();
            v[0] = rng.random_range(-0.1..0.1);
            v[1] = rng.random_range(-0.1..0.1);
            v[2] = rng.random_range(-0.5..0.5);
        }
        r.set_configuration(&q);
        r.v.copy_from(&v);
        r.v_measured.copy_from(&v);
        r.update_kinematics();
    }
}

/// One constraint's rows on the robots' current state, as a problem (C, l, u).
fn rows(k: &mut CollisionConstraint, robots: &[Robot], layout: &VariableLayout) -> QpProblem {
    let ctx = QpContext {
        robots,
        layout,
        dt: 0.012,
        time: 0.0,
        contacts: &[],
        free_motion: &Default::default(),
    };
    let mut rows = ConstraintRows::new(layout.len());
    k.update(&ctx, &mut rows).unwrap();
    CostAccumulator::new(layout.len()).problem(&rows)
}

#[test]
fn the_broad_phase_keeps_every_row_of_the_phri_scene() {
    let mut c = phri_init();
    let names = [
        "pepper_self_collisions",
        "pepper_human_collisions",
        "pepper_chair_collisions",
    ];
    // Each constraint twice: with the broad phase (as phri_init runs) and without.
    let pairs: Vec<(CollisionConstraint, CollisionConstraint)> = names
        .iter()
        .map(|n| {
            let k = c.constraint_mut::<CollisionConstraint>(n).unwrap().clone();
            let mut exact = k.clone();
            exact.broad_phase = false;
            assert!(k.broad_phase);
            (k, exact)
        })
        .collect();
    let seated: Vec<_> = c.robots.iter().map(|r| r.q.clone()).collect();
    let nv: Vec<usize> = c.robots.iter().map(|r| r.qp_nv()).collect();
    let layout = VariableLayout::new(&nv, &[]);
    let state = RefCell::new((c.robots, pairs, 0usize, 0usize));
    // 48 cases of 4 successive states each (the automatic damping is kept between
    // updates, so the sequence matters too).
    // No failure file: the cases come from the seed, printed with a failure.
    let mut runner = TestRunner::new(Config {
        failure_persistence: None,
        ..Config::with_cases(48)
    });
    runner
        .run(&any::<u64>(), |seed| {
            let mut guard = state.borrow_mut();
            let (robots, pairs, culled, active) = &mut *guard;
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            for _ in 0..4 {
                randomize(robots, &mut rng, &seated);
                for (k, exact) in pairs.iter_mut() {
                    let a = rows(k, robots, &layout);
                    let b = rows(exact, robots, &layout);
                    prop_assert_eq!(a.c.shape(), b.c.shape(), "{}", k.name());
                    // 1e-12: the same arithmetic on the pairs that are not culled.
                    let worst = (&a.c - &b.c)
                        .abs()
                        .max()
                        .max((&a.l - &b.l).abs().max())
                        .max((&a.u - &b.u).abs().max());
                    prop_assert!(worst <= 1e-12, "{}: rows differ by {}", k.name(), worst);
                    for (s, t) in k.status().iter().zip(exact.status()) {
                        prop_assert_eq!(s.active, t.active);
                        prop_assert_eq!(s.damping, t.damping);
                        // A culled pair's lower bound is below its distance (1e-12: two
                        // spheres' bound is their distance, up to rounding).
                        prop_assert!(
                            !s.culled || s.distance <= t.distance + 1e-12,
                            "{}/{}: bound {} above the distance {}",
                            s.first,
                            s.second,
                            s.distance,
                            t.distance
                        );
                    }
                    *culled += k.status().iter().filter(|s| s.culled).count();
                    *active += k.status().iter().filter(|s| s.active).count();
                }
            }
            Ok(())
        })
        .unwrap();
    // The sample exercised both paths: pairs culled and pairs with rows.
    let (_, _, culled, active) = &*state.borrow();
    eprintln!("pairs culled {culled}, with rows {active}");
    assert!(
        *culled > 0 && *active > 0,
        "culled {culled}, active {active}"
    );
}
