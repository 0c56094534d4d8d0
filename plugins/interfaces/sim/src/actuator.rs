//! Per-joint actuator plant: position servo → geared DC motor → backlash → link
//! (thesis §1.3, eq. 1.2–1.9; SPEC §4 "Simulated plant").
//!
//! # Model
//! All motor quantities are kept **at the link side** of the gear of ratio `N`: the motor
//! angle is `θ = θ_m / N`, its velocity `ω = θ̇_m / N`. With the datasheet (motor-shaft)
//! constants, the equations of the thesis become
//!
//! ```text
//! u   = sat(K_p ε + K_d ε̇, ±V_max)                      servo (eq. 1.2), ε = q_cmd − q_enc
//! u   = L di/dt + R i + (N K_e) ω                          electrical (eq. 1.3–1.4)
//! J_r ω̇ = (N K_t) i − μ_r ω − τ_fm(ω) − τ_l               rotor (eq. 1.5–1.6), J_r = J_m N², μ_r = μ N²
//! τ_l = k_b (δ ∓ α/2) + d_b δ̇  if |δ| > α/2, else 0       backlash (eq. 1.9), δ = θ − q
//! ```
//!
//! `τ_l` is the torque the gear applies to the link (and, reacted, to the rotor). Gear
//! efficiency is lumped into the friction terms. The thesis writes the deflection as
//! `φ = q − θ` and the gap as `|φ| < α`; here `δ = θ − q = −φ` and [`MotorParams::backlash`]
//! is the **full** gap width, so the dead zone is `|δ| < α/2`.
//!
//! Friction (eq. 1.8) acts where it physically sits: the rotor's viscous, Coulomb and
//! breakaway friction on `ω` (inside `step`), the gearbox/link-side friction on `q̇` (applied
//! by whoever integrates the link, see [`Actuator::link_friction`]). Inside the gap the two
//! act separately; in contact the link and rotor move together and both add up, which is
//! the thesis' "outside the gap" case.
//!
//! # Which encoder the servo uses
//! By default ([`ServoFeedback::Motor`]) the servo closes its loop on the motor-side encoder,
//! as a motor board does locally; the robot's central memory (and therefore the contact
//! observer) only sees the joint-side position `q`. The observable tracking error
//! `q_cmd − q` then contains the servo lag, the backlash slack and the gear deflection, all
//! of which move with an external torque. [`ServoFeedback::Link`] closes the loop on `q`
//! instead (eq. 1.2 read literally); it puts the backlash inside the loop.
//!
//! # Integration (stable at 1 ms)
//! [`Actuator::step`] advances only the motor's own state; the caller integrates the link
//! (e.g. ABA + semi-implicit Euler) with the returned torque. The split is:
//! - the servo samples the encoders at the step start and holds `u` over the step (as a
//!   digital servo does);
//! - the stiff parts of the motor are implicit (backward Euler): the current `i` (time
//!   constant `L/R` ≈ 0.1 ms), the back-EMF damping, the rotor's viscous friction, the
//!   backlash damping and the rotor's Coulomb/breakaway friction (an exact stick–slip
//!   solve of one monotone scalar equation in the new rotor velocity);
//! - the backlash **spring** uses the deflection at the step start. Together with the
//!   caller's semi-implicit Euler on the link this is the symplectic (leapfrog) scheme for
//!   the rotor–gear–link oscillator: it neither creates nor removes energy on average (an
//!   implicit spring would damp it artificially). It is stable while
//!   `h √(k_b (1/J_r + 1/I_link)) < 2`; [`Actuator::stable_step_bound`] evaluates all such
//!   bounds for a given link inertia.
//!
//! With the backlash off the rotor is rigidly geared to the link: the rotor inertia `J_r`
//! must be added to the link's inertia by the caller ([`Actuator::reflected_armature`],
//! like an armature term on the mass-matrix diagonal) and the rotor friction joins the
//! link friction.
//!
//! With the motor dynamics off the motor is an ideal torque source `τ = (N K_t / R) u`
//! (no inductance, no back-EMF): with the backlash and friction also off, a link of
//! inertia `I` closes the exact second-order loop
//! `(I + J_r) q̈ + G K_d q̇ + G K_p q = G K_p q_cmd` with `G = N K_t / R`.

