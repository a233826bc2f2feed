//! Numbers read off the thesis figures, computed from the series the
//! figures plot (issue 12, part 4).
//!
//! results/README.md describes what each figure shows ("û between 1.65 and
//! 2.15 m/s", "a circle of 9.6 m radius"). Read by eye off a plot, such a
//! number cannot be checked; here each one is a [`Stat`] — a statistic of
//! one plotted series over a stated time window — evaluated on the very
//! [`RunView`] the figure is drawn from. [`plan`] says which statistics each
//! figure of [`FIGURES`](crate::reproduce::FIGURES) gets; [`figure_readings`]
//! evaluates them and [`markdown`] writes the table `vdbench reproduce`
//! saves as `<out>/figures/readings.md`.
//!
//! Every statistic is a pure function of `(t, value)` slices; non-finite
//! samples (a pseudo-measurement before it exists, SPEC §3.3) are skipped.
//! The statistics are the same for every figure of one kind and scenario
//! (no per-figure choice of what to report), and each label names the
//! series, the statistic and the window, so a reader knows exactly what the
//! number is.

use std::fmt::Write as _;

use vdbench_estimator::cascade::body;
use vdbench_types::{Estimate, TruthSample};

use super::{find, truth_body_positions, RunView, PRIMARY_ESTIMATOR, SAME_TIME_S};
use super::{FigureKind, FigureSpec, FBF, STRAIGHT};

/// A field of the truth or of an estimator's output ([`Estimate`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Field {
    /// Map x (east) \[m\].
    X,
    /// Map y (north) \[m\].
    Y,
    /// Surge u \[m/s\].
    U,
    /// Sway v \[m/s\].
    V,
    /// Yaw rate r \[rad/s\].
    R,
    /// Body specific force, left, a_y \[m/s²\].
    Ay,
}

impl Field {
    fn name(self) -> &'static str {
        match self {
            Self::X => "x_m",
            Self::Y => "y_m",
            Self::U => "u",
            Self::V => "v",
            Self::R => "r",
            Self::Ay => "a_y",
        }
    }

    fn hat(self) -> &'static str {
        match self {
            Self::X => "x̂_m",
            Self::Y => "ŷ_m",
            Self::U => "û",
            Self::V => "v̂",
            Self::R => "r̂",
            Self::Ay => "â_y",
        }
    }

    fn unit(self) -> Unit {
        match self {
            Self::X | Self::Y => Unit::M,
            Self::U | Self::V => Unit::Mps,
            Self::R => Unit::Radps,
            Self::Ay => Unit::Mps2,
        }
    }

    fn of_truth(self, s: &TruthSample) -> f64 {
        match self {
            Self::X => s.x_m,
            Self::Y => s.y_m,
            Self::U => s.u_mps,
            Self::V => s.v_mps,
            Self::R => s.r_radps,
            Self::Ay => s.ay_mps2,
        }
    }

    fn of_estimate(self, e: &Estimate) -> f64 {
        match self {
            Self::X => e.x_m,
            Self::Y => e.y_m,
            Self::U => e.u_mps,
            Self::V => e.v_mps,
            Self::R => e.r_radps,
            Self::Ay => e.ay_mps2,
        }
    }
}

/// The unit of a reading; it fixes the printed decimals.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Unit {
    /// Metres.
    M,
    /// Metres per second.
    Mps,
    /// Metres per second squared.
    Mps2,
    /// Radians.
    Rad,
    /// Radians per second.
    Radps,
    /// Radians per second squared.
    Radps2,
    /// Seconds.
    S,
}

impl Unit {
    fn symbol(self) -> &'static str {
        match self {
            Self::M => "m",
            Self::Mps => "m/s",
            Self::Mps2 => "m/s²",
            Self::Rad => "rad",
            Self::Radps => "rad/s",
            Self::Radps2 => "rad/s²",
            Self::S => "s",
        }
    }

    /// Decimals printed: centimetres, cm/s, 10 ms (the 20 Hz sample times
    /// are multiples of 0.05 s, so times print exactly); yaw rates to
    /// mrad/s, as the circle's 0.2 rad/s needs a third digit to show an
    /// overshoot.
    fn decimals(self) -> usize {
        match self {
            Self::Rad | Self::Radps => 3,
            _ => 2,
        }
    }
}

