//! Typed configuration: a TOML table read into a Rust struct in one step, with the same
//! errors for every task, constraint, state, observer and interface.
//!
//! A type's configuration is a struct that derives `Deserialize` and `JsonSchema`, refuses
//! unknown keys, and checks its numbers through [`Num`]:
//!
//! ```
//! use tact_framework::config::typed::{self, bounds, Num};
//! use serde::{Deserialize, Serialize};
//! use schemars::JsonSchema;
//!
//! /// How a (made-up) reaching task is set.
//! #[derive(Debug, Deserialize, Serialize, JsonSchema)]
//! #[serde(deny_unknown_fields)]
//! struct Reach {
//!     /// The robot that reaches.
//!     robot: String,
//!     /// Convergence stiffness.
//!     #[serde(default = "default_stiffness")]
//!     stiffness: Num<bounds::Stiffness>,
//! }
//! fn default_stiffness() -> Num<bounds::Stiffness> { Num::constant(5.0) }
//!
//! let table: toml::Table = toml::from_str("robot = 'pepper'\nstifness = 2").unwrap();
//! let err = typed::from_table::<Reach>("task 'reach'", &table).unwrap_err();
//! assert_eq!(err.key, "stifness");
//! assert!(err.message.contains("did you mean `stiffness`?"), "{}", err.message);
//!
//! let rows = typed::keys(&typed::schema_for::<Reach>());
//! assert_eq!(rows[1].key, "stiffness");
//! assert_eq!(rows[1].unit, "1/s²");
//! assert_eq!(rows[1].default.as_deref(), Some("5.0"));
//! ```
//!
//! # Why this shape
//! - One path: the keys a type accepts are the fields of its struct, so the list of keys,
//!   the parser, the defaults and the documentation (`tact plugins list --schema NAME`,
//!   the README's tables) cannot drift apart, as hand-kept key lists did.
//! - Ranges live in the type of a field ([`Num<B>`] with a [`Bound`]): the check runs
//!   while parsing, the schema shows the range and the unit, and the value cannot be used
//!   unchecked.
//! - Errors are [`ConfigError`]s whose `key` is the dotted path inside the table
//!   (`targets[1].yaw`), so a manifest can point at the line.

use std::fmt;
use std::marker::PhantomData;

/// Re-exported so that plugin crates derive with the same versions as the host.
pub use schemars;
/// Re-exported so that plugin crates derive with the same versions as the host.
pub use serde;

use schemars::{json_schema, JsonSchema, Schema, SchemaGenerator};
use serde::de::DeserializeOwned;
use serde::{Deserialize, Deserializer, Serialize, Serializer};
use toml::{Table, Value};

use super::{ConfigError, Range};

/// The accepted range of a configuration number, as a type (see [`Num`]).
pub trait Bound: 'static {
    /// The range, with its unit.
    const RANGE: Range;
}

