//! Tests of the expected-error models: CART tree, boosted trees, cross-validation, feature
//! selection, our JSON format and the XGBoost JSON reader.

use proptest::prelude::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use tact_contact_observer::model::{
    count_over, evaluate, fold_indices, metrics, select_top_features, BoostParams, BoostedTrees,
    Dataset, ErrorModel, InputPrecision, ModelError, Node, RegressionTree, SavedModel, Tree,
    TreeParams,
};

// ---------------------------------------------------------------------------------------
// Data helpers
// ---------------------------------------------------------------------------------------

/// A smooth, non-additive target of 6 features on [-2, 2]^6 (feature 5 is irrelevant).
fn smooth_target(x: &[f64]) -> f64 {
    (2.0 * x[0]).sin() + 0.5 * x[1] * x[2] + 0.3 * x[3] * x[3] - 0.2 * x[4]
}

/// A boosted model of 2 trees (default parameters otherwise), for format tests.
fn two_tree_model(data: &Dataset) -> BoostedTrees {
    let params = BoostParams {
        n_trees: 2,
        ..BoostParams::default()
    };
    BoostedTrees::fit(data, &params).unwrap()
}

fn smooth_dataset(n: usize, seed: u64) -> Dataset {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let features: Vec<Vec<f64>> = (0..n)
        .map(|_| (0..6).map(|_| rng.random_range(-2.0..2.0)).collect())
        .collect();
    let targets = features.iter().map(|x| smooth_target(x)).collect();
    Dataset::with_default_names(features, targets).unwrap()
}

fn rmse_of(model: &dyn ErrorModel, data: &Dataset) -> f64 {
    evaluate(model, data).rmse
}

fn random_points(n: usize, seed: u64) -> Vec<Vec<f64>> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..n)
        .map(|_| (0..6).map(|_| rng.random_range(-2.5..2.5)).collect())
        .collect()
}

// ---------------------------------------------------------------------------------------
// Regression tree
// ---------------------------------------------------------------------------------------

#[test]
fn tree_fits_step_function_exactly() {
    // y = 1 for x < 0.3, −2 for 0.3 ≤ x < 0.7, 0.5 otherwise, plus an irrelevant feature.
    // The step values are dyadic, so each leaf's mean Σy/n is computed exactly and "exactly"
    // can mean bit-equal, not just close.
    let step = |x: f64| {
        if x < 0.3 {
            1.0
        } else if x < 0.7 {
            -2.0
        } else {
            0.5
        }
    };
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let features: Vec<Vec<f64>> = (0..300)
        .map(|i| vec![i as f64 / 300.0, rng.random_range(-1.0..1.0)])
        .collect();
    let targets = features.iter().map(|x| step(x[0])).collect();
    let data = Dataset::new(features, targets, vec!["x".into(), "noise".into()]).unwrap();
    let tree = RegressionTree::fit(&data, &TreeParams::default()).unwrap();

    for (x, y) in data.features.iter().zip(&data.targets) {
        assert_eq!(tree.predict(x), *y, "training row {x:?}");
    }
    // Two steps need exactly two splits (three leaves); the pure leaves are not split
    // further although max_depth 8 would allow it, because their gain is zero.
    assert_eq!(tree.tree().n_leaves(), 3);
    assert_eq!(tree.tree().depth(), 2);
    // Thresholds lie midway between neighbouring samples (spacing 1/300), so unseen points
    // more than 1/600 from a step are classified exactly as well.
    for x in [0.0, 0.2, 0.296, 0.305, 0.5, 0.69, 0.705, 0.9, 5.0, -3.0] {
        assert_eq!(tree.predict(&[x, 0.0]), step(x), "x = {x}");
    }
    // All the SSE reduction comes from feature 0.
    let importance = tree.feature_importance();
    assert!(
        importance[0] > 0.0 && importance[1] == 0.0,
        "{importance:?}"
    );
}

#[test]
fn tree_respects_max_depth_and_min_samples_leaf() {
    let data = smooth_dataset(2_000, 2);
    for max_depth in [0, 1, 3, 6] {
        let params = TreeParams {
            max_depth,
            min_samples_leaf: 20,
        };
        let tree = RegressionTree::fit(&data, &params).unwrap();
        assert!(tree.tree().depth() <= max_depth);
        assert!(tree.tree().n_leaves() <= 1 << max_depth);
        // Every leaf holds ≥ 20 rows: count the rows per distinct leaf path by predicting.
        let mut counts = std::collections::HashMap::new();
        for x in &data.features {
            *counts.entry(tree.predict(x).to_bits()).or_insert(0usize) += 1;
        }
        assert!(counts.values().all(|&c| c >= 20), "{counts:?}");
    }
    // Depth 0 is a single leaf predicting the mean.
    let stump = RegressionTree::fit(
        &data,
        &TreeParams {
            max_depth: 0,
            min_samples_leaf: 1,
        },
    )
    .unwrap();
    let mean = data.targets.iter().sum::<f64>() / data.n_rows() as f64;
    assert!((stump.predict(&data.features[0]) - mean).abs() < 1e-12);
}

