//! Acceleration and speed bounds of a wheeled mobile base (mc_pepper's
//! `BoundedAccelerationConstr` together with the base's `boundedSpeed`, eq. 4.1e).
//!
//! The base moves through the robot's root joint, whose velocity coordinates are in the
//! base frame:
//!
//! - planar root (Pepper's default): columns `[vx, vy, ωz]` = 0, 1, 2;
//! - free-flyer root: columns `[vx vy vz ωx ωy ωz]` = 0..6; only vx (0), vy (1) and ωz
//!   (5) are bounded, as mc_pepper does; roll, pitch and z are left to whatever keeps the
//!   base on the floor (a sliding contact, or a planar root).
//!
//! For each bounded coordinate with velocity `v`, acceleration limit `a_max` and speed
//! limit `v_max`, the QP acceleration `a` is bounded by
//!
//! ```text
//! |a| ≤ a_max                     (wheel acceleration)
//! |v + a dt| ≤ v_max              (the next velocity, which the controller integrates)
//! ```
//!
//! The yaw rate is bounded so on its own column. The linear part is bounded in one of two
//! ways ([`LinearBound`], manifest key `linear`):
//!
//! - `"norm"` (default): the bounds hold for the norms ‖(v̇x, v̇y)‖ and ‖(vx, vy)‖, as the
//!   wheels and the simulated base limit them: the two intervals above are imposed on the
//!   projections n·a, n·v onto 8 directions n spread over a half turn, with limits scaled
//!   by cos(π/16) so that the 16-sided polygon they cut out lies inside the circle (at
//!   worst 1.9 % below the limit along a polygon vertex). Bounding each axis alone instead
//!   lets a diagonal motion reach √2 times the limit, and a controller that integrates such
//!   a velocity drifts away from a base that cannot follow it.
//! - `"per_axis"`: mc_pepper's bounds on vx and vy separately, as variable bounds.
//!
//! If the base is already faster than `v_max + a_max dt` (a state set from outside), the
//! two cannot both hold; the acceleration bound wins and the base decelerates at `a_max`,
//! which is what the wheels can do.

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};
use tact_framework::config::typed::{bounds, Num};
use tact_framework::config::ConfigError;
use tact_framework::model::RootJoint;
use tact_framework::plugin::ConstraintType;
use tact_framework::qp::constraint::{Constraint, ConstraintRows};
use tact_framework::qp::task::{QpContext, UpdateError};

/// The limits of a mobile base (SI units, base frame).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BaseLimits {
    /// Bound on the linear acceleration (m/s²), see [`LinearBound`]; mc_pepper: 0.3.
    pub max_linear_acceleration: f64,
    /// Bound on |ω̇z| (rad/s²); mc_pepper: 0.75.
    pub max_angular_acceleration: f64,
    /// Bound on the linear speed (m/s), see [`LinearBound`]; mc_pepper: 0.1.
    pub max_linear_speed: f64,
    /// Bound on |ωz| (rad/s); mc_pepper: 0.5.
    pub max_angular_speed: f64,
}

impl Default for BaseLimits {
    /// mc_pepper's limits, from the Pepper module ([`tact_pepper::BASE_LIMITS`]).
    fn default() -> Self {
        let l = tact_pepper::BASE_LIMITS;
        Self {
            max_linear_acceleration: l.max_acceleration,
            max_angular_acceleration: l.max_angular_acceleration,
            max_linear_speed: l.max_speed,
            max_angular_speed: l.max_angular_speed,
        }
    }
}

/// How the linear velocity and acceleration of the base are bounded.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum LinearBound {
    /// On the norms of (vx, vy) and (v̇x, v̇y), by a 16-sided inner polygon.
    #[default]
    Norm,
    /// On vx and vy separately (mc_pepper).
    PerAxis,
}

/// Number of directions, over a half turn, of the polygon approximating the norm bound.
const NORM_DIRECTIONS: usize = 8;

/// Bounds the base acceleration and next-step speed of one robot's mobile root.
#[derive(Clone, Debug)]
pub struct BoundedAccelerationConstraint {
    name: String,
    robot: String,
    /// The limits applied.
    pub limits: BaseLimits,
    /// How the linear part is bounded.
    pub linear: LinearBound,
}

impl BoundedAccelerationConstraint {
    /// mc_pepper's limits on `robot`'s base.
    pub fn new(name: &str, robot: &str) -> Self {
        Self {
            name: name.into(),
            robot: robot.into(),
            limits: BaseLimits::default(),
            linear: LinearBound::default(),
        }
    }

