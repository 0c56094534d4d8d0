//! Direct objectives on contact forces: a net contact wrench, and the helpers other force
//! objectives (tact-assistance's assistive torque) share: naming a contact, reading it.
//!
//! A contact's force variables are generator weights λ ≥ 0: the force the second side
//! applies on the first at point `p_i` is `Σ_k λ_ik g_ik` (see [`crate::contact`]).

use schemars::JsonSchema;
use serde::{Deserialize, Deserializer};

use crate::config::typed::{bounds, Num};
use crate::config::ConfigError;
use crate::contact::ContactState;
use crate::plugin::TaskType;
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
    crate::task_common!();

    fn dim(&self) -> usize {
        6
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

/// `contact = "robot::Surface/other::Surface"` (a label) or `contact = 2` (an index).
impl<'de> Deserialize<'de> for ContactRef {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct Visit;
        impl serde::de::Visitor<'_> for Visit {
            type Value = ContactRef;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a contact label or index")
            }
            fn visit_str<E: serde::de::Error>(self, v: &str) -> Result<ContactRef, E> {
                Ok(ContactRef::Label(v.into()))
            }
            fn visit_u64<E: serde::de::Error>(self, v: u64) -> Result<ContactRef, E> {
                Ok(ContactRef::Index(v as usize))
            }
            fn visit_i64<E: serde::de::Error>(self, v: i64) -> Result<ContactRef, E> {
                usize::try_from(v)
                    .map(ContactRef::Index)
                    .map_err(|_| E::custom(format!("a contact index is ≥ 0, found {v}")))
            }
        }
        d.deserialize_any(Visit)
    }
}

impl JsonSchema for ContactRef {
    fn schema_name() -> std::borrow::Cow<'static, str> {
        "ContactRef".into()
    }

    fn inline_schema() -> bool {
        true
    }

    fn json_schema(_: &mut schemars::SchemaGenerator) -> schemars::Schema {
        schemars::json_schema!({
            "anyOf": [{ "type": "string" }, { "type": "integer", "minimum": 0 }]
        })
    }
}

/// The keys of a `wrench` task (a direct objective: no stiffness or damping).
#[derive(Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct WrenchTaskConfig {
    /// The contact: its label (`robot::Surface/other::Surface`) or index.
    pub contact: ContactRef,
    /// Target wrench [f; τ] in the contact frame (N, N·m; default 0).
    #[serde(default)]
    pub target_wrench: Option<[Num<bounds::Finite>; 6]>,
    /// Weight of the task against the others.
    #[serde(default = "wrench_weight")]
    pub weight: Num<bounds::Weight>,
    /// Weight of each of the 6 components (default 1 each).
    #[serde(default)]
    pub dim_weight: Option<[Num<bounds::Weight>; 6]>,
}

/// A force objective counts as much as one unit of acceleration error by default.
fn wrench_weight() -> Num<bounds::Weight> {
    Num::constant(1.0)
}

impl TaskType for WrenchTask {
    const TYPE_NAME: &'static str = "wrench";
    type Config = WrenchTaskConfig;

    fn build(name: &str, c: WrenchTaskConfig) -> Result<Self, ConfigError> {
        let target = c
            .target_wrench
            .map(|w| Vector6::from_iterator(w.iter().map(|x| x.get())))
            .unwrap_or_else(Vector6::zeros);
        let mut task = WrenchTask::new(name, c.contact, target);
        task.gains.weight = c.weight.get();
        if let Some(w) = c.dim_weight {
            task.gains.dim_weight = nalgebra::DVector::from_iterator(6, w.iter().map(|x| x.get()));
        }
        Ok(task)
    }
}

/// Registers the wrench task.
pub(crate) fn register(r: &mut crate::plugin::Registrar) {
    r.task::<WrenchTask>();
}
