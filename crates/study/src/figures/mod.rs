//! Thesis-style figures assembled from one run's traces (SPEC §8).
//!
//! The plot crate draws labelled series and knows nothing of estimators;
//! this module decides *what* each thesis figure shows and turns the
//! simulator's truth, the sensor streams and the estimates into series:
//!
//! * [`map_view`] — top-down map (Figs 11, 20, 25, 28): truth black dashed,
//!   GNSS red markers, the cascade green, `ins-ekf` blue; equal axes;
//! * [`body_states`] — the body filter's 3×3 grid (Figs 12, 14–19, 21,
//!   23, 24, 26, 29): rows x, y, ψ; columns position, velocity,
//!   acceleration;
//! * [`hybrid_states`] — the hybrid filter's 3×2 grid (Figs 13, 22, 27,
//!   30): rows x_m, y_m, ψ; columns position, velocity;
//! * [`gain_profile`] — the sliding covariance gain G(Δt) over one GNSS
//!   interval (Fig 9);
//! * [`staircase`] — position and velocity over a few seconds, to show the
//!   staircase of an unmitigated held 1 Hz fix (Fig 7) or its absence under
//!   update synchronisation (Fig 8);
//! * [`readings`] — the numbers results/README.md quotes from the figures,
//!   computed from the plotted series (`<out>/figures/readings.md`).
//!
//! What "truth" means where the estimate lives in a frame the simulator
//! does not have:
//!
//! * **Body-frame position x_r, y_r** ([`truth_body_positions`]): the
//!   cascade's discrete-time body frame (SPEC §3.2) re-anchors at every fix:
//!   b_i = b_{i−1} + R(ψ_ref)ᵀ(p_i − p_{i−1}), with its origin b_0 = 0 at
//!   the *first fix* (a noisy point, not the vehicle's true start). Its
//!   truth is the same recursion on noise-free data — the true map
//!   positions at the fix times rotated by the *true* heading at the
//!   previous fix — started from where the vehicle truly is in that frame,
//!   b_true,0 = R(ψ_0)ᵀ(p(t_0) − p̃_0) (p̃_0 the first fix); between two
//!   fixes, b(t) = b_{i−1} + R(ψ_{i−1})ᵀ(p(t) − p_{i−1}). The plotted
//!   measurement minus truth is then the sensor noise alone (no constant
//!   offset from the first fix's error).
//! * **Yaw acceleration α**: the simulator does not output ṙ; its truth is
//!   the central difference of the true yaw rate ([`truth_yaw_accel`]).
//! * **Accelerations a_x, a_y**: the true body specific force (what a
//!   perfect accelerometer reads), which is what the body filter's
//!   acceleration states estimate (SPEC §2, §3.6).

use std::f64::consts::PI;
use std::path::Path;

pub mod readings;

use vdbench_estimator::cascade::{body, CascadeParams, IterationRate};
use vdbench_estimator::gain::{GainProfile, ProfileKind};
use vdbench_estimator::SensorNoise;
use vdbench_plot::{
    break_at_jumps, grid_figure, line_figure, map_figure, step_points, FigureFiles, Mark, Panel,
    PlotError, Series, SeriesStyle, GRID_SIZE_PX, LINE_SIZE_PX, MAP_SIZE_PX,
};
use vdbench_types::TruthSample;
use vdbench_types::{body_from_map, CascadeDiagnostics, Estimate, GnssFix, ImuSample, Trace};

/// The estimator drawn as the estimate under test (green line).
pub const PRIMARY_ESTIMATOR: &str = "cascade";
/// The estimator drawn for comparison (blue line) where it is present.
pub const SECONDARY_ESTIMATOR: &str = "ins-ekf";

/// Size of a [`body_states`] figure (3×3 panels).
pub const BODY_SIZE_PX: (u32, u32) = GRID_SIZE_PX;
/// Size of a [`hybrid_states`] figure (3×2 panels).
pub const HYBRID_SIZE_PX: (u32, u32) = (1300, 1100);
/// Size of a [`map_view`] figure of a compact path (the circle).
pub const MAP_VIEW_SIZE_PX: (u32, u32) = MAP_SIZE_PX;
/// Size of a [`map_view`] figure of an elongated path (straight,
/// forward-backward-forward), see [`map_size_for`].
pub const MAP_WIDE_SIZE_PX: (u32, u32) = (1400, 700);
/// Size of a [`gain_profile`] figure.
pub const GAIN_SIZE_PX: (u32, u32) = LINE_SIZE_PX;
/// Size of a [`staircase`] figure (1×2 panels).
pub const STAIRCASE_SIZE_PX: (u32, u32) = (1500, 650);

/// Step of the fine-grained G(Δt) curve of [`gain_profile`] \[s\]; the
/// ramps' half lives are 15 ms and 10 ms at 1 Hz, so 1 ms resolves them.
pub const GAIN_FINE_STEP_S: f64 = 0.001;

