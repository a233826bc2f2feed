//! The scenario file as written (SPEC §7): plain serde structs, one per TOML
//! table, every key named with its unit, angles in degrees for humans.
//!
//! Unknown keys are errors (`deny_unknown_fields`). Keys left out take the
//! values in [`super::defaults`]. The tables whose keys are the simulator's
//! own fields in its own units (`[vehicle]`, `[[forcing]]`, `[sim]`,
//! `[gnss]`) are the simulator's structs (their serde derives, feature
//! `serde` of vdbench-sim); the tables in degrees are written here, and
//! [`super::load_scenario_str`] converts them (degrees → radians).

use super::defaults as d;
use super::estimators::EstimatorsTable;
use serde::{Deserialize, Serialize};
use vdbench_sim::{ForcingSegment, GnssParams, SimSettings, VehicleParams};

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
    /// `[vehicle]`: the simulator's own parameters (SPEC §2; every key
    /// optional, `[vehicle.force_noise]` too).
    #[serde(default)]
    pub vehicle: VehicleParams,
    /// `[[forcing]]` segments (overlapping segments add; `t_start_s` and
    /// `t_end_s` required, the force and moment default to 0). Default none.
    #[serde(default)]
    pub forcing: Vec<ForcingSegment>,
    /// `[initial]`.
    #[serde(default)]
    pub initial: InitialTable,
    /// `[sim]`: the integration step and run length.
    #[serde(default)]
    pub sim: SimSettings,
    /// `[gnss]`: the receiver model as the simulator takes it
    /// (`[gnss.gauss_markov]`, `[[gnss.outages]]` and `[gnss.outliers]` with
    /// every key required).
    #[serde(default)]
    pub gnss: GnssParams,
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