    /// The same constraint with another linear bound.
    pub fn with_linear_bound(mut self, linear: LinearBound) -> Self {
        self.linear = linear;
        self
    }

    /// The same constraint with other limits.
    pub fn with_limits(mut self, limits: BaseLimits) -> Self {
        self.limits = limits;
        self
    }

    /// The robot constrained.
    pub fn robot(&self) -> &str {
        &self.robot
    }

    /// The bounded velocity columns of a root joint, with `true` for angular ones.
    pub fn bounded_columns(root: RootJoint) -> Option<[(usize, bool); 3]> {
        match root {
            RootJoint::Planar => Some([(0, false), (1, false), (2, true)]),
            RootJoint::FreeFlyer => Some([(0, false), (1, false), (5, true)]),
            RootJoint::Fixed => None,
        }
    }
}

/// The acceleration interval `|a| ≤ a_max`, `|v + a dt| ≤ v_max`; when they are disjoint,
/// the point of `[−a_max, a_max]` nearest to the speed-derived interval.
fn acceleration_interval(v: f64, a_max: f64, v_max: f64, dt: f64) -> (f64, f64) {
    let lo = (-a_max).max((-v_max - v) / dt);
    let hi = a_max.min((v_max - v) / dt);
    if lo <= hi {
        (lo, hi)
    } else if v > 0.0 {
        (-a_max, -a_max)
    } else {
        (a_max, a_max)
    }
}

impl Constraint for BoundedAccelerationConstraint {
    tact_framework::constraint_common!();

    fn update(&mut self, ctx: &QpContext, rows: &mut ConstraintRows) -> Result<(), UpdateError> {
        let r = ctx.robot_index(&self.robot).ok_or_else(|| {
            UpdateError::constraint(&self.name, format!("no robot named '{}'", self.robot))
        })?;
        let robot = &ctx.robots[r];
        let columns = Self::bounded_columns(robot.model.root()).ok_or_else(|| {
            UpdateError::constraint(
                &self.name,
                format!(
                    "robot '{}' has a fixed root: there is no mobile base to bound",
                    self.robot
                ),
            )
        })?;
        let offset = ctx.layout.robot(r).start;
        let l = &self.limits;
        for (col, angular) in columns {
            if !angular && self.linear == LinearBound::Norm {
                continue;
            }
            let (a_max, v_max) = if angular {
                (l.max_angular_acceleration, l.max_angular_speed)
            } else {
                (l.max_linear_acceleration, l.max_linear_speed)
            };
            let (lo, hi) = acceleration_interval(robot.v[col], a_max, v_max, ctx.dt);
            rows.bound(offset + col, lo, hi);
        }
        if self.linear == LinearBound::Norm {
            let (cx, cy) = (offset + columns[0].0, offset + columns[1].0);
            let v = [robot.v[columns[0].0], robot.v[columns[1].0]];
            for (n, lo, hi) in norm_rows(v, l, ctx.dt) {
                let row = rows.inequality(lo, hi);
                row[cx] = n[0];
                row[cy] = n[1];
            }
        }
        Ok(())
    }
}

/// The rows `lo ≤ n·a ≤ hi` (direction `n`) that keep ‖a‖ ≤ a_max and ‖v + a dt‖ ≤ v_max
/// for the linear base velocity `v`.
/// One row of the polygon: direction n and the interval of n·a.
type NormRow = ([f64; 2], f64, f64);

/// The rows, in a fixed array (the directions and at most one braking row) so that the
/// step allocates nothing.
fn norm_rows(v: [f64; 2], l: &BaseLimits, dt: f64) -> impl Iterator<Item = NormRow> {
    // Inradius of the 16-gon whose circumradius is the limit.
    let inner = (std::f64::consts::PI / (2 * NORM_DIRECTIONS) as f64).cos();
    let (a_max, v_max) = (
        l.max_linear_acceleration * inner,
        l.max_linear_speed * inner,
    );
    let dirs = (0..NORM_DIRECTIONS).map(|k| {
        let th = std::f64::consts::PI * k as f64 / NORM_DIRECTIONS as f64;
        [th.cos(), th.sin()]
    });
    let dot = |n: [f64; 2], x: [f64; 2]| n[0] * x[0] + n[1] * x[1];
    let reachable = dirs.clone().all(|n| dot(n, v).abs() <= v_max + a_max * dt);
    let mut out = [([0.0; 2], 0.0, 0.0); NORM_DIRECTIONS + 1];
    for (slot, n) in out.iter_mut().zip(dirs) {
        let (lo, hi) = if reachable {
            acceleration_interval(dot(n, v), a_max, v_max, dt)
        } else {
            (-a_max, a_max)
        };
        *slot = (n, lo, hi);
    }
    let mut len = NORM_DIRECTIONS;
    if !reachable {
        // Too fast to be back inside in one step (a state set from outside): brake along the
        // velocity. a = −a_max v̂ meets every row, so the set stays feasible.
        let speed = v[0].hypot(v[1]);
        let u = [v[0] / speed, v[1] / speed];
        let decel = a_max.min((speed - v_max) / dt);
        out[len] = (u, -a_max, -decel);
        len += 1;
    }
    out.into_iter().take(len)
}

