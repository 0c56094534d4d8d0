//! The plugin registries: static registrations of every kind, the state factory they
//! fill, run-time registration (duplicates refused, panics attributed), observers, the
//! ABI stamp and the host logger.
//!
//! Loading real libraries (a cdylib built from examples/third_party_state, and a fixture
//! with a wrong stamp) is tested end to end in the root package's tests/cli_plugins.rs.

use std::sync::{Arc, Mutex};

use nalgebra::DVector;
use tact_framework::controller::Controller;
use tact_framework::fsm::{Fsm, FsmConfig, State, StateError, StateSpec};
use tact_framework::model::{Model, RootJoint};
use tact_framework::observers::{Encoder, Observer, ObserverError, ObserverPipeline};
use tact_framework::plugin::{
    self, Kind, Origin, PluginError, Registrar, StampParts, ABI_STAMP, ABI_STAMP_C,
};
use tact_framework::robot::Robot;
use toml::Table;

/// A state that counts `steps` runs (config key, default 2) then outputs "OK".
struct Counter {
    name: String,
    steps: i64,
}

impl State<Controller> for Counter {
    fn name(&self) -> &str {
        &self.name
    }
    fn configure(&mut self, config: &Table) -> Result<(), StateError> {
        if let Some(v) = config.get("steps") {
            self.steps = v
                .as_integer()
                .ok_or_else(|| StateError::config(&self.name, "steps", "expected an integer"))?;
        }
        Ok(())
    }
    fn start(&mut self, _: &mut Controller) -> Result<(), StateError> {
        Ok(())
    }
    fn run(&mut self, _: &mut Controller) -> Result<Option<String>, StateError> {
        self.steps -= 1;
        Ok((self.steps <= 0).then(|| "OK".to_string()))
    }
    fn teardown(&mut self, _: &mut Controller) {}
}

/// A state whose `run` panics.
struct Panicker {
    name: String,
}

impl State<Controller> for Panicker {
    fn name(&self) -> &str {
        &self.name
    }
    fn configure(&mut self, _: &Table) -> Result<(), StateError> {
        Ok(())
    }
    fn start(&mut self, _: &mut Controller) -> Result<(), StateError> {
        Ok(())
    }
    fn run(&mut self, _: &mut Controller) -> Result<Option<String>, StateError> {
        panic!("the gripper is on fire")
    }
    fn teardown(&mut self, _: &mut Controller) {}
}

fn counter(spec: &StateSpec<Controller>) -> Result<Box<dyn State<Controller>>, StateError> {
    Ok(Box::new(Counter {
        name: spec.name.clone(),
        steps: 2,
    }))
}

fn panicker(spec: &StateSpec<Controller>) -> Result<Box<dyn State<Controller>>, StateError> {
    Ok(Box::new(Panicker {
        name: spec.name.clone(),
    }))
}

/// This test binary's own static registrations, as a linked crate makes them.
fn register_test_states(r: &mut Registrar) {
    r.state_fn("TestCounter", counter);
    r.state_fn("TestPanicker", panicker);
}

tact_framework::register_plugin!(register_test_states);

/// Runs an FSM whose initial state is `init` for up to `max` steps.
fn run_fsm(init: &str, states: &str, max: usize) -> Result<String, StateError> {
    let mut factory = plugin::state_factory().expect("no duplicate state types");
    let states: Table = toml::from_str(states).unwrap();
    factory.define_all(&states).unwrap();
    let config = FsmConfig {
        init: Some(init.into()),
        ..FsmConfig::default()
    };
    let mut fsm = Fsm::new(Arc::new(factory), config).unwrap();
    let mut ctl = Controller::new(0.01);
    for _ in 0..max {
        if let tact_framework::fsm::FsmStatus::Done(out) = fsm.run(&mut ctl)? {
            return Ok(out);
        }
    }
    panic!("the FSM did not finish in {max} steps")
}

