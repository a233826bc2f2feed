//! The workload `benches/profile/callgrind.sh` profiles: one seeded 60 s
//! straight stream (the `estimators` bench's `straight_60s`, seed 1), then the
//! default cascade replayed over it `--reps` times. It prints the number of
//! `Cascade::on_imu` calls, so the script can divide callgrind's instruction
//! counts by the iteration count instead of assuming it.
//!
//! ```text
//! cargo run --release -p vdbench-estimator --example profile_cascade -- [--reps 50]
//! ```

// An example binary: no public API to document.
#![allow(missing_docs)]

use std::hint::black_box;

use vdbench_estimator::cascade::{Cascade, CascadeParams};
use vdbench_estimator::driver::run_streams;
use vdbench_estimator::SensorNoise;
use vdbench_sim::{simulate, SimScenario};

fn reps_from_args() -> Result<usize, String> {
    let mut args = std::env::args().skip(1);
    let mut reps = 50;
    while let Some(a) = args.next() {
        match a.as_str() {
            "--reps" => {
                reps = args
                    .next()
                    .ok_or("--reps needs a value")?
                    .parse()
                    .map_err(|e| format!("--reps: {e}"))?;
            }
            other => return Err(format!("unknown argument {other:?} (only --reps N)")),
        }
    }
    if reps == 0 {
        return Err("--reps must be at least 1".into());
    }
    Ok(reps)
}

fn main() {
    let reps = match reps_from_args() {
        Ok(r) => r,
        Err(e) => {
            eprintln!("profile_cascade: {e}");
            std::process::exit(2);
        }
    };
    // The straight scenario (Fx = 20 N for 60 s), as the benches use it.
    let scenario = SimScenario::default();
    let sim = match simulate(&scenario, 1) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("profile_cascade: simulating: {e}");
            std::process::exit(1);
        }
    };
    let mut iterations = 0usize;
    let mut checksum = 0.0;
    for _ in 0..reps {
        let mut cascade = Cascade::new(CascadeParams::default(), SensorNoise::default())
            .expect("the default parameters are valid");
        if let Err(e) = run_streams(&mut cascade, &sim.gnss, &sim.imu, &mut |e| {
            iterations += 1;
            checksum += black_box(e.x_m);
        }) {
            eprintln!("profile_cascade: {e}");
            std::process::exit(1);
        }
    }
    println!("profile_cascade: reps={reps} imu_samples={} iterations={iterations} checksum={checksum:.6}", sim.imu.len());
}
