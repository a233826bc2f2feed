//! `vdbench allan IMU_LOG`: IMU noise from data (issue 22, item 6). The
//! overlapping Allan deviation of each IMU axis over a window of a log (a
//! standstill), the white noise, bias instability and rate random walk read
//! off it, and a Kalibr-style `imu.yaml` of them. The computation is
//! `vdbench_replay::allan`; the log, its window, the table, plot and
//! files are [`vdbench_study::allan`]'s; this file parses the flags and
//! wires.

use anyhow::{Context, Result};
use std::io::Write;
use std::path::PathBuf;
use vdbench_replay::allan::{analyse, format_kalibr_yaml, AllanOptions};
use vdbench_study::allan::{
    allan_error, csv_text, default_out, load, plot, select_window, write_table, Window,
};
use vdbench_sweep::write_atomic;

use crate::log_flags::LogFlags;

const AFTER_HELP: &str = "\
IMU_LOG is a log as `vdbench replay` takes it (a log directory or a file in it:
documented CSV, RTKLIB .pos + raw IMU + .tag; a ROS 2 .mcap, .db3 or bag directory or
a ROS 1 .bag, its topics chosen as replay chooses them), or a plain imu.csv in the
documented format (t_s,ax_mps2,ay_mps2[,az_mps2],gx_radps,gy_radps,gz_radps). Repeated rows are dropped
as the replay front end drops them. The samples are taken as uniform at their median
interval τ0 (nothing is resampled); a window with a gap over 5 τ0 is refused.

Read off each axis's curve: white noise N (the −1/2 line, at τ = 1 s), bias instability
B (the minimum / 0.664) and rate random walk K (the +1/2 line, σ = K √(τ/3)). Where a
slope is not reached within the window the value is the bound of a line of that slope
touching the curve from below, marked ≤.

Files in --out (default results/allan/<log name>): allan.csv (τ and σ per axis),
allan.png and allan.svg (log10 σ against log10 τ, data and fitted lines), imu.yaml
(Kalibr: accelerometer_noise_density, accelerometer_random_walk, gyroscope_noise_density,
gyroscope_random_walk, update_rate; each the mean over the sensor's three axes).

Examples:
  vdbench allan ../shared/data/rtklibexplorer_drive_0708 --static
  vdbench allan ../shared/data/rtklibexplorer_drive_0708 --start 0 --end 30 \\
      --out /tmp/allan
  vdbench allan my_log/imu.csv --out /tmp/allan
  vdbench allan robot.mcap --imu-topic /imu/data --gnss-topic /gnss/fix --static

Exit status: 0 success, 2 invalid input (arguments, malformed or gappy logs), 1 other failures.";

/// Arguments of `vdbench allan`.
#[derive(Debug, Clone, clap::Args)]
#[command(after_help = AFTER_HELP)]
pub struct AllanArgs {
    /// The IMU log: a log directory or file as `vdbench replay` takes, or an imu.csv.
    #[arg(value_name = "IMU_LOG")]
    pub log: PathBuf,
    /// Window start [s after the log's first IMU sample] (default: the first sample).
    #[arg(long, value_name = "S", allow_negative_numbers = true)]
    pub start: Option<f64>,
    /// Window end [s after the log's first IMU sample] (default: the last sample).
    #[arg(long, value_name = "S", allow_negative_numbers = true)]
    pub end: Option<f64>,
    /// Use the longest static stretch of the log (the front end's static test,
    /// 5 s windows over the whole log, and the GNSS speed where the log has it).
    #[arg(long = "static", conflicts_with_all = ["start", "end"])]
    pub static_stretch: bool,
    /// Output directory (default results/allan/<log name>).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// How the log is read, as `vdbench replay` reads it (here only the
    /// topics, --cut-start and --imu-every apply).
    #[command(
        flatten,
        next_help_heading = "Reading the log (the flags of vdbench replay)"
    )]
    pub log_flags: LogFlags,
}

/// Runs the command.
pub fn run(args: &AllanArgs) -> Result<()> {
    args.log_flags.only_imu_reading("allan")?;
    let log = load(&args.log, &args.log_flags.log_options())?;
    let w = Window {
        start_s: args.start,
        end_s: args.end,
        static_window: args.static_stretch,
    };
    let (window, desc) = select_window(&w, &log)?;
    let report =
        analyse(&window, &AllanOptions::default()).map_err(|e| allan_error(&log.imu_file, e))?;
    let s = report.sampling;
    let out_dir = args.out.clone().unwrap_or_else(|| default_out(&args.log));
    std::fs::create_dir_all(&out_dir).with_context(|| format!("creating {}", out_dir.display()))?;
    let header = [
        format!("vdbench allan {}", args.log.display()),
        format!(
            "window ({desc} after the log's first IMU sample): {} samples, {:.1} s",
            s.n_samples,
            s.t_last_s - s.t_first_s
        ),
        format!(
            "τ0 = {:.5} s, the median sample interval (mean {:.5} s, largest {:.4} s after t = {:.3} s); \
             samples taken as uniform, not resampled",
            s.tau0_s, s.mean_interval_s, s.max_interval_s, s.max_interval_at_s
        ),
        format!(
            "overlapping Allan deviation at {} cluster sizes, τ = {:.4}–{:.3} s",
            report.m.len(),
            report.tau_s.first().copied().unwrap_or(f64::NAN),
            report.tau_s.last().copied().unwrap_or(f64::NAN)
        ),
    ];
    let mut out = std::io::stdout().lock();
    for line in header.iter().chain(&log.notes) {
        writeln!(out, "{line}")?;
    }
    write_table(&mut out, &report)?;

    let csv_path = out_dir.join("allan.csv");
    write_atomic(&csv_path, csv_text(&report).as_bytes())
        .with_context(|| format!("writing {}", csv_path.display()))?;
    let caption = format!("{} — {desc}, τ0 = {:.4} s", args.log.display(), s.tau0_s);
    plot(&report, &out_dir.join("allan"), &caption)?;
    let (noise, bounds) = report.kalibr();
    let mut comments: Vec<String> = header.to_vec();
    comments.push(
        "each value: the MEAN over the sensor's axes present (x, y, z); ≤ values are bounds".into(),
    );
    let yaml = format_kalibr_yaml(&noise, bounds, &comments);
    let yaml_path = out_dir.join("imu.yaml");
    write_atomic(&yaml_path, yaml.as_bytes())
        .with_context(|| format!("writing {}", yaml_path.display()))?;
    for f in ["allan.csv", "allan.png", "allan.svg", "imu.yaml"] {
        writeln!(out, "wrote {}", out_dir.join(f).display())?;
    }
    Ok(())
}
