//! Parameters of `es-ins` (every field: unit and default) and their checks.

use crate::gate::{GateParams, ResetClock};
use crate::ParamError;

/// The gate `es-ins` starts with: χ² 13.8 (2 dof, 99.9 %), a reset to the
/// fix after 5 s without an accepted one and 3 rejections in a row (so
/// that one outlier after an outage cannot capture the filter), counted
/// from the last accepted fix (PX4 EKF2).
pub const ES_INS_GATE: GateParams = GateParams {
    chi2: 13.8,
    reset_after_s: 5.0,
    min_rejections: 3,
    clock: ResetClock::SinceLastAccept,
};

/// How the attitude is mechanised.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Attitude {
    /// Full 3D attitude from the unlevelled 3D IMU reading
    /// ([`vdbench_types::Imu3d`]) when the stream carries one; level (roll =
    /// pitch = 0, from the planar channels) when it does not (the simulator).
    #[default]
    ThreeD,
    /// Always level, from the front end's levelled planar channels (a_x, a_y,
    /// r) — the planar model of the other estimators (the ablation of 3D attitude).
    Level,
}

/// When the AHRS heading `ImuSample::psi_rad` is fused as a measurement.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum HeadingUpdates {
    /// On planar streams (no 3D reading: the simulator's independent AHRS);
    /// off when the stream has a 3D reading, whose ψ the replay front end
    /// integrates from the very gyro this filter integrates itself (fusing
    /// it would count that gyro twice and treat its drift as white noise).
    /// The first finite ψ always initialises the heading.
    #[default]
    Auto,
    /// Every finite ψ is fused (σ = `SensorNoise::heading_sigma_rad`).
    Always,
    /// ψ only initialises the heading.
    Never,
}

/// Where the white IMU noise of the mechanisation comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ImuNoise {
    /// The densities below on 3D streams (real logs: the σ of
    /// [`crate::SensorNoise`] describe the planar channels, by default SPEC
    /// Table 3's simulated robot); `SensorNoise` on planar streams (the
    /// simulator, whose σ are the truth).
    #[default]
    Auto,
    /// Always `SensorNoise`'s accelerometer and gyro σ (per sample).
    Sensor,
    /// Always the densities below.
    Density,
}

