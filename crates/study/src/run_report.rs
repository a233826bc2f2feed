//! What `vdbench run` and `vdbench replay` add to their metrics (issue 26):
//! every estimator's coverage with its gaps in metrics.json, the note a
//! table gets when the estimators' coverage differs, and the failed
//! estimators: `failed.csv` (as a `--keep-going` sweep writes it), a
//! `failed` entry in metrics.json, and one error for the exit status —
//! after every estimator that succeeded has been written.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use vdbench_sweep::coverage::{percent, Coverage};
use vdbench_sweep::table::csv_line;
use vdbench_sweep::{write_atomic, RunFailure};

/// The files a run directory holds about the run as a whole: removed when
/// a new run starts in the directory, so that a run that stops half-way
/// never leaves an earlier run's metrics looking like its own.
pub const RUN_INDEX_FILES: [&str; 3] = ["metrics.json", "failed.csv", "summary.json"];

/// Removes the previous run's index files (see [`RUN_INDEX_FILES`]).
pub fn clear_run_index(out_dir: &Path) -> Result<()> {
    if !out_dir.is_dir() {
        return Ok(());
    }
    for name in RUN_INDEX_FILES {
        let path = out_dir.join(name);
        match std::fs::remove_file(&path) {
            Err(e) if e.kind() != std::io::ErrorKind::NotFound => {
                return Err(e).with_context(|| format!("removing {}", path.display()))
            }
            _ => {}
        }
    }
    Ok(())
}

/// A whole run failed before anything was scored: when the directory holds
/// an earlier run, `failed.csv` names the error (estimator `-`), so the
/// earlier files are marked as not this run's.
pub fn mark_run_failed(out_dir: &Path, seed: u64, error: &anyhow::Error) {
    if !out_dir.is_dir() {
        return;
    }
    let mut text = csv_line(["estimator", "seed", "message"].map(String::from));
    text.push_str(&csv_line([
        "-".to_string(),
        seed.to_string(),
        format!("{error:#}"),
    ]));
    // Best effort: the error itself is what the user sees.
    let _ = write_atomic(&out_dir.join("failed.csv"), text.as_bytes());
}

/// Writes `failed.csv` (`estimator,seed,message`, one row per failed
/// (seed, estimator)) when an estimator failed, removes a stale one otherwise.
pub fn write_failed(out_dir: &Path, failures: &[(u64, RunFailure)]) -> Result<()> {
    let path = out_dir.join("failed.csv");
    if failures.is_empty() {
        return match std::fs::remove_file(&path) {
            Err(e) if e.kind() != std::io::ErrorKind::NotFound => {
                Err(e).with_context(|| format!("removing a stale {}", path.display()))
            }
            _ => Ok(()),
        };
    }
    let mut text = csv_line(["estimator", "seed", "message"].map(String::from));
    for (seed, f) in failures {
        text.push_str(&csv_line([
            f.estimator.clone(),
            seed.to_string(),
            f.message.clone(),
        ]));
    }
    write_atomic(&path, text.as_bytes()).with_context(|| format!("writing {}", path.display()))
}

/// The error a run with failed estimators ends with (exit status 1), after
/// the others were written: each message once (a message names its seed).
pub fn failures_error(failures: &[(u64, RunFailure)], out_dir: &Path) -> Option<anyhow::Error> {
    if failures.is_empty() {
        return None;
    }
    let mut msg = format!(
        "{} estimator run(s) failed; the other estimators' files are written, {} names the \
         failed ones:",
        failures.len(),
        out_dir.join("failed.csv").display()
    );
    for (_, f) in failures {
        msg.push_str(&format!("\n  estimator {}: {}", f.estimator, f.message));
    }
    Some(anyhow::anyhow!(msg))
}

