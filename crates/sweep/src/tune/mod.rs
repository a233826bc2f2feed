//! Noise-parameter tuning with cross-validation (`vdbench tune`): a
//! coordinate search on per-parameter grids, with folds over groups
//! (scenarios, drives, time blocks) and seeds, so that the reported gain is
//! measured on data the search never saw.
//!
//! # Method
//!
//! * **Data.** An [`Item`] is one run: a group (scenario file, drive or time
//!   block) and a run index (the seed, or one block). The caller's
//!   [`TuneTarget`] turns a candidate (one value per parameter) into a
//!   per-run objective value (lower is better); the score of a candidate on
//!   a set of items is the mean of its values there (NaN counts as +∞: a
//!   candidate that diverges on one run never wins).
//! * **Search** ([`coordinate_search`]): start at the defaults (which need
//!   not lie on the grid). In each pass, for each parameter in order, score
//!   every grid value with the other parameters held, and move to the best
//!   one if it is *strictly* better than the current point (ties go to the
//!   lower grid index). Stop after a pass without a move, or after
//!   `max_passes`. Deterministic; on a separable objective one pass finds
//!   the grid optimum, coupled parameters need a second pass.
//! * **Cross-validation** ([`FoldPlan`]): leave one group out, k folds over
//!   seeds, or both crossed (train on the other groups *and* the other seed
//!   folds, test on the held-out group's held-out seeds). Each item is held
//!   out exactly once, so the held-out values of all folds pool into one
//!   sample: its mean and 95 % CI at the tuned values, at the defaults, and
//!   the paired difference (same items, so run-to-run noise cancels). The
//!   values to use are then tuned on every item ([`TuneReport::final_values`]).
//! * **Cost.** Every (candidate, item) value is computed once and kept
//!   (folds share them); batches run on a local rayon pool, each value in
//!   its own slot, so the result is bit-identical for any number of jobs.
//! * **Resume** ([`store`]): the values are written atomically to
//!   `evals.json` after every batch, keyed by the caller's fingerprint of the
//!   problem; a later call with `resume` loads them instead of recomputing.
//!
//! Architecture invariant: no TOML, no terminal output, no knowledge of
//! estimators; the caller maps candidates to runs.

mod objective;
mod report;
mod search;
pub mod store;

pub use objective::{Objective, ObjectiveError};
pub use report::{ci, report_markdown, ReportHeader};
pub use search::{coordinate_search, tune, Evaluator, SearchResult};

use std::error::Error as StdError;
use std::path::PathBuf;
use vdbench_types::portable;

use crate::stats::Summary;

/// One tuned parameter.
#[derive(Debug, Clone, PartialEq)]
pub struct TuneParam {
    /// Its name in reports (the dotted path, e.g. `body_q.jerk_psd[2]`).
    pub name: String,
    /// The candidate values, in grid order.
    pub grid: Vec<f64>,
    /// The value the search starts from (the estimator's default).
    pub default: f64,
}

impl TuneParam {
    /// `steps` values from `min` to `max`, evenly spaced in log₁₀ (`log`)
    /// or linearly; the end points are exact.
    pub fn grid(min: f64, max: f64, steps: usize, log: bool) -> Vec<f64> {
        if steps <= 1 {
            return vec![min];
        }
        (0..steps)
            .map(|i| {
                if i + 1 == steps {
                    return max;
                }
                let s = i as f64 / (steps - 1) as f64;
                if log {
                    portable::powf(
                        10f64,
                        portable::log10(min) + s * (portable::log10(max) - portable::log10(min)),
                    )
                } else {
                    min + s * (max - min)
                }
            })
            .collect()
    }
}

/// One run of the data: `runs[group][run]` on the caller's side.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Item {
    /// Group index (scenario, drive or time block).
    pub group: usize,
    /// Run index within the group (seed offset, or 0 for a block).
    pub run: usize,
}

/// How the items are split into training and held-out sets.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FoldPlan {
    /// Hold out one group per fold.
    pub by_group: bool,
    /// Split the run indices into this many folds (run index mod k); 1 = no
    /// split over seeds.
    pub seed_folds: usize,
}

