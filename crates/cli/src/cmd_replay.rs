//! `vdbench replay LOG`: run every estimator on a recorded GNSS + IMU log and
//! score it against the log's RTK reference, with the metrics of simulation
//! (SPEC §5) and the files of `vdbench run` (SPEC §6).
//!
//! The experiment, its statistics and its report are
//! [`vdbench_study::replay`] (its module docs describe the method); this
//! module parses the flags, resolves the estimators (`--config`,
//! `--estimators`), reads the log, writes the files and prints the tables.

use crate::log_flags::LogFlags;
use anyhow::{Context, Result};
use std::io::Write as _;
use std::path::{Path, PathBuf};
use vdbench_study::estimators::{
    apply_vehicle, default_estimator_params, resolve_estimators, NamedEstimator, VehicleChoice,
    ESTIMATOR_NAMES,
};
use vdbench_study::replay::{
    self, ablations, experiment, gnss_description, open_log, outputs, plot_first_seed,
    simulate_comparison, validate, ReplayParams, ReportContext, SimComparison,
};
pub use vdbench_study::replay::{GnssChoice, GradeChoice, HeadingChoice, ImuNoiseChoice};

use crate::UsageError;

/// `--help` text after the options.
const AFTER_HELP: &str = "\
Estimator names: cascade, naive-ca, ins-ekf, ins-rts; cascade-b<β> is the cascade
with open-loop velocity bias β (SPEC §3.3), e.g. cascade-b1.35; ins-ekf-bias and
ins-rts-bias add accelerometer and gyro bias states (their σ's from --config).
es-ins is the error-state INS for real robots (3D attitude, biases, gated GNSS,
NHC and ZUPT with --vehicle wheeled); es-ins-no3d, -nobias, -nonhc, -nozupt and
-nogate switch one part off each (its ablation).

Writes into the output directory (created if needed; files replaced atomically):
  truth.csv, truth.tum      the reference interpolated to the IMU times
  gnss.csv, imu.csv         the GNSS the estimators fused and the front end's IMU stream
  estimates/<name>.csv, estimates/<name>.tum, metrics.json   (first seed)
  summary.json              with --seeds N: mean, std, median, 95 % CI per metric
  frontend.txt              the front end's notes

Log formats (LOG):
  DIR/ with gnss.csv, imu.csv [, reference.csv]   the documented CSV
  DIR/ or FILE.pos beside a raw IMU capture        RTKLIB .pos (+ the .tag)
  BAG.mcap, BAG.db3, or BAG_DIR/                   ROS 2 bag: MCAP, SQLite, or
                                                   the directory rosbag2 writes
  BAG.bag                                          ROS 1 bag (none, bz2, lz4)
  --gnss-file RECEIVER.ubx|.nmea|gnss.csv          GNSS from the receiver's own
                                                   log (u-blox NAV-PVT; NMEA)

Examples:
  vdbench replay ../shared/data/rtklibexplorer_drive_0708
  vdbench replay ../shared/data/rtklibexplorer_drive_0708 --max-duration 60 \\
      --estimators ins-ekf,cascade
  vdbench replay ../shared/data/rtklibexplorer_drive_0708 --estimators es-ins \\
      --vehicle wheeled --seeds 100
  vdbench replay ../shared/data/rtklibexplorer_drive_0708 --estimators es-ins \\
      --vehicle wheeled --outage 200,230 --outliers 0.05,30
  vdbench replay ../shared/data/rtklibexplorer_drive_0708 --seeds 50 \\
      --gauss-markov 1.5,30 --outage 200,215
  vdbench replay ../shared/data/rtklibexplorer_drive_0708 --seeds 50 \\
      --estimators cascade,cascade-b1.35,naive-ca,ins-ekf,ins-rts \\
      --compare-sim scenarios/slalom.toml --report results/REAL_DATA.md
  vdbench replay my_log/ --init moving --imu-rate native
  vdbench replay my_log/ --init static --static-max-speed 0.2 --static-window 3
  vdbench replay robot.mcap --list
  vdbench replay robot.mcap --imu-topic /imu/data --gnss-topic /gnss/fix \\
      --reference-topic /rtk/fix
  vdbench replay rosbag2_2026_12_22-10_00_00/ --list
  vdbench replay robot.db3 --reference-topic /odom \\
      --reference-origin 40.0966,-105.1474,1600
  vdbench replay kitti_2011_09_26_drive_0002.bag --imu-topic /kitti/oxts/imu \\
      --gnss-topic /kitti/oxts/gps/fix
  vdbench replay ../shared/data/rtklibexplorer_walk_0827 --vehicle free \\
      --gnss-file ../shared/data/rtklibexplorer_walk_0827/gnss_1730.ubx
  vdbench replay robot.mcap --imu-mount-rpy-deg 0,0,180 --mcap run.mcap
      # then open run.mcap in Foxglove

Exit status: 0 success, 2 invalid input (arguments, malformed log files), 1 other failures.";

/// The `--estimators` help, with the default list taken from the list
/// `estimators_of` runs (issue 26: es-ins runs too).
fn estimators_help() -> String {
    format!(
        "Comma-separated estimators to run (default: --config's estimators.run, else {})",
        ESTIMATOR_NAMES.join(",")
    )
}

/// Arguments of `vdbench replay`.
#[derive(Debug, Clone, clap::Args)]
#[command(after_help = AFTER_HELP)]
pub struct ReplayArgs {
    /// The log: a directory (or a file in it) holding gnss.csv + imu.csv
    /// [+ reference.csv], an RTKLIB .pos with a raw IMU capture and its .tag,
    /// a ROS 2 bag (BAG.mcap, BAG.db3 or the bag directory), or a ROS 1
    /// BAG.bag (see --list and the topic flags; "Log formats" below).
    #[arg(value_name = "LOG_DIR|FILE")]
    pub log: PathBuf,
    /// Output directory (default: results/runs/replay-NAME/, NAME = the log directory's name).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Seed of the degraded-GNSS noise (and of the reference-heading noise);
    /// the same seed gives the same bits. Default 1.
    #[arg(long, value_name = "N", conflicts_with = "seeds")]
    pub seed: Option<u64>,
    /// Monte Carlo: run seeds 1..=N and print mean and 95 % CI per estimator
    /// and metric; the files of seed 1 are written.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u64).range(1..=100_000))]
    pub seeds: Option<u64>,
    /// Comma-separated estimators to run (default: --config's estimators.run,
    /// else every built-in estimator; the help names them from the code).
    #[arg(
        long,
        value_name = "LIST",
        value_delimiter = ',',
        help = estimators_help(),
        long_help = estimators_help()
    )]
    pub estimators: Option<Vec<String>>,
    /// Take the estimator parameters (and estimators.run) from this scenario
    /// file's [estimators] table; the rest of the file is not used.
    #[arg(long, value_name = "SCENARIO")]
    pub config: Option<PathBuf>,
    /// Keep only the first S seconds of the log (after the common start).
    #[arg(long, value_name = "S")]
    pub max_duration: Option<f64>,
    /// White noise added to the RTK track, per axis [m]; also the σ the
    /// estimators assume (with --gauss-markov: the root sum of squares).
    #[arg(long, value_name = "M", default_value_t = replay::DEFAULT_GNSS_SIGMA_M)]
    pub gnss_sigma: f64,
    /// Rate of the degraded GNSS [Hz] (at most the RTK rate).
    #[arg(long, value_name = "HZ", default_value_t = replay::DEFAULT_GNSS_RATE_HZ)]
    pub gnss_rate: f64,
    /// Add a first-order Gauss–Markov GNSS error: stationary σ [m], correlation time τ [s].
    #[arg(long, value_name = "SIGMA,TAU", value_parser = parse_pair)]
    pub gauss_markov: Option<(f64, f64)>,
    /// Drop the degraded fixes in [T0, T1) seconds after the log's start (repeatable).
    #[arg(long, value_name = "T0,T1", value_parser = parse_pair)]
    pub outage: Vec<(f64, f64)>,
    /// Replace this fraction of the degraded fixes by outliers this far from
    /// the truth in a random direction, e.g. `0.05,30` (5 % at 30 m).
    #[arg(long, value_name = "FRACTION,M", value_parser = parse_pair)]
    pub outliers: Option<(f64, f64)>,
    /// Heading the estimators see: the gyro integrated and seeded from the
    /// GNSS course, or the reference heading plus N(0, --heading-sigma-deg).
    #[arg(long, value_enum, default_value_t = HeadingChoice::Gyro)]
    pub heading: HeadingChoice,
    /// Heading σ the estimators assume [°] (SPEC Table 3: 5); with
    /// `--heading reference` also the noise added to the reference heading.
    #[arg(long, value_name = "DEG", default_value_t = replay::DEFAULT_HEADING_SIGMA_DEG)]
    pub heading_sigma_deg: f64,
    /// Where the estimators' accelerometer and gyro σ come from.
    #[arg(long, value_enum, default_value_t = ImuNoiseChoice::Spec)]
    pub imu_noise: ImuNoiseChoice,
    /// Accelerometer σ the estimators assume [m/s²], replacing --imu-noise's.
    #[arg(long, value_name = "MPS2")]
    pub accel_sigma: Option<f64>,
    /// Gyro σ the estimators assume [°/s], replacing --imu-noise's.
    #[arg(long, value_name = "DPS")]
    pub gyro_sigma_dps: Option<f64>,
    /// Road-grade compensation of the forward specific force: none (the
    /// planar model's limit), or g·sin θ from the reference's vertical
    /// velocity (semi-synthetic).
    #[arg(long, value_enum, default_value_t = GradeChoice::None)]
    pub grade: GradeChoice,
    /// Exclude the first S seconds from every metric.
    #[arg(long, value_name = "S", default_value_t = 0.0)]
    pub warmup: f64,
    /// Worker threads for --seeds (default: all cores).
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u64).range(1..=1024))]
    pub jobs: Option<u64>,
    /// Also write a Markdown report of the run (front end, table, thesis and
    /// simulation comparison) to FILE.
    #[arg(long, value_name = "FILE")]
    pub report: Option<PathBuf>,
    /// With --report: also run each single-choice variant (grade, IMU σ
    /// source, heading source) over the same seeds and tabulate them.
    #[arg(long, requires = "report")]
    pub ablation: bool,
    /// Run this simulated scenario with the same estimators and seeds and
    /// compare it in the report (repeatable).
    #[arg(long = "compare-sim", value_name = "SCENARIO")]
    pub compare_sim: Vec<PathBuf>,
    /// Also draw the path (map) and the body velocities of the first seed.
    #[arg(long)]
    pub plot: bool,
    /// The vehicle, for `es-ins`: `wheeled` switches its non-holonomic
    /// constraint and zero-velocity updates on, `free` off (the default of
    /// `[estimators.es-ins]`); left out, `--config`'s values hold.
    #[arg(long, value_enum, value_name = "KIND")]
    pub vehicle: Option<VehicleChoice>,
    /// Which GNSS the estimators fuse: `auto` degrades the log's GNSS only
    /// when its one position source is an RTK-grade track (an RTKLIB .pos, or
    /// ≥ 90 % RTK fixes with no separate reference), else uses it as
    /// recorded; `as-recorded` never adds anything; `degrade` makes a
    /// low-cost receiver from an RTK-grade track (--gnss-rate, --gnss-sigma,
    /// --gauss-markov, --outage, --outliers).
    #[arg(long, value_enum, default_value_t = GnssChoice::Auto)]
    pub gnss: GnssChoice,
    /// Allow the oracle options, which read the reference the scorer uses
    /// (--heading reference, --grade reference, --imu-noise residual,
    /// --mount-yaw oracle); every file and line they touch says ORACLE.
    #[arg(long)]
    pub oracle: bool,
    /// Also write the robot's view of the first seed as a documented-CSV log
    /// in DIR: gnss.csv (the fixes the estimators fused, as recorded or
    /// degraded), imu.csv (the raw IMU, repeats dropped as the front end
    /// drops them), reference.csv. `vdbench replay DIR --gnss as-recorded`
    /// gives the same estimates, bit for bit.
    #[arg(long, value_name = "DIR")]
    pub export_log: Option<PathBuf>,
    /// es-ins's IMU noise densities and bias random walks from a Kalibr
    /// imu.yaml (what `vdbench allan` writes) [default: imu.yaml beside the
    /// log, if there is one]
    #[arg(long, value_name = "FILE")]
    pub imu_yaml: Option<PathBuf>,
    /// How the log is read and its front end (shared with `vdbench tune --replay`).
    #[command(flatten)]
    pub log_flags: LogFlags,
    /// With a bag: print its topics, types, message counts and rates, and exit.
    #[arg(long)]
    pub list: bool,
    /// Also write the first seed's run (reference, GNSS, IMU, every
    /// estimator's pose, twist, covariance and error, the cascade's
    /// diagnostics) as an MCAP file for Foxglove (docs/FOXGLOVE.md).
    #[arg(long, value_name = "OUT.mcap")]
    pub mcap: Option<PathBuf>,
}

