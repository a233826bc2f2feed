//! The thesis figures of SPEC §8: [`FIGURES`] is the table — thesis figure
//! number, file stem, scenario file, the `--set`-style overrides that make
//! the thesis's variant (GNSS 2/4/8 Hz, n = 4/8/16, β = 1.35, the binary
//! GNSS profile, the unmitigated and the synchronised staircase) and the
//! figure kind — and [`draw`] draws one from its scenario and run. The
//! `vdbench reproduce` command (crates/cli) loads each variant through the
//! config API, so it is validated exactly as a user's `vdbench run --set …`
//! would be, runs it and calls [`draw`].
//!
//! **Decision (GNSS noise of Figs 7, 8):** at the scenario's σ = 2.5 m the
//! fixes scatter more than the vehicle moves between two of them (2 m), so
//! the staircase the figures are about drowns in noise. Figs 7 and 8 use
//! σ = 0.25 m (stated in their captions) so that the effect of holding a
//! 1 Hz fix is visible; every other figure uses the scenario's σ.
//!
//! **Decision (β for the circle):** the thesis says it keeps β = 1.35 "in the
//! simulations going forward" after Fig 24, so Figs 25–30 use β = 1.35 too;
//! the caption of every figure states its β.

use std::path::Path;

pub mod sequence;

use vdbench_estimator::cascade::CascadeParams;
use vdbench_estimator::SensorNoise;
use vdbench_plot::FigureFiles;
use vdbench_sweep::pipeline::RunTraces;

use crate::figures::{self, FigureError, RunView, FBF, STRAIGHT};
pub use crate::figures::{FigureKind, FigureSpec};

const CIRCLE: &str = "circle.toml";
const BETA: &str = concat!(vdbench_estimator::cascade_beta_key!(), "=1.35");
/// The staircase window: steady surge (2 m/s after ~10 s), ten fixes.
const STAIRS: (f64, f64) = (20.0, 30.0);

