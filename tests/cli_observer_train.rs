//! End-to-end tests of `tact observer train-contact` on short simulated runs.
//!
//! The training run (`tests/fixtures/contact_train/collect_short.toml`) moves Pepper's
//! left arm at random with stiffness 3; a second run with another motion seed is the
//! held-out set, and carries a `ContactObserver` using the trained models so that the
//! online values (`contact.pepper.<joint>.error` / `.expected`, logged every step) can be
//! compared with what the tool computes offline from the same log.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use tact_contact_observer::model_set::load_model_set;
use tact_framework::log::{LogReader, LogSchema, Logger};

const FIXTURE: &str = "tests/fixtures/contact_train/collect_short.toml";
const ARM: [&str; 4] = ["LShoulderPitch", "LShoulderRoll", "LElbowYaw", "LElbowRoll"];

fn tact(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_tact"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("run tact")
}

fn ok(out: &Output) -> String {
    let stdout = String::from_utf8_lossy(&out.stdout).to_string();
    assert!(
        out.status.success(),
        "tact failed\nstdout:\n{stdout}\nstderr:\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    stdout
}

fn p(path: &Path) -> &str {
    path.to_str().expect("utf-8 path")
}

fn fixture() -> String {
    std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join(FIXTURE)).expect("fixture")
}

/// The held-out manifest: another motion seed, the right elbow roll driven too (it is
/// served by the mirrored left model), and the observer on three joints (one per motor
/// type, and the mirrored one) with window 1, so that its logged values are the raw ε and
/// ε_exp.
fn held_out_manifest(dir: &Path, models: &Path) -> PathBuf {
    let text = fixture()
        .replace("seed = 1", "seed = 2")
        .replace("\"LElbowRoll\"]\n", "\"LElbowRoll\", \"RElbowRoll\"]\n")
        .replace(
            "LElbowRoll = [\"LElbowYaw\"] }",
            "LElbowRoll = [\"LElbowYaw\"], RElbowRoll = [\"RElbowYaw\"] }",
        )
        .replace(
            "[fsm]",
            &format!(
                "[[observers]]\nname = \"contact\"\ntype = \"ContactObserver\"\nrobot = \"pepper\"\n\
                 joints = [\"LShoulderPitch\", \"LElbowRoll\", \"RElbowRoll\"]\nwindow = 1\n\
                 models = \"{}\"\n\n[log]\ndatastore_prefixes = [\"contact.pepper.\"]\n\n[fsm]",
                p(models)
            ),
        );
    assert!(text.contains("seed = 2") && text.contains("ContactObserver"));
    assert!(text.contains("RElbowRoll = [\"RElbowYaw\"]"));
    let path = dir.join("held_out.toml");
    std::fs::write(&path, text).unwrap();
    path
}

/// Runs the training fixture with its log in `dir/name`; returns the log's directory.
fn fixture_log(dir: &Path, name: &str) -> PathBuf {
    let log = dir.join(name);
    ok(&tact(&["run", FIXTURE, "--log", p(&log), "--quiet"]));
    log
}

/// One `--dump-rows` CSV: header and rows (log, joint, row, target, features…).
struct Dump {
    names: Vec<String>,
    rows: Vec<(String, usize, f64, Vec<f64>)>,
}

fn read_dump(path: &Path) -> Dump {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{path:?}: {e}"));
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(header[..4], ["log", "joint", "row", "target"]);
    let names = header[4..].iter().map(|s| s.to_string()).collect();
    let rows = lines
        .map(|l| {
            let c: Vec<&str> = l.split(',').collect();
            let num = |s: &str| s.parse::<f64>().unwrap();
            (
                c[1].to_string(),
                c[2].parse().unwrap(),
                num(c[3]),
                c[4..].iter().map(|s| num(s)).collect(),
            )
        })
        .collect();
    Dump { names, rows }
}

