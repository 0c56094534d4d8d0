//! The controller: robots, tasks, constraints, contacts and the solver, run one step at a time.
//!
//! One step (`Controller::step`): update every robot's kinematics from its control state →
//! update tasks and constraints → assemble the QP over all robots → solve → integrate q̈ on
//! the configuration manifold into the next control state (q, q̇) → desired torques by
//! inverse dynamics. Nothing moves before the solution is checked (module [`guard`]'s
//! list: finite, feasible for the problem, and a command inside every joint's position and
//! velocity limits). A failed, infeasible or refused solve changes nothing but the
//! velocities, which are zeroed (the robot holds its last safe configuration), and returns
//! an error, also kept in [`Controller::step_failure`] for the FSM's states; the problem is
//! kept for a dump (`Controller::last_problem`).

pub mod guard;
mod step;

pub use guard::{
    FEASIBILITY_TOLERANCE, INACCURATE_FEASIBILITY_TOLERANCE, POSITION_TOLERANCE, ROUNDOFF,
    VELOCITY_TOLERANCE,
};
pub use step::{StepError, StepReport, StepTimings};

use crate::contact::{Contact, ContactState};
use crate::datastore::DataStore;
use crate::fsm::FsmContext;
use crate::qp::assembly::CostAccumulator;
use crate::qp::completion::{Completion, CompletionInput};
use crate::qp::constraint::{Constraint, ConstraintRows};
use crate::qp::layout::VariableLayout;
use crate::qp::task::{Task, TaskRows};
use crate::qp::{ActiveSetSolver, QpProblem, QpSolution, QpSolver};
use crate::robot::Robot;
use std::fmt;

/// A task in the controller, with its per-step buffers and completion criterion.
pub struct TaskEntry {
    /// The task.
    pub task: Box<dyn Task>,
    /// This step's rows (error, speed, Jacobian …).
    pub rows: TaskRows,
    /// When the task is done, if it has a criterion.
    pub completion: Option<Completion>,
    /// Controller time when the task was added (s).
    pub added_at: f64,
}

impl TaskEntry {
    /// The completion measures: norms of error and speed over the weighted dimensions.
    pub fn measures(&self, now: f64) -> CompletionInput {
        let w = &self.task.gains().dim_weight;
        let norm = |x: &nalgebra::DVector<f64>| {
            x.iter()
                .zip(w.iter())
                .filter(|(_, &wi)| wi != 0.0)
                .map(|(v, _)| v * v)
                .sum::<f64>()
                .sqrt()
        };
        CompletionInput {
            error_norm: norm(&self.rows.error),
            speed_norm: norm(&self.rows.speed),
            elapsed: now - self.added_at,
        }
    }

    /// True if the task has a completion criterion and it holds.
    pub fn is_complete(&self, now: f64) -> bool {
        self.completion
            .as_ref()
            .is_some_and(|c| c.is_met(&self.measures(now)))
    }
}

/// Owns everything one control step needs.
pub struct Controller {
    /// The robots, in QP order.
    pub robots: Vec<Robot>,
    tasks: Vec<TaskEntry>,
    constraints: Vec<Box<dyn Constraint>>,
    contacts: Vec<Contact>,
    contact_states: Vec<ContactState>,
    /// The robots' free-motion kinematics, shared by the step's constraints.
    free_motion: crate::qp::free_motion::FreeMotion,
    solver: Box<dyn QpSolver + Send>,
    /// Control period (s).
    pub dt: f64,
    /// Controller time (s): `iteration × dt` after each step.
    pub time: f64,
    /// Steps run so far.
    pub iteration: u64,
    /// Weight of the `½ ε ‖x‖²` term that keeps the QP strictly convex.
    pub regularization: f64,
    layout: VariableLayout,
    cost: CostAccumulator,
    rows: ConstraintRows,
    /// This step's QP, its buffers reused from step to step.
    problem: QpProblem,
    /// False when the last step failed before assembling a problem.
    has_problem: bool,
    solution: QpSolution,
    /// Force variables of each contact this step.
    force_counts: Vec<usize>,
    /// Each robot's checked next command.
    next: Vec<step::NextState>,
    /// Scratch of the feasibility check.
    pull: Vec<f64>,
    timings: StepTimings,
    /// Indices of the constraints with an active row at the last solution.
    last_active: Vec<usize>,
    failure: Option<StepError>,
    /// Typed values shared by states and observers.
    pub datastore: DataStore,
}

