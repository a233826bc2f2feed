//! The figure kinds: planning (pure, validated, all sizes known) and drawing
//! (the same code for the PNG and the SVG backend).

use std::ops::Range;
use vdbench_types::portable;

use plotters::coord::ranged1d::{DefaultFormatting, KeyPointHint, Ranged};
use plotters::coord::Shift;
use plotters::element::{Circle, DashedPathElement, PathElement, Polygon, Rectangle};
use plotters::prelude::{Cartesian2d, ChartBuilder, ChartContext, DrawingArea, DrawingBackend};
use plotters::style::text_anchor::{HPos, Pos, VPos};
use plotters::style::{Color, RGBColor, ShapeStyle, BLACK, TRANSPARENT, WHITE};

use crate::layout::{
    line_height, plan_frame, plan_header, Aspect, FramePlan, FrameRequest, Header, XTickRule,
    CAPTION_EM, DESC_EM, FIGURE_MARGIN_PX, LEGEND_EM, LEGEND_SAMPLE_PX, NOTE_EM, TICK_EM,
    TICK_MARK_PX, TITLE_EM,
};
use crate::output::{draw_err, Figure, Target};
use crate::scale::{finite_bounds, merge_bounds, padded_range};
use crate::{font, Mark, Panel, PlotError, Series, SeriesStyle, SweepAxis, SweepLine};

/// Thesis colours (SPEC §8): truth black, measurements red, estimate green.
const TRUTH_RGB: RGBColor = RGBColor(0, 0, 0);
const MEASUREMENT_RGB: RGBColor = RGBColor(220, 30, 30);
const ESTIMATE_RGB: RGBColor = RGBColor(0, 150, 0);
const SECONDARY_RGB: RGBColor = RGBColor(30, 90, 220);
const REFERENCE_RGB: RGBColor = RGBColor(120, 120, 120);
const GRID_RGB: RGBColor = RGBColor(225, 225, 225);
const NOTE_RGB: RGBColor = RGBColor(90, 90, 90);

/// Sweep lines: the Okabe–Ito palette (distinguishable with colour-blindness),
/// each colour paired with its own marker shape so grey prints still work.
const SWEEP_RGB: [RGBColor; 7] = [
    RGBColor(0, 114, 178),
    RGBColor(213, 94, 0),
    RGBColor(0, 158, 115),
    RGBColor(204, 121, 167),
    RGBColor(230, 159, 0),
    RGBColor(86, 180, 233),
    RGBColor(0, 0, 0),
];
const SWEEP_SHAPES: [Shape; 5] = [
    Shape::Circle,
    Shape::Square,
    Shape::Triangle,
    Shape::Diamond,
    Shape::InvertedTriangle,
];

type Chart<'a, DB> = ChartContext<'a, DB, Cartesian2d<TickedAxis, TickedAxis>>;

/// A linear axis whose tick marks (and grid lines) are exactly the planned
/// ones, so the label areas sized from those tick strings always fit.
#[derive(Debug, Clone)]
struct TickedAxis {
    range: (f64, f64),
    ticks: Vec<f64>,
}

impl Ranged for TickedAxis {
    type FormatOption = DefaultFormatting;
    type ValueType = f64;

    /// The same mapping as plotters' own f64 axis.
    fn map(&self, v: &f64, limit: (i32, i32)) -> i32 {
        let (lo, hi) = self.range;
        let span = f64::from(limit.1 - limit.0);
        if hi == lo || span == 0.0 {
            return limit.0 + (limit.1 - limit.0) / 2;
        }
        let t = (v - lo) / (hi - lo);
        if span > 0.0 {
            limit.0 + (span * t + 1e-3).floor() as i32
        } else {
            limit.0 + (span * t - 1e-3).ceil() as i32
        }
    }

    fn key_points<H: KeyPointHint>(&self, hint: H) -> Vec<f64> {
        // Bold points only: no light mesh lines between the ticks.
        if hint.weight().allow_light_points() {
            Vec::new()
        } else {
            self.ticks.clone()
        }
    }

    fn range(&self) -> Range<f64> {
        self.range.0..self.range.1
    }
}

/// Marker shapes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Shape {
    Circle,
    Square,
    Triangle,
    Diamond,
    InvertedTriangle,
}

/// Line patterns.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Dash {
    Solid,
    Dashed,
    Dotted,
}

/// How one thing is drawn, in pixels.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Look {
    Line {
        color: RGBColor,
        width: u32,
        dash: Dash,
    },
    Markers {
        color: RGBColor,
        shape: Shape,
        radius: i32,
    },
}

