//! Finite-state machines of controller states (mc_rtc's FSM, re-designed).
//!
//! The FSM is generic over the context `C` its states act on (the controller, or a toy
//! struct in tests). Pieces:
//! - [`State`]: the lifecycle `configure` (accumulates config) → `start` → `run`… →
//!   `teardown` (or `stop` on interruption).
//! - [`StateFactory`]: state types registered by name, plus states *defined* by config that
//!   inherit (deep-merge over) a base's config.
//! - [`Fsm`]: the executor, stepping one state per control step through a transition table.
//! - Built-in states: [`Pause`], [`Parallel`], [`Meta`] (a nested FSM).
//!
//! # Timing (one call of [`Fsm::run`] per control step)
//! - Entering a state builds a fresh instance (factory create → configure with the merged
//!   config, then the FSM's `configs` entry → start), so re-entered states start clean.
//! - A state is never started and run in the same step: the step that starts a state
//!   only calls `start`; its first `run` is on the next step (as in mc_rtc).
//! - When `run` returns an output at step k, the state is torn down at step k and the next
//!   state is created, configured and started at step k too, so tasks never lapse for a
//!   step; its first `run` is at step k+1. With `step_by_step` the next state instead
//!   waits for [`Fsm::trigger`].
//! - A [`Meta`] starts its nested initial state inside its own `start`, so the nested
//!   state runs in the Meta's first run step (mc_rtc PR #257 fixed a one-step lag there).
//!
//! # Transitions (as in mc_rtc)
//! Rows are `[from, output, to]`. For an output `o` of state `s` the lookup is
//! `(s, o)`, then `(s, "DEFAULT")`; when neither exists the FSM is done, with `o` as its
//! final output. There is no wildcard `from` (mc_rtc has none either).
//!
//! # Failures
//! An error returned by a state, or a panic inside it (caught), stops the FSM: the state
//! gets `stop` (not after a panic: its invariants are unknown), and [`Fsm::run`] returns
//! the [`StateError`], naming the state (`Outer/Inner` for nested states), now and on every
//! later call. The controller then safe-stops.

mod config;
mod executor;
mod factory;
mod section;

/// Re-exported from [`crate::names`], where it lives: the FSM, manifest, config and plugin
/// readers all call it by this path.
pub use crate::names::closest_name;
/// The built-in states live with the others in [`crate::states`].
pub use crate::states::{builtin_schema, pause_steps, Meta, Parallel, Pause, PauseConfig, Until};
pub use config::{merge_config, StateConfig};
pub use executor::{
    validate_state, Fsm, FsmConfig, FsmError, FsmStatus, HistoryEntry, Outcome, Transition,
    Transitions, DEFAULT_OUTPUT, MAX_STATE_NESTING,
};
pub use factory::{FactoryError, ResolvedState, StateConstructor, StateFactory, StateSpec};
pub use section::{FsmSection, TransitionRow};

use std::panic::{catch_unwind, AssertUnwindSafe};

use thiserror::Error;
use toml::Table;

use crate::datastore::{DataStore, DataStoreError};

/// What the built-in states need from the context they run in.
pub trait FsmContext {
    /// The control period, in seconds.
    fn dt(&self) -> f64;
    /// The datastore shared by states and observers.
    fn datastore(&mut self) -> &mut DataStore;
}

/// One state of an FSM acting on a context `C`; see the module docs for the call order.
pub trait State<C>: Send {
    /// The state's name (its manifest name, or its type name when used directly).
    fn name(&self) -> &str;

    /// Merges `config` into the state's configuration (deep merge, later keys win, arrays
    /// replaced; see [`merge_config`]). May be called several times before `start`; must
    /// not touch the context.
    fn configure(&mut self, config: &Table) -> Result<(), StateError>;

    /// Checks the configured state against the context before anything runs (robots,
    /// joints, frames and targets it names); `tact manifest check` and `tact run` call it
    /// for every state of the manifest. Must not change the context.
    fn validate(&self, _ctx: &C) -> Result<(), StateError> {
        Ok(())
    }

