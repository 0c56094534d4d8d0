//! The centre of mass relative to a body, in world-aligned axes (mc_pepper's
//! `CoMRelativeBodyTask`).
//!
//! With `c` the robot's centre of mass and `p` the origin of `body`, both in the world:
//!
//! ```text
//! x = c − p                      (world axes; no rotation into the body frame)
//! e = target − x
//! ẋ = (J_com − J_body,lin) q̇
//! J̇q̇ = J̇_com q̇ − J̇_body,lin q̇
//! ```
//!
//! Sign convention: mc_pepper's code is inconsistent here (its actual value is `p − c`, its
//! error `c − p − target`, its constructor's initial target `p − c` and its `reset()`
//! `p + c`). We define the target as the CoM *minus* the body origin, so `target = [0.1,
//! 0, 0]` puts the CoM 10 cm ahead of the body along world x, and `reset` sets the target
//! to the current `c − p`, giving a zero error.

use nalgebra::{DMatrix, DVector, Vector3};
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};
use tact_framework::config::typed::{bounds, Bound, Num};
use tact_framework::config::ConfigError;
use tact_framework::plugin::TaskType;
use tact_framework::qp::task::{QpContext, Task, TaskGains, TaskRows, UpdateError};
use tact_framework::robot::Robot;
use tact_framework::spatial::Transform;

/// Holds `c − p_body` (world axes) at a target; mc_pepper keeps the CoM xy above the base.
#[derive(Clone, Debug)]
pub struct CoMRelativeBodyTask {
    name: String,
    robot: String,
    body: String,
    target: Vector3<f64>,
    gains: TaskGains,
    /// 6 × nv frame Jacobian of the body, kept between steps to avoid an allocation.
    body_jacobian: DMatrix<f64>,
}

/// The CoM relative to frame `frame` of `robot`, `c − p_frame` in world axes (needs fresh
/// kinematics).
pub fn relative_com(robot: &Robot, frame: usize) -> Vector3<f64> {
    robot.com() - robot.frame_pose(frame).translation
}

impl CoMRelativeBodyTask {
    /// The task on `robot` relative to `base_link`, target zero (CoM above the base
    /// origin), mc_pepper's gains: stiffness 3, weight 1e4, dimension weights `[1, 1, 0]`.
    pub fn new(name: &str, robot: &str) -> Self {
        let mut gains = TaskGains::new(3, 3.0, 1e4);
        gains.dim_weight = DVector::from_column_slice(&[1.0, 1.0, 0.0]);
        Self {
            name: name.into(),
            robot: robot.into(),
            body: "base_link".into(),
            target: Vector3::zeros(),
            gains,
            body_jacobian: DMatrix::zeros(6, 0),
        }
    }

    /// Makes the CoM relative to `body` (a frame/link name of the robot).
    pub fn with_body(mut self, body: &str) -> Self {
        self.body = body.into();
        self
    }

    /// Sets the target `c − p_body` (world axes, m).
    pub fn with_target(mut self, target: Vector3<f64>) -> Self {
        self.target = target;
        self
    }

    /// Sets a uniform stiffness (damping 2√K) and the weight.
    pub fn with_gains(mut self, stiffness: f64, weight: f64) -> Self {
        self.gains.set_stiffness(stiffness);
        self.gains.weight = weight;
        self
    }

    /// Sets the per-dimension weights (0 frees a world axis; `[1, 1, 0]` leaves z free).
    pub fn with_dim_weight(mut self, w: Vector3<f64>) -> Self {
        self.gains.dim_weight = DVector::from_column_slice(w.as_slice());
        self
    }

    /// The robot this task acts on.
    pub fn robot(&self) -> &str {
        &self.robot
    }

    /// The body the CoM is expressed relative to.
    pub fn body(&self) -> &str {
        &self.body
    }

    /// The target `c − p_body` (world axes, m).
    pub fn target(&self) -> Vector3<f64> {
        self.target
    }

    /// Sets the target `c − p_body` (world axes, m).
    pub fn set_target(&mut self, target: Vector3<f64>) {
        self.target = target;
    }

