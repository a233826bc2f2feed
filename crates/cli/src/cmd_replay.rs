//! `vdbench replay LOG`: run every estimator on a recorded GNSS + IMU log and
//! score it against the log's RTK reference, with the metrics of simulation
//! (SPEC §5) and the files of `vdbench run` (SPEC §6).
//!
//! The experiment (issue "Real-log replay"):
//!
//! 1. The log goes through the replay front end ([`vdbench_replay::load_drive`]):
//!    repeated rows dropped, levelled from the static start, gyro bias
//!    removed, block-averaged to 20 Hz, mount yaw fitted, heading per
//!    `--heading`.
//! 2. The cm-level RTK track is degraded to the receiver the estimators are
//!    meant for ([`vdbench_replay::degrade`]: 1 Hz, 2.5 m white noise by
//!    default, SPEC Table 3), one independent draw per noise seed.
//! 3. Every estimator runs on (degraded GNSS, IMU) and is scored against the
//!    full-rate RTK reference, interpolated to each estimate's time
//!    ([`vdbench_sweep::pipeline::score_streams`]).
//!
//! What the estimators are told about their sensors ([`SensorNoise`]): the
//! GNSS σ is the injected one; the IMU σ's are estimated from the static
//! start (`--imu-noise static`, the default), from the in-motion residual
//! against the reference, or SPEC Table 3's values; the heading σ is
//! `--heading-sigma-deg` (SPEC Table 3's 5° by default). The output says
//! which.
//!
//! Everything here is deterministic per seed: seeds run in parallel (rayon)
//! and are collected in seed order.

use anyhow::{Context, Result};
use rayon::prelude::*;
use std::fmt::Write as _;
use std::io::Write as _;
use std::path::{Path, PathBuf};
use vdbench_estimator::cascade::CascadeParams;
use vdbench_estimator::ins_ekf::{BiasStates, InsEkfParams};
use vdbench_estimator::naive_ca::NaiveCaParams;
use vdbench_estimator::{EstimatorConfig, SensorNoise};
use vdbench_replay::{
    degrade, detect_format, process_drive, read_drive, DegradeParams, FrontEndOptions,
    GradeCompensation, HeadingSource, RawDrive, ReplayData, ReplayError,
};
use vdbench_sweep::metrics::{Metrics, MetricsConfig, RunResult, METRIC_COUNT, METRIC_NAMES};
use vdbench_sweep::pipeline::EstimateTraces;
use vdbench_sweep::stats::{paired_difference, Summary};
use vdbench_sweep::write_atomic;
use vdbench_types::{wrap_angle, GnssFix, ImuSample, TruthSample};

use crate::config::estimators::{ResolvedEstimators, ESTIMATOR_NAMES};
use crate::output;
use crate::UsageError;

/// `--help` text after the options.
const AFTER_HELP: &str = "\
Estimator names: cascade, naive-ca, ins-ekf, ins-rts; cascade-b<β> is the cascade
with open-loop velocity bias β (SPEC §3.3), e.g. cascade-b1.35; ins-ekf-bias and
ins-rts-bias add accelerometer and gyro bias states (their σ's from --config).
es-ins is the error-state INS for real robots (3D attitude, biases, gated GNSS,
NHC and ZUPT with --vehicle wheeled); es-ins-no3d, -nobias, -nonhc, -nozupt and
-nogate switch one part off each (its ablation).

Writes into the output directory (created if needed; files replaced atomically):
  truth.csv, truth.tum      the RTK reference interpolated to the IMU times
  gnss.csv, imu.csv         the degraded GNSS and the front end's IMU stream
  estimates/<name>.csv, estimates/<name>.tum, metrics.json   (first seed)
  summary.json              with --seeds N: mean, std, median, 95 % CI per metric
  frontend.txt              the front end's notes

Examples:
  vdbench replay ../shared/data/rtklibexplorer_drive_0708
  vdbench replay ../shared/data/rtklibexplorer_drive_0708 --max-duration 60 --estimators ins-ekf,cascade
  vdbench replay ../shared/data/rtklibexplorer_drive_0708 --estimators es-ins --vehicle wheeled --seeds 100
  vdbench replay ../shared/data/rtklibexplorer_drive_0708 --seeds 50 --gauss-markov 1.5,30 --outage 200,215
  vdbench replay ../shared/data/rtklibexplorer_drive_0708 --seeds 50 \\
      --estimators cascade,cascade-b1.35,naive-ca,ins-ekf,ins-rts \\
      --compare-sim scenarios/slalom.toml --report results/REAL_DATA.md

Exit status: 0 success, 2 invalid input (arguments, malformed log files), 1 other failures.";

/// Arguments of `vdbench replay`.
#[derive(Debug, Clone, clap::Args)]
#[command(after_help = AFTER_HELP)]
pub struct ReplayArgs {
    /// The log: a directory (or a file in it) holding gnss.csv + imu.csv
    /// [+ reference.csv], or an RTKLIB .pos with a raw IMU capture and its .tag.
    #[arg(value_name = "LOG_DIR|FILE")]
    pub log: PathBuf,
    /// Output directory (default: results/runs/replay-NAME/, NAME = the log directory's name).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Seed of the degraded-GNSS noise (and of the reference-heading noise);
    /// the same seed gives the same bits. Default 1.
    #[arg(long, value_name = "N", conflicts_with = "seeds")]
    pub seed: Option<u64>,
    /// Monte Carlo: run seeds 1..=N and print mean and 95 % CI per estimator
    /// and metric; the files of seed 1 are written.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u64).range(1..=100_000))]
    pub seeds: Option<u64>,
    /// Comma-separated estimators to run (default: --config's estimators.run,
    /// else cascade,naive-ca,ins-ekf,ins-rts).
    #[arg(long, value_name = "LIST", value_delimiter = ',')]
    pub estimators: Option<Vec<String>>,
    /// Take the estimator parameters (and estimators.run) from this scenario
    /// file's [estimators] table; the rest of the file is not used.
    #[arg(long, value_name = "SCENARIO")]
    pub config: Option<PathBuf>,
    /// Keep only the first S seconds of the log (after the common start).
    #[arg(long, value_name = "S")]
    pub max_duration: Option<f64>,
    /// White noise added to the RTK track, per axis [m]; also the σ the
    /// estimators assume (with --gauss-markov: the root sum of squares).
    #[arg(long, value_name = "M", default_value_t = 2.5)]
    pub gnss_sigma: f64,
    /// Rate of the degraded GNSS [Hz] (at most the RTK rate).
    #[arg(long, value_name = "HZ", default_value_t = 1.0)]
    pub gnss_rate: f64,
    /// Add a first-order Gauss–Markov GNSS error: stationary σ [m], correlation time τ [s].
    #[arg(long, value_name = "SIGMA,TAU", value_parser = parse_pair)]
    pub gauss_markov: Option<(f64, f64)>,
    /// Drop the degraded fixes in [T0, T1) seconds after the log's start (repeatable).
    #[arg(long, value_name = "T0,T1", value_parser = parse_pair)]
    pub outage: Vec<(f64, f64)>,
    /// Replace this fraction of the degraded fixes by outliers this far from
    /// the truth in a random direction, e.g. `0.05,30` (5 % at 30 m).
    #[arg(long, value_name = "FRACTION,M", value_parser = parse_pair)]
    pub outliers: Option<(f64, f64)>,
    /// Heading the estimators see: the gyro integrated and seeded from the
    /// GNSS course, or the reference heading plus N(0, --heading-sigma-deg).
    #[arg(long, value_enum, default_value_t = HeadingChoice::Gyro)]
    pub heading: HeadingChoice,
    /// Heading σ the estimators assume [°] (SPEC Table 3: 5); with
    /// `--heading reference` also the noise added to the reference heading.
    #[arg(long, value_name = "DEG", default_value_t = 5.0)]
    pub heading_sigma_deg: f64,
    /// Where the estimators' accelerometer and gyro σ come from.
    #[arg(long, value_enum, default_value_t = ImuNoiseChoice::Spec)]
    pub imu_noise: ImuNoiseChoice,
    /// Accelerometer σ the estimators assume [m/s²], replacing --imu-noise's.
    #[arg(long, value_name = "MPS2")]
    pub accel_sigma: Option<f64>,
    /// Gyro σ the estimators assume [°/s], replacing --imu-noise's.
    #[arg(long, value_name = "DPS")]
    pub gyro_sigma_dps: Option<f64>,
    /// Road-grade compensation of the forward specific force: none (the
    /// planar model's limit), or g·sin θ from the reference's vertical
    /// velocity (semi-synthetic).
    #[arg(long, value_enum, default_value_t = GradeChoice::None)]
    pub grade: GradeChoice,
    /// Exclude the first S seconds from every metric.
    #[arg(long, value_name = "S", default_value_t = 0.0)]
    pub warmup: f64,
    /// Worker threads for --seeds (default: all cores).
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u64).range(1..=1024))]
    pub jobs: Option<u64>,
    /// Also write a Markdown report of the run (front end, table, thesis and
    /// simulation comparison) to FILE.
    #[arg(long, value_name = "FILE")]
    pub report: Option<PathBuf>,
    /// With --report: also run each single-choice variant (grade, IMU σ
    /// source, heading source) over the same seeds and tabulate them.
    #[arg(long, requires = "report")]
    pub ablation: bool,
    /// Run this simulated scenario with the same estimators and seeds and
    /// compare it in the report (repeatable).
    #[arg(long = "compare-sim", value_name = "SCENARIO")]
    pub compare_sim: Vec<PathBuf>,
    /// Also draw the path (map) and the body velocities of the first seed.
    #[arg(long)]
    pub plot: bool,
    /// The vehicle, for `es-ins`: `wheeled` switches its non-holonomic
    /// constraint and zero-velocity updates on, `free` off (the default
    /// of `[estimators.es-ins]`); left out, `--config`'s values hold.
    #[arg(long, value_enum, value_name = "KIND")]
    pub vehicle: Option<VehicleChoice>,
}

/// The vehicle of `--vehicle`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum VehicleChoice {
    /// A car or wheeled robot: no sideslip, no vertical body velocity; stops are stops.
    Wheeled,
    /// Anything else (a boat, a walking or flying robot, the simulator's swaying robot).
    Free,
}

/// `es-ins` ablation names: each switches one part off
/// (`--estimators es-ins,es-ins-no3d,…`).
pub const ES_INS_ABLATIONS: [(&str, &str); 5] = [
    (
        "-no3d",
        "level attitude from the planar channels (no 3D attitude)",
    ),
    ("-nobias", "no bias states"),
    ("-nonhc", "no non-holonomic constraint"),
    ("-nozupt", "no zero-velocity updates"),
    ("-nogate", "no GNSS innovation gate (and so no reset)"),
];

/// Applies `--vehicle` to every `es-ins` configuration (before the
/// ablation suffixes, which [`resolve_estimators`] already applied, so an
/// `es-ins-nonhc` stays without NHC).
pub fn apply_vehicle(estimators: &mut [NamedEstimator], vehicle: Option<VehicleChoice>) {
    let Some(vehicle) = vehicle else { return };
    for e in estimators {
        if let EstimatorConfig::EsIns(p) = &mut e.config {
            let on = vehicle == VehicleChoice::Wheeled;
            p.nhc = on && !e.name.contains("-nonhc");
            p.zupt = on && !e.name.contains("-nozupt");
        }
    }
}

/// The heading source of `--heading`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum HeadingChoice {
    /// Gyro z integrated, seeded from the GNSS course once above 3 m/s.
    Gyro,
    /// The reference (RTK course) heading plus white noise (semi-synthetic).
    Reference,
}

/// Road-grade handling (`--grade`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum GradeChoice {
    /// Leave a_x as levelled: on a grade θ it carries g·sin θ.
    None,
    /// Subtract g·sin θ, θ from the reference's vertical velocity (semi-synthetic).
    Reference,
}

/// The source of the estimators' IMU σ (`--imu-noise`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum ImuNoiseChoice {
    /// Standard deviation over the front end's static window (sensor noise at rest).
    Static,
    /// RMS of IMU − reference while moving (≥ 2 m/s): sensor noise plus what
    /// the planar model leaves out (grade, vibration, lever arm).
    Residual,
    /// SPEC Table 3: 0.6 m/s², 5 °/s.
    Spec,
}

/// Speed above which IMU residuals against the reference are taken [m/s]
/// (the front end's mount-yaw fit uses the same).
const RESIDUAL_MIN_SPEED_MPS: f64 = 2.0;
/// Speed above which the reference heading (the RTK course) is trusted for
/// scoring the heading source [m/s] (the gyro seed's own threshold).
const HEADING_CHECK_MIN_SPEED_MPS: f64 = 3.0;

/// Parses `A,B` into two finite numbers (for `--gauss-markov`, `--outage`).
pub fn parse_pair(s: &str) -> std::result::Result<(f64, f64), String> {
    let parts: Vec<&str> = s.split(',').map(str::trim).collect();
    let [a, b] = parts.as_slice() else {
        return Err(format!("expected two numbers `A,B`, got `{s}`"));
    };
    let num = |t: &str| {
        t.parse::<f64>()
            .ok()
            .filter(|v| v.is_finite())
            .ok_or_else(|| format!("`{t}` is not a finite number"))
    };
    Ok((num(a)?, num(b)?))
}

/// One estimator of a replay: its output name and configuration.
#[derive(Debug, Clone, PartialEq)]
pub struct NamedEstimator {
    /// Output name (files, tables): a name of [`ESTIMATOR_NAMES`] or `cascade-b<β>`.
    pub name: String,
    /// What to build.
    pub config: EstimatorConfig,
}

