//! Per-run metrics (SPEC §5), accumulated online in constant memory.
//!
//! One [`MetricsAccumulator`] scores one estimator over one run: feed it every
//! estimate paired with the truth at the estimate's time ([`MetricsAccumulator::push`])
//! and every GNSS fix paired with the truth at the fix's time
//! ([`MetricsAccumulator::push_gnss`]); [`MetricsAccumulator::finish`] turns the
//! running sums into a [`Metrics`]. Nothing per sample is kept, so a sweep of
//! 10 000 runs costs no more memory per run than a sweep of 10.
//!
//! Times in [`MetricsConfig`] are relative to the start of the streams (the
//! `t0_s` given to [`MetricsAccumulator::new`]; the simulator starts at
//! t = 0), so the same config scores a real log whose clock is an epoch time.

use vdbench_types::{wrap_angle, CascadeDiagnostics, Estimate, GnssFix, TruthSample};

use crate::coverage::{Coverage, CoverageAccumulator};

/// Which part of a run is scored (SPEC §5 "an optional warm-up time excludes
/// the start"; SPEC §7 steady-state windows).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MetricsConfig {
    /// Samples with `t − t0 < warmup_s` are excluded from every metric except
    /// `vel_ss_ratio` (which has its own window) \[s\]. Default 0.
    pub warmup_s: f64,
    /// The steady-state window `[start, end]` (inclusive, relative to t0) over
    /// which `vel_ss_ratio` = mean(û)/mean(u) is taken \[s\]; `None` makes that
    /// metric NaN. Default `None`.
    pub steady_state_window_s: Option<(f64, f64)>,
}

impl Default for MetricsConfig {
    fn default() -> Self {
        Self::new(0.0, None)
    }
}

impl MetricsConfig {
    /// The configuration with `warmup_s` and `steady_state_window_s`.
    pub const fn new(warmup_s: f64, steady_state_window_s: Option<(f64, f64)>) -> Self {
        Self {
            warmup_s,
            steady_state_window_s,
        }
    }
}

/// A metrics configuration value that cannot be used.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum MetricsError {
    /// A field is out of range; `field` is the dotted path as in a config file.
    #[error("{field} = {value} is invalid: allowed {allowed}")]
    InvalidParameter {
        /// Dotted path of the field, e.g. `metrics.warmup_s`.
        field: String,
        /// The offending value.
        value: f64,
        /// The allowed values, in words.
        allowed: String,
    },
}

impl MetricsConfig {
    /// Checks the ranges: `warmup_s` finite and ≥ 0; the window's ends finite
    /// with `start < end`.
    pub fn validate(&self) -> Result<(), MetricsError> {
        if !(self.warmup_s.is_finite() && self.warmup_s >= 0.0) {
            return Err(MetricsError::InvalidParameter {
                field: "metrics.warmup_s".into(),
                value: self.warmup_s,
                allowed: "a finite number ≥ 0".into(),
            });
        }
        if let Some((start, end)) = self.steady_state_window_s {
            if !start.is_finite() {
                return Err(MetricsError::InvalidParameter {
                    field: "metrics.steady_state_window_s[0]".into(),
                    value: start,
                    allowed: "a finite number".into(),
                });
            }
            if !(end.is_finite() && end > start) {
                return Err(MetricsError::InvalidParameter {
                    field: "metrics.steady_state_window_s[1]".into(),
                    value: end,
                    allowed: format!("a finite number > the window start {start}"),
                });
            }
        }
        Ok(())
    }
}

/// Number of metrics in [`Metrics`].
pub const METRIC_COUNT: usize = 13;

/// The metric names of SPEC §5, in the order of [`Metrics::iter`]; sweep
/// files select metrics by these names.
pub const METRIC_NAMES: [&str; METRIC_COUNT] = [
    "pos_rmse_m",
    "dr_rmse_m",
    "vel_rmse_mps",
    "vel_u_rmse_mps",
    "vel_v_rmse_mps",
    "heading_rmse_deg",
    "yaw_rate_rmse_dps",
    "vel_ss_ratio",
    "pseudo_vel_rmse_mps",
    "nees_pos",
    "nees_vel",
    "gnss_rmse_m",
    "coverage",
];

