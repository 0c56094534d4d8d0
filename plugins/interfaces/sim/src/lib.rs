//! tact-sim: the simulated plant behind the robot interface (SPEC §4, §6), registered as
//! the interface type `sim` (`[controller] interface = "sim"`, the default), which reads
//! the manifest's `[simulation]` table.
//!
//! - [`actuator`]: the per-joint position servo, geared DC motor, motor–link backlash and
//!   friction (thesis §1.3, eq. 1.2–1.9). These are the effects that make the joint
//!   tracking error carry contact information; the rigid-body simulator integrates the
//!   links and applies the torque each actuator returns.
//! - [`Simulation`]: the simulator itself, an [`Interface`](tact_framework::interface::Interface)
//!   built from the manifest's `[simulation]` table. Every robot of the controller gets a
//!   plant (its own `q`, `v`, actuator states), integrated by rigid-body dynamics at an
//!   internal step inside each control period; scripted touches and penalty contacts
//!   between robots and static obstacles push on them; simulation agents (a plugin kind,
//!   [`tact_framework::agent`], e.g. tact-person's `seated_person`) drive the robots they
//!   own; a body tracker publishes a tracked robot's pelvis and head in a robot camera
//!   frame; device commands are recorded and touch sensors fire on contact (bumpers by
//!   side, stopping the base). See [`simulation`] for the keys and the datastore names.

pub mod actuator;
mod body;
mod contact;
pub mod devices;
mod linalg;
pub mod settings;
pub mod simulation;
pub mod tracker;

pub use body::Drive;
pub use contact::{ContactParty, SimContact, HUMAN_CONTACT_FORCE, SIM_CONTACTS};
pub use devices::{DeviceAction, DeviceCommand, DeviceEvent, DEVICE_COMMANDS};
pub use simulation::{manifest_key, Simulation};
pub use tact_framework::robot::BaseLimits;
pub use tracker::{TrackedFrame, TrackerSample, TRACKER_HEAD, TRACKER_PELVIS, TRACKER_VISIBLE};

/// Registers the simulator as the interface `sim`, configured by `[simulation]`.
fn register(r: &mut tact_framework::plugin::Registrar) {
    r.interface_typed::<settings::SimulationConfig>("sim", "simulation", |table, ctl, seed| {
        Ok(Box::new(Simulation::from_config(table, ctl, seed)?))
    });
}

tact_framework::register_plugin!(register);
