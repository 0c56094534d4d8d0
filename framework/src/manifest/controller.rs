//! The `[controller]` section: period, duration, solver, plugins and interface.

use std::path::PathBuf;

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};
use toml::Value;

use super::{Manifest, ManifestError, DEFAULT_INTERFACE, DT_RANGE, MAX_DURATION};
use crate::config::typed;
use crate::qp::{ActiveSetSolver, ClarabelSolver, QpSolver};

/// The `[controller]` section.
///
/// `dt` and `duration` keep their own range checks (and messages) in
/// [`Manifest::build`]: the period's default depends on the robots.
#[derive(Debug, Clone, Default, Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ControllerConfig {
    /// Control period (s), in [1e-4, 1]; default: the first robot module's, else 0.005.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dt: Option<f64>,
    /// Stop after this long (s), in (0, 1e6]; default: when the FSM finishes.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub duration: Option<f64>,
    /// The QP solver: `active-set` (default) or `clarabel`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub solver: Option<String>,
    /// Shared libraries to load (paths relative to the manifest).
    #[serde(default)]
    pub plugins: Vec<String>,
    /// `sim` (the built-in simulator, default) or `kinematic`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub interface: Option<String>,
}

/// What `[controller]` sets, read and checked.
pub(super) struct ControllerSettings {
    /// Control period (s).
    pub dt: f64,
    /// The QP solver.
    pub solver: Box<dyn QpSolver + Send>,
    /// The registered interface type to run on.
    pub interface: String,
    /// Run duration (s), if set.
    pub duration: Option<f64>,
    /// Shared-library plugins, resolved against the manifest's folder.
    pub plugins: Vec<PathBuf>,
}

impl Manifest {
    /// The `[controller]` section (every key at its default when absent).
    pub(super) fn controller_section(&self) -> Result<ControllerConfig, ManifestError> {
        match self.table.get("controller") {
            Some(Value::Table(t)) => {
                typed::from_table("[controller]", t).map_err(|e| self.config_error("controller", e))
            }
            Some(other) => Err(self.error(
                "controller",
                format!("expected a table, found {}", other.type_str()),
            )),
            None => Ok(ControllerConfig::default()),
        }
    }

    /// The settings of `section`; the period defaults to `module_dt` (the first robot
    /// module's), else 5 ms.
    pub(super) fn controller_settings(
        &self,
        section: &ControllerConfig,
        module_dt: Option<f64>,
    ) -> Result<ControllerSettings, ManifestError> {
        let dt = match section.dt {
            Some(dt) if (DT_RANGE.0..=DT_RANGE.1).contains(&dt) => dt,
            Some(dt) => {
                return Err(self.error(
                    "controller.dt",
                    format!(
                        "the control period must be in [{:e}, {}] s, found {dt}",
                        DT_RANGE.0, DT_RANGE.1
                    ),
                ))
            }
            None => module_dt.unwrap_or(0.005),
        };
        let solver: Box<dyn QpSolver + Send> = match section.solver.as_deref() {
            None | Some("active-set") => Box::new(ActiveSetSolver::new()),
            Some("clarabel") => Box::new(ClarabelSolver::new()),
            Some(other) => {
                return Err(self.error(
                    "controller.solver",
                    format!("unknown solver '{other}'; expected active-set or clarabel"),
                ))
            }
        };
        let interface = section
            .interface
            .clone()
            .unwrap_or_else(|| DEFAULT_INTERFACE.to_string());
        let duration = match section.duration {
            Some(d) if d > 0.0 && d <= MAX_DURATION => Some(d),
            Some(d) => {
                return Err(self.error(
                    "controller.duration",
                    format!("must be in (0, {MAX_DURATION:e}] s, found {d}"),
                ))
            }
            None => None,
        };
        Ok(ControllerSettings {
            dt,
            solver,
            interface,
            duration,
            plugins: section.plugins.iter().map(|p| self.resolve(p)).collect(),
        })
    }

    /// The `controller.plugins` paths, resolved against the manifest's folder.
    pub fn plugin_paths(&self) -> Result<Vec<PathBuf>, ManifestError> {
        let section = self.controller_section()?;
        Ok(section.plugins.iter().map(|p| self.resolve(p)).collect())
    }
}
