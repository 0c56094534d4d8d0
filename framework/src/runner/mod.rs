//! Running a controller: the control loop of DESIGN.md around [`Controller::step`].
//!
//! Each cycle ([`Runner::cycle`]): the interface writes sensor readings into the robots →
//! the robots' device sets take the cycle's time → the observers run → the FSM runs the
//! active state(s) → the QP step (build, solve, integrate: see [`Controller::step`]) → the
//! cycle's device commands are collected for the log → the interface sends the commands
//! and advances the plant → the logger records the step. Each phase is timed ([`Phase`]);
//! the summary has their medians and p99. After the first cycle, a cycle inside an FSM
//! state allocates nothing in the runner, the controller and the log writer (entering a
//! state builds it, which may allocate; so may a state's own `run` and an observer). A
//! failed QP step (no solution, or one the
//! controller refuses: see [`crate::controller::guard`]) holds the robots (zero velocity,
//! last configuration) and ends the run as a safe stop: the failure row of the log carries
//! `event.qp_failure`, the problem is dumped to `qp_failure.json` in the log directory
//! (replay it with `tact qp replay`), and the FSM is interrupted (its active state gets
//! `stop`, with the error in [`Controller::step_failure`]).
//!
//! A cycle in which no step runs (the FSM finished or a state failed) logs a row only if
//! it sent device commands: nothing moved, and the row would repeat the previous one.

mod logging;
mod session;
mod timing;

pub use logging::{builtin_log_columns, RunLogger, TIMING_SUMMARY_FILE};
pub use session::{state_factory, Session, SessionError, SessionOptions};
pub use timing::{Phase, PhaseTimes, PhaseTiming, Samples};

use crate::controller::{Controller, StepError};
use crate::devices::{device_set_key, DeviceSet};
use crate::fsm::{Fsm, FsmStatus};
use crate::interface::{Interface, InterfaceError};
use crate::log::LogError;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;
use thiserror::Error;

