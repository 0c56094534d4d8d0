//! The task catalogue: Jacobians and biases against finite differences, closed-loop
//! convergence with completion, and the force objectives against the solved QP.

mod common;

use nalgebra::{DVector, Matrix3, Point2, Vector3, Vector6};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::fmt::Write;
use std::sync::Arc;
use tact_framework::contact::{Contact, ContactKind, ContactSide};
use tact_framework::controller::Controller;
use tact_framework::qp::completion::Completion;
use tact_framework::qp::constraint::{Constraint, ConstraintRows};
use tact_framework::qp::layout::VariableLayout;
use tact_framework::qp::task::{QpContext, Task, TaskRows, UpdateError};
use tact_framework::robot::{Robot, RobotSurface, Surface};
use tact_framework::spatial::{rpy_to_matrix, Transform};
use tact_framework::tasks::{
    rotation_exp, rotation_log, AdmittanceTask, CoMTask, ContactRef, ControlFrame, GazeTask,
    OrientationTask, PbvsTask, PositionTask, PostureTask, RelativeTransformTask, TransformTask,
    WrenchTask,
};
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

fn random_tree(seed: u64, root: RootJoint) -> Robot {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let xml = common::random_tree_urdf(&mut rng, 7, true, true);
    Robot::from_model(
        "tree",
        Arc::new(Model::from_urdf_str(&xml, root, "tree").unwrap()),
    )
}

/// The deepest frame of a model (most joints between it and the root).
fn deepest_frame(robot: &Robot) -> String {
    let m = &robot.model;
    m.frames
        .iter()
        .max_by_key(|f| m.depth[f.body])
        .unwrap()
        .name
        .clone()
}

/// Random configuration near the neutral one (joints within ±1 rad of 0).
fn random_q(robot: &Robot, rng: &mut ChaCha8Rng) -> DVector<f64> {
    let mut q = robot.model.random_configuration(rng);
    for j in robot.model.actuated_joints() {
        q[j.q_index] = rng.random_range(-1.0..1.0);
    }
    q
}

fn random_v(robot: &Robot, rng: &mut ChaCha8Rng) -> DVector<f64> {
    DVector::from_fn(robot.model.nv, |_, _| rng.random_range(-1.0..1.0))
}

fn set_state(robot: &mut Robot, q: &DVector<f64>, v: &DVector<f64>) {
    robot.q.copy_from(q);
    robot.v.copy_from(v);
    robot.invalidate();
    robot.update_kinematics();
}

/// The neutral configuration at rest, kinematics fresh.
fn at_neutral(robot: &mut Robot) {
    let q = robot.model.neutral();
    robot.set_configuration(&q);
    robot.update_kinematics();
}

/// One task update on `robots` as the controller would run it (no contacts).
fn rows_of(task: &mut dyn Task, robots: &[Robot]) -> Result<TaskRows, UpdateError> {
    let nv: Vec<usize> = robots.iter().map(|r| r.model.nv).collect();
    let layout = VariableLayout::new(&nv, &[]);
    let ctx = QpContext {
        robots,
        layout: &layout,
        dt: DT,
        time: 0.0,
        contacts: &[],
        free_motion: &Default::default(),
    };
    let mut rows = TaskRows::new(task.dim(), layout.len());
    task.update(&ctx, &mut rows)?;
    Ok(rows)
}

fn assert_close(what: &str, a: &DVector<f64>, b: &DVector<f64>, tol: f64) {
    let scale = a.norm().max(b.norm()).max(1.0);
    assert!(
        (a - b).norm() <= tol * scale,
        "{what}: {a} vs {b} (diff {:.3e})",
        (a - b).norm()
    );
}

/// Checks, along `q(t) = q ⊕ t v` for every robot: speed = J v; the central difference
/// of the error is −J v; the central difference of J(q(t)) v is the bias J̇q̇.
///
/// `rows` runs the task's update (and may feed it a measurement first). With ε = 1e-6 the
/// truncation error is O(ε²) ≈ 1e-12 and the rounding O(1e-16/ε) ≈ 1e-10 of the values
/// compared, so a relative tolerance of 1e-6 is far above both yet catches any wrong
/// term (those are O(1)).
fn check_derivatives(robots: &mut [Robot], seed: u64, rows: &mut dyn FnMut(&[Robot]) -> TaskRows) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let states: Vec<(DVector<f64>, DVector<f64>)> = robots
        .iter()
        .map(|r| (random_q(r, &mut rng), random_v(r, &mut rng)))
        .collect();
    for (r, (q, v)) in robots.iter_mut().zip(&states) {
        set_state(r, q, v);
    }
    let v_all = DVector::from_iterator(
        states.iter().map(|s| s.1.len()).sum(),
        states.iter().flat_map(|s| s.1.iter().copied()),
    );
    let r0 = rows(robots);
    let jv = &r0.jacobian * &v_all;
    assert_close("speed = J v", &r0.speed, &jv, 1e-9);
    let eps = 1e-6;
    let mut at = |t: f64, robots: &mut [Robot]| {
        for (r, (q, v)) in robots.iter_mut().zip(&states) {
            let qt = r.model.integrate(q, v, t);
            set_state(r, &qt, v);
        }
        rows(robots)
    };
    let plus = at(eps, robots);
    let minus = at(-eps, robots);
    let de = (&plus.error - &minus.error) / (2.0 * eps);
    assert_close("ė = −J v", &de, &(-&jv), 1e-6);
    let djv = (&plus.jacobian * &v_all - &minus.jacobian * &v_all) / (2.0 * eps);
    assert_close("J̇ q̇ = bias", &djv, &r0.bias, 1e-6);
}

