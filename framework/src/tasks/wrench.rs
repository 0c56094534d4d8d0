//! Direct objectives on contact forces: a net contact wrench, and the assistive joint
//! torque a contact force produces on a human (SPEC eq. 5.19).
//!
//! A contact's force variables are generator weights λ ≥ 0: the force the second side
//! applies on the first at point `p_i` is `Σ_k λ_ik g_ik` (see [`crate::contact`]).

use super::common::read_gains;
use crate::config::{ranges, Config, ConfigError, Range};
use crate::contact::ContactState;
use crate::qp::task::{Objective, QpContext, Task, TaskGains, TaskRows, UpdateError};
use nalgebra::{DVector, Vector3, Vector6};

/// Which contact of the controller a force task is about.
#[derive(Clone, Debug, PartialEq)]
pub enum ContactRef {
    /// The contact's index in the controller.
    Index(usize),
    /// The contact's label, `robot::Surface/other::Surface` or `robot::Surface/world`.
    Label(String),
}

/// Finds the contact state a [`ContactRef`] designates.
fn find_contact<'a>(
    ctx: &'a QpContext,
    c: &ContactRef,
    task: &str,
) -> Result<&'a ContactState, UpdateError> {
    match c {
        ContactRef::Index(i) => ctx.contacts.iter().find(|s| s.index == *i).ok_or_else(|| {
            UpdateError::task(
                task,
                format!(
                    "no contact with index {i} (the controller has {})",
                    ctx.contacts.len()
                ),
            )
        }),
        ContactRef::Label(label) => {
            ctx.contacts
                .iter()
                .find(|s| &s.label == label)
                .ok_or_else(|| {
                    let known: Vec<_> = ctx.contacts.iter().map(|s| s.label.as_str()).collect();
                    UpdateError::task(
                        task,
                        format!(
                            "no contact '{label}' (the controller has: {})",
                            known.join(", ")
                        ),
                    )
                })
        }
    }
}

/// Generators per contact point of a contact state, or an error if it has no forces.
fn generators_per_point(s: &ContactState, task: &str) -> Result<usize, UpdateError> {
    if s.generators.is_empty() || s.points.is_empty() {
        return Err(UpdateError::task(
            task,
            format!(
                "contact '{}' has no force variables (declare it with generators > 0)",
                s.label
            ),
        ));
    }
    Ok(s.generators.len() / s.points.len())
}

/// Direct objective on a contact's net wrench: `Σ_i [f_i; (p_i − o) × f_i] = w*`, expressed
/// in the contact (first surface) frame's axes about its origin `o`; `f_i` is the force
/// the second side applies on the first. Weight 1; stiffness does not apply.
#[derive(Clone, Debug)]
pub struct WrenchTask {
    name: String,
    contact: ContactRef,
    target: Vector6<f64>,
    measured: Option<Vector6<f64>>,
    gains: TaskGains,
}

impl WrenchTask {
    /// A wrench objective on `contact` with target `[f; τ]` (contact frame axes).
    pub fn new(name: &str, contact: ContactRef, target: Vector6<f64>) -> Self {
        Self {
            name: name.into(),
            contact,
            target,
            measured: None,
            gains: TaskGains::new(6, 0.0, 1.0),
        }
    }

    /// Sets the weight.
    pub fn with_weight(mut self, weight: f64) -> Self {
        self.gains.weight = weight;
        self
    }

    /// Sets the target wrench `[f; τ]` (contact frame axes).
    pub fn set_target(&mut self, target: Vector6<f64>) {
        self.target = target;
    }

    /// The target wrench.
    pub fn target(&self) -> Vector6<f64> {
        self.target
    }

    /// Feeds the measured (or last solved) net wrench, so that the reported error is
    /// `target − measured`; without it the error reads zero (the task does not see the
    /// solution).
    pub fn set_measured_wrench(&mut self, w: Vector6<f64>) {
        self.measured = Some(w);
    }
}

impl Task for WrenchTask {
    fn name(&self) -> &str {
        &self.name
    }

    fn type_name(&self) -> &'static str {
        "wrench"
    }

    fn dim(&self) -> usize {
        6
    }

    fn gains(&self) -> &TaskGains {
        &self.gains
    }

    fn gains_mut(&mut self) -> &mut TaskGains {
        &mut self.gains
    }

    fn update(&mut self, ctx: &QpContext, rows: &mut TaskRows) -> Result<(), UpdateError> {
        let s = find_contact(ctx, &self.contact, &self.name)?;
        let per_point = generators_per_point(s, &self.name)?;
        rows.reshape(6, ctx.layout.len());
        let rt = s.frame.rotation.transpose();
        let origin = s.frame.translation;
        for (k, g) in s.generators.iter().enumerate() {
            let lever = s.points[k / per_point] - origin;
            let f = rt * g;
            let tau = rt * lever.cross(g);
            let col = s.force_columns.start + k;
            for i in 0..3 {
                rows.jacobian[(i, col)] = f[i];
                rows.jacobian[(i + 3, col)] = tau[i];
            }
        }
        rows.columns = s.force_columns.clone();
        rows.objective = Objective::Direct;
        rows.reference_acceleration.copy_from(&self.target);
        if let Some(m) = self.measured {
            rows.error.copy_from(&(self.target - m));
        }
        Ok(())
    }

    fn reset(&mut self, _ctx: &QpContext) -> Result<(), UpdateError> {
        self.measured = None;
        Ok(())
    }
}

