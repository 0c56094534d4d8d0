//! Reads a `log.mcap` written by [`super::McapLogger`] back into columns.

use super::mcap_layout::{read_number, HEADER_METADATA, TIME_TOPIC};
use super::{ColumnData, ColumnInfo, LogError, TIME_COLUMN};
use serde_json::Value;
use std::collections::HashMap;
use std::path::Path;

/// What a log's MCAP holds, as columns.
pub(crate) struct McapLog {
    pub header: Value,
    pub time: Vec<f64>,
    pub columns: Vec<ColumnInfo>,
    pub data: Vec<ColumnData>,
}

/// One channel's fields: the column index of each, in message order.
struct ChannelMap {
    time: bool,
    columns: Vec<usize>,
}

enum Building {
    Number(Vec<f64>),
    /// Per row: the value published then, if any (states are carried forward).
    Text(Vec<Option<String>>, bool),
}

/// Reads the whole file. A file cut short (a run killed mid-write) is read up to its last
/// whole chunk: rows are those whose time message arrived.
pub(crate) fn read(path: &Path) -> Result<McapLog, LogError> {
    let bytes = std::fs::read(path).map_err(|e| LogError::io(path, e))?;
    let error = |message: String| LogError::Format {
        path: path.to_path_buf(),
        message,
    };
    let records = mcap::read::ChunkFlattener::new(&bytes)
        .map_err(|e| error(format!("not an MCAP file: {e}")))?;
    let mut header: Option<Value> = None;
    let mut columns: Vec<ColumnInfo> = Vec::new();
    let mut index: HashMap<String, usize> = HashMap::new();
    let mut data: Vec<Building> = Vec::new();
    let mut channels: HashMap<u16, ChannelMap> = HashMap::new();
    let mut time: Vec<f64> = Vec::new();
    for record in records {
        // A truncated file ends in an error after its last whole record: keep what came.
        let Ok(record) = record else { break };
        match record {
            mcap::records::Record::Metadata(m) if m.name == HEADER_METADATA => {
                let json = m.metadata.get("json").map(String::as_str).unwrap_or("");
                let value: Value = serde_json::from_str(json)
                    .map_err(|e| error(format!("metadata {HEADER_METADATA}: {e}")))?;
                if header.is_none() {
                    let listed = value
                        .get("columns")
                        .cloned()
                        .ok_or_else(|| error(format!("metadata {HEADER_METADATA}: no columns")))?;
                    let listed: Vec<ColumnInfo> = serde_json::from_value(listed)
                        .map_err(|e| error(format!("metadata {HEADER_METADATA}: {e}")))?;
                    for c in listed.into_iter().filter(|c| c.name != TIME_COLUMN) {
                        index.insert(c.name.clone(), columns.len());
                        data.push(if c.kind.is_text() {
                            Building::Text(Vec::new(), c.kind == super::ColumnKind::State)
                        } else {
                            Building::Number(Vec::new())
                        });
                        columns.push(c);
                    }
                }
                // The last header wins: the final one has the row count.
                header = Some(value);
            }
            mcap::records::Record::Channel(c) => {
                let names: Vec<String> = match c.metadata.get("columns") {
                    Some(list) => serde_json::from_str(list).map_err(|e| {
                        error(format!("channel {}: bad columns metadata: {e}", c.topic))
                    })?,
                    None => Vec::new(),
                };
                let mut cols = Vec::new();
                for n in &names {
                    let &i = index.get(n).ok_or_else(|| {
                        error(format!(
                            "channel {} names column {n:?}, not in the header",
                            c.topic
                        ))
                    })?;
                    cols.push(i);
                }
                channels.insert(
                    c.id,
                    ChannelMap {
                        time: c.topic == TIME_TOPIC,
                        columns: cols,
                    },
                );
            }
            mcap::records::Record::Message {
                header: h,
                data: payload,
            } => {
                let Some(channel) = channels.get(&h.channel_id) else {
                    continue;
                };
                if !channel.time && channel.columns.is_empty() {
                    continue; // transforms, foxglove.Log: not columns
                }
                let value: Value = serde_json::from_slice(&payload).map_err(|e| {
                    error(format!(
                        "message {} of channel {}: {e}",
                        h.sequence, h.channel_id
                    ))
                })?;
                let row = h.sequence as usize;
                if channel.time {
                    let t = read_number(value.get("t"))
                        .ok_or_else(|| error(format!("row {row}: no time")))?;
                    time.push(t);
                    continue;
                }
                let Value::Object(fields) = value else {
                    return Err(error(format!("row {row}: a message is not an object")));
                };
                for &col in &channel.columns {
                    // A one-column channel has one field (`value`, or the name's last
                    // part); a group's fields are its columns' last name parts.
                    let field = if channel.columns.len() == 1 {
                        fields.values().next()
                    } else {
                        let name = &columns[col].name;
                        fields.get(name.rsplit_once('.').map_or(name.as_str(), |(_, f)| f))
                    };
                    let Some(field) = field else {
                        return Err(error(format!(
                            "row {row}: no field for column {:?}",
                            columns[col].name
                        )));
                    };
                    match &mut data[col] {
                        Building::Number(v) => {
                            let x = read_number(Some(field)).ok_or_else(|| {
                                error(format!(
                                    "row {row}, column {:?}: {field} is not a number",
                                    columns[col].name
                                ))
                            })?;
                            if v.len() <= row {
                                v.resize(row + 1, f64::NAN);
                            }
                            v[row] = x;
                        }
                        Building::Text(v, _) => {
                            if v.len() <= row {
                                v.resize(row + 1, None);
                            }
                            v[row] = Some(field.as_str().unwrap_or_default().to_string());
                        }
                    }
                }
            }
            _ => {}
        }
    }
    let header = header.ok_or_else(|| error(format!("no {HEADER_METADATA} metadata")))?;
    let rows = time.len();
    let data = data
        .into_iter()
        .map(|b| match b {
            Building::Number(mut v) => {
                v.resize(rows, f64::NAN);
                ColumnData::Number(v)
            }
            Building::Text(v, state) => {
                let mut out = Vec::with_capacity(rows);
                let mut current = String::new();
                for k in 0..rows {
                    match v.get(k).cloned().flatten() {
                        Some(s) if state => current = s,
                        Some(s) => {
                            out.push(s);
                            continue;
                        }
                        None if !state => {
                            out.push(String::new());
                            continue;
                        }
                        None => {}
                    }
                    out.push(current.clone());
                }
                ColumnData::Text(out)
            }
        })
        .collect();
    Ok(McapLog {
        header,
        time,
        columns,
        data,
    })
}

