//! The contact, collision, dynamics and bounded-speed constraints on small models.

mod common;

use nalgebra::{DMatrix, DVector, Point2, Vector3, Vector6};
use proptest::prelude::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::sync::Arc;
use tact_framework::collision::{distance, Shape};
use tact_framework::constraints::{
    contact_kinematics, BoundedSpeedConstraint, CollisionConstraint, ContactConstraint,
    DynamicsConstraint, SpeedFrame,
};
use tact_framework::contact::{
    force_count, update_states, Contact, ContactKind, ContactSide, ContactState,
};
use tact_framework::controller::Controller;
use tact_framework::qp::layout::VariableLayout;
use tact_framework::qp::task::{Objective, QpContext, Task, TaskGains, TaskRows, UpdateError};
use tact_framework::robot::{Robot, RobotShape, RobotSurface, ShapeGeometry, Surface};
use tact_framework::spatial::{rotation_log, Transform};
use tact_framework::tasks::PostureTask;
use tact_framework::{Model, RootJoint};

// ---------------------------------------------------------------------------------------
// Helpers

/// A rectangle ±hx × ±hy, counter-clockwise.
fn rectangle(hx: f64, hy: f64) -> Vec<Point2<f64>> {
    vec![
        Point2::new(-hx, -hy),
        Point2::new(hx, -hy),
        Point2::new(hx, hy),
        Point2::new(-hx, hy),
    ]
}

/// Adds a surface to a bare robot.
fn add_surface(
    robot: &mut Robot,
    name: &str,
    link: &str,
    placement: Transform,
    polygon: Vec<Point2<f64>>,
) {
    let frame = robot
        .frame(link)
        .unwrap_or_else(|| panic!("no link {link}"));
    robot.surfaces.push(RobotSurface {
        surface: Surface {
            name: name.into(),
            link: link.into(),
            placement,
            polygon,
        },
        frame,
    });
}

/// Adds a collision shape to a bare robot.
fn add_shape(
    robot: &mut Robot,
    name: &str,
    link: &str,
    placement: Transform,
    geometry: ShapeGeometry,
) {
    let frame = robot
        .frame(link)
        .unwrap_or_else(|| panic!("no link {link}"));
    robot.shapes.push(RobotShape {
        name: name.into(),
        frame,
        placement,
        shape: Shape::new(name, &geometry).unwrap(),
    });
}

/// A copy of a robot's model, geometry and state, with fresh kinematics.
fn twin(r: &Robot) -> Robot {
    let mut t = Robot::from_model(&r.name, r.model.clone());
    t.surfaces = r.surfaces.clone();
    t.shapes = r.shapes.clone();
    t.q = r.q.clone();
    t.v = r.v.clone();
    t.update_kinematics();
    t
}

/// A copy at configuration `q` and velocity `v`, with fresh kinematics.
fn twin_at(r: &Robot, q: &DVector<f64>, v: &DVector<f64>) -> Robot {
    let mut t = twin(r);
    t.q = q.clone();
    t.v = v.clone();
    t.update_kinematics();
    t
}

/// Layout and contact states of `robots` (kinematics fresh).
fn contact_states(robots: &[Robot], contacts: &[Contact]) -> (VariableLayout, Vec<ContactState>) {
    let nv: Vec<usize> = robots.iter().map(|r| r.model.nv).collect();
    let forces: Vec<usize> = contacts
        .iter()
        .map(|c| force_count(c, robots).unwrap())
        .collect();
    let layout = VariableLayout::new(&nv, &forces);
    let mut states = Vec::new();
    update_states(contacts, robots, &layout, &mut states).unwrap();
    (layout, states)
}

/// A random tree robot.
fn random_robot(name: &str, seed: u64, joints: usize, root: RootJoint) -> Robot {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let xml = common::random_tree_urdf(&mut rng, joints, false, false);
    let model = Model::from_urdf_str(&xml, root, name).unwrap();
    Robot::from_model(name, Arc::new(model))
}

/// Inertial block of a link: a mass with a small diagonal inertia.
fn inertial(mass: f64, com: [f64; 3]) -> String {
    let i = 0.01 * mass;
    format!(
        "<inertial><origin xyz=\"{} {} {}\"/><mass value=\"{mass}\"/>\
         <inertia ixx=\"{i}\" ixy=\"0\" ixz=\"0\" iyy=\"{i}\" iyz=\"0\" izz=\"{i}\"/></inertial>",
        com[0], com[1], com[2]
    )
}

/// A revolute joint element.
fn revolute(
    name: &str,
    parent: &str,
    child: &str,
    xyz: [f64; 3],
    axis: [f64; 3],
    effort: f64,
) -> String {
    format!(
        "<joint name=\"{name}\" type=\"revolute\"><parent link=\"{parent}\"/><child link=\"{child}\"/>\
         <origin xyz=\"{} {} {}\"/><axis xyz=\"{} {} {}\"/>\
         <limit lower=\"-3\" upper=\"3\" effort=\"{effort}\" velocity=\"10\"/></joint>",
        xyz[0], xyz[1], xyz[2], axis[0], axis[1], axis[2]
    )
}

