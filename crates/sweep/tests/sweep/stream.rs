//! The streamed run (constant memory) against the batch pipeline: the same
//! metrics and the same estimates, bit for bit, for every estimator.

use vdbench_estimator::EstimatorConfig;
use vdbench_sim::{presets, simulate, GaussMarkovParams, Outage, OutlierParams, SimEvent};
use vdbench_sweep::{run_once_with_traces, run_streamed, MetricsConfig, RunSink, RunSpec};
use vdbench_types::{CascadeDiagnostics, Estimate, Trace};

/// Records everything a streamed run hands out.
#[derive(Default)]
struct Recorder {
    events: Vec<SimEvent>,
    estimates: Vec<Trace>,
}

impl RunSink for Recorder {
    fn on_event(&mut self, event: &SimEvent) {
        self.events.push(*event);
    }
    fn on_estimate(&mut self, estimator: usize, e: &Estimate, d: Option<&CascadeDiagnostics>) {
        if self.estimates.len() <= estimator {
            self.estimates.resize(estimator + 1, Trace::default());
        }
        self.estimates[estimator].push(e, d);
    }
}

fn all_four() -> Vec<EstimatorConfig> {
    vec![
        EstimatorConfig::Cascade(Default::default()),
        EstimatorConfig::NaiveCa(Default::default()),
        EstimatorConfig::InsEkf(Default::default()),
        EstimatorConfig::InsRts(Default::default()),
    ]
}

fn same_as_batch(spec: &RunSpec, seed: u64) {
    let batch = run_once_with_traces(spec, seed).expect("batch");
    let mut rec = Recorder::default();
    let streamed = run_streamed(spec, seed, &mut rec).expect("streamed");
    assert!(streamed.diverged.is_empty());
    // Debug prints the shortest round-trip decimal: equal text = equal bits
    // (and NaN == NaN, which `==` on the structs would deny).
    assert_eq!(
        format!("{:?}", streamed.result),
        format!("{:?}", batch.result),
        "metrics, bit for bit"
    );
    let sim = simulate(&spec.scenario, seed).unwrap();
    assert_eq!(
        streamed.counts,
        [sim.truth.len(), sim.gnss.len(), sim.imu.len()]
    );
    let truth: Vec<_> = rec.events.iter().map(|e| e.truth).collect();
    assert_eq!(truth, sim.truth);
    let gnss: Vec<_> = rec.events.iter().filter_map(|e| e.gnss).collect();
    assert_eq!(gnss, sim.gnss);
    for (i, (name, trace)) in batch.estimates.iter().enumerate() {
        assert_eq!(
            format!("{:?}", rec.estimates[i]),
            format!("{trace:?}"),
            "estimates of {name}"
        );
    }
}

#[test]
fn streamed_run_equals_batch_on_the_thesis_scenarios() {
    for (name, mut scenario) in presets::thesis_scenarios() {
        scenario.sim.duration_s = 20.0;
        let spec = RunSpec::matched(scenario, all_four(), MetricsConfig::default());
        same_as_batch(&spec, 3);
        let _ = name;
    }
}

#[test]
fn streamed_run_equals_batch_with_every_sensor_extra() {
    let mut s = presets::circle();
    s.sim.duration_s = 25.0;
    s.gnss.outages.push(Outage {
        t_start_s: 5.0,
        t_end_s: 12.5,
    });
    s.gnss.gauss_markov = Some(GaussMarkovParams::default());
    s.gnss.outliers = Some(OutlierParams {
        probability: 0.2,
        magnitude_m: 30.0,
    });
    s.gnss.rate_hz = 3.0; // fix times between IMU samples: interpolated truth
    let spec = RunSpec::matched(s, all_four(), MetricsConfig::default());
    same_as_batch(&spec, 11);
}
