//! The simulator behind [`Interface`]: plants of every robot, touches, contacts, agents,
//! the body tracker and devices. The default interface of `tact run`.
//!
//! Its parts: `build` (the world from the `[simulation]` table), `step` (one physics
//! step: agents, tracker capture, forces, contacts, bodies), `device_io` (device commands
//! and mailboxes, touch sensors), `readings` (what `read` publishes: measured states,
//! currents, touches, contacts, tracker samples).
//!
//! # Manifest keys (`[simulation]`, all optional)
//! | key | default | meaning |
//! |---|---|---|
//! | `physics_dt` | 0.001 | internal step (s); each control period runs `round(dt / physics_dt)` equal steps |
//! | `effects` | all true | `{ motor, backlash, friction }`: actuator effects of every robot |
//! | `contact_stiffness` | 3000 | penalty contact stiffness (N/m) |
//! | `contact_damping` | 30 | penalty normal damping and tangential viscous slope (N·s/m) |
//! | `contact_friction` | 0.5 | Coulomb coefficient of penalty contacts |
//! | `touch_threshold` | 0.5 | force (N) above which a touch sensor reads pressed |
//! | `[simulation.robots.<name>]` | | per robot: `drive` = `"actuators"` (default; `"agent"` for a robot an agent drives), `"passive"`, `"kinematic"`; `motors` = `"auto"` (the robot module's motor table when it covers every actuated joint, else sized from each joint's effort limit), `"module"`, `"default"`; `feedback` = `"motor"`/`"link"`; `effects` (overrides); `base = { max_speed, max_angular_speed, max_acceleration, max_angular_acceleration, bumper_stop true, bumper_deceleration 3.0 }` for a planar root (the limits default to the robot module's, else `BaseLimits::GENERIC`: 0.25 m/s, 1 rad/s, 0.5 m/s², 2 rad/s²) (a pressed bumper stops a base command that drives into it, see *Bumpers*); `[...joints.<joint>]` = `{ kp, kd, backlash }` |
//! | `[[simulation.touches]]` | | `robot`, `frame`, `point` (3 numbers) in the frame (m, default 0), `force` (3 numbers) world (N), `start`, `duration` (s), `ramp` (s, default 0) |
//! | `[[simulation.obstacles]]` | | `name`, `shape` = box/sphere/capsule/cylinder, `half_extents` (3 numbers) or `radius` (+ `half_length`), `position` (3 numbers), `rpy` (3 numbers) (rad) |
//! | `[[simulation.agents]]` | none | one simulation agent each: `type` (a registered agent type, `tact plugins list`), then the type's own keys (see `tact plugins list --schema TYPE` or the agent crate's docs, e.g. tact-person's `seated_person`) |
//! | `[simulation.human]` | none | shorthand for one `[[simulation.agents]]` entry of type `seated_person` (the manifests written before agents were a plugin kind) |
//! | `[simulation.tracker]` | | `robot` (first robot no agent drives), `camera_frame` (the robot's first camera device), `human` (the first agent's robot), `pelvis_frame`, `head_frame` (default: the frames the agent driving `human` tracks), `rate` 15 Hz, `latency` 0.1 s, `noise_position` 0.01 m, `noise_angle` 0.02 rad, `dropout_probability` 0.02, `min_range` 0.3 m, `max_range` ∞, `field_of_view_deg` 360 (no limit), `[[simulation.tracker.occlusions]]` = `{ start, duration }` (s; every capture in `[start, start + duration)` is lost as `Occluded`) |
//!
//! # Plant and sensors
//! Each robot has a plant state of its own (`q`, `v`, actuator states), separate from the
//! controller's control state. `write` takes each robot's joint targets
//! ([`joint_targets`]) and, for a planar root, the commanded base twist (the root part of
//! `robot.v`, base frame), then runs the physics steps (see the body step in this module's
//! source: CRBA + Cholesky with a prescribed base, actuators from
//! [`actuator`](super::actuator)). `read` writes the plant's link-side positions and
//! velocities into `q_measured`/`v_measured` (the joint-side sensors the robot's memory
//! reports; the servo's motor encoder stays inside the actuator; the base pose is exact
//! odometry).
//!
//! # Datastore names
//! - `tracker.pelvis`, `tracker.head` ([`TrackedFrame`]),
//!   `tracker.visible` (`bool`): see [`tracker`](super::tracker);
//! - `"<robot>.touch.<device>"` (`bool`) for every touch sensor a robot module declares;
//! - `"<robot>.motor_currents"` (`Vec<f64>`, A, reference joint order) for actuated robots;
//! - `devices.commands` (`Vec<DeviceCommand>`): the queue `write` drains, see
//!   [`devices`](super::devices);
//! - `sim.human_contact_force` (`f64`, N; [`HUMAN_CONTACT_FORCE`]): over the physics steps
//!   of the last control period, the largest sum of the magnitudes of the penalty forces
//!   that robots (not obstacles, not scripted touches) applied on the person (the robot
//!   the first agent drives, else the tracker's `human`). Magnitudes are summed so that two
//!   opposite presses do not cancel; 0 when nothing touches;
//! - `sim.contacts` (`Vec<SimContact>`; [`SIM_CONTACTS`]): the penalty contacts of the
//!   last control period, one per pair of bodies (robot body or obstacle), with the largest
//!   force magnitude between them over the period's steps.
//!
//! # Agents
//! Each `[[simulation.agents]]` entry is built by the agent type it names (a plugin kind
//! of its own, [`tact_framework::agent`]); the simulator knows no agent type. Every
//! physics step, before the forces of the step, each agent reads the robots' plant states
//! and kinematics and the previous step's contacts, writes the joint drive of the robot
//! it drives (springs, dampers and torques, integrated implicitly by the body step) and
//! may apply forces. Between control periods it hears what the robots said or showed.
//! [`Simulation::agents`] gives the agents for reports and tests.
//!
//! # Bumpers
//! A touch sensor whose device name contains `Bumper` (Pepper's `FrontLeftBumper`,
//! `FrontRightBumper`, `BackBumper`) senses only forces on the part of its body its name
//! says (front `x > 0` / back `x < 0`, left `y > 0` / right `y < 0`, body frame). While a
//! front bumper senses more than `touch_threshold`, a base command with a forward
//! component (`v_x > 0`) is replaced by a stop at `bumper_deceleration` (a back bumper:
//! `v_x < 0`); commands that move away pass, so the controller can back off.
//!
//! # Determinism
//! All randomness (tracker noise and dropouts) comes from one `StdRng` seeded with the
//! run's seed, drawn in a fixed order; nothing reads the wall clock. Two runs with one seed
//! and one manifest give bit-identical plant states, readings and events.

