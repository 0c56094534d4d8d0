//! Plugin registries: what manifests can name.
//!
//! Five kinds of things are plugins: robot modules, tasks, constraints, FSM states and
//! observers. Each is registered under a name with a factory, its configuration schema,
//! and its *origin* (the crate that registered it, or the library it was loaded from) for
//! `tact plugins list`.
//!
//! # One registration function
//! A plugin crate writes `fn register(r: &mut Registrar)` and registers its types in it:
//! `r.task::<PostureTask>()`, `r.constraint::<…>()`, `r.state::<…>()`,
//! `r.observer::<…>()`, `r.robot::<…>()` for types implementing the per-kind traits
//! ([`TaskType`], [`ConstraintType`], [`StateType`], [`ObserverType`], [`RobotType`]:
//! a `TYPE_NAME`, a typed `Config` and a constructor from it), or `r.task_fn(name, make)`
//! and siblings with a raw factory for a configuration that is not typed yet (it then has
//! no schema). The crate then ends with one line:
//! - linked into the `tact` binary: [`register_plugin!`](crate::register_plugin)`(register);`
//!   (collected by `inventory`; the host runs every such function once, at first lookup);
//! - built as a `cdylib` loaded at run time: [`export_plugin!`](crate::export_plugin)`(register);`.
//!
//! The registry keeps each type's configuration schema ([`schema`]) for
//! `tact plugins list --schema NAME`.
//!
//! # Dynamic plugins
//! The host opens a `cdylib` plugin with [`load_plugin`]. The exported
//! entry points are:
//! - `extern "C" fn tact_plugin_abi() -> *const c_char`: the NUL-terminated
//!   [`ABI_STAMP`] the plugin was built with,
//!   `"tact-framework <version> (source <hash>); <rustc --version>"`. The host reads it
//!   first and refuses any mismatch.
//! - `fn tact_plugin_register(&mut Registrar)`, with the **Rust** ABI. Rust has no stable
//!   ABI; passing `&mut Registrar`, trait objects and `toml::Table`s across is sound only
//!   because the stamp guarantees that both sides were compiled by the same compiler from
//!   the same framework version and source. Two more conditions the stamp cannot see: build the plugin
//!   with tact's `Cargo.lock` (same versions of shared dependencies such as `toml` and
//!   `nalgebra`), and keep the system allocator and `panic = "unwind"` on both sides.
//!
//! A plugin library carries its own copy of tact-framework and of the standard library.
//! Consequences, handled here: log lines go through the host's [`HostLogger`]; a panic
//! in a plugin state or observer is caught inside the plugin (see `guard`); the datastore
//! hashes its keys with a fixed seed, not a per-copy static one, so both copies find the
//! same entries; and `TypeId`s of non-std types differ between the copies, so a plugin
//! must not downcast objects the host created (`Any` downcasts of a host-made task, or of
//! a host-made `DVector` or `DeviceSet` in the datastore, fail; `f64`, `bool`, `String`
//! and other std types cross, std being one build on both sides). Inside a device set the
//! devices are told apart by enum variant, not `TypeId` (see [`crate::devices`]).
//!
//! Libraries are never unloaded: registrations hold function pointers and vtables into
//! them, so they live for the whole process.

mod abi;
pub mod agent_kind;
mod builtin;
mod dynamic;
mod dynlib;
mod guard;
pub mod helpers;
mod hostlog;
pub mod interface_kind;
mod kinds;
mod libfile;
pub mod prelude;
mod registrar;

pub use abi::{stamp_matches, StampParts, ABI_STAMP, ABI_STAMP_C};
pub use agent_kind::{agent_types, find_agent, make_agent, AgentRegistration};
pub use dynamic::{load_plugin, loaded_plugins, register_in_process, LoadedPlugin};
pub use helpers::{joint_at, publish, robot_or_first, JointAt};
pub use hostlog::{
    error, info, log, set_log_sink, stderr_sink, warn, HostLogger, LogLevel, LogSink,
};
pub use interface_kind::{
    config_error_path, find_interface, interface_factory, interface_types, InterfaceFactory,
    InterfaceRegistration, KinematicConfig, KINEMATIC_INTERFACE,
};
pub use kinds::{AgentType, ConstraintType, ObserverType, RobotType, StateType, TaskType};
pub use registrar::{__run_registration, Registrar};

use guard::OriginKind;
use registrar::{Entry, Maker};

pub(crate) use guard::panic_message;

use std::fmt;
use std::path::PathBuf;
use std::sync::OnceLock;

