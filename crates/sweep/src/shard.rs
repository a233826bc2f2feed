//! Sweep shards: one part of a sweep's (cell, run) grid, run anywhere (a
//! Slurm array task, a Kubernetes indexed job), and the bit-exact merge.
//!
//! * **Partition.** The grid's tasks are numbered cell-major
//!   (`k = cell × runs + run`); shard `i` of `N` (0-based, like
//!   `SLURM_ARRAY_TASK_ID - SLURM_ARRAY_TASK_MIN` and Kubernetes'
//!   `JOB_COMPLETION_INDEX`) holds the contiguous tasks
//!   `[⌊i·T/N⌋, ⌊(i+1)·T/N⌋)`. Every task belongs to exactly one shard, for
//!   any `N ≥ 1` (more shards than tasks gives empty shards, which are valid).
//! * **Determinism.** Run `r` uses seed `seed0 + r` whichever shard runs it,
//!   so a shard's results are the very bits the unsharded engine computes for
//!   those tasks; a rerun of the same index (a preempted array task) writes
//!   the same bytes.
//! * **Self-describing files.** A shard file names the sweep (a hash of its
//!   inputs and one of the resolved grid), the code revision, the partition,
//!   the grid's cells and the per-run metrics in task order (exact f64
//!   encoding, see [`crate::engine`]). Files are written atomically, so a
//!   killed task leaves no partial shard.
//! * **Merge.** [`merge_shards`] checks that the shards belong to one sweep
//!   and one code revision, that each index `0..N` is present once (naming
//!   the missing and doubled ones) and complete, and rebuilds the
//!   [`GridResult`] an unsharded run returns, so tables written from it are
//!   byte-identical.

use std::collections::BTreeMap;
use std::error::Error as StdError;
use std::ops::Range;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::OnceLock;
use std::time::Instant;

use serde::de::{DeserializeSeed, IgnoredAny, MapAccess, Visitor};
use serde_json::{json, Value};

use crate::cell_file::{encode_run, RunsError, RunsSeed};

use crate::engine::{
    cell_hash, check_grid_args, fnv1a64, run_tasks, CellResult, EngineError, Grid, GridResult,
    Progress,
};
use crate::metrics::{RunResult, METRIC_NAMES};
use vdbench_atomicfile::AtomicWriter;

/// The format tag written into every shard file.
pub const SHARD_FORMAT: &str = "vdbench-sweep-shard/1";

/// Which part of the grid one process runs: shard `index` of `count`
/// (0-based).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ShardSpec {
    /// 0-based shard index, `< count`.
    pub index: usize,
    /// Number of shards, ≥ 1.
    pub count: usize,
}

/// Why a shard specification, a shard file or a merge was refused.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ShardError {
    /// `--shard` text that is not `K/N` with `0 ≤ K < N`.
    #[error(
        "invalid shard {text:?}: {reason} (expected K/N with 0 ≤ K < N, K 0-based, e.g. 0/4 … 3/4)"
    )]
    BadSpec {
        /// What was given.
        text: String,
        /// What is wrong with it.
        reason: String,
    },
    /// An environment variable the shard index comes from is missing or not a number.
    #[error("environment variable {var}: {reason}")]
    BadEnv {
        /// The variable.
        var: String,
        /// What is wrong.
        reason: String,
    },
    /// A shard file could not be read or written.
    #[error("shard file {}: {source}", path.display())]
    Io {
        /// The file or directory.
        path: PathBuf,
        /// The IO error.
        source: std::io::Error,
    },
    /// A shard file whose content is unusable (not a shard, truncated, partial).
    #[error("shard file {} is unusable: {reason}", path.display())]
    Corrupt {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        reason: String,
    },
    /// The shards do not form one complete sweep.
    #[error("cannot merge the shards in {}: {reason}", dir.display())]
    Mismatch {
        /// The shard directory.
        dir: PathBuf,
        /// What differs, is missing or doubled.
        reason: String,
    },
    /// The engine refused the grid or a run failed.
    #[error(transparent)]
    Engine(#[from] EngineError),
}