/// A one-legged free-flyer "walker": pelvis (root), a 3-joint pitch leg down to a foot with a
/// `Sole` surface (0.2 × 0.1 m, +z up into the foot), and a 2-joint arm.
fn walker(effort: f64) -> Robot {
    let mut s = String::from("<robot name=\"walker\">");
    s += &format!(
        "<link name=\"pelvis\">{}</link>",
        inertial(8.0, [0.0, 0.0, 0.1])
    );
    s += &format!(
        "<link name=\"thigh\">{}</link>",
        inertial(3.0, [0.0, 0.0, -0.2])
    );
    s += &format!(
        "<link name=\"shin\">{}</link>",
        inertial(2.0, [0.0, 0.0, -0.2])
    );
    s += &format!(
        "<link name=\"foot\">{}</link>",
        inertial(1.0, [0.03, 0.0, -0.03])
    );
    s += &format!(
        "<link name=\"upper_arm\">{}</link>",
        inertial(1.5, [0.0, 0.0, -0.15])
    );
    s += &format!(
        "<link name=\"forearm\">{}</link>",
        inertial(1.0, [0.0, 0.0, -0.12])
    );
    s += &revolute(
        "hip",
        "pelvis",
        "thigh",
        [0.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        effort,
    );
    s += &revolute(
        "knee",
        "thigh",
        "shin",
        [0.0, 0.0, -0.4],
        [0.0, 1.0, 0.0],
        effort,
    );
    s += &revolute(
        "ankle",
        "shin",
        "foot",
        [0.0, 0.0, -0.4],
        [0.0, 1.0, 0.0],
        effort,
    );
    s += &revolute(
        "shoulder",
        "pelvis",
        "upper_arm",
        [0.0, 0.15, 0.3],
        [0.0, 1.0, 0.0],
        effort,
    );
    s += &revolute(
        "elbow",
        "upper_arm",
        "forearm",
        [0.0, 0.0, -0.3],
        [0.0, 1.0, 0.0],
        effort,
    );
    s += "</robot>";
    let model = Model::from_urdf_str(&s, RootJoint::FreeFlyer, "walker").unwrap();
    let mut r = Robot::from_model("walker", Arc::new(model));
    add_surface(
        &mut r,
        "Sole",
        "foot",
        Transform::from_xyz_rpy([0.03, 0.0, -0.06], [0.0; 3]),
        rectangle(0.1, 0.05),
    );
    // Pelvis 0.86 m up: the sole at z = 0.
    let mut q = r.model.neutral();
    q[2] = 0.86;
    r.set_configuration(&q);
    r
}

/// A 3-joint arm (yaw, pitch, pitch; links along +x) on a base at `base` turned by `yaw`,
/// with `forearm` and `tip` links.
fn arm(name: &str, base: [f64; 3], yaw: f64) -> Robot {
    let mut s = format!("<robot name=\"{name}\"><link name=\"world\"/>");
    s += &format!("<link name=\"base\">{}</link>", inertial(1.0, [0.0; 3]));
    s += &format!(
        "<joint name=\"mount\" type=\"fixed\"><parent link=\"world\"/><child link=\"base\"/>\
         <origin xyz=\"{} {} {}\" rpy=\"0 0 {yaw}\"/></joint>",
        base[0], base[1], base[2]
    );
    s += &format!("<link name=\"turret\">{}</link>", inertial(0.5, [0.0; 3]));
    s += &format!(
        "<link name=\"upper\">{}</link>",
        inertial(1.0, [0.12, 0.0, 0.0])
    );
    s += &format!(
        "<link name=\"forearm\">{}</link>",
        inertial(0.8, [0.12, 0.0, 0.0])
    );
    s += &format!("<link name=\"tip\">{}</link>", inertial(0.2, [0.0; 3]));
    s += &revolute("yaw", "base", "turret", [0.0; 3], [0.0, 0.0, 1.0], 50.0);
    s += &revolute("pitch1", "turret", "upper", [0.0; 3], [0.0, 1.0, 0.0], 50.0);
    s += &revolute(
        "pitch2",
        "upper",
        "forearm",
        [0.25, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        50.0,
    );
    s += "<joint name=\"wrist\" type=\"fixed\"><parent link=\"forearm\"/><child link=\"tip\"/>\
          <origin xyz=\"0.25 0 0\"/></joint>";
    s += "</robot>";
    let model = Model::from_urdf_str(&s, RootJoint::Fixed, name).unwrap();
    Robot::from_model(name, Arc::new(model))
}

/// Drives a robot's root velocity (`[v; ω]`, base frame) towards a target: a direct
/// objective `q̈_root ≈ K (v* − v)` on the root columns.
struct RootVelocityTask {
    robot: String,
    target: [f64; 6],
    gains: TaskGains,
}

impl RootVelocityTask {
    fn new(robot: &str, target: [f64; 6]) -> Self {
        Self {
            robot: robot.into(),
            target,
            gains: TaskGains::new(6, 10.0, 100.0),
        }
    }
}

impl Task for RootVelocityTask {
    fn name(&self) -> &str {
        "root_velocity"
    }
    fn type_name(&self) -> &'static str {
        "root_velocity"
    }
    fn dim(&self) -> usize {
        6
    }
    fn gains(&self) -> &TaskGains {
        &self.gains
    }
    fn gains_mut(&mut self) -> &mut TaskGains {
        &mut self.gains
    }
    fn update(&mut self, ctx: &QpContext, rows: &mut TaskRows) -> Result<(), UpdateError> {
        let r = ctx.robot_index(&self.robot).unwrap();
        let start = ctx.layout.robot(r).start;
        let v = &ctx.robots[r].v;
        rows.selection = Some((start..start + 6).collect());
        rows.objective = Objective::Direct;
        for i in 0..6 {
            rows.error[i] = self.target[i] - v[i];
            rows.reference_acceleration[i] = 10.0 * (self.target[i] - v[i]);
        }
        Ok(())
    }
    fn reset(&mut self, _: &QpContext) -> Result<(), UpdateError> {
        Ok(())
    }
}

/// Sets random posture targets in ±`range` on every joint of a posture task.
fn random_targets(c: &mut Controller, task: &str, robot: usize, rng: &mut ChaCha8Rng, range: f64) {
    let targets: Vec<(String, f64)> = c.robots[robot]
        .model
        .actuated_joints()
        .map(|j| (j.name.clone(), rng.random_range(-range..range)))
        .collect();
    c.task_mut::<PostureTask>(task)
        .unwrap()
        .set_targets(&targets);
}

// ---------------------------------------------------------------------------------------
// Contact constraint

/// Two random robots (a free-flyer and a fixed-base tree) with a surface each, at random
/// configurations and velocities, in contact.
fn contact_pair(seed: u64, kind: ContactKind) -> (Vec<Robot>, Vec<Contact>) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut a = random_robot("a", seed, 6, RootJoint::FreeFlyer);
    let mut b = random_robot("b", seed + 100, 5, RootJoint::Fixed);
    let pick = |r: &Robot, rng: &mut ChaCha8Rng| {
        let f = rng.random_range(1..r.model.frames.len());
        r.model.frames[f].name.clone()
    };
    let la = pick(&a, &mut rng);
    let lb = pick(&b, &mut rng);
    let place = |rng: &mut ChaCha8Rng| {
        Transform::from_xyz_rpy(
            [
                rng.random_range(-0.2..0.2),
                rng.random_range(-0.2..0.2),
                rng.random_range(-0.2..0.2),
            ],
            [
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
            ],
        )
    };
    let pa = place(&mut rng);
    let pb = place(&mut rng);
    add_surface(&mut a, "S", &la, pa, rectangle(0.05, 0.03));
    add_surface(&mut b, "T", &lb, pb, rectangle(0.05, 0.03));
    for r in [&mut a, &mut b] {
        let q = r.model.random_configuration(&mut rng);
        r.set_configuration(&q);
        r.v = DVector::from_fn(r.model.nv, |_, _| rng.random_range(-1.0..1.0));
        r.update_kinematics();
    }
    let contact = Contact::between("a", "S", "b", "T")
        .with_kind(kind)
        .with_generators(4);
    (vec![a, b], vec![contact])
}

