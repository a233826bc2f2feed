use super::*;

use crate::params::{ForcingSegment, GnssParams, InitialState, Outage, SimSettings, VehicleParams};
use crate::{presets, simulate};
use nalgebra::{Matrix3, Vector3};
use vdbench_types::portable;
use vdbench_types::wrap_angle;

fn gnss_only(sc: &SimScenario) -> FloorInputs {
    FloorInputs {
        gnss_sigma_m: Some(sc.gnss.sigma_m),
        heading_sigma_rad: None,
        gyro_sigma_radps: None,
        accel_sigma_mps2: None,
        ignored: Vec::new(),
    }
}

/// Undamped, unforced, u = 2 m/s east: constant velocity.
fn constant_velocity() -> SimScenario {
    SimScenario {
        vehicle: VehicleParams {
            damping_surge_nspm: 0.0,
            damping_sway_nspm: 0.0,
            damping_yaw_nmsprad: 0.0,
            ..VehicleParams::default()
        },
        forcing: vec![],
        initial: InitialState {
            x_m: 3.0,
            y_m: -1.0,
            u_mps: 2.0,
            ..InitialState::default()
        },
        gnss: GnssParams {
            rate_hz: 1.0,
            sigma_m: 2.5,
            ..GnssParams::default()
        },
        sim: SimSettings {
            dt_s: 0.01,
            duration_s: 20.0,
        },
        ..SimScenario::default()
    }
}

#[test]
fn nominal_trajectory_is_the_simulators_truth_bit_for_bit() {
    let mut split = presets::forward_backward_forward();
    // A boundary and a sensor time off the grid make the loop split steps.
    split.forcing[0].t_end_s += 0.00037;
    split.imu.rate_hz = 13.0;
    for sc in [presets::straight(), presets::circle(), split] {
        let truth = simulate(&sc, 1).unwrap().truth;
        let track = crb_floor(&sc, &FloorInputs::of(&sc)).unwrap();
        assert_eq!(truth.len(), track.samples.len());
        for ((t, f), n) in truth.iter().zip(&track.samples).zip(&track.nominal) {
            assert_eq!(t.t_s, f.t_s);
            assert_eq!(
                [t.x_m, t.y_m, t.psi_rad, t.u_mps, t.v_mps, t.r_radps],
                [n[0], n[1], wrap_angle(n[2]), n[3], n[4], n[5]]
            );
        }
    }
}