#[test]
fn every_bundled_framework_name_is_registered() {
    let names = |k| {
        plugin::registrations()
            .into_iter()
            .filter(|r| r.kind == k)
            .map(|r| (r.name, r.origin.to_string()))
            .collect::<Vec<_>>()
    };
    let tasks = names(Kind::Task);
    assert!(
        tasks.contains(&("posture", "tact-framework".into())),
        "{tasks:?}"
    );
    let constraints = names(Kind::Constraint);
    assert!(constraints.contains(&("joint_limits", "tact-framework".into())));
    let states = names(Kind::State);
    for s in ["Meta", "Parallel", "Pause"] {
        assert!(
            states.contains(&(s, "tact-framework (built-in)".into())),
            "{states:?}"
        );
    }
    assert!(states.contains(&("TestCounter", "tact-framework".into())));
    let observers = names(Kind::Observer);
    assert!(observers.contains(&("Encoder", "tact-framework".into())));
    assert!(plugin::task_types().contains(&"posture"));
    assert!(plugin::observer_types().contains(&"Encoder"));
    assert!(plugin::state_types().contains(&"Pause"));
    assert!(
        plugin::duplicates().is_empty(),
        "{:?}",
        plugin::duplicates()
    );
}

#[test]
fn registered_states_run_in_the_fsm_with_inherited_config() {
    let out = run_fsm(
        "Count3",
        "[Count3]\nbase = \"TestCounter\"\nsteps = 3\n",
        10,
    )
    .unwrap();
    assert_eq!(out, "OK");
}

#[test]
fn a_panicking_static_state_is_reported_with_its_crate() {
    let e = run_fsm("Boom", "[Boom]\nbase = \"TestPanicker\"\n", 10).unwrap_err();
    assert!(e.is_panic(), "{e}");
    let msg = e.to_string();
    assert!(
        msg.starts_with("state `Boom`: panicked: the gripper is on fire"),
        "{msg}"
    );
    assert!(
        msg.contains("state type `TestPanicker` from crate `tact-framework`"),
        "{msg}"
    );
}

fn in_process(r: &mut Registrar) {
    // Looking up the registry while registering must not deadlock.
    assert!(plugin::task_types().contains(&"posture"));
    r.state_fn("InProcessPanicker", panicker);
    r.observer_fn("InProcessObserver", |name, _| {
        Ok(Box::new(PanicObserver { name: name.into() }) as Box<dyn Observer>)
    });
}

struct PanicObserver {
    name: String,
}

impl Observer for PanicObserver {
    fn name(&self) -> &str {
        &self.name
    }
    fn type_name(&self) -> &'static str {
        "InProcessObserver"
    }
    fn run(&mut self, _: &mut Controller) -> Result<(), ObserverError> {
        panic!("sensor cable cut")
    }
}

#[test]
fn run_time_registrations_are_listed_and_attributed() {
    let loaded = plugin::register_in_process("test-plugin", in_process).unwrap();
    assert_eq!(
        loaded.names,
        [
            (Kind::State, "InProcessPanicker"),
            (Kind::Observer, "InProcessObserver")
        ]
    );
    let r = plugin::registrations();
    assert!(r.iter().any(|r| r.name == "InProcessPanicker"
        && r.kind == Kind::State
        && r.origin == Origin::Library("test-plugin")));
    // Registering the same label again is a no-op, not a duplicate.
    assert_eq!(
        plugin::register_in_process("test-plugin", in_process).unwrap(),
        loaded
    );

    let e = run_fsm("InProcessPanicker", "", 10).unwrap_err();
    let msg = e.to_string();
    assert!(
        msg.contains("the gripper is on fire")
            && msg.contains("from in-process plugin `test-plugin`"),
        "{msg}"
    );

    let mut pipeline = ObserverPipeline::new();
    pipeline
        .push(plugin::make_observer("InProcessObserver", "cable", &Table::new()).unwrap())
        .unwrap();
    let e = pipeline.run(&mut Controller::new(0.01)).unwrap_err();
    assert_eq!(e.observer, "cable");
    assert!(e.message.contains("sensor cable cut"), "{e}");
    assert!(e.message.contains("in-process plugin `test-plugin`"), "{e}");
    // A panicked observer is not called again.
    let e = pipeline.run(&mut Controller::new(0.01)).unwrap_err();
    assert!(e.message.contains("not called again"), "{e}");
}

fn clashing(r: &mut Registrar) {
    r.state_fn("NotAClash", counter);
    r.task_fn("posture", |_, _| unreachable!("never built"));
}

#[test]
fn a_plugin_reusing_a_registered_name_is_refused_whole() {
    let e = plugin::register_in_process("clashing-plugin", clashing).unwrap_err();
    assert_eq!(
        e.to_string(),
        "task type `posture` is registered twice: by tact-framework and by clashing-plugin"
    );
    assert!(
        !plugin::state_types().contains(&"NotAClash"),
        "nothing of a refused plugin is registered"
    );
}

