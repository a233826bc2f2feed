//! Thesis-style figures for vdbench (SPEC §8), drawn with plotters.
//!
//! The crate is generic: callers pass labelled `(x, y)` series and it knows
//! nothing of estimators, the simulator or the sample types. Four figure
//! kinds cover the thesis and the sweeps:
//!
//! * [`grid_figure`] — rows × cols panels (body states 3×3: rows x, y, ψ,
//!   columns position, velocity, acceleration; hybrid states 3×2);
//! * [`map_figure`] — a top-down path with equal metres per pixel on both axes;
//! * [`line_figure`] — one panel (Fig 9 gain profile, Figs 7/8 staircases);
//! * [`sweep_figure`] — a metric against a swept parameter, 95 % CI error
//!   bars, one line per estimator, an optional bound as a reference line.
//!
//! Every figure is written twice, `<base>.png` and `<base>.svg`, each through
//! a temporary file and a rename so a reader never sees half a file. A
//! caption (scenario, estimator settings, seed) and one shared legend sit
//! above the panels, outside the data. Styles follow the thesis: truth black
//! dashed, measurements red markers, estimate green line ([`SeriesStyle`]).
//!
//! Missing values are not errors: NaN and ±∞ points are skipped (a line
//! breaks there), a panel with no finite point gets axes and a "no data"
//! note. Malformed requests (grid shape, image size, log axis with x ≤ 0, a
//! CI with low > high) are typed [`PlotError`]s, never panics.
//!
//! Text uses DejaVu Sans embedded in the binary (plotters' `ab_glyph`
//! renderer, not `ttf`), so drawing never consults fontconfig or system fonts.
#![deny(missing_docs)]

mod draw;
mod font;
mod layout;
mod output;
mod scale;

use std::path::{Path, PathBuf};

pub use draw::{break_at_jumps, step_points};

/// Default size of a [`grid_figure`] (3×3 body states fill it well).
pub const GRID_SIZE_PX: (u32, u32) = (1500, 1100);
/// Default size of a [`map_figure`].
pub const MAP_SIZE_PX: (u32, u32) = (900, 900);
/// Default size of a [`sweep_figure`].
pub const SWEEP_SIZE_PX: (u32, u32) = (1000, 700);
/// Default size of a [`line_figure`].
pub const LINE_SIZE_PX: (u32, u32) = (1000, 700);

/// Smallest accepted image, width and height (px); below this no caption,
/// legend and labelled axes fit.
pub const MIN_SIZE_PX: (u32, u32) = (320, 240);
/// Largest accepted image side (px) (an RGB buffer of 8192² is 200 MB).
pub const MAX_SIDE_PX: u32 = 8192;

/// How a marker-style series is drawn in [`SeriesStyle::Custom`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Mark {
    /// A solid line through the points, 2 px wide.
    Line,
    /// A filled dot at each point.
    Markers,
}

/// How a series is drawn. The first three are the thesis convention (SPEC §8).
///
/// Series are drawn bottom to top in this order, whatever order the caller
/// gives: measurements and custom markers, reference, custom lines,
/// secondary, estimate, truth — so the dashed truth stays visible on top of
/// an accurate estimate.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum SeriesStyle {
    /// Ground truth: black dashed line.
    Truth,
    /// Sensor measurements or pseudo-measurements: red markers.
    Measurement,
    /// The estimate under test: green line.
    Estimate,
    /// A second estimate to compare with (e.g. `ins-ekf`): blue line.
    Secondary,
    /// A bound or target: grey dotted line (usually horizontal).
    Reference,
    /// Any other colour, as a line or as markers.
    Custom {
        /// Colour (red, green, blue).
        rgb: (u8, u8, u8),
        /// Line or markers.
        mark: Mark,
    },
}

/// One labelled curve or point set of a panel.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// Legend text; equal (label, style) pairs across a grid's panels share
    /// one legend entry.
    pub label: String,
    /// `(x, y)` in data units; non-finite points are skipped.
    pub points: Vec<(f64, f64)>,
    /// How to draw it.
    pub style: SeriesStyle,
}