/// A run could not go on.
#[derive(Debug, Error)]
pub enum RunError {
    /// The interface failed.
    #[error(transparent)]
    Interface(#[from] InterfaceError),
    /// The log could not be written.
    #[error("log: {0}")]
    Log(#[from] LogError),
    /// An FSM state failed (error, panic).
    #[error("FSM: {0}")]
    State(#[from] crate::fsm::StateError),
    /// An observer failed.
    #[error("observer: {0}")]
    Observer(#[from] crate::observers::ObserverError),
}

/// Why a run ended.
#[derive(Clone, Debug, PartialEq)]
pub enum Ending {
    /// The FSM reached a state output with no transition.
    FsmFinished(String),
    /// The configured duration elapsed.
    Duration,
    /// Stopped from outside (Ctrl-C).
    Interrupted,
    /// A QP step failed: the robots hold their last configuration.
    SafeStop(String),
    /// A state failed.
    StateFailed(String),
}

/// One visited FSM state for the summary.
#[derive(Clone, Debug, PartialEq)]
pub struct VisitedState {
    /// State name.
    pub name: String,
    /// Time it started (s).
    pub start: f64,
    /// Time it ended (s), if it did.
    pub end: Option<f64>,
    /// Its output, if it finished.
    pub output: Option<String>,
}

/// What a run did.
#[derive(Clone, Debug, PartialEq)]
pub struct RunSummary {
    /// Why it ended.
    pub ending: Ending,
    /// Steps run.
    pub steps: u64,
    /// Simulated time (s).
    pub time: f64,
    /// States visited in order.
    pub states: Vec<VisitedState>,
    /// QP failures (time, message).
    pub qp_failures: Vec<(f64, String)>,
    /// The log directory, if any.
    pub log_dir: Option<PathBuf>,
    /// Median and p99 time of the QP step (µs).
    pub step_us: (f64, f64),
    /// Median and p99 time of the FSM's run each cycle (µs); zero without an FSM.
    pub fsm_us: (f64, f64),
    /// Median and p99 of every timed phase of the cycles, in cycle order.
    pub phases: Vec<PhaseTiming>,
}

/// Records the time since `t` for `phase`, and moves `t` on to now.
fn lap(times: &mut PhaseTimes, phase: Phase, t: &mut Instant) {
    let now = Instant::now();
    times.push(phase, (now - *t).as_secs_f64() * 1e6);
    *t = now;
}

/// The device set stored under `key`, if there is one (looked up without building the
/// missing-key error, which would allocate every cycle for a robot without devices).
fn device_set<'c>(c: &'c mut Controller, key: &str) -> Option<&'c mut DeviceSet> {
    if c.datastore.contains_type::<DeviceSet>(key) {
        c.datastore.get_mut::<DeviceSet>(key).ok()
    } else {
        None
    }
}

/// A controller, its FSM and its interface, run step by step.
pub struct Runner {
    /// The controller.
    pub controller: Controller,
    /// The FSM, if any.
    pub fsm: Option<Fsm<Controller>>,
    /// Where sensors come from and commands go.
    pub interface: Box<dyn Interface>,
    /// Stop after this long (s), if set.
    pub duration: Option<f64>,
    /// Estimators run each cycle after the sensors are read, before the FSM.
    pub observers: crate::observers::ObserverPipeline,
    logger: Option<RunLogger>,
    started: bool,
    ending: Option<Ending>,
    qp_failures: Vec<(f64, String)>,
    /// The QP step's total time per cycle.
    step_times: Samples,
    times: PhaseTimes,
    /// This cycle's device command events, for the log (kept between cycles).
    events: Vec<String>,
    /// Datastore keys of the robots' device sets, computed once at start.
    device_keys: Vec<String>,
}

impl Runner {
    /// A runner; `logger` records every step when given.
    pub fn new(
        controller: Controller,
        fsm: Option<Fsm<Controller>>,
        interface: Box<dyn Interface>,
        duration: Option<f64>,
        logger: Option<RunLogger>,
    ) -> Runner {
        Runner {
            controller,
            fsm,
            interface,
            duration,
            observers: crate::observers::ObserverPipeline::new(),
            logger,
            started: false,
            ending: None,
            qp_failures: Vec::new(),
            step_times: Samples::default(),
            times: PhaseTimes::default(),
            events: Vec::new(),
            device_keys: Vec::new(),
        }
    }

    /// True once the run has ended.
    pub fn is_finished(&self) -> bool {
        self.ending.is_some()
    }

    /// Why the run ended, once it has.
    pub fn ending(&self) -> Option<&Ending> {
        self.ending.as_ref()
    }

    /// Runs one control cycle; returns false once the run has ended.
    pub fn cycle(&mut self) -> Result<bool, RunError> {
        if self.ending.is_some() {
            return Ok(false);
        }
        if !self.started {
            self.interface.start(&mut self.controller)?;
            self.observers.reset(&mut self.controller)?;
            self.device_keys = self
                .controller
                .robots
                .iter()
                .map(|r| device_set_key(&r.name))
                .collect();
            self.started = true;
        }
        let t_cycle = Instant::now();
        let mut t = Instant::now();
        self.interface.read(&mut self.controller)?;
        // Commands the FSM gives this cycle carry this cycle's time.
        let now = self.controller.time;
        for key in &self.device_keys {
            if let Some(set) = device_set(&mut self.controller, key) {
                set.set_time(now);
            }
        }
        lap(&mut self.times, Phase::Read, &mut t);
        self.observers.run(&mut self.controller)?;
        lap(&mut self.times, Phase::Observers, &mut t);
        if let Some(fsm) = &mut self.fsm {
            let result = fsm.run(&mut self.controller);
            lap(&mut self.times, Phase::Fsm, &mut t);
            match result {
                Ok(FsmStatus::Done(output)) => {
                    self.ending = Some(Ending::FsmFinished(output));
                }
                Ok(_) => {}
                Err(e) => {
                    self.ending = Some(Ending::StateFailed(e.to_string()));
                    self.controller.hold();
                }
            }
        }
        let mut step_error: Option<StepError> = None;
        let stepped = self.ending.is_none();
        if stepped {
            match self.controller.step() {
                Ok(report) => {
                    let st = report.timings;
                    self.step_times.push(st.total_us);
                    self.times.push(Phase::Build, st.build_us);
                    self.times.push(Phase::Solve, st.solve_us);
                    self.times.push(Phase::Integrate, st.integrate_us);
                }
                Err(e) => step_error = Some(e),
            }
            t = Instant::now();
        }
        if let Some(e) = &step_error {
            let msg = e.to_string();
            self.qp_failures.push((self.controller.time, msg.clone()));
            self.ending = Some(Ending::SafeStop(msg));
        }
        // Device commands of this cycle, for the log (the mailboxes keep them for the
        // interface).
        self.events.clear();
        for key in &self.device_keys {
            if let Some(set) = device_set(&mut self.controller, key) {
                self.events
                    .extend(set.drain_events().into_iter().map(|e| e.to_string()));
            }
        }
        // The interface always gets the (possibly held) command: never a stale one.
        self.interface.write(&mut self.controller)?;
        lap(&mut self.times, Phase::Write, &mut t);
        if let Some(log) = &mut self.logger {
            if let Some(e) = &step_error {
                // Before the row, so that the failure row carries the event.
                log.record_failure(&self.controller, &e.to_string())?;
            }
            if stepped || !self.events.is_empty() {
                log.record(&self.controller, self.fsm.as_ref(), &self.events)?;
            }
            lap(&mut self.times, Phase::Log, &mut t);
        }
        if stepped && step_error.is_none() {
            self.times
                .push(Phase::Cycle, t_cycle.elapsed().as_secs_f64() * 1e6);
        }
        if step_error.is_some() {
            if let Some(fsm) = &mut self.fsm {
                // The run ends here: the active state is stopped (not torn down), and can
                // read the reason in `Controller::step_failure`. A state that fails in its
                // `stop` cannot change the ending, which is already the safe stop.
                let _ = fsm.interrupt(&mut self.controller);
            }
        }
        if self.ending.is_none() {
            if let Some(d) = self.duration {
                if self.controller.time >= d - 1e-9 {
                    self.ending = Some(Ending::Duration);
                }
            }
        }
        Ok(self.ending.is_none())
    }

    /// Runs until the FSM finishes, the duration elapses, a failure, or `stop` is set.
    pub fn run(
        &mut self,
        stop: &AtomicBool,
        mut progress: impl FnMut(&Runner),
    ) -> Result<RunSummary, RunError> {
        if self.fsm.is_none() && self.duration.is_none() {
            // Without an FSM nothing ends the run: a duration is required.
            self.duration = Some(10.0);
        }
        loop {
            if stop.load(Ordering::Relaxed) {
                self.ending = Some(Ending::Interrupted);
                break;
            }
            let go_on = self.cycle()?;
            progress(self);
            if !go_on {
                break;
            }
        }
        self.interface.stop(&mut self.controller);
        Ok(self.summary())
    }

    /// The summary so far (complete once the run has ended).
    pub fn summary(&mut self) -> RunSummary {
        let dt = self.controller.dt;
        let states = self
            .fsm
            .as_ref()
            .map(|f| {
                f.history()
                    .iter()
                    .map(|h| VisitedState {
                        name: h.state.clone(),
                        start: h.start_step as f64 * dt,
                        end: h.end_step.map(|s| s as f64 * dt),
                        output: match &h.outcome {
                            crate::fsm::Outcome::Output(o) => Some(o.clone()),
                            _ => None,
                        },
                    })
                    .collect()
            })
            .unwrap_or_default();
        let phases = self.times.summary();
        let log_dir = self.logger.as_mut().map(|l| {
            let _ = l.flush();
            // The summary is best-effort here (a summary is also taken mid-run); the log
            // rows themselves report write errors.
            let _ = l.write_timing_summary(&phases);
            l.dir()
        });
        RunSummary {
            ending: self.ending.clone().unwrap_or(Ending::Interrupted),
            steps: self.controller.iteration,
            time: self.controller.time,
            states,
            qp_failures: self.qp_failures.clone(),
            log_dir,
            step_us: self.step_times.median_p99(),
            fsm_us: self.times.get(Phase::Fsm).median_p99(),
            phases,
        }
    }

    /// Forgets the phase timings so far (a benchmark's warm-up).
    pub fn reset_phase_times(&mut self) {
        self.times = PhaseTimes::default();
        self.step_times = Samples::default();
    }

    /// The device command events of the last cycle (what the log records beside its row).
    pub fn last_events(&self) -> &[String] {
        &self.events
    }

    /// The phase timings so far.
    pub fn phase_times(&self) -> &PhaseTimes {
        &self.times
    }

    /// Flushes and closes the log.
    pub fn finish_log(&mut self) -> Result<(), RunError> {
        if let Some(l) = self.logger.take() {
            l.finish()?;
        }
        Ok(())
    }
}
