//! `Shape`: a validated convex collision shape, backed by a parry shape.

use super::convert::{point_from_glam, point_to_glam, transform_to_pose};
use crate::robot::ShapeGeometry;
use crate::spatial::{axis_angle, Transform};
use glamx::DPose3;
use nalgebra::{Point3, Vector3};
use parry3d_f64::shape::{Ball, Capsule, ConvexPolyhedron, Cuboid, Cylinder, Segment, SharedShape};

/// Relative tolerance below which hull points count as coincident, collinear or coplanar.
///
/// It is relative to the hull's size so that the test means the same for a fingertip and a
/// torso; 1e-9 is far above rounding noise and far below any real geometric feature.
const DEGENERACY_TOLERANCE: f64 = 1e-9;

/// Why a collision shape could not be built.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("collision shape `{shape}`: {reason}")]
pub struct ShapeError {
    /// Name of the offending shape.
    pub shape: String,
    /// What is wrong with its geometry.
    pub reason: String,
}

/// A convex collision shape in its own frame, ready for distance queries.
///
/// The shape frame is the one [`ShapeGeometry`] is described in (capsules and cylinders along
/// its z axis). Cloning is cheap: the parry geometry is shared.
#[derive(Clone, Debug)]
pub struct Shape {
    name: String,
    /// The whole shape, as parry sees it.
    full: SharedShape,
    /// For a capsule: its axis segment and radius (the capsule is the segment inflated by the
    /// radius). parry's GJK on a capsule's round support function stops up to ~1e-5 m above the
    /// true distance and EPA is coarser still, while on the segment it terminates exactly; so
    /// distances are computed between cores and the radius added back, whenever the cores do
    /// not themselves touch.
    core: Option<(SharedShape, f64)>,
    /// Pose of parry's native frame in our shape frame, when they differ. parry's cylinder is
    /// along y and ours along z; keeping the offset here (instead of approximating the cylinder
    /// by a hull) keeps the round side exact.
    native_offset: Option<DPose3>,
    /// A sphere (centre in the shape frame, radius) that holds the whole shape.
    bound: (Vector3<f64>, f64),
}

impl Shape {
    /// Builds a shape from its description; `name` is only used in error messages and [`Shape::name`].
    pub fn new(name: impl Into<String>, geometry: &ShapeGeometry) -> Result<Shape, ShapeError> {
        let name = name.into();
        let fail = |reason: String| ShapeError {
            shape: name.clone(),
            reason,
        };
        let mut native_offset = None;
        let mut core = None;
        let bound = bounding_sphere(geometry);
        let full = match geometry {
            ShapeGeometry::Sphere { radius } => {
                positive("radius", *radius).map_err(fail)?;
                SharedShape::new(Ball::new(*radius))
            }
            ShapeGeometry::Capsule {
                radius,
                half_length,
            } => {
                positive("radius", *radius).map_err(fail)?;
                // A zero-length capsule is a sphere, which is still a valid shape.
                non_negative("half_length", *half_length).map_err(fail)?;
                if *half_length == 0.0 {
                    // parry's ball queries are closed-form; a degenerate segment gains nothing.
                    SharedShape::new(Ball::new(*radius))
                } else {
                    let tip = glamx::DVec3::new(0.0, 0.0, *half_length);
                    core = Some((SharedShape::new(Segment::new(-tip, tip)), *radius));
                    SharedShape::new(Capsule::new_z(*half_length, *radius))
                }
            }
            ShapeGeometry::Box { half_extents } => {
                for (axis, h) in ["x", "y", "z"].iter().zip(half_extents) {
                    positive(&format!("half extent along {axis}"), *h).map_err(fail)?;
                }
                let [hx, hy, hz] = *half_extents;
                SharedShape::new(Cuboid::new(glamx::DVec3::new(hx, hy, hz)))
            }
            ShapeGeometry::Cylinder {
                radius,
                half_length,
            } => {
                positive("radius", *radius).map_err(fail)?;
                positive("half_length", *half_length).map_err(fail)?;
                // A quarter turn about x carries parry's y axis onto our z axis.
                let offset = Transform::new(
                    axis_angle(&Vector3::x(), std::f64::consts::FRAC_PI_2),
                    Vector3::zeros(),
                );
                native_offset = Some(transform_to_pose(&offset));
                SharedShape::new(Cylinder::new(*half_length, *radius))
            }
            ShapeGeometry::ConvexHull { points } => {
                check_hull_points(points).map_err(fail)?;
                let points: Vec<_> = points.iter().map(point_to_glam).collect();
                let hull = ConvexPolyhedron::from_convex_hull(&points).ok_or_else(|| {
                    fail("parry could not build the convex hull of these points".into())
                })?;
                SharedShape::new(hull)
            }
        };
        Ok(Shape {
            name,
            full,
            core,
            native_offset,
            bound,
        })
    }

