//! Gains, weights, periods and durations are checked where they are read: finite and in
//! a documented range, with an error that names the key, the range and the unit.

mod common;

use std::sync::Arc;

use serde::Deserialize;
use tact_framework::config::typed::{self, bounds, Num};
use tact_framework::config::{ranges, Range};
use tact_framework::controller::Controller;
use tact_framework::fsm::{Pause, State};
use tact_framework::model::{Model, RootJoint};
use tact_framework::robot::Robot;
use tact_framework::states::{PostureState, Say};
use tact_framework::tasks::{constraint_from_config, task_from_config, PostureTask};
use toml::Table;

fn table(text: &str) -> Table {
    toml::from_str(text).unwrap_or_else(|e| panic!("{e}\n{text}"))
}

/// A two-joint pendulum robot `arm` (joints j0, j1, limits ±10 rad from the test URDF)
/// with a posture task `arm_posture` over both joints.
fn controller() -> Controller {
    let urdf = common::pendulum_urdf(&[1.0, 1.0], &[0.5, 0.5], &[0.25, 0.25], &[0.01, 0.01]);
    let model = Model::from_urdf_str(&urdf, RootJoint::Fixed, "arm").unwrap();
    let mut ctl = Controller::new(0.005);
    ctl.add_robot(Robot::from_model("arm", Arc::new(model)));
    ctl.add_task(Box::new(PostureTask::new("arm_posture", "arm")), None)
        .unwrap();
    ctl
}

/// One key of each shared range the test reads.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(dead_code)]
struct Ranged {
    stiffness: Option<Num<bounds::Stiffness>>,
    weight: Option<Num<bounds::Weight>>,
    threshold: Option<Num<bounds::AngleThreshold>>,
    absent: Option<Num<bounds::Length>>,
}

fn ranged(text: &str) -> Result<Ranged, tact_framework::config::ConfigError> {
    typed::from_table("task 'p'", &table(text))
}

#[test]
fn a_range_error_names_the_key_the_range_and_the_unit() {
    let e = ranged("stiffness = nan").unwrap_err();
    assert_eq!(e.key, "stiffness");
    assert_eq!(
        e.message,
        "must be a finite number in [0, 1e6] 1/s², found NaN"
    );
    assert!(ranged("weight = -1").is_err());
    // 2e6 is twice the stiffness cap.
    assert!(ranged("stiffness = 2e6").is_err());
    // `(0, …]`: a threshold of exactly 0 is refused, and the message says so.
    let e = ranged("threshold = 0").unwrap_err();
    assert!(
        e.message.starts_with("must be a finite number in (0, "),
        "{e}"
    );
    // Absent keys are absent: the type's default applies, outside the range check (a
    // default may be "no limit").
    assert!(ranged("").unwrap().absent.is_none());
    // The bounds themselves are accepted.
    let r = Range::closed(0.0, 1.0, "");
    assert!(r.contains(0.0) && r.contains(1.0) && !r.contains(1.0 + 1e-12));
    assert!(!r.contains(f64::NAN) && !Range::closed(0.0, f64::MAX, "").contains(f64::INFINITY));
}

#[test]
fn the_stiffness_cap_is_the_stable_step_at_one_millisecond() {
    // One task alone, a = −K e − D v with D = 2√K, integrated as the controller does
    // (q += v dt + ½ a dt², v += a dt): at the cap and dt = 1 ms, K dt² = 1 is the edge
    // of stability; just below it the error decays, just above it grows. The dominant
    // eigenvalue is −0.86 at 0.9 × the cap and −1.13 at 1.1 ×: over 200 steps the error
    // falls to ~1e-13 or grows to ~1e10 (fewer steps than it takes to overflow).
    let run = |k: f64| {
        let dt = 1e-3;
        let d = 2.0 * k.sqrt();
        let (mut e, mut v) = (1.0_f64, 0.0_f64);
        for _ in 0..200 {
            let a = -k * e - d * v;
            e += v * dt + 0.5 * a * dt * dt;
            v += a * dt;
        }
        e.abs()
    };
    let cap = ranges::STIFFNESS.max;
    assert!(run(0.9 * cap) < 1e-6, "stable below the cap");
    assert!(run(1.1 * cap) > 1.0, "unstable above the cap");
}