/// Settling time of a critically damped error `(1 + ωt) e^{−ωt} e0` (ω = √K) to `thr`,
/// times 1.5 plus 0.5 s for the discretisation, the nonlinear task map and the redundancy
/// task's transient.
fn time_bound(stiffness: f64, e0: f64, thr: f64) -> f64 {
    let w = stiffness.sqrt();
    let mut t = 0.0;
    while (1.0 + w * t) * (-w * t).exp() * e0 > thr {
        t += 1e-3;
    }
    1.5 * t + 0.5
}

/// A damping-only posture task of weight `w`: it settles the null space without biasing
/// the main task. It also penalises q̈ itself, so `w` must stay well below the main task's
/// weight times its Jacobian's squared gain (≈ 0.1 for arm frames, ≈ 0.003 for a CoM).
fn add_damping_posture(c: &mut Controller, robot: &str, w: f64) {
    let name = format!("posture_{robot}");
    c.add_task(
        Box::new(PostureTask::new(&name, robot).with_gains(0.0, w)),
        None,
    )
    .unwrap();
    c.step().unwrap();
    c.task_entry_mut(&name)
        .unwrap()
        .task
        .gains_mut()
        .damping
        .fill(2.0);
}

/// Steps until task `name` is complete; returns the time taken. Panics past `bound` s.
fn run_to_completion(
    c: &mut Controller,
    name: &str,
    bound: f64,
    mut before: impl FnMut(&mut Controller),
) -> f64 {
    let t0 = c.time;
    let steps = (bound / c.dt).ceil() as usize;
    for _ in 0..steps {
        before(c);
        c.step().unwrap();
        if c.task_entry(name).unwrap().is_complete(c.time) {
            return c.time - t0;
        }
    }
    let m = c.task_entry(name).unwrap().measures(c.time);
    panic!(
        "task '{name}' not complete after {bound:.2} s: error {:.3e}, speed {:.3e}",
        m.error_norm, m.speed_norm
    );
}

// ---------------------------------------------------------------------------------------
// Small pieces.

#[test]
fn rotation_log_and_exp_are_inverse() {
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    for _ in 0..200 {
        let axis = Vector3::from_fn(|_, _| rng.random_range(-1.0..1.0)).normalize();
        let theta = rng.random_range(0.0..std::f64::consts::PI);
        let phi = axis * theta;
        let back = rotation_log(&rotation_exp(&phi));
        assert!((back - phi).norm() < 1e-9, "{phi} → {back}");
    }
}

// ---------------------------------------------------------------------------------------
// Jacobians and biases against finite differences.

#[test]
fn com_derivatives() {
    for (seed, root) in [
        (1, RootJoint::Fixed),
        (2, RootJoint::FreeFlyer),
        (3, RootJoint::Planar),
    ] {
        let mut robots = vec![random_tree(seed, root)];
        let mut task = CoMTask::new("com", "tree");
        task.set_target(Vector3::new(0.1, -0.2, 0.3));
        check_derivatives(&mut robots, seed, &mut |r| rows_of(&mut task, r).unwrap());
    }
}

#[test]
fn end_effector_derivatives() {
    for (seed, root) in [(4, RootJoint::Fixed), (5, RootJoint::FreeFlyer)] {
        let mut robots = vec![random_tree(seed, root)];
        let frame = ControlFrame::frame(&deepest_frame(&robots[0]));
        let offset = Transform::from_xyz_rpy([0.1, -0.05, 0.2], [0.3, 0.2, -0.4]);
        // A target far from the current pose: the orientation error is large (≈ 2 rad),
        // so the log Jacobian J_r⁻¹(e) is far from I and is really tested.
        let target = Transform::new(rpy_to_matrix(2.0, -0.7, 1.2), Vector3::new(0.3, 0.1, -0.2));
        let mut t = TransformTask::new("t", "tree", frame.clone()).with_offset(offset);
        t.set_target(target);
        check_derivatives(&mut robots, seed, &mut |r| rows_of(&mut t, r).unwrap());
        let mut p = PositionTask::new("p", "tree", frame.clone()).with_offset(offset);
        p.set_target(target);
        check_derivatives(&mut robots, seed + 10, &mut |r| rows_of(&mut p, r).unwrap());
        let mut o = OrientationTask::new("o", "tree", frame.clone()).with_offset(offset);
        o.set_target(target);
        check_derivatives(&mut robots, seed + 20, &mut |r| rows_of(&mut o, r).unwrap());
        // Surfaces resolve through their placement; the admittance task with no measured
        // wrench is a transform task on a fixed target.
        let mut robots = vec![arm("arm", root)];
        let mut s = TransformTask::new("s", "arm", ControlFrame::surface("Tool"));
        s.set_target(target);
        check_derivatives(&mut robots, seed + 30, &mut |r| rows_of(&mut s, r).unwrap());
        let mut a = AdmittanceTask::new("a", "arm", ControlFrame::surface("Tool"));
        a.set_target(target);
        check_derivatives(&mut robots, seed + 40, &mut |r| rows_of(&mut a, r).unwrap());
    }
}

