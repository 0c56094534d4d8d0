//! `tact observer train-contact`: expected-tracking-error models from free-motion logs.
//!
//! One model per motor type (SPEC §4): the rows of every training joint of a type are
//! pooled, and the model then serves every joint of the robot with that type (by default
//! left-side models serve right-side joints, as in the thesis).
//!
//! # Training rows: the observer's timing
//!
//! A log row `k` holds the command `q_d(k)` and the desired motion (`q̇_d`, `q̈_d`, `τ_d`)
//! computed by the QP step of cycle `k`, and the encoder reading `q(k)` taken at the start
//! of cycle `k`, i.e. the response to the command of cycle `k − 1`. The `ContactObserver`
//! (see `tact_contact_observer::observer`) computes in cycle `k`
//! `ε(k) = clamp(q_d(k − 1)) − q(k)` with features of the desired motion of cycle `k − 1`.
//! So training row `k ≥ 1` is: target `clamp(q_d[k − 1], lower, upper) − q[k]`, features
//! from log row `k − 1`; the online observer then predicts for exactly the rows it was
//! trained on.
//!
//! Memory features (`qdot_d_ema`, `qdot_d_dir`) are the recursion
//! [`tact_contact_observer::features::Quantity::advance`] over the log's `qdot_d` column,
//! from 0 at log row 0: after log row `k − 1` it holds what the observer holds in cycle
//! `k` (the observer takes in the initial, zero, desired velocity in cycle 0, which leaves
//! the state at 0). The friction states run
//! [`tact_contact_observer::features::friction_play_column`] over the `qdot_d` column and
//! the load: for `friction_play` the gravity at the measured configuration of row `k`
//! (taken in by the observer in cycle `k`), starting from that of row 0 (cycle 0); for
//! `friction_play_d` the `tau_d` column, starting from 0 (the desired torque before the
//! first QP step).
//!
//! # Mirroring
//!
//! The model set's `mirror_signs` (see `tact_contact_observer::model_set`) are derived
//! from the robot model ([`mirror_signs`]); a right joint whose left twin is a training
//! joint is served mirrored (unless `--no-mirror`), and its test rows are built the same
//! way: features read with the signs, the target multiplied by the joint's sign.
//!
//! # Outputs
//!
//! `--out DIR/NAME.json` is a `tact-contact-models` set file; beside it one
//! `NAME.<motor type>.json` (`tact-error-model`) per motor type and `NAME.report.json`
//! (cross-validation, training time and test figures).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{anyhow, bail, Context, Result};
use indicatif::{ProgressBar, ProgressStyle};
use serde::Serialize;
use tact_contact_observer::features::{
    actuated_children, actuated_parent, friction_play_column, Feature, FeatureError, FeatureSpec,
    JointRef, Quantity,
};
use tact_contact_observer::model::{
    count_over, metrics, select_top_features, BoostParams, BoostedTrees, Dataset, ErrorModel,
    FoldMetrics, RegressionTree, TreeParams,
};
use tact_contact_observer::model_set::Mirror;
use tact_framework::log::LogReader;
use tact_framework::model::{JointKind, Model};
use tact_framework::robot::find_robot_module;
use tact_framework::RootJoint;

/// Which model to train.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum ModelChoice {
    /// One CART regression tree (thesis Ch. 1).
    Tree,
    /// Gradient-boosted trees (thesis Ch. 2).
    Boosted,
}

impl ModelChoice {
    fn name(self) -> &'static str {
        match self {
            ModelChoice::Tree => "tree",
            ModelChoice::Boosted => "boosted",
        }
    }
}

/// What the boosted trees start from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum BaseChoice {
    /// The mean training error (XGBoost's `base_score`), as in the thesis.
    Constant,
    /// A least-squares linear model of the selected features; the trees fit its residual.
    Linear,
}

/// How cross-validation folds are drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum CvMode {
    /// Rows shuffled (seeded) and dealt into folds.
    Shuffled,
    /// Contiguous time blocks of every log.
    Blocked,
}

/// Arguments of `tact observer train-contact`.
#[derive(Debug, clap::Args)]
pub struct TrainArgs {
    /// Log directories of collision-free runs (`tact run --log DIR`), one or more.
    #[arg(long = "data", value_name = "LOG_DIR", num_args = 1.., required = true)]
    pub data: Vec<PathBuf>,
    /// The model-set file to write; the per-motor-type models go next to it.
    #[arg(long, value_name = "MODEL_SET.json")]
    pub out: PathBuf,
    /// Model type.
    #[arg(long, value_enum, default_value = "boosted")]
    pub model: ModelChoice,
    /// Training joints (comma-separated); default: every joint without a left twin, i.e.
    /// on Pepper the left side, the head and the legs (left models serve right joints).
    #[arg(long, value_delimiter = ',', num_args = 1..)]
    pub joints: Vec<String>,
    /// `auto`: the `--top` most important of the 9 neighbourhood features (q̇_d, q̈_d, τ_d of
    /// the joint, its parent and its child); `all`: all 9; `memory`, `memory-all`: the same
    /// with the joint's memory features `self.qdot_d_ema`, `self.qdot_d_dir` among the
    /// candidates (11); `lagged`: the 9 and the lagged loads `qddot_d_ema`, `tau_d_ema` of
    /// the joint, its parent and its child (15); `lagged-memory`: those and the joint's
    /// memory features (17); `gravity`: those and the measured-configuration gravity torques
    /// `tau_g_meas` of the joint, its parent and its child (20); `friction`: those and the
    /// joint's friction state over the measured load `self.friction_play` (21);
    /// `friction-desired`: the 20 and the friction state over the desired load
    /// `self.friction_play_d` (21); `lagged-all`, `lagged-memory-all`, `gravity-all`,
    /// `friction-all`, `friction-desired-all`: all of them, no selection; or a
    /// comma-separated list such as `self.qdot_d,parent.tau_d`.
    #[arg(long, default_value = "auto")]
    pub features: String,
    /// The candidate features of one motor type, in place of `--features` for it, written
    /// `TYPE=FEATURES` (e.g. `roll=gravity`); repeatable.
    #[arg(long = "type-features", value_name = "TYPE=FEATURES")]
    pub type_features: Vec<String>,
    /// Number of features kept by `--features auto`.
    #[arg(long, default_value_t = 6)]
    pub top: usize,
    /// Test logs (unseen motion): prints the NRMSE fit (%) per motor type, over every joint
    /// the model serves.
    #[arg(long = "test", value_name = "LOG_DIR", num_args = 1..)]
    pub test: Vec<PathBuf>,
    /// Cross-validation folds.
    #[arg(long, default_value_t = 4)]
    pub folds: usize,
    /// Contact threshold δ (degrees) the validation and test errors are counted against:
    /// the share of rows over it is the thesis' false-positive rate (§2.3.3).
    #[arg(long, default_value_t = 2.5)]
    pub delta: f64,
    /// Boosting rounds N.
    #[arg(long, default_value_t = 50)]
    pub trees: usize,
    /// What the boosted ensemble starts from (`--model boosted`): `constant`, the mean error;
    /// `linear`, a least-squares linear model of the selected features, so that the
    /// prediction keeps following speed, acceleration and load beyond the training range.
    #[arg(long, value_enum, default_value = "constant")]
    pub base: BaseChoice,
    /// Learning rate η.
    #[arg(long, default_value_t = 0.3)]
    pub learning_rate: f64,
    /// Maximum tree depth.
    #[arg(long, default_value_t = 8)]
    pub max_depth: usize,
    /// Minimum training rows per leaf (tree model).
    #[arg(long, default_value_t = 1)]
    pub min_leaf: usize,
    /// Seed of the fold shuffle.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Cross-validation folds: `shuffled` rows (as in the thesis), or `blocked`, fold f
    /// holding the f-th quarter (for k = 4) of every log in time, so that a held-out row
    /// has no near-identical neighbour sample in the training folds.
    #[arg(long, value_enum, default_value = "shuffled")]
    pub cv: CvMode,
    /// Robot instance in the logs (default: the first robot of the first log).
    #[arg(long, value_name = "NAME")]
    pub robot: Option<String>,
    /// Also write the training rows, one CSV per motor type, into this directory.
    #[arg(long, value_name = "DIR")]
    pub dump_rows: Option<PathBuf>,
    /// Serve right joints with the left model as is, without mirroring.
    #[arg(long)]
    pub no_mirror: bool,
    /// No progress bar.
    #[arg(long, short)]
    pub quiet: bool,
}

