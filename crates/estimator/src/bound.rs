//! `bound` (SPEC §4): the *`ins-ekf` model steady state* — the steady-state
//! accuracy of the `ins-ekf` position / velocity model with the true noise
//! values: the best any estimator could do *if* the motion were the
//! white-acceleration process `ins-ekf` assumes. The simulated motion is not
//! that process (it is deterministic, fixed by the initial state and the
//! forcing), so this is a reference, not a limit of the run; the true floor
//! of a simulated run is `vdbench_sim::floor` (issue 12).
//!
//! # Model
//!
//! Per map axis (the two axes are identical and independent once the heading
//! is known), the linear model the `ins-ekf` runs between heading updates:
//!
//! ```text
//! [p, v] ← [[1, dt], [0, 1]] [p, v] + [½dt², dt] w,   w ~ N(0, σ_a²) per IMU sample
//! z = p + n,  n ~ N(0, σ_g²)                           at each GNSS fix
//! ```
//!
//! IMU iterations fall at t = k·T_imu, fixes at t = j·T_gnss (both from t = 0,
//! SPEC §2). A fix strictly inside an IMU interval is applied at its own time,
//! exactly as [`crate::ins_ekf`] does. The schedule repeats with the smallest
//! common period of both (the *cycle*); the periodic Riccati recursion is
//! iterated over whole cycles until P at the cycle start stops changing.
//!
//! # What is reported (the averaging)
//!
//! The RMSE metrics (SPEC §5) score the estimate of *every* IMU iteration:
//! the posterior on iterations with a fresh fix, the prediction otherwise. So
//! the bound averages the steady-state variances over the IMU iterations of
//! one cycle, k = 1 … n (the iteration at t = n·T_imu is the one with the
//! fix at the cycle boundary):
//!
//! ```text
//! pos_rmse_m   = sqrt( (1/n) Σ_k (P_pp,x + P_pp,y) ) = sqrt( 2 · mean_k P_pp )
//! vel_rmse_mps = sqrt( 2 · mean_k P_vv )
//! ```
//!
//! i.e. the 2D RMS (square root of the summed per-axis variances) averaged in
//! the mean-square sense, as an RMSE over many iterations is. The velocity
//! bound holds in the body frame too: a rotation keeps the trace. The `dr_*`
//! values average over the iterations without a fresh fix only (the
//! `dr_rmse_m` metric). The `*_sigma_*` values are per-axis standard
//! deviations at the fix times, just before (`pre_fix`) and just after
//! (`post_fix`) the update, averaged in variance over the fixes of a cycle.
//!
//! The heading error and its coupling into velocity during acceleration are
//! not part of this model, so a real `ins-ekf` may sit a little above it.
use nalgebra::{Matrix2, SMatrix};
use vdbench_types::portable;

use crate::SensorNoise;

/// Inputs of the bound: sensor periods and the true noise σ.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BoundModel {
    /// IMU period T_imu \[s\] (the filter's iteration period).
    pub imu_period_s: f64,
    /// GNSS period T_gnss \[s\].
    pub gnss_period_s: f64,
    /// GNSS position σ per axis \[m\].
    pub gnss_sigma_m: f64,
    /// Accelerometer σ per axis and sample [m/s²].
    pub accel_sigma_mps2: f64,
    /// Initial velocity σ [m/s] of the transient used for
    /// [`Bound::settling_time_s`] (the `ins-ekf` default, 1 m/s); the
    /// initial position σ is `gnss_sigma_m` (initialised on a fix).
    pub init_vel_sigma_mps: f64,
}

impl BoundModel {
    /// The model for `noise` (its nominal rates and σ), initial velocity σ 1 m/s.
    pub fn from_noise(noise: &SensorNoise) -> Self {
        Self {
            imu_period_s: 1.0 / noise.imu_rate_hz,
            gnss_period_s: 1.0 / noise.gnss_rate_hz,
            gnss_sigma_m: noise.gnss_sigma_m,
            accel_sigma_mps2: noise.accel_sigma_mps2,
            init_vel_sigma_mps: 1.0,
        }
    }

