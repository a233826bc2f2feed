//! Render one sample of every figure kind from synthetic data, for looking
//! at: `cargo run -p vdbench-plot --example gallery [OUT_DIR]` (default
//! /tmp/plotcheck). Nothing here is a result; the curves are made up.
// std math is fine in examples: only production code must give the same bits
// on every machine (issue 14, clippy.toml).
#![allow(clippy::disallowed_methods)]

use std::error::Error;
use std::f64::consts::PI;
use std::path::{Path, PathBuf};

use vdbench_plot::{
    break_at_jumps, grid_figure, line_figure, map_figure, step_points, sweep_figure, Mark, Panel,
    Series, SeriesStyle, SweepAxis, SweepLine, GRID_SIZE_PX, LINE_SIZE_PX, MAP_SIZE_PX,
    SWEEP_SIZE_PX,
};

/// Deterministic noise in [-1, 1] (splitmix64), so the gallery is the same
/// on every run.
fn noise(i: u64) -> f64 {
    let mut z = i.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^= z >> 31;
    (z >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
}

fn sampled(t_end: f64, dt: f64, f: impl Fn(f64) -> f64) -> Vec<(f64, f64)> {
    let n = (t_end / dt).round() as usize;
    (0..=n).map(|i| i as f64 * dt).map(|t| (t, f(t))).collect()
}

fn noisy(points: &[(f64, f64)], sigma: f64, seed: u64) -> Vec<(f64, f64)> {
    points
        .iter()
        .enumerate()
        .map(|(i, &(t, y))| (t, y + sigma * noise(seed * 1_000_003 + i as u64)))
        .collect()
}

/// Truth + measurements + estimate (+ optional secondary) for one panel.
fn state_panel(
    title: &str,
    y_label: &str,
    truth: impl Fn(f64) -> f64 + Copy,
    meas_dt: f64,
    meas_sigma: f64,
    seed: u64,
    secondary: bool,
) -> Panel {
    let truth_pts = sampled(60.0, 0.05, truth);
    let meas = noisy(&sampled(60.0, meas_dt, truth), meas_sigma, seed);
    // A lagging, smoothed "estimate" of the truth.
    let est = noisy(
        &sampled(60.0, 0.05, |t| truth((t - 0.4).max(0.0))),
        meas_sigma * 0.15,
        seed + 7,
    );
    let mut series = vec![
        Series::new("truth", truth_pts, SeriesStyle::Truth),
        Series::new("measurement", meas, SeriesStyle::Measurement),
        Series::new("cascade", est, SeriesStyle::Estimate),
    ];
    if secondary {
        let ekf = noisy(
            &sampled(60.0, 0.05, |t| truth(t) * 0.97),
            meas_sigma * 0.2,
            seed + 11,
        );
        series.push(Series::new("ins-ekf", ekf, SeriesStyle::Secondary));
    }
    Panel {
        title: title.into(),
        x_label: "t [s]".into(),
        y_label: y_label.into(),
        series,
    }
}

fn body_panels() -> Vec<Panel> {
    // Straight run: accelerate to 2 m/s over 10 s, then cruise.
    let u = |t: f64| if t < 10.0 { 0.2 * t } else { 2.0 };
    let x = |t: f64| {
        if t < 10.0 {
            0.1 * t * t
        } else {
            10.0 + 2.0 * (t - 10.0)
        }
    };
    let ax = |t: f64| if t < 10.0 { 0.2 } else { 0.0 };
    let yaw = |t: f64| 0.05 * (t / 8.0).sin();
    vec![
        state_panel("x position", "x_r [m]", x, 1.0, 0.5, 1, true),
        state_panel("surge velocity", "u [m/s]", u, 1.0, 0.3, 2, true),
        state_panel("surge acceleration", "a_x [m/s²]", ax, 0.05, 0.05, 3, false),
        state_panel("y position", "y_r [m]", |t| 0.01 * t, 1.0, 0.5, 4, true),
        state_panel("sway velocity", "v [m/s]", |_| 0.0, 1.0, 0.3, 5, true),
        state_panel(
            "sway acceleration",
            "a_y [m/s²]",
            |_| 0.0,
            0.05,
            0.05,
            6,
            false,
        ),
        state_panel("heading", "ψ [rad]", yaw, 0.05, 0.01, 7, false),
        state_panel(
            "yaw rate",
            "r [rad/s]",
            |t| 0.05 / 8.0 * (t / 8.0).cos(),
            0.05,
            0.002,
            8,
            false,
        ),
        state_panel(
            "yaw acceleration",
            "α [rad/s²]",
            |t| -0.05 / 64.0 * (t / 8.0).sin(),
            0.05,
            0.0005,
            9,
            false,
        ),
    ]
}

fn hybrid_panels() -> Vec<Panel> {
    let r = 10.0;
    let w = 0.2;
    let mut heading = state_panel(
        "heading",
        "ψ [rad]",
        move |t| (w * t + PI / 2.0) % (2.0 * PI) - PI,
        0.05,
        0.01,
        25,
        false,
    );
    // A wrapped angle: break the lines at the wraps instead of drawing them.
    for s in &mut heading.series {
        s.points = break_at_jumps(&s.points, PI);
    }
    vec![
        state_panel(
            "map x",
            "x [m]",
            move |t| r * (w * t).cos(),
            1.0,
            0.5,
            21,
            false,
        ),
        state_panel(
            "map x velocity",
            "ẋ [m/s]",
            move |t| -r * w * (w * t).sin(),
            1.0,
            0.3,
            22,
            false,
        ),
        state_panel(
            "map y",
            "y [m]",
            move |t| r * (w * t).sin(),
            1.0,
            0.5,
            23,
            false,
        ),
        state_panel(
            "map y velocity",
            "ẏ [m/s]",
            move |t| r * w * (w * t).cos(),
            1.0,
            0.3,
            24,
            false,
        ),
        heading,
        state_panel("yaw rate", "r [rad/s]", move |_| w, 0.05, 0.01, 26, false),
    ]
}

fn map_panel(circle: bool) -> Panel {
    let path = |t: f64| {
        if circle {
            (10.0 * (0.2 * t).cos(), 10.0 * (0.2 * t).sin())
        } else {
            let x = if t < 10.0 {
                0.1 * t * t
            } else {
                10.0 + 2.0 * (t - 10.0)
            };
            (x, 0.01 * t)
        }
    };
    let truth: Vec<_> = (0..=1200).map(|i| path(f64::from(i) * 0.05)).collect();
    let gnss: Vec<_> = (0..=60)
        .map(|i| {
            let (x, y) = path(f64::from(i));
            (
                x + 0.5 * noise(100 + i as u64),
                y + 0.5 * noise(200 + i as u64),
            )
        })
        .collect();
    let est: Vec<_> = (0..=1200)
        .map(|i| {
            let (x, y) = path((f64::from(i) * 0.05 - 0.3).max(0.0));
            (
                x + 0.05 * noise(300 + i as u64),
                y + 0.05 * noise(400 + i as u64),
            )
        })
        .collect();
    Panel {
        title: if circle {
            "circle, top-down"
        } else {
            "straight, top-down"
        }
        .into(),
        x_label: "x east [m]".into(),
        y_label: "y north [m]".into(),
        series: vec![
            Series::new("truth", truth, SeriesStyle::Truth),
            Series::new("GNSS", gnss, SeriesStyle::Measurement),
            Series::new("cascade", est, SeriesStyle::Estimate),
        ],
    }
}

fn sweep_line(label: &str, xs: &[f64], f: impl Fn(f64) -> f64, half: f64, seed: u64) -> SweepLine {
    SweepLine {
        label: label.into(),
        points: xs
            .iter()
            .enumerate()
            .map(|(i, &x)| {
                let m = f(x) + 0.01 * noise(seed + i as u64);
                let h = half * (1.0 + 0.5 * noise(seed + 50 + i as u64).abs());
                (x, m, m - h, m + h)
            })
            .collect(),
    }
}

fn main() -> Result<(), Box<dyn Error>> {
    let out: PathBuf = std::env::args_os()
        .nth(1)
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from("/tmp/plotcheck"));
    let at = |name: &str| -> PathBuf { out.join(name) };
    let report =
        |f: &vdbench_plot::FigureFiles| println!("{}  {}", f.png.display(), f.svg.display());

    let caption = "straight | cascade: n = 2, β = 1.35, sliding gain, GNSS 1 Hz σ = 0.5 m, \
                   IMU 20 Hz | seed 42 | body-frame states (rows x, y, ψ; columns position, \
                   velocity, acceleration)";
    report(&grid_figure(
        &at("body_grid"),
        caption,
        3,
        3,
        &body_panels(),
        GRID_SIZE_PX,
    )?);
    report(&grid_figure(
        &at("hybrid_grid"),
        "circle | cascade hybrid frame | GNSS 1 Hz | seed 7",
        3,
        2,
        &hybrid_panels(),
        GRID_SIZE_PX,
    )?);
    report(&map_figure(
        &at("map_straight"),
        "straight | seed 42",
        &map_panel(false),
        MAP_SIZE_PX,
    )?);
    report(&map_figure(
        &at("map_circle"),
        "circle | seed 7",
        &map_panel(true),
        MAP_SIZE_PX,
    )?);

    synthetic_figures(&out)?;
    sweep_figures(&out)?;
    missing_data_figure(&out)?;
    check_dir(&out)
}

