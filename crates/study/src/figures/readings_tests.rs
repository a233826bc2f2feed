//! Tests of the figure readings: each statistic on hand-made traces with
//! hand-computed values, the labels, the table and the plan.

use super::*;
use approx::assert_relative_eq;
use vdbench_types::{portable, CascadeDiagnostics, GnssFix, ImuSample, Trace};

/// v = 2 t at t = 0, 1, …, 10, with a NaN at t = 3.
fn ramp() -> Vec<(f64, f64)> {
    (0..=10)
        .map(|k| {
            let t = k as f64;
            (t, if k == 3 { f64::NAN } else { 2.0 * t })
        })
        .collect()
}

#[test]
fn range_and_mean_of_a_ramp_skip_non_finite_samples() {
    let p = ramp();
    // 2–5 s: values 4, (NaN), 8, 10.
    assert_eq!(range(&p, Window::Between(2.0, 5.0)), Some((4.0, 10.0)));
    assert_relative_eq!(mean(&p, Window::Between(2.0, 5.0)).unwrap(), 22.0 / 3.0);
    assert_eq!(range(&p, Window::Run), Some((0.0, 20.0)));
    assert_eq!(range(&p, Window::Between(10.5, 12.0)), None);
    assert_eq!(mean(&p, Window::Between(3.0, 3.0)), None);
}

#[test]
fn first_time_at_least_is_the_first_grid_time_past_the_level() {
    // u = 0.5 t on a 0.25 s grid: 0.5 t >= 1.9 first at t = 4.0 (3.8 is off-grid).
    let p: Vec<(f64, f64)> = (0..=40)
        .map(|k| (k as f64 * 0.25, 0.5 * k as f64 * 0.25))
        .collect();
    assert_eq!(first_time_at_least(&p, 1.9, 0.0), Some(4.0));
    assert_eq!(first_time_at_least(&p, 1.9, 5.0), Some(5.0));
    assert_eq!(first_time_at_least(&p, 6.0, 0.0), None);
}

#[test]
fn interpolation_is_linear_inside_and_none_outside() {
    let truth = [(0.0, 0.0), (1.0, 10.0), (2.0, 20.0)];
    assert_relative_eq!(interpolate(&truth, 0.5).unwrap(), 5.0);
    assert_eq!(interpolate(&truth, 2.0), Some(20.0));
    assert_eq!(interpolate(&truth, 0.0), Some(0.0));
    assert_eq!(interpolate(&truth, 2.5), None);
    assert_eq!(interpolate(&truth, -1.0), None);
}

#[test]
fn deviation_keeps_the_sign_of_the_largest_magnitude() {
    let truth = [(0.0, 0.0), (1.0, 10.0), (2.0, 20.0)];
    // Truth at 0.5 s is 5, at 1.5 s 15: deviations +1 and −3.
    let est = [(0.5, 6.0), (1.5, 12.0), (3.0, 99.0)];
    assert_eq!(largest_deviation(&est, &truth, Window::Run), Some(-3.0));
    assert_eq!(mean_deviation(&est, &truth, Window::Run), Some(-1.0));
    assert_eq!(
        largest_deviation(&est, &truth, Window::Between(0.0, 1.0)),
        Some(1.0)
    );
}

#[test]
fn zero_crossings_and_their_direction() {
    let p = [(0.0, 1.0), (1.0, 0.5), (2.0, -0.5), (3.0, -1.0), (4.0, 0.5)];
    assert_eq!(zero_crossing_after(&p, 0.0), Some((2.0, false)));
    assert_eq!(zero_crossing_after(&p, 2.5), Some((4.0, true)));
    assert_eq!(crossing_in_direction(&p, 0.0, true), Some(4.0));
    assert_eq!(zero_crossing_after(&p, 4.0), None);
}

