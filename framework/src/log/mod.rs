//! Per-step logs of a run, written where users can open them: a CSV with named columns
//! and a JSON header.
//!
//! # Use
//!
//! The schema comes first: before the first step, the controller registers every signal
//! it will log, with its unit, in a [`LogSchema`]. Registration hands back typed ids
//! ([`NumId`], [`NumRange`], [`TextId`]); each step the controller writes values through
//! them into the [`Logger`]'s preallocated row and calls [`Logger::record`] with the time.
//! Recording formats straight into a buffered file, so a step allocates nothing for
//! numeric columns (and, once a string buffer has grown to its longest value, nothing for
//! string columns either).
//!
//! ```no_run
//! use tact_framework::log::{LogSchema, Logger};
//! # fn main() -> Result<(), tact_framework::log::LogError> {
//! let mut schema = LogSchema::new();
//! let q = schema.numbers("pepper.q", &["HeadYaw", "HeadPitch"], "rad")?;
//! let solve = schema.number("timing.solve_us", "µs")?;
//! let state = schema.state("fsm.state")?;
//! let speech = schema.event("event.speech")?;
//! let meta = serde_json::json!({"seed": 7, "robots": ["pepper"]});
//! let mut log = Logger::create("out/run1", schema, meta)?;
//! log.set_text(state, "Approach");
//! for step in 0..100 {
//!     log.set_range(q, &[0.1, -0.2])?;
//!     log.set(solve, 84.0);
//!     if step == 10 {
//!         log.set_text(speech, "Hello, I am Pepper");
//!     }
//!     log.record(step as f64 * 0.012)?;
//! }
//! log.finish()?; // dropping the logger also flushes, ignoring errors
//! # Ok(()) }
//! ```
//!
//! [`LogReader`] loads a log back (for `tact plot`, tests and analysis) and selects
//! signals by exact name or glob (`pepper.q.*`).
//!
//! # Format
//!
//! A log is a directory holding two files.
//!
//! `log.csv`: one header row of column names, then one row per recorded step. The first
//! column is `t`, the time in seconds; the others follow in registration order. Fields
//! are separated by commas, rows end in LF, and a field is quoted RFC 4180 style (inside
//! `"…"`, a quote doubled) when it holds a comma, a quote or a line break, or starts or
//! ends with a space. Numbers are written in Rust's shortest round-trip form (`{:?}`:
//! `0.012`, `-3.0`, `1.5e-9`, `NaN`, `inf`), so reading them back gives the same bits; it
//! is Display's exact round trip, but with an exponent for very small or large magnitudes
//! instead of hundreds of digits. A numeric value keeps its last value until set again
//! (initially `NaN`). A *state* column (e.g. `fsm.state`) repeats its value on every row
//! until changed; an *event* column (e.g. `event.speech`) holds a value only on the row
//! of the step it happened in and is empty otherwise. The CSV holds no wall-clock time, so
//! two identical runs write byte-identical files.
//!
//! `header.json`: `{"format": "tact-log", "format_version": 1, "csv": "log.csv",
//! "writer": "tact-framework X.Y.Z", "started_at": "…Z", "columns": [{"name", "unit",
//! "kind"}, …], "metadata": …, "rows": N, "t_end": T, "complete": bool}`. `columns` lists
//! every CSV column in order, `t` first; `kind` is `number`, `state` or `event`; `unit`
//! is a free string (`rad`, `N·m`, `µs`; empty when dimensionless or textual).
//! `metadata` is whatever the caller passed (manifest text, robots, joint order, seed,
//! versions). The header is written when the log is created (`complete: false`, `rows`
//! and `t_end` null) and again by [`Logger::finish`] or on drop.
//!
//! Rows reach `log.csv` whole (see [`Logger`]): a writer killed at any moment leaves a
//! file that ends with a complete row, and a header still saying `complete: false`. A run
//! (`tact run --log DIR`) also keeps `DIR/.lock` (see [`DirLock`]; one writer per
//! directory), its wall-clock timings in `DIR/timings/` (a log of the same format) and,
//! after a failed QP step, `DIR/qp_failure.json`.
//!
//! `log.mcap` (written by [`McapLogger`] for `tact run --log DIR`): the same rows as MCAP,
//! zstd-compressed chunks, for Foxglove/Lichtblick, PlotJuggler and the `mcap` Python
//! package. Channels (JSON encoding, JSON-schema schemas): numeric columns grouped by
//! the name before their last dot (`/pepper/q` with fields `HeadYaw`, …; published every
//! row), one topic per string column (`/fsm/state`, `/event/devices`; states on change,
//! events when they happen, events also as `foxglove.Log` on `/events`), `/tact/time` with
//! the exact time of each row, and `/tf` (`foxglove.FrameTransforms`: every body of every
//! robot in its parent, frames `robot/body` under `world`). Messages are stamped with the
//! controller time in ns; the metadata record `tact-header` holds the header (key `json`,
//! written at the start and again complete at the end); each robot's URDF is attached as
//! `ROBOT.urdf`. [`LogReader`] reads it (preferring it to `log.csv`), and
//! [`LogReader::write_csv`] writes the CSV (`tact log export DIR --csv`).
//!
//! Why CSV: every tool a roboticist plots with (pandas, MATLAB, Excel/LibreOffice,
//! gnuplot, PlotJuggler) opens it with named columns and no plugin; a 12 ms step with a
//! few hundred columns stays well within what text can carry.

