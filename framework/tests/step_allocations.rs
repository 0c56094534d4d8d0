//! After the first cycle, a control step allocates nothing: `Controller::step` and
//! `Runner::cycle` (kinematic interface, log on) are run under a counting global
//! allocator on two URDF robots with every built-in task and constraint kind that needs
//! no robot module (posture, CoM, transform, position, relative transform; joint limits,
//! bounded speed, dynamics).

mod alloc;
mod common;

use std::path::Path;
use tact_framework::runner::{Session, SessionOptions};

#[global_allocator]
static GLOBAL: alloc::Counting = alloc::Counting;

/// Cycles run before measuring: the first builds the buffers (QP workspace, task rows,
/// log line), the second and third let the warm start settle to its steady sizes.
const WARM_UP: usize = 3;
/// Cycles measured: a second of control at 10 ms, enough for the active set to change.
const MEASURED: usize = 100;

/// Two four-link pendulums, `arm` fixed and `arm2` on a planar base, on the kinematic
/// interface, logged to `dir/log` when `log` is set.
fn session(dir: &Path, log: bool) -> Session {
    let urdf = common::pendulum_urdf(
        &[1.0, 0.8, 0.6, 0.4],
        &[0.3, 0.3, 0.25, 0.2],
        &[0.15, 0.15, 0.12, 0.1],
        &[0.01, 0.008, 0.006, 0.004],
    );
    std::fs::write(dir.join("chain.urdf"), urdf).unwrap();
    let text = r#"[controller]
dt = 0.01
duration = 100.0
interface = "kinematic"

[[robots]]
name = "arm"
urdf = "chain.urdf"
posture = { j0 = 0.3, j1 = -0.4, j2 = 0.5, j3 = 0.2 }

[[robots]]
name = "arm2"
urdf = "chain.urdf"
root = "planar"
position = [1.0, 0.0, 0.0]
posture = { j0 = -0.3, j1 = 0.4, j2 = -0.2, j3 = 0.1 }

[[constraints]]
name = "arm_limits"
type = "joint_limits"
robot = "arm"

[[constraints]]
name = "arm2_limits"
type = "joint_limits"
robot = "arm2"

[[constraints]]
name = "tip_speed"
type = "bounded_speed"
robot = "arm"
frame = "l2"
lower = [-0.5, -0.5, -0.5, -inf, -inf, -inf]
upper = [0.5, 0.5, 0.5, inf, inf, inf]

[[constraints]]
name = "arm_dynamics"
type = "dynamics"
robot = "arm"

[[tasks]]
name = "arm_posture"
type = "posture"
robot = "arm"
target = { j0 = 0.0, j1 = 0.0 }

[[tasks]]
name = "arm2_posture"
type = "posture"
robot = "arm2"

[[tasks]]
name = "arm_com"
type = "com"
robot = "arm"
weight = 1.0

[[tasks]]
name = "arm_tip"
type = "transform"
robot = "arm"
frame = "l3"
target_position = [0.2, 0.0, -0.6]
weight = 10.0

[[tasks]]
name = "arm2_tip"
type = "position"
robot = "arm2"
frame = "l3"
target_position = [0.9, 0.0, -0.7]
weight = 10.0

[[tasks]]
name = "tips"
type = "relative_transform"
robot = "arm2"
frame = "l3"
relative_robot = "arm"
relative_to = "l3"
weight = 1.0
"#;
    let path = dir.join("m.toml");
    std::fs::write(&path, text).unwrap();
    let options = SessionOptions {
        log: log.then(|| dir.join("log")),
        ..SessionOptions::default()
    };
    Session::open(&path, &options).unwrap_or_else(|e| panic!("{e}"))
}

/// Fails with the per-call figures if any measured call allocated.
fn assert_no_allocation(what: &str, counts: &[(usize, usize)]) {
    let total: usize = counts.iter().map(|c| c.0).sum();
    let bytes: usize = counts.iter().map(|c| c.1).sum();
    assert!(
        total == 0,
        "{what} after warm-up made {total} allocations ({bytes} bytes) in {} calls, \
         {:.1} per call (first calls: {:?}); rerun with TACT_ALLOC_TRACE=1 to see where",
        counts.len(),
        total as f64 / counts.len() as f64,
        &counts[..counts.len().min(5)]
    );
}

#[test]
fn controller_step_allocates_nothing_after_the_first_cycle() {
    let dir = tempfile::tempdir().unwrap();
    let mut s = session(dir.path(), false);
    let c = &mut s.runner.controller;
    for _ in 0..WARM_UP {
        c.step().unwrap();
    }
    let mut counts = Vec::with_capacity(MEASURED);
    for k in 0..MEASURED {
        let (r, count, bytes) = alloc::count(|| c.step());
        r.unwrap_or_else(|e| panic!("step {k}: {e}"));
        counts.push((count, bytes));
    }
    assert_no_allocation("Controller::step", &counts);
}

#[test]
fn runner_cycle_with_log_allocates_nothing_after_the_first_cycle() {
    let dir = tempfile::tempdir().unwrap();
    let mut s = session(dir.path(), true);
    for _ in 0..WARM_UP {
        assert!(s.runner.cycle().unwrap());
    }
    let mut counts = Vec::with_capacity(MEASURED);
    for k in 0..MEASURED {
        let (r, count, bytes) = alloc::count(|| s.runner.cycle());
        assert!(r.unwrap_or_else(|e| panic!("cycle {k}: {e}")));
        counts.push((count, bytes));
    }
    assert_no_allocation("Runner::cycle", &counts);
    // The log holds every cycle: allocation-free writing did not drop rows.
    s.runner.finish_log().unwrap();
    let log = tact_framework::log::LogReader::open(dir.path().join("log")).unwrap();
    assert_eq!(log.len(), WARM_UP + MEASURED);
}

#[test]
fn posture_targets_set_by_name_every_cycle_allocate_nothing_once_resolved() {
    use tact_framework::tasks::PostureTask;
    let dir = tempfile::tempdir().unwrap();
    let mut s = session(dir.path(), false);
    let c = &mut s.runner.controller;
    for _ in 0..WARM_UP {
        c.step().unwrap();
    }
    // What a state does every cycle (tact-phri's `release_joints`): set a joint's target
    // by name, then step. Before the queue was keyed by selection index, each call copied
    // the name into a `String`: one allocation per call.
    let mut counts = Vec::with_capacity(MEASURED);
    for k in 0..MEASURED {
        let target = 0.001 * k as f64;
        let (r, count, bytes) = alloc::count(|| {
            let t = c.task_mut::<PostureTask>("arm_posture").unwrap();
            t.set_target("j2", target + 1.0);
            // Set twice before one update: the last one set wins, as by name.
            t.set_target("j2", target);
            c.step()
        });
        r.unwrap_or_else(|e| panic!("step {k}: {e}"));
        counts.push((count, bytes));
        // j2 is the third actuated joint of `arm` (j0, j1, j2, j3): index 2 of the selection.
        let t = c.task_mut::<PostureTask>("arm_posture").unwrap();
        assert_eq!(t.target()[2], target, "step {k}");
    }
    assert_no_allocation("PostureTask::set_target + Controller::step", &counts);
    // A joint outside the robot is still refused by name at the next update.
    let t = c.task_mut::<PostureTask>("arm_posture").unwrap();
    t.set_target("elbow", 0.0);
    let e = c.step().unwrap_err().to_string();
    assert!(e.contains("robot 'arm' has no joint 'elbow'"), "{e}");
}
