//! The cascade's improvement variants on simulated streams (crate README,
//! "Variants"): the rotating-frame model removes the circle's sway bias, the
//! preset beats the faithful default, the Kalman paths still agree once the
//! axes couple, two exact identities between variants, and the default path
//! never touches the coupled machinery.
//!
//! Seeds 1–10, as `cascade_sim.rs` (2000+ are the README table's, 1000–1019
//! the Q tuning's).

mod common;

use common::{on_every_path, run, state_numbers};
use vdbench_estimator::cascade::{
    BodyFrame, CascadeParams, Combination, HybridTwistVariance, PsiRef, TrapezoidFrame,
    VelocityGain,
};
use vdbench_estimator::gain::GainProfile;
use vdbench_estimator::Estimate;
use vdbench_sim::{simulate, SimOutput, SimScenario};

const SEEDS: std::ops::RangeInclusive<u64> = 1..=10;

use vdbench_sim::presets::{circle, thesis_scenarios as scenarios};

/// Mean sway error mean(v̂ − v) over 20–60 s (the steady turn).
fn mean_sway_error(est: &[Estimate], out: &SimOutput) -> f64 {
    let (mut s, mut n) = (0.0, 0usize);
    for e in est.iter().filter(|e| (20.0..=60.0).contains(&e.t_s)) {
        s += e.v_mps - out.truth_at(e.t_s).expect("truth at sensor times").v_mps;
        n += 1;
    }
    s / n as f64
}

/// Body-velocity RMSE and mean velocity NEES over the whole run.
fn vel_scores(est: &[Estimate], out: &SimOutput) -> (f64, f64) {
    let (mut se, mut nees, mut n) = (0.0, 0.0, 0usize);
    for e in est {
        let t = out.truth_at(e.t_s).expect("truth at sensor times");
        let (du, dv) = (e.u_mps - t.u_mps, e.v_mps - t.v_mps);
        se += du * du + dv * dv;
        let [[a, b], [c, d]] = e.vel_cov;
        let det = a * d - b * c;
        nees += (d * du * du - (b + c) * du * dv + a * dv * dv) / det;
        n += 1;
    }
    ((se / n as f64).sqrt(), nees / n as f64)
}

fn mean(xs: impl Iterator<Item = f64>) -> f64 {
    let v: Vec<f64> = xs.collect();
    v.iter().sum::<f64>() / v.len() as f64
}

/// Eq 12 integrates the accelerometer's centripetal term r·u ≈ 0.2·2 =
/// 0.4 m/s² into the sway; with v̇ = a_y − r u the term cancels. What remains
/// with ψ_ref at the previous fix is the chord tilt: a turn at r = 0.2 rad/s
/// over T = 1 s moves along ψ_prev + rT/2, so each body-frame increment
/// carries a sway of U·sin(rT/2) ≈ 2·sin(0.1) ≈ 0.2 m/s, which the estimate
/// cannot exceed; the midpoint heading removes that too, leaving noise
/// (the 10-seed mean has a standard error of about 0.04 m/s). Bounds:
/// faithful > 1.0, rotating < 0.3 (0.2 + 2.5 standard errors), rotating with
/// the midpoint |·| < 0.15.
#[test]
fn rotating_frame_removes_the_circle_sway_bias() {
    let rotating = CascadeParams {
        body_frame: BodyFrame::Rotating,
        trapezoid_frame: TrapezoidFrame::Rotating,
        ..CascadeParams::default()
    };
    let midpoint = CascadeParams {
        psi_ref: PsiRef::Midpoint,
        ..rotating.clone()
    };
    let data: Vec<SimOutput> = SEEDS.map(|s| simulate(&circle(), s).unwrap()).collect();
    let bias = |p: &CascadeParams| mean(data.iter().map(|out| mean_sway_error(&run(p, out), out)));
    let (faithful, rot, mid) = (
        bias(&CascadeParams::default()),
        bias(&rotating),
        bias(&midpoint),
    );
    eprintln!("circle mean sway error: faithful {faithful:.3}, rotating {rot:.3}, + midpoint {mid:.3} m/s");
    assert!(faithful > 1.0, "faithful sway bias {faithful}");
    assert!(rot.abs() < 0.3, "rotating-frame sway bias {rot}");
    assert!(mid.abs() < 0.15, "rotating + midpoint sway bias {mid}");
}

/// The preset uses every sample once and the rotating frame: on every
/// thesis scenario its velocity RMSE is at least 15 % lower than the
/// faithful default's and its velocity NEES (2 dof, ideal 2) below 4, where
/// the faithful default's is above 5 (overconfident: the held samples count
/// four times).
#[test]
fn improved_preset_beats_the_faithful_default() {
    for (name, sc) in scenarios() {
        let data: Vec<SimOutput> = SEEDS.map(|s| simulate(&sc, s).unwrap()).collect();
        let score = |p: &CascadeParams| {
            let s: Vec<(f64, f64)> = data.iter().map(|o| vel_scores(&run(p, o), o)).collect();
            (mean(s.iter().map(|x| x.0)), mean(s.iter().map(|x| x.1)))
        };
        let (f_rmse, f_nees) = score(&CascadeParams::default());
        let (i_rmse, i_nees) = score(&CascadeParams::improved());
        eprintln!(
            "{name}: vel RMSE faithful {f_rmse:.3} improved {i_rmse:.3}; NEES {f_nees:.2} vs {i_nees:.2}"
        );
        assert!(i_rmse < 0.85 * f_rmse, "{name}: {i_rmse} vs {f_rmse}");
        assert!(i_nees < 4.0, "{name}: improved NEES {i_nees}");
        assert!(f_nees > 5.0, "{name}: faithful NEES {f_nees}");
    }
}

