//! `vdbench tune`'s parameters as edits of a scenario document (issue 17;
//! moved here from the binary in issue 24): a `--param` names dotted paths
//! under `[estimators.NAME]` with a grid, a candidate is the document with
//! those paths set (the `--set` machinery, [`apply_override`]) and loaded
//! as any scenario file is, and the tuned values go back out as a TOML
//! fragment. This is the file layer's part of tuning; the search and its
//! report are `vdbench_sweep::tune`'s and `vdbench_study::tune`'s.

use std::fmt::Write as _;

use anyhow::Result;
use toml_edit::{DocumentMut, Value};
use vdbench_estimator::EstimatorConfig;
use vdbench_sweep::tune::{ci, TuneParam, TuneReport};
use vdbench_types::UsageError;

use crate::{apply_override, get_value, load_scenario_doc, parse_override, SourceDoc};

/// One `--param`: its paths, grid and start.
#[derive(Debug, Clone, PartialEq)]
pub struct ParamSpec {
    /// Full dotted paths (`estimators.NAME.` prefixed), sharing one value.
    pub paths: Vec<String>,
    /// The grid.
    pub grid: Vec<f64>,
    /// `@START`, if given.
    pub start: Option<f64>,
}

/// The paths of `PATHS` (comma-separated), `estimators.NAME.` prefixed
/// where they are not already; refuses a path outside `[estimators.NAME]`.
fn param_paths(
    paths: &str,
    name: &str,
    bad: &dyn Fn(&str) -> UsageError,
) -> Result<Vec<String>, UsageError> {
    let prefix = format!("estimators.{name}.");
    let paths: Vec<String> = paths
        .split(',')
        .map(str::trim)
        .map(|p| {
            if p.starts_with("estimators.") {
                p.to_string()
            } else {
                format!("{prefix}{p}")
            }
        })
        .collect();
    if let Some(p) = paths
        .iter()
        .find(|p| !p.starts_with(&prefix) || p.len() == prefix.len())
    {
        return Err(bad(&format!(
            "`{p}` is not a path under [estimators.{name}]"
        )));
    }
    Ok(paths)
}

/// Parses `PATHS=SCALE:MIN..MAX:STEPS[@START]` for estimator `name`.
pub fn parse_param(text: &str, name: &str) -> Result<ParamSpec, UsageError> {
    let bad = |why: &str| {
        UsageError(format!(
            "--param `{text}`: {why} (form: PATHS=SCALE:MIN..MAX:STEPS[@START], e.g. body_q.jerk_psd[2]=log:1e-8..1e2:11)"
        ))
    };
    let (paths, spec) = text.split_once('=').ok_or_else(|| bad("no `=`"))?;
    let paths = param_paths(paths, name, &bad)?;
    let (spec, start) = match spec.split_once('@') {
        Some((s, st)) => {
            let v: f64 = st
                .trim()
                .parse()
                .map_err(|_| bad("START is not a number"))?;
            (s, Some(v))
        }
        None => (spec, None),
    };
    let parts: Vec<&str> = spec.split(':').map(str::trim).collect();
    let [scale, range, steps] = parts[..] else {
        return Err(bad("expected SCALE:MIN..MAX:STEPS"));
    };
    let log = match scale {
        "log" => true,
        "lin" => false,
        _ => return Err(bad("SCALE must be log or lin")),
    };
    let (lo, hi) = range
        .split_once("..")
        .ok_or_else(|| bad("expected MIN..MAX"))?;
    let lo: f64 = lo.trim().parse().map_err(|_| bad("MIN is not a number"))?;
    let hi: f64 = hi.trim().parse().map_err(|_| bad("MAX is not a number"))?;
    let steps: usize = steps
        .parse()
        .map_err(|_| bad("STEPS is not a whole number"))?;
    if !(lo.is_finite() && hi.is_finite() && lo < hi) {
        return Err(bad("need finite MIN < MAX"));
    }
    if log && lo <= 0.0 {
        return Err(bad("a log grid needs MIN > 0"));
    }
    if !(2..=1000).contains(&steps) {
        return Err(bad("STEPS must be in [2, 1000]"));
    }
    if start.is_some_and(|s| !s.is_finite()) {
        return Err(bad("START must be finite"));
    }
    Ok(ParamSpec {
        paths,
        grid: TuneParam::grid(lo, hi, steps, log),
        start,
    })
}

