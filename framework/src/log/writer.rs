//! The [`Logger`]: a preallocated row, formatted straight into a buffered `log.csv`.

use super::csv::write_field;
use super::schema::Slot;
use super::{
    ColumnInfo, ColumnKind, LogError, LogSchema, NumId, NumRange, TextId, CSV_FILE, FORMAT,
    FORMAT_VERSION, HEADER_FILE, TIME_COLUMN,
};
use serde_json::{json, Value};
use std::fs::{self, File};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::{SystemTime, UNIX_EPOCH};

/// Size at which buffered rows are written out: a few hundred rows of a typical log, so
/// the control loop makes a system call only every second or so unless it flushes sooner.
const BUFFER_BYTES: usize = 256 * 1024;

/// Writes one log directory (`log.csv` + `header.json`, see the [module docs](super)).
///
/// Set values with [`set`](Self::set), [`set_range`](Self::set_range),
/// [`set_text`](Self::set_text) or [`values_mut`](Self::values_mut), then call
/// [`record`](Self::record) once per step. Ids must come from the schema this logger was
/// created from (an id of another schema may panic or write the wrong column).
/// [`finish`](Self::finish) flushes and completes the header; dropping the logger does
/// the same, ignoring errors, so a run stopped early (Ctrl-C handled upstream, an error)
/// still leaves a readable log.
///
/// Rows are buffered whole and written out whole (when the buffer is full, on
/// [`flush`](Self::flush) and at the end), so a process killed at any moment leaves a
/// `log.csv` that ends with a complete row. After a failed write (a full disk) every later
/// call fails too, and the header is not marked complete.
#[derive(Debug)]
pub struct Logger {
    dir: PathBuf,
    csv_path: PathBuf,
    /// `None` once finished or after a failed write.
    out: Option<File>,
    /// Whole rows not yet written to `out`.
    buffer: Vec<u8>,
    /// Set by a failed write: later writes would leave a hole in the file.
    failed: bool,
    columns: Vec<ColumnInfo>,
    slots: Vec<Slot>,
    numbers: Vec<f64>,
    texts: Vec<String>,
    /// Per text slot: true for event columns, which are cleared after each record.
    is_event: Vec<bool>,
    metadata: Value,
    started_at: String,
    rows: u64,
    last_t: Option<f64>,
}

impl Logger {
    /// Creates the directory `dir` if needed, (over)writes `header.json` with `metadata`
    /// (any JSON; by convention an object with `manifest`, `robots`, `joint_order`,
    /// `seed`, `versions`) and (over)writes `log.csv` with its header row, written at once.
    /// Numeric values start as `NaN`, strings empty.
    pub fn create(
        dir: impl AsRef<Path>,
        schema: LogSchema,
        metadata: Value,
    ) -> Result<Self, LogError> {
        let dir = dir.as_ref().to_path_buf();
        fs::create_dir_all(&dir).map_err(|e| LogError::io(&dir, e))?;
        let csv_path = dir.join(CSV_FILE);
        let file = File::create(&csv_path).map_err(|e| LogError::io(&csv_path, e))?;
        let is_event = schema
            .columns
            .iter()
            .filter(|c| c.kind.is_text())
            .map(|c| c.kind == ColumnKind::Event)
            .collect();
        let mut logger = Self {
            dir,
            csv_path,
            out: Some(file),
            buffer: Vec::with_capacity(BUFFER_BYTES),
            failed: false,
            numbers: vec![f64::NAN; schema.numbers],
            texts: vec![String::new(); schema.texts],
            is_event,
            columns: schema.columns,
            slots: schema.slots,
            metadata,
            started_at: utc_now(),
            rows: 0,
            last_t: None,
        };
        logger.write_header_json(false)?;
        logger.write_header_row()?;
        logger.write_buffer()?;
        Ok(logger)
    }

    /// The log directory.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// The columns in order (without the time column).
    pub fn columns(&self) -> &[ColumnInfo] {
        &self.columns
    }

    /// How many rows have been recorded.
    pub fn rows(&self) -> u64 {
        self.rows
    }

    /// Sets a numeric value for the next record (it stays until set again).
    pub fn set(&mut self, id: NumId, value: f64) {
        self.numbers[id.0] = value;
    }

