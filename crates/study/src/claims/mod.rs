//! `results/CLAIMS.md`: every claim of SPEC §8 with the sweep that tests
//! it, the numbers with their 95 % CIs (read from the sweeps' `table.csv`,
//! `paired.csv` and `axis_paired.csv`) and a verdict computed by a rule
//! written here and stated in the file.
//!
//! Each claim is split into **parts**, each a rule on one sweep's tables at
//! the thesis defaults. Parts that fail at the defaults are evaluated again
//! on their *condition sweep* (`cond_*`): the same axis crossed with a
//! `condition` axis that changes one thing the thesis does not pin down —
//! the vehicle time constant (mass), the body filter's process noise Q, the
//! GNSS gain's G_max, the GNSS noise model (white vs Gauss–Markov) and the
//! GNSS accuracy. Verdicts:
//!
//! * **holds** — every part holds at the defaults;
//! * **holds only when …** — some part fails at the defaults, and under
//!   each listed condition every part holds;
//! * **holds in part** — some parts hold at the defaults and no single
//!   swept condition makes all of them hold;
//! * **does not hold** — no part holds at the defaults and no condition
//!   makes the claim hold;
//! * **underpowered at N runs (needs ≈ M)** — no part is refuted at the
//!   defaults but some part can neither be confirmed nor refuted with the
//!   runs there are, and its observed effect has the claimed sign; M is
//!   estimated from the observed paired standard deviation (80 % power at
//!   the Holm-corrected level);
//! * **not supported at N runs** — the same, but the observed effect goes
//!   against the claim, so more runs would not resolve it in its favour;
//!
//! Trends ("decreases at every step") are judged on the per-seed paired
//! differences between consecutive levels (`steps_paired.csv`), each step a
//! one-sided Student-t test, with a Holm correction over the steps at a
//! family-wise 5 %: the trend holds when every step is significant in the
//! claimed direction, is refuted when some step is significant the other
//! way, and is otherwise not resolved. Every row used must have `n_nan = 0`
//! and `n` equal to the sweep's run count.
//! * **not evaluated** — a table is missing.
//!
//! The thresholds are written below, next to each rule, and were fixed
//! before the sweeps were run; nothing is tuned to make a claim hold.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;
use vdbench_types::portable;

use anyhow::{Context, Result};
use vdbench_sweep::write_atomic;

mod rules;
#[cfg(test)]
mod tests;
mod tuned;

use rules::{calibrate_command, claims, CALIBRATIONS};

/// Mean and 95 % CI of one table row.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Stat {
    /// Mean over the runs (or of the per-seed differences).
    pub mean: f64,
    /// Lower end of the 95 % CI.
    pub ci_low: f64,
    /// Upper end of the 95 % CI.
    pub ci_high: f64,
    /// Runs used (non-NaN).
    pub n: usize,
    /// Standard deviation over the runs (of the per-seed differences for a
    /// paired row); NaN where the table has no `std` column.
    pub sd: f64,
    /// Runs whose value was NaN.
    pub n_nan: usize,
}

impl Stat {
    /// Whether the CI contains `x`.
    pub fn ci_contains(&self, x: f64) -> bool {
        self.ci_low <= x && x <= self.ci_high
    }
}

/// `mean [low, high]` with 4 significant digits.
fn fs(s: &Stat) -> String {
    format!("{} [{}, {}]", sig(s.mean), sig(s.ci_low), sig(s.ci_high))
}

fn sig(x: f64) -> String {
    if !x.is_finite() {
        return format!("{x}");
    }
    if x == 0.0 {
        return "0".into();
    }
    let e = portable::log10(x.abs()).floor() as i32;
    if (-3..6).contains(&e) {
        format!("{:.*}", (3 - e).max(0) as usize, x)
    } else {
        format!("{x:.3e}")
    }
}

/// One row of a long-format table.
#[derive(Debug, Clone)]
struct Rec {
    params: Vec<String>,
    estimator: String,
    reference: Option<String>,
    metric: String,
    s: Stat,
}

/// The tables of one sweep.
#[derive(Debug, Clone, Default)]
struct SweepTables {
    params: Vec<String>,
    table: Vec<Rec>,
    paired: Vec<Rec>,
    axis_paired: Vec<Rec>,
    steps_paired: Vec<Rec>,
    runs: Option<u64>,
}

