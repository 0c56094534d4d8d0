//! FSM states of the thesis' physical-assistance experiments: navigating to a seated or
//! lying person from body tracking, communicating intent, making and removing guarded
//! contacts detected by the contact observer, handing objects over, and moving away
//! (thesis Ch. 4 and Appendix A.4).

pub mod contact_states;
pub mod handover;
pub mod intent;
pub mod navigation;
pub mod retreat;
