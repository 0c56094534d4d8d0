//! `tact manifest check MANIFEST`: validate a manifest without running it.

use anyhow::Result;
use clap::{Args, Subcommand};
use std::path::PathBuf;
use tact_framework::runner::{Session, SessionOptions};

/// `tact manifest …`.
#[derive(Debug, Subcommand)]
pub enum ManifestCommand {
    /// Load a manifest, build its controller and FSM, and report the first error.
    Check(CheckArgs),
}

/// Arguments of `tact manifest check`.
#[derive(Debug, Args)]
pub struct CheckArgs {
    /// The manifest to check.
    pub manifest: PathBuf,
}

/// Runs `tact manifest …`.
pub fn run(cmd: ManifestCommand) -> Result<()> {
    match cmd {
        ManifestCommand::Check(args) => {
            // The simulator is built too, so that `[simulation]` is checked as `tact run`
            // would read it.
            let options = SessionOptions::default();
            let session = Session::open(&args.manifest, &options)?;
            let ctl = &session.runner.controller;
            println!(
                "{}: ok — {} robot(s) [{}], {} task(s), {} constraint(s), {} contact(s), dt = {} s{}",
                args.manifest.display(),
                ctl.robots.len(),
                ctl.robots.iter().map(|r| r.name.as_str()).collect::<Vec<_>>().join(", "),
                ctl.tasks().len(),
                ctl.constraint_names().len(),
                ctl.contacts().len(),
                ctl.dt,
                match &session.runner.fsm {
                    Some(f) => format!(", FSM starting at '{}'", f.init()),
                    None => String::new(),
                }
            );
            Ok(())
        }
    }
}
