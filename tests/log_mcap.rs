//! `tact run --log DIR` writes `DIR/log.mcap`: the same rows as `log.csv` (exported back
//! byte for byte), link poses as `foxglove.FrameTransforms`, the URDFs and the header;
//! a SIGKILLed run leaves a file readable up to its last chunk; the `mcap` Python package
//! opens it.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};
use tact_framework::log::{LogReader, LogSchema, Logger, McapLogger, CSV_FILE, MCAP_FILE};

fn tact() -> Command {
    Command::new(env!("CARGO_BIN_EXE_tact"))
}

/// Pepper standing with a posture task on kinematic feedback, no FSM.
fn stand(dir: &Path, duration: f64) -> PathBuf {
    let p = dir.join("stand.toml");
    std::fs::write(
        &p,
        format!(
            r#"
[controller]
dt = 0.012
duration = {duration:?}
interface = "kinematic"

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
"#
        ),
    )
    .unwrap();
    p
}

fn run_to_end(m: &Path, log: &Path) {
    let out = tact()
        .args(["run", "--quiet", "--log"])
        .arg(log)
        .arg(m)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "tact run: {}",
        String::from_utf8_lossy(&out.stderr)
    );
}

fn export(log: &Path, out: &Path) {
    let o = tact()
        .args(["log", "export"])
        .arg(log)
        .arg("--csv")
        .arg("-o")
        .arg(out)
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "tact log export: {}",
        String::from_utf8_lossy(&o.stderr)
    );
}

#[test]
fn a_run_writes_an_mcap_whose_csv_export_is_the_csv_it_wrote() {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("log");
    // 6 s at 12 ms: 500 steps, enough for the rows to outweigh the fixed part (the
    // 28 kB URDF attachment, schemas, summary), which makes a 100-row MCAP larger than
    // its CSV (107 kB against 77 kB).
    run_to_end(&stand(dir.path(), 6.0), &log);
    let mcap = log.join(MCAP_FILE);
    // Before: no log.mcap was written.
    assert!(mcap.is_file(), "no {}", mcap.display());
    let reader = LogReader::open(&mcap).expect("log.mcap reads");
    assert_eq!(reader.len(), 500);
    let header = reader.header().unwrap();
    assert_eq!(header["complete"], true);
    assert_eq!(header["rows"], 500);
    assert!(header["writer_waits"].as_u64().is_some(), "{header}");
    // Every column of the CSV, with the same values (bits; NaN as NaN).
    let csv = LogReader::open(log.join(CSV_FILE)).unwrap();
    assert_eq!(reader.columns(), csv.columns());
    assert_eq!(reader.time(), csv.time());
    for i in 0..csv.columns().len() {
        let (info, a) = csv.column_at(i).unwrap();
        let (_, b) = reader.column_at(i).unwrap();
        assert_eq!(format!("{a:?}"), format!("{b:?}"), "column {}", info.name);
    }
    let exported = dir.path().join("exported.csv");
    export(&log.join(MCAP_FILE), &exported);
    assert!(
        std::fs::read(&exported).unwrap() == std::fs::read(log.join(CSV_FILE)).unwrap(),
        "the export differs from log.csv"
    );
    let info = tact().args(["log", "info"]).arg(&mcap).output().unwrap();
    let info = String::from_utf8_lossy(&info.stdout);
    for expected in [
        "/tf  [foxglove.FrameTransforms]  500 messages",
        "/pepper/q  [tact.pepper.q]  500 messages",
        "/tact/time  [tact.Time]  500 messages",
        "attachment: pepper.urdf",
    ] {
        assert!(
            info.contains(expected),
            "`tact log info` lacks {expected:?}:\n{info}"
        );
    }
    let (m, c) = (
        std::fs::metadata(&mcap).unwrap().len(),
        std::fs::metadata(log.join(CSV_FILE)).unwrap().len(),
    );
    eprintln!("log.mcap {m} bytes, log.csv {c} bytes");
    assert!(m < c, "log.mcap ({m} B) is larger than log.csv ({c} B)");
}

