//! Typed reads of the pieces of the `[simulation]` table.

use super::actuator::{EffectSwitches, ServoFeedback};
use tact_framework::config::{ranges, Config, ConfigError};
use tact_framework::robot::BaseLimits;
use tact_framework::robot::ShapeGeometry;
use tact_framework::spatial::Transform;
use toml::Value;

/// The tables of an array-of-tables key (`[[simulation.touches]]`), each as its own config.
pub(crate) fn table_list<'a>(
    cfg: &Config<'a>,
    key: &str,
    owner: &str,
) -> Result<Vec<Config<'a>>, ConfigError> {
    match cfg.get(key) {
        None => Ok(Vec::new()),
        Some(Value::Array(items)) => items
            .iter()
            .enumerate()
            .map(|(i, v)| match v {
                Value::Table(t) => Ok(Config::new(format!("{owner} `{key}[{i}]`"), t)),
                other => Err(cfg.error(
                    &format!("{key}[{i}]"),
                    format!("expected a table, found {}", other.type_str()),
                )),
            })
            .collect(),
        Some(v) => Err(cfg.error(
            key,
            format!("expected an array of tables, found {}", v.type_str()),
        )),
    }
}

/// `effects = { motor, backlash, friction }`, each defaulting to `base`.
pub(crate) fn effects(
    cfg: &Config<'_>,
    key: &str,
    base: EffectSwitches,
) -> Result<EffectSwitches, ConfigError> {
    let Some(t) = cfg.opt_table(key)? else {
        return Ok(base);
    };
    t.check_keys(&["motor", "backlash", "friction"])?;
    Ok(EffectSwitches {
        motor_dynamics: t.opt_bool("motor")?.unwrap_or(base.motor_dynamics),
        backlash: t.opt_bool("backlash")?.unwrap_or(base.backlash),
        friction: t.opt_bool("friction")?.unwrap_or(base.friction),
    })
}

/// `feedback = "motor" | "link"`.
pub(crate) fn feedback(cfg: &Config<'_>) -> Result<Option<ServoFeedback>, ConfigError> {
    match cfg.opt_str("feedback")? {
        None => Ok(None),
        Some("motor") => Ok(Some(ServoFeedback::Motor)),
        Some("link") => Ok(Some(ServoFeedback::Link)),
        Some(other) => Err(cfg.error(
            "feedback",
            format!("unknown servo feedback '{other}' (expected \"motor\" or \"link\")"),
        )),
    }
}

/// `base = { max_speed, max_angular_speed, max_acceleration, max_angular_acceleration }`,
/// each defaulting to `d`'s (the robot module's limits, else [`BaseLimits::GENERIC`]).
pub(crate) fn base_limits(cfg: &Config<'_>, d: BaseLimits) -> Result<BaseLimits, ConfigError> {
    let Some(t) = cfg.opt_table("base")? else {
        return Ok(d);
    };
    t.check_keys(&[
        "max_speed",
        "max_angular_speed",
        "max_acceleration",
        "max_angular_acceleration",
        "bumper_stop",
        "bumper_deceleration",
    ])?;
    Ok(BaseLimits {
        max_speed: t.f64_in("max_speed", d.max_speed, ranges::SPEED)?,
        max_angular_speed: t.f64_in("max_angular_speed", d.max_angular_speed, ranges::SPEED)?,
        max_acceleration: t.f64_in("max_acceleration", d.max_acceleration, ranges::ACCELERATION)?,
        max_angular_acceleration: t.f64_in(
            "max_angular_acceleration",
            d.max_angular_acceleration,
            ranges::ACCELERATION,
        )?,
    })
}

/// `base = { bumper_stop = true, bumper_deceleration = 3.0 }`: the deceleration with which
/// a pressed bumper stops the base, or `None` when bumpers do not stop it.
pub(crate) fn bumper_brake(cfg: &Config<'_>) -> Result<Option<f64>, ConfigError> {
    let d = super::body::DEFAULT_BUMPER_BRAKE;
    let Some(t) = cfg.opt_table("base")? else {
        return Ok(Some(d));
    };
    if !t.opt_bool("bumper_stop")?.unwrap_or(true) {
        return Ok(None);
    }
    Ok(Some(t.f64_in(
        "bumper_deceleration",
        d,
        ranges::ACCELERATION,
    )?))
}

/// A pose from `position = [x, y, z]` (m) and `rpy = [roll, pitch, yaw]` (rad).
pub(crate) fn pose(cfg: &Config<'_>) -> Result<Transform, ConfigError> {
    let p = cfg.opt_finite_array("position", 3)?.unwrap_or(vec![0.0; 3]);
    let r = cfg.opt_finite_array("rpy", 3)?.unwrap_or(vec![0.0; 3]);
    Ok(Transform::from_xyz_rpy(
        [p[0], p[1], p[2]],
        [r[0], r[1], r[2]],
    ))
}

/// An obstacle's geometry: `shape = "box" | "sphere" | "capsule" | "cylinder"` with
/// `half_extents = [3]` (box) or `radius` (+ `half_length` along z).
pub(crate) fn geometry(cfg: &Config<'_>) -> Result<ShapeGeometry, ConfigError> {
    let shape = cfg.str("shape")?;
    // Every size is > 0 (a flat obstacle has no volume to collide with) and ≤ 100 m.
    let positive = |key: &str| cfg.required_f64_in(key, ranges::DISTANCE_THRESHOLD);
    Ok(match shape {
        "box" => {
            let h = cfg
                .opt_f64_array_in("half_extents", 3, ranges::DISTANCE_THRESHOLD)?
                .ok_or_else(|| cfg.error("half_extents", "missing (expected 3 numbers)"))?;
            ShapeGeometry::Box {
                half_extents: [h[0], h[1], h[2]],
            }
        }
        "sphere" => ShapeGeometry::Sphere {
            radius: positive("radius")?,
        },
        "capsule" => ShapeGeometry::Capsule {
            radius: positive("radius")?,
            half_length: positive("half_length")?,
        },
        "cylinder" => ShapeGeometry::Cylinder {
            radius: positive("radius")?,
            half_length: positive("half_length")?,
        },
        other => {
            return Err(cfg.error(
                "shape",
                format!("unknown shape '{other}' (expected box, sphere, capsule or cylinder)"),
            ))
        }
    })
}
