//! The dense QP data type, its validation and its JSON dump format.
//!
//! A [`QpProblem`] is
//!
//! ```text
//! minimise    ½ xᵀ H x + gᵀ x
//! subject to  A_eq x  = b_eq
//!             l ≤ C x ≤ u        (per row; l may be −∞, u may be +∞)
//!             lb ≤ x ≤ ub        (per variable; ±∞ allowed)
//! ```
//!
//! # JSON format
//!
//! One object with the keys `H`, `g`, `A_eq`, `b_eq`, `C`, `l`, `u`, `lb`, `ub` (any other
//! key is an error, so that a misspelt key is not read as an absent part). Matrices are
//! arrays of rows, vectors are arrays of numbers. A part the problem does not have is an
//! empty array (a missing key is read as an empty array too). JSON has no infinity, so in
//! the bound vectors `l`, `u`, `lb`, `ub` the value `null` stands for an absent side:
//! `null` in a lower bound (`l`, `lb`) is −∞, `null` in an upper bound (`u`, `ub`) is +∞.
//! Empty `lb` / `ub` mean "no bounds" (all −∞ / +∞). The number of variables is the length
//! of `g`.
//!
//! Any entry may also be one of the strings `"NaN"`, `"inf"` or `"-inf"`, so that a
//! problem with non-finite entries can be dumped as it was (to find where they came from);
//! reading such a dump reports the first entry that is not allowed, as [`QpProblem::validate`]
//! does.
//!
//! ```json
//! {"H": [[2, 0], [0, 2]], "g": [-2, -5], "A_eq": [], "b_eq": [],
//!  "C": [[1, 1]], "l": [null], "u": [1], "lb": [0, null], "ub": [], }
//! ```
//! (without the trailing comma, which JSON forbids).

use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};
use thiserror::Error;

/// Why a [`QpProblem`] is malformed, or why its JSON could not be read.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ProblemError {
    /// A matrix or vector has the wrong size.
    #[error("QP: `{name}` is {actual} but must be {expected}")]
    Dimension {
        /// The part at fault (`H`, `A_eq`, `l`, ...).
        name: &'static str,
        /// The size it has, e.g. "3×4".
        actual: String,
        /// The size it must have.
        expected: String,
    },
    /// An entry is NaN, or infinite where infinity is not allowed.
    #[error("QP: `{name}` entry {index} is {value}, which is not allowed here")]
    NotFinite {
        /// The part at fault.
        name: &'static str,
        /// Position of the entry ("row 2, column 3" or "5").
        index: String,
        /// The offending value.
        value: f64,
    },
    /// A lower bound exceeds its upper bound.
    #[error("QP: `{lower}[{index}]` = {lo} is greater than `{upper}[{index}]` = {hi}")]
    Crossed {
        /// Name of the lower-bound vector (`l` or `lb`).
        lower: &'static str,
        /// Name of the upper-bound vector (`u` or `ub`).
        upper: &'static str,
        /// Row or variable index.
        index: usize,
        /// Lower value.
        lo: f64,
        /// Upper value.
        hi: f64,
    },
    /// The JSON text is not a QP in the documented format.
    #[error("QP JSON: {0}")]
    Json(String),
}

/// A dense convex quadratic program (see the module documentation for its form).
#[derive(Debug, Clone, PartialEq)]
pub struct QpProblem {
    /// Hessian `H` (n×n, symmetric positive (semi)definite).
    pub h: DMatrix<f64>,
    /// Linear cost `g` (n).
    pub g: DVector<f64>,
    /// Equality matrix `A_eq` (m_eq×n).
    pub a_eq: DMatrix<f64>,
    /// Equality right-hand side `b_eq` (m_eq).
    pub b_eq: DVector<f64>,
    /// Inequality matrix `C` (m×n).
    pub c: DMatrix<f64>,
    /// Row lower bounds `l` (m; −∞ allowed).
    pub l: DVector<f64>,
    /// Row upper bounds `u` (m; +∞ allowed).
    pub u: DVector<f64>,
    /// Variable lower bounds `lb` (n; −∞ allowed).
    pub lb: DVector<f64>,
    /// Variable upper bounds `ub` (n; +∞ allowed).
    pub ub: DVector<f64>,
}

