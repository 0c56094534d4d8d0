//! A model set written to disk is what the registered observer loads for each joint.

use tact_contact_observer::model::{BoostParams, BoostedTrees, Dataset, ErrorModel};
use tact_contact_observer::model_set::load_model_set;

#[test]
fn a_saved_model_set_serves_its_joints() {
    let dir = tempfile::tempdir().unwrap();
    // y = 0.01 x0 − 0.02 x1 on a grid: a smooth target the boosted trees fit closely.
    let mut rows = Vec::new();
    let mut targets = Vec::new();
    for i in 0..40 {
        for j in 0..40 {
            let (a, b) = (i as f64 / 10.0 - 2.0, j as f64 / 10.0 - 2.0);
            rows.push(vec![a, b, 0.0]);
            targets.push(0.01 * a - 0.02 * b);
        }
    }
    let data = Dataset::with_default_names(rows, targets).unwrap();
    let model = BoostedTrees::fit(&data, &BoostParams::default()).unwrap();
    model.save(dir.path().join("roll.json")).unwrap();
    let set = r#"{"format": "tact-contact-models", "version": 1,
        "models": [{"file": "roll.json",
                    "features": ["self.qdot_d", "self.qddot_d", "self.tau_d"],
                    "joints": ["LShoulderRoll", "RShoulderRoll"]}]}"#;
    std::fs::write(dir.path().join("set.json"), set).unwrap();
    let loaded = load_model_set(&dir.path().join("set.json")).unwrap();
    let joints: Vec<&str> = loaded.iter().map(|(j, _)| j.as_str()).collect();
    assert_eq!(joints, ["LShoulderRoll", "RShoulderRoll"]);
    // Both joints share the one saved model: same predictions as the trained one.
    let x = [0.5, -1.0, 0.0];
    for (_, m) in &loaded {
        assert_eq!(m.model.predict(&x), model.predict(&x));
        assert_eq!(m.spec.len(), 3);
    }
    // A wrong format string is refused with what was expected.
    std::fs::write(
        dir.path().join("bad.json"),
        set.replace("tact-contact-models", "x"),
    )
    .unwrap();
    let e = load_model_set(&dir.path().join("bad.json")).unwrap_err();
    assert!(e.contains("expected 'tact-contact-models'"), "{e}");
}

// ─────────────────────────────── mirroring ───────────────────────────────

/// A fixed torso with a left and a right 2-joint arm as on Pepper: the pitch axes are the
/// same on both sides, the roll axes too but the right roll's limits are the left ones
/// negated (it turns the other way), and a middle `HipRoll` the arms hang from.
fn two_arm_urdf() -> String {
    let link = |n: &str| {
        format!(
            "<link name=\"{n}\"><inertial><origin xyz=\"0.02 0.01 -0.05\"/><mass value=\"0.5\"/>\
             <inertia ixx=\"0.001\" ixy=\"0\" ixz=\"0\" iyy=\"0.001\" iyz=\"0\" izz=\"0.001\"/>\
             </inertial></link>\n"
        )
    };
    let joint = |n: &str, parent: &str, child: &str, axis: &str, lo: f64, hi: f64| {
        format!(
            "<joint name=\"{n}\" type=\"revolute\"><parent link=\"{parent}\"/>\
             <child link=\"{child}\"/><origin xyz=\"0 0 -0.1\"/><axis xyz=\"{axis}\"/>\
             <limit lower=\"{lo}\" upper=\"{hi}\" effort=\"10\" velocity=\"5\"/></joint>\n"
        )
    };
    let mut s = String::from("<robot name=\"arms\">\n");
    for l in [
        "base",
        "torso",
        "LShoulder",
        "LBicep",
        "RShoulder",
        "RBicep",
    ] {
        s += &link(l);
    }
    s += &joint("HipRoll", "base", "torso", "1 0 0", -0.5, 0.5);
    s += &joint("LShoulderPitch", "torso", "LShoulder", "0 1 0", -2.0, 2.0);
    s += &joint("LShoulderRoll", "LShoulder", "LBicep", "0 0 1", 0.01, 1.5);
    s += &joint("RShoulderPitch", "torso", "RShoulder", "0 1 0", -2.0, 2.0);
    s += &joint("RShoulderRoll", "RShoulder", "RBicep", "0 0 1", -1.5, -0.01);
    s += "</robot>\n";
    s
}