mod plant;

pub use plant::{implicit_friction_step, JointPlant};

use serde::{Deserialize, Serialize};
use tact_framework::robot::RobotModule;
use thiserror::Error;

/// Which physical effects an actuator simulates; each can be turned off for tests.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct EffectSwitches {
    /// Inductance, resistance and back-EMF; off: ideal torque source `τ = (N K_t / R) u`.
    pub motor_dynamics: bool,
    /// Motor–link backlash gap with spring–damper contact; off: rigid gearing.
    pub backlash: bool,
    /// Viscous, Coulomb and breakaway friction on both sides of the gear.
    pub friction: bool,
}

impl EffectSwitches {
    /// Every effect on: the plant used in simulation.
    pub const ALL: Self = Self {
        motor_dynamics: true,
        backlash: true,
        friction: true,
    };
    /// Every effect off: ideal torque source rigidly geared to the link.
    pub const NONE: Self = Self {
        motor_dynamics: false,
        backlash: false,
        friction: false,
    };
}

impl Default for EffectSwitches {
    fn default() -> Self {
        Self::ALL
    }
}

/// Which encoder the position servo reads.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum ServoFeedback {
    /// Motor-side encoder `θ_m / N` (the default; the board's local loop).
    #[default]
    Motor,
    /// Joint-side position sensor `q` (eq. 1.2 read literally; backlash inside the loop).
    Link,
}

/// Viscous + Coulomb + breakaway (static) friction of one side of the gear.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Friction {
    /// Viscous coefficient (N·m·s/rad).
    pub viscous: f64,
    /// Sliding (Coulomb) friction torque (N·m).
    pub coulomb: f64,
    /// Torque needed to break a stuck joint loose (N·m), at least `coulomb`.
    pub breakaway: f64,
}

impl Friction {
    /// No friction at all.
    pub const ZERO: Self = Self {
        viscous: 0.0,
        coulomb: 0.0,
        breakaway: 0.0,
    };

    /// Motor-shaft friction seen at the link side of a gear of ratio `n`.
    pub fn reflected(&self, n: f64) -> Self {
        // Torques scale with N, a viscous coefficient with N² (torque N·, velocity N·).
        Self {
            viscous: self.viscous * n * n,
            coulomb: self.coulomb * n,
            breakaway: self.breakaway * n,
        }
    }

    /// The sum of two frictions acting on the same velocity.
    pub fn plus(&self, other: &Self) -> Self {
        Self {
            viscous: self.viscous + other.viscous,
            coulomb: self.coulomb + other.coulomb,
            breakaway: self.breakaway + other.breakaway,
        }
    }
}

/// Parameters of one joint's servo, motor, gear and backlash (SI units).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MotorParams {
    /// Armature resistance R (Ω).
    pub resistance: f64,
    /// Armature inductance L (H).
    pub inductance: f64,
    /// Torque constant K_t (N·m/A), at the motor shaft.
    pub torque_constant: f64,
    /// Back-EMF constant K_e (V·s/rad), at the motor shaft.
    pub back_emf_constant: f64,
    /// Rotor inertia J_m (kg·m²), at the motor shaft.
    pub rotor_inertia: f64,
    /// Rotor-side friction in motor-shaft units (μ in N·m·s/rad, torques in N·m).
    pub motor_friction: Friction,
    /// Gear ratio N (motor turns per link turn).
    pub gear_ratio: f64,
    /// Supply voltage limit (V); the servo output saturates at ±this.
    pub voltage_limit: f64,
    /// Full backlash gap width α (rad, link side); the dead zone is |θ − q| < α/2.
    pub backlash: f64,
    /// Backlash contact stiffness k_b (N·m/rad, link side).
    pub backlash_stiffness: f64,
    /// Backlash contact damping d_b (N·m·s/rad, link side).
    pub backlash_damping: f64,
    /// Gearbox/link-side friction, acting on the link velocity.
    pub link_friction: Friction,
    /// Servo proportional gain K_p (V/rad).
    pub kp: f64,
    /// Servo derivative gain K_d (V·s/rad).
    pub kd: f64,
    /// Which encoder the servo reads.
    pub feedback: ServoFeedback,
    /// Which effects are simulated.
    pub effects: EffectSwitches,
}