    /// Sets the columns of a range from a slice of the same length.
    pub fn set_range(&mut self, range: NumRange, values: &[f64]) -> Result<(), LogError> {
        if values.len() != range.len {
            return Err(LogError::Length {
                what: "Logger::set_range",
                expected: range.len,
                got: values.len(),
            });
        }
        self.numbers[range.start..range.start + range.len].copy_from_slice(values);
        Ok(())
    }

    /// Sets a string column. A state keeps the value until set again; an event holds it
    /// for the next record only. The buffer is reused, so this allocates only when a
    /// value is longer than any before.
    pub fn set_text(&mut self, id: TextId, value: &str) {
        let slot = &mut self.texts[id.0];
        slot.clear();
        slot.push_str(value);
    }

    /// The whole numeric row, in registration order, for callers that fill it directly.
    pub fn values_mut(&mut self) -> &mut [f64] {
        &mut self.numbers
    }

    /// Copies a whole numeric row (registration order, [`LogSchema::numeric_len`]
    /// entries), then records it at time `t`.
    pub fn record_values(&mut self, t: f64, values: &[f64]) -> Result<(), LogError> {
        if values.len() != self.numbers.len() {
            return Err(LogError::Length {
                what: "Logger::record_values",
                expected: self.numbers.len(),
                got: values.len(),
            });
        }
        self.numbers.copy_from_slice(values);
        self.record(t)
    }

    /// Appends one row at time `t` (seconds; finite and not before the previous row),
    /// then clears the event columns.
    pub fn record(&mut self, t: f64) -> Result<(), LogError> {
        if !t.is_finite() {
            return Err(self.bad_time(t, "not finite"));
        }
        if self.last_t.is_some_and(|last| t < last) {
            return Err(self.bad_time(t, "before the previous record"));
        }
        if self.out.is_none() {
            let why = if self.failed {
                "an earlier write to the log failed"
            } else {
                "the logger is finished"
            };
            return Err(LogError::io(&self.csv_path, std::io::Error::other(why)));
        }
        let out = &mut self.buffer;
        // Writing into a `Vec` cannot fail.
        let _ = write!(out, "{t:?}");
        for slot in &self.slots {
            out.push(b',');
            let _ = match *slot {
                // `{:?}` is the shortest string that parses back to the same bits,
                // and it formats without allocating.
                Slot::Num(i) => write!(out, "{:?}", self.numbers[i]),
                Slot::Text(i) => write_field(out, &self.texts[i]),
            };
        }
        out.push(b'\n');
        for (text, &event) in self.texts.iter_mut().zip(&self.is_event) {
            if event {
                text.clear();
            }
        }
        self.rows += 1;
        self.last_t = Some(t);
        if self.buffer.len() >= BUFFER_BYTES {
            self.write_buffer()?;
        }
        Ok(())
    }

    /// Writes the buffered rows (whole rows only) to the file, with one `write_all`.
    fn write_buffer(&mut self) -> Result<(), LogError> {
        let Some(out) = self.out.as_mut() else {
            return Ok(());
        };
        if self.buffer.is_empty() {
            return Ok(());
        }
        let result = out.write_all(&self.buffer);
        self.buffer.clear();
        if let Err(e) = result {
            self.out = None;
            self.failed = true;
            return Err(LogError::io(&self.csv_path, e));
        }
        Ok(())
    }

    /// Writes buffered rows to the file (periodically, so a crash loses little), and
    /// fails if an earlier write did.
    pub fn flush(&mut self) -> Result<(), LogError> {
        if self.failed {
            return Err(LogError::io(
                &self.csv_path,
                std::io::Error::other("an earlier write to the log failed"),
            ));
        }
        self.write_buffer()
    }

    /// Flushes the CSV and rewrites `header.json` with the row count, the last time and
    /// `complete: true`.
    pub fn finish(mut self) -> Result<(), LogError> {
        self.finish_inner()
    }

    fn finish_inner(&mut self) -> Result<(), LogError> {
        if self.out.is_none() {
            // Finished already, or a write failed: then the header stays incomplete.
            return self.flush();
        }
        self.write_buffer()?;
        self.out = None;
        self.write_header_json(true)
    }

    fn bad_time(&self, t: f64, reason: &'static str) -> LogError {
        LogError::BadTime {
            t,
            previous: self.last_t,
            reason,
        }
    }

