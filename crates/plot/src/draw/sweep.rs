//! The sweep figure: one panel per metric, a line per estimator with its 95 %
//! CI band, over the swept axis.

use super::*;

/// One sweep line, validated and in plot coordinates, sorted by x.
struct PlotLine {
    color: RGBColor,
    shape: Shape,
    /// (x_plot, mean, Some((lo, hi)) when the CI is finite).
    points: Vec<PlotPoint>,
}

/// Metric against swept parameter.
pub(crate) struct SweepFigure {
    header: Header<Sample>,
    cell: Rect,
    frame: FramePlan,
    lines: Vec<PlotLine>,
    pub(super) reference: Option<f64>,
    pub(super) notes: PanelNotes,
}

impl SweepFigure {
    pub(crate) fn plan(
        caption: &str,
        x_label: &str,
        y_label: &str,
        lines: &[SweepLine],
        reference: Option<(&str, f64)>,
        x_axis: &SweepAxis,
        size_px: (u32, u32),
    ) -> Result<Self, PlotError> {
        crate::output::validate_size(size_px)?;
        font::ensure_registered()?;
        if let SweepAxis::Categorical(cats) = x_axis {
            if cats.is_empty() {
                return Err(PlotError::NoCategories);
            }
            if let Some((p, name)) = cats.iter().find(|(p, _)| !p.is_finite()) {
                return Err(PlotError::NonFiniteCategory {
                    name: name.clone(),
                    position: *p,
                });
            }
        }
        let log = matches!(x_axis, SweepAxis::Log10);
        let plot_lines = plot_lines(lines, log)?;
        let reference_y = reference.map(|r| r.1).filter(|y| y.is_finite());

        let all = || plot_lines.iter().flat_map(|l| l.points.iter());
        let xb = finite_bounds(all().map(|p| p.0));
        let yb = finite_bounds(all().flat_map(|p| {
            let (lo, hi) = p.2.unwrap_or((p.1, p.1));
            [p.1, lo, hi]
        }));
        let yb = merge_bounds(yb, reference_y.map(|y| (y, y)));
        let (x_range, rule) = match x_axis {
            SweepAxis::Linear => (padded_range(xb), XTickRule::Nice),
            SweepAxis::Log10 => {
                let data: Vec<f64> = all().map(|p| p.0).collect();
                (padded_range(xb), XTickRule::Log(data))
            }
            SweepAxis::Categorical(cats) => {
                let mut pos: Vec<f64> = cats.iter().map(|c| c.0).collect();
                pos.sort_by(f64::total_cmp);
                let half = pos
                    .windows(2)
                    .map(|w| w[1] - w[0])
                    .filter(|d| *d > 0.0)
                    .fold(f64::INFINITY, f64::min);
                let half = if half.is_finite() { 0.5 * half } else { 0.5 };
                let cb = finite_bounds(pos.iter().copied());
                let (lo, hi) = merge_bounds(cb, xb).unwrap_or((0.0, 0.0));
                ((lo - half, hi + half), XTickRule::Given(cats.clone()))
            }
        };
        let notes = PanelNotes {
            no_data: xb.is_none(),
            empty_series: lines
                .iter()
                .zip(&plot_lines)
                .filter(|(_, p)| p.points.is_empty())
                .map(|(l, _)| l.label.clone())
                .collect(),
        };
        let mut entries: Vec<(Sample, String)> = lines
            .iter()
            .zip(&plot_lines)
            .map(|(l, p)| {
                (
                    Sample::Sweep {
                        color: p.color,
                        shape: p.shape,
                    },
                    l.label.clone(),
                )
            })
            .collect();
        if let (Some((label, _)), Some(_)) = (reference, reference_y) {
            entries.push((Sample::Series(SeriesStyle::Reference), label.to_string()));
        }
        let header = plan_header(size_px.0, caption, entries)?;
        let cell = body_rect(size_px, &header);
        let frame = plan_frame(&FrameRequest {
            index: 0,
            cell_px: (cell.2, cell.3),
            title: "",
            note: &notes.title_note(),
            x_label,
            y_label,
            x_range,
            y_range: padded_range(yb),
            x_rule: &rule,
            aspect: Aspect::Free,
            min_y_area_px: 0,
            min_title_px: 0,
        })?;
        Ok(Self {
            header,
            cell,
            frame,
            lines: plot_lines,
            reference: reference_y,
            notes,
        })
    }
}