/// The motor type of a joint: Pepper's five types (`pepper_joint_motor_type`), else the
/// joint's side-free name (`LElbowRoll` and `RElbowRoll` share the type `ElbowRoll`), so
/// other robots get one model per left/right joint pair.
pub fn motor_type(module: &str, joint: &str) -> String {
    if module == "pepper" {
        if let Some(t) = tact_pepper::pepper_joint_motor_type(joint) {
            return t.to_string();
        }
    }
    side_free(joint).to_string()
}

/// `LElbowRoll` → `ElbowRoll` (a leading `L`/`R` followed by an upper-case letter).
fn side_free(joint: &str) -> &str {
    let mut chars = joint.chars();
    match (chars.next(), chars.next()) {
        (Some('L' | 'R'), Some(c)) if c.is_ascii_uppercase() => &joint[1..],
        _ => joint,
    }
}

/// The robot the logs are of: its instance name, module and model.
struct LoggedRobot {
    name: String,
    module: String,
    model: Model,
}

impl LoggedRobot {
    fn body(&self, joint: &str) -> Option<usize> {
        self.model.joints.iter().position(|j| j.name == joint)
    }

    fn is_actuated(&self, b: usize) -> bool {
        let j = &self.model.joints[b];
        !j.is_mimic() && !matches!(j.kind, JointKind::Root(_))
    }

    /// The joint a feature of `joint` (body `b`) reads, `None` for a missing neighbour.
    fn feature_joint(&self, b: usize, f: &Feature) -> Result<Option<String>> {
        let m = &self.model;
        Ok(match &f.joint {
            JointRef::This => Some(m.joints[b].name.clone()),
            JointRef::Parent => actuated_parent(m, b).map(|p| m.joints[p].name.clone()),
            JointRef::Child => actuated_children(m, b)
                .first()
                .map(|&c| m.joints[c].name.clone()),
            JointRef::Named(n) => {
                self.body(n)
                    .filter(|&nb| self.is_actuated(nb))
                    .ok_or_else(|| {
                        anyhow!(
                            "feature `{f}`: robot '{}' has no actuated joint '{n}'",
                            self.name
                        )
                    })?;
                Some(n.clone())
            }
        })
    }
}

/// Reads the robot of a log from its header (`metadata.robots`).
fn logged_robot(log: &LogReader, dir: &Path, wanted: Option<&str>) -> Result<LoggedRobot> {
    let robots = log
        .metadata()
        .and_then(|m| m.get("robots"))
        .and_then(|r| r.as_array())
        .ok_or_else(|| {
            anyhow!(
                "{}: the header has no `metadata.robots` (not a log of `tact run`?)",
                dir.display()
            )
        })?;
    let entry = match wanted {
        None => robots
            .first()
            .ok_or_else(|| anyhow!("{}: the log has no robot", dir.display()))?,
        Some(w) => robots
            .iter()
            .find(|r| r.get("name").and_then(|n| n.as_str()) == Some(w))
            .ok_or_else(|| anyhow!("{}: no robot named '{w}' in the log", dir.display()))?,
    };
    let field = |k: &str| {
        entry
            .get(k)
            .and_then(|v| v.as_str())
            .ok_or_else(|| anyhow!("{}: robot entry without `{k}`", dir.display()))
    };
    // The robot module's name (logs written before it was recorded: the model's name,
    // which is the module's for Pepper).
    let module = entry
        .get("module")
        .and_then(|v| v.as_str())
        .map_or_else(|| field("model"), Ok)?;
    let (name, root) = (field("name")?, field("root")?);
    let root: RootJoint = root
        .parse()
        .map_err(|_| anyhow!("{}: unknown root joint '{root}'", dir.display()))?;
    let m = find_robot_module(module).ok_or_else(|| {
        anyhow!(
            "{}: robot module '{module}' is not registered",
            dir.display()
        )
    })?;
    let model = m
        .model(root)
        .with_context(|| format!("cannot build the model of robot module '{module}'"))?;
    Ok(LoggedRobot {
        name: name.to_string(),
        module: module.to_string(),
        model,
    })
}

/// One log, read and checked.
struct RunLog {
    dir: PathBuf,
    log: LogReader,
}

fn open_logs(dirs: &[PathBuf]) -> Result<Vec<RunLog>> {
    dirs.iter()
        .map(|d| {
            if !d.exists() {
                bail!("log '{}' does not exist", d.display());
            }
            let log =
                LogReader::open(d).with_context(|| format!("cannot read log '{}'", d.display()))?;
            Ok(RunLog {
                dir: d.clone(),
                log,
            })
        })
        .collect()
}

/// A log column, or an error naming the log and the column.
fn column<'a>(run: &'a RunLog, name: &str) -> Result<&'a [f64]> {
    run.log.numbers(name).ok_or_else(|| {
        anyhow!(
            "log '{}' has no numeric column '{name}' (needed for training; `tact run --log` \
             writes it)",
            run.dir.display()
        )
    })
}

/// Training rows and where each came from.
struct Rows {
    /// The data set.
    data: Dataset,
    /// Per row: (run index, joint, log row), for `--dump-rows`.
    origin: Vec<(usize, String, usize)>,
    /// Rows left out for a non-finite value.
    skipped: usize,
}