#[test]
fn task_gains_out_of_range_are_refused_with_the_key() {
    // Every task type reads its gains through the same reader; 1e18 is the stiffness of
    // the run whose commanded speeds reached 1.69× the URDF limit.
    let cases = [
        ("posture", "robot = \"arm\""),
        ("com", "robot = \"arm\""),
        ("position", "robot = \"arm\"\nframe = \"tool\""),
        ("orientation", "robot = \"arm\"\nframe = \"tool\""),
        ("transform", "robot = \"arm\"\nframe = \"tool\""),
        (
            "relative_transform",
            "robot = \"arm\"\nframe = \"tool\"\nrelative_to = \"l2\"",
        ),
        (
            "gaze",
            "robot = \"arm\"\ncamera_frame = \"camera\"\npoint = [1, 0, 1]",
        ),
        ("pbvs", "robot = \"arm\"\nframe = \"tool\""),
        ("admittance", "robot = \"arm\"\nframe = \"tool\""),
    ];
    for (ty, keys) in cases {
        let ok = table(&format!(
            "type = \"{ty}\"\n{keys}\nstiffness = 1e6\nweight = 1e8"
        ));
        task_from_config("t", &ok).unwrap_or_else(|e| panic!("{ty}: the bounds pass: {e}"));
        for (key, value) in [
            ("stiffness", "1e18"),
            ("stiffness", "nan"),
            ("stiffness", "-1"),
            ("weight", "1e9"),
            ("weight", "inf"),
        ] {
            let bad = table(&format!("type = \"{ty}\"\n{keys}\n{key} = {value}"));
            let e = task_from_config("t", &bad)
                .err()
                .unwrap_or_else(|| panic!("{ty}: {key} = {value} accepted"));
            assert_eq!(e.key, key, "{ty}: {e}");
        }
    }
    // Vector gains name the entry at fault.
    let bad = table("type = \"transform\"\nrobot = \"arm\"\nframe = \"tool\"\ndim_weight = [1, 1, 1, 1, 1e9, 1]");
    assert_eq!(
        task_from_config("t", &bad).err().unwrap().key,
        "dim_weight[4]"
    );
    let bad = table("type = \"com\"\nrobot = \"arm\"\ndamping = [1, 3e3, 1]");
    assert_eq!(task_from_config("t", &bad).err().unwrap().key, "damping[1]");
    // Admittance: the filter keeps a share of the last velocity, so in [0, 1].
    let bad = table("type = \"admittance\"\nrobot = \"arm\"\nframe = \"tool\"\nfilter_gain = nan");
    assert_eq!(
        task_from_config("t", &bad).err().unwrap().key,
        "filter_gain"
    );
    let bad =
        table("type = \"admittance\"\nrobot = \"arm\"\nframe = \"tool\"\nmax_velocity = [0, 0.1]");
    assert_eq!(
        task_from_config("t", &bad).err().unwrap().key,
        "max_velocity[0]"
    );
    // Targets are finite.
    let bad = table(
        "type = \"position\"\nrobot = \"arm\"\nframe = \"tool\"\ntarget_position = [0, nan, 0]",
    );
    assert_eq!(
        task_from_config("t", &bad).err().unwrap().key,
        "target_position[1]"
    );
}

#[test]
fn a_configured_posture_target_outside_the_joint_limits_fails_at_the_first_step() {
    // The pendulum's joints are limited to ±10 rad: 100 rad is out of reach, and the
    // joint-limit constraint would hold the joint short of it for ever.
    let mut ctl = controller();
    ctl.remove_task("arm_posture").unwrap();
    let t = table("type = \"posture\"\nrobot = \"arm\"\ntarget = { j0 = 100.0 }");
    let (task, completion) = task_from_config("arm_posture", &t).unwrap();
    ctl.add_task(task, completion).unwrap();
    let e = ctl.step().expect_err("the step refuses the target");
    let text = e.to_string();
    assert!(
        text.contains("target.j0") && text.contains("[-10, 10]"),
        "{text}"
    );
    // A target inside the limits runs.
    let mut ctl = controller();
    ctl.remove_task("arm_posture").unwrap();
    let t = table("type = \"posture\"\nrobot = \"arm\"\ntarget = { j0 = 9.5 }");
    let (task, completion) = task_from_config("arm_posture", &t).unwrap();
    ctl.add_task(task, completion).unwrap();
    ctl.step().unwrap();
}

