//! Measures the cascade's improvement variants side by side with the
//! thesis-faithful default and the `ins-ekf` baseline (crate README,
//! "Variants").
//!
//! ```text
//! cargo run --release -p vdbench-estimator --example variants [SEEDS]
//! ```
//!
//! Seeds 2000–2000+SEEDS−1 (default 30; no test, sweep or tuning run uses
//! them) of the three thesis scenarios with the SPEC §2 defaults, the window
//! of `vel_ss_ratio` as in the scenario files (straight and circle 20–60 s,
//! forward_backward_forward 8–15 s). Every estimate from initialisation on is
//! scored against the truth at its time, as `vdbench-sweep`'s metrics do
//! (warm-up 0): pos/vel RMSE, mean NEES of the 2-D position and body
//! velocity (ideal 2), `vel_ss_ratio` = mean(û)/mean(u) over the window, and
//! the mean sway error mean(v̂ − v) over 20–60 s. The table prints the mean
//! over seeds (± the standard deviation of that mean).
// std math is fine in examples: only production code must give the same bits
// on every machine (issue 14, clippy.toml).
#![allow(clippy::disallowed_methods)]

use vdbench_estimator::cascade::{
    BodyFrame, Cascade, CascadeParams, Combination, HybridTwistVariance, PsiRef, TrapezoidFrame,
    VelocityGain,
};
use vdbench_estimator::driver::run_streams;
use vdbench_estimator::gain::GainProfile;
use vdbench_estimator::ins_ekf::{InsEkf, InsEkfParams};
use vdbench_estimator::{Estimate, Estimator, SensorNoise};
use vdbench_sim::{simulate, ForcingSegment, SimOutput, SimScenario, SimSettings};

/// A scenario with its `vel_ss_ratio` window \[s\].
struct Scenario {
    name: &'static str,
    sim: SimScenario,
    window_s: (f64, f64),
}

