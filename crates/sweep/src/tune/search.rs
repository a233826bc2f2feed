//! The coordinate search and the cross-validated tuning run (method in the
//! [module docs](super)).

use std::collections::HashMap;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use rayon::prelude::*;

use super::store::{self, EvalKey};
use super::{
    FoldReport, Item, TuneError, TuneOptions, TuneParam, TuneProgress, TuneReport, TuneTarget,
};
use crate::stats::{paired_difference, Summary};

/// The results of one candidate's batch: `None` = skipped after cancellation.
type CandidateResults = (Vec<u64>, Vec<(Item, Result<Option<f64>, TuneError>)>);

fn key(values: &[f64]) -> Vec<u64> {
    values.iter().map(|v| v.to_bits()).collect()
}

/// Computes and keeps every (candidate, item) value; see the module docs.
pub struct Evaluator<'a, T: TuneTarget> {
    target: &'a T,
    names: Vec<String>,
    memo: HashMap<EvalKey, f64>,
    pool: rayon::ThreadPool,
    store: Option<(std::path::PathBuf, String)>,
    cancel: &'a AtomicBool,
    progress: &'a (dyn Fn(TuneProgress) + Sync),
    stage: String,
    done: usize,
    planned: usize,
    computed: usize,
    loaded: usize,
}

impl<'a, T: TuneTarget> Evaluator<'a, T> {
    /// An evaluator for `target` with parameters `names` (for messages).
    pub fn new(
        target: &'a T,
        names: Vec<String>,
        options: &TuneOptions,
        cancel: &'a AtomicBool,
        progress: &'a (dyn Fn(TuneProgress) + Sync),
    ) -> Result<Self, TuneError> {
        if options.jobs == 0 {
            return Err(TuneError::Invalid(
                "jobs = 0: at least one worker thread is needed".into(),
            ));
        }
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(options.jobs)
            .build()
            .map_err(|e| TuneError::ThreadPool {
                jobs: options.jobs,
                reason: e.to_string(),
            })?;
        let memo = match (&options.store, options.resume) {
            (Some(dir), true) => store::load(dir, &options.fingerprint)?,
            _ => HashMap::new(),
        };
        let loaded = memo.len();
        Ok(Self {
            target,
            names,
            memo,
            pool,
            store: options
                .store
                .clone()
                .map(|d| (d, options.fingerprint.clone())),
            cancel,
            progress,
            stage: String::new(),
            done: 0,
            planned: 0,
            computed: 0,
            loaded,
        })
    }

    fn label(&self, values: &[f64]) -> String {
        self.names
            .iter()
            .zip(values)
            .map(|(n, v)| format!("{n}={v:e}"))
            .collect::<Vec<_>>()
            .join(", ")
    }

