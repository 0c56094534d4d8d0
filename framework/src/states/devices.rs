//! `Say` and `Show`: command a robot's speaker or display, then wait.

use std::marker::PhantomData;

use schemars::JsonSchema;
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};
use toml::Table;

use crate::config::typed::{bounds, Num};
use crate::controller::Controller;
use crate::devices::{device_set_key, DeviceSet, DeviceType, Display, Speaker};
use crate::fsm::{State, StateConfig, StateError, StateSpec};
use crate::plugin::StateType;

/// What a device-command state does with its device.
pub trait DeviceCommand: Send + 'static {
    /// The device type commanded.
    type Device: DeviceType;
    /// The state type's name in manifests (`Say`, `Show`).
    const STATE: &'static str;
    /// The config key holding the command's argument (`text`, `image`).
    const KEY: &'static str;
    /// The table holding that key.
    type Argument: DeserializeOwned + JsonSchema + Default + Clone + Send + std::fmt::Debug;
    /// The argument, when configured.
    fn argument(a: &Self::Argument) -> Option<&str>;
    /// A readable name of the device kind, for errors.
    const KIND: &'static str;
    /// Sends `argument` to the device.
    fn send(device: &mut Self::Device, argument: String);
}

/// Speech on a [`Speaker`].
#[derive(Debug)]
pub struct Speech;

/// `Say`'s command key.
#[derive(Debug, Clone, Default, Deserialize, Serialize, JsonSchema)]
pub struct SpeechText {
    /// What to say (required by `start`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub text: Option<String>,
}

/// `Show`'s command key.
#[derive(Debug, Clone, Default, Deserialize, Serialize, JsonSchema)]
pub struct ShownImage {
    /// The image to show (required by `start`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub image: Option<String>,
}

/// The keys of a `Say` or `Show` state; `A` holds the command's own key.
#[derive(Debug, Clone, Deserialize, Serialize, JsonSchema)]
pub struct DeviceCommandConfig<A> {
    /// The robot (default: the controller's first robot).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub robot: Option<String>,
    /// The device (default: the robot's first device of the kind).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub device: Option<String>,
    /// How long the state waits after the command (s).
    #[serde(default = "zero_duration")]
    pub duration: Num<bounds::Duration>,
    /// The command's argument. Flattened: [`crate::config::typed::read`] (through
    /// [`StateConfig::parse`]) refuses the keys `deny_unknown_fields` cannot here.
    #[serde(flatten)]
    pub argument: A,
}

fn zero_duration() -> Num<bounds::Duration> {
    Num::constant(0.0)
}

impl<A: Default> Default for DeviceCommandConfig<A> {
    fn default() -> Self {
        Self {
            robot: None,
            device: None,
            duration: zero_duration(),
            argument: A::default(),
        }
    }
}

impl DeviceCommand for Speech {
    type Device = Speaker;
    const STATE: &'static str = "Say";
    const KEY: &'static str = "text";
    type Argument = SpeechText;
    fn argument(a: &SpeechText) -> Option<&str> {
        a.text.as_deref()
    }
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
    const STATE: &'static str = "Show";
    const KEY: &'static str = "image";
    type Argument = ShownImage;
    fn argument(a: &ShownImage) -> Option<&str> {
        a.image.as_deref()
    }
    const KIND: &'static str = "display";
    fn send(device: &mut Display, argument: String) {
        device.show(argument);
    }
}

/// Sends one command to a robot's device, waits `duration` s and outputs `"OK"`. Keys:
/// [`DeviceCommandConfig`].
#[derive(Debug)]
pub struct DeviceCommandState<K: DeviceCommand> {
    name: String,
    config: StateConfig,
    cfg: DeviceCommandConfig<K::Argument>,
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
            cfg: DeviceCommandConfig::default(),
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

impl<K: DeviceCommand> StateType for DeviceCommandState<K> {
    const TYPE_NAME: &'static str = K::STATE;
    type Config = DeviceCommandConfig<K::Argument>;
    fn from_spec(spec: &StateSpec<Controller>) -> Result<Self, StateError> {
        Ok(Self::new(&spec.name))
    }
}

impl<K: DeviceCommand> State<Controller> for DeviceCommandState<K> {
    fn name(&self) -> &str {
        &self.name
    }

    fn configure(&mut self, config: &Table) -> Result<(), StateError> {
        self.config.merge(config);
        // Read here so that a bad duration is reported at load, not at entry.
        self.cfg = self.config.parse()?;
        self.remaining = self.cfg.duration.get();
        Ok(())
    }

    fn start(&mut self, ctl: &mut Controller) -> Result<(), StateError> {
        let argument = K::argument(&self.cfg.argument)
            .ok_or_else(|| self.config.error(K::KEY, "missing (required)"))?
            .to_string();
        self.remaining = self.cfg.duration.get();
        let robot = match &self.cfg.robot {
            Some(r) => r.clone(),
            None => ctl
                .robots
                .first()
                .map(|r| r.name.clone())
                .ok_or_else(|| StateError::failed(&self.name, "the controller has no robot"))?,
        };
        let device = self.cfg.device.clone();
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
}