impl ShardSpec {
    /// Parses `K/N` (0-based `K`).
    pub fn parse(text: &str) -> Result<Self, ShardError> {
        let bad = |reason: &str| ShardError::BadSpec {
            text: text.to_string(),
            reason: reason.to_string(),
        };
        let (k, n) = text.split_once('/').ok_or_else(|| bad("no '/'"))?;
        let index: usize = k
            .trim()
            .parse()
            .map_err(|_| bad("K is not a whole number"))?;
        let count: usize = n
            .trim()
            .parse()
            .map_err(|_| bad("N is not a whole number"))?;
        Self::new(index, count).map_err(|_| bad("K must be below N and N at least 1"))
    }

    /// `index` of `count`, checked.
    pub fn new(index: usize, count: usize) -> Result<Self, ShardError> {
        if count == 0 || index >= count {
            return Err(ShardError::BadSpec {
                text: format!("{index}/{count}"),
                reason: "K must be below N and N at least 1".into(),
            });
        }
        Ok(Self { index, count })
    }

    /// The shard of a Slurm array task: `SLURM_ARRAY_TASK_ID −
    /// SLURM_ARRAY_TASK_MIN` of `SLURM_ARRAY_TASK_COUNT` (so `--array=0-3`
    /// and `--array=1-4` both work; a stepped array such as `0-6:2` is
    /// refused, since its IDs are not consecutive).
    pub fn from_slurm(env: &dyn Fn(&str) -> Option<String>) -> Result<Self, ShardError> {
        let num = |var: &str| -> Result<usize, ShardError> {
            let raw = env(var).ok_or_else(|| ShardError::BadEnv {
                var: var.into(),
                reason: "not set (is this a Slurm array task? submit with sbatch --array)".into(),
            })?;
            raw.trim().parse().map_err(|_| ShardError::BadEnv {
                var: var.into(),
                reason: format!("{raw:?} is not a whole number"),
            })
        };
        let id = num("SLURM_ARRAY_TASK_ID")?;
        let count = num("SLURM_ARRAY_TASK_COUNT")?;
        let min = match env("SLURM_ARRAY_TASK_MIN") {
            Some(_) => num("SLURM_ARRAY_TASK_MIN")?,
            None => 0,
        };
        if let Some(step) = env("SLURM_ARRAY_TASK_STEP") {
            if step.trim() != "1" {
                return Err(ShardError::BadEnv {
                    var: "SLURM_ARRAY_TASK_STEP".into(),
                    reason: format!(
                        "{step:?}: only consecutive task IDs (step 1) can index shards"
                    ),
                });
            }
        }
        let index = id.checked_sub(min).ok_or_else(|| ShardError::BadEnv {
            var: "SLURM_ARRAY_TASK_ID".into(),
            reason: format!("{id} is below SLURM_ARRAY_TASK_MIN = {min}"),
        })?;
        Self::new(index, count).map_err(|_| ShardError::BadEnv {
            var: "SLURM_ARRAY_TASK_ID".into(),
            reason: format!(
                "task {id} − min {min} = {index} is not below SLURM_ARRAY_TASK_COUNT = {count}"
            ),
        })
    }

    /// The shard whose 0-based index is in `var` (e.g. Kubernetes'
    /// `JOB_COMPLETION_INDEX`), of `count` shards.
    pub fn from_env_var(
        var: &str,
        count: usize,
        env: &dyn Fn(&str) -> Option<String>,
    ) -> Result<Self, ShardError> {
        let raw = env(var).ok_or_else(|| ShardError::BadEnv {
            var: var.into(),
            reason: "not set".into(),
        })?;
        let index: usize = raw.trim().parse().map_err(|_| ShardError::BadEnv {
            var: var.into(),
            reason: format!("{raw:?} is not a whole number"),
        })?;
        Self::new(index, count).map_err(|_| ShardError::BadEnv {
            var: var.into(),
            reason: format!("index {index} is not below the shard count {count}"),
        })
    }

    /// The tasks (cell-major numbering) of this shard among `total`.
    pub fn task_range(&self, total: usize) -> Range<usize> {
        // u128: index × total cannot overflow.
        let at = |i: usize| ((i as u128 * total as u128) / self.count as u128) as usize;
        at(self.index)..at(self.index + 1)
    }

