//! Kinetic and potential energy.

use super::{forward_kinematics_bias, Data};
use crate::model::Model;
use nalgebra::DVector;

/// Kinetic energy `½ vᵀ M v`, from the body twists.
pub fn kinetic_energy(model: &Model, data: &mut Data, q: &DVector<f64>, v: &DVector<f64>) -> f64 {
    forward_kinematics_bias(model, data, q, v);
    (0..model.nbodies())
        .map(|i| model.inertias[i].kinetic_energy(&data.v[i]))
        .sum()
}

/// Potential energy of gravity `−Σ mᵢ g·cᵢ` (zero at the world origin).
pub fn potential_energy(model: &Model, data: &mut Data, q: &DVector<f64>) -> f64 {
    super::forward_kinematics(model, data, q);
    (0..model.nbodies())
        .map(|i| {
            let y = &model.inertias[i];
            -y.mass * model.gravity.dot(&data.o_mi[i].transform_point(&y.com))
        })
        .sum()
}
