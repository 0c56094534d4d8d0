//! `Controller::step`: update, assemble, solve, integrate.

use super::{guard, Controller};
use crate::contact::{force_count, update_states, ContactError, ContactState};
use crate::dynamics;
use crate::qp::layout::VariableLayout;
use crate::qp::task::{QpContext, UpdateError};
use crate::qp::{ConstraintId, QpError, QpStatus};
use nalgebra::DVector;
use std::time::Instant;
use thiserror::Error;

/// Wall-clock cost of one step (µs).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StepTimings {
    /// Kinematics, task and constraint updates and QP assembly.
    pub build_us: f64,
    /// The QP solve.
    pub solve_us: f64,
    /// The checks of the solution, the integration and the desired torques.
    pub integrate_us: f64,
    /// The whole step.
    pub total_us: f64,
}

/// What a successful step did.
#[derive(Clone, Debug, PartialEq)]
pub struct StepReport {
    /// Solver iterations.
    pub iterations: usize,
    /// Objective at the solution.
    pub objective: f64,
    /// Timings.
    pub timings: StepTimings,
}

/// Why a step did not produce a new command.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum StepError {
    /// A task or a constraint could not update.
    #[error(transparent)]
    Update(#[from] UpdateError),
    /// A contact is ill-defined.
    #[error(transparent)]
    Contact(#[from] ContactError),
    /// The solver refused the problem.
    #[error("QP solver: {0}")]
    Solver(#[from] QpError),
    /// The solve ended without a usable solution.
    #[error("QP not solved: {status:?} after {iterations} iterations")]
    NotSolved {
        /// How it ended.
        status: QpStatus,
        /// Iterations used.
        iterations: usize,
    },
    /// The solution, the integrated state or the desired torques hold a NaN or ±∞.
    #[error("non-finite {what} of {at} after the solve (got {value})")]
    NonFinite {
        /// `acceleration or force`, `configuration`, `velocity` or `desired torque`.
        what: &'static str,
        /// The robot and joint (or contact) it belongs to.
        at: String,
        /// The value found.
        value: f64,
    },
    /// The solver's point misses a row or bound of the problem it was given.
    #[error(
        "the QP solution breaks {constraint}: {row} is {value:e}, {relation} {bound:e} \
         (missed by {violation:.3e}, tolerance {tolerance:.1e})"
    )]
    Infeasible {
        /// The constraint that owns the row (`constraint 'limits'`), or `no constraint`.
        constraint: String,
        /// What the row is (`bound on robot 'pepper' joint 'HeadYaw' acceleration` …).
        row: String,
        /// The row's value at the solution.
        value: f64,
        /// `≥`, `≤` or `=`: what the row must be to the bound.
        relation: &'static str,
        /// The bound.
        bound: f64,
        /// How far the bound is missed.
        violation: f64,
        /// The tolerance (see [`crate::controller::FEASIBILITY_TOLERANCE`]).
        tolerance: f64,
    },
    /// The integrated command would take a joint out of its position or velocity limits.
    #[error(
        "robot '{robot}' joint '{joint}': the commanded {quantity} {value} {unit} is outside \
         the limits [{lower}, {upper}] {unit}"
    )]
    JointLimit {
        /// Robot name.
        robot: String,
        /// Joint name.
        joint: String,
        /// `position` or `velocity`.
        quantity: &'static str,
        /// The commanded value.
        value: f64,
        /// Lower limit.
        lower: f64,
        /// Upper limit.
        upper: f64,
        /// `rad`, `m`, `rad/s` or `m/s`.
        unit: &'static str,
    },
}

