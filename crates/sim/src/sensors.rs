//! Sensor models (SPEC §2, thesis Table 3): GNSS and IMU measurements from truth.
//!
//! Each noise source draws from its own stream (see [`crate::rng`]), and the
//! number of draws per sample of a source is fixed whatever the other
//! settings are (a dropped fix still draws its noise), so common random
//! numbers hold across sweep cells.

use rand::Rng;
use rand_chacha::ChaCha20Rng;
use vdbench_types::portable;
use vdbench_types::PortableNormal;
use vdbench_types::{wrap_angle, GnssFix, ImuSample, TruthSample};

use crate::params::{GnssParams, ImuParams, Outage};
use crate::rng::{self, stream};

fn normal(rng: &mut ChaCha20Rng) -> f64 {
    rng.sample(PortableNormal)
}

/// Exact discretisation of a first-order Gauss–Markov process over a sample
/// interval T: e' = φ e + σ √(1 − φ²) w with φ = exp(−T/τ), so that the
/// stationary standard deviation stays σ and the autocorrelation at lag τ is e⁻¹.
#[derive(Debug, Clone, Copy)]
pub(crate) struct GaussMarkov {
    phi: f64,
    sigma: f64,
    innovation_sigma: f64,
}

impl GaussMarkov {
    pub(crate) fn new(sigma: f64, tau_s: f64, period_s: f64) -> Self {
        let phi = portable::exp(-period_s / tau_s);
        Self {
            phi,
            sigma,
            innovation_sigma: sigma * (1.0 - phi * phi).sqrt(),
        }
    }

    /// A draw from the stationary distribution N(0, σ²).
    pub(crate) fn start(&self, w: f64) -> f64 {
        self.sigma * w
    }

    /// One sample interval later, given a standard-normal draw `w`.
    pub(crate) fn next(&self, e: f64, w: f64) -> f64 {
        self.phi * e + self.innovation_sigma * w
    }
}

/// The GNSS receiver: white noise, optional Gauss–Markov error, outliers, outages.
pub(crate) struct GnssModel<'a> {
    sigma_m: f64,
    noise: ChaCha20Rng,
    gm: Option<(GaussMarkov, ChaCha20Rng, [f64; 2])>,
    outliers: Option<(f64, f64, ChaCha20Rng)>,
    outages: &'a [Outage],
    fixes_seen: u64,
}

impl<'a> GnssModel<'a> {
    pub(crate) fn new(p: &'a GnssParams, seed: u64) -> Self {
        let period = 1.0 / p.rate_hz;
        Self {
            sigma_m: p.sigma_m,
            noise: stream(seed, rng::STREAM_GNSS_NOISE),
            gm: p.gauss_markov.as_ref().map(|g| {
                (
                    GaussMarkov::new(g.sigma_m, g.tau_s, period),
                    stream(seed, rng::STREAM_GNSS_GAUSS_MARKOV),
                    [0.0; 2],
                )
            }),
            outliers: p.outliers.as_ref().map(|o| {
                (
                    o.probability,
                    o.magnitude_m,
                    stream(seed, rng::STREAM_GNSS_OUTLIERS),
                )
            }),
            outages: &p.outages,
            fixes_seen: 0,
        }
    }

    /// The fix at nominal sample time `t_s`, or `None` inside an outage.
    pub(crate) fn measure(&mut self, t_s: f64, truth: &TruthSample) -> Option<GnssFix> {
        let mut ex = self.sigma_m * normal(&mut self.noise);
        let mut ey = self.sigma_m * normal(&mut self.noise);
        if let Some((gm, rng, e)) = &mut self.gm {
            let (wx, wy) = (normal(rng), normal(rng));
            *e = if self.fixes_seen == 0 {
                [gm.start(wx), gm.start(wy)]
            } else {
                [gm.next(e[0], wx), gm.next(e[1], wy)]
            };
            ex += e[0];
            ey += e[1];
        }
        if let Some((p, magnitude, rng)) = &mut self.outliers {
            // Both draws every fix, so the direction stream never shifts with p.
            let occur: f64 = rng.gen();
            let angle = std::f64::consts::TAU * rng.gen::<f64>();
            if occur < *p {
                let (s, c) = portable::sin_cos(angle);
                ex += *magnitude * c;
                ey += *magnitude * s;
            }
        }
        self.fixes_seen += 1;
        let dropped = self
            .outages
            .iter()
            .any(|o| o.t_start_s <= t_s && t_s < o.t_end_s);
        (!dropped).then_some(GnssFix {
            t_s,
            x_m: truth.x_m + ex,
            y_m: truth.y_m + ey,
            vel_enu_mps: None,
            sigma_m: None,
        })
    }
}

/// The IMU: AHRS heading, gyro and accelerometer with optional biases.
pub(crate) struct ImuModel {
    heading_sigma: f64,
    gyro_sigma: f64,
    accel_sigma: f64,
    heading: ChaCha20Rng,
    gyro: ChaCha20Rng,
    accel: ChaCha20Rng,
    /// Current biases: accel (x, y), gyro.
    accel_bias: [f64; 2],
    gyro_bias: f64,
    /// Random-walk step σ = q √T per sample, and their streams.
    accel_rw: Option<(f64, ChaCha20Rng)>,
    gyro_rw: Option<(f64, ChaCha20Rng)>,
}

