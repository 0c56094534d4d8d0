//! Sequential posture goals on one posture task: the engine of PreContact and
//! RemoveContacts (mc_rtc's `sequentialPostureGoals` with `jointsNearTarget`).

use nalgebra::DVector;
use tact_framework::controller::Controller;
use tact_framework::fsm::StateError;

use super::common::{
    goal_error, restore_stiffness, set_posture, set_stiffness, stiffness_of, JointGoal,
};

/// Posture goals reached one after the other; each is done when every joint it names is
/// within `threshold` rad of its target (on the control configuration).
#[derive(Debug, Default)]
pub struct GoalSequence {
    robot: String,
    task: String,
    goals: Vec<JointGoal>,
    threshold: f64,
    current: usize,
    saved_stiffness: Option<DVector<f64>>,
}

impl GoalSequence {
    /// A sequence over `goals` on `robot`'s posture task `task`.
    pub fn new(robot: String, task: String, goals: Vec<JointGoal>, threshold: f64) -> Self {
        Self {
            robot,
            task,
            goals,
            threshold,
            current: 0,
            saved_stiffness: None,
        }
    }

    /// Sets the first goal, with the task's stiffness at `stiffness` until [`Self::finish`].
    pub fn start(
        &mut self,
        ctl: &mut Controller,
        state: &str,
        stiffness: Option<f64>,
    ) -> Result<(), StateError> {
        if !ctl.has_task(&self.task) {
            return Err(StateError::failed(
                state,
                format!(
                    "no posture task '{}' (set `task`; tasks: {})",
                    self.task,
                    ctl.task_names().join(", ")
                ),
            ));
        }
        if let Some(k) = stiffness {
            self.saved_stiffness = stiffness_of(ctl, &self.task);
            set_stiffness(ctl, &self.task, k);
        }
        self.current = 0;
        if let Some(g) = self.goals.first() {
            set_posture(ctl, state, &self.task, g)?;
        }
        Ok(())
    }

    /// Advances past reached goals; true once the last one is reached.
    pub fn advance(&mut self, ctl: &mut Controller, state: &str) -> Result<bool, StateError> {
        loop {
            let Some(goal) = self.goals.get(self.current) else {
                return Ok(true);
            };
            let robot = ctl
                .robot(&self.robot)
                .map_err(|e| StateError::failed(state, e.to_string()))?;
            if goal_error(robot, goal) > self.threshold {
                return Ok(false);
            }
            self.current += 1;
            if let Some(next) = self.goals.get(self.current) {
                let next = next.clone();
                set_posture(ctl, state, &self.task, &next)?;
            }
        }
    }

    /// Restores the stiffness changed by [`Self::start`]; the last targets stay.
    pub fn finish(&mut self, ctl: &mut Controller) {
        if let Some(k) = self.saved_stiffness.take() {
            restore_stiffness(ctl, &self.task, k);
        }
    }
}