/// Prints where a figure went.
fn show(f: &vdbench_plot::FigureFiles) {
    println!("{}  {}", f.png.display(), f.svg.display());
}

/// Figs 7/8 and 9: the staircase and the gain profile, synthetic.
fn synthetic_figures(out: &Path) -> Result<(), Box<dyn Error>> {
    // Fig 9: sliding gain over one GNSS interval.
    let gain = Panel {
        title: "sliding covariance gain over one GNSS interval".into(),
        x_label: "time since last fix Δt [s]".into(),
        y_label: "gain G(Δt) [-]".into(),
        series: vec![
            Series::new(
                "sliding",
                sampled(1.0, 0.01, |t| (1.0 - t).powi(2)),
                SeriesStyle::Estimate,
            ),
            Series::new(
                "binary",
                step_points(&[(0.0, 1.0), (0.05, 0.0), (1.0, 0.0)]),
                SeriesStyle::Custom {
                    rgb: (150, 60, 200),
                    mark: Mark::Line,
                },
            ),
            Series::new(
                "GNSS sample",
                vec![(0.0, 1.0), (1.0, 1.0)],
                SeriesStyle::Measurement,
            ),
        ],
    };
    show(&line_figure(
        &out.join("gain_profile"),
        "Fig 9 | synthetic",
        &gain,
        LINE_SIZE_PX,
    )?);

    // Figs 7/8: staircase of a 1 Hz GNSS against a 20 Hz estimator loop.
    let truth = sampled(5.0, 0.05, |t| 2.0 * t);
    let fixes: Vec<_> = (0..=5)
        .map(|i| (f64::from(i), 2.0 * f64::from(i)))
        .collect();
    let stairs = Panel {
        title: "unmitigated 1 Hz GNSS seen by a 20 Hz loop".into(),
        x_label: "t [s]".into(),
        y_label: "x [m]".into(),
        series: vec![
            Series::new("truth", truth, SeriesStyle::Truth),
            Series::new("held GNSS", step_points(&fixes), SeriesStyle::Estimate),
            Series::new("GNSS fix", fixes, SeriesStyle::Measurement),
            Series::new(
                "bound",
                vec![(0.0, 9.0), (5.0, 9.0)],
                SeriesStyle::Reference,
            ),
        ],
    };
    show(&line_figure(
        &out.join("staircase"),
        "Figs 7/8 | synthetic",
        &stairs,
        LINE_SIZE_PX,
    )?);
    Ok(())
}