// ---------------------------------------------------------------------------------------
// Boosted trees
// ---------------------------------------------------------------------------------------

#[test]
fn thesis_defaults() {
    // Thesis Ch. 2: N = 50 trees, η = 0.3, depth 8; λ = 1, γ = 0, min_child_weight = 1 are
    // XGBoost's defaults.
    let p = BoostParams::default();
    assert_eq!(
        (p.n_trees, p.learning_rate, p.max_depth),
        (50, 0.3, 8),
        "thesis values"
    );
    assert_eq!((p.lambda, p.gamma, p.min_child_weight), (1.0, 0.0, 1.0));
}

#[test]
fn boosting_reduces_training_rmse_monotonically() {
    let data = smooth_dataset(2_000, 3);
    let model = BoostedTrees::fit(&data, &BoostParams::default()).unwrap();
    assert_eq!(model.trees().len(), 50);
    assert!(model.trees().iter().all(|t| t.depth() <= 8));

    // staged[t][i] = prediction of row i after t + 1 trees.
    let staged: Vec<Vec<f64>> = data
        .features
        .iter()
        .map(|x| model.staged_predict(x))
        .collect();
    let mean = model.base_score();
    let mut previous = metrics(&vec![mean; data.n_rows()], &data.targets).rmse;
    let first = previous;
    for t in 0..50 {
        let pred: Vec<f64> = staged.iter().map(|s| s[t]).collect();
        let rmse = metrics(&pred, &data.targets).rmse;
        // With squared loss every leaf moves its rows' mean residual r̄ by
        // η·n·r̄/(n+λ) ∈ (0, r̄), which cannot increase the leaf's squared error, so the
        // training RMSE is non-increasing (1e-12 allows for summation rounding).
        assert!(rmse <= previous + 1e-12, "tree {t}: {rmse} > {previous}");
        previous = rmse;
    }
    // And it actually learns: 50 depth-8 trees on 2000 noise-free rows fit them closely.
    assert!(
        previous < 0.05 * first,
        "final {previous} vs initial {first}"
    );
    // The last stage is the full prediction, bit for bit.
    for (x, s) in data.features.iter().zip(&staged) {
        assert_eq!(model.predict(x), s[49]);
        assert_eq!(model.predict_n(x, 10), s[9]);
    }
}

#[test]
fn boosting_beats_single_tree_on_held_out_data() {
    let train = smooth_dataset(4_000, 4);
    let test = smooth_dataset(2_000, 5);
    let boosted = BoostedTrees::fit(&train, &BoostParams::default()).unwrap();
    let tree = RegressionTree::fit(&train, &TreeParams::default()).unwrap();
    let (rmse_boosted, rmse_tree) = (rmse_of(&boosted, &test), rmse_of(&tree, &test));
    let spread = metrics(&vec![0.0; test.n_rows()], &test.targets).rmse;
    println!(
        "held-out RMSE: boosted {rmse_boosted:.4}, depth-8 tree {rmse_tree:.4}, |y| {spread:.4}"
    );
    // A depth-8 tree is one piecewise-constant function with ≤ 256 cells in 6-D; the sum of
    // 50 of them resolves the additive sin/quadratic structure much more finely. Measured
    // ratio is about 0.45 (see println); 0.7 leaves margin for other seeds.
    assert!(
        rmse_boosted < 0.7 * rmse_tree,
        "boosted {rmse_boosted} vs tree {rmse_tree}"
    );
}

#[test]
fn boosting_with_huge_gamma_keeps_only_the_base_score() {
    // γ larger than any achievable gain forbids every split; all residuals of the mean sum
    // to zero, so each tree is a single leaf of value ≈ 0 and predictions stay at the mean.
    let data = smooth_dataset(500, 6);
    let params = BoostParams {
        gamma: 1e12,
        n_trees: 3,
        ..BoostParams::default()
    };
    let model = BoostedTrees::fit(&data, &params).unwrap();
    assert!(model.trees().iter().all(|t| t.n_leaves() == 1));
    let mean = data.targets.iter().sum::<f64>() / 500.0;
    assert!((model.predict(&data.features[0]) - mean).abs() < 1e-12);
}

/// `y = 0.4 + 1.5 x0 − 0.7 x3 + 0.2 sin(3 x1)` over `[-1, 1]^6`: a linear trend and a small
/// bounded wiggle the trees must take.
fn trend_dataset(n: usize, seed: u64, half_width: f64) -> Dataset {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let features: Vec<Vec<f64>> = (0..n)
        .map(|_| {
            (0..6)
                .map(|_| rng.random_range(-half_width..half_width))
                .collect()
        })
        .collect();
    let targets = features
        .iter()
        .map(|x| 0.4 + 1.5 * x[0] - 0.7 * x[3] + 0.2 * (3.0 * x[1]).sin())
        .collect();
    Dataset::with_default_names(features, targets).unwrap()
}

