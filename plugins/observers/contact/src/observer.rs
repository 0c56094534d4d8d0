//! `ContactObserver`: contact detection, direction, intensity and isolation from the
//! joint encoders alone (SPEC §4, thesis Ch. 1–2).
//!
//! Per observed joint, each control step:
//! 1. tracking error ε = q_d − q (command sent minus encoder reading, rad);
//! 2. expected error for free motion ε_exp = model(features of the desired motion), see
//!    [`crate::features`]; without a learned model, [`ZeroModel`] gives ε_exp = 0;
//! 3. residual r = ε − ε_exp, and its running median over the last `window` samples
//!    ([`MedianFilter`]);
//! 4. contact when |median(r)| > δ; direction = sign of median(r), intensity = |median(r)|;
//! 5. isolation: the deepest joint of the chain in contact (the link it moves carries the
//!    contact, since a touch loads every joint between it and the root).
//!
//! # Timing: which command is compared with which measurement
//!
//! A control cycle k runs: interface read → observers → FSM → QP step → interface write.
//! When this observer runs in cycle k,
//! - `Robot::q_measured` is the encoder reading of cycle k, taken after the plant has
//!   tracked, for one control period, the command sent at the end of cycle k − 1;
//! - `Robot::q` still holds that command, q_d(k − 1): step k − 1 integrated it, the
//!   interface sent it (clamped into the joint limits), and step k has not yet run.
//!
//! So ε(k) = clamp(q_d(k − 1)) − q_measured(k): each measurement is compared with the
//! command it responds to, one period older, and no extra buffer is needed. The features
//! read `Robot::v`, `Robot::a`, `Robot::tau` at the same moment: q̇_d(k − 1), the
//! acceleration q̈ of step k − 1 and the inverse-dynamics torque of step k − 1, i.e. the
//! desired motion that produced q_d(k − 1). Memory features (`qdot_d_ema`, `qdot_d_dir`,
//! [`crate::features`]) take in that q̇_d(k − 1) once per cycle, from 0 at `reset` (in
//! cycle 0 the desired velocity is the initial one, zero at rest, which leaves them at 0),
//! so in cycle k they summarise q̇_d(0 … k − 1), as the training tool computes them from
//! log rows 0 … k − 1. A mirrored model (a left model on a right joint,
//! [`crate::model_set`]) reads every feature and returns its output with the joints'
//! mirror signs. This only holds for an observer in the
//! pipeline (before the step); evaluated after `Controller::step`, `q` would already be
//! the next command and ε would be off by one period.
//!
//! # Sign convention
//!
//! r > 0 means the joint is held below its command (q_measured < q_d): something pushes it
//! towards negative angles; direction = +1. r < 0: pushed towards positive angles,
//! direction = −1. The compliance law (`crate::compliance`) moves the target against r,
//! i.e. along the push.
//!
//! # Datastore
//!
//! For robot `<robot>` and each observed joint `<joint>`:
//! - `contact.<robot>.<joint>.residual` (`f64`): the filtered residual median(r) (rad),
//!   the value the threshold is applied to;
//! - `contact.<robot>.<joint>.contact` (`bool`): |median(r)| > δ;
//! - `contact.<robot>.<joint>.error` (`f64`): the tracking error ε = q_d − q (rad);
//! - `contact.<robot>.<joint>.expected` (`f64`): the model's expected error ε_exp (rad);
//! - `contact.<robot>` ([`ContactReport`]): every joint's ε, ε_exp, raw and filtered r,
//!   flag, direction, intensity, plus the isolated link and whether any joint is in
//!   contact.
//!
//! All are published at `reset` (quiet values) and updated in place every step. The
//! median windows start full of zeros at `reset`, so the detection delay is ⌊n/2⌋ + 1
//! samples from the very first step.
//!
//! # Configuration
//!
//! `robot` (default: the controller's first robot), `joints` (default: every joint of the
//! robot's reference order), `window` (default 11), `threshold_deg` (default 2.5) or
//! `threshold` (rad; not both), `models` (path to the expected-error model file).
//!
//! `models` is read through a [`ModelLoader`]: the registered factory reads a model-set
//! file ([`crate::model_set`]: which `tact-error-model` file serves which joints, with its
//! feature list); [`ContactObserver::from_config_with_loader`] takes another loader, and
//! the builder ([`ContactObserver::with_model`]) takes models directly. Joints without a
//! model use the [`ZeroModel`].

