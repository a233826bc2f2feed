//! `vdbench tune`'s data and orchestration (issue 17; the search itself is
//! [`vdbench_sweep::tune`]): the groups of a tuning run — simulated
//! scenarios, or replay logs opened as `vdbench replay` opens them
//! ([`crate::replay::open_log`], any log format, the same options) with
//! one group per log or per time block — the problem the search scores
//! (a candidate's estimator configuration per group, the per-run
//! objective), the check that every grid value configures, the run and its
//! Markdown report.
//!
//! The caller maps a candidate's values to an [`EstimatorConfig`] per group
//! (the binary edits scenario documents); nothing here reads TOML or flags.

use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;

use anyhow::Result;
use rayon::prelude::*;
use vdbench_estimator::{EstimatorConfig, SensorNoise};
use vdbench_replay::{reference_at_imu_times, reference_truth, ReplayData};
use vdbench_sim::{SimOutput, SimScenario};
use vdbench_sweep::metrics::MetricsConfig;
use vdbench_sweep::tune::{
    report_markdown, tune, FoldPlan, Item, Objective, ReportHeader, TuneError, TuneOptions,
    TuneParam, TuneProgress, TuneReport, TuneTarget,
};
use vdbench_types::{GnssFix, ImuSample, TruthSample};

use crate::replay::{self, assumed_noise, open_log, ImuFacts, LogOptions, ReplayParams};
use crate::UsageError;

/// The estimators `vdbench tune` can tune (ins-rts shares ins-ekf's
/// parameters).
pub const TUNABLE: [&str; 3] = ["cascade", "naive-ca", "ins-ekf"];

/// One run's streams.
#[derive(Debug, Clone, PartialEq)]
pub struct Streams {
    /// Truth or reference.
    pub truth: Vec<TruthSample>,
    /// GNSS fixes.
    pub gnss: Vec<GnssFix>,
    /// IMU samples.
    pub imu: Vec<ImuSample>,
}

impl From<SimOutput> for Streams {
    fn from(s: SimOutput) -> Self {
        Self {
            truth: s.truth,
            gnss: s.gnss,
            imu: s.imu,
        }
    }
}

/// The data of one group: its runs' streams, and how they are scored.
#[derive(Debug, Clone, PartialEq)]
pub struct TuneGroup {
    /// Name in reports.
    pub name: String,
    /// What the estimator is told about its sensors.
    pub noise: SensorNoise,
    /// What is scored.
    pub metrics: MetricsConfig,
    /// The streams of each run.
    pub runs: Vec<Streams>,
}

/// Runs `f` on a local pool of `jobs` threads.
fn in_pool<T: Send>(jobs: usize, f: impl FnOnce() -> T + Send) -> Result<T> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs)
        .build()
        .map_err(|e| anyhow::anyhow!("cannot start {jobs} worker threads: {e}"))?;
    Ok(pool.install(f))
}

/// A scenario's group: `sim` simulated once per seed.
pub fn simulated_group(
    name: &str,
    sim: &SimScenario,
    noise: SensorNoise,
    metrics: MetricsConfig,
    seeds: &[u64],
    jobs: usize,
) -> Result<TuneGroup> {
    let runs: Vec<Streams> = in_pool(jobs, || {
        seeds
            .par_iter()
            .map(|&s| vdbench_sim::simulate(sim, s).map(Streams::from))
            .collect::<std::result::Result<Vec<_>, _>>()
    })??;
    Ok(TuneGroup {
        name: name.to_string(),
        noise,
        metrics,
        runs,
    })
}

/// The replay logs of a tuning run and how they are read.
#[derive(Clone, Copy)]
pub struct ReplayGroups<'a> {
    /// The logs (any format `vdbench replay` reads).
    pub logs: &'a [PathBuf],
    /// How each is read ([`open_log`]).
    pub log_options: &'a LogOptions,
    /// The replay's parameters of each log (its front end; the rest at
    /// `vdbench replay`'s defaults).
    pub params: &'a dyn Fn(&Path) -> ReplayParams,
    /// GNSS degradation seeds: run i is seed i.
    pub seeds: &'a [u64],
    /// With one log: this many time blocks, each a group.
    pub blocks: usize,
    /// Worker threads.
    pub jobs: usize,
}

