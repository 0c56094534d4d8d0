//! What a run logs every step, and under which names.
//!
//! Per robot `R` and actuated joint `J` (reference order): `R.q_d.J` (desired, the control
//! state), `R.q.J` (measured), `R.qdot_d.J`, `R.qdot.J` (rad/s), `R.qddot_d.J` (rad/s²,
//! the QP's accelerations), `R.tau_d.J` (N·m); for a
//! mobile root `R.base.x`, `R.base.y` (m), `R.base.yaw` (rad) of the control state and
//! `R.base_measured.*` of the measured one. Per task `T`: `task.T.error_norm`,
//! `task.T.speed_norm` and, for tasks of at most 6 rows present at the start,
//! `task.T.error.i` (NaN while the task is not in the QP). Also `fsm.state`,
//! `qp.active_constraints` (state columns); the wall-clock `timing.build_us`,
//! `timing.solve_us`, `timing.total_us` (µs) go to `DIR/timings/` so that `DIR/log.csv` is
//! byte-identical for identical runs; `event.qp_failure` and `event.devices` (device commands:
//! speech, display, grippers, LEDs) as events.
//!
//! The manifest's `[log]` section adds datastore entries ([`LogSpec`]): each key of
//! `datastore` is a numeric column named by the key, holding the entry's value at the end of
//! the step if it is an `f64`, 1 or 0 if it is a `bool`, and `NaN` when the entry is absent
//! or of another type at that step. `datastore_prefixes` adds, after the explicit keys, every
//! `f64`/`bool` entry whose key starts with a prefix, as present at the first logged step
//! (sorted by key); with prefixes the CSV is therefore created at the first step. Entries
//! that appear later under a prefix are not logged: list them in `datastore`.
//!
//! The same rows also go to `DIR/log.mcap` ([`McapLogger`], written by a thread of its
//! own), with each robot's link poses (`/tf`, from the kinematics the step computed) and
//! URDF; see [`crate::log`] for its channels.
//!
//! # Safety of the files
//!
//! The run holds the directory's lock ([`DirLock`]) from creation to the end: a second run
//! into it fails at once. A directory that already holds a log (`log.csv` or
//! `header.json`, or `log.mcap`) is refused unless overwriting is asked for (`tact run --force`); then a
//! stale `qp_failure.json` is removed too. Rows reach the file at least every
//! [`FLUSH_PERIOD`] of controller time, whole, so a killed run loses at most that much and
//! its `log.csv` still ends with a complete row.

use crate::controller::Controller;
use crate::datastore::DataStore;
use crate::fsm::Fsm;
use crate::log::{
    DirLock, FrameTree, LogError, LogSchema, Logger, McapLogger, NumId, NumRange, TextId, CSV_FILE,
    HEADER_FILE, MCAP_FILE,
};
use crate::manifest::LogSpec;
use crate::model::RootJoint;
use std::collections::HashSet;
use std::path::{Path, PathBuf};

/// The longest stretch of controller time (s) whose rows may be in memory only.
pub const FLUSH_PERIOD: f64 = 0.5;

/// File name of the failed problem's dump inside a log directory.
pub const QP_FAILURE_FILE: &str = "qp_failure.json";

/// The file of the run's per-phase timings (median, p99), beside the log, written when the
/// run ends.
pub const TIMING_SUMMARY_FILE: &str = "timing_summary.json";

struct RobotColumns {
    q_d: NumRange,
    q: NumRange,
    qdot_d: NumRange,
    qddot_d: NumRange,
    qdot: NumRange,
    tau_d: NumRange,
    base: Option<[(NumRange, NumId); 2]>,
}

struct TaskColumns {
    name: String,
    error_norm: NumId,
    speed_norm: NumId,
    error: Option<NumRange>,
}

/// The run log's own columns, before the `[log]` section's.
struct Builtin {
    schema: LogSchema,
    robots: Vec<RobotColumns>,
    tasks: Vec<TaskColumns>,
    fsm_state: TextId,
    active: TextId,
    qp_failure: TextId,
    devices: TextId,
}

