//! Peak-memory probe for the engine: N runs of a cheap spec, then VmHWM.
//!
//! ```text
//! cargo run --release -p vdbench-sweep --example mem_probe -- 1000
//! cargo run --release -p vdbench-sweep --example mem_probe -- 10000 [jobs] [cascade] [store]
//! ```
//!
//! The spec: a 10 s straight scenario (Fx = 20 N), the cheap online
//! estimators (`ins-ekf`, `naive-ca`; an argument `cascade` adds the
//! cascade), one cell × N runs; `store` gives the engine a resume store (in
//! a temporary directory), as `vdbench sweep` always does. Prints the wall
//! time and the process's peak resident set (VmHWM from /proc/self/status;
//! Linux only), and from a counting allocator (`stats_alloc`) the live heap
//! bytes per run that the result keeps and the most live between two runs.
//! The engine keeps only the metrics of each run (issue 12: ≈ 310 B with two
//! estimators, 192 B of them metric values), so peak RSS grows by a few
//! hundred bytes per run, not by the per-run sample streams.

use std::alloc::System;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::time::Instant;

use stats_alloc::{StatsAlloc, INSTRUMENTED_SYSTEM};

use vdbench_estimator::EstimatorConfig;
use vdbench_sweep::engine::{run_grid, Cell, Grid, Progress};
use vdbench_sweep::{build_table, MetricsConfig, RunSpec, TableOptions};

#[global_allocator]
static GLOBAL: &StatsAlloc<System> = &INSTRUMENTED_SYSTEM;

/// Live heap bytes and blocks now (all threads).
fn live() -> (usize, usize) {
    let s = GLOBAL.stats();
    // A realloc's growth is in `bytes_allocated` (its shrinkage in
    // `bytes_deallocated`) already; `bytes_reallocated` is their net sum.
    let bytes = s.bytes_allocated.saturating_sub(s.bytes_deallocated);
    (bytes, s.allocations.saturating_sub(s.deallocations))
}

fn vm_hwm_kib() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    line.split_whitespace().nth(1)?.parse().ok()
}

fn main() {
    let mut args = std::env::args().skip(1);
    let runs: usize = args.next().and_then(|a| a.parse().ok()).unwrap_or(1000);
    let jobs: usize = args.next().and_then(|a| a.parse().ok()).unwrap_or(1);
    let words: Vec<String> = args.collect();
    let with_cascade = words.iter().any(|a| a == "cascade");
    let store = words.iter().any(|a| a == "store").then(|| {
        tempfile::tempdir().unwrap_or_else(|e| {
            eprintln!("error: a temporary store directory: {e}");
            std::process::exit(1)
        })
    });
    let duration_s = 10.0;
    let scenario = vdbench_sim::presets::straight_for(duration_s, 0.001);
    let mut estimators = vec![
        EstimatorConfig::InsEkf(Default::default()),
        EstimatorConfig::NaiveCa(Default::default()),
    ];
    if with_cascade {
        estimators.push(EstimatorConfig::Cascade(Default::default()));
    }
    let spec = RunSpec::matched(
        scenario,
        estimators,
        MetricsConfig {
            warmup_s: 1.0,
            steady_state_window_s: Some((5.0, duration_s)),
        },
    );
    let grid = Grid {
        cells: vec![Cell {
            params: vec![],
            spec,
        }],
    };
    let before = vm_hwm_kib();
    let (live0_b, blocks0) = live();
    // The most live bytes seen after any run (progress comes after each).
    let max_live_b = AtomicUsize::new(live0_b);
    let start = Instant::now();
    let cancel = AtomicBool::new(false);
    let quiet = |_: Progress| {
        max_live_b.fetch_max(live().0, Ordering::Relaxed);
    };
    let result = match run_grid(
        &grid,
        runs,
        1,
        jobs,
        store.as_ref().map(tempfile::TempDir::path),
        &cancel,
        &quiet,
    ) {
        Ok(r) => r,
        Err(e) => {
            eprintln!("error: {e}");
            std::process::exit(1);
        }
    };
    let (grid_b, grid_blocks) = live();
    let table = match build_table(&result, &TableOptions::default()) {
        Ok(t) => t,
        Err(e) => {
            eprintln!("error: {e}");
            std::process::exit(1);
        }
    };
    let elapsed_s = start.elapsed().as_secs_f64();
    let fmt = |k: Option<u64>| k.map_or("n/a".to_string(), |k| format!("{k} KiB"));
    println!(
        "runs={runs} jobs={jobs} wall={elapsed_s:.1}s VmHWM before={} after={} table_csv_bytes={}{}",
        fmt(before),
        fmt(vm_hwm_kib()),
        table.to_csv().len(),
        // At the end, so that the line's start keeps the format
        // scripts/docs/bench_derived.py reads.
        if store.is_some() { " store" } else { "" }
    );
    let per_run = |b: usize, b0: usize| (b as f64 - b0 as f64) / runs as f64;
    println!(
        "  heap above the start: kept by the result {:.1} B/run in {:.2} blocks/run; \
         most live between runs {:.1} B/run",
        per_run(grid_b, live0_b),
        per_run(grid_blocks, blocks0),
        per_run(max_live_b.load(Ordering::Relaxed), live0_b),
    );
    // A sanity line: the numbers are real, not NaN.
    for row in table
        .rows
        .iter()
        .filter(|r| r.metric == "pos_rmse_m" || r.metric == "vel_rmse_mps")
    {
        let s = &row.summary;
        println!(
            "  {} {}: mean {:.4} [{:.4}, {:.4}] n={}",
            row.estimator, row.metric, s.mean, s.ci_low, s.ci_high, s.n
        );
    }
}
