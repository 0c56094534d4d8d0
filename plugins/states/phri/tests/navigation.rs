//! `NavigateToHuman` on the simulator: convergence within the base's speed and acceleration
//! limits, a head kept on the person, tracking loss (scripted occlusions) with stop, speech,
//! resume or give-up, and configuration errors.

mod common;

use common::{planar, scene, visit, wrap, yaw_of, BaseMotion, Run, SEATED, SEATED_Z};
use nalgebra::Vector3;
use tact_framework::runner::{Session, SessionOptions};
use tact_framework::spatial::Transform;

/// The person sits 1.2 m ahead of Pepper, facing −y: their right side, where the target
/// is, faces Pepper, so the straight way there passes no knee (there is no collision
/// constraint in these manifests).
const HUMAN: [f64; 3] = [1.2, 0.0, SEATED_Z];
const HUMAN_YAW: f64 = -std::f64::consts::FRAC_PI_2;
/// ʰX_b*: the base target in the pelvis frame (the state's defaults, mc_rtc's values).
const TARGET: (f64, f64, f64) = (0.1, -0.45, 1.3);

fn manifest(state: &str, simulation: &str) -> String {
    scene(
        [0.0, 0.0, 0.0],
        HUMAN,
        HUMAN_YAW,
        SEATED,
        &format!(
            r#"
[fsm]
init = "Navigate"

[states.Navigate]
base = "NavigateToHuman"
robot = "pepper"
base_task = "pepper_base"
{state}

[simulation]
[simulation.human]
robot = "human"
mode = "hold"
[simulation.tracker]
rate = 15
latency = 0.1
dropout_probability = 0.02
{simulation}
"#
        ),
    )
}

/// The world pose of the base target: the pelvis pose composed with ʰX_b*.
fn world_target() -> Transform {
    let pelvis = planar(HUMAN[0], HUMAN[1], HUMAN_YAW);
    pelvis.compose(&planar(TARGET.0, TARGET.1, TARGET.2))
}

/// Planar distance ‖(x, y, yaw)‖ between two floor poses.
fn planar_error(a: &Transform, b: &Transform) -> f64 {
    let d = a.translation - b.translation;
    (d.x * d.x + d.y * d.y + wrap(yaw_of(a) - yaw_of(b)).powi(2)).sqrt()
}

/// Asserts the base stayed within the manifest's bounds, the thesis' 0.1 m/s and 0.3 m/s²
/// on the norm of (vx, vy) in the controller (the constraint's 16-gon lies inside the
/// circle) and at the wheels, 0.5 rad/s and 0.75 rad/s² in yaw.
fn assert_bounded(m: &BaseMotion) {
    eprintln!("{m:#?}");
    assert!(m.control_speed <= 0.1 + 1e-9, "{m:?}");
    assert!(m.control_acceleration <= 0.3 + 1e-6, "{m:?}");
    assert!(m.measured_speed <= 0.1 + 1e-9, "{m:?}");
    assert!(m.measured_yaw_rate <= 0.5 + 1e-9, "{m:?}");
    // + |v| |ω| = 0.05 m/s² of frame rotation in base-frame velocity differences.
    assert!(m.measured_acceleration <= 0.3 + 0.05, "{m:?}");
    assert!(m.measured_yaw_acceleration <= 0.75 + 1e-6, "{m:?}");
}