    /// The value of every candidate on every item, `out[c][i]`.
    pub fn values(
        &mut self,
        candidates: &[Vec<f64>],
        items: &[Item],
    ) -> Result<Vec<Vec<f64>>, TuneError> {
        // The missing pairs, grouped by candidate, in a fixed order.
        let mut missing: Vec<(usize, Vec<Item>)> = Vec::new();
        for (ci, c) in candidates.iter().enumerate() {
            let k = key(c);
            let todo: Vec<Item> = items
                .iter()
                .copied()
                .filter(|it| !self.memo.contains_key(&(k.clone(), *it)))
                .collect();
            if !todo.is_empty() && !missing.iter().any(|(cj, _)| key(&candidates[*cj]) == k) {
                missing.push((ci, todo));
            }
        }
        let total: usize = missing.iter().map(|(_, t)| t.len()).sum();
        self.planned += total;
        let done0 = self.done;
        let counter = AtomicUsize::new(0);
        let (target, cancel, progress) = (self.target, self.cancel, self.progress);
        let (stage, planned) = (self.stage.clone(), self.planned);
        let results: Vec<CandidateResults> = self.pool.install(|| {
            missing
                .par_iter()
                .map(|(ci, todo)| {
                    let c = &candidates[*ci];
                    let prepared = match target.prepare(c) {
                        Ok(p) => p,
                        Err(source) => {
                            let e = TuneError::Eval {
                                candidate: self.label(c),
                                group: todo[0].group,
                                run: todo[0].run,
                                source,
                            };
                            return (key(c), vec![(todo[0], Err(e))]);
                        }
                    };
                    let vals = todo
                        .par_iter()
                        .map(|&it| {
                            if cancel.load(Ordering::SeqCst) {
                                return (it, Ok(None));
                            }
                            let r = target.evaluate(&prepared, it).map(Some).map_err(|source| {
                                TuneError::Eval {
                                    candidate: self.label(c),
                                    group: it.group,
                                    run: it.run,
                                    source,
                                }
                            });
                            let n = counter.fetch_add(1, Ordering::SeqCst) + 1;
                            progress(TuneProgress {
                                stage: stage.clone(),
                                evals_done: done0 + n,
                                evals_planned: planned,
                            });
                            (it, r)
                        })
                        .collect();
                    (key(c), vals)
                })
                .collect()
        });
        let mut first_error = None;
        let mut interrupted = false;
        for (k, vals) in results {
            for (it, r) in vals {
                match r {
                    Ok(Some(v)) => {
                        self.memo.insert((k.clone(), it), v);
                        self.computed += 1;
                        self.done += 1;
                    }
                    Ok(None) => interrupted = true,
                    Err(e) => {
                        first_error.get_or_insert(e);
                    }
                }
            }
        }
        if total > 0 {
            if let Some((dir, fp)) = &self.store {
                store::save(dir, fp, &self.memo)?;
            }
        }
        if let Some(e) = first_error {
            return Err(e);
        }
        if interrupted {
            return Err(TuneError::Interrupted { done: self.done });
        }
        Ok(candidates
            .iter()
            .map(|c| {
                let k = key(c);
                items
                    .iter()
                    .map(|it| self.memo[&(k.clone(), *it)])
                    .collect()
            })
            .collect())
    }

    /// Mean value of `candidate` on `items`; +∞ if any value is NaN or ∞.
    fn score(&mut self, candidate: &[f64], items: &[Item]) -> Result<f64, TuneError> {
        let v = self.values(&[candidate.to_vec()], items)?;
        Ok(mean_or_inf(&v[0]))
    }
}

fn mean_or_inf(values: &[f64]) -> f64 {
    if values.iter().any(|v| !v.is_finite()) {
        return f64::INFINITY;
    }
    values.iter().sum::<f64>() / values.len() as f64
}

/// Where a coordinate search ended.
#[derive(Debug, Clone, PartialEq)]
pub struct SearchResult {
    /// The chosen values, in parameter order.
    pub values: Vec<f64>,
    /// Their score (mean objective on the search's items).
    pub score: f64,
    /// Passes made (the last one moved nothing unless `max_passes` stopped it).
    pub passes: usize,
}

/// The coordinate search of the module docs on `items`, from the defaults.
pub fn coordinate_search<T: TuneTarget>(
    ev: &mut Evaluator<'_, T>,
    params: &[TuneParam],
    items: &[Item],
    max_passes: usize,
) -> Result<SearchResult, TuneError> {
    let mut cur: Vec<f64> = params.iter().map(|p| p.default).collect();
    let mut best = ev.score(&cur, items)?;
    let mut passes = 0;
    for _ in 0..max_passes.max(1) {
        passes += 1;
        let mut moved = false;
        for (pi, p) in params.iter().enumerate() {
            let line: Vec<Vec<f64>> = p
                .grid
                .iter()
                .map(|&g| {
                    let mut c = cur.clone();
                    c[pi] = g;
                    c
                })
                .collect();
            let vals = ev.values(&line, items)?;
            let scores: Vec<f64> = vals.iter().map(|v| mean_or_inf(v)).collect();
            // Lowest score, ties to the lower grid index.
            let (j, s) =
                scores
                    .iter()
                    .copied()
                    .enumerate()
                    .fold(
                        (0, f64::INFINITY),
                        |(bj, bs), (j, s)| if s < bs { (j, s) } else { (bj, bs) },
                    );
            if s < best {
                best = s;
                if cur[pi] != p.grid[j] {
                    moved = true;
                }
                cur[pi] = p.grid[j];
            }
        }
        if !moved {
            break;
        }
    }
    Ok(SearchResult {
        values: cur,
        score: best,
        passes,
    })
}