/// Declares a marker type implementing [`Bound`]: `bound!(pub Gain = Range::closed(…));`.
#[macro_export]
macro_rules! bound {
    ($(#[$meta:meta])* $vis:vis $name:ident = $range:expr) => {
        $(#[$meta])*
        #[derive(Debug, Clone, Copy, PartialEq, Eq)]
        $vis struct $name;
        impl $crate::config::typed::Bound for $name {
            const RANGE: $crate::config::Range = $range;
        }
    };
}

/// Markers for the shared ranges of [`super::ranges`] (each documents its reason there).
pub mod bounds {
    use super::super::ranges;
    crate::bound!(
        /// [`ranges::STIFFNESS`].
        pub Stiffness = ranges::STIFFNESS
    );
    crate::bound!(
        /// [`ranges::DAMPING`].
        pub Damping = ranges::DAMPING
    );
    crate::bound!(
        /// [`ranges::WEIGHT`].
        pub Weight = ranges::WEIGHT
    );
    crate::bound!(
        /// [`ranges::DURATION`].
        pub Duration = ranges::DURATION
    );
    crate::bound!(
        /// [`ranges::PERIOD`].
        pub Period = ranges::PERIOD
    );
    crate::bound!(
        /// [`ranges::FRACTION`].
        pub Fraction = ranges::FRACTION
    );
    crate::bound!(
        /// [`ranges::ANGLE_THRESHOLD`].
        pub AngleThreshold = ranges::ANGLE_THRESHOLD
    );
    crate::bound!(
        /// [`ranges::DISTANCE_THRESHOLD`].
        pub DistanceThreshold = ranges::DISTANCE_THRESHOLD
    );
    crate::bound!(
        /// [`ranges::LENGTH`].
        pub Length = ranges::LENGTH
    );
    crate::bound!(
        /// [`ranges::SPEED`].
        pub Speed = ranges::SPEED
    );
    crate::bound!(
        /// [`ranges::ACCELERATION`].
        pub Acceleration = ranges::ACCELERATION
    );
    crate::bound!(
        /// Any finite number (no unit): coordinates, offsets, angles of a target.
        pub Finite = super::super::Range::closed(f64::MIN, f64::MAX, "")
    );
}

/// A configuration number checked against the range of `B` when it is read.
#[derive(Clone, Copy, PartialEq, PartialOrd)]
pub struct Num<B: Bound>(f64, PhantomData<fn() -> B>);

impl<B: Bound> Num<B> {
    /// `v` if it is inside `B`'s range, else the message saying what was expected.
    pub fn new(v: f64) -> Result<Self, String> {
        B::RANGE.check(v).map(|v| Self(v, PhantomData))
    }

    /// A value known in code (a default); [`check_default`] tests that it is in range.
    pub const fn constant(v: f64) -> Self {
        Self(v, PhantomData)
    }

    /// The number.
    pub const fn get(self) -> f64 {
        self.0
    }
}

impl<B: Bound> std::ops::Deref for Num<B> {
    type Target = f64;
    fn deref(&self) -> &f64 {
        &self.0
    }
}

impl<B: Bound> fmt::Debug for Num<B> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        fmt::Debug::fmt(&self.0, f)
    }
}

impl<B: Bound> fmt::Display for Num<B> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        fmt::Display::fmt(&self.0, f)
    }
}

impl<'de, B: Bound> Deserialize<'de> for Num<B> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        // serde's f64 visitor takes TOML integers too (`stiffness = 5`).
        let v = f64::deserialize(d)?;
        Self::new(v).map_err(serde::de::Error::custom)
    }
}

impl<B: Bound> Serialize for Num<B> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_f64(self.0)
    }
}

impl<B: Bound> JsonSchema for Num<B> {
    fn schema_name() -> std::borrow::Cow<'static, str> {
        "Number".into()
    }

    fn inline_schema() -> bool {
        true
    }

    fn json_schema(_: &mut SchemaGenerator) -> Schema {
        let r = B::RANGE;
        let mut s = json_schema!({ "type": "number" });
        if r.min > f64::MIN {
            if r.min_open {
                s.insert("exclusiveMinimum".into(), r.min.into());
            } else {
                s.insert("minimum".into(), r.min.into());
            }
        }
        if r.max < f64::MAX {
            s.insert("maximum".into(), r.max.into());
        }
        if !r.unit.is_empty() {
            s.insert("unit".into(), r.unit.into());
        }
        s
    }
}

/// A number, or one number per dimension, each checked against `B`'s range
/// (`stiffness = 5` or `stiffness = [5, 5, 1]`).
#[derive(Clone, Debug, PartialEq)]
pub enum ScalarOrVec<B: Bound> {
    /// The same value for every dimension.
    One(Num<B>),
    /// One value per dimension.
    Each(Vec<Num<B>>),
}

impl<B: Bound> ScalarOrVec<B> {
    /// The values for `n` dimensions, or what is wrong (an array of another length).
    pub fn values(&self, n: usize) -> Result<Vec<f64>, String> {
        match self {
            ScalarOrVec::One(x) => Ok(vec![x.0; n]),
            ScalarOrVec::Each(v) if v.len() == n => Ok(v.iter().map(|x| x.0).collect()),
            ScalarOrVec::Each(v) => Err(format!(
                "expected a number or an array of {n} numbers, got an array of {}",
                v.len()
            )),
        }
    }
}