/// A motor parameter is out of its physical range.
#[derive(Debug, Error, Clone, PartialEq)]
#[error("motor parameter `{name}` = {value}: {reason}")]
pub struct ParamError {
    /// The field at fault.
    pub name: &'static str,
    /// Its value.
    pub value: f64,
    /// What the value must satisfy.
    pub reason: &'static str,
}

pub use tact_framework::robot::MotorRatings;

// Design rules of `from_ratings`, named so that the documentation and the code agree.
/// No-load link speed over the rated joint velocity.
const NO_LOAD_SPEED_MARGIN: f64 = 1.15;
/// Stall torque over the rated joint effort.
const STALL_TORQUE_MARGIN: f64 = 1.5;
/// Default position error (rad) at which the servo output reaches the supply voltage.
const SATURATING_ERROR: f64 = 0.25;
/// K_d / K_p (s).
const DERIVATIVE_TIME: f64 = 0.03;

impl MotorParams {
    /// Derive a plausible parameter set from rated figures (rules in the body, documented).
    ///
    /// - gear: no-load link speed `V / (N K_e)` = 1.15 × `velocity`, so `N = V / (1.15 v K_e)`;
    /// - winding: stall torque `N K_t V / R` = 1.5 × `effort`, which fixes `R`;
    /// - servo: full voltage at `saturating_error` (`K_p = V / e_sat`), `K_d = 0.03 s × K_p`,
    ///   which makes the static servo stiffness `1.5 effort / e_sat` per rad and the lag at
    ///   speed `v` about `0.87 e_sat v / v_max` rad plus friction — with `e_sat` = 0.25 rad a
    ///   few degrees at a fraction of full speed;
    /// - gear: `k_b = effort / deflection_at_effort`, `d_b = 0.3 √(k_b J_m N²)` (contact
    ///   damping ratio ≥ 0.15);
    /// - friction: rotor viscous 5 % of the short-circuit electrical damping `K_t K_e / R`,
    ///   rotor Coulomb 1 % of `effort` (seen at the link), gearbox Coulomb 4 %, breakaway
    ///   1.5 × Coulomb on the gearbox (1.3 × on the rotor), gearbox viscous `0.01 × effort`
    ///   N·m per rad/s.
    pub fn from_ratings(r: &MotorRatings) -> Self {
        let v = r.supply_voltage;
        let k = r.motor_constant;
        let n = v / (NO_LOAD_SPEED_MARGIN * r.velocity * k);
        let resistance = n * k * v / (STALL_TORQUE_MARGIN * r.effort);
        let backlash_stiffness = r.effort / r.deflection_at_effort;
        let reflected_inertia = r.rotor_inertia * n * n;
        let rotor_coulomb = 0.01 * r.effort / n;
        let link_coulomb = 0.04 * r.effort;
        let kp = v / r.saturating_error;
        Self {
            resistance,
            inductance: r.inductance,
            torque_constant: k,
            back_emf_constant: k,
            rotor_inertia: r.rotor_inertia,
            motor_friction: Friction {
                viscous: 0.05 * k * k / resistance,
                coulomb: rotor_coulomb,
                breakaway: 1.3 * rotor_coulomb,
            },
            gear_ratio: n,
            voltage_limit: v,
            backlash: r.backlash,
            backlash_stiffness,
            backlash_damping: 0.3 * (backlash_stiffness * reflected_inertia).sqrt(),
            link_friction: Friction {
                viscous: 0.01 * r.effort,
                coulomb: link_coulomb,
                breakaway: 1.5 * link_coulomb,
            },
            kp,
            kd: DERIVATIVE_TIME * kp,
            feedback: ServoFeedback::Motor,
            effects: EffectSwitches::ALL,
        }
    }