    fn resolve<'c>(&self, ctx: &'c QpContext) -> Result<(usize, &'c Robot, usize), UpdateError> {
        let r = ctx.robot_index(&self.robot).ok_or_else(|| {
            UpdateError::task(&self.name, format!("no robot named '{}'", self.robot))
        })?;
        let robot = &ctx.robots[r];
        let frame = robot.frame(&self.body).ok_or_else(|| {
            UpdateError::task(
                &self.name,
                format!(
                    "robot '{}' has no body or frame '{}'",
                    self.robot, self.body
                ),
            )
        })?;
        Ok((r, robot, frame))
    }
}

/// `J̇_com q̇`: the mass-weighted classical acceleration (q̈ = 0) of every body's centre of
/// mass, from the body twists and bias accelerations the kinematics left in `robot.data`.
fn com_bias_acceleration(robot: &Robot) -> Vector3<f64> {
    let model = &robot.model;
    let data = &robot.data;
    let mut sum = Vector3::zeros();
    let mut mass = 0.0;
    for (b, inertia) in model.inertias.iter().enumerate() {
        if inertia.mass == 0.0 {
            continue;
        }
        let (v, a) = (&data.v[b], &data.a[b]);
        let c = &inertia.com;
        // Body-frame twist and acceleration: a_c = a + α × c + ω × (v + ω × c).
        let v_c = v.linear + v.angular.cross(c);
        let a_c = a.linear + a.angular.cross(c) + v.angular.cross(&v_c);
        sum += (data.o_mi[b].rotation * a_c) * inertia.mass;
        mass += inertia.mass;
    }
    if mass > 0.0 {
        sum / mass
    } else {
        sum
    }
}

impl Task for CoMRelativeBodyTask {
    tact_framework::task_common!();

    fn dim(&self) -> usize {
        3
    }

    fn update(&mut self, ctx: &QpContext, rows: &mut TaskRows) -> Result<(), UpdateError> {
        let (r, robot, frame) = self.resolve(ctx)?;
        let nv = robot.model.nv;
        let cols = ctx.layout.robot(r);
        if self.body_jacobian.ncols() != nv {
            self.body_jacobian = DMatrix::zeros(6, nv);
        }
        let origin = Transform::identity();
        robot.point_jacobian(frame, &origin, &mut self.body_jacobian);
        let j_com = robot.com_jacobian();
        let x = relative_com(robot, frame);
        let body_bias = robot.point_bias_acceleration(frame, &origin);
        let bias = com_bias_acceleration(robot) - body_bias.fixed_rows::<3>(0);
        for i in 0..3 {
            let mut speed = 0.0;
            for k in 0..nv {
                let jik = j_com[(i, k)] - self.body_jacobian[(i, k)];
                rows.jacobian[(i, cols.start + k)] = jik;
                speed += jik * robot.v[k];
            }
            rows.error[i] = self.target[i] - x[i];
            rows.speed[i] = speed;
            rows.bias[i] = bias[i];
        }
        rows.columns = cols;
        Ok(())
    }

    fn reset(&mut self, ctx: &QpContext) -> Result<(), UpdateError> {
        let (_, robot, frame) = self.resolve(ctx)?;
        if !robot.kinematics_fresh() {
            return Err(UpdateError::task(
                &self.name,
                format!(
                    "robot '{}' kinematics are stale; reset during an update",
                    self.robot
                ),
            ));
        }
        self.target = relative_com(robot, frame);
        Ok(())
    }
}

/// The `com_relative_body` task's table.
#[derive(Debug, Clone, Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct CoMRelativeBodyTaskConfig {
    /// The robot whose centre of mass is held.
    pub robot: String,
    /// The frame or link the CoM is expressed relative to.
    #[serde(default = "default_body")]
    pub body: String,
    /// The target `c − p_body` in world axes (m).
    #[serde(default = "default_target")]
    pub target: [Num<bounds::Finite>; 3],
    /// Stiffness K (1/s²): one number, or one per world axis; damping defaults to 2√K.
    #[serde(default = "default_stiffness")]
    pub stiffness: PerAxis<bounds::Stiffness>,
    /// Damping D (1/s): one number, or one per world axis (default 2√K).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub damping: Option<PerAxis<bounds::Damping>>,
    /// Task weight (no unit).
    #[serde(default = "default_weight")]
    pub weight: Num<bounds::Weight>,
    /// Per-axis weights (no unit): one number, or one per world axis; 0 frees an axis.
    #[serde(default = "default_dim_weight")]
    pub dim_weight: PerAxis<bounds::Weight>,
}

