//! The robustness study behind `results/ROBUSTNESS.md` (issue 11): every
//! estimator, with the gated and outage-honest variants, under GNSS outages
//! of 30 s and 120 s, 5 % × 50 m outliers, Gauss–Markov GNSS error and an IMU
//! bias step, on the straight and circle scenarios.
//!
//! Per (scenario, fault, estimator) over the seeds: mean position and
//! velocity RMSE (the sweep metrics, SPEC §5), the position RMSE relative to
//! the same estimator's clean run, the largest position error of any run,
//! and the position NEES in the fault's window as an ensemble average over
//! the seeds at each iteration time (Bar-Shalom's ANEES; a consistent filter
//! gives 2 for 2 dof): its mean and its maximum over the window.
//!
//! Runs are independent and each writes its own slot, aggregation is in seed
//! order, so the report is bit-identical for any thread count.
use rayon::prelude::*;
use vdbench_estimator::cascade::CascadeParams;
use vdbench_estimator::gate::GateParams;
use vdbench_estimator::ins_ekf::InsEkfParams;
use vdbench_estimator::naive_ca::NaiveCaParams;
use vdbench_estimator::EstimatorConfig;
use vdbench_sim::{simulate, GaussMarkovParams, Outage, OutlierParams, SimScenario};
use vdbench_sweep::metrics::MetricsConfig;
use vdbench_sweep::pipeline::{noise_of, score_streams_with_traces, PipelineError};
use vdbench_types::portable;
use vdbench_types::{Estimate, ImuSample, TruthSample};

/// One fault injected into a scenario.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Fault {
    /// No fault (the reference for the RMSE ratio).
    Clean,
    /// No GNSS fix on `[start_s, end_s)`.
    Outage {
        /// Start \[s\].
        start_s: f64,
        /// End \[s\].
        end_s: f64,
    },
    /// Each fix jumps `magnitude_m` in a random direction with `probability`.
    Outliers {
        /// Per-fix probability.
        probability: f64,
        /// Jump \[m\].
        magnitude_m: f64,
    },
    /// First-order Gauss–Markov GNSS error per axis, on top of the white noise.
    GaussMarkov {
        /// Stationary σ \[m\].
        sigma_m: f64,
        /// Correlation time \[s\].
        tau_s: f64,
    },
    /// The IMU biases step at `t_s`: the accelerometer by `accel_mps2`
    /// (body x, y) and the gyro by `gyro_radps`, added to every sample from
    /// then on (the simulator's biases are additive, so this is the
    /// simulator's output with a bias that changes at `t_s`).
    ImuBiasStep {
        /// Time of the step \[s\].
        t_s: f64,
        /// Accelerometer step, body x and y \[m/s²\].
        accel_mps2: [f64; 2],
        /// Gyro step \[rad/s\].
        gyro_radps: f64,
    },
}

impl Fault {
    /// A short description for the report.
    pub fn describe(&self) -> String {
        match *self {
            Fault::Clean => "no fault".into(),
            Fault::Outage { start_s, end_s } => {
                format!("no GNSS fix on [{start_s}, {end_s}) s")
            }
            Fault::Outliers {
                probability,
                magnitude_m,
            } => format!(
                "{} % of fixes off by {magnitude_m} m in a random direction",
                probability * 100.0
            ),
            Fault::GaussMarkov { sigma_m, tau_s } => format!(
                "Gauss–Markov GNSS error per axis, σ {sigma_m} m, τ {tau_s} s, on top of the white noise"
            ),
            Fault::ImuBiasStep {
                t_s,
                accel_mps2,
                gyro_radps,
            } => format!(
                "at t = {t_s} s the accelerometer bias steps by ({}, {}) m/s² and the gyro bias by {:.2} °/s",
                accel_mps2[0],
                accel_mps2[1],
                gyro_radps.to_degrees()
            ),
        }
    }

