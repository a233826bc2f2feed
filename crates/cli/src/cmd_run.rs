//! `vdbench run SCENARIO`: simulate one scenario with one seed, run the
//! estimators on the same streams and write the SPEC §6 files.

use anyhow::{Context, Result};
use std::io::Write;
use std::path::{Path, PathBuf};
use vdbench_cli::config::{self, estimators::ESTIMATOR_NAMES, Scenario, SourceDoc};
use vdbench_cli::output;
use vdbench_cli::UsageError;
use vdbench_sweep::write_atomic;

/// Arguments of `vdbench run`.
#[derive(Debug, clap::Args)]
#[command(after_help = "\
Writes into the output directory (created if needed; existing files are replaced atomically):
  truth.csv, gnss.csv, imu.csv, truth.tum,
  estimates/<estimator>.csv, estimates/<estimator>.tum, metrics.json

Examples:
  vdbench run scenarios/straight.toml
  vdbench run scenarios/circle.toml --seed 7 --estimators cascade,ins-ekf
  vdbench run scenarios/straight.toml --set gnss.rate_hz=4 --out /tmp/straight-4hz")]
pub struct RunArgs {
    /// Scenario file (TOML; see scenarios/straight.toml for every key).
    #[arg(value_name = "SCENARIO")]
    pub scenario: PathBuf,
    /// Output directory (default: results/runs/NAME/, NAME = the scenario's name).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Seed of every noise stream; the same seed gives the same bits.
    #[arg(long, default_value_t = 1, value_name = "N")]
    pub seed: u64,
    /// Comma-separated estimators to run, replacing the file's estimators.run
    /// (default: the file's list, which defaults to all four).
    #[arg(long, value_name = "LIST", value_delimiter = ',')]
    pub estimators: Option<Vec<String>>,
    /// Override a scenario key before validation (repeatable), e.g.
    /// `--set gnss.rate_hz=2` or `--set metrics.steady_state_window_s=[8,15]`.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Also draw the thesis-style figures of this run.
    #[arg(long)]
    pub plot: bool,
}

/// Runs the command.
pub fn run(args: &RunArgs) -> Result<()> {
    let scenario = load(args)?;
    if args.plot && !scenario.estimators.iter().any(|e| e.name() == "cascade") {
        return Err(UsageError(
            "--plot draws the cascade's figures: include cascade in --estimators (or estimators.run)"
                .to_string(),
        )
        .into());
    }
    let out_dir = args
        .out
        .clone()
        .unwrap_or_else(|| Path::new("results").join("runs").join(&scenario.name));
    let spec = scenario.run_spec();
    let traces = vdbench_sweep::pipeline::run_once_with_traces(&spec, args.seed)
        .with_context(|| format!("running scenario {}", scenario.name))?;

    let est_dir = out_dir.join("estimates");
    std::fs::create_dir_all(&est_dir)
        .with_context(|| format!("creating output directory {}", est_dir.display()))?;
    let sim = &traces.sim;
    let files: Vec<(PathBuf, String)> = {
        let mut f = vec![
            (out_dir.join("truth.csv"), output::truth_csv(&sim.truth)),
            (out_dir.join("gnss.csv"), output::gnss_csv(&sim.gnss)),
            (out_dir.join("imu.csv"), output::imu_csv(&sim.imu)),
            (out_dir.join("truth.tum"), output::truth_tum(&sim.truth)),
        ];
        for (name, estimates) in &traces.estimates {
            f.push((
                est_dir.join(format!("{name}.csv")),
                output::estimates_csv(estimates, name == "cascade"),
            ));
            f.push((
                est_dir.join(format!("{name}.tum")),
                output::estimates_tum(estimates),
            ));
        }
        f.push((
            out_dir.join("metrics.json"),
            output::metrics_json(
                &scenario.name,
                args.seed,
                traces.result.gnss_rmse_m,
                &traces.result.per_estimator,
            ),
        ));
        f
    };
    for (path, text) in &files {
        write_atomic(path, text.as_bytes())
            .with_context(|| format!("writing {}", path.display()))?;
    }
    let removed = remove_stale(&est_dir, &traces.estimates)?;

    let mut out = std::io::stdout().lock();
    writeln!(
        out,
        "scenario {} (seed {}): {} s, {} truth samples, {} GNSS fixes, {} IMU samples; GNSS RMSE {:.3} m",
        scenario.name,
        args.seed,
        scenario.sim.sim.duration_s,
        sim.truth.len(),
        sim.gnss.len(),
        sim.imu.len(),
        traces.result.gnss_rmse_m
    )?;
    write_metrics_table(&mut out, &traces.result.per_estimator)?;
    // SPEC §4: the physical limit beside the measured errors.
    match vdbench_estimator::bound::steady_state_bound(&scenario.noise) {
        Ok(b) => {
            write!(out, "{:<10}", "bound")?;
            for v in [b.pos_rmse_m, b.dr_pos_rmse_m, b.vel_rmse_mps] {
                write!(out, " {:>9}", fmt3(v))?;
            }
            writeln!(
                out,
                "   (steady-state ins-ekf limit with the true noise; settles after {:.1} s)",
                b.settling_time_s
            )?;
        }
        Err(e) => writeln!(out, "bound: not available ({e})")?,
    }
    writeln!(out, "wrote {} files to {}", files.len(), out_dir.display())?;
    if removed > 0 {
        writeln!(
            out,
            "removed {removed} stale estimates file(s) of estimators not in this run"
        )?;
    }
    if args.plot {
        let fig_dir = out_dir.join("figures");
        let caption = vdbench_study::figures::caption(
            &format!("vdbench run {}", args.scenario.display()),
            &scenario.name,
            &scenario.estimator_params.cascade,
            &scenario.noise,
            args.seed,
        );
        let view = vdbench_study::figures::RunView {
            truth: &sim.truth,
            gnss: &sim.gnss,
            imu: &sim.imu,
            estimates: &traces.estimates,
            caption: &caption,
        };
        let figs = vdbench_study::figures::run_figures(&fig_dir, &view)
            .with_context(|| format!("drawing figures into {}", fig_dir.display()))?;
        writeln!(
            out,
            "drew {} figures (PNG + SVG) in {}",
            figs.len(),
            fig_dir.display()
        )?;
    }
    Ok(())
}

