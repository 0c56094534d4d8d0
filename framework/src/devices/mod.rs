//! Devices: typed mailboxes between the controller and the robot interface.
//!
//! A robot carries devices (speaker, tablet, touch sensors, grippers, LEDs, cameras) declared
//! by its module ([`crate::robot::DeviceDecl`]). Each device is a small mailbox:
//! - the **controller side** (FSM states) sends commands: [`Speaker::say`],
//!   [`Display::show`], [`Gripper::set_target`], [`Led::set_color`];
//! - the **interface side** (simulation or real robot), polled once per control step,
//!   takes the pending commands ([`Speaker::take_utterances`], [`Display::take_request`],
//!   [`Gripper::take_command`], [`Led::take_command`]) and writes sensor states back
//!   ([`TouchSensor::set_touched`], [`Gripper::report`], [`Speaker::set_speaking`]).
//!
//! This is mc_rtc's pattern (mc_pepper's `Speaker`, `VisualDisplay`, `TouchSensor`): the
//! device holds the command until the interface consumes it, so the two sides never call
//! each other and the control loop never blocks on a slow text-to-speech call.
//!
//! Every command, and every touch-state change, is also recorded as a [`DeviceEvent`]
//! stamped with the controller time; [`DeviceSet::drain_events`] hands them to the logger.
//!
//! # Storage and lookups
//! A [`DeviceSet`] holds one robot's devices by name. `get::<Speaker>("Speaker")` returns
//! the typed device or an error that lists the known names (unknown name) or says which
//! type the device really is (wrong type).
//!
//! The generic devices are stored by enum variant ([`DeviceSlot`]), not behind `dyn Any`:
//! a typed lookup then matches a variant instead of comparing `TypeId`s. This matters for
//! dynamic plugins: a plugin library carries its own copy of tact-framework, whose
//! `TypeId`s differ from the host's, so an `Any` downcast of a host-made `Speaker` would
//! fail inside a plugin state. Devices defined outside the framework go in
//! [`DeviceSlot::Custom`] and are downcast through [`Device::as_any`].

mod display;
mod gripper;
mod led;
mod speaker;
mod touch;
pub mod tracker;

pub use display::{Display, DisplayRequest};
pub use gripper::{Gripper, GripperCommand};
pub use led::{Led, LedCommand};
pub use speaker::Speaker;
pub use touch::TouchSensor;

use std::any::Any;
use std::fmt;

use thiserror::Error;

use crate::fsm::closest_name;
use crate::robot::{DeviceDecl, DeviceKind};

/// One command or sensor change of a device, for the log.
#[derive(Clone, Debug, PartialEq)]
pub struct DeviceEvent {
    /// Controller time of the event (s).
    pub time: f64,
    /// The robot carrying the device, when the set knows it.
    pub robot: Option<String>,
    /// The device's name.
    pub device: String,
    /// What happened, e.g. `say "Hello"` or `touched`.
    pub description: String,
}

impl fmt::Display for DeviceEvent {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "t={:.3} ", self.time)?;
        if let Some(r) = &self.robot {
            write!(f, "{r}/")?;
        }
        write!(f, "{}: {}", self.device, self.description)
    }
}

/// What every device carries: its identity, the clock the set stamps it with, and the
/// events recorded since the last drain.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct DeviceCore {
    name: String,
    link: String,
    robot: Option<String>,
    now: f64,
    events: Vec<DeviceEvent>,
}

impl DeviceCore {
    /// The core of device `name` mounted on `link`.
    pub fn new(name: impl Into<String>, link: impl Into<String>) -> Self {
        Self {
            name: name.into(),
            link: link.into(),
            ..Self::default()
        }
    }

    /// The device's name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The link the device is mounted on.
    pub fn link(&self) -> &str {
        &self.link
    }

    /// The controller time the owning set last stamped this device with (s).
    pub fn now(&self) -> f64 {
        self.now
    }

