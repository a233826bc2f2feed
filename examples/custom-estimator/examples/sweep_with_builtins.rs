//! Runs the user's [`CvKf`] through vdbench's Monte Carlo engine next to
//! the built-in cascade and ins-ekf, on the thesis straight scenario, and
//! prints each estimator's mean position and velocity RMSE.
//!
//! `cargo run -p vdbench-example-custom --example sweep_with_builtins -- [RUNS]`

use std::sync::atomic::AtomicBool;
use vdbench_estimator::{CustomEstimator, EstimatorConfig};
use vdbench_example_custom::{CvKfFactory, DEFAULT_Q_ACCEL_M2PS3};
use vdbench_sweep::{run_grid, Cell, Grid, MetricsConfig, RunSpec};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let runs: usize = match std::env::args().nth(1) {
        Some(a) => a.parse()?,
        None => 20,
    };
    let estimators = vec![
        EstimatorConfig::Cascade(Default::default()),
        EstimatorConfig::InsEkf(Default::default()),
        EstimatorConfig::Custom(CustomEstimator::new(
            "cv-kf",
            CvKfFactory {
                q_accel_m2ps3: DEFAULT_Q_ACCEL_M2PS3,
            },
        )),
    ];
    let spec = RunSpec::matched(
        vdbench_sim::presets::straight(),
        estimators,
        MetricsConfig::default(),
    );
    let grid = Grid {
        cells: vec![Cell {
            params: vec![],
            spec,
        }],
    };
    let jobs = std::thread::available_parallelism().map_or(1, |n| n.get());
    let result = run_grid(&grid, runs, 1, jobs, None, &AtomicBool::new(false), &|_| {})?;
    let cell = &result.cells[0];
    println!("straight, {runs} runs (seeds 1..={runs}), {jobs} jobs: mean over runs");
    println!("{:<10} {:>10} {:>12}", "estimator", "pos m", "vel m/s");
    for (i, (name, _)) in cell.runs[0].per_estimator.iter().enumerate() {
        let mean = |f: fn(&vdbench_sweep::Metrics) -> f64| {
            cell.runs
                .iter()
                .map(|r| f(&r.per_estimator[i].1))
                .sum::<f64>()
                / runs as f64
        };
        println!(
            "{name:<10} {:>10.3} {:>12.3}",
            mean(|m| m.pos_rmse_m),
            mean(|m| m.vel_rmse_mps)
        );
    }
    Ok(())
}
