//! The two example manifests' control cycles allocate nothing once inside an FSM state:
//! `Runner::cycle` (kinematic interface, every plugin linked) under a counting global
//! allocator. Cycles in which the FSM changes state are left out: entering a state
//! builds it (its tasks, their names), which allocates by design.

mod alloc;

use std::path::Path;
use tact_framework::runner::{Session, SessionOptions};

// Named so that every bundled plugin's registrations are linked into this test binary.
use tact_contact_observer as _;
use tact_human as _;
use tact_pepper as _;
use tact_pepper_tasks as _;
use tact_phri as _;

#[global_allocator]
static GLOBAL: alloc::Counting = alloc::Counting;

/// Cycles measured: 3 s of control at Pepper's 12 ms, through several states of
/// pepper_fsm (StandStraight, Greet …) and phri_init's first ones.
const MEASURED: usize = 250;

fn open(manifest: &str) -> Session {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(manifest);
    let options = SessionOptions {
        kinematic: true,
        ..SessionOptions::default()
    };
    Session::open(&path, &options).unwrap_or_else(|e| panic!("{manifest}: {e}"))
}

/// Runs `MEASURED` cycles after the first, and returns the allocations of those that
/// stayed in one state, with the state's name.
fn steady_cycle_allocations(manifest: &str) -> Vec<(String, usize, usize)> {
    let mut s = open(manifest);
    assert!(s.runner.cycle().unwrap(), "{manifest}: ended on the first cycle");
    let state = |s: &Session| {
        s.runner
            .fsm
            .as_ref()
            .and_then(|f| f.current_state())
            .unwrap_or("")
            .to_string()
    };
    let mut out = Vec::new();
    for k in 0..MEASURED {
        let before = state(&s);
        let (r, count, bytes) = alloc::count(|| s.runner.cycle());
        let go_on = r.unwrap_or_else(|e| panic!("{manifest} cycle {k}: {e}"));
        if state(&s) == before {
            out.push((before, count, bytes));
        }
        if !go_on {
            break;
        }
    }
    out
}

fn assert_none(manifest: &str) {
    let counts = steady_cycle_allocations(manifest);
    // Most cycles stay in their state: a handful of transitions in 250 cycles.
    assert!(counts.len() > MEASURED / 2, "{manifest}: {} steady cycles", counts.len());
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

#[test]
fn phri_init_cycles_allocate_nothing_inside_a_state() {
    assert_none("examples/phri_init.toml");
}