use std::path::Path;
use std::sync::Arc;

use schemars::JsonSchema;
use serde::Deserialize;
use serde::Serialize;
use tact_framework::config::typed::{self, bounds, Num};
use tact_framework::config::{ConfigError, Range};
use tact_framework::controller::Controller;
use tact_framework::dynamics::{gravity, Data};
use tact_framework::observers::{Observer, ObserverError};
use tact_framework::plugin::publish;
use tact_framework::robot::Robot;
use toml::Table;

use crate::features::{actuated_depth, FeatureSpec, JointFeatures};
use crate::filter::MedianFilter;
use crate::model::ErrorModel;
use crate::model_set::Mirror;

/// Default median window (samples), SPEC §4.
pub const DEFAULT_WINDOW: usize = 11;

/// Default contact threshold δ (degrees), SPEC §4.
pub const DEFAULT_THRESHOLD_DEG: f64 = 2.5;

/// Largest accepted median window: beyond ~1000 samples (12 s at 12 ms) the delay makes
/// the observer useless and the O(n) update stops being cheap.
pub const MAX_WINDOW: usize = 1024;

tact_framework::bound!(
    /// The residual threshold in degrees: > 0 (a zero threshold detects noise) and at
    /// most a whole turn, as [`bounds::AngleThreshold`] in radians.
    pub ThresholdDeg = Range::above(0.0, 360.0, "deg")
);

fn default_window() -> usize {
    DEFAULT_WINDOW
}

/// `ContactObserver`'s table (`[[observers]] type = "ContactObserver"`).
#[derive(Debug, Clone, Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ContactObserverConfig {
    /// The observed robot (default: the controller's first robot).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub robot: Option<String>,
    /// The observed joints, in this order (default: the robot's reference joints).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub joints: Option<Vec<String>>,
    /// Median window n (samples), 1 to 1024: the detection delay is ⌊n/2⌋ + 1 samples.
    #[serde(default = "default_window")]
    #[schemars(range(min = 1, max = 1024))]
    pub window: usize,
    /// Contact threshold δ in degrees (default 2.5°); not with `threshold`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub threshold_deg: Option<Num<ThresholdDeg>>,
    /// Contact threshold δ in radians; not with `threshold_deg`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub threshold: Option<Num<bounds::AngleThreshold>>,
    /// Model-set file of the expected-error models (relative to the manifest); without
    /// it ε_exp = 0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub models: Option<String>,
}

impl Default for ContactObserverConfig {
    fn default() -> Self {
        Self {
            robot: None,
            joints: None,
            window: DEFAULT_WINDOW,
            threshold_deg: None,
            threshold: None,
            models: None,
        }
    }
}

/// The expected error of free motion taken as zero: ε_exp = 0, so r = ε.
///
/// The fallback before learned models exist; it reads no feature.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ZeroModel;

impl ErrorModel for ZeroModel {
    fn n_features(&self) -> usize {
        0
    }

    fn predict(&self, _features: &[f64]) -> f64 {
        0.0
    }
}

/// A joint's expected-error model and the feature list it reads.
#[derive(Clone)]
pub struct JointModel {
    /// The features, in the model's input order.
    pub spec: FeatureSpec,
    /// The model (shared: one model per motor type serves several joints).
    pub model: Arc<dyn ErrorModel>,
    /// Served through the reflection about the sagittal plane (a left model on a right
    /// joint, see [`crate::model_set`]), or as is.
    pub mirror: Option<Arc<Mirror>>,
}