/// The groups of `vdbench tune --replay`: through the replay pipeline of
/// `vdbench replay` (front end, the GNSS as `vdbench replay` takes it —
/// degraded 1 Hz / 2.5 m white when the log's only source is an RTK track,
/// SPEC Table 3 IMU σ's, no warm-up unless asked): one group per log, or
/// with `blocks` K one group per time block of a single log (K equal spans
/// of the IMU time line). Run i of every group is seed i.
pub fn replay_groups(g: &ReplayGroups<'_>) -> Result<Vec<TuneGroup>> {
    if g.blocks == 0 || (g.blocks > 1 && g.logs.len() != 1) {
        return Err(UsageError("--blocks K (K >= 2) splits exactly one --replay log; several logs are the groups themselves".into()).into());
    }
    let mut groups = Vec::new();
    for log in g.logs {
        groups.extend(log_groups(g, log)?);
    }
    Ok(groups)
}

/// One seed's front-end output and the reference as its truth.
type SeedStreams = (ReplayData, Vec<TruthSample>);

/// One log's streams per seed (front end and reference as truth), and what
/// its estimators are told.
fn log_streams(
    g: &ReplayGroups<'_>,
    log: &Path,
    params: &ReplayParams,
) -> Result<(Vec<SeedStreams>, SensorNoise)> {
    let bad = |e: vdbench_replay::ReplayError| UsageError(format!("{}: {e}", log.display()));
    let raw = open_log(log, g.log_options)?;
    let reference = raw.reference_track().ok_or_else(|| {
        UsageError(format!(
            "{}: the log has no reference track to tune against",
            log.display()
        ))
    })?;
    // The replay's own path per seed: the robot's data (its GNSS degraded
    // per seed when its only source is an RTK track), the front end, the
    // reference as truth.
    let per_seed = |s: u64| -> std::result::Result<_, vdbench_replay::ReplayError> {
        let robot = replay::robot_for_seed(params, &raw, s)?;
        let data = replay::front_end(params, &robot, None, s)?;
        let truth = reference_truth(&reference, &data, &replay::frontend_options(params, s))?;
        Ok((data, truth))
    };
    let streams: Vec<(ReplayData, Vec<TruthSample>)> = in_pool(g.jobs, || {
        g.seeds
            .par_iter()
            .map(|&s| per_seed(s))
            .collect::<std::result::Result<_, _>>()
    })?
    .map_err(bad)?;
    let Some((data, truth)) = streams.first() else {
        return Err(UsageError("--runs must be at least 1".into()).into());
    };
    let facts = ImuFacts::measure(data, &reference_at_imu_times(truth, &data.imu));
    let noise = assumed_noise(params, &facts, data.report.imu_rate_hz)?.noise;
    Ok((streams, noise))
}

/// The groups of one log: the whole log, or its time blocks.
fn log_groups(g: &ReplayGroups<'_>, log: &Path) -> Result<Vec<TuneGroup>> {
    let params = (g.params)(log);
    let (streams, noise) = log_streams(g, log, &params)?;
    let data = &streams[0].0;
    let (t_a, t_b) = match (data.imu.first(), data.imu.last()) {
        (Some(a), Some(b)) => (a.t_s, b.t_s),
        _ => return Err(UsageError(format!("{}: no IMU samples", log.display())).into()),
    };
    let name = replay::log_name(log);
    let k = g.blocks;
    let mut groups = Vec::new();
    for b in 0..k {
        let lo = t_a + (t_b - t_a) * b as f64 / k as f64;
        let hi = if b + 1 == k {
            f64::INFINITY
        } else {
            t_a + (t_b - t_a) * (b + 1) as f64 / k as f64
        };
        let inside = |t: f64| t >= lo && t < hi;
        let runs: Vec<Streams> = streams
            .iter()
            .map(|(d, truth)| Streams {
                truth: truth.iter().copied().filter(|s| inside(s.t_s)).collect(),
                gnss: d.gnss.iter().copied().filter(|f| inside(f.t_s)).collect(),
                imu: d.imu.iter().copied().filter(|s| inside(s.t_s)).collect(),
            })
            .collect();
        if runs
            .first()
            .is_some_and(|r| r.gnss.len() < 10 || r.truth.is_empty())
        {
            return Err(UsageError(format!(
                "{name}: time block {b} of {k} holds fewer than 10 fixes; use fewer --blocks"
            ))
            .into());
        }
        groups.push(TuneGroup {
            name: if k > 1 {
                format!("{name} block {}/{k}", b + 1)
            } else {
                name.clone()
            },
            noise,
            metrics: MetricsConfig {
                warmup_s: params.warmup_s,
                steady_state_window_s: None,
            },
            runs,
        });
    }
    Ok(groups)
}

