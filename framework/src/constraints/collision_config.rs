//! The `collision` constraint's manifest table, typed: robots, pairs (as arrays or
//! tables), environment shapes and the pairs' default distances.

use std::fmt;

use schemars::{json_schema, JsonSchema, Schema, SchemaGenerator};
use serde::de::value::MapAccessDeserializer;
use serde::de::{DeserializeSeed, MapAccess, SeqAccess, Visitor};
use serde::{Deserialize, Deserializer, Serialize, Serializer};

use super::collision::{CollisionConstraint, CollisionPair, EnvironmentShape};
use crate::collision::Shape;
use crate::config::typed::{bounds, Bound, Num};
use crate::config::{ConfigError, Range};
use crate::plugin::ConstraintType;
use crate::robot::ShapeGeometry;
use crate::spatial::Transform;

crate::bound!(
    /// Interaction and security distances (m): 0 is allowed for the security distance
    /// (the surfaces may touch), 10 m is beyond the reach of any bundled robot.
    pub PairDistance = Range::closed(0.0, 10.0, "m")
);
crate::bound!(
    /// The damper's speed ξ and its offset (m/s): 0 means automatic (ξ) or none (offset);
    /// bounded like a speed limit.
    pub DamperSpeed = Range::closed(0.0, 1e3, "m/s")
);

/// How a `collision` constraint is set (`[[constraints]] type = "collision"`).
#[derive(Debug, Clone, Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct CollisionConstraintConfig {
    /// The robot whose shapes are the pairs' first shapes.
    pub robot: String,
    /// The robot whose shapes the pairs' second shapes are looked up in (after the
    /// environment; default: `robot` itself).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub other_robot: Option<String>,
    /// Pairs kept apart: `[first, second]`, `[first, second, interaction, security]`,
    /// `[first, second, interaction, security, damping]` or a table with those keys
    /// (`prefix*` matches every shape with that prefix).
    #[serde(default)]
    pub pairs: Vec<PairConfig>,
    /// Also keep the robot module's self-collision pairs apart.
    #[serde(default)]
    pub self_collisions: bool,
    /// Static shapes of the environment that pairs may name.
    #[serde(default)]
    pub environment: Vec<EnvironmentConfig>,
    /// Interaction distance `d_i` of pairs that give none: constrained below it.
    #[serde(default = "interaction")]
    pub interaction: Num<PairDistance>,
    /// Security distance `d_s` of pairs that give none: never closer.
    #[serde(default = "security")]
    pub security: Num<PairDistance>,
    /// Damping ξ of pairs that give none (0: automatic, from the approach speed).
    #[serde(default = "zero_speed")]
    pub damping: Num<DamperSpeed>,
    /// Speed added to the automatic damping.
    #[serde(default = "damping_offset")]
    pub damping_offset: Num<DamperSpeed>,
}

fn interaction() -> Num<PairDistance> {
    Num::constant(0.05)
}
fn security() -> Num<PairDistance> {
    Num::constant(0.01)
}
fn zero_speed() -> Num<DamperSpeed> {
    Num::constant(0.0)
}
fn damping_offset() -> Num<DamperSpeed> {
    Num::constant(0.1)
}

/// One pair as written; the distances it leaves out come from the constraint's keys.
#[derive(Debug, Clone, PartialEq)]
pub struct PairConfig {
    /// A shape of the constraint's robot.
    pub first: String,
    /// An environment shape, else a shape of `other_robot` (or of the robot itself).
    pub second: String,
    /// Interaction distance `d_i`.
    pub interaction: Option<Num<PairDistance>>,
    /// Security distance `d_s`.
    pub security: Option<Num<PairDistance>>,
    /// Damping ξ (0: automatic).
    pub damping: Option<Num<DamperSpeed>>,
}

/// What a pair array must look like (the message of every malformed one).
const PAIR_SHAPES: &str =
    "expected [first, second] or [first, second, interaction, security(, damping)] or a table";

/// Entry `what` of a pair array, a number checked against `B`'s range; the message
/// says which entry it is (the key path ends in its index).
struct Entry<B>(&'static str, std::marker::PhantomData<B>);

impl<'de, B: Bound> DeserializeSeed<'de> for Entry<B> {
    type Value = Num<B>;
    fn deserialize<D: Deserializer<'de>>(self, d: D) -> Result<Num<B>, D::Error> {
        use serde::de::Error;
        let v = f64::deserialize(d).map_err(|_| D::Error::custom(PAIR_SHAPES))?;
        Num::new(v).map_err(|m| D::Error::custom(format!("{} {m}", self.0)))
    }
}

