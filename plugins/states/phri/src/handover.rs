//! Handing objects over (thesis Appendix A.4, medicine delivery): `Gripper` opens or
//! closes a gripper to an opening; `WaitTouch` waits for a touch sensor.
//!
//! | type | outputs | what |
//! |---|---|---|
//! | `Gripper` | `OK`, `Timeout` | sends an opening, waits until the hand gets there |
//! | `WaitTouch` | `OK`, `Timeout` | waits for a press of a touch sensor |
//!
//! In the bottle handover the person takes the bottle from Pepper's left hand: their
//! hand presses `LeftHandTouch`, `WaitTouch` outputs `OK`, and a `Gripper` state opens
//! `LeftGripper` so the bottle comes out easily.

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};
use tact_framework::config::typed::{bounds, Num};
use tact_framework::config::Range;
use tact_framework::controller::Controller;
use tact_framework::devices::{device_set_key, DeviceSet, Gripper, TouchSensor};
use tact_framework::fsm::{State, StateConfig, StateError};
use toml::Table;

use crate::contact_states::common::{device_set, GRIPPER_SPEED};
use crate::support::{default_config, parse_config, robot_or_first};

tact_framework::bound!(
    /// A gripper opening: 0 closed … 1 open.
    pub Opening = Range::closed(0.0, 1.0, "")
);
tact_framework::bound!(
    /// A gripper speed ([`GRIPPER_SPEED`]).
    pub GripperSpeed = GRIPPER_SPEED
);
tact_framework::bound!(
    /// The tolerance is a share of the gripper's travel: > 0, as the reported opening
    /// never equals the target exactly, and at most all of it.
    pub GripperTolerance = Range::above(0.0, 1.0, "")
);

/// `Gripper`'s table.
#[derive(Debug, Clone, Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct GripperStateConfig {
    /// The robot (default: the controller's first robot).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub robot: Option<String>,
    /// The gripper device (e.g. `LeftGripper`; required, checked at start).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub device: Option<String>,
    /// The opening to reach (0 closed … 1 open; required, checked at start).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub opening: Option<Num<Opening>>,
    /// Opening speed (ratio/s).
    #[serde(default = "default_gripper_speed")]
    pub speed: Num<GripperSpeed>,
    /// Wait until the gripper gets there (else output `"OK"` at once).
    #[serde(default = "yes")]
    pub wait: bool,
    /// Distance from the target (opening ratio) at which the gripper counts as there;
    /// Pepper's hand servo stops a few hundredths short of small steps.
    #[serde(default = "default_tolerance")]
    pub tolerance: Num<GripperTolerance>,
    /// Output `"Timeout"` after this long (s).
    #[serde(default = "default_gripper_timeout")]
    pub timeout: Num<bounds::Duration>,
}

fn default_gripper_speed() -> Num<GripperSpeed> {
    Num::constant(Gripper::DEFAULT_SPEED)
}
fn yes() -> bool {
    true
}
fn default_tolerance() -> Num<GripperTolerance> {
    Num::constant(DEFAULT_GRIPPER_TOLERANCE)
}
fn default_gripper_timeout() -> Num<bounds::Duration> {
    Num::constant(DEFAULT_GRIPPER_TIMEOUT)
}

/// `WaitTouch`'s table.
#[derive(Debug, Clone, Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct WaitTouchConfig {
    /// The robot (default: the controller's first robot).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub robot: Option<String>,
    /// The touch-sensor device (e.g. `LeftHandTouch`; required, checked at start).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sensor: Option<String>,
    /// Output `"Timeout"` after this long (s); none: wait for ever.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub timeout: Option<Num<bounds::Period>>,
}

/// Default time a gripper may take to reach its opening (s): a full stroke at the
/// default speed takes 1 s.
pub const DEFAULT_GRIPPER_TIMEOUT: f64 = 3.0;

/// Default distance (opening ratio) from the target at which a gripper counts as there.
pub const DEFAULT_GRIPPER_TOLERANCE: f64 = 0.05;

