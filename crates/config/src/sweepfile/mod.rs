//! Sweep files (SPEC §7): a base scenario, axes of config values, the
//! estimators, the metrics and the Monte Carlo run count.
//!
//! ```toml
//! name = "gnss_rate"                 # default: the file stem
//! description = "…"
//! base = "../straight.toml"          # relative to this file
//! estimators = ["cascade", "ins-ekf"]    # default: the base's estimators.run
//! metrics = ["vel_rmse_mps", "vel_ss_ratio"]   # default: every metric
//! runs = 200                         # required, ≥ 1
//! seed = 1                           # run i of every cell uses seed + i
//! warmup_s = 0.0                     # default: the base's metrics.warmup_s
//! reference = "ins-ekf"              # or ["ins-ekf", "naive-ca"]: paired differences
//! paired_axis = "gnss.rate_hz"       # default: the first axis
//! plot_estimators = ["cascade"]      # lines on the plots; default: every estimator
//! set = { "imu.rate_hz" = 20.0 }     # fixed overrides of every cell
//!
//! [[axis]]
//! path = "gnss.rate_hz"
//! values = [1, 2, 4, 8]              # or range = { start = 1.0, stop = 1.6, step = 0.05 }
//! scale = "log"                      # plot x axis: "linear" (default) or "log"
//!
//! [[axis]]                           # a linked axis: one cell sets several paths
//! name = "profile"
//! cells = [
//!   { label = "sliding", set = { "estimators.cascade.gnss_gain.kind" = "sliding" } },
//!   { label = "binary",  set = { "estimators.cascade.gnss_gain.kind" = "binary" } },
//! ]
//! ```
//!
//! Several axes give their Cartesian product, first axis outermost. Every
//! cell is the base file edited through [`apply_override`] (so an unknown
//! path is refused naming the valid ones) and validated exactly like a
//! scenario file; a cell the scenario rules refuse is an error that points at
//! the axis value responsible. Every error names this file, line and column.
//!
//! **Decision (ranges):** `range` is inclusive and computed from integers:
//! the three numbers are scaled by 10^d (d = the most decimals any of them
//! has in its shortest form) and value k is `(start + k·step) / 10^d`, so
//! `1.0 … 1.6 step 0.05` gives exactly the doubles of `1.05`, `1.1`, … with
//! no accumulated drift. `stop` must be a whole number of steps from
//! `start`. Three integers give integer values (for integer keys such as
//! `estimators.cascade.n`).

use crate::spans::{line_col, template_of};
use crate::{
    apply_override, estimators::ESTIMATOR_NAMES, scenario_paths, ConfigError, Scenario, SourceDoc,
};
use serde::de::IgnoredAny;
use serde::Deserialize;
use std::collections::BTreeMap;
use std::ops::Range;
use std::path::{Component, Path, PathBuf};
use toml_edit::{DocumentMut, Item, TableLike, Value};
use vdbench_sweep::plan::{PlanAxis, PlanCell};
use vdbench_sweep::table::format_f64;
use vdbench_sweep::{Cell, RunSpec, METRIC_NAMES};

mod axis;
mod doc;
pub mod shards;
#[cfg(test)]
mod tests;

use axis::resolve_axis;
pub use doc::value_text;
use doc::{inline_set, invalid_at, literal, position};

/// Most cells one sweep may have (the product of its axis lengths).
pub const MAX_CELLS: usize = 100_000;
/// Most values one `range` may produce.
pub const MAX_RANGE_VALUES: usize = 10_000;
/// Most Monte Carlo runs per cell.
pub const MAX_RUNS: usize = 10_000_000;
/// Seed of run 0 when the file gives none.
pub const DEFAULT_SEED: u64 = 1;

/// The file as written (values of axes and overrides are read from the
/// document itself, with their positions, so serde only checks the keys).
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct SweepToml {
    #[serde(default)]
    name: Option<String>,
    #[serde(default)]
    description: String,
    base: String,
    #[serde(default)]
    estimators: Option<Vec<String>>,
    #[serde(default)]
    metrics: Option<Vec<String>>,
    runs: u64,
    #[serde(default)]
    seed: Option<u64>,
    #[serde(default)]
    warmup_s: Option<f64>,
    #[serde(default)]
    reference: Option<OneOrMany>,
    #[serde(default)]
    paired_axis: Option<String>,
    #[serde(default)]
    plot_estimators: Option<Vec<String>>,
    // Read from the document with positions (`inline_set`); serde checks its type.
    #[serde(default)]
    #[allow(dead_code)]
    set: BTreeMap<String, IgnoredAny>,
    #[serde(default)]
    axis: Vec<AxisToml>,
}

