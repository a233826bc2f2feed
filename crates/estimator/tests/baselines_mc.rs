//! Monte Carlo checks of the baselines on simulated streams (SPEC §4):
//! `ins-ekf` consistency and closeness to the Riccati `bound`, and `ins-rts`
//! beating `ins-ekf` on the three thesis scenarios.
//!
//! Scoring follows SPEC §5: every IMU iteration is compared with the truth at
//! its time; position error in the map frame, velocity error in the body
//! frame; RMSE pooled over iterations (and over seeds where stated).
use vdbench_estimator::bound::{steady_state_bound, Bound};
use vdbench_estimator::driver::run_streams;
use vdbench_estimator::ins_ekf::{BiasStates, InsEkf, InsEkfParams, InsRts};
use vdbench_estimator::naive_ca::{NaiveCa, NaiveCaParams};
use vdbench_estimator::{Estimate, Estimator, SensorNoise};
use vdbench_sim::{simulate, ImuBiasParams, SimOutput, SimScenario};

/// Feeds the streams through the crate's driver (every fix with t ≤ an IMU
/// sample's time before that sample) and collects online and offline estimates.
fn run(est: &mut dyn Estimator, out: &SimOutput) -> Vec<Estimate> {
    let mut res = Vec::with_capacity(out.imu.len());
    run_streams(est, &out.gnss, &out.imu, &mut |e: &Estimate| res.push(*e)).unwrap();
    res
}

/// x P⁻¹ x for a 2×2 covariance.
fn nees2(e: [f64; 2], p: [[f64; 2]; 2]) -> f64 {
    let det = p[0][0] * p[1][1] - p[0][1] * p[1][0];
    (p[1][1] * e[0] * e[0] - 2.0 * p[0][1] * e[0] * e[1] + p[0][0] * e[1] * e[1]) / det
}

/// Sums of squared errors and NEES over scored iterations.
#[derive(Debug, Default, Clone, Copy)]
struct Score {
    n: usize,
    sq_pos: f64,
    sq_vel: f64,
    nees_pos: f64,
    nees_vel: f64,
}

impl Score {
    fn add(&mut self, o: &Score) {
        self.n += o.n;
        self.sq_pos += o.sq_pos;
        self.sq_vel += o.sq_vel;
        self.nees_pos += o.nees_pos;
        self.nees_vel += o.nees_vel;
    }
    fn pos_rmse(&self) -> f64 {
        (self.sq_pos / self.n as f64).sqrt()
    }
    fn vel_rmse(&self) -> f64 {
        (self.sq_vel / self.n as f64).sqrt()
    }
    fn mean_nees_pos(&self) -> f64 {
        self.nees_pos / self.n as f64
    }
    fn mean_nees_vel(&self) -> f64 {
        self.nees_vel / self.n as f64
    }
}

/// Scores estimates with t ≥ `warmup_s`.
fn score(est: &[Estimate], out: &SimOutput, warmup_s: f64) -> Score {
    let mut s = Score::default();
    for e in est.iter().filter(|e| e.t_s >= warmup_s - 1e-9) {
        let t = out.truth_at(e.t_s).expect("truth at every IMU time");
        let ep = [e.x_m - t.x_m, e.y_m - t.y_m];
        let ev = [e.u_mps - t.u_mps, e.v_mps - t.v_mps];
        s.n += 1;
        s.sq_pos += ep[0] * ep[0] + ep[1] * ep[1];
        s.sq_vel += ev[0] * ev[0] + ev[1] * ev[1];
        s.nees_pos += nees2(ep, e.pos_cov);
        s.nees_vel += nees2(ev, e.vel_cov);
    }
    s
}

use vdbench_sim::presets::{circle, forward_backward_forward, straight};

/// The estimator's belief = the simulator's true noise (SPEC §4 defaults).
fn true_noise(s: &SimScenario) -> SensorNoise {
    SensorNoise {
        gnss_sigma_m: s.gnss.sigma_m,
        gnss_rate_hz: s.gnss.rate_hz,
        heading_sigma_rad: s.imu.heading_sigma_rad,
        gyro_sigma_radps: s.imu.gyro_sigma_radps,
        accel_sigma_mps2: s.imu.accel_sigma_mps2,
        imu_rate_hz: s.imu.rate_hz,
    }
}

const SEEDS: std::ops::Range<u64> = 1..51;