/// The estimator parameters used when no `--config` is given: every
/// estimator crate's own defaults.
pub fn default_estimator_params() -> ResolvedEstimators {
    ResolvedEstimators {
        cascade: CascadeParams::default(),
        naive_ca: NaiveCaParams::default(),
        ins_ekf: InsEkfParams::default(),
        es_ins: vdbench_estimator::es_ins::EsInsParams::default(),
    }
}

/// Resolves output names to configurations: a name of [`ESTIMATOR_NAMES`]
/// takes `base`'s parameters; `cascade-b<β>` is `base`'s cascade with
/// `beta = β` (finite, > 0); `ins-ekf-bias` / `ins-rts-bias` are `base`'s
/// ins-ekf / ins-rts with accelerometer and gyro bias states (their
/// initial σ and random walks from `base`). Names must be unique.
pub fn resolve_estimators(
    names: &[String],
    base: &ResolvedEstimators,
) -> std::result::Result<Vec<NamedEstimator>, UsageError> {
    if names.is_empty() {
        return Err(UsageError("--estimators: the list is empty".into()));
    }
    let unknown = |name: &str| {
        UsageError(format!(
            "--estimators: unknown estimator `{name}`; allowed: {}, cascade-b<β>, ins-ekf-bias, ins-rts-bias, es-ins{{{}}}",
            ESTIMATOR_NAMES.join(", "),
            ES_INS_ABLATIONS.map(|(s, _)| s).join(",")
        ))
    };
    let mut out: Vec<NamedEstimator> = Vec::with_capacity(names.len());
    for name in names {
        if out.iter().any(|e| &e.name == name) {
            return Err(UsageError(format!(
                "--estimators: `{name}` is listed twice (each estimator runs once)"
            )));
        }
        let config = if let Some(beta) = name.strip_prefix("cascade-b") {
            let beta: f64 = beta
                .parse()
                .ok()
                .filter(|b: &f64| b.is_finite() && *b > 0.0)
                .ok_or_else(|| {
                    UsageError(format!(
                        "--estimators: `{name}`: β must be a finite number > 0, e.g. cascade-b1.35"
                    ))
                })?;
            EstimatorConfig::Cascade(CascadeParams {
                beta,
                ..base.cascade.clone()
            })
        } else if let Some(suffix) = name.strip_prefix("es-ins").filter(|s| !s.is_empty()) {
            let mut p = base.es_ins.clone();
            match ES_INS_ABLATIONS.iter().position(|(s, _)| *s == suffix) {
                Some(0) => p.attitude = vdbench_estimator::es_ins::Attitude::Level,
                Some(1) => p.bias_states = false,
                Some(2) => p.nhc = false,
                Some(3) => p.zupt = false,
                Some(4) => p.gnss_gate_chi2 = f64::INFINITY,
                _ => return Err(unknown(name)),
            }
            EstimatorConfig::EsIns(p)
        } else if let Some(plain) = name.strip_suffix("-bias") {
            let ins = InsEkfParams {
                bias_states: BiasStates::AccelAndGyro,
                ..base.ins_ekf.clone()
            };
            match plain {
                "ins-ekf" => EstimatorConfig::InsEkf(ins),
                "ins-rts" => EstimatorConfig::InsRts(ins),
                _ => return Err(unknown(name)),
            }
        } else {
            base.config(name).ok_or_else(|| unknown(name))?
        };
        out.push(NamedEstimator {
            name: name.clone(),
            config,
        });
    }
    Ok(out)
}

/// IMU noise σ's estimated from one stream, with the window they came from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImuNoiseEstimate {
    /// Accelerometer σ per axis: √(½(s²_ax + s²_ay)) [m/s²].
    pub accel_sigma_mps2: f64,
    /// Gyro yaw-rate σ [rad/s].
    pub gyro_sigma_radps: f64,
    /// Samples used.
    pub samples: usize,
}

/// Sample standard deviation (n − 1) of `values`; NaN for fewer than 2.
pub fn sample_std(values: impl IntoIterator<Item = f64>) -> f64 {
    let v: Vec<f64> = values.into_iter().collect();
    if v.len() < 2 {
        return f64::NAN;
    }
    let n = v.len() as f64;
    let mean = v.iter().sum::<f64>() / n;
    (v.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / (n - 1.0)).sqrt()
}

/// Root mean square of `values`; NaN when empty.
pub fn rms(values: impl IntoIterator<Item = f64>) -> f64 {
    let (sum, n) = values
        .into_iter()
        .fold((0.0, 0usize), |(s, n), x| (s + x * x, n + 1));
    if n == 0 {
        f64::NAN
    } else {
        (sum / n as f64).sqrt()
    }
}

/// Accelerometer and gyro σ over the samples with `t_s` in `[t0, t1]`: the
/// sample standard deviation of a_x, a_y (pooled) and r. At rest these are
/// the sensor's white noise at the estimator rate (the mean is a bias the
/// front end removed or the levelling absorbed).
pub fn static_imu_noise(imu: &[ImuSample], window_s: [f64; 2]) -> ImuNoiseEstimate {
    let inside: Vec<&ImuSample> = imu
        .iter()
        .filter(|s| s.t_s >= window_s[0] && s.t_s <= window_s[1])
        .collect();
    let sx = sample_std(inside.iter().map(|s| s.ax_mps2));
    let sy = sample_std(inside.iter().map(|s| s.ay_mps2));
    ImuNoiseEstimate {
        accel_sigma_mps2: (0.5 * (sx * sx + sy * sy)).sqrt(),
        gyro_sigma_radps: sample_std(inside.iter().map(|s| s.r_radps)),
        samples: inside.len(),
    }
}

/// IMU − reference residuals while the reference moves at ≥ `min_speed_mps`
/// (`reference` interpolated at the IMU times, one per sample, as
/// [`ReplayData::reference_at_imu_times`] gives it): RMS of a_x and a_y
/// (pooled) and of r. Includes everything the planar model leaves out.
pub fn residual_imu_noise(
    imu: &[ImuSample],
    reference: &[TruthSample],
    min_speed_mps: f64,
) -> ImuNoiseEstimate {
    let pairs: Vec<(&ImuSample, &TruthSample)> = paired(imu, reference)
        .filter(|(_, r)| r.u_mps.hypot(r.v_mps) >= min_speed_mps)
        .collect();
    let ax = rms(pairs.iter().map(|(s, r)| s.ax_mps2 - r.ax_mps2));
    let ay = rms(pairs.iter().map(|(s, r)| s.ay_mps2 - r.ay_mps2));
    ImuNoiseEstimate {
        accel_sigma_mps2: (0.5 * (ax * ax + ay * ay)).sqrt(),
        gyro_sigma_radps: rms(pairs.iter().map(|(s, r)| s.r_radps - r.r_radps)),
        samples: pairs.len(),
    }
}

/// Pairs IMU samples with reference samples at the same time (both sorted;
/// the reference holds a subset of the IMU times).
fn paired<'a>(
    imu: &'a [ImuSample],
    reference: &'a [TruthSample],
) -> impl Iterator<Item = (&'a ImuSample, &'a TruthSample)> {
    let mut j = 0;
    imu.iter().filter_map(move |s| {
        while j < reference.len() && reference[j].t_s < s.t_s - 1e-9 {
            j += 1;
        }
        reference
            .get(j)
            .filter(|r| (r.t_s - s.t_s).abs() <= 1e-9)
            .map(|r| (s, r))
    })
}

/// Speed above which straight driving is scored for the bias check [m/s].
const STRAIGHT_MIN_SPEED_MPS: f64 = 5.0;
/// Yaw rate below which driving counts as straight (2 °/s) [rad/s].
const STRAIGHT_MAX_YAW_RATE_RADPS: f64 = 0.034_906_585_039_886_59;

/// Mean IMU − reference (a_x, a_y) over the samples where the reference
/// moves at ≥ `min_speed_mps` and the gyro reads |r| < `max_yaw_rate_radps`,
/// and the number of such samples ((NaN, NaN) without any).
pub fn straight_bias(
    imu: &[ImuSample],
    reference: &[TruthSample],
    min_speed_mps: f64,
    max_yaw_rate_radps: f64,
) -> ([f64; 2], usize) {
    let (sx, sy, n) = paired(imu, reference)
        .filter(|(s, r)| {
            r.u_mps.hypot(r.v_mps) >= min_speed_mps && s.r_radps.abs() < max_yaw_rate_radps
        })
        .fold((0.0, 0.0, 0usize), |(x, y, n), (s, r)| {
            (x + s.ax_mps2 - r.ax_mps2, y + s.ay_mps2 - r.ay_mps2, n + 1)
        });
    if n == 0 {
        ([f64::NAN; 2], 0)
    } else {
        ([sx / n as f64, sy / n as f64], n)
    }
}

/// Reference speed below which the car counts as stopped [m/s].
const STOP_MAX_SPEED_MPS: f64 = 0.1;

/// Mean (a_x, a_y) over the samples where the reference is slower than
/// `max_speed_mps`, counting only after it first reached 1 m/s (the static
/// start is where the levelling was taken, so it reads ≈0 by construction),
/// and the number of such samples ((NaN, NaN) without any).
pub fn stop_mean(
    imu: &[ImuSample],
    reference: &[TruthSample],
    max_speed_mps: f64,
) -> ([f64; 2], usize) {
    let mut moved = false;
    let (sx, sy, n) = paired(imu, reference)
        .filter(|(_, r)| {
            let speed = r.u_mps.hypot(r.v_mps);
            moved |= speed >= 1.0;
            moved && speed < max_speed_mps
        })
        .fold((0.0, 0.0, 0usize), |(x, y, n), (s, _)| {
            (x + s.ax_mps2, y + s.ay_mps2, n + 1)
        });
    if n == 0 {
        ([f64::NAN; 2], 0)
    } else {
        ([sx / n as f64, sy / n as f64], n)
    }
}

/// RMS of the wrapped heading error of the IMU stream against the reference
/// while it moves at ≥ `min_speed_mps` (where the course is the heading) [rad].
pub fn heading_error_rms_rad(
    imu: &[ImuSample],
    reference: &[TruthSample],
    min_speed_mps: f64,
) -> f64 {
    rms(paired(imu, reference)
        .filter(|(_, r)| r.u_mps.hypot(r.v_mps) >= min_speed_mps)
        .map(|(s, r)| wrap_angle(s.psi_rad - r.psi_rad)))
}

/// The sensor description the estimators get, and where each value came from.
#[derive(Debug, Clone, PartialEq)]
pub struct AssumedNoise {
    /// What the estimators are built for.
    pub noise: SensorNoise,
    /// One line per source, for the output.
    pub provenance: Vec<String>,
}

/// Everything the replay measured about the front end's IMU stream.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImuFacts {
    /// σ over the static window (None without one).
    pub static_noise: Option<ImuNoiseEstimate>,
    /// The static window \[s\].
    pub static_window_s: Option<[f64; 2]>,
    /// In-motion residual against the reference.
    pub residual: ImuNoiseEstimate,
    /// Heading error RMS of the stream against the reference while moving \[rad\].
    pub heading_error_rms_rad: f64,
    /// Mean IMU − reference specific force (a_x, a_y) while driving straight
    /// (≥ 5 m/s, |r| < 2 °/s): an accelerometer bias the static start did
    /// not show (road camber, a different attitude than the parking spot) [m/s²].
    pub straight_bias_mps2: [f64; 2],
    /// Samples behind `straight_bias_mps2`.
    pub straight_samples: usize,
    /// Mean levelled (a_x, a_y) at the stops after the car first moved
    /// (reference speed < 0.1 m/s): a stop on a slope reads g·sin θ, which
    /// no grade compensation removes (θ is undefined at rest) [m/s²].
    pub stop_mean_mps2: [f64; 2],
    /// Time stopped behind `stop_mean_mps2` \[s\].
    pub stop_duration_s: f64,
    /// Largest |r| of the IMU stream [rad/s].
    pub max_yaw_rate_radps: f64,
}

impl ImuFacts {
    /// Measures the stream of `data`.
    pub fn measure(data: &ReplayData, reference_at_imu: &[TruthSample]) -> Self {
        let static_window_s = data.report.static_window_s;
        let straight = straight_bias(
            &data.imu,
            reference_at_imu,
            STRAIGHT_MIN_SPEED_MPS,
            STRAIGHT_MAX_YAW_RATE_RADPS,
        );
        let stops = stop_mean(&data.imu, reference_at_imu, STOP_MAX_SPEED_MPS);
        Self {
            static_noise: static_window_s.map(|w| static_imu_noise(&data.imu, w)),
            static_window_s,
            residual: residual_imu_noise(&data.imu, reference_at_imu, RESIDUAL_MIN_SPEED_MPS),
            heading_error_rms_rad: heading_error_rms_rad(
                &data.imu,
                reference_at_imu,
                HEADING_CHECK_MIN_SPEED_MPS,
            ),
            straight_bias_mps2: straight.0,
            straight_samples: straight.1,
            stop_mean_mps2: stops.0,
            stop_duration_s: stops.1 as f64 / data.report.imu_rate_hz,
            max_yaw_rate_radps: data.imu.iter().map(|s| s.r_radps.abs()).fold(0.0, f64::max),
        }
    }
}