/// World pose of a robot's surface.
fn surface_pose(r: &Robot, surface: &str) -> Transform {
    let s = r.surface(surface).unwrap();
    r.frame_pose(s.frame).compose(&s.surface.placement)
}

/// The relative twist ν of the contact (module docs of the contact constraint) computed
/// from the robots' body velocities at the current state, independently of the Jacobians.
fn relative_twist(robots: &[Robot], s: &ContactState) -> Vector6<f64> {
    let a = &robots[s.first.robot];
    let x1 = a.frame_pose(s.first.frame).compose(&s.first.offset);
    let v1 = a.point_velocity(s.first.frame, &s.first.offset);
    let v2 = match &s.second {
        Some(sec) => {
            let b = &robots[sec.robot];
            // The material point of body 2 under the contact origin now.
            let off = b.frame_pose(sec.frame).inverse().compose(&x1);
            b.point_velocity(sec.frame, &off)
        }
        None => Vector6::zeros(),
    };
    let rt = x1.rotation.transpose();
    let dl = rt * Vector3::new(v1[0] - v2[0], v1[1] - v2[1], v1[2] - v2[2]);
    let da = rt * Vector3::new(v1[3] - v2[3], v1[4] - v2[4], v1[5] - v2[5]);
    Vector6::new(dl.x, dl.y, dl.z, da.x, da.y, da.z)
}

#[test]
fn contact_jacobian_and_bias_match_finite_differences() {
    for seed in 0..6 {
        let kind = if seed % 2 == 0 {
            ContactKind::Fixed
        } else {
            ContactKind::planar()
        };
        let (robots, contacts) = contact_pair(seed, kind);
        let (layout, states) = contact_states(&robots, &contacts);
        let ctx = QpContext {
            robots: &robots,
            layout: &layout,
            dt: 0.005,
            time: 0.0,
            contacts: &states,
            free_motion: &Default::default(),
        };
        let s = &states[0];
        let kin = contact_kinematics(&ctx, s);
        // The stacked velocity of every QP variable (forces: zero).
        let mut qdot = DVector::zeros(layout.len());
        for (i, r) in robots.iter().enumerate() {
            qdot.rows_mut(layout.robot(i).start, r.model.nv)
                .copy_from(&r.v);
        }
        let eps = 1e-5;
        let at = |t: f64| -> Vec<Robot> {
            robots
                .iter()
                .map(|r| twin_at(r, &r.model.integrate(&r.q, &r.v, t), &r.v))
                .collect()
        };
        let (plus, minus) = (at(eps), at(-eps));
        // Jacobian: the relative motion of the contact frame against the material frame of
        // body 2 that coincides with it now, by central differences of poses.
        let sec = s.second.unwrap();
        let pose1 = |rs: &[Robot]| rs[0].frame_pose(s.first.frame).compose(&s.first.offset);
        let pose2 = |rs: &[Robot]| rs[1].frame_pose(sec.frame).compose(&sec.offset);
        let rate = |p: Transform, m: Transform| {
            (
                (p.translation - m.translation) / (2.0 * eps),
                rotation_log(&(p.rotation * m.rotation.transpose())) / (2.0 * eps),
            )
        };
        let (v1, w1) = rate(pose1(&plus), pose1(&minus));
        let (v2, w2) = rate(pose2(&plus), pose2(&minus));
        let rt = s.frame.rotation.transpose();
        let (dl, da) = (rt * (v1 - v2), rt * (w1 - w2));
        let nu_fd = Vector6::new(dl.x, dl.y, dl.z, da.x, da.y, da.z);
        let nu_j = &kin.jacobian * &qdot;
        // Central differences: truncation ~ε²·(third derivative ≈ 10) ≈ 1e-9, rounding
        // ~1e-16/ε ≈ 1e-11; 1e-7 leaves margin for the random trees' long levers.
        for k in 0..6 {
            assert!(
                (nu_j[k] - nu_fd[k]).abs() < 1e-7,
                "seed {seed} J row {k}: {} vs {}",
                nu_j[k],
                nu_fd[k]
            );
            assert!(
                (kin.velocity[k] - nu_fd[k]).abs() < 1e-7,
                "seed {seed} ν {k}"
            );
        }
        // Bias: dν/dt along q(t) = q ⊕ t q̇ (zero acceleration), ν from body velocities.
        let replan = |rs: Vec<Robot>| {
            let (_, st) = contact_states(&rs, &contacts);
            relative_twist(&rs, &st[0])
        };
        let bias_fd = (replan(at(eps)) - replan(at(-eps))) / (2.0 * eps);
        for k in 0..6 {
            assert!(
                (kin.bias[k] - bias_fd[k]).abs() < 1e-6 * (1.0 + bias_fd[k].abs()),
                "seed {seed} bias {k}: {} vs {}",
                kin.bias[k],
                bias_fd[k]
            );
        }
        assert!((relative_twist(&robots, s) - kin.velocity).norm() < 1e-12);
    }
}

