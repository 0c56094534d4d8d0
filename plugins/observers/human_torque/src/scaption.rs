//! The seated shoulder scaption (§5.4.1): the reference motion, its task torque (eq. 5.1),
//! and the frail person who tracks it with too little strength.
//!
//! **Posture.** The human model stands in a T-pose at q = 0 with the right arm along −y.
//! `RArm_0 = 1.57` (its upper limit, 90° about x) lowers the arm along the trunk; `RArm_1`
//! then turns the plane of elevation about the vertical and `RArm_2` raises the arm in that
//! plane: with `RArm_0` at 90°, the angle between the arm and the downward vertical is
//! exactly `RArm_2` (shoulder height is 90°), and the plane is `RArm_1` from straight ahead
//! (negative: outwards for the right arm). The default plane is −60°: the scapular plane,
//! 30° forward of the frontal plane, where scaption is done (clinical exercise sheets,
//! e.g. MSD Manuals' "standing shoulder scaption": "move arm forward approximately 30°").
//! Every other joint stays at its posture value (the pelvis is welded to the chair: a fixed
//! root), as in the thesis, which moved only the shoulder.
//!
//! **Reference (full strength).** A minimum-jerk raise (Flash & Hogan 1985) from the rest
//! angle to shoulder height in `raise_s` seconds, then a hold. The default 2.0 s is the
//! 2-second concentric phase of the slow, controlled tempo that rehabilitation
//! exercises prescribe; it gives a peak angular speed of 1.875 × 90° / 2 s = 84°/s. The
//! UI-PRMD recordings the thesis used are not reachable here; this is the stand-in the
//! issue asks for, and its timing is a stated choice, not a measured one.
//!
//! **Frail person.** A torque controller that tracks the reference with the reference's
//! inverse-dynamics torque as feed-forward plus a PD on the tracking error, saturated at the
//! frailty limit (N·m, from the configuration), plus seeded Gaussian torque noise
//! (tremor) added before the saturation, so the limit is never exceeded. When the
//! gravity torque of the arm exceeds the limit, the arm stalls.

use crate::limb::Limb;
use anyhow::{bail, Result};
use nalgebra::DVector;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// The scaption experiment: posture, reference timing, frailty and noise.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ScaptionConfig {
    /// The shoulder joint that raises the arm.
    pub joint: String,
    /// Values (deg) of the other joints that differ from 0.
    pub posture_deg: BTreeMap<String, f64>,
    /// Elevation at rest (deg).
    pub rest_deg: f64,
    /// Elevation reached by the reference: shoulder height (deg).
    pub peak_deg: f64,
    /// Duration of the minimum-jerk raise (s).
    pub raise_s: f64,
    /// Time simulated after the raise (s).
    pub hold_s: f64,
    /// Control period (s): the human model's, as in tact-human.
    pub period_s: f64,
    /// Integration sub-steps per control period (the person's torque is held over them).
    pub substeps: usize,
    /// The person's torque capacity at the shoulder (N·m): the frailty limit.
    pub frailty_limit_nm: f64,
    /// Stiffness of the person's tracking controller (N·m/rad).
    pub kp: f64,
    /// Damping of the person's tracking controller (N·m·s/rad).
    pub kd: f64,
    /// Standard deviation of the person's torque noise (N·m).
    pub torque_noise_nm: f64,
    /// Seed of the noise (trial k uses seed + k).
    pub seed: u64,
}

impl Default for ScaptionConfig {
    fn default() -> Self {
        ScaptionConfig {
            joint: "RArm_2".into(),
            posture_deg: BTreeMap::from([
                ("RArm_0".into(), 1.57f64.to_degrees()),
                ("RArm_1".into(), -60.0),
            ]),
            rest_deg: 0.0,
            peak_deg: 90.0,
            raise_s: 2.0,
            hold_s: 1.5,
            period_s: 0.012,
            substeps: 12,
            frailty_limit_nm: 6.0,
            kp: 40.0,
            kd: 4.0,
            torque_noise_nm: 0.05,
            seed: 7,
        }
    }
}

