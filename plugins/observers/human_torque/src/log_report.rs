//! The issue-17 report of a `tact run` log of the scaption scenario
//! (examples/assistance/scaption.toml): the `frail_person` agent, the `human_torque`
//! observer and `AssistTrial` phases.
//!
//! Read from the log: the phase (`assist.trial`: 0 the unassisted motion, k ≥ 1 trial k),
//! the person's measured joints (`R.q.*`, `R.qdot.*`), the observer's outputs (`assist.*`),
//! and from the run's manifest (kept in the log header) the person's and the observer's
//! keys.
//!
//! **The person's torque τ_h** is not logged (it is the simulated person's, unknown to the
//! controller); the report recovers it from the measured motion by inverse dynamics:
//! `τ_h(k) = M(q_k) (q̇_{k+1} − q̇_k)/δt + C(q_k, q̇_k) − τ_a(k)`. The person's torque is
//! held over each control period, so the mean acceleration over the period is the
//! velocity difference over δt (a velocity-based estimate, independent of the observer's
//! position-based eq. 5.11). The limb's other joints sit at their first logged values; the
//! model's root is taken as fixed and upright (as in the scenario).
//!
//! **The reference** is the agent's minimum-jerk raise, aligned in each phase on the motion
//! onset (the first sample whose elevation rate exceeds the observer's `onset_deg_s`, on the
//! reference and on the measured arm alike): the person starts after a reaction time the
//! log does not hold.

use crate::agent::FrailPersonConfig;
use crate::limb::Limb;
use crate::scaption::v1;
use anyhow::{bail, Context, Result};
use serde_json::{json, Value};
use std::path::Path;
use tact_framework::config::typed;
use tact_framework::log::LogReader;
use tact_framework::model::Model;

/// One phase of the run, as read from the log.
#[derive(Clone, Debug, Default)]
pub struct Phase {
    /// 0: unassisted; k: trial k.
    pub number: u32,
    /// Time (s) of each row.
    pub t: Vec<f64>,
    /// Elevation (rad).
    pub q: Vec<f64>,
    /// Elevation rate (rad/s).
    pub qd: Vec<f64>,
    /// Reference elevation (rad), aligned on the onset.
    pub q_ref: Vec<f64>,
    /// The person's torque (N·m), by inverse dynamics (NaN on the last row).
    pub tau_h: Vec<f64>,
    /// Columns `assist.*` by name, in row order (NaN where absent).
    pub assist: Vec<(String, Vec<f64>)>,
}

impl Phase {
    /// Column `assist.NAME` of the phase.
    pub fn signal(&self, name: &str) -> Option<&[f64]> {
        self.assist
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, v)| v.as_slice())
    }
}

/// The scenario's keys, read back from the manifest held in the log header.
#[derive(Clone, Debug)]
pub struct Scenario {
    /// The person's robot.
    pub robot: String,
    /// The person's agent keys.
    pub person: FrailPersonConfig,
    /// The observer's onset rate (deg/s).
    pub onset_deg_s: f64,
    /// The control period (s).
    pub dt: f64,
}

const ASSIST_COLUMNS: [&str; 8] = [
    "assisting",
    "tau_task",
    "tau_obs",
    "tau_pred",
    "w",
    "tau_hat",
    "tau_a",
    "force_n",
];

fn scenario(log: &LogReader, dir: &Path) -> Result<Scenario> {
    let meta = log
        .metadata()
        .with_context(|| format!("{}: the log header has no metadata", dir.display()))?;
    let source = meta["manifest"]
        .as_str()
        .with_context(|| format!("{}: the log header holds no manifest", dir.display()))?;
    let dt = meta["dt"]
        .as_f64()
        .with_context(|| format!("{}: the log header has no dt", dir.display()))?;
    let manifest: toml::Table = toml::from_str(source).context("the manifest in the log header")?;
    let agents = manifest
        .get("simulation")
        .and_then(|s| s.get("agents"))
        .and_then(|a| a.as_array())
        .cloned()
        .unwrap_or_default();
    let Some(mut person) = agents
        .iter()
        .filter_map(|a| a.as_table())
        .find(|a| a.get("type").and_then(|t| t.as_str()) == Some("frail_person"))
        .cloned()
    else {
        bail!(
            "{}: the run's manifest has no `[[simulation.agents]]` of type frail_person",
            dir.display()
        );
    };
    person.remove("type");
    let person: FrailPersonConfig = typed::read("simulation `agents` frail_person", &person)
        .map_err(|e| anyhow::anyhow!("{e}"))?;
    let onset_deg_s = manifest
        .get("observers")
        .and_then(|o| o.as_array())
        .and_then(|o| {
            o.iter()
                .filter_map(|t| t.as_table())
                .find(|t| t.get("type").and_then(|t| t.as_str()) == Some("human_torque"))
        })
        .and_then(|t| t.get("onset_deg_s"))
        .and_then(|v| v.as_float().or_else(|| v.as_integer().map(|i| i as f64)))
        .unwrap_or(10.0);
    Ok(Scenario {
        robot: person.robot.clone(),
        person,
        onset_deg_s,
        dt,
    })
}