    /// The scenario with the fault's GNSS part applied.
    fn apply(&self, base: &SimScenario) -> SimScenario {
        let mut s = base.clone();
        match *self {
            Fault::Outage { start_s, end_s } => s.gnss.outages.push(Outage {
                t_start_s: start_s,
                t_end_s: end_s,
            }),
            Fault::Outliers {
                probability,
                magnitude_m,
            } => {
                s.gnss.outliers = Some(OutlierParams {
                    probability,
                    magnitude_m,
                })
            }
            Fault::GaussMarkov { sigma_m, tau_s } => {
                s.gnss.gauss_markov = Some(GaussMarkovParams { sigma_m, tau_s })
            }
            Fault::Clean | Fault::ImuBiasStep { .. } => {}
        }
        s
    }

    /// The IMU stream with the fault's IMU part applied.
    fn apply_imu(&self, imu: &mut [ImuSample]) {
        if let Fault::ImuBiasStep {
            t_s,
            accel_mps2,
            gyro_radps,
        } = *self
        {
            for s in imu.iter_mut().filter(|s| s.t_s >= t_s) {
                s.ax_mps2 += accel_mps2[0];
                s.ay_mps2 += accel_mps2[1];
                s.r_radps += gyro_radps;
            }
        }
    }

    /// The NEES window: the outage itself, otherwise from `settle_s` to the end.
    fn window(&self, settle_s: f64, end_s: f64) -> (f64, f64) {
        match *self {
            Fault::Outage { start_s, end_s } => (start_s, end_s),
            Fault::ImuBiasStep { t_s, .. } => (t_s, end_s),
            _ => (settle_s, end_s),
        }
    }
}

/// The study's settings.
#[derive(Debug, Clone, PartialEq)]
pub struct RobustnessConfig {
    /// Seeds per cell (run i uses `first_seed + i` in every cell: common
    /// random numbers).
    pub seeds: u64,
    /// First seed.
    pub first_seed: u64,
    /// Run length \[s\]; the scenarios' forcing is extended to it.
    pub duration_s: f64,
    /// NEES windows without an outage start here \[s\] (after initialisation).
    pub settle_s: f64,
    /// Worker threads (results do not depend on it).
    pub jobs: usize,
}

impl Default for RobustnessConfig {
    fn default() -> Self {
        Self {
            seeds: 100,
            first_seed: 1,
            duration_s: 240.0,
            settle_s: 10.0,
            jobs: 2,
        }
    }
}

/// The faults of `results/ROBUSTNESS.md`, named.
pub fn standard_faults() -> Vec<(&'static str, Fault)> {
    vec![
        ("clean", Fault::Clean),
        (
            "outage_30s",
            Fault::Outage {
                start_s: 60.0,
                end_s: 90.0,
            },
        ),
        (
            "outage_120s",
            Fault::Outage {
                start_s: 60.0,
                end_s: 180.0,
            },
        ),
        (
            "outliers_5pct_50m",
            Fault::Outliers {
                probability: 0.05,
                magnitude_m: 50.0,
            },
        ),
        (
            "gauss_markov",
            Fault::GaussMarkov {
                sigma_m: 2.0,
                tau_s: 30.0,
            },
        ),
        (
            "imu_bias_step",
            Fault::ImuBiasStep {
                t_s: 60.0,
                accel_mps2: [0.1, -0.1],
                gyro_radps: 0.5f64.to_radians(),
            },
        ),
    ]
}

