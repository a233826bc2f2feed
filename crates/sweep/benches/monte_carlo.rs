//! The 1,000-run Monte Carlo of the three thesis scenarios (cascade and
//! `ins-ekf`) through `engine::run_grid`, timed on the wall clock
//! (BENCHMARKS.md). A timed harness, not criterion: one such sweep takes
//! seconds, so it is measured a few times, not sampled hundreds of times.
//!
//! ```text
//! cargo bench -p vdbench-sweep --bench monte_carlo -- [--runs 1000] [--jobs J] [--reps 3]
//! ```
//!
//! Without `--jobs` it runs with 1 and then 2 jobs and prints the speed-up
//! (best of `--reps` each). With `--jobs J` it runs only that and prints the
//! process's peak resident set (VmHWM, Linux), so that separate processes
//! with different `--runs` show whether peak memory grows with the run count.
//! Results are bit-identical for any job count; this checks that too.

// A bench binary: no public API to document.
#![allow(missing_docs)]

mod common;

use std::sync::atomic::AtomicBool;
use std::time::Instant;

use vdbench_sweep::engine::{run_grid, GridResult, Progress};

fn vm_hwm_kib() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    line.split_whitespace().nth(1)?.parse().ok()
}

struct Args {
    runs: usize,
    jobs: Option<usize>,
    reps: usize,
}

fn parse_args() -> Result<Args, String> {
    let mut a = Args {
        runs: 1000,
        jobs: None,
        reps: 3,
    };
    let mut it = std::env::args().skip(1);
    while let Some(flag) = it.next() {
        let mut num = || -> Result<usize, String> {
            it.next()
                .ok_or_else(|| format!("{flag} needs a value"))?
                .parse()
                .map_err(|e| format!("{flag}: {e}"))
        };
        match flag.as_str() {
            "--runs" => a.runs = num()?,
            "--jobs" => a.jobs = Some(num()?),
            "--reps" => a.reps = num()?,
            // Flags cargo passes to every bench binary.
            "--bench" | "--nocapture" => {}
            other => return Err(format!("unknown argument {other:?}")),
        }
    }
    if a.runs == 0 || a.reps == 0 || a.jobs == Some(0) {
        return Err("--runs, --jobs and --reps must be at least 1".into());
    }
    Ok(a)
}

/// Best wall time of `reps` sweeps [s], and the last result.
fn time_sweep(runs: usize, jobs: usize, reps: usize) -> (f64, GridResult) {
    let grid = common::thesis_grid();
    let cancel = AtomicBool::new(false);
    let quiet = |_: Progress| {};
    let mut best = f64::INFINITY;
    let mut last = None;
    for _ in 0..reps {
        let start = Instant::now();
        let r = run_grid(&grid, runs, 1, jobs, None, &cancel, &quiet).unwrap_or_else(|e| {
            eprintln!("monte_carlo: {e}");
            std::process::exit(1)
        });
        best = best.min(start.elapsed().as_secs_f64());
        last = Some(r);
    }
    (best, last.expect("reps >= 1"))
}

/// Whether two results carry the very same metric bits (NaN included, so
/// not `==`).
fn same_bits(a: &GridResult, b: &GridResult) -> bool {
    let bits = |r: &GridResult| -> Vec<u64> {
        r.cells
            .iter()
            .flat_map(|c| &c.runs)
            .flat_map(|run| {
                std::iter::once(run.gnss_rmse_m.to_bits()).chain(
                    run.per_estimator
                        .iter()
                        .flat_map(|(_, m)| m.values().map(f64::to_bits)),
                )
            })
            .collect()
    };
    bits(a) == bits(b)
}

fn main() {
    let args = parse_args().unwrap_or_else(|e| {
        eprintln!("monte_carlo: {e}");
        std::process::exit(2)
    });
    let total = 3 * args.runs;
    match args.jobs {
        Some(jobs) => {
            let (wall, _) = time_sweep(args.runs, jobs, args.reps);
            let hwm = vm_hwm_kib().map_or("n/a".to_string(), |k| format!("{k} KiB"));
            println!(
                "monte_carlo: 3 scenarios x {} runs = {total} runs, jobs={jobs}: best wall {wall:.2} s \
                 ({:.2} ms/run), VmHWM {hwm}",
                args.runs,
                wall * 1e3 / total as f64
            );
        }
        None => {
            let (w1, r1) = time_sweep(args.runs, 1, args.reps);
            let (w2, r2) = time_sweep(args.runs, 2, args.reps);
            println!(
                "monte_carlo: 3 scenarios x {} runs = {total} runs: jobs=1 {w1:.2} s, jobs=2 {w2:.2} s, \
                 speed-up {:.2}x, identical results: {}",
                args.runs,
                w1 / w2,
                same_bits(&r1, &r2)
            );
        }
    }
}
