//! Monte Carlo aggregates (SPEC §5): mean, standard deviation, median and a
//! 95 % Student-t confidence interval of the mean; paired differences for
//! common-random-number comparisons (run i of every cell uses the same seed).

/// Confidence level of [`Summary::ci_low`]/[`Summary::ci_high`].
pub const CI_LEVEL: f64 = 0.95;

/// Aggregate of one metric over the runs of one cell.
///
/// NaN values (a metric that could not be computed in a run) are excluded
/// and counted in `n_nan`; `n` counts the values used.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Summary {
    /// Sample mean (NaN when n = 0).
    pub mean: f64,
    /// Sample standard deviation with n − 1 in the denominator (NaN when n < 2).
    pub std: f64,
    /// Median (mean of the two middle values for even n; NaN when n = 0).
    pub median: f64,
    /// Lower end of the 95 % CI of the mean: mean − t₀.₉₇₅,ₙ₋₁ · std/√n (NaN when n < 2).
    pub ci_low: f64,
    /// Upper end of the 95 % CI of the mean (NaN when n < 2).
    pub ci_high: f64,
    /// Number of values used.
    pub n: usize,
    /// Number of NaN values excluded.
    pub n_nan: usize,
}

impl Summary {
    /// Summarises `values`, excluding NaNs.
    pub fn from_slice(values: &[f64]) -> Self {
        let mut finite: Vec<f64> = values.iter().copied().filter(|v| !v.is_nan()).collect();
        let n_nan = values.len() - finite.len();
        let n = finite.len();
        let nan = f64::NAN;
        if n == 0 {
            return Self {
                mean: nan,
                std: nan,
                median: nan,
                ci_low: nan,
                ci_high: nan,
                n,
                n_nan,
            };
        }
        // Summed in input order: the same runs give the same bits.
        let mean = finite.iter().sum::<f64>() / n as f64;
        finite.sort_by(f64::total_cmp);
        let median = if n % 2 == 1 {
            finite[n / 2]
        } else {
            0.5 * (finite[n / 2 - 1] + finite[n / 2])
        };
        let (std, ci_low, ci_high) = if n < 2 {
            (nan, nan, nan)
        } else {
            let ss: f64 = values
                .iter()
                .filter(|v| !v.is_nan())
                .map(|v| (v - mean) * (v - mean))
                .sum();
            let std = (ss / (n - 1) as f64).sqrt();
            let half =
                t_quantile(1.0 - (1.0 - CI_LEVEL) / 2.0, (n - 1) as f64) * std / (n as f64).sqrt();
            (std, mean - half, mean + half)
        };
        Self {
            mean,
            std,
            median,
            ci_low,
            ci_high,
            n,
            n_nan,
        }
    }
}

/// The `p` quantile of Student's t with `dof` degrees of freedom (NaN for
/// dof ≤ 0), portable bit for bit ([`vdbench_types::portable::student_t_quantile`];
/// statrs's takes ln/exp from the platform libm).
pub fn t_quantile(p: f64, dof: f64) -> f64 {
    vdbench_types::portable::student_t_quantile(p, dof)
}

/// Two paired samples of different lengths.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum StatsError {
    /// `paired_difference` needs one value per seed on both sides.
    #[error("paired samples differ in length: {a_len} vs {b_len}")]
    LengthMismatch {
        /// Length of the first sample.
        a_len: usize,
        /// Length of the second sample.
        b_len: usize,
    },
}

/// Summary of the per-seed differences `a[i] − b[i]` (same seeds on both sides,
/// so the common noise cancels). Pairs where either side is NaN are excluded
/// and counted in `n_nan`.
pub fn paired_difference(a: &[f64], b: &[f64]) -> Result<Summary, StatsError> {
    if a.len() != b.len() {
        return Err(StatsError::LengthMismatch {
            a_len: a.len(),
            b_len: b.len(),
        });
    }
    // a − b is NaN exactly when either side is NaN (or ∞ − ∞): excluded below.
    let d: Vec<f64> = a.iter().zip(b).map(|(x, y)| x - y).collect();
    Ok(Summary::from_slice(&d))
}

