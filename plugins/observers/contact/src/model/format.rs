//! Our JSON model format, `tact-error-model` version 1.
//!
//! ```json
//! {
//!   "format": "tact-error-model",
//!   "version": 1,
//!   "kind": "boosted",
//!   "feature_names": ["dq_d", "ddq_d", "tau_d"],
//!   "base_score": 0.0123,
//!   "learning_rate": 0.3,
//!   "trees": [
//!     {"nodes": [
//!       {"feature": 0, "threshold": 0.5, "left": 1, "right": 2, "gain": 3.25},
//!       {"leaf": -0.01},
//!       {"leaf": 0.02}
//!     ]}
//!   ]
//! }
//! ```
//!
//! * `format` and `version` are fixed (`"tact-error-model"`, `1`).
//! * `kind` is `"tree"` (a [`RegressionTree`]: exactly one tree, `base_score` 0,
//!   `learning_rate` 1) or `"boosted"` (a [`BoostedTrees`]).
//! * `feature_names` name the input columns; `feature` in a node indexes this list.
//! * The prediction is `base_score + Σ_trees leaf(x)`. Leaf values already include the
//!   learning rate, which is recorded for provenance only (`null` when unknown, as for
//!   XGBoost imports).
//! * Each tree is a node array, root at index 0. A split node sends `x[feature] < threshold`
//!   to `left`, everything else to `right`; child indices are larger than the node's own.
//!   Optional split fields: `gain` (loss reduction, used for feature importance; default 0)
//!   and `default_left` (where NaN goes; default `false`, i.e. right). A leaf is
//!   `{"leaf": w}`.
//! * Optional `linear` (kind `"boosted"` only): one coefficient per feature, `w`; the
//!   prediction is then `base_score + Σ_k w_k x_k + Σ_trees leaf(x)` (a least-squares
//!   linear base the trees correct, written by `--base linear` training). Absent: `w = 0`.
//! * Optional `input_precision`: `"f64"` (default) or `"f32"` (round features to f32 before
//!   comparing, as XGBoost does; set for XGBoost imports).
//!
//! Numbers are written by serde_json in shortest round-trip form and read back exactly
//! (serde_json's `float_roundtrip` parsing), so a saved and re-loaded model predicts
//! bit-identically.

use std::fs;
use std::path::Path;

use serde::{Deserialize, Serialize};

use super::boosted::{BoostedTrees, InputPrecision};
use super::error::{ModelError, Result};
use super::tree::{Node, RegressionTree, Tree};
use super::ErrorModel;

/// The value of the `format` field.
pub const FORMAT_NAME: &str = "tact-error-model";
/// The value of the `version` field written and accepted.
pub const FORMAT_VERSION: u32 = 1;

/// What a model file contains.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ModelKind {
    /// A single regression tree.
    Tree,
    /// A boosted ensemble.
    Boosted,
}

#[derive(Serialize, Deserialize)]
struct ModelFile {
    format: String,
    version: u32,
    kind: ModelKind,
    feature_names: Vec<String>,
    base_score: f64,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    linear: Vec<f64>,
    learning_rate: Option<f64>,
    #[serde(default, skip_serializing_if = "is_f64_precision")]
    input_precision: InputPrecision,
    trees: Vec<TreeFile>,
}

fn is_f64_precision(p: &InputPrecision) -> bool {
    *p == InputPrecision::F64
}

#[derive(Serialize, Deserialize)]
struct TreeFile {
    nodes: Vec<NodeFile>,
}

#[derive(Default, Serialize, Deserialize)]
struct NodeFile {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    feature: Option<usize>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    threshold: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    left: Option<usize>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    right: Option<usize>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    default_left: Option<bool>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    gain: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    leaf: Option<f64>,
}