/// The training rows of `joints` (all of one motor type) from `runs`; see the module docs.
/// The joints in `mirrored` are read through `mirror` (features and target signed).
fn build_rows(
    runs: &[RunLog],
    robot: &LoggedRobot,
    joints: &[String],
    spec: &FeatureSpec,
    mirror: &Mirror,
    mirrored: &[String],
) -> Result<Rows> {
    let mut features = Vec::new();
    let mut targets = Vec::new();
    let mut origin = Vec::new();
    let mut skipped = 0usize;
    for (ri, run) in runs.iter().enumerate() {
        // Gravity torques at the measured configurations, computed once per log if needed.
        let mut gravity: Option<Result<Vec<Vec<f64>>>> = None;
        for joint in joints {
            let b = robot
                .body(joint)
                .ok_or_else(|| anyhow!("robot '{}' has no joint '{joint}'", robot.name))?;
            let j = &robot.model.joints[b];
            let r = &robot.name;
            let q_d = column(run, &format!("{r}.q_d.{joint}"))?;
            let q = column(run, &format!("{r}.q.{joint}"))?;
            let flip = mirrored.contains(joint);
            let sign_of = |n: &str| if flip { mirror.sign(n) } else { 1.0 };
            let cols = spec
                .features
                .iter()
                .map(|f| {
                    robot.feature_joint(b, f)?.map_or(Ok(None), |n| {
                        let nj = &robot.model.joints[robot.body(&n).expect("a joint")];
                        let s = sign_of(&n);
                        // Row k − 1 of a feature holds what the observer holds in cycle k:
                        // the gravity at the configuration measured in cycle k.
                        let mut gravity_load = || -> Result<(Vec<f64>, f64)> {
                            let g = gravity.get_or_insert_with(|| measured_gravity(run, robot));
                            let g = g.as_ref().map_err(|e| anyhow!("{e:#}"))?;
                            let at = |k: usize| s * g[k.min(g.len() - 1)][nj.v_index];
                            Ok(((1..=g.len()).map(at).collect(), at(0)))
                        };
                        if f.quantity == Quantity::TauGMeas {
                            return Ok(Some(gravity_load()?.0));
                        }
                        if f.quantity.is_friction() {
                            // The load of cycle 0, taken in before the first row: the measured
                            // one, or a desired torque of 0 (nothing solved yet).
                            let (load, before) = if f.quantity == Quantity::FrictionPlay {
                                gravity_load()?
                            } else {
                                let c = column(run, &format!("{r}.tau_d.{n}"))?;
                                (c.iter().map(|x| s * x).collect(), 0.0)
                            };
                            let c = column(run, &format!("{r}.qdot_d.{n}"))?;
                            let v: Vec<f64> = c.iter().map(|x| s * x).collect();
                            return friction_play_column(&v, &load, before, nj.effort_limit)
                                .map(Some)
                                .ok_or_else(|| {
                                    anyhow!(FeatureError::NoEffort {
                                        feature: f.to_string(),
                                        robot: robot.name.clone(),
                                        joint: n.clone(),
                                    })
                                });
                        }
                        let c = column(run, &format!("{r}.{}.{n}", f.quantity.source().suffix()))?;
                        Ok(Some(feature_column(f, c, s)))
                    })
                })
                .collect::<Result<Vec<_>>>()?;
            let out_sign = sign_of(joint);
            for k in 1..q.len() {
                let target = out_sign * (q_d[k - 1].clamp(j.lower, j.upper) - q[k]);
                let x: Vec<f64> = cols
                    .iter()
                    .map(|c| c.as_ref().map_or(0.0, |c| c[k - 1]))
                    .collect();
                if !target.is_finite() || x.iter().any(|v| !v.is_finite()) {
                    skipped += 1;
                    continue;
                }
                features.push(x);
                targets.push(target);
                origin.push((ri, joint.clone(), k));
            }
        }
    }
    if features.is_empty() {
        bail!("no training row for joints {joints:?}");
    }
    let data = Dataset::new(features, targets, spec.names())?;
    Ok(Rows {
        data,
        origin,
        skipped,
    })
}

/// The gravity torques (one per velocity coordinate) at each log row's measured
/// configuration, `g(q_measured[k])` in row `k`. The observer computes row `k`'s in cycle
/// `k`, so a feature read at row `k − 1` (the desired-motion convention, see the module
/// docs) takes row `k`'s.
///
/// The root joint stays at its neutral pose: gravity is the same for every pose of a fixed
/// or planar base (a turn about the vertical and a shift in the floor plane); a free-flying
/// base's tilt is not in the training logs, so a free-flyer robot is refused.
fn measured_gravity(run: &RunLog, robot: &LoggedRobot) -> Result<Vec<Vec<f64>>> {
    let model = &robot.model;
    if model
        .joints
        .iter()
        .any(|j| matches!(j.kind, JointKind::Root(RootJoint::FreeFlyer)))
    {
        bail!(
            "robot '{}' has a free-flying base, whose tilt changes the gravity torques: the \
             `tau_g_meas` features are for fixed or planar bases (choose other --features)",
            robot.name
        );
    }
    let cols = model
        .joints
        .iter()
        .enumerate()
        .filter(|&(b, j)| robot.is_actuated(b) && j.nq == 1)
        .map(|(_, j)| {
            Ok((
                j.q_index,
                column(run, &format!("{}.q.{}", robot.name, j.name))?,
            ))
        })
        .collect::<Result<Vec<_>>>()?;
    let mut data = tact_framework::dynamics::Data::new(model);
    let mut q = model.neutral();
    let n = run.log.len();
    let mut rows = Vec::with_capacity(n);
    for k in 0..n {
        for (i, c) in &cols {
            q[*i] = c[k];
        }
        rows.push(
            tact_framework::dynamics::gravity(model, &mut data, &q)
                .as_slice()
                .to_vec(),
        );
    }
    Ok(rows)
}

/// The values feature `f` takes after each log row, from its source column `c` read with
/// `sign`: the signed column itself, or for a memory quantity the recursion over it (the
/// same operations, in the same order, as `JointFeatures::advance`).
fn feature_column(f: &Feature, c: &[f64], sign: f64) -> Vec<f64> {
    let q = f.quantity;
    if !q.has_memory() {
        return c.iter().map(|v| sign * v).collect();
    }
    let mut state = 0.0;
    c.iter()
        .map(|v| {
            state = q.advance(state, sign * v);
            state
        })
        .collect()
}

