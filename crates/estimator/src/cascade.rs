//! WORK IN PROGRESS (skeleton, replaced by the implementation).
use crate::{Estimate, Estimator, GnssFix, ImuSample, SensorNoise};

/// Parameters.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct CascadeParams {}

/// Estimator.
pub struct Cascade {
    _p: CascadeParams,
    _noise: SensorNoise,
}

impl Cascade {
    /// Builds it.
    pub fn new(p: CascadeParams, noise: SensorNoise) -> Self {
        Self { _p: p, _noise: noise }
    }
}

impl Estimator for Cascade {
    fn name(&self) -> &str {
        "cascade"
    }
    fn on_gnss(&mut self, _fix: &GnssFix) {}
    fn on_imu(&mut self, _imu: &ImuSample) -> Option<Estimate> {
        None
    }
}