impl ReplayArgs {
    /// The experiment's parameters (everything but the files and the estimators).
    pub fn params(&self) -> ReplayParams {
        ReplayParams {
            log: self.log.clone(),
            max_duration_s: self.max_duration,
            gnss_sigma_m: self.gnss_sigma,
            gnss_rate_hz: self.gnss_rate,
            gauss_markov: self.gauss_markov,
            outages_s: self.outage.clone(),
            outliers: self.outliers,
            heading: self.heading,
            heading_sigma_deg: self.heading_sigma_deg,
            imu_noise: self.imu_noise,
            accel_sigma_mps2: self.accel_sigma,
            gyro_sigma_dps: self.gyro_sigma_dps,
            grade: self.grade,
            warmup_s: self.warmup,
            jobs: self.jobs,
            frontend: self
                .log_flags
                .frontend_options(&self.log, self.vehicle == Some(VehicleChoice::Free)),
            gnss: self.gnss,
            oracle: self.oracle,
        }
    }
}

/// Parses `A,B` into two finite numbers (for `--gauss-markov`, `--outage`).
pub fn parse_pair(s: &str) -> std::result::Result<(f64, f64), String> {
    let parts: Vec<&str> = s.split(',').map(str::trim).collect();
    let [a, b] = parts.as_slice() else {
        return Err(format!("expected two numbers `A,B`, got `{s}`"));
    };
    let num = |t: &str| {
        t.parse::<f64>()
            .ok()
            .filter(|v| v.is_finite())
            .ok_or_else(|| format!("`{t}` is not a finite number"))
    };
    Ok((num(a)?, num(b)?))
}

