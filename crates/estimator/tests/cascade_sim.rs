//! The cascade on simulated streams (vdbench-sim): agreement of the Kalman
//! paths, the pseudo-measurement against the true surge, the map position
//! against raw GNSS, and the stream-handling corner cases.
//!
//! Seeds 1–10 are used here; 1000–1019 are held back for `examples/tune_q.rs`.
// std math is fine in tests: only production code must give the same bits
// on every machine (issue 14, clippy.toml).
#![allow(clippy::disallowed_methods)]

mod common;

use common::{on_every_path, run, state_numbers};
use vdbench_estimator::cascade::{
    BodyModel, Cascade, CascadeParams, Combination, HybridModel, IterationRate, ParamError, PsiRef,
    TrapezoidFrame,
};
use vdbench_estimator::gain::GainProfile;
use vdbench_estimator::{CascadeDiagnostics, Estimate, EstimatorConfig, SensorNoise};
use vdbench_sim::{simulate, SimOutput};

use vdbench_sim::presets::{circle, forward_backward_forward, straight};

/// Every number of an estimate and of its diagnostics, for comparisons.
fn numbers(e: &Estimate, d: Option<&CascadeDiagnostics>) -> Vec<f64> {
    let mut v = state_numbers(e);
    if let Some(d) = d {
        v.extend(d.v_fd_mps);
        v.extend(d.v_tr_mps);
        v.extend(d.z_v_mps);
        v.extend([d.var_v, d.gain_gnss, d.gain_imu]);
        v.extend(d.body_pos_m);
        v.extend(d.body_state);
        v.extend(d.body_var);
    }
    v
}

#[test]
fn dense_sequential_and_structured_paths_agree_to_1e9() {
    let variants = [
        CascadeParams::default(),
        CascadeParams {
            hybrid_model: HybridModel::EkfJacobian,
            combination: Combination::InverseVariance,
            trapezoid_frame: TrapezoidFrame::Rotating,
            body_model: BodyModel::SecondOrder,
            psi_ref: PsiRef::Midpoint,
            ..Default::default()
        },
        CascadeParams {
            gnss_gain: GainProfile {
                g_max: f64::INFINITY,
                ..GainProfile::sliding_default()
            },
            psi_ref: PsiRef::BodyFilterEstimate,
            n: 4,
            beta: vdbench_estimator::cascade::Beta::new(1.35).unwrap(),
            ..Default::default()
        },
        CascadeParams {
            rate: IterationRate::Gnss,
            gnss_gain: GainProfile::none(),
            ..Default::default()
        },
    ];
    let mut worst: f64 = 0.0;
    for (name, sc) in [
        ("straight", straight()),
        ("fbf", forward_backward_forward()),
        ("circle", circle()),
    ] {
        let out = simulate(&sc, 3).unwrap();
        for (vi, base) in variants.iter().enumerate() {
            let runs = on_every_path(base, &out);
            for other in &runs[1..] {
                assert_eq!(runs[0].len(), other.len());
                for ((a, da), (b, db)) in runs[0].iter_diagnosed().zip(other.iter_diagnosed()) {
                    for (x, y) in numbers(a, da).iter().zip(numbers(b, db)) {
                        if x.is_nan() || y.is_nan() {
                            assert!(
                                x.is_nan() && y.is_nan(),
                                "{name} variant {vi} t {}: {x} vs {y}",
                                a.t_s
                            );
                        } else if x.is_infinite() || y.is_infinite() {
                            assert_eq!(*x, y, "{name} variant {vi} t {}", a.t_s);
                        } else {
                            let d = (x - y).abs();
                            worst = worst.max(d);
                            assert!(d <= 1e-9, "{name} variant {vi} t {}: {x} vs {y}", a.t_s);
                        }
                    }
                }
            }
        }
    }
    println!("largest path difference {worst:e}");
}