#[test]
fn contact_rows_in_the_qp_are_the_held_directions() {
    let (robots, contacts) = contact_pair(7, ContactKind::planar());
    let (layout, states) = contact_states(&robots, &contacts);
    let dt = 0.01;
    let ctx = QpContext {
        robots: &robots,
        layout: &layout,
        dt,
        time: 0.0,
        contacts: &states,
        free_motion: &Default::default(),
    };
    let kin = contact_kinematics(&ctx, &states[0]);
    let mut c = Controller::new(dt);
    for r in &robots {
        let mut t = twin(r);
        t.v = r.v.clone();
        c.add_robot(t);
    }
    for k in &contacts {
        c.add_contact(k.clone());
    }
    c.add_constraint(Box::new(
        ContactConstraint::new("contacts").with_gains(30.0, 0.0),
    ))
    .unwrap();
    c.step().unwrap();
    let p = c.last_problem().unwrap();
    // Planar: vz, wx, wy → three rows, b = −ν̇_bias − K_v ν (no pose error on the first step).
    assert_eq!(p.num_eq(), 3);
    for (row, k) in [2usize, 3, 4].iter().enumerate() {
        let diff = (p.a_eq.row(row) - kin.jacobian.row(*k)).norm();
        assert!(diff < 1e-12, "row {row}: {diff}");
        let b = -kin.bias[*k] - 30.0 * kin.velocity[*k];
        assert!((p.b_eq[row] - b).abs() < 1e-9, "b {row}");
    }
    // λ ≥ 0 on the 4 × 4 generator weights.
    for col in layout.contact(0) {
        assert_eq!(p.lb[col], 0.0);
        assert_eq!(p.ub[col], f64::INFINITY);
    }
}

/// Worst residuals of a fixed hand contact over 1000 steps of random posture motion of a
/// free-flyer tree: (row residual, ‖J q̈ + J̇q̇‖, frame drift in m, in rad, joint motion).
fn fixed_contact_run(gains: Option<(f64, f64)>) -> (f64, f64, f64, f64, f64) {
    let dt = 0.005;
    let mut r = random_robot("r", 11, 8, RootJoint::FreeFlyer);
    let link = r.model.frames.last().unwrap().name.clone();
    add_surface(
        &mut r,
        "Hand",
        &link,
        Transform::from_xyz_rpy([0.05, 0.0, 0.0], [0.3, 0.0, 0.0]),
        rectangle(0.03, 0.02),
    );
    let mut c = Controller::new(dt);
    c.add_robot(r);
    c.add_contact(Contact::fixed_on_world("r", "Hand"));
    let mut k = ContactConstraint::new("contacts");
    if let Some((kv, kp)) = gains {
        k = k.with_gains(kv, kp);
    }
    let (kv, kp) = gains.unwrap_or((1.0 / dt, 0.2 / (dt * dt)));
    c.add_constraint(Box::new(k)).unwrap();
    c.add_task(
        Box::new(PostureTask::new("posture", "r").with_gains(10.0, 1.0)),
        None,
    )
    .unwrap();
    c.step().unwrap();
    c.robots[0].update_kinematics();
    let start = surface_pose(&c.robots[0], "Hand");
    let q0 = c.robots[0].q.clone();
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let (mut worst_row, mut worst_acc) = (0.0f64, 0.0f64);
    for step in 0..1000 {
        if step % 250 == 0 {
            random_targets(&mut c, "posture", 0, &mut rng, 1.0);
        }
        let before = twin(&c.robots[0]);
        c.step().unwrap();
        let robots = [before];
        let (layout, states) = contact_states(&robots, c.contacts());
        let ctx = QpContext {
            robots: &robots,
            layout: &layout,
            dt,
            time: 0.0,
            contacts: &states,
            free_motion: &Default::default(),
        };
        let kin = contact_kinematics(&ctx, &states[0]);
        let acc = &kin.jacobian * &c.robots[0].a + kin.bias;
        let e = c
            .constraint_mut::<ContactConstraint>("contacts")
            .unwrap()
            .error(&states[0].label)
            .unwrap();
        worst_row = worst_row.max((acc + kin.velocity * kv - e * kp).norm());
        worst_acc = worst_acc.max(acc.norm());
    }
    c.robots[0].update_kinematics();
    let end = surface_pose(&c.robots[0], "Hand");
    let drift = (end.translation - start.translation).norm();
    let turn = rotation_log(&(end.rotation * start.rotation.transpose())).norm();
    let moved = (c.robots[0].q.clone() - q0).norm();
    (worst_row, worst_acc, drift, turn, moved)
}

#[test]
fn fixed_contact_acceleration_is_zero_at_the_solution() {
    // Pure acceleration contact (no drift correction): J q̈ + J̇q̇ = 0 is the row itself.
    let (row, acc, drift, turn, moved) = fixed_contact_run(Some((0.0, 0.0)));
    // Equality rows are solved by factorisation: ~1e-12 on O(10) right-hand sides.
    assert!(
        row < 1e-8 && acc < 1e-8,
        "row {row:e}, acceleration {acc:e}"
    );
    // Without correction the integration's O(dt³) residue accumulates: ~1.5 mm and 5 mrad
    // over these 5 s of fast motion (why the default gains correct it).
    assert!(
        drift < 1e-2 && turn < 5e-2,
        "uncorrected drift {drift:e} m, {turn:e} rad"
    );
    assert!(moved > 0.3, "moved {moved}");
}

