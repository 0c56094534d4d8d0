//! Contacts between a robot surface and the environment or another robot's surface.
//!
//! A contact is declared once (a [`Contact`]: two sides, how they may move relative to each
//! other, friction) and resolved every step into a [`ContactState`]: the contact frame, the
//! contact points and their Jacobians on both sides, and the friction-cone generators.
//!
//! Enforcing a contact is the job of the `contact` constraint
//! ([`crate::constraints::ContactConstraint`], mc_rtc's contact constraint set), which holds
//! the relative motion of the two surfaces; the `dynamics` constraint makes the contact
//! forces enter the equations of motion of both robots.
//!
//! # Conventions
//!
//! - The **contact frame** is the first surface's frame (its pose in the world is
//!   [`ContactState::frame`]); the contact points are the corners of the first surface's
//!   polygon. The second side is a surface of another (or the same) robot, or the world; only
//!   its *body* matters: the constraint holds the first surface fixed relative to that body.
//! - The **normal** is the first surface's +z axis and must point *into* the first body (the
//!   direction in which the second side pushes the first). This is mc_rtc's convention for
//!   robot surfaces (a sole's z points up into the foot); surfaces of the environment or of
//!   the human that a robot touches point *out of* their body, so the two frames coincide.
//! - **Forces**: at each contact point, `generators` unit vectors of a linearised friction
//!   cone around the normal (each at the angle `atan μ` from it, spread evenly about it) with
//!   weights λ ≥ 0, the QP's force variables. `Σ λ_k g_k` is the force the **second** side
//!   exerts on the **first** at that point; the second side receives the opposite force.

use crate::qp::layout::VariableLayout;
use crate::robot::Robot;
use crate::spatial::Transform;
use nalgebra::{DMatrix, DVector, Point2, Vector3};
use thiserror::Error;

/// How the two surfaces may move relative to each other.
#[derive(Clone, Debug, PartialEq)]
pub enum ContactKind {
    /// No relative motion at all.
    Fixed,
    /// Sliding on the contact plane: the mask says which of the 6 relative directions of
    /// the contact frame `[vx vy vz wx wy wz]` are constrained (Pepper's base: z, wx, wy).
    Sliding {
        /// Constrained directions, contact frame.
        mask: [bool; 6],
    },
}

impl ContactKind {
    /// A planar sliding contact: the normal translation and the two tilts are held, the
    /// in-plane translations and the rotation about the normal are free (Pepper's base).
    pub fn planar() -> ContactKind {
        ContactKind::Sliding {
            mask: [false, false, true, true, true, false],
        }
    }

    /// Which of the contact frame's `[vx vy vz wx wy wz]` relative directions are held.
    pub fn constrained(&self) -> [bool; 6] {
        match self {
            ContactKind::Fixed => [true; 6],
            ContactKind::Sliding { mask } => *mask,
        }
    }
}

/// One side of a contact: a robot surface, or the fixed world.
#[derive(Clone, Debug, PartialEq)]
pub enum ContactSide {
    /// A surface of a robot of the controller.
    Surface {
        /// Robot instance name.
        robot: String,
        /// Surface name in the robot module.
        surface: String,
    },
    /// The static environment (ground, a chair): does not move.
    World,
}

impl ContactSide {
    /// A robot surface.
    pub fn surface(robot: &str, surface: &str) -> ContactSide {
        ContactSide::Surface {
            robot: robot.into(),
            surface: surface.into(),
        }
    }
}

/// A contact declared by a manifest or a state.
#[derive(Clone, Debug, PartialEq)]
pub struct Contact {
    /// The moving side whose polygon corners are the contact points.
    pub first: ContactSide,
    /// The other side.
    pub second: ContactSide,
    /// Allowed relative motion.
    pub kind: ContactKind,
    /// Friction coefficient μ.
    pub friction: f64,
    /// Generators per contact point of the linearised friction cone (0: no force
    /// variables, a purely kinematic contact; otherwise at least 3).
    pub generators: usize,
}

/// mc_rtc's default friction coefficient.
pub const DEFAULT_FRICTION: f64 = 0.7;

