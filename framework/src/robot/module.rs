//! The `RobotModule` trait and the records a module provides.

use crate::model::{Model, ModelError, RootJoint};
use crate::spatial::Transform;
use nalgebra::{Matrix3, Point2, Point3, Rotation3, Vector3};
use serde::{Deserialize, Serialize};

/// A planar contact patch attached to a body; its normal is the surface frame's +z axis.
#[derive(Clone, Debug, PartialEq)]
pub struct Surface {
    /// Name used by contacts and tasks (e.g. `LeftHand`).
    pub name: String,
    /// URDF link the surface is attached to.
    pub link: String,
    /// Pose of the surface frame in the link frame.
    pub placement: Transform,
    /// Polygon vertices in the surface frame's xy plane, counter-clockwise.
    pub polygon: Vec<Point2<f64>>,
}

impl Surface {
    /// A surface `name` on `link`, with its frame at `placement` and the given polygon.
    pub fn new(name: &str, link: &str, placement: Transform, polygon: Vec<Point2<f64>>) -> Self {
        Surface {
            name: name.to_string(),
            link: link.to_string(),
            placement,
            polygon,
        }
    }

    /// An axis-aligned rectangle ±hx × ±hy, counter-clockwise, for use as a polygon.
    pub fn rectangle(hx: f64, hy: f64) -> Vec<Point2<f64>> {
        vec![
            Point2::new(-hx, -hy),
            Point2::new(hx, -hy),
            Point2::new(hx, hy),
            Point2::new(-hx, hy),
        ]
    }
}

/// Geometry of a convex collision shape, in its own frame.
#[derive(Clone, Debug, PartialEq)]
pub enum ShapeGeometry {
    /// A sphere centred at the shape frame's origin.
    Sphere { radius: f64 },
    /// A capsule along the shape frame's z axis, centred at the origin.
    Capsule { radius: f64, half_length: f64 },
    /// A box with the given half extents along x, y, z.
    Box { half_extents: [f64; 3] },
    /// A cylinder along z, centred at the origin.
    Cylinder { radius: f64, half_length: f64 },
    /// The convex hull of these points.
    ConvexHull { points: Vec<Point3<f64>> },
}

/// A convex shape attached to a link, used for collision avoidance and simulated contact.
#[derive(Clone, Debug, PartialEq)]
pub struct CollisionShape {
    /// Name of the shape, unique within the module (usually the link name).
    pub name: String,
    /// URDF link carrying the shape.
    pub link: String,
    /// Pose of the shape frame in the link frame.
    pub placement: Transform,
    /// The geometry.
    pub geometry: ShapeGeometry,
}

impl CollisionShape {
    /// A capsule named after `link` whose segment runs from point `a` to point `b` of the link frame.
    pub fn capsule(link: &str, a: [f64; 3], b: [f64; 3], radius: f64) -> Self {
        let (a, b) = (Vector3::from(a), Vector3::from(b));
        let d = b - a;
        let rotation = Rotation3::rotation_between(&Vector3::z(), &d).unwrap_or_else(|| {
            Rotation3::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI)
        });
        CollisionShape {
            name: link.to_string(),
            link: link.to_string(),
            placement: Transform::new(*rotation.matrix(), (a + b) / 2.0),
            geometry: ShapeGeometry::Capsule {
                radius,
                half_length: d.norm() / 2.0,
            },
        }
    }

    /// An axis-aligned box named after `link`, centred at `centre` with the given half extents.
    pub fn cuboid(link: &str, centre: [f64; 3], half_extents: [f64; 3]) -> Self {
        CollisionShape {
            name: link.to_string(),
            link: link.to_string(),
            placement: Transform::new(Matrix3::identity(), Vector3::from(centre)),
            geometry: ShapeGeometry::Box { half_extents },
        }
    }

    /// A sphere named after `link`, centred at `centre` of the link frame.
    pub fn sphere(link: &str, centre: [f64; 3], radius: f64) -> Self {
        CollisionShape {
            name: link.to_string(),
            link: link.to_string(),
            placement: Transform::new(Matrix3::identity(), Vector3::from(centre)),
            geometry: ShapeGeometry::Sphere { radius },
        }
    }
}

/// A pair of shapes kept apart by the self-collision constraint.
#[derive(Clone, Debug, PartialEq)]
pub struct SelfCollisionPair {
    /// First shape name.
    pub first: String,
    /// Second shape name.
    pub second: String,
    /// Distance below which the constraint becomes active (m).
    pub interaction_distance: f64,
    /// Distance the pair never gets closer than (m).
    pub security_distance: f64,
}

/// The kind of a device carried by a robot.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum DeviceKind {
    /// Loud speaker: says text.
    Speaker,
    /// Screen (Pepper's tablet): shows an image.
    Display,
    /// Capacitive touch sensor or bumper.
    TouchSensor,
    /// Hand that opens and closes; `joint` is the actuated joint driving it.
    Gripper { joint: String },
    /// Coloured LED group.
    Led,
    /// Camera; its optical frame is the device's link.
    Camera,
}

/// A device declared by a robot module and attached to a link.
#[derive(Clone, Debug, PartialEq)]
pub struct DeviceDecl {
    /// Device name, unique within the module (e.g. `Tablet`, `LeftHandTouch`).
    pub name: String,
    /// Link the device is mounted on.
    pub link: String,
    /// What kind of device it is.
    pub kind: DeviceKind,
}

