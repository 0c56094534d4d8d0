//! Feature vectors of a joint, read from the desired motion (SPEC §4, eq. 1.13).
//!
//! The expected tracking error of a joint in free motion is learned from the desired
//! motion of the joint and of its neighbours in the kinematic chain: the desired velocity
//! q̇_d, the desired acceleration q̈_d and the desired torque τ_d (inverse dynamics of the
//! desired motion). A [`FeatureSpec`] lists which of these a model reads, in order; it is
//! saved next to the model (the training and the observer must agree on the order), and
//! [`JointFeatures`] resolves it against one joint of a robot to fill the vector each step
//! without allocating.
//!
//! A feature is written `<joint>.<quantity>`:
//! - `<joint>` is `self` (the observed joint), `parent` (the nearest actuated ancestor),
//!   `child` (the first actuated child, in tree order) or a joint name such as
//!   `LShoulderPitch`. The relative forms let one model serve several joints (SPEC §4:
//!   "left-side models serve right-side joints; one model per motor type").
//! - `<quantity>` is `qdot_d` (rad/s), `qddot_d` (rad/s²) or `tau_d` (N·m), or one of the
//!   memory quantities below.
//!
//! # Memory quantities
//!
//! The simulated and the real plant have memory (backlash side, static friction at rest):
//! at rest the error depends on the direction of the last motion, which no instantaneous
//! quantity shows. Two features carry it, both recursions over the samples of q̇_d the
//! observer sees, one per control cycle, starting from 0 ([`Quantity::advance`], shared by
//! the observer and the training tool so that both compute the same bits):
//! - `qdot_d_ema` (rad/s): q̇_d smoothed exponentially, s ← s + β (q̇_d − s) with
//!   β = [`EMA_RATE`] per sample (time constant ≈ 0.23 s at 12 ms);
//! - `qdot_d_dir` (−1, 0, +1): the sign of the last sample with |q̇_d| >
//!   [`DIRECTION_THRESHOLD`], held while the joint rests (0 before any motion).
//!
//!
//! Two more follow the load the link actually feels, which lags the desired one: the servo
//! tracks q_d late, so the accelerations of the joint and of the chain around it (and with
//! them the inertial torques) reach the link low-pass filtered.
//! - `qddot_d_ema` (rad/s²) and `tau_d_ema` (N·m): q̈_d and τ_d smoothed exponentially with
//!   β = [`LOAD_EMA_RATE`] per sample (time constant ≈ 0.14 s at 12 ms). Measured on the
//!   simulated Pepper: a resting joint's error follows a change of its load ≈ 0.2–0.3 s
//!   late (the servo is strongly damped by the motor's back-EMF); of β = 0.3 and 0.08 the
//!   slower one gives the better unseen-motion fit (55.4 % against 61.8 %, boosted).
//!
//! All are odd in their source, like the instantaneous quantities, so mirroring (see
//! [`crate::model_set`]) flips them with the same sign.
//!
//! # Measured gravity
//!
//! `tau_g_meas` (N·m) is the gravity torque at the **measured** configuration
//! ([`Robot::q_measured`]), one gravity pass of the whole robot per cycle, taken in by
//! [`JointFeatures::take_measured_gravity`]. τ_d is the load the joint would carry if every
//! joint tracked its command; the joints around it lag theirs by degrees, and the gravity
//! load the servo actually holds follows where the links are. It is the one feature not
//! read from the desired motion: a contact that moves the joint itself also moves its
//! `tau_g_meas`, by little (≈ 0.25 N·m for a gravity-loaded Pepper roll joint lifted by 5°),
//! so a small part of the residual is given back. Odd under mirroring like a torque.
//!
//! A relative neighbour that does not exist (the parent of a chain's first joint, the child
//! of a chain's last joint) reads as 0: a constant feature that a tree never splits on, and
//! the value the training pipeline must use for the same joints.
//!
//! # Friction state
//!
//! `friction_play` (N·m) estimates the static-friction torque a joint holds, the memory
//! that makes a resting joint's error depend on its path (stick–slip: the joint stays where
//! it stopped until the servo's pull and the load differ by more than the breakaway
//! torque). It is a play operator (rate-independent hysteresis) over the two things that
//! load the friction: the servo's drive `K q̇_d Δt` and the change of the measured gravity
//! load `Δτ_g`,
//! `u ← clamp(u + K q̇_d Δt − Δτ_g, −F, F)`, with `K` = [`PLAY_STIFFNESS_PER_EFFORT`] and
//! `F` = [`PLAY_BREAKAWAY_PER_EFFORT`] times the joint's effort limit, and `Δt` =
//! [`PLAY_PERIOD`]. While the joint moves `u` sits at ±F (sliding friction against the
//! motion); once it rests, load changes move `u` inside the band without moving the joint.
//! It reads the measured gravity like `tau_g_meas` ([`JointFeatures::take_measured_gravity`]
//! stores the load, [`JointFeatures::advance`] steps the operator; [`friction_play_column`]
//! is the same recursion over a log). Odd in its sources.
//!
//! `friction_play_d` (N·m) is the same operator over the desired torque τ_d instead of the
//! measured gravity load (taken in by [`JointFeatures::advance`] alone, from τ_d = 0 before
//! the first cycle). It misses the loads of neighbours that lag their commands, but a
//! contact that deflects the joint does not move it: the measured load follows the
//! deflection, and a play operator over it would hold part of the contact's residual as
//! friction.
//!
//! Where the values come from: [`Robot::v`], [`Robot::a`] and [`Robot::tau`] of the
//! controller, and for `tau_g_meas` [`Robot::q_measured`]. Read by an observer (before the QP step of this cycle), they describe the
//! desired motion of the previous step, i.e. the motion that produced the command the
//! encoders are now tracking (see the `observer` module for the full timing convention).

