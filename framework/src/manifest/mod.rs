//! Controller manifests: a TOML file that names robots, constraints, tasks, contacts,
//! observers, the simulation, FSM states and transitions, and how long to run.
//!
//! ```toml
//! [controller]
//! dt = 0.012              # control period (s); default: the first robot module's
//! duration = 20.0         # stop after this long (s); default: when the FSM finishes
//! solver = "active-set"   # or "clarabel"
//! plugins = []            # shared libraries to load (paths relative to the manifest)
//! interface = "sim"       # "sim" (built-in simulator, default) or "kinematic"
//!
//! [[robots]]
//! name = "pepper"
//! module = "pepper"       # a registered robot module, or `urdf = "path.urdf"`
//! root = "planar"         # optional: fixed | free-flyer | planar
//! position = [0, 0, 0]    # initial root position (m)
//! rpy = [0, 0, 0]         # initial root orientation (rad)
//! posture = { HeadPitch = -0.2 }  # initial joint angles over the module's stance (rad)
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
//! Every error names the file, line and column, the key path and what was expected; an
//! unknown name lists the registered names with the closest match.

mod locate;

pub use locate::{line_column, locate, parse_path, Segment};

use crate::config::{Config, ConfigError};
use crate::contact::{Contact, ContactKind, ContactSide};
use crate::controller::Controller;
use crate::fsm::{closest_name, Fsm, FsmConfig, StateFactory};
use crate::model::RootJoint;
use crate::qp::{ActiveSetSolver, ClarabelSolver};
use crate::robot::{robot_module_names, Robot};
use crate::tasks::{constraint_from_config, task_from_config};
use nalgebra::{DVector, UnitQuaternion, Vector3};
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

/// How the controller meets the world.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum InterfaceKind {
    /// The built-in simulator.
    Simulation,
    /// Measured state = control state.
    Kinematic,
}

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
    /// The interface to run on.
    pub interface: InterfaceKind,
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

const TOP_KEYS: &[&str] = &[
    "controller",
    "robots",
    "constraints",
    "tasks",
    "contacts",
    "observers",
    "simulation",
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
            format!("{prefix}.{}", e.key)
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
        let base = self.path.parent().unwrap_or(Path::new("."));
        Ok(Config::new("[controller]", t)
            .opt_string_list("plugins")
            .map_err(|e| self.config_error("controller", e))?
            .unwrap_or_default()
            .into_iter()
            .map(|p| {
                let p = PathBuf::from(p);
                if p.is_absolute() || p.exists() {
                    p
                } else {
                    base.join(p)
                }
            })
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
            Some(dt) if dt > 0.0 && dt.is_finite() => dt,
            Some(dt) => {
                return Err(self.error(
                    "controller.dt",
                    format!("must be a positive period in seconds, found {dt}"),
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
        let interface = match c
            .opt_str("interface")
            .map_err(|e| self.config_error("controller", e))?
        {
            None | Some("sim") => InterfaceKind::Simulation,
            Some("kinematic") => InterfaceKind::Kinematic,
            Some(other) => {
                return Err(self.error(
                    "controller.interface",
                    format!("unknown interface '{other}'; expected sim or kinematic"),
                ))
            }
        };
        let duration = match c
            .opt_f64("duration")
            .map_err(|e| self.config_error("controller", e))?
        {
            Some(d) if d > 0.0 && d.is_finite() => Some(d),
            Some(d) => {
                return Err(self.error(
                    "controller.duration",
                    format!("must be positive (s), found {d}"),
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
        if let Err(e) = controller.check() {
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
            return Err(self.error(&key, e.to_string()));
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
            for (i, item) in items.iter().enumerate() {
                let at = format!("log.{key}[{i}]");
                if items[..i].contains(item) {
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
            "name", "module", "urdf", "root", "position", "rpy", "posture",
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
                let p = self.path.parent().unwrap_or(Path::new(".")).join(u);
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
        if robot.model.root() == RootJoint::Fixed && (position.is_some() || rpy.is_some()) {
            // A welded root is placed by its joint placement in the world.
            let p = position.unwrap_or_else(Vector3::zeros);
            let r = rpy.unwrap_or_else(Vector3::zeros);
            Arc::make_mut(&mut robot.model).placements[0] =
                crate::spatial::Transform::from_xyz_rpy([p.x, p.y, p.z], [r.x, r.y, r.z]);
        }
        set_root_pose(&robot, &mut q, position, rpy)
            .map_err(|m| self.error(&format!("{path}.position"), m))?;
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
        let config = FsmConfig::from_table(t).map_err(|e| self.error("fsm", e.to_string()))?;
        let fsm = Fsm::new(Arc::new(factory), config).map_err(|e| {
            let msg = e.to_string();
            // Point at the definition whose base is unknown, else at the FSM key.
            let key = msg
                .split("(base of `")
                .nth(1)
                .and_then(|rest| rest.split('`').next())
                .map(|state| format!("states.{state}.base"))
                .unwrap_or_else(|| {
                    if msg.contains("transition") {
                        "fsm.transitions".into()
                    } else {
                        "fsm.init".into()
                    }
                });
            self.error(&key, msg)
        })?;
        Ok(Some(fsm))
    }
}

/// The table without its `name` key (factories get the name separately).
fn without_name(t: &Table) -> Table {
    let mut t = t.clone();
    t.remove("name");
    t
}

/// Writes an initial root pose into `q` for the robot's root type.
fn set_root_pose(
    robot: &Robot,
    q: &mut DVector<f64>,
    position: Option<Vector3<f64>>,
    rpy: Option<Vector3<f64>>,
) -> Result<(), String> {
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
            if p.z != 0.0 || r.x != 0.0 || r.y != 0.0 {
                return Err(
                    "a planar root only takes x, y and yaw (z, roll, pitch must be 0)".into(),
                );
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