impl Series {
    /// A series from its parts.
    pub fn new(label: impl Into<String>, points: Vec<(f64, f64)>, style: SeriesStyle) -> Self {
        Self {
            label: label.into(),
            points,
            style,
        }
    }
}

/// One set of axes with its series.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Panel {
    /// Title above the axes (may be empty).
    pub title: String,
    /// x-axis label, with units, e.g. `"t [s]"` (may be empty).
    pub x_label: String,
    /// y-axis label, with units, e.g. `"u [m/s]"` (may be empty).
    pub y_label: String,
    /// The curves, drawn in [`SeriesStyle`] order.
    pub series: Vec<Series>,
}

/// One estimator's line on a [`sweep_figure`].
#[derive(Debug, Clone, PartialEq)]
pub struct SweepLine {
    /// Legend text (estimator name).
    pub label: String,
    /// `(x, mean, ci_low, ci_high)`: the swept value, the metric's mean and
    /// its 95 % confidence interval. A NaN mean skips the point; NaN CI
    /// bounds (a single run) draw the mean without a bar.
    pub points: Vec<(f64, f64, f64, f64)>,
}

/// The x axis of a [`sweep_figure`].
#[derive(Debug, Clone, PartialEq)]
pub enum SweepAxis {
    /// Linear numeric x.
    Linear,
    /// Logarithmic x (base 10); every finite x must be > 0. When the swept
    /// values are few (GNSS 1, 2, 4, 8 Hz) they are the tick marks.
    Log10,
    /// Named categories (e.g. gain profiles): `(position, name)`; lines give
    /// their x as these positions.
    Categorical(Vec<(f64, String)>),
}

/// The two files a figure function wrote.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FigureFiles {
    /// `<base>.png`.
    pub png: PathBuf,
    /// `<base>.svg`.
    pub svg: PathBuf,
}

/// Why a figure could not be drawn.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum PlotError {
    /// The requested image size is outside [`MIN_SIZE_PX`]..=[`MAX_SIDE_PX`].
    #[error(
        "image size {width_px}x{height_px} px is outside {}x{}..={MAX_SIDE_PX}x{MAX_SIDE_PX} px",
        MIN_SIZE_PX.0,
        MIN_SIZE_PX.1
    )]
    InvalidSize {
        /// Requested width (px).
        width_px: u32,
        /// Requested height (px).
        height_px: u32,
    },
    /// The grid needs rows, cols ≥ 1 and exactly rows × cols panels.
    #[error("a {rows}x{cols} grid needs {} panels, got {panels}", rows * cols)]
    GridShape {
        /// Rows asked for.
        rows: usize,
        /// Columns asked for.
        cols: usize,
        /// Panels given.
        panels: usize,
    },
    /// After caption, legend, title and axis labels, a panel's plotting area
    /// would be smaller than 60×40 px: ask for a bigger image.
    #[error("panel {panel}: plotting area would be {width_px}x{height_px} px; enlarge the figure")]
    PlotAreaTooSmall {
        /// Panel index (row-major).
        panel: usize,
        /// Width left for the data (px) (may be negative).
        width_px: i64,
        /// Height left for the data (px) (may be negative).
        height_px: i64,
    },
    /// Data so large that the axis range overflows f64 (|values| near 1e308).
    #[error("panel {panel}: {axis} range {lo}..{hi} cannot be drawn")]
    UnplottableRange {
        /// Panel index (row-major).
        panel: usize,
        /// "x" or "y".
        axis: &'static str,
        /// Range start after padding.
        lo: f64,
        /// Range end after padding.
        hi: f64,
    },
    /// `base` has no file name to append `.png`/`.svg` to.
    #[error("figure base path {base:?} has no file name")]
    InvalidBase {
        /// The path given.
        base: PathBuf,
    },
    /// A log-scale sweep got a finite x ≤ 0.
    #[error("sweep line {line:?}: x = {x} cannot go on a log axis")]
    NonPositiveLogX {
        /// The line's label.
        line: String,
        /// The offending x.
        x: f64,
    },
    /// A sweep point's confidence interval has low > high.
    #[error("sweep line {line:?} at x = {x}: CI low {ci_low} > high {ci_high}")]
    CiOutOfOrder {
        /// The line's label.
        line: String,
        /// Swept value.
        x: f64,
        /// Lower CI bound.
        ci_low: f64,
        /// Upper CI bound.
        ci_high: f64,
    },
    /// [`SweepAxis::Categorical`] with no category.
    #[error("categorical sweep axis has no categories")]
    NoCategories,
    /// A category position is NaN or infinite.
    #[error("category {name:?} has non-finite position {position}")]
    NonFiniteCategory {
        /// The category name.
        name: String,
        /// Its position.
        position: f64,
    },
    /// An embedded font failed to parse (a build defect).
    #[error("embedded font {file} could not be registered")]
    Font {
        /// Which font file.
        file: &'static str,
    },
    /// Writing, renaming or creating a directory failed.
    #[error("cannot write {}: {source}", path.display())]
    Io {
        /// The path being written.
        path: PathBuf,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
    /// plotters reported a drawing or encoding error.
    #[error("drawing failed: {message}")]
    Draw {
        /// plotters' message.
        message: String,
    },
}

