//! The checks a solution passes before anything moves.
//!
//! After every solve `Controller::step` verifies, in this order:
//! 1. every entry of the solution is finite (accelerations and contact force weights);
//! 2. the solution satisfies every row and bound of the problem it was given, within
//!    [`FEASIBILITY_TOLERANCE`] (or [`INACCURATE_FEASIBILITY_TOLERANCE`] when the backend
//!    reports `SolvedInaccurate`) relative to the row's scale `max(1, |β|, Σⱼ |aⱼ xⱼ|)`,
//!    where `β` is the bound the row is held to and `aⱼ xⱼ` its terms at the solution,
//!    plus [`ROUNDOFF`] times the cost's pull on the row, `Σⱼ |aⱼ| |gⱼ| / Hⱼⱼ` (the
//!    unconstrained minimiser's size along each variable): a stiff task makes `g` huge,
//!    and a solution found by cancelling terms of that size is only that precise;
//! 3. the integrated configuration and velocity and the desired torques (τ_d = RNEA of
//!    the chosen motion minus the contact forces) are finite;
//! 4. each actuated joint's commanded position stays within its limits up to
//!    [`POSITION_TOLERANCE`], and its commanded speed within its velocity limit up to
//!    [`VELOCITY_TOLERANCE`] of that limit. A joint that is already beyond a limit (a
//!    stance outside the URDF range, say) may stay there but not go further.
//!
//! The first failed check is the step's error; the robots then hold (see
//! `Controller::hold`).

use super::StepError;
use crate::contact::ContactState;
use crate::model::{JointKind, Model};
use crate::qp::layout::VariableLayout;
use crate::qp::{QpProblem, QpStatus};
use crate::robot::Robot;
use nalgebra::DVector;

/// Relative tolerance on the QP's rows and bounds at a solution reported solved: an order
/// above clarabel's `tol_feas` (1e-10 here) and the active-set solver's `feas_tol` (1e-9),
/// so only a solution that is not one of the problem is refused.
pub const FEASIBILITY_TOLERANCE: f64 = 1e-6;

/// Relative tolerance on rows and bounds at a solution reported `SolvedInaccurate`: the
/// order of clarabel's reduced feasibility tolerance (1e-4) for its "almost solved".
pub const INACCURATE_FEASIBILITY_TOLERANCE: f64 = 1e-4;

/// Relative round-off allowed on the cost's pull `|gⱼ| / Hⱼⱼ` (1000 ε): what a few hundred
/// floating-point operations on numbers of that size lose. With a posture stiffness of
/// 1e10 the pull is ~10¹⁰ rad/s² and the active-set solution misses a bound by ~2·10⁻⁶
/// rad/s² (a change of 2·10⁻⁸ rad/s in the next speed) from round-off alone.
pub const ROUNDOFF: f64 = 1e3 * f64::EPSILON;

/// How far a commanded joint position may pass a limit (rad, or m for a prismatic joint):
/// the feasibility tolerance carried through one step's `½ a dt²` of the hard position
/// bound (≈ 3·10⁴ rad/s² at 12 ms on a 2 rad range) leaves 2·10⁻⁴ rad at the inaccurate
/// tolerance, so 10⁻⁴ rad refuses real crossings while accepting a tight solve.
pub const POSITION_TOLERANCE: f64 = 1e-4;

/// How far a commanded joint speed may pass its velocity limit, as a fraction of the
/// limit: the bound `(v_max − v)/dt` met to the inaccurate tolerance moves the next speed
/// by at most ~2·10⁻⁴ of the limit; 10⁻³ (0.1 %) leaves room for that and nothing more.
pub const VELOCITY_TOLERANCE: f64 = 1e-3;

/// `robot 'R' joint 'J'` (or root coordinate) for velocity index `k` of `model`.
fn velocity_dof(robot: &str, model: &Model, k: usize) -> String {
    let joint = model
        .joints
        .iter()
        .find(|j| j.nv > 0 && j.v_index <= k && k < j.v_index + j.nv);
    match joint {
        Some(j) if matches!(j.kind, JointKind::Root(_)) => {
            format!("robot '{robot}' root velocity {}", k - j.v_index)
        }
        Some(j) => format!("robot '{robot}' joint '{}'", j.name),
        None => format!("robot '{robot}' velocity {k}"),
    }
}

