use super::*;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use vdbench_types::portable;

/// A quadratic bowl in log₁₀ space per parameter, with a per-group optimum
/// and a small per-run offset: value = Σ (log₁₀ xₚ − log₁₀ optₚ(group))² + run/100.
struct Bowl {
    optima: Vec<Vec<f64>>, // [group][param]
    prepared: AtomicUsize,
    evaluated: AtomicUsize,
    fail_at: Option<f64>,
}

impl TuneTarget for Bowl {
    type Prepared = Vec<f64>;
    fn prepare(&self, v: &[f64]) -> Result<Vec<f64>, Box<dyn std::error::Error + Send + Sync>> {
        self.prepared.fetch_add(1, Ordering::SeqCst);
        if self.fail_at == Some(v[0]) {
            return Err("refused".into());
        }
        Ok(v.to_vec())
    }
    fn evaluate(
        &self,
        p: &Vec<f64>,
        it: Item,
    ) -> Result<f64, Box<dyn std::error::Error + Send + Sync>> {
        self.evaluated.fetch_add(1, Ordering::SeqCst);
        let o = &self.optima[it.group];
        Ok(p.iter()
            .zip(o)
            .map(|(x, opt)| portable::sq(portable::log10(*x) - portable::log10(*opt)))
            .sum::<f64>()
            + it.run as f64 / 100.0)
    }
}

fn bowl(optima: Vec<Vec<f64>>) -> Bowl {
    Bowl {
        optima,
        prepared: AtomicUsize::new(0),
        evaluated: AtomicUsize::new(0),
        fail_at: None,
    }
}

fn params() -> Vec<TuneParam> {
    vec![
        TuneParam {
            name: "a".into(),
            grid: TuneParam::grid(1e-3, 1e3, 7, true),
            default: 1.0,
        },
        TuneParam {
            name: "b".into(),
            grid: TuneParam::grid(1e-3, 1e3, 7, true),
            default: 5.0,
        },
    ]
}

fn options(jobs: usize, plan: FoldPlan) -> TuneOptions {
    TuneOptions {
        max_passes: 3,
        jobs,
        folds: plan,
        store: None,
        resume: false,
        fingerprint: "test".into(),
    }
}

const LOGO: FoldPlan = FoldPlan {
    by_group: true,
    seed_folds: 1,
};

#[test]
fn grids_are_exact_at_the_ends_and_log_spaced() {
    let g = TuneParam::grid(1e-3, 1e3, 7, true);
    assert_eq!(g[0], 1e-3);
    assert_eq!(g[6], 1e3);
    for (v, want) in g.iter().zip([1e-3, 1e-2, 1e-1, 1.0, 10.0, 100.0, 1e3]) {
        assert!((v / want - 1.0).abs() < 1e-12, "{v} vs {want}");
    }
    assert_eq!(
        TuneParam::grid(0.0, 1.0, 5, false),
        vec![0.0, 0.25, 0.5, 0.75, 1.0]
    );
}

#[test]
fn folds_hold_each_item_out_once() {
    let crossed = FoldPlan {
        by_group: true,
        seed_folds: 2,
    };
    let f = crossed.folds(3, 4).unwrap();
    assert_eq!(f.len(), 6);
    // Group 0, seed fold 1: test = runs 1, 3 of group 0; train = groups 1, 2, runs 0, 2.
    let f01 = &f[1];
    assert_eq!((f01.group, f01.seed_fold), (Some(0), Some(1)));
    assert_eq!(
        f01.test,
        vec![Item { group: 0, run: 1 }, Item { group: 0, run: 3 }]
    );
    assert_eq!(f01.train.len(), 4);
    assert!(f01.train.iter().all(|it| it.group != 0 && it.run % 2 == 0));
    let mut all: Vec<Item> = f.iter().flat_map(|x| x.test.clone()).collect();
    all.sort_by_key(|it| (it.group, it.run));
    all.dedup();
    assert_eq!(all.len(), 12);
    assert!(matches!(LOGO.folds(1, 5), Err(FoldError::TooFew { .. })));
    let e = FoldPlan {
        by_group: false,
        seed_folds: 3,
    }
    .folds(2, 2)
    .unwrap_err();
    assert!(e.to_string().contains("empty held-out set"), "{e}");
}