/// A group's scenario document: every candidate starts from it.
#[derive(Debug, Clone)]
pub struct GroupDoc {
    /// The edited document (scenarios), or the estimator base config (replay).
    pub doc: DocumentMut,
    /// Label of `doc` in error messages.
    pub label: String,
}

impl GroupDoc {
    /// `src` with the `--set` edits; labelled `FILE (with EDITS)`, or just
    /// `FILE` without edits unless `always_with` (the replay base's label).
    pub fn edited(src: &SourceDoc, set: &[String], always_with: bool) -> Result<Self> {
        let mut doc = src.to_mut();
        for a in set {
            let (k, v) = parse_override(a)?;
            apply_override(&mut doc, &k, v)?;
        }
        let label = if set.is_empty() && !always_with {
            src.file().to_string()
        } else {
            format!("{} (with {})", src.file(), set.join(", "))
        };
        Ok(Self { doc, label })
    }
}

/// A candidate's estimator configuration for a group's document.
pub fn configure(
    doc: &DocumentMut,
    label: &str,
    specs: &[ParamSpec],
    values: &[f64],
    estimator: &str,
) -> Result<EstimatorConfig> {
    let mut doc = doc.clone();
    let mut shown = Vec::new();
    for (s, v) in specs.iter().zip(values) {
        for p in &s.paths {
            apply_override(&mut doc, p, Value::from(*v))?;
            shown.push(format!("{p} = {v:e}"));
        }
    }
    let sc = load_scenario_doc(&doc, &format!("{label} (with {})", shown.join(", ")))?;
    sc.estimator_params
        .config(estimator)
        .ok_or_else(|| UsageError(format!("unknown estimator `{estimator}`")).into())
}

/// The start value of `spec` in `doc`: `@START`, else the document's value
/// at its first path (all paths must agree).
fn start_value(spec: &ParamSpec, doc: &DocumentMut, label: &str) -> Result<f64, UsageError> {
    if let Some(s) = spec.start {
        return Ok(s);
    }
    let mut found = None;
    for p in &spec.paths {
        let v = get_value(doc, p)
            .and_then(|v| v.as_float().or_else(|| v.as_integer().map(|i| i as f64)));
        let Some(v) = v else {
            let parent = p.rsplit_once('[').map_or(p.as_str(), |(a, _)| a);
            return Err(UsageError(format!(
                "{label}: `{p}` has no value to start from; give @START in --param, or set it (an indexed \
                 path needs its whole array: --set {parent}=[…]; the crate defaults are in \
                 crates/estimator/README.md)"
            )));
        };
        if found.is_some_and(|f: f64| f != v) {
            return Err(UsageError(format!(
                "{label}: the paths of one --param start from different values ({p} = {v}); give @START"
            )));
        }
        found = Some(v);
    }
    found.ok_or_else(|| UsageError("a --param without paths".into()))
}

/// The search's parameters: each `--param` named by its paths under
/// `[estimators.NAME]`, starting from its value in `group`.
pub fn tune_params(
    specs: &[ParamSpec],
    estimator: &str,
    group: &GroupDoc,
) -> Result<Vec<TuneParam>, UsageError> {
    let prefix = format!("estimators.{estimator}.");
    specs
        .iter()
        .map(|s| {
            Ok(TuneParam {
                name: s
                    .paths
                    .iter()
                    .map(|p| p.trim_start_matches(&prefix))
                    .collect::<Vec<_>>()
                    .join(","),
                grid: s.grid.clone(),
                default: start_value(s, &group.doc, &group.label)?,
            })
        })
        .collect()
}

