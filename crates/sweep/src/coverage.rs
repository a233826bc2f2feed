//! Coverage (issue 26): the share of the scored span for which an
//! estimator gave estimates, and where its gaps are. An estimator that
//! withholds estimates (a late start, rows with `t_s` alone) is scored on
//! fewer samples; its RMSE alone would hide that, so every estimator's
//! metrics carry `coverage` beside it.
//!
//! The rule, one for `run`, `sweep`, `replay` and `score`: the sample grid
//! is the IMU sample times (every IMU sample asks for one estimate); an
//! estimate at sample *k* covers `[t_k, t_{k+1})` (the last sample until the
//! span's end); the scored span is `[t0 + warmup_s, end of the truth]`, and
//! any part of it before the first sample (a replay's alignment) is
//! uncovered. coverage = 1 − uncovered / span, exactly 1 without gaps.

/// How many gaps a report lists (the count and the longest are always exact).
pub const MAX_LISTED_GAPS: usize = 8;

/// The coverage of one estimator over one run.
#[derive(Debug, Clone, PartialEq)]
pub struct Coverage {
    /// Share of the scored span with estimates, 0…1 (NaN: no span).
    pub share: f64,
    /// The scored span `[start, end]` \[s, absolute times\].
    pub span_s: (f64, f64),
    /// The first [`MAX_LISTED_GAPS`] gaps `[from, to)` \[s\], in time order.
    pub gaps: Vec<(f64, f64)>,
    /// Number of gaps.
    pub n_gaps: usize,
    /// Total uncovered time \[s\].
    pub uncovered_s: f64,
}

impl Coverage {
    /// The coverage as JSON: share, span, gap count, uncovered time and the listed gaps.
    pub fn to_json(&self) -> serde_json::Value {
        let num = |v: f64| v.is_finite().then_some(v);
        serde_json::json!({
            "coverage": num(self.share),
            "coverage_span_s": [num(self.span_s.0), num(self.span_s.1)],
            "coverage_gaps": self.n_gaps,
            "coverage_uncovered_s": num(self.uncovered_s),
            "coverage_gaps_s": self.gaps.iter().map(|&(a, b)| [a, b]).collect::<Vec<_>>(),
        })
    }

    /// "92.6 % (1 gap: 0–10.0 s)" for a table's note.
    pub fn describe(&self, t0_s: f64) -> String {
        let mut s = format!("{} %", percent(self.share));
        if self.n_gaps > 0 {
            let listed: Vec<String> = self
                .gaps
                .iter()
                .take(3)
                .map(|&(a, b)| format!("{}–{} s", round_s(a - t0_s), round_s(b - t0_s)))
                .collect();
            let more = if self.n_gaps > listed.len() {
                ", …"
            } else {
                ""
            };
            let word = if self.n_gaps == 1 { "gap" } else { "gaps" };
            s.push_str(&format!(
                " ({} {word}, {} s uncovered: {}{more})",
                self.n_gaps,
                round_s(self.uncovered_s),
                listed.join(", ")
            ));
        }
        s
    }
}

/// A share as a percentage with one decimal, never rounded up to 100.0
/// (a share below 1 must not read as full coverage).
pub fn percent(share: f64) -> String {
    if !share.is_finite() {
        return "-".into();
    }
    let p = (share * 1000.0).floor() / 10.0;
    format!("{p:.1}")
}

/// A time rounded for a note: 0.1 s resolution, without trailing noise.
fn round_s(t: f64) -> String {
    format!("{:.1}", (t * 10.0).round() / 10.0)
}

/// Streams the coverage of one estimator: [`CoverageAccumulator::sample`]
/// at every IMU sample (in time order), whether it was estimated, then
/// [`CoverageAccumulator::finish`] with the span. Constant memory.
#[derive(Debug, Clone, Default)]
pub struct CoverageAccumulator {
    /// The previous sample: time and whether it had an estimate.
    prev: Option<(f64, bool)>,
    first_t_s: Option<f64>,
    /// Uncovered intervals as they are found (before clipping to the span).
    open_gap: Option<f64>,
    gaps: Vec<(f64, f64)>,
    n_gaps: usize,
    /// Sum of the intervals after the span start, clipped there (the end is
    /// clipped at finish).
    closed_uncovered_s: f64,
    /// The span start, for clipping as gaps close.
    span_start_s: f64,
}

impl CoverageAccumulator {
    /// A fresh accumulator for a span that starts at `span_start_s`
    /// (`t0 + warmup_s`).
    pub fn new(span_start_s: f64) -> Self {
        Self {
            span_start_s,
            ..Self::default()
        }
    }

    /// One IMU sample at `t_s` (time order), `estimated` if the estimator
    /// gave an estimate for it.
    pub fn sample(&mut self, t_s: f64, estimated: bool) {
        if self.first_t_s.is_none() {
            self.first_t_s = Some(t_s);
            // Before the first sample nothing was asked: a gap from the
            // span's start (a replay's alignment), merged with what follows.
            if t_s > self.span_start_s {
                self.open_gap = Some(self.span_start_s);
            }
        }
        if let Some((t_prev, est_prev)) = self.prev {
            if !est_prev && self.open_gap.is_none() {
                self.open_gap = Some(t_prev);
            }
        }
        if estimated {
            if let Some(from) = self.open_gap.take() {
                self.close_gap(from, t_s);
            }
        }
        self.prev = Some((t_s, estimated));
    }

    /// The time of the last sample, if any.
    pub fn last_t_s(&self) -> Option<f64> {
        self.prev.map(|(t, _)| t)
    }