/// Checks the numeric arguments clap cannot; errors name the flag.
pub fn validate_args(args: &ReplayArgs) -> std::result::Result<(), UsageError> {
    args.log_flags.validate()?;
    validate(&args.params())
}

/// Runs the command.
pub fn run(args: &ReplayArgs) -> Result<()> {
    validate_args(args)?;
    let args = &with_calibration(&with_config(args)?)?;
    let params = args.params();
    let log_name = vdbench_study::replay::log_name(&args.log);
    let out_dir = args.out.clone().unwrap_or_else(|| {
        Path::new("results")
            .join("runs")
            .join(format!("replay-{log_name}"))
    });
    let estimators = estimators_of(args)?;
    let seeds: Vec<u64> = match (args.seeds, args.seed) {
        (Some(n), _) => (1..=n).collect(),
        (None, s) => vec![s.unwrap_or(1)],
    };

    // The log (a directory or a bag), read once; the front end per configuration.
    if args.list {
        let text = vdbench_study::replay::list_topics(&args.log)?;
        let mut out = std::io::stdout().lock();
        write!(out, "{text}")?;
        writeln!(
            out,
            "replay it with: vdbench replay {} --imu-topic TOPIC --gnss-topic TOPIC --reference-topic TOPIC",
            args.log.display()
        )?;
        return Ok(());
    }
    let raw = open_log(&args.log, &args.log_flags.log_options())?;
    if let Some(dir) = &args.export_log {
        vdbench_study::replay::outputs::export_log(dir, &params, &raw, seeds[0])?;
    }
    if raw.reference_track().is_none() {
        return vdbench_study::replay::outputs::unscored(
            &params,
            &raw,
            &estimators,
            seeds[0],
            &out_dir,
        );
    }
    // An earlier replay's metrics.json / failed.csv go first (issue 26).
    vdbench_study::run_report::clear_run_index(&out_dir)?;
    let ex = match experiment(&params, &raw, &estimators, &seeds) {
        Ok(ex) => ex,
        Err(e) => {
            vdbench_study::run_report::mark_run_failed(&out_dir, seeds[0], &e);
            return Err(e);
        }
    };
    let failures: Vec<(u64, vdbench_sweep::RunFailure)> = seeds
        .iter()
        .zip(&ex.runs)
        .flat_map(|(&seed, r)| r.result.failures.iter().map(move |f| (seed, f.clone())))
        .collect();
    // Provenance (issue 12): code revision, rustc, command line, inputs.
    let mut inputs: Vec<&Path> = vec![args.log.as_path()];
    if let Some(c) = &args.config {
        inputs.push(c.as_path());
    }
    let provenance = crate::provenance::block(&inputs, &[])
        .with_context(|| format!("hashing the inputs under {}", args.log.display()))?;
    let files =
        outputs::write_first_seed(&ex, &out_dir, &log_name, &seeds, provenance, args.warmup)?;
    let bound = vdbench_estimator::bound::steady_state_bound(&ex.assumed.noise);
    outputs::print_summary(&params, &ex, &log_name, &seeds, &bound, files, &out_dir)?;
    if let Some(path) = &args.mcap {
        let p = vdbench_study::replay::mcap::write_mcap(path, &ex)?;
        writeln!(
            std::io::stdout(),
            "wrote {} (Foxglove: docs/FOXGLOVE.md)",
            p.display()
        )?;
    }

    outputs::print_outages(&ex, &params.outages_s, seeds[0])?;
    let first_run = &ex.runs[0];
    let traces = first_run.traces.as_deref().unwrap_or(&[]);
    if args.plot {
        let written = plot_first_seed(&out_dir, &log_name, &ex.reference, &first_run.gnss, traces)?;
        writeln!(
            std::io::stdout(),
            "drew {written} figures in {}",
            out_dir.join("figures").display()
        )?;
    }

    if let Some(report_path) = &args.report {
        let run = Replayed {
            params: &params,
            raw: &raw,
            ex: &ex,
            estimators: &estimators,
            seeds: &seeds,
        };
        report(args, &run, &log_name, bound.ok(), report_path)?;
    }
    vdbench_study::run_report::write_failed(&out_dir, &failures)?;
    match vdbench_study::run_report::failures_error(&failures, &out_dir) {
        Some(e) => Err(e),
        None => Ok(()),
    }
}

