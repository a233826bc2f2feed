//! Per-iteration cost of every estimator, one full scenario end to end, and
//! the simulator alone (BENCHMARKS.md).
//!
//! Inputs are seeded simulator streams (seed 1 of the 60 s straight and the
//! circle scenario at dt = 1 ms: 61 GNSS fixes, 1201 IMU samples), so every
//! run of the bench times the same arithmetic.
//!
//! * `iteration/<estimator>/<scenario>` — the whole stream replayed through
//!   the driver with criterion's throughput set to the number of iterations
//!   (IMU samples): criterion's "thrpt" line is iterations per second, and
//!   the time per iteration is the reported time / 1201. This is the honest
//!   average: it includes the fresh-fix iterations, the driver's merge and
//!   building each [`Estimate`]. `ins-rts` includes its backward pass
//!   (smoothing amortised over the steps).
//! * `step/<estimator>/steady` — one `on_imu` on a copy of a filter warmed up
//!   over the first 30 s, with no fresh fix (the common iteration).
//! * `scenario/<estimator>/straight_60s` — simulate at 1 ms + the estimator.
//! * `simulate/straight_60s/dt_1ms` — the simulator alone (its share).
//!
//! Run (short, the machine is shared):
//! `cargo bench -p vdbench-estimator --bench estimators -- --warm-up-time 1 --measurement-time 3`

// `criterion_group!` generates an undocumented public fn.
#![allow(missing_docs)]

use criterion::{
    black_box, criterion_group, criterion_main, BatchSize, BenchmarkId, Criterion, Throughput,
};
use vdbench_estimator::cascade::{Cascade, CascadeParams, UpdatePath};
use vdbench_estimator::driver::run_streams;
use vdbench_estimator::es_ins::{EsIns, EsInsParams};
use vdbench_estimator::ins_ekf::{InsEkf, InsEkfParams, InsRts};
use vdbench_estimator::naive_ca::{NaiveCa, NaiveCaParams};
use vdbench_estimator::{Estimate, Estimator, SensorNoise};
use vdbench_sim::{simulate, ForcingSegment, SimOutput, SimScenario};

/// The seed of every bench input.
const SEED: u64 = 1;

/// The sensor description the simulator's defaults match (SPEC §2).
fn noise() -> SensorNoise {
    SensorNoise::default()
}

fn straight() -> SimScenario {
    SimScenario::default()
}

fn circle() -> SimScenario {
    SimScenario {
        forcing: vec![ForcingSegment {
            t_start_s: 0.0,
            t_end_s: 60.0,
            fx_n: 20.0,
            fy_n: 0.0,
            mz_nm: 1.0,
        }],
        ..SimScenario::default()
    }
}

/// Builds a fresh estimator.
type Make = Box<dyn Fn() -> Box<dyn Estimator>>;

/// Every estimator under test, by its file name.
fn estimators() -> Vec<(&'static str, Make)> {
    let n = noise();
    let dense = CascadeParams {
        update_path: UpdatePath::Dense,
        ..CascadeParams::default()
    };
    vec![
        (
            "cascade",
            Box::new(move || {
                Box::new(Cascade::new(CascadeParams::default(), n).expect("valid parameters"))
                    as Box<dyn Estimator>
            }),
        ),
        (
            "cascade-dense",
            Box::new(move || {
                Box::new(Cascade::new(dense.clone(), n).expect("valid parameters"))
                    as Box<dyn Estimator>
            }),
        ),
        (
            "naive-ca",
            Box::new(move || {
                Box::new(NaiveCa::new(NaiveCaParams::default(), n).expect("valid parameters"))
                    as Box<dyn Estimator>
            }),
        ),
        (
            "ins-ekf",
            Box::new(move || {
                Box::new(InsEkf::new(InsEkfParams::default(), n).expect("valid parameters"))
                    as Box<dyn Estimator>
            }),
        ),
        (
            "ins-rts",
            Box::new(move || {
                Box::new(InsRts::new(InsEkfParams::default(), n).expect("valid parameters"))
                    as Box<dyn Estimator>
            }),
        ),
        (
            "es-ins",
            Box::new(move || {
                Box::new(EsIns::new(EsInsParams::default(), n).expect("valid parameters"))
                    as Box<dyn Estimator>
            }),
        ),
    ]
}

/// The same streams with a 3D reading in every sample (f = (a_x, a_y, g),
/// ω = (0, 0, r)), so `es-ins` runs its 3D mechanisation.
fn with_3d(sim: &SimOutput) -> SimOutput {
    let mut out = sim.clone();
    for s in &mut out.imu {
        s.imu3d = Some(vdbench_types::Imu3d {
            f_mps2: [s.ax_mps2, s.ay_mps2, 9.806_65],
            w_radps: [0.0, 0.0, s.r_radps],
        });
    }
    out
}

