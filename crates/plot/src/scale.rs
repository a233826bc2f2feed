//! Axis ranges and tick marks, computed here rather than left to plotters so
//! that the label areas can be sized from the exact tick strings (labels are
//! never clipped) and so that the map's equal scale is exact.

use vdbench_types::portable;

/// Fraction of the data span added on each side of an axis, so that lines
/// touching the extremes stay visible inside the frame.
pub(crate) const PAD_FRACTION: f64 = 0.05;

/// Hard cap on ticks per axis; beyond this, labels could never be read.
const MAX_TICKS: usize = 12;

/// Smallest and largest finite value of an iterator; `None` when there is none.
///
/// NaN and ±∞ are "missing" (the shared types use NaN for absent
/// components), so they never stretch an axis.
pub(crate) fn finite_bounds(values: impl IntoIterator<Item = f64>) -> Option<(f64, f64)> {
    values
        .into_iter()
        .filter(|v| v.is_finite())
        .fold(None, |acc, v| match acc {
            None => Some((v, v)),
            Some((lo, hi)) => Some((lo.min(v), hi.max(v))),
        })
}

/// Union of two optional bounds.
pub(crate) fn merge_bounds(a: Option<(f64, f64)>, b: Option<(f64, f64)>) -> Option<(f64, f64)> {
    match (a, b) {
        (None, x) | (x, None) => x,
        (Some((a0, a1)), Some((b0, b1))) => Some((a0.min(b0), a1.max(b1))),
    }
}

/// The displayed range for data bounds: `PAD_FRACTION` of the span on each
/// side; a constant signal (span below 1e-9 of its magnitude) gets ±10 % of
/// its magnitude (±1 around zero); no data gives 0..1 so an empty panel still
/// has axes.
pub(crate) fn padded_range(bounds: Option<(f64, f64)>) -> (f64, f64) {
    let Some((lo, hi)) = bounds else {
        return (0.0, 1.0);
    };
    let mid = 0.5 * (lo + hi);
    let span = hi - lo;
    if !(span > mid.abs() * 1e-9 && span > f64::MIN_POSITIVE) {
        let half = if mid == 0.0 { 1.0 } else { mid.abs() * 0.1 };
        return (mid - half, mid + half);
    }
    (lo - PAD_FRACTION * span, hi + PAD_FRACTION * span)
}

/// Widen one of two ranges so that both axes have the same metres per pixel
/// on a plotting area of `plot_px` = (width, height) pixels; both ranges keep
/// their centre and nothing of the input is cut (SPEC §8: the map figures are
/// top-down views, and a bent scale would distort the path).
pub(crate) fn equal_scale_ranges(
    x: (f64, f64),
    y: (f64, f64),
    plot_px: (u32, u32),
) -> ((f64, f64), (f64, f64)) {
    let (w, h) = (f64::from(plot_px.0.max(1)), f64::from(plot_px.1.max(1)));
    let per_px = ((x.1 - x.0) / w).max((y.1 - y.0) / h);
    let half_x = 0.5 * per_px * w;
    let half_y = 0.5 * per_px * h;
    let (cx, cy) = (0.5 * (x.0 + x.1), 0.5 * (y.0 + y.1));
    ((cx - half_x, cx + half_x), (cy - half_y, cy + half_y))
}

/// How tick values are turned into text.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum TickFormat {
    /// Fixed-point with this many decimals.
    Fixed(usize),
    /// Scientific with this many mantissa decimals (very large/small values).
    Scientific(usize),
    /// The axis is log10(x): show 10^t with up to 3 significant digits.
    Log10,
}

/// Ticks of one axis: positions in plot coordinates and how to print them.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Ticks {
    /// Tick positions in plot coordinates, ascending.
    pub(crate) values: Vec<f64>,
    /// How to print them.
    pub(crate) format: TickFormat,
}

impl Ticks {
    /// Printed text of every tick.
    pub(crate) fn labels(&self) -> Vec<String> {
        self.values
            .iter()
            .map(|&v| format_tick(v, self.format))
            .collect()
    }
}

