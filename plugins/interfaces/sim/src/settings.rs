//! The `[simulation]` table, typed: one struct per table of it (robots, touches,
//! obstacles, agents, the tracker), read in one step by
//! [`tact_framework::config::typed::from_table`] so that every key is checked, with its
//! path, before anything is built.

use std::collections::BTreeMap;

use schemars::{json_schema, JsonSchema, Schema, SchemaGenerator};
use serde::{Deserialize, Deserializer, Serialize, Serializer};
use tact_framework::config::typed::{bounds, Num};
use tact_framework::config::Range;
use tact_framework::robot::{BaseLimits, ShapeGeometry};
use tact_framework::spatial::Transform;

use super::actuator::{EffectSwitches, ServoFeedback};

tact_framework::bound!(
    /// The physics step (s): ≥ 1e-6 s keeps a simulated second under a million substeps;
    /// ≤ 0.1 s, since a longer step resolves no contact of the default 3000 N/m spring
    /// (its period with a 1 kg link is 2π √(1/3000) ≈ 0.11 s).
    pub PhysicsDt = Range::closed(1e-6, 0.1, "s")
);
tact_framework::bound!(
    /// Contact spring stiffness (N/m): 1e8 N/m is stiffer than a steel contact of the
    /// robots' sizes, so any larger value is a unit mistake.
    pub ContactStiffness = Range::closed(0.0, 1e8, "N/m")
);
tact_framework::bound!(
    /// Contact damping (N·s/m): the critical damping 2√(k m) of the stiffest spring above
    /// on a 100 kg body is 2e5; 1e6 leaves margin.
    pub ContactDamping = Range::closed(0.0, 1e6, "N·s/m")
);
tact_framework::bound!(
    /// Coulomb friction coefficient: everyday materials stay below 1.5 (rubber on
    /// concrete ≈ 1); 10 only refuses mistakes.
    pub Friction = Range::closed(0.0, 10.0, "")
);
tact_framework::bound!(
    /// Force at which a touch sensor counts as pressed (N): > 0, or every sensor is always
    /// pressed; ≤ 1e4 N (a tonne-force, far above any sensor's range).
    pub ForceThreshold = Range::above(0.0, 1e4, "N")
);
tact_framework::bound!(
    /// A scripted touch's force components (N): the same tonne-force bound.
    pub TouchForce = Range::closed(-1e4, 1e4, "N")
);
tact_framework::bound!(
    /// Servo proportional gain (V/rad): the output saturates at the supply voltage, so
    /// above 1e6 V/rad it saturates at a microradian error and is a bang-bang servo.
    pub ServoKp = Range::closed(0.0, 1e6, "V/rad")
);
tact_framework::bound!(
    /// Servo derivative gain (V·s/rad), bounded like `kp`.
    pub ServoKd = Range::closed(0.0, 1e6, "V·s/rad")
);
tact_framework::bound!(
    /// Backlash gap (rad): Pepper's and NAO's gearboxes have gaps of hundredths of a
    /// radian; 0.5 rad (29°) is a gap no gearbox has.
    pub Backlash = Range::closed(0.0, 0.5, "rad")
);
tact_framework::bound!(
    /// Tracker rate (Hz): ≥ 1e-3 (one capture every 17 min), ≤ 1e4 (faster than any
    /// control loop, so every step would capture anyway).
    pub TrackerRate = Range::closed(1e-3, 1e4, "Hz")
);
tact_framework::bound!(
    /// Tracker angle noise (rad, standard deviation): at most π, a uniformly random heading.
    pub NoiseAngle = Range::closed(0.0, std::f64::consts::PI, "rad")
);
tact_framework::bound!(
    /// Tracker field of view (degrees): a full turn at most.
    pub FieldOfViewDeg = Range::closed(0.0, 360.0, "deg")
);

/// Three finite numbers (a position, an orientation), zero by default.
pub type Triple = [Num<bounds::Finite>; 3];

fn zero3() -> Triple {
    [Num::constant(0.0); 3]
}

/// The numbers of a triple.
pub(crate) fn triple(v: &Triple) -> [f64; 3] {
    [*v[0], *v[1], *v[2]]
}

