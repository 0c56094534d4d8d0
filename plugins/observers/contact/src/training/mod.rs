//! Training the expected-tracking-error models from free-motion logs (`tact observer
//! train-contact` is a thin front end to [`train`]).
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
//! (see [`crate::observer`]) computes in cycle `k` `ε(k) = clamp(q_d(k − 1)) − q(k)` with
//! features of the desired motion of cycle `k − 1`. So training row `k ≥ 1` is: target
//! `clamp(q_d[k − 1], lower, upper) − q[k]`, features from log row `k − 1`; the online
//! observer then predicts for exactly the rows it was trained on.
//!
//! Memory features (`qdot_d_ema`, `qdot_d_dir`) are the recursion
//! [`crate::features::Quantity::advance`] over the log's `qdot_d` column, from 0 at log row
//! 0: after log row `k − 1` it holds what the observer holds in cycle `k` (the observer
//! takes in the initial, zero, desired velocity in cycle 0, which leaves the state at 0).
//! The friction states run [`crate::features::friction_play_column`] over the `qdot_d`
//! column and the load: for `friction_play` the gravity at the measured configuration of
//! row `k` (taken in by the observer in cycle `k`), starting from that of row 0 (cycle 0);
//! for `friction_play_d` the `tau_d` column, starting from 0 (the desired torque before the
//! first QP step).
//!
//! # Mirroring
//!
//! The model set's `mirror_signs` (see [`crate::model_set`]) are derived from the robot
//! model ([`mirror_signs`]); a right joint whose left twin is a training joint is served
//! mirrored (unless [`TrainOptions::no_mirror`]), and its test rows are built the same way:
//! features read with the signs, the target multiplied by the joint's sign.
//!
//! # Outputs
//!
//! [`TrainOptions::out`] `DIR/NAME.json` is a `tact-contact-models` set file; beside it one
//! `NAME.<motor type>.json` (`tact-error-model`) per motor type and `NAME.report.json`
//! (cross-validation, training time and test figures).
//!
//! # Modules
//!
//! [`logs`] reads the robot and columns of a log, [`rows`] turns them into training rows,
//! [`candidates`] names the candidate feature sets, [`mirror`] relates left and right
//! joints, [`fit`] fits and scores a model, [`report`] is what is written.
//!
//! Errors name the `train-contact` option at fault (`--folds`, `--joints`, …): each field
//! of [`TrainOptions`] is the option of the same name.

pub mod candidates;
pub mod fit;
pub mod logs;
pub mod mirror;
pub mod report;
pub mod rows;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{anyhow, bail, Context, Result};

use crate::features::FeatureSpec;
use crate::model::{count_over, metrics, select_top_features, Dataset};
pub use fit::nrmse_fit;
use fit::{blocked_k_fold, Trained, TrainedModel};
use logs::{logged_robot, open_logs, LoggedRobot, RunLog};
pub use mirror::{mirror_signs, side_free};
use report::{FoldReport, Report, SetEntry, SetFile, TypeReport};
use rows::{build_rows, dump_rows, Rows};

/// Which model to train.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ModelKind {
    /// One CART regression tree (thesis Ch. 1).
    Tree,
    /// Gradient-boosted trees (thesis Ch. 2).
    Boosted,
}

impl ModelKind {
    /// The name written in the report (`tree`, `boosted`).
    pub fn name(self) -> &'static str {
        match self {
            ModelKind::Tree => "tree",
            ModelKind::Boosted => "boosted",
        }
    }
}

/// What the boosted trees start from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BaseKind {
    /// The mean training error (XGBoost's `base_score`), as in the thesis.
    Constant,
    /// A least-squares linear model of the selected features; the trees fit its residual.
    Linear,
}

/// How cross-validation folds are drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CvMode {
    /// Rows shuffled (seeded) and dealt into folds.
    Shuffled,
    /// Contiguous time blocks of every log: fold f holds the f-th k-th of every log.
    Blocked,
}

