//! Command-line parsing and dispatch.
//!
//! Adding a subcommand is one variant of [`Command`] (holding its clap `Args` or
//! `Subcommand` type) plus one module exposing `run(args) -> anyhow::Result<()>`.

pub mod assist;
pub mod bench;
pub mod log;
pub mod manifest;
pub mod model;
pub mod observer;
pub mod pg;
pub mod pg_perceive;
pub mod plot;
pub mod plugins;
pub mod qp;
pub mod robot_source;
pub mod run;

use clap::{CommandFactory, FromArgMatches, Parser, Subcommand};
use std::process::ExitCode;

/// Whole-body task-space QP control of humanoids.
#[derive(Debug, Parser)]
#[command(name = "tact", version, about, propagate_version = true)]
pub struct Cli {
    /// The subcommand to run.
    #[command(subcommand)]
    pub command: Command,
}

/// The top-level subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Inspect, evaluate and benchmark a robot model.
    #[command(subcommand)]
    Model(model::ModelCommand),
    /// Validate controller manifests.
    #[command(subcommand)]
    Manifest(manifest::ManifestCommand),
    /// Run a controller manifest on the built-in simulator (or kinematic feedback).
    Run(run::RunArgs),
    /// Draw signals of a log (`tact run --log DIR`) as a PNG line plot.
    Plot(plot::PlotArgs),
    /// Export and inspect logs (`tact run --log DIR`): `tact log export DIR --csv`.
    #[command(subcommand)]
    Log(log::LogCommand),
    /// Replay QP dumps.
    #[command(subcommand)]
    Qp(qp::QpCommand),
    /// Time whole control cycles of a manifest, phase by phase.
    #[command(subcommand)]
    Bench(bench::BenchCommand),
    /// Train and evaluate the contact observer's models.
    #[command(subcommand)]
    Observer(observer::ObserverCommand),
    /// Posture generation on a human point cloud: fit and evaluate trimmed surfaces.
    #[command(subcommand)]
    Pg(pg::PgCommand),
    /// Offline motion assistance (thesis Ch. 5): simulate the trials, report on them.
    #[command(subcommand)]
    Assist(assist::AssistCommand),
    /// List registered robots, tasks, constraints, states and observers (and load plugins).
    #[command(subcommand)]
    Plugins(plugins::PluginsCommand),
}

/// What `tact --version` prints: the package version, then the framework's ABI stamp
/// (a plugin library loads only if it was built with exactly this stamp).
pub fn version() -> String {
    format!(
        "{}\nABI stamp: {}",
        env!("CARGO_PKG_VERSION"),
        tact_framework::plugin::ABI_STAMP
    )
}

/// The command line, with [`version`] as `--version`'s text.
fn parse() -> Cli {
    // clap takes a `&'static str`; the string is built once per process.
    let version: &'static str = Box::leak(version().into_boxed_str());
    let matches = Cli::command().version(version).get_matches();
    Cli::from_arg_matches(&matches).unwrap_or_else(|e| e.exit())
}

/// Parses the command line, runs the subcommand and turns an error into a message and a
/// non-zero exit status (never a panic): 1 for an error, 130 for an interrupted run.
pub fn main() -> ExitCode {
    let cli = parse();
    let result = match cli.command {
        Command::Model(cmd) => model::run(cmd),
        Command::Plot(args) => plot::run(args),
        Command::Qp(cmd) => qp::run(cmd),
        Command::Log(cmd) => log::run(cmd),
        Command::Bench(cmd) => bench::run(cmd),
        Command::Run(args) => run::run(args),
        Command::Plugins(cmd) => plugins::run(cmd),
        Command::Manifest(cmd) => manifest::run(cmd),
        Command::Observer(cmd) => observer::run(cmd),
        Command::Pg(cmd) => pg::run(cmd),
        Command::Assist(cmd) => assist::run(cmd),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        // The summary already says so.
        Err(err) if err.is::<run::Interrupted>() => ExitCode::from(130),
        Err(err) => {
            // `{:#}` prints the whole context chain on one line: "what we did: why it failed".
            eprintln!("error: {err:#}");
            ExitCode::FAILURE
        }
    }
}
