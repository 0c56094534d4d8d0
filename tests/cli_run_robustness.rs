//! `tact run` loses nothing and crashes on nothing: SIGTERM, SIGKILL, a second run into
//! the same log, an existing log, a full disk, and a closed pipe.

use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};
use tact_framework::log::LogReader;

fn tact() -> Command {
    Command::new(env!("CARGO_BIN_EXE_tact"))
}

/// Pepper standing with a posture task on kinematic feedback and no FSM, for 1000 s of
/// controller time: a run that only a signal ends within a test.
const STAND: &str = r#"
[controller]
dt = 0.012
duration = 1000.0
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
"#;

fn manifest(dir: &Path, extra: &str) -> PathBuf {
    let p = dir.join("stand.toml");
    std::fs::write(&p, format!("{STAND}{extra}")).unwrap();
    p
}

/// A background `tact run`, killed if the test fails before it ends.
struct Run(Option<Child>);

impl Run {
    fn child(&mut self) -> &mut Child {
        self.0.as_mut().expect("running")
    }

    fn output(mut self) -> std::process::Output {
        self.0.take().expect("running").wait_with_output().unwrap()
    }
}

impl Drop for Run {
    fn drop(&mut self) {
        if let Some(mut c) = self.0.take() {
            let _ = c.kill();
            let _ = c.wait();
        }
    }
}

/// `tact run --quiet --json --log LOG M` in the background, its output piped.
fn spawn_run(m: &Path, log: &Path, extra: &[&str]) -> Run {
    let child = tact()
        .args(["run", "--quiet", "--json", "--log"])
        .arg(log)
        .args(extra)
        .arg(m)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    Run(Some(child))
}

/// Data rows of `log.csv` on disk now (the header row is written at once).
fn rows_on_disk(log: &Path) -> usize {
    std::fs::read(log.join("log.csv"))
        .map(|b| b.iter().filter(|&&c| c == b'\n').count().saturating_sub(1))
        .unwrap_or(0)
}

/// Waits until the run has flushed rows (so it is inside its control loop, with the
/// signal handler installed); panics after 120 s.
fn wait_for_rows(run: &mut Run, log: &Path) {
    let child = run.child();
    let start = Instant::now();
    while rows_on_disk(log) == 0 {
        if let Some(status) = child.try_wait().unwrap() {
            let mut err = String::new();
            child
                .stderr
                .take()
                .unwrap()
                .read_to_string(&mut err)
                .unwrap();
            panic!("tact run ended early ({status}): {err}");
        }
        assert!(
            start.elapsed() < Duration::from_secs(120),
            "no rows after 120 s"
        );
        std::thread::sleep(Duration::from_millis(5));
    }
}

fn signal(run: &mut Run, name: &str) {
    let child = run.child();
    let status = Command::new("kill")
        .arg(format!("-{name}"))
        .arg(child.id().to_string())
        .status()
        .unwrap();
    assert!(status.success(), "kill -{name}");
}

/// The whole of `log.csv`: it ends with a line end, and every row has the header row's
/// number of fields (every row is whole, none was tolerated as a killed run's last).
fn assert_whole_rows(log: &Path) -> LogReader {
    let text = std::fs::read_to_string(log.join("log.csv")).unwrap();
    assert!(text.ends_with('\n'), "log.csv ends inside a row");
    let reader = LogReader::open(log).expect("log.csv parses");
    let lines = text.matches('\n').count();
    assert_eq!(
        reader.len() + 1,
        lines,
        "a row of another width was dropped"
    );
    reader
}

#[test]
fn sigterm_stops_the_run_with_status_130_a_summary_and_a_complete_log() {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("log");
    let m = manifest(dir.path(), "");
    let mut child = spawn_run(&m, &log, &[]);
    wait_for_rows(&mut child, &log);
    signal(&mut child, "TERM");
    let out = child.output();
    let stderr = String::from_utf8_lossy(&out.stderr);
    // Before: SIGTERM killed tact at once (no summary, header incomplete); Ctrl-C exited 0.
    assert_eq!(out.status.code(), Some(130), "{}: {stderr}", out.status);
    let summary: serde_json::Value = serde_json::from_slice(&out.stdout).expect("the summary");
    assert_eq!(summary["ending"], "interrupted");
    let reader = assert_whole_rows(&log);
    let header = reader.header().unwrap();
    assert_eq!(header["complete"], true);
    // Every step is logged: as many rows as steps, the last at the time reached.
    assert_eq!(header["rows"], summary["steps"]);
    assert_eq!(reader.len() as u64, summary["steps"].as_u64().unwrap());
    assert_eq!(
        reader.time().last().copied(),
        summary["time"].as_f64(),
        "the last row is not at the summary's time"
    );
}

