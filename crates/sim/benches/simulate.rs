//! Times `simulate()` on the 60 s straight scenario at dt = 1 ms (60 000 Euler
//! steps, 61 GNSS fixes, 1201 IMU samples), seeded; and a 1000 s straight
//! run driven by one forcing segment against the same forcing cut into
//! 100,000 segments of 10 ms (issue 11: boundaries on the step grid, so the
//! step count is the same and only the forcing lookup differs).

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

fn bench_forcing_segments(c: &mut Criterion) {
    let mut group = c.benchmark_group("forcing");
    group.sample_size(10);
    for n in [1usize, 100_000] {
        let scenario = vdbench_sim::presets::straight_in_segments(1000.0, n);
        group.bench_with_input(
            BenchmarkId::new("straight_1000s_segments", n),
            &scenario,
            |b, sc| b.iter(|| simulate(black_box(sc), black_box(1)).unwrap()),
        );
    }
    group.finish();
}

criterion_group!(benches, bench_simulate, bench_forcing_segments);
criterion_main!(benches);
