//! [`LogReader`]: a log loaded back into columns.

use super::csv::Records;
use super::select::{close_matches, glob_match};
use super::{ColumnInfo, ColumnKind, LogError, CSV_FILE, HEADER_FILE, MCAP_FILE, TIME_COLUMN};
use serde_json::Value;
use std::borrow::Cow;
use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};

/// The values of one column, one entry per row.
#[derive(Debug, Clone, PartialEq)]
pub enum ColumnData {
    /// A numeric column; an empty cell reads as `NaN`.
    Number(Vec<f64>),
    /// A state or event column; an empty cell is an empty string.
    Text(Vec<String>),
}

/// A whole log in memory: the time column, every other column, and the JSON header.
///
/// It reads logs written by [`super::Logger`], and also a plain CSV written by another
/// tool: without a `header.json`, the first column is taken as the time in seconds,
/// units are empty, and a column is numeric when every non-empty cell parses as a
/// number (otherwise it is a state column).
#[derive(Debug, Clone)]
pub struct LogReader {
    csv_path: PathBuf,
    header: Option<Value>,
    time_name: String,
    time: Vec<f64>,
    columns: Vec<ColumnInfo>,
    data: Vec<ColumnData>,
}

impl LogReader {
    /// Loads a log from its directory (`DIR/log.csv` + `DIR/header.json`, or else
    /// `DIR/log.mcap`), from an MCAP path (`*.mcap`) or from a CSV path (then
    /// `header.json` beside it is used if it names that file).
    pub fn open(path: impl AsRef<Path>) -> Result<Self, LogError> {
        let path = path.as_ref();
        // While runs write both, the CSV (written on the control thread, never behind)
        // is read when present; a log of only `log.mcap` is read from it.
        let mcap = if path.is_dir() {
            Some(path.join(MCAP_FILE)).filter(|p| p.is_file() && !path.join(CSV_FILE).is_file())
        } else {
            Some(path.to_path_buf()).filter(|p| p.extension().is_some_and(|e| e == "mcap"))
        };
        if let Some(mcap) = mcap {
            let log = super::mcap_reader::read(&mcap)?;
            return Ok(Self {
                csv_path: mcap,
                header: Some(log.header),
                time_name: TIME_COLUMN.to_string(),
                time: log.time,
                columns: log.columns,
                data: log.data,
            });
        }
        let (csv_path, header_path) = if path.is_dir() {
            (path.join(CSV_FILE), path.join(HEADER_FILE))
        } else {
            let sibling = path
                .parent()
                .unwrap_or_else(|| Path::new(""))
                .join(HEADER_FILE);
            (path.to_path_buf(), sibling)
        };
        let text = fs::read_to_string(&csv_path).map_err(|e| LogError::io(&csv_path, e))?;
        let header = if header_path.is_file() {
            let raw =
                fs::read_to_string(&header_path).map_err(|e| LogError::io(&header_path, e))?;
            let value: Value = serde_json::from_str(&raw).map_err(|e| LogError::Format {
                path: header_path.clone(),
                message: format!("not valid JSON: {e}"),
            })?;
            // A header beside a CSV that is not the one it describes is ignored.
            let file_name = csv_path.file_name().and_then(|n| n.to_str());
            let describes = value
                .get("csv")
                .and_then(Value::as_str)
                .is_none_or(|c| Some(c) == file_name);
            describes.then_some((value, header_path))
        } else {
            None
        };
        Self::parse(&text, csv_path, header)
    }

