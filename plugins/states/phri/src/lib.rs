//! FSM states of the thesis' physical-assistance experiments: navigating to a seated or
//! lying person from body tracking, communicating intent, making and removing guarded
//! contacts detected by the contact observer, handing objects over, and moving away
//! (thesis Ch. 4 and Appendix A.4).
//!
//! - [`navigation`] — `NavigateToHuman` (PBVS on the mobile base towards a pose fixed in the
//!   tracked pelvis frame, gaze on the head, tracking-loss handling);
//! - [`intent`] — `IntentCommunication` (speech, tablet image, arm gesture, and the person
//!   must have looked at the tablet);
//! - [`retreat`] — `MoveAway` (bounded base motion to a pose relative to where the base is)
//!   and `ThankYou`;
//! - `contact_states`, `handover` — pre-contact, guarded contact, contact removal and
//!   gripper/handover states.
//!
//! The states, their keys and the `examples/phri_init.toml` FSM are described in this
//! crate's README.

pub mod contact_states;
pub mod handover;
pub mod intent;
pub mod navigation;
pub mod retreat;
pub mod support;

/// Registers this crate's types.
fn register(r: &mut tact_framework::plugin::Registrar) {
    contact_states::register(r);
    handover::register(r);
    intent::register(r);
    navigation::register(r);
    retreat::register(r);
}

tact_framework::register_plugin!(register);
