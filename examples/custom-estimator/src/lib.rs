//! A user's own estimator, in Rust: a constant-velocity Kalman filter that
//! implements [`vdbench_estimator::Estimator`], and the
//! [`vdbench_estimator::EstimatorFactory`] that lets the sweep engine build
//! it for every run next to the built-in estimators (see
//! `examples/sweep_with_builtins.rs`).
//!
//! State (map frame): `[x, y, vx, vy]` with white-noise acceleration of
//! power spectral density `q_accel_m2ps3` per axis; GNSS updates the
//! position; heading and yaw rate are the IMU's; velocity is reported in the
//! body frame. The arithmetic follows `examples/external/cv_kf.py` loop for
//! loop, so the Python process and this type give the same bits: the
//! end-to-end tests use it as the known result of the Python example.
#![warn(missing_docs)]

use vdbench_estimator::{Estimator, EstimatorFactory, RunInfo, SensorNoise};
use vdbench_types::portable;
use vdbench_types::{Estimate, GnssFix, ImuSample};

/// Initial velocity σ per axis \[m/s\] (as `INIT_VEL_SIGMA_MPS` in cv_kf.py).
pub const INIT_VEL_SIGMA_MPS: f64 = 2.0;
/// Default acceleration PSD \[m²/s³\] (as `Q_ACCEL` in cv_kf.py).
pub const DEFAULT_Q_ACCEL_M2PS3: f64 = 0.5;

type M4 = [[f64; 4]; 4];

/// `a · b` with the summation order of cv_kf.py's `matmul`.
fn matmul<const N: usize, const M: usize, const P: usize>(
    a: &[[f64; M]; N],
    b: &[[f64; P]; M],
) -> [[f64; P]; N] {
    let mut out = [[0.0; P]; N];
    for i in 0..N {
        for j in 0..P {
            let mut acc = 0.0;
            for k in 0..M {
                acc += a[i][k] * b[k][j];
            }
            out[i][j] = acc;
        }
    }
    out
}

fn transpose<const N: usize, const M: usize>(a: &[[f64; M]; N]) -> [[f64; N]; M] {
    let mut out = [[0.0; N]; M];
    for (i, row) in a.iter().enumerate() {
        for (j, v) in row.iter().enumerate() {
            out[j][i] = *v;
        }
    }
    out
}

/// The constant-velocity Kalman filter (see the crate docs).
#[derive(Debug, Clone)]
pub struct CvKf {
    q: f64,
    r: f64,
    heading_var: f64,
    gyro_var: f64,
    state: Option<([f64; 4], M4)>,
    t_s: f64,
    /// A fix arrived since the last IMU sample (the estimate's `fresh_gnss`).
    fresh: bool,
}

impl CvKf {
    /// A filter with acceleration PSD `q_accel_m2ps3` for sensors `noise`.
    pub fn new(q_accel_m2ps3: f64, noise: &SensorNoise) -> Self {
        Self {
            q: q_accel_m2ps3,
            r: noise.gnss_sigma_m * noise.gnss_sigma_m,
            heading_var: portable::sq(noise.heading_sigma_rad),
            gyro_var: portable::sq(noise.gyro_sigma_radps),
            state: None,
            t_s: 0.0,
            fresh: false,
        }
    }

    fn predict(&mut self, t_s: f64) {
        let dt = t_s - self.t_s;
        self.t_s = t_s;
        let Some((s, p)) = &mut self.state else {
            return;
        };
        if dt <= 0.0 {
            return;
        }
        let f = [
            [1.0, 0.0, dt, 0.0],
            [0.0, 1.0, 0.0, dt],
            [0.0, 0.0, 1.0, 0.0],
            [0.0, 0.0, 0.0, 1.0],
        ];
        *s = [s[0] + dt * s[2], s[1] + dt * s[3], s[2], s[3]];
        let mut pn = matmul(&matmul(&f, p), &transpose(&f));
        let q = self.q;
        let (a, b, c) = (q * dt * dt * dt / 3.0, q * dt * dt / 2.0, q * dt);
        for (i, j, v) in [
            (0, 0, a),
            (1, 1, a),
            (0, 2, b),
            (2, 0, b),
            (1, 3, b),
            (3, 1, b),
            (2, 2, c),
            (3, 3, c),
        ] {
            pn[i][j] += v;
        }
        *p = pn;
    }
}

impl Estimator for CvKf {
    fn name(&self) -> &str {
        "cv-kf"
    }

