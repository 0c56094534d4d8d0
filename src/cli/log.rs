//! `tact log …`: work with the logs `tact run --log DIR` writes.
//!
//! # Commands
//!
//! ```text
//! tact log export LOG --csv [-o FILE] [--force]
//! tact log info LOG
//! ```
//!
//! `export --csv` writes the log as CSV (the `log.csv` format of `tact_framework::log`:
//! `t` then every column, numbers in shortest round-trip form), by default to
//! `DIR/log.csv` (refusing to replace a file unless `--force`); `-o -` writes to stdout.
//! `LOG` is a log directory or a `log.mcap` file. `info` prints the log's rows, time span,
//! columns and, for an MCAP, its channels, schemas and attachments.

use anyhow::{bail, Context, Result};
use clap::{Args, Subcommand};
use std::io::Write;
use std::path::{Path, PathBuf};
use tact_framework::log::{mcap_summary, LogReader, CSV_FILE};

/// `tact log` subcommands.
#[derive(Debug, Subcommand)]
pub enum LogCommand {
    /// Write a log (its log.mcap) as CSV for pandas, spreadsheets, gnuplot.
    Export(ExportArgs),
    /// Print a log's rows, time span, columns and MCAP channels.
    Info(InfoArgs),
}

/// Arguments of `tact log export`.
#[derive(Debug, Args)]
pub struct ExportArgs {
    /// The log directory (holding log.mcap) or an MCAP file.
    pub log: PathBuf,
    /// Write CSV (the only export format so far; required so that scripts say what they get).
    #[arg(long)]
    pub csv: bool,
    /// Output file (default DIR/log.csv; `-` for stdout).
    #[arg(short, long)]
    pub out: Option<PathBuf>,
    /// Replace the output file if it exists.
    #[arg(long)]
    pub force: bool,
}

/// Arguments of `tact log info`.
#[derive(Debug, Args)]
pub struct InfoArgs {
    /// The log directory or a log file (log.mcap, log.csv).
    pub log: PathBuf,
}

/// Runs a `tact log` subcommand.
pub fn run(cmd: LogCommand) -> Result<()> {
    match cmd {
        LogCommand::Export(args) => export(args),
        LogCommand::Info(args) => info(args),
    }
}

fn export(args: ExportArgs) -> Result<()> {
    if !args.csv {
        bail!("say which format to export: --csv (the only one so far)");
    }
    let reader =
        LogReader::open(&args.log).with_context(|| format!("reading {}", args.log.display()))?;
    let out = match &args.out {
        Some(p) => p.clone(),
        None => {
            let dir = if args.log.is_dir() {
                args.log.clone()
            } else {
                args.log.parent().unwrap_or(Path::new("")).to_path_buf()
            };
            dir.join(CSV_FILE)
        }
    };
    if out.as_os_str() == "-" {
        let stdout = std::io::stdout();
        let mut w = std::io::BufWriter::new(stdout.lock());
        reader.write_csv(&mut w).context("writing to stdout")?;
        return w.flush().context("writing to stdout");
    }
    if out == reader.csv_path() {
        bail!(
            "{} is the log being read: choose another output with -o",
            out.display()
        );
    }
    if out.exists() && !args.force {
        bail!(
            "{} exists: pass --force to replace it, or -o to write elsewhere",
            out.display()
        );
    }
    let file =
        std::fs::File::create(&out).with_context(|| format!("creating {}", out.display()))?;
    let mut w = std::io::BufWriter::new(file);
    reader
        .write_csv(&mut w)
        .and_then(|()| w.flush())
        .with_context(|| format!("writing {}", out.display()))?;
    eprintln!(
        "wrote {} ({} rows, {} columns)",
        out.display(),
        reader.len(),
        reader.columns().len() + 1
    );
    Ok(())
}

fn info(args: InfoArgs) -> Result<()> {
    let reader =
        LogReader::open(&args.log).with_context(|| format!("reading {}", args.log.display()))?;
    let span = match (reader.time().first(), reader.time().last()) {
        (Some(a), Some(b)) => format!("t = {a} … {b} s"),
        _ => "no rows".into(),
    };
    println!(
        "{}: {} rows, {}, {} columns",
        reader.csv_path().display(),
        reader.len(),
        span,
        reader.columns().len() + 1
    );
    let complete = reader
        .header()
        .and_then(|h| h.get("complete"))
        .and_then(|c| c.as_bool());
    if complete == Some(false) {
        println!("incomplete: the run did not finish (read up to its last written rows)");
    }
    if reader.csv_path().extension().is_some_and(|e| e == "mcap") {
        let summary = mcap_summary(reader.csv_path())?;
        println!("channels:");
        for (topic, schema, n) in &summary.channels {
            println!("  {topic}  [{schema}]  {n} messages");
        }
        for (name, bytes) in &summary.attachments {
            println!("attachment: {name} ({bytes} bytes)");
        }
    }
    Ok(())
}
