//! Merging the shards of a large sweep (issue 14): 100 shard files of a
//! 10,000-run sweep (10 cells × 1,000 runs, 3 estimators, every metric) are
//! read, checked and merged into the grid result an unsharded run returns.
//! Target: ≤ 2 s (BENCHMARKS.md).
//!
//! `cargo bench -p vdbench-sweep --bench shard_merge -- --warm-up-time 1 --measurement-time 5`
// std math is fine in benches: only production code must give the same bits
// on every machine (issue 14, clippy.toml).
#![allow(clippy::disallowed_methods)]
// `criterion_group!` generates an undocumented public fn.
#![allow(missing_docs)]

use std::sync::atomic::AtomicBool;

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use vdbench_sweep::engine::{Cell, Grid};
use vdbench_sweep::metrics::{Metrics, RunResult, METRIC_COUNT};
use vdbench_sweep::shard::{
    merge_shards, read_shard_dir, run_shard_with, write_shard, ShardIdentity, ShardSpec,
};

const CELLS: usize = 10;
const RUNS: usize = 1_000;
const SHARDS: usize = 100;

/// Synthetic metrics with full-precision values (what real runs give).
fn runner(cell: &usize, seed: u64) -> Result<RunResult, std::io::Error> {
    let per_estimator = ["cascade", "naive-ca", "ins-ekf"]
        .iter()
        .enumerate()
        .map(|(e, name)| {
            let mut vals = [0.0; METRIC_COUNT];
            for (i, v) in vals.iter_mut().enumerate() {
                *v =
                    ((seed as f64 + 0.37 * *cell as f64) * (1.0 + i as f64 + e as f64)).sin() + 2.0;
            }
            (name.to_string(), Metrics::from_values(vals))
        })
        .collect();
    Ok(RunResult {
        gnss_rmse_m: 2.5 + (seed as f64).cos(),
        per_estimator,
        failures: Vec::new(),
    })
}

fn bench_merge(c: &mut Criterion) {
    let grid = Grid {
        cells: (0..CELLS)
            .map(|i| Cell {
                params: vec![("gnss.rate_hz".into(), i.to_string())],
                spec: i,
            })
            .collect(),
    };
    let dir = tempfile::tempdir().expect("tempdir");
    let cancel = AtomicBool::new(false);
    for index in 0..SHARDS {
        let identity = ShardIdentity {
            sweep_name: "bench".into(),
            input_hash: "0123456789abcdef".into(),
            code_revision: "bench".into(),
            extra: serde_json::json!({ "sweep_file": "bench.toml" }),
        };
        let spec = ShardSpec {
            index,
            count: SHARDS,
        };
        let shard = run_shard_with(&grid, RUNS, 1, spec, identity, 1, &cancel, &|_| {}, &runner)
            .expect("shard runs")
            .expect("not cancelled");
        write_shard(dir.path(), &shard).expect("shard written");
    }
    let mut group = c.benchmark_group("shard_merge");
    group.sample_size(10);
    group.throughput(Throughput::Elements((CELLS * RUNS) as u64));
    group.bench_function("read_and_merge_100_shards_10000_runs", |b| {
        b.iter(|| {
            let shards = read_shard_dir(dir.path()).expect("shards read");
            merge_shards(dir.path(), shards).expect("shards merge")
        })
    });
    group.finish();
}

criterion_group!(benches, bench_merge);
criterion_main!(benches);
