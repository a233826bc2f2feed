//! The reference's frame, for the scorer: a reference in a local map frame
//! (`nav_msgs/Odometry`, `geometry_msgs/PoseStamped`, a CSV in x/y) beside
//! a geodetic GNSS is related to the GNSS's map frame (ENU at the first
//! fix) either by the map frame's stated origin and yaw
//! ([`ReferenceFrame::Origin`], `--reference-origin`) or by a 2D rigid fit
//! to the GNSS ([`ReferenceFrame::Fit`], the default for such a pair).
//! Only the scorer calls this: no estimator and no front-end step sees the
//! reference or the fit.

use crate::geodesy::{Geodetic, LocalTangentPlane};
use crate::records::{project, Position, PositionRecord, TrackPoint};
use crate::ReplayError;
use vdbench_types::portable;

/// How the reference's coordinates relate to the GNSS's map frame.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum ReferenceFrame {
    /// Geodetic beside geodetic, or local beside local: as they are (the
    /// same frame); a local reference beside a geodetic GNSS (or the other
    /// way round): [`ReferenceFrame::Fit`].
    #[default]
    Auto,
    /// The reference's local x/y are east/north of ENU at `origin`, turned
    /// by `yaw_rad` (the map x axis `yaw_rad` CCW from east; REP 105's map
    /// frame where it is tied to the Earth).
    Origin {
        /// The map frame's origin.
        origin: Geodetic,
        /// The map x axis's angle CCW from east \[rad\].
        yaw_rad: f64,
    },
    /// A rotation and translation fitted to the GNSS (least squares over
    /// the fixes the reference brackets), for scoring only.
    Fit,
}

/// The ranges a stated map-frame origin must lie in (`--reference-origin`,
/// Python's `reference_origin`): latitude in [−90, 90]°, longitude in
/// [−180, 180]°, height in [−10 km, 100 km], a finite yaw.
pub const REFERENCE_ORIGIN_RANGES: &str =
    "latitude in [−90, 90]°, longitude in [−180, 180]°, height in [−10 km, 100 km], a finite yaw in degrees";

impl ReferenceFrame {
    /// The one constructor of a stated origin: `[LAT, LON, H]` or
    /// `[LAT, LON, H, YAW]` (degrees, metres, degrees; YAW 0 if left out),
    /// each in [`REFERENCE_ORIGIN_RANGES`]. The CLI's `--reference-origin`
    /// and Python's `reference_origin` both come here.
    pub fn origin_from_degrees(values: &[f64]) -> Result<Self, String> {
        let [lat, lon, h, yaw] = match values {
            [lat, lon, h] => [*lat, *lon, *h, 0.0],
            [lat, lon, h, yaw] => [*lat, *lon, *h, *yaw],
            _ => {
                return Err(format!(
                    "expected 3 or 4 numbers LAT,LON,H[,YAW], got {}",
                    values.len()
                ))
            }
        };
        let frame = Self::Origin {
            origin: Geodetic::from_degrees(lat, lon, h),
            yaw_rad: yaw.to_radians(),
        };
        let ok =
            lat.abs() <= 90.0 && lon.abs() <= 180.0 && (-1e4..=1e5).contains(&h) && yaw.is_finite();
        if ok {
            Ok(frame)
        } else {
            Err(format!(
                "{lat},{lon},{h},{yaw}: allowed {REFERENCE_ORIGIN_RANGES}"
            ))
        }
    }

    /// Checks an [`ReferenceFrame::Origin`] against
    /// [`REFERENCE_ORIGIN_RANGES`] (as [`ReferenceFrame::origin_from_degrees`]
    /// does).
    pub fn validate(&self) -> Result<(), ReplayError> {
        if let Self::Origin { origin, yaw_rad } = self {
            let values = [
                origin.lat_rad.to_degrees(),
                origin.lon_rad.to_degrees(),
                origin.height_m,
                yaw_rad.to_degrees(),
            ];
            let inside = origin.lat_rad.abs() <= std::f64::consts::FRAC_PI_2
                && origin.lon_rad.abs() <= std::f64::consts::PI
                && (-1e4..=1e5).contains(&origin.height_m)
                && yaw_rad.is_finite();
            if !inside {
                let detail = Self::origin_from_degrees(&values)
                    .err()
                    .unwrap_or_else(|| format!("allowed {REFERENCE_ORIGIN_RANGES}"));
                return Err(ReplayError::Unavailable {
                    option: "--reference-origin",
                    detail,
                });
            }
        }
        Ok(())
    }
}

