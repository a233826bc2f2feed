//! `vdbench replay`'s outputs beside the scored experiment: the robot's
//! view written out as a documented-CSV log (`--export-log`), and the
//! replay of a log without a reference ("not scored").

use crate::estimators::NamedEstimator;
use crate::replay::{self, input_error, outage, Experiment, ReplayParams, ReportContext};
use anyhow::{Context, Result};
use std::io::Write as _;
use std::path::{Path, PathBuf};
use vdbench_replay::frontend::drop_repeats;
use vdbench_replay::{logcsv, DriveFormat, RawDrive};
use vdbench_sweep::files as output;
use vdbench_sweep::write_atomic;

/// `--export-log DIR`: the robot's view of `seed` as a documented-CSV log.
/// gnss.csv holds the fixes the estimators fuse (degraded or as recorded),
/// imu.csv the raw IMU with repeated rows dropped as the front end drops
/// them for this format (so the CSV, whose repeats are kept, reads the
/// same samples), reference.csv the reference (when there is one).
pub fn export_log(dir: &Path, params: &ReplayParams, raw: &RawDrive, seed: u64) -> Result<()> {
    let robot = replay::robot_for_seed(params, raw, seed).map_err(input_error)?;
    let raw_capture = matches!(raw.format, DriveFormat::RtklibTrio { .. });
    let (imu, _) = drop_repeats(&robot.imu, raw_capture);
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    let mut files: Vec<(PathBuf, String)> = vec![
        (
            dir.join("gnss.csv"),
            logcsv::positions_csv(&robot.gnss).map_err(input_error)?,
        ),
        (dir.join("imu.csv"), logcsv::imu_csv(&imu)),
    ];
    if let Some(r) = raw.reference_track() {
        files.push((
            dir.join("reference.csv"),
            logcsv::positions_csv(&r.track).map_err(input_error)?,
        ));
    }
    for (path, text) in &files {
        write_atomic(path, text.as_bytes())
            .with_context(|| format!("writing {}", path.display()))?;
    }
    writeln!(
        std::io::stdout(),
        "wrote the robot's view of seed {seed} as a log in {} (replay it with --gnss as-recorded)",
        dir.display()
    )?;
    Ok(())
}

/// A log without a reference: the front end and every estimator run, the
/// estimates are written, and metrics.json says "not scored".
pub fn unscored(
    params: &ReplayParams,
    raw: &RawDrive,
    estimators: &[NamedEstimator],
    seed: u64,
    out_dir: &Path,
) -> Result<()> {
    let run = replay::unscored(params, raw, estimators, seed)?;
    let est_dir = out_dir.join("estimates");
    std::fs::create_dir_all(&est_dir)
        .with_context(|| format!("creating output directory {}", est_dir.display()))?;
    let mut files: Vec<(PathBuf, String)> = vec![
        (out_dir.join("gnss.csv"), output::gnss_csv(&run.data.gnss)),
        (out_dir.join("imu.csv"), output::imu_csv(&run.data.imu)),
        (out_dir.join("frontend.txt"), {
            let mut t = run.data.notes.join("\n");
            t.push('\n');
            t
        }),
    ];
    files.extend(estimate_files(&est_dir, &run.traces));
    let meta = serde_json::json!({
        "scored": false,
        "reason": "the log has no reference; score the estimates later with `vdbench score ESTIMATE --truth REFERENCE`",
        "t0_s": run.data.t0_s,
        "estimates_start_s": run.data.estimates_start_s,
        "seed": seed,
        "estimators": run.traces.iter().map(|(n, _)| n.clone()).collect::<Vec<_>>(),
    });
    files.push((out_dir.join("metrics.json"), format!("{meta:#}\n")));
    for (path, text) in &files {
        write_atomic(path, text.as_bytes())
            .with_context(|| format!("writing {}", path.display()))?;
    }
    writeln!(
        std::io::stdout(),
        "replay {}: not scored (the log has no reference)",
        params.log.display()
    )?;
    writeln!(std::io::stdout(), "front end:")?;
    for n in &run.data.notes {
        writeln!(std::io::stdout(), "  {n}")?;
    }
    writeln!(std::io::stdout(), "estimators assume:")?;
    for p in &run.assumed.provenance {
        writeln!(std::io::stdout(), "  {p}")?;
    }
    writeln!(
        std::io::stdout(),
        "wrote {} files to {} (score them with `vdbench score {}/estimates/NAME.tum --truth REFERENCE`)",
        files.len(),
        out_dir.display(),
        out_dir.display()
    )?;
    Ok(())
}

