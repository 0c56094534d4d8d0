//! Manifests end to end: errors point at file:line:column and the key; valid ones run.

use std::path::PathBuf;
use std::process::Command;

fn tact() -> Command {
    Command::new(env!("CARGO_BIN_EXE_tact"))
}

/// Runs tact from the repository root and asserts success, naming `what` if it fails.
fn ok_from_repo<S: AsRef<std::ffi::OsStr>>(args: &[S], what: &str) -> std::process::Output {
    let out = tact()
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{what}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

/// Runs tact from the repository root, asserts success and parses its JSON output.
fn json_from_repo(args: &[&str]) -> serde_json::Value {
    let out = ok_from_repo(args, &args.join(" "));
    serde_json::from_slice(&out.stdout).unwrap()
}

fn write(dir: &tempfile::TempDir, name: &str, text: &str) -> PathBuf {
    let p = dir.path().join(name);
    std::fs::write(&p, text).unwrap();
    p
}

const GOOD: &str = r#"
[controller]
dt = 0.012
duration = 1.0

[[robots]]
name = "pepper"
module = "pepper"

[[constraints]]
name = "limits"
type = "joint_limits"
robot = "pepper"

[[tasks]]
name = "pepper_posture"
type = "posture"
robot = "pepper"
stiffness = 5.0
"#;

#[test]
fn bad_manifests_report_file_line_and_key() {
    let dir = tempfile::tempdir().unwrap();
    // (manifest text, expected line, text the message must contain)
    let cases: Vec<(String, usize, &str)> = vec![
        (
            GOOD.replace("stiffness = 5.0", "stiffness = \"stiff\""),
            19,
            "key `tasks[0].stiffness`: expected a number, found string",
        ),
        (
            GOOD.replace("type = \"posture\"", "type = \"postur\""),
            17,
            "unknown task type `postur`; did you mean `posture`?",
        ),
        (
            GOOD.replace("module = \"pepper\"", "module = \"peper\""),
            8,
            "unknown robot module 'peper' (did you mean 'pepper'?)",
        ),
        (
            GOOD.replace("type = \"joint_limits\"", "type = \"joint_limit\""),
            12,
            "did you mean `joint_limits`?",
        ),
        (
            GOOD.replace("dt = 0.012", "dt = -1.0"),
            3,
            "key `controller.dt`: the control period must be in [1e-4, 1] s, found -1",
        ),
        (
            GOOD.replace("[controller]", "[controler]"),
            2,
            "unknown key; did you mean `controller`?; known: controller, robots",
        ),
        (
            GOOD.replace(
                "robot = \"pepper\"\nstiffness",
                "robot = \"pepperr\"\nstiffness",
            ),
            0,
            "no robot named 'pepperr'",
        ),
        (
            format!("{GOOD}\n[[robots]]\nname = \"pepper\"\nmodule = \"nao\"\n"),
            22,
            "duplicate robot name 'pepper'",
        ),
        (
            format!("{GOOD}\n[fsm]\ninit = \"Nowhere\"\n"),
            22,
            "Nowhere",
        ),
        (
            format!("{GOOD}\n[states.A]\nbase = \"Pase\"\n[fsm]\ninit = \"A\"\n"),
            22,
            "did you mean `Pause`?",
        ),
        (
            GOOD.replace("duration = 1.0", "duration = 1.0\nduraton = 2"),
            5,
            "did you mean `duration`?",
        ),
        ("[controller\ndt = 1".to_string(), 1, "invalid TOML"),
        // A datastore key that names a column the log has anyway (the posture task's error
        // norm): refused by `manifest check`, not only when `run` creates the log.
        (
            format!("{GOOD}\n[log]\ndatastore = [\"task.pepper_posture.error_norm\"]\n"),
            22,
            "key `log.datastore[0]`: \"task.pepper_posture.error_norm\" is already a column of the run log",
        ),
        // A key of a nested simulation table is located at its own line (25), not at the
        // `[simulation]` header (21); `manifest check` builds the simulator to see it (the
        // touch is complete, so that the table reads and the frame is what is wrong).
        (
            format!("{GOOD}\n[simulation]\nphysics_dt = 0.001\n[[simulation.touches]]\nrobot = \"pepper\"\nframe = \"r_wristt\"\nforce = [0, 0, 1]\n"),
            25,
            "simulation.touches[0].frame",
        ),
    ];
    for (i, (text, line, expected)) in cases.iter().enumerate() {
        let path = write(&dir, &format!("bad{i}.toml"), text);
        let out = tact()
            .args(["manifest", "check"])
            .arg(&path)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "case {i} should fail");
        assert!(
            err.contains(expected),
            "case {i}: '{err}' lacks '{expected}'"
        );
        if *line > 0 {
            let at = format!("{}:{line}:", path.display());
            assert!(
                err.contains(&at),
                "case {i}: '{err}' does not point at {at}"
            );
        }
    }
}

