//! The calibration behind `vdbench calibrate-bias SCENARIO`: the open-loop velocity bias β
//! (SPEC §3.3) that minimises the cascade's velocity RMSE, with a
//! confidence interval, compared with the thesis's 1.35 (thesis §4.1.2).
//!
//! 1. **Grid:** β = 0.80, 0.85, …, 2.00 (25 values, computed from integer
//!    hundredths), each with the same `runs` seeds (common random numbers),
//!    cascade only. The objective is the Monte Carlo mean of
//!    `vel_rmse_mps`.
//!    **Decision:** when the minimum lies on an edge of the grid (it does:
//!    with the thesis defaults the RMSE still falls at β = 0.80 on both
//!    thesis scenarios), the grid is extended by whole steps, same seeds,
//!    until the minimum is interior (limits 0.05 and 4.00).
//! 2. **Refinement:** golden-section search on the grid minimum's
//!    neighbours `[β_{j−1}, β_{j+1}]` until the bracket is narrower than
//!    `--tolerance`, each evaluation with the same seeds again. The search
//!    is well founded: the cascade's filters are linear with gains that do
//!    not depend on the data, β scales v_fd, so each run's velocity error is
//!    affine in β, its RMSE the square root of a convex quadratic (convex),
//!    and their mean convex — one minimum, no local traps.
//!    β* = the evaluated β with the lowest mean.
//! 3. **Decision (CI):** a percentile bootstrap over runs: B = 2000
//!    resamples of the run indices (a fixed SplitMix64 stream, so the CI is
//!    reproducible); for each, the minimiser of the resampled grid means,
//!    refined by the vertex of the parabola through the minimum and its two
//!    neighbours; the CI is the 2.5 and 97.5 percentiles. Also reported:
//!    the grid values not significantly worse than the grid minimum
//!    (per-seed paired difference whose 95 % CI reaches 0), and the paired
//!    difference between β = 1.35 and β*.
//!
//! The steady-state ratio `vel_ss_ratio` (what β is meant to correct) is
//! printed beside the RMSE, with the β at which its grid mean crosses 1.

use std::path::PathBuf;
use std::sync::atomic::AtomicBool;

use anyhow::{Context, Result};
use serde_json::json;
use vdbench_estimator::registry::CASCADE_BETA_KEY;
use vdbench_sweep::stats::{quantile_sorted, SplitMix64};
use vdbench_sweep::table::format_f64;
use vdbench_sweep::{paired_difference, run_grid, write_atomic, Cell, Grid, RunSpec, Summary};

use crate::UsageError;

/// The thesis's β (§4.1.2, from its Figure 23 on).
pub const THESIS_BETA: f64 = 1.35;
/// The grid: β = k / 100 for k = 80, 85, …, 200.
pub const GRID_HUNDREDTHS: (i64, i64, i64) = (80, 200, 5);
/// How far the grid may be extended past an edge minimum (hundredths):
/// β = 0.05 … 4.00.
pub const EXTEND_HUNDREDTHS: (i64, i64) = (5, 400);
/// Bootstrap resamples of the CI of β*.
pub const BOOTSTRAP_RESAMPLES: usize = 2000;
/// 1/φ, the golden-section ratio.
const INV_PHI: f64 = 0.618_033_988_749_894_9;

/// What a calibration runs: the Monte Carlo size and the search's tolerance.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CalibrationParams {
    /// Monte Carlo runs per β (seeds `seed` … `seed + runs − 1` for every β).
    pub runs: usize,
    /// Seed of run 0.
    pub seed: u64,
    /// Worker threads; results do not depend on it.
    pub jobs: usize,
    /// Width of the final golden-section bracket.
    pub tolerance: f64,
}

/// Where a calibration reports its progress (the binary's progress bar).
pub trait CalibrationProgress: Sync {
    /// One engine progress event; may set `cancel` (Ctrl-C).
    fn update(&self, p: vdbench_sweep::Progress, cancel: &AtomicBool);
    /// `runs` more runs are done.
    fn advance(&self, runs: u64);
    /// `runs` more runs are planned (the grid was extended).
    fn extend(&self, runs: u64);
    /// The calibration has stopped (done, failed or interrupted).
    fn finish(&self);
}

