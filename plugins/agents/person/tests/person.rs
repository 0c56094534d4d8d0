//! The simulated person and what the pHRI scenario tests read from the simulator: gaze
//! (`look_at`), hand offers, sway, tracker occlusions, contact-force reports and bumpers.

use nalgebra::{DVector, Vector3};
use std::sync::Arc;
use tact_framework::controller::Controller;
use tact_framework::dynamics::{self, Data};
use tact_framework::interface::Interface;
use tact_framework::model::{Model, RootJoint};
use tact_framework::robot::{
    CollisionShape, DeviceDecl, DeviceKind, Robot, RobotModule, SelfCollisionPair, ShapeGeometry,
    Surface,
};
use tact_framework::spatial::Transform;
use tact_person::{find_person, SeatedPerson};
use tact_sim::tracker::LossReason;
use tact_sim::{
    manifest_key, ContactParty, DeviceAction, DeviceCommand, SimContact, Simulation,
    DEVICE_COMMANDS, HUMAN_CONTACT_FORCE, SIM_CONTACTS,
};

const PEPPER: &str = "../../robots/pepper/urdf/pepper.urdf";
const HUMAN: &str = "../../robots/human/urdf/human.urdf";

/// The scene's person (the `[simulation.human]` agent).
fn person(s: &Simulation) -> &SeatedPerson {
    find_person(s.agents()).expect("a seated_person agent")
}

fn controller(robots: Vec<Robot>, dt: f64) -> Controller {
    let mut ctl = Controller::new(dt);
    for r in robots {
        ctl.add_robot(r);
    }
    ctl
}

fn sim(ctl: &Controller, toml_text: &str, seed: u64) -> Simulation {
    let table: toml::Table = toml::from_str(toml_text).unwrap();
    Simulation::from_config(&table, ctl, seed).unwrap()
}

fn sim_err(ctl: &Controller, toml_text: &str) -> String {
    let table: toml::Table = toml::from_str(toml_text).unwrap();
    Simulation::from_config(&table, ctl, 0)
        .unwrap_err()
        .to_string()
}

/// One control period: commands out and the plant advanced, then the readings in.
fn cycle(s: &mut Simulation, ctl: &mut Controller) {
    s.write(ctl).unwrap();
    ctl.time += ctl.dt;
    s.read(ctl).unwrap();
}

fn set_joint(r: &mut Robot, joint: &str, q: f64) {
    let b = r.joint(joint).unwrap();
    let qi = r.model.joints[b].q_index;
    r.q[qi] = q;
}

/// Pepper at the origin facing +x, right arm raised forward (shoulder pitch 0.4 rad), the
/// rest as in the module's stance. Simulated kinematically in these tests: the person's
/// behaviour is under test, not Pepper's servos.
fn pepper() -> Robot {
    let m = Arc::new(Model::from_urdf_file(PEPPER, RootJoint::Planar).unwrap());
    let mut r = Robot::from_model("pepper", m);
    for (j, q) in [
        ("LShoulderPitch", 1.56),
        ("RShoulderPitch", 0.4),
        ("LElbowRoll", -0.3),
        ("RElbowRoll", 0.3),
        ("HeadPitch", -0.2),
    ] {
        set_joint(&mut r, j, q);
    }
    let q = r.q.clone();
    r.set_configuration(&q);
    r
}

/// The human model seated: pelvis welded at `at` (0.5 m high), facing −x (towards Pepper).
fn seated_human(at: [f64; 2]) -> Robot {
    let mut hm = Model::from_urdf_file(HUMAN, RootJoint::Fixed).unwrap();
    hm.placements[0] =
        Transform::from_xyz_rpy([at[0], at[1], 0.5], [0.0, 0.0, std::f64::consts::PI]);
    let mut r = Robot::from_model("human", Arc::new(hm));
    // Arms lowered from the T-pose (the module's stance), elbows slightly bent.
    for (j, q) in [
        ("LArm_0", -1.4),
        ("RArm_0", 1.4),
        ("LForearm_0", -0.1),
        ("RForearm_0", 0.1),
    ] {
        set_joint(&mut r, j, q);
    }
    let q = r.q.clone();
    r.set_configuration(&q);
    r
}

fn placement(model: &Model, q: &DVector<f64>, frame: &str) -> Transform {
    let mut data = Data::new(model);
    dynamics::forward_kinematics(model, &mut data, q);
    dynamics::frame_placement(model, &data, model.frame_index(frame).unwrap())
}

/// Angle (deg) between the plant head frame's +x axis and the direction from the head to
/// Pepper's tablet: what the pHRI states compute from `tracker.head`.
fn gaze_error_deg(s: &Simulation, ctl: &Controller) -> f64 {
    let head = placement(
        &ctl.robots[1].model,
        s.plant_q("human").unwrap(),
        "HeadLink",
    );
    let tablet = placement(&ctl.robots[0].model, s.plant_q("pepper").unwrap(), "tablet");
    let d = (tablet.translation - head.translation).normalize();
    let x = head.rotation.column(0).into_owned();
    x.dot(&d).clamp(-1.0, 1.0).acos().to_degrees()
}

fn show(ctl: &mut Controller, image: &str) {
    ctl.datastore.insert(
        DEVICE_COMMANDS,
        vec![DeviceCommand {
            robot: "pepper".into(),
            device: "Tablet".into(),
            action: DeviceAction::Show(image.into()),
        }],
    );
}