    /// Parses CSV text; `header` is the parsed `header.json` and its path, if any.
    fn parse(
        text: &str,
        csv_path: PathBuf,
        header: Option<(Value, PathBuf)>,
    ) -> Result<Self, LogError> {
        let format_error = |message: String| LogError::Format {
            path: csv_path.clone(),
            message,
        };
        let mut records = Records::new(text);
        let mut fields: Vec<Cow<'_, str>> = Vec::new();
        let parse_err = |e: super::csv::ParseError| LogError::Format {
            path: csv_path.clone(),
            message: format!("line {}: {}", e.line, e.message),
        };
        if records.next_into(&mut fields).map_err(parse_err)?.is_none() {
            return Err(format_error("the file is empty (no header row)".into()));
        }
        let names: Vec<String> = fields.iter().map(|f| f.to_string()).collect();
        if names.iter().any(String::is_empty) {
            return Err(format_error("line 1: a column has an empty name".into()));
        }
        for (i, name) in names.iter().enumerate() {
            if names[..i].contains(name) {
                return Err(format_error(format!(
                    "line 1: column {name:?} appears twice"
                )));
            }
        }

        // Units and kinds: from the header when there is one (it must list the same
        // columns), otherwise unknown until the values are seen.
        let declared: Option<Vec<ColumnInfo>> = match &header {
            Some((value, header_path)) => Some(declared_columns(value, header_path, &names)?),
            None => None,
        };

        let mut builders: Vec<Builder> = (0..names.len())
            .map(|i| match &declared {
                Some(cols) if cols[i].kind.is_text() => Builder::Text(Vec::new()),
                Some(_) => Builder::Number(Vec::new()),
                // The time column is numeric whatever the file says.
                None if i == 0 => Builder::Number(Vec::new()),
                None => Builder::Unknown(Vec::new()),
            })
            .collect();

        let mut rows: Vec<(usize, usize)> = Vec::new(); // (line, field count) of bad rows
        while let Some(line) = records.next_into(&mut fields).map_err(parse_err)? {
            if fields.len() != names.len() {
                rows.push((line, fields.len()));
                continue;
            }
            if let Some(&(bad_line, count)) = rows.first() {
                // A short row is tolerated only as the very last one (a run killed
                // mid-write); one followed by more rows is a broken file.
                return Err(format_error(format!(
                    "line {bad_line}: {count} fields, expected {}",
                    names.len()
                )));
            }
            for ((builder, field), name) in builders.iter_mut().zip(&fields).zip(&names) {
                builder.push(field, name, line).map_err(&format_error)?;
            }
        }

        if rows.len() > 1 {
            let (bad_line, count) = rows[0];
            return Err(format_error(format!(
                "line {bad_line}: {count} fields, expected {}",
                names.len()
            )));
        }

        let mut builders = builders.into_iter();
        let time = match builders.next() {
            Some(Builder::Number(v)) => v,
            _ => {
                return Err(format_error(
                    "the first column (time) is not numeric".into(),
                ))
            }
        };
        if let Some(i) = time.iter().position(|t| !t.is_finite()) {
            return Err(format_error(format!("row {}: time is not finite", i + 1)));
        }
        let mut columns = Vec::new();
        let mut data = Vec::new();
        for (i, builder) in builders.enumerate() {
            let name = names[i + 1].clone();
            let (kind, values) = builder.finish();
            let info = match &declared {
                Some(cols) => cols[i + 1].clone(),
                None => ColumnInfo {
                    name,
                    unit: String::new(),
                    kind,
                },
            };
            columns.push(info);
            data.push(values);
        }
        Ok(Self {
            csv_path,
            header: header.map(|(v, _)| v),
            time_name: names[0].clone(),
            time,
            columns,
            data,
        })
    }

    /// The file that was read (`log.csv` or `log.mcap`).
    pub fn csv_path(&self) -> &Path {
        &self.csv_path
    }

    /// Writes the log as `log.csv` (the format of the [module docs](super)): the same
    /// bytes the CSV writer writes for the same rows.
    pub fn write_csv(&self, out: &mut impl Write) -> std::io::Result<()> {
        super::csv::write_field(out, &self.time_name)?;
        for c in &self.columns {
            out.write_all(b",")?;
            super::csv::write_field(out, &c.name)?;
        }
        out.write_all(b"\n")?;
        for (row, t) in self.time.iter().enumerate() {
            write!(out, "{t:?}")?;
            for data in &self.data {
                out.write_all(b",")?;
                match data {
                    ColumnData::Number(v) => write!(out, "{:?}", v[row])?,
                    ColumnData::Text(v) => super::csv::write_field(out, &v[row])?,
                }
            }
            out.write_all(b"\n")?;
        }
        Ok(())
    }

    /// The whole `header.json`, if there was one.
    pub fn header(&self) -> Option<&Value> {
        self.header.as_ref()
    }

    /// The caller's metadata from `header.json` (`manifest`, `robots`, `seed`, …).
    pub fn metadata(&self) -> Option<&Value> {
        self.header.as_ref().and_then(|h| h.get("metadata"))
    }

    /// The name of the time column (`t` for logs written by [`super::Logger`]).
    pub fn time_name(&self) -> &str {
        &self.time_name
    }

    /// The time of each row, in seconds.
    pub fn time(&self) -> &[f64] {
        &self.time
    }

    /// The number of rows.
    pub fn len(&self) -> usize {
        self.time.len()
    }

    /// True when the log has no rows.
    pub fn is_empty(&self) -> bool {
        self.time.is_empty()
    }

