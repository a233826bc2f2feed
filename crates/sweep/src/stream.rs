//! One simulated run in constant memory (issue 11): the simulator's events
//! go straight to every estimator (the driver's merge rule, all estimators
//! in lockstep), to the metrics and to a [`RunSink`] that may write them,
//! so nothing per sample is kept — except for an offline estimator (the
//! RTS smoother), which keeps its whole history anyway: its estimates
//! arrive at the end of the streams and are scored against the truth track,
//! kept for it (72 B per sample, a tenth of what the smoother keeps).
//!
//! A run whose truth goes non-finite stops with
//! [`PipelineError::TruthNotFinite`]; an estimator whose state goes
//! non-finite is stopped there, its metrics are all NaN and the run reports a
//! [`Divergence`] (time and state), so that a caller can refuse to call the
//! run a success.

use vdbench_estimator::Estimator;
use vdbench_sim::{SimEvent, Simulation};
use vdbench_types::{CascadeDiagnostics, Estimate, TruthSample};

use crate::metrics::{Metrics, MetricsAccumulator, RunResult};
use crate::spec::{PipelineError, RunSpec};

/// Receives a streamed run's samples in time order (all of one event's
/// estimates after the event itself).
pub trait RunSink {
    /// A sample time of the simulation: truth, and the fix / IMU sample taken.
    fn on_event(&mut self, event: &SimEvent);
    /// Estimate `e` of estimator number `estimator` (spec order), with its
    /// diagnostics when the estimator has them.
    fn on_estimate(&mut self, estimator: usize, e: &Estimate, diag: Option<&CascadeDiagnostics>);
    /// [`RunSink::on_estimate`] with the truth it was scored against
    /// ([`Scored::truth`]): also right for an estimate that arrives after
    /// the streams. By default the truth is not used.
    fn on_scored_estimate(&mut self, estimator: usize, s: Scored<'_>) {
        self.on_estimate(estimator, s.estimate, s.diagnostics);
    }
}

/// A scored estimate as a [`RunSink`] receives it.
#[derive(Debug, Clone, Copy)]
pub struct Scored<'a> {
    /// The estimate.
    pub estimate: &'a Estimate,
    /// Its diagnostics, when the estimator has them.
    pub diagnostics: Option<&'a CascadeDiagnostics>,
    /// The truth it was scored against (`None` outside the truth track).
    pub truth: Option<&'a TruthSample>,
}

/// A sink that drops everything (metrics only).
#[derive(Debug, Default, Clone, Copy)]
pub struct NoSink;

impl RunSink for NoSink {
    fn on_event(&mut self, _: &SimEvent) {}
    fn on_estimate(&mut self, _: usize, _: &Estimate, _: Option<&CascadeDiagnostics>) {}
}

/// Two sinks fed the same samples (`vdbench run`'s CSV files and its
/// `--mcap` export); the second is optional.
pub struct Tee<'a> {
    first: &'a mut dyn RunSink,
    second: Option<&'a mut dyn RunSink>,
}

impl<'a> Tee<'a> {
    /// `first`, and `second` when there is one.
    pub fn new(first: &'a mut dyn RunSink, second: Option<&'a mut dyn RunSink>) -> Self {
        Self { first, second }
    }
}

impl RunSink for Tee<'_> {
    fn on_event(&mut self, event: &SimEvent) {
        self.first.on_event(event);
        if let Some(s) = self.second.as_mut() {
            s.on_event(event);
        }
    }

    fn on_estimate(&mut self, estimator: usize, e: &Estimate, diag: Option<&CascadeDiagnostics>) {
        self.first.on_estimate(estimator, e, diag);
        if let Some(s) = self.second.as_mut() {
            s.on_estimate(estimator, e, diag);
        }
    }

    fn on_scored_estimate(&mut self, estimator: usize, s: Scored<'_>) {
        self.first.on_scored_estimate(estimator, s);
        if let Some(second) = self.second.as_mut() {
            second.on_scored_estimate(estimator, s);
        }
    }
}

/// An estimator whose state went non-finite.
#[derive(Debug, Clone, PartialEq)]
pub struct Divergence {
    /// Output name of the estimator.
    pub estimator: String,
    /// Time of the first non-finite estimate \[s\].
    pub t_s: f64,
    /// Its state there: x, y (m), ψ (rad), u, v (m/s), r (rad/s).
    pub state: [f64; 6],
}