/// The metrics of one estimator over one run (SPEC §5). A value that could
/// not be computed (no samples, no cascade diagnostics, no window) is NaN.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Metrics {
    /// 2D map position error RMSE \[m\].
    pub pos_rmse_m: f64,
    /// Position error RMSE over iterations without a fresh GNSS fix (dead reckoning) \[m\].
    pub dr_rmse_m: f64,
    /// Body-frame velocity RMSE, sqrt(mean(e_u² + e_v²)) [m/s].
    pub vel_rmse_mps: f64,
    /// Surge error RMSE [m/s].
    pub vel_u_rmse_mps: f64,
    /// Sway error RMSE [m/s].
    pub vel_v_rmse_mps: f64,
    /// Wrapped heading error RMSE [°].
    pub heading_rmse_deg: f64,
    /// Yaw-rate error RMSE [°/s].
    pub yaw_rate_rmse_dps: f64,
    /// mean(û)/mean(u) over the steady-state window (what β compensates).
    pub vel_ss_ratio: f64,
    /// RMSE of the cascade's velocity pseudo-measurement z_v against the true (u, v) [m/s].
    pub pseudo_vel_rmse_mps: f64,
    /// Mean position NEES e_pᵀ P_pos⁻¹ e_p (2 dof: ideal 2).
    pub nees_pos: f64,
    /// Mean body-velocity NEES (2 dof: ideal 2).
    pub nees_vel: f64,
    /// Raw GNSS position error RMSE, for reference \[m\].
    pub gnss_rmse_m: f64,
    /// Share of the scored span with estimates, 0…1 ([`crate::coverage`]):
    /// the other metrics are over this share only.
    pub coverage: f64,
}

impl Metrics {
    /// All metrics NaN.
    pub fn nan() -> Self {
        Self::from_values([f64::NAN; METRIC_COUNT])
    }

    /// The values in [`METRIC_NAMES`] order.
    pub fn values(&self) -> [f64; METRIC_COUNT] {
        [
            self.pos_rmse_m,
            self.dr_rmse_m,
            self.vel_rmse_mps,
            self.vel_u_rmse_mps,
            self.vel_v_rmse_mps,
            self.heading_rmse_deg,
            self.yaw_rate_rmse_dps,
            self.vel_ss_ratio,
            self.pseudo_vel_rmse_mps,
            self.nees_pos,
            self.nees_vel,
            self.gnss_rmse_m,
            self.coverage,
        ]
    }

    /// Builds metrics from values in [`METRIC_NAMES`] order.
    pub fn from_values(v: [f64; METRIC_COUNT]) -> Self {
        Self {
            pos_rmse_m: v[0],
            dr_rmse_m: v[1],
            vel_rmse_mps: v[2],
            vel_u_rmse_mps: v[3],
            vel_v_rmse_mps: v[4],
            heading_rmse_deg: v[5],
            yaw_rate_rmse_dps: v[6],
            vel_ss_ratio: v[7],
            pseudo_vel_rmse_mps: v[8],
            nees_pos: v[9],
            nees_vel: v[10],
            gnss_rmse_m: v[11],
            coverage: v[12],
        }
    }

    /// `(name, value)` pairs in [`METRIC_NAMES`] order.
    pub fn iter(&self) -> impl Iterator<Item = (&'static str, f64)> {
        METRIC_NAMES.into_iter().zip(self.values())
    }

    /// The value of the metric called `name`, `None` for an unknown name.
    pub fn get(&self, name: &str) -> Option<f64> {
        metric_index(name).map(|i| self.values()[i])
    }
}

/// The position of `name` in [`METRIC_NAMES`], `None` for an unknown name.
pub fn metric_index(name: &str) -> Option<usize> {
    METRIC_NAMES.iter().position(|&n| n == name)
}

impl serde::Serialize for Metrics {
    /// A map `name → value` in [`METRIC_NAMES`] order; non-finite values
    /// serialise as `null` (JSON has no NaN).
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeMap;
        let mut map = serializer.serialize_map(Some(METRIC_COUNT))?;
        for (name, value) in self.iter() {
            map.serialize_entry(name, &value.is_finite().then_some(value))?;
        }
        map.end()
    }
}

