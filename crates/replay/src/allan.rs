//! IMU noise from data: the overlapping Allan deviation of each IMU axis and
//! the noise parameters read off it (issue 22, item 6; `vdbench allan`).
//!
//! For rate samples y₀ … y_{N−1} at interval τ₀ (specific force [m/s²] or
//! angular rate [rad/s]) and a cluster of m samples (τ = m·τ₀), with ȳ_k the
//! mean of y_k … y_{k+m−1},
//!
//! ```text
//! σ²(τ) = 1 / (2 (N − 2m + 1)) · Σ_{k=0}^{N−2m} (ȳ_{k+m} − ȳ_k)²
//! ```
//!
//! (IEEE Std 952 / 1293; the second difference of the integral θ_k = τ₀ Σ_{i<k} y_i
//! over τ², which is how it is computed: one cumulative sum, then O(N) per τ).
//! Samples are taken as uniform at the median interval τ₀; nothing is
//! resampled, and windows with gaps over [`AllanOptions::max_gap_factor`] × τ₀
//! are refused ([`check_sampling`]).
//!
//! Read off each curve ([`fit_axis`]), in the rate's units:
//!
//! * white noise N (ARW for a gyro [rad/s/√Hz], VRW for an accelerometer
//!   [m/s²/√Hz]): the line σ = N/√τ fitted (in log-log, slope fixed at −½)
//!   on the longest run of τ where the local slope is within
//!   [`AllanOptions::slope_tolerance`] of −½ (at least three points, up to
//!   the curve's minimum) — N is that line at τ = 1 s;
//! * bias instability B = min σ / 0.664 (the flicker floor
//!   σ = √(2 ln 2 / π) · B), with the τ of the minimum;
//! * rate random walk K ([rad/s²/√Hz], [m/s³/√Hz]): the line σ = K·√(τ/3)
//!   fitted on the longest run after the minimum where the local slope of
//!   the curve less the fitted white noise, √(σ² − N²/τ), is near +½.
//!
//! Both lines are weighted means in log-log with weights 1/τ (the
//! degrees of freedom of an Allan estimate fall about as 1/τ).
//!
//! Where no such run exists the fit is an [`FitKind::UpperBound`]: the line
//! of that slope that touches the curve from below (every noise adds
//! variance, so the true line cannot lie above a point of the curve) —
//! "not reached within the window".
//!
//! [`format_kalibr_yaml`] and [`read_kalibr_yaml`] write and read the four
//! Kalibr keys (`accelerometer_noise_density`, `accelerometer_random_walk`,
//! `gyroscope_noise_density`, `gyroscope_random_walk`) plus `update_rate`.

use std::path::PathBuf;

use vdbench_types::portable;

use crate::frontend::StaticDetect;
use crate::records::RawImuSample;

/// The six axes, in the order of [`AllanReport::axes`]: accelerometer x, y,
/// z, then gyro x, y, z (sensor axes).
pub const AXIS_NAMES: [&str; 6] = ["ax", "ay", "az", "gx", "gy", "gz"];

/// σ_min = 0.664 · B for flicker (bias-instability) noise: √(2 ln 2 / π).
pub const BIAS_INSTABILITY_FACTOR: f64 = 0.664;

/// Fewest samples [`analyse`] accepts: enough for cluster sizes 1, 2 and 3.
pub const MIN_SAMPLES: usize = 27;