#[test]
fn linear_base_recovers_an_exactly_linear_target() {
    // A target that is exactly linear leaves the trees nothing: the least-squares base is
    // the generating plane (to rounding, 1e-9 ridge on unit-scaled columns) and every
    // prediction, inside the data or far outside it, is on the plane.
    let mut rng = ChaCha8Rng::seed_from_u64(31);
    let w = [0.3, -1.2, 0.0, 2.5, 0.05, -0.4];
    let features: Vec<Vec<f64>> = (0..800)
        .map(|_| (0..6).map(|_| rng.random_range(-2.0..2.0)).collect())
        .collect();
    let plane = |x: &[f64]| -0.1 + x.iter().zip(&w).map(|(x, w)| x * w).sum::<f64>();
    let targets = features.iter().map(|x| plane(x)).collect();
    let data = Dataset::with_default_names(features, targets).unwrap();
    let params = BoostParams {
        linear_base: true,
        ..BoostParams::default()
    };
    let model = BoostedTrees::fit(&data, &params).unwrap();
    for (got, want) in model.linear().iter().zip(&w) {
        assert!((got - want).abs() < 1e-8, "coefficient {got} vs {want}");
    }
    assert!((model.base_score() + 0.1).abs() < 1e-8);
    for x in random_points(200, 32)
        .iter()
        .map(|x| x.iter().map(|v| 4.0 * v).collect::<Vec<_>>())
    {
        assert!((model.predict(&x) - plane(&x)).abs() < 1e-7, "at {x:?}");
    }
}

#[test]
fn linear_base_extrapolates_a_trend_that_constant_base_trees_flatten() {
    // Trained on [-1, 1]^6, asked on [1.5, 2]: trees alone predict the value at the edge
    // of the data (1.5·1 − 0.7·(−1) + 0.4 ≈ 2.6 at most), the true target reaches
    // 0.4 + 3 + 1.4 = 4.8. The linear base follows the trend and the trees take the wiggle
    // (x1 stays inside the data); 0.5 allows for a wiggle (amplitude 0.2) not learnt at all.
    let data = trend_dataset(3_000, 33, 1.0);
    let constant = BoostedTrees::fit(&data, &BoostParams::default()).unwrap();
    let linear = BoostedTrees::fit(
        &data,
        &BoostParams {
            linear_base: true,
            ..BoostParams::default()
        },
    )
    .unwrap();
    let outside = trend_dataset(500, 34, 1.0);
    let shifted: Vec<Vec<f64>> = outside
        .features
        .iter()
        .map(|x| {
            let mut x = x.clone();
            x[0] = 1.75 + 0.25 * x[0];
            x[3] = -1.75 + 0.25 * x[3];
            x
        })
        .collect();
    let truth = |x: &[f64]| 0.4 + 1.5 * x[0] - 0.7 * x[3] + 0.2 * (3.0 * x[1]).sin();
    let worst = |m: &BoostedTrees| {
        shifted
            .iter()
            .map(|x| (m.predict(x) - truth(x)).abs())
            .fold(0.0, f64::max)
    };
    let (err_constant, err_linear) = (worst(&constant), worst(&linear));
    println!("worst error outside the data: constant base {err_constant:.3}, linear base {err_linear:.3}");
    assert!(err_constant > 0.9, "trees alone flatten beyond the data");
    assert!(err_linear < 0.5, "the linear base follows the trend");
    // Inside the data the linear base is no worse (it has the trend for free; the trees
    // then spend their splits on the wiggle).
    let inside = trend_dataset(500, 35, 1.0);
    let (in_linear, in_constant) = (rmse_of(&linear, &inside), rmse_of(&constant, &inside));
    println!(
        "held-out RMSE inside the data: constant base {in_constant:.4}, linear base {in_linear:.4}"
    );
    assert!(in_linear <= in_constant, "{in_linear} vs {in_constant}");
}

#[test]
fn linear_base_survives_the_json_round_trip_and_is_checked() {
    let data = trend_dataset(1_000, 36, 1.0);
    let model = BoostedTrees::fit(
        &data,
        &BoostParams {
            linear_base: true,
            n_trees: 10,
            ..BoostParams::default()
        },
    )
    .unwrap();
    let json = model.to_json();
    let back = BoostedTrees::from_json(&json).unwrap();
    assert_eq!(back, model);
    assert_same_predictions(&model, &back, &random_points(500, 37));
    let value: serde_json::Value = serde_json::from_str(&json).unwrap();
    assert_eq!(value["linear"].as_array().unwrap().len(), 6);
    // A constant-base model writes no `linear` field.
    let plain = two_tree_model(&data);
    assert!(serde_json::from_str::<serde_json::Value>(&plain.to_json())
        .unwrap()
        .get("linear")
        .is_none());
    // Wrong length, non-finite values, and a linear term on a "tree" file are refused.
    let mut v = value.clone();
    v["linear"] = serde_json::json!([1.0, 2.0]);
    let e = BoostedTrees::from_json(&v.to_string())
        .unwrap_err()
        .to_string();
    assert!(e.contains("2 linear coefficients for 6 features"), "{e}");
    let mut v = value.clone();
    v["kind"] = serde_json::json!("tree");
    v["trees"] = serde_json::json!([{"nodes": [{"leaf": 0.0}]}]);
    v["base_score"] = serde_json::json!(0.0);
    let e = RegressionTree::from_json(&v.to_string())
        .unwrap_err()
        .to_string();
    assert!(e.contains("no linear term"), "{e}");
}

