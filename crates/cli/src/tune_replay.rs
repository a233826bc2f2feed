//! `vdbench tune --replay LOG…`: the groups of a tuning run from real logs
//! with a reference, through the replay pipeline of `vdbench replay` with its
//! defaults (front end with gyro heading and the in-motion alignment, the
//! GNSS as `vdbench replay` takes it — degraded 1 Hz / 2.5 m white when the
//! log's only source is an RTK track,
//! SPEC Table 3 IMU σ's, no warm-up): one group per log, or with
//! `--blocks K` one group per time block of a single log (K equal spans of
//! the IMU time line, each replayed from its own start). Run i of every
//! group is GNSS degradation seed `seed + i`.

use anyhow::Result;
use toml_edit::DocumentMut;
use vdbench_replay::{
    detect_format, read_drive, reference_at_imu_times, reference_truth, FrontEndOptions,
};
use vdbench_sweep::metrics::MetricsConfig;

use crate::cmd_tune::{Group, Streams, TuneArgs};
use crate::UsageError;
use vdbench_config::{self as config, apply_override, load_scenario_doc, SourceDoc};
use vdbench_study::replay::{self, assumed_noise, ImuFacts, ReplayParams};

/// The base estimator document: `--config FILE` or an empty scenario, with `--set`.
fn base_doc(args: &TuneArgs) -> Result<(DocumentMut, String)> {
    let src = match &args.config {
        Some(p) => SourceDoc::read(p)?,
        None => SourceDoc::parse("name = \"replay\"\n", "(replay: default estimators)")?,
    };
    let mut doc = src.to_mut();
    for a in &args.set {
        let (k, v) = config::parse_override(a)?;
        apply_override(&mut doc, &k, v)?;
    }
    let label = format!("{} (with {})", src.file(), args.set.join(", "));
    load_scenario_doc(&doc, &label)?;
    Ok((doc, label))
}

/// The groups of `--replay`.
pub fn replay_groups(args: &TuneArgs, jobs: usize) -> Result<Vec<Group>> {
    use rayon::prelude::*;
    if args.blocks == 0 || (args.blocks > 1 && args.replay.len() != 1) {
        return Err(UsageError("--blocks K (K >= 2) splits exactly one --replay log; several logs are the groups themselves".into()).into());
    }
    let (doc, label) = base_doc(args)?;
    let mut groups = Vec::new();
    for log in &args.replay {
        let rargs = ReplayParams {
            log: log.clone(),
            ..ReplayParams::default()
        };
        let bad = |e: vdbench_replay::ReplayError| UsageError(format!("{}: {e}", log.display()));
        let format = detect_format(log).map_err(bad)?;
        let raw = read_drive(&format, FrontEndOptions::default().imu_time_base).map_err(bad)?;
        let reference = raw.reference_track().ok_or_else(|| {
            UsageError(format!(
                "{}: the log has no reference track to tune against",
                log.display()
            ))
        })?;
        let seeds: Vec<u64> = (0..args.runs as u64).map(|i| args.seed + i).collect();
        // The replay's own path per seed: the robot's data (its GNSS degraded
        // per seed when its only source is an RTK track), the front end,
        // the reference as truth.
        let per_seed = |s: u64| -> std::result::Result<_, vdbench_replay::ReplayError> {
            let robot = replay::robot_for_seed(&rargs, &raw, s)?;
            let data = replay::front_end(&rargs, &robot, None, s)?;
            let truth = reference_truth(&reference, &data, &FrontEndOptions::default())?;
            Ok((data, truth))
        };
        let streams: Vec<(vdbench_replay::ReplayData, Vec<vdbench_types::TruthSample>)> = {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(jobs).build()?;
            pool.install(|| {
                seeds
                    .par_iter()
                    .map(|&s| per_seed(s))
                    .collect::<std::result::Result<_, _>>()
            })
            .map_err(bad)?
        };
        let Some((data, truth)) = streams.first() else {
            return Err(UsageError("--runs must be at least 1".into()).into());
        };
        let facts = ImuFacts::measure(data, &reference_at_imu_times(truth, &data.imu));
        let noise = assumed_noise(&rargs, &facts, data.report.imu_rate_hz)?.noise;
        let (t_a, t_b) = match (data.imu.first(), data.imu.last()) {
            (Some(a), Some(b)) => (a.t_s, b.t_s),
            _ => return Err(UsageError(format!("{}: no IMU samples", log.display())).into()),
        };
        let name = log.file_name().map_or_else(
            || log.display().to_string(),
            |n| n.to_string_lossy().into_owned(),
        );
        let k = args.blocks;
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
            groups.push(Group {
                name: if k > 1 {
                    format!("{name} block {}/{k}", b + 1)
                } else {
                    name.clone()
                },
                doc: doc.clone(),
                label: label.clone(),
                noise,
                metrics: MetricsConfig {
                    warmup_s: rargs.warmup_s,
                    steady_state_window_s: None,
                },
                runs,
            });
        }
    }
    Ok(groups)
}