    /// A NAO-class joint: 12 V coreless motor, 1.5 N·m, 6 rad/s (gear ratio ≈ 174).
    pub fn nao_like() -> Self {
        Self::from_ratings(&MotorRatings {
            effort: 1.5,
            velocity: 6.0,
            supply_voltage: 12.0,
            motor_constant: 0.01,
            rotor_inertia: 2.0e-7,
            inductance: 0.3e-3,
            backlash: 0.02,
            deflection_at_effort: 0.04,
            saturating_error: SATURATING_ERROR,
        })
    }

    /// A generic joint for a given effort limit (N·m), for robots without a motor table.
    ///
    /// Bigger joints are slower (`v = 12 / (1 + effort / 5)` rad/s), 24 V above 1 N·m and
    /// 12 V below; the motor constant is chosen for a gear ratio of 150 and the rotor
    /// inertia follows the motor constant (`J_m = 2·10⁻³ K_t²`, the trend of small coreless
    /// motors). A non-positive or non-finite effort is treated as 1 N·m.
    pub fn default_for_effort(effort: f64) -> Self {
        let effort = if effort.is_finite() && effort > 0.0 {
            effort
        } else {
            1.0
        };
        let velocity = 12.0 / (1.0 + effort / 5.0);
        let supply_voltage = if effort > 1.0 { 24.0 } else { 12.0 };
        let motor_constant = supply_voltage / (NO_LOAD_SPEED_MARGIN * velocity * 150.0);
        Self::from_ratings(&MotorRatings {
            effort,
            velocity,
            supply_voltage,
            motor_constant,
            rotor_inertia: 2.0e-3 * motor_constant * motor_constant,
            inductance: 0.5e-3,
            backlash: 0.02,
            deflection_at_effort: 0.03,
            saturating_error: SATURATING_ERROR,
        })
    }

    /// The same parameters with other effect switches.
    pub fn with_effects(mut self, effects: EffectSwitches) -> Self {
        self.effects = effects;
        self
    }

    /// Rotor inertia seen at the link, `J_m N²` (kg·m²).
    pub fn reflected_inertia(&self) -> f64 {
        self.rotor_inertia * self.gear_ratio * self.gear_ratio
    }

    /// Link torque per volt at stall, `G = N K_t / R` (N·m/V).
    pub fn torque_gain(&self) -> f64 {
        self.gear_ratio * self.torque_constant / self.resistance
    }

    /// Static servo stiffness at the link, `G K_p` (N·m/rad), gear and backlash excluded.
    pub fn servo_stiffness(&self) -> f64 {
        self.torque_gain() * self.kp
    }

    /// Servo damping at the link, `G K_d` (N·m·s/rad), back-EMF excluded.
    pub fn servo_damping(&self) -> f64 {
        self.torque_gain() * self.kd
    }

    /// Damping from the back-EMF through the winding, `N² K_t K_e / R` (N·m·s/rad).
    pub fn back_emf_damping(&self) -> f64 {
        self.gear_ratio * self.gear_ratio * self.torque_constant * self.back_emf_constant
            / self.resistance
    }

    /// Link torque at full voltage and zero speed, `G V_max` (N·m).
    pub fn stall_torque(&self) -> f64 {
        self.torque_gain() * self.voltage_limit
    }

    /// Link speed at full voltage and no load, `V_max / (N K_e)` (rad/s).
    pub fn no_load_speed(&self) -> f64 {
        self.voltage_limit / (self.gear_ratio * self.back_emf_constant)
    }

