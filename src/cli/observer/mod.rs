//! `tact observer`: train and evaluate the contact observer's expected-error models.

pub mod eval;
pub mod train;

use clap::Subcommand;

/// The `observer` subcommands.
#[derive(Debug, Subcommand)]
pub enum ObserverCommand {
    /// Train expected-tracking-error models (one per motor type) from run logs.
    TrainContact(train::TrainArgs),
    /// Run contact scenarios and count detections against the scripted contact windows.
    EvalContact(eval::EvalArgs),
}

/// Runs an `observer` subcommand.
pub fn run(cmd: ObserverCommand) -> anyhow::Result<()> {
    match cmd {
        ObserverCommand::TrainContact(args) => train::run(args),
        ObserverCommand::EvalContact(args) => eval::run(args),
    }
}