/// Reads the phases of a scenario log; `model` is the person's model (the log names it but
/// does not hold it).
pub fn read_phases(dir: &Path, model: Model) -> Result<(Scenario, Vec<Phase>)> {
    let log = LogReader::open(dir).map_err(|e| anyhow::anyhow!("{e}"))?;
    let sc = scenario(&log, dir)?;
    let joint = &sc.person.joint;
    let q = column(&log, dir, &format!("{}.q.{joint}", sc.robot))?;
    let qd = column(&log, dir, &format!("{}.qdot.{joint}", sc.robot))?;
    let trial = column(&log, dir, "assist.trial")?;
    let applied = log.numbers("assist.tau_a_applied");
    let t = log.time();
    if t.is_empty() {
        bail!("{}: the log has no rows", dir.display());
    }
    // The limb's locked joints at their first logged values.
    let mut posture = Vec::new();
    for j in model.actuated_joints() {
        if &j.name == joint {
            continue;
        }
        if let Some(v) = log.numbers(&format!("{}.q.{}", sc.robot, j.name)) {
            posture.push((j.name.clone(), v[0]));
        }
    }
    let mut limb = Limb::new(model, &posture, std::slice::from_ref(joint))?;
    let mut assist_cols = Vec::new();
    for name in ASSIST_COLUMNS {
        assist_cols.push((name, log.numbers(&format!("assist.{name}"))));
    }
    let sconf = sc.person.scaption(sc.dt);
    let mj = sconf.minimum_jerk();
    let onset = sc.onset_deg_s.to_radians();
    // The reference's own onset time.
    let ref_onset = (0..)
        .map(|k| k as f64 * sc.dt)
        .take_while(|&tr| tr <= mj.duration)
        .find(|&tr| mj.eval(tr).1 >= onset)
        .context("the reference never reaches the onset rate")?;
    let mut phases: Vec<Phase> = Vec::new();
    let mut k = 0;
    while k < t.len() {
        // NaN (before the first phase) and −1 (between phases) are no phase.
        if trial[k].is_nan() || trial[k] < 0.0 {
            k += 1;
            continue;
        }
        let number = trial[k];
        let start = k;
        while k < t.len() && trial[k] == number {
            k += 1;
        }
        let rows = start..k;
        let mut p = Phase {
            number: number as u32,
            t: t[rows.clone()].to_vec(),
            q: q[rows.clone()].to_vec(),
            qd: qd[rows.clone()].to_vec(),
            ..Phase::default()
        };
        for i in rows.clone() {
            let tau = if i + 1 < t.len() {
                let qdd = (qd[i + 1] - qd[i]) / sc.dt;
                let a = applied.map_or(0.0, |a| if a[i].is_finite() { a[i] } else { 0.0 });
                limb.inverse_dynamics(&v1(q[i]), &v1(qd[i]), &v1(qdd))[0] - a
            } else {
                f64::NAN
            };
            p.tau_h.push(tau);
        }
        let shift =
            p.qd.iter()
                .position(|&v| v >= onset)
                .map(|i| p.t[i] - ref_onset);
        p.q_ref =
            p.t.iter()
                .map(|&ti| shift.map_or(f64::NAN, |s| mj.eval(ti - s).0))
                .collect();
        for &(name, values) in &assist_cols {
            let v = values.map_or_else(|| vec![f64::NAN; rows.len()], |v| v[rows.clone()].to_vec());
            p.assist.push((name.to_string(), v));
        }
        phases.push(p);
    }
    Ok((sc, phases))
}

fn column<'a>(log: &'a LogReader, dir: &Path, name: &str) -> Result<&'a [f64]> {
    log.numbers(name)
        .with_context(|| format!("{}: the log has no column `{name}`", dir.display()))
}

/// The time (s) of the largest |τ_h| in `rows`, and that |τ_h| (N·m).
fn peak_torque(p: &Phase, rows: std::ops::Range<usize>) -> (f64, f64) {
    rows.filter(|&i| p.tau_h[i].is_finite())
        .map(|i| (p.t[i], p.tau_h[i].abs()))
        .fold((f64::NAN, 0.0), |a, b| if b.1 > a.1 { b } else { a })
}

fn max_abs(v: impl Iterator<Item = f64>) -> f64 {
    v.filter(|x| x.is_finite())
        .map(f64::abs)
        .fold(0.0, f64::max)
}

