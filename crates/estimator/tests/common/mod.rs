//! What the cascade's simulation tests share: a run with its diagnostics,
//! the same run on every Kalman update path, the numbers of an estimate.

use vdbench_estimator::cascade::{Cascade, CascadeParams, UpdatePath};
use vdbench_estimator::driver::run_streams_diagnosed;
use vdbench_estimator::{Estimate, SensorNoise, Trace};
use vdbench_sim::SimOutput;

/// The cascade with `params` over `out`'s streams: every estimate with its
/// diagnostics.
pub fn run(params: &CascadeParams, out: &SimOutput) -> Trace {
    let mut est = Cascade::new(params.clone(), SensorNoise::default()).expect("valid params");
    let mut t = Trace::default();
    run_streams_diagnosed(&mut est, &out.gnss, &out.imu, &mut |e, d| t.push(e, d))
        .expect("ordered streams");
    t
}

/// [`run`] with `base` on the dense, sequential and structured update paths.
pub fn on_every_path(base: &CascadeParams, out: &SimOutput) -> Vec<Trace> {
    [
        UpdatePath::Dense,
        UpdatePath::Sequential,
        UpdatePath::Structured,
    ]
    .iter()
    .map(|&update_path| {
        let p = CascadeParams {
            update_path,
            ..base.clone()
        };
        run(&p, out)
    })
    .collect()
}

/// Every number of an estimate's state and covariances, for comparisons.
pub fn state_numbers(e: &Estimate) -> Vec<f64> {
    let mut v = vec![
        e.t_s, e.x_m, e.y_m, e.psi_rad, e.u_mps, e.v_mps, e.r_radps, e.ax_mps2, e.ay_mps2,
    ];
    v.extend(e.pos_cov.iter().flatten());
    v.extend(e.vel_cov.iter().flatten());
    v.extend([e.psi_var, e.r_var]);
    v
}
