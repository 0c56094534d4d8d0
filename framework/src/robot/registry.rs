//! Robot module lookups (the modules are registered like every other plugin type).

use super::RobotModule;

/// The module registered under `name` (by a linked crate or a loaded plugin), if any.
pub fn find_robot_module(name: &str) -> Option<Box<dyn RobotModule>> {
    crate::plugin::robot_module(name).ok()
}

/// Every registered robot module name, sorted.
pub fn robot_module_names() -> Vec<&'static str> {
    crate::plugin::robot_module_names()
}