fn look(style: SeriesStyle) -> Look {
    match style {
        SeriesStyle::Truth => Look::Line {
            color: TRUTH_RGB,
            width: 2,
            dash: Dash::Dashed,
        },
        SeriesStyle::Measurement => Look::Markers {
            color: MEASUREMENT_RGB,
            shape: Shape::Circle,
            radius: 2,
        },
        SeriesStyle::Estimate => Look::Line {
            color: ESTIMATE_RGB,
            width: 2,
            dash: Dash::Solid,
        },
        SeriesStyle::Secondary => Look::Line {
            color: SECONDARY_RGB,
            width: 2,
            dash: Dash::Solid,
        },
        SeriesStyle::Reference => Look::Line {
            color: REFERENCE_RGB,
            width: 2,
            dash: Dash::Dotted,
        },
        SeriesStyle::Custom { rgb, mark } => {
            let color = RGBColor(rgb.0, rgb.1, rgb.2);
            match mark {
                Mark::Line => Look::Line {
                    color,
                    width: 2,
                    dash: Dash::Solid,
                },
                Mark::Markers => Look::Markers {
                    color,
                    shape: Shape::Circle,
                    radius: 2,
                },
            }
        }
    }
}

/// Bottom-to-top drawing order (see [`SeriesStyle`]).
fn z_order(style: SeriesStyle) -> u8 {
    match style {
        SeriesStyle::Measurement => 0,
        SeriesStyle::Custom {
            mark: Mark::Markers,
            ..
        } => 1,
        SeriesStyle::Reference => 2,
        SeriesStyle::Custom {
            mark: Mark::Line, ..
        } => 3,
        SeriesStyle::Secondary => 4,
        SeriesStyle::Estimate => 5,
        SeriesStyle::Truth => 6,
    }
}

/// What a legend entry shows.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Sample {
    /// A panel series style.
    Series(SeriesStyle),
    /// A sweep line: coloured line with a marker.
    Sweep { color: RGBColor, shape: Shape },
}

/// Zero-order hold of samples, for staircase plots (thesis Figs 7, 8): each
/// value is held until the next sample's x, where the line steps.
///
/// `[(0, 1), (1, 3), (2, 2)]` becomes `[(0, 1), (1, 1), (1, 3), (2, 3), (2, 2)]`.
pub fn step_points(samples: &[(f64, f64)]) -> Vec<(f64, f64)> {
    let mut out = Vec::with_capacity(samples.len() * 2);
    for (i, &(x, y)) in samples.iter().enumerate() {
        out.push((x, y));
        if let Some(&(x_next, _)) = samples.get(i + 1) {
            out.push((x_next, y));
        }
    }
    out
}

/// Insert a gap (a NaN point) wherever y jumps by more than `max_jump`
/// between neighbours, so a wrapped angle (ψ in (−π, π], SPEC §1) is not
/// drawn with a vertical line across the panel at each wrap: use
/// `max_jump = π`. A non-finite or negative `max_jump` inserts nothing.
pub fn break_at_jumps(points: &[(f64, f64)], max_jump: f64) -> Vec<(f64, f64)> {
    if !(max_jump >= 0.0 && max_jump.is_finite()) {
        return points.to_vec();
    }
    let mut out = Vec::with_capacity(points.len());
    for (i, &p) in points.iter().enumerate() {
        if let Some(prev) = i.checked_sub(1).map(|j| points[j]) {
            if (p.1 - prev.1).abs() > max_jump {
                out.push((f64::NAN, f64::NAN));
            }
        }
        out.push(p);
    }
    out
}

// ---------------------------------------------------------------- drawing

fn style(color: RGBColor, width: u32) -> ShapeStyle {
    color.stroke_width(width)
}

fn polyline<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    target: Target,
    pts: &[(i32, i32)],
    color: RGBColor,
    width: u32,
    dash: Dash,
) -> Result<(), PlotError> {
    // Repeated pixels add nothing and give plotters' thick-line polygoniser
    // zero-length segments (NaN normals, vertices thrown to the image edge).
    let mut pts = pts.to_vec();
    pts.dedup();
    if let [p] = pts[..] {
        // A lone valid point between gaps: a dot, so it is not lost.
        return area
            .draw(&Circle::new(p, width.max(2), color.filled()))
            .map_err(draw_err);
    }
    if pts.is_empty() {
        return Ok(());
    }
    // Raster: plotters fills a mitred polygon for lines wider than 1 px,
    // which spikes at the sharp turns of noisy data; a width x width brush
    // of 1 px lines has no joins to go wrong. Vector output keeps one path
    // with a real stroke width.
    let (brush, s) = match target {
        Target::Raster => (width.max(1) as i32, style(color, 1)),
        Target::Vector => (1, style(color, width)),
    };
    for dx in 0..brush {
        for dy in 0..brush {
            let shifted = pts.iter().map(|&(x, y)| (x + dx, y + dy));
            match dash {
                Dash::Solid => area.draw(&PathElement::new(shifted.collect::<Vec<_>>(), s)),
                Dash::Dashed => area.draw(&DashedPathElement::new(shifted, 9, 6, s)),
                Dash::Dotted => area.draw(&DashedPathElement::new(shifted, 2, 5, s)),
            }
            .map_err(draw_err)?;
        }
    }
    Ok(())
}