/// What the fragment's header says of the search.
#[derive(Debug, Clone, Copy)]
pub struct FragmentHead<'a> {
    /// The tuned estimator.
    pub estimator: &'a str,
    /// `--objective` as given.
    pub objective: &'a str,
    /// `--folds` as given.
    pub folds: &'a str,
    /// Runs per group.
    pub runs: usize,
    /// Seed of run 0.
    pub seed: u64,
}

/// The TOML fragment of the values tuned on all data: every tuned path's
/// table key under `[estimators.NAME]`, whole arrays where a path indexes one.
pub fn toml_fragment(
    head: &FragmentHead<'_>,
    group: &GroupDoc,
    specs: &[ParamSpec],
    r: &TuneReport,
) -> Result<String> {
    let mut doc = group.doc.clone();
    for (s, v) in specs.iter().zip(&r.final_values) {
        for p in &s.paths {
            apply_override(&mut doc, p, Value::from(*v))?;
        }
    }
    let prefix = format!("estimators.{}.", head.estimator);
    let mut keys: Vec<String> = Vec::new();
    for s in specs {
        for p in &s.paths {
            let key = p
                .rsplit_once('[')
                .map_or(p.as_str(), |(a, _)| a)
                .to_string();
            if !keys.contains(&key) {
                keys.push(key);
            }
        }
    }
    let mut out = format!(
        "# vdbench tune --estimator {} --objective '{}' --folds {} ({} groups x {} runs, seeds from {}):\n\
         # held-out change {} of defaults {}\n[estimators.{}]\n",
        head.estimator,
        head.objective,
        head.folds,
        r.folds.iter().filter_map(|f| f.fold.group).max().map_or(1, |g| g + 1),
        head.runs,
        head.seed,
        ci(&r.held_out_change),
        ci(&r.held_out_default),
        head.estimator
    );
    for k in keys {
        let v = get_value(&doc, &k)
            .ok_or_else(|| anyhow::anyhow!("internal: `{k}` vanished from the document"))?;
        let mut v = v.clone();
        v.decor_mut().clear();
        let _ = writeln!(out, "{} = {}", k.trim_start_matches(&prefix), v);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn params_parse_with_prefix_ties_and_start() {
        let p = parse_param(
            "body_q.jerk_psd[0],body_q.jerk_psd[1]=log:1e-4..1:5@0.003",
            "cascade",
        )
        .unwrap();
        assert_eq!(
            p.paths,
            vec![
                "estimators.cascade.body_q.jerk_psd[0]",
                "estimators.cascade.body_q.jerk_psd[1]"
            ]
        );
        assert_eq!(p.grid.len(), 5);
        assert_eq!((p.grid[0], p.grid[4]), (1e-4, 1.0));
        assert!((p.grid[2] / 1e-2 - 1.0).abs() < 1e-12);
        assert_eq!(p.start, Some(0.003));
        let p = parse_param("estimators.cascade.beta=lin:1..2:3", "cascade").unwrap();
        assert_eq!(p.grid, vec![1.0, 1.5, 2.0]);
        for (bad, why) in [
            ("beta", "no `=`"),
            (
                "estimators.ins-ekf.x=lin:1..2:3",
                "not a path under [estimators.cascade]",
            ),
            ("beta=cube:1..2:3", "SCALE must be log or lin"),
            ("beta=log:0..2:3", "MIN > 0"),
            ("beta=lin:2..1:3", "MIN < MAX"),
            ("beta=lin:1..2:1", "STEPS must be in [2, 1000]"),
            ("beta=lin:1..2:3@x", "START is not a number"),
        ] {
            let e = parse_param(bad, "cascade").unwrap_err();
            assert!(e.0.contains(why), "{bad}: {e}");
        }
    }
}
