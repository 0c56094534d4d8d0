//! The simulation agent `frail_person`: a seated person who raises one arm (scaption) with
//! too little strength, each time a robot asks them to.
//!
//! It lives beside the scaption model it runs ([`crate::scaption`]) rather than in
//! tact-person: the person's torque controller, reference and frailty are this crate's
//! Ch. 5 model, and tact-person's `seated_person` knows none of them.
//!
//! Every actuated joint of the driven robot but the scaption joint is held at its initial
//! posture by a spring–damper with gravity compensation (the seated trunk and the other
//! arm). The scaption joint is driven by [`FrailPerson`] alone: the reference's
//! inverse-dynamics torque plus a PD on the tracking error plus seeded noise, saturated at
//! the frailty limit, computed once per control period (the person's torque is held over
//! the period, as in [`crate::closed_loop`]).
//!
//! **Cue.** When a robot says a text containing `cue`, the person starts a raise `delay`
//! seconds later (a reaction time): the minimum-jerk reference from where the arm is to
//! `peak_deg` in `raise_s`, held `hold_s`, then a minimum-jerk lowering back to `rest_deg`
//! in `raise_s`. Raise k (1, 2, …; counted from the first cue) draws its noise from seed
//! `seed + k`, so a run is reproducible by seed.

use crate::limb::Limb;
use crate::scaption::{FrailPerson, MinimumJerk, ScaptionConfig};
use schemars::JsonSchema;
use serde::Deserialize;
use std::any::Any;
use tact_framework::agent::{AgentError, AgentSetup, AgentStep, SceneEvent, SimAgent};
use tact_framework::config::typed::{bounds, Num};
use tact_framework::config::{ConfigError, Range};
use tact_framework::plugin::AgentType;

tact_framework::bound!(
    /// A person's joint torque (N·m): an adult's shoulder produces at most ~100 N·m.
    pub PersonTorque = Range::closed(0.0, 100.0, "N·m")
);
tact_framework::bound!(
    /// A joint angle (deg).
    pub AngleDeg = Range::closed(-360.0, 360.0, "deg")
);
tact_framework::bound!(
    /// A torque noise level (N·m).
    pub NoiseTorque = Range::closed(0.0, 10.0, "N·m")
);

fn d_joint() -> String {
    "RArm_2".into()
}
fn d_cue() -> String {
    "raise your arm".into()
}
fn d_delay() -> Num<bounds::Duration> {
    Num::new(0.5).expect("in range")
}
fn d_rest() -> Num<AngleDeg> {
    Num::new(0.0).expect("in range")
}
fn d_peak() -> Num<AngleDeg> {
    Num::new(90.0).expect("in range")
}
fn d_raise() -> Num<bounds::Duration> {
    Num::new(2.0).expect("in range")
}
fn d_hold() -> Num<bounds::Duration> {
    Num::new(1.5).expect("in range")
}
fn d_limit() -> Num<PersonTorque> {
    Num::new(6.0).expect("in range")
}
fn d_kp() -> Num<bounds::Stiffness> {
    Num::new(40.0).expect("in range")
}
fn d_kd() -> Num<bounds::Damping> {
    Num::new(4.0).expect("in range")
}
fn d_noise() -> Num<NoiseTorque> {
    Num::new(0.05).expect("in range")
}
fn d_hold_stiffness() -> Num<bounds::Stiffness> {
    Num::new(100.0).expect("in range")
}
fn d_hold_damping() -> Num<bounds::Damping> {
    Num::new(10.0).expect("in range")
}
fn d_seed() -> u64 {
    7
}

/// The keys of a `frail_person` agent.
#[derive(Debug, Clone, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct FrailPersonConfig {
    /// The robot (a human model) the person drives.
    pub robot: String,
    /// The shoulder joint that raises the arm (its angle is the elevation).
    #[serde(default = "d_joint")]
    pub joint: String,
    /// A text fragment: a robot saying a text that contains it starts a raise.
    #[serde(default = "d_cue")]
    pub cue: String,
    /// Reaction time from the cue to the start of the raise (s).
    #[serde(default = "d_delay")]
    pub delay: Num<bounds::Duration>,
    /// Elevation the arm is lowered back to (deg).
    #[serde(default = "d_rest")]
    pub rest_deg: Num<AngleDeg>,
    /// Elevation of the reference raise: shoulder height (deg).
    #[serde(default = "d_peak")]
    pub peak_deg: Num<AngleDeg>,
    /// Duration of the minimum-jerk raise, and of the lowering (s).
    #[serde(default = "d_raise")]
    pub raise_s: Num<bounds::Duration>,
    /// Time the reference holds the peak before lowering (s).
    #[serde(default = "d_hold")]
    pub hold_s: Num<bounds::Duration>,
    /// The person's torque capacity at the scaption joint: the frailty limit (N·m).
    #[serde(default = "d_limit")]
    pub frailty_limit_nm: Num<PersonTorque>,
    /// Stiffness of the person's tracking controller (N·m/rad).
    #[serde(default = "d_kp")]
    pub kp: Num<bounds::Stiffness>,
    /// Damping of the person's tracking controller (N·m·s/rad).
    #[serde(default = "d_kd")]
    pub kd: Num<bounds::Damping>,
    /// Standard deviation of the person's torque noise (N·m), added before the saturation.
    #[serde(default = "d_noise")]
    pub torque_noise_nm: Num<NoiseTorque>,
    /// Seed of the noise (raise k uses seed + k).
    #[serde(default = "d_seed")]
    pub seed: u64,
    /// Spring of the held joints (N·m/rad).
    #[serde(default = "d_hold_stiffness")]
    pub hold_stiffness: Num<bounds::Stiffness>,
    /// Damping of the held joints (N·m·s/rad).
    #[serde(default = "d_hold_damping")]
    pub hold_damping: Num<bounds::Damping>,
}