/// Colour of the held-fix staircase line of [`staircase`] (a light red, so
/// that it reads as "the measurement, held" beside the red fix markers).
const HELD_FIX_RGB: (u8, u8, u8) = (240, 150, 150);

/// Heading lines are broken where consecutive values differ by more than
/// this \[rad\] (a wrap at ±π, SPEC §1), instead of drawing a vertical line.
const HEADING_WRAP_JUMP_RAD: f64 = PI;

/// Times closer than this are the same sample time \[s\] (as the simulator's
/// `truth_at`).
const SAME_TIME_S: f64 = 1e-9;

/// One run's traces, as the figure functions read them.
#[derive(Debug, Clone, Copy)]
pub struct RunView<'a> {
    /// The true state at every sensor sample time, sorted by time.
    pub truth: &'a [TruthSample],
    /// The GNSS fixes the estimators saw.
    pub gnss: &'a [GnssFix],
    /// The IMU samples the estimators saw.
    pub imu: &'a [ImuSample],
    /// `(estimator name, its estimates and diagnostics)`;
    /// [`PRIMARY_ESTIMATOR`] must be among them, [`SECONDARY_ESTIMATOR`] is
    /// drawn where present.
    pub estimates: &'a [(String, Trace)],
    /// Caption above the panels: scenario, estimator settings and seed
    /// (see [`caption`]).
    pub caption: &'a str,
}

/// Why a figure could not be assembled.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum FigureError {
    /// The figure needs an estimator the run did not include.
    #[error("the figure needs estimator `{needed}`, but the run has only [{}]", available.join(", "))]
    MissingEstimator {
        /// The estimator name the figure needs.
        needed: &'static str,
        /// The estimators the run has.
        available: Vec<String>,
    },
    /// The estimator produced no estimate at all (it never initialised:
    /// e.g. no GNSS fix, or invalid parameters).
    #[error("estimator `{estimator}` produced no estimates")]
    NoEstimates {
        /// The estimator name.
        estimator: String,
    },
    /// A body-frame figure needs the cascade's diagnostics (body state,
    /// pseudo-measurements), and these estimates have none.
    #[error("estimator `{estimator}` has no cascade diagnostics for the body-frame figure")]
    NoDiagnostics {
        /// The estimator name.
        estimator: String,
    },
    /// A [`gain_profile`] request with a period or rate that is not finite
    /// and > 0.
    #[error("gain figure: {field} = {value} must be finite and > 0")]
    InvalidRate {
        /// `"gnss_period_s"` or `"iteration_rate_hz"`.
        field: &'static str,
        /// The rejected value.
        value: f64,
    },
    /// A [`gain_profile`] whose period and rate need more than
    /// [`MAX_GAIN_POINTS`] samples.
    #[error("gain figure: {points} samples needed, at most {MAX_GAIN_POINTS} are drawn")]
    TooManyGainPoints {
        /// Samples the request needs.
        points: f64,
    },
    /// A [`staircase`] window that is not finite with start < end.
    #[error("staircase window {t_start_s}..{t_end_s} s is not a finite interval with start < end")]
    InvalidWindow {
        /// Window start \[s\].
        t_start_s: f64,
        /// Window end \[s\].
        t_end_s: f64,
    },
    /// The plot crate refused or failed to draw.
    #[error(transparent)]
    Plot(#[from] PlotError),
}

/// The caption of a figure: what it shows, the scenario, the cascade's
/// settings, the sensors and the seed, e.g.
/// `"Fig 12 — straight: body-frame states | cascade n = 2, β = 1, GNSS gain
/// sliding (G_max 10), IMU gain binary (G_max 10), 20 Hz iterations | GNSS
/// 1 Hz σ 2.5 m, IMU 20 Hz | seed 1"`.
pub fn caption(
    what: &str,
    scenario: &str,
    cascade: &CascadeParams,
    noise: &SensorNoise,
    seed: u64,
) -> String {
    format!(
        "{what} — {scenario} | {} | {} | seed {seed}",
        cascade_settings(cascade, noise),
        sensor_settings(noise)
    )
}

/// The cascade settings a thesis figure varies: n, β, both gain profiles
/// and the iteration rate.
pub fn cascade_settings(p: &CascadeParams, noise: &SensorNoise) -> String {
    let rate = match p.rate {
        IterationRate::Imu => format!("{} Hz iterations", num(noise.imu_rate_hz)),
        IterationRate::Gnss => "iterations synchronised to GNSS".to_string(),
    };
    format!(
        "cascade n = {}, β = {}, GNSS gain {}, IMU gain {}, {rate}",
        p.n,
        num(p.beta.get()),
        profile_name(&p.gnss_gain),
        profile_name(&p.imu_gain),
    )
}

