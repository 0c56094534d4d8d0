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
pub use pause::{pause_steps, Pause};
pub use posture::PostureState;

crate::register_state!("Posture", |spec| Ok(Box::new(PostureState::new(
    &spec.name
))));
crate::register_state!("MetaTasks", |spec| Ok(Box::new(MetaTasks::new(&spec.name))));
crate::register_state!("Say", |spec| Ok(Box::new(Say::new(&spec.name))));
crate::register_state!("Show", |spec| Ok(Box::new(Show::new(&spec.name))));
