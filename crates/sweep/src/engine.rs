//! The Monte Carlo engine: every cell of a grid × `runs` seeds, in parallel,
//! with resume and cancellation.
//!
//! * Common random numbers (SPEC §7): run i of every cell uses seed
//!   `seed0 + i`, so cells differ by their parameters only.
//! * Determinism: each (cell, run) result goes into its own fixed slot and
//!   cells are aggregated in order, so the result is bit-identical for any
//!   number of jobs.
//! * Memory: only the metrics of each run are kept, never a sample: per
//!   run a [`RunResult`] and its per-estimator vector of exactly the
//!   estimators' length, nothing of the worker's lanes (issue 12; 311 B with
//!   two estimators, of which 2 × 12 × 8 B are the metric values, checked by
//!   `tests/retained_memory.rs`). Nothing
//!   else grows with the run count by more than that: tasks are numbered,
//!   not listed; a finished cell is streamed to the store run by run, never
//!   cloned or built as one JSON tree; the slots are split into cells from
//!   the last one, so the gather holds the slots plus one cell, not two
//!   copies of every run.
//! * Resume: a finished cell is written atomically to
//!   `store/cells/<index>-<hash>.json`, the hash covering the cell's
//!   parameters, its spec's `Debug` text, `runs`, `seed0` and the metric
//!   names, and the code's identity ([`crate::provenance::code_identity`]:
//!   the git revision, plus a hash of the uncommitted changes of a dirty
//!   tree). A later call loads such cells instead of recomputing them; a
//!   changed estimator gets new keys, so stale cells are never reused. A
//!   build without git has the revision "unknown": then the key cannot see
//!   code changes, so use a fresh store directory after changing the code.
//! * Cancellation: once `cancel` is set no new run starts; runs in flight
//!   finish, incomplete cells are dropped and the result says `interrupted`.
//!
//! Architecture invariant: the engine knows nothing of the simulator or the
//! estimators; [`run_grid_with`] takes any `Fn(&spec, seed) -> RunResult`,
//! and [`run_grid`] plugs in [`crate::pipeline::run_once`].

use std::error::Error as StdError;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Mutex, OnceLock};
use std::time::Instant;

#[cfg(test)]
use crate::cell_file::{decode_f64, decode_run, encode_f64, encode_run};
#[cfg(test)]
use crate::metrics::{Metrics, RunFailure};
use crate::metrics::{RunResult, METRIC_NAMES};
use crate::pipeline::{run_once, RunSpec};
#[cfg(test)]
use serde_json::{json, Value};

/// One cell of a sweep: its axis values and the spec they produce.
#[derive(Debug, Clone, PartialEq)]
pub struct Cell<S = RunSpec> {
    /// `(axis path, value text)` pairs, e.g. `("gnss.rate_hz", "2")`, in axis order.
    pub params: Vec<(String, String)>,
    /// What one run of this cell does.
    pub spec: S,
}

/// The cells of a sweep, in table order.
#[derive(Debug, Clone, PartialEq)]
pub struct Grid<S = RunSpec> {
    /// The cells.
    pub cells: Vec<Cell<S>>,
}

/// Runs of `cell` in which the estimator called `name` failed.
pub fn n_failed(cell: &CellResult, name: &str) -> usize {
    cell.runs.iter().filter(|r| r.failed(name)).count()
}

/// A snapshot of the engine's progress, passed to the progress callback at
/// the start (after loading stored cells) and after every finished run.
///
/// Callbacks run on worker threads; snapshots from different threads may
/// arrive slightly out of order.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Progress {
    /// Cells complete (loaded or computed).
    pub cells_done: usize,
    /// Cells in the grid.
    pub cells_total: usize,
    /// Runs complete (loaded cells count all their runs).
    pub runs_done: usize,
    /// `cells_total × runs`.
    pub runs_total: usize,
    /// Wall-clock time since the call began \[s\].
    pub elapsed_s: f64,
}

/// The runs of one complete cell.
#[derive(Debug, Clone, PartialEq)]
pub struct CellResult {
    /// Position of the cell in the grid.
    pub index: usize,
    /// The cell's `(axis path, value text)` pairs.
    pub params: Vec<(String, String)>,
    /// Run i used seed `seed0 + i`.
    pub runs: Vec<RunResult>,
}

