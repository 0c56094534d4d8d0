//! Contact detection from joint encoders alone (thesis Ch. 1–2).
//!
//! The measured tracking error `ε = q_d − q` of a low-gain position-servoed joint is
//! compared with the error expected for free motion, `ε_exp = model(features of the desired
//! motion)`; the residual `r = ε − ε_exp`, median-filtered, exceeds a threshold on contact.
//! The expected-error models live in [`model`] behind the [`model::ErrorModel`] trait;
//! [`training`] trains them from free-motion logs.

pub mod compliance;
pub mod compliant_state;
pub mod evaluation;
pub mod features;
pub mod filter;
pub mod model;
pub mod model_set;
pub mod motion;
pub mod observer;
pub mod training;

/// Registers this crate's types.
fn register(r: &mut tact_framework::plugin::Registrar) {
    compliance::register(r);
    compliant_state::register(r);
    motion::register(r);
    observer::register(r);
}

tact_framework::register_plugin!(register);
