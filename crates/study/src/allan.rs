//! `vdbench allan IMU_LOG` (issue 22, item 6): the IMU samples of a log
//! (any log `vdbench replay` reads, through [`open_log`], or a plain
//! imu.csv), the window (the longest static stretch, or a stated span), the
//! terminal table, allan.csv, the plot and the files. The computation is
//! `vdbench_replay::allan`.

use std::io::Write;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use vdbench_plot::{grid_figure, Mark, Panel, Series, SeriesStyle};
use vdbench_replay::allan::{
    longest_static_run, AllanError, AllanReport, FitKind, SlopeFit, AXIS_NAMES,
    BIAS_INSTABILITY_FACTOR,
};
use vdbench_replay::frontend::drop_repeats;
use vdbench_replay::{logcsv, DriveFormat, PositionRecord, RawImuSample, StaticDetect};
use vdbench_types::portable;

use crate::replay::{open_log, LogOptions};
use crate::UsageError;

/// The window of the analysis.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Window {
    /// Start \[s after the log's first IMU sample\] (default: the first sample).
    pub start_s: Option<f64>,
    /// End \[s after the log's first IMU sample\] (default: the last sample).
    pub end_s: Option<f64>,
    /// The longest static stretch of the log instead.
    pub static_window: bool,
}

/// The IMU samples of a log, repeats dropped, and what was done.
pub struct Loaded {
    /// The IMU samples, repeats dropped.
    pub samples: Vec<RawImuSample>,
    /// The GNSS fixes (the static test's speed).
    pub gnss: Vec<PositionRecord>,
    /// The IMU file (for messages).
    pub imu_file: PathBuf,
    /// What was read and dropped.
    pub notes: Vec<String>,
}

/// A plain imu.csv: a .csv file that is not a raw capture with a `.tag`.
fn is_plain_imu_csv(path: &Path) -> bool {
    let mut tag = path.as_os_str().to_owned();
    tag.push(".tag");
    path.is_file()
        && path.extension().is_some_and(|e| e == "csv")
        && !Path::new(&tag).exists()
        && !path.with_file_name("gnss.csv").is_file()
}

/// Reads the IMU log at `path`: a plain imu.csv, or any log `vdbench
/// replay` reads ([`open_log`] with `options`, bags included), repeats
/// dropped as the front end drops them.
pub fn load(path: &Path, options: &LogOptions) -> Result<Loaded> {
    let usage = |e: vdbench_replay::ReplayError| anyhow::Error::from(UsageError(e.to_string()));
    if !path.exists() {
        return Err(UsageError(format!("{}: no such file or directory", path.display())).into());
    }
    let plain = is_plain_imu_csv(path);
    if plain && *options != LogOptions::default() {
        return Err(UsageError(format!(
            "{}: a plain imu.csv is read as it is (--imu-topic, --cut-start and --imu-every apply to a log or a bag; --start and --end choose the window)",
            path.display()
        ))
        .into());
    }
    let (raw, gnss, imu_file, drop_identical, mut notes) = if plain {
        let imu = logcsv::read_imu(path).map_err(usage)?;
        let notes = vec![format!("format: plain imu.csv ({})", path.display())];
        (imu, Vec::new(), path.to_path_buf(), false, notes)
    } else {
        let drive = open_log(path, options)?;
        let (imu_file, raw_capture) = match &drive.format {
            DriveFormat::DocumentedCsv { imu, .. } => (imu.clone(), false),
            DriveFormat::RtklibTrio { imu, .. } => (imu.clone(), true),
            DriveFormat::Rosbag { bag, .. } => (bag.clone(), false),
        };
        (drive.imu, drive.gnss, imu_file, raw_capture, drive.notes)
    };
    let (samples, dropped) = drop_repeats(&raw, drop_identical);
    notes.push(format!(
        "repeated rows dropped: {} at the previous row's time, {} identical to the previous row{}",
        dropped.same_time,
        dropped.identical_values,
        if drop_identical {
            " (a raw capture's stale re-reads)"
        } else {
            " (kept in this format)"
        }
    ));
    Ok(Loaded {
        samples,
        gnss,
        imu_file,
        notes,
    })
}

/// The largest horizontal GNSS receiver speed in [t0, t1] (NaN without velocity).
fn gnss_speed(gnss: &[PositionRecord], t0_s: f64, t1_s: f64) -> f64 {
    gnss.iter()
        .filter(|r| r.t_s >= t0_s && r.t_s <= t1_s)
        .map(|r| portable::hypot(r.vel_enu_mps[0], r.vel_enu_mps[1]))
        .filter(|v| v.is_finite())
        .fold(f64::NAN, f64::max)
}