fn marker<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    (x, y): (i32, i32),
    shape: Shape,
    color: RGBColor,
    r: i32,
) -> Result<(), PlotError> {
    let fill = color.filled();
    match shape {
        Shape::Circle => area.draw(&Circle::new((x, y), r, fill)),
        Shape::Square => area.draw(&Rectangle::new([(x - r, y - r), (x + r, y + r)], fill)),
        Shape::Triangle => area.draw(&Polygon::new(
            vec![(x, y - r - 1), (x + r + 1, y + r), (x - r - 1, y + r)],
            fill,
        )),
        Shape::InvertedTriangle => area.draw(&Polygon::new(
            vec![(x, y + r + 1), (x + r + 1, y - r), (x - r - 1, y - r)],
            fill,
        )),
        Shape::Diamond => area.draw(&Polygon::new(
            vec![
                (x, y - r - 1),
                (x + r + 1, y),
                (x, y + r + 1),
                (x - r - 1, y),
            ],
            fill,
        )),
    }
    .map_err(draw_err)
}

fn draw_sample<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    target: Target,
    sample: Sample,
    (x, y): (i32, i32),
) -> Result<(), PlotError> {
    let w = LEGEND_SAMPLE_PX as i32;
    match sample {
        Sample::Series(s) => match look(s) {
            Look::Line { color, width, dash } => {
                polyline(area, target, &[(x, y), (x + w, y)], color, width, dash)
            }
            Look::Markers {
                color,
                shape,
                radius,
            } => {
                for dx in [w / 6, w / 2, 5 * w / 6] {
                    marker(area, (x + dx, y), shape, color, radius + 1)?;
                }
                Ok(())
            }
        },
        Sample::Sweep { color, shape } => {
            polyline(area, target, &[(x, y), (x + w, y)], color, 2, Dash::Solid)?;
            marker(area, (x + w / 2, y), shape, color, 4)
        }
    }
}

/// Caption lines and legend rows, centred.
fn draw_header<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    target: Target,
    header: &Header<Sample>,
) -> Result<(), PlotError> {
    let (w, _) = root.dim_in_pixel();
    let cx = (w / 2) as i32;
    let mut y = (FIGURE_MARGIN_PX + 4) as i32;
    let cap = font::text(font::regular(CAPTION_EM)).pos(Pos::new(HPos::Center, VPos::Top));
    for line in &header.caption {
        root.draw_text(line, &cap, (cx, y)).map_err(draw_err)?;
        y += line_height(CAPTION_EM) as i32;
    }
    if !header.legend.is_empty() {
        y += 4;
    }
    let leg = font::text(font::regular(LEGEND_EM)).pos(Pos::new(HPos::Left, VPos::Center));
    for row in &header.legend {
        let row_w: u32 = row.iter().map(|e| e.width_px).sum();
        // The last entry's trailing 28 px spacing is not part of the row.
        let mut x = cx - (row_w.saturating_sub(28) / 2) as i32;
        let mid = y + line_height(LEGEND_EM) as i32 / 2;
        for e in row {
            draw_sample(root, target, e.sample, (x, mid))?;
            root.draw_text(&e.label, &leg, (x + LEGEND_SAMPLE_PX as i32 + 8, mid))
                .map_err(draw_err)?;
            x += e.width_px as i32;
        }
        y += line_height(LEGEND_EM) as i32;
    }
    Ok(())
}

