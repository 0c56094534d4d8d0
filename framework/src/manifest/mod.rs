//! Controller manifests: a TOML file that names robots, constraints, tasks, contacts,
//! observers, the simulation, FSM states and transitions, and how long to run.
//!
//! ```toml
//! [controller]
//! dt = 0.012              # control period (s); default: the first robot module's
//! duration = 20.0         # stop after this long (s); default: when the FSM finishes
//! solver = "active-set"   # or "clarabel"
//! plugins = []            # shared libraries to load (paths relative to the manifest)
//! interface = "sim"       # a registered interface: "sim" (tact-sim, default), "kinematic", …
//!
//! [[robots]]
//! name = "pepper"
//! module = "pepper"       # a registered robot module, or `urdf = "path.urdf"`
//! root = "planar"         # optional: fixed | free-flyer | planar
//! position = [0, 0, 0]    # initial root position (m)
//! rpy = [0, 0, 0]         # initial root orientation (rad)
//! posture = { HeadPitch = -0.2 }  # initial joint angles over the module's stance (rad)
//! control = "controlled"  # or "observed": sensed only (a person), no QP variables
//!
//! [[constraints]]
//! name = "pepper_limits"
//! type = "joint_limits"
//! robot = "pepper"
//!
//! [[tasks]]               # default tasks, in the QP from the first step
//! name = "pepper_posture"
//! type = "posture"
//! robot = "pepper"
//!
//! [[contacts]]
//! first = "pepper::MobileBase"
//! second = "world"        # or "robot::Surface"
//! kind = "sliding"        # fixed | sliding
//! mask = [false, false, true, true, true, false]   # constrained [vx vy vz wx wy wz]
//!
//! [[observers]]
//! name = "encoders"
//! type = "Encoder"
//!
//! [fsm]
//! init = "Stand"
//! transitions = [["Stand", "OK", "Wave"]]
//!
//! [states.Stand]
//! base = "Posture"
//! posture = "stance"
//!
//! [log]                   # extra log columns (see `runner::RunLogger`)
//! datastore = ["intent.head_to_tablet_angle"]   # f64/bool datastore entries, by key
//! datastore_prefixes = ["contact.pepper."]      # every f64/bool entry under a prefix
//! ```
//!
//! An observed robot (`control = "observed"`) adds no variables to the QP: at the start of
//! every step its control state is set from its measured state (the simulator's person
//! plant, or a tracker) and it is never integrated; collision constraints with it take its
//! measured motion as known. A task, contact or other constraint naming it is refused at
//! load.
//!
//! Every error names the file, line and column, the key path and what was expected; an
//! unknown name lists the registered names with the closest match.
//!
//! # Paths
//!
//! Every path a manifest holds (`controller.plugins`, a robot's `urdf`, an observer's
//! `models`, …) is resolved by [`resolve_path`]: an absolute path is used as it is, a
//! relative one is taken from the manifest's own directory, whatever the current
//! directory is, so `tact run /abs/path/m.toml` works from anywhere.
//!
//! # Load-time validation
//!
//! [`Manifest::build`] and [`crate::runner::Session::open`] check everything that can be
//! checked before the first step: every section and key, every name (robots, joints,
//! frames, surfaces, tasks, states, observers), every state of `[states]` and of the FSM
//! built and configured as the FSM would build it on entry and checked against the
//! controller ([`crate::fsm::State::validate`]), every observer resolved against the
//! controller, every model file and plugin loaded. A state's error is located at the
//! definition that holds the key: its `[fsm.configs]` entry, its own table, or the base
//! definition it inherits the key from.

mod locate;

pub use locate::{line_column, locate, parse_path, Segment};

use crate::config::{Config, ConfigError};
use crate::contact::{Contact, ContactKind, ContactSide};
use crate::controller::Controller;
use crate::fsm::{closest_name, Fsm, FsmConfig, StateError, StateErrorKind, StateFactory};
use crate::model::RootJoint;
use crate::observers::ObserverError;
use crate::qp::{ActiveSetSolver, ClarabelSolver};
use crate::robot::{robot_module_names, Robot};
use crate::tasks::{constraint_from_config, task_from_config};
use nalgebra::{DVector, UnitQuaternion, Vector3};
use std::cell::RefCell;
use std::collections::HashSet;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use thiserror::Error;
use toml::{Table, Value};

/// A manifest problem, located in the file.
#[derive(Debug, Error, Clone, PartialEq)]
#[error("{file}:{line}:{column}: {message}")]
pub struct ManifestError {
    /// The manifest path.
    pub file: String,
    /// 1-based line (0 if unknown).
    pub line: usize,
    /// 1-based column (0 if unknown).
    pub column: usize,
    /// Dotted key path (`tasks[1].stiffness`), empty for file-level errors.
    pub key: String,
    /// What is wrong.
    pub message: String,
}

/// The interface a manifest runs on when `[controller] interface` is absent.
pub const DEFAULT_INTERFACE: &str = "sim";

/// An observer named in the manifest, built by the runner from the observer registry.
#[derive(Clone, Debug, PartialEq)]
pub struct ObserverSpec {
    /// Instance name.
    pub name: String,
    /// Registered type.
    pub type_name: String,
    /// Its table.
    pub config: Table,
    /// Key path in the manifest (for errors).
    pub key: String,
}