#[test]
fn fixed_contact_does_not_drift_over_1000_steps() {
    // Default gains: K_v = 1/dt, K_p = 0.2/dt².
    let (row, acc, drift, turn, moved) = fixed_contact_run(None);
    assert!(row < 1e-8, "row residual {row:e}");
    // J q̈ + J̇q̇ = −K_v ν + K_p e only cancels the integration's residue of the last step,
    // a small fraction of the task's accelerations (~10 m/s²).
    assert!(acc < 0.1, "relative acceleration {acc:e}");
    // The position correction keeps the frame where it was: the residue of each step
    // (~1e-9) over the loop gain K_p dt² = 0.2 leaves ~1e-8; 1e-7 m / rad is 0.1 µm.
    assert!(
        drift < 1e-7 && turn < 1e-7,
        "drift {drift:e} m, {turn:e} rad"
    );
    assert!(moved > 0.3, "moved {moved}");
}

#[test]
fn sliding_contact_frees_the_masked_directions_and_holds_the_others() {
    // A free-flyer base with an arm, its footprint triangle sliding on the ground (Pepper's
    // base contact: z, roll, pitch held), pushed in all six directions.
    let mut s = String::from("<robot name=\"base\">");
    s += &format!(
        "<link name=\"base_link\">{}</link>",
        inertial(10.0, [0.0, 0.0, 0.2])
    );
    s += &format!(
        "<link name=\"arm\">{}</link>",
        inertial(1.0, [0.2, 0.0, 0.0])
    );
    s += &revolute(
        "shoulder",
        "base_link",
        "arm",
        [0.0, 0.0, 0.6],
        [0.0, 1.0, 0.0],
        50.0,
    );
    s += "</robot>";
    let model = Model::from_urdf_str(&s, RootJoint::FreeFlyer, "base").unwrap();
    let mut r = Robot::from_model("base", Arc::new(model));
    add_surface(
        &mut r,
        "MobileBase",
        "base_link",
        Transform::identity(),
        vec![
            Point2::new(0.09, -0.155),
            Point2::new(0.09, 0.155),
            Point2::new(-0.17, 0.0),
        ],
    );
    let dt = 0.012;
    let mut c = Controller::new(dt);
    c.add_robot(r);
    c.add_contact(Contact::fixed_on_world("base", "MobileBase").with_kind(ContactKind::planar()));
    c.add_constraint(Box::new(ContactConstraint::new("contacts")))
        .unwrap();
    c.add_task(
        Box::new(RootVelocityTask::new(
            "base",
            [0.2, -0.1, 0.3, 0.5, 0.4, 0.6],
        )),
        None,
    )
    .unwrap();
    c.add_task(Box::new(PostureTask::new("posture", "base")), None)
        .unwrap();
    c.robots[0].update_kinematics();
    let start = surface_pose(&c.robots[0], "MobileBase");
    // 2 s at Pepper's 12 ms.
    for _ in 0..167 {
        c.step().unwrap();
    }
    c.robots[0].update_kinematics();
    let end = surface_pose(&c.robots[0], "MobileBase");
    let dz = end.translation.z - start.translation.z;
    let tilt = end.rotation.column(2).into_owned().angle(&Vector3::z());
    // Held directions: rounding only (1e-9 m / rad over 167 steps).
    assert!(dz.abs() < 1e-9, "z moved {dz:e}");
    assert!(tilt < 1e-9, "tilted {tilt:e}");
    // Free directions follow the task: ~0.2 m/s and 0.6 rad/s over 2 s, minus the ramp-up.
    let dxy = (end.translation - start.translation).xy().norm();
    let yaw = rotation_log(&(end.rotation * start.rotation.transpose())).z;
    assert!(dxy > 0.2, "slid {dxy} m");
    assert!(yaw > 0.8, "turned {yaw} rad");
}

#[test]
fn friction_cone_generators_sit_at_atan_mu() {
    let mut r = walker(200.0);
    r.update_kinematics();
    let robots = [r];
    for (mu, n) in [(0.7, 4), (0.3, 6), (1.2, 3)] {
        let contact = Contact::fixed_on_world("walker", "Sole")
            .with_friction(mu)
            .with_generators(n);
        let (_, states) = contact_states(&robots, &[contact]);
        let s = &states[0];
        assert_eq!(s.generators.len(), 4 * n);
        assert_eq!(s.force_columns.len(), 4 * n);
        let t1 = s.frame.rotation.column(0).into_owned();
        let t2 = s.frame.rotation.column(1).into_owned();
        for (k, g) in s.generators.iter().enumerate() {
            // Unit vectors at exactly atan μ from the normal (rounding only)…
            assert!((g.norm() - 1.0).abs() < 1e-12);
            assert!(
                (g.angle(&s.normal) - mu.atan()).abs() < 1e-12,
                "μ {mu}, generator {k}"
            );
            // …spread evenly about it.
            let phi = (g.dot(&t2)).atan2(g.dot(&t1));
            let expected = 2.0 * std::f64::consts::PI * (k % n) as f64 / n as f64;
            let d = (phi - expected).rem_euclid(2.0 * std::f64::consts::PI);
            assert!(
                d < 1e-12 || (2.0 * std::f64::consts::PI - d) < 1e-12,
                "spread {k}"
            );
        }
    }
    // Fewer than 3 generators cannot make a cone.
    let bad = Contact::fixed_on_world("walker", "Sole").with_generators(2);
    assert!(force_count(&bad, &robots).is_err());
}

// ---------------------------------------------------------------------------------------
// Dynamics

/// M(q), c(q, v) of a robot at its current state.
fn mass_and_bias(r: &Robot) -> (DMatrix<f64>, DVector<f64>) {
    let mut data = tact_framework::dynamics::Data::new(&r.model);
    let m = tact_framework::dynamics::crba(&r.model, &mut data, &r.q).clone();
    let c = tact_framework::dynamics::nonlinear_effects(&r.model, &mut data, &r.q, &r.v).clone();
    (m, c)
}