/// z_v (surge) against the true surge on the straight scenario, steady state
/// 20–60 s, seeds 1–10.
///
/// Tolerances, from the noise model rather than from a run:
/// * z_v = ½(v_fd + v_tr). v_fd = (b_i − b_{i−2})/2 s carries white GNSS
///   noise of σ_fd = 2.5·√2/2 = 1.77 m/s (eq 36), half of which enters z_v:
///   0.88 m/s is z_v's own noise floor. The trapezoid adds the body
///   filter's velocity error (its P_uu is ~0.05, σ ≈ 0.23 m/s, and the true
///   error is larger because the held pseudo-measurement is reused), half of
///   it again. RMSE < 1.2 m/s allows 0.3 m/s of û error on top of the floor.
/// * Bias: in steady state the forward difference of a constant velocity is
///   unbiased. The window pools ≈ 400 fixes; with σ 0.88 per held value and
///   strong correlation between neighbours (n = 2 shares one fix, û is a
///   low-pass of past z_v), the standard error is ≈ 0.06–0.1 m/s: 0.3 m/s is
///   three or more standard errors.
#[test]
fn pseudo_measurement_tracks_true_surge_on_straight() {
    let (mut n, mut sum, mut sum2) = (0usize, 0.0, 0.0);
    for seed in 1..=10 {
        let out = simulate(&straight(), seed).unwrap();
        for (e, diag) in run(&CascadeParams::default(), &out).diagnosed() {
            if e.t_s < 20.0 {
                continue;
            }
            let truth = out.truth_at(e.t_s).unwrap();
            let d = diag.z_v_mps[0] - truth.u_mps;
            n += 1;
            sum += d;
            sum2 += d * d;
        }
    }
    let (bias, rmse) = (sum / n as f64, (sum2 / n as f64).sqrt());
    println!("z_v surge: bias {bias:.3} m/s, rmse {rmse:.3} m/s over {n} iterations");
    assert!(bias.abs() < 0.3, "bias {bias}");
    assert!(rmse < 1.2, "rmse {rmse}");
    assert!(
        rmse > 0.6,
        "rmse {rmse} below the newest fix's share of the noise floor (½·2.5/2 m/s): suspicious"
    );
}

/// On forward-backward-forward z_v must follow the *sign changes*: its mean
/// over the settled part of each 15 s segment (t0 + 8 … t0 + 15 s) has the
/// sign and roughly the size (within 0.5 m/s, pooled over 10 seeds) of the
/// true surge there.
#[test]
fn pseudo_measurement_follows_reversals() {
    for (t0, t1) in [(8.0, 15.0), (23.0, 30.0), (38.0, 45.0)] {
        let (mut n, mut zs, mut us) = (0usize, 0.0, 0.0);
        for seed in 1..=10 {
            let out = simulate(&forward_backward_forward(), seed).unwrap();
            for (e, d) in run(&CascadeParams::default(), &out).diagnosed() {
                if e.t_s >= t0 && e.t_s < t1 {
                    n += 1;
                    zs += d.z_v_mps[0];
                    us += out.truth_at(e.t_s).unwrap().u_mps;
                }
            }
        }
        let (z, u) = (zs / n as f64, us / n as f64);
        println!("[{t0}, {t1}): mean z_v {z:.3}, mean u {u:.3}");
        assert_eq!(z.signum(), u.signum(), "[{t0}, {t1}) z {z} u {u}");
        assert!((z - u).abs() < 0.5, "[{t0}, {t1}) z {z} u {u}");
    }
}

fn pos_rmse(est: &[Estimate], out: &SimOutput) -> f64 {
    let s: f64 = est
        .iter()
        .map(|e| {
            let t = out.truth_at(e.t_s).unwrap();
            (e.x_m - t.x_m).powi(2) + (e.y_m - t.y_m).powi(2)
        })
        .sum();
    (s / est.len() as f64).sqrt()
}

fn gnss_rmse(out: &SimOutput) -> f64 {
    let s: f64 = out
        .gnss
        .iter()
        .map(|f| {
            let t = out.truth_at(f.t_s).unwrap();
            (f.x_m - t.x_m).powi(2) + (f.y_m - t.y_m).powi(2)
        })
        .sum();
    (s / out.gnss.len() as f64).sqrt()
}

/// The hybrid filter's map position beats the raw fixes, on every scenario,
/// pooled over seeds 1–10 and in at least 9 of the 10 runs.
#[test]
fn hybrid_position_beats_raw_gnss() {
    for (name, sc) in [
        ("straight", straight()),
        ("fbf", forward_backward_forward()),
        ("circle", circle()),
    ] {
        let (mut est_sum, mut gnss_sum, mut wins) = (0.0, 0.0, 0);
        for seed in 1..=10 {
            let out = simulate(&sc, seed).unwrap();
            let (p, g) = (
                pos_rmse(&run(&CascadeParams::default(), &out), &out),
                gnss_rmse(&out),
            );
            est_sum += p;
            gnss_sum += g;
            wins += usize::from(p < g);
        }
        println!(
            "{name}: cascade pos_rmse {:.3} m, gnss_rmse {:.3} m, wins {wins}/10",
            est_sum / 10.0,
            gnss_sum / 10.0
        );
        assert!(est_sum < gnss_sum, "{name}");
        assert!(wins >= 9, "{name}: {wins}");
    }
}