/// Reads `contact` as an index (integer) or a label (string).
fn read_contact(c: &Config) -> Result<ContactRef, ConfigError> {
    match c.get("contact") {
        Some(toml::Value::String(s)) => Ok(ContactRef::Label(s.clone())),
        Some(toml::Value::Integer(_)) => {
            Ok(ContactRef::Index(c.opt_usize("contact")?.unwrap_or(0)))
        }
        Some(v) => Err(c.error(
            "contact",
            format!("expected a contact label or index, found {}", v.type_str()),
        )),
        None => Err(c.error("contact", "missing (a contact label or index)")),
    }
}

/// Builds a wrench task from TOML: `contact` (label or index), `target_wrench` [6]
/// (`[f; τ]`, contact frame, default 0), `weight` (1), `dim_weight` [6].
fn wrench_from_config(name: &str, table: &toml::Table) -> Result<Box<dyn Task>, ConfigError> {
    let c = Config::new(format!("task '{name}'"), table);
    c.check_keys(&[
        "type",
        "contact",
        "target_wrench",
        "weight",
        "dim_weight",
        "completion",
    ])?;
    let target = c
        .opt_finite_array("target_wrench", 6)?
        .map(|w| Vector6::from_column_slice(&w))
        .unwrap_or_else(Vector6::zeros);
    let mut task = WrenchTask::new(name, read_contact(&c)?, target);
    read_gains(&c, &mut task.gains)?;
    Ok(Box::new(task))
}

/// Direct objective `‖τ_a + J_hpᵀ f_rh‖` (SPEC eq. 5.19): the contact force produces the
/// assistive torque τ_a on selected joints of a human.
///
/// `f_rh` is the force the human applies on the robot, so the force on the human is
/// `−f_rh` and the torque it produces is `J_hpᵀ (−f_rh)`; the rows are
/// `J λ = r` with `J = J_hpᵀ ∂f_rh/∂λ` (`= J_hpᵀ G` when the human is the second side of
/// the contact, `−J_hpᵀ G` when it is the first) and `r = −τ_a`. Weight 1.
#[derive(Clone, Debug)]
pub struct AssistiveTorqueTask {
    name: String,
    human: String,
    contact: ContactRef,
    joints: Option<Vec<String>>,
    /// Velocity column of each selected joint, resolved on the first update.
    columns: Vec<usize>,
    /// Target per selected joint; `None` entries are set at resolution (zero).
    torques: Vec<(String, f64)>,
    target: DVector<f64>,
    measured: Option<DVector<f64>>,
    resolved: bool,
    gains: TaskGains,
}

impl AssistiveTorqueTask {
    /// Assistive torques on the joints of `human` through `contact`; every actuated joint
    /// with target 0 unless [`AssistiveTorqueTask::with_joints`] and
    /// [`AssistiveTorqueTask::set_torque`] say otherwise.
    pub fn new(name: &str, human: &str, contact: ContactRef) -> Self {
        Self {
            name: name.into(),
            human: human.into(),
            contact,
            joints: None,
            columns: Vec::new(),
            torques: Vec::new(),
            target: DVector::zeros(0),
            measured: None,
            resolved: false,
            gains: TaskGains::new(0, 0.0, 1.0),
        }
    }

    /// Restricts the rows to these human joints (names), in this order.
    pub fn with_joints(mut self, joints: &[&str]) -> Self {
        self.joints = Some(joints.iter().map(|s| s.to_string()).collect());
        self.resolved = false;
        self
    }

    /// Sets the weight.
    pub fn with_weight(mut self, weight: f64) -> Self {
        self.gains.weight = weight;
        self
    }

    /// Sets the assistive torque of one joint (N m); applied on the next update.
    pub fn set_torque(&mut self, joint: &str, tau: f64) {
        self.torques.push((joint.to_string(), tau));
    }

    /// The target torques of the selected joints, in selection order.
    pub fn target(&self) -> &DVector<f64> {
        &self.target
    }

    /// Feeds the torque the contact currently produces on the selected joints, so that the
    /// reported error is `τ_a − τ`; without it the error reads zero.
    pub fn set_measured_torque(&mut self, tau: DVector<f64>) {
        self.measured = Some(tau);
    }

