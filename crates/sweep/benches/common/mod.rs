//! The three thesis scenarios (SPEC §7) as sweep specs, shared by the sweep
//! benches. Mirrors `scenarios/{straight,forward_backward_forward,circle}.toml`
//! (forcing, duration and steady-state window; everything else default).

use vdbench_estimator::EstimatorConfig;
use vdbench_sim::{ForcingSegment, SimScenario, SimSettings};
use vdbench_sweep::engine::{Cell, Grid};
use vdbench_sweep::{MetricsConfig, RunSpec};

use vdbench_sim::presets::surge_and_yaw as segment;

/// `(name, forcing, duration [s], steady-state window [s])` of one scenario.
type ScenarioRow = (&'static str, Vec<ForcingSegment>, f64, (f64, f64));

/// The rows of the three thesis scenarios.
fn scenarios() -> Vec<ScenarioRow> {
    vec![
        (
            "straight",
            vec![segment(0.0, 60.0, 20.0, 0.0)],
            60.0,
            (20.0, 60.0),
        ),
        (
            "forward_backward_forward",
            vec![
                segment(0.0, 15.0, 20.0, 0.0),
                segment(15.0, 30.0, -20.0, 0.0),
                segment(30.0, 45.0, 20.0, 0.0),
            ],
            45.0,
            (8.0, 15.0),
        ),
        (
            "circle",
            vec![segment(0.0, 60.0, 20.0, 1.0)],
            60.0,
            (20.0, 60.0),
        ),
    ]
}

/// One cell per thesis scenario, each running the cascade and `ins-ekf`
/// with their defaults on the scenario's true sensor noise.
pub fn thesis_grid() -> Grid {
    let cells = scenarios()
        .into_iter()
        .map(|(name, forcing, duration_s, window)| {
            let scenario = SimScenario {
                forcing,
                sim: SimSettings {
                    duration_s,
                    ..SimSettings::default()
                },
                ..SimScenario::default()
            };
            let spec = RunSpec::matched(
                scenario,
                vec![
                    EstimatorConfig::Cascade(Default::default()),
                    EstimatorConfig::InsEkf(Default::default()),
                ],
                MetricsConfig {
                    warmup_s: 0.0,
                    steady_state_window_s: Some(window),
                },
            );
            Cell {
                params: vec![("scenario".to_string(), name.to_string())],
                spec,
            }
        })
        .collect();
    Grid { cells }
}
