//! Scoring a finished trajectory (`vdbench score`): pair every estimate
//! with the truth, optionally align, and accumulate exactly the metrics of
//! a run ([`MetricsAccumulator`], the code behind `metrics.json`).
//!
//! Time association follows evo's `associate_trajectories`
//! ([`Association::Nearest`]: for each pose of the shorter trajectory, the
//! nearest pose of the longer one, kept when within `max_diff_s`), or the
//! pipeline's own pairing ([`Association::Interpolate`]: the truth linearly
//! interpolated at every estimate time, ψ along the shorter arc). Optional
//! SE(2) alignment is Umeyama's least-squares rotation and translation
//! (without scale) of the estimated positions onto the true ones (evo's
//! `--align` restricted to the plane).

use vdbench_types::portable;
use vdbench_types::{wrap_angle, Estimate, GnssFix, Trace, TruthSample};

use crate::metrics::{Metrics, MetricsAccumulator, MetricsConfig};
use crate::pipeline::{check_truth, PipelineError, TruthCursor};

/// How estimates are paired with truth samples.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Association {
    /// evo's rule: nearest timestamps, at most `max_diff_s` apart (evo's default 0.01 s).
    Nearest {
        /// Largest accepted time difference \[s\].
        max_diff_s: f64,
    },
    /// The truth interpolated at each estimate's time (the pipeline's pairing).
    Interpolate,
}

/// What [`score_trajectory`] does.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ScoreOptions {
    /// Time association.
    pub association: Association,
    /// Align the estimated positions onto the truth (SE(2) Umeyama) first.
    pub align_se2: bool,
    /// Warm-up and steady-state window, as in the scenario's `[metrics]`.
    pub metrics: MetricsConfig,
    /// Set `fresh_gnss` from the GNSS fixes (a fix with time in
    /// (previous estimate, this estimate] makes the iteration fresh, the
    /// driver's rule) because the trajectory file does not say.
    pub derive_fresh_gnss: bool,
}

/// A planar rigid transform p ↦ R(θ)·p + t.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Se2 {
    /// Rotation \[rad\].
    pub theta_rad: f64,
    /// Translation (x, y) \[m\].
    pub t_m: [f64; 2],
}

/// The result of [`score_trajectory`].
#[derive(Debug, Clone, PartialEq)]
pub struct ScoreReport {
    /// The metrics, as in `metrics.json`.
    pub metrics: Metrics,
    /// Raw GNSS error RMSE of the fixes given (NaN without fixes).
    pub gnss_rmse_m: f64,
    /// Estimates in the file.
    pub n_estimates: usize,
    /// Estimate–truth pairs scored.
    pub n_matched: usize,
    /// The alignment applied, if any.
    pub alignment: Option<Se2>,
    /// Coverage and gaps on the sample grid (issue 26).
    pub coverage: Option<crate::coverage::Coverage>,
}

/// Why a trajectory cannot be scored.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ScoreError {
    /// The truth track or the metrics config is unusable.
    #[error(transparent)]
    Pipeline(#[from] PipelineError),
    /// Estimate times must be finite and non-decreasing.
    #[error("estimate {index} at t = {t_s} s comes before t = {previous_t_s} s (estimates must be time-ordered)")]
    EstimatesNotSorted {
        /// 0-based index of the estimate.
        index: usize,
        /// Its time \[s\].
        t_s: f64,
        /// The previous estimate's time \[s\].
        previous_t_s: f64,
    },
    /// No estimate could be paired with the truth.
    #[error("no estimate matches the truth in time ({how}); estimates span {est_span}, truth spans {truth_span}")]
    NoMatches {
        /// The association in words.
        how: String,
        /// `[first, last]` estimate times.
        est_span: String,
        /// `[first, last]` truth times.
        truth_span: String,
    },
    /// Alignment needs two distinct matched positions.
    #[error("SE(2) alignment needs at least two distinct matched positions, found {found}")]
    AlignmentDegenerate {
        /// Finite matched pairs.
        found: usize,
    },
    /// `max_diff_s` must be finite and ≥ 0.
    #[error("the association's max time difference {0} s is invalid: allowed a finite number ≥ 0")]
    InvalidMaxDiff(f64),
}

/// Index of the sample of `times` nearest to `t` (ties: the earlier one).
fn nearest(times: &[f64], t: f64) -> Option<usize> {
    let i = times.partition_point(|&s| s < t);
    match (i.checked_sub(1), times.get(i)) {
        (Some(a), Some(&b)) => Some(if t - times[a] <= b - t { a } else { i }),
        (Some(a), None) => Some(a),
        (None, Some(_)) => Some(i),
        (None, None) => None,
    }
}