fn say(ctl: &mut Controller, text: &str) {
    ctl.datastore.insert(
        DEVICE_COMMANDS,
        vec![DeviceCommand {
            robot: "pepper".into(),
            device: "Speaker".into(),
            action: DeviceAction::Say(text.into()),
        }],
    );
}

const SCENE: &str = r#"
[robots.pepper]
drive = "kinematic"
[human]
robot = "human"
"#;

/// Runs the gaze scene for `steps` periods with the tablet shown at step 84 (t ≈ 1 s);
/// returns (time, gaze error in deg) every period.
fn gaze_run(extra: &str, steps: usize) -> (Vec<(f64, f64)>, Simulation) {
    // The person 0.9 m in front and 0.5 m to the side: looking straight ahead is ≈ 30°
    // off the tablet, well above the few degrees a look is judged by.
    let mut ctl = controller(vec![pepper(), seated_human([0.9, 0.5])], 0.012);
    let mut s = sim(&ctl, &format!("{SCENE}{extra}"), 1);
    s.start(&mut ctl).unwrap();
    let mut out = Vec::new();
    for k in 0..steps {
        if k == 84 {
            show(&mut ctl, "hello.png");
        }
        cycle(&mut s, &mut ctl);
        out.push((ctl.time, gaze_error_deg(&s, &ctl)));
    }
    (out, s)
}

#[test]
fn the_person_looks_at_the_tablet_after_the_delay_for_the_duration() {
    let look = r#"
[human.look_at]
robot = "pepper"
frame = "tablet"
delay = 1.5
duration = 2.0
"#;
    // 6 s: show at 1.008 s (the write of step 84), look over [2.508, 4.508), then back.
    let (trace, s) = gaze_run(look, 500);
    // The gaze axis the states use: HeadLink +x is where the model faces. The seated model
    // faces −x (yaw π) with its head upright, so at rest HeadLink +x is world −x.
    let human = seated_human([0.9, 0.5]);
    let head = placement(&human.model, &human.q, "HeadLink");
    assert!((head.rotation.column(0) - Vector3::new(-1.0, 0.0, 0.0)).norm() < 1e-12);
    let w = person(&s).gaze_windows();
    assert_eq!(w.len(), 1, "{w:?}");
    assert!((w[0].0 - (1.008 + 1.5)).abs() < 1e-9, "{w:?}");
    assert!((w[0].1 - w[0].0 - 2.0).abs() < 1e-9);
    let initial = trace[0].1;
    eprintln!("straight-ahead gaze is {initial:.1}° off the tablet");
    assert!(initial > 20.0, "{initial}");
    let at = |t: f64| trace.iter().find(|p| p.0 >= t - 1e-9).unwrap().1;
    // Before the window the head does not move (the hold keeps it to < 0.1°).
    for p in trace.iter().filter(|p| p.0 < w[0].0) {
        assert!((p.1 - initial).abs() < 0.1, "t = {}: {}", p.0, p.1);
    }
    // Target time constant 0.3 s and the neck's spring (≈ 0.1 s): after 1.2 s in the
    // window the residual is e^(−4) of 30° ≈ 0.5° plus the lag; 3° is "looking at it".
    for p in trace.iter().filter(|p| p.0 >= w[0].0 + 1.2 && p.0 < w[0].1) {
        assert!(p.1 < 3.0, "t = {}: {}° off the tablet", p.0, p.1);
    }
    let best = trace.iter().map(|p| p.1).fold(f64::INFINITY, f64::min);
    eprintln!(
        "best gaze error {best:.2}°, at window end {:.2}°",
        at(w[0].1)
    );
    // Back to straight ahead 1.5 s after the window (e^(−5) of the swing ≈ 0.2°).
    let end = trace.last().unwrap();
    assert!((end.1 - initial).abs() < 1.0, "{} vs {initial}", end.1);
}

#[test]
fn without_look_at_the_person_never_looks_and_after_start_needs_no_display() {
    let (trace, s) = gaze_run("", 250);
    assert!(person(&s).gaze_windows().is_empty());
    let initial = trace[0].1;
    assert!(trace.iter().all(|p| (p.1 - initial).abs() < 0.1));

    // after = "start": the window opens `delay` s after t = 0, display or not.
    let look = r#"
[human.look_at]
robot = "pepper"
frame = "tablet"
delay = 0.5
duration = 1.5
after = "start"
"#;
    let mut ctl = controller(vec![pepper(), seated_human([0.9, 0.5])], 0.012);
    let mut s = sim(&ctl, &format!("{SCENE}{look}"), 1);
    s.start(&mut ctl).unwrap();
    assert_eq!(person(&s).gaze_windows(), &[(0.5, 2.0)]);
    for _ in 0..150 {
        cycle(&mut s, &mut ctl);
    }
    // t = 1.8 s: 1.3 s into the window.
    assert!(gaze_error_deg(&s, &ctl) < 3.0);
}

fn offers_cfg() -> String {
    format!(
        r#"{SCENE}
[[human.hand_offer]]
when_said = "HAND"
robot = "pepper"
frame = "r_gripper"
hand = "left"
delay = 1.0
duration = 2.0
[[human.hand_offer]]
when_said = "bottle"
robot = "pepper"
frame = "l_gripper"
hand = "right"
"#
    )
}