/// The [`SensorNoise`] the estimators assume (see the module docs).
pub fn assumed_noise(
    args: &ReplayArgs,
    facts: &ImuFacts,
    imu_rate_hz: f64,
) -> std::result::Result<AssumedNoise, UsageError> {
    let spec = SensorNoise::default();
    let mut provenance = Vec::new();
    let gm = args.gauss_markov.map_or(0.0, |g| g.0);
    let gnss_sigma_m = args.gnss_sigma.hypot(gm);
    provenance.push(if args.gauss_markov.is_some() {
        format!(
            "GNSS σ {gnss_sigma_m:.3} m = √({}² + {gm}²): the injected white and Gauss–Markov σ (the estimators model it as white)",
            args.gnss_sigma
        )
    } else {
        format!("GNSS σ {gnss_sigma_m} m: the injected white noise")
    });
    let (accel, gyro) = match (args.imu_noise, facts.static_noise, facts.static_window_s) {
        (ImuNoiseChoice::Static, Some(s), Some(w))
            if s.accel_sigma_mps2 > 0.0 && s.gyro_sigma_radps > 0.0 =>
        {
            provenance.push(format!(
                "accelerometer σ {:.4} m/s², gyro σ {:.4} °/s: estimated from the static window {:.2}–{:.2} s ({} samples at {imu_rate_hz} Hz)",
                s.accel_sigma_mps2,
                s.gyro_sigma_radps.to_degrees(),
                w[0],
                w[1],
                s.samples
            ));
            (s.accel_sigma_mps2, s.gyro_sigma_radps)
        }
        (ImuNoiseChoice::Static, _, _) => {
            return Err(UsageError(
                "--imu-noise static: the log has no usable static window (or its σ is 0); use --imu-noise residual or spec".into(),
            ))
        }
        (ImuNoiseChoice::Residual, _, _) => {
            let r = facts.residual;
            if !(r.accel_sigma_mps2 > 0.0 && r.gyro_sigma_radps > 0.0) {
                return Err(UsageError(format!(
                    "--imu-noise residual: no reference samples at ≥ {RESIDUAL_MIN_SPEED_MPS} m/s to estimate it from"
                )));
            }
            provenance.push(format!(
                "accelerometer σ {:.4} m/s², gyro σ {:.4} °/s: RMS of IMU − reference at ≥ {RESIDUAL_MIN_SPEED_MPS} m/s ({} samples; semi-synthetic: uses the reference)",
                r.accel_sigma_mps2,
                r.gyro_sigma_radps.to_degrees(),
                r.samples
            ));
            (r.accel_sigma_mps2, r.gyro_sigma_radps)
        }
        (ImuNoiseChoice::Spec, _, _) => {
            provenance.push(format!(
                "accelerometer σ {} m/s², gyro σ {:.1} °/s: SPEC Table 3 defaults",
                spec.accel_sigma_mps2,
                spec.gyro_sigma_radps.to_degrees()
            ));
            (spec.accel_sigma_mps2, spec.gyro_sigma_radps)
        }
    };
    let accel = match args.accel_sigma {
        Some(a) => {
            provenance.push(format!(
                "accelerometer σ {a} m/s²: --accel-sigma (replaces the above)"
            ));
            a
        }
        None => accel,
    };
    let gyro = match args.gyro_sigma_dps {
        Some(g) => {
            provenance.push(format!(
                "gyro σ {g} °/s: --gyro-sigma-dps (replaces the above)"
            ));
            g.to_radians()
        }
        None => gyro,
    };
    provenance.push(match args.heading {
        HeadingChoice::Gyro => format!(
            "heading σ {}°: --heading-sigma-deg (SPEC Table 3 default 5°; the gyro heading's error is a slow drift, not white noise)",
            args.heading_sigma_deg
        ),
        HeadingChoice::Reference => format!(
            "heading σ {}°: the noise added to the reference heading",
            args.heading_sigma_deg
        ),
    });
    Ok(AssumedNoise {
        noise: SensorNoise {
            gnss_sigma_m,
            gnss_rate_hz: args.gnss_rate,
            heading_sigma_rad: args.heading_sigma_deg.to_radians(),
            gyro_sigma_radps: gyro,
            accel_sigma_mps2: accel,
            imu_rate_hz,
        },
        provenance,
    })
}

/// Checks the numeric arguments clap cannot; errors name the flag.
pub fn validate_args(args: &ReplayArgs) -> std::result::Result<(), UsageError> {
    let bad = |flag: &str, value: f64, allowed: &str| {
        Err(UsageError(format!("{flag} {value}: allowed {allowed}")))
    };
    if let Some(d) = args.max_duration {
        if !(d.is_finite() && d > 0.0) {
            return bad("--max-duration", d, "a finite time > 0 s");
        }
    }
    if !(args.gnss_sigma.is_finite() && args.gnss_sigma > 0.0) {
        return bad(
            "--gnss-sigma",
            args.gnss_sigma,
            "a finite σ > 0 m (the estimators weight fixes by 1/σ²)",
        );
    }
    if !(args.gnss_rate.is_finite() && args.gnss_rate > 0.0) {
        return bad("--gnss-rate", args.gnss_rate, "a finite rate > 0 Hz");
    }
    if let Some((s, tau)) = args.gauss_markov {
        if s < 0.0 {
            return bad("--gauss-markov SIGMA", s, "σ ≥ 0 m");
        }
        if tau <= 0.0 {
            return bad("--gauss-markov TAU", tau, "τ > 0 s");
        }
    }
    for &(a, b) in &args.outage {
        if a >= b {
            return Err(UsageError(format!(
                "--outage {a},{b}: allowed T0 < T1 (seconds after the log's start)"
            )));
        }
    }
    if let Some((fraction, dist)) = args.outliers {
        if !(0.0..=1.0).contains(&fraction) {
            return bad("--outliers FRACTION", fraction, "a fraction in [0, 1]");
        }
        if dist < 0.0 {
            return bad("--outliers M", dist, "a distance ≥ 0 m");
        }
    }
    if !(args.heading_sigma_deg.is_finite() && args.heading_sigma_deg > 0.0) {
        return bad(
            "--heading-sigma-deg",
            args.heading_sigma_deg,
            "a finite σ > 0° (the estimators weight the heading by 1/σ²)",
        );
    }
    if let Some(a) = args.accel_sigma {
        if !(a.is_finite() && a > 0.0) {
            return bad("--accel-sigma", a, "a finite σ > 0 m/s²");
        }
    }
    if let Some(g) = args.gyro_sigma_dps {
        if !(g.is_finite() && g > 0.0) {
            return bad("--gyro-sigma-dps", g, "a finite σ > 0 °/s");
        }
    }
    if !(args.warmup.is_finite() && args.warmup >= 0.0) {
        return bad("--warmup", args.warmup, "a finite time ≥ 0 s");
    }
    Ok(())
}

/// A replay error is the user's input (a malformed log, an impossible
/// option): exit status 2, the message as the replay crate wrote it (file,
/// line, column).
fn input_error(e: ReplayError) -> anyhow::Error {
    UsageError(e.to_string()).into()
}

/// The front-end options of a replay with this heading seed.
fn frontend_options(args: &ReplayArgs, seed: u64) -> FrontEndOptions {
    let heading = match args.heading {
        HeadingChoice::Gyro => FrontEndOptions::default().heading,
        HeadingChoice::Reference => HeadingSource::Reference {
            noise_sigma_rad: args.heading_sigma_deg.to_radians(),
            seed,
        },
    };
    FrontEndOptions {
        heading,
        grade: match args.grade {
            GradeChoice::None => GradeCompensation::None,
            GradeChoice::Reference => GradeCompensation::FromReference,
        },
        max_duration_s: args.max_duration,
        ..FrontEndOptions::default()
    }
}

/// The degraded-GNSS parameters of the arguments.
fn degrade_params(args: &ReplayArgs) -> DegradeParams {
    DegradeParams {
        rate_hz: args.gnss_rate,
        white_sigma_m: args.gnss_sigma,
        gauss_markov: args.gauss_markov,
        outages: args.outage.clone(),
        outliers: args.outliers,
    }
}

/// The streams of one seed: with a noisy reference heading the front end
/// runs per seed (its heading noise is seeded), else once.
enum Streams {
    Shared(Box<ReplayData>),
    PerSeed(Box<RawDrive>),
}

/// What one seed produced.
struct SeedRun {
    result: RunResult,
    traces: Option<EstimateTraces>,
    gnss: Vec<GnssFix>,
}

/// What every seed shares.
struct SeedJob<'a> {
    streams: &'a Streams,
    args: &'a ReplayArgs,
    estimators: &'a [NamedEstimator],
    noise: &'a SensorNoise,
    metrics: &'a MetricsConfig,
}

impl SeedJob<'_> {
    /// Runs one seed: degrade, replay every estimator, score; `keep` keeps
    /// every estimate. Output names are the replay's (the pipeline would
    /// call a second cascade `cascade#2`).
    fn run(&self, seed: u64, keep: bool) -> Result<SeedRun> {
        let own;
        let data: &ReplayData = match self.streams {
            Streams::Shared(d) => d,
            Streams::PerSeed(raw) => {
                own = process_drive((**raw).clone(), &frontend_options(self.args, seed))
                    .map_err(input_error)?;
                &own
            }
        };
        let gnss =
            degrade(&data.rtk_fixes, &degrade_params(self.args), seed).map_err(input_error)?;
        let configs: Vec<EstimatorConfig> =
            self.estimators.iter().map(|e| e.config.clone()).collect();
        let score = |keep: bool| {
            if keep {
                vdbench_sweep::pipeline::score_streams_with_traces(
                    &data.reference,
                    &gnss,
                    &data.imu,
                    &configs,
                    self.noise,
                    self.metrics,
                )
                .map(|(r, t)| (r, Some(t)))
            } else {
                vdbench_sweep::pipeline::score_streams(
                    &data.reference,
                    &gnss,
                    &data.imu,
                    &configs,
                    self.noise,
                    self.metrics,
                )
                .map(|r| (r, None))
            }
        };
        let (mut result, mut traces) =
            score(keep).with_context(|| format!("replaying seed {seed}"))?;
        for ((name, _), e) in result.per_estimator.iter_mut().zip(self.estimators) {
            name.clone_from(&e.name);
        }
        for t in traces.iter_mut() {
            for ((name, _), e) in t.iter_mut().zip(self.estimators) {
                name.clone_from(&e.name);
            }
        }
        Ok(SeedRun {
            result,
            traces,
            gnss,
        })
    }
}

/// Mean, CI, … of every metric of every estimator over the seeds.
#[derive(Debug, Clone, PartialEq)]
pub struct MonteCarlo {
    /// The seeds, in order.
    pub seeds: Vec<u64>,
    /// Raw GNSS RMSE over the seeds.
    pub gnss_rmse_m: Summary,
    /// `(estimator, one summary per metric in METRIC_NAMES order)`.
    pub per_estimator: Vec<(String, [Summary; METRIC_COUNT])>,
    /// Per-seed values `(estimator, [metric][seed])`, for paired comparisons.
    pub values: Vec<(String, Vec<Vec<f64>>)>,
}

impl MonteCarlo {
    /// Aggregates per-seed results (same estimators in the same order).
    pub fn from_runs(seeds: Vec<u64>, runs: &[RunResult]) -> Self {
        let gnss: Vec<f64> = runs.iter().map(|r| r.gnss_rmse_m).collect();
        let names: Vec<String> = runs
            .first()
            .map(|r| r.per_estimator.iter().map(|(n, _)| n.clone()).collect())
            .unwrap_or_default();
        let mut per_estimator = Vec::with_capacity(names.len());
        let mut values = Vec::with_capacity(names.len());
        for (i, name) in names.iter().enumerate() {
            let cols: Vec<Vec<f64>> = (0..METRIC_COUNT)
                .map(|m| {
                    runs.iter()
                        .map(|r| r.per_estimator[i].1.values()[m])
                        .collect()
                })
                .collect();
            let sums: [Summary; METRIC_COUNT] =
                std::array::from_fn(|m| Summary::from_slice(&cols[m]));
            per_estimator.push((name.clone(), sums));
            values.push((name.clone(), cols));
        }
        Self {
            seeds,
            gnss_rmse_m: Summary::from_slice(&gnss),
            per_estimator,
            values,
        }
    }

    /// The summary of `metric` for `estimator`.
    pub fn get(&self, estimator: &str, metric: &str) -> Option<Summary> {
        let m = METRIC_NAMES.iter().position(|&n| n == metric)?;
        self.per_estimator
            .iter()
            .find(|(n, _)| n == estimator)
            .map(|(_, s)| s[m])
    }

    /// Paired difference `a − b` of `metric` over the same seeds.
    pub fn paired(&self, a: &str, b: &str, metric: &str) -> Option<Summary> {
        let m = METRIC_NAMES.iter().position(|&n| n == metric)?;
        let col = |name: &str| {
            self.values
                .iter()
                .find(|(n, _)| n == name)
                .map(|(_, v)| &v[m])
        };
        paired_difference(col(a)?, col(b)?).ok()
    }

    /// `summary.json`: `{"seeds": [...], "gnss_rmse_m": {...}, "estimators":
    /// {name: {metric: {mean, std, median, ci_low, ci_high, n, n_nan}}}}`,
    /// NaN → null.
    pub fn to_json(&self, log: &str) -> String {
        let num = |v: f64| {
            if v.is_finite() {
                serde_json::json!(v)
            } else {
                serde_json::Value::Null
            }
        };
        let summary = |s: &Summary| {
            serde_json::json!({
                "mean": num(s.mean), "std": num(s.std), "median": num(s.median),
                "ci_low": num(s.ci_low), "ci_high": num(s.ci_high),
                "n": s.n, "n_nan": s.n_nan,
            })
        };
        let mut est = serde_json::Map::new();
        for (name, sums) in &self.per_estimator {
            let mut m = serde_json::Map::new();
            for (metric, s) in METRIC_NAMES.iter().zip(sums) {
                m.insert((*metric).to_string(), summary(s));
            }
            est.insert(name.clone(), serde_json::Value::Object(m));
        }
        let v = serde_json::json!({
            "log": log,
            "seeds": self.seeds,
            "gnss_rmse_m": summary(&self.gnss_rmse_m),
            "estimators": serde_json::Value::Object(est),
        });
        let mut text = serde_json::to_string_pretty(&v).unwrap_or_default();
        text.push('\n');
        text
    }
}

