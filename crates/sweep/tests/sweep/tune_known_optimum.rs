//! Issue 17, "must show": on a scenario with real process noise, `tune`
//! finds the filter's optimal Q — the simulator's true process noise — within
//! one grid step.
//!
//! The vehicle is undamped, unforced and does not turn; its only motion is
//! the simulator's random-walk disturbance force (`vehicle.force_noise`,
//! σ_F = 2 N/√s on each linear axis, m = 20 kg). Its acceleration F/m is
//! then a random walk: white jerk of density q = (σ_F/m)² = 0.01 m²/s⁵ on
//! x and y. `naive-ca` with the exact constant-acceleration transition
//! (`SecondOrder`) and every fix used once (binary GNSS gain, G_max = ∞) is
//! the Kalman filter of exactly that model (GNSS position, accelerometer),
//! so its expected velocity error is smallest at jerk_psd = q. The grid is
//! half-decade steps from 1e-4 to 1; the search starts at the default
//! (0.003) on both axes.

use std::sync::atomic::AtomicBool;

use vdbench_estimator::cascade::{BodyModel, BodyProcessNoise};
use vdbench_estimator::gain::GainProfile;
use vdbench_estimator::naive_ca::NaiveCaParams;
use vdbench_estimator::EstimatorConfig;
use vdbench_sim::{simulate, ForceNoiseParams, SimOutput, SimScenario};
use vdbench_sweep::tune::{tune, FoldPlan, Item, Objective, TuneOptions, TuneParam, TuneTarget};
use vdbench_sweep::{noise_of, score_streams, MetricsConfig};

const SIGMA_F_N_PER_SQRT_S: f64 = 2.0;
const RUNS: usize = 12;

struct KnownOptimum {
    scenario: SimScenario,
    data: Vec<SimOutput>,
    objective: Objective,
}

impl TuneTarget for KnownOptimum {
    type Prepared = EstimatorConfig;
    fn prepare(
        &self,
        v: &[f64],
    ) -> Result<EstimatorConfig, Box<dyn std::error::Error + Send + Sync>> {
        let mut gnss_gain = GainProfile::binary_default();
        gnss_gain.g_max = f64::INFINITY;
        Ok(EstimatorConfig::NaiveCa(NaiveCaParams {
            model: BodyModel::SecondOrder,
            process_noise: BodyProcessNoise::WhiteJerk {
                jerk_psd: [v[0], v[1], 1e-6],
            },
            gnss_gain,
            ..NaiveCaParams::default()
        }))
    }
    fn evaluate(
        &self,
        cfg: &EstimatorConfig,
        it: Item,
    ) -> Result<f64, Box<dyn std::error::Error + Send + Sync>> {
        let d = &self.data[it.run];
        let metrics = MetricsConfig {
            warmup_s: 10.0,
            steady_state_window_s: None,
        };
        let r = score_streams(
            &d.truth,
            &d.gnss,
            &d.imu,
            std::slice::from_ref(cfg),
            &noise_of(&self.scenario),
            &metrics,
        )?;
        Ok(self.objective.value(&r.per_estimator[0].1))
    }
}

#[test]
fn tune_finds_the_true_process_noise_within_one_grid_step() {
    let mut sc = SimScenario::default();
    sc.forcing.clear();
    sc.vehicle.damping_surge_nspm = 0.0;
    sc.vehicle.damping_sway_nspm = 0.0;
    sc.vehicle.damping_yaw_nmsprad = 0.0;
    sc.vehicle.coriolis = false;
    sc.vehicle.force_noise = Some(ForceNoiseParams {
        fx_rw_n_per_sqrt_s: SIGMA_F_N_PER_SQRT_S,
        fy_rw_n_per_sqrt_s: SIGMA_F_N_PER_SQRT_S,
        mz_rw_nm_per_sqrt_s: 0.0,
    });
    sc.sim.dt_s = 0.005;
    sc.sim.duration_s = 120.0;
    let q_true = (SIGMA_F_N_PER_SQRT_S / sc.vehicle.mass_kg).powi(2);
    assert!((q_true - 0.01).abs() < 1e-15);
    let data: Vec<SimOutput> = (0..RUNS as u64)
        .map(|i| simulate(&sc, 7000 + i).unwrap())
        .collect();
    let target = KnownOptimum {
        scenario: sc,
        data,
        objective: "vel_rmse_mps".parse().unwrap(),
    };
    let grid = TuneParam::grid(1e-4, 1.0, 9, true);
    let params: Vec<TuneParam> = ["jerk_psd[0]", "jerk_psd[1]"]
        .iter()
        .map(|n| TuneParam {
            name: n.to_string(),
            grid: grid.clone(),
            default: 0.003,
        })
        .collect();
    let options = TuneOptions {
        max_passes: 3,
        jobs: 2,
        folds: FoldPlan {
            by_group: false,
            seed_folds: 3,
        },
        store: None,
        resume: false,
        fingerprint: "known optimum".into(),
    };
    let cancel = AtomicBool::new(false);
    let r = tune(
        &target,
        &params,
        &["random walk".into()],
        RUNS,
        &options,
        &cancel,
        &|_| {},
    )
    .unwrap();
    let step = 0.5; // log₁₀ grid step
    for (name, q) in r.names.iter().zip(&r.final_values) {
        let off = (q.log10() - q_true.log10()).abs();
        assert!(
            off <= step + 1e-9,
            "{name} = {q}, {off} decades from {q_true}: {r:#?}"
        );
    }
    // Every fold's search lands there too, and the held-out score is no
    // worse than at the defaults.
    for f in &r.folds {
        for q in &f.tuned {
            assert!(
                (q.log10() - q_true.log10()).abs() <= step + 1e-9,
                "fold {:?}: {q}",
                f.fold.seed_fold
            );
        }
    }
    assert!(r.held_out_change.mean <= 0.0, "{:?}", r.held_out_change);
}
