use super::*;
use approx::assert_relative_eq;
use nalgebra::{Matrix1, Vector1};
use std::f64::consts::{FRAC_1_SQRT_2, FRAC_PI_2, PI};

fn unit_noise() -> NoiseVars {
    NoiseVars {
        accel_var: 1.0,
        gyro_var: 1.0,
        gnss_var: 4.0,
        heading_var: 0.01,
        accel_bias_rw_var_per_s: 0.0,
        gyro_bias_rw_var_per_s: 0.0,
    }
}

#[test]
fn one_predict_by_hand() {
    // x = [0, 0, 1, 0, 0], P = I, f = (1, 0), ω = 0, dt = 0.1, σ_a = σ_r = 1.
    // ψ_m = 0 → a_map = (1, 0), ∂(R a)/∂ψ = (0, 1).
    let x = SVector::<f64, 5>::new(0.0, 0.0, 1.0, 0.0, 0.0);
    let u = Control {
        f_mps2: [1.0, 0.0],
        omega_radps: 0.0,
    };
    let (xp, f, q) = propagate(&x, &u, 0.1, &unit_noise());
    // p_x = 1·0.1 + ½·1·0.01, v_x = 1 + 0.1.
    assert_relative_eq!(
        xp,
        SVector::<f64, 5>::new(0.105, 0.0, 1.1, 0.0, 0.0),
        epsilon = 1e-15
    );
    assert_relative_eq!(f[(X, VX)], 0.1);
    assert_relative_eq!(f[(Y, PSI)], 0.005); // ½dt²·1
    assert_relative_eq!(f[(VY, PSI)], 0.1); // dt·1
    let p = f * SMatrix::<f64, 5, 5>::identity() * f.transpose() + q;
    // F Fᵀ + Q, Q from G = [½dt² R, dt R, 0 | ω column (0, 2.5e-4, 0, 5e-3, 0.1)].
    assert_relative_eq!(p[(X, X)], 1.01 + 2.5e-5, epsilon = 1e-15);
    assert_relative_eq!(p[(X, VX)], 0.1 + 5e-4, epsilon = 1e-15);
    assert_relative_eq!(p[(VX, VX)], 1.01, epsilon = 1e-15);
    assert_relative_eq!(p[(Y, Y)], 1.010025 + 2.5e-5 + 6.25e-8, epsilon = 1e-15);
    assert_relative_eq!(p[(Y, VY)], 0.1005 + 5e-4 + 1.25e-6, epsilon = 1e-15);
    assert_relative_eq!(p[(Y, PSI)], 0.005 + 2.5e-5, epsilon = 1e-15);
    assert_relative_eq!(p[(VY, VY)], 1.01 + 0.01 + 2.5e-5, epsilon = 1e-15);
    assert_relative_eq!(p[(VY, PSI)], 0.1 + 5e-4, epsilon = 1e-15);
    assert_relative_eq!(p[(PSI, PSI)], 1.01, epsilon = 1e-15);
    for (i, j) in [(X, Y), (X, VY), (X, PSI), (Y, VX), (VX, VY), (VX, PSI)] {
        assert_eq!(p[(i, j)], 0.0, "({i}, {j})");
    }
}

#[test]
fn rotation_uses_the_mid_interval_heading() {
    // ψ = 0, ω = π/2, dt = 1: ψ_m = π/4, so a body-forward 1 m/s² becomes
    // (√½, √½) in the map; ψ ends at π/2.
    let x = SVector::<f64, 5>::zeros();
    let u = Control {
        f_mps2: [1.0, 0.0],
        omega_radps: FRAC_PI_2,
    };
    let (xp, _, _) = propagate(&x, &u, 1.0, &unit_noise());
    assert_relative_eq!(xp[VX], FRAC_1_SQRT_2, epsilon = 1e-15);
    assert_relative_eq!(xp[VY], FRAC_1_SQRT_2, epsilon = 1e-15);
    assert_relative_eq!(xp[X], 0.5 * FRAC_1_SQRT_2, epsilon = 1e-15);
    assert_relative_eq!(xp[PSI], FRAC_PI_2, epsilon = 1e-15);
}

