//! `tact pg …`: posture generation on a human point cloud (thesis Ch. 3), the surface part.
//!
//! # Commands
//!
//! ```text
//! tact pg fit-surface CLOUD.ply --out SURFACE.json [--degree 3] [--control-u 10]
//!                     [--control-v 8] [--smoothing 1e-3] [--trim-control 24]
//!                     [--viewpoint X,Y,Z]
//! tact pg eval-surface SURFACE.json --uv UV.json --out OUT.json
//! tact pg solve MANIFEST.toml --out RESULT.json
//! ```
//!
//! `solve` runs the posture generator (eq. 3.1, 3.5) on the manifest's scenario: the
//! person's synthetic depth view from the guess' camera, split into the 16 part clouds, the
//! contact parts' surfaces and trims, the hulls, and the SQP from the task-aware guess. It
//! writes RESULT.json (`status`, `iterations`, `time_ms`, `q`, `base`, `contacts`,
//! `violations`, the independent `check`, ...), the clouds as `cloud_PART.ply` and each
//! fitted contact surface as `surface_PART.json` beside it, and exits 1 unless converged.
//!
//! `fit-surface` reads an ASCII or binary PLY cloud (float or double x, y, z in metres),
//! fits a B-spline surface (eq. 3.2) and a closed trimming curve in its (u, v) space (eq.
//! 3.3), and writes `{"degree_u", "degree_v", "knots_u", "knots_v", "control_points"
//! ([i][j] = [x, y, z], i the u-index), "weights" (all 1), "trim": {"degree", "knots",
//! "control_points": [[u, v], ...]}, "fit": {"mse_m2", "max_error_m", "points", "trim_mse"}}`.
//! Knots are full clamped vectors on [0, 1]; the trimming curve's knots are uniform and
//! unclamped with its last `degree` control points repeating the first (a closed curve on
//! [0, 1]). The normal du × dv at the domain's centre points towards `--viewpoint` (default
//! the origin: a depth camera's cloud is in its frame). It prints the figures on stdout.
//!
//! `eval-surface` evaluates such a surface (`trim` and `fit` optional) at UV.json's
//! `{"uv": [[u, v], ...]}` and writes `{"points", "du", "dv", "normals"}` (3-vectors,
//! normals du × dv, unit). Errors name the file and the key or index at fault; exit 1.

use anyhow::{anyhow, Context, Result};
use clap::{Args, Subcommand};
use std::path::{Path, PathBuf};
use tact_posture_generation::{fit, fit_cloud, format, ply, trim};

/// `tact pg` subcommands.
#[derive(Debug, Subcommand)]
pub enum PgCommand {
    /// Fit a trimmed B-spline surface to a PLY point cloud.
    FitSurface(FitArgs),
    /// Evaluate a surface file at (u, v) pairs: points, derivatives, normals.
    EvalSurface(EvalArgs),
    /// Solve a posture-generation manifest (examples/posture/*.toml).
    Solve(SolveArgs),
    /// Render a scene's depth camera view and segment it into 16 body-part sub-clouds.
    Perceive(super::pg_perceive::PerceiveArgs),
}

/// Arguments of `tact pg solve`.
#[derive(Debug, Args)]
pub struct SolveArgs {
    /// The manifest (TOML: task, guess, human, scene, solver).
    pub manifest: PathBuf,
    /// Where to write RESULT.json (clouds and surfaces go beside it).
    #[arg(long)]
    pub out: PathBuf,
}

/// Arguments of `tact pg fit-surface`.
#[derive(Debug, Args)]
pub struct FitArgs {
    /// The point cloud (PLY, ASCII or binary, x/y/z float or double, metres).
    pub cloud: PathBuf,
    /// Where to write the surface (JSON).
    #[arg(long)]
    pub out: PathBuf,
    /// Degree in u and v.
    #[arg(long, default_value_t = fit::FitOptions::default().degree)]
    pub degree: usize,
    /// Control points along the cloud's longest axis.
    #[arg(long, default_value_t = fit::FitOptions::default().control_u)]
    pub control_u: usize,
    /// Control points along its second axis.
    #[arg(long, default_value_t = fit::FitOptions::default().control_v)]
    pub control_v: usize,
    /// Bending penalty relative to the data term.
    #[arg(long, default_value_t = fit::FitOptions::default().smoothing)]
    pub smoothing: f64,
    /// Distinct control points of the closed trimming curve.
    #[arg(long, default_value_t = trim::TrimOptions::default().control)]
    pub trim_control: usize,
    /// The camera position the surface's normals face, in the cloud's frame (m).
    #[arg(
        long,
        value_delimiter = ',',
        default_values_t = [0.0, 0.0, 0.0],
        allow_negative_numbers = true
    )]
    pub viewpoint: Vec<f64>,
}

/// Arguments of `tact pg eval-surface`.
#[derive(Debug, Args)]
pub struct EvalArgs {
    /// The surface (JSON of `tact pg fit-surface`).
    pub surface: PathBuf,
    /// The parameters: `{"uv": [[u, v], ...]}`.
    #[arg(long)]
    pub uv: PathBuf,
    /// Where to write `{"points", "du", "dv", "normals"}`.
    #[arg(long)]
    pub out: PathBuf,
}