/// The rows of a phase inside the reference's raise and hold: from the first row where the
/// aligned reference leaves the rest angle, for `raise_s + hold_s` (the lowering back to
/// rest is the person's own business and not assisted).
fn motion_window(p: &Phase, sc: &Scenario) -> std::ops::Range<usize> {
    let window = sc.person.raise_s.get() + sc.person.hold_s.get();
    let rest = sc.person.rest_deg.get().to_radians();
    let Some(first) = p
        .q_ref
        .iter()
        .position(|&r| r.is_finite() && r > rest + 1e-12)
    else {
        return 0..0;
    };
    let t0 = p.t[first];
    let end = (first..p.t.len())
        .find(|&i| p.t[i] - t0 > window)
        .unwrap_or(p.t.len());
    first..end
}

/// Peak (deg, over the phase) and tracking RMS (deg, over the motion window) of a phase.
fn motion_metrics(p: &Phase, sc: &Scenario) -> (f64, f64) {
    let peak =
        p.q.iter()
            .copied()
            .fold(f64::NEG_INFINITY, f64::max)
            .to_degrees();
    let w = motion_window(p, sc);
    let n = w.len();
    let sum: f64 = w.map(|i| (p.q[i] - p.q_ref[i]).powi(2)).sum();
    let rms = if n == 0 {
        f64::NAN
    } else {
        (sum / n as f64).sqrt().to_degrees()
    };
    (peak, rms)
}

/// The JSON report (issue 17 §8) of a scenario log.
pub fn log_report(dir: &Path, model: Model) -> Result<Value> {
    let (sc, phases) = read_phases(dir, model)?;
    let limit = sc.person.frailty_limit_nm.get();
    let Some(unassisted) = phases.iter().find(|p| p.number == 0) else {
        bail!(
            "{}: the log has no unassisted phase (assist.trial = 0)",
            dir.display()
        );
    };
    let (u_peak, u_rms) = motion_metrics(unassisted, &sc);
    let mut trials = Vec::new();
    for p in phases.iter().filter(|p| p.number >= 1) {
        let (peak, rms) = motion_metrics(p, &sc);
        let sc = &sc;
        let assisting = p.signal("assisting").unwrap_or(&[]);
        // The observer runs before the FSM in a control cycle: a phase's first row still
        // holds the previous phase's outputs.
        let Some(on) = assisting
            .iter()
            .skip(1)
            .position(|&a| a == 1.0)
            .map(|i| i + 1)
        else {
            bail!("trial {}: assistance never started", p.number);
        };
        let tau_hat = p.signal("tau_hat").unwrap_or(&[]);
        let tau_task = p.signal("tau_task").unwrap_or(&[]);
        let w = motion_window(p, sc);
        let crossover = (on..w.end)
            .find(|&i| p.tau_h[i].abs() > tau_task[i].abs())
            .map(|i| p.t[i] - p.t[on]);
        let in_window = |name: &str| -> Vec<f64> {
            p.signal(name)
                .map_or_else(Vec::new, |v| v[w.clone()].to_vec())
        };
        trials.push(json!({
            "trial": p.number,
            "onset_s": p.t[on] - p.t[0],
            "onset_w": p.signal("w").map_or(f64::NAN, |w| w[on]),
            "onset_tau_pred_nm": p.signal("tau_pred").map_or(f64::NAN, |v| v[on]),
            "onset_tau_hat_nm": tau_hat[on],
            "onset_tau_h_nm": p.tau_h[on],
            "init_guess_error_nm": (tau_hat[on] - p.tau_h[on]).abs(),
            "crossover_s": crossover,
            "tracking_rms_deg": rms,
            "peak_deg": peak,
            "max_force_n": max_abs(in_window("force_n").into_iter()),
            "max_tau_a_target_nm": max_abs(in_window("tau_a").into_iter()),
            "max_torque_ratio": peak_torque(p, w.clone()).1 / limit,
            "max_torque_t": peak_torque(p, w.clone()).0,
        }));
    }
    let e = |i: usize| {
        trials
            .get(i)
            .and_then(|t| t["init_guess_error_nm"].as_f64())
    };
    let reduction = match (e(0), e(1)) {
        (Some(a), Some(b)) => json!(a / b),
        _ => Value::Null,
    };
    Ok(json!({
        "loop": "simulator: frail_person agent, human_torque observer; τ_a* computed and published, not applied (no MQP realisation yet)",
        "reference": {"peak_deg": sc.person.peak_deg.get()},
        "unassisted": {
            "peak_deg": u_peak,
            "tracking_rms_deg": u_rms,
            "max_torque_ratio": peak_torque(unassisted, motion_window(unassisted, &sc)).1 / limit,
            "max_torque_t": peak_torque(unassisted, motion_window(unassisted, &sc)).0,
        },
        "trials": trials,
        "init_guess_error_reduction": reduction,
    }))
}
