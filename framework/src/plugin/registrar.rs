//! The [`Registrar`]: what a plugin's registration function fills.

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::Arc;

use super::guard::{
    describe_origin, panic_message, GuardedAgent, GuardedObserver, GuardedState, OriginKind,
};
use super::hostlog::{self, HostLogger};
use super::kinds::{self, AgentType, ConstraintType, ObserverType, RobotType, StateType, TaskType};
use super::{
    ConstraintFactory, Kind, ObserverFactory, RobotModuleFactory, SchemaFn, StateCtor, TaskFactory,
};
use crate::config::ConfigError;
use crate::controller::Controller;
use crate::fsm::StateConstructor;
use crate::observers::Observer;

/// Builds an observer; closures, so that a plugin's observers can be wrapped.
pub(crate) type ObserverMaker =
    Arc<dyn Fn(&str, &toml::Table) -> Result<Box<dyn Observer>, ConfigError> + Send + Sync>;

/// Builds a simulation agent; closures, so that every agent can be wrapped in the guard.
pub(crate) type AgentMaker = Arc<
    dyn Fn(
            &toml::Table,
            &crate::agent::AgentSetup<'_>,
        ) -> Result<Box<dyn crate::agent::SimAgent>, ConfigError>
        + Send
        + Sync,
>;