use crate::config::ConfigError;
use crate::controller::Controller;
use crate::fsm::{closest_name, FactoryError, State, StateError, StateFactory, StateSpec};
use crate::observers::Observer;
use crate::qp::constraint::Constraint;
use crate::qp::task::Task;
use crate::robot::RobotModule;
use toml::Table;

/// Builds a task from its name and TOML configuration.
pub type TaskFactory = fn(name: &str, config: &Table) -> Result<Box<dyn Task>, ConfigError>;

/// Builds a constraint from its name and TOML configuration.
pub type ConstraintFactory =
    fn(name: &str, config: &Table) -> Result<Box<dyn Constraint>, ConfigError>;

/// Builds an FSM state from its resolved spec; the factory then applies the config.
pub type StateCtor = fn(&StateSpec<Controller>) -> Result<Box<dyn State<Controller>>, StateError>;

/// Builds an observer from its name and TOML configuration.
pub type ObserverFactory = fn(name: &str, config: &Table) -> Result<Box<dyn Observer>, ConfigError>;

/// Builds a robot module.
pub type RobotModuleFactory = fn() -> Box<dyn RobotModule>;

/// The JSON schema of a registered type's configuration.
pub type SchemaFn = fn() -> schemars::Schema;

/// A registered task type, as [`task_factory`] finds it.
#[derive(Clone)]
pub struct TaskRegistration {
    /// Type name used in manifests (`type = "posture"`).
    pub type_name: &'static str,
    /// Crate or library that registered it.
    pub origin: &'static str,
    /// The factory.
    pub make: TaskFactory,
}

/// A registered constraint type, as [`constraint_factory`] finds it.
#[derive(Clone)]
pub struct ConstraintRegistration {
    /// Type name used in manifests.
    pub type_name: &'static str,
    /// Crate or library that registered it.
    pub origin: &'static str,
    /// The factory.
    pub make: ConstraintFactory,
}

/// A crate linked into the binary and its registration function (see
/// [`register_plugin!`](crate::register_plugin)).
pub struct StaticPlugin {
    /// The crate's name.
    pub origin: &'static str,
    /// Its registration function.
    pub register: fn(&mut Registrar),
}

inventory::collect!(StaticPlugin);

/// Registers a crate linked into the `tact` binary: `register_plugin!(register)` with
/// `fn register(r: &mut Registrar)`, the same function a dynamic plugin passes to
/// [`export_plugin!`](crate::export_plugin).
///
/// The host runs every such function once, at the first lookup. The function must only
/// register: it must not look registrations up (the registry is being built).
#[macro_export]
macro_rules! register_plugin {
    ($register:path) => {
        $crate::inventory::submit! {
            $crate::plugin::StaticPlugin {
                origin: env!("CARGO_PKG_NAME"),
                register: $register,
            }
        }
    };
}

/// Exports a dynamic plugin from a `cdylib` crate: `export_plugin!(register)` with
/// `fn register(r: &mut Registrar)`.
///
/// Defines the two entry points the host looks up, `tact_plugin_abi` (C ABI, the stamp)
/// and `tact_plugin_register` (Rust ABI, sound only under a matching stamp; see the
/// [`plugin`](crate::plugin) module docs). Use it once per library.
#[macro_export]
macro_rules! export_plugin {
    ($register:path) => {
        /// The ABI stamp of the tact-framework this plugin was built against.
        #[unsafe(no_mangle)]
        pub extern "C" fn tact_plugin_abi() -> *const ::std::os::raw::c_char {
            $crate::plugin::ABI_STAMP_C.as_ptr()
        }

        /// Registers this plugin's factories into the host's registrar (Rust ABI).
        #[unsafe(no_mangle)]
        pub fn tact_plugin_register(registrar: &mut $crate::plugin::Registrar) {
            $crate::plugin::__run_registration(registrar, $register);
        }
    };
}

/// The kinds of plugin registrations.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Kind {
    /// A robot module.
    Robot,
    /// A task type.
    Task,
    /// A constraint type.
    Constraint,
    /// An FSM state type.
    State,
    /// An observer type.
    Observer,
    /// An interface type (simulator, robot bridge).
    Interface,
    /// A simulation agent type (a scripted person of a simulated scene).
    Agent,
}

impl Kind {
    /// Every kind, in listing order.
    pub const ALL: [Kind; 7] = [
        Kind::Robot,
        Kind::Task,
        Kind::Constraint,
        Kind::State,
        Kind::Observer,
        Kind::Interface,
        Kind::Agent,
    ];

