//! The Pepper tasks on the real Pepper model: the CoM-relative-to-body task's Jacobian and
//! bias against finite differences, its closed loop with a moving base, and the base
//! acceleration and speed bounds under aggressive base commands.

use nalgebra::{DVector, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::sync::Arc;
use tact_framework::constraints::JointLimitsConstraint;
use tact_framework::controller::Controller;
use tact_framework::model::RootJoint;
use tact_framework::qp::layout::VariableLayout;
use tact_framework::qp::task::{Objective, QpContext, Task, TaskGains, TaskRows, UpdateError};
use tact_framework::robot::Robot;
use tact_framework::tasks::PostureTask;
use tact_pepper_tasks::{
    relative_com, BaseLimits, BaseTargetTask, BoundedAccelerationConstraint, CoMRelativeBodyTask,
    LinearBound,
};

fn pepper(root: RootJoint) -> Robot {
    Robot::from_module("pepper", Arc::new(tact_pepper::Pepper::new()), Some(root))
        .expect("the Pepper module loads")
}

/// `c − p_body` at configuration `q`.
fn relative_at(robot: &mut Robot, q: &DVector<f64>, frame: usize) -> Vector3<f64> {
    robot.q.copy_from(q);
    robot.v.fill(0.0);
    robot.invalidate();
    robot.update_kinematics();
    relative_com(robot, frame)
}

#[test]
fn jacobian_and_bias_match_finite_differences() {
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let mut probe = pepper(RootJoint::Planar);
    for body in ["base_link", "torso", "Head"] {
        for trial in 0..5 {
            let mut robot = pepper(RootJoint::Planar);
            let nv = robot.model.nv;
            let q = robot.model.random_configuration(&mut rng);
            let v = DVector::from_fn(nv, |_, _| rng.random_range(-1.0..1.0));
            robot.q.copy_from(&q);
            robot.v.copy_from(&v);
            robot.invalidate();
            robot.update_kinematics();
            let frame = robot.frame(body).expect("frame exists");
            let layout = VariableLayout::new(&[nv], &[]);
            let ctx = QpContext {
                robots: std::slice::from_ref(&robot),
                layout: &layout,
                dt: 0.012,
                time: 0.0,
                contacts: &[],
                free_motion: &Default::default(),
            };
            let target = Vector3::new(0.01, -0.02, 0.3);
            let mut task = CoMRelativeBodyTask::new("com", "pepper")
                .with_body(body)
                .with_target(target);
            let mut rows = TaskRows::new(3, nv);
            task.update(&ctx, &mut rows).unwrap();

            // q(t) = q ⊕ t v is the motion with q̈ = 0 (the planar root's body twist is
            // constant along its exponential), so f(q(t)) has slope J v and curvature J̇ v.
            let f0 = relative_at(&mut probe, &q, frame);
            let h = 1e-5;
            let fp = relative_at(&mut probe, &robot.model.integrate(&q, &v, h), frame);
            let fm = relative_at(&mut probe, &robot.model.integrate(&q, &v, -h), frame);
            let jv = &rows.jacobian * &v;
            let fd = (fp - fm) / (2.0 * h);
            for i in 0..3 {
                assert!(
                    (jv[i] - fd[i]).abs() < 1e-7,
                    "{body} #{trial}: J v[{i}] = {} vs finite difference {}",
                    jv[i],
                    fd[i]
                );
                assert!((rows.speed[i] - jv[i]).abs() < 1e-12);
                assert!((rows.error[i] - (target[i] - f0[i])).abs() < 1e-12);
            }
            let h = 1e-4;
            let fp = relative_at(&mut probe, &robot.model.integrate(&q, &v, h), frame);
            let fm = relative_at(&mut probe, &robot.model.integrate(&q, &v, -h), frame);
            let curvature = (fp - 2.0 * f0 + fm) / (h * h);
            for i in 0..3 {
                assert!(
                    (rows.bias[i] - curvature[i]).abs() < 1e-5 * (1.0 + curvature[i].abs()),
                    "{body} #{trial}: J̇q̇[{i}] = {} vs finite difference {}",
                    rows.bias[i],
                    curvature[i]
                );
            }
            // Reset makes the error zero.
            task.reset(&ctx).unwrap();
            assert!((task.target() - f0).norm() < 1e-12);
        }
    }
}

#[test]
fn com_settles_over_the_moving_base() {
    let mut robot = pepper(RootJoint::Planar);
    // Lean the upper body so that the CoM starts well off the base origin.
    let mut q = robot.q.clone();
    for (joint, value) in [("HipPitch", -1.0), ("HipRoll", 0.45), ("KneePitch", 0.45)] {
        let b = robot.joint(joint).unwrap();
        q[robot.model.joints[b].q_index] = value;
    }
    robot.set_configuration(&q);
    robot.update_kinematics();
    let base = robot.frame("base_link").unwrap();
    let start = relative_com(&robot, base);
    assert!(start.xy().norm() > 0.02, "CoM offset at start: {start}");

    let mut c = Controller::new(0.012);
    c.add_robot(robot);
    c.add_task(
        Box::new(BaseTargetTask::new("base", "pepper", [0.0; 3])),
        None,
    )
    .unwrap();
    c.add_task(Box::new(CoMRelativeBodyTask::new("com", "pepper")), None)
        .unwrap();
    c.add_task(
        Box::new(PostureTask::new("posture", "pepper").with_gains(1.0, 10.0)),
        None,
    )
    .unwrap();
    c.add_constraint(Box::new(JointLimitsConstraint::new("limits", "pepper")))
        .unwrap();
    c.add_constraint(Box::new(BoundedAccelerationConstraint::new(
        "base_limits",
        "pepper",
    )))
    .unwrap();
    let steps = 1500;
    for k in 0..steps {
        // The base target drifts at 5 cm/s along x and turns slowly: the base keeps moving.
        let t = k as f64 * c.dt;
        c.task_mut::<BaseTargetTask>("base")
            .unwrap()
            .set_target([0.05 * t, 0.01 * t, 0.02 * t]);
        c.step().unwrap_or_else(|e| panic!("step {k}: {e}"));
        if k >= steps - 200 {
            let r = &mut c.robots[0];
            r.update_kinematics();
            let rel = relative_com(r, base);
            // The posture task (w 10) keeps pulling towards the leaning start posture, which
            // costs the CoM task (w 1e4) a few millimetres at equilibrium.
            assert!(
                rel.xy().norm() < 5e-3,
                "step {k}: CoM − base = {rel} (started at {start})"
            );
            assert!(r.v[0].abs() > 0.03, "the base should still be moving");
        }
    }
    assert!(c.robots[0].q[0] > 0.5, "base x = {}", c.robots[0].q[0]);
}

/// A direct objective asking for fixed root accelerations (far beyond the base limits).
struct PullRoot {
    acceleration: Vec<f64>,
    gains: TaskGains,
}

impl PullRoot {
    fn new(acceleration: &[f64]) -> Self {
        Self {
            acceleration: acceleration.to_vec(),
            gains: TaskGains::new(acceleration.len(), 0.0, 1e4),
        }
    }
}

impl Task for PullRoot {
    fn name(&self) -> &str {
        "pull"
    }
    fn type_name(&self) -> &'static str {
        "pull"
    }
    fn dim(&self) -> usize {
        self.acceleration.len()
    }
    fn gains(&self) -> &TaskGains {
        &self.gains
    }
    fn gains_mut(&mut self) -> &mut TaskGains {
        &mut self.gains
    }
    fn update(&mut self, ctx: &QpContext, rows: &mut TaskRows) -> Result<(), UpdateError> {
        let offset = ctx.layout.robot(0).start;
        rows.objective = Objective::Direct;
        rows.selection = Some((0..self.dim()).map(|k| offset + k).collect());
        for (k, a) in self.acceleration.iter().enumerate() {
            rows.reference_acceleration[k] = *a;
        }
        Ok(())
    }
    fn reset(&mut self, _: &QpContext) -> Result<(), UpdateError> {
        Ok(())
    }
}