#[test]
fn a_circle_through_exact_points_is_recovered() {
    // Centre (−0.5, 9.3), radius 9.6, every 30° of one lap.
    let pts: Vec<(f64, f64)> = (0..12)
        .map(|k| {
            let a = k as f64 * std::f64::consts::PI / 6.0;
            (-0.5 + 9.6 * portable::cos(a), 9.3 + 9.6 * portable::sin(a))
        })
        .collect();
    let (x, y, r) = fit_circle(&pts).expect("fits");
    assert_relative_eq!(x, -0.5, epsilon = 1e-9);
    assert_relative_eq!(y, 9.3, epsilon = 1e-9);
    assert_relative_eq!(r, 9.6, epsilon = 1e-9);
    // A quarter arc is enough for three exact unknowns.
    let (x, y, r) = fit_circle(&pts[..4]).expect("arc fits");
    assert_relative_eq!(x, -0.5, epsilon = 1e-9);
    assert_relative_eq!(y, 9.3, epsilon = 1e-9);
    assert_relative_eq!(r, 9.6, epsilon = 1e-9);
    assert_eq!(fit_circle(&[(0.0, 0.0), (1.0, 1.0), (2.0, 2.0)]), None);
    assert_eq!(fit_circle(&pts[..2]), None);
}

#[test]
fn values_print_with_their_unit_and_no_negative_zero() {
    assert_eq!(Value::Scalar(-0.001, Unit::M).to_string(), "0.00 m");
    assert_eq!(Value::Scalar(-3.786, Unit::M).to_string(), "-3.79 m");
    assert_eq!(
        Value::Scalar(0.2434, Unit::Radps).to_string(),
        "0.243 rad/s"
    );
    assert_eq!(
        Value::Range(-2.5, 5.0, Unit::Mps).to_string(),
        "-2.50 to 5.00 m/s"
    );
    assert_eq!(
        Value::Circle {
            x_m: -0.5,
            y_m: 9.3,
            radius_m: 9.6
        }
        .to_string(),
        "centre (-0.50, 9.30) m, radius 9.60 m"
    );
    assert_eq!(
        Value::None("never reached").to_string(),
        "none (never reached)"
    );
}

#[test]
fn labels_name_the_series_the_statistic_and_the_window() {
    assert_eq!(
        Stat::Range(Series::BodyState(body::U), STEADY).label(),
        "û (cascade body filter), min to max, 20–60 s"
    );
    assert_eq!(
        Stat::FirstTimeAtLeast {
            series: Series::Truth(Field::U),
            level: 1.9,
            after_s: 0.0
        }
        .label(),
        "first time u (truth) ≥ 1.9 m/s"
    );
    assert_eq!(
        Stat::LargestDeviation(Series::BodyFix(1), Series::TruthBody(1), Window::Run).label(),
        "b_y (cascade, fresh fixes) − y_r (truth, body frame), signed value of largest \
         magnitude, whole run"
    );
}

fn truth(t_s: f64, x_m: f64, u_mps: f64) -> TruthSample {
    TruthSample {
        t_s,
        x_m,
        u_mps,
        ..Default::default()
    }
}

/// A cascade estimate whose body filter's û is `u_body` and whose output
/// x̂_m is `x_m`, with its diagnostics.
fn estimate(t_s: f64, x_m: f64, u_body: f64, fresh: bool) -> (Estimate, CascadeDiagnostics) {
    let mut body_state = [0.0; 9];
    body_state[body::U] = u_body;
    let e = Estimate {
        x_m,
        u_mps: u_body,
        fresh_gnss: fresh,
        ..Estimate::nan(t_s)
    };
    let d = CascadeDiagnostics {
        v_fd_mps: [f64::NAN; 2],
        v_tr_mps: [0.0; 2],
        z_v_mps: [if t_s >= 1.0 { 2.0 * t_s } else { f64::NAN }, 0.0],
        var_v: 1.0,
        gain_gnss: 1.0,
        gain_imu: 1.0,
        body_pos_m: [x_m, 0.0],
        body_state,
        body_var: [1.0; 9],
    };
    (e, d)
}

/// A straight run of 0–3 s: truth x = t, u = 1; the cascade's x̂ = t + 0.5
/// and û = 1 + 0.1 t; GNSS at 0 and 2 s on the truth; no ins-ekf.
type Traces = (Vec<TruthSample>, Vec<GnssFix>, Vec<(String, Trace)>);

