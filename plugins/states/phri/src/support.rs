//! Pieces shared by the navigation, intent and retreat states: typed config reads, robot
//! frames, device commands, the tracker's detections placed in the world, planar poses and
//! the mobile base's hold task and speed limits.

use std::collections::{BTreeMap, VecDeque};

use nalgebra::{Matrix3, Vector3};
use serde::de::DeserializeOwned;
use tact_framework::config::typed::{self, Num};
use tact_framework::config::ConfigError;
use tact_framework::controller::Controller;
use tact_framework::devices::tracker::{TrackedFrame, TRACKER_HEAD, TRACKER_PELVIS};
use tact_framework::devices::{device_set_key, DeviceSet, Display, Speaker};
use tact_framework::fsm::{StateConfig, StateError};
use tact_framework::spatial::Transform;
use tact_framework::tasks::{PostureTask, TransformTask};
use tact_pepper_tasks::{BaseLimits, BoundedAccelerationConstraint};

/// Converts a [`ConfigError`] read from a state's table into that state's error.
pub fn config_error(state: &str, e: ConfigError) -> StateError {
    StateError::config(state, e.key, e.message)
}

/// Reads a state's merged table as its typed configuration `T`, with the state's error.
pub fn parse_config<T: DeserializeOwned>(config: &StateConfig) -> Result<T, StateError> {
    typed::from_table(&format!("state '{}'", config.state()), config.table())
        .map_err(|e| config_error(config.state(), e))
}

/// `T` with every key at its default (a state's configuration before `configure`).
///
/// Each state's test `defaults_pass_their_own_ranges` parses the empty table, so this
/// cannot fail for the types it is used with.
pub fn default_config<T: DeserializeOwned>() -> T {
    typed::from_table("default", &toml::Table::new())
        .unwrap_or_else(|e| unreachable!("a default is out of its range: {e}"))
}

/// The configured `robot`, or the controller's first robot (shared with every plugin).
pub use tact_framework::plugin::robot_or_first;

/// `impl StateType for $state` named `$name` with keys `$config`, built by
/// `$state::new(name)`.
macro_rules! state_type {
    ($state:ty, $name:literal, $config:ty) => {
        impl tact_framework::plugin::StateType for $state {
            const TYPE_NAME: &'static str = $name;
            type Config = $config;
            fn from_spec(
                spec: &tact_framework::fsm::StateSpec<tact_framework::controller::Controller>,
            ) -> Result<Self, tact_framework::fsm::StateError> {
                Ok(<$state>::new(&spec.name))
            }
        }
    };
}
pub(crate) use state_type;

tact_framework::bound!(
    /// A joint angle (rad): any finite number; the robot's joint limits are checked where
    /// the joint is known.
    pub JointAngle = tact_framework::config::Range::closed(f64::MIN, f64::MAX, "rad")
);

/// A table of joint angles (`{ joint = rad }`) given at `key`, each joint checked on
/// `robot` (it exists and the angle is within its limits).
pub fn joint_table(
    config: &StateConfig,
    ctl: &Controller,
    robot: &str,
    key: &str,
    table: &BTreeMap<String, Num<JointAngle>>,
) -> Result<Vec<(String, f64)>, StateError> {
    let r = ctl
        .robot(robot)
        .map_err(|e| StateError::failed(config.state(), e.to_string()))?;
    let mut out = Vec::new();
    for (joint, v) in table {
        let value = v.get();
        let Some(b) = r.joint(joint) else {
            return Err(config.error(
                &format!("{key}.{joint}"),
                format!("robot '{robot}' has no joint '{joint}'"),
            ));
        };
        // A target the joint-limit constraint keeps out of reach would never be met.
        let j = &r.model.joints[b];
        if !(j.lower..=j.upper).contains(&value) {
            return Err(config.error(
                &format!("{key}.{joint}"),
                format!(
                    "{value} rad is outside the joint's limits [{}, {}]",
                    j.lower, j.upper
                ),
            ));
        }
        out.push((joint.clone(), value));
    }
    Ok(out)
}

/// Index of frame `name` of `robot`, or an error on `key`.
pub fn frame_index(
    config: &StateConfig,
    ctl: &Controller,
    robot: &str,
    key: &str,
    name: &str,
) -> Result<usize, StateError> {
    ctl.robot(robot)
        .ok()
        .and_then(|r| r.frame(name))
        .ok_or_else(|| config.error(key, format!("robot '{robot}' has no frame '{name}'")))
}

/// World pose of `frame` of `robot` in the control state (kinematics refreshed if stale).
pub fn frame_pose(ctl: &mut Controller, robot: &str, frame: usize) -> Transform {
    match ctl.robot_mut(robot) {
        Ok(r) => {
            if !r.kinematics_fresh() {
                r.update_kinematics();
            }
            r.frame_pose(frame)
        }
        Err(_) => Transform::identity(),
    }
}