use std::fmt;
use std::str::FromStr;

use serde::{Deserialize, Serialize};
use tact_framework::model::{JointKind, Model};
use tact_framework::robot::Robot;
use thiserror::Error;

/// A feature list could not be parsed or resolved against a robot.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum FeatureError {
    /// A feature name is malformed.
    #[error("feature `{text}`: {message}")]
    Parse {
        /// The text as given.
        text: String,
        /// What is wrong with it.
        message: String,
    },
    /// A feature or the observed joint names a joint the robot lacks.
    #[error("robot '{robot}' has no joint '{joint}'")]
    UnknownJoint {
        /// Robot instance name.
        robot: String,
        /// The joint.
        joint: String,
    },
    /// A `friction_play` feature reads a joint without a positive, finite effort limit.
    #[error("feature `{feature}`: joint '{joint}' of robot '{robot}' has no positive, finite effort limit, which sizes its friction band")]
    NoEffort {
        /// The feature.
        feature: String,
        /// Robot instance name.
        robot: String,
        /// The joint.
        joint: String,
    },
    /// A feature or the observed joint names a root or mimic joint (no coordinate of its own).
    #[error("joint '{joint}' of robot '{robot}' is a root or mimic joint and has no coordinate of its own")]
    NotActuated {
        /// Robot instance name.
        robot: String,
        /// The joint.
        joint: String,
    },
}

/// The desired-motion quantity a feature reads.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Quantity {
    /// Desired joint velocity q̇_d (rad/s), `qdot_d`.
    QdotD,
    /// Desired joint acceleration q̈_d (rad/s²), `qddot_d`.
    QddotD,
    /// Desired joint torque τ_d from inverse dynamics (N·m), `tau_d`.
    TauD,
    /// q̇_d smoothed exponentially over the past samples (rad/s), `qdot_d_ema`.
    QdotDEma,
    /// Sign of the last significant q̇_d, held at rest (−1, 0, 1), `qdot_d_dir`.
    QdotDDir,
    /// q̈_d smoothed exponentially over the last few samples (rad/s²), `qddot_d_ema`.
    QddotDEma,
    /// τ_d smoothed exponentially over the last few samples (N·m), `tau_d_ema`.
    TauDEma,
    /// Gravity torque at the measured configuration (N·m), `tau_g_meas`.
    TauGMeas,
    /// Static-friction torque held, a play operator over drive and load (N·m), `friction_play`.
    FrictionPlay,
    /// The same play operator over the drive and the desired load τ_d (N·m),
    /// `friction_play_d`.
    FrictionPlayD,
}

/// Rate β of the `qdot_d_ema` recursion, per sample.
pub const EMA_RATE: f64 = 0.05;

/// Rate β of the `qddot_d_ema` and `tau_d_ema` recursions, per sample.
pub const LOAD_EMA_RATE: f64 = 0.08;

