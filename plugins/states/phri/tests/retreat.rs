//! `ThankYou` then `MoveAway`: the base backs off and turns, each target relative to where
//! the base is when it begins, within the base's limits.

mod common;

use common::{
    measured_base, planar, scene, visit, wrap, yaw_of, BaseMotion, Run, SEATED, SEATED_Z,
};

const START: [f64; 3] = [0.5, 0.2, 0.3];

fn manifest(away: &str) -> String {
    scene(
        START,
        [1.6, 0.2, SEATED_Z],
        std::f64::consts::PI,
        SEATED,
        &format!(
            r#"
[fsm]
init = "Thanks"
transitions = [["Thanks", "OK", "Away"]]

[states.Thanks]
base = "ThankYou"
text = "Thank you, goodbye."
duration = 1.5

[states.Away]
base = "MoveAway"
robot = "pepper"
{away}

[simulation]
[simulation.human]
robot = "human"
mode = "hold"
"#
        ),
    )
}

#[test]
fn backs_off_then_turns_within_the_limits() {
    let mut run = Run::open(
        &manifest("targets = [{ translation = [-0.3, 0.0] }, { yaw = -1.0 }]\nthreshold = 0.02"),
        1,
    );
    let mut motion = BaseMotion::default();
    // Pose when the first target is reached: the translation error drops under the
    // threshold before the turn starts.
    let mut poses = Vec::new();
    let states = run.run(60.0, |s| {
        motion.record(s);
        poses.push((s.runner.controller.time, measured_base(s)));
    });
    eprintln!("{states:?}\n{motion:#?}");
    assert_eq!(visit(&states, "Thanks").output.as_deref(), Some("OK"));
    let away = visit(&states, "Away");
    assert_eq!(away.output.as_deref(), Some("OK"));
    // 0.3 m at 0.1 m/s is 3 s, 1 rad at 0.5 rad/s 2 s, plus the PD approaches.
    let took = away.end.unwrap() - away.start;
    assert!((5.0..25.0).contains(&took), "MoveAway took {took} s");
    assert!(motion.control_speed <= 0.1 + 1e-9);
    assert!(motion.measured_speed <= 0.1 + 1e-9);
    assert!(motion.measured_yaw_rate <= 0.5 + 1e-9);
    assert!(motion.measured_yaw_acceleration <= 0.75 + 1e-6);

    let start = planar(START[0], START[1], START[2]);
    let backed = start.compose(&planar(-0.3, 0.0, 0.0));
    let end = measured_base(&run.session);
    let d = end.translation - backed.translation;
    let dyaw = wrap(yaw_of(&end) - (START[2] - 1.0));
    eprintln!(
        "end {:?} yaw {:.3}: off by {:.3} m, {dyaw:.3} rad",
        end.translation,
        yaw_of(&end),
        d.norm()
    );
    // Threshold 0.02 on ‖(x, y, yaw)‖ of each target, plus the plant's lag behind the
    // control state (the base tracks the commanded twist within its own limits).
    assert!(d.norm() < 0.03 && dyaw.abs() < 0.03);
    // The back-off went straight back along the base's heading: the turn only started
    // once the base had backed off (its heading still the start's 0.25 m into it).
    let (_, mid) = poses
        .iter()
        .find(|(_, p)| (p.translation - start.translation).norm() > 0.25)
        .unwrap();
    assert!(wrap(yaw_of(mid) - START[2]).abs() < 0.01);
    let speech = run.speech();
    assert_eq!(speech.len(), 1);
    assert!(speech[0].1.contains("Thank you, goodbye."));
}

#[test]
fn bad_targets_are_reported() {
    for (away, needle) in [
        (
            "targets = [{ translation = [1.0] }]",
            "targets[0].translation",
        ),
        ("targets = [{ turn = 1.0 }]", "targets[0].turn"),
        ("targets = []", "at least one"),
        ("base_task = \"nope\"", "no task named 'nope'"),
    ] {
        let msg = Run::error_of(&manifest(away), 3.0);
        assert!(msg.contains(needle), "{away}: {msg}");
    }
}