/// Title, axes, ticks, grid lines and frame of one panel; returns the chart
/// for data-to-pixel mapping.
fn draw_frame<'a, DB: DrawingBackend>(
    cell: &DrawingArea<DB, Shift>,
    plan: &FramePlan,
) -> Result<Chart<'a, DB>, PlotError> {
    let (w, _) = cell.dim_in_pixel();
    let title = font::text(font::bold(TITLE_EM)).pos(Pos::new(HPos::Center, VPos::Top));
    let mut y = 2;
    for line in &plan.title {
        cell.draw_text(line, &title, ((w / 2) as i32, y))
            .map_err(draw_err)?;
        y += line_height(TITLE_EM) as i32;
    }
    let note = font::text(font::regular(NOTE_EM))
        .color(&NOTE_RGB)
        .pos(Pos::new(HPos::Center, VPos::Top));
    for line in &plan.note {
        cell.draw_text(line, &note, ((w / 2) as i32, y))
            .map_err(draw_err)?;
        y += line_height(NOTE_EM) as i32;
    }
    let (mt, mb, ml, mr) = plan.margin;
    let inner = cell.margin(mt, mb, ml, mr);
    let (x0, x1) = plan.x.range;
    let (y0, y1) = plan.y.range;
    let mut chart = ChartBuilder::on(&inner)
        .x_label_area_size(plan.x_area_px)
        .y_label_area_size(plan.y_area_px)
        .build_cartesian_2d(
            TickedAxis {
                range: plan.x.range,
                ticks: plan.x.ticks.clone(),
            },
            TickedAxis {
                range: plan.y.range,
                ticks: plan.y.ticks.clone(),
            },
        )
        .map_err(draw_err)?;
    let x_fmt = |v: &f64| plan.x.label_at(*v);
    let y_fmt = |v: &f64| plan.y.label_at(*v);
    {
        let mut mesh = chart.configure_mesh();
        mesh.x_label_formatter(&x_fmt)
            .y_label_formatter(&y_fmt)
            .label_style(font::text(font::regular(TICK_EM)))
            .axis_desc_style(font::text(font::regular(DESC_EM)))
            .bold_line_style(GRID_RGB.stroke_width(1))
            .light_line_style(TRANSPARENT)
            .set_all_tick_mark_size(TICK_MARK_PX)
            .axis_style(BLACK.stroke_width(1));
        if !plan.x_label.is_empty() {
            mesh.x_desc(plan.x_label.as_str());
        }
        if !plan.y_label.is_empty() {
            mesh.y_desc(plan.y_label.as_str());
        }
        mesh.draw().map_err(draw_err)?;
    }
    // Close the frame (plotters draws only the left and bottom axes).
    chart
        .plotting_area()
        .draw(&PathElement::new(
            vec![(x0, y0), (x0, y1), (x1, y1), (x1, y0)],
            BLACK.stroke_width(1),
        ))
        .map_err(draw_err)?;
    Ok(chart)
}

/// Split a series at non-finite points into pixel runs.
fn pixel_runs<DB: DrawingBackend>(
    chart: &Chart<'_, DB>,
    points: &[(f64, f64)],
) -> Vec<Vec<(i32, i32)>> {
    let mut runs = vec![Vec::new()];
    for &(x, y) in points {
        if x.is_finite() && y.is_finite() {
            if let Some(run) = runs.last_mut() {
                run.push(chart.backend_coord(&(x, y)));
            }
        } else if runs.last().is_some_and(|r| !r.is_empty()) {
            runs.push(Vec::new());
        }
    }
    runs.retain(|r| !r.is_empty());
    runs
}

fn draw_series<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    target: Target,
    chart: &Chart<'_, DB>,
    series: &[Series],
) -> Result<(), PlotError> {
    let mut order: Vec<&Series> = series.iter().collect();
    order.sort_by_key(|s| z_order(s.style)); // stable: caller order within a class
    for s in order {
        let runs = pixel_runs(chart, &s.points);
        match look(s.style) {
            Look::Line { color, width, dash } => {
                for run in &runs {
                    polyline(root, target, run, color, width, dash)?;
                }
            }
            Look::Markers {
                color,
                shape,
                radius,
            } => {
                for p in runs.iter().flatten() {
                    marker(root, *p, shape, color, radius)?;
                }
            }
        }
    }
    Ok(())
}

/// "no data", centred in a plotting area that has nothing to show.
fn draw_no_data<DB: DrawingBackend>(
    chart: &Chart<'_, DB>,
    notes: &PanelNotes,
) -> Result<(), PlotError> {
    if !notes.no_data {
        return Ok(());
    }
    let area = chart.plotting_area().strip_coord_spec();
    let (w, h) = area.dim_in_pixel();
    let s = font::text(font::regular(NOTE_EM))
        .color(&NOTE_RGB)
        .pos(Pos::new(HPos::Center, VPos::Center));
    area.draw_text("no data", &s, ((w / 2) as i32, (h / 2) as i32))
        .map_err(draw_err)
}

// ---------------------------------------------------------------- planning

/// What a panel lacks.
#[derive(Debug, Clone, PartialEq, Default)]
pub(crate) struct PanelNotes {
    /// No finite point at all.
    no_data: bool,
    /// Labels of series without a finite point.
    empty_series: Vec<String>,
}

impl PanelNotes {
    /// The line shown under the panel title, empty when there is nothing
    /// to say (a panel without any data says so in its middle instead).
    fn title_note(&self) -> String {
        if self.no_data || self.empty_series.is_empty() {
            String::new()
        } else {
            format!("no data: {}", self.empty_series.join(", "))
        }
    }
}

fn has_finite(points: &[(f64, f64)]) -> bool {
    points.iter().any(|(x, y)| x.is_finite() && y.is_finite())
}

