//! The compliance experiments of `examples/contact_observer/` run by the built `tact`
//! binary from the repository root, as their headers say, with a log: the manifests (and
//! their root-relative model path) work as documented, the FSM takes the expected path and
//! the log holds the columns the documented `tact plot` commands read.
//! (The physics of the experiments is checked in `plugins/observers/contact/tests/compliant.rs`.)

use std::path::Path;
use std::process::Command;

fn tact(args: &[&str]) -> String {
    let out = Command::new(env!("CARGO_BIN_EXE_tact"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("run tact");
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(out.status.success(), "tact {args:?} failed:\n{text}");
    text
}

/// The `(state, output)` lines of a `tact run` summary.
fn visited(summary: &str) -> Vec<(String, String)> {
    summary
        .lines()
        // State lines are indented under `states:`.
        .filter(|l| l.starts_with("  "))
        .filter_map(|l| {
            let (head, output) = l.split_once(" output ")?;
            let state = head.split_whitespace().next()?;
            Some((state.to_string(), output.trim().to_string()))
        })
        .collect()
}

fn header_columns(log: &Path) -> String {
    let csv = std::fs::read_to_string(log.join("log.csv")).expect("log.csv");
    csv.lines().next().unwrap_or_default().to_string()
}

#[test]
fn stop_at_back_runs_from_the_repository_root() {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("stop_at_back");
    let out = tact(&[
        "run",
        "examples/contact_observer/stop_at_back.toml",
        "--log",
        log.to_str().unwrap(),
    ]);
    let states = visited(&out);
    let pairs: Vec<(&str, &str)> = states
        .iter()
        .map(|(s, o)| (s.as_str(), o.as_str()))
        .collect();
    assert_eq!(
        pairs,
        [("Settle", "OK"), ("Approach", "Contact"), ("Hold", "OK")],
        "{out}"
    );
    let header = header_columns(&log);
    for col in [
        "sim.human_contact_force",
        "contact.pepper.LShoulderRoll.residual",
        "pepper.q_d.LShoulderRoll",
    ] {
        assert!(header.contains(col), "no column {col}");
    }
    let png = dir.path().join("roll.png");
    tact(&[
        "plot",
        log.to_str().unwrap(),
        "--figure",
        "contact",
        "--joint",
        "LShoulderRoll",
        "-o",
        png.to_str().unwrap(),
    ]);
    assert!(std::fs::metadata(&png).unwrap().len() > 0);
}

#[test]
fn guidance_runs_from_the_repository_root() {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("guidance");
    let out = tact(&[
        "run",
        "examples/contact_observer/guidance.toml",
        "--log",
        log.to_str().unwrap(),
    ]);
    // The motion (4 joints × 3 segments × 1 s) ends the Parallel before the duration.
    assert!(out.contains("FSM finished with output 'OK'"), "{out}");
    assert_eq!(
        visited(&out)[1],
        ("Guide".to_string(), "OK".to_string()),
        "{out}"
    );
    let header = header_columns(&log);
    for j in ["LShoulderPitch", "LShoulderRoll", "LElbowYaw", "LElbowRoll"] {
        let col = format!("contact.pepper.{j}.residual");
        assert!(header.contains(&col), "no column {col}");
    }
}
