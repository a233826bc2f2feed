//! The default of every scenario key, by key (SPEC §2;
//! `scenarios/straight.toml` repeats them as comments).
//!
//! A key left out of a scenario file takes the value here. Units are the
//! file's units (angles in degrees). The numbers themselves are the
//! libraries' (`vdbench_sim::VehicleParams::DEFAULT`,
//! `SimSettings::DEFAULT`, `vdbench_types::spec_gnss` and `spec_imu`), named
//! here per key; a unit test checks that `straight.toml` states the same.

/// The simulator's default vehicle.
const V: vdbench_sim::VehicleParams = vdbench_sim::VehicleParams::DEFAULT;

/// `vehicle.mass_kg`: 20 kg (SPEC §2: no thesis value; gives a 2 s surge time constant).
pub const MASS_KG: f64 = V.mass_kg;
/// `vehicle.inertia_kgm2`: 5 kg·m².
pub const INERTIA_KGM2: f64 = V.inertia_kgm2;
/// `vehicle.damping_surge_nspm`: 10 N·s/m (Fx = 20 N → 2 m/s steady surge).
pub const DAMPING_SURGE_NSPM: f64 = V.damping_surge_nspm;
/// `vehicle.damping_sway_nspm`: 40 N·s/m.
pub const DAMPING_SWAY_NSPM: f64 = V.damping_sway_nspm;
/// `vehicle.damping_yaw_nmsprad`: 5 N·m·s/rad (Mz = 1 N·m → r = 0.2 rad/s).
pub const DAMPING_YAW_NMSPRAD: f64 = V.damping_yaw_nmsprad;
/// `vehicle.coriolis`: true (SPEC §2 Decision: rotating-frame terms included).
pub const CORIOLIS: bool = V.coriolis;

/// `[[forcing]]`: none — without forcing segments the vehicle stays at rest.
/// Inside a segment `fx_n`, `fy_n`, `mz_nm` default to 0; `t_start_s` and
/// `t_end_s` are required.
pub const FORCE_N: f64 = 0.0;

/// `[initial]` `x_m`, `y_m`, `psi_deg`, `u_mps`, `v_mps`, `r_dps`: all 0.
pub const INITIAL: f64 = 0.0;

/// `sim.dt_s`: 0.001 s integration step (SPEC §2).
pub const DT_S: f64 = vdbench_sim::SimSettings::DEFAULT.dt_s;
/// `sim.duration_s`: 60 s.
pub const DURATION_S: f64 = vdbench_sim::SimSettings::DEFAULT.duration_s;

/// `gnss.rate_hz`: 1 Hz (thesis Table 3).
pub const GNSS_RATE_HZ: f64 = vdbench_types::spec_gnss::RATE_HZ;
/// `gnss.sigma_m`: 2.5 m per axis (Table 3's "variance" column read as σ).
pub const GNSS_SIGMA_M: f64 = vdbench_types::spec_gnss::SIGMA_M;
/// `[gnss.gauss_markov]` (`sigma_m`, `tau_s`, both required inside the table):
/// absent — no time-correlated GNSS error.
pub const GNSS_GAUSS_MARKOV: Option<(f64, f64)> = None;
/// `[[gnss.outages]]` (`t_start_s`, `t_end_s` required): none.
pub const GNSS_OUTAGES: usize = 0;
/// `[gnss.outliers]` (`probability`, `magnitude_m` required): absent — no outliers.
pub const GNSS_OUTLIERS: Option<(f64, f64)> = None;

/// `imu.rate_hz`: 20 Hz (Table 3; the cascade iterates once per IMU sample).
pub const IMU_RATE_HZ: f64 = vdbench_types::spec_imu::RATE_HZ;
/// `imu.heading_sigma_deg`: 5°.
pub const HEADING_SIGMA_DEG: f64 = vdbench_types::spec_imu::HEADING_SIGMA_DEG;
/// `imu.gyro_sigma_dps`: 5 °/s.
pub const GYRO_SIGMA_DPS: f64 = vdbench_types::spec_imu::GYRO_SIGMA_DPS;
/// `imu.accel_sigma_mps2`: 0.6 m/s² per axis.
pub const ACCEL_SIGMA_MPS2: f64 = vdbench_types::spec_imu::ACCEL_SIGMA_MPS2;
/// `[imu.bias]`: absent — no bias. Inside the table every key
/// (`accel_x_mps2`, `accel_y_mps2`, `gyro_dps`, `accel_rw_mps2_per_sqrt_s`,
/// `gyro_rw_dps_per_sqrt_s`) defaults to 0.
pub const IMU_BIAS: f64 = 0.0;

/// `metrics.warmup_s`: 0 s (score from the first estimate).
pub const WARMUP_S: f64 = 0.0;
/// `metrics.steady_state_window_s`: absent — `vel_ss_ratio` is then NaN
/// (`null` in metrics.json). The thesis scenarios set it (SPEC §7).
pub const STEADY_STATE_WINDOW_S: Option<[f64; 2]> = None;

/// `estimators.run`: all four estimators, in this order (the registry's
/// entries with `default_run`; written down there, not here).
pub const ESTIMATORS_RUN: [&str; 4] = vdbench_estimator::resolved::DEFAULT_RUN;
