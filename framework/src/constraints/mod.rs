//! The generic constraint catalogue (SPEC §2).

mod bounded_speed;
mod collision;
mod collision_config;
mod contact;
mod dynamics;
mod joint_limits;

pub use bounded_speed::{
    BoundedSpeedConstraint, BoundedSpeedConstraintConfig, SpeedAxes, SpeedBound, SpeedFrame,
};
pub use collision::{CollisionConstraint, CollisionPair, EnvironmentShape, PairStatus};
pub use collision_config::{
    CollisionConstraintConfig, DamperSpeed, EnvironmentConfig, EnvironmentKind, PairConfig,
    PairDistance,
};
pub use contact::{
    contact_kinematics, ContactConstraint, ContactConstraintConfig, ContactKinematics,
};
pub use dynamics::{DynamicsConstraint, DynamicsConstraintConfig, RootActuated, TorqueScale};
pub use joint_limits::{
    DamperOffset, DamperZone, JointLimitsConstraint, JointLimitsConstraintConfig, VelocityDamper,
    VelocityFraction,
};

/// Registers the constraint types of this catalogue.
pub(crate) fn register(r: &mut crate::plugin::Registrar) {
    bounded_speed::register(r);
    collision::register(r);
    contact::register(r);
    dynamics::register(r);
    joint_limits::register(r);
}