/// The `[simulation]` table (every key optional).
#[derive(Debug, Clone, Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct SimulationConfig {
    /// Internal step; each control period runs `round(dt / physics_dt)` equal steps.
    #[serde(default = "physics_dt")]
    pub physics_dt: Num<PhysicsDt>,
    /// Actuator effects of every robot (each on by default).
    #[serde(default)]
    pub effects: EffectsConfig,
    /// Penalty contact stiffness.
    #[serde(default = "contact_stiffness")]
    pub contact_stiffness: Num<ContactStiffness>,
    /// Penalty normal damping and tangential viscous slope.
    #[serde(default = "contact_damping")]
    pub contact_damping: Num<ContactDamping>,
    /// Coulomb coefficient of penalty contacts.
    #[serde(default = "contact_friction")]
    pub contact_friction: Num<Friction>,
    /// Force above which a touch sensor reads pressed.
    #[serde(default = "touch_threshold")]
    pub touch_threshold: Num<ForceThreshold>,
    /// Per-robot plant settings, by robot name.
    #[serde(default)]
    pub robots: BTreeMap<String, RobotSimConfig>,
    /// Scripted forces on robot frames.
    #[serde(default)]
    pub touches: Vec<TouchConfig>,
    /// Static obstacles robots collide with.
    #[serde(default)]
    pub obstacles: Vec<ObstacleConfig>,
    /// Shorthand for one `[[simulation.agents]]` entry of type `seated_person` (its keys:
    /// `tact plugins list --schema seated_person`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub human: Option<AgentTable>,
    /// Simulation agents: `type` (a registered agent type), then that type's own keys
    /// (`tact plugins list --schema TYPE`).
    #[serde(default)]
    pub agents: Vec<AgentTable>,
    /// The body tracker (none without this table).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tracker: Option<TrackerConfig>,
}

fn physics_dt() -> Num<PhysicsDt> {
    Num::constant(0.001)
}
fn contact_stiffness() -> Num<ContactStiffness> {
    Num::constant(3000.0)
}
fn contact_damping() -> Num<ContactDamping> {
    Num::constant(30.0)
}
fn contact_friction() -> Num<Friction> {
    Num::constant(0.5)
}
fn touch_threshold() -> Num<ForceThreshold> {
    Num::constant(0.5)
}

/// `effects = { motor, backlash, friction }`: each unset one keeps the enclosing value.
#[derive(Debug, Clone, Copy, Default, Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct EffectsConfig {
    /// Inductance, resistance and back-EMF (off: ideal torque source).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub motor: Option<bool>,
    /// Motor–link backlash (off: rigid gearing).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub backlash: Option<bool>,
    /// Viscous, Coulomb and breakaway friction.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub friction: Option<bool>,
}

impl EffectsConfig {
    /// `base` with the effects this table sets.
    pub fn over(&self, base: EffectSwitches) -> EffectSwitches {
        EffectSwitches {
            motor_dynamics: self.motor.unwrap_or(base.motor_dynamics),
            backlash: self.backlash.unwrap_or(base.backlash),
            friction: self.friction.unwrap_or(base.friction),
        }
    }
}

/// How a robot's joints are driven in the simulation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize, JsonSchema)]
#[serde(rename_all = "lowercase")]
pub enum DriveName {
    /// Servo + motor + gear plants track the joint targets.
    Actuators,
    /// No joint torque.
    Passive,
    /// The plant follows the commanded configuration exactly.
    Kinematic,
    /// An agent drives the robot (only for a robot an agent drives).
    Agent,
}

/// Which motor table sizes a robot's actuators.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Deserialize, Serialize, JsonSchema)]
#[serde(rename_all = "lowercase")]
pub enum MotorTable {
    /// The robot module's table when it covers every actuated joint, else `default`.
    #[default]
    Auto,
    /// The robot module's table (an error for a joint it lacks).
    Module,
    /// Sized from each joint's effort limit.
    Default,
}

/// The encoder a servo closes its loop on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize, JsonSchema)]
#[serde(rename_all = "lowercase")]
pub enum FeedbackName {
    /// Motor-side encoder.
    Motor,
    /// Joint-side position sensor.
    Link,
}

impl FeedbackName {
    /// The actuator's feedback.
    pub fn servo(self) -> ServoFeedback {
        match self {
            FeedbackName::Motor => ServoFeedback::Motor,
            FeedbackName::Link => ServoFeedback::Link,
        }
    }
}

/// `[simulation.robots.<name>]`: one robot's plant.
#[derive(Debug, Clone, Default, Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RobotSimConfig {
    /// How the joints are driven (default `actuators`, `agent` for a robot an agent drives).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub drive: Option<DriveName>,
    /// The motor table of the actuators.
    #[serde(default)]
    pub motors: MotorTable,
    /// The servos' feedback (default: each motor's, the motor encoder).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub feedback: Option<FeedbackName>,
    /// Actuator effects of this robot, over `[simulation] effects`.
    #[serde(default)]
    pub effects: EffectsConfig,
    /// Limits and bumpers of a planar base.
    #[serde(default)]
    pub base: BaseConfig,
    /// Servo settings by joint name.
    #[serde(default)]
    pub joints: BTreeMap<String, JointServoConfig>,
}

