//! External forces: scripted touches and compliant penalty contacts between shapes.
//!
//! A penalty contact pushes two overlapping shapes apart with `f_n = max(0, k δ − d δ̇)`
//! along the contact normal (`δ` the penetration depth) and resists sliding with a
//! regularised Coulomb friction `|f_t| = min(μ f_n, d |v_t|)`. It is explicit in time, so
//! it needs `h √(k / m) ≪ 2` for the lightest body that touches (with the defaults,
//! 3000 N/m and a 50 g finger segment, `h √(k/m)` = 0.25 at 1 ms). Pairs are every shape of
//! one robot against every shape of another robot and every static obstacle (no
//! self-contact: the self-collision constraint keeps a robot's own links apart), culled by
//! bounding spheres before the exact distance query.

use super::body::PlantBody;
use super::linalg::{add_point_force, point_velocity};
use nalgebra::{Point3, Vector3};
use tact_framework::collision::{distance, Shape};
use tact_framework::dynamics;
use tact_framework::spatial::Transform;

/// A scripted external force on a robot body.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Touch {
    /// Robot index.
    pub robot: usize,
    /// Body the frame belongs to.
    pub body: usize,
    /// Frame index.
    pub frame: usize,
    /// Application point in the frame (m).
    pub point: Vector3<f64>,
    /// Force at full strength, world axes (N).
    pub force: Vector3<f64>,
    /// Start time (s).
    pub start: f64,
    /// Duration (s), ramps included.
    pub duration: f64,
    /// Rise and fall time (s) of the linear ramps.
    pub ramp: f64,
}

impl Touch {
    /// The force scale (0 to 1) at time `t`: a trapezoid.
    pub fn envelope(&self, t: f64) -> f64 {
        let s = t - self.start;
        if s < 0.0 || s >= self.duration {
            return 0.0;
        }
        let ramp = self.ramp.min(0.5 * self.duration);
        if ramp <= 0.0 {
            return 1.0;
        }
        (s / ramp).min((self.duration - s) / ramp).min(1.0)
    }
}

/// Who owns a contact shape.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Owner {
    /// Robot `robot`, body `body`, frame `frame`.
    Robot {
        robot: usize,
        body: usize,
        frame: usize,
    },
    /// A static obstacle (index into the simulation's obstacle names).
    Obstacle(usize),
}

impl Owner {
    /// The side of a contact as agents see it (the body, not the shape's frame).
    pub fn side(self) -> tact_framework::agent::ContactSide {
        use tact_framework::agent::ContactSide;
        match self {
            Owner::Robot { robot, body, .. } => ContactSide::Robot { robot, body },
            Owner::Obstacle(i) => ContactSide::Obstacle(i),
        }
    }
}

/// A shape taking part in penalty contacts.
#[derive(Clone, Debug)]
pub(crate) struct ContactShape {
    /// Owner.
    pub owner: Owner,
    /// Pose in its frame (robots) or in the world (obstacles).
    pub placement: Transform,
    /// The geometry.
    pub shape: Shape,
    /// Radius of a sphere about the shape frame's origin that encloses it (m).
    pub radius: f64,
}

/// Radius of a sphere about the shape frame's origin enclosing `shape`.
pub(crate) fn bounding_radius(shape: &Shape) -> f64 {
    shape.bounding_radius()
}

/// Contact law parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct ContactLaw {
    /// Normal stiffness (N/m).
    pub stiffness: f64,
    /// Normal damping and tangential viscous slope (N·s/m).
    pub damping: f64,
    /// Coulomb friction coefficient.
    pub friction: f64,
}

/// A force applied this step, for touch sensors and reports.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct AppliedForce {
    /// Robot index.
    pub robot: usize,
    /// Body index.
    pub body: usize,
    /// Force magnitude (N).
    pub magnitude: f64,
    /// Application point, world frame (m).
    pub point: Vector3<f64>,
}

/// One penalty contact of this step: the two owners and the force between them.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct ContactRecord {
    /// First shape's owner.
    pub a: Owner,
    /// Second shape's owner.
    pub b: Owner,
    /// Magnitude of the force (normal and friction) one applies on the other (N).
    pub force: f64,
}

/// Datastore name of the largest total contact force robots applied on the human during
/// the last control period (`f64`, N).
pub const HUMAN_CONTACT_FORCE: &str = "sim.human_contact_force";
/// Datastore name of the penalty contacts of the last control period (`Vec<SimContact>`).
pub const SIM_CONTACTS: &str = "sim.contacts";

