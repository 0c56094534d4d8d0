//! The Ch. 5 pipeline inside a controller: the observer `human_torque` and the FSM state
//! `AssistTrial`, talking through the datastore.
//!
//! # Datastore (all `f64` unless said)
//! Read by the observer:
//! - `assist.trial`: the phase running, set by `AssistTrial`: k ≥ 1 during trial k, 0
//!   during the unassisted motion (the observer then does nothing), −1 (or absent) between;
//! - `assist.tau_a_applied`: the assistive torque (N·m) realised on the joint over the last
//!   control period by whatever applies it; absent means none was applied (eq. 5.5–5.11
//!   then take τ_a = 0);
//! - `assist.predictor` ([`Mlp`]): the experience model, read when a trial starts; without
//!   it the trial uses the observer alone (trial 1).
//!
//! Written by the observer, every control period of a trial (log them with `[log]
//! datastore_prefixes = ["assist."]`): `assist.tau_task` (eq. 5.4), `assist.tau_obs`
//! (eq. 5.11; the initial guess eq. 5.20 at the onset), `assist.tau_pred` (eq. 5.12),
//! `assist.w` (eq. 5.14), `assist.tau_hat` (eq. 5.13), `assist.tau_a` (the target τ_a*,
//! eq. 5.15), `assist.force_n` (the normal force that produces τ_a* at `contact_distance`),
//! `assist.assisting` (1 from the onset), and `assist.samples`
//! (`Vec<`[`ExperienceSample`]`>`): the trial's experience samples (eq. 5.12's training set).
//!
//! `AssistTrial` sets `assist.trial` for `duration` seconds, then sets it back to −1 and,
//! with `train = true`, trains the experience model on `assist.samples` in a thread beside
//! the control loop (`assist.training`); the next `AssistTrial` takes the model at its start
//! (waiting for the thread only if it is not done) and stores it as `assist.predictor`.
//!
//! **Onset.** The controller cannot know when the person decides to move; it sees them
//! start. A trial's assistance, its initial guess and the task error's integral start at
//! the first period whose elevation rate exceeds `onset_deg_s`.

use crate::experience::{assistive_torque, fuse, train_predictor, ExperienceSample, WeightRule};
use crate::limb::Limb;
use crate::nn::{Mlp, TrainOptions};
use crate::observer::{Discretisation, HumanTorqueObserver};
use crate::scaption::{v1, TaskError};
use schemars::JsonSchema;
use serde::Deserialize;
use std::time::Instant;
use tact_framework::config::typed::{bounds, Num};
use tact_framework::config::{ConfigError, Range};
use tact_framework::controller::Controller;
use tact_framework::fsm::{State, StateConfig, StateError, StateSpec};
use tact_framework::observers::{Observer, ObserverError};
use tact_framework::plugin::{ObserverType, StateType};
use toml::Table;

/// Datastore key of the running trial.
pub const TRIAL_KEY: &str = "assist.trial";
/// Datastore key of the assistive torque realised over the last period.
pub const APPLIED_KEY: &str = "assist.tau_a_applied";
/// Datastore key of the experience model.
pub const PREDICTOR_KEY: &str = "assist.predictor";
/// Datastore key of the experience model's training thread.
pub const TRAINING_KEY: &str = "assist.training";
/// The training thread of an experience model.
type Training = std::thread::JoinHandle<Result<Mlp, String>>;
/// Datastore key of the running trial's experience samples.
pub const SAMPLES_KEY: &str = "assist.samples";

tact_framework::bound!(
    /// An elevation rate (deg/s).
    pub RateDegS = Range::closed(0.0, 1000.0, "deg/s")
);
tact_framework::bound!(
    /// A target elevation (deg).
    pub TargetDeg = Range::closed(-360.0, 360.0, "deg")
);

fn d_joint() -> String {
    "RArm_2".into()
}
fn d_peak() -> Num<TargetDeg> {
    Num::new(90.0).expect("in range")
}
fn d_onset() -> Num<RateDegS> {
    Num::new(10.0).expect("in range")
}
fn d_distance() -> Num<bounds::Length> {
    // Mid-forearm on tact-human: upper arm 0.25 m plus half the 0.29 m forearm.
    Num::new(0.395).expect("in range")
}

