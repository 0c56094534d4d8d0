//! Observed robots (`RobotControl::Observed`, issue 15 §6): no QP variables, a state that
//! follows the measurement, and collision rows that take their motion as known.

use std::sync::Arc;
use tact_framework::collision::Shape;
use tact_framework::constraints::{CollisionConstraint, CollisionPair};
use tact_framework::controller::Controller;
use tact_framework::interface::{Interface, KinematicInterface};
use tact_framework::qp::assembly::CostAccumulator;
use tact_framework::qp::constraint::{Constraint, ConstraintRows};
use tact_framework::qp::layout::VariableLayout;
use tact_framework::qp::task::QpContext;
use tact_framework::qp::QpProblem;
use tact_framework::robot::{Robot, RobotControl, RobotShape, ShapeGeometry};
use tact_framework::spatial::Transform;
use tact_framework::tasks::PostureTask;
use tact_framework::{Model, RootJoint};

/// A three-joint arm (yaw, pitch, pitch; 0.25 m links) mounted at `x` facing `yaw`, with a
/// 5 cm sphere at its tip.
fn arm(name: &str, x: f64, yaw: f64) -> Robot {
    let inertial = "<inertial><mass value=\"1\"/><inertia ixx=\"0.01\" ixy=\"0\" ixz=\"0\" \
                    iyy=\"0.01\" iyz=\"0\" izz=\"0.01\"/></inertial>";
    let revolute = |n: &str, parent: &str, child: &str, at: f64, axis: &str| {
        format!(
            "<joint name=\"{n}\" type=\"revolute\"><parent link=\"{parent}\"/>\
             <child link=\"{child}\"/><origin xyz=\"{at} 0 0\"/><axis xyz=\"{axis}\"/>\
             <limit lower=\"-3\" upper=\"3\" effort=\"50\" velocity=\"5\"/></joint>"
        )
    };
    let mut s = format!("<robot name=\"{name}\"><link name=\"world\"/>");
    for l in ["base", "turret", "upper", "forearm"] {
        s += &format!("<link name=\"{l}\">{inertial}</link>");
    }
    s += &format!(
        "<joint name=\"mount\" type=\"fixed\"><parent link=\"world\"/><child link=\"base\"/>\
         <origin xyz=\"{x} 0 0\" rpy=\"0 0 {yaw}\"/></joint>"
    );
    s += &revolute("yaw", "base", "turret", 0.0, "0 0 1");
    s += &revolute("pitch1", "turret", "upper", 0.0, "0 1 0");
    s += &revolute("pitch2", "upper", "forearm", 0.25, "0 1 0");
    s += "</robot>";
    let model = Model::from_urdf_str(&s, RootJoint::Fixed, name).unwrap();
    let mut r = Robot::from_model(name, Arc::new(model));
    let frame = r.frame("forearm").unwrap();
    r.shapes.push(RobotShape {
        name: "tip".into(),
        frame,
        placement: Transform::from_translation(nalgebra::Vector3::new(0.25, 0.0, 0.0)),
        shape: Shape::new("tip", &ShapeGeometry::Sphere { radius: 0.05 }).unwrap(),
    });
    r
}

/// Arm `a` (controlled) and arm `b` facing it, `b` with control `control`, both swung
/// aside so that their tips are ~0.7 m apart, at the given velocities.
fn scene(control: RobotControl, va: [f64; 3], vb: [f64; 3]) -> Vec<Robot> {
    let mut a = arm("a", -0.45, 0.0);
    let mut b = arm("b", 0.45, std::f64::consts::PI);
    b.control = control;
    for (r, v) in [(&mut a, va), (&mut b, vb)] {
        let q = nalgebra::DVector::from_vec(vec![0.9, 0.2, -0.3]);
        r.set_configuration(&q);
        r.v.copy_from_slice(&v);
        r.v_measured.copy_from_slice(&v);
        r.invalidate();
    }
    vec![a, b]
}

/// A tip–tip constraint whose 1 m interaction distance makes the 0.7 m pair active.
fn tips() -> CollisionConstraint {
    CollisionConstraint::new("tips", "a")
        .with_other_robot("b")
        .with_pair(CollisionPair::new("tip", "tip", 1.0, 0.01))
}