/// What one replay ran, for the report.
struct Replayed<'a> {
    params: &'a ReplayParams,
    raw: &'a vdbench_replay::RawDrive,
    ex: &'a vdbench_study::replay::Experiment,
    estimators: &'a [NamedEstimator],
    seeds: &'a [u64],
}

/// `--report`: the simulated comparisons and ablations it asks for, then
/// the Markdown report ([`outputs::write_report`]).
fn report(
    args: &ReplayArgs,
    run: &Replayed<'_>,
    log_name: &str,
    bound: Option<vdbench_estimator::bound::Bound>,
    report_path: &Path,
) -> Result<()> {
    let sims = sim_comparisons(&args.compare_sim, run.estimators, run.seeds, args.jobs)?;
    let ablation = if args.ablation {
        ablations(run.params, run.raw, run.estimators, run.seeds)?
    } else {
        Vec::new()
    };
    let ctx = ReportContext {
        command: crate::provenance::shell_command_line(),
        log_name,
        data: &run.ex.first,
        facts: &run.ex.facts,
        assumed: &run.ex.assumed,
        gnss_desc: &gnss_description(run.params),
        mc: &run.ex.mc,
        bound,
        sims: &sims,
        ablation: &ablation,
        heading: args.heading,
        grade: args.grade,
        warmup_s: args.warmup,
        coverage: run.ex.coverage,
        oracle: replay::oracle_options(run.params),
        with_zupt: run
            .estimators
            .iter()
            .filter(|e| matches!(&e.config, vdbench_estimator::EstimatorConfig::EsIns(p) if p.zupt))
            .map(|e| e.name.clone())
            .collect(),
    };
    outputs::write_report(
        report_path,
        &ctx,
        run.ex,
        &run.params.outages_s,
        run.seeds[0],
    )
}