#[test]
fn the_hand_offer_follows_the_matching_speech_and_reaches_the_robot_hand() {
    // The person's left shoulder 0.25 m lower... placed so that Pepper's raised right
    // gripper is within the arm's 0.6 m reach: pelvis 0.75 m ahead, 0.1 m to the right.
    let mut ctl = controller(vec![pepper(), seated_human([0.75, -0.1])], 0.012);
    let mut s = sim(&ctl, &offers_cfg(), 1);
    s.start(&mut ctl).unwrap();
    let q0 = s.plant_q("human").unwrap().clone();
    let human = ctl.robots[1].model.clone();
    let target = placement(
        &ctl.robots[0].model,
        s.plant_q("pepper").unwrap(),
        "r_gripper",
    )
    .translation;
    let hand = |s: &Simulation| placement(&human, s.plant_q("human").unwrap(), "l_gripper");
    let start_distance = (hand(&s).translation - target).norm();
    eprintln!("hand starts {start_distance:.3} m from Pepper's r_gripper");
    // 7 s: the hand arrives at 1.2 + 1 + 2 + 2 = 6.2 s.
    for k in 0..584 {
        match k {
            // Speech without the word: nothing happens.
            10 => say(&mut ctl, "Hello, I am Pepper"),
            // t = 1.2 s: the trigger (case-insensitive match of "HAND").
            100 => say(&mut ctl, "Please give me your hand."),
            _ => {}
        }
        cycle(&mut s, &mut ctl);
        let st = person(&s).hand_offers();
        if ctl.time < 1.2 + 1.0 - 1e-9 {
            // Not before the delay: the arm is where it was (hold drift < 1 mrad).
            let drift = (s.plant_q("human").unwrap() - &q0).amax();
            assert!(drift < 1e-3, "t = {}: drift {drift}", ctl.time);
            assert!(st[0].started_at.is_none());
        }
    }
    let st = person(&s).hand_offers();
    // The trigger is stamped with the time of the write that takes the command (step 100:
    // 1.2 s); the motion starts at the first physics step at or after + 1 s.
    let trig = st[0].triggered_at.unwrap();
    assert!((trig - 1.2).abs() < 1e-9, "{trig}");
    let started = st[0].started_at.unwrap();
    assert!(started >= trig + 1.0 - 1e-9 && started < trig + 1.0 + 0.0011);
    assert!(st[1].triggered_at.is_none(), "'bottle' was never said");
    assert!(
        st[0].ik_residual.unwrap() < 0.005,
        "{:?}",
        st[0].ik_residual
    );
    // The IK respects every joint's limits.
    for (name, q) in &st[0].joint_targets {
        let j = &human.joints[human.joint_index(name).unwrap()];
        assert!(*q >= j.lower && *q <= j.upper, "{name} = {q}");
    }
    // 7 s > 2.2 + 2 s reach + 2 s placing (0.1 m at 0.05 m/s): the hand is within 2 cm of the target (the hold spring
    // with exact gravity compensation has no steady-state error).
    let d = (hand(&s).translation - st[0].target.unwrap()).norm();
    eprintln!(
        "hand offer: IK residual {:.4} m, final distance {d:.4} m",
        st[0].ik_residual.unwrap()
    );
    assert!(d < 0.02, "{d}");
    assert!((st[0].target.unwrap() - target).norm() < 1e-9);
}

#[test]
fn hand_offer_timing_within_the_duration() {
    // The same scene, sampled at started + duration + standoff / approach_speed (the
    // placing creep: 0.1 m at 0.05 m/s) + 0.5 s: already within 2 cm.
    let mut ctl = controller(vec![pepper(), seated_human([0.75, -0.1])], 0.012);
    let mut s = sim(&ctl, &offers_cfg(), 1);
    s.start(&mut ctl).unwrap();
    say(&mut ctl, "hand");
    let human = ctl.robots[1].model.clone();
    // 0 s trigger + 1 s delay + 2 s reach + 2 s placing + 0.5 s margin = 5.5 s = 459
    // periods.
    for _ in 0..459 {
        cycle(&mut s, &mut ctl);
    }
    let st = &person(&s).hand_offers()[0];
    let p = placement(&human, s.plant_q("human").unwrap(), "l_gripper").translation;
    let d = (p - st.target.unwrap()).norm();
    eprintln!("distance at duration + 2.5 s: {d:.4} m");
    assert!(d < 0.02, "{d}");
}

#[test]
fn sway_moves_the_joint_target_sinusoidally() {
    let cfg =
        format!("{SCENE}\n[[human.sway]]\njoint = \"Torso_1\"\namplitude = 0.03\nperiod = 7.0\n");
    let mut ctl = controller(vec![pepper(), seated_human([0.9, 0.5])], 0.012);
    let mut s = sim(&ctl, &cfg, 1);
    s.start(&mut ctl).unwrap();
    let b = ctl.robots[1].joint("Torso_1").unwrap();
    let qi = ctl.robots[1].model.joints[b].q_index;
    let q0 = s.plant_q("human").unwrap()[qi];
    let mut trace = Vec::new();
    // A little over two periods (15 s): two upward crossings, near 7 s and 14 s.
    for _ in 0..1250 {
        cycle(&mut s, &mut ctl);
        trace.push((ctl.time, s.plant_q("human").unwrap()[qi] - q0));
    }
    let max = trace.iter().map(|p| p.1).fold(f64::MIN, f64::max);
    let min = trace.iter().map(|p| p.1).fold(f64::MAX, f64::min);
    // Upward zero crossings: one per period.
    let ups: Vec<f64> = trace
        .windows(2)
        .filter(|w| w[0].1 < 0.0 && w[1].1 >= 0.0)
        .map(|w| w[1].0)
        .collect();
    eprintln!("sway: max {max:.4}, min {min:.4} rad, upward crossings {ups:?}");
    // The trunk follows its 0.14 Hz target through a spring–damper whose natural frequency
    // is several times higher: the amplitude within 10 %, and the plant lags the target a
    // little, so an upward crossing is a period after the previous one (±0.2 s).
    assert!((max - 0.03).abs() < 0.003 && (min + 0.03).abs() < 0.003);
    assert_eq!(ups.len(), 2, "{ups:?}");
    for w in ups.windows(2) {
        assert!((w[1] - w[0] - 7.0).abs() < 0.2, "{ups:?}");
    }
    // The first upward crossing comes after t = 7 s (the sine starts rising at 0: the first
    // crossing at 0 is not counted since the trace starts at 0).
    assert!(ups[0] > 6.8 && ups[0] < 7.4, "{ups:?}");
}