#[test]
fn a_duplicate_log_key_is_found_among_many() {
    // 20 000 keys, the last repeating the first: reported at the repeat. (The check was
    // quadratic: 80 000 keys took 43 s; benches/manifest.rs in the framework times it.)
    let dir = tempfile::tempdir().unwrap();
    let mut keys: Vec<String> = (0..20_000).map(|i| format!("\"k.{i}\"")).collect();
    keys.push("\"k.0\"".into());
    let text = format!("{GOOD}\n[log]\ndatastore = [\n{}\n]\n", keys.join(",\n"));
    let path = write(&dir, "log.toml", &text);
    let out = tact()
        .args(["manifest", "check"])
        .arg(&path)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    // GOOD's 19 lines, a blank line, `[log]` and `datastore = [`: the keys start on
    // line 23, so the 20 001st is on line 20 023.
    let at = format!(
        "{}:20023:1: key `log.datastore[20000]`: \"k.0\" is listed twice",
        path.display()
    );
    assert!(err.contains(&at), "{err}");
}

#[test]
fn run_refuses_a_late_state_error_before_its_first_step() {
    // phri_init with its last state's `timeout` misspelled in [fsm.configs.MoveAway]: it
    // used to fail when MoveAway started, at t = 68.6 s, after both contacts with the
    // person. Now `tact run` stops before the first step and writes no log.
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(root.join("examples/phri_init.toml"))
        .unwrap()
        .replace(
            "threshold = 0.05\ntimeout = 30.0",
            "threshold = 0.05\ntimout = 30.0",
        )
        .replace(
            "\"contact_observer/",
            &format!("\"{}/examples/contact_observer/", root.display()),
        );
    let path = write(&dir, "phri.toml", &text);
    let log = dir.path().join("log");
    let out = tact()
        .args(["run", "--quiet", "--log"])
        .arg(&log)
        .arg(&path)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "{err}");
    assert!(
        err.contains("key `fsm.configs.MoveAway.timout`: state `MoveAway`: unknown key; did you mean `timeout`?"),
        "{err}"
    );
    assert!(!log.exists(), "a log was started");
}

#[test]
fn a_valid_manifest_checks_and_runs() {
    let dir = tempfile::tempdir().unwrap();
    let path = write(&dir, "good.toml", GOOD);
    let out = tact()
        .args(["manifest", "check"])
        .arg(&path)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let log = dir.path().join("log");
    let out = tact()
        .args(["run", "--quiet", "--json", "--kinematic", "--log"])
        .arg(&log)
        .arg(&path)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let summary: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    // 1 s at 12 ms: ceil(1/0.012) = 84 steps.
    assert_eq!(summary["steps"], 84);
    assert!(log.join("log.csv").exists() && log.join("header.json").exists());
}

