//! The in-memory records every importer produces, before the front end.

use crate::geodesy::{Geodetic, LocalTangentPlane};

/// Where a position record lies: on the ellipsoid or already in a local frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Position {
    /// Geodetic latitude, longitude, height.
    Geodetic(Geodetic),
    /// Local map coordinates (ENU east, north) \[m\], used as they are.
    Local {
        /// Map x (east) \[m\].
        x_m: f64,
        /// Map y (north) \[m\].
        y_m: f64,
    },
}

/// GNSS solution quality, RTKLIB's `Q` convention (1 = fix … 6 = PPP).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FixQuality {
    /// Q = 1: RTK fixed ambiguities (cm level).
    Fix,
    /// Q = 2: RTK float.
    Float,
    /// Q = 3: SBAS.
    Sbas,
    /// Q = 4: DGPS.
    Dgps,
    /// Q = 5: single point.
    Single,
    /// Q = 6: PPP.
    Ppp,
    /// Any other code.
    Other(u8),
}

impl FixQuality {
    /// RTKLIB's numeric Q (the inverse of [`FixQuality::from_code`]).
    pub fn code(self) -> u8 {
        match self {
            Self::Fix => 1,
            Self::Float => 2,
            Self::Sbas => 3,
            Self::Dgps => 4,
            Self::Single => 5,
            Self::Ppp => 6,
            Self::Other(q) => q,
        }
    }

    /// From RTKLIB's numeric Q.
    pub fn from_code(q: u8) -> Self {
        match q {
            1 => Self::Fix,
            2 => Self::Float,
            3 => Self::Sbas,
            4 => Self::Dgps,
            5 => Self::Single,
            6 => Self::Ppp,
            other => Self::Other(other),
        }
    }
}

/// One row of a GNSS or reference file, in absolute time, before projection.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PositionRecord {
    /// Time \[s\] (GPST, unix-epoch style, for RTKLIB logs).
    pub t_s: f64,
    /// Position.
    pub position: Position,
    /// Horizontal per-axis standard deviation \[m\]; NaN if absent.
    pub sigma_m: f64,
    /// Solution quality, if the file has it.
    pub quality: Option<FixQuality>,
    /// Velocity (east, north, up) [m/s]; NaN components where absent.
    pub vel_enu_mps: [f64; 3],
    /// Heading ψ \[rad\], CCW from east; NaN if absent.
    pub psi_rad: f64,
}

/// One raw IMU sample in sensor axes, SI units, absolute time.
///
/// Absent axes are NaN (a planar log may carry only ax, ay and the yaw rate,
/// stored as `gyro_radps[2]`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RawImuSample {
    /// Time \[s\].
    pub t_s: f64,
    /// Specific force (x, y, z) in sensor axes [m/s²].
    pub accel_mps2: [f64; 3],
    /// Angular rate (x, y, z) in sensor axes [rad/s].
    pub gyro_radps: [f64; 3],
    /// AHRS heading ψ \[rad\], CCW from east; NaN if absent.
    pub ahrs_psi_rad: f64,
    /// AHRS roll and pitch of the (axis-mapped) body axes \[rad\], the
    /// convention of [`crate::Levelling`]; NaN if absent.
    pub ahrs_roll_pitch_rad: [f64; 2],
}

/// A position record projected into the map frame (ENU at the origin fix).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrackPoint {
    /// Time \[s\] (same scale as the record).
    pub t_s: f64,
    /// East \[m\].
    pub x_m: f64,
    /// North \[m\].
    pub y_m: f64,
    /// Up \[m\]; NaN for local (x, y) records.
    pub z_m: f64,
    /// Velocity (east, north, up) [m/s]; NaN where absent.
    pub vel_enu_mps: [f64; 3],
    /// Heading ψ \[rad\]; NaN if absent.
    pub psi_rad: f64,
    /// Horizontal per-axis standard deviation \[m\]; NaN if absent.
    pub sigma_m: f64,
    /// Solution quality, if known.
    pub quality: Option<FixQuality>,
}

/// Projects records into the map frame. Geodetic records need `plane`;
/// local records pass through (`plane` is ignored for them).
pub fn project(records: &[PositionRecord], plane: Option<&LocalTangentPlane>) -> Vec<TrackPoint> {
    records
        .iter()
        .map(|r| {
            let (x_m, y_m, z_m) = match (r.position, plane) {
                (Position::Geodetic(g), Some(p)) => {
                    let e = p.enu_from_geodetic(&g);
                    (e[0], e[1], e[2])
                }
                // No plane for a geodetic record cannot happen through
                // `load_drive` (the origin is the first geodetic fix); NaN
                // keeps this total without a panic.
                (Position::Geodetic(_), None) => (f64::NAN, f64::NAN, f64::NAN),
                (Position::Local { x_m, y_m }, _) => (x_m, y_m, f64::NAN),
            };
            TrackPoint {
                t_s: r.t_s,
                x_m,
                y_m,
                z_m,
                vel_enu_mps: r.vel_enu_mps,
                psi_rad: r.psi_rad,
                sigma_m: r.sigma_m,
                quality: r.quality,
            }
        })
        .collect()
}

/// The common span, absolute times \[s\].
#[derive(Debug, Clone, Copy)]
pub(crate) struct Span {
    pub(crate) t0: f64,
    pub(crate) t_end: f64,
}

impl Span {
    pub(crate) fn contains(&self, t: f64) -> bool {
        t >= self.t0 - 1e-9 && t <= self.t_end + 1e-9
    }
}

pub(crate) fn dedup_time(track: Vec<TrackPoint>) -> (Vec<TrackPoint>, usize) {
    let n = track.len();
    let mut out: Vec<TrackPoint> = Vec::with_capacity(n);
    for p in track {
        if out.last().is_some_and(|l| l.t_s == p.t_s) {
            continue;
        }
        out.push(p);
    }
    let d = n - out.len();
    (out, d)
}