impl<'de, B: Bound> Deserialize<'de> for ScalarOrVec<B> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        use serde::de::Error;
        let number = |v: &Value| match v {
            Value::Float(x) => Some(*x),
            Value::Integer(i) => Some(*i as f64),
            _ => None,
        };
        match Value::deserialize(d)? {
            Value::Array(items) => items
                .iter()
                .enumerate()
                .map(|(i, v)| {
                    let x = number(v).ok_or_else(|| {
                        D::Error::custom(format!("[{i}]: expected a number, got {}", v.type_str()))
                    })?;
                    Num::new(x).map_err(|m| D::Error::custom(format!("[{i}]: {m}")))
                })
                .collect::<Result<_, _>>()
                .map(ScalarOrVec::Each),
            v => match number(&v) {
                Some(x) => Num::new(x).map(ScalarOrVec::One).map_err(D::Error::custom),
                None => Err(D::Error::custom(format!(
                    "expected a number or an array of numbers, got {}",
                    v.type_str()
                ))),
            },
        }
    }
}

impl<B: Bound> JsonSchema for ScalarOrVec<B> {
    fn schema_name() -> std::borrow::Cow<'static, str> {
        "NumberOrNumbers".into()
    }

    fn inline_schema() -> bool {
        true
    }

    fn json_schema(g: &mut SchemaGenerator) -> Schema {
        let one = Num::<B>::json_schema(g);
        let mut s = json_schema!({ "anyOf": [one, { "type": "array", "items": one }] });
        // Lifted so that the key's row shows the range and unit of its numbers.
        for k in ["minimum", "exclusiveMinimum", "maximum", "unit"] {
            if let Some(v) = one.get(k) {
                s.insert(k.into(), v.clone());
            }
        }
        s
    }
}

/// Reads `table` as a `T`, refusing keys that are not in `T`'s schema first: the check
/// that `deny_unknown_fields` cannot make for a struct with a `#[serde(flatten)]` field
/// (such as a task's gains), with the same message.
pub fn read<T: DeserializeOwned + JsonSchema>(
    owner: &str,
    table: &Table,
) -> Result<T, ConfigError> {
    let schema = schema_for::<T>();
    if let Some(props) = schema.get("properties").and_then(|p| p.as_object()) {
        let mut known: Vec<&str> = props.keys().map(String::as_str).collect();
        known.sort_unstable();
        if let Some(key) = table.keys().find(|k| !props.contains_key(k.as_str())) {
            return Err(unknown_key(owner, key.clone(), &known));
        }
    }
    from_table(owner, table)
}

/// An unknown `key` among `known`: the closest one as a hint, then every known key.
pub fn unknown_key(owner: &str, key: String, known: &[&str]) -> ConfigError {
    let message = format!("unknown key{}", super::unknown_tail(&key, known));
    ConfigError {
        owner: owner.into(),
        key,
        message,
    }
}

/// Reads `table` as a `T` on behalf of `owner` (`task 'posture'`, used in messages).
///
/// Unknown keys, missing keys, wrong types and out-of-range numbers are errors whose key is
/// the dotted path inside the table; an unknown key gets the closest known one as a hint.
pub fn from_table<T: DeserializeOwned>(owner: &str, table: &Table) -> Result<T, ConfigError> {
    from_value(owner, Value::Table(table.clone()))
}

/// Reads `value` as a `T` (see [`from_table`]).
pub fn from_value<T: DeserializeOwned>(owner: &str, value: Value) -> Result<T, ConfigError> {
    serde_path_to_error::deserialize(value).map_err(|e| {
        let path = e.path().to_string();
        let path = if path == "." { String::new() } else { path };
        describe_error(owner, path, e.into_inner().to_string())
    })
}

