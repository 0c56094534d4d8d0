//! Training data, error metrics, k-fold cross-validation and feature selection.

use rand::rngs::StdRng;
use rand::seq::SliceRandom;
use rand::SeedableRng;

use super::error::{ModelError, Result};
use super::ErrorModel;

/// A regression data set: one feature row per sample (row-major) and one target each.
#[derive(Debug, Clone, PartialEq)]
pub struct Dataset {
    /// Feature rows; every row has `feature_names.len()` values.
    pub features: Vec<Vec<f64>>,
    /// Regression targets (here: the joint's tracking error in rad), one per row.
    pub targets: Vec<f64>,
    /// Names of the feature columns, in column order.
    pub feature_names: Vec<String>,
}

impl Dataset {
    /// Builds a data set and checks it with [`Dataset::validate`].
    pub fn new(
        features: Vec<Vec<f64>>,
        targets: Vec<f64>,
        feature_names: Vec<String>,
    ) -> Result<Self> {
        let data = Self {
            features,
            targets,
            feature_names,
        };
        data.validate()?;
        Ok(data)
    }

    /// Builds a data set whose columns are named `f0`, `f1`, … (taken from the first row).
    pub fn with_default_names(features: Vec<Vec<f64>>, targets: Vec<f64>) -> Result<Self> {
        let n = features.first().map_or(0, Vec::len);
        Self::new(features, targets, default_feature_names(n))
    }

    /// Checks that the set is non-empty, rectangular and finite (what training needs).
    pub fn validate(&self) -> Result<()> {
        if self.features.is_empty() {
            return Err(ModelError::EmptyDataset);
        }
        if self.targets.len() != self.features.len() {
            return Err(ModelError::TargetCount {
                targets: self.targets.len(),
                rows: self.features.len(),
            });
        }
        let expected = self.feature_names.len();
        for (row, (x, y)) in self.features.iter().zip(&self.targets).enumerate() {
            if x.len() != expected {
                return Err(ModelError::RaggedRow {
                    row,
                    len: x.len(),
                    expected,
                });
            }
            if let Some(j) = x.iter().position(|v| !v.is_finite()) {
                return Err(ModelError::NonFinite {
                    row,
                    what: format!("feature {j}"),
                });
            }
            if !y.is_finite() {
                return Err(ModelError::NonFinite {
                    row,
                    what: "target".into(),
                });
            }
        }
        Ok(())
    }

    /// Number of rows (samples).
    pub fn n_rows(&self) -> usize {
        self.features.len()
    }

    /// Number of feature columns.
    pub fn n_features(&self) -> usize {
        self.feature_names.len()
    }

    /// The rows with the given indices, in that order.
    pub fn subset(&self, rows: &[usize]) -> Dataset {
        Dataset {
            features: rows.iter().map(|&i| self.features[i].clone()).collect(),
            targets: rows.iter().map(|&i| self.targets[i]).collect(),
            feature_names: self.feature_names.clone(),
        }
    }

    /// The columns with the given indices, in that order (e.g. from [`select_top_features`]).
    pub fn select_features(&self, columns: &[usize]) -> Dataset {
        Dataset {
            features: self
                .features
                .iter()
                .map(|x| columns.iter().map(|&j| x[j]).collect())
                .collect(),
            targets: self.targets.clone(),
            feature_names: columns
                .iter()
                .map(|&j| self.feature_names[j].clone())
                .collect(),
        }
    }

    /// k-fold cross-validation: trains `fit` on k−1 folds and scores it on the held-out one.
    ///
    /// Rows are shuffled with a seeded RNG and dealt into `k` folds whose sizes differ by at
    /// most one. Returns one [`FoldMetrics`] per fold, in fold order; held-out errors larger
    /// than `delta` in magnitude are counted (the thesis' validation false positives, §2.3.3).
    pub fn k_fold<M, F>(
        &self,
        k: usize,
        seed: u64,
        delta: f64,
        mut fit: F,
    ) -> Result<Vec<FoldMetrics>>
    where
        M: ErrorModel,
        F: FnMut(&Dataset) -> Result<M>,
    {
        let folds = fold_indices(self.n_rows(), k, seed)?;
        let mut out = Vec::with_capacity(k);
        for (fold, test_rows) in folds.iter().enumerate() {
            let train_rows: Vec<usize> = folds
                .iter()
                .enumerate()
                .filter(|&(other, _)| other != fold)
                .flat_map(|(_, rows)| rows.iter().copied())
                .collect();
            let model = fit(&self.subset(&train_rows))?;
            out.push(FoldMetrics::score(
                fold,
                train_rows.len(),
                &model,
                &self.subset(test_rows),
                delta,
            ));
        }
        Ok(out)
    }
}