/// The note under a metrics table whose estimators' coverage differs
/// (their metrics are over different samples), `None` when all are equal.
pub fn unequal_coverage_note(coverage: &[(String, Option<Coverage>)], t0_s: f64) -> Option<String> {
    let shares: Vec<f64> = coverage
        .iter()
        .filter_map(|(_, c)| c.as_ref().map(|c| c.share))
        .collect();
    let equal = shares.windows(2).all(|w| w[0] == w[1]);
    if equal {
        return None;
    }
    let mut s = String::from(
        "coverage differs, so these metrics are over different samples (a withheld sample \
         is not scored):",
    );
    for (name, c) in coverage {
        if let Some(c) = c {
            s.push_str(&format!("\n  {name}: {}", c.describe(t0_s)));
        }
    }
    Some(s)
}

/// A table cell for the coverage share (`100.0`, `83.3`, `-`).
pub fn coverage_cell(share: f64) -> String {
    percent(share)
}

/// Removes every `estimates/<name>.{csv,tum}` that this run did not produce
/// (a built-in or external estimator of an earlier run, or one that failed
/// in this one), so that the directory describes one run (issue 26). Files
/// with other extensions are left alone.
pub fn remove_stale(est_dir: &Path, produced: &[String]) -> Result<usize> {
    let mut removed = 0;
    let Ok(entries) = std::fs::read_dir(est_dir) else {
        return Ok(0);
    };
    for entry in entries.flatten() {
        let path = entry.path();
        let ours = path.extension().is_some_and(|e| e == "csv" || e == "tum");
        let stem = path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default();
        if !ours || produced.contains(&stem) {
            continue;
        }
        match std::fs::remove_file(&path) {
            Ok(()) => removed += 1,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
            Err(e) => return Err(e).with_context(|| format!("removing {}", path.display())),
        }
    }
    Ok(removed)
}

/// What `vdbench run` records about the run as a whole (meta.json and
/// metrics.json).
pub struct RunIndex<'a> {
    /// Scenario name.
    pub scenario: &'a str,
    /// The run's seed.
    pub seed: u64,
    /// meta.json's `provenance` block.
    pub provenance: serde_json::Value,
    /// The streamed run.
    pub run: &'a vdbench_sweep::StreamedRun,
    /// Each estimator's coverage.
    pub coverage: &'a [(String, Option<Coverage>)],
    /// The true floor, when computed.
    pub floor: Option<&'a vdbench_sweep::floor::Floor>,
    /// Why the floor was not computed (metrics.json's `crb.skipped`).
    pub floor_skipped: String,
}

/// Writes meta.json (scenario, seed, provenance) and metrics.json (the
/// metrics, coverage and failures, with the floor's `crb` block or why it
/// was skipped) into `out_dir`; adds both to `files`.
pub fn write_run_index(out_dir: &Path, r: &RunIndex<'_>, files: &mut Vec<PathBuf>) -> Result<()> {
    let meta = serde_json::json!({
        "scenario": r.scenario,
        "seed": r.seed,
        "provenance": r.provenance,
    });
    let meta_path = out_dir.join("meta.json");
    write_atomic(&meta_path, format!("{meta:#}\n").as_bytes())
        .with_context(|| format!("writing {}", meta_path.display()))?;
    files.push(meta_path);
    let metrics_path = out_dir.join("metrics.json");
    let result = &r.run.result;
    let metrics = vdbench_sweep::floor_report::with_block(
        &vdbench_sweep::files::run_metrics_json(r.scenario, r.seed, result, r.coverage),
        "crb",
        &match r.floor {
            Some(f) => vdbench_sweep::floor_report::crb_json(f, &result.per_estimator),
            None => serde_json::json!({ "skipped": r.floor_skipped }),
        },
    );
    write_atomic(&metrics_path, metrics.as_bytes())
        .with_context(|| format!("writing {}", metrics_path.display()))?;
    files.push(metrics_path);
    Ok(())
}

/// What `vdbench run` prints after its files are written.
pub struct RunSummary<'a> {
    /// Scenario name.
    pub scenario: &'a str,
    /// The run's seed.
    pub seed: u64,
    /// Simulated duration \[s\].
    pub duration_s: f64,
    /// The streamed run.
    pub run: &'a vdbench_sweep::StreamedRun,
    /// Each estimator's coverage.
    pub coverage: &'a [(String, Option<Coverage>)],
    /// What the estimators assume (the `ins-ekf` model steady state).
    pub noise: &'a vdbench_estimator::SensorNoise,
    /// The true floor, when computed.
    pub floor: Option<&'a vdbench_sweep::floor::Floor>,
    /// Why the floor was not computed (printed without one).
    pub floor_skipped: String,
    /// Files written.
    pub files: usize,
    /// The output directory.
    pub out_dir: &'a Path,
    /// Stale estimates files removed.
    pub removed: usize,
}