fn check(params: &[TuneParam], options: &TuneOptions) -> Result<(), TuneError> {
    if params.is_empty() {
        return Err(TuneError::Invalid("no parameter to tune".into()));
    }
    if options.max_passes == 0 {
        return Err(TuneError::Invalid(
            "max_passes = 0: at least one pass is needed".into(),
        ));
    }
    for p in params {
        if p.grid.is_empty() || p.grid.iter().any(|v| !v.is_finite()) || !p.default.is_finite() {
            return Err(TuneError::Invalid(format!(
                "parameter {}: the grid must be non-empty and every value and the default finite",
                p.name
            )));
        }
    }
    Ok(())
}

/// Cross-validated tuning of `params` on `groups` × `runs` items: one
/// search per fold, scored on its held-out items, then one on every item.
#[allow(clippy::too_many_arguments)] // each documented; a struct would only rename them
pub fn tune<T: TuneTarget>(
    target: &T,
    params: &[TuneParam],
    group_names: &[String],
    runs: usize,
    options: &TuneOptions,
    cancel: &AtomicBool,
    progress: &(dyn Fn(TuneProgress) + Sync),
) -> Result<TuneReport, TuneError> {
    check(params, options)?;
    let folds = options.folds.folds(group_names.len(), runs)?;
    let names: Vec<String> = params.iter().map(|p| p.name.clone()).collect();
    let defaults: Vec<f64> = params.iter().map(|p| p.default).collect();
    let mut ev = Evaluator::new(target, names.clone(), options, cancel, progress)?;
    let mut reports = Vec::with_capacity(folds.len());
    let n_folds = folds.len();
    for (fi, fold) in folds.into_iter().enumerate() {
        let held = match (fold.group, fold.seed_fold) {
            (Some(g), Some(s)) => format!("{}, seed fold {s}", group_names[g]),
            (Some(g), None) => group_names[g].clone(),
            (None, Some(s)) => format!("seed fold {s}"),
            (None, None) => String::new(),
        };
        ev.stage = format!("fold {}/{n_folds} (held out: {held})", fi + 1);
        let found = coordinate_search(&mut ev, params, &fold.train, options.max_passes)?;
        let train = ev
            .values(std::slice::from_ref(&found.values), &fold.train)?
            .remove(0);
        let mut test = ev.values(&[found.values.clone(), defaults.clone()], &fold.test)?;
        let (dflt, tuned) = (test.remove(1), test.remove(0));
        let change =
            paired_difference(&tuned, &dflt).map_err(|e| TuneError::Invalid(e.to_string()))?;
        reports.push(FoldReport {
            tuned: found.values,
            train: Summary::from_slice(&train),
            held_out_tuned: Summary::from_slice(&tuned),
            held_out_default: Summary::from_slice(&dflt),
            held_out_change: change,
            held_out_values: fold
                .test
                .iter()
                .zip(dflt.iter().zip(&tuned))
                .map(|(it, (d, t))| (*it, *d, *t))
                .collect(),
            fold,
        });
    }
    // Pooled held-out sample, in item order (each item is held out once).
    let mut pooled: Vec<(Item, f64, f64)> = reports
        .iter()
        .flat_map(|r| r.held_out_values.iter().copied())
        .collect();
    pooled.sort_by_key(|(it, _, _)| (it.group, it.run));
    let pd: Vec<f64> = pooled.iter().map(|p| p.1).collect();
    let pt: Vec<f64> = pooled.iter().map(|p| p.2).collect();
    let all: Vec<Item> = pooled.iter().map(|p| p.0).collect();
    ev.stage = "all data".into();
    let found = coordinate_search(&mut ev, params, &all, options.max_passes)?;
    let mut both = ev.values(&[found.values.clone(), defaults.clone()], &all)?;
    let (dflt_all, final_all) = (both.remove(1), both.remove(0));
    Ok(TuneReport {
        names,
        defaults,
        folds: reports,
        held_out_tuned: Summary::from_slice(&pt),
        held_out_default: Summary::from_slice(&pd),
        held_out_change: paired_difference(&pt, &pd)
            .map_err(|e| TuneError::Invalid(e.to_string()))?,
        final_values: found.values,
        final_train: Summary::from_slice(&final_all),
        default_all: Summary::from_slice(&dflt_all),
        final_passes: found.passes,
        evals_computed: ev.computed,
        evals_loaded: ev.loaded,
    })
}
