//! Scenario parameters (SPEC §2) and their validation.
//!
//! Plain structs with public fields and SPEC defaults; [`SimScenario::validate`]
//! refuses anything the simulator cannot run faithfully, naming the dotted
//! field, the value and the allowed range (STYLE "Parameters").

use std::borrow::Cow;

use crate::error::SimError;

/// Most fixes or samples one sensor may produce in one run. Guards against
/// a scenario whose outputs would not fit in memory (an abort is a panic the
/// user cannot catch).
pub const MAX_SAMPLES_PER_SENSOR: f64 = 1e7;

/// Most explicit-Euler steps one run may take (about ten seconds of CPU).
pub const MAX_STEPS: f64 = 1e9;

/// The fewest GNSS fixes outside the outages a run must keep: one to
/// initialise an estimator, one more to correct it.
pub const MIN_FIXES: usize = 2;

/// Rigid-body parameters of the planar vehicle (SPEC §2).
///
/// The thesis gives no vehicle values; the defaults reproduce its described
/// behaviour: Fx = 20 N gives a 2 m/s steady surge with a 2 s time constant,
/// Mz = 1 N·m a 0.2 rad/s yaw rate.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Deserialize, serde::Serialize),
    serde(default, deny_unknown_fields)
)]
pub struct VehicleParams {
    /// Mass m (kg). Default 20.
    pub mass_kg: f64,
    /// Yaw moment of inertia I (kg·m²). Default 5.
    pub inertia_kgm2: f64,
    /// Linear surge damping bx (N·s/m). Default 10. Zero means undamped.
    pub damping_surge_nspm: f64,
    /// Linear sway damping by (N·s/m). Default 40. Zero means undamped.
    pub damping_sway_nspm: f64,
    /// Linear yaw damping bψ (N·m·s/rad). Default 5. Zero means undamped.
    pub damping_yaw_nmsprad: f64,
    /// Include the rotating-frame terms −r v and +r u (SPEC §2 Decision).
    /// Default true; false gives a per-axis point mass, as the thesis words it.
    pub coriolis: bool,
    /// Process noise: a random-walk disturbance force added to the forcing
    /// (wind, waves, terrain). Default `None` (the thesis has none).
    #[cfg_attr(feature = "serde", serde(skip_serializing_if = "Option::is_none"))]
    pub force_noise: Option<ForceNoiseParams>,
}

/// A random-walk body-frame disturbance (Fx, Fy, Mz), the simulator's
/// process noise. It starts at zero and, at every grid point t = k·dt, each
/// axis steps by σ √dt N(0, 1) (stream `vehicle.force_noise`: Fx, Fy, Mz
/// per grid point); it is held over each grid cell. On an undamped vehicle
/// the acceleration F/m then is a random walk, i.e. white jerk of spectral
/// density (σ/m)² \[m²/s⁵\] — exactly the process model of a
/// constant-acceleration filter, whose optimal jerk density is known.
///
/// Default: all zero (no disturbance).
#[derive(Debug, Clone, PartialEq, Default)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Deserialize, serde::Serialize),
    serde(default, deny_unknown_fields)
)]
pub struct ForceNoiseParams {
    /// Surge force random-walk intensity σ (N/√s).
    pub fx_rw_n_per_sqrt_s: f64,
    /// Sway force random-walk intensity σ (N/√s).
    pub fy_rw_n_per_sqrt_s: f64,
    /// Yaw moment random-walk intensity σ (N·m/√s).
    pub mz_rw_nm_per_sqrt_s: f64,
}

impl VehicleParams {
    /// The default, as a constant: the one place these values are written
    /// (the scenario file's defaults read it too).
    pub const DEFAULT: Self = Self {
        mass_kg: 20.0,
        inertia_kgm2: 5.0,
        damping_surge_nspm: 10.0,
        damping_sway_nspm: 40.0,
        damping_yaw_nmsprad: 5.0,
        coriolis: true,
        force_noise: None,
    };
}

impl Default for VehicleParams {
    /// [`VehicleParams::DEFAULT`].
    fn default() -> Self {
        Self::DEFAULT
    }
}

/// One piecewise-constant body-frame forcing segment, active on
/// `t_start_s <= t < t_end_s`; overlapping segments add (SPEC §2).
///
/// Default: all zero (an empty, invalid segment — set the times).
#[derive(Debug, Clone, PartialEq, Default)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Deserialize, serde::Serialize),
    serde(deny_unknown_fields)
)]
pub struct ForcingSegment {
    /// Start time (s), inclusive.
    pub t_start_s: f64,
    /// End time (s), exclusive.
    pub t_end_s: f64,
    /// Surge force Fx (N).
    #[cfg_attr(feature = "serde", serde(default))]
    pub fx_n: f64,
    /// Sway force Fy (N).
    #[cfg_attr(feature = "serde", serde(default))]
    pub fy_n: f64,
    /// Yaw moment Mz (N·m).
    #[cfg_attr(feature = "serde", serde(default))]
    pub mz_nm: f64,
}