impl ScaptionConfig {
    /// Refuses values that make no experiment, naming the key.
    pub fn validate(&self) -> Result<()> {
        let positive = [
            ("raise_s", self.raise_s),
            ("period_s", self.period_s),
            ("frailty_limit_nm", self.frailty_limit_nm),
        ];
        for (key, v) in positive {
            if !(v > 0.0 && v.is_finite()) {
                bail!("scaption.{key} = {v}: must be a finite number > 0");
            }
        }
        let non_negative = [
            ("hold_s", self.hold_s),
            ("kp", self.kp),
            ("kd", self.kd),
            ("torque_noise_nm", self.torque_noise_nm),
        ];
        for (key, v) in non_negative {
            if !(v >= 0.0 && v.is_finite()) {
                bail!("scaption.{key} = {v}: must be a finite number ≥ 0");
            }
        }
        if self.substeps == 0 {
            bail!("scaption.substeps = 0: must be ≥ 1");
        }
        if self.peak_deg.is_nan() || self.rest_deg.is_nan() || self.peak_deg <= self.rest_deg {
            bail!(
                "scaption.peak_deg = {} must be above rest_deg = {}",
                self.peak_deg,
                self.rest_deg
            );
        }
        Ok(())
    }

    /// The limb of `model` this experiment moves (one joint, the rest in the posture).
    pub fn limb(&self, model: tact_framework::model::Model) -> Result<Limb> {
        let posture: Vec<(String, f64)> = self
            .posture_deg
            .iter()
            .map(|(n, d)| (n.clone(), d.to_radians()))
            .collect();
        let limb = Limb::new(model, &posture, std::slice::from_ref(&self.joint))?;
        let (lo, hi) = limb.limits(0);
        for (key, deg) in [("rest_deg", self.rest_deg), ("peak_deg", self.peak_deg)] {
            let r = deg.to_radians();
            if r < lo - 1e-9 || r > hi + 1e-9 {
                bail!(
                    "scaption.{key} = {deg}°: outside joint '{}' range [{:.1}°, {:.1}°]",
                    self.joint,
                    lo.to_degrees(),
                    hi.to_degrees()
                );
            }
        }
        Ok(limb)
    }

    /// The reference trajectory.
    pub fn minimum_jerk(&self) -> MinimumJerk {
        MinimumJerk {
            start: self.rest_deg.to_radians(),
            end: self.peak_deg.to_radians(),
            duration: self.raise_s,
        }
    }

    /// Number of control steps of a run (raise and hold).
    pub fn steps(&self) -> usize {
        ((self.raise_s + self.hold_s) / self.period_s).round() as usize + 1
    }
}

/// A minimum-jerk point-to-point motion (quintic with zero boundary velocity and
/// acceleration), constant after its end.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MinimumJerk {
    /// Start position (rad).
    pub start: f64,
    /// End position (rad).
    pub end: f64,
    /// Duration (s).
    pub duration: f64,
}

impl MinimumJerk {
    /// Position, velocity and acceleration at time `t` (s).
    pub fn eval(&self, t: f64) -> (f64, f64, f64) {
        let s = (t / self.duration).clamp(0.0, 1.0);
        let a = self.end - self.start;
        let d = self.duration;
        if t <= 0.0 || t >= d {
            return (self.start + a * s, 0.0, 0.0);
        }
        let p = 10.0 * s.powi(3) - 15.0 * s.powi(4) + 6.0 * s.powi(5);
        let v = (30.0 * s.powi(2) - 60.0 * s.powi(3) + 30.0 * s.powi(4)) / d;
        let acc = (60.0 * s - 180.0 * s.powi(2) + 120.0 * s.powi(3)) / (d * d);
        (self.start + a * p, a * v, a * acc)
    }
}

/// The task error state of eq. 5.4: `e = q* − q`, its integral from the start of the
/// motion and its rate `ė = −q̇` (q* the target, shoulder height).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TaskError {
    /// `e` (rad).
    pub e: f64,
    /// `∫e` (rad·s), rectangle rule over the control steps.
    pub int_e: f64,
    /// `ė` (rad/s).
    pub de: f64,
}

impl TaskError {
    /// The state after observing `q`, `qd` one control period `dt` after `self`.
    pub fn next(&self, target: f64, q: f64, qd: f64, dt: f64) -> TaskError {
        let e = target - q;
        TaskError {
            e,
            int_e: self.int_e + e * dt,
            de: -qd,
        }
    }