    /// Records an event at the current stamp time.
    pub fn record(&mut self, description: impl Into<String>) {
        let time = self.now;
        self.record_at(time, description);
    }

    /// Records an event at `time` (sensor changes carry their own timestamp).
    pub fn record_at(&mut self, time: f64, description: impl Into<String>) {
        self.events.push(DeviceEvent {
            time,
            robot: self.robot.clone(),
            device: self.name.clone(),
            description: description.into(),
        });
    }

    /// Takes the events recorded so far.
    pub fn take_events(&mut self) -> Vec<DeviceEvent> {
        std::mem::take(&mut self.events)
    }

    fn stamp(&mut self, robot: Option<&str>, now: f64) {
        self.now = now;
        if self.robot.as_deref() != robot {
            self.robot = robot.map(str::to_string);
        }
    }
}

/// A device carried by a robot; see the module docs.
pub trait Device: Any + Send + Sync {
    /// The shared identity and event outbox.
    fn core(&self) -> &DeviceCore;
    /// The shared identity and event outbox, mutably.
    fn core_mut(&mut self) -> &mut DeviceCore;
    /// What kind of device this is.
    fn kind(&self) -> DeviceKind;
    /// The device type's name, for error messages (`Speaker`, `Display`, …).
    fn type_name(&self) -> &'static str;
    /// `self` as `&dyn Any`, to downcast custom devices.
    fn as_any(&self) -> &dyn Any;
    /// `self` as `&mut dyn Any`, to downcast custom devices.
    fn as_any_mut(&mut self) -> &mut dyn Any;

    /// The device's name, unique within its robot.
    fn name(&self) -> &str {
        self.core().name()
    }

    /// The link the device is mounted on.
    fn link(&self) -> &str {
        self.core().link()
    }
}

/// A passive device: a camera only names the frame its images are taken in.
#[derive(Clone, Debug, PartialEq)]
pub struct Camera {
    core: DeviceCore,
}

impl Camera {
    /// Camera `name` whose optical frame is `link`.
    pub fn new(name: impl Into<String>, link: impl Into<String>) -> Self {
        Self {
            core: DeviceCore::new(name, link),
        }
    }
}

/// How a [`DeviceSet`] stores a device: generic devices by variant, others boxed.
pub enum DeviceSlot {
    /// A [`Speaker`].
    Speaker(Speaker),
    /// A [`Display`].
    Display(Display),
    /// A [`TouchSensor`].
    TouchSensor(TouchSensor),
    /// A [`Gripper`].
    Gripper(Gripper),
    /// A [`Led`] group.
    Led(Led),
    /// A [`Camera`].
    Camera(Camera),
    /// A device type defined outside the framework.
    Custom(Box<dyn Device>),
}

impl fmt::Debug for DeviceSlot {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let d = self.device();
        write!(f, "{}({:?})", d.type_name(), d.name())
    }
}

impl DeviceSlot {
    /// The device, type-erased.
    pub fn device(&self) -> &dyn Device {
        match self {
            DeviceSlot::Speaker(d) => d,
            DeviceSlot::Display(d) => d,
            DeviceSlot::TouchSensor(d) => d,
            DeviceSlot::Gripper(d) => d,
            DeviceSlot::Led(d) => d,
            DeviceSlot::Camera(d) => d,
            DeviceSlot::Custom(d) => d.as_ref(),
        }
    }

    /// The device, type-erased and mutable.
    pub fn device_mut(&mut self) -> &mut dyn Device {
        match self {
            DeviceSlot::Speaker(d) => d,
            DeviceSlot::Display(d) => d,
            DeviceSlot::TouchSensor(d) => d,
            DeviceSlot::Gripper(d) => d,
            DeviceSlot::Led(d) => d,
            DeviceSlot::Camera(d) => d,
            DeviceSlot::Custom(d) => d.as_mut(),
        }
    }

