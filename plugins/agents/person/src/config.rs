//! The `seated_person` agent's table, typed (its keys: `tact plugins list --schema
//! seated_person`).

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};
use tact_framework::config::one_or_many::OneOrMany;
use tact_framework::config::typed::{bounds, Num};
use tact_framework::config::Range;

tact_framework::bound!(
    /// The person's joint stiffness (N·m/rad): a person's joint stiffness is at most a
    /// few hundred N·m/rad (the ankle's), 1e4 refuses mistakes.
    pub HumanStiffness = Range::closed(0.0, 1e4, "N·m/rad")
);
tact_framework::bound!(
    /// The person's joint damping (N·m·s/rad), a tenth of the stiffness bound.
    pub HumanDamping = Range::closed(0.0, 1e3, "N·m·s/rad")
);
tact_framework::bound!(
    /// The force with which the simulated hand presses on the robot (N): ≥ 0; a value
    /// above what the arm's springs can push (tens of N) turns the regulation off, so the
    /// bound, 1e9 N, only refuses infinities and numbers the contact forces would vanish
    /// against.
    pub PressForce = Range::closed(0.0, 1e9, "N")
);
tact_framework::bound!(
    /// A sway amplitude (rad) or phase (rad): a whole turn at most either way.
    pub SwayAngle = Range::closed(-std::f64::consts::TAU, std::f64::consts::TAU, "rad")
);

/// Three finite numbers.
pub type Triple = [Num<bounds::Finite>; 3];

/// How the person's joints are driven.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Deserialize, Serialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum Mode {
    /// Every actuated joint a spring–damper about the initial posture.
    #[default]
    Hold,
    /// Scripted torque profiles on the joints of `profile`, the others held.
    TorqueProfile,
}

/// The `seated_person` agent (`[[simulation.agents]] type = "seated_person"` or
/// `[simulation.human]`).
#[derive(Debug, Clone, Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct SeatedPersonConfig {
    /// The robot (the human model) the person drives.
    pub robot: String,
    /// How the joints are driven.
    #[serde(default)]
    pub mode: Mode,
    /// Joint spring of the posture hold.
    #[serde(default = "stiffness")]
    pub stiffness: Num<HumanStiffness>,
    /// Joint damping of the posture hold.
    #[serde(default = "damping")]
    pub damping: Num<HumanDamping>,
    /// Add each held joint's `c(q, v)`.
    #[serde(default = "yes")]
    pub gravity_compensation: bool,
    /// Damping of profile-driven joints.
    #[serde(default = "profile_damping")]
    pub profile_damping: Num<HumanDamping>,
    /// Torque profiles (need `mode = "torque_profile"`).
    #[serde(default)]
    pub profile: Vec<ProfileConfig>,
    /// The gaze frame (+x = gaze direction) and the tracker's head.
    #[serde(default = "head_frame")]
    pub head_frame: String,
    /// The tracker's pelvis.
    #[serde(default = "pelvis_frame")]
    pub pelvis_frame: String,
    /// Looking at a robot frame.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub look_at: Option<LookAtConfig>,
    /// Offering a hand when a robot says something (one table or an array).
    #[serde(default)]
    pub hand_offer: OneOrMany<HandOfferConfig>,
    /// Slight periodic motions of single joints.
    #[serde(default)]
    pub sway: Vec<SwayConfig>,
}

fn stiffness() -> Num<HumanStiffness> {
    Num::constant(100.0)
}
fn damping() -> Num<HumanDamping> {
    Num::constant(10.0)
}
fn profile_damping() -> Num<HumanDamping> {
    Num::constant(0.5)
}
fn yes() -> bool {
    true
}
fn head_frame() -> String {
    "HeadLink".into()
}
fn pelvis_frame() -> String {
    "base_link".into()
}

/// `[[profile]]`: a joint's torque as a piecewise-linear function of time.
#[derive(Debug, Clone, Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ProfileConfig {
    /// The actuated joint.
    pub joint: String,
    /// Times of the profile's points (s, increasing).
    pub times: Vec<Num<bounds::Finite>>,
    /// Torques at those times (N·m).
    pub torques: Vec<Num<bounds::Finite>>,
}

/// What starts the gaze window.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Deserialize, Serialize, JsonSchema)]
#[serde(rename_all = "lowercase")]
pub enum After {
    /// The robot's first display command.
    #[default]
    Display,
    /// The start of the simulation.
    Start,
}