impl std::fmt::Debug for JointModel {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("JointModel")
            .field("spec", &self.spec.names())
            .field("n_features", &self.model.n_features())
            .field("mirrored", &self.mirror.is_some())
            .finish()
    }
}

impl JointModel {
    /// A model reading `spec`; `model` is a `Box<dyn ErrorModel>` or a shared `Arc`.
    pub fn new(spec: FeatureSpec, model: impl Into<Arc<dyn ErrorModel>>) -> Self {
        Self {
            spec,
            model: model.into(),
            mirror: None,
        }
    }

    /// The same model served through `mirror` (features and output signed per joint).
    pub fn with_mirror(mut self, mirror: Arc<Mirror>) -> Self {
        self.mirror = Some(mirror);
        self
    }

    /// The [`ZeroModel`], reading no feature.
    pub fn zero() -> Self {
        Self::new(
            FeatureSpec::new(Vec::new()),
            Arc::new(ZeroModel) as Arc<dyn ErrorModel>,
        )
    }
}

/// Reads a model file into `(joint name, model)` pairs (a per-motor-type file lists the
/// joints each model serves); the error message is reported under the `models` key.
pub type ModelLoader = fn(path: &Path) -> Result<Vec<(String, JointModel)>, String>;

/// One joint's contact estimate of this step.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct JointContact {
    /// Joint name.
    pub name: String,
    /// Tracking error ε = q_d − q_measured (rad).
    pub error: f64,
    /// Expected free-motion error ε_exp (rad).
    pub expected: f64,
    /// Raw residual r = ε − ε_exp (rad).
    pub residual: f64,
    /// Median of r over the window (rad): what the threshold applies to.
    pub filtered: f64,
    /// |filtered| > δ.
    pub contact: bool,
    /// +1 (pushed towards negative angles), −1 (towards positive), 0 without contact.
    pub direction: i8,
    /// |filtered| (rad), whether or not in contact.
    pub intensity: f64,
}

/// Every observed joint's contact estimate for one robot, published as `contact.<robot>`.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct ContactReport {
    /// Controller time of the estimate (s).
    pub time: f64,
    /// Threshold δ in use (rad).
    pub threshold: f64,
    /// Per joint, in the observer's joint order.
    pub joints: Vec<JointContact>,
    /// The link moved by `isolated_joint` (URDF link name), if any joint is in contact.
    pub isolated_link: Option<String>,
    /// The deepest joint in contact (ties: the larger intensity), if any.
    pub isolated_joint: Option<String>,
    /// Whether any joint is in contact.
    pub any: bool,
}

impl ContactReport {
    /// The estimate of joint `name`, if observed.
    pub fn joint(&self, name: &str) -> Option<&JointContact> {
        self.joints.iter().find(|j| j.name == name)
    }
}

/// Per-joint state resolved at reset.
struct JointState {
    name: String,
    link: String,
    q_index: usize,
    lower: f64,
    upper: f64,
    depth: usize,
    features: JointFeatures,
    model: Arc<dyn ErrorModel>,
    /// −1 when a mirrored model serves a joint whose coordinate flips, else 1.
    output_sign: f64,
    filter: MedianFilter,
    residual_key: String,
    contact_key: String,
    error_key: String,
    expected_key: String,
}

/// Everything resolved against the controller at reset.
struct Resolved {
    robot: String,
    robot_index: usize,
    joints: Vec<JointState>,
    /// Feature scratch buffer, as long as the longest spec.
    features: Vec<f64>,
    report_key: String,
    /// Dynamics workspace for the gravity torques at the measured configuration, when a
    /// joint's features read them (`tau_g_meas`); computed once per cycle for all joints.
    measured_gravity: Option<Data>,
    /// Buffers for the report's isolated joint and link names while no joint is in
    /// contact, sized for the longest name: a contact coming and going allocates nothing.
    spare_names: [String; 2],
}