fn panicking_registration(_: &mut Registrar) {
    panic!("forgot to initialise")
}

#[test]
fn a_panicking_registration_function_is_an_error() {
    let e = plugin::register_in_process("broken-plugin", panicking_registration).unwrap_err();
    assert!(matches!(e, PluginError::RegisterFailed { .. }), "{e}");
    assert!(e.to_string().contains("forgot to initialise"), "{e}");
}

#[test]
fn unknown_names_list_the_registered_ones() {
    let e = plugin::make_observer("Encodr", "enc", &Table::new())
        .err()
        .expect("unknown");
    let msg = e.to_string();
    assert!(
        msg.starts_with("unknown observer type `Encodr`; did you mean `Encoder`?"),
        "{msg}"
    );
    let e = plugin::make_task("postur", "p", &Table::new())
        .err()
        .unwrap();
    assert!(e.to_string().contains("did you mean `posture`?"), "{e}");
    assert!(plugin::robot_module("no-such-robot").is_err());
}

const ARM: &str = r#"<robot name="arm">
  <link name="base"/>
  <link name="l1"><inertial><mass value="1"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>
  <link name="l2"><inertial><mass value="1"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><axis xyz="0 1 0"/><limit lower="-2" upper="2" effort="10" velocity="5"/></joint>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/><origin xyz="0 0 0.3"/><axis xyz="0 1 0"/><limit lower="-2" upper="2" effort="10" velocity="5"/></joint>
</robot>"#;

fn arm_controller() -> Controller {
    let model = Model::from_urdf_str(ARM, RootJoint::Fixed, "test arm").unwrap();
    let mut ctl = Controller::new(0.01);
    ctl.add_robot(Robot::from_model("arm", Arc::new(model)));
    ctl
}

#[test]
fn encoder_publishes_measured_state_under_documented_keys() {
    let mut ctl = arm_controller();
    let mut pipeline = ObserverPipeline::new();
    pipeline
        .push(plugin::make_observer("Encoder", "encoders", &Table::new()).unwrap())
        .unwrap();
    pipeline.reset(&mut ctl).unwrap();
    ctl.robots[0].q_measured = DVector::from_vec(vec![0.1, -0.2]);
    ctl.robots[0].v_measured = DVector::from_vec(vec![1.0, 2.0]);
    pipeline.run(&mut ctl).unwrap();
    assert_eq!(Encoder::q_key("arm"), "arm.encoders.q");
    let q = ctl.datastore.get::<DVector<f64>>("arm.encoders.q").unwrap();
    assert_eq!(q.as_slice(), &[0.1, -0.2]);
    let v = ctl.datastore.get::<DVector<f64>>("arm.encoders.v").unwrap();
    assert_eq!(v.as_slice(), &[1.0, 2.0]);
}

#[test]
fn observer_errors_name_the_observer() {
    let mut ctl = arm_controller();
    let config: Table = toml::from_str("robots = [\"pepper\"]").unwrap();
    let mut pipeline = ObserverPipeline::new();
    pipeline
        .push(plugin::make_observer("Encoder", "enc", &config).unwrap())
        .unwrap();
    let e = pipeline.run(&mut ctl).unwrap_err();
    assert_eq!(
        e.to_string(),
        "observer `enc`: no robot named 'pepper'; robots: arm"
    );
    let bad: Table = toml::from_str("robot = \"arm\"").unwrap();
    let e = plugin::make_observer("Encoder", "enc", &bad).err().unwrap();
    assert!(e.to_string().contains("did you mean `robots`?"), "{e}");
    let dup = pipeline.push(Box::new(Encoder::new("enc"))).unwrap_err();
    assert!(dup.to_string().contains("already has an observer"), "{dup}");
}

#[test]
fn the_abi_stamp_names_framework_source_and_compiler() {
    assert_eq!(ABI_STAMP_C.to_str().unwrap(), ABI_STAMP);
    let parts = StampParts::parse(ABI_STAMP);
    assert!(
        parts.framework.starts_with(&format!(
            "tact-framework {} (source ",
            env!("CARGO_PKG_VERSION")
        )),
        "{ABI_STAMP}"
    );
    assert!(parts.rustc.starts_with("rustc "), "{ABI_STAMP}");
    assert!(plugin::stamp_matches(ABI_STAMP));
    assert!(!plugin::stamp_matches("tact-framework 0.1.0; rustc 1.0.0"));
}

