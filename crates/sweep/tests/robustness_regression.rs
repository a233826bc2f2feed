//! Regression tests for the outlier and outage findings of issue 11, on the
//! real pipeline (simulate → estimate → score), with few seeds so they stay
//! quick. The full study (100 seeds, more faults) is results/ROBUSTNESS.md.
//!
//! * Outliers: 5 % of fixes off by 50 m multiplied every estimator's position
//!   RMSE by about 3 (ins-ekf 2.08 → 6.02 m on straight). The gated ins-ekf
//!   must stay within 1.2× its clean run; the ungated default keeps the finding.
//! * Outages: in a 120 s outage the thesis defaults of the cascade and
//!   naive-ca reached a position NEES in the thousands. Their outage-honest
//!   variants must keep the ensemble-average NEES ≤ 10 at every iteration of
//!   the outage; the defaults keep the finding.
use vdbench_estimator::cascade::CascadeParams;
use vdbench_estimator::gate::GateParams;
use vdbench_estimator::ins_ekf::InsEkfParams;
use vdbench_estimator::naive_ca::NaiveCaParams;
use vdbench_estimator::EstimatorConfig;
use vdbench_sim::{presets, Outage, OutlierParams, SimScenario};
use vdbench_sweep::metrics::MetricsConfig;
use vdbench_sweep::pipeline::{run_once, run_once_with_traces, RunSpec};

const SEEDS: u64 = 20;

fn mean_pos_rmse(scenario: &SimScenario, estimators: Vec<EstimatorConfig>) -> Vec<f64> {
    let n = estimators.len();
    let spec = RunSpec::matched(scenario.clone(), estimators, MetricsConfig::default());
    let mut sum = vec![0.0; n];
    for seed in 1..=SEEDS {
        let r = run_once(&spec, seed).unwrap();
        for (k, (_, m)) in r.per_estimator.iter().enumerate() {
            sum[k] += m.pos_rmse_m / SEEDS as f64;
        }
    }
    sum
}

#[test]
fn gated_ins_ekf_stays_within_1_2x_its_clean_run_under_5pct_50m_outliers() {
    let gated = InsEkfParams {
        gate: Some(GateParams::default()),
        ..InsEkfParams::default()
    };
    let ests = || {
        vec![
            EstimatorConfig::InsEkf(InsEkfParams::default()),
            EstimatorConfig::InsEkf(gated.clone()),
        ]
    };
    let clean = presets::straight();
    let mut faulty = clean.clone();
    faulty.gnss.outliers = Some(OutlierParams {
        probability: 0.05,
        magnitude_m: 50.0,
    });
    let c = mean_pos_rmse(&clean, ests());
    let f = mean_pos_rmse(&faulty, ests());
    assert!(f[1] <= 1.2 * c[1], "gated: {} m vs clean {} m", f[1], c[1]);
    // The ungated default keeps the finding (≈ 3×).
    assert!(
        f[0] >= 2.0 * c[0],
        "ungated: {} m vs clean {} m",
        f[0],
        c[0]
    );
}

/// Ensemble-average position NEES over the seeds at each iteration in
/// [t0, t1), per estimator: its maximum over the window.
fn max_anees(
    scenario: &SimScenario,
    estimators: Vec<EstimatorConfig>,
    t0: f64,
    t1: f64,
) -> Vec<f64> {
    let n = estimators.len();
    let spec = RunSpec::matched(scenario.clone(), estimators, MetricsConfig::default());
    let rate = scenario.imu.rate_hz;
    let ticks = ((t1 - t0) * rate).round() as usize;
    let mut sum = vec![vec![0.0; ticks]; n];
    let mut cnt = vec![vec![0u32; ticks]; n];
    for seed in 1..=SEEDS {
        let tr = run_once_with_traces(&spec, seed).unwrap();
        for (k, (_, trace)) in tr.estimates.iter().enumerate() {
            for e in trace.iter().filter(|e| e.t_s >= t0 && e.t_s < t1) {
                let t = tr.sim.truth_at(e.t_s).unwrap();
                let (ex, ey) = (e.x_m - t.x_m, e.y_m - t.y_m);
                let [[a, b], [c, d]] = e.pos_cov;
                let q = (d * ex * ex - (b + c) * ex * ey + a * ey * ey) / (a * d - b * c);
                let i = ((e.t_s - t0) * rate).round() as usize;
                if q.is_finite() && i < ticks {
                    sum[k][i] += q;
                    cnt[k][i] += 1;
                }
            }
        }
    }
    (0..n)
        .map(|k| {
            (0..ticks)
                .filter(|&i| cnt[k][i] > 0)
                .map(|i| sum[k][i] / f64::from(cnt[k][i]))
                .fold(0.0, f64::max)
        })
        .collect()
}

#[test]
fn outage_honest_cascade_and_naive_ca_keep_nees_at_most_10_in_a_120s_outage() {
    let mut sc = presets::straight();
    sc.sim.duration_s = 200.0;
    sc.forcing[0].t_end_s = 200.0;
    sc.gnss.outages = vec![Outage {
        t_start_s: 60.0,
        t_end_s: 180.0,
    }];
    let m = max_anees(
        &sc,
        vec![
            EstimatorConfig::Cascade(CascadeParams::outage_honest()),
            EstimatorConfig::NaiveCa(NaiveCaParams::outage_honest()),
            EstimatorConfig::Cascade(CascadeParams::default()),
            EstimatorConfig::NaiveCa(NaiveCaParams::default()),
        ],
        60.0,
        180.0,
    );
    assert!(m[0] <= 10.0, "cascade outage-honest: ANEES max {}", m[0]);
    assert!(m[1] <= 10.0, "naive-ca outage-honest: ANEES max {}", m[1]);
    // The thesis defaults keep the finding (thousands).
    assert!(m[2] > 1000.0 && m[3] > 1000.0, "defaults: {m:?}");
}
