//! `tact assist`: the offline closed loop of thesis Ch. 5 (motion assistance) and its report.
//!
//! `tact assist simulate --out DIR [--config FILE.json]` synthesises the scaption reference,
//! trains the task-torque network, runs the unassisted frail motion, trial 1 (observer only)
//! and trial 2 (experience model trained on trial 1) on the bundled human model with the
//! assistive torque applied ideally, and writes the signals (format in
//! `tact_human_torque::report`). `tact assist report DIR` prints the JSON report of such a
//! directory or of a `tact run` log of examples/assistance/scaption.toml (a directory
//! holding a log header; see `tact_human_torque::log_report`).

use anyhow::{Context, Result};
use clap::{Args, Subcommand};
use std::path::PathBuf;
use tact_framework::model::{Model, RootJoint};
use tact_human_torque::closed_loop::{simulate, AssistConfig};
use tact_human_torque::report::{report, write_dir};

/// The `assist` subcommands.
#[derive(Debug, Subcommand)]
pub enum AssistCommand {
    /// Run the offline loop (unassisted, trial 1, trial 2) and write its signals to DIR.
    Simulate(SimulateArgs),
    /// Print the JSON report of a directory written by `tact assist simulate`.
    Report(ReportArgs),
}

/// Arguments of `tact assist simulate`.
#[derive(Debug, Args)]
pub struct SimulateArgs {
    /// Output directory (created if missing).
    #[arg(long)]
    pub out: PathBuf,
    /// A JSON file of configuration keys (missing keys take their defaults; see
    /// `DIR/config.json` of a run for every key).
    #[arg(long)]
    pub config: Option<PathBuf>,
}

/// Arguments of `tact assist report`.
#[derive(Debug, Args)]
pub struct ReportArgs {
    /// A directory written by `tact assist simulate`, or a `tact run --log` directory of
    /// the scaption scenario.
    pub dir: PathBuf,
}

/// Runs an `assist` subcommand.
pub fn run(cmd: AssistCommand) -> Result<()> {
    match cmd {
        AssistCommand::Simulate(args) => {
            let cfg: AssistConfig = match &args.config {
                Some(path) => {
                    let text = std::fs::read_to_string(path)
                        .with_context(|| format!("reading {}", path.display()))?;
                    serde_json::from_str(&text).with_context(|| path.display().to_string())?
                }
                None => AssistConfig::default(),
            };
            let model = Model::from_urdf_str(tact_human::URDF, RootJoint::Fixed, "human.urdf")?;
            let mut limb = cfg.scaption.limb(model)?;
            let outcome = simulate(&cfg, &mut limb)?;
            write_dir(&args.out, &cfg, &outcome)?;
            eprintln!("wrote {}", args.out.display());
            Ok(())
        }
        AssistCommand::Report(args) => {
            let value = if args.dir.join(tact_framework::log::HEADER_FILE).is_file() {
                let model = Model::from_urdf_str(tact_human::URDF, RootJoint::Fixed, "human.urdf")?;
                tact_human_torque::log_report::log_report(&args.dir, model)?
            } else {
                report(&args.dir)?
            };
            println!("{}", serde_json::to_string_pretty(&value)?);
            Ok(())
        }
    }
}
