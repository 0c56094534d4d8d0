//! The assistive-torque objective (SPEC eq. 5.19) against the solved QP, and its factory.

use nalgebra::{DVector, Point2};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::fmt::Write;
use std::sync::Arc;
use tact_assistance::AssistiveTorqueTask;
use tact_framework::contact::{Contact, ContactKind, ContactSide};
use tact_framework::controller::Controller;
use tact_framework::qp::constraint::{Constraint, ConstraintRows};
use tact_framework::qp::task::{QpContext, UpdateError};
use tact_framework::robot::{Robot, RobotSurface, Surface};
use tact_framework::spatial::Transform;
use tact_framework::tasks::ContactRef;
use tact_framework::{Model, RootJoint};

const DT: f64 = 0.005;

/// A 7-DoF serial arm (axes z y z y z y z, 0.3 m links) with a tool frame and a camera
/// optical frame (z forward along the tool's x, x right, y down) on the last link.
fn arm_urdf() -> String {
    let mut s = String::from("<robot name=\"arm\">\n<link name=\"base\"><inertial><mass value=\"2\"/><inertia ixx=\"0.01\" ixy=\"0\" ixz=\"0\" iyy=\"0.01\" iyz=\"0\" izz=\"0.01\"/></inertial></link>\n");
    let axes = [
        "0 0 1", "0 1 0", "0 0 1", "0 1 0", "0 0 1", "0 1 0", "0 0 1",
    ];
    let lengths = [0.1, 0.0, 0.3, 0.0, 0.3, 0.0, 0.1];
    for i in 0..7 {
        writeln!(
            s,
            "<link name=\"l{i}\"><inertial><origin xyz=\"0 0 0.05\"/><mass value=\"1\"/><inertia ixx=\"0.005\" ixy=\"0\" ixz=\"0\" iyy=\"0.005\" iyz=\"0\" izz=\"0.002\"/></inertial></link>"
        )
        .unwrap();
        let parent = if i == 0 {
            "base".to_string()
        } else {
            format!("l{}", i - 1)
        };
        writeln!(
            s,
            "<joint name=\"j{i}\" type=\"revolute\"><parent link=\"{parent}\"/><child link=\"l{i}\"/><origin xyz=\"0 0 {}\"/><axis xyz=\"{}\"/><limit lower=\"-3\" upper=\"3\" effort=\"100\" velocity=\"10\"/></joint>",
            lengths[i], axes[i]
        )
        .unwrap();
    }
    s.push_str("<link name=\"tool\"/><joint name=\"tool_joint\" type=\"fixed\"><parent link=\"l6\"/><child link=\"tool\"/><origin xyz=\"0.02 0.01 0.12\" rpy=\"0.1 -0.2 0.3\"/></joint>\n");
    s.push_str("<link name=\"camera_optical\"/><joint name=\"camera_joint\" type=\"fixed\"><parent link=\"l6\"/><child link=\"camera_optical\"/><origin xyz=\"0.05 0 0.08\" rpy=\"-1.5707963 0 -1.5707963\"/></joint>\n");
    s.push_str("</robot>\n");
    s
}

fn arm(name: &str, root: RootJoint) -> Robot {
    let model = Model::from_urdf_str(&arm_urdf(), root, "arm").unwrap();
    let mut robot = Robot::from_model(name, Arc::new(model));
    // A 10 cm square contact surface on the tool frame.
    let frame = robot.frame("tool").unwrap();
    let h = 0.05;
    robot.surfaces.push(RobotSurface {
        surface: Surface {
            name: "Tool".into(),
            link: "tool".into(),
            placement: Transform::from_xyz_rpy([0.0, 0.0, 0.02], [0.0, 0.0, 0.2]),
            polygon: vec![
                Point2::new(-h, -h),
                Point2::new(h, -h),
                Point2::new(h, h),
                Point2::new(-h, h),
            ],
        },
        frame,
    });
    robot
}

fn random_q(robot: &Robot, rng: &mut ChaCha8Rng) -> DVector<f64> {
    let mut q = robot.model.random_configuration(rng);
    for j in robot.model.actuated_joints() {
        q[j.q_index] = rng.random_range(-1.0..1.0);
    }
    q
}

/// λ ≥ 0 on every contact's force variables (the friction-cone weights).
struct PositiveForces;