    /// The generic device a robot module's declaration describes.
    pub fn from_decl(decl: &DeviceDecl) -> Self {
        let (name, link) = (decl.name.as_str(), decl.link.as_str());
        match &decl.kind {
            DeviceKind::Speaker => DeviceSlot::Speaker(Speaker::new(name, link)),
            DeviceKind::Display => DeviceSlot::Display(Display::new(name, link)),
            DeviceKind::TouchSensor => DeviceSlot::TouchSensor(TouchSensor::new(name, link)),
            DeviceKind::Gripper { joint } => DeviceSlot::Gripper(Gripper::new(name, link, joint)),
            DeviceKind::Led => DeviceSlot::Led(Led::new(name, link)),
            DeviceKind::Camera => DeviceSlot::Camera(Camera::new(name, link)),
        }
    }
}

/// A device type that [`DeviceSet::get`] can look up.
///
/// Generic devices override both methods to match their [`DeviceSlot`] variant. A custom
/// device only sets `TYPE_NAME`; the defaults downcast [`DeviceSlot::Custom`] by `TypeId`,
/// which works as long as the same library creates and looks up the device.
pub trait DeviceType: Device + Sized {
    /// The type's name in error messages.
    const TYPE_NAME: &'static str;

    /// The device in `slot`, if it is of this type.
    fn from_slot(slot: &DeviceSlot) -> Option<&Self> {
        match slot {
            DeviceSlot::Custom(d) => d.as_any().downcast_ref::<Self>(),
            _ => None,
        }
    }

    /// The device in `slot`, mutably, if it is of this type.
    fn from_slot_mut(slot: &mut DeviceSlot) -> Option<&mut Self> {
        match slot {
            DeviceSlot::Custom(d) => d.as_any_mut().downcast_mut::<Self>(),
            _ => None,
        }
    }
}

/// Implements [`Device`] and [`DeviceType`] for a generic device stored in `DeviceSlot::$variant`.
macro_rules! generic_device {
    ($ty:ident, $variant:ident, $kind:expr) => {
        impl $crate::devices::Device for $ty {
            fn core(&self) -> &$crate::devices::DeviceCore {
                &self.core
            }
            fn core_mut(&mut self) -> &mut $crate::devices::DeviceCore {
                &mut self.core
            }
            fn kind(&self) -> $crate::robot::DeviceKind {
                ($kind)(self)
            }
            fn type_name(&self) -> &'static str {
                stringify!($ty)
            }
            fn as_any(&self) -> &dyn ::std::any::Any {
                self
            }
            fn as_any_mut(&mut self) -> &mut dyn ::std::any::Any {
                self
            }
        }

        impl $crate::devices::DeviceType for $ty {
            const TYPE_NAME: &'static str = stringify!($ty);
            fn from_slot(slot: &$crate::devices::DeviceSlot) -> Option<&Self> {
                match slot {
                    $crate::devices::DeviceSlot::$variant(d) => Some(d),
                    _ => None,
                }
            }
            fn from_slot_mut(slot: &mut $crate::devices::DeviceSlot) -> Option<&mut Self> {
                match slot {
                    $crate::devices::DeviceSlot::$variant(d) => Some(d),
                    _ => None,
                }
            }
        }

        impl From<$ty> for $crate::devices::DeviceSlot {
            fn from(d: $ty) -> Self {
                $crate::devices::DeviceSlot::$variant(d)
            }
        }
    };
}
pub(crate) use generic_device;

generic_device!(Camera, Camera, |_: &Camera| DeviceKind::Camera);

