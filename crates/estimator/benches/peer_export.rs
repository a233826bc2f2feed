//! The Rust side of the FilterPy peer comparison (`benches/peer/run.sh`).
//!
//! Simulates one seeded scenario, writes its sensor streams to CSV so the
//! Python peer (`benches/peer/cascade_filterpy.py`) consumes the very same
//! numbers, writes the cascade's estimates for the equality check, and times
//! the cascade on the same stream (median over `--reps` replays, per
//! iteration).
//!
//! ```text
//! cargo bench -p vdbench-estimator --bench peer_export -- \
//!     [--out DIR] [--scenario straight|circle] [--seed N] [--reps R]
//! ```
//!
//! Without `--out` nothing is written (so `cargo bench --workspace` only
//! prints the timing). Floats are written with Rust's shortest round-trip
//! formatting: Python's `float()` parses back the identical bits.

// A bench binary: no public API to document.
#![allow(missing_docs)]

use std::fmt::Write as _;
use std::path::PathBuf;
use std::time::Instant;

use vdbench_estimator::cascade::{Cascade, CascadeParams};
use vdbench_estimator::driver::run_streams;
use vdbench_estimator::{Estimate, SensorNoise};
use vdbench_sim::{simulate, ForcingSegment, SimOutput, SimScenario};

struct Args {
    out: Option<PathBuf>,
    scenario: String,
    seed: u64,
    reps: usize,
}

fn parse_args() -> Result<Args, String> {
    let mut a = Args {
        out: None,
        scenario: "straight".into(),
        seed: 1,
        reps: 300,
    };
    let mut it = std::env::args().skip(1);
    while let Some(flag) = it.next() {
        let mut value = || it.next().ok_or_else(|| format!("{flag} needs a value"));
        match flag.as_str() {
            "--out" => a.out = Some(PathBuf::from(value()?)),
            "--scenario" => a.scenario = value()?,
            "--seed" => a.seed = value()?.parse().map_err(|e| format!("--seed: {e}"))?,
            "--reps" => a.reps = value()?.parse().map_err(|e| format!("--reps: {e}"))?,
            // Flags cargo passes to every bench binary.
            "--bench" | "--nocapture" => {}
            other => return Err(format!("unknown argument {other:?}")),
        }
    }
    if a.reps == 0 {
        return Err("--reps must be at least 1".into());
    }
    Ok(a)
}

fn scenario(name: &str) -> Result<SimScenario, String> {
    let mz_nm = match name {
        "straight" => 0.0,
        "circle" => 1.0,
        other => return Err(format!("unknown scenario {other:?} (straight or circle)")),
    };
    Ok(SimScenario {
        forcing: vec![ForcingSegment {
            t_start_s: 0.0,
            t_end_s: 60.0,
            fx_n: 20.0,
            fy_n: 0.0,
            mz_nm,
        }],
        ..SimScenario::default()
    })
}

fn estimates(sim: &SimOutput, noise: SensorNoise) -> Vec<Estimate> {
    let mut est = Cascade::new(CascadeParams::default(), noise);
    let mut out = Vec::with_capacity(sim.imu.len());
    run_streams(&mut est, &sim.gnss, &sim.imu, &mut |e| out.push(*e)).expect("ordered streams");
    out
}

fn write_csvs(dir: &std::path::Path, sim: &SimOutput, est: &[Estimate]) -> std::io::Result<()> {
    std::fs::create_dir_all(dir)?;
    let mut s = String::from("t_s,x_m,y_m\n");
    for f in &sim.gnss {
        let _ = writeln!(s, "{},{},{}", f.t_s, f.x_m, f.y_m);
    }
    std::fs::write(dir.join("gnss.csv"), s)?;
    let mut s = String::from("t_s,psi_rad,r_radps,ax_mps2,ay_mps2\n");
    for m in &sim.imu {
        let _ = writeln!(
            s,
            "{},{},{},{},{}",
            m.t_s, m.psi_rad, m.r_radps, m.ax_mps2, m.ay_mps2
        );
    }
    std::fs::write(dir.join("imu.csv"), s)?;
    // Body state and variances (9 + 9), hybrid position and its variances.
    let mut s = String::from("t_s");
    for n in ["x_r", "y_r", "psi", "u", "v", "r", "a_x", "a_y", "alpha"] {
        let _ = write!(s, ",b_{n}");
    }
    for n in ["x_r", "y_r", "psi", "u", "v", "r", "a_x", "a_y", "alpha"] {
        let _ = write!(s, ",bvar_{n}");
    }
    s.push_str(",h_x_m,h_y_m,hvar_x,hvar_y,z_vx,z_vy\n");
    for e in est {
        let Some(d) = e.cascade else { continue };
        let _ = write!(s, "{}", e.t_s);
        for v in d.body_state.iter().chain(d.body_var.iter()) {
            let _ = write!(s, ",{v}");
        }
        let _ = writeln!(
            s,
            ",{},{},{},{},{},{}",
            e.x_m, e.y_m, e.pos_cov[0][0], e.pos_cov[1][1], d.z_v_mps[0], d.z_v_mps[1]
        );
    }
    std::fs::write(dir.join("rust_estimates.csv"), s)
}

fn main() {
    let args = match parse_args() {
        Ok(a) => a,
        Err(e) => {
            eprintln!("peer_export: {e}");
            std::process::exit(2);
        }
    };
    let sc = match scenario(&args.scenario) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("peer_export: {e}");
            std::process::exit(2);
        }
    };
    let sim = simulate(&sc, args.seed).expect("valid scenario");
    let noise = SensorNoise::default();
    let est = estimates(&sim, noise);
    if let Some(dir) = &args.out {
        if let Err(e) = write_csvs(dir, &sim, &est) {
            eprintln!("peer_export: writing {}: {e}", dir.display());
            std::process::exit(1);
        }
    }
    // Timing: the whole stream through the driver, fresh cascade each replay.
    let iterations = sim.imu.len() as f64;
    let mut per_iter_ns: Vec<f64> = (0..args.reps)
        .map(|_| {
            let start = Instant::now();
            let mut est = Cascade::new(CascadeParams::default(), noise);
            let mut acc = 0.0;
            run_streams(&mut est, &sim.gnss, &sim.imu, &mut |e| acc += e.x_m).expect("ordered");
            std::hint::black_box(acc);
            start.elapsed().as_secs_f64() * 1e9 / iterations
        })
        .collect();
    per_iter_ns.sort_by(f64::total_cmp);
    let median = per_iter_ns[per_iter_ns.len() / 2];
    println!(
        "rust cascade: scenario={} seed={} iterations={} reps={} median_ns_per_iteration={median:.1} min={:.1}",
        args.scenario,
        args.seed,
        sim.imu.len(),
        args.reps,
        per_iter_ns[0]
    );
}
