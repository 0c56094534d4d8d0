//! Plugins end to end: a third-party plugin built as a shared library from
//! examples/third_party_state/ and loaded by the already-built `tact` binary (no
//! recompilation of the core), whose state, observer and constraint use tact's datastore,
//! devices and QP (checked in the run's log); ABI refusal of a library with a stale stamp
//! (tests/fixtures/bad_abi_plugin/); refusal of files that are no complete library
//! (tests/fixtures/plugins/, and damaged copies of the example); the bundled names; and
//! a plugin state running — and panicking — inside an FSM in this process.
//!
//! Building the example compiles tact-framework once more, in release mode, in the
//! example's own target directory: the slow part of this file, done once per run.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::{Arc, Mutex, OnceLock};

use tact_framework::controller::Controller;
use tact_framework::fsm::{Fsm, FsmConfig, FsmStatus};
use tact_framework::log::LogReader;
use tact_framework::plugin;
use tact_framework::robot::{find_robot_module, Robot};

// Links the Pepper module, whose registration the in-process test needs.
use tact_pepper as _;
use tact_person as _;
use tact_sim as _;

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn library_file(target: &Path, crate_name: &str) -> PathBuf {
    target.join("release").join(format!(
        "{}{crate_name}{}",
        std::env::consts::DLL_PREFIX,
        std::env::consts::DLL_SUFFIX
    ))
}

/// Builds a stand-alone crate in release mode in its own `target/`.
fn cargo_build(dir: &Path) {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let out = Command::new(cargo)
        .args(["build", "--release", "--manifest-path"])
        .arg(dir.join("Cargo.toml"))
        .arg("--target-dir")
        .arg(dir.join("target"))
        // The outer `cargo test` holds the lock on its own target directory: a redirected
        // target would deadlock, so the plugin always builds in its own.
        .env_remove("CARGO_TARGET_DIR")
        .env_remove("CARGO_BUILD_TARGET_DIR")
        .output()
        .expect("cargo runs");
    assert!(
        out.status.success(),
        "building {} failed:\n{}",
        dir.display(),
        String::from_utf8_lossy(&out.stderr)
    );
}

/// The example plugin library, built once per test run.
fn example_plugin() -> &'static Path {
    static LIB: OnceLock<PathBuf> = OnceLock::new();
    LIB.get_or_init(|| {
        let dir = root().join("examples/third_party_state");
        // The plugin guide's rule: build with tact's lock file, so that the shared
        // dependencies (toml, nalgebra, …) are the versions tact was built with.
        std::fs::copy(root().join("Cargo.lock"), dir.join("Cargo.lock")).expect("copy Cargo.lock");
        cargo_build(&dir);
        let lib = library_file(&dir.join("target"), "tact_third_party_state");
        assert!(lib.exists(), "{} was not built", lib.display());
        lib
    })
}

fn bad_abi_plugin() -> &'static Path {
    static LIB: OnceLock<PathBuf> = OnceLock::new();
    LIB.get_or_init(|| {
        let dir = root().join("tests/fixtures/bad_abi_plugin");
        cargo_build(&dir);
        library_file(&dir.join("target"), "bad_abi_plugin")
    })
}

fn tact(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_tact"))
        .args(args)
        .current_dir(root())
        .output()
        .expect("the tact binary runs")
}

/// `plugins list` output as kind → [(name, origin)].
fn parse_list(stdout: &str) -> BTreeMap<String, Vec<(String, String)>> {
    let mut out: BTreeMap<String, Vec<(String, String)>> = BTreeMap::new();
    let mut kind = String::new();
    for line in stdout.lines() {
        if let Some(k) = line.strip_suffix(':').filter(|_| !line.starts_with(' ')) {
            kind = k.to_string();
            out.entry(kind.clone()).or_default();
        } else if let Some((name, origin)) = line.trim().split_once(char::is_whitespace) {
            out.get_mut(&kind)
                .expect("an entry follows a heading")
                .push((name.to_string(), origin.trim().to_string()));
        }
    }
    out
}

fn list_ok(args: &[&str]) -> (BTreeMap<String, Vec<(String, String)>>, String) {
    let out = tact(args);
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(out.status.success(), "tact {args:?} failed: {stderr}");
    (parse_list(&String::from_utf8_lossy(&out.stdout)), stderr)
}