fn entry<B>(what: &'static str) -> Entry<B> {
    Entry(what, std::marker::PhantomData)
}

impl<'de> Deserialize<'de> for PairConfig {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        /// The table form, with the derived reader's key checks.
        #[derive(Deserialize)]
        #[serde(deny_unknown_fields)]
        struct Table {
            first: String,
            second: String,
            #[serde(default)]
            interaction: Option<Num<PairDistance>>,
            #[serde(default)]
            security: Option<Num<PairDistance>>,
            #[serde(default)]
            damping: Option<Num<DamperSpeed>>,
        }
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = PairConfig;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str(PAIR_SHAPES)
            }
            fn visit_map<A: MapAccess<'de>>(self, map: A) -> Result<PairConfig, A::Error> {
                let t = Table::deserialize(MapAccessDeserializer::new(map))?;
                Ok(PairConfig {
                    first: t.first,
                    second: t.second,
                    interaction: t.interaction,
                    security: t.security,
                    damping: t.damping,
                })
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<PairConfig, A::Error> {
                use serde::de::Error;
                let bad = || A::Error::custom(PAIR_SHAPES);
                let name = |s: Option<String>| s.ok_or_else(bad);
                let first = name(seq.next_element::<String>().map_err(|_| bad())?)?;
                let second = name(seq.next_element::<String>().map_err(|_| bad())?)?;
                let interaction = seq.next_element_seed(entry::<PairDistance>("interaction"))?;
                let security = match interaction {
                    Some(_) => Some(
                        seq.next_element_seed(entry::<PairDistance>("security"))?
                            .ok_or_else(bad)?,
                    ),
                    None => None,
                };
                let damping = match security {
                    Some(_) => seq.next_element_seed(entry::<DamperSpeed>("damping"))?,
                    None => None,
                };
                if seq.next_element::<toml::Value>()?.is_some() {
                    return Err(bad());
                }
                Ok(PairConfig {
                    first,
                    second,
                    interaction,
                    security,
                    damping,
                })
            }
        }
        d.deserialize_any(V)
    }
}

impl Serialize for PairConfig {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        #[derive(Serialize)]
        struct Table<'a> {
            first: &'a str,
            second: &'a str,
            #[serde(skip_serializing_if = "Option::is_none")]
            interaction: Option<f64>,
            #[serde(skip_serializing_if = "Option::is_none")]
            security: Option<f64>,
            #[serde(skip_serializing_if = "Option::is_none")]
            damping: Option<f64>,
        }
        Table {
            first: &self.first,
            second: &self.second,
            interaction: self.interaction.map(Num::get),
            security: self.security.map(Num::get),
            damping: self.damping.map(Num::get),
        }
        .serialize(s)
    }
}

impl JsonSchema for PairConfig {
    fn schema_name() -> std::borrow::Cow<'static, str> {
        "CollisionPair".into()
    }

    fn inline_schema() -> bool {
        true
    }

    fn json_schema(_: &mut SchemaGenerator) -> Schema {
        json_schema!({
            "anyOf": [
                { "type": "array", "items": { "type": ["string", "number"] },
                  "minItems": 2, "maxItems": 5 },
                { "type": "object" }
            ]
        })
    }
}

/// The kinds of environment shape.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize, JsonSchema)]
#[serde(rename_all = "lowercase")]
pub enum EnvironmentKind {
    /// A sphere of `radius`.
    Sphere,
    /// A capsule of `radius` along z, `half_length` between its caps' centres.
    Capsule,
    /// A cylinder of `radius` along z, `half_length` long each way.
    Cylinder,
    /// A box of `size` (full extents) or `half_extents`.
    Box,
}

