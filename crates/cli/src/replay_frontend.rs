//! The replay front end's flags (`vdbench replay --imu-rate …, --init …,
//! --static-…`) and their mapping onto [`FrontEndOptions`]. Kept apart from
//! the rest of `vdbench replay` so the experiment code can move without
//! them.

use vdbench_replay::{FrontEndOptions, ImuRate, InitMode, StaticDetect};

/// `--imu-rate`: `native`, `auto` or a rate in Hz.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ImuRateChoice {
    /// The log's rate below 40 Hz, else block-averaged to 20 Hz.
    Auto,
    /// Every sample as logged.
    Native,
    /// Block-averaged to this rate \[Hz\] (at most the log's rate).
    Hz(f64),
}

/// Parses `--imu-rate`.
pub fn parse_imu_rate(s: &str) -> Result<ImuRateChoice, String> {
    match s.trim() {
        "native" => Ok(ImuRateChoice::Native),
        "auto" => Ok(ImuRateChoice::Auto),
        t => t
            .parse::<f64>()
            .ok()
            .filter(|v| v.is_finite() && *v > 0.0)
            .map(ImuRateChoice::Hz)
            .ok_or_else(|| format!("expected `native`, `auto` or a rate > 0 in Hz, got `{s}`")),
    }
}

/// `--init`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum InitChoice {
    /// From a static window: it must be still by the IMU and by the GNSS
    /// (a window the GNSS sees moving is an error).
    Static,
    /// In motion: level from the mean specific force minus the GNSS
    /// acceleration (or the log's roll_rad/pitch_rad), heading from the
    /// GNSS course, gyro bias left to the filter.
    Moving,
    /// Static where a window is truly static, else moving.
    Auto,
}

/// The front-end flags of `vdbench replay`.
#[derive(Debug, Clone, PartialEq, clap::Args)]
pub struct FrontEndFlags {
    /// Estimator iteration rate: `native` (every IMU sample), a rate in Hz
    /// to block-average down to, or `auto` (default: native below 40 Hz,
    /// else block-averaged to 20 Hz).
    #[arg(long, value_name = "native|HZ", value_parser = parse_imu_rate, default_value = "auto")]
    pub imu_rate: ImuRateChoice,
    /// Initialisation of levelling, gyro bias and accelerometer scale.
    #[arg(long, value_enum, default_value_t = InitChoice::Auto)]
    pub init: InitChoice,
    /// Largest GNSS speed in a static window [m/s].
    #[arg(long, value_name = "MPS", default_value_t = StaticDetect::default().max_gnss_speed_mps)]
    pub static_max_speed: f64,
    /// Static-window length [s].
    #[arg(long, value_name = "S", default_value_t = StaticDetect::default().window_s)]
    pub static_window: f64,
    /// Search the first S seconds of the log for the static window [s].
    #[arg(long, value_name = "S", default_value_t = StaticDetect::default().max_search_s)]
    pub static_search: f64,
    /// Largest per-axis accelerometer std in a static window [m/s²].
    #[arg(long, value_name = "MPS2", default_value_t = StaticDetect::default().max_accel_std_mps2)]
    pub static_max_accel_std: f64,
    /// Largest per-axis gyro std in a static window [rad/s].
    #[arg(long, value_name = "RADPS", default_value_t = StaticDetect::default().max_gyro_std_radps)]
    pub static_max_gyro_std: f64,
    /// Averaging window of the in-motion initialisation at the log's start [s].
    #[arg(long, value_name = "S", default_value_t = vdbench_replay::MovingInit::default().window_s)]
    pub moving_init_window: f64,
}

impl FrontEndFlags {
    /// Sets the options these flags control. The ranges are checked by
    /// [`FrontEndOptions::validate`], whose errors name the option key.
    pub fn apply(&self, opts: &mut FrontEndOptions) {
        opts.imu_rate = match self.imu_rate {
            ImuRateChoice::Auto => ImuRate::Auto,
            ImuRateChoice::Native => ImuRate::Native,
            ImuRateChoice::Hz(rate_hz) => ImuRate::BlockAverage { rate_hz },
        };
        opts.init = match self.init {
            InitChoice::Static => InitMode::Static,
            InitChoice::Moving => InitMode::Moving,
            InitChoice::Auto => InitMode::Auto,
        };
        opts.static_detect = StaticDetect {
            window_s: self.static_window,
            max_search_s: self.static_search,
            max_accel_std_mps2: self.static_max_accel_std,
            max_gyro_std_radps: self.static_max_gyro_std,
            max_gnss_speed_mps: self.static_max_speed,
        };
        opts.moving_init.window_s = self.moving_init_window;
    }

    /// Checks the values clap cannot; errors name the flag.
    pub fn validate(&self) -> Result<(), String> {
        let checks = [
            (
                "--static-max-speed",
                self.static_max_speed,
                0.0,
                "a finite speed ≥ 0 m/s",
            ),
            (
                "--static-window",
                self.static_window,
                f64::MIN_POSITIVE,
                "a finite time > 0 s",
            ),
            (
                "--static-search",
                self.static_search,
                self.static_window,
                "finite and ≥ --static-window",
            ),
            (
                "--static-max-accel-std",
                self.static_max_accel_std,
                f64::MIN_POSITIVE,
                "a finite std > 0 m/s²",
            ),
            (
                "--static-max-gyro-std",
                self.static_max_gyro_std,
                f64::MIN_POSITIVE,
                "a finite std > 0 rad/s",
            ),
            (
                "--moving-init-window",
                self.moving_init_window,
                f64::MIN_POSITIVE,
                "a finite time > 0 s",
            ),
        ];
        for (flag, value, min, allowed) in checks {
            if !(value.is_finite() && value >= min) {
                return Err(format!("{flag} {value}: allowed {allowed}"));
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Parser;

    #[derive(Parser)]
    struct Cli {
        #[command(flatten)]
        f: FrontEndFlags,
    }

    #[test]
    fn defaults_are_the_library_defaults() {
        let c = Cli::parse_from(["x"]);
        let mut o = FrontEndOptions {
            imu_rate: ImuRate::Native,
            ..FrontEndOptions::default()
        };
        c.f.apply(&mut o);
        assert_eq!(o, FrontEndOptions::default());
        c.f.validate().unwrap();
    }

    #[test]
    fn flags_map_and_are_checked() {
        let c = Cli::parse_from([
            "x",
            "--imu-rate",
            "native",
            "--init",
            "moving",
            "--static-max-speed",
            "2",
        ]);
        let mut o = FrontEndOptions::default();
        c.f.apply(&mut o);
        assert_eq!((o.imu_rate, o.init), (ImuRate::Native, InitMode::Moving));
        assert_eq!(o.static_detect.max_gnss_speed_mps, 2.0);
        let c = Cli::parse_from(["x", "--imu-rate", "50"]);
        c.f.apply(&mut o);
        assert_eq!(o.imu_rate, ImuRate::BlockAverage { rate_hz: 50.0 });
        assert!(parse_imu_rate("fast").unwrap_err().contains("native"));
        assert!(parse_imu_rate("-3").is_err());
        let c = Cli::parse_from(["x", "--static-window", "10", "--static-search", "5"]);
        assert!(c.f.validate().unwrap_err().starts_with("--static-search 5"));
    }
}