mod csv;
mod lock;
mod mcap_layout;
mod mcap_reader;
mod mcap_writer;
mod reader;
mod schema;
mod select;
mod writer;

pub use lock::{DirLock, LOCK_FILE};
pub use mcap_layout::{HEADER_METADATA, TIME_TOPIC};
pub use mcap_reader::{mcap_summary, McapSummary};
pub use mcap_writer::{FrameTree, McapLogger, MCAP_FILE};
pub use reader::{ColumnData, LogReader};
pub use schema::{LogSchema, NumId, NumRange, TextId};
pub use select::{close_matches, glob_match};
pub use writer::Logger;

use serde::{Deserialize, Serialize};
use std::path::PathBuf;
use thiserror::Error;

/// File name of the CSV inside a log directory.
pub const CSV_FILE: &str = "log.csv";
/// File name of the JSON header inside a log directory.
pub const HEADER_FILE: &str = "header.json";
/// The `format` tag written in `header.json`.
pub const FORMAT: &str = "tact-log";
/// The `format_version` written in `header.json`; bumped on an incompatible change.
pub const FORMAT_VERSION: u64 = 1;
/// Name of the first CSV column, the time in seconds.
pub const TIME_COLUMN: &str = "t";

/// What a column holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ColumnKind {
    /// An `f64` per row.
    Number,
    /// A string that holds until changed (an FSM state, a mode); repeated on every row.
    State,
    /// A string present only on the row of the step it happened in (a device event).
    Event,
}

impl ColumnKind {
    /// True for the string kinds (state and event).
    pub fn is_text(self) -> bool {
        !matches!(self, ColumnKind::Number)
    }

    /// The lower-case name used in `header.json`.
    pub fn as_str(self) -> &'static str {
        match self {
            ColumnKind::Number => "number",
            ColumnKind::State => "state",
            ColumnKind::Event => "event",
        }
    }
}

/// One column: its name, unit and kind.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct ColumnInfo {
    /// The full signal name, e.g. `pepper.q.LShoulderPitch`.
    pub name: String,
    /// The unit, e.g. `rad`; empty when dimensionless or textual.
    #[serde(default)]
    pub unit: String,
    /// What the column holds.
    pub kind: ColumnKind,
}

/// Anything that can go wrong while writing or reading a log.
#[derive(Debug, Error)]
pub enum LogError {
    /// A file or directory could not be created, written or read.
    #[error("{}: {error}", path.display())]
    Io {
        /// The file or directory concerned.
        path: PathBuf,
        /// The underlying error (part of the message, so not also a `source`).
        error: std::io::Error,
    },
    /// A signal name is empty, reserved, or holds a character the format forbids.
    #[error("invalid signal name {name:?}: {reason}")]
    InvalidName {
        /// The rejected name.
        name: String,
        /// Why it is rejected.
        reason: &'static str,
    },
    /// Two signals were registered under one name.
    #[error("signal {0:?} is registered twice")]
    DuplicateName(String),
    /// A slice of values does not have as many entries as the columns it fills.
    #[error("{what}: got {got} values, expected {expected}")]
    Length {
        /// Which call.
        what: &'static str,
        /// Expected count.
        expected: usize,
        /// Given count.
        got: usize,
    },
    /// A record's time is not finite or goes backwards.
    #[error("record time {t} is {reason} (previous record at {previous:?})")]
    BadTime {
        /// The rejected time.
        t: f64,
        /// The previous record's time, if any.
        previous: Option<f64>,
        /// `not finite` or `before the previous record`.
        reason: &'static str,
    },
    /// The CSV or the JSON header is malformed or they disagree.
    #[error("{}: {message}", path.display())]
    Format {
        /// The file at fault.
        path: PathBuf,
        /// What is wrong, with a line number where one applies.
        message: String,
    },
    /// Another writer holds the log directory's lock ([`DirLock`]).
    #[error(
        "{} is in use by another run{}: wait for it to end, or choose another directory",
        dir.display(),
        owner.map(|p| format!(" (process {p})")).unwrap_or_default()
    )]
    Locked {
        /// The log directory.
        dir: PathBuf,
        /// The holder's process id, as written in the lock file.
        owner: Option<u32>,
    },
    /// The directory already holds a log and overwriting it was not asked for.
    #[error(
        "{} already holds a log ({file}): choose another directory, or overwrite it \
         (`tact run --force`)",
        dir.display()
    )]
    Exists {
        /// The log directory.
        dir: PathBuf,
        /// The file found (`log.csv` or `header.json`).
        file: &'static str,
    },
    /// No column matches a name or pattern; `close` lists the nearest names.
    #[error("no signal matches {pattern:?}{}", list_close(close))]
    UnknownSignal {
        /// The name or glob asked for.
        pattern: String,
        /// Close matches, nearest first (may be empty).
        close: Vec<String>,
    },
}

fn list_close(close: &[String]) -> String {
    if close.is_empty() {
        String::new()
    } else {
        format!("; did you mean {}?", close.join(", "))
    }
}

impl LogError {
    /// An I/O error on `path`.
    pub(crate) fn io(path: impl Into<PathBuf>, error: std::io::Error) -> Self {
        LogError::Io {
            path: path.into(),
            error,
        }
    }
}
