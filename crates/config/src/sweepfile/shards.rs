//! A sweep's shards against its file (`vdbench sweep --shard`, `sweep
//! merge`): the hash of what a sweep reads, recorded in every shard, and
//! the merge's check that the file still reads and resolves as it did when
//! the shards were made. The partition and the shard files are
//! [`vdbench_sweep::shard`]'s.

use std::path::Path;

use anyhow::{Context, Result};
use vdbench_sweep::provenance::parts_hash;
use vdbench_types::UsageError;

use super::SweepPlan;

/// The hash of what a sweep reads: the sweep file and its base scenario.
pub fn input_hash(sweep_file: &Path, plan: &SweepPlan) -> Result<String> {
    let read = |p: &Path| std::fs::read(p).with_context(|| format!("reading {}", p.display()));
    let (sweep, base) = (read(sweep_file)?, read(&plan.base)?);
    Ok(parts_hash(&[&sweep, &base]))
}

/// Refuses a sweep file (or its base) that changed since the shards were
/// made (`input_hash`, as the shards record it), or that resolves to
/// another grid than the shards' (`grid_hash`): bad input, exit status 2.
pub fn check_against(
    sweep_file: &Path,
    plan: &SweepPlan,
    input_hash: &str,
    grid_hash: &str,
) -> Result<()> {
    let now = self::input_hash(sweep_file, plan)?;
    if now != input_hash {
        return Err(UsageError(format!(
            "{} or its base scenario {} changed since the shards were made (hash {now}, shards {}): \
             rerun the shards or restore the files",
            sweep_file.display(),
            plan.base.display(),
            input_hash
        ))
        .into());
    }
    let now = vdbench_sweep::shard::grid_hash(&plan.grid(), plan.runs, plan.seed);
    if now != grid_hash {
        return Err(UsageError(format!(
            "{} resolves to another grid than the shards' (hash {now} vs {})",
            sweep_file.display(),
            grid_hash
        ))
        .into());
    }
    Ok(())
}