/// The `bounded_base_acceleration` constraint's table.
#[derive(Debug, Clone, Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct BoundedAccelerationConstraintConfig {
    /// The robot whose mobile base is bounded.
    pub robot: String,
    /// How the linear part is bounded: on the norm of (vx, vy) or on each axis.
    #[serde(default)]
    pub linear: LinearBoundConfig,
    /// Bound on the linear acceleration (m/s²).
    #[serde(default = "default_linear_acceleration")]
    pub max_linear_acceleration: Num<bounds::Acceleration>,
    /// Bound on the yaw acceleration (rad/s²).
    #[serde(default = "default_angular_acceleration")]
    pub max_angular_acceleration: Num<bounds::Acceleration>,
    /// Bound on the linear speed (m/s).
    #[serde(default = "default_linear_speed")]
    pub max_linear_speed: Num<bounds::Speed>,
    /// Bound on the yaw rate (rad/s).
    #[serde(default = "default_angular_speed")]
    pub max_angular_speed: Num<bounds::Speed>,
}

/// How the linear velocity and acceleration of the base are bounded, as written in TOML.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Deserialize, Serialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum LinearBoundConfig {
    /// On the norms of (vx, vy) and (v̇x, v̇y).
    #[default]
    Norm,
    /// On vx and vy separately (mc_pepper).
    PerAxis,
}

impl From<LinearBoundConfig> for LinearBound {
    fn from(l: LinearBoundConfig) -> Self {
        match l {
            LinearBoundConfig::Norm => LinearBound::Norm,
            LinearBoundConfig::PerAxis => LinearBound::PerAxis,
        }
    }
}

/// A state's `base_limits` table: the four limits of `bounded_base_acceleration`,
/// mc_pepper's values by default.
#[derive(Debug, Clone, Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct BaseLimitsConfig {
    /// Bound on the linear acceleration (m/s²).
    #[serde(default = "default_linear_acceleration")]
    pub max_linear_acceleration: Num<bounds::Acceleration>,
    /// Bound on the yaw acceleration (rad/s²).
    #[serde(default = "default_angular_acceleration")]
    pub max_angular_acceleration: Num<bounds::Acceleration>,
    /// Bound on the linear speed (m/s).
    #[serde(default = "default_linear_speed")]
    pub max_linear_speed: Num<bounds::Speed>,
    /// Bound on the yaw rate (rad/s).
    #[serde(default = "default_angular_speed")]
    pub max_angular_speed: Num<bounds::Speed>,
}

fn default_linear_acceleration() -> Num<bounds::Acceleration> {
    Num::constant(BaseLimits::default().max_linear_acceleration)
}
fn default_angular_acceleration() -> Num<bounds::Acceleration> {
    Num::constant(BaseLimits::default().max_angular_acceleration)
}
fn default_linear_speed() -> Num<bounds::Speed> {
    Num::constant(BaseLimits::default().max_linear_speed)
}
fn default_angular_speed() -> Num<bounds::Speed> {
    Num::constant(BaseLimits::default().max_angular_speed)
}

impl Default for BaseLimitsConfig {
    fn default() -> Self {
        Self {
            max_linear_acceleration: default_linear_acceleration(),
            max_angular_acceleration: default_angular_acceleration(),
            max_linear_speed: default_linear_speed(),
            max_angular_speed: default_angular_speed(),
        }
    }
}

impl From<&BaseLimitsConfig> for BaseLimits {
    fn from(c: &BaseLimitsConfig) -> Self {
        Self {
            max_linear_acceleration: c.max_linear_acceleration.get(),
            max_angular_acceleration: c.max_angular_acceleration.get(),
            max_linear_speed: c.max_linear_speed.get(),
            max_angular_speed: c.max_angular_speed.get(),
        }
    }
}

impl ConstraintType for BoundedAccelerationConstraint {
    const TYPE_NAME: &'static str = "bounded_base_acceleration";
    type Config = BoundedAccelerationConstraintConfig;

