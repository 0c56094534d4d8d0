//! The [`Registrar`]: what a plugin's registration function fills.

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::Arc;

use super::guard::{describe_origin, panic_message, GuardedObserver, GuardedState, OriginKind};
use super::hostlog::{self, HostLogger};
use super::{
    ConstraintFactory, ConstraintRegistration, InterfaceFactory, InterfaceRegistration,
    ObserverFactory, RobotModuleFactory, StateCtor, TaskFactory, TaskRegistration,
};
use crate::config::ConfigError;
use crate::controller::Controller;
use crate::fsm::StateConstructor;
use crate::observers::Observer;
use crate::robot::RobotModuleEntry;

/// Builds an observer; closures, so that a plugin's observers can be wrapped.
pub(crate) type ObserverMaker =
    Arc<dyn Fn(&str, &toml::Table) -> Result<Box<dyn Observer>, ConfigError> + Send + Sync>;

/// A state type registered at run time (its constructor already wraps panics).
#[derive(Clone)]
pub(crate) struct RuntimeState {
    pub(crate) type_name: &'static str,
    pub(crate) origin: &'static str,
    pub(crate) make: StateConstructor<Controller>,
}

/// An observer type registered at run time.
#[derive(Clone)]
pub(crate) struct RuntimeObserver {
    pub(crate) type_name: &'static str,
    pub(crate) origin: &'static str,
    pub(crate) make: ObserverMaker,
}

/// Collects one plugin's registrations: robot modules, tasks, constraints, FSM states and
/// observers. The host creates it, the plugin's `tact_plugin_register` fills it, and the
/// host commits its content to the process-wide registry once every name checked out.
///
/// Registration is explicit here, not through `inventory`: `inventory` collects the
/// registrations of the binary it is linked into, and a library opened at run time has
/// its own, invisible collection.
pub struct Registrar {
    origin: &'static str,
    dynamic: bool,
    logger: HostLogger,
    pub(crate) tasks: Vec<TaskRegistration>,
    pub(crate) constraints: Vec<ConstraintRegistration>,
    pub(crate) states: Vec<RuntimeState>,
    pub(crate) observers: Vec<RuntimeObserver>,
    pub(crate) robots: Vec<RobotModuleEntry>,
    pub(crate) interfaces: Vec<InterfaceRegistration>,
    pub(crate) failure: Option<String>,
    /// The host's [`crate::datastore::key_hash_probe`], for the plugin's copy to compare.
    datastore_probe: u64,
}

impl Registrar {
    /// A registrar for the plugin at `origin` (a library path, or a label for in-process
    /// registration).
    pub(crate) fn new(origin: &'static str, dynamic: bool, logger: HostLogger) -> Self {
        Self {
            origin,
            dynamic,
            logger,
            tasks: Vec::new(),
            constraints: Vec::new(),
            states: Vec::new(),
            observers: Vec::new(),
            robots: Vec::new(),
            interfaces: Vec::new(),
            failure: None,
            datastore_probe: crate::datastore::key_hash_probe(),
        }
    }