/// The scenario for one β: its name and run spec, cascade only (the binary
/// builds it from the scenario file, its `--set` overrides and
/// `estimators.cascade.beta = β`).
pub type SpecFor<'a> = &'a (dyn Fn(f64) -> Result<(String, RunSpec)> + Sync);

/// One evaluated β.
#[derive(Debug, Clone, PartialEq)]
pub struct BetaPoint {
    /// The bias factor.
    pub beta: f64,
    /// `"grid"` or `"golden"`.
    pub stage: &'static str,
    /// The cascade's `vel_rmse_mps` per run, in seed order.
    pub vel_rmse_mps: Vec<f64>,
    /// Its aggregate.
    pub vel: Summary,
    /// Aggregate of `vel_ss_ratio`.
    pub ss_ratio: Summary,
}

/// The result of a calibration.
#[derive(Debug, Clone, PartialEq)]
pub struct Calibration {
    /// Scenario name.
    pub scenario: String,
    /// Runs per β.
    pub runs: usize,
    /// Seed of run 0.
    pub seed: u64,
    /// Every evaluated β, grid first, then the golden-section steps.
    pub points: Vec<BetaPoint>,
    /// Index in `points` of β*.
    pub best: usize,
    /// Bootstrap 95 % CI of β*.
    pub ci: (f64, f64),
    /// Grid values whose paired difference to the grid minimum has a CI
    /// reaching 0: (lowest, highest).
    pub indistinguishable: (f64, f64),
    /// `vel_rmse(1.35) − vel_rmse(β*)` per seed.
    pub thesis_minus_best: Summary,
    /// β where the grid mean of `vel_ss_ratio` crosses 1 (linear
    /// interpolation; NaN if it does not cross on the grid).
    pub ss_unity_beta: f64,
    /// The grid minimum is still on an edge after the extension (the
    /// minimiser may lie outside 0.05 … 4.00).
    pub at_edge: bool,
}

/// The grid's β values.
pub fn grid_betas() -> Vec<f64> {
    let (a, b, s) = GRID_HUNDREDTHS;
    (0..=(b - a) / s)
        .map(|k| (a + k * s) as f64 / 100.0)
        .collect()
}

/// Golden-section search for the minimum of a unimodal `f` on `[a, b]`
/// until the bracket is narrower than `tol`; returns every `(x, f(x))`
/// evaluated, in order.
pub fn golden_section(
    mut f: impl FnMut(f64) -> Result<f64>,
    mut a: f64,
    mut b: f64,
    tol: f64,
) -> Result<Vec<(f64, f64)>> {
    let mut seen = Vec::new();
    let mut c = b - (b - a) * INV_PHI;
    let mut d = a + (b - a) * INV_PHI;
    let mut fc = f(c)?;
    seen.push((c, fc));
    let mut fd = f(d)?;
    seen.push((d, fd));
    while b - a > tol {
        if fc < fd {
            b = d;
            d = c;
            fd = fc;
            c = b - (b - a) * INV_PHI;
            fc = f(c)?;
            seen.push((c, fc));
        } else {
            a = c;
            c = d;
            fc = fd;
            d = a + (b - a) * INV_PHI;
            fd = f(d)?;
            seen.push((d, fd));
        }
    }
    Ok(seen)
}

/// How many evaluations [`golden_section`] makes for a bracket of `width`.
pub fn golden_evaluations(width: f64, tol: f64) -> usize {
    let mut w = width;
    let mut n = 2;
    while w > tol {
        w *= INV_PHI;
        n += 1;
    }
    n
}