#[test]
fn invalid_parameters_and_data_are_rejected() {
    let data = smooth_dataset(50, 7);
    for params in [
        BoostParams {
            learning_rate: 0.0,
            ..BoostParams::default()
        },
        BoostParams {
            lambda: -1.0,
            ..BoostParams::default()
        },
        BoostParams {
            min_child_weight: f64::NAN,
            ..BoostParams::default()
        },
    ] {
        assert!(matches!(
            BoostedTrees::fit(&data, &params),
            Err(ModelError::InvalidParameter(_))
        ));
    }
    let names = || vec!["a".to_string(), "b".to_string()];
    assert!(matches!(
        Dataset::new(vec![], vec![], names()),
        Err(ModelError::EmptyDataset)
    ));
    assert!(matches!(
        Dataset::new(vec![vec![1.0, 2.0], vec![1.0]], vec![0.0, 0.0], names()),
        Err(ModelError::RaggedRow { row: 1, .. })
    ));
    assert!(matches!(
        Dataset::new(vec![vec![1.0, f64::NAN]], vec![0.0], names()),
        Err(ModelError::NonFinite { row: 0, .. })
    ));
    assert!(matches!(
        Dataset::new(vec![vec![1.0, 2.0]], vec![0.0, 1.0], names()),
        Err(ModelError::TargetCount { .. })
    ));
}

// ---------------------------------------------------------------------------------------
// Cross-validation and feature selection
// ---------------------------------------------------------------------------------------

#[test]
fn k_fold_reports_four_folds() {
    let data = smooth_dataset(1_001, 8);
    let params = BoostParams {
        n_trees: 20,
        ..BoostParams::default()
    };
    let folds = data
        .k_fold(4, 42, 0.5, |train| BoostedTrees::fit(train, &params))
        .unwrap();
    assert_eq!(folds.len(), 4);
    let spread = metrics(&vec![0.0; data.n_rows()], &data.targets).rmse;
    for (i, f) in folds.iter().enumerate() {
        println!(
            "fold {}: train {} test {} rmse {:.4} max_error {:.4}",
            f.fold, f.n_train, f.n_test, f.rmse, f.max_error
        );
        assert_eq!(f.fold, i);
        // 1001 = 250·4 + 1: the first fold gets the extra row.
        assert_eq!(f.n_test, if i == 0 { 251 } else { 250 });
        assert_eq!(f.n_train + f.n_test, 1_001);
        // RMSE never exceeds the largest error. The model must clearly beat predicting zero:
        // 750 rows in 6-D only resolve the dominant terms (measured ≈ 0.48–0.57 of the
        // spread), so 0.75 is the bar.
        assert!(f.rmse > 0.0 && f.rmse <= f.max_error, "{f:?}");
        assert!(f.rmse < 0.75 * spread, "{f:?} vs spread {spread}");
        // Rows over δ: none if the worst error is under it, at least one otherwise, and by
        // Markov's inequality on e² no more than a (rmse / δ)² share of the fold.
        assert_eq!(f.delta, 0.5);
        assert_eq!(f.over_delta == 0, f.max_error <= 0.5, "{f:?}");
        assert!(f.over_delta_rate() <= (f.rmse / 0.5).powi(2), "{f:?}");
    }
    // Same seed, same folds, same numbers.
    let again = data
        .k_fold(4, 42, 0.5, |train| BoostedTrees::fit(train, &params))
        .unwrap();
    assert_eq!(folds, again);
}

#[test]
fn count_over_counts_strictly_larger_misses() {
    // Misses 0.1, 0.5, 0.5, 2.0 (signs mixed): strictly over 0.5 is only the 2.0.
    let predictions = [1.1, 0.5, -0.5, 3.0];
    let targets = [1.0, 0.0, 0.0, 1.0];
    assert_eq!(count_over(&predictions, &targets, 0.5), 1);
    assert_eq!(count_over(&predictions, &targets, 0.05), 4);
    assert_eq!(count_over(&predictions, &targets, 2.0), 0);
}

#[test]
fn fold_indices_partition_the_rows() {
    let folds = fold_indices(10, 4, 3).unwrap();
    assert_eq!(folds.iter().map(Vec::len).collect::<Vec<_>>(), [3, 3, 2, 2]);
    let mut all: Vec<usize> = folds.concat();
    all.sort_unstable();
    assert_eq!(all, (0..10).collect::<Vec<_>>());
    assert_ne!(
        fold_indices(10, 4, 3).unwrap(),
        fold_indices(10, 4, 4).unwrap()
    );
    assert!(fold_indices(3, 4, 0).is_err(), "k > rows");
    assert!(fold_indices(10, 1, 0).is_err(), "k < 2");
}

