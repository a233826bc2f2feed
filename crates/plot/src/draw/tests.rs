use super::*;
use plotters::prelude::{BitMapBackend, IntoDrawingArea};

#[test]
fn step_points_hold_each_value_until_the_next_sample() {
    let s = step_points(&[(0.0, 1.0), (1.0, 3.0), (2.0, 2.0)]);
    assert_eq!(
        s,
        vec![(0.0, 1.0), (1.0, 1.0), (1.0, 3.0), (2.0, 3.0), (2.0, 2.0)]
    );
    assert!(step_points(&[]).is_empty());
    assert_eq!(step_points(&[(4.0, 5.0)]), vec![(4.0, 5.0)]);
}

#[test]
fn jumps_beyond_the_limit_become_gaps() {
    let pts = [(0.0, 3.0), (1.0, 3.1), (2.0, -3.1), (3.0, -3.0)];
    let out = break_at_jumps(&pts, std::f64::consts::PI);
    assert_eq!(out.len(), 5);
    assert!(out[2].0.is_nan() && out[2].1.is_nan());
    assert_eq!(out[3], (2.0, -3.1));
    assert_eq!(break_at_jumps(&pts, f64::NAN), pts.to_vec());
    assert_eq!(break_at_jumps(&pts, -1.0), pts.to_vec());
}

#[test]
fn parts_tile_the_length_exactly() {
    let cells: Vec<_> = (0..3).map(|i| part(8, 1484, i, 3)).collect();
    assert_eq!(cells, vec![(8, 494), (502, 495), (997, 495)]);
    assert_eq!(cells[2].0 + cells[2].1, 8 + 1484);
}

#[test]
fn legend_has_one_entry_per_style_and_label() {
    let p = Panel {
        series: vec![
            Series::new("truth", vec![], SeriesStyle::Truth),
            Series::new("GNSS", vec![], SeriesStyle::Measurement),
            Series::new("truth", vec![], SeriesStyle::Truth),
            Series::new("", vec![], SeriesStyle::Estimate),
        ],
        ..Panel::default()
    };
    let e = legend_entries([&p, &p]);
    assert_eq!(e.len(), 2);
    assert_eq!(e[0].1, "truth");
    assert_eq!(e[1].1, "GNSS");
}

#[test]
fn z_order_puts_truth_on_top_and_markers_below() {
    assert!(z_order(SeriesStyle::Truth) > z_order(SeriesStyle::Estimate));
    assert!(z_order(SeriesStyle::Estimate) > z_order(SeriesStyle::Secondary));
    assert!(z_order(SeriesStyle::Measurement) < z_order(SeriesStyle::Reference));
}

/// Render into memory and hand back the RGB buffer.
fn render<F: Figure>(fig: &F, size: (u32, u32)) -> Vec<u8> {
    let mut buf = vec![0u8; (size.0 * size.1 * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buf, size).into_drawing_area();
        fig.draw(&root, Target::Raster).unwrap();
        root.present().unwrap();
    }
    buf
}

fn pixel(buf: &[u8], w: u32, x: u32, y: u32) -> [u8; 3] {
    let i = ((y * w + x) * 3) as usize;
    [buf[i], buf[i + 1], buf[i + 2]]
}

/// The outer `margin` pixels of the image are untouched white: nothing
/// (caption, legend, tick labels, axis descriptions) ran off the edge.
fn assert_white_border(buf: &[u8], (w, h): (u32, u32), margin: u32) {
    for y in 0..h {
        for x in 0..w {
            let edge = x < margin || y < margin || x >= w - margin || y >= h - margin;
            if edge {
                assert_eq!(pixel(buf, w, x, y), [255, 255, 255], "ink at ({x}, {y})");
            }
        }
    }
}

fn sample_panel(title: &str) -> Panel {
    let t: Vec<f64> = (0..=200).map(|i| f64::from(i) * 0.3).collect();
    Panel {
        title: title.into(),
        x_label: "t [s]".into(),
        y_label: "velocity u [m/s]".into(),
        series: vec![
            Series::new(
                "truth",
                t.iter()
                    .map(|&t| (t, -1234.5 * portable::sin(t / 9.0)))
                    .collect(),
                SeriesStyle::Truth,
            ),
            Series::new(
                "GNSS",
                t.iter()
                    .step_by(5)
                    .map(|&t| (t, -1234.5 * portable::sin(t / 9.0) + 40.0))
                    .collect(),
                SeriesStyle::Measurement,
            ),
        ],
    }
}

#[test]
fn grid_plot_areas_match_the_plan_and_nothing_touches_the_border() {
    font::ensure_registered().unwrap();
    let mut panels: Vec<Panel> = (0..9)
        .map(|i| sample_panel(&format!("panel {i}")))
        .collect();
    // Panel 1 gets a note line under its title; its row must still align.
    panels[1].series[1].points.clear();
    let size = crate::GRID_SIZE_PX;
    let long = "scenario straight, GNSS 1 Hz σ 0.5 m, IMU 20 Hz, cascade n = 2, β = 1.35, \
                sliding profile, seed 42; "
        .repeat(3);
    let fig = GridFigure::plan(&long, 3, 3, &panels, size).unwrap();
    assert!(fig.header.caption.len() >= 2, "long caption wraps");
    // The chart plotters builds has exactly the plotting area we planned.
    let mut buf = vec![0u8; (size.0 * size.1 * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buf, size).into_drawing_area();
        for (cell, plan, _) in &fig.cells {
            let chart = draw_frame(&cell_area(&root, *cell), plan).unwrap();
            assert_eq!(chart.plotting_area().dim_in_pixel(), plan.plot_px);
        }
    }
    let buf = render(&fig, size);
    assert_white_border(&buf, size, 3);
    // The frames of one column line up (same y label area), and of one
    // row (same top margin).
    assert_eq!(fig.cells[0].1.y_area_px, fig.cells[3].1.y_area_px);
    assert_eq!(fig.cells[3].1.y_area_px, fig.cells[6].1.y_area_px);
    assert_eq!(fig.cells[1].1.note.len(), 1);
    assert_eq!(fig.cells[0].1.margin.0, fig.cells[1].1.margin.0);
    assert_eq!(fig.cells[2].1.margin.0, fig.cells[1].1.margin.0);
    assert!(
        fig.cells[3].1.margin.0 < fig.cells[1].1.margin.0,
        "row 2 has no note"
    );
}