    /// The shard's file name, `shard-KKKK-of-NNNN.json`.
    pub fn file_name(&self) -> String {
        format!("shard-{:04}-of-{:04}.json", self.index, self.count)
    }
}

/// What ties a shard to its sweep: checked equal across shards by the merge.
#[derive(Debug, Clone, PartialEq)]
pub struct ShardIdentity {
    /// The sweep's name (for messages).
    pub sweep_name: String,
    /// A hash of the sweep's input files, as the caller computes it.
    pub input_hash: String,
    /// The code revision that ran the shard (e.g. `git describe` output).
    pub code_revision: String,
    /// Anything else the caller records about the sweep (its path, the
    /// command line); carried through, not compared.
    pub extra: Value,
}

/// One shard as read back from its file.
#[derive(Debug, Clone, PartialEq)]
pub struct Shard {
    /// Which part it is.
    pub spec: ShardSpec,
    /// Its sweep and code.
    pub identity: ShardIdentity,
    /// Hash of the resolved grid (every cell's parameters and spec, runs,
    /// seed0, metric names).
    pub grid_hash: String,
    /// Runs per cell.
    pub runs: usize,
    /// Seed of run 0.
    pub seed0: u64,
    /// The grid's cells' `(axis path, value text)` pairs, in grid order.
    pub cells: Vec<Vec<(String, String)>>,
    /// Its tasks (cell-major numbering).
    pub tasks: Range<usize>,
    /// One result per task of `tasks`, in order.
    pub results: Vec<RunResult>,
}

/// The hash of a resolved grid: what the resume store keys cells by, over
/// every cell in order.
pub fn grid_hash<S: std::fmt::Debug>(grid: &Grid<S>, runs: usize, seed0: u64) -> String {
    let mut key = format!("vdbench-sweep grid v1\nruns={runs}\nseed0={seed0}\n");
    for cell in &grid.cells {
        key.push_str(&cell_hash(cell, runs, seed0));
        key.push('\n');
    }
    format!("{:016x}", fnv1a64(key.as_bytes()))
}

/// Runs the tasks of `spec` through `runner` on `jobs` threads and returns
/// the shard (not yet written; see [`write_shard`]). Progress counts the
/// shard's runs only (`cells_done` stays 0: a shard completes no cell of its
/// own).
#[allow(clippy::too_many_arguments)] // the engine's knobs plus the shard's
pub fn run_shard_with<S, F, E>(
    grid: &Grid<S>,
    runs: usize,
    seed0: u64,
    spec: ShardSpec,
    identity: ShardIdentity,
    jobs: usize,
    cancel: &AtomicBool,
    progress: &(dyn Fn(Progress) + Sync),
    runner: &F,
) -> Result<Option<Shard>, ShardError>
where
    S: std::fmt::Debug + Sync,
    F: Fn(&S, u64) -> Result<RunResult, E> + Sync,
    E: Into<Box<dyn StdError + Send + Sync>>,
{
    let start = Instant::now();
    check_grid_args(jobs, runs, seed0)?;
    let total = grid.cells.len() * runs;
    let range = spec.task_range(total);
    // Task k of the shard is task range.start + k of the grid (numbered, not listed).
    let task_of = |k: usize| ((range.start + k) / runs, (range.start + k) % runs);
    let done = AtomicUsize::new(0);
    let snapshot = |runs_done| Progress {
        cells_done: 0,
        cells_total: grid.cells.len(),
        runs_done,
        runs_total: range.len(),
        elapsed_s: start.elapsed().as_secs_f64(),
    };
    progress(snapshot(0));
    let on_done = |_k: usize, _slots: &[OnceLock<RunResult>]| -> Result<(), EngineError> {
        let n = done.fetch_add(1, Ordering::SeqCst) + 1;
        progress(snapshot(n));
        Ok(())
    };
    let slots = run_tasks(
        grid,
        range.len(),
        &task_of,
        seed0,
        jobs,
        cancel,
        runner,
        &on_done,
    )?;
    // In place (no second copy of the results, and no doubling growth as a
    // collect through `flatten` has); `None` when cancelled: no partial shard.
    let Some(results) = slots.into_iter().collect::<Option<Vec<RunResult>>>() else {
        return Ok(None);
    };
    Ok(Some(Shard {
        spec,
        identity,
        grid_hash: grid_hash(grid, runs, seed0),
        runs,
        seed0,
        cells: grid.cells.iter().map(|c| c.params.clone()).collect(),
        tasks: range,
        results,
    }))
}