impl Contact {
    /// A fixed, kinematic-only contact between two sides.
    pub fn new(first: ContactSide, second: ContactSide) -> Contact {
        Contact {
            first,
            second,
            kind: ContactKind::Fixed,
            friction: DEFAULT_FRICTION,
            generators: 0,
        }
    }

    /// A fixed contact of a robot surface on the world, kinematic only.
    pub fn fixed_on_world(robot: &str, surface: &str) -> Contact {
        Contact::new(ContactSide::surface(robot, surface), ContactSide::World)
    }

    /// A fixed contact between surfaces of two robots (or of one robot), kinematic only.
    pub fn between(robot: &str, surface: &str, other_robot: &str, other_surface: &str) -> Contact {
        Contact::new(
            ContactSide::surface(robot, surface),
            ContactSide::surface(other_robot, other_surface),
        )
    }

    /// The same contact with another kind of relative motion.
    pub fn with_kind(mut self, kind: ContactKind) -> Contact {
        self.kind = kind;
        self
    }

    /// The same contact with friction coefficient `mu`.
    pub fn with_friction(mut self, mu: f64) -> Contact {
        self.friction = mu;
        self
    }

    /// The same contact with `n` friction-cone generators per point (force variables).
    pub fn with_generators(mut self, n: usize) -> Contact {
        self.generators = n;
        self
    }

    /// A readable name: `pepper::RightHand/human::LeftForearm`.
    pub fn label(&self) -> String {
        let side = |s: &ContactSide| match s {
            ContactSide::Surface { robot, surface } => format!("{robot}::{surface}"),
            ContactSide::World => "world".to_string(),
        };
        format!("{}/{}", side(&self.first), side(&self.second))
    }
}

/// Where one side of a contact is attached: a frame of a robot and an offset in it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactAttachment {
    /// Robot index in the controller.
    pub robot: usize,
    /// Frame (link) index in the robot's model.
    pub frame: usize,
    /// Pose of the contact frame in that frame this step (first side: the surface
    /// placement; second side: where the first surface's frame currently is).
    pub offset: Transform,
}

/// A contact's geometry this step, computed by the controller for the constraints.
#[derive(Clone, Debug)]
pub struct ContactState {
    /// Index of the contact in the controller.
    pub index: usize,
    /// The contact's label ([`Contact::label`]).
    pub label: String,
    /// Allowed relative motion.
    pub kind: ContactKind,
    /// Friction coefficient μ.
    pub friction: f64,
    /// Contact points (first surface's polygon corners), world frame.
    pub points: Vec<Vector3<f64>>,
    /// Unit generator directions per point (world frame), `generators` per point.
    pub generators: Vec<Vector3<f64>>,
    /// The first surface's +z axis (world frame): the direction in which the second side
    /// pushes the first.
    pub normal: Vector3<f64>,
    /// Pose of the first surface frame (the contact frame) in the world.
    pub frame: Transform,
    /// Columns of this contact's λ in the QP variables.
    pub force_columns: std::ops::Range<usize>,
    /// The first side: the surface's frame.
    pub first: ContactAttachment,
    /// The second side's body, carrying the contact frame's current pose (`None`: world).
    pub second: Option<ContactAttachment>,
    /// Robot index and 3 × nv linear Jacobian of each point on the first side.
    pub first_jacobians: Option<(usize, Vec<DMatrix<f64>>)>,
    /// Robot index and 3 × nv linear Jacobian of the coincident points on the second side.
    pub second_jacobians: Option<(usize, Vec<DMatrix<f64>>)>,
    /// Generator weights λ at the last solution (empty before the first solve).
    pub lambda: Vec<f64>,
    /// Force of the second side on the first at each point, world frame, at the last
    /// solution (empty before the first solve or without force variables).
    pub forces: Vec<Vector3<f64>>,
}

impl ContactState {
    /// Number of generators per point.
    pub fn generators_per_point(&self) -> usize {
        if self.points.is_empty() {
            0
        } else {
            self.generators.len() / self.points.len()
        }
    }

    /// Total force of the second side on the first at the last solution (world frame).
    pub fn total_force(&self) -> Vector3<f64> {
        self.forces.iter().sum()
    }

