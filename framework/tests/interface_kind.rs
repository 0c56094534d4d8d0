//! Interfaces are a plugin kind: `[controller] interface` names a registered type, a third
//! party registers its own (here in process, as a dynamic plugin does), and its factory
//! gets the manifest's `[interface]` table.

mod common;

use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use tact_framework::config::typed::{self, Num};
use tact_framework::config::{ConfigError, Range};
use tact_framework::controller::Controller;
use tact_framework::interface::{Interface, InterfaceError};
use tact_framework::plugin::{registrations, Kind, Registrar};
use tact_framework::runner::{Session, SessionError, SessionOptions};

/// A bridge stand-in: measured = desired plus a constant encoder offset from its table,
/// and it counts its reads into the datastore.
struct OffsetInterface {
    offset: f64,
    reads: f64,
}

impl Interface for OffsetInterface {
    fn name(&self) -> &str {
        "offset"
    }
    fn start(&mut self, ctl: &mut Controller) -> Result<(), InterfaceError> {
        self.read(ctl)
    }
    fn read(&mut self, ctl: &mut Controller) -> Result<(), InterfaceError> {
        for r in &mut ctl.robots {
            r.q_measured.copy_from(&r.q);
            r.q_measured.add_scalar_mut(self.offset);
            r.v_measured.copy_from(&r.v);
        }
        self.reads += 1.0;
        ctl.datastore.insert("offset.reads", self.reads);
        Ok(())
    }
    fn write(&mut self, _ctl: &mut Controller) -> Result<(), InterfaceError> {
        Ok(())
    }
}

tact_framework::bound!(
    /// Any encoder offset below a radian is plausible for a miscalibrated joint.
    EncoderOffset = Range::closed(-1.0, 1.0, "rad")
);

/// The `[interface]` table of `offset`.
#[derive(Deserialize, Serialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
struct OffsetConfig {
    /// Added to every measured joint position.
    #[serde(default = "no_offset")]
    offset: Num<EncoderOffset>,
}

fn no_offset() -> Num<EncoderOffset> {
    Num::constant(0.0)
}

fn offset_factory(
    table: &toml::Table,
    _ctl: &Controller,
    _seed: u64,
) -> Result<Box<dyn Interface>, ConfigError> {
    let c: OffsetConfig = typed::from_table("interface 'offset'", table)?;
    Ok(Box::new(OffsetInterface {
        offset: *c.offset,
        reads: 0.0,
    }))
}

fn register(r: &mut Registrar) {
    r.interface_typed::<OffsetConfig>("offset", "interface", offset_factory);
}

/// A one-joint pendulum with a posture task on the interface `interface`, with `extra`
/// appended (an `[interface]` table).
fn manifest(dir: &Path, interface: &str, extra: &str) -> PathBuf {
    let urdf = common::pendulum_urdf(&[1.0], &[0.5], &[0.25], &[0.01]);
    std::fs::write(dir.join("pendulum.urdf"), urdf).unwrap();
    let text = format!(
        "[controller]\ndt = 0.01\nduration = 0.05\ninterface = \"{interface}\"\n\n\
         [[robots]]\nname = \"arm\"\nurdf = \"pendulum.urdf\"\n\n\
         [[tasks]]\nname = \"arm_posture\"\ntype = \"posture\"\nrobot = \"arm\"\n\n{extra}"
    );
    let path = dir.join("m.toml");
    std::fs::write(&path, text).unwrap();
    path
}

fn open_err(path: &Path, options: &SessionOptions) -> String {
    match Session::open(path, options) {
        Err(SessionError::Manifest(e)) => e.to_string(),
        Err(e) => panic!("not a manifest error: {e}"),
        Ok(_) => panic!("opened"),
    }
}

#[test]
fn a_registered_interface_is_built_from_its_table_and_runs() {
    tact_framework::plugin::register_in_process("interface-test", register).unwrap();
    assert!(registrations()
        .iter()
        .any(|r| r.kind == Kind::Interface && r.name == "offset"));
    let dir = tempfile::tempdir().unwrap();
    let m = manifest(dir.path(), "offset", "[interface]\noffset = 0.25\n");
    let mut session = Session::open(&m, &SessionOptions::default()).unwrap();
    for _ in 0..3 {
        assert!(session.runner.cycle().unwrap());
    }
    let ctl = &session.runner.controller;
    // start() reads once, each cycle once more: 4 reads after 3 cycles.
    assert_eq!(ctl.datastore.get::<f64>("offset.reads"), Ok(&4.0));
    let r = &ctl.robots[0];
    assert!((r.q_measured[0] - r.q[0] - 0.25).abs() < 1e-12);

    // Its table's errors point at the `[interface]` key.
    let bad = manifest(dir.path(), "offset", "[interface]\noffset = 3.0\n");
    let e = open_err(&bad, &SessionOptions::default());
    assert!(e.contains("interface.offset"), "{e}");

    // `--kinematic` still forces the built-in kinematic interface: no reads counted.
    let options = SessionOptions {
        kinematic: true,
        ..SessionOptions::default()
    };
    let mut session = Session::open(&m, &options).unwrap();
    session.runner.cycle().unwrap();
    assert!(session
        .runner
        .controller
        .datastore
        .get::<f64>("offset.reads")
        .is_err());
}

#[test]
fn an_unknown_interface_is_refused_at_its_key_with_the_registered_names() {
    let dir = tempfile::tempdir().unwrap();
    let m = manifest(dir.path(), "kinematc", "");
    let e = open_err(&m, &SessionOptions::default());
    // The framework registers `kinematic` itself; the simulator is not linked into this
    // test, so `sim` is unknown here, as it is to any binary without tact-sim.
    assert!(e.contains("controller.interface"), "{e}");
    assert!(e.contains("did you mean `kinematic`"), "{e}");
    assert!(e.contains("known: kinematic"), "{e}");
}
