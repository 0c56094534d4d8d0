//! The simulation agent plugin kind: what `[[simulation.agents]] type = "…"` names.
//!
//! An agent type (see [`crate::agent`]) registers with
//! [`Registrar::agent`](super::Registrar::agent) or
//! [`Registrar::agent_fn`](super::Registrar::agent_fn), from a linked crate or a dynamic
//! plugin alike; a simulator builds agents with [`make_agent`].

use super::registrar::{AgentMaker, Entry, Maker};
use super::{Kind, PluginError};
use crate::agent::{AgentSetup, SimAgent};
use toml::Table;

/// A registered simulation agent type.
#[derive(Clone)]
pub struct AgentRegistration {
    /// Name used in manifests (`type = "seated_person"`).
    pub type_name: &'static str,
    /// Crate or library that registered it.
    pub origin: &'static str,
    /// The factory; the agents it builds are guarded against panics.
    make: AgentMaker,
}

/// The agent type registered under `type_name`, or an error listing the registered ones
/// with the closest match.
pub fn find_agent(type_name: &str) -> Result<AgentRegistration, PluginError> {
    match super::find(Kind::Agent, type_name) {
        Some(Entry {
            name,
            origin,
            make: Maker::Agent(make),
            ..
        }) => Ok(AgentRegistration {
            type_name: name,
            origin,
            make,
        }),
        _ => Err(super::unknown(Kind::Agent, type_name)),
    }
}

impl AgentRegistration {
    /// Builds an agent from its table (without `type`).
    pub fn make(
        &self,
        config: &Table,
        setup: &AgentSetup<'_>,
    ) -> Result<Box<dyn SimAgent>, crate::config::ConfigError> {
        (self.make)(config, setup)
    }
}

/// Builds an agent of registered type `type_name` from its table (`type` removed: the
/// registry's business, not the agent's).
pub fn make_agent(
    type_name: &str,
    config: &Table,
    setup: &AgentSetup<'_>,
) -> Result<Box<dyn SimAgent>, PluginError> {
    let r = find_agent(type_name)?;
    let mut own = config.clone();
    own.remove("type");
    Ok(r.make(&own, setup)?)
}

/// Every registered agent type name (static and dynamic), sorted.
pub fn agent_types() -> Vec<&'static str> {
    super::names_of(Kind::Agent)
}