/// One fold: which items it holds out.
#[derive(Debug, Clone, PartialEq)]
pub struct Fold {
    /// The held-out group, when folding over groups.
    pub group: Option<usize>,
    /// The held-out seed fold (run index mod k), when folding over seeds.
    pub seed_fold: Option<usize>,
    /// Items to tune on.
    pub train: Vec<Item>,
    /// Items to score the tuned values on.
    pub test: Vec<Item>,
}

/// Why the folds cannot be formed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum FoldError {
    /// No cross-validation asked for, or nothing to fold.
    #[error("cross-validation needs at least two groups (leave-one-out) or seed_folds >= 2; got {groups} group(s), seed_folds = {seed_folds}, by_group = {by_group}")]
    TooFew {
        /// Groups in the data.
        groups: usize,
        /// Requested seed folds.
        seed_folds: usize,
        /// Folding over groups.
        by_group: bool,
    },
    /// A fold would train on nothing or test on nothing.
    #[error("fold {fold} has an empty {which} set (runs per group: {runs}); use fewer seed folds or more runs")]
    Empty {
        /// Fold label.
        fold: String,
        /// `training` or `held-out`.
        which: &'static str,
        /// Runs per group.
        runs: usize,
    },
}

impl FoldPlan {
    /// The folds over `groups` × `runs` items, in order (group-major, then
    /// seed fold).
    pub fn folds(&self, groups: usize, runs: usize) -> Result<Vec<Fold>, FoldError> {
        let k = self.seed_folds.max(1);
        if (self.by_group && groups < 2) || (!self.by_group && k < 2) || runs == 0 {
            return Err(FoldError::TooFew {
                groups,
                seed_folds: self.seed_folds,
                by_group: self.by_group,
            });
        }
        let items: Vec<Item> = (0..groups)
            .flat_map(|group| (0..runs).map(move |run| Item { group, run }))
            .collect();
        let group_choices: Vec<Option<usize>> = if self.by_group {
            (0..groups).map(Some).collect()
        } else {
            vec![None]
        };
        let seed_choices: Vec<Option<usize>> = if k >= 2 {
            (0..k).map(Some).collect()
        } else {
            vec![None]
        };
        let mut out = Vec::new();
        for &g in &group_choices {
            for &s in &seed_choices {
                let in_g = |it: &Item| g.is_none_or(|g| it.group == g);
                let in_s = |it: &Item| s.is_none_or(|s| it.run % k == s);
                let test: Vec<Item> = items
                    .iter()
                    .copied()
                    .filter(|it| in_g(it) && in_s(it))
                    .collect();
                let train: Vec<Item> = items
                    .iter()
                    .copied()
                    .filter(|it| {
                        g.is_none_or(|g| it.group != g) && s.is_none_or(|s| it.run % k != s)
                    })
                    .collect();
                let label = format!("{g:?}/{s:?}");
                for (set, which) in [(&train, "training"), (&test, "held-out")] {
                    if set.is_empty() {
                        return Err(FoldError::Empty {
                            fold: label.clone(),
                            which,
                            runs,
                        });
                    }
                }
                out.push(Fold {
                    group: g,
                    seed_fold: s,
                    train,
                    test,
                });
            }
        }
        Ok(out)
    }
}

/// Knobs of [`tune`].
#[derive(Debug, Clone, PartialEq)]
pub struct TuneOptions {
    /// Most coordinate passes per search (≥ 1).
    pub max_passes: usize,
    /// Worker threads (≥ 1); the result does not depend on it.
    pub jobs: usize,
    /// The folds.
    pub folds: FoldPlan,
    /// Directory of the resume store (`evals.json`), if any.
    pub store: Option<PathBuf>,
    /// Load the store's values (else it is overwritten).
    pub resume: bool,
    /// Text that identifies the problem (data, estimator, parameters,
    /// objective); a store written for another fingerprint is refused.
    pub fingerprint: String,
}