/// Every thesis figure `reproduce` draws (SPEC §8), in thesis order.
pub const FIGURES: &[FigureSpec] = &[
    FigureSpec {
        number: 7,
        stem: "fig07_straight_staircase_unmitigated",
        scenario_file: STRAIGHT,
        overrides: &[
            "gnss.sigma_m=0.25",
            "estimators.cascade.gnss_gain.kind=\"none\"",
        ],
        kind: FigureKind::Staircase {
            t_start_s: STAIRS.0,
            t_end_s: STAIRS.1,
        },
        shows: "unmitigated 1 Hz GNSS reused every iteration (staircase)",
    },
    FigureSpec {
        number: 8,
        stem: "fig08_straight_staircase_synchronised",
        scenario_file: STRAIGHT,
        overrides: &[
            "gnss.sigma_m=0.25",
            "estimators.cascade.gnss_gain.kind=\"none\"",
            "estimators.cascade.rate=\"gnss\"",
        ],
        kind: FigureKind::Staircase {
            t_start_s: STAIRS.0,
            t_end_s: STAIRS.1,
        },
        shows: "update synchronisation: the filter iterates only on fixes",
    },
    FigureSpec {
        number: 9,
        stem: "fig09_gain_profile",
        scenario_file: STRAIGHT,
        overrides: &[],
        kind: FigureKind::Gain,
        shows: "sliding adaptive covariance gain G(Δt), one 1 s GNSS interval",
    },
    FigureSpec {
        number: 11,
        stem: "fig11_straight_map",
        scenario_file: STRAIGHT,
        overrides: &[],
        kind: FigureKind::Map,
        shows: "map frame top-down view",
    },
    FigureSpec {
        number: 12,
        stem: "fig12_straight_body",
        scenario_file: STRAIGHT,
        overrides: &[],
        kind: FigureKind::Body,
        shows: "body-frame states",
    },
    FigureSpec {
        number: 13,
        stem: "fig13_straight_hybrid",
        scenario_file: STRAIGHT,
        overrides: &[],
        kind: FigureKind::Hybrid,
        shows: "hybrid-frame states",
    },
    FigureSpec {
        number: 14,
        stem: "fig14_straight_body_gnss2hz",
        scenario_file: STRAIGHT,
        overrides: &["gnss.rate_hz=2"],
        kind: FigureKind::Body,
        shows: "body-frame states, GNSS at 2 Hz",
    },
    FigureSpec {
        number: 15,
        stem: "fig15_straight_body_gnss4hz",
        scenario_file: STRAIGHT,
        overrides: &["gnss.rate_hz=4"],
        kind: FigureKind::Body,
        shows: "body-frame states, GNSS at 4 Hz",
    },
    FigureSpec {
        number: 16,
        stem: "fig16_straight_body_gnss8hz",
        scenario_file: STRAIGHT,
        overrides: &["gnss.rate_hz=8"],
        kind: FigureKind::Body,
        shows: "body-frame states, GNSS at 8 Hz",
    },
    FigureSpec {
        number: 17,
        stem: "fig17_straight_body_n4",
        scenario_file: STRAIGHT,
        overrides: &["estimators.cascade.n=4"],
        kind: FigureKind::Body,
        shows: "body-frame states, n = 4",
    },
    FigureSpec {
        number: 18,
        stem: "fig18_straight_body_n8",
        scenario_file: STRAIGHT,
        overrides: &["estimators.cascade.n=8"],
        kind: FigureKind::Body,
        shows: "body-frame states, n = 8",
    },
    FigureSpec {
        number: 19,
        stem: "fig19_straight_body_n16",
        scenario_file: STRAIGHT,
        overrides: &["estimators.cascade.n=16"],
        kind: FigureKind::Body,
        shows: "body-frame states, n = 16",
    },
    FigureSpec {
        number: 20,
        stem: "fig20_fbf_map",
        scenario_file: FBF,
        overrides: &[],
        kind: FigureKind::Map,
        shows: "map frame top-down view",
    },
    FigureSpec {
        number: 21,
        stem: "fig21_fbf_body",
        scenario_file: FBF,
        overrides: &[],
        kind: FigureKind::Body,
        shows: "body-frame states",
    },
    FigureSpec {
        number: 22,
        stem: "fig22_fbf_hybrid",
        scenario_file: FBF,
        overrides: &[],
        kind: FigureKind::Hybrid,
        shows: "hybrid-frame states",
    },
    FigureSpec {
        number: 23,
        stem: "fig23_fbf_body_beta135",
        scenario_file: FBF,
        overrides: &[BETA],
        kind: FigureKind::Body,
        shows: "body-frame states, open-loop velocity bias β = 1.35",
    },
    FigureSpec {
        number: 24,
        stem: "fig24_straight_body_beta135",
        scenario_file: STRAIGHT,
        overrides: &[BETA],
        kind: FigureKind::Body,
        shows: "body-frame states, open-loop velocity bias β = 1.35",
    },
    FigureSpec {
        number: 25,
        stem: "fig25_circle_map",
        scenario_file: CIRCLE,
        overrides: &[BETA],
        kind: FigureKind::Map,
        shows: "map frame top-down view",
    },
    FigureSpec {
        number: 26,
        stem: "fig26_circle_body",
        scenario_file: CIRCLE,
        overrides: &[BETA],
        kind: FigureKind::Body,
        shows: "body-frame states",
    },
    FigureSpec {
        number: 27,
        stem: "fig27_circle_hybrid",
        scenario_file: CIRCLE,
        overrides: &[BETA],
        kind: FigureKind::Hybrid,
        shows: "hybrid-frame states",
    },
    FigureSpec {
        number: 28,
        stem: "fig28_circle_binary_map",
        scenario_file: CIRCLE,
        overrides: &[BETA, "estimators.cascade.gnss_gain.kind=\"binary\""],
        kind: FigureKind::Map,
        shows: "map frame top-down view, binary GNSS covariance profile",
    },
    FigureSpec {
        number: 29,
        stem: "fig29_circle_binary_body",
        scenario_file: CIRCLE,
        overrides: &[BETA, "estimators.cascade.gnss_gain.kind=\"binary\""],
        kind: FigureKind::Body,
        shows: "body-frame states, binary GNSS covariance profile",
    },
    FigureSpec {
        number: 30,
        stem: "fig30_circle_binary_hybrid",
        scenario_file: CIRCLE,
        overrides: &[BETA, "estimators.cascade.gnss_gain.kind=\"binary\""],
        kind: FigureKind::Hybrid,
        shows: "hybrid-frame states, binary GNSS covariance profile",
    },
];

/// The estimators a figure run needs: the cascade and its comparison
/// (skipping the others keeps `reproduce` fast).
pub const RUN_ESTIMATORS: &str = "estimators.run=[\"cascade\", \"ins-ekf\"]";

/// `only` asked for a figure number that is not in [`FIGURES`].
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("no reproducible thesis figure {number}; available: {available}")]
pub struct UnknownFigure {
    /// The number asked for.
    pub number: u32,
    /// The numbers in [`FIGURES`], comma separated.
    pub available: String,
}

