//! Chooses the cascade's process-noise defaults (crate README, "Choosing Q").
//!
//! ```text
//! cargo run --release -p vdbench-estimator --example tune_q
//! ```
//!
//! Procedure (held-back seeds 1000–1019, never used by tests or sweeps; the
//! three thesis scenarios with SPEC §2 defaults; every estimate from
//! initialisation on is scored):
//!
//! 1. Linear axes (x, y share one value by symmetry): a grid over both body-Q
//!    forms — white jerk q, and per-state diagonal densities (q_pos, q_vel,
//!    q_acc) — scored by the mean over the 60 runs of the body-frame velocity
//!    RMSE. The minimum picks the form and its linear values.
//! 2. Heading axis, in the chosen form: the same grid. The linear and heading
//!    axes are decoupled in the body filter, so velocity does not depend on
//!    this choice, and the heading RMSE falls monotonically towards zero
//!    process noise on these scenarios; the value whose mean heading NEES is
//!    closest to 1 (consistency) is taken.
//! 3. Hybrid position density, scored by the mean map-position RMSE: the
//!    largest density within 0.1 % of the best RMSE.
//!
//! It ends by timing one cascade iteration on each update path.
// std math is fine in examples: only production code must give the same bits
// on every machine (issue 14, clippy.toml).
#![allow(clippy::disallowed_methods)]

use std::time::Instant;
use vdbench_estimator::cascade::{
    BodyProcessNoise, Cascade, CascadeParams, HybridProcessNoise, UpdatePath,
};
use vdbench_estimator::driver::run_streams;
use vdbench_estimator::{Estimator, SensorNoise};
use vdbench_sim::{simulate, SimOutput, SimScenario};
use vdbench_types::wrap_angle;

/// The three thesis scenarios (SPEC §7). forward_backward_forward runs 45 s:
/// the forcing ends at 45 s and the thesis describes no coasting after it.
fn scenarios() -> Vec<(&'static str, SimScenario)> {
    vdbench_sim::presets::thesis_scenarios().into()
}

#[derive(Debug, Clone, Copy, Default)]
struct Scores {
    vel_rmse_mps: f64,
    pos_rmse_m: f64,
    heading_rmse_deg: f64,
    yaw_rate_rmse_dps: f64,
    nees_heading: f64,
}

fn score(params: &CascadeParams, out: &SimOutput, noise: SensorNoise) -> Scores {
    let mut est = Cascade::new(params.clone(), noise).expect("grid parameters are valid");
    let (mut n, mut sv, mut sp, mut sh, mut sr, mut nh) = (0usize, 0.0, 0.0, 0.0, 0.0, 0.0);
    run_streams(&mut est, &out.gnss, &out.imu, &mut |e| {
        let Some(t) = out.truth_at(e.t_s) else { return };
        n += 1;
        sv += (e.u_mps - t.u_mps).powi(2) + (e.v_mps - t.v_mps).powi(2);
        sp += (e.x_m - t.x_m).powi(2) + (e.y_m - t.y_m).powi(2);
        sh += wrap_angle(e.psi_rad - t.psi_rad).powi(2);
        sr += (e.r_radps - t.r_radps).powi(2);
        nh += wrap_angle(e.psi_rad - t.psi_rad).powi(2) / e.psi_var;
    })
    .expect("simulated streams are ordered");
    let n = n as f64;
    Scores {
        vel_rmse_mps: (sv / n).sqrt(),
        pos_rmse_m: (sp / n).sqrt(),
        heading_rmse_deg: (sh / n).sqrt().to_degrees(),
        yaw_rate_rmse_dps: (sr / n).sqrt().to_degrees(),
        nees_heading: nh / n,
    }
}

/// Mean scores over every (scenario, seed) data set.
fn mean_scores(params: &CascadeParams, data: &[SimOutput], noise: SensorNoise) -> Scores {
    let mut m = Scores::default();
    for out in data {
        let s = score(params, out, noise);
        m.vel_rmse_mps += s.vel_rmse_mps;
        m.pos_rmse_m += s.pos_rmse_m;
        m.heading_rmse_deg += s.heading_rmse_deg;
        m.yaw_rate_rmse_dps += s.yaw_rate_rmse_dps;
        m.nees_heading += s.nees_heading;
    }
    let k = data.len() as f64;
    Scores {
        vel_rmse_mps: m.vel_rmse_mps / k,
        pos_rmse_m: m.pos_rmse_m / k,
        heading_rmse_deg: m.heading_rmse_deg / k,
        yaw_rate_rmse_dps: m.yaw_rate_rmse_dps / k,
        nees_heading: m.nees_heading / k,
    }
}