    /// Checks every field is finite and > 0 (with σ_a = 0 or σ_g = 0 the
    /// steady state is degenerate and is approached only as 1/k).
    pub fn validate(&self) -> Result<(), BoundError> {
        for (field, value) in [
            ("imu_period_s", self.imu_period_s),
            ("gnss_period_s", self.gnss_period_s),
            ("gnss_sigma_m", self.gnss_sigma_m),
            ("accel_sigma_mps2", self.accel_sigma_mps2),
            ("init_vel_sigma_mps", self.init_vel_sigma_mps),
        ] {
            if !(value.is_finite() && value > 0.0) {
                return Err(BoundError::InvalidParameter { field, value });
            }
        }
        Ok(())
    }
}

/// The steady-state accuracy limit of `ins-ekf` (see the module docs for the
/// exact averaging).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bound {
    /// 2D position RMS error, averaged over the IMU iterations of a cycle \[m\].
    pub pos_rmse_m: f64,
    /// 2D velocity RMS error, averaged over the IMU iterations of a cycle [m/s].
    pub vel_rmse_mps: f64,
    /// As `pos_rmse_m` over the iterations without a fresh fix \[m\]; NaN when
    /// every iteration has one.
    pub dr_pos_rmse_m: f64,
    /// As `vel_rmse_mps` over the iterations without a fresh fix [m/s]; NaN
    /// when every iteration has one.
    pub dr_vel_rmse_mps: f64,
    /// Per-axis position σ just after a fix update \[m\].
    pub pos_sigma_post_fix_m: f64,
    /// Per-axis position σ just before a fix update \[m\].
    pub pos_sigma_pre_fix_m: f64,
    /// Per-axis velocity σ just after a fix update [m/s].
    pub vel_sigma_post_fix_mps: f64,
    /// Per-axis velocity σ just before a fix update [m/s].
    pub vel_sigma_pre_fix_mps: f64,
    /// IMU iterations in one cycle of the periodic schedule.
    pub cycle_imu_steps: usize,
    /// Time \[s\] from initialisation (P0 = diag(σ_g², σ_v0²)) after which every
    /// cycle's mean position and velocity variance is within 5 % of the steady
    /// state: a principled warm-up before comparing an RMSE with this bound.
    pub settling_time_s: f64,
}

/// Why no bound could be computed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum BoundError {
    /// An input is not finite and > 0.
    #[error("bound input `{field}` = {value} is invalid; allowed: finite and > 0")]
    InvalidParameter {
        /// The field name, e.g. `gnss_sigma_m`.
        field: &'static str,
        /// The offending value.
        value: f64,
    },
    /// The GNSS and IMU periods have no common multiple within the search limit.
    #[error(
        "the IMU period ({} s) and the GNSS period ({} s) repeat together only after more \
         than {max_imu_steps} IMU steps, so there is no periodic schedule to take a steady \
         state of",
        rounded(*imu_period_s),
        rounded(*gnss_period_s)
    )]
    NoCommonPeriod {
        /// IMU period \[s\].
        imu_period_s: f64,
        /// GNSS period \[s\].
        gnss_period_s: f64,
        /// The search limit.
        max_imu_steps: usize,
    },
    /// The Riccati recursion did not converge.
    #[error("the Riccati recursion did not converge within {cycles} cycles")]
    NotConverged {
        /// Cycles iterated.
        cycles: usize,
    },
}

/// `v` with 6 significant digits and no trailing zeros, for a message
/// (`0.10006199999997988` → `0.100062`, `1` → `1`).
fn rounded(v: f64) -> String {
    if !v.is_finite() || v == 0.0 {
        return format!("{v}");
    }
    // Decimals for 6 significant digits: 5 − ⌊log10 |v|⌋.
    let digits = 5 - vdbench_types::portable::log10(v.abs()).floor() as i32;
    let text = format!("{:.*}", digits.clamp(0, 17) as usize, v);
    if text.contains('.') {
        text.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        text
    }
}