/// The fewest GNSS fixes a fit uses, and the least extent of the track
/// \[m\]: a rotation is not observable from a robot that stays in place.
const FIT_MIN_PAIRS: usize = 10;
const FIT_MIN_EXTENT_M: f64 = 10.0;
/// A GNSS fix is paired with the reference only where the reference has
/// samples on both sides within this gap \[s\].
const FIT_MAX_GAP_S: f64 = 1.0;

/// The reference track in the GNSS's map frame (absolute times), and a
/// note saying how. `plane` is the GNSS's map frame (None: a local-x/y
/// GNSS); `gnss` its track in that frame (absolute times), for a fit.
pub(crate) fn reference_in_map(
    file: &std::path::Path,
    records: &[PositionRecord],
    plane: Option<&LocalTangentPlane>,
    gnss: &[TrackPoint],
    frame: &ReferenceFrame,
) -> Result<(Vec<TrackPoint>, Option<String>), ReplayError> {
    frame.validate()?;
    let geodetic_ref = records
        .iter()
        .any(|r| matches!(r.position, Position::Geodetic(_)));
    let unavailable = |detail: String| ReplayError::Unavailable {
        option: "reference",
        detail: format!("{}: {detail}", file.display()),
    };
    match (frame, geodetic_ref, plane) {
        (ReferenceFrame::Auto, true, Some(p)) => Ok((project(records, Some(p)), None)),
        (ReferenceFrame::Auto, false, None) => Ok((project(records, None), None)),
        (ReferenceFrame::Origin { origin, yaw_rad }, false, Some(p)) => {
            let local = LocalTangentPlane::new(*origin);
            let (s, c) = portable::sin_cos(*yaw_rad);
            let mut track = project(records, None);
            for t in &mut track {
                let (e, n) = (c * t.x_m - s * t.y_m, s * t.x_m + c * t.y_m);
                let enu = p.enu_from_ecef(local.ecef_from_enu([e, n, 0.0]));
                (t.x_m, t.y_m) = (enu[0], enu[1]);
                t.vel_enu_mps = rotate_xy(t.vel_enu_mps, s, c);
                t.psi_rad += yaw_rad;
            }
            Ok((
                track,
                Some(format!(
                    "reference frame: ENU at lat {:.7}°, lon {:.7}°, h {:.3} m turned by {:.3}° (--reference-origin)",
                    origin.lat_rad.to_degrees(),
                    origin.lon_rad.to_degrees(),
                    origin.height_m,
                    yaw_rad.to_degrees()
                )),
            ))
        }
        (ReferenceFrame::Origin { .. }, _, _) => Err(unavailable(
            "--reference-origin places a local (x/y) reference beside a geodetic GNSS; here the reference is geodetic or the GNSS local".into(),
        )),
        (ReferenceFrame::Auto | ReferenceFrame::Fit, _, _) => {
            // The reference in its own frame: local as it is; geodetic in
            // ENU at its first point.
            let own = if geodetic_ref {
                let first = records.iter().find_map(|r| match r.position {
                    Position::Geodetic(g) => Some(g),
                    Position::Local { .. } => None,
                });
                project(records, first.map(LocalTangentPlane::new).as_ref())
            } else {
                project(records, None)
            };
            let fit = fit_rigid_2d(&own, gnss).map_err(|e| {
                unavailable(format!(
                    "the reference is in another frame than the GNSS and {e}; state its map frame with --reference-origin LAT,LON,H[,YAW]"
                ))
            })?;
            let (s, c) = portable::sin_cos(fit.yaw_rad);
            let track = own
                .into_iter()
                .map(|mut t| {
                    let (x, y) = (t.x_m, t.y_m);
                    t.x_m = c * x - s * y + fit.shift_m[0];
                    t.y_m = s * x + c * y + fit.shift_m[1];
                    t.z_m = f64::NAN;
                    t.vel_enu_mps = rotate_xy(t.vel_enu_mps, s, c);
                    t.psi_rad += fit.yaw_rad;
                    t
                })
                .collect();
            Ok((
                track,
                Some(format!(
                    "reference frame fitted to the GNSS for scoring only (the estimators never see it): turned {:.3}°, shifted ({:.3}, {:.3}) m, over {} fixes, residual RMS {:.3} m (it includes the GNSS's own error, which the fit partly absorbs)",
                    fit.yaw_rad.to_degrees(),
                    fit.shift_m[0],
                    fit.shift_m[1],
                    fit.pairs,
                    fit.residual_rms_m
                )),
            ))
        }
    }
}