/// Body-filter state names and units, in the order of
/// `CascadeDiagnostics::body_state` (SPEC §3.6).
const BODY_STATE: [(&str, Unit); 9] = [
    ("x̂_r", Unit::M),
    ("ŷ_r", Unit::M),
    ("ψ̂", Unit::Rad),
    ("û", Unit::Mps),
    ("v̂", Unit::Mps),
    ("r̂", Unit::Radps),
    ("â_x", Unit::Mps2),
    ("â_y", Unit::Mps2),
    ("α̂", Unit::Radps2),
];

/// One plotted series: `(t, value)` points.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Series {
    /// A field of the true state.
    Truth(Field),
    /// The true body-frame position x_r (0) or y_r (1)
    /// ([`truth_body_positions`]).
    TruthBody(usize),
    /// The cascade's body-filter state with this index (`body::U`, …).
    BodyState(usize),
    /// The cascade's surge velocity pseudo-measurement z_v (SPEC §3.5).
    PseudoSurge,
    /// The cascade's body-frame position measurement b_x (0) or b_y (1),
    /// at fresh fixes.
    BodyFix(usize),
    /// A field of an estimator's output.
    Output(&'static str, Field),
    /// The GNSS fixes' map x (0) or y (1).
    Gnss(usize),
}

impl Series {
    /// How the series is named in a label.
    pub fn label(self) -> String {
        match self {
            Self::Truth(f) => format!("{} (truth)", f.name()),
            Self::TruthBody(a) => format!("{} (truth, body frame)", ["x_r", "y_r"][a.min(1)]),
            Self::BodyState(i) => format!("{} (cascade body filter)", BODY_STATE[i.min(8)].0),
            Self::PseudoSurge => "surge z_v (cascade pseudo-measurement)".to_string(),
            Self::BodyFix(a) => format!("{} (cascade, fresh fixes)", ["b_x", "b_y"][a.min(1)]),
            Self::Output(name, f) => format!("{} ({name})", f.hat()),
            Self::Gnss(a) => format!("GNSS {}", ["x_m", "y_m"][a.min(1)]),
        }
    }

    /// The series' unit.
    pub fn unit(self) -> Unit {
        match self {
            Self::Truth(f) | Self::Output(_, f) => f.unit(),
            Self::BodyState(i) => BODY_STATE[i.min(8)].1,
            Self::PseudoSurge => Unit::Mps,
            Self::TruthBody(_) | Self::BodyFix(_) | Self::Gnss(_) => Unit::M,
        }
    }

    /// The series' points in `run`; `None` if the run lacks the estimator.
    pub fn points(self, run: &RunView) -> Option<Vec<(f64, f64)>> {
        let cascade_diag =
            || find(run, PRIMARY_ESTIMATOR).map(|est| est.diagnosed().collect::<Vec<_>>());
        Some(match self {
            Self::Truth(f) => run.truth.iter().map(|s| (s.t_s, f.of_truth(s))).collect(),
            Self::TruthBody(a) => truth_body_positions(run.truth, run.gnss)
                .into_iter()
                .map(|(t, b)| (t, b[a.min(1)]))
                .collect(),
            Self::BodyState(i) => cascade_diag()?
                .iter()
                .map(|(e, d)| (e.t_s, d.body_state[i.min(8)]))
                .collect(),
            Self::PseudoSurge => cascade_diag()?
                .iter()
                .map(|(e, d)| (e.t_s, d.z_v_mps[0]))
                .collect(),
            Self::BodyFix(a) => cascade_diag()?
                .iter()
                .filter(|(e, _)| e.fresh_gnss)
                .map(|(e, d)| (e.t_s, d.body_pos_m[a.min(1)]))
                .collect(),
            Self::Output(name, f) => find(run, name)?
                .iter()
                .map(|e| (e.t_s, f.of_estimate(e)))
                .collect(),
            Self::Gnss(a) => run
                .gnss
                .iter()
                .map(|g| (g.t_s, if a == 0 { g.x_m } else { g.y_m }))
                .collect(),
        })
    }
}

/// A time window of a statistic.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Window {
    /// Every sample of the run.
    Run,
    /// Samples with `t0 <= t <= t1` \[s\].
    Between(f64, f64),
}

impl Window {
    fn contains(self, t: f64) -> bool {
        match self {
            Self::Run => true,
            Self::Between(t0, t1) => t >= t0 - SAME_TIME_S && t <= t1 + SAME_TIME_S,
        }
    }

    fn label(self) -> String {
        match self {
            Self::Run => "whole run".to_string(),
            Self::Between(t0, t1) => format!("{}–{} s", num(t0), num(t1)),
        }
    }
}

/// A path in the map plane, for [`Stat::Circle`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Path {
    /// The true (x_m, y_m).
    Truth,
    /// This estimator's (x̂_m, ŷ_m).
    Estimator(&'static str),
}

