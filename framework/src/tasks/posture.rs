//! Joint-space posture task.

use std::collections::BTreeMap;

use schemars::JsonSchema;
use serde::Deserialize;

use crate::config::typed::{bounds, Num};
use crate::config::{ConfigError, Range};
use crate::plugin::TaskType;
use crate::qp::task::{QpContext, Task, TaskGains, TaskRows, UpdateError};
use nalgebra::DVector;

/// Drives selected actuated joints of one robot to target angles: `e = q* − q`.
#[derive(Clone, Debug)]
pub struct PostureTask {
    name: String,
    robot: String,
    /// Body index of each selected joint.
    joints: Vec<usize>,
    /// Target per selected joint (rad or m).
    target: DVector<f64>,
    gains: TaskGains,
    /// Joint names given at construction (resolved on the first update).
    selected: Option<Vec<String>>,
    /// Stiffness applied to every joint when the selection is resolved.
    stiffness: f64,
    /// Targets set since the last update, applied (and checked) by the next one.
    pending: Vec<PendingTarget>,
    /// Name of each selected joint, in selection order (found with `joints`).
    names: Vec<String>,
    pending_configuration: Option<DVector<f64>>,
    /// Joints whose pending target came from the manifest and must lie inside the limits.
    configured: Vec<String>,
    resolved: bool,
    /// Index of `robot` in the controller, found on the first update.
    robot_index: Option<usize>,
}

/// A target waiting for the next update: by position in the selection once the selection
/// is resolved (no allocation), by name before.
#[derive(Clone, Debug)]
enum PendingTarget {
    /// The `k`-th selected joint.
    Selected(usize, f64),
    /// A joint by name, not (yet) known to be in the selection.
    Named(String, f64),
}

/// Per-joint gains replaced by [`PostureTask::override_stiffness`].
#[derive(Clone, Debug, PartialEq)]
pub struct SavedStiffness {
    stiffness: DVector<f64>,
    damping: DVector<f64>,
}

impl PostureTask {
    /// A posture task on `robot` over every actuated joint, target = current posture on the
    /// first update (mc_rtc's default stiffness 1, weight 10).
    pub fn new(name: &str, robot: &str) -> Self {
        Self {
            name: name.into(),
            robot: robot.into(),
            joints: Vec::new(),
            target: DVector::zeros(0),
            gains: TaskGains::new(0, 1.0, 10.0),
            selected: None,
            stiffness: 1.0,
            pending: Vec::new(),
            names: Vec::new(),
            pending_configuration: None,
            configured: Vec::new(),
            resolved: false,
            robot_index: None,
        }
    }

    /// Restricts the task to these joints (names).
    pub fn with_joints(mut self, joints: &[&str]) -> Self {
        self.selected = Some(joints.iter().map(|s| s.to_string()).collect());
        self.resolved = false;
        self
    }

    /// Sets stiffness (damping 2√K) and weight.
    pub fn with_gains(mut self, stiffness: f64, weight: f64) -> Self {
        self.stiffness = stiffness;
        self.gains.set_stiffness(stiffness);
        self.gains.weight = weight;
        self
    }

    /// Sets a uniform stiffness `k` (damping 2√k) on every joint: now, or, before the
    /// selection is resolved (the task's first update), for when it is. Returns the gains it
    /// replaced, for [`PostureTask::restore_stiffness`]; nothing before resolution, when the
    /// per-joint gains do not exist yet.
    pub fn override_stiffness(&mut self, k: f64) -> Option<SavedStiffness> {
        if self.gains.stiffness.is_empty() {
            self.stiffness = k;
            return None;
        }
        let saved = SavedStiffness {
            stiffness: self.gains.stiffness.clone(),
            damping: self.gains.damping.clone(),
        };
        self.gains.set_stiffness(k);
        Some(saved)
    }

    /// Puts back gains saved by [`PostureTask::override_stiffness`]; a task whose
    /// selection changed size since keeps its gains.
    pub fn restore_stiffness(&mut self, saved: SavedStiffness) {
        let g = &mut self.gains;
        if g.stiffness.len() == saved.stiffness.len() && g.damping.len() == saved.damping.len() {
            g.stiffness = saved.stiffness;
            g.damping = saved.damping;
        }
    }

    /// The robot this task acts on.
    pub fn robot(&self) -> &str {
        &self.robot
    }

    /// Targets of the selected joints, in selection order.
    pub fn target(&self) -> &DVector<f64> {
        &self.target
    }