/// Every estimator and variant of the study, named as in the report.
pub fn standard_estimators() -> Vec<(&'static str, EstimatorConfig)> {
    let gate = Some(GateParams::default());
    vec![
        (
            "cascade",
            EstimatorConfig::Cascade(CascadeParams::default()),
        ),
        (
            "cascade-gated",
            EstimatorConfig::Cascade(CascadeParams {
                gate,
                ..CascadeParams::default()
            }),
        ),
        (
            "cascade-improved",
            EstimatorConfig::Cascade(CascadeParams::improved()),
        ),
        (
            "cascade-honest",
            EstimatorConfig::Cascade(CascadeParams::outage_honest()),
        ),
        (
            "cascade-honest-gated",
            EstimatorConfig::Cascade(CascadeParams {
                gate,
                ..CascadeParams::outage_honest()
            }),
        ),
        (
            "naive-ca",
            EstimatorConfig::NaiveCa(NaiveCaParams::default()),
        ),
        (
            "naive-ca-gated",
            EstimatorConfig::NaiveCa(NaiveCaParams {
                gate,
                ..NaiveCaParams::default()
            }),
        ),
        (
            "naive-ca-honest",
            EstimatorConfig::NaiveCa(NaiveCaParams::outage_honest()),
        ),
        (
            "naive-ca-honest-gated",
            EstimatorConfig::NaiveCa(NaiveCaParams {
                gate,
                ..NaiveCaParams::outage_honest()
            }),
        ),
        ("ins-ekf", EstimatorConfig::InsEkf(InsEkfParams::default())),
        (
            "ins-ekf-gated",
            EstimatorConfig::InsEkf(InsEkfParams {
                gate,
                ..InsEkfParams::default()
            }),
        ),
        ("ins-rts", EstimatorConfig::InsRts(InsEkfParams::default())),
    ]
}

/// A thesis scenario stretched to `duration_s`, its forcing held to the end.
pub fn stretched(base: &SimScenario, duration_s: f64) -> SimScenario {
    let mut s = base.clone();
    s.sim.duration_s = duration_s;
    if let Some(last) = s.forcing.last_mut() {
        last.t_end_s = duration_s;
    }
    s
}

/// One estimator's summary in one (scenario, fault) cell.
#[derive(Debug, Clone, PartialEq)]
pub struct EstimatorSummary {
    /// Report name.
    pub name: String,
    /// Mean position RMSE over the seeds \[m\].
    pub pos_rmse_m: f64,
    /// Mean velocity RMSE over the seeds \[m/s\].
    pub vel_rmse_mps: f64,
    /// Largest position error of any run at any time \[m\].
    pub max_pos_err_m: f64,
    /// Ensemble-average position NEES over the window: its mean.
    pub anees_mean: f64,
    /// …and its maximum over the window's iteration times.
    pub anees_max: f64,
}

/// One (scenario, fault) cell.
#[derive(Debug, Clone, PartialEq)]
pub struct Cell {
    /// Scenario name.
    pub scenario: String,
    /// Fault name.
    pub fault: String,
    /// The fault.
    pub fault_spec: Fault,
    /// NEES window \[s\].
    pub window_s: (f64, f64),
    /// Per estimator, in study order.
    pub estimators: Vec<EstimatorSummary>,
}

/// Per-run, per-estimator results before aggregation.
struct RunEst {
    pos_rmse_m: f64,
    vel_rmse_mps: f64,
    max_pos_err_m: f64,
    /// NEES per IMU tick index in the window (NaN where none).
    nees: Vec<f64>,
}

fn nees2(e: [f64; 2], p: [[f64; 2]; 2]) -> f64 {
    let [[a, b], [c, d]] = p;
    let det = a * d - b * c;
    if !(a > 0.0 && d > 0.0 && det > 0.0 && det.is_finite()) {
        return f64::NAN;
    }
    (d * e[0] * e[0] - (b + c) * e[0] * e[1] + a * e[1] * e[1]) / det
}

/// Largest error and the NEES per tick of one estimator's trace.
fn trace_stats(
    trace: &[Estimate],
    truth: &[TruthSample],
    imu_rate_hz: f64,
    window: (f64, f64),
    n_ticks: usize,
) -> (f64, Vec<f64>) {
    let mut nees = vec![f64::NAN; n_ticks];
    let mut max_err: f64 = 0.0;
    let mut j = 0;
    for e in trace {
        while j + 1 < truth.len() && truth[j].t_s < e.t_s - 1e-9 {
            j += 1;
        }
        let Some(t) = truth.get(j).filter(|t| (t.t_s - e.t_s).abs() < 1e-9) else {
            continue;
        };
        let err = [e.x_m - t.x_m, e.y_m - t.y_m];
        max_err = max_err.max(portable::hypot(err[0], err[1]));
        if e.t_s >= window.0 && e.t_s < window.1 {
            let k = ((e.t_s - window.0) * imu_rate_hz).round() as usize;
            if k < n_ticks {
                nees[k] = nees2(err, e.pos_cov);
            }
        }
    }
    (max_err, nees)
}

