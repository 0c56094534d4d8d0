//! The candidate features: the named sets of `--features` and the per-type overrides.

use std::collections::BTreeMap;

use anyhow::{anyhow, bail, Context, Result};

use crate::features::FeatureSpec;

/// The 9 neighbourhood features, the lagged loads, then the memory features.
pub(super) fn lagged_memory() -> FeatureSpec {
    FeatureSpec::neighbourhood().with_lagged().with_memory()
}

/// The `gravity` candidates and the joint's friction state over the measured load.
pub(super) fn friction() -> FeatureSpec {
    lagged_memory().with_measured_gravity().with_friction()
}

/// The `gravity` candidates and the joint's friction state over the desired load.
pub(super) fn desired_friction() -> FeatureSpec {
    lagged_memory()
        .with_measured_gravity()
        .with_desired_friction()
}

/// The `--type-features` overrides (`TYPE=FEATURES`), by motor type; each type must be one
/// of `by_type`'s and appear once.
pub(super) fn type_candidates(
    given: &[String],
    by_type: &BTreeMap<String, Vec<String>>,
) -> Result<BTreeMap<String, (FeatureSpec, bool)>> {
    let mut out = BTreeMap::new();
    for g in given {
        let Some((mtype, features)) = g.split_once('=') else {
            bail!("--type-features `{g}`: expected TYPE=FEATURES, e.g. roll=gravity");
        };
        let mtype = mtype.trim();
        if !by_type.contains_key(mtype) {
            bail!(
                "--type-features `{g}`: no motor type '{mtype}' among the training joints' \
                 (types: {})",
                by_type.keys().cloned().collect::<Vec<_>>().join(", ")
            );
        }
        let c = candidate_features(features.trim())
            .with_context(|| format!("--type-features `{g}`"))?;
        if out.insert(mtype.to_string(), c).is_some() {
            bail!("--type-features: motor type '{mtype}' is given twice");
        }
    }
    Ok(out)
}

/// The candidate features and whether to keep only the most important ones.
pub(super) fn candidate_features(text: &str) -> Result<(FeatureSpec, bool)> {
    match text {
        "auto" => Ok((FeatureSpec::neighbourhood(), true)),
        "all" => Ok((FeatureSpec::neighbourhood(), false)),
        "memory" => Ok((FeatureSpec::neighbourhood_with_memory(), true)),
        "memory-all" => Ok((FeatureSpec::neighbourhood_with_memory(), false)),
        "lagged" => Ok((FeatureSpec::neighbourhood().with_lagged(), true)),
        "lagged-all" => Ok((FeatureSpec::neighbourhood().with_lagged(), false)),
        "lagged-memory" => Ok((lagged_memory(), true)),
        "lagged-memory-all" => Ok((lagged_memory(), false)),
        "gravity" => Ok((lagged_memory().with_measured_gravity(), true)),
        "gravity-all" => Ok((lagged_memory().with_measured_gravity(), false)),
        "friction" => Ok((friction(), true)),
        "friction-all" => Ok((friction(), false)),
        "friction-desired" => Ok((desired_friction(), true)),
        "friction-desired-all" => Ok((desired_friction(), false)),
        list => {
            let names: Vec<&str> = list.split(',').map(str::trim).collect();
            let spec = FeatureSpec::parse(&names)
                .map_err(|e| anyhow!("--features: {e} (or give `auto` or `all`)"))?;
            Ok((spec, false))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn named_sets_hold_the_documented_candidates() {
        // The candidates: 9 + lagged loads of self, parent, child (+ 2 memory features).
        let (lag, select) = candidate_features("lagged").unwrap();
        assert!(select);
        assert_eq!(lag.len(), 15);
        assert!(lag.names().contains(&"child.tau_d_ema".to_string()));
        let (all, select) = candidate_features("lagged-memory-all").unwrap();
        assert!(!select);
        assert_eq!(all.len(), 17);
        // 17 + the measured gravity of self, parent, child + one friction state.
        for (set, state) in [
            ("friction", "self.friction_play"),
            ("friction-desired", "self.friction_play_d"),
        ] {
            let (spec, select) = candidate_features(set).unwrap();
            assert!(select);
            assert_eq!(spec.len(), 21, "{set}");
            assert_eq!(spec.names().last().unwrap(), state);
            let (all, select) = candidate_features(&format!("{set}-all")).unwrap();
            assert!(!select);
            assert_eq!(all, spec);
        }
    }
}
