//! Per-replay medians of every estimator on the seeded 60 s streams, the
//! simulator alone and one full scenario (BENCHMARKS.md).
//!
//! Criterion's samples each span many replays, so on a shared machine every
//! sample absorbs its share of preemption. This harness times each replay of
//! the whole stream on its own and reports the median and minimum over
//! `--reps` replays: a replay that was preempted is an outlier that the median
//! ignores. Seeded inputs as in the `estimators` bench.
//!
//! ```text
//! cargo bench -p vdbench-estimator --bench replay_median -- [--reps 200]
//! ```

// A bench binary: no public API to document.
#![allow(missing_docs)]

use std::time::Instant;

use vdbench_estimator::cascade::{Cascade, CascadeParams, UpdatePath};
use vdbench_estimator::driver::run_streams;
use vdbench_estimator::es_ins::{EsIns, EsInsParams};
use vdbench_estimator::ins_ekf::{InsEkf, InsEkfParams, InsRts};
use vdbench_estimator::naive_ca::{NaiveCa, NaiveCaParams};
use vdbench_estimator::{Estimate, Estimator, SensorNoise};
use vdbench_sim::presets::{circle, straight};
use vdbench_sim::{simulate, SimOutput};

/// Median and minimum of `reps` timings of `f` [ns].
fn time_reps(reps: usize, mut f: impl FnMut() -> f64) -> (f64, f64) {
    let mut t: Vec<f64> = (0..reps)
        .map(|_| {
            let start = Instant::now();
            std::hint::black_box(f());
            start.elapsed().as_secs_f64() * 1e9
        })
        .collect();
    t.sort_by(f64::total_cmp);
    (t[t.len() / 2], t[0])
}

fn replay(est: &mut dyn Estimator, sim: &SimOutput) -> f64 {
    let mut acc = 0.0;
    let mut sink = |e: &Estimate| acc += e.x_m + e.u_mps;
    run_streams(est, &sim.gnss, &sim.imu, &mut sink).expect("simulator streams are ordered");
    acc
}

fn parse_reps() -> Result<usize, String> {
    let mut reps = 200;
    let mut it = std::env::args().skip(1);
    while let Some(flag) = it.next() {
        match flag.as_str() {
            "--reps" => {
                reps = it
                    .next()
                    .ok_or("--reps needs a value")?
                    .parse()
                    .map_err(|e| format!("--reps: {e}"))?
            }
            // Flags cargo passes to every bench binary.
            "--bench" | "--nocapture" => {}
            other => return Err(format!("unknown argument {other:?}")),
        }
    }
    if reps == 0 {
        return Err("--reps must be at least 1".into());
    }
    Ok(reps)
}

fn main() {
    let reps = parse_reps().unwrap_or_else(|e| {
        eprintln!("replay_median: {e}");
        std::process::exit(2)
    });
    let n = SensorNoise::default();
    let dense = CascadeParams {
        update_path: UpdatePath::Dense,
        ..CascadeParams::default()
    };
    type Make = Box<dyn Fn() -> Box<dyn Estimator>>;
    let estimators: Vec<(&str, Make)> = vec![
        (
            "cascade",
            Box::new(move || {
                Box::new(Cascade::new(CascadeParams::default(), n).expect("valid parameters"))
            }),
        ),
        (
            "cascade-dense",
            Box::new(move || Box::new(Cascade::new(dense.clone(), n).expect("valid parameters"))),
        ),
        (
            "naive-ca",
            Box::new(move || {
                Box::new(NaiveCa::new(NaiveCaParams::default(), n).expect("valid parameters"))
            }),
        ),
        (
            "ins-ekf",
            Box::new(move || {
                Box::new(InsEkf::new(InsEkfParams::default(), n).expect("valid parameters"))
            }),
        ),
        (
            "ins-rts",
            Box::new(move || {
                Box::new(InsRts::new(InsEkfParams::default(), n).expect("valid parameters"))
            }),
        ),
        (
            "es-ins",
            Box::new(move || {
                Box::new(EsIns::new(EsInsParams::default(), n).expect("valid parameters"))
            }),
        ),
    ];
    println!("| bench | median | min |");
    println!("|---|---|---|");
    let straight = straight();
    for (scenario, sc) in [("straight_60s", straight.clone()), ("circle_60s", circle())] {
        let sim = simulate(&sc, 1).expect("valid scenario");
        let iters = sim.imu.len() as f64;
        for (name, make) in &estimators {
            let (med, min) = time_reps(reps, || replay(make().as_mut(), &sim));
            println!(
                "| iteration/{name}/{scenario} | {:.0} ns/iteration ({:.0} µs/replay) | {:.0} ns/iteration |",
                med / iters,
                med / 1e3,
                min / iters
            );
        }
    }
    let (sim_med, sim_min) = time_reps(reps, || {
        simulate(&straight, 1).map_or(0.0, |s| s.imu.len() as f64)
    });
    let (all_med, all_min) = time_reps(reps, || {
        let sim = simulate(&straight, 1).expect("valid scenario");
        replay(
            &mut Cascade::new(CascadeParams::default(), n).expect("valid parameters"),
            &sim,
        )
    });
    println!(
        "| simulate/straight_60s/dt_1ms | {:.3} ms | {:.3} ms |",
        sim_med / 1e6,
        sim_min / 1e6
    );
    println!(
        "| scenario/cascade/straight_60s | {:.3} ms | {:.3} ms |",
        all_med / 1e6,
        all_min / 1e6
    );
}