/// Which file of a sweep.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Kind {
    Table,
    Paired,
    AxisPaired,
    StepsPaired,
}

fn read_long(path: &Path, with_reference: bool) -> Result<(Vec<String>, Vec<Rec>)> {
    let mut rdr =
        csv::Reader::from_path(path).with_context(|| format!("reading {}", path.display()))?;
    let header: Vec<String> = rdr
        .headers()
        .with_context(|| format!("reading {}", path.display()))?
        .iter()
        .map(String::from)
        .collect();
    let est = header
        .iter()
        .position(|h| h == "estimator")
        .with_context(|| format!("{}: no `estimator` column", path.display()))?;
    let col = |name: &str| {
        header
            .iter()
            .position(|h| h == name)
            .with_context(|| format!("{}: no `{name}` column", path.display()))
    };
    let (metric, mean, lo, hi, n) = (
        col("metric")?,
        col("mean")?,
        col("ci_low")?,
        col("ci_high")?,
        col("n")?,
    );
    let (sd, n_nan) = (col("std").ok(), col("n_nan").ok());
    let reference = if with_reference {
        Some(col("reference")?)
    } else {
        None
    };
    let mut rows = Vec::new();
    for (i, rec) in rdr.records().enumerate() {
        let rec = rec.with_context(|| format!("{}: row {}", path.display(), i + 2))?;
        let num = |c: usize| -> Result<f64> {
            rec.get(c)
                .unwrap_or("")
                .parse::<f64>()
                .with_context(|| format!("{}: row {}: not a number", path.display(), i + 2))
        };
        let count = |c: Option<usize>, name: &str| -> Result<usize> {
            let Some(c) = c else { return Ok(0) };
            let text = rec.get(c).unwrap_or("");
            text.parse::<usize>().with_context(|| {
                format!(
                    "{}: row {}: {name} = {text:?} is not a run count",
                    path.display(),
                    i + 2
                )
            })
        };
        let n_runs = count(Some(n), "n")?;
        let n_nan_runs = count(n_nan, "n_nan")?;
        let sd_value = match sd {
            Some(c) => num(c)?,
            None => f64::NAN,
        };
        rows.push(Rec {
            params: (0..est)
                .map(|c| rec.get(c).unwrap_or("").to_string())
                .collect(),
            estimator: rec.get(est).unwrap_or("").to_string(),
            reference: reference.map(|c| rec.get(c).unwrap_or("").to_string()),
            metric: rec.get(metric).unwrap_or("").to_string(),
            s: Stat {
                mean: num(mean)?,
                ci_low: num(lo)?,
                ci_high: num(hi)?,
                n: n_runs,
                sd: sd_value,
                n_nan: n_nan_runs,
            },
        });
    }
    Ok((header[..est].to_vec(), rows))
}

fn load_sweep_tables(dir: &Path) -> Result<SweepTables> {
    let (params, table) = read_long(&dir.join("table.csv"), false)?;
    let optional = |name: &str, r: bool| -> Result<Vec<Rec>> {
        let p = dir.join(name);
        if p.exists() {
            Ok(read_long(&p, r)?.1)
        } else {
            Ok(Vec::new())
        }
    };
    let meta = dir.join("meta.json");
    let runs = match std::fs::read_to_string(&meta) {
        Err(_) => None,
        Ok(t) => {
            let v: serde_json::Value = serde_json::from_str(&t)
                .with_context(|| format!("{}: not JSON", meta.display()))?;
            match v.get("runs") {
                None => None,
                Some(r) => Some(r.as_u64().with_context(|| {
                    format!("{}: runs = {r} is not a run count", meta.display())
                })?),
            }
        }
    };
    Ok(SweepTables {
        params,
        table,
        paired: optional("paired.csv", true)?,
        axis_paired: optional("axis_paired.csv", false)?,
        steps_paired: optional("steps_paired.csv", false)?,
        runs,
    })
}

/// A sweep's tables restricted to some parameter values (a condition).
#[derive(Clone, Copy)]
struct View<'a> {
    t: &'a SweepTables,
    fixed: &'a [(String, String)],
}