/// A statistic of plotted series: what one reading reports.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Stat {
    /// Smallest and largest value in the window ([`range`]).
    Range(Series, Window),
    /// Mean over the window's samples ([`mean`]).
    Mean(Series, Window),
    /// The value at the series' first finite sample.
    First(Series),
    /// The value at the series' last finite sample.
    Last(Series),
    /// Largest value in the window.
    Max(Series, Window),
    /// Smallest value in the window.
    Min(Series, Window),
    /// Half the window's max − min: the amplitude of an oscillation.
    HalfSpan(Series, Window),
    /// The first sample time from `after_s` on at which the series is
    /// ≥ `level` ([`first_time_at_least`]).
    FirstTimeAtLeast {
        /// The series.
        series: Series,
        /// The level, in the series' unit.
        level: f64,
        /// Samples before this time \[s\] are ignored.
        after_s: f64,
    },
    /// The time of the series' first finite sample.
    FirstSampleTime(Series),
    /// Of `estimate − truth` (truth interpolated at the estimate's times),
    /// the signed value of largest magnitude in the window
    /// ([`largest_deviation`]).
    LargestDeviation(Series, Series, Window),
    /// Mean of `estimate − truth` over the window.
    MeanDeviation(Series, Series, Window),
    /// How much later `estimate` first crosses zero after `after_s` than
    /// `truth` does, both in the direction the truth crosses
    /// ([`zero_crossing_after`]) \[s\].
    CrossingLag {
        /// The estimate's series.
        estimate: Series,
        /// The truth's series.
        truth: Series,
        /// Crossings before this time \[s\] are ignored.
        after_s: f64,
    },
    /// The least-squares circle through a map path's points in the window
    /// ([`fit_circle`]).
    Circle(Path, Window),
}

/// A reading's value.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Value {
    /// One number.
    Scalar(f64, Unit),
    /// Smallest to largest.
    Range(f64, f64, Unit),
    /// A circle: centre (x, y) and radius \[m\].
    Circle {
        /// Centre, map x \[m\].
        x_m: f64,
        /// Centre, map y \[m\].
        y_m: f64,
        /// Radius \[m\].
        radius_m: f64,
    },
    /// The statistic has no value in this run (why).
    None(&'static str),
}

impl std::fmt::Display for Value {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match *self {
            Self::Scalar(v, u) => write!(f, "{} {}", fixed(v, u.decimals()), u.symbol()),
            Self::Range(lo, hi, u) => write!(
                f,
                "{} to {} {}",
                fixed(lo, u.decimals()),
                fixed(hi, u.decimals()),
                u.symbol()
            ),
            Self::Circle { x_m, y_m, radius_m } => write!(
                f,
                "centre ({}, {}) m, radius {} m",
                fixed(x_m, 2),
                fixed(y_m, 2),
                fixed(radius_m, 2)
            ),
            Self::None(why) => write!(f, "none ({why})"),
        }
    }
}

/// One number read off a figure.
#[derive(Debug, Clone, PartialEq)]
pub struct Reading {
    /// The thesis figure number.
    pub figure: u32,
    /// What the number is: series, statistic and window.
    pub label: String,
    /// The number with its unit.
    pub value: Value,
}

/// `v` with `decimals` decimals, without a minus sign on a value that
/// rounds to zero.
fn fixed(v: f64, decimals: usize) -> String {
    let s = format!("{v:.decimals$}");
    if s.trim_start_matches('-')
        .chars()
        .all(|c| c == '0' || c == '.')
    {
        s.trim_start_matches('-').to_string()
    } else {
        s
    }
}

/// A setting without trailing zeros (1.9, 20), for labels.
fn num(v: f64) -> String {
    super::num(v)
}

/// The finite points of `points` inside `window`.
fn inside(points: &[(f64, f64)], window: Window) -> impl Iterator<Item = (f64, f64)> + '_ {
    points
        .iter()
        .copied()
        .filter(move |&(t, v)| t.is_finite() && v.is_finite() && window.contains(t))
}

/// Smallest and largest finite value in `window`; `None` if it has none.
pub fn range(points: &[(f64, f64)], window: Window) -> Option<(f64, f64)> {
    inside(points, window).fold(None, |acc, (_, v)| match acc {
        None => Some((v, v)),
        Some((lo, hi)) => Some((lo.min(v), hi.max(v))),
    })
}