#[test]
fn standing_free_flyer_satisfies_its_equation_of_motion() {
    let dt = 0.005;
    let mu = 0.7;
    let mut c = Controller::new(dt);
    c.add_robot(walker(200.0));
    c.add_contact(
        Contact::fixed_on_world("walker", "Sole")
            .with_friction(mu)
            .with_generators(4),
    );
    c.add_constraint(Box::new(ContactConstraint::new("contacts")))
        .unwrap();
    c.add_constraint(Box::new(DynamicsConstraint::new("dynamics", "walker")))
        .unwrap();
    c.add_task(
        Box::new(PostureTask::new("posture", "walker").with_gains(10.0, 1.0)),
        None,
    )
    .unwrap();
    let targets: Vec<(String, f64)> = [
        ("shoulder", 0.8),
        ("elbow", -0.6),
        ("hip", 0.1),
        ("knee", -0.2),
        ("ankle", 0.1),
    ]
    .iter()
    .map(|(n, v)| (n.to_string(), *v))
    .collect();
    let weight = c.robots[0].model.total_mass() * 9.81;
    let (mut worst_eom, mut worst_root) = (0.0f64, 0.0f64);
    for step in 0..400 {
        if step == 1 {
            c.task_mut::<PostureTask>("posture")
                .unwrap()
                .set_targets(&targets);
        }
        let before = twin(&c.robots[0]);
        c.step().unwrap();
        let r = &c.robots[0];
        let s = &c.contact_states()[0];
        // M q̈ + c − Σ Jᵀ f recomputed here from the solution and the recorded forces.
        let (m, bias) = mass_and_bias(&before);
        let mut jt_f = DVector::zeros(r.model.nv);
        let (_, jacs) = s.first_jacobians.as_ref().unwrap();
        for (j, f) in jacs.iter().zip(&s.forces) {
            jt_f += j.tr_mul(f);
        }
        let tau = &m * &r.a + &bias - jt_f;
        worst_eom = worst_eom.max((&tau - &r.tau).norm());
        worst_root = worst_root.max(r.tau.rows(0, 6).norm());
        // Friction cone at every point: f = Σ λ g with λ ≥ 0 inside the pyramid.
        for f in &s.forces {
            let fn_ = f.dot(&s.normal);
            let ft = (f - s.normal * fn_).norm();
            assert!(fn_ >= -1e-9, "step {step}: pulling contact {fn_}");
            assert!(
                ft <= mu * fn_ + 1e-9,
                "step {step}: outside the cone {ft} > μ {fn_}"
            );
        }
        assert!(s.lambda.iter().all(|&l| l >= -1e-12));
        // The contact carries the robot: the vertical force is about its weight.
        let fz = s.total_force().z;
        assert!(
            (fz - weight).abs() < 0.5 * weight,
            "step {step}: support {fz} vs weight {weight}"
        );
    }
    // RNEA in the controller against the QP's equation (both exact: rounding on forces of
    // ~150 N), and the free-flyer rows are unactuated.
    assert!(worst_eom < 1e-8, "τ mismatch {worst_eom:e}");
    assert!(worst_root < 1e-8, "root torque {worst_root:e}");
    let r = &c.robots[0];
    let moved = r.q[r.model.joints[r.joint("shoulder").unwrap()].q_index];
    assert!(moved > 0.5, "shoulder at {moved}");
}

#[test]
fn torque_limits_hold_at_the_solution() {
    let dt = 0.005;
    let xml = common::pendulum_urdf(
        &[1.0, 1.0, 1.0],
        &[0.3, 0.3, 0.3],
        &[0.15, 0.15, 0.15],
        &[0.01, 0.01, 0.01],
    );
    let model = Model::from_urdf_str(&xml, RootJoint::Fixed, "pendulum").unwrap();
    let mut r = Robot::from_model("pendulum", Arc::new(model));
    let mut q = r.q.clone();
    q[0] = 1.2;
    r.set_configuration(&q);
    let mut c = Controller::new(dt);
    c.add_robot(r);
    // Effort 100 N·m × 0.02 = 2 N·m, below the ~9 N·m of gravity at 1.2 rad: the limit binds.
    c.add_constraint(Box::new(
        DynamicsConstraint::new("dynamics", "pendulum").with_torque_scale(0.02),
    ))
    .unwrap();
    c.add_task(
        Box::new(PostureTask::new("posture", "pendulum").with_gains(50.0, 1.0)),
        None,
    )
    .unwrap();
    let mut saturated = 0;
    for step in 0..400 {
        if step == 1 {
            let t: Vec<(String, f64)> = ["j0", "j1", "j2"]
                .iter()
                .map(|n| (n.to_string(), 2.0))
                .collect();
            c.task_mut::<PostureTask>("posture")
                .unwrap()
                .set_targets(&t);
        }
        c.step().unwrap();
        for (i, &tau) in c.robots[0].tau.iter().enumerate() {
            // Inequality rows hold to the active-set tolerance (~1e-9 on 2 N·m).
            assert!(tau.abs() <= 2.0 + 1e-8, "step {step}: τ{i} = {tau}");
            if tau.abs() > 2.0 - 1e-6 {
                saturated += 1;
            }
        }
    }
    assert!(saturated > 50, "the limits never bound ({saturated})");
}

// ---------------------------------------------------------------------------------------
// Collision

/// A shape geometry from an index: sphere, capsule or box.
fn tip_geometry(kind: usize) -> ShapeGeometry {
    match kind % 3 {
        0 => ShapeGeometry::Sphere { radius: 0.05 },
        1 => ShapeGeometry::Capsule {
            radius: 0.04,
            half_length: 0.05,
        },
        _ => ShapeGeometry::Box {
            half_extents: [0.04, 0.05, 0.06],
        },
    }
}

/// Two arms facing each other whose tips overlap at the zero posture, with shapes.
fn facing_arms(kind_a: usize, kind_b: usize) -> (Robot, Robot) {
    let mut a = arm("a", [-0.45, 0.0, 0.0], 0.0);
    let mut b = arm("b", [0.45, 0.0, 0.0], std::f64::consts::PI);
    for (r, kind) in [(&mut a, kind_a), (&mut b, kind_b)] {
        add_shape(r, "tip", "tip", Transform::identity(), tip_geometry(kind));
        add_shape(
            r,
            "forearm",
            "forearm",
            Transform::from_xyz_rpy([0.125, 0.0, 0.0], [0.0, std::f64::consts::FRAC_PI_2, 0.0]),
            ShapeGeometry::Capsule {
                radius: 0.03,
                half_length: 0.1,
            },
        );
        // Swung aside: yaw 0.9 rad keeps the tips ~0.7 m apart.
        let mut q = r.q.clone();
        q[0] = 0.9;
        r.set_configuration(&q);
    }
    (a, b)
}

