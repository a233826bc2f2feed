//! Dynamics against hand-derived closed forms (SPEC §2).

use nalgebra::{Matrix3, Vector3};
use vdbench_sim::{simulate, SimScenario, TruthSample};

use crate::common::{circle, seg};

const DT: f64 = 0.001;
/// Euler factor of the surge mode with the defaults: 1 − dt·bx/m.
const Q: f64 = 1.0 - DT * 10.0 / 20.0;

#[test]
fn straight_surge_settles_at_fx_over_bx_with_time_constant_m_over_bx() {
    let out = simulate(&SimScenario::default(), 1).unwrap();
    // Exact ODE: u(t) = 2 (1 − e^{−t/2}). Euler: u_k = 2 (1 − q^k), q = 1 − dt/τ.
    let u2 = out.truth_at(2.0).unwrap().u_mps;
    let exact = 2.0 * (1.0 - (-1f64).exp());
    let euler = 2.0 * (1.0 - Q.powi(2000));
    assert!(
        (u2 - euler).abs() < 1e-11,
        "u(2) = {u2}, Euler closed form {euler}"
    );
    // Leading Euler error: u_ss e^{−t/τ} · t·dt/(2τ²) = 2 e⁻¹ · 2.5e-4 = 1.839e-4.
    let euler_error = 2.0 * (-1f64).exp() * 2.0 * DT / (2.0 * 4.0);
    assert!((u2 - exact).abs() < 1e-3);
    assert!(
        ((u2 - exact) - euler_error).abs() < 1e-6,
        "u(2) − exact = {}",
        u2 - exact
    );
    eprintln!(
        "u(2 s) = {u2:.9}, 2(1 − e⁻¹) = {exact:.9}, Δ = {:.3e}",
        u2 - exact
    );
    // Settled: 2 q^60000 ≈ 2 e^{−30}.
    assert!((out.truth_at(60.0).unwrap().u_mps - 2.0).abs() < 1e-12);
    for s in &out.truth {
        // Euler position: x_k = Σ dt u_j = 2t − 4 (1 − q^k), exactly.
        let k = (s.t_s / DT).round() as i32;
        let x = 2.0 * s.t_s - 4.0 * (1.0 - Q.powi(k));
        assert!(
            (s.x_m - x).abs() < 1e-8,
            "t = {}: x = {} vs {x}",
            s.t_s,
            s.x_m
        );
        assert_eq!((s.y_m, s.psi_rad, s.v_mps, s.r_radps), (0.0, 0.0, 0.0, 0.0));
    }
}

#[test]
fn forward_backward_forward_reverses_on_the_boundaries() {
    let sc = SimScenario {
        forcing: vec![
            seg(0.0, 15.0, 20.0, 0.0, 0.0),
            seg(15.0, 30.0, -20.0, 0.0, 0.0),
            seg(30.0, 45.0, 20.0, 0.0, 0.0),
        ],
        ..SimScenario::default()
    };
    let out = simulate(&sc, 1).unwrap();
    let u15 = 2.0 * (1.0 - Q.powi(15_000));
    // From 15 s: u_k = −2 + (u15 + 2) q^k.
    let u30 = -2.0 + (u15 + 2.0) * Q.powi(15_000);
    let u45 = 2.0 + (u30 - 2.0) * Q.powi(15_000);
    // After 45 s no force: u_k = u45 q^k.
    let u60 = u45 * Q.powi(15_000);
    for (t, want) in [(15.0, u15), (30.0, u30), (45.0, u45), (60.0, u60)] {
        let got = out.truth_at(t).unwrap().u_mps;
        assert!((got - want).abs() < 1e-10, "u({t}) = {got} vs {want}");
    }
}

/// Algebraic (Kåsa) circle fit: x² + y² + D x + E y + F = 0 → (centre, radius).
fn fit_circle(pts: &[&TruthSample]) -> ([f64; 2], f64) {
    let (mut ata, mut atb) = (Matrix3::<f64>::zeros(), Vector3::<f64>::zeros());
    for s in pts {
        let a = Vector3::new(s.x_m, s.y_m, 1.0);
        ata += a * a.transpose();
        atb += a * -(s.x_m * s.x_m + s.y_m * s.y_m);
    }
    let d = ata.lu().solve(&atb).unwrap();
    let c = [-d[0] / 2.0, -d[1] / 2.0];
    (c, (c[0] * c[0] + c[1] * c[1] - d[2]).sqrt())
}