/// Runs `steps` steps pulling the root with `pull` (sign flipped every 300 steps) and
/// checks that columns `bounded` (with `true` = angular; the first two are vx, vy) never
/// exceed the limits: per column for [`LinearBound::PerAxis`], on the norm of (vx, vy) and
/// of its acceleration for [`LinearBound::Norm`].
fn check_bounds(root: RootJoint, pull: &[f64], bounded: [(usize, bool); 3], linear: LinearBound) {
    let limits = BaseLimits::default();
    let mut c = Controller::new(0.012);
    c.add_robot(pepper(root));
    c.add_task(Box::new(PullRoot::new(pull)), None).unwrap();
    c.add_task(Box::new(PostureTask::new("posture", "pepper")), None)
        .unwrap();
    c.add_constraint(Box::new(JointLimitsConstraint::new("limits", "pepper")))
        .unwrap();
    c.add_constraint(Box::new(
        BoundedAccelerationConstraint::new("base_limits", "pepper").with_linear_bound(linear),
    ))
    .unwrap();
    let mut fastest = [0.0f64; 3];
    let mut hardest = [0.0f64; 3];
    for k in 0..1200 {
        if k % 300 == 0 {
            let task = c.task_mut::<PullRoot>("pull").unwrap();
            let sign = if (k / 300) % 2 == 0 { 1.0 } else { -1.0 };
            task.acceleration = pull.iter().map(|a| a * sign).collect();
        }
        c.step()
            .unwrap_or_else(|e| panic!("{root:?} step {k}: {e}"));
        let r = &c.robots[0];
        for (i, &(col, angular)) in bounded.iter().enumerate() {
            let (a_max, v_max) = if angular {
                (limits.max_angular_acceleration, limits.max_angular_speed)
            } else {
                (limits.max_linear_acceleration, limits.max_linear_speed)
            };
            let (a, v) = if !angular && linear == LinearBound::Norm {
                let (x, y) = (bounded[0].0, bounded[1].0);
                (r.a[x].hypot(r.a[y]), r.v[x].hypot(r.v[y]))
            } else {
                (r.a[col], r.v[col])
            };
            assert!(
                a.abs() <= a_max + 1e-9,
                "{root:?} step {k}: column {col} acceleration {a}"
            );
            assert!(
                v.abs() <= v_max + 1e-9,
                "{root:?} step {k}: column {col} speed {v}"
            );
            fastest[i] = fastest[i].max(v.abs() / v_max);
            hardest[i] = hardest[i].max(a.abs() / a_max);
        }
    }
    // The pull saturates both bounds, so the test did exercise them. The pulls are
    // diagonal (±45°, a facet normal of the norm polygon), where the polygon reaches
    // cos(π/16) = 0.9808 of the limit.
    let reach = |i: usize| {
        if !bounded[i].1 && linear == LinearBound::Norm {
            0.98
        } else {
            0.999
        }
    };
    for i in 0..3 {
        assert!(
            fastest[i] > reach(i) && hardest[i] > reach(i),
            "{root:?}: {fastest:?} {hardest:?}"
        );
    }
}

