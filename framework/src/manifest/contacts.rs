//! The `[[contacts]]` section: contacts between robot surfaces or with the world.

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};
use toml::{Table, Value};

use super::{Manifest, ManifestError};
use crate::config::typed;
use crate::contact::{Contact, ContactKind, ContactSide};
use crate::controller::Controller;
use crate::fsm::closest_name;
use crate::tasks::constraint_from_config;

/// One `[[contacts]]` entry.
#[derive(Debug, Clone, Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ContactConfig {
    /// The first side: `"robot::Surface"` (a robot surface).
    pub first: String,
    /// The second side: `"robot::Surface"` or `"world"`.
    pub second: String,
    /// `fixed` (default) or `sliding`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub kind: Option<String>,
    /// A sliding contact's constrained directions `[vx vy vz wx wy wz]` (6 booleans).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mask: Option<Vec<bool>>,
    /// Friction coefficient (no unit, ≥ 0).
    #[serde(default = "default_friction")]
    pub friction: f64,
    /// Friction-cone generators (0: the constraint's default).
    #[serde(default)]
    pub generators: u32,
}

fn default_friction() -> f64 {
    0.7
}

impl Manifest {
    /// Adds every contact to `controller`, with the `contact` constraint they act through
    /// unless the manifest lists one.
    pub(super) fn add_contacts(&self, controller: &mut Controller) -> Result<(), ManifestError> {
        let contacts = self.array_of_tables("contacts")?;
        for (path, t) in &contacts {
            let contact = self.build_contact(path, t, controller)?;
            controller.add_contact(contact);
        }
        // Contacts act through the `contact` constraint; add it unless the manifest did.
        let has_contact_constraint = self
            .array_of_tables("constraints")?
            .iter()
            .any(|(_, t)| t.get("type").and_then(Value::as_str) == Some("contact"));
        if !contacts.is_empty() && !has_contact_constraint {
            let mut t = Table::new();
            t.insert("type".into(), Value::String("contact".into()));
            let k = constraint_from_config("contacts", &t)
                .map_err(|e| self.config_error("contacts", e))?;
            controller
                .add_constraint(k)
                .map_err(|e| self.error("contacts", e.to_string()))?;
        }
        Ok(())
    }

    fn build_contact(
        &self,
        path: &str,
        t: &Table,
        ctl: &Controller,
    ) -> Result<Contact, ManifestError> {
        let c: ContactConfig =
            typed::from_table("contact", t).map_err(|e| self.config_error(path, e))?;
        let side = |key: &str| -> Result<ContactSide, ManifestError> {
            let s = if key == "first" { &c.first } else { &c.second };
            if s == "world" {
                return Ok(ContactSide::World);
            }
            let (robot, surface) = s.split_once("::").ok_or_else(|| {
                self.error(
                    &format!("{path}.{key}"),
                    format!("expected \"robot::Surface\" or \"world\", found \"{s}\""),
                )
            })?;
            let r = ctl
                .robot(robot)
                .map_err(|e| self.error(&format!("{path}.{key}"), e.to_string()))?;
            if r.surface(surface).is_none() {
                let names: Vec<&str> = r.surfaces.iter().map(|s| s.surface.name.as_str()).collect();
                let hint = closest_name(surface, names.iter().copied())
                    .map(|n| format!(" (did you mean '{n}'?)"))
                    .unwrap_or_default();
                return Err(self.error(
                    &format!("{path}.{key}"),
                    format!(
                        "robot '{robot}' has no surface '{surface}'{hint}; surfaces: {}",
                        names.join(", ")
                    ),
                ));
            }
            Ok(ContactSide::Surface {
                robot: robot.into(),
                surface: surface.into(),
            })
        };
        let first = side("first")?;
        if first == ContactSide::World {
            return Err(self.error(
                &format!("{path}.first"),
                "the first side must be a robot surface",
            ));
        }
        let second = side("second")?;
        let kind = match c.kind.as_deref() {
            None | Some("fixed") => ContactKind::Fixed,
            Some("sliding") => {
                let mask = c.mask.as_ref().ok_or_else(|| {
                    self.error(
                        &format!("{path}.mask"),
                        "a sliding contact needs `mask`: 6 booleans [vx vy vz wx wy wz]",
                    )
                })?;
                let m: [bool; 6] = mask.as_slice().try_into().map_err(|_| {
                    self.error(
                        &format!("{path}.mask"),
                        "expected 6 booleans [vx vy vz wx wy wz]",
                    )
                })?;
                ContactKind::Sliding { mask: m }
            }
            Some(other) => {
                return Err(self.error(
                    &format!("{path}.kind"),
                    format!("unknown contact kind '{other}'; expected fixed or sliding"),
                ))
            }
        };
        Ok(Contact {
            first,
            second,
            kind,
            friction: if c.friction.is_finite() && c.friction >= 0.0 {
                c.friction
            } else {
                return Err(self.error(
                    &format!("{path}.friction"),
                    format!(
                        "must be a finite number ≥ 0, found {} (contact)",
                        c.friction
                    ),
                ));
            },
            generators: c.generators as usize,
        })
    }
}