    /// Sets the targets of joints by name; applied (and checked) on the next update.
    pub fn set_targets(&mut self, targets: &[(String, f64)]) {
        for (joint, value) in targets {
            self.set_target(joint, *value);
        }
    }

    /// Sets one joint's target by name; applied (and checked) on the next update. Once the
    /// selection is resolved (after the first update) a selected joint's target is queued
    /// by its position in the selection: no allocation, so that states may call this every
    /// cycle.
    pub fn set_target(&mut self, joint: &str, value: f64) {
        let selected = self
            .resolved
            .then(|| self.names.iter().position(|n| n == joint));
        self.pending.push(match selected.flatten() {
            Some(k) => PendingTarget::Selected(k, value),
            None => PendingTarget::Named(joint.to_string(), value),
        });
    }

    /// Sets every selected joint's target from a full configuration of the robot (nq),
    /// applied on the next update.
    pub fn set_target_configuration(&mut self, q: DVector<f64>) {
        self.pending_configuration = Some(q);
    }

    fn apply_pending(&mut self, ctx: &QpContext) -> Result<(), UpdateError> {
        let r = self.robot_index(ctx)?;
        let robot = &ctx.robots[r];
        if let Some(q) = self.pending_configuration.take() {
            if q.len() != robot.model.nq {
                return Err(UpdateError::task(
                    &self.name,
                    format!(
                        "target configuration has {} entries, robot '{}' has nq = {}",
                        q.len(),
                        self.robot,
                        robot.model.nq
                    ),
                ));
            }
            for (k, &b) in self.joints.iter().enumerate() {
                self.target[k] = q[robot.model.joints[b].q_index];
            }
        }
        // Taken and given back emptied: the queue keeps its allocation between cycles.
        let mut pending = std::mem::take(&mut self.pending);
        let result = self.apply_targets(robot, &pending);
        pending.clear();
        self.pending = pending;
        self.configured.clear();
        result
    }

    fn apply_targets(
        &mut self,
        robot: &crate::robot::Robot,
        pending: &[PendingTarget],
    ) -> Result<(), UpdateError> {
        for target in pending {
            let (k, value) = match target {
                PendingTarget::Selected(k, value) => (*k, *value),
                PendingTarget::Named(name, value) => {
                    let b = robot.joint(name).ok_or_else(|| {
                        UpdateError::task(
                            &self.name,
                            format!("robot '{}' has no joint '{name}'", self.robot),
                        )
                    })?;
                    let k = self.joints.iter().position(|&j| j == b).ok_or_else(|| {
                        UpdateError::task(
                            &self.name,
                            format!("joint '{name}' is not in the task's selection"),
                        )
                    })?;
                    (k, *value)
                }
            };
            let (b, name) = (self.joints[k], &self.names[k]);
            if !value.is_finite() {
                return Err(UpdateError::task(
                    &self.name,
                    format!("target of '{name}' is not finite"),
                ));
            }
            let j = &robot.model.joints[b];
            if self.configured.contains(name) && !(j.lower..=j.upper).contains(&value) {
                // A configured target the joint-limit constraint keeps out of reach is a
                // typo or a unit mistake (degrees for radians), not a wish.
                return Err(UpdateError::task(
                    &self.name,
                    format!(
                        "key `target.{name}`: {value} is outside the joint's limits [{}, {}]",
                        j.lower, j.upper
                    ),
                ));
            }
            self.target[k] = value;
        }
        Ok(())
    }

    /// The robot's index: searched by name on the first update (and if the robot set
    /// changed: the name at the cached index is compared, no search), then reused.
    fn robot_index(&mut self, ctx: &QpContext) -> Result<usize, UpdateError> {
        if let Some(r) = self.robot_index {
            if ctx
                .robots
                .get(r)
                .is_some_and(|x| x.name == self.robot && !x.is_observed())
            {
                return Ok(r);
            }
            // Another robot set: the joints' body indices must be found again too.
            self.resolved = false;
        }
        let r = ctx.robot_index(&self.robot).ok_or_else(|| {
            UpdateError::task(&self.name, format!("no robot named '{}'", self.robot))
        })?;
        self.robot_index = Some(r);
        Ok(r)
    }

