//! What a training run writes: the model-set file and the training report.

use std::collections::BTreeMap;

use serde::Serialize;

/// One cross-validation fold's figures.
#[derive(Debug, Serialize)]
pub(super) struct FoldReport {
    pub(super) rmse_rad: f64,
    pub(super) max_error_rad: f64,
    /// Held-out rows whose error exceeds δ.
    pub(super) over_delta: usize,
    /// Their share of the fold's rows.
    pub(super) over_delta_rate: f64,
}

/// What was learned for one motor type (written to `NAME.report.json`).
#[derive(Debug, Serialize)]
pub(super) struct TypeReport {
    pub(super) motor_type: String,
    pub(super) file: String,
    pub(super) training_joints: Vec<String>,
    pub(super) served_joints: Vec<String>,
    pub(super) rows: usize,
    pub(super) features: Vec<String>,
    pub(super) importance: Vec<(String, f64)>,
    pub(super) folds: Vec<FoldReport>,
    pub(super) cv_rmse_rad: f64,
    pub(super) cv_max_error_rad: f64,
    /// Share of all held-out rows whose error exceeds δ (the thesis' false-positive rate).
    pub(super) cv_over_delta_rate: f64,
    pub(super) target_rms_rad: f64,
    pub(super) training_nrmse_fit_percent: f64,
    pub(super) training_time_s: f64,
    pub(super) test_rows: Option<usize>,
    pub(super) test_rmse_rad: Option<f64>,
    pub(super) test_nrmse_fit_percent: Option<f64>,
    /// Share of the test rows whose unfiltered error exceeds δ.
    pub(super) test_over_delta_rate: Option<f64>,
}

/// The whole training run's report.
#[derive(Debug, Serialize)]
pub(super) struct Report {
    pub(super) model: &'static str,
    pub(super) data: Vec<String>,
    pub(super) test: Vec<String>,
    pub(super) motor_types: Vec<TypeReport>,
    pub(super) test_nrmse_fit_percent: Option<f64>,
    /// The threshold δ (degrees) the `*_over_delta_rate` figures count against.
    pub(super) delta_deg: f64,
    /// Share of all validation rows over δ, every motor type together.
    pub(super) cv_over_delta_rate: f64,
    /// Share of all test rows over δ (unfiltered), every motor type together.
    pub(super) test_over_delta_rate: Option<f64>,
}

/// The set file (`tact-contact-models`, read by `model_set::load_model_set`).
#[derive(Serialize)]
pub(super) struct SetFile {
    pub(super) format: &'static str,
    pub(super) version: u32,
    #[serde(skip_serializing_if = "BTreeMap::is_empty")]
    pub(super) mirror_signs: BTreeMap<String, f64>,
    pub(super) models: Vec<SetEntry>,
}

#[derive(Serialize)]
pub(super) struct SetEntry {
    pub(super) file: String,
    pub(super) features: Vec<String>,
    pub(super) joints: Vec<String>,
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub(super) mirrored: Vec<String>,
}