    /// Check every field is in its physical range; the error names the first at fault.
    pub fn validate(&self) -> Result<(), ParamError> {
        let err = |name, value, reason| {
            Err(ParamError {
                name,
                value,
                reason,
            })
        };
        let finite_nonneg = [
            ("inductance", self.inductance),
            ("back_emf_constant", self.back_emf_constant),
            ("rotor_inertia", self.rotor_inertia),
            ("backlash", self.backlash),
            ("backlash_damping", self.backlash_damping),
            ("kp", self.kp),
            ("kd", self.kd),
        ];
        for (name, value) in finite_nonneg {
            if !(value.is_finite() && value >= 0.0) {
                return err(name, value, "must be finite and ≥ 0");
            }
        }
        for (name, value) in [
            ("resistance", self.resistance),
            ("torque_constant", self.torque_constant),
            ("gear_ratio", self.gear_ratio),
        ] {
            if !(value.is_finite() && value > 0.0) {
                return err(name, value, "must be finite and > 0");
            }
        }
        if self.voltage_limit.is_nan() || self.voltage_limit <= 0.0 {
            return err(
                "voltage_limit",
                self.voltage_limit,
                "must be > 0 (∞ allowed)",
            );
        }
        for (side, f) in [
            ("motor_friction", &self.motor_friction),
            ("link_friction", &self.link_friction),
        ] {
            for value in [f.viscous, f.coulomb, f.breakaway] {
                if !(value.is_finite() && value >= 0.0) {
                    return err(side, value, "friction terms must be finite and ≥ 0");
                }
            }
            if f.breakaway < f.coulomb {
                return err(side, f.breakaway, "breakaway must be ≥ coulomb");
            }
        }
        if self.effects.backlash {
            // With a gap the rotor is a body of its own and needs mass and a contact spring.
            if self.rotor_inertia <= 0.0 {
                return err(
                    "rotor_inertia",
                    self.rotor_inertia,
                    "must be > 0 when the backlash is simulated",
                );
            }
            if !(self.backlash_stiffness.is_finite() && self.backlash_stiffness > 0.0) {
                return err(
                    "backlash_stiffness",
                    self.backlash_stiffness,
                    "must be finite and > 0 when the backlash is simulated",
                );
            }
        }
        Ok(())
    }
}

/// One joint's actuator state: winding current, rotor angle and velocity (link side).
#[derive(Clone, Debug)]
pub struct Actuator {
    params: MotorParams,
    current: f64,
    theta: f64,
    omega: f64,
    voltage: f64,
    torque: f64,
}

/// The gear contact over one step: the spring at the step-start deflection, the damper on
/// the new rotor velocity, and a unilateral clamp (a gear tooth pushes, never pulls).
struct Contact {
    delta: f64,
    half_gap: f64,
    stiffness: f64,
    damping: f64,
    link_velocity: f64,
}

impl Contact {
    /// Spring torque on the link in the current regime, and whether the teeth touch.
    fn spring(&self) -> Option<f64> {
        if self.delta > self.half_gap {
            Some(self.stiffness * (self.delta - self.half_gap))
        } else if self.delta < -self.half_gap {
            Some(self.stiffness * (self.delta + self.half_gap))
        } else {
            None
        }
    }

    /// Torque on the link for a new rotor velocity `w`.
    fn torque(&self, w: f64) -> f64 {
        match self.spring() {
            None => 0.0,
            Some(s) => {
                let raw = s + self.damping * (w - self.link_velocity);
                // Same sign as the spring term, or zero: the damper cannot make it pull.
                if s > 0.0 {
                    raw.max(0.0)
                } else {
                    raw.min(0.0)
                }
            }
        }
    }

    /// Solve `a w + torque(w) = c` (strictly increasing in `w` since `a > 0`).
    fn solve(&self, a: f64, c: f64) -> f64 {
        let Some(s) = self.spring() else {
            return c / a;
        };
        let w = (c - s + self.damping * self.link_velocity) / (a + self.damping);
        let raw = s + self.damping * (w - self.link_velocity);
        if raw * s >= 0.0 {
            w
        } else {
            // The clamp is active: no torque at the solution.
            c / a
        }
    }
}