    /// The plural heading used by `tact plugins list` (`robots`, `tasks`, …).
    pub fn plural(self) -> &'static str {
        match self {
            Kind::Robot => "robots",
            Kind::Task => "tasks",
            Kind::Constraint => "constraints",
            Kind::State => "states",
            Kind::Observer => "observers",
            Kind::Interface => "interfaces",
            Kind::Agent => "agents",
        }
    }
}

impl fmt::Display for Kind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Kind::Robot => "robot module",
            Kind::Task => "task type",
            Kind::Constraint => "constraint type",
            Kind::State => "state type",
            Kind::Observer => "observer type",
            Kind::Interface => "interface type",
            Kind::Agent => "agent type",
        })
    }
}

/// Where a registration comes from.
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord)]
pub enum Origin {
    /// Built into the framework's FSM (`Pause`, `Parallel`, `Meta`).
    Builtin,
    /// A crate linked into the binary (static registration).
    Crate(&'static str),
    /// A library loaded at run time, by path (or a label given to [`register_in_process`]).
    Library(&'static str),
}

impl fmt::Display for Origin {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Origin::Builtin => f.write_str("tact-framework (built-in)"),
            Origin::Crate(c) | Origin::Library(c) => f.write_str(c),
        }
    }
}

/// One registered name, for listings.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Registration {
    /// What kind of thing it is.
    pub kind: Kind,
    /// The name manifests use.
    pub name: &'static str,
    /// Where it comes from.
    pub origin: Origin,
    /// Whether its configuration has a schema ([`schema`]); false for raw factories.
    pub has_schema: bool,
}

/// A plugin could not be loaded, or a name could not be resolved.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PluginError {
    /// The path does not exist or cannot be resolved.
    #[error("plugin `{}`: {message}", .path.display())]
    NotFound {
        /// The path as given.
        path: PathBuf,
        /// Why it cannot be used.
        message: String,
    },
    /// The file is not a complete shared library for this machine (checked before loading).
    #[error("plugin `{}` is not a loadable shared library: {message}", .path.display())]
    NotALibrary {
        /// The file.
        path: PathBuf,
        /// What is wrong with it.
        message: String,
    },
    /// The dynamic loader refused the library.
    #[error("plugin `{}` could not be opened: {message}", .path.display())]
    Open {
        /// The library.
        path: PathBuf,
        /// The loader's message.
        message: String,
    },
    /// The library lacks an entry point.
    #[error("`{}` is not a tact plugin: it exports no `{symbol}` (build it as a cdylib that calls `tact_framework::export_plugin!`)", .path.display())]
    NotAPlugin {
        /// The library.
        path: PathBuf,
        /// The missing symbol.
        symbol: &'static str,
    },
    /// The plugin was built with another framework version or compiler.
    #[error("{}", abi_message(.path, .plugin, .host))]
    AbiMismatch {
        /// The library.
        path: PathBuf,
        /// The plugin's stamp.
        plugin: String,
        /// This host's stamp.
        host: &'static str,
    },
    /// The plugin's registration function failed.
    #[error("plugin `{}`: {message}", .path.display())]
    RegisterFailed {
        /// The library.
        path: PathBuf,
        /// What happened.
        message: String,
    },
    /// A name registered twice.
    #[error("{kind} `{name}` is registered twice: by {first} and by {second}")]
    Duplicate {
        /// The kind of the name.
        kind: Kind,
        /// The name.
        name: String,
        /// The first registration's origin.
        first: String,
        /// The second registration's origin.
        second: String,
    },
    /// A name nothing registered.
    #[error("unknown {kind} `{name}`{}", unknown_tail_of(.name, .known))]
    Unknown {
        /// The kind looked up.
        kind: Kind,
        /// The missing name.
        name: String,
        /// The closest registered name, when near enough to be a typo.
        closest: Option<String>,
        /// Every registered name of that kind, sorted.
        known: Vec<String>,
    },
    /// A factory refused its configuration.
    #[error(transparent)]
    Config(#[from] ConfigError),
}

fn abi_message(path: &std::path::Path, plugin: &str, host: &str) -> String {
    let p = StampParts::parse(plugin);
    let h = StampParts::parse(host);
    format!(
        "plugin `{}` was built with {} / {} but this tact has {} / {} — rebuild the plugin \
         with `cargo build --release` against {} using {} (the same toolchain as tact: \
         plugins share Rust types with it, which is only sound with the same compiler and \
         framework). The source hash is not a git commit: it hashes the files of \
         tact-framework's `src/`, and `tact --version` prints it; the plugin's source is a \
         checkout whose `tact --version` shows {} (candidates: `git log --all --format=%H \
         -- framework/src`)",
        path.display(),
        p.framework,
        p.rustc,
        h.framework,
        h.rustc,
        h.framework,
        h.rustc,
        p.framework
    )
}