impl Builtin {
    /// The columns of `ctl`'s robots and tasks (and of `extra_tasks`, which states add).
    fn columns(ctl: &Controller, extra_tasks: &[String]) -> Result<Self, LogError> {
        let mut s = LogSchema::new();
        let mut robots = Vec::new();
        for r in &ctl.robots {
            let names: Vec<String> = r
                .reference_joints
                .iter()
                .map(|&b| r.model.joints[b].name.clone())
                .collect();
            let n = &r.name;
            let base = if r.model.root() == RootJoint::Fixed {
                None
            } else {
                let mut pose = |p: &str| -> Result<(NumRange, NumId), LogError> {
                    Ok((
                        s.numbers(&format!("{n}.{p}"), &["x", "y"], "m")?,
                        s.number(&format!("{n}.{p}.yaw"), "rad")?,
                    ))
                };
                Some([pose("base")?, pose("base_measured")?])
            };
            robots.push(RobotColumns {
                q_d: s.numbers(&format!("{n}.q_d"), &names, "rad")?,
                q: s.numbers(&format!("{n}.q"), &names, "rad")?,
                qdot_d: s.numbers(&format!("{n}.qdot_d"), &names, "rad/s")?,
                qddot_d: s.numbers(&format!("{n}.qddot_d"), &names, "rad/s²")?,
                qdot: s.numbers(&format!("{n}.qdot"), &names, "rad/s")?,
                tau_d: s.numbers(&format!("{n}.tau_d"), &names, "N·m")?,
                base,
            });
        }
        let mut tasks = Vec::new();
        let mut names: Vec<(String, Option<usize>)> = ctl
            .tasks()
            .iter()
            .map(|t| (t.task.name().to_string(), Some(t.task.dim())))
            .collect();
        for extra in extra_tasks {
            if !names.iter().any(|(n, _)| n == extra) {
                names.push((extra.clone(), None));
            }
        }
        for (name, dim) in names {
            let error = match dim {
                Some(d) if d > 0 && d <= 6 => {
                    Some(s.indexed(&format!("task.{name}.error"), d, "")?)
                }
                _ => None,
            };
            tasks.push(TaskColumns {
                error_norm: s.number(&format!("task.{name}.error_norm"), "")?,
                speed_norm: s.number(&format!("task.{name}.speed_norm"), "")?,
                error,
                name,
            });
        }
        let fsm_state = s.state("fsm.state")?;
        let active = s.state("qp.active_constraints")?;
        let qp_failure = s.event("event.qp_failure")?;
        let devices = s.event("event.devices")?;
        Ok(Self {
            schema: s,
            robots,
            tasks,
            fsm_state,
            active,
            qp_failure,
            devices,
        })
    }
}

/// The names of the columns every run log of `ctl` has (robots, tasks and `extra_tasks`,
/// FSM, QP and device events): a `[log] datastore` key must not be one of them.
pub fn builtin_log_columns(ctl: &Controller, extra_tasks: &[String]) -> HashSet<String> {
    Builtin::columns(ctl, extra_tasks)
        .map(|b| b.schema.columns().iter().map(|c| c.name.clone()).collect())
        .unwrap_or_default()
}

/// A datastore entry logged as a numeric column.
struct DatastoreColumn {
    key: String,
    id: NumId,
}

/// The log before its first step, when prefix columns are still to be found.
struct PendingLog {
    schema: LogSchema,
    metadata: serde_json::Value,
    prefixes: Vec<String>,
}

/// The value logged for datastore entry `key`: an `f64` as is, a `bool` as 1/0, else NaN.
fn datastore_value(ds: &DataStore, key: &str) -> f64 {
    // `contains_type` first: a failed `get` would build an error (and allocate) per step.
    if ds.contains_type::<f64>(key) {
        ds.get::<f64>(key).map_or(f64::NAN, |v| *v)
    } else if ds.contains_type::<bool>(key) {
        ds.get::<bool>(key)
            .map_or(f64::NAN, |&b| if b { 1.0 } else { 0.0 })
    } else {
        f64::NAN
    }
}