impl From<&Tree> for TreeFile {
    fn from(tree: &Tree) -> Self {
        let nodes = tree
            .nodes()
            .iter()
            .map(|node| match *node {
                Node::Split {
                    feature,
                    threshold,
                    left,
                    right,
                    default_left,
                    gain,
                } => NodeFile {
                    feature: Some(feature),
                    threshold: Some(threshold),
                    left: Some(left),
                    right: Some(right),
                    default_left: default_left.then_some(true),
                    gain: Some(gain),
                    leaf: None,
                },
                Node::Leaf { value } => NodeFile {
                    leaf: Some(value),
                    ..NodeFile::default()
                },
            })
            .collect();
        TreeFile { nodes }
    }
}

impl TreeFile {
    fn into_tree(self, index: usize) -> Result<Tree> {
        let nodes = self
            .nodes
            .into_iter()
            .enumerate()
            .map(|(i, n)| {
                let bad =
                    |why: &str| ModelError::InvalidModel(format!("tree {index}, node {i}: {why}"));
                match (n.leaf, n.feature, n.threshold, n.left, n.right) {
                    (Some(value), None, None, None, None) => Ok(Node::Leaf { value }),
                    (None, Some(feature), Some(threshold), Some(left), Some(right)) => {
                        Ok(Node::Split {
                            feature,
                            threshold,
                            left,
                            right,
                            default_left: n.default_left.unwrap_or(false),
                            gain: n.gain.unwrap_or(0.0),
                        })
                    }
                    (Some(_), ..) => Err(bad("a leaf must not have split fields")),
                    _ => Err(bad(
                        "a split needs feature, threshold, left and right (or use {\"leaf\": w})",
                    )),
                }
            })
            .collect::<Result<Vec<_>>>()?;
        Tree::new(nodes).map_err(|e| ModelError::InvalidModel(format!("tree {index}: {e}")))
    }
}

fn to_json(
    kind: ModelKind,
    feature_names: &[String],
    input_precision: InputPrecision,
    trees: &[Tree],
    base_score: f64,
    linear: &[f64],
    learning_rate: Option<f64>,
) -> String {
    let file = ModelFile {
        format: FORMAT_NAME.into(),
        version: FORMAT_VERSION,
        kind,
        feature_names: feature_names.to_vec(),
        base_score,
        linear: linear.to_vec(),
        learning_rate,
        input_precision,
        trees: trees.iter().map(TreeFile::from).collect(),
    };
    // Cannot fail: every float is finite (checked on construction) and keys are strings.
    serde_json::to_string(&file).expect("a model always serialises")
}

fn parse(json: &str) -> Result<(ModelKind, BoostedTrees)> {
    let file: ModelFile = serde_json::from_str(json)?;
    if file.format != FORMAT_NAME {
        return Err(ModelError::InvalidModel(format!(
            "format is {:?}, expected {FORMAT_NAME:?}",
            file.format
        )));
    }
    if file.version != FORMAT_VERSION {
        return Err(ModelError::Unsupported(format!(
            "format version {} (this build reads {FORMAT_VERSION})",
            file.version
        )));
    }
    let trees = file
        .trees
        .into_iter()
        .enumerate()
        .map(|(i, t)| t.into_tree(i))
        .collect::<Result<Vec<_>>>()?;
    let model = BoostedTrees::from_parts(
        trees,
        file.base_score,
        file.learning_rate,
        file.feature_names,
        file.input_precision,
    )?
    .with_linear(file.linear)?;
    Ok((file.kind, model))
}

fn read(path: &Path) -> Result<String> {
    fs::read_to_string(path).map_err(|source| ModelError::Io {
        path: path.to_path_buf(),
        source,
    })
}

fn write(path: &Path, text: &str) -> Result<()> {
    fs::write(path, text).map_err(|source| ModelError::Io {
        path: path.to_path_buf(),
        source,
    })
}

impl BoostedTrees {
    /// Serialises to our JSON format (kind `"boosted"`), compact.
    pub fn to_json(&self) -> String {
        to_json(
            ModelKind::Boosted,
            &self.feature_names,
            self.input_precision,
            &self.trees,
            self.base_score,
            &self.linear,
            self.learning_rate,
        )
    }