#[test]
fn trained_models_load_match_the_online_observer_and_beat_predicting_zero() {
    let tmp = tempfile::tempdir().unwrap();
    let train_log = fixture_log(tmp.path(), "train");

    // Train the boosted models (thesis Ch. 2 settings) on the left arm.
    let set = tmp.path().join("models/boosted.json");
    let out = ok(&tact(&[
        "observer",
        "train-contact",
        "--data",
        p(&train_log),
        "--out",
        p(&set),
        "--model",
        "boosted",
        "--joints",
        &ARM.join(","),
        // With the memory, lagged-load, measured-gravity and friction-state features among
        // the candidates, so that the online/offline comparison below covers them too.
        "--features",
        "friction",
        "--quiet",
    ]));
    // Four folds per motor type, each with RMSE and max error.
    assert_eq!(out.matches("fold 4: RMSE").count(), 2, "{out}");
    assert!(out.contains("training time"), "{out}");

    // The set loads as the observer loads it: two motor types, left models on right joints.
    let loaded = load_model_set(&set).expect("model set loads");
    let mut joints: Vec<&str> = loaded.iter().map(|(j, _)| j.as_str()).collect();
    joints.sort();
    let mut expected = vec![
        "HeadPitch",
        "HeadYaw",
        "LElbowRoll",
        "LElbowYaw",
        "LShoulderPitch",
        "LShoulderRoll",
        "RElbowRoll",
        "RElbowYaw",
        "RShoulderPitch",
        "RShoulderRoll",
    ];
    expected.sort();
    assert_eq!(joints, expected);
    for (j, m) in &loaded {
        assert_eq!(m.spec.len(), 6, "{j}: the 6 most important features");
        // Right joints whose left twin was trained on are served through the mirror.
        assert_eq!(m.mirror.is_some(), j.starts_with('R'), "{j}");
    }
    // The selection keeps features with memory here, and the measured gravity (printed;
    // measured: `self.tau_d_ema` and `self.qdot_d_ema` in both types, `self.qdot_d_dir`
    // for yaw_pitch, `self.tau_g_meas` first for roll), so the online check below
    // exercises their recursions and the gravity at the measured configuration.
    let (mut gravity_used, mut friction_used) = (false, false);
    for joint in ["LShoulderPitch", "LShoulderRoll"] {
        let (_, m) = loaded.iter().find(|(j, _)| j == joint).unwrap();
        let names = m.spec.names();
        println!("{joint}: {names:?}");
        assert!(
            names
                .iter()
                .any(|n| n.ends_with("_ema") || n.ends_with("_dir")),
            "{joint}: {names:?}"
        );
        gravity_used |= names.iter().any(|n| n.ends_with("tau_g_meas"));
        friction_used |= names.iter().any(|n| n.ends_with("friction_play"));
    }
    assert!(gravity_used, "no model selected a measured-gravity feature");
    assert!(friction_used, "no model selected the friction state");
    let report: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(tmp.path().join("models/boosted.report.json")).unwrap(),
    )
    .unwrap();
    assert_eq!(report["motor_types"].as_array().unwrap().len(), 2);
    // The thesis' false-positive rate (§2.3.3): held-out rows over δ = 2.5°. Per type it
    // is the folds' counts over the type's rows, a fold has such rows exactly when its
    // worst error exceeds δ, and the run's rate is the rows-weighted mean of the types'.
    let delta = report["delta_deg"].as_f64().unwrap();
    assert_eq!(delta, 2.5);
    let (mut over_all, mut rows_all) = (0.0, 0.0);
    for t in report["motor_types"].as_array().unwrap() {
        let rows = t["rows"].as_f64().unwrap();
        let mut over = 0.0;
        for f in t["folds"].as_array().unwrap() {
            let n = f["over_delta"].as_f64().unwrap();
            over += n;
            let worst = f["max_error_rad"].as_f64().unwrap();
            assert_eq!(n > 0.0, worst > delta.to_radians(), "{f}");
        }
        assert!((t["cv_over_delta_rate"].as_f64().unwrap() - over / rows).abs() < 1e-15);
        over_all += over;
        rows_all += rows;
    }
    assert!((report["cv_over_delta_rate"].as_f64().unwrap() - over_all / rows_all).abs() < 1e-15);
    assert!(report["test_over_delta_rate"].is_null(), "no --test given");

    // Held-out motion, observed online with the trained models.
    let manifest = held_out_manifest(tmp.path(), &set);
    let test_log = tmp.path().join("test");
    ok(&tact(&[
        "run",
        p(&manifest),
        "--log",
        p(&test_log),
        "--quiet",
    ]));
    let log = LogReader::open(&test_log).unwrap();

    // The tool's rows of the held-out log: every candidate feature, both friction states
    // included (22, dumped).
    let mut every: Vec<String> = Vec::new();
    for j in ["self", "parent", "child"] {
        for q in [
            "qdot_d",
            "qddot_d",
            "tau_d",
            "qddot_d_ema",
            "tau_d_ema",
            "tau_g_meas",
        ] {
            every.push(format!("{j}.{q}"));
        }
    }
    for q in [
        "qdot_d_ema",
        "qdot_d_dir",
        "friction_play",
        "friction_play_d",
    ] {
        every.push(format!("self.{q}"));
    }
    let every = every.join(",");
    let dump_dir = tmp.path().join("rows");
    ok(&tact(&[
        "observer",
        "train-contact",
        "--data",
        p(&test_log),
        "--out",
        p(&tmp.path().join("unused/tree.json")),
        "--model",
        "tree",
        "--features",
        &every,
        "--joints",
        "LShoulderPitch,LElbowRoll,RElbowRoll",
        "--dump-rows",
        p(&dump_dir),
        "--quiet",
    ]));
    // The tree, blocked cross-validation and the test figures on the held-out log; its
    // candidates hold the friction state over the desired load, so that the online check
    // below covers that recursion as well.
    let tree = tmp.path().join("tree/tree.json");
    let out = ok(&tact(&[
        "observer",
        "train-contact",
        "--data",
        p(&train_log),
        "--test",
        p(&test_log),
        "--out",
        p(&tree),
        "--model",
        "tree",
        "--cv",
        "blocked",
        "--joints",
        &ARM.join(","),
        "--features",
        "friction-desired",
        "--quiet",
    ]));
    assert!(out.contains("test NRMSE fit over all motor types"), "{out}");
    let report: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(tmp.path().join("tree/tree.report.json")).unwrap(),
    )
    .unwrap();
    let fit = report["test_nrmse_fit_percent"].as_f64().unwrap();
    let over = report["test_over_delta_rate"].as_f64().unwrap();
    assert!((0.0..=1.0).contains(&over), "test rows over δ: {over}");
    // 0 % is the fit of predicting the test set's own mean, which no model trained on
    // other data can know; measured 62.3 % here, so 30 % fails for a model that learned
    // little while leaving room for numerical changes in the simulator.
    assert!(fit > 30.0, "held-out NRMSE fit {fit} %");
    let tree_loaded = load_model_set(&tree).expect("tree set loads");
    assert!(
        tree_loaded
            .iter()
            .any(|(_, m)| m.spec.names().iter().any(|n| n == "self.friction_play_d")),
        "no tree selected the desired-load friction state"
    );
    // The same held-out motion observed online with the tree.
    let tree_manifest = tmp.path().join("tree_held_out.toml");
    std::fs::write(
        &tree_manifest,
        std::fs::read_to_string(&manifest)
            .unwrap()
            .replace(p(&set), p(&tree)),
    )
    .unwrap();
    let tree_log = tmp.path().join("tree_test");
    ok(&tact(&[
        "run",
        p(&tree_manifest),
        "--log",
        p(&tree_log),
        "--quiet",
    ]));
    let tree_log = LogReader::open(&tree_log).unwrap();

    // RElbowRoll's rows are dumped in the mirror frame of its left twin (target and
    // features signed, see train.rs): the observer's values are their negation.
    let runs = [
        ("boosted", &loaded, &log),
        ("tree", &tree_loaded, &tree_log),
    ];
    for ((kind, loaded, log), (joint, motor_type, sign)) in runs.into_iter().flat_map(|r| {
        [
            ("LShoulderPitch", "yaw_pitch", 1.0),
            ("LElbowRoll", "roll", 1.0),
            ("RElbowRoll", "roll", -1.0),
        ]
        .map(|j| (r, j))
    }) {
        let dump = read_dump(&dump_dir.join(format!("{motor_type}.csv")));
        let (_, model) = loaded.iter().find(|(j, _)| j == joint).unwrap();
        let columns: Vec<usize> = model
            .spec
            .names()
            .iter()
            .map(|n| {
                dump.names
                    .iter()
                    .position(|d| d == n)
                    .expect("feature dumped")
            })
            .collect();
        let error = log
            .numbers(&format!("contact.pepper.{joint}.error"))
            .unwrap();
        let expected = log
            .numbers(&format!("contact.pepper.{joint}.expected"))
            .unwrap();
        let (mut sse_model, mut sse_zero, mut n) = (0.0, 0.0, 0usize);
        for (j, k, target, x) in dump.rows.iter().filter(|r| r.0 == joint) {
            assert_eq!(j, joint);
            // The training target of log row k is what the observer measured in cycle k,
            // and the model's prediction on the training features is what it expected:
            // both to rounding (the log stores shortest round-trip decimals, so exactly).
            assert!(
                (sign * target - error[*k]).abs() < 1e-12,
                "{kind} {joint} row {k}: offline target {target} vs online ε {}",
                error[*k]
            );
            let xs: Vec<f64> = columns.iter().map(|&c| x[c]).collect();
            let pred = model.model.predict(&xs);
            assert!(
                (sign * pred - expected[*k]).abs() < 1e-12,
                "{kind} {joint} row {k}: offline prediction {pred} vs online ε_exp {}",
                expected[*k]
            );
            sse_model += (target - pred).powi(2);
            sse_zero += target.powi(2);
            n += 1;
        }
        assert_eq!(n, log.len() - 1, "one row per log row after the first");
        if sign < 0.0 || kind == "tree" {
            // The quality bound below is for the boosted models on the training side.
            continue;
        }
        let (rmse_model, rmse_zero) = ((sse_model / n as f64).sqrt(), (sse_zero / n as f64).sqrt());
        // Margin: measured 19 % (LShoulderPitch) and 37 % (LElbowRoll) of the zero
        // predictor's RMSE on this held-out run; 60 % leaves room for numerical changes
        // in the simulator while a model that learned nothing (≈ 100 %) or half of the
        // error fails.
        assert!(
            rmse_model < 0.6 * rmse_zero,
            "{joint}: held-out RMSE {:.3}° vs {:.3}° predicting zero",
            rmse_model.to_degrees(),
            rmse_zero.to_degrees()
        );
    }
}

