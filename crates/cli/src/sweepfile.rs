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

use crate::config::spans::{line_col, template_of};
use crate::config::{
    self, apply_override, estimators::ESTIMATOR_NAMES, scenario_paths, ConfigError, Scenario,
    SourceDoc,
};
use serde::de::IgnoredAny;
use serde::Deserialize;
use std::collections::BTreeMap;
use std::ops::Range;
use std::path::{Component, Path, PathBuf};
use toml_edit::{DocumentMut, Item, TableLike, Value};
use vdbench_sweep::table::format_f64;
use vdbench_sweep::{Cell, Grid, RunSpec, METRIC_NAMES};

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

/// A validated sweep: everything `vdbench sweep` needs to run it.
#[derive(Debug, Clone)]
pub struct SweepPlan {
    /// Sweep name (a safe directory name).
    pub name: String,
    /// Free-text description.
    pub description: String,
    /// The sweep file as named in messages.
    pub file: String,
    /// The base scenario file (resolved against the sweep file's folder).
    pub base: PathBuf,
    /// Runs per cell.
    pub runs: usize,
    /// Seed of run 0 (run i uses `seed + i`).
    pub seed: u64,
    /// Estimator names, in output order.
    pub estimators: Vec<String>,
    /// Metrics of the tables, in column order.
    pub metrics: Vec<String>,
    /// Reference estimators of the paired differences (may be empty).
    pub references: Vec<String>,
    /// Axis whose first value every other value is compared with, per seed.
    pub paired_axis: Option<usize>,
    /// Estimators drawn on the plots (all by default).
    pub plot_estimators: Vec<String>,
    /// The axes, outermost first.
    pub axes: Vec<AxisPlan>,
    /// The cells, first axis outermost.
    pub cells: Vec<CellPlan>,
}

impl SweepPlan {
    /// The engine's grid: one [`Cell`] per cell, its spec the cell's scenario.
    pub fn grid(&self) -> Grid<RunSpec> {
        Grid {
            cells: self
                .cells
                .iter()
                .map(|c| Cell {
                    params: c.params.clone(),
                    spec: c.scenario.run_spec(),
                })
                .collect(),
        }
    }