/// The sign of every actuated 1-DoF joint's coordinate under the reflection about the
/// sagittal (x–z) plane, −1 entries only (see `tact_contact_observer::model_set`).
pub fn mirror_signs(model: &Model) -> Mirror {
    // Joint axes in the world at the zero configuration: the placements' rotations
    // composed along the chain.
    let n = model.nbodies();
    let mut rot = vec![nalgebra::Matrix3::<f64>::identity(); n];
    for b in 0..n {
        let p = model.parents[b];
        let parent = if p == usize::MAX {
            nalgebra::Matrix3::identity()
        } else {
            rot[p]
        };
        rot[b] = parent * model.placements[b].rotation;
    }
    let axis = |b: usize| match model.joints[b].kind {
        JointKind::Revolute { axis } | JointKind::Prismatic { axis } => Some(rot[b] * axis),
        JointKind::Root(_) => None,
    };
    // The image of a rotation axis (a pseudo-vector) under y ↦ −y.
    let reflect = |a: nalgebra::Vector3<f64>| nalgebra::Vector3::new(-a.x, a.y, -a.z);
    let axis_sign = |b: usize, twin: usize| match (axis(b), axis(twin)) {
        (Some(a), Some(t)) if a.dot(&reflect(t)) < -0.5 => -1.0,
        _ => 1.0,
    };
    let close = |a: f64, b: f64| (a - b).abs() < 1e-6;
    let mut flipped = Vec::new();
    for (b, j) in model.joints.iter().enumerate() {
        if j.nv != 1 || j.is_mimic() {
            continue;
        }
        let name = j.name.as_str();
        let side_free_name = side_free(name);
        let sign = if name.starts_with('R') && side_free_name != name {
            let Some(twin) = model
                .joints
                .iter()
                .position(|t| t.name == format!("L{side_free_name}"))
            else {
                continue;
            };
            let t = &model.joints[twin];
            let same = close(j.lower, t.lower) && close(j.upper, t.upper);
            let opposite = close(j.lower, -t.upper) && close(j.upper, -t.lower);
            match (same, opposite) {
                (true, false) => 1.0,
                (false, true) => -1.0,
                _ => axis_sign(b, twin),
            }
        } else if side_free_name == name {
            axis_sign(b, b)
        } else {
            // A left joint: the reference side.
            1.0
        };
        if sign < 0.0 {
            flipped.push(name.to_string());
        }
    }
    Mirror::new(&flipped)
}

/// `100 (1 − ‖y − ŷ‖ / ‖y − ȳ‖)`: MATLAB's NRMSE goodness of fit, in percent.
pub fn nrmse_fit(predictions: &[f64], targets: &[f64]) -> f64 {
    let n = targets.len().max(1) as f64;
    let mean = targets.iter().sum::<f64>() / n;
    let err: f64 = predictions
        .iter()
        .zip(targets)
        .map(|(p, y)| (y - p).powi(2))
        .sum::<f64>()
        .sqrt();
    let spread: f64 = targets
        .iter()
        .map(|y| (y - mean).powi(2))
        .sum::<f64>()
        .sqrt();
    if spread == 0.0 {
        return if err == 0.0 { 100.0 } else { f64::NEG_INFINITY };
    }
    100.0 * (1.0 - err / spread)
}

/// A trained model of either kind.
enum Trained {
    Tree(RegressionTree),
    Boosted(BoostedTrees),
}

impl Trained {
    fn fit(kind: ModelChoice, data: &Dataset, args: &TrainArgs) -> Result<Trained> {
        Ok(match kind {
            ModelChoice::Tree => Trained::Tree(RegressionTree::fit(
                data,
                &TreeParams {
                    max_depth: args.max_depth,
                    min_samples_leaf: args.min_leaf,
                },
            )?),
            ModelChoice::Boosted => Trained::Boosted(BoostedTrees::fit(
                data,
                &BoostParams {
                    n_trees: args.trees,
                    learning_rate: args.learning_rate,
                    max_depth: args.max_depth,
                    linear_base: args.base == BaseChoice::Linear,
                    ..BoostParams::default()
                },
            )?),
        })
    }

    fn importance(&self) -> Vec<f64> {
        match self {
            Trained::Tree(m) => m.feature_importance(),
            Trained::Boosted(m) => m.feature_importance(),
        }
    }

    fn model(&self) -> &dyn ErrorModel {
        match self {
            Trained::Tree(m) => m,
            Trained::Boosted(m) => m,
        }
    }

    fn save(&self, path: &Path) -> Result<()> {
        match self {
            Trained::Tree(m) => m.save(path)?,
            Trained::Boosted(m) => m.save(path)?,
        }
        Ok(())
    }
}

/// One cross-validation fold's figures.
#[derive(Debug, Serialize)]
struct FoldReport {
    rmse_rad: f64,
    max_error_rad: f64,
    /// Held-out rows whose error exceeds δ.
    over_delta: usize,
    /// Their share of the fold's rows.
    over_delta_rate: f64,
}

/// What was learned for one motor type (written to `NAME.report.json`).
#[derive(Debug, Serialize)]
struct TypeReport {
    motor_type: String,
    file: String,
    training_joints: Vec<String>,
    served_joints: Vec<String>,
    rows: usize,
    features: Vec<String>,
    importance: Vec<(String, f64)>,
    folds: Vec<FoldReport>,
    cv_rmse_rad: f64,
    cv_max_error_rad: f64,
    /// Share of all held-out rows whose error exceeds δ (the thesis' false-positive rate).
    cv_over_delta_rate: f64,
    target_rms_rad: f64,
    training_nrmse_fit_percent: f64,
    training_time_s: f64,
    test_rows: Option<usize>,
    test_rmse_rad: Option<f64>,
    test_nrmse_fit_percent: Option<f64>,
    /// Share of the test rows whose unfiltered error exceeds δ.
    test_over_delta_rate: Option<f64>,
}

/// The whole training run's report.
#[derive(Debug, Serialize)]
struct Report {
    model: &'static str,
    data: Vec<String>,
    test: Vec<String>,
    motor_types: Vec<TypeReport>,
    test_nrmse_fit_percent: Option<f64>,
    /// The threshold δ (degrees) the `*_over_delta_rate` figures count against.
    delta_deg: f64,
    /// Share of all validation rows over δ, every motor type together.
    cv_over_delta_rate: f64,
    /// Share of all test rows over δ (unfiltered), every motor type together.
    test_over_delta_rate: Option<f64>,
}

/// The set file (`tact-contact-models`, read by `model_set::load_model_set`).
#[derive(Serialize)]
struct SetFile {
    format: &'static str,
    version: u32,
    #[serde(skip_serializing_if = "BTreeMap::is_empty")]
    mirror_signs: BTreeMap<String, f64>,
    models: Vec<SetEntry>,
}

#[derive(Serialize)]
struct SetEntry {
    file: String,
    features: Vec<String>,
    joints: Vec<String>,
    #[serde(skip_serializing_if = "Vec::is_empty")]
    mirrored: Vec<String>,
}

