//! Joint position and velocity limits as bounds on the joint accelerations.
//!
//! Position limits use a velocity damper (mc_rtc's `DamperJointLimitsConstr`): inside an
//! interaction distance `d_i` of a limit the velocity towards it is bounded by
//! `ξ (d − d_s)/(d_i − d_s)`, which reaches zero at the security distance `d_s`; and a hard
//! bound keeps the next integrated position (`q + v dt + ½ a dt²`) inside the limits, so a
//! limit is never crossed whatever the tasks ask. Velocity limits bound the next velocity.

use schemars::JsonSchema;
use serde::Deserialize;

use crate::config::typed::Num;
use crate::config::{ConfigError, Range};
use crate::plugin::ConstraintType;
use crate::qp::constraint::{Constraint, ConstraintRows};
use crate::qp::task::{QpContext, UpdateError};

/// Damper parameters, as fractions of each joint's range (mc_rtc: 0.1, 0.01, 0.5).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VelocityDamper {
    /// Interaction distance as a fraction of the range.
    pub interaction: f64,
    /// Security distance as a fraction of the range.
    pub security: f64,
    /// Damping offset added when a joint enters the interaction zone (rad/s).
    pub offset: f64,
}

impl Default for VelocityDamper {
    fn default() -> Self {
        Self {
            interaction: 0.1,
            security: 0.01,
            offset: 0.5,
        }
    }
}

/// Position (damped) and velocity limits of every actuated joint of one robot.
#[derive(Clone, Debug)]
pub struct JointLimitsConstraint {
    name: String,
    robot: String,
    /// Damper parameters.
    pub damper: VelocityDamper,
    /// Fraction of the URDF velocity limit the controller may use (mc_rtc advises 0.5).
    pub velocity_fraction: f64,
    /// Damping ξ fixed when a joint entered a zone: (lower, upper) per body, 0 when outside.
    xi: Vec<(f64, f64)>,
}

impl JointLimitsConstraint {
    /// Limits of every actuated joint of `robot`.
    pub fn new(name: &str, robot: &str) -> Self {
        Self {
            name: name.into(),
            robot: robot.into(),
            damper: VelocityDamper::default(),
            velocity_fraction: 1.0,
            xi: Vec::new(),
        }
    }

    /// The robot constrained.
    pub fn robot(&self) -> &str {
        &self.robot
    }
}

impl Constraint for JointLimitsConstraint {
    crate::constraint_common!();

    fn update(&mut self, ctx: &QpContext, rows: &mut ConstraintRows) -> Result<(), UpdateError> {
        let r = ctx.robot_index(&self.robot).ok_or_else(|| {
            UpdateError::constraint(&self.name, format!("no robot named '{}'", self.robot))
        })?;
        let robot = &ctx.robots[r];
        let offset = ctx.layout.robot(r).start;
        let dt = ctx.dt;
        if self.xi.len() != robot.model.nbodies() {
            self.xi = vec![(0.0, 0.0); robot.model.nbodies()];
        }
        for (b, j) in robot.model.joints.iter().enumerate() {
            if !robot.is_actuated(b) {
                continue;
            }
            let (q, v) = (robot.q[j.q_index], robot.v[j.v_index]);
            // Three intervals on the acceleration, from the softest to the hardest.
            let vmax = j.velocity_limit * self.velocity_fraction;
            let velocity = if vmax.is_finite() {
                ((-vmax - v) / dt, (vmax - v) / dt)
            } else {
                (f64::NEG_INFINITY, f64::INFINITY)
            };
            let mut damper = (f64::NEG_INFINITY, f64::INFINITY);
            let mut position = (f64::NEG_INFINITY, f64::INFINITY);
            if j.lower.is_finite() && j.upper.is_finite() {
                let range = j.upper - j.lower;
                let di = self.damper.interaction * range;
                let ds = self.damper.security * range;
                let xi_offset = self.damper.offset;
                let (xl, xu) = &mut self.xi[b];
                // ξ is fixed on entering the zone from the approach speed, so that the
                // bound starts where the joint is; a joint that jumps straight past the
                // security distance (fast joints at a long period) only gets the offset.
                let entering_xi = |d: f64, approach: f64| {
                    let xi = if d - ds > 0.05 * (di - ds) {
                        ((di - ds) / (d - ds) * approach.max(0.0)) + xi_offset
                    } else {
                        xi_offset
                    };
                    if vmax.is_finite() {
                        xi.min(vmax)
                    } else {
                        xi
                    }
                };
                let d = q - j.lower;
                if d < di {
                    if *xl == 0.0 {
                        *xl = entering_xi(d, -v);
                    }
                    let vmin = -*xl * (d - ds) / (di - ds);
                    damper.0 = (vmin - v) / dt;
                } else {
                    *xl = 0.0;
                }
                let d = j.upper - q;
                if d < di {
                    if *xu == 0.0 {
                        *xu = entering_xi(d, v);
                    }
                    let vmax_d = *xu * (d - ds) / (di - ds);
                    damper.1 = (vmax_d - v) / dt;
                } else {
                    *xu = 0.0;
                }
                // Hard bound: the next integrated position stays inside the limits.
                let h = 0.5 * dt * dt;
                position = ((j.lower - q - v * dt) / h, (j.upper - q - v * dt) / h);
            }
            let meet = |a: (f64, f64), b: (f64, f64)| (a.0.max(b.0), a.1.min(b.1));
            let all = meet(meet(velocity, damper), position);
            let (lo, hi) = if all.0 <= all.1 {
                all
            } else {
                // Drop the damper first, then the velocity limit: the position bound always
                // admits an acceleration and is never given up.
                let vp = meet(velocity, position);
                if vp.0 <= vp.1 {
                    vp
                } else {
                    let pick = if velocity.0 > position.1 {
                        velocity.0
                    } else {
                        velocity.1
                    };
                    let x = pick.clamp(position.0, position.1);
                    (x, x)
                }
            };
            rows.bound(offset + j.v_index, lo, hi);
        }
        Ok(())
    }
}

