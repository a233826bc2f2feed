//! Degraded-GNSS experiments on a real drive: decimate the cm-level RTK track
//! to a receiver rate and add the error a consumer-grade receiver would have
//! (white noise, first-order Gauss–Markov, outages — SPEC §2's GNSS model).
//!
//! Determinism (SPEC §2): ChaCha20, one stream per noise source derived from
//! (seed, source name), so changing the Gauss–Markov setting leaves the white
//! draws untouched, and an outage drops fixes without shifting anyone's noise.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha20Rng;
use vdbench_types::portable;
use vdbench_types::PortableNormal;
use vdbench_types::{GnssFix, TruthSample};

use crate::geodesy::{geodetic_from_ecef, Geodetic, LocalTangentPlane};
use crate::records::{project, FixQuality, Position, PositionRecord, TrackPoint};
use crate::ReplayError;

/// A time-stamped planar position a degraded track can be made from.
pub trait PlanarPosition {
    /// Time \[s\].
    fn t_s(&self) -> f64;
    /// Map (x, y) \[m\].
    fn xy_m(&self) -> [f64; 2];
}

impl PlanarPosition for GnssFix {
    fn t_s(&self) -> f64 {
        self.t_s
    }
    fn xy_m(&self) -> [f64; 2] {
        [self.x_m, self.y_m]
    }
}

impl PlanarPosition for TruthSample {
    fn t_s(&self) -> f64 {
        self.t_s
    }
    fn xy_m(&self) -> [f64; 2] {
        [self.x_m, self.y_m]
    }
}

/// What to do to the RTK track.
#[derive(Debug, Clone, PartialEq)]
pub struct DegradeParams {
    /// Output rate \[Hz\]; at most the track's rate. Default 1.0.
    pub rate_hz: f64,
    /// White-noise standard deviation per axis \[m\]. Default 2.5 (SPEC Table 3).
    pub white_sigma_m: f64,
    /// First-order Gauss–Markov error per axis: (stationary std \[m\],
    /// correlation time \[s\]). Default none.
    pub gauss_markov: Option<(f64, f64)>,
    /// Outages [t_start, t_end) \[s\], in the track's time: fixes inside are dropped.
    pub outages: Vec<(f64, f64)>,
    /// Outliers: (fraction of fixes in \[0, 1\], distance \[m\]): each
    /// decimated fix is, with that probability, replaced by the true position
    /// moved that distance in a uniformly random direction (a multipath or
    /// wrong-ambiguity fix). Default none.
    pub outliers: Option<(f64, f64)>,
}

impl Default for DegradeParams {
    fn default() -> Self {
        Self {
            rate_hz: vdbench_types::spec_gnss::RATE_HZ,
            white_sigma_m: vdbench_types::spec_gnss::SIGMA_M,
            gauss_markov: None,
            outages: Vec::new(),
            outliers: None,
        }
    }
}

impl DegradeParams {
    /// Checks every field; errors name it as `degrade.<field>`.
    pub fn validate(&self) -> Result<(), ReplayError> {
        let bad = |field: &str, value: f64, allowed: &str| ReplayError::InvalidParameter {
            field: format!("degrade.{field}"),
            value,
            allowed: allowed.into(),
        };
        if !(self.rate_hz.is_finite() && self.rate_hz > 0.0) {
            return Err(bad("rate_hz", self.rate_hz, "a finite rate > 0 Hz"));
        }
        if !(self.white_sigma_m.is_finite() && self.white_sigma_m >= 0.0) {
            return Err(bad(
                "white_sigma_m",
                self.white_sigma_m,
                "a finite std ≥ 0 m",
            ));
        }
        if let Some((s, tau)) = self.gauss_markov {
            if !(s.is_finite() && s >= 0.0) {
                return Err(bad("gauss_markov.sigma_m", s, "a finite std ≥ 0 m"));
            }
            if !(tau.is_finite() && tau > 0.0) {
                return Err(bad("gauss_markov.tau_s", tau, "a finite time > 0 s"));
            }
        }
        if let Some((fraction, dist)) = self.outliers {
            if !(fraction.is_finite() && (0.0..=1.0).contains(&fraction)) {
                return Err(bad("outliers.fraction", fraction, "a fraction in [0, 1]"));
            }
            if !(dist.is_finite() && dist >= 0.0) {
                return Err(bad("outliers.distance_m", dist, "a finite distance ≥ 0 m"));
            }
        }
        for (i, &(a, b)) in self.outages.iter().enumerate() {
            if !(a.is_finite() && b.is_finite() && a < b) {
                return Err(bad(
                    &format!("outages[{i}]"),
                    a,
                    "finite [t_start, t_end) with t_start < t_end",
                ));
            }
        }
        Ok(())
    }
}