impl View<'_> {
    fn matches(&self, r: &Rec, sel: &[(&str, &str)]) -> bool {
        let ok = |col: &str, val: &str| {
            self.t
                .params
                .iter()
                .position(|p| p == col)
                .is_some_and(|i| r.params[i] == val)
        };
        self.fixed.iter().all(|(c, v)| ok(c, v)) && sel.iter().all(|(c, v)| ok(c, v))
    }

    fn find(
        &self,
        kind: Kind,
        sel: &[(&str, &str)],
        est: &str,
        reference: Option<&str>,
        metric: &str,
    ) -> Result<Stat, String> {
        let rows = match kind {
            Kind::Table => &self.t.table,
            Kind::Paired => &self.t.paired,
            Kind::AxisPaired => &self.t.axis_paired,
            Kind::StepsPaired => &self.t.steps_paired,
        };
        let found = rows
            .iter()
            .find(|r| {
                r.estimator == est
                    && r.metric == metric
                    && r.reference.as_deref() == reference
                    && self.matches(r, sel)
            })
            .map(|r| r.s)
            .ok_or_else(|| {
                let mut what = format!("{metric} of {est}");
                if let Some(r) = reference {
                    what.push_str(&format!(" − {r}"));
                }
                let at: Vec<String> = self
                    .fixed
                    .iter()
                    .map(|(c, v)| format!("{c} = {v}"))
                    .chain(sel.iter().map(|(c, v)| format!("{c} = {v}")))
                    .collect();
                format!("no {kind:?} row for {what} at {}", at.join(", "))
            })?;
        // Every run must have counted: a NaN run or a short row is not data.
        if found.n_nan > 0 {
            return Err(format!(
                "{metric} of {est} is NaN in {} of {} runs ({kind:?} row)",
                found.n_nan,
                found.n + found.n_nan
            ));
        }
        if let Some(runs) = self.t.runs {
            if found.n as u64 != runs {
                return Err(format!(
                    "{metric} of {est}: n = {} but the sweep has {runs} runs ({kind:?} row)",
                    found.n
                ));
            }
        }
        if found.n == 0 {
            return Err(format!("{metric} of {est}: n = 0 ({kind:?} row)"));
        }
        Ok(found)
    }

    /// `cell(col = val) − cell(col = the previous value)`, per seed.
    fn step(&self, col: &str, val: &str, est: &str, metric: &str) -> Result<Stat, String> {
        self.find(Kind::StepsPaired, &[(col, val)], est, None, metric)
    }

    /// The value of `col` called `name` (cells found by name, not by
    /// position); an error naming the values there are if it is absent.
    fn value_named(&self, col: &str, name: &str) -> Result<String, String> {
        let values = self.values(col);
        if values.iter().any(|v| v == name) {
            Ok(name.to_string())
        } else {
            Err(format!(
                "no `{col}` value `{name}` (there are: {})",
                values.join(", ")
            ))
        }
    }

    fn stat(&self, col: &str, val: &str, est: &str, metric: &str) -> Result<Stat, String> {
        self.find(Kind::Table, &[(col, val)], est, None, metric)
    }

    /// `cell(col = val) − cell(col = first value)`, per seed.
    fn along(&self, col: &str, val: &str, est: &str, metric: &str) -> Result<Stat, String> {
        self.find(Kind::AxisPaired, &[(col, val)], est, None, metric)
    }

    /// `est − reference` per seed, at `col = val`.
    fn versus(
        &self,
        col: &str,
        val: &str,
        est: &str,
        reference: &str,
        metric: &str,
    ) -> Result<Stat, String> {
        self.find(Kind::Paired, &[(col, val)], est, Some(reference), metric)
    }

    /// Values of `col` in table order.
    fn values(&self, col: &str) -> Vec<String> {
        let Some(i) = self.t.params.iter().position(|p| p == col) else {
            return Vec::new();
        };
        let mut out: Vec<String> = Vec::new();
        for r in &self.t.table {
            if self.matches(r, &[]) && !out.contains(&r.params[i]) {
                out.push(r.params[i].clone());
            }
        }
        out
    }
}