/// The sweep figures: log, linear and categorical axes.
fn sweep_figures(out: &Path) -> Result<(), Box<dyn Error>> {
    // Sweeps.
    let rates = [1.0, 2.0, 4.0, 8.0];
    let lines = [
        sweep_line("cascade", &rates, |f| 1.0 - 0.3 / f, 0.03, 1),
        sweep_line("naive-ca", &rates, |f| 1.0 - 0.5 / f, 0.05, 2),
        sweep_line("ins-ekf", &rates, |f| 1.0 - 0.1 / f, 0.02, 3),
    ];
    show(&sweep_figure(
        &out.join("sweep_gnss_rate"),
        "claim 1: steady-state velocity ratio vs GNSS rate | straight | 200 runs, 95 % CI",
        "GNSS rate [Hz]",
        "vel_ss_ratio [-]",
        &lines,
        Some(("ideal = 1", 1.0)),
        &SweepAxis::Log10,
        SWEEP_SIZE_PX,
    )?);
    let betas: Vec<f64> = (0..13).map(|i| 1.0 + 0.05 * f64::from(i)).collect();
    let lines = [
        sweep_line(
            "forward-backward-forward",
            &betas,
            |b| 0.2 * (b - 1.35).powi(2) + 0.1,
            0.01,
            4,
        ),
        sweep_line(
            "straight",
            &betas,
            |b| 0.3 * (b - 1.3).powi(2) + 0.08,
            0.015,
            5,
        ),
    ];
    show(&sweep_figure(
        &out.join("sweep_beta"),
        "claim 3: velocity RMSE vs β | 1 Hz GNSS, 20 Hz IMU",
        "β [-]",
        "velocity RMSE [m/s]",
        &lines,
        None,
        &SweepAxis::Linear,
        SWEEP_SIZE_PX,
    )?);
    let cats = vec![(0.0, "sliding".to_string()), (1.0, "binary".to_string())];
    let lines = [
        sweep_line("cascade", &[0.0, 1.0], |p| 0.4 + 0.1 * p, 0.02, 6),
        sweep_line("naive-ca", &[0.0, 1.0], |p| 0.6 + 0.02 * p, 0.03, 7),
    ];
    show(&sweep_figure(
        &out.join("sweep_profile"),
        "claim 4: circle, velocity RMSE by gain profile",
        "gain profile",
        "velocity RMSE [m/s]",
        &lines,
        Some(("DR bound 1 m/s", 1.0)),
        &SweepAxis::Categorical(cats),
        SWEEP_SIZE_PX,
    )?);
    Ok(())
}

/// Missing data: an all-NaN series, an empty series and an empty panel.
fn missing_data_figure(out: &Path) -> Result<(), Box<dyn Error>> {
    // Missing data: an all-NaN series, an empty series and an empty panel.
    let mut panels = body_panels();
    panels[1].series[1]
        .points
        .iter_mut()
        .for_each(|p| p.1 = f64::NAN);
    panels[4].series.clear();
    panels[8]
        .series
        .push(Series::new("diagnostics", vec![], SeriesStyle::Secondary));
    show(&grid_figure(
        &out.join("missing_data"),
        "missing data | NaN and empty series",
        3,
        3,
        &panels,
        GRID_SIZE_PX,
    )?);
    Ok(())
}

fn check_dir(out: &Path) -> Result<(), Box<dyn Error>> {
    let n = std::fs::read_dir(out)?.count();
    println!("{n} files in {}", out.display());
    Ok(())
}
