//! The documented CSV log format (`gnss.csv`, `imu.csv`, optional
//! `reference.csv`; see the crate README). Columns are found by name.

use std::path::Path;

use crate::geodesy::Geodetic;
use crate::records::{FixQuality, Position, PositionRecord, RawImuSample};
use crate::table::Table;
use crate::ReplayError;

/// Physical ranges of the columns: a value outside is an error naming the
/// file, line and column (a typo such as `1e308`, or wrong units).
mod range {
    use std::f64::consts::{FRAC_PI_2, PI, TAU};
    /// Local map coordinates [m] (beyond Earth's size is a unit error).
    pub const XY_M: (f64, f64) = (-1e8, 1e8);
    /// Ellipsoidal height [m].
    pub const HEIGHT_M: (f64, f64) = (-1e4, 1e5);
    /// Position σ [m].
    pub const SIGMA_M: (f64, f64) = (0.0, 1e4);
    /// Velocity components [m/s].
    pub const VEL_MPS: (f64, f64) = (-1e3, 1e3);
    /// Heading ψ [rad]: (−π, π] or [0, 2π) conventions both fit.
    pub const PSI_RAD: (f64, f64) = (-TAU, TAU);
    /// Roll [rad].
    pub const ROLL_RAD: (f64, f64) = (-PI, PI);
    /// Pitch [rad].
    pub const PITCH_RAD: (f64, f64) = (-FRAC_PI_2, FRAC_PI_2);
    /// Specific force [m/s²] (≈ ±100 g: beyond any IMU's range).
    pub const ACCEL_MPS2: (f64, f64) = (-1e3, 1e3);
    /// Angular rate [rad/s] (≈ ±5700 °/s).
    pub const GYRO_RADPS: (f64, f64) = (-100.0, 100.0);
}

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
        let t_s = t.ordered_time(row, t_col, &mut prev)?;
        let position = match layout {
            Layout::Geodetic(la, lo, h) => {
                let height_m = match h {
                    Some(c) => t.check_range(
                        row,
                        h,
                        t.num(row, c)?,
                        range::HEIGHT_M,
                        "a height in [−10 km, 100 km]",
                    )?,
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
            Layout::Local(x, y) => {
                let xy = "a coordinate within ±1e8 m";
                Position::Local {
                    x_m: t.check_range(row, Some(x), t.num(row, x)?, range::XY_M, xy)?,
                    y_m: t.check_range(row, Some(y), t.num(row, y)?, range::XY_M, xy)?,
                }
            }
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
        let v = |c: Option<usize>| {
            t.check_range(
                row,
                c,
                t.opt_num(row, c)?,
                range::VEL_MPS,
                "a velocity within ±1000 m/s",
            )
        };
        out.push(PositionRecord {
            t_s,
            position,
            sigma_m: t.check_range(
                row,
                sigma,
                t.opt_num(row, sigma)?,
                range::SIGMA_M,
                "a σ in [0, 10 000] m",
            )?,
            quality,
            vel_enu_mps: [v(vel[0])?, v(vel[1])?, v(vel[2])?],
            psi_rad: t.check_range(
                row,
                psi,
                t.opt_num(row, psi)?,
                range::PSI_RAD,
                "a heading in [−2π, 2π] rad",
            )?,
        });
    }
    Ok(out)
}

/// Reads `imu.csv`: `t_s, ax_mps2, ay_mps2[, az_mps2]`, then
/// `gx_radps, gy_radps, gz_radps` or just `r_radps`; optional `psi_rad`,
/// `roll_rad`, `pitch_rad` (an AHRS).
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
    let (roll, pitch) = (t.col("roll_rad"), t.col("pitch_rad"));
    let mut out = Vec::with_capacity(t.len());
    let mut prev = f64::NAN;
    for row in 0..t.len() {
        let t_s = t.ordered_time(row, t_col, &mut prev)?;
        let req = |c: Option<usize>, r: (f64, f64), allowed: &'static str| {
            let v = c.map_or(Ok(f64::NAN), |c| t.num(row, c))?;
            t.check_range(row, c, v, r, allowed)
        };
        let acc =
            |c: Option<usize>| req(c, range::ACCEL_MPS2, "a specific force within ±1000 m/s²");
        let gyr = |c: Option<usize>| req(c, range::GYRO_RADPS, "an angular rate within ±100 rad/s");
        let opt = |c: Option<usize>, r: (f64, f64), allowed: &'static str| {
            t.check_range(row, c, t.opt_num(row, c)?, r, allowed)
        };
        out.push(RawImuSample {
            t_s,
            accel_mps2: [acc(Some(ax))?, acc(Some(ay))?, acc(az)?],
            gyro_radps: [gyr(gyro[0])?, gyr(gyro[1])?, gyr(gyro[2])?],
            ahrs_psi_rad: opt(psi, range::PSI_RAD, "a heading in [−2π, 2π] rad")?,
            ahrs_roll_pitch_rad: [
                opt(roll, range::ROLL_RAD, "a roll in [−π, π] rad")?,
                opt(pitch, range::PITCH_RAD, "a pitch in [−π/2, π/2] rad")?,
            ],
        });
    }
    Ok(out)
}

/// The degree value whose `to_radians()` is exactly `rad` when one within a
/// few ulps of `rad.to_degrees()` exists (the round trip through degrees is
/// not exact by itself), else `rad.to_degrees()`.
fn degrees_round_trip(rad: f64) -> f64 {
    let d = rad.to_degrees();
    if !d.is_finite() || d.to_radians() == rad {
        return d;
    }
    for k in 1..=4_u64 {
        for c in [
            f64::from_bits(d.to_bits() + k),
            f64::from_bits(d.to_bits() - k),
        ] {
            if c.to_radians() == rad {
                return c;
            }
        }
    }
    d
}

