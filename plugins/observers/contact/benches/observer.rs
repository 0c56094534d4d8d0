//! Cost of the contact observer (SPEC §4: "control period 12 ms; prediction must fit
//! easily"). Run with `cargo bench -p tact-contact-observer --bench observer`.
//!
//! - `step_*`: one `ContactObserver::run` on Pepper's 17 reference joints (features,
//!   model inference, median filter over 11 samples, isolation, datastore updates), each
//!   joint with its own model: `boosted` = 50 trees of depth ≤ 8 on the thesis' 6 features
//!   (self and parent q̇_d, q̈_d, τ_d), `tree` = one regression tree on the same features,
//!   `zero` = ε_exp = 0 (the cost of everything but inference). Target: boosted ≤ 20 µs.
//! - `step_committed_*`: the whole step with the committed model sets of
//!   `examples/contact_observer/models/` (their memory and measured-gravity features
//!   included). Target: boosted ≤ 20 µs.
//! - `infer_committed_*`: features + inference + filter with the committed model sets of
//!   `examples/contact_observer/models/` (each joint its motor type's model and features).
//! - `infer_*`: the same per-joint work without the datastore: feature vector, model
//!   inference and median filter for the 17 joints. `step_*` minus `infer_*` is the cost of
//!   publishing the report and the per-joint entries.
//! - `datastore_updates`: only the 69 `DataStore::get_mut` calls of a step (4 entries per
//!   joint and the report).
//! - `train_boosted_20k`: fitting one motor type's boosted model (50 trees, η = 0.3,
//!   depth 8) on 20 000 rows × 6 features; `train_tree_20k`: one tree on the same rows.
//!
//! The models are trained here on a smooth synthetic target, so every tree is grown to its
//! full depth, as a model of real data is; the cost of inference depends on the depth of
//! the trees, not on what they learned.

use std::sync::Arc;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use tact_contact_observer::features::{FeatureSpec, JointFeatures};
use tact_contact_observer::filter::MedianFilter;
use tact_contact_observer::model::{
    BoostParams, BoostedTrees, Dataset, ErrorModel, RegressionTree, TreeParams,
};
use tact_contact_observer::observer::ContactObserver;
use tact_framework::controller::Controller;
use tact_framework::observers::Observer;
use tact_framework::robot::{find_robot_module, Robot};
// Named so that the pepper module's registration is linked into the benchmark.
use tact_pepper as _;

fn main() {
    divan::main();
}

/// The 6 features of the thesis' Ch. 2 model: the joint's and its neighbour's motion.
const FEATURES: [&str; 6] = [
    "self.qdot_d",
    "self.qddot_d",
    "self.tau_d",
    "parent.qdot_d",
    "parent.qddot_d",
    "parent.tau_d",
];

/// `n` rows of a smooth, non-additive function of 6 inputs on [-2, 2]^6.
fn dataset(n: usize, seed: u64) -> Dataset {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let features: Vec<Vec<f64>> = (0..n)
        .map(|_| (0..6).map(|_| rng.random_range(-2.0..2.0)).collect())
        .collect();
    let targets = features
        .iter()
        .map(|x| (2.0 * x[0]).sin() + 0.5 * x[1] * x[2] + 0.3 * x[3] * x[3] - 0.2 * x[4])
        .collect();
    Dataset::with_default_names(features, targets).expect("valid dataset")
}

/// New desired motion (and with it a new tracking error) for the next step: outside the
/// observer's cost, but cheap next to it (3 × 20 random numbers).
fn new_motion(r: &mut Robot, rng: &mut ChaCha8Rng) {
    for i in 0..r.v.len() {
        r.v[i] = rng.random_range(-1.0..1.0);
        r.a[i] = rng.random_range(-2.0..2.0);
        r.tau[i] = rng.random_range(-2.0..2.0);
    }
}

/// Times `obs.run` after a reset, the desired motion changing every step.
fn bench_run(bencher: divan::Bencher, mut ctl: Controller, mut obs: ContactObserver) {
    obs.reset(&mut ctl).expect("reset");
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    bencher.bench_local(|| {
        new_motion(&mut ctl.robots[0], &mut rng);
        obs.run(&mut ctl).expect("run");
        divan::black_box(&ctl.datastore);
    });
}

fn pepper() -> Controller {
    let module = find_robot_module("pepper").expect("the pepper module is linked");
    let robot = Robot::from_module("pepper", Arc::from(module), None).expect("pepper");
    let mut ctl = Controller::new(0.012);
    ctl.add_robot(robot);
    ctl
}

