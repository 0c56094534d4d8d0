//! The scaption scenario (issue 17) through `tact run` and `tact assist report`: the
//! `frail_person` agent stalls below shoulder height, the `human_torque` observer and
//! `AssistTrial` states run the trials, and trial 2 starts on the experience model trained
//! on trial 1.
//!
//! The example, examples/assistance/scaption.toml, with 2 ms physics steps and 1 000
//! training epochs keeps the test to seconds. Its timing is kept: a faster raise gives the
//! arm the momentum to coast higher (a 1 s raise reached 78°, measured).

use std::path::Path;
use std::process::Command;
use tact_framework::model::{Model, RootJoint};
use tact_human_torque::limb::Limb;
use tact_human_torque::scaption::ScaptionConfig;

/// The example manifest with the shortened timing.
fn short_manifest() -> String {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(root.join("examples/assistance/scaption.toml")).unwrap();
    let network = root.join("examples/assistance/task_network.json");
    let mut out = text;
    let network = format!("task_network = {:?}", network.display().to_string());
    for (from, to) in [
        ("task_network = \"task_network.json\"", network.as_str()),
        ("train = true", "train = true\nepochs = 1000"),
        // 2 ms physics steps: six per control period, still well below the arm's ~1 s
        // swing period, and half the simulation cost.
        ("physics_dt = 0.001", "physics_dt = 0.002"),
    ] {
        // Every substitution must hit: the test is otherwise not the scenario it says.
        assert!(out.contains(from), "the example has no `{from}`");
        out = out.replace(from, to);
    }
    out.push('\n');
    out
}

/// The elevation (deg) where the arm's gravity torque equals `limit` (N·m): the highest a
/// person with that torque capacity can hold the arm.
fn stall_angle_deg(limit: f64) -> f64 {
    let model = Model::from_urdf_str(tact_human::URDF, RootJoint::Fixed, "human.urdf").unwrap();
    let mut limb = ScaptionConfig::default().limb(model).unwrap();
    let gravity = |deg: f64, limb: &mut Limb| {
        let q = nalgebra::DVector::from_element(1, f64::to_radians(deg));
        limb.dynamics(&q, &nalgebra::DVector::zeros(1)).1[0]
    };
    let (mut lo, mut hi) = (0.0, 90.0);
    assert!(
        gravity(hi, &mut limb) > limit,
        "the arm is not frail at 90°"
    );
    for _ in 0..50 {
        let mid = 0.5 * (lo + hi);
        if gravity(mid, &mut limb) > limit {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    lo
}

#[test]
fn scaption_run_stalls_unassisted_and_trial_2_starts_on_the_experience_model() {
    let dir = tempfile::tempdir().unwrap();
    let manifest = dir.path().join("scaption.toml");
    std::fs::write(&manifest, short_manifest()).unwrap();
    let log = dir.path().join("log");
    let run = Command::new(env!("CARGO_BIN_EXE_tact"))
        .args([
            "run",
            manifest.to_str().unwrap(),
            "--log",
            log.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert!(run.status.success(), "tact run failed:\n{stderr}");
    // The training at the end of trial 1 says how many samples it used.
    assert!(stderr.contains("experience model trained on"), "{stderr}");
    let out = Command::new(env!("CARGO_BIN_EXE_tact"))
        .args(["assist", "report", log.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "report failed:\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let report: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let num = |v: &serde_json::Value| v.as_f64().unwrap_or_else(|| panic!("{v} in {report}"));
    // Unassisted, the 6 N·m person passes the angle where gravity alone takes their whole
    // capacity (the arm's momentum may carry it a little further) and stalls ≥ 15° short of
    // shoulder height (issue 17's target).
    let stall = stall_angle_deg(6.0);
    let peak = num(&report["unassisted"]["peak_deg"]);
    assert!(
        peak >= stall - 1.0,
        "peak {peak}° below the stall angle {stall}°"
    );
    assert!(peak <= 90.0 - 15.0, "peak {peak}°: not frail");
    let trials = report["trials"].as_array().unwrap();
    assert_eq!(trials.len(), 2, "{report}");
    // Trial 1 has no experience model (weight 0); trial 2 starts on the model trained on
    // trial 1 with the rule's initial weight, 0.9 (WeightRule::default().initial), and the
    // model predicts a raising torque (> 0) at the onset.
    assert_eq!(num(&trials[0]["onset_w"]), 0.0, "{report}");
    assert_eq!(num(&trials[1]["onset_w"]), 0.9, "{report}");
    assert!(num(&trials[1]["onset_tau_pred_nm"]) > 0.0, "{report}");
    // The person never exceeds the frailty limit: their torque is saturated at it; the
    // report's estimate of it (inverse dynamics over a 12 ms period) is within 3 % (the arm's
    // gravity torque, ≤ 10 N·m at this elevation range, changes by ≤ 1.5 % over half a
    // period at the raise's speed).
    for t in trials {
        let ratio = num(&t["max_torque_ratio"]);
        assert!(ratio <= 1.03, "torque ratio {ratio} in {t}");
    }
}
