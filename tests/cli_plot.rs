//! End-to-end tests of `tact plot`: a log written with the framework `Logger` is drawn by
//! the built binary, and the PNG is decoded and checked (size, colours of the lines).

use serde_json::json;
use std::f64::consts::PI;
use std::fs::File;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use tact_framework::log::{LogSchema, Logger};

/// The first two colours of the plot palette (matplotlib tab10 blue and orange).
const BLUE: [u8; 3] = [0x1f, 0x77, 0xb4];
const ORANGE: [u8; 3] = [0xff, 0x7f, 0x0e];

/// Writes a 5 s log of a Pepper-like run at 12 ms: three joints (q, q_d in rad), their
/// torques (N·m), a task error, the FSM state and two speech events.
fn write_log(dir: &Path) {
    let joints = ["HeadYaw", "HeadPitch", "LShoulderPitch"];
    let mut schema = LogSchema::new();
    let q = schema.numbers("pepper.q", &joints, "rad").expect("q");
    let q_d = schema.numbers("pepper.q_d", &joints, "rad").expect("q_d");
    let tau = schema.numbers("pepper.tau_d", &joints, "N·m").expect("tau");
    let err = schema.indexed("task.posture.error", 1, "rad").expect("err");
    let solve = schema.number("timing.solve_us", "µs").expect("timing");
    let state = schema.state("fsm.state").expect("state");
    let speech = schema.event("event.speech").expect("speech");
    let meta = json!({"robots": ["pepper"], "joint_order": joints, "seed": 1});
    let mut log = Logger::create(dir, schema, meta).expect("create log");
    for step in 0..=416 {
        let t = step as f64 * 0.012;
        let target = [
            0.3 * (t * 1.3).sin(),
            0.2 * (t * 0.7).cos(),
            -0.5 + 0.4 * t / 5.0,
        ];
        let actual: Vec<f64> = target
            .iter()
            .enumerate()
            .map(|(i, x)| x - 0.05 * (-(t * (i + 1) as f64)).exp())
            .collect();
        let torque: Vec<f64> = actual
            .iter()
            .map(|x| 2.0 * x + 0.3 * (2.0 * PI * t).sin())
            .collect();
        log.set_range(q_d, &target).expect("q_d row");
        log.set_range(q, &actual).expect("q row");
        log.set_range(tau, &torque).expect("tau row");
        log.set_range(err, &[actual[0] - target[0]])
            .expect("err row");
        log.set(solve, 80.0 + (step % 7) as f64);
        let phase = match t {
            t if t < 1.5 => "NavigateToHuman",
            t if t < 3.2 => "Touch",
            _ => "Release, wave",
        };
        log.set_text(state, phase);
        if step == 100 || step == 300 {
            log.set_text(speech, if step == 100 { "Hello!" } else { "Thank you" });
        }
        log.record(t).expect("record");
    }
    log.finish().expect("finish");
}

fn tact(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_tact"))
        .args(args)
        .output()
        .expect("the tact binary runs")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Runs `tact plot` with `args`, which must succeed.
fn plot_ok(args: &[&str]) {
    let mut all = vec!["plot"];
    all.extend_from_slice(args);
    let o = tact(&all);
    assert!(o.status.success(), "tact {all:?} failed: {}", stderr(&o));
}

/// Runs `tact plot` with `args`, which must fail; returns stderr.
fn plot_err(args: &[&str]) -> String {
    let mut all = vec!["plot"];
    all.extend_from_slice(args);
    let o = tact(&all);
    assert!(!o.status.success(), "tact {all:?} should fail");
    assert_eq!(o.status.code(), Some(1));
    let err = stderr(&o);
    assert!(err.starts_with("error: "), "{err}");
    err
}

/// Width and height from the IHDR chunk, read straight from the file bytes.
fn ihdr_size(path: &Path) -> (u32, u32) {
    let bytes = std::fs::read(path).expect("png bytes");
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "PNG signature");
    assert_eq!(&bytes[12..16], b"IHDR", "IHDR is the first chunk");
    let be =
        |at: usize| u32::from_be_bytes([bytes[at], bytes[at + 1], bytes[at + 2], bytes[at + 3]]);
    (be(16), be(20))
}

/// The decoded RGB pixels.
fn pixels(path: &Path) -> Vec<[u8; 3]> {
    let decoder = png::Decoder::new(File::open(path).expect("open png"));
    let mut reader = decoder.read_info().expect("png header");
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).expect("png frame");
    let channels = info.color_type.samples();
    assert!(
        channels >= 3,
        "colour image expected, got {:?}",
        info.color_type
    );
    buf[..info.buffer_size()]
        .chunks(channels)
        .map(|p| [p[0], p[1], p[2]])
        .collect()
}