impl std::fmt::Display for Divergence {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let [x, y, psi, u, v, r] = self.state;
        write!(
            f,
            "estimator {} diverged at t = {} s: x = {x} m, y = {y} m, ψ = {psi} rad, \
             u = {u} m/s, v = {v} m/s, r = {r} rad/s (its metrics are NaN)",
            self.estimator, self.t_s
        )
    }
}

/// What a streamed run produced besides what went to the sink.
#[derive(Debug, Clone, PartialEq)]
pub struct StreamedRun {
    /// The metrics (all NaN for a diverged estimator).
    pub result: RunResult,
    /// Estimators whose state went non-finite, in spec order.
    pub diverged: Vec<Divergence>,
    /// Truth samples, GNSS fixes and IMU samples the simulation produced.
    pub counts: [usize; 3],
    /// Per estimator (spec order): its coverage with the gaps, and the
    /// metrics it never gave the input for.
    pub lanes: Vec<LaneReport>,
}

/// What a streamed run knows of one estimator beyond its metrics.
#[derive(Debug, Clone, PartialEq)]
pub struct LaneReport {
    /// Coverage and gaps (`None` for a failed or diverged estimator).
    pub coverage: Option<crate::coverage::Coverage>,
    /// Metrics that are NaN because their input was never given
    /// ([`MetricsAccumulator::not_estimated`]).
    pub not_estimated: Vec<&'static str>,
}

/// The output names of a spec's estimators, in order (`cascade`, then
/// `cascade#2` for a repeat), as [`StreamedRun::result`] names them.
pub fn output_names(spec: &RunSpec) -> Vec<String> {
    crate::spec::unique_names(spec.estimators.iter().map(|c| c.name()))
}

/// Checks the estimate's state against what the estimator gives: the
/// position always, and every other component that was finite in its first
/// estimate (a left-out column of an external estimator is NaN from the
/// start: not estimated, not diverged, issue 26). `given` is set at the
/// first estimate. An infinite value always diverges.
fn state_of(e: &Estimate, given: &mut Option<[bool; 6]>) -> Result<(), [f64; 6]> {
    let s = [e.x_m, e.y_m, e.psi_rad, e.u_mps, e.v_mps, e.r_radps];
    let mask = *given.get_or_insert_with(|| {
        let mut m = s.map(|v| !v.is_nan());
        (m[0], m[1]) = (true, true);
        m
    });
    if s.iter()
        .zip(mask)
        .all(|(v, m)| v.is_finite() || (!m && v.is_nan()))
    {
        Ok(())
    } else {
        Err(s)
    }
}

fn truth_is_finite(t: &TruthSample) -> bool {
    [
        t.x_m, t.y_m, t.psi_rad, t.u_mps, t.v_mps, t.r_radps, t.ax_mps2, t.ay_mps2,
    ]
    .iter()
    .all(|v| v.is_finite())
}

/// Truth at an estimate's time from the current simulation event: exact at
/// the event's time (within 1 ns, as the batch pipeline pairs them), else
/// linearly interpolated from the previous event.
struct StreamTruth {
    prev: Option<TruthSample>,
    cur: Option<TruthSample>,
}

impl StreamTruth {
    fn push(&mut self, t: TruthSample) {
        self.prev = self.cur.replace(t);
    }

    fn at(&self, t_s: f64) -> Option<TruthSample> {
        let cur = self.cur?;
        if (cur.t_s - t_s).abs() <= 1e-9 {
            return Some(cur);
        }
        let prev = self.prev?;
        (prev.t_s < t_s && t_s < cur.t_s).then(|| crate::spec::interpolate(&prev, &cur, t_s))
    }
}

/// One estimator's running state in a streamed run.
struct Lane {
    est: Box<dyn Estimator>,
    name: String,
    acc: MetricsAccumulator,
    diverged: Option<Divergence>,
    given: Option<[bool; 6]>,
    /// Times of its online estimates, kept for an estimator that may also
    /// answer late (its coverage is found at the end, on the IMU times).
    online_times: Option<Vec<f64>>,
}

