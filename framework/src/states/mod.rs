//! Every FSM state the framework ships, in one place.
//!
//! - For any context (the [`Fsm`](crate::fsm::Fsm)'s built-ins, registered by
//!   [`StateFactory::with_builtins`](crate::fsm::StateFactory::with_builtins)): [`Pause`],
//!   [`Parallel`], [`Meta`] (a nested FSM).
//! - Acting on the [`Controller`](crate::controller::Controller), registered by name:
//!   `Posture` ([`PostureState`]), [`MetaTasks`], [`Say`], [`Show`].

mod devices;
mod meta;
mod meta_tasks;
mod parallel;
mod pause;
mod posture;

pub use devices::{DeviceCommand, DeviceCommandState, Image, Say, Show, Speech};
pub use meta::Meta;
pub use meta_tasks::MetaTasks;
pub use parallel::{Parallel, Until};
pub use pause::{pause_steps, Pause, PauseConfig};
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

/// The configuration schema of built-in state `name`, if it has a typed one.
pub fn builtin_schema(name: &str) -> Option<schemars::Schema> {
    match name {
        "Pause" => Some(crate::config::typed::schema_for::<PauseConfig>()),
        _ => None,
    }
}
