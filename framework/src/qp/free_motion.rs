//! The robots' kinematics after one control period at zero acceleration, shared by every
//! constraint of a step.
//!
//! Collision avoidance measures each pair at the configuration `q ⊕ q̇ dt` the robots reach
//! with `q̈ = 0` (see [`crate::constraints::collision`]). A manifest often has several
//! collision constraints on the same robot (self-collision, robot–person, robot–chair):
//! each used to run that forward kinematics, and the joint Jacobians there, for itself.
//! [`FreeMotion`] runs them once per robot and state, lent to every constraint through
//! [`QpContext::free_motion`](super::task::QpContext::free_motion).
//!
//! An entry is reused only while its inputs are bitwise the same (the model, `q`, `q̇` and
//! `dt` it was computed from), so a constraint reads exactly what it would have computed:
//! the rows do not change by a bit.

use std::cell::{RefCell, RefMut};
use std::sync::Arc;

use nalgebra::DVector;

use crate::dynamics::{self, Data};
use crate::model::Model;
use crate::robot::Robot;

/// One robot's free-motion kinematics and the state they were computed from.
#[derive(Clone, Debug)]
pub struct FreeMotionRobot {
    /// The model the entry is for (compared by address).
    model: Option<Arc<Model>>,
    /// The inputs: `q`, `q̇` and `dt` at the last computation.
    q_in: DVector<f64>,
    v_in: DVector<f64>,
    dt: f64,
    /// `q ⊕ q̇ dt`.
    q: DVector<f64>,
    /// Placements at `q`, and joint Jacobians once `jacobians` is set.
    data: Option<Data>,
    jacobians: bool,
}

impl Default for FreeMotionRobot {
    fn default() -> Self {
        Self {
            model: None,
            q_in: DVector::zeros(0),
            v_in: DVector::zeros(0),
            dt: f64::NAN,
            q: DVector::zeros(0),
            data: None,
            jacobians: false,
        }
    }
}

impl FreeMotionRobot {
    /// Brings the entry to `robot`'s state after `dt` at zero acceleration (forward
    /// kinematics only when an input changed).
    fn update(&mut self, robot: &Robot, dt: f64) {
        let same_model = self
            .model
            .as_ref()
            .is_some_and(|m| Arc::ptr_eq(m, &robot.model));
        if same_model && self.dt == dt && self.q_in == robot.q && self.v_in == robot.v {
            return;
        }
        if !same_model {
            self.model = Some(robot.model.clone());
            self.data = Some(Data::new(&robot.model));
            self.q_in = robot.q.clone();
            self.v_in = robot.v.clone();
            self.q = robot.q.clone();
        }
        self.q_in.copy_from(&robot.q);
        self.v_in.copy_from(&robot.v);
        self.dt = dt;
        let model = &robot.model;
        model.integrate_into(&robot.q, &robot.v, dt, &mut self.q);
        let data = self.data.as_mut().expect("sized with the model above");
        dynamics::forward_kinematics(model, data, &self.q);
        self.jacobians = false;
    }

    /// Placements at `q ⊕ q̇ dt`.
    pub fn data(&self) -> &Data {
        self.data
            .as_ref()
            .expect("FreeMotion::robot fills the entry")
    }

    /// Placements and joint Jacobians at `q ⊕ q̇ dt` (the Jacobians computed on first use).
    pub fn data_with_jacobians(&mut self) -> &Data {
        let model = self
            .model
            .as_ref()
            .expect("FreeMotion::robot fills the entry");
        let data = self
            .data
            .as_mut()
            .expect("FreeMotion::robot fills the entry");
        if !self.jacobians {
            dynamics::compute_joint_jacobians(model, data);
            self.jacobians = true;
        }
        data
    }
}

/// Every robot's free-motion kinematics of the current step, filled on first request;
/// see the module documentation.
#[derive(Debug, Default)]
pub struct FreeMotion {
    robots: RefCell<Vec<FreeMotionRobot>>,
}

impl FreeMotion {
    /// Brings the entries of robots `indices` of `robots` to their state after `dt` at zero
    /// acceleration, and lends every entry (indexed like `robots`) until the guard drops.
    ///
    /// # Panics
    /// If the entries are already lent (a constraint holding the guard while another
    /// asks).
    pub fn robots(
        &self,
        robots: &[Robot],
        indices: impl IntoIterator<Item = usize>,
        dt: f64,
    ) -> RefMut<'_, Vec<FreeMotionRobot>> {
        let mut all = self.robots.borrow_mut();
        if all.len() < robots.len() {
            all.resize_with(robots.len(), FreeMotionRobot::default);
        }
        for r in indices {
            all[r].update(&robots[r], dt);
        }
        all
    }
}
