//! Robot modules: a kinematic model plus what a controller needs to know about a robot.

mod clearance;
mod instance;
mod module;
mod registry;

pub use clearance::stance_clearances;
pub use instance::{Robot, RobotError, RobotShape, RobotSurface};

pub use module::{
    CollisionShape, DeviceDecl, DeviceKind, RobotModule, SelfCollisionPair, ShapeGeometry, Surface,
};
pub use registry::{find_robot_module, robot_module_names};
