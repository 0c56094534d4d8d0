//! The quadratic programs solved each control step, and their solvers.
//!
//! - [`QpProblem`]: dense `½xᵀHx + gᵀx` with equalities, two-sided rows and bounds, with
//!   validation and a JSON dump format.
//! - [`QpSolver`]: the backend interface; [`ActiveSetSolver`] (our Goldfarb–Idnani dual
//!   active-set method, warm-started across control steps: the fast default) and
//!   [`ClarabelSolver`] (the interior-point reference backend). Every solve ends: an
//!   iteration cap and a time budget bound both backends, and a problem they cannot solve
//!   (infeasible, unbounded, non-convex `H`, out of budget, numerical trouble) comes back
//!   with a [`QpStatus`] saying so, never as `Solved`; malformed or non-finite data are
//!   refused with a [`QpError`] naming the entry.
//! - [`generate`]: synthetic whole-body-like problems for tests and benchmarks.

pub mod active_set;
pub mod assembly;
pub mod clarabel_backend;
pub mod completion;
pub mod constraint;
pub mod free_motion;
pub mod generate;
pub mod layout;
pub mod problem;
pub mod solver;
pub mod task;

pub use active_set::{ActiveSetSettings, ActiveSetSolver};
pub use clarabel_backend::ClarabelSolver;
pub use problem::{ProblemError, QpProblem};
pub use solver::{ActiveConstraint, ConstraintId, QpError, QpSolution, QpSolver, QpStatus};
