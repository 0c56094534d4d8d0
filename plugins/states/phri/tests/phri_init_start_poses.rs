//! `examples/phri_init.toml` end to end from 20 start poses (distance to the person's pelvis
//! 1.0–1.5 m, heading ±30°, one seed each): the whole FSM of thesis Fig. 4.1 must complete
//! in order in every one of them, Pepper must never touch the chair, it must touch the
//! person only in the contact states, and the total contact force on the person must stay
//! under 10 N over the whole run (the hand phase included). The 20 sessions run on the
//! machine's cores in parallel, without logs.

mod common;

use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;
use std::time::Instant;

use tact_framework::runner::Ending;
use tact_sim::{ContactParty, SimContact, HUMAN_CONTACT_FORCE, SIM_CONTACTS};

/// The states of Fig. 4.1 in the order a successful run visits them.
const SEQUENCE: [&str; 11] = [
    "StandStraight",
    "NavigateToHuman",
    "IntentCommunication",
    "PreContactBack",
    "MakeContactBack",
    "PreContactHand",
    "AskHand",
    "MakeContactHand",
    "RemoveContacts",
    "ThankYou",
    "MoveAway",
];

/// States in which Pepper may touch the person: from the back contact's making to the
/// removal of both contacts (the forearm stays on the back while the hand is taken), on
/// the success path or after a contact that was not felt.
const CONTACT_STATES: [&str; 6] = [
    "MakeContactBack",
    "PreContactHand",
    "AskHand",
    "MakeContactHand",
    "RemoveContacts",
    "ReleaseNoContact",
];

/// The bound on the total contact force on the person (N).
const FORCE_BOUND: f64 = 10.0;

/// The person's pelvis in the manifest, facing −x (towards Pepper's nominal start).
const PELVIS: [f64; 2] = [1.2, 0.0];

#[derive(Debug, Clone)]
struct Outcome {
    pose: (f64, f64, u64),
    completed: bool,
    visited: Vec<(String, Option<String>)>,
    ending: String,
    sim_time: f64,
    /// Largest contact force on the person before the hand is asked for (N).
    force_before_hand: f64,
    /// Largest contact force on the person over the run (N).
    force_max: f64,
    /// Largest contact force on the person per state, in the order first visited (N).
    force_by_state: Vec<(String, f64)>,
    /// First forbidden contact: (time, state, pair).
    violation: Option<(f64, String, String)>,
}

fn party(p: &ContactParty) -> String {
    match p {
        ContactParty::Robot { robot, body } => format!("{robot}:{body}"),
        ContactParty::Obstacle(o) => format!("obstacle:{o}"),
    }
}

/// The manifest with Pepper `distance` m from the pelvis, on the person's forward axis,
/// turned by `heading` rad from facing them.
fn manifest(distance: f64, heading: f64) -> String {
    let root = common::repo_root();
    let text = std::fs::read_to_string(root.join("examples/phri_init.toml")).unwrap();
    let start =
        "name = \"pepper\"\nmodule = \"pepper\"\nposition = [0.0, 0.0, 0.0]\nrpy = [0.0, 0.0, 0.0]";
    assert!(
        text.contains(start),
        "the manifest's Pepper start pose moved"
    );
    let text = text.replace(
        start,
        &format!(
            "name = \"pepper\"\nmodule = \"pepper\"\nposition = [{}, 0.0, 0.0]\nrpy = [0.0, 0.0, {heading}]",
            PELVIS[0] - distance
        ),
    );
    // Model files are named from the manifest's directory; the copy is opened elsewhere.
    text.replace(
        "\"contact_observer/",
        &format!("\"{}/examples/contact_observer/", root.display()),
    )
}