/// The outcome of one rule on one view.
#[derive(Debug, Clone, PartialEq)]
struct Eval {
    holds: bool,
    evidence: Vec<String>,
    /// Neither confirmed nor refuted at these runs: `Some(None)` when no run
    /// count can be estimated (the observed effect goes against the claim),
    /// `Some(Some(n))` with the runs per cell an estimate says are needed.
    unresolved: Option<Option<u64>>,
}

impl Eval {
    /// The part's verdict in words, as CLAIMS.md prints it.
    fn outcome(&self) -> String {
        match (self.holds, self.unresolved) {
            (true, _) => "holds".to_string(),
            (false, None) => "does not hold".to_string(),
            (false, Some(Some(n))) => format!("underpowered (needs ≈ {n} runs per cell)"),
            (false, Some(None)) => {
                "not supported: the observed effect goes against the claim (more runs would not \
                 resolve it)"
                    .to_string()
            }
        }
    }
}

type Rule = Box<dyn Fn(&View) -> Result<Eval, String>>;

struct Part {
    id: &'static str,
    rule_text: String,
    sweep: &'static str,
    cond_sweep: Option<&'static str>,
    rule: Rule,
}

struct Claim {
    number: u32,
    statement: &'static str,
    note: &'static str,
    parts: Vec<Part>,
    /// More evidence read from the tables folder (not part of the verdict).
    extra: Option<fn(&Path) -> String>,
}

/// The column of the condition axis in every `cond_*` sweep.
pub const CONDITION_COLUMN: &str = "condition";
/// The condition label that reproduces the thesis defaults.
pub const DEFAULTS_LABEL: &str = "defaults";
/// "About x" in claim 5: at most this factor times x.
pub const ABOUT_FACTOR: f64 = 1.2;
/// "Slightly" in claim 4: a relative difference below this.
pub const SLIGHT_FRACTION: f64 = 0.05;

/// A claim's verdict.
#[derive(Debug, Clone, PartialEq)]
pub enum Verdict {
    /// Every part holds at the defaults.
    Holds,
    /// Every part holds under each of these conditions, not at the defaults.
    HoldsOnlyWhen(Vec<String>),
    /// Some parts hold at the defaults (their ids).
    HoldsInPart(Vec<String>),
    /// No part holds and no condition makes the claim hold.
    DoesNotHold,
    /// No part refuted, some not resolved at `runs` runs per cell (parts,
    /// and the runs an estimate says are needed; None: cannot say).
    NotResolved {
        /// Runs per cell of the sweeps.
        runs: Option<u64>,
        /// The unresolved parts.
        parts: Vec<String>,
        /// Estimated runs per cell needed to resolve them.
        needed: Option<u64>,
    },
    /// A table is missing or incomplete.
    NotEvaluated(String),
}

impl std::fmt::Display for Verdict {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Holds => write!(f, "holds"),
            Self::HoldsOnlyWhen(c) => write!(f, "holds only when {}", c.join("; or ")),
            Self::HoldsInPart(p) => write!(f, "holds in part (part {} only)", p.join(", ")),
            Self::DoesNotHold => write!(f, "does not hold"),
            Self::NotResolved {
                runs,
                parts,
                needed,
            } => {
                let at = runs.map_or_else(|| "these".to_string(), |r| r.to_string());
                match needed {
                    Some(n) => write!(
                        f,
                        "underpowered at {at} runs (part {}; needs ≈ {n} runs per cell)",
                        parts.join(", ")
                    ),
                    None => write!(
                        f,
                        "not supported at {at} runs (part {}: the observed effect goes against \
                         the claim, so more runs would not resolve it)",
                        parts.join(", ")
                    ),
                }
            }
            Self::NotEvaluated(why) => write!(f, "not evaluated ({why})"),
        }
    }
}

fn command_of(sweep: &str) -> String {
    format!("cargo run --release -p vdbench -- sweep scenarios/sweeps/{sweep}.toml --jobs 2")
}

/// Writes the claims report for the tables under `tables_dir` to `out_path`.
pub fn write_claims(tables_dir: &Path, out_path: &Path) -> Result<()> {
    let text = claims_markdown(tables_dir)?;
    if let Some(dir) = out_path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    }
    write_atomic(out_path, text.as_bytes())
        .with_context(|| format!("writing {}", out_path.display()))
}

