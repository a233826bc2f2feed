//! WORK IN PROGRESS (skeleton, replaced by the implementation).
use crate::{Estimate, Estimator, GnssFix, ImuSample, SensorNoise};

/// Parameters.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct InsEkfParams {}

/// Estimator.
pub struct InsEkf {
    _p: InsEkfParams,
    _noise: SensorNoise,
}

impl InsEkf {
    /// Builds it.
    pub fn new(p: InsEkfParams, noise: SensorNoise) -> Self {
        Self { _p: p, _noise: noise }
    }
}

impl Estimator for InsEkf {
    fn name(&self) -> &str {
        "ins-ekf"
    }
    fn on_gnss(&mut self, _fix: &GnssFix) {}
    fn on_imu(&mut self, _imu: &ImuSample) -> Option<Estimate> {
        None
    }
}

/// Smoother.
pub struct InsRts(InsEkf);

impl InsRts {
    /// Builds it.
    pub fn new(p: InsEkfParams, noise: SensorNoise) -> Self {
        Self(InsEkf::new(p, noise))
    }
}

impl Estimator for InsRts {
    fn name(&self) -> &str {
        "ins-rts"
    }
    fn on_gnss(&mut self, fix: &GnssFix) {
        self.0.on_gnss(fix)
    }
    fn on_imu(&mut self, imu: &ImuSample) -> Option<Estimate> {
        self.0.on_imu(imu);
        None
    }
}