/// The metrics of one run: every estimator's, plus the raw GNSS error.
#[derive(Debug, Clone, PartialEq)]
pub struct RunResult {
    /// Raw GNSS position error RMSE of the run \[m\] (the same for every estimator).
    pub gnss_rmse_m: f64,
    /// `(estimator name, metrics)` in the order the estimators were given.
    pub per_estimator: Vec<(String, Metrics)>,
    /// Estimators whose run failed ([`vdbench_estimator::Estimator::take_failure`]),
    /// in spec order; only a `--keep-going` sweep records them
    /// ([`crate::pipeline::run_once_keep_going`]): their metrics are all NaN
    /// and the tables count them in `n_failed` (issue 13).
    pub failures: Vec<RunFailure>,
}

/// One estimator's failed run, kept by a `--keep-going` sweep.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RunFailure {
    /// Output name of the estimator (as in [`RunResult::per_estimator`]).
    pub estimator: String,
    /// The estimator's own message (for an external process: its seed,
    /// the stdout line and the tail of its stderr).
    pub message: String,
}

impl RunResult {
    /// Whether the estimator called `name` failed in this run.
    pub fn failed(&self, name: &str) -> bool {
        self.failures.iter().any(|f| f.estimator == name)
    }
}

/// A running mean of squares (or of plain values): a sum and a count.
#[derive(Debug, Clone, Copy, Default)]
struct Mean {
    sum: f64,
    n: u64,
}

impl Mean {
    fn add(&mut self, x: f64) {
        self.sum += x;
        self.n += 1;
    }
    /// The mean, NaN without samples.
    fn mean(&self) -> f64 {
        if self.n == 0 {
            f64::NAN
        } else {
            self.sum / self.n as f64
        }
    }
    fn rms(&self) -> f64 {
        self.mean().sqrt()
    }
}

/// e ᵀ P⁻¹ e for a 2×2 covariance; `None` when P is not positive definite or
/// not finite (an estimator without that covariance reports NaN).
fn nees2(e: [f64; 2], p: [[f64; 2]; 2]) -> Option<f64> {
    let [[a, b], [c, d]] = p;
    let det = a * d - b * c;
    if !(a > 0.0 && d > 0.0 && det > 0.0 && det.is_finite()) {
        return None;
    }
    // Inverse of [[a, b], [c, d]] = [[d, −b], [−c, a]] / det.
    Some((d * e[0] * e[0] - (b + c) * e[0] * e[1] + a * e[1] * e[1]) / det)
}

/// Online accumulator of [`Metrics`] for one estimator over one run: running
/// sums only (constant memory).
#[derive(Debug, Clone)]
pub struct MetricsAccumulator {
    cfg: MetricsConfig,
    t0_s: f64,
    pos: Mean,
    dr: Mean,
    vel_u: Mean,
    vel_v: Mean,
    heading: Mean,
    yaw_rate: Mean,
    ss_u_hat: Mean,
    ss_u: Mean,
    pseudo: Mean,
    nees_pos: Mean,
    nees_vel: Mean,
    gnss: Mean,
    /// Scored samples with a finite heading, velocity and yaw rate.
    given: [u64; 3],
    coverage: CoverageAccumulator,
    n_grid: u64,
    span_end_s: Option<f64>,
}

impl MetricsAccumulator {
    /// A fresh accumulator; `t0_s` is the start of the streams, the origin of
    /// the config's warm-up and window times.
    pub fn new(cfg: MetricsConfig, t0_s: f64) -> Self {
        Self {
            cfg,
            t0_s,
            pos: Mean::default(),
            dr: Mean::default(),
            vel_u: Mean::default(),
            vel_v: Mean::default(),
            heading: Mean::default(),
            yaw_rate: Mean::default(),
            ss_u_hat: Mean::default(),
            ss_u: Mean::default(),
            pseudo: Mean::default(),
            nees_pos: Mean::default(),
            nees_vel: Mean::default(),
            gnss: Mean::default(),
            given: [0; 3],
            coverage: CoverageAccumulator::new(t0_s + cfg.warmup_s),
            n_grid: 0,
            span_end_s: None,
        }
    }

    /// One IMU sample at `t_s` (time order), and whether the estimator gave
    /// an estimate for it: the grid of `coverage` ([`crate::coverage`]).
    pub fn sample(&mut self, t_s: f64, estimated: bool) {
        self.coverage.sample(t_s, estimated);
        self.n_grid += 1;
    }

    /// The end of the scored span (the truth's last time) for `coverage`;
    /// without it the span ends at the last sample.
    pub fn end_span(&mut self, t_s: f64) {
        self.span_end_s = Some(t_s);
    }