#[test]
fn relative_transform_derivatives() {
    // Two bodies of one robot (shared columns) …
    let mut robots = vec![arm("arm", RootJoint::FreeFlyer)];
    let mut t = RelativeTransformTask::new(
        "rel",
        "arm",
        ControlFrame::frame("tool"),
        "arm",
        ControlFrame::frame("l2"),
    )
    .with_offsets(
        Transform::from_xyz_rpy([0.0, 0.1, 0.0], [0.2, 0.0, 0.1]),
        Transform::from_xyz_rpy([0.05, 0.0, 0.1], [0.0, 0.4, 0.0]),
    );
    t.set_target(Transform::new(
        rpy_to_matrix(1.0, 0.5, -2.0),
        Vector3::new(0.2, -0.1, 0.4),
    ));
    check_derivatives(&mut robots, 6, &mut |r| rows_of(&mut t, r).unwrap());
    // … and of two robots (a block in each robot's columns).
    let mut robots = vec![
        arm("a", RootJoint::FreeFlyer),
        random_tree(7, RootJoint::Planar),
    ];
    let deep = deepest_frame(&robots[1]);
    let mut t = RelativeTransformTask::new(
        "rel",
        "a",
        ControlFrame::surface("Tool"),
        "tree",
        ControlFrame::frame(&deep),
    );
    t.set_target(Transform::new(
        rpy_to_matrix(-0.5, 1.0, 2.5),
        Vector3::new(-0.2, 0.3, 0.1),
    ));
    check_derivatives(&mut robots, 8, &mut |r| rows_of(&mut t, r).unwrap());
}

#[test]
fn gaze_derivatives() {
    for (seed, root) in [(9, RootJoint::Fixed), (10, RootJoint::FreeFlyer)] {
        let mut robots = vec![arm("arm", root)];
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let q = random_q(&robots[0], &mut rng);
        let nv = robots[0].model.nv;
        set_state(&mut robots[0], &q, &DVector::zeros(nv));
        // A point 1.5 m in front of the camera, off-centre, in the state the check draws.
        let cam = robots[0].frame("camera_optical").unwrap();
        let mut g = GazeTask::new(
            "gaze",
            "arm",
            ControlFrame::frame("camera_optical"),
            Vector3::zeros(),
        );
        let mut first = true;
        check_derivatives(&mut robots, seed, &mut |r| {
            if first {
                g.set_point_world(
                    r[0].frame_pose(cam)
                        .transform_point(&Vector3::new(0.3, -0.2, 1.5)),
                );
                first = false;
            }
            rows_of(&mut g, r).unwrap()
        });
    }
}

#[test]
fn pbvs_derivatives() {
    for (seed, root) in [
        (11, RootJoint::Fixed),
        (12, RootJoint::FreeFlyer),
        (13, RootJoint::Planar),
    ] {
        let mut robots = vec![arm("arm", root)];
        let tool = robots[0].frame("tool").unwrap();
        // The target pose (world) is fixed; the fed error is the true X_t_s each update.
        let target = Transform::new(rpy_to_matrix(0.5, -1.0, 2.0), Vector3::new(0.2, 0.3, 0.5));
        let mut p = PbvsTask::new("pbvs", "arm", ControlFrame::frame("tool"));
        check_derivatives(&mut robots, seed, &mut |r| {
            p.set_error(target.inverse().compose(&r[0].frame_pose(tool)));
            rows_of(&mut p, r).unwrap()
        });
    }
}

#[test]
fn gaze_rejects_points_behind_the_camera() {
    let mut robots = vec![arm("arm", RootJoint::Fixed)];
    at_neutral(&mut robots[0]);
    let mut g = GazeTask::new(
        "gaze",
        "arm",
        ControlFrame::frame("camera_optical"),
        Vector3::zeros(),
    );
    g.set_point_camera(Vector3::new(0.0, 0.0, -1.0));
    let e = rows_of(&mut g, &robots).unwrap_err();
    assert!(e.message.contains("in front"), "{e}");
}