/// A training run's settings (the options of `tact observer train-contact`).
#[derive(Debug, Clone)]
pub struct TrainOptions {
    /// Log directories of collision-free runs (`tact run --log DIR`).
    pub data: Vec<PathBuf>,
    /// The model-set file to write; the per-motor-type models go next to it.
    pub out: PathBuf,
    /// Model type.
    pub model: ModelKind,
    /// Training joints; empty: every joint without a left twin.
    pub joints: Vec<String>,
    /// Candidate features: a named set (see [`candidates::candidate_features`]) or a list.
    pub features: String,
    /// Per-motor-type candidate features, `TYPE=FEATURES`.
    pub type_features: Vec<String>,
    /// Number of features kept by a selecting set (`auto`, `gravity`, …).
    pub top: usize,
    /// Test logs (unseen motion).
    pub test: Vec<PathBuf>,
    /// Cross-validation folds (at least 2).
    pub folds: usize,
    /// Contact threshold δ (degrees) the validation and test errors are counted against.
    pub delta: f64,
    /// Boosting rounds N.
    pub trees: usize,
    /// What the boosted ensemble starts from.
    pub base: BaseKind,
    /// Learning rate η.
    pub learning_rate: f64,
    /// Maximum tree depth.
    pub max_depth: usize,
    /// Minimum training rows per leaf (tree model).
    pub min_leaf: usize,
    /// Seed of the fold shuffle.
    pub seed: u64,
    /// How the cross-validation folds are drawn.
    pub cv: CvMode,
    /// Robot instance in the logs (default: the first robot of the first log).
    pub robot: Option<String>,
    /// Also write the training rows, one CSV per motor type, into this directory.
    pub dump_rows: Option<PathBuf>,
    /// Serve right joints with the left model as is, without mirroring.
    pub no_mirror: bool,
}

/// What a training run tells its caller while it works.
pub trait Progress {
    /// Training starts; `fits` model fits are to come.
    fn start(&mut self, fits: u64);
    /// The fits of motor type `name` start.
    fn motor_type(&mut self, name: &str);
    /// One model fit is done.
    fn fit_done(&mut self);
    /// A line of the training's account (a motor type's figures).
    fn line(&mut self, line: String);
    /// The last fit is done.
    fn finish(&mut self);
}

/// The motor type a robot module gives a joint: `(module, joint)` → type, `None` where the
/// module has no motor table or the joint no motor.
pub type MotorTypeOf<'a> = &'a dyn Fn(&str, &str) -> Option<String>;

/// The motor type of `joint` of robot module `module`: the module's own (`robot_types`),
/// else the joint's side-free name (`LElbowRoll` and `RElbowRoll` share the type
/// `ElbowRoll`), so that a robot without a motor table gets one model per left/right pair.
pub fn motor_type(robot_types: MotorTypeOf, module: &str, joint: &str) -> String {
    robot_types(module, joint).unwrap_or_else(|| side_free(joint).to_string())
}

/// The test-set figures over every motor type together.
#[derive(Debug, Clone, PartialEq)]
pub struct TestTotals {
    /// Test rows.
    pub rows: usize,
    /// NRMSE fit (%) of the pooled test rows.
    pub nrmse_fit_percent: f64,
    /// Test rows whose unfiltered error exceeds δ.
    pub over_delta: usize,
    /// Their share of the test rows.
    pub over_delta_rate: f64,
}

/// What a training run produced, for the caller's summary.
#[derive(Debug, Clone, PartialEq)]
pub struct Summary {
    /// Validation rows whose error exceeds δ, every motor type together.
    pub cv_over_delta: usize,
    /// Validation rows, every motor type together.
    pub cv_rows: usize,
    /// `cv_over_delta / cv_rows` (0 without rows).
    pub cv_over_delta_rate: f64,
    /// The test figures, `None` without test logs.
    pub test: Option<TestTotals>,
    /// Models written (one per motor type).
    pub models: usize,
    /// The report file written beside the set file.
    pub report_path: PathBuf,
}

