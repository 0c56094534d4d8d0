//! The task interface: a task is a weighted least-squares objective on the QP variables.
//!
//! A servo task reports its error `e = target − actual`, its speed `ẋ = J q̇`, its Jacobian
//! `J` over the QP variables and its bias `J̇ q̇`; the assembly turns them into the cost
//! `½ w ‖√W (J x + J̇q̇ − ẍ*)‖²` with the desired acceleration
//! `ẍ* = K e + D (ẋ_ref − ẋ) + ẍ_ref` (stiffness K, damping D = 2√K unless set). A direct
//! task gives `J` and a target `r` and costs `½ w ‖√W (J x − r)‖²` (e.g. a wrench objective
//! on contact forces).

use super::layout::VariableLayout;
use crate::robot::Robot;
use nalgebra::{DMatrix, DVector};
use std::any::Any;
use std::ops::Range;
use thiserror::Error;

/// What tasks and constraints see of the controller during an update.
pub struct QpContext<'a> {
    /// Every robot, kinematics up to date.
    pub robots: &'a [Robot],
    /// The variable layout of this step's QP.
    pub layout: &'a VariableLayout,
    /// Control period (s).
    pub dt: f64,
    /// Controller time (s).
    pub time: f64,
    /// This step's contact geometry, one entry per contact of the controller.
    pub contacts: &'a [crate::contact::ContactState],
    /// The robots' kinematics after this step at zero acceleration, computed once for every
    /// constraint that asks (`&FreeMotion::default()` where no controller keeps one).
    pub free_motion: &'a super::free_motion::FreeMotion,
}

impl QpContext<'_> {
    /// Index of the controlled robot called `name`: `None` for an observed robot too, which
    /// has no QP variables for a task or constraint to act on.
    pub fn robot_index(&self, name: &str) -> Option<usize> {
        self.robots
            .iter()
            .position(|r| r.name == name && !r.is_observed())
    }

    /// Index of the robot called `name`, controlled or observed: for constraints that take
    /// an observed robot's motion as known (collision avoidance).
    pub fn any_robot_index(&self, name: &str) -> Option<usize> {
        self.robots.iter().position(|r| r.name == name)
    }
}

/// A task or constraint could not update.
#[derive(Debug, Error, Clone, PartialEq)]
#[error("{kind} '{name}': {message}")]
pub struct UpdateError {
    /// `task` or `constraint`.
    pub kind: &'static str,
    /// The task's or constraint's name.
    pub name: String,
    /// What went wrong.
    pub message: String,
}

impl UpdateError {
    /// An error of task `name`.
    pub fn task(name: &str, message: impl Into<String>) -> Self {
        Self {
            kind: "task",
            name: name.to_string(),
            message: message.into(),
        }
    }

    /// An error of constraint `name`.
    pub fn constraint(name: &str, message: impl Into<String>) -> Self {
        Self {
            kind: "constraint",
            name: name.to_string(),
            message: message.into(),
        }
    }
}

/// Stiffness, damping and weights of a task.
#[derive(Clone, Debug, PartialEq)]
pub struct TaskGains {
    /// Per-dimension stiffness K.
    pub stiffness: DVector<f64>,
    /// Per-dimension damping D.
    pub damping: DVector<f64>,
    /// Task weight w.
    pub weight: f64,
    /// Per-dimension weights W (0 frees a dimension).
    pub dim_weight: DVector<f64>,
}

impl TaskGains {
    /// Gains of a `dim`-dimensional task: uniform stiffness, damping 2√K, unit dim weights.
    pub fn new(dim: usize, stiffness: f64, weight: f64) -> Self {
        Self {
            stiffness: DVector::from_element(dim, stiffness),
            damping: DVector::from_element(dim, 2.0 * stiffness.sqrt()),
            weight,
            dim_weight: DVector::from_element(dim, 1.0),
        }
    }

    /// Sets a uniform stiffness and resets the damping to 2√K (mc_rtc's `stiffness(k)`).
    pub fn set_stiffness(&mut self, k: f64) {
        self.stiffness.fill(k);
        self.damping.fill(2.0 * k.sqrt());
    }

    /// Resizes to `dim` dimensions keeping the first entries' values.
    pub fn resize(&mut self, dim: usize) {
        let k = self.stiffness.get(0).copied().unwrap_or(1.0);
        let d = self.damping.get(0).copied().unwrap_or(2.0);
        self.stiffness = DVector::from_element(dim, k);
        self.damping = DVector::from_element(dim, d);
        self.dim_weight = DVector::from_element(dim, 1.0);
    }
}

/// How a task's rows enter the cost.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Objective {
    /// Acceleration servo on the error (stiffness and damping apply).
    Servo,
    /// Direct least squares `J x ≈ r` with `r` in `TaskRows::reference_acceleration`.
    Direct,
}

