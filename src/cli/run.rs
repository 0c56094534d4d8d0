//! `tact run MANIFEST`: run a controller on the built-in simulator (or kinematic feedback).

use anyhow::{bail, Context, Result};
use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Instant;
use tact_framework::runner::{Ending, RunSummary};

use tact_framework::runner::{Session, SessionOptions};

/// Arguments of `tact run`.
#[derive(Debug, Args)]
pub struct RunArgs {
    /// The controller manifest (TOML).
    pub manifest: PathBuf,
    /// Stop after this many seconds of controller time (overrides the manifest).
    #[arg(long)]
    pub duration: Option<f64>,
    /// Write the log (log.mcap, and log.csv + header.json) into this directory.
    #[arg(long)]
    pub log: Option<PathBuf>,
    /// Overwrite a log already in the --log directory.
    #[arg(long)]
    pub force: bool,
    /// Seed of the simulator's noise and dropouts.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Run on kinematic feedback instead of the manifest's interface.
    #[arg(long)]
    pub kinematic: bool,
    /// No progress bar.
    #[arg(long, short)]
    pub quiet: bool,
    /// Print the summary as JSON.
    #[arg(long)]
    pub json: bool,
}

/// Runs `tact run`.
pub fn run(args: RunArgs) -> Result<()> {
    let options = SessionOptions {
        duration: args.duration,
        log: args.log.clone(),
        seed: args.seed,
        kinematic: args.kinematic,
        force: args.force,
    };
    let mut session = Session::open(&args.manifest, &options)?;
    let stop = Arc::new(AtomicBool::new(false));
    {
        let stop = stop.clone();
        // SIGINT, SIGTERM and SIGHUP (ctrlc's `termination` feature) all stop the loop at
        // the next cycle; a second signal while stopping is ignored.
        ctrlc::set_handler(move || stop.store(true, Ordering::SeqCst))
            .context("installing the SIGINT/SIGTERM handler")?;
    }
    let duration = session.runner.duration;
    let bar = if args.quiet {
        ProgressBar::hidden()
    } else {
        let bar = match duration {
            Some(d) => ProgressBar::new((d / session.runner.controller.dt).ceil() as u64),
            None => ProgressBar::new_spinner(),
        };
        bar.set_style(
            ProgressStyle::with_template(
                "{spinner} [{elapsed_precise}] {bar:30} {pos}/{len} steps {msg}",
            )
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
        );
        bar
    };
    let wall = Instant::now();
    let summary = session
        .runner
        .run(&stop, |r| {
            let steps = r.controller.iteration;
            if steps % 25 == 0 {
                bar.set_position(steps);
                let t = r.controller.time;
                let rtf = t / wall.elapsed().as_secs_f64().max(1e-9);
                let state = r
                    .fsm
                    .as_ref()
                    .and_then(|f| f.current_state())
                    .unwrap_or("-");
                bar.set_message(format!("t = {t:.2} s, {rtf:.1}× real time, state {state}"));
            }
        })
        .with_context(|| format!("running {}", args.manifest.display()))?;
    bar.finish_and_clear();
    session.runner.finish_log()?;
    let wall_s = wall.elapsed().as_secs_f64();
    if args.json {
        println!(
            "{}",
            serde_json::to_string_pretty(&summary_json(&summary, wall_s))?
        );
    } else {
        print_summary(&summary, wall_s);
    }
    match &summary.ending {
        Ending::SafeStop(m) => bail!("safe stop after a QP failure: {m}"),
        Ending::StateFailed(m) => bail!("a state failed: {m}"),
        Ending::Interrupted => Err(Interrupted.into()),
        _ => Ok(()),
    }
}

/// The run was stopped by SIGINT, SIGTERM or SIGHUP; `tact` exits with status 130 (the
/// shell's 128 + SIGINT) after the summary.
#[derive(Debug)]
pub struct Interrupted;

impl std::fmt::Display for Interrupted {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("interrupted")
    }
}

impl std::error::Error for Interrupted {}

fn ending_text(e: &Ending) -> String {
    match e {
        Ending::FsmFinished(o) => format!("FSM finished with output '{o}'"),
        Ending::Duration => "duration elapsed".into(),
        Ending::Interrupted => "interrupted".into(),
        Ending::SafeStop(m) => format!("safe stop (QP failure: {m})"),
        Ending::StateFailed(m) => format!("state failed: {m}"),
    }
}

fn print_summary(s: &RunSummary, wall: f64) {
    println!(
        "{} steps, {:.3} s of controller time in {:.2} s ({:.1}× real time): {}",
        s.steps,
        s.time,
        wall,
        s.time / wall.max(1e-9),
        ending_text(&s.ending)
    );
    if !s.states.is_empty() {
        println!("states:");
        for v in &s.states {
            let end = v.end.map_or("…".to_string(), |e| format!("{e:.3}"));
            let out = v.output.as_deref().unwrap_or("-");
            println!(
                "  {:<28} {:>9.3} → {:>9} s  output {}",
                v.name, v.start, end, out
            );
        }
    }
    if !s.qp_failures.is_empty() {
        println!("QP failures:");
        for (t, m) in &s.qp_failures {
            println!("  t = {t:.3} s: {m}");
        }
    }
    println!(
        "QP step: median {:.0} µs, p99 {:.0} µs; FSM: median {:.1} µs, p99 {:.1} µs",
        s.step_us.0, s.step_us.1, s.fsm_us.0, s.fsm_us.1
    );
    if !s.phases.is_empty() {
        println!("cycle phases (µs, median / p99):");
        for p in &s.phases {
            println!("  {:<10} {:>9.1} / {:>9.1}", p.phase, p.median_us, p.p99_us);
        }
    }
    if let Some(d) = &s.log_dir {
        println!("log: {}", d.display());
    }
}

/// The summary as JSON (for scripts and tests).
pub fn summary_json(s: &RunSummary, wall: f64) -> serde_json::Value {
    serde_json::json!({
        "ending": ending_text(&s.ending),
        "finished": matches!(s.ending, Ending::FsmFinished(_) | Ending::Duration),
        "steps": s.steps,
        "time": s.time,
        "wall_time": wall,
        "states": s.states.iter().map(|v| serde_json::json!({
            "name": v.name, "start": v.start, "end": v.end, "output": v.output,
        })).collect::<Vec<_>>(),
        "qp_failures": s.qp_failures.iter().map(|(t, m)| serde_json::json!({"time": t, "message": m})).collect::<Vec<_>>(),
        "step_us_median": s.step_us.0,
        "step_us_p99": s.step_us.1,
        "fsm_us_median": s.fsm_us.0,
        "fsm_us_p99": s.fsm_us.1,
        "phases": s.phases.iter().map(|p| serde_json::json!({
            "phase": p.phase, "median_us": p.median_us, "p99_us": p.p99_us, "samples": p.samples,
        })).collect::<Vec<_>>(),
        "log": s.log_dir.as_ref().map(|d| d.display().to_string()),
    })
}