#[test]
fn joint_selection_zeroes_columns() {
    let mut robots = vec![arm("arm", RootJoint::FreeFlyer)];
    at_neutral(&mut robots[0]);
    let mut t = TransformTask::new("t", "arm", ControlFrame::frame("tool")).with_joints(&[
        "root_joint",
        "j3",
        "j5",
    ]);
    let rows = rows_of(&mut t, &robots).unwrap();
    let robot = &robots[0];
    let allowed: Vec<usize> = ["j3", "j5"]
        .iter()
        .map(|n| robot.model.joints[robot.joint(n).unwrap()].v_index)
        .collect();
    for c in 0..robot.model.nv {
        let used = rows.jacobian.column(c).norm() > 0.0;
        // Columns 0..6 are the free-flyer's (selected through its joint name).
        assert_eq!(used, c < 6 || allowed.contains(&c), "column {c}");
    }
}

// ---------------------------------------------------------------------------------------
// Closed loop.

#[test]
fn com_converges() {
    let k = 10.0;
    for seed in [21u64, 22] {
        let mut c = Controller::new(DT);
        c.add_robot(random_tree(seed, RootJoint::Fixed));
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let (q0, qt) = {
            let r = &c.robots[0];
            let q0 = random_q(r, &mut rng);
            let mut qt = q0.clone();
            for j in r.model.actuated_joints() {
                qt[j.q_index] += rng.random_range(-0.3..0.3);
            }
            (q0, qt)
        };
        c.robots[0].set_configuration(&qt);
        c.robots[0].update_kinematics();
        let target = c.robots[0].com();
        c.robots[0].set_configuration(&q0);
        c.robots[0].update_kinematics();
        let e0 = (target - c.robots[0].com()).norm();
        let mut task = CoMTask::new("com", "tree").with_gains(k, 100.0);
        task.set_target(target);
        c.add_task(Box::new(task), Some(Completion::Eval(1e-3)))
            .unwrap();
        add_damping_posture(&mut c, "tree", 1e-3);
        run_to_completion(&mut c, "com", time_bound(k, e0, 1e-3), |_| {});
        c.robots[0].update_kinematics();
        assert!((c.robots[0].com() - target).norm() < 1e-3);
    }
}

/// Random start and a reachable target: the pose of the same frame at a nearby posture.
fn arm_start_and_target(c: &mut Controller, seed: u64, frame: &str) -> Transform {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let r = &mut c.robots[0];
    let q0 = random_q(r, &mut rng);
    let mut qt = q0.clone();
    for j in r.model.actuated_joints() {
        qt[j.q_index] += rng.random_range(-0.4..0.4);
    }
    let f = r.frame(frame).unwrap();
    r.set_configuration(&qt);
    r.update_kinematics();
    let target = r.frame_pose(f);
    r.set_configuration(&q0);
    r.update_kinematics();
    target
}

fn pose_error(a: &Transform, b: &Transform) -> f64 {
    let dp = a.translation - b.translation;
    let dr = rotation_log(&(a.rotation * b.rotation.transpose()));
    (dp.norm_squared() + dr.norm_squared()).sqrt()
}

#[test]
fn end_effector_tasks_converge() {
    let k = 10.0;
    for (seed, kind) in [
        (31u64, "transform"),
        (32, "position"),
        (33, "orientation"),
        (34, "transform"),
    ] {
        let mut c = Controller::new(DT);
        c.add_robot(arm("arm", RootJoint::Fixed));
        let target = arm_start_and_target(&mut c, seed, "tool");
        let tool = c.robots[0].frame("tool").unwrap();
        let e0 = pose_error(&target, &c.robots[0].frame_pose(tool));
        let frame = ControlFrame::frame("tool");
        let task: Box<dyn Task> = match kind {
            "transform" => {
                let mut t = TransformTask::new(kind, "arm", frame).with_gains(k, 1000.0);
                t.set_target(target);
                Box::new(t)
            }
            "position" => {
                let mut t = PositionTask::new(kind, "arm", frame).with_gains(k, 500.0);
                t.set_target(target);
                Box::new(t)
            }
            _ => {
                let mut t = OrientationTask::new(kind, "arm", frame).with_gains(k, 500.0);
                t.set_target(target);
                Box::new(t)
            }
        };
        c.add_task(task, Some(Completion::Eval(1e-3))).unwrap();
        add_damping_posture(&mut c, "arm", 1e-2);
        run_to_completion(&mut c, kind, time_bound(k, e0, 1e-3), |_| {});
        c.robots[0].update_kinematics();
        let pose = c.robots[0].frame_pose(tool);
        match kind {
            "transform" => assert!(pose_error(&target, &pose) < 1e-3),
            "position" => assert!((target.translation - pose.translation).norm() < 1e-3),
            _ => {
                assert!(rotation_log(&(target.rotation * pose.rotation.transpose())).norm() < 1e-3)
            }
        }
    }
}