    /// Every column except time, in file order.
    pub fn columns(&self) -> &[ColumnInfo] {
        &self.columns
    }

    /// The index (into [`columns`](Self::columns)) of the column named exactly `name`.
    pub fn index_of(&self, name: &str) -> Option<usize> {
        self.columns.iter().position(|c| c.name == name)
    }

    /// A column and its values by index.
    pub fn column_at(&self, index: usize) -> Option<(&ColumnInfo, &ColumnData)> {
        Some((self.columns.get(index)?, self.data.get(index)?))
    }

    /// A column and its values by exact name.
    pub fn column(&self, name: &str) -> Option<(&ColumnInfo, &ColumnData)> {
        self.column_at(self.index_of(name)?)
    }

    /// The values of a numeric column by exact name.
    pub fn numbers(&self, name: &str) -> Option<&[f64]> {
        match self.column(name)? {
            (_, ColumnData::Number(v)) => Some(v),
            _ => None,
        }
    }

    /// The values of a string column by exact name.
    pub fn texts(&self, name: &str) -> Option<&[String]> {
        match self.column(name)? {
            (_, ColumnData::Text(v)) => Some(v),
            _ => None,
        }
    }

    /// The indices of the columns a pattern selects, in file order: the column of that
    /// exact name, or else every column the glob matches (`pepper.q.*`, `*.tau_d.*`).
    /// Matching nothing is an [`LogError::UnknownSignal`] listing close names.
    pub fn select(&self, pattern: &str) -> Result<Vec<usize>, LogError> {
        if let Some(i) = self.index_of(pattern) {
            return Ok(vec![i]);
        }
        let hits: Vec<usize> = (0..self.columns.len())
            .filter(|&i| glob_match(pattern, &self.columns[i].name))
            .collect();
        if hits.is_empty() {
            return Err(LogError::UnknownSignal {
                pattern: pattern.to_string(),
                close: close_matches(pattern, self.columns.iter().map(|c| c.name.as_str()), 5),
            });
        }
        Ok(hits)
    }
}

/// The columns `header.json` declares, checked against the CSV's header row.
fn declared_columns(
    header: &Value,
    path: &Path,
    names: &[String],
) -> Result<Vec<ColumnInfo>, LogError> {
    let error = |message: String| LogError::Format {
        path: path.to_path_buf(),
        message,
    };
    let raw = header
        .get("columns")
        .ok_or_else(|| error("no \"columns\" list".into()))?;
    let columns: Vec<ColumnInfo> =
        serde_json::from_value(raw.clone()).map_err(|e| error(format!("bad \"columns\": {e}")))?;
    let listed: Vec<&str> = columns.iter().map(|c| c.name.as_str()).collect();
    if listed != names.iter().map(String::as_str).collect::<Vec<_>>() {
        return Err(error(format!(
            "its {} columns do not match the {} of the CSV header row",
            listed.len(),
            names.len()
        )));
    }
    Ok(columns)
}

/// One column being read: typed when the header says so, raw strings otherwise.
enum Builder {
    Number(Vec<f64>),
    Text(Vec<String>),
    Unknown(Vec<String>),
}

impl Builder {
    fn push(&mut self, field: &str, name: &str, line: usize) -> Result<(), String> {
        match self {
            Builder::Number(v) => v.push(parse_number(field).ok_or_else(|| {
                format!("line {line}, column {name:?}: {field:?} is not a number")
            })?),
            Builder::Text(v) | Builder::Unknown(v) => v.push(field.to_string()),
        }
        Ok(())
    }

    /// The kind and values; an untyped column is numeric if all its cells parse.
    fn finish(self) -> (ColumnKind, ColumnData) {
        match self {
            Builder::Number(v) => (ColumnKind::Number, ColumnData::Number(v)),
            Builder::Text(v) => (ColumnKind::State, ColumnData::Text(v)),
            Builder::Unknown(raw) => {
                let numbers: Option<Vec<f64>> = raw.iter().map(|s| parse_number(s)).collect();
                match numbers {
                    Some(v) => (ColumnKind::Number, ColumnData::Number(v)),
                    None => (ColumnKind::State, ColumnData::Text(raw)),
                }
            }
        }
    }
}

/// A numeric cell: empty is `NaN`; surrounding spaces are allowed (hand-edited files).
fn parse_number(field: &str) -> Option<f64> {
    let field = field.trim();
    if field.is_empty() {
        Some(f64::NAN)
    } else {
        field.parse().ok()
    }
}