/// Loads the scenario, applying `--set` and then `--estimators` (as an
/// `estimators.run` override) so that both are validated exactly like keys
/// written in the file.
fn load(args: &RunArgs) -> Result<Scenario> {
    let src = SourceDoc::read(&args.scenario)?;
    let mut assignments = args.set.clone();
    if let Some(names) = &args.estimators {
        for n in names {
            if !ESTIMATOR_NAMES.contains(&n.as_str()) {
                return Err(UsageError(format!(
                    "--estimators: unknown estimator `{n}`; allowed: {}",
                    ESTIMATOR_NAMES.join(", ")
                ))
                .into());
            }
        }
        let quoted: Vec<String> = names.iter().map(|n| format!("{n:?}")).collect();
        assignments.push(format!("estimators.run=[{}]", quoted.join(", ")));
    }
    Ok(config::load_scenario_with_overrides(&src, &assignments)?)
}

/// Removes `estimates/<name>.{csv,tum}` of known estimators that this run did
/// not produce, so that the directory describes one run. Files with other
/// names are left alone.
fn remove_stale(
    est_dir: &Path,
    produced: &[(String, Vec<vdbench_types::Estimate>)],
) -> Result<usize> {
    let mut removed = 0;
    for name in ESTIMATOR_NAMES {
        if produced.iter().any(|(n, _)| n == name) {
            continue;
        }
        for ext in ["csv", "tum"] {
            let path = est_dir.join(format!("{name}.{ext}"));
            match std::fs::remove_file(&path) {
                Ok(()) => removed += 1,
                Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
                Err(e) => return Err(e).with_context(|| format!("removing {}", path.display())),
            }
        }
    }
    Ok(removed)
}

/// The metrics table: one row per estimator.
fn write_metrics_table(
    out: &mut impl Write,
    per_estimator: &[(String, vdbench_sweep::Metrics)],
) -> std::io::Result<()> {
    const COLUMNS: [(&str, &str); 8] = [
        ("pos_rmse_m", "pos m"),
        ("dr_rmse_m", "DR m"),
        ("vel_rmse_mps", "vel m/s"),
        ("heading_rmse_deg", "ψ °"),
        ("yaw_rate_rmse_dps", "r °/s"),
        ("vel_ss_ratio", "ss ratio"),
        ("nees_pos", "NEES pos"),
        ("nees_vel", "NEES vel"),
    ];
    write!(out, "{:<10}", "estimator")?;
    for (_, title) in COLUMNS {
        write!(out, " {title:>9}")?;
    }
    writeln!(out)?;
    for (name, m) in per_estimator {
        write!(out, "{name:<10}")?;
        for (metric, _) in COLUMNS {
            write!(out, " {:>9}", fmt3(m.get(metric).unwrap_or(f64::NAN)))?;
        }
        writeln!(out)?;
    }
    Ok(())
}

fn fmt3(v: f64) -> String {
    if v.is_finite() {
        format!("{v:.3}")
    } else {
        "-".to_string()
    }
}