#[cfg(test)]
#[test]
fn periods_in_messages_are_rounded() {
    assert_eq!(rounded(0.10006199999997988), "0.100062");
    assert_eq!(rounded(1.0), "1");
    assert_eq!(rounded(0.05), "0.05");
    assert_eq!(rounded(123.456789), "123.457");
}

/// The steady-state bound for `noise` (its nominal rates and true σ).
pub fn steady_state_bound(noise: &SensorNoise) -> Result<Bound, BoundError> {
    steady_state_bound_for(&BoundModel::from_noise(noise))
}

/// Largest IMU-step count searched for a common period.
const MAX_CYCLE_IMU_STEPS: usize = 10_000;
/// Time tolerance for coincident samples \[s\] (as in `ins_ekf`).
const TIME_TOL_S: f64 = 1e-9;
/// Work limit: cycles × events.
const MAX_EVENTS: usize = 50_000_000;

/// One step of the periodic schedule.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Event {
    /// Time update over `dt_s`.
    Predict { dt_s: f64 },
    /// Measurement update with a fix.
    Fix,
    /// An IMU iteration is scored here; `fresh` = a fix entered it.
    Score { fresh: bool },
}

/// The schedule of one cycle (k = 1 … n IMU iterations, fixes in (0, n·T_imu]).
fn schedule(imu_period_s: f64, gnss_period_s: f64) -> Result<Vec<Event>, BoundError> {
    let (ti, tg) = (imu_period_s, gnss_period_s);
    let n_imu = (1..=MAX_CYCLE_IMU_STEPS)
        .find(|&n| {
            let m = (n as f64 * ti / tg).round();
            m >= 1.0 && (n as f64 * ti - m * tg).abs() <= TIME_TOL_S
        })
        .ok_or(BoundError::NoCommonPeriod {
            imu_period_s,
            gnss_period_s,
            max_imu_steps: MAX_CYCLE_IMU_STEPS,
        })?;
    let mut events = Vec::new();
    let mut t = 0.0;
    let mut j = 1usize;
    for k in 1..=n_imu {
        let t_k = k as f64 * ti;
        let mut fresh = false;
        let mut coincident = 0;
        while j as f64 * tg <= t_k + TIME_TOL_S {
            let t_j = j as f64 * tg;
            fresh = true;
            if t_j < t_k - TIME_TOL_S {
                events.push(Event::Predict { dt_s: t_j - t });
                events.push(Event::Fix);
                t = t_j;
            } else {
                coincident += 1;
            }
            j += 1;
        }
        events.push(Event::Predict { dt_s: t_k - t });
        t = t_k;
        for _ in 0..coincident {
            events.push(Event::Fix);
        }
        events.push(Event::Score { fresh });
    }
    Ok(events)
}

/// Per-cycle statistics of the periodic recursion.
#[derive(Debug, Clone, Copy, PartialEq)]
struct CycleStats<const N: usize> {
    /// Σ of the scored covariances, and how many.
    sum_all: SMatrix<f64, N, N>,
    n_all: usize,
    /// The same over iterations without a fresh fix.
    sum_dr: SMatrix<f64, N, N>,
    n_dr: usize,
    /// Σ of the covariances just before / after each fix, and how many fixes.
    sum_pre: SMatrix<f64, N, N>,
    sum_post: SMatrix<f64, N, N>,
    n_fix: usize,
}