/// The contact observer; see the module documentation.
pub struct ContactObserver {
    name: String,
    robot: Option<String>,
    joints: Option<Vec<String>>,
    window: usize,
    threshold: f64,
    /// Models by joint; a later entry for the same joint wins.
    models: Vec<(String, JointModel)>,
    default_model: JointModel,
    resolved: Option<Resolved>,
}

impl std::fmt::Debug for ContactObserver {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ContactObserver")
            .field("name", &self.name)
            .field("robot", &self.robot)
            .field("joints", &self.joints)
            .field("window", &self.window)
            .field("threshold", &self.threshold)
            .field(
                "models",
                &self.models.iter().map(|(j, _)| j).collect::<Vec<_>>(),
            )
            .finish()
    }
}

impl ContactObserver {
    /// The registered type name.
    pub const TYPE_NAME: &'static str = "ContactObserver";

    /// An observer of `robot` over every reference joint, window 11, δ = 2.5°, ε_exp = 0.
    pub fn new(name: impl Into<String>, robot: impl Into<String>) -> Self {
        let mut o = Self::unbound(name);
        o.robot = Some(robot.into());
        o
    }

    /// Like [`ContactObserver::new`], on the controller's first robot.
    pub fn unbound(name: impl Into<String>) -> Self {
        Self {
            name: name.into(),
            robot: None,
            joints: None,
            window: DEFAULT_WINDOW,
            threshold: DEFAULT_THRESHOLD_DEG.to_radians(),
            models: Vec::new(),
            default_model: JointModel::zero(),
            resolved: None,
        }
    }

    /// Observes only these joints, in this order.
    pub fn with_joints<S: AsRef<str>>(mut self, joints: &[S]) -> Self {
        self.joints = Some(joints.iter().map(|j| j.as_ref().to_string()).collect());
        self.resolved = None;
        self
    }

    /// Sets the median window n (samples).
    ///
    /// Panics unless 1 ≤ n ≤ [`MAX_WINDOW`].
    pub fn with_window(mut self, n: usize) -> Self {
        assert!(
            (1..=MAX_WINDOW).contains(&n),
            "median window must be in 1..={MAX_WINDOW}, got {n}"
        );
        self.window = n;
        self.resolved = None;
        self
    }

    /// Sets the threshold δ in radians.
    ///
    /// Panics unless δ is finite and > 0.
    pub fn with_threshold(mut self, rad: f64) -> Self {
        assert!(
            rad.is_finite() && rad > 0.0,
            "threshold must be finite and > 0, got {rad}"
        );
        self.threshold = rad;
        self
    }

    /// Sets the threshold δ in degrees.
    pub fn with_threshold_deg(self, deg: f64) -> Self {
        self.with_threshold(deg.to_radians())
    }

    /// Uses `model` (a `Box<dyn ErrorModel>` or a shared `Arc`), reading `spec`, for joint
    /// `joint` (replacing an earlier one).
    pub fn with_model(
        mut self,
        joint: impl Into<String>,
        spec: FeatureSpec,
        model: impl Into<Arc<dyn ErrorModel>>,
    ) -> Self {
        self.models
            .push((joint.into(), JointModel::new(spec, model)));
        self.resolved = None;
        self
    }

    /// Adds `(joint, model)` pairs, e.g. from a [`ModelLoader`].
    pub fn with_models(mut self, models: Vec<(String, JointModel)>) -> Self {
        self.models.extend(models);
        self.resolved = None;
        self
    }

    /// Uses `model` for every joint without a model of its own (default [`ZeroModel`]).
    pub fn with_default_model(mut self, model: JointModel) -> Self {
        self.default_model = model;
        self.resolved = None;
        self
    }

    /// The threshold δ (rad).
    pub fn threshold(&self) -> f64 {
        self.threshold
    }

