//! A single joint: one actuator driving a 1-DoF gravity-free link, integrated together.

use super::{Actuator, Friction, MotorParams, ParamError};

/// New link velocity after a step of `h` under torque `tau` with implicit friction.
///
/// Solves `inertia (v⁺ − v) / h = tau − viscous v⁺ − f`, with `f` the set-valued dry friction:
/// the joint sticks (`v⁺ = 0` exactly) when the torque needed to hold it is within the
/// breakaway torque (if it was at rest) or the Coulomb torque (if it was sliding), and
/// slides with Coulomb friction otherwise. Being implicit it is stable for any step and it
/// does not chatter around zero velocity, which an explicit `sign(v)` would.
pub fn implicit_friction_step(v: f64, h: f64, inertia: f64, tau: f64, friction: &Friction) -> f64 {
    // The torque that would be needed to bring the joint to rest in this step.
    let drive = inertia * v / h + tau;
    let bound = if v == 0.0 {
        friction.breakaway
    } else {
        friction.coulomb
    };
    if drive.abs() <= bound {
        0.0
    } else {
        (drive - friction.coulomb * drive.signum()) / (inertia / h + friction.viscous)
    }
}

/// One actuator and a 1-DoF link of constant inertia with no gravity, stepped together.
///
/// Each [`JointPlant::step`] is what a rigid-body simulator does per joint: the actuator
/// advances its motor and returns the gear torque, then the link takes a semi-implicit
/// Euler step (`v` first, with implicit link friction, then `q` with the new `v`).
#[derive(Clone, Debug)]
pub struct JointPlant {
    actuator: Actuator,
    inertia: f64,
    q: f64,
    v: f64,
}

impl JointPlant {
    /// A plant at rest at `q0`, link inertia `inertia` (kg·m², rotor excluded).
    pub fn new(params: MotorParams, inertia: f64, q0: f64) -> Result<Self, ParamError> {
        if !(inertia.is_finite() && inertia > 0.0) {
            return Err(ParamError {
                name: "inertia",
                value: inertia,
                reason: "the link inertia must be finite and > 0",
            });
        }
        Ok(Self {
            actuator: Actuator::new(params, q0)?,
            inertia,
            q: q0,
            v: 0.0,
        })
    }

    /// Advance by `h` under command `q_cmd` (and `q_cmd_dot`) and external torque `tau_ext`.
    ///
    /// Returns the torque the gear applied to the link during the step.
    pub fn step(&mut self, h: f64, q_cmd: f64, q_cmd_dot: Option<f64>, tau_ext: f64) -> f64 {
        let tau = self.actuator.step(h, q_cmd, q_cmd_dot, self.q, self.v);
        let inertia = self.inertia + self.actuator.reflected_armature();
        let friction = self.actuator.link_friction();
        self.v = implicit_friction_step(self.v, h, inertia, tau + tau_ext, &friction);
        self.q += h * self.v;
        tau
    }

    /// Link position q (rad), what the joint sensor reads.
    pub fn q(&self) -> f64 {
        self.q
    }

    /// Link velocity q̇ (rad/s).
    pub fn v(&self) -> f64 {
        self.v
    }

    /// Set the link state (rad, rad/s), e.g. for tests; the actuator is left as it is.
    pub fn set_link(&mut self, q: f64, v: f64) {
        self.q = q;
        self.v = v;
    }

    /// Link inertia (kg·m²), rotor excluded.
    pub fn inertia(&self) -> f64 {
        self.inertia
    }

    /// The actuator.
    pub fn actuator(&self) -> &Actuator {
        &self.actuator
    }

    /// The actuator, mutably (to set its state in tests).
    pub fn actuator_mut(&mut self) -> &mut Actuator {
        &mut self.actuator
    }

    /// The tracking error the robot would report, `q_cmd − q`.
    pub fn tracking_error(&self, q_cmd: f64) -> f64 {
        q_cmd - self.q
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const FR: Friction = Friction {
        viscous: 0.1,
        coulomb: 1.0,
        breakaway: 1.5,
    };

    #[test]
    fn friction_sticks_below_breakaway_and_slides_above() {
        // At rest, 1.4 N·m < 1.5 N·m breakaway: stays; 1.6 N·m: slides with 1.0 N·m.
        assert_eq!(implicit_friction_step(0.0, 1e-3, 0.1, 1.4, &FR), 0.0);
        let v = implicit_friction_step(0.0, 1e-3, 0.1, 1.6, &FR);
        // v (I/h + b) = 0.6 → v = 0.6 / 100.1
        assert!((v - 0.6 / 100.1).abs() < 1e-15);
    }

    #[test]
    fn sliding_joint_stops_exactly_instead_of_chattering() {
        // Sliding at 1 mm/s with no drive: Coulomb 1 N·m exceeds I v / h = 0.1 N·m → stop.
        assert_eq!(implicit_friction_step(1e-3, 1e-3, 0.1, 0.0, &FR), 0.0);
        // Sliding with a torque between Coulomb and breakaway keeps it sliding.
        let v = implicit_friction_step(0.5, 1e-3, 0.1, 1.2, &FR);
        assert!(v > 0.5);
    }
}