/// What a task computed this step; buffers are sized by the controller.
#[derive(Clone, Debug)]
pub struct TaskRows {
    /// Error `e = target − actual` (dim).
    pub error: DVector<f64>,
    /// Task-space velocity `ẋ = J q̇` (dim).
    pub speed: DVector<f64>,
    /// Jacobian over the QP variables (dim × n); only `columns` may be nonzero.
    pub jacobian: DMatrix<f64>,
    /// The columns the Jacobian touches.
    pub columns: Range<usize>,
    /// When set, row `i` of the Jacobian is the unit row of column `selection[i]` and
    /// `jacobian` is not read (posture-like tasks: cheaper assembly).
    pub selection: Option<Vec<usize>>,
    /// `J̇ q̇` (dim).
    pub bias: DVector<f64>,
    /// Feed-forward task velocity ẋ_ref (dim).
    pub reference_velocity: DVector<f64>,
    /// Feed-forward task acceleration ẍ_ref, or the target `r` of a direct task (dim).
    pub reference_acceleration: DVector<f64>,
    /// How the rows enter the cost.
    pub objective: Objective,
    /// The selection buffer of the previous step, kept for [`TaskRows::select`].
    spare_selection: Vec<usize>,
}

impl TaskRows {
    /// Zeroed buffers for a `dim`-dimensional task over `n` variables.
    pub fn new(dim: usize, n: usize) -> Self {
        Self {
            error: DVector::zeros(dim),
            speed: DVector::zeros(dim),
            jacobian: DMatrix::zeros(dim, n),
            columns: 0..n,
            selection: None,
            bias: DVector::zeros(dim),
            reference_velocity: DVector::zeros(dim),
            reference_acceleration: DVector::zeros(dim),
            objective: Objective::Servo,
            spare_selection: Vec::new(),
        }
    }

    /// Zeroes every buffer and forgets the selection (keeping its allocation), before a
    /// task's update.
    pub fn clear(&mut self) {
        self.error.fill(0.0);
        self.speed.fill(0.0);
        self.bias.fill(0.0);
        self.jacobian.fill(0.0);
        self.reference_velocity.fill(0.0);
        self.reference_acceleration.fill(0.0);
        self.columns = 0..self.jacobian.ncols();
        if let Some(mut s) = self.selection.take() {
            s.clear();
            self.spare_selection = s;
        }
    }

    /// Sets an empty selection (see [`TaskRows::selection`]) and returns it to fill; it
    /// reuses the previous step's buffer, so filling it allocates nothing.
    pub fn select(&mut self) -> &mut Vec<usize> {
        let mut s = std::mem::take(&mut self.spare_selection);
        s.clear();
        self.selection.insert(s)
    }

    /// Resizes (and zeroes) for `dim` rows over `n` variables if the shape changed.
    pub fn reshape(&mut self, dim: usize, n: usize) {
        if self.jacobian.shape() != (dim, n) {
            let spare = std::mem::take(&mut self.spare_selection);
            *self = TaskRows::new(dim, n);
            self.spare_selection = spare;
        }
    }

    /// The desired task acceleration `ẍ* − J̇q̇` (servo) or `r` (direct), per row.
    pub fn target(&self, gains: &TaskGains, i: usize) -> f64 {
        match self.objective {
            Objective::Servo => {
                gains.stiffness[i] * self.error[i]
                    + gains.damping[i] * (self.reference_velocity[i] - self.speed[i])
                    + self.reference_acceleration[i]
                    - self.bias[i]
            }
            Objective::Direct => self.reference_acceleration[i],
        }
    }
}

/// Lets trait objects be downcast to their concrete type (to retarget a task from a state).
pub trait AsAny: Any {
    /// `self` as `&dyn Any`.
    fn as_any(&self) -> &dyn Any;
    /// `self` as `&mut dyn Any`.
    fn as_any_mut(&mut self) -> &mut dyn Any;
}

impl<T: Any> AsAny for T {
    fn as_any(&self) -> &dyn Any {
        self
    }
    fn as_any_mut(&mut self) -> &mut dyn Any {
        self
    }
}

/// A QP objective term (posture, CoM, end-effector pose, gaze, …).
pub trait Task: AsAny + Send {
    /// Instance name (unique in a controller).
    fn name(&self) -> &str;
    /// Registered type name (e.g. `posture`).
    fn type_name(&self) -> &'static str;
    /// Number of rows.
    fn dim(&self) -> usize;
    /// Gains.
    fn gains(&self) -> &TaskGains;
    /// Gains, to change them.
    fn gains_mut(&mut self) -> &mut TaskGains;
    /// Computes this step's error, speed, Jacobian and bias into `rows` (already sized
    /// `dim × ctx.layout.len()` and zeroed).
    fn update(&mut self, ctx: &QpContext, rows: &mut TaskRows) -> Result<(), UpdateError>;
    /// Sets the target to the current value (error zero). The default does nothing: for a
    /// task whose target is not a value of the robot's state.
    fn reset(&mut self, _ctx: &QpContext) -> Result<(), UpdateError> {
        Ok(())
    }
}

impl dyn Task {
    /// The task as its concrete type, if it is one.
    pub fn downcast_ref<T: Task>(&self) -> Option<&T> {
        self.as_any().downcast_ref::<T>()
    }

    /// The task as its concrete type, mutably, if it is one.
    pub fn downcast_mut<T: Task>(&mut self) -> Option<&mut T> {
        self.as_any_mut().downcast_mut::<T>()
    }
}
