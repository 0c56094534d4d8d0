//! The `[[robots]]` section: each robot from a registered module or a URDF, placed and
//! set to its initial posture.

use std::sync::Arc;

use std::collections::BTreeMap;

use nalgebra::{DVector, UnitQuaternion, Vector3};
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};
use toml::Table;

use super::{Manifest, ManifestError};
use crate::config::typed;
use crate::fsm::closest_name;
use crate::model::RootJoint;
use crate::robot::{robot_module_names, Robot};

/// One `[[robots]]` entry.
#[derive(Debug, Clone, Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RobotConfig {
    /// The robot's name (unique in the manifest).
    pub name: String,
    /// A registered robot module (give this or `urdf`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub module: Option<String>,
    /// A URDF file, relative to the manifest (give this or `module`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub urdf: Option<String>,
    /// The root joint: `fixed`, `free-flyer` or `planar` (default: the module's, else fixed).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub root: Option<String>,
    /// Initial root position `[x, y, z]` (m).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub position: Option<Vec<f64>>,
    /// Initial root orientation `[roll, pitch, yaw]` (rad).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rpy: Option<Vec<f64>>,
    /// Initial joint angles `{ joint = rad }` over the module's stance.
    #[serde(default)]
    pub posture: BTreeMap<String, f64>,
    /// `controlled` (default: its accelerations are QP variables) or `observed` (sensed
    /// only, e.g. a person: no QP variables, its state follows the measurement).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub control: Option<String>,
}

impl Manifest {
    /// Every robot, in order, with the first module's control period (if any).
    pub(super) fn build_robots(&self) -> Result<(Vec<Robot>, Option<f64>), ManifestError> {
        let mut robots = Vec::new();
        let mut module_dt = None;
        for (path, t) in self.array_of_tables("robots")? {
            let (robot, dt) = self.build_robot(&path, t)?;
            if robots.iter().any(|r: &Robot| r.name == robot.name) {
                return Err(self.error(
                    &format!("{path}.name"),
                    format!("duplicate robot name '{}'", robot.name),
                ));
            }
            module_dt = module_dt.or(dt);
            robots.push(robot);
        }
        if robots.is_empty() {
            return Err(self.error("robots", "a controller needs at least one [[robots]] entry"));
        }
        Ok((robots, module_dt))
    }