#[test]
fn bias_states_subtract_and_jacobian_matches_finite_differences() {
    // Biases: a = f − b_a = 1 − 0.5, so v_x gains 0.05 over 0.1 s.
    let mut x = SVector::<f64, 8>::zeros();
    x[BAX] = 0.5;
    let u = Control {
        f_mps2: [1.0, 0.0],
        omega_radps: 0.0,
    };
    let (xp, f, _) = propagate(&x, &u, 0.1, &unit_noise());
    assert_relative_eq!(xp[VX], 0.05, epsilon = 1e-15);
    assert_relative_eq!(f[(VX, BAX)], -0.1);
    assert_relative_eq!(f[(X, BAX)], -0.005);
    assert_relative_eq!(f[(PSI, BG)], -0.1);

    // Central differences at a generic state.
    let x0 = SVector::<f64, 8>::from_column_slice(&[1.0, -2.0, 0.7, -0.3, 0.9, 0.1, -0.2, 0.05]);
    let u = Control {
        f_mps2: [0.8, -0.4],
        omega_radps: 0.3,
    };
    let (_, f, _) = propagate(&x0, &u, 0.05, &unit_noise());
    let h = 1e-6;
    for j in 0..8 {
        let mut a = x0;
        let mut b = x0;
        a[j] += h;
        b[j] -= h;
        let d = (propagate(&a, &u, 0.05, &unit_noise()).0
            - propagate(&b, &u, 0.05, &unit_noise()).0)
            / (2.0 * h);
        for i in 0..8 {
            assert!(
                (d[i] - f[(i, j)]).abs() < 1e-8,
                "F[{i},{j}] = {} vs {}",
                f[(i, j)],
                d[i]
            );
        }
    }
}

#[test]
fn one_gnss_update_by_hand() {
    // P_xx = 4, P_x,vx = 1, P_vx = 1, σ_g² = 4, fix (2, 0):
    // S = 8, K = (0.5, 0.125) → x = 1, v_x = 0.25, P_xx = 2, P_xv = 0.5, P_vv = 0.875.
    // y: P_yy = 1, K = 0.2, z = 0 → y stays 0, P_yy = 0.8.
    let mut x = SVector::<f64, 5>::zeros();
    let mut p = SMatrix::<f64, 5, 5>::identity();
    p[(X, X)] = 4.0;
    p[(X, VX)] = 1.0;
    p[(VX, X)] = 1.0;
    let fix = GnssFix {
        t_s: 0.0,
        x_m: 2.0,
        y_m: 0.0,
        vel_enu_mps: None,
        sigma_m: None,
    };
    assert_eq!(update_gnss(&mut x, &mut p, &fix, 4.0), 2);
    assert_relative_eq!(x[X], 1.0, epsilon = 1e-15);
    assert_relative_eq!(x[VX], 0.25, epsilon = 1e-15);
    assert_relative_eq!(p[(X, X)], 2.0, epsilon = 1e-15);
    assert_relative_eq!(p[(X, VX)], 0.5, epsilon = 1e-15);
    assert_relative_eq!(p[(VX, VX)], 0.875, epsilon = 1e-15);
    assert_relative_eq!(p[(Y, Y)], 0.8, epsilon = 1e-15);
    assert_eq!(x[Y], 0.0);
}

#[test]
fn heading_update_wraps_and_nan_is_skipped() {
    // ψ̂ = 170°, z = −170°: innovation +20°; P_ψ = 3σ² → K = 0.75 → 185° = −175°.
    let deg = PI / 180.0;
    let mut x = SVector::<f64, 5>::zeros();
    x[PSI] = 170.0 * deg;
    let mut p = SMatrix::<f64, 5, 5>::identity();
    p[(PSI, PSI)] = 0.03;
    assert_eq!(update_heading(&mut x, &mut p, -170.0 * deg, 0.01), 1);
    assert_relative_eq!(x[PSI], -175.0 * deg, epsilon = 1e-12);
    assert_relative_eq!(p[(PSI, PSI)], 0.0075, epsilon = 1e-15);
    let (x0, p0) = (x, p);
    assert_eq!(update_heading(&mut x, &mut p, f64::NAN, 0.01), 0);
    assert_eq!((x, p), (x0, p0));
}

fn imu(t_s: f64, psi_rad: f64, ax: f64) -> ImuSample {
    ImuSample {
        t_s,
        psi_rad,
        r_radps: 0.0,
        ax_mps2: ax,
        ay_mps2: 0.0,
        imu3d: None,
    }
}

