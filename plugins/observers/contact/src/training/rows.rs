//! Training rows from logs: the target `clamp(q_d[k − 1]) − q[k]` and the features of log
//! row `k − 1` (see the [module docs](super)).

use std::path::Path;

use anyhow::{anyhow, bail, Context, Result};
use tact_framework::model::JointKind;
use tact_framework::RootJoint;

use super::logs::{column, LoggedRobot, RunLog};
use crate::features::{friction_play_column, Feature, FeatureError, FeatureSpec, Quantity};
use crate::model::Dataset;
use crate::model_set::Mirror;

/// Training rows and where each came from.
pub(super) struct Rows {
    /// The data set.
    pub(super) data: Dataset,
    /// Per row: (run index, joint, log row), for `--dump-rows`.
    pub(super) origin: Vec<(usize, String, usize)>,
    /// Rows left out for a non-finite value.
    pub(super) skipped: usize,
}

/// The training rows of `joints` (all of one motor type) from `runs`; see the module docs.
/// The joints in `mirrored` are read through `mirror` (features and target signed).
pub(super) fn build_rows(
    runs: &[RunLog],
    robot: &LoggedRobot,
    joints: &[String],
    spec: &FeatureSpec,
    mirror: &Mirror,
    mirrored: &[String],
) -> Result<Rows> {
    let mut features = Vec::new();
    let mut targets = Vec::new();
    let mut origin = Vec::new();
    let mut skipped = 0usize;
    for (ri, run) in runs.iter().enumerate() {
        // Gravity torques at the measured configurations, computed once per log if needed.
        let mut gravity: Option<Result<Vec<Vec<f64>>>> = None;
        for joint in joints {
            let b = robot
                .body(joint)
                .ok_or_else(|| anyhow!("robot '{}' has no joint '{joint}'", robot.name))?;
            let j = &robot.model.joints[b];
            let r = &robot.name;
            let q_d = column(run, &format!("{r}.q_d.{joint}"))?;
            let q = column(run, &format!("{r}.q.{joint}"))?;
            let flip = mirrored.contains(joint);
            let sign_of = |n: &str| if flip { mirror.sign(n) } else { 1.0 };
            let cols = spec
                .features
                .iter()
                .map(|f| {
                    robot.feature_joint(b, f)?.map_or(Ok(None), |n| {
                        let nj = &robot.model.joints[robot.body(&n).expect("a joint")];
                        let s = sign_of(&n);
                        // Row k − 1 of a feature holds what the observer holds in cycle k:
                        // the gravity at the configuration measured in cycle k.
                        let mut gravity_load = || -> Result<(Vec<f64>, f64)> {
                            let g = gravity.get_or_insert_with(|| measured_gravity(run, robot));
                            let g = g.as_ref().map_err(|e| anyhow!("{e:#}"))?;
                            let at = |k: usize| s * g[k.min(g.len() - 1)][nj.v_index];
                            Ok(((1..=g.len()).map(at).collect(), at(0)))
                        };
                        if f.quantity == Quantity::TauGMeas {
                            return Ok(Some(gravity_load()?.0));
                        }
                        if f.quantity.is_friction() {
                            // The load of cycle 0, taken in before the first row: the measured
                            // one, or a desired torque of 0 (nothing solved yet).
                            let (load, before) = if f.quantity == Quantity::FrictionPlay {
                                gravity_load()?
                            } else {
                                let c = column(run, &format!("{r}.tau_d.{n}"))?;
                                (c.iter().map(|x| s * x).collect(), 0.0)
                            };
                            let c = column(run, &format!("{r}.qdot_d.{n}"))?;
                            let v: Vec<f64> = c.iter().map(|x| s * x).collect();
                            return friction_play_column(&v, &load, before, nj.effort_limit)
                                .map(Some)
                                .ok_or_else(|| {
                                    anyhow!(FeatureError::NoEffort {
                                        feature: f.to_string(),
                                        robot: robot.name.clone(),
                                        joint: n.clone(),
                                    })
                                });
                        }
                        let c = column(run, &format!("{r}.{}.{n}", f.quantity.source().suffix()))?;
                        Ok(Some(feature_column(f, c, s)))
                    })
                })
                .collect::<Result<Vec<_>>>()?;
            let out_sign = sign_of(joint);
            for k in 1..q.len() {
                let target = out_sign * (q_d[k - 1].clamp(j.lower, j.upper) - q[k]);
                let x: Vec<f64> = cols
                    .iter()
                    .map(|c| c.as_ref().map_or(0.0, |c| c[k - 1]))
                    .collect();
                if !target.is_finite() || x.iter().any(|v| !v.is_finite()) {
                    skipped += 1;
                    continue;
                }
                features.push(x);
                targets.push(target);
                origin.push((ri, joint.clone(), k));
            }
        }
    }
    if features.is_empty() {
        bail!("no training row for joints {joints:?}");
    }
    let data = Dataset::new(features, targets, spec.names())?;
    Ok(Rows {
        data,
        origin,
        skipped,
    })
}

