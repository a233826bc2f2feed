//! A fake runner: metrics drawn from a ChaCha stream keyed by (spec, seed), so
//! the engine and tables can be tested without the simulator.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use vdbench_sweep::engine::{Cell, Grid};
use vdbench_sweep::{Metrics, RunResult, METRIC_NAMES};

/// The fake cell spec: an offset added to every metric.
#[derive(Debug, Clone, PartialEq)]
pub struct FakeSpec {
    pub offset: f64,
    /// Busy-work per run, so that threads finish out of order.
    pub spin: u32,
}

/// A deterministic function of (spec, seed) with awkward floats, a NaN and an ∞.
pub fn fake_run(spec: &FakeSpec, seed: u64) -> Result<RunResult, std::io::Error> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    // Uneven busy-work: later tasks can overtake earlier ones on other threads.
    let mut x = 0u64;
    for i in 0..(spec.spin as u64 * (1 + seed % 3)) {
        x = x.wrapping_mul(6364136223846793005).wrapping_add(i);
    }
    std::hint::black_box(x);
    let mut make = |name: &str, scale: f64| {
        let mut v = [0.0; METRIC_NAMES.len()];
        for slot in v.iter_mut() {
            *slot = spec.offset + scale * rng.gen::<f64>();
        }
        v[8] = f64::NAN; // pseudo_vel_rmse_mps: absent for non-cascade estimators
        if seed % 4 == 3 {
            v[9] = f64::INFINITY; // a diverged NEES now and then
        }
        (name.to_string(), Metrics::from_values(v))
    };
    let a = make("cascade", 1.0);
    let b = make("ins-ekf", 0.5);
    Ok(RunResult {
        gnss_rmse_m: spec.offset + 3.0,
        per_estimator: vec![a, b],
        failures: Vec::new(),
    })
}

pub fn fake_grid(n_cells: usize, spin: u32) -> Grid<FakeSpec> {
    Grid {
        cells: (0..n_cells)
            .map(|i| Cell {
                params: vec![
                    ("gnss.rate_hz".to_string(), format!("{}", 1 << (i % 3))),
                    ("cascade.n".to_string(), format!("{}", 2 + i / 3)),
                ],
                spec: FakeSpec {
                    offset: i as f64 * 0.1,
                    spin,
                },
            })
            .collect(),
    }
}