/// `base = { … }`: a planar base's limits (default: the robot module's, else the generic
/// ones: 0.25 m/s, 1 rad/s, 0.5 m/s², 2 rad/s²) and bumpers.
#[derive(Debug, Clone, Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct BaseConfig {
    /// Largest linear speed (m/s).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_speed: Option<Num<bounds::Speed>>,
    /// Largest yaw rate (rad/s).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_angular_speed: Option<Num<bounds::Speed>>,
    /// Largest linear acceleration (m/s²).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_acceleration: Option<Num<bounds::Acceleration>>,
    /// Largest yaw acceleration (rad/s²).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_angular_acceleration: Option<Num<bounds::Acceleration>>,
    /// Whether a pressed bumper stops a base command that drives into it.
    #[serde(default = "yes")]
    pub bumper_stop: bool,
    /// The deceleration of that stop (m/s²).
    #[serde(default = "bumper_deceleration")]
    pub bumper_deceleration: Num<bounds::Acceleration>,
}

impl Default for BaseConfig {
    fn default() -> Self {
        Self {
            max_speed: None,
            max_angular_speed: None,
            max_acceleration: None,
            max_angular_acceleration: None,
            bumper_stop: true,
            bumper_deceleration: bumper_deceleration(),
        }
    }
}

fn yes() -> bool {
    true
}
fn bumper_deceleration() -> Num<bounds::Acceleration> {
    Num::constant(super::body::DEFAULT_BUMPER_BRAKE)
}

impl BaseConfig {
    /// The limits this table sets over `d` (the module's, else the generic ones).
    pub fn limits(&self, d: BaseLimits) -> BaseLimits {
        BaseLimits {
            max_speed: self.max_speed.map_or(d.max_speed, Num::get),
            max_angular_speed: self.max_angular_speed.map_or(d.max_angular_speed, Num::get),
            max_acceleration: self.max_acceleration.map_or(d.max_acceleration, Num::get),
            max_angular_acceleration: self
                .max_angular_acceleration
                .map_or(d.max_angular_acceleration, Num::get),
        }
    }

    /// The deceleration with which a pressed bumper stops the base, `None` when bumpers
    /// do not stop it.
    pub fn bumper_brake(&self) -> Option<f64> {
        self.bumper_stop.then_some(*self.bumper_deceleration)
    }
}

/// `[simulation.robots.<name>.joints.<joint>]`: one servo's gains over the motor table's.
#[derive(Debug, Clone, Default, Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct JointServoConfig {
    /// Proportional gain.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub kp: Option<Num<ServoKp>>,
    /// Derivative gain.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub kd: Option<Num<ServoKd>>,
    /// Backlash gap.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub backlash: Option<Num<Backlash>>,
}

/// `[[simulation.touches]]`: a scripted force on a robot frame.
#[derive(Debug, Clone, Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct TouchConfig {
    /// The robot pushed.
    pub robot: String,
    /// The frame the force is applied at.
    pub frame: String,
    /// Point of application in the frame (m).
    #[serde(default = "zero3")]
    pub point: Triple,
    /// The force, world axes.
    pub force: [Num<TouchForce>; 3],
    /// When the touch starts.
    #[serde(default = "zero_duration")]
    pub start: Num<bounds::Duration>,
    /// How long it lasts (default: for ever).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub duration: Option<Num<bounds::Duration>>,
    /// Linear ramp of the force in and out.
    #[serde(default = "zero_duration")]
    pub ramp: Num<bounds::Duration>,
}

fn zero_duration() -> Num<bounds::Duration> {
    Num::constant(0.0)
}

/// The kinds of obstacle shape.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize, JsonSchema)]
#[serde(rename_all = "lowercase")]
pub enum ObstacleShape {
    /// `half_extents`.
    Box,
    /// `radius`.
    Sphere,
    /// `radius`, `half_length` along z.
    Capsule,
    /// `radius`, `half_length` along z.
    Cylinder,
}

/// `[[simulation.obstacles]]`: a static obstacle.
#[derive(Debug, Clone, Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ObstacleConfig {
    /// Its name in contact records (default `obstacle<i>`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    /// The kind of shape.
    pub shape: ObstacleShape,
    /// A box's half extents (each > 0: a flat obstacle has no volume to collide with).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub half_extents: Option<[Num<bounds::DistanceThreshold>; 3]>,
    /// Radius of a sphere, capsule or cylinder.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub radius: Option<Num<bounds::DistanceThreshold>>,
    /// Half length of a capsule or cylinder along z.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub half_length: Option<Num<bounds::DistanceThreshold>>,
    /// Position in the world (m).
    #[serde(default = "zero3")]
    pub position: Triple,
    /// Orientation in the world, roll-pitch-yaw (rad).
    #[serde(default = "zero3")]
    pub rpy: Triple,
}

