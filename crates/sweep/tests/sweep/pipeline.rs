//! The pipeline: truth pairing with a fake estimator, and the real simulator
//! and estimators through the engine.

use std::sync::atomic::{AtomicBool, Ordering};

use approx::assert_relative_eq;
use vdbench_estimator::{Estimator, EstimatorConfig};
use vdbench_sim::SimScenario;
use vdbench_sweep::engine::{run_grid, Cell, Grid, Progress};
use vdbench_sweep::pipeline::score_estimators;
use vdbench_sweep::{
    build_table, run_once, run_once_with_traces, MetricsConfig, RunSpec, TableOptions,
};
use vdbench_types::{wrap_angle, Estimate, GnssFix, ImuSample, TruthSample};

/// Analytic motion: x = 2t, y = −t, ψ = wrap(3 + 0.2 t) (crosses ±π at
/// t ≈ 0.708 s), u = 2, v = 0.5 t, r = 0.2.
fn analytic(t_s: f64) -> TruthSample {
    TruthSample {
        t_s,
        x_m: 2.0 * t_s,
        y_m: -t_s,
        psi_rad: wrap_angle(3.0 + 0.2 * t_s),
        u_mps: 2.0,
        v_mps: 0.5 * t_s,
        r_radps: 0.2,
        ax_mps2: 0.0,
        ay_mps2: 0.5,
    }
}

/// Emits, on each IMU sample after the first, the analytic state half an IMU
/// period *earlier* (a time that is not a truth sample), plus a fixed error.
struct Oracle {
    name: &'static str,
    x_error_m: f64,
    fresh: bool,
}

impl Estimator for Oracle {
    fn name(&self) -> &str {
        self.name
    }
    fn on_gnss(&mut self, _fix: &GnssFix) {
        self.fresh = true;
    }
    fn on_imu(&mut self, imu: &ImuSample) -> Option<Estimate> {
        if imu.t_s == 0.0 {
            return None;
        }
        let t = imu.t_s - 0.025;
        let s = analytic(t);
        let mut e = Estimate::nan(t);
        (e.x_m, e.y_m, e.psi_rad) = (s.x_m + self.x_error_m, s.y_m, s.psi_rad);
        (e.u_mps, e.v_mps, e.r_radps) = (s.u_mps, s.v_mps, s.r_radps);
        e.pos_cov = [[0.25, 0.0], [0.0, 1.0]];
        e.vel_cov = [[1.0, 0.0], [0.0, 1.0]];
        e.fresh_gnss = std::mem::take(&mut self.fresh);
        Some(e)
    }
}

#[test]
fn interpolated_truth_makes_an_exact_estimator_score_zero() {
    let truth: Vec<TruthSample> = (0..=40).map(|k| analytic(k as f64 * 0.05)).collect();
    let imu: Vec<ImuSample> = truth
        .iter()
        .map(|s| ImuSample {
            t_s: s.t_s,
            psi_rad: s.psi_rad,
            r_radps: s.r_radps,
            ax_mps2: 0.0,
            ay_mps2: 0.0,
            imu3d: None,
        })
        .collect();
    // Fixes off by (3, 4) m: gnss_rmse_m = 5.
    let gnss: Vec<GnssFix> = [0.0, 1.0, 2.0]
        .map(|t| GnssFix {
            t_s: t,
            x_m: 2.0 * t + 3.0,
            y_m: -t + 4.0,
            vel_enu_mps: None,
            sigma_m: None,
        })
        .to_vec();
    let mut exact = Oracle {
        name: "oracle",
        x_error_m: 0.0,
        fresh: false,
    };
    let mut off = Oracle {
        name: "oracle",
        x_error_m: 1.0,
        fresh: false,
    };
    let cfg = MetricsConfig {
        warmup_s: 0.0,
        steady_state_window_s: Some((0.5, 1.5)),
    };
    let r =
        score_estimators(&truth, &gnss, &imu, &mut [&mut exact, &mut off], &cfg).expect("scored");
    assert_relative_eq!(r.gnss_rmse_m, 5.0, epsilon = 1e-12);
    let names: Vec<&str> = r.per_estimator.iter().map(|(n, _)| n.as_str()).collect();
    assert_eq!(names, ["oracle", "oracle#2"]);
    let m = &r.per_estimator[0].1;
    for v in [
        m.pos_rmse_m,
        m.dr_rmse_m,
        m.vel_rmse_mps,
        m.yaw_rate_rmse_dps,
        m.nees_pos,
        m.nees_vel,
    ] {
        assert!(v.abs() < 1e-12, "{m:?}");
    }
    assert!(
        m.heading_rmse_deg < 1e-9,
        "ψ interpolated across ±π: {}",
        m.heading_rmse_deg
    );
    assert_relative_eq!(m.vel_ss_ratio, 1.0, epsilon = 1e-12);
    assert!(m.pseudo_vel_rmse_mps.is_nan(), "no cascade diagnostics");
    assert_relative_eq!(m.gnss_rmse_m, 5.0, epsilon = 1e-12);
    // A constant 1 m x error: RMSE 1 everywhere, NEES = 1²/0.25 = 4.
    let m = &r.per_estimator[1].1;
    assert_relative_eq!(m.pos_rmse_m, 1.0, epsilon = 1e-12);
    assert_relative_eq!(m.dr_rmse_m, 1.0, epsilon = 1e-12);
    assert_relative_eq!(m.nees_pos, 4.0, epsilon = 1e-12);
}

