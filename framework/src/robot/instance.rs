//! A robot inside a controller: its model, control state, measured state and geometry.

use super::{RobotModule, SelfCollisionPair, Surface};
use crate::collision::Shape;
use crate::dynamics::{self, Data};
use crate::model::{JointKind, Model, ModelError, RootJoint};
use crate::spatial::Transform;
use nalgebra::{DMatrix, DVector, Matrix3xX, Vector3};
use std::collections::HashMap;
use std::sync::Arc;
use thiserror::Error;

/// A problem building a robot instance.
#[derive(Debug, Error)]
pub enum RobotError {
    /// The model did not load.
    #[error(transparent)]
    Model(#[from] ModelError),
    /// A module item names a link the model lacks.
    #[error("robot '{robot}': {what} '{item}' is attached to unknown link '{link}'")]
    UnknownLink {
        /// Robot instance name.
        robot: String,
        /// Kind of item (surface, collision shape, device).
        what: &'static str,
        /// The item's name.
        item: String,
        /// The missing link.
        link: String,
    },
    /// A collision shape is invalid.
    #[error("robot '{robot}': {0}", robot = .1)]
    Shape(crate::collision::ShapeError, String),
    /// A joint name is unknown.
    #[error("robot '{robot}' has no joint '{joint}'")]
    UnknownJoint {
        /// Robot instance name.
        robot: String,
        /// The joint.
        joint: String,
    },
}

/// A convex shape attached to a frame of a robot.
#[derive(Clone, Debug)]
pub struct RobotShape {
    /// Shape name (unique within the robot).
    pub name: String,
    /// Frame (link) index in the model.
    pub frame: usize,
    /// Pose of the shape in the frame.
    pub placement: Transform,
    /// The geometry.
    pub shape: Shape,
}

/// A surface resolved against the model.
#[derive(Clone, Debug)]
pub struct RobotSurface {
    /// The module's description.
    pub surface: Surface,
    /// Frame (link) index it is attached to.
    pub frame: usize,
}

/// How the controller treats a robot: it commands it, or it only watches it.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum RobotControl {
    /// The QP chooses its accelerations and the controller integrates its state.
    #[default]
    Controlled,
    /// Sensed only (a person, from body tracking or the simulated person's plant): no QP
    /// variables; its control state is set from the measured state at the start of every
    /// step and never integrated. Collision constraints see its motion as known; tasks,
    /// contacts and other constraints on it are refused.
    Observed,
}

impl RobotControl {
    /// The manifest's name of this kind (`controlled`, `observed`).
    pub fn as_str(self) -> &'static str {
        match self {
            RobotControl::Controlled => "controlled",
            RobotControl::Observed => "observed",
        }
    }
}

impl std::str::FromStr for RobotControl {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "controlled" => Ok(RobotControl::Controlled),
            "observed" => Ok(RobotControl::Observed),
            other => Err(format!(
                "unknown control '{other}'; expected controlled or observed"
            )),
        }
    }
}

/// One robot of a controller: model, control state (desired), measured state, geometry.
pub struct Robot {
    /// Instance name in the controller (e.g. `pepper`, `human`).
    pub name: String,
    /// The module it was built from, if any.
    pub module: Option<Arc<dyn RobotModule>>,
    /// Kinematic and inertial model.
    pub model: Arc<Model>,
    /// Algorithm buffers; after [`Robot::update_kinematics`] they hold this step's kinematics.
    pub data: Data,
    /// Control configuration (what the QP integrates).
    pub q: DVector<f64>,
    /// Control velocity.
    pub v: DVector<f64>,
    /// Last accelerations chosen by the QP.
    pub a: DVector<f64>,
    /// Desired joint torques from inverse dynamics of the last step (nv).
    pub tau: DVector<f64>,
    /// Configuration read from the sensors.
    pub q_measured: DVector<f64>,
    /// Velocity read from the sensors.
    pub v_measured: DVector<f64>,
    /// Surfaces, by name.
    pub surfaces: Vec<RobotSurface>,
    /// Collision shapes.
    pub shapes: Vec<RobotShape>,
    /// Self-collision pairs declared by the module.
    pub self_collisions: Vec<SelfCollisionPair>,
    /// Body index of each joint of the module's reference order.
    pub reference_joints: Vec<usize>,
    /// Stance posture as a full configuration.
    pub stance: DVector<f64>,
    /// Commanded by the QP, or only observed.
    pub control: RobotControl,
    frames_by_name: HashMap<String, usize>,
    joints_by_name: HashMap<String, usize>,
    /// True if `update_kinematics` ran since the last state change.
    kinematics_fresh: bool,
}