/// The keys of a `human_torque` observer.
#[derive(Debug, Clone, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct HumanTorqueConfig {
    /// The robot (human model) observed.
    pub robot: String,
    /// The assisted joint.
    #[serde(default = "d_joint")]
    pub joint: String,
    /// The task's target elevation q* (deg): shoulder height.
    #[serde(default = "d_peak")]
    pub peak_deg: Num<TargetDeg>,
    /// The task-torque network (eq. 5.4), a `tact-mlp-1` JSON file (relative to the
    /// manifest), as `tact assist simulate` writes it.
    pub task_network: String,
    /// Elevation rate at which a trial's assistance starts (deg/s).
    #[serde(default = "d_onset")]
    pub onset_deg_s: Num<RateDegS>,
    /// Distance from the joint axis to the contact on the forearm (m), for `assist.force_n`.
    #[serde(default = "d_distance")]
    pub contact_distance: Num<bounds::Length>,
    /// The observer's discretisation (`constant_acceleration`: the limb moves continuously
    /// under torques held over the period, as in the simulator; `semi_implicit_euler`:
    /// eq. 5.7 as printed).
    #[serde(default)]
    #[schemars(with = "String")]
    pub discretisation: Discretisation,
    /// `E_test` tolerance of the confidence-weight rule (N·m).
    #[serde(default)]
    pub tolerance_nm: Option<f64>,
}

/// The per-trial state of the observer.
#[derive(Debug, Default)]
struct Trial {
    number: f64,
    started: bool,
    err: TaskError,
    prev: Option<(f64, f64)>,
    w: f64,
    last_pred: Option<f64>,
    tau_a_prev: f64,
    pending: Option<[f64; 4]>,
}

/// The observer `human_torque`; see the module documentation.
pub struct HumanTorqueEstimator {
    name: String,
    cfg: HumanTorqueConfig,
    network: Mlp,
    rule: WeightRule,
    limb: Option<Limb>,
    index: (usize, usize),
    predictor: Option<Mlp>,
    trial: Trial,
}

impl HumanTorqueEstimator {
    fn resolve(&mut self, ctl: &Controller) -> Result<(), ObserverError> {
        let err = |m: String| ObserverError::new(&self.name, m);
        let r = ctl.robot(&self.cfg.robot).map_err(|e| err(e.to_string()))?;
        let model = (*r.model).clone();
        let posture: Vec<(String, f64)> = model
            .actuated_joints()
            .filter(|j| j.name != self.cfg.joint)
            .map(|j| (j.name.clone(), r.q[j.q_index]))
            .collect();
        let limb = Limb::new(model, &posture, std::slice::from_ref(&self.cfg.joint))
            .map_err(|e| err(format!("joint: {e:#}")))?;
        let j = &r.model.joints[r.model.joint_index(&self.cfg.joint).expect("checked")];
        self.index = (j.q_index, j.v_index);
        self.limb = Some(limb);
        Ok(())
    }
}

impl ObserverType for HumanTorqueEstimator {
    const TYPE_NAME: &'static str = "human_torque";
    type Config = HumanTorqueConfig;

    fn build(name: &str, cfg: HumanTorqueConfig) -> Result<Self, ConfigError> {
        let owner = format!("observer '{name}'");
        let path = tact_framework::manifest::resolve_path(&cfg.task_network);
        let network = Mlp::load(&path).map_err(|e| ConfigError {
            owner: owner.clone(),
            key: "task_network".into(),
            message: format!("{e:#}"),
        })?;
        if network.n_inputs() != 3 {
            return Err(ConfigError {
                owner,
                key: "task_network".into(),
                message: format!(
                    "{}: {} inputs, the task network has 3 (e, ∫e, ė)",
                    path.display(),
                    network.n_inputs()
                ),
            });
        }
        let mut rule = WeightRule::default();
        if let Some(t) = cfg.tolerance_nm {
            rule.tolerance_nm = t;
        }
        rule.validate().map_err(|e| ConfigError {
            owner: format!("observer '{name}'"),
            key: "tolerance_nm".into(),
            message: format!("{e:#}"),
        })?;
        Ok(HumanTorqueEstimator {
            name: name.into(),
            cfg,
            network,
            rule,
            limb: None,
            index: (0, 0),
            predictor: None,
            trial: Trial::default(),
        })
    }
}

