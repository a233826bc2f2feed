//! The replay front end's settings: the `[replay]` table of a scenario file
//! and the flags of `vdbench replay` (`--imu-rate …, --init …, --static-…`,
//! derived with clap when the `clap` feature is on), their range rules, and
//! their mapping onto [`FrontEndOptions`].

use vdbench_replay::{FrontEndOptions, ImuRate, InitMode, StaticDetect};

use crate::{ConfigError, SourceDoc};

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

/// `--init`, and `init` of the `[replay]` table.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Deserialize, serde::Serialize)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
#[serde(rename_all = "lowercase")]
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

/// `imu_rate` of the `[replay]` table: `"native"`, `"auto"` or a rate in Hz.
#[derive(Debug, Clone, PartialEq, serde::Deserialize, serde::Serialize)]
#[serde(untagged)]
pub enum ImuRateKey {
    /// A rate in Hz.
    Hz(f64),
    /// `"native"` or `"auto"`.
    Name(String),
}

/// The `[replay]` table of the file given to `vdbench replay --config`: the
/// same settings as the front-end flags, which override it. Only `vdbench
/// replay` reads it; `vdbench run` ignores it.
#[derive(Debug, Clone, Default, PartialEq, serde::Deserialize, serde::Serialize)]
#[serde(default, deny_unknown_fields)]
pub struct ReplayTable {
    /// `--imu-rate`: `"native"`, `"auto"` or a rate \[Hz\]. Default `"auto"`.
    pub imu_rate: Option<ImuRateKey>,
    /// `--init`: `"static"`, `"moving"` or `"auto"`. Default `"auto"`.
    pub init: Option<InitChoice>,
    /// `--static-max-speed` [m/s]. Default 0.5.
    pub static_max_speed_mps: Option<f64>,
    /// `--static-window` \[s\]. Default 5.
    pub static_window_s: Option<f64>,
    /// `--static-search` \[s\]. Default 60.
    pub static_search_s: Option<f64>,
    /// `--static-max-accel-std` [m/s²]. Default 0.3.
    pub static_max_accel_std_mps2: Option<f64>,
    /// `--static-max-gyro-std` [rad/s]. Default 0.1.
    pub static_max_gyro_std_radps: Option<f64>,
    /// `--moving-init-window` \[s\]. Default 2.
    pub moving_init_window_s: Option<f64>,
}

impl ReplayTable {
    /// Every key set (for the schema's key list).
    pub fn full_example() -> Self {
        Self {
            imu_rate: Some(ImuRateKey::Name("auto".into())),
            init: Some(InitChoice::Auto),
            static_max_speed_mps: Some(0.5),
            static_window_s: Some(5.0),
            static_search_s: Some(60.0),
            static_max_accel_std_mps2: Some(0.3),
            static_max_gyro_std_radps: Some(0.1),
            moving_init_window_s: Some(2.0),
        }
    }
}

/// The front-end flags of `vdbench replay`. Each one left out takes the
/// `[replay]` table's key of the `--config` file, else the default shown.
#[derive(Debug, Clone, Default, PartialEq)]
#[cfg_attr(feature = "clap", derive(clap::Args))]
pub struct FrontEndFlags {
    /// Estimator iteration rate: `native` (every IMU sample), a rate in Hz
    /// to block-average down to, or `auto` (native below 40 Hz, else
    /// block-averaged to 20 Hz) [default: auto; key replay.imu_rate]
    #[cfg_attr(feature = "clap", arg(long, value_name = "native|HZ", value_parser = parse_imu_rate))]
    pub imu_rate: Option<ImuRateChoice>,
    /// Initialisation of levelling, gyro bias and accelerometer scale
    /// [default: auto; key replay.init]
    #[cfg_attr(feature = "clap", arg(long, value_enum))]
    pub init: Option<InitChoice>,
    /// Largest GNSS speed in a static window [m/s] [default: 0.5; key
    /// replay.static_max_speed_mps]
    #[cfg_attr(feature = "clap", arg(long, value_name = "MPS"))]
    pub static_max_speed: Option<f64>,
    /// Static-window length [s] [default: 5; key replay.static_window_s]
    #[cfg_attr(feature = "clap", arg(long, value_name = "S"))]
    pub static_window: Option<f64>,
    /// Search the first S seconds of the log for the static window [s]
    /// [default: 60; key replay.static_search_s]
    #[cfg_attr(feature = "clap", arg(long, value_name = "S"))]
    pub static_search: Option<f64>,
    /// Largest per-axis accelerometer std in a static window [m/s²]
    /// [default: 0.3; key replay.static_max_accel_std_mps2]
    #[cfg_attr(feature = "clap", arg(long, value_name = "MPS2"))]
    pub static_max_accel_std: Option<f64>,
    /// Largest per-axis gyro std in a static window [rad/s] [default: 0.1;
    /// key replay.static_max_gyro_std_radps]
    #[cfg_attr(feature = "clap", arg(long, value_name = "RADPS"))]
    pub static_max_gyro_std: Option<f64>,
    /// Averaging window of the in-motion initialisation at the log's start
    /// [s] [default: 2; key replay.moving_init_window_s]
    #[cfg_attr(feature = "clap", arg(long, value_name = "S"))]
    pub moving_init_window: Option<f64>,
}