fn unknown_tail_of(name: &str, known: &[String]) -> String {
    let known: Vec<&str> = known.iter().map(String::as_str).collect();
    crate::config::unknown_tail(name, &known)
}

/// The registrations of every linked crate, run once into registrars.
fn static_entries() -> &'static [Entry] {
    static STATIC: OnceLock<Vec<Entry>> = OnceLock::new();
    STATIC.get_or_init(|| {
        let mut all = Vec::new();
        for p in inventory::iter::<StaticPlugin> {
            let mut r = Registrar::new(p.origin, OriginKind::Crate, hostlog::host_logger());
            __run_registration(&mut r, p.register);
            match r.failure {
                Some(f) => hostlog::error(&format!("crate `{}` registers nothing: {f}", p.origin)),
                None => all.extend(r.entries),
            }
        }
        all
    })
}

/// The registration of `name` as a `kind` (static first, then dynamic).
pub(crate) fn find(kind: Kind, name: &str) -> Option<Entry> {
    static_entries()
        .iter()
        .find(|e| e.kind() == kind && e.name == name)
        .cloned()
        .or_else(|| dynamic::find(kind, name))
}

/// How an entry shows in listings.
pub(crate) fn registration_of(e: &Entry) -> Registration {
    Registration {
        kind: e.kind(),
        name: e.name,
        origin: match e.origin_kind {
            OriginKind::Crate => Origin::Crate(e.origin),
            OriginKind::Library | OriginKind::InProcess => Origin::Library(e.origin),
        },
        has_schema: e.schema.is_some(),
    }
}

/// The configuration schema of registered type `name` of `kind`: `Ok(None)` when it is
/// registered without one (a raw factory), an unknown-name error when nothing is.
pub fn schema(kind: Kind, name: &str) -> Result<Option<schemars::Schema>, PluginError> {
    if kind == Kind::State {
        if let Some(s) = crate::fsm::builtin_schema(name) {
            return Ok(Some(s));
        }
    }
    let e = find(kind, name).ok_or_else(|| unknown(kind, name))?;
    Ok(e.schema.map(|f| f()))
}

pub(crate) fn unknown(kind: Kind, name: &str) -> PluginError {
    let mut known: Vec<String> = registrations()
        .into_iter()
        .filter(|r| r.kind == kind)
        .map(|r| r.name.to_string())
        .collect();
    known.sort();
    known.dedup();
    PluginError::Unknown {
        kind,
        name: name.to_string(),
        closest: closest_name(name, known.iter().map(String::as_str)),
        known,
    }
}

/// The registered task factory for `type_name` (static or dynamic).
pub fn task_factory(type_name: &str) -> Option<TaskRegistration> {
    match find(Kind::Task, type_name)? {
        Entry {
            name,
            origin,
            make: Maker::Task(make),
            ..
        } => Some(TaskRegistration {
            type_name: name,
            origin,
            make,
        }),
        _ => None,
    }
}

/// The registered constraint factory for `type_name` (static or dynamic).
pub fn constraint_factory(type_name: &str) -> Option<ConstraintRegistration> {
    match find(Kind::Constraint, type_name)? {
        Entry {
            name,
            origin,
            make: Maker::Constraint(make),
            ..
        } => Some(ConstraintRegistration {
            type_name: name,
            origin,
            make,
        }),
        _ => None,
    }
}

/// Every registered task type name (static and dynamic), sorted.
pub fn task_types() -> Vec<&'static str> {
    names_of(Kind::Task)
}

/// Every registered constraint type name (static and dynamic), sorted.
pub fn constraint_types() -> Vec<&'static str> {
    names_of(Kind::Constraint)
}

/// Every registered FSM state type name (built-in, static and dynamic), sorted.
pub fn state_types() -> Vec<&'static str> {
    names_of(Kind::State)
}

/// Every registered observer type name (static and dynamic), sorted.
pub fn observer_types() -> Vec<&'static str> {
    names_of(Kind::Observer)
}

/// Every registered robot module name (static and dynamic), sorted.
pub fn robot_module_names() -> Vec<&'static str> {
    names_of(Kind::Robot)
}

pub(crate) fn names_of(kind: Kind) -> Vec<&'static str> {
    let mut v: Vec<&'static str> = registrations()
        .into_iter()
        .filter(|r| r.kind == kind)
        .map(|r| r.name)
        .collect();
    v.sort_unstable();
    v.dedup();
    v
}