/// Parameters of `es-ins`. The white sensor noise (accelerometer and gyro σ
/// per sample, GNSS σ, heading σ) comes from [`crate::SensorNoise`], like
/// every estimator; what is specific to an error-state INS is here.
#[derive(Debug, Clone, PartialEq)]
pub struct EsInsParams {
    /// Attitude mechanisation. Default [`Attitude::ThreeD`].
    pub attitude: Attitude,
    /// Source of the IMU white noise. Default [`ImuNoise::Auto`].
    pub imu_noise: ImuNoise,
    /// Accelerometer white-noise density [m/s²/√Hz] (per-sample σ =
    /// density · √rate). Default 0.05 (0.22 m/s² at 20 Hz): the order of a
    /// consumer MEMS IMU on a vehicle body in motion, where vibration
    /// exceeds the datasheet noise (~7e-4) by two orders of magnitude.
    pub accel_noise_density_mps2_per_sqrt_hz: f64,
    /// Gyro white-noise density [rad/s/√Hz]. Default 0.1 °/s/√Hz (0.45 °/s
    /// at 20 Hz), likewise vibration-dominated (datasheet ~0.004 °/s/√Hz).
    pub gyro_noise_density_radps_per_sqrt_hz: f64,
    /// Estimate accelerometer and gyro biases (6 states). Default true.
    pub bias_states: bool,
    /// Initial accelerometer-bias σ per axis [m/s²]. Default 0.05 (≈ 5 mg:
    /// a consumer MEMS part after its factory trim; at a static start the
    /// horizontal part is indistinguishable from tilt and enters the levelling).
    pub accel_bias_init_sigma_mps2: f64,
    /// Initial gyro-bias σ per axis [rad/s]. Default 0.2 °/s (the residual
    /// of a static-start calibration, or a trimmed MEMS gyro's turn-on bias).
    pub gyro_bias_init_sigma_radps: f64,
    /// Accelerometer-bias random walk [m/s² per √s]. Default 1e-4.
    pub accel_bias_rw_mps2_per_sqrt_s: f64,
    /// Gyro-bias random walk [rad/s per √s]. Default 1e-5 (≈ 0.02 °/s of
    /// drift over 15 min).
    pub gyro_bias_rw_radps_per_sqrt_s: f64,
    /// Initial velocity σ per axis [m/s] when the first fix has no receiver
    /// velocity (velocity 0 is assumed). Default 1 (SPEC §3.8).
    pub init_vel_sigma_mps: f64,
    /// Initial roll/pitch σ [rad] of the 3D attitude, taken from the front
    /// end's levelling of the first sample. Default 2°.
    pub init_tilt_sigma_rad: f64,
    /// Initial heading σ [rad] when no heading is known at the first fix.
    /// Default π.
    pub unknown_heading_sigma_rad: f64,
    /// Receiver-velocity σ per axis [m/s] for fixes that carry one. Default 0.2.
    pub gnss_vel_sigma_mps: f64,
    /// Gate of the GNSS position (and velocity) update
    /// ([`crate::gate`]): the innovation's normalised squared length yᵀS⁻¹y
    /// (χ², 2 degrees of freedom) above `gate.chi2` rejects the fix
    /// (`f64::INFINITY` switches gating off); after `gate.reset_after_s`
    /// without an accepted fix and `gate.min_rejections` rejections in a
    /// row the position is reset to the fix. Default [`ES_INS_GATE`].
    pub gate: GateParams,
    /// Non-holonomic constraint (wheeled vehicles): body lateral and vertical
    /// velocity ≈ 0. Default off.
    pub nhc: bool,
    /// σ of the lateral and vertical body velocity under the NHC [m/s]
    /// (sideslip, suspension and the IMU's lever arm in turns). Default 0.3.
    pub nhc_sigma_mps: f64,
    /// Interval between NHC (and ZUPT) updates [s]: constraints of a fixed
    /// strength per second, whatever the IMU rate. Default 0.1.
    pub constraint_interval_s: f64,
    /// Zero-velocity updates when the IMU is quiet and the speed (receiver
    /// velocity, else the filter's own) is low. Default off.
    pub zupt: bool,
    /// σ of the zero velocity per axis at a stop [m/s]. Default 0.05.
    pub zupt_sigma_mps: f64,
    /// Time constant of the stillness detector's moving statistics [s]. Default 0.5.
    pub zupt_window_s: f64,
    /// Largest standard deviation of the specific force while still, and
    /// largest change of its short-term mean since the stop began [m/s²]
    /// (a car pulling away changes it by its acceleration). Default 0.3.
    pub zupt_max_accel_std_mps2: f64,
    /// Largest mean bias-corrected angular-rate magnitude while still
    /// [rad/s]. Default 0.05.
    pub zupt_max_gyro_radps: f64,
    /// Largest speed while still [m/s]: the receiver's when the fix has a
    /// velocity, else the filter's speed plus its 1σ (an uncertain filter
    /// never declares a stop on the IMU alone). A stop ends when a fix disagrees (χ² > 9.21) or the specific
    /// force changes. Default 0.5.
    pub zupt_max_speed_mps: f64,
    /// σ of the vertical velocity pseudo-measurement v_up ≈ 0 [m/s] applied
    /// at each fix when the NHC is off (GNSS here is horizontal only, and
    /// nothing else bounds the vertical channel of a free vehicle). Default 1.
    pub vertical_vel_sigma_mps: f64,
    /// When ψ is fused. Default [`HeadingUpdates::Auto`].
    pub heading_updates: HeadingUpdates,
    /// Gravity magnitude [m/s²]. Default 9.80665 (standard gravity; a
    /// different local value is absorbed by the vertical accelerometer bias).
    pub gravity_mps2: f64,
}

impl Default for EsInsParams {
    fn default() -> Self {
        Self {
            attitude: Attitude::ThreeD,
            imu_noise: ImuNoise::Auto,
            accel_noise_density_mps2_per_sqrt_hz: 0.05,
            gyro_noise_density_radps_per_sqrt_hz: 0.1f64.to_radians(),
            bias_states: true,
            accel_bias_init_sigma_mps2: 0.05,
            gyro_bias_init_sigma_radps: 0.2f64.to_radians(),
            accel_bias_rw_mps2_per_sqrt_s: 1e-4,
            gyro_bias_rw_radps_per_sqrt_s: 1e-5,
            init_vel_sigma_mps: 1.0,
            init_tilt_sigma_rad: 2f64.to_radians(),
            unknown_heading_sigma_rad: std::f64::consts::PI,
            gnss_vel_sigma_mps: 0.2,
            gate: ES_INS_GATE,
            nhc: false,
            nhc_sigma_mps: 0.3,
            constraint_interval_s: 0.1,
            zupt: false,
            zupt_sigma_mps: 0.05,
            zupt_window_s: 0.5,
            zupt_max_accel_std_mps2: 0.3,
            zupt_max_gyro_radps: 0.05,
            zupt_max_speed_mps: 0.5,
            vertical_vel_sigma_mps: 1.0,
            heading_updates: HeadingUpdates::Auto,
            gravity_mps2: 9.806_65,
        }
    }
}