fn default_body() -> String {
    "base_link".into()
}
fn default_target() -> [Num<bounds::Finite>; 3] {
    [Num::constant(0.0); 3]
}
fn default_stiffness() -> PerAxis<bounds::Stiffness> {
    PerAxis::All(Num::constant(3.0))
}
fn default_weight() -> Num<bounds::Weight> {
    Num::constant(1e4)
}
fn default_dim_weight() -> PerAxis<bounds::Weight> {
    PerAxis::Each([Num::constant(1.0), Num::constant(1.0), Num::constant(0.0)])
}

/// One number for the three world axes, or one number per axis (`[x, y, z]`).
#[derive(Debug, Clone, Copy)]
pub enum PerAxis<B: Bound> {
    /// The same value on every axis.
    All(Num<B>),
    /// One value per axis.
    Each([Num<B>; 3]),
}

impl<B: Bound> PerAxis<B> {
    /// The three values.
    pub fn values(&self) -> Vector3<f64> {
        match self {
            PerAxis::All(v) => Vector3::repeat(**v),
            PerAxis::Each(v) => Vector3::new(*v[0], *v[1], *v[2]),
        }
    }
}

impl<'de, B: Bound> Deserialize<'de> for PerAxis<B> {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct Visit<B>(std::marker::PhantomData<B>);
        impl<'de, B: Bound> serde::de::Visitor<'de> for Visit<B> {
            type Value = PerAxis<B>;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                write!(f, "a number or an array of 3 numbers")
            }
            fn visit_f64<E: serde::de::Error>(self, v: f64) -> Result<Self::Value, E> {
                Num::new(v).map(PerAxis::All).map_err(E::custom)
            }
            fn visit_i64<E: serde::de::Error>(self, v: i64) -> Result<Self::Value, E> {
                self.visit_f64(v as f64)
            }
            fn visit_u64<E: serde::de::Error>(self, v: u64) -> Result<Self::Value, E> {
                self.visit_f64(v as f64)
            }
            fn visit_seq<A: serde::de::SeqAccess<'de>>(
                self,
                mut seq: A,
            ) -> Result<Self::Value, A::Error> {
                let mut read = |i: usize| -> Result<Num<B>, A::Error> {
                    seq.next_element()?
                        .ok_or_else(|| serde::de::Error::invalid_length(i, &self))
                };
                let out = [read(0)?, read(1)?, read(2)?];
                if seq.next_element::<serde::de::IgnoredAny>()?.is_some() {
                    return Err(serde::de::Error::invalid_length(4, &self));
                }
                Ok(PerAxis::Each(out))
            }
        }
        d.deserialize_any(Visit(std::marker::PhantomData))
    }
}

impl<B: Bound> Serialize for PerAxis<B> {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self {
            PerAxis::All(v) => v.serialize(s),
            PerAxis::Each(v) => v.serialize(s),
        }
    }
}

impl<B: Bound> JsonSchema for PerAxis<B> {
    fn schema_name() -> std::borrow::Cow<'static, str> {
        "PerAxis".into()
    }

    fn inline_schema() -> bool {
        true
    }

    fn json_schema(g: &mut schemars::SchemaGenerator) -> schemars::Schema {
        let one = Num::<B>::json_schema(g);
        let mut s = schemars::json_schema!({
            "anyOf": [one, { "type": "array", "items": one, "minItems": 3, "maxItems": 3 }]
        });
        // The unit and range hold for every value, however many are given.
        for key in ["unit", "minimum", "exclusiveMinimum", "maximum"] {
            if let Some(v) = one.get(key) {
                s.insert(key.into(), v.clone());
            }
        }
        s
    }
}

impl TaskType for CoMRelativeBodyTask {
    const TYPE_NAME: &'static str = "com_relative_body";
    type Config = CoMRelativeBodyTaskConfig;

    fn build(name: &str, c: CoMRelativeBodyTaskConfig) -> Result<Self, ConfigError> {
        let mut task = CoMRelativeBodyTask::new(name, &c.robot)
            .with_body(&c.body)
            .with_target(Vector3::new(
                c.target[0].get(),
                c.target[1].get(),
                c.target[2].get(),
            ))
            .with_dim_weight(c.dim_weight.values());
        let k = c.stiffness.values();
        let g = &mut task.gains;
        g.stiffness = DVector::from_column_slice(k.as_slice());
        g.damping = match &c.damping {
            Some(d) => DVector::from_column_slice(d.values().as_slice()),
            None => g.stiffness.map(|x| 2.0 * x.sqrt()),
        };
        g.weight = c.weight.get();
        Ok(task)
    }
}