impl Observer for HumanTorqueEstimator {
    fn name(&self) -> &str {
        &self.name
    }

    fn type_name(&self) -> &'static str {
        Self::TYPE_NAME
    }

    fn reset(&mut self, ctl: &mut Controller) -> Result<(), ObserverError> {
        self.resolve(ctl)?;
        self.trial = Trial::default();
        Ok(())
    }

    fn run(&mut self, ctl: &mut Controller) -> Result<(), ObserverError> {
        if self.limb.is_none() {
            self.resolve(ctl)?;
        }
        let dt = ctl.dt;
        let ds = &mut ctl.datastore;
        let number = ds.find::<f64>(TRIAL_KEY).copied().unwrap_or(-1.0);
        let applied = ds.find::<f64>(APPLIED_KEY).copied().unwrap_or(0.0);
        if number != self.trial.number {
            self.trial = Trial {
                number,
                ..Trial::default()
            };
            self.predictor = ds.find::<Mlp>(PREDICTOR_KEY).cloned();
            ds.insert(SAMPLES_KEY, Vec::<ExperienceSample>::new());
        }
        if number < 1.0 {
            ds.insert("assist.assisting", 0.0);
            return Ok(());
        }
        let robot = ctl
            .robot(&self.cfg.robot)
            .map_err(|e| ObserverError::new(&self.name, e.to_string()))?;
        let (q, qd) = (
            robot.q_measured[self.index.0],
            robot.v_measured[self.index.1],
        );
        let limb = self.limb.as_mut().expect("resolved above");
        let target = self.cfg.peak_deg.get().to_radians();
        let t = &mut self.trial;
        let prev = t.prev.replace((q, qd));
        let tau_obs = if !t.started {
            if qd < self.cfg.onset_deg_s.get().to_radians() {
                ctl.datastore.insert("assist.assisting", 0.0);
                return Ok(());
            }
            t.started = true;
            t.err = TaskError::first(target, q, qd);
            HumanTorqueObserver::initial_guess(limb, &v1(q), &v1(qd))[0]
        } else {
            t.err = t.err.next(target, q, qd, dt);
            let (q0, qd0) = prev.expect("a started trial has a previous sample");
            HumanTorqueObserver::observe_step(
                limb,
                &v1(q0),
                &v1(qd0),
                &v1(applied),
                &v1(q),
                dt,
                self.cfg.discretisation,
            )[0]
        };
        let features = [t.err.e, t.err.int_e, t.err.de, t.tau_a_prev];
        let tau_pred = match &self.predictor {
            Some(model) => {
                t.w = match t.last_pred {
                    Some(p) => self.rule.update(t.w, (p - tau_obs).abs()),
                    None => self.rule.initial,
                };
                let p = model.eval(&features);
                t.last_pred = Some(p);
                p
            }
            None => 0.0,
        };
        let tau_task = self.network.eval(&t.err.features());
        let tau_hat = fuse(t.w, tau_obs, tau_pred);
        let tau_a = assistive_torque(tau_task, tau_hat);
        let ds = &mut ctl.datastore;
        if let (Some(f), Ok(samples)) = (
            t.pending.take(),
            ds.get_mut::<Vec<ExperienceSample>>(SAMPLES_KEY),
        ) {
            // The initial guess is never a label: `pending` is empty at the onset.
            samples.push(ExperienceSample {
                features: f,
                label: tau_obs,
            });
        }
        t.pending = Some(features);
        t.tau_a_prev = tau_a;
        for (key, value) in [
            ("assist.tau_task", tau_task),
            ("assist.tau_obs", tau_obs),
            ("assist.tau_pred", tau_pred),
            ("assist.w", t.w),
            ("assist.tau_hat", tau_hat),
            ("assist.tau_a", tau_a),
            (
                "assist.force_n",
                tau_a.abs() / self.cfg.contact_distance.get(),
            ),
            ("assist.assisting", 1.0),
        ] {
            ds.insert(key, value);
        }
        Ok(())
    }
}

fn d_epochs() -> u32 {
    4000
}

/// The keys of an `AssistTrial` state.
#[derive(Debug, Clone, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct AssistTrialConfig {
    /// The trial number: ≥ 1 for an assisted trial, 0 for the unassisted motion.
    pub trial: u32,
    /// How long the trial lasts (s).
    pub duration: Num<bounds::Duration>,
    /// Train the experience model on this trial's samples at its end.
    #[serde(default)]
    pub train: bool,
    /// Adam iterations of that training.
    #[serde(default = "d_epochs")]
    pub epochs: u32,
}