crate::bound!(
    /// Interaction and security distances are shares of each joint's range; the zones at
    /// both ends of a joint meet at half the range, so a larger interaction share would
    /// damp every motion everywhere.
    pub DamperZone = Range::closed(0.0, 0.5, "of the joint range")
);
crate::bound!(
    /// An added damping speed, bounded like a speed limit.
    pub DamperOffset = Range::closed(0.0, 1e3, "rad/s")
);
crate::bound!(
    /// A share of the URDF velocity limits: above 1 would let the controller exceed them,
    /// and 0 would forbid any motion.
    pub VelocityFraction = Range::above(0.0, 1.0, "")
);

/// The keys of a `joint_limits` constraint.
#[derive(Debug, Clone, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct JointLimitsConstraintConfig {
    /// The robot whose joint limits are kept.
    pub robot: String,
    /// Distance to a limit (share of the joint's range) where the velocity damper starts.
    #[serde(default = "interaction")]
    pub interaction: Num<DamperZone>,
    /// Distance to a limit (share of the joint's range) the damper keeps; below `interaction`.
    #[serde(default = "security")]
    pub security: Num<DamperZone>,
    /// Speed added to the damper's bound, so that a joint at rest may leave the zone.
    #[serde(default = "offset")]
    pub offset: Num<DamperOffset>,
    /// Share of the URDF velocity limits the joints may reach.
    #[serde(default = "velocity_fraction")]
    pub velocity_fraction: Num<VelocityFraction>,
}

fn interaction() -> Num<DamperZone> {
    Num::constant(0.1)
}
fn security() -> Num<DamperZone> {
    Num::constant(0.01)
}
fn offset() -> Num<DamperOffset> {
    Num::constant(0.5)
}
fn velocity_fraction() -> Num<VelocityFraction> {
    Num::constant(1.0)
}

impl ConstraintType for JointLimitsConstraint {
    const TYPE_NAME: &'static str = "joint_limits";
    type Config = JointLimitsConstraintConfig;

    fn build(name: &str, c: JointLimitsConstraintConfig) -> Result<Self, ConfigError> {
        let mut k = JointLimitsConstraint::new(name, &c.robot);
        if *c.security >= *c.interaction {
            return Err(ConfigError {
                owner: format!("constraint '{name}'"),
                key: "security".into(),
                message: "must be smaller than `interaction`".into(),
            });
        }
        k.damper.interaction = *c.interaction;
        k.damper.security = *c.security;
        k.damper.offset = *c.offset;
        k.velocity_fraction = *c.velocity_fraction;
        Ok(k)
    }
}

/// Registers this file's types.
pub(crate) fn register(r: &mut crate::plugin::Registrar) {
    r.constraint::<JointLimitsConstraint>();
}