/// Smallest |q̇_d| (rad/s) that sets `qdot_d_dir`; below it the joint counts as resting.
pub const DIRECTION_THRESHOLD: f64 = 0.02;

/// Static stiffness of a joint's servo and gear per N·m of effort limit (1/rad), the `K`
/// of `friction_play`.
///
/// Sized for Pepper's servos: the servo's link stiffness is 1.5 × effort over its 0.25 rad
/// saturating error (6 × effort), in series with the gear's effort over 0.03 rad
/// (33 × effort), 5.1 × effort together. Measured on the simulated roll joints (single
/// tree, test rows over δ): 5.1 × effort 3.63 %, 1.9 × 3.86 %, 9.4 × 4.05 %, 22.5 × 4.37 %.
pub const PLAY_STIFFNESS_PER_EFFORT: f64 = 5.1;

/// Breakaway friction torque per N·m of effort limit, the half-width `F` of `friction_play`.
///
/// Pepper's servos: 1.5 × 4 % of the effort in the gearbox and 1.3 × 1 % in the rotor.
/// Measured on the simulated roll joints (as above): 0.073 × effort 3.63 %, half of it
/// 3.73 %, double 4.36 %.
pub const PLAY_BREAKAWAY_PER_EFFORT: f64 = 0.073;

/// Control period (s) over which `friction_play` integrates q̇_d, once per sample.
pub const PLAY_PERIOD: f64 = 0.012;

/// One step of the `friction_play` operator from `u`: desired velocity `qdot_d`, change of
/// the gravity load `d_load`, servo stiffness `k` and breakaway torque `f`.
pub fn play_step(u: f64, qdot_d: f64, d_load: f64, k: f64, f: f64) -> f64 {
    (u + k * PLAY_PERIOD * qdot_d - d_load).clamp(-f, f)
}

/// The servo stiffness `K` and breakaway torque `F` of the friction state of a joint with
/// effort limit `effort`; none without a positive, finite effort limit.
pub fn play_band(effort: f64) -> Option<(f64, f64)> {
    (effort.is_finite() && effort > 0.0).then_some((
        PLAY_STIFFNESS_PER_EFFORT * effort,
        PLAY_BREAKAWAY_PER_EFFORT * effort,
    ))
}

/// The `friction_play` values after each sample of a log, from the desired velocities
/// `qdot_d` and the loads `load` of one joint with effort limit `effort`, `load_before`
/// being the load before the first sample (the recursion [`JointFeatures`] runs online,
/// from `u = 0`); none without a positive, finite effort limit (see [`play_band`]).
pub fn friction_play_column(
    qdot_d: &[f64],
    load: &[f64],
    load_before: f64,
    effort: f64,
) -> Option<Vec<f64>> {
    let (k, f) = play_band(effort)?;
    let mut u = 0.0;
    let mut prev = load_before;
    Some(
        qdot_d
            .iter()
            .zip(load)
            .map(|(&v, &g)| {
                u = play_step(u, v, g - prev, k, f);
                prev = g;
                u
            })
            .collect(),
    )
}

impl Quantity {
    /// The three instantaneous quantities in the order of [`FeatureSpec::neighbourhood`].
    pub const ALL: [Quantity; 3] = [Quantity::QdotD, Quantity::QddotD, Quantity::TauD];

    /// The memory quantities of the motion's direction (recursions over past samples of q̇_d).
    pub const MEMORY: [Quantity; 2] = [Quantity::QdotDEma, Quantity::QdotDDir];

    /// The lagged-load quantities (recursions over past samples of q̈_d and τ_d).
    pub const LAGGED: [Quantity; 2] = [Quantity::QddotDEma, Quantity::TauDEma];

    /// Every quantity, in the order their names are listed.
    pub const EVERY: [Quantity; 10] = [
        Quantity::QdotD,
        Quantity::QddotD,
        Quantity::TauD,
        Quantity::QdotDEma,
        Quantity::QdotDDir,
        Quantity::QddotDEma,
        Quantity::TauDEma,
        Quantity::TauGMeas,
        Quantity::FrictionPlay,
        Quantity::FrictionPlayD,
    ];