/// Runs a `tact pg` subcommand.
pub fn run(cmd: PgCommand) -> Result<()> {
    match cmd {
        PgCommand::FitSurface(args) => fit_surface(args),
        PgCommand::EvalSurface(args) => eval_surface(args),
        PgCommand::Solve(args) => solve(args),
        PgCommand::Perceive(args) => super::pg_perceive::run(args),
    }
}

fn solve(args: SolveArgs) -> Result<()> {
    use tact_posture_generation::{problem::PgProblem, solve};
    let problem = PgProblem::from_file(&args.manifest).map_err(|e| anyhow!(e))?;
    let t0 = std::time::Instant::now();
    let (clouds, eye) =
        solve::synthetic_view(&problem).map_err(|e| anyhow!("{}: {e}", args.manifest.display()))?;
    let perception = t0.elapsed().as_secs_f64() * 1e3;
    let mut result = solve::solve(&problem, &clouds, eye)
        .map_err(|e| anyhow!("{}: {e}", args.manifest.display()))?;
    result.time_ms.perception = perception;
    result.time_ms.total += perception;
    let dir = args
        .out
        .parent()
        .filter(|d| !d.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    write_json(&args.out, &result)?;
    for (part, cloud) in clouds.iter() {
        let path = dir.join(format!("cloud_{part}.ply"));
        ply::write(&path, cloud, ply::PlyFormat::BinaryLittleEndian)
            .with_context(|| format!("cannot write {}", path.display()))?;
    }
    for (fit, c) in result.fits.iter().zip(&result.contacts) {
        write_json(
            &dir.join(format!("surface_{}.json", c.part)),
            &fit.to_file(),
        )?;
    }
    println!(
        "{}: {} in {} iterations ({:.1} ms PG, {:.1} ms total); independent check: equality {:.2e} ({}), inequality {:.2e} ({}); wrote {}",
        args.manifest.display(),
        result.status,
        result.iterations,
        result.time_ms.pg,
        result.time_ms.total,
        result.check.equality,
        result.check.worst_equality,
        result.check.inequality,
        result.check.worst_inequality,
        args.out.display()
    );
    if result.status != "converged" {
        return Err(anyhow!(
            "{}: the posture generator did not converge: {} ({})",
            args.manifest.display(),
            result.status,
            result.message.unwrap_or_default()
        ));
    }
    Ok(())
}

fn fit_surface(args: FitArgs) -> Result<()> {
    if args.viewpoint.len() != 3 {
        return Err(anyhow!(
            "--viewpoint takes three numbers X,Y,Z (m), got {}",
            args.viewpoint.len()
        ));
    }
    let points = ply::read(&args.cloud)?;
    let surface = fit::FitOptions {
        degree: args.degree,
        control_u: args.control_u,
        control_v: args.control_v,
        smoothing: args.smoothing,
        viewpoint: Some(nalgebra::Vector3::new(
            args.viewpoint[0],
            args.viewpoint[1],
            args.viewpoint[2],
        )),
        ..fit::FitOptions::default()
    };
    let trim = trim::TrimOptions {
        control: args.trim_control,
        ..trim::TrimOptions::default()
    };
    let result = fit_cloud(&points, &surface, &trim)
        .map_err(|e| anyhow!("{}: {e}", args.cloud.display()))?;
    let file = result.to_file();
    write_json(&args.out, &file)?;
    println!(
        "{} points: surface MSE {:.4} mm², max error {:.3} mm; trimming curve MSE {:.3e}; wrote {}",
        points.len(),
        result.surface.mse_m2 * 1e6,
        result.surface.max_error_m * 1e3,
        result.trim.mse,
        args.out.display()
    );
    Ok(())
}

fn eval_surface(args: EvalArgs) -> Result<()> {
    let file: format::SurfaceFile = read_json(&args.surface)?;
    let surface = file
        .surface()
        .map_err(|e| anyhow!("{}: {e}", args.surface.display()))?;
    file.trim_curve()
        .map_err(|e| anyhow!("{}: {e}", args.surface.display()))?;
    let uv: format::UvFile = read_json(&args.uv)?;
    let out =
        format::evaluate_all(&surface, &uv).map_err(|e| anyhow!("{}: {e}", args.uv.display()))?;
    write_json(&args.out, &out)
}

fn read_json<T: serde::de::DeserializeOwned>(path: &Path) -> Result<T> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))?;
    // serde_json's message names the key at fault and the line and column.
    serde_json::from_str(&text).map_err(|e| anyhow!("{}: {e}", path.display()))
}

fn write_json<T: serde::Serialize>(path: &Path, value: &T) -> Result<()> {
    let text = serde_json::to_string_pretty(value)?;
    std::fs::write(path, text + "\n").with_context(|| format!("cannot write {}", path.display()))
}
