//! Generic FSM states acting on the [`Controller`](crate::controller::Controller):
//! `Posture`, `MetaTasks`, `Say`, `Show` (plus the executor's `Pause`, `Parallel`, `Meta`).

mod devices;
mod meta_tasks;
mod posture;

pub use devices::{DeviceCommand, DeviceCommandState, Image, Say, Show, Speech};
pub use meta_tasks::MetaTasks;
pub use posture::PostureState;

/// Registers the framework's generic states.
pub(crate) fn register(r: &mut crate::plugin::Registrar) {
    r.state_fn("Posture", |spec| {
        Ok(Box::new(PostureState::new(&spec.name)))
    });
    r.state_fn("MetaTasks", |spec| Ok(Box::new(MetaTasks::new(&spec.name))));
    r.state_fn("Say", |spec| Ok(Box::new(Say::new(&spec.name))));
    r.state_fn("Show", |spec| Ok(Box::new(Show::new(&spec.name))));
}