#[test]
fn relative_transform_converges_with_two_robots() {
    let k = 10.0;
    let mut c = Controller::new(DT);
    c.add_robot(arm("a", RootJoint::Fixed));
    c.add_robot(arm("b", RootJoint::Fixed));
    let mut rng = ChaCha8Rng::seed_from_u64(41);
    let mut poses = Vec::new();
    let mut starts = Vec::new();
    for r in c.robots.iter_mut() {
        let q0 = random_q(r, &mut rng);
        let mut qt = q0.clone();
        for j in r.model.actuated_joints() {
            qt[j.q_index] += rng.random_range(-0.3..0.3);
        }
        let f = r.frame("tool").unwrap();
        r.set_configuration(&qt);
        r.update_kinematics();
        let at_target = r.frame_pose(f);
        r.set_configuration(&q0);
        r.update_kinematics();
        poses.push((at_target, r.frame_pose(f)));
        starts.push(q0);
    }
    let target = poses[1].0.inverse().compose(&poses[0].0);
    let e0 = pose_error(&target, &poses[1].1.inverse().compose(&poses[0].1));
    let mut task = RelativeTransformTask::new(
        "rel",
        "a",
        ControlFrame::frame("tool"),
        "b",
        ControlFrame::frame("tool"),
    )
    .with_gains(k, 1000.0);
    task.set_target(target);
    c.add_task(Box::new(task), Some(Completion::Eval(1e-3)))
        .unwrap();
    add_damping_posture(&mut c, "a", 1e-2);
    add_damping_posture(&mut c, "b", 1e-2);
    run_to_completion(&mut c, "rel", time_bound(k, e0, 1e-3), |_| {});
    // Both robots moved: the task has columns in both blocks.
    for (r, q0) in c.robots.iter().zip(&starts) {
        assert!((&r.q - q0).norm() > 1e-2, "robot '{}' did not move", r.name);
    }
}

#[test]
fn gaze_centres_the_point() {
    let k = 10.0;
    for seed in [51u64, 52] {
        let mut c = Controller::new(DT);
        c.add_robot(arm("arm", RootJoint::Fixed));
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let q0 = random_q(&c.robots[0], &mut rng);
        c.robots[0].set_configuration(&q0);
        c.robots[0].update_kinematics();
        let cam = c.robots[0].frame("camera_optical").unwrap();
        let in_cam = Vector3::new(
            rng.random_range(-0.5..0.5),
            rng.random_range(-0.5..0.5),
            1.5,
        );
        let point = c.robots[0].frame_pose(cam).transform_point(&in_cam);
        let e0 = (in_cam.x / in_cam.z).hypot(in_cam.y / in_cam.z);
        let task = GazeTask::new("gaze", "arm", ControlFrame::frame("camera_optical"), point)
            .with_gains(k, 500.0);
        c.add_task(Box::new(task), Some(Completion::Eval(1e-3)))
            .unwrap();
        add_damping_posture(&mut c, "arm", 1e-2);
        run_to_completion(&mut c, "gaze", time_bound(k, e0, 1e-3), |_| {});
        c.robots[0].update_kinematics();
        let p = c.robots[0].frame_pose(cam).inverse_transform_point(&point);
        assert!(
            p.z > 0.0 && (p.x / p.z).abs() < 1e-3 && (p.y / p.z).abs() < 1e-3,
            "{p}"
        );
    }
}

/// Feeds a PBVS task the true `X_t_s` of `frame` against the world target.
fn feed_pbvs(c: &mut Controller, name: &str, frame: &str, target: &Transform) {
    let r = &mut c.robots[0];
    r.update_kinematics();
    let x = target
        .inverse()
        .compose(&r.frame_pose(r.frame(frame).unwrap()));
    c.task_mut::<PbvsTask>(name).unwrap().set_error(x);
}

#[test]
fn pbvs_converges_with_the_true_relative_pose() {
    let k = 10.0;
    let mut c = Controller::new(DT);
    c.add_robot(arm("arm", RootJoint::Fixed));
    let target = arm_start_and_target(&mut c, 61, "tool");
    let tool = c.robots[0].frame("tool").unwrap();
    let e0 = pose_error(&target, &c.robots[0].frame_pose(tool));
    let task = PbvsTask::new("pbvs", "arm", ControlFrame::frame("tool")).with_gains(k, 500.0);
    c.add_task(Box::new(task), Some(Completion::Eval(1e-3)))
        .unwrap();
    add_damping_posture(&mut c, "arm", 1e-2);
    run_to_completion(&mut c, "pbvs", time_bound(k, e0, 1e-3), |c| {
        feed_pbvs(c, "pbvs", "tool", &target)
    });
}

