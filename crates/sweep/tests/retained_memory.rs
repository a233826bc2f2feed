//! what a sweep keeps per run is its metrics — a [`RunResult`] and its
//! `(name, Metrics)` pairs, nothing of the worker's state — so peak memory
//! is flat in the run count up to that payload.
//!
//! Live heap bytes are counted by a global allocator wrapper (`stats_alloc`)
//! around real runs of the engine (`run_grid`: a 5 s straight scenario,
//! `ins-ekf` and `naive-ca`, two worker threads). The bytes per run are the
//! slope between two run counts, so constant costs (the pool, the grid,
//! vectors per cell) cancel; the counts are not powers of two, so a vector
//! that grew by doubling shows as unused places. No timing and no RSS (RSS
//! is noisy); requested bytes are exact.
//!
//! Its own test binary without the libtest harness (`harness = false`): the
//! counting allocator is global, and the harness's threads would allocate
//! while the engine is measured.

use std::alloc::System;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use stats_alloc::{StatsAlloc, INSTRUMENTED_SYSTEM};
use vdbench_estimator::EstimatorConfig;
use vdbench_sweep::engine::{run_grid, Cell, Grid, GridResult, Progress};
use vdbench_sweep::metrics::METRIC_COUNT;
use vdbench_sweep::{Metrics, MetricsConfig, RunResult, RunSpec};

#[global_allocator]
static GLOBAL: &StatsAlloc<System> = &INSTRUMENTED_SYSTEM;

/// Live heap bytes now (a realloc's growth or shrinkage is already in
/// `bytes_allocated` / `bytes_deallocated`).
fn live_b() -> usize {
    let s = GLOBAL.stats();
    s.bytes_allocated.saturating_sub(s.bytes_deallocated)
}

/// Waits until no thread frees or allocates any more (the live count
/// unchanged over 20 ms), at most 2 s.
fn settle() {
    let mut last = live_b();
    for _ in 0..100 {
        std::thread::sleep(std::time::Duration::from_millis(20));
        let now = live_b();
        if now == last {
            return;
        }
        last = now;
    }
}

fn grid() -> Grid {
    let duration_s = 5.0;
    let scenario = vdbench_sim::presets::straight_for(duration_s, 0.01);
    let spec = RunSpec::matched(
        scenario,
        vec![
            EstimatorConfig::InsEkf(Default::default()),
            EstimatorConfig::NaiveCa(Default::default()),
        ],
        MetricsConfig {
            warmup_s: 0.0,
            steady_state_window_s: Some((2.0, duration_s)),
        },
    );
    Grid {
        cells: vec![Cell {
            params: vec![("gnss.rate_hz".into(), "1".into())],
            spec,
        }],
    }
}

/// What the result of `runs` runs holds (the bytes its drop frees), and the
/// most live between two runs (progress comes after each) above the start [B].
struct Measured {
    kept_b: usize,
    between_runs_b: usize,
}

/// Runs `runs` runs of every cell on `jobs` threads, checks the result's
/// shape with `check` and measures it.
fn measure(grid: &Grid, runs: usize, jobs: usize, check: impl Fn(&GridResult)) -> Measured {
    let cancel = AtomicBool::new(false);
    settle();
    let live0 = live_b();
    let most = AtomicUsize::new(live0);
    let progress = |_: Progress| {
        most.fetch_max(live_b(), Ordering::Relaxed);
    };
    let result = run_grid(grid, runs, 1, jobs, None, &cancel, &progress).expect("the grid runs");
    // The pool's threads exit after `run_grid` returns and free their
    // caches as they go: let them, so that only the drop below frees.
    settle();
    check(&result);
    // The result's own heap bytes: what its drop frees.
    let with_result = live_b();
    drop(result);
    let kept_b = with_result.saturating_sub(live_b());
    Measured {
        kept_b,
        between_runs_b: most.load(Ordering::Relaxed).saturating_sub(live0),
    }
}

/// The bytes one run must keep: its record, and per estimator the metric
/// values (`METRIC_COUNT` × 8 B), the name's `String` and its text.
fn payload_b(run: &RunResult) -> usize {
    std::mem::size_of::<RunResult>()
        + run
            .per_estimator
            .iter()
            .map(|(name, _)| METRIC_COUNT * 8 + std::mem::size_of::<String>() + name.len())
            .sum::<usize>()
}

fn main() {
    // The counter itself works.
    let before = live_b();
    let boxed = std::hint::black_box(vec![0u8; 4096]);
    assert!(
        live_b() >= before + 4096,
        "the counting allocator is not installed"
    );
    drop(boxed);
    assert_eq!(std::mem::size_of::<Metrics>(), METRIC_COUNT * 8);

    let grid = grid();
    // A first sweep pays the one-time costs (lazily built statics, the
    // allocator's thread caches) that would otherwise count as the small
    // sweep's.
    measure(&grid, 7, 2, |_| {});
    let (n1, n2) = (70, 1070);
    let per_run = |a: usize, b: usize| (b as f64 - a as f64) / (n2 - n1) as f64;
    let payload = std::cell::Cell::new(0.0);
    let check = |result: &GridResult| {
        let cell = &result.cells[0];
        assert_eq!(cell.runs.len(), n2);
        // Structure: no unused places, in the cell's runs or any run's pairs.
        assert_eq!(
            cell.runs.capacity(),
            n2,
            "the cell's runs vector has spare places"
        );
        for (i, r) in cell.runs.iter().enumerate() {
            assert_eq!(
                r.per_estimator.capacity(),
                r.per_estimator.len(),
                "run {i}: its per-estimator vector has spare places"
            );
            assert!(r.failures.is_empty() && r.failures.capacity() == 0);
        }
        payload.set(payload_b(&cell.runs[0]) as f64);
    };

    // What the result keeps, on two threads: exact (what its drop frees).
    let kept = per_run(
        measure(&grid, n1, 2, |_| {}).kept_b,
        measure(&grid, n2, 2, check).kept_b,
    );
    let payload = payload.get();
    let metric_values = (2 * METRIC_COUNT * 8) as f64;
    assert!(
        kept <= payload,
        "the result keeps {kept:.1} B per run, above the payload of {payload} B \
         ({metric_values} B of metric values)"
    );

    // While the sweep runs, a finished run costs its slot
    // (`OnceLock<RunResult>`) and its heap part of the payload, nothing more
    // (no per-run task list). On one thread each progress call comes after
    // the run's own state is freed, so no other run's state is counted.
    let between = per_run(
        measure(&grid, n1, 1, |_| {}).between_runs_b,
        measure(&grid, n2, 1, |_| {}).between_runs_b,
    );
    let slot = std::mem::size_of::<std::sync::OnceLock<RunResult>>() as f64;
    let bound = payload - std::mem::size_of::<RunResult>() as f64 + slot;
    assert!(
        between <= bound,
        "{between:.1} B per finished run while running, above slot + heap payload = {bound} B"
    );
    println!(
        "retained_memory: {kept:.1} B kept per run ({payload} B payload, of which \
         {metric_values} B metric values); {between:.1} B per finished run while running \
         (bound {bound} B)"
    );
}
