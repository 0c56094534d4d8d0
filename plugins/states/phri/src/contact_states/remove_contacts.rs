//! `RemoveContacts`: takes the arms off the person one by one, back to safe postures
//! (thesis §4.4.2: "the robot autonomously and carefully removing all established
//! physical contacts one by one").

use tact_framework::controller::Controller;
use tact_framework::fsm::{State, StateConfig, StateError};
use toml::{Table, Value};

use tact_framework::config::ranges;

use super::common::{
    checked_posture_task, joint_goals, robot_name, stance_angles, Arm, GripperGoal, JointGoal,
    ARM_STIFFNESS, JOINT_NEAR_TARGET, STIFFNESS,
};
use super::sequence::GoalSequence;

/// Moves the arms back one after the other and outputs `"OK"` when the last is back
/// (every joint of a goal within `threshold` of its target before the next goal starts),
/// `"Timeout"` after `timeout` s.
///
/// Config (defaults from the thesis controller):
/// - `robot` (the controller's first), `task` (`<robot>_posture`);
/// - `arms`: arms in removal order, each back to the robot module's stance for its five
///   joints (default `["right", "left"]`: the hand contact is released first), or
///   `postures`: explicit goals (a table joint → rad or an array of them), not both;
/// - `threshold` 0.05 rad, `stiffness` 3 while the state runs;
/// - `grippers_start`: gripper commands sent at start (default `{ device =
///   "RightGripper", opening = 1 }`: let go of the hand), `grippers_end`: sent when done
///   (default both grippers at 0.7); each one `{ device, opening, speed }` or an array;
/// - `timeout`: s (none by default).
///
/// Ranges: `threshold` in (0, 2π] rad, `stiffness` in (0, 1e6] 1/s², `timeout` in
/// [0, 1e6] s, every posture inside its joint's limits.
#[derive(Debug)]
pub struct RemoveContacts {
    name: String,
    config: StateConfig,
    robot: String,
    sequence: GoalSequence,
    grippers_end: Vec<GripperGoal>,
    timeout: Option<f64>,
    elapsed: f64,
}

impl RemoveContacts {
    /// The keys the state accepts.
    pub const KEYS: [&'static str; 9] = [
        "robot",
        "task",
        "arms",
        "postures",
        "threshold",
        "stiffness",
        "grippers_start",
        "grippers_end",
        "timeout",
    ];

    /// A RemoveContacts state named `name`.
    pub fn new(name: &str) -> Self {
        Self {
            name: name.into(),
            config: StateConfig::new(name),
            robot: String::new(),
            sequence: GoalSequence::default(),
            grippers_end: Vec::new(),
            timeout: None,
            elapsed: 0.0,
        }
    }

    fn grippers(&self, key: &str, default: &[(&str, f64)]) -> Result<Vec<GripperGoal>, StateError> {
        if self.config.get(key).is_some() {
            return GripperGoal::read_list(&self.config, key);
        }
        Ok(default
            .iter()
            .map(|(d, o)| GripperGoal {
                device: d.to_string(),
                opening: *o,
                speed: tact_framework::devices::Gripper::DEFAULT_SPEED,
            })
            .collect())
    }
}

impl RemoveContacts {
    /// `threshold`, `stiffness` and `timeout`, each checked against its range.
    fn numbers(&self) -> Result<(f64, f64, Option<f64>), StateError> {
        let c = &self.config;
        Ok((
            c.f64_in("threshold", JOINT_NEAR_TARGET, ranges::ANGLE_THRESHOLD)?,
            c.f64_in("stiffness", ARM_STIFFNESS, STIFFNESS)?,
            c.opt_f64_in("timeout", ranges::DURATION)?,
        ))
    }

    /// The robot, its posture task and the goals, every name checked on the controller.
    fn plan(&self, ctl: &Controller) -> Result<(String, String, Vec<JointGoal>), StateError> {
        let c = &self.config;
        let robot = robot_name(c, ctl)?;
        let task = checked_posture_task(c, ctl, &robot)?;
        let r = ctl
            .robot(&robot)
            .map_err(|e| StateError::failed(&self.name, e.to_string()))?;
        let goals = match (c.get("arms"), joint_goals(c, "postures", r)?) {
            (Some(_), Some(_)) => {
                return Err(c.error("arms", "give either `arms` or `postures`, not both"))
            }
            (None, Some(g)) => g,
            (arms, None) => {
                let arms = match arms {
                    None => vec![Arm::Right, Arm::Left],
                    Some(Value::Array(items)) if !items.is_empty() => items
                        .iter()
                        .enumerate()
                        .map(|(i, v)| match v.as_str() {
                            Some("left") => Ok(Arm::Left),
                            Some("right") => Ok(Arm::Right),
                            _ => {
                                Err(c
                                    .error(&format!("arms[{i}]"), "expected \"left\" or \"right\""))
                            }
                        })
                        .collect::<Result<Vec<_>, _>>()?,
                    Some(_) => {
                        return Err(
                            c.error("arms", "expected a non-empty array of \"left\" / \"right\"")
                        )
                    }
                };
                arms.iter().map(|a| stance_angles(r, &a.joints())).collect()
            }
        };
        Ok((robot, task, goals))
    }
}

impl State<Controller> for RemoveContacts {
    fn name(&self) -> &str {
        &self.name
    }

    fn configure(&mut self, config: &Table) -> Result<(), StateError> {
        self.config.merge(config);
        self.config.check_keys(&Self::KEYS)?;
        // Read here so that a bad value is reported at load, not at entry.
        self.numbers()?;
        self.grippers("grippers_start", &[])?;
        self.grippers("grippers_end", &[])?;
        Ok(())
    }

    fn validate(&self, ctl: &Controller) -> Result<(), StateError> {
        self.plan(ctl).map(|_| ())
    }

    fn start(&mut self, ctl: &mut Controller) -> Result<(), StateError> {
        let (robot, task, goals) = self.plan(ctl)?;
        let (threshold, stiffness, timeout) = self.numbers()?;
        self.timeout = timeout;
        let start_grippers = self.grippers("grippers_start", &[("RightGripper", 1.0)])?;
        self.grippers_end = self.grippers(
            "grippers_end",
            &[("LeftGripper", 0.7), ("RightGripper", 0.7)],
        )?;
        self.sequence = GoalSequence::new(robot.clone(), task, goals, threshold);
        self.sequence.start(ctl, &self.name, Some(stiffness))?;
        for g in &start_grippers {
            g.send(ctl, &self.name, &robot)?;
        }
        self.robot = robot;
        self.elapsed = 0.0;
        Ok(())
    }

    fn run(&mut self, ctl: &mut Controller) -> Result<Option<String>, StateError> {
        self.elapsed += ctl.dt;
        if self.sequence.advance(ctl, &self.name)? {
            for g in &self.grippers_end {
                g.send(ctl, &self.name, &self.robot)?;
            }
            return Ok(Some("OK".into()));
        }
        if self.timeout.is_some_and(|t| self.elapsed >= t - 1e-9) {
            return Ok(Some("Timeout".into()));
        }
        Ok(None)
    }

    fn teardown(&mut self, ctl: &mut Controller) {
        self.sequence.finish(ctl);
    }
}