/// [`mean_scores`] of `base` with its body Q replaced by `body_q`.
fn mean_scores_with_body_q(
    base: &CascadeParams,
    body_q: BodyProcessNoise,
    data: &[SimOutput],
    noise: SensorNoise,
) -> Scores {
    let params = CascadeParams {
        body_q,
        ..base.clone()
    };
    mean_scores(&params, data, noise)
}

const JERK_GRID: [f64; 17] = [
    1e-7, 1e-6, 1e-5, 3e-5, 1e-4, 3e-4, 1e-3, 3e-3, 1e-2, 3e-2, 0.1, 0.3, 1.0, 3.0, 10.0, 30.0,
    100.0,
];
const DIAG_POS: [f64; 3] = [0.0, 1e-2, 1e-1];
const DIAG_VEL: [f64; 5] = [1e-4, 1e-3, 1e-2, 1e-1, 1.0];
const DIAG_ACC: [f64; 5] = [1e-2, 1e-1, 1.0, 10.0, 100.0];

/// Per-axis values of a body-Q candidate: white jerk q, or diagonal (pos, rate, acc).
#[derive(Debug, Clone, Copy, PartialEq)]
enum Axis {
    Jerk(f64),
    Diag([f64; 3]),
}

fn body_q(linear: Axis, heading: Axis) -> Option<BodyProcessNoise> {
    match (linear, heading) {
        (Axis::Jerk(l), Axis::Jerk(h)) => Some(BodyProcessNoise::WhiteJerk {
            jerk_psd: [l, l, h],
        }),
        (Axis::Diag(l), Axis::Diag(h)) => Some(BodyProcessNoise::Diagonal {
            density: [l[0], l[0], h[0], l[1], l[1], h[1], l[2], l[2], h[2]],
        }),
        _ => None,
    }
}

fn grid() -> Vec<Axis> {
    let mut g: Vec<Axis> = JERK_GRID.iter().map(|&q| Axis::Jerk(q)).collect();
    for p in DIAG_POS {
        for v in DIAG_VEL {
            for a in DIAG_ACC {
                g.push(Axis::Diag([p, v, a]));
            }
        }
    }
    g
}

/// A heading-axis placeholder of the same form while the linear axes are tuned.
fn same_form(a: Axis) -> Axis {
    match a {
        Axis::Jerk(_) => Axis::Jerk(1.0),
        Axis::Diag(_) => Axis::Diag([0.0, 1e-2, 1.0]),
    }
}

/// Stage 1 of the tuning: the linear axes (x, y) of the body Q.
fn stage_linear(base: &CascadeParams, data: &[SimOutput], noise: SensorNoise) -> Axis {
    // Stage 1: linear axes by velocity RMSE.
    println!("stage 1: linear axes (x, y), mean vel_rmse_mps");
    let mut best_lin: Option<(Axis, f64)> = None;
    for cand in grid() {
        let q = body_q(cand, same_form(cand)).expect("same form");
        let s = mean_scores_with_body_q(base, q, data, noise);
        println!(
            "  {cand:?}: vel {:.4}  pos {:.4}",
            s.vel_rmse_mps, s.pos_rmse_m
        );
        if best_lin.is_none_or(|(_, v)| s.vel_rmse_mps < v) {
            best_lin = Some((cand, s.vel_rmse_mps));
        }
    }
    let (lin, lin_vel) = best_lin.expect("non-empty grid");
    println!("=> linear: {lin:?} (vel_rmse {lin_vel:.4})\n");
    lin
}

/// Stage 2: the heading axis, for the chosen linear axes; returns the body Q.
fn stage_heading(
    base: &CascadeParams,
    data: &[SimOutput],
    noise: SensorNoise,
    lin: Axis,
) -> BodyProcessNoise {
    // Stage 2: heading axis, same form. The heading RMSE falls monotonically
    // as the yaw process noise goes to zero on these scenarios (one yaw
    // transient in three runs), so it cannot choose; consistency can: take the
    // value whose mean heading NEES is closest to its dof, 1 (|ln NEES| least).
    println!("stage 2: heading axis, mean heading NEES (closest to 1 wins)");
    let mut best_h: Option<(Axis, f64)> = None;
    for cand in grid().into_iter().filter(|c| body_q(lin, *c).is_some()) {
        let q = body_q(lin, cand).expect("same form");
        let s = mean_scores_with_body_q(base, q, data, noise);
        println!(
            "  {cand:?}: nees {:.3}  heading {:.4} deg  yaw rate {:.4} dps  pos {:.4}  vel {:.4}",
            s.nees_heading, s.heading_rmse_deg, s.yaw_rate_rmse_dps, s.pos_rmse_m, s.vel_rmse_mps
        );
        let miss = s.nees_heading.ln().abs();
        if best_h.is_none_or(|(_, m)| miss < m) {
            best_h = Some((cand, miss));
        }
    }
    let (head, _) = best_h.expect("non-empty grid");
    let chosen_q = body_q(lin, head).expect("same form");
    println!("=> heading: {head:?}\n=> body_q = {chosen_q:?}\n");
    chosen_q
}

