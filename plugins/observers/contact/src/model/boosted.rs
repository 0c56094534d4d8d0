//! Gradient-boosted regression trees (thesis Ch. 2), XGBoost-style second-order boosting
//! with squared loss.
//!
//! Loss `½(ŷ − y)²`, so per row the gradient is `g = ŷ − y` and the hessian `h = 1`. The
//! ensemble starts from `base_score = mean(y)`; round `t` grows a tree on the current
//! gradients (gain `G_L²/(H_L+λ) + G_R²/(H_R+λ) − G²/(H+λ)`, split kept only if the gain
//! exceeds `γ` and both children have hessian sum ≥ `min_child_weight`), gives each leaf
//! `η · (−G/(H+λ))` and adds it. Stored leaf values already include `η`, so a prediction is
//! `base_score + Σ_trees leaf`, summed in tree order, exactly as during training.
//!
//! Optionally ([`BoostParams::linear_base`]) the ensemble starts from a least-squares linear
//! model `base_score + w·x` instead of the mean, and the trees fit what it leaves. Trees
//! predict a constant beyond the range they were grown on; the linear part keeps growing
//! there, which matters for a tracking error that scales with speed, load and acceleration.

use serde::{Deserialize, Serialize};

use super::dataset::Dataset;
use super::error::{ModelError, Result};
use super::tree::{accumulate, grow, GrowParams, Presorted, Tree};
use super::ErrorModel;

/// Hyper-parameters of [`BoostedTrees::fit`]; the defaults are the thesis's (Ch. 2).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BoostParams {
    /// Number of boosting rounds (trees), N = 50.
    pub n_trees: usize,
    /// Shrinkage η applied to every leaf, 0.3.
    pub learning_rate: f64,
    /// Maximum tree depth (root = depth 0), 8.
    pub max_depth: usize,
    /// L2 regularisation λ of the leaf weights, 1 (XGBoost's default).
    pub lambda: f64,
    /// Minimum gain γ for a split to be kept, 0 (XGBoost's default).
    pub gamma: f64,
    /// Minimum hessian sum (= row count for squared loss) per child, 1 (XGBoost's default).
    pub min_child_weight: f64,
    /// Start from a least-squares linear model of the features instead of the mean target.
    pub linear_base: bool,
}

impl Default for BoostParams {
    fn default() -> Self {
        Self {
            n_trees: 50,
            learning_rate: 0.3,
            max_depth: 8,
            lambda: 1.0,
            gamma: 0.0,
            min_child_weight: 1.0,
            linear_base: false,
        }
    }
}

impl BoostParams {
    /// Checks that every parameter is finite and in range.
    pub fn validate(&self) -> Result<()> {
        let bad = |what: &str| Err(ModelError::InvalidParameter(what.to_string()));
        if !(self.learning_rate.is_finite() && self.learning_rate > 0.0) {
            return bad("learning_rate must be finite and > 0");
        }
        if !(self.lambda.is_finite() && self.lambda >= 0.0) {
            return bad("lambda must be finite and >= 0");
        }
        if !(self.gamma.is_finite() && self.gamma >= 0.0) {
            return bad("gamma must be finite and >= 0");
        }
        if !(self.min_child_weight.is_finite() && self.min_child_weight >= 0.0) {
            return bad("min_child_weight must be finite and >= 0");
        }
        Ok(())
    }
}

/// How input features are rounded before they are compared with thresholds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum InputPrecision {
    /// Compare the f64 features as given (models trained here).
    #[default]
    F64,
    /// Round every feature to f32 first, as XGBoost does (models imported from XGBoost).
    F32,
}

/// An additive ensemble of regression trees: `base_score + w·x + Σ tree(x)` (`w` empty: 0).
#[derive(Debug, Clone, PartialEq)]
pub struct BoostedTrees {
    pub(crate) trees: Vec<Tree>,
    pub(crate) base_score: f64,
    pub(crate) linear: Vec<f64>,
    pub(crate) learning_rate: Option<f64>,
    pub(crate) feature_names: Vec<String>,
    pub(crate) input_precision: InputPrecision,
}

