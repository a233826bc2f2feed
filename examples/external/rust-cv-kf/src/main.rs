//! An external estimator in Rust: reads vdbench's protocol (version 1,
//! docs/PROTOCOL.md) on stdin and answers one estimate row per IMU line on
//! stdout, with the constant-velocity KF of `examples/custom-estimator`.
//!
//! ```toml
//! [estimators.external.rust-cv-kf]
//! command = ["target/debug/rust-cv-kf"]
//! ```

use std::io::{BufRead, BufWriter, Write};
use vdbench_estimator::{Estimator, SensorNoise};
use vdbench_example_custom::{CvKf, DEFAULT_Q_ACCEL_M2PS3};
use vdbench_types::{GnssFix, ImuSample};

const COLUMNS: &str = "t_s,x_m,y_m,psi_rad,u_mps,v_mps,r_radps,var_x_m2,var_y_m2,cov_xy_m2,\
var_psi_rad2,var_u_m2ps2,var_v_m2ps2,cov_uv_m2ps2,var_r_rad2ps2";

fn num(field: Option<&str>, line: usize) -> Result<f64, String> {
    let f = field.ok_or_else(|| format!("input line {line}: a field is missing"))?;
    f.parse()
        .map_err(|_| format!("input line {line}: `{f}` is not a number"))
}

fn run() -> Result<(), String> {
    let stdin = std::io::stdin().lock();
    let mut out = BufWriter::new(std::io::stdout().lock());
    let mut lines = stdin.lines().enumerate();
    let mut noise = SensorNoise::default();
    let mut next = || -> Result<Option<(usize, String)>, String> {
        match lines.next() {
            None => Ok(None),
            Some((i, l)) => l.map(|l| Some((i + 1, l))).map_err(|e| e.to_string()),
        }
    };
    match next()? {
        Some((_, l)) if l == "vdbench-protocol 1" => {}
        other => return Err(format!("expected `vdbench-protocol 1`, got {other:?}")),
    }
    loop {
        let Some((n, line)) = next()? else {
            return Err("input ended inside the header".into());
        };
        if line == "end_header" {
            break;
        }
        let (key, value) = line.split_once('=').unwrap_or((&line, ""));
        let v = || num(Some(value), n);
        match key {
            "gnss_sigma_m" => noise.gnss_sigma_m = v()?,
            "gnss_rate_hz" => noise.gnss_rate_hz = v()?,
            "heading_sigma_rad" => noise.heading_sigma_rad = v()?,
            "gyro_sigma_radps" => noise.gyro_sigma_radps = v()?,
            "accel_sigma_mps2" => noise.accel_sigma_mps2 = v()?,
            "imu_rate_hz" => noise.imu_rate_hz = v()?,
            _ => {} // scenario, seed, column layouts: not needed here
        }
    }
    let mut kf = CvKf::new(DEFAULT_Q_ACCEL_M2PS3, &noise);
    let w = |out: &mut BufWriter<_>, s: &str| writeln!(out, "{s}").map_err(|e| e.to_string());
    w(&mut out, COLUMNS)?;
    while let Some((n, line)) = next()? {
        let mut f = line.split(',');
        match f.next() {
            Some("g") => {
                let t = num(f.next(), n)?;
                let (x, y) = (num(f.next(), n)?, num(f.next(), n)?);
                kf.on_gnss(&GnssFix::position(t, x, y));
            }
            Some("i") => {
                let imu = ImuSample {
                    t_s: num(f.next(), n)?,
                    psi_rad: num(f.next(), n)?,
                    r_radps: num(f.next(), n)?,
                    ax_mps2: num(f.next(), n)?,
                    ay_mps2: num(f.next(), n)?,
                    imu3d: None,
                };
                let row = match kf.on_imu(&imu) {
                    None => format!("{:?}", imu.t_s),
                    Some(e) => format!(
                        "{:?},{:?},{:?},{:?},{:?},{:?},{:?},{:?},{:?},{:?},{:?},{:?},{:?},{:?},{:?}",
                        e.t_s,
                        e.x_m,
                        e.y_m,
                        e.psi_rad,
                        e.u_mps,
                        e.v_mps,
                        e.r_radps,
                        e.pos_cov[0][0],
                        e.pos_cov[1][1],
                        e.pos_cov[0][1],
                        e.psi_var,
                        e.vel_cov[0][0],
                        e.vel_cov[1][1],
                        e.vel_cov[0][1],
                        e.r_var
                    ),
                };
                w(&mut out, &row)?;
            }
            _ => return Err(format!("input line {n}: unknown line {line:?}")),
        }
    }
    out.flush().map_err(|e| e.to_string())
}

fn main() -> std::process::ExitCode {
    match run() {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("rust-cv-kf: {e}");
            std::process::ExitCode::FAILURE
        }
    }
}