/// Builds a task of registered type `type_name`.
pub fn make_task(
    type_name: &str,
    name: &str,
    config: &Table,
) -> Result<Box<dyn Task>, PluginError> {
    let r = task_factory(type_name).ok_or_else(|| unknown(Kind::Task, type_name))?;
    Ok((r.make)(name, config)?)
}

/// Builds a constraint of registered type `type_name`.
pub fn make_constraint(
    type_name: &str,
    name: &str,
    config: &Table,
) -> Result<Box<dyn Constraint>, PluginError> {
    let r = constraint_factory(type_name).ok_or_else(|| unknown(Kind::Constraint, type_name))?;
    Ok((r.make)(name, config)?)
}

/// Builds an observer of registered type `type_name` (static or dynamic).
pub fn make_observer(
    type_name: &str,
    name: &str,
    config: &Table,
) -> Result<Box<dyn Observer>, PluginError> {
    match find(Kind::Observer, type_name) {
        Some(Entry {
            make: Maker::Observer(make),
            ..
        }) => {
            // The pipeline's `type` is the registry's business, not the observer's.
            let mut own = config.clone();
            own.remove("type");
            Ok(make(name, &own)?)
        }
        _ => Err(unknown(Kind::Observer, type_name)),
    }
}

/// The robot module registered under `name` (static or dynamic).
pub fn robot_module(name: &str) -> Result<Box<dyn RobotModule>, PluginError> {
    match find(Kind::Robot, name) {
        Some(Entry {
            make: Maker::Robot(make),
            ..
        }) => Ok(make()),
        _ => Err(unknown(Kind::Robot, name)),
    }
}

/// Registers every static and dynamic state type into `factory` (built-ins not included:
/// see [`state_factory`]). Every state is wrapped so that a panic names its origin.
pub fn register_states(factory: &mut StateFactory<Controller>) -> Result<(), PluginError> {
    let stat = static_entries()
        .iter()
        .filter(|e| e.kind() == Kind::State)
        .cloned();
    for e in stat.chain(dynamic::entries_of(Kind::State)) {
        if let Maker::State(make) = e.make {
            factory
                .register(e.name, move |spec| make(spec))
                .map_err(|err| duplicate_state(err, e.name, e.origin))?;
        }
    }
    Ok(())
}

fn duplicate_state(e: FactoryError, name: &str, second: &str) -> PluginError {
    match e {
        FactoryError::Duplicate(_) => PluginError::Duplicate {
            kind: Kind::State,
            name: name.to_string(),
            first: other_origin(Kind::State, name, second),
            second: second.to_string(),
        },
        other => PluginError::RegisterFailed {
            path: PathBuf::from(second),
            message: other.to_string(),
        },
    }
}

/// The origin of a registration of `name` other than `not`, for duplicate messages.
fn other_origin(kind: Kind, name: &str, not: &str) -> String {
    registrations()
        .into_iter()
        .filter(|r| r.kind == kind && r.name == name)
        .map(|r| r.origin.to_string())
        .find(|o| o != not)
        .unwrap_or_else(|| not.to_string())
}

/// A state factory holding the built-in states and every registered state type.
pub fn state_factory() -> Result<StateFactory<Controller>, PluginError> {
    let mut f = StateFactory::with_builtins();
    register_states(&mut f)?;
    Ok(f)
}

/// Every registration (built-in, static and dynamic), sorted by kind, then name.
pub fn registrations() -> Vec<Registration> {
    let mut v = static_registrations();
    v.extend(dynamic::registrations_runtime());
    v.sort_by(|a, b| (a.kind, a.name, &a.origin).cmp(&(b.kind, b.name, &b.origin)));
    v
}

/// The built-in and compile-time registrations, unsorted.
pub(crate) fn static_registrations() -> Vec<Registration> {
    let mut v: Vec<Registration> = ["Meta", "Parallel", "Pause"]
        .map(|name| Registration {
            kind: Kind::State,
            name,
            origin: Origin::Builtin,
            has_schema: crate::fsm::builtin_schema(name).is_some(),
        })
        .into();
    v.extend(static_entries().iter().map(registration_of));
    v
}

/// Names registered more than once (by two crates, or a crate and a library); empty when
/// the registry is sound. Dynamic duplicates are refused at load time, so these come from
/// static crates, which cannot be refused.
pub fn duplicates() -> Vec<PluginError> {
    let all = registrations();
    all.windows(2)
        .filter(|w| w[0].kind == w[1].kind && w[0].name == w[1].name)
        .map(|w| PluginError::Duplicate {
            kind: w[0].kind,
            name: w[0].name.to_string(),
            first: w[0].origin.to_string(),
            second: w[1].origin.to_string(),
        })
        .collect()
}
