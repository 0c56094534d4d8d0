//! (in progress)

/// Arguments (in progress).
#[derive(Debug, clap::Args)]
pub struct TrainArgs {}

/// Runs the subcommand (in progress).
pub fn run(_args: TrainArgs) -> anyhow::Result<()> {
    anyhow::bail!("in progress")
}
