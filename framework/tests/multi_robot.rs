//! Two robots in one QP: Pepper's hand in contact with a human's forearm.
//!
//! The robots are the real URDFs of the bundled robot plugins, loaded by path (the framework
//! cannot depend on the robot crates); the two contact surfaces are added by hand, placed so
//! that they coincide at the start (Pepper's palm under the human's forearm).

use nalgebra::{DMatrix, DVector, Matrix3, Point2, Rotation3, Vector3, Vector6};
use std::sync::Arc;
use tact_framework::constraints::{ContactConstraint, DynamicsConstraint};
use tact_framework::contact::Contact;
use tact_framework::controller::Controller;
use tact_framework::robot::{Robot, RobotSurface, Surface};
use tact_framework::spatial::{rotation_log, Transform};
use tact_framework::tasks::PostureTask;
use tact_framework::{Model, RootJoint};

/// A URDF of the robot plugins, by path from this crate.
fn plugin_urdf(robot: &str) -> String {
    let path = format!(
        "{}/../plugins/robots/{robot}/urdf/{robot}.urdf",
        env!("CARGO_MANIFEST_DIR")
    );
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"))
}

/// Sets joints by name in a configuration.
fn set_joints(r: &Robot, q: &mut DVector<f64>, joints: &[(&str, f64)]) {
    for (name, value) in joints {
        let b = r.joint(name).unwrap_or_else(|| panic!("no joint {name}"));
        q[r.model.joints[b].q_index] = *value;
    }
}

/// Adds a surface to a bare robot.
fn add_surface(r: &mut Robot, name: &str, link: &str, placement: Transform, hx: f64, hy: f64) {
    let frame = r.frame(link).unwrap();
    r.surfaces.push(RobotSurface {
        surface: Surface {
            name: name.into(),
            link: link.into(),
            placement,
            polygon: vec![
                Point2::new(-hx, -hy),
                Point2::new(hx, -hy),
                Point2::new(hx, hy),
                Point2::new(-hx, hy),
            ],
        },
        frame,
    });
}

/// World pose of a surface (kinematics fresh).
fn surface_pose(r: &Robot, name: &str) -> Transform {
    let s = r.surface(name).unwrap();
    r.frame_pose(s.frame).compose(&s.surface.placement)
}

/// Pepper (fixed base, right arm reaching forward) with a `RightHand` surface, and the human
/// (fixed, standing in front of Pepper facing it, left forearm forward) with a
/// `LeftForearm` surface, the two surfaces coinciding: normal pointing down, out of the
/// forearm's underside and into Pepper's palm.
fn pepper_and_human() -> (Robot, Robot) {
    let model = Model::from_urdf_str(&plugin_urdf("pepper"), RootJoint::Fixed, "pepper").unwrap();
    let mut pepper = Robot::from_model("pepper", Arc::new(model));
    let mut q = pepper.q.clone();
    // The pepper module's stance, with the right arm raised forward.
    set_joints(
        &pepper,
        &mut q,
        &[
            ("HeadPitch", -0.2),
            ("LShoulderPitch", 1.56),
            ("LShoulderRoll", 0.14),
            ("LElbowYaw", -1.7),
            ("LElbowRoll", -0.3),
            ("RShoulderPitch", 0.5),
            ("RShoulderRoll", -0.2),
            ("RElbowYaw", 1.2),
            ("RElbowRoll", 0.6),
            ("RHand", 0.5),
        ],
    );
    pepper.set_configuration(&q);
    pepper.update_kinematics();
    // The contact frame: 5 cm along the wrist's axis, z down (world), x forward.
    let wrist = pepper.frame("r_wrist").unwrap();
    let xw = pepper.frame_pose(wrist);
    let contact = Transform::new(
        Matrix3::from_diagonal(&Vector3::new(1.0, -1.0, -1.0)),
        xw.transform_point(&Vector3::new(0.05, 0.0, 0.0)),
    );
    add_surface(
        &mut pepper,
        "RightHand",
        "r_wrist",
        xw.inverse().compose(&contact),
        0.025,
        0.03,
    );

    // The human with its forearm forward, first at the origin to find where the forearm is.
    let human_joints = [("LArm_2", -1.2), ("LForearm_0", -0.6), ("LArm_0", 0.2)];
    let forearm_point = Vector3::new(0.01, 0.12, 0.0);
    let urdf = plugin_urdf("human");
    let probe = {
        let model = Model::from_urdf_str(&urdf, RootJoint::Fixed, "human").unwrap();
        let mut h = Robot::from_model("human", Arc::new(model));
        let mut q = h.q.clone();
        set_joints(&h, &mut q, &human_joints);
        h.set_configuration(&q);
        h.update_kinematics();
        h.frame_pose(h.frame("LForearmLink").unwrap())
            .transform_point(&forearm_point)
    };
    // Turned to face Pepper (yaw π) and placed so that the forearm point is the contact point.
    let yaw = Rotation3::from_axis_angle(&Vector3::z_axis(), std::f64::consts::PI);
    let t = contact.translation - yaw * probe;
    let anchored = urdf.replacen(
        "<parent link=\"base_link\"/>\n    <child link=\"HipsLink\"/>\n    <origin xyz=\"0 0 0\" rpy=\"0 0 0\"/>",
        &format!(
            "<parent link=\"base_link\"/>\n    <child link=\"HipsLink\"/>\n    <origin xyz=\"{} {} {}\" rpy=\"0 0 {}\"/>",
            t.x,
            t.y,
            t.z,
            std::f64::consts::PI
        ),
        1,
    );
    assert_ne!(
        anchored, urdf,
        "the human URDF's base joint changed: update the anchor"
    );
    let model = Model::from_urdf_str(&anchored, RootJoint::Fixed, "human").unwrap();
    let mut human = Robot::from_model("human", Arc::new(model));
    let mut q = human.q.clone();
    set_joints(&human, &mut q, &human_joints);
    human.set_configuration(&q);
    human.update_kinematics();
    let forearm = human.frame("LForearmLink").unwrap();
    let xf = human.frame_pose(forearm);
    assert!((xf.transform_point(&forearm_point) - contact.translation).norm() < 1e-12);
    add_surface(
        &mut human,
        "LeftForearm",
        "LForearmLink",
        xf.inverse().compose(&contact),
        0.05,
        0.03,
    );
    (pepper, human)
}

