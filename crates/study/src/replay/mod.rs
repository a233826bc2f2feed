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
use std::path::{Path, PathBuf};
use vdbench_estimator::{EstimatorConfig, SensorNoise};
use vdbench_replay::{
    degrade_records, process_drive, process_drive_oracle, reference_at_imu_times, reference_truth,
    reference_truth_noted, DegradeParams, FrontEndOptions, GnssSource, GradeCompensation,
    HeadingSource, MountYaw, RawDrive, ReferenceTrack, ReplayData, ReplayError, RobotLog,
};
use vdbench_sweep::metrics::{MetricsConfig, RunResult};
use vdbench_sweep::pipeline::EstimateTraces;
use vdbench_types::{GnssFix, TruthSample};

use crate::estimators::NamedEstimator;
use crate::UsageError;

pub mod mcap;
pub mod noise;
pub mod open;
pub mod outage;
pub mod outputs;
pub mod plot;
pub mod receiver;
pub mod report;
pub mod score_log;
pub mod tables;
#[cfg(test)]
mod tests;

pub use noise::{assumed_noise, AssumedNoise, ImuFacts, ImuNoiseEstimate};
use noise::{HEADING_CHECK_MIN_SPEED_MPS, RESIDUAL_MIN_SPEED_MPS};
pub use open::{list_topics, open_log, LogOptions};
pub use plot::plot_first_seed;
pub use report::{
    markdown_report, verdict, ReportContext, THESIS_DR_RANGE_M, THESIS_VEL_RANGE_MPS,
};
pub use tables::{fmt_ci, metrics_table, summary_table, MonteCarlo};

/// The replay's default degraded GNSS: white noise per axis [m] (SPEC Table 3).
pub const DEFAULT_GNSS_SIGMA_M: f64 = vdbench_types::spec_gnss::SIGMA_M;
/// The replay's default degraded-GNSS rate [Hz] (SPEC Table 3).
pub const DEFAULT_GNSS_RATE_HZ: f64 = vdbench_types::spec_gnss::RATE_HZ;
/// The heading σ the estimators assume by default [°] (SPEC Table 3).
pub const DEFAULT_HEADING_SIGMA_DEG: f64 = 5.0;

/// What one replay experiment runs: the degraded GNSS, the heading and
/// grade choices, where the IMU σ come from, the warm-up. The binary fills
/// it from `vdbench replay`'s flags (the names below are theirs; the error
/// messages of [`validate`] name the flags).
#[derive(Debug, Clone, PartialEq)]
pub struct ReplayParams {
    /// The log (for messages).
    pub log: PathBuf,
    /// Keep only the first S seconds of the log (`--max-duration`) \[s\].
    pub max_duration_s: Option<f64>,
    /// White noise added to the RTK track, per axis (`--gnss-sigma`) \[m\].
    pub gnss_sigma_m: f64,
    /// Rate of the degraded GNSS (`--gnss-rate`) \[Hz\].
    pub gnss_rate_hz: f64,
    /// Gauss–Markov GNSS error: stationary σ \[m\], correlation time τ \[s\].
    pub gauss_markov: Option<(f64, f64)>,
    /// Dropped fixes in \[T0, T1) seconds after the log's start (`--outage`).
    pub outages_s: Vec<(f64, f64)>,
    /// Outliers: (fraction of fixes, distance \[m\]) (`--outliers`).
    pub outliers: Option<(f64, f64)>,
    /// The heading source (`--heading`).
    pub heading: HeadingChoice,
    /// Heading σ the estimators assume (`--heading-sigma-deg`) \[°\].
    pub heading_sigma_deg: f64,
    /// Where the IMU σ come from (`--imu-noise`).
    pub imu_noise: ImuNoiseChoice,
    /// Accelerometer σ replacing `imu_noise`'s (`--accel-sigma`) \[m/s²\].
    pub accel_sigma_mps2: Option<f64>,
    /// Gyro σ replacing `imu_noise`'s (`--gyro-sigma-dps`) \[°/s\].
    pub gyro_sigma_dps: Option<f64>,
    /// Road-grade handling (`--grade`).
    pub grade: GradeChoice,
    /// Exclude the first S seconds from every metric (`--warmup`) \[s\].
    pub warmup_s: f64,
    /// Worker threads for the seeds (None: rayon's global pool).
    pub jobs: Option<u64>,
    /// The front end's other options (`--imu-rate`, `--init`, `--static-…`);
    /// heading, grade and duration are set from the fields above.
    pub frontend: FrontEndOptions,
    /// Which GNSS the estimators fuse (`--gnss`).
    pub gnss: GnssChoice,
    /// Allow the options that read the reference (`--oracle`): their
    /// results are oracles, labelled so everywhere.
    pub oracle: bool,
}