/// The shard as JSON text (one line per result, so files diff well).
pub fn encode_shard(shard: &Shard) -> String {
    let mut bytes = Vec::new();
    // Writing into a vector cannot fail, and JSON is UTF-8.
    let _ = write_shard_to(&mut bytes, shard);
    String::from_utf8_lossy(&bytes).into_owned()
}

/// Writes [`encode_shard`]'s text to `w` result by result (issue 12: no text of
/// the whole shard in memory).
fn write_shard_to(w: &mut impl std::io::Write, shard: &Shard) -> std::io::Result<()> {
    let head = json!({
        "format": SHARD_FORMAT,
        "sweep": shard.identity.sweep_name,
        "input_hash": shard.identity.input_hash,
        "code_revision": shard.identity.code_revision,
        "extra": shard.identity.extra,
        "grid_hash": shard.grid_hash,
        "shard_index": shard.spec.index,
        "shard_count": shard.spec.count,
        "runs": shard.runs,
        "seed0": shard.seed0,
        "metrics": METRIC_NAMES,
        "cells": shard.cells,
        "first_task": shard.tasks.start,
        "task_count": shard.tasks.len(),
    });
    w.write_all(b"{\"head\":")?;
    serde_json::to_writer(&mut *w, &head)?;
    w.write_all(b",\n\"results\":[")?;
    for (i, r) in shard.results.iter().enumerate() {
        w.write_all(if i == 0 { b"\n" } else { b",\n" })?;
        serde_json::to_writer(&mut *w, &encode_run(r))?;
    }
    w.write_all(b"\n]}\n")
}

/// Writes `shard` atomically into `dir` as [`ShardSpec::file_name`];
/// returns the path.
pub fn write_shard(dir: &Path, shard: &Shard) -> Result<PathBuf, ShardError> {
    std::fs::create_dir_all(dir).map_err(|source| ShardError::Io {
        path: dir.to_path_buf(),
        source,
    })?;
    let path = dir.join(shard.spec.file_name());
    let io = |source| ShardError::Io {
        path: path.clone(),
        source,
    };
    let mut w = AtomicWriter::create(&path).map_err(io)?;
    write_shard_to(&mut w, shard).map_err(io)?;
    w.commit().map_err(io)?;
    Ok(path)
}

fn field<'a>(v: &'a Value, key: &str) -> Result<&'a Value, String> {
    v.get(key).ok_or_else(|| format!("no {key:?} field"))
}

fn as_usize(v: &Value, key: &str) -> Result<usize, String> {
    field(v, key)?
        .as_u64()
        .and_then(|x| usize::try_from(x).ok())
        .ok_or_else(|| format!("{key:?} is not a whole number"))
}

fn as_text(v: &Value, key: &str) -> Result<String, String> {
    field(v, key)?
        .as_str()
        .map(str::to_string)
        .ok_or_else(|| format!("{key:?} is not a string"))
}

/// The shard a file's head describes, without its results yet.
fn decode_head(head: &Value) -> Result<Shard, String> {
    let format = as_text(head, "format")?;
    if format != SHARD_FORMAT {
        return Err(format!("format {format:?}, expected {SHARD_FORMAT:?}"));
    }
    let metrics: Vec<String> = serde_json::from_value(field(head, "metrics")?.clone())
        .map_err(|e| format!("metrics: {e}"))?;
    if metrics != METRIC_NAMES {
        return Err("its metric list differs from this build's (made by other code)".into());
    }
    let cells: Vec<Vec<(String, String)>> =
        serde_json::from_value(field(head, "cells")?.clone()).map_err(|e| format!("cells: {e}"))?;
    let runs = as_usize(head, "runs")?;
    let spec = ShardSpec::new(
        as_usize(head, "shard_index")?,
        as_usize(head, "shard_count")?,
    )
    .map_err(|e| e.to_string())?;
    let first = as_usize(head, "first_task")?;
    let count = as_usize(head, "task_count")?;
    let expected = spec.task_range(cells.len() * runs);
    if expected != (first..first + count) {
        return Err(format!(
            "holds tasks {first}..{} but shard {}/{} of {} tasks is {expected:?}",
            first + count,
            spec.index,
            spec.count,
            cells.len() * runs
        ));
    }
    Ok(Shard {
        spec,
        identity: ShardIdentity {
            sweep_name: as_text(head, "sweep")?,
            input_hash: as_text(head, "input_hash")?,
            code_revision: as_text(head, "code_revision")?,
            extra: field(head, "extra")?.clone(),
        },
        grid_hash: as_text(head, "grid_hash")?,
        runs,
        seed0: field(head, "seed0")?
            .as_u64()
            .ok_or("\"seed0\" is not a u64")?,
        cells,
        tasks: expected,
        results: Vec::new(),
    })
}