/// The specs `only` selects, in table order; an unknown number is an error.
pub fn select(only: Option<&[u32]>) -> Result<Vec<&'static FigureSpec>, UnknownFigure> {
    let Some(only) = only else {
        return Ok(FIGURES.iter().collect());
    };
    if let Some(&number) = only
        .iter()
        .find(|n| !FIGURES.iter().any(|f| f.number == **n))
    {
        let available: Vec<String> = FIGURES.iter().map(|f| f.number.to_string()).collect();
        return Err(UnknownFigure {
            number,
            available: available.join(", "),
        });
    }
    Ok(FIGURES
        .iter()
        .filter(|f| only.contains(&f.number))
        .collect())
}

/// What a figure is drawn from: its scenario (as loaded, with the
/// figure's overrides) and, except for the gain figure, its run.
#[derive(Debug, Clone, Copy)]
pub struct FigureSource<'a> {
    /// Scenario name (for the caption).
    pub scenario_name: &'a str,
    /// The cascade's parameters.
    pub cascade: &'a CascadeParams,
    /// The sensor noise the estimators assume (rates, σ's).
    pub noise: &'a SensorNoise,
    /// The run (`None` for [`FigureKind::Gain`]).
    pub traces: Option<&'a RunTraces>,
}

/// Draws one figure from its scenario and run into `base` (`.png`, `.svg`).
pub fn draw(
    spec: &FigureSpec,
    src: &FigureSource<'_>,
    base: &Path,
    seed: u64,
) -> Result<FigureFiles, FigureError> {
    let cascade = src.cascade;
    let noise = src.noise;
    let what = format!("Fig {}: {}", spec.number, spec.shows);
    let caption = figures::caption(&what, src.scenario_name, cascade, noise, seed);
    let Some(traces) = src.traces else {
        return figures::gain_profile(
            base,
            &caption,
            &cascade.gnss_gain,
            1.0 / noise.gnss_rate_hz,
            noise.imu_rate_hz,
        );
    };
    let view = run_view(traces, &caption);
    match spec.kind {
        FigureKind::Map => figures::map_view(base, &view),
        FigureKind::Body => figures::body_states(base, &view),
        FigureKind::Hybrid => figures::hybrid_states(base, &view),
        FigureKind::Staircase { t_start_s, t_end_s } => {
            figures::staircase(base, &view, (t_start_s, t_end_s))
        }
        FigureKind::Gain => figures::gain_profile(
            base,
            &caption,
            &cascade.gnss_gain,
            1.0 / noise.gnss_rate_hz,
            noise.imu_rate_hz,
        ),
    }
}

/// The view of a run every figure (and its readings) is drawn from.
fn run_view<'a>(traces: &'a RunTraces, caption: &'a str) -> RunView<'a> {
    RunView {
        truth: &traces.sim.truth,
        gnss: &traces.sim.gnss,
        imu: &traces.sim.imu,
        estimates: &traces.estimates,
        caption,
    }
}

/// The numbers read off figure `spec` ([`figures::readings::plan`]),
/// computed from the same run [`draw`] plots; none for the gain figure.
pub fn readings(spec: &FigureSpec, src: &FigureSource<'_>) -> Vec<figures::readings::Reading> {
    match src.traces {
        Some(traces) => figures::readings::figure_readings(spec, &run_view(traces, "")),
        None => Vec::new(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_table_covers_spec_section_8_once_each() {
        let numbers: Vec<u32> = FIGURES.iter().map(|f| f.number).collect();
        let want: Vec<u32> = [7, 8, 9].into_iter().chain(11..=30).collect();
        assert_eq!(numbers, want);
        for f in FIGURES {
            assert!(
                f.stem.starts_with(&format!("fig{:02}_", f.number)),
                "{}",
                f.stem
            );
            assert!(
                f.stem
                    .chars()
                    .all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '_'),
                "{}",
                f.stem
            );
        }
        let mut stems: Vec<&str> = FIGURES.iter().map(|f| f.stem).collect();
        stems.sort_unstable();
        stems.dedup();
        assert_eq!(stems.len(), FIGURES.len());
    }

    #[test]
    fn only_selects_in_table_order_and_rejects_unknown_numbers() {
        let s = select(Some(&[13, 11])).expect("known");
        assert_eq!(s.iter().map(|f| f.number).collect::<Vec<_>>(), [11, 13]);
        match select(Some(&[11, 10])) {
            Err(UnknownFigure { number, available }) => {
                assert_eq!(number, 10);
                assert!(available.starts_with("7, 8, 9, 11,"), "{available}");
            }
            other => panic!("expected UnknownFigure, got {other:?}"),
        }
        assert_eq!(select(None).expect("all").len(), 23);
    }
}