/// One run of one cell: every estimator on the same streams.
fn one_run(
    scenario: &SimScenario,
    fault: &Fault,
    estimators: &[EstimatorConfig],
    window: (f64, f64),
    seed: u64,
) -> Result<Vec<RunEst>, PipelineError> {
    let mut sim = simulate(scenario, seed)?;
    fault.apply_imu(&mut sim.imu);
    let noise = noise_of(scenario);
    let (result, traces) = score_streams_with_traces(
        &sim.truth,
        &sim.gnss,
        &sim.imu,
        estimators,
        &noise,
        &MetricsConfig::default(),
    )?;
    let rate = scenario.imu.rate_hz;
    let n_ticks = ((window.1 - window.0) * rate).round().max(0.0) as usize;
    Ok(result
        .per_estimator
        .iter()
        .zip(&traces)
        .map(|((_, m), (_, trace))| {
            let (max_pos_err_m, nees) = trace_stats(trace, &sim.truth, rate, window, n_ticks);
            RunEst {
                pos_rmse_m: m.pos_rmse_m,
                vel_rmse_mps: m.vel_rmse_mps,
                max_pos_err_m,
                nees,
            }
        })
        .collect())
}

/// Runs one (scenario, fault) cell over the seeds.
pub fn run_cell(
    cfg: &RobustnessConfig,
    scenario_name: &str,
    scenario: &SimScenario,
    fault_name: &str,
    fault: &Fault,
    estimators: &[(&str, EstimatorConfig)],
) -> Result<Cell, PipelineError> {
    let sc = fault.apply(&stretched(scenario, cfg.duration_s));
    let window = fault.window(cfg.settle_s, cfg.duration_s);
    let configs: Vec<EstimatorConfig> = estimators.iter().map(|(_, c)| c.clone()).collect();
    let seeds: Vec<u64> = (0..cfg.seeds).map(|i| cfg.first_seed + i).collect();
    let runs: Vec<Result<Vec<RunEst>, PipelineError>> = seeds
        .par_iter()
        .map(|&seed| one_run(&sc, fault, &configs, window, seed))
        .collect();
    let runs: Vec<Vec<RunEst>> = runs.into_iter().collect::<Result<_, _>>()?;
    let n = runs.len() as f64;
    let summaries = estimators
        .iter()
        .enumerate()
        .map(|(k, (name, _))| {
            let mean = |f: &dyn Fn(&RunEst) -> f64| runs.iter().map(|r| f(&r[k])).sum::<f64>() / n;
            let max_err = runs.iter().map(|r| r[k].max_pos_err_m).fold(0.0, f64::max);
            let n_ticks = runs.first().map_or(0, |r| r[k].nees.len());
            let mut anees = Vec::with_capacity(n_ticks);
            for i in 0..n_ticks {
                let (mut sum, mut cnt) = (0.0, 0.0);
                for r in &runs {
                    let q = r[k].nees[i];
                    if q.is_finite() {
                        sum += q;
                        cnt += 1.0;
                    }
                }
                if cnt > 0.0 {
                    anees.push(sum / cnt);
                }
            }
            EstimatorSummary {
                name: (*name).to_string(),
                pos_rmse_m: mean(&|r| r.pos_rmse_m),
                vel_rmse_mps: mean(&|r| r.vel_rmse_mps),
                max_pos_err_m: max_err,
                anees_mean: anees.iter().sum::<f64>() / anees.len() as f64,
                anees_max: anees.iter().copied().fold(f64::NAN, f64::max),
            }
        })
        .collect();
    Ok(Cell {
        scenario: scenario_name.to_string(),
        fault: fault_name.to_string(),
        fault_spec: *fault,
        window_s: window,
        estimators: summaries,
    })
}

