//! The collision broad phase's bounds (`collision::distance_lower_bound`,
//! `collision::max_displacement`) against closed forms and the exact distance.

use nalgebra::Vector3;
use proptest::prelude::*;
use tact_framework::collision::{distance, distance_lower_bound, max_displacement, Shape};
use tact_framework::robot::ShapeGeometry;
use tact_framework::spatial::{axis_angle, Transform};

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
    let exact = distance(&a, &Transform::identity(), &b, &pose_b);
    assert!(lb <= exact.distance);
}

fn geometry() -> impl Strategy<Value = ShapeGeometry> {
    prop_oneof![
        (0.01f64..0.3).prop_map(|radius| ShapeGeometry::Sphere { radius }),
        (0.01f64..0.2, 0.0f64..0.3).prop_map(|(radius, half_length)| ShapeGeometry::Capsule {
            radius,
            half_length
        }),
        (0.01f64..0.3, 0.01f64..0.3, 0.01f64..0.3).prop_map(|(x, y, z)| ShapeGeometry::Box {
            half_extents: [x, y, z]
        }),
        (0.01f64..0.2, 0.01f64..0.3).prop_map(|(radius, half_length)| ShapeGeometry::Cylinder {
            radius,
            half_length
        }),
        // Hulls off the frame origin: their sphere is centred on the points' mean.
        prop::collection::vec(prop::array::uniform3(0.1f64..0.4), 5..9).prop_map(|p| {
            ShapeGeometry::ConvexHull {
                points: p.into_iter().map(nalgebra::Point3::from).collect(),
            }
        }),
    ]
}

fn pose() -> impl Strategy<Value = Transform> {
    (
        prop::array::uniform3(-1.0f64..1.0),
        prop::array::uniform3(-std::f64::consts::PI..std::f64::consts::PI),
    )
        .prop_map(|(xyz, rpy)| Transform::from_xyz_rpy(xyz, rpy))
}

proptest! {
    // 2 000 random pairs and motions: both bounds hold for every shape kind.
    #![proptest_config(ProptestConfig::with_cases(2000))]

    #[test]
    fn the_bounds_hold_for_random_shapes_and_motions(
        ga in geometry(), gb in geometry(), pa in pose(), pb in pose(), pa2 in pose(),
    ) {
        // A random hull may be flat: such a shape is refused and the case skipped.
        let (Ok(a), Ok(b)) = (Shape::new("a", &ga), Shape::new("b", &gb)) else {
            return Ok(());
        };
        let d = distance(&a, &pa, &b, &pb).distance;
        let lb = distance_lower_bound(&a, &pa, &b, &pb);
        // 1e-9: the exact query's rounding (2e-5 m too large for cylinders is on the safe
        // side of a lower bound).
        prop_assert!(lb <= d + 1e-9, "lower bound {} above the distance {}", lb, d);
        // Moving `a` from pa to pa2 changes a separated pair's distance by at most how far
        // a's points move.
        let d2 = distance(&a, &pa2, &b, &pb).distance;
        if d > 0.0 && d2 > 0.0 {
            let moved = max_displacement(&a, &pa, &pa2);
            // 3e-5: twice the cylinders' GJK error, see `collision::Proximity`.
            prop_assert!((d - d2).abs() <= moved + 3e-5, "{} {} moved {}", d, d2, moved);
        }
    }
}
