//! What the replay measures about the front end's IMU stream (noise at
//! rest and in motion, biases, heading error) and the sensor noise the
//! estimators are told to assume, with where each σ came from.

use vdbench_estimator::SensorNoise;
use vdbench_replay::ReplayData;
use vdbench_sweep::stats::{rms, sample_std};
use vdbench_types::portable;
use vdbench_types::{wrap_angle, ImuSample, TruthSample};

use super::{HeadingChoice, ImuNoiseChoice, ReplayParams};
use crate::UsageError;

/// Speed above which IMU residuals against the reference are taken [m/s]
/// (the front end's mount-yaw fit uses the same).
pub(crate) const RESIDUAL_MIN_SPEED_MPS: f64 = 2.0;
/// Speed above which the reference heading (the RTK course) is trusted for
/// scoring the heading source [m/s] (the gyro seed's own threshold).
pub(crate) const HEADING_CHECK_MIN_SPEED_MPS: f64 = 3.0;

/// IMU noise σ's estimated from one stream, with the window they came from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImuNoiseEstimate {
    /// Accelerometer σ per axis: √(½(s²_ax + s²_ay)) [m/s²].
    pub accel_sigma_mps2: f64,
    /// Gyro yaw-rate σ [rad/s].
    pub gyro_sigma_radps: f64,
    /// Samples used.
    pub samples: usize,
}

/// Accelerometer and gyro σ over the samples with `t_s` in `[t0, t1]`: the
/// sample standard deviation of a_x, a_y (pooled) and r. At rest these are
/// the sensor's white noise at the estimator rate (the mean is a bias the
/// front end removed or the levelling absorbed).
pub fn static_imu_noise(imu: &[ImuSample], window_s: [f64; 2]) -> ImuNoiseEstimate {
    let inside: Vec<&ImuSample> = imu
        .iter()
        .filter(|s| s.t_s >= window_s[0] && s.t_s <= window_s[1])
        .collect();
    let sx = sample_std(inside.iter().map(|s| s.ax_mps2));
    let sy = sample_std(inside.iter().map(|s| s.ay_mps2));
    ImuNoiseEstimate {
        accel_sigma_mps2: (0.5 * (sx * sx + sy * sy)).sqrt(),
        gyro_sigma_radps: sample_std(inside.iter().map(|s| s.r_radps)),
        samples: inside.len(),
    }
}

/// IMU − reference residuals while the reference moves at ≥ `min_speed_mps`
/// (`reference` interpolated at the IMU times, one per sample, as
/// [`ReplayData::reference_at_imu_times`] gives it): RMS of a_x and a_y
/// (pooled) and of r. Includes everything the planar model leaves out.
pub fn residual_imu_noise(
    imu: &[ImuSample],
    reference: &[TruthSample],
    min_speed_mps: f64,
) -> ImuNoiseEstimate {
    let pairs: Vec<(&ImuSample, &TruthSample)> = paired(imu, reference)
        .filter(|(_, r)| portable::hypot(r.u_mps, r.v_mps) >= min_speed_mps)
        .collect();
    let ax = rms(pairs.iter().map(|(s, r)| s.ax_mps2 - r.ax_mps2));
    let ay = rms(pairs.iter().map(|(s, r)| s.ay_mps2 - r.ay_mps2));
    ImuNoiseEstimate {
        accel_sigma_mps2: (0.5 * (ax * ax + ay * ay)).sqrt(),
        gyro_sigma_radps: rms(pairs.iter().map(|(s, r)| s.r_radps - r.r_radps)),
        samples: pairs.len(),
    }
}

/// Pairs IMU samples with reference samples at the same time (both sorted;
/// the reference holds a subset of the IMU times).
fn paired<'a>(
    imu: &'a [ImuSample],
    reference: &'a [TruthSample],
) -> impl Iterator<Item = (&'a ImuSample, &'a TruthSample)> {
    let mut j = 0;
    imu.iter().filter_map(move |s| {
        while j < reference.len() && reference[j].t_s < s.t_s - 1e-9 {
            j += 1;
        }
        reference
            .get(j)
            .filter(|r| (r.t_s - s.t_s).abs() <= 1e-9)
            .map(|r| (s, r))
    })
}

/// Speed above which straight driving is scored for the bias check [m/s].
pub(crate) const STRAIGHT_MIN_SPEED_MPS: f64 = 5.0;
/// Yaw rate below which driving counts as straight (2 °/s) [rad/s].
pub(crate) const STRAIGHT_MAX_YAW_RATE_RADPS: f64 = 0.034_906_585_039_886_59;