use super::actuator::{module_params_for_joint, Actuator, EffectSwitches, MotorParams};
use super::body::{Drive, JointActuator, PlantBody};
use super::contact::{
    apply_touches, bounding_radius, AppliedForce, ContactLaw, ContactParty, ContactRecord,
    ContactShape, ContactWorld, Owner, SimContact, Touch, HUMAN_CONTACT_FORCE, SIM_CONTACTS,
};
use super::devices::{
    device_set_key, BumperSector, DeviceAction, DeviceCommand, DeviceEvent, GripperDevice,
    TouchSensor, DEVICE_COMMANDS,
};
use super::tracker::{
    TrackedFrame, Tracker, TrackerSample, TrackerSettings, TRACKER_HEAD, TRACKER_PELVIS,
    TRACKER_VISIBLE,
};
use nalgebra::{DVector, Vector3};
use rand::rngs::StdRng;
use rand::SeedableRng;
use tact_framework::agent::{AgentForce, BodyContact, DrivenJoint, SimAgent};
use tact_framework::collision::Shape;
use tact_framework::config::ConfigError;
use tact_framework::controller::Controller;
use tact_framework::dynamics;
use tact_framework::interface::{joint_targets, Interface, InterfaceError};
use tact_framework::model::RootJoint;
use tact_framework::robot::BaseLimits;
use tact_framework::robot::{DeviceKind, Robot};

mod build;
mod device_io;
mod readings;
mod step;

/// Owner string of configuration errors.
const OWNER: &str = "simulation";