/// Registers this file's types.
pub(crate) fn register(r: &mut tact_framework::plugin::Registrar) {
    r.task::<CoMRelativeBodyTask>();
}

#[cfg(test)]
mod tests {
    use super::*;
    use tact_framework::config::typed;

    fn table(s: &str) -> toml::Table {
        toml::from_str(s).unwrap()
    }

    /// What the registered factory does: the typed read, then `build`.
    fn from_config(name: &str, table: &toml::Table) -> Result<Box<dyn Task>, ConfigError> {
        let c = typed::read(&format!("task '{name}'"), table)?;
        Ok(Box::new(CoMRelativeBodyTask::build(name, c)?))
    }

    #[test]
    fn config_defaults_are_mc_pepper_s() {
        let t = from_config("com", &table("robot = \"pepper\"")).unwrap();
        let t = t.downcast_ref::<CoMRelativeBodyTask>().unwrap();
        assert_eq!(t.body(), "base_link");
        assert_eq!(t.target(), Vector3::zeros());
        assert_eq!(t.gains().weight, 1e4);
        assert_eq!(t.gains().stiffness.as_slice(), &[3.0; 3]);
        assert!((t.gains().damping[0] - 2.0 * 3f64.sqrt()).abs() < 1e-15);
        assert_eq!(t.gains().dim_weight.as_slice(), &[1.0, 1.0, 0.0]);
    }

    #[test]
    fn config_reads_every_key_and_rejects_bad_ones() {
        let t = from_config(
            "com",
            &table(
                "robot = \"pepper\"\nbody = \"Tibia\"\ntarget = [0.01, 0, 0.5]\n\
                 stiffness = [1, 2, 3]\nweight = 100\ndim_weight = 1",
            ),
        )
        .unwrap();
        let t = t.downcast_ref::<CoMRelativeBodyTask>().unwrap();
        assert_eq!(t.body(), "Tibia");
        assert_eq!(t.target(), Vector3::new(0.01, 0.0, 0.5));
        assert_eq!(t.gains().stiffness.as_slice(), &[1.0, 2.0, 3.0]);
        assert_eq!(t.gains().dim_weight.as_slice(), &[1.0; 3]);
        let e = from_config("com", &table("robot = \"p\"\ntarget = [1, 2]"))
            .err()
            .unwrap();
        assert_eq!(e.key, "target");
        let e = from_config("com", &table("robot = \"p\"\ntargte = [1, 2, 3]"))
            .err()
            .unwrap();
        assert!(e.to_string().contains("did you mean `target`"), "{e}");
        let e = from_config("com", &table("robot = \"p\"\nstiffness = -1"))
            .err()
            .unwrap();
        assert_eq!(e.key, "stiffness");
        // The framework's gain ranges apply: 1e18 is above the 1e6 1/s² stiffness cap,
        // 1e9 above the 1e8 weight cap.
        let e = from_config("com", &table("robot = \"p\"\nstiffness = 1e18"))
            .err()
            .unwrap();
        assert_eq!(e.key, "stiffness");
        assert!(e.message.contains("[0, 1e6] 1/s²"), "{e}");
        let e = from_config("com", &table("robot = \"p\"\ndim_weight = [1, 1e9, 0]"))
            .err()
            .unwrap();
        assert_eq!(e.key, "dim_weight[1]");
        assert!(from_config("com", &table("body = \"base_link\"")).is_err());
    }

    #[test]
    fn defaults_pass_their_own_ranges() {
        // Defaults written in code skip `Num::new`; parsing the smallest table checks them.
        let c: CoMRelativeBodyTaskConfig =
            typed::check_default(&table("robot = \"pepper\"")).unwrap();
        assert_eq!(c.dim_weight.values(), Vector3::new(1.0, 1.0, 0.0));
        let keys = typed::keys(&typed::schema_for::<CoMRelativeBodyTaskConfig>());
        let stiffness = keys.iter().find(|k| k.key == "stiffness").unwrap();
        assert_eq!(stiffness.unit, "1/s²", "{stiffness:?}");
    }
}
