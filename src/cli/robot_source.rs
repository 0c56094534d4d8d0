//! Choosing a robot on the command line: a registered robot module or a URDF file.

use anyhow::{bail, Context};
use clap::Args;
use std::path::{Path, PathBuf};
use tact_framework::names::closest_name;
use tact_framework::robot::{find_robot_module, robot_module_names, RobotModule};
use tact_framework::{Model, RootJoint};

/// `--robot NAME | --urdf PATH`: exactly one is required.
#[derive(Debug, Clone, Args)]
#[group(required = true, multiple = false)]
pub struct RobotSelector {
    /// Name of a registered robot module (e.g. pepper).
    #[arg(long, value_name = "NAME")]
    pub robot: Option<String>,
    /// Path to a URDF file.
    #[arg(long, value_name = "PATH")]
    pub urdf: Option<PathBuf>,
}

impl RobotSelector {
    /// The selected source.
    pub fn source(&self) -> RobotSource {
        match (&self.robot, &self.urdf) {
            (_, Some(path)) => RobotSource::Urdf(path.clone()),
            (Some(name), None) => RobotSource::Module(name.clone()),
            // clap's group guarantees one of the two; fall back to an empty name, which
            // then fails with the list of registered robots rather than a panic.
            (None, None) => RobotSource::Module(String::new()),
        }
    }
}

/// Where a model comes from.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum RobotSource {
    /// A robot module registered under this name.
    Module(String),
    /// A URDF file.
    Urdf(PathBuf),
}

impl RobotSource {
    /// Interprets one positional argument: a registered module name, else a file path.
    ///
    /// A registered name wins over a file of the same name in the working directory, so
    /// `tact model info pepper` always means the module.
    pub fn from_name_or_path(arg: &str) -> RobotSource {
        if robot_module_names().contains(&arg) {
            return RobotSource::Module(arg.to_string());
        }
        let path = Path::new(arg);
        let looks_like_path = path
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("urdf"))
            || arg.contains(std::path::MAIN_SEPARATOR)
            || arg.contains('/')
            || path.is_file();
        if looks_like_path {
            RobotSource::Urdf(path.to_path_buf())
        } else {
            RobotSource::Module(arg.to_string())
        }
    }
}

/// A loaded model, with its module when it came from one.
pub struct LoadedRobot {
    /// The kinematic and inertial model.
    pub model: Model,
    /// The robot module, for module sources.
    pub module: Option<Box<dyn RobotModule>>,
    /// What to call the robot in reports: the module name or the file path.
    pub label: String,
}

/// Parses a root joint name for clap (`fixed`, `free-flyer`, `planar`).
pub fn parse_root(s: &str) -> Result<RootJoint, String> {
    s.parse::<RootJoint>().map_err(|e| e.kind.to_string())
}

/// Loads the model of `source` with the given root joint (the module's default, or fixed
/// for a URDF file, when `root` is `None`).
pub fn load(source: &RobotSource, root: Option<RootJoint>) -> anyhow::Result<LoadedRobot> {
    match source {
        RobotSource::Module(name) => {
            let module = find_module(name)?;
            let root = root.unwrap_or_else(|| module.default_root());
            let model = module
                .model(root)
                .with_context(|| format!("cannot build the model of robot '{name}'"))?;
            Ok(LoadedRobot {
                model,
                module: Some(module),
                label: name.clone(),
            })
        }
        RobotSource::Urdf(path) => {
            // The loader's error already names the file and the element at fault.
            let model = Model::from_urdf_file(path, root.unwrap_or(RootJoint::Fixed))?;
            Ok(LoadedRobot {
                model,
                module: None,
                label: path.display().to_string(),
            })
        }
    }
}

/// The registered module `name`, or an error listing the registered names and, for a
/// likely typo, the closest one.
pub fn find_module(name: &str) -> anyhow::Result<Box<dyn RobotModule>> {
    if let Some(m) = find_robot_module(name) {
        return Ok(m);
    }
    let names = robot_module_names();
    if names.is_empty() {
        bail!("unknown robot '{name}': no robot module is registered");
    }
    let mut msg = format!(
        "unknown robot '{name}'; registered robots: {}",
        names.join(", ")
    );
    // Only a plausible typo is suggested (the core's one rule, `names::closest_name`).
    if let Some(closest) = closest_name(name, names.iter().copied()) {
        msg.push_str(&format!("; did you mean '{closest}'?"));
    }
    if name.to_ascii_lowercase().ends_with(".urdf") {
        msg.push_str(" (to load a URDF file, pass its path with --urdf)");
    }
    bail!(msg)
}