impl FrailPersonConfig {
    /// The scaption model of this person (the posture is the robot's, not this one's).
    pub fn scaption(&self, period_s: f64) -> ScaptionConfig {
        ScaptionConfig {
            joint: self.joint.clone(),
            rest_deg: self.rest_deg.get(),
            peak_deg: self.peak_deg.get(),
            raise_s: self.raise_s.get(),
            hold_s: self.hold_s.get(),
            period_s,
            frailty_limit_nm: self.frailty_limit_nm.get(),
            kp: self.kp.get(),
            kd: self.kd.get(),
            torque_noise_nm: self.torque_noise_nm.get(),
            seed: self.seed,
            ..ScaptionConfig::default()
        }
    }
}

/// What the arm is doing.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Phase {
    /// Holding the rest elevation.
    Rest,
    /// Cued at the time given; the raise starts at `start`.
    Raising { start: f64 },
    /// Lowering, started at `start`.
    Lowering { start: f64 },
}

/// The `frail_person` agent; see the module documentation.
pub struct FrailPersonAgent {
    robot: usize,
    cfg: FrailPersonConfig,
    limb: Limb,
    /// Drive slot of the scaption joint.
    slot: usize,
    q_index: usize,
    v_index: usize,
    phase: Phase,
    /// Raises started so far.
    raises: u64,
    person: FrailPerson,
    raise: MinimumJerk,
    lower: MinimumJerk,
    rest: MinimumJerk,
    period: f64,
    torque: f64,
    initialised: bool,
    peaks: Vec<f64>,
}

impl std::fmt::Debug for FrailPersonAgent {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("FrailPersonAgent")
            .field("robot", &self.robot)
            .field("joint", &self.cfg.joint)
            .field("raises", &self.raises)
            .finish()
    }
}

impl FrailPersonAgent {
    /// Number of raises started so far.
    pub fn raises(&self) -> u64 {
        self.raises
    }

    /// The highest elevation (rad) of each raise so far, in order.
    pub fn peaks(&self) -> &[f64] {
        &self.peaks
    }

    /// The torque (N·m) the person applies at the scaption joint now.
    pub fn torque(&self) -> f64 {
        self.torque
    }

    fn reference(&self, t: f64) -> (MinimumJerk, f64) {
        match self.phase {
            Phase::Rest => (self.rest, 0.0),
            Phase::Raising { start } => (self.raise, t - start),
            Phase::Lowering { start } => (self.lower, t - start),
        }
    }
}

impl AgentType for FrailPersonAgent {
    const TYPE_NAME: &'static str = "frail_person";
    type Config = FrailPersonConfig;