/// Turns serde's message into ours: the key at fault and what was expected.
fn describe_error(owner: &str, path: String, message: String) -> ConfigError {
    // toml's errors end with "\nin `key`\n": the key is given apart, in `path`.
    let message = match message.find("\nin `") {
        Some(i) => message[..i].to_string(),
        None => message,
    };
    let join = |base: &str, key: &str| {
        if base.is_empty() {
            key.to_string()
        } else {
            format!("{base}.{key}")
        }
    };
    // serde: "unknown field `x`, expected one of `a`, `b`" / "expected `a`" / "there are no fields"
    if let Some(rest) = message.strip_prefix("unknown field `") {
        if let Some((key, expected)) = rest.split_once('`') {
            let known: Vec<&str> = expected.split('`').skip(1).step_by(2).collect();
            // The path serde reports for an unknown field may already end in it.
            let at = if path == key || path.ends_with(&format!(".{key}")) {
                path.clone()
            } else {
                join(&path, key)
            };
            let mut e = unknown_key(owner, key.to_string(), &known);
            e.key = at;
            return e;
        }
    }
    // serde: "unknown variant `x`, expected `a` or `b`" / "expected one of `a`, `b`, `c`"
    if let Some(rest) = message.strip_prefix("unknown variant `") {
        if let Some((value, expected)) = rest.split_once('`') {
            let known: Vec<&str> = expected.split('`').skip(1).step_by(2).collect();
            return ConfigError {
                owner: owner.into(),
                key: path,
                message: format!(
                    "unknown value `{value}`{}",
                    super::unknown_tail(value, &known)
                ),
            };
        }
    }
    // serde: "invalid length 1, expected an array of length 3"
    if let Some(rest) = message.strip_prefix("invalid length ") {
        if let Some((found, expected)) = rest.split_once(", expected ") {
            // `an array of length 3`, `3 elements in sequence`: the count is what matters.
            let count = expected
                .split(|c: char| !c.is_ascii_digit())
                .find(|t| !t.is_empty());
            // toml says only `fewer elements in array` when a fixed-size array gets too many.
            let expected = match count {
                Some(n) => format!("{n} entries"),
                None if expected.starts_with("fewer elements") => "fewer entries".to_string(),
                None => expected.to_string(),
            };
            return ConfigError {
                owner: owner.into(),
                key: path,
                message: format!("expected {expected}, found {found}"),
            };
        }
    }
    if let Some(rest) = message.strip_prefix("missing field `") {
        if let Some((key, _)) = rest.split_once('`') {
            return ConfigError {
                owner: owner.into(),
                key: join(&path, key),
                message: "missing (required)".into(),
            };
        }
    }
    if let Some(rest) = message.strip_prefix("invalid type: ") {
        if let Some((found, expected)) = rest.split_once(", expected ") {
            // The TOML deserializer appends "\nin `key`\n": the key is in the path already.
            let expected = expected.split('\n').next().unwrap_or(expected);
            return ConfigError {
                owner: owner.into(),
                key: path,
                message: format!(
                    "expected {}, found {}",
                    toml_expected(expected),
                    toml_found(found)
                ),
            };
        }
    }
    ConfigError {
        owner: owner.into(),
        key: path,
        message,
    }
}

/// serde's name of an expected type in TOML's words (`f64` → `a number`).
fn toml_expected(expected: &str) -> String {
    match expected {
        "f64" | "f32" => "a number".into(),
        "a sequence" => "an array".into(),
        "a map" => "a table".into(),
        e if e.starts_with("struct ") => "a table".into(),
        "u8" | "u16" | "u32" | "u64" | "usize" | "i8" | "i16" | "i32" | "i64" | "isize" => {
            "an integer".into()
        }
        e if e.starts_with("a nonzero") => "an integer > 0".into(),
        e => e.to_string(),
    }
}

/// serde's description of a found value (`string "x"`, `floating point `1.5``) as the TOML
/// type's name.
fn toml_found(found: &str) -> &'static str {
    match found.split([' ', '`', '"']).next().unwrap_or("") {
        "string" | "char" => "string",
        "integer" => "integer",
        "floating" => "float",
        "boolean" => "boolean",
        "sequence" => "array",
        "map" => "table",
        _ => "another type",
    }
}

/// The JSON schema of `T`, nested types inlined so that every key is visible at once.
pub fn schema_for<T: JsonSchema>() -> Schema {
    let mut settings = schemars::generate::SchemaSettings::draft07();
    settings.inline_subschemas = true;
    settings.into_generator().into_root_schema_for::<T>()
}

/// One key of a configuration, as `tact plugins list --schema` and the README show it.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct KeyDoc {
    /// Dotted path (`completion.eval`).
    pub key: String,
    /// Type as a person reads it (`number`, `string`, `array of number`, `one of a, b`).
    pub ty: String,
    /// Whether the key must be given.
    pub required: bool,
    /// The default, as TOML, when there is one.
    pub default: Option<String>,
    /// The unit of a number (empty if none).
    pub unit: String,
    /// The accepted range of a number (`[0, 1e6]`), empty if any value of the type is.
    pub range: String,
    /// The field's doc comment (first paragraph).
    pub doc: String,
}

/// The keys of a configuration schema, nested tables flattened to dotted paths.
pub fn keys(schema: &Schema) -> Vec<KeyDoc> {
    let mut out = Vec::new();
    if let Some(obj) = schema.as_object() {
        let value = serde_json::Value::Object(obj.clone());
        collect(&value, "", &mut out);
    }
    out
}

