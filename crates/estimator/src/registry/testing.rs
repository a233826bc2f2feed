//! A test-only estimator, written as a new built-in one would be: its own
//! code (here: hold the last fix) plus one [`EstimatorEntry`]
//! (ARCHITECTURE.md, "Adding an estimator"). The registry's tests and
//! config's (feature `test-estimator`) register it with
//! [`Registry::with`](super::Registry::with).

use super::{EstimatorEntry, Timing};
use crate::{
    CustomEstimator, Estimate, Estimator, EstimatorConfig, EstimatorFactory, GnssFix, ImuSample,
    RunInfo, SensorNoise,
};

/// Builds a [`HoldFix`].
#[derive(Debug)]
pub struct HoldFixFactory;

/// Estimates the last GNSS fix's position at every IMU sample (NaN for the
/// rest), from the first fix on.
pub struct HoldFix(Option<GnssFix>);

impl EstimatorFactory for HoldFixFactory {
    fn build(&self, _: &SensorNoise, _: &RunInfo) -> Box<dyn Estimator> {
        Box::new(HoldFix(None))
    }
    fn describe(&self) -> String {
        "hold-fix".into()
    }
}

impl Estimator for HoldFix {
    fn name(&self) -> &str {
        "hold-fix"
    }
    fn on_gnss(&mut self, fix: &GnssFix) {
        self.0 = Some(*fix);
    }
    fn on_imu(&mut self, imu: &ImuSample) -> Option<Estimate> {
        let fix = self.0?;
        Some(Estimate {
            x_m: fix.x_m,
            y_m: fix.y_m,
            ..Estimate::nan(imu.t_s)
        })
    }
}

/// The test estimator's one registry entry.
pub const HOLD_FIX: EstimatorEntry = EstimatorEntry {
    name: "hold-fix",
    timing: Timing::Online,
    default_run: false,
    table: None,
    config: |_| EstimatorConfig::Custom(CustomEstimator::new("hold-fix", HoldFixFactory)),
    variants: None,
    variants_doc: "",
};