#[test]
fn converges_within_the_base_limits_and_keeps_the_head_in_view() {
    let mut run = Run::open(&manifest("", ""), 1);
    let mut motion = BaseMotion::default();
    let states = run.run(60.0, |s| motion.record(s));
    let nav = visit(&states, "Navigate");
    eprintln!("{states:?}");
    assert_eq!(nav.output.as_deref(), Some("OK"));
    // The target, (0.75, −0.1) and −0.27 rad, is 0.76 m away: at 0.1 m/s that alone takes
    // 7.6 s, minus the 0.08 of the threshold, plus the speed-up and the PD's slower final
    // approach. 25 s fails a base that wanders or stalls.
    let end = nav.end.unwrap();
    assert!(end > 6.0 && end < 25.0, "navigation took {end} s");
    assert_bounded(&motion);

    // Where the base really is (plant odometry) against the true target: the state stops
    // at a PBVS error of 0.08 measured through the tracker (1 cm, 0.02 rad noise).
    let base = common::measured_base(&run.session);
    let e = planar_error(&base, &world_target());
    eprintln!(
        "final base {:?}, error to the true target {e:.3}",
        base.translation
    );
    assert!(e <= 0.08 + 0.03, "final error {e}");

    // The gaze task kept the person's head near the image centre.
    let ctl = &mut run.session.runner.controller;
    let head = {
        let h = ctl.robot_mut("human").unwrap();
        h.update_kinematics();
        let f = h.frame("HeadLink").unwrap();
        h.frame_pose(f).translation
    };
    let p = ctl.robot_mut("pepper").unwrap();
    p.update_kinematics();
    let cam = p.frame_pose(p.frame("CameraTop_optical_frame").unwrap());
    let in_cam: Vector3<f64> = cam.inverse_transform_point(&head);
    let (u, v) = (in_cam.x / in_cam.z, in_cam.y / in_cam.z);
    eprintln!("head in the image: ({u:.3}, {v:.3})");
    // 0.1 in normalised coordinates is 6° off the optical axis.
    assert!(in_cam.z > 0.0 && u.abs() < 0.1 && v.abs() < 0.1);
}

#[test]
fn drives_through_a_waypoint_first() {
    // A waypoint 0.6 m in front of the person and 0.8 m to their right: (0.4, −0.6) in
    // the world, off the straight way to the target at (0.75, −0.1).
    let mut run = Run::open(
        &manifest(
            "waypoints = [{ position = [0.6, -0.8] }]\nwaypoint_threshold = 0.1",
            "",
        ),
        7,
    );
    let mut closest = f64::INFINITY;
    let states = run.run(60.0, |s| {
        let b = common::measured_base(s);
        closest = closest.min((b.translation.x - 0.4).hypot(b.translation.y + 0.6));
    });
    let nav = visit(&states, "Navigate");
    assert_eq!(nav.output.as_deref(), Some("OK"));
    eprintln!(
        "closest to the waypoint {closest:.3} m, done at {:?}",
        nav.end
    );
    // Passed within its threshold (0.1 on x, y and yaw together) plus tracker noise.
    assert!(closest < 0.11, "closest {closest}");
    let e = planar_error(&common::measured_base(&run.session), &world_target());
    assert!(e <= 0.08 + 0.03, "final error {e}");
}

/// Cycles of one run: time, tracking flag, measured base position and speed.
struct Trace {
    t: Vec<f64>,
    tracking: Vec<f64>,
    xy: Vec<[f64; 2]>,
    speed: Vec<f64>,
}

fn trace(run: &mut Run, until: f64) -> (Vec<tact_framework::runner::VisitedState>, Trace) {
    let mut tr = Trace {
        t: vec![],
        tracking: vec![],
        xy: vec![],
        speed: vec![],
    };
    let states = run.run(until, |s| {
        let ctl = &s.runner.controller;
        let r = ctl.robot("pepper").unwrap();
        tr.t.push(ctl.time);
        tr.tracking.push(
            ctl.datastore
                .get::<f64>("navigation.tracking")
                .copied()
                .unwrap_or(f64::NAN),
        );
        tr.xy.push([r.q_measured[0], r.q_measured[1]]);
        tr.speed.push(r.v_measured[0].hypot(r.v_measured[1]));
    });
    (states, tr)
}

/// The first time at or after `from` when the tracking flag becomes `value`.
fn flag_time(tr: &Trace, from: f64, value: f64) -> Option<f64> {
    tr.t.iter()
        .zip(&tr.tracking)
        .find(|(t, f)| **t >= from && **f == value)
        .map(|(t, _)| *t)
}

const LOST_TEXT: &str = "Where did you go?";