fn rotate_xy(v: [f64; 3], s: f64, c: f64) -> [f64; 3] {
    [c * v[0] - s * v[1], s * v[0] + c * v[1], v[2]]
}

/// A 2D rigid transform q = R(yaw)·p + shift.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct RigidFit {
    pub yaw_rad: f64,
    pub shift_m: [f64; 2],
    pub pairs: usize,
    pub residual_rms_m: f64,
}

/// The reference at `t` by linear interpolation between samples at most
/// [`FIT_MAX_GAP_S`] apart.
fn interpolate_xy(track: &[TrackPoint], t: f64) -> Option<[f64; 2]> {
    let i = track.partition_point(|p| p.t_s < t);
    let b = track.get(i)?;
    if b.t_s == t {
        return Some([b.x_m, b.y_m]);
    }
    let a = track.get(i.checked_sub(1)?)?;
    if b.t_s - a.t_s > FIT_MAX_GAP_S {
        return None;
    }
    let w = (t - a.t_s) / (b.t_s - a.t_s);
    Some([a.x_m + w * (b.x_m - a.x_m), a.y_m + w * (b.y_m - a.y_m)])
}

/// Least-squares rotation and translation taking the reference (`own`,
/// its frame) onto the GNSS (the map frame) at the GNSS fix times (the
/// 2D case of Umeyama's method without scale): with centred pairs,
/// yaw = atan2(Σ p×q, Σ p·q).
pub(crate) fn fit_rigid_2d(own: &[TrackPoint], gnss: &[TrackPoint]) -> Result<RigidFit, String> {
    let pairs: Vec<([f64; 2], [f64; 2])> = gnss
        .iter()
        .filter(|g| g.x_m.is_finite() && g.y_m.is_finite())
        .filter_map(|g| {
            interpolate_xy(own, g.t_s)
                .filter(|p| p[0].is_finite() && p[1].is_finite())
                .map(|p| (p, [g.x_m, g.y_m]))
        })
        .collect();
    let n = pairs.len();
    if n < FIT_MIN_PAIRS {
        return Err(format!(
            "only {n} GNSS fixes fall inside the reference (at least {FIT_MIN_PAIRS} are needed to fit its frame)"
        ));
    }
    let inv = 1.0 / n as f64;
    let mean = |k: usize| -> [f64; 2] {
        let (sx, sy) = pairs.iter().fold((0.0, 0.0), |(sx, sy), pq| {
            let v = if k == 0 { pq.0 } else { pq.1 };
            (sx + v[0], sy + v[1])
        });
        [sx * inv, sy * inv]
    };
    let (pm, qm) = (mean(0), mean(1));
    let (mut dot, mut cross, mut extent2) = (0.0, 0.0, 0.0f64);
    for (p, q) in &pairs {
        let (px, py) = (p[0] - pm[0], p[1] - pm[1]);
        let (qx, qy) = (q[0] - qm[0], q[1] - qm[1]);
        dot += px * qx + py * qy;
        cross += px * qy - py * qx;
        extent2 = extent2.max(px * px + py * py);
    }
    if extent2.sqrt() < FIT_MIN_EXTENT_M {
        return Err(format!(
            "the reference moves at most {:.1} m from its mean over the GNSS fixes: a rotation cannot be fitted (at least {FIT_MIN_EXTENT_M} m are needed)",
            extent2.sqrt()
        ));
    }
    let yaw_rad = portable::atan2(cross, dot);
    let (s, c) = portable::sin_cos(yaw_rad);
    let shift_m = [
        qm[0] - (c * pm[0] - s * pm[1]),
        qm[1] - (s * pm[0] + c * pm[1]),
    ];
    let sq: f64 = pairs
        .iter()
        .map(|(p, q)| {
            let ex = c * p[0] - s * p[1] + shift_m[0] - q[0];
            let ey = s * p[0] + c * p[1] + shift_m[1] - q[1];
            ex * ex + ey * ey
        })
        .sum();
    Ok(RigidFit {
        yaw_rad,
        shift_m,
        pairs: n,
        residual_rms_m: (sq * inv).sqrt(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn point(t_s: f64, x_m: f64, y_m: f64) -> TrackPoint {
        TrackPoint {
            t_s,
            x_m,
            y_m,
            z_m: f64::NAN,
            vel_enu_mps: [f64::NAN; 3],
            psi_rad: f64::NAN,
            sigma_m: f64::NAN,
            quality: None,
        }
    }

    #[test]
    fn a_turned_and_shifted_track_is_fitted_back() {
        // GNSS: a quarter circle of radius 50 m; the reference: the same
        // points in a frame turned by +30° and shifted by (120, −45).
        let (s, c) = (0.5f64, 0.75f64.sqrt());
        let gnss: Vec<TrackPoint> = (0..40)
            .map(|k| {
                let a = f64::from(k) * 0.04;
                point(
                    f64::from(k),
                    50.0 * portable::cos(a),
                    50.0 * portable::sin(a),
                )
            })
            .collect();
        let own: Vec<TrackPoint> = gnss
            .iter()
            .map(|g| {
                point(
                    g.t_s,
                    c * g.x_m + s * g.y_m + 120.0,
                    -s * g.x_m + c * g.y_m - 45.0,
                )
            })
            .collect();
        let fit = fit_rigid_2d(&own, &gnss).unwrap();
        assert!((fit.yaw_rad.to_degrees() - 30.0).abs() < 1e-9, "{fit:?}");
        assert!(fit.residual_rms_m < 1e-9, "{fit:?}");
        assert_eq!(fit.pairs, 40);
        // Shift: q = R(30°)·p + t with p = R(−30°)·q + (120, −45) → t = −R(30°)·(120, −45).
        let t = [-(c * 120.0 - s * -45.0), -(s * 120.0 + c * -45.0)];
        assert!((fit.shift_m[0] - t[0]).abs() < 1e-9 && (fit.shift_m[1] - t[1]).abs() < 1e-9);
    }

    #[test]
    fn a_robot_in_place_or_outside_the_reference_cannot_be_fitted() {
        let gnss: Vec<TrackPoint> = (0..20).map(|k| point(f64::from(k), 0.1, 0.2)).collect();
        let e = fit_rigid_2d(&gnss, &gnss).unwrap_err();
        assert!(e.contains("a rotation cannot be fitted"), "{e}");
        let later: Vec<TrackPoint> = (0..20)
            .map(|k| point(100.0 + f64::from(k), 0.0, 0.0))
            .collect();
        let e = fit_rigid_2d(&later, &gnss).unwrap_err();
        assert!(e.contains("only 0 GNSS fixes"), "{e}");
    }

    #[test]
    fn a_stated_origin_places_the_map_frame() {
        let origin = Geodetic::from_degrees(40.0, -105.0, 1600.0);
        let gnss_plane = LocalTangentPlane::new(Geodetic::from_degrees(40.001, -105.0, 1600.0));
        // 111.0 m north of the origin is near the GNSS frame's origin.
        let rec = |x_m: f64, y_m: f64| PositionRecord {
            t_s: 0.0,
            position: Position::Local { x_m, y_m },
            sigma_m: f64::NAN,
            quality: None,
            vel_enu_mps: [1.0, 0.0, 0.0],
            psi_rad: 0.0,
        };
        let frame = ReferenceFrame::Origin {
            origin,
            yaw_rad: 90f64.to_radians(),
        };
        // x = 111 m along a map x axis that points north.
        let (track, note) = reference_in_map(
            std::path::Path::new("r.csv"),
            &[rec(111.0, 0.0)],
            Some(&gnss_plane),
            &[],
            &frame,
        )
        .unwrap();
        assert!(note.unwrap().contains("turned by 90.000°"));
        let p = track[0];
        assert!(p.x_m.abs() < 0.01 && p.y_m.abs() < 0.1, "{p:?}");
        assert!(
            (p.vel_enu_mps[1] - 1.0).abs() < 1e-12
                && (p.psi_rad - 90f64.to_radians()).abs() < 1e-12
        );
        let bad = ReferenceFrame::Origin {
            origin: Geodetic::from_degrees(95.0, 0.0, 0.0),
            yaw_rad: 0.0,
        };
        assert!(bad.validate().is_err());
    }
}