/// `estimates/<name>.csv` and `.tum` of every estimator's trace.
pub fn estimate_files(
    est_dir: &Path,
    traces: &[(String, vdbench_types::Trace)],
) -> Vec<(PathBuf, String)> {
    let mut files = Vec::with_capacity(2 * traces.len());
    for (name, estimates) in traces {
        // The cascade's columns for an estimator with diagnostics.
        let cascade = !estimates.diagnostics.is_empty();
        files.push((
            est_dir.join(format!("{name}.csv")),
            output::estimates_csv(estimates, cascade),
        ));
        files.push((
            est_dir.join(format!("{name}.tum")),
            output::estimates_tum(estimates),
        ));
    }
    files
}

/// Writes the files of the first seed (and summary.json over the seeds);
/// returns how many.
pub fn write_first_seed(
    ex: &Experiment,
    out_dir: &Path,
    log_name: &str,
    seeds: &[u64],
    provenance: serde_json::Value,
    warmup_s: f64,
) -> Result<usize> {
    let (first, mc) = (&ex.first, &ex.mc);
    let first_run = &ex.runs[0];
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
    // A failed estimator has no estimates: no files (failed.csv and
    // metrics.json name it), and an earlier run's are removed.
    let ok: Vec<(String, vdbench_types::Trace)> = traces
        .iter()
        .filter(|(n, _)| !first_run.result.failed(n))
        .cloned()
        .collect();
    files.extend(estimate_files(&est_dir, &ok));
    let produced: Vec<String> = ok.iter().map(|(n, _)| n.clone()).collect();
    crate::run_report::remove_stale(&est_dir, &produced)?;
    files.push((
        out_dir.join("metrics.json"),
        vdbench_sweep::files::run_metrics_json(
            log_name,
            seeds[0],
            &first_run.result,
            &replay::coverage_of_traces(ex, &ok, warmup_s),
        ),
    ));
    if seeds.len() > 1 {
        files.push((out_dir.join("summary.json"), mc.to_json(log_name)));
    }
    let meta = serde_json::json!({
        "log": log_name,
        "seeds": seeds,
        "provenance": provenance,
    });
    files.push((out_dir.join("meta.json"), format!("{meta:#}\n")));
    for (path, text) in &files {
        write_atomic(path, text.as_bytes())
            .with_context(|| format!("writing {}", path.display()))?;
    }
    Ok(files.len())
}

