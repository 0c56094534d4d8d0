//! Robot modules: a kinematic model plus what a controller needs to know about a robot.

mod clearance;
mod instance;
mod module;
mod observed;
mod registry;

pub use clearance::stance_clearances;
pub use instance::{Robot, RobotControl, RobotError, RobotShape, RobotSurface};
pub use observed::explain_observed;

pub use module::{
    BaseLimits, CollisionShape, DeviceDecl, DeviceKind, MotorRatings, RobotModule,
    SelfCollisionPair, ShapeGeometry, Surface,
};
pub use registry::{find_robot_module, robot_module_names};
