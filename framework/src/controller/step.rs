//! `Controller::step`: update, assemble, solve, integrate.

use super::{guard, Controller};
use crate::contact::{force_count, update_states, ContactError};
use crate::dynamics;
use crate::qp::layout::VariableLayout;
use crate::qp::task::{QpContext, UpdateError};
use crate::qp::{ConstraintId, QpError, QpStatus};
use std::time::Instant;
use thiserror::Error;

/// Wall-clock cost of one step (µs).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StepTimings {
    /// Kinematics, task and constraint updates and QP assembly.
    pub build_us: f64,
    /// The QP solve.
    pub solve_us: f64,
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
        let (problem, layout) = match self.build_problem() {
            Ok(built) => built,
            Err(e) => {
                // No problem was assembled this step: a dump of the previous one would
                // blame the wrong QP.
                self.last_problem = None;
                return Err(crate::robot::explain_observed(e, &self.robots));
            }
        };
        let t_build = t0.elapsed().as_secs_f64() * 1e6;
        self.solve_and_integrate(problem, layout, t_build)
    }

    /// Kinematics, contact states, task and constraint updates, and the assembled QP.
    fn build_problem(&mut self) -> Result<(crate::qp::QpProblem, VariableLayout), StepError> {
        for r in &mut self.robots {
            r.update_kinematics();
        }
        // Variable layout: robots' accelerations, then each contact's force weights.
        // An observed robot has none (issue 15 §6).
        let robot_nv: Vec<usize> = self.robots.iter().map(|r| r.qp_nv()).collect();
        let forces = self
            .contacts
            .iter()
            .map(|c| force_count(c, &self.robots))
            .collect::<Result<Vec<_>, _>>()?;
        let layout = VariableLayout::new(&robot_nv, &forces);
        let n = layout.len();
        update_states(
            &self.contacts,
            &self.robots,
            &layout,
            &mut self.contact_states,
        )?;

        self.cost.clear(n);
        self.rows.clear(n);
        let ctx = QpContext {
            robots: &self.robots,
            layout: &layout,
            dt: self.dt,
            time: self.time,
            contacts: &self.contact_states,
        };
        for entry in &mut self.tasks {
            entry.rows.reshape(entry.task.dim(), n);
            entry.rows.error.fill(0.0);
            entry.rows.speed.fill(0.0);
            entry.rows.bias.fill(0.0);
            entry.rows.jacobian.fill(0.0);
            entry.rows.reference_velocity.fill(0.0);
            entry.rows.reference_acceleration.fill(0.0);
            entry.rows.columns = 0..n;
            entry.rows.selection = None;
            entry.task.update(&ctx, &mut entry.rows)?;
            self.cost.add_task(&entry.rows, entry.task.gains());
        }
        self.cost.regularize(self.regularization);
        for (i, c) in self.constraints.iter_mut().enumerate() {
            self.rows.set_owner(i);
            c.update(&ctx, &mut self.rows)?;
        }
        Ok((self.cost.problem(&self.rows), layout))
    }

    fn solve_and_integrate(
        &mut self,
        problem: crate::qp::QpProblem,
        layout: VariableLayout,
        t_build: f64,
    ) -> Result<StepReport, StepError> {
        let t1 = Instant::now();
        let solution = self.solver.solve(&problem);
        let solve_us = t1.elapsed().as_secs_f64() * 1e6;
        self.timings.build_us = t_build;
        self.timings.solve_us = solve_us;
        self.layout = layout;
        let result = self.accept(&problem, solution);
        self.last_problem = Some(problem);
        result
    }

    /// Checks the solution (see [`super::guard`]) and, only if every check passes, moves
    /// the robots to the integrated state with the desired torques.
    fn accept(
        &mut self,
        problem: &crate::qp::QpProblem,
        solution: Result<crate::qp::QpSolution, QpError>,
    ) -> Result<StepReport, StepError> {
        let solution = solution?;
        if !solution.status.is_solved() {
            return Err(StepError::NotSolved {
                status: solution.status,
                iterations: solution.iterations,
            });
        }
        let x = &solution.x;
        guard::non_finite_solution(x, &self.robots, &self.layout, &self.contact_states)?;
        if let Some(v) = guard::worst_violation(problem, x, solution.status) {
            return Err(self.infeasible(v));
        }
        // The contact forces of this solution, for the desired torques; forgotten again
        // if the command is refused, so no rejected force is reported.
        crate::contact::record_solution(&mut self.contact_states, x);
        // Check everything before changing any robot, so a failure leaves no half-step.
        let mut next = Vec::with_capacity(self.robots.len());
        for ri in 0..self.robots.len() {
            let r = &mut self.robots[ri];
            if r.is_observed() {
                // Not integrated: its next state is the next measurement.
                next.push((r.q.clone(), r.v.clone(), r.a.clone(), r.tau.clone()));
                continue;
            }
            let a = x.rows(self.layout.robot(ri).start, r.model.nv).into_owned();
            // q ← q ⊕ (v dt + ½ a dt²), v ← v + a dt (mc_rtc's integration).
            let dq = &r.v * self.dt + &a * (0.5 * self.dt * self.dt);
            let q = r.model.integrate(&r.q, &dq, 1.0);
            let v = &r.v + &a * self.dt;
            // Desired torques: inverse dynamics of the chosen motion at the current state,
            // minus what the contact forces provide: τ = M a + c − Σ Jᵀ f (the `dynamics`
            // constraint's equation; the contacts' Jacobians are of this same state).
            let tau = dynamics::rnea(&r.model, &mut r.data, &r.q, &r.v, &a).clone();
            let contact =
                crate::contact::generalized_contact_forces(&self.contact_states, ri, r.model.nv);
            let tau = tau - contact;
            if let Err(e) = guard::check_command(r, &q, &v, &tau) {
                for s in &mut self.contact_states {
                    s.lambda.clear();
                    s.forces.clear();
                }
                return Err(e);
            }
            next.push((q, v, a, tau));
        }
        self.record_active(&solution.active_set);
        for (r, (q, v, a, tau)) in self.robots.iter_mut().zip(next) {
            r.tau.copy_from(&tau);
            r.q = q;
            r.v = v;
            r.a = a;
            r.invalidate();
        }
        Ok(StepReport {
            iterations: solution.iterations,
            objective: solution.objective,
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

    fn record_active(&mut self, active: &[crate::qp::ActiveConstraint]) {
        self.last_active.clear();
        for a in active {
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
                if let Some(c) = self.constraints.get(o.0) {
                    let name = c.name().to_string();
                    if !self.last_active.contains(&name) {
                        self.last_active.push(name);
                    }
                }
            }
        }
    }
}