#[derive(Debug, Deserialize)]
#[serde(untagged)]
enum OneOrMany {
    One(String),
    Many(Vec<String>),
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct AxisToml {
    #[serde(default)]
    path: Option<String>,
    #[serde(default)]
    name: Option<String>,
    #[serde(default)]
    values: Option<Vec<IgnoredAny>>,
    #[serde(default)]
    range: Option<RangeToml>,
    #[serde(default)]
    cells: Option<Vec<LinkedCellToml>>,
    #[serde(default)]
    scale: Option<AxisScale>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(dead_code)] // the numbers are read from the document, with their types
struct RangeToml {
    start: f64,
    stop: f64,
    step: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(dead_code)] // the label and overrides are read from the document
struct LinkedCellToml {
    label: String,
    set: BTreeMap<String, IgnoredAny>,
}

/// How a numeric axis is drawn on a sweep plot.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum AxisScale {
    /// Linear x.
    #[default]
    Linear,
    /// Logarithmic x (every value must be > 0).
    Log,
}

/// Why a sweep file cannot be used. Every variant names the sweep file,
/// line and column; the scenario error behind a refused base or cell is
/// its [`std::error::Error::source`] (printed after it by `{:#}`).
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SweepError {
    /// The sweep file itself is malformed (syntax, keys, values).
    #[error(transparent)]
    Config(#[from] ConfigError),
    /// The base scenario cannot be read or is invalid.
    #[error(transparent)]
    Base(Box<BaseError>),
    /// One cell's scenario is refused by the scenario rules.
    #[error(transparent)]
    Cell(Box<CellError>),
}

/// The base scenario of a sweep cannot be read or is invalid.
#[derive(Debug, thiserror::Error)]
#[error("{file}:{line}:{column}: base = {base:?}: the base scenario is not usable")]
pub struct BaseError {
    /// The sweep file.
    pub file: String,
    /// 1-based line of `base`.
    pub line: usize,
    /// 1-based column.
    pub column: usize,
    /// The base path as written.
    pub base: String,
    /// The scenario's error.
    #[source]
    pub source: ConfigError,
}

/// One cell of a sweep is refused by the scenario rules.
#[derive(Debug, thiserror::Error)]
#[error("{file}:{line}:{column}: {key} = {value}: cell {cell} ({params}) is not a valid scenario")]
pub struct CellError {
    /// The sweep file.
    pub file: String,
    /// 1-based line of the value that made the cell.
    pub line: usize,
    /// 1-based column.
    pub column: usize,
    /// Dotted key in the sweep file (`axis[0].values[2]`).
    pub key: String,
    /// The value as written.
    pub value: String,
    /// Cell index (first axis outermost).
    pub cell: usize,
    /// The cell's `path = value` pairs.
    pub params: String,
    /// The scenario's error.
    #[source]
    pub source: ConfigError,
}

impl SweepError {
    /// As an `anyhow` error whose chain holds the [`ConfigError`] (so that
    /// `vdbench` exits with status 2 for it): a [`SweepError::Config`] is
    /// unwrapped, the other variants carry it as their source.
    pub fn into_anyhow(self) -> anyhow::Error {
        match self {
            Self::Config(c) => c.into(),
            other => other.into(),
        }
    }
}

/// One axis of a sweep, resolved.
#[derive(Debug, Clone)]
pub struct AxisPlan {
    /// Table column: the config path, or the `name` of a linked axis.
    pub column: String,
    /// Plot label: `name` if given, else the path.
    pub label: String,
    /// The value texts in table form (`2`, `1.05`, `sliding`, `inf`).
    pub values: Vec<String>,
    /// The values as numbers when every one is a finite number.
    pub numeric: Option<Vec<f64>>,
    /// Plot scale of a numeric axis.
    pub scale: AxisScale,
    /// What each value sets: `(config path, value)` pairs.
    overrides: Vec<Vec<(String, Value)>>,
    /// Sweep-file key of each value (for error positions).
    keys: Vec<String>,
}

/// One cell of a sweep, with its validated scenario.
#[derive(Debug, Clone)]
pub struct CellPlan {
    /// Index of this cell's value on each axis.
    pub coords: Vec<usize>,
    /// `(column, value text)` per axis.
    pub params: Vec<(String, String)>,
    /// The base scenario with the fixed and the cell's overrides.
    pub scenario: Scenario,
}

/// A validated sweep: everything `vdbench sweep` needs to run it (the
/// shared [`vdbench_sweep::plan::SweepPlan`], its axes with their overrides,
/// its cells with their scenarios).
pub type SweepPlan = vdbench_sweep::plan::SweepPlan<AxisPlan, CellPlan>;

impl PlanAxis for AxisPlan {
    fn n_values(&self) -> usize {
        self.values.len()
    }
}

impl PlanCell for CellPlan {
    type Spec = RunSpec;
    /// Its scenario's run.
    fn grid_cell(&self) -> Cell<RunSpec> {
        Cell {
            params: self.params.clone(),
            spec: self.scenario.run_spec(),
        }
    }
}

/// Options that replace what the file says.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct LoadOptions {
    /// Runs per cell instead of the file's `runs`.
    pub runs: Option<usize>,
}