#[test]
fn two_iterations_through_the_trait_by_hand() {
    // SPEC defaults: σ_g = 2.5 m, σ_a = 0.6 m/s², dt = 0.05 s.
    let mut ekf =
        InsEkf::new(InsEkfParams::default(), SensorNoise::default()).expect("valid parameters");
    assert!(ekf.on_imu(&imu(-0.05, 0.0, 1.0)).is_none(), "no fix yet");
    ekf.on_gnss(&GnssFix {
        t_s: 0.0,
        x_m: 1.0,
        y_m: 2.0,
        vel_enu_mps: None,
        sigma_m: None,
    });
    let e0 = ekf.on_imu(&imu(0.0, 0.0, 1.0)).expect("initialised");
    assert_eq!((e0.x_m, e0.y_m, e0.u_mps, e0.psi_rad), (1.0, 2.0, 0.0, 0.0));
    assert!(e0.fresh_gnss);
    assert_relative_eq!(e0.pos_cov[0][0], 6.25);
    assert_relative_eq!(e0.vel_cov[0][0], 1.0);
    let e1 = ekf.on_imu(&imu(0.05, 0.0, 1.0)).expect("running");
    // x = 1 + ½·1·0.05², u = 0.05; the zero heading innovation moves nothing.
    assert_relative_eq!(e1.x_m, 1.00125, epsilon = 1e-15);
    assert_relative_eq!(e1.u_mps, 0.05, epsilon = 1e-15);
    // P_xx = 6.25 + dt²·1 + ¼dt⁴σ_a²; P_uu = 1 + dt²σ_a².
    assert_relative_eq!(
        e1.pos_cov[0][0],
        6.25 + 0.0025 + 0.25 * portable::powi(0.05f64, 4) * 0.36,
        epsilon = 1e-12
    );
    assert_relative_eq!(e1.vel_cov[0][0], 1.0 + 0.0025 * 0.36, epsilon = 1e-12);
    assert!(!e1.fresh_gnss);
    assert_eq!(
        e1.r_var,
        portable::sq(SensorNoise::default().gyro_sigma_radps)
    );
}

#[test]
fn nan_heading_initialises_with_large_variance_and_stays_finite() {
    let noise = SensorNoise::default();
    let mut ekf = InsEkf::new(InsEkfParams::default(), noise).expect("valid parameters");
    let mut t = 0.0;
    let mut last = None;
    for k in 0..200 {
        if k % 20 == 0 {
            ekf.on_gnss(&GnssFix {
                t_s: t,
                x_m: 0.1 * t,
                y_m: 0.0,
                vel_enu_mps: None,
                sigma_m: None,
            });
        }
        last = ekf.on_imu(&imu(t, f64::NAN, 0.1));
        let e = last.expect("initialised at the first sample");
        crate::driver::assert_nan_heading_estimate(k, &e);
        t += 0.05;
    }
    // Without an AHRS the heading is only weakly observable: its variance
    // stays far above the AHRS's σ_ψ².
    assert!(last.unwrap().psi_var > portable::sq(noise.heading_sigma_rad));
}

#[test]
fn fix_between_imu_samples_is_applied_at_its_own_time() {
    // A fix at t = 0.075 between IMU samples 0.05 and 0.1 gives a sub-step node.
    let mut rts =
        InsRts::new(InsEkfParams::default(), SensorNoise::default()).expect("valid parameters");
    rts.on_gnss(&GnssFix {
        t_s: 0.0,
        x_m: 0.0,
        y_m: 0.0,
        vel_enu_mps: None,
        sigma_m: None,
    });
    for k in 0..3 {
        let t = 0.05 * k as f64;
        if k == 2 {
            rts.on_gnss(&GnssFix {
                t_s: 0.075,
                x_m: 1.0,
                y_m: 0.0,
                vel_enu_mps: None,
                sigma_m: None,
            });
        }
        assert!(rts.on_imu(&imu(t, 0.0, 0.0)).is_none(), "offline");
    }
    let Core::Plain(f) = &rts.core else {
        unreachable!()
    };
    let h = f.history.as_ref().unwrap();
    let times: Vec<f64> = h.iter().map(|n| n.t_s).collect();
    assert_eq!(times, vec![0.0, 0.05, 0.075, 0.1]);
    assert!(h[2].output.is_none() && h[3].output.unwrap().fresh_gnss);
    let est = rts.finish();
    assert_eq!(est.len(), 3, "one estimate per IMU sample");
}

