//! The Rust side of the FilterPy peer comparison (`benches/peer/run.sh`).
//!
//! Simulates one seeded scenario, writes its sensor streams to CSV so the
//! Python peer (`benches/peer/cascade_filterpy.py`) consumes the very same
//! numbers, writes the cascade's estimates for the equality check, and times
//! the cascade on the same stream (median over `--reps` replays, per
//! iteration), once on its default `Structured` path and once on the `Dense`
//! path (the same algorithm on full matrices, as FilterPy computes it). `params.txt` lists the cascade's defaults (the peer reads
//! them instead of repeating them, so it follows a change of the defaults).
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

use vdbench_estimator::cascade::{
    BodyProcessNoise, Cascade, CascadeParams, InitialSigma, UpdatePath,
};
use vdbench_estimator::driver::{run_streams, run_streams_diagnosed};
use vdbench_estimator::gain::GainProfile;
use vdbench_estimator::{SensorNoise, Trace};
use vdbench_sim::presets::{circle, straight};
use vdbench_sim::{simulate, SimOutput, SimScenario};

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
    match name {
        "straight" => Ok(straight()),
        "circle" => Ok(circle()),
        other => Err(format!("unknown scenario {other:?} (straight or circle)")),
    }
}

fn estimates(sim: &SimOutput, noise: SensorNoise) -> Trace {
    let mut est = Cascade::new(CascadeParams::default(), noise).expect("valid parameters");
    let mut out = Trace::default();
    run_streams_diagnosed(&mut est, &sim.gnss, &sim.imu, &mut |e, d| out.push(e, d))
        .expect("ordered streams");
    out
}

/// The parameters the peer must use, as `key=value` lines: numbers resolved
/// (P0 σ from the sensors where the default says so), enum variants as their
/// `Debug` text so the peer can refuse variants it does not implement.
fn params_text(p: &CascadeParams, nz: &SensorNoise) -> String {
    let mut s = String::new();
    let mut kv = |k: &str, v: String| {
        let _ = writeln!(s, "{k}={v}");
    };
    kv("gnss_sigma_m", nz.gnss_sigma_m.to_string());
    kv("gnss_rate_hz", nz.gnss_rate_hz.to_string());
    kv("heading_sigma_rad", nz.heading_sigma_rad.to_string());
    kv("gyro_sigma_radps", nz.gyro_sigma_radps.to_string());
    kv("accel_sigma_mps2", nz.accel_sigma_mps2.to_string());
    kv("imu_rate_hz", nz.imu_rate_hz.to_string());
    let gain = |kv: &mut dyn FnMut(&str, String), name: &str, g: &GainProfile| {
        kv(&format!("{name}.kind"), format!("{:?}", g.kind));
        kv(&format!("{name}.g_max"), g.g_max.to_string());
        kv(&format!("{name}.c_smooth"), g.c_smooth.to_string());
        kv(&format!("{name}.c_scale"), g.c_scale.to_string());
        kv(&format!("{name}.c_half"), g.c_half.to_string());
    };
    gain(&mut kv, "gnss_gain", &p.gnss_gain);
    gain(&mut kv, "imu_gain", &p.imu_gain);
    kv("n", p.n.to_string());
    kv("beta", p.beta.get().to_string());
    kv("psi_ref", format!("{:?}", p.psi_ref));
    kv("trapezoid_frame", format!("{:?}", p.trapezoid_frame));
    kv("combination", format!("{:?}", p.combination));
    kv("body_model", format!("{:?}", p.body_model));
    kv("body_frame", format!("{:?}", p.body_frame));
    kv("velocity_gain", format!("{:?}", p.velocity_gain));
    kv(
        "hybrid_twist_variance",
        format!("{:?}", p.hybrid_twist_variance),
    );
    kv("hybrid_model", format!("{:?}", p.hybrid_model));
    kv("rate", format!("{:?}", p.rate));
    let join = |v: &[f64]| v.iter().map(f64::to_string).collect::<Vec<_>>().join(",");
    if let BodyProcessNoise::WhiteJerk { jerk_psd } = p.body_q {
        kv("body_q.white_jerk_psd", join(&jerk_psd));
    } else if let BodyProcessNoise::Diagonal { density } = p.body_q {
        kv("body_q.diagonal_density", join(&density));
    } else {
        kv("body_q", format!("{:?}", p.body_q));
    }
    kv("hybrid_q.density", join(&p.hybrid_q.density));
    let resolve = |s: InitialSigma, sensor: f64| match s {
        InitialSigma::FromSensor => sensor,
        InitialSigma::Value(v) => v,
    };
    let p0 = &p.p0;
    for (k, v) in [
        (
            "p0.position_sigma_m",
            resolve(p0.position_sigma_m, nz.gnss_sigma_m),
        ),
        (
            "p0.heading_sigma_rad",
            resolve(p0.heading_sigma_rad, nz.heading_sigma_rad),
        ),
        ("p0.velocity_sigma_mps", p0.velocity_sigma_mps),
        (
            "p0.yaw_rate_sigma_radps",
            resolve(p0.yaw_rate_sigma_radps, nz.gyro_sigma_radps),
        ),
        (
            "p0.accel_sigma_mps2",
            resolve(p0.accel_sigma_mps2, nz.accel_sigma_mps2),
        ),
        ("p0.yaw_accel_sigma_radps2", p0.yaw_accel_sigma_radps2),
    ] {
        kv(k, v.to_string());
    }
    s
}

