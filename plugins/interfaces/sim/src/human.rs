//! The human model's own joint torques: a posture hold or a scripted torque profile.
//!
//! In `hold` mode every joint is a spring–damper about the initial posture, plus (by
//! default) compensation of its gravity and velocity terms, so that a seated or lying
//! person keeps still until something pushes. In `torque_profile` mode the joints named by
//! a profile are driven by a piecewise-linear torque of time (the person's own effort,
//! e.g. a frail arm raise that stalls below shoulder height) plus a small viscous damping;
//! the other joints are held as in `hold`. Springs and dampers are integrated implicitly
//! by the body step, so any stiffness is stable.

/// A piecewise-linear torque of time (N·m), held constant outside its time range.
#[derive(Clone, Debug, PartialEq)]
pub struct TorqueProfile {
    /// Sample times (s), strictly increasing.
    pub times: Vec<f64>,
    /// Torque at each sample time (N·m).
    pub torques: Vec<f64>,
}

impl TorqueProfile {
    /// The torque at time `t` by linear interpolation.
    pub fn at(&self, t: f64) -> f64 {
        let (ts, ys) = (&self.times, &self.torques);
        match ts.iter().position(|&ti| ti > t) {
            None => *ys.last().unwrap_or(&0.0),
            Some(0) => ys[0],
            Some(i) => {
                let s = (t - ts[i - 1]) / (ts[i] - ts[i - 1]);
                ys[i - 1] + s * (ys[i] - ys[i - 1])
            }
        }
    }
}

/// One joint of the human drive.
#[derive(Clone, Debug)]
pub(crate) struct HumanJoint {
    /// Configuration index.
    pub q_index: usize,
    /// Velocity column.
    pub v_index: usize,
    /// Posture held (rad).
    pub hold: f64,
    /// Spring stiffness (N·m/rad); 0 for a profile-driven joint.
    pub stiffness: f64,
    /// Damping (N·m·s/rad).
    pub damping: f64,
    /// Add the joint's gravity and velocity terms `c(q, v)` to its torque.
    pub gravity_compensation: bool,
    /// The joint's scripted torque, if profile-driven.
    pub profile: Option<TorqueProfile>,
}

/// The human's joint torques.
#[derive(Clone, Debug)]
pub(crate) struct HumanDrive {
    joints: Vec<HumanJoint>,
}

impl HumanDrive {
    /// A drive from its joints.
    pub fn new(joints: Vec<HumanJoint>) -> Self {
        Self { joints }
    }

    /// The joints.
    pub fn joints(&self) -> &[HumanJoint] {
        &self.joints
    }

    /// The joints, mutably.
    pub fn joints_mut(&mut self) -> &mut [HumanJoint] {
        &mut self.joints
    }

    /// Explicit torque of joint `j` at time `t` and state `(q, v)`, with the stiffness and
    /// damping the integrator must treat implicitly.
    pub fn joint_torque(&self, j: &HumanJoint, t: f64, q: f64, v: f64) -> (f64, f64, f64) {
        let scripted = j.profile.as_ref().map_or(0.0, |p| p.at(t));
        let tau = j.stiffness * (j.hold - q) - j.damping * v + scripted;
        (tau, j.stiffness, j.damping)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn profile_interpolates_and_holds_its_ends() {
        let p = TorqueProfile {
            times: vec![0.0, 1.0, 3.0],
            torques: vec![0.0, 2.0, -2.0],
        };
        assert_eq!(p.at(-1.0), 0.0);
        assert_eq!(p.at(0.5), 1.0);
        assert_eq!(p.at(2.0), 0.0);
        assert_eq!(p.at(5.0), -2.0);
    }
}