impl Controller {
    /// Runs one control step on the control state; on error the robots hold their
    /// configuration with zero velocity, the problem stays in `last_problem` and the error
    /// in [`Controller::step_failure`]. Time is `iteration × dt` (never accumulated).
    pub fn step(&mut self) -> Result<StepReport, StepError> {
        let t0 = Instant::now();
        let result = self.step_inner(t0);
        self.iteration += 1;
        // A sum of dt's drifts (75.09600000000239 after 6258 steps of 12 ms); a product
        // is the nearest double to the true time.
        self.time = self.iteration as f64 * self.dt;
        match &result {
            Ok(_) => self.failure = None,
            Err(e) => {
                self.failure = Some(e.clone());
                self.hold();
            }
        }
        let total = t0.elapsed().as_secs_f64() * 1e6;
        self.timings.total_us = total;
        result.map(|mut r| {
            r.timings.total_us = total;
            r
        })
    }

    /// Zeroes every robot's velocity and acceleration (the safe command after a failure).
    pub fn hold(&mut self) {
        for r in &mut self.robots {
            r.v.fill(0.0);
            r.a.fill(0.0);
            r.invalidate();
        }
    }

    /// Updates every task and constraint on the current state without solving or moving
    /// anything: the first error a step would hit (an unknown robot, frame or joint …).
    pub fn check(&mut self) -> Result<(), StepError> {
        self.build_problem()
            .map(|_| ())
            .map_err(|e| crate::robot::explain_observed(e, &self.robots))
    }

    fn step_inner(&mut self, t0: Instant) -> Result<StepReport, StepError> {
        if let Err(e) = self.build_problem() {
            // No problem was assembled this step: a dump of the previous one would blame
            // the wrong QP.
            self.has_problem = false;
            return Err(crate::robot::explain_observed(e, &self.robots));
        }
        let t_build = t0.elapsed().as_secs_f64() * 1e6;
        self.solve_and_integrate(t_build)
    }

    /// The variable layout for this step's robots and contact force counts (in
    /// `self.force_counts`), rebuilt only when a size changed.
    fn refresh_layout(&mut self) {
        let l = &self.layout;
        let same = l.num_robots() == self.robots.len()
            && self
                .robots
                .iter()
                .enumerate()
                .all(|(i, r)| l.robot(i).len() == r.qp_nv())
            && l.num_contacts() == self.force_counts.len()
            && self
                .force_counts
                .iter()
                .enumerate()
                .all(|(c, &n)| l.contact(c).len() == n);
        if !same {
            let robot_nv: Vec<usize> = self.robots.iter().map(|r| r.qp_nv()).collect();
            self.layout = VariableLayout::new(&robot_nv, &self.force_counts);
        }
    }

    /// Kinematics, contact states, task and constraint updates, and the assembled QP (in
    /// `self.problem`, its buffers reused).
    fn build_problem(&mut self) -> Result<(), StepError> {
        for r in &mut self.robots {
            r.update_kinematics();
        }
        // Variable layout: robots' accelerations, then each contact's force weights.
        // An observed robot has none (issue 15 §6).
        self.force_counts.clear();
        for c in &self.contacts {
            self.force_counts.push(force_count(c, &self.robots)?);
        }
        self.refresh_layout();
        let n = self.layout.len();
        update_states(
            &self.contacts,
            &self.robots,
            &self.layout,
            &mut self.contact_states,
        )?;

        self.cost.clear(n);
        self.rows.clear(n);
        let ctx = QpContext {
            robots: &self.robots,
            layout: &self.layout,
            dt: self.dt,
            time: self.time,
            contacts: &self.contact_states,
            free_motion: &self.free_motion,
        };
        for entry in &mut self.tasks {
            entry.rows.reshape(entry.task.dim(), n);
            entry.rows.clear();
            entry.task.update(&ctx, &mut entry.rows)?;
            self.cost.add_task(&entry.rows, entry.task.gains());
        }
        self.cost.regularize(self.regularization);
        for (i, c) in self.constraints.iter_mut().enumerate() {
            self.rows.set_owner(i);
            c.update(&ctx, &mut self.rows)?;
        }
        self.cost.fill(&self.rows, &mut self.problem);
        self.has_problem = true;
        Ok(())
    }

