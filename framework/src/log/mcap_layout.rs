//! How the columns of a log map onto MCAP channels, and the JSON their messages carry.
//!
//! Numeric columns are grouped by the name before their last dot: `pepper.q.HeadYaw` is
//! field `HeadYaw` of topic `/pepper/q`, `task.posture.error_norm` field `error_norm` of
//! `/task/posture`. Every group is published every row. Each string column is a topic of
//! its own (`/fsm/state`, message `{"value": …}`): a state is published when it changes,
//! an event on the rows it happens in (and also on `/events` as a `foxglove.Log`). The
//! exact time of each row is on `/tact/time` (`{"t": …}`), written last in the row. A
//! channel's metadata `columns` (a JSON list) names the log column of each field, in row
//! order, and `units` their units, so a reader needs no naming rule. Numbers are written
//! in Rust's shortest round-trip form; `NaN` as `null`, ±∞ as the strings `"inf"`, `"-inf"`.

use super::{ColumnInfo, ColumnKind};
use std::collections::{BTreeMap, HashMap};
use std::io::Write;

/// Topic of the exact row times.
pub const TIME_TOPIC: &str = "/tact/time";
/// Name of the metadata record that holds the header (`header.json`'s content).
pub const HEADER_METADATA: &str = "tact-header";

/// JSON schema of `foxglove.FrameTransforms` (the field names of Foxglove's well-known schema).
pub const FRAME_TRANSFORMS_SCHEMA: &str = r#"{
  "title": "foxglove.FrameTransforms",
  "description": "An array of FrameTransform messages",
  "type": "object",
  "properties": {
    "transforms": {
      "type": "array",
      "items": {
        "title": "foxglove.FrameTransform",
        "type": "object",
        "properties": {
          "timestamp": {"type": "object", "properties": {"sec": {"type": "integer"}, "nsec": {"type": "integer"}}},
          "parent_frame_id": {"type": "string"},
          "child_frame_id": {"type": "string"},
          "translation": {"type": "object", "properties": {"x": {"type": "number"}, "y": {"type": "number"}, "z": {"type": "number"}}},
          "rotation": {"type": "object", "properties": {"x": {"type": "number"}, "y": {"type": "number"}, "z": {"type": "number"}, "w": {"type": "number"}}}
        }
      }
    }
  }
}"#;

/// JSON schema of `foxglove.Log` (the field names of Foxglove's well-known schema).
pub const LOG_SCHEMA: &str = r#"{
  "title": "foxglove.Log",
  "description": "A log message",
  "type": "object",
  "properties": {
    "timestamp": {"type": "object", "properties": {"sec": {"type": "integer"}, "nsec": {"type": "integer"}}},
    "level": {"type": "integer", "description": "0 unknown, 1 debug, 2 info, 3 warning, 4 error, 5 fatal"},
    "message": {"type": "string"},
    "name": {"type": "string"},
    "file": {"type": "string"},
    "line": {"type": "integer"}
  }
}"#;

/// A topic of numeric columns.
pub(crate) struct NumberGroup {
    pub topic: String,
    /// Per field: `"name":` as JSON (with a leading comma after the first), the index in
    /// the numeric row, the column name and its unit.
    fields: Vec<(Vec<u8>, usize, String, String)>,
}

impl NumberGroup {
    pub fn schema_name(&self) -> String {
        format!("tact{}", self.topic.replace('/', "."))
    }

    /// A JSON schema listing the fields, each a number with its unit as description.
    pub fn schema(&self) -> String {
        let properties: serde_json::Map<String, serde_json::Value> = self
            .fields
            .iter()
            .map(|(_, _, name, unit)| {
                let field = name.rsplit_once('.').map_or(name.as_str(), |(_, f)| f);
                let field = if self.single() { "value" } else { field };
                (
                    field.to_string(),
                    serde_json::json!({"type": ["number", "null", "string"], "description": unit}),
                )
            })
            .collect();
        serde_json::json!({"title": self.schema_name(), "type": "object", "properties": properties})
            .to_string()
    }

    /// True for a group made of one column under its own full name (field `value`).
    fn single(&self) -> bool {
        self.fields.len() == 1 && self.fields[0].0 == b"{\"value\":"
    }

    pub fn metadata(&self) -> BTreeMap<String, String> {
        let names: Vec<&str> = self.fields.iter().map(|f| f.2.as_str()).collect();
        let units: Vec<&str> = self.fields.iter().map(|f| f.3.as_str()).collect();
        BTreeMap::from([
            ("columns".to_string(), serde_json::json!(names).to_string()),
            ("units".to_string(), serde_json::json!(units).to_string()),
        ])
    }

    /// `{"field": value, …}` of this row.
    pub fn write_json(&self, out: &mut Vec<u8>, numbers: &[f64]) {
        for (key, index, _, _) in &self.fields {
            out.extend_from_slice(key);
            write_number(out, numbers[*index]);
        }
        out.push(b'}');
    }
}

/// A topic of one string column.
pub(crate) struct TextChannel {
    pub topic: String,
    pub name: String,
    /// Index among the string columns.
    pub slot: usize,
    pub kind: ColumnKind,
}