/// The 9 neighbourhood features, the lagged loads, then the memory features.
fn lagged_memory() -> FeatureSpec {
    FeatureSpec::neighbourhood().with_lagged().with_memory()
}

/// The `gravity` candidates and the joint's friction state over the measured load.
fn friction() -> FeatureSpec {
    lagged_memory().with_measured_gravity().with_friction()
}

/// The `gravity` candidates and the joint's friction state over the desired load.
fn desired_friction() -> FeatureSpec {
    lagged_memory()
        .with_measured_gravity()
        .with_desired_friction()
}

/// The `--type-features` overrides (`TYPE=FEATURES`), by motor type; each type must be one
/// of `by_type`'s and appear once.
fn type_candidates(
    given: &[String],
    by_type: &BTreeMap<String, Vec<String>>,
) -> Result<BTreeMap<String, (FeatureSpec, bool)>> {
    let mut out = BTreeMap::new();
    for g in given {
        let Some((mtype, features)) = g.split_once('=') else {
            bail!("--type-features `{g}`: expected TYPE=FEATURES, e.g. roll=gravity");
        };
        let mtype = mtype.trim();
        if !by_type.contains_key(mtype) {
            bail!(
                "--type-features `{g}`: no motor type '{mtype}' among the training joints' \
                 (types: {})",
                by_type.keys().cloned().collect::<Vec<_>>().join(", ")
            );
        }
        let c = candidate_features(features.trim())
            .with_context(|| format!("--type-features `{g}`"))?;
        if out.insert(mtype.to_string(), c).is_some() {
            bail!("--type-features: motor type '{mtype}' is given twice");
        }
    }
    Ok(out)
}

/// The candidate features and whether to keep only the most important ones.
fn candidate_features(text: &str) -> Result<(FeatureSpec, bool)> {
    match text {
        "auto" => Ok((FeatureSpec::neighbourhood(), true)),
        "all" => Ok((FeatureSpec::neighbourhood(), false)),
        "memory" => Ok((FeatureSpec::neighbourhood_with_memory(), true)),
        "memory-all" => Ok((FeatureSpec::neighbourhood_with_memory(), false)),
        "lagged" => Ok((FeatureSpec::neighbourhood().with_lagged(), true)),
        "lagged-all" => Ok((FeatureSpec::neighbourhood().with_lagged(), false)),
        "lagged-memory" => Ok((lagged_memory(), true)),
        "lagged-memory-all" => Ok((lagged_memory(), false)),
        "gravity" => Ok((lagged_memory().with_measured_gravity(), true)),
        "gravity-all" => Ok((lagged_memory().with_measured_gravity(), false)),
        "friction" => Ok((friction(), true)),
        "friction-all" => Ok((friction(), false)),
        "friction-desired" => Ok((desired_friction(), true)),
        "friction-desired-all" => Ok((desired_friction(), false)),
        list => {
            let names: Vec<&str> = list.split(',').map(str::trim).collect();
            let spec = FeatureSpec::parse(&names)
                .map_err(|e| anyhow!("--features: {e} (or give `auto` or `all`)"))?;
            Ok((spec, false))
        }
    }
}

