//! Left and right: side-free joint names and the signs of the mirror image (see
//! [`crate::model_set`]).

use tact_framework::model::{JointKind, Model};

use crate::model_set::Mirror;

/// `LElbowRoll` → `ElbowRoll` (a leading `L`/`R` followed by an upper-case letter).
pub fn side_free(joint: &str) -> &str {
    let mut chars = joint.chars();
    match (chars.next(), chars.next()) {
        (Some('L' | 'R'), Some(c)) if c.is_ascii_uppercase() => &joint[1..],
        _ => joint,
    }
}
/// The sign of every actuated 1-DoF joint's coordinate under the reflection about the
/// sagittal (x–z) plane, −1 entries only (see [`crate::model_set`]).
pub fn mirror_signs(model: &Model) -> Mirror {
    // Joint axes in the world at the zero configuration: the placements' rotations
    // composed along the chain.
    let n = model.nbodies();
    let mut rot = vec![nalgebra::Matrix3::<f64>::identity(); n];
    for b in 0..n {
        let p = model.parents[b];
        let parent = if p == usize::MAX {
            nalgebra::Matrix3::identity()
        } else {
            rot[p]
        };
        rot[b] = parent * model.placements[b].rotation;
    }
    let axis = |b: usize| match model.joints[b].kind {
        JointKind::Revolute { axis } | JointKind::Prismatic { axis } => Some(rot[b] * axis),
        JointKind::Root(_) => None,
    };
    // The image of a rotation axis (a pseudo-vector) under y ↦ −y.
    let reflect = |a: nalgebra::Vector3<f64>| nalgebra::Vector3::new(-a.x, a.y, -a.z);
    let axis_sign = |b: usize, twin: usize| match (axis(b), axis(twin)) {
        (Some(a), Some(t)) if a.dot(&reflect(t)) < -0.5 => -1.0,
        _ => 1.0,
    };
    let close = |a: f64, b: f64| (a - b).abs() < 1e-6;
    let mut flipped = Vec::new();
    for (b, j) in model.joints.iter().enumerate() {
        if j.nv != 1 || j.is_mimic() {
            continue;
        }
        let name = j.name.as_str();
        let side_free_name = side_free(name);
        let sign = if name.starts_with('R') && side_free_name != name {
            let Some(twin) = model
                .joints
                .iter()
                .position(|t| t.name == format!("L{side_free_name}"))
            else {
                continue;
            };
            let t = &model.joints[twin];
            let same = close(j.lower, t.lower) && close(j.upper, t.upper);
            let opposite = close(j.lower, -t.upper) && close(j.upper, -t.lower);
            match (same, opposite) {
                (true, false) => 1.0,
                (false, true) => -1.0,
                _ => axis_sign(b, twin),
            }
        } else if side_free_name == name {
            axis_sign(b, b)
        } else {
            // A left joint: the reference side.
            1.0
        };
        if sign < 0.0 {
            flipped.push(name.to_string());
        }
    }
    Mirror::new(&flipped)
}

#[cfg(test)]
mod tests {
    use super::*;
    use tact_framework::robot::find_robot_module;
    use tact_framework::RootJoint;
    // Links the Pepper module, whose registration `find_robot_module` reads.
    use tact_pepper as _;

    #[test]
    fn pepper_mirror_signs_flip_the_roll_and_yaw_joints_only() {
        // Pepper's URDF: the right shoulder and elbow rolls have the left limits negated;
        // the elbow and wrist yaws have symmetric limits and axes along x (a reflected x
        // axis is −x); HipRoll (axis −x) and HeadYaw (z) lie on the middle line. Pitch
        // joints (axes along y) and the hands (limits [0, 1] on both sides) keep their sign.
        let module = find_robot_module("pepper").expect("pepper module linked");
        let model = module.model(RootJoint::Fixed).unwrap();
        let m = mirror_signs(&model);
        let flipped: Vec<&str> = m.flipped().collect();
        assert_eq!(
            flipped,
            [
                "HeadYaw",
                "HipRoll",
                "RElbowRoll",
                "RElbowYaw",
                "RShoulderRoll",
                "RWristYaw"
            ]
        );
        for j in [
            "RShoulderPitch",
            "RHand",
            "HipPitch",
            "KneePitch",
            "HeadPitch",
            "LShoulderRoll",
        ] {
            assert_eq!(m.sign(j), 1.0, "{j}");
        }
    }
}