/// The terminal output: front end, assumed noise, the first seed's table,
/// the bound and the Monte Carlo table.
pub fn print_summary(
    params: &ReplayParams,
    ex: &Experiment,
    log_name: &str,
    seeds: &[u64],
    bound: &Result<vdbench_estimator::bound::Bound, vdbench_estimator::bound::BoundError>,
    files: usize,
    out_dir: &Path,
) -> Result<()> {
    let (first, mc) = (&ex.first, &ex.mc);
    let first_run = &ex.runs[0];
    let first_seed = seeds[0];
    let mut out = std::io::stdout().lock();
    writeln!(out, "replay {} ({})", params.log.display(), log_name)?;
    writeln!(out, "front end:")?;
    for n in &first.notes {
        writeln!(out, "  {n}")?;
    }
    writeln!(out, "  {}", replay::facts_line(&ex.facts))?;
    match &first.gnss_source {
        vdbench_replay::GnssSource::AsRecorded => writeln!(
            out,
            "GNSS as recorded: {} fixes fused",
            first_run.gnss.len()
        )?,
        vdbench_replay::GnssSource::Degraded { .. } => writeln!(
            out,
            "degraded GNSS: {}; {} fixes (seed {first_seed})",
            replay::gnss_description(params),
            first_run.gnss.len()
        )?,
    }
    let oracle = replay::oracle_options(params);
    if !oracle.is_empty() {
        writeln!(
            out,
            "ORACLE: {} read the reference; these results are not an online estimator's",
            oracle.join(", ")
        )?;
    }
    writeln!(out, "estimators assume:")?;
    for p in &ex.assumed.provenance {
        writeln!(out, "  {p}")?;
    }
    writeln!(
        out,
        "scored against the reference interpolated to each estimate's time; {} IMU samples from {:.2} s of {:.1} s (coverage {:.1} % of the reference span){}",
        first.imu.len(),
        first.estimates_start_s,
        first.report.span_s,
        100.0 * ex.coverage,
        if params.warmup_s > 0.0 {
            format!(", first {} s excluded", params.warmup_s)
        } else {
            String::new()
        }
    )?;
    writeln!(
        out,
        "seed {first_seed}: raw GNSS RMSE {:.3} m",
        first_run.result.gnss_rmse_m
    )?;
    write!(
        out,
        "{}",
        replay::metrics_table(&first_run.result.per_estimator)
    )?;
    let traces = first_run.traces.as_deref().unwrap_or(&[]);
    let coverage = replay::coverage_of_traces(ex, traces, params.warmup_s);
    let t0 = coverage
        .iter()
        .find_map(|(_, c)| c.as_ref().map(|c| c.span_s.0))
        .unwrap_or(0.0);
    if let Some(note) = crate::run_report::unequal_coverage_note(&coverage, t0) {
        writeln!(out, "{note}")?;
    }
    match bound {
        Ok(b) => writeln!(
            out,
            "ins-ekf model steady state: pos {:.3} m, DR {:.3} m, vel {:.3} m/s (if the motion were ins-ekf's white-acceleration process and the assumed noise the truth)",
            b.pos_rmse_m, b.dr_pos_rmse_m, b.vel_rmse_mps
        )?,
        Err(e) => writeln!(out, "ins-ekf model steady state: not available ({e})")?,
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
        write!(out, "{}", replay::summary_table(mc))?;
    }
    writeln!(out, "wrote {} files to {}", files, out_dir.display())?;
    Ok(())
}

/// The first seed's traces (empty when the run kept none).
fn first_traces(ex: &Experiment) -> &[(String, vdbench_types::Trace)] {
    ex.runs[0].traces.as_deref().unwrap_or(&[])
}

/// The first seed's 3σ containment through the `--outage` spans on stdout,
/// one line per estimator (nothing without outages).
pub fn print_outages(ex: &Experiment, outages_s: &[(f64, f64)], seed: u64) -> Result<()> {
    if outages_s.is_empty() {
        return Ok(());
    }
    for r in outage::containment(first_traces(ex), &ex.reference, outages_s) {
        writeln!(
            std::io::stdout(),
            "outage (seed {seed}): {} inside its 3σ on {:.1} % of {} estimates, max error {:.2} m",
            r.estimator,
            100.0 * r.inside,
            r.n,
            r.max_error_m
        )?;
    }
    Ok(())
}

/// Writes the Markdown report (`--report`) to `path`, its folder created:
/// [`replay::markdown_report`] with the outage containment table appended
/// when there are outages.
pub fn write_report(
    path: &Path,
    ctx: &ReportContext<'_>,
    ex: &Experiment,
    outages_s: &[(f64, f64)],
    seed: u64,
) -> Result<()> {
    let mut text = replay::markdown_report(ctx);
    if !outages_s.is_empty() {
        let rows = outage::containment(first_traces(ex), &ex.reference, outages_s);
        text.push_str(&outage::containment_markdown(&rows, outages_s, seed));
    }
    if let Some(parent) = path.parent().filter(|p| !p.as_os_str().is_empty()) {
        std::fs::create_dir_all(parent)
            .with_context(|| format!("creating {}", parent.display()))?;
    }
    write_atomic(path, text.as_bytes()).with_context(|| format!("writing {}", path.display()))?;
    writeln!(std::io::stdout(), "wrote report {}", path.display())?;
    Ok(())
}