#[test]
fn states_events_and_special_values_round_trip_byte_for_byte() {
    let dir = tempfile::tempdir().unwrap();
    let mut schema = LogSchema::new();
    let q = schema.numbers("r.q", &["a", "b"], "rad").unwrap();
    let lone = schema.number("speed", "m/s").unwrap();
    let state = schema.state("fsm.state").unwrap();
    let event = schema.event("event.speech").unwrap();
    let csv_dir = dir.path().join("csv");
    let mut csv = Logger::create(&csv_dir, schema.clone(), serde_json::json!({"seed": 7})).unwrap();
    let header = serde_json::json!({"columns": [
        {"name": "t", "unit": "s", "kind": "number"},
        {"name": "r.q.a", "unit": "rad", "kind": "number"},
        {"name": "r.q.b", "unit": "rad", "kind": "number"},
        {"name": "speed", "unit": "m/s", "kind": "number"},
        {"name": "fsm.state", "unit": "", "kind": "state"},
        {"name": "event.speech", "unit": "", "kind": "event"},
    ]});
    let mcap_dir = dir.path().join("mcap");
    let mut mcap = McapLogger::create(&mcap_dir, schema.columns(), &header, &[], vec![]).unwrap();
    // Values the CSV writes in every form it has: exponents, NaN, ±inf, -0, a state
    // that changes and one that stays, events with commas, quotes and line breaks.
    let values = [
        [0.1 + 0.2, -3.0, f64::NAN],
        [1.5e-9, f64::INFINITY, 1e300],
        [-0.0, f64::NEG_INFINITY, 7.0],
        [f64::NAN, 2.0, -1e-300],
    ];
    let states = ["", "Approach", "Approach", "say, \"hi\""];
    let events = ["", "Hello, I am \"Pepper\"", "", "two\nlines"];
    for k in 0..4 {
        csv.set_range(q, &values[k][..2]).unwrap();
        csv.set(lone, values[k][2]);
        csv.set_text(state, states[k]);
        csv.set_text(event, events[k]);
        let texts = [states[k].to_string(), events[k].to_string()];
        mcap.record(k as f64 * 0.012, &values[k], &texts, |_| {}, k == 1)
            .unwrap();
        csv.record(k as f64 * 0.012).unwrap();
    }
    csv.finish().unwrap();
    mcap.finish(header).unwrap();
    let exported = dir.path().join("out.csv");
    export(&mcap_dir.join(MCAP_FILE), &exported);
    assert_eq!(
        String::from_utf8(std::fs::read(&exported).unwrap()).unwrap(),
        String::from_utf8(std::fs::read(csv_dir.join(CSV_FILE)).unwrap()).unwrap()
    );
}

/// A background `tact run`, killed if the test fails before it ends.
struct Run(Child);

