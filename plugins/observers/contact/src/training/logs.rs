//! Reading the training logs: the robot a log is of, and its columns.

use std::path::{Path, PathBuf};

use anyhow::{anyhow, bail, Context, Result};
use tact_framework::log::LogReader;
use tact_framework::model::{JointKind, Model};
use tact_framework::robot::find_robot_module;
use tact_framework::RootJoint;

use crate::features::{actuated_children, actuated_parent, Feature, JointRef};

/// The robot the logs are of: its instance name, module and model.
pub(super) struct LoggedRobot {
    pub(super) name: String,
    pub(super) module: String,
    pub(super) model: Model,
}

impl LoggedRobot {
    pub(super) fn body(&self, joint: &str) -> Option<usize> {
        self.model.joints.iter().position(|j| j.name == joint)
    }

    pub(super) fn is_actuated(&self, b: usize) -> bool {
        let j = &self.model.joints[b];
        !j.is_mimic() && !matches!(j.kind, JointKind::Root(_))
    }

    /// The joint a feature of `joint` (body `b`) reads, `None` for a missing neighbour.
    pub(super) fn feature_joint(&self, b: usize, f: &Feature) -> Result<Option<String>> {
        let m = &self.model;
        Ok(match &f.joint {
            JointRef::This => Some(m.joints[b].name.clone()),
            JointRef::Parent => actuated_parent(m, b).map(|p| m.joints[p].name.clone()),
            JointRef::Child => actuated_children(m, b)
                .first()
                .map(|&c| m.joints[c].name.clone()),
            JointRef::Named(n) => {
                self.body(n)
                    .filter(|&nb| self.is_actuated(nb))
                    .ok_or_else(|| {
                        anyhow!(
                            "feature `{f}`: robot '{}' has no actuated joint '{n}'",
                            self.name
                        )
                    })?;
                Some(n.clone())
            }
        })
    }
}

/// Reads the robot of a log from its header (`metadata.robots`).
pub(super) fn logged_robot(
    log: &LogReader,
    dir: &Path,
    wanted: Option<&str>,
) -> Result<LoggedRobot> {
    let robots = log
        .metadata()
        .and_then(|m| m.get("robots"))
        .and_then(|r| r.as_array())
        .ok_or_else(|| {
            anyhow!(
                "{}: the header has no `metadata.robots` (not a log of `tact run`?)",
                dir.display()
            )
        })?;
    let entry = match wanted {
        None => robots
            .first()
            .ok_or_else(|| anyhow!("{}: the log has no robot", dir.display()))?,
        Some(w) => robots
            .iter()
            .find(|r| r.get("name").and_then(|n| n.as_str()) == Some(w))
            .ok_or_else(|| anyhow!("{}: no robot named '{w}' in the log", dir.display()))?,
    };
    let field = |k: &str| {
        entry
            .get(k)
            .and_then(|v| v.as_str())
            .ok_or_else(|| anyhow!("{}: robot entry without `{k}`", dir.display()))
    };
    // The robot module's name (logs written before it was recorded: the model's name,
    // which is the module's for Pepper).
    let module = entry
        .get("module")
        .and_then(|v| v.as_str())
        .map_or_else(|| field("model"), Ok)?;
    let (name, root) = (field("name")?, field("root")?);
    let root: RootJoint = root
        .parse()
        .map_err(|_| anyhow!("{}: unknown root joint '{root}'", dir.display()))?;
    let m = find_robot_module(module).ok_or_else(|| {
        anyhow!(
            "{}: robot module '{module}' is not registered",
            dir.display()
        )
    })?;
    let model = m
        .model(root)
        .with_context(|| format!("cannot build the model of robot module '{module}'"))?;
    Ok(LoggedRobot {
        name: name.to_string(),
        module: module.to_string(),
        model,
    })
}

/// One log, read and checked.
pub(super) struct RunLog {
    pub(super) dir: PathBuf,
    pub(super) log: LogReader,
}

pub(super) fn open_logs(dirs: &[PathBuf]) -> Result<Vec<RunLog>> {
    dirs.iter()
        .map(|d| {
            if !d.exists() {
                bail!("log '{}' does not exist", d.display());
            }
            let log =
                LogReader::open(d).with_context(|| format!("cannot read log '{}'", d.display()))?;
            Ok(RunLog {
                dir: d.clone(),
                log,
            })
        })
        .collect()
}

/// A log column, or an error naming the log and the column.
pub(super) fn column<'a>(run: &'a RunLog, name: &str) -> Result<&'a [f64]> {
    run.log.numbers(name).ok_or_else(|| {
        anyhow!(
            "log '{}' has no numeric column '{name}' (needed for training; `tact run --log` \
             writes it)",
            run.dir.display()
        )
    })
}
