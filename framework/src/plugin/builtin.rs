//! The framework's own registrations: its generic tasks, constraints, states and
//! observers, registered like any linked crate's.

use super::Registrar;

/// Registers every type the framework defines.
fn register(r: &mut Registrar) {
    crate::tasks::register(r);
    crate::constraints::register(r);
    crate::states::register(r);
    crate::observers::register(r);
    super::interface_kind::register(r);
}

crate::register_plugin!(register);