/// Runs one cycle of `events` on P (per-axis model `fq(dt) → (F, Q)`, scalar
/// measurement row `h` with variance `r`), returning its statistics.
fn run_cycle<const N: usize>(
    p: &mut SMatrix<f64, N, N>,
    events: &[Event],
    fq: &impl Fn(f64) -> (SMatrix<f64, N, N>, SMatrix<f64, N, N>),
    h: &SMatrix<f64, 1, N>,
    r: f64,
) -> CycleStats<N> {
    let mut st = CycleStats::<N> {
        sum_all: SMatrix::zeros(),
        n_all: 0,
        sum_dr: SMatrix::zeros(),
        n_dr: 0,
        sum_pre: SMatrix::zeros(),
        sum_post: SMatrix::zeros(),
        n_fix: 0,
    };
    for ev in events {
        match *ev {
            Event::Predict { dt_s } => {
                if dt_s > 0.0 {
                    let (f, q) = fq(dt_s);
                    *p = f * *p * f.transpose() + q;
                }
            }
            Event::Fix => {
                st.sum_pre += *p;
                let ph = *p * h.transpose();
                let s = (h * ph)[(0, 0)] + r;
                let k = ph / s;
                // Joseph form, as the filters use.
                let ikh = SMatrix::<f64, N, N>::identity() - k * h;
                *p = ikh * *p * ikh.transpose() + k * k.transpose() * r;
                st.sum_post += *p;
                st.n_fix += 1;
            }
            Event::Score { fresh } => {
                st.sum_all += *p;
                st.n_all += 1;
                if !fresh {
                    st.sum_dr += *p;
                    st.n_dr += 1;
                }
            }
        }
        crate::kalman::symmetrise(p);
    }
    st
}

/// Iterates whole cycles from `p0` until P at the cycle end changes by less
/// than 1e-12 (relative, max-norm); returns the per-cycle statistics of every
/// cycle (the last is the steady state).
fn periodic_riccati<const N: usize>(
    p0: SMatrix<f64, N, N>,
    events: &[Event],
    fq: &impl Fn(f64) -> (SMatrix<f64, N, N>, SMatrix<f64, N, N>),
    h: &SMatrix<f64, 1, N>,
    r: f64,
) -> Result<Vec<CycleStats<N>>, BoundError> {
    let max_cycles = (MAX_EVENTS / events.len().max(1)).max(2);
    let mut p = p0;
    let mut history = Vec::new();
    for cycle in 0..max_cycles {
        let before = p;
        history.push(run_cycle(&mut p, events, fq, h, r));
        let scale = p.abs().max().max(f64::MIN_POSITIVE);
        if cycle > 0 && (p - before).abs().max() <= 1e-12 * scale {
            return Ok(history);
        }
    }
    Err(BoundError::NotConverged { cycles: max_cycles })
}

