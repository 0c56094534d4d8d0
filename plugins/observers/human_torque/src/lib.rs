//! Adaptive humanoid-to-human motion assistance (thesis Ch. 5), on tact-framework alone.
//!
//! - [`limb`]: the dynamics of the assisted joints of a human model, the others locked.
//! - [`scaption`]: the seated shoulder scaption: minimum-jerk reference, its task torque by
//!   inverse dynamics (eq. 5.1), the frail person who cannot follow it.
//! - [`nn`]: the n-12-1 networks (task torque, eq. 5.4; experience model, eq. 5.12),
//!   trained by back-propagation and Adam, saved as JSON.
//! - [`observer`]: the human-torque observer (eq. 5.5–5.11) and initial guess (eq. 5.20).
//! - [`experience`]: experience-based prediction, the confidence-weight rule and fusion
//!   (eq. 5.12–5.14), and the assistive torque (eq. 5.15).
//! - [`closed_loop`]: the offline loop (unassisted, trial 1, trial 2) with the assistive
//!   torque applied ideally; [`report`]: its files and the JSON report.
//!
//! - [`agent`]: the simulation agent `frail_person` (the frail person in the simulator);
//!   [`plugin`]: the observer `human_torque` and the FSM state `AssistTrial`, which run
//!   the observer, predictor and eq. 5.15 inside `tact run` on the simulated person.
//!
//! The MQP realisation (eq. 5.16–5.19: Pepper's contact force through an admittance task)
//! is not here yet: the target τ_a* is published, nothing applies it.

pub mod agent;
pub mod closed_loop;
pub mod experience;
pub mod limb;
pub mod log_report;
pub mod nn;
pub mod observer;
pub mod plugin;
pub mod report;
pub mod scaption;

tact_framework::register_plugin!(plugin::register);
