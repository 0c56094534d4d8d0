//! Pepper's five motor types and which joint uses which.
//!
//! The thesis (§1.4) says Pepper's 17 joints use 5 motor types and that one expected-error
//! model per type suffices. It does not list them; the grouping here follows the joints'
//! rated velocity/effort pairs in Pepper's public URDF (`robot-facts/pepper.toml`), which
//! fall into exactly five classes:
//!
//! | type             | joints                                   | URDF v (rad/s), effort (N·m) |
//! |------------------|------------------------------------------|------------------------------|
//! | `knee_hip_pitch` | KneePitch, HipPitch                      | 2.93, 27.7 / 19.8            |
//! | `hip_roll`       | HipRoll                                  | 2.27, 10.2                   |
//! | `yaw_pitch`      | HeadYaw, [LR]ShoulderPitch, [LR]ElbowYaw | 7.34, 5.43                   |
//! | `roll`           | HeadPitch, [LR]ShoulderRoll, [LR]ElbowRoll | 9.23, 2.67                 |
//! | `wrist_hand`     | [LR]WristYaw, [LR]Hand                   | 17.4, 0.20 / 12.6, 0.14      |
//!
//! Motor constants, rotor inertias and inductances are those of Maxon-class brushed
//! coreless motors of the matching size (24 V for the body, 12 V for the wrist and hand);
//! everything else follows the simulator's rating rules (tact-sim's
//! `MotorParams::from_ratings`). Backlash and gear deflection are
//! guesses sized to Pepper's visible play: about 1.1° of gap on the arms and head, 2° and a
//! softer gear on the hip roll (the thesis notes its "large flexibility"), 1.7° on the
//! small wrist/hand gears. The servo saturates at 0.25 rad of error on the arms and head,
//! and at 0.1 rad on the leg joints, which carry the upper body (at 0.25 rad the torso
//! would sag ~0.1 rad under its own weight). Rated figures use the strongest joint of each class (KneePitch,
//! WristYaw), so HipPitch and Hand are slightly stronger here than their URDF effort.

use tact_framework::robot::{BaseLimits, MotorRatings};

/// Rated inputs of each Pepper motor type.
pub fn pepper_ratings() -> [(&'static str, MotorRatings); 5] {
    [
        (
            "knee_hip_pitch",
            MotorRatings {
                effort: 27.702,
                velocity: 2.93276,
                supply_voltage: 24.0,
                motor_constant: 0.035,
                rotor_inertia: 3.0e-6,
                inductance: 0.4e-3,
                backlash: 0.02,
                deflection_at_effort: 0.03,
                saturating_error: 0.1,
            },
        ),
        (
            "hip_roll",
            MotorRatings {
                effort: 10.1884,
                velocity: 2.27032,
                supply_voltage: 24.0,
                motor_constant: 0.045,
                rotor_inertia: 1.5e-6,
                inductance: 0.5e-3,
                backlash: 0.035,
                deflection_at_effort: 0.04,
                saturating_error: 0.1,
            },
        ),
        (
            "yaw_pitch",
            MotorRatings {
                effort: 5.428,
                velocity: 7.33998,
                supply_voltage: 24.0,
                motor_constant: 0.02,
                rotor_inertia: 8.0e-7,
                inductance: 0.5e-3,
                backlash: 0.02,
                deflection_at_effort: 0.03,
                saturating_error: 0.25,
            },
        ),
        (
            "roll",
            MotorRatings {
                effort: 2.666,
                velocity: 9.22756,
                supply_voltage: 24.0,
                motor_constant: 0.015,
                rotor_inertia: 5.0e-7,
                inductance: 0.6e-3,
                backlash: 0.02,
                deflection_at_effort: 0.03,
                saturating_error: 0.25,
            },
        ),
        (
            "wrist_hand",
            MotorRatings {
                effort: 0.2014,
                velocity: 17.3835,
                supply_voltage: 12.0,
                motor_constant: 0.008,
                rotor_inertia: 1.0e-7,
                inductance: 0.3e-3,
                backlash: 0.03,
                deflection_at_effort: 0.04,
                saturating_error: 0.25,
            },
        ),
    ]
}

/// The motor type driving a Pepper joint (URDF name), `None` for mimic or unknown joints.
pub fn pepper_joint_motor_type(joint_name: &str) -> Option<&'static str> {
    // Strip the side prefix so that left and right share a type, as on the robot.
    let side_free = joint_name
        .strip_prefix('L')
        .or_else(|| joint_name.strip_prefix('R'))
        .filter(|rest| {
            matches!(
                *rest,
                "ShoulderPitch" | "ShoulderRoll" | "ElbowYaw" | "ElbowRoll" | "WristYaw" | "Hand"
            )
        })
        .unwrap_or(joint_name);
    Some(match side_free {
        "KneePitch" | "HipPitch" => "knee_hip_pitch",
        "HipRoll" => "hip_roll",
        "HeadYaw" | "ShoulderPitch" | "ElbowYaw" => "yaw_pitch",
        "HeadPitch" | "ShoulderRoll" | "ElbowRoll" => "roll",
        "WristYaw" | "Hand" => "wrist_hand",
        _ => return None,
    })
}

/// mc_pepper's base limits: 0.1 m/s, 0.5 rad/s, 0.3 m/s², 0.75 rad/s².
pub const BASE_LIMITS: BaseLimits = BaseLimits {
    max_speed: 0.1,
    max_angular_speed: 0.5,
    max_acceleration: 0.3,
    max_angular_acceleration: 0.75,
};

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_pepper_joint_has_a_motor_type() {
        let names: Vec<&str> = pepper_ratings().iter().map(|(n, _)| *n).collect();
        for joint in crate::REFERENCE_JOINT_ORDER {
            let t = pepper_joint_motor_type(joint).unwrap_or_else(|| panic!("{joint}"));
            assert!(names.contains(&t), "{joint} → {t}");
        }
        // A mimic finger joint is driven by its hand's motor, not one of its own.
        assert_eq!(pepper_joint_motor_type("LFinger21"), None);
    }
}