fn count(px: &[[u8; 3]], color: [u8; 3]) -> usize {
    px.iter().filter(|&&p| p == color).count()
}

fn distinct(px: &[[u8; 3]]) -> usize {
    let mut all: Vec<[u8; 3]> = px.to_vec();
    all.sort_unstable();
    all.dedup();
    all.len()
}

struct Fixture {
    _dir: tempfile::TempDir,
    log: PathBuf,
    out: PathBuf,
}

fn fixture() -> Fixture {
    let dir = tempfile::tempdir().expect("tempdir");
    let log = dir.path().join("run");
    write_log(&log);
    let out = dir.path().join("figs");
    std::fs::create_dir(&out).expect("figs dir");
    Fixture {
        _dir: dir,
        log,
        out,
    }
}

impl Fixture {
    fn log(&self) -> &str {
        self.log.to_str().expect("utf-8 path")
    }

    fn fig(&self, name: &str) -> PathBuf {
        self.out.join(name)
    }
}

#[test]
fn draws_a_png_of_the_requested_size_with_the_lines() {
    let f = fixture();
    let fig = f.fig("q.png");
    let fig_s = fig.to_str().expect("utf-8");
    plot_ok(&[
        f.log(),
        "--signal",
        "pepper.q.*",
        "--out",
        fig_s,
        "--width",
        "900",
        "--height",
        "500",
    ]);
    assert_eq!(ihdr_size(&fig), (900, 500));
    let px = pixels(&fig);
    assert_eq!(px.len(), 900 * 500);
    // Axes, anti-aliased text and three coloured lines: far more than a blank image.
    assert!(distinct(&px) > 50, "{} colours", distinct(&px));
    assert!(count(&px, BLUE) > 500, "first series drawn");
    assert!(count(&px, ORANGE) > 500, "second series drawn");
    let white = count(&px, [255, 255, 255]);
    assert!(
        white > px.len() / 2 && white < px.len(),
        "mostly white background"
    );

    // One series draws fewer coloured pixels than three.
    let one = f.fig("one.png");
    plot_ok(&[
        f.log(),
        "--signal",
        "pepper.q.HeadYaw",
        "--out",
        one.to_str().expect("utf-8"),
        "--width",
        "900",
        "--height",
        "500",
    ]);
    let px1 = pixels(&one);
    assert!(count(&px1, BLUE) > 500);
    assert_eq!(count(&px1, ORANGE), 0, "no second series");
}

#[test]
fn events_crop_title_and_mixed_units() {
    let f = fixture();
    let fig = f.fig("events.png");
    let fig_s = fig.to_str().expect("utf-8");
    plot_ok(&[
        f.log(),
        "-s",
        "pepper.q.HeadYaw",
        "-s",
        "pepper.q_d.HeadYaw",
        "-s",
        "pepper.tau_d.HeadYaw",
        "--events",
        "fsm.state",
        "--events",
        "event.speech",
        "--from",
        "0.5",
        "--to",
        "4.5",
        "--title",
        "Touch experiment",
        "--out",
        fig_s,
    ]);
    assert_eq!(ihdr_size(&fig), (1200, 700), "default size");
    let with_events = pixels(&fig);

    let plain = f.fig("plain.png");
    plot_ok(&[
        f.log(),
        "-s",
        "pepper.q.HeadYaw",
        "-s",
        "pepper.q_d.HeadYaw",
        "-s",
        "pepper.tau_d.HeadYaw",
        "--from",
        "0.5",
        "--to",
        "4.5",
        "--title",
        "Touch experiment",
        "--out",
        plain.to_str().expect("utf-8"),
    ]);
    let without = pixels(&plain);
    // The shaded spans replace much of the white background.
    assert!(
        count(&with_events, [255, 255, 255]) + 100_000 < count(&without, [255, 255, 255]),
        "spans are drawn"
    );

    // Keep a sample figure for people to look at.
    let sample = Path::new(env!("CARGO_TARGET_TMPDIR")).join("cli_plot_sample.png");
    std::fs::copy(&fig, &sample).expect("copy sample");
}