/// Mean of the finite values in `window`; `None` if it has none.
pub fn mean(points: &[(f64, f64)], window: Window) -> Option<f64> {
    let (sum, n) = inside(points, window).fold((0.0, 0usize), |(s, n), (_, v)| (s + v, n + 1));
    (n > 0).then(|| sum / n as f64)
}

/// The first time `t >= after_s` with a finite value `>= level`.
pub fn first_time_at_least(points: &[(f64, f64)], level: f64, after_s: f64) -> Option<f64> {
    inside(points, Window::Run)
        .find(|&(t, v)| t >= after_s - SAME_TIME_S && v >= level)
        .map(|(t, _)| t)
}

/// `points` (sorted by time) linearly interpolated at `t`; `None` outside
/// their time span or next to a non-finite value.
pub fn interpolate(points: &[(f64, f64)], t: f64) -> Option<f64> {
    let k = points.partition_point(|p| p.0 < t - SAME_TIME_S);
    let &(t1, v1) = points.get(k)?;
    if (t1 - t).abs() <= SAME_TIME_S {
        return v1.is_finite().then_some(v1);
    }
    let &(t0, v0) = points.get(k.checked_sub(1)?)?;
    let v = v0 + (v1 - v0) * (t - t0) / (t1 - t0);
    v.is_finite().then_some(v)
}

/// The deviations `estimate − truth` at the estimate's finite samples in
/// `window` (truth interpolated at their times).
fn deviations<'a>(
    estimate: &'a [(f64, f64)],
    truth: &'a [(f64, f64)],
    window: Window,
) -> impl Iterator<Item = f64> + 'a {
    inside(estimate, window).filter_map(|(t, v)| interpolate(truth, t).map(|w| v - w))
}

/// Of `estimate − truth` in `window`, the value of largest magnitude (with
/// its sign; the first of equal magnitudes).
pub fn largest_deviation(
    estimate: &[(f64, f64)],
    truth: &[(f64, f64)],
    window: Window,
) -> Option<f64> {
    deviations(estimate, truth, window).fold(None, |acc, d| match acc {
        Some(a) if f64::abs(a) >= d.abs() => Some(a),
        _ => Some(d),
    })
}

/// Mean of `estimate − truth` in `window`.
pub fn mean_deviation(
    estimate: &[(f64, f64)],
    truth: &[(f64, f64)],
    window: Window,
) -> Option<f64> {
    let (sum, n) =
        deviations(estimate, truth, window).fold((0.0, 0usize), |(s, n), d| (s + d, n + 1));
    (n > 0).then(|| sum / n as f64)
}

/// The first zero crossing from `after_s` on: the time of the first finite
/// sample whose sign differs from the previous finite sample's (a sample
/// at exactly 0 counts as crossed), and whether it was upward.
pub fn zero_crossing_after(points: &[(f64, f64)], after_s: f64) -> Option<(f64, bool)> {
    let mut prev: Option<f64> = None;
    for (t, v) in inside(points, Window::Run).filter(|&(t, _)| t >= after_s - SAME_TIME_S) {
        if let Some(p) = prev {
            if p < 0.0 && v >= 0.0 {
                return Some((t, true));
            }
            if p > 0.0 && v <= 0.0 {
                return Some((t, false));
            }
        }
        prev = Some(v);
    }
    None
}

/// The first crossing of zero in direction `upward` from `after_s` on.
fn crossing_in_direction(points: &[(f64, f64)], after_s: f64, upward: bool) -> Option<f64> {
    let mut after = after_s;
    while let Some((t, up)) = zero_crossing_after(points, after) {
        if up == upward {
            return Some(t);
        }
        // Start again at the crossing sample: its sign is the new reference.
        after = t + 2.0 * SAME_TIME_S;
    }
    None
}

/// The algebraic (Kåsa) least-squares circle through `xy`: minimises
/// Σ (x² + y² + D x + E y + F)², centre (−D/2, −E/2), radius
/// √(D²/4 + E²/4 − F). The points are centred on their mean first (then
/// the normal equations for D, E decouple from F). `None` for fewer than
/// three finite points or collinear points.
pub fn fit_circle(xy: &[(f64, f64)]) -> Option<(f64, f64, f64)> {
    let pts: Vec<(f64, f64)> = xy
        .iter()
        .copied()
        .filter(|(x, y)| x.is_finite() && y.is_finite())
        .collect();
    if pts.len() < 3 {
        return None;
    }
    let n = pts.len() as f64;
    let (mx, my) = pts
        .iter()
        .fold((0.0, 0.0), |(a, b), (x, y)| (a + x / n, b + y / n));
    let (mut suu, mut suv, mut svv, mut suz, mut svz, mut sz) = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
    for &(x, y) in &pts {
        let (u, v) = (x - mx, y - my);
        let z = u * u + v * v;
        suu += u * u;
        suv += u * v;
        svv += v * v;
        suz += u * z;
        svz += v * z;
        sz += z;
    }
    // [suu suv; suv svv] [D; E] = −[suz; svz], F = −sz / n (Σu = Σv = 0).
    let det = suu * svv - suv * suv;
    if det.abs() <= 1e-12 * (suu * svv).max(f64::MIN_POSITIVE) {
        return None;
    }
    let d = (-suz * svv + svz * suv) / det;
    let e = (-svz * suu + suz * suv) / det;
    let f = -sz / n;
    let r2 = d * d / 4.0 + e * e / 4.0 - f;
    (r2 > 0.0).then(|| (mx - d / 2.0, my - e / 2.0, r2.sqrt()))
}