/// The metrics the tables show, with their column titles.
const TABLE_COLUMNS: [(&str, &str); 9] = [
    ("pos_rmse_m", "pos m"),
    ("dr_rmse_m", "DR m"),
    ("vel_rmse_mps", "vel m/s"),
    ("vel_u_rmse_mps", "u m/s"),
    ("vel_v_rmse_mps", "v m/s"),
    ("heading_rmse_deg", "ψ °"),
    ("yaw_rate_rmse_dps", "r °/s"),
    ("nees_pos", "NEES pos"),
    ("nees_vel", "NEES vel"),
];

fn fmt3(v: f64) -> String {
    if v.is_finite() {
        format!("{v:.3}")
    } else {
        "-".to_string()
    }
}

/// `mean [low, high]` with 3 decimals (`-` for NaN; no interval for n < 2).
pub fn fmt_ci(s: &Summary) -> String {
    if !s.mean.is_finite() {
        return "-".into();
    }
    if s.ci_low.is_finite() && s.ci_high.is_finite() {
        format!("{:.3} [{:.3}, {:.3}]", s.mean, s.ci_low, s.ci_high)
    } else {
        format!("{:.3}", s.mean)
    }
}

/// The single-seed metrics table (plain text).
fn metrics_table(per_estimator: &[(String, Metrics)]) -> String {
    let w = per_estimator
        .iter()
        .map(|(n, _)| n.chars().count())
        .max()
        .unwrap_or(0)
        .max(9);
    let mut s = format!("{:<w$}", "estimator");
    for (_, title) in TABLE_COLUMNS {
        let _ = write!(s, " {title:>9}");
    }
    s.push('\n');
    for (name, m) in per_estimator {
        let _ = write!(s, "{name:<w$}");
        for (metric, _) in TABLE_COLUMNS {
            let _ = write!(s, " {:>9}", fmt3(m.get(metric).unwrap_or(f64::NAN)));
        }
        s.push('\n');
    }
    s
}

/// The Monte Carlo table (plain text): mean [95 % CI] per estimator and metric.
fn summary_table(mc: &MonteCarlo) -> String {
    let w = mc
        .per_estimator
        .iter()
        .map(|(n, _)| n.chars().count())
        .max()
        .unwrap_or(0)
        .max(9);
    let mut s = String::new();
    for (metric, title) in TABLE_COLUMNS {
        let _ = writeln!(
            s,
            "{title} ({metric}), mean [95 % CI] over {} seeds:",
            mc.seeds.len()
        );
        for (name, sums) in &mc.per_estimator {
            let m = METRIC_NAMES.iter().position(|&n| n == metric).unwrap_or(0);
            let _ = writeln!(s, "  {name:<w$} {}", fmt_ci(&sums[m]));
        }
    }
    let _ = writeln!(s, "raw GNSS RMSE: {} m", fmt_ci(&mc.gnss_rmse_m));
    s
}

/// One configuration of the replay run over every seed.
struct Experiment {
    /// The first seed's front-end output.
    first: ReplayData,
    /// The reference at the IMU times.
    reference_at_imu: Vec<TruthSample>,
    /// Measured IMU facts.
    facts: ImuFacts,
    /// What the estimators assumed.
    assumed: AssumedNoise,
    /// Every seed, in order (the first keeps its estimates).
    runs: Vec<SeedRun>,
    /// The Monte Carlo summary.
    mc: MonteCarlo,
}

/// Runs the front end and every seed for `args` (on `raw`, read once).
fn experiment(
    args: &ReplayArgs,
    raw: &RawDrive,
    estimators: &[NamedEstimator],
    seeds: &[u64],
) -> Result<Experiment> {
    let first_seed = seeds[0];
    let first =
        process_drive(raw.clone(), &frontend_options(args, first_seed)).map_err(input_error)?;
    if first.reference.is_empty() {
        return Err(UsageError(format!(
            "{}: the log has no reference track to score against (documented CSV logs need reference.csv)",
            args.log.display()
        ))
        .into());
    }
    let reference_at_imu = first.reference_at_imu_times();
    let facts = ImuFacts::measure(&first, &reference_at_imu);
    let assumed = assumed_noise(args, &facts, first.report.imu_rate_hz)?;
    vdbench_estimator::cascade::validate_noise(&assumed.noise)
        .map_err(|e| UsageError(format!("assumed sensor noise: {e}")))?;
    let metrics = MetricsConfig {
        warmup_s: args.warmup,
        steady_state_window_s: None,
    };
    let streams = match args.heading {
        HeadingChoice::Reference => Streams::PerSeed(Box::new(raw.clone())),
        HeadingChoice::Gyro => Streams::Shared(Box::new(first.clone())),
    };
    // Seeds in parallel, collected in seed order: the same bits for any
    // number of threads.
    let job = SeedJob {
        streams: &streams,
        args,
        estimators,
        noise: &assumed.noise,
        metrics: &metrics,
    };
    let runs: Vec<SeedRun> = in_pool(args.jobs, || {
        seeds
            .par_iter()
            .map(|&seed| job.run(seed, seed == first_seed))
            .collect()
    })?;
    let results: Vec<RunResult> = runs.iter().map(|r| r.result.clone()).collect();
    let mc = MonteCarlo::from_runs(seeds.to_vec(), &results);
    Ok(Experiment {
        first,
        reference_at_imu,
        facts,
        assumed,
        runs,
        mc,
    })
}

/// The variants `--ablation` runs: each flips one choice of `args`.
fn ablation_variants(args: &ReplayArgs) -> Vec<(String, ReplayArgs)> {
    let mut v = Vec::new();
    let with = |f: &dyn Fn(&mut ReplayArgs)| {
        let mut a = args.clone();
        a.report = None;
        a.compare_sim.clear();
        a.plot = false;
        f(&mut a);
        a
    };
    v.push(match args.grade {
        GradeChoice::Reference => (
            "`--grade none` (a_x keeps g·sin θ)".to_string(),
            with(&|a| a.grade = GradeChoice::None),
        ),
        GradeChoice::None => (
            "`--grade reference` (semi-synthetic)".to_string(),
            with(&|a| a.grade = GradeChoice::Reference),
        ),
    });
    for (choice, label) in [
        (ImuNoiseChoice::Static, "`--imu-noise static` (σ at rest)"),
        (
            ImuNoiseChoice::Residual,
            "`--imu-noise residual` (σ of IMU − reference)",
        ),
        (ImuNoiseChoice::Spec, "`--imu-noise spec` (SPEC Table 3)"),
    ] {
        if args.imu_noise != choice || args.accel_sigma.is_some() || args.gyro_sigma_dps.is_some() {
            v.push((
                label.to_string(),
                with(&|a| {
                    a.imu_noise = choice;
                    a.accel_sigma = None;
                    a.gyro_sigma_dps = None;
                }),
            ));
        }
    }
    v.push(match args.heading {
        HeadingChoice::Gyro => (
            format!(
                "`--heading reference` (RTK course + N(0, {}°), semi-synthetic)",
                args.heading_sigma_deg
            ),
            with(&|a| a.heading = HeadingChoice::Reference),
        ),
        HeadingChoice::Reference => (
            "`--heading gyro`".to_string(),
            with(&|a| a.heading = HeadingChoice::Gyro),
        ),
    });
    v
}

/// Runs the command.
pub fn run(args: &ReplayArgs) -> Result<()> {
    validate_args(args)?;
    let log_name = log_name(&args.log);
    let out_dir = args.out.clone().unwrap_or_else(|| {
        Path::new("results")
            .join("runs")
            .join(format!("replay-{log_name}"))
    });

    // Estimators.
    let (base, file_run) = match &args.config {
        Some(path) => {
            let sc = crate::config::load_scenario(path)?;
            let run = sc.file.estimators.run.clone();
            (sc.estimator_params, Some(run))
        }
        None => (default_estimator_params(), None),
    };
    let names: Vec<String> = args
        .estimators
        .clone()
        .or(file_run)
        .unwrap_or_else(|| ESTIMATOR_NAMES.iter().map(|s| s.to_string()).collect());
    let mut estimators = resolve_estimators(&names, &base)?;
    apply_vehicle(&mut estimators, args.vehicle);
    let seeds: Vec<u64> = match (args.seeds, args.seed) {
        (Some(n), _) => (1..=n).collect(),
        (None, s) => vec![s.unwrap_or(1)],
    };
    let first_seed = seeds[0];

    // The log, read once; the front end per configuration.
    let format = detect_format(&args.log).map_err(input_error)?;
    let raw = read_drive(&format, FrontEndOptions::default().imu_time_base).map_err(input_error)?;
    let ex = experiment(args, &raw, &estimators, &seeds)?;
    let (first, mc) = (&ex.first, &ex.mc);
    let first_run = &ex.runs[0];

    // Files of the first seed.
    let est_dir = out_dir.join("estimates");
    std::fs::create_dir_all(&est_dir)
        .with_context(|| format!("creating output directory {}", est_dir.display()))?;
    let mut files: Vec<(PathBuf, String)> = vec![
        (
            out_dir.join("truth.csv"),
            output::truth_csv(&ex.reference_at_imu),
        ),
        (
            out_dir.join("truth.tum"),
            output::truth_tum(&ex.reference_at_imu),
        ),
        (out_dir.join("gnss.csv"), output::gnss_csv(&first_run.gnss)),
        (out_dir.join("imu.csv"), output::imu_csv(&first.imu)),
        (out_dir.join("frontend.txt"), {
            let mut t = first.notes.join("\n");
            t.push('\n');
            t
        }),
    ];
    let traces = first_run.traces.as_deref().unwrap_or(&[]);
    for (name, estimates) in traces {
        let cascade = estimates.iter().any(|e| e.cascade.is_some());
        files.push((
            est_dir.join(format!("{name}.csv")),
            output::estimates_csv(estimates, cascade),
        ));
        files.push((
            est_dir.join(format!("{name}.tum")),
            output::estimates_tum(estimates),
        ));
    }
    files.push((
        out_dir.join("metrics.json"),
        output::metrics_json(
            &log_name,
            first_seed,
            first_run.result.gnss_rmse_m,
            &first_run.result.per_estimator,
        ),
    ));
    if seeds.len() > 1 {
        files.push((out_dir.join("summary.json"), mc.to_json(&log_name)));
    }
    for (path, text) in &files {
        write_atomic(path, text.as_bytes())
            .with_context(|| format!("writing {}", path.display()))?;
    }

    // Terminal output.
    let mut out = std::io::stdout().lock();
    writeln!(out, "replay {} ({})", args.log.display(), log_name)?;
    writeln!(out, "front end:")?;
    for n in &first.notes {
        writeln!(out, "  {n}")?;
    }
    writeln!(out, "  {}", facts_line(&ex.facts))?;
    let gnss_desc = gnss_description(args);
    writeln!(
        out,
        "degraded GNSS: {gnss_desc}; {} fixes (seed {first_seed})",
        first_run.gnss.len()
    )?;
    writeln!(out, "estimators assume:")?;
    for p in &ex.assumed.provenance {
        writeln!(out, "  {p}")?;
    }
    writeln!(
        out,
        "scored against the RTK reference interpolated to each estimate's time; {} IMU samples, {:.1} s{}",
        first.imu.len(),
        first.report.span_s,
        if args.warmup > 0.0 {
            format!(", first {} s excluded", args.warmup)
        } else {
            String::new()
        }
    )?;
    writeln!(
        out,
        "seed {first_seed}: raw GNSS RMSE {:.3} m",
        first_run.result.gnss_rmse_m
    )?;
    write!(out, "{}", metrics_table(&first_run.result.per_estimator))?;
    let bound = vdbench_estimator::bound::steady_state_bound(&ex.assumed.noise);
    match &bound {
        Ok(b) => writeln!(
            out,
            "bound: pos {:.3} m, DR {:.3} m, vel {:.3} m/s (ins-ekf steady state if the assumed noise were the truth)",
            b.pos_rmse_m, b.dr_pos_rmse_m, b.vel_rmse_mps
        )?,
        Err(e) => writeln!(out, "bound: not available ({e})")?,
    }
    writeln!(
        out,
        "note: the reference sway v is 0 by construction (its heading is the course), so `v m/s` is the estimated sway itself"
    )?;
    if seeds.len() > 1 {
        writeln!(
            out,
            "Monte Carlo over seeds {}..={}:",
            seeds[0],
            seeds[seeds.len() - 1]
        )?;
        write!(out, "{}", summary_table(mc))?;
    }
    writeln!(out, "wrote {} files to {}", files.len(), out_dir.display())?;
    drop(out);

    if args.plot {
        let written = plot_first_seed(&out_dir, &log_name, first, &first_run.gnss, traces)?;
        println!(
            "drew {written} figures in {}",
            out_dir.join("figures").display()
        );
    }

    if let Some(report_path) = &args.report {
        let sims = args
            .compare_sim
            .iter()
            .map(|p| simulate_comparison(p, &estimators, &seeds, args.jobs))
            .collect::<Result<Vec<_>>>()?;
        let mut ablation = Vec::new();
        if args.ablation {
            for (label, variant) in ablation_variants(args) {
                let v = experiment(&variant, &raw, &estimators, &seeds)
                    .with_context(|| format!("ablation {label}"))?;
                ablation.push(Ablation {
                    label,
                    provenance: v.assumed.provenance,
                    mc: v.mc,
                });
            }
        }
        let ctx = ReportContext {
            command: command_line(),
            log_name: &log_name,
            data: first,
            facts: &ex.facts,
            assumed: &ex.assumed,
            gnss_desc: &gnss_desc,
            mc,
            bound: bound.ok(),
            sims: &sims,
            ablation: &ablation,
            heading: args.heading,
            grade: args.grade,
            warmup_s: args.warmup,
        };
        let text = markdown_report(&ctx);
        if let Some(parent) = report_path.parent().filter(|p| !p.as_os_str().is_empty()) {
            std::fs::create_dir_all(parent)
                .with_context(|| format!("creating {}", parent.display()))?;
        }
        write_atomic(report_path, text.as_bytes())
            .with_context(|| format!("writing {}", report_path.display()))?;
        println!("wrote report {}", report_path.display());
    }
    Ok(())
}

