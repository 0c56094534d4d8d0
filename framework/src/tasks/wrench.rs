//! Direct objectives on contact forces: a net contact wrench, and the helpers other force
//! objectives (tact-assistance's assistive torque) share: naming a contact, reading it.
//!
//! A contact's force variables are generator weights λ ≥ 0: the force the second side
//! applies on the first at point `p_i` is `Σ_k λ_ik g_ik` (see [`crate::contact`]).

use super::common::read_gains;
use crate::config::{Config, ConfigError};
use crate::contact::ContactState;
use crate::qp::task::{Objective, QpContext, Task, TaskGains, TaskRows, UpdateError};
use nalgebra::Vector6;

/// Which contact of the controller a force task is about.
#[derive(Clone, Debug, PartialEq)]
pub enum ContactRef {
    /// The contact's index in the controller.
    Index(usize),
    /// The contact's label, `robot::Surface/other::Surface` or `robot::Surface/world`.
    Label(String),
}

/// The contact state a [`ContactRef`] designates, or an error naming `task`.
pub fn find_contact<'a>(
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

/// Generators per contact point of a contact state, or an error naming `task` if it has
/// no forces.
pub fn generators_per_point(s: &ContactState, task: &str) -> Result<usize, UpdateError> {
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

/// Reads a task's `contact` key as an index (integer) or a label (string).
pub fn read_contact(c: &Config) -> Result<ContactRef, ConfigError> {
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

/// Registers the wrench task.
pub(crate) fn register(r: &mut crate::plugin::Registrar) {
    r.task_fn("wrench", wrench_from_config);
}