/// Stage 3: the hybrid filter's position density, for the chosen body Q.
fn stage_hybrid(
    base: &CascadeParams,
    data: &[SimOutput],
    noise: SensorNoise,
    chosen_q: BodyProcessNoise,
) -> f64 {
    // Stage 3: hybrid position density by position RMSE. The curve is flat
    // towards zero, so take the largest density within 0.1 % of the best
    // RMSE (some process noise for motion the model misses, at no cost here).
    println!("stage 3: hybrid position density, mean pos_rmse_m");
    let mut table = Vec::new();
    for qp in [0.0, 1e-6, 1e-5, 1e-4, 1e-3, 1e-2, 1e-1, 1.0] {
        let hq = HybridProcessNoise {
            density: [qp, qp, 1e6, 1e6, 1e6, 1e6],
        };
        let s = mean_scores(
            &CascadeParams {
                body_q: chosen_q,
                hybrid_q: hq,
                ..base.clone()
            },
            data,
            noise,
        );
        println!(
            "  {qp:e}: pos {:.5}  vel {:.4}",
            s.pos_rmse_m, s.vel_rmse_mps
        );
        table.push((qp, s.pos_rmse_m));
    }
    let best_pos = table.iter().map(|t| t.1).fold(f64::INFINITY, f64::min);
    let (qp, pos) = *table
        .iter()
        .rfind(|t| t.1 <= best_pos * 1.001)
        .expect("non-empty grid");
    println!("=> hybrid position density {qp:e} (pos_rmse {pos:.5} m, best {best_pos:.5} m)\n");
    qp
}

/// Nanoseconds per iteration of each update path on one data set.
fn timing(tuned: &CascadeParams, out: &SimOutput, noise: SensorNoise) {
    // Timing: one iteration per IMU sample on each path, the first data set
    // replayed; the fastest of 10 passes of 20 runs (a shared machine's load
    // only ever adds time).
    for path in UpdatePath::ALL {
        let p = CascadeParams {
            update_path: path,
            ..tuned.clone()
        };
        let mut best_ns = f64::INFINITY;
        let mut checksum = 0.0;
        for _ in 0..10 {
            let mut iterations = 0usize;
            let start = Instant::now();
            for _ in 0..20 {
                let mut est = Cascade::new(p.clone(), noise).expect("valid parameters");
                let mut g = 0;
                for s in &out.imu {
                    while g < out.gnss.len() && out.gnss[g].t_s <= s.t_s {
                        est.on_gnss(&out.gnss[g]);
                        g += 1;
                    }
                    if let Some(e) = est.on_imu(s) {
                        checksum += e.x_m;
                    }
                    iterations += 1;
                }
            }
            best_ns = best_ns.min(start.elapsed().as_nanos() as f64 / iterations as f64);
        }
        println!("{path:?}: {best_ns:.0} ns per iteration (checksum {checksum:.3})");
    }
}

fn main() {
    let noise = SensorNoise::default();
    let seeds = 1000u64..1020; // 20 seeds per scenario (data[20·k..] below)
    let mut data = Vec::new();
    for (name, sc) in scenarios() {
        for seed in seeds.clone() {
            data.push(simulate(&sc, seed).unwrap_or_else(|e| panic!("{name} seed {seed}: {e}")));
        }
    }
    println!(
        "data: 3 scenarios x seeds {seeds:?} = {} runs\n",
        data.len()
    );
    let base = CascadeParams::default();

    let lin = stage_linear(&base, &data, noise);
    let chosen_q = stage_heading(&base, &data, noise, lin);
    let qp = stage_hybrid(&base, &data, noise, chosen_q);
    let tuned = CascadeParams {
        body_q: chosen_q,
        hybrid_q: HybridProcessNoise {
            density: [qp, qp, 1e6, 1e6, 1e6, 1e6],
        },
        ..base.clone()
    };
    let s = mean_scores(&tuned, &data, noise);
    println!(
        "tuned: vel {:.4} m/s  pos {:.4} m  heading {:.4} deg",
        s.vel_rmse_mps, s.pos_rmse_m, s.heading_rmse_deg
    );
    for (k, (name, _)) in scenarios().iter().enumerate() {
        let s = mean_scores(&tuned, &data[20 * k..20 * (k + 1)], noise);
        println!(
            "  {name}: vel {:.4} m/s  pos {:.4} m  heading {:.4} deg",
            s.vel_rmse_mps, s.pos_rmse_m, s.heading_rmse_deg
        );
    }
    let up_to_date =
        tuned.body_q == BodyProcessNoise::TUNED && tuned.hybrid_q == HybridProcessNoise::TUNED;
    println!("defaults in cascade/params.rs match: {up_to_date}\n");

    timing(&tuned, &data[0], noise);
}
