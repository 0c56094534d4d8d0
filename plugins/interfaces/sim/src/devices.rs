//! Device commands and events of the simulated robots (SPEC §6, A.2.2).
//!
//! The core's device types are not in place yet, so the simulator keeps a minimal record of
//! its own: FSM states and plugins queue [`DeviceCommand`]s in the datastore under
//! [`DEVICE_COMMANDS`] (a `Vec<DeviceCommand>`); each [`Interface::write`] of the
//! simulation takes the queue, executes what the plant can (a gripper moves its hand joint)
//! and records every command as a [`DeviceEvent`], as it records touch-sensor changes.
//! Touch sensors are read in the datastore as `"<robot>.touch.<device>"` (`bool`).
//!
//! The core's device mailboxes ([`tact_framework::devices::DeviceSet`]) are served too, when a
//! robot's set is in the datastore under `"<robot>.devices"` ([`device_set_key`]): `write`
//! takes speaker utterances, display requests, gripper and LED commands (recorded like the
//! queue's), and `read` reports touch states, gripper openings and display results.
//!
//! [`Interface::write`]: tact_framework::interface::Interface::write

/// Datastore name of the queue of device commands (`Vec<DeviceCommand>`), drained by the
/// simulation every control step.
pub const DEVICE_COMMANDS: &str = "devices.commands";

pub use tact_framework::devices::device_set_key;

/// What a device is told to do, or (for touch sensors) what it sensed.
#[derive(Clone, Debug, PartialEq)]
pub enum DeviceAction {
    /// Loud speaker: say a text.
    Say(String),
    /// Display (tablet): show an image (a name or path).
    Show(String),
    /// Gripper: move to an opening in [0, 1] (0 closed, 1 fully open).
    Gripper(f64),
    /// LED group: set a colour (RGB in [0, 1]).
    Led([f64; 3]),
    /// Touch sensor (events only): pressed or released.
    Touch(bool),
}

/// A command for one device of one robot.
#[derive(Clone, Debug, PartialEq)]
pub struct DeviceCommand {
    /// Robot instance name.
    pub robot: String,
    /// Device name as the robot module declares it (e.g. `Speaker`, `RightGripper`).
    pub device: String,
    /// What to do.
    pub action: DeviceAction,
}

/// A recorded device command or touch-sensor change.
#[derive(Clone, Debug, PartialEq)]
pub struct DeviceEvent {
    /// Simulation time at which it happened (s).
    pub time: f64,
    /// Robot instance name.
    pub robot: String,
    /// Device name.
    pub device: String,
    /// The command, or the sensor's new state.
    pub action: DeviceAction,
}

/// A touch sensor of a simulated robot.
#[derive(Clone, Debug)]
pub(crate) struct TouchSensor {
    /// Robot index.
    pub robot: usize,
    /// Device name.
    pub device: String,
    /// Body carrying it.
    pub body: usize,
    /// Datastore name of its state.
    pub key: String,
    /// Largest force on its body since the last read (N).
    pub peak_force: f64,
    /// Last published state.
    pub pressed: bool,
    /// For a bumper, the part of its body it covers.
    pub bumper: Option<BumperSector>,
}

/// The part of the base a bumper covers, from its device name: a touch sensor whose name
/// contains `Bumper` senses only forces whose point, in its body frame, is in front
/// (`x > 0`, name with `Front`) or behind (`x < 0`, `Back` or `Rear`), and on the left
/// (`y > 0`, `Left`) or right (`y < 0`, `Right`) when the name says so (the words after
/// `Bumper` first, then those before it).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct BumperSector {
    /// `Some(true)` front, `Some(false)` back, `None` either.
    pub front: Option<bool>,
    /// `Some(true)` left, `Some(false)` right, `None` either.
    pub left: Option<bool>,
}

impl BumperSector {
    /// The sector of a touch sensor named `name`, if it is a bumper.
    pub fn from_name(name: &str) -> Option<Self> {
        let at = name.find("Bumper")?;
        // The words after `Bumper` win over those before it: NAO's `LeftFootBumperRight`
        // is the right part of the left foot's bumper.
        let (before, after) = (&name[..at], &name[at + "Bumper".len()..]);
        let pick = |yes: &[&str], no: &[&str]| {
            [after, before].into_iter().find_map(|part| {
                if yes.iter().any(|w| part.contains(w)) {
                    Some(true)
                } else if no.iter().any(|w| part.contains(w)) {
                    Some(false)
                } else {
                    None
                }
            })
        };
        Some(Self {
            front: pick(&["Front"], &["Back", "Rear"]),
            left: pick(&["Left"], &["Right"]),
        })
    }

    /// Whether a force at `p` (body frame) is on this bumper.
    pub fn covers(&self, p: &nalgebra::Vector3<f64>) -> bool {
        self.front.is_none_or(|f| (p.x > 0.0) == f) && self.left.is_none_or(|l| (p.y > 0.0) == l)
    }
}

/// A gripper of a simulated robot.
#[derive(Clone, Debug)]
pub(crate) struct GripperDevice {
    /// Robot index.
    pub robot: usize,
    /// Device name.
    pub device: String,
    /// Index into the robot's actuators of the joint it drives.
    pub actuator: usize,
    /// Joint limits (rad): opening 0 is `lower`, 1 is `upper`.
    pub lower: f64,
    /// Upper joint limit.
    pub upper: f64,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bumper_sectors_come_from_the_names() {
        let s = |n| BumperSector::from_name(n);
        let sector = |front, left| Some(BumperSector { front, left });
        assert_eq!(s("FrontLeftBumper"), sector(Some(true), Some(true)));
        assert_eq!(s("FrontRightBumper"), sector(Some(true), Some(false)));
        assert_eq!(s("BackBumper"), sector(Some(false), None));
        assert_eq!(s("LeftFootBumperRight"), sector(None, Some(false)));
        assert_eq!(s("RightFootBumperLeft"), sector(None, Some(true)));
        assert_eq!(s("HeadTouch"), None);
        let front_left = s("FrontLeftBumper").unwrap();
        assert!(front_left.covers(&nalgebra::Vector3::new(0.2, 0.1, 0.0)));
        assert!(!front_left.covers(&nalgebra::Vector3::new(0.2, -0.1, 0.0)));
        assert!(!front_left.covers(&nalgebra::Vector3::new(-0.2, 0.1, 0.0)));
    }
}