/// Reads and validates the sweep file at `path`.
pub fn load_sweep(path: &Path, opts: &LoadOptions) -> Result<SweepPlan, SweepError> {
    let src = SourceDoc::read(path)?;
    let dir = path.parent().unwrap_or(Path::new(""));
    let stem = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    load_sweep_source(&src, dir, &stem, opts)
}

/// The runs per cell (`--runs` or the file's) and the seed of run 0,
/// checked: 1..=MAX_RUNS runs, and seed + runs − 1 within 64 bits.
fn runs_and_seed(
    src: &SourceDoc,
    file: &SweepToml,
    opts: &LoadOptions,
) -> Result<(usize, u64), SweepError> {
    let runs = match opts.runs {
        Some(r) => r,
        None => usize::try_from(file.runs).unwrap_or(usize::MAX),
    };
    if runs == 0 || runs > MAX_RUNS {
        let what = format!("an integer in 1..={MAX_RUNS}");
        return Err(if opts.runs.is_some() {
            ConfigError::BadOverride {
                path: "--runs".into(),
                message: format!("{runs}: must be {what}"),
            }
        } else {
            src.invalid_value("runs", runs, what)
        }
        .into());
    }
    let seed = file.seed.unwrap_or(DEFAULT_SEED);
    if seed.checked_add(runs as u64 - 1).is_none() {
        return Err(src
            .invalid_value(
                "seed",
                seed,
                format!(
                    "at most {} with {runs} runs (seed + runs − 1 must fit in 64 bits)",
                    u64::MAX - (runs as u64 - 1)
                ),
            )
            .into());
    }
    Ok((runs, seed))
}

/// Every `reference` must be one of the sweep's estimators (as loaded).
fn check_references(
    src: &SourceDoc,
    file: &SweepToml,
    references: &[String],
    estimators: &[String],
) -> Result<(), SweepError> {
    for (i, r) in references.iter().enumerate() {
        if !estimators.contains(r) {
            let key = match &file.reference {
                Some(OneOrMany::Many(_)) => format!("reference[{i}]"),
                _ => "reference".to_string(),
            };
            return Err(src
                .invalid_value(
                    &key,
                    format!("{r:?}"),
                    format!("one of the sweep's estimators: {}", estimators.join(", ")),
                )
                .into());
        }
    }
    Ok(())
}