/// The report as text (see the module docs).
pub fn claims_markdown(tables_dir: &Path) -> Result<String> {
    let claims = claims();
    // Each part's sweep at the tuned Q (issue 17): `cond_q_<sweep>`.
    let tuned_names: Vec<String> = claims
        .iter()
        .flat_map(|c| c.parts.iter().map(|p| tuned::tuned_sweep(p.sweep)))
        .collect();
    let mut cache: BTreeMap<&str, Result<SweepTables, String>> = BTreeMap::new();
    let load = |s: &str| load_sweep_tables(&tables_dir.join(s)).map_err(|e| format!("{e:#}"));
    for c in &claims {
        for p in &c.parts {
            for s in std::iter::once(p.sweep).chain(p.cond_sweep) {
                cache.entry(s).or_insert_with(|| load(s));
            }
        }
    }
    for s in &tuned_names {
        cache.entry(s.as_str()).or_insert_with(|| load(s));
    }
    let mut md = String::new();
    md.push_str("# Thesis claims (SPEC §8), tested\n\n");
    md.push_str(
        "Generated by `vdbench claims` (`crates/study/src/claims/`) from the sweep tables in \
         `results/tables/`; do not edit by hand. Each claim is split into parts, each with a rule \
         stated below; numbers are mean [95 % CI] over the Monte Carlo runs, differences are per \
         seed (common random numbers). Parts that fail at the thesis defaults are re-evaluated on \
         a condition sweep (`cond_*`: the same axis × one changed condition: vehicle time \
         constant, process noise Q, G_max, GNSS noise model, GNSS accuracy).\n\n",
    );
    md.push_str(
        "Verdicts: **holds** (every part at the defaults); **holds only when …** (under each listed \
         condition every part holds); **holds in part** (some parts at the defaults, no single \
         condition makes all hold); **does not hold**; **underpowered** (nothing refuted, some part \
         unresolved with its effect in the claimed direction: the runs it needs are given); \
         **not supported** (unresolved with the effect against the claim: more runs would not \
         help); **not evaluated** (a table is missing). \
         The thresholds and rules were written after the first sweep tables existed and \
         revised since (their history: `git log crates/study/src/claims/`); they are not \
         pre-registered.\n\n",
    );
    md.push_str(
        "Two process-noise choices (issue 17): the **default Q** (the cascade's and naive-ca's Q \
         of `examples/tune_q.rs`, chosen on the three thesis scenarios) gives the verdicts above; \
         the **tuned Q** (chosen by `vdbench tune` on the scenario family with \
         leave-one-scenario-out cross-validation, `results/tune/`) is judged on the tuned cells \
         of each part's `cond_q_*` sweep (same axes, runs and seeds), by the same rules, on the \
         parts alone (there is no condition sweep at the tuned Q). A part the `cond_q_*` tables \
         do not cover is named, never filled in.\n\n",
    );
    md.push_str("| claim | verdict at the default Q | verdict at the tuned Q |\n|---|---|---|\n");
    let mut sections = String::new();
    for c in &claims {
        let (verdict, mut section) = evaluate(c, &cache, tables_dir);
        let (at_tuned, line, body) = tuned::evaluate_tuned(c, &cache);
        let _ = writeln!(md, "| {} | {} | {} |", c.number, verdict, at_tuned);
        // The second verdict line right under the first, the parts at the end.
        if let Some(i) = section
            .find("**Verdict: ")
            .and_then(|i| section[i..].find("\n\n").map(|j| i + j + 2))
        {
            section.insert_str(i, &line);
        }
        section.push_str(&body);
        sections.push_str(&section);
    }
    md.push('\n');
    md.push_str(&sections);
    md.push_str("\n## Reproduce\n\n");
    let mut sweeps: Vec<&str> = cache.keys().copied().collect();
    sweeps.sort_unstable();
    md.push_str("```sh\n");
    for s in sweeps {
        let _ = writeln!(md, "{}", command_of(s));
    }
    for sc in CALIBRATIONS {
        let _ = writeln!(md, "{}", calibrate_command(sc));
    }
    md.push_str("cargo run --release -p vdbench -- claims --tables results/tables --out results/CLAIMS.md\n```\n");
    Ok(md)
}