/// A device lookup or command that failed.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum DeviceError {
    /// No device has that name.
    #[error("{} has no device `{name}`{}; its devices: {}", owner(.robot), hint(.closest), list(.known))]
    Unknown {
        /// The robot, when known.
        robot: Option<String>,
        /// The requested name.
        name: String,
        /// The closest existing name, when near enough to be a typo.
        closest: Option<String>,
        /// Every device name, sorted.
        known: Vec<String>,
    },
    /// The device exists but is of another type.
    #[error("device `{name}` of {} is a {actual}, not a {requested}", owner(.robot))]
    WrongType {
        /// The robot, when known.
        robot: Option<String>,
        /// The device's name.
        name: String,
        /// Its type.
        actual: &'static str,
        /// The requested type.
        requested: &'static str,
    },
    /// Two devices with one name.
    #[error("{} already has a device `{name}`", owner(.robot))]
    Duplicate {
        /// The robot, when known.
        robot: Option<String>,
        /// The repeated name.
        name: String,
    },
    /// A command with an invalid argument.
    #[error("device `{device}`: {message}")]
    InvalidCommand {
        /// The device's name.
        device: String,
        /// What is wrong.
        message: String,
    },
}

fn owner(robot: &Option<String>) -> String {
    match robot {
        Some(r) => format!("robot `{r}`"),
        None => "the device set".to_string(),
    }
}

fn hint(closest: &Option<String>) -> String {
    closest
        .as_ref()
        .map(|c| format!(" (did you mean `{c}`?)"))
        .unwrap_or_default()
}

fn list(known: &[String]) -> String {
    if known.is_empty() {
        "none".to_string()
    } else {
        known.join(", ")
    }
}

impl DeviceError {
    /// An invalid command argument of `device`.
    pub fn invalid(device: &str, message: impl Into<String>) -> Self {
        DeviceError::InvalidCommand {
            device: device.to_string(),
            message: message.into(),
        }
    }
}

/// One robot's devices by name, with typed lookups; see the module docs.
#[derive(Debug, Default)]
pub struct DeviceSet {
    robot: Option<String>,
    time: f64,
    devices: Vec<DeviceSlot>,
}

impl DeviceSet {
    /// An empty set.
    pub fn new() -> Self {
        Self::default()
    }

    /// The generic devices of a robot module's declarations, in declaration order.
    pub fn from_decls(decls: &[DeviceDecl]) -> Result<Self, DeviceError> {
        let mut set = Self::new();
        for d in decls {
            set.insert(DeviceSlot::from_decl(d))?;
        }
        Ok(set)
    }

    /// Names the robot carrying the devices (used in errors and events).
    pub fn with_robot(mut self, robot: impl Into<String>) -> Self {
        self.set_robot(robot);
        self
    }

    /// Names the robot carrying the devices (used in errors and events).
    pub fn set_robot(&mut self, robot: impl Into<String>) {
        self.robot = Some(robot.into());
    }

    /// The robot's name, if set.
    pub fn robot(&self) -> Option<&str> {
        self.robot.as_deref()
    }

    /// Sets the controller time events are stamped with; call once per control step.
    pub fn set_time(&mut self, time: f64) {
        self.time = time;
    }

    /// The current stamp time (s).
    pub fn time(&self) -> f64 {
        self.time
    }

    /// Adds a device; its name must be new.
    pub fn insert(&mut self, device: impl Into<DeviceSlot>) -> Result<(), DeviceError> {
        let slot = device.into();
        if self.index(slot.device().name()).is_some() {
            return Err(DeviceError::Duplicate {
                robot: self.robot.clone(),
                name: slot.device().name().to_string(),
            });
        }
        self.devices.push(slot);
        Ok(())
    }

    /// Adds a device of a type defined outside the framework.
    pub fn insert_custom(&mut self, device: Box<dyn Device>) -> Result<(), DeviceError> {
        self.insert(DeviceSlot::Custom(device))
    }

    /// Device `name` as a `T`.
    pub fn get<T: DeviceType>(&self, name: &str) -> Result<&T, DeviceError> {
        let slot = &self.devices[self.require(name)?];
        T::from_slot(slot).ok_or_else(|| self.wrong_type::<T>(name, slot))
    }