/// Sends an opening to a gripper and outputs `"OK"` once the interface reports it there
/// (within `tolerance`), or at once with `wait = false`; `"Timeout"` after `timeout` s.
///
/// Config: `robot` (the controller's first), `device` (required, e.g. `RightGripper`),
/// `opening` (required, 0 closed … 1 open), `speed` (ratio/s, the device's default 1),
/// `wait` (true), `tolerance` (0.05: Pepper's hand servo stops a few hundredths short
/// of small steps, held by friction), `timeout` (3 s).
#[derive(Debug)]
pub struct GripperState {
    name: String,
    config: StateConfig,
    /// The parsed table (none before `configure`).
    cfg: Option<GripperStateConfig>,
    robot: String,
    device: String,
    wait: bool,
    timeout: f64,
    elapsed: f64,
}

impl GripperState {
    /// A gripper state named `name`.
    pub fn new(name: &str) -> Self {
        Self {
            name: name.into(),
            config: StateConfig::new(name),
            cfg: None,
            robot: String::new(),
            device: String::new(),
            wait: true,
            timeout: DEFAULT_GRIPPER_TIMEOUT,
            elapsed: 0.0,
        }
    }
}

impl State<Controller> for GripperState {
    fn name(&self) -> &str {
        &self.name
    }

    fn configure(&mut self, config: &Table) -> Result<(), StateError> {
        self.config.merge(config);
        self.cfg = Some(parse_config(&self.config)?);
        Ok(())
    }

    fn start(&mut self, ctl: &mut Controller) -> Result<(), StateError> {
        let k = self.cfg.clone().unwrap_or_else(default_config);
        let robot = robot_or_first(&self.name, k.robot.as_deref(), ctl)?;
        let device = k.device.clone().ok_or_else(|| {
            self.config
                .error("device", "missing (a gripper device, e.g. \"LeftGripper\")")
        })?;
        let opening = k
            .opening
            .ok_or_else(|| self.config.error("opening", "missing (0 closed … 1 open)"))?
            .get();
        let (speed, tolerance) = (k.speed.get(), k.tolerance.get());
        self.wait = k.wait;
        self.timeout = k.timeout.get();
        let set = device_set(ctl, &self.name, &robot)?;
        let g = set
            .get_mut::<Gripper>(&device)
            .map_err(|e| self.config.error("device", e.to_string()))?;
        g.set_tolerance(tolerance);
        g.set_target(opening, speed)
            .map_err(|e| self.config.error("opening", e.to_string()))?;
        self.robot = robot;
        self.device = device;
        self.elapsed = 0.0;
        Ok(())
    }

    fn run(&mut self, ctl: &mut Controller) -> Result<Option<String>, StateError> {
        self.elapsed += ctl.dt;
        if !self.wait {
            return Ok(Some("OK".into()));
        }
        let set = device_set(ctl, &self.name, &self.robot)?;
        let g = set
            .get::<Gripper>(&self.device)
            .map_err(|e| StateError::failed(&self.name, e.to_string()))?;
        if !g.is_moving() {
            return Ok(Some("OK".into()));
        }
        if self.elapsed >= self.timeout - 1e-9 {
            return Ok(Some("Timeout".into()));
        }
        Ok(None)
    }
}

/// Where a touch is read from.
#[derive(Debug, Clone)]
enum TouchSource {
    /// The robot's `TouchSensor` device: presses counted since start.
    Device { presses_at_start: u64 },
    /// A `bool` in the datastore (`<robot>.touch.<sensor>`, written by the simulator).
    Datastore(String),
}

