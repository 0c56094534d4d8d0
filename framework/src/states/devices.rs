//! `Say` and `Show`: command a robot's speaker or display, then wait.

use crate::config::ranges;
use crate::controller::Controller;
use crate::devices::{device_set_key, DeviceSet, DeviceType, Display, Speaker};
use crate::fsm::{State, StateConfig, StateError};
use std::marker::PhantomData;
use toml::Table;

/// What a device-command state does with its device.
pub trait DeviceCommand: Send + 'static {
    /// The device type commanded.
    type Device: DeviceType;
    /// The config key holding the command's argument (`text`, `image`).
    const KEY: &'static str;
    /// A readable name of the device kind, for errors.
    const KIND: &'static str;
    /// Sends `argument` to the device.
    fn send(device: &mut Self::Device, argument: String);
}

/// Speech on a [`Speaker`].
#[derive(Debug)]
pub struct Speech;

impl DeviceCommand for Speech {
    type Device = Speaker;
    const KEY: &'static str = "text";
    const KIND: &'static str = "speaker";
    fn send(device: &mut Speaker, argument: String) {
        device.say(argument);
    }
}

/// An image on a [`Display`].
#[derive(Debug)]
pub struct Image;

impl DeviceCommand for Image {
    type Device = Display;
    const KEY: &'static str = "image";
    const KIND: &'static str = "display";
    fn send(device: &mut Display, argument: String) {
        device.show(argument);
    }
}

/// Sends one command to a robot's device (`device`, default the robot's first device of
/// that kind), waits `duration` s (default 0, at most 1e6) and outputs `"OK"`. Config: `robot`
/// (default the controller's first robot), `device`, the command's key, `duration`.
#[derive(Debug)]
pub struct DeviceCommandState<K: DeviceCommand> {
    name: String,
    config: StateConfig,
    remaining: f64,
    kind: PhantomData<K>,
}

/// Says `text` on a speaker.
pub type Say = DeviceCommandState<Speech>;
/// Shows `image` on a display.
pub type Show = DeviceCommandState<Image>;

impl<K: DeviceCommand> DeviceCommandState<K> {
    /// A state named `name`.
    pub fn new(name: &str) -> Self {
        Self {
            name: name.into(),
            config: StateConfig::new(name),
            remaining: 0.0,
            kind: PhantomData,
        }
    }

    fn devices<'c>(
        &self,
        ctl: &'c mut Controller,
        robot: &str,
    ) -> Result<&'c mut DeviceSet, StateError> {
        ctl.datastore
            .get_mut::<DeviceSet>(&device_set_key(robot))
            .map_err(|e| {
                StateError::failed(&self.name, format!("robot '{robot}' has no devices ({e})"))
            })
    }
}

impl<K: DeviceCommand> State<Controller> for DeviceCommandState<K> {
    fn name(&self) -> &str {
        &self.name
    }

    fn configure(&mut self, config: &Table) -> Result<(), StateError> {
        self.config.merge(config);
        self.config
            .check_keys(&["robot", "device", K::KEY, "duration"])?;
        // Read here so that a bad duration is reported at load, not at entry.
        self.remaining = self.config.f64_in("duration", 0.0, ranges::DURATION)?;
        Ok(())
    }

    fn start(&mut self, ctl: &mut Controller) -> Result<(), StateError> {
        let argument = self
            .config
            .opt_str(K::KEY)?
            .ok_or_else(|| self.config.error(K::KEY, "missing"))?
            .to_string();
        self.remaining = self.config.f64_in("duration", 0.0, ranges::DURATION)?;
        let robot = match self.config.opt_str("robot")? {
            Some(r) => r.to_string(),
            None => ctl
                .robots
                .first()
                .map(|r| r.name.clone())
                .ok_or_else(|| StateError::failed(&self.name, "the controller has no robot"))?,
        };
        let device = self.config.opt_str("device")?.map(str::to_string);
        let set = self.devices(ctl, &robot)?;
        let device = match device {
            Some(d) => d,
            None => set
                .names()
                .into_iter()
                .find(|n| set.get::<K::Device>(n).is_ok())
                .map(str::to_string)
                .ok_or_else(|| {
                    StateError::failed(&self.name, format!("robot '{robot}' has no {}", K::KIND))
                })?,
        };
        let target = set
            .get_mut::<K::Device>(&device)
            .map_err(|e| self.config.error("device", e.to_string()))?;
        K::send(target, argument);
        Ok(())
    }

    fn run(&mut self, ctl: &mut Controller) -> Result<Option<String>, StateError> {
        self.remaining -= ctl.dt;
        Ok((self.remaining <= 1e-9).then(|| "OK".to_string()))
    }

    fn teardown(&mut self, _ctl: &mut Controller) {}
}
