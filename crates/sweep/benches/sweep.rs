//! A small sweep through the engine: the three thesis scenarios × 8 seeds,
//! cascade + `ins-ekf`, on 1 and 2 worker threads (BENCHMARKS.md).
//!
//! `cargo bench -p vdbench-sweep --bench sweep -- --warm-up-time 1 --measurement-time 3`

// `criterion_group!` generates an undocumented public fn.
#![allow(missing_docs)]

mod common;

use std::sync::atomic::AtomicBool;

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use vdbench_sweep::engine::{run_grid, Progress};

/// Seeds per cell.
const RUNS: usize = 8;

fn bench_small_sweep(c: &mut Criterion) {
    let grid = common::thesis_grid();
    let cancel = AtomicBool::new(false);
    let quiet = |_: Progress| {};
    let mut group = c.benchmark_group("sweep_thesis3x8");
    group.sample_size(10);
    group.throughput(Throughput::Elements((RUNS * grid.cells.len()) as u64));
    for jobs in [1usize, 2] {
        group.bench_with_input(BenchmarkId::new("jobs", jobs), &jobs, |b, &jobs| {
            b.iter(|| run_grid(&grid, RUNS, 1, jobs, None, &cancel, &quiet).expect("valid grid"))
        });
    }
    group.finish();
}

criterion_group!(benches, bench_small_sweep);
criterion_main!(benches);