/// One side of a penalty contact.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum ContactParty {
    /// A body (link) of a robot (the human included).
    Robot {
        /// Robot instance name.
        robot: String,
        /// Body (link) name.
        body: String,
    },
    /// A static obstacle, by its `[[simulation.obstacles]]` name.
    Obstacle(String),
}

impl ContactParty {
    /// The robot's name, if the party is a robot body.
    pub fn robot(&self) -> Option<&str> {
        match self {
            ContactParty::Robot { robot, .. } => Some(robot),
            ContactParty::Obstacle(_) => None,
        }
    }

    /// The robot's or the obstacle's name (`starts_with("chair")` finds every part of a
    /// chair built from several boxes).
    pub fn name(&self) -> &str {
        match self {
            ContactParty::Robot { robot, .. } => robot,
            ContactParty::Obstacle(o) => o,
        }
    }

    /// Whether this party is robot `robot` (any body) or obstacle `robot`.
    pub fn is(&self, name: &str) -> bool {
        match self {
            ContactParty::Robot { robot, .. } => robot == name,
            ContactParty::Obstacle(o) => o == name,
        }
    }
}

impl std::fmt::Display for ContactParty {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ContactParty::Robot { robot, body } => write!(f, "{robot}/{body}"),
            ContactParty::Obstacle(o) => write!(f, "obstacle {o}"),
        }
    }
}

/// A penalty contact between two parties during one control period.
#[derive(Clone, Debug, PartialEq)]
pub struct SimContact {
    /// One party.
    pub first: ContactParty,
    /// The other party.
    pub second: ContactParty,
    /// Largest force magnitude between them over the period's physics steps (N; the sum
    /// over their touching shape pairs within a step).
    pub force: f64,
}

impl SimContact {
    /// Whether the contact is between `a` and `b` (robot or obstacle names, either order).
    pub fn between(&self, a: &str, b: &str) -> bool {
        (self.first.is(a) && self.second.is(b)) || (self.first.is(b) && self.second.is(a))
    }
}

/// The penalty-contact world: shapes and candidate pairs.
#[derive(Clone, Debug, Default)]
pub(crate) struct ContactWorld {
    /// All shapes (robots' and obstacles').
    pub shapes: Vec<ContactShape>,
    /// Index pairs into `shapes` that may touch.
    pub pairs: Vec<(usize, usize)>,
    /// World poses of the shapes at the current step.
    poses: Vec<Transform>,
    /// World-axis boxes `(min, max)` of the shapes at the current step.
    boxes: Vec<(Point3<f64>, Point3<f64>)>,
}

/// Whether two world-axis boxes `(min, max)` are apart along some axis (touching boxes are
/// not: their shapes may touch, which the exact query decides).
fn boxes_apart(a: &(Point3<f64>, Point3<f64>), b: &(Point3<f64>, Point3<f64>)) -> bool {
    (0..3).any(|k| a.1[k] < b.0[k] || b.1[k] < a.0[k])
}

impl ContactWorld {
    /// A world from its shapes; pairs every two shapes of different owners (not two
    /// obstacles, not two shapes of one robot).
    pub fn new(shapes: Vec<ContactShape>) -> Self {
        let mut pairs = Vec::new();
        for i in 0..shapes.len() {
            for j in i + 1..shapes.len() {
                let ok = match (shapes[i].owner, shapes[j].owner) {
                    (Owner::Obstacle(_), Owner::Obstacle(_)) => false,
                    (Owner::Robot { robot: a, .. }, Owner::Robot { robot: b, .. }) => a != b,
                    _ => true,
                };
                if ok {
                    pairs.push((i, j));
                }
            }
        }
        let poses = vec![Transform::identity(); shapes.len()];
        let boxes = vec![(Point3::origin(), Point3::origin()); shapes.len()];
        Self {
            shapes,
            pairs,
            poses,
            boxes,
        }
    }