/// The lines in plot coordinates (log10 x on a log axis), sorted by x:
/// points without a finite x and mean are left out, a CI only kept when
/// finite; a reversed CI or a non-positive x on a log axis is an error.
fn plot_lines(lines: &[SweepLine], log: bool) -> Result<Vec<PlotLine>, PlotError> {
    let mut plot_lines = Vec::with_capacity(lines.len());
    for (i, line) in lines.iter().enumerate() {
        let mut points = Vec::with_capacity(line.points.len());
        for &(x, mean, lo, hi) in &line.points {
            if lo.is_finite() && hi.is_finite() && lo > hi {
                return Err(PlotError::CiOutOfOrder {
                    line: line.label.clone(),
                    x,
                    ci_low: lo,
                    ci_high: hi,
                });
            }
            if log && x.is_finite() && x <= 0.0 {
                return Err(PlotError::NonPositiveLogX {
                    line: line.label.clone(),
                    x,
                });
            }
            if !(x.is_finite() && mean.is_finite()) {
                continue;
            }
            let xp = if log { portable::log10(x) } else { x };
            let ci = (lo.is_finite() && hi.is_finite()).then_some((lo, hi));
            points.push((xp, mean, ci));
        }
        points.sort_by(|a, b| a.0.total_cmp(&b.0));
        plot_lines.push(PlotLine {
            color: SWEEP_RGB[i % SWEEP_RGB.len()],
            shape: SWEEP_SHAPES[i % SWEEP_SHAPES.len()],
            points,
        });
    }
    Ok(plot_lines)
}

impl Figure for SweepFigure {
    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        target: Target,
    ) -> Result<(), PlotError> {
        let chart = draw_page_and_frame(root, target, &self.header, self.cell, &self.frame)?;
        let (x0, x1) = self.frame.x.range;
        if let Some(y) = self.reference {
            let a = chart.backend_coord(&(x0, y));
            let b = chart.backend_coord(&(x1, y));
            polyline(root, target, &[a, b], REFERENCE_RGB, 2, Dash::Dotted)?;
        }
        // Lines sharing an x are spread sideways so their bars stay apart:
        // 7 px apart, or less when neighbouring x values are close.
        let mut xs: Vec<i32> = self
            .lines
            .iter()
            .flat_map(|l| l.points.iter().map(|p| chart.backend_coord(&(p.0, 0.0)).0))
            .collect();
        xs.sort_unstable();
        xs.dedup();
        let min_gap = xs.windows(2).map(|w| w[1] - w[0]).min().unwrap_or(i32::MAX);
        let k = self.lines.len().max(1) as i32;
        let step = 7.min(min_gap.saturating_mul(2) / (3 * k)).max(0);
        for (i, line) in self.lines.iter().enumerate() {
            let dx = step * (2 * i as i32 - (k - 1)) / 2;
            let px = |x: f64, y: f64| {
                let (a, b) = chart.backend_coord(&(x, y));
                (a + dx, b)
            };
            let path: Vec<(i32, i32)> = line.points.iter().map(|p| px(p.0, p.1)).collect();
            polyline(root, target, &path, line.color, 2, Dash::Solid)?;
            for &(x, mean, ci) in &line.points {
                if let Some((lo, hi)) = ci {
                    let (bx, by_lo) = px(x, lo);
                    let (_, by_hi) = px(x, hi);
                    for seg in [
                        [(bx, by_lo), (bx, by_hi)],
                        [(bx - 4, by_lo), (bx + 4, by_lo)],
                        [(bx - 4, by_hi), (bx + 4, by_hi)],
                    ] {
                        polyline(root, target, &seg, line.color, 2, Dash::Solid)?;
                    }
                }
                marker(root, px(x, mean), line.shape, line.color, 4)?;
            }
        }
        draw_no_data(&chart, &self.notes)
    }
}