/// A candidate's estimator configuration in group `group`, or why it
/// cannot be made.
pub type Configure<'a> = dyn Fn(usize, &[f64]) -> Result<EstimatorConfig, String> + Sync + 'a;

/// What is tuned and how (everything but the groups and their
/// configuration).
#[derive(Debug, Clone)]
pub struct TuneSetup<'a> {
    /// The estimator tuned.
    pub estimator: &'a str,
    /// The objective as the user wrote it (reports, fingerprint).
    pub objective_text: &'a str,
    /// The per-run objective.
    pub objective: Objective,
    /// The folds as the user wrote them.
    pub folds_text: &'a str,
    /// The folds.
    pub folds: FoldPlan,
    /// Runs per group.
    pub runs: usize,
    /// Seed of run 0.
    pub seed: u64,
    /// Most coordinate-search passes.
    pub passes: usize,
    /// Worker threads.
    pub jobs: usize,
    /// The resume store.
    pub store: PathBuf,
    /// Keep the values a previous call computed.
    pub resume: bool,
    /// The tuned parameters (grids and start values).
    pub params: Vec<TuneParam>,
}

/// The problem as [`vdbench_sweep::tune`] sees it.
struct Target<'a> {
    groups: &'a [TuneGroup],
    configure: &'a Configure<'a>,
    objective: &'a Objective,
}

impl TuneTarget for Target<'_> {
    type Prepared = Vec<EstimatorConfig>;

    fn prepare(
        &self,
        values: &[f64],
    ) -> Result<Self::Prepared, Box<dyn std::error::Error + Send + Sync>> {
        (0..self.groups.len())
            .map(|g| (self.configure)(g, values).map_err(Into::into))
            .collect()
    }

    fn evaluate(
        &self,
        configs: &Self::Prepared,
        item: Item,
    ) -> Result<f64, Box<dyn std::error::Error + Send + Sync>> {
        let g = &self.groups[item.group];
        let s = &g.runs[item.run];
        let r = vdbench_sweep::pipeline::score_streams(
            &s.truth,
            &s.gnss,
            &s.imu,
            std::slice::from_ref(&configs[item.group]),
            &g.noise,
            &g.metrics,
        )?;
        Ok(self.objective.value(&r.per_estimator[0].1))
    }
}

/// Every grid value (and start value) must give a valid configuration in
/// every group: checked before any run, so a bad range fails at once. The
/// error names the parameter as `param_text` gives it.
pub fn check_grids(
    setup: &TuneSetup<'_>,
    groups: usize,
    configure: &Configure<'_>,
    param_text: &dyn Fn(usize) -> String,
) -> Result<(), UsageError> {
    let params = &setup.params;
    for (i, p) in params.iter().enumerate() {
        for &v in p.grid.iter().chain([&p.default]) {
            let mut values: Vec<f64> = params.iter().map(|q| q.default).collect();
            values[i] = v;
            for g in 0..groups {
                configure(g, &values).map_err(|e| {
                    UsageError(format!("--param {}: value {v:e}: {e}", param_text(i)))
                })?;
            }
        }
    }
    Ok(())
}

/// FNV-1a over the problem's text (`extra`: what the caller adds per
/// group, e.g. its scenario document): the store's fingerprint.
pub fn fingerprint(setup: &TuneSetup<'_>, groups: &[TuneGroup], extra: &[String]) -> String {
    use std::fmt::Write as _;
    let mut text = format!(
        "vdbench tune v1 {}\nestimator={}\nobjective={}\nruns={} seed={} folds={} passes={}\nparams={:?}\n",
        env!("CARGO_PKG_VERSION"),
        setup.estimator,
        setup.objective_text,
        setup.runs,
        setup.seed,
        setup.folds_text,
        setup.passes,
        setup.params
    );
    for (i, g) in groups.iter().enumerate() {
        let _ = write!(
            text,
            "group {} {:?} {:?}\n{}\n",
            g.name,
            g.noise,
            g.metrics,
            extra.get(i).map_or("", String::as_str)
        );
        let _ = writeln!(
            text,
            "streams {}",
            g.runs
                .iter()
                .map(|r| r.imu.len() + r.gnss.len())
                .sum::<usize>()
        );
    }
    format!("{:016x}", vdbench_sim::rng::fnv1a_64(text.as_bytes()))
}