/// The closed form: with GNSS only and constant velocity along x, each map
/// axis is a linear regression on (position₀, velocity₀, force of the one
/// forcing piece): after n Euler steps of h, p(t) = p₀ + v₀ t + (F/m) t (t − h)/2
/// (heading and yaw rate drop out of the map position along this truth: the
/// Coriolis terms turn the body velocity with the body). The CRB of p(t) is
/// then the least-squares covariance σ² gᵀ (AᵀA)⁻¹ g, g = (1, t, t (t − h)/(2m)),
/// and that of the surge u(t) = u₀ + F t/m uses g = (0, 1, t/m).
#[test]
fn constant_velocity_gnss_only_equals_least_squares_covariance() {
    let sc = constant_velocity();
    let (h, m, sigma) = (sc.sim.dt_s, sc.vehicle.mass_kg, sc.gnss.sigma_m);
    let track = crb_floor(&sc, &gnss_only(&sc)).unwrap();
    assert_eq!(track.n_unknowns, 9);
    let mut ata = Matrix3::<f64>::zeros();
    let mut checked = 0;
    for s in &track.samples {
        let t = s.t_s;
        let reg = Vector3::new(1.0, t, t * (t - h) / (2.0 * m));
        if s.fresh_gnss {
            ata += reg * reg.transpose();
        }
        let n_fixes = t.floor() as usize + 1;
        if n_fixes < 3 && s.fresh_gnss {
            // With fewer fixes than unknowns per axis, only the fix taken at t
            // itself says anything about p(t): σ².
            for got in s.pos_var_m2 {
                assert!((got - sigma * sigma).abs() < 1e-9, "t = {t}: {got}");
            }
            continue;
        }
        if n_fixes < 3 {
            // Three unknowns per axis need three fixes.
            assert_eq!(s.pos_var_m2, [f64::INFINITY; 2], "t = {t}");
            continue;
        }
        let inv = ata.try_inverse().unwrap() * (sigma * sigma);
        let want_pos = (reg.transpose() * inv * reg)[0];
        let g_u = Vector3::new(0.0, 1.0, t / m);
        let want_u = (g_u.transpose() * inv * g_u)[0];
        for got in s.pos_var_m2 {
            assert!(
                ((got - want_pos) / want_pos).abs() < 1e-9,
                "t = {t}: {got} vs {want_pos}"
            );
        }
        let got_u = s.vel_var_m2ps2[0];
        assert!(
            ((got_u - want_u) / want_u).abs() < 1e-9,
            "t = {t}: {got_u} vs {want_u}"
        );
        // Without an AHRS the heading, and with it the body sway and the yaw
        // rate, cannot be told apart from the map velocity direction.
        assert_eq!(s.heading_var_rad2, f64::INFINITY);
        assert_eq!(s.yaw_rate_var_rad2ps2, f64::INFINITY);
        assert_eq!(s.vel_var_m2ps2[1], f64::INFINITY);
        checked += 1;
    }
    // IMU samples at 20 Hz between fixes read the same information.
    assert_eq!(checked, track.samples.len() - 2 * 20);
}

#[test]
fn summary_averages_identified_samples_after_warmup() {
    let sc = constant_velocity();
    let track = crb_floor(&sc, &gnss_only(&sc)).unwrap();
    let sum = track.summary(5.0);
    let scored: Vec<_> = track.samples.iter().filter(|s| s.t_s >= 5.0).collect();
    assert_eq!(sum.n_samples, scored.len());
    // Heading is never identified here, so every sample counts as unidentified.
    assert_eq!(sum.n_unidentified, scored.len());
    assert!(sum.heading_rmse_deg.is_nan());
    let mean_pos = scored
        .iter()
        .map(|s| s.pos_var_m2[0] + s.pos_var_m2[1])
        .sum::<f64>()
        / scored.len() as f64;
    assert!((sum.pos_rmse_m - mean_pos.sqrt()).abs() < 1e-12);
    let dr: Vec<_> = scored.iter().filter(|s| !s.fresh_gnss).collect();
    let mean_dr = dr
        .iter()
        .map(|s| s.pos_var_m2[0] + s.pos_var_m2[1])
        .sum::<f64>()
        / dr.len() as f64;
    assert!((sum.dr_rmse_m - mean_dr.sqrt()).abs() < 1e-12);
}

#[test]
fn more_sensors_never_raise_the_floor_and_outages_do() {
    let sc = presets::straight();
    let all = crb_floor(&sc, &FloorInputs::of(&sc)).unwrap();
    let gnss = crb_floor(&sc, &gnss_only(&sc)).unwrap();
    let mut out = sc.clone();
    out.gnss.outages = vec![Outage {
        t_start_s: 20.0,
        t_end_s: 40.0,
    }];
    let outage = crb_floor(&out, &FloorInputs::of(&out)).unwrap();
    for ((a, g), o) in all.samples.iter().zip(&gnss.samples).zip(&outage.samples) {
        for i in 0..2 {
            assert!(
                a.pos_var_m2[i] <= g.pos_var_m2[i] * (1.0 + 1e-9),
                "t = {}",
                a.t_s
            );
            assert!(
                a.pos_var_m2[i] <= o.pos_var_m2[i] * (1.0 + 1e-9),
                "t = {}",
                a.t_s
            );
        }
        // The AHRS reading at t alone gives heading σ²; the rest only adds.
        let ahrs = portable::sq(sc.imu.heading_sigma_rad);
        assert!(a.heading_var_rad2 <= ahrs * (1.0 + 1e-9), "t = {}", a.t_s);
    }
    assert!(!outage
        .samples
        .iter()
        .any(|s| s.t_s >= 20.0 && s.t_s < 40.0 && s.fresh_gnss));
    let (sa, so) = (all.summary(0.0), outage.summary(0.0));
    assert!(so.pos_rmse_m > sa.pos_rmse_m);
    // Body velocity is identified once two fixes pin the motion (t ≥ 1 s).
    assert!(all
        .samples
        .iter()
        .filter(|s| s.t_s >= 1.0)
        .all(|s| s.vel_var_m2ps2.iter().all(|v| v.is_finite())));
    assert!(sa.vel_rmse_mps.is_finite() && sa.vel_rmse_mps > 0.0);
}

