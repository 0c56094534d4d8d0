//! The kinematic tree of a robot, loaded from URDF.
//!
//! Links connected by fixed joints are merged into one rigid *body* (their inertias summed),
//! and every link stays reachable as a [`Frame`] of its body. Bodies are stored in
//! topological order (`parent[i] < i`): the URDF tree order, depth first from the root.
//!
//! Configuration layout (Pinocchio's): the root joint comes first, then one coordinate per
//! actuated 1-DoF joint in tree order. Free-flyer: `q = [x y z qx qy qz qw]`,
//! `v = [linear velocity, angular velocity]` both in the base frame. Planar:
//! `q = [x y cos θ sin θ]`, `v = [vx vy ω]` in the base frame. Continuous joints take one
//! coordinate, like revolute ones. Mimic joints add no coordinate: `q_j = m q_master + o`.

mod config;
mod error;
mod urdf;

pub use error::{ModelError, ModelErrorKind};

use crate::spatial::{SpatialInertia, Transform};
use nalgebra::Vector3;
use std::str::FromStr;

/// The joint that connects the root link to the world.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RootJoint {
    /// The root link is welded to the world.
    Fixed,
    /// Six degrees of freedom (a floating base).
    FreeFlyer,
    /// Translation in the world xy plane and rotation about z (a wheeled base).
    Planar,
}

impl RootJoint {
    /// The name used on the command line and in manifests.
    pub fn as_str(&self) -> &'static str {
        match self {
            RootJoint::Fixed => "fixed",
            RootJoint::FreeFlyer => "free-flyer",
            RootJoint::Planar => "planar",
        }
    }
}

impl FromStr for RootJoint {
    type Err = ModelError;
    fn from_str(s: &str) -> Result<Self, ModelError> {
        match s {
            "fixed" => Ok(RootJoint::Fixed),
            "free-flyer" | "freeflyer" | "free_flyer" => Ok(RootJoint::FreeFlyer),
            "planar" => Ok(RootJoint::Planar),
            other => Err(ModelError::new(
                "root joint",
                ModelErrorKind::UnknownRootJoint(other.to_string()),
            )),
        }
    }
}

impl std::fmt::Display for RootJoint {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// How a body moves relative to its parent body.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum JointKind {
    /// The root joint (fixed, free-flyer or planar).
    Root(RootJoint),
    /// Rotation about a unit axis of the body frame.
    Revolute { axis: Vector3<f64> },
    /// Translation along a unit axis of the body frame.
    Prismatic { axis: Vector3<f64> },
}

/// A moving joint between two bodies.
#[derive(Clone, Debug, PartialEq)]
pub struct Joint {
    /// Name of the URDF joint (`root_joint` for the root).
    pub name: String,
    /// Motion type.
    pub kind: JointKind,
    /// Index of its first configuration coordinate.
    pub q_index: usize,
    /// Index of its first velocity coordinate.
    pub v_index: usize,
    /// Number of configuration coordinates it owns (0 for fixed roots and mimic joints).
    pub nq: usize,
    /// Number of velocity coordinates it owns (0 for fixed roots and mimic joints).
    pub nv: usize,
    /// For a mimic joint: the master joint's name, multiplier and offset.
    pub mimic: Option<Mimic>,
    /// Lower position limit (rad or m), `-inf` if unbounded.
    pub lower: f64,
    /// Upper position limit (rad or m), `+inf` if unbounded.
    pub upper: f64,
    /// Velocity limit (rad/s or m/s), `+inf` if none.
    pub velocity_limit: f64,
    /// Effort limit (N·m or N), `+inf` if none.
    pub effort_limit: f64,
}

/// Coupling of a mimic joint to its master: `q = multiplier · q_master + offset`.
#[derive(Clone, Debug, PartialEq)]
pub struct Mimic {
    /// Name of the master joint.
    pub master: String,
    /// Gain on the master's coordinate.
    pub multiplier: f64,
    /// Constant offset (rad or m).
    pub offset: f64,
}

impl Joint {
    /// True for a 1-DoF joint whose position follows another joint.
    pub fn is_mimic(&self) -> bool {
        self.mimic.is_some()
    }

    /// Multiplier applied to the coordinate at `v_index` (1 unless mimic).
    #[inline]
    pub fn multiplier(&self) -> f64 {
        self.mimic.as_ref().map_or(1.0, |m| m.multiplier)
    }

    /// Offset added to the coordinate at `q_index` (0 unless mimic).
    #[inline]
    pub fn offset(&self) -> f64 {
        self.mimic.as_ref().map_or(0.0, |m| m.offset)
    }
}

/// A named frame attached to a body: every URDF link is one.
#[derive(Clone, Debug, PartialEq)]
pub struct Frame {
    /// The link name.
    pub name: String,
    /// Index of the body it belongs to.
    pub body: usize,
    /// Pose of the frame in the body frame.
    pub placement: Transform,
    /// Mass of the link itself (kg), before merging into the body.
    pub link_mass: f64,
}