/// Sample standard deviation (n − 1) of `values`; NaN for fewer than 2.
pub fn sample_std(values: impl IntoIterator<Item = f64>) -> f64 {
    let v: Vec<f64> = values.into_iter().collect();
    if v.len() < 2 {
        return f64::NAN;
    }
    let n = v.len() as f64;
    let mean = v.iter().sum::<f64>() / n;
    (v.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / (n - 1.0)).sqrt()
}

/// Root mean square of `values`; NaN when empty.
pub fn rms(values: impl IntoIterator<Item = f64>) -> f64 {
    let (sum, n) = values
        .into_iter()
        .fold((0.0, 0usize), |(s, n), x| (s + x * x, n + 1));
    if n == 0 {
        f64::NAN
    } else {
        (sum / n as f64).sqrt()
    }
}

/// SplitMix64 (Steele, Lea & Flood 2014): a tiny portable generator for
/// the bootstrap indices, so the CI is the same on every platform.
#[derive(Debug, Clone)]
pub struct SplitMix64(pub u64);

impl SplitMix64 {
    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    /// A uniform index in `0..n` (Lemire's multiply-shift; the bias for
    /// n ≪ 2⁶⁴ is negligible).
    pub fn below(&mut self, n: usize) -> usize {
        ((u128::from(self.next_u64()) * n as u128) >> 64) as usize
    }
}