/// A parsed manifest: its text, its path and its top-level table.
#[derive(Clone, Debug)]
pub struct Manifest {
    /// Where it was read from.
    pub path: PathBuf,
    /// The raw text (kept for logs and error positions).
    pub source: String,
    /// The parsed document.
    pub table: Table,
}

/// What a manifest builds.
pub struct Loaded {
    /// The controller with robots, default tasks, constraints and contacts.
    pub controller: Controller,
    /// The FSM, if the manifest has one.
    pub fsm: Option<Fsm<Controller>>,
    /// Observers to build, in pipeline order.
    pub observers: Vec<ObserverSpec>,
    /// The `[simulation]` table (empty if absent).
    pub simulation: Table,
    /// The registered interface type to run on (`[controller] interface`); resolved when
    /// a session opens, where the registry is complete.
    pub interface: String,
    /// Run duration (s), if set.
    pub duration: Option<f64>,
    /// Shared-library plugins to load, resolved against the manifest's folder.
    pub plugins: Vec<PathBuf>,
    /// Extra log columns from the `[log]` section.
    pub log: LogSpec,
}

/// The `[log]` section: datastore entries to log as numeric columns.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct LogSpec {
    /// Keys of `f64` or `bool` entries, each logged as a column named by the key.
    pub datastore: Vec<String>,
    /// Prefixes: every `f64`/`bool` entry whose key starts with one, as present at the
    /// first logged step, is logged too (sorted by key).
    pub datastore_prefixes: Vec<String>,
}

thread_local! {
    // The directory of the manifest being opened on this thread (see `resolve_path`).
    static BASE_DIR: RefCell<Option<PathBuf>> = const { RefCell::new(None) };
}

/// Resolves a path written in a manifest: an absolute path as it is, a relative one
/// against the directory of the manifest being opened on this thread (inside
/// [`Manifest::enter_dir`], which [`crate::runner::Session::open`] holds while it builds
/// observers, states and the simulator), else against the current directory.
///
/// Factories that read a file named in their table (an observer's `models`, …) call this,
/// so that every path of a manifest follows the same rule.
pub fn resolve_path(path: impl AsRef<Path>) -> PathBuf {
    let path = path.as_ref();
    if path.is_absolute() {
        return path.to_path_buf();
    }
    BASE_DIR.with(|b| match &*b.borrow() {
        Some(dir) => dir.join(path),
        None => path.to_path_buf(),
    })
}

/// While alive, [`resolve_path`] resolves against a manifest's directory on this thread.
#[must_use = "the directory applies only while the scope is alive"]
pub struct DirScope {
    previous: Option<PathBuf>,
}

impl Drop for DirScope {
    fn drop(&mut self) {
        let previous = self.previous.take();
        BASE_DIR.with(|b| *b.borrow_mut() = previous);
    }
}

/// Valid control periods (s): from 0.1 ms (10 kHz, beyond any humanoid's servo loop) to
/// 1 s (slower than that no feedback controller of a moving robot is meaningful).
pub const DT_RANGE: (f64, f64) = (1e-4, 1.0);

/// The longest run (s), about 11.6 days: beyond it step counts and times lose precision
/// nobody needs, and a typo (`duration = 1e300`) would run for ever.
pub const MAX_DURATION: f64 = 1e6;

const TOP_KEYS: &[&str] = &[
    "controller",
    "robots",
    "constraints",
    "tasks",
    "contacts",
    "observers",
    "simulation",
    "interface",
    "fsm",
    "states",
    "log",
];

impl Manifest {
    /// Reads and parses a manifest file.
    pub fn load(path: impl AsRef<Path>) -> Result<Manifest, ManifestError> {
        let path = path.as_ref();
        let source = std::fs::read_to_string(path).map_err(|e| ManifestError {
            file: path.display().to_string(),
            line: 0,
            column: 0,
            key: String::new(),
            message: format!("cannot read: {e}"),
        })?;
        Self::parse(path, source)
    }

    /// Parses manifest text that claims to come from `path`.
    pub fn parse(path: impl AsRef<Path>, source: String) -> Result<Manifest, ManifestError> {
        let path = path.as_ref().to_path_buf();
        let table: Table = match toml::from_str(&source) {
            Ok(t) => t,
            Err(e) => {
                let (line, column) = e
                    .span()
                    .map(|s| line_column(&source, s.start))
                    .unwrap_or((0, 0));
                return Err(ManifestError {
                    file: path.display().to_string(),
                    line,
                    column,
                    key: String::new(),
                    message: format!("invalid TOML: {}", e.message()),
                });
            }
        };
        let m = Manifest {
            path,
            source,
            table,
        };
        for k in m.table.keys() {
            if !TOP_KEYS.contains(&k.as_str()) {
                let hint = closest_name(k, TOP_KEYS.iter().copied())
                    .map(|c| format!(" (did you mean `{c}`?)"))
                    .unwrap_or_default();
                return Err(m.error(
                    k,
                    format!(
                        "unknown section{hint}; known sections: {}",
                        TOP_KEYS.join(", ")
                    ),
                ));
            }
        }
        Ok(m)
    }

    /// The directory relative paths of this manifest are resolved against.
    pub fn dir(&self) -> &Path {
        match self.path.parent() {
            Some(p) if !p.as_os_str().is_empty() => p,
            _ => Path::new("."),
        }
    }