/// Which GNSS the estimators fuse (`--gnss`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
pub enum GnssChoice {
    /// Degrade when the log's only position source is an RTK-grade track
    /// (an RTKLIB .pos, or fixes ≥ 90 % RTK with no separate reference);
    /// else the GNSS as recorded.
    Auto,
    /// The receiver's fixes as recorded: nothing added.
    AsRecorded,
    /// An experiment: the log's GNSS, an RTK-grade track, decimated and
    /// noised by --gnss-rate, --gnss-sigma, --gauss-markov, --outage,
    /// --outliers.
    Degrade,
}

impl Default for ReplayParams {
    /// The defaults of `vdbench replay` (the binary's flags take theirs from here).
    fn default() -> Self {
        Self {
            log: PathBuf::new(),
            max_duration_s: None,
            gnss_sigma_m: DEFAULT_GNSS_SIGMA_M,
            gnss_rate_hz: DEFAULT_GNSS_RATE_HZ,
            gauss_markov: None,
            outages_s: Vec::new(),
            outliers: None,
            heading: HeadingChoice::Gyro,
            heading_sigma_deg: DEFAULT_HEADING_SIGMA_DEG,
            imu_noise: ImuNoiseChoice::Spec,
            accel_sigma_mps2: None,
            gyro_sigma_dps: None,
            grade: GradeChoice::None,
            warmup_s: 0.0,
            jobs: None,
            frontend: FrontEndOptions::default(),
            gnss: GnssChoice::Auto,
            oracle: false,
        }
    }
}

/// The heading source of `--heading`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
pub enum HeadingChoice {
    /// Gyro z integrated, seeded from the GNSS course once above 3 m/s.
    Gyro,
    /// ORACLE: the reference (RTK course) heading plus white noise (needs --oracle).
    Reference,
}

/// Road-grade handling (`--grade`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
pub enum GradeChoice {
    /// Leave a_x as levelled: on a grade θ it carries g·sin θ.
    None,
    /// ORACLE: subtract g·sin θ, θ from the reference's vertical velocity (needs --oracle).
    Reference,
}

/// The source of the estimators' IMU σ (`--imu-noise`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
pub enum ImuNoiseChoice {
    /// Standard deviation over the front end's static window (sensor noise at rest).
    Static,
    /// ORACLE (needs --oracle): RMS of IMU − reference while moving (≥ 2
    /// m/s): sensor noise plus what the planar model leaves out.
    Residual,
    /// SPEC Table 3: 0.6 m/s², 5 °/s.
    Spec,
}

