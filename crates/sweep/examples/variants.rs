//! Measures the cascade's improvement variants side by side with the
//! thesis-faithful default and the `ins-ekf` baseline (estimator crate
//! README, "Variants"), with the metrics of `vdbench run` (this crate's
//! `score_streams`, warm-up 0, so every estimate from initialisation on is
//! scored).
//!
//! ```text
//! cargo run --release -p vdbench-sweep --example variants [SEEDS]
//! ```
//!
//! Seeds 2000–2000+SEEDS−1 (default 30; no test, sweep or tuning run uses
//! them) of the three thesis scenarios (`vdbench_sim::presets`, the SPEC §2
//! defaults), the window of `vel_ss_ratio` as in the scenario files
//! (straight and circle 20–60 s, forward_backward_forward 8–15 s). Columns:
//! pos/vel RMSE, the mean NEES of the 2-D position and body velocity (ideal
//! 2), `vel_ss_ratio` = mean(û)/mean(u) over the window, and the mean sway
//! error mean(v̂ − v) over 20–60 s (the one number not in metrics.json). The
//! table prints the mean over seeds (± the standard error of that mean).

use vdbench_estimator::cascade::{
    BodyFrame, CascadeParams, Combination, HybridTwistVariance, PsiRef, TrapezoidFrame,
    VelocityGain,
};
use vdbench_estimator::gain::GainProfile;
use vdbench_estimator::ins_ekf::InsEkfParams;
use vdbench_estimator::{EstimatorConfig, SensorNoise};
use vdbench_sim::{presets, simulate, SimOutput};
use vdbench_sweep::metrics::MetricsConfig;
use vdbench_sweep::pipeline::{noise_of, score_streams_with_traces, TruthCursor};
use vdbench_sweep::stats::Summary;

/// The `vel_ss_ratio` window of a thesis scenario \[s\] (its scenario file's).
fn window_s(name: &str) -> (f64, f64) {
    match name {
        "forward_backward_forward" => (8.0, 15.0),
        _ => (20.0, 60.0),
    }
}

/// The rows of the table: a label and how to build the estimator (`None`:
/// the `ins-ekf` baseline).
fn variants() -> Vec<(&'static str, Option<CascadeParams>)> {
    let d = CascadeParams::default;
    let rotating = || CascadeParams {
        body_frame: BodyFrame::Rotating,
        trapezoid_frame: TrapezoidFrame::Rotating,
        ..d()
    };
    let limited = GainProfile {
        g_max: f64::INFINITY,
        ..GainProfile::binary_default()
    };
    vec![
        ("faithful default", Some(d())),
        (
            "body_frame = rotating",
            Some(CascadeParams {
                body_frame: BodyFrame::Rotating,
                ..d()
            }),
        ),
        ("body_frame, trapezoid_frame = rotating", Some(rotating())),
        (
            "  + psi_ref = midpoint",
            Some(CascadeParams {
                psi_ref: PsiRef::Midpoint,
                ..rotating()
            }),
        ),
        (
            "combination = inverse_variance (eqs 41–42)",
            Some(CascadeParams {
                combination: Combination::InverseVariance,
                ..d()
            }),
        ),
        (
            "velocity_gain = fresh_only",
            Some(CascadeParams {
                velocity_gain: VelocityGain::FreshOnly,
                ..d()
            }),
        ),
        (
            "  + hybrid_twist_variance = body_posterior",
            Some(CascadeParams {
                velocity_gain: VelocityGain::FreshOnly,
                hybrid_twist_variance: HybridTwistVariance::BodyPosterior,
                ..d()
            }),
        ),
        (
            "  + hybrid_twist_variance = body_posterior_per_fix",
            Some(CascadeParams {
                velocity_gain: VelocityGain::FreshOnly,
                hybrid_twist_variance: HybridTwistVariance::BodyPosteriorPerFix,
                ..d()
            }),
        ),
        (
            "velocity_gain = fresh_then_trapezoid (+ per_fix)",
            Some(CascadeParams {
                velocity_gain: VelocityGain::FreshThenTrapezoid,
                hybrid_twist_variance: HybridTwistVariance::BodyPosteriorPerFix,
                ..d()
            }),
        ),
        (
            "velocity_gain = never (+ per_fix)",
            Some(CascadeParams {
                velocity_gain: VelocityGain::Never,
                hybrid_twist_variance: HybridTwistVariance::BodyPosteriorPerFix,
                ..d()
            }),
        ),
        (
            "gnss_gain = binary, g_max = inf",
            Some(CascadeParams {
                gnss_gain: limited,
                ..d()
            }),
        ),
        ("improved preset", Some(CascadeParams::improved())),
        (
            "  preset, gnss_gain = thesis sliding",
            Some(CascadeParams {
                gnss_gain: GainProfile::sliding_default(),
                ..CascadeParams::improved()
            }),
        ),
        (
            "  preset, velocity_gain = never",
            Some(CascadeParams {
                velocity_gain: VelocityGain::Never,
                ..CascadeParams::improved()
            }),
        ),
        ("ins-ekf", None),
    ]
}