    /// The coverage with its gaps; `None` without a sample grid.
    pub fn coverage(&self) -> Option<Coverage> {
        if self.n_grid == 0 {
            return None;
        }
        let end = self
            .span_end_s
            .or(self.coverage.last_t_s())
            .unwrap_or(f64::NAN);
        Some(self.coverage.finish(end))
    }

    /// The metrics that are NaN because the estimator never gave their
    /// input (a left-out column: heading, velocity, yaw rate, a covariance,
    /// pseudo-measurements), not because a value went non-finite: `null` in
    /// metrics.json, and no failure (docs/PROTOCOL.md).
    pub fn not_estimated(&self) -> Vec<&'static str> {
        let [psi, vel, r] = self.given;
        let mut out = Vec::new();
        if vel == 0 {
            out.extend([
                "vel_rmse_mps",
                "vel_u_rmse_mps",
                "vel_v_rmse_mps",
                "vel_ss_ratio",
            ]);
        }
        if psi == 0 {
            out.push("heading_rmse_deg");
        }
        if r == 0 {
            out.push("yaw_rate_rmse_dps");
        }
        if self.pseudo.n == 0 {
            out.push("pseudo_vel_rmse_mps");
        }
        if self.nees_pos.n == 0 {
            out.push("nees_pos");
        }
        if self.nees_vel.n == 0 {
            out.push("nees_vel");
        }
        out
    }

    /// Scores one estimate against the truth at the estimate's time.
    ///
    /// A NaN in a scored quantity propagates into its metric (a diverged
    /// estimator must not look good); NaN covariances only drop that sample
    /// from the NEES mean. Without diagnostics the sample is not in
    /// `pseudo_vel_rmse_mps` ([`MetricsAccumulator::push_diagnosed`]).
    pub fn push(&mut self, est: &Estimate, truth: &TruthSample) {
        self.push_diagnosed(est, None, truth);
    }

    /// [`MetricsAccumulator::push`] with the estimate's cascade diagnostics,
    /// whose z_v scores `pseudo_vel_rmse_mps` (absent or non-finite: the
    /// sample is dropped from it).
    pub fn push_diagnosed(
        &mut self,
        est: &Estimate,
        diag: Option<&CascadeDiagnostics>,
        truth: &TruthSample,
    ) {
        let t_rel = est.t_s - self.t0_s;
        if let Some((start, end)) = self.cfg.steady_state_window_s {
            if start <= t_rel && t_rel <= end {
                self.ss_u_hat.add(est.u_mps);
                self.ss_u.add(truth.u_mps);
            }
        }
        if t_rel < self.cfg.warmup_s {
            return;
        }
        for (n, v) in self
            .given
            .iter_mut()
            .zip([est.psi_rad, est.u_mps + est.v_mps, est.r_radps])
        {
            *n += u64::from(v.is_finite());
        }
        let e_p = [est.x_m - truth.x_m, est.y_m - truth.y_m];
        let e_p2 = e_p[0] * e_p[0] + e_p[1] * e_p[1];
        self.pos.add(e_p2);
        if !est.fresh_gnss {
            self.dr.add(e_p2);
        }
        let e_v = [est.u_mps - truth.u_mps, est.v_mps - truth.v_mps];
        self.vel_u.add(e_v[0] * e_v[0]);
        self.vel_v.add(e_v[1] * e_v[1]);
        // SPEC §1: every heading difference is wrapped.
        let e_psi_deg = wrap_angle(est.psi_rad - truth.psi_rad).to_degrees();
        self.heading.add(e_psi_deg * e_psi_deg);
        let e_r_dps = (est.r_radps - truth.r_radps).to_degrees();
        self.yaw_rate.add(e_r_dps * e_r_dps);
        if let Some(diag) = diag {
            let [zu, zv] = diag.z_v_mps;
            if zu.is_finite() && zv.is_finite() {
                let (du, dv) = (zu - truth.u_mps, zv - truth.v_mps);
                self.pseudo.add(du * du + dv * dv);
            }
        }
        if let Some(q) = nees2(e_p, est.pos_cov) {
            self.nees_pos.add(q);
        }
        // Without a velocity (a left-out column) there is no velocity NEES.
        if let Some(q) =
            nees2(e_v, est.vel_cov).filter(|_| est.u_mps.is_finite() && est.v_mps.is_finite())
        {
            self.nees_vel.add(q);
        }
    }

    /// Scores one raw GNSS fix against the truth at the fix's time.
    pub fn push_gnss(&mut self, fix: &GnssFix, truth: &TruthSample) {
        if fix.t_s - self.t0_s < self.cfg.warmup_s {
            return;
        }
        let (dx, dy) = (fix.x_m - truth.x_m, fix.y_m - truth.y_m);
        self.gnss.add(dx * dx + dy * dy);
    }

    /// The metrics of everything pushed so far.
    pub fn finish(&self) -> Metrics {
        let vel = if self.vel_u.n == 0 {
            f64::NAN
        } else {
            ((self.vel_u.sum + self.vel_v.sum) / self.vel_u.n as f64).sqrt()
        };
        Metrics {
            pos_rmse_m: self.pos.rms(),
            dr_rmse_m: self.dr.rms(),
            vel_rmse_mps: vel,
            vel_u_rmse_mps: self.vel_u.rms(),
            vel_v_rmse_mps: self.vel_v.rms(),
            heading_rmse_deg: self.heading.rms(),
            yaw_rate_rmse_dps: self.yaw_rate.rms(),
            vel_ss_ratio: self.ss_u_hat.mean() / self.ss_u.mean(),
            pseudo_vel_rmse_mps: self.pseudo.rms(),
            nees_pos: self.nees_pos.mean(),
            nees_vel: self.nees_vel.mean(),
            gnss_rmse_m: self.gnss.rms(),
            coverage: self.coverage().map_or(f64::NAN, |c| c.share),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn est(t_s: f64) -> Estimate {
        let mut e = Estimate::nan(t_s);
        e.x_m = 0.0;
        e.y_m = 0.0;
        e.psi_rad = 0.0;
        e.u_mps = 0.0;
        e.v_mps = 0.0;
        e.r_radps = 0.0;
        e
    }

    fn truth(t_s: f64) -> TruthSample {
        TruthSample {
            t_s,
            ..TruthSample::default()
        }
    }

    #[test]
    fn names_match_iter_and_get() {
        let m = Metrics::from_values(std::array::from_fn(|i| i as f64));
        for (i, (name, v)) in m.iter().enumerate() {
            assert_eq!(name, METRIC_NAMES[i]);
            assert_eq!(v, i as f64);
            assert_eq!(m.get(name), Some(i as f64));
        }
        assert_eq!(m.get("nope"), None);
        assert_eq!(m.nees_pos, 9.0);
    }

    #[test]
    fn position_and_dead_reckoning_rmse() {
        // Errors (3, 4) → 25 with a fresh fix, (1, 0) → 1 without.
        let mut acc = MetricsAccumulator::new(MetricsConfig::default(), 0.0);
        let mut a = est(0.0);
        a.x_m = 3.0;
        a.y_m = 4.0;
        a.fresh_gnss = true;
        acc.push(&a, &truth(0.0));
        let mut b = est(0.05);
        b.x_m = 11.0;
        let mut tb = truth(0.05);
        tb.x_m = 10.0;
        acc.push(&b, &tb);
        let m = acc.finish();
        assert_relative_eq!(m.pos_rmse_m, 13f64.sqrt(), epsilon = 1e-15);
        assert_relative_eq!(m.dr_rmse_m, 1.0, epsilon = 1e-15);
    }

    #[test]
    fn velocity_rmse_combined_and_per_axis() {
        // e = (1, 2) and (3, 0): u: sqrt((1+9)/2) = sqrt5; v: sqrt(4/2) = sqrt2;
        // combined sqrt((1+4+9+0)/2) = sqrt7.
        let mut acc = MetricsAccumulator::new(MetricsConfig::default(), 0.0);
        let mut a = est(0.0);
        a.u_mps = 1.0;
        a.v_mps = 2.0;
        acc.push(&a, &truth(0.0));
        let mut b = est(0.05);
        b.u_mps = 5.0;
        let mut tb = truth(0.05);
        tb.u_mps = 2.0;
        acc.push(&b, &tb);
        let m = acc.finish();
        assert_relative_eq!(m.vel_u_rmse_mps, 5f64.sqrt(), epsilon = 1e-15);
        assert_relative_eq!(m.vel_v_rmse_mps, 2f64.sqrt(), epsilon = 1e-15);
        assert_relative_eq!(m.vel_rmse_mps, 7f64.sqrt(), epsilon = 1e-15);
    }

    #[test]
    fn heading_error_is_wrapped_and_in_degrees() {
        // ψ̂ = 179°, ψ = −179°: the error is −2°, not 358°. Second sample: 4°.
        let mut acc = MetricsAccumulator::new(MetricsConfig::default(), 0.0);
        let mut a = est(0.0);
        a.psi_rad = 179f64.to_radians();
        let mut ta = truth(0.0);
        ta.psi_rad = (-179f64).to_radians();
        acc.push(&a, &ta);
        let mut b = est(0.05);
        b.psi_rad = 4f64.to_radians();
        acc.push(&b, &truth(0.05));
        // sqrt((4 + 16) / 2) = sqrt(10)
        assert_relative_eq!(acc.finish().heading_rmse_deg, 10f64.sqrt(), epsilon = 1e-9);
    }

    #[test]
    fn yaw_rate_rmse_in_degrees_per_second() {
        let mut acc = MetricsAccumulator::new(MetricsConfig::default(), 0.0);
        let mut a = est(0.0);
        a.r_radps = 0.1;
        let mut ta = truth(0.0);
        ta.r_radps = 0.1 + 3f64.to_radians();
        acc.push(&a, &ta);
        assert_relative_eq!(acc.finish().yaw_rate_rmse_dps, 3.0, epsilon = 1e-12);
    }

    #[test]
    fn steady_state_ratio_uses_only_the_window() {
        // Window [1, 2]: samples at 1.0 (û 1.5, u 2) and 2.0 (û 1.7, u 2);
        // 0.5 and 2.5 fall outside. Ratio = 1.6 / 2 = 0.8.
        let mut acc = MetricsAccumulator::new(MetricsConfig::new(0.0, Some((1.0, 2.0))), 0.0);
        for (t, u_hat, u) in [
            (0.5, 9.0, 1.0),
            (1.0, 1.5, 2.0),
            (2.0, 1.7, 2.0),
            (2.5, 9.0, 1.0),
        ] {
            let mut e = est(t);
            e.u_mps = u_hat;
            let mut tr = truth(t);
            tr.u_mps = u;
            acc.push(&e, &tr);
        }
        assert_relative_eq!(acc.finish().vel_ss_ratio, 0.8, epsilon = 1e-15);
        // No window → NaN.
        let mut acc = MetricsAccumulator::new(MetricsConfig::default(), 0.0);
        acc.push(&est(1.0), &truth(1.0));
        assert!(acc.finish().vel_ss_ratio.is_nan());
    }

    #[test]
    fn window_and_warmup_are_relative_to_t0() {
        let cfg = MetricsConfig::new(1.0, Some((0.0, 0.5)));
        let mut acc = MetricsAccumulator::new(cfg, 1000.0);
        let mut a = est(1000.2); // in the window, inside the warm-up
        a.u_mps = 1.0;
        a.x_m = 100.0;
        let mut ta = truth(1000.2);
        ta.u_mps = 2.0;
        acc.push(&a, &ta);
        let mut b = est(1001.5); // scored, outside the window
        b.x_m = 2.0;
        acc.push(&b, &truth(1001.5));
        let m = acc.finish();
        assert_relative_eq!(m.vel_ss_ratio, 0.5, epsilon = 1e-15);
        assert_relative_eq!(m.pos_rmse_m, 2.0, epsilon = 1e-15);
    }

    #[test]
    fn pseudo_velocity_only_with_finite_diagnostics() {
        // Only z_v is scored: the other diagnostics stay NaN.
        let diag = |z_v_mps: [f64; 2]| CascadeDiagnostics {
            z_v_mps,
            ..CascadeDiagnostics::nan()
        };
        let mut acc = MetricsAccumulator::new(MetricsConfig::default(), 0.0);
        acc.push(&est(0.0), &truth(0.0)); // no diagnostics: skipped
        assert!(acc.finish().pseudo_vel_rmse_mps.is_nan());
        let nan = diag([f64::NAN, f64::NAN]); // before n+1 fixes: skipped
        acc.push_diagnosed(&est(0.05), Some(&nan), &truth(0.05));
        let mut tb = truth(0.1);
        tb.u_mps = 2.0;
        tb.v_mps = 0.5;
        let b = diag([2.5, 0.5]); // vs (2, 0.5): error 0.5
        acc.push_diagnosed(&est(0.1), Some(&b), &tb);
        let c = diag([0.0, 1.5]); // vs (0, 0): error 1.5
        acc.push_diagnosed(&est(0.15), Some(&c), &truth(0.15));
        // sqrt((0.25 + 2.25) / 2) = sqrt(1.25)
        assert_relative_eq!(
            acc.finish().pseudo_vel_rmse_mps,
            1.25f64.sqrt(),
            epsilon = 1e-15
        );
    }

    #[test]
    fn nees_by_hand() {
        // P_pos = diag(4, 1), e = (2, 1): 4/4 + 1/1 = 2.
        // P_pos = [[2, 1], [1, 2]] (inverse [[2, −1], [−1, 2]]/3), e = (1, 1): (2 − 2 + 2)/3 = 2/3.
        // Mean = (2 + 2/3)/2 = 4/3.
        // P_vel = diag(0.25, 1), e = (0.5, 0): 1. A NaN covariance is skipped.
        let mut acc = MetricsAccumulator::new(MetricsConfig::default(), 0.0);
        let mut a = est(0.0);
        a.x_m = 2.0;
        a.y_m = 1.0;
        a.pos_cov = [[4.0, 0.0], [0.0, 1.0]];
        a.u_mps = 0.5;
        a.vel_cov = [[0.25, 0.0], [0.0, 1.0]];
        acc.push(&a, &truth(0.0));
        let mut b = est(0.05);
        b.x_m = 1.0;
        b.y_m = 1.0;
        b.pos_cov = [[2.0, 1.0], [1.0, 2.0]];
        acc.push(&b, &truth(0.05)); // vel_cov NaN: skipped for nees_vel
        let mut c = est(0.1);
        c.pos_cov = [[1.0, 2.0], [2.0, 1.0]]; // not positive definite: skipped
        acc.push(&c, &truth(0.1));
        let m = acc.finish();
        assert_relative_eq!(m.nees_pos, 4.0 / 3.0, epsilon = 1e-15);
        assert_relative_eq!(m.nees_vel, 1.0, epsilon = 1e-15);
    }

    #[test]
    fn gnss_rmse_and_warmup() {
        let mut acc = MetricsAccumulator::new(MetricsConfig::new(1.0, None), 0.0);
        let fix = |t_s, x_m, y_m| GnssFix {
            t_s,
            x_m,
            y_m,
            vel_enu_mps: None,
            sigma_m: None,
        };
        acc.push_gnss(&fix(0.0, 100.0, 0.0), &truth(0.0)); // warm-up: excluded
        acc.push_gnss(&fix(1.0, 3.0, 4.0), &truth(1.0)); // 25
        acc.push_gnss(&fix(2.0, 1.0, 0.0), &truth(2.0)); // 1
        assert_relative_eq!(acc.finish().gnss_rmse_m, 13f64.sqrt(), epsilon = 1e-15);
    }

    #[test]
    fn nan_estimate_propagates_and_empty_is_nan() {
        let acc = MetricsAccumulator::new(MetricsConfig::default(), 0.0);
        assert!(acc.finish().values().iter().all(|v| v.is_nan()));
        let mut acc = MetricsAccumulator::new(MetricsConfig::default(), 0.0);
        acc.push(&Estimate::nan(0.0), &truth(0.0));
        let m = acc.finish();
        assert!(m.pos_rmse_m.is_nan() && m.vel_rmse_mps.is_nan());
    }

    #[test]
    fn validate_rejects_bad_values() {
        let bad = MetricsConfig {
            warmup_s: -1.0,
            steady_state_window_s: None,
        };
        assert!(matches!(
            bad.validate(),
            Err(MetricsError::InvalidParameter { ref field, value, .. })
                if field == "metrics.warmup_s" && value == -1.0
        ));
        let bad = MetricsConfig {
            warmup_s: 0.0,
            steady_state_window_s: Some((5.0, 5.0)),
        };
        assert!(bad.validate().is_err());
        assert!(MetricsConfig::default().validate().is_ok());
    }

    #[test]
    fn serialises_nan_as_null() {
        let mut m = Metrics::nan();
        m.pos_rmse_m = 1.5;
        let json = serde_json::to_string(&m).unwrap_or_default();
        assert!(
            json.starts_with("{\"pos_rmse_m\":1.5,\"dr_rmse_m\":null"),
            "{json}"
        );
    }
}