    fn build(cfg: FrailPersonConfig, setup: &AgentSetup<'_>) -> Result<Self, ConfigError> {
        let ctl = setup.ctl;
        let err = |key: &str, message: String| ConfigError {
            owner: setup.owner.to_string(),
            key: key.into(),
            message,
        };
        let robot = ctl.robot_index(&cfg.robot).ok_or_else(|| {
            let names: Vec<&str> = ctl.robots.iter().map(|r| r.name.as_str()).collect();
            err(
                "robot",
                format!("no robot '{}' (robots: {})", cfg.robot, names.join(", ")),
            )
        })?;
        let r = &ctl.robots[robot];
        let model = (*r.model).clone();
        // The limb's locked joints sit at the robot's initial posture.
        let posture: Vec<(String, f64)> = model
            .actuated_joints()
            .filter(|j| j.name != cfg.joint)
            .map(|j| (j.name.clone(), r.q[j.q_index]))
            .collect();
        let limb = Limb::new(model, &posture, std::slice::from_ref(&cfg.joint))
            .map_err(|e| err("joint", format!("{e:#}")))?;
        let slot = r
            .model
            .actuated_joints()
            .position(|j| j.name == cfg.joint)
            .ok_or_else(|| err("joint", format!("'{}' is not actuated", cfg.joint)))?;
        let j = &r.model.joints[r.model.joint_index(&cfg.joint).expect("checked by Limb")];
        let (q_index, v_index) = (j.q_index, j.v_index);
        let sc = cfg.scaption(ctl.dt);
        sc.validate()
            .map_err(|e| err("peak_deg", format!("{e:#}")))?;
        let (lo, hi) = limb.limits(0);
        for (key, deg) in [("rest_deg", sc.rest_deg), ("peak_deg", sc.peak_deg)] {
            let rad = deg.to_radians();
            if rad < lo - 1e-9 || rad > hi + 1e-9 {
                return Err(err(
                    key,
                    format!(
                        "{deg}°: outside joint '{}' range [{:.1}°, {:.1}°]",
                        cfg.joint,
                        lo.to_degrees(),
                        hi.to_degrees()
                    ),
                ));
            }
        }
        let rest = MinimumJerk {
            start: sc.rest_deg.to_radians(),
            end: sc.rest_deg.to_radians(),
            duration: sc.raise_s,
        };
        Ok(FrailPersonAgent {
            robot,
            limb,
            slot,
            q_index,
            v_index,
            phase: Phase::Rest,
            raises: 0,
            person: FrailPerson::new(&sc, 0),
            raise: sc.minimum_jerk(),
            lower: rest,
            rest,
            period: ctl.dt,
            torque: 0.0,
            initialised: false,
            peaks: Vec::new(),
            cfg,
        })
    }
}

impl SimAgent for FrailPersonAgent {
    fn type_name(&self) -> &'static str {
        Self::TYPE_NAME
    }

    fn driven_robot(&self) -> Option<usize> {
        Some(self.robot)
    }

    fn on_event(&mut self, time: f64, event: &SceneEvent<'_>) {
        let SceneEvent::Said { text, .. } = event else {
            return;
        };
        if !text.contains(self.cfg.cue.as_str()) {
            return;
        }
        self.raises += 1;
        let sc = self.cfg.scaption(self.period);
        self.person = FrailPerson::new(&sc, self.raises);
        self.phase = Phase::Raising {
            start: time + self.cfg.delay.get(),
        };
        self.peaks.push(f64::NEG_INFINITY);
    }

    fn step(&mut self, step: &mut AgentStep<'_>) -> Result<(), AgentError> {
        if !self.initialised {
            let q = step.scene.q(self.robot);
            for (k, d) in step.drive.iter_mut().enumerate() {
                if k == self.slot {
                    continue;
                }
                d.target = q[d.q_index];
                d.stiffness = self.cfg.hold_stiffness.get();
                d.damping = self.cfg.hold_damping.get();
                d.gravity_compensation = true;
            }
            self.initialised = true;
        }
        let Some(d) = step.drive.get_mut(self.slot) else {
            return Err(AgentError(format!(
                "frail_person: the drive of robot {} has no slot {}",
                self.robot, self.slot
            )));
        };
        let q = step.scene.q(self.robot)[self.q_index];
        let qd = step.scene.v(self.robot)[self.v_index];
        if let (Phase::Raising { .. }, Some(p)) = (self.phase, self.peaks.last_mut()) {
            *p = p.max(q);
        }
        if step.period_start {
            let t = step.time;
            match self.phase {
                Phase::Raising { start } if t < start => {
                    // Before the reaction time: the raise starts from where the arm is.
                    self.raise.start = q;
                }
                Phase::Raising { start }
                    if t - start >= self.raise.duration + self.cfg.hold_s.get() =>
                {
                    self.lower = MinimumJerk {
                        start: q,
                        end: self.rest.end,
                        duration: self.raise.duration,
                    };
                    self.phase = Phase::Lowering { start: t };
                }
                Phase::Lowering { start } if t - start >= self.lower.duration => {
                    self.phase = Phase::Rest;
                }
                _ => {}
            }
            let (reference, tr) = self.reference(t);
            self.torque = if matches!(self.phase, Phase::Raising { start } if t < start) {
                // Waiting for the reaction time: hold the rest posture.
                self.person.track(&mut self.limb, &self.rest, 0.0, q, qd)
            } else {
                self.person.track(&mut self.limb, &reference, tr, q, qd)
            };
            if !self.torque.is_finite() {
                return Err(AgentError(format!(
                    "frail_person: torque {} at t = {t:.3} s",
                    self.torque
                )));
            }
        }
        d.stiffness = 0.0;
        d.damping = 0.0;
        d.gravity_compensation = false;
        d.torque = self.torque;
        Ok(())
    }

    fn as_any(&self) -> &dyn Any {
        self
    }

    fn as_any_mut(&mut self) -> &mut dyn Any {
        self
    }
}