    /// The median window n (samples).
    pub fn window(&self) -> usize {
        self.window
    }

    /// The observed robot's name once resolved (after `reset` or the first `run`), else
    /// the configured one.
    pub fn robot(&self) -> Option<&str> {
        match &self.resolved {
            Some(r) => Some(&r.robot),
            None => self.robot.as_deref(),
        }
    }

    /// The datastore key of robot `robot`'s [`ContactReport`]: `contact.<robot>`.
    pub fn report_key(robot: &str) -> String {
        format!("contact.{robot}")
    }

    /// The datastore key of a joint's filtered residual: `contact.<robot>.<joint>.residual`.
    pub fn residual_key(robot: &str, joint: &str) -> String {
        format!("contact.{robot}.{joint}.residual")
    }

    /// The datastore key of a joint's contact flag: `contact.<robot>.<joint>.contact`.
    pub fn contact_key(robot: &str, joint: &str) -> String {
        format!("contact.{robot}.{joint}.contact")
    }

    /// The datastore key of a joint's tracking error ε: `contact.<robot>.<joint>.error`.
    pub fn error_key(robot: &str, joint: &str) -> String {
        format!("contact.{robot}.{joint}.error")
    }

    /// The datastore key of a joint's expected error ε_exp:
    /// `contact.<robot>.<joint>.expected`.
    pub fn expected_key(robot: &str, joint: &str) -> String {
        format!("contact.{robot}.{joint}.expected")
    }

    /// The registered factory: reads the config; `models` names a model-set file
    /// ([`crate::model_set`]).
    pub fn from_config(name: &str, config: &Table) -> Result<Box<dyn Observer>, ConfigError> {
        Ok(Box::new(Self::read_config(
            name,
            config,
            Some(crate::model_set::load_model_set),
        )?))
    }

    /// Reads the config, loading `models` with `loader`.
    pub fn from_config_with_loader(
        name: &str,
        config: &Table,
        loader: ModelLoader,
    ) -> Result<ContactObserver, ConfigError> {
        Self::read_config(name, config, Some(loader))
    }

    fn read_config(
        name: &str,
        config: &Table,
        loader: Option<ModelLoader>,
    ) -> Result<ContactObserver, ConfigError> {
        let owner = format!("observer '{name}'");
        Self::from_typed(name, typed::read(&owner, config)?, loader)
    }

    /// The observer called `name` from its typed configuration, loading `models` with
    /// `loader` (`None`: a `models` key is an error).
    pub fn from_typed(
        name: &str,
        c: ContactObserverConfig,
        loader: Option<ModelLoader>,
    ) -> Result<ContactObserver, ConfigError> {
        let error = |key: &str, message: String| ConfigError {
            owner: format!("observer '{name}'"),
            key: key.into(),
            message,
        };
        let mut o = ContactObserver::unbound(name);
        o.robot = c.robot;
        if let Some(joints) = c.joints {
            if joints.is_empty() {
                return Err(error(
                    "joints",
                    "the list is empty; omit it to observe every joint".into(),
                ));
            }
            if let Some(d) = joints
                .iter()
                .enumerate()
                .find(|(i, j)| joints[..*i].contains(j))
            {
                return Err(error("joints", format!("joint '{}' is listed twice", d.1)));
            }
            o.joints = Some(joints);
        }
        if !(1..=MAX_WINDOW).contains(&c.window) {
            let n = c.window;
            return Err(error(
                "window",
                format!("must be in 1..={MAX_WINDOW}, found {n}"),
            ));
        }
        o.window = c.window;
        o.threshold = match (c.threshold_deg, c.threshold) {
            (Some(_), Some(_)) => {
                return Err(error(
                    "threshold",
                    "give either `threshold` (rad) or `threshold_deg`, not both".into(),
                ))
            }
            (Some(deg), None) => deg.get().to_radians(),
            (None, Some(rad)) => rad.get(),
            (None, None) => DEFAULT_THRESHOLD_DEG.to_radians(),
        };
        if let Some(path) = c.models {
            let loader = loader.ok_or_else(|| {
                error(
                    "models",
                    "loading model files is not wired into this build yet; omit `models` \
                     to run with ε_exp = 0, or build the observer with a model loader"
                        .into(),
                )
            })?;
            // Relative to the manifest's directory, as every path of a manifest.
            let file = tact_framework::manifest::resolve_path(path);
            let models = loader(&file)
                .map_err(|e| error("models", format!("cannot load '{}': {e}", file.display())))?;
            o.models = models;
        }
        Ok(o)
    }

