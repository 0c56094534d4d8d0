//! `tact bench …`: timing of whole control cycles.
//!
//! # Command
//!
//! ```text
//! tact bench step [MANIFEST] [--steps N] [--warmup N] [--solver active-set|clarabel]
//!                 [--seed S]
//! ```
//!
//! Opens `MANIFEST` (default `examples/bench/pepper.toml`) as `tact run` does, with the
//! manifest's own interface (the simulator, with its physics and its person tracker, for a
//! simulated scenario such as examples/phri_init.toml), runs `--warmup` cycles (default 50)
//! untimed, then times `N` cycles (default 2000) and prints one JSON object:
//!
//! ```json
//! {"manifest": "examples/bench/pepper.toml", "interface": "kinematic",
//!  "solver": "active-set", "dt": 0.012, "steps": 2000, "warmup": 50,
//!  "ended": null, "states": ["ArmsForward", "ArmsBack"],
//!  "robots": [{"name": "pepper", "nv": 20}],
//!  "tasks": ["base", "com", ...], "constraints": ["joint_limits", ...],
//!  "nvars": 20, "ncons": {"equalities": 0, "inequalities": 31, "bounded_vars": 20},
//!  "build_us": {"median": 30.1, "p99": 41.0, "max": 90.2},
//!  "solve_us": {"median": 20.3, "p99": 35.9, "max": 60.0},
//!  "total_us": {"median": 52.0, "p99": 80.7, "max": 150.3},
//!  "cycle_us": {"median": 60.2, "p99": 95.1, "max": 170.0},
//!  "write_us": {"median": 0.3, "p99": 0.6, "max": 2.0},
//!  "controller_cycle_us": {"median": 59.9, "p99": 94.6, "max": 169.1},
//!  "phases": [{"phase": "read", "median_us": 0.4, "p99_us": 0.9, "samples": 2000}, ...]}
//! ```
//!
//! `build_us` covers kinematics, task and constraint updates and assembly; `solve_us`
//! the QP solve; `total_us` the whole QP step (build + solve + checks, integration and
//! inverse dynamics); `cycle_us` the whole cycle (interface, observers, FSM, step; a
//! simulator's physics is in the interface's `write`); `write_us` the interface's `write`
//! alone and `controller_cycle_us` the cycle without it, per cycle: what the controller
//! itself costs, since on a robot `write` only sends the command while a simulator's runs
//! the plant's physics there. `phases` splits the cycle (see
//! `tact_framework::runner::Phase`). The solver is warm-started across steps as in
//! control. `states` lists the FSM states the timed cycles ran in.
//!
//! A bench must time the scenario it names: if the run ends during the bench (the FSM
//! finishes, a state fails, a QP step fails), the JSON is printed with `ended` saying
//! why and how many cycles were timed, and the command fails; give fewer `--steps` or a
//! manifest whose FSM does not end.

use crate::cli::qp::SolverChoice;
use anyhow::{bail, Result};
use clap::{Args, Subcommand};
use serde_json::json;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;
use std::time::Instant;
use tact_framework::controller::Controller;
use tact_framework::interface::{Interface, InterfaceError};
use tact_framework::runner::{Ending, Session, SessionOptions};

/// The session's interface, with the duration of its last `write` kept (µs, as `f64`
/// bits) so that the bench can take the plant's physics out of a cycle.
struct TimedWrite {
    inner: Box<dyn Interface>,
    last_write_us: Arc<AtomicU64>,
}

impl Interface for TimedWrite {
    fn name(&self) -> &str {
        self.inner.name()
    }
    fn start(&mut self, ctl: &mut Controller) -> Result<(), InterfaceError> {
        self.inner.start(ctl)
    }
    fn read(&mut self, ctl: &mut Controller) -> Result<(), InterfaceError> {
        self.inner.read(ctl)
    }
    fn write(&mut self, ctl: &mut Controller) -> Result<(), InterfaceError> {
        let t0 = Instant::now();
        let r = self.inner.write(ctl);
        let us = t0.elapsed().as_secs_f64() * 1e6;
        self.last_write_us.store(us.to_bits(), Ordering::Relaxed);
        r
    }
    fn stop(&mut self, ctl: &mut Controller) {
        self.inner.stop(ctl)
    }
}

/// `tact bench` subcommands.
#[derive(Debug, Subcommand)]
pub enum BenchCommand {
    /// Time whole control cycles of a manifest (median and p99 of every phase).
    Step(StepArgs),
}

/// The manifest timed when none is given.
pub const DEFAULT_MANIFEST: &str = "examples/bench/pepper.toml";

/// Arguments of `tact bench step`.
#[derive(Debug, Args)]
pub struct StepArgs {
    /// The controller manifest to time (default examples/bench/pepper.toml).
    pub manifest: Option<PathBuf>,
    /// Timed cycles.
    #[arg(long, default_value_t = 2000, value_parser = clap::value_parser!(u32).range(1..))]
    pub steps: u32,
    /// Untimed cycles run first (caches, warm start).
    #[arg(long, default_value_t = 50)]
    pub warmup: u32,
    /// The QP solver.
    #[arg(long, value_enum, default_value = "active-set")]
    pub solver: SolverChoice,
    /// Simulator seed.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
}