/// Records a run's signals into a [`Logger`].
pub struct RunLogger {
    dir: PathBuf,
    /// `None` only until the first step when prefix columns are pending.
    log: Option<Logger>,
    /// The same rows as `log.mcap`, with the link poses; opened with `log`, or at the
    /// first step when prefix columns were pending.
    mcap: Option<McapLogger>,
    pending: Option<PendingLog>,
    datastore: Vec<DatastoreColumn>,
    /// Wall-clock timings, kept apart so that `log.csv` is identical for identical runs.
    /// `None` only once [`RunLogger::finish`] has taken it.
    timing_log: Option<Logger>,
    robots: Vec<RobotColumns>,
    tasks: Vec<TaskColumns>,
    fsm_state: TextId,
    active: TextId,
    build: NumId,
    solve: NumId,
    total: NumId,
    integrate: NumId,
    qp_failure: TextId,
    devices: TextId,
    scratch: Vec<f64>,
    last_active: String,
    /// This row's active-constraint or device-event text, built here (kept between rows).
    text: String,
    dump_written: bool,
    /// Time of the last row written out to the files.
    flushed_at: f64,
    /// Held to the end; declared last so that it is released after the logs are closed.
    _lock: DirLock,
}

fn base_pose(q: &nalgebra::DVector<f64>, root: RootJoint) -> [f64; 3] {
    match root {
        RootJoint::Planar => [q[0], q[1], q[3].atan2(q[2])],
        RootJoint::FreeFlyer => {
            let quat = nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
                q[6], q[3], q[4], q[5],
            ));
            [q[0], q[1], quat.euler_angles().2]
        }
        RootJoint::Fixed => [0.0; 3],
    }
}

impl RunLogger {
    /// A logger in `dir` for the controller as it is now; `extra_tasks` are task names that
    /// states will add later (so their columns exist from the start); `metadata` goes into
    /// the header (manifest text, seed, versions …). Refuses a directory that holds a log.
    pub fn create(
        dir: impl AsRef<Path>,
        ctl: &Controller,
        extra_tasks: &[String],
        metadata: serde_json::Value,
    ) -> Result<RunLogger, LogError> {
        Self::with_spec(dir, ctl, extra_tasks, &LogSpec::default(), metadata, false)
    }

    /// Like [`RunLogger::create`], with the datastore columns of a manifest's `[log]`
    /// section; `overwrite` allows a directory that already holds a log.
    pub fn with_spec(
        dir: impl AsRef<Path>,
        ctl: &Controller,
        extra_tasks: &[String],
        spec: &LogSpec,
        metadata: serde_json::Value,
        overwrite: bool,
    ) -> Result<RunLogger, LogError> {
        let lock = DirLock::acquire(&dir)?;
        let d = dir.as_ref();
        if overwrite {
            // A dump left by an earlier run would be taken for this run's.
            let stale = d.join(QP_FAILURE_FILE);
            if stale.exists() {
                std::fs::remove_file(&stale).map_err(|e| LogError::io(&stale, e))?;
            }
        } else if let Some(file) = [CSV_FILE, HEADER_FILE, MCAP_FILE]
            .into_iter()
            .find(|f| d.join(f).exists())
        {
            return Err(LogError::Exists {
                dir: d.to_path_buf(),
                file,
            });
        }
        let Builtin {
            schema: mut s,
            robots,
            tasks,
            fsm_state,
            active,
            qp_failure,
            devices,
        } = Builtin::columns(ctl, extra_tasks)?;
        let mut datastore = Vec::new();
        for key in &spec.datastore {
            datastore.push(DatastoreColumn {
                key: key.clone(),
                id: s.number(key, "")?,
            });
        }
        let mut timing = LogSchema::new();
        let build = timing.number("timing.build_us", "µs")?;
        let solve = timing.number("timing.solve_us", "µs")?;
        let total = timing.number("timing.total_us", "µs")?;
        let integrate = timing.number("timing.integrate_us", "µs")?;
        let timing_log = Logger::create(dir.as_ref().join("timings"), timing, metadata.clone())?;
        let (log, pending) = if spec.datastore_prefixes.is_empty() {
            (Some(Logger::create(&dir, s, metadata)?), None)
        } else {
            let pending = PendingLog {
                schema: s,
                metadata,
                prefixes: spec.datastore_prefixes.clone(),
            };
            (None, Some(pending))
        };
        let mut run_logger = RunLogger {
            dir: dir.as_ref().to_path_buf(),
            log,
            mcap: None,
            pending,
            datastore,
            timing_log: Some(timing_log),
            robots,
            tasks,
            fsm_state,
            active,
            build,
            solve,
            total,
            integrate,
            qp_failure,
            devices,
            scratch: Vec::new(),
            last_active: String::new(),
            text: String::new(),
            dump_written: false,
            flushed_at: 0.0,
            _lock: lock,
        };
        run_logger.open_mcap(ctl)?;
        Ok(run_logger)
    }