impl Stat {
    /// What the reading is, for the table: series, statistic, window.
    pub fn label(&self) -> String {
        match *self {
            Self::Range(s, w) => format!("{}, min to max, {}", s.label(), w.label()),
            Self::Mean(s, w) => format!("{}, mean, {}", s.label(), w.label()),
            Self::First(s) => format!("{} at its first sample", s.label()),
            Self::Last(s) => format!("{} at its last sample", s.label()),
            Self::Max(s, w) => format!("{}, max, {}", s.label(), w.label()),
            Self::Min(s, w) => format!("{}, min, {}", s.label(), w.label()),
            Self::HalfSpan(s, w) => format!("{}, half of max − min, {}", s.label(), w.label()),
            Self::FirstTimeAtLeast {
                series,
                level,
                after_s,
            } => {
                let from = if after_s > 0.0 {
                    format!(" from {} s on", num(after_s))
                } else {
                    String::new()
                };
                format!(
                    "first time {} ≥ {} {}{from}",
                    series.label(),
                    num(level),
                    series.unit().symbol()
                )
            }
            Self::FirstSampleTime(s) => format!("time of the first {}", s.label()),
            Self::LargestDeviation(e, t, w) => format!(
                "{} − {}, signed value of largest magnitude, {}",
                e.label(),
                t.label(),
                w.label()
            ),
            Self::MeanDeviation(e, t, w) => {
                format!("{} − {}, mean, {}", e.label(), t.label(), w.label())
            }
            Self::CrossingLag {
                estimate,
                truth,
                after_s,
            } => format!(
                "lag of {}'s first zero crossing after {} s behind {}'s (same direction)",
                estimate.label(),
                num(after_s),
                truth.label()
            ),
            Self::Circle(p, w) => {
                let who = match p {
                    Path::Truth => "the truth's (x_m, y_m)".to_string(),
                    Path::Estimator(name) => format!("{name}'s (x̂_m, ŷ_m)"),
                };
                format!("least-squares circle through {who}, {}", w.label())
            }
        }
    }