#[test]
fn planar_base_never_exceeds_acceleration_and_speed_bounds() {
    for linear in [LinearBound::Norm, LinearBound::PerAxis] {
        check_bounds(
            RootJoint::Planar,
            &[10.0, -10.0, 20.0],
            [(0, false), (1, false), (2, true)],
            linear,
        );
    }
}

#[test]
fn free_flyer_base_bounds_vx_vy_and_yaw_rate() {
    for linear in [LinearBound::Norm, LinearBound::PerAxis] {
        check_bounds(
            RootJoint::FreeFlyer,
            &[10.0, -10.0, 0.0, 0.0, 0.0, 20.0],
            [(0, false), (1, false), (5, true)],
            linear,
        );
    }
}

#[test]
fn per_axis_bounds_let_a_diagonal_exceed_the_norm() {
    // Why the norm is the default: with per-axis bounds a ±45° pull reaches √2 × 0.1 m/s,
    // which the wheels (and the simulated base) cannot follow.
    let mut c = Controller::new(0.012);
    c.add_robot(pepper(RootJoint::Planar));
    c.add_task(Box::new(PullRoot::new(&[10.0, -10.0, 0.0])), None)
        .unwrap();
    c.add_task(Box::new(PostureTask::new("posture", "pepper")), None)
        .unwrap();
    c.add_constraint(Box::new(
        BoundedAccelerationConstraint::new("base_limits", "pepper")
            .with_linear_bound(LinearBound::PerAxis),
    ))
    .unwrap();
    for _ in 0..200 {
        c.step().unwrap();
    }
    let v = &c.robots[0].v;
    assert!((v[0].hypot(v[1]) - 0.1 * 2f64.sqrt()).abs() < 1e-9, "{v}");
}

#[test]
fn too_fast_a_base_brakes_along_its_velocity() {
    // A base moving at 0.3 m/s diagonally (set from outside, 3× the limit) cannot be back
    // inside the bound in one step: the constraint stays feasible and the QP decelerates at
    // the full (polygon) acceleration, 0.3 · cos(π/16) m/s², against the velocity.
    let mut c = Controller::new(0.012);
    c.add_robot(pepper(RootJoint::Planar));
    c.add_task(Box::new(PostureTask::new("posture", "pepper")), None)
        .unwrap();
    c.add_constraint(Box::new(BoundedAccelerationConstraint::new(
        "base_limits",
        "pepper",
    )))
    .unwrap();
    let s = 0.3 / 2f64.sqrt();
    c.robots[0].v[0] = s;
    c.robots[0].v[1] = s;
    c.step().unwrap();
    let a = &c.robots[0].a;
    let along = (a[0] * s + a[1] * s) / 0.3;
    let expected = -0.3 * (std::f64::consts::PI / 16.0).cos();
    assert!((along - expected).abs() < 1e-6, "{along} vs {expected}");
}

#[test]
fn fixed_root_is_refused_with_a_clear_message() {
    let mut c = Controller::new(0.012);
    c.add_robot(pepper(RootJoint::Fixed));
    c.add_task(Box::new(PostureTask::new("posture", "pepper")), None)
        .unwrap();
    c.add_constraint(Box::new(BoundedAccelerationConstraint::new(
        "base_limits",
        "pepper",
    )))
    .unwrap();
    let e = c.step().unwrap_err().to_string();
    assert!(e.contains("base_limits") && e.contains("fixed root"), "{e}");
}

#[test]
fn registered_by_name() {
    assert!(tact_framework::plugin::task_factory("com_relative_body").is_some());
    assert!(tact_framework::plugin::constraint_factory("bounded_base_acceleration").is_some());
}