/// Runs the search and the cross-validation. An interruption (`cancel`)
/// says how to resume; an impossible problem is a [`UsageError`].
pub fn run_tune(
    setup: &TuneSetup<'_>,
    groups: &[TuneGroup],
    configure: &Configure<'_>,
    fingerprint: String,
    cancel: &AtomicBool,
    progress: &(dyn Fn(TuneProgress) + Sync),
) -> Result<TuneReport> {
    let options = TuneOptions {
        max_passes: setup.passes,
        jobs: setup.jobs,
        folds: setup.folds,
        store: Some(setup.store.clone()),
        resume: setup.resume,
        fingerprint,
    };
    let target = Target {
        groups,
        configure,
        objective: &setup.objective,
    };
    let names: Vec<String> = groups.iter().map(|g| g.name.clone()).collect();
    match tune(
        &target,
        &setup.params,
        &names,
        setup.runs,
        &options,
        cancel,
        progress,
    ) {
        Ok(r) => Ok(r),
        Err(TuneError::Interrupted { done }) => anyhow::bail!(
            "tune interrupted after {done} evaluations (kept in {}); resume with the same command and --resume",
            setup.store.display()
        ),
        Err(e @ (TuneError::Invalid(_) | TuneError::Folds(_))) => {
            Err(UsageError(e.to_string()).into())
        }
        Err(e) => Err(e.into()),
    }
}

/// The Markdown report of a finished tuning run.
pub fn markdown(setup: &TuneSetup<'_>, groups: &[TuneGroup], report: &TuneReport) -> String {
    let header = ReportHeader {
        estimator: setup.estimator,
        objective: setup.objective_text,
        group_names: groups.iter().map(|g| g.name.as_str()).collect(),
        runs: setup.runs,
        seed: setup.seed,
        folds: setup.folds_text,
        passes: setup.passes,
    };
    report_markdown(&header, report)
}

/// Parses `--folds`: `scenarios` (or `groups`), `seeds:K`, or
/// `scenarios+seeds:K` (or `groups+seeds:K`), K ≥ 2.
pub fn parse_folds(text: &str) -> Result<FoldPlan, UsageError> {
    let bad = || {
        UsageError(format!(
            "--folds `{text}`: expected scenarios, seeds:K or scenarios+seeds:K (K >= 2)"
        ))
    };
    let k = |s: &str| s.parse::<usize>().ok().filter(|&k| k >= 2).ok_or_else(bad);
    let t = text.trim();
    if t == "scenarios" || t == "groups" {
        return Ok(FoldPlan {
            by_group: true,
            seed_folds: 1,
        });
    }
    if let Some(rest) = t.strip_prefix("seeds:") {
        return Ok(FoldPlan {
            by_group: false,
            seed_folds: k(rest)?,
        });
    }
    match t
        .strip_prefix("scenarios+seeds:")
        .or_else(|| t.strip_prefix("groups+seeds:"))
    {
        Some(rest) => Ok(FoldPlan {
            by_group: true,
            seed_folds: k(rest)?,
        }),
        None => Err(bad()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn folds_parse() {
        assert_eq!(
            parse_folds("scenarios").unwrap(),
            FoldPlan {
                by_group: true,
                seed_folds: 1
            }
        );
        assert_eq!(
            parse_folds("seeds:4").unwrap(),
            FoldPlan {
                by_group: false,
                seed_folds: 4
            }
        );
        assert_eq!(
            parse_folds("scenarios+seeds:2").unwrap(),
            FoldPlan {
                by_group: true,
                seed_folds: 2
            }
        );
        assert!(parse_folds("seeds:1").is_err());
        assert!(parse_folds("drives").is_err());
    }
}