fn collision_from_toml(text: &str) -> Box<dyn tact_framework::qp::constraint::Constraint> {
    let mut table: toml::Table = toml::from_str(text).unwrap();
    // A factory reads only its own keys: the manifest consumes `type`.
    table.remove("type");
    let f = tact_framework::plugin::constraint_factory("collision").expect("collision registered");
    (f.make)("collisions", &table).unwrap()
}

/// Smallest distance over the pairs (first robot's shape, second robot's shape).
fn pair_distances(a: &Robot, b: &Robot, pairs: &[(&str, &str)]) -> f64 {
    fn pose<'r>(r: &'r Robot, name: &str) -> (&'r RobotShape, Transform) {
        let s = r.shapes.iter().find(|s| s.name == name).unwrap();
        (s, r.frame_pose(s.frame).compose(&s.placement))
    }
    pairs
        .iter()
        .map(|(x, y)| {
            let (sa, pa) = pose(a, x);
            let (sb, pb) = pose(b, y);
            distance(&sa.shape, &pa, &sb.shape, &pb).distance
        })
        .fold(f64::INFINITY, f64::min)
}

proptest! {
    // 16 cases × 700 steps = 11 200 steps in total (≥ 10⁴), each a 6-variable QP.
    #![proptest_config(ProptestConfig::with_cases(16))]

    #[test]
    fn collision_pairs_never_get_closer_than_security(
        seed in 0u64..10_000,
        kind_a in 0usize..3,
        kind_b in 0usize..3,
        stiffness in 20.0f64..400.0,
        dt in prop::sample::select(vec![0.005, 0.012]),
    ) {
        let (a, b) = facing_arms(kind_a, kind_b);
        let mut c = Controller::new(dt);
        c.add_robot(a);
        c.add_robot(b);
        c.add_constraint(collision_from_toml(
            r#"
            type = "collision"
            robot = "a"
            other_robot = "b"
            pairs = [["tip", "tip", 0.05, 0.01], ["forearm", "tip", 0.05, 0.01], ["tip", "forearm", 0.05, 0.01]]
            "#,
        )).unwrap();
        for name in ["a", "b"] {
            c.add_task(Box::new(PostureTask::new(&format!("posture_{name}"), name).with_gains(stiffness, 1.0)), None).unwrap();
        }
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let pairs = [("tip", "tip"), ("forearm", "tip"), ("tip", "forearm")];
        let mut closest = f64::INFINITY;
        for step in 0..700 {
            if step == 0 {
                // First the zero posture itself, where the tips overlap: every case drives the
                // shapes into each other at least once (random targets alone could all miss,
                // e.g. seed 796 at stiffness 20 came no closer than 0.089 m).
                for (i, name) in ["a", "b"].iter().enumerate() {
                    let zeros: Vec<(String, f64)> = c.robots[i]
                        .model
                        .actuated_joints()
                        .map(|j| (j.name.clone(), 0.0))
                        .collect();
                    c.task_mut::<PostureTask>(&format!("posture_{name}"))
                        .unwrap()
                        .set_targets(&zeros);
                }
            } else if step % 175 == 0 {
                // Around the zero posture: the tasks drive into each other from other sides.
                for (i, name) in ["a", "b"].iter().enumerate() {
                    random_targets(&mut c, &format!("posture_{name}"), i, &mut rng, 0.3);
                }
            }
            c.step().unwrap_or_else(|e| panic!("step {step}: {e}"));
            for r in &mut c.robots {
                r.update_kinematics();
            }
            let d = pair_distances(&c.robots[0], &c.robots[1], &pairs);
            closest = closest.min(d);
            // Security distance 0.01 m; 1e-9 m allows only rounding.
            prop_assert!(d >= 0.01 - 1e-9, "step {step}: distance {d}");
        }
        // The tasks did push the shapes into the interaction zone (0.05 m).
        prop_assert!(closest < 0.05, "closest approach {closest}");
    }
}

#[test]
fn environment_shapes_keep_a_robot_away() {
    // A box (the chair) where the arm's tip wants to go.
    let (a, _) = facing_arms(0, 0);
    let dt = 0.012;
    let mut c = Controller::new(dt);
    c.add_robot(a);
    c.add_constraint(collision_from_toml(
        r#"
        type = "collision"
        robot = "a"
        interaction = 0.08
        security = 0.02
        pairs = [["tip", "chair"], ["forearm", "chair"]]
        environment = [{ name = "chair", type = "box", size = [0.2, 0.4, 0.3], xyz = [0.1, 0.0, 0.0] }]
        "#,
    ))
    .unwrap();
    c.add_task(
        Box::new(PostureTask::new("posture", "a").with_gains(100.0, 1.0)),
        None,
    )
    .unwrap();
    c.step().unwrap();
    c.task_mut::<PostureTask>("posture").unwrap().set_targets(&[
        ("yaw".into(), 0.0),
        ("pitch1".into(), 0.0),
        ("pitch2".into(), 0.0),
    ]);
    let chair = Shape::new(
        "chair",
        &ShapeGeometry::Box {
            half_extents: [0.1, 0.2, 0.15],
        },
    )
    .unwrap();
    let chair_pose = Transform::from_translation(Vector3::new(0.1, 0.0, 0.0));
    let mut closest = f64::INFINITY;
    for _ in 0..300 {
        c.step().unwrap();
        let r = &mut c.robots[0];
        r.update_kinematics();
        for s in &r.shapes {
            let d = distance(
                &s.shape,
                &r.frame_pose(s.frame).compose(&s.placement),
                &chair,
                &chair_pose,
            )
            .distance;
            closest = closest.min(d);
        }
    }
    // Security 0.02 m, rounding slack only; and the arm did come close (it was 0.3+ m away).
    assert!(closest >= 0.02 - 1e-9, "closest {closest}");
    assert!(closest < 0.05, "never approached: {closest}");
    let k = c
        .constraint_mut::<CollisionConstraint>("collisions")
        .unwrap();
    assert_eq!(k.status().len(), 2);
    assert!(k.status().iter().any(|s| s.active));
}