/// Why the study could not run.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum RobustnessError {
    /// A run was refused (scenario, streams).
    #[error("{0}")]
    Pipeline(#[from] PipelineError),
    /// The worker pool could not start.
    #[error("could not start {jobs} worker threads: {source}")]
    Pool {
        /// Requested threads.
        jobs: usize,
        /// Rayon's error.
        source: rayon::ThreadPoolBuildError,
    },
    /// The report could not be written.
    #[error("could not write {path}: {source}")]
    Write {
        /// The report's path.
        path: std::path::PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
}

/// The whole study: every scenario × fault cell.
pub fn run_study(
    cfg: &RobustnessConfig,
    scenarios: &[(&str, SimScenario)],
) -> Result<Vec<Cell>, RobustnessError> {
    let jobs = cfg.jobs.max(1);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs)
        .build()
        .map_err(|source| RobustnessError::Pool { jobs, source })?;
    let faults = standard_faults();
    let estimators = standard_estimators();
    pool.install(|| {
        let mut cells = Vec::new();
        for (sname, sc) in scenarios {
            for (fname, fault) in &faults {
                cells.push(run_cell(cfg, sname, sc, fname, fault, &estimators)?);
            }
        }
        Ok(cells)
    })
}

/// Runs the study on the thesis scenarios `straight` and `circle` and
/// writes the report to `out` atomically; returns the cells.
pub fn write_report(
    cfg: &RobustnessConfig,
    out: &std::path::Path,
    command: &str,
) -> Result<Vec<Cell>, RobustnessError> {
    let scenarios = [
        ("straight", vdbench_sim::presets::straight()),
        ("circle", vdbench_sim::presets::circle()),
    ];
    let cells = run_study(cfg, &scenarios)?;
    let md = to_markdown(cfg, &cells, command);
    vdbench_sweep::write_atomic(out, md.as_bytes()).map_err(|source| RobustnessError::Write {
        path: out.to_path_buf(),
        source,
    })?;
    Ok(cells)
}

/// What each estimator name of the report means.
const ESTIMATOR_NOTES: [(&str, &str); 12] = [
    ("cascade", "the thesis cascade, defaults (SPEC §3)"),
    ("cascade-gated", "the thesis cascade with the χ² gate on fixes and pseudo-measurements"),
    ("cascade-improved", "`CascadeParams::improved()` (crate README, \"Variants\"): update limiting, `fresh_only`, twist rows `body_posterior_per_fix`"),
    ("cascade-honest", "`CascadeParams::outage_honest()`: improved preset with twist rows `body_posterior_since_fix`"),
    ("cascade-honest-gated", "cascade-honest with the gate"),
    ("naive-ca", "map-frame CA filter, defaults (SPEC §4)"),
    ("naive-ca-gated", "naive-ca with the gate"),
    ("naive-ca-honest", "`NaiveCaParams::outage_honest()`: GNSS rows with update limiting (binary, G_max = ∞)"),
    ("naive-ca-honest-gated", "naive-ca-honest with the gate"),
    ("ins-ekf", "loosely coupled INS/GNSS EKF, defaults (SPEC §4)"),
    ("ins-ekf-gated", "ins-ekf with the gate (PX4-EKF2-like)"),
    ("ins-rts", "ins-ekf + RTS smoother (offline)"),
];

fn fmt(x: f64, digits: usize) -> String {
    if x.is_finite() {
        format!("{x:.digits$}")
    } else {
        "–".into()
    }
}

/// Finds a summary.
fn find<'c>(
    cells: &'c [Cell],
    scenario: &str,
    fault: &str,
    est: &str,
) -> Option<&'c EstimatorSummary> {
    cells
        .iter()
        .find(|c| c.scenario == scenario && c.fault == fault)?
        .estimators
        .iter()
        .find(|e| e.name == est)
}