#[test]
fn select_top_features_orders_by_importance() {
    let importance = [0.5, 3.0, f64::NAN, 3.0, 0.0, 7.0, 1.0, 0.1];
    // 7 first; the 3.0 tie keeps the lower index first; NaN ranks last.
    assert_eq!(select_top_features(&importance, 6), [5, 1, 3, 6, 0, 7]);
    assert_eq!(select_top_features(&importance, 20).len(), 8);
    assert_eq!(select_top_features(&importance, 20)[7], 2);
}

/// Data where only feature `planted` matters (others are pure noise), plus a weak one.
fn planted_dataset(planted: usize, n: usize, seed: u64) -> Dataset {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let weak = (planted + 1) % 6;
    let features: Vec<Vec<f64>> = (0..n)
        .map(|_| (0..6).map(|_| rng.random_range(-1.0..1.0)).collect())
        .collect();
    let targets = features
        .iter()
        .map(|x| 2.0 * x[planted] + 0.1 * x[weak] + rng.random_range(-0.05..0.05))
        .collect();
    Dataset::with_default_names(features, targets).unwrap()
}

#[test]
fn feature_importance_ranks_planted_feature_first() {
    let data = planted_dataset(4, 2_000, 9);
    let model = BoostedTrees::fit(&data, &BoostParams::default()).unwrap();
    let importance = model.feature_importance();
    println!("importance: {importance:?}");
    let top = select_top_features(&importance, 6);
    assert_eq!(top[0], 4);
    // Feature 4 explains variance 4/3 vs 0.0033 for the weak one and none for the rest,
    // so its total gain dominates by a wide margin (measured: > 99 % of the total).
    let total: f64 = importance.iter().sum();
    assert!(importance[4] > 0.8 * total, "{importance:?}");
    // Selecting the top features and retraining keeps the names aligned.
    let reduced = data.select_features(&top[..2]);
    assert_eq!(reduced.feature_names, ["f4", "f5"]);
    assert_eq!(
        reduced.features[0],
        [data.features[0][4], data.features[0][5]]
    );
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 12, ..ProptestConfig::default() })]
    #[test]
    fn planted_feature_ranks_first_for_any_index_and_seed(planted in 0usize..6, seed: u64) {
        let data = planted_dataset(planted, 400, seed);
        let params = BoostParams { n_trees: 10, max_depth: 3, ..BoostParams::default() };
        let model = BoostedTrees::fit(&data, &params).unwrap();
        prop_assert_eq!(select_top_features(&model.feature_importance(), 6)[0], planted);
        let tree = RegressionTree::fit(&data, &TreeParams { max_depth: 3, min_samples_leaf: 5 }).unwrap();
        prop_assert_eq!(select_top_features(&tree.feature_importance(), 1), vec![planted]);
    }
}

// ---------------------------------------------------------------------------------------
// Our JSON format
// ---------------------------------------------------------------------------------------

fn assert_same_predictions(a: &dyn ErrorModel, b: &dyn ErrorModel, points: &[Vec<f64>]) {
    for x in points {
        assert_eq!(a.predict(x).to_bits(), b.predict(x).to_bits(), "at {x:?}");
    }
}

#[test]
fn boosted_json_round_trip_is_bit_identical() {
    let data = smooth_dataset(1_500, 10);
    let model = BoostedTrees::fit(&data, &BoostParams::default()).unwrap();
    let json = model.to_json();
    let back = BoostedTrees::from_json(&json).unwrap();
    assert_eq!(back, model, "every threshold, leaf and gain survives");
    assert_same_predictions(&model, &back, &data.features);
    assert_same_predictions(&model, &back, &random_points(2_000, 11));
    assert_eq!(back.to_json(), json, "serialisation is stable");
    assert_eq!(back.feature_importance(), model.feature_importance());

    let value: serde_json::Value = serde_json::from_str(&json).unwrap();
    assert_eq!(value["format"], "tact-error-model");
    assert_eq!(value["version"], 1);
    assert_eq!(value["kind"], "boosted");
    assert_eq!(value["learning_rate"], 0.3);
    assert_eq!(value["trees"].as_array().unwrap().len(), 50);
    assert!(value.get("input_precision").is_none(), "f64 is the default");

    // Through a file, and through the kind-dispatching loader.
    let path = std::env::temp_dir().join(format!("tact-model-{}.json", std::process::id()));
    model.save(&path).unwrap();
    let loaded = SavedModel::load(&path).unwrap();
    std::fs::remove_file(&path).unwrap();
    assert!(matches!(loaded, SavedModel::Boosted(_)));
    assert_same_predictions(&model, &loaded, &data.features);
}