/// Mean IMU − reference (a_x, a_y) over the samples where the reference
/// moves at ≥ `min_speed_mps` and the gyro reads |r| < `max_yaw_rate_radps`,
/// and the number of such samples ((NaN, NaN) without any).
pub fn straight_bias(
    imu: &[ImuSample],
    reference: &[TruthSample],
    min_speed_mps: f64,
    max_yaw_rate_radps: f64,
) -> ([f64; 2], usize) {
    let (sx, sy, n) = paired(imu, reference)
        .filter(|(s, r)| {
            portable::hypot(r.u_mps, r.v_mps) >= min_speed_mps
                && s.r_radps.abs() < max_yaw_rate_radps
        })
        .fold((0.0, 0.0, 0usize), |(x, y, n), (s, r)| {
            (x + s.ax_mps2 - r.ax_mps2, y + s.ay_mps2 - r.ay_mps2, n + 1)
        });
    if n == 0 {
        ([f64::NAN; 2], 0)
    } else {
        ([sx / n as f64, sy / n as f64], n)
    }
}

/// Reference speed below which the car counts as stopped [m/s].
pub(crate) const STOP_MAX_SPEED_MPS: f64 = 0.1;

/// Mean (a_x, a_y) over the samples where the reference is slower than
/// `max_speed_mps`, counting only after it first reached 1 m/s (the static
/// start is where the levelling was taken, so it reads ≈0 by construction),
/// and the number of such samples ((NaN, NaN) without any).
pub fn stop_mean(
    imu: &[ImuSample],
    reference: &[TruthSample],
    max_speed_mps: f64,
) -> ([f64; 2], usize) {
    let mut moved = false;
    let (sx, sy, n) = paired(imu, reference)
        .filter(|(_, r)| {
            let speed = portable::hypot(r.u_mps, r.v_mps);
            moved |= speed >= 1.0;
            moved && speed < max_speed_mps
        })
        .fold((0.0, 0.0, 0usize), |(x, y, n), (s, _)| {
            (x + s.ax_mps2, y + s.ay_mps2, n + 1)
        });
    if n == 0 {
        ([f64::NAN; 2], 0)
    } else {
        ([sx / n as f64, sy / n as f64], n)
    }
}

/// RMS of the wrapped heading error of the IMU stream against the reference
/// while it moves at ≥ `min_speed_mps` (where the course is the heading) [rad].
pub fn heading_error_rms_rad(
    imu: &[ImuSample],
    reference: &[TruthSample],
    min_speed_mps: f64,
) -> f64 {
    rms(paired(imu, reference)
        .filter(|(s, r)| {
            s.psi_rad.is_finite() && portable::hypot(r.u_mps, r.v_mps) >= min_speed_mps
        })
        .map(|(s, r)| wrap_angle(s.psi_rad - r.psi_rad)))
}

/// The sensor description the estimators get, and where each value came from.
#[derive(Debug, Clone, PartialEq)]
pub struct AssumedNoise {
    /// What the estimators are built for.
    pub noise: SensorNoise,
    /// One line per source, for the output.
    pub provenance: Vec<String>,
}

/// Everything the replay measured about the front end's IMU stream.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImuFacts {
    /// σ over the static window (None without one).
    pub static_noise: Option<ImuNoiseEstimate>,
    /// The static window \[s\].
    pub static_window_s: Option<[f64; 2]>,
    /// In-motion residual against the reference.
    pub residual: ImuNoiseEstimate,
    /// Heading error RMS of the stream against the reference while moving \[rad\].
    pub heading_error_rms_rad: f64,
    /// Mean IMU − reference specific force (a_x, a_y) while driving straight
    /// (≥ 5 m/s, |r| < 2 °/s): an accelerometer bias the static start did
    /// not show (road camber, a different attitude than the parking spot) [m/s²].
    pub straight_bias_mps2: [f64; 2],
    /// Samples behind `straight_bias_mps2`.
    pub straight_samples: usize,
    /// Mean levelled (a_x, a_y) at the stops after the car first moved
    /// (reference speed < 0.1 m/s): a stop on a slope reads g·sin θ, which
    /// no grade compensation removes (θ is undefined at rest) [m/s²].
    pub stop_mean_mps2: [f64; 2],
    /// Time stopped behind `stop_mean_mps2` \[s\].
    pub stop_duration_s: f64,
    /// Largest |r| of the IMU stream [rad/s].
    pub max_yaw_rate_radps: f64,
}

impl ImuFacts {
    /// Measures the stream of `data`.
    pub fn measure(data: &ReplayData, reference_at_imu: &[TruthSample]) -> Self {
        let static_window_s = data.report.static_window_s;
        let straight = straight_bias(
            &data.imu,
            reference_at_imu,
            STRAIGHT_MIN_SPEED_MPS,
            STRAIGHT_MAX_YAW_RATE_RADPS,
        );
        let stops = stop_mean(&data.imu, reference_at_imu, STOP_MAX_SPEED_MPS);
        Self {
            // The static window lies before the estimators' start.
            static_noise: static_window_s.map(|w| static_imu_noise(&data.imu_before_start, w)),
            static_window_s,
            residual: residual_imu_noise(&data.imu, reference_at_imu, RESIDUAL_MIN_SPEED_MPS),
            heading_error_rms_rad: heading_error_rms_rad(
                &data.imu,
                reference_at_imu,
                HEADING_CHECK_MIN_SPEED_MPS,
            ),
            straight_bias_mps2: straight.0,
            straight_samples: straight.1,
            stop_mean_mps2: stops.0,
            stop_duration_s: stops.1 as f64 / data.report.imu_rate_hz,
            max_yaw_rate_radps: data.imu.iter().map(|s| s.r_radps.abs()).fold(0.0, f64::max),
        }
    }
}

