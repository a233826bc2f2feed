//! The true floor of a simulated run: the causal Cramér–Rao bound (CRB) of
//! its deterministic unknowns.
//!
//! The simulated truth has no process noise: it is fixed by the initial state
//! and the forcing. With the vehicle model, the forcing switch times and the
//! sensor noise known, the unknowns are
//!
//! * θ₀ = (x₀, y₀, ψ₀, u₀, v₀, r₀), the initial pose and twist, and
//! * (Fx, Fy, Mz) of every *forcing piece*: the intervals between consecutive
//!   switch times (every segment start and end). Overlapping segments add, so
//!   a piece's force is the sum of the segments over it; gaps between
//!   segments are pieces too — the floor does not assume the force there is
//!   known to be zero, since no estimator is told so.
//!
//! Every measurement is y = h(x(t; θ)) + white noise with the scenario's σ,
//! so the Fisher information of all data up to time t is
//! J(t) = Σ_{t_k ≤ t} H_kᵀ R⁻¹ H_k with H_k = ∂h/∂θ along the noise-free
//! truth, and any unbiased estimator of a state component g(θ) = x_i(t; θ)
//! from that data has variance ≥ ∇gᵀ J(t)⁺ ∇g (the causal form: an online
//! filter at t has seen exactly this data). The sensitivities ∂x/∂θ are
//! propagated exactly by the variational equations of the same explicit-Euler
//! steps the simulator takes (no finite differences), on the same step
//! schedule (a test checks the nominal trajectory is the simulator's truth
//! bit for bit).
//!
//! A component whose gradient is not in the range of J(t) is not yet
//! identifiable (e.g. body velocity before the second GNSS fix, heading
//! without an AHRS); its bound is +∞ and the summaries count such samples
//! instead of averaging them.
//!
//! **What the floor leaves out.** Only the white-noise σ of each sensor
//! enters; Gauss–Markov GNSS error, outliers and IMU biases are not modelled
//! ([`FloorInputs::ignored`] lists those a scenario has), so with them the
//! floor is optimistic. An estimator whose prior (its initialisation) or bias
//! happens to favour the truth can beat the floor; an unbiased one cannot.

use crate::error::SimError;
use crate::params::SimScenario;

#[path = "floor_filter.rs"]
mod filter;
#[cfg(any(test, feature = "floor-reference"))]
#[doc(hidden)]
#[path = "floor_reference.rs"]
pub mod reference;

/// Number of initial-state unknowns (x, y, ψ, u, v, r).
const N_STATE: usize = 6;
/// Indices of the integrated state in the sensitivity rows.
const X: usize = 0;
const Y: usize = 1;
const PSI: usize = 2;
const U: usize = 3;
const V: usize = 4;
const R: usize = 5;

/// Eigenvalues of the Jacobi-scaled information below this fraction of the
/// largest are taken as zero (the scaled matrix has unit diagonal, so its
/// eigenvalues lie in [0, p]; structural null directions sit at rounding level).
const EIGEN_REL_TOL: f64 = 1e-11;
/// A gradient whose relative part outside the retained eigenspace exceeds
/// this is "not identifiable" (bound +∞).
const RANGE_REL_TOL: f64 = 1e-6;

/// Which sensors the floor uses, and their white-noise σ.
#[derive(Debug, Clone, PartialEq)]
pub struct FloorInputs {
    /// GNSS position σ per map axis (m); `None` leaves GNSS out.
    pub gnss_sigma_m: Option<f64>,
    /// AHRS heading σ (rad); `None` leaves the AHRS out.
    pub heading_sigma_rad: Option<f64>,
    /// Gyro σ (rad/s); `None` leaves the gyro out.
    pub gyro_sigma_radps: Option<f64>,
    /// Accelerometer σ per body axis (m/s²); `None` leaves it out.
    pub accel_sigma_mps2: Option<f64>,
    /// The scenario's error processes the floor does not model (for reports).
    pub ignored: Vec<&'static str>,
}

impl FloorInputs {
    /// Every sensor of `scenario` with its white-noise σ, and the list of
    /// its error processes the floor leaves out.
    pub fn of(scenario: &SimScenario) -> Self {
        let mut ignored = Vec::new();
        if scenario.gnss.gauss_markov.is_some() {
            ignored.push("gnss.gauss_markov");
        }
        if scenario.gnss.outliers.is_some() {
            ignored.push("gnss.outliers");
        }
        if scenario.imu.bias.is_some() {
            ignored.push("imu.bias");
        }
        Self {
            gnss_sigma_m: Some(scenario.gnss.sigma_m),
            heading_sigma_rad: Some(scenario.imu.heading_sigma_rad),
            gyro_sigma_radps: Some(scenario.imu.gyro_sigma_radps),
            accel_sigma_mps2: Some(scenario.imu.accel_sigma_mps2),
            ignored,
        }
    }
}