fn has(list: &BTreeMap<String, Vec<(String, String)>>, kind: &str, name: &str, origin: &str) {
    let entries = &list[kind];
    assert!(
        entries.iter().any(|(n, o)| n == name && o == origin),
        "{kind}: no `{name}` from `{origin}` in {entries:?}"
    );
}

#[test]
fn every_bundled_name_is_registered() {
    let (list, _) = list_ok(&["plugins", "list"]);
    assert_eq!(
        list.keys().collect::<Vec<_>>(),
        [
            "agents",
            "constraints",
            "interfaces",
            "observers",
            "robots",
            "states",
            "tasks"
        ]
    );
    // The interface kind: the framework's own kinematic interface, the simulator crate's.
    has(&list, "interfaces", "kinematic", "tact-framework");
    has(&list, "interfaces", "sim", "tact-sim");
    // The simulation agent kind: the person of the pHRI scenes.
    has(&list, "agents", "seated_person", "tact-person");
    has(&list, "tasks", "assistive_torque", "tact-assistance");
    has(&list, "robots", "pepper", "tact-pepper");
    has(&list, "robots", "nao", "tact-nao");
    has(&list, "robots", "human", "tact-human");
    has(&list, "tasks", "posture", "tact-framework");
    has(&list, "constraints", "joint_limits", "tact-framework");
    for s in ["Pause", "Parallel", "Meta"] {
        has(&list, "states", s, "tact-framework (built-in)");
    }
    has(&list, "observers", "Encoder", "tact-framework");
}

#[test]
fn a_third_party_state_is_loaded_without_recompiling_tact() {
    let lib = example_plugin().canonicalize().unwrap();
    let lib_str = lib.to_str().unwrap();
    let (list, stderr) = list_ok(&["plugins", "list", "--plugin", lib_str]);
    has(&list, "states", "Waver", lib_str);
    has(&list, "states", "Crash", lib_str);
    has(&list, "tasks", "joint_target", lib_str);
    has(&list, "observers", "JointAngle", lib_str);
    has(&list, "constraints", "joint_speed_cap", lib_str);
    // Bundled names are still there.
    has(&list, "robots", "pepper", "tact-pepper");
    // The plugin logged through the host's logger while registering.
    assert!(
        stderr.contains(&format!(
            "[info] {lib_str}: registered states Waver, Crash, task joint_target, observer JointAngle, constraint joint_speed_cap"
        )),
        "{stderr}"
    );
}

#[test]
fn version_prints_the_package_version_and_the_abi_stamp() {
    let out = tact(&["--version"]);
    assert!(out.status.success());
    assert_eq!(
        String::from_utf8_lossy(&out.stdout).trim_end(),
        format!(
            "tact {}\nABI stamp: {}",
            env!("CARGO_PKG_VERSION"),
            plugin::ABI_STAMP
        )
    );
}

/// `tact plugins list ARGS`'s stdout, which must succeed.
fn stdout_of(args: &[&str]) -> String {
    let out = tact(args);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "tact {args:?} failed: {stderr}");
    String::from_utf8_lossy(&out.stdout).into_owned()
}

