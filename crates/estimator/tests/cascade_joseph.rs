//! Property test: the Joseph-form updates keep P symmetric positive definite
//! over long random sequences of predicts and scalar updates, including
//! badly conditioned ones (R spanning 1e-6…1e3 against P up to ~1e4).
//!
//! 1000 cases × 1000 scalar updates through `update_unit_rows` (the cascade's
//! default path) plus 200 cases × 1000 through the generic
//! `update_sequential` with dense random H rows: 1.2e6 scalar updates in all.
// std math is fine in tests: only production code must give the same bits
// on every machine (issue 14, clippy.toml).
#![allow(clippy::disallowed_methods)]

use nalgebra::{SMatrix, SVector};
use proptest::prelude::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use vdbench_estimator::kalman::{predict, update_sequential, update_unit_rows};

type M9 = SMatrix<f64, 9, 9>;
type V9 = SVector<f64, 9>;

/// A random SPD start: A Aᵀ + εI with entries of A up to `scale`.
fn random_spd(rng: &mut ChaCha8Rng, scale: f64) -> M9 {
    let a = M9::from_fn(|_, _| rng.gen_range(-scale..scale));
    a * a.transpose() + M9::identity() * 1e-3
}

/// The cascade's per-axis constant-acceleration F, dt random.
fn ca_transition(dt: f64) -> M9 {
    let mut f = M9::identity();
    for axis in 0..3 {
        f[(axis, 3 + axis)] = dt;
        f[(3 + axis, 6 + axis)] = dt;
        f[(axis, 6 + axis)] = 0.5 * dt * dt;
    }
    f
}

fn assert_spd(p: &M9, case: u64, step: usize) -> Result<(), TestCaseError> {
    prop_assert_eq!(
        *p,
        p.transpose(),
        "not symmetric: case {} step {}",
        case,
        step
    );
    prop_assert!(
        p.cholesky().is_some(),
        "not positive definite: case {} step {} diag {:?}",
        case,
        step,
        p.diagonal()
    );
    Ok(())
}

/// A log-uniform draw in 10^[lo, hi).
fn log_uniform(rng: &mut ChaCha8Rng, lo: f64, hi: f64) -> f64 {
    10f64.powf(rng.gen_range(lo..hi))
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 1000, rng_seed: proptest::test_runner::RngSeed::Fixed(61), ..ProptestConfig::default() })]

    #[test]
    fn unit_row_joseph_keeps_p_spd(seed in any::<u64>(), p_scale in 0.1f64..100.0, q_on in any::<bool>()) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut p = random_spd(&mut rng, p_scale.sqrt());
        let mut x = V9::zeros();
        for step in 0..125 {
            let dt = rng.gen_range(0.001..1.0);
            let q = if q_on {
                M9::from_diagonal(&V9::from_fn(|_, _| log_uniform(&mut rng, -8.0, 0.0)))
            } else {
                M9::zeros()
            };
            predict(&mut x, &mut p, &ca_transition(dt), &q);
            let z = SVector::<f64, 8>::from_fn(|_, _| rng.gen_range(-10.0..10.0));
            let r = SVector::<f64, 8>::from_fn(|_, _| log_uniform(&mut rng, -6.0, 3.0));
            let rows: [usize; 8] = std::array::from_fn(|_| rng.gen_range(0..9));
            let angles: [bool; 8] = std::array::from_fn(|_| rng.gen_bool(0.2));
            let used = update_unit_rows(&mut x, &mut p, &z, &rows, &r, &angles);
            prop_assert_eq!(used, 8);
            assert_spd(&p, seed, step)?;
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 200, rng_seed: proptest::test_runner::RngSeed::Fixed(88), ..ProptestConfig::default() })]

    #[test]
    fn generic_sequential_joseph_keeps_p_spd(seed in any::<u64>(), p_scale in 0.1f64..100.0) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut p = random_spd(&mut rng, p_scale.sqrt());
        let mut x = V9::zeros();
        for step in 0..125 {
            let dt = rng.gen_range(0.001..1.0);
            let q = M9::from_diagonal(&V9::from_fn(|_, _| log_uniform(&mut rng, -8.0, 0.0)));
            predict(&mut x, &mut p, &ca_transition(dt), &q);
            let h = SMatrix::<f64, 8, 9>::from_fn(|_, _| rng.gen_range(-1.0..1.0));
            let z = SVector::<f64, 8>::from_fn(|_, _| rng.gen_range(-10.0..10.0));
            let r = SVector::<f64, 8>::from_fn(|_, _| log_uniform(&mut rng, -6.0, 3.0));
            let used = update_sequential(&mut x, &mut p, &z, &h, &r, &[false; 8]);
            prop_assert_eq!(used, 8);
            assert_spd(&p, seed, step)?;
        }
    }
}