impl QpProblem {
    /// An unconstrained problem `min ½xᵀHx + gᵀx`; add constraints with the `with_*` methods.
    pub fn new(h: DMatrix<f64>, g: DVector<f64>) -> Self {
        let n = g.len();
        QpProblem {
            h,
            g,
            a_eq: DMatrix::zeros(0, n),
            b_eq: DVector::zeros(0),
            c: DMatrix::zeros(0, n),
            l: DVector::zeros(0),
            u: DVector::zeros(0),
            lb: DVector::from_element(n, f64::NEG_INFINITY),
            ub: DVector::from_element(n, f64::INFINITY),
        }
    }

    /// This problem with the equality constraints `A_eq x = b_eq` (replacing any previous ones).
    pub fn with_equalities(mut self, a_eq: DMatrix<f64>, b_eq: DVector<f64>) -> Self {
        self.a_eq = a_eq;
        self.b_eq = b_eq;
        self
    }

    /// This problem with the two-sided rows `l ≤ C x ≤ u` (replacing any previous ones).
    pub fn with_inequalities(mut self, c: DMatrix<f64>, l: DVector<f64>, u: DVector<f64>) -> Self {
        self.c = c;
        self.l = l;
        self.u = u;
        self
    }

    /// This problem with the variable bounds `lb ≤ x ≤ ub` (replacing any previous ones).
    pub fn with_bounds(mut self, lb: DVector<f64>, ub: DVector<f64>) -> Self {
        self.lb = lb;
        self.ub = ub;
        self
    }

    /// Number of variables n.
    pub fn num_vars(&self) -> usize {
        self.g.len()
    }

    /// Number of equality rows m_eq.
    pub fn num_eq(&self) -> usize {
        self.b_eq.len()
    }

    /// Number of two-sided inequality rows m.
    pub fn num_ineq(&self) -> usize {
        self.l.len()
    }

    /// The objective ½xᵀHx + gᵀx at `x`.
    pub fn objective(&self, x: &DVector<f64>) -> f64 {
        // Column by column (H is column-major), so that it allocates nothing.
        let n = x.len();
        let h = self.h.as_slice();
        let mut quad = 0.0;
        for j in 0..n {
            let col = &h[j * n..(j + 1) * n];
            let hx: f64 = col.iter().zip(x.iter()).map(|(a, b)| a * b).sum();
            quad += x[j] * hx;
        }
        0.5 * quad + self.g.dot(x)
    }

    /// The largest constraint violation at `x` (0 when `x` is feasible), in the units of the rows.
    pub fn max_violation(&self, x: &DVector<f64>) -> f64 {
        let mut worst: f64 = 0.0;
        if self.num_eq() > 0 {
            let r = &self.a_eq * x - &self.b_eq;
            worst = worst.max(r.amax());
        }
        if self.num_ineq() > 0 {
            let cx = &self.c * x;
            for i in 0..cx.len() {
                worst = worst.max(self.l[i] - cx[i]).max(cx[i] - self.u[i]);
            }
        }
        for i in 0..x.len() {
            worst = worst.max(self.lb[i] - x[i]).max(x[i] - self.ub[i]);
        }
        worst
    }

    /// Checks sizes, NaN/∞ entries and crossed bounds; the solvers call this first.
    pub fn validate(&self) -> Result<(), ProblemError> {
        self.validate_dimensions()?;
        finite_matrix("H", &self.h)?;
        finite_vector("g", &self.g)?;
        finite_matrix("A_eq", &self.a_eq)?;
        finite_vector("b_eq", &self.b_eq)?;
        finite_matrix("C", &self.c)?;
        bound_pair("l", "u", &self.l, &self.u)?;
        bound_pair("lb", "ub", &self.lb, &self.ub)?;
        Ok(())
    }

    /// Checks only that the sizes of the parts agree with each other.
    pub fn validate_dimensions(&self) -> Result<(), ProblemError> {
        let n = self.num_vars();
        let dim = |name, rows: usize, cols: usize, er: usize, ec: usize| {
            if rows == er && cols == ec {
                Ok(())
            } else {
                Err(ProblemError::Dimension {
                    name,
                    actual: format!("{rows}×{cols}"),
                    expected: format!("{er}×{ec}"),
                })
            }
        };
        dim("H", self.h.nrows(), self.h.ncols(), n, n)?;
        let m_eq = self.b_eq.len();
        dim("A_eq", self.a_eq.nrows(), self.a_eq.ncols(), m_eq, n)?;
        let m = self.l.len();
        dim("C", self.c.nrows(), self.c.ncols(), m, n)?;
        dim("u", self.u.len(), 1, m, 1)?;
        dim("lb", self.lb.len(), 1, n, 1)?;
        dim("ub", self.ub.len(), 1, n, 1)?;
        Ok(())
    }