#[test]
fn an_abi_mismatch_says_what_to_rebuild() {
    let e = PluginError::AbiMismatch {
        path: "/tmp/libx.so".into(),
        plugin: "tact-framework 0.0.1 (source 00); rustc 1.80.0 (abc 2024-07-21)".into(),
        host: ABI_STAMP,
    };
    let msg = e.to_string();
    let host = StampParts::parse(ABI_STAMP);
    assert!(
        msg.starts_with(
            "plugin `/tmp/libx.so` was built with tact-framework 0.0.1 (source 00) / rustc 1.80.0 (abc 2024-07-21) but this tact has "
        ),
        "{msg}"
    );
    assert!(
        msg.contains(&format!(
            "rebuild the plugin with `cargo build --release` against {} using {}",
            host.framework, host.rustc
        )),
        "{msg}"
    );
}

/// A shared library found on any glibc Linux: the C maths library.
fn libm() -> Option<&'static std::path::Path> {
    [
        "/lib/x86_64-linux-gnu/libm.so.6",
        "/lib/aarch64-linux-gnu/libm.so.6",
        "/usr/lib/libm.so.6",
        "/lib64/libm.so.6",
    ]
    .into_iter()
    .map(std::path::Path::new)
    .find(|p| p.exists())
}

#[test]
fn loading_a_missing_or_foreign_library_fails_cleanly() {
    let e = plugin::load_plugin("/no/such/libplugin.so").unwrap_err();
    assert!(matches!(e, PluginError::NotFound { .. }), "{e}");
    assert!(
        e.to_string()
            .starts_with("plugin `/no/such/libplugin.so`: "),
        "{e}"
    );
    // Any shared library without the entry points.
    if let Some(libm) = libm() {
        let e = plugin::load_plugin(libm).unwrap_err();
        assert!(
            e.to_string().contains("exports no `tact_plugin_abi`"),
            "{e}"
        );
    }
}

/// What `load_plugin` says about the file at `path` (which must not load).
fn refusal(path: &std::path::Path) -> String {
    let e = plugin::load_plugin(path).unwrap_err();
    assert!(
        matches!(e, PluginError::NotALibrary { .. }),
        "{}: {e}",
        path.display()
    );
    let canonical = path.canonicalize().unwrap();
    let message = e.to_string();
    let prefix = format!(
        "plugin `{}` is not a loadable shared library: ",
        canonical.display()
    );
    assert!(message.starts_with(&prefix), "{message}");
    message[prefix.len()..].to_string()
}

#[test]
fn broken_library_files_are_refused_before_the_loader_sees_them() {
    let dir = tempfile::tempdir().unwrap();
    let write = |name: &str, bytes: &[u8]| {
        let p = dir.path().join(name);
        std::fs::write(&p, bytes).unwrap();
        p
    };
    assert_eq!(
        refusal(&write("libempty.so", b"")),
        "the file is empty (0 bytes)"
    );
    assert_eq!(
        refusal(&write("libnotes.so", b"not an ELF file\n")),
        "it is not an ELF shared library (no ELF magic number \"\\x7fELF\"; the file starts with \"not an ELF file\\n\")"
    );
    let sub = dir.path().join("libdir.so");
    std::fs::create_dir(&sub).unwrap();
    assert_eq!(
        refusal(&sub),
        "it is a directory, not a shared library file"
    );

    let Some(libm) = libm() else { return };
    let whole = std::fs::read(libm).unwrap();
    // Cut inside the first loadable segment (4 KiB, one page), and in the middle: both
    // killed the process with SIGBUS inside dlopen before the check.
    for cut in [4096, whole.len() / 2] {
        let message = refusal(&write(&format!("libm_{cut}.so"), &whole[..cut]));
        assert!(
            message.starts_with("the file is truncated: ")
                && message.contains(&format!("but the file is only {cut} bytes long")),
            "{message}"
        );
    }
    // The same library, claiming another machine: e_machine is the u16 at byte 18 of the
    // ELF header; 2 is SPARC, in no host's table entry and on no tact build.
    let mut foreign = whole.clone();
    foreign[18..20].copy_from_slice(&2u16.to_le_bytes());
    let message = refusal(&write("libm_sparc.so", &foreign));
    assert!(
        message.starts_with("it is built for ELF machine 2, but this tact runs on "),
        "{message}"
    );
}

