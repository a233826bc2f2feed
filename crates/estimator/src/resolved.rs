//! The built-in estimator names and every estimator's parameters at once,
//! as a scenario file resolves them (`[estimators]`, crate `vdbench-config`)
//! and as replay's `--estimators` picks from them (crate `vdbench-study`).

use crate::cascade::CascadeParams;
use crate::es_ins::EsInsParams;
use crate::ins_ekf::InsEkfParams;
use crate::naive_ca::NaiveCaParams;
use crate::{CustomEstimator, EstimatorConfig};

/// The estimator names `estimators.run` and `--estimators` accept.
pub const ESTIMATOR_NAMES: [&str; 5] = ["cascade", "naive-ca", "ins-ekf", "ins-rts", "es-ins"];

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
    /// The configuration of the estimator called `name`, if it exists.
    pub fn config(&self, name: &str) -> Option<EstimatorConfig> {
        Some(match name {
            "cascade" => EstimatorConfig::Cascade(self.cascade.clone()),
            "naive-ca" => EstimatorConfig::NaiveCa(self.naive_ca.clone()),
            "ins-ekf" => EstimatorConfig::InsEkf(self.ins_ekf.clone()),
            "ins-rts" => EstimatorConfig::InsRts(self.ins_ekf.clone()),
            "es-ins" => EstimatorConfig::EsIns(self.es_ins.clone()),
            other => {
                EstimatorConfig::Custom(self.external.iter().find(|e| e.name == other)?.clone())
            }
        })
    }
}
