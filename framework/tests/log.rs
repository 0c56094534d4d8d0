//! Tests of the log writer and reader: bit-exact round trip, RFC 4180 quoting,
//! byte-identical output of identical runs, the JSON header, flush on drop, signal
//! selection and the errors.

use serde_json::json;
use std::fs;
use std::path::Path;
use tact_framework::log::{
    ColumnData, ColumnKind, LogError, LogReader, LogSchema, Logger, TextId, CSV_FILE, HEADER_FILE,
};

/// A deterministic stream of awkward f64 bit patterns (xorshift64*): every exponent,
/// subnormals, negative zero, NaNs and infinities all turn up.
struct Bits(u64);

impl Bits {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        f64::from_bits(self.0.wrapping_mul(0x2545_f491_4f6c_dd1d))
    }
}

const SPECIAL: [f64; 14] = [
    0.0,
    -0.0,
    1.0,
    -3.0,
    0.1,
    0.30000000000000004,
    std::f64::consts::PI,
    1e-300,
    5e-324,
    f64::MAX,
    f64::MIN_POSITIVE,
    f64::INFINITY,
    f64::NEG_INFINITY,
    f64::NAN,
];

fn same_bits(a: f64, b: f64) -> bool {
    // NaN payloads are not kept by text; any NaN reads back as NaN.
    (a.is_nan() && b.is_nan()) || a.to_bits() == b.to_bits()
}

