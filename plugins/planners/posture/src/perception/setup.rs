//! Placing a person and furniture: the pieces a scene is made of.

use super::scene::{Label, PartMap, Scene};
use super::PerceptionError;
use std::sync::Arc;
use tact_framework::model::RootJoint;
use tact_framework::robot::{Robot, RobotModule};
use tact_framework::spatial::Transform;

/// The human model with its pelvis welded at `position`/`rpy` (world, m and rad) and the
/// given joint angles over its stance; kinematics updated.
pub fn place_person(
    module: Arc<dyn RobotModule>,
    position: [f64; 3],
    rpy: [f64; 3],
    posture: &[(String, f64)],
) -> Result<Robot, PerceptionError> {
    let name = module.name().to_string();
    let mut robot = Robot::from_module(&name, module, Some(RootJoint::Fixed))
        .map_err(|e| PerceptionError(e.to_string()))?;
    Arc::make_mut(&mut robot.model).placements[0] = Transform::from_xyz_rpy(position, rpy);
    let mut q = robot.q.clone();
    for (joint, value) in posture {
        let b = robot.joint(joint).ok_or_else(|| {
            PerceptionError(format!("robot `{name}` has no joint `{joint}` (posture)"))
        })?;
        let j = &robot.model.joints[b];
        if !(j.lower..=j.upper).contains(value) {
            return Err(PerceptionError(format!(
                "posture: joint `{joint}` = {value} rad is outside its limits [{}, {}]",
                j.lower, j.upper
            )));
        }
        q[j.q_index] = *value;
    }
    robot.set_configuration(&q);
    robot.update_kinematics();
    Ok(robot)
}

/// The seated posture of examples/phri_init.toml: hips and knees bent 90° (thighs
/// horizontal, shins vertical), arms hanging as in the stance.
pub fn seated_posture() -> Vec<(String, f64)> {
    [
        ("LLeg_1", -1.57),
        ("RLeg_1", -1.57),
        ("LShin_0", 1.57),
        ("RShin_0", 1.57),
    ]
    .into_iter()
    .map(|(j, v)| (j.to_string(), v))
    .collect()
}

/// A box obstacle: name, half extents (m), pose (box → world).
#[derive(Debug, Clone, PartialEq)]
pub struct BoxObstacle {
    /// Name.
    pub name: String,
    /// Half extents along the box's x, y, z (m).
    pub half_extents: [f64; 3],
    /// Box frame → world.
    pub pose: Transform,
}

/// The chair of examples/phri_init.toml (seat, four legs, low backrest) for a person whose
/// pelvis is at (`x`, `y`) facing −x, as in that manifest (pelvis at x = 1.2).
pub fn phri_chair(x: f64, y: f64) -> Vec<BoxObstacle> {
    let b = |name: &str, h: [f64; 3], p: [f64; 3]| BoxObstacle {
        name: name.to_string(),
        half_extents: h,
        pose: Transform::from_xyz_rpy([x - 1.2 + p[0], y + p[1], p[2]], [0.0; 3]),
    };
    vec![
        b("chair_seat", [0.21, 0.20, 0.015], [1.19, 0.0, 0.405]),
        b("chair_leg_fl", [0.02, 0.02, 0.195], [1.0, 0.18, 0.195]),
        b("chair_leg_fr", [0.02, 0.02, 0.195], [1.0, -0.18, 0.195]),
        b("chair_leg_bl", [0.02, 0.02, 0.195], [1.38, 0.18, 0.195]),
        b("chair_leg_br", [0.02, 0.02, 0.195], [1.38, -0.18, 0.195]),
        b("chair_back", [0.02, 0.20, 0.16], [1.40, 0.0, 0.59]),
    ]
}

/// A scene of the person, the furniture and the floor at z = 0.
pub fn scene_of(person: &Robot, furniture: &[BoxObstacle]) -> Result<Scene, PerceptionError> {
    let mut scene = Scene::new();
    scene.add_human(person, &PartMap::human())?;
    for o in furniture {
        scene.add_box(&o.name, Label::Furniture, o.half_extents, &o.pose);
    }
    scene.add_floor(0.0);
    Ok(scene)
}