/// Validates a parsed sweep file; `dir` is the folder `base` is relative
/// to and `stem` the default name.
pub fn load_sweep_source(
    src: &SourceDoc,
    dir: &Path,
    stem: &str,
    opts: &LoadOptions,
) -> Result<SweepPlan, SweepError> {
    let file: SweepToml = src.deserialize()?;
    let name = file.name.clone().unwrap_or_else(|| stem.to_string());
    if !is_safe_name(&name) {
        return Err(src
            .invalid_value(
                "name",
                format!("{name:?}"),
                "a non-empty name of letters, digits, `_` and `-` (it names the output folder)",
            )
            .into());
    }
    let (runs, seed) = runs_and_seed(src, &file, opts)?;

    let metrics = checked_metrics(src, &file, dir)?;
    let (base, base_doc, fixed) = base_with_fixed(src, dir, &file)?;
    let axes = resolve_axes(src, &file, &base_doc, &fixed)?;
    let n_cells = axes
        .iter()
        .try_fold(1usize, |acc, a| acc.checked_mul(a.values.len()))
        .filter(|&n| n <= MAX_CELLS);
    let Some(n_cells) = n_cells else {
        return Err(src
            .invalid_value(
                "axis",
                format!("{} axes", axes.len()),
                format!("at most {MAX_CELLS} cells in all (the product of the axis lengths)"),
            )
            .into());
    };

    let references: Vec<String> = match &file.reference {
        None => Vec::new(),
        Some(OneOrMany::One(s)) => vec![s.clone()],
        Some(OneOrMany::Many(v)) => v.clone(),
    };

    let paired_axis = match &file.paired_axis {
        None => (!axes.is_empty()).then_some(0),
        Some(name) => match axes.iter().position(|a| &a.column == name) {
            Some(i) => Some(i),
            None => {
                let cols: Vec<String> = axes.iter().map(|a| format!("`{}`", a.column)).collect();
                return Err(src
                    .invalid_value(
                        "paired_axis",
                        format!("{name:?}"),
                        format!("the path or name of an axis: {}", cols.join(", ")),
                    )
                    .into());
            }
        },
    };

    let cells = build_cells(src, &base, &base_doc, &axes, &fixed, n_cells)?;
    // Estimators as loaded (the base's list when the file gives none), and
    // the references among them.
    let estimators: Vec<String> = cells
        .first()
        .map(|c| {
            c.scenario
                .estimators
                .iter()
                .map(|e| e.name().to_string())
                .collect()
        })
        .unwrap_or_default();
    check_references(src, &file, &references, &estimators)?;

    let plot_estimators = match &file.plot_estimators {
        None => estimators.clone(),
        Some(list) => {
            let allowed: Vec<&str> = estimators.iter().map(String::as_str).collect();
            check_names(src, "plot_estimators", list, &allowed)?;
            list.clone()
        }
    };

    Ok(SweepPlan {
        name,
        description: file.description.clone(),
        file: src.file().to_string(),
        base,
        runs,
        seed,
        estimators,
        metrics,
        references,
        paired_axis,
        plot_estimators,
        axes,
        cells,
    })
}

/// The estimator names and metrics of the file, checked and positioned.
fn checked_metrics(
    src: &SourceDoc,
    file: &SweepToml,
    dir: &Path,
) -> Result<Vec<String>, SweepError> {
    // Estimators and metrics: names checked here, positioned in this file.
    if let Some(list) = &file.estimators {
        if list.is_empty() {
            return Err(src
                .invalid_value("estimators", "[]", "a non-empty list of estimator names")
                .into());
        }
        // External estimators declared in the base scenario are names too.
        let external = SourceDoc::read(&normalise(&dir.join(&file.base)))
            .map(|s| crate::external::declared_names(&s))
            .unwrap_or_default();
        let mut allowed: Vec<&str> = ESTIMATOR_NAMES.to_vec();
        allowed.extend(external.iter().map(String::as_str));
        check_names(src, "estimators", list, &allowed)?;
    }
    Ok(match &file.metrics {
        Some(list) => {
            if list.is_empty() {
                return Err(src
                    .invalid_value("metrics", "[]", "a non-empty list of metric names")
                    .into());
            }
            check_names(src, "metrics", list, &METRIC_NAMES)?;
            list.clone()
        }
        None => METRIC_NAMES.iter().map(|s| s.to_string()).collect(),
    })
}

/// A fixed override: (path, value, the sweep key that set it).
type Fixed = (String, Value, String);

