//! A key that takes one table or an array of them (`hand_offer = { … }` or
//! `[[hand_offer]]`), for typed configurations.

use std::fmt;
use std::marker::PhantomData;

use schemars::{json_schema, JsonSchema, Schema, SchemaGenerator};
use serde::de::value::{MapAccessDeserializer, SeqAccessDeserializer};
use serde::de::{MapAccess, SeqAccess, Visitor};
use serde::{Deserialize, Deserializer, Serialize, Serializer};

/// One `T` or an array of them, remembering which was written so that an error names
/// the key as the manifest has it (`hand_offer.frame` or `hand_offer[1].frame`).
///
/// Read through the deserializer it is given, so an error inside keeps its key path.
#[derive(Debug, Clone, PartialEq)]
pub struct OneOrMany<T> {
    /// The items, in manifest order.
    pub items: Vec<T>,
    /// Whether one table was written (not an array).
    pub one: bool,
}

impl<T> Default for OneOrMany<T> {
    fn default() -> Self {
        Self {
            items: Vec::new(),
            one: false,
        }
    }
}

impl<T> OneOrMany<T> {
    /// The key path of item `i` under `key`: `key` for a single table, `key[i]` otherwise.
    pub fn key(&self, key: &str, i: usize) -> String {
        if self.one {
            key.to_string()
        } else {
            format!("{key}[{i}]")
        }
    }
}

impl<'de, T: Deserialize<'de>> Deserialize<'de> for OneOrMany<T> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V<T>(PhantomData<T>);
        impl<'de, T: Deserialize<'de>> Visitor<'de> for V<T> {
            type Value = OneOrMany<T>;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a table or an array of tables")
            }
            fn visit_map<A: MapAccess<'de>>(self, map: A) -> Result<Self::Value, A::Error> {
                T::deserialize(MapAccessDeserializer::new(map)).map(|t| OneOrMany {
                    items: vec![t],
                    one: true,
                })
            }
            fn visit_seq<A: SeqAccess<'de>>(self, seq: A) -> Result<Self::Value, A::Error> {
                Vec::<T>::deserialize(SeqAccessDeserializer::new(seq))
                    .map(|items| OneOrMany { items, one: false })
            }
        }
        d.deserialize_any(V(PhantomData))
    }
}

impl<T: Serialize> Serialize for OneOrMany<T> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match (self.one, self.items.as_slice()) {
            (true, [one]) => one.serialize(s),
            (_, many) => many.serialize(s),
        }
    }
}

impl<T: JsonSchema> JsonSchema for OneOrMany<T> {
    fn schema_name() -> std::borrow::Cow<'static, str> {
        format!("OneOrMany_{}", T::schema_name()).into()
    }

    fn inline_schema() -> bool {
        true
    }

    fn json_schema(g: &mut SchemaGenerator) -> Schema {
        let one = g.subschema_for::<T>();
        json_schema!({ "anyOf": [one, { "type": "array", "items": one }] })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::typed;

    #[derive(Debug, Deserialize)]
    #[serde(deny_unknown_fields)]
    struct Holder {
        offer: OneOrMany<Item>,
    }

    #[derive(Debug, Deserialize)]
    #[serde(deny_unknown_fields)]
    struct Item {
        #[allow(dead_code)]
        when: String,
    }

    fn read(text: &str) -> Result<Holder, crate::config::ConfigError> {
        typed::from_table("agent", &toml::from_str(text).unwrap())
    }

    #[test]
    fn one_table_or_an_array_and_errors_keep_the_path() {
        let h = read("offer = { when = 'a' }").unwrap();
        assert!(h.offer.one);
        assert_eq!(h.offer.key("offer", 0), "offer");
        let h = read("offer = [{ when = 'a' }, { when = 'b' }]").unwrap();
        assert_eq!((h.offer.items.len(), h.offer.one), (2, false));
        assert_eq!(h.offer.key("offer", 1), "offer[1]");
        let e = read("offer = [{ when = 'a' }, { wen = 'b' }]").unwrap_err();
        assert_eq!(e.key, "offer[1].wen");
        let e = read("offer = { wen = 'b' }").unwrap_err();
        assert_eq!(e.key, "offer.wen");
    }
}