/// The [`SensorNoise`] the estimators assume (see the module docs).
pub fn assumed_noise(
    params: &ReplayParams,
    facts: &ImuFacts,
    imu_rate_hz: f64,
) -> std::result::Result<AssumedNoise, UsageError> {
    let spec = SensorNoise::default();
    let mut provenance = Vec::new();
    let gm = params.gauss_markov.map_or(0.0, |g| g.0);
    let gnss_sigma_m = portable::hypot(params.gnss_sigma_m, gm);
    provenance.push(if params.gauss_markov.is_some() {
        format!(
            "GNSS σ {gnss_sigma_m:.3} m = √({}² + {gm}²): the injected white and Gauss–Markov σ (the estimators model it as white)",
            params.gnss_sigma_m
        )
    } else {
        format!("GNSS σ {gnss_sigma_m} m: the injected white noise")
    });
    let (accel, gyro) = match (params.imu_noise, facts.static_noise, facts.static_window_s) {
        (ImuNoiseChoice::Static, Some(s), Some(w))
            if s.accel_sigma_mps2 > 0.0 && s.gyro_sigma_radps > 0.0 =>
        {
            provenance.push(format!(
                "accelerometer σ {:.4} m/s², gyro σ {:.4} °/s: estimated from the static window {:.2}–{:.2} s ({} samples at {imu_rate_hz} Hz)",
                s.accel_sigma_mps2,
                s.gyro_sigma_radps.to_degrees(),
                w[0],
                w[1],
                s.samples
            ));
            (s.accel_sigma_mps2, s.gyro_sigma_radps)
        }
        (ImuNoiseChoice::Static, _, _) => {
            return Err(UsageError(
                "--imu-noise static: the log has no usable static window (or its σ is 0); use --imu-noise residual or spec".into(),
            ))
        }
        (ImuNoiseChoice::Residual, _, _) => {
            let r = facts.residual;
            if !(r.accel_sigma_mps2 > 0.0 && r.gyro_sigma_radps > 0.0) {
                return Err(UsageError(format!(
                    "--imu-noise residual: no reference samples at ≥ {RESIDUAL_MIN_SPEED_MPS} m/s to estimate it from"
                )));
            }
            provenance.push(format!(
                "accelerometer σ {:.4} m/s², gyro σ {:.4} °/s: RMS of IMU − reference at ≥ {RESIDUAL_MIN_SPEED_MPS} m/s ({} samples; semi-synthetic: uses the reference)",
                r.accel_sigma_mps2,
                r.gyro_sigma_radps.to_degrees(),
                r.samples
            ));
            (r.accel_sigma_mps2, r.gyro_sigma_radps)
        }
        (ImuNoiseChoice::Spec, _, _) => {
            provenance.push(format!(
                "accelerometer σ {} m/s², gyro σ {:.1} °/s: SPEC Table 3 defaults",
                spec.accel_sigma_mps2,
                spec.gyro_sigma_radps.to_degrees()
            ));
            (spec.accel_sigma_mps2, spec.gyro_sigma_radps)
        }
    };
    let accel = match params.accel_sigma_mps2 {
        Some(a) => {
            provenance.push(format!(
                "accelerometer σ {a} m/s²: --accel-sigma (replaces the above)"
            ));
            a
        }
        None => accel,
    };
    let gyro = match params.gyro_sigma_dps {
        Some(g) => {
            provenance.push(format!(
                "gyro σ {g} °/s: --gyro-sigma-dps (replaces the above)"
            ));
            g.to_radians()
        }
        None => gyro,
    };
    provenance.push(match params.heading {
        HeadingChoice::Gyro => format!(
            "heading σ {}°: --heading-sigma-deg (SPEC Table 3 default 5°; the gyro heading's error is a slow drift, not white noise)",
            params.heading_sigma_deg
        ),
        HeadingChoice::Reference => format!(
            "heading σ {}°: the noise added to the reference heading",
            params.heading_sigma_deg
        ),
    });
    Ok(AssumedNoise {
        noise: SensorNoise {
            gnss_sigma_m,
            gnss_rate_hz: params.gnss_rate_hz,
            heading_sigma_rad: params.heading_sigma_deg.to_radians(),
            gyro_sigma_radps: gyro,
            accel_sigma_mps2: accel,
            imu_rate_hz,
        },
        provenance,
    })
}