impl Robot {
    /// A robot from a module, with the module's default root unless `root` is given.
    pub fn from_module(
        name: &str,
        module: Arc<dyn RobotModule>,
        root: Option<RootJoint>,
    ) -> Result<Robot, RobotError> {
        let model = Arc::new(module.model(root.unwrap_or_else(|| module.default_root()))?);
        let mut robot = Robot::from_model(name, model);
        for s in module.surfaces() {
            let frame = robot
                .frame(&s.link)
                .ok_or_else(|| RobotError::UnknownLink {
                    robot: name.into(),
                    what: "surface",
                    item: s.name.clone(),
                    link: s.link.clone(),
                })?;
            robot.surfaces.push(RobotSurface { surface: s, frame });
        }
        for c in module.collision_shapes() {
            let frame = robot
                .frame(&c.link)
                .ok_or_else(|| RobotError::UnknownLink {
                    robot: name.into(),
                    what: "collision shape",
                    item: c.name.clone(),
                    link: c.link.clone(),
                })?;
            let shape =
                Shape::new(&c.name, &c.geometry).map_err(|e| RobotError::Shape(e, name.into()))?;
            robot.shapes.push(RobotShape {
                name: c.name,
                frame,
                placement: c.placement,
                shape,
            });
        }
        robot.self_collisions = module.self_collision_pairs();
        robot.reference_joints = module
            .reference_joint_order()
            .iter()
            .map(|j| {
                robot.joint(j).ok_or_else(|| RobotError::UnknownJoint {
                    robot: name.into(),
                    joint: j.clone(),
                })
            })
            .collect::<Result<_, _>>()?;
        let mut stance = robot.model.neutral();
        for (joint, value) in module.stance() {
            let b = robot
                .joint(&joint)
                .ok_or_else(|| RobotError::UnknownJoint {
                    robot: name.into(),
                    joint: joint.clone(),
                })?;
            let j = &robot.model.joints[b];
            if !j.is_mimic() {
                stance[j.q_index] = value;
            }
        }
        robot.stance = stance.clone();
        robot.set_configuration(&stance);
        robot.module = Some(module);
        Ok(robot)
    }

    /// A bare robot from a model (no surfaces, shapes or devices), at the neutral posture.
    pub fn from_model(name: &str, model: Arc<Model>) -> Robot {
        let data = Data::new(&model);
        let q = model.neutral();
        let nv = model.nv;
        let frames_by_name = model
            .frames
            .iter()
            .enumerate()
            .map(|(i, f)| (f.name.clone(), i))
            .collect();
        let joints_by_name = model
            .joints
            .iter()
            .enumerate()
            .map(|(i, j)| (j.name.clone(), i))
            .collect();
        let reference_joints = (1..model.nbodies())
            .filter(|&b| !model.joints[b].is_mimic())
            .collect();
        Robot {
            name: name.to_string(),
            module: None,
            data,
            q_measured: q.clone(),
            v_measured: DVector::zeros(nv),
            stance: q.clone(),
            q,
            v: DVector::zeros(nv),
            a: DVector::zeros(nv),
            tau: DVector::zeros(nv),
            surfaces: Vec::new(),
            shapes: Vec::new(),
            self_collisions: Vec::new(),
            reference_joints,
            control: RobotControl::Controlled,
            frames_by_name,
            joints_by_name,
            kinematics_fresh: false,
            model,
        }
    }

    /// Index of frame (link) `name`.
    pub fn frame(&self, name: &str) -> Option<usize> {
        self.frames_by_name.get(name).copied()
    }

    /// Body index of joint `name`.
    pub fn joint(&self, name: &str) -> Option<usize> {
        self.joints_by_name.get(name).copied()
    }

    /// Surface called `name`.
    pub fn surface(&self, name: &str) -> Option<&RobotSurface> {
        self.surfaces.iter().find(|s| s.surface.name == name)
    }

    /// Sets the control configuration (velocity zeroed); measured state follows.
    pub fn set_configuration(&mut self, q: &DVector<f64>) {
        self.q.copy_from(q);
        self.v.fill(0.0);
        self.a.fill(0.0);
        self.q_measured.copy_from(q);
        self.v_measured.fill(0.0);
        self.kinematics_fresh = false;
    }

    /// Marks the cached kinematics stale (after changing `q` or `v` directly).
    pub fn invalidate(&mut self) {
        self.kinematics_fresh = false;
    }

    /// True if the robot is only observed (see [`RobotControl::Observed`]).
    pub fn is_observed(&self) -> bool {
        self.control == RobotControl::Observed
    }