    fn build_robot(&self, path: &str, t: &Table) -> Result<(Robot, Option<f64>), ManifestError> {
        let name = self.name_of(path, t)?;
        let owner = format!("robot '{name}'");
        let c: RobotConfig =
            typed::from_table(&owner, t).map_err(|e| self.config_error(path, e))?;
        let root = match &c.root {
            None => None,
            Some(s) => Some(
                s.parse::<RootJoint>()
                    .map_err(|e| self.error(&format!("{path}.root"), e.kind.to_string()))?,
            ),
        };
        let (module, urdf) = (c.module.as_deref(), c.urdf.as_deref());
        let (mut robot, dt) = match (module, urdf) {
            (Some(m), None) => {
                let module = crate::plugin::robot_module(m).ok().ok_or_else(|| {
                    let known = robot_module_names();
                    let hint = closest_name(m, known.iter().copied())
                        .map(|n| format!(" (did you mean '{n}'?)"))
                        .unwrap_or_default();
                    self.error(
                        &format!("{path}.module"),
                        format!(
                            "unknown robot module '{m}'{hint}; registered: {}",
                            known.join(", ")
                        ),
                    )
                })?;
                let dt = module.control_period();
                let robot = Robot::from_module(&name, Arc::from(module), root)
                    .map_err(|e| self.error(&format!("{path}.module"), e.to_string()))?;
                (robot, Some(dt))
            }
            (None, Some(u)) => {
                let p = self.resolve(u);
                let model = crate::Model::from_urdf_file(&p, root.unwrap_or(RootJoint::Fixed))
                    .map_err(|e| self.error(&format!("{path}.urdf"), e.to_string()))?;
                (Robot::from_model(&name, Arc::new(model)), None)
            }
            _ => {
                return Err(self.error(path, "a robot needs exactly one of `module` or `urdf`"));
            }
        };
        let mut q = robot.q.clone();
        let vector3 = |key: &str, v: &Option<Vec<f64>>| match v.as_deref() {
            None => Ok(None),
            Some([x, y, z]) => Ok(Some(Vector3::new(*x, *y, *z))),
            Some(v) => Err(self.error(
                &format!("{path}.{key}"),
                format!("expected 3 numbers, found {} ({owner})", v.len()),
            )),
        };
        let position = vector3("position", &c.position)?;
        let rpy = vector3("rpy", &c.rpy)?;
        for (key, v) in [("position", &position), ("rpy", &rpy)] {
            if let Some(i) = v.iter().flat_map(|v| v.iter()).position(|x| !x.is_finite()) {
                let x = v.map_or(f64::NAN, |v| v[i]);
                return Err(self.error(
                    &format!("{path}.{key}[{i}]"),
                    format!("must be a finite number, found {x}"),
                ));
            }
        }
        if robot.model.root() == RootJoint::Fixed && (position.is_some() || rpy.is_some()) {
            // A welded root is placed by its joint placement in the world.
            let p = position.unwrap_or_else(Vector3::zeros);
            let r = rpy.unwrap_or_else(Vector3::zeros);
            Arc::make_mut(&mut robot.model).placements[0] =
                crate::spatial::Transform::from_xyz_rpy([p.x, p.y, p.z], [r.x, r.y, r.z]);
        }
        set_root_pose(&robot, &mut q, position, rpy)
            .map_err(|(key, m)| self.error(&format!("{path}.{key}"), m))?;
        for (joint, &value) in &c.posture {
            let b = robot.joint(joint).ok_or_else(|| {
                let names: Vec<&str> = robot
                    .model
                    .actuated_joints()
                    .map(|j| j.name.as_str())
                    .collect();
                let hint = closest_name(joint, names.iter().copied())
                    .map(|n| format!(" (did you mean '{n}'?)"))
                    .unwrap_or_default();
                self.error(
                    &format!("{path}.posture.{joint}"),
                    format!("robot '{name}' has no joint '{joint}'{hint}"),
                )
            })?;
            let j = &robot.model.joints[b];
            if !value.is_finite() {
                return Err(self.error(
                    &format!("{path}.posture.{joint}"),
                    format!("must be a finite angle (rad), found {value}"),
                ));
            }
            if !robot.is_actuated(b) {
                return Err(self.error(
                    &format!("{path}.posture.{joint}"),
                    "not an actuated joint (mimic or root)",
                ));
            }
            if value < j.lower || value > j.upper {
                return Err(self.error(
                    &format!("{path}.posture.{joint}"),
                    format!(
                        "{value} rad is outside the joint limits [{}, {}]",
                        j.lower, j.upper
                    ),
                ));
            }
            q[j.q_index] = value;
        }
        robot.set_configuration(&q);
        if let Some(control) = &c.control {
            robot.control = control
                .parse()
                .map_err(|m: String| self.error(&format!("{path}.control"), m))?;
        }
        Ok((robot, dt))
    }
}

/// Writes an initial root pose into `q` for the robot's root type; an error names the key
/// at fault (`position[2]`, `rpy[0]`).
fn set_root_pose(
    robot: &Robot,
    q: &mut DVector<f64>,
    position: Option<Vector3<f64>>,
    rpy: Option<Vector3<f64>>,
) -> Result<(), (String, String)> {
    if position.is_none() && rpy.is_none() {
        return Ok(());
    }
    let p = position.unwrap_or_else(Vector3::zeros);
    let r = rpy.unwrap_or_else(Vector3::zeros);
    match robot.model.root() {
        RootJoint::FreeFlyer => {
            let quat = UnitQuaternion::from_euler_angles(r.x, r.y, r.z);
            q.rows_mut(0, 3).copy_from(&p);
            q[3] = quat.i;
            q[4] = quat.j;
            q[5] = quat.k;
            q[6] = quat.w;
        }
        RootJoint::Planar => {
            let msg = "a planar root only takes x, y and yaw (z, roll, pitch must be 0)";
            if p.z != 0.0 {
                return Err(("position[2]".into(), msg.into()));
            }
            if let Some(i) = [r.x, r.y].iter().position(|&a| a != 0.0) {
                return Err((format!("rpy[{i}]"), msg.into()));
            }
            q[0] = p.x;
            q[1] = p.y;
            q[2] = r.z.cos();
            q[3] = r.z.sin();
        }
        RootJoint::Fixed => {}
    }
    Ok(())
}