    /// The index of the cell at `coords` (first axis outermost).
    pub fn cell_index(&self, coords: &[usize]) -> usize {
        coords
            .iter()
            .zip(&self.axes)
            .fold(0, |acc, (&c, a)| acc * a.values.len() + c)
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

    // Estimators and metrics: names checked here, positioned in this file.
    if let Some(list) = &file.estimators {
        if list.is_empty() {
            return Err(src
                .invalid_value("estimators", "[]", "a non-empty list of estimator names")
                .into());
        }
        // External estimators declared in the base scenario are names too.
        let external = SourceDoc::read(&normalise(&dir.join(&file.base)))
            .map(|s| config::external::declared_names(&s))
            .unwrap_or_default();
        let mut allowed: Vec<&str> = ESTIMATOR_NAMES.to_vec();
        allowed.extend(external.iter().map(String::as_str));
        check_names(src, "estimators", list, &allowed)?;
    }
    let metrics: Vec<String> = match &file.metrics {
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
    };

    // The base scenario, before any edit, must itself be valid.
    let base = normalise(&dir.join(&file.base));
    let base_src = SourceDoc::read(&base)
        .and_then(|s| config::load_scenario_source(&s).map(|_| s))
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
    let mut fixed: Vec<(String, Value, String)> = Vec::new();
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

    // Axes.
    let mut axes: Vec<AxisPlan> = Vec::with_capacity(file.axis.len());
    for (i, a) in file.axis.iter().enumerate() {
        let axis = resolve_axis(src, i, a, &base_doc)?;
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
    for (path, _, key) in &fixed {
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
        let scenario = config::load_scenario_doc(&doc, &label).map_err(|source| {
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
        ConfigError::UnknownPath { valid, .. } => format!(
            "a scenario config path (array indices as `[1]`); valid paths: {}",
            valid.join(", ")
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

/// A place in the sweep document: `toml_edit` has different types for
/// items, array-of-tables entries and values inside arrays or inline tables.
enum Node<'a> {
    Item(&'a Item),
    Table(&'a toml_edit::Table),
    Value(&'a Value),
}

impl<'a> Node<'a> {
    fn value(&self) -> Option<&'a Value> {
        match *self {
            Node::Item(Item::Value(v)) => Some(v),
            Node::Value(v) => Some(v),
            _ => None,
        }
    }

    fn table_like(&self) -> Option<&'a dyn TableLike> {
        match self {
            Node::Item(i) => i.as_table_like(),
            Node::Table(t) => Some(*t as &dyn TableLike),
            Node::Value(v) => v.as_inline_table().map(|t| t as &dyn TableLike),
        }
    }
}

/// The node at a dotted sweep-file path (`axis[1].cells[0].set`).
fn node_at<'a>(src: &'a SourceDoc, path: &str) -> Option<Node<'a>> {
    use config::spans::Segment;
    let mut node = Node::Item(src.document().as_item());
    for seg in config::spans::parse_path(path)? {
        node = match seg {
            Segment::Key(k) => match node {
                Node::Value(v) => Node::Value(v.as_inline_table()?.get(&k)?),
                other => Node::Item(other.table_like()?.get(&k)?),
            },
            Segment::Index(i) => match node {
                Node::Item(Item::ArrayOfTables(a)) => Node::Table(a.get(i)?),
                Node::Item(Item::Value(Value::Array(a))) | Node::Value(Value::Array(a)) => {
                    Node::Value(a.get(i)?)
                }
                _ => return None,
            },
        };
    }
    Some(node)
}

/// The table (or inline table) at a dotted sweep-file path.
fn table_like_at<'a>(src: &'a SourceDoc, path: &str) -> Option<&'a dyn TableLike> {
    node_at(src, path)?.table_like()
}

/// The value at a dotted sweep-file path.
fn value_at<'a>(src: &'a SourceDoc, path: &str) -> Option<&'a Value> {
    node_at(src, path)?.value()
}

/// Where a sweep-file key is written: its value's span and whether the key
/// exists (else the nearest written ancestor's span). The last step may be
/// a quoted config path inside a `set` table:
/// `axis[1].cells[0].set."estimators.cascade.n"`.
fn span_of_key(src: &SourceDoc, key: &str) -> (Range<usize>, bool) {
    if let Some((table, quoted)) = key.split_once(".\"") {
        let inner = quoted.trim_end_matches('"');
        let found = table_like_at(src, table).and_then(|t| {
            t.get(inner)
                .and_then(|v| v.span())
                .or_else(|| t.key(inner).and_then(|k| k.span()))
        });
        return match found {
            Some(s) => (s, true),
            None => (
                config::spans::span_of_path(src.document(), table).span,
                false,
            ),
        };
    }
    let loc = config::spans::span_of_path(src.document(), key);
    (loc.span, loc.exact)
}

fn position(src: &SourceDoc, key: &str) -> (usize, usize, bool) {
    let (span, exact) = span_of_key(src, key);
    let (line, column) = line_col(src.text(), span.start);
    (line, column, exact)
}

/// The text of a key's value as written, on one line.
fn literal(src: &SourceDoc, key: &str) -> Option<String> {
    let (span, exact) = span_of_key(src, key);
    if !exact {
        return None;
    }
    src.text()
        .get(span)
        .map(|s| s.split_whitespace().collect::<Vec<_>>().join(" "))
}

/// An [`ConfigError::InvalidValue`] positioned at a sweep-file key; `value`
/// is shown when the key is not written.
fn invalid_at(src: &SourceDoc, key: &str, value: &str, allowed: impl Into<String>) -> SweepError {
    let (line, column, _) = position(src, key);
    ConfigError::InvalidValue {
        file: src.file().to_string(),
        line,
        column,
        key: key.to_string(),
        value: literal(src, key).unwrap_or_else(|| value.to_string()),
        allowed: allowed.into(),
        defaulted: false,
    }
    .into()
}

/// The `(config path, value, sweep-file key)` entries of the `set` table at
/// `table` (a list of path segments joined with `.`).
fn inline_set(src: &SourceDoc, table: &[&str]) -> Result<Vec<(String, Value, String)>, SweepError> {
    let key = table.join(".");
    let Some(t) = table_like_at(src, &key) else {
        return Ok(Vec::new());
    };
    let mut out = Vec::new();
    for (path, item) in t.iter() {
        let sweep_key = format!("{key}.\"{path}\"");
        let Some(v) = item.as_value() else {
            return Err(invalid_at(
                src,
                &sweep_key,
                "<a table>",
                "a value (write each config path as one quoted key, e.g. \"gnss.rate_hz\" = 2)",
            ));
        };
        out.push((path.to_string(), clean(v), sweep_key));
    }
    Ok(out)
}

/// A value without the surrounding whitespace and comments of its source.
fn clean(v: &Value) -> Value {
    let mut v = v.clone();
    v.decor_mut().clear();
    v
}

/// The table text of a value: strings bare, floats in the tables' shortest
/// round-trip form, anything else as TOML.
pub fn value_text(v: &Value) -> String {
    match v {
        Value::String(s) => s.value().clone(),
        Value::Integer(i) => i.value().to_string(),
        Value::Float(f) => format_f64(*f.value()),
        Value::Boolean(b) => b.value().to_string(),
        other => clean(other).to_string().trim().to_string(),
    }
}

fn numeric(v: &Value) -> Option<f64> {
    match v {
        Value::Integer(i) => Some(*i.value() as f64),
        Value::Float(f) => Some(*f.value()).filter(|x| x.is_finite()),
        _ => None,
    }
}

/// An axis's parts before its values are checked.
struct Resolved {
    column: String,
    label: String,
    values: Vec<Value>,
    overrides: Vec<Vec<(String, Value)>>,
    keys: Vec<String>,
}

fn resolve_axis(
    src: &SourceDoc,
    i: usize,
    a: &AxisToml,
    base_doc: &DocumentMut,
) -> Result<AxisPlan, SweepError> {
    let here = format!("axis[{i}]");
    let given = [a.values.is_some(), a.range.is_some(), a.cells.is_some()]
        .iter()
        .filter(|&&g| g)
        .count();
    if given != 1 {
        return Err(invalid_at(
            src,
            &here,
            "<a table>",
            "a table with exactly one of `values`, `range` or `cells`",
        ));
    }
    let scale = a.scale.unwrap_or_default();
    let Resolved {
        column,
        label,
        values,
        overrides,
        keys,
    } = if let Some(cells) = &a.cells {
        if a.path.is_some() {
            return Err(invalid_at(
                src,
                &format!("{here}.path"),
                "",
                "absent on a linked axis (each cell's `set` names its paths)",
            ));
        }
        let Some(name) = a.name.clone() else {
            let (line, column, _) = position(src, &here);
            return Err(ConfigError::MissingKey {
                file: src.file().to_string(),
                line,
                column,
                key: format!("{here}.name"),
            }
            .into());
        };
        if cells.is_empty() {
            return Err(invalid_at(
                src,
                &format!("{here}.cells"),
                "[]",
                "a non-empty array",
            ));
        }
        let mut labels = Vec::new();
        let mut overrides = Vec::new();
        let mut keys = Vec::new();
        for j in 0..cells.len() {
            let cell_key = format!("{here}.cells[{j}]");
            let label_v = value_at(src, &format!("{cell_key}.label"))
                .and_then(|v| v.as_str())
                .unwrap_or("")
                .to_string();
            if label_v.trim().is_empty() {
                return Err(invalid_at(
                    src,
                    &format!("{cell_key}.label"),
                    "\"\"",
                    "a non-empty label",
                ));
            }
            let set = inline_set(src, &[&format!("{cell_key}.set")])?;
            if set.is_empty() {
                return Err(invalid_at(
                    src,
                    &format!("{cell_key}.set"),
                    "{}",
                    "a table of at least one \"config.path\" = value",
                ));
            }
            let mut doc = base_doc.clone();
            for (path, value, key) in &set {
                apply_override(&mut doc, path, value.clone())
                    .map_err(|e| positioned(src, key, e))?;
            }
            labels.push(Value::from(label_v.as_str()));
            overrides.push(set.iter().map(|(p, v, _)| (p.clone(), v.clone())).collect());
            keys.push(format!("{cell_key}.label"));
        }
        Resolved {
            column: name.clone(),
            label: name,
            values: labels,
            overrides,
            keys,
        }
    } else {
        let Some(path) = a.path.clone() else {
            let (line, column, _) = position(src, &here);
            return Err(ConfigError::MissingKey {
                file: src.file().to_string(),
                line,
                column,
                key: format!("{here}.path"),
            }
            .into());
        };
        // Path check once per axis (apply_override names the valid paths).
        let valid = scenario_paths();
        if !valid.contains(&template_of(&path)) {
            return Err(positioned(
                src,
                &format!("{here}.path"),
                ConfigError::UnknownPath {
                    path: path.clone(),
                    valid,
                },
            ));
        }
        let (values, keys) = if a.values.is_some() {
            let arr = value_at(src, &format!("{here}.values")).and_then(|v| v.as_array());
            let values: Vec<Value> = arr
                .map(|a| a.iter().map(clean).collect())
                .unwrap_or_default();
            if values.is_empty() {
                return Err(invalid_at(
                    src,
                    &format!("{here}.values"),
                    "[]",
                    "a non-empty array",
                ));
            }
            let keys = (0..values.len())
                .map(|j| format!("{here}.values[{j}]"))
                .collect();
            (values, keys)
        } else {
            let values = range_values(src, &format!("{here}.range"))?;
            let keys = vec![format!("{here}.range"); values.len()];
            (values, keys)
        };
        let mut doc = base_doc.clone();
        apply_override(&mut doc, &path, values[0].clone())
            .map_err(|e| positioned(src, &format!("{here}.path"), e))?;
        let overrides = values
            .iter()
            .map(|v| vec![(path.clone(), v.clone())])
            .collect();
        let label = a.name.clone().unwrap_or_else(|| path.clone());
        Resolved {
            column: path,
            label,
            values,
            overrides,
            keys,
        }
    };

    let texts: Vec<String> = values.iter().map(value_text).collect();
    for (j, t) in texts.iter().enumerate() {
        if let Some(k) = texts[..j].iter().position(|o| o == t) {
            return Err(invalid_at(
                src,
                &keys[j],
                t,
                format!("distinct from the other values of the axis (value {k} is the same)"),
            ));
        }
    }
    let numbers: Option<Vec<f64>> = if a.cells.is_some() {
        None
    } else {
        values.iter().map(numeric).collect()
    };
    if scale == AxisScale::Log {
        let ok = numbers.as_ref().is_some_and(|n| n.iter().all(|&x| x > 0.0));
        if !ok {
            return Err(invalid_at(
                src,
                &format!("{here}.scale"),
                "\"log\"",
                "\"linear\" for this axis: a log scale needs numbers > 0",
            ));
        }
    }
    Ok(AxisPlan {
        column,
        label,
        values: texts,
        numeric: numbers,
        scale,
        overrides,
        keys,
    })
}

/// The inclusive range at `key` (see the module docs' Decision).
fn range_values(src: &SourceDoc, key: &str) -> Result<Vec<Value>, SweepError> {
    let part = |name: &str| -> Result<&Value, SweepError> {
        value_at(src, &format!("{key}.{name}"))
            .ok_or_else(|| invalid_at(src, key, "<a table>", format!("a table with `{name}`")))
    };
    let (start, stop, step) = (part("start")?, part("stop")?, part("step")?);
    let bad = |what: &str| invalid_at(src, key, "", what.to_string());
    if let (Value::Integer(a), Value::Integer(b), Value::Integer(s)) = (start, stop, step) {
        let (a, b, s) = (*a.value(), *b.value(), *s.value());
        if s <= 0 {
            return Err(invalid_at(
                src,
                &format!("{key}.step"),
                "",
                "an integer > 0",
            ));
        }
        if b < a {
            return Err(invalid_at(
                src,
                &format!("{key}.stop"),
                "",
                format!(">= start ({a})"),
            ));
        }
        let span = b
            .checked_sub(a)
            .ok_or_else(|| bad("a range whose length fits in 64 bits"))?;
        if span % s != 0 {
            return Err(invalid_at(
                src,
                &format!("{key}.stop"),
                "",
                format!("start + a whole number of steps: {a} + k·{s}"),
            ));
        }
        let count = span / s + 1;
        if count as u64 > MAX_RANGE_VALUES as u64 {
            return Err(bad(&format!(
                "at most {MAX_RANGE_VALUES} values (this range has {count})"
            )));
        }
        return Ok((0..count).map(|k| Value::from(a + k * s)).collect());
    }
    let num = |v: &Value, name: &str| -> Result<f64, SweepError> {
        numeric(v).ok_or_else(|| invalid_at(src, &format!("{key}.{name}"), "", "a finite number"))
    };
    let (a, b, s) = (num(start, "start")?, num(stop, "stop")?, num(step, "step")?);
    if s <= 0.0 {
        return Err(invalid_at(src, &format!("{key}.step"), "", "a number > 0"));
    }
    if b < a {
        return Err(invalid_at(
            src,
            &format!("{key}.stop"),
            "",
            format!(">= start ({})", format_f64(a)),
        ));
    }
    // Decimals of the shortest form of each number (Display never uses an
    // exponent for f64).
    let decimals = |x: f64| format!("{x}").split_once('.').map_or(0, |(_, f)| f.len());
    let d = decimals(a).max(decimals(b)).max(decimals(s));
    const MAX_DECIMALS: usize = 12;
    if d > MAX_DECIMALS {
        return Err(bad(&format!(
            "numbers with at most {MAX_DECIMALS} decimals (the values are computed from integers)"
        )));
    }
    let scale = 10f64.powi(d as i32);
    let to_int = |x: f64| -> Option<i64> {
        let y = (x * scale).round();
        // Exactly representable integers only (|y| < 2^53).
        (y.abs() < 9.007_199_254_740_992e15).then_some(y as i64)
    };
    let (Some(ai), Some(bi), Some(si)) = (to_int(a), to_int(b), to_int(s)) else {
        return Err(bad("numbers small enough to scale to exact integers"));
    };
    if si == 0 {
        return Err(invalid_at(src, &format!("{key}.step"), "", "a number > 0"));
    }
    if (bi - ai) % si != 0 {
        return Err(invalid_at(
            src,
            &format!("{key}.stop"),
            "",
            format!(
                "start + a whole number of steps: {} + k·{}",
                format_f64(a),
                format_f64(s)
            ),
        ));
    }
    let count = (bi - ai) / si + 1;
    if count as u64 > MAX_RANGE_VALUES as u64 {
        return Err(bad(&format!(
            "at most {MAX_RANGE_VALUES} values (this range has {count})"
        )));
    }
    // Integer numerator / power of ten: the division is correctly rounded,
    // so each value is the double nearest to its decimal.
    Ok((0..count)
        .map(|k| Value::from((ai + k * si) as f64 / scale))
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn base_dir() -> PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/sweeps")
    }

    fn load(text: &str) -> Result<SweepPlan, SweepError> {
        let src = SourceDoc::parse(text, "t.toml").expect("syntax");
        load_sweep_source(&src, &base_dir(), "t", &LoadOptions::default())
    }

    fn err(text: &str) -> String {
        match load(text) {
            Ok(_) => panic!("expected an error for:\n{text}"),
            Err(e) => {
                let mut s = e.to_string();
                let mut cur: Option<&dyn std::error::Error> = std::error::Error::source(&e);
                while let Some(c) = cur {
                    s.push_str(": ");
                    s.push_str(&c.to_string());
                    cur = c.source();
                }
                s
            }
        }
    }

    const HEAD: &str = "base = \"../straight.toml\"\nruns = 3\n";

    #[test]
    fn ranges_are_exact_decimals_without_drift() {
        let p = load(&format!(
            "{HEAD}[[axis]]\npath = \"estimators.cascade.beta\"\nrange = {{ start = 1.0, stop = 1.6, step = 0.05 }}\n"
        ))
        .expect("valid");
        let a = &p.axes[0];
        assert_eq!(a.values.len(), 13);
        assert_eq!(a.values[0], "1");
        assert_eq!(a.values[1], "1.05");
        assert_eq!(a.values[7], "1.35");
        assert_eq!(a.values[12], "1.6");
        // The doubles are those of the decimals, bit for bit.
        let n = a.numeric.as_ref().expect("numeric");
        assert_eq!(n[7].to_bits(), 1.35f64.to_bits());
        assert_eq!(n[2].to_bits(), 1.1f64.to_bits());
        // Accumulating 0.05 would have drifted: 1.0 + 0.05·7 summed ≠ 1.35.
        let drift = (0..7).fold(1.0f64, |x, _| x + 0.05);
        assert_ne!(drift.to_bits(), 1.35f64.to_bits());
        assert_eq!(p.cells[7].scenario.estimator_params.cascade.beta, 1.35);
    }

    #[test]
    fn integer_ranges_stay_integers() {
        let p = load(&format!(
            "{HEAD}[[axis]]\npath = \"estimators.cascade.n\"\nrange = {{ start = 2, stop = 8, step = 3 }}\n"
        ))
        .expect("valid");
        assert_eq!(p.axes[0].values, ["2", "5", "8"]);
        assert_eq!(p.cells[2].scenario.estimator_params.cascade.n, 8);
    }

    #[test]
    fn axes_multiply_first_outermost() {
        let p = load(&format!(
            "{HEAD}[[axis]]\npath = \"gnss.rate_hz\"\nvalues = [1, 2]\n[[axis]]\nname = \"profile\"\ncells = [\n  {{ label = \"sliding\", set = {{ \"estimators.cascade.gnss_gain.kind\" = \"sliding\" }} }},\n  {{ label = \"binary inf\", set = {{ \"estimators.cascade.gnss_gain.kind\" = \"binary\", \"estimators.cascade.gnss_gain.g_max\" = \"inf\" }} }},\n  {{ label = \"none\", set = {{ \"estimators.cascade.gnss_gain.kind\" = \"none\" }} }},\n]\n"
        ))
        .expect("valid");
        assert_eq!(p.cells.len(), 6);
        let params: Vec<String> = p
            .cells
            .iter()
            .map(|c| format!("{}/{}", c.params[0].1, c.params[1].1))
            .collect();
        assert_eq!(
            params,
            [
                "1/sliding",
                "1/binary inf",
                "1/none",
                "2/sliding",
                "2/binary inf",
                "2/none"
            ]
        );
        assert_eq!(p.cells[4].scenario.sim.gnss.rate_hz, 2.0);
        let g = &p.cells[4].scenario.estimator_params.cascade.gnss_gain;
        assert!(g.g_max.is_infinite(), "{g:?}");
        assert_eq!(p.cell_index(&[1, 1]), 4);
        assert_eq!(p.axes[1].numeric, None);
        assert_eq!(p.paired_axis, Some(0));
        // Common settings come from the base.
        assert_eq!(p.estimators, ["cascade", "naive-ca", "ins-ekf", "ins-rts"]);
        assert_eq!(p.metrics.len(), METRIC_NAMES.len());
        assert_eq!(p.name, "t");
    }

    #[test]
    fn fixed_settings_apply_to_every_cell() {
        let p = load(&format!(
            "{HEAD}estimators = [\"cascade\", \"ins-ekf\"]\nwarmup_s = 5.0\nreference = \"ins-ekf\"\nset = {{ \"sim.duration_s\" = 30.0, \"metrics.steady_state_window_s\" = [10.0, 30.0] }}\n[[axis]]\npath = \"gnss.rate_hz\"\nvalues = [1, 4]\n"
        ))
        .expect("valid");
        for c in &p.cells {
            assert_eq!(c.scenario.sim.sim.duration_s, 30.0);
            assert_eq!(c.scenario.metrics.warmup_s, 5.0);
            assert_eq!(c.scenario.estimators.len(), 2);
        }
        assert_eq!(p.references, ["ins-ekf"]);
        assert_eq!(p.grid().cells.len(), 2);
    }

    #[test]
    fn errors_name_file_line_column() {
        let e = err(&format!(
            "{HEAD}[[axis]]\npath = \"gnss.rate\"\nvalues = [1]\n"
        ));
        assert!(
            e.starts_with(
                "t.toml:4:8: axis[0].path = \"gnss.rate\": must be a scenario config path"
            ),
            "{e}"
        );
        assert!(e.contains("gnss.rate_hz"), "{e}");
        let e = err(&format!("{HEAD}metrics = [\"vel_rmse_mps\", \"speed\"]\n"));
        assert!(
            e.starts_with("t.toml:3:28: metrics[1] = \"speed\": must be one of pos_rmse_m,"),
            "{e}"
        );
        let e = err(&format!(
            "{HEAD}[[axis]]\npath = \"estimators.cascade.beta\"\nrange = {{ start = 1.0, stop = 1.62, step = 0.05 }}\n"
        ));
        assert!(e.starts_with("t.toml:5:"), "{e}");
        assert!(e.contains("axis[0].range.stop"), "{e}");
        assert!(e.contains("whole number of steps"), "{e}");
        let e = err(&format!(
            "{HEAD}[[axis]]\npath = \"estimators.cascade.beta\"\nrange = {{ start = 1.0, stop = 1.6, step = -0.05 }}\n"
        ));
        assert!(e.contains("axis[0].range.step"), "{e}");
        assert!(e.contains("> 0"), "{e}");
        let e = err(&format!("{HEAD}speed = 3\n"));
        assert!(e.starts_with("t.toml:3:1: unknown key `speed`"), "{e}");
        let e = err(&format!(
            "{HEAD}[[axis]]\npath = \"gnss.rate_hz\"\nvalues = [1, -2]\n"
        ));
        assert!(
            e.starts_with("t.toml:5:14: axis[0].values[1] = -2: cell 1 (gnss.rate_hz = -2) is not a valid scenario"),
            "{e}"
        );
        assert!(e.contains("gnss.rate_hz = -2: must be > 0"), "{e}");
        let e = err(&format!(
            "{HEAD}[[axis]]\nname = \"p\"\ncells = [{{ label = \"a\", set = {{ \"gnss.rat\" = 1 }} }}]\n"
        ));
        assert!(e.starts_with("t.toml:5:46: axis[0].cells[0].set.\"gnss.rat\" = 1: must be a scenario config path"), "{e}");
        let e = err(&format!("{HEAD}reference = \"bound\"\n"));
        assert!(
            e.contains("reference = \"bound\": must be one of the sweep's estimators"),
            "{e}"
        );
        let e = err("base = \"../nowhere.toml\"\nruns = 1\n");
        assert!(
            e.starts_with("t.toml:1:8: base = \"../nowhere.toml\""),
            "{e}"
        );
        let e = err(&format!(
            "{HEAD}[[axis]]\npath = \"gnss.rate_hz\"\nvalues = [1, 1.0]\n"
        ));
        assert!(e.contains("distinct"), "{e}");
        let e = err(&format!("{HEAD}[[axis]]\npath = \"gnss.rate_hz\"\n"));
        assert!(
            e.contains("exactly one of `values`, `range` or `cells`"),
            "{e}"
        );
        let e = err("base = \"../straight.toml\"\nruns = 0\n");
        assert!(
            e.starts_with("t.toml:2:8: runs = 0: must be an integer in 1..="),
            "{e}"
        );
    }

    #[test]
    fn a_path_is_set_in_one_place_only() {
        let e = err(&format!(
            "{HEAD}set = {{ \"gnss.rate_hz\" = 2 }}\n[[axis]]\npath = \"gnss.rate_hz\"\nvalues = [1, 4]\n"
        ));
        assert!(
            e.starts_with("t.toml:3:26: set.\"gnss.rate_hz\" = 2: must be a path no axis sets (axis[0] sets `gnss.rate_hz`)"),
            "{e}"
        );
        let e = err(&format!(
            "{HEAD}[[axis]]\npath = \"gnss.rate_hz\"\nvalues = [1]\n[[axis]]\nname = \"p\"\ncells = [{{ label = \"x\", set = {{ \"gnss.rate_hz\" = 2 }} }}]\n"
        ));
        assert!(e.contains("axis[1].cells[0].label"), "{e}");
        assert!(e.contains("axis[0] sets `gnss.rate_hz` too"), "{e}");
    }

    #[test]
    fn normalise_removes_dot_dot() {
        assert_eq!(
            normalise(Path::new("scenarios/sweeps/../straight.toml")),
            Path::new("scenarios/straight.toml")
        );
        assert_eq!(normalise(Path::new("../a/./b")), Path::new("../a/b"));
    }
}