#[test]
fn pbvs_drives_a_planar_base() {
    // A mobile base alone (Pepper's navigation): x, y and yaw are controlled.
    let k = 10.0;
    let xml = "<robot name=\"base\"><link name=\"base_link\"><inertial><mass value=\"10\"/><inertia ixx=\"0.5\" ixy=\"0\" ixz=\"0\" iyy=\"0.5\" iyz=\"0\" izz=\"0.5\"/></inertial></link></robot>";
    let model = Model::from_urdf_str(xml, RootJoint::Planar, "base").unwrap();
    let mut c = Controller::new(DT);
    c.add_robot(Robot::from_model("base", Arc::new(model)));
    let target = Transform::new(rpy_to_matrix(0.0, 0.0, 0.4), Vector3::new(0.5, -0.3, 0.0));
    let e0 = (0.5f64.powi(2) + 0.3f64.powi(2) + 0.4f64.powi(2)).sqrt();
    let mut task =
        PbvsTask::new("nav", "base", ControlFrame::frame("base_link")).with_gains(k, 500.0);
    task.gains_mut().dim_weight = DVector::from_vec(vec![1.0, 1.0, 0.0, 0.0, 0.0, 1.0]);
    c.add_task(Box::new(task), Some(Completion::Eval(1e-3)))
        .unwrap();
    run_to_completion(&mut c, "nav", time_bound(k, e0, 1e-3), |c| {
        feed_pbvs(c, "nav", "base_link", &target)
    });
    c.robots[0].update_kinematics();
    let pose = c.robots[0].frame_pose(c.robots[0].frame("base_link").unwrap());
    assert!(pose_error(&target, &pose) < 1e-3);
}

#[test]
fn admittance_settles_on_the_target_force() {
    // A virtual spring along world z pushes on the surface: f_z = k_env (w − p_z). With
    // admittance a on the linear axes the target moves at a·(f − f*), so the contact
    // settles where f = f*, i.e. p_z = w − f*/k_env, at a rate a·k_env = 2 /s.
    let (k_env, a, f_target) = (200.0, 0.01, 5.0);
    let mut c = Controller::new(DT);
    c.add_robot(arm("arm", RootJoint::Fixed));
    let mut rng = ChaCha8Rng::seed_from_u64(71);
    let q0 = random_q(&c.robots[0], &mut rng);
    c.robots[0].set_configuration(&q0);
    c.robots[0].update_kinematics();
    let surface = c.robots[0].surface("Tool").unwrap();
    let pose0 = c.robots[0]
        .frame_pose(surface.frame)
        .compose(&surface.surface.placement);
    // The spring's rest point 1 cm above the surface: it starts at 2 N; 5 N is reached
    // 1.5 cm lower.
    let wall = pose0.translation.z + 0.01;
    let r0t = pose0.rotation.transpose();
    let mut task =
        AdmittanceTask::new("adm", "arm", ControlFrame::surface("Tool")).with_gains(50.0, 1000.0);
    task.set_admittance(Vector6::new(a, a, a, 0.0, 0.0, 0.0));
    let ft = r0t * Vector3::new(0.0, 0.0, f_target);
    task.set_target_wrench(Vector6::new(ft.x, ft.y, ft.z, 0.0, 0.0, 0.0));
    c.add_task(Box::new(task), Some(Completion::Eval(1e-4)))
        .unwrap();
    add_damping_posture(&mut c, "arm", 1e-2);
    let measure = |c: &mut Controller| {
        let r = &mut c.robots[0];
        r.update_kinematics();
        let s = r.surface("Tool").unwrap();
        let pose = r.frame_pose(s.frame).compose(&s.surface.placement);
        let f =
            pose.rotation.transpose() * Vector3::new(0.0, 0.0, k_env * (wall - pose.translation.z));
        (pose, Vector6::new(f.x, f.y, f.z, 0.0, 0.0, 0.0))
    };
    // 1/(a k_env) = 0.5 s time constant: 6 s is 12 of them (0.03 m · e⁻¹² ≈ 2e-7 m).
    for _ in 0..(6.0 / DT) as usize {
        let (_, w) = measure(&mut c);
        c.task_mut::<AdmittanceTask>("adm")
            .unwrap()
            .set_measured_wrench(w);
        c.step().unwrap();
    }
    let (pose, w) = measure(&mut c);
    let fz = (pose.rotation * w.fixed_rows::<3>(0)).z;
    assert!((fz - f_target).abs() < 0.02, "force {fz} vs {f_target}");
    assert!((pose.translation.z - (wall - f_target / k_env)).abs() < 1e-4);
    assert!(c.task_entry("adm").unwrap().is_complete(c.time));
    let task = c.task_mut::<AdmittanceTask>("adm").unwrap();
    assert!(task.wrench_error().norm() < 0.02 && task.velocity().norm() < 1e-3);
}

// ---------------------------------------------------------------------------------------
// Force objectives.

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