impl Constraint for PositiveForces {
    fn name(&self) -> &str {
        "positive_forces"
    }
    fn type_name(&self) -> &'static str {
        "positive_forces"
    }
    fn update(&mut self, ctx: &QpContext, rows: &mut ConstraintRows) -> Result<(), UpdateError> {
        for s in ctx.contacts {
            for col in s.force_columns.clone() {
                rows.bound(col, 0.0, f64::INFINITY);
            }
        }
        Ok(())
    }
}

fn tool_contact(second: ContactSide) -> Contact {
    Contact {
        first: ContactSide::Surface {
            robot: "arm".into(),
            surface: "Tool".into(),
        },
        second,
        kind: ContactKind::Fixed,
        friction: 0.7,
        generators: 4,
    }
}

#[test]
fn assistive_torque_objective_produces_the_target_torque() {
    let mut c = Controller::new(DT);
    c.add_robot(arm("arm", RootJoint::Fixed));
    let mut human = arm("human", RootJoint::Fixed);
    let mut rng = ChaCha8Rng::seed_from_u64(91);
    let qh = random_q(&human, &mut rng);
    human.set_configuration(&qh);
    c.add_robot(human);
    c.add_contact(tool_contact(ContactSide::Surface {
        robot: "human".into(),
        surface: "Tool".into(),
    }));
    c.add_constraint(Box::new(PositiveForces)).unwrap();
    // The robot's force must produce τ_a on two human joints. A feasible τ_a: the torque of
    // a random non-negative generator combination, τ = J_hpᵀ (−G λ0) (the human is the
    // second side, λ g is its push on the robot, −λ g the robot's push on it).
    c.step().unwrap();
    let s = c.contact_states()[0].clone();
    let (h, jacs) = s.second_jacobians.clone().unwrap();
    assert_eq!(h, 1);
    let joints = ["j1", "j3"];
    let cols: Vec<usize> = joints
        .iter()
        .map(|j| {
            let r = &c.robots[1];
            r.model.joints[r.joint(j).unwrap()].v_index
        })
        .collect();
    let per = s.generators.len() / s.points.len();
    let lambda0: Vec<f64> = (0..s.generators.len())
        .map(|_| rng.random_range(0.0..3.0))
        .collect();
    let torque = |lambda: &[f64]| -> Vec<f64> {
        cols.iter()
            .map(|&col| {
                s.generators
                    .iter()
                    .enumerate()
                    .map(|(k, g)| {
                        let j = &jacs[k / per];
                        -lambda[k] * (j[(0, col)] * g.x + j[(1, col)] * g.y + j[(2, col)] * g.z)
                    })
                    .sum()
            })
            .collect()
    };
    let tau_a = torque(&lambda0);
    let mut task = AssistiveTorqueTask::new(
        "assist",
        "human",
        ContactRef::Label("arm::Tool/human::Tool".into()),
    )
    .with_joints(&joints);
    for (j, t) in joints.iter().zip(&tau_a) {
        task.set_torque(j, *t);
    }
    c.add_task(Box::new(task), None).unwrap();
    c.step().unwrap();
    // The controller records the solution's λ in the contact states.
    let got = torque(&c.contact_states()[0].lambda);
    for (g, t) in got.iter().zip(&tau_a) {
        assert!(
            (g - t).abs() < 1e-4 * t.abs().max(1.0),
            "torque {got:?} vs {tau_a:?}"
        );
    }
    // One row per selected joint, resolved on the first update.
    assert_eq!(c.task_entry("assist").unwrap().rows.jacobian.nrows(), 2);
}

#[test]
fn the_factory_builds_the_task_and_names_bad_keys() {
    let text = "type = \"assistive_torque\"\nhuman = \"arm\"\ncontact = 0\njoints = [\"j1\"]\ntorques = { j1 = 2.0 }";
    let table: toml::Table = toml::from_str(text).unwrap();
    let (task, _) = tact_framework::tasks::task_from_config("assist", &table)
        .unwrap_or_else(|e| panic!("assistive_torque: {e}"));
    assert_eq!(task.type_name(), "assistive_torque");
    // 2e4 N·m is beyond the 1e4 N·m bound on a human joint torque (a unit mistake).
    let bad: toml::Table = toml::from_str(&text.replace("2.0", "2e4")).unwrap();
    let e = tact_framework::tasks::task_from_config("assist", &bad)
        .err()
        .unwrap()
        .to_string();
    assert!(e.contains("j1") && e.contains("assist"), "{e}");
}