/// The complete cells of a grid.
#[derive(Debug, Clone, PartialEq)]
pub struct GridResult {
    /// Runs per cell.
    pub runs: usize,
    /// Seed of run 0.
    pub seed0: u64,
    /// Cells in the grid.
    pub cells_total: usize,
    /// Complete cells in grid order (all of them unless `interrupted`).
    pub cells: Vec<CellResult>,
    /// Of `cells`, how many were loaded from the store.
    pub cells_loaded: usize,
    /// Whether cancellation left some cells incomplete.
    pub interrupted: bool,
}

/// Why a grid could not run.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum EngineError {
    /// `jobs` must be at least 1.
    #[error("jobs = 0: at least one worker thread is needed")]
    ZeroJobs,
    /// `runs` must be at least 1.
    #[error("runs = 0: at least one Monte Carlo run per cell is needed")]
    ZeroRuns,
    /// `seed0 + runs − 1` does not fit in a u64.
    #[error("seed0 = {seed0} with {runs} runs overflows a 64-bit seed")]
    SeedOverflow {
        /// The first seed.
        seed0: u64,
        /// Runs per cell.
        runs: usize,
    },
    /// The worker pool could not be built.
    #[error("cannot start {jobs} worker threads: {reason}")]
    ThreadPool {
        /// Requested threads.
        jobs: usize,
        /// The pool builder's message.
        reason: String,
    },
    /// One run failed (an invalid spec, an estimator error). The runner's
    /// error is in the message, not a `source()`: a chain printer (`{:#}`)
    /// would print it twice (issue 26).
    #[error("cell {cell}, seed {seed}: {error}")]
    Run {
        /// Cell index.
        cell: usize,
        /// The run's seed.
        seed: u64,
        /// The runner's error.
        error: Box<dyn StdError + Send + Sync>,
    },
    /// Reading or writing the resume store failed.
    #[error("resume store {}: {source}", path.display())]
    StoreIo {
        /// The file or directory.
        path: PathBuf,
        /// The IO error.
        source: std::io::Error,
    },
    /// A stored cell file has the right name but unusable content.
    #[error("resume store file {} is unusable ({reason}); delete it to recompute the cell", path.display())]
    StoreCorrupt {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        reason: String,
    },
}

/// Runs every cell of `grid` `runs` times with [`run_once`]; see
/// [`run_grid_with`].
pub fn run_grid(
    grid: &Grid,
    runs: usize,
    seed0: u64,
    jobs: usize,
    store: Option<&Path>,
    cancel: &AtomicBool,
    progress: &(dyn Fn(Progress) + Sync),
) -> Result<GridResult, EngineError> {
    run_grid_with(grid, runs, seed0, jobs, store, cancel, progress, &run_once)
}

pub(crate) use vdbench_sim::rng::fnv1a_64 as fnv1a64;

/// The resume key of a cell: parameters, spec, runs, seed0, metric names and
/// the code's identity (revision and dirty-changes hash).
pub(crate) fn cell_hash<S: std::fmt::Debug>(cell: &Cell<S>, runs: usize, seed0: u64) -> String {
    cell_hash_for_code(cell, runs, seed0, &crate::provenance::code_identity())
}

fn cell_hash_for_code<S: std::fmt::Debug>(
    cell: &Cell<S>,
    runs: usize,
    seed0: u64,
    code: &str,
) -> String {
    let key = format!(
        "vdbench-sweep cell v2\nparams={:?}\nspec={:?}\nruns={runs}\nseed0={seed0}\nmetrics={:?}\ncode={code}",
        cell.params, cell.spec, METRIC_NAMES
    );
    format!("{:016x}", fnv1a64(key.as_bytes()))
}

/// Deletes the cell files (`cells/<index>-<16 hex>.json`) of the store
/// `store`, nothing else: a sweep that does not resume never reuses a cell
/// computed by older code (the key does not cover uncommitted code outside
/// a git tree). `vdbench sweep` without `--resume` and the Python package's
/// `sweep(resume=False)` call it.
pub fn clear_store(store: &Path) -> Result<(), EngineError> {
    let dir = store.join("cells");
    let io = |path: &Path, source| EngineError::StoreIo {
        path: path.to_path_buf(),
        source,
    };
    let entries = match std::fs::read_dir(&dir) {
        Ok(e) => e,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(()),
        Err(e) => return Err(io(&dir, e)),
    };
    for entry in entries {
        let entry = entry.map_err(|e| io(&dir, e))?;
        if is_cell_file(&entry.file_name().to_string_lossy()) {
            std::fs::remove_file(entry.path()).map_err(|e| io(&entry.path(), e))?;
        }
    }
    Ok(())
}