    fn error(&self, message: impl Into<String>) -> ObserverError {
        ObserverError::new(&self.name, message)
    }

    /// Resolves robot, joints, models and keys against the controller.
    fn resolve(&self, ctl: &Controller) -> Result<Resolved, ObserverError> {
        let robot_index = match &self.robot {
            Some(name) => ctl.robot_index(name).ok_or_else(|| {
                let known: Vec<&str> = ctl.robots.iter().map(|r| r.name.as_str()).collect();
                self.error(format!(
                    "no robot named '{name}'; robots: {}",
                    known.join(", ")
                ))
            })?,
            None if ctl.robots.is_empty() => return Err(self.error("the controller has no robot")),
            None => 0,
        };
        let robot = &ctl.robots[robot_index];
        let model = &robot.model;
        let bodies: Vec<usize> = match &self.joints {
            None => robot.reference_joints.clone(),
            Some(names) => names
                .iter()
                .map(|n| {
                    robot.joint(n).ok_or_else(|| {
                        self.error(format!("robot '{}' has no joint '{n}'", robot.name))
                    })
                })
                .collect::<Result<_, _>>()?,
        };
        for (j, _) in &self.models {
            if robot.joint(j).is_none() {
                return Err(self.error(format!(
                    "a model is given for joint '{j}', which robot '{}' lacks",
                    robot.name
                )));
            }
        }
        let mut joints = Vec::with_capacity(bodies.len());
        let mut longest = 0;
        for b in bodies {
            let joint = &model.joints[b];
            let jm = self
                .models
                .iter()
                .rev()
                .find(|(n, _)| *n == joint.name)
                .map_or(&self.default_model, |(_, m)| m);
            if jm.model.n_features() != jm.spec.len() {
                return Err(self.error(format!(
                    "joint '{}': the model reads {} features but its feature list has {}",
                    joint.name,
                    jm.model.n_features(),
                    jm.spec.len()
                )));
            }
            let (features, output_sign) = match &jm.mirror {
                None => (JointFeatures::resolve(&jm.spec, robot, b), 1.0),
                Some(m) => (
                    JointFeatures::resolve_signed(&jm.spec, robot, b, &|n| m.sign(n)),
                    m.sign(&joint.name),
                ),
            };
            let features =
                features.map_err(|e| self.error(format!("joint '{}': {e}", joint.name)))?;
            longest = longest.max(features.len());
            joints.push(JointState {
                name: joint.name.clone(),
                link: model.body_names[b].clone(),
                q_index: joint.q_index,
                lower: joint.lower,
                upper: joint.upper,
                depth: actuated_depth(model, b),
                features,
                model: Arc::clone(&jm.model),
                output_sign,
                filter: MedianFilter::new(self.window),
                residual_key: Self::residual_key(&robot.name, &joint.name),
                contact_key: Self::contact_key(&robot.name, &joint.name),
                error_key: Self::error_key(&robot.name, &joint.name),
                expected_key: Self::expected_key(&robot.name, &joint.name),
            });
        }
        let measured_gravity = joints
            .iter()
            .any(|j| j.features.needs_measured_gravity())
            .then(|| Data::new(model));
        let spare_names = [
            String::with_capacity(longest_name(joints.iter().map(|j| j.name.as_str()))),
            String::with_capacity(longest_name(joints.iter().map(|j| j.link.as_str()))),
        ];
        Ok(Resolved {
            robot: robot.name.clone(),
            robot_index,
            joints,
            features: vec![0.0; longest],
            report_key: Self::report_key(&robot.name),
            measured_gravity,
            spare_names,
        })
    }