/// The sensors as the estimators assume them.
pub fn sensor_settings(noise: &SensorNoise) -> String {
    format!(
        "GNSS {} Hz σ {} m, IMU {} Hz",
        num(noise.gnss_rate_hz),
        num(noise.gnss_sigma_m),
        num(noise.imu_rate_hz)
    )
}

fn profile_name(g: &GainProfile) -> String {
    match g.kind {
        ProfileKind::None => "none (G = 1)".to_string(),
        ProfileKind::Binary => format!("binary (G_max {})", num(g.g_max)),
        ProfileKind::Sliding => format!("sliding (G_max {})", num(g.g_max)),
    }
}

/// A number without trailing zeros: 2, 1.35, 0.125, inf.
fn num(v: f64) -> String {
    if v.is_finite() {
        let s = format!("{v:.6}");
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        format!("{v}")
    }
}

/// The estimates of `name`, if the run has them.
fn find<'a>(run: &RunView<'a>, name: &str) -> Option<&'a Trace> {
    run.estimates
        .iter()
        .find(|(n, _)| n == name)
        .map(|(_, e)| e)
}

/// The primary estimator's estimates, non-empty.
fn primary<'a>(run: &RunView<'a>) -> Result<&'a Trace, FigureError> {
    let est = find(run, PRIMARY_ESTIMATOR).ok_or_else(|| FigureError::MissingEstimator {
        needed: PRIMARY_ESTIMATOR,
        available: run.estimates.iter().map(|(n, _)| n.clone()).collect(),
    })?;
    if est.is_empty() {
        return Err(FigureError::NoEstimates {
            estimator: PRIMARY_ESTIMATOR.to_string(),
        });
    }
    Ok(est)
}

/// The true body-frame position in the cascade's discrete-time body frame
/// (SPEC §3.2; see the module docs), at every truth sample from the first
/// fix on: `(t_s, [x_r, y_r])`.
///
/// Anchors are the truth samples at (or, for a fix time that is not a
/// truth sample time, first after) each fix time. The frame's origin is the
/// first fix's measured position, as the cascade's b_0 = (0, 0) (the true
/// position if that fix has a non-finite coordinate).
pub fn truth_body_positions(truth: &[TruthSample], gnss: &[GnssFix]) -> Vec<(f64, [f64; 2])> {
    let mut fixes = gnss.iter().filter(|f| f.t_s.is_finite()).peekable();
    let Some(first_fix) = fixes.next() else {
        return Vec::new();
    };
    let mut out = Vec::new();
    // Anchor: (map position, true heading, body position) at the previous fix.
    let mut anchor: Option<([f64; 2], f64, [f64; 2])> = None;
    for s in truth {
        if s.t_s < first_fix.t_s - SAME_TIME_S {
            continue;
        }
        let p = [s.x_m, s.y_m];
        let (pa, psi_a, ba) = anchor.unwrap_or_else(|| {
            let origin = if first_fix.x_m.is_finite() && first_fix.y_m.is_finite() {
                [first_fix.x_m, first_fix.y_m]
            } else {
                p
            };
            (origin, s.psi_rad, [0.0, 0.0])
        });
        let d = body_from_map(psi_a, [p[0] - pa[0], p[1] - pa[1]]);
        let b = [ba[0] + d[0], ba[1] + d[1]];
        out.push((s.t_s, b));
        // This sample is the anchor of the next interval when it is the
        // first sample at or after a fix (several fixes before it: the
        // latest counts, as the cascade uses only the latest fix).
        let mut is_anchor = anchor.is_none();
        while fixes.peek().is_some_and(|f| f.t_s <= s.t_s + SAME_TIME_S) {
            fixes.next();
            is_anchor = true;
        }
        if is_anchor {
            anchor = Some((p, s.psi_rad, b));
        }
    }
    out
}

/// The true yaw acceleration α = ṙ as the central difference of the true
/// yaw rate (one-sided at the ends): `(t_s, α)`. Fewer than two samples
/// give nothing.
pub fn truth_yaw_accel(truth: &[TruthSample]) -> Vec<(f64, f64)> {
    let n = truth.len();
    if n < 2 {
        return Vec::new();
    }
    (0..n)
        .map(|k| {
            let (a, b) = (truth[k.saturating_sub(1)], truth[(k + 1).min(n - 1)]);
            (truth[k].t_s, (b.r_radps - a.r_radps) / (b.t_s - a.t_s))
        })
        .collect()
}

fn series(label: &str, style: SeriesStyle, points: Vec<(f64, f64)>) -> Series {
    Series::new(label, points, style)
}

/// A heading line, broken at the ±π wraps.
fn heading_line(label: &str, style: SeriesStyle, points: Vec<(f64, f64)>) -> Series {
    Series::new(label, break_at_jumps(&points, HEADING_WRAP_JUMP_RAD), style)
}