#[test]
fn self_collision_pairs_come_from_the_module_list() {
    let (mut a, _) = facing_arms(0, 0);
    a.self_collisions
        .push(tact_framework::robot::SelfCollisionPair {
            first: "tip".into(),
            second: "forearm".into(),
            interaction_distance: 0.05,
            security_distance: 0.01,
        });
    let mut c = Controller::new(0.01);
    c.add_robot(a);
    c.add_constraint(collision_from_toml("robot = \"a\"\nself_collisions = true"))
        .unwrap();
    c.step().unwrap();
    let k = c
        .constraint_mut::<CollisionConstraint>("collisions")
        .unwrap();
    // The tip is rigidly attached to the forearm (same body): the pair is dropped.
    assert!(k.status().is_empty());
    // Unknown shapes are reported with the robot's name.
    let mut c = Controller::new(0.01);
    c.add_robot(facing_arms(0, 0).0);
    c.add_constraint(collision_from_toml(
        "robot = \"a\"\npairs = [[\"tip\", \"nose\"]]",
    ))
    .unwrap();
    let err = c.step().unwrap_err().to_string();
    assert!(err.contains("nose"), "{err}");
}

// ---------------------------------------------------------------------------------------
// Bounded speed

#[test]
fn bounded_speed_caps_the_frame_velocity() {
    let (a, _) = facing_arms(0, 0);
    let dt = 0.005;
    let mut c = Controller::new(dt);
    c.add_robot(a);
    let limit = [0.1, 0.1, 0.1, 0.5, 0.5, 0.5];
    c.add_constraint(Box::new(BoundedSpeedConstraint::new(
        "speed",
        "a",
        SpeedFrame::Link("tip".into()),
        limit,
    )))
    .unwrap();
    c.add_task(
        Box::new(PostureTask::new("posture", "a").with_gains(200.0, 1.0)),
        None,
    )
    .unwrap();
    c.step().unwrap();
    c.task_mut::<PostureTask>("posture").unwrap().set_targets(&[
        ("yaw".into(), -1.0),
        ("pitch1".into(), 0.8),
        ("pitch2".into(), -0.8),
    ]);
    let mut fastest = 0.0f64;
    for _ in 0..400 {
        c.step().unwrap();
        let r = &mut c.robots[0];
        r.update_kinematics();
        let f = r.frame("tip").unwrap();
        let v = r.point_velocity(f, &Transform::identity());
        for i in 0..6 {
            // The row bounds the first-order prediction of the next velocity; the actual one
            // differs by O(dt²·q̇²) ≈ 1e-5.
            assert!(v[i].abs() <= limit[i] + 1e-4, "component {i}: {}", v[i]);
        }
        fastest = fastest.max(v[0].abs().max(v[1].abs()).max(v[2].abs()));
    }
    // Without the bound, K = 200 would move the tip at several m/s.
    assert!(fastest > 0.09, "the bound never bound: {fastest}");
}

// ---------------------------------------------------------------------------------------
// Factories

#[test]
fn factories_build_every_constraint_and_reject_bad_keys() {
    let make = |ty: &str, text: &str| {
        let table: toml::Table = toml::from_str(text).unwrap();
        let f = tact_framework::plugin::constraint_factory(ty)
            .unwrap_or_else(|| panic!("{ty} not registered"));
        (f.make)("k", &table)
    };
    assert_eq!(
        make("contact", "damping = 10.0\nstiffness = 0")
            .unwrap()
            .type_name(),
        "contact"
    );
    assert_eq!(
        make("dynamics", "robot = \"r\"\ntorque_scale = 0.5\nroot_actuated = [true, true, false, false, false, true]")
            .unwrap()
            .type_name(),
        "dynamics"
    );
    assert_eq!(
        make("bounded_speed", "robot = \"r\"\nsurface = \"MobileBase\"\nupper = [0.1, 0.1, inf, inf, inf, 0.5]\nlower = [-0.1, -0.1, -inf, -inf, -inf, -0.5]\naxes = \"frame\"")
            .unwrap()
            .type_name(),
        "bounded_speed"
    );
    assert_eq!(
        make("collision", "robot = \"r\"\nself_collisions = true")
            .unwrap()
            .type_name(),
        "collision"
    );
    let err = make(
        "collision",
        "robot = \"r\"\npairs = [[\"a\", \"b\", 0.01, 0.05]]",
    )
    .err()
    .unwrap();
    assert!(err.to_string().contains("interaction > security"), "{err}");
    let err = make("contact", "damping = 1\nstifness = 2").err().unwrap();
    assert!(
        err.to_string().contains("did you mean `stiffness`"),
        "{err}"
    );
    let err = make("bounded_speed", "robot = \"r\"\nframe = \"x\"")
        .err()
        .unwrap();
    assert!(err.to_string().contains("speed"), "{err}");
    let err = make(
        "collision",
        "robot = \"r\"\npairs = [[\"a\", \"chair\"]]\nenvironment = [{ name = \"chair\", type = \"cone\" }]",
    )
    .err()
    .unwrap();
    assert!(err.to_string().contains("cone"), "{err}");
}

#[test]
fn a_contact_on_a_missing_surface_is_reported() {
    let mut c = Controller::new(0.01);
    c.add_robot(walker(100.0));
    c.add_contact(Contact::new(
        ContactSide::surface("walker", "Hand"),
        ContactSide::World,
    ));
    c.add_constraint(Box::new(ContactConstraint::new("contacts")))
        .unwrap();
    let err = c.step().unwrap_err().to_string();
    assert!(
        err.contains("no surface 'Hand'") && err.contains("Sole"),
        "{err}"
    );
}