/// Waits for a touch sensor and outputs `"OK"` when it is pressed (a press after the
/// start, or already touched at start), `"Timeout"` after `timeout` s.
///
/// Config: `robot` (the controller's first), `sensor` (required, a touch-sensor device,
/// e.g. `LeftHandTouch`), `timeout` (s; none: wait for ever).
///
/// The sensor is read from the robot's device set (presses are counted, so a touch
/// shorter than a control step is not missed); without a device set, from the
/// datastore's `<robot>.touch.<sensor>` flag.
#[derive(Debug)]
pub struct WaitTouch {
    name: String,
    config: StateConfig,
    /// The parsed table (none before `configure`).
    cfg: Option<WaitTouchConfig>,
    robot: String,
    sensor: String,
    source: Option<TouchSource>,
    timeout: Option<f64>,
    elapsed: f64,
}

impl WaitTouch {
    /// A WaitTouch state named `name`.
    pub fn new(name: &str) -> Self {
        Self {
            name: name.into(),
            config: StateConfig::new(name),
            cfg: None,
            robot: String::new(),
            sensor: String::new(),
            source: None,
            timeout: None,
            elapsed: 0.0,
        }
    }

    fn touched(&self, ctl: &Controller) -> Result<bool, StateError> {
        match &self.source {
            Some(TouchSource::Device { presses_at_start }) => {
                let set = ctl
                    .datastore
                    .get::<DeviceSet>(&device_set_key(&self.robot))
                    .map_err(|e| StateError::failed(&self.name, e.to_string()))?;
                let s = set
                    .get::<TouchSensor>(&self.sensor)
                    .map_err(|e| StateError::failed(&self.name, e.to_string()))?;
                Ok(s.is_touched() || s.presses() > *presses_at_start)
            }
            Some(TouchSource::Datastore(key)) => {
                Ok(ctl.datastore.find::<bool>(key).copied().unwrap_or(false))
            }
            None => Err(StateError::failed(&self.name, "run before start")),
        }
    }
}

impl State<Controller> for WaitTouch {
    fn name(&self) -> &str {
        &self.name
    }

    fn configure(&mut self, config: &Table) -> Result<(), StateError> {
        self.config.merge(config);
        self.cfg = Some(parse_config(&self.config)?);
        Ok(())
    }

    fn start(&mut self, ctl: &mut Controller) -> Result<(), StateError> {
        let k = self.cfg.clone().unwrap_or_else(default_config);
        let robot = robot_or_first(&self.name, k.robot.as_deref(), ctl)?;
        let sensor = k.sensor.clone().ok_or_else(|| {
            self.config
                .error("sensor", "missing (a touch sensor, e.g. \"LeftHandTouch\")")
        })?;
        self.timeout = k.timeout.map(Num::get);
        let key = format!("{robot}.touch.{sensor}");
        self.source = Some(
            match ctl.datastore.get::<DeviceSet>(&device_set_key(&robot)) {
                Ok(set) => {
                    let s = set
                        .get::<TouchSensor>(&sensor)
                        .map_err(|e| self.config.error("sensor", e.to_string()))?;
                    TouchSource::Device {
                        presses_at_start: s.presses(),
                    }
                }
                Err(_) if ctl.datastore.contains_type::<bool>(&key) => TouchSource::Datastore(key),
                Err(_) => {
                    return Err(self.config.error(
                        "sensor",
                        format!("robot '{robot}' has no device set and no `{key}` flag"),
                    ))
                }
            },
        );
        self.robot = robot;
        self.sensor = sensor;
        self.elapsed = 0.0;
        Ok(())
    }

    fn run(&mut self, ctl: &mut Controller) -> Result<Option<String>, StateError> {
        self.elapsed += ctl.dt;
        if self.touched(ctl)? {
            return Ok(Some("OK".into()));
        }
        if self.timeout.is_some_and(|t| self.elapsed >= t - 1e-9) {
            return Ok(Some("Timeout".into()));
        }
        Ok(None)
    }
}

crate::support::state_type!(GripperState, "Gripper", GripperStateConfig);
crate::support::state_type!(WaitTouch, "WaitTouch", WaitTouchConfig);

/// Registers this file's types.
pub(crate) fn register(r: &mut tact_framework::plugin::Registrar) {
    r.state::<GripperState>();
    r.state::<WaitTouch>();
}