impl BoostedTrees {
    /// Trains an ensemble on `data` (see the module docs for the algorithm).
    pub fn fit(data: &Dataset, params: &BoostParams) -> Result<Self> {
        params.validate()?;
        let pre = Presorted::new(data)?;
        let n = data.n_rows();
        let (base_score, linear) = if params.linear_base {
            least_squares(data)?
        } else {
            (data.targets.iter().sum::<f64>() / n as f64, Vec::new())
        };
        let grow_params = GrowParams {
            max_depth: params.max_depth,
            lambda: params.lambda,
            gamma: params.gamma,
            min_child_weight: params.min_child_weight,
            min_samples_leaf: 1,
            leaf_scale: params.learning_rate,
        };
        let mut prediction: Vec<f64> = data
            .features
            .iter()
            .map(|x| base_score + dot(&linear, x))
            .collect();
        let mut grad = vec![0.0; n];
        let hess = vec![1.0; n];
        let mut leaf_of_row = vec![0.0; n];
        let mut trees = Vec::with_capacity(params.n_trees);
        for _ in 0..params.n_trees {
            for ((g, p), y) in grad.iter_mut().zip(&prediction).zip(&data.targets) {
                *g = p - y;
            }
            let tree = grow(&pre, &grad, &hess, &grow_params, &mut leaf_of_row);
            for (p, leaf) in prediction.iter_mut().zip(&leaf_of_row) {
                *p += leaf;
            }
            trees.push(tree);
        }
        Ok(Self {
            trees,
            base_score,
            linear,
            learning_rate: Some(params.learning_rate),
            feature_names: data.feature_names.clone(),
            input_precision: InputPrecision::F64,
        })
    }

    /// Assembles an ensemble from parts, checking that every tested feature has a name.
    pub fn from_parts(
        trees: Vec<Tree>,
        base_score: f64,
        learning_rate: Option<f64>,
        feature_names: Vec<String>,
        input_precision: InputPrecision,
    ) -> Result<Self> {
        if !base_score.is_finite() {
            return Err(ModelError::InvalidModel("non-finite base_score".into()));
        }
        if learning_rate.is_some_and(|lr| !lr.is_finite()) {
            return Err(ModelError::InvalidModel("non-finite learning_rate".into()));
        }
        let n_names = feature_names.len();
        if let Some(f) = trees
            .iter()
            .filter_map(Tree::max_feature)
            .max()
            .filter(|&f| f >= n_names)
        {
            return Err(ModelError::InvalidModel(format!(
                "a tree tests feature {f} but only {} names are given",
                feature_names.len()
            )));
        }
        Ok(Self {
            trees,
            base_score,
            linear: Vec::new(),
            learning_rate,
            feature_names,
            input_precision,
        })
    }

    /// Adds a linear term `w·x` to the base (one coefficient per feature; empty: none).
    pub fn with_linear(mut self, linear: Vec<f64>) -> Result<Self> {
        if !linear.is_empty() && linear.len() != self.feature_names.len() {
            return Err(ModelError::InvalidModel(format!(
                "{} linear coefficients for {} features",
                linear.len(),
                self.feature_names.len()
            )));
        }
        if linear.iter().any(|w| !w.is_finite()) {
            return Err(ModelError::InvalidModel(
                "non-finite linear coefficient".into(),
            ));
        }
        self.linear = linear;
        Ok(self)
    }

    /// The trees, in boosting order.
    pub fn trees(&self) -> &[Tree] {
        &self.trees
    }

    /// The constant the sum of tree outputs starts from (mean target when trained here).
    pub fn base_score(&self) -> f64 {
        self.base_score
    }

    /// The linear coefficients of the base, one per feature (empty when the base is constant).
    pub fn linear(&self) -> &[f64] {
        &self.linear
    }

    /// The learning rate used in training (`None` if unknown, e.g. for XGBoost imports).
    pub fn learning_rate(&self) -> Option<f64> {
        self.learning_rate
    }

    /// Names of the input features, in column order.
    pub fn feature_names(&self) -> &[String] {
        &self.feature_names
    }

    /// How features are rounded before comparison.
    pub fn input_precision(&self) -> InputPrecision {
        self.input_precision
    }

    /// Total gain per feature over all splits of all trees (XGBoost's `total_gain`).
    pub fn feature_importance(&self) -> Vec<f64> {
        let mut importance = vec![0.0; self.feature_names.len()];
        for tree in &self.trees {
            tree.add_gain_importance(&mut importance);
        }
        importance
    }