/// "Nice" ticks (steps of 1, 2, 2.5 or 5 × 10^k) inside `lo..=hi`, at most
/// `max_ticks` of them (at least 2 are asked for).
pub(crate) fn nice_ticks(lo: f64, hi: f64, max_ticks: usize) -> Ticks {
    let max_ticks = max_ticks.clamp(2, MAX_TICKS);
    let span = hi - lo;
    if !(span.is_finite() && span > 0.0) {
        return Ticks {
            values: vec![lo],
            format: TickFormat::Fixed(0),
        };
    }
    // Smallest nice step that gives at most `max_ticks` ticks; the interval
    // holds at most floor(span/step)+1 multiples of the step.
    let raw = span / (max_ticks - 1) as f64;
    let exp = portable::log10(raw).floor() as i32;
    let mag = portable::powi(10f64, exp);
    let (mantissa, exp) = [1.0, 2.0, 2.5, 5.0, 10.0]
        .into_iter()
        .find(|&m| m * mag >= raw)
        .map(|m| if m == 10.0 { (1.0, exp + 1) } else { (m, exp) })
        .unwrap_or((1.0, exp + 1));
    let step = mantissa * portable::powi(10f64, exp);
    let first = (lo / step - 1e-9).ceil();
    let last = (hi / step + 1e-9).floor();
    let count = ((last - first) as i64 + 1).clamp(0, MAX_TICKS as i64 + 1) as usize;
    let values: Vec<f64> = (0..count)
        .map(|i| {
            let v = (first + i as f64) * step;
            // Print 0, not -0, and do not carry k*step rounding noise.
            if v.abs() < step * 1e-9 {
                0.0
            } else {
                v
            }
        })
        .collect();
    // Decimals the step needs: 10^exp needs -exp, 2.5 x 10^exp one more
    // (0.25 -> 2, but 25 -> 0).
    let extra = i32::from(mantissa == 2.5);
    let max_abs = lo.abs().max(hi.abs());
    let format = if max_abs >= 1e6 || (exp < -4 && max_abs < 1e-3) {
        let lead = portable::log10(max_abs).floor() as i32;
        TickFormat::Scientific((lead - exp + extra).max(0) as usize)
    } else {
        TickFormat::Fixed((extra - exp).max(0) as usize)
    };
    Ticks { values, format }
}

/// [`nice_ticks`], but with at least two ticks: a range just under a step
/// wide (e.g. -0.0075..0.0075 with step 0.01) would otherwise get only one,
/// and a single tick says nothing about scale. Asks for more ticks (a finer
/// step) until two fit.
pub(crate) fn nice_ticks_at_least_two(lo: f64, hi: f64, max_ticks: usize) -> Ticks {
    let first = nice_ticks(lo, hi, max_ticks);
    if first.values.len() >= 2 {
        return first;
    }
    (max_ticks.max(2) + 1..=MAX_TICKS)
        .map(|n| nice_ticks(lo, hi, n))
        .find(|t| t.values.len() >= 2)
        .unwrap_or(first)
}

/// Ticks for an axis whose plot coordinate is log10(x), range `lo..=hi` in
/// log10 units. Sweep parameters are few (GNSS 1, 2, 4, 8 Hz; n = 2…16), so
/// when the swept values themselves fit they are the ticks; otherwise
/// 1-2-5 ticks per decade, thinned to decades when there are too many.
pub(crate) fn log_ticks(lo: f64, hi: f64, data_log10: &[f64], max_ticks: usize) -> Ticks {
    let max_ticks = max_ticks.clamp(2, MAX_TICKS);
    let mut data: Vec<f64> = data_log10
        .iter()
        .copied()
        .filter(|v| v.is_finite() && *v >= lo && *v <= hi)
        .collect();
    data.sort_by(f64::total_cmp);
    data.dedup_by(|a, b| (*a - *b).abs() < 1e-9);
    if (2..=max_ticks).contains(&data.len()) {
        return Ticks {
            values: data,
            format: TickFormat::Log10,
        };
    }
    let (d0, d1) = (lo.floor() as i32, hi.ceil() as i32);
    let in_range = |mults: &[f64]| -> Vec<f64> {
        (d0..=d1)
            .flat_map(|d| {
                mults
                    .iter()
                    .map(move |m| portable::log10(*m) + f64::from(d))
            })
            .filter(|t| *t >= lo - 1e-9 && *t <= hi + 1e-9)
            .collect()
    };
    for mults in [&[1.0, 2.0, 5.0][..], &[1.0][..]] {
        let values = in_range(mults);
        if (2..=max_ticks).contains(&values.len()) {
            return Ticks {
                values,
                format: TickFormat::Log10,
            };
        }
    }
    // Less than one decade without enough 1-2-5 ticks, or very many decades:
    // fall back to evenly spaced ticks in log space, still printed as x.
    let lin = nice_ticks(lo, hi, max_ticks);
    Ticks {
        values: lin.values,
        format: TickFormat::Log10,
    }
}

