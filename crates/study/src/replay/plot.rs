//! The figures of `vdbench replay --plot`: the path and the body velocities
//! of the first seed against the RTK reference.

use std::path::Path;

use anyhow::{Context, Result};
use vdbench_types::{GnssFix, TruthSample};

/// Draws `figures/map` (reference, degraded GNSS, every estimate) and
/// `figures/velocity` (u and v against the reference). Returns the count.
pub fn plot_first_seed(
    out_dir: &Path,
    log_name: &str,
    reference: &[TruthSample],
    gnss: &[GnssFix],
    traces: &[(String, vdbench_types::Trace)],
) -> Result<usize> {
    use vdbench_plot::{Mark, Panel, Series, SeriesStyle};
    let dir = out_dir.join("figures");
    std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
    let palette = [
        (0, 150, 0),
        (0, 90, 200),
        (200, 120, 0),
        (140, 0, 160),
        (0, 160, 160),
        (120, 80, 20),
        (230, 0, 130),
        (100, 100, 100),
    ];
    let style = |i: usize| SeriesStyle::Custom {
        rgb: palette[i % palette.len()],
        mark: Mark::Line,
    };
    let mut map = Panel {
        title: format!("{log_name}: path"),
        x_label: "x east [m]".into(),
        y_label: "y north [m]".into(),
        series: vec![
            Series::new(
                "RTK reference",
                reference.iter().map(|r| (r.x_m, r.y_m)).collect(),
                SeriesStyle::Truth,
            ),
            Series::new(
                "degraded GNSS",
                gnss.iter().map(|f| (f.x_m, f.y_m)).collect(),
                SeriesStyle::Measurement,
            ),
        ],
    };
    for (i, (name, est)) in traces.iter().enumerate() {
        map.series.push(Series::new(
            name.clone(),
            est.iter().map(|e| (e.x_m, e.y_m)).collect(),
            style(i),
        ));
    }
    vdbench_plot::map_figure(&dir.join("map"), log_name, &map, vdbench_plot::MAP_SIZE_PX)
        .context("drawing the map figure")?;
    let panel = |title: &str,
                 y_label: &str,
                 truth: fn(&TruthSample) -> f64,
                 est: fn(&vdbench_types::Estimate) -> f64| {
        let mut p = Panel {
            title: title.into(),
            x_label: "t [s]".into(),
            y_label: y_label.into(),
            series: vec![Series::new(
                "RTK reference",
                reference.iter().map(|r| (r.t_s, truth(r))).collect(),
                SeriesStyle::Truth,
            )],
        };
        for (i, (name, e)) in traces.iter().enumerate() {
            p.series.push(Series::new(
                name.clone(),
                e.iter().map(|e| (e.t_s, est(e))).collect(),
                style(i),
            ));
        }
        p
    };
    let panels = [
        panel("surge u", "u [m/s]", |r| r.u_mps, |e| e.u_mps),
        panel("sway v", "v [m/s]", |r| r.v_mps, |e| e.v_mps),
    ];
    vdbench_plot::grid_figure(
        &dir.join("velocity"),
        &format!("{log_name}: body-frame velocity"),
        2,
        1,
        &panels,
        (1500, 900),
    )
    .context("drawing the velocity figure")?;
    Ok(2)
}