#[test]
fn forcing_pieces_are_the_intervals_between_switch_times() {
    let mut sc = presets::straight();
    // Two overlapping segments inside the run: boundaries 10, 20, 30 → 4 pieces.
    sc.forcing = vec![
        ForcingSegment {
            t_start_s: 10.0,
            t_end_s: 30.0,
            fx_n: 20.0,
            ..ForcingSegment::default()
        },
        ForcingSegment {
            t_start_s: 20.0,
            t_end_s: 30.0,
            mz_nm: 1.0,
            ..ForcingSegment::default()
        },
    ];
    let track = crb_floor(&sc, &FloorInputs::of(&sc)).unwrap();
    assert_eq!(track.n_unknowns, 6 + 3 * 4);
}

#[test]
fn a_bad_sigma_is_an_error_naming_it() {
    let sc = presets::straight();
    let mut inputs = FloorInputs::of(&sc);
    inputs.accel_sigma_mps2 = Some(0.0);
    let e = crb_floor(&sc, &inputs).unwrap_err();
    assert!(e.to_string().contains("floor.accel_sigma_mps2"), "{e}");
    assert!(FloorInputs::of(&sc).ignored.is_empty());
}

#[test]
fn the_smoothed_floor_uses_all_data_and_ends_at_the_causal_one() {
    let sc = presets::straight();
    let inputs = FloorInputs::of(&sc);
    let causal = crb_floor(&sc, &inputs).unwrap();
    let smooth = crb_floor_smoothed(&sc, &inputs).unwrap();
    for (c, s) in causal.samples.iter().zip(&smooth.samples) {
        for i in 0..2 {
            assert!(
                s.pos_var_m2[i] <= c.pos_var_m2[i] * (1.0 + 1e-9),
                "t = {}",
                c.t_s
            );
        }
    }
    // At the last sample both have seen the same data.
    let (c, s) = (
        causal.samples.last().unwrap(),
        smooth.samples.last().unwrap(),
    );
    assert!(((c.pos_var_m2[0] - s.pos_var_m2[0]) / c.pos_var_m2[0]).abs() < 1e-9);
    // Everything is identified from the whole run, even at t = 0.
    assert!(smooth.samples[0]
        .vel_var_m2ps2
        .iter()
        .all(|v| v.is_finite()));
    assert!(smooth.summary(0.0).vel_rmse_mps < causal.summary(0.0).vel_rmse_mps);
}

#[test]
fn both_floors_at_once_are_the_two_floors_bit_for_bit() {
    // crb_floors and floor_summaries share the walks; they must give
    // exactly what the two functions give alone (the committed crb.csv
    // tables depend on these bits).
    let sc = presets::circle();
    let inputs = FloorInputs::of(&sc);
    let (causal, smoothed) = crb_floors(&sc, &inputs).unwrap();
    assert_eq!(causal, crb_floor(&sc, &inputs).unwrap());
    assert_eq!(smoothed, crb_floor_smoothed(&sc, &inputs).unwrap());
    assert!(!causal.samples.is_empty());
    let (c, s) = floor_summaries(&sc, &inputs, 3.0).unwrap();
    assert_eq!(c, causal.summary(3.0));
    assert_eq!(s, smoothed.summary(3.0));
}