impl Actuator {
    /// An actuator at rest with its rotor centred in the gap at link position `q0`.
    pub fn new(params: MotorParams, q0: f64) -> Result<Self, ParamError> {
        params.validate()?;
        Ok(Self {
            params,
            current: 0.0,
            theta: q0,
            omega: 0.0,
            voltage: 0.0,
            torque: 0.0,
        })
    }

    /// The parameters.
    pub fn params(&self) -> &MotorParams {
        &self.params
    }

    /// Put the actuator at rest at rotor position `theta` (link side), no current.
    pub fn reset(&mut self, theta: f64) {
        self.current = 0.0;
        self.theta = theta;
        self.omega = 0.0;
        self.voltage = 0.0;
        self.torque = 0.0;
    }

    /// Set the rotor state directly (link-side angle and velocity), e.g. for tests.
    pub fn set_rotor(&mut self, theta: f64, omega: f64) {
        self.theta = theta;
        self.omega = omega;
    }

    /// Winding current i (A), what the robot reports as the motor current.
    pub fn current(&self) -> f64 {
        self.current
    }

    /// Rotor angle at the link side, `θ_m / N` (rad); the link angle when rigid.
    pub fn motor_position(&self) -> f64 {
        self.theta
    }

    /// Rotor velocity at the link side, `θ̇_m / N` (rad/s); the link velocity when rigid.
    pub fn motor_velocity(&self) -> f64 {
        self.omega
    }

    /// Servo output voltage applied during the last step (V), after saturation.
    pub fn voltage(&self) -> f64 {
        self.voltage
    }

    /// Torque transmitted to the link during the last step (N·m).
    pub fn transmitted_torque(&self) -> f64 {
        self.torque
    }

    /// Inertia the caller must add to the link's (armature), `J_m N²` when rigidly geared.
    pub fn reflected_armature(&self) -> f64 {
        if self.params.effects.backlash {
            0.0
        } else {
            self.params.reflected_inertia()
        }
    }

    /// Friction the caller must apply to the link velocity (rotor's too when rigid).
    pub fn link_friction(&self) -> Friction {
        let p = &self.params;
        match (p.effects.friction, p.effects.backlash) {
            (false, _) => Friction::ZERO,
            (true, true) => p.link_friction,
            (true, false) => p
                .link_friction
                .plus(&p.motor_friction.reflected(p.gear_ratio)),
        }
    }

    /// Largest explicit-coupling step (s) for a link of inertia `link_inertia`; use ≤ ½ of it.
    ///
    /// It is the smallest of the bounds `h ω < 2` for the explicit parts: the backlash
    /// spring between rotor and link and its damper on the link side, the sampled servo
    /// (stiffness and damping through the motor) and, when rigid, the back-EMF damping on
    /// the link.
    pub fn stable_step_bound(&self, link_inertia: f64) -> f64 {
        let p = &self.params;
        let g = p.torque_gain();
        let servo_body = if p.effects.backlash {
            p.reflected_inertia()
        } else {
            link_inertia + p.reflected_inertia()
        };
        let mut bound = f64::INFINITY;
        let k_servo = g * p.kp;
        if k_servo > 0.0 {
            bound = bound.min(2.0 / (k_servo / servo_body).sqrt());
        }
        let d_servo = g * p.kd;
        if d_servo > 0.0 {
            bound = bound.min(2.0 * servo_body / d_servo);
        }
        if p.effects.backlash {
            let w2 = p.backlash_stiffness * (1.0 / p.reflected_inertia() + 1.0 / link_inertia);
            bound = bound.min(2.0 / w2.sqrt());
            // The gear damper acts on the link's step-start velocity.
            if p.backlash_damping > 0.0 {
                bound = bound.min(2.0 * link_inertia / p.backlash_damping);
            }
        } else if p.effects.motor_dynamics {
            bound = bound.min(2.0 * servo_body / p.back_emf_damping());
        }
        bound
    }