/// `(estimate index, truth)` pairs under `association`, in estimate order.
fn associate(
    truth: &[TruthSample],
    estimates: &[Estimate],
    association: Association,
) -> Vec<(usize, TruthSample)> {
    match association {
        Association::Interpolate => {
            let mut cursor = TruthCursor::new(truth);
            estimates
                .iter()
                .enumerate()
                .filter_map(|(i, e)| cursor.at(e.t_s).map(|t| (i, t)))
                .collect()
        }
        Association::Nearest { max_diff_s } => {
            if estimates.len() <= truth.len() {
                let times: Vec<f64> = truth.iter().map(|s| s.t_s).collect();
                estimates
                    .iter()
                    .enumerate()
                    .filter_map(|(i, e)| {
                        let j = nearest(&times, e.t_s)?;
                        ((times[j] - e.t_s).abs() <= max_diff_s).then_some((i, truth[j]))
                    })
                    .collect()
            } else {
                // evo matches each pose of the shorter trajectory (here the truth).
                let times: Vec<f64> = estimates.iter().map(|e| e.t_s).collect();
                truth
                    .iter()
                    .filter_map(|s| {
                        let i = nearest(&times, s.t_s)?;
                        ((times[i] - s.t_s).abs() <= max_diff_s).then_some((i, *s))
                    })
                    .collect()
            }
        }
    }
}

/// Umeyama (1991) without scale, in 2D: the rotation θ and translation t
/// minimising Σ |R(θ)·pᵢ + t − qᵢ|² over estimated pᵢ and true qᵢ.
pub fn umeyama_se2(pairs: &[([f64; 2], [f64; 2])]) -> Option<Se2> {
    let n = pairs.len() as f64;
    if pairs.len() < 2 {
        return None;
    }
    let (mut mp, mut mq) = ([0.0; 2], [0.0; 2]);
    for (p, q) in pairs {
        for k in 0..2 {
            mp[k] += p[k] / n;
            mq[k] += q[k] / n;
        }
    }
    // Cross-covariance terms: the optimal θ is atan2(Σ p×q, Σ p·q) of the
    // centred points (the 2D case of the SVD solution).
    let (mut dot, mut cross) = (0.0, 0.0);
    for (p, q) in pairs {
        let (px, py) = (p[0] - mp[0], p[1] - mp[1]);
        let (qx, qy) = (q[0] - mq[0], q[1] - mq[1]);
        dot += px * qx + py * qy;
        cross += px * qy - py * qx;
    }
    if dot == 0.0 && cross == 0.0 {
        return None;
    }
    let theta_rad = portable::atan2(cross, dot);
    let (s, c) = portable::sin_cos(theta_rad);
    let t_m = [
        mq[0] - (c * mp[0] - s * mp[1]),
        mq[1] - (s * mp[0] + c * mp[1]),
    ];
    Some(Se2 { theta_rad, t_m })
}

/// `e` moved by `a`: position, heading and position covariance (body-frame
/// velocity and yaw rate do not change under a rigid map transform).
fn apply(a: &Se2, e: &Estimate) -> Estimate {
    let (s, c) = portable::sin_cos(a.theta_rad);
    let mut out = *e;
    out.x_m = c * e.x_m - s * e.y_m + a.t_m[0];
    out.y_m = s * e.x_m + c * e.y_m + a.t_m[1];
    out.psi_rad = wrap_angle(e.psi_rad + a.theta_rad);
    let r = [[c, -s], [s, c]];
    let p = e.pos_cov;
    let rp: [[f64; 2]; 2] =
        std::array::from_fn(|i| std::array::from_fn(|j| r[i][0] * p[0][j] + r[i][1] * p[1][j]));
    out.pos_cov =
        std::array::from_fn(|i| std::array::from_fn(|j| rp[i][0] * r[j][0] + rp[i][1] * r[j][1]));
    out
}

fn span(first: Option<f64>, last: Option<f64>) -> String {
    match (first, last) {
        (Some(a), Some(b)) => format!("[{a}, {b}] s"),
        _ => "nothing".into(),
    }
}

