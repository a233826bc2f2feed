//! The 95 % Student-t CI covers the true mean 95 % of the time.

use rand::SeedableRng;
use rand_chacha::ChaCha20Rng;
use rand_distr::{Distribution, Normal};
use vdbench_sweep::Summary;

#[test]
fn ci_covers_true_mean_at_95_percent() {
    // 2000 samples of size 10 from N(3, 2²). The coverage's own standard
    // error is sqrt(0.95·0.05/2000) = 0.49 %, so ±1.5 % is a 3σ band.
    let (mu, sigma) = (3.0, 2.0);
    let normal = Normal::new(mu, sigma).expect("valid σ");
    let mut rng = ChaCha20Rng::seed_from_u64(20190501);
    let trials = 2000;
    let mut covered = 0;
    for _ in 0..trials {
        let sample: Vec<f64> = (0..10).map(|_| normal.sample(&mut rng)).collect();
        let s = Summary::from_slice(&sample);
        if s.ci_low <= mu && mu <= s.ci_high {
            covered += 1;
        }
    }
    let rate = covered as f64 / trials as f64;
    eprintln!("CI coverage: {rate:.4} over {trials} samples of size 10");
    assert!((rate - 0.95).abs() <= 0.015, "coverage {rate}");
}

#[test]
fn a_normal_quantile_ci_would_undercover() {
    // Sanity check that the test above can fail: with z = 1.96 instead of
    // t₀.₉₇₅,₉ = 2.262 the coverage at n = 10 drops to about 91.8 %.
    let normal = Normal::new(0.0, 1.0).expect("valid σ");
    let mut rng = ChaCha20Rng::seed_from_u64(7);
    let trials = 2000;
    let mut covered = 0;
    for _ in 0..trials {
        let sample: Vec<f64> = (0..10).map(|_| normal.sample(&mut rng)).collect();
        let s = Summary::from_slice(&sample);
        let half = 1.96 * s.std / 10f64.sqrt();
        if (s.mean - half..=s.mean + half).contains(&0.0) {
            covered += 1;
        }
    }
    let rate = covered as f64 / trials as f64;
    assert!((rate - 0.95).abs() > 0.015, "z-interval coverage {rate}");
}