    /// The statistic's value in `run`.
    pub fn evaluate(&self, run: &RunView) -> Value {
        const NO_ESTIMATOR: Value = Value::None("the run lacks the estimator");
        const NO_SAMPLES: Value = Value::None("no finite samples");
        let get = |s: Series| s.points(run);
        let scalar = |v: Option<f64>, u: Unit| v.map_or(NO_SAMPLES, |v| Value::Scalar(v, u));
        match *self {
            Self::Range(s, w) => match get(s) {
                None => NO_ESTIMATOR,
                Some(p) => {
                    range(&p, w).map_or(NO_SAMPLES, |(lo, hi)| Value::Range(lo, hi, s.unit()))
                }
            },
            Self::Mean(s, w) => get(s).map_or(NO_ESTIMATOR, |p| scalar(mean(&p, w), s.unit())),
            Self::First(s) => get(s).map_or(NO_ESTIMATOR, |p| {
                scalar(inside(&p, Window::Run).next().map(|x| x.1), s.unit())
            }),
            Self::Last(s) => get(s).map_or(NO_ESTIMATOR, |p| {
                scalar(inside(&p, Window::Run).last().map(|x| x.1), s.unit())
            }),
            Self::Max(s, w) => get(s).map_or(NO_ESTIMATOR, |p| {
                scalar(range(&p, w).map(|r| r.1), s.unit())
            }),
            Self::Min(s, w) => get(s).map_or(NO_ESTIMATOR, |p| {
                scalar(range(&p, w).map(|r| r.0), s.unit())
            }),
            Self::HalfSpan(s, w) => get(s).map_or(NO_ESTIMATOR, |p| {
                scalar(range(&p, w).map(|(lo, hi)| (hi - lo) / 2.0), s.unit())
            }),
            Self::FirstTimeAtLeast {
                series,
                level,
                after_s,
            } => match get(series) {
                None => NO_ESTIMATOR,
                Some(p) => first_time_at_least(&p, level, after_s)
                    .map_or(Value::None("never reached"), |t| Value::Scalar(t, Unit::S)),
            },
            Self::FirstSampleTime(s) => get(s).map_or(NO_ESTIMATOR, |p| {
                scalar(inside(&p, Window::Run).next().map(|x| x.0), Unit::S)
            }),
            Self::LargestDeviation(e, t, w) => match (get(e), get(t)) {
                (Some(e_pts), Some(t_pts)) => {
                    scalar(largest_deviation(&e_pts, &t_pts, w), e.unit())
                }
                _ => NO_ESTIMATOR,
            },
            Self::MeanDeviation(e, t, w) => match (get(e), get(t)) {
                (Some(e_pts), Some(t_pts)) => scalar(mean_deviation(&e_pts, &t_pts, w), e.unit()),
                _ => NO_ESTIMATOR,
            },
            Self::CrossingLag {
                estimate,
                truth,
                after_s,
            } => match (get(estimate), get(truth)) {
                (Some(e_pts), Some(t_pts)) => {
                    let Some((t_truth, up)) = zero_crossing_after(&t_pts, after_s) else {
                        return Value::None("the truth does not cross zero");
                    };
                    crossing_in_direction(&e_pts, after_s, up)
                        .map_or(Value::None("the estimate does not cross zero"), |t_est| {
                            Value::Scalar(t_est - t_truth, Unit::S)
                        })
                }
                _ => NO_ESTIMATOR,
            },
            Self::Circle(path, w) => {
                let xy: Option<Vec<(f64, f64)>> = match path {
                    Path::Truth => Some(
                        run.truth
                            .iter()
                            .filter(|s| w.contains(s.t_s))
                            .map(|s| (s.x_m, s.y_m))
                            .collect(),
                    ),
                    Path::Estimator(name) => find(run, name).map(|est| {
                        est.iter()
                            .filter(|e| w.contains(e.t_s))
                            .map(|e| (e.x_m, e.y_m))
                            .collect()
                    }),
                };
                match xy {
                    None => NO_ESTIMATOR,
                    Some(xy) => {
                        fit_circle(&xy).map_or(Value::None("no circle fits"), |(x, y, r)| {
                            Value::Circle {
                                x_m: x,
                                y_m: y,
                                radius_m: r,
                            }
                        })
                    }
                }
            }
        }
    }
}

/// The steady-state window of the straight line and the circle
/// (`metrics.steady_state_window_s` of scenarios/straight.toml and
/// circle.toml) \[s\].
const STEADY: Window = Window::Between(20.0, 60.0);
/// The forward-backward-forward legs after the surge has settled: 8 s
/// (four time constants m / bx = 2 s) after each force change (0, 15, 30 s)
/// until the next (scenarios/forward_backward_forward.toml; the first is
/// its steady-state window).
const FBF_LEGS: [Window; 3] = [
    Window::Between(8.0, 15.0),
    Window::Between(23.0, 30.0),
    Window::Between(38.0, 45.0),
];
/// The force reversals of forward-backward-forward \[s\].
const FBF_REVERSALS_S: [f64; 2] = [15.0, 30.0];
/// The circle's second lap: the true lap takes 2π / 0.2 rad/s ≈ 31 s, so
/// from 30 s to the end of the run (most of a lap).
const SECOND_LAP: Window = Window::Between(30.0, 60.0);
/// 95 % of the straight line's 2 m/s steady surge (Fx / bx) \[m/s\]: the
/// truth approaches 2 m/s only asymptotically, so "reaches" means this.
const STRAIGHT_U_95_MPS: f64 = 1.9;
/// 95 % of the circle's 0.2 rad/s steady yaw rate (Mz / bψ) \[rad/s\].
const CIRCLE_R_95_RADPS: f64 = 0.19;
/// About 95 % of the circle's 1.92 m/s steady surge (less than the
/// straight line's 2 m/s: the turn's −r·v term) \[m/s\].
const CIRCLE_U_95_MPS: f64 = 1.8;

const SECONDARY: &str = super::SECONDARY_ESTIMATOR;