/// Says `text` on the robot's first speaker.
pub fn say(ctl: &mut Controller, state: &str, robot: &str, text: &str) -> Result<(), StateError> {
    let set = device_set(ctl, state, robot)?;
    let name = set
        .names()
        .into_iter()
        .find(|n| set.get::<Speaker>(n).is_ok())
        .map(str::to_string)
        .ok_or_else(|| StateError::failed(state, format!("robot '{robot}' has no speaker")))?;
    set.get_mut::<Speaker>(&name)
        .map_err(|e| StateError::failed(state, e.to_string()))?
        .say(text.to_string());
    Ok(())
}

/// Shows `image` on the robot's first display.
pub fn show(ctl: &mut Controller, state: &str, robot: &str, image: &str) -> Result<(), StateError> {
    let set = device_set(ctl, state, robot)?;
    let name = set
        .names()
        .into_iter()
        .find(|n| set.get::<Display>(n).is_ok())
        .map(str::to_string)
        .ok_or_else(|| StateError::failed(state, format!("robot '{robot}' has no display")))?;
    set.get_mut::<Display>(&name)
        .map_err(|e| StateError::failed(state, e.to_string()))?
        .show(image.to_string());
    Ok(())
}

fn device_set<'c>(
    ctl: &'c mut Controller,
    state: &str,
    robot: &str,
) -> Result<&'c mut DeviceSet, StateError> {
    ctl.datastore
        .get_mut::<DeviceSet>(&device_set_key(robot))
        .map_err(|e| StateError::failed(state, format!("robot '{robot}' has no devices ({e})")))
}

/// The camera's recent world poses, so that a detection made `latency` seconds ago is placed
/// in the world with the camera pose of the instant its image was taken.
#[derive(Clone, Debug, Default)]
pub struct CameraHistory {
    poses: VecDeque<(f64, Transform)>,
}

impl CameraHistory {
    /// How long poses are kept (s): well over any tracker latency.
    const SPAN: f64 = 2.0;

    /// Poses room is made for before a state runs: 2 s at periods down to 4 ms (the DCM's
    /// 12 ms needs 167), so that the history does not grow, and allocate, while tracking.
    const RESERVED: usize = 512;

    /// Makes room for [`Self::SPAN`] of poses now, not while tracking.
    pub fn reserve_span(&mut self) {
        self.poses
            .reserve(Self::RESERVED.saturating_sub(self.poses.len()));
    }

    /// Records the camera pose at time `t`.
    pub fn push(&mut self, t: f64, pose: Transform) {
        self.poses.push_back((t, pose));
        while self
            .poses
            .front()
            .is_some_and(|(t0, _)| t - t0 > Self::SPAN)
        {
            self.poses.pop_front();
        }
    }

    /// The recorded pose closest in time to `t` (the latest one if none is recorded).
    pub fn at(&self, t: f64) -> Option<Transform> {
        self.poses
            .iter()
            .min_by(|a, b| (a.0 - t).abs().total_cmp(&(b.0 - t).abs()))
            .map(|(_, p)| *p)
    }
}

/// The latest tracker detections of the person, in the world.
#[derive(Clone, Copy, Debug)]
pub struct Detection {
    /// Pelvis pose in the world.
    pub pelvis: Transform,
    /// Head pose in the world.
    pub head: Transform,
    /// Capture time of the image (s).
    pub captured_at: f64,
    /// Time the controller received it (s).
    pub published_at: f64,
}

/// Follows `tracker.pelvis` / `tracker.head` and places each new detection in the world.
#[derive(Clone, Debug, Default)]
pub struct PersonTracker {
    history: CameraHistory,
    last_capture: Option<f64>,
    latest: Option<Detection>,
}

impl PersonTracker {
    /// Records the camera pose `camera` at `now` and takes in a new detection if one was
    /// published; returns true when there was a new one.
    pub fn update(&mut self, ctl: &Controller, now: f64, camera: Transform) -> bool {
        self.history.push(now, camera);
        let (Some(pelvis), Some(head)) = (
            ctl.datastore.find::<TrackedFrame>(TRACKER_PELVIS),
            ctl.datastore.find::<TrackedFrame>(TRACKER_HEAD),
        ) else {
            return false;
        };
        if self.last_capture.is_some_and(|t| pelvis.captured_at <= t) {
            return false;
        }
        self.last_capture = Some(pelvis.captured_at);
        let cam = self.history.at(pelvis.captured_at).unwrap_or(camera);
        self.latest = Some(Detection {
            pelvis: cam.compose(&pelvis.pose),
            head: cam.compose(&head.pose),
            captured_at: pelvis.captured_at,
            published_at: pelvis.published_at,
        });
        true
    }

    /// Ignores detections captured before `t` (e.g. those already in the datastore when a
    /// state starts, which may be stale).
    pub fn forget_before(&mut self, t: f64) {
        self.history.reserve_span();
        self.last_capture = Some(t);
        self.latest = None;
    }

    /// The latest detection taken in.
    pub fn latest(&self) -> Option<&Detection> {
        self.latest.as_ref()
    }
}