/// The x of the vertex of the parabola through `(x0 − h, y0)`, `(x0, y1)`,
/// `(x0 + h, y2)`, clamped to `[x0 − h, x0 + h]`; `x0` when the points are
/// not convex.
pub fn parabola_vertex(x0: f64, h: f64, y0: f64, y1: f64, y2: f64) -> f64 {
    let curv = y0 - 2.0 * y1 + y2;
    if curv.is_nan() || curv <= 0.0 {
        return x0;
    }
    (x0 - h * (y2 - y0) / (2.0 * curv)).clamp(x0 - h, x0 + h)
}

/// The minimiser of grid means `m` (equally spaced `betas`), refined by the
/// parabola through the minimum and its neighbours.
fn refined_argmin(betas: &[f64], m: &[f64]) -> f64 {
    let j = m
        .iter()
        .enumerate()
        .filter(|(_, v)| !v.is_nan())
        .min_by(|a, b| a.1.total_cmp(b.1))
        .map_or(0, |(j, _)| j);
    if j == 0 || j + 1 >= m.len() {
        return betas[j];
    }
    parabola_vertex(betas[j], betas[j + 1] - betas[j], m[j - 1], m[j], m[j + 1])
}

/// Percentile bootstrap CI (2.5 %, 97.5 %) of the refined grid minimiser.
/// `per_run[j][i]` is run i at grid β j.
pub fn bootstrap_ci(
    betas: &[f64],
    per_run: &[Vec<f64>],
    resamples: usize,
    seed: u64,
) -> (f64, f64) {
    let n = per_run.first().map_or(0, Vec::len);
    if n == 0 {
        return (f64::NAN, f64::NAN);
    }
    let mut rng = SplitMix64(0x6361_6c69_6272_6174 ^ seed);
    let mut stars = Vec::with_capacity(resamples);
    let mut idx = vec![0usize; n];
    for _ in 0..resamples {
        for i in idx.iter_mut() {
            *i = rng.below(n);
        }
        let means: Vec<f64> = per_run
            .iter()
            .map(|runs| idx.iter().map(|&i| runs[i]).sum::<f64>() / n as f64)
            .collect();
        stars.push(refined_argmin(betas, &means));
    }
    stars.sort_by(f64::total_cmp);
    (
        quantile_sorted(&stars, 0.025),
        quantile_sorted(&stars, 0.975),
    )
}

/// The runs a calibration plans before any extension of the grid (for the
/// progress bar).
pub fn planned_runs(params: &CalibrationParams) -> u64 {
    let golden_n = golden_evaluations(2.0 * GRID_STEP, params.tolerance);
    ((grid_betas().len() + golden_n) * params.runs) as u64
}

/// The grid step Δβ (the golden-section search brackets ±1 step).
const GRID_STEP: f64 = 0.05;

/// Checks the parameters; errors name the flag.
pub fn check(params: &CalibrationParams) -> Result<()> {
    if params.runs == 0 {
        return Err(UsageError("--runs 0: at least one run per β is needed".into()).into());
    }
    if !(params.tolerance > 0.0 && params.tolerance.is_finite()) {
        return Err(UsageError(format!(
            "--tolerance {}: must be a number > 0",
            params.tolerance
        ))
        .into());
    }
    if params.jobs == 0 {
        return Err(UsageError("--jobs 0: at least one worker thread is needed".into()).into());
    }
    Ok(())
}

