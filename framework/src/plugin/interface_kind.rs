//! The interface plugin kind: what `[controller] interface = "…"` names.
//!
//! An interface type (the simulator, a bridge to a real robot, a network link) registers
//! a factory under a name, statically with [`register_interface!`](crate::register_interface)
//! or from a dynamic plugin with [`Registrar::interface`](super::Registrar::interface).
//! The factory receives its manifest table (see [`InterfaceRegistration::table`]), the
//! controller the manifest built and the run's seed. `kinematic` is registered here, by
//! the framework itself; the simulator `sim` by the tact-sim crate.

use std::sync::Mutex;

use super::{Kind, Origin, PluginError, Registration};
use crate::config::ConfigError;
use crate::controller::Controller;
use crate::interface::{Interface, KinematicInterface};
use toml::Table;

/// Builds an interface from its manifest table, the built controller and the run's seed.
pub type InterfaceFactory =
    fn(config: &Table, ctl: &Controller, seed: u64) -> Result<Box<dyn Interface>, ConfigError>;

/// An interface type registered with `register_interface!` or [`super::Registrar::interface`].
pub struct InterfaceRegistration {
    /// Name used in manifests (`interface = "sim"`).
    pub name: &'static str,
    /// The manifest's top-level table handed to the factory (`simulation` for the
    /// simulator, `interface` for any other); an absent table is passed empty.
    pub table: &'static str,
    /// Crate that registered it.
    pub origin: &'static str,
    /// The factory.
    pub make: InterfaceFactory,
}

inventory::collect!(InterfaceRegistration);

/// Registers an interface type: `register_interface!("sim", "simulation", factory)`, the
/// second argument naming the manifest table the factory reads.
#[macro_export]
macro_rules! register_interface {
    ($name:expr, $table:expr, $make:expr) => {
        $crate::inventory::submit! {
            $crate::plugin::InterfaceRegistration {
                name: $name,
                table: $table,
                origin: env!("CARGO_PKG_NAME"),
                make: $make,
            }
        }
    };
}

/// The name of the built-in open-loop interface (measured = desired).
pub const KINEMATIC_INTERFACE: &str = "kinematic";

crate::register_interface!(KINEMATIC_INTERFACE, "interface", |_, _, _| Ok(Box::new(
    KinematicInterface
)));

/// Interfaces registered by dynamic plugins, leaked to `&'static` as the other kinds are.
static RUNTIME: Mutex<Vec<&'static InterfaceRegistration>> = Mutex::new(Vec::new());

fn runtime() -> std::sync::MutexGuard<'static, Vec<&'static InterfaceRegistration>> {
    // `commit` only pushes: a panic while holding the lock leaves nothing half-updated.
    RUNTIME.lock().unwrap_or_else(|e| e.into_inner())
}

/// The interface type registered under `name` (static or dynamic).
pub fn interface_factory(name: &str) -> Option<&'static InterfaceRegistration> {
    inventory::iter::<InterfaceRegistration>
        .into_iter()
        .find(|r| r.name == name)
        .or_else(|| runtime().iter().copied().find(|r| r.name == name))
}

/// The interface type registered under `name`, or an error listing the registered ones
/// with the closest match.
pub fn find_interface(name: &str) -> Result<&'static InterfaceRegistration, PluginError> {
    interface_factory(name).ok_or_else(|| super::unknown(Kind::Interface, name))
}

/// Every registered interface name (static and dynamic), sorted.
pub fn interface_types() -> Vec<&'static str> {
    super::names_of(Kind::Interface)
}

/// The dotted path, within the interface's table, of the key a factory's configuration
/// error names: nested tables are read as their own configs, whose owner strings list the
/// tables in backquotes (`simulation \`human.look_at\`` + `frame` → `human.look_at.frame`).
pub fn config_error_path(e: &ConfigError) -> String {
    let mut parts: Vec<&str> = e.owner.split('`').skip(1).step_by(2).collect();
    if !e.key.is_empty() {
        parts.push(&e.key);
    }
    parts.join(".")
}

/// The static registrations, for listings.
pub(crate) fn static_registrations() -> impl Iterator<Item = Registration> {
    inventory::iter::<InterfaceRegistration>
        .into_iter()
        .map(|r| Registration {
            kind: Kind::Interface,
            name: r.name,
            origin: Origin::Crate(r.origin),
        })
}

/// The dynamic registrations, for listings and duplicate checks.
pub(crate) fn runtime_registrations() -> Vec<Registration> {
    runtime()
        .iter()
        .map(|r| Registration {
            kind: Kind::Interface,
            name: r.name,
            origin: Origin::Library(r.origin),
        })
        .collect()
}

/// Commits a checked plugin's interface registrations.
pub(crate) fn commit(registrations: Vec<InterfaceRegistration>) {
    runtime().extend(registrations.into_iter().map(|r| &*Box::leak(Box::new(r))));
}