    /// Number of QP acceleration variables of the robot: `nv`, or 0 when observed.
    pub fn qp_nv(&self) -> usize {
        match self.control {
            RobotControl::Controlled => self.model.nv,
            RobotControl::Observed => 0,
        }
    }

    /// Computes this step's kinematics of the control state: placements, twists, bias
    /// accelerations (`data.a` with q̈ = 0), joint Jacobian columns and centre of mass.
    /// An observed robot's control state is first set to its measured state (what the
    /// interface read this cycle): that is the only way it moves.
    pub fn update_kinematics(&mut self) {
        if self.is_observed() {
            self.q.copy_from(&self.q_measured);
            self.v.copy_from(&self.v_measured);
            self.a.fill(0.0);
            self.tau.fill(0.0);
        }
        dynamics::forward_kinematics_bias(&self.model, &mut self.data, &self.q, &self.v);
        dynamics::compute_joint_jacobians(&self.model, &mut self.data);
        dynamics::com_jacobian(&self.model, &mut self.data);
        self.kinematics_fresh = true;
    }

    /// True if the kinematics in `data` match the control state.
    pub fn kinematics_fresh(&self) -> bool {
        self.kinematics_fresh
    }

    /// World pose of frame `frame` (needs fresh kinematics).
    pub fn frame_pose(&self, frame: usize) -> Transform {
        dynamics::frame_placement(&self.model, &self.data, frame)
    }

    /// 6 × nv world-aligned Jacobian of a point rigidly attached to `frame` at `offset`
    /// (frame coordinates); linear rows first.
    pub fn point_jacobian(&self, frame: usize, offset: &Transform, jac: &mut DMatrix<f64>) {
        dynamics::frame_jacobian(&self.model, &self.data, frame, jac);
        let pose = self.frame_pose(frame);
        // Shift the linear rows from the frame origin to the point: v_p = v_o + ω × r.
        let r = pose.rotation * offset.translation;
        for c in 0..jac.ncols() {
            let w = Vector3::new(jac[(3, c)], jac[(4, c)], jac[(5, c)]);
            let dv = w.cross(&r);
            for k in 0..3 {
                jac[(k, c)] += dv[k];
            }
        }
    }

    /// `J̇ q̇` of a point rigidly attached to `frame` at `offset` (world axes, linear first).
    pub fn point_bias_acceleration(
        &self,
        frame: usize,
        offset: &Transform,
    ) -> nalgebra::Vector6<f64> {
        let f = &self.model.frames[frame];
        let body = f.body;
        let in_body = f.placement.compose(offset);
        let vb = &self.data.v[body];
        let ab = &self.data.a[body];
        let p = &in_body.translation;
        let v_point = vb.linear + vb.angular.cross(p);
        let a_point = ab.linear + ab.angular.cross(p) + vb.angular.cross(&v_point);
        let r = &self.data.o_mi[body].rotation;
        let lin = r * a_point;
        let ang = r * ab.angular;
        nalgebra::Vector6::new(lin.x, lin.y, lin.z, ang.x, ang.y, ang.z)
    }

    /// World-aligned twist `[v; ω]` of a point attached to `frame` at `offset`.
    pub fn point_velocity(&self, frame: usize, offset: &Transform) -> nalgebra::Vector6<f64> {
        let f = &self.model.frames[frame];
        let body = f.body;
        let p = f.placement.compose(offset).translation;
        let vb = &self.data.v[body];
        let r = &self.data.o_mi[body].rotation;
        let lin = r * (vb.linear + vb.angular.cross(&p));
        let ang = r * vb.angular;
        nalgebra::Vector6::new(lin.x, lin.y, lin.z, ang.x, ang.y, ang.z)
    }

    /// Centre of mass (needs fresh kinematics).
    pub fn com(&self) -> Vector3<f64> {
        self.data.com
    }

    /// CoM Jacobian (3 × nv, needs fresh kinematics).
    pub fn com_jacobian(&self) -> &Matrix3xX<f64> {
        &self.data.com_jacobian
    }

    /// Velocity coordinates of the actuated joints (not the root), in tree order.
    pub fn joint_columns(&self) -> Vec<usize> {
        self.model.actuated_joints().map(|j| j.v_index).collect()
    }

    /// True if joint `body` is a 1-DoF joint with a velocity column of its own.
    pub fn is_actuated(&self, body: usize) -> bool {
        let j = &self.model.joints[body];
        !j.is_mimic() && !matches!(j.kind, JointKind::Root(_))
    }
}