    fn resolve(&mut self, ctx: &QpContext) -> Result<usize, UpdateError> {
        let h = ctx.robot_index(&self.human).ok_or_else(|| {
            UpdateError::task(&self.name, format!("no robot named '{}'", self.human))
        })?;
        let robot = &ctx.robots[h];
        if !self.resolved {
            let bodies: Vec<usize> = match &self.joints {
                None => (1..robot.model.nbodies())
                    .filter(|&b| robot.is_actuated(b))
                    .collect(),
                Some(names) => names
                    .iter()
                    .map(|n| {
                        let b = robot.joint(n).ok_or_else(|| {
                            UpdateError::task(
                                &self.name,
                                format!("robot '{}' has no joint '{n}'", self.human),
                            )
                        })?;
                        if !robot.is_actuated(b) {
                            return Err(UpdateError::task(
                                &self.name,
                                format!("joint '{n}' has no coordinate of its own"),
                            ));
                        }
                        Ok(b)
                    })
                    .collect::<Result<_, _>>()?,
            };
            self.columns = bodies
                .iter()
                .map(|&b| robot.model.joints[b].v_index)
                .collect();
            self.target = DVector::zeros(bodies.len());
            self.gains = TaskGains {
                weight: self.gains.weight,
                ..TaskGains::new(bodies.len(), 0.0, 1.0)
            };
            self.resolved = true;
        }
        for (name, tau) in std::mem::take(&mut self.torques) {
            let col = robot.joint(&name).map(|b| robot.model.joints[b].v_index);
            let k = col
                .and_then(|c| self.columns.iter().position(|&x| x == c))
                .ok_or_else(|| {
                    UpdateError::task(
                        &self.name,
                        format!("joint '{name}' is not among the task's joints"),
                    )
                })?;
            self.target[k] = tau;
        }
        Ok(h)
    }
}

impl Task for AssistiveTorqueTask {
    fn name(&self) -> &str {
        &self.name
    }

    fn type_name(&self) -> &'static str {
        "assistive_torque"
    }

    fn dim(&self) -> usize {
        self.columns.len()
    }

    fn gains(&self) -> &TaskGains {
        &self.gains
    }

    fn gains_mut(&mut self) -> &mut TaskGains {
        &mut self.gains
    }

    fn update(&mut self, ctx: &QpContext, rows: &mut TaskRows) -> Result<(), UpdateError> {
        let h = self.resolve(ctx)?;
        let s = find_contact(ctx, &self.contact, &self.name)?;
        let per_point = generators_per_point(s, &self.name)?;
        // ∂f_rh/∂λ: +G if the human is the second side (λ g is the human's push on the
        // robot), −G if the human is the first side (λ g is the robot's push on it).
        let (sign, jacs) = match (&s.first_jacobians, &s.second_jacobians) {
            (_, Some((r, j))) if *r == h => (1.0, j),
            (Some((r, j)), _) if *r == h => (-1.0, j),
            _ => {
                return Err(UpdateError::task(
                    &self.name,
                    format!(
                        "contact {} does not involve robot '{}'",
                        s.index, self.human
                    ),
                ))
            }
        };
        let dim = self.columns.len();
        rows.reshape(dim, ctx.layout.len());
        for (k, g) in s.generators.iter().enumerate() {
            let jp = &jacs[k / per_point];
            let col = s.force_columns.start + k;
            for (row, &c) in self.columns.iter().enumerate() {
                let jc = Vector3::new(jp[(0, c)], jp[(1, c)], jp[(2, c)]);
                rows.jacobian[(row, col)] = sign * jc.dot(g);
            }
        }
        rows.columns = s.force_columns.clone();
        rows.objective = Objective::Direct;
        rows.reference_acceleration.copy_from(&(-&self.target));
        if let Some(m) = &self.measured {
            if m.len() == dim {
                rows.error.copy_from(&(&self.target - m));
            }
        }
        Ok(())
    }

    fn reset(&mut self, _ctx: &QpContext) -> Result<(), UpdateError> {
        self.measured = None;
        Ok(())
    }
}

/// Builds an assistive-torque task from TOML: `human` (robot), `contact` (label or index),
/// `joints` (default: every actuated joint of the human), `torques` (table joint → N m,
/// default 0), `weight` (1).
fn assistive_from_config(name: &str, table: &toml::Table) -> Result<Box<dyn Task>, ConfigError> {
    let c = Config::new(format!("task '{name}'"), table);
    c.check_keys(&[
        "type",
        "human",
        "contact",
        "joints",
        "torques",
        "weight",
        "completion",
    ])?;
    let mut task = AssistiveTorqueTask::new(name, c.str("human")?, read_contact(&c)?);
    task.joints = c.opt_string_list("joints")?;
    task.gains.weight = c.f64_in("weight", 1.0, ranges::WEIGHT)?;
    // An assistive torque on a human joint: 1e4 N·m is over thirty times the strongest
    // joint torque a person produces (≈ 300 N·m at the hip), so any larger value is a
    // unit mistake.
    const TORQUE: Range = Range::closed(-1e4, 1e4, "N·m");
    if let Some(t) = c.opt_table("torques")? {
        for key in t.table().keys() {
            task.set_torque(key, t.required_f64_in(key, TORQUE)?);
        }
    }
    Ok(Box::new(task))
}

/// Registers this file's types.
pub(crate) fn register(r: &mut crate::plugin::Registrar) {
    r.task_fn("wrench", wrench_from_config);
    r.task_fn("assistive_torque", assistive_from_config);
}
