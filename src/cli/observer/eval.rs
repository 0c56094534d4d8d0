//! (in progress)

/// Arguments (in progress).
#[derive(Debug, clap::Args)]
pub struct EvalArgs {}

/// Runs the subcommand (in progress).
pub fn run(_args: EvalArgs) -> anyhow::Result<()> {
    anyhow::bail!("in progress")
}