/// `robot 'R' joint 'J'` (or root coordinate) for configuration index `k` of `model`.
fn configuration_dof(robot: &str, model: &Model, k: usize) -> String {
    let joint = model
        .joints
        .iter()
        .find(|j| j.nq > 0 && j.q_index <= k && k < j.q_index + j.nq);
    match joint {
        Some(j) if matches!(j.kind, JointKind::Root(_)) => {
            format!("robot '{robot}' root coordinate {}", k - j.q_index)
        }
        Some(j) => format!("robot '{robot}' joint '{}'", j.name),
        None => format!("robot '{robot}' coordinate {k}"),
    }
}

/// What variable `i` of the QP is: a robot's acceleration or a contact's force weight.
pub(super) fn describe_variable(
    i: usize,
    robots: &[Robot],
    layout: &VariableLayout,
    contacts: &[ContactState],
) -> String {
    for (ri, r) in robots.iter().enumerate() {
        let cols = layout.robot(ri);
        if cols.contains(&i) {
            return format!(
                "{} acceleration",
                velocity_dof(&r.name, &r.model, i - cols.start)
            );
        }
    }
    for c in contacts {
        if c.force_columns.contains(&i) {
            return format!(
                "contact '{}' force weight {}",
                c.label,
                i - c.force_columns.start
            );
        }
    }
    format!("QP variable {i}")
}

/// The first non-finite entry of `x`, described.
pub(super) fn non_finite_solution(
    x: &DVector<f64>,
    robots: &[Robot],
    layout: &VariableLayout,
    contacts: &[ContactState],
) -> Result<(), StepError> {
    match x.iter().position(|v| !v.is_finite()) {
        None => Ok(()),
        Some(i) => Err(StepError::NonFinite {
            what: "acceleration or force",
            at: describe_variable(i, robots, layout, contacts),
            value: x[i],
        }),
    }
}

/// A violated row or bound: which one, by how much and against which tolerance.
pub(super) struct Violation {
    /// The row or bound.
    pub kind: RowKind,
    /// How far the bound is missed (in the row's units).
    pub violation: f64,
    /// The tolerance it was held to (in the row's units).
    pub tolerance: f64,
    /// The row's value at the solution.
    pub value: f64,
    /// The bound it must meet.
    pub bound: f64,
}

/// Which part of the problem a violation is in.
pub(super) enum RowKind {
    /// Row `i` of `A_eq x = b_eq`.
    Equality(usize),
    /// Lower side of row `i` of `l ≤ C x ≤ u`.
    RowLower(usize),
    /// Upper side of row `i` of `l ≤ C x ≤ u`.
    RowUpper(usize),
    /// `lb_i ≤ x_i`.
    BoundLower(usize),
    /// `x_i ≤ ub_i`.
    BoundUpper(usize),
}

