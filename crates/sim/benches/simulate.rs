//! Times `simulate()` on the 60 s straight scenario at dt = 1 ms (60 000 Euler
//! steps, 61 GNSS fixes, 1201 IMU samples), seeded.

// `criterion_group!` generates an undocumented public fn.
#![allow(missing_docs)]

use criterion::{black_box, criterion_group, criterion_main, BenchmarkId, Criterion};
use vdbench_sim::{simulate, SimScenario};

fn bench_simulate(c: &mut Criterion) {
    let scenario = SimScenario::default();
    let mut group = c.benchmark_group("simulate");
    group.bench_with_input(
        BenchmarkId::new("straight_60s", "dt_1ms"),
        &scenario,
        |b, sc| b.iter(|| simulate(black_box(sc), black_box(1)).unwrap()),
    );
    group.finish();
}

criterion_group!(benches, bench_simulate);
criterion_main!(benches);