static LINES: Mutex<Vec<String>> = Mutex::new(Vec::new());

fn capture(level: plugin::LogLevel, origin: &str, message: &str) {
    LINES
        .lock()
        .unwrap()
        .push(format!("{level} {origin}: {message}"));
}

#[test]
fn log_lines_reach_the_host_sink() {
    plugin::set_log_sink(capture);
    plugin::info("waving RShoulderPitch");
    plugin::warn("low battery");
    let lines = LINES.lock().unwrap().clone();
    assert!(
        lines.contains(&"info tact: waving RShoulderPitch".to_string()),
        "{lines:?}"
    );
    assert!(
        lines.contains(&"warn tact: low battery".to_string()),
        "{lines:?}"
    );
    plugin::set_log_sink(plugin::stderr_sink);
}

/// A task factory that refuses the keys the manifest reads itself (`type`, `completion`).
fn own_keys_only(
    name: &str,
    table: &Table,
) -> Result<Box<dyn tact_framework::qp::task::Task>, tact_framework::config::ConfigError> {
    let leaked: Vec<&String> = table
        .keys()
        .filter(|k| *k == "type" || *k == "completion")
        .collect();
    assert!(leaked.is_empty(), "the factory saw {leaked:?}");
    assert_eq!(
        table.get("joints").and_then(|j| j.as_array()).map(Vec::len),
        Some(1)
    );
    Ok(Box::new(tact_framework::tasks::PostureTask::new(
        name, "arm",
    )))
}

fn register_table_probe(r: &mut Registrar) {
    r.task_fn("table_probe", own_keys_only);
}

#[test]
fn a_factory_sees_only_its_own_keys() {
    plugin::register_in_process("table-probe", register_table_probe).unwrap();
    let table: Table =
        toml::from_str("type = \"table_probe\"\njoints = [\"j1\"]\ncompletion = { timeout = 1.0 }")
            .unwrap();
    let (task, completion) = tact_framework::tasks::task_from_config("probe", &table).unwrap();
    assert_eq!(task.name(), "probe");
    assert!(
        completion.is_some(),
        "the completion is still read, by the builder"
    );
}

#[test]
fn typed_types_keep_their_schema_and_report_keys_alike() {
    let schema = plugin::schema(Kind::Task, "posture")
        .unwrap()
        .expect("posture is typed");
    let keys = tact_framework::config::typed::keys(&schema);
    let mut names: Vec<&str> = keys.iter().map(|k| k.key.as_str()).collect();
    names.sort_unstable();
    assert_eq!(names, ["joints", "robot", "stiffness", "target", "weight"]);
    // `com` is typed: its gains come from the shared `GainsConfig`, with its own defaults.
    let com = tact_framework::config::typed::keys(
        &plugin::schema(Kind::Task, "com")
            .unwrap()
            .expect("com is typed"),
    );
    let mut names: Vec<&str> = com.iter().map(|k| k.key.as_str()).collect();
    names.sort_unstable();
    assert_eq!(
        names,
        [
            "damping",
            "dim_weight",
            "joints",
            "robot",
            "stiffness",
            "target",
            "weight"
        ]
    );
    // mc_rtc's CoM stiffness, shown by the schema.
    let k = com.iter().find(|k| k.key == "stiffness").unwrap();
    assert_eq!(k.default.as_deref(), Some("5.0"));
    assert!(
        plugin::schema(Kind::Task, "look_at").unwrap().is_some(),
        "look_at, the alias of gaze, is registered with gaze's schema"
    );
    assert!(plugin::schema(Kind::State, "Pause").unwrap().is_some());
    assert!(plugin::schema(Kind::Task, "postur").is_err());

    let bad: Table = toml::from_str("type = \"posture\"\nrobot = \"arm\"\nstifness = 1").unwrap();
    let e = tact_framework::tasks::task_from_config("p", &bad)
        .err()
        .unwrap();
    assert_eq!(
        e.to_string(),
        "task 'p': key `stifness`: unknown key; did you mean `stiffness`?; known: joints, robot, stiffness, target, weight"
    );
    let e = plugin::make_observer("Encoder", "enc", &toml::from_str("robot = 1").unwrap())
        .err()
        .unwrap();
    assert_eq!(
        e.to_string(),
        "observer 'enc': key `robot`: unknown key; did you mean `robots`?; known: robots"
    );
}
