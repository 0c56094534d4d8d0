//! Fitting a model of either kind and scoring it: the NRMSE fit and blocked folds.

use std::path::Path;

use anyhow::{bail, Result};

use super::{BaseKind, ModelKind, TrainOptions};
use crate::model::{
    BoostParams, BoostedTrees, Dataset, ErrorModel, FoldMetrics, RegressionTree, TreeParams,
};

/// `100 (1 − ‖y − ŷ‖ / ‖y − ȳ‖)`: MATLAB's NRMSE goodness of fit, in percent.
pub fn nrmse_fit(predictions: &[f64], targets: &[f64]) -> f64 {
    let n = targets.len().max(1) as f64;
    let mean = targets.iter().sum::<f64>() / n;
    let err: f64 = predictions
        .iter()
        .zip(targets)
        .map(|(p, y)| (y - p).powi(2))
        .sum::<f64>()
        .sqrt();
    let spread: f64 = targets
        .iter()
        .map(|y| (y - mean).powi(2))
        .sum::<f64>()
        .sqrt();
    if spread == 0.0 {
        return if err == 0.0 { 100.0 } else { f64::NEG_INFINITY };
    }
    100.0 * (1.0 - err / spread)
}

/// A trained model of either kind.
pub(super) enum Trained {
    Tree(RegressionTree),
    Boosted(BoostedTrees),
}

impl Trained {
    pub(super) fn fit(kind: ModelKind, data: &Dataset, opts: &TrainOptions) -> Result<Trained> {
        Ok(match kind {
            ModelKind::Tree => Trained::Tree(RegressionTree::fit(
                data,
                &TreeParams {
                    max_depth: opts.max_depth,
                    min_samples_leaf: opts.min_leaf,
                },
            )?),
            ModelKind::Boosted => Trained::Boosted(BoostedTrees::fit(
                data,
                &BoostParams {
                    n_trees: opts.trees,
                    learning_rate: opts.learning_rate,
                    max_depth: opts.max_depth,
                    linear_base: opts.base == BaseKind::Linear,
                    ..BoostParams::default()
                },
            )?),
        })
    }

    pub(super) fn importance(&self) -> Vec<f64> {
        match self {
            Trained::Tree(m) => m.feature_importance(),
            Trained::Boosted(m) => m.feature_importance(),
        }
    }

    pub(super) fn model(&self) -> &dyn ErrorModel {
        match self {
            Trained::Tree(m) => m,
            Trained::Boosted(m) => m,
        }
    }

    pub(super) fn save(&self, path: &Path) -> Result<()> {
        match self {
            Trained::Tree(m) => m.save(path)?,
            Trained::Boosted(m) => m.save(path)?,
        }
        Ok(())
    }
}
/// k-fold cross-validation on time blocks: row `k` of a log of `n` rows goes to fold
/// `⌊(k − 1) k_folds / (n − 1)⌋`, the same time block for every joint.
pub(super) fn blocked_k_fold(
    data: &Dataset,
    origin: &[(usize, String, usize)],
    log_lens: &[usize],
    k_folds: usize,
    delta: f64,
    fit: &mut dyn FnMut(&Dataset) -> crate::model::Result<TrainedModel>,
) -> Result<Vec<FoldMetrics>> {
    let fold_of = |&(run, _, k): &(usize, String, usize)| {
        let n = log_lens[run].saturating_sub(1).max(1);
        ((k - 1) * k_folds / n).min(k_folds - 1)
    };
    let mut out = Vec::with_capacity(k_folds);
    for fold in 0..k_folds {
        let (test, train): (Vec<usize>, Vec<usize>) =
            (0..data.n_rows()).partition(|&i| fold_of(&origin[i]) == fold);
        if test.is_empty() || train.is_empty() {
            bail!("blocked cross-validation: fold {} is empty", fold + 1);
        }
        let model = fit(&data.subset(&train))?;
        out.push(FoldMetrics::score(
            fold,
            train.len(),
            &model,
            &data.subset(&test),
            delta,
        ));
    }
    Ok(out)
}

/// A trained model as an [`ErrorModel`], for `Dataset::k_fold`.
pub(super) struct TrainedModel(pub(super) Trained);

impl ErrorModel for TrainedModel {
    fn n_features(&self) -> usize {
        self.0.model().n_features()
    }

    fn predict(&self, features: &[f64]) -> f64 {
        self.0.model().predict(features)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nrmse_fit_is_100_for_a_perfect_model_and_0_for_the_mean() {
        let y = [1.0, -2.0, 0.5, 3.0];
        assert_eq!(nrmse_fit(&y, &y), 100.0);
        let mean = y.iter().sum::<f64>() / 4.0;
        assert!(nrmse_fit(&[mean; 4], &y).abs() < 1e-12);
        // Predicting zero for targets of mean 0: ‖y‖ / ‖y‖ = 1, fit 0 %.
        assert!(nrmse_fit(&[0.0; 2], &[1.0, -1.0]).abs() < 1e-12);
        // Half the error everywhere: fit 50 %.
        assert!((nrmse_fit(&[0.5, -0.5], &[1.0, -1.0]) - 50.0).abs() < 1e-12);
    }

    #[test]
    fn blocked_folds_are_time_quarters_of_every_log() {
        // Two logs of 9 rows (8 training rows each, k = 1..=8), one joint each; target = k.
        let mut origin = Vec::new();
        let (mut x, mut y) = (Vec::new(), Vec::new());
        for run in 0..2 {
            for k in 1..=8usize {
                origin.push((run, "J".to_string(), k));
                x.push(vec![k as f64]);
                y.push(k as f64);
            }
        }
        let data = Dataset::with_default_names(x, y).unwrap();
        let mut seen = Vec::new();
        let mut fit = |train: &Dataset| {
            seen.push(train.targets.clone());
            // A model that always predicts 0: the fold RMSE is then the RMS of its targets.
            Ok(TrainedModel(Trained::Tree(
                RegressionTree::fit(
                    &Dataset::with_default_names(vec![vec![0.0]], vec![0.0]).unwrap(),
                    &TreeParams::default(),
                )
                .unwrap(),
            )))
        };
        let folds = blocked_k_fold(&data, &origin, &[9, 9], 4, 1.5, &mut fit).unwrap();
        assert_eq!(folds.len(), 4);
        // Fold f holds k ∈ {2f + 1, 2f + 2} of both logs: 4 test rows, 12 training rows.
        for (f, m) in folds.iter().enumerate() {
            assert_eq!((m.n_test, m.n_train), (4, 12));
            let (a, b) = ((2 * f + 1) as f64, (2 * f + 2) as f64);
            assert!((m.rmse - ((a * a + b * b) / 2.0).sqrt()).abs() < 1e-12);
            assert!(!seen[f].contains(&a) && !seen[f].contains(&b));
            // The errors are the targets a, b (twice each): only fold 0's a = 1 is under 1.5.
            assert_eq!(m.over_delta, if f == 0 { 2 } else { 4 }, "fold {f}");
        }
    }
}