    /// The problem in the documented JSON format.
    ///
    /// Only the sizes are checked (they must be consistent for the dump to be readable):
    /// NaN or infinite entries and crossed bounds are written as they are, so that a problem
    /// a solver refused can still be dumped and examined.
    pub fn to_json_string(&self) -> Result<String, ProblemError> {
        self.validate_dimensions()?;
        let num = |v: f64| JsonNum(v);
        let rows = |m: &DMatrix<f64>| -> Vec<Vec<JsonNum>> {
            (0..m.nrows())
                .map(|i| m.row(i).iter().copied().map(num).collect())
                .collect()
        };
        let vec = |v: &DVector<f64>| -> Vec<JsonNum> { v.iter().copied().map(num).collect() };
        // The infinity meaning "no side" becomes `null`; an all-absent bound vector is written
        // empty. The other infinity (not allowed) and NaN are kept as strings.
        let side = |v: &DVector<f64>, absent: f64, drop_if_all_absent: bool| {
            if drop_if_all_absent && v.iter().all(|&x| x == absent) {
                return Vec::new();
            }
            v.iter()
                .map(|&x| (x != absent).then_some(JsonNum(x)))
                .collect::<Vec<_>>()
        };
        let j = QpJson {
            h: rows(&self.h),
            g: vec(&self.g),
            a_eq: rows(&self.a_eq),
            b_eq: vec(&self.b_eq),
            c: rows(&self.c),
            l: side(&self.l, f64::NEG_INFINITY, false),
            u: side(&self.u, f64::INFINITY, false),
            lb: side(&self.lb, f64::NEG_INFINITY, true),
            ub: side(&self.ub, f64::INFINITY, true),
        };
        serde_json::to_string(&j).map_err(|e| ProblemError::Json(e.to_string()))
    }

    /// Reads a problem from the documented JSON format, and validates it.
    pub fn from_json_str(s: &str) -> Result<QpProblem, ProblemError> {
        let j: QpJson = serde_json::from_str(s).map_err(|e| ProblemError::Json(e.to_string()))?;
        let n = j.g.len();
        let h = matrix_from_rows("H", &j.h, n)?;
        let a_eq = matrix_from_rows("A_eq", &j.a_eq, n)?;
        let c = matrix_from_rows("C", &j.c, n)?;
        let plain = |v: &[JsonNum]| DVector::from_iterator(v.len(), v.iter().map(|x| x.0));
        let side = |v: &[Option<JsonNum>], inf: f64| {
            DVector::from_iterator(v.len(), v.iter().map(|x| x.map_or(inf, |x| x.0)))
        };
        let full = |v: &[Option<JsonNum>], inf: f64| {
            if v.is_empty() {
                DVector::from_element(n, inf)
            } else {
                side(v, inf)
            }
        };
        let p = QpProblem {
            h,
            g: plain(&j.g),
            a_eq,
            b_eq: plain(&j.b_eq),
            c,
            l: side(&j.l, f64::NEG_INFINITY),
            u: side(&j.u, f64::INFINITY),
            lb: full(&j.lb, f64::NEG_INFINITY),
            ub: full(&j.ub, f64::INFINITY),
        };
        p.validate()?;
        Ok(p)
    }
}

/// A JSON number, or one of the strings `"NaN"`, `"inf"`, `"-inf"` for a non-finite value.
#[derive(Debug, Clone, Copy)]
struct JsonNum(f64);

impl Serialize for JsonNum {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let v = self.0;
        if v.is_finite() {
            s.serialize_f64(v)
        } else if v.is_nan() {
            s.serialize_str("NaN")
        } else if v > 0.0 {
            s.serialize_str("inf")
        } else {
            s.serialize_str("-inf")
        }
    }
}

