//! `tact model info` states the centre-of-mass convention for a fixed root (tact counts the
//! links welded to the world, Pinocchio leaves them out), and a URDF error from the CLI
//! carries its line and column.

use std::path::PathBuf;
use std::process::{Command, Output};

fn fixture(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures")
        .join(name)
}

fn tact(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_tact"))
        .args(args)
        .output()
        .expect("the tact binary runs")
}

fn ok(args: &[&str]) -> String {
    let o = tact(args);
    assert!(
        o.status.success(),
        "tact {args:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8_lossy(&o.stdout).into_owned()
}

#[test]
fn info_states_the_centre_of_mass_convention_of_a_fixed_root() {
    let arm = fixture("arm3.urdf");
    let arm = arm.to_str().unwrap();
    // arm3's root link `base_link` is 1.5 kg, welded to the world by the fixed root.
    let text = ok(&["model", "info", arm]);
    assert!(
        text.contains(
            "of which 1.500000 kg welded to the world by the fixed root: tact's centre of mass \
             counts it, Pinocchio's leaves it out"
        ),
        "{text}"
    );
    let json: serde_json::Value =
        serde_json::from_str(&ok(&["model", "info", arm, "--json"])).unwrap();
    assert_eq!(json["welded_mass"], 1.5);
    assert!(json["com_convention"]
        .as_str()
        .unwrap()
        .contains("Pinocchio"));
    // A free-flyer root moves every link: nothing is welded, both conventions agree.
    let json: serde_json::Value = serde_json::from_str(&ok(&[
        "model",
        "info",
        arm,
        "--root",
        "free-flyer",
        "--json",
    ]))
    .unwrap();
    assert!(json.get("welded_mass").is_none());
    let help = ok(&["model", "info", "--help"]);
    assert!(
        help.contains("Centre of mass: tact's centre of mass and total mass count"),
        "{help}"
    );
}

#[test]
fn a_urdf_error_from_the_cli_names_line_and_column() {
    // broken.urdf line 6: `    <child link="missing_link"/>`.
    let broken = fixture("broken.urdf");
    let o = tact(&["model", "info", broken.to_str().unwrap()]);
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("broken.urdf:6:5: joint 'j' names unknown child link 'missing_link'"),
        "{err}"
    );
}