/// Within `rel` of each other, or the same non-finite value.
fn close_to(a: f64, b: f64, rel: f64) -> bool {
    if a.is_finite() && b.is_finite() {
        (a - b).abs() <= rel * b.abs().max(1e-300)
    } else {
        a == b || (a.is_nan() && b.is_nan())
    }
}

/// The filter's floors against the one-matrix reference, sample by sample:
/// equal to 1e-9 relative, or — where the reference's scaled J is so
/// ill-conditioned (κ) that its own eigendecomposition is not that precise
/// — to within 100 ε κ, its rounding (and, at κ ≥ 1e8, +∞ against a
/// finite value: which one is within its rounding too). Returns how many samples needed the
/// second and the largest κ among them.
pub(crate) fn assert_equals_reference(
    sc: &SimScenario,
    inputs: &FloorInputs,
    what: &str,
) -> (usize, f64) {
    let (causal, smoothed) = crb_floors(sc, inputs).unwrap();
    reference::take_conds();
    let want_c = reference::crb_floor(sc, inputs).unwrap();
    let conds_c = reference::take_conds();
    let want_s = reference::crb_floor_smoothed(sc, inputs).unwrap();
    let conds_s = reference::take_conds();
    let (mut loose, mut worst) = (0, 0.0f64);
    for (got, want, conds, kind) in [
        (&causal, &want_c, &conds_c, "causal"),
        (&smoothed, &want_s, &conds_s, "smoothed"),
    ] {
        assert_eq!(got.n_unknowns, want.n_unknowns, "{what} {kind}");
        assert_eq!(got.samples.len(), want.samples.len(), "{what} {kind}");
        assert_eq!(conds.len(), want.samples.len(), "{what} {kind}");
        assert_eq!(got.nominal, want.nominal, "{what} {kind}");
        for ((g, w), &kappa) in got.samples.iter().zip(&want.samples).zip(conds) {
            let q = |s: &FloorSample| {
                [
                    s.pos_var_m2[0],
                    s.pos_var_m2[1],
                    s.vel_var_m2ps2[0],
                    s.vel_var_m2ps2[1],
                    s.heading_var_rad2,
                    s.yaw_rate_var_rad2ps2,
                ]
            };
            assert_eq!(
                (g.t_s, g.fresh_gnss),
                (w.t_s, w.fresh_gnss),
                "{what} {kind}"
            );
            let rounding = 100.0 * f64::EPSILON * kappa;
            for (k, (a, b)) in q(g).into_iter().zip(q(w)).enumerate() {
                if close_to(a, b, 1e-9) {
                    continue;
                }
                loose += 1;
                worst = worst.max(kappa);
                if a.is_finite() != b.is_finite() && kappa >= 1e8 {
                    // Identifiable or not is decided at the reference's
                    // resolution here (its range test at κ ≥ 1e8): either
                    // answer is within its rounding.
                    continue;
                }
                assert!(
                    close_to(a, b, rounding),
                    "{what} {kind} t = {}: quantity {k}: {a:e} vs {b:e} (κ = {kappa:e})",
                    g.t_s
                );
            }
        }
    }
    eprintln!(
        "{what}: {loose} values beyond 1e-9, within the reference's rounding (largest κ {worst:e})"
    );
    (loose, worst)
}

#[test]
fn the_filter_equals_the_one_matrix_floor_on_the_presets() {
    for (name, sc) in presets::thesis_scenarios() {
        assert_equals_reference(&sc, &FloorInputs::of(&sc), name);
        assert_equals_reference(&sc, &gnss_only(&sc), name);
    }
    let sc = constant_velocity();
    assert_equals_reference(&sc, &gnss_only(&sc), "constant velocity");
}

