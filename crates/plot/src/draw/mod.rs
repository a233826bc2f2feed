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

/// A one-panel figure's start: the white page, the header, and the frame of
/// its one panel in `cell`, ready for the series.
fn draw_page_and_frame<'a, DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    target: Target,
    header: &Header<Sample>,
    cell: Rect,
    frame: &FramePlan,
) -> Result<Chart<'a, DB>, PlotError> {
    root.fill(&WHITE).map_err(draw_err)?;
    draw_header(root, target, header)?;
    draw_frame(&cell_area(root, cell), frame)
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
        let chart = draw_page_and_frame(root, target, &self.header, self.cell, &self.frame)?;
        draw_series(root, target, &chart, &self.panel.series)?;
        draw_no_data(&chart, &self.notes)
    }
}

mod sweep;
pub(crate) use sweep::SweepFigure;

#[cfg(test)]
mod tests;