#[test]
fn separable_bowl_is_found_in_one_pass_and_folds_report_the_held_out_move() {
    // Groups 0 and 1 have their optimum at (10, 0.1); group 2 at (100, 0.1).
    let t = bowl(vec![vec![10.0, 0.1], vec![10.0, 0.1], vec![100.0, 0.1]]);
    let cancel = AtomicBool::new(false);
    let r = tune(
        &t,
        &params(),
        &["g0".into(), "g1".into(), "g2".into()],
        2,
        &options(2, LOGO),
        &cancel,
        &|_| {},
    )
    .unwrap();
    // All data: a = argmin over the grid of 2·(log a − 1)² + (log a − 2)²,
    // minimum at log a = 4/3 → grid 10; b = 0.1. Separable: the second
    // pass moves nothing.
    assert_eq!(r.final_values, vec![10.0, 0.1]);
    assert_eq!(r.final_passes, 2);
    // Fold holding out g2: trained on g0, g1 → (10, 0.1); held-out value
    // per run: (1 − 2)² + run/100 → 1.00, 1.01; at the defaults (1, 5):
    // (0 − 2)² + (log 5 + 1)² + run/100.
    let f2 = &r.folds[2];
    assert_eq!(f2.tuned, vec![10.0, 0.1]);
    assert!((f2.held_out_tuned.mean - 1.005).abs() < 1e-12);
    let d = 4.0 + portable::sq(portable::log10(5f64) + 1.0) + 0.005;
    assert!((f2.held_out_default.mean - d).abs() < 1e-12);
    assert!((f2.held_out_change.mean - (1.005 - d)).abs() < 1e-12);
    // Fold holding out g0: trained on g1 and g2, a = 10 and 100 tie in
    // exact arithmetic (1 + 0 vs 0 + 1; rounding of the grid decides).
    let a0 = r.folds[0].tuned[0];
    assert!(
        [10.0, 100.0].iter().any(|g| (a0 / g - 1.0).abs() < 1e-12),
        "{a0}"
    );
    assert_eq!(r.held_out_tuned.n, 6);
    // Every (candidate, item) value was computed once.
    assert_eq!(t.evaluated.load(Ordering::SeqCst), r.evals_computed);
}

#[test]
fn same_report_for_any_job_count_and_after_resume() {
    let dir = tempfile::tempdir().unwrap();
    let plan = FoldPlan {
        by_group: true,
        seed_folds: 2,
    };
    let groups: Vec<String> = vec!["x".into(), "y".into()];
    let cancel = AtomicBool::new(false);
    let t1 = bowl(vec![vec![3.0, 0.02], vec![40.0, 0.5]]);
    let one = tune(
        &t1,
        &params(),
        &groups,
        4,
        &options(1, plan),
        &cancel,
        &|_| {},
    )
    .unwrap();
    let mut o = options(3, plan);
    o.store = Some(dir.path().to_path_buf());
    let t3 = bowl(vec![vec![3.0, 0.02], vec![40.0, 0.5]]);
    let three = tune(&t3, &params(), &groups, 4, &o, &cancel, &|_| {}).unwrap();
    assert_eq!(one.folds, three.folds);
    assert_eq!(one.final_values, three.final_values);
    o.resume = true;
    let t4 = bowl(vec![vec![3.0, 0.02], vec![40.0, 0.5]]);
    let again = tune(&t4, &params(), &groups, 4, &o, &cancel, &|_| {}).unwrap();
    assert_eq!(again.folds, one.folds);
    assert_eq!(again.evals_computed, 0);
    assert_eq!(again.evals_loaded, three.evals_computed);
    assert_eq!(t4.evaluated.load(Ordering::SeqCst), 0);
    o.fingerprint = "other".into();
    assert!(matches!(
        tune(&t4, &params(), &groups, 4, &o, &cancel, &|_| {}),
        Err(TuneError::Store(_))
    ));
}

#[test]
fn cancellation_and_failures_are_reported() {
    let cancel = AtomicBool::new(true);
    let t = bowl(vec![vec![1.0, 1.0], vec![1.0, 1.0]]);
    let g: Vec<String> = vec!["x".into(), "y".into()];
    let e = tune(&t, &params(), &g, 1, &options(1, LOGO), &cancel, &|_| {}).unwrap_err();
    assert!(matches!(e, TuneError::Interrupted { done: 0 }), "{e}");
    let mut t = bowl(vec![vec![1.0, 1.0], vec![1.0, 1.0]]);
    t.fail_at = Some(1e-3);
    let cancel = AtomicBool::new(false);
    let e = tune(&t, &params(), &g, 1, &options(1, LOGO), &cancel, &|_| {}).unwrap_err();
    assert!(
        e.to_string().contains("a=1e-3, b=5e0") && e.to_string().contains("refused"),
        "{e}"
    );
    let mut p = params();
    p[0].grid.clear();
    let e = tune(&t, &p, &g, 1, &options(1, LOGO), &cancel, &|_| {}).unwrap_err();
    assert!(e.to_string().contains("parameter a"), "{e}");
}
