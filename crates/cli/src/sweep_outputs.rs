//! What `vdbench sweep` and `vdbench sweep merge` share at their end: the
//! report's view of a loaded sweep file ([`layout`]: config's plan to
//! study's layout, the one place that knows both), the output files with
//! meta.json's provenance, and the tables on stdout. Below both commands,
//! so that neither imports the other's internals.

use std::io::Write;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use vdbench_config::sweepfile::{AxisScale, SweepPlan};
use vdbench_study::sweep_report::{AxisLayout, CellLayout, SweepLayout};
use vdbench_sweep::GridResult;

/// Prints a sweep's Markdown tables and where its files went (stdout), as
/// `vdbench sweep` and `vdbench sweep merge` both end.
pub fn print_tables(markdown: &str, files: usize, out_dir: &Path) -> Result<()> {
    let mut out = std::io::stdout().lock();
    out.write_all(markdown.as_bytes())?;
    writeln!(out, "\nwrote {files} files to {}", out_dir.display())?;
    Ok(())
}

/// The report's view of a loaded sweep file.
pub fn layout(plan: &SweepPlan) -> SweepLayout<'_> {
    plan.view(
        |a| AxisLayout {
            column: a.column.clone(),
            label: a.label.clone(),
            values: a.values.clone(),
            numeric: a.numeric.clone(),
            log_scale: a.scale == AxisScale::Log,
        },
        |c| CellLayout {
            coords: c.coords.clone(),
            params: c.params.clone(),
            noise: &c.scenario.noise,
            sim: &c.scenario.sim,
            warmup_s: c.scenario.metrics.warmup_s,
        },
    )
}

/// Builds every table and writes the output files
/// ([`vdbench_study::sweep_report::write_outputs`], with meta.json's
/// provenance of the sweep file and its base); returns the Markdown.
pub fn write_outputs(
    plan: &SweepPlan,
    result: &GridResult,
    out_dir: &Path,
    plots: bool,
) -> Result<(String, Vec<PathBuf>)> {
    let provenance = crate::provenance::block(&[Path::new(&plan.file), plan.base.as_path()], &[])
        .with_context(|| {
        format!(
            "hashing the inputs {} and {}",
            plan.file,
            plan.base.display()
        )
    })?;
    vdbench_study::sweep_report::write_outputs(&layout(plan), result, out_dir, plots, &provenance)
}