/// A fixed camera and a two-frame "human" 2 m in front of its optical axis (see sim.rs).
fn tracker_scene() -> Controller {
    let cam = r#"<robot name="cam"><link name="base"><inertial><mass value="1"/>
<inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>
<link name="camera"/><joint name="c" type="fixed"><parent link="base"/><child link="camera"/>
<origin xyz="0 0 1"/></joint></robot>"#;
    let human = r#"<robot name="h"><link name="pelvis"><inertial><mass value="10"/>
<inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial></link>
<link name="head"/><joint name="n" type="fixed"><parent link="pelvis"/><child link="head"/>
<origin xyz="0.5 0 0"/></joint></robot>"#;
    let c = Robot::from_model(
        "cam",
        Arc::new(Model::from_urdf_str(cam, RootJoint::Fixed, "cam").unwrap()),
    );
    let mut hm = Model::from_urdf_str(human, RootJoint::Fixed, "h").unwrap();
    hm.placements[0] = Transform::from_translation(Vector3::new(0.0, 0.0, 3.0));
    let h = Robot::from_model("human", Arc::new(hm));
    controller(vec![c, h], 0.012)
}

#[test]
fn occlusion_windows_lose_every_capture_inside_and_none_outside() {
    let mut ctl = tracker_scene();
    let cfg = r#"
[robots.cam]
drive = "passive"
[robots.human]
drive = "passive"
[tracker]
robot = "cam"
camera_frame = "camera"
human = "human"
pelvis_frame = "pelvis"
head_frame = "head"
dropout_probability = 0.0
[[tracker.occlusions]]
start = 1.0
duration = 0.5
[[tracker.occlusions]]
start = 2.0
duration = 0.25
"#;
    let mut s = sim(&ctl, cfg, 3);
    s.start(&mut ctl).unwrap();
    let mut visible_in_window = false;
    for _ in 0..250 {
        cycle(&mut s, &mut ctl);
        // The visibility flag follows the published captures (latency 0.1 s).
        let t = ctl.time;
        if (1.1 + 0.02..1.5).contains(&t)
            && ctl.datastore.get::<bool>("tracker.visible") == Ok(&true)
        {
            visible_in_window = true;
        }
    }
    assert!(!visible_in_window);
    let log = s.tracker_log();
    let inside = |t: f64| (1.0..1.5).contains(&t) || (2.0..2.25).contains(&t);
    let mut lost = 0;
    for l in log {
        if inside(l.captured_at) {
            assert_eq!(l.detection.err(), Some(LossReason::Occluded), "{l:?}");
            lost += 1;
        } else {
            assert!(l.detection.is_ok(), "{l:?}");
        }
    }
    // 15 Hz over 0.75 s of windows: 11 or 12 captures (0.5 s: 7 or 8; 0.25 s: 3 or 4).
    assert!((10..=12).contains(&lost), "{lost}");
    let e = sim_err(
        &ctl,
        "[tracker]\nrobot = \"cam\"\ncamera_frame = \"camera\"\nhuman = \"human\"\n\
         [[tracker.occlusions]]\nstart = 1.0\n",
    );
    assert!(e.contains("duration"), "{e}");
}

/// A ball on a prismatic x slider: mass, radius and bumper-free; `root` places the rail.
struct Ball {
    name: &'static str,
    radius: f64,
    mass: f64,
}

fn ball_urdf(mass: f64) -> String {
    format!(
        r#"<robot name="ball"><link name="rail"/>
<link name="ball"><inertial><mass value="{mass}"/>
<inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>
<joint name="slide" type="prismatic"><parent link="rail"/><child link="ball"/>
<axis xyz="1 0 0"/><limit lower="-2" upper="2" effort="50" velocity="1"/></joint></robot>"#
    )
}

impl RobotModule for Ball {
    fn name(&self) -> &str {
        self.name
    }
    fn urdf(&self) -> &str {
        // Leaked once per test module instance: the trait hands out a borrowed string.
        Box::leak(ball_urdf(self.mass).into_boxed_str())
    }
    fn default_root(&self) -> RootJoint {
        RootJoint::Fixed
    }
    fn control_period(&self) -> f64 {
        0.012
    }
    fn reference_joint_order(&self) -> Vec<String> {
        vec!["slide".into()]
    }
    fn stance(&self) -> Vec<(String, f64)> {
        vec![]
    }
    fn surfaces(&self) -> Vec<Surface> {
        vec![]
    }
    fn collision_shapes(&self) -> Vec<CollisionShape> {
        vec![CollisionShape {
            name: "ball".into(),
            link: "ball".into(),
            placement: Transform::identity(),
            geometry: ShapeGeometry::Sphere {
                radius: self.radius,
            },
        }]
    }
    fn self_collision_pairs(&self) -> Vec<SelfCollisionPair> {
        vec![]
    }
    fn devices(&self) -> Vec<DeviceDecl> {
        vec![
            DeviceDecl::new("Speaker", "ball", DeviceKind::Speaker),
            DeviceDecl::new("Touch", "ball", DeviceKind::TouchSensor),
        ]
    }
}

