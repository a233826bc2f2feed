//! Pixel layout, decided before anything is drawn: the header (caption and
//! shared legend) and, per panel, the margins and label areas sized from the
//! measured tick strings, so no label is clipped; the map's equal scale is
//! computed from the exact plotting-area size that results.

use plotters::style::FontDesc;

use crate::font;
use crate::scale::{self, Ticks};
use crate::PlotError;

/// Tick labels, em [px]. At least 14 px so a printed figure stays legible.
pub(crate) const TICK_EM: f64 = 14.0;
/// Axis descriptions ("t [s]"), em [px].
pub(crate) const DESC_EM: f64 = 15.0;
/// Panel titles (bold), em [px].
pub(crate) const TITLE_EM: f64 = 15.0;
/// Legend text, em [px].
pub(crate) const LEGEND_EM: f64 = 15.0;
/// Caption, em [px].
pub(crate) const CAPTION_EM: f64 = 16.0;
/// In-panel notes ("no data"), em [px].
pub(crate) const NOTE_EM: f64 = 14.0;
/// Tick mark length [px]; plotters puts tick labels 2× this from the axis.
pub(crate) const TICK_MARK_PX: u32 = 5;
/// Width of a legend sample (line stub or marker) [px].
pub(crate) const LEGEND_SAMPLE_PX: u32 = 40;

/// SVG viewers draw our text with their own sans-serif, which may be wider
/// than DejaVu's measured width; label areas get this much slack.
const TEXT_SLACK: f64 = 1.15;
/// Smallest plotting area a panel may have [px].
const MIN_PLOT_PX: (u32, u32) = (60, 40);
/// Outer margin of the whole figure [px]: nothing is drawn there, which the
/// tests use to show nothing is clipped at the image border.
pub(crate) const FIGURE_MARGIN_PX: u32 = 8;

/// Height of one line of text of em `em` [px].
pub(crate) fn line_height(em: f64) -> u32 {
    (em * 1.4).ceil() as u32
}

fn slack(w: u32) -> u32 {
    (f64::from(w) * TEXT_SLACK).ceil() as u32
}

/// One legend entry as laid out: what to draw and how wide its text is.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct LegendItem<S> {
    /// What the sample looks like (a series style, a sweep line look).
    pub(crate) sample: S,
    /// Legend text.
    pub(crate) label: String,
    /// Width of the whole entry, sample + gap + text + spacing [px].
    pub(crate) width_px: u32,
}

/// The caption lines and legend rows above the panels.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Header<S> {
    /// Caption, wrapped to the figure width.
    pub(crate) caption: Vec<String>,
    /// Legend entries, wrapped into centred rows.
    pub(crate) legend: Vec<Vec<LegendItem<S>>>,
    /// Total height [px], including the figure's top margin.
    pub(crate) height_px: u32,
}

/// Wrap the caption and flow the legend entries into rows across `width_px`.
pub(crate) fn plan_header<S>(
    width_px: u32,
    caption: &str,
    entries: Vec<(S, String)>,
) -> Result<Header<S>, PlotError> {
    let usable = width_px.saturating_sub(2 * FIGURE_MARGIN_PX + 8);
    // Wrap at a width reduced by the SVG slack so the SVG caption fits too.
    let cap_font = font::regular(CAPTION_EM);
    let caption = font::wrap(&cap_font, caption, (f64::from(usable) / TEXT_SLACK) as u32)?;
    let leg_font = font::regular(LEGEND_EM);
    let mut rows: Vec<Vec<LegendItem<S>>> = Vec::new();
    let mut row_w = 0;
    for (sample, label) in entries {
        let w = LEGEND_SAMPLE_PX + 8 + slack(font::width_px(&leg_font, &label)?) + 28;
        if rows.is_empty() || (row_w + w > usable && row_w > 0) {
            rows.push(Vec::new());
            row_w = 0;
        }
        row_w += w;
        if let Some(row) = rows.last_mut() {
            row.push(LegendItem {
                sample,
                label,
                width_px: w,
            });
        }
    }
    let mut h = FIGURE_MARGIN_PX + 4;
    h += caption.len() as u32 * line_height(CAPTION_EM);
    if !rows.is_empty() {
        h += 4 + rows.len() as u32 * line_height(LEGEND_EM);
    }
    // Gap so the first panel title does not touch the legend.
    h += 12;
    Ok(Header {
        caption,
        legend: rows,
        height_px: h,
    })
}

/// Whether the two axes must share one scale.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Aspect {
    /// Each axis fits its data.
    Free,
    /// Same data units per pixel on x and y (maps).
    Equal,
}