/// A static shape of the environment (`[[constraints.environment]]`).
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct EnvironmentConfig {
    /// The name pairs use.
    pub name: String,
    /// The kind of shape.
    #[serde(rename = "type")]
    pub kind: EnvironmentKind,
    /// Radius of a sphere, capsule or cylinder (> 0).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub radius: Option<Num<bounds::DistanceThreshold>>,
    /// Half length of a capsule or cylinder along z (may be 0).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub half_length: Option<Num<bounds::Length>>,
    /// A box's full extents along x, y, z.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub size: Option<[Num<bounds::Length>; 3]>,
    /// A box's half extents along x, y, z.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub half_extents: Option<[Num<bounds::Length>; 3]>,
    /// Position of the shape frame in the world (m).
    #[serde(default = "zero3")]
    pub xyz: [Num<bounds::Finite>; 3],
    /// Orientation of the shape frame in the world, roll-pitch-yaw (rad).
    #[serde(default = "zero3")]
    pub rpy: [Num<bounds::Finite>; 3],
}

fn zero3() -> [Num<bounds::Finite>; 3] {
    [Num::constant(0.0); 3]
}

fn values<B: Bound>(v: &[Num<B>; 3]) -> [f64; 3] {
    [*v[0], *v[1], *v[2]]
}

impl EnvironmentConfig {
    /// The shape, or the error (its key relative to the shape's table, and the message).
    fn shape(&self) -> Result<EnvironmentShape, (&'static str, String)> {
        let kind = format!("{:?}", self.kind).to_lowercase();
        let missing = |key: &'static str| (key, format!("missing (a {kind} needs `{key}`)"));
        let radius = || self.radius.map(Num::get).ok_or_else(|| missing("radius"));
        let half_length = || {
            self.half_length
                .map(Num::get)
                .ok_or_else(|| missing("half_length"))
        };
        let geometry = match self.kind {
            EnvironmentKind::Sphere => ShapeGeometry::Sphere { radius: radius()? },
            EnvironmentKind::Capsule => ShapeGeometry::Capsule {
                radius: radius()?,
                half_length: half_length()?,
            },
            EnvironmentKind::Cylinder => ShapeGeometry::Cylinder {
                radius: radius()?,
                half_length: half_length()?,
            },
            EnvironmentKind::Box => {
                let half = match (&self.size, &self.half_extents) {
                    (Some(s), None) => values(s).map(|x| x / 2.0),
                    (None, Some(h)) => values(h),
                    _ => {
                        return Err((
                            "size",
                            "give exactly one of `size` and `half_extents`".into(),
                        ))
                    }
                };
                ShapeGeometry::Box { half_extents: half }
            }
        };
        let shape = Shape::new(&self.name, &geometry).map_err(|e| ("type", e.to_string()))?;
        Ok(EnvironmentShape {
            name: self.name.clone(),
            shape,
            pose: Transform::from_xyz_rpy(values(&self.xyz), values(&self.rpy)),
        })
    }
}

impl ConstraintType for CollisionConstraint {
    const TYPE_NAME: &'static str = "collision";
    type Config = CollisionConstraintConfig;