/// Runs `tact observer train-contact`.
pub fn run(args: TrainArgs) -> Result<()> {
    if args.folds < 2 {
        bail!("--folds must be at least 2");
    }
    if !(args.delta.is_finite() && args.delta > 0.0) {
        bail!(
            "--delta must be a positive number of degrees, got {}",
            args.delta
        );
    }
    let runs = open_logs(&args.data)?;
    let tests = open_logs(&args.test)?;
    let robot = logged_robot(&runs[0].log, &runs[0].dir, args.robot.as_deref())?;
    for run in runs.iter().chain(&tests).skip(1) {
        let other = logged_robot(&run.log, &run.dir, Some(&robot.name))?;
        if other.module != robot.module {
            bail!(
                "log '{}' is of robot module '{}', the first log of '{}'",
                run.dir.display(),
                other.module,
                robot.module
            );
        }
    }
    if args.model == ModelChoice::Tree && args.base == BaseChoice::Linear {
        bail!("--base linear is for --model boosted (a \"tree\" model has no base)");
    }
    let default_candidates = candidate_features(&args.features)?;
    let mirror = mirror_signs(&robot.model);
    let actuated: Vec<String> = robot
        .model
        .actuated_joints()
        .filter(|j| j.nq == 1)
        .map(|j| j.name.clone())
        .collect();
    let training: Vec<String> = if args.joints.is_empty() {
        // A right-side joint whose left twin exists is served by the left model.
        actuated
            .iter()
            .filter(|j| {
                !(j.starts_with('R')
                    && side_free(j) != j.as_str()
                    && actuated.contains(&format!("L{}", side_free(j))))
            })
            .cloned()
            .collect()
    } else {
        for j in &args.joints {
            if !actuated.contains(j) {
                bail!(
                    "--joints: robot '{}' has no actuated joint '{j}' (joints: {})",
                    robot.name,
                    actuated.join(", ")
                );
            }
        }
        args.joints.clone()
    };
    // Motor type → training joints, in the robot's joint order.
    let mut by_type: BTreeMap<String, Vec<String>> = BTreeMap::new();
    for j in &actuated {
        if training.contains(j) {
            by_type
                .entry(motor_type(&robot.module, j))
                .or_default()
                .push(j.clone());
        }
    }
    let out_dir = args
        .out
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."))
        .to_path_buf();
    std::fs::create_dir_all(&out_dir)
        .with_context(|| format!("cannot create '{}'", out_dir.display()))?;
    let stem = args
        .out
        .file_stem()
        .and_then(|s| s.to_str())
        .ok_or_else(|| anyhow!("--out must name a file, e.g. models/boosted.json"))?
        .to_string();
    if let Some(d) = &args.dump_rows {
        std::fs::create_dir_all(d).with_context(|| format!("cannot create '{}'", d.display()))?;
    }

    let overrides = type_candidates(&args.type_features, &by_type)?;
    // Per type: the folds, the final fit and, with selection, the first fit.
    let total_fits: u64 = by_type
        .keys()
        .map(|t| {
            let select = overrides.get(t).unwrap_or(&default_candidates).1;
            args.folds as u64 + 1 + u64::from(select)
        })
        .sum();
    let bar = if args.quiet {
        ProgressBar::hidden()
    } else {
        let bar = ProgressBar::new(total_fits);
        bar.set_style(
            ProgressStyle::with_template(
                "{spinner} [{elapsed_precise}] {bar:30} {pos}/{len} fits {msg}",
            )
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
        );
        bar
    };
    say(
        &bar,
        format!(
            "training {} models for robot '{}' ({}) on {} log(s): {} motor type(s)",
            args.model.name(),
            robot.name,
            robot.module,
            runs.len(),
            by_type.len()
        ),
    );

    let mut reports = Vec::new();
    let mut entries = Vec::new();
    let (mut all_pred, mut all_test) = (Vec::new(), Vec::new());
    let (mut all_cv_over, mut all_cv_rows, mut all_test_over) = (0usize, 0usize, 0usize);
    let delta = args.delta.to_radians();
    for (mtype, joints) in &by_type {
        bar.set_message(mtype.clone());
        let (candidates, select) = overrides.get(mtype).unwrap_or(&default_candidates);
        let select = *select;
        let served: Vec<String> = actuated
            .iter()
            .filter(|j| motor_type(&robot.module, j) == *mtype)
            .cloned()
            .collect();
        // A right joint whose left twin is a training joint is served (and, if it is a
        // training joint too, trained) through the mirror image: the left model's frame.
        let mirrored: Vec<String> = if args.no_mirror {
            Vec::new()
        } else {
            served
                .iter()
                .filter(|j| {
                    j.starts_with('R')
                        && side_free(j) != j.as_str()
                        && joints.contains(&format!("L{}", side_free(j)))
                })
                .cloned()
                .collect()
        };
        let Rows {
            data: full,
            origin,
            skipped,
        } = build_rows(&runs, &robot, joints, candidates, &mirror, &mirrored)
            .with_context(|| format!("motor type '{mtype}'"))?;
        if args.folds > full.n_rows() {
            bail!(
                "motor type '{mtype}': {} rows, fewer than the {} folds",
                full.n_rows(),
                args.folds
            );
        }
        let started = Instant::now();
        let (data, spec) = if select {
            let first = Trained::fit(args.model, &full, &args)?;
            bar.inc(1);
            let mut cols = select_top_features(&first.importance(), args.top);
            // A feature no split uses carries no information: drop it.
            let imp = first.importance();
            cols.retain(|&c| imp[c] > 0.0);
            if cols.is_empty() {
                cols.push(0);
            }
            let spec = FeatureSpec::new(
                cols.iter()
                    .map(|&c| candidates.features[c].clone())
                    .collect(),
            );
            (full.select_features(&cols), spec)
        } else {
            (full.clone(), candidates.clone())
        };
        let mut fit_fold = |train: &Dataset| {
            let m = Trained::fit(args.model, train, &args).map_err(|e| {
                tact_contact_observer::model::ModelError::InvalidParameter(e.to_string())
            })?;
            bar.inc(1);
            Ok(TrainedModel(m))
        };
        let folds = match args.cv {
            CvMode::Shuffled => data.k_fold(args.folds, args.seed, delta, fit_fold)?,
            CvMode::Blocked => {
                let lens: Vec<usize> = runs.iter().map(|r| r.log.len()).collect();
                blocked_k_fold(&data, &origin, &lens, args.folds, delta, &mut fit_fold)?
            }
        };
        let fit_start = Instant::now();
        let model = Trained::fit(args.model, &data, &args)?;
        let fit_time = fit_start.elapsed().as_secs_f64();
        let total_time = started.elapsed().as_secs_f64();
        bar.inc(1);
        let file = format!("{stem}.{mtype}.json");
        model
            .save(&out_dir.join(&file))
            .with_context(|| format!("cannot write '{}'", out_dir.join(&file).display()))?;
        if let Some(d) = &args.dump_rows {
            dump_rows(&d.join(format!("{mtype}.csv")), &runs, &full, &origin)?;
        }

        let imp = model.importance();
        let total_imp: f64 = imp.iter().sum::<f64>().max(f64::MIN_POSITIVE);
        let cv_rmse = (folds
            .iter()
            .map(|f| f.rmse * f.rmse * f.n_test as f64)
            .sum::<f64>()
            / data.n_rows() as f64)
            .sqrt();
        let cv_max = folds.iter().map(|f| f.max_error).fold(0.0, f64::max);
        let cv_over: usize = folds.iter().map(|f| f.over_delta).sum();
        let cv_over_rate = cv_over as f64 / data.n_rows() as f64;
        all_cv_over += cv_over;
        all_cv_rows += data.n_rows();
        let target_rms =
            (data.targets.iter().map(|y| y * y).sum::<f64>() / data.n_rows() as f64).sqrt();
        // The fit on the training rows themselves (the thesis' "estimation dataset" figure).
        let train_pred: Vec<f64> = data
            .features
            .iter()
            .map(|x| model.model().predict(x))
            .collect();
        let train_fit = nrmse_fit(&train_pred, &data.targets);
        let mut lines = vec![format!(
            "{mtype}: joints {}; {} rows{}; features {}",
            joints.join(", "),
            data.n_rows(),
            if skipped > 0 {
                format!(" ({skipped} non-finite skipped)")
            } else {
                String::new()
            },
            spec.names().join(", ")
        )];
        for f in &folds {
            lines.push(format!(
                "  fold {}: RMSE {:.3}° ({:.2e} rad), max error {:.3}°, {} over δ ({:.3} %)  [{} train / {} test rows]",
                f.fold + 1,
                f.rmse.to_degrees(),
                f.rmse,
                f.max_error.to_degrees(),
                f.over_delta,
                100.0 * f.over_delta_rate(),
                f.n_train,
                f.n_test
            ));
        }
        lines.push(format!(
            "  CV RMSE {:.3}°, max error {:.3}°, over δ {:.3} % (target RMS {:.3}°); training-set NRMSE fit {:.2} %; training time {:.2} s (final fit {:.2} s)",
            cv_rmse.to_degrees(),
            cv_max.to_degrees(),
            100.0 * cv_over_rate,
            target_rms.to_degrees(),
            train_fit,
            total_time,
            fit_time
        ));
        let mut report = TypeReport {
            motor_type: mtype.clone(),
            file: file.clone(),
            training_joints: joints.clone(),
            served_joints: served.clone(),
            rows: data.n_rows(),
            features: spec.names(),
            importance: spec
                .names()
                .into_iter()
                .zip(imp.iter().map(|v| v / total_imp))
                .collect(),
            folds: folds
                .iter()
                .map(|f| FoldReport {
                    rmse_rad: f.rmse,
                    max_error_rad: f.max_error,
                    over_delta: f.over_delta,
                    over_delta_rate: f.over_delta_rate(),
                })
                .collect(),
            cv_rmse_rad: cv_rmse,
            cv_max_error_rad: cv_max,
            cv_over_delta_rate: cv_over_rate,
            target_rms_rad: target_rms,
            training_nrmse_fit_percent: train_fit,
            training_time_s: total_time,
            test_rows: None,
            test_rmse_rad: None,
            test_nrmse_fit_percent: None,
            test_over_delta_rate: None,
        };
        if !tests.is_empty() {
            let test = build_rows(&tests, &robot, &served, &spec, &mirror, &mirrored)
                .with_context(|| format!("test logs, motor type '{mtype}'"))?
                .data;
            let pred: Vec<f64> = test
                .features
                .iter()
                .map(|x| model.model().predict(x))
                .collect();
            let fit = nrmse_fit(&pred, &test.targets);
            let m = metrics(&pred, &test.targets);
            let over = count_over(&pred, &test.targets, delta);
            let over_rate = over as f64 / test.n_rows().max(1) as f64;
            lines.push(format!(
                "  test: {} rows, RMSE {:.3}°, NRMSE fit {:.2} %, over δ {:.3} % (unfiltered)",
                test.n_rows(),
                m.rmse.to_degrees(),
                fit,
                100.0 * over_rate
            ));
            report.test_rows = Some(test.n_rows());
            report.test_rmse_rad = Some(m.rmse);
            report.test_nrmse_fit_percent = Some(fit);
            report.test_over_delta_rate = Some(over_rate);
            all_test_over += over;
            all_pred.extend(pred);
            all_test.extend(test.targets);
        }
        for l in lines {
            say(&bar, l);
        }
        entries.push(SetEntry {
            file,
            features: spec.names(),
            joints: served,
            mirrored,
        });
        reports.push(report);
    }
    bar.finish_and_clear();

    let cv_over_delta_rate = all_cv_over as f64 / all_cv_rows.max(1) as f64;
    println!(
        "validation rows over δ = {}° over all motor types: {all_cv_over} of {all_cv_rows} ({:.3} %)",
        args.delta,
        100.0 * cv_over_delta_rate
    );
    let overall = (!all_test.is_empty()).then(|| nrmse_fit(&all_pred, &all_test));
    let test_over_delta_rate =
        (!all_test.is_empty()).then(|| all_test_over as f64 / all_test.len() as f64);
    if let (Some(fit), Some(over)) = (overall, test_over_delta_rate) {
        println!(
            "test NRMSE fit over all motor types: {fit:.2} %; rows over δ (unfiltered): {all_test_over} of {} ({:.3} %)",
            all_test.len(),
            100.0 * over
        );
    }
    let any_mirrored = entries.iter().any(|e| !e.mirrored.is_empty());
    let set = SetFile {
        format: "tact-contact-models",
        version: 1,
        mirror_signs: if any_mirrored {
            mirror.flipped().map(|j| (j.to_string(), -1.0)).collect()
        } else {
            BTreeMap::new()
        },
        models: entries,
    };
    std::fs::write(&args.out, serde_json::to_string_pretty(&set)? + "\n")
        .with_context(|| format!("cannot write '{}'", args.out.display()))?;
    let report = Report {
        model: args.model.name(),
        data: args.data.iter().map(|d| d.display().to_string()).collect(),
        test: args.test.iter().map(|d| d.display().to_string()).collect(),
        motor_types: reports,
        test_nrmse_fit_percent: overall,
        delta_deg: args.delta,
        cv_over_delta_rate,
        test_over_delta_rate,
    };
    let report_path = out_dir.join(format!("{stem}.report.json"));
    std::fs::write(&report_path, serde_json::to_string_pretty(&report)? + "\n")
        .with_context(|| format!("cannot write '{}'", report_path.display()))?;
    println!(
        "wrote {} ({} models) and {}",
        args.out.display(),
        by_type.len(),
        report_path.display()
    );
    Ok(())
}

