//! The three-axis constant-acceleration model (SPEC §3.6, thesis eq 12)
//! shared by the cascade's body filter and the `naive-ca` baseline: the
//! per-axis chains (position, rate, acceleration) of x, y, ψ, their
//! transition F(dt) and process noise Q(dt). State index `3·order + axis`.

use nalgebra::{Matrix3, SMatrix, Vector3};

/// The body filter's state-transition model (SPEC §3.6, eq 12).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Deserialize, serde::Serialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
pub enum BodyModel {
    /// Eq 12 as printed: F = [[I, dt·I, 0], [0, I, dt·I], [0, 0, I]] (no ½dt² terms).
    #[default]
    Thesis,
    /// The exact constant-acceleration model: the ½dt²·I block added.
    SecondOrder,
}

/// Process noise of the 9-state body filter (SPEC §3.6: not given in the
/// thesis; configurable, defaults tuned by `examples/tune_q.rs`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum BodyProcessNoise {
    /// Q = diag(density)·dt, one spectral density per state in the state order
    /// [x_r, y_r, ψ, u, v, r, a_x, a_y, α] (units: state unit² per second).
    Diagonal {
        /// Per-state densities.
        density: [f64; 9],
    },
    /// Continuous white jerk per axis (x, y, ψ) with spectral density q, the
    /// standard constant-acceleration discretisation per axis:
    /// q·[[dt⁵/20, dt⁴/8, dt³/6], [dt⁴/8, dt³/3, dt²/2], [dt³/6, dt²/2, dt]]
    /// (units m²/s⁵, m²/s⁵, rad²/s⁵).
    WhiteJerk {
        /// Jerk densities of the x, y and ψ axes.
        jerk_psd: [f64; 3],
    },
}

impl BodyProcessNoise {
    /// The tuned default (crate README, "Choosing Q"; `examples/tune_q.rs`):
    /// white jerk with q = 0.003 m²/s⁵ on the x and y axes and 1e-6 rad²/s⁵
    /// on the heading axis.
    ///
    /// Chosen over held-back seeds 1000–1019 of the three thesis scenarios
    /// (60 runs): the linear value minimises the mean body-frame velocity RMSE
    /// (0.958 m/s) over a grid of 17 white-jerk values (1e-7…100) and 75
    /// per-state diagonal triples (best diagonal 0.968 m/s). The heading axis
    /// does not affect velocity and its RMSE falls monotonically towards zero
    /// noise on these scenarios, so it is the grid value whose mean heading
    /// NEES is closest to 1 (0.97).
    pub const TUNED: Self = Self::WhiteJerk {
        jerk_psd: [0.003, 0.003, 1e-6],
    };

    /// Every density multiplied by `scale` (the tuning grid's axis).
    pub fn scaled(self, scale: f64) -> Self {
        match self {
            Self::Diagonal { density } => Self::Diagonal {
                density: density.map(|q| q * scale),
            },
            Self::WhiteJerk { jerk_psd } => Self::WhiteJerk {
                jerk_psd: jerk_psd.map(|q| q * scale),
            },
        }
    }
}

impl Default for BodyProcessNoise {
    /// [`BodyProcessNoise::TUNED`].
    fn default() -> Self {
        Self::TUNED
    }
}

/// A 9×9 matrix over [x, y, ψ, ẋ, ẏ, ψ̇, ẍ, ÿ, ψ̈] (the body filter's
/// `BodyCov`).
pub type CaMatrix = SMatrix<f64, 9, 9>;

/// One axis's transition: [[1, dt, c], [0, 1, dt], [0, 0, 1]] with c = 0 (thesis
/// eq 12) or ½dt² (second order).
pub(crate) fn axis_transition(dt_s: f64, model: BodyModel) -> Matrix3<f64> {
    let c = match model {
        BodyModel::Thesis => 0.0,
        BodyModel::SecondOrder => 0.5 * dt_s * dt_s,
    };
    Matrix3::new(1.0, dt_s, c, 0.0, 1.0, dt_s, 0.0, 0.0, 1.0)
}

/// One axis's process noise block over (position, rate, acceleration).
pub(crate) fn axis_noise(q: &BodyProcessNoise, axis: usize, dt_s: f64) -> Matrix3<f64> {
    match q {
        BodyProcessNoise::Diagonal { density } => Matrix3::from_diagonal(
            &(Vector3::new(density[axis], density[3 + axis], density[6 + axis]) * dt_s),
        ),
        BodyProcessNoise::WhiteJerk { jerk_psd } => {
            let q = jerk_psd[axis];
            let (t, t2) = (dt_s, dt_s * dt_s);
            let (t3, t4, t5) = (t2 * t, t2 * t2, t2 * t2 * t);
            Matrix3::new(
                t5 / 20.0,
                t4 / 8.0,
                t3 / 6.0,
                t4 / 8.0,
                t3 / 3.0,
                t2 / 2.0,
                t3 / 6.0,
                t2 / 2.0,
                t,
            ) * q
        }
    }
}

/// The full 9×9 transition F(dt) = [[I₃, dt·I₃, c·I₃], [0, I₃, dt·I₃], [0, 0, I₃]]
/// (SPEC §3.6; c = 0 for the thesis model, ½dt² for the second-order one).
pub fn body_transition(dt_s: f64, model: BodyModel) -> CaMatrix {
    let a = axis_transition(dt_s, model);
    let mut f = CaMatrix::zeros();
    for axis in 0..3 {
        for o in 0..3 {
            for p in 0..3 {
                f[(3 * o + axis, 3 * p + axis)] = a[(o, p)];
            }
        }
    }
    f
}

/// The full 9×9 process noise Q(dt).
pub fn body_process_noise(q: &BodyProcessNoise, dt_s: f64) -> CaMatrix {
    let mut out = CaMatrix::zeros();
    for axis in 0..3 {
        let b = axis_noise(q, axis, dt_s);
        for o in 0..3 {
            for p in 0..3 {
                out[(3 * o + axis, 3 * p + axis)] = b[(o, p)];
            }
        }
    }
    out
}