/// One `--ablation` variant's result.
#[derive(Debug, Clone)]
pub struct Ablation {
    /// What was changed, in words.
    pub label: String,
    /// What the estimators assumed in it.
    pub provenance: Vec<String>,
    /// Its Monte Carlo summary (same seeds and estimators).
    pub mc: MonteCarlo,
}

/// Runs `work` on a pool of `jobs` threads (rayon's global pool when None).
fn in_pool<T: Send>(jobs: Option<u64>, work: impl FnOnce() -> Result<T> + Send) -> Result<T> {
    match jobs {
        Some(j) => rayon::ThreadPoolBuilder::new()
            .num_threads(usize::try_from(j).unwrap_or(1))
            .build()
            .context("starting the worker threads")?
            .install(work),
        None => work(),
    }
}

/// The name of a log: its directory's name (a file's parent directory).
fn log_name(path: &Path) -> String {
    let dir = if path.is_file() {
        path.parent()
    } else {
        Some(path)
    };
    dir.and_then(|d| {
        d.canonicalize()
            .ok()
            .and_then(|c| c.file_name().map(|n| n.to_string_lossy().into_owned()))
    })
    .filter(|n| !n.is_empty())
    .unwrap_or_else(|| "log".to_string())
}

/// The command as typed, `vdbench` for the program.
fn command_line() -> String {
    let mut parts = vec!["vdbench".to_string()];
    parts.extend(std::env::args().skip(1).map(|a| {
        if a.chars()
            .all(|c| c.is_ascii_alphanumeric() || "-_./,=+:".contains(c))
        {
            a
        } else {
            format!("'{}'", a.replace('\'', r"'\''"))
        }
    }));
    parts.join(" ")
}

fn gnss_description(args: &ReplayArgs) -> String {
    let mut s = format!(
        "RTK track decimated to {} Hz + white N(0, {} m²) per axis",
        args.gnss_rate,
        args.gnss_sigma * args.gnss_sigma
    );
    if let Some((sig, tau)) = args.gauss_markov {
        let _ = write!(s, " + Gauss–Markov σ {sig} m, τ {tau} s");
    }
    for (a, b) in &args.outage {
        let _ = write!(s, ", outage [{a}, {b}) s");
    }
    if let Some((fraction, dist)) = args.outliers {
        let _ = write!(
            s,
            ", {} % of fixes replaced by {dist} m outliers",
            100.0 * fraction
        );
    }
    s
}

fn facts_line(f: &ImuFacts) -> String {
    let st = f.static_noise.map_or_else(
        || "no static window".to_string(),
        |s| {
            format!(
                "static σ: accel {:.4} m/s², gyro {:.4} °/s",
                s.accel_sigma_mps2,
                s.gyro_sigma_radps.to_degrees()
            )
        },
    );
    format!(
        "{st}; in-motion residual vs reference (≥ {RESIDUAL_MIN_SPEED_MPS} m/s): accel {:.4} m/s², gyro {:.4} °/s; heading error vs reference (≥ {HEADING_CHECK_MIN_SPEED_MPS} m/s) RMS {:.2}°",
        f.residual.accel_sigma_mps2,
        f.residual.gyro_sigma_radps.to_degrees(),
        f.heading_error_rms_rad.to_degrees()
    )
}

/// The same estimators and seeds on a simulated scenario, for the report.
#[derive(Debug, Clone)]
pub struct SimComparison {
    /// Scenario name.
    pub name: String,
    /// Its file.
    pub file: PathBuf,
    /// Its Monte Carlo summary.
    pub mc: MonteCarlo,
}

fn simulate_comparison(
    path: &Path,
    estimators: &[NamedEstimator],
    seeds: &[u64],
    jobs: Option<u64>,
) -> Result<SimComparison> {
    let sc = crate::config::load_scenario(path)?;
    let mut spec = sc.run_spec();
    spec.estimators = estimators.iter().map(|e| e.config.clone()).collect();
    let work = || -> Result<Vec<RunResult>> {
        seeds
            .par_iter()
            .map(|&seed| {
                let mut r = vdbench_sweep::pipeline::run_once(&spec, seed)
                    .with_context(|| format!("simulating {} seed {seed}", sc.name))?;
                for ((name, _), e) in r.per_estimator.iter_mut().zip(estimators) {
                    name.clone_from(&e.name);
                }
                Ok(r)
            })
            .collect()
    };
    let runs = in_pool(jobs, work)?;
    Ok(SimComparison {
        name: sc.name.clone(),
        file: path.to_path_buf(),
        mc: MonteCarlo::from_runs(seeds.to_vec(), &runs),
    })
}

/// Draws `figures/map` (reference, degraded GNSS, every estimate) and
/// `figures/velocity` (u and v against the reference). Returns the count.
fn plot_first_seed(
    out_dir: &Path,
    log_name: &str,
    data: &ReplayData,
    gnss: &[GnssFix],
    traces: &[(String, Vec<vdbench_types::Estimate>)],
) -> Result<usize> {
    use vdbench_plot::{Mark, Panel, Series, SeriesStyle};
    let dir = out_dir.join("figures");
    std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
    let palette = [
        (0, 150, 0),
        (0, 90, 200),
        (200, 120, 0),
        (140, 0, 160),
        (0, 160, 160),
        (120, 80, 20),
        (230, 0, 130),
        (100, 100, 100),
    ];
    let style = |i: usize| SeriesStyle::Custom {
        rgb: palette[i % palette.len()],
        mark: Mark::Line,
    };
    let mut map = Panel {
        title: format!("{log_name}: path"),
        x_label: "x east [m]".into(),
        y_label: "y north [m]".into(),
        series: vec![
            Series::new(
                "RTK reference",
                data.reference.iter().map(|r| (r.x_m, r.y_m)).collect(),
                SeriesStyle::Truth,
            ),
            Series::new(
                "degraded GNSS",
                gnss.iter().map(|f| (f.x_m, f.y_m)).collect(),
                SeriesStyle::Measurement,
            ),
        ],
    };
    for (i, (name, est)) in traces.iter().enumerate() {
        map.series.push(Series::new(
            name.clone(),
            est.iter().map(|e| (e.x_m, e.y_m)).collect(),
            style(i),
        ));
    }
    vdbench_plot::map_figure(&dir.join("map"), log_name, &map, vdbench_plot::MAP_SIZE_PX)
        .context("drawing the map figure")?;
    let panel = |title: &str,
                 y_label: &str,
                 truth: fn(&TruthSample) -> f64,
                 est: fn(&vdbench_types::Estimate) -> f64| {
        let mut p = Panel {
            title: title.into(),
            x_label: "t [s]".into(),
            y_label: y_label.into(),
            series: vec![Series::new(
                "RTK reference",
                data.reference.iter().map(|r| (r.t_s, truth(r))).collect(),
                SeriesStyle::Truth,
            )],
        };
        for (i, (name, e)) in traces.iter().enumerate() {
            p.series.push(Series::new(
                name.clone(),
                e.iter().map(|e| (e.t_s, est(e))).collect(),
                style(i),
            ));
        }
        p
    };
    let panels = [
        panel("surge u", "u [m/s]", |r| r.u_mps, |e| e.u_mps),
        panel("sway v", "v [m/s]", |r| r.v_mps, |e| e.v_mps),
    ];
    vdbench_plot::grid_figure(
        &dir.join("velocity"),
        &format!("{log_name}: body-frame velocity"),
        2,
        1,
        &panels,
        (1500, 900),
    )
    .context("drawing the velocity figure")?;
    Ok(2)
}

/// What [`markdown_report`] needs.
pub struct ReportContext<'a> {
    /// The command that produced it.
    pub command: String,
    /// The log's name.
    pub log_name: &'a str,
    /// The first seed's front-end output.
    pub data: &'a ReplayData,
    /// Measured IMU facts.
    pub facts: &'a ImuFacts,
    /// What the estimators assumed.
    pub assumed: &'a AssumedNoise,
    /// The degraded-GNSS recipe, in words.
    pub gnss_desc: &'a str,
    /// The Monte Carlo summary.
    pub mc: &'a MonteCarlo,
    /// The ins-ekf steady-state bound for the assumed noise.
    pub bound: Option<vdbench_estimator::bound::Bound>,
    /// Simulated scenarios with the same estimators and seeds.
    pub sims: &'a [SimComparison],
    /// `--ablation` variants.
    pub ablation: &'a [Ablation],
    /// Heading source asked for.
    pub heading: HeadingChoice,
    /// Grade handling asked for.
    pub grade: GradeChoice,
    /// Warm-up excluded \[s\].
    pub warmup_s: f64,
}

/// The thesis's real-data ranges (abstract and §1): dead-reckoning position
/// error 0.4–1.2 m, velocity error 0.1–0.8 m/s (with β from simulation).
pub const THESIS_DR_RANGE_M: (f64, f64) = (0.4, 1.2);
/// See [`THESIS_DR_RANGE_M`].
pub const THESIS_VEL_RANGE_MPS: (f64, f64) = (0.1, 0.8);

/// Where a mean lies relative to a range, in words.
pub fn verdict(mean: f64, range: (f64, f64)) -> &'static str {
    if !mean.is_finite() {
        "not computed"
    } else if mean < range.0 {
        "below the range (better)"
    } else if mean > range.1 {
        "above the range (worse)"
    } else {
        "inside the range"
    }
}