    /// `path` as written in this manifest, resolved (see [`resolve_path`]).
    pub fn resolve(&self, path: impl AsRef<Path>) -> PathBuf {
        let path = path.as_ref();
        if path.is_absolute() {
            path.to_path_buf()
        } else {
            self.dir().join(path)
        }
    }

    /// Makes [`resolve_path`] resolve against this manifest's directory on this thread
    /// until the returned scope is dropped.
    pub fn enter_dir(&self) -> DirScope {
        let dir = self.dir().to_path_buf();
        let previous = BASE_DIR.with(|b| b.borrow_mut().replace(dir));
        DirScope { previous }
    }

    /// Whether key path `key` is present in the document.
    pub fn has_key(&self, key: &str) -> bool {
        let mut value: Option<&Value> = None;
        let mut table = Some(&self.table);
        for seg in parse_path(key) {
            let next = match (seg, table, value) {
                (Segment::Key(k), Some(t), _) => t.get(&k),
                (Segment::Key(k), None, Some(Value::Table(t))) => t.get(&k),
                (Segment::Index(i), None, Some(Value::Array(a))) => a.get(i),
                _ => None,
            };
            match next {
                Some(v) => {
                    value = Some(v);
                    table = None;
                }
                None => return false,
            }
        }
        true
    }

    /// An error at key path `key`, located in the text.
    pub fn error(&self, key: &str, message: impl Into<String>) -> ManifestError {
        let (line, column) = locate(&self.source, &parse_path(key)).unwrap_or((0, 0));
        ManifestError {
            file: self.path.display().to_string(),
            line,
            column,
            key: key.to_string(),
            message: if key.is_empty() {
                message.into()
            } else {
                format!("key `{key}`: {}", message.into())
            },
        }
    }

    /// A [`ConfigError`] from the table at `prefix`, located.
    fn config_error(&self, prefix: &str, e: ConfigError) -> ManifestError {
        let key = if prefix.is_empty() {
            e.key.clone()
        } else if e.key.is_empty() {
            prefix.to_string()
        } else {
            // A sub-table named in the owner (`constraint 'c' `environment[5]``) holds the
            // key when it is there.
            let sub: Vec<&str> = e.owner.split('`').skip(1).step_by(2).collect();
            let nested = format!("{prefix}.{}.{}", sub.join("."), e.key);
            if !sub.is_empty() && self.has_key(&nested) {
                nested
            } else {
                format!("{prefix}.{}", e.key)
            }
        };
        self.error(&key, format!("{} ({})", e.message, e.owner))
    }

    fn array_of_tables(&self, key: &str) -> Result<Vec<(String, &Table)>, ManifestError> {
        match self.table.get(key) {
            None => Ok(Vec::new()),
            Some(Value::Array(a)) => a
                .iter()
                .enumerate()
                .map(|(i, v)| match v {
                    Value::Table(t) => Ok((format!("{key}[{i}]"), t)),
                    other => Err(self.error(
                        &format!("{key}[{i}]"),
                        format!("expected a table, found {}", other.type_str()),
                    )),
                })
                .collect(),
            Some(other) => Err(self.error(
                key,
                format!(
                    "expected an array of tables ([[{key}]]), found {}",
                    other.type_str()
                ),
            )),
        }
    }

    fn name_of(&self, path: &str, t: &Table) -> Result<String, ManifestError> {
        match t.get("name") {
            Some(Value::String(s)) if !s.is_empty() => Ok(s.clone()),
            Some(other) => Err(self.error(
                &format!("{path}.name"),
                format!("expected a non-empty string, found {}", other.type_str()),
            )),
            None => Err(self.error(
                &format!("{path}.name"),
                "missing (every entry needs a name)",
            )),
        }
    }

    /// The `controller.plugins` paths, resolved against the manifest's folder.
    pub fn plugin_paths(&self) -> Result<Vec<PathBuf>, ManifestError> {
        let Some(Value::Table(t)) = self.table.get("controller") else {
            return Ok(Vec::new());
        };
        Ok(Config::new("[controller]", t)
            .opt_string_list("plugins")
            .map_err(|e| self.config_error("controller", e))?
            .unwrap_or_default()
            .into_iter()
            .map(|p| self.resolve(p))
            .collect())
    }