/// The state at t = 0. Default: at rest at the origin, heading east.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct InitialState {
    /// Map x (east) (m).
    pub x_m: f64,
    /// Map y (north) (m).
    pub y_m: f64,
    /// Heading ψ (rad) (any finite value; outputs are wrapped to (−π, π]).
    pub psi_rad: f64,
    /// Surge u (m/s).
    pub u_mps: f64,
    /// Sway v (m/s).
    pub v_mps: f64,
    /// Yaw rate r (rad/s).
    pub r_radps: f64,
}

/// First-order Gauss–Markov GNSS error, independent per map axis:
/// e(k+1) = φ e(k) + σ √(1 − φ²) w, φ = exp(−T/τ), started stationary.
///
/// Default (not from the SPEC): σ = 1 m, τ = 100 s.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Deserialize, serde::Serialize),
    serde(deny_unknown_fields)
)]
pub struct GaussMarkovParams {
    /// Stationary standard deviation σ per axis (m).
    pub sigma_m: f64,
    /// Correlation time τ (s).
    pub tau_s: f64,
}

impl Default for GaussMarkovParams {
    fn default() -> Self {
        Self {
            sigma_m: 1.0,
            tau_s: 100.0,
        }
    }
}

/// A GNSS outage: fixes with sample time t in `[t_start_s, t_end_s)` are dropped.
///
/// Default: all zero (an empty, invalid outage — set the times).
#[derive(Debug, Clone, PartialEq, Default)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Deserialize, serde::Serialize),
    serde(deny_unknown_fields)
)]
pub struct Outage {
    /// Start time (s), inclusive.
    pub t_start_s: f64,
    /// End time (s), exclusive.
    pub t_end_s: f64,
}

/// GNSS outliers: with `probability` per fix, the fix jumps by `magnitude_m`
/// in a uniformly random map direction.
///
/// Default (not from the SPEC): 1 % of fixes, 20 m.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Deserialize, serde::Serialize),
    serde(deny_unknown_fields)
)]
pub struct OutlierParams {
    /// Probability per fix, in [0, 1].
    pub probability: f64,
    /// Jump length (m).
    pub magnitude_m: f64,
}

impl Default for OutlierParams {
    fn default() -> Self {
        Self {
            probability: 0.01,
            magnitude_m: 20.0,
        }
    }
}

/// GNSS receiver model (SPEC §2, thesis Table 3).
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Deserialize, serde::Serialize),
    serde(default, deny_unknown_fields)
)]
pub struct GnssParams {
    /// Fix rate (Hz). Default 1.
    pub rate_hz: f64,
    /// White-noise standard deviation per map axis (m). Default 2.5.
    pub sigma_m: f64,
    /// Optional time-correlated error added to the white noise. Default off.
    #[cfg_attr(feature = "serde", serde(skip_serializing_if = "Option::is_none"))]
    pub gauss_markov: Option<GaussMarkovParams>,
    /// Outages; may overlap. Default none.
    pub outages: Vec<Outage>,
    /// Optional outliers. Default off.
    #[cfg_attr(feature = "serde", serde(skip_serializing_if = "Option::is_none"))]
    pub outliers: Option<OutlierParams>,
}

impl Default for GnssParams {
    fn default() -> Self {
        Self {
            rate_hz: vdbench_types::spec_gnss::RATE_HZ,
            sigma_m: vdbench_types::spec_gnss::SIGMA_M,
            gauss_markov: None,
            outages: Vec::new(),
            outliers: None,
        }
    }
}

/// IMU biases: constant offsets plus an optional random walk
/// b(k+1) = b(k) + q √T w with T the IMU period.
///
/// Default: all zero.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ImuBiasParams {
    /// Initial accelerometer bias, body (forward, left) (m/s²).
    pub accel_bias_mps2: [f64; 2],
    /// Initial gyro bias (rad/s).
    pub gyro_bias_radps: f64,
    /// Accelerometer bias random-walk density q per axis (m/s²/√s).
    pub accel_bias_rw_mps2_per_sqrt_s: f64,
    /// Gyro bias random-walk density q (rad/s/√s).
    pub gyro_bias_rw_radps_per_sqrt_s: f64,
}