    /// Opens `log.mcap` once the CSV logger exists (its columns and header are the MCAP's).
    fn open_mcap(&mut self, ctl: &Controller) -> Result<(), LogError> {
        let Some(log) = self.log.as_ref().filter(|_| self.mcap.is_none()) else {
            return Ok(());
        };
        let mut header = log.header_value(false);
        header["mcap"] = crate::log::MCAP_FILE.into();
        let urdfs: Vec<(String, String)> = ctl
            .robots
            .iter()
            .filter_map(|r| Some((r.name.clone(), r.module.as_ref()?.urdf().to_string())))
            .collect();
        let trees = ctl.robots.iter().map(frame_tree).collect();
        self.mcap = Some(McapLogger::create(
            &self.dir,
            log.columns(),
            &header,
            &urdfs,
            trees,
        )?);
        Ok(())
    }

    /// Queues this step's row and link poses to `log.mcap` (before the CSV row is
    /// recorded, which clears the events).
    fn record_mcap(&mut self, ctl: &Controller, flush: bool) -> Result<(), LogError> {
        self.open_mcap(ctl)?;
        let (Some(log), Some(mcap)) = (self.log.as_ref(), self.mcap.as_mut()) else {
            return Ok(());
        };
        mcap.record(
            ctl.time,
            log.numbers(),
            log.texts(),
            |poses| {
                // One pose per body of each robot's tree, as `frame_tree` listed them.
                let mut slots = poses.iter_mut();
                for r in &ctl.robots {
                    let bodies = r.model.body_names.len();
                    for (pose, slot) in r.data.li_mi.iter().take(bodies).zip(&mut slots) {
                        let m = &pose.rotation;
                        let t = &pose.translation;
                        *slot = [
                            m[(0, 0)],
                            m[(0, 1)],
                            m[(0, 2)],
                            m[(1, 0)],
                            m[(1, 1)],
                            m[(1, 2)],
                            m[(2, 0)],
                            m[(2, 1)],
                            m[(2, 2)],
                            t[0],
                            t[1],
                            t[2],
                        ];
                    }
                }
            },
            flush,
        )
    }

    /// The log directory.
    pub fn dir(&self) -> PathBuf {
        self.dir.clone()
    }

    /// The CSV logger, created on first use when prefix columns were pending: the
    /// datastore entries under the prefixes at that moment become columns.
    fn logger(&mut self, ds: Option<&DataStore>) -> Result<&mut Logger, LogError> {
        if let Some(p) = self.pending.take() {
            let mut schema = p.schema;
            if let Some(ds) = ds {
                for key in ds.names() {
                    let numeric = ds.contains_type::<f64>(key) || ds.contains_type::<bool>(key);
                    let listed = self.datastore.iter().any(|c| c.key == key);
                    if numeric && !listed && p.prefixes.iter().any(|pre| key.starts_with(pre)) {
                        let id = schema.number(key, "")?;
                        self.datastore.push(DatastoreColumn {
                            key: key.to_string(),
                            id,
                        });
                    }
                }
            }
            self.log = Some(Logger::create(&self.dir, schema, p.metadata)?);
        }
        // Invariant: `log` is set whenever `pending` is not.
        self.log.as_mut().ok_or_else(|| LogError::Format {
            path: self.dir.clone(),
            message: "the log was not created".into(),
        })
    }