/// The FSM state `AssistTrial`; see the module documentation. Outputs `"OK"`.
#[derive(Debug)]
pub struct AssistTrial {
    name: String,
    config: StateConfig,
    cfg: Option<AssistTrialConfig>,
    remaining: f64,
}

impl StateType for AssistTrial {
    const TYPE_NAME: &'static str = "AssistTrial";
    type Config = AssistTrialConfig;
    fn from_spec(spec: &StateSpec<Controller>) -> Result<Self, StateError> {
        Ok(AssistTrial {
            name: spec.name.clone(),
            config: StateConfig::new(&spec.name),
            cfg: None,
            remaining: 0.0,
        })
    }
}

impl State<Controller> for AssistTrial {
    fn name(&self) -> &str {
        &self.name
    }

    fn configure(&mut self, config: &Table) -> Result<(), StateError> {
        self.config.merge(config);
        self.cfg = Some(self.config.parse()?);
        Ok(())
    }

    fn start(&mut self, ctl: &mut Controller) -> Result<(), StateError> {
        let cfg = self
            .cfg
            .as_ref()
            .ok_or_else(|| self.config.error("trial", "missing (required)"))?;
        self.remaining = cfg.duration.get();
        if let Ok(handle) = ctl.datastore.take::<Training>(TRAINING_KEY) {
            // The previous trial's model: waits only if its training is not done yet.
            let waited = Instant::now();
            let finished = handle.is_finished();
            let model = handle
                .join()
                .map_err(|_| StateError::failed(&self.name, "the training thread panicked"))?
                .map_err(|e| StateError::failed(&self.name, e))?;
            if !finished {
                eprintln!(
                    "{}: waited {:.1} ms for the experience model",
                    self.name,
                    waited.elapsed().as_secs_f64() * 1e3
                );
            }
            ctl.datastore.insert(PREDICTOR_KEY, model);
        }
        ctl.datastore.insert(TRIAL_KEY, f64::from(cfg.trial));
        Ok(())
    }

    fn run(&mut self, ctl: &mut Controller) -> Result<Option<String>, StateError> {
        self.remaining -= ctl.dt;
        if self.remaining > 1e-9 {
            return Ok(None);
        }
        ctl.datastore.insert(TRIAL_KEY, -1.0);
        let Some(cfg) = &self.cfg else {
            return Ok(Some("OK".into()));
        };
        if cfg.train {
            let samples = ctl
                .datastore
                .find::<Vec<ExperienceSample>>(SAMPLES_KEY)
                .cloned()
                .ok_or_else(|| {
                    StateError::failed(
                        &self.name,
                        format!("no `{SAMPLES_KEY}` in the datastore: is a `human_torque` observer running?"),
                    )
                })?;
            let opts = TrainOptions {
                epochs: cfg.epochs as usize,
                ..TrainOptions::default()
            };
            let name = self.name.clone();
            // Trained beside the control loop, which goes on; the next AssistTrial picks
            // the model up at its start.
            let handle: Training = std::thread::spawn(move || {
                let started = Instant::now();
                let model = train_predictor(&samples, &opts).map_err(|e| {
                    format!(
                        "training the experience model on {} samples: {e:#}",
                        samples.len()
                    )
                })?;
                // Wall-clock time goes to stderr, not the log, so that the logs of
                // identical runs stay identical.
                eprintln!(
                    "{name}: experience model trained on {} samples in {:.1} ms (beside the control loop)",
                    samples.len(),
                    started.elapsed().as_secs_f64() * 1e3
                );
                Ok(model)
            });
            ctl.datastore.insert(TRAINING_KEY, handle);
        }
        Ok(Some("OK".into()))
    }

    fn teardown(&mut self, ctl: &mut Controller) {
        ctl.datastore.insert(TRIAL_KEY, -1.0);
    }
}

/// Registers the observer, the state and the `frail_person` agent.
pub(crate) fn register(r: &mut tact_framework::plugin::Registrar) {
    r.observer::<HumanTorqueEstimator>();
    r.state::<AssistTrial>();
    r.agent::<crate::agent::FrailPersonAgent>();
}