/// An observer on all of Pepper's reference joints, each with `model`, after one warm-up
/// run; the control state moves between runs so that the features change.
fn bench_step(bencher: divan::Bencher, model: Option<Arc<dyn ErrorModel>>) {
    let ctl = pepper();
    let mut obs = ContactObserver::new("contact", "pepper");
    let joints: Vec<String> = {
        let r = &ctl.robots[0];
        r.reference_joints
            .iter()
            .map(|&b| r.model.joints[b].name.clone())
            .collect()
    };
    assert_eq!(joints.len(), 17, "Pepper has 17 reference joints");
    if let Some(m) = &model {
        let spec = FeatureSpec::parse(&FEATURES).expect("feature names");
        for j in &joints {
            obs = obs.with_model(j.as_str(), spec.clone(), Arc::clone(m));
        }
    }
    bench_run(bencher, ctl, obs);
}

/// Observer step, 17 joints, 50-tree boosted models.
#[divan::bench]
fn step_boosted(bencher: divan::Bencher) {
    let m = BoostedTrees::fit(&dataset(20_000, 1), &BoostParams::default()).expect("fit");
    bench_step(bencher, Some(Arc::new(m)));
}

/// Observer step, 17 joints, single-tree models.
#[divan::bench]
fn step_tree(bencher: divan::Bencher) {
    let m = RegressionTree::fit(&dataset(20_000, 1), &TreeParams::default()).expect("fit");
    bench_step(bencher, Some(Arc::new(m)));
}

/// Observer step, 17 joints, ε_exp = 0.
#[divan::bench]
fn step_zero(bencher: divan::Bencher) {
    bench_step(bencher, None);
}

/// Features, inference and median filter of the 17 joints, as the observer does per step.
fn bench_infer(bencher: divan::Bencher, model: Arc<dyn ErrorModel>) {
    let mut ctl = pepper();
    let spec = FeatureSpec::parse(&FEATURES).expect("feature names");
    let r = &ctl.robots[0];
    let mut joints: Vec<(JointFeatures, MedianFilter, usize)> = r
        .reference_joints
        .iter()
        .map(|&b| {
            let f = JointFeatures::resolve(&spec, r, b).expect("features resolve");
            let mut m = MedianFilter::new(11);
            m.prime(0.0);
            (f, m, r.model.joints[b].q_index)
        })
        .collect();
    assert_eq!(joints.len(), 17, "Pepper has 17 reference joints");
    let mut buf = vec![0.0; FEATURES.len()];
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    bencher.bench_local(|| {
        new_motion(&mut ctl.robots[0], &mut rng);
        let r = &ctl.robots[0];
        let mut any = false;
        for (f, filter, qi) in &mut joints {
            f.fill(r, &mut buf);
            let error = r.q[*qi] - r.q_measured[*qi];
            let filtered = filter.push(error - model.predict(&buf));
            any |= filtered.abs() > 0.0436;
        }
        divan::black_box(any)
    });
}

/// Features + inference + filter of the 17 joints with the committed model set `set`
/// (`examples/contact_observer/models/`), each joint with its motor type's model.
fn bench_committed(bencher: divan::Bencher, set: &str) {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../../examples/contact_observer/models")
        .join(set);
    let models = tact_contact_observer::model_set::load_model_set(&path).expect("model set");
    let mut ctl = pepper();
    let r = &ctl.robots[0];
    let mut joints: Vec<(JointFeatures, Arc<dyn ErrorModel>, MedianFilter, usize)> = r
        .reference_joints
        .iter()
        .map(|&b| {
            let name = &r.model.joints[b].name;
            let jm = &models
                .iter()
                .find(|(j, _)| j == name)
                .unwrap_or_else(|| panic!("no model for {name}"))
                .1;
            let f = JointFeatures::resolve(&jm.spec, r, b).expect("features resolve");
            let mut m = MedianFilter::new(11);
            m.prime(0.0);
            (f, Arc::clone(&jm.model), m, r.model.joints[b].q_index)
        })
        .collect();
    assert_eq!(joints.len(), 17, "Pepper has 17 reference joints");
    let mut buf = vec![0.0; joints.iter().map(|j| j.0.len()).max().unwrap_or(0)];
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    bencher.bench_local(|| {
        new_motion(&mut ctl.robots[0], &mut rng);
        let r = &ctl.robots[0];
        let mut any = false;
        for (f, model, filter, qi) in &mut joints {
            let x = &mut buf[..f.len()];
            f.fill(r, x);
            let error = r.q[*qi] - r.q_measured[*qi];
            let filtered = filter.push(error - model.predict(x));
            any |= filtered.abs() > 0.0436;
        }
        divan::black_box(any)
    });
}

/// The whole `ContactObserver::run` (as `step_*`) with the committed model set `set`:
/// memory features, the gravity torques at the measured configuration (one RNEA per step
/// when a model reads them), inference, filter, isolation and datastore updates.
fn bench_step_committed(bencher: divan::Bencher, set: &str) {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../../examples/contact_observer/models")
        .join(set);
    let models = tact_contact_observer::model_set::load_model_set(&path).expect("model set");
    let ctl = pepper();
    let obs = ContactObserver::new("contact", "pepper").with_models(models);
    bench_run(bencher, ctl, obs);
}