    /// Builds the controller, the FSM and the rest; `factory` holds every state type.
    pub fn build(&self, factory: StateFactory<Controller>) -> Result<Loaded, ManifestError> {
        let empty = Table::new();
        let ctl_table = match self.table.get("controller") {
            Some(Value::Table(t)) => t,
            Some(other) => {
                return Err(self.error(
                    "controller",
                    format!("expected a table, found {}", other.type_str()),
                ))
            }
            None => &empty,
        };
        let c = Config::new("[controller]", ctl_table);
        c.check_keys(&["dt", "duration", "solver", "plugins", "interface"])
            .map_err(|e| self.config_error("controller", e))?;

        // Robots first: the default period comes from the first module.
        let mut robots = Vec::new();
        let mut module_dt = None;
        for (path, t) in self.array_of_tables("robots")? {
            let (robot, dt) = self.build_robot(&path, t)?;
            if robots.iter().any(|r: &Robot| r.name == robot.name) {
                return Err(self.error(
                    &format!("{path}.name"),
                    format!("duplicate robot name '{}'", robot.name),
                ));
            }
            module_dt = module_dt.or(dt);
            robots.push(robot);
        }
        if robots.is_empty() {
            return Err(self.error("robots", "a controller needs at least one [[robots]] entry"));
        }
        let dt = match c
            .opt_f64("dt")
            .map_err(|e| self.config_error("controller", e))?
        {
            Some(dt) if (DT_RANGE.0..=DT_RANGE.1).contains(&dt) => dt,
            Some(dt) => {
                return Err(self.error(
                    "controller.dt",
                    format!(
                        "the control period must be in [{:e}, {}] s, found {dt}",
                        DT_RANGE.0, DT_RANGE.1
                    ),
                ))
            }
            None => module_dt.unwrap_or(0.005),
        };
        let mut controller = Controller::new(dt);
        match c
            .opt_str("solver")
            .map_err(|e| self.config_error("controller", e))?
        {
            None | Some("active-set") => controller.set_solver(Box::new(ActiveSetSolver::new())),
            Some("clarabel") => controller.set_solver(Box::new(ClarabelSolver::new())),
            Some(other) => {
                return Err(self.error(
                    "controller.solver",
                    format!("unknown solver '{other}'; expected active-set or clarabel"),
                ))
            }
        }
        let interface = c
            .opt_str("interface")
            .map_err(|e| self.config_error("controller", e))?
            .unwrap_or(DEFAULT_INTERFACE)
            .to_string();
        let duration = match c
            .opt_f64("duration")
            .map_err(|e| self.config_error("controller", e))?
        {
            Some(d) if d > 0.0 && d <= MAX_DURATION => Some(d),
            Some(d) => {
                return Err(self.error(
                    "controller.duration",
                    format!("must be in (0, {MAX_DURATION:e}] s, found {d}"),
                ))
            }
            None => None,
        };
        let plugins = self.plugin_paths()?;
        for r in robots {
            controller.add_robot(r);
        }

        for (path, t) in self.array_of_tables("constraints")? {
            let name = self.name_of(&path, t)?;
            let k = constraint_from_config(&name, &without_name(t))
                .map_err(|e| self.config_error(&path, e))?;
            controller
                .add_constraint(k)
                .map_err(|e| self.error(&format!("{path}.name"), e.to_string()))?;
        }
        for (path, t) in self.array_of_tables("tasks")? {
            let name = self.name_of(&path, t)?;
            let (task, completion) = task_from_config(&name, &without_name(t))
                .map_err(|e| self.config_error(&path, e))?;
            controller
                .add_task(task, completion)
                .map_err(|e| self.error(&format!("{path}.name"), e.to_string()))?;
        }
        let contacts = self.array_of_tables("contacts")?;
        for (path, t) in &contacts {
            let contact = self.build_contact(path, t, &controller)?;
            controller.add_contact(contact);
        }
        // Contacts act through the `contact` constraint; add it unless the manifest did.
        let has_contact_constraint = self
            .array_of_tables("constraints")?
            .iter()
            .any(|(_, t)| t.get("type").and_then(Value::as_str) == Some("contact"));
        if !contacts.is_empty() && !has_contact_constraint {
            let mut t = Table::new();
            t.insert("type".into(), Value::String("contact".into()));
            let k = constraint_from_config("contacts", &t)
                .map_err(|e| self.config_error("contacts", e))?;
            controller
                .add_constraint(k)
                .map_err(|e| self.error("contacts", e.to_string()))?;
        }
        let mut observers = Vec::new();
        for (path, t) in self.array_of_tables("observers")? {
            let name = self.name_of(&path, t)?;
            let type_name = Config::new(format!("observer '{name}'"), t)
                .str("type")
                .map_err(|e| self.config_error(&path, e))?
                .to_string();
            observers.push(ObserverSpec {
                name,
                type_name,
                config: without_name(t),
                key: path,
            });
        }
        let simulation = match self.table.get("simulation") {
            Some(Value::Table(t)) => t.clone(),
            Some(other) => {
                return Err(self.error(
                    "simulation",
                    format!("expected a table, found {}", other.type_str()),
                ))
            }
            None => Table::new(),
        };
        // A dry update finds names that only tasks and constraints can check (robots,
        // frames, joints) before anything runs.
        let mut controller = controller;
        // A geometry library can panic on absurd but finite input (a shape at 1e300 m):
        // that is a manifest error, not a crash of `check` or `run`.
        let checked = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| controller.check()))
            .map_err(|p| {
                self.error(
                    "constraints",
                    format!(
                        "checking the tasks and constraints against the robots panicked ({}): \
                         look for absurd positions, sizes or gains",
                        crate::plugin::panic_message(p.as_ref())
                    ),
                )
            })?;
        if let Err(e) = checked {
            let key = match &e {
                crate::controller::StepError::Update(u) => {
                    let section = if u.kind == "task" {
                        "tasks"
                    } else {
                        "constraints"
                    };
                    self.array_of_tables(section)?
                        .iter()
                        .find(|(_, t)| {
                            t.get("name").and_then(Value::as_str) == Some(u.name.as_str())
                        })
                        .map(|(p, _)| p.clone())
                        .unwrap_or_default()
                }
                _ => String::new(),
            };
            return Err(self.entry_error(&key, e.to_string()));
        }
        let log = self.log_spec()?;
        let fsm = self.build_fsm(factory)?;
        Ok(Loaded {
            controller,
            fsm,
            observers,
            simulation,
            interface,
            duration,
            plugins,
            log,
        })
    }

    /// Reads and checks the `[log]` section (empty when absent).
    pub fn log_spec(&self) -> Result<LogSpec, ManifestError> {
        let t = match self.table.get("log") {
            None => return Ok(LogSpec::default()),
            Some(Value::Table(t)) => t,
            Some(other) => {
                return Err(self.error(
                    "log",
                    format!("expected a table ([log]), found {}", other.type_str()),
                ))
            }
        };
        let c = Config::new("[log]", t);
        c.check_keys(&["datastore", "datastore_prefixes"])
            .map_err(|e| self.config_error("log", e))?;
        let list = |key: &str| -> Result<Vec<String>, ManifestError> {
            let items = c
                .opt_string_list(key)
                .map_err(|e| self.config_error("log", e))?
                .unwrap_or_default();
            // A set: the check stays linear for generated lists of many keys.
            let mut seen: HashSet<&str> = HashSet::with_capacity(items.len());
            for (i, item) in items.iter().enumerate() {
                let at = format!("log.{key}[{i}]");
                if !seen.insert(item.as_str()) {
                    return Err(self.error(&at, format!("\"{item}\" is listed twice")));
                }
                if key == "datastore" {
                    // The key becomes a column name: the log's naming rules apply.
                    if let Err(e) = crate::log::LogSchema::new().number(item, "") {
                        return Err(self.error(&at, format!("not a valid log column: {e}")));
                    }
                } else if item.is_empty()
                    || item.contains('*')
                    || item.chars().any(char::is_control)
                {
                    return Err(self.error(
                        &at,
                        "a prefix must be non-empty, without `*` or control characters",
                    ));
                }
            }
            Ok(items)
        };
        Ok(LogSpec {
            datastore: list("datastore")?,
            datastore_prefixes: list("datastore_prefixes")?,
        })
    }

    fn build_robot(&self, path: &str, t: &Table) -> Result<(Robot, Option<f64>), ManifestError> {
        let name = self.name_of(path, t)?;
        let c = Config::new(format!("robot '{name}'"), t);
        c.check_keys(&[
            "name", "module", "urdf", "root", "position", "rpy", "posture", "control",
        ])
        .map_err(|e| self.config_error(path, e))?;
        let root = match c.opt_str("root").map_err(|e| self.config_error(path, e))? {
            None => None,
            Some(s) => Some(
                s.parse::<RootJoint>()
                    .map_err(|e| self.error(&format!("{path}.root"), e.kind.to_string()))?,
            ),
        };
        let module = c
            .opt_str("module")
            .map_err(|e| self.config_error(path, e))?;
        let urdf = c.opt_str("urdf").map_err(|e| self.config_error(path, e))?;
        let (mut robot, dt) = match (module, urdf) {
            (Some(m), None) => {
                let module = crate::plugin::robot_module(m).ok().ok_or_else(|| {
                    let known = robot_module_names();
                    let hint = closest_name(m, known.iter().copied())
                        .map(|n| format!(" (did you mean '{n}'?)"))
                        .unwrap_or_default();
                    self.error(
                        &format!("{path}.module"),
                        format!(
                            "unknown robot module '{m}'{hint}; registered: {}",
                            known.join(", ")
                        ),
                    )
                })?;
                let dt = module.control_period();
                let robot = Robot::from_module(&name, Arc::from(module), root)
                    .map_err(|e| self.error(&format!("{path}.module"), e.to_string()))?;
                (robot, Some(dt))
            }
            (None, Some(u)) => {
                let p = self.resolve(u);
                let model = crate::Model::from_urdf_file(&p, root.unwrap_or(RootJoint::Fixed))
                    .map_err(|e| self.error(&format!("{path}.urdf"), e.to_string()))?;
                (Robot::from_model(&name, Arc::new(model)), None)
            }
            _ => {
                return Err(self.error(path, "a robot needs exactly one of `module` or `urdf`"));
            }
        };
        let mut q = robot.q.clone();
        let position = c
            .opt_vector3("position")
            .map_err(|e| self.config_error(path, e))?;
        let rpy = c
            .opt_vector3("rpy")
            .map_err(|e| self.config_error(path, e))?;
        for (key, v) in [("position", &position), ("rpy", &rpy)] {
            if let Some(i) = v.iter().flat_map(|v| v.iter()).position(|x| !x.is_finite()) {
                let x = v.map_or(f64::NAN, |v| v[i]);
                return Err(self.error(
                    &format!("{path}.{key}[{i}]"),
                    format!("must be a finite number, found {x}"),
                ));
            }
        }
        if robot.model.root() == RootJoint::Fixed && (position.is_some() || rpy.is_some()) {
            // A welded root is placed by its joint placement in the world.
            let p = position.unwrap_or_else(Vector3::zeros);
            let r = rpy.unwrap_or_else(Vector3::zeros);
            Arc::make_mut(&mut robot.model).placements[0] =
                crate::spatial::Transform::from_xyz_rpy([p.x, p.y, p.z], [r.x, r.y, r.z]);
        }
        set_root_pose(&robot, &mut q, position, rpy)
            .map_err(|(key, m)| self.error(&format!("{path}.{key}"), m))?;
        if let Some(p) = c
            .opt_table("posture")
            .map_err(|e| self.config_error(path, e))?
        {
            for (joint, _) in p.table() {
                let value = p
                    .f64(joint)
                    .map_err(|e| self.config_error(&format!("{path}.posture"), e))?;
                let b = robot.joint(joint).ok_or_else(|| {
                    let names: Vec<&str> = robot
                        .model
                        .actuated_joints()
                        .map(|j| j.name.as_str())
                        .collect();
                    let hint = closest_name(joint, names.iter().copied())
                        .map(|n| format!(" (did you mean '{n}'?)"))
                        .unwrap_or_default();
                    self.error(
                        &format!("{path}.posture.{joint}"),
                        format!("robot '{name}' has no joint '{joint}'{hint}"),
                    )
                })?;
                let j = &robot.model.joints[b];
                if !value.is_finite() {
                    return Err(self.error(
                        &format!("{path}.posture.{joint}"),
                        format!("must be a finite angle (rad), found {value}"),
                    ));
                }
                if !robot.is_actuated(b) {
                    return Err(self.error(
                        &format!("{path}.posture.{joint}"),
                        "not an actuated joint (mimic or root)",
                    ));
                }
                if value < j.lower || value > j.upper {
                    return Err(self.error(
                        &format!("{path}.posture.{joint}"),
                        format!(
                            "{value} rad is outside the joint limits [{}, {}]",
                            j.lower, j.upper
                        ),
                    ));
                }
                q[j.q_index] = value;
            }
        }
        robot.set_configuration(&q);
        if let Some(control) = c
            .opt_str("control")
            .map_err(|e| self.config_error(path, e))?
        {
            robot.control = control
                .parse()
                .map_err(|m: String| self.error(&format!("{path}.control"), m))?;
        }
        Ok((robot, dt))
    }

    fn build_contact(
        &self,
        path: &str,
        t: &Table,
        ctl: &Controller,
    ) -> Result<Contact, ManifestError> {
        let c = Config::new("contact", t);
        c.check_keys(&["first", "second", "kind", "mask", "friction", "generators"])
            .map_err(|e| self.config_error(path, e))?;
        let side = |key: &str| -> Result<ContactSide, ManifestError> {
            let s = c.str(key).map_err(|e| self.config_error(path, e))?;
            if s == "world" {
                return Ok(ContactSide::World);
            }
            let (robot, surface) = s.split_once("::").ok_or_else(|| {
                self.error(
                    &format!("{path}.{key}"),
                    format!("expected \"robot::Surface\" or \"world\", found \"{s}\""),
                )
            })?;
            let r = ctl
                .robot(robot)
                .map_err(|e| self.error(&format!("{path}.{key}"), e.to_string()))?;
            if r.surface(surface).is_none() {
                let names: Vec<&str> = r.surfaces.iter().map(|s| s.surface.name.as_str()).collect();
                let hint = closest_name(surface, names.iter().copied())
                    .map(|n| format!(" (did you mean '{n}'?)"))
                    .unwrap_or_default();
                return Err(self.error(
                    &format!("{path}.{key}"),
                    format!(
                        "robot '{robot}' has no surface '{surface}'{hint}; surfaces: {}",
                        names.join(", ")
                    ),
                ));
            }
            Ok(ContactSide::Surface {
                robot: robot.into(),
                surface: surface.into(),
            })
        };
        let first = side("first")?;
        if first == ContactSide::World {
            return Err(self.error(
                &format!("{path}.first"),
                "the first side must be a robot surface",
            ));
        }
        let second = side("second")?;
        let kind = match c.opt_str("kind").map_err(|e| self.config_error(path, e))? {
            None | Some("fixed") => ContactKind::Fixed,
            Some("sliding") => {
                let mask = t.get("mask").and_then(Value::as_array).ok_or_else(|| {
                    self.error(
                        &format!("{path}.mask"),
                        "a sliding contact needs `mask`: 6 booleans [vx vy vz wx wy wz]",
                    )
                })?;
                if mask.len() != 6 || mask.iter().any(|v| !v.is_bool()) {
                    return Err(self.error(
                        &format!("{path}.mask"),
                        "expected 6 booleans [vx vy vz wx wy wz]",
                    ));
                }
                let mut m = [false; 6];
                for (i, v) in mask.iter().enumerate() {
                    m[i] = v.as_bool().unwrap_or(false);
                }
                ContactKind::Sliding { mask: m }
            }
            Some(other) => {
                return Err(self.error(
                    &format!("{path}.kind"),
                    format!("unknown contact kind '{other}'; expected fixed or sliding"),
                ))
            }
        };
        Ok(Contact {
            first,
            second,
            kind,
            friction: c
                .f64_at_least("friction", 0.7, 0.0)
                .map_err(|e| self.config_error(path, e))?,
            generators: c
                .opt_usize("generators")
                .map_err(|e| self.config_error(path, e))?
                .unwrap_or(0),
        })
    }

    fn build_fsm(
        &self,
        mut factory: StateFactory<Controller>,
    ) -> Result<Option<Fsm<Controller>>, ManifestError> {
        if let Some(states) = self.table.get("states") {
            let t = states
                .as_table()
                .ok_or_else(|| self.error("states", "expected a table of state definitions"))?;
            factory.define_all(t).map_err(|e| {
                let key = e.to_string();
                let state = t.keys().find(|k| key.contains(&format!("`{k}`"))).cloned();
                self.error(
                    &state
                        .map(|s| format!("states.{s}"))
                        .unwrap_or_else(|| "states".into()),
                    key,
                )
            })?;
        }
        let Some(fsm) = self.table.get("fsm") else {
            return Ok(None);
        };
        let t = fsm
            .as_table()
            .ok_or_else(|| self.error("fsm", "expected a table"))?;
        // `FsmConfig` ignores keys it does not know (a Meta's table holds others): here a
        // misspelled key (`intit`) would silently change which state starts.
        Config::new("[fsm]", t)
            .check_keys(&["init", "transitions", "configs", "step_by_step"])
            .map_err(|e| self.config_error("fsm", e))?;
        let located = |e: crate::fsm::FsmError| {
            let key = match &e {
                // The definition whose base is unknown.
                crate::fsm::FsmError::State {
                    error:
                        crate::fsm::FactoryError::Unknown {
                            referrer: Some(r), ..
                        },
                    ..
                } => format!("states.{r}.base"),
                // The definition whose base closes the loop.
                crate::fsm::FsmError::State {
                    error: crate::fsm::FactoryError::Cycle { chain },
                    ..
                } if chain.len() >= 2 => format!("states.{}.base", chain[chain.len() - 2]),
                other => match fsm_error_key(other) {
                    Some(k) => format!("fsm.{k}"),
                    None => "fsm".into(),
                },
            };
            self.error(&key, e.to_string())
        };
        let config = FsmConfig::from_table(t).map_err(located)?;
        let fsm = Fsm::new(Arc::new(factory), config).map_err(located)?;
        Ok(Some(fsm))
    }
}