fn tiny_run() -> Traces {
    let times = [0.0, 1.0, 2.0, 3.0];
    let truth: Vec<TruthSample> = times.iter().map(|&t| truth(t, t, 1.0)).collect();
    let gnss = vec![
        GnssFix::position(0.0, 0.0, 0.0),
        GnssFix::position(2.0, 2.0, 0.0),
    ];
    let mut est = Trace::default();
    for &t in &times {
        let (e, d) = estimate(t, t + 0.5, 1.0 + 0.1 * t, t == 0.0 || t == 2.0);
        est.push(&e, Some(&d));
    }
    (truth, gnss, vec![(PRIMARY_ESTIMATOR.to_string(), est)])
}

#[test]
fn statistics_evaluate_on_the_plotted_series_of_a_run() {
    let (truth, gnss, estimates) = tiny_run();
    let imu: Vec<ImuSample> = Vec::new();
    let run = RunView {
        truth: &truth,
        gnss: &gnss,
        imu: &imu,
        estimates: &estimates,
        caption: "",
    };
    let u_hat = Series::BodyState(body::U);
    assert_eq!(
        Stat::Range(u_hat, Window::Between(1.0, 3.0)).evaluate(&run),
        Value::Range(1.1, 1.3, Unit::Mps)
    );
    assert_eq!(
        Stat::MeanDeviation(
            Series::Output(PRIMARY_ESTIMATOR, Field::X),
            Series::Truth(Field::X),
            Window::Run
        )
        .evaluate(&run),
        Value::Scalar(0.5, Unit::M)
    );
    // z_v exists from 1 s on.
    assert_eq!(
        Stat::FirstSampleTime(Series::PseudoSurge).evaluate(&run),
        Value::Scalar(1.0, Unit::S)
    );
    assert_eq!(
        Stat::Range(Series::PseudoSurge, Window::Run).evaluate(&run),
        Value::Range(2.0, 6.0, Unit::Mps)
    );
    // b_x at the fresh fixes (0 and 2 s) is x̂ = 0.5, 2.5.
    assert_eq!(
        Stat::Range(Series::BodyFix(0), Window::Run).evaluate(&run),
        Value::Range(0.5, 2.5, Unit::M)
    );
    assert_eq!(
        Stat::Last(Series::Truth(Field::X)).evaluate(&run),
        Value::Scalar(3.0, Unit::M)
    );
    assert_eq!(
        Stat::Range(Series::Output(SECONDARY, Field::U), Window::Run).evaluate(&run),
        Value::None("the run lacks the estimator")
    );
    assert_eq!(
        Stat::FirstTimeAtLeast {
            series: u_hat,
            level: 5.0,
            after_s: 0.0
        }
        .evaluate(&run),
        Value::None("never reached")
    );
}

#[test]
fn every_figure_with_a_run_has_readings_with_distinct_labels() {
    for spec in crate::reproduce::FIGURES {
        let labels: Vec<String> = plan(spec).iter().map(Stat::label).collect();
        if spec.kind == FigureKind::Gain {
            assert!(labels.is_empty(), "fig {}", spec.number);
            continue;
        }
        assert!(!labels.is_empty(), "fig {}", spec.number);
        let mut unique = labels.clone();
        unique.sort();
        unique.dedup();
        assert_eq!(
            unique.len(),
            labels.len(),
            "fig {}: {labels:?}",
            spec.number
        );
    }
}

#[test]
fn the_table_has_a_header_naming_the_command_and_one_row_per_reading() {
    let readings = vec![
        Reading {
            figure: 12,
            label: "û (cascade body filter), min to max, 20–60 s".into(),
            value: Value::Range(1.2, 2.9, Unit::Mps),
        },
        Reading {
            figure: 25,
            label: "circle".into(),
            value: Value::None("no circle fits"),
        },
    ];
    let cmd = command(1, Some(&[12, 25]));
    assert_eq!(
        cmd,
        "vdbench reproduce --part figures --seed 1 --only 12,25"
    );
    let md = markdown(&readings, &cmd, 1);
    assert_eq!(md, markdown(&readings, &cmd, 1));
    assert!(md.starts_with("# Figure readings (seed 1)\n\nGenerated by `vdbench reproduce"));
    let rows: Vec<&str> = md.lines().filter(|l| l.starts_with('|')).collect();
    assert_eq!(
        rows,
        [
            "| fig | reading | value |",
            "|---|---|---|",
            "| 12 | û (cascade body filter), min to max, 20–60 s | 1.20 to 2.90 m/s |",
            "| 25 | circle | none (no circle fits) |",
        ]
    );
}
