//! One task update as the controller runs it, on a 7-joint arm beside a second robot:
//! what resolving the robot, frame and joint names once (instead of every update) saves.
//!
//! `transform_tool_surface_joints`: a `transform` task on a surface with a joint selection
//! (robot search, surface search and one joint lookup per selected joint when names are
//! resolved every update); `com_joints` and `posture`: the same for the CoM and posture
//! tasks.

use std::fmt::Write;
use std::sync::Arc;

use tact_framework::qp::layout::VariableLayout;
use tact_framework::qp::task::{QpContext, Task, TaskRows};
use tact_framework::robot::{Robot, RobotSurface, Surface};
use tact_framework::spatial::Transform;
use tact_framework::tasks::{CoMTask, ControlFrame, PostureTask, TransformTask};
use tact_framework::{Model, RootJoint};

fn main() {
    divan::main();
}

/// A 7-joint arm with a tool frame.
fn arm_urdf() -> String {
    let mut s = String::from("<robot name=\"arm\"><link name=\"base\"><inertial><mass value=\"2\"/><inertia ixx=\"0.01\" ixy=\"0\" ixz=\"0\" iyy=\"0.01\" iyz=\"0\" izz=\"0.01\"/></inertial></link>");
    for i in 0..7 {
        let parent = if i == 0 {
            "base".to_string()
        } else {
            format!("l{}", i - 1)
        };
        let axis = if i % 2 == 0 { "0 0 1" } else { "0 1 0" };
        write!(
            s,
            "<link name=\"l{i}\"><inertial><origin xyz=\"0 0 0.05\"/><mass value=\"1\"/><inertia ixx=\"0.005\" ixy=\"0\" ixz=\"0\" iyy=\"0.005\" iyz=\"0\" izz=\"0.002\"/></inertial></link>\
             <joint name=\"joint_{i}\" type=\"revolute\"><parent link=\"{parent}\"/><child link=\"l{i}\"/><origin xyz=\"0 0 0.15\"/><axis xyz=\"{axis}\"/><limit lower=\"-3\" upper=\"3\" effort=\"100\" velocity=\"10\"/></joint>"
        )
        .unwrap();
    }
    s.push_str("<link name=\"tool\"/><joint name=\"tool_joint\" type=\"fixed\"><parent link=\"l6\"/><child link=\"tool\"/><origin xyz=\"0.02 0.01 0.12\"/></joint></robot>");
    s
}

/// Two robots (the task's is the second, so a name search passes the first), kinematics
/// fresh at a bent configuration.
fn robots() -> Vec<Robot> {
    let model = Arc::new(Model::from_urdf_str(&arm_urdf(), RootJoint::Fixed, "arm").unwrap());
    ["other_robot", "arm"]
        .iter()
        .map(|name| {
            let mut r = Robot::from_model(name, model.clone());
            let frame = r.frame("tool").unwrap();
            r.surfaces.push(RobotSurface {
                surface: Surface {
                    name: "ToolTip".into(),
                    link: "tool".into(),
                    placement: Transform::from_xyz_rpy([0.0, 0.0, 0.02], [0.0, 0.0, 0.2]),
                    polygon: vec![],
                },
                frame,
            });
            let q = nalgebra::DVector::from_fn(model.nq, |i, _| 0.1 * (i as f64 + 1.0));
            r.set_configuration(&q);
            r.update_kinematics();
            r
        })
        .collect()
}

/// Times `task.update` after a first update (which resolves the names).
fn bench_update(bencher: divan::Bencher, mut task: Box<dyn Task>) {
    let robots = robots();
    let nv: Vec<usize> = robots.iter().map(|r| r.model.nv).collect();
    let layout = VariableLayout::new(&nv, &[]);
    let ctx = QpContext {
        robots: &robots,
        layout: &layout,
        dt: 0.01,
        time: 0.0,
        contacts: &[],
        free_motion: &Default::default(),
    };
    let mut rows = TaskRows::new(task.dim(), layout.len());
    task.update(&ctx, &mut rows).unwrap();
    bencher.bench_local(|| {
        task.update(divan::black_box(&ctx), &mut rows).unwrap();
    });
}

const JOINTS: [&str; 6] = [
    "joint_1", "joint_2", "joint_3", "joint_4", "joint_5", "joint_6",
];

#[divan::bench]
fn transform_tool_surface_joints(bencher: divan::Bencher) {
    let task =
        TransformTask::new("hand", "arm", ControlFrame::surface("ToolTip")).with_joints(&JOINTS);
    bench_update(bencher, Box::new(task));
}

#[divan::bench]
fn com_joints(bencher: divan::Bencher) {
    bench_update(
        bencher,
        Box::new(CoMTask::new("com", "arm").with_joints(&JOINTS)),
    );
}

#[divan::bench]
fn posture(bencher: divan::Bencher) {
    bench_update(bencher, Box::new(PostureTask::new("posture", "arm")));
}