/// Checks the numeric parameters; errors name the flag.
pub fn validate(params: &ReplayParams) -> std::result::Result<(), UsageError> {
    let bad = |flag: &str, value: f64, allowed: &str| {
        Err(UsageError(format!("{flag} {value}: allowed {allowed}")))
    };
    if let Some(d) = params.max_duration_s {
        if !(d.is_finite() && d > 0.0) {
            return bad("--max-duration", d, "a finite time > 0 s");
        }
    }
    if !(params.gnss_sigma_m.is_finite() && params.gnss_sigma_m > 0.0) {
        return bad(
            "--gnss-sigma",
            params.gnss_sigma_m,
            "a finite σ > 0 m (the estimators weight fixes by 1/σ²)",
        );
    }
    if !(params.gnss_rate_hz.is_finite() && params.gnss_rate_hz > 0.0) {
        return bad("--gnss-rate", params.gnss_rate_hz, "a finite rate > 0 Hz");
    }
    if let Some((s, tau)) = params.gauss_markov {
        if s < 0.0 {
            return bad("--gauss-markov SIGMA", s, "σ ≥ 0 m");
        }
        if tau <= 0.0 {
            return bad("--gauss-markov TAU", tau, "τ > 0 s");
        }
    }
    for &(a, b) in &params.outages_s {
        if a >= b {
            return Err(UsageError(format!(
                "--outage {a},{b}: allowed T0 < T1 (seconds after the log's start)"
            )));
        }
    }
    if let Some((fraction, dist)) = params.outliers {
        if !(0.0..=1.0).contains(&fraction) {
            return bad("--outliers FRACTION", fraction, "a fraction in [0, 1]");
        }
        if dist < 0.0 {
            return bad("--outliers M", dist, "a distance ≥ 0 m");
        }
    }
    if !(params.heading_sigma_deg.is_finite() && params.heading_sigma_deg > 0.0) {
        return bad(
            "--heading-sigma-deg",
            params.heading_sigma_deg,
            "a finite σ > 0° (the estimators weight the heading by 1/σ²)",
        );
    }
    if let Some(a) = params.accel_sigma_mps2 {
        if !(a.is_finite() && a > 0.0) {
            return bad("--accel-sigma", a, "a finite σ > 0 m/s²");
        }
    }
    if let Some(g) = params.gyro_sigma_dps {
        if !(g.is_finite() && g > 0.0) {
            return bad("--gyro-sigma-dps", g, "a finite σ > 0 °/s");
        }
    }
    if !(params.warmup_s.is_finite() && params.warmup_s >= 0.0) {
        return bad("--warmup", params.warmup_s, "a finite time ≥ 0 s");
    }
    if !params.oracle {
        let oracle_uses = [
            (
                params.heading == HeadingChoice::Reference,
                "--heading reference",
            ),
            (params.grade == GradeChoice::Reference, "--grade reference"),
            (
                params.imu_noise == ImuNoiseChoice::Residual,
                "--imu-noise residual",
            ),
            (
                matches!(
                    params.frontend.mount_yaw,
                    MountYaw::OracleFitToReference { .. }
                ),
                "--mount-yaw oracle",
            ),
        ];
        if let Some((_, flag)) = oracle_uses.iter().find(|(on, _)| *on) {
            return Err(UsageError(format!(
                "{flag} reads the reference, which only the scorer may read: it is an oracle experiment; add --oracle to run it (its results are labelled ORACLE)"
            )));
        }
    }
    Ok(())
}

/// The names of the oracle options in use (empty when none: an honest run).
pub fn oracle_options(params: &ReplayParams) -> Vec<&'static str> {
    let mut v = Vec::new();
    if params.heading == HeadingChoice::Reference {
        v.push("--heading reference");
    }
    if params.grade == GradeChoice::Reference {
        v.push("--grade reference");
    }
    if params.imu_noise == ImuNoiseChoice::Residual {
        v.push("--imu-noise residual");
    }
    if matches!(
        params.frontend.mount_yaw,
        MountYaw::OracleFitToReference { .. }
    ) {
        v.push("--mount-yaw oracle");
    }
    v
}

/// Whether this replay degrades the log's GNSS (per [`GnssChoice`]).
pub fn degrades(params: &ReplayParams, raw: &RawDrive) -> bool {
    match params.gnss {
        GnssChoice::Degrade => true,
        GnssChoice::AsRecorded => false,
        GnssChoice::Auto => raw.only_source_is_rtk(),
    }
}

/// The robot's data for `seed`: its GNSS as recorded, or degraded from its
/// RTK-grade track (the only GNSS the front end and the estimators see).
pub fn robot_for_seed(
    params: &ReplayParams,
    raw: &RawDrive,
    seed: u64,
) -> std::result::Result<RobotLog, ReplayError> {
    if !degrades(params, raw) {
        return Ok(raw.robot_as_recorded());
    }
    let log_start_s = match (raw.imu.first(), raw.gnss.first()) {
        (Some(i), Some(g)) => i.t_s.max(g.t_s),
        _ => raw.gnss.first().map_or(0.0, |g| g.t_s),
    };
    let fixes = degrade_records(&raw.gnss, &degrade_params(params), seed, log_start_s)?;
    Ok(raw.robot_with_gnss(
        fixes,
        GnssSource::Degraded {
            recipe: gnss_description(params),
            seed,
        },
    ))
}