/// The bound for explicit periods and σ (see the module docs).
pub fn steady_state_bound_for(model: &BoundModel) -> Result<Bound, BoundError> {
    model.validate()?;
    let events = schedule(model.imu_period_s, model.gnss_period_s)?;
    let cycle_imu_steps = events
        .iter()
        .filter(|e| matches!(e, Event::Score { .. }))
        .count();
    let var_a = portable::sq(model.accel_sigma_mps2);
    // Per axis, ZOH white acceleration per IMU sample (the ins-ekf's Q).
    let fq = |dt: f64| {
        let f = Matrix2::new(1.0, dt, 0.0, 1.0);
        let q = Matrix2::new(
            0.25 * portable::powi(dt, 4),
            0.5 * portable::powi(dt, 3),
            0.5 * portable::powi(dt, 3),
            dt * dt,
        ) * var_a;
        (f, q)
    };
    let h = SMatrix::<f64, 1, 2>::new(1.0, 0.0);
    let r = portable::sq(model.gnss_sigma_m);
    let p0 = Matrix2::new(r, 0.0, 0.0, portable::sq(model.init_vel_sigma_mps));
    let history = periodic_riccati(p0, &events, &fq, &h, r)?;
    let ss = history[history.len() - 1];
    let mean = |sum: Matrix2<f64>, n: usize| sum / n as f64;
    let all = mean(ss.sum_all, ss.n_all);
    let (dr_pos, dr_vel) = if ss.n_dr > 0 {
        let dr = mean(ss.sum_dr, ss.n_dr);
        ((2.0 * dr[(0, 0)]).sqrt(), (2.0 * dr[(1, 1)]).sqrt())
    } else {
        (f64::NAN, f64::NAN)
    };
    let pre = mean(ss.sum_pre, ss.n_fix);
    let post = mean(ss.sum_post, ss.n_fix);

    // Settling: the first cycle from which every later cycle is within 5 %.
    let within = |c: &CycleStats<2>| {
        let m = mean(c.sum_all, c.n_all);
        (m[(0, 0)] / all[(0, 0)] - 1.0).abs() <= 0.05
            && (m[(1, 1)] / all[(1, 1)] - 1.0).abs() <= 0.05
    };
    let first_settled = history
        .iter()
        .rposition(|c| !within(c))
        .map_or(0, |last_bad| last_bad + 1);
    let cycle_s = cycle_imu_steps as f64 * model.imu_period_s;

    Ok(Bound {
        pos_rmse_m: (2.0 * all[(0, 0)]).sqrt(),
        vel_rmse_mps: (2.0 * all[(1, 1)]).sqrt(),
        dr_pos_rmse_m: dr_pos,
        dr_vel_rmse_mps: dr_vel,
        pos_sigma_post_fix_m: post[(0, 0)].sqrt(),
        pos_sigma_pre_fix_m: pre[(0, 0)].sqrt(),
        vel_sigma_post_fix_mps: post[(1, 1)].sqrt(),
        vel_sigma_pre_fix_mps: pre[(1, 1)].sqrt(),
        cycle_imu_steps,
        settling_time_s: first_settled as f64 * cycle_s,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use nalgebra::Matrix1;

    #[test]
    fn scalar_random_walk_matches_the_closed_form_riccati() {
        // x ← x + w (q per step), measured every step with r:
        // steady prior P⁻ = (q + √(q² + 4qr))/2, posterior P⁺ = P⁻ r / (P⁻ + r).
        // q = 1, r = 2: P⁻ = (1 + 3)/2 = 2, P⁺ = 4/4 = 1.
        let events = schedule(0.1, 0.1).unwrap();
        assert_eq!(
            events,
            vec![
                Event::Predict { dt_s: 0.1 },
                Event::Fix,
                Event::Score { fresh: true }
            ]
        );
        let fq = |_dt: f64| (Matrix1::new(1.0), Matrix1::new(1.0));
        let h = Matrix1::new(1.0);
        let hist = periodic_riccati(Matrix1::new(50.0), &events, &fq, &h, 2.0).unwrap();
        let ss = hist.last().unwrap();
        assert_relative_eq!(ss.sum_pre[(0, 0)], 2.0, epsilon = 1e-11);
        assert_relative_eq!(ss.sum_post[(0, 0)], 1.0, epsilon = 1e-11);
        assert_relative_eq!(ss.sum_all[(0, 0)], 1.0, epsilon = 1e-11);
    }

    #[test]
    fn equal_rates_match_the_kalata_alpha_beta_closed_form() {
        // GNSS at the IMU rate: the steady alpha–beta filter (Kalata 1984).
        // λ = σ_a T²/σ_g = 0.25; α = −(λ² + 8λ − (λ + 4)√(λ² + 8λ))/8,
        // β = (λ² + 4λ − λ√(λ² + 8λ))/4; P⁺_pp = α σ_g²,
        // P⁺_vv = β(α − β/2)/(1 − α) · σ_g²/T².
        // By hand: √(2.0625) = 1.436141, α = 0.505137, β = 0.175866,
        // P⁺_pp = 2.020549, P⁺_vv = 0.593070.
        let m = BoundModel {
            imu_period_s: 1.0,
            gnss_period_s: 1.0,
            gnss_sigma_m: 2.0,
            accel_sigma_mps2: 0.5,
            init_vel_sigma_mps: 1.0,
        };
        let b = steady_state_bound_for(&m).unwrap();
        let l: f64 = 0.25;
        let root = (l * l + 8.0 * l).sqrt();
        let alpha = -(l * l + 8.0 * l - (l + 4.0) * root) / 8.0;
        let beta = (l * l + 4.0 * l - l * root) / 4.0;
        let p_pp = alpha * 4.0;
        let p_vv = beta * (alpha - beta / 2.0) / (1.0 - alpha) * 4.0;
        assert_relative_eq!(p_pp, 2.020549, epsilon = 1e-6);
        assert_relative_eq!(p_vv, 0.593070, epsilon = 1e-6);
        assert_relative_eq!(b.pos_sigma_post_fix_m, p_pp.sqrt(), epsilon = 1e-9);
        assert_relative_eq!(b.vel_sigma_post_fix_mps, p_vv.sqrt(), epsilon = 1e-9);
        // Every iteration has a fix: the average is the posterior, 2D = √2 per axis.
        assert_relative_eq!(b.pos_rmse_m, (2.0 * p_pp).sqrt(), epsilon = 1e-9);
        assert_relative_eq!(b.vel_rmse_mps, (2.0 * p_vv).sqrt(), epsilon = 1e-9);
        assert!(b.dr_pos_rmse_m.is_nan());
        assert_eq!(b.cycle_imu_steps, 1);
        // Prior = F P⁺ Fᵀ + Q: P⁻_pp = P⁺_pp + 2T P⁺_pv + T² P⁺_vv + ¼T⁴σ_a², P⁺_pv = β σ_g²/T.
        let p_pv = beta * 4.0;
        let pre_pp = p_pp + 2.0 * p_pv + p_vv + 0.25 * 0.25;
        assert_relative_eq!(b.pos_sigma_pre_fix_m, pre_pp.sqrt(), epsilon = 1e-9);
    }

    #[test]
    fn schedule_handles_fixes_between_imu_samples() {
        // 20 Hz IMU, 8 Hz GNSS: cycle of 5 IMU steps (0.25 s) with 2 fixes, the
        // one at 0.125 s inside the interval (0.1, 0.15].
        let ev = schedule(0.05, 0.125).unwrap();
        let scores = ev
            .iter()
            .filter(|e| matches!(e, Event::Score { .. }))
            .count();
        let fixes = ev.iter().filter(|e| matches!(e, Event::Fix)).count();
        assert_eq!((scores, fixes), (5, 2));
        // [P 0.05, S, P 0.05, S, P 0.025, Fix, P 0.025, S, …]
        let Event::Predict { dt_s } = ev[4] else {
            panic!("{ev:?}")
        };
        assert_relative_eq!(dt_s, 0.025, epsilon = 1e-12);
        assert_eq!(ev[5], Event::Fix);
        let total: f64 = ev
            .iter()
            .map(|e| {
                if let Event::Predict { dt_s } = e {
                    *dt_s
                } else {
                    0.0
                }
            })
            .sum();
        assert_relative_eq!(total, 0.25, epsilon = 1e-12);
    }

    #[test]
    fn default_bound_is_ordered_and_averages_the_cycle() {
        let b = steady_state_bound(&SensorNoise::default()).unwrap();
        assert_eq!(b.cycle_imu_steps, 20);
        // The prior before a fix is worse than the posterior after it, and the
        // per-iteration 2D average sits between √2·post and √2·pre.
        assert!(b.pos_sigma_pre_fix_m > b.pos_sigma_post_fix_m);
        assert!(b.vel_sigma_pre_fix_mps > b.vel_sigma_post_fix_mps);
        let s2 = std::f64::consts::SQRT_2;
        assert!(
            b.pos_rmse_m > s2 * b.pos_sigma_post_fix_m && b.pos_rmse_m < s2 * b.pos_sigma_pre_fix_m
        );
        assert!(b.dr_pos_rmse_m > b.pos_rmse_m);
        assert!(b.settling_time_s > 0.0 && b.settling_time_s < 60.0);
    }

    #[test]
    fn invalid_inputs_are_typed_errors() {
        let noise = SensorNoise {
            gnss_sigma_m: 0.0,
            ..Default::default()
        };
        assert_eq!(
            steady_state_bound(&noise),
            Err(BoundError::InvalidParameter {
                field: "gnss_sigma_m",
                value: 0.0
            })
        );
        let m = BoundModel {
            gnss_period_s: std::f64::consts::PI,
            ..BoundModel::from_noise(&SensorNoise::default())
        };
        assert!(matches!(
            steady_state_bound_for(&m),
            Err(BoundError::NoCommonPeriod { .. })
        ));
    }
}