/// Why the Allan deviation could not be computed or a noise file read.
#[non_exhaustive]
#[derive(Debug, thiserror::Error)]
pub enum AllanError {
    /// Fewer samples than [`MIN_SAMPLES`].
    #[error("{n} IMU samples in the window; the Allan deviation needs at least {min}")]
    TooFewSamples {
        /// Samples given.
        n: usize,
        /// Samples needed.
        min: usize,
    },
    /// A time that does not increase (repeats must be dropped first).
    #[error("sample {index} at t = {t_s} s does not come after the previous one")]
    NonIncreasingTime {
        /// 0-based sample index in the window.
        index: usize,
        /// Its time \[s\].
        t_s: f64,
    },
    /// A gap longer than the allowed multiple of the median interval.
    #[error(
        "gap of {gap_s:.4} s after t = {t_s:.3} s is {:.1}× the median interval {median_s:.4} s \
         (at most {max_factor}× allowed: pick a window without it with --start/--end)",
        gap_s / median_s
    )]
    Gap {
        /// Time of the sample before the gap \[s\].
        t_s: f64,
        /// The gap \[s\].
        gap_s: f64,
        /// The median interval τ₀ \[s\].
        median_s: f64,
        /// The largest allowed gap / τ₀.
        max_factor: f64,
    },
    /// No axis has finite values in every sample.
    #[error("no IMU axis has a finite value in every sample of the window")]
    NoAxis,
    /// An invalid option (names the field).
    #[error("{field} = {value}: must be {allowed}")]
    InvalidOption {
        /// The option.
        field: &'static str,
        /// Its value.
        value: f64,
        /// What is allowed.
        allowed: &'static str,
    },
    /// A noise file could not be read.
    #[error("{}: cannot read: {source}", file.display())]
    Io {
        /// The file.
        file: PathBuf,
        /// The operating-system error.
        source: std::io::Error,
    },
    /// A line of a noise file is malformed.
    #[error("{}:{line}: `{key}`: {detail}", file.display())]
    YamlValue {
        /// The file.
        file: PathBuf,
        /// 1-based line.
        line: usize,
        /// The key.
        key: String,
        /// What is wrong.
        detail: String,
    },
    /// A required key is absent from a noise file.
    #[error("{}: missing key `{key}`", file.display())]
    YamlMissingKey {
        /// The file.
        file: PathBuf,
        /// The key.
        key: &'static str,
    },
}

// ------------------------------------------------------------- options ----

/// How [`analyse`] works. `Default` is what `vdbench allan` uses.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AllanOptions {
    /// Cluster sizes per decade of τ. Default 10.
    pub per_decade: usize,
    /// Largest cluster size as a fraction of the sample count (fewer
    /// clusters make the estimate noisy). Default 1/9.
    pub max_cluster_fraction: f64,
    /// Largest allowed interval / median interval. Default 5.
    pub max_gap_factor: f64,
    /// How far the local log-log slope may be from −½ (white noise) or +½
    /// (rate random walk) for a τ to join the fit. Default 0.15.
    pub slope_tolerance: f64,
}

impl Default for AllanOptions {
    fn default() -> Self {
        Self {
            per_decade: 10,
            max_cluster_fraction: 1.0 / 9.0,
            max_gap_factor: 5.0,
            slope_tolerance: 0.15,
        }
    }
}

impl AllanOptions {
    /// Refuses values that cannot work (names the field).
    pub fn validate(&self) -> Result<(), AllanError> {
        let bad = |field, value, allowed| {
            Err(AllanError::InvalidOption {
                field,
                value,
                allowed,
            })
        };
        if !(1..=1000).contains(&self.per_decade) {
            return bad("per_decade", self.per_decade as f64, "in 1..=1000");
        }
        if !(self.max_cluster_fraction > 0.0 && self.max_cluster_fraction <= 0.5) {
            return bad(
                "max_cluster_fraction",
                self.max_cluster_fraction,
                "in (0, 0.5]",
            );
        }
        if !(self.max_gap_factor >= 1.0 && self.max_gap_factor.is_finite()) {
            return bad("max_gap_factor", self.max_gap_factor, "finite and ≥ 1");
        }
        if !(self.slope_tolerance > 0.0 && self.slope_tolerance < 0.5) {
            return bad("slope_tolerance", self.slope_tolerance, "in (0, 0.5)");
        }
        Ok(())
    }
}

// ------------------------------------------------------------ sampling ----

/// The sample times of a window, as [`check_sampling`] found them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sampling {
    /// Samples.
    pub n_samples: usize,
    /// The median interval, used as τ₀ \[s\].
    pub tau0_s: f64,
    /// Mean interval \[s\] (last − first over N − 1).
    pub mean_interval_s: f64,
    /// Largest interval \[s\].
    pub max_interval_s: f64,
    /// Time of the sample before the largest interval \[s\].
    pub max_interval_at_s: f64,
    /// First sample time \[s\].
    pub t_first_s: f64,
    /// Last sample time \[s\].
    pub t_last_s: f64,
}