impl Manifest {
    /// Locates a state's error (from [`Fsm::validate`] or a run) in the manifest: the key
    /// path of the definition that holds the faulty key (`fsm.configs.MoveAway.timout`,
    /// `states.MoveAway.timout`, or the base definition it inherits the key from), else the
    /// state's definition, else where the FSM names the state.
    pub fn state_error(&self, e: &StateError, fsm: &Fsm<Controller>) -> ManifestError {
        let path: Vec<&str> = e.state.split('/').collect();
        // Where each level of the path may be configured, most specific first.
        let mut scopes: Vec<String> = Vec::new();
        for (depth, name) in path.iter().enumerate() {
            let mut next = Vec::new();
            if depth == 0 {
                next.push(format!("fsm.configs.{name}"));
            } else {
                for s in &scopes {
                    next.push(format!("{s}.configs.{name}"));
                    next.push(format!("{s}.states.{name}"));
                }
            }
            // The definition and its bases, in the manifest's `[states]`.
            if let Ok(r) = fsm.factory().resolve(name) {
                for link in &r.chain {
                    if fsm.factory().definition(link).is_some() {
                        next.push(format!("states.{link}"));
                    }
                }
            } else if depth > 0 {
                // A definition whose base does not resolve, or a Meta's local definition
                // (its bases are local too, or top-level).
                if fsm.factory().definition(name).is_some() {
                    next.push(format!("states.{name}"));
                }
                for s in &scopes {
                    if let Some(Value::String(base)) =
                        self.value(&format!("{s}.states.{name}.base"))
                    {
                        next.push(format!("{s}.states.{base}"));
                        next.push(format!("states.{base}"));
                    }
                }
            }
            next.retain(|s| self.has_key(s));
            let mut seen = HashSet::new();
            next.retain(|s| seen.insert(s.clone()));
            if next.is_empty() {
                // Not configured in the file (an unknown sub-state name, a type used
                // directly): the enclosing state's table is where to look.
                break;
            }
            scopes = next;
        }
        let (key, message) = match &e.kind {
            StateErrorKind::Config { key, message } => (Some(key.clone()), message.clone()),
            // The state's own base does not resolve.
            StateErrorKind::Fsm(f) if matches!(&**f, crate::fsm::FsmError::Factory(crate::fsm::FactoryError::Unknown { referrer: Some(r), .. }) if Some(&r.as_str()) == path.last()) => {
                (Some("base".to_string()), f.to_string())
            }
            StateErrorKind::Fsm(f) => (fsm_error_key(f), f.to_string()),
            other => (None, other.to_string()),
        };
        let message = format!("state `{}`: {message}", e.state);
        if let Some(key) = &key {
            if let Some(s) = scopes.iter().find(|s| self.has_key(&format!("{s}.{key}"))) {
                return self.error(&format!("{s}.{key}"), message);
            }
        }
        // No key, or a missing one: a value the message quotes points at its key.
        for s in &scopes {
            if let Some(Value::Table(t)) = self.value(s) {
                if let Some(k) = quoted_value_key(t, &message) {
                    return self.error(&format!("{s}.{k}"), message);
                }
            }
        }
        if let Some(s) = scopes.first() {
            return self.error(s, message);
        }
        // A registered type used directly: where the FSM names it.
        let top = path[0];
        let key = if fsm.init() == top {
            "fsm.init".to_string()
        } else {
            fsm.transitions()
                .rows()
                .iter()
                .position(|t| t.from == top || t.to == top)
                .map(|i| format!("fsm.transitions[{i}]"))
                .unwrap_or_else(|| "fsm".into())
        };
        if self.has_key(&key) {
            self.error(&key, message)
        } else {
            self.error("fsm", message)
        }
    }

