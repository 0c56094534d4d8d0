//! The two example manifests' control cycles allocate nothing once inside an FSM state:
//! `Runner::cycle` (kinematic interface, every plugin linked) under a counting global
//! allocator. Cycles next to a change of FSM state are left out: entering a state builds
//! it (its tasks, their names), and the state that ends returns its output as a `String`
//! (the `State` trait's signature), both of which allocate by design. So are cycles that
//! send a device command (a sentence said, an image shown): the command's text is kept
//! and logged as a `String` by design, an event like a transition.

// One counting allocator for both test crates (framework/tests/alloc).
#[path = "../framework/tests/alloc/mod.rs"]
mod alloc;

use std::path::Path;
use tact_framework::runner::{Session, SessionOptions};

// Named so that every bundled plugin's registrations are linked into this test binary.
use tact_contact_observer as _;
use tact_human as _;
use tact_pepper as _;
use tact_pepper_tasks as _;
use tact_person as _;
use tact_phri as _;
use tact_sim as _;

#[global_allocator]
static GLOBAL: alloc::Counting = alloc::Counting;

/// Cycles measured: 4.8 s of control at Pepper's 12 ms, through pepper_fsm's first four
/// states (StandStraight, Greet, LookLeft, LookRight) and phri_init's first ones.
const MEASURED: usize = 400;

fn open(manifest: &str) -> Session {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(manifest);
    let options = SessionOptions {
        kinematic: true,
        ..SessionOptions::default()
    };
    Session::open(&path, &options).unwrap_or_else(|e| panic!("{manifest}: {e}"))
}

/// Runs `MEASURED` cycles after the first, and returns the allocations of those that
/// stayed in one state with the next cycle in it too and sent no device command, with
/// the state's name.
fn steady_cycle_allocations(manifest: &str) -> Vec<(String, usize, usize)> {
    let mut s = open(manifest);
    assert!(
        s.runner.cycle().unwrap(),
        "{manifest}: ended on the first cycle"
    );
    let state = |s: &Session| {
        s.runner
            .fsm
            .as_ref()
            .and_then(|f| f.current_state())
            .unwrap_or("")
            .to_string()
    };
    // (state before, state after, allocations, bytes, device commands) per cycle.
    let mut cycles = Vec::with_capacity(MEASURED);
    for k in 0..MEASURED {
        let before = state(&s);
        let (r, count, bytes) = alloc::count(|| s.runner.cycle());
        let go_on = r.unwrap_or_else(|e| panic!("{manifest} cycle {k}: {e}"));
        let commands = !s.runner.last_events().is_empty();
        cycles.push((before, state(&s), count, bytes, commands));
        if !go_on {
            break;
        }
    }
    cycles
        .windows(2)
        .filter(|w| w[0].0 == w[0].1 && w[1].0 == w[1].1 && !w[0].4)
        .map(|w| (w[0].0.clone(), w[0].2, w[0].3))
        .collect()
}

/// States whose cycles are not measured, and why.
///
/// pepper_fsm's `Greet` is a `Parallel` of `Say` and `Show`: a sub-state ends inside it
/// (after the 1.5 s sentence) and returns its output as a `String`, a transition the
/// top-level state name does not show.
const EXCLUDED_STATES: &[&str] = &["Greet"];

fn assert_none(manifest: &str) {
    let mut counts = steady_cycle_allocations(manifest);
    counts.retain(|c| !EXCLUDED_STATES.contains(&c.0.as_str()));
    // Most cycles stay in their state: a handful of transitions in 400 cycles (Greet's
    // 1.5 s, 125 cycles, are left out).
    assert!(
        counts.len() > MEASURED / 2,
        "{manifest}: {} steady cycles",
        counts.len()
    );
    let bad: Vec<_> = counts.iter().filter(|c| c.1 > 0).collect();
    assert!(
        bad.is_empty(),
        "{manifest}: {} of {} steady cycles allocated ({} allocations, {} bytes in all; first: \
         {:?}); rerun with TACT_ALLOC_TRACE=1 -- --nocapture to see where",
        bad.len(),
        counts.len(),
        bad.iter().map(|c| c.1).sum::<usize>(),
        bad.iter().map(|c| c.2).sum::<usize>(),
        &bad[..bad.len().min(5)]
    );
}

#[test]
fn pepper_fsm_cycles_allocate_nothing_inside_a_state() {
    assert_none("examples/pepper_fsm.toml");
}

/// Controller steps of phri_init inside NavigateToHuman (collision pairs Pepper–person and
/// Pepper–chair, PBVS and gaze tasks) allocate nothing: the cycles' remaining allocations
/// are the state's own run (see the ignored test below).
#[test]
fn phri_init_controller_steps_allocate_nothing() {
    let mut s = open("examples/phri_init.toml");
    // Into NavigateToHuman, its tasks added and the collision pairs resolved (the first
    // cycles build the buffers: QP workspace, pair scratch, task rows).
    for _ in 0..10 {
        assert!(
            s.runner.cycle().unwrap(),
            "phri_init ended within 10 cycles"
        );
    }
    let c = &mut s.runner.controller;
    let mut total = (0, 0);
    // 100 steps (1.2 s at 12 ms): enough for pairs to enter and leave the broad phase.
    for k in 0..100 {
        let (r, count, bytes) = alloc::count(|| c.step());
        r.unwrap_or_else(|e| panic!("phri_init step {k}: {e}"));
        total = (total.0 + count, total.1 + bytes);
    }
    assert_eq!(
        total,
        (0, 0),
        "phri_init's Controller::step allocated (count, bytes) in 100 steps; rerun with \
         TACT_ALLOC_TRACE=1 -- --nocapture to see where"
    );
}

/// phri_init's cycles inside a state allocate nothing, NavigateToHuman's tracking and the
/// contact observer's report included (before: 2 of 398 steady cycles allocated, 21
/// allocations: the cycle in which NavigateToHuman first sees the person and says so, and
/// the cycle in which the contact observer's report first named an isolated joint).
#[test]
fn phri_init_cycles_allocate_nothing_inside_a_state() {
    assert_none("examples/phri_init.toml");
}