#[test]
fn a_missing_log_is_a_clear_error() {
    let tmp = tempfile::tempdir().unwrap();
    let missing = tmp.path().join("no_such_log");
    let out = tact(&[
        "observer",
        "train-contact",
        "--data",
        p(&missing),
        "--out",
        p(&tmp.path().join("m.json")),
    ]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("no_such_log") && err.contains("does not exist"),
        "{err}"
    );
    assert!(!tmp.path().join("m.json").exists());
}

#[test]
fn a_non_positive_delta_is_refused_naming_the_option() {
    let tmp = tempfile::tempdir().unwrap();
    for bad in ["0", "-1", "NaN"] {
        let out = tact(&[
            "observer",
            "train-contact",
            "--data",
            p(&tmp.path().join("log")),
            "--out",
            p(&tmp.path().join("m.json")),
            &format!("--delta={bad}"),
        ]);
        assert!(!out.status.success(), "--delta {bad} accepted");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains("--delta"), "--delta {bad}: {err}");
        assert!(!tmp.path().join("m.json").exists());
    }
}

#[test]
fn a_log_without_the_needed_columns_names_the_column() {
    // A log of a Pepper run that lacks the accelerations (as logs written before the
    // runner logged `qddot_d`).
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("old_log");
    let joints = ["LShoulderPitch", "LShoulderRoll"];
    let mut schema = LogSchema::new();
    let q_d = schema.numbers("pepper.q_d", &joints, "rad").unwrap();
    let q = schema.numbers("pepper.q", &joints, "rad").unwrap();
    let qdot_d = schema.numbers("pepper.qdot_d", &joints, "rad/s").unwrap();
    let tau_d = schema.numbers("pepper.tau_d", &joints, "N·m").unwrap();
    let meta = serde_json::json!({
        "robots": [{"name": "pepper", "model": "pepper", "root": "planar", "joint_order": joints}]
    });
    let mut log = Logger::create(&dir, schema, meta).unwrap();
    for k in 0..20 {
        let x = [0.01 * k as f64, 0.2];
        log.set_range(q_d, &x).unwrap();
        log.set_range(q, &x).unwrap();
        log.set_range(qdot_d, &[0.0, 0.0]).unwrap();
        log.set_range(tau_d, &[0.0, 0.0]).unwrap();
        log.record(k as f64 * 0.012).unwrap();
    }
    log.finish().unwrap();
    let out = tact(&[
        "observer",
        "train-contact",
        "--data",
        p(&dir),
        "--out",
        p(&tmp.path().join("m.json")),
        "--joints",
        "LShoulderPitch",
    ]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("old_log") && err.contains("pepper.qddot_d.LShoulderPitch"),
        "{err}"
    );

    // An unknown training joint is named too.
    let out = tact(&[
        "observer",
        "train-contact",
        "--data",
        p(&dir),
        "--out",
        p(&tmp.path().join("m.json")),
        "--joints",
        "LShoulderPich",
    ]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("no actuated joint 'LShoulderPich'"));
}

