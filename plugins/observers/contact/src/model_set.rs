//! Model sets: which trained error model serves which joints, read from one JSON file.
//!
//! ```json
//! {"format": "tact-contact-models", "version": 1,
//!  "models": [{"file": "roll_motor.json",
//!              "features": ["self.qdot_d", "self.qddot_d", "self.tau_d"],
//!              "joints": ["LShoulderRoll", "RShoulderRoll"]}]}
//! ```
//!
//! `file` (relative to the set file) is a `tact-error-model` JSON ([`crate::model`]); one
//! model per motor type may serve several joints (left models on right joints, as in the
//! thesis). `features` is the model's input order (see [`crate::features`]).
//!
//! # Mirroring
//!
//! A left-side model serves a right-side joint through the reflection about the robot's
//! sagittal plane. Two optional keys say how:
//!
//! ```json
//! {"format": "tact-contact-models", "version": 1,
//!  "mirror_signs": {"RShoulderRoll": -1, "HipRoll": -1, "HeadYaw": -1},
//!  "models": [{"file": "roll_motor.json", "features": ["self.qdot_d", "parent.tau_d"],
//!              "joints": ["LShoulderRoll", "RShoulderRoll"],
//!              "mirrored": ["RShoulderRoll"]}]}
//! ```
//!
//! - `mirror_signs`: for every joint whose coordinate changes sign under the reflection,
//!   −1 (a right roll or yaw joint against its left twin, a roll or yaw joint on the
//!   middle line such as `HipRoll`); joints not listed keep theirs (+1: pitch joints, the
//!   hands). `tact observer train-contact` derives it from the robot model: a right
//!   joint's sign is the one its limits give against its left twin's (`[l, u]` against
//!   `[−u, −l]`) and, where the limits are symmetric, the one its axis gives against the
//!   reflected axis of its twin (an axis is a pseudo-vector: a ↦ −(a_x, −a_y, a_z)); a
//!   middle joint's sign compares its axis with its own reflection.
//! - `mirrored` (a subset of `joints`): the joints served by the mirror image of the
//!   model. For such a joint J every feature of a joint N (J itself, its parent, child or
//!   a named joint) is read times `sign(N)`, and the model's output is multiplied by
//!   `sign(J)`: the right arm's motion is turned into the left arm's mirror motion, the
//!   left model predicts the left error, which is turned back. Every quantity of
//!   [`crate::features`] is odd under this sign change (velocities, accelerations,
//!   torques, their smoothed values and directions), so a mirrored motion gives exactly
//!   the mirrored prediction.

use crate::features::FeatureSpec;
use crate::model::SavedModel;
use crate::observer::JointModel;
use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::Path;
use std::sync::Arc;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct SetFile {
    format: String,
    version: u32,
    #[serde(default)]
    mirror_signs: BTreeMap<String, f64>,
    models: Vec<Entry>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Entry {
    file: String,
    features: Vec<String>,
    joints: Vec<String>,
    #[serde(default)]
    mirrored: Vec<String>,
}

/// The signs of the joints' coordinates under the reflection about the sagittal plane
/// (see the module documentation); a joint not listed has sign 1.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Mirror {
    signs: BTreeMap<String, f64>,
}

impl Mirror {
    /// The reflection with sign −1 for every joint in `flipped`.
    pub fn new<S: AsRef<str>>(flipped: &[S]) -> Self {
        Self {
            signs: flipped
                .iter()
                .map(|j| (j.as_ref().to_string(), -1.0))
                .collect(),
        }
    }

    /// The sign of `joint`'s coordinate under the reflection (1 or −1).
    pub fn sign(&self, joint: &str) -> f64 {
        self.signs.get(joint).copied().unwrap_or(1.0)
    }

    /// The joints of sign −1, in name order.
    pub fn flipped(&self) -> impl Iterator<Item = &str> {
        self.signs.keys().map(String::as_str)
    }
}

/// Reads a model set into `(joint, model)` pairs (the [`crate::observer::ModelLoader`] of
/// the registered `ContactObserver`).
pub fn load_model_set(path: &Path) -> Result<Vec<(String, JointModel)>, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("cannot read: {e}"))?;
    let set: SetFile =
        serde_json::from_str(&text).map_err(|e| format!("invalid model set: {e}"))?;
    if set.format != "tact-contact-models" || set.version != 1 {
        return Err(format!(
            "format is '{}' version {}, expected 'tact-contact-models' version 1",
            set.format, set.version
        ));
    }
    for (j, s) in &set.mirror_signs {
        if *s != -1.0 && *s != 1.0 {
            return Err(format!("mirror_signs.{j}: {s}, expected -1 or 1"));
        }
    }
    let mirror = Arc::new(Mirror {
        signs: set
            .mirror_signs
            .into_iter()
            .filter(|(_, s)| *s == -1.0)
            .collect(),
    });
    let base = path.parent().unwrap_or(Path::new("."));
    let mut out = Vec::new();
    for (i, e) in set.models.iter().enumerate() {
        if let Some(j) = e.mirrored.iter().find(|j| !e.joints.contains(j)) {
            return Err(format!(
                "models[{i}].mirrored: '{j}' is not one of the entry's joints"
            ));
        }
        let file = base.join(&e.file);
        let model = SavedModel::load(&file)
            .map_err(|err| format!("models[{i}]: {}: {err}", file.display()))?;
        let spec = FeatureSpec::parse(&e.features)
            .map_err(|err| format!("models[{i}].features: {err}"))?;
        let shared: Arc<dyn crate::model::ErrorModel> = Arc::new(model);
        for j in &e.joints {
            let jm = JointModel::new(spec.clone(), shared.clone());
            out.push((
                j.clone(),
                if e.mirrored.contains(j) {
                    jm.with_mirror(mirror.clone())
                } else {
                    jm
                },
            ));
        }
    }
    Ok(out)
}