    fn solve_and_integrate(&mut self, t_build: f64) -> Result<StepReport, StepError> {
        let t1 = Instant::now();
        let solved = self.solver.solve_into(&self.problem, &mut self.solution);
        let solve_us = t1.elapsed().as_secs_f64() * 1e6;
        self.timings.build_us = t_build;
        self.timings.solve_us = solve_us;
        let t2 = Instant::now();
        let result = self.accept(solved);
        self.timings.integrate_us = t2.elapsed().as_secs_f64() * 1e6;
        result.map(|mut r| {
            r.timings = self.timings;
            r
        })
    }

    /// Checks the solution (see [`super::guard`]) and, only if every check passes, moves
    /// the robots to the integrated state with the desired torques.
    fn accept(&mut self, solved: Result<(), QpError>) -> Result<StepReport, StepError> {
        solved?;
        let solution = &self.solution;
        if !solution.status.is_solved() {
            return Err(StepError::NotSolved {
                status: solution.status,
                iterations: solution.iterations,
            });
        }
        let x = &solution.x;
        guard::non_finite_solution(x, &self.robots, &self.layout, &self.contact_states)?;
        if let Some(v) = guard::worst_violation(&self.problem, x, solution.status, &mut self.pull) {
            return Err(self.infeasible(v));
        }
        // The contact forces of this solution, for the desired torques; forgotten again
        // if the command is refused, so no rejected force is reported.
        crate::contact::record_solution(&mut self.contact_states, x);
        // Check everything before changing any robot, so a failure leaves no half-step.
        self.next.resize_with(self.robots.len(), NextState::default);
        let dt = self.dt;
        for ri in 0..self.robots.len() {
            let r = &mut self.robots[ri];
            let next = &mut self.next[ri];
            next.size(r.model.nq, r.model.nv);
            if r.is_observed() {
                // Not integrated: its next state is the next measurement.
                next.q.copy_from(&r.q);
                next.v.copy_from(&r.v);
                next.a.copy_from(&r.a);
                next.tau.copy_from(&r.tau);
                continue;
            }
            next.a
                .copy_from(&x.rows(self.layout.robot(ri).start, r.model.nv));
            // q ← q ⊕ (v dt + ½ a dt²), v ← v + a dt (mc_rtc's integration).
            for k in 0..r.model.nv {
                next.dq[k] = r.v[k] * dt + next.a[k] * (0.5 * dt * dt);
                next.v[k] = r.v[k] + next.a[k] * dt;
            }
            r.model.integrate_into(&r.q, &next.dq, 1.0, &mut next.q);
            // Desired torques: inverse dynamics of the chosen motion at the current state,
            // minus what the contact forces provide: τ = M a + c − Σ Jᵀ f (the `dynamics`
            // constraint's equation; the contacts' Jacobians are of this same state).
            // `update_kinematics` placed the bodies at `r.q` this step: RNEA reuses them.
            let tau = if r.kinematics_fresh() {
                dynamics::rnea_at_placements(&r.model, &mut r.data, &r.v, &next.a)
            } else {
                dynamics::rnea(&r.model, &mut r.data, &r.q, &r.v, &next.a)
            };
            next.tau.copy_from(tau);
            subtract_contact_forces(&self.contact_states, ri, &mut next.contact, &mut next.tau);
            if let Err(e) = guard::check_command(r, &next.q, &next.v, &next.tau) {
                for s in &mut self.contact_states {
                    s.lambda.clear();
                    s.forces.clear();
                }
                return Err(e);
            }
        }
        self.record_active();
        for (r, next) in self.robots.iter_mut().zip(&self.next) {
            r.tau.copy_from(&next.tau);
            r.q.copy_from(&next.q);
            r.v.copy_from(&next.v);
            r.a.copy_from(&next.a);
            r.invalidate();
        }
        Ok(StepReport {
            iterations: self.solution.iterations,
            objective: self.solution.objective,
            timings: self.timings,
        })
    }