    fn resolve(&mut self, ctx: &QpContext) -> Result<(), UpdateError> {
        // First: a changed robot set clears `resolved`.
        let r = self.robot_index(ctx)?;
        if self.resolved {
            return Ok(());
        }
        // Targets queued by position in the old selection keep their joint by name.
        for t in &mut self.pending {
            if let PendingTarget::Selected(k, value) = *t {
                *t = PendingTarget::Named(self.names[k].clone(), value);
            }
        }
        let robot = &ctx.robots[r];
        self.joints = match &self.selected {
            None => (1..robot.model.nbodies()).filter(|&b| robot.is_actuated(b)).collect(),
            Some(names) => names
                .iter()
                .map(|n| {
                    let b = robot.joint(n).ok_or_else(|| {
                        UpdateError::task(&self.name, format!("robot '{}' has no joint '{n}'", self.robot))
                    })?;
                    if !robot.is_actuated(b) {
                        return Err(UpdateError::task(
                            &self.name,
                            format!("joint '{n}' is a mimic or root joint and has no coordinate of its own"),
                        ));
                    }
                    Ok(b)
                })
                .collect::<Result<_, _>>()?,
        };
        self.names.clear();
        let names = self
            .joints
            .iter()
            .map(|&b| robot.model.joints[b].name.clone());
        self.names.extend(names);
        let dim = self.joints.len();
        if self.gains.stiffness.len() != dim {
            self.gains.stiffness = DVector::from_element(dim, self.stiffness);
            self.gains.damping = DVector::from_element(dim, 2.0 * self.stiffness.sqrt());
            self.gains.dim_weight = DVector::from_element(dim, 1.0);
        }
        self.target = DVector::from_iterator(
            dim,
            self.joints
                .iter()
                .map(|&b| robot.q[robot.model.joints[b].q_index]),
        );
        self.resolved = true;
        Ok(())
    }
}

impl Task for PostureTask {
    crate::task_common!();

    fn dim(&self) -> usize {
        self.joints.len()
    }

    fn update(&mut self, ctx: &QpContext, rows: &mut TaskRows) -> Result<(), UpdateError> {
        self.resolve(ctx)?;
        self.apply_pending(ctx)?;
        let r = self.robot_index(ctx)?;
        let robot = &ctx.robots[r];
        let offset = ctx.layout.robot(r).start;
        rows.reshape(self.joints.len(), ctx.layout.len());
        for (k, &b) in self.joints.iter().enumerate() {
            let j = &robot.model.joints[b];
            rows.error[k] = self.target[k] - robot.q[j.q_index];
            rows.speed[k] = robot.v[j.v_index];
        }
        let selection = rows.select();
        selection.extend(
            self.joints
                .iter()
                .map(|&b| offset + robot.model.joints[b].v_index),
        );
        Ok(())
    }

    fn reset(&mut self, ctx: &QpContext) -> Result<(), UpdateError> {
        self.resolved = false;
        self.resolve(ctx)
    }
}

crate::bound!(
    /// A joint target (rad or m) before the joint is known: within 1e3 (over a hundred
    /// turns), beyond which it is a unit mistake whatever the joint.
    pub JointTarget = Range::closed(-1e3, 1e3, "rad or m")
);

/// The keys of a `posture` task.
#[derive(Debug, Clone, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct PostureTaskConfig {
    /// The robot whose joints are driven.
    pub robot: String,
    /// The joints driven (default: every actuated joint).
    #[serde(default)]
    pub joints: Option<Vec<String>>,
    /// Convergence stiffness of every joint (damping 2√K).
    #[serde(default = "posture_stiffness")]
    pub stiffness: Num<bounds::Stiffness>,
    /// Task weight.
    #[serde(default = "posture_weight")]
    pub weight: Num<bounds::Weight>,
    /// Target per joint name (default: the posture at the first update); checked against
    /// the joint's limits when the robot is known.
    #[serde(default)]
    pub target: BTreeMap<String, Num<JointTarget>>,
}

/// mc_rtc's posture stiffness.
fn posture_stiffness() -> Num<bounds::Stiffness> {
    Num::constant(1.0)
}

/// mc_rtc's posture weight.
fn posture_weight() -> Num<bounds::Weight> {
    Num::constant(10.0)
}

impl TaskType for PostureTask {
    const TYPE_NAME: &'static str = "posture";
    type Config = PostureTaskConfig;

    fn build(name: &str, c: PostureTaskConfig) -> Result<Self, ConfigError> {
        let mut task = PostureTask::new(name, &c.robot).with_gains(*c.stiffness, *c.weight);
        task.selected = c.joints;
        for (joint, value) in c.target {
            task.set_target(&joint, *value);
            task.configured.push(joint);
        }
        Ok(task)
    }
}

/// Registers this file's types.
pub(crate) fn register(r: &mut crate::plugin::Registrar) {
    r.task::<PostureTask>();
}
