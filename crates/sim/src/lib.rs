//! vdbench-sim: a planar rigid-body simulator with noisy GNSS and IMU sensors
//! (SPEC §2; thesis §4.1 and appendix 6.5, whose text is missing).
//!
//! ```
//! use vdbench_sim::{simulate, SimScenario};
//! let out = simulate(&SimScenario::default(), 1).unwrap(); // the straight scenario
//! assert_eq!(out.gnss.len(), 61); // 1 Hz over [0, 60] s
//! assert_eq!(out.imu.len(), 1201); // 20 Hz
//! let end = out.truth_at(60.0).unwrap();
//! assert!((end.u_mps - 2.0).abs() < 1e-9); // Fx / bx
//! ```
//!
//! # Dynamics
//!
//! Body frame x forward, y left; map frame ENU; ψ counter-clockwise from map x
//! (SPEC §1). With body twist ν = (u, v), yaw rate r, mass m, inertia I and
//! linear dampings D = diag(bx, by), bψ:
//!
//! ```text
//! m (u̇ − r v) = Fx − bx u
//! m (v̇ + r u) = Fy − by v
//! I  ṙ        = Mz − bψ r
//! ṗ = R(ψ) (u, v),   ψ̇ = r,   R(ψ) = [[cos ψ, −sin ψ], [sin ψ, cos ψ]]
//! ```
//!
//! `vehicle.coriolis = false` drops the rotating-frame terms −r v and +r u.
//! The forcing (Fx, Fy, Mz) is piecewise constant: segments are active on
//! `t_start_s <= t < t_end_s` and add where they overlap.
//!
//! Integration is explicit Euler with step `sim.dt_s` on the grid t = k·dt (k an
//! integer, so no drift from accumulated float steps). Sensor sample times are
//! t = k / rate, k = 0, 1, … while t <= `sim.duration_s`, also from integers. The
//! integrator steps exactly onto every sample time and every forcing boundary:
//! one that falls inside a grid cell splits the cell into a shorter step onto
//! it and the remainder. Truth is recorded at every sample time.
//!
//! The accelerometer's truth is the body specific force
//! a = (F − D ν)/m = ν̇ + (−r v, r u) — planar, level, no gravity — evaluated
//! with the forcing active at the sample time (right-continuous at a boundary).
//! With Coriolis off it equals ν̇, the per-axis point mass the thesis describes.
//!
//! # Sensors (thesis Table 3; σ are standard deviations)
//!
//! | sensor | measurement | default σ | default rate |
//! |---|---|---|---|
//! | GNSS | map x, y = truth + N(0, σ²) per axis | 2.5 m | 1 Hz |
//! | AHRS | ψ = wrap(ψ + N(0, σ²)) | 5° (0.0873 rad) | 20 Hz |
//! | gyro | r + N(0, σ²) + b_g | 5 °/s (0.0873 rad/s) | 20 Hz |
//! | accelerometer | a + N(0, σ²) + b_a per body axis | 0.6 m/s² | 20 Hz |
//!
//! Optional extras, each off by default:
//!
//! * GNSS first-order Gauss–Markov error per axis ([`GaussMarkovParams`]),
//!   exactly discretised over the GNSS period T: e(k+1) = φ e(k) + σ √(1 − φ²) w,
//!   φ = exp(−T/τ), with e(0) ~ N(0, σ²) (stationary start).
//! * GNSS outages ([`Outage`]): fixes with t in [t_start, t_end) are dropped.
//! * GNSS outliers ([`OutlierParams`]): with the given probability per fix,
//!   a jump of `magnitude_m` in a uniformly random direction.
//! * IMU biases ([`ImuBiasParams`]): constant b(0) plus random walk
//!   b(k+1) = b(k) + q √T w over the IMU period T.
//! * Process noise ([`ForceNoiseParams`], `vehicle.force_noise`): a
//!   random-walk disturbance force F_d(k+1) = F_d(k) + σ √dt w, stepped at
//!   every grid point and added to the forcing (the accelerometer senses it).
//!
//! # Vehicle and run defaults (SPEC §2)
//!
//! | parameter | default |
//! |---|---|
//! | `vehicle.mass_kg` m | 20 kg |
//! | `vehicle.inertia_kgm2` I | 5 kg·m² |
//! | `vehicle.damping_surge_nspm` bx | 10 N·s/m |
//! | `vehicle.damping_sway_nspm` by | 40 N·s/m |
//! | `vehicle.damping_yaw_nmsprad` bψ | 5 N·m·s/rad |
//! | `vehicle.coriolis` | true |
//! | `forcing` | Fx = 20 N on [0, 60) s (the straight scenario) |
//! | `sim.dt_s` | 0.001 s |
//! | `sim.duration_s` | 60 s |
//!
//! Fx = 20 N settles at u = Fx/bx = 2 m/s with time constant m/bx = 2 s; Mz = 1 N·m
//! gives r = Mz/bψ = 0.2 rad/s (time constant I/bψ = 1 s). Without Coriolis the
//! circle has radius u/r = 10 m; with it the steady sway is v = −m r u / by and
//! u = Fx / (bx + m² r² / by), so the radius is |ν|/r = 9.663 m.
//!
//! # Determinism and random streams
//!
//! A seed fixes every output bit. Each noise source has its own generator,
//! ChaCha20 (`rand_chacha` 0.3, a named portable algorithm):
//!
//! * key = the seed as 8 little-endian bytes followed by 24 zero bytes;
//! * stream id (64-bit nonce, `set_stream`) = FNV-1a-64 of the source name;
//! * standard-normal draws via [`vdbench_types::PortableNormal`] (a ziggurat on
//!   the pure-Rust libm, so the same seed gives the same bits on every
//!   machine), uniforms via `rand`'s `Standard` f64 ((u64 >> 11)·2⁻⁵³, exact).
//!
//! | source name | draws |
//! |---|---|
//! | `gnss.noise` | x, y per nominal fix (outage fixes included) |
//! | `gnss.gauss_markov` | x, y per fix |
//! | `gnss.outliers` | occurrence uniform, direction uniform per fix |
//! | `imu.heading` | one per IMU sample |
//! | `imu.gyro` | one per IMU sample |
//! | `imu.accel` | x, y per IMU sample |
//! | `imu.gyro_bias_rw` | one per IMU sample |
//! | `imu.accel_bias_rw` | x, y per IMU sample |
//! | `vehicle.force_noise` | Fx, Fy, Mz per grid point (only when set) |
//!
//! So changing the GNSS rate leaves every IMU draw unchanged and vice versa
//! (common random numbers for sweeps). Where both rates' sample times lie on
//! the dt grid, the trajectory too is unchanged, so the other sensor's output
//! is bit-identical.
//!
//! Caveat: the integrator and the normal sampler call `sin`, `cos`, `exp`
//! and `ln`, which Rust takes from the platform's libm; bit-identity is
//! guaranteed on one platform and thread count, and across platforms only
//! where their libm agree.
#![deny(missing_docs)]

mod dynamics;
mod error;
pub mod floor;
mod params;
pub mod presets;
pub mod rng;
mod sensors;
mod simulate;

pub use error::SimError;
pub use params::{
    ForceNoiseParams, ForcingSegment, GaussMarkovParams, GnssParams, ImuBiasParams, ImuParams,
    InitialState, Outage, OutlierParams, SimScenario, SimSettings, VehicleParams,
    MAX_SAMPLES_PER_SENSOR, MAX_STEPS, MIN_FIXES,
};
pub use simulate::{simulate, SimEvent, SimOutput, Simulation, TRUTH_AT_TOLERANCE_S};
pub use vdbench_types::{GnssFix, ImuSample, TruthSample};
