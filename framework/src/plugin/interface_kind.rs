//! The interface plugin kind: what `[controller] interface = "…"` names.
//!
//! An interface type (the simulator, a bridge to a real robot, a network link) registers
//! a factory under a name with [`Registrar::interface`](super::Registrar::interface) or
//! [`Registrar::interface_fn`](super::Registrar::interface_fn), from a linked crate or a
//! dynamic plugin alike.
//! The factory receives its manifest table (see [`InterfaceRegistration::table`]), the
//! controller the manifest built and the run's seed. `kinematic` is registered here, by
//! the framework itself; the simulator `sim` by the tact-sim crate.

use super::registrar::Maker;
use super::{Kind, PluginError, Registrar};
use crate::config::ConfigError;
use crate::controller::Controller;
use crate::interface::{Interface, KinematicInterface};
use toml::Table;

/// Builds an interface from its manifest table, the built controller and the run's seed.
pub type InterfaceFactory =
    fn(config: &Table, ctl: &Controller, seed: u64) -> Result<Box<dyn Interface>, ConfigError>;

/// An interface type registered with [`Registrar::interface`] or [`Registrar::interface_fn`].
#[derive(Clone, Copy)]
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

/// The name of the built-in open-loop interface (measured = desired).
pub const KINEMATIC_INTERFACE: &str = "kinematic";

/// The `kinematic` interface's keys: none. Its factory ignores the `[interface]` table,
/// which belongs to the interface that `tact run --kinematic` replaces.
#[derive(serde::Deserialize, serde::Serialize, schemars::JsonSchema)]
pub struct KinematicConfig {}

/// Registers the built-in `kinematic` interface.
pub(crate) fn register(r: &mut Registrar) {
    r.interface_typed::<KinematicConfig>(KINEMATIC_INTERFACE, "interface", |_, _, _| {
        Ok(Box::new(KinematicInterface))
    });
}

/// The interface type registered under `name` (static or dynamic).
pub fn interface_factory(name: &str) -> Option<InterfaceRegistration> {
    match super::find(Kind::Interface, name)? {
        super::registrar::Entry {
            name,
            origin,
            make: Maker::Interface(table, make),
            ..
        } => Some(InterfaceRegistration {
            name,
            table,
            origin,
            make,
        }),
        _ => None,
    }
}

/// The interface type registered under `name`, or an error listing the registered ones
/// with the closest match.
pub fn find_interface(name: &str) -> Result<InterfaceRegistration, PluginError> {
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