fn is_cell_file(name: &str) -> bool {
    let Some(stem) = name.strip_suffix(".json") else {
        return false;
    };
    let Some((index, hash)) = stem.split_once('-') else {
        return false;
    };
    !index.is_empty()
        && index.bytes().all(|b| b.is_ascii_digit())
        && hash.len() == 16
        && hash.bytes().all(|b| b.is_ascii_hexdigit())
}

fn cell_path(store: &Path, index: usize, hash: &str) -> PathBuf {
    store.join("cells").join(format!("{index}-{hash}.json"))
}

/// The stored cell as one JSON tree (the format
/// [`crate::cell_file::write_cell`] streams).
#[cfg(test)]
fn encode_cell(cell: &CellResult, hash: &str, runs: usize, seed0: u64) -> Value {
    let results: Vec<Value> = cell.runs.iter().map(encode_run).collect();
    json!({
        "format": 1,
        "index": cell.index,
        "hash": hash,
        "runs": runs,
        "seed0": seed0,
        "params": cell.params,
        "results": results,
    })
}

fn load_cell(
    path: &Path,
    index: usize,
    params: &[(String, String)],
    hash: &str,
    runs: usize,
) -> Result<Option<CellResult>, EngineError> {
    let file = match std::fs::File::open(path) {
        Ok(f) => f,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
        Err(source) => {
            return Err(EngineError::StoreIo {
                path: path.to_path_buf(),
                source,
            })
        }
    };
    let corrupt = |reason: String| EngineError::StoreCorrupt {
        path: path.to_path_buf(),
        reason,
    };
    let cell_runs =
        crate::cell_file::read_cell(std::io::BufReader::new(file), hash, runs).map_err(corrupt)?;
    Ok(Some(CellResult {
        index,
        params: params.to_vec(),
        runs: cell_runs,
    }))
}

/// The engine's argument checks, shared with sweep shards.
pub(crate) fn check_grid_args(jobs: usize, runs: usize, seed0: u64) -> Result<(), EngineError> {
    if jobs == 0 {
        return Err(EngineError::ZeroJobs);
    }
    if runs == 0 {
        return Err(EngineError::ZeroRuns);
    }
    if seed0.checked_add(runs as u64 - 1).is_none() {
        return Err(EngineError::SeedOverflow { seed0, runs });
    }
    Ok(())
}

