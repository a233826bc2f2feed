//! The `--keep-going` side of a finished sweep (issue 13) and its diverged
//! runs (issue 11), written next to the tables by `vdbench sweep` and
//! `sweep merge`: `failed.csv`, the warning on stderr, the refusal of stored
//! failures without the flag, and `diverged.csv`. The counting is
//! [`vdbench_sweep::failed`]'s and [`vdbench_sweep::diverged`]'s.

use std::io::Write;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use vdbench_sweep::{write_atomic, GridResult};

/// Cells a `--keep-going` call stored may hold failures: without the flag
/// they fail the sweep as a fresh failure would.
pub fn refuse_stored_failures(name: &str, result: &GridResult) -> Result<()> {
    if let Some(f) = vdbench_sweep::failed::failures(result).first() {
        anyhow::bail!(
            "sweep {name}: a stored cell has a failed run: estimator {}, seed {}: {} \
             (rerun with --keep-going to tabulate failed runs)",
            f.estimator,
            f.seed,
            f.message
        );
    }
    Ok(())
}

/// Writes `failed.csv` when some (run, estimator) failed (`--keep-going`) and
/// returns the warning to print; removes a stale `failed.csv` otherwise, so
/// the directory never names failures its tables do not have.
pub fn write_failed(
    result: &GridResult,
    out_dir: &Path,
    files: &mut Vec<PathBuf>,
) -> Result<Option<String>> {
    let path = out_dir.join("failed.csv");
    match vdbench_sweep::failed::failed_csv(result) {
        Some((csv, _)) => {
            write_atomic(&path, csv.as_bytes())
                .with_context(|| format!("writing {}", path.display()))?;
            files.push(path);
            Ok(vdbench_sweep::failed::summary(result))
        }
        None => {
            match std::fs::remove_file(&path) {
                Err(e) if e.kind() != std::io::ErrorKind::NotFound => {
                    return Err(e).with_context(|| format!("removing a stale {}", path.display()))
                }
                _ => {}
            }
            Ok(None)
        }
    }
}

/// The `--keep-going` warning on stderr (the sweep still exits 0: the user
/// asked to go on, and the tables say n_failed).
pub fn warn_failed(warning: &str, out_dir: &Path) -> Result<()> {
    writeln!(
        std::io::stderr(),
        "warning: {warning}\nevery failure: {}",
        out_dir.join("failed.csv").display()
    )
    .context("writing the failure warning to stderr (the tables were written)")
}

/// Writes `diverged.csv` when some run had an estimator whose state went
/// non-finite and returns how many runs did; nothing otherwise.
pub fn write_diverged(
    result: &GridResult,
    out_dir: &Path,
    files: &mut Vec<PathBuf>,
) -> Result<Option<usize>> {
    let Some((csv, n)) = vdbench_sweep::diverged::diverged_csv(result) else {
        return Ok(None);
    };
    let path = out_dir.join("diverged.csv");
    write_atomic(&path, csv.as_bytes()).with_context(|| format!("writing {}", path.display()))?;
    files.push(path);
    Ok(Some(n))
}