#[test]
fn measured_gravity_features_refuse_a_free_flying_robot_by_name() {
    // NAO's base floats: its tilt changes the gravity torques and is not in the logs, so
    // `tau_g_meas` cannot be rebuilt offline; the instantaneous features still train.
    let tmp = tempfile::tempdir().unwrap();
    let manifest = tmp.path().join("nao.toml");
    std::fs::write(
        &manifest,
        "[controller]\ndt = 0.012\nduration = 0.6\n\n[[robots]]\nname = \"nao\"\nmodule = \"nao\"\n\n\
         [[tasks]]\nname = \"nao_posture\"\ntype = \"posture\"\nrobot = \"nao\"\n",
    )
    .unwrap();
    let log = tmp.path().join("log");
    ok(&tact(&[
        "run",
        p(&manifest),
        "--log",
        p(&log),
        "--quiet",
        "--kinematic",
    ]));
    let train = |features: &str| {
        tact(&[
            "observer",
            "train-contact",
            "--data",
            p(&log),
            "--out",
            p(&tmp.path().join(format!("{features}/m.json"))),
            "--joints",
            "LShoulderRoll",
            "--features",
            features,
            "--quiet",
        ])
    };
    let out = train("gravity");
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("robot 'nao'")
            && err.contains("free-flying base")
            && err.contains("tau_g_meas"),
        "{err}"
    );
    assert!(!tmp.path().join("gravity/m.json").exists());
    ok(&train("auto"));
}

