//! End-to-end tests of `tact observer eval-contact`: a short Pepper scenario with two
//! scripted touches on the left elbow, run by the built binary on the simulator, its JSON
//! report checked for shape and consistency; and the errors for bad input.

use serde_json::Value;
use std::path::Path;
use std::process::{Command, Output};

/// A model set whose single tree always predicts ε_exp = 0 (one leaf), for the three
/// joints the scenarios observe: the test exercises the counting, not a trained model.
fn write_zero_model_set(dir: &Path) -> std::path::PathBuf {
    std::fs::write(
        dir.join("zero_tree.json"),
        r#"{"format": "tact-error-model", "version": 1, "kind": "tree",
            "feature_names": ["self.qdot_d"], "base_score": 0.0, "learning_rate": 1.0,
            "trees": [{"nodes": [{"leaf": 0.0}]}]}"#,
    )
    .expect("write tree");
    let set = dir.join("zero_set.json");
    std::fs::write(
        &set,
        r#"{"format": "tact-contact-models", "version": 1,
            "models": [{"file": "zero_tree.json", "features": ["self.qdot_d"],
                        "joints": ["LShoulderRoll", "RShoulderRoll", "RElbowRoll"]}]}"#,
    )
    .expect("write set");
    set
}

/// Pepper holding its stance for 6 s with a ContactObserver on two joints, and `touches`
/// appended as TOML.
fn scenario(touches: &str) -> String {
    format!(
        r#"
[controller]
dt = 0.012
duration = 6.0

[[robots]]
name = "pepper"
module = "pepper"

[[constraints]]
name = "pepper_limits"
type = "joint_limits"
robot = "pepper"

[[tasks]]
name = "pepper_posture"
type = "posture"
robot = "pepper"
stiffness = 8.0
weight = 10.0

[[observers]]
name = "contact"
type = "ContactObserver"
joints = ["LShoulderRoll", "RShoulderRoll"]
threshold_deg = 3.0
models = "does/not/exist.json"

[simulation]
physics_dt = 0.001
{touches}
"#
    )
}

/// Two 1 s pushes of 10 N on the left elbow, inwards then outwards (a firm hand's push).
const TWO_TOUCHES: &str = r#"
[[simulation.touches]]
robot = "pepper"
frame = "LElbow"
force = [0.0, -10.0, 0.0]
start = 1.5
duration = 1.0
ramp = 0.1

[[simulation.touches]]
robot = "pepper"
frame = "LElbow"
force = [0.0, 10.0, 0.0]
start = 4.0
duration = 1.0
ramp = 0.1
"#;

fn tact(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_tact"))
        .args(args)
        .output()
        .expect("run tact")
}

fn path_str(p: &Path) -> &str {
    p.to_str().expect("utf-8 path")
}