/// The relative pose of Pepper's hand in the human's forearm surface frame.
fn relative_pose(c: &mut Controller) -> Transform {
    for r in &mut c.robots {
        r.update_kinematics();
    }
    surface_pose(&c.robots[0], "RightHand")
        .inverse()
        .compose(&surface_pose(&c.robots[1], "LeftForearm"))
}

/// A controller with both robots, the hand–forearm contact and posture tasks: the human's
/// moves its arm, Pepper's (low weight) only resolves Pepper's redundancy.
fn coupled(dt: f64, generators: usize) -> Controller {
    let (pepper, human) = pepper_and_human();
    let mut c = Controller::new(dt);
    c.add_robot(pepper);
    c.add_robot(human);
    c.add_contact(
        Contact::between("pepper", "RightHand", "human", "LeftForearm").with_generators(generators),
    );
    c.add_constraint(Box::new(ContactConstraint::new("contacts")))
        .unwrap();
    c.add_task(
        Box::new(PostureTask::new("pepper_posture", "pepper").with_gains(1.0, 1.0)),
        None,
    )
    .unwrap();
    c.add_task(
        Box::new(PostureTask::new("human_posture", "human").with_gains(5.0, 10.0)),
        None,
    )
    .unwrap();
    c
}

/// Retargets the human's shoulder and elbow (after the first step resolved the targets).
fn move_human_arm(c: &mut Controller) {
    c.task_mut::<PostureTask>("human_posture")
        .unwrap()
        .set_targets(&[("LArm_1".into(), 0.35), ("LForearm_0".into(), -0.3)]);
}

#[test]
fn contact_couples_the_two_robots_kinematically() {
    let dt = 0.005;
    let mut c = coupled(dt, 0);
    c.step().unwrap();
    let start = relative_pose(&mut c);
    let hand0 = surface_pose(&c.robots[0], "RightHand").translation;
    move_human_arm(&mut c);
    let (mut worst_t, mut worst_r) = (0.0f64, 0.0f64);
    // 2 s.
    for step in 0..400 {
        c.step().unwrap_or_else(|e| panic!("step {step}: {e}"));
        let now = relative_pose(&mut c);
        worst_t = worst_t.max((now.translation - start.translation).norm());
        worst_r = worst_r.max(rotation_log(&(now.rotation * start.rotation.transpose())).norm());
    }
    // The brief's bound: the relative pose holds to 1e-6 (m and rad) over the 2 s.
    assert!(
        worst_t < 1e-6 && worst_r < 1e-6,
        "relative pose drifted {worst_t:e} m, {worst_r:e} rad"
    );
    // The human's task moved its arm and Pepper's hand followed it.
    let h = &c.robots[1];
    let arm = h.q[h.model.joints[h.joint("LArm_1").unwrap()].q_index];
    assert!(arm > 0.2, "human shoulder at {arm}");
    let moved = (surface_pose(&c.robots[0], "RightHand").translation - hand0).norm();
    assert!(moved > 0.02, "Pepper's hand moved {moved} m");
}

/// RNEA torques `M a + c` of a robot at configuration `q`, velocity `v`.
fn rnea(r: &Robot, q: &DVector<f64>, v: &DVector<f64>, a: &DVector<f64>) -> DVector<f64> {
    let mut data = tact_framework::dynamics::Data::new(&r.model);
    tact_framework::dynamics::rnea(&r.model, &mut data, q, v, a).clone()
}