fn collect(schema: &serde_json::Value, prefix: &str, out: &mut Vec<KeyDoc>) {
    let Some(props) = schema.get("properties").and_then(|p| p.as_object()) else {
        return;
    };
    let required: Vec<&str> = schema
        .get("required")
        .and_then(|r| r.as_array())
        .map(|r| r.iter().filter_map(|v| v.as_str()).collect())
        .unwrap_or_default();
    let defaults = schema.get("default");
    for (name, prop) in props {
        let key = if prefix.is_empty() {
            name.clone()
        } else {
            format!("{prefix}.{name}")
        };
        let prop = non_null(prop);
        let default = prop
            .get("default")
            .or_else(|| defaults.and_then(|d| d.get(name)))
            .filter(|d| !d.is_null())
            .map(show_toml);
        out.push(KeyDoc {
            key: key.clone(),
            ty: type_of(prop),
            required: required.contains(&name.as_str()),
            default,
            unit: prop
                .get("unit")
                .and_then(|u| u.as_str())
                .unwrap_or_default()
                .to_string(),
            range: range_of(prop),
            doc: prop
                .get("description")
                .and_then(|d| d.as_str())
                .map(|d| d.split("\n\n").next().unwrap_or("").replace('\n', " "))
                .unwrap_or_default(),
        });
        // Nested tables, arrays of tables (`touches[].robot`) and tables of tables keyed
        // by a name (`robots.<name>.drive`) list their keys too.
        let table_of = |s: Option<&'_ serde_json::Value>| {
            s.map(non_null)
                .filter(|s| s.get("properties").is_some())
                .cloned()
        };
        if prop.get("properties").is_some() {
            collect(prop, &key, out);
        } else if let Some(items) = table_of(prop.get("items")) {
            collect(&items, &format!("{key}[]"), out);
        } else if let Some(values) = table_of(prop.get("additionalProperties")) {
            collect(&values, &format!("{key}.<name>"), out);
        }
    }
}

/// The non-null branch of an `Option`'s schema (`anyOf: [T, null]`), else `s` itself.
fn non_null(s: &serde_json::Value) -> &serde_json::Value {
    if let Some(any) = s.get("anyOf").and_then(|a| a.as_array()) {
        let rest: Vec<&serde_json::Value> = any
            .iter()
            .filter(|b| b.get("type").and_then(|t| t.as_str()) != Some("null"))
            .collect();
        if rest.len() == 1 {
            return rest[0];
        }
    }
    s
}

fn type_of(s: &serde_json::Value) -> String {
    if let Some(values) = s.get("enum").and_then(|e| e.as_array()) {
        let v: Vec<String> = values
            .iter()
            .filter(|v| !v.is_null())
            .map(show_toml)
            .collect();
        return format!("one of {}", v.join(", "));
    }
    if let Some(branches) = s
        .get("oneOf")
        .or_else(|| s.get("anyOf"))
        .and_then(|o| o.as_array())
    {
        let v: Vec<String> = branches
            .iter()
            .filter(|b| b.get("type").and_then(|t| t.as_str()) != Some("null"))
            .map(|b| match b.get("const") {
                Some(c) => show_toml(c),
                None => type_of(b),
            })
            .collect();
        let all_constants = branches
            .iter()
            .filter(|b| b.get("type").and_then(|t| t.as_str()) != Some("null"))
            .all(|b| b.get("const").is_some() || b.get("enum").is_some());
        return if all_constants {
            format!("one of {}", v.join(", ").replace("one of ", ""))
        } else {
            v.join(" or ")
        };
    }
    let base = match s.get("type") {
        Some(serde_json::Value::String(t)) => t.clone(),
        Some(serde_json::Value::Array(ts)) => ts
            .iter()
            .filter_map(|t| t.as_str())
            .filter(|t| *t != "null")
            .collect::<Vec<_>>()
            .join(" or "),
        _ => "any".into(),
    };
    match base.as_str() {
        "array" => match s.get("items") {
            Some(items) => {
                let n = s.get("minItems").filter(|m| Some(*m) == s.get("maxItems"));
                match n {
                    Some(n) => format!("array of {n} {}", type_of(items)),
                    None => format!("array of {}", type_of(items)),
                }
            }
            None => "array".into(),
        },
        "object" if s.get("properties").is_some() => "table".into(),
        "object" => match s.get("additionalProperties") {
            Some(v) if v.is_object() => format!("table of {}", type_of(v)),
            _ => "table".into(),
        },
        "integer" => "integer".into(),
        other => other.to_string(),
    }
}

