//! WORK IN PROGRESS (skeleton, replaced by the implementation).
use crate::{Estimate, Estimator, GnssFix, ImuSample, SensorNoise};

/// Parameters.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct NaiveCaParams {}

/// Estimator.
pub struct NaiveCa {
    _p: NaiveCaParams,
    _noise: SensorNoise,
}

impl NaiveCa {
    /// Builds it.
    pub fn new(p: NaiveCaParams, noise: SensorNoise) -> Self {
        Self { _p: p, _noise: noise }
    }
}

impl Estimator for NaiveCa {
    fn name(&self) -> &str {
        "naive_ca"
    }
    fn on_gnss(&mut self, _fix: &GnssFix) {}
    fn on_imu(&mut self, _imu: &ImuSample) -> Option<Estimate> {
        None
    }
}