    /// The suffix naming this quantity (`qdot_d`, `qddot_d`, `tau_d`, `qdot_d_ema`,
    /// `qdot_d_dir`).
    pub fn suffix(self) -> &'static str {
        match self {
            Quantity::QdotD => "qdot_d",
            Quantity::QddotD => "qddot_d",
            Quantity::TauD => "tau_d",
            Quantity::QdotDEma => "qdot_d_ema",
            Quantity::QdotDDir => "qdot_d_dir",
            Quantity::QddotDEma => "qddot_d_ema",
            Quantity::TauDEma => "tau_d_ema",
            Quantity::TauGMeas => "tau_g_meas",
            Quantity::FrictionPlay => "friction_play",
            Quantity::FrictionPlayD => "friction_play_d",
        }
    }

    /// The quantity named by `suffix`, if any.
    pub fn from_suffix(suffix: &str) -> Option<Quantity> {
        Quantity::EVERY.into_iter().find(|q| q.suffix() == suffix)
    }

    /// The logged quantity an offline computation reads (the smoothed one for a memory one).
    pub fn source(self) -> Quantity {
        match self {
            Quantity::QdotDEma
            | Quantity::QdotDDir
            | Quantity::FrictionPlay
            | Quantity::FrictionPlayD => Quantity::QdotD,
            Quantity::QddotDEma => Quantity::QddotD,
            Quantity::TauDEma => Quantity::TauD,
            q => q,
        }
    }

    /// Whether the value depends on past samples (then see [`Quantity::advance`]).
    pub fn has_memory(self) -> bool {
        self.source() != self
    }

    /// Whether the value is a friction state (`friction_play`, `friction_play_d`).
    pub fn is_friction(self) -> bool {
        matches!(self, Quantity::FrictionPlay | Quantity::FrictionPlayD)
    }

    /// Whether the value comes from the measured configuration, not the desired motion
    /// (then see [`JointFeatures::take_measured_gravity`]).
    pub fn is_measured(self) -> bool {
        matches!(self, Quantity::TauGMeas | Quantity::FrictionPlay)
    }

    /// The next state of a memory quantity after the sample `x` of its source, from
    /// `state` (0 at the start); for an instantaneous quantity, `x` itself.
    pub fn advance(self, state: f64, x: f64) -> f64 {
        match self {
            Quantity::QdotDEma => state + EMA_RATE * (x - state),
            Quantity::QddotDEma | Quantity::TauDEma => state + LOAD_EMA_RATE * (x - state),
            Quantity::QdotDDir if x > DIRECTION_THRESHOLD => 1.0,
            Quantity::QdotDDir if x < -DIRECTION_THRESHOLD => -1.0,
            Quantity::QdotDDir => state,
            _ => x,
        }
    }
}

/// The joint a feature reads: relative to the observed joint, or by name.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub enum JointRef {
    /// The observed joint itself (`self`).
    This,
    /// Its nearest actuated ancestor (`parent`).
    Parent,
    /// Its first actuated child in tree order (`child`).
    Child,
    /// A joint of the robot by name.
    Named(String),
}

impl fmt::Display for JointRef {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            JointRef::This => f.write_str("self"),
            JointRef::Parent => f.write_str("parent"),
            JointRef::Child => f.write_str("child"),
            JointRef::Named(n) => f.write_str(n),
        }
    }
}

/// One feature: a quantity of a joint, written `<joint>.<quantity>`.
#[derive(Clone, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(try_from = "String", into = "String")]
pub struct Feature {
    /// Which joint.
    pub joint: JointRef,
    /// Which quantity of its desired motion.
    pub quantity: Quantity,
}

impl Feature {
    /// A feature of `joint`'s `quantity`.
    pub fn new(joint: JointRef, quantity: Quantity) -> Self {
        Self { joint, quantity }
    }
}

impl fmt::Display for Feature {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}.{}", self.joint, self.quantity.suffix())
    }
}

impl FromStr for Feature {
    type Err = FeatureError;

    fn from_str(text: &str) -> Result<Self, Self::Err> {
        let err = |message: String| FeatureError::Parse {
            text: text.to_string(),
            message,
        };
        // Split at the last dot: joint names never contain one, and this keeps the
        // error about the suffix precise.
        let (joint, suffix) = text
            .rsplit_once('.')
            .ok_or_else(|| err("expected `<joint>.<quantity>`".into()))?;
        let quantity = Quantity::from_suffix(suffix).ok_or_else(|| {
            let known: Vec<&str> = Quantity::EVERY.iter().map(|q| q.suffix()).collect();
            err(format!(
                "unknown quantity `{suffix}`; expected one of {}",
                known.join(", ")
            ))
        })?;
        let joint = match joint {
            "" => return Err(err("empty joint name".into())),
            "self" => JointRef::This,
            "parent" => JointRef::Parent,
            "child" => JointRef::Child,
            name => JointRef::Named(name.to_string()),
        };
        Ok(Feature { joint, quantity })
    }
}