/// Checks that `t_s` increases and is close to uniform: every interval at
/// most `max_gap_factor` × the median interval τ₀.
pub fn check_sampling(t_s: &[f64], max_gap_factor: f64) -> Result<Sampling, AllanError> {
    if t_s.len() < 2 {
        return Err(AllanError::TooFewSamples {
            n: t_s.len(),
            min: MIN_SAMPLES,
        });
    }
    let mut dt = Vec::with_capacity(t_s.len() - 1);
    let (mut max_dt, mut max_at) = (0.0_f64, t_s[0]);
    for (i, w) in t_s.windows(2).enumerate() {
        let d = w[1] - w[0];
        if !(d > 0.0 && d.is_finite()) {
            return Err(AllanError::NonIncreasingTime {
                index: i + 1,
                t_s: w[1],
            });
        }
        if d > max_dt {
            (max_dt, max_at) = (d, w[0]);
        }
        dt.push(d);
    }
    dt.sort_by(f64::total_cmp);
    let tau0_s = dt[dt.len() / 2];
    if max_dt > max_gap_factor * tau0_s {
        return Err(AllanError::Gap {
            t_s: max_at,
            gap_s: max_dt,
            median_s: tau0_s,
            max_factor: max_gap_factor,
        });
    }
    let (first, last) = (t_s[0], t_s[t_s.len() - 1]);
    Ok(Sampling {
        n_samples: t_s.len(),
        tau0_s,
        mean_interval_s: (last - first) / (t_s.len() - 1) as f64,
        max_interval_s: max_dt,
        max_interval_at_s: max_at,
        t_first_s: first,
        t_last_s: last,
    })
}

// ------------------------------------------------------ Allan variance ----

/// Log-spaced cluster sizes 1 ≤ m ≤ max(1, ⌊fraction · n⌋), about
/// `per_decade` per decade (rounded, duplicates removed), also never more
/// than n / 2 so every σ has at least one term.
pub fn cluster_sizes(n: usize, per_decade: usize, max_fraction: f64) -> Vec<usize> {
    let by_fraction = (max_fraction * n as f64).floor() as usize;
    let m_max = by_fraction.max(1).min(n / 2);
    let mut out: Vec<usize> = Vec::new();
    let per_decade = per_decade.max(1);
    for j in 0.. {
        let m = portable::powf(10.0, j as f64 / per_decade as f64).round() as usize;
        if m > m_max {
            break;
        }
        if out.last() != Some(&m) {
            out.push(m);
        }
    }
    out
}

/// The overlapping Allan deviation of the rate series `rate` for each
/// cluster size in `ms`, in the rate's units (τ = m·τ₀; τ₀ cancels). NaN
/// where m is 0 or the series is shorter than 2m (no term), or holds a
/// non-finite value.
pub fn overlapping_adev(rate: &[f64], ms: &[usize]) -> Vec<f64> {
    let n = rate.len();
    if n == 0 || rate.iter().any(|v| !v.is_finite()) {
        return vec![f64::NAN; ms.len()];
    }
    // The mean changes no difference; removing it keeps the cumulative sum
    // small, so the second differences lose no digits.
    let mean = rate.iter().sum::<f64>() / n as f64;
    let mut cum = Vec::with_capacity(n + 1);
    let mut s = 0.0;
    cum.push(0.0);
    for v in rate {
        s += v - mean;
        cum.push(s);
    }
    ms.iter()
        .map(|&m| {
            if m == 0 || n < 2 * m {
                return f64::NAN;
            }
            let terms = n - 2 * m + 1;
            let sum: f64 = (0..terms)
                .map(|k| portable::sq(cum[k + 2 * m] - 2.0 * cum[k + m] + cum[k]))
                .sum();
            (sum / (2.0 * portable::sq(m as f64) * terms as f64)).sqrt()
        })
        .collect()
}

// ----------------------------------------------------------------- fits ----