/// Runs every cell of `grid` `runs` times through `runner` on a local pool
/// of `jobs` threads. See the [module docs](self) for seeds, determinism,
/// resume (`store`) and cancellation (`cancel`).
///
/// The first failing run stops the grid (no new runs start) and is returned
/// as [`EngineError::Run`]; cells finished before it are already stored.
#[allow(clippy::too_many_arguments)] // the engine's knobs, each documented
pub fn run_grid_with<S, F, E>(
    grid: &Grid<S>,
    runs: usize,
    seed0: u64,
    jobs: usize,
    store: Option<&Path>,
    cancel: &AtomicBool,
    progress: &(dyn Fn(Progress) + Sync),
    runner: &F,
) -> Result<GridResult, EngineError>
where
    S: std::fmt::Debug + Sync,
    F: Fn(&S, u64) -> Result<RunResult, E> + Sync,
    E: Into<Box<dyn StdError + Send + Sync>>,
{
    let start = Instant::now();
    check_grid_args(jobs, runs, seed0)?;
    let cells_total = grid.cells.len();
    let runs_total = cells_total * runs;
    let hashes: Vec<String> = grid
        .cells
        .iter()
        .map(|c| cell_hash(c, runs, seed0))
        .collect();

    // Load what a previous call finished.
    let mut done: Vec<Option<CellResult>> = vec![None; cells_total];
    if let Some(store) = store {
        let dir = store.join("cells");
        std::fs::create_dir_all(&dir)
            .map_err(|source| EngineError::StoreIo { path: dir, source })?;
        for (i, cell) in grid.cells.iter().enumerate() {
            done[i] = load_cell(
                &cell_path(store, i, &hashes[i]),
                i,
                &cell.params,
                &hashes[i],
                runs,
            )?;
        }
    }
    let cells_loaded = done.iter().filter(|c| c.is_some()).count();
    let pending: Vec<usize> = (0..cells_total).filter(|&i| done[i].is_none()).collect();

    let cells_done = AtomicUsize::new(cells_loaded);
    let runs_done = AtomicUsize::new(cells_loaded * runs);
    let snapshot = || Progress {
        cells_done: cells_done.load(Ordering::SeqCst),
        cells_total,
        runs_done: runs_done.load(Ordering::SeqCst),
        runs_total,
        elapsed_s: start.elapsed().as_secs_f64(),
    };
    progress(snapshot());

    // One slot per pending (cell, run); tasks are handed out in cell-major
    // order so that cells complete roughly in grid order. Task k is run
    // k % runs of pending cell k / runs (numbered, not listed: no 16 B per run).
    let n_tasks = pending.len() * runs;
    let task_of = |k: usize| (pending[k / runs], k % runs);
    let remaining: Vec<AtomicUsize> = pending.iter().map(|_| AtomicUsize::new(runs)).collect();
    let on_done = |k: usize, slots: &[OnceLock<RunResult>]| -> Result<(), EngineError> {
        runs_done.fetch_add(1, Ordering::SeqCst);
        let p = k / runs;
        if remaining[p].fetch_sub(1, Ordering::AcqRel) == 1 {
            // Last run of the cell: all its slots are set.
            let index = pending[p];
            if let Some(store) = store {
                let path = cell_path(store, index, &hashes[index]);
                let cell_runs = slots[p * runs..(p + 1) * runs]
                    .iter()
                    .filter_map(OnceLock::get);
                crate::cell_file::write_cell(
                    &path,
                    index,
                    &grid.cells[index].params,
                    &hashes[index],
                    runs,
                    seed0,
                    cell_runs,
                )
                .map_err(|source| EngineError::StoreIo { path, source })?;
            }
            cells_done.fetch_add(1, Ordering::SeqCst);
        }
        progress(snapshot());
        Ok(())
    };
    let slots = run_tasks(
        grid, n_tasks, &task_of, seed0, jobs, cancel, runner, &on_done,
    )?;

    // Gather complete cells (every run present) in grid order.
    for (p, cell_runs) in split_into_cells(slots, runs).into_iter().enumerate() {
        let index = pending[p];
        if let Some(cell_runs) = cell_runs {
            done[index] = Some(CellResult {
                index,
                params: grid.cells[index].params.clone(),
                runs: cell_runs,
            });
        }
    }
    let cells: Vec<CellResult> = done.into_iter().flatten().collect();
    Ok(GridResult {
        runs,
        seed0,
        cells_total,
        interrupted: cells.len() < cells_total,
        cells,
        cells_loaded,
    })
}

/// Splits task results (cell-major, `runs` per cell) into cells: `None` for
/// a cell with a missing run. Cells are cut off from the end and the rest is
/// shrunk each time, so the peak is the slots plus one cell (not the slots
/// plus a copy of every run), and each cell's vector has exactly `runs`
/// places (a collect through `flatten` grows by doubling).
fn split_into_cells(mut slots: Vec<Option<RunResult>>, runs: usize) -> Vec<Option<Vec<RunResult>>> {
    let n_cells = slots.len() / runs;
    let mut cells = Vec::with_capacity(n_cells);
    slots.shrink_to_fit();
    for p in (0..n_cells).rev() {
        let tail = if p == 0 {
            std::mem::take(&mut slots)
        } else {
            let tail = slots.split_off(p * runs);
            slots.shrink_to_fit();
            tail
        };
        // In place (an `Option<RunResult>` is a `RunResult` in size), so the
        // tail's buffer becomes the cell's.
        cells.push(tail.into_iter().collect::<Option<Vec<RunResult>>>());
    }
    cells.reverse();
    cells
}

/// Called on a worker after task `k`'s result is stored in `slots[k]`.
pub(crate) type TaskDone<'a> =
    dyn Fn(usize, &[OnceLock<RunResult>]) -> Result<(), EngineError> + Sync + 'a;