/// The base scenario (valid before any edit) with the fixed overrides
/// applied: its path, its document and the overrides.
fn base_with_fixed(
    src: &SourceDoc,
    dir: &Path,
    file: &SweepToml,
) -> Result<(PathBuf, DocumentMut, Vec<Fixed>), SweepError> {
    // The base scenario, before any edit, must itself be valid.
    let base = normalise(&dir.join(&file.base));
    let base_src = SourceDoc::read(&base)
        .and_then(|s| crate::load_scenario_source(&s).map(|_| s))
        .map_err(|source| {
            let (line, column, _) = src.position("base");
            SweepError::Base(Box::new(BaseError {
                file: src.file().to_string(),
                line,
                column,
                base: file.base.clone(),
                source,
            }))
        })?;

    // Fixed overrides: `set`, then `estimators` and `warmup_s`.
    let mut fixed: Vec<Fixed> = Vec::new();
    for (path, value, key) in inline_set(src, &["set"])? {
        fixed.push((path, value, key));
    }
    if let Some(list) = &file.estimators {
        let arr: toml_edit::Array = list.iter().map(|s| s.as_str()).collect();
        fixed.push((
            "estimators.run".into(),
            Value::Array(arr),
            "estimators".into(),
        ));
    }
    if let Some(w) = file.warmup_s {
        fixed.push(("metrics.warmup_s".into(), Value::from(w), "warmup_s".into()));
    }
    let mut base_doc = base_src.to_mut();
    for (path, value, key) in &fixed {
        apply_override(&mut base_doc, path, value.clone()).map_err(|e| positioned(src, key, e))?;
    }

    Ok((base, base_doc, fixed))
}

/// Every axis, resolved; no path set twice.
fn resolve_axes(
    src: &SourceDoc,
    file: &SweepToml,
    base_doc: &DocumentMut,
    fixed: &[Fixed],
) -> Result<Vec<AxisPlan>, SweepError> {
    // Axes.
    let mut axes: Vec<AxisPlan> = Vec::with_capacity(file.axis.len());
    for (i, a) in file.axis.iter().enumerate() {
        let axis = resolve_axis(src, i, a, base_doc)?;
        if let Some(j) = axes.iter().position(|b| b.column == axis.column) {
            let key = if a.path.is_some() {
                format!("axis[{i}].path")
            } else {
                format!("axis[{i}].name")
            };
            return Err(src
                .invalid_value(
                    &key,
                    &axis.column,
                    format!("different from axis[{j}]'s (one column per axis)"),
                )
                .into());
        }
        axes.push(axis);
    }
    // A path set by two axes would make the cell depend on axis order.
    for (i, a) in axes.iter().enumerate() {
        for (j, b) in axes.iter().enumerate().skip(i + 1) {
            let pa: Vec<&String> = a.overrides.iter().flatten().map(|(p, _)| p).collect();
            if let Some((p, _)) = b.overrides.iter().flatten().find(|(p, _)| pa.contains(&p)) {
                let key = b
                    .keys
                    .first()
                    .cloned()
                    .unwrap_or_else(|| format!("axis[{j}]"));
                return Err(src
                    .invalid_value(
                        &key,
                        p,
                        format!("a path no other axis sets (axis[{i}] sets `{p}` too)"),
                    )
                    .into());
            }
        }
    }
    // A fixed override that an axis also sets would be silently replaced.
    for (path, _, key) in fixed {
        if let Some((i, _)) = axes
            .iter()
            .enumerate()
            .find(|(_, a)| a.overrides.iter().flatten().any(|(p, _)| p == path))
        {
            return Err(invalid_at(
                src,
                key,
                path,
                format!("a path no axis sets (axis[{i}] sets `{path}`)"),
            ));
        }
    }

    Ok(axes)
}

