//! Models of the expected tracking error of a joint in free motion.
//!
//! * [`RegressionTree`]: one CART tree with squared loss (thesis Ch. 1).
//! * [`BoostedTrees`]: XGBoost-style gradient-boosted trees (thesis Ch. 2: the 6 most
//!   important features, N = 50 trees, η = 0.3, depth 8), trained here or read from an
//!   XGBoost JSON model ([`xgboost`]).
//! * [`Dataset`], [`Dataset::k_fold`] and [`select_top_features`] for training and
//!   model selection; [`format`](mod@format) documents our JSON model format.

pub mod boosted;
pub mod dataset;
pub mod error;
pub mod format;
pub mod tree;
pub mod xgboost;

pub use boosted::{BoostParams, BoostedTrees, InputPrecision};
pub use dataset::{
    count_over, default_feature_names, evaluate, fold_indices, metrics, select_top_features,
    Dataset, FoldMetrics, Metrics,
};
pub use error::{ModelError, Result};
pub use format::{ModelKind, SavedModel, FORMAT_NAME, FORMAT_VERSION};
pub use tree::{Node, RegressionTree, Tree, TreeParams};

/// Predicts a joint's expected tracking error (rad) from a feature vector.
pub trait ErrorModel: Send + Sync {
    /// Number of features the model reads.
    fn n_features(&self) -> usize;
    /// The expected tracking error for `features` (length `n_features()`).
    fn predict(&self, features: &[f64]) -> f64;
}