/// Map figures (11, 20): how far the end is, the GNSS scatter across the
/// path and each estimate's largest north error.
fn map_line() -> Vec<Stat> {
    let mut v = vec![
        Stat::Max(Series::Truth(Field::X), Window::Run),
        Stat::Range(Series::Gnss(1), Window::Run),
    ];
    for name in [PRIMARY_ESTIMATOR, SECONDARY] {
        v.push(Stat::LargestDeviation(
            Series::Output(name, Field::Y),
            Series::Truth(Field::Y),
            Window::Run,
        ));
    }
    v
}

/// Body figures of the straight line (12, 14–19, 24).
fn body_straight() -> Vec<Stat> {
    let u_hat = Series::BodyState(body::U);
    vec![
        Stat::FirstTimeAtLeast {
            series: u_hat,
            level: STRAIGHT_U_95_MPS,
            after_s: 0.0,
        },
        Stat::Range(u_hat, STEADY),
        Stat::Mean(u_hat, STEADY),
        Stat::LargestDeviation(u_hat, Series::Truth(Field::U), STEADY),
        Stat::FirstSampleTime(Series::PseudoSurge),
        Stat::Range(Series::PseudoSurge, Window::Run),
        Stat::Range(Series::PseudoSurge, STEADY),
        Stat::LargestDeviation(Series::BodyFix(1), Series::TruthBody(1), Window::Run),
        Stat::LargestDeviation(
            Series::BodyState(body::Y_R),
            Series::TruthBody(1),
            Window::Run,
        ),
    ]
}

/// Body figures of forward-backward-forward (21, 23): û on each settled
/// leg and how late it follows each reversal.
fn body_fbf() -> Vec<Stat> {
    let u_hat = Series::BodyState(body::U);
    let mut v: Vec<Stat> = FBF_LEGS
        .iter()
        .flat_map(|&w| [Stat::Range(u_hat, w), Stat::Mean(u_hat, w)])
        .collect();
    v.extend(FBF_REVERSALS_S.iter().map(|&after_s| Stat::CrossingLag {
        estimate: u_hat,
        truth: Series::Truth(Field::U),
        after_s,
    }));
    v
}

/// Body figures of the circle (26, 29).
fn body_circle() -> Vec<Stat> {
    let (u_hat, v_hat, r_hat) = (
        Series::BodyState(body::U),
        Series::BodyState(body::V),
        Series::BodyState(body::R),
    );
    vec![
        Stat::FirstTimeAtLeast {
            series: u_hat,
            level: CIRCLE_U_95_MPS,
            after_s: 0.0,
        },
        Stat::FirstTimeAtLeast {
            series: Series::Truth(Field::U),
            level: CIRCLE_U_95_MPS,
            after_s: 0.0,
        },
        Stat::Range(u_hat, STEADY),
        Stat::Mean(u_hat, STEADY),
        Stat::Mean(Series::Truth(Field::U), STEADY),
        Stat::Range(v_hat, STEADY),
        Stat::Mean(v_hat, STEADY),
        Stat::Mean(Series::Truth(Field::V), STEADY),
        Stat::Mean(Series::Truth(Field::Ay), STEADY),
        Stat::Mean(Series::Truth(Field::R), STEADY),
        Stat::FirstTimeAtLeast {
            series: r_hat,
            level: CIRCLE_R_95_RADPS,
            after_s: 0.0,
        },
        Stat::FirstTimeAtLeast {
            series: Series::Truth(Field::R),
            level: CIRCLE_R_95_RADPS,
            after_s: 0.0,
        },
        Stat::Max(r_hat, Window::Between(0.0, 20.0)),
        Stat::Range(r_hat, STEADY),
    ]
}