/// What every motor type's training shares.
struct Setup<'a> {
    opts: &'a TrainOptions,
    runs: Vec<RunLog>,
    tests: Vec<RunLog>,
    robot: LoggedRobot,
    mirror: crate::model_set::Mirror,
    /// The actuated 1-DoF joints, in the robot's order.
    actuated: Vec<String>,
    out_dir: PathBuf,
    stem: String,
    motor_types: MotorTypeOf<'a>,
}

/// One motor type's outcome.
struct TypeOutcome {
    report: TypeReport,
    entry: SetEntry,
    lines: Vec<String>,
    cv_over: usize,
    cv_rows: usize,
    /// Test predictions, targets and rows over δ.
    test: Option<(Vec<f64>, Vec<f64>, usize)>,
}

/// Trains one model per motor type from `opts.data` and writes the model set, the models
/// and the report; `motor_types` is the robot module's motor table.
pub fn train(
    opts: &TrainOptions,
    motor_types: MotorTypeOf,
    progress: &mut dyn Progress,
) -> Result<Summary> {
    if opts.folds < 2 {
        bail!("--folds must be at least 2");
    }
    if !(opts.delta.is_finite() && opts.delta > 0.0) {
        bail!(
            "--delta must be a positive number of degrees, got {}",
            opts.delta
        );
    }
    let runs = open_logs(&opts.data)?;
    let tests = open_logs(&opts.test)?;
    let robot = logged_robot(&runs[0].log, &runs[0].dir, opts.robot.as_deref())?;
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
    if opts.model == ModelKind::Tree && opts.base == BaseKind::Linear {
        bail!("--base linear is for --model boosted (a \"tree\" model has no base)");
    }
    let default_candidates = candidates::candidate_features(&opts.features)?;
    let mirror = mirror_signs(&robot.model);
    let actuated: Vec<String> = robot
        .model
        .actuated_joints()
        .filter(|j| j.nq == 1)
        .map(|j| j.name.clone())
        .collect();
    let training = training_joints(opts, &robot, &actuated)?;
    // Motor type → training joints, in the robot's joint order.
    let mut by_type: BTreeMap<String, Vec<String>> = BTreeMap::new();
    for j in &actuated {
        if training.contains(j) {
            by_type
                .entry(motor_type(motor_types, &robot.module, j))
                .or_default()
                .push(j.clone());
        }
    }
    let out_dir = opts
        .out
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."))
        .to_path_buf();
    std::fs::create_dir_all(&out_dir)
        .with_context(|| format!("cannot create '{}'", out_dir.display()))?;
    let stem = opts
        .out
        .file_stem()
        .and_then(|s| s.to_str())
        .ok_or_else(|| anyhow!("--out must name a file, e.g. models/boosted.json"))?
        .to_string();
    if let Some(d) = &opts.dump_rows {
        std::fs::create_dir_all(d).with_context(|| format!("cannot create '{}'", d.display()))?;
    }

    let overrides = candidates::type_candidates(&opts.type_features, &by_type)?;
    // Per type: the folds, the final fit and, with selection, the first fit.
    let total_fits: u64 = by_type
        .keys()
        .map(|t| {
            let select = overrides.get(t).unwrap_or(&default_candidates).1;
            opts.folds as u64 + 1 + u64::from(select)
        })
        .sum();
    progress.start(total_fits);
    progress.line(format!(
        "training {} models for robot '{}' ({}) on {} log(s): {} motor type(s)",
        opts.model.name(),
        robot.name,
        robot.module,
        runs.len(),
        by_type.len()
    ));

    let setup = Setup {
        opts,
        runs,
        tests,
        robot,
        mirror,
        actuated,
        out_dir,
        stem,
        motor_types,
    };
    let mut reports = Vec::new();
    let mut entries = Vec::new();
    let (mut all_pred, mut all_test) = (Vec::new(), Vec::new());
    let (mut all_cv_over, mut all_cv_rows, mut all_test_over) = (0usize, 0usize, 0usize);
    for (mtype, joints) in &by_type {
        progress.motor_type(mtype);
        let (candidates, select) = overrides.get(mtype).unwrap_or(&default_candidates);
        let outcome = setup.train_type(mtype, joints, candidates, *select, progress)?;
        all_cv_over += outcome.cv_over;
        all_cv_rows += outcome.cv_rows;
        if let Some((pred, targets, over)) = outcome.test {
            all_test_over += over;
            all_pred.extend(pred);
            all_test.extend(targets);
        }
        for l in outcome.lines {
            progress.line(l);
        }
        entries.push(outcome.entry);
        reports.push(outcome.report);
    }
    progress.finish();

    let cv_over_delta_rate = all_cv_over as f64 / all_cv_rows.max(1) as f64;
    let overall = (!all_test.is_empty()).then(|| nrmse_fit(&all_pred, &all_test));
    let test_over_delta_rate =
        (!all_test.is_empty()).then(|| all_test_over as f64 / all_test.len() as f64);
    let any_mirrored = entries.iter().any(|e| !e.mirrored.is_empty());
    let set = SetFile {
        format: "tact-contact-models",
        version: 1,
        mirror_signs: if any_mirrored {
            setup
                .mirror
                .flipped()
                .map(|j| (j.to_string(), -1.0))
                .collect()
        } else {
            BTreeMap::new()
        },
        models: entries,
    };
    std::fs::write(&opts.out, serde_json::to_string_pretty(&set)? + "\n")
        .with_context(|| format!("cannot write '{}'", opts.out.display()))?;
    let report = Report {
        model: opts.model.name(),
        data: opts.data.iter().map(|d| d.display().to_string()).collect(),
        test: opts.test.iter().map(|d| d.display().to_string()).collect(),
        motor_types: reports,
        test_nrmse_fit_percent: overall,
        delta_deg: opts.delta,
        cv_over_delta_rate,
        test_over_delta_rate,
    };
    let report_path = setup.out_dir.join(format!("{}.report.json", setup.stem));
    std::fs::write(&report_path, serde_json::to_string_pretty(&report)? + "\n")
        .with_context(|| format!("cannot write '{}'", report_path.display()))?;
    Ok(Summary {
        cv_over_delta: all_cv_over,
        cv_rows: all_cv_rows,
        cv_over_delta_rate,
        test: overall
            .zip(test_over_delta_rate)
            .map(|(fit, rate)| TestTotals {
                rows: all_test.len(),
                nrmse_fit_percent: fit,
                over_delta: all_test_over,
                over_delta_rate: rate,
            }),
        models: by_type.len(),
        report_path,
    })
}