fn range_of(s: &serde_json::Value) -> String {
    let num = |k: &str| s.get(k).and_then(|v| v.as_f64());
    let show = |v: f64| {
        if v != 0.0 && (v.abs() >= 1e4 || v.abs() < 1e-3) {
            format!("{v:e}")
        } else {
            format!("{v}")
        }
    };
    let (low, open) = match (num("minimum"), num("exclusiveMinimum")) {
        (Some(m), _) => (Some(m), false),
        (None, Some(m)) => (Some(m), true),
        _ => (None, false),
    };
    match (low, num("maximum")) {
        (None, None) => String::new(),
        (low, high) => format!(
            "{}{}, {}]",
            if open { '(' } else { '[' },
            low.map(show).unwrap_or_else(|| "-∞".into()),
            high.map(show).unwrap_or_else(|| "∞".into())
        ),
    }
}

/// A JSON value written as TOML would write it (`"sliding"`, `[0, 1]`, `5.0`).
fn show_toml(v: &serde_json::Value) -> String {
    match v {
        serde_json::Value::String(s) => format!("\"{s}\""),
        serde_json::Value::Number(n) => match n.as_f64() {
            Some(f) if n.is_f64() && f.fract() == 0.0 && f.abs() < 1e15 => format!("{f:.1}"),
            _ => n.to_string(),
        },
        serde_json::Value::Array(a) => {
            format!(
                "[{}]",
                a.iter().map(show_toml).collect::<Vec<_>>().join(", ")
            )
        }
        serde_json::Value::Object(o) if o.is_empty() => "{}".into(),
        serde_json::Value::Object(o) => format!(
            "{{ {} }}",
            o.iter()
                .map(|(k, v)| format!("{k} = {}", show_toml(v)))
                .collect::<Vec<_>>()
                .join(", ")
        ),
        other => other.to_string(),
    }
}

/// The keys of `T` as a Markdown table (key, type, default, unit and range, description),
/// the form the README's configuration tables take.
pub fn markdown_table(keys: &[KeyDoc]) -> String {
    let mut s =
        String::from("| key | type | default | range | description |\n|---|---|---|---|---|\n");
    for k in keys {
        let default = match (&k.default, k.required) {
            (Some(d), _) => format!("`{d}`"),
            (None, true) => "required".into(),
            (None, false) => "—".into(),
        };
        let range = match (k.range.is_empty(), k.unit.is_empty()) {
            (true, true) => String::new(),
            (true, false) => k.unit.clone(),
            (false, true) => k.range.clone(),
            (false, false) => format!("{} {}", k.range, k.unit),
        };
        s.push_str(&format!(
            "| `{}` | {} | {} | {} | {} |\n",
            k.key,
            k.ty,
            default,
            range,
            k.doc.replace('|', "\\|")
        ));
    }
    s
}