/// Runs each of the `n_tasks` tasks once on a pool of `jobs` threads — task
/// k is `(cell index, run index) = task_of(k)`, and run i uses seed
/// `seed0 + i` — in task order as far as the pool allows; `on_done(k, slots)` runs on the worker after task k's result is in
/// `slots[k]`. Returns every task's result in task order (`None` where
/// cancellation or a failure stopped it first). The first error (a failing
/// run or a failing `on_done`) stops new tasks and is returned.
#[allow(clippy::too_many_arguments)] // the engine's knobs, each documented
pub(crate) fn run_tasks<S, F, E>(
    grid: &Grid<S>,
    n_tasks: usize,
    task_of: &(dyn Fn(usize) -> (usize, usize) + Sync),
    seed0: u64,
    jobs: usize,
    cancel: &AtomicBool,
    runner: &F,
    on_done: &TaskDone<'_>,
) -> Result<Vec<Option<RunResult>>, EngineError>
where
    S: Sync,
    F: Fn(&S, u64) -> Result<RunResult, E> + Sync,
    E: Into<Box<dyn StdError + Send + Sync>>,
{
    let slots: Vec<OnceLock<RunResult>> = (0..n_tasks).map(|_| OnceLock::new()).collect();
    let next_task = AtomicUsize::new(0);
    let failed = AtomicBool::new(false);
    let first_error: Mutex<Option<EngineError>> = Mutex::new(None);
    let fail = |e: EngineError| {
        failed.store(true, Ordering::SeqCst);
        let mut slot = first_error.lock().unwrap_or_else(|p| p.into_inner());
        slot.get_or_insert(e);
    };
    if n_tasks > 0 {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(jobs)
            .build()
            .map_err(|e| EngineError::ThreadPool {
                jobs,
                reason: e.to_string(),
            })?;
        let worker = || loop {
            if cancel.load(Ordering::SeqCst) || failed.load(Ordering::SeqCst) {
                break;
            }
            let k = next_task.fetch_add(1, Ordering::SeqCst);
            if k >= n_tasks {
                break;
            }
            let (cell, run) = task_of(k);
            let seed = seed0 + run as u64;
            match runner(&grid.cells[cell].spec, seed) {
                Ok(result) => {
                    // Each slot is set exactly once: task k is handed out once.
                    let _ = slots[k].set(result);
                    if let Err(e) = on_done(k, &slots) {
                        fail(e);
                        break;
                    }
                }
                Err(e) => {
                    fail(EngineError::Run {
                        cell,
                        seed,
                        error: e.into(),
                    });
                    break;
                }
            }
        };
        pool.scope(|s| {
            for _ in 0..jobs {
                s.spawn(|_| worker());
            }
        });
    }
    if let Some(e) = first_error.into_inner().unwrap_or_else(|p| p.into_inner()) {
        return Err(e);
    }
    Ok(slots.into_iter().map(OnceLock::into_inner).collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_engine_cell_files_are_cleared() {
        assert!(is_cell_file("0-0123456789abcdef.json"));
        assert!(is_cell_file("12-ffffffffffffffff.json"));
        assert!(!is_cell_file("0-0123456789abcde.json"));
        assert!(!is_cell_file("x-0123456789abcdef.json"));
        assert!(!is_cell_file("0-0123456789abcdef.json.tmp"));
        assert!(!is_cell_file("notes.json"));
    }

    #[test]
    fn fnv1a_reference_values() {
        // Published FNV-1a 64 test vectors.
        assert_eq!(fnv1a64(b""), 0xcbf2_9ce4_8422_2325);
        assert_eq!(fnv1a64(b"a"), 0xaf63_dc4c_8601_ec8c);
        assert_eq!(fnv1a64(b"foobar"), 0x8594_4171_f739_67e8);
    }

    /// Issue 12: the resume key covers the code, so a changed estimator
    /// (a new revision or other uncommitted changes) never reuses a cell.
    #[test]
    fn the_resume_key_changes_with_the_code() {
        let cell = Cell {
            params: vec![("a".to_string(), "1".to_string())],
            spec: 7u32,
        };
        let k1 = cell_hash_for_code(&cell, 3, 1, "abc");
        assert_eq!(k1, cell_hash_for_code(&cell, 3, 1, "abc"));
        assert_ne!(k1, cell_hash_for_code(&cell, 3, 1, "abd"));
        assert_ne!(k1, cell_hash_for_code(&cell, 3, 1, "abc+dirty.0123"));
        assert_eq!(
            cell_hash(&cell, 3, 1),
            cell_hash_for_code(&cell, 3, 1, &crate::provenance::code_identity())
        );
    }

    /// Issue 13: a --keep-going failure survives the store and shard files;
    /// a run without failures keeps the bytes of the format before them.
    #[test]
    fn run_failures_round_trip_and_are_absent_when_none() {
        let mut m = Metrics::nan();
        m.pos_rmse_m = 1.5;
        let mut r = RunResult {
            gnss_rmse_m: 2.0,
            per_estimator: vec![("a".into(), m), ("ext".into(), Metrics::nan())],
            failures: Vec::new(),
        };
        let plain = encode_run(&r).to_string();
        assert!(!plain.contains("failures"), "{plain}");
        r.failures.push(RunFailure {
            estimator: "ext".into(),
            message: "seed 3: exit status 3\nstderr: odd".into(),
        });
        let text = encode_run(&r).to_string();
        let back: Value = serde_json::from_str(&text).unwrap_or(Value::Null);
        let decoded = decode_run(&back, 0);
        assert_eq!(decoded.as_ref().map(|d| &d.failures), Ok(&r.failures));
        assert_eq!(decoded.map(|d| d.per_estimator[0].1.pos_rmse_m), Ok(1.5));
        // A failure of an estimator the run does not have is a corrupt file.
        let bad = text.replace("\"estimator\":\"ext\"", "\"estimator\":\"zz\"");
        let bad: Value = serde_json::from_str(&bad).unwrap_or(Value::Null);
        assert!(decode_run(&bad, 4).is_err_and(|e| e.contains("zz")));
    }

    fn run_with(x: f64, failed: bool) -> RunResult {
        let mut m = Metrics::nan();
        m.pos_rmse_m = x;
        m.nees_pos = f64::INFINITY;
        RunResult {
            gnss_rmse_m: 0.1 + x,
            per_estimator: vec![("cascade".into(), m), ("ins-ekf".into(), Metrics::nan())],
            failures: if failed {
                vec![RunFailure {
                    estimator: "ins-ekf".into(),
                    message: "a \"quoted\"\nline".into(),
                }]
            } else {
                Vec::new()
            },
        }
    }

    /// the streamed store file has the very bytes of the JSON tree it
    /// replaces (and loads back to the same runs).
    #[test]
    fn a_streamed_cell_file_is_the_json_tree_byte_for_byte() {
        let dir = tempfile::tempdir().expect("temp dir");
        let cell = CellResult {
            index: 3,
            params: vec![
                ("gnss.rate_hz".into(), "2".into()),
                ("a\"b".into(), "-0.5".into()),
            ],
            runs: vec![
                run_with(1.25, false),
                run_with(-0.0, true),
                run_with(1e-300, false),
            ],
        };
        let path = dir.path().join("cell.json");
        let written =
            crate::cell_file::write_cell(&path, 3, &cell.params, "00ff", 3, 41, cell.runs.iter());
        assert!(written.is_ok(), "{written:?}");
        let text = std::fs::read_to_string(&path).unwrap_or_default();
        assert_eq!(text, encode_cell(&cell, "00ff", 3, 41).to_string());
        let loaded = load_cell(&path, 3, &cell.params, "00ff", 3);
        let bits = |c: &CellResult| -> Vec<u64> {
            c.runs
                .iter()
                .flat_map(|r| r.per_estimator.iter().flat_map(|(_, m)| m.values()))
                .map(f64::to_bits)
                .collect()
        };
        let loaded = loaded.ok().flatten().expect("the cell loads");
        assert_eq!(bits(&loaded), bits(&cell));
        assert_eq!(loaded.runs[1].failures, cell.runs[1].failures);
    }

    /// cells come out in order, each with exactly `runs` places, and a
    /// cell with a missing run is `None`.
    #[test]
    fn slots_split_into_exact_cells_and_incomplete_ones_are_none() {
        let slots: Vec<Option<RunResult>> = (0..9)
            .map(|k| (k != 4).then(|| run_with(f64::from(k), false)))
            .collect();
        let cells = split_into_cells(slots, 3);
        assert_eq!(cells.len(), 3);
        assert!(cells[1].is_none(), "run 1 of cell 1 is missing");
        for (p, cell) in [(0, &cells[0]), (2, &cells[2])] {
            let cell = cell.as_ref().expect("complete");
            assert_eq!((cell.len(), cell.capacity()), (3, 3));
            let x: Vec<f64> = cell
                .iter()
                .map(|r| r.per_estimator[0].1.pos_rmse_m)
                .collect();
            let k0 = f64::from(3 * p);
            assert_eq!(x, [k0, k0 + 1.0, k0 + 2.0]);
        }
    }

    #[test]
    fn f64_encoding_round_trips_every_class() {
        for x in [
            0.1 + 0.2,
            -0.0,
            1e-300,
            5e-324,
            f64::MAX,
            f64::INFINITY,
            f64::NEG_INFINITY,
        ] {
            let text = encode_f64(x).to_string();
            let back: Value = serde_json::from_str(&text).unwrap_or(Value::Bool(false));
            assert_eq!(
                decode_f64(&back).map(f64::to_bits),
                Some(x.to_bits()),
                "{x}"
            );
        }
        assert!(decode_f64(&encode_f64(f64::NAN)).is_some_and(f64::is_nan));
    }
}