    /// The tracking error the robot reports, `q_cmd − q` with `q` the joint-side sensor.
    pub fn tracking_error(q_cmd: f64, link_q: f64) -> f64 {
        q_cmd - link_q
    }

    /// Advance the motor by `h` seconds and return the torque applied to the link (N·m).
    ///
    /// `link_q`, `link_qdot` are the link's state at the step start; the caller applies
    /// the returned torque over the step, adds [`Self::reflected_armature`] to the link's
    /// inertia and applies [`Self::link_friction`] (e.g. with [`implicit_friction_step`]).
    /// `q_cmd_dot` is the commanded velocity used in `ε̇`; `None` means 0, i.e. the
    /// derivative term only damps the measured velocity (no derivative kick on steps).
    pub fn step(
        &mut self,
        h: f64,
        q_cmd: f64,
        q_cmd_dot: Option<f64>,
        link_q: f64,
        link_qdot: f64,
    ) -> f64 {
        let p = &self.params;
        let fx = p.effects;
        let (enc, enc_dot) = if fx.backlash && p.feedback == ServoFeedback::Motor {
            (self.theta, self.omega)
        } else {
            (link_q, link_qdot)
        };
        let e = q_cmd - enc;
        let e_dot = q_cmd_dot.unwrap_or(0.0) - enc_dot;
        let u = (p.kp * e + p.kd * e_dot).clamp(-p.voltage_limit, p.voltage_limit);
        self.voltage = u;
        let kt = p.gear_ratio * p.torque_constant;
        let ke = p.gear_ratio * p.back_emf_constant;

        if !fx.backlash {
            // Rigid gearing: the rotor moves with the link; its inertia and friction are
            // the caller's (armature, link friction), only the drive torque is returned.
            let tau = if fx.motor_dynamics {
                // Backward Euler on L di/dt = u − R i − ke q̇: L/R ≪ h would ring otherwise.
                let i = (p.inductance * self.current / h + u - ke * link_qdot)
                    / (p.inductance / h + p.resistance);
                self.current = i;
                kt * i
            } else {
                self.current = u / p.resistance;
                kt * self.current
            };
            self.theta = link_q;
            self.omega = link_qdot;
            self.torque = tau;
            return tau;
        }

        // The rotor is its own body. New velocity w solves the monotone equation
        //   a w + τ_l(w) + f_c(w) = b
        // where a, b collect inertia, drive, back-EMF and viscous terms (all implicit in w)
        // and f_c is the set-valued rotor Coulomb/breakaway friction.
        let jr = p.reflected_inertia();
        let mut a = jr / h;
        let mut b = jr * self.omega / h;
        // Current as an affine function of w: i(w) = c0 − c1 w.
        let (c0, c1) = if fx.motor_dynamics {
            let den = p.inductance / h + p.resistance;
            ((p.inductance * self.current / h + u) / den, ke / den)
        } else {
            (u / p.resistance, 0.0)
        };
        a += kt * c1;
        b += kt * c0;
        let friction = if fx.friction {
            p.motor_friction.reflected(p.gear_ratio)
        } else {
            Friction::ZERO
        };
        a += friction.viscous;
        let contact = Contact {
            delta: self.theta - link_q,
            half_gap: 0.5 * p.backlash,
            stiffness: p.backlash_stiffness,
            damping: p.backlash_damping,
            link_velocity: link_qdot,
        };
        // Stick–slip: if the rotor can stay (or come to) rest with friction within its
        // bound, it does; the bound is the breakaway torque while stuck.
        let residual_at_rest = contact.torque(0.0) - b;
        let bound = if self.omega == 0.0 {
            friction.breakaway
        } else {
            friction.coulomb
        };
        let w = if residual_at_rest.abs() <= bound {
            0.0
        } else if residual_at_rest < 0.0 {
            contact.solve(a, b - friction.coulomb)
        } else {
            contact.solve(a, b + friction.coulomb)
        };
        let tau = contact.torque(w);
        self.current = c0 - c1 * w;
        self.omega = w;
        self.theta += h * w;
        self.torque = tau;
        tau
    }
}