impl FrontEndFlags {
    /// Fills every flag left out from the `[replay]` table (already checked
    /// by [`check_table`]).
    pub fn fill_from(&mut self, t: &ReplayTable) {
        self.imu_rate = self.imu_rate.or(match &t.imu_rate {
            Some(ImuRateKey::Hz(h)) => Some(ImuRateChoice::Hz(*h)),
            Some(ImuRateKey::Name(n)) => parse_imu_rate(n).ok(),
            None => None,
        });
        self.init = self.init.or(t.init);
        let fill = |f: &mut Option<f64>, v: Option<f64>| *f = f.or(v);
        fill(&mut self.static_max_speed, t.static_max_speed_mps);
        fill(&mut self.static_window, t.static_window_s);
        fill(&mut self.static_search, t.static_search_s);
        fill(&mut self.static_max_accel_std, t.static_max_accel_std_mps2);
        fill(&mut self.static_max_gyro_std, t.static_max_gyro_std_radps);
        fill(&mut self.moving_init_window, t.moving_init_window_s);
    }

    /// Sets the options these flags control (defaults: the library's).
    pub fn apply(&self, opts: &mut FrontEndOptions) {
        let d = FrontEndOptions::default();
        opts.imu_rate = match self.imu_rate {
            None | Some(ImuRateChoice::Auto) => ImuRate::Auto,
            Some(ImuRateChoice::Native) => ImuRate::Native,
            Some(ImuRateChoice::Hz(rate_hz)) => ImuRate::BlockAverage { rate_hz },
        };
        opts.init = match self.init {
            Some(InitChoice::Static) => InitMode::Static,
            Some(InitChoice::Moving) => InitMode::Moving,
            None | Some(InitChoice::Auto) => InitMode::Auto,
        };
        let sd = d.static_detect;
        opts.static_detect = StaticDetect {
            window_s: self.static_window.unwrap_or(sd.window_s),
            max_search_s: self.static_search.unwrap_or(sd.max_search_s),
            max_accel_std_mps2: self.static_max_accel_std.unwrap_or(sd.max_accel_std_mps2),
            max_gyro_std_radps: self.static_max_gyro_std.unwrap_or(sd.max_gyro_std_radps),
            max_gnss_speed_mps: self.static_max_speed.unwrap_or(sd.max_gnss_speed_mps),
        };
        opts.moving_init.window_s = self.moving_init_window.unwrap_or(d.moving_init.window_s);
    }

    /// Checks the values given on the command line; errors name the flag.
    pub fn validate(&self) -> Result<(), String> {
        for (flag, value, rule) in self.values() {
            if let Some(v) = value {
                if let Err(allowed) = rule.check(v, self) {
                    return Err(format!("{flag} {v}: allowed {allowed}"));
                }
            }
        }
        Ok(())
    }