impl DeviceDecl {
    /// A device `name` of the given kind mounted on `link`.
    pub fn new(name: &str, link: &str, kind: DeviceKind) -> Self {
        DeviceDecl {
            name: name.to_string(),
            link: link.to_string(),
            kind,
        }
    }
}

/// Rated figures of one motor type, from which a simulator derives a full motor model.
///
/// The physics is generic (a geared DC motor behind a position servo); the numbers are a
/// robot's, so robot modules provide them through [`RobotModule::motor_types`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MotorRatings {
    /// Joint effort limit (N·m), e.g. the URDF `effort`.
    pub effort: f64,
    /// Joint velocity limit (rad/s), e.g. the URDF `velocity`.
    pub velocity: f64,
    /// Supply voltage (V).
    pub supply_voltage: f64,
    /// Motor constant K_t = K_e (SI units make them equal), at the motor shaft.
    pub motor_constant: f64,
    /// Rotor inertia J_m (kg·m²).
    pub rotor_inertia: f64,
    /// Armature inductance L (H).
    pub inductance: f64,
    /// Full backlash gap width α (rad).
    pub backlash: f64,
    /// Gear deflection (rad) beyond the gap when the joint transmits `effort`.
    pub deflection_at_effort: f64,
    /// Servo position error (rad) at which its output reaches the supply voltage.
    pub saturating_error: f64,
}

/// Speed and acceleration limits of a velocity-driven planar base (base frame).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BaseLimits {
    /// Largest linear speed (m/s), on the norm of (vx, vy).
    pub max_speed: f64,
    /// Largest yaw rate (rad/s).
    pub max_angular_speed: f64,
    /// Largest linear acceleration (m/s²), on the norm.
    pub max_acceleration: f64,
    /// Largest yaw acceleration (rad/s²).
    pub max_angular_acceleration: f64,
}

impl BaseLimits {
    /// Limits of a planar base whose robot module gives none.
    ///
    /// 0.25 m/s is the "reduced speed" of ISO 10218-1 for a robot working beside people;
    /// 1 rad/s turns a 0.25 m base radius at that same rim speed. The accelerations
    /// (0.5 m/s², 2 rad/s²) reach those speeds in 0.5 s, gentle enough that a wheeled
    /// base of humanoid height does not tip (0.5 m/s² tilts the net force by 3°).
    pub const GENERIC: BaseLimits = BaseLimits {
        max_speed: 0.25,
        max_angular_speed: 1.0,
        max_acceleration: 0.5,
        max_angular_acceleration: 2.0,
    };

    /// The next base velocity from `current` towards `command` over `h` seconds.
    pub fn track(&self, current: [f64; 3], command: [f64; 3], h: f64) -> [f64; 3] {
        // Saturate the command, then move towards it at the acceleration limit.
        let mut lin = [command[0], command[1]];
        let n = lin[0].hypot(lin[1]);
        if n > self.max_speed {
            lin = [lin[0] * self.max_speed / n, lin[1] * self.max_speed / n];
        }
        let w = command[2].clamp(-self.max_angular_speed, self.max_angular_speed);
        let dl = [lin[0] - current[0], lin[1] - current[1]];
        let dn = dl[0].hypot(dl[1]);
        let step = self.max_acceleration * h;
        let lin = if dn > step {
            [
                current[0] + dl[0] * step / dn,
                current[1] + dl[1] * step / dn,
            ]
        } else {
            lin
        };
        let dw = (w - current[2]).clamp(
            -self.max_angular_acceleration * h,
            self.max_angular_acceleration * h,
        );
        [lin[0], lin[1], current[2] + dw]
    }
}

/// Everything a controller needs to know about one robot, provided by a robot plugin.
pub trait RobotModule: Send + Sync {
    /// Name the module is registered and referred to by (e.g. `pepper`).
    fn name(&self) -> &str;
    /// The URDF text of the robot.
    fn urdf(&self) -> &str;
    /// Root joint used when a manifest does not choose one.
    fn default_root(&self) -> RootJoint;
    /// Control period of the real robot's low-level interface (s).
    fn control_period(&self) -> f64;
    /// Actuated joints in the order the robot's interface sends and receives them.
    fn reference_joint_order(&self) -> Vec<String>;
    /// Default stance posture: joint name and angle (rad); unlisted joints are zero.
    fn stance(&self) -> Vec<(String, f64)>;
    /// Contact surfaces.
    fn surfaces(&self) -> Vec<Surface>;
    /// Convex collision shapes, per link.
    fn collision_shapes(&self) -> Vec<CollisionShape>;
    /// Pairs of shapes the self-collision constraint keeps apart.
    fn self_collision_pairs(&self) -> Vec<SelfCollisionPair>;
    /// Devices the robot carries.
    fn devices(&self) -> Vec<DeviceDecl>;

    /// The robot's motor types, named, with their rated figures (empty: none known).
    fn motor_types(&self) -> Vec<(String, MotorRatings)> {
        Vec::new()
    }
    /// The motor type (a name from [`motor_types`](Self::motor_types)) driving a joint
    /// (URDF name); `None` for mimic or unknown joints.
    fn joint_motor_type(&self, _joint: &str) -> Option<String> {
        None
    }
    /// Speed and acceleration limits of the robot's planar base; `None` if it has none or
    /// the module does not know them.
    fn base_limits(&self) -> Option<BaseLimits> {
        None
    }

    /// The kinematic and inertial model with the given root joint.
    fn model(&self, root: RootJoint) -> Result<Model, ModelError> {
        Model::from_urdf_str(
            self.urdf(),
            root,
            &format!("robot module '{}'", self.name()),
        )
    }
}