#[test]
fn same_input_same_bits() {
    let out = simulate(&circle(), 5).unwrap();
    let bits = || -> Vec<Vec<u64>> {
        run(&CascadeParams::default(), &out)
            .iter_diagnosed()
            .map(|(e, d)| numbers(e, d).iter().map(|x| x.to_bits()).collect())
            .collect()
    };
    let (a, b) = (bits(), bits());
    assert_eq!(a, b);
}

/// The first estimate comes at the first IMU sample at or after the first fix
/// and is the initial state (SPEC §3.8).
#[test]
fn initialises_at_first_imu_sample_at_or_after_first_fix() {
    let mut out = simulate(&straight(), 2).unwrap();
    out.gnss.retain(|f| f.t_s >= 2.0);
    out.gnss.iter_mut().for_each(|f| f.t_s += 0.01); // 2.01 s: between samples
    let est = run(&CascadeParams::default(), &out);
    let first = &est[0];
    assert_eq!(first.t_s, 2.05);
    let imu = out.imu.iter().find(|s| s.t_s == 2.05).unwrap();
    assert_eq!((first.x_m, first.y_m), (out.gnss[0].x_m, out.gnss[0].y_m));
    assert_eq!(first.psi_rad, imu.psi_rad);
    assert_eq!((first.u_mps, first.v_mps, first.r_radps), (0.0, 0.0, 0.0));
    assert!(first.fresh_gnss);
    let sd = SensorNoise::default();
    assert_eq!(first.pos_cov[0][0], sd.gnss_sigma_m.powi(2));
    assert_eq!(first.vel_cov[0][0], 1.0);
    assert_eq!(first.psi_var, sd.heading_sigma_rad.powi(2));
    // One estimate per IMU sample from there on.
    assert_eq!(est.len(), out.imu.iter().filter(|s| s.t_s >= 2.05).count());
}

/// Fixes 13 ms after the IMU grid and jittered IMU spacing: every fix is
/// fresh at the next sample, the gain follows the fix's age, the run stays
/// finite and still beats raw GNSS.
#[test]
fn real_timestamps_fix_between_samples_and_irregular_dt() {
    let mut out = simulate(&straight(), 4).unwrap();
    let truth_t: Vec<f64> = out.imu.iter().map(|s| s.t_s).collect();
    out.gnss.iter_mut().for_each(|f| f.t_s += 0.013);
    for (k, s) in out.imu.iter_mut().enumerate() {
        s.t_s += [0.0, 0.004, -0.003, 0.002][k % 4]; // monotonic, uneven dt
    }
    let rows = run(&CascadeParams::default(), &out);
    let profile = GainProfile::sliding_default();
    let mut last_fix_t = f64::NAN;
    for (e, d) in rows.diagnosed() {
        assert!(
            numbers(e, Some(d))
                .iter()
                .filter(|x| !x.is_nan())
                .all(|x| x.is_finite()),
            "t {}",
            e.t_s
        );
        let latest = out.gnss.iter().rfind(|f| f.t_s <= e.t_s).unwrap();
        if e.fresh_gnss {
            assert!(
                last_fix_t.is_nan() || latest.t_s > last_fix_t,
                "fresh only once per fix"
            );
            last_fix_t = latest.t_s;
            assert_eq!(d.gain_gnss, 10.0, "G(0) = G_max");
        } else {
            assert_eq!(latest.t_s, last_fix_t);
            let want = profile.gain(e.t_s - latest.t_s, 1.0, false);
            assert_eq!(d.gain_gnss, want, "t {}", e.t_s);
        }
    }
    // The fix at 60.013 s comes after the last sample (60.0 s): never used.
    let t_end = out.imu.last().unwrap().t_s;
    assert_eq!(
        rows.iter().filter(|e| e.fresh_gnss).count(),
        out.gnss.iter().filter(|f| f.t_s <= t_end).count()
    );
    // Score against the truth of the sample times the data was simulated at.
    let mut se = 0.0;
    for e in &rows {
        let k = out.imu.iter().position(|s| s.t_s == e.t_s).unwrap();
        let t = out.truth_at(truth_t[k]).unwrap();
        se += (e.x_m - t.x_m).powi(2) + (e.y_m - t.y_m).powi(2);
    }
    assert!((se / rows.len() as f64).sqrt() < gnss_rmse_shifted(&out, 0.013));
}

fn gnss_rmse_shifted(out: &SimOutput, shift_s: f64) -> f64 {
    let s: f64 = out
        .gnss
        .iter()
        .map(|f| {
            let t = out.truth_at(f.t_s - shift_s).unwrap();
            (f.x_m - t.x_m).powi(2) + (f.y_m - t.y_m).powi(2)
        })
        .sum();
    (s / out.gnss.len() as f64).sqrt()
}