/// Text of one tick value.
pub(crate) fn format_tick(v: f64, format: TickFormat) -> String {
    match format {
        TickFormat::Fixed(d) => clean_negative_zero(format!("{v:.d$}")),
        TickFormat::Scientific(d) => format!("{v:.d$e}"),
        TickFormat::Log10 => format_significant(portable::powf(10f64, v), 3),
    }
}

/// `v` with at most `sig` significant digits and no trailing zeros
/// (0.5, 2, 1000, 1.5e-5).
pub(crate) fn format_significant(v: f64, sig: usize) -> String {
    if v == 0.0 || !v.is_finite() {
        return format!("{v}");
    }
    let lead = portable::log10(v.abs()).floor() as i32;
    if !(-4..6).contains(&lead) {
        let d = sig.saturating_sub(1);
        let s = format!("{v:.d$e}");
        // Trim mantissa zeros: "1.50e-5" -> "1.5e-5".
        return match s.split_once('e') {
            Some((m, e)) if m.contains('.') => {
                format!("{}e{e}", m.trim_end_matches('0').trim_end_matches('.'))
            }
            _ => s,
        };
    }
    let decimals = (sig as i32 - 1 - lead).max(0) as usize;
    let s = format!("{v:.decimals$}");
    let s = if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    };
    clean_negative_zero(s)
}