/// A left model serving the right shoulder roll through the mirror: for a right-arm
/// motion that is the mirror image of the left arm's (pitch equal, roll and the middle
/// HipRoll negated: velocities, accelerations and torques), the right joint's expected
/// error is exactly the negated left one at every step, memory features included; served
/// without the mirror, it is not.
#[test]
fn a_mirrored_motion_gives_the_mirrored_prediction_exactly() {
    use rand::{Rng, SeedableRng};
    use std::sync::Arc;
    use tact_contact_observer::features::FeatureSpec;
    use tact_contact_observer::observer::ContactObserver;
    use tact_framework::controller::Controller;
    use tact_framework::observers::Observer;
    use tact_framework::robot::Robot;
    use tact_framework::{Model, RootJoint};

    let dir = tempfile::tempdir().unwrap();
    // A model on all 11 candidates (instantaneous and memory) with a target odd in none
    // of them, so that a sign error anywhere changes the prediction.
    let spec = FeatureSpec::neighbourhood_with_memory();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
    let (mut rows, mut targets) = (Vec::new(), Vec::new());
    for _ in 0..3000 {
        let x: Vec<f64> = (0..spec.len())
            .map(|_| rng.random_range(-1.0..1.0))
            .collect();
        let y: f64 = x
            .iter()
            .enumerate()
            .map(|(i, v)| 0.01 * (i as f64 + 1.0) * v + 0.003 * v * v)
            .sum();
        rows.push(x);
        targets.push(y);
    }
    let data = Dataset::with_default_names(rows, targets).unwrap();
    BoostedTrees::fit(&data, &BoostParams::default())
        .unwrap()
        .save(dir.path().join("roll.json"))
        .unwrap();
    let names: Vec<String> = spec.names().iter().map(|n| format!("\"{n}\"")).collect();
    let set = |mirrored: &str| {
        format!(
            r#"{{"format": "tact-contact-models", "version": 1,
                "mirror_signs": {{"RShoulderRoll": -1, "HipRoll": -1}},
                "models": [{{"file": "roll.json", "features": [{}],
                            "joints": ["LShoulderRoll", "RShoulderRoll"],
                            "mirrored": [{mirrored}]}}]}}"#,
            names.join(", ")
        )
    };
    let run = |mirrored: &str| -> Vec<(f64, f64)> {
        let path = dir.path().join("set.json");
        std::fs::write(&path, set(mirrored)).unwrap();
        let loaded = load_model_set(&path).unwrap();
        let model = Model::from_urdf_str(&two_arm_urdf(), RootJoint::Fixed, "arms.urdf").unwrap();
        let mut ctl = Controller::new(0.012);
        ctl.add_robot(Robot::from_model("pepper", Arc::new(model)));
        let mut obs = ContactObserver::new("contact", "pepper")
            .with_joints(&["LShoulderRoll", "RShoulderRoll"])
            .with_window(1)
            .with_models(loaded);
        obs.reset(&mut ctl).unwrap();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let mut out = Vec::new();
        for step in 0..200 {
            let r = &mut ctl.robots[0];
            let vi = |n: &str| r.model.joints[r.joint(n).unwrap()].v_index;
            let (hr, lp, lr, rp, rr) = (
                vi("HipRoll"),
                vi("LShoulderPitch"),
                vi("LShoulderRoll"),
                vi("RShoulderPitch"),
                vi("RShoulderRoll"),
            );
            // Moves and rests (every fourth block of 10 steps), so that the memory
            // features hold a direction.
            let moving = (step / 10) % 4 != 3;
            for (l, rt, sign) in [(lp, rp, 1.0), (lr, rr, -1.0), (hr, hr, -1.0)] {
                let (v, a, t): (f64, f64, f64) = (
                    if moving {
                        rng.random_range(-1.0..1.0)
                    } else {
                        0.0
                    },
                    rng.random_range(-5.0..5.0),
                    rng.random_range(-2.0..2.0),
                );
                r.v[l] = v;
                r.a[l] = a;
                r.tau[l] = t;
                if rt != l {
                    r.v[rt] = sign * v;
                    r.a[rt] = sign * a;
                    r.tau[rt] = sign * t;
                } else {
                    // The middle joint is its own mirror: a mirrored motion has it at
                    // rest (HipRoll moving one way is the mirror of it moving the other).
                    r.v[l] = 0.0;
                    r.a[l] = 0.0;
                    r.tau[l] = 0.0;
                }
            }
            obs.run(&mut ctl).unwrap();
            let get = |j: &str| {
                *ctl.datastore
                    .get::<f64>(&format!("contact.pepper.{j}.expected"))
                    .unwrap()
            };
            out.push((get("LShoulderRoll"), get("RShoulderRoll")));
        }
        out
    };
    let mirrored = run("\"RShoulderRoll\"");
    assert!(
        mirrored.iter().any(|(l, _)| l.abs() > 1e-3),
        "a model that predicts"
    );
    for (k, (l, r)) in mirrored.iter().enumerate() {
        assert_eq!(*r, -*l, "step {k}: right {r} vs left {l}");
    }
    // Without the mirror, the right joint reads the opposite-signed inputs as they are.
    let plain = run("");
    assert!(plain.iter().filter(|(l, r)| *r != -*l).count() > 100);
}
