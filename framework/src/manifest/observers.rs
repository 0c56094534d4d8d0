//! The `[[observers]]` section: the observer pipeline, built later by the runner from
//! the observer registry.

use super::{quoted_value_key, without_name, Manifest, ManifestError, ObserverSpec};
use crate::config::Config;
use crate::observers::ObserverError;

impl Manifest {
    /// The observers, in pipeline order, each with its name and type.
    pub(super) fn observer_specs(&self) -> Result<Vec<ObserverSpec>, ManifestError> {
        let mut observers = Vec::new();
        for (path, t) in self.array_of_tables("observers")? {
            let name = self.name_of(&path, t)?;
            let type_name = Config::new(format!("observer '{name}'"), t)
                .str("type")
                .map_err(|e| self.config_error(&path, e))?
                .to_string();
            observers.push(ObserverSpec {
                name,
                type_name,
                config: without_name(t),
                key: path,
            });
        }
        Ok(observers)
    }

    /// An observer's error from its `reset` against the controller, located at the key
    /// whose value the message quotes, else at the observer's entry.
    pub fn observer_error(&self, spec: &ObserverSpec, e: &ObserverError) -> ManifestError {
        let message = e.to_string();
        match quoted_value_key(&spec.config, &message) {
            Some(k) => self.error(&format!("{}.{k}", spec.key), message),
            None => self.error(&spec.key, message),
        }
    }
}