    /// An observer's error from its `reset` against the controller, located at the key
    /// whose value the message quotes, else at the observer's entry.
    pub fn observer_error(&self, spec: &ObserverSpec, e: &ObserverError) -> ManifestError {
        let message = e.to_string();
        match quoted_value_key(&spec.config, &message) {
            Some(k) => self.error(&format!("{}.{k}", spec.key), message),
            None => self.error(&spec.key, message),
        }
    }

    /// An error about the entry at `prefix` (an observer, task or constraint), located at
    /// the key the message names (``key `window` ``) or whose value it quotes, else at the
    /// entry.
    pub fn entry_error(&self, prefix: &str, message: String) -> ManifestError {
        if let Some(k) = message
            .split("key `")
            .nth(1)
            .and_then(|rest| rest.split('`').next())
        {
            let key = format!("{prefix}.{k}");
            if self.has_key(&key) {
                return self.error(&key, message);
            }
        }
        if let Some(Value::Table(t)) = self.value(prefix) {
            if let Some(k) = quoted_value_key(t, &message) {
                return self.error(&format!("{prefix}.{k}"), message);
            }
        }
        self.error(prefix, message)
    }

    /// The value at key path `key`, if present.
    pub fn value(&self, key: &str) -> Option<&Value> {
        let mut value: Option<&Value> = None;
        for seg in parse_path(key) {
            value = match (seg, value) {
                (Segment::Key(k), None) => self.table.get(&k),
                (Segment::Key(k), Some(Value::Table(t))) => t.get(&k),
                (Segment::Index(i), Some(Value::Array(a))) => a.get(i),
                _ => return None,
            };
            value?;
        }
        value
    }
}

