//! Tests of the replay experiment's pieces on hand-made streams and numbers.

use super::noise::*;
use super::*;
use approx::assert_relative_eq;
use vdbench_sweep::metrics::{Metrics, RunResult};
use vdbench_types::ImuSample;

fn imu(t_s: f64, ax: f64, ay: f64, r: f64, psi: f64) -> ImuSample {
    ImuSample {
        t_s,
        psi_rad: psi,
        r_radps: r,
        ax_mps2: ax,
        ay_mps2: ay,
        imu3d: None,
    }
}

#[test]
fn static_noise_pools_the_two_accelerometer_axes() {
    // Inside [0, 0.15]: ax = 1, −1, 1, −1 → s² = 4/3; ay = 0, 0, 2, 2 →
    // s² = 4/3; pooled σ = √(4/3). r = 0, 0.1, 0, 0.1 → s² = 0.01/3.
    // The sample at 0.2 s (outside) would change everything.
    let s = [
        imu(0.0, 1.0, 0.0, 0.0, 0.0),
        imu(0.05, -1.0, 0.0, 0.1, 0.0),
        imu(0.10, 1.0, 2.0, 0.0, 0.0),
        imu(0.15, -1.0, 2.0, 0.1, 0.0),
        imu(0.20, 50.0, 50.0, 5.0, 0.0),
    ];
    let e = static_imu_noise(&s, [0.0, 0.15]);
    assert_eq!(e.samples, 4);
    assert_relative_eq!(e.accel_sigma_mps2, (4.0f64 / 3.0).sqrt(), epsilon = 1e-12);
    assert_relative_eq!(e.gyro_sigma_radps, (0.01f64 / 3.0).sqrt(), epsilon = 1e-12);
}

fn truth(t_s: f64, u: f64, ax: f64, r: f64, psi: f64) -> TruthSample {
    TruthSample {
        t_s,
        u_mps: u,
        ax_mps2: ax,
        r_radps: r,
        psi_rad: psi,
        ..TruthSample::default()
    }
}

#[test]
fn residuals_and_heading_error_only_while_moving() {
    let s = [
        imu(0.0, 9.0, 9.0, 9.0, 3.0),   // reference at rest: skipped
        imu(0.05, 0.5, 0.0, 0.2, 0.1),  // moving
        imu(0.10, -0.5, 0.0, 0.0, 0.0), // moving
        imu(0.15, 0.0, 0.0, 0.0, 0.0),  // no reference sample: skipped
    ];
    let r = [
        truth(0.0, 0.0, 0.0, 0.0, 0.0),
        truth(0.05, 5.0, 0.0, 0.0, -0.1),
        truth(0.10, 5.0, 0.0, 0.1, 0.0),
    ];
    let e = residual_imu_noise(&s, &r, 2.0);
    assert_eq!(e.samples, 2);
    // ax residuals ±0.5 → RMS 0.5; ay 0 → pooled √(½·0.25).
    assert_relative_eq!(e.accel_sigma_mps2, 0.125f64.sqrt(), epsilon = 1e-12);
    // r residuals 0.2, −0.1 → √(0.05/2).
    assert_relative_eq!(e.gyro_sigma_radps, 0.025f64.sqrt(), epsilon = 1e-12);
    // ψ errors 0.2, 0 → √(0.02).
    assert_relative_eq!(
        heading_error_rms_rad(&s, &r, 3.0),
        0.02f64.sqrt(),
        epsilon = 1e-12
    );
    // Wrapped: 3.1 vs −3.1 is 0.0832 rad apart, not 6.2.
    let w = heading_error_rms_rad(
        &[imu(0.0, 0.0, 0.0, 0.0, 3.1)],
        &[truth(0.0, 5.0, 0.0, 0.0, -3.1)],
        3.0,
    );
    assert_relative_eq!(w, 2.0 * std::f64::consts::PI - 6.2, epsilon = 1e-12);
}