/// The front end on `robot` (the oracle variant when `--oracle` is on and
/// an oracle option is in use).
pub fn front_end(
    params: &ReplayParams,
    robot: &RobotLog,
    reference: Option<&ReferenceTrack>,
    seed: u64,
) -> std::result::Result<ReplayData, ReplayError> {
    let opts = frontend_options(params, seed);
    match reference {
        Some(r) if params.oracle && !oracle_options(params).is_empty() => {
            process_drive_oracle(robot, r, &opts)
        }
        _ => process_drive(robot, &opts),
    }
}

/// The share of the reference's span that has estimates (issue 22): from
/// the estimators' start to the reference's end, over its span.
pub fn coverage(reference: &[TruthSample], estimates_start_s: f64) -> f64 {
    match (reference.first(), reference.last()) {
        (Some(a), Some(b)) if b.t_s > a.t_s => {
            ((b.t_s - estimates_start_s.max(a.t_s)) / (b.t_s - a.t_s)).clamp(0.0, 1.0)
        }
        _ => f64::NAN,
    }
}

/// A replay error is the user's input (a malformed log, an impossible
/// option): exit status 2, the message as the replay crate wrote it (file,
/// line, column).
pub fn input_error(e: ReplayError) -> anyhow::Error {
    UsageError(e.to_string()).into()
}

/// The front-end options of a replay with this heading seed.
pub(crate) fn frontend_options(params: &ReplayParams, seed: u64) -> FrontEndOptions {
    let heading = match params.heading {
        HeadingChoice::Gyro => FrontEndOptions::default().heading,
        HeadingChoice::Reference => HeadingSource::OracleReference {
            noise_sigma_rad: params.heading_sigma_deg.to_radians(),
            seed,
        },
    };
    FrontEndOptions {
        heading,
        grade: match params.grade {
            GradeChoice::None => GradeCompensation::None,
            GradeChoice::Reference => GradeCompensation::OracleFromReference,
        },
        max_duration_s: params.max_duration_s,
        ..params.frontend.clone()
    }
}

/// The degraded-GNSS parameters of the arguments.
fn degrade_params(params: &ReplayParams) -> DegradeParams {
    DegradeParams {
        rate_hz: params.gnss_rate_hz,
        white_sigma_m: params.gnss_sigma_m,
        gauss_markov: params.gauss_markov,
        outages: params.outages_s.clone(),
        outliers: params.outliers,
    }
}

/// What one seed produced.
pub struct SeedRun {
    /// Its metrics.
    pub result: RunResult,
    /// Every estimate (kept for the first seed only).
    pub traces: Option<EstimateTraces>,
    /// The GNSS the estimators fused.
    pub gnss: Vec<GnssFix>,
}

/// What every seed shares.
struct SeedJob<'a> {
    raw: &'a RawDrive,
    reference: &'a ReferenceTrack,
    /// The front end's output and its truth when they are the same for
    /// every seed (GNSS as recorded, no seeded oracle heading).
    shared: Option<(&'a ReplayData, &'a [TruthSample])>,
    params: &'a ReplayParams,
    estimators: &'a [NamedEstimator],
    noise: &'a SensorNoise,
    metrics: &'a MetricsConfig,
}