/// A robot module's motor types, named, with their full parameter sets.
pub fn module_motor_types(module: &dyn RobotModule) -> Vec<(String, MotorParams)> {
    module
        .motor_types()
        .iter()
        .map(|(name, r)| (name.clone(), MotorParams::from_ratings(r)))
        .collect()
}

/// The parameters of the motor driving a joint per the robot module's motor table, `None`
/// if the module has none for it.
pub fn module_params_for_joint(module: &dyn RobotModule, joint: &str) -> Option<MotorParams> {
    let t = module.joint_motor_type(joint)?;
    module
        .motor_types()
        .iter()
        .find(|(name, _)| *name == t)
        .map(|(_, r)| MotorParams::from_ratings(r))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn derived_figures_match_the_rating_rules() {
        let r = MotorRatings {
            effort: 5.0,
            velocity: 4.0,
            supply_voltage: 24.0,
            motor_constant: 0.02,
            rotor_inertia: 1e-6,
            inductance: 1e-3,
            backlash: 0.02,
            deflection_at_effort: 0.05,
            saturating_error: 0.25,
        };
        let p = MotorParams::from_ratings(&r);
        assert!((p.no_load_speed() - 1.15 * 4.0).abs() < 1e-12);
        assert!((p.stall_torque() - 1.5 * 5.0).abs() < 1e-12);
        assert!((p.servo_stiffness() - 6.0 * 5.0).abs() < 1e-9);
        assert!((p.backlash_stiffness - 100.0).abs() < 1e-12);
    }

    #[test]
    fn servo_voltage_saturates() {
        let p = MotorParams::nao_like().with_effects(EffectSwitches::NONE);
        let mut a = Actuator::new(p.clone(), 0.0).unwrap();
        let tau = a.step(1e-3, 100.0, None, 0.0, 0.0);
        assert_eq!(a.voltage(), p.voltage_limit);
        assert!((tau - p.stall_torque()).abs() < 1e-12);
    }

    #[test]
    fn invalid_parameters_are_named() {
        let mut p = MotorParams::nao_like();
        p.resistance = 0.0;
        let e = Actuator::new(p, 0.0).unwrap_err();
        assert_eq!(e.name, "resistance");
        let mut p = MotorParams::nao_like();
        p.link_friction.breakaway = 0.5 * p.link_friction.coulomb;
        assert_eq!(p.validate().unwrap_err().name, "link_friction");
        assert!(MotorParams::default_for_effort(f64::NAN).validate().is_ok());
    }

    #[test]
    fn default_for_effort_is_valid_across_sizes() {
        for effort in [0.05, 0.2, 1.0, 5.0, 30.0, 150.0] {
            let p = MotorParams::default_for_effort(effort);
            p.validate().unwrap();
            assert!((p.gear_ratio - 150.0).abs() < 1e-9);
            assert!((p.stall_torque() - 1.5 * effort).abs() < 1e-9 * effort);
        }
    }

    #[test]
    fn rotor_stays_stuck_below_breakaway() {
        // Backlash in contact, link held at rest: a drive below the rotor breakaway plus
        // the spring must not move the rotor (exact stiction, not creeping).
        let mut p = MotorParams::nao_like();
        p.effects = EffectSwitches {
            motor_dynamics: false,
            backlash: true,
            friction: true,
        };
        let mut a = Actuator::new(p.clone(), 0.0).unwrap();
        // Inside the gap, command that asks for 50 % of the rotor breakaway torque.
        let brk = p.motor_friction.reflected(p.gear_ratio).breakaway;
        let eps = 0.5 * brk / p.servo_stiffness();
        for _ in 0..100 {
            a.step(1e-3, eps, None, 0.0, 0.0);
        }
        assert_eq!(a.motor_position(), 0.0);
        assert_eq!(a.motor_velocity(), 0.0);
    }
}