fn panel(title: &str, y_label: &str, series: Vec<Series>) -> Panel {
    Panel {
        title: title.to_string(),
        x_label: "t (s)".to_string(),
        y_label: y_label.to_string(),
        series,
    }
}

fn truth_pts(truth: &[TruthSample], f: impl Fn(&TruthSample) -> f64) -> Vec<(f64, f64)> {
    truth.iter().map(|s| (s.t_s, f(s))).collect()
}

fn est_pts(est: &[Estimate], f: impl Fn(&Estimate) -> f64) -> Vec<(f64, f64)> {
    est.iter().map(|e| (e.t_s, f(e))).collect()
}

fn imu_pts(imu: &[ImuSample], f: impl Fn(&ImuSample) -> f64) -> Vec<(f64, f64)> {
    imu.iter().map(|s| (s.t_s, f(s))).collect()
}

/// How a state's line is drawn.
#[derive(Debug, Clone, Copy)]
enum LineKind {
    /// Straight through the points.
    Plain,
    /// A wrapped angle: broken at the ±π wraps.
    Heading,
}

/// Legend labels shared by every figure.
const TRUTH: &str = "truth";
const MEAS: &str = "measurement (panel title)";

/// The top-down map view (Figs 11, 20, 25, 28): x east against y north with
/// equal metres per pixel; truth black dashed, GNSS red markers, the cascade
/// green, `ins-ekf` blue when the run has it. Size [`map_size_for`] the
/// true path.
pub fn map_view(base: &Path, run: &RunView) -> Result<FigureFiles, FigureError> {
    let est = primary(run)?;
    let mut s = vec![
        series(
            TRUTH,
            SeriesStyle::Truth,
            run.truth.iter().map(|t| (t.x_m, t.y_m)).collect(),
        ),
        series(
            "GNSS fix",
            SeriesStyle::Measurement,
            run.gnss.iter().map(|g| (g.x_m, g.y_m)).collect(),
        ),
        series(
            PRIMARY_ESTIMATOR,
            SeriesStyle::Estimate,
            est.iter().map(|e| (e.x_m, e.y_m)).collect(),
        ),
    ];
    if let Some(sec) = find(run, SECONDARY_ESTIMATOR) {
        s.push(series(
            SECONDARY_ESTIMATOR,
            SeriesStyle::Secondary,
            sec.iter().map(|e| (e.x_m, e.y_m)).collect(),
        ));
    }
    let p = Panel {
        title: "map frame, top-down".to_string(),
        x_label: "x east (m)".to_string(),
        y_label: "y north (m)".to_string(),
        series: s,
    };
    Ok(map_figure(base, run.caption, &p, map_size_for(run.truth))?)
}

/// The image size of a [`map_view`]: [`MAP_WIDE_SIZE_PX`] when the true
/// path is at least twice as long east–west as north–south (equal axes
/// would leave most of a square image empty), else [`MAP_VIEW_SIZE_PX`].
pub fn map_size_for(truth: &[TruthSample]) -> (u32, u32) {
    let extent = |f: fn(&TruthSample) -> f64| {
        let (lo, hi) = truth
            .iter()
            .map(f)
            .filter(|v| v.is_finite())
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
                (lo.min(v), hi.max(v))
            });
        (hi - lo).max(0.0)
    };
    let (dx, dy) = (extent(|s| s.x_m), extent(|s| s.y_m));
    if dx > 0.0 && dx >= 2.0 * dy {
        MAP_WIDE_SIZE_PX
    } else {
        MAP_VIEW_SIZE_PX
    }
}

