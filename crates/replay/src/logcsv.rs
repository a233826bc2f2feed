//! The documented CSV log format (`gnss.csv`, `imu.csv`, optional
//! `reference.csv`; see the crate README). Columns are found by name.

use std::path::Path;

use crate::geodesy::Geodetic;
use crate::records::{FixQuality, Position, PositionRecord, RawImuSample};
use crate::table::{check_time_order, Table};
use crate::ReplayError;

/// Reads `gnss.csv` or `reference.csv`: `t_s`, then `lat_deg,lon_deg[,height_m]`
/// or `x_m,y_m`; optional `sigma_m`, `fix_quality`, `ve_mps`, `vn_mps`,
/// `vu_mps`, `psi_rad`.
pub fn read_positions(path: &Path) -> Result<Vec<PositionRecord>, ReplayError> {
    positions_from_table(&Table::read(path)?)
}

/// Parses position CSV text (see [`read_positions`]); `path` names it in errors.
pub fn parse_positions(path: &Path, bytes: &[u8]) -> Result<Vec<PositionRecord>, ReplayError> {
    positions_from_table(&Table::parse(path, bytes)?)
}

enum Layout {
    Geodetic(usize, usize, Option<usize>),
    Local(usize, usize),
}

fn positions_from_table(t: &Table) -> Result<Vec<PositionRecord>, ReplayError> {
    let t_col = t.require("t_s")?;
    let layout = if t.has_all(&["lat_deg", "lon_deg"]) {
        Layout::Geodetic(
            t.require("lat_deg")?,
            t.require("lon_deg")?,
            t.col("height_m"),
        )
    } else if t.has_all(&["x_m", "y_m"]) {
        Layout::Local(t.require("x_m")?, t.require("y_m")?)
    } else {
        return Err(t.missing("lat_deg,lon_deg | x_m,y_m"));
    };
    let (sigma, quality) = (t.col("sigma_m"), t.col("fix_quality"));
    let vel = [t.col("ve_mps"), t.col("vn_mps"), t.col("vu_mps")];
    let psi = t.col("psi_rad");
    let mut out = Vec::with_capacity(t.len());
    let mut prev = f64::NAN;
    for row in 0..t.len() {
        let t_s = t.num(row, t_col)?;
        check_time_order(&t.file, t.line(row), t_s, prev)?;
        prev = t_s;
        let position = match layout {
            Layout::Geodetic(la, lo, h) => {
                let height_m = match h {
                    Some(c) => t.num(row, c)?,
                    None => 0.0,
                };
                let lat = t.num(row, la)?;
                let lon = t.num(row, lo)?;
                for (v, col, max, allowed) in [
                    (lat, "lat_deg", 90.0, "a latitude in [−90, 90]°"),
                    (lon, "lon_deg", 360.0, "a longitude in [−360, 360]°"),
                ] {
                    if v.abs() > max {
                        return Err(ReplayError::InvalidValue {
                            file: t.file.clone(),
                            line: t.line(row),
                            column: col.into(),
                            value: v,
                            allowed,
                        });
                    }
                }
                Position::Geodetic(Geodetic::from_degrees(lat, lon, height_m))
            }
            Layout::Local(x, y) => Position::Local {
                x_m: t.num(row, x)?,
                y_m: t.num(row, y)?,
            },
        };
        let q = t.opt_num(row, quality)?;
        let quality = if q.is_nan() {
            None
        } else if q.fract() == 0.0 && (0.0..=255.0).contains(&q) {
            Some(FixQuality::from_code(q as u8))
        } else {
            return Err(ReplayError::InvalidValue {
                file: t.file.clone(),
                line: t.line(row),
                column: "fix_quality".into(),
                value: q,
                allowed: "an integer 0..=255 (RTKLIB Q: 1 fix, 2 float, … 5 single)",
            });
        };
        out.push(PositionRecord {
            t_s,
            position,
            sigma_m: t.opt_num(row, sigma)?,
            quality,
            vel_enu_mps: [
                t.opt_num(row, vel[0])?,
                t.opt_num(row, vel[1])?,
                t.opt_num(row, vel[2])?,
            ],
            psi_rad: t.opt_num(row, psi)?,
        });
    }
    Ok(out)
}

/// Reads `imu.csv`: `t_s, ax_mps2, ay_mps2[, az_mps2]`, then
/// `gx_radps, gy_radps, gz_radps` or just `r_radps`; optional `psi_rad`.
pub fn read_imu(path: &Path) -> Result<Vec<RawImuSample>, ReplayError> {
    imu_from_table(&Table::read(path)?)
}

/// Parses IMU CSV text (see [`read_imu`]); `path` names it in errors.
pub fn parse_imu(path: &Path, bytes: &[u8]) -> Result<Vec<RawImuSample>, ReplayError> {
    imu_from_table(&Table::parse(path, bytes)?)
}

fn imu_from_table(t: &Table) -> Result<Vec<RawImuSample>, ReplayError> {
    let t_col = t.require("t_s")?;
    let ax = t.require("ax_mps2")?;
    let ay = t.require("ay_mps2")?;
    let az = t.col("az_mps2");
    let gyro = if t.has_all(&["gx_radps", "gy_radps", "gz_radps"]) {
        [
            t.col("gx_radps"),
            t.col("gy_radps"),
            Some(t.require("gz_radps")?),
        ]
    } else if let Some(r) = t.col("r_radps") {
        [None, None, Some(r)]
    } else {
        return Err(t.missing("gx_radps,gy_radps,gz_radps | r_radps"));
    };
    let psi = t.col("psi_rad");
    let mut out = Vec::with_capacity(t.len());
    let mut prev = f64::NAN;
    for row in 0..t.len() {
        let t_s = t.num(row, t_col)?;
        check_time_order(&t.file, t.line(row), t_s, prev)?;
        prev = t_s;
        let req = |c: Option<usize>| c.map_or(Ok(f64::NAN), |c| t.num(row, c));
        out.push(RawImuSample {
            t_s,
            accel_mps2: [t.num(row, ax)?, t.num(row, ay)?, req(az)?],
            gyro_radps: [req(gyro[0])?, req(gyro[1])?, req(gyro[2])?],
            ahrs_psi_rad: t.opt_num(row, psi)?,
        });
    }
    Ok(out)
}