fn radius_after(out: &vdbench_sim::SimOutput, t0: f64) -> f64 {
    let pts: Vec<_> = out.truth.iter().filter(|s| s.t_s >= t0).collect();
    let (c, r) = fit_circle(&pts);
    let spread = pts
        .iter()
        .map(|s| ((s.x_m - c[0]).hypot(s.y_m - c[1]) - r).abs())
        .fold(0.0, f64::max);
    assert!(spread < 1e-6, "not a circle: max |d − R| = {spread}");
    r
}

#[test]
fn circle_steady_state_with_and_without_coriolis() {
    // Steady state with Coriolis: r = Mz/bψ, v = −m r u / by, u = Fx / (bx + m² r² / by).
    let r_ss: f64 = 1.0 / 5.0;
    let u_ss = 20.0 / (10.0 + 20.0 * 20.0 * r_ss * r_ss / 40.0); // 1.923077
    let v_ss = -20.0 * r_ss * u_ss / 40.0; // −0.1923077
    let radius = u_ss.hypot(v_ss) / r_ss; // 9.663315 m

    let on = simulate(&circle(), 1).unwrap();
    let end = on.truth_at(60.0).unwrap();
    // Slowest transient e^{−0.527·60} < 1e-13; Euler keeps the ODE's fixed point.
    assert!((end.r_radps - r_ss).abs() < 1e-12);
    assert!((end.u_mps - u_ss).abs() < 1e-9, "u = {}", end.u_mps);
    assert!((end.v_mps - v_ss).abs() < 1e-9, "v = {}", end.v_mps);
    // Euler points form a regular polygon on a circle of radius
    // |ν|/r · (1 + (r dt)²/24); transients after 40 s are below 1e-9.
    let r_on = radius_after(&on, 40.0);
    assert!((r_on - radius).abs() < 1e-5, "radius {r_on} vs {radius}");

    let mut sc = circle();
    sc.vehicle.coriolis = false;
    let off = simulate(&sc, 1).unwrap();
    assert!(
        off.truth.iter().all(|s| s.v_mps == 0.0),
        "no sway without Coriolis"
    );
    let end = off.truth_at(60.0).unwrap();
    assert!((end.u_mps - 2.0).abs() < 1e-9);
    let r_off = radius_after(&off, 40.0);
    assert!((r_off - 10.0).abs() < 1e-5, "radius {r_off}");
    eprintln!(
        "circle: Coriolis on u = {:.6}, v = {:.6}, R = {r_on:.6} m (hand {radius:.6}); off R = {r_off:.6} m",
        on.truth_at(60.0).unwrap().u_mps,
        on.truth_at(60.0).unwrap().v_mps
    );
    assert!(r_off - r_on > 0.3);
}

#[test]
fn accelerometer_truth_is_f_minus_d_nu_over_m_at_every_sample() {
    let segments = vec![
        seg(0.0, 15.0, 20.0, 0.0, 1.0),
        seg(15.0, 30.0, -20.0, 5.0, 0.0),
        seg(10.0, 20.0, 0.0, 0.0, -0.5),
    ];
    for coriolis in [true, false] {
        let mut sc = SimScenario {
            forcing: segments.clone(),
            ..SimScenario::default()
        };
        sc.vehicle.coriolis = coriolis;
        sc.imu.rate_hz = 1000.0; // one sample per step
        sc.sim.duration_s = 30.0;
        let out = simulate(&sc, 3).unwrap();
        assert_eq!(out.truth.len(), 30_001);
        for s in &out.truth {
            let on = |g: &vdbench_sim::ForcingSegment| g.t_start_s <= s.t_s && s.t_s < g.t_end_s;
            let fx: f64 = segments.iter().filter(|g| on(g)).map(|g| g.fx_n).sum();
            let fy: f64 = segments.iter().filter(|g| on(g)).map(|g| g.fy_n).sum();
            assert_eq!(
                s.ax_mps2.to_bits(),
                ((fx - 10.0 * s.u_mps) / 20.0).to_bits()
            );
            assert_eq!(
                s.ay_mps2.to_bits(),
                ((fy - 40.0 * s.v_mps) / 20.0).to_bits()
            );
        }
        // It is the specific force: ν̇ + (−r v, r u) (Coriolis) or ν̇ (none).
        let c = if coriolis { 1.0 } else { 0.0 };
        for w in out.truth.windows(2) {
            let (a, b) = (&w[0], &w[1]);
            let du = (b.u_mps - a.u_mps) / DT - c * a.r_radps * a.v_mps;
            let dv = (b.v_mps - a.v_mps) / DT + c * a.r_radps * a.u_mps;
            assert!((du - a.ax_mps2).abs() < 1e-10, "t = {}", a.t_s);
            assert!((dv - a.ay_mps2).abs() < 1e-10, "t = {}", a.t_s);
        }
        // Right-continuous at a boundary: at 15 s the reversed force applies.
        let s = out.truth_at(15.0).unwrap();
        assert_eq!(s.ax_mps2, (-20.0 - 10.0 * s.u_mps) / 20.0);
    }
}