/// The training joints: `opts.joints` (checked), else every actuated joint but the right
/// ones whose left twin exists (the left model serves them).
fn training_joints(
    opts: &TrainOptions,
    robot: &LoggedRobot,
    actuated: &[String],
) -> Result<Vec<String>> {
    if opts.joints.is_empty() {
        return Ok(actuated
            .iter()
            .filter(|j| {
                !(j.starts_with('R')
                    && side_free(j) != j.as_str()
                    && actuated.contains(&format!("L{}", side_free(j))))
            })
            .cloned()
            .collect());
    }
    for j in &opts.joints {
        if !actuated.contains(j) {
            bail!(
                "--joints: robot '{}' has no actuated joint '{j}' (joints: {})",
                robot.name,
                actuated.join(", ")
            );
        }
    }
    Ok(opts.joints.clone())
}

impl Setup<'_> {
    /// Trains, cross-validates, saves and (with test logs) tests motor type `mtype`'s model
    /// from the rows of `joints`.
    fn train_type(
        &self,
        mtype: &str,
        joints: &[String],
        candidates: &FeatureSpec,
        select: bool,
        progress: &mut dyn Progress,
    ) -> Result<TypeOutcome> {
        let opts = self.opts;
        let delta = opts.delta.to_radians();
        let served: Vec<String> = self
            .actuated
            .iter()
            .filter(|j| motor_type(self.motor_types, &self.robot.module, j) == mtype)
            .cloned()
            .collect();
        // A right joint whose left twin is a training joint is served (and, if it is a
        // training joint too, trained) through the mirror image: the left model's frame.
        let mirrored: Vec<String> = if opts.no_mirror {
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
        } = build_rows(
            &self.runs,
            &self.robot,
            joints,
            candidates,
            &self.mirror,
            &mirrored,
        )
        .with_context(|| format!("motor type '{mtype}'"))?;
        if opts.folds > full.n_rows() {
            bail!(
                "motor type '{mtype}': {} rows, fewer than the {} folds",
                full.n_rows(),
                opts.folds
            );
        }
        let started = Instant::now();
        let (data, spec) = if select {
            self.select_features(&full, candidates, progress)?
        } else {
            (full.clone(), candidates.clone())
        };
        let mut fit_fold = |train: &Dataset| {
            let m = Trained::fit(opts.model, train, opts)
                .map_err(|e| crate::model::ModelError::InvalidParameter(e.to_string()))?;
            progress.fit_done();
            Ok(TrainedModel(m))
        };
        let folds = match opts.cv {
            CvMode::Shuffled => data.k_fold(opts.folds, opts.seed, delta, fit_fold)?,
            CvMode::Blocked => {
                let lens: Vec<usize> = self.runs.iter().map(|r| r.log.len()).collect();
                blocked_k_fold(&data, &origin, &lens, opts.folds, delta, &mut fit_fold)?
            }
        };
        let fit_start = Instant::now();
        let model = Trained::fit(opts.model, &data, opts)?;
        let fit_time = fit_start.elapsed().as_secs_f64();
        let total_time = started.elapsed().as_secs_f64();
        progress.fit_done();
        let file = format!("{}.{mtype}.json", self.stem);
        let path = self.out_dir.join(&file);
        model
            .save(&path)
            .with_context(|| format!("cannot write '{}'", path.display()))?;
        if let Some(d) = &opts.dump_rows {
            dump_rows(&d.join(format!("{mtype}.csv")), &self.runs, &full, &origin)?;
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
            motor_type: mtype.to_string(),
            file: file.clone(),
            training_joints: joints.to_vec(),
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
        let mut test_outcome = None;
        if !self.tests.is_empty() {
            let test = build_rows(
                &self.tests,
                &self.robot,
                &served,
                &spec,
                &self.mirror,
                &mirrored,
            )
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
            test_outcome = Some((pred, test.targets, over));
        }
        Ok(TypeOutcome {
            entry: SetEntry {
                file,
                features: spec.names(),
                joints: served,
                mirrored,
            },
            report,
            lines,
            cv_over,
            cv_rows: data.n_rows(),
            test: test_outcome,
        })
    }

    /// The `top` most important of `candidates` by a first fit on `full` (those some split
    /// uses; at least one), and `full` reduced to them.
    fn select_features(
        &self,
        full: &Dataset,
        candidates: &FeatureSpec,
        progress: &mut dyn Progress,
    ) -> Result<(Dataset, FeatureSpec)> {
        let first = Trained::fit(self.opts.model, full, self.opts)?;
        progress.fit_done();
        let mut cols = select_top_features(&first.importance(), self.opts.top);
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
        Ok((full.select_features(&cols), spec))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn motor_types_come_from_the_robot_table_else_from_the_side_free_name() {
        // A table that knows only the shoulder pitches (both sides share "yaw_pitch").
        let table = |module: &str, joint: &str| {
            (module == "m" && joint.ends_with("ShoulderPitch")).then(|| "yaw_pitch".to_string())
        };
        assert_eq!(motor_type(&table, "m", "LShoulderPitch"), "yaw_pitch");
        assert_eq!(motor_type(&table, "m", "RShoulderPitch"), "yaw_pitch");
        // Outside the table: one type per left/right pair, named without the side.
        assert_eq!(motor_type(&table, "m", "LKneePitch"), "KneePitch");
        assert_eq!(
            motor_type(&table, "other", "RShoulderPitch"),
            "ShoulderPitch"
        );
        assert_eq!(motor_type(&table, "m", "HeadYaw"), "HeadYaw");
        // A leading L or R is a side only before an upper-case letter.
        assert_eq!(side_free("Roll"), "Roll");
        assert_eq!(side_free("Lx"), "Lx");
    }
}