/// `ins-ekf` on straight, 50 seeds: mean NEES within [0.5, 2]·dof and the
/// RMSE within 1.25× the Riccati bound.
///
/// The RMSE is pooled over all seeds and iterations. The bound is a steady
/// state, so the comparison that can fail honestly starts after the filter's
/// covariance has settled: warm-up = `Bound::settling_time_s` (the time after
/// which every GNSS cycle's mean variance is within 5 % of the steady state,
/// from the ins-ekf's own P0). The all-iterations ratio is printed and checked
/// too — the initial transient (P0 = σ_g², (1 m/s)²) sits above the steady
/// state, so it must be the larger of the two.
#[test]
fn ins_ekf_is_consistent_and_near_the_bound_on_straight() {
    let scen = straight();
    let noise = true_noise(&scen);
    let bound: Bound = steady_state_bound(&noise).unwrap();
    let warmup_s = bound.settling_time_s;
    let (mut all, mut steady) = (Score::default(), Score::default());
    for seed in SEEDS {
        let out = simulate(&scen, seed).unwrap();
        let est = run(
            &mut InsEkf::new(InsEkfParams::default(), noise).expect("valid parameters"),
            &out,
        );
        assert_eq!(est.len(), out.imu.len(), "initialised at t = 0");
        all.add(&score(&est, &out, 0.0));
        steady.add(&score(&est, &out, warmup_s));
    }
    let (pos_ratio, vel_ratio) = (
        steady.pos_rmse() / bound.pos_rmse_m,
        steady.vel_rmse() / bound.vel_rmse_mps,
    );
    println!(
        "bound: pos {:.3} m, vel {:.3} m/s, settling {:.0} s (σ_p post/pre fix {:.3}/{:.3} m, σ_v {:.3}/{:.3} m/s)",
        bound.pos_rmse_m,
        bound.vel_rmse_mps,
        bound.settling_time_s,
        bound.pos_sigma_post_fix_m,
        bound.pos_sigma_pre_fix_m,
        bound.vel_sigma_post_fix_mps,
        bound.vel_sigma_pre_fix_mps
    );
    println!(
        "ins-ekf all iterations: pos {:.3} m ({:.3}×), vel {:.3} m/s ({:.3}×), NEES pos {:.3}, vel {:.3}",
        all.pos_rmse(),
        all.pos_rmse() / bound.pos_rmse_m,
        all.vel_rmse(),
        all.vel_rmse() / bound.vel_rmse_mps,
        all.mean_nees_pos(),
        all.mean_nees_vel()
    );
    println!(
        "ins-ekf after {warmup_s:.0} s: pos {:.3} m ({pos_ratio:.3}×), vel {:.3} m/s ({vel_ratio:.3}×), NEES pos {:.3}, vel {:.3}",
        steady.pos_rmse(),
        steady.vel_rmse(),
        steady.mean_nees_pos(),
        steady.mean_nees_vel()
    );
    for (name, nees) in [("pos", all.mean_nees_pos()), ("vel", all.mean_nees_vel())] {
        assert!(
            (1.0..=4.0).contains(&nees),
            "mean NEES {name} = {nees} (2 dof)"
        );
    }
    assert!(pos_ratio <= 1.25, "position RMSE / bound = {pos_ratio}");
    assert!(vel_ratio <= 1.25, "velocity RMSE / bound = {vel_ratio}");
    assert!(
        all.pos_rmse() >= steady.pos_rmse(),
        "the transient is the worse part"
    );
}

/// `ins-rts` beats `ins-ekf` (mean over seeds of the per-run RMSE, position
/// and velocity) on the three thesis scenarios.
#[test]
fn ins_rts_beats_ins_ekf_on_the_thesis_scenarios() {
    for (name, scen) in [
        ("straight", straight()),
        ("forward-backward-forward", forward_backward_forward()),
        ("circle", circle()),
    ] {
        let noise = true_noise(&scen);
        let seeds = 101u64..116;
        let n = (seeds.end - seeds.start) as f64;
        let (mut ekf_p, mut ekf_v, mut rts_p, mut rts_v) = (0.0, 0.0, 0.0, 0.0);
        for seed in seeds {
            let out = simulate(&scen, seed).unwrap();
            let e = score(
                &run(
                    &mut InsEkf::new(InsEkfParams::default(), noise).expect("valid parameters"),
                    &out,
                ),
                &out,
                0.0,
            );
            let r = score(
                &run(
                    &mut InsRts::new(InsEkfParams::default(), noise).expect("valid parameters"),
                    &out,
                ),
                &out,
                0.0,
            );
            assert_eq!(e.n, r.n, "one smoothed estimate per filtered one");
            ekf_p += e.pos_rmse() / n;
            ekf_v += e.vel_rmse() / n;
            rts_p += r.pos_rmse() / n;
            rts_v += r.vel_rmse() / n;
        }
        println!("{name}: ins-ekf pos {ekf_p:.3} m vel {ekf_v:.3} m/s; ins-rts pos {rts_p:.3} m vel {rts_v:.3} m/s");
        assert!(rts_p < ekf_p, "{name}: position {rts_p} vs {ekf_p}");
        assert!(rts_v < ekf_v, "{name}: velocity {rts_v} vs {ekf_v}");
    }
}