#[test]
fn off_grid_forcing_boundary_is_stepped_onto() {
    // Fx = 20 N on [0, 0.0105): ten whole steps, a half step with force,
    // a half step without, then nine whole unforced steps to 0.02 s.
    let mut sc = SimScenario {
        forcing: vec![seg(0.0, 0.0105, 20.0, 0.0, 0.0)],
        ..SimScenario::default()
    };
    sc.imu.rate_hz = 1000.0;
    sc.sim.duration_s = 1.0;
    let out = simulate(&sc, 1).unwrap();
    let u10 = 2.0 * (1.0 - Q.powi(10));
    let u_b = u10 + 0.0005 * (20.0 - 10.0 * u10) / 20.0;
    let u11 = u_b * (1.0 - 0.0005 * 10.0 / 20.0);
    let u20 = u11 * Q.powi(9);
    let got = out.truth_at(0.02).unwrap().u_mps;
    // powi(n) carries ~n ulp, so 2 (1 − qⁿ) is good to ~2nε ≈ 1e-14 here; not
    // splitting the step would be off by ~5e-4.
    assert!((got - u20).abs() < 1e-13, "{got} vs {u20}");
    // A boundary is not a sample: no truth at 0.0105.
    assert!(out.truth_at(0.0105).is_none());
}

#[test]
fn sample_time_off_the_dt_grid_gets_a_shorter_final_step() {
    let mut sc = SimScenario::default();
    sc.gnss.rate_hz = 3.0;
    let out = simulate(&sc, 1).unwrap();
    // Times: 181 GNSS (k/3) ∪ 1201 IMU (k/20), 61 shared (whole seconds).
    assert_eq!(out.gnss.len(), 181);
    assert_eq!(out.truth.len(), 181 + 1201 - 61);
    assert_eq!(out.truth[0].t_s, 0.0);
    assert!(out.truth.windows(2).all(|w| w[0].t_s < w[1].t_s));
    for f in &out.gnss {
        assert!(out.truth_at(f.t_s).is_some());
    }
    for s in &out.imu {
        assert!(out.truth_at(s.t_s).is_some());
    }
    // u(1/3): 333 whole steps, then h = 1/3 − 0.333 onto the fix time.
    let step = |u: f64, h: f64| u + h * (20.0 - 10.0 * u) / 20.0;
    let u333 = 2.0 * (1.0 - Q.powi(333));
    let u_fix = step(u333, 1.0 / 3.0 - 0.333);
    assert_eq!(out.gnss[1].t_s, 1.0 / 3.0);
    let got = out.truth_at(1.0 / 3.0).unwrap().u_mps;
    // 2nε ≈ 1.5e-13 from powi; stepping past the fix instead would be off by ~6e-4.
    assert!((got - u_fix).abs() < 1e-12, "{got} vs {u_fix}");
    // Then the rest of the cell onto 0.334 and 16 whole steps to the IMU sample at 0.35.
    let u334 = step(u_fix, 0.334 - 1.0 / 3.0);
    let u350 = 2.0 - (2.0 - u334) * Q.powi(16);
    let got = out.truth_at(0.35).unwrap().u_mps;
    assert!((got - u350).abs() < 1e-12, "{got} vs {u350}");
}

#[test]
fn whole_grid_cells_are_stepped_with_exactly_dt() {
    // Undamped, Fx = m: u̇ = 1 exactly, so Euler is u += dt, x += dt·u. Replaying
    // that arithmetic must give the simulator's bits (h = dt, not (k+1)dt − k dt).
    let mut sc = SimScenario::default();
    sc.vehicle.damping_surge_nspm = 0.0;
    sc.forcing[0].fx_n = 20.0;
    sc.sim.duration_s = 3.0;
    let out = simulate(&sc, 1).unwrap();
    let (mut x, mut u) = (0.0f64, 0.0f64);
    for k in 1..=3000 {
        x += DT * u;
        u += DT * 1.0;
        if k % 1000 == 0 {
            let s = out.truth_at(k as f64 * DT).unwrap();
            assert_eq!(
                (s.x_m.to_bits(), s.u_mps.to_bits()),
                (x.to_bits(), u.to_bits())
            );
        }
    }
}