fn runs_text(t: &SweepTables) -> String {
    t.runs
        .map_or_else(String::new, |r| format!(", {r} runs per cell"))
}

/// Each part's rule, sweep, command and its evidence at the defaults.
fn parts_text(
    c: &Claim,
    at_defaults: &[Result<Eval, String>],
    cache: &BTreeMap<&str, Result<SweepTables, String>>,
) -> String {
    let mut body = String::new();
    for (p, r) in c.parts.iter().zip(at_defaults) {
        let runs = cache[p.sweep].as_ref().map(runs_text).unwrap_or_default();
        let _ = writeln!(
            body,
            "**Part ({})** — rule: {}. Sweep `{}`{} (`{}`).",
            p.id,
            p.rule_text,
            p.sweep,
            runs,
            command_of(p.sweep)
        );
        match r {
            Ok(e) => {
                let outcome = e.outcome();
                let _ = writeln!(body, "At the defaults: **{outcome}**.\n");
                for line in &e.evidence {
                    let _ = writeln!(body, "* {line}");
                }
            }
            Err(why) => {
                let _ = writeln!(body, "Not evaluated: {why}.");
            }
        }
        body.push('\n');
    }
    body
}

/// Every part's rule under every condition label of its condition sweep:
/// the labels, `[part][label]` (None: no data) and notes on missing sweeps.
#[allow(clippy::type_complexity)]
fn condition_grid(
    c: &Claim,
    cache: &BTreeMap<&str, Result<SweepTables, String>>,
) -> (Vec<String>, Vec<Vec<Option<bool>>>, String) {
    let no_fixed: Vec<(String, String)> = Vec::new();
    let mut labels: Vec<String> = Vec::new();
    let mut grid: Vec<Vec<Option<bool>>> = Vec::new(); // [part][label]
    let mut cond_notes = String::new();
    let mut unresolved_cells: Vec<(usize, usize)> = Vec::new();
    for p in &c.parts {
        if let Some(cs) = p.cond_sweep {
            match &cache[cs] {
                Ok(t) => {
                    let all = View {
                        t,
                        fixed: &no_fixed,
                    };
                    for l in all.values(CONDITION_COLUMN) {
                        if !labels.contains(&l) {
                            labels.push(l);
                        }
                    }
                }
                Err(e) => {
                    let _ = writeln!(cond_notes, "* condition sweep `{cs}` not available: {e}");
                }
            }
        }
        grid.push(Vec::new());
    }
    for (pi, p) in c.parts.iter().enumerate() {
        for l in &labels {
            let r = p
                .cond_sweep
                .and_then(|cs| cache[cs].as_ref().ok())
                .map(|t| {
                    let fixed = vec![(CONDITION_COLUMN.to_string(), l.clone())];
                    (p.rule)(&View { t, fixed: &fixed })
                });
            grid[pi].push(match &r {
                Some(Ok(e)) => Some(e.holds),
                _ => None,
            });
            if let Some(Ok(e)) = &r {
                if !e.holds && e.unresolved.is_some() {
                    unresolved_cells.push((pi, grid[pi].len() - 1));
                }
            }
        }
    }
    if !unresolved_cells.is_empty() {
        let cells: Vec<String> = unresolved_cells
            .iter()
            .map(|&(pi, li)| format!("({}) under {}", c.parts[pi].id, labels[li]))
            .collect();
        let _ = writeln!(
            cond_notes,
            "* ✗ marks that are not resolved rather than refuted: {}",
            cells.join(", ")
        );
    }
    (labels, grid, cond_notes)
}

/// The ✓/✗ table of the parts under each condition.
fn condition_table(c: &Claim, labels: &[String], grid: &[Vec<Option<bool>>]) -> String {
    let mut s = String::new();
    let ids: Vec<String> = c.parts.iter().map(|p| format!("({})", p.id)).collect();
    let _ = writeln!(
        s,
        "Conditions (each part's rule on its `cond_*` sweep; ✓ holds, ✗ does not, – no data):\n"
    );
    let _ = writeln!(
        s,
        "| condition | {} |\n|---|{}",
        ids.join(" | "),
        "---|".repeat(ids.len())
    );
    for (li, l) in labels.iter().enumerate() {
        let marks: Vec<&str> = grid
            .iter()
            .map(|row| match row.get(li).copied().flatten() {
                Some(true) => "✓",
                Some(false) => "✗",
                None => "–",
            })
            .collect();
        let _ = writeln!(s, "| {l} | {} |", marks.join(" | "));
    }
    s.push('\n');
    s
}