    /// The error for a violated row or bound, naming its constraint and variable.
    fn infeasible(&self, v: guard::Violation) -> StepError {
        use guard::RowKind;
        let name = |owner: Option<crate::qp::constraint::RowOwner>| match owner
            .and_then(|o| self.constraints.get(o.0))
        {
            Some(c) => format!("constraint '{}'", c.name()),
            None => "no constraint".to_string(),
        };
        let variable = |i: usize| {
            guard::describe_variable(i, &self.robots, &self.layout, &self.contact_states)
        };
        let (constraint, row, relation) = match v.kind {
            RowKind::Equality(i) => (
                name(self.rows.eq_owner.get(i).copied()),
                format!("equality row {i}"),
                "=",
            ),
            RowKind::RowLower(i) => (
                name(self.rows.ineq_owner.get(i).copied()),
                format!("inequality row {i}"),
                "≥",
            ),
            RowKind::RowUpper(i) => (
                name(self.rows.ineq_owner.get(i).copied()),
                format!("inequality row {i}"),
                "≤",
            ),
            RowKind::BoundLower(i) => (
                name(self.rows.bound_owner.get(i).copied().flatten()),
                format!("the {}", variable(i)),
                "≥",
            ),
            RowKind::BoundUpper(i) => (
                name(self.rows.bound_owner.get(i).copied().flatten()),
                format!("the {}", variable(i)),
                "≤",
            ),
        };
        StepError::Infeasible {
            constraint,
            row,
            value: v.value,
            relation,
            bound: v.bound,
            violation: v.violation,
            tolerance: v.tolerance,
        }
    }

    /// The constraints owning an active row or bound of the last solution, in order of
    /// first appearance (indices into the constraints, so nothing is allocated).
    fn record_active(&mut self) {
        self.last_active.clear();
        for a in &self.solution.active_set {
            let owner = match a.id {
                ConstraintId::Equality(i) => Some(self.rows.eq_owner[i]),
                ConstraintId::RowLower(i) | ConstraintId::RowUpper(i) => {
                    Some(self.rows.ineq_owner[i])
                }
                ConstraintId::BoundLower(i) | ConstraintId::BoundUpper(i) => {
                    self.rows.bound_owner[i]
                }
            };
            if let Some(o) = owner {
                if o.0 < self.constraints.len() && !self.last_active.contains(&o.0) {
                    self.last_active.push(o.0);
                }
            }
        }
    }
}

/// One robot's next command, checked before any robot moves (kept between steps).
#[derive(Debug, Default)]
pub(super) struct NextState {
    q: DVector<f64>,
    v: DVector<f64>,
    a: DVector<f64>,
    dq: DVector<f64>,
    tau: DVector<f64>,
    /// `Σ Jᵀ f` of the contact forces on the robot.
    contact: DVector<f64>,
}

impl NextState {
    /// Resizes for a robot with `nq` coordinates and `nv` velocities, if it changed.
    fn size(&mut self, nq: usize, nv: usize) {
        if self.q.len() != nq {
            self.q = DVector::zeros(nq);
        }
        for b in [
            &mut self.v,
            &mut self.a,
            &mut self.dq,
            &mut self.tau,
            &mut self.contact,
        ] {
            if b.len() != nv {
                *b = DVector::zeros(nv);
            }
        }
    }
}

/// `tau −= Σ Jᵀ f` of the recorded contact forces on robot `robot` (the sum, in `contact`,
/// is [`crate::contact::generalized_contact_forces`] computed in place).
fn subtract_contact_forces(
    states: &[ContactState],
    robot: usize,
    contact: &mut DVector<f64>,
    tau: &mut DVector<f64>,
) {
    contact.fill(0.0);
    for s in states {
        if s.forces.is_empty() {
            continue;
        }
        for (side, sign) in [(&s.first_jacobians, 1.0), (&s.second_jacobians, -1.0)] {
            if let Some((r, jacs)) = side {
                if *r != robot {
                    continue;
                }
                for (j, f) in jacs.iter().zip(&s.forces) {
                    for c in 0..contact.len() {
                        let mut jf = 0.0;
                        for k in 0..f.len() {
                            jf += j[(k, c)] * f[k];
                        }
                        contact[c] += jf * sign;
                    }
                }
            }
        }
    }
    *tau -= &*contact;
}