/// The Markdown report (results/REAL_DATA.md): every number from `ctx`.
pub fn markdown_report(ctx: &ReportContext<'_>) -> String {
    let mc = ctx.mc;
    let rep = &ctx.data.report;
    let n = mc.seeds.len();
    let mut s = String::new();
    let _ = writeln!(s, "# Real data: `{}`\n", ctx.log_name);
    let _ = writeln!(
        s,
        "Generated by `vdbench replay` — do not edit by hand. Regenerate with (from the repository root):\n\n```\n{}\n```\n",
        ctx.command
    );
    let _ = writeln!(
        s,
        "Every estimator runs on the real IMU and on GNSS made from the drive's cm-level RTK track \
         ({}), {n} noise seed{} ({}–{}); it is scored against the full-rate RTK reference \
         interpolated to each estimate's time, with the metrics of simulation (SPEC §5). \
         Numbers are the mean over the seeds and its 95 % Student-t confidence interval; \
         the interval covers the GNSS noise draw only — there is one drive.\n",
        ctx.gnss_desc,
        if n == 1 { "" } else { "s" },
        mc.seeds.first().copied().unwrap_or(0),
        mc.seeds.last().copied().unwrap_or(0),
    );

    // ---- front end
    let _ = writeln!(s, "## The drive and the front end\n");
    let _ = writeln!(s, "| fact | value |\n|---|---|");
    let _ = writeln!(
        s,
        "| span replayed | {:.1} s, {} IMU samples at {} Hz, {} RTK fixes ({} not RTK-fixed) |",
        rep.span_s,
        ctx.data.imu.len(),
        rep.imu_rate_hz,
        rep.gnss_fixes,
        rep.gnss_not_fixed
    );
    let _ = writeln!(s, "| raw IMU | {} lines, {} boundary lines unparsed, {} repeated rows dropped, {} same-time rows dropped; native {:.2} Hz (mean {:.2} Hz) |",
        rep.imu_lines_read, rep.imu_boundary_lines_dropped, rep.imu_repeats_dropped, rep.imu_same_time_dropped, rep.imu_native_rate_hz, rep.imu_mean_rate_hz);
    if let Some(w) = rep.static_window_s {
        let _ = writeln!(
            s,
            "| static window (levelling, gyro bias) | {:.2}–{:.2} s |",
            w[0], w[1]
        );
    }
    match &rep.levelling {
        Some(l) => {
            let _ = writeln!(
                s,
                "| levelling | roll {:.3}°, pitch {:.3}° (|f| at rest {:.4} m/s²) |",
                l.roll_rad.to_degrees(),
                l.pitch_rad.to_degrees(),
                l.gravity_norm_mps2
            );
        }
        None => {
            let _ = writeln!(s, "| levelling | none |");
        }
    }
    let _ = writeln!(
        s,
        "| accelerometer scale | {:.5} (to normal gravity {:.4} m/s²) |",
        rep.accel_scale, rep.gravity_mps2
    );
    let _ = writeln!(
        s,
        "| gyro bias removed | ({:.5}, {:.5}, {:.5}) rad/s |",
        rep.gyro_bias_radps[0], rep.gyro_bias_radps[1], rep.gyro_bias_radps[2]
    );
    let _ = writeln!(s, "| axis finding | fixed permutation (identity: x forward, y left, z up) then the mount yaw about the level z fitted to the reference acceleration: α = {:.2}° |",
        rep.mount_yaw_rad.to_degrees());
    let heading = match rep.heading_used {
        HeadingSource::GyroSeededFromGnssCourse { min_speed_mps } => format!(
            "gyro z integrated, seeded from the GNSS course at {:.2} s (first speed ≥ {min_speed_mps} m/s)",
            rep.heading_seed_t_s
        ),
        HeadingSource::Reference { noise_sigma_rad, .. } => format!(
            "reference heading (RTK course) + N(0, ({:.2}°)²), seeded per noise seed (semi-synthetic)",
            noise_sigma_rad.to_degrees()
        ),
        HeadingSource::Ahrs => "the log's AHRS".into(),
        HeadingSource::None => "none (NaN)".into(),
    };
    let _ = writeln!(s, "| heading source | {heading}; its error against the reference while ≥ {HEADING_CHECK_MIN_SPEED_MPS} m/s: RMS {:.2}° |",
        ctx.facts.heading_error_rms_rad.to_degrees());
    if let Some(st) = ctx.facts.static_noise {
        let _ = writeln!(
            s,
            "| IMU noise at rest (static window, 20 Hz) | accel σ {:.4} m/s², gyro σ {:.4} °/s |",
            st.accel_sigma_mps2,
            st.gyro_sigma_radps.to_degrees()
        );
    }
    let _ = writeln!(s, "| IMU − reference while moving (≥ {RESIDUAL_MIN_SPEED_MPS} m/s) | accel RMS {:.4} m/s², yaw-rate RMS {:.4} °/s ({} samples) |",
        ctx.facts.residual.accel_sigma_mps2, ctx.facts.residual.gyro_sigma_radps.to_degrees(), ctx.facts.residual.samples);
    let _ = writeln!(s, "| IMU − reference while driving straight (≥ {STRAIGHT_MIN_SPEED_MPS} m/s, \\|r\\| < 2 °/s) | mean a_x {:+.3} m/s², mean a_y {:+.3} m/s² ({} samples) |",
        ctx.facts.straight_bias_mps2[0], ctx.facts.straight_bias_mps2[1], ctx.facts.straight_samples);
    let _ = writeln!(s, "| IMU at the stops after the start (reference < {STOP_MAX_SPEED_MPS} m/s) | mean a_x {:+.3} m/s², mean a_y {:+.3} m/s² over {:.1} s |",
        ctx.facts.stop_mean_mps2[0], ctx.facts.stop_mean_mps2[1], ctx.facts.stop_duration_s);
    let _ = writeln!(s, "| road grade | {} |", match ctx.grade {
        GradeChoice::None => "not compensated: on a grade θ the levelled a_x carries g·sin θ",
        GradeChoice::Reference => "compensated: g·sin θ subtracted from a_x, θ from the reference's vertical velocity (semi-synthetic)",
    });
    let _ = writeln!(s, "\nThe front end's notes, verbatim:\n");
    for note in &ctx.data.notes {
        let _ = writeln!(s, "* {note}");
    }

    // ---- assumed noise
    let _ = writeln!(s, "\n## What the estimators assume\n");
    for p in &ctx.assumed.provenance {
        let _ = writeln!(s, "* {p}");
    }
    let _ = writeln!(
        s,
        "* IMU rate {} Hz, GNSS rate {} Hz{}",
        ctx.assumed.noise.imu_rate_hz,
        ctx.assumed.noise.gnss_rate_hz,
        if ctx.warmup_s > 0.0 {
            format!(
                "; the first {} s are excluded from every metric",
                ctx.warmup_s
            )
        } else {
            String::new()
        }
    );

    // ---- results table
    let _ = writeln!(s, "\n## Results ({n} seeds, mean [95 % CI])\n");
    let _ = write!(s, "| estimator |");
    for (metric, _) in TABLE_COLUMNS {
        let _ = write!(s, " `{metric}` |");
    }
    let _ = write!(s, "\n|---|");
    for _ in TABLE_COLUMNS {
        let _ = write!(s, "---|");
    }
    s.push('\n');
    for (name, sums) in &mc.per_estimator {
        let _ = write!(s, "| {name} |");
        for (metric, _) in TABLE_COLUMNS {
            let m = METRIC_NAMES.iter().position(|&x| x == metric).unwrap_or(0);
            let _ = write!(s, " {} |", fmt_ci(&sums[m]));
        }
        s.push('\n');
    }
    let _ = writeln!(
        s,
        "\nRaw GNSS RMSE (the degraded fixes against the reference): {} m.",
        fmt_ci(&mc.gnss_rmse_m)
    );
    if let Some(b) = &ctx.bound {
        let _ = writeln!(
            s,
            "The `ins-ekf` steady-state bound for the *assumed* noise (SPEC §4; a physical limit only if that noise were the truth): \
             position {:.3} m, dead reckoning {:.3} m, velocity {:.3} m/s.",
            b.pos_rmse_m, b.dr_pos_rmse_m, b.vel_rmse_mps
        );
    }

    // ---- paired comparisons
    let names: Vec<&str> = mc.per_estimator.iter().map(|(n, _)| n.as_str()).collect();
    if names.contains(&"ins-ekf") && names.len() > 1 && n > 1 {
        let _ = writeln!(
            s,
            "\n### Paired differences against `ins-ekf` (same seeds: the GNSS draw cancels)\n\n| estimator | Δ`pos_rmse_m` | Δ`dr_rmse_m` | Δ`vel_rmse_mps` | Δ`vel_u_rmse_mps` |\n|---|---|---|---|---|"
        );
        for name in names.iter().filter(|&&x| x != "ins-ekf") {
            let _ = write!(s, "| {name} |");
            for metric in ["pos_rmse_m", "dr_rmse_m", "vel_rmse_mps", "vel_u_rmse_mps"] {
                let d = mc.paired(name, "ins-ekf", metric);
                let _ = write!(s, " {} |", d.map_or("-".into(), |d| fmt_ci(&d)));
            }
            s.push('\n');
        }
    }

    // ---- thesis
    let _ = writeln!(s, "\n## Against the thesis's real-data numbers\n");
    let _ = writeln!(
        s,
        "The thesis reports, on its own GNSS + IMU platform, a dead-reckoning position error of \
         {}–{} m \"of the post-interpolated pose measurements\" and a linear velocity error of {}–{} m/s \
         \"using the corrective linear velocity open loop bias predicted using simulated data\" (β; abstract and §1 — \
         the real-data section itself is missing from the thesis text). Its reference was the GNSS it fused, \
         interpolated; here it is an independent cm-level RTK track, so the numbers below are errors against truth, \
         not against the measurements. With {} Hz GNSS and {} Hz IMU iterations, {} of {} iterations have no fresh \
         fix, so `dr_rmse_m` is nearly `pos_rmse_m`.\n",
        THESIS_DR_RANGE_M.0,
        THESIS_DR_RANGE_M.1,
        THESIS_VEL_RANGE_MPS.0,
        THESIS_VEL_RANGE_MPS.1,
        ctx.assumed.noise.gnss_rate_hz,
        ctx.assumed.noise.imu_rate_hz,
        (ctx.assumed.noise.imu_rate_hz / ctx.assumed.noise.gnss_rate_hz - 1.0).round(),
        (ctx.assumed.noise.imu_rate_hz / ctx.assumed.noise.gnss_rate_hz).round(),
    );
    let _ = writeln!(s, "| estimator | `dr_rmse_m` | vs {}–{} m | `vel_rmse_mps` | vs {}–{} m/s | `vel_u_rmse_mps` | vs {}–{} m/s |\n|---|---|---|---|---|---|---|",
        THESIS_DR_RANGE_M.0, THESIS_DR_RANGE_M.1, THESIS_VEL_RANGE_MPS.0, THESIS_VEL_RANGE_MPS.1, THESIS_VEL_RANGE_MPS.0, THESIS_VEL_RANGE_MPS.1);
    for (name, _) in &mc.per_estimator {
        let dr = mc
            .get(name, "dr_rmse_m")
            .unwrap_or(Summary::from_slice(&[]));
        let vel = mc
            .get(name, "vel_rmse_mps")
            .unwrap_or(Summary::from_slice(&[]));
        let vu = mc
            .get(name, "vel_u_rmse_mps")
            .unwrap_or(Summary::from_slice(&[]));
        let _ = writeln!(
            s,
            "| {name} | {} | {} | {} | {} | {} | {} |",
            fmt_ci(&dr),
            verdict(dr.mean, THESIS_DR_RANGE_M),
            fmt_ci(&vel),
            verdict(vel.mean, THESIS_VEL_RANGE_MPS),
            fmt_ci(&vu),
            verdict(vu.mean, THESIS_VEL_RANGE_MPS)
        );
    }

    // ---- simulation
    if !ctx.sims.is_empty() {
        let _ = writeln!(s, "\n## Against simulation (same estimators, same seeds)\n");
        let _ = writeln!(
            s,
            "Simulated with the scenario files' own sensors (SPEC Table 3: GNSS 2.5 m at 1 Hz, heading 5°, \
             gyro 5 °/s, accelerometer 0.6 m/s² at 20 Hz) and the estimators told the true noise. \
             Ratio = real / simulated mean.\n"
        );
        let _ = write!(s, "| estimator | metric | real |");
        for sim in ctx.sims {
            let _ = write!(s, " `{}` | ratio |", sim.name);
        }
        let _ = write!(s, "\n|---|---|---|");
        for _ in ctx.sims {
            let _ = write!(s, "---|---|");
        }
        s.push('\n');
        for (name, _) in &mc.per_estimator {
            for metric in [
                "pos_rmse_m",
                "dr_rmse_m",
                "vel_rmse_mps",
                "heading_rmse_deg",
                "nees_pos",
            ] {
                let real = mc.get(name, metric).unwrap_or(Summary::from_slice(&[]));
                let _ = write!(s, "| {name} | `{metric}` | {} |", fmt_ci(&real));
                for sim in ctx.sims {
                    let v = sim.mc.get(name, metric).unwrap_or(Summary::from_slice(&[]));
                    let _ = write!(s, " {} | {} |", fmt_ci(&v), fmt3(real.mean / v.mean));
                }
                s.push('\n');
            }
        }
        let _ = writeln!(s);
        for sim in ctx.sims {
            let _ = writeln!(
                s,
                "* `{}` ({}): raw GNSS RMSE {} m.",
                sim.name,
                sim.file.display(),
                fmt_ci(&sim.mc.gnss_rmse_m)
            );
        }
    }

    // ---- ablation
    if !ctx.ablation.is_empty() {
        let _ = writeln!(
            s,
            "\n## One choice at a time (same seeds)\n\nEach row changes one choice of the command above. \
             Cells: mean `dr_rmse_m` / mean `vel_rmse_mps` / mean `vel_u_rmse_mps` over the {n} seeds.\n"
        );
        let _ = write!(s, "| variant |");
        for (name, _) in &mc.per_estimator {
            let _ = write!(s, " {name} |");
        }
        let _ = write!(s, "\n|---|");
        for _ in &mc.per_estimator {
            let _ = write!(s, "---|");
        }
        s.push('\n');
        let row = |s: &mut String, label: &str, m: &MonteCarlo| {
            let _ = write!(s, "| {label} |");
            for (name, _) in &mc.per_estimator {
                let g = |metric: &str| m.get(name, metric).map_or(f64::NAN, |x| x.mean);
                let _ = write!(
                    s,
                    " {} / {} / {} |",
                    fmt3(g("dr_rmse_m")),
                    fmt3(g("vel_rmse_mps")),
                    fmt3(g("vel_u_rmse_mps"))
                );
            }
            s.push('\n');
        };
        row(&mut s, "as above", mc);
        for a in ctx.ablation {
            row(&mut s, &a.label, &a.mc);
        }
        let _ = writeln!(s);
        for a in ctx.ablation {
            let _ = writeln!(s, "* {}: {}.", a.label, a.provenance.join("; "));
        }
    }

    // ---- commentary
    let _ = writeln!(s, "\n## Commentary\n");
    let _ = writeln!(s, "{}", commentary(ctx));
    s
}