/// IMU model: AHRS heading, gyro and planar accelerometer (SPEC §2, Table 3).
#[derive(Debug, Clone, PartialEq)]
pub struct ImuParams {
    /// Sample rate (Hz). Default 20.
    pub rate_hz: f64,
    /// AHRS heading standard deviation (rad). Default 5° = 0.0873.
    pub heading_sigma_rad: f64,
    /// Gyro yaw-rate standard deviation (rad/s). Default 5 °/s = 0.0873.
    pub gyro_sigma_radps: f64,
    /// Accelerometer standard deviation per axis (m/s²). Default 0.6.
    pub accel_sigma_mps2: f64,
    /// Optional biases. Default off.
    pub bias: Option<ImuBiasParams>,
}

impl Default for ImuParams {
    /// SPEC §2 Table 3 ([`vdbench_types::spec_imu`]), no bias.
    fn default() -> Self {
        use vdbench_types::spec_imu;
        Self {
            rate_hz: spec_imu::RATE_HZ,
            heading_sigma_rad: spec_imu::HEADING_SIGMA_DEG.to_radians(),
            gyro_sigma_radps: spec_imu::GYRO_SIGMA_DPS.to_radians(),
            accel_sigma_mps2: spec_imu::ACCEL_SIGMA_MPS2,
            bias: None,
        }
    }
}

/// Integration settings.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Deserialize, serde::Serialize),
    serde(default, deny_unknown_fields)
)]
pub struct SimSettings {
    /// Explicit-Euler step (s); at most the shortest sensor period. Default 0.001.
    pub dt_s: f64,
    /// Run length (s); sensors sample at t = k / rate while t <= duration. Default 60.
    pub duration_s: f64,
}

impl SimSettings {
    /// The default, as a constant (the scenario file's defaults read it too).
    pub const DEFAULT: Self = Self {
        dt_s: 0.001,
        duration_s: 60.0,
    };
}

impl Default for SimSettings {
    /// [`SimSettings::DEFAULT`].
    fn default() -> Self {
        Self::DEFAULT
    }
}

/// A complete simulation scenario.
///
/// Default: the thesis "straight" scenario — Fx = 20 N on [0, 60) s, 60 s,
/// Table 3 sensors, no extras.
#[derive(Debug, Clone, PartialEq)]
pub struct SimScenario {
    /// Rigid-body parameters.
    pub vehicle: VehicleParams,
    /// Body-frame forcing segments (they add where they overlap).
    pub forcing: Vec<ForcingSegment>,
    /// State at t = 0.
    pub initial: InitialState,
    /// GNSS model.
    pub gnss: GnssParams,
    /// IMU model.
    pub imu: ImuParams,
    /// Integration settings.
    pub sim: SimSettings,
}

impl Default for SimScenario {
    fn default() -> Self {
        Self {
            vehicle: VehicleParams::default(),
            forcing: vec![ForcingSegment {
                t_start_s: 0.0,
                t_end_s: 60.0,
                fx_n: 20.0,
                fy_n: 0.0,
                mz_nm: 0.0,
            }],
            initial: InitialState::default(),
            gnss: GnssParams::default(),
            imu: ImuParams::default(),
            sim: SimSettings::default(),
        }
    }
}

// Allowed-range wording, shared so that tests and the CLI see one spelling.
pub(crate) const POSITIVE: &str = "> 0 and finite";
pub(crate) const NON_NEGATIVE: &str = ">= 0 and finite";
pub(crate) const FINITE: &str = "finite";
pub(crate) const PROBABILITY: &str = "[0, 1]";

fn finite(field: &str, v: f64) -> Result<(), SimError> {
    if v.is_finite() {
        Ok(())
    } else {
        Err(SimError::invalid(field, v, FINITE))
    }
}

fn positive(field: &str, v: f64) -> Result<(), SimError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(SimError::invalid(field, v, POSITIVE))
    }
}

fn non_negative(field: &str, v: f64) -> Result<(), SimError> {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        Err(SimError::invalid(field, v, NON_NEGATIVE))
    }
}

fn probability(field: &str, v: f64) -> Result<(), SimError> {
    if (0.0..=1.0).contains(&v) {
        Ok(())
    } else {
        Err(SimError::invalid(field, v, PROBABILITY))
    }
}

/// `lo <= v <= hi` (v already known finite): the physical range of a value,
/// outside which a run is not meaningful or its numbers overflow.
fn within(field: &str, v: f64, lo: f64, hi: f64) -> Result<(), SimError> {
    if (lo..=hi).contains(&v) {
        Ok(())
    } else {
        Err(SimError::invalid(field, v, format!("in [{lo}, {hi}]")))
    }
}