/// The body filter's states (Figs 12, 14–19, 21, 23, 24, 26, 29): a 3×3 grid,
/// rows x, y, ψ; columns position, velocity, acceleration. Green: the body
/// filter's state (`CascadeDiagnostics::body_state`); red markers: what it
/// measured — b_i at each fresh fix, the velocity pseudo-measurement z_v at
/// every iteration, the IMU heading, yaw rate and accelerations (α is not
/// measured); black dashed: truth (module docs). Size [`BODY_SIZE_PX`].
pub fn body_states(base: &Path, run: &RunView) -> Result<FigureFiles, FigureError> {
    let est = primary(run)?;
    let diag: Vec<(f64, &CascadeDiagnostics)> = est.diagnosed().map(|(e, d)| (e.t_s, d)).collect();
    if diag.is_empty() {
        return Err(FigureError::NoDiagnostics {
            estimator: PRIMARY_ESTIMATOR.to_string(),
        });
    }
    let state =
        |i: usize| -> Vec<(f64, f64)> { diag.iter().map(|(t, d)| (*t, d.body_state[i])).collect() };
    let b_meas = |axis: usize| -> Vec<(f64, f64)> {
        est.diagnosed()
            .filter(|(e, _)| e.fresh_gnss)
            .map(|(e, d)| (e.t_s, d.body_pos_m[axis]))
            .collect()
    };
    let z_v = |axis: usize| -> Vec<(f64, f64)> {
        diag.iter().map(|(t, d)| (*t, d.z_v_mps[axis])).collect()
    };
    let b_truth = truth_body_positions(run.truth, run.gnss);
    let b_truth_axis =
        |axis: usize| -> Vec<(f64, f64)> { b_truth.iter().map(|(t, b)| (*t, b[axis])).collect() };
    let (truth, imu) = (run.truth, run.imu);
    let est_s = |pts| series(PRIMARY_ESTIMATOR, SeriesStyle::Estimate, pts);
    let meas_s = |pts| series(MEAS, SeriesStyle::Measurement, pts);
    let truth_s = |pts| series(TRUTH, SeriesStyle::Truth, pts);

    let panels = vec![
        panel(
            "x_r, body-frame position (meas. b_x)",
            "x_r (m)",
            vec![
                meas_s(b_meas(0)),
                est_s(state(body::X_R)),
                truth_s(b_truth_axis(0)),
            ],
        ),
        panel(
            "u, surge velocity (meas. pseudo z_v)",
            "u (m/s)",
            vec![
                meas_s(z_v(0)),
                est_s(state(body::U)),
                truth_s(truth_pts(truth, |s| s.u_mps)),
            ],
        ),
        panel(
            "a_x, surge acceleration (meas. IMU)",
            "a_x (m/s²)",
            vec![
                meas_s(imu_pts(imu, |s| s.ax_mps2)),
                est_s(state(body::AX)),
                truth_s(truth_pts(truth, |s| s.ax_mps2)),
            ],
        ),
        panel(
            "y_r, body-frame position (meas. b_y)",
            "y_r (m)",
            vec![
                meas_s(b_meas(1)),
                est_s(state(body::Y_R)),
                truth_s(b_truth_axis(1)),
            ],
        ),
        panel(
            "v, sway velocity (meas. pseudo z_v)",
            "v (m/s)",
            vec![
                meas_s(z_v(1)),
                est_s(state(body::V)),
                truth_s(truth_pts(truth, |s| s.v_mps)),
            ],
        ),
        panel(
            "a_y, sway acceleration (meas. IMU)",
            "a_y (m/s²)",
            vec![
                meas_s(imu_pts(imu, |s| s.ay_mps2)),
                est_s(state(body::AY)),
                truth_s(truth_pts(truth, |s| s.ay_mps2)),
            ],
        ),
        panel(
            "ψ, heading (meas. IMU AHRS)",
            "ψ (rad)",
            vec![
                meas_s(imu_pts(imu, |s| s.psi_rad)),
                heading_line(PRIMARY_ESTIMATOR, SeriesStyle::Estimate, state(body::PSI)),
                heading_line(TRUTH, SeriesStyle::Truth, truth_pts(truth, |s| s.psi_rad)),
            ],
        ),
        panel(
            "r, yaw rate (meas. IMU gyro)",
            "r (rad/s)",
            vec![
                meas_s(imu_pts(imu, |s| s.r_radps)),
                est_s(state(body::R)),
                truth_s(truth_pts(truth, |s| s.r_radps)),
            ],
        ),
        panel(
            "α, yaw acceleration (not measured)",
            "α (rad/s²)",
            vec![est_s(state(body::ALPHA)), truth_s(truth_yaw_accel(truth))],
        ),
    ];
    Ok(grid_figure(base, run.caption, 3, 3, &panels, BODY_SIZE_PX)?)
}