/// The causal CRB at one sensor sample time. Variances are +∞ where the
/// quantity is not yet identifiable.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FloorSample {
    /// Sample time (s): a GNSS or IMU sample time, as in the truth track.
    pub t_s: f64,
    /// Whether a GNSS fix (outside outages) is taken at this time.
    pub fresh_gnss: bool,
    /// Bound on the variance of map x and y (m²).
    pub pos_var_m2: [f64; 2],
    /// Bound on the variance of body surge u and sway v (m²/s²).
    pub vel_var_m2ps2: [f64; 2],
    /// Bound on the variance of heading ψ (rad²).
    pub heading_var_rad2: f64,
    /// Bound on the variance of yaw rate r (rad²/s²).
    pub yaw_rate_var_rad2ps2: f64,
}

/// The floor along one run.
#[derive(Debug, Clone, PartialEq)]
pub struct FloorTrack {
    /// One entry per truth sample time, in time order.
    pub samples: Vec<FloorSample>,
    /// Number of unknowns (6 + 3 per forcing piece).
    pub n_unknowns: usize,
    /// The nominal (noise-free) truth trajectory (x, y, ψ unwrapped, u, v, r)
    /// at each sample, for the consistency test against the simulator.
    pub nominal: Vec<[f64; 6]>,
}

/// The RMS floor over a scored part of the run: sqrt of the mean bound
/// variance over the samples where the quantity is identifiable — the
/// smallest RMSE (as `vdbench_sweep::Metrics` computes it) an unbiased
/// estimator could reach on those samples.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FloorSummary {
    /// 2D position floor (m).
    pub pos_rmse_m: f64,
    /// 2D position floor over samples without a fresh GNSS fix (m).
    pub dr_rmse_m: f64,
    /// Body velocity floor sqrt(mean(var u + var v)) (m/s).
    pub vel_rmse_mps: f64,
    /// Surge floor (m/s).
    pub vel_u_rmse_mps: f64,
    /// Sway floor (m/s).
    pub vel_v_rmse_mps: f64,
    /// Heading floor (°).
    pub heading_rmse_deg: f64,
    /// Yaw-rate floor (°/s).
    pub yaw_rate_rmse_dps: f64,
    /// Samples scored (t − t0 ≥ warm-up).
    pub n_samples: usize,
    /// Scored samples at which some quantity was not yet identifiable (left
    /// out of that quantity's mean).
    pub n_unidentified: usize,
}

/// Mean of the finite values, NaN if none.
fn mean_finite(sum: f64, n: usize) -> f64 {
    if n == 0 {
        f64::NAN
    } else {
        sum / n as f64
    }
}

/// [`FloorTrack::summary`] one sample at a time, so a run's floor needs no
/// track (the same sums in the same order: the same bits).
#[derive(Debug, Clone)]
pub struct SummaryAcc {
    warmup_s: f64,
    /// (sum, count) per quantity.
    acc: [(f64, usize); 7],
    n_samples: usize,
    n_unidentified: usize,
}

impl SummaryAcc {
    /// Nothing yet; samples before `warmup_s` will not count.
    pub fn new(warmup_s: f64) -> Self {
        Self {
            warmup_s,
            acc: [(0.0, 0); 7],
            n_samples: 0,
            n_unidentified: 0,
        }
    }

    /// Adds one sample (in time order).
    pub fn push(&mut self, s: &FloorSample) {
        if s.t_s < self.warmup_s {
            return;
        }
        self.n_samples += 1;
        let pos = s.pos_var_m2[0] + s.pos_var_m2[1];
        let vel = s.vel_var_m2ps2[0] + s.vel_var_m2ps2[1];
        let vals = [
            pos,
            if s.fresh_gnss { f64::NAN } else { pos },
            vel,
            s.vel_var_m2ps2[0],
            s.vel_var_m2ps2[1],
            s.heading_var_rad2.to_degrees().to_degrees(),
            s.yaw_rate_var_rad2ps2.to_degrees().to_degrees(),
        ];
        let mut unidentified = false;
        for (a, v) in self.acc.iter_mut().zip(vals) {
            if v.is_finite() {
                a.0 += v;
                a.1 += 1;
            } else if v == f64::INFINITY {
                unidentified = true;
            }
        }
        self.n_unidentified += usize::from(unidentified);
    }

    /// The RMS floor of the samples so far.
    pub fn finish(&self) -> FloorSummary {
        let rms = |i: usize| mean_finite(self.acc[i].0, self.acc[i].1).sqrt();
        FloorSummary {
            pos_rmse_m: rms(0),
            dr_rmse_m: rms(1),
            vel_rmse_mps: rms(2),
            vel_u_rmse_mps: rms(3),
            vel_v_rmse_mps: rms(4),
            heading_rmse_deg: rms(5),
            yaw_rate_rmse_dps: rms(6),
            n_samples: self.n_samples,
            n_unidentified: self.n_unidentified,
        }
    }
}

