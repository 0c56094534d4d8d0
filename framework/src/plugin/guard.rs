//! Wrappers that turn a panic inside a plugin's state, observer or simulation agent into
//! an error naming the plugin.
//!
//! Why the wrapper, when the FSM executor already catches panics: a dynamic plugin has
//! its own copy of the Rust standard library, and a panic raised by one copy cannot be
//! caught by another (the host's `catch_unwind` sees a "foreign exception" and aborts the
//! process). So the catching must happen inside the plugin. The wrappers are created by
//! [`super::Registrar`]'s methods, which a plugin calls from its own code: they, and the
//! `catch_unwind` in them, are compiled into the plugin and use the plugin's standard
//! library. For static plugins the same wrapper adds the crate name to the message.

use std::any::Any;
use std::panic::{catch_unwind, AssertUnwindSafe};

use toml::Table;

use crate::agent::{AgentError, AgentStep, SceneEvent, SimAgent};
use crate::controller::Controller;
use crate::fsm::{State, StateError, StateErrorKind};
use crate::observers::{Observer, ObserverError};

/// The text of a panic payload.
pub(crate) fn panic_message(payload: &(dyn Any + Send)) -> String {
    if let Some(s) = payload.downcast_ref::<&str>() {
        (*s).to_string()
    } else if let Some(s) = payload.downcast_ref::<String>() {
        s.clone()
    } else {
        "non-string panic payload".to_string()
    }
}

/// How a registration's origin reads in a panic message.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum OriginKind {
    /// A crate linked into the binary.
    Crate,
    /// A library loaded at run time.
    Library,
    /// Registered by [`super::register_in_process`].
    InProcess,
}

/// `crate `x``, `plugin `/path/lib.so``, or `in-process plugin `label``.
pub(crate) fn describe_origin(origin: &str, kind: OriginKind) -> String {
    match kind {
        OriginKind::Crate => format!("crate `{origin}`"),
        OriginKind::Library => format!("plugin `{origin}`"),
        OriginKind::InProcess => format!("in-process plugin `{origin}`"),
    }
}

/// A state from a registered type, with panics caught and attributed.
pub(crate) struct GuardedState {
    inner: Box<dyn State<Controller>>,
    type_name: &'static str,
    origin: String,
    /// After a panic the inner state's invariants are unknown: it is never called again.
    poisoned: bool,
}

impl GuardedState {
    /// Wraps `inner`, of registered type `type_name`, registered by `origin`.
    pub(crate) fn wrap(
        inner: Box<dyn State<Controller>>,
        type_name: &'static str,
        origin: &str,
        kind: OriginKind,
    ) -> Box<dyn State<Controller>> {
        Box::new(GuardedState {
            inner,
            type_name,
            origin: describe_origin(origin, kind),
            poisoned: false,
        })
    }

    fn call<R>(
        &mut self,
        what: &str,
        f: impl FnOnce(&mut dyn State<Controller>) -> Result<R, StateError>,
    ) -> Result<R, StateError> {
        if self.poisoned {
            return Err(StateError::failed(
                self.inner.name(),
                "not called again after it panicked",
            ));
        }
        // AssertUnwindSafe: after a panic the state is poisoned and never touched again;
        // the controller it was given goes to the safe stop.
        match catch_unwind(AssertUnwindSafe(|| f(self.inner.as_mut()))) {
            Ok(result) => result,
            Err(payload) => {
                self.poisoned = true;
                Err(StateError::new(
                    self.inner.name(),
                    StateErrorKind::Panicked(format!(
                        "{} (in `{what}` of state type `{}` from {})",
                        panic_message(payload.as_ref()),
                        self.type_name,
                        self.origin
                    )),
                ))
            }
        }
    }

    /// `teardown`/`stop` cannot return an error: a panic there is logged instead.
    fn call_quiet(&mut self, what: &str, f: impl FnOnce(&mut dyn State<Controller>)) {
        if let Err(e) = self.call(what, |s| {
            f(s);
            Ok(())
        }) {
            super::hostlog::error(&e.to_string());
        }
    }
}

impl State<Controller> for GuardedState {
    fn name(&self) -> &str {
        self.inner.name()
    }

    fn configure(&mut self, config: &Table) -> Result<(), StateError> {
        self.call("configure", |s| s.configure(config))
    }

    // Forwarded: without it every registered state skipped its load-time checks (the
    // trait's default accepts everything), so a bad joint name surfaced only on entry.
    fn validate(&self, ctx: &Controller) -> Result<(), StateError> {
        if self.poisoned {
            return Ok(());
        }
        // `validate` takes `&self`: a panic there leaves nothing half-changed to poison.
        catch_unwind(AssertUnwindSafe(|| self.inner.validate(ctx))).unwrap_or_else(|payload| {
            Err(StateError::new(
                self.inner.name(),
                StateErrorKind::Panicked(format!(
                    "{} (in `validate` of state type `{}` from {})",
                    panic_message(payload.as_ref()),
                    self.type_name,
                    self.origin
                )),
            ))
        })
    }

    fn start(&mut self, ctx: &mut Controller) -> Result<(), StateError> {
        self.call("start", |s| s.start(ctx))
    }

