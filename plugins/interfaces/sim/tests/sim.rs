//! The built-in simulator (`sim::Simulation`): held postures, the servo through the whole
//! rigid-body step, backlash, energy, touch torques, contacts and sensors, the body
//! tracker, the mobile base, devices and determinism.

// Links the `seated_person` agent type of the `[human]` tables.
use nalgebra::{DMatrix, DVector, Vector3};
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
use tact_person as _;
use tact_sim::actuator::MotorParams;
use tact_sim::tracker::LossReason;
use tact_sim::{
    DeviceAction, DeviceCommand, Simulation, TrackedFrame, DEVICE_COMMANDS, TRACKER_PELVIS,
    TRACKER_VISIBLE,
};

const PEPPER: &str = "../../robots/pepper/urdf/pepper.urdf";
const HUMAN: &str = "../../robots/human/urdf/human.urdf";

/// One link hanging from a revolute joint about y: mass `m` at distance `l` below it.
fn pendulum(m: f64, l: f64, iyy: f64) -> String {
    format!(
        r#"<robot name="pendulum"><link name="base"/>
<link name="arm"><inertial><origin xyz="0 0 {z}"/><mass value="{m}"/>
<inertia ixx="{iyy}" ixy="0" ixz="0" iyy="{iyy}" iyz="0" izz="{iyy}"/></inertial></link>
<joint name="j0" type="revolute"><parent link="base"/><child link="arm"/>
<axis xyz="0 1 0"/><limit lower="-10" upper="10" effort="2" velocity="6"/></joint>
<link name="tip"/><joint name="tip_fixed" type="fixed"><parent link="arm"/><child link="tip"/>
<origin xyz="0 0 {z}"/></joint></robot>"#,
        z = -l
    )
}

/// Two links in a plane: shoulder and elbow about y, 0.3 m each.
fn two_link() -> String {
    r#"<robot name="arm2"><link name="base"/>
<link name="l0"><inertial><origin xyz="0 0 -0.15"/><mass value="1.0"/>
<inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>
<link name="l1"><inertial><origin xyz="0 0 -0.15"/><mass value="0.5"/>
<inertia ixx="0.005" ixy="0" ixz="0" iyy="0.005" iyz="0" izz="0.005"/></inertial></link>
<joint name="shoulder" type="revolute"><parent link="base"/><child link="l0"/>
<axis xyz="0 1 0"/><limit lower="-3" upper="3" effort="5" velocity="6"/></joint>
<joint name="elbow" type="revolute"><parent link="l0"/><child link="l1"/>
<origin xyz="0 0 -0.3"/><axis xyz="0 1 0"/><limit lower="-3" upper="3" effort="5" velocity="6"/></joint>
</robot>"#
        .to_string()
}