#[test]
fn pepper_fsm_example_runs_to_completion() {
    let s = json_from_repo(&[
        "run",
        "--quiet",
        "--json",
        "--kinematic",
        "examples/pepper_fsm.toml",
    ]);
    assert_eq!(s["ending"], "FSM finished with output 'OK'", "{s}");
    let names: Vec<&str> = s["states"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v["name"].as_str().unwrap())
        .collect();
    assert_eq!(
        names,
        [
            "StandStraight",
            "Greet",
            "LookLeft",
            "LookRight",
            "RightHandUp",
            "LeftHandUp",
            "BackToStance"
        ]
    );
}

#[test]
fn two_simulated_runs_with_one_seed_write_identical_logs() {
    let dir = tempfile::tempdir().unwrap();
    let run = |name: &str| {
        let log = dir.path().join(name);
        let log_arg = log.to_str().unwrap();
        let args = [
            "run",
            "--quiet",
            "--json",
            "--duration",
            "3",
            "--seed",
            "11",
            "--log",
            log_arg,
        ];
        json_from_repo(&[&args[..], &["examples/pepper_fsm.toml"]].concat());
        std::fs::read(log.join("log.csv")).unwrap()
    };
    let (a, b) = (run("a"), run("b"));
    // 3 s at 12 ms: 250 rows plus the header row.
    assert_eq!(a.iter().filter(|&&c| c == b'\n').count(), 251);
    assert!(a == b, "the logs of two runs with seed 11 differ");
}

#[test]
fn bench_step_times_a_manifest() {
    let v = json_from_repo(&[
        "bench",
        "step",
        "examples/pepper_fsm.toml",
        "--steps",
        "20",
        "--warmup",
        "0",
    ]);
    assert_eq!(v["steps"], 20);
    for key in ["build_us", "solve_us", "total_us", "cycle_us"] {
        assert!(v[key]["median"].as_f64().unwrap() > 0.0, "{key}: {v}");
    }
}

#[test]
fn say_and_show_reach_the_devices_and_the_log() {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("log");
    let log_arg = log.to_str().unwrap();
    let args = [
        "run",
        "--quiet",
        "--json",
        "--duration",
        "2",
        "--log",
        log_arg,
    ];
    json_from_repo(&[&args[..], &["examples/pepper_fsm.toml"]].concat());
    let csv = std::fs::read_to_string(log.join("log.csv")).unwrap();
    // The Greet state says a sentence and shows an image once each, in the same cycle.
    assert_eq!(csv.matches("Hello, I am Pepper").count(), 1, "speech event");
    assert_eq!(csv.matches("hello.png").count(), 1, "display event");
}

#[test]
fn every_example_manifest_checks_from_any_directory() {
    // Paths in a manifest (model sets, URDFs, plugins) are relative to the manifest, so an
    // absolute manifest path works from any current directory (here an empty one). Before,
    // the observers' `models` were looked up from the current directory and every manifest
    // with a ContactObserver failed outside the repository root. third_party_state.toml is
    // left out: its plugin is built by tests/cli_plugins.rs.
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("examples");
    let mut manifests = Vec::new();
    for dir in [
        root.clone(),
        root.join("contact_observer"),
        root.join("bench"),
    ] {
        manifests.extend(
            std::fs::read_dir(&dir)
                .unwrap()
                .map(|e| e.unwrap().path())
                .filter(|p| p.extension().is_some_and(|e| e == "toml"))
                .filter(|p| !p.ends_with("third_party_state.toml")),
        );
    }
    manifests.sort();
    // 4 in examples/ besides third_party_state, 9 data-collection, Table 1.1 and
    // compliance manifests in examples/contact_observer/, 2 in examples/bench/.
    assert!(manifests.len() >= 15, "{manifests:?}");
    let elsewhere = tempfile::tempdir().unwrap();
    for m in &manifests {
        let out = tact()
            .args(["manifest", "check"])
            .arg(m)
            .current_dir(elsewhere.path())
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{}: {}",
            m.display(),
            String::from_utf8_lossy(&out.stderr)
        );
    }
}