/// The estimators to run: `--estimators`, else `--config`'s
/// `estimators.run`, else every name of `ESTIMATOR_NAMES`; parameters from `--config` or the
/// estimator crates' defaults.
fn estimators_of(args: &ReplayArgs) -> Result<Vec<NamedEstimator>> {
    let (base, file_run) = match &args.config {
        Some(path) => {
            let sc = vdbench_config::load_scenario(path)?;
            let run = sc.file.estimators.run.clone();
            (sc.estimator_params, Some(run))
        }
        None => (default_estimator_params(), None),
    };
    let names: Vec<String> = args
        .estimators
        .clone()
        .or(file_run)
        .unwrap_or_else(|| ESTIMATOR_NAMES.iter().map(|s| s.to_string()).collect());
    let mut estimators = resolve_estimators(&names, &base)?;
    apply_vehicle(&mut estimators, args.vehicle);
    if let Some(yaml) =
        vdbench_study::replay::receiver::imu_yaml(&args.log, args.imu_yaml.as_deref())
    {
        writeln!(
            std::io::stdout(),
            "{}",
            vdbench_study::replay::receiver::apply_imu_yaml(&mut estimators, &yaml)?
        )?;
    }
    Ok(estimators)
}

fn sim_comparisons(
    paths: &[PathBuf],
    estimators: &[NamedEstimator],
    seeds: &[u64],
    jobs: Option<u64>,
) -> Result<Vec<SimComparison>> {
    paths
        .iter()
        .map(|path| {
            let sc = vdbench_config::load_scenario(path)?;
            simulate_comparison(&sc.name, path, sc.run_spec(), estimators, seeds, jobs)
        })
        .collect()
}