/// Padded ranges of a panel's finite points and its notes.
fn panel_ranges(panel: &Panel) -> ((f64, f64), (f64, f64), PanelNotes) {
    let finite = || {
        panel
            .series
            .iter()
            .flat_map(|s| s.points.iter())
            .filter(|(x, y)| x.is_finite() && y.is_finite())
    };
    let xb = finite_bounds(finite().map(|p| p.0));
    let yb = finite_bounds(finite().map(|p| p.1));
    let notes = PanelNotes {
        no_data: xb.is_none(),
        empty_series: panel
            .series
            .iter()
            .filter(|s| !has_finite(&s.points))
            .map(|s| s.label.clone())
            .collect(),
    };
    (padded_range(xb), padded_range(yb), notes)
}

/// One legend entry per distinct (style, label), in first-seen order.
fn legend_entries<'a>(panels: impl IntoIterator<Item = &'a Panel>) -> Vec<(Sample, String)> {
    let mut out: Vec<(Sample, String)> = Vec::new();
    for s in panels.into_iter().flat_map(|p| p.series.iter()) {
        let e = (Sample::Series(s.style), s.label.clone());
        if !s.label.is_empty() && !out.contains(&e) {
            out.push(e);
        }
    }
    out
}

/// The body area below the header, inside the figure margin: (x, y, w, h).
fn body_rect(size_px: (u32, u32), header: &Header<Sample>) -> Rect {
    let x = FIGURE_MARGIN_PX;
    let y = header.height_px;
    let w = size_px.0.saturating_sub(2 * FIGURE_MARGIN_PX);
    let h = size_px
        .1
        .saturating_sub(header.height_px + FIGURE_MARGIN_PX);
    (x, y, w, h)
}

/// Cell `i` of `n` equal parts of `len` pixels starting at `start`.
fn part(start: u32, len: u32, i: usize, n: usize) -> (u32, u32) {
    let a = start + (u64::from(len) * i as u64 / n as u64) as u32;
    let b = start + (u64::from(len) * (i as u64 + 1) / n as u64) as u32;
    (a, b - a)
}

/// A cell of the figure: (x, y, width, height) [px].
type Rect = (u32, u32, u32, u32);

/// A sweep point in plot coordinates: (x, mean, CI (low, high) if finite).
type PlotPoint = (f64, f64, Option<(f64, f64)>);

/// rows × cols panels under one header.
pub(crate) struct GridFigure<'a> {
    header: Header<Sample>,
    panels: &'a [Panel],
    /// Per panel: cell (x, y, w, h), frame, notes.
    cells: Vec<(Rect, FramePlan, PanelNotes)>,
}

impl<'a> GridFigure<'a> {
    pub(crate) fn plan(
        caption: &str,
        rows: usize,
        cols: usize,
        panels: &'a [Panel],
        size_px: (u32, u32),
    ) -> Result<Self, PlotError> {
        if rows == 0 || cols == 0 || rows.checked_mul(cols) != Some(panels.len()) {
            return Err(PlotError::GridShape {
                rows,
                cols,
                panels: panels.len(),
            });
        }
        crate::output::validate_size(size_px)?;
        font::ensure_registered()?;
        let header = plan_header(size_px.0, caption, legend_entries(panels))?;
        let (bx, by, bw, bh) = body_rect(size_px, &header);
        let rule = XTickRule::Nice;
        let prepared: Vec<_> = panels
            .iter()
            .enumerate()
            .map(|(i, p)| {
                let (xr, yr, notes) = panel_ranges(p);
                let (cx, cw) = part(bx, bw, i % cols, cols);
                let (cy, ch) = part(by, bh, i / cols, rows);
                ((cx, cy, cw, ch), xr, yr, notes)
            })
            .collect();
        let notes: Vec<String> = prepared.iter().map(|p| p.3.title_note()).collect();
        let request = |i: usize, min_y_area_px: u32, min_title_px: u32| {
            let (cell, xr, yr, _) = &prepared[i];
            let p = &panels[i];
            FrameRequest {
                index: i,
                cell_px: (cell.2, cell.3),
                title: &p.title,
                note: &notes[i],
                x_label: &p.x_label,
                y_label: &p.y_label,
                x_range: *xr,
                y_range: *yr,
                x_rule: &rule,
                aspect: Aspect::Free,
                min_y_area_px,
                min_title_px,
            }
        };
        // First pass for each panel's own needs, second with the widest y
        // label area of its column and the tallest title of its row, so the
        // plot frames line up.
        let first: Vec<FramePlan> = (0..panels.len())
            .map(|i| plan_frame(&request(i, 0, 0)))
            .collect::<Result<_, _>>()?;
        let mut col_area = vec![0u32; cols];
        let mut row_title = vec![0u32; rows];
        for (i, f) in first.iter().enumerate() {
            col_area[i % cols] = col_area[i % cols].max(f.y_area_px);
            row_title[i / cols] = row_title[i / cols].max(f.title_px);
        }
        let cells = prepared
            .iter()
            .enumerate()
            .map(|(i, (cell, _, _, notes))| {
                Ok((
                    *cell,
                    plan_frame(&request(i, col_area[i % cols], row_title[i / cols]))?,
                    notes.clone(),
                ))
            })
            .collect::<Result<_, PlotError>>()?;
        Ok(Self {
            header,
            panels,
            cells,
        })
    }
}