/// Calibrates β (see the module docs): grid, extension past an edge
/// minimum, golden-section refinement, bootstrap CI.
pub fn calibrate(
    params: &CalibrationParams,
    spec_for: SpecFor<'_>,
    display: &dyn CalibrationProgress,
) -> Result<Calibration> {
    check(params)?;
    let jobs = params.jobs;
    let betas = grid_betas();
    let (name, _) = spec_for(betas[0])?;
    let grid = Grid {
        cells: betas
            .iter()
            .map(|&b| {
                spec_for(b).map(|(_, spec)| Cell {
                    params: vec![(CASCADE_BETA_KEY.into(), format_f64(b))],
                    spec,
                })
            })
            .collect::<Result<Vec<_>>>()?,
    };
    let cancel = AtomicBool::new(false);
    let progress = |p: vdbench_sweep::Progress| display.update(p, &cancel);
    let interrupted = || anyhow::anyhow!("calibrate-bias interrupted (Ctrl-C)");

    let result = run_grid(
        &grid,
        params.runs,
        params.seed,
        jobs,
        None,
        &cancel,
        &progress,
    )
    .context("calibrate-bias grid")?;
    if result.interrupted {
        display.finish();
        return Err(interrupted());
    }
    display.advance((betas.len() * params.runs) as u64);
    let series = |cell: &vdbench_sweep::CellResult, metric: &str| -> Vec<f64> {
        cell.runs
            .iter()
            .map(|r| {
                r.per_estimator
                    .first()
                    .and_then(|(_, m)| m.get(metric))
                    .unwrap_or(f64::NAN)
            })
            .collect()
    };
    let point = |beta: f64, stage: &'static str, c: &vdbench_sweep::CellResult| {
        let v = series(c, "vel_rmse_mps");
        BetaPoint {
            beta,
            stage,
            vel: Summary::from_slice(&v),
            ss_ratio: Summary::from_slice(&series(c, "vel_ss_ratio")),
            vel_rmse_mps: v,
        }
    };
    // One β with the same seeds, as a one-cell grid.
    let evaluate = |beta: f64, stage: &'static str| -> Result<BetaPoint> {
        let (_, spec) = spec_for(beta)?;
        let g = Grid {
            cells: vec![Cell {
                params: vec![(CASCADE_BETA_KEY.into(), format_f64(beta))],
                spec,
            }],
        };
        let r = run_grid(&g, params.runs, params.seed, jobs, None, &cancel, &progress)?;
        if r.interrupted {
            return Err(interrupted());
        }
        display.advance(params.runs as u64);
        let c = r
            .cells
            .first()
            .ok_or_else(|| anyhow::anyhow!("no result for β = {beta}"))?;
        Ok(point(beta, stage, c))
    };
    let mut grid_points: Vec<BetaPoint> = result
        .cells
        .iter()
        .zip(&betas)
        .map(|(c, &beta)| point(beta, "grid", c))
        .collect();
    extend_grid(&mut grid_points, &evaluate, display, params.runs)?;
    let betas: Vec<f64> = grid_points.iter().map(|p| p.beta).collect();
    let j = argmin(&grid_points).unwrap_or(0);
    let lo = betas[j.saturating_sub(1)];
    let hi = betas[(j + 1).min(betas.len() - 1)];

    // Golden-section refinement with the same seeds.
    let mut golden: Vec<BetaPoint> = Vec::new();
    golden_section(
        |beta| {
            let p = evaluate(beta, "golden")?;
            let mean = p.vel.mean;
            golden.push(p);
            Ok(if mean.is_nan() { f64::INFINITY } else { mean })
        },
        lo,
        hi,
        params.tolerance,
    )
    .inspect_err(|_| display.finish())?;
    display.finish();
    let mut points = grid_points;
    points.extend(golden);
    summarise(name, params, points, &betas, j)
}