/// A planar pose (x, y, yaw) as a transform at height `z`.
pub fn planar(x: f64, y: f64, yaw: f64, z: f64) -> Transform {
    Transform::new(rot_z(yaw), Vector3::new(x, y, z))
}

/// Rotation by `yaw` about z.
pub fn rot_z(yaw: f64) -> Matrix3<f64> {
    let (s, c) = yaw.sin_cos();
    Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0)
}

/// The heading of a pose: the angle of its x axis projected on the floor.
pub fn yaw_of(pose: &Transform) -> f64 {
    pose.rotation[(1, 0)].atan2(pose.rotation[(0, 0)])
}

/// The pose made upright: same position, rotation reduced to its heading (the tracker's
/// roll and pitch noise must not tilt a floor target).
pub fn upright(pose: &Transform) -> Transform {
    Transform::new(rot_z(yaw_of(pose)), pose.translation)
}

/// `a − b` wrapped to (−π, π].
pub fn angle_diff(a: f64, b: f64) -> f64 {
    let d = (a - b).rem_euclid(std::f64::consts::TAU);
    if d > std::f64::consts::PI {
        d - std::f64::consts::TAU
    } else {
        d
    }
}

/// Makes sure the robot's base is speed- and acceleration-bounded while a state moves it:
/// keeps a `bounded_base_acceleration` constraint the manifest already has on the robot,
/// otherwise adds one with `limits` and returns its name (to remove at teardown).
pub fn ensure_base_limits(
    ctl: &mut Controller,
    state: &str,
    robot: &str,
    limits: BaseLimits,
) -> Result<Option<String>, StateError> {
    for name in ctl.constraint_names() {
        if let Ok(c) = ctl.constraint_mut::<BoundedAccelerationConstraint>(&name) {
            if c.robot() == robot {
                return Ok(None);
            }
        }
    }
    let name = format!("{state}_base_limits");
    ctl.add_constraint(Box::new(
        BoundedAccelerationConstraint::new(&name, robot).with_limits(limits),
    ))
    .map_err(|e| StateError::failed(state, e.to_string()))?;
    Ok(Some(name))
}

/// Sets the posture task's targets of `joints` to their current control angles, so the
/// posture task no longer pulls them (only damps them) while another task (the gaze)
/// moves them: mc_rtc's deselection of the head joints from the posture.
pub fn release_joints(ctl: &mut Controller, robot: &str, task: &str, joints: &[String]) {
    // One joint at a time: this runs every cycle, and the posture task queues a resolved
    // joint's target without allocating (a list of (name, value) pairs built per call was
    // 5 of its heap allocations).
    for j in joints {
        let Ok(r) = ctl.robot(robot) else { return };
        let Some(b) = r.joint(j) else { continue };
        let value = r.q[r.model.joints[b].q_index];
        if let Ok(t) = ctl.task_mut::<PostureTask>(task) {
            t.set_target(j, value);
        }
    }
}

/// The planar speed ‖(vx, vy)‖ of the robot's base in the control state (m/s).
pub fn base_speed(ctl: &Controller, robot: &str) -> f64 {
    ctl.robot(robot)
        .ok()
        .filter(|r| r.v.len() >= 3)
        .map(|r| r.v[0].hypot(r.v[1]) + r.v[2].abs() * 0.3)
        .unwrap_or(0.0)
}

/// Sets the base task (a `transform` task on the base frame) to hold `pose`.
pub fn set_base_target(
    ctl: &mut Controller,
    state: &str,
    task: &str,
    pose: Transform,
) -> Result<(), StateError> {
    ctl.task_mut::<TransformTask>(task)
        .map_err(|e| {
            StateError::failed(
                state,
                format!("base task: {e} (expected a `transform` task on the base frame)"),
            )
        })?
        .set_target(pose);
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn angle_diff_wraps() {
        assert!((angle_diff(3.0, -3.0) - (6.0 - std::f64::consts::TAU)).abs() < 1e-12);
        assert!((angle_diff(0.5, 0.2) - 0.3).abs() < 1e-12);
        assert!((angle_diff(-3.0, 3.0) - (std::f64::consts::TAU - 6.0)).abs() < 1e-12);
    }

    #[test]
    fn upright_keeps_heading_and_position() {
        let tilted = Transform::from_xyz_rpy([1.0, 2.0, 0.7], [0.05, -0.04, 0.9]);
        let u = upright(&tilted);
        assert!((yaw_of(&u) - yaw_of(&tilted)).abs() < 1e-12);
        assert_eq!(u.translation, tilted.translation);
        // Upright: z stays z.
        assert!((u.rotation * Vector3::z() - Vector3::z()).norm() < 1e-12);
    }

    #[test]
    fn camera_history_picks_the_nearest_instant() {
        let mut h = CameraHistory::default();
        for k in 0..10 {
            let t = k as f64 * 0.012;
            h.push(t, Transform::from_translation(Vector3::new(t, 0.0, 0.0)));
        }
        let p = h.at(0.05).unwrap();
        assert!((p.translation.x - 0.048).abs() < 1e-12);
    }
}
