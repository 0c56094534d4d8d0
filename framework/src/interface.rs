//! Where sensor readings come in and commands go out: the boundary to a robot or simulator.
//!
//! Each control step the runner calls [`Interface::read`] (the interface writes encoder
//! positions and velocities into every robot's `q_measured`/`v_measured`, and device states
//! such as touch sensors), then runs observers, the FSM and the QP, then calls
//! [`Interface::write`]: the interface sends each robot's desired joint positions (the
//! control state `q`, in the module's reference joint order, see
//! [`joint_targets`]), the desired base velocity for a mobile base (the root part of `v`),
//! and pending device commands. A bridge to a real robot (NAOqi, a UDP link) implements the
//! same trait; it must never forward a non-finite or out-of-limit target, which
//! [`joint_targets`] guarantees by construction.

use crate::controller::Controller;
use crate::robot::Robot;
use thiserror::Error;

/// The interface failed to read or write.
#[derive(Debug, Error, Clone, PartialEq)]
#[error("interface '{interface}': {message}")]
pub struct InterfaceError {
    /// The interface's name.
    pub interface: String,
    /// What went wrong.
    pub message: String,
}

/// A source of sensor readings and a sink of commands.
pub trait Interface: Send {
    /// Short name (`kinematic`, `sim`, `naoqi`, …).
    fn name(&self) -> &str;
    /// Called once before the first step.
    fn start(&mut self, ctl: &mut Controller) -> Result<(), InterfaceError>;
    /// Writes this step's sensor readings into the robots' measured state.
    fn read(&mut self, ctl: &mut Controller) -> Result<(), InterfaceError>;
    /// Sends this step's commands and advances the plant by one control period.
    fn write(&mut self, ctl: &mut Controller) -> Result<(), InterfaceError>;
    /// Called once after the last step (also after a failure).
    fn stop(&mut self, _ctl: &mut Controller) {}
}

/// The desired position of every joint of the robot's reference order, clamped into the
/// joint limits; `None` if any value is not finite (nothing may then be sent).
pub fn joint_targets(robot: &Robot) -> Option<Vec<f64>> {
    let mut out = Vec::with_capacity(robot.reference_joints.len());
    for &b in &robot.reference_joints {
        let j = &robot.model.joints[b];
        let q = robot.q[j.q_index];
        if !q.is_finite() {
            return None;
        }
        out.push(q.clamp(j.lower, j.upper));
    }
    Some(out)
}

/// Feedback of the control state itself: measured = desired (mc_rtc's open-loop "ticker").
#[derive(Debug, Default)]
pub struct KinematicInterface;

impl Interface for KinematicInterface {
    fn name(&self) -> &str {
        "kinematic"
    }

    fn start(&mut self, ctl: &mut Controller) -> Result<(), InterfaceError> {
        self.read(ctl)
    }

    fn read(&mut self, ctl: &mut Controller) -> Result<(), InterfaceError> {
        // An observed robot keeps the measured state something else wrote (a tracker).
        for r in ctl.robots.iter_mut().filter(|r| !r.is_observed()) {
            r.q_measured.copy_from(&r.q);
            r.v_measured.copy_from(&r.v);
        }
        Ok(())
    }

    fn write(&mut self, ctl: &mut Controller) -> Result<(), InterfaceError> {
        for r in &ctl.robots {
            // The check `joint_targets` makes, without building the list each cycle.
            let finite = r
                .reference_joints
                .iter()
                .all(|&b| r.q[r.model.joints[b].q_index].is_finite());
            if !finite {
                return Err(InterfaceError {
                    interface: self.name().into(),
                    message: format!("robot '{}' has a non-finite joint target", r.name),
                });
            }
        }
        Ok(())
    }
}