/// How a [`SlopeFit`] was obtained.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FitKind {
    /// A run of τ with the local slope near the line's was found; the value
    /// is the least-squares line of that slope through it (log-log).
    Fitted,
    /// No such run: the value is the line of that slope touching the curve
    /// from below — an upper bound ("not reached within the window").
    UpperBound,
}

/// A line of fixed log-log slope through an Allan curve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SlopeFit {
    /// N (slope −½: σ = N/√τ) or K (slope +½: σ = K·√(τ/3)), in the rate's
    /// units per √Hz (white) or per √Hz per s (random walk).
    pub value: f64,
    /// Fitted or bound.
    pub kind: FitKind,
    /// Shortest τ the fit used \[s\] (for a bound: the touching point).
    pub tau_min_s: f64,
    /// Longest τ the fit used \[s\].
    pub tau_max_s: f64,
    /// Points used.
    pub n_points: usize,
}

/// The minimum of an Allan curve, read as bias instability.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BiasInstability {
    /// B = σ_min / 0.664, in the rate's units.
    pub value: f64,
    /// σ_min, in the rate's units.
    pub sigma_min: f64,
    /// τ of the minimum \[s\].
    pub tau_s: f64,
    /// The minimum is the last τ of the curve (still falling: B is an upper
    /// bound, the floor was not reached within the window).
    pub at_end: bool,
}

/// The noise parameters of one axis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AxisNoise {
    /// White noise density N (ARW / VRW).
    pub white: SlopeFit,
    /// Bias instability B.
    pub bias_instability: BiasInstability,
    /// Rate random walk K.
    pub rate_random_walk: SlopeFit,
}

/// Least-squares slope of log σ against log τ over points `lo..=hi`.
fn ls_slope(log_tau: &[f64], log_sigma: &[f64], lo: usize, hi: usize) -> f64 {
    let n = (hi - lo + 1) as f64;
    let mx = log_tau[lo..=hi].iter().sum::<f64>() / n;
    let my = log_sigma[lo..=hi].iter().sum::<f64>() / n;
    let (mut sxy, mut sxx) = (0.0, 0.0);
    for i in lo..=hi {
        sxy += (log_tau[i] - mx) * (log_sigma[i] - my);
        sxx += portable::sq(log_tau[i] - mx);
    }
    if sxx > 0.0 {
        sxy / sxx
    } else {
        f64::NAN
    }
}

/// Local log-log slope at each point: the least-squares slope over the
/// point and its two neighbours on each side (fewer at the ends).
pub fn local_slopes(tau_s: &[f64], sigma: &[f64]) -> Vec<f64> {
    let lt: Vec<f64> = tau_s.iter().map(|&t| portable::log10(t)).collect();
    let ls: Vec<f64> = sigma.iter().map(|&s| portable::log10(s)).collect();
    let n = lt.len();
    (0..n)
        .map(|i| {
            let (lo, hi) = (i.saturating_sub(2), (i + 2).min(n.saturating_sub(1)));
            if hi > lo {
                ls_slope(&lt, &ls, lo, hi)
            } else {
                f64::NAN
            }
        })
        .collect()
}

/// The longest run (in decades of τ; ties: the earliest) of at least three
/// consecutive points in `range` whose local slope is within `tol` of
/// `target`.
fn longest_run(
    tau_s: &[f64],
    slopes: &[f64],
    range: std::ops::Range<usize>,
    target: f64,
    tol: f64,
) -> Option<(usize, usize)> {
    let mut best: Option<(usize, usize)> = None;
    let mut start: Option<usize> = None;
    let span = |(a, b): (usize, usize)| tau_s[b] / tau_s[a];
    let end = range.end;
    for i in range.start..=end {
        let inside = i < end && slopes.get(i).is_some_and(|s| (s - target).abs() <= tol);
        match (inside, start) {
            (true, None) => start = Some(i),
            (false, Some(s)) => {
                let run = (s, i - 1);
                if i - s >= 3 && best.map_or(true, |b| span(run) > span(b)) {
                    best = Some(run);
                }
                start = None;
            }
            _ => {}
        }
    }
    best
}