fn ball(name: &'static str, x: f64, radius: f64, mass: f64) -> Robot {
    let mut r = Robot::from_module(name, Arc::new(Ball { name, radius, mass }), None).unwrap();
    r.q[0] = x;
    let q = r.q.clone();
    r.set_configuration(&q);
    r
}

#[test]
fn human_contact_force_is_stiffness_times_depth_summed_over_robots() {
    // The "human" is a ball of radius 0.1 at x = 0; two kinematic probes of radius 0.05
    // press into it from both sides, 10 mm deep each (centres at ∓0.14), and the left
    // probe also touches a wall 5 mm deep. The two pushes balance, so everything stays at
    // rest and each normal force is exactly k δ at every step (no damping, no friction).
    let human = ball("human", 0.0, 0.1, 5.0);
    let left = ball("left", -0.14, 0.05, 1.0);
    let right = ball("right", 0.14, 0.05, 1.0);
    let mut ctl = controller(vec![human, left, right], 0.012);
    let cfg = r#"
contact_stiffness = 3000.0
[robots.left]
drive = "kinematic"
[robots.right]
drive = "kinematic"
[human]
robot = "human"
stiffness = 1000.0
[[obstacles]]
name = "wall"
shape = "box"
half_extents = [0.1, 0.5, 0.5]
position = [-0.285, 0.0, 0.0]
"#;
    let mut s = sim(&ctl, cfg, 0);
    s.start(&mut ctl).unwrap();
    // Before any step: nothing measured yet.
    assert_eq!(ctl.datastore.get::<f64>(HUMAN_CONTACT_FORCE), Ok(&0.0));
    cycle(&mut s, &mut ctl);
    let f = *ctl.datastore.get::<f64>(HUMAN_CONTACT_FORCE).unwrap();
    // 3000 N/m × (0.010 + 0.010) m = 60 N: opposite forces are summed, not cancelled.
    eprintln!("human contact force {f:.6} N");
    assert!((f - 60.0).abs() < 1e-6, "{f}");
    let contacts: Vec<SimContact> = ctl
        .datastore
        .get::<Vec<SimContact>>(SIM_CONTACTS)
        .unwrap()
        .clone();
    for c in &contacts {
        eprintln!("{} – {}: {:.4} N", c.first, c.second, c.force);
    }
    assert_eq!(contacts.len(), 3, "{contacts:?}");
    let force = |a: &str, b: &str| contacts.iter().find(|c| c.between(a, b)).unwrap().force;
    assert!((force("human", "left") - 30.0).abs() < 1e-6);
    assert!((force("human", "right") - 30.0).abs() < 1e-6);
    // The left probe's sphere reaches x = −0.19, the wall's face is at −0.185: 5 mm, 15 N.
    assert!((force("left", "wall") - 15.0).abs() < 1e-6);
    assert_eq!(
        contacts
            .iter()
            .filter(|c| c.first.name().starts_with("wa") || c.second.name().starts_with("wa"))
            .count(),
        1
    );
    let wall = contacts.iter().find(|c| c.between("left", "wall")).unwrap();
    assert!(
        matches!(&wall.first, ContactParty::Robot { robot, body } if robot == "left" && body == "ball")
            || matches!(&wall.second, ContactParty::Robot { robot, body } if robot == "left" && body == "ball")
    );
    // Later periods: an unbalanced press (the right probe 4 mm deep) moves the human;
    // the period's largest total is at most the sum of the pairs' largest values (their
    // maxima may fall on other steps) and at least the largest single pair.
    ctl.robots[2].q[0] = 0.146;
    for _ in 0..50 {
        cycle(&mut s, &mut ctl);
        let f = *ctl.datastore.get::<f64>(HUMAN_CONTACT_FORCE).unwrap();
        let cs = ctl.datastore.get::<Vec<SimContact>>(SIM_CONTACTS).unwrap();
        let pairs: Vec<f64> = cs
            .iter()
            .filter(|c| c.first.is("human") || c.second.is("human"))
            .map(|c| c.force)
            .collect();
        let sum: f64 = pairs.iter().sum();
        let max = pairs.iter().copied().fold(0.0, f64::max);
        assert!(
            f <= sum + 1e-9 && f >= max - 1e-9 && f > 0.0,
            "{f} vs {pairs:?}"
        );
    }
    // Moving the probes away: no contact, zero force.
    ctl.robots[1].q[0] = -0.5;
    ctl.robots[2].q[0] = 0.5;
    cycle(&mut s, &mut ctl);
    cycle(&mut s, &mut ctl);
    assert_eq!(ctl.datastore.get::<f64>(HUMAN_CONTACT_FORCE), Ok(&0.0));
    assert!(ctl
        .datastore
        .get::<Vec<SimContact>>(SIM_CONTACTS)
        .unwrap()
        .is_empty());
}

/// A mobile base (planar root) with a box body and three bumpers, like Pepper's.
struct Rover;

const ROVER_URDF: &str = r#"<robot name="rover"><link name="base_link"><inertial>
<mass value="20"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>
<link name="mast"><inertial><origin xyz="0 0 0.2"/><mass value="1"/>
<inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>
<joint name="mast_yaw" type="revolute"><parent link="base_link"/><child link="mast"/>
<origin xyz="0 0 0.2"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="10" velocity="2"/></joint>
</robot>"#;