    /// Records the controller's state after a cycle.
    pub fn record(
        &mut self,
        ctl: &Controller,
        fsm: Option<&Fsm<Controller>>,
        device_events: &[String],
    ) -> Result<(), LogError> {
        self.logger(Some(&ctl.datastore))?;
        let Some(log) = self.log.as_mut() else {
            return Ok(());
        };
        if !device_events.is_empty() {
            self.text.clear();
            for (i, e) in device_events.iter().enumerate() {
                if i > 0 {
                    self.text.push_str("; ");
                }
                self.text.push_str(e);
            }
            log.set_text(self.devices, &self.text);
        }
        for (cols, r) in self.robots.iter().zip(&ctl.robots) {
            let fill = |buf: &mut Vec<f64>, f: &dyn Fn(&crate::model::Joint) -> f64| {
                buf.clear();
                buf.extend(r.reference_joints.iter().map(|&b| f(&r.model.joints[b])));
            };
            fill(&mut self.scratch, &|j| r.q[j.q_index]);
            log.set_range(cols.q_d, &self.scratch)?;
            fill(&mut self.scratch, &|j| r.q_measured[j.q_index]);
            log.set_range(cols.q, &self.scratch)?;
            fill(&mut self.scratch, &|j| r.v[j.v_index]);
            log.set_range(cols.qdot_d, &self.scratch)?;
            fill(&mut self.scratch, &|j| r.a[j.v_index]);
            log.set_range(cols.qddot_d, &self.scratch)?;
            fill(&mut self.scratch, &|j| r.v_measured[j.v_index]);
            log.set_range(cols.qdot, &self.scratch)?;
            fill(&mut self.scratch, &|j| r.tau[j.v_index]);
            log.set_range(cols.tau_d, &self.scratch)?;
            if let Some(base) = cols.base {
                for ((xy, yaw), q) in base.iter().zip([&r.q, &r.q_measured]) {
                    let p = base_pose(q, r.model.root());
                    log.set_range(*xy, &p[..2])?;
                    log.set(*yaw, p[2]);
                }
            }
        }
        let now = ctl.time;
        for t in &self.tasks {
            match ctl.task_entry(&t.name) {
                Ok(e) => {
                    let m = e.measures(now);
                    log.set(t.error_norm, m.error_norm);
                    log.set(t.speed_norm, m.speed_norm);
                    if let Some(range) = t.error {
                        if e.rows.error.len() == range.len() {
                            log.set_range(range, e.rows.error.as_slice())?;
                        }
                    }
                }
                Err(_) => {
                    log.set(t.error_norm, f64::NAN);
                    log.set(t.speed_norm, f64::NAN);
                    if let Some(range) = t.error {
                        self.scratch.clear();
                        self.scratch.resize(range.len(), f64::NAN);
                        log.set_range(range, &self.scratch)?;
                    }
                }
            }
        }
        for c in &self.datastore {
            log.set(c.id, datastore_value(&ctl.datastore, &c.key));
        }
        let state = fsm.and_then(|f| f.current_state()).unwrap_or("");
        log.set_text(self.fsm_state, state);
        self.text.clear();
        for (i, name) in ctl.active_constraints().enumerate() {
            if i > 0 {
                self.text.push(' ');
            }
            self.text.push_str(name);
        }
        if self.text != self.last_active {
            log.set_text(self.active, &self.text);
            std::mem::swap(&mut self.text, &mut self.last_active);
        }
        let t = ctl.timings();
        if let Some(timing) = self.timing_log.as_mut() {
            timing.set(self.build, t.build_us);
            timing.set(self.solve, t.solve_us);
            timing.set(self.total, t.total_us);
            timing.set(self.integrate, t.integrate_us);
            timing.record(now)?;
        }
        // Flush when the next row would leave more than FLUSH_PERIOD unwritten.
        let flush = now + ctl.dt - self.flushed_at > FLUSH_PERIOD;
        self.record_mcap(ctl, flush)?;
        let Some(log) = self.log.as_mut() else {
            return Ok(());
        };
        log.record(now)?;
        if flush {
            self.flush()?;
            self.flushed_at = now;
        }
        Ok(())
    }