/// The window's samples with times relative to the log's first IMU sample,
/// and a description of the window.
pub fn select_window(window: &Window, log: &Loaded) -> Result<(Vec<RawImuSample>, String)> {
    let Some(first) = log.samples.first() else {
        return Err(UsageError(format!("{}: no IMU samples", log.imu_file.display())).into());
    };
    let t0 = first.t_s;
    let span = log.samples.last().map_or(0.0, |s| s.t_s - t0);
    let relative = |s: &RawImuSample| RawImuSample {
        t_s: s.t_s - t0,
        ..*s
    };
    if window.static_window {
        let detect = StaticDetect::default();
        let run = longest_static_run(&log.samples, &detect, |a, b| gnss_speed(&log.gnss, a, b));
        let Some((a, b)) = run else {
            return Err(UsageError(format!(
                "--static: no static {} s window in {} (per-axis std ≤ {} m/s² and ≤ {} rad/s, \
                 GNSS speed ≤ {} m/s): pick one with --start/--end",
                detect.window_s,
                log.imu_file.display(),
                detect.max_accel_std_mps2,
                detect.max_gyro_std_radps,
                detect.max_gnss_speed_mps
            ))
            .into());
        };
        let window: Vec<RawImuSample> = log.samples[a..b].iter().map(relative).collect();
        let desc = format!(
            "--static: the longest static stretch, {:.3}–{:.3} s",
            window[0].t_s,
            window[window.len() - 1].t_s
        );
        return Ok((window, desc));
    }
    let (start, end) = (window.start_s.unwrap_or(0.0), window.end_s.unwrap_or(span));
    for (flag, v) in [("--start", start), ("--end", end)] {
        if !v.is_finite() {
            return Err(UsageError(format!("{flag} {v}: must be a finite time [s]")).into());
        }
    }
    if start >= end {
        return Err(UsageError(format!("--start {start} s must be before --end {end} s")).into());
    }
    let window: Vec<RawImuSample> = log
        .samples
        .iter()
        .map(relative)
        .filter(|s| s.t_s >= start && s.t_s <= end)
        .collect();
    if window.is_empty() {
        return Err(UsageError(format!(
            "--start {start} s / --end {end} s: no IMU samples in the window \
             ({} spans 0–{span:.3} s after its first IMU sample)",
            log.imu_file.display()
        ))
        .into());
    }
    let desc = format!(
        "--start {start} s --end {end} s: samples {:.3}–{:.3} s",
        window[0].t_s,
        window[window.len() - 1].t_s
    );
    Ok((window, desc))
}

/// Units of an axis's rate, white noise and random walk.
fn units(axis: usize) -> (&'static str, &'static str, &'static str) {
    if axis < 3 {
        ("m/s²", "m/s²/√Hz", "m/s³/√Hz")
    } else {
        ("rad/s", "rad/s/√Hz", "rad/s²/√Hz")
    }
}

fn fit_text(f: &SlopeFit, unit: &str) -> String {
    match f.kind {
        FitKind::Fitted => format!(
            "{:.3e} {unit} (τ {:.3}–{:.3} s, {} points)",
            f.value, f.tau_min_s, f.tau_max_s, f.n_points
        ),
        FitKind::UpperBound => format!(
            "≤ {:.3e} {unit} (slope not reached within the window; bound at τ {:.3} s)",
            f.value, f.tau_min_s
        ),
    }
}

fn bound_mark(f: &SlopeFit) -> &'static str {
    match f.kind {
        FitKind::Fitted => "",
        FitKind::UpperBound => "≤ ",
    }
}

/// The terminal table of each axis's noise.
pub fn write_table(out: &mut impl Write, r: &AllanReport) -> std::io::Result<()> {
    const DEG: f64 = 180.0 / std::f64::consts::PI;
    for (i, axis) in r.axes.iter().enumerate() {
        let Some(n) = axis.noise else {
            writeln!(
                out,
                "{:<3} absent (not finite in every sample of the window)",
                axis.name
            )?;
            continue;
        };
        let (rate, white, walk) = units(i);
        let b = n.bias_instability;
        writeln!(
            out,
            "{:<3} white noise N      {}",
            axis.name,
            fit_text(&n.white, white)
        )?;
        writeln!(
            out,
            "    bias instability B {:.3e} {rate} (σ min {:.3e} at τ {:.3} s{})",
            b.value,
            b.sigma_min,
            b.tau_s,
            if b.at_end {
                "; still falling at the window's longest τ: an upper bound"
            } else {
                ""
            }
        )?;
        writeln!(
            out,
            "    rate random walk K {}",
            fit_text(&n.rate_random_walk, walk)
        )?;
        if i >= 3 {
            writeln!(
                out,
                "    = ARW {}{:.4} °/√h, bias instability {:.3} °/h, RRW {}{:.4} °/h/√h",
                bound_mark(&n.white),
                n.white.value * DEG * 60.0,
                b.value * DEG * 3600.0,
                bound_mark(&n.rate_random_walk),
                n.rate_random_walk.value * DEG * 3600.0 * 60.0
            )?;
        }
    }
    Ok(())
}