    /// The prediction of the first `n_trees` trees only (all of them if `n_trees` is larger).
    pub fn predict_n(&self, features: &[f64], n_trees: usize) -> f64 {
        debug_assert_eq!(features.len(), self.feature_names.len());
        let trees = &self.trees[..n_trees.min(self.trees.len())];
        let start = self.base_score + dot(&self.linear, features);
        match self.input_precision {
            InputPrecision::F64 => accumulate(trees, start, |j| features[j]),
            InputPrecision::F32 => accumulate(trees, start, |j| f64::from(features[j] as f32)),
        }
    }

    /// The prediction after each tree: element `t` uses trees `0..=t`.
    pub fn staged_predict(&self, features: &[f64]) -> Vec<f64> {
        let mut sum = self.base_score + dot(&self.linear, features);
        self.trees
            .iter()
            .map(|tree| {
                sum += self.tree_output(tree, features);
                sum
            })
            .collect()
    }

    #[inline]
    fn tree_output(&self, tree: &Tree, features: &[f64]) -> f64 {
        match self.input_precision {
            InputPrecision::F64 => tree.predict(features),
            InputPrecision::F32 => tree.predict_by(|j| f64::from(features[j] as f32)),
        }
    }
}

/// `w·x` (0 for an empty `w`).
#[inline]
fn dot(w: &[f64], x: &[f64]) -> f64 {
    w.iter().zip(x).map(|(w, x)| w * x).sum()
}

/// The least-squares fit `y ≈ b + w·x` over the rows of `data`: `(b, w)`.
///
/// Solved on centred columns scaled to unit spread, so that columns of very different
/// units (rad/s, rad/s², N·m) are conditioned alike; a ridge of 1e-9 of the (unit)
/// diagonal keeps a constant or collinear column from making the system singular (its
/// coefficient then comes out near 0).
fn least_squares(data: &Dataset) -> Result<(f64, Vec<f64>)> {
    let n = data.n_rows() as f64;
    let m = data.feature_names.len();
    let mean_y = data.targets.iter().sum::<f64>() / n;
    let mut mean_x = vec![0.0; m];
    for row in &data.features {
        for (s, x) in mean_x.iter_mut().zip(row) {
            *s += x / n;
        }
    }
    let mut scale = vec![0.0; m];
    for row in &data.features {
        for ((s, x), mu) in scale.iter_mut().zip(row).zip(&mean_x) {
            *s += (x - mu).powi(2);
        }
    }
    for s in &mut scale {
        *s = if *s > 0.0 { 1.0 / s.sqrt() } else { 0.0 };
    }
    let mut a = nalgebra::DMatrix::<f64>::zeros(m, m);
    let mut b = nalgebra::DVector::<f64>::zeros(m);
    let mut z = vec![0.0; m];
    for (row, y) in data.features.iter().zip(&data.targets) {
        for (k, zk) in z.iter_mut().enumerate() {
            *zk = (row[k] - mean_x[k]) * scale[k];
        }
        for i in 0..m {
            b[i] += z[i] * (y - mean_y);
            for j in 0..=i {
                a[(i, j)] += z[i] * z[j];
            }
        }
    }
    for i in 0..m {
        for j in 0..i {
            a[(j, i)] = a[(i, j)];
        }
        a[(i, i)] += 1e-9;
    }
    let solved = a
        .cholesky()
        .ok_or_else(|| ModelError::InvalidParameter("linear base: singular features".into()))?
        .solve(&b);
    let w: Vec<f64> = (0..m).map(|k| solved[k] * scale[k]).collect();
    let b0 = mean_y - dot(&w, &mean_x);
    if !(b0.is_finite() && w.iter().all(|v| v.is_finite())) {
        return Err(ModelError::InvalidParameter(
            "linear base: non-finite least-squares solution".into(),
        ));
    }
    Ok((b0, w))
}

impl ErrorModel for BoostedTrees {
    fn n_features(&self) -> usize {
        self.feature_names.len()
    }

    fn predict(&self, features: &[f64]) -> f64 {
        self.predict_n(features, usize::MAX)
    }
}