/// The kinematic tree: bodies, joints, inertias and frames. Immutable once loaded.
#[derive(Clone, Debug)]
pub struct Model {
    /// Robot name from the URDF.
    pub name: String,
    /// Size of the configuration vector.
    pub nq: usize,
    /// Size of the velocity vector.
    pub nv: usize,
    /// Parent body of each body (`usize::MAX` for the root body).
    pub parents: Vec<usize>,
    /// The joint moving each body relative to its parent (body 0: the root joint).
    pub joints: Vec<Joint>,
    /// Pose of each body's joint frame in its parent body's frame (at q = 0); for the root
    /// body, the pose of the root joint frame in the world (identity unless placed).
    pub placements: Vec<Transform>,
    /// Inertia of each body (links merged through fixed joints), in the body frame.
    pub inertias: Vec<SpatialInertia>,
    /// Name of the URDF link that defines each body's frame.
    pub body_names: Vec<String>,
    /// Every link as a frame, in URDF tree order.
    pub frames: Vec<Frame>,
    /// Gravity acceleration in the world frame (m/s²).
    pub gravity: Vector3<f64>,
    /// For each body, one past the last body of its subtree: bodies are numbered depth
    /// first, so the subtree of `b` (`b` included) is `b..subtree_end[b]`.
    pub subtree_end: Vec<usize>,
    /// For each body, the number of bodies between it and the root (0 for the root).
    pub depth: Vec<usize>,
    /// True if any joint is a mimic joint.
    pub has_mimic: bool,
}

/// Standard gravity used by default (m/s²).
pub const STANDARD_GRAVITY: f64 = 9.81;

impl Model {
    /// Loads a model from URDF text; `source` names the file in error messages.
    pub fn from_urdf_str(xml: &str, root: RootJoint, source: &str) -> Result<Model, ModelError> {
        urdf::load(xml, root, source)
    }

    /// Loads a model from a URDF file.
    pub fn from_urdf_file(
        path: impl AsRef<std::path::Path>,
        root: RootJoint,
    ) -> Result<Model, ModelError> {
        let path = path.as_ref();
        let source = path.display().to_string();
        let xml = std::fs::read_to_string(path)
            .map_err(|e| ModelError::new(&source, ModelErrorKind::Io(e.to_string())))?;
        urdf::load(&xml, root, &source)
    }

    /// Number of bodies (the root body included).
    #[inline]
    pub fn nbodies(&self) -> usize {
        self.parents.len()
    }

    /// The root joint type.
    pub fn root(&self) -> RootJoint {
        match self.joints[0].kind {
            JointKind::Root(r) => r,
            _ => unreachable!("body 0 always carries the root joint"),
        }
    }

    /// Index of the frame called `name`.
    pub fn frame_index(&self, name: &str) -> Option<usize> {
        self.frames.iter().position(|f| f.name == name)
    }

    /// Index of the body whose joint is called `name`.
    pub fn joint_index(&self, name: &str) -> Option<usize> {
        self.joints.iter().position(|j| j.name == name)
    }

    /// The actuated (non-mimic, 1-DoF) joints, in tree order.
    pub fn actuated_joints(&self) -> impl Iterator<Item = &Joint> {
        self.joints
            .iter()
            .filter(|j| !j.is_mimic() && !matches!(j.kind, JointKind::Root(_)))
    }

    /// Total mass (kg).
    pub fn total_mass(&self) -> f64 {
        self.inertias.iter().map(|i| i.mass).sum()
    }

    /// Number of velocity coordinates of the root joint.
    pub fn root_nv(&self) -> usize {
        self.joints[0].nv
    }

    /// The bodies of the subtree of `body` (`body` included), in increasing order.
    #[inline]
    pub fn subtree(&self, body: usize) -> std::ops::Range<usize> {
        body..self.subtree_end[body]
    }

    /// True if `ancestor` is on the path from the root to `body` (`body` itself included).
    #[inline]
    pub fn is_ancestor(&self, ancestor: usize, body: usize) -> bool {
        ancestor <= body && body < self.subtree_end[ancestor]
    }

    /// The bodies on the path from the root to `body` (both included), root first.
    #[inline]
    pub fn supports(&self, body: usize) -> Supports<'_> {
        Supports {
            model: self,
            body,
            next: 0,
            left: self.depth[body] + 1,
        }
    }
}

/// Iterator over the bodies from the root to a body, root first ([`Model::supports`]).
///
/// Walks down from the root and skips every subtree that does not hold the body, so it
/// needs no stored path (a path per body is quadratic memory for a long chain): the cost is
/// the depth plus the earlier siblings met on the way.
#[derive(Clone, Debug)]
pub struct Supports<'m> {
    model: &'m Model,
    body: usize,
    next: usize,
    left: usize,
}

impl Iterator for Supports<'_> {
    type Item = usize;

    #[inline]
    fn next(&mut self) -> Option<usize> {
        if self.left == 0 {
            return None;
        }
        let mut a = self.next;
        // `a` is always a child of the last body yielded (or the root): step over the
        // siblings whose subtree ends before `body`.
        while self.model.subtree_end[a] <= self.body {
            a = self.model.subtree_end[a];
        }
        self.left -= 1;
        self.next = a + 1;
        Some(a)
    }

    #[inline]
    fn size_hint(&self) -> (usize, Option<usize>) {
        (self.left, Some(self.left))
    }
}

impl ExactSizeIterator for Supports<'_> {}