/// How x ticks are chosen.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum XTickRule {
    /// Nice 1-2-2.5-5 steps.
    Nice,
    /// The plot coordinate is log10(x); these are the data's log10 values.
    Log(Vec<f64>),
    /// Given positions and names (categories).
    Given(Vec<(f64, String)>),
}

/// One axis: range in plot coordinates, tick positions and their text.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct AxisPlan {
    /// Displayed range (lo, hi).
    pub(crate) range: (f64, f64),
    /// Tick positions.
    pub(crate) ticks: Vec<f64>,
    /// Tick text, one per position.
    pub(crate) labels: Vec<String>,
}

impl AxisPlan {
    /// Text of the tick at `v` (plotters hands back our own key points).
    pub(crate) fn label_at(&self, v: f64) -> String {
        self.ticks
            .iter()
            .position(|t| *t == v)
            .and_then(|i| self.labels.get(i).cloned())
            .unwrap_or_default()
    }
}

/// Everything needed to draw one panel's frame inside its cell.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct FramePlan {
    /// Title lines (bold), centred at the top of the cell.
    pub(crate) title: Vec<String>,
    /// Note lines (grey) under the title, e.g. which series had no data.
    pub(crate) note: Vec<String>,
    /// x-axis description.
    pub(crate) x_label: String,
    /// y-axis description.
    pub(crate) y_label: String,
    /// x axis.
    pub(crate) x: AxisPlan,
    /// y axis.
    pub(crate) y: AxisPlan,
    /// Cell margins (top, bottom, left, right) [px]; top includes the title.
    pub(crate) margin: (u32, u32, u32, u32),
    /// Height of the x label area (ticks + description) [px].
    pub(crate) x_area_px: u32,
    /// Width of the y label area [px].
    pub(crate) y_area_px: u32,
    /// Size of the plotting area that results [px].
    pub(crate) plot_px: (u32, u32),
    /// Height of title and note lines [px].
    pub(crate) title_px: u32,
}

/// The inputs of one panel's layout.
#[derive(Debug, Clone)]
pub(crate) struct FrameRequest<'a> {
    /// Panel index, for errors.
    pub(crate) index: usize,
    /// Cell size [px].
    pub(crate) cell_px: (u32, u32),
    /// Title (may be empty).
    pub(crate) title: &'a str,
    /// Note under the title (may be empty); kept out of the plotting area so
    /// it never hides data.
    pub(crate) note: &'a str,
    /// x-axis description.
    pub(crate) x_label: &'a str,
    /// y-axis description.
    pub(crate) y_label: &'a str,
    /// x range before any equal-scale widening (already padded).
    pub(crate) x_range: (f64, f64),
    /// y range before any equal-scale widening (already padded).
    pub(crate) y_range: (f64, f64),
    /// How x ticks are chosen.
    pub(crate) x_rule: &'a XTickRule,
    /// Free or equal scale.
    pub(crate) aspect: Aspect,
    /// Lower bound on the y label area [px], to align a grid column.
    pub(crate) min_y_area_px: u32,
    /// Lower bound on the title + note height [px], to align a grid row.
    pub(crate) min_title_px: u32,
}

fn max_width(font: &FontDesc<'_>, labels: &[String]) -> Result<u32, PlotError> {
    labels
        .iter()
        .try_fold(0, |m, l| Ok(m.max(font::width_px(font, l)?)))
}

fn axis(range: (f64, f64), ticks: Ticks) -> AxisPlan {
    AxisPlan {
        range,
        labels: ticks.labels(),
        ticks: ticks.values,
    }
}

/// x ticks for the available width: the most ticks whose labels still fit
/// side by side with 16 px between them.
fn plan_x(
    range: (f64, f64),
    rule: &XTickRule,
    plot_w: u32,
    font: &FontDesc<'_>,
) -> Result<AxisPlan, PlotError> {
    if let XTickRule::Given(given) = rule {
        let (ticks, labels) = given
            .iter()
            .filter(|(p, _)| *p >= range.0 && *p <= range.1)
            .map(|(p, s)| (*p, s.clone()))
            .unzip();
        return Ok(AxisPlan {
            range,
            ticks,
            labels,
        });
    }
    let most = (plot_w / 75).clamp(2, 10) as usize;
    let mut last = None;
    for n in (2..=most).rev() {
        let ticks = match rule {
            XTickRule::Log(data) => scale::log_ticks(range.0, range.1, data, n),
            _ => scale::nice_ticks_at_least_two(range.0, range.1, n),
        };
        let plan = axis(range, ticks);
        let need: u32 = plan
            .labels
            .iter()
            .map(|l| font::width_px(font, l).map(|w| slack(w) + 16))
            .sum::<Result<u32, PlotError>>()?;
        let fits = need <= plot_w;
        last = Some(plan);
        if fits {
            break;
        }
    }
    Ok(last.unwrap_or_else(|| axis(range, scale::nice_ticks(range.0, range.1, 2))))
}

