//! The named variants of the built-in estimators, as their registry entries
//! ([`crate::BUILTINS`]) claim them: `cascade-b<β>`, `ins-ekf-bias` /
//! `ins-rts-bias` and the `es-ins` ablations. Each rule is here once, so
//! `--estimators`, the Python binding and the tests resolve a name alike.

use crate::cascade::{Beta, CascadeParams};
use crate::es_ins::Attitude;
use crate::ins_ekf::{BiasStates, InsEkfParams};
use crate::registry::{VariantError, VariantResult};
use crate::resolved::ResolvedEstimators;
use crate::EstimatorConfig;

/// `es-ins` ablation names: each switches one part off
/// (`--estimators es-ins,es-ins-no3d,…`).
pub const ES_INS_ABLATIONS: [(&str, &str); 5] = [
    (
        "-no3d",
        "level attitude from the planar channels (no 3D attitude)",
    ),
    ("-nobias", "no bias states"),
    ("-nonhc", "no non-holonomic constraint"),
    ("-nozupt", "no zero-velocity updates"),
    ("-nogate", "no GNSS innovation gate (and so no reset)"),
];

/// `cascade-b<β>`: the base cascade with `beta = β`. β is checked by
/// [`Beta::new`], the one rule for β, so the name and the scenario key
/// accept the same values.
pub(crate) fn cascade_beta(name: &str, base: &ResolvedEstimators) -> Option<VariantResult> {
    let beta = name.strip_prefix("cascade-b")?;
    let beta = beta.parse().ok().and_then(|b| Beta::new(b).ok());
    Some(
        beta.map(|beta| {
            EstimatorConfig::Cascade(CascadeParams {
                beta,
                ..base.cascade.clone()
            })
        })
        .ok_or_else(|| {
            VariantError::Invalid(format!(
                "`{name}`: β must be a finite number > 0, e.g. cascade-b1.35"
            ))
        }),
    )
}

/// `ins-ekf-bias` / `ins-rts-bias`: the base filter with accelerometer and
/// gyro bias states (their initial σ and random walks from the base). Every
/// other `…-bias` name is refused rather than looked up further, so an
/// external estimator cannot take a name that reads like a variant.
pub(crate) fn ins_bias(name: &str, base: &ResolvedEstimators) -> Option<VariantResult> {
    let plain = name.strip_suffix("-bias")?;
    let ins = InsEkfParams {
        bias_states: BiasStates::AccelAndGyro,
        ..base.ins_ekf.clone()
    };
    Some(match plain {
        "ins-ekf" => Ok(EstimatorConfig::InsEkf(ins)),
        "ins-rts" => Ok(EstimatorConfig::InsRts(ins)),
        _ => Err(VariantError::Unknown),
    })
}

/// `es-ins<ablation>` ([`ES_INS_ABLATIONS`]): the base `es-ins` with one
/// part switched off.
pub(crate) fn es_ins_ablation(name: &str, base: &ResolvedEstimators) -> Option<VariantResult> {
    let suffix = name.strip_prefix("es-ins").filter(|s| !s.is_empty())?;
    let mut p = base.es_ins.clone();
    match ES_INS_ABLATIONS.iter().position(|(s, _)| *s == suffix) {
        Some(0) => p.attitude = Attitude::Level,
        Some(1) => p.bias_states = false,
        Some(2) => p.nhc = false,
        Some(3) => p.zupt = false,
        Some(4) => p.gate.chi2 = f64::INFINITY,
        _ => return Some(Err(VariantError::Unknown)),
    }
    Some(Ok(EstimatorConfig::EsIns(p)))
}