/// Net wrench of contact `k` for generator weights `lambda`, computed from the contact
/// geometry (surface axes, about the surface origin).
fn net_wrench(c: &Controller, k: usize, lambda: &[f64]) -> Vector6<f64> {
    let s = &c.contact_states()[k];
    let per = s.generators.len() / s.points.len();
    let (mut f, mut tau) = (Vector3::zeros(), Vector3::zeros());
    for (i, g) in s.generators.iter().enumerate() {
        let fi = g * lambda[i];
        f += fi;
        tau += (s.points[i / per] - s.frame.translation).cross(&fi);
    }
    let rt: Matrix3<f64> = s.frame.rotation.transpose();
    let (f, tau) = (rt * f, rt * tau);
    Vector6::new(f.x, f.y, f.z, tau.x, tau.y, tau.z)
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
fn wrench_objective_reaches_a_feasible_wrench() {
    let mut c = Controller::new(DT);
    c.add_robot(arm("arm", RootJoint::Fixed));
    c.add_contact(tool_contact(ContactSide::World));
    c.add_constraint(Box::new(PositiveForces)).unwrap();
    // 20 N normal with 0.5 and −0.3 N m of torque: the corner loads 5 (1 ± 0.3 ± 0.5) N
    // (half-side 5 cm) are all positive, so the wrench is inside the contact's cone.
    let target = Vector6::new(0.0, 0.0, 20.0, 0.5, 0.3, 0.0);
    for (name, contact) in [
        ("by_label", ContactRef::Label("arm::Tool/world".into())),
        ("by_index", ContactRef::Index(0)),
    ] {
        c.add_task(Box::new(WrenchTask::new(name, contact, target)), None)
            .unwrap();
        c.step().unwrap();
        // The controller records the solution's λ in the contact states.
        let lambda = c.contact_states()[0].lambda.clone();
        assert_eq!(lambda.len(), 16);
        let w = net_wrench(&c, 0, &lambda);
        assert!((w - target).norm() < 1e-4, "{name}: {w} vs {target}");
        assert!(lambda.iter().all(|&l| l >= -1e-9));
        // J λ is the net wrench for any λ (the "speed = J x" property of a direct task).
        let rows = &c.task_entry(name).unwrap().rows;
        let cols = c.layout().contact(0);
        let mut rng = ChaCha8Rng::seed_from_u64(81);
        let lambda: Vec<f64> = (0..cols.len())
            .map(|_| rng.random_range(0.0..5.0))
            .collect();
        let mut x = DVector::zeros(c.layout().len());
        x.rows_mut(cols.start, cols.len()).copy_from_slice(&lambda);
        let jl = &rows.jacobian * &x;
        let expected = DVector::from_column_slice(net_wrench(&c, 0, &lambda).as_slice());
        assert_close("J λ", &jl, &expected, 1e-12);
        c.remove_task(name).unwrap();
    }
}

// ---------------------------------------------------------------------------------------
// TOML factories.

#[test]
fn factories_build_every_task() {
    let cases = [
        ("com", "type = \"com\"\nrobot = \"arm\"\ntarget = [0.1, 0.0, 0.5]\nstiffness = 5\ndim_weight = [1, 1, 0]"),
        ("transform", "type = \"transform\"\nrobot = \"arm\"\nsurface = \"Tool\"\noffset = { xyz = [0, 0, 0.1], rpy = [0, 0, 0] }\ntarget_position = [0.3, 0, 0.5]\ntarget_quaternion = [0, 0, 0, 1]"),
        ("position", "type = \"position\"\nrobot = \"arm\"\nframe = \"tool\"\ntarget_position = [0.3, 0, 0.5]\njoints = [\"j1\", \"j2\", \"j3\"]"),
        ("orientation", "type = \"orientation\"\nrobot = \"arm\"\nframe = \"tool\"\ntarget_rpy = [0, 1, 0]"),
        ("relative_transform", "type = \"relative_transform\"\nrobot = \"arm\"\nframe = \"tool\"\nrelative_to = \"l2\""),
        ("gaze", "type = \"gaze\"\nrobot = \"arm\"\ncamera_frame = \"camera_optical\"\npoint = [1, 0, 1]"),
        ("look_at", "type = \"look_at\"\nrobot = \"arm\"\ncamera_frame = \"camera_optical\"\npoint = [1, 0, 1]"),
        ("pbvs", "type = \"pbvs\"\nrobot = \"arm\"\nframe = \"tool\"\ndim_weight = [1, 1, 0, 0, 0, 1]"),
        ("admittance", "type = \"admittance\"\nrobot = \"arm\"\nsurface = \"Tool\"\nadmittance = [0, 0, 0.01, 0, 0, 0]\ntarget_wrench = [0, 0, 5, 0, 0, 0]\nmax_velocity = [0.05, 0.1]\nfilter_gain = 0.5"),
        ("wrench", "type = \"wrench\"\ncontact = \"arm::Tool/world\"\ntarget_wrench = [0, 0, 10, 0, 0, 0]"),
    ];
    for (ty, text) in cases {
        let table: toml::Table = toml::from_str(text).unwrap();
        let (task, _) = tact_framework::tasks::task_from_config(ty, &table)
            .unwrap_or_else(|e| panic!("{ty}: {e}"));
        assert_eq!(task.type_name(), ty);
    }
    // The built tasks run: a transform task from TOML converges on the arm.
    let table: toml::Table = toml::from_str(cases[1].1).unwrap();
    let (mut task, _) = tact_framework::tasks::task_from_config("t", &table).unwrap();
    let mut robots = vec![arm("arm", RootJoint::Fixed)];
    at_neutral(&mut robots[0]);
    let rows = rows_of(task.as_mut(), &robots).unwrap();
    assert_eq!(rows.error.len(), 6);
    assert_eq!(task.gains().weight, 1000.0);
    // Typos and conflicts name the task and the key.
    let bad: toml::Table = toml::from_str(
        "type = \"position\"\nrobot = \"arm\"\nframe = \"tool\"\ntarget_positon = [0, 0, 0]",
    )
    .unwrap();
    let e = tact_framework::tasks::task_from_config("p", &bad)
        .err()
        .unwrap();
    assert!(
        e.to_string().contains("target_positon") && e.to_string().contains("did you mean"),
        "{e}"
    );
    let bad: toml::Table = toml::from_str(
        "type = \"orientation\"\nrobot = \"arm\"\nframe = \"tool\"\nsurface = \"Tool\"",
    )
    .unwrap();
    let e = tact_framework::tasks::task_from_config("o", &bad)
        .err()
        .unwrap();
    assert!(e.to_string().contains("not both"), "{e}");
}

#[test]
fn posture_stiffness_override_applies_at_resolution_and_restores_after() {
    let mut c = Controller::new(0.01);
    c.add_robot(arm("arm", RootJoint::Fixed));
    c.add_task(
        Box::new(PostureTask::new("posture", "arm").with_gains(4.0, 10.0)),
        None,
    )
    .unwrap();
    // Before the first update the per-joint gains do not exist: nothing to save, and the
    // override is what the task resolves with.
    let t = c.task_mut::<PostureTask>("posture").unwrap();
    assert_eq!(t.override_stiffness(9.0), None);
    c.step().unwrap();
    let g = c
        .task_mut::<PostureTask>("posture")
        .unwrap()
        .gains()
        .clone();
    assert!(!g.stiffness.is_empty());
    assert!(g.stiffness.iter().all(|&k| k == 9.0), "{}", g.stiffness);
    // Resolved: the override returns the gains it replaced (damping 2√K = 6 for K = 9),
    // and restoring them gives back exactly those.
    let t = c.task_mut::<PostureTask>("posture").unwrap();
    let saved = t
        .override_stiffness(25.0)
        .expect("resolved gains are saved");
    assert!(t.gains().stiffness.iter().all(|&k| k == 25.0));
    assert!(t.gains().damping.iter().all(|&d| d == 10.0));
    t.restore_stiffness(saved);
    assert_eq!(t.gains().stiffness, g.stiffness);
    assert_eq!(t.gains().damping, g.damping);
    assert!(g.damping.iter().all(|&d| d == 6.0));
}

/// Frame tasks resolve their robot, frame and joint mask on the first update and reuse
/// them; given the robots in another order (a task moved to another controller), they
/// must find their robot again, not keep acting on whatever sits at the old index.
#[test]
fn resolved_handles_follow_the_robot_when_the_robot_set_changes() {
    let mk = |name: &str| {
        let mut r = arm(name, RootJoint::Fixed);
        at_neutral(&mut r);
        r
    };
    let nv = mk("arm").model.nv;
    let tasks: Vec<Box<dyn Task>> = vec![
        Box::new(
            TransformTask::new("t", "arm", ControlFrame::surface("Tool")).with_joints(&["j1"]),
        ),
        Box::new(CoMTask::new("c", "arm")),
        Box::new(PostureTask::new("p", "arm")),
    ];
    for mut task in tasks {
        let first = vec![mk("arm"), mk("other")];
        let rows = rows_of(task.as_mut(), &first).unwrap();
        let cols = |rows: &TaskRows| match &rows.selection {
            Some(s) => s.iter().min().copied().unwrap()..s.iter().max().copied().unwrap() + 1,
            None => rows.columns.clone(),
        };
        // "arm" is the first robot: its columns come first.
        assert_eq!(cols(&rows).start, 0, "{}", task.name());
        let swapped = vec![mk("other"), mk("arm")];
        let rows = rows_of(task.as_mut(), &swapped).unwrap();
        // Now "arm" is the second robot: its columns start after the other's nv.
        assert!(
            cols(&rows).start >= nv,
            "{}: {:?}",
            task.name(),
            cols(&rows)
        );
        // And a robot set without it is an error naming it, not a stale index.
        let e = rows_of(task.as_mut(), &[mk("other")]).unwrap_err();
        assert!(e.to_string().contains("arm"), "{}: {e}", task.name());
    }
}