impl TryFrom<String> for Feature {
    type Error = FeatureError;

    fn try_from(s: String) -> Result<Self, Self::Error> {
        s.parse()
    }
}

impl From<Feature> for String {
    fn from(f: Feature) -> String {
        f.to_string()
    }
}

/// The ordered feature list a model reads; saved alongside the model (as JSON
/// `{"features": ["self.qdot_d", …]}`).
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct FeatureSpec {
    /// The features, in the order of the model's input vector.
    pub features: Vec<Feature>,
}

impl Default for FeatureSpec {
    fn default() -> Self {
        Self::neighbourhood()
    }
}

impl FeatureSpec {
    /// The spec of the given features, in this order.
    pub fn new(features: Vec<Feature>) -> Self {
        Self { features }
    }

    /// Parses feature names (`"self.qdot_d"`, `"LShoulderPitch.tau_d"`, …), in this order.
    pub fn parse<S: AsRef<str>>(names: &[S]) -> Result<Self, FeatureError> {
        names
            .iter()
            .map(|n| n.as_ref().parse())
            .collect::<Result<Vec<_>, _>>()
            .map(Self::new)
    }

    /// The default 9 features: for `self`, `parent`, `child` (in this order), each of
    /// `qdot_d`, `qddot_d`, `tau_d` (in this order).
    pub fn neighbourhood() -> Self {
        let joints = [JointRef::This, JointRef::Parent, JointRef::Child];
        Self::new(
            joints
                .iter()
                .flat_map(|j| Quantity::ALL.map(|q| Feature::new(j.clone(), q)))
                .collect(),
        )
    }

    /// The 9 of [`FeatureSpec::neighbourhood`], then the memory quantities of `self`
    /// (`self.qdot_d_ema`, `self.qdot_d_dir`): the candidates of feature selection.
    pub fn neighbourhood_with_memory() -> Self {
        Self::neighbourhood().with_memory()
    }

    /// These features, then `quantities` of each of `joints` (joint-major).
    fn with(mut self, joints: &[JointRef], quantities: &[Quantity]) -> Self {
        for j in joints {
            self.features
                .extend(quantities.iter().map(|&q| Feature::new(j.clone(), q)));
        }
        self
    }

    /// These features, then the memory quantities (`qdot_d_ema`, `qdot_d_dir`) of `self`.
    pub fn with_memory(self) -> Self {
        self.with(&[JointRef::This], &Quantity::MEMORY)
    }

    /// These features, then the lagged-load quantities (`qddot_d_ema`, `tau_d_ema`) of
    /// `self`, `parent` and `child`.
    pub fn with_lagged(self) -> Self {
        self.with(
            &[JointRef::This, JointRef::Parent, JointRef::Child],
            &Quantity::LAGGED,
        )
    }

    /// These features, then the measured-configuration gravity torque (`tau_g_meas`) of
    /// `self`, `parent` and `child`.
    pub fn with_measured_gravity(self) -> Self {
        self.with(
            &[JointRef::This, JointRef::Parent, JointRef::Child],
            &[Quantity::TauGMeas],
        )
    }

    /// These features, then the friction state (`friction_play`) of `self`.
    pub fn with_friction(self) -> Self {
        self.with(&[JointRef::This], &[Quantity::FrictionPlay])
    }

    /// These features, then the friction state over the desired load (`friction_play_d`)
    /// of `self`.
    pub fn with_desired_friction(self) -> Self {
        self.with(&[JointRef::This], &[Quantity::FrictionPlayD])
    }

    /// The number of features.
    pub fn len(&self) -> usize {
        self.features.len()
    }

    /// Whether the spec has no feature.
    pub fn is_empty(&self) -> bool {
        self.features.is_empty()
    }

    /// The feature names, in order.
    pub fn names(&self) -> Vec<String> {
        self.features.iter().map(Feature::to_string).collect()
    }
}