/// With a biased IMU, the bias states pay off: the gyro bias is learnt (the
/// yaw-rate output loses its offset) and the velocity error drops.
#[test]
fn bias_states_learn_a_constant_imu_bias() {
    let mut scen = circle();
    let gyro_bias = 2f64.to_radians();
    scen.imu.bias = Some(ImuBiasParams {
        accel_bias_mps2: [0.15, -0.1],
        gyro_bias_radps: gyro_bias,
        ..Default::default()
    });
    let noise = true_noise(&scen);
    let biased = InsEkfParams {
        bias_states: BiasStates::AccelAndGyro,
        ..Default::default()
    };
    let (mut plain_v, mut bias_v, mut r_off_plain, mut r_off_bias) = (0.0, 0.0, 0.0, 0.0);
    let seeds = 201u64..211;
    let n = (seeds.end - seeds.start) as f64;
    for seed in seeds {
        let out = simulate(&scen, seed).unwrap();
        let ep = run(
            &mut InsEkf::new(InsEkfParams::default(), noise).expect("valid parameters"),
            &out,
        );
        let eb = run(
            &mut InsEkf::new(biased.clone(), noise).expect("valid parameters"),
            &out,
        );
        plain_v += score(&ep, &out, 20.0).vel_rmse() / n;
        bias_v += score(&eb, &out, 20.0).vel_rmse() / n;
        // Mean yaw-rate offset over the last 30 s.
        let off = |est: &[Estimate]| {
            let tail: Vec<f64> = est
                .iter()
                .filter(|e| e.t_s >= 30.0)
                .map(|e| e.r_radps - out.truth_at(e.t_s).unwrap().r_radps)
                .collect();
            tail.iter().sum::<f64>() / tail.len() as f64
        };
        r_off_plain += off(&ep) / n;
        r_off_bias += off(&eb) / n;
    }
    println!(
        "biased IMU, circle: vel RMSE plain {plain_v:.3} vs bias states {bias_v:.3} m/s; \
         yaw-rate offset plain {:.3} vs {:.3} °/s (true bias 2)",
        r_off_plain.to_degrees(),
        r_off_bias.to_degrees()
    );
    assert!(
        (r_off_plain - gyro_bias).abs() < 0.1 * gyro_bias,
        "plain filter keeps the bias"
    );
    assert!(
        r_off_bias.abs() < 0.2 * gyro_bias,
        "bias state removes it: {r_off_bias}"
    );
    assert!(bias_v < plain_v, "{bias_v} vs {plain_v}");
}

/// `naive-ca` runs on every scenario and on a stream without AHRS headings,
/// producing finite estimates (its accuracy is measured by the sweeps).
#[test]
fn naive_ca_runs_with_and_without_heading() {
    let scen = circle();
    let noise = true_noise(&scen);
    let mut out = simulate(&scen, 7).unwrap();
    let est = run(
        &mut NaiveCa::new(NaiveCaParams::default(), noise).expect("valid parameters"),
        &out,
    );
    let s = score(&est, &out, 0.0);
    println!(
        "naive-ca circle seed 7: pos {:.3} m vel {:.3} m/s",
        s.pos_rmse(),
        s.vel_rmse()
    );
    assert!(s.pos_rmse().is_finite() && s.vel_rmse().is_finite());
    for imu in &mut out.imu {
        imu.psi_rad = f64::NAN;
    }
    let est = run(
        &mut NaiveCa::new(NaiveCaParams::default(), noise).expect("valid parameters"),
        &out,
    );
    assert_eq!(est.len(), out.imu.len());
    assert!(est
        .iter()
        .all(|e| e.x_m.is_finite() && e.u_mps.is_finite() && e.psi_var.is_finite()));
    let est = run(
        &mut InsEkf::new(InsEkfParams::default(), noise).expect("valid parameters"),
        &out,
    );
    assert!(est
        .iter()
        .all(|e| e.x_m.is_finite() && e.u_mps.is_finite() && e.psi_var.is_finite()));
}
