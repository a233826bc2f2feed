//! Engine: determinism across job counts, interrupt + resume, errors.

use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use vdbench_sweep::engine::{run_grid_with, EngineError, Grid, GridResult, Progress};
use vdbench_sweep::{build_table, TableOptions};

use crate::common::{fake_grid, fake_run, FakeSpec};

fn no_progress(_: Progress) {}

fn tables(r: &GridResult) -> (String, String, String) {
    let opts = TableOptions {
        metrics: vec![],
        reference: Some("ins-ekf".into()),
    };
    let t = build_table(r, &opts).expect("table");
    (t.to_csv(), t.paired_to_csv(), t.to_markdown())
}

/// One job, no progress, never cancelled, the results kept in `store`.
fn stored(
    grid: &Grid<FakeSpec>,
    runs: usize,
    seed0: u64,
    store: &std::path::Path,
) -> Result<GridResult, EngineError> {
    let cancel = AtomicBool::new(false);
    run_grid_with(
        grid,
        runs,
        seed0,
        1,
        Some(store),
        &cancel,
        &no_progress,
        &fake_run,
    )
}

#[test]
fn one_two_and_four_jobs_give_identical_tables() {
    let grid = fake_grid(7, 2000);
    let cancel = AtomicBool::new(false);
    let run = |jobs| {
        run_grid_with(&grid, 9, 100, jobs, None, &cancel, &no_progress, &fake_run).expect("runs")
    };
    let r1 = run(1);
    let r2 = run(2);
    let r4 = run(4);
    assert!(!r1.interrupted && r1.cells.len() == 7);
    let t1 = tables(&r1);
    assert_eq!(t1, tables(&r2));
    assert_eq!(t1, tables(&r4));
    // 7 cells × 2 estimators × 13 metrics (coverage the 13th, issue 26) + header.
    assert_eq!(t1.0.lines().count(), 7 * 2 * 13 + 1);
}

#[test]
fn common_random_numbers_seed0_plus_i() {
    // Run i of every cell sees seed seed0 + i.
    let grid = fake_grid(3, 0);
    let seen = std::sync::Mutex::new(Vec::new());
    let runner = |spec: &FakeSpec, seed: u64| {
        seen.lock()
            .expect("lock")
            .push((spec.offset.to_bits(), seed));
        fake_run(spec, seed)
    };
    let cancel = AtomicBool::new(false);
    run_grid_with(&grid, 4, 40, 2, None, &cancel, &no_progress, &runner).expect("runs");
    let mut seen = seen.into_inner().expect("lock");
    seen.sort();
    let seeds: Vec<u64> = seen.iter().map(|&(_, s)| s).collect();
    assert_eq!(seeds, [40, 41, 42, 43].repeat(3));
}

#[test]
fn interrupt_then_resume_equals_uninterrupted() {
    let grid = fake_grid(6, 0);
    let (runs, seed0) = (5, 7);
    let full = {
        let cancel = AtomicBool::new(false);
        run_grid_with(
            &grid,
            runs,
            seed0,
            2,
            None,
            &cancel,
            &no_progress,
            &fake_run,
        )
        .expect("runs")
    };

    let store = tempfile::tempdir().expect("temp dir");
    let cancel = AtomicBool::new(false);
    let k = 2;
    let stop_after_k = |p: Progress| {
        if p.cells_done >= k {
            cancel.store(true, Ordering::SeqCst);
        }
    };
    let calls = AtomicUsize::new(0);
    let counting = |s: &FakeSpec, seed: u64| {
        calls.fetch_add(1, Ordering::SeqCst);
        fake_run(s, seed)
    };
    let part = run_grid_with(
        &grid,
        runs,
        seed0,
        1,
        Some(store.path()),
        &cancel,
        &stop_after_k,
        &counting,
    )
    .expect("partial run");
    assert!(part.interrupted);
    assert_eq!(part.cells.len(), k);
    assert_eq!(
        calls.load(Ordering::SeqCst),
        k * runs,
        "no run started after cancel"
    );
    let files = std::fs::read_dir(store.path().join("cells"))
        .expect("cells dir")
        .count();
    assert_eq!(files, k);
    // The partial table says so.
    let partial_md = tables(&part).2;
    assert!(partial_md.contains("**Interrupted:** 2 of 6 cells complete."));

    // Resume with a different job count: loads k cells, computes the rest.
    calls.store(0, Ordering::SeqCst);
    let cancel = AtomicBool::new(false);
    let last = std::sync::Mutex::new(None);
    let record = |p: Progress| *last.lock().expect("lock") = Some(p);
    let resumed = run_grid_with(
        &grid,
        runs,
        seed0,
        2,
        Some(store.path()),
        &cancel,
        &record,
        &counting,
    )
    .expect("resumed run");
    assert!(!resumed.interrupted);
    assert_eq!(resumed.cells_loaded, k);
    assert_eq!(calls.load(Ordering::SeqCst), (6 - k) * runs);
    assert_eq!(
        tables(&resumed),
        tables(&full),
        "resumed table differs from uninterrupted"
    );
    let p = last
        .into_inner()
        .expect("lock")
        .expect("progress was reported");
    assert_eq!(
        (p.cells_done, p.cells_total, p.runs_done, p.runs_total),
        (6, 6, 30, 30)
    );

    // A third call loads everything and runs nothing.
    calls.store(0, Ordering::SeqCst);
    let again = run_grid_with(
        &grid,
        runs,
        seed0,
        2,
        Some(store.path()),
        &cancel,
        &no_progress,
        &counting,
    )
    .expect("loaded run");
    assert_eq!((again.cells_loaded, calls.load(Ordering::SeqCst)), (6, 0));
    assert_eq!(tables(&again), tables(&full));
}