/// The whole observer step, 17 joints, the committed boosted model set.
#[divan::bench(sample_count = 2000)]
fn step_committed_boosted(bencher: divan::Bencher) {
    bench_step_committed(bencher, "boosted.json");
}

/// The whole observer step, 17 joints, the committed single-tree model set.
#[divan::bench(sample_count = 2000)]
fn step_committed_tree(bencher: divan::Bencher) {
    bench_step_committed(bencher, "tree.json");
}

/// The gravity pass at the measured configuration that `tau_g_meas` features need (once
/// per step for all joints).
#[divan::bench(sample_count = 2000)]
fn measured_gravity_pass(bencher: divan::Bencher) {
    let ctl = pepper();
    let r = &ctl.robots[0];
    let mut data = tact_framework::dynamics::Data::new(&r.model);
    let q = r.q_measured.clone();
    bencher.bench_local(|| {
        divan::black_box(tact_framework::dynamics::gravity(&r.model, &mut data, &q)[0]);
    });
}

/// Features + inference + filter, 17 joints, the committed boosted model set.
#[divan::bench]
fn infer_committed_boosted(bencher: divan::Bencher) {
    bench_committed(bencher, "boosted.json");
}

/// Features + inference + filter, 17 joints, the committed single-tree model set.
#[divan::bench]
fn infer_committed_tree(bencher: divan::Bencher) {
    bench_committed(bencher, "tree.json");
}

/// Features + inference + filter, 17 joints, 50-tree boosted models.
#[divan::bench]
fn infer_boosted(bencher: divan::Bencher) {
    let m = BoostedTrees::fit(&dataset(20_000, 1), &BoostParams::default()).expect("fit");
    bench_infer(bencher, Arc::new(m));
}

/// Features + inference + filter, 17 joints, single-tree models.
#[divan::bench]
fn infer_tree(bencher: divan::Bencher) {
    let m = RegressionTree::fit(&dataset(20_000, 1), &TreeParams::default()).expect("fit");
    bench_infer(bencher, Arc::new(m));
}

/// The datastore traffic of one observer step alone: `get_mut` of the 35 entries the
/// observer updates in place (17 residuals, 17 flags, the report), on a store holding just
/// them.
#[divan::bench]
fn datastore_updates(bencher: divan::Bencher) {
    let mut ctl = pepper();
    let mut obs = ContactObserver::new("contact", "pepper");
    obs.reset(&mut ctl).expect("reset");
    let keys: Vec<String> = {
        let r = &ctl.robots[0];
        r.reference_joints
            .iter()
            .flat_map(|&b| {
                let j = &r.model.joints[b].name;
                [
                    ContactObserver::residual_key("pepper", j),
                    ContactObserver::contact_key("pepper", j),
                    ContactObserver::error_key("pepper", j),
                    ContactObserver::expected_key("pepper", j),
                ]
            })
            .collect()
    };
    bencher.bench_local(|| {
        for (i, k) in keys.iter().enumerate() {
            if i % 4 == 1 {
                let c = ctl.datastore.get_mut::<bool>(k).expect("flag");
                *c = !*c;
            } else {
                *ctl.datastore.get_mut::<f64>(k).expect("number") += 1e-9;
            }
        }
        let report = ctl
            .datastore
            .get_mut::<tact_contact_observer::observer::ContactReport>(
                &ContactObserver::report_key("pepper"),
            )
            .expect("report");
        report.time += 1e-9;
    });
}

/// Training one motor type's boosted model on 20k rows × 6 features.
#[divan::bench(sample_count = 5, sample_size = 1)]
fn train_boosted_20k(bencher: divan::Bencher) {
    let data = dataset(20_000, 16);
    bencher.bench_local(|| BoostedTrees::fit(&data, &BoostParams::default()).expect("fit"));
}

/// The same with the least-squares linear base (`--base linear`).
#[divan::bench(sample_count = 5, sample_size = 1)]
fn train_boosted_20k_linear_base(bencher: divan::Bencher) {
    let data = dataset(20_000, 16);
    let params = BoostParams {
        linear_base: true,
        ..BoostParams::default()
    };
    bencher.bench_local(|| BoostedTrees::fit(&data, &params).expect("fit"));
}

/// Training one regression tree on 20k rows × 6 features.
#[divan::bench(sample_count = 10, sample_size = 1)]
fn train_tree_20k(bencher: divan::Bencher) {
    let data = dataset(20_000, 16);
    bencher.bench_local(|| RegressionTree::fit(&data, &TreeParams::default()).expect("fit"));
}