/// Runs a `tact bench` subcommand.
pub fn run(cmd: BenchCommand) -> Result<()> {
    match cmd {
        BenchCommand::Step(args) => step(&args),
    }
}

/// Median, 99th percentile and maximum of `v` (nearest-rank; `v` is sorted in place).
fn summary(v: &mut [f64]) -> serde_json::Value {
    v.sort_by(f64::total_cmp);
    if v.is_empty() {
        return json!(null);
    }
    let rank = |p: f64| v[(((p * v.len() as f64).ceil() as usize).max(1) - 1).min(v.len() - 1)];
    json!({"median": rank(0.5), "p99": rank(0.99), "max": v[v.len() - 1]})
}

/// The default manifest: from the current directory if it is there (a checkout), else
/// from the source tree the binary was built from.
fn default_manifest() -> PathBuf {
    let here = PathBuf::from(DEFAULT_MANIFEST);
    if here.exists() {
        here
    } else {
        Path::new(env!("CARGO_MANIFEST_DIR")).join(DEFAULT_MANIFEST)
    }
}

fn ending_text(e: &Ending) -> String {
    match e {
        Ending::FsmFinished(o) => format!("the FSM finished with output '{o}'"),
        Ending::Duration => "the duration elapsed".into(),
        Ending::Interrupted => "interrupted".into(),
        Ending::SafeStop(m) => format!("safe stop after a QP failure: {m}"),
        Ending::StateFailed(m) => format!("a state failed: {m}"),
    }
}

fn step(args: &StepArgs) -> Result<()> {
    let path = args.manifest.clone().unwrap_or_else(default_manifest);
    let options = SessionOptions {
        seed: args.seed,
        ..Default::default()
    };
    let mut session = Session::open(&path, &options)?;
    let runner = &mut session.runner;
    // The bench decides how long it runs; the end of the FSM is checked below.
    runner.duration = None;
    runner.controller.set_solver(args.solver.make());
    let last_write_us = Arc::new(AtomicU64::new(0));
    let inner = std::mem::replace(
        &mut runner.interface,
        Box::new(tact_framework::interface::KinematicInterface),
    );
    runner.interface = Box::new(TimedWrite {
        inner,
        last_write_us: last_write_us.clone(),
    });
    let state = |r: &tact_framework::runner::Runner| {
        r.fsm
            .as_ref()
            .and_then(|f| f.current_state())
            .map(str::to_string)
    };
    let n = args.steps as usize;
    let (mut build, mut solve, mut total, mut cycle) = (
        Vec::with_capacity(n),
        Vec::with_capacity(n),
        Vec::with_capacity(n),
        Vec::with_capacity(n),
    );
    let (mut write, mut own_cycle) = (Vec::with_capacity(n), Vec::with_capacity(n));
    let mut states: Vec<String> = Vec::new();
    let mut ended = None;
    for i in 0..(args.warmup + args.steps) {
        if i == args.warmup {
            runner.reset_phase_times();
        }
        let t0 = Instant::now();
        let go_on = runner.cycle()?;
        let dt = t0.elapsed().as_secs_f64() * 1e6;
        if i >= args.warmup && go_on {
            let t = runner.controller.timings();
            build.push(t.build_us);
            solve.push(t.solve_us);
            total.push(t.total_us);
            cycle.push(dt);
            let w = f64::from_bits(last_write_us.load(Ordering::Relaxed));
            write.push(w);
            own_cycle.push(dt - w);
            if let Some(s) = state(runner) {
                if !states.contains(&s) {
                    states.push(s);
                }
            }
        }
        if !go_on {
            ended = runner.ending().map(ending_text);
            break;
        }
    }
    runner.interface.stop(&mut runner.controller);
    let ctl = &runner.controller;
    let size = ctl.last_problem();
    let out = json!({
        "manifest": path.display().to_string(),
        "interface": runner.interface.name(),
        "solver": ctl.solver_name(),
        "dt": ctl.dt,
        "steps": cycle.len(),
        "warmup": args.warmup,
        "ended": ended,
        "states": states,
        "robots": ctl.robots.iter().map(|r| json!({"name": r.name, "nv": r.model.nv})).collect::<Vec<_>>(),
        "tasks": ctl.task_names(),
        "constraints": ctl.constraint_names(),
        "nvars": size.map(|p| p.num_vars()),
        "ncons": size.map(|p| json!({
            "equalities": p.num_eq(),
            "inequalities": p.num_ineq(),
            "bounded_vars": (0..p.num_vars())
                .filter(|&i| p.lb[i].is_finite() || p.ub[i].is_finite())
                .count(),
        })),
        "build_us": summary(&mut build),
        "solve_us": summary(&mut solve),
        "total_us": summary(&mut total),
        "cycle_us": summary(&mut cycle),
        "write_us": summary(&mut write),
        "controller_cycle_us": summary(&mut own_cycle),
        "phases": runner.phase_times().summary().iter().map(|p| json!({
            "phase": p.phase, "median_us": p.median_us, "p99_us": p.p99_us, "samples": p.samples,
        })).collect::<Vec<_>>(),
    });
    println!("{out}");
    if let Some(why) = ended {
        bail!(
            "{}: the run ended during the bench ({why}) after {} of {} timed cycles: the \
             figures above are not of the scenario's steady state; give fewer --steps",
            path.display(),
            cycle.len(),
            args.steps
        );
    }
    Ok(())
}