#[test]
fn occlusion_stops_the_base_says_so_and_resumes() {
    let state = format!("lost_timeout = 0.5\nlost_wait = 10.0\nlost_text = \"{LOST_TEXT}\"");
    // Hidden from 3 s to 6 s, while the base drives at full speed.
    let sim = "[[simulation.tracker.occlusions]]\nstart = 3.0\nduration = 3.0";
    let mut run = Run::open(&manifest(&state, sim), 2);
    let (states, tr) = trace(&mut run, 60.0);
    eprintln!("{states:?}");
    // The last capture before 3 s is published 0.1 s later; 0.5 s without any makes it
    // lost: at 3.1 + 0.5 s (one capture period, 0.067 s, of slack either way).
    let lost = flag_time(&tr, 1.0, 0.0).expect("tracking never lost");
    assert!((3.5..=3.75).contains(&lost), "lost at {lost}");
    // The first capture after the occlusion (at 6.0 s) is published at 6.1 s.
    let back = flag_time(&tr, lost, 1.0).expect("tracking never resumed");
    assert!((6.05..=6.2).contains(&back), "back at {back}");
    // Braking from at most 0.1 m/s at 0.3 m/s² takes 0.33 s:
    // 0.6 s after the loss the base stands, and stays where it stopped.
    let window: Vec<usize> = (0..tr.t.len())
        .filter(|&i| tr.t[i] >= lost + 0.6 && tr.t[i] < back)
        .collect();
    let max_speed = window.iter().map(|&i| tr.speed[i]).fold(0.0, f64::max);
    let (a, b) = (tr.xy[window[0]], tr.xy[*window.last().unwrap()]);
    let drift = (a[0] - b[0]).hypot(a[1] - b[1]);
    eprintln!("lost {lost}, back {back}, speed while lost ≤ {max_speed:.2e}, drift {drift:.2e}");
    assert!(max_speed < 2e-3, "the base kept moving: {max_speed} m/s");
    assert!(drift < 5e-3, "the base drifted {drift} m while lost");
    // It was moving before (so stopping is not trivial).
    let before = (0..tr.t.len())
        .filter(|&i| tr.t[i] > 2.0 && tr.t[i] < 3.0)
        .map(|i| tr.speed[i])
        .fold(0.0, f64::max);
    assert!(before > 0.05, "speed before the occlusion {before}");
    let speech = run.speech();
    eprintln!("{speech:?}");
    assert_eq!(speech.len(), 1, "said the lost text once: {speech:?}");
    assert!(speech[0].1.contains(LOST_TEXT));
    assert!((speech[0].0 - lost).abs() < 0.013);
    // Then it goes on to the target.
    assert_eq!(visit(&states, "Navigate").output.as_deref(), Some("OK"));
}

#[test]
fn gives_up_when_the_person_does_not_reappear() {
    let state = format!("lost_timeout = 0.5\nlost_wait = 2.0\nlost_text = \"{LOST_TEXT}\"");
    let sim = "[[simulation.tracker.occlusions]]\nstart = 3.0\nduration = 100.0";
    let mut run = Run::open(&manifest(&state, sim), 3);
    let (states, tr) = trace(&mut run, 30.0);
    let nav = visit(&states, "Navigate");
    let lost = flag_time(&tr, 1.0, 0.0).expect("tracking never lost");
    eprintln!("{states:?}, lost at {lost}");
    assert_eq!(nav.output.as_deref(), Some("TrackingLost"));
    // `lost_wait` after the loss, to a control step.
    let end = nav.end.unwrap();
    assert!((end - (lost + 2.0)).abs() <= 0.013, "gave up at {end}");
    assert!(tr.speed.last().unwrap() < &2e-3);
    assert_eq!(run.speech().len(), 1);
}

#[test]
fn configuration_errors_name_the_state_and_key() {
    // The error a manifest stops with: found when it is opened (every state is configured
    // and validated then), else when the state starts.
    let error = |text: String| -> String {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("m.toml");
        std::fs::write(&path, text).unwrap();
        let mut s = match Session::open(&path, &SessionOptions::default()) {
            Ok(s) => s,
            Err(e) => return e.to_string(),
        };
        while s.runner.cycle().unwrap() && s.runner.controller.time < 1.0 {}
        format!("{:?}", s.runner.ending())
    };
    let msg = error(manifest("lost_timout = 0.5", ""));
    assert!(
        msg.contains("Navigate") && msg.contains("lost_timout") && msg.contains("lost_timeout"),
        "{msg}"
    );
    let msg = error(manifest("target_position = [0.1]", ""));
    assert!(
        msg.contains("target_position") && msg.contains("expected 2 entries, found 1"),
        "{msg}"
    );
    let msg = error(manifest("waypoints = [{ position = [1.0] }]", ""));
    assert!(msg.contains("waypoints[0].position"), "{msg}");
    let msg = error(manifest("camera_frame = \"eye\"", ""));
    assert!(
        msg.contains("camera_frame") && msg.contains("'eye'"),
        "{msg}"
    );
}