#[test]
fn straight_bias_uses_fast_straight_samples_only() {
    let s = [
        imu(0.0, 0.3, 0.5, 0.0, 0.0),  // fast, straight
        imu(0.05, 0.1, 0.1, 0.0, 0.0), // fast, straight
        imu(0.10, 9.0, 9.0, 0.1, 0.0), // turning at 5.7 °/s: skipped
        imu(0.15, 9.0, 9.0, 0.0, 0.0), // slow: skipped
    ];
    let r = [
        truth(0.0, 6.0, 0.1, 0.0, 0.0),
        truth(0.05, 6.0, 0.0, 0.0, 0.0),
        truth(0.10, 6.0, 0.0, 0.0, 0.0),
        truth(0.15, 1.0, 0.0, 0.0, 0.0),
    ];
    // a_x: (0.3 − 0.1 + 0.1 − 0)/2 = 0.15; a_y: (0.5 + 0.1)/2 = 0.3.
    let (b, n) = straight_bias(&s, &r, 5.0, STRAIGHT_MAX_YAW_RATE_RADPS);
    assert_eq!(n, 2);
    assert_relative_eq!(b[0], 0.15, epsilon = 1e-12);
    assert_relative_eq!(b[1], 0.3, epsilon = 1e-12);
    assert_relative_eq!(
        STRAIGHT_MAX_YAW_RATE_RADPS,
        2f64.to_radians(),
        epsilon = 1e-15
    );
    let (b, n) = straight_bias(&s, &r, 50.0, 1.0);
    assert_eq!(n, 0);
    assert!(b[0].is_nan());
}

#[test]
fn stop_mean_counts_only_stops_after_the_first_motion() {
    let s = [
        imu(0.0, 5.0, 5.0, 0.0, 0.0),   // static start: not counted
        imu(0.05, 9.0, 9.0, 0.0, 0.0),  // moving
        imu(0.10, -0.6, 0.2, 0.0, 0.0), // stopped after moving
        imu(0.15, -0.8, 0.0, 0.0, 0.0), // stopped
    ];
    let r = [
        truth(0.0, 0.0, 0.0, 0.0, 0.0),
        truth(0.05, 2.0, 0.0, 0.0, 0.0),
        truth(0.10, 0.05, 0.0, 0.0, 0.0),
        truth(0.15, 0.0, 0.0, 0.0, 0.0),
    ];
    let (m, n) = stop_mean(&s, &r, 0.1);
    assert_eq!(n, 2);
    assert_relative_eq!(m[0], -0.7, epsilon = 1e-12);
    assert_relative_eq!(m[1], 0.1, epsilon = 1e-12);
}

fn facts() -> ImuFacts {
    ImuFacts {
        static_noise: Some(ImuNoiseEstimate {
            accel_sigma_mps2: 0.02,
            gyro_sigma_radps: 0.001,
            samples: 100,
        }),
        static_window_s: Some([0.0, 5.0]),
        residual: ImuNoiseEstimate {
            accel_sigma_mps2: 0.5,
            gyro_sigma_radps: 0.04,
            samples: 1000,
        },
        heading_error_rms_rad: 0.03,
        straight_bias_mps2: [0.0, 0.2],
        straight_samples: 10,
        stop_mean_mps2: [0.1, 0.0],
        stop_duration_s: 3.0,
        max_yaw_rate_radps: 0.5,
    }
}

#[test]
fn assumed_noise_says_where_each_sigma_comes_from() {
    // Defaults: SPEC Table 3 for the IMU, the injected GNSS σ.
    let a = assumed_noise(&ReplayParams::default(), &facts(), 20.0).unwrap();
    assert_eq!(a.noise, SensorNoise::default());
    assert!(
        a.provenance[1].contains("SPEC Table 3"),
        "{:?}",
        a.provenance
    );
    // Gauss–Markov: the root sum of squares √(2.5² + 1.5²) = 2.9155 m.
    let a = assumed_noise(
        &ReplayParams {
            gauss_markov: Some((1.5, 30.0)),
            imu_noise: ImuNoiseChoice::Static,
            ..ReplayParams::default()
        },
        &facts(),
        20.0,
    )
    .unwrap();
    assert_relative_eq!(a.noise.gnss_sigma_m, 8.5f64.sqrt(), epsilon = 1e-12);
    assert_eq!(
        (a.noise.accel_sigma_mps2, a.noise.gyro_sigma_radps),
        (0.02, 0.001)
    );
    assert!(
        a.provenance[1].contains("static window 0.00–5.00 s"),
        "{:?}",
        a.provenance
    );
    let a = assumed_noise(
        &ReplayParams {
            imu_noise: ImuNoiseChoice::Residual,
            gyro_sigma_dps: Some(2.0),
            heading_sigma_deg: 3.0,
            gnss_rate_hz: 2.0,
            ..ReplayParams::default()
        },
        &facts(),
        20.0,
    )
    .unwrap();
    assert_eq!(a.noise.accel_sigma_mps2, 0.5);
    assert_relative_eq!(a.noise.gyro_sigma_radps, 2f64.to_radians(), epsilon = 1e-15);
    assert_relative_eq!(
        a.noise.heading_sigma_rad,
        3f64.to_radians(),
        epsilon = 1e-15
    );
    assert_eq!(a.noise.gnss_rate_hz, 2.0);
    // No static window: static is refused, not silently replaced.
    let mut f = facts();
    f.static_noise = None;
    let p = ReplayParams {
        imu_noise: ImuNoiseChoice::Static,
        ..ReplayParams::default()
    };
    let e = assumed_noise(&p, &f, 20.0).unwrap_err();
    assert!(e.0.contains("no usable static window"), "{}", e.0);
}