/// The gravity torques (one per velocity coordinate) at each log row's measured
/// configuration, `g(q_measured[k])` in row `k`. The observer computes row `k`'s in cycle
/// `k`, so a feature read at row `k − 1` (the desired-motion convention, see the module
/// docs) takes row `k`'s.
///
/// The root joint stays at its neutral pose: gravity is the same for every pose of a fixed
/// or planar base (a turn about the vertical and a shift in the floor plane); a free-flying
/// base's tilt is not in the training logs, so a free-flyer robot is refused.
pub(super) fn measured_gravity(run: &RunLog, robot: &LoggedRobot) -> Result<Vec<Vec<f64>>> {
    let model = &robot.model;
    if model
        .joints
        .iter()
        .any(|j| matches!(j.kind, JointKind::Root(RootJoint::FreeFlyer)))
    {
        bail!(
            "robot '{}' has a free-flying base, whose tilt changes the gravity torques: the \
             `tau_g_meas` features are for fixed or planar bases (choose other --features)",
            robot.name
        );
    }
    let cols = model
        .joints
        .iter()
        .enumerate()
        .filter(|&(b, j)| robot.is_actuated(b) && j.nq == 1)
        .map(|(_, j)| {
            Ok((
                j.q_index,
                column(run, &format!("{}.q.{}", robot.name, j.name))?,
            ))
        })
        .collect::<Result<Vec<_>>>()?;
    let mut data = tact_framework::dynamics::Data::new(model);
    let mut q = model.neutral();
    let n = run.log.len();
    let mut rows = Vec::with_capacity(n);
    for k in 0..n {
        for (i, c) in &cols {
            q[*i] = c[k];
        }
        rows.push(
            tact_framework::dynamics::gravity(model, &mut data, &q)
                .as_slice()
                .to_vec(),
        );
    }
    Ok(rows)
}

/// The values feature `f` takes after each log row, from its source column `c` read with
/// `sign`: the signed column itself, or for a memory quantity the recursion over it (the
/// same operations, in the same order, as `JointFeatures::advance`).
pub(super) fn feature_column(f: &Feature, c: &[f64], sign: f64) -> Vec<f64> {
    let q = f.quantity;
    if !q.has_memory() {
        return c.iter().map(|v| sign * v).collect();
    }
    let mut state = 0.0;
    c.iter()
        .map(|v| {
            state = q.advance(state, sign * v);
            state
        })
        .collect()
}
/// Writes the training rows: log, joint, log row, target, then every feature.
pub(super) fn dump_rows(
    path: &Path,
    runs: &[RunLog],
    data: &Dataset,
    origin: &[(usize, String, usize)],
) -> Result<()> {
    use std::fmt::Write as _;
    let mut s = format!("log,joint,row,target,{}\n", data.feature_names.join(","));
    for ((x, y), (ri, joint, k)) in data.features.iter().zip(&data.targets).zip(origin) {
        let _ = write!(s, "{},{joint},{k},{y:e}", runs[*ri].dir.display());
        for v in x {
            let _ = write!(s, ",{v:e}");
        }
        s.push('\n');
    }
    std::fs::write(path, s).with_context(|| format!("cannot write '{}'", path.display()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lagged_load_columns_follow_the_online_recursion() {
        // tau_d_ema and qddot_d_ema of a unit step: 1 − (1 − β)^(k+1) after sample k, with
        // the load rate β; read with sign −1 the negation, bit for bit.
        let beta = crate::features::LOAD_EMA_RATE;
        for name in ["self.tau_d_ema", "parent.qddot_d_ema"] {
            let f: Feature = name.parse().unwrap();
            assert_eq!(f.to_string(), name);
            let out = feature_column(&f, &[1.0; 30], 1.0);
            for (k, v) in out.iter().enumerate() {
                let want = 1.0 - (1.0 - beta).powi(k as i32 + 1);
                assert!((v - want).abs() < 1e-12, "{name} sample {k}: {v} vs {want}");
            }
            let neg = feature_column(&f, &[1.0; 30], -1.0);
            assert!(out
                .iter()
                .zip(&neg)
                .all(|(a, b)| a.to_bits() == (-b).to_bits()));
        }
    }

    #[test]
    fn memory_feature_columns_follow_the_online_recursion() {
        // qdot_d_dir: the last |q̇_d| > 0.02 rad/s sets the sign, rest keeps it; read with
        // sign −1 (a mirrored joint) it is the negation.
        let dir: Feature = "self.qdot_d_dir".parse().unwrap();
        let c = [0.0, 0.5, 0.01, 0.0, -0.3, 0.0];
        assert_eq!(
            feature_column(&dir, &c, 1.0),
            [0.0, 1.0, 1.0, 1.0, -1.0, -1.0]
        );
        assert_eq!(
            feature_column(&dir, &c, -1.0),
            [0.0, -1.0, -1.0, -1.0, 1.0, 1.0]
        );
        // qdot_d_ema of a unit step: 1 − (1 − β)^k after k samples.
        let ema: Feature = "self.qdot_d_ema".parse().unwrap();
        let out = feature_column(&ema, &[1.0; 20], 1.0);
        let beta = crate::features::EMA_RATE;
        for (k, v) in out.iter().enumerate() {
            assert!((v - (1.0 - (1.0 - beta).powi(k as i32 + 1))).abs() < 1e-12);
        }
    }
}