/// The terminal table of `vdbench score`: matched estimates and the
/// alignment, one line per metric (`-` where not finite), the coverage.
pub fn write_text_table(
    out: &mut impl std::io::Write,
    name: &str,
    r: &ScoreReport,
) -> std::io::Result<()> {
    writeln!(
        out,
        "{name}: {} of {} estimates matched{}",
        r.n_matched,
        r.n_estimates,
        r.alignment.map_or(String::new(), |a| format!(
            "; aligned by θ = {:.4}°, t = ({:.3}, {:.3}) m",
            a.theta_rad.to_degrees(),
            a.t_m[0],
            a.t_m[1]
        ))
    )?;
    for (metric, v) in r.metrics.iter() {
        let shown = if v.is_finite() {
            format!("{v:.6}")
        } else {
            "-".into()
        };
        writeln!(out, "  {metric:<20} {shown:>14}")?;
    }
    if let Some(c) = &r.coverage {
        let t0 = c.span_s.0;
        writeln!(
            out,
            "  coverage of the scored span [{:.1}, {:.1}] s: {}",
            c.span_s.0 - t0,
            c.span_s.1 - t0,
            c.describe(t0)
        )?;
    }
    Ok(())
}

/// The JSON file of `vdbench score` (and the Python package's `score`):
/// metrics.json's shape for the one estimator `name`, plus how the
/// trajectory was scored (the files, association, alignment, counts);
/// `gnss` is the GNSS file scored against, if any.
pub fn report_json(
    trajectory: &str,
    truth: &str,
    gnss: Option<&std::path::Path>,
    association: Association,
    name: &str,
    r: &ScoreReport,
) -> String {
    let num = |v: f64| v.is_finite().then_some(v);
    let association = match association {
        Association::Nearest { max_diff_s } => {
            serde_json::json!({"kind": "nearest", "t_max_diff_s": max_diff_s})
        }
        Association::Interpolate => serde_json::json!({"kind": "interpolate"}),
    };
    let alignment = r.alignment.map(
        |a| serde_json::json!({"kind": "se2_umeyama", "theta_rad": a.theta_rad, "t_m": a.t_m}),
    );
    let mut estimators = serde_json::Map::new();
    let mut metrics = serde_json::to_value(r.metrics).unwrap_or_default();
    if let (Some(c), Some(m)) = (&r.coverage, metrics.as_object_mut()) {
        if let Some(extra) = c.to_json().as_object() {
            m.extend(extra.clone());
        }
    }
    estimators.insert(name.to_string(), metrics);
    let v = serde_json::json!({
        "trajectory": trajectory,
        "truth": truth,
        "gnss": gnss.map(|g| g.display().to_string()),
        "association": association,
        "alignment": alignment,
        "n_estimates": r.n_estimates,
        "n_matched": r.n_matched,
        "gnss_rmse_m": num(r.gnss_rmse_m),
        "estimators": estimators,
    });
    let mut text = serde_json::to_string_pretty(&v).unwrap_or_default();
    text.push('\n');
    text
}

/// Scores `estimates` (without diagnostics) against `truth` (time-sorted)
/// and the raw `gnss` fixes with the metrics of a run (see the
/// [module docs](self)).
pub fn score_trajectory(
    truth: &[TruthSample],
    gnss: &[GnssFix],
    estimates: &[Estimate],
    opts: &ScoreOptions,
) -> Result<ScoreReport, ScoreError> {
    let trace = Trace::from(estimates.to_vec());
    score_trajectory_on_grid(truth, gnss, &trace, None, opts)
}