/// A shard file's top level: its head, then its results read run by run
/// (issue 12: no JSON tree of the whole shard). A refusal is the inner `Err`.
struct ShardFile;

impl<'de> DeserializeSeed<'de> for ShardFile {
    type Value = Result<Shard, String>;

    fn deserialize<D: serde::Deserializer<'de>>(self, d: D) -> Result<Self::Value, D::Error> {
        d.deserialize_map(self)
    }
}

impl<'de> Visitor<'de> for ShardFile {
    type Value = Result<Shard, String>;

    fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("a shard (a JSON object with a head and results)")
    }

    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<Self::Value, A::Error> {
        let (mut shard, mut results_seen) = (None, false);
        while let Some(key) = map.next_key::<String>()? {
            match (key.as_str(), &mut shard) {
                ("head", _) => shard = Some(decode_head(&map.next_value::<Value>()?)),
                ("results", Some(Ok(s))) => {
                    results_seen = true;
                    let (expected, first) = (s.tasks.len(), s.tasks.start);
                    match map.next_value_seed(RunsSeed { expected, first })? {
                        Ok(results) => s.results = results,
                        Err(RunsError::Count(n)) => {
                            shard = Some(Err(format!(
                                "partial shard: {n} results for {expected} tasks"
                            )))
                        }
                        Err(RunsError::Run(e)) => shard = Some(Err(e)),
                    }
                }
                ("results", None) => {
                    map.next_value::<IgnoredAny>()?;
                    shard = Some(Err("\"results\" before \"head\"".into()));
                }
                _ => {
                    results_seen |= key == "results";
                    map.next_value::<IgnoredAny>()?;
                }
            }
        }
        Ok(match shard {
            None => Err("no \"head\" field".into()),
            Some(Ok(_)) if !results_seen => Err("no \"results\" field".into()),
            Some(s) => s,
        })
    }
}

/// Reads one shard file.
pub fn read_shard(path: &Path) -> Result<Shard, ShardError> {
    let corrupt = |reason: String| ShardError::Corrupt {
        path: path.to_path_buf(),
        reason,
    };
    let file = std::fs::File::open(path).map_err(|source| ShardError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    let mut de = serde_json::Deserializer::from_reader(std::io::BufReader::new(file));
    let shard = ShardFile
        .deserialize(&mut de)
        .and_then(|shard| de.end().map(|()| shard))
        .map_err(|e| {
            corrupt(format!(
                "not shard JSON ({e}); a truncated or foreign file?"
            ))
        })?;
    shard.map_err(corrupt)
}

/// Reads every `shard-*.json` in `dir` (sorted by name).
pub fn read_shard_dir(dir: &Path) -> Result<Vec<(PathBuf, Shard)>, ShardError> {
    let io = |source| ShardError::Io {
        path: dir.to_path_buf(),
        source,
    };
    let mut paths: Vec<PathBuf> = std::fs::read_dir(dir)
        .map_err(io)?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| {
            p.file_name()
                .and_then(|n| n.to_str())
                .is_some_and(|n| n.starts_with("shard-") && n.ends_with(".json"))
        })
        .collect();
    paths.sort();
    paths
        .into_iter()
        .map(|p| read_shard(&p).map(|s| (p, s)))
        .collect()
}

fn list(items: &[usize]) -> String {
    items
        .iter()
        .map(usize::to_string)
        .collect::<Vec<_>>()
        .join(", ")
}