/// Every cell: the base with the fixed overrides, then the cell's, loaded
/// and validated as a scenario.
fn build_cells(
    src: &SourceDoc,
    base: &Path,
    base_doc: &DocumentMut,
    axes: &[AxisPlan],
    fixed: &[Fixed],
    n_cells: usize,
) -> Result<Vec<CellPlan>, SweepError> {
    // Every cell: the base with the fixed overrides, then the cell's.
    let mut cells = Vec::with_capacity(n_cells);
    for index in 0..n_cells {
        let mut coords = vec![0usize; axes.len()];
        let mut rest = index;
        for (k, a) in axes.iter().enumerate().rev() {
            coords[k] = rest % a.values.len();
            rest /= a.values.len();
        }
        let params: Vec<(String, String)> = axes
            .iter()
            .zip(&coords)
            .map(|(a, &c)| (a.column.clone(), a.values[c].clone()))
            .collect();
        let shown: Vec<String> = params.iter().map(|(k, v)| format!("{k} = {v}")).collect();
        let mut doc = base_doc.clone();
        for (a, &c) in axes.iter().zip(&coords) {
            for (path, value) in &a.overrides[c] {
                // Paths were checked when the axis was resolved.
                apply_override(&mut doc, path, value.clone())
                    .map_err(|e| positioned(src, &a.keys[c], e))?;
            }
        }
        let label = format!(
            "{} (sweep {}, cell {index}: {})",
            base.display(),
            src.file(),
            if shown.is_empty() {
                "no axes".to_string()
            } else {
                shown.join(", ")
            }
        );
        let scenario = crate::load_scenario_doc(&doc, &label).map_err(|source| {
            // Point at the sweep key that set the offending scenario key.
            let bad = source.key().map(template_of);
            let from_axis = axes.iter().zip(&coords).find_map(|(a, &c)| {
                a.overrides[c]
                    .iter()
                    .any(|(p, _)| bad.as_deref() == Some(template_of(p).as_str()))
                    .then(|| a.keys[c].clone())
            });
            let from_fixed = fixed
                .iter()
                .rev()
                .find(|(p, _, _)| bad.as_deref() == Some(template_of(p).as_str()))
                .map(|(_, _, k)| k.clone());
            let key = from_axis
                .or(from_fixed)
                .or_else(|| axes.first().map(|a| a.keys[coords[0]].clone()))
                .unwrap_or_else(|| "base".to_string());
            let (line, column, _) = position(src, &key);
            SweepError::Cell(Box::new(CellError {
                file: src.file().to_string(),
                line,
                column,
                value: literal(src, &key).unwrap_or_default(),
                key,
                cell: index,
                params: shown.join(", "),
                source,
            }))
        })?;
        cells.push(CellPlan {
            coords,
            params,
            scenario,
        });
    }

    Ok(cells)
}

/// A name that is safe as one directory component.
fn is_safe_name(name: &str) -> bool {
    !name.is_empty()
        && name != "."
        && name != ".."
        && name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-' || c == '.')
}

/// Lexical normalisation (`a/b/../c` → `a/c`) so that messages name the
/// base file plainly; symlinks are not resolved.
fn normalise(p: &Path) -> PathBuf {
    let mut out = PathBuf::new();
    for c in p.components() {
        match c {
            Component::CurDir => {}
            Component::ParentDir => {
                let can_pop = matches!(out.components().next_back(), Some(Component::Normal(_)));
                if can_pop {
                    out.pop();
                } else {
                    out.push("..");
                }
            }
            other => out.push(other.as_os_str()),
        }
    }
    out
}

fn check_names(
    src: &SourceDoc,
    key: &str,
    names: &[String],
    allowed: &[&str],
) -> Result<(), ConfigError> {
    for (i, n) in names.iter().enumerate() {
        if !allowed.contains(&n.as_str()) {
            return Err(src.invalid_value(
                &format!("{key}[{i}]"),
                format!("{n:?}"),
                format!("one of {}", allowed.join(", ")),
            ));
        }
    }
    for (i, n) in names.iter().enumerate() {
        if names[..i].contains(n) {
            return Err(src.invalid_value(
                &format!("{key}[{i}]"),
                format!("{n:?}"),
                "listed once (it is already in the list)",
            ));
        }
    }
    Ok(())
}

/// An override error (unknown path, index out of range) positioned at the
/// sweep-file key that gave it; the message lists the valid paths.
fn positioned(src: &SourceDoc, key: &str, e: ConfigError) -> SweepError {
    let (line, column, _) = position(src, key);
    let value = literal(src, key).unwrap_or_default();
    let allowed = match &e {
        ConfigError::UnknownPath { path, valid } => format!(
            "a scenario config path (array indices as `[1]`); {}",
            crate::error::path_hint(path, valid)
        ),
        ConfigError::BadOverride { message, .. } => {
            format!("a path that can be set ({message})")
        }
        other => other.to_string(),
    };
    ConfigError::InvalidValue {
        file: src.file().to_string(),
        line,
        column,
        key: key.to_string(),
        value,
        allowed,
        defaulted: false,
    }
    .into()
}
