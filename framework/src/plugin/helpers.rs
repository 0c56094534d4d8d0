//! Small helpers that built-in types and plugins share, so that a plugin does not
//! re-implement them.

use std::any::Any;

use crate::controller::Controller;
use crate::datastore::DataStore;
use crate::fsm::StateError;
use crate::robot::Robot;

/// Where one joint of one robot sits in the controller: the robot's index in
/// `Controller::robots`, and the joint's first index in that robot's `q` and `v`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct JointAt {
    /// Index of the robot in the controller's robots (and in the QP layout).
    pub robot: usize,
    /// Index of the joint's first coordinate in `Robot::q`.
    pub q: usize,
    /// Index of the joint's first velocity in `Robot::v`.
    pub v: usize,
}

/// Joint `joint` of robot `robot` among `robots`, or the message naming what is missing.
pub fn joint_at(robots: &[Robot], robot: &str, joint: &str) -> Result<JointAt, String> {
    let r = robots
        .iter()
        .position(|r| r.name == robot)
        .ok_or_else(|| format!("no robot named '{robot}'"))?;
    let b = robots[r]
        .joint(joint)
        .ok_or_else(|| format!("robot '{robot}' has no joint '{joint}'"))?;
    let j = &robots[r].model.joints[b];
    Ok(JointAt {
        robot: r,
        q: j.q_index,
        v: j.v_index,
    })
}

/// Writes `value` under `key`: in place when an entry of that type exists (no allocation
/// once it does), else as a new entry.
pub fn publish<T: Any + Send + Sync>(store: &mut DataStore, key: &str, value: T) {
    match store.get_mut::<T>(key) {
        Ok(slot) => *slot = value,
        Err(_) => {
            store.insert(key, value);
        }
    }
}

/// The robot a state names in its `robot` key, checked to exist, or the controller's first
/// robot when the key is absent; errors name `state`.
pub fn robot_or_first(
    state: &str,
    robot: Option<&str>,
    ctl: &Controller,
) -> Result<String, StateError> {
    match robot {
        Some(r) => {
            ctl.robot(r)
                .map_err(|_| StateError::config(state, "robot", format!("no robot named '{r}'")))?;
            Ok(r.to_string())
        }
        None => ctl
            .robots
            .first()
            .map(|r| r.name.clone())
            .ok_or_else(|| StateError::failed(state, "the controller has no robot")),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn publish_updates_in_place_or_inserts() {
        let mut store = DataStore::new();
        publish(&mut store, "a", 1.0_f64);
        publish(&mut store, "a", 2.0_f64);
        assert_eq!(store.get::<f64>("a"), Ok(&2.0));
        // Another type under the same key replaces the entry (as `insert` does).
        publish(&mut store, "a", true);
        assert_eq!(store.get::<bool>("a"), Ok(&true));
        assert_eq!(store.len(), 1);
    }
}