#[test]
fn caption_and_legend_ink_the_header() {
    font::ensure_registered().unwrap();
    let p = sample_panel("");
    let size = crate::LINE_SIZE_PX;
    let fig = SingleFigure::plan("caption text", &p, size, Aspect::Free).unwrap();
    let buf = render(&fig, size);
    let h = fig.header.height_px;
    let dark = (0..h)
        .flat_map(|y| (0..size.0).map(move |x| (x, y)))
        .filter(|&(x, y)| pixel(&buf, size.0, x, y).iter().all(|c| *c < 100))
        .count();
    // Glyphs of "caption text", "truth" and the black dashed sample.
    assert!(dark > 200, "only {dark} dark header pixels");
    // Red legend markers for GNSS.
    let red = (0..h)
        .flat_map(|y| (0..size.0).map(move |x| (x, y)))
        .filter(|&(x, y)| pixel(&buf, size.0, x, y) == [220, 30, 30])
        .count();
    assert!(red > 10, "{red} red header pixels");
    assert_white_border(&buf, size, 3);
}

#[test]
fn map_chart_has_equal_metres_per_pixel() {
    font::ensure_registered().unwrap();
    let p = Panel {
        title: "map".into(),
        x_label: "x east [m]".into(),
        y_label: "y north [m]".into(),
        series: vec![Series::new(
            "truth",
            (0..=100)
                .map(|i| (f64::from(i), 0.02 * f64::from(i)))
                .collect(),
            SeriesStyle::Truth,
        )],
    };
    let size = crate::MAP_SIZE_PX;
    let fig = SingleFigure::plan("map", &p, size, Aspect::Equal).unwrap();
    let mut buf = vec![0u8; (size.0 * size.1 * 3) as usize];
    let root = BitMapBackend::with_buffer(&mut buf, size).into_drawing_area();
    let chart = draw_frame(&cell_area(&root, fig.cell), &fig.frame).unwrap();
    // Measure on the real chart: 100 m along x and 100 m along y must
    // span the same number of pixels.
    let o = chart.backend_coord(&(0.0, 0.0));
    let ex = chart.backend_coord(&(100.0, 0.0));
    let ey = chart.backend_coord(&(0.0, 100.0));
    let (dx, dy) = (ex.0 - o.0, o.1 - ey.1);
    assert!((dx - dy).abs() <= 1, "100 m = {dx} px in x, {dy} px in y");
    assert!(dx > 500, "the path fills the map ({dx} px)");
}

#[test]
fn sweep_rejects_bad_input_with_typed_errors() {
    font::ensure_registered().unwrap();
    let line = |pts| SweepLine {
        label: "cascade".into(),
        points: pts,
    };
    let size = crate::SWEEP_SIZE_PX;
    let e = SweepFigure::plan(
        "",
        "x",
        "y",
        &[line(vec![(0.0, 1.0, 0.9, 1.1)])],
        None,
        &SweepAxis::Log10,
        size,
    )
    .err();
    assert!(matches!(e, Some(PlotError::NonPositiveLogX { x, .. }) if x == 0.0));
    let e = SweepFigure::plan(
        "",
        "x",
        "y",
        &[line(vec![(1.0, 1.0, 1.2, 0.8)])],
        None,
        &SweepAxis::Linear,
        size,
    )
    .err();
    assert!(
        matches!(e, Some(PlotError::CiOutOfOrder { ci_low, ci_high, .. }) if ci_low == 1.2 && ci_high == 0.8)
    );
    let e = SweepFigure::plan(
        "",
        "x",
        "y",
        &[],
        None,
        &SweepAxis::Categorical(vec![]),
        size,
    )
    .err();
    assert!(matches!(e, Some(PlotError::NoCategories)));
    let cats = SweepAxis::Categorical(vec![(f64::NAN, "binary".into())]);
    let e = SweepFigure::plan("", "x", "y", &[], None, &cats, size).err();
    assert!(matches!(e, Some(PlotError::NonFiniteCategory { .. })));
}

#[test]
fn sweep_with_only_nan_draws_a_no_data_panel() {
    font::ensure_registered().unwrap();
    let lines = [SweepLine {
        label: "cascade".into(),
        points: vec![
            (f64::NAN, 1.0, 0.0, 2.0),
            (1.0, f64::NAN, f64::NAN, f64::NAN),
        ],
    }];
    let size = crate::SWEEP_SIZE_PX;
    let fig = SweepFigure::plan(
        "c",
        "x",
        "y",
        &lines,
        Some(("bound", f64::NAN)),
        &SweepAxis::Linear,
        size,
    )
    .unwrap();
    assert!(fig.notes.no_data);
    assert!(fig.reference.is_none());
    let buf = render(&fig, size);
    assert_white_border(&buf, size, 3);
}