/// Checks that `shards` (read from `dir`, named by path in errors) form one
/// complete sweep and rebuilds the [`GridResult`] an unsharded run gives.
pub fn merge_shards(dir: &Path, shards: Vec<(PathBuf, Shard)>) -> Result<GridResult, ShardError> {
    let mismatch = |reason: String| ShardError::Mismatch {
        dir: dir.to_path_buf(),
        reason,
    };
    let (first_path, first) = shards
        .first()
        .ok_or_else(|| mismatch("no shard-*.json files".into()))?;
    for (path, s) in &shards[1..] {
        let differs = |what: &str, a: &str, b: &str| {
            mismatch(format!(
                "{} has {what} {b}, but {} has {a}: the shards come from different {}",
                path.display(),
                first_path.display(),
                if what == "code revision" {
                    "code"
                } else {
                    "sweeps"
                }
            ))
        };
        let (a, b) = (&first.identity, &s.identity);
        if a.input_hash != b.input_hash {
            return Err(differs("input hash", &a.input_hash, &b.input_hash));
        }
        if a.code_revision != b.code_revision {
            return Err(differs("code revision", &a.code_revision, &b.code_revision));
        }
        if first.grid_hash != s.grid_hash || first.runs != s.runs || first.seed0 != s.seed0 {
            return Err(differs("grid", &first.grid_hash, &s.grid_hash));
        }
        if first.spec.count != s.spec.count {
            return Err(mismatch(format!(
                "{} is one of {} shards, but {} is one of {}",
                path.display(),
                s.spec.count,
                first_path.display(),
                first.spec.count
            )));
        }
    }
    let count = first.spec.count;
    let mut by_index: BTreeMap<usize, Vec<&Path>> = BTreeMap::new();
    for (path, s) in &shards {
        by_index.entry(s.spec.index).or_default().push(path);
    }
    let missing: Vec<usize> = (0..count).filter(|i| !by_index.contains_key(i)).collect();
    let doubled: Vec<usize> = by_index
        .iter()
        .filter(|(_, p)| p.len() > 1)
        .map(|(&i, _)| i)
        .collect();
    if !missing.is_empty() || !doubled.is_empty() {
        let mut why = Vec::new();
        if !missing.is_empty() {
            why.push(format!("missing shard(s) {} of {count}", list(&missing)));
        }
        if !doubled.is_empty() {
            why.push(format!(
                "shard(s) {} present more than once",
                list(&doubled)
            ));
        }
        return Err(mismatch(why.join("; ")));
    }
    // The results move from the shards into the cells: a merge holds one
    // copy of the runs, not two.
    let runs = first.runs;
    let seed0 = first.seed0;
    let cell_params = first.cells.clone();
    let mut ordered: Vec<Shard> = shards.into_iter().map(|(_, s)| s).collect();
    ordered.sort_by_key(|s| s.spec.index);
    let mut all = ordered.into_iter().flat_map(|s| s.results);
    let mut cells = Vec::with_capacity(cell_params.len());
    for (index, params) in cell_params.into_iter().enumerate() {
        let mut cell_runs = Vec::with_capacity(runs);
        cell_runs.extend(all.by_ref().take(runs));
        if cell_runs.len() != runs {
            return Err(mismatch(format!(
                "the shards hold {} of cell {index}'s {runs} runs",
                cell_runs.len()
            )));
        }
        cells.push(CellResult {
            index,
            params,
            runs: cell_runs,
        });
    }
    Ok(GridResult {
        runs,
        seed0,
        cells_total: cells.len(),
        cells,
        cells_loaded: 0,
        interrupted: false,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::engine::{run_grid_with, Cell};
    use crate::metrics::{Metrics, METRIC_COUNT};
    use vdbench_types::portable;

    fn env_of(pairs: &[(&str, &str)]) -> impl Fn(&str) -> Option<String> {
        let map: BTreeMap<String, String> = pairs
            .iter()
            .map(|(k, v)| (k.to_string(), v.to_string()))
            .collect();
        move |k| map.get(k).cloned()
    }

    #[test]
    fn partition_covers_every_task_once() {
        for total in [0, 1, 5, 12, 601] {
            for count in 1..=9 {
                let mut next = 0;
                for index in 0..count {
                    let r = ShardSpec { index, count }.task_range(total);
                    assert_eq!(r.start, next, "total {total}, {index}/{count}");
                    next = r.end;
                }
                assert_eq!(next, total);
            }
        }
        // 10 tasks in 3: 3, 3, 4 (floor boundaries 0, 3, 6, 10).
        let sizes: Vec<usize> = (0..3)
            .map(|index| ShardSpec { index, count: 3 }.task_range(10).len())
            .collect();
        assert_eq!(sizes, [3, 3, 4]);
    }

    #[test]
    fn specs_parse_and_refuse() {
        assert_eq!(
            ShardSpec::parse("2/7").ok(),
            Some(ShardSpec { index: 2, count: 7 })
        );
        for bad in ["7/7", "1/0", "a/3", "3", "-1/3", "1/3/4"] {
            assert!(ShardSpec::parse(bad).is_err(), "{bad}");
        }
        let slurm = env_of(&[
            ("SLURM_ARRAY_TASK_ID", "4"),
            ("SLURM_ARRAY_TASK_MIN", "1"),
            ("SLURM_ARRAY_TASK_COUNT", "4"),
        ]);
        assert_eq!(
            ShardSpec::from_slurm(&slurm).ok(),
            Some(ShardSpec { index: 3, count: 4 })
        );
        let stepped = env_of(&[
            ("SLURM_ARRAY_TASK_ID", "2"),
            ("SLURM_ARRAY_TASK_COUNT", "4"),
            ("SLURM_ARRAY_TASK_STEP", "2"),
        ]);
        assert!(ShardSpec::from_slurm(&stepped).is_err());
        assert!(ShardSpec::from_slurm(&env_of(&[])).is_err());
        let k8s = env_of(&[("JOB_COMPLETION_INDEX", "5")]);
        assert_eq!(
            ShardSpec::from_env_var("JOB_COMPLETION_INDEX", 6, &k8s).ok(),
            Some(ShardSpec { index: 5, count: 6 })
        );
        assert!(ShardSpec::from_env_var("JOB_COMPLETION_INDEX", 5, &k8s).is_err());
    }

    fn grid() -> Grid<u64> {
        Grid {
            cells: (0..3)
                .map(|c| Cell {
                    params: vec![("x".into(), c.to_string())],
                    spec: c,
                })
                .collect(),
        }
    }

    /// A runner whose metrics carry awkward bits (NaN, ∞, subnormals).
    fn runner(cell: &u64, seed: u64) -> Result<RunResult, std::io::Error> {
        let mut vals = [0.0; METRIC_COUNT];
        for (i, v) in vals.iter_mut().enumerate() {
            *v = match (seed + *cell + i as u64) % 5 {
                0 => f64::NAN,
                1 => f64::INFINITY,
                2 => 5e-324,
                _ => portable::sin(seed as f64) / (1.0 + *cell as f64 + i as f64),
            };
        }
        Ok(RunResult {
            gnss_rmse_m: 0.1 + seed as f64 * 1e-17,
            per_estimator: vec![("a".into(), Metrics::from_values(vals))],
            failures: Vec::new(),
        })
    }

    fn identity() -> ShardIdentity {
        ShardIdentity {
            sweep_name: "t".into(),
            input_hash: "h".into(),
            code_revision: "r".into(),
            extra: json!({}),
        }
    }

    fn shards_in(dir: &Path, count: usize) -> Vec<PathBuf> {
        let cancel = AtomicBool::new(false);
        (0..count)
            .map(|index| {
                let spec = ShardSpec { index, count };
                let shard = run_shard_with(
                    &grid(),
                    4,
                    10,
                    spec,
                    identity(),
                    2,
                    &cancel,
                    &|_| {},
                    &runner,
                )
                .ok()
                .flatten()
                .unwrap_or_else(|| panic!("shard {index}/{count} did not run"));
                write_shard(dir, &shard).unwrap_or_else(|e| panic!("{e}"))
            })
            .collect()
    }

    fn whole() -> GridResult {
        let cancel = AtomicBool::new(false);
        run_grid_with(&grid(), 4, 10, 1, None, &cancel, &|_| {}, &runner)
            .unwrap_or_else(|e| panic!("{e}"))
    }

    /// Bit-level comparison (NaN ≠ NaN under PartialEq).
    fn bits(g: &GridResult) -> String {
        format!(
            "{:?}",
            g.cells
                .iter()
                .map(|c| {
                    let runs: Vec<Vec<u64>> = c
                        .runs
                        .iter()
                        .map(|r| {
                            std::iter::once(r.gnss_rmse_m.to_bits())
                                .chain(r.per_estimator[0].1.iter().map(|(_, v)| v.to_bits()))
                                .collect()
                        })
                        .collect();
                    (c.index, c.params.clone(), runs)
                })
                .collect::<Vec<_>>()
        )
    }

    #[test]
    fn merge_equals_unsharded_for_several_counts() {
        let reference = bits(&whole());
        for count in [1, 2, 3, 7, 13] {
            let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
            shards_in(dir.path(), count);
            let shards = read_shard_dir(dir.path()).unwrap_or_else(|e| panic!("{e}"));
            let merged = merge_shards(dir.path(), shards).unwrap_or_else(|e| panic!("{e}"));
            assert_eq!(bits(&merged), reference, "{count} shards");
            assert_eq!(merged.runs, 4);
            assert_eq!(merged.seed0, 10);
            assert!(!merged.interrupted);
        }
    }

    #[test]
    fn a_rerun_task_writes_the_same_bytes() {
        let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
        let paths = shards_in(dir.path(), 3);
        let before = std::fs::read(&paths[1]).unwrap_or_default();
        shards_in(dir.path(), 3);
        assert_eq!(std::fs::read(&paths[1]).unwrap_or_default(), before);
        assert!(!before.is_empty());
    }

    #[test]
    fn merge_names_missing_doubled_foreign_and_partial_shards() {
        let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
        let paths = shards_in(dir.path(), 4);
        let err = |d: &Path| {
            read_shard_dir(d)
                .and_then(|s| merge_shards(d, s))
                .err()
                .map(|e| e.to_string())
                .unwrap_or_default()
        };
        // Missing shard 2.
        let kept = std::fs::read(&paths[2]).unwrap_or_default();
        std::fs::remove_file(&paths[2]).unwrap_or_else(|e| panic!("{e}"));
        assert!(
            err(dir.path()).contains("missing shard(s) 2 of 4"),
            "{}",
            err(dir.path())
        );
        // Doubled shard 1 (a copy under another name).
        std::fs::write(&paths[2], &kept).unwrap_or_else(|e| panic!("{e}"));
        std::fs::copy(&paths[1], dir.path().join("shard-0001-of-0004.copy.json"))
            .unwrap_or_else(|e| panic!("{e}"));
        assert!(err(dir.path()).contains("shard(s) 1 present more than once"));
        std::fs::remove_file(dir.path().join("shard-0001-of-0004.copy.json"))
            .unwrap_or_else(|e| panic!("{e}"));
        // Another code revision.
        let mut other = read_shard(&paths[3]).unwrap_or_else(|e| panic!("{e}"));
        other.identity.code_revision = "r2".into();
        write_shard(dir.path(), &other).unwrap_or_else(|e| panic!("{e}"));
        assert!(
            err(dir.path()).contains("different code"),
            "{}",
            err(dir.path())
        );
        // A partial shard: one result line removed.
        let text =
            String::from_utf8(std::fs::read(&paths[0]).unwrap_or_default()).unwrap_or_default();
        let cut: Vec<&str> = text.lines().collect();
        let partial = [&cut[..2], &cut[3..]]
            .concat()
            .join("\n")
            .replace("},\n]", "}\n]");
        std::fs::write(&paths[0], partial).unwrap_or_else(|e| panic!("{e}"));
        let e = read_shard(&paths[0])
            .err()
            .map(|e| e.to_string())
            .unwrap_or_default();
        assert!(
            e.contains("partial shard") || e.contains("not shard JSON"),
            "{e}"
        );
        // A truncated file.
        std::fs::write(&paths[0], &text.as_bytes()[..text.len() / 2])
            .unwrap_or_else(|e| panic!("{e}"));
        let e = read_shard(&paths[0])
            .err()
            .map(|e| e.to_string())
            .unwrap_or_default();
        assert!(e.contains("truncated"), "{e}");
    }
}
