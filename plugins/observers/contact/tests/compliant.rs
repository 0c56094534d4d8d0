//! Compliance from the contact observer, end to end on the built-in simulator: the
//! stop-at-the-back and guidance manifests of `examples/contact_observer/`, run through
//! `Session::open` and the runner's control cycle.

use std::path::{Path, PathBuf};

use tact_contact_observer::compliant_state::CompliantPosture;
use tact_contact_observer::observer::{ContactObserver, ContactReport};
use tact_framework::runner::{RunSummary, Session, SessionOptions};
use tact_framework::sim::HUMAN_CONTACT_FORCE;
use tact_framework::tasks::PostureTask;

// Named so that the robot modules' registrations are linked into the test.
use tact_human as _;
use tact_pepper as _;

fn example(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../../examples/contact_observer")
        .join(name)
}

/// One control cycle as seen after it ran.
#[derive(Clone, Debug, Default)]
struct Sample {
    /// Controller time at the cycle's start (s).
    t: f64,
    /// Command q_d per traced joint (rad).
    q_d: Vec<f64>,
    /// Encoder reading per traced joint (rad).
    q: Vec<f64>,
    /// Posture-task target per traced joint (rad), after the cycle's update.
    target: Vec<f64>,
    /// Filtered residual per traced joint (rad), 0 when not observed.
    r: Vec<f64>,
    /// Contact flag per traced joint.
    contact: Vec<bool>,
    /// Largest contact force on the human in the cycle (N), 0 without a human.
    human_force: f64,
}

struct Trace {
    samples: Vec<Sample>,
    summary: RunSummary,
}

/// Runs the manifest at `path` (or its text with the `edits` replacements, written next to
/// it) and records `joints` of robot `pepper` every cycle.
fn run(path: &Path, edits: &[(&str, &str)], joints: &[&str]) -> Trace {
    let path = match edits {
        [] => path.to_path_buf(),
        _ => {
            let mut text = std::fs::read_to_string(path).unwrap();
            for (from, to) in edits {
                assert!(text.contains(from), "`{from}` is not in {}", path.display());
                text = text.replace(from, to);
            }
            // Same directory as the original, so relative paths (models) still resolve.
            let p = path.with_file_name(format!(
                ".test-{}-{}",
                std::process::id(),
                path.file_name().unwrap().to_string_lossy()
            ));
            std::fs::write(&p, text).unwrap();
            p
        }
    };
    let opened = Session::open(
        &path,
        &SessionOptions {
            seed: 1,
            ..SessionOptions::default()
        },
    );
    if !edits.is_empty() {
        let _ = std::fs::remove_file(&path);
    }
    let mut session = opened.unwrap_or_else(|e| panic!("{e}"));
    let runner = &mut session.runner;
    let mut samples = Vec::new();
    loop {
        let t = runner.controller.time;
        let go_on = runner.cycle().unwrap_or_else(|e| panic!("t = {t}: {e}"));
        let ctl = &mut runner.controller;
        let r = ctl.robot("pepper").unwrap();
        let mut s = Sample {
            t,
            human_force: ctl
                .datastore
                .get::<f64>(HUMAN_CONTACT_FORCE)
                .copied()
                .unwrap_or(0.0),
            ..Sample::default()
        };
        let actuated: Vec<usize> = (1..r.model.nbodies())
            .filter(|&b| r.is_actuated(b))
            .collect();
        let mut slots = Vec::new();
        for j in joints {
            let b = r.joint(j).unwrap();
            let qi = r.model.joints[b].q_index;
            s.q_d.push(r.q[qi]);
            s.q.push(r.q_measured[qi]);
            slots.push(actuated.iter().position(|&a| a == b).unwrap());
        }
        let report = ctl
            .datastore
            .get::<ContactReport>(&ContactObserver::report_key("pepper"))
            .ok()
            .cloned();
        for j in joints {
            let jc = report.as_ref().and_then(|rep| rep.joint(j).cloned());
            s.r.push(jc.as_ref().map_or(0.0, |c| c.filtered));
            s.contact.push(jc.is_some_and(|c| c.contact));
        }
        let target = ctl
            .task_mut::<PostureTask>("pepper_posture")
            .unwrap()
            .target();
        s.target = slots.iter().map(|&k| target[k]).collect();
        samples.push(s);
        if !go_on {
            break;
        }
    }
    let summary = runner.summary();
    Trace { samples, summary }
}

/// The state `name` of the run: (start, end, output).
fn visit(tr: &Trace, name: &str) -> (f64, Option<f64>, Option<String>) {
    let v = tr
        .summary
        .states
        .iter()
        .find(|v| v.name == name)
        .unwrap_or_else(|| panic!("state {name} never ran: {:?}", tr.summary.states));
    (v.start, v.end, v.output.clone())
}

