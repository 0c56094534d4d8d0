//! The generic task catalogue (SPEC §2).

mod admittance;
mod build;
mod com;
mod common;
mod frame_target;
mod gaze;
mod pbvs;
mod posture;
mod relative;
mod transform;
mod wrench;

pub use admittance::{AdmittanceGain, AdmittanceTask, AdmittanceTaskConfig};
pub use build::{constraint_from_config, task_from_config};
pub use com::{CoMTask, CoMTaskConfig};
pub use common::{
    log_jacobian, log_jacobian_dot, rotation_exp, rotation_log, ControlFrame, OffsetConfig,
};
pub use gaze::{GazeTask, GazeTaskConfig};
pub use pbvs::{PbvsTask, PbvsTaskConfig};
pub use posture::{JointTarget, PostureTask, PostureTaskConfig, SavedStiffness};
pub use relative::{RelativeTransformTask, RelativeTransformTaskConfig};
pub use transform::{FrameTaskConfig, OrientationTask, PositionTask, TransformTask};
pub use wrench::{find_contact, generators_per_point, ContactRef, WrenchTask, WrenchTaskConfig};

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