/// The hybrid filter's states (Figs 13, 22, 27, 30): a 3×2 grid, rows
/// x_m, y_m, ψ; columns position (map x, map y, heading) and velocity
/// (u, v, r). Green: the cascade's output (SPEC §3.9: map position from the
/// hybrid filter, ψ and the twist from the body filter, which the hybrid
/// filter takes as measurements); red markers: GNSS for map position, the
/// pseudo-measurement z_v for u and v, the IMU for ψ and r; blue: `ins-ekf`
/// where present (not for r, which ins-ekf takes from the gyro as a control
/// input). Size [`HYBRID_SIZE_PX`].
pub fn hybrid_states(base: &Path, run: &RunView) -> Result<FigureFiles, FigureError> {
    let est = primary(run)?;
    let sec = find(run, SECONDARY_ESTIMATOR).map(|t| &t.estimates[..]);
    let (truth, imu) = (run.truth, run.imu);
    let z_v = |axis: usize| -> Vec<(f64, f64)> {
        est.diagnosed()
            .map(|(e, d)| (e.t_s, d.z_v_mps[axis]))
            .collect()
    };
    // One panel: measurements, the cascade, ins-ekf (if given) and truth.
    let make = |title: &str,
                y_label: &str,
                meas: Vec<(f64, f64)>,
                f_est: fn(&Estimate) -> f64,
                f_truth: fn(&TruthSample) -> f64,
                kind: LineKind,
                sec: Option<&[Estimate]>| {
        let line: fn(&str, SeriesStyle, Vec<(f64, f64)>) -> Series = match kind {
            LineKind::Plain => series,
            LineKind::Heading => heading_line,
        };
        let mut s = vec![series(MEAS, SeriesStyle::Measurement, meas)];
        s.push(line(
            PRIMARY_ESTIMATOR,
            SeriesStyle::Estimate,
            est_pts(est, f_est),
        ));
        if let Some(sec) = sec {
            s.push(line(
                SECONDARY_ESTIMATOR,
                SeriesStyle::Secondary,
                est_pts(sec, f_est),
            ));
        }
        s.push(line(TRUTH, SeriesStyle::Truth, truth_pts(truth, f_truth)));
        panel(title, y_label, s)
    };
    let gnss = |f: fn(&GnssFix) -> f64| -> Vec<(f64, f64)> {
        run.gnss.iter().map(|g| (g.t_s, f(g))).collect()
    };
    use LineKind::{Heading, Plain};
    let panels = vec![
        make(
            "x_m, map east position (meas. GNSS)",
            "x_m (m)",
            gnss(|g| g.x_m),
            |e| e.x_m,
            |s| s.x_m,
            Plain,
            sec,
        ),
        make(
            "u, surge velocity (meas. pseudo z_v)",
            "u (m/s)",
            z_v(0),
            |e| e.u_mps,
            |s| s.u_mps,
            Plain,
            sec,
        ),
        make(
            "y_m, map north position (meas. GNSS)",
            "y_m (m)",
            gnss(|g| g.y_m),
            |e| e.y_m,
            |s| s.y_m,
            Plain,
            sec,
        ),
        make(
            "v, sway velocity (meas. pseudo z_v)",
            "v (m/s)",
            z_v(1),
            |e| e.v_mps,
            |s| s.v_mps,
            Plain,
            sec,
        ),
        make(
            "ψ, heading (meas. IMU AHRS)",
            "ψ (rad)",
            imu_pts(imu, |s| s.psi_rad),
            |e| e.psi_rad,
            |s| s.psi_rad,
            Heading,
            sec,
        ),
        // ins-ekf's yaw rate is its gyro input (a control input, not a
        // state): drawn, it would only retrace the red markers.
        make(
            "r, yaw rate (meas. IMU gyro)",
            "r (rad/s)",
            imu_pts(imu, |s| s.r_radps),
            |e| e.r_radps,
            |s| s.r_radps,
            Plain,
            None,
        ),
    ];
    Ok(grid_figure(
        base,
        run.caption,
        3,
        2,
        &panels,
        HYBRID_SIZE_PX,
    )?)
}

/// Most points of either [`GainCurve`] series (a 1000 s GNSS period at
/// 1 ms steps); [`gain_profile`] refuses requests that need more.
pub const MAX_GAIN_POINTS: usize = 1_000_000;

/// The covariance gain over one sensor interval, as [`gain_curve`] samples it.
#[derive(Debug, Clone, PartialEq)]
pub struct GainCurve {
    /// `(Δt, G)` at the filter's iterations, Δt = k / rate in [0, T).
    pub iterations: Vec<(f64, f64)>,
    /// `(Δt, G)` every [`GAIN_FINE_STEP_S`] in [0, T).
    pub fine: Vec<(f64, f64)>,
}

/// The number of samples k·step in [0, period): ⌈period/step⌉ (exact
/// multiples of the step not counted twice).
fn samples_in(period_s: f64, step_s: f64) -> f64 {
    (period_s / step_s - 1e-9).ceil().max(0.0)
}

/// The covariance gain of one interval of `period_s` as the filter sees it
/// (Fig 9): at its iterations of `iteration_rate_hz` (the sample is fresh
/// at Δt = 0) and on a fine grid. Each series is cut at
/// [`MAX_GAIN_POINTS`].
pub fn gain_curve(profile: &GainProfile, period_s: f64, iteration_rate_hz: f64) -> GainCurve {
    let at = |age: f64| (age, profile.gain(age, period_s, age == 0.0));
    let count = |period: f64, step: f64| (samples_in(period, step) as usize).min(MAX_GAIN_POINTS);
    // Ages from integer counts, so they are exact multiples (no float drift).
    let iterations = (0..count(period_s, 1.0 / iteration_rate_hz))
        .map(|k| at(k as f64 / iteration_rate_hz))
        .collect();
    let fine = (0..count(period_s, GAIN_FINE_STEP_S))
        .map(|k| at(k as f64 * GAIN_FINE_STEP_S))
        .collect();
    GainCurve { iterations, fine }
}