/// Many short pieces off the grid, gaps, overlaps, zero-length pieces,
/// an outage over most of the run, and pieces with no sample in them.
fn choppy() -> SimScenario {
    let mut sc = presets::circle();
    sc.sim.duration_s = 12.0;
    sc.sim.dt_s = 0.01;
    sc.forcing = (0..37)
        .map(|k| {
            let t0 = 0.31 * f64::from(k) + 0.0037;
            ForcingSegment {
                t_start_s: t0,
                t_end_s: t0
                    + if k % 5 == 0 {
                        0.02
                    } else {
                        0.27 + 0.05 * f64::from(k % 3)
                    },
                fx_n: 10.0 + f64::from(k % 7),
                fy_n: f64::from(k % 3) - 1.0,
                mz_nm: 0.3 * f64::from(k % 4) - 0.5,
            }
        })
        .collect();
    sc.forcing.push(ForcingSegment {
        t_start_s: 5.0,
        t_end_s: 5.0 + 1e-12,
        fx_n: 1.0,
        ..ForcingSegment::default()
    });
    sc.gnss.outages = vec![Outage {
        t_start_s: 2.5,
        t_end_s: 9.0,
    }];
    sc
}

#[test]
fn the_filter_equals_the_one_matrix_floor_on_choppy_forcing() {
    let sc = choppy();
    assert_equals_reference(&sc, &FloorInputs::of(&sc), "choppy");
    assert_equals_reference(&sc, &gnss_only(&sc), "choppy, GNSS only");
    let mut no_gnss = sc.clone();
    no_gnss.gnss.outages = vec![Outage {
        t_start_s: -1.0,
        t_end_s: 100.0,
    }];
    assert_equals_reference(&no_gnss, &FloorInputs::of(&no_gnss), "outage over the run");
}

#[test]
fn the_filter_equals_the_one_matrix_floor_across_long_pieces() {
    // Pieces of 200 and 150 time constants: the transition Φ over a piece
    // is singular to double precision (the marginalisation's other route).
    let mut sc = presets::forward_backward_forward();
    sc.sim.dt_s = 0.01;
    sc.sim.duration_s = 800.0;
    sc.gnss.rate_hz = 0.2;
    sc.imu.rate_hz = 1.0;
    sc.forcing = vec![
        ForcingSegment {
            t_start_s: 0.0,
            t_end_s: 400.0,
            fx_n: 20.0,
            mz_nm: 0.2,
            ..ForcingSegment::default()
        },
        ForcingSegment {
            t_start_s: 400.0,
            t_end_s: 700.0,
            fx_n: -10.0,
            ..ForcingSegment::default()
        },
    ];
    assert_equals_reference(&sc, &FloorInputs::of(&sc), "long pieces");
}

#[test]
fn blocks_of_pieces_give_the_one_block_floor_bit_for_bit() {
    // Blocks of 3 pieces: the smoothed floor runs the backward pass block
    // by block from checkpoints; the same operations in the same order.
    let sc = choppy();
    let inputs = FloorInputs::of(&sc);
    let plan = filter::Plan::new(&sc, &inputs);
    let mut small = Tracks::default();
    filter::run_blocks(&plan, true, true, 3, &mut small);
    let (causal, smoothed) = crb_floors(&sc, &inputs).unwrap();
    assert_eq!(small.causal.0, causal.samples);
    assert_eq!(small.smoothed.0, smoothed.samples);
    assert_eq!(small.smoothed.1, smoothed.nominal);
    // And blocks that end exactly at the run's last piece.
    let n_pieces = (plan.n_unknowns - 6) / 3;
    for block in [1, 2, n_pieces - 1] {
        let mut t = Tracks::default();
        filter::run_blocks(&plan, false, true, block, &mut t);
        assert_eq!(t.smoothed.0, smoothed.samples, "block {block}");
    }
}