impl SeedJob<'_> {
    /// Runs one seed: the robot's data for it, the front end, every
    /// estimator, the score; `keep` keeps every estimate. Output names are
    /// the replay's (the pipeline would call a second cascade `cascade#2`).
    fn run(&self, seed: u64, keep: bool) -> Result<SeedRun> {
        let own;
        let (data, truth): (&ReplayData, &[TruthSample]) = match self.shared {
            Some(shared) => shared,
            None => {
                let robot = robot_for_seed(self.params, self.raw, seed).map_err(input_error)?;
                let data = front_end(self.params, &robot, Some(self.reference), seed)
                    .map_err(input_error)?;
                let truth =
                    reference_truth(self.reference, &data, &frontend_options(self.params, seed))
                        .map_err(input_error)?;
                own = (data, truth);
                (&own.0, &own.1)
            }
        };
        let configs: Vec<EstimatorConfig> =
            self.estimators.iter().map(|e| e.config.clone()).collect();
        // External estimators get the seed in their protocol header.
        let run = vdbench_estimator::RunInfo {
            scenario: "replay".to_string(),
            seed: Some(seed),
        };
        // An estimator that fails (an external process) does not lose the
        // others' results: `vdbench replay` writes them and marks it (issue 26).
        let (mut result, traces) = vdbench_sweep::pipeline::score_streams_for_run_keep_going(
            truth,
            &data.gnss,
            &data.imu,
            &configs,
            self.noise,
            self.metrics,
            &run,
            keep,
        )
        .with_context(|| format!("replaying seed {seed}"))?;
        let mut traces = keep.then_some(traces);
        for f in &mut result.failures {
            if let Some(i) = result
                .per_estimator
                .iter()
                .position(|(n, _)| *n == f.estimator)
            {
                f.estimator.clone_from(&self.estimators[i].name);
            }
        }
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
            gnss: data.gnss.clone(),
        })
    }
}

/// One configuration of the replay run over every seed.
pub struct Experiment {
    /// The first seed's front-end output.
    pub first: ReplayData,
    /// The reference as truth over the span (the first seed's frame).
    pub reference: Vec<TruthSample>,
    /// The reference at the IMU times.
    pub reference_at_imu: Vec<TruthSample>,
    /// The share of the reference's span with estimates.
    pub coverage: f64,
    /// Measured IMU facts.
    pub facts: ImuFacts,
    /// What the estimators assumed.
    pub assumed: AssumedNoise,
    /// Every seed, in order (the first keeps its estimates).
    pub runs: Vec<SeedRun>,
    /// The Monte Carlo summary.
    pub mc: MonteCarlo,
}

/// The error of a log without a reference, where one is needed.
pub fn no_reference(params: &ReplayParams) -> anyhow::Error {
    UsageError(format!(
        "{}: the log has no reference track to score against (documented CSV logs need reference.csv)",
        params.log.display()
    ))
    .into()
}

/// The front end on the robot's data for `seed`, and the log's reference
/// placed in its map frame as the scorer places it: the reference track,
/// the front end's output (its notes end with how the scorer placed the
/// reference, a fitted frame saying by how much) and the reference as
/// truth. What `experiment` and `score --log` ([`score_log`]) start from.
pub(crate) fn placed_reference(
    params: &ReplayParams,
    raw: &RawDrive,
    seed: u64,
) -> Result<(ReferenceTrack, ReplayData, Vec<TruthSample>)> {
    let reference = raw.reference_track().ok_or_else(|| no_reference(params))?;
    let robot = robot_for_seed(params, raw, seed).map_err(input_error)?;
    let mut data = front_end(params, &robot, Some(&reference), seed).map_err(input_error)?;
    let (truth, reference_notes) =
        reference_truth_noted(&reference, &data, &frontend_options(params, seed))
            .map_err(input_error)?;
    data.notes
        .extend(reference_notes.into_iter().map(|n| format!("scorer: {n}")));
    Ok((reference, data, truth))
}

/// Runs the front end and every seed for `params` (on `raw`, read once).
pub fn experiment(
    params: &ReplayParams,
    raw: &RawDrive,
    estimators: &[NamedEstimator],
    seeds: &[u64],
) -> Result<Experiment> {
    let first_seed = seeds[0];
    let (reference, first, truth) = placed_reference(params, raw, first_seed)?;
    let reference_at_imu = reference_at_imu_times(&truth, &first.imu);
    let facts = ImuFacts::measure(&first, &reference_at_imu);
    let assumed = assumed_noise(params, &facts, first.report.imu_rate_hz)?;
    assumed
        .noise
        .validate()
        .map_err(|e| UsageError(format!("assumed sensor noise: {e}")))?;
    let metrics = MetricsConfig {
        warmup_s: params.warmup_s,
        steady_state_window_s: None,
    };
    let per_seed = degrades(params, raw) || params.heading == HeadingChoice::Reference;
    // Seeds in parallel, collected in seed order: the same bits for any
    // number of threads.
    let job = SeedJob {
        raw,
        reference: &reference,
        shared: (!per_seed).then_some((&first, truth.as_slice())),
        params,
        estimators,
        noise: &assumed.noise,
        metrics: &metrics,
    };
    let runs: Vec<SeedRun> = in_pool(params.jobs, || {
        seeds
            .par_iter()
            .map(|&seed| job.run(seed, seed == first_seed))
            .collect()
    })?;
    let results: Vec<RunResult> = runs.iter().map(|r| r.result.clone()).collect();
    let mc = MonteCarlo::from_runs(seeds.to_vec(), &results);
    Ok(Experiment {
        coverage: coverage(&truth, first.estimates_start_s),
        first,
        reference: truth,
        reference_at_imu,
        facts,
        assumed,
        runs,
        mc,
    })
}

