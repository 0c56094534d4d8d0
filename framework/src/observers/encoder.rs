//! `Encoder`: publishes each robot's measured joint state into the datastore.

use nalgebra::DVector;
use schemars::JsonSchema;
use serde::Deserialize;

use super::{Observer, ObserverError};
use crate::config::ConfigError;
use crate::controller::Controller;
use crate::datastore::DataStore;
use crate::plugin::ObserverType;

/// Copies each robot's measured configuration and velocity (what the interface read from
/// the encoders) into the datastore, as `DVector<f64>`:
/// - `<robot>.encoders.q`: the measured configuration (nq, the model's configuration
///   layout, root coordinates first; joints in URDF tree order);
/// - `<robot>.encoders.v`: the measured velocity (nv).
///
/// Config: `robots` (optional list of robot names; default every robot). mc_rtc's default
/// Pepper pipeline is this observer alone.
#[derive(Debug, Clone)]
pub struct Encoder {
    name: String,
    robots: Option<Vec<String>>,
    /// (robot, q key, v key) of every observed robot, built once: no per-step `format!`.
    keys: Vec<(String, String, String)>,
}

impl Encoder {
    /// An encoder observer over every robot.
    pub fn new(name: impl Into<String>) -> Self {
        Self {
            name: name.into(),
            robots: None,
            keys: Vec::new(),
        }
    }

    /// Restricts the observer to these robots.
    pub fn with_robots(mut self, robots: Vec<String>) -> Self {
        self.robots = Some(robots);
        self.keys.clear();
        self
    }

    /// The datastore key of robot `robot`'s measured configuration.
    pub fn q_key(robot: &str) -> String {
        format!("{robot}.encoders.q")
    }

    /// The datastore key of robot `robot`'s measured velocity.
    pub fn v_key(robot: &str) -> String {
        format!("{robot}.encoders.v")
    }

    fn update_keys(&mut self, ctl: &Controller) -> Result<(), ObserverError> {
        self.check_robots(ctl)?;
        let selected: Vec<&str> = match &self.robots {
            Some(rs) => rs.iter().map(String::as_str).collect(),
            None => ctl.robots.iter().map(|r| r.name.as_str()).collect(),
        };
        self.keys = selected
            .into_iter()
            .map(|r| (r.to_string(), Encoder::q_key(r), Encoder::v_key(r)))
            .collect();
        Ok(())
    }

    fn check_robots(&self, ctl: &Controller) -> Result<(), ObserverError> {
        for r in self.robots.iter().flatten() {
            if ctl.robot_index(r).is_none() {
                let known: Vec<&str> = ctl.robots.iter().map(|r| r.name.as_str()).collect();
                return Err(ObserverError::new(
                    &self.name,
                    format!("no robot named '{r}'; robots: {}", known.join(", ")),
                ));
            }
        }
        Ok(())
    }
}

/// Writes `value` under `key`, reusing the stored vector when it has the right size so
/// that the control loop does not allocate every step.
fn publish(store: &mut DataStore, key: &str, value: &DVector<f64>) {
    if let Ok(v) = store.get_mut::<DVector<f64>>(key) {
        if v.len() == value.len() {
            v.copy_from(value);
            return;
        }
    }
    store.insert(key, value.clone());
}

impl Observer for Encoder {
    crate::observer_common!();

    fn reset(&mut self, ctl: &mut Controller) -> Result<(), ObserverError> {
        self.update_keys(ctl)?;
        self.run(ctl)
    }

    fn run(&mut self, ctl: &mut Controller) -> Result<(), ObserverError> {
        let stale = match &self.robots {
            Some(_) => self.keys.is_empty(),
            // Every robot: follow robots added, removed or renamed (cheap name compares).
            None => {
                self.keys.len() != ctl.robots.len()
                    || self
                        .keys
                        .iter()
                        .zip(&ctl.robots)
                        .any(|(k, r)| k.0 != r.name)
            }
        };
        if stale {
            self.update_keys(ctl)?;
        }
        for (robot, q_key, v_key) in &self.keys {
            let r = ctl
                .robots
                .iter()
                .find(|r| &r.name == robot)
                .ok_or_else(|| {
                    ObserverError::new(&self.name, format!("robot '{robot}' was removed"))
                })?;
            publish(&mut ctl.datastore, q_key, &r.q_measured);
            publish(&mut ctl.datastore, v_key, &r.v_measured);
        }
        Ok(())
    }
}

/// The keys of an `Encoder` observer.
#[derive(Debug, Clone, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct EncoderConfig {
    /// The robots whose measured state is published (default: every robot).
    #[serde(default)]
    pub robots: Option<Vec<String>>,
}

impl ObserverType for Encoder {
    const TYPE_NAME: &'static str = "Encoder";
    type Config = EncoderConfig;

    fn build(name: &str, config: EncoderConfig) -> Result<Self, ConfigError> {
        let mut e = Encoder::new(name);
        e.robots = config.robots;
        Ok(e)
    }
}

/// Registers this file's types.
pub(crate) fn register(r: &mut crate::plugin::Registrar) {
    r.observer::<Encoder>();
}