fn clean_negative_zero(s: String) -> String {
    if s.starts_with('-') && s[1..].chars().all(|c| c == '0' || c == '.') {
        s[1..].to_string()
    } else {
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finite_bounds_skips_nan_and_infinity() {
        let b = finite_bounds([f64::NAN, 3.0, -2.0, f64::INFINITY, 7.5, f64::NEG_INFINITY]);
        assert_eq!(b, Some((-2.0, 7.5)));
        assert_eq!(finite_bounds([f64::NAN, f64::NAN]), None);
        assert_eq!(finite_bounds(std::iter::empty()), None);
    }

    #[test]
    fn padded_range_adds_five_percent_per_side() {
        // span 10 -> 0.5 each side.
        assert_eq!(padded_range(Some((0.0, 10.0))), (-0.5, 10.5));
    }

    #[test]
    fn padded_range_handles_constant_and_empty() {
        assert_eq!(padded_range(Some((0.0, 0.0))), (-1.0, 1.0));
        // 10 % of |5| = 0.5.
        assert_eq!(padded_range(Some((5.0, 5.0))), (4.5, 5.5));
        assert_eq!(padded_range(None), (0.0, 1.0));
    }

    #[test]
    fn equal_scale_widens_the_narrow_axis_only() {
        // 100 m x 2 m on 800 x 400 px: x needs 0.125 m/px, y only 0.005, so
        // y widens to 400 * 0.125 = 50 m about its centre 1 m.
        let (x, y) = equal_scale_ranges((0.0, 100.0), (0.0, 2.0), (800, 400));
        assert_eq!(x, (0.0, 100.0));
        assert!(
            (y.0 - (-24.0)).abs() < 1e-12 && (y.1 - 26.0).abs() < 1e-12,
            "{y:?}"
        );
        let per_px_x = (x.1 - x.0) / 800.0;
        let per_px_y = (y.1 - y.0) / 400.0;
        assert!((per_px_x - per_px_y).abs() < 1e-15);
    }

    #[test]
    fn equal_scale_widens_x_for_a_tall_path() {
        // 10 m wide, 90 m tall on 600 x 600 px -> both 90 m, x centred on 5.
        let (x, y) = equal_scale_ranges((0.0, 10.0), (-45.0, 45.0), (600, 600));
        assert_eq!(y, (-45.0, 45.0));
        assert_eq!(x, (-40.0, 50.0));
    }

    #[test]
    fn equal_scale_contains_input_for_many_shapes() {
        for &(xs, ys, px) in &[
            ((-3.0, 7.0), (1.0, 1.5), (731u32, 517u32)),
            ((0.0, 1e-3), (0.0, 5.0), (300, 900)),
            ((-1e4, 1e4), (2.0, 3.0), (1000, 1)),
        ] {
            let (x, y) = equal_scale_ranges(xs, ys, px);
            assert!(x.0 <= xs.0 && x.1 >= xs.1 && y.0 <= ys.0 && y.1 >= ys.1);
            let rx = (x.1 - x.0) / f64::from(px.0);
            let ry = (y.1 - y.0) / f64::from(px.1);
            assert!((rx - ry).abs() <= 1e-12 * rx.max(ry), "{rx} vs {ry}");
        }
    }

    #[test]
    fn nice_ticks_unit_steps() {
        // 0..10 with at most 6 ticks: raw step 2 -> 0,2,...,10.
        let t = nice_ticks(0.0, 10.0, 6);
        assert_eq!(t.values, vec![0.0, 2.0, 4.0, 6.0, 8.0, 10.0]);
        assert_eq!(t.labels(), vec!["0", "2", "4", "6", "8", "10"]);
    }

    #[test]
    fn nice_ticks_quarter_steps_get_a_decimal() {
        // -0.55..0.55, at most 6 ticks: raw 0.22 -> step 0.25 (2 decimals).
        let t = nice_ticks(-0.55, 0.55, 6);
        assert_eq!(t.values, vec![-0.5, -0.25, 0.0, 0.25, 0.5]);
        assert_eq!(t.labels(), vec!["-0.50", "-0.25", "0.00", "0.25", "0.50"]);
    }

    #[test]
    fn quarter_steps_above_ten_print_as_integers() {
        // -3..63 with at most 4 ticks: raw 66/3 = 22 -> step 2.5 x 10 = 25.
        let t = nice_ticks(-3.0, 63.0, 4);
        assert_eq!(t.labels(), vec!["0", "25", "50"]);
    }

    #[test]
    fn at_least_two_ticks_when_one_step_barely_fits() {
        // At most 3 ticks: raw 0.0075 -> step 0.01 -> only 0 in range.
        assert_eq!(nice_ticks(-0.0075, 0.0075, 3).values, vec![0.0]);
        // 4 ticks: raw 0.005 -> step 0.005 -> -0.005, 0, 0.005.
        let t = nice_ticks_at_least_two(-0.0075, 0.0075, 3);
        assert_eq!(t.labels(), vec!["-0.005", "0.000", "0.005"]);
    }

    #[test]
    fn nice_ticks_never_exceed_the_request() {
        for &(lo, hi) in &[(0.0, 1.0), (-3.3, 17.9), (1e-7, 3e-7), (999.0, 1001.0)] {
            for n in 2..=10 {
                let t = nice_ticks(lo, hi, n);
                assert!(t.values.len() <= n, "{lo}..{hi} n={n}: {:?}", t.values);
                assert!(t
                    .values
                    .iter()
                    .all(|v| *v >= lo - 1e-12 && *v <= hi + 1e-12));
            }
        }
    }

    #[test]
    fn tiny_and_huge_values_print_in_scientific() {
        let t = nice_ticks(0.0, 3e-6, 4);
        assert_eq!(t.labels(), vec!["0e0", "1e-6", "2e-6", "3e-6"]);
        let t = nice_ticks(0.0, 3e7, 4);
        assert_eq!(t.labels(), vec!["0e0", "1e7", "2e7", "3e7"]);
    }

    #[test]
    fn log_ticks_use_swept_values_when_few() {
        let data: Vec<f64> = [1.0f64, 2.0, 4.0, 8.0]
            .iter()
            .map(|v| portable::log10(*v))
            .collect();
        let t = log_ticks(-0.1, 1.0, &data, 8);
        assert_eq!(t.labels(), vec!["1", "2", "4", "8"]);
    }

    #[test]
    fn log_ticks_fall_back_to_1_2_5() {
        // 30 swept values from 0.01 to 100: too many -> decade ticks.
        let data: Vec<f64> = (0..30).map(|i| -2.0 + 4.0 * f64::from(i) / 29.0).collect();
        let t = log_ticks(-2.0, 2.0, &data, 6);
        assert_eq!(t.labels(), vec!["0.01", "0.1", "1", "10", "100"]);
    }

    #[test]
    fn significant_formatting() {
        assert_eq!(format_significant(0.5, 3), "0.5");
        assert_eq!(format_significant(2.0, 3), "2");
        assert_eq!(format_significant(1000.0, 3), "1000");
        assert_eq!(format_significant(1.35, 3), "1.35");
        assert_eq!(format_significant(1.5e-5, 3), "1.5e-5");
        assert_eq!(format_significant(2.5e7, 3), "2.5e7");
    }

    #[test]
    fn negative_zero_prints_as_zero() {
        assert_eq!(format_tick(-0.0, TickFormat::Fixed(2)), "0.00");
        assert_eq!(format_tick(-0.001, TickFormat::Fixed(1)), "0.0");
    }
}
