//! Opening a manifest into a ready-to-run [`Runner`]: plugins, states, controller,
//! interface and log.

use super::{RunLogger, Runner};
use crate::controller::Controller;
use crate::devices::DeviceSet;
use crate::fsm::StateFactory;
use crate::interface::Interface;
use crate::manifest::{Manifest, ManifestError};
use crate::observers::ObserverPipeline;
use crate::plugin::{config_error_path, find_interface, KINEMATIC_INTERFACE};
use std::path::{Path, PathBuf};
use thiserror::Error;

/// How to open a session.
#[derive(Clone, Debug, Default)]
pub struct SessionOptions {
    /// Overrides the manifest's duration (s).
    pub duration: Option<f64>,
    /// Log directory.
    pub log: Option<PathBuf>,
    /// Simulator seed.
    pub seed: u64,
    /// Force kinematic feedback.
    pub kinematic: bool,
    /// Overwrite a log already in `log` (otherwise such a directory is refused).
    pub force: bool,
}

/// A manifest could not be opened.
#[derive(Debug, Error)]
pub enum SessionError {
    /// The manifest is invalid.
    #[error(transparent)]
    Manifest(#[from] ManifestError),
    /// The log could not be created.
    #[error("log: {0}")]
    Log(#[from] crate::log::LogError),
    /// Something else (plugin, simulator) failed, with context.
    #[error("{0}")]
    Other(String),
}

/// A loaded manifest, ready to run.
pub struct Session {
    /// The manifest.
    pub manifest: Manifest,
    /// The runner built from it.
    pub runner: Runner,
}

/// Every state type a manifest may name: the executor's built-ins and every registered
/// (static or loaded) state type.
pub fn state_factory() -> Result<StateFactory<Controller>, SessionError> {
    crate::plugin::state_factory().map_err(|e| SessionError::Other(e.to_string()))
}

impl Session {
    /// Loads `path` and builds everything.
    pub fn open(path: impl AsRef<Path>, options: &SessionOptions) -> Result<Session, SessionError> {
        let manifest = Manifest::load(path)?;
        // Relative paths in tables handed to factories (an observer's `models`, …) are the
        // manifest's, not the current directory's.
        let _dir = manifest.enter_dir();
        // Shared-library plugins register before anything is built from their names.
        for p in manifest.plugin_paths()? {
            crate::plugin::load_plugin(&p)
                .map_err(|e| manifest.error("controller.plugins", e.to_string()))?;
        }
        let mut loaded = manifest.build(state_factory()?)?;
        // Each robot's devices live in the datastore, where states command them and the
        // interface serves them.
        for r in &loaded.controller.robots {
            if let Some(m) = &r.module {
                let set = DeviceSet::from_decls(&m.devices())
                    .map_err(|e| SessionError::Other(format!("robot '{}': {e}", r.name)))?
                    .with_robot(r.name.clone());
                loaded
                    .controller
                    .datastore
                    .insert(crate::devices::device_set_key(&r.name), set);
            }
        }
        let mut observers = ObserverPipeline::new();
        for spec in &loaded.observers {
            let o = crate::plugin::make_observer(&spec.type_name, &spec.name, &spec.config)
                .map_err(|e| manifest.entry_error(&spec.key, e.to_string()))?;
            observers
                .push(o)
                .map_err(|e| manifest.error(&format!("{}.name", spec.key), e.to_string()))?;
        }
        // Load-time validation of what is otherwise resolved only once running: each
        // observer against the controller (its robot, joints, frames; the runner resets
        // them again before the first step, so this leaves nothing behind that matters),
        // then every state, built as the FSM builds it on entry.
        if let Err(e) = observers.reset(&mut loaded.controller) {
            return Err(
                match loaded.observers.iter().find(|s| s.name == e.observer) {
                    Some(spec) => manifest.observer_error(spec, &e),
                    None => manifest.error("observers", e.to_string()),
                }
                .into(),
            );
        }
        if let Some(fsm) = &loaded.fsm {
            fsm.validate(&loaded.controller)
                .map_err(|e| manifest.state_error(&e, fsm))?;
        }
        // The name is checked even under `--kinematic`, so that a typo is never hidden.
        let registered = find_interface(&loaded.interface)
            .map_err(|e| manifest.error("controller.interface", e.to_string()))?;
        let registration = if options.kinematic {
            find_interface(KINEMATIC_INTERFACE)
                .map_err(|e| manifest.error("controller.interface", e.to_string()))?
        } else {
            registered
        };
        let table = match manifest.table.get(registration.table) {
            Some(toml::Value::Table(t)) => t.clone(),
            Some(other) => {
                return Err(manifest
                    .error(
                        registration.table,
                        format!("expected a table, found {}", other.type_str()),
                    )
                    .into())
            }
            None => toml::Table::new(),
        };
        let interface: Box<dyn Interface> =
            (registration.make)(&table, &loaded.controller, options.seed).map_err(|e| {
                let path = config_error_path(&e);
                let key = if path.is_empty() {
                    registration.table.to_string()
                } else {
                    format!("{}.{path}", registration.table)
                };
                manifest.error(&key, format!("{} ({})", e.message, e.owner))
            })?;
        let duration = options.duration.or(loaded.duration);
        let logger = match &options.log {
            Some(dir) => {
                let meta = serde_json::json!({
                    "manifest_path": manifest.path.display().to_string(),
                    "manifest": manifest.source,
                    "seed": options.seed,
                    "interface": interface.name(),
                    "tact_framework": env!("CARGO_PKG_VERSION"),
                    "dt": loaded.controller.dt,
                    "robots": loaded.controller.robots.iter().map(|r| serde_json::json!({
                        "name": r.name,
                        "module": r.module.as_ref().map(|m| m.name().to_string()),
                        "model": r.model.name,
                        "root": r.model.root().as_str(),
                        "joint_order": r.reference_joints.iter().map(|&b| r.model.joints[b].name.clone()).collect::<Vec<_>>(),
                    })).collect::<Vec<_>>(),
                });
                let created = RunLogger::with_spec(
                    dir,
                    &loaded.controller,
                    &manifest.declared_tasks(),
                    &loaded.log,
                    meta,
                    options.force,
                );
                match created {
                    Ok(logger) => Some(logger),
                    // A `[log] datastore` key that names a built-in column: point at it.
                    Err(crate::log::LogError::DuplicateName(name)) => {
                        let i = loaded.log.datastore.iter().position(|k| *k == name);
                        return Err(match i {
                            Some(i) => manifest
                                .error(
                                    &format!("log.datastore[{i}]"),
                                    format!("\"{name}\" is already a column of the run log"),
                                )
                                .into(),
                            None => crate::log::LogError::DuplicateName(name).into(),
                        });
                    }
                    Err(e) => return Err(e.into()),
                }
            }
            None => None,
        };
        let mut runner = Runner::new(loaded.controller, loaded.fsm, interface, duration, logger);
        runner.observers = observers;
        Ok(Session { manifest, runner })
    }
}
