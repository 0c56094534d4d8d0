//! The generic task catalogue (SPEC §2).

mod admittance;
mod build;
mod com;
mod common;
mod gaze;
mod pbvs;
mod posture;
mod relative;
mod transform;
mod wrench;

pub use admittance::AdmittanceTask;
pub use build::{constraint_from_config, task_from_config};
pub use com::CoMTask;
pub use common::{
    log_jacobian, log_jacobian_dot, read_gains, rotation_exp, rotation_log, ControlFrame,
};
pub use gaze::GazeTask;
pub use pbvs::PbvsTask;
pub use posture::{JointTarget, PostureTask, PostureTaskConfig, SavedStiffness};
pub use relative::RelativeTransformTask;
pub use transform::{OrientationTask, PositionTask, TransformTask};
pub use wrench::{find_contact, generators_per_point, read_contact, ContactRef, WrenchTask};

/// Registers the task types of this catalogue.
pub(crate) fn register(r: &mut crate::plugin::Registrar) {
    admittance::register(r);
    com::register(r);
    gaze::register(r);
    pbvs::register(r);
    posture::register(r);
    relative::register(r);
    transform::register(r);
    wrench::register(r);
}