/// [`score_trajectory`] with the sample grid of `coverage`: the IMU times
/// the estimator was asked at (a run's imu.csv), so that withheld samples
/// count as gaps. Without a grid the estimates' own times are the grid:
/// only the span before the first estimate is a gap. The trace's
/// diagnostics (`z_v_*` columns) score `pseudo_vel_rmse_mps`.
pub fn score_trajectory_on_grid(
    truth: &[TruthSample],
    gnss: &[GnssFix],
    estimates: &Trace,
    grid: Option<&[f64]>,
    opts: &ScoreOptions,
) -> Result<ScoreReport, ScoreError> {
    opts.metrics.validate().map_err(PipelineError::from)?;
    check_truth(truth)?;
    if let Association::Nearest { max_diff_s } = opts.association {
        if !(max_diff_s.is_finite() && max_diff_s >= 0.0) {
            return Err(ScoreError::InvalidMaxDiff(max_diff_s));
        }
    }
    for (index, w) in estimates.windows(2).enumerate() {
        if w[1].t_s < w[0].t_s || w[1].t_s.is_nan() || w[0].t_s.is_nan() {
            return Err(ScoreError::EstimatesNotSorted {
                index: index + 1,
                t_s: w[1].t_s,
                previous_t_s: w[0].t_s,
            });
        }
    }
    let mut est: Vec<Estimate> = estimates.to_vec();
    if opts.derive_fresh_gnss {
        let mut g = 0;
        for e in &mut est {
            e.fresh_gnss = false;
            while g < gnss.len() && gnss[g].t_s <= e.t_s {
                e.fresh_gnss = true;
                g += 1;
            }
        }
    }
    let pairs = associate(truth, &est, opts.association);
    if pairs.is_empty() {
        return Err(ScoreError::NoMatches {
            how: match opts.association {
                Association::Nearest { max_diff_s } => format!("nearest within {max_diff_s} s"),
                Association::Interpolate => "interpolated inside the truth's span".into(),
            },
            est_span: span(est.first().map(|e| e.t_s), est.last().map(|e| e.t_s)),
            truth_span: span(truth.first().map(|s| s.t_s), truth.last().map(|s| s.t_s)),
        });
    }
    let alignment = if opts.align_se2 {
        let pts: Vec<([f64; 2], [f64; 2])> = pairs
            .iter()
            .map(|(i, t)| ([est[*i].x_m, est[*i].y_m], [t.x_m, t.y_m]))
            .filter(|(p, q)| p.iter().chain(q).all(|v| v.is_finite()))
            .collect();
        let a = umeyama_se2(&pts).ok_or(ScoreError::AlignmentDegenerate { found: pts.len() })?;
        for e in &mut est {
            *e = apply(&a, e);
        }
        Some(a)
    } else {
        None
    };

    // The origin of warm-up and window times, as in the pipeline: the
    // earliest sample of any stream.
    let t0_s = [
        truth.first().map(|s| s.t_s),
        gnss.first().map(|f| f.t_s),
        est.first().map(|e| e.t_s),
        grid.and_then(|g| g.first().copied()),
    ]
    .into_iter()
    .flatten()
    .fold(f64::INFINITY, f64::min);
    let mut acc = MetricsAccumulator::new(opts.metrics, t0_s);
    let times: Vec<f64> = est.iter().map(|e| e.t_s).collect();
    crate::coverage::mark(grid.unwrap_or(&times).iter().copied(), &times, |t, hit| {
        acc.sample(t, hit);
    });
    if let Some(last) = truth.last() {
        acc.end_span(last.t_s);
    }
    let mut cursor = TruthCursor::new(truth);
    for f in gnss {
        if let Some(t) = cursor.at(f.t_s) {
            acc.push_gnss(f, &t);
        }
    }
    for (i, t) in &pairs {
        acc.push_diagnosed(&est[*i], estimates.diagnostics_of(*i), t);
    }
    let metrics = acc.finish();
    Ok(ScoreReport {
        gnss_rmse_m: metrics.gnss_rmse_m,
        metrics,
        n_estimates: est.len(),
        n_matched: pairs.len(),
        alignment,
        coverage: acc.coverage(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn truth(t_s: f64, x_m: f64, y_m: f64) -> TruthSample {
        TruthSample {
            t_s,
            x_m,
            y_m,
            ..TruthSample::default()
        }
    }

    fn est(t_s: f64, x_m: f64, y_m: f64) -> Estimate {
        let mut e = Estimate::nan(t_s);
        (e.x_m, e.y_m, e.psi_rad) = (x_m, y_m, 0.0);
        e
    }

    fn opts(association: Association) -> ScoreOptions {
        ScoreOptions {
            association,
            align_se2: false,
            metrics: MetricsConfig::default(),
            derive_fresh_gnss: false,
        }
    }

    /// `es` scored against `tr` (no fixes), each truth pose paired with the
    /// nearest estimate within 0.01 s.
    fn score_nearest(tr: &[TruthSample], es: &[Estimate]) -> ScoreReport {
        let nearest = opts(Association::Nearest { max_diff_s: 0.01 });
        score_trajectory(tr, &[], es, &nearest).unwrap()
    }

    #[test]
    fn nearest_within_tolerance_like_evo() {
        let tr = [
            truth(0.0, 0.0, 0.0),
            truth(1.0, 10.0, 0.0),
            truth(2.0, 20.0, 0.0),
        ];
        // 0.995 → truth 1.0 (error 1 m); 1.5 is 0.5 s from both: dropped.
        let es = [est(0.995, 11.0, 0.0), est(1.5, 99.0, 0.0)];
        let r = score_nearest(&tr, &es);
        assert_eq!(r.n_matched, 1);
        assert_relative_eq!(r.metrics.pos_rmse_m, 1.0, epsilon = 1e-12);
        // Interpolation scores both: 0.995 → x 9.95 (1.05 m), 1.5 → 15 (84 m).
        let r = score_trajectory(&tr, &[], &es, &opts(Association::Interpolate)).unwrap();
        assert_eq!(r.n_matched, 2);
        let expected = ((portable::sq(1.05f64) + portable::sq(84.0f64)) / 2.0).sqrt();
        assert_relative_eq!(r.metrics.pos_rmse_m, expected, epsilon = 1e-9);
    }

    #[test]
    fn longer_estimates_match_each_truth_pose() {
        // Truth at 0 and 1 s, estimates every 0.25 s: evo pairs each truth
        // pose with its nearest estimate (0 and 1 s exactly).
        let tr = [truth(0.0, 0.0, 0.0), truth(1.0, 1.0, 0.0)];
        let es: Vec<Estimate> = (0..5).map(|i| est(i as f64 * 0.25, 3.0, 4.0)).collect();
        let r = score_nearest(&tr, &es);
        assert_eq!(r.n_matched, 2);
        // errors (3, 4) = 5 and (2, 4) = √20: rms √((25 + 20)/2)
        assert_relative_eq!(r.metrics.pos_rmse_m, 22.5f64.sqrt(), epsilon = 1e-12);
    }

    #[test]
    fn umeyama_recovers_a_rigid_motion() {
        // q = R(30°)·p + (5, −2), exactly.
        let th = 30f64.to_radians();
        let (s, c) = portable::sin_cos(th);
        let ps = [[0.0, 0.0], [1.0, 0.0], [3.0, 2.0], [-1.0, 4.0]];
        let pairs: Vec<([f64; 2], [f64; 2])> = ps
            .iter()
            .map(|p| (*p, [c * p[0] - s * p[1] + 5.0, s * p[0] + c * p[1] - 2.0]))
            .collect();
        let a = umeyama_se2(&pairs).unwrap();
        assert_relative_eq!(a.theta_rad, th, epsilon = 1e-12);
        assert_relative_eq!(a.t_m[0], 5.0, epsilon = 1e-12);
        assert_relative_eq!(a.t_m[1], -2.0, epsilon = 1e-12);
        // Scored after alignment the error vanishes; headings turn by θ.
        let tr: Vec<TruthSample> = pairs
            .iter()
            .enumerate()
            .map(|(i, (_, q))| truth(i as f64, q[0], q[1]))
            .collect();
        let es: Vec<Estimate> = pairs
            .iter()
            .enumerate()
            .map(|(i, (p, _))| est(i as f64, p[0], p[1]))
            .collect();
        let mut o = opts(Association::Nearest { max_diff_s: 0.01 });
        o.align_se2 = true;
        let r = score_trajectory(&tr, &[], &es, &o).unwrap();
        assert!(r.metrics.pos_rmse_m < 1e-12);
        assert_relative_eq!(r.metrics.heading_rmse_deg, 30.0, epsilon = 1e-9);
        assert!(umeyama_se2(&pairs[..1]).is_none());
    }

    #[test]
    fn fresh_gnss_is_derived_with_the_driver_rule() {
        let tr = [truth(0.0, 0.0, 0.0), truth(1.0, 0.0, 0.0)];
        let es = [est(0.0, 1.0, 0.0), est(0.5, 2.0, 0.0), est(1.0, 3.0, 0.0)];
        let fixes = [
            GnssFix::position(0.0, 0.0, 0.0),
            GnssFix::position(1.0, 0.0, 0.0),
        ];
        let mut o = opts(Association::Interpolate);
        o.derive_fresh_gnss = true;
        let r = score_trajectory(&tr, &fixes, &es, &o).unwrap();
        // Only the 0.5 s estimate is dead reckoning: DR RMSE 2.
        assert_relative_eq!(r.metrics.dr_rmse_m, 2.0, epsilon = 1e-12);
        assert_relative_eq!(r.metrics.gnss_rmse_m, 0.0, epsilon = 1e-12);
    }

    #[test]
    fn unsorted_and_unmatched_estimates_are_errors() {
        let tr = [truth(0.0, 0.0, 0.0), truth(1.0, 0.0, 0.0)];
        let o = opts(Association::Nearest { max_diff_s: 0.01 });
        assert!(matches!(
            score_trajectory(&tr, &[], &[est(0.5, 0.0, 0.0), est(0.2, 0.0, 0.0)], &o),
            Err(ScoreError::EstimatesNotSorted { index: 1, .. })
        ));
        let e = score_trajectory(&tr, &[], &[est(5.0, 0.0, 0.0)], &o).unwrap_err();
        assert!(e.to_string().contains("[0, 1] s"), "{e}");
        let bad = opts(Association::Nearest { max_diff_s: -1.0 });
        assert!(matches!(
            score_trajectory(&tr, &[], &[est(0.0, 0.0, 0.0)], &bad),
            Err(ScoreError::InvalidMaxDiff(_))
        ));
    }
}