fn write_csvs(dir: &std::path::Path, sim: &SimOutput, est: &Trace) -> std::io::Result<()> {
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
    for prefix in ["b", "bvar"] {
        for n in ["x_r", "y_r", "psi", "u", "v", "r", "a_x", "a_y", "alpha"] {
            let _ = write!(s, ",{prefix}_{n}");
        }
    }
    s.push_str(",h_x_m,h_y_m,hvar_x,hvar_y,z_vx,z_vy\n");
    for (e, d) in est.diagnosed() {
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
    std::fs::write(dir.join("rust_estimates.csv"), s)?;
    std::fs::write(
        dir.join("params.txt"),
        params_text(&CascadeParams::default(), &SensorNoise::default()),
    )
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
    // Timing: the whole stream through the driver, fresh cascade each replay;
    // the default (`Structured`) path, then the same algorithm on the dense
    // matrices FilterPy uses (`Dense`), so both ratios can be formed.
    for (label, update_path) in [
        ("rust cascade", UpdatePath::Structured),
        ("rust cascade-dense", UpdatePath::Dense),
    ] {
        let params = CascadeParams {
            update_path,
            ..CascadeParams::default()
        };
        let (median, min) = time_ns_per_iteration(&sim, &params, noise, args.reps);
        println!(
            "{label}: scenario={} seed={} iterations={} reps={} median_ns_per_iteration={median:.1} min={min:.1}",
            args.scenario,
            args.seed,
            sim.imu.len(),
            args.reps,
        );
    }
}

/// Median and minimum ns per iteration over `reps` replays of the whole
/// stream through the driver, a fresh cascade each replay.
fn time_ns_per_iteration(
    sim: &SimOutput,
    params: &CascadeParams,
    noise: SensorNoise,
    reps: usize,
) -> (f64, f64) {
    let iterations = sim.imu.len() as f64;
    let mut per_iter_ns: Vec<f64> = (0..reps)
        .map(|_| {
            let start = Instant::now();
            let mut est = Cascade::new(params.clone(), noise).expect("valid parameters");
            let mut acc = 0.0;
            run_streams(&mut est, &sim.gnss, &sim.imu, &mut |e| acc += e.x_m).expect("ordered");
            std::hint::black_box(acc);
            start.elapsed().as_secs_f64() * 1e9 / iterations
        })
        .collect();
    per_iter_ns.sort_by(f64::total_cmp);
    (per_iter_ns[per_iter_ns.len() / 2], per_iter_ns[0])
}
