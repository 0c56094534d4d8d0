//! The simulator behind [`Interface`]: plants of every robot, touches, contacts, the human
//! model, the body tracker and devices. The default interface of `tact run`.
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
//! | `[simulation.robots.<name>]` | | per robot: `drive` = `"actuators"` (default; `"human"` for the `[simulation.human]` robot), `"passive"`, `"kinematic"`; `motors` = `"auto"` (the robot module's motor table when it covers every actuated joint, else sized from each joint's effort limit), `"module"`, `"default"`; `feedback` = `"motor"`/`"link"`; `effects` (overrides); `base = { max_speed, max_angular_speed, max_acceleration, max_angular_acceleration, bumper_stop true, bumper_deceleration 3.0 }` for a planar root (the limits default to the robot module's, else `BaseLimits::GENERIC`: 0.25 m/s, 1 rad/s, 0.5 m/s², 2 rad/s²) (a pressed bumper stops a base command that drives into it, see *Bumpers*); `[...joints.<joint>]` = `{ kp, kd, backlash }` |
//! | `[[simulation.touches]]` | | `robot`, `frame`, `point` (3 numbers) in the frame (m, default 0), `force` (3 numbers) world (N), `start`, `duration` (s), `ramp` (s, default 0) |
//! | `[[simulation.obstacles]]` | | `name`, `shape` = box/sphere/capsule/cylinder, `half_extents` (3 numbers) or `radius` (+ `half_length`), `position` (3 numbers), `rpy` (3 numbers) (rad) |
//! | `[simulation.human]` | | `robot`, `mode` = `"hold"` / `"torque_profile"`, `stiffness` 100 N·m/rad, `damping` 10 N·m·s/rad, `gravity_compensation` true, `profile_damping` 0.5, `[[simulation.human.profile]]` = `{ joint, times [..], torques [..] }`, `head_frame` `"HeadLink"` (the gaze frame, +x = gaze direction) |
//! | `[simulation.human.look_at]` | none: never looks | `robot`, `frame` (required), `delay` 3 s, `duration` 3 s, `after` = `"display"` (the robot's first display command) / `"start"`, `retrigger` false (true: every display command after the current window has ended opens a new one), `time_constant` 0.3 s (first-order approach of the head targets), `joints` `["Head_0", "Head_1", "Head_2"]`; afterwards the head returns to its initial posture (straight ahead) |
//! | `[[simulation.human.hand_offer]]` | none | one table or an array of tables: `when_said` (required; case-insensitive substring of a text the robot's speaker says), `robot`, `frame` (required: the robot frame to reach), `hand` = `"right"` (`r_gripper`) / `"left"` (`l_gripper`), `hand_frame` (any human frame, overrides `hand`), `offset` (3 numbers) m in the robot frame (default 0), `delay` 1 s, `duration` 2 s (minimum-jerk reach to `standoff` 0.1 m short of the target: back towards the hand, or along `approach`, a world direction such as `[0, 0, 1]` for from above), `via` (3 numbers, m in the person's `base_link` frame: a point the reach passes at half time), `approach_speed` 0.05 m/s (the placing of the last `standoff`), `press_force` 3 N (contact force the hand settles on once it touches the robot; a huge value turns the regulation off), `hold` s (default ∞: the hand stays), `stiffness` N·m/rad of the arm's joints while the hand is out (default: the human's); each offer fires once |
//! | `[[simulation.human.sway]]` | | `joint`, `amplitude` (rad), `period` 7 s, `phase` 0 rad: adds `amplitude · sin(2π (t − t₀) / period + phase)` (t₀ the start time) to the joint's hold target |
//! | `[simulation.tracker]` | | `robot` (first non-human robot), `camera_frame` (the robot's first camera device), `human` (the human robot), `pelvis_frame` `"base_link"`, `head_frame` `"HeadLink"`, `rate` 15 Hz, `latency` 0.1 s, `noise_position` 0.01 m, `noise_angle` 0.02 rad, `dropout_probability` 0.02, `min_range` 0.3 m, `max_range` ∞, `field_of_view_deg` 360 (no limit), `[[simulation.tracker.occlusions]]` = `{ start, duration }` (s; every capture in `[start, start + duration)` is lost as `Occluded`) |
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
//!   that robots (not obstacles, not scripted touches) applied on the human (the
//!   `[simulation.human]` robot, else the tracker's). Magnitudes are summed so that two
//!   opposite presses do not cancel; 0 when nothing touches;
//! - `sim.contacts` (`Vec<SimContact>`; [`SIM_CONTACTS`]): the penalty contacts of the
//!   last control period, one per pair of bodies (robot body or obstacle), with the largest
//!   force magnitude between them over the period's steps.
//!
//! # The person's behaviour
//! `look_at`, `hand_offer` and `sway` move the human drive's hold targets; see
//! [`human_behaviour`](super::human_behaviour) for what each does. The human model's
//! `HeadLink` +x axis is the gaze direction (the model faces +x at q = 0; the head joints
//! rotate about the frame's origin, so the direction from `tracker.head`'s position to a
//! frame does not depend on where the head turns). [`Simulation::gaze_windows`] and
//! [`Simulation::hand_offers`] report what happened.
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
use super::human::{HumanDrive, HumanJoint, TorqueProfile};
use super::human_behaviour::{Behaviour, HandOfferStatus};
use super::settings;
use super::tracker::{
    TrackedFrame, Tracker, TrackerSample, TrackerSettings, TRACKER_HEAD, TRACKER_PELVIS,
    TRACKER_VISIBLE,
};
use nalgebra::{DVector, Vector3};
use rand::rngs::StdRng;
use rand::SeedableRng;
use tact_framework::collision::Shape;
use tact_framework::config::{ranges, Config, ConfigError, Range};
use tact_framework::controller::Controller;
use tact_framework::dynamics;
use tact_framework::interface::{joint_targets, Interface, InterfaceError};
use tact_framework::model::RootJoint;
use tact_framework::robot::BaseLimits;
use tact_framework::robot::{DeviceKind, Robot};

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
    human: Option<usize>,
    /// The robot whose contact forces are summed in `sim.human_contact_force`.
    contact_human: Option<usize>,
    behaviour: Option<Behaviour>,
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

