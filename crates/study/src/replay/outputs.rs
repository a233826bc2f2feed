//! `vdbench replay`'s outputs beside the scored experiment: the robot's
//! view written out as a documented-CSV log (`--export-log`), and the
//! replay of a log without a reference ("not scored").

use anyhow::{Context, Result};
use std::path::{Path, PathBuf};
use vdbench_replay::frontend::drop_repeats;
use vdbench_replay::{logcsv, DriveFormat, RawDrive};
use crate::estimators::NamedEstimator;
use crate::replay::{self, input_error, ReplayParams};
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
    println!(
        "wrote the robot's view of seed {seed} as a log in {} (replay it with --gnss as-recorded)",
        dir.display()
    );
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
    println!(
        "replay {}: not scored (the log has no reference)",
        params.log.display()
    );
    println!("front end:");
    for n in &run.data.notes {
        println!("  {n}");
    }
    println!("estimators assume:");
    for p in &run.assumed.provenance {
        println!("  {p}");
    }
    println!(
        "wrote {} files to {} (score them with `vdbench score {}/estimates/NAME.tum --truth REFERENCE`)",
        files.len(),
        out_dir.display(),
        out_dir.display()
    );
    Ok(())
}

/// `estimates/<name>.csv` and `.tum` of every estimator's trace.
pub fn estimate_files(
    est_dir: &Path,
    traces: &[(String, Vec<vdbench_types::Estimate>)],
) -> Vec<(PathBuf, String)> {
    let mut files = Vec::with_capacity(2 * traces.len());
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
    files
}
