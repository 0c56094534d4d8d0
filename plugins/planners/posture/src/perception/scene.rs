//! The scene a depth camera looks at: labelled convex bodies and the floor, in the world.
//!
//! The person is the human model's collision shapes (the module's records) at the poses the
//! framework's forward kinematics gives in the person's posture. The model has no shape
//! between the top of the trunk box and the head sphere; a neck capsule is added there so
//! that the 16th part exists in the image as it does on a person.

use super::likelihood::KeypointKind;
use super::PerceptionError;
use crate::parts::Part;
use glamx::{DMat3, DPose3, DQuat, DVec3};
use nalgebra::{Matrix3, Point3, Vector3};
use parry3d_f64::query::Ray;
use parry3d_f64::shape::{HalfSpace, SharedShape};
use tact_framework::robot::{Robot, ShapeGeometry};
use tact_framework::spatial::Transform;

/// What a body in the scene is (only the renderer and tests read it).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Label {
    /// A body part of the person.
    Part(Part),
    /// A chair, bed or other furniture.
    Furniture,
    /// The floor.
    Floor,
}

impl Label {
    /// The label as stored in a label image: the part index, 16 furniture, 17 floor.
    pub fn code(self) -> u8 {
        match self {
            Label::Part(p) => p.index() as u8,
            Label::Furniture => Part::COUNT as u8,
            Label::Floor => Part::COUNT as u8 + 1,
        }
    }
}

/// The label image's code of a pixel that sees nothing.
pub const NOTHING: u8 = u8::MAX;

/// A labelled convex body placed in the world.
#[derive(Clone)]
pub struct SceneBody {
    /// Name (the collision shape's, or the obstacle's).
    pub name: String,
    /// What it is.
    pub label: Label,
    shape: SharedShape,
    pose: DPose3,
    /// World centre and radius of a sphere holding the body (`None`: unbounded).
    bound: Option<(Vector3<f64>, f64)>,
}

impl std::fmt::Debug for SceneBody {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SceneBody")
            .field("name", &self.name)
            .field("label", &self.label)
            .finish_non_exhaustive()
    }
}

/// A ray's nearest hit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hit {
    /// Distance along the (unit) ray (m).
    pub distance: f64,
    /// Outward unit normal at the hit (world).
    pub normal: Vector3<f64>,
    /// Index of the body hit.
    pub body: usize,
}

/// The human link → body part assignment, and the neck the model lacks.
#[derive(Debug, Clone, PartialEq)]
pub struct PartMap {
    /// Collision shapes on these links belong to that part.
    pub links: Vec<(String, Part)>,
    /// A neck capsule: (link, point in it) to (link, point in it), radius (m).
    pub neck: Option<NeckCapsule>,
    /// Keypoints a 2D detector reports: kind, link, point in the link frame (m).
    pub keypoints: Vec<(KeypointKind, String, [f64; 3])>,
}

/// A capsule between points on two links.
#[derive(Debug, Clone, PartialEq)]
pub struct NeckCapsule {
    /// Link of the lower end.
    pub from_link: String,
    /// Lower end in that link's frame (m).
    pub from: [f64; 3],
    /// Link of the upper end.
    pub to_link: String,
    /// Upper end in that link's frame (m).
    pub to: [f64; 3],
    /// Radius (m).
    pub radius: f64,
}

impl PartMap {
    /// The bundled human model (plugins/robots/human): its 15 shaped links, and a neck of
    /// radius 5.5 cm (a 35 cm neck girth) from the top of the trunk box (TorsoLink z 0.40,
    /// x −0.03, the box's centre line) to 5 cm above the neck joint (HeadLink origin), where
    /// the head sphere (centre 0.1 m above it, radius 0.1 m) takes over.
    pub fn human() -> PartMap {
        let mut links = vec![
            ("HeadLink".to_string(), Part::Head),
            ("TorsoLink".to_string(), Part::Torso),
            ("HipsLink".to_string(), Part::Pelvis),
        ];
        for (s, parts) in [
            (
                "L",
                [
                    Part::LUpperArm,
                    Part::LForearm,
                    Part::LHand,
                    Part::LThigh,
                    Part::LLowerLeg,
                    Part::LFoot,
                ],
            ),
            (
                "R",
                [
                    Part::RUpperArm,
                    Part::RForearm,
                    Part::RHand,
                    Part::RThigh,
                    Part::RLowerLeg,
                    Part::RFoot,
                ],
            ),
        ] {
            for (link, part) in [
                "ArmLink",
                "ForearmLink",
                "HandLink",
                "LegLink",
                "ShinLink",
                "AnkleLink",
            ]
            .into_iter()
            .zip(parts)
            {
                links.push((format!("{s}{link}"), part));
            }
        }
        PartMap {
            links,
            neck: Some(NeckCapsule {
                from_link: "TorsoLink".into(),
                from: [-0.03, 0.0, 0.40],
                to_link: "HeadLink".into(),
                to: [0.0, 0.0, 0.05],
                radius: 0.055,
            }),
            // The head sphere's centre; the mid-shoulder point MIDS of the crate README; the
            // shoulder and hip joint centres (the arm and leg links' origins).
            keypoints: vec![
                (
                    KeypointKind::FaceCentre,
                    "HeadLink".into(),
                    [0.01, 0.0, 0.1],
                ),
                (KeypointKind::Neck, "TorsoLink".into(), [-0.05, 0.0, 0.35]),
                (KeypointKind::RShoulder, "RArmLink".into(), [0.0; 3]),
                (KeypointKind::LShoulder, "LArmLink".into(), [0.0; 3]),
                (KeypointKind::RHip, "RLegLink".into(), [0.0; 3]),
                (KeypointKind::LHip, "LLegLink".into(), [0.0; 3]),
            ],
        }
    }