/// Once the rotating frame couples the axes, every path runs on the full
/// 9×9 covariance; they still agree to 1e-9 over whole runs.
#[test]
fn coupled_paths_agree_to_1e9() {
    let mut worst: f64 = 0.0;
    for (_, sc) in scenarios() {
        let out = simulate(&sc, 3).unwrap();
        let runs = on_every_path(&CascadeParams::improved(), &out);
        for other in &runs[1..] {
            assert_eq!(other.len(), runs[0].len());
            for (a, b) in runs[0].iter().zip(other) {
                for (x, y) in state_numbers(a).iter().zip(state_numbers(b)) {
                    worst = worst.max((x - y).abs() / x.abs().max(1.0));
                }
            }
        }
        // The coupling is real: the velocity covariance has off-diagonals.
        assert!(runs[2].iter().any(|e| e.vel_cov[0][1] != 0.0));
    }
    assert!(worst < 1e-9, "largest difference {worst}");
}

/// Under update limiting (binary profile, G_max = ∞) the thesis rule gives
/// var_fd = ∞ on every held iteration and 2σ²/span² on the fresh one: exactly
/// `FreshOnly` (the held rows are skipped either way, ∞ or NaN): the states
/// agree bit for bit. With the inverse-variance rule the held iterations get
/// v_tr alone, which is `FreshThenTrapezoid` up to rounding (the rule forms
/// (v_tr·w)·(1/w), one ulp off v_tr): agreement to 1e-12.
#[test]
fn fresh_only_is_the_thesis_rule_under_update_limiting() {
    let limited = GainProfile {
        g_max: f64::INFINITY,
        ..GainProfile::binary_default()
    };
    let out = simulate(&circle(), 4).unwrap();
    for (combination, gain) in [
        (Combination::Mean, VelocityGain::FreshOnly),
        (
            Combination::InverseVariance,
            VelocityGain::FreshThenTrapezoid,
        ),
    ] {
        let base = CascadeParams {
            gnss_gain: limited,
            combination,
            ..CascadeParams::default()
        };
        let a = run(&base, &out);
        let b = run(
            &CascadeParams {
                velocity_gain: gain,
                ..base.clone()
            },
            &out,
        );
        assert_eq!(a.len(), b.len());
        for (x, y) in a.iter().zip(&b) {
            for (p, q) in state_numbers(x).iter().zip(state_numbers(y)) {
                if combination == Combination::Mean {
                    assert_eq!(p.to_bits(), q.to_bits(), "t = {}", x.t_s);
                } else {
                    let rel = (p - q).abs() / p.abs().max(1.0);
                    assert!(rel < 1e-12, "t = {}: {p} vs {q}", x.t_s);
                }
            }
        }
    }
}

/// The defaults never couple the axes (the cross-axis covariance stays an
/// exact +0.0, as before the variants existed), and the thesis values of
/// the new fields are the defaults. (The bit-for-bit comparison of the
/// default path against the code before the variants is in the README.)
#[test]
fn defaults_stay_decoupled() {
    let explicit = CascadeParams {
        body_frame: BodyFrame::Thesis,
        velocity_gain: VelocityGain::SameAsGnss,
        hybrid_twist_variance: HybridTwistVariance::PseudoMeasurement,
        ..CascadeParams::default()
    };
    assert_eq!(explicit, CascadeParams::default());
    for (_, sc) in scenarios() {
        let out = simulate(&sc, 5).unwrap();
        for e in &run(&CascadeParams::default(), &out) {
            assert_eq!(e.vel_cov[0][1].to_bits(), 0f64.to_bits());
            assert_eq!(e.vel_cov[1][0].to_bits(), 0f64.to_bits());
        }
    }
}

/// `Never` has no velocity pseudo-measurement at any iteration, and the
/// filter still runs finite (velocity from the b rows and the accelerometer).
#[test]
fn never_has_no_pseudo_measurement() {
    let out = simulate(&SimScenario::default(), 6).unwrap();
    let est = run(
        &CascadeParams {
            velocity_gain: VelocityGain::Never,
            hybrid_twist_variance: HybridTwistVariance::BodyPosteriorPerFix,
            ..CascadeParams::default()
        },
        &out,
    );
    assert!(est.len() > 1000);
    assert_eq!(est.diagnostics.len(), est.len(), "cascade diagnostics");
    for (e, d) in est.diagnosed() {
        assert!(d.z_v_mps.iter().all(|z| z.is_nan()) && d.var_v.is_nan());
        assert!(e.u_mps.is_finite() && e.x_m.is_finite() && e.vel_cov[0][0] > 0.0);
    }
    let (rmse, _) = vel_scores(&est, &out);
    assert!(rmse < 1.0, "velocity RMSE without v_fd {rmse}");
}
