//! The Rust external example through the real pipe gives the in-process
//! filter's metrics bit for bit.

use vdbench_estimator::{CustomEstimator, EstimatorConfig};
use vdbench_example_custom::{CvKfFactory, DEFAULT_Q_ACCEL_M2PS3};
use vdbench_external::ExternalSpec;
use vdbench_sweep::{run_once, MetricsConfig, RunSpec};

#[test]
fn the_process_equals_the_in_process_filter() {
    let ext = ExternalSpec::new("rust-cv-kf", vec![env!("CARGO_BIN_EXE_rust-cv-kf").into()]);
    let inproc = CvKfFactory {
        q_accel_m2ps3: DEFAULT_Q_ACCEL_M2PS3,
    };
    let mut scenario = vdbench_sim::presets::circle();
    scenario.sim.duration_s = 20.0;
    let spec = RunSpec::matched(
        scenario,
        vec![
            EstimatorConfig::Custom(CustomEstimator::new("ext", ext)),
            EstimatorConfig::Custom(CustomEstimator::new("in", inproc)),
        ],
        MetricsConfig::default(),
    );
    let r = run_once(&spec, 2).expect("runs");
    let (a, b) = (&r.per_estimator[0].1, &r.per_estimator[1].1);
    assert!(a.pos_rmse_m.is_finite() && a.nees_pos.is_finite());
    for ((name, x), (_, y)) in a.iter().zip(b.iter()) {
        assert!(
            x.to_bits() == y.to_bits() || (x.is_nan() && y.is_nan()),
            "{name}: {x} vs {y}"
        );
    }
}