impl RobotModule for Rover {
    fn name(&self) -> &str {
        "rover"
    }
    fn urdf(&self) -> &str {
        ROVER_URDF
    }
    fn default_root(&self) -> RootJoint {
        RootJoint::Planar
    }
    fn control_period(&self) -> f64 {
        0.012
    }
    fn reference_joint_order(&self) -> Vec<String> {
        vec!["mast_yaw".into()]
    }
    fn stance(&self) -> Vec<(String, f64)> {
        vec![]
    }
    fn surfaces(&self) -> Vec<Surface> {
        vec![]
    }
    fn collision_shapes(&self) -> Vec<CollisionShape> {
        // Front face at x = 0.2, back face at x = −0.2, 0.2 m high.
        vec![CollisionShape::cuboid(
            "base_link",
            [0.0, 0.0, 0.1],
            [0.2, 0.2, 0.1],
        )]
    }
    fn self_collision_pairs(&self) -> Vec<SelfCollisionPair> {
        vec![]
    }
    fn devices(&self) -> Vec<DeviceDecl> {
        ["FrontLeftBumper", "FrontRightBumper", "BackBumper"]
            .into_iter()
            .map(|n| DeviceDecl::new(n, "base_link", DeviceKind::TouchSensor))
            .collect()
    }
}

/// Drives the rover forward at 0.1 m/s towards a post on its left front for `steps`
/// periods, then backward; returns the simulation, the controller and the press time.
fn bumper_run(extra: &str, forward: usize) -> (Simulation, Controller, Option<f64>) {
    let r = Robot::from_module("rover", Arc::new(Rover), None).unwrap();
    let mut ctl = controller(vec![r], 0.012);
    // A post of radius 0.05 at (0.5, 0.1): it meets the front face at y = 0.1 (left side)
    // once the base has moved 0.25 m, after ≈ 2.7 s at 0.1 m/s.
    let cfg = format!(
        r#"
{extra}
[[obstacles]]
name = "post"
shape = "cylinder"
radius = 0.05
half_length = 0.5
position = [0.5, 0.1, 0.5]
"#
    );
    let mut s = sim(&ctl, &cfg, 0);
    s.start(&mut ctl).unwrap();
    let mut pressed_at = None;
    for _ in 0..forward {
        ctl.robots[0].v[0] = 0.1;
        cycle(&mut s, &mut ctl);
        if pressed_at.is_none()
            && ctl.datastore.get::<bool>("rover.touch.FrontLeftBumper") == Ok(&true)
        {
            pressed_at = Some(ctl.time);
        }
    }
    (s, ctl, pressed_at)
}

#[test]
fn a_bumper_fires_on_its_side_and_stops_the_base() {
    // 4 s forward: the contact comes at ≈ 2.7 s.
    let (mut s, mut ctl, pressed) = bumper_run("", 333);
    let pressed = pressed.expect("the front-left bumper fired");
    eprintln!("front-left bumper pressed at {pressed:.3} s");
    assert!((2.4..3.0).contains(&pressed), "{pressed}");
    let touch = |ctl: &Controller, n: &str| {
        *ctl.datastore
            .get::<bool>(&format!("rover.touch.{n}"))
            .unwrap()
    };
    assert!(touch(&ctl, "FrontLeftBumper"));
    assert!(!touch(&ctl, "FrontRightBumper") && !touch(&ctl, "BackBumper"));
    // Stopped: the base velocity is zero and the front face is within 3 mm of the post
    // (brake distance 1.7 mm at 3 m/s² from 0.1 m/s, plus the 0.17 mm that makes 0.5 N).
    let v = s.plant_v("rover").unwrap();
    assert!(v[0].abs() < 1e-9, "{}", v[0]);
    let x = s.plant_q("rover").unwrap()[0];
    let depth = x + 0.2 - 0.45;
    eprintln!(
        "stopped at x = {x:.4} m: {:.2} mm into the post",
        depth * 1e3
    );
    assert!(depth > 0.0 && depth < 0.003, "{depth}");
    // Backing away is allowed, and the bumper releases.
    for _ in 0..50 {
        ctl.robots[0].v[0] = -0.1;
        cycle(&mut s, &mut ctl);
    }
    assert!(s.plant_q("rover").unwrap()[0] < x - 0.01);
    assert!(!touch(&ctl, "FrontLeftBumper"));
    assert!(s
        .events()
        .iter()
        .any(|e| e.device == "FrontLeftBumper" && e.action == DeviceAction::Touch(false)));

    // With the stop off, the prescribed base drives on into the post.
    let (s, _, pressed) = bumper_run("[robots.rover]\nbase = { bumper_stop = false }\n", 333);
    assert!(pressed.is_some());
    let depth = s.plant_q("rover").unwrap()[0] + 0.2 - 0.45;
    assert!(depth > 0.05, "{depth}");
}