    fn values(&self) -> [(&'static str, Option<f64>, Rule); 6] {
        [
            (
                "--static-max-speed",
                self.static_max_speed,
                Rule::NonNegative,
            ),
            ("--static-window", self.static_window, Rule::Positive),
            ("--static-search", self.static_search, Rule::AtLeastWindow),
            (
                "--static-max-accel-std",
                self.static_max_accel_std,
                Rule::Positive,
            ),
            (
                "--static-max-gyro-std",
                self.static_max_gyro_std,
                Rule::Positive,
            ),
            (
                "--moving-init-window",
                self.moving_init_window,
                Rule::Positive,
            ),
        ]
    }
}

/// The range rule of one front-end value.
#[derive(Debug, Clone, Copy)]
enum Rule {
    Positive,
    NonNegative,
    AtLeastWindow,
}

impl Rule {
    fn check(self, v: f64, f: &FrontEndFlags) -> Result<(), &'static str> {
        let window = f.static_window.unwrap_or(StaticDetect::default().window_s);
        let ok = v.is_finite()
            && match self {
                Self::Positive => v > 0.0,
                Self::NonNegative => v >= 0.0,
                Self::AtLeastWindow => v >= window,
            };
        match (ok, self) {
            (true, _) => Ok(()),
            (false, Self::Positive) => Err("a finite value > 0"),
            (false, Self::NonNegative) => Err("a finite value ≥ 0"),
            (false, Self::AtLeastWindow) => Err("finite and ≥ the static window"),
        }
    }
}

/// Checks the `[replay]` table of a scenario file; errors are positioned
/// (file, line, column, key, value, allowed).
pub fn check_table(src: &SourceDoc, t: &ReplayTable) -> Result<(), ConfigError> {
    if let Some(ImuRateKey::Name(n)) = &t.imu_rate {
        if !matches!(n.as_str(), "native" | "auto") {
            return Err(src.invalid_value(
                "replay.imu_rate",
                n,
                "\"native\", \"auto\" or a rate > 0 Hz",
            ));
        }
    }
    if let Some(ImuRateKey::Hz(h)) = t.imu_rate {
        if !(h.is_finite() && h > 0.0) {
            return Err(src.invalid_value(
                "replay.imu_rate",
                h,
                "\"native\", \"auto\" or a rate > 0 Hz",
            ));
        }
    }
    let mut flags = FrontEndFlags::default();
    flags.fill_from(t);
    let keys = [
        "replay.static_max_speed_mps",
        "replay.static_window_s",
        "replay.static_search_s",
        "replay.static_max_accel_std_mps2",
        "replay.static_max_gyro_std_radps",
        "replay.moving_init_window_s",
    ];
    for ((_, value, rule), key) in flags.values().into_iter().zip(keys) {
        if let Some(v) = value {
            if let Err(allowed) = rule.check(v, &flags) {
                return Err(src.invalid_value(key, v, allowed));
            }
        }
    }
    Ok(())
}

#[cfg(all(test, feature = "clap"))]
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

    fn table(text: &str) -> Result<ReplayTable, ConfigError> {
        let src = SourceDoc::parse(text, "r.toml")?;
        #[derive(serde::Deserialize)]
        struct F {
            #[serde(default)]
            replay: ReplayTable,
        }
        let f: F = src.deserialize()?;
        check_table(&src, &f.replay)?;
        Ok(f.replay)
    }

    #[test]
    fn the_replay_table_fills_what_the_flags_leave_out() {
        let t = table(
            "[replay]\nimu_rate = \"native\"\ninit = \"moving\"\nstatic_max_speed_mps = 1.5\n",
        )
        .unwrap();
        let mut c = Cli::parse_from(["x", "--static-max-speed", "0.2"]);
        c.f.fill_from(&t);
        let mut o = FrontEndOptions::default();
        c.f.apply(&mut o);
        assert_eq!((o.imu_rate, o.init), (ImuRate::Native, InitMode::Moving));
        assert_eq!(o.static_detect.max_gnss_speed_mps, 0.2, "the flag wins");
        let t = table("[replay]\nimu_rate = 10.0\n").unwrap();
        assert_eq!(t.imu_rate, Some(ImuRateKey::Hz(10.0)));
    }

    #[test]
    fn bad_replay_keys_are_positioned() {
        let e = table("[replay]\nimu_rate = \"fast\"\n")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("r.toml:2:") && e.contains("replay.imu_rate"),
            "{e}"
        );
        let e = table("[replay]\n\nstatic_window_s = -1.0\n")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("r.toml:3:") && e.contains("replay.static_window_s"),
            "{e}"
        );
        let e = table("[replay]\nwindow = 3\n").unwrap_err().to_string();
        assert!(e.contains("window"), "{e}");
        let e = table("[replay]\ninit = \"later\"\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("replay.init") || e.contains("later"), "{e}");
    }
}