impl Lane {
    /// Scores (and forwards) one estimate; stops the lane at a non-finite state.
    fn take(
        &mut self,
        e: &Estimate,
        diag: Option<&CascadeDiagnostics>,
        truth: Option<TruthSample>,
    ) -> bool {
        if self.diverged.is_some() {
            return false;
        }
        if let Err(state) = state_of(e, &mut self.given) {
            self.diverged = Some(Divergence {
                estimator: self.name.clone(),
                t_s: e.t_s,
                state,
            });
            return false;
        }
        if let Some(t) = truth {
            self.acc.push_diagnosed(e, diag, &t);
        }
        true
    }

    /// [`Lane::take`], and what it takes goes on to `sink` (as estimator
    /// `i`) and to the online times.
    fn take_into(
        &mut self,
        i: usize,
        e: &Estimate,
        diag: Option<&CascadeDiagnostics>,
        truth: Option<TruthSample>,
        sink: &mut dyn RunSink,
    ) -> bool {
        if !self.take(e, diag, truth) {
            return false;
        }
        let s = Scored {
            estimate: e,
            diagnostics: diag,
            truth: truth.as_ref(),
        };
        sink.on_scored_estimate(i, s);
        if let Some(t) = &mut self.online_times {
            t.push(e.t_s);
        }
        true
    }
}

/// Simulates `spec.scenario` with `seed` and runs every estimator on the
/// events as they are produced, in constant memory (see the module docs).
/// Metrics are bit-identical to [`crate::pipeline::run_once`] for estimators
/// that do not diverge.
pub fn run_streamed(
    spec: &RunSpec,
    seed: u64,
    sink: &mut dyn RunSink,
) -> Result<StreamedRun, PipelineError> {
    run_streamed_impl(spec, seed, sink, false)
}

/// [`run_streamed`] for a `--keep-going` sweep: an estimator that fails its
/// run ([`vdbench_estimator::Estimator::take_failure`]) does not fail the
/// run; it gets all-NaN metrics and a [`crate::metrics::RunFailure`] in
/// [`RunResult::failures`], and the other estimators' metrics are the very
/// bits [`run_streamed`] gives them (each lane is independent).
pub fn run_streamed_keep_going(
    spec: &RunSpec,
    seed: u64,
    sink: &mut dyn RunSink,
) -> Result<StreamedRun, PipelineError> {
    run_streamed_impl(spec, seed, sink, true)
}

/// One lane per estimator, built for this run (`run`: the seeded
/// context every estimator draws its randomness from).
fn build_lanes(
    spec: &RunSpec,
    names: Vec<String>,
    run: &vdbench_estimator::RunInfo,
    t0_s: f64,
) -> Result<Vec<Lane>, PipelineError> {
    spec.estimators
        .iter()
        .zip(names)
        .map(|(c, name)| {
            let est =
                c.try_build_for_run(&spec.noise, run)
                    .map_err(|source| PipelineError::Params {
                        estimator: c.name().to_string(),
                        source,
                    })?;
            Ok(Lane {
                est,
                name,
                acc: MetricsAccumulator::new(spec.metrics, t0_s),
                diverged: None,
                given: None,
                online_times: may_answer_late(c).then(Vec::new),
            })
        })
        .collect()
}

/// The coverage of the lanes that answer late, judged on the IMU times
/// (`grid`) once every estimate is in; then every lane's span ends at the
/// last truth sample.
fn end_coverage(lanes: &mut [Lane], grid: Option<&[f64]>, last_truth_s: f64) {
    for lane in lanes {
        if let Some(mut online) = lane.online_times.take() {
            online.sort_by(f64::total_cmp);
            let grid = grid.unwrap_or(&[]);
            crate::coverage::mark(grid.iter().copied(), &online, |t, hit| {
                lane.acc.sample(t, hit);
            });
        }
        lane.acc.end_span(last_truth_s);
    }
}

/// An estimator that failed its run (an external process that crashed,
/// hung or answered garbage) fails the run: its numbers mean nothing.
/// With `keep_going` only its own lane is marked: the failures, and which
/// lanes failed.
fn take_failures(
    lanes: &mut [Lane],
    keep_going: bool,
) -> Result<(Vec<crate::metrics::RunFailure>, Vec<bool>), PipelineError> {
    let mut failures = Vec::new();
    let mut failed = vec![false; lanes.len()];
    for (i, lane) in lanes.iter_mut().enumerate() {
        if let Some(message) = lane.est.take_failure() {
            if !keep_going {
                return Err(PipelineError::EstimatorFailed {
                    estimator: lane.name.clone(),
                    message,
                });
            }
            failed[i] = true;
            failures.push(crate::metrics::RunFailure {
                estimator: lane.name.clone(),
                message,
            });
        }
    }
    Ok((failures, failed))
}

