//! The built-in estimator names and every estimator's parameters at once,
//! as a scenario file resolves them (`[estimators]`, crate `vdbench-config`)
//! and as replay's `--estimators` picks from them (crate `vdbench-study`).

use crate::cascade::CascadeParams;
use crate::es_ins::EsInsParams;
use crate::ins_ekf::InsEkfParams;
use crate::naive_ca::NaiveCaParams;
use crate::{CustomEstimator, EstimatorConfig};

pub use crate::{DEFAULT_RUN, ESTIMATOR_NAMES};

/// The estimator parameters of a scenario, resolved and validated.
#[derive(Debug, Clone, PartialEq)]
pub struct ResolvedEstimators {
    /// `[estimators.cascade]`.
    pub cascade: CascadeParams,
    /// `[estimators.naive-ca]`.
    pub naive_ca: NaiveCaParams,
    /// `[estimators.ins-ekf]` (also `ins-rts`).
    pub ins_ekf: InsEkfParams,
    /// `[estimators.external.<name>]` (processes speaking docs/PROTOCOL.md), in name order.
    pub external: Vec<CustomEstimator>,
    /// `[estimators.es-ins]`.
    pub es_ins: EsInsParams,
}

impl ResolvedEstimators {
    /// The configuration of the estimator called `name`, if it exists
    /// (a built-in entry or an external estimator; no named variants).
    pub fn config(&self, name: &str) -> Option<EstimatorConfig> {
        match crate::BUILTINS.iter().find(|e| e.name == name) {
            Some(e) => Some((e.config)(self)),
            None => self
                .external
                .iter()
                .find(|e| e.name == name)
                .map(|c| EstimatorConfig::Custom(c.clone())),
        }
    }
}

impl Default for ResolvedEstimators {
    /// Every estimator's own defaults and no external estimator (what
    /// replay uses without `--config`).
    fn default() -> Self {
        Self {
            cascade: CascadeParams::default(),
            naive_ca: NaiveCaParams::default(),
            ins_ekf: InsEkfParams::default(),
            external: Vec::new(),
            es_ins: EsInsParams::default(),
        }
    }
}