    fn on_gnss(&mut self, fix: &GnssFix) {
        self.fresh = true;
        if self.state.is_none() {
            let v0 = INIT_VEL_SIGMA_MPS * INIT_VEL_SIGMA_MPS;
            let r = self.r;
            let p = [
                [r, 0.0, 0.0, 0.0],
                [0.0, r, 0.0, 0.0],
                [0.0, 0.0, v0, 0.0],
                [0.0, 0.0, 0.0, v0],
            ];
            self.state = Some(([fix.x_m, fix.y_m, 0.0, 0.0], p));
            self.t_s = fix.t_s;
            return;
        }
        self.predict(fix.t_s);
        let r = self.r;
        let Some((s, p)) = &mut self.state else {
            return;
        };
        let (s00, s01) = (p[0][0] + r, p[0][1]);
        let (s10, s11) = (p[1][0], p[1][1] + r);
        let det = s00 * s11 - s01 * s10;
        let si = [[s11 / det, -s01 / det], [-s10 / det, s00 / det]];
        let ph: [[f64; 2]; 4] = std::array::from_fn(|i| [p[i][0], p[i][1]]);
        let k = matmul(&ph, &si); // P Hᵀ S⁻¹
        let innov = [fix.x_m - s[0], fix.y_m - s[1]];
        *s = std::array::from_fn(|i| s[i] + (k[i][0] * innov[0] + k[i][1] * innov[1]));
        let hp = [p[0], p[1]];
        let khp = matmul(&k, &hp);
        *p = std::array::from_fn(|i| std::array::from_fn(|j| p[i][j] - khp[i][j]));
    }

    fn on_imu(&mut self, imu: &ImuSample) -> Option<Estimate> {
        if self.state.is_none() {
            self.fresh = false;
            return None;
        }
        self.predict(imu.t_s);
        let (s, p) = self.state.as_ref()?;
        let psi = if imu.psi_rad.is_nan() {
            portable::atan2(s[3], s[2])
        } else {
            imu.psi_rad
        };
        let (sn, cs) = (portable::sin(psi), portable::cos(psi));
        let rot = [[cs, sn], [-sn, cs]]; // R(ψ)ᵀ
        let pv = [[p[2][2], p[2][3]], [p[3][2], p[3][3]]];
        let pb = matmul(&matmul(&rot, &pv), &transpose(&rot));
        let mut e = Estimate::nan(imu.t_s);
        e.x_m = s[0];
        e.y_m = s[1];
        e.psi_rad = psi;
        e.u_mps = cs * s[2] + sn * s[3];
        e.v_mps = -sn * s[2] + cs * s[3];
        e.r_radps = imu.r_radps;
        e.pos_cov = [[p[0][0], p[0][1]], [p[0][1], p[1][1]]];
        e.vel_cov = [[pb[0][0], pb[0][1]], [pb[0][1], pb[1][1]]];
        e.psi_var = self.heading_var;
        e.r_var = self.gyro_var;
        e.fresh_gnss = std::mem::take(&mut self.fresh);
        Some(e)
    }
}

/// Builds a fresh [`CvKf`] for every run: what
/// [`vdbench_estimator::EstimatorConfig::Custom`] needs.
#[derive(Debug, Clone, PartialEq)]
pub struct CvKfFactory {
    /// Acceleration PSD \[m²/s³\].
    pub q_accel_m2ps3: f64,
}

impl EstimatorFactory for CvKfFactory {
    fn build(&self, noise: &SensorNoise, _run: &RunInfo) -> Box<dyn Estimator> {
        Box::new(CvKf::new(self.q_accel_m2ps3, noise))
    }
    fn describe(&self) -> String {
        format!("cv-kf q_accel_m2ps3={}", self.q_accel_m2ps3)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The first rows of cv_kf.py on a hand-made stream (printed by
    /// `python3 examples/external/cv_kf.py` on the same lines, values
    /// checked by hand: P_xx(0.05) = 6.25 + 2·0.05·0 + 0.05²·4 + q·0.05³/3).
    #[test]
    fn matches_the_python_rows() {
        let noise = SensorNoise {
            heading_sigma_rad: 0.08,
            gyro_sigma_radps: 0.08,
            ..SensorNoise::default()
        };
        let mut kf = CvKf::new(0.5, &noise);
        let imu = |t_s| ImuSample {
            t_s,
            psi_rad: 0.1,
            r_radps: 0.01,
            ax_mps2: 0.0,
            ay_mps2: 0.0,
            imu3d: None,
        };
        assert!(kf.on_imu(&imu(0.0)).is_none());
        kf.on_gnss(&GnssFix::position(0.0, 1.0, 2.0));
        let e = kf.on_imu(&imu(0.05)).expect("initialised");
        let by_hand = 6.25 + 0.05 * 0.05 * 4.0 + 0.5 * portable::powi(0.05f64, 3) / 3.0;
        assert!((e.pos_cov[0][0] - by_hand).abs() < 1e-12);
        assert_eq!(e.pos_cov[0][0], 6.260020833333333);
        kf.on_imu(&imu(0.1));
        kf.on_gnss(&GnssFix::position(1.0, 2.0, 2.0));
        let e = kf.on_imu(&imu(1.0)).expect("estimate");
        assert_eq!(e.x_m, 1.625);
        assert_eq!(e.u_mps, 0.25372606214589666);
        assert_eq!(e.v_mps, -0.025457521244941186);
        assert_eq!(e.vel_cov[0][0], 3.416250000000001);
    }
}