/// Evaluates one claim; returns its verdict and its Markdown section.
fn evaluate(
    c: &Claim,
    cache: &BTreeMap<&str, Result<SweepTables, String>>,
    tables_dir: &Path,
) -> (Verdict, String) {
    let mut s = format!("\n## Claim {}\n\n> {}\n\n", c.number, c.statement);
    let _ = writeln!(s, "{}\n", c.note);
    let no_fixed: Vec<(String, String)> = Vec::new();
    let mut at_defaults: Vec<Result<Eval, String>> = Vec::new();
    for p in &c.parts {
        let r = match &cache[p.sweep] {
            Ok(t) => (p.rule)(&View {
                t,
                fixed: &no_fixed,
            }),
            Err(e) => Err(e.clone()),
        };
        at_defaults.push(r);
    }
    let mut body = parts_text(c, &at_defaults, cache);
    let extra = c.extra.map(|f| f(tables_dir)).unwrap_or_default();
    body.push_str(&extra);
    if let Some(why) = at_defaults.iter().find_map(|r| r.as_ref().err()) {
        let v = Verdict::NotEvaluated(why.clone());
        let _ = write!(s, "**Verdict: {v}.**\n\n{body}");
        return (v, s);
    }
    let holds: Vec<bool> = at_defaults
        .iter()
        .map(|r| r.as_ref().is_ok_and(|e| e.holds))
        .collect();
    if holds.iter().all(|&h| h) {
        let v = Verdict::Holds;
        let _ = write!(s, "**Verdict: {v}.**\n\n{body}");
        return (v, s);
    }
    // No part refuted, some unresolved: say so, with the runs needed.
    let evals: Vec<&Eval> = at_defaults.iter().filter_map(|r| r.as_ref().ok()).collect();
    if evals.iter().all(|e| e.holds || e.unresolved.is_some()) {
        let parts: Vec<String> = c
            .parts
            .iter()
            .zip(&evals)
            .filter(|(_, e)| !e.holds)
            .map(|(p, _)| p.id.to_string())
            .collect();
        let needed = evals
            .iter()
            .filter(|e| !e.holds)
            .map(|e| e.unresolved.flatten())
            .try_fold(0u64, |acc, n| n.map(|n| acc.max(n)));
        let runs = c
            .parts
            .iter()
            .find_map(|p| cache[p.sweep].as_ref().ok().and_then(|t| t.runs));
        let v = Verdict::NotResolved {
            runs,
            parts,
            needed,
        };
        let _ = write!(s, "**Verdict: {v}.**\n\n{body}");
        let (labels, grid, cond_notes) = condition_grid(c, cache);
        if !labels.is_empty() {
            s.push_str(&condition_table(c, &labels, &grid));
        }
        s.push_str(&cond_notes);
        return (v, s);
    }

    // Conditions: every part under every condition of its condition sweep.
    let (labels, grid, cond_notes) = condition_grid(c, cache);
    let rescuing: Vec<String> = labels
        .iter()
        .enumerate()
        .filter(|(_, l)| l.as_str() != DEFAULTS_LABEL)
        .filter(|(li, _)| {
            grid.iter()
                .all(|row| row.get(*li).copied().flatten() == Some(true))
        })
        .map(|(_, l)| l.clone())
        .collect();
    let held: Vec<String> = c
        .parts
        .iter()
        .zip(&holds)
        .filter(|(_, &h)| h)
        .map(|(p, _)| p.id.to_string())
        .collect();
    let v = if !rescuing.is_empty() {
        Verdict::HoldsOnlyWhen(rescuing)
    } else if !held.is_empty() {
        Verdict::HoldsInPart(held)
    } else {
        Verdict::DoesNotHold
    };
    let _ = write!(s, "**Verdict: {v}.**\n\n{body}");
    if !labels.is_empty() {
        s.push_str(&condition_table(c, &labels, &grid));
    }
    s.push_str(&cond_notes);
    (v, s)
}