fn short_scenario(duration_s: f64) -> SimScenario {
    vdbench_sim::presets::straight_for(duration_s, 0.001)
}

fn estimators() -> Vec<EstimatorConfig> {
    vec![
        EstimatorConfig::Cascade(Default::default()),
        EstimatorConfig::NaiveCa(Default::default()),
        EstimatorConfig::InsEkf(Default::default()),
    ]
}

fn spec(duration_s: f64) -> RunSpec {
    RunSpec::matched(
        short_scenario(duration_s),
        estimators(),
        MetricsConfig {
            warmup_s: 1.0,
            steady_state_window_s: Some((5.0, duration_s)),
        },
    )
}

#[test]
fn run_once_is_deterministic_and_plausible() {
    let s = spec(10.0);
    let a = run_once(&s, 5).expect("runs");
    let b = run_once(&s, 5).expect("runs");
    let c = run_once(&s, 6).expect("runs");
    let bits = |r: &vdbench_sweep::RunResult| -> Vec<u64> {
        r.per_estimator
            .iter()
            .flat_map(|(_, m)| m.iter().map(|(_, v)| v.to_bits()).collect::<Vec<_>>())
            .chain([r.gnss_rmse_m.to_bits()])
            .collect()
    };
    assert_eq!(bits(&a), bits(&b), "same seed, same bits");
    assert_ne!(bits(&a), bits(&c), "another seed, other noise");
    let names: Vec<&str> = a.per_estimator.iter().map(|(n, _)| n.as_str()).collect();
    assert_eq!(names, ["cascade", "naive-ca", "ins-ekf"]);
    // 10 fixes after the 1 s warm-up, σ = 2.5 m per axis: E[e²] = 12.5 m², so
    // the RMSE is 3.54 m·sqrt(χ²₂₀/20); its 99.9 % range is about [1.8, 5.3] m.
    assert!(
        (1.5..6.0).contains(&a.gnss_rmse_m),
        "gnss_rmse_m = {}",
        a.gnss_rmse_m
    );
    for (name, m) in &a.per_estimator {
        assert_eq!(m.gnss_rmse_m.to_bits(), a.gnss_rmse_m.to_bits(), "{name}");
        assert!(m.pos_rmse_m.is_finite(), "{name}: {m:?}");
    }
    let t = run_once_with_traces(&s, 5).expect("runs");
    assert_eq!(
        bits(&t.result),
        bits(&a),
        "traces do not change the metrics"
    );
    assert_eq!(t.sim.imu.len(), 201);
    assert_eq!(t.estimates.len(), 3);
}

fn grid() -> Grid {
    Grid {
        cells: [1.0, 2.0, 4.0]
            .iter()
            .map(|&rate| {
                let mut s = spec(6.0);
                s.scenario.gnss.rate_hz = rate;
                s.noise.gnss_rate_hz = rate;
                Cell {
                    params: vec![("gnss.rate_hz".into(), format!("{rate}"))],
                    spec: s,
                }
            })
            .collect(),
    }
}

fn csv(r: &vdbench_sweep::GridResult) -> String {
    let opts = TableOptions {
        metrics: vec![],
        reference: Some("ins-ekf".into()),
    };
    let t = build_table(r, &opts).expect("table");
    t.to_csv() + &t.paired_to_csv()
}

#[test]
fn real_grid_one_and_two_jobs_byte_identical_and_resumable() {
    let g = grid();
    let none = |_: Progress| {};
    let cancel = AtomicBool::new(false);
    let one = run_grid(&g, 4, 11, 1, None, &cancel, &none).expect("runs");
    let two = run_grid(&g, 4, 11, 2, None, &cancel, &none).expect("runs");
    let dir = tempfile::tempdir().expect("temp dir");
    one_table_written(&one, dir.path());
    let a = std::fs::read(dir.path().join("table.csv")).expect("table.csv");
    let dir2 = tempfile::tempdir().expect("temp dir");
    one_table_written(&two, dir2.path());
    let b = std::fs::read(dir2.path().join("table.csv")).expect("table.csv");
    assert_eq!(a, b, "table.csv differs between 1 and 2 jobs");

    // Interrupt after the first cell, resume, compare with the uninterrupted run.
    let store = tempfile::tempdir().expect("temp dir");
    let stop = AtomicBool::new(false);
    let after_one = |p: Progress| {
        if p.cells_done >= 1 {
            stop.store(true, Ordering::SeqCst);
        }
    };
    let part = run_grid(&g, 4, 11, 1, Some(store.path()), &stop, &after_one).expect("runs");
    assert!(part.interrupted && part.cells.len() == 1);
    let resumed = run_grid(&g, 4, 11, 2, Some(store.path()), &cancel, &none).expect("runs");
    assert_eq!(resumed.cells_loaded, 1);
    assert_eq!(csv(&resumed), csv(&one));
}

fn one_table_written(r: &vdbench_sweep::GridResult, dir: &std::path::Path) {
    let t = build_table(r, &TableOptions::default()).expect("table");
    t.write_dir(dir).expect("written");
}

#[test]
fn invalid_scenario_is_a_typed_error() {
    let mut s = spec(5.0);
    s.scenario.gnss.rate_hz = -1.0;
    let err = run_once(&s, 1);
    assert!(
        matches!(err, Err(vdbench_sweep::PipelineError::Sim(_))),
        "{err:?}"
    );
}