    /// Parses our JSON format; a `"tree"` file becomes an ensemble of one tree.
    pub fn from_json(json: &str) -> Result<Self> {
        parse(json).map(|(_, model)| model)
    }

    /// Writes [`BoostedTrees::to_json`] to `path`.
    pub fn save(&self, path: impl AsRef<Path>) -> Result<()> {
        write(path.as_ref(), &self.to_json())
    }

    /// Reads a model written by [`BoostedTrees::save`] (or any file of our format).
    pub fn load(path: impl AsRef<Path>) -> Result<Self> {
        Self::from_json(&read(path.as_ref())?)
    }
}

impl RegressionTree {
    /// Serialises to our JSON format (kind `"tree"`), compact.
    pub fn to_json(&self) -> String {
        to_json(
            ModelKind::Tree,
            &self.feature_names,
            InputPrecision::F64,
            std::slice::from_ref(&self.tree),
            0.0,
            &[],
            Some(1.0),
        )
    }

    /// Parses a `"tree"` file of our format.
    pub fn from_json(json: &str) -> Result<Self> {
        let (kind, mut model) = parse(json)?;
        if kind != ModelKind::Tree {
            return Err(ModelError::InvalidModel(
                "kind is \"boosted\"; load it as BoostedTrees".into(),
            ));
        }
        tree_from_boosted(&mut model)
    }

    /// Writes [`RegressionTree::to_json`] to `path`.
    pub fn save(&self, path: impl AsRef<Path>) -> Result<()> {
        write(path.as_ref(), &self.to_json())
    }

    /// Reads a model written by [`RegressionTree::save`].
    pub fn load(path: impl AsRef<Path>) -> Result<Self> {
        Self::from_json(&read(path.as_ref())?)
    }
}

fn tree_from_boosted(model: &mut BoostedTrees) -> Result<RegressionTree> {
    if model.trees.len() != 1
        || model.base_score != 0.0
        || !model.linear.is_empty()
        || model.input_precision != InputPrecision::F64
    {
        return Err(ModelError::InvalidModel(
            "a \"tree\" model has exactly one tree, base_score 0, no linear term and f64 inputs"
                .into(),
        ));
    }
    RegressionTree::from_tree(
        model.trees.remove(0),
        std::mem::take(&mut model.feature_names),
    )
}

/// Any model of our format, as loaded from a file whose kind is not known in advance.
#[derive(Debug, Clone, PartialEq)]
pub enum SavedModel {
    /// A `"tree"` file.
    Tree(RegressionTree),
    /// A `"boosted"` file.
    Boosted(BoostedTrees),
}

impl SavedModel {
    /// Parses our JSON format, dispatching on `kind`.
    pub fn from_json(json: &str) -> Result<Self> {
        let (kind, mut model) = parse(json)?;
        Ok(match kind {
            ModelKind::Tree => Self::Tree(tree_from_boosted(&mut model)?),
            ModelKind::Boosted => Self::Boosted(model),
        })
    }

    /// Reads a file of our format.
    pub fn load(path: impl AsRef<Path>) -> Result<Self> {
        Self::from_json(&read(path.as_ref())?)
    }

    /// Serialises back to our JSON format.
    pub fn to_json(&self) -> String {
        match self {
            Self::Tree(m) => m.to_json(),
            Self::Boosted(m) => m.to_json(),
        }
    }

    /// Names of the input features, in column order.
    pub fn feature_names(&self) -> &[String] {
        match self {
            Self::Tree(m) => m.feature_names(),
            Self::Boosted(m) => m.feature_names(),
        }
    }
}

impl ErrorModel for SavedModel {
    fn n_features(&self) -> usize {
        match self {
            Self::Tree(m) => m.n_features(),
            Self::Boosted(m) => m.n_features(),
        }
    }

    fn predict(&self, features: &[f64]) -> f64 {
        match self {
            Self::Tree(m) => m.predict(features),
            Self::Boosted(m) => m.predict(features),
        }
    }
}
