//! What a plugin crate uses, in one import: `use tact_framework::plugin::prelude::*;`.
//!
//! The traits to implement (a kind's trait and its `…Type` registration trait), the
//! types their methods take and return, the typed-configuration pieces, the shared
//! helpers, and the macros that write the accessors every type writes alike. The derive
//! macros `Deserialize` and `JsonSchema` are re-exported too; the plugin crate still
//! depends on `serde` and `schemars`, whose paths the derived code names.

pub use schemars::JsonSchema;
pub use serde::Deserialize;

pub use crate::config::typed::{bounds, Num, ScalarOrVec};
pub use crate::config::ConfigError;
pub use crate::controller::Controller;
pub use crate::fsm::{pause_steps, State, StateConfig, StateError, StateSpec};
pub use crate::observers::{Observer, ObserverError};
pub use crate::plugin::{
    info, joint_at, publish, robot_or_first, warn, ConstraintType, JointAt, ObserverType,
    Registrar, StateType, TaskType,
};
pub use crate::qp::constraint::{Constraint, ConstraintRows};
pub use crate::qp::task::{QpContext, Task, TaskGains, TaskRows, UpdateError};
pub use crate::{constraint_common, export_plugin, observer_common, register_plugin};
pub use crate::{state_common, task_common};
