//! `tact qp …`: work with QP dumps (`Controller::last_problem().to_json_string()`).
//!
//! # Command
//!
//! ```text
//! tact qp replay DUMP.json [--solver active-set|clarabel] [--repeat N]
//!                [--max-iterations N] [--time-limit SECONDS]
//! ```
//!
//! Loads a problem in the JSON dump format of `tact_framework::qp::QpProblem` and solves
//! it `N` times (default 1), each time with a **fresh solver** (a cold start: no warm
//! start carries over between repetitions, so the timing is what a first solve costs).
//! `--max-iterations` and `--time-limit` replace the solver's iteration cap and per-solve
//! time budget (defaults: the active-set solver's `50 + 5·(n + constraint slots)`,
//! clarabel's 200; 1 s for both).
//! It prints one JSON object on stdout:
//!
//! ```json
//! {"status": "Solved", "x": [..], "objective": -1.25, "solve_us_median": 41.2,
//!  "iterations": 7, "solver": "active-set", "start": "cold", "repeat": 1,
//!  "num_vars": 20, "num_eq": 0, "num_ineq": 3, "max_violation": 0.0}
//! ```
//!
//! `status` is the solver's verdict, one of `Solved`, `SolvedInaccurate`, `Infeasible`,
//! `Unbounded`, `NonConvex`, `IterationLimit`, `TimeLimit`, `NumericalError` (see
//! `tact_framework::qp::QpStatus`); when the solver knows more than the status (which pivot
//! of `H` is negative, which limit was hit) the object also has a `diagnostic` string. `x`,
//! `objective` and `iterations` are those of the last repetition (`x` is the last iterate
//! when not solved; non-finite numbers are written `null`); `max_violation` is the largest
//! constraint violation at `x`.
//!
//! Exit status: 0 when the status is `Solved` or `SolvedInaccurate` (`x` is usable); 1
//! otherwise. When the problem was solved but not to a usable `x`, the JSON object is still
//! printed on stdout and stderr says which status, so scripts can tell the two failures
//! apart by whether stdout is empty. A file that cannot be read or is not a valid dump
//! (malformed JSON, an unknown key, wrong sizes, NaN or a forbidden infinity, crossed
//! bounds) exits 1 with a message naming the file and what is wrong, and prints nothing on
//! stdout.

use anyhow::{Context, Result};
use clap::{Args, Subcommand, ValueEnum};
use serde_json::json;
use std::path::PathBuf;
use std::time::{Duration, Instant};
use tact_framework::qp::{ActiveSetSolver, ClarabelSolver, QpProblem, QpSolver};

/// `tact qp` subcommands.
#[derive(Debug, Subcommand)]
pub enum QpCommand {
    /// Solve a QP dump and print the solution and the solve time as JSON.
    Replay(ReplayArgs),
}

/// A QP backend selectable on the command line.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum SolverChoice {
    /// The dense dual active-set solver (the control default).
    ActiveSet,
    /// The clarabel interior-point solver (the reference backend).
    Clarabel,
}

impl SolverChoice {
    /// A fresh solver of this kind.
    pub fn make(self) -> Box<dyn QpSolver + Send> {
        self.make_with(None, None)
    }

    /// A fresh solver of this kind with the given iteration cap and time budget (`None`:
    /// the solver's defaults).
    pub fn make_with(
        self,
        max_iterations: Option<u32>,
        time_limit: Option<Duration>,
    ) -> Box<dyn QpSolver + Send> {
        match self {
            SolverChoice::ActiveSet => {
                let mut s = ActiveSetSolver::new();
                if let Some(n) = max_iterations {
                    s = s.with_max_iterations(n as usize);
                }
                if let Some(t) = time_limit {
                    s = s.with_time_limit(Some(t));
                }
                Box::new(s)
            }
            SolverChoice::Clarabel => {
                let mut s = ClarabelSolver::new();
                if let Some(n) = max_iterations {
                    s = s.with_max_iterations(n);
                }
                if let Some(t) = time_limit {
                    s = s.with_time_limit(Some(t));
                }
                Box::new(s)
            }
        }
    }
}

/// Arguments of `tact qp replay`.
#[derive(Debug, Args)]
pub struct ReplayArgs {
    /// The QP dump (JSON, as written by `QpProblem::to_json_string`).
    pub dump: PathBuf,
    /// The solver to use.
    #[arg(long, value_enum, default_value = "active-set")]
    pub solver: SolverChoice,
    /// Number of solves (each with a fresh solver); the median time is reported.
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..))]
    pub repeat: u32,
    /// Iteration cap of each solve (default: the solver's own).
    #[arg(long)]
    pub max_iterations: Option<u32>,
    /// Wall-time budget of each solve in seconds (default: 1).
    #[arg(long, value_parser = parse_seconds)]
    pub time_limit: Option<Duration>,
}

/// A non-negative, finite number of seconds.
fn parse_seconds(s: &str) -> Result<Duration, String> {
    let v: f64 = s
        .parse()
        .map_err(|_| format!("`{s}` is not a number of seconds"))?;
    Duration::try_from_secs_f64(v)
        .map_err(|_| format!("`{s}` is not a non-negative, finite number of seconds"))
}

/// Runs a `tact qp` subcommand.
pub fn run(cmd: QpCommand) -> Result<()> {
    match cmd {
        QpCommand::Replay(args) => replay(&args),
    }
}

/// The median of `v` (sorted in place; `v` is not empty).
fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

/// A number for JSON: non-finite values become `null`.
fn number(x: f64) -> serde_json::Value {
    if x.is_finite() {
        json!(x)
    } else {
        serde_json::Value::Null
    }
}

fn replay(args: &ReplayArgs) -> Result<()> {
    let path = args.dump.display();
    let text = std::fs::read_to_string(&args.dump)
        .with_context(|| format!("cannot read QP dump {path}"))?;
    let problem = QpProblem::from_json_str(&text)
        .with_context(|| format!("{path} is not a valid QP dump"))?;
    let mut times = Vec::with_capacity(args.repeat as usize);
    let mut last = None;
    let mut name = "";
    for _ in 0..args.repeat {
        // A fresh solver per repetition: every solve is a cold start.
        let mut solver = args.solver.make_with(args.max_iterations, args.time_limit);
        name = solver.name();
        let t0 = Instant::now();
        let solution = solver
            .solve(&problem)
            .with_context(|| format!("solver `{}` refused the QP in {path}", solver.name()))?;
        times.push(t0.elapsed().as_secs_f64() * 1e6);
        last = Some((solution, solver.diagnostic().map(str::to_owned)));
    }
    let (s, diagnostic) = last.context("no solve ran")?;
    let mut out = json!({
        "status": s.status.name(),
        "x": s.x.iter().map(|&v| number(v)).collect::<Vec<_>>(),
        "objective": number(s.objective),
        "solve_us_median": median(&mut times),
        "iterations": s.iterations,
        "solver": name,
        "start": "cold",
        "repeat": args.repeat,
        "num_vars": problem.num_vars(),
        "num_eq": problem.num_eq(),
        "num_ineq": problem.num_ineq(),
        "max_violation": number(problem.max_violation(&s.x)),
    });
    if let Some(d) = &diagnostic {
        out["diagnostic"] = json!(d);
    }
    println!("{out}");
    if !s.status.is_solved() {
        let why = diagnostic.map(|d| format!(" ({d})")).unwrap_or_default();
        anyhow::bail!(
            "solver `{name}` did not solve the QP in {path}: status {}{why}",
            s.status
        );
    }
    Ok(())
}