impl Drop for Run {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

#[test]
fn sigkill_leaves_an_mcap_readable_up_to_its_last_chunk() {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("log");
    // 1000 s of controller time: only the signal ends it within the test.
    let m = stand(dir.path(), 1000.0);
    let mut run = Run(tact()
        .args(["run", "--quiet", "--log"])
        .arg(&log)
        .arg(&m)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap());
    // Wait for a few flushed chunks: a flush every 41 steps (0.492 s), so 300 CSV rows
    // on disk means several chunks were handed to the MCAP writer.
    let csv_rows = || {
        std::fs::read(log.join(CSV_FILE))
            .map(|b| b.iter().filter(|&&c| c == b'\n').count().saturating_sub(1))
            .unwrap_or(0)
    };
    let start = Instant::now();
    while csv_rows() < 300 {
        assert!(run.0.try_wait().unwrap().is_none(), "tact run ended early");
        assert!(
            start.elapsed() < Duration::from_secs(120),
            "no rows after 120 s"
        );
        std::thread::sleep(Duration::from_millis(5));
    }
    std::thread::sleep(Duration::from_millis(200));
    let status = Command::new("kill")
        .arg("-KILL")
        .arg(run.0.id().to_string())
        .status()
        .unwrap();
    assert!(status.success());
    run.0.wait().unwrap();
    let mcap = log.join(MCAP_FILE);
    let reader = LogReader::open(&mcap).expect("a killed run's log.mcap reads");
    assert!(
        reader.len() >= 41,
        "{} rows: not even the first chunk",
        reader.len()
    );
    assert_eq!(reader.header().unwrap()["complete"], false);
    // The rows are the CSV's first rows, value for value.
    let csv = LogReader::open(log.join(CSV_FILE)).unwrap();
    assert!(reader.len() <= csv.len() + 41);
    let n = reader.len().min(csv.len());
    assert_eq!(reader.time()[..n], csv.time()[..n]);
    for (k, &t) in reader.time().iter().enumerate() {
        assert_eq!(t, (k + 1) as f64 * 0.012, "row {k}");
    }
    let q = "pepper.q.HeadYaw";
    assert_eq!(
        format!("{:?}", &reader.numbers(q).unwrap()[..n]),
        format!("{:?}", &csv.numbers(q).unwrap()[..n])
    );
    if let Some(py) = python_mcap() {
        let out = py_check(&py, &mcap);
        assert!(out["truncated"].is_string(), "{out}");
        let times: Vec<f64> = serde_json::from_value(out["times"].clone()).unwrap();
        // Python reads the same whole rows (its reader stops at the same cut).
        assert_eq!(times, reader.time(), "python read other rows");
    }
}

const INSTALL: &str = "python3 -m pip install mcap";

/// `Some("python3")` when it imports `mcap`; `None` (skip) outside CI, a panic under CI.
fn python_mcap() -> Option<String> {
    let why = match Command::new("python3").args(["-c", "import mcap"]).output() {
        Ok(o) if o.status.success() => return Some("python3".into()),
        Ok(o) => format!(
            "python3 cannot import mcap ({}); install it with `{INSTALL}`",
            String::from_utf8_lossy(&o.stderr).trim()
        ),
        Err(e) => format!("python3 is not available ({e}); install it, then `{INSTALL}`"),
    };
    if std::env::var("CI").is_ok_and(|v| v == "true") {
        panic!("{why}");
    }
    eprintln!("SKIPPED the Python check: {why}");
    None
}

fn py_check(py: &str, mcap: &Path) -> serde_json::Value {
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/python/mcap_check.py");
    let out = Command::new(py).arg(script).arg(mcap).output().unwrap();
    assert!(
        out.status.success(),
        "mcap_check.py: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("mcap_check.py prints JSON")
}

#[test]
fn the_python_mcap_package_opens_the_log_and_decodes_its_transforms() {
    let Some(py) = python_mcap() else { return };
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("log");
    // 0.6 s at 12 ms: 50 steps.
    run_to_end(&stand(dir.path(), 0.6), &log);
    let out = py_check(&py, &log.join(MCAP_FILE));
    assert!(out["truncated"].is_null(), "{out}");
    assert_eq!(out["rows"], 50);
    assert_eq!(out["complete"], true);
    let channels = out["channels"].as_array().unwrap();
    let find = |topic: &str| {
        channels
            .iter()
            .find(|c| c["topic"] == topic)
            .unwrap_or_else(|| panic!("no channel {topic} in {channels:?}"))
    };
    let tf = find("/tf");
    assert_eq!(tf["schema"], "foxglove.FrameTransforms");
    assert_eq!(tf["schema_encoding"], "jsonschema");
    assert_eq!(tf["message_encoding"], "json");
    assert_eq!(find("/events")["schema"], "foxglove.Log");
    assert_eq!(find("/pepper/q")["schema_encoding"], "jsonschema");
    assert_eq!(find("/fsm/state")["message_encoding"], "json");
    for topic in ["/tf", "/pepper/q", "/pepper/tau_d", "/tact/time"] {
        assert_eq!(out["counts"][topic], 50, "{topic}");
    }
    assert_eq!(out["attachments"], serde_json::json!(["pepper.urdf"]));
    // The first transform: Pepper's root link in the world, a unit quaternion.
    let t = &out["first_tf"];
    assert_eq!(t["parent_frame_id"], "world");
    assert!(
        t["child_frame_id"].as_str().unwrap().starts_with("pepper/"),
        "{t}"
    );
    let r = &t["rotation"];
    let norm: f64 = ["x", "y", "z", "w"]
        .iter()
        .map(|k| r[k].as_f64().unwrap().powi(2))
        .sum();
    // Written in single precision: |q|² = 1 to about 1e-7.
    assert!((norm - 1.0).abs() < 1e-6, "|q|² = {norm}");
    assert!(out["summary_topics"].as_array().unwrap().len() >= 4);
    let reader = LogReader::open(log.join(MCAP_FILE)).unwrap();
    let times: Vec<f64> = serde_json::from_value(out["times"].clone()).unwrap();
    assert_eq!(times, reader.time());
}