/// The `q` quantile (0..=1) of sorted values, linear interpolation between
/// order statistics (type 7).
pub fn quantile_sorted(sorted: &[f64], q: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let pos = q.clamp(0.0, 1.0) * (sorted.len() - 1) as f64;
    let lo = pos.floor() as usize;
    let hi = pos.ceil() as usize;
    sorted[lo] + (pos - lo as f64) * (sorted[hi] - sorted[lo])
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn hand_values_one_to_four() {
        // mean 2.5; sd = sqrt(((1.5² + 0.5²)·2)/3) = sqrt(5/3) = 1.290994;
        // t₀.₉₇₅,₃ = 3.182446; half width = 3.182446·1.290994/2 = 2.054260.
        let s = Summary::from_slice(&[1.0, 2.0, 3.0, 4.0]);
        assert_relative_eq!(s.mean, 2.5, epsilon = 1e-15);
        assert_relative_eq!(s.std, (5.0f64 / 3.0).sqrt(), epsilon = 1e-15);
        assert_relative_eq!(s.median, 2.5, epsilon = 1e-15);
        assert_relative_eq!(s.ci_low, 2.5 - 2.054260, epsilon = 1e-5);
        assert_relative_eq!(s.ci_high, 2.5 + 2.054260, epsilon = 1e-5);
        assert_eq!((s.n, s.n_nan), (4, 0));
    }

    #[test]
    fn t_quantiles_match_tables() {
        assert_relative_eq!(t_quantile(0.975, 3.0), 3.182446, epsilon = 1e-5);
        assert_relative_eq!(t_quantile(0.975, 9.0), 2.262157, epsilon = 1e-5);
        assert_relative_eq!(t_quantile(0.975, 1.0), 12.706205, epsilon = 1e-4);
        assert!(t_quantile(0.975, 0.0).is_nan());
    }

    #[test]
    #[allow(clippy::disallowed_types)] // statrs is the reference here
    fn t_quantiles_agree_with_statrs() {
        use statrs::distribution::{ContinuousCDF, StudentsT};
        assert_relative_eq!(
            t_quantile(0.9, 9999.0),
            1.281636238198314,
            max_relative = 1e-11
        );
        for dof in [1.0, 2.0, 4.0, 19.0, 99.0, 199.0, 999.0, 9999.0] {
            let reference = StudentsT::new(0.0, 1.0, dof).expect("dof > 0");
            for p in [0.5, 0.6, 0.9, 0.95, 0.975, 0.995, 0.025] {
                let (ours, theirs) = (t_quantile(p, dof), reference.inverse_cdf(p));
                // statrs's own inverse is good to about 1e-8: at ν = 9999,
                // p = 0.9 it gives 1.281636224675853 against mpmath's
                // 1.281636238198314 (ours: 1.281636238194655).
                assert_relative_eq!(ours, theirs, max_relative = 2e-8, epsilon = 1e-12);
            }
        }
    }

    #[test]
    fn nans_are_excluded_and_counted() {
        let s = Summary::from_slice(&[3.0, f64::NAN, 1.0, 2.0]);
        assert_eq!((s.n, s.n_nan), (3, 1));
        assert_relative_eq!(s.mean, 2.0, epsilon = 1e-15);
        assert_relative_eq!(s.median, 2.0, epsilon = 1e-15);
        assert_relative_eq!(s.std, 1.0, epsilon = 1e-15);
    }

    #[test]
    fn degenerate_sizes() {
        let s = Summary::from_slice(&[]);
        assert!(s.mean.is_nan() && s.median.is_nan() && s.ci_low.is_nan());
        let s = Summary::from_slice(&[7.0]);
        assert_eq!((s.mean, s.median, s.n), (7.0, 7.0, 1));
        assert!(s.std.is_nan() && s.ci_low.is_nan() && s.ci_high.is_nan());
        let s = Summary::from_slice(&[2.0, 2.0, 2.0]);
        assert_eq!((s.std, s.ci_low, s.ci_high), (0.0, 2.0, 2.0));
    }

    #[test]
    fn paired_difference_by_hand() {
        // d = (1, 2, NaN, 3): mean 2, sd 1, t₀.₉₇₅,₂ = 4.302653 → ± 4.302653/√3.
        let a = [2.0, 4.0, f64::NAN, 6.0];
        let b = [1.0, 2.0, 1.0, 3.0];
        let s = paired_difference(&a, &b).expect("same length");
        assert_eq!((s.n, s.n_nan), (3, 1));
        assert_relative_eq!(s.mean, 2.0, epsilon = 1e-15);
        assert_relative_eq!(s.std, 1.0, epsilon = 1e-15);
        assert_relative_eq!(s.ci_high - s.mean, 4.302653 / 3f64.sqrt(), epsilon = 1e-5);
        assert_eq!(
            paired_difference(&a, &b[..2]),
            Err(StatsError::LengthMismatch { a_len: 4, b_len: 2 })
        );
    }

    #[test]
    fn sample_std_and_rms_by_hand() {
        // 1, 2, 3, 4: mean 2.5, Σ(x − x̄)² = 5, s = √(5/3).
        assert_relative_eq!(
            sample_std([1.0, 2.0, 3.0, 4.0]),
            (5.0f64 / 3.0).sqrt(),
            epsilon = 1e-15
        );
        assert!(sample_std([1.0]).is_nan());
        // RMS of 3, 4: √(25/2).
        assert_relative_eq!(rms([3.0, 4.0]), 12.5f64.sqrt(), epsilon = 1e-15);
        assert!(rms(std::iter::empty()).is_nan());
    }

    #[test]
    fn splitmix64_reference_values() {
        // Published first outputs of SplitMix64 from state 0.
        let mut r = SplitMix64(0);
        assert_eq!(r.next_u64(), 0xe220_a839_7b1d_cdaf);
        assert_eq!(r.next_u64(), 0x6e78_9e6a_a1b9_65f4);
        let mut r = SplitMix64(7);
        assert!((0..1000).all(|_| r.below(3) < 3));
    }

    #[test]
    fn quantiles_interpolate_order_statistics() {
        let v = [1.0, 2.0, 3.0, 4.0, 5.0];
        assert_eq!(quantile_sorted(&v, 0.5), 3.0);
        assert_eq!(quantile_sorted(&v, 0.0), 1.0);
        assert_eq!(quantile_sorted(&v, 1.0), 5.0);
        // 0.1 · 4 = 0.4 → 1 + 0.4 · (2 − 1).
        assert!((quantile_sorted(&v, 0.1) - 1.4).abs() < 1e-15);
    }
}
