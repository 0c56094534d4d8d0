//! Pepper-specific QP objectives and constraints for tact (mc_pepper's plugins, A.2.2).
//!
//! - [`CoMRelativeBodyTask`] (`type = "com_relative_body"`): the centre of mass held at a
//!   target offset from a body (by default the mobile base `base_link`), so the base can
//!   drive around while the CoM objective stays in the QP.
//! - [`BoundedAccelerationConstraint`] (`type = "bounded_base_acceleration"`): bounds on
//!   the mobile base's acceleration and speed (the wheels' limits, eq. 4.1e).
//! - [`scenario`]: the benchmark scenarios of `tact bench step` and `cargo bench --bench
//!   step`, assembled from the registries by name.
//!
//! The crate depends on the core only; it finds the Pepper module (and the other task and
//! constraint types the scenarios use) by name at run time.

mod bounded_acceleration;
mod com_relative_body;
pub mod scenario;

pub use bounded_acceleration::{
    BaseLimits, BaseLimitsConfig, BoundedAccelerationConstraint,
    BoundedAccelerationConstraintConfig, LinearBound, LinearBoundConfig,
};
pub use com_relative_body::{relative_com, CoMRelativeBodyTask, CoMRelativeBodyTaskConfig};