    /// Called once, before the first `run`: creates the state's tasks and so on. The
    /// default does nothing.
    fn start(&mut self, _ctx: &mut C) -> Result<(), StateError> {
        Ok(())
    }

    /// Called once per control step after the start step; `Some(output)` when done.
    fn run(&mut self, ctx: &mut C) -> Result<Option<String>, StateError>;

    /// Called once after `run` returned an output: must undo everything `start` did. The
    /// default does nothing (right for a state whose `start` changes nothing).
    fn teardown(&mut self, _ctx: &mut C) {}

    /// Called instead of `teardown` when the state is interrupted before it is done.
    fn stop(&mut self, ctx: &mut C) {
        self.teardown(ctx);
    }
}

/// A failure of a state, naming it.
#[derive(Debug, Clone, Error)]
#[error("state `{state}`: {kind}")]
pub struct StateError {
    /// The state's name; nested states are named by path, e.g. `Outer/Inner`.
    pub state: String,
    /// What went wrong.
    pub kind: StateErrorKind,
}

/// What went wrong in a state.
#[derive(Debug, Clone, Error)]
pub enum StateErrorKind {
    /// A configuration key is missing or invalid.
    #[error("config key `{key}`: {message}")]
    Config {
        /// The key at fault.
        key: String,
        /// Why it is wrong.
        message: String,
    },
    /// The state reported a failure.
    #[error("{0}")]
    Failed(String),
    /// The state panicked; the panic was caught by the FSM.
    #[error("panicked: {0}")]
    Panicked(String),
    /// A nested FSM (or the factory behind it) could not be built. Boxed: it is large
    /// and rare, and `StateError` travels through every `run` result.
    #[error("{0}")]
    Fsm(Box<FsmError>),
    /// A datastore access failed.
    #[error("{0}")]
    DataStore(#[from] DataStoreError),
}

impl StateError {
    /// An error of `kind` in state `state`.
    pub fn new(state: impl Into<String>, kind: impl Into<StateErrorKind>) -> Self {
        Self {
            state: state.into(),
            kind: kind.into(),
        }
    }

    /// A failure described by `message`.
    pub fn failed(state: impl Into<String>, message: impl Into<String>) -> Self {
        Self::new(state, StateErrorKind::Failed(message.into()))
    }

    /// A configuration error on `key`.
    pub fn config(
        state: impl Into<String>,
        key: impl Into<String>,
        message: impl Into<String>,
    ) -> Self {
        Self::new(
            state,
            StateErrorKind::Config {
                key: key.into(),
                message: message.into(),
            },
        )
    }

    /// The same error seen from an enclosing state: `Inner` becomes `parent/Inner`.
    pub fn within(mut self, parent: &str) -> Self {
        self.state = format!("{parent}/{}", self.state);
        self
    }

    /// Whether the error is a caught panic (possibly of a nested state).
    pub fn is_panic(&self) -> bool {
        matches!(self.kind, StateErrorKind::Panicked(_))
    }
}

impl From<FsmError> for StateErrorKind {
    fn from(e: FsmError) -> Self {
        StateErrorKind::Fsm(Box::new(e))
    }
}

impl From<FactoryError> for StateErrorKind {
    fn from(e: FactoryError) -> Self {
        FsmError::Factory(e).into()
    }
}

/// Runs `f`, turning a panic into a [`StateErrorKind::Panicked`] error of `state`.
///
/// The outer `Err` is a panic caught here, so callers can tell it from an error the state
/// returned (after a panic the state's invariants are unknown and it is not called again).
pub(crate) fn guarded<R>(
    state: &str,
    f: impl FnOnce() -> Result<R, StateError>,
) -> Result<Result<R, StateError>, StateError> {
    // AssertUnwindSafe: after a panic the state is dropped, never used again, and the
    // context is handed to the controller's safe stop, which only resets commands.
    catch_unwind(AssertUnwindSafe(f)).map_err(|payload| {
        StateError::new(
            state,
            StateErrorKind::Panicked(crate::plugin::panic_message(payload.as_ref())),
        )
    })
}
