//! `vdbench score TRAJECTORY --truth DIR`: score any trajectory file against
//! a run's truth or a replay's reference with the metrics of `metrics.json`
//! (the same accumulator, `vdbench_sweep::score`); `--log LOG` takes the
//! reference from a raw log instead, read by the replay's `open_log` with
//! the replay's log flags and placed as `vdbench replay` places it
//! (`vdbench_study::replay::score_log`).
//!
//! Inputs: TUM (`t x y z qx qy qz qw`, `#` comments, as evo reads it; the
//! heading is the quaternion's yaw), vdbench's `estimates/<name>.csv`, or any
//! CSV whose header names estimate columns (at least `t_s,x_m,y_m`; see
//! `vdbench_external::columns`). Left-out columns make their metrics null.

use anyhow::{Context, Result};
use std::io::Write;
use std::path::{Path, PathBuf};
use vdbench_external::trajectory::read_estimates;
use vdbench_study::replay::{open_log, ReplayParams};
use vdbench_study::score_target::{self, ScoreTarget};
use vdbench_sweep::score::{score_trajectory_on_grid, Association, ScoreOptions};
use vdbench_sweep::{write_atomic, MetricsConfig};

use crate::log_flags::LogFlags;
use crate::UsageError;
use vdbench_study::estimators::VehicleChoice;

const AFTER_HELP: &str = "\
TRAJECTORY formats (by content; a .tum extension forces TUM):
  TUM      `t x y z qx qy qz qw` per line, `#` comments (what evo reads); ψ = yaw of q
  CSV      a header of estimate columns: vdbench's estimates/<name>.csv, or a minimal
           `t_s,x_m,y_m` plus any of psi_rad,u_mps,v_mps,r_radps,var_x_m2,var_y_m2,
           cov_xy_m2,var_u_m2ps2,var_v_m2ps2,cov_uv_m2ps2,fresh_gnss (docs/PROTOCOL.md)
Without fresh_gnss the dead-reckoning iterations are derived from the GNSS fixes
(a fix since the previous estimate makes an iteration fresh, as the driver does).

--truth is a run or replay output directory (truth.csv, and gnss.csv and imu.csv when
present: imu.csv's times are the samples an estimate was asked for, so that `coverage`
counts withheld ones) or a truth CSV (header t_s,x_m,y_m[,psi_rad,u_mps,v_mps,r_radps,…]) or TUM file.
--log is any log `vdbench replay` reads (bag, CSV log, RTKLIB + IMU), read with the same
flags: its reference, fixes and IMU times are placed as `vdbench replay LOG --out DIR`
writes them, so `score --log LOG` gives the numbers of `score --truth DIR`.

Examples:
  vdbench run scenarios/straight.toml --out /tmp/s
  vdbench score /tmp/s/estimates/ins-ekf.csv --truth /tmp/s \\
      --scenario scenarios/straight.toml
  vdbench score my_filter.tum --truth /tmp/s --associate interpolate --align
  vdbench score out.csv --truth /tmp/replay --t-max-diff 0.02 \\
      --json /tmp/out.score.json
  vdbench score my_filter.tum --log drive.db3 --reference-topic /ground_truth \\
      --trajectory-clock log --align

Exit status: 0 success, 2 invalid input (arguments, malformed files), 1 other failures.";

/// How estimates are paired with the truth.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum AssociateArg {
    /// evo's rule: nearest timestamps within --t-max-diff.
    Nearest,
    /// The truth linearly interpolated at every estimate time (as `run` scores).
    Interpolate,
}

/// Which clock a trajectory scored against `--log` is stamped on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum TrajectoryClock {
    /// Seconds since the log's start, as `vdbench replay` writes estimates.
    Replay,
    /// The log's own time stamps (a bag's header stamps, a receiver's GPST).
    Log,
}

/// Arguments of `vdbench score`.
#[derive(Debug, Clone, clap::Args)]
#[command(after_help = AFTER_HELP)]
pub struct ScoreArgs {
    /// The trajectory to score (TUM or CSV).
    #[arg(value_name = "TRAJECTORY")]
    pub trajectory: PathBuf,
    /// Run/replay output directory, or a truth CSV or TUM file.
    #[arg(long, value_name = "DIR|FILE", required_unless_present = "log")]
    pub truth: Option<PathBuf>,
    /// Score against this raw log's reference instead (a ROS 2 .mcap, .db3
    /// or bag directory, a ROS 1 .bag, a CSV log, an RTKLIB log), placed as
    /// `vdbench replay LOG` places it; the log flags below apply.
    #[arg(long, value_name = "LOG", conflicts_with = "truth")]
    pub log: Option<PathBuf>,
    /// With --log: the clock the trajectory's times are on.
    #[arg(long, value_enum, default_value_t = TrajectoryClock::Replay, requires = "log")]
    pub trajectory_clock: TrajectoryClock,
    /// With --log: the vehicle, as `vdbench replay --vehicle` (`free`: no
    /// mount-yaw alignment, so the grid starts where the replay's does).
    #[arg(long, value_enum, value_name = "KIND", requires = "log")]
    pub vehicle: Option<VehicleChoice>,
    /// With --log: the noise seed of the degraded GNSS of an RTK-only log,
    /// as `vdbench replay --seed` (default 1).
    #[arg(long, value_name = "N", requires = "log")]
    pub seed: Option<u64>,
    /// GNSS fixes (t_s,x_m,y_m) for gnss_rmse_m and derived fresh_gnss
    /// (default: gnss.csv beside the truth, if there is one).
    #[arg(long, value_name = "FILE")]
    pub gnss: Option<PathBuf>,
    /// Time association.
    #[arg(long, value_enum, default_value_t = AssociateArg::Nearest)]
    pub associate: AssociateArg,
    /// Largest time difference of a nearest match [s] (evo's --t_max_diff).
    #[arg(long, default_value_t = 0.01, value_name = "S")]
    pub t_max_diff: f64,
    /// Align the positions onto the truth first (SE(2) Umeyama, no scale).
    #[arg(long)]
    pub align: bool,
    /// Take warm-up and steady-state window from this scenario's [metrics].
    #[arg(long, value_name = "FILE")]
    pub scenario: Option<PathBuf>,
    /// Warm-up [s] (overrides --scenario's).
    #[arg(long, value_name = "S")]
    pub warmup_s: Option<f64>,
    /// Steady-state window `START,END` [s] for vel_ss_ratio (overrides --scenario's).
    #[arg(long, value_name = "A,B", value_parser = crate::cmd_replay::parse_pair)]
    pub steady_state_window: Option<(f64, f64)>,
    /// Name of the estimator in the table and JSON (default: the file stem).
    #[arg(long)]
    pub name: Option<String>,
    /// Where to write the JSON (default: TRAJECTORY with `.score.json` appended).
    #[arg(long, value_name = "FILE")]
    pub json: Option<PathBuf>,
    /// How --log is read, as `vdbench replay` reads it.
    #[command(
        flatten,
        next_help_heading = "Reading --log (the flags of vdbench replay)"
    )]
    pub log_flags: LogFlags,
}

