//! Times the true floor (issue 25): `floor_summaries` — both floors, causal
//! and smoothed, summarised as they come — on the 60 s straight scenario
//! with its forcing in 1, 10,000 and 100,000 equal segments (pieces shorter
//! than the IMU's 50 ms interval from 10,000 on), and on the straight line
//! run for 600 s in one segment (the floor's cost per second of run).

// `criterion_group!` generates an undocumented public fn.
#![allow(missing_docs)]

use criterion::{black_box, criterion_group, criterion_main, BenchmarkId, Criterion};
use vdbench_sim::floor::{floor_summaries, FloorInputs};
/// The straight run over a duration, its 20 N surge cut into equal segments.
use vdbench_sim::presets::straight_in_segments as straight;

fn bench_floor(c: &mut Criterion) {
    let mut group = c.benchmark_group("floor");
    group.sample_size(10);
    for (label, scenario) in [
        ("straight_60s_segments_1", straight(60.0, 1)),
        ("straight_60s_segments_10000", straight(60.0, 10_000)),
        ("straight_60s_segments_100000", straight(60.0, 100_000)),
        ("straight_600s_segments_1", straight(600.0, 1)),
    ] {
        let inputs = FloorInputs::of(&scenario);
        group.bench_with_input(BenchmarkId::new("summaries", label), &scenario, |b, sc| {
            b.iter(|| floor_summaries(black_box(sc), &inputs, 3.0).unwrap())
        });
    }
    group.finish();
}

criterion_group!(benches, bench_floor);
criterion_main!(benches);