#[test]
fn behaviour_keys_are_checked_with_named_errors() {
    let ctl = controller(vec![pepper(), seated_human([0.9, 0.5])], 0.012);
    let e = sim_err(
        &ctl,
        &format!("{SCENE}[human.look_at]\nrobot = \"pepper\"\nframe = \"tablett\"\n"),
    );
    assert!(
        e.contains("`look_at.frame`") && e.contains("no frame 'tablett'"),
        "{e}"
    );
    // The key's path within [simulation], for locating it in the manifest.
    let table: toml::Table = toml::from_str(&format!(
        "{SCENE}[[human.sway]]\njoint = \"Tail\"\namplitude = 0.1\n"
    ))
    .unwrap();
    let err = Simulation::from_config(&table, &ctl, 0).unwrap_err();
    assert_eq!(manifest_key(&err), "human.sway[0].joint");
    let table: toml::Table = toml::from_str("physics_dt = -1.0").unwrap();
    let err = Simulation::from_config(&table, &ctl, 0).unwrap_err();
    assert_eq!(manifest_key(&err), "physics_dt");
    let e = sim_err(
        &ctl,
        &format!(
            "{SCENE}[human.look_at]\nrobot = \"pepper\"\nframe = \"tablet\"\nafter = \"speech\"\n"
        ),
    );
    assert!(e.contains("after") && e.contains("speech"), "{e}");
    let e = sim_err(
        &ctl,
        &format!("{SCENE}[[human.sway]]\njoint = \"Tail\"\namplitude = 0.1\n"),
    );
    assert!(e.contains("sway[0]") && e.contains("'Tail'"), "{e}");
    let e = sim_err(
        &ctl,
        &format!(
            "{SCENE}[human.hand_offer]\nwhen_said = \"x\"\nrobot = \"pepper\"\nframe = \"r_gripper\"\nhand = \"middle\"\n"
        ),
    );
    assert!(
        e.contains("`hand_offer.hand`") && e.contains("unknown value `middle`"),
        "{e}"
    );
    let e = sim_err(
        &ctl,
        &format!("{SCENE}[human.look_at]\nrobot = \"pepper\"\nframe = \"tablet\"\ndelay = -1\n"),
    );
    assert!(e.contains("delay"), "{e}");
}

#[test]
fn a_typo_in_an_agents_table_is_refused_with_its_path_and_the_closest_key() {
    let ctl = controller(vec![pepper(), seated_human([0.9, 0.5])], 0.012);
    let read = |text: &str| {
        let table: toml::Table = toml::from_str(text).unwrap();
        Simulation::from_config(&table, &ctl, 0).unwrap_err()
    };
    for (text, path, hint) in [
        (
            "[[agents]]\ntype = \"seated_person\"\nrobot = \"human\"\nstifness = 50\n",
            "agents[0].stifness",
            "stiffness",
        ),
        (
            "[[agents]]\ntype = \"seated_person\"\nrobot = \"human\"\n\
             [[agents.hand_offer]]\nwhen_said = \"x\"\nrobot = \"pepper\"\n\
             frame = \"r_gripper\"\npress_forse = 2\n",
            "agents[0].hand_offer[0].press_forse",
            "press_force",
        ),
        (
            "[human]\nrobot = \"human\"\n[[human.sway]]\njoint = \"Head_0\"\namplitude = 0.1\n\
             perod = 3\n",
            "human.sway[0].perod",
            "period",
        ),
    ] {
        let e = read(text);
        assert_eq!(manifest_key(&e), path, "{text}: {e}");
        assert!(
            e.message.contains(&format!("did you mean `{hint}`?")),
            "{text}: {e}"
        );
    }
}

/// The human model with only its hand boxes as collision shapes (as the human module
/// declares them), on a fixed pelvis at the origin, facing +x.
struct Hands;

impl RobotModule for Hands {
    fn name(&self) -> &str {
        "hands"
    }
    fn urdf(&self) -> &str {
        include_str!("../../../robots/human/urdf/human.urdf")
    }
    fn default_root(&self) -> RootJoint {
        RootJoint::Fixed
    }
    fn control_period(&self) -> f64 {
        0.012
    }
    fn reference_joint_order(&self) -> Vec<String> {
        vec![]
    }
    fn stance(&self) -> Vec<(String, f64)> {
        vec![]
    }
    fn surfaces(&self) -> Vec<Surface> {
        vec![]
    }
    fn collision_shapes(&self) -> Vec<CollisionShape> {
        [("LHandLink", 1.0), ("RHandLink", -1.0)]
            .into_iter()
            .map(|(l, y)| CollisionShape::cuboid(l, [0.015, y * 0.08, -0.01], [0.04, 0.08, 0.02]))
            .collect()
    }
    fn self_collision_pairs(&self) -> Vec<SelfCollisionPair> {
        vec![]
    }
    fn devices(&self) -> Vec<DeviceDecl> {
        vec![]
    }
}