#[test]
fn sigkill_leaves_a_log_of_whole_rows() {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("log");
    let m = manifest(dir.path(), "");
    let mut child = spawn_run(&m, &log, &[]);
    wait_for_rows(&mut child, &log);
    // Let it write a few more flushes, then kill it wherever it is.
    let seen = rows_on_disk(&log);
    let start = Instant::now();
    while rows_on_disk(&log) < seen + 100 && start.elapsed() < Duration::from_secs(60) {
        std::thread::sleep(Duration::from_millis(3));
    }
    let seen_before_kill = rows_on_disk(&log);
    signal(&mut child, "KILL");
    child.child().wait().unwrap();
    let reader = assert_whole_rows(&log);
    assert!(
        reader.len() >= seen_before_kill,
        "rows already on disk were lost"
    );
    // The rows are consecutive steps of 12 ms from the first.
    for (k, &t) in reader.time().iter().enumerate() {
        assert_eq!(t, (k + 1) as f64 * 0.012, "row {k}");
    }
    // Flushes come every 41 steps (the largest count under 0.5 s at 12 ms), so the file
    // stops at a multiple of 41 rows: what a kill loses is at most 41 × 12 ms = 0.492 s.
    assert_eq!(reader.len() % 41, 0, "{} rows", reader.len());
    assert_eq!(reader.header().unwrap()["complete"], false);
}

#[test]
fn a_second_run_into_a_busy_log_directory_is_refused_at_once() {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("log");
    let m = manifest(dir.path(), "");
    let mut first = spawn_run(&m, &log, &[]);
    wait_for_rows(&mut first, &log);
    // Before: the second run truncated log.csv and both appended rows, interleaved.
    let start = Instant::now();
    let second = tact()
        .args(["run", "--quiet", "--force", "--duration", "1", "--log"])
        .arg(&log)
        .arg(&m)
        .output()
        .unwrap();
    let waited = start.elapsed();
    let err = String::from_utf8_lossy(&second.stderr);
    assert_eq!(second.status.code(), Some(1), "{err}");
    assert!(
        err.contains("is in use by another run")
            && err.contains(&format!("(process {})", first.child().id())),
        "{err}"
    );
    // At once: a 1 s run takes 84 steps, the refusal none; 60 s only guards a slow box.
    assert!(waited < Duration::from_secs(60));
    signal(&mut first, "TERM");
    let out = first.output();
    assert_eq!(out.status.code(), Some(130));
    let summary: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let reader = assert_whole_rows(&log);
    assert_eq!(reader.len() as u64, summary["steps"].as_u64().unwrap());
}

#[test]
fn an_existing_log_is_kept_unless_force() {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("log");
    let m = manifest(dir.path(), "");
    let run = |extra: &[&str]| {
        tact()
            .args(["run", "--quiet", "--duration", "0.12", "--log"])
            .arg(&log)
            .args(extra)
            .arg(&m)
            .output()
            .unwrap()
    };
    assert!(run(&[]).status.success());
    let first = std::fs::read(log.join("log.csv")).unwrap();
    let out = run(&[]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(
        err.contains("already holds a log (log.csv)") && err.contains("--force"),
        "{err}"
    );
    assert_eq!(std::fs::read(log.join("log.csv")).unwrap(), first);
    let out = run(&["--force", "--seed", "3"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // 0.12 s at 12 ms: 10 rows.
    assert_eq!(LogReader::open(&log).unwrap().len(), 10);
}

#[cfg(target_os = "linux")]
#[test]
fn a_full_disk_stops_the_run_with_an_error_not_a_panic() {
    // log.csv is /dev/full, where every write fails with ENOSPC. Without `[log]` prefixes
    // the CSV is created (and its header row written) when the run opens; with them, at
    // the first step, inside the control loop.
    for (extra, when) in [
        ("", "at open"),
        (
            "\n[log]\ndatastore_prefixes = [\"pepper.\"]\n",
            "in the loop",
        ),
    ] {
        let dir = tempfile::tempdir().unwrap();
        let log = dir.path().join("log");
        std::fs::create_dir(&log).unwrap();
        std::os::unix::fs::symlink("/dev/full", log.join("log.csv")).unwrap();
        let m = manifest(dir.path(), extra);
        let out = tact()
            .args(["run", "--quiet", "--force", "--duration", "1", "--log"])
            .arg(&log)
            .arg(&m)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{when}: {err}");
        assert!(
            err.contains("log: ") && err.contains("log.csv: No space left on device"),
            "{when}: {err}"
        );
        assert!(!err.contains("panicked"), "{when}: {err}");
    }
}

#[cfg(unix)]
#[test]
fn writing_into_a_closed_pipe_exits_quietly() {
    use std::os::unix::process::ExitStatusExt;
    // The reader is gone before tact writes its first line (`tact model info nao | head
    // -0`). Before: "failed printing to stdout: Broken pipe" panic, status 101.
    let mut child = tact()
        .args(["model", "info", "nao"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!err.contains("panicked"), "{err}");
    // Killed by SIGPIPE (13), as any Unix filter is, or a clean exit.
    assert!(
        out.status.success() || out.status.signal() == Some(13),
        "{}: {err}",
        out.status
    );
    assert!(err.is_empty(), "{err}");
}