/// `[look_at]`: the person turns the head to a robot frame.
#[derive(Debug, Clone, Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct LookAtConfig {
    /// The robot looked at.
    pub robot: String,
    /// Its frame looked at.
    pub frame: String,
    /// Delay after the trigger.
    #[serde(default = "look_delay")]
    pub delay: Num<bounds::Duration>,
    /// How long the gaze lasts (> 0).
    #[serde(default = "look_duration")]
    pub duration: Num<bounds::Period>,
    /// What starts the gaze.
    #[serde(default)]
    pub after: After,
    /// Whether a later display starts the gaze again.
    #[serde(default)]
    pub retrigger: bool,
    /// Time constant of the head's motion (> 0).
    #[serde(default = "time_constant")]
    pub time_constant: Num<bounds::Period>,
    /// The joints that turn the head (each must move the head frame).
    #[serde(default = "head_joints")]
    pub joints: Vec<String>,
}

fn look_delay() -> Num<bounds::Duration> {
    Num::constant(3.0)
}
fn look_duration() -> Num<bounds::Period> {
    Num::constant(3.0)
}
fn time_constant() -> Num<bounds::Period> {
    Num::constant(0.3)
}
fn head_joints() -> Vec<String> {
    ["Head_0", "Head_1", "Head_2"].map(String::from).to_vec()
}

/// Which hand offers.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Deserialize, Serialize, JsonSchema)]
#[serde(rename_all = "lowercase")]
pub enum Hand {
    /// `l_gripper`.
    Left,
    /// `r_gripper`.
    #[default]
    Right,
}

/// `[[hand_offer]]`: the person puts a hand on a robot frame when the robot says a phrase.
#[derive(Debug, Clone, Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct HandOfferConfig {
    /// The phrase (case-insensitive, not empty) that triggers the offer.
    pub when_said: String,
    /// The robot whose speech triggers it and whose frame the hand goes to.
    pub robot: String,
    /// The frame the hand goes to.
    pub frame: String,
    /// The hand (its frame unless `hand_frame` names one).
    #[serde(default)]
    pub hand: Hand,
    /// The hand's frame (default: `r_gripper` or `l_gripper`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub hand_frame: Option<String>,
    /// Target offset from the frame, in its axes (m).
    #[serde(default = "zero3")]
    pub offset: Triple,
    /// Delay after the phrase.
    #[serde(default = "offer_delay")]
    pub delay: Num<bounds::Duration>,
    /// Duration of the reach (> 0).
    #[serde(default = "offer_duration")]
    pub duration: Num<bounds::Period>,
    /// How long the hand stays (default: until the robot lets go).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub hold: Option<Num<bounds::Duration>>,
    /// The arm joints' stiffness while offering (default: the posture hold's).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stiffness: Option<Num<HumanStiffness>>,
    /// The force the hand presses with.
    #[serde(default = "press_force")]
    pub press_force: Num<PressForce>,
    /// Distance short of the target where the fast reach ends.
    #[serde(default = "standoff")]
    pub standoff: Num<bounds::Length>,
    /// World direction from the target to the end of the fast reach (not zero).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub approach: Option<Triple>,
    /// A point the hand passes through, in the person's base frame (m).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub via: Option<Triple>,
    /// Speed of the last, slow part of the reach.
    #[serde(default = "approach_speed")]
    pub approach_speed: Num<bounds::Speed>,
}

fn zero3() -> Triple {
    [Num::constant(0.0); 3]
}
fn offer_delay() -> Num<bounds::Duration> {
    Num::constant(1.0)
}
fn offer_duration() -> Num<bounds::Period> {
    Num::constant(2.0)
}
fn press_force() -> Num<PressForce> {
    Num::constant(3.0)
}
fn standoff() -> Num<bounds::Length> {
    Num::constant(0.1)
}
fn approach_speed() -> Num<bounds::Speed> {
    Num::constant(0.05)
}

/// `[[sway]]`: `amplitude · sin(2π (t − t₀) / period + phase)` added to a joint's target.
#[derive(Debug, Clone, Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct SwayConfig {
    /// The actuated joint.
    pub joint: String,
    /// Amplitude.
    pub amplitude: Num<SwayAngle>,
    /// Period (> 0).
    #[serde(default = "sway_period")]
    pub period: Num<bounds::Period>,
    /// Phase.
    #[serde(default = "sway_phase")]
    pub phase: Num<SwayAngle>,
}

fn sway_period() -> Num<bounds::Period> {
    Num::constant(7.0)
}
fn sway_phase() -> Num<SwayAngle> {
    Num::constant(0.0)
}

/// The numbers of a triple.
pub(crate) fn triple(v: &Triple) -> [f64; 3] {
    [*v[0], *v[1], *v[2]]
}