/// Offers the left hand to a kinematic ball (radius 4 cm) 0.38 m from the left shoulder;
/// returns the contact force between hand and ball every period.
fn press_run(extra: &str) -> (Vec<(f64, f64)>, Simulation, Controller, f64) {
    let mut human = Robot::from_module("human", Arc::new(Hands), None).unwrap();
    for (j, q) in [
        ("LArm_0", -1.4),
        ("RArm_0", 1.4),
        ("LForearm_0", -0.1),
        ("RForearm_0", 0.1),
    ] {
        set_joint(&mut human, j, q);
    }
    let q = human.q.clone();
    human.set_configuration(&q);
    let mut target = ball("target", 0.0, 0.04, 1.0);
    Arc::make_mut(&mut target.model).placements[0] =
        Transform::from_translation(Vector3::new(0.3, 0.2, 0.2));
    let q = target.q.clone();
    target.set_configuration(&q);
    let mut ctl = controller(vec![human, target], 0.012);
    let cfg = format!(
        r#"
[robots.target]
drive = "kinematic"
[human]
robot = "human"
[[human.hand_offer]]
when_said = "hand"
robot = "target"
frame = "ball"
hand = "left"
delay = 0.0
duration = 2.0
{extra}
"#
    );
    let mut s = sim(&ctl, &cfg, 0);
    s.start(&mut ctl).unwrap();
    ctl.datastore.insert(
        DEVICE_COMMANDS,
        vec![DeviceCommand {
            robot: "target".into(),
            device: "Speaker".into(),
            action: DeviceAction::Say("Your hand, please".into()),
        }],
    );
    let mut trace = Vec::new();
    let q0 = s.plant_q("human").unwrap().clone();
    let mut excursion: f64 = 0.0;
    for _ in 0..500 {
        cycle(&mut s, &mut ctl);
        excursion = excursion.max((s.plant_q("human").unwrap() - &q0).amax());
        let f = ctl
            .datastore
            .get::<Vec<SimContact>>(SIM_CONTACTS)
            .unwrap()
            .iter()
            .filter(|c| c.between("human", "target"))
            .map(|c| c.force)
            .sum::<f64>();
        trace.push((ctl.time, f));
    }
    (trace, s, ctl, excursion)
}

#[test]
fn an_offered_hand_rests_on_the_robot_with_the_press_force() {
    // The IK target (the ball's centre) is inside the ball: held all the way there, the
    // hand would press with the series stiffness of the arm's springs and the contact.
    let (trace, s, ctl, _) = press_run("");
    // The robot feels the hand: its touch sensor on the ball reads pressed.
    assert_eq!(ctl.datastore.get::<bool>("target.touch.Touch"), Ok(&true));
    let peak = trace.iter().map(|p| p.1).fold(0.0, f64::max);
    let late: Vec<f64> = trace.iter().filter(|p| p.0 > 4.5).map(|p| p.1).collect();
    let mean = late.iter().sum::<f64>() / late.len() as f64;
    let spread = late.iter().map(|f| (f - mean).abs()).fold(0.0, f64::max);
    let st = &person(&s).hand_offers()[0];
    eprintln!(
        "press: peak {peak:.2} N, mean after 4.5 s {mean:.2} N (±{spread:.2}), reach {:.3}",
        st.reach
    );
    // Placing at 5 cm/s keeps the impact below the 10 N the scenarios allow on the person;
    // then the pressure settles on press_force (3 N, six times the 0.5 N touch threshold).
    assert!(peak < 10.0, "{peak}");
    assert!(
        (mean - 3.0).abs() < 0.3 && spread < 0.5,
        "{mean} ± {spread}"
    );
    assert!(st.reach < 1.0);
    // Without the regulation (press_force huge) the same hand presses several times harder.
    let (trace_free, s_free, _, _) = press_run("press_force = 1e9");
    let free = trace_free
        .iter()
        .filter(|p| p.0 > 4.5)
        .map(|p| p.1)
        .sum::<f64>()
        / late.len() as f64;
    eprintln!("unregulated: mean after 4.5 s {free:.2} N");
    assert!(free > 10.0, "{free}");
    assert_eq!(person(&s_free).hand_offers()[0].reach, 1.0);
}

#[test]
fn an_offered_hand_returns_after_its_hold_time() {
    // hold = 0.5 s: placed at 0 + 2 s reach + (the placing phase starts at 2 s), back to
    // rest over the 2 s duration from 2.5 s, so at 5 s the arm is home again.
    let (_, s, _, excursion) = press_run("hold = 0.5");
    let st = &person(&s).hand_offers()[0];
    assert!(st.started_at.is_some());
    // It did go out: the arm swung up by most of a radian on the way.
    assert!(excursion > 0.5, "{excursion}");
    let human = Robot::from_module("human", Arc::new(Hands), None).unwrap();
    let q = s.plant_q("human").unwrap();
    for (name, rest) in [("LArm_0", -1.4), ("LForearm_0", -0.1), ("LArm_1", 0.0)] {
        let b = human.joint(name).unwrap();
        let x = q[human.model.joints[b].q_index];
        // The hold spring's settling after 1 s at rest: within 10 mrad.
        assert!((x - rest).abs() < 0.01, "{name}: {x} vs {rest}");
    }
}

#[test]
fn retrigger_opens_a_new_gaze_window_per_display_after_the_last() {
    let look = |retrigger: bool| {
        format!(
            "{SCENE}[human.look_at]\nrobot = \"pepper\"\nframe = \"tablet\"\ndelay = 0.2\n\
             duration = 0.5\nretrigger = {retrigger}\n"
        )
    };
    for retrigger in [false, true] {
        let mut ctl = controller(vec![pepper(), seated_human([0.9, 0.5])], 0.012);
        let mut s = sim(&ctl, &look(retrigger), 1);
        s.start(&mut ctl).unwrap();
        // Shown at steps 10 (0.12 s), 30 (0.36 s: within the first window, ignored) and
        // 100 (1.2 s: after the first window ended at 0.82 s).
        for k in 0..150 {
            if k == 10 || k == 30 || k == 100 {
                show(&mut ctl, "x.png");
            }
            cycle(&mut s, &mut ctl);
        }
        let w = person(&s).gaze_windows();
        let starts: Vec<f64> = w.iter().map(|w| (w.0 * 1000.0).round() / 1000.0).collect();
        if retrigger {
            assert_eq!(starts, vec![0.32, 1.4], "{w:?}");
        } else {
            assert_eq!(starts, vec![0.32], "{w:?}");
        }
    }
}