    /// Wrench `[f; τ]` of the second side on the first about the contact frame origin
    /// (world axes) at the last solution.
    pub fn wrench(&self) -> nalgebra::Vector6<f64> {
        let o = self.frame.translation;
        let mut w = nalgebra::Vector6::zeros();
        for (p, f) in self.points.iter().zip(&self.forces) {
            let t = (p - o).cross(f);
            for k in 0..3 {
                w[k] += f[k];
                w[k + 3] += t[k];
            }
        }
        w
    }
}

/// A contact names something the controller does not have.
#[derive(Debug, Clone, PartialEq, Error)]
#[error("contact {contact}: {message}")]
pub struct ContactError {
    /// The contact's label.
    pub contact: String,
    /// What is wrong.
    pub message: String,
}

/// A side resolved against the robots: robot, frame, surface placement, polygon.
struct ResolvedSide {
    robot: usize,
    frame: usize,
    placement: Transform,
    polygon: Vec<Point2<f64>>,
}

/// Resolves a side (`None` for the world).
fn resolve(
    contact: &Contact,
    side: &ContactSide,
    robots: &[Robot],
) -> Result<Option<ResolvedSide>, ContactError> {
    let err = |message: String| ContactError {
        contact: contact.label(),
        message,
    };
    match side {
        ContactSide::World => Ok(None),
        ContactSide::Surface { robot, surface } => {
            let r = robots
                .iter()
                // An observed robot has no variables for a contact (robot::explain_observed).
                .position(|x| &x.name == robot && !x.is_observed())
                .ok_or_else(|| err(format!("no robot named '{robot}'")))?;
            let s = robots[r].surface(surface).ok_or_else(|| {
                let known: Vec<_> = robots[r]
                    .surfaces
                    .iter()
                    .map(|s| s.surface.name.as_str())
                    .collect();
                err(format!(
                    "robot '{robot}' has no surface '{surface}' (it has: {})",
                    known.join(", ")
                ))
            })?;
            Ok(Some(ResolvedSide {
                robot: r,
                frame: s.frame,
                placement: s.surface.placement,
                polygon: s.surface.polygon.clone(),
            }))
        }
    }
}

/// The first side, which must be a robot surface with a polygon.
fn resolve_first(contact: &Contact, robots: &[Robot]) -> Result<ResolvedSide, ContactError> {
    let err = |message: &str| ContactError {
        contact: contact.label(),
        message: message.into(),
    };
    let first = resolve(contact, &contact.first, robots)?
        .ok_or_else(|| err("the first side of a contact must be a robot surface"))?;
    if first.polygon.is_empty() {
        return Err(err("the first surface has no polygon (no contact point)"));
    }
    Ok(first)
}

/// Checks the friction parameters of a contact.
fn check_friction(contact: &Contact) -> Result<(), ContactError> {
    let err = |message: String| ContactError {
        contact: contact.label(),
        message,
    };
    if !contact.friction.is_finite() || contact.friction < 0.0 {
        return Err(err(format!(
            "friction must be finite and ≥ 0, found {}",
            contact.friction
        )));
    }
    // Fewer than 3 generators do not span a cone around the normal.
    if contact.generators > 0 && contact.generators < 3 {
        return Err(err(format!(
            "a friction cone needs 0 (no forces) or at least 3 generators, found {}",
            contact.generators
        )));
    }
    Ok(())
}

/// Number of force variables of a contact (points × generators).
pub fn force_count(contact: &Contact, robots: &[Robot]) -> Result<usize, ContactError> {
    check_friction(contact)?;
    let first = resolve_first(contact, robots)?;
    if contact.generators == 0 {
        return Ok(0);
    }
    Ok(first.polygon.len() * contact.generators)
}

/// The unit generators of a linearised friction cone about the +z axis of `frame`: each
/// at the angle `atan μ` from the normal, spread evenly about it (mc_rtc's construction).
pub fn cone_generators(frame: &Transform, friction: f64, count: usize) -> Vec<Vector3<f64>> {
    let normal = frame.rotation.column(2).into_owned();
    let t1 = frame.rotation.column(0).into_owned();
    let t2 = frame.rotation.column(1).into_owned();
    (0..count)
        .map(|k| {
            let phi = 2.0 * std::f64::consts::PI * k as f64 / count as f64;
            (normal + (t1 * phi.cos() + t2 * phi.sin()) * friction).normalize()
        })
        .collect()
}