/// True if body `b`'s joint owns a coordinate (neither the root nor a mimic joint).
fn is_actuated(model: &Model, b: usize) -> bool {
    let j = &model.joints[b];
    !j.is_mimic() && !matches!(j.kind, JointKind::Root(_))
}

/// The nearest actuated ancestor of body `b` (mimic joints are skipped), if any.
pub fn actuated_parent(model: &Model, b: usize) -> Option<usize> {
    let mut p = model.parents[b];
    while p != usize::MAX {
        if is_actuated(model, p) {
            return Some(p);
        }
        p = model.parents[p];
    }
    None
}

/// The actuated bodies whose nearest actuated ancestor is `b`, in tree order.
pub fn actuated_children(model: &Model, b: usize) -> Vec<usize> {
    // `subtree(b)` is in increasing (tree) order and starts with `b` itself.
    model
        .subtree(b)
        .filter(|&c| c != b && is_actuated(model, c) && actuated_parent(model, c) == Some(b))
        .collect()
}

/// The number of actuated joints from the root to body `b`, `b` included (its depth in
/// the chain of actuated joints).
pub fn actuated_depth(model: &Model, b: usize) -> usize {
    model.supports(b).filter(|&s| is_actuated(model, s)).count()
}

/// Where one resolved feature reads: a velocity index (`None` for a missing neighbour),
/// the sign it is read with (−1 for a mirrored joint, see [`crate::model_set`]) and the
/// state of a memory quantity.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Slot {
    v_index: Option<usize>,
    quantity: Quantity,
    sign: f64,
    state: f64,
    /// `friction_play`: servo stiffness and breakaway torque of the joint read.
    play: (f64, f64),
    /// `friction_play`: the gravity load taken in this cycle and the one before (NaN: none yet).
    load: (f64, f64),
}

impl Slot {
    /// A friction state's load of this cycle, `now`; `initial` stands for the one before
    /// the first.
    fn take_load(&mut self, now: f64, initial: f64) {
        let before = if self.load.0.is_finite() {
            self.load.0
        } else {
            initial
        };
        self.load = (now, before);
    }
}

/// A [`FeatureSpec`] resolved for one joint of a robot: fills the feature vector each step.
#[derive(Clone, Debug, PartialEq)]
pub struct JointFeatures {
    slots: Vec<Slot>,
}

impl JointFeatures {
    /// Resolves `spec` for the joint of body `body` of `robot`.
    pub fn resolve(spec: &FeatureSpec, robot: &Robot, body: usize) -> Result<Self, FeatureError> {
        Self::resolve_signed(spec, robot, body, &|_| 1.0)
    }

    /// Resolves `spec` for the joint of body `body`, each feature read with the sign
    /// `sign(name of the joint it reads)` (1 or −1; mirroring, see [`crate::model_set`]).
    pub fn resolve_signed(
        spec: &FeatureSpec,
        robot: &Robot,
        body: usize,
        sign: &dyn Fn(&str) -> f64,
    ) -> Result<Self, FeatureError> {
        let model = &robot.model;
        let not_actuated = |b: usize| FeatureError::NotActuated {
            robot: robot.name.clone(),
            joint: model.joints[b].name.clone(),
        };
        if body == 0 || body >= model.nbodies() || !is_actuated(model, body) {
            return Err(not_actuated(body.min(model.nbodies() - 1)));
        }
        let slots = spec
            .features
            .iter()
            .map(|f| {
                let b = match &f.joint {
                    JointRef::This => Some(body),
                    JointRef::Parent => actuated_parent(model, body),
                    JointRef::Child => actuated_children(model, body).first().copied(),
                    JointRef::Named(n) => {
                        let b = robot.joint(n).ok_or_else(|| FeatureError::UnknownJoint {
                            robot: robot.name.clone(),
                            joint: n.clone(),
                        })?;
                        if !is_actuated(model, b) {
                            return Err(not_actuated(b));
                        }
                        Some(b)
                    }
                };
                let mut play = (0.0, 0.0);
                if let (Some(b), true) = (b, f.quantity.is_friction()) {
                    play = play_band(model.joints[b].effort_limit).ok_or_else(|| {
                        FeatureError::NoEffort {
                            feature: f.to_string(),
                            robot: robot.name.clone(),
                            joint: model.joints[b].name.clone(),
                        }
                    })?;
                }
                Ok(Slot {
                    v_index: b.map(|b| model.joints[b].v_index),
                    quantity: f.quantity,
                    sign: b.map_or(1.0, |b| sign(&model.joints[b].name)),
                    state: 0.0,
                    play,
                    load: (f64::NAN, f64::NAN),
                })
            })
            .collect::<Result<_, _>>()?;
        Ok(Self { slots })
    }

