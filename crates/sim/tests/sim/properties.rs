//! Property tests: no panic on any input; output invariants on valid ones.

use proptest::prelude::*;
use vdbench_sim::{simulate, ForcingSegment, SimScenario};

fn any_f64() -> impl Strategy<Value = f64> {
    prop_oneof![
        Just(f64::NAN),
        Just(f64::INFINITY),
        Just(f64::NEG_INFINITY),
        Just(0.0),
        Just(-0.0),
        any::<f64>(),
        -100.0..100.0f64,
    ]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, rng_seed: proptest::test_runner::RngSeed::Fixed(18), ..ProptestConfig::default() })]

    /// validate() never panics, whatever the numbers.
    #[test]
    fn validate_never_panics(vals in proptest::collection::vec(any_f64(), 12)) {
        let mut sc = SimScenario::default();
        sc.vehicle.mass_kg = vals[0];
        sc.vehicle.damping_sway_nspm = vals[1];
        sc.forcing.push(ForcingSegment { t_start_s: vals[2], t_end_s: vals[3], fx_n: vals[4], ..Default::default() });
        sc.initial.psi_rad = vals[5];
        sc.gnss.rate_hz = vals[6];
        sc.gnss.sigma_m = vals[7];
        sc.imu.rate_hz = vals[8];
        sc.imu.accel_sigma_mps2 = vals[9];
        sc.sim.dt_s = vals[10];
        sc.sim.duration_s = vals[11];
        let _ = sc.validate();
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, rng_seed: proptest::test_runner::RngSeed::Fixed(39), ..ProptestConfig::default() })]

    /// On valid scenarios: counts are ⌊duration·rate⌋ + 1, times are k / rate,
    /// truth is sorted, unique, starts at 0 and covers every sample time.
    #[test]
    fn outputs_cover_every_sample_time(
        rate_g in 0.3..12.0f64,
        rate_i in 5.0..60.0f64,
        dt_frac in 0.05..1.0f64,
        duration in 4.0..15.0f64,
        t0 in 0.0..10.0f64,
        len in 0.001..10.0f64,
        fx in -30.0..30.0f64,
        mz in -2.0..2.0f64,
        seed in any::<u64>(),
    ) {
        let mut sc = SimScenario::default();
        sc.gnss.rate_hz = rate_g;
        sc.imu.rate_hz = rate_i;
        sc.sim.dt_s = dt_frac * (1.0 / rate_i).min(1.0 / rate_g).min(0.01);
        sc.sim.duration_s = duration;
        sc.forcing = vec![ForcingSegment { t_start_s: t0, t_end_s: t0 + len, fx_n: fx, fy_n: 0.0, mz_nm: mz }];
        let out = simulate(&sc, seed).unwrap();
        let n_g = (duration * rate_g).floor() as usize + 1;
        let n_i = (duration * rate_i).floor() as usize + 1;
        // ⌊·⌋ may sit one off where duration·rate is an integer up to rounding.
        prop_assert!(out.gnss.len().abs_diff(n_g) <= 1);
        prop_assert!(out.imu.len().abs_diff(n_i) <= 1);
        for (k, f) in out.gnss.iter().enumerate() {
            prop_assert_eq!(f.t_s, k as f64 / rate_g);
            prop_assert!(f.t_s <= duration);
            prop_assert!(out.truth_at(f.t_s).is_some());
            prop_assert!(f.x_m.is_finite() && f.y_m.is_finite());
        }
        for (k, s) in out.imu.iter().enumerate() {
            prop_assert_eq!(s.t_s, k as f64 / rate_i);
            prop_assert!(out.truth_at(s.t_s).is_some());
            prop_assert!(s.psi_rad.is_finite() && s.ax_mps2.is_finite());
        }
        prop_assert!((out.gnss.len() as f64 / rate_g) > duration);
        prop_assert_eq!(out.truth[0].t_s, 0.0);
        prop_assert!(out.truth.windows(2).all(|w| w[0].t_s < w[1].t_s));
        prop_assert!(out.truth.len() <= out.gnss.len() + out.imu.len());
    }
}