    /// The name given at construction.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// A sphere holding the whole shape: its centre in the shape frame and its radius (m).
    pub fn bounding_sphere(&self) -> (Vector3<f64>, f64) {
        self.bound
    }

    /// Radius of a sphere about the shape frame's origin that encloses the shape (m).
    pub fn bounding_radius(&self) -> f64 {
        let (centre, radius) = self.bounding_sphere();
        centre.norm() + radius
    }

    /// The box along the world axes that holds the shape at world pose `pose`, as its
    /// `(min, max)` corners (m): two shapes whose boxes are disjoint are apart.
    pub fn aabb(&self, pose: &Transform) -> (Point3<f64>, Point3<f64>) {
        let b = parry3d_f64::shape::Shape::compute_aabb(self.parry(), &self.native_pose(pose));
        (point_from_glam(b.mins), point_from_glam(b.maxs))
    }

    /// The whole parry geometry, in its native frame (see [`Shape::native_pose`]).
    pub(crate) fn parry(&self) -> &dyn parry3d_f64::shape::Shape {
        self.full.as_ref()
    }

    /// A core and a margin such that the shape is the core inflated by the margin: the axis
    /// segment and radius for a capsule, the whole shape and zero otherwise.
    pub(crate) fn core(&self) -> (&dyn parry3d_f64::shape::Shape, f64) {
        match &self.core {
            Some((core, margin)) => (core.as_ref(), *margin),
            None => (self.full.as_ref(), 0.0),
        }
    }

    /// The world pose of the parry geometry's native frame, given the world pose of our frame.
    pub(crate) fn native_pose(&self, pose: &Transform) -> DPose3 {
        let pose = transform_to_pose(pose);
        match &self.native_offset {
            Some(offset) => pose * *offset,
            None => pose,
        }
    }
}

/// A sphere holding the shape described by `geometry` (centre in the shape frame, radius):
/// tight for spheres, capsules, boxes and cylinders (centred on the frame origin); for a
/// hull, centred on the mean of its points and reaching the farthest one.
fn bounding_sphere(geometry: &ShapeGeometry) -> (Vector3<f64>, f64) {
    match geometry {
        ShapeGeometry::Sphere { radius } => (Vector3::zeros(), *radius),
        ShapeGeometry::Capsule {
            radius,
            half_length,
        } => (Vector3::zeros(), radius + half_length),
        ShapeGeometry::Box { half_extents } => {
            (Vector3::zeros(), Vector3::from(*half_extents).norm())
        }
        ShapeGeometry::Cylinder {
            radius,
            half_length,
        } => (Vector3::zeros(), radius.hypot(*half_length)),
        ShapeGeometry::ConvexHull { points } => {
            let n = points.len().max(1) as f64;
            let centre = points.iter().map(|p| p.coords).sum::<Vector3<f64>>() / n;
            let radius = points
                .iter()
                .map(|p| (p.coords - centre).norm())
                .fold(0.0, f64::max);
            (centre, radius)
        }
    }
}

/// Checks that a dimension is a finite, strictly positive number.
fn positive(what: &str, value: f64) -> Result<(), String> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(format!("{what} must be finite and > 0, got {value}"))
    }
}

/// Checks that a dimension is a finite, non-negative number.
fn non_negative(what: &str, value: f64) -> Result<(), String> {
    if value.is_finite() && value >= 0.0 {
        Ok(())
    } else {
        Err(format!("{what} must be finite and >= 0, got {value}"))
    }
}

/// Checks that hull points are finite and span a volume.
///
/// parry's hull routine would fail (or return a flat, zero-volume hull) on degenerate input
/// without saying why; doing the check here yields an error a robot author can act on.
fn check_hull_points(points: &[Point3<f64>]) -> Result<(), String> {
    if let Some(i) = points
        .iter()
        .position(|p| !p.coords.iter().all(|c| c.is_finite()))
    {
        return Err(format!(
            "convex hull point {i} is not finite: {:?}",
            points[i]
        ));
    }
    if points.len() < 4 {
        return Err(format!(
            "a convex hull needs at least 4 non-coplanar points, got {}",
            points.len()
        ));
    }
    // Grow a simplex greedily: farthest point from the first, then from that line, then from
    // that plane. If a step gains (relatively) nothing, the points span no volume.
    let p0 = points[0];
    let (i1, size) = farthest(points, |p| (p - p0).norm());
    if size == 0.0 {
        return Err("all convex hull points coincide".into());
    }
    let e1 = (points[i1] - p0) / size;
    let (i2, spread) = farthest(points, |p| e1.cross(&(p - p0)).norm());
    if spread <= DEGENERACY_TOLERANCE * size {
        return Err("convex hull points are collinear".into());
    }
    let normal = e1.cross(&(points[i2] - p0)).normalize();
    let (_, height) = farthest(points, |p| normal.dot(&(p - p0)).abs());
    if height <= DEGENERACY_TOLERANCE * size {
        return Err(
            "convex hull points are coplanar; at least 4 non-coplanar points are needed".into(),
        );
    }
    Ok(())
}