/// A controller operation named something that does not exist or already exists.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ControllerError {
    /// No task has that name.
    #[error("no task named '{0}'")]
    UnknownTask(String),
    /// No constraint has that name.
    #[error("no constraint named '{0}'")]
    UnknownConstraint(String),
    /// No robot has that name.
    #[error("no robot named '{0}'")]
    UnknownRobot(String),
    /// A task or constraint with that name exists.
    #[error("a {kind} named '{name}' already exists")]
    Duplicate {
        /// `task` or `constraint`.
        kind: &'static str,
        /// The name.
        name: String,
    },
    /// The task exists but is of another type.
    #[error("task '{name}' is a '{actual}', not a {expected}")]
    WrongType {
        /// Task name.
        name: String,
        /// Its type.
        actual: String,
        /// The requested Rust type.
        expected: &'static str,
    },
}

impl fmt::Debug for Controller {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Controller")
            .field(
                "robots",
                &self.robots.iter().map(|r| &r.name).collect::<Vec<_>>(),
            )
            .field("tasks", &self.task_names())
            .field("constraints", &self.constraint_names())
            .field("dt", &self.dt)
            .field("time", &self.time)
            .finish()
    }
}

impl Controller {
    /// An empty controller with period `dt` and the active-set solver.
    pub fn new(dt: f64) -> Controller {
        Controller {
            robots: Vec::new(),
            tasks: Vec::new(),
            constraints: Vec::new(),
            contacts: Vec::new(),
            contact_states: Vec::new(),
            free_motion: Default::default(),
            solver: Box::new(ActiveSetSolver::new()),
            dt,
            time: 0.0,
            iteration: 0,
            regularization: 1e-6,
            layout: VariableLayout::default(),
            cost: CostAccumulator::new(0),
            rows: ConstraintRows::new(0),
            problem: QpProblem::new(nalgebra::DMatrix::zeros(0, 0), nalgebra::DVector::zeros(0)),
            has_problem: false,
            solution: QpSolution::empty(),
            force_counts: Vec::new(),
            next: Vec::new(),
            pull: Vec::new(),
            timings: StepTimings::default(),
            last_active: Vec::new(),
            failure: None,
            datastore: DataStore::default(),
        }
    }

    /// Replaces the QP solver.
    pub fn set_solver(&mut self, solver: Box<dyn QpSolver + Send>) {
        self.solver = solver;
    }