/// Fig 9: the covariance gain G(Δt) of `profile` over one GNSS interval of
/// `gnss_period_s`, as a fine curve (green) and at the filter's iterations
/// of `iteration_rate_hz` (red markers), with the region boundaries
/// t1 = c_smooth·T and t1 + t2 (grey dotted). Size [`GAIN_SIZE_PX`].
pub fn gain_profile(
    base: &Path,
    caption: &str,
    profile: &GainProfile,
    gnss_period_s: f64,
    iteration_rate_hz: f64,
) -> Result<FigureFiles, FigureError> {
    for (field, value) in [
        ("gnss_period_s", gnss_period_s),
        ("iteration_rate_hz", iteration_rate_hz),
    ] {
        if !(value.is_finite() && value > 0.0) {
            return Err(FigureError::InvalidRate { field, value });
        }
    }
    let points = samples_in(gnss_period_s, GAIN_FINE_STEP_S)
        .max(samples_in(gnss_period_s, 1.0 / iteration_rate_hz));
    if points > MAX_GAIN_POINTS as f64 {
        return Err(FigureError::TooManyGainPoints { points });
    }
    let GainCurve { iterations, fine } = gain_curve(profile, gnss_period_s, iteration_rate_hz);
    let g_top = if profile.g_max.is_finite() {
        profile.g_max
    } else {
        fine.iter()
            .map(|p| p.1)
            .filter(|g| g.is_finite())
            .fold(1.0, f64::max)
    };
    let t1 = profile.c_smooth * gnss_period_s;
    let t12 = t1 + profile.c_scale * gnss_period_s;
    let mut s = vec![
        series(
            &format!("G at {} Hz iterations", num(iteration_rate_hz)),
            SeriesStyle::Measurement,
            iterations,
        ),
        series(
            &format!("G(Δt), {} ms steps", num(GAIN_FINE_STEP_S * 1e3)),
            SeriesStyle::Estimate,
            fine,
        ),
    ];
    if profile.kind == ProfileKind::Sliding && t12 > 0.0 {
        // Vertical boundaries: two points each, separated by a NaN break.
        let pts = vec![
            (t1, 0.0),
            (t1, g_top),
            (f64::NAN, f64::NAN),
            (t12, 0.0),
            (t12, g_top),
        ];
        s.push(series(
            &format!(
                "region boundaries t1 = {} s, t1 + t2 = {} s",
                num(t1),
                num(t12)
            ),
            SeriesStyle::Reference,
            pts,
        ));
    }
    let p = Panel {
        title: format!(
            "{} covariance gain over one {} s GNSS interval",
            match profile.kind {
                ProfileKind::Sliding => "sliding",
                ProfileKind::Binary => "binary",
                ProfileKind::None => "no",
            },
            num(gnss_period_s)
        ),
        x_label: "Δt, time since the latest fix (s)".to_string(),
        y_label: "covariance gain G (-)".to_string(),
        series: s,
    };
    Ok(line_figure(base, caption, &p, GAIN_SIZE_PX)?)
}