/// Computes every contact's geometry for this step (robots' kinematics must be fresh).
pub fn update_states(
    contacts: &[Contact],
    robots: &[Robot],
    layout: &VariableLayout,
    out: &mut Vec<ContactState>,
) -> Result<(), ContactError> {
    out.clear();
    for (index, contact) in contacts.iter().enumerate() {
        check_friction(contact)?;
        let first = resolve_first(contact, robots)?;
        let second = resolve(contact, &contact.second, robots)?;
        let frame = robots[first.robot]
            .frame_pose(first.frame)
            .compose(&first.placement);
        let normal = frame.rotation.column(2).into_owned();
        let points: Vec<Vector3<f64>> = first
            .polygon
            .iter()
            .map(|p| frame.transform_point(&Vector3::new(p.x, p.y, 0.0)))
            .collect();
        let cone = cone_generators(&frame, contact.friction, contact.generators);
        let generators: Vec<Vector3<f64>> = points.iter().flat_map(|_| cone.clone()).collect();
        let jacobians = |r: usize, f: usize| {
            let robot = &robots[r];
            let pose = robot.frame_pose(f);
            let mut j6 = DMatrix::zeros(6, robot.model.nv);
            points
                .iter()
                .map(|p| {
                    let offset = Transform::from_translation(pose.inverse_transform_point(p));
                    robot.point_jacobian(f, &offset, &mut j6);
                    j6.rows(0, 3).into_owned()
                })
                .collect::<Vec<_>>()
        };
        let second_attachment = second.as_ref().map(|s| ContactAttachment {
            robot: s.robot,
            frame: s.frame,
            // The material frame of the second body that coincides with the contact frame
            // now: the constraint holds the contact frame's motion relative to it.
            offset: robots[s.robot]
                .frame_pose(s.frame)
                .inverse()
                .compose(&frame),
        });
        out.push(ContactState {
            index,
            label: contact.label(),
            kind: contact.kind.clone(),
            friction: contact.friction,
            normal,
            frame,
            force_columns: layout.contact(index),
            first: ContactAttachment {
                robot: first.robot,
                frame: first.frame,
                offset: first.placement,
            },
            second: second_attachment,
            first_jacobians: Some((first.robot, jacobians(first.robot, first.frame))),
            second_jacobians: second
                .as_ref()
                .map(|s| (s.robot, jacobians(s.robot, s.frame))),
            points,
            generators,
            lambda: Vec::new(),
            forces: Vec::new(),
        });
    }
    Ok(())
}

/// Stores the solution's generator weights and point forces in the contact states.
pub fn record_solution(states: &mut [ContactState], x: &DVector<f64>) {
    for s in states {
        s.lambda.clear();
        s.forces.clear();
        let per_point = s.generators_per_point();
        if per_point == 0 || s.force_columns.is_empty() {
            continue;
        }
        s.lambda.extend(s.force_columns.clone().map(|c| x[c]));
        for p in 0..s.points.len() {
            let f = (0..per_point)
                .map(|k| s.generators[p * per_point + k] * s.lambda[p * per_point + k])
                .sum();
            s.forces.push(f);
        }
    }
}

/// The generalised force `Σ Jᵀ f` that the recorded contact forces exert on robot `robot`
/// (nv): `+J_firstᵀ f` where it is the first side, `−J_secondᵀ f` where it is the second.
pub fn generalized_contact_forces(
    states: &[ContactState],
    robot: usize,
    nv: usize,
) -> DVector<f64> {
    let mut out = DVector::zeros(nv);
    for s in states {
        if s.forces.is_empty() {
            continue;
        }
        for (side, sign) in [(&s.first_jacobians, 1.0), (&s.second_jacobians, -1.0)] {
            if let Some((r, jacs)) = side {
                if *r != robot {
                    continue;
                }
                for (j, f) in jacs.iter().zip(&s.forces) {
                    out += j.tr_mul(f) * sign;
                }
            }
        }
    }
    out
}