/// A replay of a log without a reference: the front end and every
/// estimate, not scored (`vdbench score` scores them later).
pub struct UnscoredRun {
    /// The front end's output.
    pub data: ReplayData,
    /// Every estimator's estimates, in order.
    pub traces: EstimateTraces,
    /// What the estimators assumed.
    pub assumed: AssumedNoise,
}

/// Runs every estimator on a log without a reference (GNSS as recorded).
pub fn unscored(
    params: &ReplayParams,
    raw: &RawDrive,
    estimators: &[NamedEstimator],
    seed: u64,
) -> Result<UnscoredRun> {
    let robot = robot_for_seed(params, raw, seed).map_err(input_error)?;
    let data = front_end(params, &robot, None, seed).map_err(input_error)?;
    let facts = ImuFacts::measure(&data, &[]);
    let assumed = assumed_noise(params, &facts, data.report.imu_rate_hz)?;
    let configs: Vec<EstimatorConfig> = estimators.iter().map(|e| e.config.clone()).collect();
    let run = vdbench_estimator::RunInfo {
        scenario: "replay".to_string(),
        seed: Some(seed),
    };
    let mut traces = vdbench_sweep::pipeline::estimate_streams_for_run(
        &data.gnss,
        &data.imu,
        &configs,
        &assumed.noise,
        &run,
    )
    .context("replaying the log")?;
    for ((name, _), e) in traces.iter_mut().zip(estimators) {
        name.clone_from(&e.name);
    }
    Ok(UnscoredRun {
        data,
        traces,
        assumed,
    })
}