    /// The part of a link, if any.
    pub fn part_of(&self, link: &str) -> Option<Part> {
        self.links.iter().find(|(l, _)| l == link).map(|(_, p)| *p)
    }
}

/// Labelled bodies in the world.
#[derive(Debug, Clone, Default)]
pub struct Scene {
    /// The bodies, in the order they were added.
    pub bodies: Vec<SceneBody>,
    /// The person's keypoints in the world (what a 2D detector would find, before noise).
    pub keypoints: Vec<(KeypointKind, Vector3<f64>)>,
}

impl Scene {
    /// An empty scene.
    pub fn new() -> Scene {
        Scene::default()
    }

    /// Adds the person: every collision shape of `robot`'s module at its current pose (the
    /// robot's kinematics must be up to date), labelled by `parts`, and the neck capsule.
    pub fn add_human(&mut self, robot: &Robot, parts: &PartMap) -> Result<(), PerceptionError> {
        if !robot.kinematics_fresh() {
            return Err(PerceptionError(format!(
                "robot `{}`: kinematics are stale; call update_kinematics() before adding it to \
                 the scene",
                robot.name
            )));
        }
        let module = robot.module.as_ref().ok_or_else(|| {
            PerceptionError(format!(
                "robot `{}` has no module, so no collision shapes to render",
                robot.name
            ))
        })?;
        let link_pose = |link: &str, what: &str| {
            robot
                .frame(link)
                .map(|f| robot.frame_pose(f))
                .ok_or_else(|| {
                    PerceptionError(format!(
                        "robot `{}` has no link `{link}` ({what})",
                        robot.name
                    ))
                })
        };
        for c in module.collision_shapes() {
            let part = parts.part_of(&c.link).ok_or_else(|| {
                PerceptionError(format!(
                    "robot `{}`: collision shape `{}` on link `{}` belongs to no body part \
                     (the part map names {})",
                    robot.name,
                    c.name,
                    c.link,
                    parts
                        .links
                        .iter()
                        .map(|(l, _)| l.as_str())
                        .collect::<Vec<_>>()
                        .join(", ")
                ))
            })?;
            let pose =
                link_pose(&c.link, &format!("collision shape `{}`", c.name))?.compose(&c.placement);
            self.add_shape(&c.name, Label::Part(part), &c.geometry, &pose)?;
        }
        if let Some(neck) = &parts.neck {
            let a = link_pose(&neck.from_link, "neck")?.transform_point(&neck.from.into());
            let b = link_pose(&neck.to_link, "neck")?.transform_point(&neck.to.into());
            let shape = SharedShape::capsule(to_glam(&a), to_glam(&b), neck.radius);
            self.bodies.push(SceneBody {
                name: "neck".into(),
                label: Label::Part(Part::Neck),
                shape,
                pose: DPose3::IDENTITY,
                bound: Some(((a + b) / 2.0, (b - a).norm() / 2.0 + neck.radius)),
            });
        }
        for (kind, link, p) in &parts.keypoints {
            let world = link_pose(link, "keypoint")?.transform_point(&Vector3::from(*p));
            self.keypoints.push((*kind, world));
        }
        Ok(())
    }

    /// Adds a box of half extents `half` (m) at `pose` (box frame → world).
    pub fn add_box(&mut self, name: &str, label: Label, half: [f64; 3], pose: &Transform) {
        let geometry = ShapeGeometry::Box { half_extents: half };
        // A box is always valid for positive extents; a zero extent is a flat plate.
        self.add_shape(name, label, &geometry, pose)
            .expect("a box builds");
    }