/// The line of fixed slope through a run of points, `scaled[i] = σ_i ·
/// τ_i^(−slope)` (times a constant): the weighted mean of ln scaled over
/// the run, weights 1/τ (an Allan variance's degrees of freedom fall about
/// as 1/τ, so the short-τ end of a run is the better determined). Without
/// a run, the bound: the smallest of `bound_scaled` (the line touching the
/// curve from below).
fn slope_fit(
    tau_s: &[f64],
    scaled: &[f64],
    bound_scaled: &[f64],
    run: Option<(usize, usize)>,
) -> SlopeFit {
    match run {
        Some((a, b)) => {
            let (mut sum, mut weights) = (0.0, 0.0);
            for i in a..=b {
                sum += portable::ln(scaled[i]) / tau_s[i];
                weights += 1.0 / tau_s[i];
            }
            SlopeFit {
                value: portable::exp(sum / weights),
                kind: FitKind::Fitted,
                tau_min_s: tau_s[a],
                tau_max_s: tau_s[b],
                n_points: b - a + 1,
            }
        }
        None => {
            let (i, v) = bound_scaled
                .iter()
                .copied()
                .enumerate()
                .min_by(|x, y| x.1.total_cmp(&y.1))
                .unwrap_or((0, f64::NAN));
            let tau = tau_s.get(i).copied().unwrap_or(f64::NAN);
            SlopeFit {
                value: v,
                kind: FitKind::UpperBound,
                tau_min_s: tau,
                tau_max_s: tau,
                n_points: 1,
            }
        }
    }
}

/// Reads N, B and K off one Allan curve (`tau_s`, `sigma`, same length;
/// points with σ or τ not finite and > 0 are left out). None when fewer
/// than two points remain.
///
/// N: the −½ line on the longest run (≥ 3 points, up to the curve's
/// minimum) whose local slope is within `slope_tolerance` of −½. K: the
/// +½ line on the longest run after the minimum where the curve *less the
/// fitted white noise*, √(σ² − N²/τ), has a local slope within
/// `slope_tolerance` of +½ — removing the white part lets the fit use the
/// crossover region, whose Allan estimates have the most degrees of
/// freedom. On 3 h of synthetic 100 Hz white noise + rate random walk
/// (crossover 30 s), 40 seeds: K within 3.6 % rms (11 % at worst), against
/// 12 % rms (41 % at worst) fitting the raw curve; N within 0.1 % rms.
pub fn fit_axis(tau_s: &[f64], sigma: &[f64], slope_tolerance: f64) -> Option<AxisNoise> {
    let (tau_s, sigma): (Vec<f64>, Vec<f64>) = tau_s
        .iter()
        .zip(sigma)
        .filter(|(t, s)| t.is_finite() && **t > 0.0 && s.is_finite() && **s > 0.0)
        .map(|(t, s)| (*t, *s))
        .unzip();
    let n = tau_s.len();
    if n < 2 {
        return None;
    }
    let (i_min, sigma_min) = sigma
        .iter()
        .copied()
        .enumerate()
        .min_by(|a, b| a.1.total_cmp(&b.1))?;
    let slopes = local_slopes(&tau_s, &sigma);
    let white_run = longest_run(&tau_s, &slopes, 0..i_min + 1, -0.5, slope_tolerance);
    let white_scaled: Vec<f64> = tau_s
        .iter()
        .zip(&sigma)
        .map(|(t, s)| s * t.sqrt())
        .collect();
    let white = slope_fit(&tau_s, &white_scaled, &white_scaled, white_run);
    // The curve less the fitted white noise (NaN where nothing is left).
    let less_white: Vec<f64> = tau_s
        .iter()
        .zip(&sigma)
        .map(|(t, s)| match white.kind {
            FitKind::Fitted => {
                let v = s * s - portable::sq(white.value) / t;
                if v > 0.0 {
                    v.sqrt()
                } else {
                    f64::NAN
                }
            }
            FitKind::UpperBound => *s,
        })
        .collect();
    let rrw_slopes = local_slopes(&tau_s, &less_white);
    let rrw_run = longest_run(&tau_s, &rrw_slopes, i_min..n, 0.5, slope_tolerance);
    let rrw_of = |curve: &[f64]| -> Vec<f64> {
        tau_s
            .iter()
            .zip(curve)
            .map(|(t, s)| s * (3.0 / t).sqrt())
            .collect()
    };
    let rate_random_walk = slope_fit(&tau_s, &rrw_of(&less_white), &rrw_of(&sigma), rrw_run);
    Some(AxisNoise {
        white,
        bias_instability: BiasInstability {
            value: sigma_min / BIAS_INSTABILITY_FACTOR,
            sigma_min,
            tau_s: tau_s[i_min],
            at_end: i_min + 1 == n,
        },
        rate_random_walk,
    })
}