#[test]
fn type_features_override_the_candidates_of_one_motor_type() {
    let tmp = tempfile::tempdir().unwrap();
    let log = fixture_log(tmp.path(), "log");
    let set = tmp.path().join("models/tree.json");
    let train = |extra: &[&str]| {
        let mut args = vec![
            "observer",
            "train-contact",
            "--data",
            p(&log),
            "--out",
            p(&set),
            "--model",
            "tree",
            "--joints",
            "LShoulderPitch,LShoulderRoll,LElbowYaw,LElbowRoll",
            "--quiet",
        ];
        args.extend_from_slice(extra);
        tact(&args)
    };
    // The roll type reads exactly the two listed features (a list is kept as given); the
    // yaw_pitch type still selects its 6 from `--features auto`.
    ok(&train(&[
        "--type-features",
        "roll=self.qdot_d,self.tau_g_meas",
    ]));
    let loaded = load_model_set(&set).expect("model set loads");
    let names = |joint: &str| {
        let (_, m) = loaded.iter().find(|(j, _)| j == joint).unwrap();
        m.spec.names()
    };
    assert_eq!(names("LShoulderRoll"), ["self.qdot_d", "self.tau_g_meas"]);
    assert_eq!(names("LElbowRoll"), names("LShoulderRoll"));
    let pitch = names("LShoulderPitch");
    assert_eq!(pitch.len(), 6, "{pitch:?}");
    let auto = ["qdot_d", "qddot_d", "tau_d"];
    assert!(pitch
        .iter()
        .all(|n| auto.iter().any(|q| n.ends_with(&format!(".{q}")))));

    // A type that no training joint has, a missing `=`, or a type given twice: refused,
    // naming the option, and no file written.
    std::fs::remove_dir_all(tmp.path().join("models")).unwrap();
    for (bad, says) in [
        (
            vec!["--type-features", "rol=gravity"],
            "no motor type 'rol'",
        ),
        (vec!["--type-features", "roll"], "expected TYPE=FEATURES"),
        (
            vec![
                "--type-features",
                "roll=gravity",
                "--type-features",
                "roll=auto",
            ],
            "given twice",
        ),
        (
            vec!["--type-features", "roll=self.speed"],
            "unknown quantity `speed`",
        ),
    ] {
        let out = train(&bad);
        assert!(!out.status.success(), "{bad:?} accepted");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(
            err.contains("--type-features") && err.contains(says),
            "{bad:?}: {err}"
        );
        assert!(!set.exists(), "{bad:?}: a model set was written");
    }
}