    fn build(name: &str, c: CollisionConstraintConfig) -> Result<Self, ConfigError> {
        let error = |key: String, message: String| ConfigError {
            owner: format!("constraint '{name}'"),
            key,
            message,
        };
        if *c.security >= *c.interaction {
            return Err(error(
                "security".into(),
                "must be smaller than `interaction`".into(),
            ));
        }
        let mut k = CollisionConstraint::new(name, &c.robot);
        if let Some(other) = &c.other_robot {
            k = k.with_other_robot(other);
        }
        if c.self_collisions {
            k = k.with_self_collisions();
        }
        k.damping_offset = *c.damping_offset;
        for (i, e) in c.environment.iter().enumerate() {
            let shape = e
                .shape()
                .map_err(|(key, m)| error(format!("environment[{i}].{key}"), m))?;
            k = k.with_environment(shape);
        }
        for (i, p) in c.pairs.iter().enumerate() {
            let pair = CollisionPair {
                first: p.first.clone(),
                second: p.second.clone(),
                interaction: p.interaction.unwrap_or(c.interaction).get(),
                security: p.security.unwrap_or(c.security).get(),
                damping: p.damping.unwrap_or(c.damping).get(),
            };
            if pair.interaction <= pair.security {
                return Err(error(
                    format!("pairs[{i}]"),
                    "need interaction > security".into(),
                ));
            }
            k = k.with_pair(pair);
        }
        if k.pairs.is_empty() && !k.self_collisions {
            return Err(error(
                "pairs".into(),
                "no pair: give `pairs` or `self_collisions = true`".into(),
            ));
        }
        Ok(k)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::typed;

    fn build(text: &str) -> Result<CollisionConstraint, ConfigError> {
        let table: toml::Table = toml::from_str(text).unwrap();
        let c = typed::read::<CollisionConstraintConfig>("constraint 'c'", &table)?;
        CollisionConstraint::build("c", c)
    }

    #[test]
    fn pairs_read_as_arrays_or_tables_with_the_constraints_defaults() {
        let k = build(
            "robot = 'r'\ninteraction = 0.2\npairs = [['a', 'b'], ['a', 'c', 0.3, 0.02, 1], \
             { first = 'a', second = 'd', security = 0.05 }]",
        )
        .unwrap();
        let p: Vec<(f64, f64, f64)> = k
            .pairs
            .iter()
            .map(|p| (p.interaction, p.security, p.damping))
            .collect();
        // Pair 0 takes every default (0.2 given, 0.01 and 0 built in); pair 1 gives all
        // three; pair 2 only its security distance.
        assert_eq!(p, [(0.2, 0.01, 0.0), (0.3, 0.02, 1.0), (0.2, 0.05, 0.0)]);
    }

    #[test]
    fn a_typo_in_a_pair_table_names_its_path_and_the_closest_key() {
        let e = build(
            "robot = 'r'\npairs = [['a', 'b'], { first = 'a', second = 'b', interactoin = 0.1 }]",
        )
        .unwrap_err();
        assert_eq!(e.key, "pairs[1].interactoin");
        assert!(
            e.message.contains("did you mean `interaction`?"),
            "{}",
            e.message
        );
    }

    #[test]
    fn a_malformed_pair_array_is_refused_at_its_entry() {
        let e = build("robot = 'r'\npairs = [['a', 'b', 0.1]]").unwrap_err();
        assert_eq!(
            (e.key.as_str(), e.message.as_str()),
            ("pairs[0]", PAIR_SHAPES)
        );
        let e = build("robot = 'r'\npairs = [['a', 'b', 20, 0.01]]").unwrap_err();
        assert_eq!(e.key, "pairs[0][2]");
        // 20 m is beyond PairDistance's 10 m.
        assert!(
            e.message.starts_with("interaction must be"),
            "{}",
            e.message
        );
        let e = build("robot = 'r'\npairs = [['a', 'b', 0.01, 0.02]]").unwrap_err();
        assert_eq!(
            (e.key.as_str(), e.message.as_str()),
            ("pairs[0]", "need interaction > security")
        );
    }

    #[test]
    fn environment_shapes_need_their_sizes() {
        let e = build("robot = 'r'\npairs = [['a', 'b']]\nenvironment = [{ name = 'b', type = 'capsule', radius = 0.1 }]")
            .unwrap_err();
        assert_eq!(e.key, "environment[0].half_length");
        let e = build("robot = 'r'\npairs = [['a', 'b']]\nenvironment = [{ name = 'b', type = 'box', size = [1, 1, 1], rpy = [0, 0, 0], xzy = [0, 0, 0] }]")
            .unwrap_err();
        assert_eq!(e.key, "environment[0].xzy");
        assert!(e.message.contains("did you mean `xyz`?"), "{}", e.message);
        let k = build("robot = 'r'\npairs = [['a', 'b']]\nenvironment = [{ name = 'b', type = 'box', size = [1, 2, 4] }]")
            .unwrap();
        assert_eq!(k.environment[0].name, "b");
        // Triples are three numbers, no fewer, no more.
        let env = |xyz: &str| {
            build(&format!("robot = 'r'\npairs = [['a', 'b']]\nenvironment = [{{ name = 'b', type = 'sphere', radius = 0.1, xyz = {xyz} }}]"))
        };
        let e = env("[0, 0]").unwrap_err();
        assert_eq!(
            (e.key.as_str(), e.message.as_str()),
            ("environment[0].xyz", "expected 3 entries, found 2")
        );
        let e = env("[0, 0, 0, 0]").unwrap_err();
        assert_eq!(
            (e.key.as_str(), e.message.as_str()),
            ("environment[0].xyz", "expected fewer entries, found 4")
        );
    }
}