/// The built-in simulator; see the module documentation.
pub struct Simulation {
    bodies: Vec<PlantBody>,
    physics_dt: f64,
    time: f64,
    touches: Vec<Touch>,
    contacts: ContactWorld,
    law: ContactLaw,
    touch_threshold: f64,
    tracker: Option<Tracker>,
    sensors: Vec<TouchSensor>,
    grippers: Vec<GripperDevice>,
    declared_devices: Vec<Option<Vec<String>>>,
    events: Vec<DeviceEvent>,
    rng: StdRng,
    applied: Vec<AppliedForce>,
    current_keys: Vec<String>,
    /// The agents, in manifest order, and the joint drive of the robot each drives.
    agents: Vec<Box<dyn SimAgent>>,
    agent_drives: Vec<Vec<DrivenJoint>>,
    /// Per body, the agent driving it.
    driver: Vec<Option<usize>>,
    /// The previous step's contacts as agents read them.
    agent_contacts: Vec<BodyContact>,
    /// The forces agents apply at the current step.
    agent_forces: Vec<AgentForce>,
    /// The robot whose contact forces are summed in `sim.human_contact_force`.
    contact_human: Option<usize>,
    obstacle_names: Vec<String>,
    records: Vec<ContactRecord>,
    /// Largest total robot force on the human over the current period's steps (N).
    period_human_force: f64,
    /// Contacts of the current period: owners and their largest force (N).
    period_contacts: Vec<(Owner, Owner, f64)>,
    step_contacts: Vec<(Owner, Owner, f64)>,
}

impl std::fmt::Debug for Simulation {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Simulation")
            .field(
                "robots",
                &self.bodies.iter().map(|b| &b.name).collect::<Vec<_>>(),
            )
            .field("physics_dt", &self.physics_dt)
            .field("time", &self.time)
            .finish()
    }
}

impl Simulation {
    /// A simulation with every default (see the module documentation).
    pub fn new(ctl: &Controller, seed: u64) -> Result<Simulation, ConfigError> {
        Self::from_config(&toml::Table::new(), ctl, seed)
    }

    /// Simulation time (s).
    pub fn time(&self) -> f64 {
        self.time
    }

    /// The internal physics step (s).
    pub fn physics_dt(&self) -> f64 {
        self.physics_dt
    }

    /// Every device command and touch-sensor change so far, in time order.
    pub fn events(&self) -> &[DeviceEvent] {
        &self.events
    }

    /// The agents, in manifest order (`[simulation.human]` first).
    pub fn agents(&self) -> &[Box<dyn SimAgent>] {
        &self.agents
    }

    /// The agents, mutably (to change a scripted behaviour during a test).
    pub fn agents_mut(&mut self) -> &mut [Box<dyn SimAgent>] {
        &mut self.agents
    }

    /// Every tracker capture so far (published or not), in time order.
    pub fn tracker_log(&self) -> &[TrackerSample] {
        self.tracker.as_ref().map_or(&[], |t| &t.log)
    }

    fn body(&self, robot: &str) -> Option<&PlantBody> {
        self.bodies.iter().find(|b| b.name == robot)
    }

    /// The plant configuration of `robot`.
    pub fn plant_q(&self, robot: &str) -> Option<&DVector<f64>> {
        self.body(robot).map(|b| &b.q)
    }

    /// The plant velocity of `robot`.
    pub fn plant_v(&self, robot: &str) -> Option<&DVector<f64>> {
        self.body(robot).map(|b| &b.v)
    }

    /// Sets the plant state of `robot` (sizes must match its model); actuators are reset at
    /// rest at the new joint positions. Returns false for an unknown robot or a bad size.
    pub fn set_plant_state(&mut self, robot: &str, q: &DVector<f64>, v: &DVector<f64>) -> bool {
        let Some(b) = self.bodies.iter_mut().find(|b| b.name == robot) else {
            return false;
        };
        if q.len() != b.model.nq || v.len() != b.model.nv {
            return false;
        }
        b.q.copy_from(q);
        b.v.copy_from(v);
        for a in &mut b.actuators {
            a.actuator.reset(q[a.q_index]);
        }
        true
    }

    /// External joint torques `Σ Jᵀ f` of the last physics step (touches and contacts).
    pub fn external_torque(&self, robot: &str) -> Option<&DVector<f64>> {
        self.body(robot).map(|b| &b.tau_ext)
    }