fn run_one(distance: f64, heading: f64, seed: u64) -> Outcome {
    let mut run = common::Run::open_unlogged(&manifest(distance, heading), seed);
    let mut force_by_state: Vec<(String, f64)> = Vec::new();
    let mut force_before_hand: f64 = 0.0;
    let mut force_max: f64 = 0.0;
    let mut violation = None;
    let mut hand_asked = false;
    let states = run.run(300.0, |s| {
        let ctl = &s.runner.controller;
        let state = s
            .runner
            .fsm
            .as_ref()
            .and_then(|f| f.current_state().map(str::to_string))
            .unwrap_or_default();
        hand_asked |= state == "AskHand";
        let f = ctl
            .datastore
            .get::<f64>(HUMAN_CONTACT_FORCE)
            .copied()
            .unwrap_or(0.0);
        force_max = force_max.max(f);
        match force_by_state.last_mut() {
            Some((name, m)) if *name == state => *m = m.max(f),
            _ => force_by_state.push((state.clone(), f)),
        }
        if !hand_asked {
            force_before_hand = force_before_hand.max(f);
        }
        if violation.is_some() {
            return;
        }
        if let Ok(contacts) = ctl.datastore.get::<Vec<SimContact>>(SIM_CONTACTS) {
            for c in contacts.iter().filter(|c| c.force > 0.0) {
                let robots = (c.first.robot(), c.second.robot());
                let pepper = robots.0 == Some("pepper") || robots.1 == Some("pepper");
                let human = robots.0 == Some("human") || robots.1 == Some("human");
                let obstacle = robots.0.is_none() || robots.1.is_none();
                let forbidden =
                    pepper && (obstacle || (human && !CONTACT_STATES.contains(&state.as_str())));
                if forbidden {
                    violation = Some((
                        ctl.time,
                        state.clone(),
                        format!("{}–{} {:.1} N", party(&c.first), party(&c.second), c.force),
                    ));
                }
            }
        }
    });
    let ending = format!("{:?}", run.session.runner.ending());
    let visited: Vec<(String, Option<String>)> = states
        .iter()
        .map(|v| (v.name.clone(), v.output.clone()))
        .collect();
    let completed = matches!(run.session.runner.ending(), Some(Ending::FsmFinished(o)) if o == "OK")
        && visited.len() == SEQUENCE.len()
        && visited
            .iter()
            .zip(SEQUENCE)
            .all(|((n, o), want)| n == want && o.as_deref() == Some("OK"));
    Outcome {
        pose: (distance, heading, seed),
        completed,
        visited,
        ending,
        sim_time: run.session.runner.controller.time,
        force_before_hand,
        force_max,
        force_by_state,
        violation,
    }
}

/// Start poses: distances 1.0, 1.125 … 1.5 m × headings −30°, −10°, 10°, 30°; seeds 1…20.
fn poses() -> Vec<(f64, f64, u64)> {
    let mut out = Vec::new();
    for (i, d) in [1.0, 1.125, 1.25, 1.375, 1.5].into_iter().enumerate() {
        for (j, h) in [-30.0f64, -10.0, 10.0, 30.0].into_iter().enumerate() {
            out.push((d, h.to_radians(), (i * 4 + j + 1) as u64));
        }
    }
    out
}

/// Runs `poses` on one thread per core (at least two), each taking the next pose.
fn run_all(poses: &[(f64, f64, u64)]) -> Vec<Outcome> {
    let threads = std::thread::available_parallelism().map_or(2, |n| n.get().max(2));
    let next = AtomicUsize::new(0);
    let out = Mutex::new(Vec::new());
    std::thread::scope(|s| {
        for _ in 0..threads.min(poses.len()) {
            s.spawn(|| loop {
                let i = next.fetch_add(1, Ordering::Relaxed);
                let Some(&(d, h, seed)) = poses.get(i) else {
                    break;
                };
                let o = run_one(d, h, seed);
                eprintln!(
                    "pose d = {d:.3} m, heading = {:+.0}°, seed {seed}: {} in {:.1} s, force ≤ {:.2} N ({:.2} N before the hand), violation {:?}",
                    h.to_degrees(),
                    if o.completed { "completed" } else { "FAILED" },
                    o.sim_time,
                    o.force_max,
                    o.force_before_hand,
                    o.violation
                );
                let phases: Vec<String> = o
                    .force_by_state
                    .iter()
                    .filter(|(_, f)| *f > 0.0)
                    .map(|(n, f)| format!("{n} {f:.2}"))
                    .collect();
                eprintln!("  force per state (N): {}", phases.join(", "));
                if !o.completed {
                    eprintln!("  visited {:?}, ending {}", o.visited, o.ending);
                }
                out.lock().unwrap().push(o);
            });
        }
    });
    out.into_inner().unwrap()
}

fn check(outcomes: &[Outcome], min_completed: usize) {
    let completed = outcomes.iter().filter(|o| o.completed).count();
    eprintln!("{completed}/{} runs completed", outcomes.len());
    assert!(
        completed >= min_completed,
        "only {completed} of {} runs completed",
        outcomes.len()
    );
    for o in outcomes {
        assert!(
            o.violation.is_none(),
            "{:?}: forbidden contact {:?}",
            o.pose,
            o.violation
        );
        // The bound, over the whole run: the forearm on the back, the hand
        // placed on Pepper's and the removal of both.
        assert!(
            o.force_max < FORCE_BOUND,
            "{:?}: {:.2} N on the person ({:.2} N before the hand was asked for)",
            o.pose,
            o.force_max,
            o.force_before_hand
        );
    }
}

#[test]
fn twenty_start_poses() {
    let t0 = Instant::now();
    let outcomes = run_all(&poses());
    eprintln!("20 runs in {:.1} s", t0.elapsed().as_secs_f64());
    check(&outcomes, 20);
}