/// Checks that every default of `T` passes `T`'s own parsing (a default written in code
/// skips the range check of [`Num::new`]): parses an empty table, or `required` keys only.
pub fn check_default<T: DeserializeOwned>(required: &Table) -> Result<T, ConfigError> {
    from_table("default", required)
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde::{Deserialize, Serialize};

    /// A stand-in configuration with each kind of field the built-in types use.
    #[derive(Debug, Deserialize, Serialize, JsonSchema, PartialEq)]
    #[serde(deny_unknown_fields)]
    struct Sample {
        /// The robot.
        robot: String,
        /// Convergence stiffness.
        #[serde(default = "five")]
        stiffness: Num<bounds::Stiffness>,
        /// Optional weight.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        weight: Option<Num<bounds::Weight>>,
        /// A nested table.
        #[serde(default)]
        completion: Completion,
        /// A choice.
        #[serde(default)]
        kind: Kind,
        /// Targets.
        #[serde(default)]
        targets: Vec<Target>,
    }

    #[derive(Debug, Default, Deserialize, Serialize, JsonSchema, PartialEq)]
    #[serde(deny_unknown_fields)]
    struct Completion {
        /// Error norm below which the task is done.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        eval: Option<Num<bounds::DistanceThreshold>>,
    }

    #[derive(Debug, Default, Deserialize, Serialize, JsonSchema, PartialEq)]
    #[serde(rename_all = "lowercase")]
    enum Kind {
        /// Held.
        #[default]
        Fixed,
        /// Slides.
        Sliding,
    }

    #[derive(Debug, Deserialize, Serialize, JsonSchema, PartialEq)]
    #[serde(deny_unknown_fields)]
    struct Target {
        /// Yaw (rad).
        yaw: Num<bounds::Finite>,
    }

    fn five() -> Num<bounds::Stiffness> {
        Num::constant(5.0)
    }

    fn parse(text: &str) -> Result<Sample, ConfigError> {
        from_table("task 't'", &toml::from_str(text).unwrap())
    }

    #[test]
    fn a_valid_table_reads_with_defaults() {
        let s = parse("robot = 'pepper'\nweight = 10").unwrap();
        assert_eq!(s.robot, "pepper");
        assert_eq!(s.stiffness.get(), 5.0);
        assert_eq!(
            s.weight.map(Num::get),
            Some(10.0),
            "an integer reads as a number"
        );
        assert_eq!(s.kind, Kind::Fixed);
    }

    #[test]
    fn errors_name_the_key_path() {
        let e = parse("robot = 'p'\nstifness = 1").unwrap_err();
        assert_eq!((e.owner.as_str(), e.key.as_str()), ("task 't'", "stifness"));
        assert!(
            e.message
                .starts_with("unknown key; did you mean `stiffness`?; known: robot, stiffness"),
            "{}",
            e.message
        );

        let e = parse("stiffness = 1").unwrap_err();
        assert_eq!(
            (e.key.as_str(), e.message.as_str()),
            ("robot", "missing (required)")
        );

        let e = parse("robot = 'p'\nstiffness = 2e6").unwrap_err();
        assert_eq!(e.key, "stiffness");
        assert!(e.message.contains("[0, 1e6] 1/s²"), "{}", e.message);

        let e = parse("robot = 'p'\nstiffness = nan").unwrap_err();
        assert!(e.message.contains("found NaN"), "{}", e.message);

        let e = parse("robot = 'p'\ncompletion = { evall = 1 }").unwrap_err();
        assert_eq!(e.key, "completion.evall");

        let e = parse("robot = 'p'\ncompletion = { eval = 0 }").unwrap_err();
        assert_eq!(e.key, "completion.eval");

        let e = parse("robot = 'p'\ntargets = [{ yaw = 0 }, { yaww = 1 }]").unwrap_err();
        assert_eq!(e.key, "targets[1].yaww");

        let e = parse("robot = 'p'\nkind = 'slidin'").unwrap_err();
        assert_eq!(e.key, "kind");
        assert_eq!(
            e.message,
            "unknown value `slidin`; did you mean `sliding`?; known: fixed, sliding"
        );

        let e = parse("robot = 3").unwrap_err();
        assert_eq!(e.key, "robot");
        assert_eq!(e.message, "expected a string, found integer");
        let e = parse("robot = 'p'\nstiffness = 'stiff'").unwrap_err();
        assert_eq!(e.message, "expected a number, found string");
    }

    #[test]
    fn the_schema_lists_every_key_with_type_default_and_range() {
        let rows = keys(&schema_for::<Sample>());
        let get = |k: &str| {
            rows.iter()
                .find(|r| r.key == k)
                .unwrap_or_else(|| panic!("{k}: {rows:#?}"))
        };
        assert!(get("robot").required);
        assert_eq!(get("robot").ty, "string");
        let s = get("stiffness");
        assert_eq!(
            (s.ty.as_str(), s.unit.as_str(), s.range.as_str()),
            ("number", "1/s²", "[0, 1e6]")
        );
        assert_eq!(s.default.as_deref(), Some("5.0"));
        assert_eq!(s.doc, "Convergence stiffness.");
        assert!(!get("weight").required);
        assert_eq!(get("weight").ty, "number");
        assert_eq!(get("completion.eval").range, "(0, 100]");
        assert_eq!(get("kind").ty, "one of \"fixed\", \"sliding\"");
        assert_eq!(get("targets").ty, "array of table");
        // The keys of an array's tables follow it.
        assert_eq!(get("targets[].yaw").doc, "Yaw (rad).");
        let md = markdown_table(&rows);
        assert!(
            md.contains(
                "| `stiffness` | number | `5.0` | [0, 1e6] 1/s² | Convergence stiffness. |"
            ),
            "{md}"
        );
    }
}