/// The key, within a Meta's table, that a nested FSM's error is about.
fn fsm_error_key(e: &crate::fsm::FsmError) -> Option<String> {
    use crate::fsm::{FactoryError, FsmError};
    match e {
        FsmError::BadTransition { index, .. } => Some(format!("transitions[{index}]")),
        FsmError::NoInit => None,
        FsmError::Config { key, .. } => Some(key.clone()),
        // "transitions[2] (to)", "init", "configs.X"
        FsmError::State { context, .. } => {
            Some(context.split(' ').next().unwrap_or(context).to_string())
        }
        FsmError::Factory(f) => match f {
            FactoryError::Unknown {
                referrer: Some(r), ..
            } => Some(format!("states.{r}.base")),
            FactoryError::BadDefinition { name, .. } | FactoryError::Duplicate(name) => {
                Some(format!("states.{name}"))
            }
            // An unknown name without a referrer: the message quotes it.
            _ => None,
        },
    }
}

/// The key path (within `t`) of the string value that `message` quotes ('x', `x` or "x")
/// last: errors that name a wrong robot, joint or frame by value point at its key, and
/// name the faulty value after its context ("robot 'pepper' has no frame 'x'").
fn quoted_value_key(t: &Table, message: &str) -> Option<String> {
    fn walk(prefix: &str, v: &Value, out: &mut Vec<(String, String)>) {
        match v {
            Value::String(s) if !s.is_empty() => out.push((prefix.to_string(), s.clone())),
            Value::Array(a) => {
                for (i, x) in a.iter().enumerate() {
                    walk(&format!("{prefix}[{i}]"), x, out);
                }
            }
            Value::Table(t) => {
                for (k, x) in t {
                    let p = if prefix.is_empty() {
                        k.clone()
                    } else {
                        format!("{prefix}.{k}")
                    };
                    walk(&p, x, out);
                    // A table key can be the faulty name too (`posture = { Joint = … }`).
                    out.push((p, k.clone()));
                }
            }
            _ => {}
        }
    }
    let mut leaves = Vec::new();
    walk("", &Value::Table(t.clone()), &mut leaves);
    leaves
        .into_iter()
        // An entry's own name is quoted by every message about it.
        .filter(|(k, _)| k != "name")
        .filter_map(|(k, s)| {
            ['\'', '`', '"']
                .iter()
                .filter_map(|q| message.rfind(&format!("{q}{s}{q}")))
                .max()
                .map(|at| (k, at))
        })
        .max_by_key(|&(_, at)| at)
        .map(|(k, _)| k)
}

