//! `gate = { chi2 = …, reset_after_s = … }` under `[estimators.cascade]`,
//! `[estimators.naive-ca]` and `[estimators.ins-ekf]`: the χ² innovation gate
//! of `vdbench_estimator::gate` (absent: ungated, the default of every
//! estimator). Left-out keys take the gate's defaults (χ² 13.82, the 0.999
//! quantile for 2 dof; reset after 5 s of consecutive rejections).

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
}

/// The table as the estimator's parameters (`None`: ungated). Validated by
/// the estimator's own `validate` (field names `gate.chi2`, `gate.reset_after_s`).
pub fn resolve_gate(t: &Option<GateTable>) -> Option<GateParams> {
    let t = t.as_ref()?;
    let d = GateParams::default();
    Some(GateParams {
        chi2: t.chi2.unwrap_or(d.chi2),
        reset_after_s: t.reset_after_s.unwrap_or(d.reset_after_s),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn left_out_keys_take_the_defaults() {
        assert_eq!(resolve_gate(&None), None);
        let t = GateTable {
            chi2: Some(9.21),
            reset_after_s: None,
        };
        assert_eq!(
            resolve_gate(&Some(t)),
            Some(GateParams {
                chi2: 9.21,
                reset_after_s: 5.0
            })
        );
    }
}