/// Progress of a tuning run, passed after every finished evaluation.
#[derive(Debug, Clone, PartialEq)]
pub struct TuneProgress {
    /// What is being searched: `fold 2/7 (held out: slalom)` or `all data`.
    pub stage: String,
    /// Evaluations finished in this call (computed or loaded).
    pub evals_done: usize,
    /// Evaluations planned so far (grows batch by batch).
    pub evals_planned: usize,
}

/// Results of one fold.
#[derive(Debug, Clone, PartialEq)]
pub struct FoldReport {
    /// The fold's held-out sets.
    pub fold: Fold,
    /// The values tuned on its training items.
    pub tuned: Vec<f64>,
    /// Per-run objective at the tuned values, training items.
    pub train: Summary,
    /// At the tuned values, held-out items.
    pub held_out_tuned: Summary,
    /// At the defaults, held-out items.
    pub held_out_default: Summary,
    /// Paired held-out difference tuned − default (negative = better).
    pub held_out_change: Summary,
    /// Per held-out item: (item, value at default, value at tuned).
    pub held_out_values: Vec<(Item, f64, f64)>,
}

/// Results of [`tune`].
#[derive(Debug, Clone, PartialEq)]
pub struct TuneReport {
    /// Parameter names, in order.
    pub names: Vec<String>,
    /// The defaults, in order.
    pub defaults: Vec<f64>,
    /// The per-fold results.
    pub folds: Vec<FoldReport>,
    /// Pooled held-out objective at the tuned values (each item once).
    pub held_out_tuned: Summary,
    /// Pooled held-out objective at the defaults.
    pub held_out_default: Summary,
    /// Pooled paired difference tuned − default.
    pub held_out_change: Summary,
    /// The values tuned on every item: what to use.
    pub final_values: Vec<f64>,
    /// Per-run objective at `final_values`, every item (a training score).
    pub final_train: Summary,
    /// Per-run objective at the defaults, every item.
    pub default_all: Summary,
    /// Passes of the final search.
    pub final_passes: usize,
    /// (candidate, item) values computed by this call.
    pub evals_computed: usize,
    /// Values loaded from the resume store.
    pub evals_loaded: usize,
}

/// Why a tuning run failed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum TuneError {
    /// Invalid options or parameters.
    #[error("{0}")]
    Invalid(String),
    /// The folds could not be formed.
    #[error(transparent)]
    Folds(#[from] FoldError),
    /// One evaluation failed.
    #[error("candidate {candidate}, group {group}, run {run}: {source}")]
    Eval {
        /// `name=value` pairs.
        candidate: String,
        /// Group index.
        group: usize,
        /// Run index.
        run: usize,
        /// The caller's error.
        source: Box<dyn StdError + Send + Sync>,
    },
    /// The worker pool could not be built.
    #[error("cannot start {jobs} worker threads: {reason}")]
    ThreadPool {
        /// Requested threads.
        jobs: usize,
        /// The builder's message.
        reason: String,
    },
    /// The resume store could not be used.
    #[error(transparent)]
    Store(#[from] store::StoreError),
    /// Cancelled: the values computed so far are in the store.
    #[error("interrupted after {done} evaluations (kept in the store)")]
    Interrupted {
        /// Evaluations finished.
        done: usize,
    },
}

/// What the search needs from the caller: the per-run objective of a
/// candidate. `prepare` runs once per candidate (e.g. build the estimator
/// configuration of every group), `evaluate` once per (candidate, item).
pub trait TuneTarget: Sync {
    /// Per-candidate state shared by its evaluations.
    type Prepared: Send + Sync;
    /// Turns a candidate (values in parameter order) into that state.
    fn prepare(&self, values: &[f64]) -> Result<Self::Prepared, Box<dyn StdError + Send + Sync>>;
    /// The per-run objective value (lower is better; NaN = failed run).
    fn evaluate(
        &self,
        prepared: &Self::Prepared,
        item: Item,
    ) -> Result<f64, Box<dyn StdError + Send + Sync>>;
}

#[cfg(test)]
mod tests;