/// Decision: a minimum on the grid's edge is not a minimum; extends the
/// grid by whole steps (same hundredths, same seeds) until it is interior
/// or the limits 0.05 … 4.00 are reached.
fn extend_grid(
    grid_points: &mut Vec<BetaPoint>,
    evaluate: &dyn Fn(f64, &'static str) -> Result<BetaPoint>,
    display: &dyn CalibrationProgress,
    runs: usize,
) -> Result<()> {
    let (step, lowest, highest) = (GRID_HUNDREDTHS.2, EXTEND_HUNDREDTHS.0, EXTEND_HUNDREDTHS.1);
    let hundredths = |b: f64| (b * 100.0).round() as i64;
    loop {
        let j = argmin(grid_points)
            .ok_or_else(|| anyhow::anyhow!("every run gave a NaN velocity RMSE"))?;
        let first = hundredths(grid_points[0].beta);
        let last = hundredths(grid_points[grid_points.len() - 1].beta);
        if j == 0 && first - step >= lowest {
            display.extend(runs as u64);
            let p = evaluate((first - step) as f64 / 100.0, "grid")?;
            grid_points.insert(0, p);
        } else if j + 1 == grid_points.len() && last + step <= highest {
            display.extend(runs as u64);
            grid_points.push(evaluate((last + step) as f64 / 100.0, "grid")?);
        } else {
            break;
        }
    }
    Ok(())
}

/// Index of the lowest non-NaN mean velocity RMSE.
fn argmin(pts: &[BetaPoint]) -> Option<usize> {
    pts.iter()
        .enumerate()
        .filter(|(_, p)| !p.vel.mean.is_nan())
        .min_by(|a, b| a.1.vel.mean.total_cmp(&b.1.vel.mean))
        .map(|(j, _)| j)
}

/// β*, its bootstrap CI, the indistinguishable range, the thesis's β
/// against β* and where the steady-state ratio crosses 1, from every
/// evaluated point (`betas`: the grid's, `j`: the grid minimum).
fn summarise(
    name: String,
    params: &CalibrationParams,
    points: Vec<BetaPoint>,
    betas: &[f64],
    j: usize,
) -> Result<Calibration> {
    let best = points
        .iter()
        .enumerate()
        .filter(|(_, p)| !p.vel.mean.is_nan())
        .min_by(|a, b| a.1.vel.mean.total_cmp(&b.1.vel.mean))
        .map_or(j, |(i, _)| i);

    let per_run: Vec<Vec<f64>> = points[..betas.len()]
        .iter()
        .map(|p| p.vel_rmse_mps.clone())
        .collect();
    let ci = bootstrap_ci(betas, &per_run, BOOTSTRAP_RESAMPLES, params.seed);
    let mut ind = (betas[j], betas[j]);
    for (k, p) in points[..betas.len()].iter().enumerate() {
        if let Ok(d) = paired_difference(&p.vel_rmse_mps, &points[j].vel_rmse_mps) {
            if k == j || d.ci_low <= 0.0 {
                ind.0 = ind.0.min(p.beta);
                ind.1 = ind.1.max(p.beta);
            }
        }
    }
    let thesis = betas
        .iter()
        .position(|&b| b == THESIS_BETA)
        .ok_or_else(|| anyhow::anyhow!("the grid lacks β = {THESIS_BETA}"))?;
    let thesis_minus_best =
        paired_difference(&points[thesis].vel_rmse_mps, &points[best].vel_rmse_mps)?;
    let ss: Vec<f64> = points[..betas.len()]
        .iter()
        .map(|p| p.ss_ratio.mean)
        .collect();
    let mut ss_unity_beta = f64::NAN;
    for k in 1..betas.len() {
        let (a, b) = (ss[k - 1] - 1.0, ss[k] - 1.0);
        if a == 0.0 {
            ss_unity_beta = betas[k - 1];
            break;
        }
        if a * b < 0.0 || b == 0.0 {
            ss_unity_beta = betas[k - 1] + (betas[k] - betas[k - 1]) * a / (a - b);
            break;
        }
    }
    let n = betas.len();
    let at_edge = n >= 2
        && (points[0].vel.mean <= points[1].vel.mean
            || points[n - 1].vel.mean <= points[n - 2].vel.mean);
    Ok(Calibration {
        at_edge,
        scenario: name,
        runs: params.runs,
        seed: params.seed,
        points,
        best,
        ci,
        indistinguishable: ind,
        thesis_minus_best,
        ss_unity_beta,
    })
}

fn ci_text(s: &Summary, digits: usize) -> String {
    format!(
        "{:.*} [{:.*}, {:.*}]",
        digits, s.mean, digits, s.ci_low, digits, s.ci_high
    )
}

/// The report printed on stdout.
pub fn report(c: &Calibration, tolerance: f64) -> String {
    let mut s = format!(
        "calibrate-bias: scenario {}, cascade only, {} runs per β (seeds {}–{}, the same for every β)\n\n",
        c.scenario,
        c.runs,
        c.seed,
        c.seed + c.runs as u64 - 1
    );
    s.push_str("stage   β        vel_rmse_mps [95 % CI]        vel_ss_ratio [95 % CI]\n");
    for p in &c.points {
        s.push_str(&format!(
            "{:<7} {:<8.4} {:<29} {}\n",
            p.stage,
            p.beta,
            ci_text(&p.vel, 4),
            ci_text(&p.ss_ratio, 4)
        ));
    }
    let b = &c.points[c.best];
    let inside = c.ci.0 <= THESIS_BETA && THESIS_BETA <= c.ci.1;
    let betas: Vec<f64> = c
        .points
        .iter()
        .filter(|p| p.stage == "grid")
        .map(|p| p.beta)
        .collect();
    let n = betas.len();
    s.push_str(&format!(
        "\nβ* = {:.4} (mean velocity RMSE {:.4} m/s; golden-section tolerance {tolerance}; grid {} … {})\n",
        b.beta, b.vel.mean, betas[0], betas[n - 1]
    ));
    if c.at_edge {
        s.push_str(&format!(
            "warning: the minimum is at the edge of the grid [{}, {}] (extension limits reached); \
             the true minimiser may lie outside it\n",
            betas[0],
            betas[n - 1]
        ));
    }
    s.push_str(&format!(
        "95 % CI of β*: [{:.3}, {:.3}] (percentile bootstrap over runs, B = {BOOTSTRAP_RESAMPLES}, \
         parabolic minimiser of the resampled grid means)\n",
        c.ci.0, c.ci.1
    ));
    s.push_str(&format!(
        "β values on the grid not significantly worse than its minimum (paired, same seeds): {:.2} … {:.2}\n",
        c.indistinguishable.0, c.indistinguishable.1
    ));
    s.push_str(&format!(
        "thesis β = {THESIS_BETA}: velocity RMSE − β*'s = {} m/s (paired); 1.35 is {} the CI of β*\n",
        ci_text(&c.thesis_minus_best, 4),
        if inside { "inside" } else { "outside" }
    ));
    s.push_str(&format!(
        "steady-state ratio: mean vel_ss_ratio = 1 at β ≈ {} (grid interpolation); at β* it is {}\n",
        if c.ss_unity_beta.is_nan() {
            "— (no crossing on the grid)".to_string()
        } else {
            format!("{:.3}", c.ss_unity_beta)
        },
        ci_text(&b.ss_ratio, 4)
    ));
    s
}

/// Writes `calibration.csv` and `calibration.json` into `dir`.
pub fn write_files(c: &Calibration, dir: &std::path::Path) -> Result<Vec<PathBuf>> {
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    let mut csv = String::from(
        "stage,beta,vel_rmse_mean,vel_rmse_ci_low,vel_rmse_ci_high,vel_ss_ratio_mean,vel_ss_ratio_ci_low,vel_ss_ratio_ci_high,n\n",
    );
    for p in &c.points {
        csv.push_str(&format!(
            "{},{},{},{},{},{},{},{},{}\n",
            p.stage,
            format_f64(p.beta),
            format_f64(p.vel.mean),
            format_f64(p.vel.ci_low),
            format_f64(p.vel.ci_high),
            format_f64(p.ss_ratio.mean),
            format_f64(p.ss_ratio.ci_low),
            format_f64(p.ss_ratio.ci_high),
            p.vel.n
        ));
    }
    let b = &c.points[c.best];
    let num = |x: f64| serde_json::Number::from_f64(x).map_or(serde_json::Value::Null, Into::into);
    let meta = json!({
        "scenario": c.scenario,
        "runs": c.runs,
        "seed": c.seed,
        "objective": "mean cascade vel_rmse_mps over the runs",
        "beta_star": num(b.beta),
        "vel_rmse_at_star_mps": num(b.vel.mean),
        "beta_ci": [num(c.ci.0), num(c.ci.1)],
        "ci_method": format!("percentile bootstrap over runs (B = {BOOTSTRAP_RESAMPLES}) of the parabolic minimiser of the grid means"),
        "indistinguishable_grid_range": [num(c.indistinguishable.0), num(c.indistinguishable.1)],
        "thesis_beta": THESIS_BETA,
        "thesis_in_ci": c.ci.0 <= THESIS_BETA && THESIS_BETA <= c.ci.1,
        "thesis_minus_star_vel_rmse_mps": {
            "mean": num(c.thesis_minus_best.mean),
            "ci_low": num(c.thesis_minus_best.ci_low),
            "ci_high": num(c.thesis_minus_best.ci_high),
        },
        "ss_ratio_unity_beta": num(c.ss_unity_beta),
        "at_grid_edge": c.at_edge,
        "grid": [num(c.points[0].beta), num(c.points.iter().filter(|p| p.stage == "grid").map(|p| p.beta).fold(f64::NAN, f64::max))],
        "ss_ratio_at_star": {"mean": num(b.ss_ratio.mean), "ci_low": num(b.ss_ratio.ci_low), "ci_high": num(b.ss_ratio.ci_high)},
    });
    let files = vec![dir.join("calibration.csv"), dir.join("calibration.json")];
    write_atomic(&files[0], csv.as_bytes())
        .with_context(|| format!("writing {}", files[0].display()))?;
    write_atomic(&files[1], format!("{meta:#}\n").as_bytes())
        .with_context(|| format!("writing {}", files[1].display()))?;
    Ok(files)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_grid_is_exact_hundredths() {
        let b = grid_betas();
        assert_eq!(b.len(), 25);
        assert_eq!(b[0], 0.8);
        assert_eq!(b[11], 1.35);
        assert_eq!(b[24], 2.0);
    }

    #[test]
    fn golden_section_finds_a_parabola_minimum() {
        let seen = golden_section(|x| Ok((x - 1.3) * (x - 1.3)), 1.25, 1.35, 0.005).unwrap();
        let best = seen
            .iter()
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .map(|p| p.0)
            .unwrap();
        assert!((best - 1.3).abs() < 0.005, "{best}");
        // Width 0.1 · 0.618^k < 0.005 needs k = 7 shrinks: 2 + 7 evaluations.
        assert_eq!(golden_evaluations(0.1, 0.005), 9);
        assert_eq!(seen.len(), 9);
    }

    #[test]
    fn parabola_vertex_hand_values() {
        // y = (x − 1.32)² sampled at 1.25, 1.30, 1.35: vertex 1.32 exactly.
        let f = |x: f64| (x - 1.32) * (x - 1.32);
        let v = parabola_vertex(1.30, 0.05, f(1.25), f(1.30), f(1.35));
        assert!((v - 1.32).abs() < 1e-12, "{v}");
        // y0 = 3, y1 = 1, y2 = 2 at x = 0, 1, 2: vertex 1 − (2 − 3)/(2·3) = 7/6.
        assert!((parabola_vertex(1.0, 1.0, 3.0, 1.0, 2.0) - 7.0 / 6.0).abs() < 1e-15);
        // Not convex: the middle point.
        assert_eq!(parabola_vertex(1.0, 1.0, 1.0, 2.0, 1.0), 1.0);
    }

    #[test]
    fn bootstrap_ci_brackets_a_clear_minimum() {
        // Runs i: RMSE-like curve with its minimum at 1.30 plus a per-run offset.
        let betas = grid_betas();
        let per_run: Vec<Vec<f64>> = betas
            .iter()
            .map(|&b| {
                (0..50)
                    .map(|i| (b - 1.3).abs() + 0.01 * (i % 7) as f64)
                    .collect()
            })
            .collect();
        let (lo, hi) = bootstrap_ci(&betas, &per_run, 200, 1);
        assert!(lo <= 1.3 && 1.3 <= hi, "[{lo}, {hi}]");
        assert!(hi - lo < 0.06, "[{lo}, {hi}]");
    }
}