#[test]
fn ablation_flips_one_choice_each() {
    let base = ReplayParams {
        grade: GradeChoice::Reference,
        ..ReplayParams::default()
    };
    let v = ablation_variants(&base);
    let labels: Vec<&str> = v.iter().map(|(l, _)| l.as_str()).collect();
    assert_eq!(v.len(), 4, "{labels:?}");
    assert_eq!(v[0].1.grade, GradeChoice::None);
    assert_eq!(v[1].1.imu_noise, ImuNoiseChoice::Static);
    assert_eq!(v[2].1.imu_noise, ImuNoiseChoice::Residual);
    assert_eq!(v[3].1.heading, HeadingChoice::Reference);
    // Everything else is the base's.
    assert_eq!(v[1].1.grade, GradeChoice::Reference);
}

fn metrics(pos: f64, vel: f64) -> Metrics {
    let mut m = Metrics::nan();
    m.pos_rmse_m = pos;
    m.vel_rmse_mps = vel;
    m
}

#[test]
fn monte_carlo_summaries_and_paired_differences() {
    let runs: Vec<RunResult> = [(1.0, 3.0, 2.0), (2.0, 5.0, 2.5), (3.0, 7.0, 3.5)]
        .iter()
        .map(|&(a, b, g)| RunResult {
            gnss_rmse_m: g,
            per_estimator: vec![("a".into(), metrics(a, 0.1)), ("b".into(), metrics(b, 0.2))],
            failures: Vec::new(),
        })
        .collect();
    let mc = MonteCarlo::from_runs(vec![1, 2, 3], &runs);
    let a = mc.get("a", "pos_rmse_m").unwrap();
    assert_relative_eq!(a.mean, 2.0, epsilon = 1e-15);
    assert_relative_eq!(a.std, 1.0, epsilon = 1e-15);
    assert_relative_eq!(mc.gnss_rmse_m.mean, 8.0 / 3.0, epsilon = 1e-15);
    // b − a = 2, 3, 4: mean 3, sd 1.
    let d = mc.paired("b", "a", "pos_rmse_m").unwrap();
    assert_relative_eq!(d.mean, 3.0, epsilon = 1e-15);
    assert_relative_eq!(d.std, 1.0, epsilon = 1e-15);
    assert_eq!(mc.get("a", "dr_rmse_m").unwrap().n_nan, 3);
    assert!(mc.get("c", "pos_rmse_m").is_none());
    assert!(mc.get("a", "nope").is_none());
    let json: serde_json::Value = serde_json::from_str(&mc.to_json("drive")).unwrap();
    assert_eq!(json["seeds"], serde_json::json!([1, 2, 3]));
    assert_eq!(json["estimators"]["a"]["pos_rmse_m"]["mean"], 2.0);
    assert!(json["estimators"]["a"]["dr_rmse_m"]["mean"].is_null());
    // t₀.₉₇₅,₂ = 4.302653: CI 2 ± 4.302653/√3.
    assert_relative_eq!(a.ci_high - 2.0, 4.302653 / 3f64.sqrt(), epsilon = 1e-5);
    assert_eq!(
        fmt_ci(&a),
        format!("2.000 [{:.3}, {:.3}]", a.ci_low, a.ci_high)
    );
}