// -------------------------------------------------------------- analyse ----

/// One axis of an [`AllanReport`].
#[derive(Debug, Clone, PartialEq)]
pub struct AxisAllan {
    /// `ax` … `gz` ([`AXIS_NAMES`]).
    pub name: &'static str,
    /// σ(τ) per [`AllanReport::tau_s`], in the rate's units (m/s² or rad/s);
    /// NaN throughout for an axis the log does not have.
    pub adev: Vec<f64>,
    /// The noise read off the curve; None for an absent axis.
    pub noise: Option<AxisNoise>,
}

/// The Allan deviation of a window of IMU samples, every axis.
#[derive(Debug, Clone, PartialEq)]
pub struct AllanReport {
    /// The window's sample times.
    pub sampling: Sampling,
    /// Cluster sizes.
    pub m: Vec<usize>,
    /// τ = m·τ₀ \[s\].
    pub tau_s: Vec<f64>,
    /// `ax, ay, az, gx, gy, gz`.
    pub axes: Vec<AxisAllan>,
}

/// Checks the sampling of `samples` (times must increase: drop repeats
/// first), then computes and fits the overlapping Allan deviation of every
/// axis that is finite in every sample.
pub fn analyse(samples: &[RawImuSample], opts: &AllanOptions) -> Result<AllanReport, AllanError> {
    opts.validate()?;
    if samples.len() < MIN_SAMPLES {
        return Err(AllanError::TooFewSamples {
            n: samples.len(),
            min: MIN_SAMPLES,
        });
    }
    let t_s: Vec<f64> = samples.iter().map(|s| s.t_s).collect();
    let sampling = check_sampling(&t_s, opts.max_gap_factor)?;
    let m = cluster_sizes(samples.len(), opts.per_decade, opts.max_cluster_fraction);
    let tau_s: Vec<f64> = m.iter().map(|&m| m as f64 * sampling.tau0_s).collect();
    let axes: Vec<AxisAllan> = AXIS_NAMES
        .iter()
        .enumerate()
        .map(|(i, &name)| {
            let rate: Vec<f64> = samples
                .iter()
                .map(|s| {
                    if i < 3 {
                        s.accel_mps2[i]
                    } else {
                        s.gyro_radps[i - 3]
                    }
                })
                .collect();
            let adev = overlapping_adev(&rate, &m);
            let noise = fit_axis(&tau_s, &adev, opts.slope_tolerance);
            AxisAllan { name, adev, noise }
        })
        .collect();
    if axes.iter().all(|a| a.noise.is_none()) {
        return Err(AllanError::NoAxis);
    }
    Ok(AllanReport {
        sampling,
        m,
        tau_s,
        axes,
    })
}

// --------------------------------------------------------------- static ----