    /// The observed robot, found again by name if the controller's robots were reordered.
    fn bound_robot<'c>(
        name: &str,
        res: &mut Resolved,
        robots: &'c [Robot],
    ) -> Result<&'c Robot, ObserverError> {
        if robots
            .get(res.robot_index)
            .is_none_or(|r| r.name != res.robot)
        {
            res.robot_index = robots
                .iter()
                .position(|r| r.name == res.robot)
                .ok_or_else(|| {
                    ObserverError::new(name, format!("robot '{}' was removed", res.robot))
                })?;
        }
        Ok(&robots[res.robot_index])
    }
}

/// Sets `slot` to `value`, reusing the `String` already there or else `spare`, where the
/// slot's `String` goes when it is emptied.
fn set_name(slot: &mut Option<String>, spare: &mut String, value: Option<&str>) {
    match value {
        Some(v) if slot.as_deref() != Some(v) => {
            let mut s = slot.take().unwrap_or_else(|| std::mem::take(spare));
            s.clear();
            s.push_str(v);
            *slot = Some(s);
        }
        Some(_) => {}
        None => {
            if let Some(s) = slot.take() {
                *spare = s;
            }
        }
    }
}

/// Length (bytes) of the longest of `names`.
fn longest_name<'a>(names: impl Iterator<Item = &'a str>) -> usize {
    names.map(str::len).max().unwrap_or(0)
}

impl Observer for ContactObserver {
    fn name(&self) -> &str {
        &self.name
    }