#[test]
fn the_posture_state_checks_its_targets_and_numbers_at_load() {
    let ctl = controller();
    let validate = |text: &str| {
        let mut s = PostureState::new("Stand");
        s.configure(&table(text))?;
        State::<Controller>::validate(&s, &ctl)
    };
    // 100 rad is outside the ±10 rad limits: before, the state waited for ever.
    let e = validate("posture = { j0 = 100.0 }").unwrap_err();
    assert!(e.to_string().contains("posture.j0"), "{e}");
    assert!(e.to_string().contains("limits [-10, 10]"), "{e}");
    let e = validate("posture = { j9 = 0.1 }").unwrap_err();
    assert!(e.to_string().contains("no joint 'j9'"), "{e}");
    assert!(e.to_string().contains("did you mean 'j0'"), "{e}");
    let e = validate("posture = { j0 = 0.1 }\ntask = \"missing\"").unwrap_err();
    assert!(e.to_string().contains("config key `task`"), "{e}");
    // Numbers are refused by `configure` itself: a threshold ≤ 0 is never met, NaN never
    // compares, and a stiffness above the cap is unstable.
    for (text, key) in [
        ("posture = { j0 = 0.1 }\nthreshold = -0.01", "threshold"),
        ("posture = { j0 = 0.1 }\nthreshold = nan", "threshold"),
        ("posture = { j0 = 0.1 }\nstiffness = 1e18", "stiffness"),
    ] {
        let mut s = PostureState::new("Stand");
        let e = s.configure(&table(text)).unwrap_err();
        assert!(e.to_string().contains(&format!("`{key}`")), "{text}: {e}");
    }
    validate("posture = { j0 = 9.9, j1 = -9.9 }\nthreshold = 0.01\nstiffness = 5").unwrap();
}

#[test]
fn say_and_pause_durations_are_finite_and_bounded() {
    // A NaN duration never counts down to zero: the FSM waited for ever.
    for text in [
        "text = \"hi\"\nduration = nan",
        "text = \"hi\"\nduration = -1",
        "text = \"hi\"\nduration = 2e6",
    ] {
        let mut s = Say::new("Hello");
        let e = State::<Controller>::configure(&mut s, &table(text)).unwrap_err();
        assert!(e.to_string().contains("`duration`"), "{text}: {e}");
    }
    let mut s = Say::new("Hello");
    State::<Controller>::configure(&mut s, &table("text = \"hi\"\nduration = 1e6")).unwrap();
    // Pause: 2e6 s is beyond the 1e6 s cap (11.6 days).
    let mut p = Pause::new("Wait");
    let e = State::<Controller>::configure(&mut p, &table("duration = 2e6")).unwrap_err();
    assert!(e.to_string().contains("[0, 1e6] s"), "{e}");
}

#[test]
fn constraint_parameters_out_of_range_are_refused_with_the_key() {
    for (ty, keys, key) in [
        // Above 1 the controller could exceed the URDF velocity limits.
        ("joint_limits", "robot = \"arm\"\nvelocity_fraction = 1.5", "velocity_fraction"),
        ("joint_limits", "robot = \"arm\"\nvelocity_fraction = 0", "velocity_fraction"),
        // The two zones meet at half the range.
        ("joint_limits", "robot = \"arm\"\ninteraction = 0.6", "interaction"),
        // Above 1 the QP could command more than the effort limits.
        ("dynamics", "robot = \"arm\"\ntorque_scale = 2", "torque_scale"),
        ("contact", "stiffness = 1e18", "stiffness"),
        ("contact", "damping = nan", "damping"),
        ("collision", "robot = \"arm\"\nself_collisions = true\ndamping_offset = inf", "damping_offset"),
        ("collision", "robot = \"arm\"\npairs = [[\"l0\", \"l1\", nan, 0.01]]", "pairs[0][2]"),
        ("collision", "robot = \"arm\"\nenvironment = [{ name = \"b\", type = \"sphere\", radius = 0 }]\nself_collisions = true", "environment[0].radius"),
        ("bounded_speed", "robot = \"arm\"\nframe = \"l1\"\nupper = [1, 1, 1, 1, 1, nan]", "upper[5]"),
    ] {
        let bad = table(&format!("type = \"{ty}\"\n{keys}"));
        let e = constraint_from_config("k", &bad)
            .err()
            .unwrap_or_else(|| panic!("{ty}: {keys} accepted"));
        assert_eq!(e.key, key, "{ty}: {e}");
    }
}