/// `|v| <= hi`.
fn magnitude(field: &str, v: f64, hi: f64) -> Result<(), SimError> {
    within(field, v, -hi, hi)
}

/// `t_end` must be finite and strictly after `t_start` (already checked finite).
fn after(field: &str, t_end: f64, start_field: &str, t_start: f64) -> Result<(), SimError> {
    if t_end.is_finite() && t_end > t_start {
        Ok(())
    } else {
        Err(SimError::invalid(
            field,
            t_end,
            format!("> {start_field} (= {t_start}) and finite"),
        ))
    }
}

impl VehicleParams {
    fn validate(&self) -> Result<(), SimError> {
        positive("vehicle.mass_kg", self.mass_kg)?;
        positive("vehicle.inertia_kgm2", self.inertia_kgm2)?;
        non_negative("vehicle.damping_surge_nspm", self.damping_surge_nspm)?;
        non_negative("vehicle.damping_sway_nspm", self.damping_sway_nspm)?;
        non_negative("vehicle.damping_yaw_nmsprad", self.damping_yaw_nmsprad)?;
        within("vehicle.mass_kg", self.mass_kg, 1e-2, 1e6)?;
        within("vehicle.inertia_kgm2", self.inertia_kgm2, 1e-4, 1e8)?;
        within(
            "vehicle.damping_surge_nspm",
            self.damping_surge_nspm,
            0.0,
            1e7,
        )?;
        within(
            "vehicle.damping_sway_nspm",
            self.damping_sway_nspm,
            0.0,
            1e7,
        )?;
        within(
            "vehicle.damping_yaw_nmsprad",
            self.damping_yaw_nmsprad,
            0.0,
            1e7,
        )?;
        if let Some(n) = &self.force_noise {
            non_negative(
                "vehicle.force_noise.fx_rw_n_per_sqrt_s",
                n.fx_rw_n_per_sqrt_s,
            )?;
            non_negative(
                "vehicle.force_noise.fy_rw_n_per_sqrt_s",
                n.fy_rw_n_per_sqrt_s,
            )?;
            non_negative(
                "vehicle.force_noise.mz_rw_nm_per_sqrt_s",
                n.mz_rw_nm_per_sqrt_s,
            )?;
        }
        Ok(())
    }
}