/// Prints a line above the progress bar (`ProgressBar::println` drops it when the bar is
/// hidden, e.g. without a terminal).
fn say(bar: &ProgressBar, line: String) {
    bar.suspend(|| println!("{line}"));
}

/// k-fold cross-validation on time blocks: row `k` of a log of `n` rows goes to fold
/// `⌊(k − 1) k_folds / (n − 1)⌋`, the same time block for every joint.
fn blocked_k_fold(
    data: &Dataset,
    origin: &[(usize, String, usize)],
    log_lens: &[usize],
    k_folds: usize,
    delta: f64,
    fit: &mut dyn FnMut(&Dataset) -> tact_contact_observer::model::Result<TrainedModel>,
) -> Result<Vec<FoldMetrics>> {
    let fold_of = |&(run, _, k): &(usize, String, usize)| {
        let n = log_lens[run].saturating_sub(1).max(1);
        ((k - 1) * k_folds / n).min(k_folds - 1)
    };
    let mut out = Vec::with_capacity(k_folds);
    for fold in 0..k_folds {
        let (test, train): (Vec<usize>, Vec<usize>) =
            (0..data.n_rows()).partition(|&i| fold_of(&origin[i]) == fold);
        if test.is_empty() || train.is_empty() {
            bail!("blocked cross-validation: fold {} is empty", fold + 1);
        }
        let model = fit(&data.subset(&train))?;
        out.push(FoldMetrics::score(
            fold,
            train.len(),
            &model,
            &data.subset(&test),
            delta,
        ));
    }
    Ok(out)
}

/// A trained model as an [`ErrorModel`], for `Dataset::k_fold`.
struct TrainedModel(Trained);

impl ErrorModel for TrainedModel {
    fn n_features(&self) -> usize {
        self.0.model().n_features()
    }

    fn predict(&self, features: &[f64]) -> f64 {
        self.0.model().predict(features)
    }
}