impl ObstacleConfig {
    /// The world pose.
    pub fn pose(&self) -> Transform {
        Transform::from_xyz_rpy(triple(&self.position), triple(&self.rpy))
    }

    /// The geometry, or the key that is missing for this shape.
    pub fn geometry(&self) -> Result<ShapeGeometry, &'static str> {
        let radius = || self.radius.map(Num::get).ok_or("radius");
        let half_length = || self.half_length.map(Num::get).ok_or("half_length");
        Ok(match self.shape {
            ObstacleShape::Box => {
                let h = self.half_extents.as_ref().ok_or("half_extents")?;
                ShapeGeometry::Box {
                    half_extents: [*h[0], *h[1], *h[2]],
                }
            }
            ObstacleShape::Sphere => ShapeGeometry::Sphere { radius: radius()? },
            ObstacleShape::Capsule => ShapeGeometry::Capsule {
                radius: radius()?,
                half_length: half_length()?,
            },
            ObstacleShape::Cylinder => ShapeGeometry::Cylinder {
                radius: radius()?,
                half_length: half_length()?,
            },
        })
    }
}

/// `[simulation.tracker]`: the body tracker.
#[derive(Debug, Clone, Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct TrackerConfig {
    /// The robot carrying the camera (default: the first robot no agent drives).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub robot: Option<String>,
    /// The camera frame (default: the robot's first camera device).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub camera_frame: Option<String>,
    /// The tracked robot (default: the first agent's robot).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub human: Option<String>,
    /// The tracked pelvis frame (default: the one the agent driving `human` names).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pelvis_frame: Option<String>,
    /// The tracked head frame (default: the one the agent driving `human` names).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub head_frame: Option<String>,
    /// Capture rate.
    #[serde(default = "tracker_rate")]
    pub rate: Num<TrackerRate>,
    /// Delay between a capture and its publication.
    #[serde(default = "latency")]
    pub latency: Num<bounds::Duration>,
    /// Position noise (standard deviation).
    #[serde(default = "noise_position")]
    pub noise_position: Num<bounds::Length>,
    /// Angle noise (standard deviation).
    #[serde(default = "noise_angle")]
    pub noise_angle: Num<NoiseAngle>,
    /// Probability that a capture is lost.
    #[serde(default = "dropout_probability")]
    pub dropout_probability: Num<bounds::Fraction>,
    /// Nearest tracked distance.
    #[serde(default = "min_range")]
    pub min_range: Num<bounds::Length>,
    /// Farthest tracked distance (default: no limit).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_range: Option<Num<bounds::Length>>,
    /// Field of view (360: no limit).
    #[serde(default = "field_of_view_deg")]
    pub field_of_view_deg: Num<FieldOfViewDeg>,
    /// Windows in which every capture is lost as `Occluded`.
    #[serde(default)]
    pub occlusions: Vec<OcclusionConfig>,
}

fn tracker_rate() -> Num<TrackerRate> {
    Num::constant(15.0)
}
fn latency() -> Num<bounds::Duration> {
    Num::constant(0.1)
}
fn noise_position() -> Num<bounds::Length> {
    Num::constant(0.01)
}
fn noise_angle() -> Num<NoiseAngle> {
    Num::constant(0.02)
}
fn dropout_probability() -> Num<bounds::Fraction> {
    Num::constant(0.02)
}
fn min_range() -> Num<bounds::Length> {
    Num::constant(0.3)
}
fn field_of_view_deg() -> Num<FieldOfViewDeg> {
    Num::constant(360.0)
}

/// `[[simulation.tracker.occlusions]]`: captures in `[start, start + duration)` are lost.
#[derive(Debug, Clone, Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct OcclusionConfig {
    /// Start of the window.
    pub start: Num<bounds::Duration>,
    /// Length of the window.
    pub duration: Num<bounds::Duration>,
}

/// An agent's table, read by the agent type it names (whose schema lists its keys).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct AgentTable(pub toml::Table);

impl<'de> Deserialize<'de> for AgentTable {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        toml::Table::deserialize(d).map(AgentTable)
    }
}

impl Serialize for AgentTable {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        self.0.serialize(s)
    }
}

impl JsonSchema for AgentTable {
    fn schema_name() -> std::borrow::Cow<'static, str> {
        "AgentTable".into()
    }

    fn inline_schema() -> bool {
        true
    }

    fn json_schema(_: &mut SchemaGenerator) -> Schema {
        json_schema!({ "type": "object" })
    }
}