    /// Joint torques the robot's own drive (motors, or an agent's drive) applied in the
    /// last physics step.
    pub fn drive_torque(&self, robot: &str) -> Option<&DVector<f64>> {
        self.body(robot).map(|b| &b.tau_drive)
    }

    /// The actuator of `joint` of `robot`, if it is simulated with one.
    pub fn actuator(&self, robot: &str, joint: &str) -> Option<&Actuator> {
        self.body(robot)?
            .actuators
            .iter()
            .find(|a| a.name == joint)
            .map(|a| &a.actuator)
    }

    fn error(&self, message: impl Into<String>) -> InterfaceError {
        InterfaceError {
            interface: "sim".into(),
            message: message.into(),
        }
    }
}

/// The dotted path, within the `[simulation]` table, of the key a configuration error of
/// [`Simulation::from_config`] names (`agents[0].look_at.frame` for a bad `frame` in the
/// first agent's `look_at` table), for locating it in the manifest: nested tables are read
/// as their own configs, whose owner strings list the tables in backquotes.
pub fn manifest_key(e: &ConfigError) -> String {
    let mut parts: Vec<&str> = e.owner.split('`').skip(1).step_by(2).collect();
    if !e.key.is_empty() {
        parts.push(&e.key);
    }
    parts.join(".")
}

impl Interface for Simulation {
    fn name(&self) -> &str {
        "sim"
    }

    fn start(&mut self, ctl: &mut Controller) -> Result<(), InterfaceError> {
        if self.tracker.is_some() && !ctl.datastore.contains(TRACKER_VISIBLE) {
            ctl.datastore.insert(TRACKER_VISIBLE, false);
        }
        self.read(ctl)
    }

    fn read(&mut self, ctl: &mut Controller) -> Result<(), InterfaceError> {
        if ctl.robots.len() != self.bodies.len() {
            return Err(
                self.error("the controller's robots changed since the simulation was built")
            );
        }
        self.publish_states(ctl);
        self.publish_touches(ctl);
        self.report_device_sets(ctl);
        self.publish_contacts(ctl);
        self.publish_tracker(ctl);
        Ok(())
    }

    fn write(&mut self, ctl: &mut Controller) -> Result<(), InterfaceError> {
        if ctl.robots.len() != self.bodies.len() {
            return Err(
                self.error("the controller's robots changed since the simulation was built")
            );
        }
        if !(ctl.dt.is_finite() && ctl.dt > 0.0) {
            return Err(self.error(format!("invalid control period {}", ctl.dt)));
        }
        self.run_device_commands(ctl)?;
        self.poll_device_sets(ctl);
        for (robot, body) in ctl.robots.iter().zip(&mut self.bodies) {
            let bad = |what: &str| InterfaceError {
                interface: "sim".into(),
                message: format!("robot '{}' has a non-finite {what}", robot.name),
            };
            match body.drive {
                Drive::Actuators => {
                    let targets = joint_targets(robot).ok_or_else(|| bad("joint target"))?;
                    for a in &mut body.actuators {
                        if let Some(s) = a.ref_slot {
                            a.target = targets[s];
                        }
                    }
                }
                Drive::Kinematic => {
                    if robot.q.iter().chain(robot.v.iter()).any(|x| !x.is_finite()) {
                        return Err(bad("configuration"));
                    }
                    body.command_q.copy_from(&robot.q);
                    body.command_v.copy_from(&robot.v);
                }
                Drive::Passive | Drive::Agent => {}
            }
            if body.base.is_some() && body.model.root() == RootJoint::Planar {
                let cmd = [robot.v[0], robot.v[1], robot.v[2]];
                if cmd.iter().any(|x| !x.is_finite()) {
                    return Err(bad("base velocity"));
                }
                body.base_command = cmd;
            }
        }
        let n = (ctl.dt / self.physics_dt).round().max(1.0) as usize;
        let h = ctl.dt / n as f64;
        self.period_human_force = 0.0;
        self.period_contacts.clear();
        for k in 0..n {
            self.physics_step(h, k == 0)?;
        }
        Ok(())
    }
}