fn run_streamed_impl(
    spec: &RunSpec,
    seed: u64,
    sink: &mut dyn RunSink,
    keep_going: bool,
) -> Result<StreamedRun, PipelineError> {
    // The scenario first, then the metrics: the batch pipeline's order.
    let simulation = Simulation::new(&spec.scenario, seed)?;
    spec.metrics.validate()?;
    let names = output_names(spec);
    // The simulation starts at t = 0 with a truth sample: the metrics' origin.
    let t0_s = 0.0;
    let run = crate::spec::seeded(seed);
    let mut lanes = build_lanes(spec, names, &run, t0_s)?;
    let mut gnss_acc = MetricsAccumulator::new(spec.metrics, t0_s);
    let mut truth = StreamTruth {
        prev: None,
        cur: None,
    };
    let mut counts = [0usize; 3];
    let mut kept: Option<Vec<TruthSample>> =
        spec.estimators.iter().any(may_answer_late).then(Vec::new);
    // The IMU times, the coverage grid of the estimators that answer late.
    let mut imu_times: Option<Vec<f64>> = kept.as_ref().map(|_| Vec::new());
    let mut last_truth_s = f64::NAN;
    for event in simulation {
        if !truth_is_finite(&event.truth) {
            return Err(PipelineError::TruthNotFinite { truth: event.truth });
        }
        truth.push(event.truth);
        last_truth_s = event.truth.t_s;
        if let Some(k) = &mut kept {
            k.push(event.truth);
        }
        sink.on_event(&event);
        counts[0] += 1;
        // Driver merge rule: a fix enters the iteration of the IMU sample at
        // its time (the simulator emits both in one event).
        if let Some(fix) = &event.gnss {
            counts[1] += 1;
            gnss_acc.push_gnss(fix, &event.truth);
            for lane in &mut lanes {
                lane.acc.push_gnss(fix, &event.truth);
                if lane.diverged.is_none() {
                    lane.est.on_gnss(fix);
                }
            }
        }
        if let Some(imu) = &event.imu {
            counts[2] += 1;
            if let Some(times) = &mut imu_times {
                times.push(imu.t_s);
            }
            for (i, lane) in lanes.iter_mut().enumerate() {
                if lane.diverged.is_some() {
                    continue;
                }
                let mut estimated = false;
                if let Some(e) = lane.est.on_imu(imu) {
                    // Copied out: `take_into` borrows the lane mutably.
                    let diag = lane.est.diagnostics().copied();
                    let t = truth.at(e.t_s);
                    estimated = lane.take_into(i, &e, diag.as_ref(), t, sink);
                }
                if lane.online_times.is_none() {
                    lane.acc.sample(imu.t_s, estimated);
                }
            }
        }
    }
    finish_offline(kept.as_deref(), &mut lanes, sink);
    end_coverage(&mut lanes, imu_times.as_deref(), last_truth_s);
    // An estimator that failed its run (an external process that crashed,
    // hung or answered garbage) fails the run: its numbers mean nothing.
    // With keep_going only its own lane is marked (NaN metrics, a failure).
    let (failures, failed) = take_failures(&mut lanes, keep_going)?;
    let gnss_rmse_m = gnss_acc.finish().gnss_rmse_m;
    let mut diverged = Vec::new();
    // A fresh vector of exactly the lanes' length, not `lanes.into_iter()
    // .map(..).collect()`: that collect reuses the lanes' buffer in place
    // (a `Lane` is several times an output pair) and the sweep keeps this
    // vector for every run — 1.1 KiB more per run with two estimators
    // (issue 12; `retained_bytes_per_run_are_the_metric_payload`).
    let mut per_estimator = Vec::with_capacity(lanes.len());
    let mut reports = Vec::with_capacity(lanes.len());
    for (lane, failed) in lanes.into_iter().zip(failed) {
        let ok = !failed && lane.diverged.is_none();
        reports.push(LaneReport {
            coverage: lane.acc.coverage().filter(|_| ok),
            not_estimated: if ok {
                lane.acc.not_estimated()
            } else {
                Vec::new()
            },
        });
        per_estimator.push(match lane.diverged {
            _ if failed => (lane.name, Metrics::nan()),
            Some(d) => {
                diverged.push(d);
                (lane.name, Metrics::nan())
            }
            None => (lane.name, lane.acc.finish()),
        });
    }
    Ok(StreamedRun {
        result: RunResult {
            gnss_rmse_m,
            per_estimator,
            failures,
        },
        diverged,
        counts,
        lanes: reports,
    })
}