    /// The number of features.
    pub fn len(&self) -> usize {
        self.slots.len()
    }

    /// Whether there is no feature.
    pub fn is_empty(&self) -> bool {
        self.slots.is_empty()
    }

    /// Whether a feature has memory (then call [`JointFeatures::advance`] every cycle).
    pub fn has_memory(&self) -> bool {
        self.slots.iter().any(|s| s.quantity.has_memory())
    }

    /// Takes in `robot`'s desired motion of this cycle into the memory features; call it
    /// once per control cycle, before [`JointFeatures::fill`]. Without memory features it
    /// does nothing.
    pub fn advance(&mut self, robot: &Robot) {
        for slot in &mut self.slots {
            if let (Some(i), true) = (slot.v_index, slot.quantity.has_memory()) {
                // The state is kept in the served joint's frame (sign applied), so a
                // mirrored joint's memory is the mirror image of its twin's.
                let x = match slot.quantity.source() {
                    Quantity::QddotD => robot.a[i],
                    Quantity::TauD => robot.tau[i],
                    _ => robot.v[i],
                };
                match slot.quantity {
                    q if q.is_friction() => {
                        if q == Quantity::FrictionPlayD {
                            // Before the first cycle the desired torque is 0 (nothing
                            // solved yet).
                            slot.take_load(slot.sign * robot.tau[i], 0.0);
                        }
                        // No load taken in yet: no change of load.
                        let (now, before) = slot.load;
                        let d_load = if (now - before).is_finite() {
                            now - before
                        } else {
                            0.0
                        };
                        let (k, f) = slot.play;
                        slot.state = play_step(slot.state, slot.sign * x, d_load, k, f);
                    }
                    q => slot.state = q.advance(slot.state, slot.sign * x),
                }
            }
        }
    }

    /// Whether a feature reads the measured configuration's gravity torques.
    pub fn needs_measured_gravity(&self) -> bool {
        self.slots.iter().any(|s| s.quantity.is_measured())
    }

    /// Takes in the gravity torques at the measured configuration (`g`, one per velocity
    /// coordinate, e.g. `dynamics::gravity` at `Robot::q_measured`) for the `tau_g_meas`
    /// features; call it every cycle before [`JointFeatures::fill`] when
    /// [`JointFeatures::needs_measured_gravity`].
    pub fn take_measured_gravity(&mut self, g: &[f64]) {
        for slot in &mut self.slots {
            match (slot.v_index, slot.quantity) {
                (Some(i), Quantity::TauGMeas) => slot.state = slot.sign * g[i],
                (Some(i), Quantity::FrictionPlay) => {
                    // The first load counts as the one before too: no jump at the start.
                    let now = slot.sign * g[i];
                    slot.take_load(now, now);
                }
                _ => {}
            }
        }
    }

    /// Forgets the memory features' past (state 0, as at the start of a run).
    pub fn clear(&mut self) {
        for slot in &mut self.slots {
            slot.state = 0.0;
            slot.load = (f64::NAN, f64::NAN);
        }
    }

    /// Writes the features of `robot`'s desired motion into `out[..self.len()]` (memory
    /// features: their state after the last [`JointFeatures::advance`]).
    ///
    /// Panics if `out` is shorter than [`JointFeatures::len`].
    pub fn fill(&self, robot: &Robot, out: &mut [f64]) {
        for (slot, o) in self.slots.iter().zip(&mut out[..self.slots.len()]) {
            *o = match slot.v_index {
                None => 0.0,
                Some(i) => match slot.quantity {
                    Quantity::QdotD => slot.sign * robot.v[i],
                    Quantity::QddotD => slot.sign * robot.a[i],
                    Quantity::TauD => slot.sign * robot.tau[i],
                    Quantity::QdotDEma
                    | Quantity::QdotDDir
                    | Quantity::QddotDEma
                    | Quantity::TauDEma
                    | Quantity::TauGMeas
                    | Quantity::FrictionPlay
                    | Quantity::FrictionPlayD => slot.state,
                },
            };
        }
    }
}