/// FNV-1a of the source name: the ChaCha stream id of that noise source.
fn stream_id(name: &str) -> u64 {
    name.bytes().fold(0xcbf2_9ce4_8422_2325, |h, b| {
        (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

/// The generator of one noise source: ChaCha20 seeded by `seed`, on the
/// stream named `source`.
pub fn noise_rng(seed: u64, source: &str) -> ChaCha20Rng {
    let mut rng = ChaCha20Rng::seed_from_u64(seed);
    rng.set_stream(stream_id(source));
    rng
}

/// Decimates `track` to `params.rate_hz` and adds noise; deterministic per seed.
///
/// Decimation keeps real fixes (with their own times): the first fix of each
/// bin [k/rate, (k+1)/rate) of the track's time axis, so a 4 Hz RTK track at
/// 1 Hz keeps every fourth fix. Noise per kept fix and axis:
/// white N(0, σ_w²) plus, if set, a Gauss–Markov error
/// e_k = φ e_{k−1} + σ_gm √(1 − φ²) w_k, φ = exp(−Δt/τ), e_0 ~ N(0, σ_gm²)
/// (stationary). Noise is drawn for every decimated fix before outages drop
/// any, so an outage does not change the other fixes' errors.
pub fn degrade<P: PlanarPosition>(
    track: &[P],
    params: &DegradeParams,
    seed: u64,
) -> Result<Vec<GnssFix>, ReplayError> {
    Ok(degraded_errors(track, params, seed)?
        .into_iter()
        .map(|(i, err)| {
            let (t, xy) = (track[i].t_s(), track[i].xy_m());
            GnssFix {
                t_s: t,
                x_m: xy[0] + err[0],
                y_m: xy[1] + err[1],
                vel_enu_mps: None,
                sigma_m: None,
            }
        })
        .collect())
}

/// The kept fixes of [`degrade`] as (index into `track`, error east/north \[m\]).
fn degraded_errors<P: PlanarPosition>(
    track: &[P],
    params: &DegradeParams,
    seed: u64,
) -> Result<Vec<(usize, [f64; 2])>, ReplayError> {
    params.validate()?;
    if track.len() >= 2 {
        let span = track[track.len() - 1].t_s() - track[0].t_s();
        let source_rate = (track.len() - 1) as f64 / span;
        if span > 0.0 && params.rate_hz > source_rate * 1.01 {
            return Err(ReplayError::InvalidParameter {
                field: "degrade.rate_hz".into(),
                value: params.rate_hz,
                allowed: format!("at most the track's mean rate, {source_rate:.3} Hz"),
            });
        }
    }
    let mut picked: Vec<(usize, f64)> = Vec::new();
    let mut last_bin: Option<i64> = None;
    for (i, p) in track.iter().enumerate() {
        let t = p.t_s();
        // A small epsilon keeps fixes stamped a hair before a bin edge
        // (t = 0.999999…) out of the previous bin.
        let bin = (t * params.rate_hz + 1e-6).floor() as i64;
        if last_bin != Some(bin) {
            last_bin = Some(bin);
            picked.push((i, t));
        }
    }
    let mut white = noise_rng(seed, "gnss.white");
    let mut gm = noise_rng(seed, "gnss.gauss_markov");
    let mut outlier_rng = noise_rng(seed, "gnss.outliers");
    let mut e_gm = [0.0; 2];
    let mut out = Vec::with_capacity(picked.len());
    for (k, &(i, t)) in picked.iter().enumerate() {
        let w: [f64; 2] = [white.sample(PortableNormal), white.sample(PortableNormal)];
        let mut err = [params.white_sigma_m * w[0], params.white_sigma_m * w[1]];
        if let Some((sigma, tau)) = params.gauss_markov {
            let g: [f64; 2] = [gm.sample(PortableNormal), gm.sample(PortableNormal)];
            if k == 0 {
                e_gm = [sigma * g[0], sigma * g[1]];
            } else {
                let phi = portable::exp(-(t - picked[k - 1].1) / tau);
                let q = sigma * (1.0 - phi * phi).sqrt();
                e_gm = [phi * e_gm[0] + q * g[0], phi * e_gm[1] + q * g[1]];
            }
            err[0] += e_gm[0];
            err[1] += e_gm[1];
        }
        // Drawn for every fix (its own stream), so outliers change no other draw.
        let (u, angle): (f64, f64) = (outlier_rng.gen(), outlier_rng.gen());
        if let Some((fraction, dist)) = params.outliers {
            if u < fraction {
                let (s, c) = portable::sin_cos(std::f64::consts::TAU * angle);
                err = [dist * c, dist * s];
            }
        }
        if params.outages.iter().any(|&(a, b)| t >= a && t < b) {
            continue;
        }
        out.push((i, err));
    }
    Ok(out)
}

/// A time-shifted view of a projected track (outages are given relative to
/// the log's start).
struct Shifted<'a> {
    p: &'a TrackPoint,
    t0_s: f64,
}

impl PlanarPosition for Shifted<'_> {
    fn t_s(&self) -> f64 {
        self.p.t_s - self.t0_s
    }
    fn xy_m(&self) -> [f64; 2] {
        [self.p.x_m, self.p.y_m]
    }
}

/// [`degrade`] on a log's own records: the RTK-grade `track` (absolute
/// times) made into a low-cost receiver's fixes, as that receiver would
/// have logged them — the records the robot's GNSS is replaced by, before
/// the front end sees anything (issue 22). Decimation bins and outages are
/// in seconds after `log_start_s`; each fix states its σ
/// (√(σ_white² + σ_gm²)), has no velocity and quality "single".
///
/// Geodetic records are noised in the local ENU plane at the first record
/// and turned back into latitude and longitude through *degrees*, exactly
/// as `gnss.csv` stores them, so the fixes written with
/// [`crate::logcsv::write_positions`] read back to the same bits.
pub fn degrade_records(
    track: &[PositionRecord],
    params: &DegradeParams,
    seed: u64,
    log_start_s: f64,
) -> Result<Vec<PositionRecord>, ReplayError> {
    let plane = track.iter().find_map(|r| match r.position {
        Position::Geodetic(g) => Some(LocalTangentPlane::new(g)),
        Position::Local { .. } => None,
    });
    let projected = project(track, plane.as_ref());
    let view: Vec<Shifted<'_>> = projected
        .iter()
        .map(|p| Shifted {
            p,
            t0_s: log_start_s,
        })
        .collect();
    // Bins on relative times, as the estimators see them; the record keeps
    // its absolute time.
    let sigma = portable::hypot(
        params.white_sigma_m,
        params.gauss_markov.map_or(0.0, |(s, _)| s),
    );
    Ok(degraded_errors(&view, params, seed)?
        .into_iter()
        .map(|(i, err)| {
            let r = &track[i];
            let p = &projected[i];
            let position = match (r.position, &plane) {
                (Position::Geodetic(_), Some(plane)) => {
                    let g = geodetic_from_ecef(plane.ecef_from_enu([
                        p.x_m + err[0],
                        p.y_m + err[1],
                        p.z_m,
                    ]));
                    Position::Geodetic(Geodetic::from_degrees(
                        g.lat_rad.to_degrees(),
                        g.lon_rad.to_degrees(),
                        g.height_m,
                    ))
                }
                (_, _) => Position::Local {
                    x_m: p.x_m + err[0],
                    y_m: p.y_m + err[1],
                },
            };
            PositionRecord {
                t_s: r.t_s,
                position,
                sigma_m: sigma,
                quality: Some(FixQuality::Single),
                vel_enu_mps: [f64::NAN; 3],
                psi_rad: f64::NAN,
            }
        })
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn track(n: usize, rate: f64) -> Vec<GnssFix> {
        (0..n)
            .map(|k| GnssFix {
                t_s: 0.145 + k as f64 / rate,
                x_m: k as f64,
                y_m: -(k as f64),
                vel_enu_mps: None,
                sigma_m: None,
            })
            .collect()
    }

    #[test]
    fn decimates_4hz_to_1hz_keeping_real_fixes() {
        let tr = track(41, 4.0); // 0.145 … 10.145 s
        let p = DegradeParams {
            white_sigma_m: 0.0,
            ..DegradeParams::default()
        };
        let out = degrade(&tr, &p, 1).unwrap();
        assert_eq!(out.len(), 11);
        for (k, f) in out.iter().enumerate() {
            assert!((f.t_s - (0.145 + k as f64)).abs() < 1e-9);
            assert_eq!(f.x_m, (4 * k) as f64);
        }
    }

    #[test]
    fn deterministic_and_independent_streams() {
        let tr = track(4000, 4.0);
        let p = DegradeParams::default();
        let a = degrade(&tr, &p, 7).unwrap();
        let b = degrade(&tr, &p, 7).unwrap();
        assert_eq!(a, b, "same seed → same bits");
        let c = degrade(&tr, &p, 8).unwrap();
        assert_ne!(a, c);
        // Adding an outage drops fixes but leaves the others' noise as is.
        let po = DegradeParams {
            outages: vec![(100.0, 200.0)],
            ..p.clone()
        };
        let o = degrade(&tr, &po, 7).unwrap();
        assert_eq!(o.len(), a.len() - 100);
        assert!(o.iter().all(|f| !(100.0..200.0).contains(&f.t_s)));
        for f in &o {
            assert!(a.contains(f));
        }
    }

    #[test]
    fn noise_statistics() {
        let tr = track(40_000, 4.0);
        // White: sample std of 10 000 draws within 3 % of 2.5 m.
        let out = degrade(&tr, &DegradeParams::default(), 3).unwrap();
        let n = out.len() as f64;
        let ex: Vec<f64> = out.iter().map(|f| f.x_m - (f.t_s - 0.145) * 4.0).collect();
        let mean = ex.iter().sum::<f64>() / n;
        let std = (ex.iter().map(|e| portable::sq(e - mean)).sum::<f64>() / n).sqrt();
        assert!((std - 2.5).abs() < 0.075, "{std}");
        assert!(mean.abs() < 0.1, "{mean}");
        // Gauss–Markov only: lag-1 correlation exp(−1/τ) for Δt = 1 s, τ = 10 s.
        let gm = DegradeParams {
            white_sigma_m: 0.0,
            gauss_markov: Some((1.0, 10.0)),
            ..DegradeParams::default()
        };
        let out = degrade(&tr, &gm, 3).unwrap();
        let e: Vec<f64> = out.iter().map(|f| f.x_m - (f.t_s - 0.145) * 4.0).collect();
        let var = e.iter().map(|v| v * v).sum::<f64>() / e.len() as f64;
        let lag1 = e.windows(2).map(|w| w[0] * w[1]).sum::<f64>() / (e.len() - 1) as f64 / var;
        assert!((lag1 - portable::exp(-0.1f64)).abs() < 0.02, "{lag1}");
        assert!((var.sqrt() - 1.0).abs() < 0.15, "{}", var.sqrt());
    }

    #[test]
    fn invalid_parameters_are_named() {
        let tr = track(10, 4.0);
        for (p, field) in [
            (
                DegradeParams {
                    rate_hz: 0.0,
                    ..Default::default()
                },
                "degrade.rate_hz",
            ),
            (
                DegradeParams {
                    rate_hz: 8.0,
                    ..Default::default()
                },
                "degrade.rate_hz",
            ),
            (
                DegradeParams {
                    white_sigma_m: -1.0,
                    ..Default::default()
                },
                "degrade.white_sigma_m",
            ),
            (
                DegradeParams {
                    gauss_markov: Some((1.0, 0.0)),
                    ..Default::default()
                },
                "degrade.gauss_markov.tau_s",
            ),
            (
                DegradeParams {
                    outages: vec![(5.0, 1.0)],
                    ..Default::default()
                },
                "degrade.outages[0]",
            ),
        ] {
            match degrade(&tr, &p, 0) {
                Err(ReplayError::InvalidParameter { field: f, .. }) => assert_eq!(f, field),
                other => panic!("{other:?}"),
            }
        }
    }

    #[test]
    fn outliers_replace_a_fraction_of_fixes_and_nothing_else() {
        let tr = track(4000, 4.0);
        let clean = DegradeParams::default();
        let dirty = DegradeParams {
            outliers: Some((0.05, 30.0)),
            ..DegradeParams::default()
        };
        let a = degrade(&tr, &clean, 3).unwrap();
        let b = degrade(&tr, &dirty, 3).unwrap();
        assert_eq!(a.len(), b.len());
        let mut n = 0;
        for ((fa, fb), truth) in a.iter().zip(&b).zip(tr.iter().step_by(4)) {
            if fa != fb {
                n += 1;
                let d = portable::hypot(fb.x_m - truth.x_m, fb.y_m - truth.y_m);
                assert!((d - 30.0).abs() < 1e-9, "an outlier is 30 m off: {d}");
            }
        }
        // 1000 fixes at 5 %: 50 ± 3σ (σ = √(1000·0.05·0.95) ≈ 6.9).
        assert!((30..=70).contains(&n), "{n} outliers");
        let bad = DegradeParams {
            outliers: Some((1.5, 30.0)),
            ..DegradeParams::default()
        };
        assert!(degrade(&tr, &bad, 1).is_err());
    }
}
