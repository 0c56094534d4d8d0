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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::robot::ShapeGeometry;
    use crate::spatial::axis_angle;
    use nalgebra::Vector3;

    #[test]
    fn a_quarter_turn_moves_the_rim_by_its_chord() {
        // A 1 m sphere turned by 90° about z: a rim point moves along the chord √2 · 1 m,
        // which is 2 sin(45°) · r, and the centre stays.
        let s = Shape::new("s", &ShapeGeometry::Sphere { radius: 1.0 }).unwrap();
        let to = Transform::new(
            axis_angle(&Vector3::z(), std::f64::consts::FRAC_PI_2),
            Vector3::zeros(),
        );
        let d = max_displacement(&s, &Transform::identity(), &to);
        // 1e-12: closed form, rounding only.
        assert!((d - 2f64.sqrt()).abs() < 1e-12, "{d}");
    }

    #[test]
    fn the_lower_bound_of_two_boxes_is_below_their_distance() {
        // Unit cubes (half extents 0.5) 3 m apart along x: their faces are 2 m apart and
        // their bounding spheres (radius √0.75 ≈ 0.866) 3 − 1.732 = 1.268 m.
        let g = ShapeGeometry::Box {
            half_extents: [0.5, 0.5, 0.5],
        };
        let a = Shape::new("a", &g).unwrap();
        let b = Shape::new("b", &g).unwrap();
        let pose_b = Transform::from_translation(Vector3::new(3.0, 0.0, 0.0));
        let lb = distance_lower_bound(&a, &Transform::identity(), &b, &pose_b);
        // 1e-12: closed form.
        assert!((lb - (3.0 - 3f64.sqrt())).abs() < 1e-12, "{lb}");
        let exact = crate::collision::distance(&a, &Transform::identity(), &b, &pose_b);
        assert!(lb <= exact.distance);
    }
}