/// Writes the training rows: log, joint, log row, target, then every feature.
fn dump_rows(
    path: &Path,
    runs: &[RunLog],
    data: &Dataset,
    origin: &[(usize, String, usize)],
) -> Result<()> {
    use std::fmt::Write as _;
    let mut s = format!("log,joint,row,target,{}\n", data.feature_names.join(","));
    for ((x, y), (ri, joint, k)) in data.features.iter().zip(&data.targets).zip(origin) {
        let _ = write!(s, "{},{joint},{k},{y:e}", runs[*ri].dir.display());
        for v in x {
            let _ = write!(s, ",{v:e}");
        }
        s.push('\n');
    }
    std::fs::write(path, s).with_context(|| format!("cannot write '{}'", path.display()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nrmse_fit_is_100_for_a_perfect_model_and_0_for_the_mean() {
        let y = [1.0, -2.0, 0.5, 3.0];
        assert_eq!(nrmse_fit(&y, &y), 100.0);
        let mean = y.iter().sum::<f64>() / 4.0;
        assert!(nrmse_fit(&[mean; 4], &y).abs() < 1e-12);
        // Predicting zero for targets of mean 0: ‖y‖ / ‖y‖ = 1, fit 0 %.
        assert!(nrmse_fit(&[0.0; 2], &[1.0, -1.0]).abs() < 1e-12);
        // Half the error everywhere: fit 50 %.
        assert!((nrmse_fit(&[0.5, -0.5], &[1.0, -1.0]) - 50.0).abs() < 1e-12);
    }

    #[test]
    fn blocked_folds_are_time_quarters_of_every_log() {
        // Two logs of 9 rows (8 training rows each, k = 1..=8), one joint each; target = k.
        let mut origin = Vec::new();
        let (mut x, mut y) = (Vec::new(), Vec::new());
        for run in 0..2 {
            for k in 1..=8usize {
                origin.push((run, "J".to_string(), k));
                x.push(vec![k as f64]);
                y.push(k as f64);
            }
        }
        let data = Dataset::with_default_names(x, y).unwrap();
        let mut seen = Vec::new();
        let mut fit = |train: &Dataset| {
            seen.push(train.targets.clone());
            // A model that always predicts 0: the fold RMSE is then the RMS of its targets.
            Ok(TrainedModel(Trained::Tree(
                RegressionTree::fit(
                    &Dataset::with_default_names(vec![vec![0.0]], vec![0.0]).unwrap(),
                    &TreeParams::default(),
                )
                .unwrap(),
            )))
        };
        let folds = blocked_k_fold(&data, &origin, &[9, 9], 4, 1.5, &mut fit).unwrap();
        assert_eq!(folds.len(), 4);
        // Fold f holds k ∈ {2f + 1, 2f + 2} of both logs: 4 test rows, 12 training rows.
        for (f, m) in folds.iter().enumerate() {
            assert_eq!((m.n_test, m.n_train), (4, 12));
            let (a, b) = ((2 * f + 1) as f64, (2 * f + 2) as f64);
            assert!((m.rmse - ((a * a + b * b) / 2.0).sqrt()).abs() < 1e-12);
            assert!(!seen[f].contains(&a) && !seen[f].contains(&b));
            // The errors are the targets a, b (twice each): only fold 0's a = 1 is under 1.5.
            assert_eq!(m.over_delta, if f == 0 { 2 } else { 4 }, "fold {f}");
        }
    }

    #[test]
    fn pepper_mirror_signs_flip_the_roll_and_yaw_joints_only() {
        // Pepper's URDF: the right shoulder and elbow rolls have the left limits negated;
        // the elbow and wrist yaws have symmetric limits and axes along x (a reflected x
        // axis is −x); HipRoll (axis −x) and HeadYaw (z) lie on the middle line. Pitch
        // joints (axes along y) and the hands (limits [0, 1] on both sides) keep their sign.
        let module = find_robot_module("pepper").expect("pepper module linked");
        let model = module.model(RootJoint::Fixed).unwrap();
        let m = mirror_signs(&model);
        let flipped: Vec<&str> = m.flipped().collect();
        assert_eq!(
            flipped,
            [
                "HeadYaw",
                "HipRoll",
                "RElbowRoll",
                "RElbowYaw",
                "RShoulderRoll",
                "RWristYaw"
            ]
        );
        for j in [
            "RShoulderPitch",
            "RHand",
            "HipPitch",
            "KneePitch",
            "HeadPitch",
            "LShoulderRoll",
        ] {
            assert_eq!(m.sign(j), 1.0, "{j}");
        }
    }

    #[test]
    fn lagged_load_columns_follow_the_online_recursion() {
        // tau_d_ema and qddot_d_ema of a unit step: 1 − (1 − β)^(k+1) after sample k, with
        // the load rate β; read with sign −1 the negation, bit for bit.
        let beta = tact_contact_observer::features::LOAD_EMA_RATE;
        for name in ["self.tau_d_ema", "parent.qddot_d_ema"] {
            let f: Feature = name.parse().unwrap();
            assert_eq!(f.to_string(), name);
            let out = feature_column(&f, &[1.0; 30], 1.0);
            for (k, v) in out.iter().enumerate() {
                let want = 1.0 - (1.0 - beta).powi(k as i32 + 1);
                assert!((v - want).abs() < 1e-12, "{name} sample {k}: {v} vs {want}");
            }
            let neg = feature_column(&f, &[1.0; 30], -1.0);
            assert!(out
                .iter()
                .zip(&neg)
                .all(|(a, b)| a.to_bits() == (-b).to_bits()));
        }
        // The candidates: 9 + lagged loads of self, parent, child (+ 2 memory features).
        let (lag, select) = candidate_features("lagged").unwrap();
        assert!(select);
        assert_eq!(lag.len(), 15);
        assert!(lag.names().contains(&"child.tau_d_ema".to_string()));
        let (all, select) = candidate_features("lagged-memory-all").unwrap();
        assert!(!select);
        assert_eq!(all.len(), 17);
        // 17 + the measured gravity of self, parent, child + one friction state.
        for (set, state) in [
            ("friction", "self.friction_play"),
            ("friction-desired", "self.friction_play_d"),
        ] {
            let (spec, select) = candidate_features(set).unwrap();
            assert!(select);
            assert_eq!(spec.len(), 21, "{set}");
            assert_eq!(spec.names().last().unwrap(), state);
            let (all, select) = candidate_features(&format!("{set}-all")).unwrap();
            assert!(!select);
            assert_eq!(all, spec);
        }
    }

    #[test]
    fn memory_feature_columns_follow_the_online_recursion() {
        // qdot_d_dir: the last |q̇_d| > 0.02 rad/s sets the sign, rest keeps it; read with
        // sign −1 (a mirrored joint) it is the negation.
        let dir: Feature = "self.qdot_d_dir".parse().unwrap();
        let c = [0.0, 0.5, 0.01, 0.0, -0.3, 0.0];
        assert_eq!(
            feature_column(&dir, &c, 1.0),
            [0.0, 1.0, 1.0, 1.0, -1.0, -1.0]
        );
        assert_eq!(
            feature_column(&dir, &c, -1.0),
            [0.0, -1.0, -1.0, -1.0, 1.0, 1.0]
        );
        // qdot_d_ema of a unit step: 1 − (1 − β)^k after k samples.
        let ema: Feature = "self.qdot_d_ema".parse().unwrap();
        let out = feature_column(&ema, &[1.0; 20], 1.0);
        let beta = tact_contact_observer::features::EMA_RATE;
        for (k, v) in out.iter().enumerate() {
            assert!((v - (1.0 - (1.0 - beta).powi(k as i32 + 1))).abs() < 1e-12);
        }
    }

    #[test]
    fn pepper_joints_map_to_five_motor_types_and_sides_share_them() {
        assert_eq!(motor_type("pepper", "LShoulderPitch"), "yaw_pitch");
        assert_eq!(motor_type("pepper", "RShoulderPitch"), "yaw_pitch");
        assert_eq!(motor_type("pepper", "HeadPitch"), "roll");
        assert_eq!(motor_type("pepper", "KneePitch"), "knee_hip_pitch");
        // Other robots: one type per left/right pair, named without the side.
        assert_eq!(motor_type("nao", "LKneePitch"), "KneePitch");
        assert_eq!(motor_type("nao", "RKneePitch"), "KneePitch");
        assert_eq!(motor_type("nao", "HeadYaw"), "HeadYaw");
        assert_eq!(side_free("Roll"), "Roll");
    }
}
