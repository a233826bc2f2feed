//! The filter loops are allocation-free (STYLE: static nalgebra sizes, a
//! fixed ring of fixes): after initialisation, feeding GNSS fixes and IMU
//! samples to the online estimators performs no heap allocation.
//!
//! This file is its own test binary without the libtest harness
//! (`harness = false`): the counting allocator is global, and the harness's
//! own threads would otherwise allocate while the region is open.

use stats_alloc::{Region, StatsAlloc, INSTRUMENTED_SYSTEM};
use std::alloc::System;
use vdbench_estimator::cascade::CascadeParams;
use vdbench_estimator::es_ins::EsInsParams;
use vdbench_estimator::gate::GateParams;
use vdbench_estimator::ins_ekf::{BiasStates, InsEkfParams};
use vdbench_estimator::naive_ca::NaiveCaParams;
use vdbench_estimator::{Estimator, EstimatorConfig, SensorNoise};
use vdbench_sim::{presets, simulate};

#[global_allocator]
static GLOBAL: &StatsAlloc<System> = &INSTRUMENTED_SYSTEM;

/// Feeds the streams in time order (the driver's rule, written out here so
/// that nothing but the estimator runs inside the counted region).
fn feed(
    est: &mut dyn Estimator,
    gnss: &[vdbench_estimator::GnssFix],
    imu: &[vdbench_estimator::ImuSample],
) -> usize {
    let mut g = 0;
    let mut emitted = 0;
    for s in imu {
        while g < gnss.len() && gnss[g].t_s <= s.t_s {
            est.on_gnss(&gnss[g]);
            g += 1;
        }
        if est.on_imu(s).is_some() {
            emitted += 1;
        }
    }
    emitted
}

fn main() {
    // The counter itself works: a boxed value inside a region is seen.
    let probe = Region::new(GLOBAL);
    let boxed = std::hint::black_box(Box::new([0u8; 64]));
    assert!(
        probe.change().allocations >= 1,
        "the counting allocator is not installed"
    );
    drop(boxed);

    let out = simulate(&presets::circle(), 3).expect("valid preset");
    // Warm up on the first 10 s (initialisation may allocate once, e.g. a
    // boxed filter), then count allocations over the remaining 50 s.
    let split_imu = out.imu.partition_point(|s| s.t_s < 10.0);
    let split_gnss = out.gnss.partition_point(|f| f.t_s < 10.0);
    let noise = SensorNoise::default();
    let configs = [
        EstimatorConfig::Cascade(CascadeParams::default()),
        EstimatorConfig::Cascade(CascadeParams::improved()),
        EstimatorConfig::NaiveCa(NaiveCaParams::default()),
        EstimatorConfig::InsEkf(InsEkfParams::default()),
        EstimatorConfig::InsEkf(InsEkfParams {
            bias_states: BiasStates::AccelAndGyro,
            ..InsEkfParams::default()
        }),
        // The χ² gate and the outage-honest presets (issue 11).
        EstimatorConfig::Cascade(CascadeParams {
            gate: Some(GateParams::default()),
            ..CascadeParams::outage_honest()
        }),
        EstimatorConfig::NaiveCa(NaiveCaParams {
            gate: Some(GateParams::default()),
            ..NaiveCaParams::outage_honest()
        }),
        EstimatorConfig::InsEkf(InsEkfParams {
            gate: Some(GateParams::default()),
            ..InsEkfParams::default()
        }),
        EstimatorConfig::EsIns(EsInsParams::default()),
        EstimatorConfig::EsIns(EsInsParams::default().wheeled()),
    ];
    // es-ins also on a 3D stream (f = (a_x, a_y, g), ω = (0, 0, r)): its 3D
    // mechanisation, NHC and stillness detector.
    let mut out3 = out.clone();
    for s in &mut out3.imu {
        s.imu3d = Some(vdbench_types::Imu3d {
            f_mps2: [s.ax_mps2, s.ay_mps2, 9.806_65],
            w_radps: [0.0, 0.0, s.r_radps],
        });
    }
    let es = configs.len() - 2;
    let runs: Vec<(&vdbench_sim::SimOutput, &EstimatorConfig)> = configs
        .iter()
        .map(|c| (&out, c))
        .chain(configs[es..].iter().map(|c| (&out3, c)))
        .collect();
    for &(out, cfg) in &runs {
        let mut est = cfg.try_build(&noise).expect("valid parameters");
        let warm = feed(est.as_mut(), &out.gnss[..split_gnss], &out.imu[..split_imu]);
        assert!(
            warm > 0,
            "{} produced no estimate in the warm-up",
            cfg.name()
        );
        let region = Region::new(GLOBAL);
        let n = feed(est.as_mut(), &out.gnss[split_gnss..], &out.imu[split_imu..]);
        let stats = region.change();
        assert_eq!(
            n,
            out.imu.len() - split_imu,
            "{}: one estimate per sample",
            cfg.name()
        );
        assert_eq!(
            (stats.allocations, stats.reallocations),
            (0, 0),
            "{}: {} iterations allocated",
            cfg.name(),
            n
        );
    }
    println!(
        "no_alloc: {} online estimator runs, 0 allocations over {} iterations each",
        runs.len(),
        out.imu.len() - split_imu
    );
}