#[test]
fn reads_the_csv_path_and_lists_columns() {
    let f = fixture();
    let csv = f.log.join("log.csv");
    let fig = f.fig("csv.png");
    plot_ok(&[
        csv.to_str().expect("utf-8"),
        "-s",
        "timing.solve_us",
        "--ylabel",
        "solve time (µs)",
        "-o",
        fig.to_str().expect("utf-8"),
        "--width",
        "400",
        "--height",
        "300",
    ]);
    assert_eq!(ihdr_size(&fig), (400, 300));

    let o = tact(&["plot", f.log(), "--list"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let listing = String::from_utf8_lossy(&o.stdout);
    assert!(
        listing.contains("pepper.tau_d.HeadYaw\tnumber [N·m]"),
        "{listing}"
    );
    assert!(listing.contains("fsm.state\tstate"), "{listing}");
    assert!(listing.contains("417 rows"), "{listing}");
}

#[test]
fn clear_errors() {
    let f = fixture();
    let fig = f.fig("x.png");
    let fig_s = fig.to_str().expect("utf-8");

    let err = plot_err(&[f.log(), "--signal", "pepper.q.HeadYow", "--out", fig_s]);
    assert!(
        err.contains("no signal matches \"pepper.q.HeadYow\""),
        "{err}"
    );
    assert!(err.contains("did you mean pepper.q.HeadYaw"), "{err}");
    let err = plot_err(&[f.log(), "--signal", "pepper.qd.*", "--out", fig_s]);
    assert!(err.contains("pepper.q_d.*"), "{err}");

    let err = plot_err(&[
        f.log(),
        "--signal",
        "pepper.q.*",
        "--from",
        "10",
        "--to",
        "20",
        "--out",
        fig_s,
    ]);
    assert!(err.contains("empty time range"), "{err}");
    assert!(err.contains("the log covers 0 s to 4.99"), "{err}");
    let err = plot_err(&[
        f.log(),
        "--signal",
        "pepper.q.*",
        "--from",
        "3",
        "--to",
        "2",
        "--out",
        fig_s,
    ]);
    assert!(err.contains("empty time range"), "{err}");

    let missing_dir = f.out.join("no/such/dir/fig.png");
    let err = plot_err(&[
        f.log(),
        "--signal",
        "pepper.q.*",
        "--out",
        missing_dir.to_str().expect("utf-8"),
    ]);
    assert!(err.contains("does not exist"), "{err}");
    let err = plot_err(&[
        f.log(),
        "--signal",
        "pepper.q.*",
        "--out",
        f.out.join("fig.jpg").to_str().expect("utf-8"),
    ]);
    assert!(err.contains("only PNG"), "{err}");

    let err = plot_err(&[f.log(), "--signal", "fsm.state", "--out", fig_s]);
    assert!(err.contains("--events"), "{err}");
    let err = plot_err(&[
        f.log(),
        "--signal",
        "pepper.q.*",
        "--events",
        "pepper.q.HeadYaw",
        "--out",
        fig_s,
    ]);
    assert!(err.contains("--signal"), "{err}");
    let err = plot_err(&["/no/such/log", "--signal", "x", "--out", fig_s]);
    assert!(err.contains("cannot read log"), "{err}");
    let err = plot_err(&[
        f.log(),
        "--signal",
        "pepper.q.*",
        "--out",
        fig_s,
        "--width",
        "10",
    ]);
    assert!(err.contains("--width"), "{err}");
    assert!(!fig.exists(), "no figure is written on error");
}

// ---------------------------------------------------------------------------------------
// `--figure` presets.

/// The threshold colour (tab10 red) of the ±δ lines.
const RED: [u8; 3] = [0xd6, 0x27, 0x28];

/// The manifest saved in the header of the figure logs: a contact observer with threshold
/// `threshold` (a TOML key = value), a PBVS task and a scripted touch.
fn figure_manifest(threshold: &str) -> String {
    format!(
        r#"[[robots]]
name = "pepper"
module = "pepper"

[[tasks]]
name = "pepper_posture"
type = "posture"
robot = "pepper"

[[tasks]]
name = "nav"
type = "pbvs"
robot = "pepper"
frame = "base_link"

[[observers]]
name = "contact"
type = "ContactObserver"
robot = "pepper"
{threshold}

[[simulation.touches]]
robot = "pepper"
frame = "l_wrist"
force = [0.0, 0.0, -6.0]
start = 1.0
duration = 1.0
"#
    )
}

/// A 3 s log at 12 ms with what the presets read: one joint's q_d/q, the contact observer's
/// ε, ε_exp and residual of two joints (residuals ±6° so the threshold lines sit inside the
/// data range), a PBVS error with z and rx, ry masked to zero, the head-to-tablet angle and
/// the FSM state. `skip` leaves one column out.
fn write_figure_log(dir: &Path, threshold: &str, skip: Option<&str>) {
    let mut schema = LogSchema::new();
    let mut names: Vec<String> = vec![
        "pepper.q_d.LShoulderPitch".into(),
        "pepper.q.LShoulderPitch".into(),
    ];
    for j in ["LShoulderPitch", "LElbowRoll"] {
        for what in ["error", "expected", "residual"] {
            names.push(format!("contact.pepper.{j}.{what}"));
        }
    }
    names.extend((0..6).map(|i| format!("task.nav.error.{i}")));
    names.push("intent.head_to_tablet_angle".into());
    names.retain(|n| Some(n.as_str()) != skip);
    let ids: Vec<_> = names
        .iter()
        .map(|n| schema.number(n, "").expect("column"))
        .collect();
    let state = schema.state("fsm.state").expect("state");
    let meta = json!({
        "manifest": figure_manifest(threshold),
        "robots": [{"name": "pepper"}],
    });
    let mut log = Logger::create(dir, schema, meta).expect("create log");
    let six = 6f64.to_radians();
    for step in 0..=250 {
        let t = step as f64 * 0.012;
        for (name, &id) in names.iter().zip(&ids) {
            let v = match name.as_str() {
                n if n.ends_with("q_d.LShoulderPitch") => 0.5 * (t * 2.0).sin(),
                n if n.ends_with("q.LShoulderPitch") => 0.5 * (t * 2.0 - 0.1).sin(),
                n if n.ends_with(".error") => 0.05 * (t * 2.0).cos(),
                n if n.ends_with(".expected") => 0.045 * (t * 2.0).cos(),
                n if n.contains("LShoulderPitch.residual") => six * (t * 3.0).sin(),
                n if n.ends_with(".residual") => -six * (t * 3.0).cos(),
                "task.nav.error.0" => -1.0 + t / 3.0,
                "task.nav.error.1" => 0.4 * (-t).exp(),
                "task.nav.error.5" => 0.3 * (t * 1.5).cos(),
                n if n.starts_with("task.nav.error.") => 0.0,
                _ => 0.6 * (-t).exp(),
            };
            log.set(id, v);
        }
        log.set_text(state, if t < 1.2 { "Navigate" } else { "Engage" });
        log.record(t).expect("record");
    }
    log.finish().expect("finish");
}

/// The mean pixel row of each horizontal band of rows holding more than 100 `color`
/// pixels (the dashed threshold lines), top to bottom.
fn line_rows(px: &[[u8; 3]], width: usize, color: [u8; 3]) -> Vec<f64> {
    let rows: Vec<usize> = px
        .chunks(width)
        .enumerate()
        .filter(|(_, row)| count(row, color) > 100)
        .map(|(i, _)| i)
        .collect();
    let mut bands: Vec<Vec<usize>> = Vec::new();
    for r in rows {
        match bands.last_mut() {
            Some(b) if r - b[b.len() - 1] <= 3 => b.push(r),
            _ => bands.push(vec![r]),
        }
    }
    bands
        .iter()
        .map(|b| b.iter().sum::<usize>() as f64 / b.len() as f64)
        .collect()
}

#[test]
fn figure_presets_draw_pngs() {
    let dir = tempfile::tempdir().expect("tempdir");
    let log = dir.path().join("run");
    write_figure_log(&log, "threshold_deg = 2.0", None);
    let log_s = log.to_str().expect("utf-8");
    let fig = |name: &str| dir.path().join(name);
    // (arguments, file, expected size, whether ±δ lines are drawn): stacked panels default
    // to 250 px each, at least 700.
    type Case<'a> = (Vec<&'a str>, &'a str, (u32, u32), bool);
    let cases: Vec<Case> = vec![
        (
            vec!["--figure", "contact", "--joint", "LShoulderPitch"],
            "contact.png",
            (1200, 750),
            true,
        ),
        (vec!["--figure", "pbvs"], "pbvs.png", (1200, 700), false),
        (
            vec!["--figure", "pbvs", "--task", "nav", "--height", "600"],
            "pbvs2.png",
            (1200, 600),
            false,
        ),
        (
            vec!["--figure", "tablet-angle", "--width", "800"],
            "tablet.png",
            (800, 700),
            false,
        ),
        (
            vec!["--figure", "contact-residuals"],
            "res.png",
            (1200, 700),
            true,
        ),
        (
            vec![
                "--figure",
                "contact-residuals",
                "-j",
                "LElbowRoll",
                "--robot",
                "pepper",
                "--from",
                "0.5",
            ],
            "res1.png",
            (1200, 700),
            true,
        ),
    ];
    for (args, name, size, red) in cases {
        let out = fig(name);
        let mut all = vec![log_s];
        all.extend(args.iter().copied());
        all.extend(["-o", out.to_str().expect("utf-8")]);
        plot_ok(&all);
        assert_eq!(ihdr_size(&out), size, "{args:?}");
        let px = pixels(&out);
        assert!(distinct(&px) > 50, "{args:?}: {} colours", distinct(&px));
        assert!(count(&px, BLUE) > 300, "{args:?}: first line drawn");
        // Only the contact figures have the ±δ lines; no data line is ever red.
        assert_eq!(count(&px, RED) > 300, red, "{args:?}: threshold lines");
    }
    // Figures with several panels keep a figure for people to look at.
    let sample = Path::new(env!("CARGO_TARGET_TMPDIR")).join("cli_plot_contact_figure.png");
    std::fs::copy(fig("contact.png"), &sample).expect("copy sample");
}

#[test]
fn contact_threshold_comes_from_the_manifest() {
    // Residuals span ±6°, so the axis is the same in every figure and the distance between
    // the two dashed ±δ lines is proportional to δ: 2° (threshold_deg), 4° (threshold in
    // rad) and the observer's default 2.5° (no key).
    let dir = tempfile::tempdir().expect("tempdir");
    let mut gaps = Vec::new();
    for (k, threshold) in [
        "threshold_deg = 2.0",
        &format!("threshold = {}", 4f64.to_radians()),
        "",
    ]
    .iter()
    .enumerate()
    {
        let log = dir.path().join(format!("run{k}"));
        write_figure_log(&log, threshold, None);
        let out = dir.path().join(format!("res{k}.png"));
        plot_ok(&[
            log.to_str().expect("utf-8"),
            "--figure",
            "contact-residuals",
            "--joint",
            "LShoulderPitch",
            "-o",
            out.to_str().expect("utf-8"),
            "--width",
            "1000",
            "--height",
            "600",
        ]);
        let rows = line_rows(&pixels(&out), 1000, RED);
        assert_eq!(rows.len(), 2, "two threshold lines: {rows:?}");
        gaps.push(rows[1] - rows[0]);
    }
    // Within a pixel or two of rounding on gaps of ~150–300 px.
    assert!((gaps[1] / gaps[0] - 2.0).abs() < 0.03, "{gaps:?}");
    assert!((gaps[2] / gaps[0] - 1.25).abs() < 0.03, "{gaps:?}");
}

#[test]
fn figure_errors_name_the_missing_column_and_setting() {
    let dir = tempfile::tempdir().expect("tempdir");
    let out = dir.path().join("x.png");
    let out_s = out.to_str().expect("utf-8");
    let cases = [
        (
            Some("contact.pepper.LShoulderPitch.expected"),
            vec!["--figure", "contact", "--joint", "LShoulderPitch"],
            vec![
                "no numeric column `contact.pepper.LShoulderPitch.expected`",
                "`[log] datastore`",
                "datastore_prefixes = [\"contact.pepper.\"]",
            ],
        ),
        (
            Some("intent.head_to_tablet_angle"),
            vec!["--figure", "tablet-angle"],
            vec!["`intent.head_to_tablet_angle`", "`[log] datastore`"],
        ),
        (
            Some("task.nav.error.3"),
            vec!["--figure", "pbvs"],
            vec!["`task.nav.error.3`", "declared in a state's `tasks` table"],
        ),
        (
            None,
            vec!["--figure", "pbvs", "--task", "walk"],
            vec!["`task.walk.error.0`"],
        ),
        (
            None,
            vec!["--figure", "contact", "--joint", "HeadYaw"],
            vec!["`pepper.q_d.HeadYaw`", "joints: LShoulderPitch"],
        ),
        (
            None,
            vec!["--figure", "contact-residuals", "--robot", "nao"],
            vec![
                "no `contact.nao.<joint>.residual` column",
                "datastore_prefixes",
            ],
        ),
        (None, vec!["--figure", "contact"], vec!["needs --joint J"]),
    ];
    for (k, (skip, args, texts)) in cases.into_iter().enumerate() {
        let log = dir.path().join(format!("run{k}"));
        write_figure_log(&log, "threshold_deg = 2.0", skip);
        let mut all = vec![log.to_str().expect("utf-8")];
        all.extend(args.iter().copied());
        all.extend(["-o", out_s]);
        let err = plot_err(&all);
        for text in texts {
            assert!(err.contains(text), "{args:?}: {err}");
        }
    }
    // Presets and -s do not mix; --joint only goes with a preset.
    let log = dir.path().join("run0");
    let o = tact(&[
        "plot",
        log.to_str().expect("utf-8"),
        "--figure",
        "pbvs",
        "-s",
        "x",
        "-o",
        out_s,
    ]);
    assert!(!o.status.success());
    let o = tact(&[
        "plot",
        log.to_str().expect("utf-8"),
        "-s",
        "x",
        "--joint",
        "J",
        "-o",
        out_s,
    ]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("--figure"), "{}", stderr(&o));
    assert!(!out.exists(), "no figure is written on error");
}

/// A contact run on the simulator: the observer's ε, ε_exp and residual reach the log
/// through `[log] datastore_prefixes` with the relations of its module doc, and the
/// contact figure draws them.
#[test]
fn contact_figure_from_a_simulated_run() {
    let dir = tempfile::tempdir().expect("tempdir");
    let manifest = dir.path().join("contact.toml");
    std::fs::write(
        &manifest,
        r#"[controller]
dt = 0.012
duration = 2.5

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
stiffness = 8.0
weight = 10.0

[[observers]]
name = "contact"
type = "ContactObserver"
robot = "pepper"
joints = ["LShoulderPitch", "LElbowRoll"]
threshold_deg = 2.0

[fsm]
init = "Raise"

[states.Raise]
base = "Posture"
posture = { LShoulderPitch = 0.2, LShoulderRoll = 0.4 }
threshold = 0.001

[[simulation.touches]]
robot = "pepper"
frame = "l_wrist"
force = [0.0, 0.0, -8.0]
start = 1.0
duration = 1.0
ramp = 0.1

[log]
datastore_prefixes = ["contact.pepper."]
"#,
    )
    .expect("write manifest");
    let log = dir.path().join("run");
    let o = tact(&[
        "run",
        manifest.to_str().expect("utf-8"),
        "--log",
        log.to_str().expect("utf-8"),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let reader = tact_framework::log::LogReader::open(&log).expect("read log");
    let col = |n: &str| {
        reader
            .numbers(n)
            .unwrap_or_else(|| panic!("no {n}"))
            .to_vec()
    };
    let j = "LShoulderPitch";
    let q_d = col(&format!("pepper.q_d.{j}"));
    let q = col(&format!("pepper.q.{j}"));
    let e = col(&format!("contact.pepper.{j}.error"));
    let e_exp = col(&format!("contact.pepper.{j}.expected"));
    let r = col(&format!("contact.pepper.{j}.residual"));
    let flag = col(&format!("contact.pepper.{j}.contact"));
    assert!(q.len() > 200);
    for k in 0..q.len() {
        // ε compares this cycle's reading with the command of the cycle before (the
        // posture stays inside the limits, so the clamp does nothing): same bits.
        if k > 0 {
            assert_eq!(e[k], q_d[k - 1] - q[k], "ε at row {k}");
        }
        // No learned model: ε_exp = 0, so r is the median of the last 11 ε, the window
        // starting full of zeros.
        assert_eq!(e_exp[k], 0.0);
        let mut window: Vec<f64> = (k as i64 - 10..=k as i64)
            .map(|i| if i < 0 { 0.0 } else { e[i as usize] })
            .collect();
        window.sort_by(f64::total_cmp);
        assert_eq!(r[k], window[5], "median at row {k}");
        let over = r[k].abs() > 2f64.to_radians();
        assert_eq!(flag[k], if over { 1.0 } else { 0.0 }, "flag at row {k}");
    }
    // The push on the wrist holds the shoulder away from its command: some contact.
    assert!(flag.contains(&1.0));
    let out = dir.path().join("contact.png");
    plot_ok(&[
        log.to_str().expect("utf-8"),
        "--figure",
        "contact",
        "--joint",
        j,
        "-o",
        out.to_str().expect("utf-8"),
    ]);
    assert_eq!(ihdr_size(&out), (1200, 750));
    let px = pixels(&out);
    assert!(count(&px, RED) > 300, "threshold lines");
    assert!(count(&px, ORANGE) > 300, "q and ε_exp lines");
}