/// How a registered type is built; one variant per [`Kind`].
#[derive(Clone)]
pub(crate) enum Maker {
    Robot(RobotModuleFactory),
    Task(TaskFactory),
    Constraint(ConstraintFactory),
    State(StateConstructor<Controller>),
    Observer(ObserverMaker),
    /// An interface factory and the manifest table it reads.
    Interface(&'static str, super::InterfaceFactory),
    /// A simulation agent factory, its agents guarded.
    Agent(AgentMaker),
}

impl Maker {
    pub(crate) fn kind(&self) -> Kind {
        match self {
            Maker::Robot(_) => Kind::Robot,
            Maker::Task(_) => Kind::Task,
            Maker::Constraint(_) => Kind::Constraint,
            Maker::State(_) => Kind::State,
            Maker::Observer(_) => Kind::Observer,
            Maker::Interface(..) => Kind::Interface,
            Maker::Agent(_) => Kind::Agent,
        }
    }
}

/// One registered type: its name, where it comes from, its schema and how it is built.
#[derive(Clone)]
pub(crate) struct Entry {
    pub(crate) name: &'static str,
    pub(crate) origin: &'static str,
    pub(crate) origin_kind: OriginKind,
    pub(crate) schema: Option<SchemaFn>,
    pub(crate) make: Maker,
}

impl Entry {
    pub(crate) fn kind(&self) -> Kind {
        self.make.kind()
    }
}

/// Collects one plugin's registrations: robot modules, tasks, constraints, FSM states and
/// observers. The host creates it, the plugin's registration function fills it, and the
/// host commits its content to the process-wide registry once every name checked out.
///
/// The same function fills it for a static crate (`register_plugin!`, run by the host at
/// first use) and for a dynamic library (`export_plugin!`, run when the library is
/// loaded): `inventory` only sees the binary it is linked into, so a library's
/// registrations cannot go through it.
///
/// Typed registrations (`task::<T>()` and siblings) read the manifest table as the type's
/// `Config` and keep its schema; the `_fn` forms take a raw factory, which gets the type's
/// name and its `toml::Table` (read it with [`crate::config::typed::from_table`]), and
/// have no schema unless given one (`task_fn_typed`, `interface_typed`).
pub struct Registrar {
    origin: &'static str,
    kind: OriginKind,
    logger: HostLogger,
    pub(crate) entries: Vec<Entry>,
    pub(crate) failure: Option<String>,
    /// The host's [`crate::datastore::key_hash_probe`], for the plugin's copy to compare.
    datastore_probe: u64,
}

impl Registrar {
    /// A registrar for the plugin at `origin` (a crate name, a library path, or a label
    /// for in-process registration).
    pub(crate) fn new(origin: &'static str, kind: OriginKind, logger: HostLogger) -> Self {
        Self {
            origin,
            kind,
            logger,
            entries: Vec::new(),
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

    fn push(&mut self, name: &'static str, schema: Option<SchemaFn>, make: Maker) {
        self.entries.push(Entry {
            name,
            origin: self.origin,
            origin_kind: self.kind,
            schema,
            make,
        });
    }

    /// Registers robot module `T` (`module = T::TYPE_NAME` in manifests).
    pub fn robot<T: RobotType>(&mut self) {
        self.push(T::TYPE_NAME, None, Maker::Robot(kinds::make_robot::<T>));
    }

    /// Registers a robot module under `name` with a constructor.
    pub fn robot_fn(&mut self, name: &'static str, make: RobotModuleFactory) {
        self.push(name, None, Maker::Robot(make));
    }

    /// Registers task type `T` (`type = T::TYPE_NAME` in a task table).
    pub fn task<T: TaskType>(&mut self) {
        let schema: SchemaFn = kinds::schema::<T::Config>;
        self.push(
            T::TYPE_NAME,
            Some(schema),
            Maker::Task(kinds::make_task::<T>),
        );
    }

    /// Registers a task type under `type_name` with a raw factory (no schema).
    pub fn task_fn(&mut self, type_name: &'static str, make: TaskFactory) {
        self.push(type_name, None, Maker::Task(make));
    }

    /// Registers a task type under `type_name` with a raw factory that reads its table as
    /// `C` (whose schema `tact plugins list --schema` prints): for a type registered under
    /// a second name, or built by more than `TaskType::build`.
    pub fn task_fn_typed<C: schemars::JsonSchema>(
        &mut self,
        type_name: &'static str,
        make: TaskFactory,
    ) {
        let schema: SchemaFn = kinds::schema::<C>;
        self.push(type_name, Some(schema), Maker::Task(make));
    }

    /// Registers constraint type `T`.
    pub fn constraint<T: ConstraintType>(&mut self) {
        let schema: SchemaFn = kinds::schema::<T::Config>;
        self.push(
            T::TYPE_NAME,
            Some(schema),
            Maker::Constraint(kinds::make_constraint::<T>),
        );
    }

    /// Registers a constraint type under `type_name` with a raw factory (no schema).
    pub fn constraint_fn(&mut self, type_name: &'static str, make: ConstraintFactory) {
        self.push(type_name, None, Maker::Constraint(make));
    }

    /// Registers FSM state type `T` (`base = T::TYPE_NAME` in a state table).
    pub fn state<T: StateType>(&mut self) {
        let schema: SchemaFn = kinds::schema::<T::Config>;
        self.state_with(T::TYPE_NAME, Some(schema), kinds::make_state::<T>);
    }

    /// Registers an FSM state type under `type_name` with a raw constructor (no schema).
    pub fn state_fn(&mut self, type_name: &'static str, make: StateCtor) {
        self.state_with(type_name, None, make);
    }

    /// Every state it builds is wrapped so that a panic in it becomes an error naming the
    /// state, its type and this plugin (see the `guard` module for why the wrapping
    /// must happen here, in the plugin's own code).
    fn state_with(&mut self, type_name: &'static str, schema: Option<SchemaFn>, make: StateCtor) {
        let (origin, kind) = (self.origin, self.kind);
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
        self.push(type_name, schema, Maker::State(make));
    }

    /// Registers an interface type (`interface = "name"` in `[controller]`) whose factory
    /// reads the manifest's `[interface]` table.
    pub fn interface(&mut self, name: &'static str, make: super::InterfaceFactory) {
        self.interface_fn(name, "interface", make);
    }

    /// Registers an interface type whose factory reads the manifest's top-level table
    /// `table` (`"simulation"` for the simulator).
    pub fn interface_fn(
        &mut self,
        name: &'static str,
        table: &'static str,
        make: super::InterfaceFactory,
    ) {
        self.push(name, None, Maker::Interface(table, make));
    }

    /// Registers an interface type like [`Registrar::interface_fn`], with the schema of
    /// the table it reads (`C`, for `tact plugins list --schema`).
    pub fn interface_typed<C: schemars::JsonSchema>(
        &mut self,
        name: &'static str,
        table: &'static str,
        make: super::InterfaceFactory,
    ) {
        let schema: SchemaFn = kinds::schema::<C>;
        self.push(name, Some(schema), Maker::Interface(table, make));
    }

    /// Registers simulation agent type `T` (`type = T::TYPE_NAME` in
    /// `[[simulation.agents]]`).
    pub fn agent<T: AgentType>(&mut self) {
        let schema: SchemaFn = kinds::schema::<T::Config>;
        self.agent_with(T::TYPE_NAME, Some(schema), kinds::make_agent::<T>);
    }

    /// Registers a simulation agent type under `type_name` with a raw factory (no schema).
    pub fn agent_fn(&mut self, type_name: &'static str, make: crate::agent::AgentFactory) {
        self.agent_with(type_name, None, make);
    }

    /// Every agent it builds is wrapped so that a panic in its constructor, `step` or
    /// `on_event` becomes an error naming the agent type and this plugin instead of
    /// unwinding into the simulator (across the library boundary for a dynamic plugin,
    /// which aborts the process; see the `guard` module).
    fn agent_with(
        &mut self,
        type_name: &'static str,
        schema: Option<SchemaFn>,
        make: crate::agent::AgentFactory,
    ) {
        let (origin, kind) = (self.origin, self.kind);
        let make: AgentMaker = Arc::new(move |table, setup| {
            let built = catch_unwind(AssertUnwindSafe(|| make(table, setup))).map_err(|p| {
                ConfigError {
                    owner: setup.owner.to_string(),
                    key: "type".into(),
                    message: format!(
                        "the constructor of agent type `{type_name}` from {} panicked: {}",
                        describe_origin(origin, kind),
                        panic_message(p.as_ref())
                    ),
                }
            })??;
            Ok(GuardedAgent::wrap(built, origin, kind))
        });
        self.push(type_name, schema, Maker::Agent(make));
    }

    /// Registers observer type `T` (`type = T::TYPE_NAME` in the observer pipeline).
    pub fn observer<T: ObserverType>(&mut self) {
        let schema: SchemaFn = kinds::schema::<T::Config>;
        self.observer_with(T::TYPE_NAME, Some(schema), kinds::make_observer::<T>);
    }

    /// Registers an observer type under `type_name` with a raw factory (no schema).
    pub fn observer_fn(&mut self, type_name: &'static str, make: ObserverFactory) {
        self.observer_with(type_name, None, make);
    }

    fn observer_with(
        &mut self,
        type_name: &'static str,
        schema: Option<SchemaFn>,
        make: ObserverFactory,
    ) {
        let (origin, kind) = (self.origin, self.kind);
        let make: ObserverMaker = if kind == OriginKind::Crate {
            // Linked into the binary: one copy of everything, panics unwind to the runner.
            Arc::new(make)
        } else {
            Arc::new(move |name, config| {
                let built =
                    catch_unwind(AssertUnwindSafe(|| make(name, config))).map_err(|p| {
                        ConfigError {
                            owner: kinds::owner("observer", name),
                            key: "type".into(),
                            message: format!(
                                "the constructor of `{type_name}` from {} panicked: {}",
                                describe_origin(origin, kind),
                                panic_message(p.as_ref())
                            ),
                        }
                    })??;
                Ok(GuardedObserver::wrap(built, origin, kind))
            })
        };
        self.push(type_name, schema, Maker::Observer(make));
    }

    /// The names registered so far, with their kinds.
    pub fn names(&self) -> Vec<(Kind, &'static str)> {
        self.entries.iter().map(|e| (e.kind(), e.name)).collect()
    }
}

/// What `export_plugin!`'s `tact_plugin_register` and the host's run of a
/// `register_plugin!` function execute, inside the plugin: routes the plugin's log lines
/// to the host, then calls the plugin's function, turning a panic into a registration
/// failure the host reports.
#[doc(hidden)]
pub fn __run_registration(registrar: &mut Registrar, register: fn(&mut Registrar)) {
    if registrar.kind == OriginKind::Library {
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
        let mut same = Registrar::new("libsame.so", OriginKind::InProcess, hostlog::host_logger());
        __run_registration(&mut same, nothing);
        assert_eq!(same.failure, None, "the same copy hashes alike");
        let mut r = Registrar::new("libother.so", OriginKind::InProcess, hostlog::host_logger());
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