    fn run(&mut self, ctx: &mut Controller) -> Result<Option<String>, StateError> {
        self.call("run", |s| s.run(ctx))
    }

    fn teardown(&mut self, ctx: &mut Controller) {
        if !self.poisoned {
            self.call_quiet("teardown", |s| s.teardown(ctx));
        }
    }

    fn stop(&mut self, ctx: &mut Controller) {
        if !self.poisoned {
            self.call_quiet("stop", |s| s.stop(ctx));
        }
    }
}

/// An observer from a run-time registration, with panics caught inside the plugin.
pub(crate) struct GuardedObserver {
    inner: Box<dyn Observer>,
    origin: String,
    poisoned: bool,
}

impl GuardedObserver {
    /// Wraps `inner`, registered by the plugin at `origin`.
    pub(crate) fn wrap(
        inner: Box<dyn Observer>,
        origin: &str,
        kind: OriginKind,
    ) -> Box<dyn Observer> {
        Box::new(GuardedObserver {
            inner,
            origin: describe_origin(origin, kind),
            poisoned: false,
        })
    }

    fn call(
        &mut self,
        what: &str,
        f: impl FnOnce(&mut dyn Observer) -> Result<(), ObserverError>,
    ) -> Result<(), ObserverError> {
        if self.poisoned {
            return Err(ObserverError::new(
                self.inner.name(),
                "not called again after it panicked",
            ));
        }
        // AssertUnwindSafe: as for states, a panicked observer is never called again.
        match catch_unwind(AssertUnwindSafe(|| f(self.inner.as_mut()))) {
            Ok(result) => result,
            Err(payload) => {
                self.poisoned = true;
                Err(ObserverError::new(
                    self.inner.name(),
                    format!(
                        "panicked in `{what}`: {} (observer type `{}` from {})",
                        panic_message(payload.as_ref()),
                        self.inner.type_name(),
                        self.origin
                    ),
                ))
            }
        }
    }
}

impl Observer for GuardedObserver {
    fn name(&self) -> &str {
        self.inner.name()
    }

    fn type_name(&self) -> &'static str {
        self.inner.type_name()
    }

    fn reset(&mut self, ctl: &mut Controller) -> Result<(), ObserverError> {
        self.call("reset", |o| o.reset(ctl))
    }

    fn run(&mut self, ctl: &mut Controller) -> Result<(), ObserverError> {
        self.call("run", |o| o.run(ctl))
    }
}

/// A simulation agent from a registered type, with panics caught inside the plugin that
/// built it: a panic in `step` becomes an [`AgentError`] naming the agent type and its
/// plugin, and the agent is never called again (the simulator's `write` fails, the run
/// goes to its safe stop).
pub(crate) struct GuardedAgent {
    inner: Box<dyn SimAgent>,
    origin: String,
    /// After a panic the agent's invariants are unknown: it is never called again.
    poisoned: bool,
}

impl GuardedAgent {
    /// Wraps `inner`, registered by `origin`.
    pub(crate) fn wrap(
        inner: Box<dyn SimAgent>,
        origin: &str,
        kind: OriginKind,
    ) -> Box<dyn SimAgent> {
        Box::new(GuardedAgent {
            inner,
            origin: describe_origin(origin, kind),
            poisoned: false,
        })
    }

    fn panicked(&self, what: &str, payload: &(dyn Any + Send)) -> String {
        format!(
            "agent type `{}` from {} panicked in `{what}`: {}",
            self.inner.type_name(),
            self.origin,
            panic_message(payload)
        )
    }
}

impl SimAgent for GuardedAgent {
    fn type_name(&self) -> &'static str {
        self.inner.type_name()
    }

    fn driven_robot(&self) -> Option<usize> {
        self.inner.driven_robot()
    }

    fn tracked_frames(&self) -> Option<(usize, usize)> {
        self.inner.tracked_frames()
    }

    fn on_event(&mut self, time: f64, event: &SceneEvent<'_>) {
        if self.poisoned {
            return;
        }
        // AssertUnwindSafe: a panicked agent is poisoned and never called again.
        let inner = &mut self.inner;
        if let Err(payload) = catch_unwind(AssertUnwindSafe(|| inner.on_event(time, event))) {
            self.poisoned = true;
            // `on_event` returns nothing: the next `step` reports the failure.
            super::hostlog::error(&self.panicked("on_event", payload.as_ref()));
        }
    }

    fn step(&mut self, step: &mut AgentStep<'_>) -> Result<(), AgentError> {
        if self.poisoned {
            return Err(AgentError(format!(
                "agent type `{}` from {} is not called again after it panicked",
                self.inner.type_name(),
                self.origin
            )));
        }
        let inner = &mut self.inner;
        match catch_unwind(AssertUnwindSafe(|| inner.step(step))) {
            Ok(result) => result,
            Err(payload) => {
                self.poisoned = true;
                Err(AgentError(self.panicked("step", payload.as_ref())))
            }
        }
    }

    // The agent's own type, so that reports and tests that downcast it still find it.
    fn as_any(&self) -> &dyn Any {
        self.inner.as_any()
    }

    fn as_any_mut(&mut self) -> &mut dyn Any {
        self.inner.as_any_mut()
    }
}