/// `args` with the mount and IMU noise it leaves out taken from the
/// robot's calibration file (`--calibration`, or calibration.toml beside
/// the log).
fn with_calibration(args: &ReplayArgs) -> Result<ReplayArgs> {
    let mut a = args.clone();
    let (log_flags, imu_noise) = args.log_flags.with_calibration(&args.log)?;
    a.log_flags = log_flags;
    a.imu_yaml = a.imu_yaml.or(imu_noise);
    Ok(a)
}

/// `args` with the front-end flags it leaves out taken from the `[replay]`
/// table of its `--config` file (when there is one).
pub fn with_config(args: &ReplayArgs) -> Result<ReplayArgs, vdbench_config::ConfigError> {
    let mut a = args.clone();
    a.log_flags = args.log_flags.with_config(args.config.as_deref())?;
    Ok(a)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pairs_parse_and_refuse_garbage() {
        assert_eq!(parse_pair("1.5,30"), Ok((1.5, 30.0)));
        assert_eq!(parse_pair(" 200 , 215 "), Ok((200.0, 215.0)));
        assert_eq!(parse_pair("-1,2e1"), Ok((-1.0, 20.0)));
        assert!(parse_pair("1").unwrap_err().contains("two numbers"));
        assert!(parse_pair("1,2,3").unwrap_err().contains("two numbers"));
        assert!(parse_pair("a,2").unwrap_err().contains("`a`"));
        assert!(parse_pair("1,inf").unwrap_err().contains("`inf`"));
        assert!(parse_pair("nan,1").is_err());
    }

    #[derive(clap::Parser)]
    struct Cli {
        #[command(flatten)]
        a: ReplayArgs,
    }

    fn parse(v: &[&str]) -> ReplayArgs {
        use clap::Parser;
        Cli::try_parse_from(["replay", "LOG"].iter().chain(v))
            .map_or_else(|e| panic!("{e}"), |c| c.a)
    }

    #[test]
    fn argument_checks_name_the_flag() {
        for (flags, needle) in [
            (vec!["--gnss-sigma", "0"], "--gnss-sigma 0"),
            (vec!["--gnss-rate", "0"], "--gnss-rate 0"),
            (vec!["--gauss-markov", "1,0"], "--gauss-markov TAU 0"),
            (vec!["--gauss-markov=-1,5"], "--gauss-markov SIGMA -1"),
            (vec!["--outage", "5,5"], "--outage 5,5"),
            (vec!["--heading-sigma-deg", "0"], "--heading-sigma-deg 0"),
            (vec!["--accel-sigma", "0"], "--accel-sigma 0"),
            (vec!["--gyro-sigma-dps=-1"], "--gyro-sigma-dps -1"),
            (vec!["--warmup=-1"], "--warmup -1"),
            (vec!["--max-duration", "inf"], "--max-duration inf"),
        ] {
            let e = validate_args(&parse(&flags)).unwrap_err();
            assert!(e.0.starts_with(needle), "{flags:?}: {}", e.0);
        }
        assert_eq!(validate_args(&parse(&[])), Ok(()));
    }

    #[test]
    fn flag_defaults_are_the_experiment_defaults() {
        let want = ReplayParams {
            log: PathBuf::from("LOG"),
            ..ReplayParams::default()
        };
        assert_eq!(parse(&[]).params(), want);
    }

    #[test]
    fn ablation_leaves_the_files_alone() {
        let base = parse(&["--grade", "reference", "--report", "r.md", "--ablation"]);
        let v = vdbench_study::replay::ablation_variants(&base.params());
        assert_eq!(v.len(), 4);
        assert_eq!(v[0].1.grade, GradeChoice::None);
    }
}