#[test]
fn schema_prints_the_keys_of_a_registered_type() {
    let text = stdout_of(&["plugins", "list", "--schema", "posture"]);
    assert!(
        text.starts_with("task type `posture` (from tact-framework)\n"),
        "{text}"
    );
    // The posture task's stiffness: mc_rtc's default 1, the shared stiffness range.
    let row = text
        .lines()
        .find(|l| l.trim_start().starts_with("stiffness"))
        .expect(&text);
    for cell in ["number", "1.0", "[0, 1e6] 1/s²", "Convergence stiffness"] {
        assert!(row.contains(cell), "{row}");
    }
    assert!(
        text.lines()
            .any(|l| l.contains("robot") && l.contains("required")),
        "{text}"
    );

    let json = stdout_of(&["plugins", "list", "--schema", "Pause", "--json"]);
    let schema: serde_json::Value = serde_json::from_str(&json).unwrap();
    let duration = schema["properties"]["duration"].to_string();
    assert!(duration.contains(r#""unit":"s""#), "{json}");

    let out = tact(&["plugins", "list", "--schema", "joint_limit"]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert!(
        stderr.contains("unknown plugin type `joint_limit`; did you mean `joint_limits`?; known: "),
        "{stderr}"
    );
    // A raw factory registered with its table's type (`look_at`, an alias of `gaze`)
    // lists the keys like a typed registration.
    let text = stdout_of(&["plugins", "list", "--schema", "look_at"]);
    assert!(text.contains("camera_frame"), "{text}");
    // A robot module reads no table: it says so instead of printing nothing.
    let out = tact(&["plugins", "list", "--schema", "pepper"]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("robot module `pepper` (from tact-pepper) reads no table of its own"),
        "{stderr}"
    );
}

#[test]
fn a_plugin_type_has_a_schema_too() {
    let lib = example_plugin().canonicalize().unwrap();
    let text = stdout_of(&[
        "plugins",
        "list",
        "--plugin",
        lib.to_str().unwrap(),
        "--schema",
        "Waver",
    ]);
    assert!(text.starts_with("state type `Waver` (from "), "{text}");
    // `period`: bounds::Period, (0, 1e6] s; its doc comment is the description.
    let row = text
        .lines()
        .find(|l| l.trim_start().starts_with("period"))
        .expect(&text);
    assert!(
        row.contains("(0, 1e6] s") && row.contains("Duration of one back-and-forth."),
        "{row}"
    );
}

#[test]
fn a_manifest_loads_its_plugins_by_path() {
    let lib = example_plugin().canonicalize().unwrap();
    let (list, _) = list_ok(&[
        "plugins",
        "list",
        "--manifest",
        "examples/third_party_state.toml",
    ]);
    has(&list, "states", "Waver", lib.to_str().unwrap());
}

#[test]
fn a_plugin_with_another_abi_is_refused_with_what_to_rebuild() {
    let lib = bad_abi_plugin().canonicalize().unwrap();
    let out = tact(&["plugins", "list", "--plugin", lib.to_str().unwrap()]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "a stale plugin must be refused");
    assert!(
        stderr.contains(&format!(
            "plugin `{}` was built with tact-framework 0.0.1 (source 0000000000000000) / rustc 1.0.0 (a59de37e9 2015-05-13) but this tact has tact-framework {}",
            lib.display(),
            env!("CARGO_PKG_VERSION")
        )),
        "{stderr}"
    );
    assert!(
        stderr.contains("rebuild the plugin with `cargo build --release` against tact-framework"),
        "{stderr}"
    );
    // How to find the plugin's source: the stamp's hash is not a git commit.
    assert!(
        stderr.contains("`tact --version` prints it")
            && stderr.contains("`git log --all --format=%H -- framework/src`"),
        "{stderr}"
    );
    // Had tact called the fixture's registration function, it would have aborted.
    assert_eq!(out.status.code(), Some(1), "{stderr}");
}

static LINES: Mutex<Vec<String>> = Mutex::new(Vec::new());

fn capture(level: plugin::LogLevel, origin: &str, message: &str) {
    LINES
        .lock()
        .unwrap()
        .push(format!("[{level}] {origin}: {message}"));
}

fn pepper_controller() -> Controller {
    let module = find_robot_module("pepper").expect("pepper is linked");
    let robot = Robot::from_module("pepper", Arc::from(module), None).expect("pepper builds");
    let mut ctl = Controller::new(0.012);
    ctl.add_robot(robot);
    ctl
}

fn make_fsm(init: &str, states: &str) -> Fsm<Controller> {
    let mut factory = plugin::state_factory().expect("no duplicates");
    factory
        .define_all(&toml::from_str(states).unwrap())
        .unwrap();
    let config = FsmConfig {
        init: Some(init.into()),
        ..FsmConfig::default()
    };
    Fsm::new(Arc::new(factory), config).unwrap()
}

#[test]
fn a_plugin_state_drives_the_robot_and_its_panics_name_the_plugin() {
    let lib = example_plugin().canonicalize().unwrap();
    plugin::set_log_sink(capture);
    let loaded = plugin::load_plugin(&lib).expect("same framework and compiler");
    assert_eq!(loaded.path, lib);
    assert!(plugin::state_types().contains(&"Waver"));

    // Waver: one wave of ±0.3 rad, 0.12 s per swing (10 steps), on the right shoulder.
    let mut ctl = pepper_controller();
    let joint = {
        let r = &ctl.robots[0];
        r.model.joints[r.joint("RShoulderPitch").unwrap()].q_index
    };
    let q0 = ctl.robots[0].q[joint];
    let mut fsm = make_fsm(
        "Wave",
        "[Wave]\nbase = \"Waver\"\njoint = \"RShoulderPitch\"\namplitude = 0.3\nwaves = 1\nperiod = 0.24\n",
    );
    let mut max_q = q0;
    let mut steps = 0;
    let out = loop {
        steps += 1;
        assert!(steps < 100, "Waver did not finish");
        match fsm.run(&mut ctl).expect("Waver runs") {
            FsmStatus::Done(out) => break out,
            _ => {
                assert!(ctl.has_task("Wave_posture"));
                ctl.step().expect("the QP solves");
                max_q = max_q.max(ctl.robots[0].q[joint]);
            }
        }
    };
    assert_eq!(out, "OK");
    // Start step + 2 swings of 10 steps each.
    assert_eq!(steps, 21);
    assert!(!ctl.has_task("Wave_posture"), "teardown removed the task");
    assert!(max_q > q0 + 0.01, "the shoulder moved up: {q0} → {max_q}");
    let lib_str = lib.display().to_string();
    let lines = LINES.lock().unwrap().clone();
    assert!(
        lines.contains(&format!(
            "[info] {lib_str}: Wave: waving RShoulderPitch of pepper 1 times (±0.3 rad)"
        )),
        "{lines:?}"
    );

    // Crash: the panic is caught inside the plugin and reported, naming both.
    let mut fsm = make_fsm(
        "Oops",
        "[Oops]\nbase = \"Crash\"\nmessage = \"elbow jammed\"\n",
    );
    let mut ctl = pepper_controller();
    let e = loop {
        match fsm.run(&mut ctl) {
            Ok(FsmStatus::Running) => continue,
            Ok(other) => panic!("Crash ended with {other:?}"),
            Err(e) => break e,
        }
    };
    assert!(e.is_panic(), "{e}");
    assert_eq!(e.state, "Oops");
    assert_eq!(
        e.to_string(),
        format!(
            "state `Oops`: panicked: elbow jammed (in `run` of state type `Crash` from plugin `{lib_str}`)"
        )
    );
    plugin::set_log_sink(plugin::stderr_sink);
}

#[test]
fn tact_run_logs_what_the_plugin_reads_and_publishes_through_the_datastore() {
    example_plugin();
    let out_dir = tempfile::tempdir().unwrap();
    let log_dir = out_dir.path().join("wave");
    let out = tact(&[
        "run",
        "--quiet",
        "--json",
        "--kinematic",
        "examples/third_party_state.toml",
        "--log",
        log_dir.to_str().unwrap(),
    ]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    let s: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON summary");
    // tact's own `Say` runs after the plugin filled the datastore: with per-copy hash
    // seeds it failed with "no entry `pepper.devices`; did you mean `pepper.devices`?".
    assert_eq!(s["ending"], "FSM finished with output 'OK'", "{s}");
    assert_eq!(s["states"][0]["name"], "Wave");
    assert_eq!(s["states"][0]["output"], "OK");
    assert_eq!(s["states"][1]["name"], "Thanks", "{s}");

    let log = LogReader::open(&log_dir).expect("the run wrote a log");
    let column = |name: &str| {
        log.numbers(name)
            .unwrap_or_else(|| panic!("no numeric column `{name}`"))
            .to_vec()
    };

    // The plugin's `JointAngle` publishes the measured shoulder angle (which the log writes
    // as `pepper.q.*`) in degrees, an f64 that tact's logger reads from the datastore: the
    // same number, converted the same way, on every row. With per-copy hash seeds tact
    // never found the plugin's entry and logged NaN.
    let q = column("pepper.q.RShoulderPitch");
    let deg = column("wave.shoulder_deg");
    for (k, (q, d)) in q.iter().zip(&deg).enumerate() {
        assert_eq!(*d, q.to_degrees(), "row {k}: logged {d}°, encoder {q} rad");
    }
    // The arm did wave: the speed cap below allows 0.25 rad/s × 0.75 s = 10.7° per swing;
    // at least half of that shows the waving reached the log.
    let spread =
        deg.iter().cloned().fold(f64::MIN, f64::max) - deg.iter().cloned().fold(f64::MAX, f64::min);
    assert!(spread > 5.0, "the shoulder moved {spread}°");

    // `Waver` counts its finished swings (insert at start, get_mut per swing): 3 waves of
    // 2 swings; NaN before the state starts, never decreasing, 6 at the end.
    let swings = column("Wave.swings");
    let counted: Vec<f64> = swings.iter().copied().filter(|x| !x.is_nan()).collect();
    assert!(counted.windows(2).all(|w| w[0] <= w[1]), "{counted:?}");
    assert_eq!(counted.first(), Some(&0.0));
    assert_eq!(counted.last(), Some(&6.0));

    // The plugin's `joint_speed_cap` constraint holds the shoulder's commanded speed to
    // ±0.25 rad/s (the manifest's max_speed), and binds: the posture task alone asks for
    // more.
    let speed = column("pepper.qdot_d.RShoulderPitch");
    let fastest = speed.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
    assert!(
        fastest <= 0.25 + 1e-9,
        "shoulder speed reached {fastest} rad/s"
    );
    assert!(
        fastest > 0.25 - 1e-6,
        "the cap never bound: {fastest} rad/s"
    );

    // tact's `Say` found the device set in the datastore after the plugin's inserts.
    let events = log
        .texts("event.devices")
        .expect("an event.devices column")
        .join("\n");
    assert!(events.contains("say \"Thank you.\""), "{events}");
}

/// `tact plugins list --plugin <path>`: fails with exit code 1 (not a signal) and a message
/// naming `path` and what is wrong with it.
fn refused(path: &Path, what: &str) {
    let out = tact(&["plugins", "list", "--plugin", path.to_str().unwrap()]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    // A signal (SIGBUS inside dlopen) leaves no exit code.
    assert_eq!(out.status.code(), Some(1), "{}: {stderr}", path.display());
    let shown = path.canonicalize().unwrap_or_else(|_| path.to_path_buf());
    assert!(
        stderr.contains(&format!("plugin `{}`", shown.display())) && stderr.contains(what),
        "{}: expected \"{what}\" in:\n{stderr}",
        path.display()
    );
}

#[test]
fn broken_plugin_files_are_refused_with_what_is_wrong() {
    let lib = std::fs::read(example_plugin()).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let write = |name: &str, bytes: &[u8]| {
        let p = dir.path().join(name);
        std::fs::write(&p, bytes).unwrap();
        p
    };
    let fixtures = root().join("tests/fixtures/plugins");
    refused(
        &fixtures.join("libempty.so"),
        "is not a loadable shared library: the file is empty (0 bytes)",
    );
    refused(
        &fixtures.join("libREADME.so"),
        "it is not an ELF shared library (no ELF magic number",
    );
    refused(&fixtures, "it is a directory, not a shared library file");
    refused(
        &dir.path().join("libmissing.so"),
        "No such file or directory",
    );
    // Truncated copies (an interrupted copy or build): the first page, and the first half.
    // Both crashed tact with SIGBUS inside dlopen.
    for cut in [4096, lib.len() / 2] {
        refused(
            &write(&format!("libcut{cut}.so"), &lib[..cut]),
            "the file is truncated: loadable segment",
        );
    }
    // The same library claiming to be for AArch64 (e_machine, the u16 at byte 18, = 183),
    // or for x86-64 (62) when this is an AArch64 build.
    let mut foreign = lib.clone();
    let other: u16 = if cfg!(target_arch = "aarch64") {
        62
    } else {
        183
    };
    foreign[18..20].copy_from_slice(&other.to_le_bytes());
    refused(
        &write("libforeign.so", &foreign),
        &format!(
            "it is built for {}",
            if other == 62 {
                "x86-64 (ELF machine 62)"
            } else {
                "AArch64 (ELF machine 183)"
            }
        ),
    );
}