/// Index and value of the point with the largest `score` (the first one on ties).
fn farthest(points: &[Point3<f64>], score: impl Fn(&Point3<f64>) -> f64) -> (usize, f64) {
    points.iter().map(score).enumerate().fold(
        (0, 0.0),
        |best, (i, s)| if s > best.1 { (i, s) } else { best },
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn hull(points: &[[f64; 3]]) -> ShapeGeometry {
        ShapeGeometry::ConvexHull {
            points: points.iter().map(|p| Point3::from(*p)).collect(),
        }
    }

    /// The error must name the shape and say what is wrong.
    fn error_of(geometry: &ShapeGeometry) -> String {
        let err = Shape::new("l_wrist", geometry).expect_err("geometry should be rejected");
        assert_eq!(err.shape, "l_wrist");
        let text = err.to_string();
        assert!(
            text.contains("l_wrist"),
            "error does not name the shape: {text}"
        );
        text
    }

    #[test]
    fn primitives_build() {
        for g in [
            ShapeGeometry::Sphere { radius: 0.1 },
            ShapeGeometry::Capsule {
                radius: 0.05,
                half_length: 0.2,
            },
            ShapeGeometry::Capsule {
                radius: 0.05,
                half_length: 0.0,
            },
            ShapeGeometry::Box {
                half_extents: [0.1, 0.2, 0.3],
            },
            ShapeGeometry::Cylinder {
                radius: 0.05,
                half_length: 0.2,
            },
            hull(&[
                [0.0, 0.0, 0.0],
                [1.0, 0.0, 0.0],
                [0.0, 1.0, 0.0],
                [0.0, 0.0, 1.0],
            ]),
        ] {
            let s = Shape::new("s", &g).unwrap();
            assert_eq!(s.name(), "s");
        }
    }

    #[test]
    fn bad_dimensions_are_rejected() {
        assert!(error_of(&ShapeGeometry::Sphere { radius: 0.0 }).contains("radius"));
        assert!(error_of(&ShapeGeometry::Sphere { radius: f64::NAN }).contains("radius"));
        assert!(error_of(&ShapeGeometry::Capsule {
            radius: 0.1,
            half_length: -1.0
        })
        .contains("half_length"));
        assert!(error_of(&ShapeGeometry::Box {
            half_extents: [0.1, 0.0, 0.1]
        })
        .contains("along y"));
        assert!(error_of(&ShapeGeometry::Cylinder {
            radius: 0.1,
            half_length: f64::INFINITY
        })
        .contains("half_length"));
    }

    #[test]
    fn degenerate_hulls_are_rejected() {
        let three = error_of(&hull(&[[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]));
        assert!(three.contains("at least 4"), "{three}");

        // A unit square: four points, all in z = 0.
        let flat = error_of(&hull(&[
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [1.0, 1.0, 0.0],
            [0.0, 1.0, 0.0],
        ]));
        assert!(flat.contains("coplanar"), "{flat}");

        let line = error_of(&hull(&[
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [2.0, 0.0, 0.0],
            [3.0, 0.0, 0.0],
        ]));
        assert!(line.contains("collinear"), "{line}");

        let same = error_of(&hull(&[[0.5, 0.5, 0.5]; 4]));
        assert!(same.contains("coincide"), "{same}");

        let nan = error_of(&hull(&[
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, f64::NAN, 0.0],
            [0.0, 0.0, 1.0],
        ]));
        assert!(
            nan.contains("point 2") && nan.contains("not finite"),
            "{nan}"
        );
    }

    #[test]
    fn cylinder_native_frame_puts_the_axis_on_z() {
        let s = Shape::new(
            "c",
            &ShapeGeometry::Cylinder {
                radius: 0.1,
                half_length: 0.5,
            },
        )
        .unwrap();
        // parry's cylinder axis is its native y; seen from our frame it must be z.
        let pose = s.native_pose(&Transform::identity());
        let axis = pose.rotation * glamx::DVec3::Y;
        // 1e-15: a quarter-turn rotation is exact up to rounding of cos(π/2).
        assert!((axis - glamx::DVec3::Z).length() < 1e-15);
    }
}