/// Replays a whole stream; returns a checksum so nothing is optimised away.
fn replay(est: &mut dyn Estimator, sim: &SimOutput) -> f64 {
    let mut acc = 0.0;
    let mut sink = |e: &Estimate| acc += e.x_m + e.u_mps;
    run_streams(est, &sim.gnss, &sim.imu, &mut sink).expect("simulator streams are ordered");
    acc
}

fn bench_iteration(c: &mut Criterion) {
    let mut group = c.benchmark_group("iteration");
    for (scenario, sc) in [("straight_60s", straight()), ("circle_60s", circle())] {
        let sim = simulate(&sc, SEED).expect("valid scenario");
        group.throughput(Throughput::Elements(sim.imu.len() as u64));
        for (name, make) in estimators() {
            group.bench_with_input(BenchmarkId::new(name, scenario), &sim, |b, sim| {
                b.iter(|| {
                    let mut est = make();
                    replay(est.as_mut(), black_box(sim))
                })
            });
        }
    }
    group.finish();
}

/// Warms `est` up over the samples before `t_warm_s` and returns it with the
/// next IMU sample that has no fresh fix.
fn warmed<E: Estimator>(
    mut est: E,
    sim: &SimOutput,
    t_warm_s: f64,
) -> (E, vdbench_estimator::ImuSample) {
    let mut g = 0;
    for s in sim.imu.iter().filter(|s| s.t_s < t_warm_s) {
        while g < sim.gnss.len() && sim.gnss[g].t_s <= s.t_s {
            est.on_gnss(&sim.gnss[g]);
            g += 1;
        }
        est.on_imu(s);
    }
    let next = *sim
        .imu
        .iter()
        .find(|s| s.t_s >= t_warm_s + 0.1)
        .expect("stream longer than the warm-up");
    (est, next)
}

fn bench_step(c: &mut Criterion) {
    let sim = simulate(&straight(), SEED).expect("valid scenario");
    let n = noise();
    let mut group = c.benchmark_group("step");
    group.throughput(Throughput::Elements(1));
    macro_rules! step {
        ($name:expr, $est:expr) => {{
            step!($name, $est, &sim)
        }};
        ($name:expr, $est:expr, $sim:expr) => {{
            let (warm, imu) = warmed($est, $sim, 30.0);
            group.bench_function(BenchmarkId::new($name, "steady"), |b| {
                b.iter_batched_ref(
                    || warm.clone(),
                    |e| e.on_imu(black_box(&imu)),
                    BatchSize::SmallInput,
                )
            });
        }};
    }
    step!(
        "cascade",
        Cascade::new(CascadeParams::default(), n).expect("valid parameters")
    );
    step!(
        "cascade-dense",
        Cascade::new(
            CascadeParams {
                update_path: UpdatePath::Dense,
                ..CascadeParams::default()
            },
            n
        )
        .expect("valid parameters")
    );
    step!(
        "naive-ca",
        NaiveCa::new(NaiveCaParams::default(), n).expect("valid parameters")
    );
    step!(
        "ins-ekf",
        InsEkf::new(InsEkfParams::default(), n).expect("valid parameters")
    );
    step!(
        "es-ins",
        EsIns::new(EsInsParams::default(), n).expect("valid parameters")
    );
    // 3D mechanisation with NHC and ZUPT (a wheeled real log's iteration).
    let sim3 = with_3d(&sim);
    step!(
        "es-ins-3d-wheeled",
        EsIns::new(EsInsParams::default().wheeled(), n).expect("valid parameters"),
        &sim3
    );
    group.finish();
}

fn bench_scenario(c: &mut Criterion) {
    let sc = straight();
    let n = noise();
    let mut group = c.benchmark_group("scenario");
    group.bench_with_input(BenchmarkId::new("cascade", "straight_60s"), &sc, |b, sc| {
        b.iter(|| {
            let sim = simulate(black_box(sc), SEED).expect("valid scenario");
            let mut est = Cascade::new(CascadeParams::default(), n).expect("valid parameters");
            replay(&mut est, &sim)
        })
    });
    group.finish();
    let mut group = c.benchmark_group("simulate");
    group.bench_with_input(BenchmarkId::new("straight_60s", "dt_1ms"), &sc, |b, sc| {
        b.iter(|| simulate(black_box(sc), SEED).expect("valid scenario"))
    });
    group.finish();
}

criterion_group!(benches, bench_iteration, bench_step, bench_scenario);
criterion_main!(benches);