/// No AHRS: every heading NaN. The heading row is skipped, everything stays
/// finite, the heading follows the gyro (truth is 0 on the straight line).
#[test]
fn nan_heading_skips_the_row() {
    let mut out = simulate(&straight(), 6).unwrap();
    out.imu.iter_mut().for_each(|s| s.psi_rad = f64::NAN);
    let est = run(&CascadeParams::default(), &out);
    assert_eq!(est.len(), out.imu.len());
    for e in &est {
        assert!(
            e.psi_rad.is_finite() && e.x_m.is_finite() && e.u_mps.is_finite(),
            "t {}",
            e.t_s
        );
    }
    // Initial heading 0 with a uniform-heading variance (π²/3).
    assert_eq!(est[0].psi_rad, 0.0);
    assert!((est[0].psi_var - std::f64::consts::PI.powi(2) / 3.0).abs() < 1e-12);
    // Gyro-only heading: a random walk of 5 °/s noise over 20 Hz ≈ 0.0195 rad/√s·√60 s ≈ 0.15 rad (1σ).
    assert!(est.last().unwrap().psi_rad.abs() < 0.6);
    assert!(
        est.last().unwrap().psi_var > est[10].psi_var,
        "heading variance grows without AHRS"
    );
}

/// Synchronisation (thesis Figure 8): one iteration per fix.
#[test]
fn gnss_rate_iterates_only_on_fixes() {
    let out = simulate(&straight(), 8).unwrap();
    let p = CascadeParams {
        rate: IterationRate::Gnss,
        gnss_gain: GainProfile::none(),
        ..Default::default()
    };
    let est = run(&p, &out);
    assert_eq!(est.len(), out.gnss.len());
    assert!(est.iter().all(|e| e.fresh_gnss));
    for (e, f) in est.iter().zip(&out.gnss) {
        assert_eq!(e.t_s, f.t_s, "fixes and IMU samples share the grid");
    }
    assert!(pos_rmse(&est, &out) < gnss_rmse(&out));
}

/// G_max = ∞: rejected-region rows are dropped (gain ∞ reported), the fresh
/// fix enters at full weight, the output stays finite.
#[test]
fn infinite_g_max_drops_stale_rows() {
    let out = simulate(&straight(), 9).unwrap();
    let p = CascadeParams {
        gnss_gain: GainProfile {
            g_max: f64::INFINITY,
            ..GainProfile::sliding_default()
        },
        ..Default::default()
    };
    let est = run(&p, &out);
    let gain_at = |t: f64| {
        let (_, d) = est
            .diagnosed()
            .find(|(e, _)| (e.t_s - t).abs() < 1e-9)
            .unwrap();
        d.gain_gnss
    };
    assert_eq!(gain_at(10.0), 1.0);
    assert_eq!(gain_at(10.1), 1.0);
    assert_eq!(gain_at(10.5), f64::INFINITY);
    assert!(est
        .iter()
        .all(|e| e.x_m.is_finite() && e.u_mps.is_finite() && e.pos_cov[0][0].is_finite()));
}

#[test]
fn invalid_parameters_build_no_estimator() {
    let bad = CascadeParams {
        n: 0,
        ..Default::default()
    };
    let err = Cascade::new(bad.clone(), SensorNoise::default()).unwrap_err();
    assert!(matches!(&err, ParamError::OutOfRange { field, .. } if field == "n"));
    // The same error through the one configuration enum, checked once.
    let cfg = EstimatorConfig::Cascade(bad);
    assert_eq!(cfg.check(&SensorNoise::default()).unwrap_err(), err);
    assert!(cfg.try_build(&SensorNoise::default()).is_err());
    // A bad sensor description is refused for every estimator.
    let noise = SensorNoise {
        gnss_rate_hz: 0.0,
        ..SensorNoise::default()
    };
    for cfg in [
        EstimatorConfig::Cascade(CascadeParams::default()),
        EstimatorConfig::NaiveCa(Default::default()),
        EstimatorConfig::InsEkf(Default::default()),
        EstimatorConfig::InsRts(Default::default()),
    ] {
        let e = cfg.check(&noise).unwrap_err();
        assert!(
            matches!(&e, ParamError::OutOfRange { field, .. } if field == "noise.gnss_rate_hz"),
            "{}: {e}",
            cfg.name()
        );
    }
    let ok = EstimatorConfig::Cascade(CascadeParams::default())
        .check(&SensorNoise::default())
        .unwrap();
    assert_eq!(ok.build().name(), "cascade");
}