    /// Where the registrations come from: the library path for a dynamic plugin.
    pub fn origin(&self) -> &'static str {
        self.origin
    }

    /// The host's logger (already installed for [`super::log`] by `export_plugin!`).
    pub fn logger(&self) -> HostLogger {
        self.logger
    }

    /// Registers a robot module under `name` (`robot = "name"` in manifests).
    pub fn robot(&mut self, name: &'static str, make: RobotModuleFactory) {
        self.robots.push(RobotModuleEntry {
            name,
            origin: self.origin,
            make,
        });
    }

    /// Registers a task type (`type = "type_name"` in a task table).
    pub fn task(&mut self, type_name: &'static str, make: TaskFactory) {
        self.tasks.push(TaskRegistration {
            type_name,
            origin: self.origin,
            make,
        });
    }

    /// Registers an interface type (`interface = "name"` in `[controller]`); its factory
    /// reads the manifest's `[interface]` table.
    pub fn interface(&mut self, name: &'static str, make: InterfaceFactory) {
        self.interfaces.push(InterfaceRegistration {
            name,
            table: "interface",
            origin: self.origin,
            make,
        });
    }

    /// Registers a constraint type.
    pub fn constraint(&mut self, type_name: &'static str, make: ConstraintFactory) {
        self.constraints.push(ConstraintRegistration {
            type_name,
            origin: self.origin,
            make,
        });
    }

    /// Registers an FSM state type (`base = "type_name"` in a state table).
    ///
    /// Every state it builds is wrapped so that a panic in it becomes an error naming the
    /// state, its type and this plugin (see the `guard` module for why the wrapping
    /// must happen here, in the plugin's own code).
    pub fn state(&mut self, type_name: &'static str, make: StateCtor) {
        let (origin, kind) = (self.origin, self.origin_kind());
        let make: StateConstructor<Controller> = Arc::new(move |spec| {
            let built = catch_unwind(AssertUnwindSafe(|| make(spec))).map_err(|payload| {
                crate::fsm::StateError::new(
                    &spec.name,
                    crate::fsm::StateErrorKind::Panicked(format!(
                        "{} (in the constructor of state type `{type_name}` from {})",
                        panic_message(payload.as_ref()),
                        describe_origin(origin, kind)
                    )),
                )
            })??;
            Ok(GuardedState::wrap(built, type_name, origin, kind))
        });
        self.states.push(RuntimeState {
            type_name,
            origin,
            make,
        });
    }

    /// Registers an observer type (`type = "type_name"` in the observer pipeline).
    pub fn observer(&mut self, type_name: &'static str, make: ObserverFactory) {
        let (origin, kind) = (self.origin, self.origin_kind());
        let make: ObserverMaker = Arc::new(move |name, config| {
            let built = catch_unwind(AssertUnwindSafe(|| make(name, config))).map_err(|p| {
                ConfigError {
                    owner: format!("observer '{name}'"),
                    key: "type".into(),
                    message: format!(
                        "the constructor of `{type_name}` from {} panicked: {}",
                        describe_origin(origin, kind),
                        panic_message(p.as_ref())
                    ),
                }
            })??;
            Ok(GuardedObserver::wrap(built, origin, kind))
        });
        self.observers.push(RuntimeObserver {
            type_name,
            origin,
            make,
        });
    }

    fn origin_kind(&self) -> OriginKind {
        if self.dynamic {
            OriginKind::Library
        } else {
            OriginKind::InProcess
        }
    }

    /// The names registered so far, with their kinds.
    pub fn names(&self) -> Vec<(super::Kind, &'static str)> {
        use super::Kind;
        let mut v = Vec::new();
        v.extend(self.robots.iter().map(|r| (Kind::Robot, r.name)));
        v.extend(self.tasks.iter().map(|r| (Kind::Task, r.type_name)));
        v.extend(
            self.constraints
                .iter()
                .map(|r| (Kind::Constraint, r.type_name)),
        );
        v.extend(self.states.iter().map(|r| (Kind::State, r.type_name)));
        v.extend(self.observers.iter().map(|r| (Kind::Observer, r.type_name)));
        v.extend(self.interfaces.iter().map(|r| (Kind::Interface, r.name)));
        v
    }
}

/// What `export_plugin!`'s `tact_plugin_register` runs, inside the plugin: routes the
/// plugin's log lines to the host, then calls the plugin's function, turning a panic into
/// a registration failure the host reports.
#[doc(hidden)]
pub fn __run_registration(registrar: &mut Registrar, register: fn(&mut Registrar)) {
    if registrar.dynamic {
        hostlog::install_in_plugin(registrar.logger, registrar.origin);
    }
    // Runs in the plugin's copy of the framework, the registrar's probe came from tact's.
    if registrar.datastore_probe != crate::datastore::key_hash_probe() {
        registrar.failure = Some(
            "it hashes datastore keys differently from this tact (built against another \
             version of foldhash?), so it would find none of tact's entries: build it with \
             tact's Cargo.lock copied beside its Cargo.toml"
                .to_string(),
        );
        return;
    }
    if let Err(payload) = catch_unwind(AssertUnwindSafe(|| register(registrar))) {
        registrar.failure = Some(format!(
            "the registration function panicked: {}",
            panic_message(payload.as_ref())
        ));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn nothing(_: &mut Registrar) {}

    #[test]
    fn a_plugin_hashing_datastore_keys_differently_is_refused() {
        let mut same = Registrar::new("libsame.so", false, hostlog::host_logger());
        __run_registration(&mut same, nothing);
        assert_eq!(same.failure, None, "the same copy hashes alike");
        let mut r = Registrar::new("libother.so", false, hostlog::host_logger());
        // What a plugin built against another foldhash would see: another probe.
        r.datastore_probe ^= 1;
        __run_registration(&mut r, nothing);
        let failure = r.failure.expect("refused");
        assert!(
            failure.starts_with("it hashes datastore keys differently"),
            "{failure}"
        );
    }
}