impl TextChannel {
    pub fn schema_name(&self) -> String {
        format!("tact{}", self.topic.replace('/', "."))
    }

    pub fn schema(&self) -> String {
        let description = match self.kind {
            ColumnKind::Event => "an event, published on the step it happens",
            _ => "a state, published when it changes",
        };
        serde_json::json!({
            "title": self.schema_name(),
            "type": "object",
            "properties": {"value": {"type": "string", "description": description}},
        })
        .to_string()
    }

    pub fn metadata(&self) -> BTreeMap<String, String> {
        BTreeMap::from([
            (
                "columns".to_string(),
                serde_json::json!([self.name]).to_string(),
            ),
            ("kind".to_string(), self.kind.as_str().to_string()),
        ])
    }
}

/// The channels of a log's columns.
pub(crate) struct Layout {
    pub numbers: Vec<NumberGroup>,
    pub texts: Vec<TextChannel>,
}

fn topic_of(prefix: &str) -> String {
    format!("/{}", prefix.replace('.', "/"))
}

fn json_key(first: bool, field: &str) -> Vec<u8> {
    let mut key = Vec::new();
    key.push(if first { b'{' } else { b',' });
    // Serialising a string into a Vec cannot fail.
    let _ = serde_json::to_writer(&mut key, field);
    key.push(b':');
    key
}

impl Layout {
    pub fn new(columns: &[ColumnInfo]) -> Self {
        let mut numbers: Vec<NumberGroup> = Vec::new();
        let mut by_topic: HashMap<String, usize> = HashMap::new();
        let mut texts = Vec::new();
        let (mut n, mut s) = (0, 0);
        for c in columns {
            if c.kind.is_text() {
                texts.push(TextChannel {
                    topic: topic_of(&c.name),
                    name: c.name.clone(),
                    slot: s,
                    kind: c.kind,
                });
                s += 1;
                continue;
            }
            let (prefix, field) = c.name.rsplit_once('.').unwrap_or((c.name.as_str(), ""));
            let topic = topic_of(prefix);
            let taken = |g: &NumberGroup| {
                g.fields
                    .iter()
                    .any(|f| f.2.rsplit_once('.').map(|(_, x)| x) == Some(field))
            };
            let own = field.is_empty() || by_topic.get(&topic).is_some_and(|&g| taken(&numbers[g]));
            if own {
                // A name without a dot, or whose field another column of the topic
                // already has: a topic of its own, field `value`.
                numbers.push(NumberGroup {
                    topic: topic_of(&c.name),
                    fields: vec![(json_key(true, "value"), n, c.name.clone(), c.unit.clone())],
                });
            } else if let Some(&g) = by_topic.get(&topic) {
                let key = json_key(false, field);
                numbers[g]
                    .fields
                    .push((key, n, c.name.clone(), c.unit.clone()));
            } else {
                by_topic.insert(topic.clone(), numbers.len());
                numbers.push(NumberGroup {
                    topic,
                    fields: vec![(json_key(true, field), n, c.name.clone(), c.unit.clone())],
                });
            }
            n += 1;
        }
        Self { numbers, texts }
    }
}

/// A number as JSON: shortest round-trip form, `null` for NaN, `"inf"`/`"-inf"`.
pub(crate) fn write_number(out: &mut Vec<u8>, v: f64) {
    if v.is_finite() {
        // Writing into a Vec cannot fail.
        let _ = write!(out, "{v:?}");
    } else if v.is_nan() {
        out.extend_from_slice(b"null");
    } else if v > 0.0 {
        out.extend_from_slice(b"\"inf\"");
    } else {
        out.extend_from_slice(b"\"-inf\"");
    }
}

/// The value of a JSON field written by [`write_number`].
pub(crate) fn read_number(v: Option<&serde_json::Value>) -> Option<f64> {
    match v? {
        serde_json::Value::Null => Some(f64::NAN),
        serde_json::Value::Number(n) => n.as_f64(),
        serde_json::Value::String(s) => match s.as_str() {
            "inf" => Some(f64::INFINITY),
            "-inf" => Some(f64::NEG_INFINITY),
            "NaN" => Some(f64::NAN),
            _ => None,
        },
        _ => None,
    }
}

fn write_stamp(out: &mut Vec<u8>, ns: u64) {
    let _ = write!(
        out,
        "{{\"sec\":{},\"nsec\":{}}}",
        ns / 1_000_000_000,
        ns % 1_000_000_000
    );
}

/// A `foxglove.Log` message (level info) for event `name` with text `value`.
pub(crate) fn write_log_json(out: &mut Vec<u8>, ns: u64, name: &str, value: &str) {
    out.extend_from_slice(b"{\"timestamp\":");
    write_stamp(out, ns);
    out.extend_from_slice(b",\"level\":2,\"message\":");
    let _ = serde_json::to_writer(&mut *out, value);
    out.extend_from_slice(b",\"name\":");
    let _ = serde_json::to_writer(&mut *out, name);
    out.extend_from_slice(b",\"file\":\"\",\"line\":0}");
}