/// The statistics figure `spec` gets (none for the gain figure, which has
/// no run). The same list for every figure of one kind and scenario.
pub fn plan(spec: &FigureSpec) -> Vec<Stat> {
    let straight = spec.scenario_file == STRAIGHT;
    let fbf = spec.scenario_file == FBF;
    let u_out = |name| Series::Output(name, Field::U);
    match spec.kind {
        FigureKind::Gain => Vec::new(),
        FigureKind::Staircase { t_start_s, t_end_s } => {
            let w = Window::Between(t_start_s, t_end_s);
            let x_dev = (
                Series::Output(PRIMARY_ESTIMATOR, Field::X),
                Series::Truth(Field::X),
            );
            vec![
                Stat::Range(u_out(PRIMARY_ESTIMATOR), w),
                Stat::Mean(u_out(PRIMARY_ESTIMATOR), w),
                Stat::MeanDeviation(x_dev.0, x_dev.1, w),
                Stat::LargestDeviation(x_dev.0, x_dev.1, w),
            ]
        }
        FigureKind::Map if straight || fbf => map_line(),
        FigureKind::Map => [
            Path::Truth,
            Path::Estimator(PRIMARY_ESTIMATOR),
            Path::Estimator(SECONDARY),
        ]
        .into_iter()
        .enumerate()
        .map(|(i, p)| Stat::Circle(p, if i == 0 { STEADY } else { SECOND_LAP }))
        .collect(),
        FigureKind::Body if straight => {
            let mut v = body_straight();
            if spec.number == 12 {
                // The figure the README's paragraph on body-frame truth
                // cites, and the one its α sentence is about.
                v.insert(0, Stat::First(Series::TruthBody(0)));
                v.insert(
                    2,
                    Stat::FirstTimeAtLeast {
                        series: Series::Truth(Field::U),
                        level: STRAIGHT_U_95_MPS,
                        after_s: 0.0,
                    },
                );
                let alpha = Series::BodyState(body::ALPHA);
                v.push(Stat::Range(alpha, Window::Between(0.0, 10.0)));
                v.push(Stat::Range(alpha, Window::Between(10.0, 60.0)));
            }
            v
        }
        FigureKind::Body if fbf => body_fbf(),
        FigureKind::Body => body_circle(),
        FigureKind::Hybrid if straight => [PRIMARY_ESTIMATOR, SECONDARY]
            .into_iter()
            .flat_map(|name| {
                [
                    Stat::LargestDeviation(
                        Series::Output(name, Field::Y),
                        Series::Truth(Field::Y),
                        Window::Run,
                    ),
                    Stat::LargestDeviation(u_out(name), Series::Truth(Field::U), STEADY),
                ]
            })
            .collect(),
        FigureKind::Hybrid if fbf => {
            let x = Series::Truth(Field::X);
            let mut v = vec![
                Stat::Max(x, Window::Between(0.0, 30.0)),
                Stat::Min(x, Window::Between(15.0, 45.0)),
                Stat::Last(x),
            ];
            for name in [PRIMARY_ESTIMATOR, SECONDARY] {
                v.extend(FBF_REVERSALS_S.iter().map(|&after_s| Stat::CrossingLag {
                    estimate: u_out(name),
                    truth: Series::Truth(Field::U),
                    after_s,
                }));
            }
            v
        }
        FigureKind::Hybrid => {
            let mut v = vec![
                Stat::HalfSpan(Series::Truth(Field::X), SECOND_LAP),
                Stat::HalfSpan(Series::Truth(Field::Y), SECOND_LAP),
            ];
            for name in [PRIMARY_ESTIMATOR, SECONDARY] {
                v.push(Stat::HalfSpan(Series::Output(name, Field::X), SECOND_LAP));
                v.push(Stat::HalfSpan(Series::Output(name, Field::Y), SECOND_LAP));
            }
            v
        }
    }
}

/// The readings of figure `spec`, evaluated on the run it is drawn from.
pub fn figure_readings(spec: &FigureSpec, run: &RunView) -> Vec<Reading> {
    plan(spec)
        .iter()
        .map(|s| Reading {
            figure: spec.number,
            label: s.label(),
            value: s.evaluate(run),
        })
        .collect()
}

/// The command that writes the table, as its header names it.
pub fn command(seed: u64, only: Option<&[u32]>) -> String {
    let mut c = format!("vdbench reproduce --part figures --seed {seed}");
    if let Some(only) = only {
        let list: Vec<String> = only.iter().map(u32::to_string).collect();
        let _ = write!(c, " --only {}", list.join(","));
    }
    c
}

/// The Markdown file of `readings` (in the order given): a header naming
/// `command` and `seed`, then `| fig | reading | value |`. Same readings,
/// same bytes.
pub fn markdown(readings: &[Reading], command: &str, seed: u64) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "# Figure readings (seed {seed})");
    let _ = writeln!(s);
    let _ = writeln!(
        s,
        "Generated by `{command}` (seed {seed}); do not edit by hand. Each value is computed \
         from the series the figure plots (`vdbench_study::figures::readings`); a window is \
         inclusive, non-finite samples are skipped, and an estimate minus the truth takes \
         the truth interpolated at the estimate's times."
    );
    let _ = writeln!(s);
    let _ = writeln!(s, "| fig | reading | value |");
    let _ = writeln!(s, "|---|---|---|");
    for r in readings {
        let _ = writeln!(s, "| {} | {} | {} |", r.figure, r.label, r.value);
    }
    s
}

#[cfg(test)]
#[path = "readings_tests.rs"]
mod tests;