/// Per-run scores.
/// Mean sway error mean(v̂ − v) over 20–60 s of one run \[m/s\].
fn sway_bias_mps(out: &SimOutput, estimates: &[vdbench_estimator::Estimate]) -> f64 {
    let t0 = out.imu.first().map_or(0.0, |s| s.t_s);
    let mut truth = TruthCursor::new(&out.truth);
    let (mut sum, mut n) = (0.0, 0usize);
    for e in estimates {
        let t = e.t_s - t0;
        if (20.0..=60.0).contains(&t) {
            if let Some(tr) = truth.at(e.t_s) {
                sum += e.v_mps - tr.v_mps;
                n += 1;
            }
        }
    }
    sum / n as f64
}

fn main() {
    let n_seeds: u64 = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(30);
    let rows = variants();
    println!(
        "seeds 2000–{}, mean over seeds (± std. error of the mean)\n",
        2000 + n_seeds - 1
    );
    for (name, scenario) in presets::thesis_scenarios() {
        let noise: SensorNoise = noise_of(&scenario);
        let metrics_cfg = MetricsConfig {
            warmup_s: 0.0,
            steady_state_window_s: Some(window_s(name)),
        };
        let data: Vec<SimOutput> = (2000..2000 + n_seeds)
            .map(|seed| simulate(&scenario, seed).expect("valid scenario"))
            .collect();
        println!("### {name}\n");
        println!(
            "| estimator | pos RMSE [m] | vel RMSE [m/s] | NEES pos | NEES vel | vel_ss_ratio | mean sway err 20–60 s [m/s] |"
        );
        println!("|---|---|---|---|---|---|---|");
        for (label, params) in &rows {
            let config = match params {
                Some(p) => EstimatorConfig::Cascade(p.clone()),
                None => EstimatorConfig::InsEkf(InsEkfParams::default()),
            };
            let mut columns: [Vec<f64>; 6] = Default::default();
            for out in &data {
                let (result, traces) = score_streams_with_traces(
                    &out.truth,
                    &out.gnss,
                    &out.imu,
                    std::slice::from_ref(&config),
                    &noise,
                    &metrics_cfg,
                )
                .expect("valid variant parameters and ordered streams");
                let m = &result.per_estimator[0].1;
                let sway = sway_bias_mps(out, &traces[0].1);
                let values = [
                    m.pos_rmse_m,
                    m.vel_rmse_mps,
                    m.nees_pos,
                    m.nees_vel,
                    m.vel_ss_ratio,
                    sway,
                ];
                for (c, v) in columns.iter_mut().zip(values) {
                    c.push(v);
                }
            }
            let cells: Vec<String> = columns
                .iter()
                .map(|c| {
                    let s = Summary::from_slice(c);
                    format!("{:.3} ± {:.3}", s.mean, s.std / (s.n as f64).sqrt())
                })
                .collect();
            println!("| {label} | {} |", cells.join(" | "));
        }
        println!();
    }
}