#[test]
fn counts_two_touches_on_the_left_elbow() {
    let dir = tempfile::tempdir().expect("tempdir");
    let set = write_zero_model_set(dir.path());
    let manifest = dir.path().join("two_touches.toml");
    std::fs::write(&manifest, scenario(TWO_TOUCHES)).expect("write manifest");
    // The manifest's own `models` names a missing file: --model must replace it.
    let out = tact(&[
        "observer",
        "eval-contact",
        "--model",
        path_str(&set),
        "--manifest",
        path_str(&manifest),
        "--seed",
        "3",
    ]);
    assert!(
        out.status.success(),
        "stderr: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: Value = serde_json::from_slice(&out.stdout).expect("JSON on stdout");
    assert_eq!(v["seed"], 3);
    let exps = v["experiments"].as_array().expect("experiments");
    // Both observed joints are evaluated (the observer's `joints`), in order.
    assert_eq!(exps.len(), 2);
    assert_eq!(exps[0]["joint"], "LShoulderRoll");
    assert_eq!(exps[1]["joint"], "RShoulderRoll");
    for e in exps {
        assert_eq!(e["name"], "two_touches");
        assert_eq!(e["windows"], 2);
        // 3° read back from radians: equal up to rounding.
        assert!(
            (e["threshold_deg"].as_f64().unwrap() - 3.0).abs() < 1e-9,
            "{e}"
        );
        // 6 s at 12 ms.
        assert_eq!(e["steps"], 500);
        let (tp, fn_) = (e["tp"].as_u64().unwrap(), e["fn"].as_u64().unwrap());
        assert_eq!(tp + fn_, 2, "every window is a TP or an FN: {e}");
        assert_eq!(e["missed_windows"].as_array().unwrap().len() as u64, fn_);
        // Samples outside the windows [1.5, 2.5], [4, 5] and their 0.4 s grace: 500
        // samples minus about 2 × 1.4 s / 12 ms ≈ 233, i.e. ≈ 267.
        let free = e["contact_free_samples"].as_u64().unwrap();
        assert!((262..=272).contains(&free), "{free}");
        let fit = e["fit_nrmse_percent"].as_f64().expect("a fit");
        assert!(fit.is_finite());
    }
    // The left shoulder roll carries the push: a 10 N push at the elbow (≈ 0.18 m from the
    // shoulder, ≈ 1.8 N·m against the low-gain servo) holds its residual at 5–8°, above
    // the 3° threshold, while the still stance stays near 2° (measured with ε_exp = 0): both
    // windows are found, nothing else fires. The right arm is not touched: it finds none.
    let l = &exps[0];
    assert_eq!(
        (l["tp"].as_u64(), l["fp"].as_u64()),
        (Some(2), Some(0)),
        "{l}"
    );
    let latency = l["mean_latency_steps"].as_f64().expect("a latency");
    // At least the median's ⌊11/2⌋ + 1 = 6 samples; at most the 0.1 s ramp (9 samples)
    // plus those 6 and a few to build the error.
    assert!((6.0..=25.0).contains(&latency), "{latency}");
    let r = &exps[1];
    assert_eq!(
        (r["tp"].as_u64(), r["fn"].as_u64()),
        (Some(0), Some(2)),
        "{r}"
    );
    assert!(r["mean_latency_steps"].is_null());
    // Totals are the sums.
    let t = &v["totals"];
    assert_eq!(t["windows"], 4);
    assert_eq!(t["tp"], 2);
    assert_eq!(t["fn"], 2);
    assert_eq!(t["recall"].as_f64(), Some(0.5));
    assert_eq!(t["precision"].as_f64(), Some(1.0));
}

#[test]
fn an_unobserved_joint_is_refused() {
    let dir = tempfile::tempdir().expect("tempdir");
    let set = write_zero_model_set(dir.path());
    let manifest = dir.path().join("two_touches.toml");
    std::fs::write(&manifest, scenario(TWO_TOUCHES)).expect("write manifest");
    let out = tact(&[
        "observer",
        "eval-contact",
        "--model",
        path_str(&set),
        "--manifest",
        path_str(&manifest),
        "--joint",
        "RElbowRoll",
    ]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("--joint RElbowRoll is not observed"), "{err}");
    assert!(err.contains("observers[0].joints"), "{err}");
}

#[test]
fn missing_model_file_is_named() {
    let dir = tempfile::tempdir().expect("tempdir");
    let manifest = dir.path().join("two_touches.toml");
    std::fs::write(&manifest, scenario(TWO_TOUCHES)).expect("write manifest");
    let missing = dir.path().join("no_such_set.json");
    let out = tact(&[
        "observer",
        "eval-contact",
        "--model",
        path_str(&missing),
        "--manifest",
        path_str(&manifest),
    ]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("model set") && err.contains("no_such_set.json"),
        "{err}"
    );
    assert!(out.stdout.is_empty(), "no report on failure");
}

#[test]
fn manifest_without_touches_is_refused_unless_contact_free() {
    let dir = tempfile::tempdir().expect("tempdir");
    let set = write_zero_model_set(dir.path());
    let manifest = dir.path().join("still.toml");
    std::fs::write(&manifest, scenario("")).expect("write manifest");
    let args = [
        "observer",
        "eval-contact",
        "--model",
        path_str(&set),
        "--manifest",
        path_str(&manifest),
        "--duration",
        "2.0",
    ];
    let out = tact(&args);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("still.toml"), "{err}");
    assert!(err.contains("no [[simulation.touches]]"), "{err}");
    assert!(err.contains("--contact-free"), "{err}");
    // Accepted as a free-motion run: no window, every sample contact-free.
    let mut free_args = args.to_vec();
    free_args.push("--contact-free");
    let out = tact(&free_args);
    assert!(
        out.status.success(),
        "stderr: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: Value = serde_json::from_slice(&out.stdout).expect("JSON");
    let e = &v["experiments"][0];
    assert_eq!(
        (e["windows"].as_u64(), e["tp"].as_u64()),
        (Some(0), Some(0))
    );
    assert_eq!(e["fn"], 0);
    assert_eq!(e["steps"], 167);
    assert_eq!(e["contact_free_samples"], e["steps"]);
}

#[test]
fn table1_1_lsroll_scenario_with_the_committed_boosted_model() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let manifest = root.join("examples/contact_observer/table1_1_lsroll.toml");
    let model = root.join("examples/contact_observer/models/boosted.json");
    let text = std::fs::read_to_string(&manifest).expect("read scenario");
    let table: toml::Table = toml::from_str(&text).expect("scenario TOML");
    let starts: Vec<f64> = table["simulation"]["touches"]
        .as_array()
        .expect("touches")
        .iter()
        .map(|t| t["start"].as_float().expect("start"))
        .collect();
    // Table 1.1 counts about 20 windows per experiment.
    assert_eq!(starts.len(), 20);
    // The first 16 s only: the touches starting later are never applied and must not count
    // as windows (16 s is a fifth of the run, to keep the test short).
    let duration = 16.0;
    let expected_windows = starts.iter().filter(|&&s| s <= duration).count() as u64;
    assert!(expected_windows >= 4, "{expected_windows}");
    let out = tact(&[
        "observer",
        "eval-contact",
        "--model",
        path_str(&model),
        "--manifest",
        path_str(&manifest),
        "--duration",
        "16",
    ]);
    assert!(
        out.status.success(),
        "stderr: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: Value = serde_json::from_slice(&out.stdout).expect("JSON");
    let e = &v["experiments"][0];
    assert_eq!(e["joint"], "LShoulderRoll");
    assert_eq!(e["windows"].as_u64(), Some(expected_windows));
    let (tp, fn_) = (e["tp"].as_u64().unwrap(), e["fn"].as_u64().unwrap());
    assert_eq!(tp + fn_, expected_windows);
    // The full run detects 19 of the 20 pushes with this model (README, Table 1.1 section;
    // the missed one comes later); the first 16 s are the same simulation (deterministic
    // for seed 0), and every window in them is found.
    assert_eq!(fn_, 0, "{e}");
    // The model explains the free motion: measured 63.2 % over these 16 s (68 % over the
    // whole run, README), against −177 % with ε_exp = 0; 30 % leaves room for retraining.
    assert!(e["fit_nrmse_percent"].as_f64().unwrap() > 30.0, "{e}");
}