/// The person moved 2.5 m to the side: nothing in the arm's way.
const NO_PERSON: (&str, &str) = (
    "position = [0.26, 0.50, 0.67]",
    "position = [0.26, 3.0, 0.67]",
);

/// Observer threshold of the stop-at-back manifest (3°, see the manifest).
const STOP_THRESHOLD: f64 = 3.0 * std::f64::consts::PI / 180.0;

#[test]
fn stop_at_back_stops_on_contact_with_a_light_force() {
    let tr = run(&example("stop_at_back.toml"), &[], &["LShoulderRoll"]);
    let (start, end, output) = visit(&tr, "Approach");
    assert_eq!(
        output.as_deref(),
        Some(CompliantPosture::CONTACT),
        "{:?}",
        tr.summary
    );
    let stop = end.unwrap();
    let touch = tr
        .samples
        .iter()
        .find(|s| s.human_force > 0.0)
        .expect("the hand touches the back")
        .t;
    let peak = tr.samples.iter().map(|s| s.human_force).fold(0.0, f64::max);
    let at = |t: f64| {
        tr.samples
            .iter()
            .find(|s| s.t >= t - 1e-9)
            .expect("sample")
            .clone()
    };
    let at_stop = at(stop);
    let after: Vec<&Sample> = tr.samples.iter().filter(|s| s.t >= stop).collect();
    let drift_q = after
        .iter()
        .map(|s| (s.q[0] - at_stop.q[0]).abs())
        .fold(0.0, f64::max);
    let drift_qd = after
        .iter()
        .map(|s| (s.q_d[0] - at_stop.q_d[0]).abs())
        .fold(0.0, f64::max);
    let last = tr.samples.last().unwrap();
    println!(
        "approach {start:.3}..{stop:.3} s, first touch {touch:.3} s (detected after {:.0} ms), \
         roll at stop q_d {:.3} q {:.3}, drift after stop: q {drift_q:.4} q_d {drift_qd:.4} rad, \
         peak force on the person {peak:.2} N, final force {:.2} N",
        (stop - touch) * 1e3,
        at_stop.q_d[0],
        at_stop.q[0],
        last.human_force
    );
    // The contact comes from the person: nothing touched before the arm moved.
    assert!(
        touch > start,
        "touch at {touch} before the approach at {start}"
    );
    // Detection: the residual has to build up past δ, then the 11-sample median needs 6
    // samples over it (72 ms); 0.25 s leaves room for a slow build-up at 0.2 rad/s.
    assert!(
        stop - touch <= 0.25,
        "stopped {:.3} s after the touch",
        stop - touch
    );
    // Stopped: after the freeze the command overshoots (critically damped posture task,
    // v ≈ 0.2 rad/s, stiffness 10: about v / (e √K) ≈ 0.02 rad) and comes back; the arm
    // (pressed on the back) moves less. 0.04 rad is 1.7 cm at the 0.42 m hand tip.
    assert!(
        drift_qd <= 0.04,
        "command moved {drift_qd} rad after the stop"
    );
    assert!(drift_q <= 0.04, "arm moved {drift_q} rad after the stop");
    // Far from the goal (0.3 rad): the stop is not the end of the motion.
    assert!(last.q_d[0] > 0.9, "roll command {} at the end", last.q_d[0]);
    // A light touch: 10 N is a quarter of the weakest quasi-static limit for the back in
    // ISO/TS 15066 (the penalty contact is 3000 N/m: 10 N is 3.3 mm of penetration).
    assert!(peak <= 10.0, "peak contact force {peak} N");
    // The arm stays in contact (it is frozen there, not withdrawn) with a small force.
    assert!(
        last.human_force > 0.0 && last.human_force <= 5.0,
        "{}",
        last.human_force
    );
}

#[test]
fn stop_at_back_without_the_person_reaches_the_goal() {
    let tr = run(
        &example("stop_at_back.toml"),
        &[NO_PERSON],
        &["LShoulderRoll"],
    );
    let (_, end, output) = visit(&tr, "Approach");
    assert_eq!(output.as_deref(), Some("OK"), "{:?}", tr.summary);
    assert!(end.is_some());
    let worst = tr.samples.iter().map(|s| s.r[0].abs()).fold(0.0, f64::max);
    println!("no person: approach ended at {end:?}, largest |r| {worst:.4} rad");
    assert!(tr
        .samples
        .iter()
        .all(|s| s.human_force == 0.0 && !s.contact[0]));
    // Margin of the free-motion residual under δ: the stop with the person is not a
    // false positive of the motion itself.
    assert!(worst < STOP_THRESHOLD - 0.005, "free-motion |r| {worst}");
    // "OK" means within the state's threshold (0.02 rad) of the goal 0.3.
    let last = tr.samples.last().unwrap();
    assert!((last.q_d[0] - 0.3).abs() <= 0.02, "{}", last.q_d[0]);
}