/// allan.csv: τ, the cluster size and σ per axis.
pub fn csv_text(r: &AllanReport) -> String {
    let mut text = String::from("tau_s,m");
    for (i, name) in AXIS_NAMES.iter().enumerate() {
        text.push_str(&format!(",{name}_{}", if i < 3 { "mps2" } else { "radps" }));
    }
    text.push('\n');
    for (k, (tau, m)) in r.tau_s.iter().zip(&r.m).enumerate() {
        text.push_str(&format!("{tau:.6e},{m}"));
        for axis in &r.axes {
            let v = axis.adev.get(k).copied().unwrap_or(f64::NAN);
            if v.is_finite() {
                text.push_str(&format!(",{v:.6e}"));
            } else {
                text.push(',');
            }
        }
        text.push('\n');
    }
    text
}

/// `log10 σ` against `log10 τ` (the plot crate's axes are linear): the data
/// per axis and the fitted lines over the τ they used, widened ×2 each way.
pub fn plot(r: &AllanReport, base: &Path, caption: &str) -> Result<()> {
    let colours = [(200, 30, 30), (30, 140, 30), (30, 60, 200)];
    let lg = portable::log10;
    let (tau_lo, tau_hi) = (
        r.tau_s.first().copied().unwrap_or(1.0),
        r.tau_s.last().copied().unwrap_or(1.0),
    );
    let line = |f: &SlopeFit, slope: f64, scale: f64| -> Vec<(f64, f64)> {
        let (a, b) = (
            (f.tau_min_s / 2.0).max(tau_lo),
            (f.tau_max_s * 2.0).min(tau_hi),
        );
        [a, b]
            .iter()
            .map(|&t| (lg(t), lg(f.value * scale * portable::powf(t, slope))))
            .collect()
    };
    let fit_style = |rgb| SeriesStyle::Custom {
        rgb,
        mark: Mark::Line,
    };
    let panels: Vec<Panel> = [(0, "accelerometer", "m/s²"), (3, "gyro", "rad/s")]
        .iter()
        .map(|&(first, title, unit)| {
            let mut series = Vec::new();
            for (j, axis) in r.axes[first..first + 3].iter().enumerate() {
                let Some(n) = axis.noise else { continue };
                let pts = r.tau_s.iter().zip(&axis.adev);
                series.push(Series::new(
                    ["x", "y", "z"][j],
                    pts.map(|(t, s)| (lg(*t), lg(*s))).collect(),
                    SeriesStyle::Custom {
                        rgb: colours[j],
                        mark: Mark::Markers,
                    },
                ));
                let b = n.bias_instability;
                let fits = [
                    ("white noise N/√τ", line(&n.white, -0.5, 1.0), (90, 90, 90)),
                    (
                        "rate random walk K√(τ/3)",
                        line(&n.rate_random_walk, 0.5, 1.0 / 3.0_f64.sqrt()),
                        (230, 140, 0),
                    ),
                    (
                        "bias instability 0.664 B",
                        vec![
                            (lg(b.tau_s / 3.0), lg(b.value * BIAS_INSTABILITY_FACTOR)),
                            (lg(b.tau_s * 3.0), lg(b.value * BIAS_INSTABILITY_FACTOR)),
                        ],
                        (150, 60, 170),
                    ),
                ];
                for (label, points, rgb) in fits {
                    series.push(Series::new(label, points, fit_style(rgb)));
                }
            }
            Panel {
                title: format!("{title}: overlapping Allan deviation"),
                x_label: "log10 τ [s]".into(),
                y_label: format!("log10 σ [{unit}]"),
                series,
            }
        })
        .collect();
    grid_figure(base, caption, 1, 2, &panels, (1600, 750)).context("drawing allan.png")?;
    Ok(())
}

/// The default output directory: results/allan/<log name>.
pub fn default_out(log: &Path) -> PathBuf {
    let name = if log.is_dir() {
        log.canonicalize()
            .ok()
            .and_then(|p| p.file_name().map(|n| n.to_string_lossy().into_owned()))
    } else {
        log.file_stem().map(|n| n.to_string_lossy().into_owned())
    };
    PathBuf::from("results/allan").join(name.unwrap_or_else(|| "log".into()))
}

/// An analysis error is the user's input (a window too short, a gap).
pub fn allan_error(log: &Path, e: AllanError) -> anyhow::Error {
    let hint = match e {
        AllanError::TooFewSamples { .. } => " (widen --start/--end)",
        _ => "",
    };
    UsageError(format!("{}: {e}{hint}", log.display())).into()
}