/// Draw `rows` × `cols` panels (row-major) under a caption and one shared
/// legend, e.g. the body states (3×3: rows x, y, ψ; columns position,
/// velocity, acceleration) or the hybrid states (3×2). Default size
/// [`GRID_SIZE_PX`].
pub fn grid_figure(
    base: &Path,
    caption: &str,
    rows: usize,
    cols: usize,
    panels: &[Panel],
    size_px: (u32, u32),
) -> Result<FigureFiles, PlotError> {
    let fig = draw::GridFigure::plan(caption, rows, cols, panels, size_px)?;
    output::write_figure(base, size_px, &fig)
}

/// Draw a top-down path (x east, y north) with the same metres per pixel on
/// both axes, so shapes are not distorted. Default size [`MAP_SIZE_PX`].
pub fn map_figure(
    base: &Path,
    caption: &str,
    panel: &Panel,
    size_px: (u32, u32),
) -> Result<FigureFiles, PlotError> {
    let fig = draw::SingleFigure::plan(caption, panel, size_px, layout::Aspect::Equal)?;
    output::write_figure(base, size_px, &fig)
}

/// Draw one panel under a caption and legend (Fig 9 gain profile, Figs 7/8
/// staircases — see [`step_points`]). Default size [`LINE_SIZE_PX`].
pub fn line_figure(
    base: &Path,
    caption: &str,
    panel: &Panel,
    size_px: (u32, u32),
) -> Result<FigureFiles, PlotError> {
    let fig = draw::SingleFigure::plan(caption, panel, size_px, layout::Aspect::Free)?;
    output::write_figure(base, size_px, &fig)
}

/// Draw a metric against a swept parameter: one line per estimator through
/// the means, vertical 95 % CI bars, and `reference` = (label, y) as a grey
/// dotted horizontal line (e.g. a bound). Lines at the same x are offset
/// sideways by a few pixels so their bars stay apart. Default size
/// [`SWEEP_SIZE_PX`].
// Eight plain arguments mirror the figure's parts one to one; a builder
// would only rename them.
#[allow(clippy::too_many_arguments)]
pub fn sweep_figure(
    base: &Path,
    caption: &str,
    x_label: &str,
    y_label: &str,
    lines: &[SweepLine],
    reference: Option<(&str, f64)>,
    x_axis: &SweepAxis,
    size_px: (u32, u32),
) -> Result<FigureFiles, PlotError> {
    let fig =
        draw::SweepFigure::plan(caption, x_label, y_label, lines, reference, x_axis, size_px)?;
    output::write_figure(base, size_px, &fig)
}