/// The constraint's rows over the robots' QP variables as a problem (C, l, u).
fn rows_of(k: &mut CollisionConstraint, robots: &mut [Robot], dt: f64) -> QpProblem {
    for r in robots.iter_mut() {
        r.update_kinematics();
    }
    let nv: Vec<usize> = robots.iter().map(|r| r.qp_nv()).collect();
    let layout = VariableLayout::new(&nv, &[]);
    let ctx = QpContext {
        robots,
        layout: &layout,
        dt,
        time: 0.0,
        contacts: &[],
        free_motion: &Default::default(),
    };
    let mut rows = ConstraintRows::new(layout.len());
    k.update(&ctx, &mut rows).unwrap();
    CostAccumulator::new(layout.len()).problem(&rows)
}

#[test]
fn an_observed_robot_adds_no_variables_and_follows_its_measurement() {
    let mut c = Controller::new(0.01);
    for r in scene(RobotControl::Observed, [0.0; 3], [0.0; 3]) {
        c.add_robot(r);
    }
    c.add_task(Box::new(PostureTask::new("a_posture", "a")), None)
        .unwrap();
    c.add_constraint(Box::new(tips())).unwrap();
    let mut interface = KinematicInterface;
    for k in 0..3 {
        // The measured person moves: 0.5 rad/s on its yaw.
        let q = nalgebra::DVector::from_vec(vec![0.9 + 0.005 * k as f64, 0.2, -0.3]);
        c.robots[1].q_measured.copy_from(&q);
        c.robots[1].v_measured.copy_from_slice(&[0.5, 0.0, 0.0]);
        interface.read(&mut c).unwrap();
        // The kinematic interface leaves an observed robot's measurement alone.
        assert_eq!(c.robots[1].q_measured, q);
        c.step().unwrap();
        // Only a's three accelerations are variables; b's range is empty.
        assert_eq!(c.layout().len(), 3);
        assert_eq!(c.layout().robot(1), 3..3);
        // Not integrated: an integration would have moved the yaw by 0.5 × 0.01 = 5e-3.
        assert_eq!(c.robots[1].q, q);
        assert_eq!(c.robots[1].v.as_slice(), &[0.5, 0.0, 0.0]);
        assert!(c.robots[1].a.iter().all(|&x| x == 0.0));
    }
}

#[test]
fn collision_rows_with_an_observed_robot_take_its_velocity_as_known() {
    let (va, vb) = ([0.1, -0.2, 0.3], [0.2, 0.1, -0.1]);
    let dt = 0.012;
    let controlled = rows_of(
        &mut tips(),
        &mut scene(RobotControl::Controlled, va, vb),
        dt,
    );
    let observed = rows_of(&mut tips(), &mut scene(RobotControl::Observed, va, vb), dt);
    // Damper and hard row, over a's 3 columns only.
    assert_eq!(observed.c.shape(), (2, 3));
    assert_eq!(controlled.c.shape(), (2, 6));
    // b's columns of the controlled rows are not zero: b's motion matters to the pair.
    assert!(controlled.c.columns(3, 3).norm() > 1e-3);
    // Same bounds and same a-columns: the observed robot's velocity enters the bounds
    // exactly as the controlled robot's did (1e-12: the same arithmetic, rounding only).
    assert!((observed.c.clone() - controlled.c.columns(0, 3)).norm() < 1e-12);
    assert!(
        (&observed.l - &controlled.l).norm() < 1e-12,
        "{} {}",
        observed.l,
        controlled.l
    );
    // An observed robot measured still gives other bounds: its velocity is in them.
    let still = rows_of(
        &mut tips(),
        &mut scene(RobotControl::Observed, va, [0.0; 3]),
        dt,
    );
    assert!(
        (&still.l - &observed.l).norm() > 1e-3,
        "{} {}",
        still.l,
        observed.l
    );
}

#[test]
fn a_task_or_constraint_on_an_observed_robot_is_refused_with_its_name() {
    let mut c = Controller::new(0.01);
    for r in scene(RobotControl::Observed, [0.0; 3], [0.0; 3]) {
        c.add_robot(r);
    }
    c.add_task(Box::new(PostureTask::new("b_posture", "b")), None)
        .unwrap();
    let e = c.check().unwrap_err().to_string();
    assert!(
        e.contains("task 'b_posture'") && e.contains("robot 'b' is observed"),
        "{e}"
    );
    // A step fails the same way (the robots hold) instead of writing wrong columns.
    let e = c.step().unwrap_err().to_string();
    assert!(e.contains("robot 'b' is observed"), "{e}");
}