#[test]
fn report_is_built_from_the_numbers_and_survives_nan() {
    use vdbench_replay::FrontEndReport;
    let report = FrontEndReport {
        imu_lines_read: 10,
        imu_boundary_lines_dropped: 2,
        imu_repeats_dropped: 1,
        imu_same_time_dropped: 0,
        imu_native_rate_hz: 100.0,
        imu_mean_rate_hz: 98.0,
        imu_rate_hz: 20.0,
        static_window_s: Some([0.0, 5.0]),
        levelling: None,
        gyro_bias_radps: [0.0; 3],
        accel_scale: 1.0,
        gravity_mps2: 9.8,
        heading_used: HeadingSource::GyroSeededFromGnssCourse { min_speed_mps: 3.0 },
        heading_seed_t_s: 12.5,
        mount_yaw_rad: std::f64::consts::PI,
        alignment: None,
        gnss_fixes: 4,
        gnss_not_fixed: 0,
        span_s: 3.0,
    };
    let data = ReplayData {
        imu: vec![],
        gnss: vec![],
        imu_before_start: vec![],
        gnss_source: vdbench_replay::GnssSource::AsRecorded,
        origin: None,
        estimates_start_s: 0.0,
        notes: vec!["a front-end note".into()],
        t0_s: 0.0,
        report,
        init: Default::default(),
    };
    let runs: Vec<RunResult> = [(1.0, 0.5), (2.0, 0.7)]
        .iter()
        .map(|&(p, v)| RunResult {
            gnss_rmse_m: 3.0,
            per_estimator: vec![
                ("ins-ekf".into(), metrics(p, v)),
                ("cascade".into(), metrics(p + 3.0, v + 1.0)),
            ],
            failures: Vec::new(),
        })
        .collect();
    let mc = MonteCarlo::from_runs(vec![1, 2], &runs);
    let assumed = AssumedNoise {
        noise: SensorNoise::default(),
        provenance: vec!["GNSS σ 2.5 m: the injected white noise".into()],
    };
    let f = facts();
    let ctx = ReportContext {
        command: "vdbench replay LOG --seeds 2".into(),
        log_name: "drive",
        data: &data,
        facts: &f,
        assumed: &assumed,
        gnss_desc: "white",
        mc: &mc,
        bound: None,
        sims: &[],
        ablation: &[],
        heading: HeadingChoice::Gyro,
        grade: GradeChoice::None,
        warmup_s: 0.0,
        coverage: 0.9,
        oracle: vec![],
        with_zupt: vec![],
    };
    let md = markdown_report(&ctx);
    for needle in [
        "```\nvdbench replay LOG --seeds 2\n```",
        "gyro z integrated, seeded from the fused GNSS course at 12.50 s",
        // No alignment in the report's data and no oracle: the user's mount.
        "| axis finding | the user's stated mount (no yaw fitted) |",
        "Coverage: estimates from 0.00 s, 90.0 % of the reference span",
        "* a front-end note",
        "| ins-ekf | 1.500 [",
        // ins-ekf 1.5 m < 3 m GNSS; cascade 4.5 m is not.
        "better — ins-ekf 50 %; no better — cascade 150 %",
        "cascade +1.000 (surge",
        "19 of 20 iterations have no fresh fix",
        "| cascade | - | not computed |",
    ] {
        assert!(md.contains(needle), "report lacks `{needle}`:\n{md}");
    }
}

#[test]
fn verdicts_against_the_thesis_ranges() {
    assert_eq!(verdict(0.3, THESIS_DR_RANGE_M), "below the range (better)");
    assert_eq!(verdict(0.4, THESIS_DR_RANGE_M), "inside the range");
    assert_eq!(verdict(1.2, THESIS_DR_RANGE_M), "inside the range");
    assert_eq!(verdict(1.3, THESIS_DR_RANGE_M), "above the range (worse)");
    assert_eq!(verdict(f64::NAN, THESIS_DR_RANGE_M), "not computed");
}

#[test]
fn the_default_gnss_is_spec_table_3() {
    let spec = SensorNoise::default();
    let p = ReplayParams::default();
    assert_eq!(p.gnss_sigma_m, spec.gnss_sigma_m);
    assert_eq!(p.gnss_rate_hz, spec.gnss_rate_hz);
    assert_eq!(p.heading_sigma_deg.to_radians(), spec.heading_sigma_rad);
}
