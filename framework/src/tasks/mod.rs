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
pub use posture::{PostureTask, SavedStiffness};
pub use relative::RelativeTransformTask;
pub use transform::{OrientationTask, PositionTask, TransformTask};
pub use wrench::{find_contact, generators_per_point, read_contact, ContactRef, WrenchTask};