impl EsInsParams {
    /// The parameters of a wheeled vehicle: these, with NHC and ZUPT on.
    pub fn wheeled(self) -> Self {
        Self {
            nhc: true,
            zupt: true,
            ..self
        }
    }

    /// Checks every field (σ's and times finite and > 0, random walks ≥ 0,
    /// the gate as [`GateParams::validate`]: χ² > 0 or infinite).
    pub fn validate(&self) -> Result<(), ParamError> {
        let positive = [
            (
                "accel_noise_density_mps2_per_sqrt_hz",
                self.accel_noise_density_mps2_per_sqrt_hz,
            ),
            (
                "gyro_noise_density_radps_per_sqrt_hz",
                self.gyro_noise_density_radps_per_sqrt_hz,
            ),
            (
                "accel_bias_init_sigma_mps2",
                self.accel_bias_init_sigma_mps2,
            ),
            (
                "gyro_bias_init_sigma_radps",
                self.gyro_bias_init_sigma_radps,
            ),
            ("init_vel_sigma_mps", self.init_vel_sigma_mps),
            ("init_tilt_sigma_rad", self.init_tilt_sigma_rad),
            ("unknown_heading_sigma_rad", self.unknown_heading_sigma_rad),
            ("gnss_vel_sigma_mps", self.gnss_vel_sigma_mps),
            ("nhc_sigma_mps", self.nhc_sigma_mps),
            ("constraint_interval_s", self.constraint_interval_s),
            ("zupt_sigma_mps", self.zupt_sigma_mps),
            ("zupt_window_s", self.zupt_window_s),
            ("zupt_max_accel_std_mps2", self.zupt_max_accel_std_mps2),
            ("zupt_max_gyro_radps", self.zupt_max_gyro_radps),
            ("zupt_max_speed_mps", self.zupt_max_speed_mps),
            ("vertical_vel_sigma_mps", self.vertical_vel_sigma_mps),
            ("gravity_mps2", self.gravity_mps2),
        ];
        for (field, value) in positive {
            crate::param_error::check_positive(field, value)?;
        }
        for (field, value) in [
            (
                "accel_bias_rw_mps2_per_sqrt_s",
                self.accel_bias_rw_mps2_per_sqrt_s,
            ),
            (
                "gyro_bias_rw_radps_per_sqrt_s",
                self.gyro_bias_rw_radps_per_sqrt_s,
            ),
        ] {
            crate::param_error::check_nonneg(field, value)?;
        }
        self.gate.validate("gate")?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_valid_and_wheeled_switches_both_constraints() {
        let p = EsInsParams::default();
        assert_eq!(p.validate(), Ok(()));
        assert!(!p.nhc && !p.zupt);
        let w = p.clone().wheeled();
        assert!(w.nhc && w.zupt);
        assert_eq!(
            EsInsParams {
                nhc: false,
                zupt: false,
                ..w
            },
            p
        );
    }

    #[test]
    fn validate_names_the_field() {
        let bad = EsInsParams {
            nhc_sigma_mps: 0.0,
            ..EsInsParams::default()
        };
        assert!(matches!(
            bad.validate(),
            Err(ParamError::OutOfRange { field, .. }) if field == "nhc_sigma_mps"
        ));
        let bad = EsInsParams {
            gate: GateParams {
                chi2: f64::NAN,
                ..ES_INS_GATE
            },
            ..EsInsParams::default()
        };
        assert!(bad.validate().is_err());
        let off = EsInsParams {
            gate: GateParams {
                chi2: f64::INFINITY,
                ..ES_INS_GATE
            },
            ..EsInsParams::default()
        };
        assert_eq!(off.validate(), Ok(()));
        let bad = EsInsParams {
            gyro_bias_rw_radps_per_sqrt_s: -1.0,
            ..EsInsParams::default()
        };
        assert!(bad.validate().is_err());
    }
}