#[test]
fn rts_on_a_scalar_random_walk_by_hand() {
    // x0 ~ N(0, 1), z0 = 1 (R = 1) → x0⁺ = 0.5, P0⁺ = 0.5.
    // F = 1, Q = 1 → x1⁻ = 0.5, P1⁻ = 1.5; z1 = 2 → K = 0.6, x1⁺ = 1.4, P1⁺ = 0.6.
    // C0 = 0.5/1.5 = ⅓ → x0ˢ = 0.5 + ⅓·0.9 = 0.8, P0ˢ = 0.5 + ⅑(0.6 − 1.5) = 0.4.
    // (Batch check: information [[3, −1], [−1, 2]] → P00 = 2/5, x = (0.8, 1.4).)
    let node = |x_prior: f64, p_prior: f64, x_post: f64, p_post: f64| Node::<1> {
        t_s: 0.0,
        f: Matrix1::new(1.0),
        x_prior: Vector1::new(x_prior),
        p_prior: Matrix1::new(p_prior),
        x_post: Vector1::new(x_post),
        p_post: Matrix1::new(p_post),
        output: None,
    };
    let mut nodes = vec![node(0.0, 1.0, 0.5, 0.5), node(0.5, 1.5, 1.4, 0.6)];
    rts_smooth(&mut nodes, None);
    assert_relative_eq!(nodes[0].x_post[0], 0.8, epsilon = 1e-15);
    assert_relative_eq!(nodes[0].p_post[(0, 0)], 0.4, epsilon = 1e-15);
    assert_relative_eq!(nodes[1].x_post[0], 1.4, epsilon = 1e-15);
    assert_relative_eq!(nodes[1].p_post[(0, 0)], 0.6, epsilon = 1e-15);
}

#[test]
fn body_velocity_covariance_includes_the_heading_term() {
    // ψ = 0, v = (2, 0): ν = (2, 0), ∂ν/∂ψ = (0, −2).
    // Σ = diag(0.1, 0.2, 0.01) → Σ_uu = 0.1, Σ_vv = 0.2 + 4·0.01 = 0.24.
    let cov = Matrix3::from_diagonal(&nalgebra::Vector3::new(0.1, 0.2, 0.01));
    let (nu, c) = body_velocity_and_cov([2.0, 0.0], 0.0, &cov);
    assert_eq!(nu, [2.0, 0.0]);
    assert_relative_eq!(c[0][0], 0.1, epsilon = 1e-15);
    assert_relative_eq!(c[1][1], 0.24, epsilon = 1e-15);
    assert_relative_eq!(c[0][1], 0.0, epsilon = 1e-15);
}

#[test]
fn params_validate_names_the_field() {
    let p = InsEkfParams {
        init_vel_sigma_mps: -1.0,
        ..Default::default()
    };
    assert_eq!(
        p.validate(),
        Err(ParamError::OutOfRange {
            field: "init_vel_sigma_mps".into(),
            value: -1.0,
            allowed: "finite and > 0"
        })
    );
    assert_eq!(InsEkfParams::default().validate(), Ok(()));
}

proptest::proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig {
        cases: 32,
        rng_seed: proptest::test_runner::RngSeed::Fixed(328),
        ..proptest::prelude::ProptestConfig::default()
    })]
    /// Smoothing never increases the variance, and the last smoothed
    /// estimate is the last filtered one (nothing comes after it).
    #[test]
    fn smoothing_never_increases_variance(
        inputs in proptest::collection::vec((-2.0f64..2.0, -2.0f64..2.0, -1.0f64..1.0, -3.0f64..3.0), 5..60),
        biased in proptest::bool::ANY,
    ) {
        let params = InsEkfParams {
            bias_states: if biased { BiasStates::AccelAndGyro } else { BiasStates::None },
            ..Default::default()
        };
        let noise = SensorNoise::default();
        let mut ekf = InsEkf::new(params.clone(), noise).expect("valid parameters");
        let mut rts = InsRts::new(params, noise).expect("valid parameters");
        let mut filtered = Vec::new();
        for (k, (ax, ay, r, psi)) in inputs.iter().enumerate() {
            let t = 0.05 * k as f64;
            if k % 20 == 0 {
                let fix = GnssFix { t_s: t, x_m: ax * t, y_m: ay * t, vel_enu_mps: None, sigma_m: None };
                ekf.on_gnss(&fix);
                rts.on_gnss(&fix);
            }
            let s = ImuSample { t_s: t, psi_rad: *psi, r_radps: *r, ax_mps2: *ax, ay_mps2: *ay, imu3d: None };
            filtered.push(ekf.on_imu(&s).unwrap());
            proptest::prop_assert!(rts.on_imu(&s).is_none());
        }
        let smoothed = rts.finish();
        proptest::prop_assert_eq!(smoothed.len(), filtered.len());
        for (f, s) in filtered.iter().zip(&smoothed) {
            for (a, b) in [
                (s.pos_cov[0][0], f.pos_cov[0][0]),
                (s.pos_cov[1][1], f.pos_cov[1][1]),
                (s.psi_var, f.psi_var),
            ] {
                proptest::prop_assert!(a <= b * (1.0 + 1e-9) + 1e-12, "{} > {}", a, b);
            }
        }
        let (f, s) = (filtered.last().unwrap(), smoothed.last().unwrap());
        proptest::prop_assert_eq!((f.x_m, f.y_m, f.u_mps), (s.x_m, s.y_m, s.u_mps));
    }
}
