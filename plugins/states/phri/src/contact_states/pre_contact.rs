//! `PreContact`: brings an arm into its pre-contact posture (thesis §4.3.4).

use tact_framework::controller::Controller;
use tact_framework::fsm::{State, StateConfig, StateError};
use toml::Table;

use tact_framework::config::ranges;

use super::common::{
    checked_posture_task, joint_goals, robot_name, Arm, GripperGoal, JointGoal, ARM_STIFFNESS,
    JOINT_NEAR_TARGET, STIFFNESS,
};
use super::sequence::GoalSequence;

/// The thesis controller's pre-contact goals for `arm` (PreContactBack for the left arm,
/// PreContactHand for the right; see `notes/mc_rtc.md`).
pub fn default_goals(arm: Arm) -> Vec<JointGoal> {
    let g = |pairs: &[(&str, f64)]| -> Vec<(String, f64)> {
        pairs.iter().map(|(j, x)| (j.to_string(), *x)).collect()
    };
    match arm {
        Arm::Left => vec![
            g(&[
                ("LShoulderRoll", 1.0),
                ("LElbowRoll", -0.3),
                ("LWristYaw", -0.6),
                ("RElbowRoll", 0.1),
            ]),
            g(&[("LShoulderPitch", 0.3)]),
        ],
        Arm::Right => vec![g(&[
            ("RElbowYaw", 1.8),
            ("RWristYaw", 1.5),
            ("RElbowRoll", 0.5),
        ])],
    }
}

impl PreContact {
    /// `threshold`, `stiffness` and `timeout`, each checked against its range.
    fn numbers(&self) -> Result<(f64, f64, Option<f64>), StateError> {
        let c = &self.config;
        Ok((
            c.f64_in("threshold", JOINT_NEAR_TARGET, ranges::ANGLE_THRESHOLD)?,
            c.f64_in("stiffness", ARM_STIFFNESS, STIFFNESS)?,
            c.opt_f64_in("timeout", ranges::DURATION)?,
        ))
    }

    /// The gripper command sent at start (the arm's gripper fully open by default).
    fn gripper(&self) -> Result<Option<GripperGoal>, StateError> {
        let c = &self.config;
        let arm = Arm::from_config(c)?;
        let default_gripper = toml::Value::Table(Table::from_iter([(
            "opening".to_string(),
            toml::Value::Float(1.0),
        )]));
        GripperGoal::read(
            c,
            "gripper",
            Some(c.get("gripper").unwrap_or(&default_gripper)),
            Some(arm.gripper()),
        )
    }

    /// The robot, its posture task and the goals, every name checked on the controller.
    fn plan(&self, ctl: &Controller) -> Result<(String, String, Vec<JointGoal>), StateError> {
        let c = &self.config;
        let arm = Arm::from_config(c)?;
        let robot = robot_name(c, ctl)?;
        let task = checked_posture_task(c, ctl, &robot)?;
        let r = ctl
            .robot(&robot)
            .map_err(|e| StateError::failed(&self.name, e.to_string()))?;
        let goals = joint_goals(c, "postures", r)?.unwrap_or_else(|| default_goals(arm));
        Ok((robot, task, goals))
    }
}

/// Prepares an arm for a contact: opens its gripper and reaches posture goals one after
/// the other; outputs `"OK"` when the last goal is reached (every joint it names within
/// `threshold` of its target, on the commanded angles as mc_rtc's `jointsNearTarget`),
/// `"Timeout"` after `timeout` s.
///
/// Config (defaults from the thesis controller):
/// - `robot` (the controller's first robot), `task` (`<robot>_posture`);
/// - `arm`: `"left"` or `"right"` (default), which picks the defaults below;
/// - `postures`: one table joint → rad, or an array of them reached in order (left:
///   `[{LShoulderRoll 1.0, LElbowRoll −0.3, LWristYaw −0.6, RElbowRoll 0.1},
///   {LShoulderPitch 0.3}]`; right: `{RElbowYaw 1.8, RWristYaw 1.5, RElbowRoll 0.5}`);
/// - `threshold`: 0.05 rad; `stiffness`: 3 while the state runs (restored after);
/// - `gripper`: `{ device, opening, speed }` sent at start (default the arm's gripper
///   opened fully, `opening = 1`), or `false`;
/// - `timeout`: s (none by default).
///
/// Ranges: `threshold` in (0, 2π] rad, `stiffness` in (0, 1e6] 1/s², `timeout` in
/// [0, 1e6] s, every posture inside its joint's limits.
#[derive(Debug)]
pub struct PreContact {
    name: String,
    config: StateConfig,
    sequence: GoalSequence,
    timeout: Option<f64>,
    elapsed: f64,
}

impl PreContact {
    /// The keys the state accepts.
    pub const KEYS: [&'static str; 8] = [
        "robot",
        "task",
        "arm",
        "postures",
        "threshold",
        "stiffness",
        "gripper",
        "timeout",
    ];

    /// A PreContact state named `name`.
    pub fn new(name: &str) -> Self {
        Self {
            name: name.into(),
            config: StateConfig::new(name),
            sequence: GoalSequence::default(),
            timeout: None,
            elapsed: 0.0,
        }
    }
}

impl State<Controller> for PreContact {
    fn name(&self) -> &str {
        &self.name
    }

    fn configure(&mut self, config: &Table) -> Result<(), StateError> {
        self.config.merge(config);
        self.config.check_keys(&Self::KEYS)?;
        // Read here so that a bad value is reported at load, not at entry.
        self.numbers()?;
        self.gripper()?;
        Ok(())
    }

    fn validate(&self, ctl: &Controller) -> Result<(), StateError> {
        self.plan(ctl).map(|_| ())
    }

    fn start(&mut self, ctl: &mut Controller) -> Result<(), StateError> {
        let (robot, task, goals) = self.plan(ctl)?;
        let (threshold, stiffness, timeout) = self.numbers()?;
        self.timeout = timeout;
        let gripper = self.gripper()?;
        self.sequence = GoalSequence::new(robot.clone(), task, goals, threshold);
        self.sequence.start(ctl, &self.name, Some(stiffness))?;
        if let Some(g) = gripper {
            g.send(ctl, &self.name, &robot)?;
        }
        self.elapsed = 0.0;
        Ok(())
    }

    fn run(&mut self, ctl: &mut Controller) -> Result<Option<String>, StateError> {
        self.elapsed += ctl.dt;
        if self.sequence.advance(ctl, &self.name)? {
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