/// Estimators that may emit late (at `finish`): the offline ones (the
/// registry says which), and estimators from outside the crate (an external
/// process answers asynchronously), so their estimates are scored too.
fn may_answer_late(c: &vdbench_estimator::EstimatorConfig) -> bool {
    c.is_offline() || matches!(c, vdbench_estimator::EstimatorConfig::Custom(_))
}

/// Collects what offline estimators emit at the end of the streams and
/// scores it against the kept truth track (their estimates are in time
/// order, at sample times of the same run).
fn finish_offline(kept: Option<&[TruthSample]>, lanes: &mut [Lane], sink: &mut dyn RunSink) {
    for (i, lane) in lanes.iter_mut().enumerate() {
        if lane.diverged.is_some() {
            continue;
        }
        let late = lane.est.finish();
        if late.is_empty() {
            continue;
        }
        let diags = lane.est.take_finish_diagnostics();
        // Only ins-rts and custom estimators emit late, and their truth is
        // kept; anything else would stay unscored (NaN metrics, which
        // `vdbench run` refuses to call a success).
        let track = kept.unwrap_or(&[]);
        let mut cursor = crate::spec::TruthCursor::new(track);
        for (k, e) in late.iter().enumerate() {
            if !lane.take_into(i, e, diags.get(k), cursor.at(e.t_s), sink) {
                break;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use vdbench_types::{GnssFix, ImuSample};

    /// Emits x = t until t = 1 s, then NaN.
    struct Blows;

    impl Estimator for Blows {
        fn name(&self) -> &str {
            "blows"
        }
        fn on_gnss(&mut self, _: &GnssFix) {}
        fn on_imu(&mut self, imu: &ImuSample) -> Option<Estimate> {
            let mut e = Estimate::nan(imu.t_s);
            let x = if imu.t_s < 1.0 { imu.t_s } else { f64::NAN };
            (e.x_m, e.y_m, e.psi_rad, e.u_mps, e.v_mps, e.r_radps) = (x, 0.0, 0.0, 0.0, 0.0, 0.0);
            Some(e)
        }
    }

    #[test]
    fn a_non_finite_state_stops_the_lane_with_time_and_state() {
        let mut lane = Lane {
            est: Box::new(Blows),
            name: "blows".into(),
            acc: MetricsAccumulator::new(crate::MetricsConfig::default(), 0.0),
            diverged: None,
            given: None,
            online_times: None,
        };
        let truth = TruthSample::default();
        let mut taken = 0;
        for k in 0..40 {
            let imu = ImuSample {
                t_s: f64::from(k) * 0.05,
                psi_rad: 0.0,
                r_radps: 0.0,
                ax_mps2: 0.0,
                ay_mps2: 0.0,
                imu3d: None,
            };
            if let Some(e) = lane.est.on_imu(&imu) {
                taken += usize::from(lane.take(&e, None, Some(truth)));
            }
        }
        assert_eq!(taken, 20, "t = 0 … 0.95 s are scored, nothing after");
        let d = lane.diverged.expect("diverged");
        assert_eq!(d.t_s, 1.0);
        assert!(d.state[0].is_nan() && d.state[1] == 0.0);
        assert!(d
            .to_string()
            .starts_with("estimator blows diverged at t = 1 s: x = NaN m"));
    }

    #[test]
    fn truth_between_events_is_interpolated_and_outside_is_none() {
        let mut st = StreamTruth {
            prev: None,
            cur: None,
        };
        let ts = |t_s: f64, x_m: f64| TruthSample {
            t_s,
            x_m,
            ..TruthSample::default()
        };
        assert!(st.at(0.0).is_none());
        st.push(ts(0.0, 0.0));
        assert_eq!(st.at(0.0).map(|t| t.x_m), Some(0.0));
        st.push(ts(1.0, 10.0));
        assert_eq!(st.at(0.25).map(|t| t.x_m), Some(2.5));
        assert_eq!(st.at(1.0 + 1e-12).map(|t| t.x_m), Some(10.0));
        assert!(st.at(1.5).is_none() && st.at(-0.5).is_none());
    }
}