#[test]
fn changed_spec_runs_or_seed_is_recomputed() {
    let store = tempfile::tempdir().expect("temp dir");
    let grid = fake_grid(2, 0);
    stored(&grid, 3, 1, store.path()).expect("runs");
    let mut changed = grid.clone();
    changed.cells[1].spec.offset += 1e-12;
    let r = stored(&changed, 3, 1, store.path()).expect("runs");
    assert_eq!(r.cells_loaded, 1, "only the unchanged cell is reused");
    let r = stored(&grid, 4, 1, store.path()).expect("runs");
    assert_eq!(r.cells_loaded, 0, "runs is part of the key");
    let r = stored(&grid, 3, 2, store.path()).expect("runs");
    assert_eq!(r.cells_loaded, 0, "seed0 is part of the key");
}

#[test]
fn corrupt_store_file_is_a_typed_error() {
    let store = tempfile::tempdir().expect("temp dir");
    let grid = fake_grid(1, 0);
    stored(&grid, 2, 1, store.path()).expect("runs");
    let file = std::fs::read_dir(store.path().join("cells"))
        .expect("cells dir")
        .flatten()
        .next()
        .expect("one file")
        .path();
    std::fs::write(&file, "{\"hash\": 1").expect("overwrite");
    let err = stored(&grid, 2, 1, store.path());
    assert!(
        matches!(err, Err(EngineError::StoreCorrupt { ref path, .. }) if *path == file),
        "{err:?}"
    );
}

#[test]
fn failing_run_stops_the_grid_with_its_cell_and_seed() {
    let grid = fake_grid(4, 0);
    let cancel = AtomicBool::new(false);
    let runner = |s: &FakeSpec, seed: u64| {
        if s.offset > 0.25 && seed == 12 {
            Err(std::io::Error::other("estimator diverged"))
        } else {
            fake_run(s, seed)
        }
    };
    let err = run_grid_with(&grid, 3, 10, 1, None, &cancel, &no_progress, &runner);
    match err {
        Err(EngineError::Run { cell, seed, error }) => {
            assert_eq!((cell, seed), (3, 12));
            assert_eq!(error.to_string(), "estimator diverged");
        }
        other => panic!("expected a run error, got {other:?}"),
    }
}

#[test]
fn bad_arguments_are_typed_errors() {
    let grid = fake_grid(1, 0);
    let cancel = AtomicBool::new(false);
    let r = run_grid_with(&grid, 3, 1, 0, None, &cancel, &no_progress, &fake_run);
    assert!(matches!(r, Err(EngineError::ZeroJobs)));
    let r = run_grid_with(&grid, 0, 1, 1, None, &cancel, &no_progress, &fake_run);
    assert!(matches!(r, Err(EngineError::ZeroRuns)));
    let r = run_grid_with(
        &grid,
        3,
        u64::MAX - 1,
        1,
        None,
        &cancel,
        &no_progress,
        &fake_run,
    );
    assert!(matches!(r, Err(EngineError::SeedOverflow { runs: 3, .. })));
}

#[test]
fn cancel_before_start_runs_nothing() {
    let grid = fake_grid(3, 0);
    let cancel = AtomicBool::new(true);
    let r =
        run_grid_with(&grid, 3, 1, 2, None, &cancel, &no_progress, &fake_run).expect("no error");
    assert!(r.interrupted && r.cells.is_empty());
}
