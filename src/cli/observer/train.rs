//! `tact observer train-contact`: expected-tracking-error models from free-motion logs.
//!
//! The training itself is [`tact_contact_observer::training`] (its module docs say which
//! rows, features and files); this file parses the options, shows the progress and prints
//! the summary.

use std::path::PathBuf;

use anyhow::Result;
use indicatif::{ProgressBar, ProgressStyle};
use tact_contact_observer::training::{self, Progress, TrainOptions};

/// Which model to train.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum ModelChoice {
    /// One CART regression tree (thesis Ch. 1).
    Tree,
    /// Gradient-boosted trees (thesis Ch. 2).
    Boosted,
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

impl TrainArgs {
    /// The training's settings.
    fn options(&self) -> TrainOptions {
        TrainOptions {
            data: self.data.clone(),
            out: self.out.clone(),
            model: match self.model {
                ModelChoice::Tree => training::ModelKind::Tree,
                ModelChoice::Boosted => training::ModelKind::Boosted,
            },
            joints: self.joints.clone(),
            features: self.features.clone(),
            type_features: self.type_features.clone(),
            top: self.top,
            test: self.test.clone(),
            folds: self.folds,
            delta: self.delta,
            trees: self.trees,
            base: match self.base {
                BaseChoice::Constant => training::BaseKind::Constant,
                BaseChoice::Linear => training::BaseKind::Linear,
            },
            learning_rate: self.learning_rate,
            max_depth: self.max_depth,
            min_leaf: self.min_leaf,
            seed: self.seed,
            cv: match self.cv {
                CvMode::Shuffled => training::CvMode::Shuffled,
                CvMode::Blocked => training::CvMode::Blocked,
            },
            robot: self.robot.clone(),
            dump_rows: self.dump_rows.clone(),
            no_mirror: self.no_mirror,
        }
    }
}

/// The motor type a robot module gives a joint (its [`RobotModule::joint_motor_type`]
/// hook), `None` for an unknown module or a module without a motor table.
///
/// [`RobotModule::joint_motor_type`]: tact_framework::RobotModule::joint_motor_type
fn robot_motor_type(module: &str, joint: &str) -> Option<String> {
    tact_framework::plugin::robot_module(module)
        .ok()?
        .joint_motor_type(joint)
}

/// The training's progress on a terminal: a bar of the fits, the account above it.
struct Bar {
    bar: ProgressBar,
    quiet: bool,
}

impl Progress for Bar {
    fn start(&mut self, fits: u64) {
        if self.quiet {
            return;
        }
        self.bar = ProgressBar::new(fits);
        self.bar.set_style(
            ProgressStyle::with_template(
                "{spinner} [{elapsed_precise}] {bar:30} {pos}/{len} fits {msg}",
            )
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
        );
    }

    fn motor_type(&mut self, name: &str) {
        self.bar.set_message(name.to_string());
    }

    fn fit_done(&mut self) {
        self.bar.inc(1);
    }

    fn line(&mut self, line: String) {
        // `ProgressBar::println` drops the line when the bar is hidden (no terminal).
        self.bar.suspend(|| println!("{line}"));
    }

    fn finish(&mut self) {
        self.bar.finish_and_clear();
    }
}

/// Runs `tact observer train-contact`.
pub fn run(args: TrainArgs) -> Result<()> {
    let mut bar = Bar {
        bar: ProgressBar::hidden(),
        quiet: args.quiet,
    };
    let summary = training::train(&args.options(), &robot_motor_type, &mut bar)?;
    println!(
        "validation rows over δ = {}° over all motor types: {} of {} ({:.3} %)",
        args.delta,
        summary.cv_over_delta,
        summary.cv_rows,
        100.0 * summary.cv_over_delta_rate
    );
    if let Some(t) = &summary.test {
        println!(
            "test NRMSE fit over all motor types: {:.2} %; rows over δ (unfiltered): {} of {} ({:.3} %)",
            t.nrmse_fit_percent,
            t.over_delta,
            t.rows,
            100.0 * t.over_delta_rate
        );
    }
    println!(
        "wrote {} ({} models) and {}",
        args.out.display(),
        summary.models,
        summary.report_path.display()
    );
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pepper_joints_map_to_five_motor_types_and_sides_share_them() {
        assert_eq!(
            robot_motor_type("pepper", "LShoulderPitch").unwrap(),
            "yaw_pitch"
        );
        assert_eq!(
            robot_motor_type("pepper", "RShoulderPitch").unwrap(),
            "yaw_pitch"
        );
        assert_eq!(robot_motor_type("pepper", "HeadPitch").unwrap(), "roll");
        assert_eq!(
            robot_motor_type("pepper", "KneePitch").unwrap(),
            "knee_hip_pitch"
        );
        // Other robots have no table: the training names their types without the side.
        assert_eq!(robot_motor_type("nao", "LKneePitch"), None);
        assert_eq!(
            training::motor_type(&robot_motor_type, "nao", "RKneePitch"),
            "KneePitch"
        );
    }
}
