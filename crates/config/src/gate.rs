//! `gate = { chi2 = …, reset_after_s = …, min_rejections = … }` under
//! `[estimators.cascade]`, `[estimators.naive-ca]`, `[estimators.ins-ekf]`
//! and `[estimators.es-ins]`: the χ² innovation gate of
//! `vdbench_estimator::gate`. The first three are ungated when the table is
//! absent, and its left-out keys take the gate's defaults (χ² 13.82, the
//! 0.999 quantile for 2 dof; reset after 5 s of consecutive rejections; 1
//! rejection). `es-ins` gates by default (`ES_INS_GATE`: χ² 13.8, 5 s since
//! the last accepted fix, 3 rejections in a row), and its left-out keys
//! take those; its old keys `gnss_gate_chi2`, `gnss_reset_timeout_s` and
//! `gnss_reset_min_rejections` stay accepted as aliases of `gate.chi2`,
//! `gate.reset_after_s` and `gate.min_rejections` ([`resolve_es_ins_gate`]).

use crate::error::ConfigError;
use crate::source::SourceDoc;
use serde::{Deserialize, Serialize};
use vdbench_estimator::gate::GateParams;

/// `gate = { … }`.
#[derive(Debug, Clone, PartialEq, Default, Deserialize, Serialize)]
#[serde(default, deny_unknown_fields)]
pub struct GateTable {
    /// NIS threshold (> 0).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub chi2: Option<f64>,
    /// Seconds of consecutive rejections before a reset (≥ 0; `inf`: never).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub reset_after_s: Option<f64>,
    /// Rejections in a row a reset needs (≥ 1).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub min_rejections: Option<u32>,
}

/// The table as the estimator's parameters (`None`: ungated). Validated by
/// the estimator's own `validate` (field names `gate.chi2`, `gate.reset_after_s`).
pub fn resolve_gate(t: &Option<GateTable>) -> Option<GateParams> {
    Some(gate_over(t.as_ref()?, GateParams::default()))
}

/// The table's keys over `base` (left-out keys keep `base`'s values).
fn gate_over(t: &GateTable, base: GateParams) -> GateParams {
    GateParams {
        chi2: t.chi2.unwrap_or(base.chi2),
        reset_after_s: t.reset_after_s.unwrap_or(base.reset_after_s),
        min_rejections: t.min_rejections.unwrap_or(base.min_rejections),
        clock: base.clock,
    }
}

/// The old `[estimators.es-ins]` spellings of the gate's keys:
/// `gnss_gate_chi2`, `gnss_reset_timeout_s`, `gnss_reset_min_rejections`
/// (each `None` when absent).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct EsInsGateAliases {
    /// `gnss_gate_chi2`, alias of `gate.chi2`.
    pub gnss_gate_chi2: Option<f64>,
    /// `gnss_reset_timeout_s`, alias of `gate.reset_after_s`.
    pub gnss_reset_timeout_s: Option<f64>,
    /// `gnss_reset_min_rejections`, alias of `gate.min_rejections`.
    pub gnss_reset_min_rejections: Option<u32>,
}

/// The `es-ins` gate: `gate = { … }` and the old keys over `base` (its
/// default, `ES_INS_GATE`), both spellings giving the same parameters; a
/// parameter given both ways is an error on the old key (file, line, key).
pub fn resolve_es_ins_gate(
    src: &SourceDoc,
    prefix: &str,
    t: &Option<GateTable>,
    old: &EsInsGateAliases,
    base: GateParams,
) -> Result<GateParams, ConfigError> {
    let new = t.clone().unwrap_or_default();
    let both = [
        (
            "gnss_gate_chi2",
            "chi2",
            old.gnss_gate_chi2.is_some() && new.chi2.is_some(),
        ),
        (
            "gnss_reset_timeout_s",
            "reset_after_s",
            old.gnss_reset_timeout_s.is_some() && new.reset_after_s.is_some(),
        ),
        (
            "gnss_reset_min_rejections",
            "min_rejections",
            old.gnss_reset_min_rejections.is_some() && new.min_rejections.is_some(),
        ),
    ];
    if let Some((alias, key, _)) = both.iter().find(|b| b.2) {
        return Err(src.invalid_value(
            &format!("{prefix}.{alias}"),
            "",
            format!(
                "absent when {prefix}.gate.{key} is given: `{alias}` is the old spelling \
                 of `gate.{key}`; give it once"
            ),
        ));
    }
    let merged = GateTable {
        chi2: new.chi2.or(old.gnss_gate_chi2),
        reset_after_s: new.reset_after_s.or(old.gnss_reset_timeout_s),
        min_rejections: new.min_rejections.or(old.gnss_reset_min_rejections),
    };
    Ok(gate_over(&merged, base))
}

/// The file key of a gate field in `es-ins`' error: the old spelling when
/// the file used it (`gate.chi2` → `gnss_gate_chi2`), else `field` itself.
pub fn es_ins_gate_field<'a>(field: &'a str, old: &EsInsGateAliases) -> &'a str {
    match field {
        "gate.chi2" if old.gnss_gate_chi2.is_some() => "gnss_gate_chi2",
        "gate.reset_after_s" if old.gnss_reset_timeout_s.is_some() => "gnss_reset_timeout_s",
        "gate.min_rejections" if old.gnss_reset_min_rejections.is_some() => {
            "gnss_reset_min_rejections"
        }
        other => other,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn left_out_keys_take_the_defaults() {
        assert_eq!(resolve_gate(&None), None);
        let t = GateTable {
            chi2: Some(9.21),
            ..GateTable::default()
        };
        assert_eq!(
            resolve_gate(&Some(t)),
            Some(GateParams {
                chi2: 9.21,
                reset_after_s: 5.0,
                min_rejections: 1,
                ..GateParams::default()
            })
        );
    }
}