/// Writes position records as `gnss.csv`/`reference.csv` text in the
/// documented format: every number in Rust's shortest round-trip form, so
/// [`parse_positions`] gives back the same bits (latitude and longitude in
/// degrees, as the reader takes them). Absent optional values are left
/// empty. Errors if the records mix geodetic and local positions.
pub fn positions_csv(records: &[PositionRecord]) -> Result<String, ReplayError> {
    use std::fmt::Write as _;
    let geodetic = matches!(
        records.first().map(|r| r.position),
        Some(Position::Geodetic(_))
    );
    let mut s = String::from(if geodetic {
        "t_s,lat_deg,lon_deg,height_m,sigma_m,fix_quality,ve_mps,vn_mps,vu_mps,psi_rad\n"
    } else {
        "t_s,x_m,y_m,sigma_m,fix_quality,ve_mps,vn_mps,vu_mps,psi_rad\n"
    });
    let opt = finite_or_empty;
    for r in records {
        match (r.position, geodetic) {
            (Position::Geodetic(g), true) => {
                let _ = write!(
                    s,
                    "{},{},{},{}",
                    r.t_s,
                    degrees_round_trip(g.lat_rad),
                    degrees_round_trip(g.lon_rad),
                    g.height_m
                );
            }
            (Position::Local { x_m, y_m }, false) => {
                let _ = write!(s, "{},{x_m},{y_m}", r.t_s);
            }
            _ => {
                return Err(ReplayError::Unavailable {
                    option: "export",
                    detail: "the records mix geodetic and local positions".into(),
                })
            }
        }
        let q = r.quality.map_or_else(String::new, |q| q.code().to_string());
        let _ = writeln!(
            s,
            ",{},{q},{},{},{},{}",
            opt(r.sigma_m),
            opt(r.vel_enu_mps[0]),
            opt(r.vel_enu_mps[1]),
            opt(r.vel_enu_mps[2]),
            opt(r.psi_rad)
        );
    }
    Ok(s)
}

/// A number as the CSV writers write it: shortest round-trip text, or an
/// empty field where the value is absent (NaN, which the readers map back).
fn finite_or_empty(v: f64) -> String {
    if v.is_finite() {
        format!("{v}")
    } else {
        String::new()
    }
}

/// Writes raw IMU samples as `imu.csv` text in the documented format
/// (shortest round-trip numbers; absent axes and AHRS columns empty), so
/// [`parse_imu`] reads back the same bits.
pub fn imu_csv(samples: &[RawImuSample]) -> String {
    use std::fmt::Write as _;
    let mut s = String::from(
        "t_s,ax_mps2,ay_mps2,az_mps2,gx_radps,gy_radps,gz_radps,psi_rad,roll_rad,pitch_rad\n",
    );
    let opt = finite_or_empty;
    for r in samples {
        let _ = writeln!(
            s,
            "{},{},{},{},{},{},{},{},{},{}",
            r.t_s,
            opt(r.accel_mps2[0]),
            opt(r.accel_mps2[1]),
            opt(r.accel_mps2[2]),
            opt(r.gyro_radps[0]),
            opt(r.gyro_radps[1]),
            opt(r.gyro_radps[2]),
            opt(r.ahrs_psi_rad),
            opt(r.ahrs_roll_pitch_rad[0]),
            opt(r.ahrs_roll_pitch_rad[1])
        );
    }
    s
}

#[cfg(test)]
mod write_tests {
    use super::*;

    #[test]
    fn positions_round_trip_to_the_same_bits() {
        let recs = vec![
            PositionRecord {
                t_s: 1_752_003_261.854_123_4,
                position: Position::Geodetic(Geodetic::from_degrees(
                    40.096_626_812_345_67,
                    -105.147_448_3,
                    1601.474,
                )),
                sigma_m: 2.5,
                quality: Some(FixQuality::Single),
                vel_enu_mps: [f64::NAN; 3],
                psi_rad: f64::NAN,
            },
            PositionRecord {
                t_s: 1_752_003_262.854_123_4,
                position: Position::Geodetic(Geodetic::from_degrees(40.1, -105.2, 1600.0)),
                sigma_m: f64::NAN,
                quality: None,
                vel_enu_mps: [0.1, -0.2, f64::NAN],
                psi_rad: 0.3,
            },
        ];
        let text = positions_csv(&recs).unwrap();
        let back = parse_positions(Path::new("gnss.csv"), text.as_bytes()).unwrap();
        assert_eq!(back.len(), 2);
        for (a, b) in recs.iter().zip(&back) {
            assert_eq!(format!("{a:?}"), format!("{b:?}"));
        }
    }

    #[test]
    fn imu_round_trips_to_the_same_bits() {
        let s = RawImuSample {
            t_s: 0.123_456_789_012_345_6,
            accel_mps2: [0.1, -9.806_65, 1e-7],
            gyro_radps: [f64::NAN, f64::NAN, 0.017_453_292_519_943_295],
            ahrs_psi_rad: f64::NAN,
            ahrs_roll_pitch_rad: [f64::NAN; 2],
        };
        let full = RawImuSample {
            gyro_radps: [0.01, 0.02, 0.03],
            ..s
        };
        let text = imu_csv(&[full]);
        let back = parse_imu(Path::new("imu.csv"), text.as_bytes()).unwrap();
        assert_eq!(format!("{:?}", back[0]), format!("{full:?}"));
    }
}
