//! Scenario parameters (SPEC §2) and their validation.
//!
//! Plain structs with public fields and SPEC defaults; [`SimScenario::validate`]
//! refuses anything the simulator cannot run faithfully, naming the dotted
//! field, the value and the allowed range (STYLE "Parameters").

use crate::error::SimError;

/// Most fixes or samples one sensor may produce in one run. Guards against
/// a scenario whose outputs would not fit in memory (an abort is a panic the
/// user cannot catch).
pub const MAX_SAMPLES_PER_SENSOR: f64 = 1e7;

/// Most explicit-Euler steps one run may take (about ten seconds of CPU).
pub const MAX_STEPS: f64 = 1e9;

/// Rigid-body parameters of the planar vehicle (SPEC §2).
///
/// The thesis gives no vehicle values; the defaults reproduce its described
/// behaviour: Fx = 20 N gives a 2 m/s steady surge with a 2 s time constant,
/// Mz = 1 N·m a 0.2 rad/s yaw rate.
#[derive(Debug, Clone, PartialEq)]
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
}

impl Default for VehicleParams {
    fn default() -> Self {
        Self {
            mass_kg: 20.0,
            inertia_kgm2: 5.0,
            damping_surge_nspm: 10.0,
            damping_sway_nspm: 40.0,
            damping_yaw_nmsprad: 5.0,
            coriolis: true,
        }
    }
}

/// One piecewise-constant body-frame forcing segment, active on
/// `t_start_s <= t < t_end_s`; overlapping segments add (SPEC §2).
///
/// Default: all zero (an empty, invalid segment — set the times).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ForcingSegment {
    /// Start time (s), inclusive.
    pub t_start_s: f64,
    /// End time (s), exclusive.
    pub t_end_s: f64,
    /// Surge force Fx (N).
    pub fx_n: f64,
    /// Sway force Fy (N).
    pub fy_n: f64,
    /// Yaw moment Mz (N·m).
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
pub struct GnssParams {
    /// Fix rate (Hz). Default 1.
    pub rate_hz: f64,
    /// White-noise standard deviation per map axis (m). Default 2.5.
    pub sigma_m: f64,
    /// Optional time-correlated error added to the white noise. Default off.
    pub gauss_markov: Option<GaussMarkovParams>,
    /// Outages; may overlap. Default none.
    pub outages: Vec<Outage>,
    /// Optional outliers. Default off.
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
    fn default() -> Self {
        Self {
            rate_hz: 20.0,
            heading_sigma_rad: 5f64.to_radians(),
            gyro_sigma_radps: 5f64.to_radians(),
            accel_sigma_mps2: 0.6,
            bias: None,
        }
    }
}

/// Integration settings.
#[derive(Debug, Clone, PartialEq)]
pub struct SimSettings {
    /// Explicit-Euler step (s); at most the shortest sensor period. Default 0.001.
    pub dt_s: f64,
    /// Run length (s); sensors sample at t = k / rate while t <= duration. Default 60.
    pub duration_s: f64,
}

impl Default for SimSettings {
    fn default() -> Self {
        Self {
            dt_s: 0.001,
            duration_s: 60.0,
        }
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
        non_negative("vehicle.damping_yaw_nmsprad", self.damping_yaw_nmsprad)
    }
}

impl ForcingSegment {
    fn validate(&self, i: usize) -> Result<(), SimError> {
        let f = |name: &str| format!("forcing[{i}].{name}");
        non_negative(&f("t_start_s"), self.t_start_s)?;
        after(&f("t_end_s"), self.t_end_s, &f("t_start_s"), self.t_start_s)?;
        finite(&f("fx_n"), self.fx_n)?;
        finite(&f("fy_n"), self.fy_n)?;
        finite(&f("mz_nm"), self.mz_nm)
    }
}

impl InitialState {
    fn validate(&self) -> Result<(), SimError> {
        finite("initial.x_m", self.x_m)?;
        finite("initial.y_m", self.y_m)?;
        finite("initial.psi_rad", self.psi_rad)?;
        finite("initial.u_mps", self.u_mps)?;
        finite("initial.v_mps", self.v_mps)?;
        finite("initial.r_radps", self.r_radps)
    }
}

impl GnssParams {
    fn validate(&self) -> Result<(), SimError> {
        positive("gnss.rate_hz", self.rate_hz)?;
        non_negative("gnss.sigma_m", self.sigma_m)?;
        if let Some(gm) = &self.gauss_markov {
            non_negative("gnss.gauss_markov.sigma_m", gm.sigma_m)?;
            positive("gnss.gauss_markov.tau_s", gm.tau_s)?;
        }
        for (i, o) in self.outages.iter().enumerate() {
            let start = format!("gnss.outages[{i}].t_start_s");
            finite(&start, o.t_start_s)?;
            after(
                &format!("gnss.outages[{i}].t_end_s"),
                o.t_end_s,
                &start,
                o.t_start_s,
            )?;
        }
        if let Some(o) = &self.outliers {
            probability("gnss.outliers.probability", o.probability)?;
            non_negative("gnss.outliers.magnitude_m", o.magnitude_m)?;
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
        }
        Ok(())
    }
}

impl SimScenario {
    /// Checks every parameter; returns the first violation found, in the
    /// order vehicle, forcing, initial, gnss, imu, sim, then the cross-field
    /// rules (step vs. sensor periods, duration vs. GNSS period, run size).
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
}
