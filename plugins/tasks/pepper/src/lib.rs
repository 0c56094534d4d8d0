//! Pepper-specific QP objectives and constraints for tact (mc_pepper's plugins, A.2.2).
//!
//! - [`CoMRelativeBodyTask`] (`type = "com_relative_body"`): the centre of mass held at a
//!   target offset from a body (by default the mobile base `base_link`), so the base can
//!   drive around while the CoM objective stays in the QP.
//! - [`BoundedAccelerationConstraint`] (`type = "bounded_base_acceleration"`): bounds on
//!   the mobile base's acceleration and speed (the wheels' limits, eq. 4.1e).
//! - [`BaseTargetTask`] (`type = "base_target"`): the planar base driven to a pose
//!   `(x, y, yaw)` (the benchmark manifests' base task, examples/bench/).
//!
//! The crate depends on the core only; it finds the Pepper module by name at run time.

mod base_target;
mod bounded_acceleration;
mod com_relative_body;

pub use base_target::BaseTargetTask;
pub use bounded_acceleration::{
    BaseLimits, BaseLimitsConfig, BoundedAccelerationConstraint,
    BoundedAccelerationConstraintConfig, LinearBound, LinearBoundConfig,
};
pub use com_relative_body::{relative_com, CoMRelativeBodyTask, CoMRelativeBodyTaskConfig};

/// Registers this crate's types.
fn register(r: &mut tact_framework::plugin::Registrar) {
    base_target::register(r);
    bounded_acceleration::register(r);
    com_relative_body::register(r);
}

tact_framework::register_plugin!(register);