/// Figs 7 and 8: the map x position and the surge velocity u over
/// `window_s`, so that the staircase of a held fix reused at full weight
/// (profile `none`, Fig 7) — or its absence when the filter iterates only
/// on fixes (Fig 8) — is visible: truth, GNSS fixes (red markers), the
/// cascade's output (green; under synchronisation one point per fix,
/// joined by straight lines) and, light red, the held fix each iteration
/// is given. Size [`STAIRCASE_SIZE_PX`].
pub fn staircase(
    base: &Path,
    run: &RunView,
    window_s: (f64, f64),
) -> Result<FigureFiles, FigureError> {
    let (t0, t1) = window_s;
    if !(t0.is_finite() && t1.is_finite() && t0 < t1) {
        return Err(FigureError::InvalidWindow {
            t_start_s: t0,
            t_end_s: t1,
        });
    }
    let trace = primary(run)?;
    let inside = |t: f64| t >= t0 - SAME_TIME_S && t <= t1 + SAME_TIME_S;
    let truth: Vec<TruthSample> = run
        .truth
        .iter()
        .filter(|s| inside(s.t_s))
        .copied()
        .collect();
    let est: Vec<Estimate> = trace.iter().filter(|e| inside(e.t_s)).copied().collect();
    let gnss: Vec<(f64, f64)> = run
        .gnss
        .iter()
        .filter(|g| inside(g.t_s))
        .map(|g| (g.t_s, g.x_m))
        .collect();
    let z_v: Vec<(f64, f64)> = trace
        .diagnosed()
        .filter(|(e, _)| inside(e.t_s))
        .map(|(e, d)| (e.t_s, d.z_v_mps[0]))
        .collect();
    // The latest fix held to the next one (and the last to the window's end):
    // what an iteration between fixes is given.
    let mut held = gnss.clone();
    if let Some(&(_, x_last)) = gnss.last() {
        held.push((t1, x_last));
    }
    let panels = vec![
        panel(
            "x_m, map east position (meas. GNSS)",
            "x_m (m)",
            vec![
                series(
                    "held GNSS fix",
                    SeriesStyle::Custom {
                        rgb: HELD_FIX_RGB,
                        mark: Mark::Line,
                    },
                    step_points(&held),
                ),
                series(MEAS, SeriesStyle::Measurement, gnss),
                series(
                    PRIMARY_ESTIMATOR,
                    SeriesStyle::Estimate,
                    est_pts(&est, |e| e.x_m),
                ),
                series(TRUTH, SeriesStyle::Truth, truth_pts(&truth, |s| s.x_m)),
            ],
        ),
        panel(
            "u, surge velocity (meas. pseudo z_v)",
            "u (m/s)",
            vec![
                series(MEAS, SeriesStyle::Measurement, z_v),
                series(
                    PRIMARY_ESTIMATOR,
                    SeriesStyle::Estimate,
                    est_pts(&est, |e| e.u_mps),
                ),
                series(TRUTH, SeriesStyle::Truth, truth_pts(&truth, |s| s.u_mps)),
            ],
        ),
    ];
    Ok(grid_figure(
        base,
        run.caption,
        1,
        2,
        &panels,
        STAIRCASE_SIZE_PX,
    )?)
}

/// The three figures of one run, for `vdbench run --plot`: `<dir>/map`,
/// `<dir>/body_states` and `<dir>/hybrid_states` (PNG + SVG each), each
/// captioned "<what it shows> — <run.caption>". Every one of them needs
/// the cascade's estimates: a run without `cascade` is
/// [`FigureError::MissingEstimator`] and draws nothing.
pub fn run_figures(dir: &Path, run: &RunView) -> Result<Vec<FigureFiles>, FigureError> {
    primary(run)?;
    let with = |what: &str| format!("{what} — {}", run.caption);
    let (map_c, body_c, hybrid_c) = (
        with("map frame top-down view"),
        with("body-frame states"),
        with("hybrid-frame states"),
    );
    Ok(vec![
        map_view(
            &dir.join("map"),
            &RunView {
                caption: &map_c,
                ..*run
            },
        )?,
        body_states(
            &dir.join("body_states"),
            &RunView {
                caption: &body_c,
                ..*run
            },
        )?,
        hybrid_states(
            &dir.join("hybrid_states"),
            &RunView {
                caption: &hybrid_c,
                ..*run
            },
        )?,
    ])
}

/// Width and height of a PNG file from its IHDR chunk, or `None` if the
/// bytes are not a PNG (for tests that check a figure's pixel size).
pub fn png_size(bytes: &[u8]) -> Option<(u32, u32)> {
    const SIGNATURE: [u8; 8] = [0x89, b'P', b'N', b'G', b'\r', b'\n', 0x1a, b'\n'];
    if bytes.len() < 24 || bytes[..8] != SIGNATURE || &bytes[12..16] != b"IHDR" {
        return None;
    }
    let be = |i: usize| u32::from_be_bytes([bytes[i], bytes[i + 1], bytes[i + 2], bytes[i + 3]]);
    Some((be(16), be(20)))
}

/// What a figure draws.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum FigureKind {
    /// [`map_view`].
    Map,
    /// [`body_states`].
    Body,
    /// [`hybrid_states`].
    Hybrid,
    /// [`gain_profile`] of the scenario's cascade GNSS profile.
    Gain,
    /// [`staircase`] over `[t_start_s, t_end_s]`.
    Staircase {
        /// Window start \[s\].
        t_start_s: f64,
        /// Window end \[s\].
        t_end_s: f64,
    },
}

/// One thesis figure: where it comes from and what it is called.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FigureSpec {
    /// The thesis figure number.
    pub number: u32,
    /// File stem in `<out>/figures/` (`.png` and `.svg` are appended).
    pub stem: &'static str,
    /// Scenario file name in the scenarios directory.
    pub scenario_file: &'static str,
    /// `KEY=VALUE` overrides applied to the loaded file (as `--set`).
    pub overrides: &'static [&'static str],
    /// What is drawn.
    pub kind: FigureKind,
    /// What the figure shows, for its caption.
    pub shows: &'static str,
}

/// The straight-line scenario file.
pub(crate) const STRAIGHT: &str = "straight.toml";
/// The forward-backward-forward scenario file.
pub(crate) const FBF: &str = "forward_backward_forward.toml";
#[cfg(test)]
mod tests;