impl<'de> Deserialize<'de> for JsonNum {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct Visitor;
        impl serde::de::Visitor<'_> for Visitor {
            type Value = JsonNum;
            fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str(r#"a number, or "NaN", "inf" or "-inf""#)
            }
            fn visit_f64<E: serde::de::Error>(self, v: f64) -> Result<JsonNum, E> {
                Ok(JsonNum(v))
            }
            fn visit_i64<E: serde::de::Error>(self, v: i64) -> Result<JsonNum, E> {
                Ok(JsonNum(v as f64))
            }
            fn visit_u64<E: serde::de::Error>(self, v: u64) -> Result<JsonNum, E> {
                Ok(JsonNum(v as f64))
            }
            fn visit_str<E: serde::de::Error>(self, v: &str) -> Result<JsonNum, E> {
                match v {
                    "NaN" => Ok(JsonNum(f64::NAN)),
                    "inf" => Ok(JsonNum(f64::INFINITY)),
                    "-inf" => Ok(JsonNum(f64::NEG_INFINITY)),
                    _ => Err(E::invalid_value(serde::de::Unexpected::Str(v), &self)),
                }
            }
        }
        d.deserialize_any(Visitor)
    }
}

/// The serde mirror of the JSON format.
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct QpJson {
    #[serde(rename = "H", default)]
    h: Vec<Vec<JsonNum>>,
    #[serde(default)]
    g: Vec<JsonNum>,
    #[serde(rename = "A_eq", default)]
    a_eq: Vec<Vec<JsonNum>>,
    #[serde(default)]
    b_eq: Vec<JsonNum>,
    #[serde(rename = "C", default)]
    c: Vec<Vec<JsonNum>>,
    #[serde(default)]
    l: Vec<Option<JsonNum>>,
    #[serde(default)]
    u: Vec<Option<JsonNum>>,
    #[serde(default)]
    lb: Vec<Option<JsonNum>>,
    #[serde(default)]
    ub: Vec<Option<JsonNum>>,
}

fn matrix_from_rows(
    name: &'static str,
    rows: &[Vec<JsonNum>],
    n: usize,
) -> Result<DMatrix<f64>, ProblemError> {
    for (i, r) in rows.iter().enumerate() {
        if r.len() != n {
            return Err(ProblemError::Dimension {
                name,
                actual: format!("row {i} of length {}", r.len()),
                expected: format!("rows of length {n} (the length of `g`)"),
            });
        }
    }
    Ok(DMatrix::from_fn(rows.len(), n, |i, j| rows[i][j].0))
}

/// True when no entry is ±∞ or NaN.
///
/// `0·v` is NaN exactly when `v` is not finite, so a sum of `0·v` tells; with independent
/// partial sums it vectorises, which matters because every solve validates its problem.
fn all_finite(v: &[f64]) -> bool {
    let mut acc = [0.0f64; 8];
    let chunks = v.chunks_exact(8);
    let rest = chunks.remainder();
    for c in chunks {
        for k in 0..8 {
            acc[k] += 0.0 * c[k];
        }
    }
    let tail: f64 = rest.iter().map(|x| 0.0 * x).sum();
    acc.iter().sum::<f64>() + tail == 0.0
}

fn finite_matrix(name: &'static str, m: &DMatrix<f64>) -> Result<(), ProblemError> {
    if all_finite(m.as_slice()) {
        return Ok(());
    }
    match m.as_slice().iter().position(|v| !v.is_finite()) {
        Some(k) => Err(ProblemError::NotFinite {
            name,
            // Column-major storage: flat index k is row k mod nrows, column k div nrows.
            index: format!("row {}, column {}", k % m.nrows(), k / m.nrows()),
            value: m.as_slice()[k],
        }),
        None => Ok(()),
    }
}

fn finite_vector(name: &'static str, v: &DVector<f64>) -> Result<(), ProblemError> {
    match v.iter().position(|x| !x.is_finite()) {
        Some(i) => Err(ProblemError::NotFinite {
            name,
            index: i.to_string(),
            value: v[i],
        }),
        None => Ok(()),
    }
}