    /// The state at the first sample.
    pub fn first(target: f64, q: f64, qd: f64) -> TaskError {
        TaskError {
            e: target - q,
            int_e: 0.0,
            de: -qd,
        }
    }

    /// `[e, ∫e, ė]`.
    pub fn features(&self) -> [f64; 3] {
        [self.e, self.int_e, self.de]
    }
}

/// One sample of the reference motion.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ReferenceSample {
    /// Time from the start of the motion (s).
    pub t: f64,
    /// Elevation (rad).
    pub q: f64,
    /// Elevation rate (rad/s).
    pub qd: f64,
    /// Elevation acceleration (rad/s²).
    pub qdd: f64,
    /// Task torque by inverse dynamics, eq. 5.1 (N·m).
    pub tau: f64,
    /// The task error state.
    pub error: TaskError,
}

/// The full-strength reference sampled at the control period, with its task torque.
pub fn reference(cfg: &ScaptionConfig, limb: &mut Limb) -> Vec<ReferenceSample> {
    let mj = cfg.minimum_jerk();
    let mut out: Vec<ReferenceSample> = Vec::with_capacity(cfg.steps());
    for k in 0..cfg.steps() {
        let t = k as f64 * cfg.period_s;
        let (q, qd, qdd) = mj.eval(t);
        let tau = limb.inverse_dynamics(&v1(q), &v1(qd), &v1(qdd))[0];
        let error = match out.last() {
            None => TaskError::first(mj.end, q, qd),
            Some(prev) => prev.error.next(mj.end, q, qd, cfg.period_s),
        };
        out.push(ReferenceSample {
            t,
            q,
            qd,
            qdd,
            tau,
            error,
        });
    }
    out
}

/// The frail person's shoulder torque controller (see the module doc).
#[derive(Clone, Debug)]
pub struct FrailPerson {
    reference: MinimumJerk,
    kp: f64,
    kd: f64,
    limit: f64,
    noise: f64,
    rng: ChaCha8Rng,
}

impl FrailPerson {
    /// The person of `cfg` in trial `trial` (its noise seed is `seed + trial`).
    pub fn new(cfg: &ScaptionConfig, trial: u64) -> FrailPerson {
        FrailPerson {
            reference: cfg.minimum_jerk(),
            kp: cfg.kp,
            kd: cfg.kd,
            limit: cfg.frailty_limit_nm,
            noise: cfg.torque_noise_nm,
            rng: ChaCha8Rng::seed_from_u64(cfg.seed.wrapping_add(trial)),
        }
    }

    /// The torque limit (N·m).
    pub fn limit(&self) -> f64 {
        self.limit
    }

    /// The torque the person applies at time `t` in state `(q, qd)`; draws one noise sample.
    pub fn torque(&mut self, limb: &mut Limb, t: f64, q: f64, qd: f64) -> f64 {
        let reference = self.reference;
        self.track(limb, &reference, t, q, qd)
    }

    /// The torque that tracks `reference` at its time `t` in state `(q, qd)`, saturated at
    /// the limit; draws one noise sample.
    pub fn track(
        &mut self,
        limb: &mut Limb,
        reference: &MinimumJerk,
        t: f64,
        q: f64,
        qd: f64,
    ) -> f64 {
        let (qr, qdr, qddr) = reference.eval(t);
        let ff = limb.inverse_dynamics(&v1(qr), &v1(qdr), &v1(qddr))[0];
        let wanted =
            ff + self.kp * (qr - q) + self.kd * (qdr - qd) + self.noise * gaussian(&mut self.rng);
        wanted.clamp(-self.limit, self.limit)
    }
}

/// A standard normal sample (Box–Muller).
fn gaussian(rng: &mut ChaCha8Rng) -> f64 {
    let u1: f64 = rng.random_range(f64::EPSILON..1.0);
    let u2: f64 = rng.random_range(0.0..1.0);
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

/// A one-entry vector.
pub(crate) fn v1(x: f64) -> DVector<f64> {
    DVector::from_element(1, x)
}