fn cell_area<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    (x, y, w, h): Rect,
) -> DrawingArea<DB, Shift> {
    root.clone().shrink((x, y), (w, h))
}

impl Figure for GridFigure<'_> {
    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        target: Target,
    ) -> Result<(), PlotError> {
        root.fill(&WHITE).map_err(draw_err)?;
        draw_header(root, target, &self.header)?;
        for (panel, (cell, plan, notes)) in self.panels.iter().zip(&self.cells) {
            let chart = draw_frame(&cell_area(root, *cell), plan)?;
            draw_series(root, target, &chart, &panel.series)?;
            draw_no_data(&chart, notes)?;
        }
        Ok(())
    }
}

/// One panel under a header: [`crate::line_figure`] and, with equal
/// aspect, [`crate::map_figure`].
pub(crate) struct SingleFigure<'a> {
    header: Header<Sample>,
    panel: &'a Panel,
    cell: Rect,
    pub(crate) frame: FramePlan,
    notes: PanelNotes,
}

impl<'a> SingleFigure<'a> {
    pub(crate) fn plan(
        caption: &str,
        panel: &'a Panel,
        size_px: (u32, u32),
        aspect: Aspect,
    ) -> Result<Self, PlotError> {
        crate::output::validate_size(size_px)?;
        font::ensure_registered()?;
        let header = plan_header(size_px.0, caption, legend_entries([panel]))?;
        let cell = body_rect(size_px, &header);
        let (xr, yr, notes) = panel_ranges(panel);
        let rule = XTickRule::Nice;
        let frame = plan_frame(&FrameRequest {
            index: 0,
            cell_px: (cell.2, cell.3),
            title: &panel.title,
            note: &notes.title_note(),
            x_label: &panel.x_label,
            y_label: &panel.y_label,
            x_range: xr,
            y_range: yr,
            x_rule: &rule,
            aspect,
            min_y_area_px: 0,
            min_title_px: 0,
        })?;
        Ok(Self {
            header,
            panel,
            cell,
            frame,
            notes,
        })
    }
}

impl Figure for SingleFigure<'_> {
    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        target: Target,
    ) -> Result<(), PlotError> {
        root.fill(&WHITE).map_err(draw_err)?;
        draw_header(root, target, &self.header)?;
        let chart = draw_frame(&cell_area(root, self.cell), &self.frame)?;
        draw_series(root, target, &chart, &self.panel.series)?;
        draw_no_data(&chart, &self.notes)
    }
}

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
    reference: Option<f64>,
    notes: PanelNotes,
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

