//! Typed reads of TOML configuration tables, with errors that name the owner and the key.
//!
//! [`typed`] reads a whole table into a struct: the one way every task, constraint, state,
//! observer, agent and interface reads its configuration.

pub mod gains;
pub mod one_or_many;
pub mod typed;

use crate::fsm::closest_name;
use thiserror::Error;

/// What every unknown-name message ends with (keys, and names of every plugin kind):
/// `; did you mean `closest`?; known: a, b` (the hint only when a name is close enough).
pub fn unknown_tail(name: &str, known: &[&str]) -> String {
    let hint = closest_name(name, known.iter().copied())
        .map(|c| format!("; did you mean `{c}`?"))
        .unwrap_or_default();
    let list = if known.is_empty() {
        "none".to_string()
    } else {
        known.join(", ")
    };
    format!("{hint}; known: {list}")
}

/// A configuration value is missing, of the wrong type, or out of range.
#[derive(Debug, Error, Clone, PartialEq)]
#[error("{owner}: key `{key}`: {message}")]
pub struct ConfigError {
    /// What the table configures (e.g. `task 'posture'`).
    pub owner: String,
    /// The key at fault (dotted path within the table).
    pub key: String,
    /// What is wrong, with the expected type.
    pub message: String,
}

/// The accepted values of a number read from a configuration, with their unit.
///
/// Every bound is finite and every accepted value is finite: NaN and ±∞ never pass.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Range {
    /// The smallest accepted value (or the infimum, when `min_open`).
    pub min: f64,
    /// Whether `min` itself is refused (`(min, max]` rather than `[min, max]`).
    pub min_open: bool,
    /// The largest accepted value.
    pub max: f64,
    /// The unit, for error messages (empty for a pure number).
    pub unit: &'static str,
}

impl Range {
    /// The closed range `[min, max]` in `unit`.
    pub const fn closed(min: f64, max: f64, unit: &'static str) -> Self {
        Self {
            min,
            min_open: false,
            max,
            unit,
        }
    }

    /// The range `(min, max]` in `unit`: `min` itself is refused.
    pub const fn above(min: f64, max: f64, unit: &'static str) -> Self {
        Self {
            min,
            min_open: true,
            max,
            unit,
        }
    }

    /// Whether `v` is finite and inside the range.
    pub fn contains(&self, v: f64) -> bool {
        let low = if self.min_open {
            v > self.min
        } else {
            v >= self.min
        };
        v.is_finite() && low && v <= self.max
    }

    /// `v` if inside the range, else the error message (what was expected, what was found).
    pub fn check(&self, v: f64) -> Result<f64, String> {
        if self.contains(v) {
            Ok(v)
        } else {
            Err(format!("must be {self}, found {}", show_number(v)))
        }
    }
}

impl std::fmt::Display for Range {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let open = if self.min_open { '(' } else { '[' };
        write!(
            f,
            "a finite number in {open}{}, {}]",
            show_number(self.min),
            show_number(self.max)
        )?;
        if !self.unit.is_empty() {
            write!(f, " {}", self.unit)?;
        }
        Ok(())
    }
}

/// A number as a person would write it in a manifest: `1e6` rather than `1000000`.
fn show_number(v: f64) -> String {
    if v != 0.0 && v.is_finite() && (v.abs() >= 1e4 || v.abs() < 1e-3) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

/// The ranges shared by every task, constraint, state, observer and the simulation.
///
/// Each bound has its reason beside it. Keys with a range of their own (a fraction of a
/// joint range, a probability…) declare it where they are read.
pub mod ranges {
    use super::Range;

    /// Largest task stiffness K (1/s²). A task tracked alone moves, under the
    /// controller's semi-implicit step `q ← q + v dt + ½a dt²`, `v ← v + a dt` with
    /// `a = −K e − D v`, as `[e; v dt] ← [[1 − k/2, 1 − d/2], [−k, 1 − d]] [e; v dt]` with
    /// `k = K dt²`, `d = D dt`. Jury's conditions on its trace `2 − k/2 − d` and
    /// determinant `1 − d + k/2` give stability iff `k/2 < d < 2`; with the default
    /// damping `D = 2√K` that is `K dt² < 1`. The period is known only to the controller,
    /// so the cap is the bound at dt = 1 ms, the shortest period of the bundled robots'
    /// real-time loops (NAO's DCM); the controller's output guard catches the rest.
    pub const STIFFNESS: Range = Range::closed(0.0, 1e6, "1/s²");
    /// Largest task damping D (1/s): the stability condition `D dt < 2` above at dt = 1 ms
    /// (which is also `2√K` at the largest stiffness).
    pub const DAMPING: Range = Range::closed(0.0, 2e3, "1/s");
    /// Task weights and per-dimension weights. Weights enter the QP's Hessian as sums
    /// `Σ w JᵀJ`; above 1e8 times a weight-1 task the smaller one falls below half of
    /// the f64's 16 digits and the solver no longer sees it.
    pub const WEIGHT: Range = Range::closed(0.0, 1e8, "");
    /// Durations, timeouts and periods (s): finite so that every wait ends; 1e6 s
    /// (11.6 days) is longer than any experiment, and 1e6 s / 1e-4 s (the shortest
    /// accepted control period) = 1e10 steps still counts exactly in f64.
    pub const DURATION: Range = Range::closed(0.0, 1e6, "s");
    /// A duration that must pass at least once (a sampling period, a segment): 0 would
    /// divide by zero or loop without advancing time.
    pub const PERIOD: Range = Range::above(0.0, 1e6, "s");
    /// Fractions and probabilities: a share of something, so between none and all.
    pub const FRACTION: Range = Range::closed(0.0, 1.0, "");
    /// Joint-space distances (rad): a threshold, tolerance or margin on a joint angle.
    /// It must be > 0 (an exact equality of floats is never reached and the state would
    /// wait forever) and at most 2π (a whole turn; any larger value is a unit mistake).
    pub const ANGLE_THRESHOLD: Range = Range::above(0.0, std::f64::consts::TAU, "rad");
    /// Cartesian distances used as thresholds (m): > 0 for the same reason, ≤ 100 m
    /// (larger than any room the robots work in).
    pub const DISTANCE_THRESHOLD: Range = Range::above(0.0, 100.0, "m");
    /// Cartesian lengths that may be 0 (m): margins, offsets, sizes; ≤ 100 m as above.
    pub const LENGTH: Range = Range::closed(0.0, 100.0, "m");
    /// Joint and Cartesian speed limits (rad/s or m/s): > 0, since a zero limit forbids
    /// any motion; ≤ 1e3, ten times the fastest joint of the bundled URDFs (the human
    /// model's 100 rad/s).
    pub const SPEED: Range = Range::above(0.0, 1e3, "rad/s or m/s");
    /// Acceleration limits (rad/s² or m/s²): > 0 as above; ≤ 1e4, about 1000 g.
    pub const ACCELERATION: Range = Range::above(0.0, 1e4, "rad/s² or m/s²");
}