    /// Device `name` as a `T`, mutably (to command it, or for the interface to report).
    pub fn get_mut<T: DeviceType>(&mut self, name: &str) -> Result<&mut T, DeviceError> {
        let i = self.require(name)?;
        if T::from_slot(&self.devices[i]).is_none() {
            return Err(self.wrong_type::<T>(name, &self.devices[i]));
        }
        let (robot, time) = (self.robot.as_deref(), self.time);
        let slot = &mut self.devices[i];
        // Stamped on access: commands issued through this borrow carry this step's time.
        slot.device_mut().core_mut().stamp(robot, time);
        T::from_slot_mut(slot).ok_or_else(|| DeviceError::WrongType {
            robot: robot.map(str::to_string),
            name: name.to_string(),
            actual: "unknown",
            requested: T::TYPE_NAME,
        })
    }

    /// Device `name`, type-erased.
    pub fn device(&self, name: &str) -> Option<&dyn Device> {
        self.index(name).map(|i| self.devices[i].device())
    }

    /// Whether a device is called `name`.
    pub fn contains(&self, name: &str) -> bool {
        self.index(name).is_some()
    }

    /// Device names, in insertion order.
    pub fn names(&self) -> Vec<&str> {
        self.devices.iter().map(|d| d.device().name()).collect()
    }

    /// The number of devices.
    pub fn len(&self) -> usize {
        self.devices.len()
    }

    /// Whether the set is empty.
    pub fn is_empty(&self) -> bool {
        self.devices.is_empty()
    }

    /// Every device, type-erased, in insertion order.
    pub fn iter(&self) -> impl Iterator<Item = &dyn Device> {
        self.devices.iter().map(DeviceSlot::device)
    }

    /// Every device of type `T` (the interface polls, e.g., all speakers).
    pub fn all<T: DeviceType>(&self) -> impl Iterator<Item = &T> {
        self.devices.iter().filter_map(T::from_slot)
    }

    /// Every device of type `T`, mutably.
    pub fn all_mut<T: DeviceType>(&mut self) -> impl Iterator<Item = &mut T> {
        let (robot, time) = (self.robot.clone(), self.time);
        self.devices.iter_mut().filter_map(move |slot| {
            slot.device_mut().core_mut().stamp(robot.as_deref(), time);
            T::from_slot_mut(slot)
        })
    }

    /// Takes every event recorded since the last call, ordered by time (stable).
    pub fn drain_events(&mut self) -> Vec<DeviceEvent> {
        let mut events: Vec<DeviceEvent> = self
            .devices
            .iter_mut()
            .flat_map(|d| d.device_mut().core_mut().take_events())
            .collect();
        events.sort_by(|a, b| a.time.total_cmp(&b.time));
        events
    }

    fn index(&self, name: &str) -> Option<usize> {
        self.devices.iter().position(|d| d.device().name() == name)
    }

    fn require(&self, name: &str) -> Result<usize, DeviceError> {
        self.index(name).ok_or_else(|| {
            let mut known: Vec<String> = self.names().into_iter().map(str::to_string).collect();
            known.sort();
            DeviceError::Unknown {
                robot: self.robot.clone(),
                name: name.to_string(),
                closest: closest_name(name, known.iter().map(String::as_str)),
                known,
            }
        })
    }

    fn wrong_type<T: DeviceType>(&self, name: &str, slot: &DeviceSlot) -> DeviceError {
        DeviceError::WrongType {
            robot: self.robot.clone(),
            name: name.to_string(),
            actual: slot.device().type_name(),
            requested: T::TYPE_NAME,
        }
    }
}

/// Formats a ratio or colour component for event descriptions (short, stable).
pub(crate) fn fmt_num(x: f64) -> String {
    let s = format!("{x:.3}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s.is_empty() || s == "-" {
        "0".to_string()
    } else {
        s.to_string()
    }
}

/// The datastore key of a robot's [`DeviceSet`]: states command the devices there and the
/// interface serves them.
pub fn device_set_key(robot: &str) -> String {
    format!("{robot}.devices")
}