/// The terminal summary of `vdbench run`: counts, the metrics table, the
/// unequal-coverage note, the `ins-ekf` model steady state, the floor and
/// what was written.
pub fn write_summary(out: &mut impl std::io::Write, r: &RunSummary<'_>) -> std::io::Result<()> {
    writeln!(
        out,
        "scenario {} (seed {}): {} s, {} truth samples, {} GNSS fixes, {} IMU samples; GNSS RMSE {:.3} m",
        r.scenario,
        r.seed,
        r.duration_s,
        r.run.counts[0],
        r.run.counts[1],
        r.run.counts[2],
        r.run.result.gnss_rmse_m
    )?;
    write_metrics_table(out, &r.run.result.per_estimator)?;
    if let Some(note) = unequal_coverage_note(r.coverage, 0.0) {
        writeln!(out, "{note}")?;
    }
    // SPEC §4: ins-ekf's own model in steady state — a reference, not a limit
    // of this motion (the truth is not white-acceleration noise).
    match vdbench_estimator::bound::steady_state_bound(r.noise) {
        Ok(b) => {
            write!(out, "{:<10}", "ekf model")?;
            for v in [b.pos_rmse_m, b.dr_pos_rmse_m, b.vel_rmse_mps] {
                write!(out, " {:>9}", fmt3(v))?;
            }
            writeln!(
                out,
                "   (ins-ekf model steady state: the best any estimator could do if the motion were \
                 ins-ekf's white-acceleration process; settles after {:.1} s)",
                b.settling_time_s
            )?;
        }
        Err(e) => writeln!(out, "ins-ekf model steady state: not available ({e})")?,
    }
    match r.floor {
        Some(f) => {
            vdbench_sweep::floor_report::write_floor_rows(out, f, &r.run.result.per_estimator)?
        }
        None => writeln!(out, "floor (CRB): {}", r.floor_skipped)?,
    }
    writeln!(out, "wrote {} files to {}", r.files, r.out_dir.display())?;
    if r.removed > 0 {
        writeln!(
            out,
            "removed {} stale estimates file(s) of estimators not in this run",
            r.removed
        )?;
    }
    Ok(())
}

/// The metrics table: one row per estimator.
pub fn write_metrics_table(
    out: &mut impl std::io::Write,
    per_estimator: &[(String, vdbench_sweep::Metrics)],
) -> std::io::Result<()> {
    const COLUMNS: [(&str, &str); 9] = [
        ("coverage", "cover %"),
        ("pos_rmse_m", "pos m"),
        ("dr_rmse_m", "DR m"),
        ("vel_rmse_mps", "vel m/s"),
        ("heading_rmse_deg", "ψ °"),
        ("yaw_rate_rmse_dps", "r °/s"),
        ("vel_ss_ratio", "ss ratio"),
        ("nees_pos", "NEES pos"),
        ("nees_vel", "NEES vel"),
    ];
    write!(out, "{:<10}", "estimator")?;
    for (_, title) in COLUMNS {
        write!(out, " {title:>9}")?;
    }
    writeln!(out)?;
    for (name, m) in per_estimator {
        write!(out, "{name:<10}")?;
        for (metric, _) in COLUMNS {
            let v = m.get(metric).unwrap_or(f64::NAN);
            let cell = if metric == "coverage" {
                coverage_cell(v)
            } else {
                fmt3(v)
            };
            write!(out, " {cell:>9}")?;
        }
        writeln!(out)?;
    }
    Ok(())
}

fn fmt3(v: f64) -> String {
    if v.is_finite() {
        format!("{v:.3}")
    } else {
        "-".to_string()
    }
}