impl Figure for SweepFigure {
    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        target: Target,
    ) -> Result<(), PlotError> {
        root.fill(&WHITE).map_err(draw_err)?;
        draw_header(root, target, &self.header)?;
        let chart = draw_frame(&cell_area(root, self.cell), &self.frame)?;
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

#[cfg(test)]
mod tests {
    use super::*;
    use plotters::prelude::{BitMapBackend, IntoDrawingArea};

    #[test]
    fn step_points_hold_each_value_until_the_next_sample() {
        let s = step_points(&[(0.0, 1.0), (1.0, 3.0), (2.0, 2.0)]);
        assert_eq!(
            s,
            vec![(0.0, 1.0), (1.0, 1.0), (1.0, 3.0), (2.0, 3.0), (2.0, 2.0)]
        );
        assert!(step_points(&[]).is_empty());
        assert_eq!(step_points(&[(4.0, 5.0)]), vec![(4.0, 5.0)]);
    }

    #[test]
    fn jumps_beyond_the_limit_become_gaps() {
        let pts = [(0.0, 3.0), (1.0, 3.1), (2.0, -3.1), (3.0, -3.0)];
        let out = break_at_jumps(&pts, std::f64::consts::PI);
        assert_eq!(out.len(), 5);
        assert!(out[2].0.is_nan() && out[2].1.is_nan());
        assert_eq!(out[3], (2.0, -3.1));
        assert_eq!(break_at_jumps(&pts, f64::NAN), pts.to_vec());
        assert_eq!(break_at_jumps(&pts, -1.0), pts.to_vec());
    }

    #[test]
    fn parts_tile_the_length_exactly() {
        let cells: Vec<_> = (0..3).map(|i| part(8, 1484, i, 3)).collect();
        assert_eq!(cells, vec![(8, 494), (502, 495), (997, 495)]);
        assert_eq!(cells[2].0 + cells[2].1, 8 + 1484);
    }

    #[test]
    fn legend_has_one_entry_per_style_and_label() {
        let p = Panel {
            series: vec![
                Series::new("truth", vec![], SeriesStyle::Truth),
                Series::new("GNSS", vec![], SeriesStyle::Measurement),
                Series::new("truth", vec![], SeriesStyle::Truth),
                Series::new("", vec![], SeriesStyle::Estimate),
            ],
            ..Panel::default()
        };
        let e = legend_entries([&p, &p]);
        assert_eq!(e.len(), 2);
        assert_eq!(e[0].1, "truth");
        assert_eq!(e[1].1, "GNSS");
    }

    #[test]
    fn z_order_puts_truth_on_top_and_markers_below() {
        assert!(z_order(SeriesStyle::Truth) > z_order(SeriesStyle::Estimate));
        assert!(z_order(SeriesStyle::Estimate) > z_order(SeriesStyle::Secondary));
        assert!(z_order(SeriesStyle::Measurement) < z_order(SeriesStyle::Reference));
    }

    /// Render into memory and hand back the RGB buffer.
    fn render<F: Figure>(fig: &F, size: (u32, u32)) -> Vec<u8> {
        let mut buf = vec![0u8; (size.0 * size.1 * 3) as usize];
        {
            let root = BitMapBackend::with_buffer(&mut buf, size).into_drawing_area();
            fig.draw(&root, Target::Raster).unwrap();
            root.present().unwrap();
        }
        buf
    }

    fn pixel(buf: &[u8], w: u32, x: u32, y: u32) -> [u8; 3] {
        let i = ((y * w + x) * 3) as usize;
        [buf[i], buf[i + 1], buf[i + 2]]
    }

    /// The outer `margin` pixels of the image are untouched white: nothing
    /// (caption, legend, tick labels, axis descriptions) ran off the edge.
    fn assert_white_border(buf: &[u8], (w, h): (u32, u32), margin: u32) {
        for y in 0..h {
            for x in 0..w {
                let edge = x < margin || y < margin || x >= w - margin || y >= h - margin;
                if edge {
                    assert_eq!(pixel(buf, w, x, y), [255, 255, 255], "ink at ({x}, {y})");
                }
            }
        }
    }

    fn sample_panel(title: &str) -> Panel {
        let t: Vec<f64> = (0..=200).map(|i| f64::from(i) * 0.3).collect();
        Panel {
            title: title.into(),
            x_label: "t [s]".into(),
            y_label: "velocity u [m/s]".into(),
            series: vec![
                Series::new(
                    "truth",
                    t.iter()
                        .map(|&t| (t, -1234.5 * portable::sin(t / 9.0)))
                        .collect(),
                    SeriesStyle::Truth,
                ),
                Series::new(
                    "GNSS",
                    t.iter()
                        .step_by(5)
                        .map(|&t| (t, -1234.5 * portable::sin(t / 9.0) + 40.0))
                        .collect(),
                    SeriesStyle::Measurement,
                ),
            ],
        }
    }

    #[test]
    fn grid_plot_areas_match_the_plan_and_nothing_touches_the_border() {
        font::ensure_registered().unwrap();
        let mut panels: Vec<Panel> = (0..9)
            .map(|i| sample_panel(&format!("panel {i}")))
            .collect();
        // Panel 1 gets a note line under its title; its row must still align.
        panels[1].series[1].points.clear();
        let size = crate::GRID_SIZE_PX;
        let long = "scenario straight, GNSS 1 Hz σ 0.5 m, IMU 20 Hz, cascade n = 2, β = 1.35, \
                    sliding profile, seed 42; "
            .repeat(3);
        let fig = GridFigure::plan(&long, 3, 3, &panels, size).unwrap();
        assert!(fig.header.caption.len() >= 2, "long caption wraps");
        // The chart plotters builds has exactly the plotting area we planned.
        let mut buf = vec![0u8; (size.0 * size.1 * 3) as usize];
        {
            let root = BitMapBackend::with_buffer(&mut buf, size).into_drawing_area();
            for (cell, plan, _) in &fig.cells {
                let chart = draw_frame(&cell_area(&root, *cell), plan).unwrap();
                assert_eq!(chart.plotting_area().dim_in_pixel(), plan.plot_px);
            }
        }
        let buf = render(&fig, size);
        assert_white_border(&buf, size, 3);
        // The frames of one column line up (same y label area), and of one
        // row (same top margin).
        assert_eq!(fig.cells[0].1.y_area_px, fig.cells[3].1.y_area_px);
        assert_eq!(fig.cells[3].1.y_area_px, fig.cells[6].1.y_area_px);
        assert_eq!(fig.cells[1].1.note.len(), 1);
        assert_eq!(fig.cells[0].1.margin.0, fig.cells[1].1.margin.0);
        assert_eq!(fig.cells[2].1.margin.0, fig.cells[1].1.margin.0);
        assert!(
            fig.cells[3].1.margin.0 < fig.cells[1].1.margin.0,
            "row 2 has no note"
        );
    }

    #[test]
    fn caption_and_legend_ink_the_header() {
        font::ensure_registered().unwrap();
        let p = sample_panel("");
        let size = crate::LINE_SIZE_PX;
        let fig = SingleFigure::plan("caption text", &p, size, Aspect::Free).unwrap();
        let buf = render(&fig, size);
        let h = fig.header.height_px;
        let dark = (0..h)
            .flat_map(|y| (0..size.0).map(move |x| (x, y)))
            .filter(|&(x, y)| pixel(&buf, size.0, x, y).iter().all(|c| *c < 100))
            .count();
        // Glyphs of "caption text", "truth" and the black dashed sample.
        assert!(dark > 200, "only {dark} dark header pixels");
        // Red legend markers for GNSS.
        let red = (0..h)
            .flat_map(|y| (0..size.0).map(move |x| (x, y)))
            .filter(|&(x, y)| pixel(&buf, size.0, x, y) == [220, 30, 30])
            .count();
        assert!(red > 10, "{red} red header pixels");
        assert_white_border(&buf, size, 3);
    }

    #[test]
    fn map_chart_has_equal_metres_per_pixel() {
        font::ensure_registered().unwrap();
        let p = Panel {
            title: "map".into(),
            x_label: "x east [m]".into(),
            y_label: "y north [m]".into(),
            series: vec![Series::new(
                "truth",
                (0..=100)
                    .map(|i| (f64::from(i), 0.02 * f64::from(i)))
                    .collect(),
                SeriesStyle::Truth,
            )],
        };
        let size = crate::MAP_SIZE_PX;
        let fig = SingleFigure::plan("map", &p, size, Aspect::Equal).unwrap();
        let mut buf = vec![0u8; (size.0 * size.1 * 3) as usize];
        let root = BitMapBackend::with_buffer(&mut buf, size).into_drawing_area();
        let chart = draw_frame(&cell_area(&root, fig.cell), &fig.frame).unwrap();
        // Measure on the real chart: 100 m along x and 100 m along y must
        // span the same number of pixels.
        let o = chart.backend_coord(&(0.0, 0.0));
        let ex = chart.backend_coord(&(100.0, 0.0));
        let ey = chart.backend_coord(&(0.0, 100.0));
        let (dx, dy) = (ex.0 - o.0, o.1 - ey.1);
        assert!((dx - dy).abs() <= 1, "100 m = {dx} px in x, {dy} px in y");
        assert!(dx > 500, "the path fills the map ({dx} px)");
    }

    #[test]
    fn sweep_rejects_bad_input_with_typed_errors() {
        font::ensure_registered().unwrap();
        let line = |pts| SweepLine {
            label: "cascade".into(),
            points: pts,
        };
        let size = crate::SWEEP_SIZE_PX;
        let e = SweepFigure::plan(
            "",
            "x",
            "y",
            &[line(vec![(0.0, 1.0, 0.9, 1.1)])],
            None,
            &SweepAxis::Log10,
            size,
        )
        .err();
        assert!(matches!(e, Some(PlotError::NonPositiveLogX { x, .. }) if x == 0.0));
        let e = SweepFigure::plan(
            "",
            "x",
            "y",
            &[line(vec![(1.0, 1.0, 1.2, 0.8)])],
            None,
            &SweepAxis::Linear,
            size,
        )
        .err();
        assert!(
            matches!(e, Some(PlotError::CiOutOfOrder { ci_low, ci_high, .. }) if ci_low == 1.2 && ci_high == 0.8)
        );
        let e = SweepFigure::plan(
            "",
            "x",
            "y",
            &[],
            None,
            &SweepAxis::Categorical(vec![]),
            size,
        )
        .err();
        assert!(matches!(e, Some(PlotError::NoCategories)));
        let cats = SweepAxis::Categorical(vec![(f64::NAN, "binary".into())]);
        let e = SweepFigure::plan("", "x", "y", &[], None, &cats, size).err();
        assert!(matches!(e, Some(PlotError::NonFiniteCategory { .. })));
    }

    #[test]
    fn sweep_with_only_nan_draws_a_no_data_panel() {
        font::ensure_registered().unwrap();
        let lines = [SweepLine {
            label: "cascade".into(),
            points: vec![
                (f64::NAN, 1.0, 0.0, 2.0),
                (1.0, f64::NAN, f64::NAN, f64::NAN),
            ],
        }];
        let size = crate::SWEEP_SIZE_PX;
        let fig = SweepFigure::plan(
            "c",
            "x",
            "y",
            &lines,
            Some(("bound", f64::NAN)),
            &SweepAxis::Linear,
            size,
        )
        .unwrap();
        assert!(fig.notes.no_data);
        assert!(fig.reference.is_none());
        let buf = render(&fig, size);
        assert_white_border(&buf, size, 3);
    }
}