    /// Adds the contact forces of the current plant states into the bodies' `tau_ext`;
    /// pushes every nonzero force on a robot body into `applied` and every contact into
    /// `records`.
    pub fn apply(
        &mut self,
        bodies: &mut [PlantBody],
        law: &ContactLaw,
        applied: &mut Vec<AppliedForce>,
        records: &mut Vec<ContactRecord>,
    ) {
        for (s, pose) in self.shapes.iter().zip(self.poses.iter_mut()) {
            *pose = match s.owner {
                Owner::Robot { robot, frame, .. } => {
                    let b = &bodies[robot];
                    dynamics::frame_placement(&b.model, &b.data, frame).compose(&s.placement)
                }
                Owner::Obstacle(_) => s.placement,
            };
        }
        for ((s, pose), b) in self.shapes.iter().zip(&self.poses).zip(&mut self.boxes) {
            *b = s.shape.aabb(pose);
        }
        for &(i, j) in &self.pairs {
            let (a, b) = (&self.shapes[i], &self.shapes[j]);
            let (pa, pb) = (&self.poses[i], &self.poses[j]);
            // Broad phase: bounding spheres or world boxes apart mean the shapes are apart,
            // which the exact query below would answer with a distance > 0 (no force).
            if (pa.translation - pb.translation).norm() > a.radius + b.radius
                || boxes_apart(&self.boxes[i], &self.boxes[j])
            {
                continue;
            }
            let prox = distance(&a.shape, pa, &b.shape, pb);
            if prox.distance >= 0.0 {
                continue;
            }
            let (xa, xb) = (prox.point_a.coords, prox.point_b.coords);
            let vel = |owner: Owner, p: &Vector3<f64>| match owner {
                Owner::Robot { robot, body, .. } => point_velocity(&bodies[robot].data, body, p),
                Owner::Obstacle(_) => Vector3::zeros(),
            };
            let rel = vel(b.owner, &xb) - vel(a.owner, &xa);
            let n = prox.normal;
            let vn = rel.dot(&n);
            let fn_ = (law.stiffness * -prox.distance - law.damping * vn).max(0.0);
            if fn_ == 0.0 {
                continue;
            }
            let vt = rel - vn * n;
            let vt_norm = vt.norm();
            let ft = if vt_norm > 1e-12 {
                -vt * ((law.friction * fn_).min(law.damping * vt_norm) / vt_norm)
            } else {
                Vector3::zeros()
            };
            // Force on b; a receives the opposite.
            let f = n * fn_ + ft;
            records.push(ContactRecord {
                a: a.owner,
                b: b.owner,
                force: f.norm(),
            });
            for (owner, point, force) in [(b.owner, xb, f), (a.owner, xa, -f)] {
                if let Owner::Robot { robot, body, .. } = owner {
                    let pb = &mut bodies[robot];
                    add_point_force(&pb.model, &pb.data, body, &point, &force, &mut pb.tau_ext);
                    applied.push(AppliedForce {
                        robot,
                        body,
                        magnitude: force.norm(),
                        point,
                    });
                }
            }
        }
    }
}

/// Adds the scripted touches active at time `t` into the bodies' `tau_ext`.
pub(crate) fn apply_touches(
    touches: &[Touch],
    t: f64,
    bodies: &mut [PlantBody],
    applied: &mut Vec<AppliedForce>,
) {
    for touch in touches {
        let s = touch.envelope(t);
        if s == 0.0 {
            continue;
        }
        let b = &mut bodies[touch.robot];
        let pose = dynamics::frame_placement(&b.model, &b.data, touch.frame);
        let p = pose.transform_point(&touch.point);
        let f = touch.force * s;
        add_point_force(&b.model, &b.data, touch.body, &p, &f, &mut b.tau_ext);
        applied.push(AppliedForce {
            robot: touch.robot,
            body: touch.body,
            magnitude: f.norm(),
            point: p,
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use tact_framework::robot::ShapeGeometry;

    #[test]
    fn envelope_is_a_trapezoid() {
        let t = Touch {
            robot: 0,
            body: 0,
            frame: 0,
            point: Vector3::zeros(),
            force: Vector3::x(),
            start: 1.0,
            duration: 2.0,
            ramp: 0.5,
        };
        assert_eq!(t.envelope(0.9), 0.0);
        assert!((t.envelope(1.25) - 0.5).abs() < 1e-12);
        assert_eq!(t.envelope(2.0), 1.0);
        assert!((t.envelope(2.75) - 0.5).abs() < 1e-12);
        assert_eq!(t.envelope(3.0), 0.0);
    }

    #[test]
    fn bounding_radii_enclose_the_shapes() {
        let cases = [
            (ShapeGeometry::Sphere { radius: 0.1 }, 0.1),
            (
                ShapeGeometry::Capsule {
                    radius: 0.1,
                    half_length: 0.2,
                },
                0.3,
            ),
            (
                ShapeGeometry::Box {
                    half_extents: [0.1, 0.2, 0.2],
                },
                0.3,
            ),
            (
                ShapeGeometry::Cylinder {
                    radius: 0.3,
                    half_length: 0.4,
                },
                0.5,
            ),
        ];
        for (g, r) in cases {
            let s = Shape::new("s", &g).unwrap();
            let b = bounding_radius(&s);
            // parry's spheres are exact for these primitives up to rounding, or a bit loose.
            assert!(b >= r - 1e-12 && b < 1.5 * r, "{g:?}: {b}");
        }
    }
}