/// 6 × nv Jacobian of a world point attached to `frame`, at the robot's current kinematics.
fn point_jacobian6(r: &Robot, frame: usize, point: &Vector3<f64>) -> DMatrix<f64> {
    let offset = Transform::from_translation(r.frame_pose(frame).inverse_transform_point(point));
    let mut j = DMatrix::zeros(6, r.model.nv);
    r.point_jacobian(frame, &offset, &mut j);
    j
}

/// The wrench `w` (about `point`, world axes) with `residual = sign · Jᵀ w`, least squares.
fn wrench_from(residual: &DVector<f64>, j: &DMatrix<f64>, sign: f64) -> Vector6<f64> {
    let jt = j.transpose();
    let w = jt.svd(true, true).solve(&(residual * sign), 1e-12).unwrap();
    Vector6::from_iterator(w.iter().copied())
}

#[test]
fn interaction_force_obeys_newtons_third_law() {
    let dt = 0.005;
    let mut c = coupled(dt, 4);
    c.add_constraint(Box::new(DynamicsConstraint::new(
        "pepper_dynamics",
        "pepper",
    )))
    .unwrap();
    // A weak human (20 % of its effort limits): some of its arm joints saturate and Pepper
    // carries part of the forearm, so the contact force is not zero. (At 40 % the human
    // holds its arm alone and the minimum-norm force is zero; below ~10 % the two arms
    // cannot hold together with a contact that only pushes, and the QP is infeasible.)
    c.add_constraint(Box::new(
        DynamicsConstraint::new("human_dynamics", "human").with_torque_scale(0.2),
    ))
    .unwrap();
    // Both robots leave their joint ranges in this run (the weak torso sags past ±0.65 rad
    // at step ~260, the falling hand spins past 12.56 rad/s at ~317, Pepper's HipRoll past
    // its speed limit at ~266; with joint-limit rows the QP is infeasible there), which the
    // controller's guard refuses. This test is about the contact wrench only, and the force
    // appears once the arm joints saturate, after step 300: the limits are lifted here.
    for r in &mut c.robots {
        for j in Arc::make_mut(&mut r.model).joints.iter_mut().skip(1) {
            j.lower = f64::NEG_INFINITY;
            j.upper = f64::INFINITY;
            j.velocity_limit = f64::INFINITY;
        }
    }
    c.step().unwrap();
    move_human_arm(&mut c);
    let mut largest = 0.0f64;
    let (mut worst_pair, mut worst_state) = (0.0f64, 0.0f64);
    for step in 0..400 {
        let before: Vec<(DVector<f64>, DVector<f64>)> = c
            .robots
            .iter()
            .map(|r| (r.q.clone(), r.v.clone()))
            .collect();
        c.step().unwrap_or_else(|e| panic!("step {step}: {e}"));
        let s = c.contact_states()[0].clone();
        let wrench = s.wrench();
        largest = largest.max(wrench.fixed_rows::<3>(0).norm());
        // Each robot's torques minus its free dynamics are the contact's generalised force:
        // −Jᵀ w on Pepper (first side), +Jᵀ w on the human (second side).
        let mut recovered = Vec::new();
        for (i, sign) in [(0usize, -1.0), (1, 1.0)] {
            let mut r = Robot::from_model(&c.robots[i].name, c.robots[i].model.clone());
            r.q = before[i].0.clone();
            r.v = before[i].1.clone();
            r.update_kinematics();
            let frame = if i == 0 {
                s.first.frame
            } else {
                s.second.unwrap().frame
            };
            let j = point_jacobian6(&r, frame, &s.frame.translation);
            let residual = &c.robots[i].tau - rnea(&r, &before[i].0, &before[i].1, &c.robots[i].a);
            recovered.push(wrench_from(&residual, &j, sign));
        }
        // Same wrench from both robots' torques (Newton's third law), and the one the contact
        // state reports; relative to the force scale, rounding of the least squares only.
        let scale = 1.0 + wrench.norm();
        worst_pair = worst_pair.max((recovered[0] - recovered[1]).norm() / scale);
        worst_state = worst_state.max((recovered[0] - wrench).norm() / scale);
        for r in &c.robots {
            for j in r.model.actuated_joints() {
                let limit = j.effort_limit * if r.name == "human" { 0.2 } else { 1.0 };
                let tau = r.tau[j.v_index];
                // Inequality rows hold to the solver's tolerance.
                assert!(
                    tau.abs() <= limit + 1e-7,
                    "step {step}: {} {} = {tau} > {limit}",
                    r.name,
                    j.name
                );
            }
        }
    }
    assert!(worst_pair < 1e-8, "third law violated by {worst_pair:e}");
    assert!(worst_state < 1e-8, "reported wrench off by {worst_state:e}");
    // Pepper did carry part of the forearm's weight.
    assert!(largest > 1.0, "largest contact force {largest} N");
}
