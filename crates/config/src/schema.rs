//! The scenario file as written (SPEC §7): plain serde structs, one per TOML
//! table, every key named with its unit, angles in degrees for humans.
//!
//! Unknown keys are errors (`deny_unknown_fields`). Keys left out take the
//! values in [`super::defaults`]. These structs are never used by the
//! simulator or the estimators directly: [`super::load_scenario_str`] checks
//! them and converts them (degrees → radians) into the libraries' parameter
//! structs.

use super::defaults as d;
use super::estimators::EstimatorsTable;
use serde::{Deserialize, Serialize};

/// A whole scenario file.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ScenarioFile {
    /// Scenario name, used for output directory names (`results/runs/<name>/`).
    /// Required.
    pub name: String,
    /// Free text shown by `vdbench check`. Default empty.
    #[serde(default)]
    pub description: String,
    /// `[vehicle]`.
    #[serde(default)]
    pub vehicle: VehicleTable,
    /// `[[forcing]]` segments (overlapping segments add). Default none.
    #[serde(default)]
    pub forcing: Vec<ForcingTable>,
    /// `[initial]`.
    #[serde(default)]
    pub initial: InitialTable,
    /// `[sim]`.
    #[serde(default)]
    pub sim: SimTable,
    /// `[gnss]`.
    #[serde(default)]
    pub gnss: GnssTable,
    /// `[imu]`.
    #[serde(default)]
    pub imu: ImuTable,
    /// `[metrics]`.
    #[serde(default)]
    pub metrics: MetricsTable,
    /// `[estimators]`.
    #[serde(default)]
    pub estimators: EstimatorsTable,
    /// `[replay]`: the replay front end's settings (read by `vdbench replay
    /// --config` only).
    #[serde(default)]
    pub replay: crate::replay_table::ReplayTable,
}

/// `[vehicle]`: the planar rigid body of SPEC §2.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(default, deny_unknown_fields)]
pub struct VehicleTable {
    /// Mass m \[kg\].
    pub mass_kg: f64,
    /// Yaw inertia I \[kg·m²\].
    pub inertia_kgm2: f64,
    /// Linear surge damping bx \[N·s/m\].
    pub damping_surge_nspm: f64,
    /// Linear sway damping by \[N·s/m\].
    pub damping_sway_nspm: f64,
    /// Linear yaw damping bψ \[N·m·s/rad\].
    pub damping_yaw_nmsprad: f64,
    /// Include the rotating-frame terms (−r v, +r u).
    pub coriolis: bool,
    /// `[vehicle.force_noise]`: optional process noise, a random-walk
    /// disturbance force (`vdbench_sim::ForceNoiseParams`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub force_noise: Option<ForceNoiseTable>,
}

/// `[vehicle.force_noise]`: random-walk intensities of the disturbance
/// force; left-out keys are 0.
#[derive(Debug, Clone, PartialEq, Default, Deserialize, Serialize)]
#[serde(default, deny_unknown_fields)]
pub struct ForceNoiseTable {
    /// Surge force random walk \[N/√s\].
    pub fx_rw_n_per_sqrt_s: f64,
    /// Sway force random walk \[N/√s\].
    pub fy_rw_n_per_sqrt_s: f64,
    /// Yaw moment random walk \[N·m/√s\].
    pub mz_rw_nm_per_sqrt_s: f64,
}

impl Default for VehicleTable {
    fn default() -> Self {
        Self {
            mass_kg: d::MASS_KG,
            inertia_kgm2: d::INERTIA_KGM2,
            damping_surge_nspm: d::DAMPING_SURGE_NSPM,
            damping_sway_nspm: d::DAMPING_SWAY_NSPM,
            damping_yaw_nmsprad: d::DAMPING_YAW_NMSPRAD,
            coriolis: d::CORIOLIS,
            force_noise: None,
        }
    }
}

/// One `[[forcing]]` segment: constant body-frame force and moment on
/// `t_start_s ≤ t < t_end_s`.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ForcingTable {
    /// Segment start \[s\]. Required.
    pub t_start_s: f64,
    /// Segment end (exclusive) \[s\]. Required.
    pub t_end_s: f64,
    /// Body-x force Fx \[N\]. Default 0.
    #[serde(default)]
    pub fx_n: f64,
    /// Body-y force Fy \[N\]. Default 0.
    #[serde(default)]
    pub fy_n: f64,
    /// Yaw moment Mz \[N·m\]. Default 0.
    #[serde(default)]
    pub mz_nm: f64,
}

/// `[initial]`: the state at t = 0.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(default, deny_unknown_fields)]
pub struct InitialTable {
    /// Map x \[m\].
    pub x_m: f64,
    /// Map y \[m\].
    pub y_m: f64,
    /// Heading ψ \[°\], counter-clockwise from map x (east).
    pub psi_deg: f64,
    /// Surge u \[m/s\].
    pub u_mps: f64,
    /// Sway v \[m/s\].
    pub v_mps: f64,
    /// Yaw rate r \[°/s\].
    pub r_dps: f64,
}

impl Default for InitialTable {
    fn default() -> Self {
        Self {
            x_m: d::INITIAL,
            y_m: d::INITIAL,
            psi_deg: d::INITIAL,
            u_mps: d::INITIAL,
            v_mps: d::INITIAL,
            r_dps: d::INITIAL,
        }
    }
}