    fn type_name(&self) -> &'static str {
        Self::TYPE_NAME
    }

    fn reset(&mut self, ctl: &mut Controller) -> Result<(), ObserverError> {
        let mut res = self.resolve(ctl)?;
        // Start from a window of quiet samples: a contact needs the same ⌊n/2⌋ + 1
        // samples over the threshold right after a reset as at any other time, so a
        // start-up transient of a sample or two cannot flag one.
        for j in &mut res.joints {
            j.filter.prime(0.0);
        }
        let report = ContactReport {
            time: ctl.time,
            threshold: self.threshold,
            joints: res
                .joints
                .iter()
                .map(|j| JointContact {
                    name: j.name.clone(),
                    ..JointContact::default()
                })
                .collect(),
            isolated_link: None,
            isolated_joint: None,
            any: false,
        };
        for j in &res.joints {
            ctl.datastore.insert(j.residual_key.clone(), 0.0_f64);
            ctl.datastore.insert(j.contact_key.clone(), false);
            ctl.datastore.insert(j.error_key.clone(), 0.0_f64);
            ctl.datastore.insert(j.expected_key.clone(), 0.0_f64);
        }
        ctl.datastore.insert(res.report_key.clone(), report);
        self.resolved = Some(res);
        Ok(())
    }

    fn run(&mut self, ctl: &mut Controller) -> Result<(), ObserverError> {
        if self.resolved.is_none() {
            // Run without a reset (a hand-built pipeline): resolve and publish first.
            self.reset(ctl)?;
        }
        let threshold = self.threshold;
        let name = self.name.as_str();
        let Some(res) = self.resolved.as_mut() else {
            return Err(ObserverError::new(name, "not resolved"));
        };
        let robot = Self::bound_robot(name, res, &ctl.robots)?;
        // The report lives in the datastore and is updated in place; if a state replaced
        // or removed it, it is rebuilt (one allocation, then in place again).
        let mut report = match ctl.datastore.get_mut::<ContactReport>(&res.report_key) {
            Ok(r) if r.joints.len() == res.joints.len() => std::mem::take(r),
            _ => ContactReport {
                joints: res
                    .joints
                    .iter()
                    .map(|j| JointContact {
                        name: j.name.clone(),
                        ..JointContact::default()
                    })
                    .collect(),
                ..ContactReport::default()
            },
        };
        if let Some(data) = res.measured_gravity.as_mut() {
            let g = gravity(&robot.model, data, &robot.q_measured);
            for j in &mut res.joints {
                j.features.take_measured_gravity(g.as_slice());
            }
        }
        let mut isolated: Option<(usize, f64, usize)> = None;
        // A failure stops the loop but still puts the report back, so the datastore never
        // keeps the placeholder left by `take`.
        let mut failure: Option<String> = None;
        for (k, (j, out)) in res.joints.iter_mut().zip(&mut report.joints).enumerate() {
            let measured = robot.q_measured[j.q_index];
            // The interface sends the command clamped into the limits (`joint_targets`):
            // compare the measurement with what the servo was actually given.
            let commanded = robot.q[j.q_index].clamp(j.lower, j.upper);
            if !measured.is_finite() || !commanded.is_finite() {
                let (what, value) = if measured.is_finite() {
                    ("command", commanded)
                } else {
                    ("measurement", measured)
                };
                failure = Some(format!("joint '{}': non-finite {what} ({value})", j.name));
                break;
            }
            let error = commanded - measured;
            let n = j.features.len();
            j.features.advance(robot);
            j.features.fill(robot, &mut res.features[..n]);
            let expected = j.output_sign * j.model.predict(&res.features[..n]);
            if !expected.is_finite() {
                failure = Some(format!(
                    "joint '{}': the model predicted {expected}",
                    j.name
                ));
                break;
            }
            let residual = error - expected;
            let filtered = j.filter.push(residual);
            let contact = filtered.abs() > threshold;
            out.error = error;
            out.expected = expected;
            out.residual = residual;
            out.filtered = filtered;
            out.contact = contact;
            out.direction = if contact { filtered.signum() as i8 } else { 0 };
            out.intensity = filtered.abs();
            if contact {
                let deeper = match isolated {
                    None => true,
                    Some((d, i, _)) => j.depth > d || (j.depth == d && out.intensity > i),
                };
                if deeper {
                    isolated = Some((j.depth, out.intensity, k));
                }
            }
            publish(&mut ctl.datastore, &j.residual_key, filtered);
            publish(&mut ctl.datastore, &j.contact_key, contact);
            publish(&mut ctl.datastore, &j.error_key, error);
            publish(&mut ctl.datastore, &j.expected_key, expected);
        }
        report.time = ctl.time;
        report.threshold = threshold;
        report.any = isolated.is_some();
        let iso = isolated.map(|(_, _, k)| &res.joints[k]);
        let [spare_joint, spare_link] = &mut res.spare_names;
        set_name(
            &mut report.isolated_joint,
            spare_joint,
            iso.map(|j| j.name.as_str()),
        );
        set_name(
            &mut report.isolated_link,
            spare_link,
            iso.map(|j| j.link.as_str()),
        );
        match ctl.datastore.get_mut::<ContactReport>(&res.report_key) {
            Ok(slot) => *slot = report,
            Err(_) => {
                ctl.datastore.insert(res.report_key.clone(), report);
            }
        }
        match failure {
            Some(message) => Err(ObserverError::new(name, message)),
            None => Ok(()),
        }
    }
}

impl tact_framework::plugin::ObserverType for ContactObserver {
    const TYPE_NAME: &'static str = ContactObserver::TYPE_NAME;
    type Config = ContactObserverConfig;
    fn build(name: &str, config: ContactObserverConfig) -> Result<Self, ConfigError> {
        Self::from_typed(name, config, Some(crate::model_set::load_model_set))
    }
}

/// Registers this file's types.
pub(crate) fn register(r: &mut tact_framework::plugin::Registrar) {
    r.observer::<ContactObserver>();
}