/// Pose components as JSON numbers: single precision is far below a millimetre at a
/// robot's scale and halves the size of the transforms.
fn write_f32(out: &mut Vec<u8>, v: f64) {
    let v = v as f32;
    if v.is_finite() {
        let _ = write!(out, "{v:?}");
    } else {
        // A 3D view cannot place a non-finite pose; 0 keeps the message valid.
        out.extend_from_slice(b"0.0");
    }
}

fn write_transform(
    out: &mut Vec<u8>,
    ns: u64,
    parent: &str,
    child: &str,
    p: &[f64; 7],
    first: bool,
) {
    out.extend_from_slice(if first {
        b"{\"timestamp\":"
    } else {
        b",{\"timestamp\":"
    });
    write_stamp(out, ns);
    out.extend_from_slice(b",\"parent_frame_id\":");
    let _ = serde_json::to_writer(&mut *out, parent);
    out.extend_from_slice(b",\"child_frame_id\":");
    let _ = serde_json::to_writer(&mut *out, child);
    for (i, key) in [
        ",\"translation\":{\"x\":",
        ",\"y\":",
        ",\"z\":",
        "},\"rotation\":{\"x\":",
        ",\"y\":",
        ",\"z\":",
        ",\"w\":",
    ]
    .iter()
    .enumerate()
    {
        out.extend_from_slice(key.as_bytes());
        write_f32(out, p[i]);
    }
    out.extend_from_slice(b"}}");
}

/// A `foxglove.FrameTransforms` message: each body in its parent (frames `robot/link`; a
/// root body in `world`), and with `fixed` the links merged into bodies too.
pub(crate) fn write_transforms_json(
    out: &mut Vec<u8>,
    ns: u64,
    trees: &[super::mcap_writer::FrameTree],
    poses: &[[f64; 7]],
    fixed: bool,
) {
    out.extend_from_slice(b"{\"transforms\":[");
    let mut first = true;
    let mut k = 0;
    let mut parent = String::new();
    let mut child = String::new();
    for tree in trees {
        let name = |buf: &mut String, body: usize| {
            buf.clear();
            buf.push_str(&tree.robot);
            buf.push('/');
            buf.push_str(&tree.bodies[body]);
        };
        for body in 0..tree.bodies.len() {
            if body == 0 {
                parent.clear();
                parent.push_str("world");
            } else {
                name(&mut parent, tree.parents[body]);
            }
            name(&mut child, body);
            write_transform(out, ns, &parent, &child, &poses[k], first);
            first = false;
            k += 1;
        }
        if fixed {
            for (frame, body, placement) in &tree.frames {
                name(&mut parent, *body);
                child.clear();
                child.push_str(&tree.robot);
                child.push('/');
                child.push_str(frame);
                if child != parent {
                    write_transform(out, ns, &parent, &child, placement, first);
                    first = false;
                }
            }
        }
    }
    out.extend_from_slice(b"]}");
}

#[cfg(test)]
mod tests {
    use super::*;

    fn col(name: &str, kind: ColumnKind) -> ColumnInfo {
        ColumnInfo {
            name: name.into(),
            unit: "rad".into(),
            kind,
        }
    }

    #[test]
    fn groups_by_prefix_and_keeps_clashes_apart() {
        let layout = Layout::new(&[
            col("pepper.q.HeadYaw", ColumnKind::Number),
            col("fsm.state", ColumnKind::State),
            col("pepper.q.HeadPitch", ColumnKind::Number),
            col("speed", ColumnKind::Number),
            // Same topic `/a/b` and field `c` as the next one: it must get its own topic.
            col("a/b.c", ColumnKind::Number),
            col("a.b.c", ColumnKind::Number),
        ]);
        let topics: Vec<&str> = layout.numbers.iter().map(|g| g.topic.as_str()).collect();
        assert_eq!(topics, ["/pepper/q", "/speed", "/a/b", "/a/b/c"]);
        let mut json = Vec::new();
        layout.numbers[0].write_json(&mut json, &[0.5, f64::NAN, 1.0, 2.0, 3.0]);
        // HeadYaw is row entry 0, HeadPitch entry 1 (NaN → null).
        assert_eq!(
            String::from_utf8(json).unwrap(),
            r#"{"HeadYaw":0.5,"HeadPitch":null}"#
        );
        assert_eq!(layout.texts[0].topic, "/fsm/state");
    }

    #[test]
    fn numbers_round_trip() {
        for v in [
            0.012,
            -3.0,
            1.5e-9,
            1e300,
            f64::INFINITY,
            f64::NEG_INFINITY,
            0.1 + 0.2,
        ] {
            let mut out = Vec::new();
            write_number(&mut out, v);
            let parsed: serde_json::Value = serde_json::from_slice(&out).unwrap();
            assert_eq!(
                read_number(Some(&parsed)).unwrap().to_bits(),
                v.to_bits(),
                "{v}"
            );
        }
        let mut out = Vec::new();
        write_number(&mut out, f64::NAN);
        assert!(read_number(Some(&serde_json::from_slice(&out).unwrap()))
            .unwrap()
            .is_nan());
    }
}