    fn write_header_row(&mut self) -> Result<(), LogError> {
        let out = &mut self.buffer;
        out.extend_from_slice(TIME_COLUMN.as_bytes());
        for column in &self.columns {
            out.push(b',');
            // Writing into a `Vec` cannot fail.
            let _ = write_field(out, &column.name);
        }
        out.push(b'\n');
        Ok(())
    }

    /// The numeric row as set for the next record.
    pub(crate) fn numbers(&self) -> &[f64] {
        &self.numbers
    }

    /// The string columns as set for the next record.
    pub(crate) fn texts(&self) -> &[String] {
        &self.texts
    }

    /// The content of `header.json`; `complete` as after [`Logger::finish`].
    pub(crate) fn header_value(&self, complete: bool) -> Value {
        let mut columns = vec![json!({"name": TIME_COLUMN, "unit": "s", "kind": "number"})];
        columns.extend(
            self.columns
                .iter()
                .map(|c| json!({"name": c.name, "unit": c.unit, "kind": c.kind.as_str()})),
        );
        json!({
            "format": FORMAT,
            "format_version": FORMAT_VERSION,
            "csv": CSV_FILE,
            "writer": concat!("tact-framework ", env!("CARGO_PKG_VERSION")),
            "started_at": self.started_at,
            "columns": columns,
            "metadata": self.metadata,
            "rows": if complete { json!(self.rows) } else { Value::Null },
            "t_end": if complete { json!(self.last_t) } else { Value::Null },
            "complete": complete,
        })
    }

    fn write_header_json(&self, complete: bool) -> Result<(), LogError> {
        let header = self.header_value(complete);
        let path = self.dir.join(HEADER_FILE);
        // Write beside and rename, so a crash mid-write never leaves a truncated header.
        let tmp = self.dir.join(format!("{HEADER_FILE}.tmp"));
        let mut text = serde_json::to_string_pretty(&header).map_err(|e| LogError::Format {
            path: path.clone(),
            message: e.to_string(),
        })?;
        text.push('\n');
        fs::write(&tmp, text).map_err(|e| LogError::io(&tmp, e))?;
        fs::rename(&tmp, &path).map_err(|e| LogError::io(&path, e))
    }
}

impl Drop for Logger {
    fn drop(&mut self) {
        // Errors cannot be reported from drop; `finish` is the way to see them.
        let _ = self.finish_inner();
    }
}

/// The current UTC time as RFC 3339 (`2025-01-31T12:00:00Z`), for `header.json` only.
fn utc_now() -> String {
    let secs = SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map(|d| d.as_secs())
        .unwrap_or(0);
    let (days, rem) = (secs / 86_400, secs % 86_400);
    let (y, m, d) = civil_from_days(days as i64);
    format!(
        "{y:04}-{m:02}-{d:02}T{:02}:{:02}:{:02}Z",
        rem / 3600,
        rem % 3600 / 60,
        rem % 60
    )
}

/// Gregorian (year, month, day) of a count of days since 1970-01-01, by counting
/// 400-year eras of 146 097 days from 0000-03-01 (a March-based year puts the leap day
/// last).
fn civil_from_days(days: i64) -> (i64, u32, u32) {
    let z = days + 719_468; // days from 0000-03-01 to 1970-01-01
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097); // day of era, [0, 146096]
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365; // [0, 399]
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100); // day of the March-based year
    let mp = (5 * doy + 2) / 153; // March = 0
    let day = (doy - (153 * mp + 2) / 5 + 1) as u32;
    let month = if mp < 10 { mp + 3 } else { mp - 9 } as u32;
    let year = yoe + era * 400 + i64::from(month <= 2);
    (year, month, day)
}

#[cfg(test)]
mod tests {
    use super::civil_from_days;

    #[test]
    fn civil_dates() {
        assert_eq!(civil_from_days(0), (1970, 1, 1));
        assert_eq!(civil_from_days(59), (1970, 3, 1));
        assert_eq!(civil_from_days(11_016), (2000, 2, 29));
        assert_eq!(civil_from_days(19_723), (2024, 1, 1));
        assert_eq!(civil_from_days(-1), (1969, 12, 31));
    }
}