    fn build(name: &str, c: BoundedAccelerationConstraintConfig) -> Result<Self, ConfigError> {
        Ok(BoundedAccelerationConstraint::new(name, &c.robot)
            .with_limits(BaseLimits {
                max_linear_acceleration: c.max_linear_acceleration.get(),
                max_angular_acceleration: c.max_angular_acceleration.get(),
                max_linear_speed: c.max_linear_speed.get(),
                max_angular_speed: c.max_angular_speed.get(),
            })
            .with_linear_bound(c.linear.into()))
    }
}

/// Registers this file's types.
pub(crate) fn register(r: &mut tact_framework::plugin::Registrar) {
    r.constraint::<BoundedAccelerationConstraint>();
}

#[cfg(test)]
mod tests {
    use super::*;
    use tact_framework::config::typed;

    /// What the registered factory does: the typed read, then `build`.
    fn from_config(name: &str, table: &toml::Table) -> Result<Box<dyn Constraint>, ConfigError> {
        let c = typed::read(&format!("constraint '{name}'"), table)?;
        Ok(Box::new(BoundedAccelerationConstraint::build(name, c)?))
    }

    #[test]
    fn interval_combines_acceleration_and_next_speed() {
        let dt = 0.01;
        // At rest: the acceleration bound is the tighter one.
        assert_eq!(acceleration_interval(0.0, 0.3, 0.1, dt), (-0.3, 0.3));
        // Near the speed limit the next velocity caps the acceleration.
        let (lo, hi) = acceleration_interval(0.099, 0.3, 0.1, dt);
        assert_eq!(lo, -0.3);
        assert!((hi - 0.1).abs() < 1e-12, "{hi}");
        // Too fast to recover in one step: brake at the full acceleration.
        assert_eq!(acceleration_interval(0.2, 0.3, 0.1, dt), (-0.3, -0.3));
        assert_eq!(acceleration_interval(-0.2, 0.3, 0.1, dt), (0.3, 0.3));
    }

    #[test]
    fn config_reads_limits() {
        let t: toml::Table = toml::from_str(
            "robot = \"pepper\"\nmax_linear_speed = 0.2\nmax_angular_acceleration = 1",
        )
        .unwrap();
        let c = from_config("base", &t).unwrap();
        let c = c.downcast_ref::<BoundedAccelerationConstraint>().unwrap();
        assert_eq!(c.limits.max_linear_speed, 0.2);
        assert_eq!(c.limits.max_angular_acceleration, 1.0);
        assert_eq!(c.limits.max_linear_acceleration, 0.3);
        assert_eq!(c.linear, LinearBound::Norm);
        let t: toml::Table = toml::from_str("robot = \"p\"\nlinear = \"per_axis\"").unwrap();
        let c = from_config("base", &t).unwrap();
        let c = c.downcast_ref::<BoundedAccelerationConstraint>().unwrap();
        assert_eq!(c.linear, LinearBound::PerAxis);
        let t: toml::Table = toml::from_str("robot = \"p\"\nlinear = \"diagonal\"").unwrap();
        assert_eq!(from_config("base", &t).err().unwrap().key, "linear");
        let t: toml::Table = toml::from_str("robot = \"p\"\nmax_linear_speed = -1").unwrap();
        assert_eq!(
            from_config("base", &t).err().unwrap().key,
            "max_linear_speed"
        );
        // A zero limit forbids every motion of the base; 1e5 m/s² is above the 1e4 cap.
        for (text, key) in [
            ("max_angular_speed = 0", "max_angular_speed"),
            ("max_linear_acceleration = 1e5", "max_linear_acceleration"),
        ] {
            let t: toml::Table = toml::from_str(&format!("robot = \"p\"\n{text}")).unwrap();
            assert_eq!(from_config("base", &t).err().unwrap().key, key, "{text}");
        }
        // A misspelt limit was refused before too; now with the closest key as a hint.
        let t: toml::Table = toml::from_str("robot = \"p\"\nmax_linear_sped = 1").unwrap();
        let e = from_config("base", &t).err().unwrap();
        assert!(
            e.message.contains("did you mean `max_linear_speed`?"),
            "{e}"
        );
    }

    #[test]
    fn defaults_pass_their_own_ranges() {
        // Defaults written in code skip `Num::new`; parsing the smallest tables checks them.
        let t: toml::Table = toml::from_str("robot = \"p\"").unwrap();
        typed::check_default::<BoundedAccelerationConstraintConfig>(&t).unwrap();
        let l: BaseLimitsConfig = typed::check_default(&toml::Table::new()).unwrap();
        assert_eq!(BaseLimits::from(&l), BaseLimits::default());
    }
}