fn model(urdf: &str, root: RootJoint, gravity: bool) -> Arc<Model> {
    let mut m = Model::from_urdf_str(urdf, root, "test").unwrap();
    if !gravity {
        m.gravity = Vector3::zeros();
    }
    Arc::new(m)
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

/// One control period: commands out and the plant advanced, then the readings in.
fn cycle(s: &mut Simulation, ctl: &mut Controller) {
    s.write(ctl).unwrap();
    ctl.time += ctl.dt;
    s.read(ctl).unwrap();
}

fn pepper_robot() -> Robot {
    let m = Arc::new(Model::from_urdf_file(PEPPER, RootJoint::Planar).unwrap());
    let mut r = Robot::from_model("pepper", m);
    // The module supplies Pepper's motor table and base limits; the rest of the robot
    // (shapes, devices, stance) stays the bare model's.
    r.module = Some(Arc::new(tact_pepper::Pepper::new()));
    // Arms hanging, as in the module's stance (the bare model starts at zero: arms forward).
    for (j, q) in [
        ("LShoulderPitch", 1.56),
        ("RShoulderPitch", 1.56),
        ("LElbowRoll", -0.3),
        ("RElbowRoll", 0.3),
        ("HeadPitch", -0.2),
    ] {
        let b = r.joint(j).unwrap();
        let qi = r.model.joints[b].q_index;
        r.q[qi] = q;
    }
    let q = r.q.clone();
    r.set_configuration(&q);
    r
}

#[test]
fn pepper_holds_its_posture_with_every_effect_on() {
    // The whole plant at Pepper's parameters (5 motor types, backlash, friction, motor
    // dynamics), gravity on, the targets held for 4 s.
    let mut ctl = controller(vec![pepper_robot()], 0.012);
    let mut s = sim(&ctl, "", 1);
    s.start(&mut ctl).unwrap();
    let target = ctl.robots[0].q.clone();
    let mut late_speed: f64 = 0.0;
    for k in 0..334 {
        cycle(&mut s, &mut ctl);
        if k > 250 {
            late_speed = late_speed.max(ctl.robots[0].v_measured.amax());
        }
    }
    let r = &ctl.robots[0];
    let err = (&r.q_measured - &target).amax();
    eprintln!("held posture: max |q − q_d| = {err:.4} rad, late max |v| = {late_speed:.2e}");
    // The servos are soft (full voltage at 0.1–0.25 rad of error) and the gears have
    // ≈ 1–2° of play: the arms and torso sag by a few hundredths of a radian, not more.
    assert!(err < 0.08, "posture error {err} rad");
    // Stable: after 3 s the plant is at rest (friction holds it exactly or nearly).
    assert!(late_speed < 0.02, "still moving at {late_speed} rad/s");
}

#[test]
fn ideal_servo_step_through_the_rigid_body_step_is_second_order() {
    // Gravity off, every effect off: (I + J_r) q̈ + G K_d q̇ + G K_p q = G K_p q_cmd.
    let (m, l, iyy) = (0.5, 0.2, 1e-3);
    let robot = Robot::from_model("p", model(&pendulum(m, l, iyy), RootJoint::Fixed, false));
    let mut ctl = controller(vec![robot], 0.012);
    let cfg =
        "physics_dt = 0.0002\neffects = { motor = false, backlash = false, friction = false }";
    let mut s = sim(&ctl, cfg, 0);
    s.start(&mut ctl).unwrap();
    let p = MotorParams::default_for_effort(2.0);
    let inertia = iyy + m * l * l + p.reflected_inertia();
    let (k, d) = (p.servo_stiffness(), p.servo_damping());
    let wn = (k / inertia).sqrt();
    let zeta = d / (2.0 * (k * inertia).sqrt());
    assert!(zeta < 1.0);
    let wd = wn * (1.0 - zeta * zeta).sqrt();
    // 0.05 rad: well below the 0.25 rad at which the servo saturates, so the loop is linear.
    let step = 0.05;
    let exact = |t: f64| {
        step * (1.0
            - (-zeta * wn * t).exp()
                * ((wd * t).cos() + zeta / (1.0 - zeta * zeta).sqrt() * (wd * t).sin()))
    };
    ctl.robots[0].q[0] = step;
    let mut worst: f64 = 0.0;
    for n in 1..=100 {
        cycle(&mut s, &mut ctl);
        let t = n as f64 * 0.012;
        worst = worst.max((ctl.robots[0].q_measured[0] - exact(t)).abs() / step);
    }
    eprintln!("ωn = {wn:.1} rad/s, ζ = {zeta:.2}; max relative deviation {worst:.2e}");
    // Semi-implicit Euler at 0.2 ms with a servo sampled per step: O(ωn h) ≈ 1 % at most.
    assert!(worst < 0.02, "max relative deviation {worst}");
}

/// A slow up-and-down command on a gravity-free joint; (rotor, link) after each cycle.
fn triangle_run(backlash: bool) -> (Vec<(f64, f64)>, f64) {
    let robot = Robot::from_model(
        "p",
        model(&pendulum(0.5, 0.2, 1e-3), RootJoint::Fixed, false),
    );
    let mut ctl = controller(vec![robot], 0.012);
    let cfg = format!("effects = {{ motor = false, backlash = {backlash}, friction = true }}");
    let mut s = sim(&ctl, &cfg, 0);
    s.start(&mut ctl).unwrap();
    let p = s.actuator("p", "j0").unwrap().params();
    // On reversal the gear first unloads the link's Coulomb friction on one tooth, then
    // must load its breakaway friction on the other: each adds friction / k_b of travel.
    let f = &p.link_friction;
    let alpha = p.backlash + (f.coulomb + f.breakaway) / p.backlash_stiffness;
    let (speed, top) = (0.02, 0.1);
    let mut out = Vec::new();
    let n = (2.0 * top / speed / 0.012) as usize;
    for i in 0..n {
        let t = i as f64 * 0.012;
        let cmd = if t < top / speed {
            speed * t
        } else {
            top - speed * (t - top / speed)
        };
        ctl.robots[0].q[0] = cmd;
        cycle(&mut s, &mut ctl);
        let rotor = s.actuator("p", "j0").unwrap().motor_position();
        out.push((rotor, ctl.robots[0].q_measured[0]));
    }
    (out, alpha)
}

#[test]
fn backlash_shows_a_dead_zone_of_alpha_in_the_link_motion() {
    let (samples, alpha) = triangle_run(true);
    assert!(
        alpha > 0.02,
        "Pepper-like default: α = 0.02 rad plus friction deflection"
    );
    let q_peak = samples.iter().map(|s| s.1).fold(f64::MIN, f64::max);
    let peak = samples.iter().position(|s| s.1 == q_peak).unwrap();
    let restart = (peak..samples.len())
        .find(|&i| samples[i].1 < q_peak - 1e-9)
        .unwrap();
    // The link stands still (gearbox stiction) while the rotor crosses the gap.
    let travel = samples[peak].0 - samples[restart - 1].0;
    eprintln!("dead zone: rotor travel {travel:.5} rad with the link still; α + friction/k_b = {alpha:.5}");
    // Sampled every 12 ms at 0.02 rad/s (0.24 mrad per sample, ~1 % of α): ±5 %.
    assert!((travel - alpha).abs() < 0.05 * alpha, "{travel} vs {alpha}");
    // Rigid gearing: no dead zone, the rotor is the link (at the last step's start: it
    // lags by one 1 ms step, ≤ 0.02 mrad at this speed).
    let (rigid, _) = triangle_run(false);
    assert!(rigid.iter().all(|(r, q)| (r - q).abs() < 1e-4));
}

#[test]
fn passive_pendulum_conserves_energy() {
    let robot = Robot::from_model(
        "p",
        model(&pendulum(1.0, 0.5, 1e-3), RootJoint::Fixed, true),
    );
    let mut ctl = controller(vec![robot], 0.012);
    let mut s = sim(&ctl, "[robots.p]\ndrive = \"passive\"", 0);
    let m = ctl.robots[0].model.clone();
    assert!(s.set_plant_state("p", &DVector::from_element(1, 1.0), &DVector::zeros(1)));
    let mut data = Data::new(&m);
    let energy = |s: &Simulation, data: &mut Data| {
        let (q, v) = (s.plant_q("p").unwrap(), s.plant_v("p").unwrap());
        dynamics::kinetic_energy(&m, data, q, v) + dynamics::potential_energy(&m, data, q)
    };
    let e0 = energy(&s, &mut data);
    let swing = 1.0 * 9.81 * 0.5 * (1.0 - 1.0f64.cos()); // energy above the bottom (J)
    let mut worst: f64 = 0.0;
    for _ in 0..1000 {
        cycle(&mut s, &mut ctl);
        worst = worst.max((energy(&s, &mut data) - e0).abs());
    }
    eprintln!("pendulum 12 s: max |ΔE| = {worst:.2e} J of a {swing:.2} J swing");
    // Symplectic Euler: a bounded O(h ω) oscillation (ω ≈ 4.4 rad/s, h = 1 ms), no drift.
    assert!(worst < 0.005 * swing, "{worst} J");
}

#[test]
fn touch_forces_give_jacobian_transpose_torques() {
    let robot = Robot::from_model("a", model(&two_link(), RootJoint::Fixed, true));
    let mut ctl = controller(vec![robot], 0.012);
    ctl.robots[0].q = DVector::from_vec(vec![0.4, 0.7]);
    let q = ctl.robots[0].q.clone();
    ctl.robots[0].set_configuration(&q);
    let cfg = r#"
[robots.a]
drive = "kinematic"
[[touches]]
robot = "a"
frame = "l1"
point = [0.02, 0.0, -0.25]
force = [3.0, 0.0, -1.0]
start = 0.0
duration = 10.0
"#;
    let mut s = sim(&ctl, cfg, 0);
    cycle(&mut s, &mut ctl);
    let tau = s.external_torque("a").unwrap().clone();
    let r = &mut ctl.robots[0];
    r.update_kinematics();
    let frame = r.frame("l1").unwrap();
    let mut jac = DMatrix::zeros(6, 2);
    r.point_jacobian(
        frame,
        &Transform::from_translation(Vector3::new(0.02, 0.0, -0.25)),
        &mut jac,
    );
    let f = Vector3::new(3.0, 0.0, -1.0);
    let expected = jac.rows(0, 3).transpose() * f;
    eprintln!("τ = {tau:?} expected Jᵀf = {expected:?}");
    assert!((tau - expected).amax() < 1e-12);
}

#[test]
fn a_touch_deflects_the_servoed_arm_by_its_stiffness() {
    // Gravity off, ideal actuators: at rest K Δq = Jᵀ f with K = diag(G K_p).
    let robot = Robot::from_model("a", model(&two_link(), RootJoint::Fixed, false));
    let mut ctl = controller(vec![robot], 0.012);
    ctl.robots[0].q = DVector::from_vec(vec![0.4, 0.7]);
    let q0 = ctl.robots[0].q.clone();
    ctl.robots[0].set_configuration(&q0);
    let cfg = r#"
effects = { motor = false, backlash = false, friction = false }
[[touches]]
robot = "a"
frame = "l1"
point = [0.0, 0.0, -0.3]
force = [0.5, 0.0, 0.0]
start = 0.0
duration = 100.0
ramp = 0.5
"#;
    let mut s = sim(&ctl, cfg, 0);
    for _ in 0..300 {
        cycle(&mut s, &mut ctl);
    }
    let k = MotorParams::default_for_effort(5.0).servo_stiffness();
    let tau = s.external_torque("a").unwrap().clone();
    let dq = &ctl.robots[0].q_measured - &q0;
    for i in 0..2 {
        let expected = tau[i] / k;
        eprintln!("joint {i}: Δq = {:.5} rad, τ/K = {expected:.5} rad", dq[i]);
        // Linear statics; Jᵀf is evaluated at the deflected pose (the sim's own), so the
        // only approximation is the settling: 3.6 s ≫ the loop's time constant.
        assert!((dq[i] - expected).abs() < 0.02 * expected.abs() + 1e-5);
    }
}

/// A small test module: a prismatic pusher with a sphere, a touch sensor and a gripper.
struct Pusher;

const PUSHER_URDF: &str = r#"<robot name="pusher"><link name="base"/>
<link name="slider"><inertial><mass value="0.5"/>
<inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/></inertial></link>
<joint name="slide" type="prismatic"><parent link="base"/><child link="slider"/>
<axis xyz="1 0 0"/><limit lower="-1" upper="1" effort="20" velocity="1"/></joint>
<link name="finger"><inertial><mass value="0.05"/>
<inertia ixx="1e-5" ixy="0" ixz="0" iyy="1e-5" iyz="0" izz="1e-5"/></inertial></link>
<joint name="grip" type="revolute"><parent link="slider"/><child link="finger"/>
<axis xyz="0 0 1"/><limit lower="0" upper="1" effort="1" velocity="2"/></joint>
</robot>"#;

impl RobotModule for Pusher {
    fn name(&self) -> &str {
        "pusher"
    }
    fn urdf(&self) -> &str {
        PUSHER_URDF
    }
    fn default_root(&self) -> RootJoint {
        RootJoint::Fixed
    }
    fn control_period(&self) -> f64 {
        0.012
    }
    fn reference_joint_order(&self) -> Vec<String> {
        vec!["slide".into(), "grip".into()]
    }
    fn stance(&self) -> Vec<(String, f64)> {
        vec![]
    }
    fn surfaces(&self) -> Vec<Surface> {
        vec![]
    }
    fn collision_shapes(&self) -> Vec<CollisionShape> {
        vec![CollisionShape {
            name: "tip".into(),
            link: "slider".into(),
            placement: Transform::identity(),
            geometry: ShapeGeometry::Sphere { radius: 0.05 },
        }]
    }
    fn self_collision_pairs(&self) -> Vec<SelfCollisionPair> {
        vec![]
    }
    fn devices(&self) -> Vec<DeviceDecl> {
        vec![
            DeviceDecl {
                name: "TipTouch".into(),
                link: "slider".into(),
                kind: DeviceKind::TouchSensor,
            },
            DeviceDecl {
                name: "Hand".into(),
                link: "finger".into(),
                kind: DeviceKind::Gripper {
                    joint: "grip".into(),
                },
            },
            DeviceDecl {
                name: "Speaker".into(),
                link: "base".into(),
                kind: DeviceKind::Speaker,
            },
        ]
    }
}

#[test]
fn penalty_contact_pushes_back_and_fires_the_touch_sensor() {
    let robot = Robot::from_module("pusher", Arc::new(Pusher), None).unwrap();
    let mut ctl = controller(vec![robot], 0.012);
    // A wall whose face is at x = 0.10: the sphere (r = 0.05) touches it at slide = 0.05.
    let cfg = r#"
contact_stiffness = 3000.0
[robots.pusher]
effects = { motor = false, backlash = false, friction = false }
[[obstacles]]
name = "wall"
shape = "box"
half_extents = [0.1, 0.5, 0.5]
position = [0.2, 0.0, 0.0]
"#;
    let mut s = sim(&ctl, cfg, 0);
    s.start(&mut ctl).unwrap();
    assert_eq!(
        ctl.datastore.get::<bool>("pusher.touch.TipTouch"),
        Ok(&false)
    );
    ctl.robots[0].q[0] = 0.08; // 3 cm into the wall
    for _ in 0..300 {
        cycle(&mut s, &mut ctl);
    }
    let x = ctl.robots[0].q_measured[0];
    let pen = x - 0.05;
    let k_servo = MotorParams::default_for_effort(20.0).servo_stiffness();
    // Statics: servo spring K (0.08 − x) = contact spring k (x − 0.05).
    let expected = 0.03 * k_servo / (k_servo + 3000.0);
    eprintln!("penetration {pen:.5} m, expected {expected:.5} m");
    assert!((pen - expected).abs() < 0.03 * expected);
    assert_eq!(
        ctl.datastore.get::<bool>("pusher.touch.TipTouch"),
        Ok(&true)
    );
    assert!(s
        .events()
        .iter()
        .any(|e| e.device == "TipTouch" && e.action == DeviceAction::Touch(true)));

    // Devices: a gripper command moves its joint, speech is recorded, a bad name errors.
    ctl.datastore.insert(
        DEVICE_COMMANDS,
        vec![
            DeviceCommand {
                robot: "pusher".into(),
                device: "Hand".into(),
                action: DeviceAction::Gripper(0.75),
            },
            DeviceCommand {
                robot: "pusher".into(),
                device: "Speaker".into(),
                action: DeviceAction::Say("Hello".into()),
            },
        ],
    );
    for _ in 0..200 {
        cycle(&mut s, &mut ctl);
    }
    assert!((ctl.robots[0].q_measured[1] - 0.75).abs() < 0.02);
    assert!(s
        .events()
        .iter()
        .any(|e| e.action == DeviceAction::Say("Hello".into())));
    ctl.datastore.insert(
        DEVICE_COMMANDS,
        vec![DeviceCommand {
            robot: "pusher".into(),
            device: "Tablet".into(),
            action: DeviceAction::Show("x.png".into()),
        }],
    );
    let e = s.write(&mut ctl).unwrap_err();
    assert!(e.message.contains("no device 'Tablet'"), "{e}");
}

/// A fixed camera robot and a two-frame "human" 2 m in front of its optical (+z) axis.
fn tracker_scene() -> Controller {
    let cam = r#"<robot name="cam"><link name="base"><inertial><mass value="1"/>
<inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>
<link name="camera"/><joint name="c" type="fixed"><parent link="base"/><child link="camera"/>
<origin xyz="0 0 1"/></joint></robot>"#;
    let human = r#"<robot name="h"><link name="pelvis"><inertial><mass value="10"/>
<inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial></link>
<link name="head"/><joint name="n" type="fixed"><parent link="pelvis"/><child link="head"/>
<origin xyz="0.5 0 0"/></joint></robot>"#;
    let c = Robot::from_model("cam", model(cam, RootJoint::Fixed, true));
    let mut hm = Model::from_urdf_str(human, RootJoint::Fixed, "h").unwrap();
    hm.placements[0] = Transform::from_translation(Vector3::new(0.0, 0.0, 3.0));
    let h = Robot::from_model("human", Arc::new(hm));
    controller(vec![c, h], 0.012)
}

fn tracker_cfg(extra: &str) -> String {
    format!(
        "[robots.cam]\ndrive = \"passive\"\n[robots.human]\ndrive = \"passive\"\n\
         [tracker]\nrobot = \"cam\"\ncamera_frame = \"camera\"\nhuman = \"human\"\n\
         pelvis_frame = \"pelvis\"\nhead_frame = \"head\"\nrate = 15\nlatency = 0.1\n\
         noise_position = 0.0\nnoise_angle = 0.0\n{extra}"
    )
}

#[test]
fn tracker_publishes_at_15_hz_with_latency_and_drops() {
    let mut ctl = tracker_scene();
    let mut s = sim(&ctl, &tracker_cfg("dropout_probability = 0.3"), 42);
    s.start(&mut ctl).unwrap();
    let mut seen = Vec::new();
    for _ in 0..5000 {
        cycle(&mut s, &mut ctl);
        if let Ok(p) = ctl.datastore.get::<TrackedFrame>(TRACKER_PELVIS) {
            seen.push(*p);
        }
    }
    let log = s.tracker_log();
    let duration = 5000.0 * 0.012;
    // One capture per 1/15 s, at the first 1 ms physics tick at or after each instant.
    assert!(
        (log.len() as f64 - duration * 15.0).abs() <= 1.0,
        "{}",
        log.len()
    );
    for w in log.windows(2) {
        let dt = w[1].captured_at - w[0].captured_at;
        assert!((dt - 1.0 / 15.0).abs() <= 1.001e-3, "capture interval {dt}");
    }
    // Received at the first 12 ms read at or after capture + latency.
    for l in log.iter().filter(|l| l.published_at.is_some()) {
        let lat = l.published_at.unwrap() - l.captured_at;
        assert!((0.1 - 1e-9..=0.112 + 1e-9).contains(&lat), "latency {lat}");
    }
    // Dropouts: 30 % ± 3σ of 900 Bernoulli draws (σ = 1.5 %).
    let dropped = log
        .iter()
        .filter(|l| l.detection == Err(LossReason::Dropout))
        .count() as f64
        / log.len() as f64;
    eprintln!("{} captures, {:.1} % dropped", log.len(), 100.0 * dropped);
    assert!((dropped - 0.3).abs() < 0.045, "{dropped}");
    // Noise off: the pelvis is exactly 2 m along the optical axis.
    let last = seen.last().unwrap();
    assert!((last.pose.translation - Vector3::new(0.0, 0.0, 2.0)).norm() < 1e-9);
    assert!(last.published_at - last.captured_at >= 0.1 - 1e-9);

    // Closer than the minimum range: nothing is ever detected.
    let mut ctl = tracker_scene();
    let mut s = sim(&ctl, &tracker_cfg("min_range = 2.5"), 42);
    s.start(&mut ctl).unwrap();
    for _ in 0..100 {
        cycle(&mut s, &mut ctl);
    }
    assert!(s
        .tracker_log()
        .iter()
        .all(|l| l.detection == Err(LossReason::TooClose)));
    assert_eq!(ctl.datastore.get::<bool>(TRACKER_VISIBLE), Ok(&false));
    assert!(!ctl.datastore.contains(TRACKER_PELVIS));
}

/// Pepper + the human (fixed pelvis, held) with a touch and a noisy tracker; the log is
/// every measured state and every tracker sample.
fn pepper_human_log(seed: u64, steps: usize) -> (Vec<Vec<f64>>, String) {
    let mut hm = Model::from_urdf_file(HUMAN, RootJoint::Fixed).unwrap();
    hm.placements[0] = Transform::from_xyz_rpy([1.2, 0.0, 0.5], [0.0, 0.0, std::f64::consts::PI]);
    let human = Robot::from_model("human", Arc::new(hm));
    let mut ctl = controller(vec![pepper_robot(), human], 0.012);
    let cfg = r#"
[human]
robot = "human"
[tracker]
robot = "pepper"
camera_frame = "CameraTop_optical_frame"
dropout_probability = 0.2
[[touches]]
robot = "pepper"
frame = "l_wrist"
force = [0.0, 0.0, -3.0]
start = 0.1
duration = 0.3
ramp = 0.05
"#;
    let mut s = sim(&ctl, cfg, seed);
    s.start(&mut ctl).unwrap();
    let mut log = Vec::new();
    for _ in 0..steps {
        cycle(&mut s, &mut ctl);
        for r in &ctl.robots {
            log.push(
                r.q_measured
                    .iter()
                    .chain(r.v_measured.iter())
                    .copied()
                    .collect(),
            );
        }
    }
    (log, format!("{:?}", s.tracker_log()))
}

#[test]
fn two_runs_with_one_seed_give_identical_logs() {
    let (a, ta) = pepper_human_log(7, 60);
    let (b, tb) = pepper_human_log(7, 60);
    // Bit-identical: compared as f64 equality, no tolerance.
    assert_eq!(a, b);
    assert_eq!(ta, tb);
    let (_, tc) = pepper_human_log(8, 60);
    assert_ne!(ta, tc, "another seed gives other tracker noise");
}

#[test]
fn held_human_stays_put() {
    let (log, _) = pepper_human_log(1, 200);
    let human_first = &log[1];
    let human_last = &log[log.len() - 1];
    let nq = (human_first.len()) / 2;
    let drift = (0..nq)
        .map(|i| (human_first[i] - human_last[i]).abs())
        .fold(0.0, f64::max);
    eprintln!("human posture drift over 2.4 s: {drift:.2e} rad");
    // Gravity and velocity terms are compensated exactly: the posture barely moves.
    assert!(drift < 1e-3, "{drift}");
}

#[test]
fn pepper_base_tracks_the_commanded_twist_within_its_limits() {
    let mut ctl = controller(vec![pepper_robot()], 0.012);
    let mut s = sim(&ctl, "", 0);
    s.start(&mut ctl).unwrap();
    ctl.robots[0].v[0] = 0.5; // beyond the 0.1 m/s limit
    ctl.robots[0].v[2] = -0.2;
    let mut prev = 0.0;
    for k in 0..100 {
        cycle(&mut s, &mut ctl);
        let vx = ctl.robots[0].v_measured[0];
        // ≤ 0.3 m/s² × 12 ms per control period.
        assert!(vx - prev <= 0.3 * 0.012 + 1e-12, "step {k}");
        prev = vx;
    }
    let v = &ctl.robots[0].v_measured;
    assert!(
        (v[0] - 0.1).abs() < 1e-12 && (v[2] + 0.2).abs() < 1e-12,
        "{v:?}"
    );
    let q = &ctl.robots[0].q_measured;
    assert!(
        q[0] > 0.05 && q[3] < 0.0,
        "moved forward and turned right: {q:?}"
    );
}

#[test]
fn configuration_errors_name_the_key() {
    let ctl = controller(vec![pepper_robot()], 0.012);
    let bad = |text: &str| {
        let t: toml::Table = toml::from_str(text).unwrap();
        Simulation::from_config(&t, &ctl, 0)
            .unwrap_err()
            .to_string()
    };
    assert!(bad("physics_dtt = 0.001").contains("did you mean `physics_dt`"));
    assert!(
        bad("[[touches]]\nrobot = \"nao\"\nframe = \"x\"\nforce = [0,0,1]")
            .contains("no robot 'nao'")
    );
    let e = bad("[[touches]]\nrobot = \"pepper\"\nframe = \"hand\"\nforce = [0,0,1]");
    assert!(
        e.contains("touches[0]") && e.contains("no frame 'hand'"),
        "{e}"
    );
    assert!(bad("[robots.pepper]\nmotors = \"maxon\"").contains("`robots.pepper.motors`"));
    assert!(bad("[tracker]\ncamera_frame = \"x\"").contains("`tracker.human`"));
}

#[test]
fn a_typo_in_a_robots_table_is_refused_with_its_path_and_the_closest_key() {
    let ctl = controller(vec![pepper_robot()], 0.012);
    let read = |text: &str| {
        let t: toml::Table = toml::from_str(text).unwrap();
        Simulation::from_config(&t, &ctl, 0).unwrap_err()
    };
    for (text, key, hint) in [
        (
            "[robots.pepper]\nfeedbak = \"link\"",
            "robots.pepper.feedbak",
            "feedback",
        ),
        (
            "[robots.pepper.base]\nmax_sped = 0.3",
            "robots.pepper.base.max_sped",
            "max_speed",
        ),
        (
            "[robots.pepper.joints.HeadYaw]\nkpp = 10",
            "robots.pepper.joints.HeadYaw.kpp",
            "kp",
        ),
        ("[tracker]\nrat = 10", "tracker.rat", "rate"),
    ] {
        let e = read(text);
        assert_eq!(
            (e.owner.as_str(), e.key.as_str()),
            ("simulation", key),
            "{text}: {e}"
        );
        assert!(
            e.message.contains(&format!("did you mean `{hint}`?")),
            "{text}: {e}"
        );
    }
    // A value of a fixed set gets the closest one too.
    let e = read("[robots.pepper]\ndrive = \"pasive\"");
    assert_eq!(e.key, "robots.pepper.drive");
    assert!(e.message.contains("did you mean `passive`?"), "{e}");
}