    /// The solver's name.
    pub fn solver_name(&self) -> &'static str {
        self.solver.name()
    }

    /// Adds a robot; returns its index.
    pub fn add_robot(&mut self, robot: Robot) -> usize {
        self.robots.push(robot);
        self.robots.len() - 1
    }

    /// Index of robot `name`.
    pub fn robot_index(&self, name: &str) -> Option<usize> {
        self.robots.iter().position(|r| r.name == name)
    }

    /// Robot `name`.
    pub fn robot(&self, name: &str) -> Result<&Robot, ControllerError> {
        self.robots
            .iter()
            .find(|r| r.name == name)
            .ok_or_else(|| ControllerError::UnknownRobot(name.into()))
    }

    /// Robot `name`, mutably.
    pub fn robot_mut(&mut self, name: &str) -> Result<&mut Robot, ControllerError> {
        self.robots
            .iter_mut()
            .find(|r| r.name == name)
            .ok_or_else(|| ControllerError::UnknownRobot(name.into()))
    }

    /// Adds a task (its name must be new).
    pub fn add_task(
        &mut self,
        task: Box<dyn Task>,
        completion: Option<Completion>,
    ) -> Result<(), ControllerError> {
        if self.has_task(task.name()) {
            return Err(ControllerError::Duplicate {
                kind: "task",
                name: task.name().into(),
            });
        }
        let dim = task.dim();
        self.tasks.push(TaskEntry {
            task,
            rows: TaskRows::new(dim, 0),
            completion,
            added_at: self.time,
        });
        Ok(())
    }

    /// Removes task `name` and returns it.
    pub fn remove_task(&mut self, name: &str) -> Result<Box<dyn Task>, ControllerError> {
        let i = self
            .tasks
            .iter()
            .position(|t| t.task.name() == name)
            .ok_or_else(|| ControllerError::UnknownTask(name.into()))?;
        Ok(self.tasks.remove(i).task)
    }

    /// True if a task is called `name`.
    pub fn has_task(&self, name: &str) -> bool {
        self.tasks.iter().any(|t| t.task.name() == name)
    }

    /// Task entry `name`.
    pub fn task_entry(&self, name: &str) -> Result<&TaskEntry, ControllerError> {
        self.tasks
            .iter()
            .find(|t| t.task.name() == name)
            .ok_or_else(|| ControllerError::UnknownTask(name.into()))
    }

    /// Task entry `name`, mutably (to change its completion criterion).
    pub fn task_entry_mut(&mut self, name: &str) -> Result<&mut TaskEntry, ControllerError> {
        self.tasks
            .iter_mut()
            .find(|t| t.task.name() == name)
            .ok_or_else(|| ControllerError::UnknownTask(name.into()))
    }

    /// Task `name` as its concrete type.
    pub fn task_mut<T: Task>(&mut self, name: &str) -> Result<&mut T, ControllerError> {
        let entry = self.task_entry_mut(name)?;
        // The type's name only on failure: states look their tasks up every cycle.
        let actual = entry.task.type_name();
        entry
            .task
            .downcast_mut::<T>()
            .ok_or_else(|| ControllerError::WrongType {
                name: name.into(),
                actual: actual.to_string(),
                expected: std::any::type_name::<T>(),
            })
    }

    /// Every task entry, in order.
    pub fn tasks(&self) -> &[TaskEntry] {
        &self.tasks
    }

    /// Task names, in order.
    pub fn task_names(&self) -> Vec<String> {
        self.tasks
            .iter()
            .map(|t| t.task.name().to_string())
            .collect()
    }

    /// Adds a constraint (its name must be new).
    pub fn add_constraint(&mut self, c: Box<dyn Constraint>) -> Result<(), ControllerError> {
        if self.constraints.iter().any(|k| k.name() == c.name()) {
            return Err(ControllerError::Duplicate {
                kind: "constraint",
                name: c.name().into(),
            });
        }
        self.constraints.push(c);
        Ok(())
    }

    /// Removes constraint `name` and returns it.
    pub fn remove_constraint(
        &mut self,
        name: &str,
    ) -> Result<Box<dyn Constraint>, ControllerError> {
        let i = self
            .constraints
            .iter()
            .position(|c| c.name() == name)
            .ok_or_else(|| ControllerError::UnknownConstraint(name.into()))?;
        Ok(self.constraints.remove(i))
    }

    /// Constraint `name` as its concrete type.
    pub fn constraint_mut<T: Constraint>(&mut self, name: &str) -> Result<&mut T, ControllerError> {
        let c = self
            .constraints
            .iter_mut()
            .find(|c| c.name() == name)
            .ok_or_else(|| ControllerError::UnknownConstraint(name.into()))?;
        let actual = c.type_name().to_string();
        c.downcast_mut::<T>()
            .ok_or_else(|| ControllerError::WrongType {
                name: name.into(),
                actual,
                expected: std::any::type_name::<T>(),
            })
    }

    /// Constraint names, in order.
    pub fn constraint_names(&self) -> Vec<String> {
        self.constraints
            .iter()
            .map(|c| c.name().to_string())
            .collect()
    }

    /// Adds a contact.
    pub fn add_contact(&mut self, contact: Contact) {
        self.contacts.push(contact);
    }

    /// Removes every contact whose label is `label` (see [`Contact::label`]); returns how many.
    pub fn remove_contact(&mut self, label: &str) -> usize {
        let before = self.contacts.len();
        self.contacts.retain(|c| c.label() != label);
        before - self.contacts.len()
    }

    /// The contacts.
    pub fn contacts(&self) -> &[Contact] {
        &self.contacts
    }

    /// This step's contact geometry.
    pub fn contact_states(&self) -> &[ContactState] {
        &self.contact_states
    }

    /// The last QP assembled (for dumps and `tact qp replay`).
    pub fn last_problem(&self) -> Option<&QpProblem> {
        self.has_problem.then_some(&self.problem)
    }

    /// Why the last step was refused, if it was: set by a failed step (the robots then
    /// hold), cleared by the next successful one. A state's `stop`, called when the run
    /// safe-stops after a failed step, reads it here to tell a safe stop from a user's
    /// interruption.
    pub fn step_failure(&self) -> Option<&StepError> {
        self.failure.as_ref()
    }

    /// Timings of the last step.
    pub fn timings(&self) -> StepTimings {
        self.timings
    }

    /// Names of the constraints with an active row at the last solution.
    pub fn active_constraints(&self) -> impl Iterator<Item = &str> + '_ {
        self.last_active.iter().map(|&i| self.constraints[i].name())
    }

    /// The variable layout of the last step.
    pub fn layout(&self) -> &VariableLayout {
        &self.layout
    }
}

impl FsmContext for Controller {
    fn dt(&self) -> f64 {
        self.dt
    }

    fn datastore(&mut self) -> &mut DataStore {
        &mut self.datastore
    }
}