/// The report as Markdown; `command` is the command that regenerates it.
pub fn to_markdown(cfg: &RobustnessConfig, cells: &[Cell], command: &str) -> String {
    let mut out = String::new();
    let push = |out: &mut String, s: &str| {
        out.push_str(s);
        out.push('\n');
    };
    push(&mut out, "# Robustness under GNSS and IMU faults");
    push(&mut out, "");
    push(&mut out, &format!("Generated by `{command}` — do not edit by hand; the numbers change only with the code."));
    push(&mut out, "");
    push(&mut out, &format!(
        "Setup: the thesis scenarios `straight` and `circle` (SPEC §7) stretched to {} s with their forcing held to the end; \
         default sensors (GNSS 2.5 m at 1 Hz, IMU at 20 Hz); every estimator assumes the true white-noise σ and knows nothing of the fault. \
         {} seeds per cell ({}–{}, the same seeds in every cell).",
        cfg.duration_s, cfg.seeds, cfg.first_seed, cfg.first_seed + cfg.seeds.saturating_sub(1)
    ));
    push(&mut out, "");
    push(&mut out, "Columns: mean position and velocity RMSE over the seeds (SPEC §5 metrics); the position RMSE relative to the same estimator's clean run; \
        the largest position error of any run at any time; the position NEES in the fault's window averaged over the seeds at each iteration time \
        (ANEES; 2 for a consistent filter, 2 dof), its mean and its maximum over the window. \
        The window is the outage for outages, from the step to the end for the bias step, and from {settle} s to the end otherwise.".replace("{settle}", &cfg.settle_s.to_string()).as_str());
    push(&mut out, "");
    push(&mut out, "Gate: `gate = { chi2 = 13.82, reset_after_s = 5 }` (`vdbench_estimator::gate`): χ² test on each fix (and the cascade's velocity pseudo-measurements), \
        0.999 quantile for 2 dof; reset to the measurement after 5 s of consecutive rejections; initialisation on two agreeing fixes. No estimator gates by default.");
    push(&mut out, "");
    push(&mut out, "| estimator | what |");
    push(&mut out, "|---|---|");
    for (n, what) in ESTIMATOR_NOTES {
        push(&mut out, &format!("| {n} | {what} |"));
    }
    push(&mut out, "");
    push(&mut out, "## Findings");
    push(&mut out, "");
    for sc in ["straight", "circle"] {
        if let (Some(g), Some(gc), Some(u), Some(uc)) = (
            find(cells, sc, "outliers_5pct_50m", "ins-ekf-gated"),
            find(cells, sc, "clean", "ins-ekf-gated"),
            find(cells, sc, "outliers_5pct_50m", "ins-ekf"),
            find(cells, sc, "clean", "ins-ekf"),
        ) {
            push(&mut out, &format!(
                "* {sc}, 5 % × 50 m outliers: ins-ekf position RMSE {} m = {}× its clean run ungated; gated {} m = {}× its clean run (gated clean {} m).",
                fmt(u.pos_rmse_m, 2), fmt(u.pos_rmse_m / uc.pos_rmse_m, 2), fmt(g.pos_rmse_m, 2), fmt(g.pos_rmse_m / gc.pos_rmse_m, 2), fmt(gc.pos_rmse_m, 2)
            ));
        }
        let line: Vec<String> = [
            "cascade",
            "cascade-improved",
            "cascade-honest",
            "naive-ca",
            "naive-ca-honest",
            "ins-ekf",
        ]
        .iter()
        .filter_map(|e| {
            find(cells, sc, "outage_120s", e).map(|s| format!("{e} {}", fmt(s.anees_max, 1)))
        })
        .collect();
        if !line.is_empty() {
            push(
                &mut out,
                &format!(
                    "* {sc}, 120 s outage, largest ANEES during the outage: {}.",
                    line.join(", ")
                ),
            );
        }
    }
    push(&mut out, "");
    for c in cells {
        push(&mut out, &format!("## {} — {}", c.scenario, c.fault));
        push(&mut out, "");
        push(
            &mut out,
            &format!(
                "{}; NEES window [{}, {}) s.",
                c.fault_spec.describe(),
                c.window_s.0,
                c.window_s.1
            ),
        );
        push(&mut out, "");
        push(&mut out, "| estimator | pos RMSE [m] | × clean | vel RMSE [m/s] | largest error [m] | ANEES mean | ANEES max |");
        push(&mut out, "|---|---:|---:|---:|---:|---:|---:|");
        for e in &c.estimators {
            let clean =
                find(cells, &c.scenario, "clean", &e.name).map_or(f64::NAN, |s| s.pos_rmse_m);
            push(
                &mut out,
                &format!(
                    "| {} | {} | {} | {} | {} | {} | {} |",
                    e.name,
                    fmt(e.pos_rmse_m, 2),
                    fmt(e.pos_rmse_m / clean, 2),
                    fmt(e.vel_rmse_mps, 3),
                    fmt(e.max_pos_err_m, 1),
                    fmt(e.anees_mean, 1),
                    fmt(e.anees_max, 1)
                ),
            );
        }
        push(&mut out, "");
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn imu(t_s: f64) -> ImuSample {
        ImuSample {
            t_s,
            psi_rad: 0.0,
            r_radps: 0.1,
            ax_mps2: 1.0,
            ay_mps2: 0.0,
            imu3d: None,
        }
    }

    #[test]
    fn bias_step_adds_from_its_time_on() {
        let f = Fault::ImuBiasStep {
            t_s: 1.0,
            accel_mps2: [0.5, -0.25],
            gyro_radps: 0.01,
        };
        let mut s = [imu(0.95), imu(1.0), imu(1.05)];
        f.apply_imu(&mut s);
        assert_eq!((s[0].ax_mps2, s[0].ay_mps2, s[0].r_radps), (1.0, 0.0, 0.1));
        for x in &s[1..] {
            assert_eq!((x.ax_mps2, x.ay_mps2, x.r_radps), (1.5, -0.25, 0.1 + 0.01));
        }
    }

    #[test]
    fn nees_and_largest_error_by_hand() {
        // P = diag(4, 1), error (2, 1): NEES 4/4 + 1/1 = 2; |e| = √5.
        let truth = [TruthSample {
            t_s: 0.5,
            ..TruthSample::default()
        }];
        let est = Estimate {
            t_s: 0.5,
            x_m: 2.0,
            y_m: 1.0,
            pos_cov: [[4.0, 0.0], [0.0, 1.0]],
            ..Estimate::nan(0.5)
        };
        let (max_err, nees) = trace_stats(&[est], &truth, 20.0, (0.0, 1.0), 20);
        assert!((max_err - 5f64.sqrt()).abs() < 1e-15);
        assert_eq!(nees[10], 2.0);
        assert!(nees[9].is_nan());
        assert!(nees2([1.0, 0.0], [[0.0, 0.0], [0.0, 1.0]]).is_nan());
    }

    #[test]
    fn stretched_holds_the_forcing_and_windows_follow_the_fault() {
        let s = stretched(&vdbench_sim::presets::circle(), 240.0);
        assert_eq!(s.sim.duration_s, 240.0);
        assert_eq!(s.forcing[0].t_end_s, 240.0);
        let faults = standard_faults();
        assert_eq!(faults[2].1.window(10.0, 240.0), (60.0, 180.0));
        assert_eq!(faults[3].1.window(10.0, 240.0), (10.0, 240.0));
        assert_eq!(faults[5].1.window(10.0, 240.0), (60.0, 240.0));
    }

    /// Same seeds, same numbers, for any thread count (one short cell).
    #[test]
    fn a_cell_is_identical_for_one_and_two_threads() {
        let cfg = |jobs| RobustnessConfig {
            seeds: 2,
            duration_s: 30.0,
            jobs,
            ..RobustnessConfig::default()
        };
        let ests: Vec<_> = standard_estimators().into_iter().take(3).collect();
        let fault = Fault::Outage {
            start_s: 10.0,
            end_s: 20.0,
        };
        let sc = vdbench_sim::presets::straight();
        let cell = |jobs| {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(jobs)
                .build()
                .unwrap();
            pool.install(|| run_cell(&cfg(jobs), "straight", &sc, "o", &fault, &ests).unwrap())
        };
        let (a, b) = (cell(1), cell(2));
        assert_eq!(a, b);
        assert!(a
            .estimators
            .iter()
            .all(|e| e.pos_rmse_m.is_finite() && e.anees_max > 0.0));
    }
}
