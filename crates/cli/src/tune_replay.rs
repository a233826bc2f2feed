//! `vdbench tune --replay LOG…`: the groups of a tuning run from real logs
//! with a reference, through the replay pipeline of `vdbench replay` with its
//! defaults (front end with gyro heading, degraded GNSS 1 Hz / 2.5 m white,
//! SPEC Table 3 IMU σ's, no warm-up): one group per log, or with
//! `--blocks K` one group per time block of a single log (K equal spans of
//! the IMU time line, each replayed from its own start). Run i of every
//! group is GNSS degradation seed `seed + i`.

use anyhow::Result;
use toml_edit::DocumentMut;
use vdbench_replay::{
    degrade, detect_format, process_drive, read_drive, DegradeParams, FrontEndOptions,
};
use vdbench_sweep::metrics::MetricsConfig;

use crate::cmd_tune::{Group, Streams, TuneArgs};
use crate::UsageError;
use vdbench_config::{self as config, apply_override, load_scenario_doc, SourceDoc};
use vdbench_study::replay::{assumed_noise, ImuFacts, ReplayParams};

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
        let data = process_drive(raw, &FrontEndOptions::default()).map_err(bad)?;
        if data.reference.is_empty() {
            return Err(UsageError(format!(
                "{}: the log has no reference track to tune against",
                log.display()
            ))
            .into());
        }
        let facts = ImuFacts::measure(&data, &data.reference_at_imu_times());
        let noise = assumed_noise(&rargs, &facts, data.report.imu_rate_hz)?.noise;
        let degrade_params = DegradeParams {
            rate_hz: rargs.gnss_rate_hz,
            white_sigma_m: rargs.gnss_sigma_m,
            gauss_markov: None,
            outages: Vec::new(),
            outliers: None,
        };
        let seeds: Vec<u64> = (0..args.runs as u64).map(|i| args.seed + i).collect();
        let fixes: Vec<Vec<vdbench_types::GnssFix>> = {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(jobs).build()?;
            pool.install(|| {
                seeds
                    .par_iter()
                    .map(|&s| degrade(&data.rtk_fixes, &degrade_params, s))
                    .collect::<std::result::Result<_, _>>()
            })
            .map_err(bad)?
        };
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
            let runs: Vec<Streams> = fixes
                .iter()
                .map(|g| Streams {
                    truth: data
                        .reference
                        .iter()
                        .copied()
                        .filter(|s| inside(s.t_s))
                        .collect(),
                    gnss: g.iter().copied().filter(|f| inside(f.t_s)).collect(),
                    imu: data.imu.iter().copied().filter(|s| inside(s.t_s)).collect(),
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