/// The report's commentary: fixed caveats of the method, and statements
/// computed from the numbers.
fn commentary(ctx: &ReportContext<'_>) -> String {
    let mc = ctx.mc;
    let mut s = String::new();
    let mean = |e: &str, m: &str| mc.get(e, m).map_or(f64::NAN, |x| x.mean);
    // Ranking by dead-reckoning error and by velocity error.
    let mut by = |metric: &str, title: &str| {
        let mut v: Vec<(&str, f64)> = mc
            .per_estimator
            .iter()
            .map(|(n, _)| (n.as_str(), mean(n, metric)))
            .filter(|(_, x)| x.is_finite())
            .collect();
        v.sort_by(|a, b| a.1.total_cmp(&b.1));
        let list: Vec<String> = v.iter().map(|(n, x)| format!("{n} {x:.3}")).collect();
        let _ = writeln!(s, "* **{title}**, best first: {}.", list.join(", "));
    };
    by("dr_rmse_m", "Dead-reckoning position error (m)");
    by("vel_rmse_mps", "Velocity error (m/s)");
    by("vel_u_rmse_mps", "Surge error (m/s)");
    let gnss = mc.gnss_rmse_m.mean;
    let list = |f: &dyn Fn(&str) -> Option<String>| -> Vec<String> {
        mc.per_estimator.iter().filter_map(|(n, _)| f(n)).collect()
    };
    let ratio = |n: &str| {
        let p = mean(n, "pos_rmse_m");
        format!("{n} {:.0} %", 100.0 * p / gnss)
    };
    let worse = list(&|n| (mean(n, "pos_rmse_m") >= gnss).then(|| ratio(n)));
    let better = list(&|n| (mean(n, "pos_rmse_m") < gnss).then(|| ratio(n)));
    let _ = writeln!(
        s,
        "* **Against the fixes they fuse** (raw GNSS RMSE {gnss:.3} m; position error as a share of it): \
         better — {}; no better — {}.",
        if better.is_empty() { "none".into() } else { better.join(", ") },
        if worse.is_empty() { "none".into() } else { worse.join(", ") },
    );
    if mc.per_estimator.iter().any(|(n, _)| n == "ins-ekf") {
        let rows = list(&|n| {
            if n == "ins-ekf" {
                return None;
            }
            let d = mc.paired(n, "ins-ekf", "vel_rmse_mps")?;
            let du = mc.paired(n, "ins-ekf", "vel_u_rmse_mps")?;
            d.ci_low
                .is_finite()
                .then(|| format!("{n} {:+.3} (surge {:+.3})", d.mean, du.mean))
        });
        if !rows.is_empty() {
            let _ = writeln!(
                s,
                "* **Velocity against `ins-ekf`**, paired over the same seeds (mean Δ `vel_rmse_mps`, negative = better; \
                 the CIs are in the paired table): {}.",
                rows.join(", ")
            );
        }
    }
    let _ = writeln!(
        s,
        "* **Sway is zero by construction.** The reference heading is the RTK course (ψ = atan2(v_n, v_e) above 1 m/s), \
         so the reference body velocity is (|v|, 0): `vel_v_rmse_mps` measures the estimated sway itself, not an error \
         against a measured sway, and a car's real sideslip (a few tenths of a m/s in tight turns) is counted as error \
         in neither direction. `vel_u_rmse_mps` (surge) is the comparable velocity error."
    );
    let sway = list(&|n| {
        let (vu, vv) = (mean(n, "vel_u_rmse_mps"), mean(n, "vel_v_rmse_mps"));
        (vv > vu).then(|| format!("{n} ({vv:.2} vs {vu:.2} m/s)"))
    });
    if !sway.is_empty() {
        let _ = writeln!(
            s,
            "* **Estimated sway exceeds the surge error** (RMS sideways speed vs surge error) for: {}. The reference \
             has no sway and a car's real sideslip is at most a few tenths of a m/s, so most of this is error.",
            sway.join(", ")
        );
    }
    let _ = writeln!(
        s,
        "* **The reference heading is the course.** Scoring ψ against it charges any sideslip to the estimator; \
         below 1 m/s the course is held, so the heading error at stops reflects the last course."
    );
    let input_psi_deg = ctx.facts.heading_error_rms_rad.to_degrees();
    match ctx.heading {
        HeadingChoice::Gyro => {
            let _ = writeln!(
                s,
                "* **Heading input.** The log has no AHRS: the estimators get the bias-corrected gyro integrated and seeded once \
                 from the GNSS course ({input_psi_deg:.2}° RMS from the reference while moving). Its error is a slow drift, not \
                 the white noise the estimators model with σ = {:.1}°.",
                ctx.assumed.noise.heading_sigma_rad.to_degrees()
            );
        }
        HeadingChoice::Reference => {
            let _ = writeln!(
                s,
                "* **Heading input (semi-synthetic).** The estimators get the reference heading plus white noise of the σ \
                 they assume ({input_psi_deg:.2}° RMS from the reference while moving)."
            );
        }
    }
    let lag = list(&|n| {
        let psi = mean(n, "heading_rmse_deg");
        (psi.is_finite() && input_psi_deg.is_finite() && psi > 2.0 * input_psi_deg).then(|| {
            format!(
                "{n} ({psi:.2}°, yaw rate {:.2} °/s)",
                mean(n, "yaw_rate_rmse_dps")
            )
        })
    });
    if !lag.is_empty() {
        let _ = writeln!(
            s,
            "* **Heading lag.** Heading error more than twice that of the heading input: {}. These filters smooth ψ and \
             r more than the vehicle's yaw dynamics allow (the gyro reaches {:.1} °/s on this log).",
            lag.join(", "),
            ctx.facts.max_yaw_rate_radps.to_degrees()
        );
    }
    let _ = writeln!(
        s,
        "* **Road grade.** {}",
        match ctx.grade {
            GradeChoice::None => "Not compensated: the planar model has no pitch, so on a grade θ the levelled forward \
                specific force carries g·sin θ, which every estimator integrates as acceleration (the ablation table \
                shows what compensating it changes).",
            GradeChoice::Reference => "Compensated with g·sin θ from the reference's vertical velocity (semi-synthetic): \
                the planar model has no pitch, and without this a grade θ puts g·sin θ into a_x (the ablation table \
                shows what it costs).",
        }
    );
    let _ = writeln!(
        s,
        "* **An accelerometer bias the static start does not show.** While driving straight the levelled IMU reads \
         a_x {:+.3} and a_y {:+.3} m/s² more than the reference acceleration (mean over {} samples) — most likely road \
         camber and a vehicle attitude different from where the levelling was taken. Estimators without bias states \
         integrate it; `ins-ekf-bias` / `ins-rts-bias` carry accelerometer and gyro bias states.",
        ctx.facts.straight_bias_mps2[0], ctx.facts.straight_bias_mps2[1], ctx.facts.straight_samples
    );
    let _ = writeln!(
        s,
        "* **Stops on slopes.** At the stops after the start ({:.1} s in all) the levelled IMU reads a_x {:+.3}, \
         a_y {:+.3} m/s² on average: a car standing on a slope reads g·sin θ, and no grade compensation applies at \
         rest (the grade is taken from the velocity). None of the estimators has a zero-velocity update, so each stop \
         becomes a velocity drift (visible in the velocity figure of `--plot`).",
        ctx.facts.stop_duration_s, ctx.facts.stop_mean_mps2[0], ctx.facts.stop_mean_mps2[1]
    );
    let nees = list(&|n| Some(format!("{n} {:.1}", mean(n, "nees_pos"))));
    let _ = writeln!(
        s,
        "* **Consistency.** Mean position NEES (ideal 2): {}. Above 2 the filter's covariance understates its \
         error — here because the real IMU error is neither white nor as small as assumed.",
        nees.join(", ")
    );
    let st = ctx.facts.static_noise;
    let _ = writeln!(
        s,
        "* **IMU noise.** At rest the 20 Hz stream's accelerometer σ is {} m/s² and the gyro σ {} °/s; while driving, the \
         accelerometer differs from the reference acceleration by {:.3} m/s² RMS (grade, vibration, lever arm, the \
         mount-yaw fit, the reference's own differentiation noise) and the gyro by {:.3} °/s. The planar model has no \
         term for most of that, so a filter tuned to the at-rest σ over-trusts its IMU while moving (the \
         `--imu-noise static` row of the ablation table).",
        st.map_or("-".into(), |x| format!("{:.4}", x.accel_sigma_mps2)),
        st.map_or("-".into(), |x| format!("{:.4}", x.gyro_sigma_radps.to_degrees())),
        ctx.facts.residual.accel_sigma_mps2,
        ctx.facts.residual.gyro_sigma_radps.to_degrees()
    );
    let _ = writeln!(
        s,
        "* **Semi-synthetic parts.** The GNSS errors are simulated (white{} on a cm-level track), so the GNSS is \
         better behaved than a real single-frequency receiver (no multipath, no correlated error unless asked for); \
         the mount yaw is fitted against the reference (one constant){}. The IMU, the vehicle motion and the timing \
         are real.",
        if ctx.gnss_desc.contains("Gauss") { " plus Gauss–Markov" } else { "" },
        if ctx.grade == GradeChoice::Reference { ", and so is the grade" } else { "" }
    );
    let _ = writeln!(
        s,
        "* **Confidence intervals** cover the GNSS noise draw on this one drive; they say nothing about other drives, \
         vehicles or IMUs."
    );
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn pairs_parse_and_refuse_garbage() {
        assert_eq!(parse_pair("1.5,30"), Ok((1.5, 30.0)));
        assert_eq!(parse_pair(" 200 , 215 "), Ok((200.0, 215.0)));
        assert_eq!(parse_pair("-1,2e1"), Ok((-1.0, 20.0)));
        assert!(parse_pair("1").unwrap_err().contains("two numbers"));
        assert!(parse_pair("1,2,3").unwrap_err().contains("two numbers"));
        assert!(parse_pair("a,2").unwrap_err().contains("`a`"));
        assert!(parse_pair("1,inf").unwrap_err().contains("`inf`"));
        assert!(parse_pair("nan,1").is_err());
    }

    #[test]
    fn sample_std_and_rms_by_hand() {
        // 1, 2, 3, 4: mean 2.5, Σ(x − x̄)² = 5, s = √(5/3).
        assert_relative_eq!(
            sample_std([1.0, 2.0, 3.0, 4.0]),
            (5.0f64 / 3.0).sqrt(),
            epsilon = 1e-15
        );
        assert!(sample_std([1.0]).is_nan());
        // RMS of 3, 4: √(25/2).
        assert_relative_eq!(rms([3.0, 4.0]), 12.5f64.sqrt(), epsilon = 1e-15);
        assert!(rms(std::iter::empty()).is_nan());
    }

    fn imu(t_s: f64, ax: f64, ay: f64, r: f64, psi: f64) -> ImuSample {
        ImuSample {
            t_s,
            psi_rad: psi,
            r_radps: r,
            ax_mps2: ax,
            ay_mps2: ay,
            imu3d: None,
        }
    }

    #[test]
    fn static_noise_pools_the_two_accelerometer_axes() {
        // Inside [0, 0.15]: ax = 1, −1, 1, −1 → s² = 4/3; ay = 0, 0, 2, 2 →
        // s² = 4/3; pooled σ = √(4/3). r = 0, 0.1, 0, 0.1 → s² = 0.01/3.
        // The sample at 0.2 s (outside) would change everything.
        let s = [
            imu(0.0, 1.0, 0.0, 0.0, 0.0),
            imu(0.05, -1.0, 0.0, 0.1, 0.0),
            imu(0.10, 1.0, 2.0, 0.0, 0.0),
            imu(0.15, -1.0, 2.0, 0.1, 0.0),
            imu(0.20, 50.0, 50.0, 5.0, 0.0),
        ];
        let e = static_imu_noise(&s, [0.0, 0.15]);
        assert_eq!(e.samples, 4);
        assert_relative_eq!(e.accel_sigma_mps2, (4.0f64 / 3.0).sqrt(), epsilon = 1e-12);
        assert_relative_eq!(e.gyro_sigma_radps, (0.01f64 / 3.0).sqrt(), epsilon = 1e-12);
    }

    fn truth(t_s: f64, u: f64, ax: f64, r: f64, psi: f64) -> TruthSample {
        TruthSample {
            t_s,
            u_mps: u,
            ax_mps2: ax,
            r_radps: r,
            psi_rad: psi,
            ..TruthSample::default()
        }
    }

    #[test]
    fn residuals_and_heading_error_only_while_moving() {
        let s = [
            imu(0.0, 9.0, 9.0, 9.0, 3.0),   // reference at rest: skipped
            imu(0.05, 0.5, 0.0, 0.2, 0.1),  // moving
            imu(0.10, -0.5, 0.0, 0.0, 0.0), // moving
            imu(0.15, 0.0, 0.0, 0.0, 0.0),  // no reference sample: skipped
        ];
        let r = [
            truth(0.0, 0.0, 0.0, 0.0, 0.0),
            truth(0.05, 5.0, 0.0, 0.0, -0.1),
            truth(0.10, 5.0, 0.0, 0.1, 0.0),
        ];
        let e = residual_imu_noise(&s, &r, 2.0);
        assert_eq!(e.samples, 2);
        // ax residuals ±0.5 → RMS 0.5; ay 0 → pooled √(½·0.25).
        assert_relative_eq!(e.accel_sigma_mps2, 0.125f64.sqrt(), epsilon = 1e-12);
        // r residuals 0.2, −0.1 → √(0.05/2).
        assert_relative_eq!(e.gyro_sigma_radps, 0.025f64.sqrt(), epsilon = 1e-12);
        // ψ errors 0.2, 0 → √(0.02).
        assert_relative_eq!(
            heading_error_rms_rad(&s, &r, 3.0),
            0.02f64.sqrt(),
            epsilon = 1e-12
        );
        // Wrapped: 3.1 vs −3.1 is 0.0832 rad apart, not 6.2.
        let w = heading_error_rms_rad(
            &[imu(0.0, 0.0, 0.0, 0.0, 3.1)],
            &[truth(0.0, 5.0, 0.0, 0.0, -3.1)],
            3.0,
        );
        assert_relative_eq!(w, 2.0 * std::f64::consts::PI - 6.2, epsilon = 1e-12);
    }

    #[test]
    fn straight_bias_uses_fast_straight_samples_only() {
        let s = [
            imu(0.0, 0.3, 0.5, 0.0, 0.0),  // fast, straight
            imu(0.05, 0.1, 0.1, 0.0, 0.0), // fast, straight
            imu(0.10, 9.0, 9.0, 0.1, 0.0), // turning at 5.7 °/s: skipped
            imu(0.15, 9.0, 9.0, 0.0, 0.0), // slow: skipped
        ];
        let r = [
            truth(0.0, 6.0, 0.1, 0.0, 0.0),
            truth(0.05, 6.0, 0.0, 0.0, 0.0),
            truth(0.10, 6.0, 0.0, 0.0, 0.0),
            truth(0.15, 1.0, 0.0, 0.0, 0.0),
        ];
        // a_x: (0.3 − 0.1 + 0.1 − 0)/2 = 0.15; a_y: (0.5 + 0.1)/2 = 0.3.
        let (b, n) = straight_bias(&s, &r, 5.0, STRAIGHT_MAX_YAW_RATE_RADPS);
        assert_eq!(n, 2);
        assert_relative_eq!(b[0], 0.15, epsilon = 1e-12);
        assert_relative_eq!(b[1], 0.3, epsilon = 1e-12);
        assert_relative_eq!(
            STRAIGHT_MAX_YAW_RATE_RADPS,
            2f64.to_radians(),
            epsilon = 1e-15
        );
        let (b, n) = straight_bias(&s, &r, 50.0, 1.0);
        assert_eq!(n, 0);
        assert!(b[0].is_nan());
    }

    #[test]
    fn stop_mean_counts_only_stops_after_the_first_motion() {
        let s = [
            imu(0.0, 5.0, 5.0, 0.0, 0.0),   // static start: not counted
            imu(0.05, 9.0, 9.0, 0.0, 0.0),  // moving
            imu(0.10, -0.6, 0.2, 0.0, 0.0), // stopped after moving
            imu(0.15, -0.8, 0.0, 0.0, 0.0), // stopped
        ];
        let r = [
            truth(0.0, 0.0, 0.0, 0.0, 0.0),
            truth(0.05, 2.0, 0.0, 0.0, 0.0),
            truth(0.10, 0.05, 0.0, 0.0, 0.0),
            truth(0.15, 0.0, 0.0, 0.0, 0.0),
        ];
        let (m, n) = stop_mean(&s, &r, 0.1);
        assert_eq!(n, 2);
        assert_relative_eq!(m[0], -0.7, epsilon = 1e-12);
        assert_relative_eq!(m[1], 0.1, epsilon = 1e-12);
    }

    #[derive(clap::Parser)]
    struct Cli {
        #[command(flatten)]
        a: ReplayArgs,
    }

    fn parse(v: &[&str]) -> ReplayArgs {
        use clap::Parser;
        Cli::try_parse_from(["replay", "LOG"].iter().chain(v))
            .map_or_else(|e| panic!("{e}"), |c| c.a)
    }

    fn facts() -> ImuFacts {
        ImuFacts {
            static_noise: Some(ImuNoiseEstimate {
                accel_sigma_mps2: 0.02,
                gyro_sigma_radps: 0.001,
                samples: 100,
            }),
            static_window_s: Some([0.0, 5.0]),
            residual: ImuNoiseEstimate {
                accel_sigma_mps2: 0.5,
                gyro_sigma_radps: 0.04,
                samples: 1000,
            },
            heading_error_rms_rad: 0.03,
            straight_bias_mps2: [0.0, 0.2],
            straight_samples: 10,
            stop_mean_mps2: [0.1, 0.0],
            stop_duration_s: 3.0,
            max_yaw_rate_radps: 0.5,
        }
    }

    #[test]
    fn assumed_noise_says_where_each_sigma_comes_from() {
        // Defaults: SPEC Table 3 for the IMU, the injected GNSS σ.
        let a = assumed_noise(&parse(&[]), &facts(), 20.0).unwrap();
        assert_eq!(a.noise, SensorNoise::default());
        assert!(
            a.provenance[1].contains("SPEC Table 3"),
            "{:?}",
            a.provenance
        );
        // Gauss–Markov: the root sum of squares √(2.5² + 1.5²) = 2.9155 m.
        let a = assumed_noise(
            &parse(&["--gauss-markov", "1.5,30", "--imu-noise", "static"]),
            &facts(),
            20.0,
        )
        .unwrap();
        assert_relative_eq!(a.noise.gnss_sigma_m, 8.5f64.sqrt(), epsilon = 1e-12);
        assert_eq!(
            (a.noise.accel_sigma_mps2, a.noise.gyro_sigma_radps),
            (0.02, 0.001)
        );
        assert!(
            a.provenance[1].contains("static window 0.00–5.00 s"),
            "{:?}",
            a.provenance
        );
        let a = assumed_noise(
            &parse(&[
                "--imu-noise",
                "residual",
                "--gyro-sigma-dps",
                "2",
                "--heading-sigma-deg",
                "3",
                "--gnss-rate",
                "2",
            ]),
            &facts(),
            20.0,
        )
        .unwrap();
        assert_eq!(a.noise.accel_sigma_mps2, 0.5);
        assert_relative_eq!(a.noise.gyro_sigma_radps, 2f64.to_radians(), epsilon = 1e-15);
        assert_relative_eq!(
            a.noise.heading_sigma_rad,
            3f64.to_radians(),
            epsilon = 1e-15
        );
        assert_eq!(a.noise.gnss_rate_hz, 2.0);
        // No static window: static is refused, not silently replaced.
        let mut f = facts();
        f.static_noise = None;
        let e = assumed_noise(&parse(&["--imu-noise", "static"]), &f, 20.0).unwrap_err();
        assert!(e.0.contains("no usable static window"), "{}", e.0);
    }

    #[test]
    fn ablation_flips_one_choice_each() {
        let base = parse(&["--grade", "reference", "--report", "r.md", "--ablation"]);
        let v = ablation_variants(&base);
        let labels: Vec<&str> = v.iter().map(|(l, _)| l.as_str()).collect();
        assert_eq!(v.len(), 4, "{labels:?}");
        assert_eq!(v[0].1.grade, GradeChoice::None);
        assert_eq!(v[1].1.imu_noise, ImuNoiseChoice::Static);
        assert_eq!(v[2].1.imu_noise, ImuNoiseChoice::Residual);
        assert_eq!(v[3].1.heading, HeadingChoice::Reference);
        for (_, a) in &v {
            assert!(a.report.is_none() && a.compare_sim.is_empty());
        }
        // Everything else is the base's.
        assert_eq!(v[1].1.grade, GradeChoice::Reference);
    }

    #[test]
    fn argument_checks_name_the_flag() {
        for (flags, needle) in [
            (vec!["--gnss-sigma", "0"], "--gnss-sigma 0"),
            (vec!["--gnss-rate", "0"], "--gnss-rate 0"),
            (vec!["--gauss-markov", "1,0"], "--gauss-markov TAU 0"),
            (vec!["--gauss-markov=-1,5"], "--gauss-markov SIGMA -1"),
            (vec!["--outage", "5,5"], "--outage 5,5"),
            (vec!["--heading-sigma-deg", "0"], "--heading-sigma-deg 0"),
            (vec!["--accel-sigma", "0"], "--accel-sigma 0"),
            (vec!["--gyro-sigma-dps=-1"], "--gyro-sigma-dps -1"),
            (vec!["--warmup=-1"], "--warmup -1"),
            (vec!["--max-duration", "inf"], "--max-duration inf"),
        ] {
            let e = validate_args(&parse(&flags)).unwrap_err();
            assert!(e.0.starts_with(needle), "{flags:?}: {}", e.0);
        }
        assert_eq!(validate_args(&parse(&[])), Ok(()));
    }

    #[test]
    fn estimator_names_resolve_with_beta_variants() {
        let base = default_estimator_params();
        let names: Vec<String> = ["ins-ekf", "cascade", "cascade-b1.35"]
            .iter()
            .map(|s| s.to_string())
            .collect();
        let e = resolve_estimators(&names, &base).unwrap();
        assert_eq!(e.len(), 3);
        assert_eq!(e[0].config.name(), "ins-ekf");
        match (&e[1].config, &e[2].config) {
            (EstimatorConfig::Cascade(a), EstimatorConfig::Cascade(b)) => {
                assert_eq!(a.beta, 1.0);
                assert_eq!(b.beta, 1.35);
                assert_eq!(b.n, a.n, "other parameters from the base");
            }
            other => panic!("{other:?}"),
        }
        let e = resolve_estimators(&["ins-rts-bias".to_string()], &base).unwrap();
        match &e[0].config {
            EstimatorConfig::InsRts(p) => assert_eq!(p.bias_states, BiasStates::AccelAndGyro),
            other => panic!("{other:?}"),
        }
        for (bad, needle) in [
            (vec!["kalman"], "unknown estimator `kalman`"),
            (vec!["naive-ca-bias"], "unknown estimator `naive-ca-bias`"),
            (vec!["cascade-bx"], "β must be"),
            (vec!["cascade-b-1"], "β must be"),
            (vec!["cascade-binf"], "β must be"),
            (vec!["ins-ekf", "ins-ekf"], "listed twice"),
            (vec![], "empty"),
        ] {
            let names: Vec<String> = bad.iter().map(|s| s.to_string()).collect();
            let err = resolve_estimators(&names, &base).unwrap_err();
            assert!(err.0.contains(needle), "{}", err.0);
        }
    }

    fn metrics(pos: f64, vel: f64) -> Metrics {
        let mut m = Metrics::nan();
        m.pos_rmse_m = pos;
        m.vel_rmse_mps = vel;
        m
    }

    #[test]
    fn monte_carlo_summaries_and_paired_differences() {
        let runs: Vec<RunResult> = [(1.0, 3.0, 2.0), (2.0, 5.0, 2.5), (3.0, 7.0, 3.5)]
            .iter()
            .map(|&(a, b, g)| RunResult {
                gnss_rmse_m: g,
                per_estimator: vec![("a".into(), metrics(a, 0.1)), ("b".into(), metrics(b, 0.2))],
            })
            .collect();
        let mc = MonteCarlo::from_runs(vec![1, 2, 3], &runs);
        let a = mc.get("a", "pos_rmse_m").unwrap();
        assert_relative_eq!(a.mean, 2.0, epsilon = 1e-15);
        assert_relative_eq!(a.std, 1.0, epsilon = 1e-15);
        assert_relative_eq!(mc.gnss_rmse_m.mean, 8.0 / 3.0, epsilon = 1e-15);
        // b − a = 2, 3, 4: mean 3, sd 1.
        let d = mc.paired("b", "a", "pos_rmse_m").unwrap();
        assert_relative_eq!(d.mean, 3.0, epsilon = 1e-15);
        assert_relative_eq!(d.std, 1.0, epsilon = 1e-15);
        assert_eq!(mc.get("a", "dr_rmse_m").unwrap().n_nan, 3);
        assert!(mc.get("c", "pos_rmse_m").is_none());
        assert!(mc.get("a", "nope").is_none());
        let json: serde_json::Value = serde_json::from_str(&mc.to_json("drive")).unwrap();
        assert_eq!(json["seeds"], serde_json::json!([1, 2, 3]));
        assert_eq!(json["estimators"]["a"]["pos_rmse_m"]["mean"], 2.0);
        assert!(json["estimators"]["a"]["dr_rmse_m"]["mean"].is_null());
        // t₀.₉₇₅,₂ = 4.302653: CI 2 ± 4.302653/√3.
        assert_relative_eq!(a.ci_high - 2.0, 4.302653 / 3f64.sqrt(), epsilon = 1e-5);
        assert_eq!(
            fmt_ci(&a),
            format!("2.000 [{:.3}, {:.3}]", a.ci_low, a.ci_high)
        );
    }

    #[test]
    fn report_is_built_from_the_numbers_and_survives_nan() {
        use vdbench_replay::FrontEndReport;
        let report = FrontEndReport {
            imu_lines_read: 10,
            imu_boundary_lines_dropped: 2,
            imu_repeats_dropped: 1,
            imu_same_time_dropped: 0,
            imu_native_rate_hz: 100.0,
            imu_mean_rate_hz: 98.0,
            imu_rate_hz: 20.0,
            static_window_s: Some([0.0, 5.0]),
            levelling: None,
            gyro_bias_radps: [0.0; 3],
            accel_scale: 1.0,
            gravity_mps2: 9.8,
            heading_used: HeadingSource::GyroSeededFromGnssCourse { min_speed_mps: 3.0 },
            heading_seed_t_s: 12.5,
            mount_yaw_rad: std::f64::consts::PI,
            gnss_fixes: 4,
            gnss_not_fixed: 0,
            span_s: 3.0,
        };
        let data = ReplayData {
            imu: vec![],
            reference: vec![],
            rtk_fixes: vec![],
            notes: vec!["a front-end note".into()],
            t0_s: 0.0,
            report,
        };
        let runs: Vec<RunResult> = [(1.0, 0.5), (2.0, 0.7)]
            .iter()
            .map(|&(p, v)| RunResult {
                gnss_rmse_m: 3.0,
                per_estimator: vec![
                    ("ins-ekf".into(), metrics(p, v)),
                    ("cascade".into(), metrics(p + 3.0, v + 1.0)),
                ],
            })
            .collect();
        let mc = MonteCarlo::from_runs(vec![1, 2], &runs);
        let assumed = AssumedNoise {
            noise: SensorNoise::default(),
            provenance: vec!["GNSS σ 2.5 m: the injected white noise".into()],
        };
        let f = facts();
        let ctx = ReportContext {
            command: "vdbench replay LOG --seeds 2".into(),
            log_name: "drive",
            data: &data,
            facts: &f,
            assumed: &assumed,
            gnss_desc: "white",
            mc: &mc,
            bound: None,
            sims: &[],
            ablation: &[],
            heading: HeadingChoice::Gyro,
            grade: GradeChoice::None,
            warmup_s: 0.0,
        };
        let md = markdown_report(&ctx);
        for needle in [
            "```\nvdbench replay LOG --seeds 2\n```",
            "gyro z integrated, seeded from the GNSS course at 12.50 s",
            "α = 180.00°",
            "* a front-end note",
            "| ins-ekf | 1.500 [",
            // ins-ekf 1.5 m < 3 m GNSS; cascade 4.5 m is not.
            "better — ins-ekf 50 %; no better — cascade 150 %",
            "cascade +1.000 (surge",
            "19 of 20 iterations have no fresh fix",
            "| cascade | - | not computed |",
        ] {
            assert!(md.contains(needle), "report lacks `{needle}`:\n{md}");
        }
    }

    #[test]
    fn verdicts_against_the_thesis_ranges() {
        assert_eq!(verdict(0.3, THESIS_DR_RANGE_M), "below the range (better)");
        assert_eq!(verdict(0.4, THESIS_DR_RANGE_M), "inside the range");
        assert_eq!(verdict(1.2, THESIS_DR_RANGE_M), "inside the range");
        assert_eq!(verdict(1.3, THESIS_DR_RANGE_M), "above the range (worse)");
        assert_eq!(verdict(f64::NAN, THESIS_DR_RANGE_M), "not computed");
    }
}