/// The physics step (s): ≥ 1e-6 s keeps a simulated second under a million substeps;
/// ≤ 0.1 s, since a longer step resolves no contact of the default 3000 N/m spring
/// (its period with a 1 kg link is 2π √(1/3000) ≈ 0.11 s).
const PHYSICS_DT: Range = Range::closed(1e-6, 0.1, "s");
/// Contact spring stiffness (N/m): 1e8 N/m is stiffer than a steel contact of the
/// robots' sizes, so any larger value is a unit mistake.
const CONTACT_STIFFNESS: Range = Range::closed(0.0, 1e8, "N/m");
/// Contact damping (N·s/m): the critical damping 2√(k m) of the stiffest spring above
/// on a 100 kg body is 2e5; 1e6 leaves margin.
const CONTACT_DAMPING: Range = Range::closed(0.0, 1e6, "N·s/m");
/// Coulomb friction coefficient: everyday materials stay below 1.5 (rubber on concrete
/// ≈ 1); 10 only refuses mistakes.
const FRICTION: Range = Range::closed(0.0, 10.0, "");
/// Force at which a touch sensor counts as pressed (N): > 0, or every sensor is always
/// pressed; ≤ 1e4 N (a tonne-force, far above any sensor's range).
const FORCE_THRESHOLD: Range = Range::above(0.0, 1e4, "N");
/// A scripted touch's force components (N): the same tonne-force bound.
const TOUCH_FORCE: Range = Range::closed(-1e4, 1e4, "N");
/// The simulated human's joint stiffness (N·m/rad): a person's joint stiffness is at most
/// a few hundred N·m/rad (the ankle's), 1e4 refuses mistakes.
pub(super) const HUMAN_STIFFNESS: Range = Range::closed(0.0, 1e4, "N·m/rad");
/// The simulated human's joint damping (N·m·s/rad), a tenth of the stiffness bound.
const HUMAN_DAMPING: Range = Range::closed(0.0, 1e3, "N·m·s/rad");
/// Servo proportional gain (V/rad): the output saturates at the supply voltage, so above
/// 1e6 V/rad it saturates at a microradian error and is a bang-bang servo.
const SERVO_KP: Range = Range::closed(0.0, 1e6, "V/rad");
/// Servo derivative gain (V·s/rad), bounded like `kp`.
const SERVO_KD: Range = Range::closed(0.0, 1e6, "V·s/rad");
/// Backlash gap (rad): Pepper's and NAO's gearboxes have gaps of hundredths of a radian;
/// 0.5 rad (29°) is a gap no gearbox has.
const BACKLASH: Range = Range::closed(0.0, 0.5, "rad");
/// Tracker rate (Hz): ≥ 1e-3 (one capture every 17 min), ≤ 1e4 (faster than any control
/// loop, so every step would capture anyway).
const TRACKER_RATE: Range = Range::closed(1e-3, 1e4, "Hz");
/// Tracker angle noise (rad, standard deviation): at most π, a uniformly random heading.
const NOISE_ANGLE: Range = Range::closed(0.0, std::f64::consts::PI, "rad");
/// Tracker field of view (degrees): a full turn at most.
const FIELD_OF_VIEW_DEG: Range = Range::closed(0.0, 360.0, "deg");

/// The motor parameters of one joint from the robot's motor table choice.
fn motor_params(
    table: &str,
    robot: &Robot,
    joint: &str,
    effort: f64,
    cfg: &Config<'_>,
) -> Result<MotorParams, ConfigError> {
    match table {
        "module" => robot
            .module
            .as_ref()
            .and_then(|m| module_params_for_joint(m.as_ref(), joint))
            .ok_or_else(|| {
                cfg.error(
                    "motors",
                    match &robot.module {
                        Some(m) => format!(
                            "joint '{joint}' of robot '{}' is not in robot module '{}''s motor table",
                            robot.name,
                            m.name()
                        ),
                        None => format!(
                            "robot '{}' has no robot module, hence no motor table",
                            robot.name
                        ),
                    },
                )
            }),
        _ => Ok(MotorParams::default_for_effort(effort)),
    }
}

impl Simulation {
    /// A simulation with every default (see the module documentation).
    pub fn new(ctl: &Controller, seed: u64) -> Result<Simulation, ConfigError> {
        Self::from_config(&toml::Table::new(), ctl, seed)
    }