/// The variants `--ablation` runs: each flips one choice of `params`.
pub fn ablation_variants(params: &ReplayParams) -> Vec<(String, ReplayParams)> {
    let mut v = Vec::new();
    let with = |f: &dyn Fn(&mut ReplayParams)| {
        let mut a = params.clone();
        f(&mut a);
        a
    };
    v.push(match params.grade {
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
        if params.imu_noise != choice
            || params.accel_sigma_mps2.is_some()
            || params.gyro_sigma_dps.is_some()
        {
            v.push((
                label.to_string(),
                with(&|a| {
                    a.imu_noise = choice;
                    a.accel_sigma_mps2 = None;
                    a.gyro_sigma_dps = None;
                }),
            ));
        }
    }
    v.push(match params.heading {
        HeadingChoice::Gyro => (
            format!(
                "`--heading reference` (RTK course + N(0, {}°), semi-synthetic)",
                params.heading_sigma_deg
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

/// Runs every [`ablation_variants`] of `params` over the same seeds and
/// estimators.
pub fn ablations(
    params: &ReplayParams,
    raw: &RawDrive,
    estimators: &[NamedEstimator],
    seeds: &[u64],
) -> Result<Vec<Ablation>> {
    let mut ablation = Vec::new();
    for (label, variant) in ablation_variants(params) {
        let v = experiment(&variant, raw, estimators, seeds)
            .with_context(|| format!("ablation {label}"))?;
        ablation.push(Ablation {
            label,
            provenance: v.assumed.provenance,
            mc: v.mc,
        });
    }
    Ok(ablation)
}

/// Runs `work` on a pool of `jobs` threads (rayon's global pool when None).
pub fn in_pool<T: Send>(jobs: Option<u64>, work: impl FnOnce() -> Result<T> + Send) -> Result<T> {
    match jobs {
        Some(j) => rayon::ThreadPoolBuilder::new()
            .num_threads(usize::try_from(j).unwrap_or(1))
            .build()
            .context("starting the worker threads")?
            .install(work),
        None => work(),
    }
}

/// The degraded-GNSS recipe, in words.
pub fn gnss_description(params: &ReplayParams) -> String {
    let mut s = format!(
        "RTK track decimated to {} Hz + white N(0, {} m²) per axis",
        params.gnss_rate_hz,
        params.gnss_sigma_m * params.gnss_sigma_m
    );
    if let Some((sig, tau)) = params.gauss_markov {
        let _ = write!(s, " + Gauss–Markov σ {sig} m, τ {tau} s");
    }
    for (a, b) in &params.outages_s {
        let _ = write!(s, ", outage [{a}, {b}) s");
    }
    if let Some((fraction, dist)) = params.outliers {
        let _ = write!(
            s,
            ", {} % of fixes replaced by {dist} m outliers",
            100.0 * fraction
        );
    }
    s
}

/// The measured IMU facts, in one line.
pub fn facts_line(f: &ImuFacts) -> String {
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

/// Runs the scenario `name` (loaded from `file` as `spec`) with the replay's
/// estimators and seeds.
pub fn simulate_comparison(
    name: &str,
    file: &Path,
    mut spec: vdbench_sweep::RunSpec,
    estimators: &[NamedEstimator],
    seeds: &[u64],
    jobs: Option<u64>,
) -> Result<SimComparison> {
    spec.estimators = estimators.iter().map(|e| e.config.clone()).collect();
    let work = || -> Result<Vec<RunResult>> {
        seeds
            .par_iter()
            .map(|&seed| {
                let mut r = vdbench_sweep::pipeline::run_once(&spec, seed)
                    .with_context(|| format!("simulating {name} seed {seed}"))?;
                for ((name, _), e) in r.per_estimator.iter_mut().zip(estimators) {
                    name.clone_from(&e.name);
                }
                Ok(r)
            })
            .collect()
    };
    let runs = in_pool(jobs, work)?;
    Ok(SimComparison {
        name: name.to_string(),
        file: file.to_path_buf(),
        mc: MonteCarlo::from_runs(seeds.to_vec(), &runs),
    })
}

/// Every estimator's coverage with its gaps (issue 26), on the IMU times of
/// the first seed over the scored span, as the `coverage` metric measures
/// it: from the earliest sample of any stream plus the warm-up to the
/// reference's end (the part before the estimators start is a gap).
pub fn coverage_of_traces(
    ex: &Experiment,
    traces: &[(String, vdbench_types::Trace)],
    warmup_s: f64,
) -> Vec<(String, Option<vdbench_sweep::coverage::Coverage>)> {
    let gnss = &ex.runs[0].gnss;
    let t0 = [
        ex.reference.first().map(|s| s.t_s),
        gnss.first().map(|f| f.t_s),
        ex.first.imu.first().map(|s| s.t_s),
    ]
    .into_iter()
    .flatten()
    .fold(f64::INFINITY, f64::min);
    let end = ex.reference.last().map_or(f64::NAN, |s| s.t_s);
    let grid: Vec<f64> = ex.first.imu.iter().map(|s| s.t_s).collect();
    traces
        .iter()
        .map(|(name, est)| {
            let times: Vec<f64> = est.iter().map(|e| e.t_s).collect();
            let c = vdbench_sweep::coverage::of_times(&grid, &times, t0 + warmup_s, end);
            (name.clone(), Some(c))
        })
        .collect()
}

/// The name a log goes by in reports, metrics.json and the default output
/// directory: a bag file's stem (a bag file is a log of its own); for any
/// other file, the directory it was read from (a `.pos` lies in its log's
/// folder); a directory's own name.
pub fn log_name(path: &Path) -> String {
    if path.is_file() && vdbench_rosbag::is_bag(path) {
        if let Some(stem) = path.file_stem() {
            return stem.to_string_lossy().into_owned();
        }
    }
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
