//! Cheap bounds on the distance between two shapes, from their bounding spheres: the broad
//! phase that lets a collision constraint skip the exact query for pairs far apart.

use super::shape::Shape;
use crate::spatial::Transform;

/// A lower bound on the signed distance between shape `a` at `pose_a` and `b` at `pose_b`:
/// the gap between their bounding spheres (negative when the spheres overlap). Exact for
/// two spheres.
pub fn distance_lower_bound(a: &Shape, pose_a: &Transform, b: &Shape, pose_b: &Transform) -> f64 {
    let (ca, ra) = a.bounding_sphere();
    let (cb, rb) = b.bounding_sphere();
    (pose_b.transform_point(&cb) - pose_a.transform_point(&ca)).norm() - ra - rb
}

/// An upper bound on how far any point of `shape` moves when its pose goes from `from` to
/// `to`: its bounding sphere's centre moves by `Δc`, and a point at `u` from the centre
/// (|u| ≤ r) by at most `Δc + ‖R_to − R_from‖ r`. The spectral norm of the rotation change is
/// `2 sin(θ/2) = √(3 − tr(R_to R_fromᵀ))` for the angle θ between the two orientations.
///
/// The distance between two shapes changes by at most the sum of their bounds (each point of
/// either shape moves at most that far), which is what bounds the two-step extrapolation of
/// a pair's distance.
pub fn max_displacement(shape: &Shape, from: &Transform, to: &Transform) -> f64 {
    let (c, r) = shape.bounding_sphere();
    let centre = (to.transform_point(&c) - from.transform_point(&c)).norm();
    let trace = (to.rotation * from.rotation.transpose()).trace();
    centre + (3.0 - trace).max(0.0).sqrt() * r
}