/// Column names `f0`, `f1`, … `f{n−1}` (XGBoost's defaults).
pub fn default_feature_names(n: usize) -> Vec<String> {
    (0..n).map(|j| format!("f{j}")).collect()
}

/// Splits `0..n_rows` into `k` shuffled folds (seeded) whose sizes differ by at most one.
pub fn fold_indices(n_rows: usize, k: usize, seed: u64) -> Result<Vec<Vec<usize>>> {
    if k < 2 || k > n_rows {
        return Err(ModelError::InvalidParameter(format!(
            "k-fold needs 2 <= k <= rows, got k = {k} for {n_rows} rows"
        )));
    }
    let mut rows: Vec<usize> = (0..n_rows).collect();
    rows.shuffle(&mut StdRng::seed_from_u64(seed));
    let (base, extra) = (n_rows / k, n_rows % k);
    let mut folds = Vec::with_capacity(k);
    let mut start = 0;
    for fold in 0..k {
        let len = base + usize::from(fold < extra);
        folds.push(rows[start..start + len].to_vec());
        start += len;
    }
    Ok(folds)
}

/// Root-mean-square and maximum absolute error of a model on a data set.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Metrics {
    /// Root-mean-square error.
    pub rmse: f64,
    /// Largest absolute error over all rows.
    pub max_error: f64,
}

/// Scores of one cross-validation fold.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FoldMetrics {
    /// Index of the held-out fold.
    pub fold: usize,
    /// Rows trained on.
    pub n_train: usize,
    /// Rows tested on.
    pub n_test: usize,
    /// Root-mean-square error on the held-out fold.
    pub rmse: f64,
    /// Largest absolute error on the held-out fold.
    pub max_error: f64,
    /// The threshold `over_delta` counts against.
    pub delta: f64,
    /// Held-out rows whose absolute error exceeds `delta`.
    pub over_delta: usize,
}

impl FoldMetrics {
    /// Scores `model` on the held-out rows `test` of fold `fold`.
    pub fn score(
        fold: usize,
        n_train: usize,
        model: &dyn ErrorModel,
        test: &Dataset,
        delta: f64,
    ) -> Self {
        let predictions: Vec<f64> = test.features.iter().map(|x| model.predict(x)).collect();
        let m = metrics(&predictions, &test.targets);
        Self {
            fold,
            n_train,
            n_test: test.n_rows(),
            rmse: m.rmse,
            max_error: m.max_error,
            delta,
            over_delta: count_over(&predictions, &test.targets, delta),
        }
    }

    /// Fraction of held-out rows over `delta` (0 for an empty fold).
    pub fn over_delta_rate(&self) -> f64 {
        if self.n_test == 0 {
            0.0
        } else {
            self.over_delta as f64 / self.n_test as f64
        }
    }
}

/// How many `predictions` miss their `targets` by more than `delta` (same length).
pub fn count_over(predictions: &[f64], targets: &[f64], delta: f64) -> usize {
    assert_eq!(predictions.len(), targets.len(), "length mismatch");
    predictions
        .iter()
        .zip(targets)
        .filter(|(p, y)| (*p - *y).abs() > delta)
        .count()
}

/// RMSE and maximum absolute error of `model` on `data` (zeros for an empty set).
pub fn evaluate(model: &dyn ErrorModel, data: &Dataset) -> Metrics {
    let predictions: Vec<f64> = data.features.iter().map(|x| model.predict(x)).collect();
    metrics(&predictions, &data.targets)
}

/// RMSE and maximum absolute error of `predictions` against `targets` (same length).
pub fn metrics(predictions: &[f64], targets: &[f64]) -> Metrics {
    assert_eq!(predictions.len(), targets.len(), "length mismatch");
    if targets.is_empty() {
        return Metrics {
            rmse: 0.0,
            max_error: 0.0,
        };
    }
    let (mut sse, mut max_error) = (0.0_f64, 0.0_f64);
    for (p, y) in predictions.iter().zip(targets) {
        let e = p - y;
        sse += e * e;
        max_error = max_error.max(e.abs());
    }
    Metrics {
        rmse: (sse / targets.len() as f64).sqrt(),
        max_error,
    }
}

/// Indices of the `n` largest importances, most important first (ties: lower index first).
///
/// Non-finite importances rank last. Returns fewer than `n` indices if there are fewer.
pub fn select_top_features(importance: &[f64], n: usize) -> Vec<usize> {
    let key = |v: f64| if v.is_finite() { v } else { f64::NEG_INFINITY };
    let mut order: Vec<usize> = (0..importance.len()).collect();
    order.sort_by(|&a, &b| {
        key(importance[b])
            .total_cmp(&key(importance[a]))
            .then(a.cmp(&b))
    });
    order.truncate(n);
    order
}