/// Lower sides may be −∞ and upper sides +∞, never the other infinity (that would be an
/// unsatisfiable row, which is a modelling error rather than a QP to solve), and never NaN.
fn bound_pair(
    lname: &'static str,
    uname: &'static str,
    lo: &DVector<f64>,
    hi: &DVector<f64>,
) -> Result<(), ProblemError> {
    for i in 0..lo.len() {
        let (a, b) = (lo[i], hi[i]);
        if a.is_nan() || a == f64::INFINITY {
            return Err(ProblemError::NotFinite {
                name: lname,
                index: i.to_string(),
                value: a,
            });
        }
        if b.is_nan() || b == f64::NEG_INFINITY {
            return Err(ProblemError::NotFinite {
                name: uname,
                index: i.to_string(),
                value: b,
            });
        }
        if a > b {
            return Err(ProblemError::Crossed {
                lower: lname,
                upper: uname,
                index: i,
                lo: a,
                hi: b,
            });
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> QpProblem {
        QpProblem::new(
            DMatrix::from_row_slice(2, 2, &[2.0, 0.5, 0.5, 1.0]),
            DVector::from_vec(vec![-1.0, 0.25]),
        )
        .with_equalities(
            DMatrix::from_row_slice(1, 2, &[1.0, 1.0]),
            DVector::from_vec(vec![0.5]),
        )
        .with_inequalities(
            DMatrix::from_row_slice(2, 2, &[1.0, -1.0, 0.3, 2.0]),
            DVector::from_vec(vec![f64::NEG_INFINITY, -1.0]),
            DVector::from_vec(vec![1.0, f64::INFINITY]),
        )
        .with_bounds(
            DVector::from_vec(vec![0.0, f64::NEG_INFINITY]),
            DVector::from_vec(vec![f64::INFINITY, 3.0]),
        )
    }

    #[test]
    fn json_round_trip_preserves_everything_including_infinities() {
        let p = sample();
        let s = p.to_json_string().unwrap();
        assert!(
            s.contains("null"),
            "infinite sides must be written as null: {s}"
        );
        let q = QpProblem::from_json_str(&s).unwrap();
        assert_eq!(p, q);
    }

    #[test]
    fn json_round_trip_of_unconstrained_problem_uses_empty_arrays() {
        let p = QpProblem::new(
            DMatrix::identity(3, 3),
            DVector::from_vec(vec![1.0, 2.0, 3.0]),
        );
        let s = p.to_json_string().unwrap();
        assert!(s.contains("\"lb\":[]") && s.contains("\"A_eq\":[]"), "{s}");
        assert_eq!(QpProblem::from_json_str(&s).unwrap(), p);
    }

    #[test]
    fn json_missing_keys_are_empty_and_documented_example_parses() {
        let s = r#"{"H": [[2, 0], [0, 2]], "g": [-2, -5], "A_eq": [], "b_eq": [],
                    "C": [[1, 1]], "l": [null], "u": [1], "lb": [0, null], "ub": []}"#;
        let p = QpProblem::from_json_str(s).unwrap();
        assert_eq!(p.l[0], f64::NEG_INFINITY);
        assert_eq!(p.lb[1], f64::NEG_INFINITY);
        assert_eq!(p.ub[0], f64::INFINITY);
        let q = QpProblem::from_json_str(r#"{"H": [[1]], "g": [0]}"#).unwrap();
        assert_eq!(q.num_eq() + q.num_ineq(), 0);
    }

    #[test]
    fn validation_names_the_part_at_fault() {
        let mut p = sample();
        p.h[(0, 1)] = f64::NAN;
        let e = p.validate().unwrap_err().to_string();
        assert!(e.contains("`H`"), "{e}");

        let mut p = sample();
        p.l[1] = 5.0;
        p.u[1] = 4.0;
        assert!(matches!(
            p.validate(),
            Err(ProblemError::Crossed {
                lower: "l",
                index: 1,
                ..
            })
        ));

        let mut p = sample();
        p.ub = DVector::zeros(3);
        let e = p.validate().unwrap_err().to_string();
        assert!(e.contains("`ub`") && e.contains("3×1"), "{e}");

        let mut p = sample();
        p.lb[0] = f64::INFINITY;
        assert!(matches!(
            p.validate(),
            Err(ProblemError::NotFinite { name: "lb", .. })
        ));

        let e = QpProblem::from_json_str(r#"{"H": [[1, 2]], "g": [0]}"#)
            .unwrap_err()
            .to_string();
        assert!(e.contains("`H`"), "{e}");
        assert!(QpProblem::from_json_str("{").is_err());
    }

    #[test]
    fn objective_and_violation() {
        let p = sample();
        let x = DVector::from_vec(vec![0.25, 0.25]);
        assert!((p.max_violation(&x)).abs() < 1e-15);
        // ½(2·1/16 + 2·0.5/16 + 1/16) + (−0.25 + 0.0625) = 0.125 − 0.1875
        assert!((p.objective(&x) - (0.125 - 0.1875)).abs() < 1e-15);
    }
}