    /// Builds the simulation of `ctl`'s robots from the manifest's `[simulation]` table.
    ///
    /// Plants start at rest at each robot's current control configuration `q`.
    pub fn from_config(
        table: &toml::Table,
        ctl: &Controller,
        seed: u64,
    ) -> Result<Simulation, ConfigError> {
        let cfg = Config::new(OWNER, table);
        cfg.check_keys(&[
            "physics_dt",
            "effects",
            "contact_stiffness",
            "contact_damping",
            "contact_friction",
            "touch_threshold",
            "robots",
            "touches",
            "obstacles",
            "human",
            "tracker",
        ])?;
        let physics_dt = cfg.f64_in("physics_dt", 0.001, PHYSICS_DT)?;
        let effects = settings::effects(&cfg, "effects", EffectSwitches::ALL)?;
        let law = ContactLaw {
            stiffness: cfg.f64_in("contact_stiffness", 3000.0, CONTACT_STIFFNESS)?,
            damping: cfg.f64_in("contact_damping", 30.0, CONTACT_DAMPING)?,
            friction: cfg.f64_in("contact_friction", 0.5, FRICTION)?,
        };
        let touch_threshold = cfg.f64_in("touch_threshold", 0.5, FORCE_THRESHOLD)?;

        let robot_index = |c: &Config<'_>, key: &str, name: &str| {
            ctl.robot_index(name).ok_or_else(|| {
                let names: Vec<&str> = ctl.robots.iter().map(|r| r.name.as_str()).collect();
                c.error(
                    key,
                    format!("no robot '{name}' (robots: {})", names.join(", ")),
                )
            })
        };
        let frame_index = |c: &Config<'_>, key: &str, robot: &Robot, name: &str| {
            robot.frame(name).ok_or_else(|| {
                c.error(key, format!("robot '{}' has no frame '{name}'", robot.name))
            })
        };

        // The human, if any.
        let human_cfg = cfg.opt_table("human")?;
        let human = match &human_cfg {
            Some(h) => {
                h.check_keys(&[
                    "robot",
                    "mode",
                    "stiffness",
                    "damping",
                    "gravity_compensation",
                    "profile_damping",
                    "profile",
                    "head_frame",
                    "look_at",
                    "hand_offer",
                    "sway",
                ])?;
                Some(robot_index(h, "robot", h.str("robot")?)?)
            }
            None => None,
        };

        // Per-robot settings.
        let robots_cfg = cfg.opt_table("robots")?;
        if let Some(rc) = &robots_cfg {
            for name in rc.table().keys() {
                robot_index(rc, name, name)?;
            }
        }
        let mut bodies = Vec::with_capacity(ctl.robots.len());
        let mut current_keys = Vec::new();
        for (ri, robot) in ctl.robots.iter().enumerate() {
            let empty = toml::Table::new();
            let rcfg = match robots_cfg.as_ref().map(|rc| rc.opt_table(&robot.name)) {
                Some(r) => r?.unwrap_or_else(|| Config::new("", &empty)),
                None => Config::new("", &empty),
            };
            rcfg.check_keys(&["drive", "motors", "feedback", "effects", "base", "joints"])?;
            let drive = match rcfg.opt_str("drive")? {
                None if Some(ri) == human => Drive::Human,
                None | Some("actuators") => Drive::Actuators,
                Some("passive") => Drive::Passive,
                Some("kinematic") => Drive::Kinematic,
                Some("human") if Some(ri) == human => Drive::Human,
                Some(other) => {
                    return Err(rcfg.error(
                        "drive",
                        format!(
                            "unknown drive '{other}' (expected actuators, passive or \
                             kinematic; \"human\" needs [simulation.human])"
                        ),
                    ))
                }
            };
            let module_limits = robot
                .module
                .as_ref()
                .and_then(|m| m.base_limits())
                .unwrap_or(BaseLimits::GENERIC);
            let mut body = PlantBody::new(
                &robot.name,
                robot.model.clone(),
                &robot.q,
                drive,
                module_limits,
            );
            if body.base.is_some() {
                body.base = Some(settings::base_limits(&rcfg, module_limits)?);
                body.bumper_brake = settings::bumper_brake(&rcfg)?;
            }
            if drive == Drive::Actuators {
                body.set_actuators(Self::build_actuators(robot, &rcfg, effects)?);
                current_keys.push(format!("{}.motor_currents", robot.name));
            } else {
                current_keys.push(String::new());
            }
            bodies.push(body);
        }

        // Human drive.
        if let (Some(hi), Some(h)) = (human, &human_cfg) {
            let mode = h.opt_str("mode")?.unwrap_or("hold");
            if mode != "hold" && mode != "torque_profile" {
                return Err(h.error(
                    "mode",
                    format!("unknown mode '{mode}' (expected hold or torque_profile)"),
                ));
            }
            let stiffness = h.f64_in("stiffness", 100.0, HUMAN_STIFFNESS)?;
            let damping = h.f64_in("damping", 10.0, HUMAN_DAMPING)?;
            let gc = h.opt_bool("gravity_compensation")?.unwrap_or(true);
            let profile_damping = h.f64_in("profile_damping", 0.5, HUMAN_DAMPING)?;
            let robot = &ctl.robots[hi];
            let mut joints: Vec<(String, HumanJoint)> = robot
                .model
                .actuated_joints()
                .map(|j| {
                    (
                        j.name.clone(),
                        HumanJoint {
                            q_index: j.q_index,
                            v_index: j.v_index,
                            hold: robot.q[j.q_index],
                            stiffness,
                            damping,
                            gravity_compensation: gc,
                            profile: None,
                        },
                    )
                })
                .collect();
            let profiles = settings::table_list(h, "profile", "simulation `human`")?;
            if mode == "hold" && !profiles.is_empty() {
                return Err(h.error("profile", "a profile needs mode = \"torque_profile\""));
            }
            for p in profiles {
                p.check_keys(&["joint", "times", "torques"])?;
                let name = p.str("joint")?;
                let slot = joints.iter_mut().find(|(n, _)| n == name).ok_or_else(|| {
                    p.error(
                        "joint",
                        format!("robot '{}' has no actuated joint '{name}'", robot.name),
                    )
                })?;
                let times = p
                    .opt_finite_list("times")?
                    .ok_or_else(|| p.error("times", "missing (expected numbers)"))?;
                let torques = p
                    .opt_finite_list("torques")?
                    .ok_or_else(|| p.error("torques", "missing (expected numbers)"))?;
                let profile = checked_profile(times, torques).map_err(|m| p.error("times", m))?;
                slot.1.profile = Some(profile);
                slot.1.stiffness = 0.0;
                slot.1.damping = profile_damping;
                slot.1.gravity_compensation = false;
            }
            bodies[hi].human = Some(HumanDrive::new(joints.into_iter().map(|j| j.1).collect()));
        }
        let behaviour = match (human, &human_cfg) {
            (Some(hi), Some(h)) => match &bodies[hi].human {
                Some(drive) => Behaviour::from_config(h, ctl, hi, drive)?,
                None => None,
            },
            _ => None,
        };

        // Touches.
        let mut touches = Vec::new();
        for t in settings::table_list(&cfg, "touches", OWNER)? {
            t.check_keys(&[
                "robot", "frame", "point", "force", "start", "duration", "ramp",
            ])?;
            let ri = robot_index(&t, "robot", t.str("robot")?)?;
            let robot = &ctl.robots[ri];
            let frame = frame_index(&t, "frame", robot, t.str("frame")?)?;
            let force = t
                .opt_f64_array_in("force", 3, TOUCH_FORCE)?
                .map(|f| Vector3::new(f[0], f[1], f[2]))
                .ok_or_else(|| t.error("force", "missing (expected 3 numbers)"))?;
            touches.push(Touch {
                robot: ri,
                body: robot.model.frames[frame].body,
                frame,
                point: t
                    .opt_finite_vector3("point")?
                    .unwrap_or_else(Vector3::zeros),
                force,
                start: t.f64_in("start", 0.0, ranges::DURATION)?,
                // Unset: the touch lasts for ever.
                duration: t.f64_in("duration", f64::INFINITY, ranges::DURATION)?,
                ramp: t.f64_in("ramp", 0.0, ranges::DURATION)?,
            });
        }

        // Contact shapes: robots' and obstacles'.
        let mut shapes = Vec::new();
        for (ri, robot) in ctl.robots.iter().enumerate() {
            for s in &robot.shapes {
                shapes.push(ContactShape {
                    owner: Owner::Robot {
                        robot: ri,
                        body: robot.model.frames[s.frame].body,
                        frame: s.frame,
                    },
                    placement: s.placement,
                    radius: bounding_radius(&s.shape),
                    shape: s.shape.clone(),
                });
            }
        }
        let mut obstacle_names = Vec::new();
        for (i, o) in settings::table_list(&cfg, "obstacles", OWNER)?
            .into_iter()
            .enumerate()
        {
            o.check_keys(&[
                "name",
                "shape",
                "half_extents",
                "radius",
                "half_length",
                "position",
                "rpy",
            ])?;
            let name = o
                .opt_str("name")?
                .map_or_else(|| format!("obstacle{i}"), str::to_string);
            let shape = Shape::new(&name, &settings::geometry(&o)?)
                .map_err(|e| o.error("shape", e.to_string()))?;
            shapes.push(ContactShape {
                owner: Owner::Obstacle(obstacle_names.len()),
                placement: settings::pose(&o)?,
                radius: bounding_radius(&shape),
                shape,
            });
            obstacle_names.push(name);
        }
        let contacts = ContactWorld::new(shapes);

        // Devices declared by the robot modules.
        let mut sensors = Vec::new();
        let mut grippers = Vec::new();
        let mut declared_devices = Vec::new();
        for (ri, robot) in ctl.robots.iter().enumerate() {
            let Some(module) = &robot.module else {
                declared_devices.push(None);
                continue;
            };
            let decls = module.devices();
            declared_devices.push(Some(decls.iter().map(|d| d.name.clone()).collect()));
            for d in decls {
                let Some(frame) = robot.frame(&d.link) else {
                    continue;
                };
                match &d.kind {
                    DeviceKind::TouchSensor => sensors.push(TouchSensor {
                        robot: ri,
                        key: format!("{}.touch.{}", robot.name, d.name),
                        device: d.name.clone(),
                        body: robot.model.frames[frame].body,
                        peak_force: 0.0,
                        pressed: false,
                        bumper: BumperSector::from_name(&d.name),
                    }),
                    DeviceKind::Gripper { joint } => {
                        let found = bodies[ri].actuators.iter().position(|a| &a.name == joint);
                        if let (Some(actuator), Some(b)) = (found, robot.joint(joint)) {
                            let j = &robot.model.joints[b];
                            grippers.push(GripperDevice {
                                robot: ri,
                                device: d.name.clone(),
                                actuator,
                                lower: j.lower,
                                upper: j.upper,
                            });
                        }
                    }
                    _ => {}
                }
            }
        }

        // Tracker.
        let tracker = match cfg.opt_table("tracker")? {
            None => None,
            Some(t) => Some(Tracker::new(
                Self::tracker_settings(&t, ctl, human)?,
                ctl.time,
            )),
        };
        let contact_human = human.or(tracker.as_ref().map(|t| t.settings.human));

        Ok(Simulation {
            bodies,
            physics_dt,
            time: ctl.time,
            touches,
            contacts,
            law,
            touch_threshold,
            tracker,
            sensors,
            grippers,
            declared_devices,
            events: Vec::new(),
            rng: StdRng::seed_from_u64(seed),
            applied: Vec::new(),
            current_keys,
            human,
            contact_human,
            behaviour,
            obstacle_names,
            records: Vec::new(),
            period_human_force: 0.0,
            period_contacts: Vec::new(),
            step_contacts: Vec::new(),
        })
    }

    /// The actuators of a robot from its `[simulation.robots.<name>]` table.
    fn build_actuators(
        robot: &Robot,
        rcfg: &Config<'_>,
        global: EffectSwitches,
    ) -> Result<Vec<JointActuator>, ConfigError> {
        let effects = settings::effects(rcfg, "effects", global)?;
        let feedback = settings::feedback(rcfg)?;
        let mut table = rcfg.opt_str("motors")?.unwrap_or("auto");
        if !matches!(table, "auto" | "module" | "default") {
            return Err(rcfg.error(
                "motors",
                format!("unknown motor table '{table}' (expected auto, module or default)"),
            ));
        }
        if table == "auto" {
            // The module's table when it covers every actuated joint, else sized from
            // each joint's effort limit.
            let covered = robot.module.as_ref().is_some_and(|m| {
                robot
                    .model
                    .actuated_joints()
                    .all(|j| module_params_for_joint(m.as_ref(), &j.name).is_some())
            });
            table = if covered { "module" } else { "default" };
        }
        let joints_cfg = rcfg.opt_table("joints")?;
        if let Some(jc) = &joints_cfg {
            for name in jc.table().keys() {
                if robot.joint(name).is_none() {
                    return Err(jc.error(
                        name,
                        format!("robot '{}' has no joint '{name}'", robot.name),
                    ));
                }
            }
        }
        let mut out = Vec::new();
        for j in robot.model.actuated_joints() {
            let mut p =
                motor_params(table, robot, &j.name, j.effort_limit, rcfg)?.with_effects(effects);
            if let Some(fb) = feedback {
                p.feedback = fb;
            }
            if let Some(Some(jt)) = joints_cfg
                .as_ref()
                .map(|jc| jc.opt_table(&j.name))
                .transpose()?
            {
                jt.check_keys(&["kp", "kd", "backlash"])?;
                p.kp = jt.f64_in("kp", p.kp, SERVO_KP)?;
                p.kd = jt.f64_in("kd", p.kd, SERVO_KD)?;
                p.backlash = jt.f64_in("backlash", p.backlash, BACKLASH)?;
            }
            let q0 = robot.q[j.q_index];
            let actuator = Actuator::new(p, q0)
                .map_err(|e| rcfg.error("joints", format!("joint '{}': {e}", j.name)))?;
            let b = robot.joint(&j.name).unwrap_or(usize::MAX);
            out.push(JointActuator {
                name: j.name.clone(),
                q_index: j.q_index,
                v_index: j.v_index,
                ref_slot: robot.reference_joints.iter().position(|&r| r == b),
                friction: actuator.link_friction(),
                actuator,
                target: q0.clamp(j.lower, j.upper),
                override_target: None,
            });
        }
        Ok(out)
    }

    /// The tracker's settings from `[simulation.tracker]`.
    fn tracker_settings(
        t: &Config<'_>,
        ctl: &Controller,
        human: Option<usize>,
    ) -> Result<TrackerSettings, ConfigError> {
        t.check_keys(&[
            "robot",
            "camera_frame",
            "human",
            "pelvis_frame",
            "head_frame",
            "rate",
            "latency",
            "noise_position",
            "noise_angle",
            "dropout_probability",
            "min_range",
            "max_range",
            "field_of_view_deg",
            "occlusions",
        ])?;
        let find = |key: &str, name: &str| {
            ctl.robot_index(name)
                .ok_or_else(|| t.error(key, format!("no robot '{name}'")))
        };
        let human = match t.opt_str("human")? {
            Some(n) => find("human", n)?,
            None => human.ok_or_else(|| {
                t.error(
                    "human",
                    "missing (and no [simulation.human] names the human)",
                )
            })?,
        };
        let robot = match t.opt_str("robot")? {
            Some(n) => find("robot", n)?,
            None => (0..ctl.robots.len())
                .find(|&i| i != human)
                .ok_or_else(|| t.error("robot", "missing (no robot besides the human)"))?,
        };
        let r = &ctl.robots[robot];
        let camera_name = match t.opt_str("camera_frame")? {
            Some(c) => c.to_string(),
            None => r
                .module
                .as_ref()
                .and_then(|m| {
                    m.devices()
                        .into_iter()
                        .find(|d| d.kind == DeviceKind::Camera)
                        .map(|d| d.link)
                })
                .ok_or_else(|| t.error("camera_frame", "missing (the robot declares no camera)"))?,
        };
        let frame = |key: &str, robot: &Robot, name: &str| {
            robot.frame(name).ok_or_else(|| {
                t.error(key, format!("robot '{}' has no frame '{name}'", robot.name))
            })
        };
        let h = &ctl.robots[human];
        let mut occlusions = Vec::new();
        for o in settings::table_list(t, "occlusions", "simulation `tracker`")? {
            o.check_keys(&["start", "duration"])?;
            let start = o.required_f64_in("start", ranges::DURATION)?;
            let duration = o.required_f64_in("duration", ranges::DURATION)?;
            occlusions.push((start, start + duration));
        }
        let probability = t.f64_in("dropout_probability", 0.02, ranges::FRACTION)?;
        Ok(TrackerSettings {
            robot,
            camera_frame: frame("camera_frame", r, &camera_name)?,
            human,
            pelvis_frame: frame(
                "pelvis_frame",
                h,
                t.opt_str("pelvis_frame")?.unwrap_or("base_link"),
            )?,
            head_frame: frame(
                "head_frame",
                h,
                t.opt_str("head_frame")?.unwrap_or("HeadLink"),
            )?,
            rate: t.f64_in("rate", 15.0, TRACKER_RATE)?,
            latency: t.f64_in("latency", 0.1, ranges::DURATION)?,
            noise_position: t.f64_in("noise_position", 0.01, ranges::LENGTH)?,
            noise_angle: t.f64_in("noise_angle", 0.02, NOISE_ANGLE)?,
            dropout_probability: probability,
            min_range: t.f64_in("min_range", 0.3, ranges::LENGTH)?,
            // Unset: no far limit.
            max_range: t.f64_in("max_range", f64::INFINITY, ranges::LENGTH)?,
            field_of_view: t
                .f64_in("field_of_view_deg", 360.0, FIELD_OF_VIEW_DEG)?
                .to_radians(),
            occlusions,
        })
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

    /// The gaze windows of `[simulation.human.look_at]` scheduled so far, `(start, end)` (s).
    pub fn gaze_windows(&self) -> &[(f64, f64)] {
        self.behaviour.as_ref().map_or(&[], |b| b.gaze_windows())
    }

    /// What each `[simulation.human.hand_offer]` has done so far, in manifest order.
    pub fn hand_offers(&self) -> Vec<HandOfferStatus> {
        self.behaviour
            .as_ref()
            .map_or_else(Vec::new, |b| b.offer_statuses())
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

    /// Joint torques the robot's own drive (motors, or the human's muscles) applied in the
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

    /// Drives `joint` of the human by `profile` from now on (as in `torque_profile` mode).
    pub fn set_torque_profile(
        &mut self,
        joint: &str,
        profile: TorqueProfile,
    ) -> Result<(), String> {
        let hi = self.human.ok_or("no [simulation.human] is configured")?;
        let body = &mut self.bodies[hi];
        let b = body
            .model
            .joint_index(joint)
            .ok_or_else(|| format!("the human has no joint '{joint}'"))?;
        let v_index = body.model.joints[b].v_index;
        let profile = checked_profile(profile.times, profile.torques)?;
        let drive = body.human.as_mut().ok_or("the human has no drive")?;
        let j = drive
            .joints_mut()
            .iter_mut()
            .find(|j| j.v_index == v_index)
            .ok_or_else(|| format!("joint '{joint}' is not actuated"))?;
        j.profile = Some(profile);
        j.stiffness = 0.0;
        j.gravity_compensation = false;
        Ok(())
    }

    fn error(&self, message: impl Into<String>) -> InterfaceError {
        InterfaceError {
            interface: "sim".into(),
            message: message.into(),
        }
    }

    /// Executes and records the queued device commands.
    fn run_device_commands(&mut self, ctl: &mut Controller) -> Result<(), InterfaceError> {
        if !ctl.datastore.contains(DEVICE_COMMANDS) {
            return Ok(());
        }
        let commands: Vec<DeviceCommand> = ctl
            .datastore
            .take(DEVICE_COMMANDS)
            .map_err(|e| self.error(e.to_string()))?;
        for c in commands {
            let ri = ctl.robot_index(&c.robot).ok_or_else(|| {
                self.error(format!("device command for unknown robot '{}'", c.robot))
            })?;
            if let Some(names) = &self.declared_devices[ri] {
                if !names.contains(&c.device) {
                    return Err(self.error(format!(
                        "robot '{}' has no device '{}' (devices: {})",
                        c.robot,
                        c.device,
                        names.join(", ")
                    )));
                }
            }
            self.execute(ri, c.device, c.action);
        }
        Ok(())
    }

    /// Takes the commands of the robots' device mailboxes (`"<robot>.devices"`).
    fn poll_device_sets(&mut self, ctl: &mut Controller) {
        use tact_framework::devices::{Device, Display, DisplayRequest, Gripper, Led, Speaker};
        for ri in 0..self.bodies.len() {
            let robot = self.bodies[ri].name.clone();
            let Ok(set) = ctl
                .datastore
                .get_mut::<tact_framework::devices::DeviceSet>(&device_set_key(&robot))
            else {
                continue;
            };
            let mut actions = Vec::new();
            for s in set.all_mut::<Speaker>() {
                for text in s.take_utterances() {
                    actions.push((s.name().to_string(), DeviceAction::Say(text)));
                }
            }
            for d in set.all_mut::<Display>() {
                if let Some(DisplayRequest::Show(image)) = d.take_request() {
                    actions.push((d.name().to_string(), DeviceAction::Show(image)));
                    d.report(true);
                }
            }
            for g in set.all_mut::<Gripper>() {
                if let Some(c) = g.take_command() {
                    actions.push((g.name().to_string(), DeviceAction::Gripper(c.target)));
                }
            }
            for l in set.all_mut::<Led>() {
                if let Some(c) = l.take_command() {
                    actions.push((l.name().to_string(), DeviceAction::Led(c.color)));
                }
            }
            for (device, action) in actions {
                self.execute(ri, device, action);
            }
        }
    }

    /// Executes a device action of robot `ri` (grippers move) and records it.
    fn execute(&mut self, ri: usize, device: String, action: DeviceAction) {
        if let Some(b) = &mut self.behaviour {
            match &action {
                DeviceAction::Say(text) => b.on_say(ri, text, self.time),
                DeviceAction::Show(_) => b.on_display(ri, self.time),
                _ => {}
            }
        }
        if let DeviceAction::Gripper(opening) = action {
            if let Some(g) = self
                .grippers
                .iter()
                .find(|g| g.robot == ri && g.device == device)
            {
                let s = opening.clamp(0.0, 1.0);
                let target = g.lower + s * (g.upper - g.lower);
                self.bodies[ri].actuators[g.actuator].override_target = Some(target);
            }
        }
        self.events.push(DeviceEvent {
            time: self.time,
            robot: self.bodies[ri].name.clone(),
            device,
            action,
        });
    }

    /// Writes touch states and gripper openings into the robots' device mailboxes.
    fn report_device_sets(&self, ctl: &mut Controller) {
        use tact_framework::devices::{Gripper, TouchSensor as Touch};
        for (ri, body) in self.bodies.iter().enumerate() {
            let Ok(set) = ctl
                .datastore
                .get_mut::<tact_framework::devices::DeviceSet>(&device_set_key(&body.name))
            else {
                continue;
            };
            for s in self.sensors.iter().filter(|s| s.robot == ri) {
                if let Ok(t) = set.get_mut::<Touch>(&s.device) {
                    t.set_touched(s.pressed, self.time);
                }
            }
            for g in self.grippers.iter().filter(|g| g.robot == ri) {
                if let Ok(d) = set.get_mut::<Gripper>(&g.device) {
                    let q = body.q[body.actuators[g.actuator].q_index];
                    let span = g.upper - g.lower;
                    if span > 0.0 {
                        d.report((q - g.lower) / span);
                    }
                }
            }
        }
    }

    /// Folds this step's penalty contacts into the period's records.
    fn record_contacts(&mut self) {
        // Per pair of bodies (or body and obstacle), the sum over their shape pairs.
        self.step_contacts.clear();
        let mut on_human = 0.0;
        for r in &self.records {
            let is_human = |o: Owner| matches!(o, Owner::Robot { robot, .. } if Some(robot) == self.contact_human);
            let is_robot = |o: Owner| matches!(o, Owner::Robot { .. });
            if (is_human(r.a) && is_robot(r.b)) || (is_human(r.b) && is_robot(r.a)) {
                on_human += r.force;
            }
            let (a, b) = (body_owner(r.a), body_owner(r.b));
            match self
                .step_contacts
                .iter_mut()
                .find(|c| (c.0 == a && c.1 == b) || (c.0 == b && c.1 == a))
            {
                Some(c) => c.2 += r.force,
                None => self.step_contacts.push((a, b, r.force)),
            }
        }
        self.period_human_force = self.period_human_force.max(on_human);
        for &(a, b, f) in &self.step_contacts {
            match self
                .period_contacts
                .iter_mut()
                .find(|c| (c.0 == a && c.1 == b) || (c.0 == b && c.1 == a))
            {
                Some(c) => c.2 = c.2.max(f),
                None => self.period_contacts.push((a, b, f)),
            }
        }
    }

    /// The public name of a contact owner.
    fn party(&self, o: Owner) -> ContactParty {
        match o {
            Owner::Robot { robot, body, .. } => {
                let b = &self.bodies[robot];
                ContactParty::Robot {
                    robot: b.name.clone(),
                    body: b.model.body_names[body].clone(),
                }
            }
            Owner::Obstacle(i) => ContactParty::Obstacle(self.obstacle_names[i].clone()),
        }
    }

    /// One physics step of length `h`; `new_period` on the first step of a control period.
    fn physics_step(&mut self, h: f64, new_period: bool) -> Result<(), InterfaceError> {
        for b in &mut self.bodies {
            b.update_kinematics();
            b.tau_ext.fill(0.0);
        }
        if let Some(b) = &mut self.behaviour {
            // The contacts of the previous step: the person feels them 1 ms late.
            b.step(self.time, h, &mut self.bodies, new_period, &self.records);
        }
        if let Some(tr) = &mut self.tracker {
            if tr.due(self.time) {
                let s = &tr.settings;
                let (cam, hum) = (&self.bodies[s.robot], &self.bodies[s.human]);
                let camera = dynamics::frame_placement(&cam.model, &cam.data, s.camera_frame);
                let pelvis = dynamics::frame_placement(&hum.model, &hum.data, s.pelvis_frame);
                let head = dynamics::frame_placement(&hum.model, &hum.data, s.head_frame);
                tr.capture(self.time, &camera, &pelvis, &head, &mut self.rng);
            }
        }
        self.applied.clear();
        apply_touches(
            &self.touches,
            self.time,
            &mut self.bodies,
            &mut self.applied,
        );
        self.records.clear();
        self.contacts.apply(
            &mut self.bodies,
            &self.law,
            &mut self.applied,
            &mut self.records,
        );
        for b in &mut self.bodies {
            b.bumpers = (false, false);
        }
        for f in &self.applied {
            for s in &mut self.sensors {
                if s.robot != f.robot || s.body != f.body {
                    continue;
                }
                let body = &self.bodies[s.robot];
                if let Some(sector) = &s.bumper {
                    let p = body.data.o_mi[s.body].inverse_transform_point(&f.point);
                    if !sector.covers(&p) {
                        continue;
                    }
                    if f.magnitude > self.touch_threshold {
                        let b = &mut self.bodies[s.robot];
                        if sector.front != Some(false) {
                            b.bumpers.0 = true;
                        }
                        if sector.front != Some(true) {
                            b.bumpers.1 = true;
                        }
                    }
                }
                s.peak_force = s.peak_force.max(f.magnitude);
            }
        }
        self.record_contacts();
        let t = self.time;
        for b in &mut self.bodies {
            if b.step(h, t).is_err() {
                return Err(InterfaceError {
                    interface: "sim".into(),
                    message: format!(
                        "robot '{}': the simulation diverged at t = {t:.4} s (singular mass \
                         matrix or non-finite state)",
                        b.name
                    ),
                });
            }
        }
        self.time += h;
        Ok(())
    }
}

/// The dotted path, within the `[simulation]` table, of the key a configuration error of
/// [`Simulation::from_config`] names (`human.look_at.frame` for a bad `frame` in
/// `[simulation.human.look_at]`), for locating it in the manifest: nested tables are read
/// as their own configs, whose owner strings list the tables in backquotes.
pub fn manifest_key(e: &ConfigError) -> String {
    let mut parts: Vec<&str> = e.owner.split('`').skip(1).step_by(2).collect();
    if !e.key.is_empty() {
        parts.push(&e.key);
    }
    parts.join(".")
}

/// The owner with the shape's frame dropped: contacts are reported per body.
fn body_owner(o: Owner) -> Owner {
    match o {
        Owner::Robot { robot, body, .. } => Owner::Robot {
            robot,
            body,
            frame: 0,
        },
        other => other,
    }
}

/// A torque profile with its times checked: same length as the torques, non-empty,
/// strictly increasing, finite.
fn checked_profile(times: Vec<f64>, torques: Vec<f64>) -> Result<TorqueProfile, String> {
    if times.is_empty() || times.len() != torques.len() {
        return Err(format!(
            "needs as many times as torques, at least one (found {} and {})",
            times.len(),
            torques.len()
        ));
    }
    if times.windows(2).any(|w| w[1] <= w[0] || w[1].is_nan())
        || times.iter().chain(&torques).any(|x| !x.is_finite())
    {
        return Err("times must be finite and strictly increasing, torques finite".into());
    }
    Ok(TorqueProfile { times, torques })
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
        for (i, (robot, body)) in ctl.robots.iter_mut().zip(&self.bodies).enumerate() {
            robot.q_measured.copy_from(&body.q);
            robot.v_measured.copy_from(&body.v);
            if body.drive == Drive::Actuators {
                let mut currents = vec![0.0; robot.reference_joints.len()];
                for a in &body.actuators {
                    if let Some(s) = a.ref_slot {
                        currents[s] = a.actuator.current();
                    }
                }
                ctl.datastore.insert(self.current_keys[i].clone(), currents);
            }
        }
        for s in &mut self.sensors {
            let pressed = s.peak_force > self.touch_threshold;
            s.peak_force = 0.0;
            if pressed != s.pressed {
                s.pressed = pressed;
                self.events.push(DeviceEvent {
                    time: self.time,
                    robot: self.bodies[s.robot].name.clone(),
                    device: s.device.clone(),
                    action: DeviceAction::Touch(pressed),
                });
            }
            ctl.datastore.insert(s.key.clone(), pressed);
        }
        self.report_device_sets(ctl);
        ctl.datastore
            .insert(HUMAN_CONTACT_FORCE, self.period_human_force);
        let contacts: Vec<SimContact> = self
            .period_contacts
            .iter()
            .map(|&(a, b, force)| SimContact {
                first: self.party(a),
                second: self.party(b),
                force,
            })
            .collect();
        ctl.datastore.insert(SIM_CONTACTS, contacts);
        if let Some(tr) = &mut self.tracker {
            for sample in tr.publish(self.time) {
                let published_at = self.time;
                match sample.detection {
                    Ok((pelvis, head)) => {
                        let tracked = |pose| TrackedFrame {
                            pose,
                            captured_at: sample.captured_at,
                            published_at,
                        };
                        ctl.datastore.insert(TRACKER_PELVIS, tracked(pelvis));
                        ctl.datastore.insert(TRACKER_HEAD, tracked(head));
                        ctl.datastore.insert(TRACKER_VISIBLE, true);
                    }
                    Err(_) => {
                        ctl.datastore.insert(TRACKER_VISIBLE, false);
                    }
                }
            }
        }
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
                Drive::Passive | Drive::Human => {}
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