/// `[sim]`: integration settings.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(default, deny_unknown_fields)]
pub struct SimTable {
    /// Euler step \[s\]; must not exceed a sensor period.
    pub dt_s: f64,
    /// Simulated duration \[s\]; sensors sample at t = k / rate while t ≤ duration.
    pub duration_s: f64,
}

impl Default for SimTable {
    fn default() -> Self {
        Self {
            dt_s: d::DT_S,
            duration_s: d::DURATION_S,
        }
    }
}

/// `[gnss]`: map-frame position fixes.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(default, deny_unknown_fields)]
pub struct GnssTable {
    /// Fix rate \[Hz\].
    pub rate_hz: f64,
    /// White position noise σ per axis \[m\].
    pub sigma_m: f64,
    /// `[gnss.gauss_markov]`: optional time-correlated error.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub gauss_markov: Option<GaussMarkovTable>,
    /// `[[gnss.outages]]`: intervals without fixes.
    pub outages: Vec<OutageTable>,
    /// `[gnss.outliers]`: optional random jumps.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub outliers: Option<OutliersTable>,
}

impl Default for GnssTable {
    fn default() -> Self {
        Self {
            rate_hz: d::GNSS_RATE_HZ,
            sigma_m: d::GNSS_SIGMA_M,
            gauss_markov: None,
            outages: Vec::new(),
            outliers: None,
        }
    }
}

/// `[gnss.gauss_markov]`: first-order Gauss–Markov error added per axis.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct GaussMarkovTable {
    /// Stationary standard deviation \[m\]. Required.
    pub sigma_m: f64,
    /// Correlation time \[s\]. Required.
    pub tau_s: f64,
}

/// One `[[gnss.outages]]` interval: fixes with `t_start_s ≤ t < t_end_s` are dropped.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct OutageTable {
    /// Outage start \[s\]. Required.
    pub t_start_s: f64,
    /// Outage end (exclusive) \[s\]. Required.
    pub t_end_s: f64,
}

/// `[gnss.outliers]`: each fix jumps by `magnitude_m` in a uniformly random
/// direction with probability `probability`.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct OutliersTable {
    /// Probability per fix, in \[0, 1\]. Required.
    pub probability: f64,
    /// Jump length \[m\]. Required.
    pub magnitude_m: f64,
}

/// `[imu]`: AHRS heading, gyro and accelerometer.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(default, deny_unknown_fields)]
pub struct ImuTable {
    /// Sample rate \[Hz\].
    pub rate_hz: f64,
    /// AHRS heading noise σ \[°\].
    pub heading_sigma_deg: f64,
    /// Gyro yaw-rate noise σ \[°/s\].
    pub gyro_sigma_dps: f64,
    /// Accelerometer noise σ per axis \[m/s²\].
    pub accel_sigma_mps2: f64,
    /// `[imu.bias]`: optional constant biases and bias random walks.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub bias: Option<ImuBiasTable>,
}

impl Default for ImuTable {
    fn default() -> Self {
        Self {
            rate_hz: d::IMU_RATE_HZ,
            heading_sigma_deg: d::HEADING_SIGMA_DEG,
            gyro_sigma_dps: d::GYRO_SIGMA_DPS,
            accel_sigma_mps2: d::ACCEL_SIGMA_MPS2,
            bias: None,
        }
    }
}

/// `[imu.bias]`: initial biases and their random-walk intensities.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(default, deny_unknown_fields)]
pub struct ImuBiasTable {
    /// Accelerometer bias, body x \[m/s²\].
    pub accel_x_mps2: f64,
    /// Accelerometer bias, body y \[m/s²\].
    pub accel_y_mps2: f64,
    /// Gyro bias \[°/s\].
    pub gyro_dps: f64,
    /// Accelerometer bias random walk \[m/s²/√s\].
    pub accel_rw_mps2_per_sqrt_s: f64,
    /// Gyro bias random walk \[°/s/√s\].
    pub gyro_rw_dps_per_sqrt_s: f64,
}

impl Default for ImuBiasTable {
    fn default() -> Self {
        Self {
            accel_x_mps2: d::IMU_BIAS,
            accel_y_mps2: d::IMU_BIAS,
            gyro_dps: d::IMU_BIAS,
            accel_rw_mps2_per_sqrt_s: d::IMU_BIAS,
            gyro_rw_dps_per_sqrt_s: d::IMU_BIAS,
        }
    }
}

/// `[metrics]`: which part of the run is scored (SPEC §5).
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(default, deny_unknown_fields)]
pub struct MetricsTable {
    /// Samples before this time are not scored (except `vel_ss_ratio`) \[s\].
    pub warmup_s: f64,
    /// `[start, end]` of the steady-state window for `vel_ss_ratio` \[s\]. A
    /// `Vec` rather than `[f64; 2]` so that a wrong length is reported with
    /// its position instead of silently truncated.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub steady_state_window_s: Option<Vec<f64>>,
}

impl Default for MetricsTable {
    fn default() -> Self {
        Self {
            warmup_s: d::WARMUP_S,
            steady_state_window_s: d::STEADY_STATE_WINDOW_S.map(|w| w.to_vec()),
        }
    }
}