/// The worst violation relative to its tolerance, if any row or bound is missed by more
/// than its tolerance; `pull` is a scratch buffer (kept between steps so that the check
/// allocates nothing).
pub(super) fn worst_violation(
    p: &QpProblem,
    x: &DVector<f64>,
    status: QpStatus,
    pull: &mut Vec<f64>,
) -> Option<Violation> {
    let rel = if status == QpStatus::SolvedInaccurate {
        INACCURATE_FEASIBILITY_TOLERANCE
    } else {
        FEASIBILITY_TOLERANCE
    };
    // The cost's pull on each variable: |gⱼ| / Hⱼⱼ (0 where Hⱼⱼ is not positive).
    pull.clear();
    pull.extend((0..x.len()).map(|j| {
        let h = p.h[(j, j)];
        if h > 0.0 {
            p.g[j].abs() / h
        } else {
            0.0
        }
    }));
    let pull = &pull[..];
    let row_pull = |m: &nalgebra::DMatrix<f64>, i: usize| -> f64 {
        m.row(i).iter().zip(pull).map(|(a, q)| a.abs() * q).sum()
    };
    // Row i of m times x, without forming xᵀ (which would allocate).
    let row_dot = |m: &nalgebra::DMatrix<f64>, i: usize| -> f64 {
        m.row(i).iter().zip(x.iter()).map(|(a, v)| a * v).sum()
    };
    let mut worst: Option<(f64, Violation)> = None;
    let mut consider = |kind: RowKind, value: f64, bound: f64, miss: f64, terms: f64, pull: f64| {
        // Met, or an infinite bound on the side it cannot be missed from (NaN never
        // reaches here: the solver validated the problem and `x` is finite).
        if miss.is_nan() || miss <= 0.0 {
            return;
        }
        let tolerance = rel * 1f64.max(bound.abs()).max(terms) + ROUNDOFF * pull;
        let ratio = miss / tolerance;
        if ratio > 1.0 && worst.as_ref().is_none_or(|(r, _)| ratio > *r) {
            worst = Some((
                ratio,
                Violation {
                    kind,
                    violation: miss,
                    tolerance,
                    value,
                    bound,
                },
            ));
        }
    };
    // Σⱼ |aⱼ xⱼ| of each row: the magnitude the row's value is computed from.
    let terms = |m: &nalgebra::DMatrix<f64>, i: usize| -> f64 {
        m.row(i)
            .iter()
            .zip(x.iter())
            .map(|(a, v)| (a * v).abs())
            .sum()
    };
    for i in 0..p.num_eq() {
        let value = row_dot(&p.a_eq, i);
        let b = p.b_eq[i];
        let (t, q) = (terms(&p.a_eq, i), row_pull(&p.a_eq, i));
        consider(RowKind::Equality(i), value, b, (value - b).abs(), t, q);
    }
    for i in 0..p.num_ineq() {
        let value = row_dot(&p.c, i);
        let (t, q) = (terms(&p.c, i), row_pull(&p.c, i));
        consider(RowKind::RowLower(i), value, p.l[i], p.l[i] - value, t, q);
        consider(RowKind::RowUpper(i), value, p.u[i], value - p.u[i], t, q);
    }
    for i in 0..x.len() {
        consider(
            RowKind::BoundLower(i),
            x[i],
            p.lb[i],
            p.lb[i] - x[i],
            0.0,
            pull[i],
        );
        consider(
            RowKind::BoundUpper(i),
            x[i],
            p.ub[i],
            x[i] - p.ub[i],
            0.0,
            pull[i],
        );
    }
    worst.map(|(_, v)| v)
}

/// Checks one robot's next command (q, q̇, τ_d) against finiteness and its joint limits;
/// `q`, `v` are the robot's current control state, `q_next`, `v_next` the integrated one.
pub(super) fn check_command(
    r: &Robot,
    q_next: &DVector<f64>,
    v_next: &DVector<f64>,
    tau: &DVector<f64>,
) -> Result<(), StepError> {
    let (name, model) = (&r.name, &r.model);
    if let Some(k) = q_next.iter().position(|v| !v.is_finite()) {
        return Err(StepError::NonFinite {
            what: "configuration",
            at: configuration_dof(name, model, k),
            value: q_next[k],
        });
    }
    for (what, vec) in [("velocity", v_next), ("desired torque", tau)] {
        if let Some(k) = vec.iter().position(|v| !v.is_finite()) {
            return Err(StepError::NonFinite {
                what,
                at: velocity_dof(name, model, k),
                value: vec[k],
            });
        }
    }
    for (b, j) in model.joints.iter().enumerate() {
        if !r.is_actuated(b) || j.nq != 1 || j.nv != 1 {
            continue;
        }
        let prismatic = matches!(j.kind, JointKind::Prismatic { .. });
        if j.lower.is_finite() && j.upper.is_finite() {
            let beyond = |q: f64| (j.lower - q).max(q - j.upper).max(0.0);
            let (now, next) = (beyond(r.q[j.q_index]), beyond(q_next[j.q_index]));
            if next > now + POSITION_TOLERANCE {
                return Err(StepError::JointLimit {
                    robot: name.clone(),
                    joint: j.name.clone(),
                    quantity: "position",
                    value: q_next[j.q_index],
                    lower: j.lower,
                    upper: j.upper,
                    unit: if prismatic { "m" } else { "rad" },
                });
            }
        }
        let vmax = j.velocity_limit;
        if vmax.is_finite() && vmax > 0.0 {
            let beyond = |v: f64| (v.abs() - vmax).max(0.0);
            let (now, next) = (beyond(r.v[j.v_index]), beyond(v_next[j.v_index]));
            if next > now + VELOCITY_TOLERANCE * vmax {
                return Err(StepError::JointLimit {
                    robot: name.clone(),
                    joint: j.name.clone(),
                    quantity: "velocity",
                    value: v_next[j.v_index],
                    lower: -vmax,
                    upper: vmax,
                    unit: if prismatic { "m/s" } else { "rad/s" },
                });
            }
        }
    }
    Ok(())
}
