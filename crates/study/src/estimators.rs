//! Estimator names and what they resolve to: the four of SPEC §4 plus the
//! replay's variants (`cascade-b<β>`, `ins-ekf-bias`, `ins-rts-bias`), `es-ins`
//! and its ablation names (`es-ins-no3d`, …).

use vdbench_estimator::registry::{Registry, VariantError};
use vdbench_estimator::EstimatorConfig;

use crate::UsageError;

pub use vdbench_estimator::resolved::{ResolvedEstimators, ESTIMATOR_NAMES};

/// One estimator of a replay: its output name and configuration.
#[derive(Debug, Clone, PartialEq)]
pub struct NamedEstimator {
    /// Output name (files, tables): a name of [`ESTIMATOR_NAMES`] or `cascade-b<β>`.
    pub name: String,
    /// What to build.
    pub config: EstimatorConfig,
}

/// The estimator parameters used when no `--config` is given: every
/// estimator crate's own defaults.
pub fn default_estimator_params() -> ResolvedEstimators {
    ResolvedEstimators::default()
}

/// The vehicle of `--vehicle`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
pub enum VehicleChoice {
    /// A car or wheeled robot: no sideslip, no vertical body velocity; stops are stops.
    Wheeled,
    /// Anything else (a boat, a walking or flying robot, the simulator's swaying robot).
    Free,
}

/// `es-ins` ablation names (the registry's; re-exported where they were).
pub use vdbench_estimator::ES_INS_ABLATIONS;

/// Applies `--vehicle` to every `es-ins` configuration: `wheeled` switches
/// NHC and ZUPT on (except where an ablation name switched one off), `free`
/// off; `None` keeps the configured values.
pub fn apply_vehicle(estimators: &mut [NamedEstimator], vehicle: Option<VehicleChoice>) {
    let Some(vehicle) = vehicle else { return };
    for e in estimators {
        if let EstimatorConfig::EsIns(p) = &mut e.config {
            let on = vehicle == VehicleChoice::Wheeled;
            p.nhc = on && !e.name.ends_with("-nonhc");
            p.zupt = on && !e.name.ends_with("-nozupt");
        }
    }
}

/// Resolves output names to configurations through the estimator
/// registry ([`Registry::resolve`]): a name of [`ESTIMATOR_NAMES`] takes
/// `base`'s parameters; the named variants (`cascade-b<β>`, `ins-ekf-bias`,
/// `ins-rts-bias`, the `es-ins` ablations) are the registry's. Names must be
/// unique.
pub fn resolve_estimators(
    names: &[String],
    base: &ResolvedEstimators,
) -> std::result::Result<Vec<NamedEstimator>, UsageError> {
    if names.is_empty() {
        return Err(UsageError("--estimators: the list is empty".into()));
    }
    let registry = Registry::builtin();
    let mut out: Vec<NamedEstimator> = Vec::with_capacity(names.len());
    for name in names {
        if out.iter().any(|e| &e.name == name) {
            return Err(UsageError(format!(
                "--estimators: `{name}` is listed twice (each estimator runs once)"
            )));
        }
        let config = registry.resolve(name, base).map_err(|e| match e {
            VariantError::Invalid(why) => UsageError(format!("--estimators: {why}")),
            VariantError::Unknown => UsageError(format!(
                "--estimators: unknown estimator `{name}`; allowed: {}, {}",
                registry.names().join(", "),
                registry.variants_doc().join(", ")
            )),
        })?;
        out.push(NamedEstimator {
            name: name.clone(),
            config,
        });
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use vdbench_estimator::ins_ekf::BiasStates;

    #[test]
    fn estimator_names_resolve_with_beta_variants() {
        let base = default_estimator_params();
        let names: Vec<String> = ["ins-ekf", "cascade", "cascade-b1.35"]
            .iter()
            .map(|s| s.to_string())
            .collect();
        let e = resolve_estimators(&names, &base).unwrap();
        assert_eq!(e.len(), 3);
        assert_eq!(e[0].config.name(), "ins-ekf");
        match (&e[1].config, &e[2].config) {
            (EstimatorConfig::Cascade(a), EstimatorConfig::Cascade(b)) => {
                assert_eq!(a.beta.get(), 1.0);
                assert_eq!(b.beta.get(), 1.35);
                assert_eq!(b.n, a.n, "other parameters from the base");
            }
            other => panic!("{other:?}"),
        }
        let e = resolve_estimators(&["ins-rts-bias".to_string()], &base).unwrap();
        match &e[0].config {
            EstimatorConfig::InsRts(p) => assert_eq!(p.bias_states, BiasStates::AccelAndGyro),
            other => panic!("{other:?}"),
        }
        for (bad, needle) in [
            (vec!["kalman"], "unknown estimator `kalman`"),
            (vec!["naive-ca-bias"], "unknown estimator `naive-ca-bias`"),
            (vec!["cascade-bx"], "β must be"),
            (vec!["cascade-b-1"], "β must be"),
            (vec!["cascade-binf"], "β must be"),
            (vec!["ins-ekf", "ins-ekf"], "listed twice"),
            (vec![], "empty"),
        ] {
            let names: Vec<String> = bad.iter().map(|s| s.to_string()).collect();
            let err = resolve_estimators(&names, &base).unwrap_err();
            assert!(err.0.contains(needle), "{}", err.0);
        }
    }
}