/// The robot-shaped schema used by several tests.
fn pepper_schema() -> (LogSchema, Vec<String>, TextId, TextId) {
    let joints: Vec<String> = ["HeadYaw", "HeadPitch", "LShoulderPitch"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    let mut schema = LogSchema::new();
    schema.numbers("pepper.q", &joints, "rad").expect("q");
    schema.numbers("pepper.q_d", &joints, "rad").expect("q_d");
    schema
        .numbers("pepper.tau_d", &joints, "N·m")
        .expect("tau_d");
    schema
        .indexed("task.posture.error", 2, "rad")
        .expect("error");
    let state = schema.state("fsm.state").expect("state");
    schema.number("timing.solve_us", "µs").expect("timing");
    let event = schema.event("event.speech").expect("event");
    (schema, joints, state, event)
}

/// Writes the same 50-step run into `dir` (deterministic values and strings).
fn write_run(dir: &Path) {
    let (mut schema, joints, state, event) = pepper_schema();
    let extra = schema.number("extra", "").expect("extra");
    let n = schema.numeric_len();
    let meta = json!({"seed": 42, "robots": ["pepper"], "joint_order": joints});
    let mut log = Logger::create(dir, schema, meta).expect("create");
    let mut bits = Bits(0x1234_5678);
    let mut row = vec![0.0; n];
    for step in 0..50 {
        row.iter_mut().for_each(|x| *x = bits.next());
        log.values_mut().copy_from_slice(&row);
        log.set(extra, step as f64);
        log.set_text(
            state,
            if step < 20 {
                "Approach"
            } else {
                "Touch, gently"
            },
        );
        if step % 7 == 0 {
            log.set_text(event, "said \"hello\"");
        }
        log.record(step as f64 * 0.012).expect("record");
    }
    log.finish().expect("finish");
}

#[test]
fn numbers_round_trip_bit_exactly() {
    let dir = tempfile::tempdir().expect("tempdir");
    let mut schema = LogSchema::new();
    let special = schema
        .indexed("special", SPECIAL.len(), "")
        .expect("special");
    let random = schema.indexed("random", 40, "m").expect("random");
    let mut log = Logger::create(dir.path(), schema, json!(null)).expect("create");
    let mut bits = Bits(0x9e37_79b9_7f4a_7c15);
    let mut written: Vec<Vec<f64>> = Vec::new();
    for step in 0..200 {
        let row: Vec<f64> = (0..40).map(|_| bits.next()).collect();
        log.set_range(special, &SPECIAL).expect("special row");
        log.set_range(random, &row).expect("random row");
        log.record(step as f64 * 0.012).expect("record");
        written.push(row);
    }
    log.finish().expect("finish");

    let back = LogReader::open(dir.path()).expect("read");
    assert_eq!(back.len(), 200);
    assert_eq!(back.columns().len(), SPECIAL.len() + 40);
    for (i, &t) in back.time().iter().enumerate() {
        assert_eq!(t.to_bits(), (i as f64 * 0.012).to_bits());
    }
    for (k, &v) in SPECIAL.iter().enumerate() {
        let col = back
            .numbers(&format!("special.{k}"))
            .expect("special column");
        assert!(col.iter().all(|&x| same_bits(x, v)), "special.{k} = {v:?}");
    }
    for j in 0..40 {
        let col = back.numbers(&format!("random.{j}")).expect("random column");
        for (row, &x) in written.iter().zip(col) {
            assert!(
                same_bits(x, row[j]),
                "random.{j}: wrote {:?}, read {x:?}",
                row[j]
            );
        }
    }
    assert_eq!(
        back.column("random.0").map(|c| c.0.unit.as_str()),
        Some("m")
    );
}

#[test]
fn strings_are_quoted_and_read_back() {
    let dir = tempfile::tempdir().expect("tempdir");
    let nasty = [
        "plain",
        "comma, inside",
        "a \"quoted\" word",
        "two\nlines",
        "windows\r\nline",
        " leading space",
        "\"",
        "ünïcödé — ok",
        "",
    ];
    let mut schema = LogSchema::new();
    let x = schema.number("x", "m").expect("x");
    let state = schema.state("fsm.state").expect("state");
    let event = schema.event("event.speech").expect("event");
    let odd = schema.number("name, with \"comma\"", "").expect("odd name");
    let mut log = Logger::create(dir.path(), schema, json!({})).expect("create");
    for (i, s) in nasty.iter().enumerate() {
        log.set(x, i as f64);
        log.set(odd, -(i as f64));
        log.set_text(state, s);
        // An event on even steps only: odd rows must read back empty.
        if i % 2 == 0 {
            log.set_text(event, s);
        }
        log.record(i as f64).expect("record");
        // A state holds: the next row repeats it unless changed.
        log.record(i as f64 + 0.5).expect("record");
    }
    log.finish().expect("finish");

    let text = fs::read_to_string(dir.path().join(CSV_FILE)).expect("csv");
    assert!(text.starts_with("t,x,fsm.state,event.speech,\"name, with \"\"comma\"\"\"\n"));
    assert!(text.contains("\"comma, inside\""));
    assert!(text.contains("\"a \"\"quoted\"\" word\""));

    let back = LogReader::open(dir.path()).expect("read");
    let states = back.texts("fsm.state").expect("state column");
    let events = back.texts("event.speech").expect("event column");
    for (i, s) in nasty.iter().enumerate() {
        assert_eq!(states[2 * i], *s);
        assert_eq!(states[2 * i + 1], *s, "a state repeats");
        let expected = if i % 2 == 0 { *s } else { "" };
        assert_eq!(events[2 * i], expected);
        assert_eq!(events[2 * i + 1], "", "an event is cleared after its row");
    }
    assert_eq!(
        back.numbers("name, with \"comma\"").map(|v| v[4]),
        Some(-2.0)
    );
    let (info, _) = back.column("event.speech").expect("event info");
    assert_eq!(info.kind, ColumnKind::Event);
}

#[test]
fn identical_runs_write_identical_csv() {
    let a = tempfile::tempdir().expect("tempdir");
    let b = tempfile::tempdir().expect("tempdir");
    write_run(a.path());
    write_run(b.path());
    let csv_a = fs::read(a.path().join(CSV_FILE)).expect("csv a");
    let csv_b = fs::read(b.path().join(CSV_FILE)).expect("csv b");
    assert!(!csv_a.is_empty());
    assert_eq!(
        csv_a, csv_b,
        "log.csv must not depend on when it was written"
    );
}

#[test]
fn header_describes_columns_and_metadata() {
    let dir = tempfile::tempdir().expect("tempdir");
    write_run(dir.path());
    let header: serde_json::Value =
        serde_json::from_str(&fs::read_to_string(dir.path().join(HEADER_FILE)).expect("header"))
            .expect("json");
    assert_eq!(header["format"], "tact-log");
    assert_eq!(header["format_version"], 1);
    assert_eq!(header["csv"], "log.csv");
    assert_eq!(header["complete"], true);
    assert_eq!(header["rows"], 50);
    assert_eq!(header["metadata"]["seed"], 42);
    assert_eq!(header["metadata"]["joint_order"][2], "LShoulderPitch");
    let started = header["started_at"].as_str().expect("started_at");
    assert!(started.ends_with('Z') && started.len() == 20, "{started}");
    let columns = header["columns"].as_array().expect("columns");
    assert_eq!(
        columns[0],
        json!({"name": "t", "unit": "s", "kind": "number"})
    );
    assert_eq!(
        columns[7],
        json!({"name": "pepper.tau_d.HeadYaw", "unit": "N·m", "kind": "number"})
    );
    assert_eq!(columns[12]["kind"], "state");
    assert_eq!(columns[14]["kind"], "event");

    let back = LogReader::open(dir.path()).expect("read");
    assert_eq!(back.metadata().map(|m| m["seed"].clone()), Some(json!(42)));
    // The CSV path works as well as the directory, and finds the header beside it.
    let by_file = LogReader::open(dir.path().join(CSV_FILE)).expect("read csv");
    assert_eq!(by_file.columns(), back.columns());
}

#[test]
fn dropping_the_logger_flushes() {
    let dir = tempfile::tempdir().expect("tempdir");
    {
        let mut schema = LogSchema::new();
        let x = schema.number("x", "m").expect("x");
        let mut log = Logger::create(dir.path(), schema, json!({})).expect("create");
        for i in 0..1000 {
            log.set(x, i as f64);
            log.record(i as f64 * 0.001).expect("record");
        }
        // No finish(): an early return or a panic upstream drops the logger.
    }
    let back = LogReader::open(dir.path()).expect("read");
    assert_eq!(back.len(), 1000);
    assert_eq!(back.numbers("x").map(|v| v[999]), Some(999.0));
    let header = fs::read_to_string(dir.path().join(HEADER_FILE)).expect("header");
    assert!(header.contains("\"complete\": true"));
}

#[test]
fn select_by_name_and_glob() {
    let dir = tempfile::tempdir().expect("tempdir");
    write_run(dir.path());
    let log = LogReader::open(dir.path()).expect("read");
    let names = |idx: Vec<usize>| -> Vec<String> {
        idx.into_iter()
            .map(|i| log.columns()[i].name.clone())
            .collect()
    };
    assert_eq!(
        names(log.select("pepper.q.*").expect("glob")),
        [
            "pepper.q.HeadYaw",
            "pepper.q.HeadPitch",
            "pepper.q.LShoulderPitch"
        ]
    );
    assert_eq!(names(log.select("*.HeadYaw").expect("glob")).len(), 3);
    assert_eq!(
        names(log.select("task.posture.error.1").expect("exact")),
        ["task.posture.error.1"]
    );
    match log.select("pepper.q.HeadYow") {
        Err(LogError::UnknownSignal { close, .. }) => {
            assert_eq!(close.first().map(String::as_str), Some("pepper.q.HeadYaw"))
        }
        other => panic!("expected UnknownSignal, got {other:?}"),
    }
    let message = log.select("pepper.qd.*").expect_err("no match").to_string();
    assert!(message.contains("pepper.q_d.*"), "{message}");
}

#[test]
fn schema_and_record_errors() {
    let mut schema = LogSchema::new();
    let v = schema.indexed("v", 3, "").expect("v");
    assert!(matches!(
        schema.number("v.0", ""),
        Err(LogError::DuplicateName(_))
    ));
    for bad in ["", "t", "a*b", "two\nlines", " padded"] {
        assert!(
            matches!(schema.number(bad, ""), Err(LogError::InvalidName { .. })),
            "{bad:?}"
        );
    }
    let dir = tempfile::tempdir().expect("tempdir");
    let mut log = Logger::create(dir.path(), schema, json!({})).expect("create");
    assert!(matches!(
        log.set_range(v, &[1.0]),
        Err(LogError::Length { .. })
    ));
    assert!(matches!(
        log.record_values(0.0, &[1.0, 2.0]),
        Err(LogError::Length { .. })
    ));
    log.record_values(1.0, &[1.0, 2.0, 3.0]).expect("record");
    assert!(matches!(log.record(0.5), Err(LogError::BadTime { .. })));
    assert!(matches!(
        log.record(f64::NAN),
        Err(LogError::BadTime { .. })
    ));
    log.record(1.0).expect("equal times are allowed");
    assert_eq!(log.rows(), 2);
}

#[test]
fn reads_foreign_and_truncated_csv() {
    let dir = tempfile::tempdir().expect("tempdir");
    // A CSV from another tool: no header.json, CRLF, a text column, a blank cell.
    let path = dir.path().join("other.csv");
    fs::write(
        &path,
        "time,force,phase\r\n0,1.5,idle\r\n0.5,,\"contact, left\"\r\n1,2e-3,idle\r\n1.5,3",
    )
    .expect("write");
    let log = LogReader::open(&path).expect("read");
    assert_eq!(log.time_name(), "time");
    // The last row is short (a run killed mid-write) and is dropped.
    assert_eq!(log.time(), &[0.0, 0.5, 1.0]);
    let force = log.numbers("force").expect("numeric");
    assert!(force[1].is_nan() && force[2] == 2e-3);
    assert_eq!(
        log.column("phase").map(|c| c.1.clone()),
        Some(ColumnData::Text(vec![
            "idle".into(),
            "contact, left".into(),
            "idle".into()
        ]))
    );

    // A short row followed by more rows is a broken file, reported with its line.
    fs::write(&path, "t,x\n0,1\n1\n2,3\n").expect("write");
    let err = LogReader::open(&path).expect_err("broken").to_string();
    assert!(err.contains("line 3"), "{err}");
    // The time column must be numeric; without a header another column may be text.
    fs::write(&path, "t,x\nzero,1\n").expect("write");
    assert!(LogReader::open(&path).is_err());
    fs::write(&path, "t,x\n0,abc\n").expect("write");
    assert_eq!(
        LogReader::open(&path).expect("text column").texts("x"),
        Some(&["abc".to_string()][..])
    );
    assert!(LogReader::open(dir.path().join("missing")).is_err());
}

// ---- The run log (`RunLogger` through `Session`): nothing lost, one writer. ----

mod common;

use tact_framework::runner::{Session, SessionError, SessionOptions};

/// A two-joint pendulum with joint limits and a posture task on kinematic feedback, no FSM.
const PENDULUM: &str = r#"
[controller]
dt = 0.012
interface = "kinematic"

[[robots]]
name = "arm"
urdf = "pendulum.urdf"

[[constraints]]
name = "limits"
type = "joint_limits"
robot = "arm"

[[tasks]]
name = "arm_posture"
type = "posture"
robot = "arm"
stiffness = 5.0
"#;

/// The pendulum manifest in `dir`, opened to run 3 s logging into `log`.
fn stand(dir: &Path, log: &Path, force: bool) -> Result<Session, SessionError> {
    let urdf = common::pendulum_urdf(&[1.0, 0.5], &[0.5, 0.4], &[0.25, 0.2], &[0.01, 0.005]);
    fs::write(dir.join("pendulum.urdf"), urdf).expect("write the URDF");
    let m = dir.join("stand.toml");
    fs::write(&m, PENDULUM).expect("write the manifest");
    let options = SessionOptions {
        duration: Some(3.0),
        log: Some(log.to_path_buf()),
        force,
        ..SessionOptions::default()
    };
    Session::open(&m, &options)
}

/// The times of the complete rows of `log.csv` as on disk now, and whether the file ends
/// with a line end (no partial row).
fn times_on_disk(log: &Path) -> (Vec<f64>, bool) {
    let text = fs::read_to_string(log.join(CSV_FILE)).expect("log.csv");
    let whole = text.ends_with('\n');
    let times = text
        .lines()
        .skip(1)
        .map(|l| l.split(',').next().unwrap().parse().expect("a time"))
        .collect();
    (times, whole)
}

#[test]
fn at_most_half_a_second_of_rows_is_only_in_memory() {
    // A SIGKILL loses what is not on disk: at every moment of the run, the file must hold
    // every row up to 0.5 s before the time reached, and end with a whole row. Before,
    // a 256 KiB buffer held ~1.5 s of rows and was written out wherever it filled.
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("log");
    let mut s = stand(dir.path(), &log, false).unwrap();
    while s.runner.cycle().unwrap() {
        let reached = s.runner.controller.time;
        let (times, whole) = times_on_disk(&log);
        assert!(whole, "t = {reached}: log.csv ends inside a row");
        let on_disk = times.last().copied().unwrap_or(0.0);
        assert!(
            reached - on_disk <= 0.5,
            "t = {reached}: the file stops at {on_disk}"
        );
    }
}

#[test]
fn a_log_directory_has_one_writer_and_is_not_overwritten_by_default() {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("log");
    let first = stand(dir.path(), &log, false).unwrap();
    // While the first run holds the directory, a second is refused, even with force,
    // and before it touches any file.
    let before = fs::read(log.join(CSV_FILE)).unwrap();
    for force in [false, true] {
        match stand(dir.path(), &log, force) {
            Err(SessionError::Log(e @ LogError::Locked { .. })) => {
                let msg = e.to_string();
                assert!(msg.contains("in use by another run"), "{msg}");
                assert!(
                    msg.contains(&format!("(process {})", std::process::id())),
                    "{msg}"
                );
            }
            Err(e) => panic!("force = {force}: not refused as locked: {e}"),
            Ok(_) => panic!("force = {force}: a second writer was let in"),
        }
    }
    assert_eq!(fs::read(log.join(CSV_FILE)).unwrap(), before);
    drop(first);
    // Once it has ended, the log is kept unless overwriting is asked for.
    match stand(dir.path(), &log, false) {
        Err(SessionError::Log(e @ LogError::Exists { .. })) => {
            let msg = e.to_string();
            assert!(msg.contains("already holds a log (log.csv)"), "{msg}");
            assert!(msg.contains("--force"), "{msg}");
        }
        Err(e) => panic!("not refused as existing: {e}"),
        Ok(_) => panic!("an existing log was overwritten"),
    }
    // A stale failure dump goes with the overwritten log.
    fs::write(log.join("qp_failure.json"), "{}").unwrap();
    let mut s = stand(dir.path(), &log, true).expect("force overwrites");
    assert!(!log.join("qp_failure.json").exists());
    s.runner.cycle().unwrap();
    s.runner.finish_log().unwrap();
    assert_eq!(LogReader::open(&log).unwrap().len(), 1);
}

#[cfg(target_os = "linux")]
#[test]
fn a_full_disk_is_an_error_naming_the_file() {
    // /dev/full fails every write with ENOSPC, as a full disk does.
    let dir = tempfile::tempdir().expect("tempdir");
    std::os::unix::fs::symlink("/dev/full", dir.path().join(CSV_FILE)).unwrap();
    let mut schema = LogSchema::new();
    schema.number("x", "m").unwrap();
    let err = Logger::create(dir.path(), schema, json!({}))
        .expect_err("writing the header row fails")
        .to_string();
    assert!(
        err.contains("log.csv") && err.contains("No space left on device"),
        "{err}"
    );
}
