//! The three thesis scenarios of SPEC §7 as plain values, for tests,
//! examples and benchmarks that drive the simulator without a TOML file.
//!
//! They equal `scenarios/straight.toml`, `scenarios/forward_backward_forward.toml`
//! and `scenarios/circle.toml` (the CLI's tests check that the files load to
//! these values).
use crate::{ForcingSegment, SimScenario, SimSettings};

/// A body-frame forcing segment: surge and sway force, yaw moment on
/// [`t_start_s`, `t_end_s`).
pub fn segment(t_start_s: f64, t_end_s: f64, fx_n: f64, fy_n: f64, mz_nm: f64) -> ForcingSegment {
    ForcingSegment {
        t_start_s,
        t_end_s,
        fx_n,
        fy_n,
        mz_nm,
    }
}

/// A body-frame forcing segment with no sway force.
pub fn surge_and_yaw(t_start_s: f64, t_end_s: f64, fx_n: f64, mz_nm: f64) -> ForcingSegment {
    segment(t_start_s, t_end_s, fx_n, 0.0, mz_nm)
}

/// Straight: Fx = 20 N on [0, 60) s, 60 s (the [`SimScenario`] default).
pub fn straight() -> SimScenario {
    SimScenario::default()
}

/// Straight's 20 N surge held over a whole run of `duration_s`,
/// integrated at `dt_s`: the short or finely stepped straight runs of
/// tests, memory probes and benchmarks.
pub fn straight_for(duration_s: f64, dt_s: f64) -> SimScenario {
    SimScenario {
        forcing: vec![surge_and_yaw(0.0, duration_s, 20.0, 0.0)],
        sim: SimSettings { dt_s, duration_s },
        ..SimScenario::default()
    }
}

/// Straight's 20 N surge over a run of `duration_s` cut into `n` equal
/// forcing segments (segment k on [k·len, (k+1)·len), len = duration / n):
/// the same motion as one segment, with `n − 1` boundaries to walk, for the
/// benchmarks of the simulator's and the floor's cost per piece.
pub fn straight_in_segments(duration_s: f64, n: usize) -> SimScenario {
    let len_s = duration_s / n as f64;
    let mut scenario = SimScenario::default();
    scenario.sim.duration_s = duration_s;
    scenario.forcing = (0..n)
        .map(|k| surge_and_yaw(k as f64 * len_s, (k + 1) as f64 * len_s, 20.0, 0.0))
        .collect();
    scenario
}

/// Forward-backward-forward: Fx = +20, −20, +20 N over 0–15, 15–30, 30–45 s;
/// 45 s (the forcing ends there and the thesis describes no coasting).
pub fn forward_backward_forward() -> SimScenario {
    SimScenario {
        forcing: vec![
            surge_and_yaw(0.0, 15.0, 20.0, 0.0),
            surge_and_yaw(15.0, 30.0, -20.0, 0.0),
            surge_and_yaw(30.0, 45.0, 20.0, 0.0),
        ],
        sim: SimSettings {
            duration_s: 45.0,
            ..SimSettings::default()
        },
        ..SimScenario::default()
    }
}

/// Circle: Fx = 20 N and Mz = 1 N·m on [0, 60) s, 60 s.
pub fn circle() -> SimScenario {
    SimScenario {
        forcing: vec![surge_and_yaw(0.0, 60.0, 20.0, 1.0)],
        ..SimScenario::default()
    }
}

/// The three, named as their scenario files.
pub fn thesis_scenarios() -> [(&'static str, SimScenario); 3] {
    [
        ("straight", straight()),
        ("forward_backward_forward", forward_backward_forward()),
        ("circle", circle()),
    ]
}