/// What an MCAP file holds, per channel and attachment (for `tact log info`).
#[derive(Debug, Clone, Default)]
pub struct McapSummary {
    /// Per topic, in topic order: its schema's name and how many messages it has.
    pub channels: Vec<(String, String, u64)>,
    /// Per attachment: its name and size in bytes.
    pub attachments: Vec<(String, usize)>,
}

/// Counts the messages of each channel of an MCAP file and lists its attachments; a file
/// cut short is read up to its last whole record.
pub fn mcap_summary(path: &Path) -> Result<McapSummary, LogError> {
    let bytes = std::fs::read(path).map_err(|e| LogError::io(path, e))?;
    let records = mcap::read::ChunkFlattener::new(&bytes).map_err(|e| LogError::Format {
        path: path.to_path_buf(),
        message: format!("not an MCAP file: {e}"),
    })?;
    let mut schemas: HashMap<u16, String> = HashMap::new();
    let mut channels: std::collections::BTreeMap<u16, (String, String, u64)> = Default::default();
    let mut summary = McapSummary::default();
    for record in records.map_while(Result::ok) {
        match record {
            mcap::records::Record::Schema { header, .. } => {
                schemas.insert(header.id, header.name);
            }
            mcap::records::Record::Channel(c) => {
                let schema = schemas.get(&c.schema_id).cloned().unwrap_or_default();
                channels.entry(c.id).or_insert((c.topic, schema, 0));
            }
            mcap::records::Record::Message { header, .. } => {
                if let Some(e) = channels.get_mut(&header.channel_id) {
                    e.2 += 1;
                }
            }
            mcap::records::Record::Attachment { header, data, .. } => {
                summary.attachments.push((header.name, data.len()));
            }
            _ => {}
        }
    }
    summary.channels = channels.into_values().collect();
    summary.channels.sort();
    Ok(summary)
}
