//! Every metric of SPEC §5 on a three-iteration synthetic run, by hand.

use approx::assert_relative_eq;
use vdbench_sweep::{MetricsAccumulator, MetricsConfig};
use vdbench_types::{CascadeDiagnostics, Estimate, GnssFix, TruthSample};

/// Diagnostics with z_v = `z` (the only one a metric reads; the others NaN).
fn diag(z: [f64; 2]) -> CascadeDiagnostics {
    CascadeDiagnostics {
        z_v_mps: z,
        ..CascadeDiagnostics::nan()
    }
}

#[allow(clippy::too_many_arguments)]
fn est(t_s: f64, p: [f64; 2], uv: [f64; 2], psi: f64, r: f64, fresh: bool) -> Estimate {
    let mut e = Estimate::nan(t_s);
    (e.x_m, e.y_m, e.u_mps, e.v_mps, e.psi_rad, e.r_radps) = (p[0], p[1], uv[0], uv[1], psi, r);
    e.fresh_gnss = fresh;
    e
}

fn truth(t_s: f64, u: f64, psi: f64, r: f64) -> TruthSample {
    TruthSample {
        t_s,
        u_mps: u,
        psi_rad: psi,
        r_radps: r,
        ..TruthSample::default()
    }
}

#[test]
fn all_metrics_on_three_iterations() {
    let mut acc = MetricsAccumulator::new(MetricsConfig::new(0.0, Some((0.05, 0.1))), 0.0);
    let deg = f64::to_radians;

    // A (fresh fix): e_p = (1, 2) → 5; e_ν = (0.5, 0.1); e_ψ = −2°; e_r = +1 °/s;
    // P_pos = diag(1, 4) → NEES 1 + 1 = 2; P_vel = diag(0.25, 0.01) → 1 + 1 = 2;
    // z_v = (2.2, 0) vs (2, 0) → 0.04.
    let mut a = est(0.0, [1.0, 2.0], [2.5, 0.1], 0.1, 0.2, true);
    a.pos_cov = [[1.0, 0.0], [0.0, 4.0]];
    a.vel_cov = [[0.25, 0.0], [0.0, 0.01]];
    let truth_a = truth(0.0, 2.0, 0.1 + deg(2.0), 0.2 - deg(1.0));
    acc.push_diagnosed(&a, Some(&diag([2.2, 0.0])), &truth_a);

    // B (dead reckoning): e_p = (3, 0) → 9; e_ν = 0; e_ψ = +4° across ±180°;
    // e_r = −3 °/s; P_pos = [[2, 1], [1, 2]] → 2·9/3 = 6; P_vel = I → 0; no diagnostics.
    let mut b = est(0.05, [3.0, 0.0], [2.0, 0.0], deg(178.0), 0.0, false);
    b.pos_cov = [[2.0, 1.0], [1.0, 2.0]];
    b.vel_cov = [[1.0, 0.0], [0.0, 1.0]];
    acc.push(
        &b,
        &truth(0.05, 2.0, deg(174.0) - 2.0 * std::f64::consts::PI, deg(3.0)),
    );

    // C (dead reckoning): e_p = (0, 1) → 1; e_ν = (−0.5, 0.3); e_ψ = e_r = 0;
    // P_pos NaN → no NEES; P_vel = diag(0.5, 0.09) → 0.5 + 1 = 1.5; z_v NaN → skipped.
    let mut c = est(0.1, [0.0, 1.0], [1.5, 0.3], 0.3, 0.1, false);
    c.vel_cov = [[0.5, 0.0], [0.0, 0.09]];
    let nan = diag([f64::NAN, f64::NAN]);
    acc.push_diagnosed(&c, Some(&nan), &truth(0.1, 2.0, 0.3, 0.1));

    // GNSS: errors (3, 4) → 25 and (1, 1) → 2.
    acc.push_gnss(
        &GnssFix {
            t_s: 0.0,
            x_m: 3.0,
            y_m: 4.0,
            vel_enu_mps: None,
            sigma_m: None,
        },
        &truth(0.0, 2.0, 0.0, 0.0),
    );
    acc.push_gnss(
        &GnssFix {
            t_s: 1.0,
            x_m: 1.0,
            y_m: 1.0,
            vel_enu_mps: None,
            sigma_m: None,
        },
        &truth(1.0, 2.0, 0.0, 0.0),
    );

    let m = acc.finish();
    let eps = 1e-12;
    assert_relative_eq!(m.pos_rmse_m, (15.0f64 / 3.0).sqrt(), epsilon = eps);
    assert_relative_eq!(m.dr_rmse_m, (10.0f64 / 2.0).sqrt(), epsilon = eps);
    assert_relative_eq!(m.vel_u_rmse_mps, (0.5f64 / 3.0).sqrt(), epsilon = eps);
    assert_relative_eq!(m.vel_v_rmse_mps, (0.1f64 / 3.0).sqrt(), epsilon = eps);
    assert_relative_eq!(m.vel_rmse_mps, (0.6f64 / 3.0).sqrt(), epsilon = eps);
    assert_relative_eq!(m.heading_rmse_deg, (20.0f64 / 3.0).sqrt(), epsilon = 1e-9);
    assert_relative_eq!(m.yaw_rate_rmse_dps, (10.0f64 / 3.0).sqrt(), epsilon = 1e-9);
    // Window [0.05, 0.1]: mean û = (2 + 1.5)/2, mean u = 2.
    assert_relative_eq!(m.vel_ss_ratio, 0.875, epsilon = eps);
    assert_relative_eq!(m.pseudo_vel_rmse_mps, 0.2, epsilon = eps);
    assert_relative_eq!(m.nees_pos, 4.0, epsilon = eps);
    assert_relative_eq!(m.nees_vel, 3.5 / 3.0, epsilon = eps);
    assert_relative_eq!(m.gnss_rmse_m, 13.5f64.sqrt(), epsilon = eps);
    // Lookup by name agrees with the fields.
    assert_eq!(m.get("nees_vel"), Some(m.nees_vel));
}