    /// Adds the floor: the plane z = `height`, seen from above.
    pub fn add_floor(&mut self, height: f64) {
        self.bodies.push(SceneBody {
            name: "floor".into(),
            label: Label::Floor,
            shape: SharedShape::new(HalfSpace::new(DVec3::Z)),
            pose: DPose3::from_translation(DVec3::new(0.0, 0.0, height)),
            bound: None,
        });
    }

    /// Adds a convex shape of the framework's kinds at `pose` (shape frame → world).
    pub fn add_shape(
        &mut self,
        name: &str,
        label: Label,
        geometry: &ShapeGeometry,
        pose: &Transform,
    ) -> Result<(), PerceptionError> {
        let bad = |why: &str| PerceptionError(format!("shape `{name}`: {why}"));
        let mut pose = *pose;
        let (shape, local_radius) = match geometry {
            ShapeGeometry::Sphere { radius } => (SharedShape::ball(*radius), *radius),
            ShapeGeometry::Capsule {
                radius,
                half_length,
            } => (
                SharedShape::capsule_z(*half_length, *radius),
                half_length + radius,
            ),
            ShapeGeometry::Box { half_extents: h } => (
                SharedShape::cuboid(h[0], h[1], h[2]),
                Vector3::from(*h).norm(),
            ),
            ShapeGeometry::Cylinder {
                radius,
                half_length,
            } => {
                // parry's cylinder runs along y, ours along z: turn y onto z.
                let turn = Transform::new(
                    *nalgebra::Rotation3::from_axis_angle(
                        &Vector3::x_axis(),
                        std::f64::consts::FRAC_PI_2,
                    )
                    .matrix(),
                    Vector3::zeros(),
                );
                pose = pose.compose(&turn);
                (
                    SharedShape::cylinder(*half_length, *radius),
                    half_length.hypot(*radius),
                )
            }
            ShapeGeometry::ConvexHull { points } => {
                let pts: Vec<DVec3> = points.iter().map(|p| to_glam(&p.coords)).collect();
                let r = points
                    .iter()
                    .map(|p: &Point3<f64>| p.coords.norm())
                    .fold(0.0, f64::max);
                (
                    SharedShape::convex_hull(&pts)
                        .ok_or_else(|| bad("its points span no volume"))?,
                    r,
                )
            }
        };
        self.bodies.push(SceneBody {
            name: name.to_string(),
            label,
            shape,
            pose: to_pose(&pose),
            bound: Some((pose.translation, local_radius)),
        });
        Ok(())
    }

    /// The nearest hit of the ray from `origin` along unit `dir` within `max_distance`.
    pub fn cast(
        &self,
        origin: &Vector3<f64>,
        dir: &Vector3<f64>,
        max_distance: f64,
    ) -> Option<Hit> {
        let ray = Ray::new(to_glam(origin), to_glam(dir));
        let mut best: Option<Hit> = None;
        for (i, b) in self.bodies.iter().enumerate() {
            let limit = best.map_or(max_distance, |h| h.distance);
            if let Some((c, r)) = b.bound {
                // Skip bodies whose bounding sphere the ray misses or that lie beyond the best.
                let oc = c - origin;
                let along = oc.dot(dir);
                if along + r < 0.0 || along - r > limit || (oc - dir * along).norm_squared() > r * r
                {
                    continue;
                }
            }
            if let Some(hit) = b.shape.cast_ray_and_get_normal(&b.pose, &ray, limit, true) {
                if hit.time_of_impact > 0.0 && best.is_none_or(|h| hit.time_of_impact < h.distance)
                {
                    best = Some(Hit {
                        distance: hit.time_of_impact,
                        normal: from_glam(hit.normal),
                        body: i,
                    });
                }
            }
        }
        best
    }
}

fn to_glam(v: &Vector3<f64>) -> DVec3 {
    DVec3::new(v.x, v.y, v.z)
}

fn from_glam(v: DVec3) -> Vector3<f64> {
    Vector3::new(v.x, v.y, v.z)
}

fn to_pose(t: &Transform) -> DPose3 {
    let m: &Matrix3<f64> = &t.rotation;
    let mat = DMat3::from_cols(
        to_glam(&m.column(0).into_owned()),
        to_glam(&m.column(1).into_owned()),
        to_glam(&m.column(2).into_owned()),
    );
    DPose3::from_parts(to_glam(&t.translation), DQuat::from_mat3(&mat).normalize())
}