/// The truth of `--log LOG`, read with the replay's log flags.
fn against_log(args: &ScoreArgs, log: &Path) -> Result<ScoreTarget> {
    let flags = args.log_flags.with_config(args.scenario.as_deref())?;
    flags.validate()?;
    let (flags, _) = flags.with_calibration(log)?;
    let raw = open_log(log, &flags.log_options())?;
    let params = ReplayParams {
        log: log.to_path_buf(),
        // The vehicle decides the mount-yaw alignment, which decides where
        // the estimates (and so the IMU times of the grid) start.
        frontend: flags.frontend_options(log, args.vehicle == Some(VehicleChoice::Free)),
        ..ReplayParams::default()
    };
    let on_log_clock = args.trajectory_clock == TrajectoryClock::Log;
    let (target, notes) = score_target::of_log(
        log,
        &raw,
        &params,
        args.seed.unwrap_or(1),
        args.gnss.as_deref(),
        on_log_clock,
    )?;
    let mut out = std::io::stdout().lock();
    for note in &notes {
        writeln!(out, "log: {note}")?;
    }
    Ok(target)
}

fn metrics_config(args: &ScoreArgs) -> Result<MetricsConfig> {
    let mut cfg = match &args.scenario {
        Some(path) => vdbench_config::load_scenario(path)?.metrics,
        None => MetricsConfig::default(),
    };
    if let Some(w) = args.warmup_s {
        cfg.warmup_s = w;
    }
    if let Some(w) = args.steady_state_window {
        cfg.steady_state_window_s = Some(w);
    }
    cfg.validate()
        .map_err(|e| UsageError(format!("--warmup-s / --steady-state-window: {e}")))?;
    Ok(cfg)
}

/// Runs the command.
pub fn run(args: &ScoreArgs) -> Result<()> {
    let metrics = metrics_config(args)?;
    let against = match (&args.truth, &args.log) {
        (Some(_), _) if args.log_flags != LogFlags::default() => {
            return Err(UsageError(
                "the log flags (--imu-topic, --gnss-file, --cut-start, …) apply to --log, not to --truth".into(),
            )
            .into())
        }
        (Some(t), _) => score_target::of_output(t, args.gnss.as_deref())?,
        (None, Some(log)) => against_log(args, log)?,
        (None, None) => return Err(UsageError("give --truth DIR|FILE or --log LOG".into()).into()),
    };
    let (mut estimates, has_fresh) =
        read_estimates(&args.trajectory).map_err(score_target::trajectory_error)?;
    against.restamp(&mut estimates);
    let association = match args.associate {
        AssociateArg::Nearest => Association::Nearest {
            max_diff_s: args.t_max_diff,
        },
        AssociateArg::Interpolate => Association::Interpolate,
    };
    let opts = ScoreOptions {
        association,
        align_se2: args.align,
        metrics,
        derive_fresh_gnss: !has_fresh,
    };
    let report = score_trajectory_on_grid(
        &against.truth,
        &against.gnss,
        &estimates,
        against.grid.as_deref(),
        &opts,
    )
    .map_err(|e| {
        let hint = if args.log.is_some() && args.trajectory_clock == TrajectoryClock::Replay {
            " (if its times are the log's own stamps, pass --trajectory-clock log)"
        } else {
            ""
        };
        UsageError(format!("scoring {}: {e}{hint}", args.trajectory.display()))
    })?;
    let name = args.name.clone().unwrap_or_else(|| {
        args.trajectory
            .file_stem()
            .map_or_else(|| "trajectory".into(), |s| s.to_string_lossy().into_owned())
    });
    let json_path = args.json.clone().unwrap_or_else(|| {
        let mut p = args.trajectory.clone().into_os_string();
        p.push(".score.json");
        p.into()
    });
    let text = vdbench_sweep::score::report_json(
        &args.trajectory.display().to_string(),
        &against.label,
        against.gnss_label.as_deref().map(std::path::Path::new),
        association,
        &name,
        &report,
    );
    write_atomic(&json_path, text.as_bytes())
        .with_context(|| format!("writing {}", json_path.display()))?;
    let mut out = std::io::stdout().lock();
    vdbench_sweep::score::write_text_table(&mut out, &name, &report)?;
    writeln!(out, "wrote {}", json_path.display())?;
    Ok(())
}