impl FloorTrack {
    /// The RMS floor over samples with `t ≥ warmup_s` (the same warm-up as
    /// the metrics; the simulator starts at t = 0).
    pub fn summary(&self, warmup_s: f64) -> FloorSummary {
        let mut acc = SummaryAcc::new(warmup_s);
        for s in &self.samples {
            acc.push(s);
        }
        acc.finish()
    }
}

/// Validates the scenario and the σ of `inputs` (both floors, the
/// reference's too).
pub(crate) fn check(scenario: &SimScenario, inputs: &FloorInputs) -> Result<(), SimError> {
    scenario.validate()?;
    for (field, v) in [
        ("floor.gnss_sigma_m", inputs.gnss_sigma_m),
        ("floor.heading_sigma_rad", inputs.heading_sigma_rad),
        ("floor.gyro_sigma_radps", inputs.gyro_sigma_radps),
        ("floor.accel_sigma_mps2", inputs.accel_sigma_mps2),
    ] {
        if let Some(s) = v {
            if !(s.is_finite() && s > 0.0) {
                return Err(SimError::invalid(field, s, "> 0 and finite"));
            }
        }
    }
    Ok(())
}

/// Collects the bounds into tracks.
#[derive(Default)]
struct Tracks {
    causal: (Vec<FloorSample>, Vec<[f64; 6]>),
    smoothed: (Vec<FloorSample>, Vec<[f64; 6]>),
}

impl filter::Visit for Tracks {
    fn causal(&mut self, s: &FloorSample, nominal: [f64; 6]) {
        self.causal.0.push(*s);
        self.causal.1.push(nominal);
    }
    fn smoothed(&mut self, s: &FloorSample, nominal: [f64; 6]) {
        self.smoothed.0.push(*s);
        self.smoothed.1.push(nominal);
    }
}

/// Both floors as tracks; `causal`/`smoothed` say which are walked.
fn tracks(
    scenario: &SimScenario,
    inputs: &FloorInputs,
    causal: bool,
    smoothed: bool,
) -> Result<(FloorTrack, FloorTrack), SimError> {
    check(scenario, inputs)?;
    let plan = filter::Plan::new(scenario, inputs);
    let mut t = Tracks::default();
    filter::run(&plan, causal, smoothed, &mut t);
    let track = |(samples, nominal)| FloorTrack {
        samples,
        n_unknowns: plan.n_unknowns,
        nominal,
    };
    Ok((track(t.causal), track(t.smoothed)))
}

/// The causal CRB of `scenario`'s deterministic unknowns at every truth
/// sample time, with the sensors and σ of `inputs` (validates first).
///
/// Steps exactly as [`crate::simulate`] does (same grid, same splits onto
/// sample times and forcing boundaries), carrying the sensitivities along.
/// The track holds every sample; [`floor_summaries`] needs none.
pub fn crb_floor(scenario: &SimScenario, inputs: &FloorInputs) -> Result<FloorTrack, SimError> {
    Ok(tracks(scenario, inputs, true, false)?.0)
}

/// The floor of an offline smoother: the CRB of the state at each sample
/// time from *all* the run's data (the causal floor does not bind an
/// estimator that looks ahead).
pub fn crb_floor_smoothed(
    scenario: &SimScenario,
    inputs: &FloorInputs,
) -> Result<FloorTrack, SimError> {
    Ok(tracks(scenario, inputs, false, true)?.1)
}

/// Both floors, [`crb_floor`] and [`crb_floor_smoothed`], bit for bit as
/// those give them, from one forward walk and the smoothed floor's passes.
pub fn crb_floors(
    scenario: &SimScenario,
    inputs: &FloorInputs,
) -> Result<(FloorTrack, FloorTrack), SimError> {
    tracks(scenario, inputs, true, true)
}

/// Summarises the bounds as they come.
struct Summaries(SummaryAcc, SummaryAcc);

impl filter::Visit for Summaries {
    fn causal(&mut self, s: &FloorSample, _: [f64; 6]) {
        self.0.push(s);
    }
    fn smoothed(&mut self, s: &FloorSample, _: [f64; 6]) {
        self.1.push(s);
    }
}

/// The summaries of both floors over `t ≥ warmup_s` (causal, smoothed),
/// bit for bit those of [`crb_floors`]' tracks, without keeping a track:
/// memory does not grow with the run's length nor with its forcing pieces
/// beyond 24 B per piece (see [`floor_cost`]).
pub fn floor_summaries(
    scenario: &SimScenario,
    inputs: &FloorInputs,
    warmup_s: f64,
) -> Result<(FloorSummary, FloorSummary), SimError> {
    check(scenario, inputs)?;
    let plan = filter::Plan::new(scenario, inputs);
    let mut s = Summaries(SummaryAcc::new(warmup_s), SummaryAcc::new(warmup_s));
    filter::run(&plan, true, true, &mut s);
    Ok((s.0.finish(), s.1.finish()))
}

#[cfg(test)]
#[path = "floor_tests.rs"]
mod tests;