/// The table without its `name` key (factories get the name separately).
fn without_name(t: &Table) -> Table {
    let mut t = t.clone();
    t.remove("name");
    t
}

/// Writes an initial root pose into `q` for the robot's root type; an error names the key
/// at fault (`position[2]`, `rpy[0]`).
fn set_root_pose(
    robot: &Robot,
    q: &mut DVector<f64>,
    position: Option<Vector3<f64>>,
    rpy: Option<Vector3<f64>>,
) -> Result<(), (String, String)> {
    if position.is_none() && rpy.is_none() {
        return Ok(());
    }
    let p = position.unwrap_or_else(Vector3::zeros);
    let r = rpy.unwrap_or_else(Vector3::zeros);
    match robot.model.root() {
        RootJoint::FreeFlyer => {
            let quat = UnitQuaternion::from_euler_angles(r.x, r.y, r.z);
            q.rows_mut(0, 3).copy_from(&p);
            q[3] = quat.i;
            q[4] = quat.j;
            q[5] = quat.k;
            q[6] = quat.w;
        }
        RootJoint::Planar => {
            let msg = "a planar root only takes x, y and yaw (z, roll, pitch must be 0)";
            if p.z != 0.0 {
                return Err(("position[2]".into(), msg.into()));
            }
            if let Some(i) = [r.x, r.y].iter().position(|&a| a != 0.0) {
                return Err((format!("rpy[{i}]"), msg.into()));
            }
            q[0] = p.x;
            q[1] = p.y;
            q[2] = r.z.cos();
            q[3] = r.z.sin();
        }
        RootJoint::Fixed => {}
    }
    Ok(())
}