    /// Marks `event.qp_failure` with `message` for the next row (call it before
    /// [`RunLogger::record`] of the failure's cycle) and writes the step's problem, if one
    /// was assembled, to `qp_failure.json` beside the log (the first failure's only). NaN
    /// and ±∞ entries are written as the strings `"NaN"`, `"inf"`, `"-inf"` (the dump
    /// format's own rule), so `tact qp replay` reads the dump back and names the entry.
    pub fn record_failure(&mut self, ctl: &Controller, message: &str) -> Result<(), LogError> {
        let dump = match ctl.last_problem() {
            Some(p) if !self.dump_written => {
                let path = self.dir.join(QP_FAILURE_FILE);
                // Only inconsistent sizes fail to serialise, which assembly never builds.
                let json = p
                    .to_json_string()
                    .map_err(|e| LogError::io(&path, std::io::Error::other(e.to_string())))?;
                std::fs::write(&path, json).map_err(|e| LogError::io(&path, e))?;
                self.dump_written = true;
                "; the problem is in qp_failure.json"
            }
            Some(_) => "; the first failed problem is in qp_failure.json",
            None => "",
        };
        let id = self.qp_failure;
        self.logger(Some(&ctl.datastore))?
            .set_text(id, &format!("QP failed: {message}{dump}"));
        Ok(())
    }

    /// Writes the run's phase timings (median, p99 and sample count per phase, µs) to
    /// [`TIMING_SUMMARY_FILE`] in the log directory.
    pub fn write_timing_summary(&self, phases: &[super::PhaseTiming]) -> Result<(), LogError> {
        let path = self.dir.join(TIMING_SUMMARY_FILE);
        let json = serde_json::json!({
            "phases": phases.iter().map(|p| serde_json::json!({
                "phase": p.phase,
                "median_us": p.median_us,
                "p99_us": p.p99_us,
                "samples": p.samples,
            })).collect::<Vec<_>>(),
        });
        let text = serde_json::to_string_pretty(&json)
            .map_err(|e| LogError::io(&path, std::io::Error::other(e.to_string())))?;
        std::fs::write(&path, text).map_err(|e| LogError::io(&path, e))
    }

    /// Flushes buffered rows.
    pub fn flush(&mut self) -> Result<(), LogError> {
        if let Some(timing) = self.timing_log.as_mut() {
            timing.flush()?;
        }
        if let Some(mcap) = self.mcap.as_mut() {
            mcap.flush()?;
        }
        match self.log.as_mut() {
            Some(log) => log.flush(),
            None => Ok(()),
        }
    }

    /// Flushes and completes the header.
    pub fn finish(mut self) -> Result<(), LogError> {
        // A run that logged no step still leaves a (row-less) log with every column known.
        self.logger(None)?;
        if let Some(timing) = self.timing_log.take() {
            timing.finish()?;
        }
        let log = self.log.take();
        if let (Some(mcap), Some(log)) = (self.mcap.take(), log.as_ref()) {
            let mut header = log.header_value(true);
            header["mcap"] = crate::log::MCAP_FILE.into();
            let waits = mcap.waits();
            mcap.finish(header)?;
            if waits > 0 {
                crate::plugin::warn(&format!(
                    "the log writer fell behind: the control loop waited for it {waits} times"
                ));
            }
        }
        match log {
            Some(log) => log.finish(),
            None => Ok(()),
        }
    }
}

/// A robot's kinematic tree for the `/tf` channel of `log.mcap`.
fn frame_tree(r: &crate::robot::Robot) -> FrameTree {
    let m = &r.model;
    let frames = m
        .frames
        .iter()
        .map(|f| {
            let q = nalgebra::UnitQuaternion::from_matrix(&f.placement.rotation);
            let t = &f.placement.translation;
            (
                f.name.clone(),
                f.body,
                [t[0], t[1], t[2], q.i, q.j, q.k, q.w],
            )
        })
        .collect();
    FrameTree {
        robot: r.name.clone(),
        bodies: m.body_names.clone(),
        parents: m.parents.clone(),
        frames,
    }
}

impl Drop for RunLogger {
    /// A run that failed before its first step (with prefix columns pending) still
    /// leaves a readable, row-less log; errors are ignored as in [`Logger`]'s drop.
    fn drop(&mut self) {
        if self.pending.is_some() {
            let _ = self.logger(None);
        }
    }
}