    fn close_gap(&mut self, from: f64, to: f64) {
        let from = from.max(self.span_start_s);
        if to > from {
            self.closed_uncovered_s += to - from;
            self.n_gaps += 1;
            if self.gaps.len() < MAX_LISTED_GAPS {
                self.gaps.push((from, to));
            }
        }
    }

    /// The coverage over `[span start, span_end_s]`; clips the gaps there.
    pub fn finish(&self, span_end_s: f64) -> Coverage {
        let start = self.span_start_s;
        let span = span_end_s - start;
        let mut acc = self.clone();
        match acc.prev {
            // The last sample stands until the span's end.
            Some((t_last, est_last)) => {
                if let Some(from) = acc.open_gap.take().or((!est_last).then_some(t_last)) {
                    acc.close_gap(from, span_end_s.max(t_last));
                }
            }
            None => acc.close_gap(start, span_end_s),
        }
        // Gaps past the span's end (an IMU stream longer than the truth)
        // are clipped there; the total is of the clipped gaps.
        let mut uncovered = acc.closed_uncovered_s;
        let mut gaps = Vec::with_capacity(acc.gaps.len());
        for &(a, b) in &acc.gaps {
            let b2 = b.min(span_end_s);
            uncovered -= b - b2.max(a);
            if b2 > a {
                gaps.push((a, b2));
            }
        }
        let uncovered = uncovered.max(0.0);
        let share = if span > 0.0 && span.is_finite() {
            if uncovered > 0.0 {
                (1.0 - uncovered / span).clamp(0.0, 1.0)
            } else {
                1.0
            }
        } else {
            f64::NAN
        };
        Coverage {
            share,
            span_s: (start, span_end_s),
            gaps,
            n_gaps: acc.n_gaps,
            uncovered_s: uncovered,
        }
    }
}

/// The coverage of estimates at `estimate_times` (time order) on the sample
/// grid `grid` (IMU times, time order) over `[span_start_s, span_end_s]`: a
/// sample is estimated when an estimate lies within 1 ns of it.
pub fn of_times(
    grid: &[f64],
    estimate_times: &[f64],
    span_start_s: f64,
    span_end_s: f64,
) -> Coverage {
    let mut acc = CoverageAccumulator::new(span_start_s);
    mark(grid.iter().copied(), estimate_times, |t, hit| {
        acc.sample(t, hit)
    });
    acc.finish(span_end_s)
}

/// Calls `f(t, estimated)` for every grid time (time order), `estimated`
/// when one of `estimate_times` (time order) lies within 1 ns of it.
pub fn mark(
    grid: impl IntoIterator<Item = f64>,
    estimate_times: &[f64],
    mut f: impl FnMut(f64, bool),
) {
    let mut j = 0;
    for t in grid {
        while j < estimate_times.len() && estimate_times[j] < t - 1e-9 {
            j += 1;
        }
        f(
            t,
            j < estimate_times.len() && (estimate_times[j] - t).abs() <= 1e-9,
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid(n: usize, dt: f64) -> Vec<f64> {
        (0..n).map(|k| k as f64 * dt).collect()
    }

    #[test]
    fn full_coverage_is_exactly_one() {
        let g = grid(201, 0.05);
        let c = of_times(&g, &g, 0.0, 10.0);
        assert_eq!(c.share, 1.0);
        assert_eq!(c.n_gaps, 0);
        assert!(c.gaps.is_empty());
    }

    #[test]
    fn a_withheld_start_is_one_gap() {
        // 0…60 s at 20 Hz, estimates from 10 s on: 10 s of 60 uncovered.
        let g = grid(1201, 0.05);
        let est: Vec<f64> = g.iter().copied().filter(|&t| t >= 10.0 - 1e-9).collect();
        let c = of_times(&g, &est, 0.0, 60.0);
        assert_eq!(c.n_gaps, 1);
        let (a, b) = c.gaps[0];
        assert_eq!(a, 0.0);
        assert!((b - 10.0).abs() < 1e-9, "{b}");
        assert!((c.share - 50.0 / 60.0).abs() < 1e-9, "{}", c.share);
        assert_eq!(
            c.describe(0.0),
            "83.3 % (1 gap, 10.0 s uncovered: 0.0–10.0 s)"
        );
    }

    #[test]
    fn inner_and_trailing_gaps_warmup_and_a_late_first_sample() {
        // Samples 0..10 s every 1 s; missing 3, 4 and 9, 10; span [2, 10].
        let g = grid(11, 1.0);
        let est = [0.0, 1.0, 2.0, 5.0, 6.0, 7.0, 8.0];
        let c = of_times(&g, &est, 2.0, 10.0);
        assert_eq!(c.gaps, vec![(3.0, 5.0), (9.0, 10.0)]);
        assert_eq!(c.n_gaps, 2);
        assert!((c.share - 5.0 / 8.0).abs() < 1e-12);
        // The grid starts after the span: that part is uncovered.
        let g = [4.0, 5.0, 6.0];
        let c = of_times(&g, &g, 2.0, 7.0);
        assert_eq!(c.gaps, vec![(2.0, 4.0)]);
        assert!((c.share - 3.0 / 5.0).abs() < 1e-12);
        // No samples at all: nothing covered; no span: NaN.
        assert_eq!(of_times(&[], &[], 0.0, 1.0).share, 0.0);
        assert!(of_times(&[], &[], 1.0, 1.0).share.is_nan());
    }

    #[test]
    fn percent_never_rounds_up_to_full() {
        assert_eq!(percent(1.0), "100.0");
        assert_eq!(percent(0.99995), "99.9");
        assert_eq!(percent(f64::NAN), "-");
    }
}
