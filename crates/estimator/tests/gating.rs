//! The χ² gate ([`vdbench_estimator::gate`]) in each online estimator, on
//! hand-made streams: a robot at rest at the origin, fixes exactly on it,
//! then one fix 50 m off. Ungated, every filter moves towards the outlier;
//! gated, none moves (the fix is rejected); a sustained offset (the robot
//! "teleported") is accepted as a reset after `reset_after_s`.
use vdbench_estimator::cascade::CascadeParams;
use vdbench_estimator::gate::GateParams;
use vdbench_estimator::ins_ekf::InsEkfParams;
use vdbench_estimator::naive_ca::NaiveCaParams;
use vdbench_estimator::{Estimate, EstimatorConfig, GnssFix, ImuSample, SensorNoise};

fn fix(t_s: f64, x_m: f64) -> GnssFix {
    GnssFix {
        t_s,
        x_m,
        y_m: 0.0,
        vel_enu_mps: None,
        sigma_m: None,
    }
}

/// 20 Hz IMU at rest for `duration_s`, 1 Hz fixes at x = `x_of(t)`; every
/// estimate, in order.
fn estimates(cfg: &EstimatorConfig, duration_s: f64, x_of: &dyn Fn(f64) -> f64) -> Vec<Estimate> {
    let mut est = cfg
        .try_build(&SensorNoise::default())
        .expect("valid parameters");
    let n = (duration_s * 20.0).round() as usize;
    let mut out = Vec::new();
    for k in 0..=n {
        let t = k as f64 / 20.0;
        if k % 20 == 0 {
            est.on_gnss(&fix(t, x_of(t)));
        }
        let imu = ImuSample {
            t_s: t,
            psi_rad: 0.0,
            r_radps: 0.0,
            ax_mps2: 0.0,
            ay_mps2: 0.0,
            imu3d: None,
        };
        out.extend(est.on_imu(&imu));
    }
    out
}

/// The last of [`estimates`].
fn run(cfg: &EstimatorConfig, duration_s: f64, x_of: &dyn Fn(f64) -> f64) -> Estimate {
    *estimates(cfg, duration_s, x_of).last().expect("estimates")
}

fn configs(gate: Option<GateParams>) -> Vec<EstimatorConfig> {
    vec![
        EstimatorConfig::Cascade(CascadeParams {
            gate,
            ..CascadeParams::default()
        }),
        EstimatorConfig::Cascade(CascadeParams {
            gate,
            ..CascadeParams::outage_honest()
        }),
        EstimatorConfig::NaiveCa(NaiveCaParams {
            gate,
            ..NaiveCaParams::default()
        }),
        EstimatorConfig::InsEkf(InsEkfParams {
            gate,
            ..InsEkfParams::default()
        }),
    ]
}

#[test]
fn a_single_50m_outlier_moves_ungated_filters_and_not_gated_ones() {
    // Fixes on the origin, except at t = 10 s (50 m east); look at t = 10.5 s.
    let x_of = |t: f64| if (t - 10.0).abs() < 1e-9 { 50.0 } else { 0.0 };
    for cfg in configs(None) {
        let e = run(&cfg, 10.5, &x_of);
        assert!(
            e.x_m > 2.0,
            "{} ungated should follow the outlier: {e:?}",
            cfg.name()
        );
    }
    for cfg in configs(Some(GateParams::default())) {
        let e = run(&cfg, 10.5, &x_of);
        assert!(e.x_m.abs() < 0.5, "{} gated moved: {e:?}", cfg.name());
    }
}

#[test]
fn a_sustained_jump_is_accepted_as_a_reset_after_the_timeout() {
    // From t = 10 s on every fix is 50 m east: rejected for 5 s, then reset.
    let x_of = |t: f64| if t >= 10.0 - 1e-9 { 50.0 } else { 0.0 };
    let gate = GateParams::default();
    for cfg in configs(Some(gate)) {
        let before = run(&cfg, 14.5, &x_of);
        assert!(
            before.x_m.abs() < 0.5,
            "{} reset too early: {before:?}",
            cfg.name()
        );
        let after = run(&cfg, 16.5, &x_of);
        assert!(
            (after.x_m - 50.0).abs() < 3.0,
            "{} did not reset: {after:?}",
            cfg.name()
        );
    }
}

#[test]
fn gated_filters_do_not_initialise_on_a_fix_that_disagrees_with_the_next() {
    // The first fix is 50 m off: gated filters start on the two agreeing
    // fixes at t = 1 and 2 s, so their first estimate is at t = 2 s near 0.
    let x_of = |t: f64| if t < 0.5 { 50.0 } else { 0.0 };
    for cfg in configs(Some(GateParams::default())) {
        let e = *estimates(&cfg, 3.0, &x_of).first().expect("initialised");
        assert_eq!(e.t_s, 2.0, "{}", cfg.name());
        assert!(e.x_m.abs() < 1e-9, "{}: {e:?}", cfg.name());
    }
}