fn scenarios() -> Vec<Scenario> {
    let seg = |t0: f64, t1: f64, fx: f64, mz: f64| ForcingSegment {
        t_start_s: t0,
        t_end_s: t1,
        fx_n: fx,
        fy_n: 0.0,
        mz_nm: mz,
    };
    vec![
        Scenario {
            name: "straight",
            sim: SimScenario::default(),
            window_s: (20.0, 60.0),
        },
        Scenario {
            name: "forward_backward_forward",
            sim: SimScenario {
                forcing: vec![
                    seg(0.0, 15.0, 20.0, 0.0),
                    seg(15.0, 30.0, -20.0, 0.0),
                    seg(30.0, 45.0, 20.0, 0.0),
                ],
                sim: SimSettings {
                    duration_s: 45.0,
                    ..SimSettings::default()
                },
                ..SimScenario::default()
            },
            window_s: (8.0, 15.0),
        },
        Scenario {
            name: "circle",
            sim: SimScenario {
                forcing: vec![seg(0.0, 60.0, 20.0, 1.0)],
                ..SimScenario::default()
            },
            window_s: (20.0, 60.0),
        },
    ]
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
#[derive(Debug, Clone, Copy, Default)]
struct Scores {
    pos_rmse_m: f64,
    vel_rmse_mps: f64,
    nees_pos: f64,
    nees_vel: f64,
    vel_ss_ratio: f64,
    sway_bias_mps: f64,
}

const N_SCORES: usize = 6;

impl Scores {
    fn values(&self) -> [f64; N_SCORES] {
        [
            self.pos_rmse_m,
            self.vel_rmse_mps,
            self.nees_pos,
            self.nees_vel,
            self.vel_ss_ratio,
            self.sway_bias_mps,
        ]
    }
}

/// e ᵀ P⁻¹ e for a 2×2 covariance (as `vdbench-sweep`); `None` unless P is
/// positive definite.
fn nees2(e: [f64; 2], p: [[f64; 2]; 2]) -> Option<f64> {
    let [[a, b], [c, d]] = p;
    let det = a * d - b * c;
    if !(a > 0.0 && d > 0.0 && det > 0.0 && det.is_finite()) {
        return None;
    }
    Some((d * e[0] * e[0] - (b + c) * e[0] * e[1] + a * e[1] * e[1]) / det)
}

fn score(est: &mut dyn Estimator, out: &SimOutput, window_s: (f64, f64)) -> Scores {
    let t0 = out.imu.first().map_or(0.0, |s| s.t_s);
    let mut acc = [0.0f64; 10];
    let mut cnt = [0usize; 4];
    let mut on = |e: &Estimate| {
        let truth = out.truth_at(e.t_s).expect("estimates at sensor times");
        let ep = [e.x_m - truth.x_m, e.y_m - truth.y_m];
        let ev = [e.u_mps - truth.u_mps, e.v_mps - truth.v_mps];
        acc[0] += ep[0] * ep[0] + ep[1] * ep[1];
        acc[1] += ev[0] * ev[0] + ev[1] * ev[1];
        cnt[0] += 1;
        if let Some(q) = nees2(ep, e.pos_cov) {
            acc[2] += q;
            cnt[1] += 1;
        }
        if let Some(q) = nees2(ev, e.vel_cov) {
            acc[3] += q;
            cnt[2] += 1;
        }
        let t = e.t_s - t0;
        if window_s.0 <= t && t <= window_s.1 {
            acc[4] += e.u_mps;
            acc[5] += truth.u_mps;
        }
        if (20.0..=60.0).contains(&t) {
            acc[6] += ev[1];
            cnt[3] += 1;
        }
    };
    run_streams(est, &out.gnss, &out.imu, &mut on).expect("ordered streams");
    Scores {
        pos_rmse_m: (acc[0] / cnt[0] as f64).sqrt(),
        vel_rmse_mps: (acc[1] / cnt[0] as f64).sqrt(),
        nees_pos: acc[2] / cnt[1] as f64,
        nees_vel: acc[3] / cnt[2] as f64,
        vel_ss_ratio: acc[4] / acc[5],
        sway_bias_mps: acc[6] / cnt[3] as f64,
    }
}

fn main() {
    let n_seeds: u64 = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(30);
    let noise = SensorNoise::default();
    let rows = variants();
    println!(
        "seeds 2000–{}, mean over seeds (± std. error of the mean)\n",
        2000 + n_seeds - 1
    );
    for sc in scenarios() {
        let data: Vec<SimOutput> = (2000..2000 + n_seeds)
            .map(|seed| simulate(&sc.sim, seed).expect("valid scenario"))
            .collect();
        println!("### {}\n", sc.name);
        println!(
            "| estimator | pos RMSE [m] | vel RMSE [m/s] | NEES pos | NEES vel | vel_ss_ratio | mean sway err 20–60 s [m/s] |"
        );
        println!("|---|---|---|---|---|---|---|");
        for (label, params) in &rows {
            let runs: Vec<[f64; N_SCORES]> = data
                .iter()
                .map(|out| {
                    let mut est: Box<dyn Estimator> = match params {
                        Some(p) => Box::new(
                            Cascade::new(p.clone(), noise).expect("valid variant parameters"),
                        ),
                        None => Box::new(
                            InsEkf::new(InsEkfParams::default(), noise).expect("valid parameters"),
                        ),
                    };
                    score(est.as_mut(), out, sc.window_s).values()
                })
                .collect();
            let n = runs.len() as f64;
            let mut cells = Vec::new();
            for k in 0..N_SCORES {
                let mean = runs.iter().map(|r| r[k]).sum::<f64>() / n;
                let var = runs.iter().map(|r| (r[k] - mean).powi(2)).sum::<f64>() / (n - 1.0);
                let sem = (var / n).sqrt();
                cells.push(format!("{mean:.3} ± {sem:.3}"));
            }
            println!("| {label} | {} |", cells.join(" | "));
        }
        println!();
    }
}