#[test]
fn tree_json_round_trip_is_bit_identical() {
    let data = smooth_dataset(1_500, 12);
    let tree = RegressionTree::fit(&data, &TreeParams::default()).unwrap();
    let json = tree.to_json();
    let back = RegressionTree::from_json(&json).unwrap();
    assert_eq!(back, tree);
    assert_same_predictions(&tree, &back, &random_points(2_000, 13));
    let as_ensemble = BoostedTrees::from_json(&json).unwrap();
    assert_same_predictions(&tree, &as_ensemble, &random_points(200, 14));
    assert!(matches!(
        SavedModel::from_json(&json).unwrap(),
        SavedModel::Tree(_)
    ));
    // A boosted file is not silently read as a single tree.
    let boosted = two_tree_model(&data);
    assert!(RegressionTree::from_json(&boosted.to_json()).is_err());
}

#[test]
fn json_floats_round_trip_exactly() {
    // Thresholds and leaves with random bit patterns (17 significant digits when printed):
    // this fails if serde_json parses floats only approximately (its default without the
    // `float_roundtrip` feature, which is currently enabled in the build graph).
    let mut rng = ChaCha8Rng::seed_from_u64(15);
    let mut random_f64 = || loop {
        let v = f64::from_bits(rng.random::<u64>());
        if v.is_finite() {
            return v;
        }
    };
    for _ in 0..200 {
        let nodes = vec![
            Node::Split {
                feature: 0,
                threshold: random_f64(),
                left: 1,
                right: 2,
                default_left: false,
                gain: 1.0,
            },
            Node::Leaf {
                value: random_f64(),
            },
            Node::Leaf {
                value: random_f64(),
            },
        ];
        let tree = RegressionTree::from_tree(Tree::new(nodes).unwrap(), vec!["x".into()]).unwrap();
        assert_eq!(RegressionTree::from_json(&tree.to_json()).unwrap(), tree);
    }
}

#[test]
fn documented_example_parses_and_predicts() {
    // The example in the `format` module docs: x0 < 0.5 → −0.01, else 0.02; plus base.
    let json = r#"{
      "format": "tact-error-model", "version": 1, "kind": "boosted",
      "feature_names": ["dq_d", "ddq_d", "tau_d"], "base_score": 0.0123, "learning_rate": 0.3,
      "trees": [{"nodes": [
        {"feature": 0, "threshold": 0.5, "left": 1, "right": 2, "gain": 3.25},
        {"leaf": -0.01}, {"leaf": 0.02}]}]
    }"#;
    let model = BoostedTrees::from_json(json).unwrap();
    assert_eq!(model.n_features(), 3);
    assert_eq!(model.predict(&[0.4, 0.0, 0.0]), 0.0123 + -0.01);
    assert_eq!(model.predict(&[0.5, 0.0, 0.0]), 0.0123 + 0.02);
    assert_eq!(
        model.predict(&[f64::NAN, 0.0, 0.0]),
        0.0123 + 0.02,
        "NaN goes right"
    );
    assert_eq!(model.feature_importance(), [3.25, 0.0, 0.0]);
}