/// Names a field of a list element (`forcing[3].t_end_s`) for the checks.
type FieldName<'a> = &'a dyn Fn(&'static str) -> Cow<'static, str>;

/// Validates element `i` of list `list` with `check`, which names each field
/// through the function it is given. It runs first under the bare field
/// names, which allocates nothing: formatting `forcing[i].…` for every check
/// of every segment cost four times the simulation of a run cut into 100,000
/// segments (BENCHMARKS.md, "Forcing segments"). Only a failing element is
/// checked again, to name its fields in full.
fn check_element(
    list: &str,
    i: usize,
    check: impl Fn(FieldName) -> Result<(), SimError>,
) -> Result<(), SimError> {
    if check(&Cow::Borrowed).is_ok() {
        return Ok(());
    }
    check(&|name| Cow::Owned(format!("{list}[{i}].{name}")))
}

impl ForcingSegment {
    fn validate(&self, i: usize) -> Result<(), SimError> {
        check_element("forcing", i, |f| self.check(f))
    }

    fn check(&self, f: FieldName) -> Result<(), SimError> {
        non_negative(&f("t_start_s"), self.t_start_s)?;
        after(&f("t_end_s"), self.t_end_s, &f("t_start_s"), self.t_start_s)?;
        finite(&f("fx_n"), self.fx_n)?;
        finite(&f("fy_n"), self.fy_n)?;
        finite(&f("mz_nm"), self.mz_nm)?;
        within(&f("t_end_s"), self.t_end_s, 0.0, 1e9)?;
        magnitude(&f("fx_n"), self.fx_n, 1e7)?;
        magnitude(&f("fy_n"), self.fy_n, 1e7)?;
        magnitude(&f("mz_nm"), self.mz_nm, 1e7)
    }
}

impl InitialState {
    fn validate(&self) -> Result<(), SimError> {
        finite("initial.x_m", self.x_m)?;
        finite("initial.y_m", self.y_m)?;
        finite("initial.psi_rad", self.psi_rad)?;
        finite("initial.u_mps", self.u_mps)?;
        finite("initial.v_mps", self.v_mps)?;
        finite("initial.r_radps", self.r_radps)?;
        magnitude("initial.x_m", self.x_m, 1e7)?;
        magnitude("initial.y_m", self.y_m, 1e7)?;
        magnitude("initial.psi_rad", self.psi_rad, 1e3)?;
        magnitude("initial.u_mps", self.u_mps, 1e3)?;
        magnitude("initial.v_mps", self.v_mps, 1e3)?;
        magnitude("initial.r_radps", self.r_radps, 20.0)
    }
}

impl GnssParams {
    fn validate(&self) -> Result<(), SimError> {
        positive("gnss.rate_hz", self.rate_hz)?;
        non_negative("gnss.sigma_m", self.sigma_m)?;
        within("gnss.rate_hz", self.rate_hz, 0.0, 1e3)?;
        within("gnss.sigma_m", self.sigma_m, 0.0, 1e4)?;
        if let Some(gm) = &self.gauss_markov {
            non_negative("gnss.gauss_markov.sigma_m", gm.sigma_m)?;
            positive("gnss.gauss_markov.tau_s", gm.tau_s)?;
            within("gnss.gauss_markov.sigma_m", gm.sigma_m, 0.0, 1e4)?;
            within("gnss.gauss_markov.tau_s", gm.tau_s, 0.0, 1e9)?;
        }
        for (i, o) in self.outages.iter().enumerate() {
            check_element("gnss.outages", i, |f| {
                finite(&f("t_start_s"), o.t_start_s)?;
                after(&f("t_end_s"), o.t_end_s, &f("t_start_s"), o.t_start_s)?;
                magnitude(&f("t_start_s"), o.t_start_s, 1e9)?;
                magnitude(&f("t_end_s"), o.t_end_s, 1e9)
            })?;
        }
        if let Some(o) = &self.outliers {
            probability("gnss.outliers.probability", o.probability)?;
            non_negative("gnss.outliers.magnitude_m", o.magnitude_m)?;
            within("gnss.outliers.magnitude_m", o.magnitude_m, 0.0, 1e6)?;
        }
        Ok(())
    }
}

impl ImuParams {
    fn validate(&self) -> Result<(), SimError> {
        positive("imu.rate_hz", self.rate_hz)?;
        non_negative("imu.heading_sigma_rad", self.heading_sigma_rad)?;
        non_negative("imu.gyro_sigma_radps", self.gyro_sigma_radps)?;
        non_negative("imu.accel_sigma_mps2", self.accel_sigma_mps2)?;
        within("imu.rate_hz", self.rate_hz, 0.0, 1e5)?;
        within(
            "imu.heading_sigma_rad",
            self.heading_sigma_rad,
            0.0,
            std::f64::consts::PI,
        )?;
        within("imu.gyro_sigma_radps", self.gyro_sigma_radps, 0.0, 20.0)?;
        within("imu.accel_sigma_mps2", self.accel_sigma_mps2, 0.0, 1e3)?;
        if let Some(b) = &self.bias {
            finite("imu.bias.accel_bias_mps2[0]", b.accel_bias_mps2[0])?;
            finite("imu.bias.accel_bias_mps2[1]", b.accel_bias_mps2[1])?;
            finite("imu.bias.gyro_bias_radps", b.gyro_bias_radps)?;
            non_negative(
                "imu.bias.accel_bias_rw_mps2_per_sqrt_s",
                b.accel_bias_rw_mps2_per_sqrt_s,
            )?;
            non_negative(
                "imu.bias.gyro_bias_rw_radps_per_sqrt_s",
                b.gyro_bias_rw_radps_per_sqrt_s,
            )?;
            magnitude("imu.bias.accel_bias_mps2[0]", b.accel_bias_mps2[0], 1e3)?;
            magnitude("imu.bias.accel_bias_mps2[1]", b.accel_bias_mps2[1], 1e3)?;
            magnitude("imu.bias.gyro_bias_radps", b.gyro_bias_radps, 20.0)?;
            within(
                "imu.bias.accel_bias_rw_mps2_per_sqrt_s",
                b.accel_bias_rw_mps2_per_sqrt_s,
                0.0,
                10.0,
            )?;
            within(
                "imu.bias.gyro_bias_rw_radps_per_sqrt_s",
                b.gyro_bias_rw_radps_per_sqrt_s,
                0.0,
                10.0,
            )?;
        }
        Ok(())
    }
}

impl SimScenario {
    /// Checks every parameter; returns the first violation found, in the
    /// order vehicle, forcing, initial, gnss, imu, sim, then the cross-field
    /// rules (step vs. sensor periods, duration vs. GNSS period, run size).
    ///
    /// Physical ranges (issue 11): outside them a run is not meaningful for a
    /// ground or surface robot, or its numbers overflow; a value outside its
    /// range is refused with the range in the message.
    ///
    /// | value | range |
    /// |---|---|
    /// | `vehicle.mass_kg` | [1e-2, 1e6] kg |
    /// | `vehicle.inertia_kgm2` | [1e-4, 1e8] kg·m² |
    /// | `vehicle.damping_*` | [0, 1e7] |
    /// | `forcing[i].fx_n`, `fy_n`, `mz_nm` | \|·\| <= 1e7 N (N·m) |
    /// | `forcing[i].t_*_s`, `gnss.outages[i].t_*_s` | \|·\| <= 1e9 s |
    /// | `initial.x_m`, `y_m` | \|·\| <= 1e7 m |
    /// | `initial.psi_rad` | \|·\| <= 1e3 rad |
    /// | `initial.u_mps`, `v_mps` | \|·\| <= 1e3 m/s |
    /// | `initial.r_radps` | \|·\| <= 20 rad/s |
    /// | `gnss.rate_hz` | <= 1e3 Hz; for scoring ([`SimScenario::validate_for_scoring`]) also <= `imu.rate_hz` / 2 |
    /// | `gnss.sigma_m`, `gnss.gauss_markov.sigma_m` | <= 1e4 m |
    /// | `gnss.gauss_markov.tau_s` | <= 1e9 s |
    /// | `gnss.outliers.magnitude_m` | <= 1e6 m |
    /// | `gnss.outages` | for scoring: leave at least [`MIN_FIXES`] fixes |
    /// | `imu.rate_hz` | <= 1e5 Hz |
    /// | `imu.heading_sigma_rad` | <= π rad |
    /// | `imu.gyro_sigma_radps` | <= 20 rad/s |
    /// | `imu.accel_sigma_mps2` | <= 1e3 m/s² |
    /// | `imu.bias.accel_bias_mps2` | \|·\| <= 1e3 m/s² |
    /// | `imu.bias.gyro_bias_radps` | \|·\| <= 20 rad/s |
    /// | `imu.bias.accel_bias_rw_mps2_per_sqrt_s` | <= 10 m/s²/√s |
    /// | `imu.bias.gyro_bias_rw_radps_per_sqrt_s` | <= 10 rad/s/√s |
    /// | `sim.dt_s` | <= every damping time constant m/bx, m/by, I/bψ (explicit Euler is unstable past 2×) |
    pub fn validate(&self) -> Result<(), SimError> {
        self.vehicle.validate()?;
        for (i, seg) in self.forcing.iter().enumerate() {
            seg.validate(i)?;
        }
        self.initial.validate()?;
        self.gnss.validate()?;
        self.imu.validate()?;
        positive("sim.dt_s", self.sim.dt_s)?;
        positive("sim.duration_s", self.sim.duration_s)?;

        let (dt, dur) = (self.sim.dt_s, self.sim.duration_s);
        // The integrator steps onto every sample time (SPEC §2); a step longer
        // than a sensor period would skip samples' worth of dynamics in one step.
        let sensors = [
            ("gnss", "GNSS", self.gnss.rate_hz),
            ("imu", "IMU", self.imu.rate_hz),
        ];
        for (key, word, rate) in sensors {
            let period = 1.0 / rate;
            if dt > period {
                return Err(SimError::invalid(
                    "sim.dt_s",
                    dt,
                    format!("<= 1 / {key}.rate_hz (= {period} s, one {word} period)"),
                ));
            }
        }
        let gnss_period = 1.0 / self.gnss.rate_hz;
        if dur < gnss_period {
            return Err(SimError::invalid(
                "sim.duration_s",
                dur,
                format!(">= 1 / gnss.rate_hz (= {gnss_period} s, one GNSS period)"),
            ));
        }
        for (key, word, rate) in sensors {
            // Both factors are finite and positive here, so the product is
            // never NaN; an overflow to +∞ is refused too.
            if dur * rate > MAX_SAMPLES_PER_SENSOR {
                return Err(SimError::invalid(
                    "sim.duration_s",
                    dur,
                    format!(
                        "<= {MAX_SAMPLES_PER_SENSOR:e} / {key}.rate_hz (= {} s, \
                         at most {MAX_SAMPLES_PER_SENSOR:e} {word} samples)",
                        MAX_SAMPLES_PER_SENSOR / rate
                    ),
                ));
            }
        }
        self.check_physics()?;
        if dur / dt > MAX_STEPS {
            return Err(SimError::invalid(
                "sim.dt_s",
                dt,
                format!(
                    ">= sim.duration_s / {MAX_STEPS:e} (= {} s, at most {MAX_STEPS:e} steps)",
                    dur / MAX_STEPS
                ),
            ));
        }
        Ok(())
    }
}

impl SimScenario {
    /// The cross-field rule that keeps a run's numbers finite: a stable
    /// integrator step.
    fn check_physics(&self) -> Result<(), SimError> {
        let dt = self.sim.dt_s;
        let v = &self.vehicle;
        // Explicit Euler on u̇ = −(b/m) u is stable for dt < 2 m / b and free
        // of sign flips for dt <= m / b (SPEC §2 integrates with explicit Euler).
        let constants = [
            (
                "vehicle.mass_kg / vehicle.damping_surge_nspm",
                v.mass_kg,
                v.damping_surge_nspm,
            ),
            (
                "vehicle.mass_kg / vehicle.damping_sway_nspm",
                v.mass_kg,
                v.damping_sway_nspm,
            ),
            (
                "vehicle.inertia_kgm2 / vehicle.damping_yaw_nmsprad",
                v.inertia_kgm2,
                v.damping_yaw_nmsprad,
            ),
        ];
        for (words, num, den) in constants {
            if den > 0.0 && dt > num / den {
                return Err(SimError::invalid(
                    "sim.dt_s",
                    dt,
                    format!(
                        "<= {words} (= {} s, the damping time constant; explicit Euler \
                         is unstable past twice it)",
                        num / den
                    ),
                ));
            }
        }
        Ok(())
    }

    /// [`SimScenario::validate`] plus the rules that make a run's *scores*
    /// defined (SPEC §5), which a bare simulation does not need: IMU samples
    /// between fixes (else there is no dead reckoning to score) and outages
    /// that leave at least [`MIN_FIXES`] fixes (else no estimator starts).
    pub fn validate_for_scoring(&self) -> Result<(), SimError> {
        self.validate()?;
        // A fix at every IMU sample leaves no dead reckoning to score (SPEC §5 DR RMSE).
        let max_gnss = self.imu.rate_hz / 2.0;
        if self.gnss.rate_hz > max_gnss {
            return Err(SimError::invalid(
                "gnss.rate_hz",
                self.gnss.rate_hz,
                format!(
                    "<= imu.rate_hz / 2 (= {max_gnss} Hz, so that IMU samples fall between fixes)"
                ),
            ));
        }
        let kept = fixes_outside_outages(
            self.gnss.rate_hz,
            self.sim.duration_s,
            &self.gnss.outages,
            MIN_FIXES,
        );
        if kept < MIN_FIXES {
            let last = self.gnss.outages.len().saturating_sub(1);
            return Err(SimError::invalid(
                format!("gnss.outages[{last}].t_end_s"),
                self.gnss.outages.get(last).map_or(f64::NAN, |o| o.t_end_s),
                format!(
                    "outages that leave at least {MIN_FIXES} GNSS fixes in [0, sim.duration_s] \
                     (these leave {kept}; an estimator needs one fix to start and one to correct)"
                ),
            ));
        }
        Ok(())
    }
}

/// How many fix times k / rate (k = 0, 1, …, t <= duration) lie outside
/// every outage, counted up to `enough`: the outages are merged into
/// disjoint spans and each span is jumped over, so the cost is
/// O(outages · log outages + enough), not O(fixes).
fn fixes_outside_outages(
    rate_hz: f64,
    duration_s: f64,
    outages: &[Outage],
    enough: usize,
) -> usize {
    let mut spans: Vec<(f64, f64)> = outages.iter().map(|o| (o.t_start_s, o.t_end_s)).collect();
    spans.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut merged: Vec<(f64, f64)> = Vec::with_capacity(spans.len());
    for (start, end) in spans {
        match merged.last_mut() {
            Some(last) if start <= last.1 => last.1 = last.1.max(end),
            _ => merged.push((start, end)),
        }
    }
    let (mut kept, mut k, mut i) = (0usize, 0u64, 0usize);
    while kept < enough {
        let t = k as f64 / rate_hz;
        if t > duration_s {
            break;
        }
        while i < merged.len() && merged[i].1 <= t {
            i += 1;
        }
        match merged.get(i) {
            Some(&(start, end)) if start <= t => {
                // First fix time at or after the span's end (computed from k as
                // the simulator does; the float guess is corrected both ways).
                let mut next = ((end * rate_hz).floor() as u64).max(k + 1);
                while next > k + 1 && (next - 1) as f64 / rate_hz >= end {
                    next -= 1;
                }
                while (next as f64 / rate_hz) < end {
                    next += 1;
                }
                k = next;
            }
            _ => {
                kept += 1;
                k += 1;
            }
        }
    }
    kept
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_spec_table_3_and_valid() {
        let s = SimScenario::default();
        assert_eq!(s.validate(), Ok(()));
        assert_eq!(s.gnss.sigma_m, 2.5);
        assert_eq!(s.gnss.rate_hz, 1.0);
        assert_eq!(s.imu.rate_hz, 20.0);
        assert!((s.imu.heading_sigma_rad - 0.087_266_462_599_716_48).abs() < 1e-15);
        assert!((s.imu.gyro_sigma_radps - 0.087_266_462_599_716_48).abs() < 1e-15);
        assert_eq!(s.imu.accel_sigma_mps2, 0.6);
        // Fx / bx = 2 m/s, m / bx = 2 s (SPEC §2 defaults).
        assert_eq!(s.forcing[0].fx_n / s.vehicle.damping_surge_nspm, 2.0);
        assert_eq!(s.vehicle.mass_kg / s.vehicle.damping_surge_nspm, 2.0);
    }

    #[test]
    fn zero_damping_is_allowed() {
        let mut s = SimScenario::default();
        s.vehicle.damping_surge_nspm = 0.0;
        s.vehicle.damping_sway_nspm = 0.0;
        s.vehicle.damping_yaw_nmsprad = 0.0;
        assert_eq!(s.validate(), Ok(()));
    }

    #[test]
    fn dt_equal_to_sensor_period_is_allowed() {
        let mut s = SimScenario::default();
        s.sim.dt_s = 0.05; // = 1 / 20 Hz
        assert_eq!(s.validate(), Ok(()));
    }

    #[test]
    fn fixes_outside_outages_by_hand() {
        let o = |a: f64, b: f64| Outage {
            t_start_s: a,
            t_end_s: b,
        };
        // 1 Hz over [0, 10]: 11 fixes; [0, 10) drops 0…9, leaves 10.
        assert_eq!(fixes_outside_outages(1.0, 10.0, &[o(0.0, 10.0)], 5), 1);
        assert_eq!(fixes_outside_outages(1.0, 10.0, &[o(0.0, 11.0)], 5), 0);
        assert_eq!(fixes_outside_outages(1.0, 10.0, &[], 5), 5);
        // Overlapping and unsorted: [2, 5) ∪ [0, 3) ∪ [5, 9.5) leave 10 only.
        assert_eq!(
            fixes_outside_outages(1.0, 10.0, &[o(2.0, 5.0), o(0.0, 3.0), o(5.0, 9.5)], 5),
            1
        );
        // [0.5, 9.5) at 1 Hz drops 1…9 and leaves 0 and 10.
        assert_eq!(fixes_outside_outages(1.0, 10.0, &[o(0.5, 9.5)], 5), 2);
    }

    #[test]
    fn physical_ranges_refuse_the_issue_11_values() {
        let field_of = |s: &SimScenario| match s.validate_for_scoring() {
            Err(SimError::InvalidParameter { field, .. }) => field,
            Ok(()) => "accepted".into(),
        };
        let mut s = SimScenario::default();
        s.vehicle.mass_kg = 1e-300;
        assert_eq!(field_of(&s), "vehicle.mass_kg");
        let mut s = SimScenario::default();
        s.forcing[0].fx_n = 1e300;
        assert_eq!(field_of(&s), "forcing[0].fx_n");
        let mut s = SimScenario::default();
        s.initial.r_radps = 1e300;
        assert_eq!(field_of(&s), "initial.r_radps");
        let mut s = SimScenario::default();
        s.imu.accel_sigma_mps2 = 1e300;
        assert_eq!(field_of(&s), "imu.accel_sigma_mps2");
        let mut s = SimScenario::default();
        s.gnss.rate_hz = 20.0;
        assert_eq!(field_of(&s), "gnss.rate_hz");
        let mut s = SimScenario::default();
        s.gnss.outages.push(Outage {
            t_start_s: 0.0,
            t_end_s: 61.0,
        });
        assert_eq!(field_of(&s), "gnss.outages[0].t_end_s");
        let mut s = SimScenario::default();
        s.vehicle.mass_kg = 0.2; // m / by = 5 ms >= dt = 1 ms is fine …
        assert_eq!(field_of(&s), "accepted");
        s.sim.dt_s = 0.006; // … 6 ms is not
        assert_eq!(field_of(&s), "sim.dt_s");
    }
}