/// The longest stretch of `samples` that is static by the IMU: the union of
/// consecutive windows of [`StaticDetect::window_s`] (stepped by 0.5 s over
/// the whole log) whose per-axis accelerometer and gyro standard deviations
/// are within [`StaticDetect::max_accel_std_mps2`] and
/// [`StaticDetect::max_gyro_std_radps`], and whose
/// `gnss_speed_mps(t_start, t_end)` is within
/// [`StaticDetect::max_gnss_speed_mps`] (NaN: unknown, accepted).
/// Returns the sample range `start..end`, or None when no window is static.
/// `max_search_s` is ignored: the whole log is searched.
pub fn longest_static_run(
    samples: &[RawImuSample],
    detect: &StaticDetect,
    gnss_speed_mps: impl Fn(f64, f64) -> f64,
) -> Option<(usize, usize)> {
    let first = samples.first()?;
    let stats = PrefixStats::new(samples, first);
    type Run = Option<(usize, usize)>;
    let (mut best, mut current): (Run, Run) = (None, None);
    let duration = |(a, b): (usize, usize)| samples[b - 1].t_s - samples[a].t_s;
    let mut keep_longer = |run: (usize, usize)| {
        if best.map_or(true, |b| duration(run) > duration(b)) {
            best = Some(run);
        }
    };
    let (mut start, mut end) = (0, 0);
    while start < samples.len() {
        let t_start = samples[start].t_s;
        end = end.max(start);
        while end < samples.len() && samples[end].t_s < t_start + detect.window_s {
            end += 1;
        }
        if end >= samples.len() || end - start < 2 {
            break;
        }
        let (a_std, g_std) = stats.max_std(start, end);
        let gnss_moving = gnss_speed_mps(t_start, samples[end - 1].t_s) > detect.max_gnss_speed_mps;
        let still = a_std <= detect.max_accel_std_mps2
            && g_std <= detect.max_gyro_std_radps
            && !gnss_moving;
        current = match (still, current) {
            (true, Some((a, _))) => Some((a, end)),
            (true, None) => Some((start, end)),
            (false, Some(run)) => {
                keep_longer(run);
                None
            }
            (false, None) => None,
        };
        // The next window starts 0.5 s later (at the next sample after a gap).
        let step = samples[start..]
            .iter()
            .position(|s| s.t_s >= t_start + 0.5 || s.t_s.is_nan())
            .unwrap_or(samples.len() - start);
        start += step.max(1);
    }
    if let Some(run) = current {
        keep_longer(run);
    }
    best
}

/// Prefix sums of each axis's values and squares (offset by the first
/// sample, so the sums stay small), for O(1) window standard deviations.
struct PrefixStats {
    sum: Vec<[f64; 6]>,
    sum_sq: Vec<[f64; 6]>,
    present: [bool; 6],
}

impl PrefixStats {
    fn new(samples: &[RawImuSample], first: &RawImuSample) -> Self {
        let value = |s: &RawImuSample, i: usize| {
            if i < 3 {
                s.accel_mps2[i] - first.accel_mps2[i]
            } else {
                s.gyro_radps[i - 3] - first.gyro_radps[i - 3]
            }
        };
        let mut present = [true; 6];
        for (i, p) in present.iter_mut().enumerate() {
            *p = samples.iter().all(|s| value(s, i).is_finite());
        }
        let (mut sum, mut sum_sq) = (vec![[0.0; 6]], vec![[0.0; 6]]);
        let (mut acc, mut acc_sq) = ([0.0; 6], [0.0; 6]);
        for s in samples {
            for i in (0..6).filter(|&i| present[i]) {
                let v = value(s, i);
                acc[i] += v;
                acc_sq[i] += v * v;
            }
            sum.push(acc);
            sum_sq.push(acc_sq);
        }
        Self {
            sum,
            sum_sq,
            present,
        }
    }

    /// The largest per-axis std of samples `a..b`: (accelerometer, gyro).
    fn max_std(&self, a: usize, b: usize) -> (f64, f64) {
        let n = (b - a) as f64;
        let mut out = (0.0_f64, 0.0_f64);
        for i in (0..6).filter(|&i| self.present[i]) {
            let mean = (self.sum[b][i] - self.sum[a][i]) / n;
            let var = ((self.sum_sq[b][i] - self.sum_sq[a][i]) / n - mean * mean).max(0.0);
            if i < 3 {
                out.0 = out.0.max(var.sqrt());
            } else {
                out.1 = out.1.max(var.sqrt());
            }
        }
        out
    }
}

mod kalibr;
pub use kalibr::{
    format_kalibr_yaml, parse_kalibr_yaml, read_kalibr_yaml, KalibrNoise, KALIBR_KEYS,
};

#[cfg(test)]
#[path = "allan_tests.rs"]
mod tests;