#[test]
fn malformed_model_files_are_rejected() {
    let good = r#"{"format":"tact-error-model","version":1,"kind":"boosted","feature_names":["a"],
        "base_score":0,"learning_rate":null,"trees":[{"nodes":[
        {"feature":0,"threshold":1,"left":1,"right":2},{"leaf":1},{"leaf":2}]}]}"#;
    assert!(BoostedTrees::from_json(good).is_ok());
    let cases = [
        (r#""format":"tact-error-model""#, r#""format":"other""#),
        (r#""version":1"#, r#""version":2"#),
        (r#""left":1"#, r#""left":0"#), // a self-loop would never terminate
        (r#""right":2"#, r#""right":3"#), // out of range
        (r#""feature":0"#, r#""feature":1"#), // no such feature name
        (r#"{"leaf":1}"#, r#"{"leaf":1,"feature":0}"#),
        (r#","threshold":1"#, ""),
    ];
    for (from, to) in cases {
        let bad = good.replacen(from, to, 1);
        assert_ne!(bad, good);
        assert!(BoostedTrees::from_json(&bad).is_err(), "accepted: {bad}");
    }
}

// ---------------------------------------------------------------------------------------
// XGBoost JSON
// ---------------------------------------------------------------------------------------

/// Two depth-2 trees over 2 features, written by the schema of XGBoost's `save_model` JSON.
/// `{BASE}` and `{T}`/`{F}` (default_left true/false) are filled per XGBoost version.
///
/// Tree 0 (XGBoost numbers nodes breadth-first):
/// ```text
/// 0: f0 < 0.5 (missing → left)
/// ├─1: f1 < -1 (missing → right)  ── 3: leaf 0.25 │ 4: leaf -0.125
/// └─2: f1 < 2  (missing → right)  ── 5: leaf 0.375 │ 6: leaf 1.0
/// ```
/// Tree 1:
/// ```text
/// 0: f1 < 0 (missing → right)
/// ├─1: leaf -0.5
/// └─2: f0 < 1.5 (missing → left)  ── 3: leaf 0.0625 │ 4: leaf 0.75
/// ```
/// Leaf values are in `split_conditions`; `base_weights` hold different (unscaled) numbers
/// on purpose, to show they are not used. All values are dyadic, so f32 = f64 and the hand
/// sums below are exact.
const XGB_HAND_MADE: &str = r#"{
  "learner": {
    "attributes": {},
    "feature_names": [],
    "feature_types": [],
    "gradient_booster": {
      "model": {
        "gbtree_model_param": {"num_parallel_tree": "1", "num_trees": "2"},
        "iteration_indptr": [0, 1, 2],
        "tree_info": [0, 0],
        "trees": [
          {
            "base_weights": [0.0, 9.0, 9.0, 9.0, 9.0, 9.0, 9.0],
            "categories": [], "categories_nodes": [], "categories_segments": [],
            "categories_sizes": [],
            "default_left": [{T}, {F}, {F}, {F}, {F}, {F}, {F}],
            "id": 0,
            "left_children": [1, 3, 5, -1, -1, -1, -1],
            "loss_changes": [10.0, 2.0, 3.0, 0.0, 0.0, 0.0, 0.0],
            "parents": [2147483647, 0, 0, 1, 1, 2, 2],
            "right_children": [2, 4, 6, -1, -1, -1, -1],
            "split_conditions": [0.5, -1.0, 2.0, 0.25, -0.125, 0.375, 1.0],
            "split_indices": [0, 1, 1, 0, 0, 0, 0],
            "split_type": [0, 0, 0, 0, 0, 0, 0],
            "sum_hessian": [8.0, 4.0, 4.0, 2.0, 2.0, 2.0, 2.0],
            "tree_param": {"num_deleted": "0", "num_feature": "2", "num_nodes": "7",
                           "size_leaf_vector": "1"}
          },
          {
            "base_weights": [0.0, 9.0, 9.0, 9.0, 9.0],
            "categories": [], "categories_nodes": [], "categories_segments": [],
            "categories_sizes": [],
            "default_left": [{F}, {F}, {T}, {F}, {F}],
            "id": 1,
            "left_children": [1, -1, 3, -1, -1],
            "loss_changes": [4.0, 0.0, 1.0, 0.0, 0.0],
            "parents": [2147483647, 0, 0, 2, 2],
            "right_children": [2, -1, 4, -1, -1],
            "split_conditions": [0.0, -0.5, 1.5, 0.0625, 0.75],
            "split_indices": [1, 0, 0, 0, 0],
            "split_type": [0, 0, 0, 0, 0],
            "sum_hessian": [8.0, 4.0, 4.0, 2.0, 2.0],
            "tree_param": {"num_deleted": "0", "num_feature": "2", "num_nodes": "5",
                           "size_leaf_vector": "1"}
          }
        ]
      },
      "name": "gbtree"
    },
    "learner_model_param": {"base_score": "{BASE}", "boost_from_average": "1",
                            "num_class": "0", "num_feature": "2", "num_target": "1"},
    "objective": {"name": "reg:squarederror", "reg_loss_param": {"scale_pos_weight": "1"}}
  },
  "version": [1, 7, 6]
}"#;

fn hand_made_xgboost(base: &str, t: &str, f: &str) -> String {
    XGB_HAND_MADE
        .replace("{BASE}", base)
        .replace("{T}", t)
        .replace("{F}", f)
}

#[test]
fn xgboost_hand_made_fixture_predictions() {
    let nan = f64::NAN;
    // (x, expected) with base_score 0.5; path through tree 0, then tree 1:
    let cases = [
        // 0 < 0.5 → 1; -2 < -1 → leaf 0.25.   -2 < 0 → leaf -0.5.   0.5 + 0.25 - 0.5
        ([0.0, -2.0], 0.25),
        // 0.5 < 0.5 no → 2; 0 < 2 → 0.375.   0 < 0 no → 2; 0.5 < 1.5 → 0.0625.
        ([0.5, 0.0], 0.9375),
        // → 2; 3 < 2 no → 1.0.   → 2; 2 < 1.5 no → 0.75.   0.5 + 1 + 0.75
        ([2.0, 3.0], 2.25),
        // NaN → left (default) → 1; -1 < -1 no → -0.125.   -1 < 0 → -0.5.
        ([nan, -1.0], -0.125),
        // → 2; NaN → right → 1.0.   NaN → right → 2; 1 < 1.5 → 0.0625.
        ([1.0, nan], 1.5625),
        // NaN → left → 1; NaN → right → -0.125.   NaN → right → 2; NaN → left → 0.0625.
        ([nan, nan], 0.4375),
    ];
    // XGBoost 1.x writes base_score "5E-1" and default_left as booleans; ≥ 3.0 writes
    // "[5E-1]" and 0/1 integers. Both must read the same.
    for json in [
        hand_made_xgboost("5E-1", "true", "false"),
        hand_made_xgboost("[5E-1]", "1", "0"),
    ] {
        let model = BoostedTrees::from_xgboost_json(&json).unwrap();
        assert_eq!(model.base_score(), 0.5);
        assert_eq!(model.feature_names(), ["f0", "f1"]);
        assert_eq!(model.input_precision(), InputPrecision::F32);
        assert_eq!(model.learning_rate(), None, "not stored in the model file");
        for (x, expected) in cases {
            assert_eq!(model.predict(&x), expected, "x = {x:?}");
        }
        // Gain importance from loss_changes: f0 = 10 (t0 root) + 1 (t1 node 2);
        // f1 = 2 + 3 (t0) + 4 (t1 root).
        assert_eq!(model.feature_importance(), [11.0, 9.0]);
        // Breadth-first ids were renumbered pre-order: t0 root's right child is now node 4.
        let Node::Split { left, right, .. } = model.trees()[0].nodes()[0] else {
            panic!("root is a split")
        };
        assert_eq!((left, right), (1, 4));
        // The import converts to our format and back without change.
        let back = BoostedTrees::from_json(&model.to_json()).unwrap();
        assert_eq!(back, model);
    }
}

#[test]
fn xgboost_import_rounds_inputs_to_f32_like_xgboost() {
    // One split at 0.1, stored by XGBoost as the f32 0.1 = 0.100000001490116…. XGBoost reads
    // the input 0.1 (f64) as the same f32, so 0.1 < 0.1 is false and it goes right; a plain
    // f64 comparison would send it left.
    let json = hand_made_xgboost("0", "false", "false").replace(
        r#""split_conditions": [0.5, -1.0, 2.0, 0.25, -0.125, 0.375, 1.0]"#,
        r#""split_conditions": [0.1, -1.0, 2.0, 0.25, -0.125, 0.375, 1.0]"#,
    );
    let model = BoostedTrees::from_xgboost_json(&json).unwrap();
    // Tree 1 adds 0.0625 for x = (·, 0.0) with x0 < 1.5. Tree 0: right branch, 0 < 2 → 0.375.
    assert_eq!(model.predict(&[0.1, 0.0]), 0.375 + 0.0625);
    // Just below the f32 0.1 in f32 terms goes left: -1 ≤ 0 → leaf -0.125.
    assert_eq!(model.predict(&[0.099_999_99, 0.0]), -0.125 + 0.0625);
}

#[test]
fn xgboost_unsupported_models_are_rejected() {
    let base = hand_made_xgboost("5E-1", "true", "false");
    let cases = [
        base.replace("reg:squarederror", "binary:logistic"),
        base.replace(r#""name": "gbtree""#, r#""name": "dart""#),
        base.replacen(
            r#""split_type": [0, 0, 0, 0, 0, 0, 0]"#,
            r#""split_type": [1, 0, 0, 0, 0, 0, 0]"#,
            1,
        ),
        base.replacen(r#""num_target": "1""#, r#""num_target": "2""#, 1),
        base.replacen(
            r#""split_indices": [1, 0, 0, 0, 0]"#,
            r#""split_indices": [7, 0, 0, 0, 0]"#,
            1,
        ),
        base.replacen(
            r#""left_children": [1, -1, 3, -1, -1]"#,
            r#""left_children": [1, -1, 0, -1, -1]"#,
            1,
        ),
        base.replacen(
            r#""base_score": "5E-1""#,
            r#""base_score": "[5E-1,1E0]""#,
            1,
        ),
    ];
    for bad in cases {
        assert_ne!(bad, base);
        assert!(BoostedTrees::from_xgboost_json(&bad).is_err());
    }
}

const FIXTURES: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/fixtures/xgboost");

#[derive(serde::Deserialize)]
struct Golden {
    xgboost_version: String,
    features: Vec<Vec<Option<f64>>>,
    predictions: Vec<f64>,
}

#[test]
fn xgboost_real_fixture_matches_xgboost_predictions() {
    // model.json and golden.json come from tests/fixtures/xgboost/generate.py (XGBoost's own
    // save_model and predict; 8 trees, depth 4, hist, rows with NaN and rows on thresholds).
    let model = BoostedTrees::load_xgboost(format!("{FIXTURES}/model.json")).unwrap();
    let golden: Golden =
        serde_json::from_str(&std::fs::read_to_string(format!("{FIXTURES}/golden.json")).unwrap())
            .unwrap();
    assert!(!golden.xgboost_version.is_empty());
    assert_eq!(model.trees().len(), 8);
    assert_eq!(model.n_features(), 6);
    for (row, &expected) in golden.features.iter().zip(&golden.predictions) {
        let x: Vec<f64> = row.iter().map(|v| v.unwrap_or(f64::NAN)).collect();
        // XGBoost sums base_score and the 8 leaves in f32; we sum in f64. Each f32 addition
        // errs by ≤ 2^-24·|partial sum| (< 3), so 8 additions stay below 8·3·6e-8 ≈ 1.4e-6.
        let ours = model.predict(&x);
        assert!(
            (ours - expected).abs() < 2e-6,
            "{x:?}: {ours} vs {expected}"
        );
        // Emulating XGBoost's f32 accumulation on our routing reproduces it bit for bit,
        // which checks every leaf reached (including NaN and on-threshold rows).
        let mut acc = model.base_score() as f32;
        for tree in model.trees() {
            acc += tree.predict_by(|j| f64::from(x[j] as f32)) as f32;
        }
        assert_eq!(f64::from(acc), expected, "{x:?}");
    }
}
