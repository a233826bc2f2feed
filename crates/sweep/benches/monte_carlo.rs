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
//! Results are bit-identical for any job count; this checks that too. The
//! process's CPU time and the load average are printed beside the wall
//! times: on a shared machine a wall speed-up needs two idle cores.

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

/// CPU time (user + system) of this process so far [s], from /proc/self/stat
/// (Linux; clock ticks assumed 100 Hz, the Linux default `USER_HZ`).
fn cpu_time_s() -> Option<f64> {
    let stat = std::fs::read_to_string("/proc/self/stat").ok()?;
    // Fields after the parenthesised command name; utime and stime are 14 and 15.
    let rest = &stat[stat.rfind(')')? + 2..];
    let f: Vec<&str> = rest.split_whitespace().collect();
    let ticks = f.get(11)?.parse::<f64>().ok()? + f.get(12)?.parse::<f64>().ok()?;
    Some(ticks / 100.0)
}

/// The 1-minute load average, to judge how busy the (shared) machine was.
fn load_average() -> String {
    std::fs::read_to_string("/proc/loadavg")
        .ok()
        .and_then(|s| s.split_whitespace().next().map(str::to_string))
        .unwrap_or_else(|| "n/a".into())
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

/// Best wall time of `reps` sweeps [s], the CPU time of that sweep [s] and
/// the last result.
fn time_sweep(runs: usize, jobs: usize, reps: usize) -> (f64, f64, GridResult) {
    let grid = common::thesis_grid();
    let cancel = AtomicBool::new(false);
    let quiet = |_: Progress| {};
    let (mut best, mut best_cpu) = (f64::INFINITY, f64::NAN);
    let mut last = None;
    for _ in 0..reps {
        let cpu0 = cpu_time_s().unwrap_or(f64::NAN);
        let start = Instant::now();
        let r = run_grid(&grid, runs, 1, jobs, None, &cancel, &quiet).unwrap_or_else(|e| {
            eprintln!("monte_carlo: {e}");
            std::process::exit(1)
        });
        let wall = start.elapsed().as_secs_f64();
        if wall < best {
            best = wall;
            best_cpu = cpu_time_s().unwrap_or(f64::NAN) - cpu0;
        }
        last = Some(r);
    }
    (best, best_cpu, last.expect("reps >= 1"))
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
            let (wall, cpu, _) = time_sweep(args.runs, jobs, args.reps);
            let hwm = vm_hwm_kib().map_or("n/a".to_string(), |k| format!("{k} KiB"));
            println!(
                "monte_carlo: 3 scenarios x {} runs = {total} runs, jobs={jobs}: best wall {wall:.2} s \
                 ({:.2} ms/run, cpu {cpu:.2} s), VmHWM {hwm}, load average {}",
                args.runs,
                wall * 1e3 / total as f64,
                load_average()
            );
        }
        None => {
            let load0 = load_average();
            let (w1, c1, r1) = time_sweep(args.runs, 1, args.reps);
            let (w2, c2, r2) = time_sweep(args.runs, 2, args.reps);
            // A wall speed-up needs two idle cores: cpu/wall says how many
            // cores the sweep really had; cpu(1)/cpu(2) is the engine's own
            // parallel efficiency (1 = a second job adds no work).
            println!(
                "monte_carlo: 3 scenarios x {} runs = {total} runs: jobs=1 wall {w1:.2} s \
                 (cpu {c1:.2} s, {:.2} cores), jobs=2 wall {w2:.2} s (cpu {c2:.2} s, {:.2} cores), \
                 wall speed-up {:.2}x, cpu(1)/cpu(2) {:.2}, identical results: {}, \
                 load average {load0} -> {}",
                args.runs,
                c1 / w1,
                c2 / w2,
                w1 / w2,
                c1 / c2,
                same_bits(&r1, &r2),
                load_average()
            );
        }
    }
}