/// Refuses a range that cannot be plotted: values near ±f64::MAX overflow
/// once padded, and nothing sensible can be printed or mapped then.
fn check_ranges(req: &FrameRequest<'_>) -> Result<(), PlotError> {
    for (axis, (lo, hi)) in [("x", req.x_range), ("y", req.y_range)] {
        if !(lo.is_finite() && hi.is_finite() && (hi - lo).is_finite() && lo < hi) {
            return Err(PlotError::UnplottableRange {
                panel: req.index,
                axis,
                lo,
                hi,
            });
        }
    }
    Ok(())
}

/// Lay out one panel: title, tick labels and axis descriptions get the room
/// their measured text needs; for [`Aspect::Equal`] the ranges are widened
/// for the exact plotting area that results (iterated, since wider tick
/// labels shrink the area and the area sets the ranges).
pub(crate) fn plan_frame(req: &FrameRequest<'_>) -> Result<FramePlan, PlotError> {
    check_ranges(req)?;
    let (cell_w, cell_h) = req.cell_px;
    let title_font = font::bold(TITLE_EM);
    let tick_font = font::regular(TICK_EM);
    let title = font::wrap(
        &title_font,
        req.title,
        (f64::from(cell_w.saturating_sub(12)) / TEXT_SLACK) as u32,
    )?;
    let note = font::wrap(
        &font::regular(NOTE_EM),
        req.note,
        (f64::from(cell_w.saturating_sub(12)) / TEXT_SLACK) as u32,
    )?;
    let gap = if title.is_empty() && note.is_empty() {
        0
    } else {
        2
    };
    let title_h = (title.len() as u32 * line_height(TITLE_EM)
        + note.len() as u32 * line_height(NOTE_EM)
        + gap)
        .max(req.min_title_px);
    let tick_h = line_height(TICK_EM);
    let desc_h = line_height(DESC_EM);
    // Top: room for half of the highest y tick label above the frame.
    // Bottom: a gap to the next row's title.
    let (mt, mb, ml) = (title_h + tick_h / 2 + 4, 10, 4);
    let x_area = 2 * TICK_MARK_PX
        + tick_h
        + if req.x_label.is_empty() {
            2
        } else {
            desc_h + 2
        };
    let desc_w = if req.y_label.is_empty() {
        2
    } else {
        desc_h + 4
    };

    let ph = i64::from(cell_h) - i64::from(mt + mb + x_area);
    let too_small = |pw: i64, ph: i64| PlotError::PlotAreaTooSmall {
        panel: req.index,
        width_px: pw,
        height_px: ph,
    };
    if ph < i64::from(MIN_PLOT_PX.1) {
        return Err(too_small(i64::from(cell_w) - i64::from(ml), ph));
    }
    let ph = ph as u32;
    let y_max_ticks = (ph / 45).clamp(2, 10) as usize;

    let mut ya = req.min_y_area_px;
    let mut mr = 12;
    let mut x_range = req.x_range;
    let mut y_range = req.y_range;
    let mut pw = 0;
    let mut x = None;
    let mut y = None;
    // Each pass only ever widens the y label area and right margin, so the
    // loop settles; 6 passes are far more than the 2 it takes in practice.
    for _ in 0..6 {
        let w = i64::from(cell_w) - i64::from(ml + mr + ya);
        if w < i64::from(MIN_PLOT_PX.0) {
            return Err(too_small(w, i64::from(ph)));
        }
        pw = w as u32;
        if req.aspect == Aspect::Equal {
            (x_range, y_range) = scale::equal_scale_ranges(req.x_range, req.y_range, (pw, ph));
        }
        let y_plan = axis(
            y_range,
            scale::nice_ticks_at_least_two(y_range.0, y_range.1, y_max_ticks),
        );
        let x_plan = plan_x(x_range, req.x_rule, pw, &tick_font)?;
        let need_ya = slack(max_width(&tick_font, &y_plan.labels)?) + 2 * TICK_MARK_PX + 4 + desc_w;
        let last_w = x_plan
            .labels
            .last()
            .map(|l| font::width_px(&tick_font, l))
            .transpose()?
            .unwrap_or(0);
        let need_mr = (slack(last_w) / 2 + 6).max(12);
        x = Some(x_plan);
        y = Some(y_plan);
        if need_ya <= ya && need_mr <= mr {
            break;
        }
        ya = ya.max(need_ya);
        mr = mr.max(need_mr);
    }
    let (Some(x), Some(y)) = (x, y) else {
        return Err(too_small(0, i64::from(ph)));
    };
    Ok(FramePlan {
        title,
        note,
        x_label: req.x_label.to_string(),
        y_label: req.y_label.to_string(),
        x,
        y,
        margin: (mt, mb, ml, mr),
        x_area_px: x_area,
        y_area_px: ya,
        plot_px: (pw, ph),
        title_px: title_h,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn req(cell: (u32, u32), aspect: Aspect, rule: &XTickRule) -> FrameRequest<'_> {
        FrameRequest {
            index: 0,
            cell_px: cell,
            title: "x position",
            note: "",
            x_label: "t [s]",
            y_label: "x [m]",
            x_range: (-5.0, 105.0),
            y_range: (-0.3, 2.2),
            x_rule: rule,
            aspect,
            min_y_area_px: 0,
            min_title_px: 0,
        }
    }

    #[test]
    fn plot_area_is_what_the_cell_leaves() {
        font::ensure_registered().unwrap();
        let rule = XTickRule::Nice;
        let p = plan_frame(&req((500, 330), Aspect::Free, &rule)).unwrap();
        let (mt, mb, ml, mr) = p.margin;
        assert_eq!(p.plot_px.0, 500 - ml - mr - p.y_area_px);
        assert_eq!(p.plot_px.1, 330 - mt - mb - p.x_area_px);
        // Free aspect keeps the requested ranges.
        assert_eq!(p.x.range, (-5.0, 105.0));
        assert_eq!(p.y.range, (-0.3, 2.2));
    }

    #[test]
    fn y_label_area_holds_the_widest_tick_label_and_description() {
        font::ensure_registered().unwrap();
        let rule = XTickRule::Nice;
        let p = plan_frame(&req((500, 330), Aspect::Free, &rule)).unwrap();
        let f = font::regular(TICK_EM);
        let widest =
            p.y.labels
                .iter()
                .map(|l| font::width_px(&f, l).unwrap())
                .max()
                .unwrap();
        assert!(p.y_area_px >= widest + 2 * TICK_MARK_PX + line_height(DESC_EM));
    }

    #[test]
    fn equal_aspect_gives_equal_units_per_pixel() {
        font::ensure_registered().unwrap();
        let rule = XTickRule::Nice;
        let p = plan_frame(&req((884, 800), Aspect::Equal, &rule)).unwrap();
        let per_px_x = (p.x.range.1 - p.x.range.0) / f64::from(p.plot_px.0);
        let per_px_y = (p.y.range.1 - p.y.range.0) / f64::from(p.plot_px.1);
        assert!(
            (per_px_x - per_px_y).abs() < 1e-12 * per_px_x,
            "{per_px_x} vs {per_px_y}"
        );
        // The long axis (x, 110 m) keeps its range; y widens about 0.95 m.
        assert!((p.x.range.0 + 5.0).abs() < 1e-9 && (p.x.range.1 - 105.0).abs() < 1e-9);
        assert!((0.5 * (p.y.range.0 + p.y.range.1) - 0.95).abs() < 1e-12);
    }

    #[test]
    fn tiny_cells_are_a_typed_error() {
        font::ensure_registered().unwrap();
        let rule = XTickRule::Nice;
        let e = plan_frame(&req((120, 330), Aspect::Free, &rule)).unwrap_err();
        assert!(
            matches!(e, PlotError::PlotAreaTooSmall { panel: 0, width_px, .. } if width_px < 60)
        );
        let e = plan_frame(&req((500, 90), Aspect::Free, &rule)).unwrap_err();
        assert!(matches!(e, PlotError::PlotAreaTooSmall { height_px, .. } if height_px < 40));
    }

    #[test]
    fn overflowing_ranges_are_a_typed_error() {
        font::ensure_registered().unwrap();
        let rule = XTickRule::Nice;
        let mut r = req((500, 330), Aspect::Free, &rule);
        r.y_range = scale::padded_range(Some((-f64::MAX, f64::MAX)));
        let e = plan_frame(&r).unwrap_err();
        assert!(
            matches!(e, PlotError::UnplottableRange { axis: "y", .. }),
            "{e}"
        );
    }

    #[test]
    fn legend_wraps_into_rows() {
        font::ensure_registered().unwrap();
        let entries: Vec<((), String)> = (0..12).map(|i| ((), format!("estimator {i}"))).collect();
        let h = plan_header(600, "caption", entries).unwrap();
        assert!(h.legend.len() > 1);
        for row in &h.legend {
            let w: u32 = row.iter().map(|e| e.width_px).sum();
            assert!(
                w <= 600 - 2 * FIGURE_MARGIN_PX || row.len() == 1,
                "row {w}px"
            );
        }
        assert_eq!(h.legend.iter().map(Vec::len).sum::<usize>(), 12);
    }
}