impl ImuModel {
    pub(crate) fn new(p: &ImuParams, seed: u64) -> Self {
        let sqrt_period = (1.0 / p.rate_hz).sqrt();
        let (accel_bias, gyro_bias, accel_rw, gyro_rw) = match &p.bias {
            None => ([0.0; 2], 0.0, None, None),
            Some(b) => (
                b.accel_bias_mps2,
                b.gyro_bias_radps,
                (b.accel_bias_rw_mps2_per_sqrt_s > 0.0).then(|| {
                    (
                        b.accel_bias_rw_mps2_per_sqrt_s * sqrt_period,
                        stream(seed, rng::STREAM_IMU_ACCEL_BIAS_RW),
                    )
                }),
                (b.gyro_bias_rw_radps_per_sqrt_s > 0.0).then(|| {
                    (
                        b.gyro_bias_rw_radps_per_sqrt_s * sqrt_period,
                        stream(seed, rng::STREAM_IMU_GYRO_BIAS_RW),
                    )
                }),
            ),
        };
        Self {
            heading_sigma: p.heading_sigma_rad,
            gyro_sigma: p.gyro_sigma_radps,
            accel_sigma: p.accel_sigma_mps2,
            heading: stream(seed, rng::STREAM_IMU_HEADING),
            gyro: stream(seed, rng::STREAM_IMU_GYRO),
            accel: stream(seed, rng::STREAM_IMU_ACCEL),
            accel_bias,
            gyro_bias,
            accel_rw,
            gyro_rw,
        }
    }

    /// The sample at `t_s`; the biases then walk one IMU period on.
    pub(crate) fn measure(&mut self, t_s: f64, truth: &TruthSample) -> ImuSample {
        let psi = wrap_angle(truth.psi_rad + self.heading_sigma * normal(&mut self.heading));
        let r = truth.r_radps + self.gyro_sigma * normal(&mut self.gyro) + self.gyro_bias;
        let ax = truth.ax_mps2 + self.accel_sigma * normal(&mut self.accel) + self.accel_bias[0];
        let ay = truth.ay_mps2 + self.accel_sigma * normal(&mut self.accel) + self.accel_bias[1];
        if let Some((step, rng)) = &mut self.gyro_rw {
            self.gyro_bias += *step * normal(rng);
        }
        if let Some((step, rng)) = &mut self.accel_rw {
            self.accel_bias[0] += *step * normal(rng);
            self.accel_bias[1] += *step * normal(rng);
        }
        ImuSample {
            t_s,
            psi_rad: psi,
            r_radps: r,
            ax_mps2: ax,
            ay_mps2: ay,
            imu3d: None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gauss_markov_exact_discretisation_by_hand() {
        // T = τ: φ = e⁻¹ = 0.36788, innovation σ = 2 √(1 − e⁻²) = 1.859747.
        let gm = GaussMarkov::new(2.0, 5.0, 5.0);
        assert!((gm.phi - portable::exp(-1f64)).abs() < 1e-15);
        assert!((gm.innovation_sigma - 1.859_746_990_064_387_5).abs() < 1e-12);
        assert_eq!(gm.start(0.5), 1.0);
        // e' = φ·1 + 1.859747·(−1) = −1.491868
        assert!((gm.next(1.0, -1.0) - (-1.491_867_548_892_945_2)).abs() < 1e-12);
        // Stationarity: φ²σ² + innovation² = σ².
        let stationary = portable::sq(gm.phi) * 4.0 + portable::sq(gm.innovation_sigma);
        assert!((stationary - 4.0).abs() < 1e-14);
    }

    #[test]
    fn zero_sigma_sensors_read_truth_exactly() {
        let truth = TruthSample {
            t_s: 1.0,
            x_m: 3.0,
            y_m: -4.0,
            psi_rad: 0.5,
            r_radps: 0.2,
            ax_mps2: 0.1,
            ay_mps2: -0.3,
            ..TruthSample::default()
        };
        let gp = GnssParams {
            sigma_m: 0.0,
            ..GnssParams::default()
        };
        let fix = GnssModel::new(&gp, 1).measure(1.0, &truth).unwrap();
        assert_eq!((fix.t_s, fix.x_m, fix.y_m), (1.0, 3.0, -4.0));
        let ip = ImuParams {
            heading_sigma_rad: 0.0,
            gyro_sigma_radps: 0.0,
            accel_sigma_mps2: 0.0,
            ..ImuParams::default()
        };
        let s = ImuModel::new(&ip, 1).measure(1.0, &truth);
        assert_eq!(
            (s.psi_rad, s.r_radps, s.ax_mps2, s.ay_mps2),
            (0.5, 0.2, 0.1, -0.3)
        );
    }

    #[test]
    fn constant_biases_add_and_heading_wraps() {
        let truth = TruthSample {
            psi_rad: 3.1,
            ..TruthSample::default()
        };
        let ip = ImuParams {
            heading_sigma_rad: 0.0,
            gyro_sigma_radps: 0.0,
            accel_sigma_mps2: 0.0,
            bias: Some(crate::params::ImuBiasParams {
                accel_bias_mps2: [0.1, -0.2],
                gyro_bias_radps: 0.01,
                ..Default::default()
            }),
            ..ImuParams::default()
        };
        let mut imu = ImuModel::new(&ip, 1);
        for _ in 0..3 {
            let s = imu.measure(0.0, &truth);
            assert_eq!((s.r_radps, s.ax_mps2, s.ay_mps2), (0.01, 0.1, -0.2));
            assert_eq!(s.psi_rad, 3.1);
        }
        let truth = TruthSample {
            psi_rad: 3.2,
            ..TruthSample::default()
        };
        let s = imu.measure(0.0, &truth);
        assert!((s.psi_rad - (3.2 - std::f64::consts::TAU)).abs() < 1e-15);
    }
}
