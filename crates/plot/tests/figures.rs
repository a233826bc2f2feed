//! Integration tests of the public figure API: files, sizes, missing data,
//! typed errors, and the embedded-font guarantee.

use std::fs;
use std::path::Path;

use vdbench_plot::{
    grid_figure, line_figure, map_figure, sweep_figure, FigureFiles, Panel, PlotError, Series,
    SeriesStyle, SweepAxis, SweepLine, GRID_SIZE_PX, LINE_SIZE_PX, MAP_SIZE_PX, SWEEP_SIZE_PX,
};

/// Width and height from a PNG's IHDR chunk (bytes 16..24, big-endian),
/// after checking the signature and chunk type.
fn png_size(path: &Path) -> (u32, u32) {
    let b = fs::read(path).unwrap();
    assert!(b.len() > 100, "{path:?} is only {} bytes", b.len());
    assert_eq!(&b[..8], b"\x89PNG\r\n\x1a\n", "{path:?} is not a PNG");
    assert_eq!(&b[12..16], b"IHDR");
    let w = u32::from_be_bytes([b[16], b[17], b[18], b[19]]);
    let h = u32::from_be_bytes([b[20], b[21], b[22], b[23]]);
    (w, h)
}

/// Width and height attributes of the root `<svg>` element.
fn svg_size(path: &Path) -> (u32, u32) {
    let s = fs::read_to_string(path).unwrap();
    assert!(s.starts_with("<svg"), "{path:?} does not start with <svg");
    assert!(s.trim_end().ends_with("</svg>"), "{path:?} is not closed");
    let attr = |name: &str| -> u32 {
        let key = format!("{name}=\"");
        let start = s.find(&key).unwrap() + key.len();
        let end = start + s[start..].find('"').unwrap();
        s[start..end].parse().unwrap()
    };
    (attr("width"), attr("height"))
}

/// A sweep figure `s` in `dir` with axes labelled x and y, no reference
/// line, at the default size.
fn xy_sweep(
    dir: &Path,
    caption: &str,
    lines: &[SweepLine],
    axis: &SweepAxis,
) -> Result<FigureFiles, PlotError> {
    sweep_figure(
        &dir.join("s"),
        caption,
        "x",
        "y",
        lines,
        None,
        axis,
        SWEEP_SIZE_PX,
    )
}

fn assert_files(f: &FigureFiles, size: (u32, u32)) {
    assert_eq!(png_size(&f.png), size);
    assert_eq!(svg_size(&f.svg), size);
    // Every SVG text names the embedded font first, so viewers that have
    // DejaVu Sans draw what the PNG shows.
    let svg = fs::read_to_string(&f.svg).unwrap();
    let families: Vec<&str> = svg
        .split("font-family=\"")
        .skip(1)
        .filter_map(|s| s.split('"').next())
        .collect();
    assert!(
        families.iter().all(|f| *f == "DejaVu Sans, sans-serif"),
        "{:?}",
        families.iter().find(|f| **f != "DejaVu Sans, sans-serif")
    );
    // No temporary file is left beside them.
    let dir = f.png.parent().unwrap();
    let leftovers: Vec<_> = fs::read_dir(dir)
        .unwrap()
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.contains(".tmp."))
        .collect();
    assert!(leftovers.is_empty(), "{leftovers:?}");
}

fn ramp(n: usize, slope: f64) -> Vec<(f64, f64)> {
    (0..n)
        .map(|i| (i as f64 * 0.1, slope * i as f64 * 0.1))
        .collect()
}

fn panel(title: &str) -> Panel {
    Panel {
        title: title.into(),
        x_label: "t [s]".into(),
        y_label: "x [m]".into(),
        series: vec![
            Series::new("truth", ramp(300, 1.0), SeriesStyle::Truth),
            Series::new(
                "GNSS",
                ramp(300, 1.0).into_iter().step_by(10).collect(),
                SeriesStyle::Measurement,
            ),
            Series::new("cascade", ramp(300, 0.98), SeriesStyle::Estimate),
            Series::new("ins-ekf", ramp(300, 1.01), SeriesStyle::Secondary),
            Series::new(
                "bound",
                vec![(0.0, 10.0), (30.0, 10.0)],
                SeriesStyle::Reference,
            ),
        ],
    }
}

fn sweep_lines() -> Vec<SweepLine> {
    let line = |label: &str, k: f64| SweepLine {
        label: label.into(),
        points: [1.0, 2.0, 4.0, 8.0]
            .iter()
            .map(|&f| (f, 1.0 - k / f, 1.0 - k / f - 0.03, 1.0 - k / f + 0.03))
            .collect(),
    };
    vec![line("cascade", 0.3), line("naive-ca", 0.5)]
}

mod files {
    use super::*;

    #[test]
    fn grid_writes_png_and_svg_at_the_default_size() {
        let dir = tempfile::tempdir().unwrap();
        let panels: Vec<Panel> = (0..9).map(|i| panel(&format!("p{i}"))).collect();
        let f = grid_figure(
            &dir.path().join("body"),
            "straight | seed 1",
            3,
            3,
            &panels,
            GRID_SIZE_PX,
        )
        .unwrap();
        assert_eq!(f.png, dir.path().join("body.png"));
        assert_eq!(f.svg, dir.path().join("body.svg"));
        assert_files(&f, (1500, 1100));
    }

    #[test]
    fn hybrid_grid_3x2() {
        let dir = tempfile::tempdir().unwrap();
        let panels: Vec<Panel> = (0..6).map(|i| panel(&format!("p{i}"))).collect();
        let f = grid_figure(&dir.path().join("hybrid"), "c", 3, 2, &panels, GRID_SIZE_PX).unwrap();
        assert_files(&f, GRID_SIZE_PX);
    }

    #[test]
    fn map_line_and_sweep_at_default_and_custom_sizes() {
        let dir = tempfile::tempdir().unwrap();
        let p = panel("map");
        assert_files(
            &map_figure(&dir.path().join("map"), "c", &p, MAP_SIZE_PX).unwrap(),
            (900, 900),
        );
        assert_files(
            &map_figure(&dir.path().join("map2"), "c", &p, (640, 480)).unwrap(),
            (640, 480),
        );
        assert_files(
            &line_figure(&dir.path().join("line"), "c", &p, LINE_SIZE_PX).unwrap(),
            (1000, 700),
        );
        let lines = sweep_lines();
        for (name, axis) in [
            ("lin", SweepAxis::Linear),
            ("log", SweepAxis::Log10),
            (
                "cat",
                SweepAxis::Categorical(vec![
                    (1.0, "a".into()),
                    (2.0, "b".into()),
                    (4.0, "c".into()),
                    (8.0, "d".into()),
                ]),
            ),
        ] {
            let f = sweep_figure(
                &dir.path().join(name),
                "c",
                "GNSS rate [Hz]",
                "vel_ss_ratio [-]",
                &lines,
                Some(("ideal", 1.0)),
                &axis,
                SWEEP_SIZE_PX,
            )
            .unwrap();
            assert_files(&f, (1000, 700));
        }
    }

    #[test]
    fn an_existing_figure_is_replaced_and_dirs_are_created() {
        let dir = tempfile::tempdir().unwrap();
        let base = dir.path().join("nested/deeper/fig.11");
        let p = panel("x");
        let first = line_figure(&base, "first", &p, (400, 300)).unwrap();
        assert_eq!(first.png, dir.path().join("nested/deeper/fig.11.png"));
        let second = line_figure(&base, "second", &p, (800, 600)).unwrap();
        assert_files(&second, (800, 600));
        assert!(fs::read_to_string(&second.svg).unwrap().contains("second"));
    }

    #[test]
    fn the_same_input_gives_the_same_bytes() {
        let dir = tempfile::tempdir().unwrap();
        let p = panel("x");
        let a = line_figure(&dir.path().join("a"), "c", &p, LINE_SIZE_PX).unwrap();
        let b = line_figure(&dir.path().join("b"), "c", &p, LINE_SIZE_PX).unwrap();
        assert_eq!(fs::read(&a.png).unwrap(), fs::read(&b.png).unwrap());
        assert_eq!(fs::read(&a.svg).unwrap(), fs::read(&b.svg).unwrap());
    }
}

mod missing_data {
    use super::*;

    #[test]
    fn nan_infinite_and_empty_series_still_draw() {
        let dir = tempfile::tempdir().unwrap();
        let mut p = panel("gaps");
        p.series[0].points[10] = (f64::NAN, 1.0);
        p.series[0].points[20] = (2.0, f64::INFINITY);
        p.series[1].points.iter_mut().for_each(|q| q.1 = f64::NAN);
        p.series[2].points.clear();
        let f = line_figure(&dir.path().join("gaps"), "c", &p, LINE_SIZE_PX).unwrap();
        assert_files(&f, LINE_SIZE_PX);
        // The empty series are named in the note under the title.
        let svg = fs::read_to_string(&f.svg).unwrap();
        assert!(svg.contains("no data: GNSS, cascade"), "note missing");
    }

    #[test]
    fn panels_without_any_data_get_axes_and_a_note() {
        let dir = tempfile::tempdir().unwrap();
        let empty = Panel {
            title: "nothing".into(),
            ..Panel::default()
        };
        let all_nan = Panel {
            series: vec![Series::new(
                "x",
                vec![(f64::NAN, f64::NAN); 5],
                SeriesStyle::Estimate,
            )],
            ..Panel::default()
        };
        let panels = vec![
            empty.clone(),
            all_nan.clone(),
            empty.clone(),
            all_nan.clone(),
        ];
        let f = grid_figure(&dir.path().join("g"), "", 2, 2, &panels, GRID_SIZE_PX).unwrap();
        assert_files(&f, GRID_SIZE_PX);
        let svg = fs::read_to_string(&f.svg).unwrap();
        assert_eq!(svg.matches("no data").count(), 4);
        assert_files(
            &map_figure(&dir.path().join("m"), "", &all_nan, MAP_SIZE_PX).unwrap(),
            MAP_SIZE_PX,
        );
    }

    #[test]
    fn a_sweep_without_lines_draws_an_empty_panel() {
        let dir = tempfile::tempdir().unwrap();
        let f = xy_sweep(dir.path(), "c", &[], &SweepAxis::Log10).unwrap();
        assert_files(&f, SWEEP_SIZE_PX);
    }

    #[test]
    fn a_single_run_sweep_has_no_error_bars_but_draws() {
        let dir = tempfile::tempdir().unwrap();
        let lines = [SweepLine {
            label: "cascade".into(),
            points: vec![
                (1.0, 0.5, f64::NAN, f64::NAN),
                (2.0, 0.6, f64::NAN, f64::NAN),
            ],
        }];
        let f = xy_sweep(dir.path(), "c", &lines, &SweepAxis::Linear).unwrap();
        assert_files(&f, SWEEP_SIZE_PX);
    }
}

mod errors {
    use super::*;

    fn no_files(dir: &Path) {
        assert_eq!(
            fs::read_dir(dir).unwrap().count(),
            0,
            "a failed call wrote files"
        );
    }

    #[test]
    fn grid_shape_mismatch() {
        let dir = tempfile::tempdir().unwrap();
        let panels = vec![panel("a"); 5];
        let e = grid_figure(&dir.path().join("g"), "", 3, 2, &panels, GRID_SIZE_PX).unwrap_err();
        assert!(
            matches!(
                e,
                PlotError::GridShape {
                    rows: 3,
                    cols: 2,
                    panels: 5
                }
            ),
            "{e}"
        );
        let e = grid_figure(&dir.path().join("g"), "", 0, 3, &[], GRID_SIZE_PX).unwrap_err();
        assert!(matches!(e, PlotError::GridShape { rows: 0, .. }));
        no_files(dir.path());
    }

    #[test]
    fn image_sizes_out_of_range() {
        let dir = tempfile::tempdir().unwrap();
        let p = panel("a");
        for size in [(0, 0), (100, 700), (1000, 10), (9000, 700)] {
            let e = line_figure(&dir.path().join("l"), "", &p, size).unwrap_err();
            assert!(
                matches!(e, PlotError::InvalidSize { width_px, height_px } if (width_px, height_px) == size),
                "{e}"
            );
        }
        no_files(dir.path());
    }

    #[test]
    fn too_many_panels_for_the_image() {
        let dir = tempfile::tempdir().unwrap();
        let panels = vec![panel("a"); 30];
        let e = grid_figure(&dir.path().join("g"), "", 10, 3, &panels, (600, 400)).unwrap_err();
        assert!(matches!(e, PlotError::PlotAreaTooSmall { .. }), "{e}");
        no_files(dir.path());
    }

    #[test]
    fn a_base_without_file_name() {
        let e = line_figure(Path::new("/"), "", &panel("a"), LINE_SIZE_PX).unwrap_err();
        assert!(matches!(e, PlotError::InvalidBase { .. }), "{e}");
    }

    #[test]
    fn log_axis_with_zero_and_swapped_ci() {
        let dir = tempfile::tempdir().unwrap();
        let mut lines = sweep_lines();
        lines[1].points[0].0 = -2.0;
        let e = xy_sweep(dir.path(), "", &lines, &SweepAxis::Log10).unwrap_err();
        assert!(
            matches!(&e, PlotError::NonPositiveLogX { line, x } if line == "naive-ca" && *x == -2.0),
            "{e}"
        );
        let mut lines = sweep_lines();
        lines[0].points[2].2 = 5.0;
        let e = xy_sweep(dir.path(), "", &lines, &SweepAxis::Linear).unwrap_err();
        assert!(
            matches!(e, PlotError::CiOutOfOrder { x, .. } if x == 4.0),
            "{e}"
        );
        no_files(dir.path());
    }

    #[test]
    fn an_unwritable_target_is_an_io_error() {
        let dir = tempfile::tempdir().unwrap();
        // A regular file where the output directory should be.
        let blocker = dir.path().join("blocker");
        fs::write(&blocker, b"x").unwrap();
        let e = line_figure(&blocker.join("fig"), "", &panel("a"), LINE_SIZE_PX).unwrap_err();
        assert!(matches!(e, PlotError::Io { .. }), "{e}");
    }
}

mod fonts {
    use super::*;
    use std::process::Command;

    const CHILD: &str = "VDBENCH_PLOT_FONT_CHILD_DIR";

    /// Render with fontconfig pointed at nothing, in a child process of this
    /// test binary (so the environment change cannot touch other tests). A
    /// build using plotters' `ttf` feature would ask fontconfig for
    /// "sans-serif" and fail here; the embedded font needs nothing.
    #[test]
    fn renders_without_fontconfig() {
        if let Some(dir) = std::env::var_os(CHILD) {
            let f = line_figure(
                &Path::new(&dir).join("f"),
                "caption ψ σ β",
                &panel("t"),
                LINE_SIZE_PX,
            )
            .unwrap();
            assert_files(&f, LINE_SIZE_PX);
            return;
        }
        let dir = tempfile::tempdir().unwrap();
        let out = Command::new(std::env::current_exe().unwrap())
            .args([
                "fonts::renders_without_fontconfig",
                "--exact",
                "--test-threads=1",
            ])
            .env(CHILD, dir.path())
            .env("FONTCONFIG_FILE", "/nonexistent/fonts.conf")
            .env("FONTCONFIG_PATH", "/nonexistent")
            .env("XDG_DATA_HOME", "/nonexistent")
            .env("XDG_CONFIG_HOME", "/nonexistent")
            .output()
            .unwrap();
        let text = String::from_utf8_lossy(&out.stdout);
        assert!(
            out.status.success(),
            "child failed:\n{text}\n{}",
            String::from_utf8_lossy(&out.stderr)
        );
        assert!(text.contains("1 passed"), "child ran no test:\n{text}");
        assert!(dir.path().join("f.png").is_file());
    }

    /// The dependency tree (normal, build and dev edges, for this crate and
    /// for the whole workspace, where features unify) has no system-font
    /// crate and plotters never gets its `ttf` feature.
    #[test]
    fn no_system_font_crates_in_the_tree() {
        let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
        let manifest = concat!(env!("CARGO_MANIFEST_DIR"), "/Cargo.toml");
        for scope in [&["-p", "vdbench-plot"][..], &["--workspace"][..]] {
            let out = Command::new(&cargo)
                .args([
                    "tree",
                    "--offline",
                    "--manifest-path",
                    manifest,
                    "-e",
                    "normal,build,dev",
                ])
                .args(["-f", "{p} [{f}]", "--prefix", "none"])
                .args(scope)
                .output()
                .expect("cargo must be runnable from the test");
            assert!(
                out.status.success(),
                "cargo tree failed: {}",
                String::from_utf8_lossy(&out.stderr)
            );
            let tree = String::from_utf8_lossy(&out.stdout);
            let plotters: Vec<&str> = tree
                .lines()
                .filter(|l| l.starts_with("plotters v"))
                .collect();
            assert!(
                !plotters.is_empty(),
                "plotters not in the tree at all:\n{tree}"
            );
            for l in &plotters {
                let features = l.split('[').nth(1).unwrap_or("");
                assert!(
                    !features.split([',', ']']).any(|f| f == "ttf"),
                    "plotters with ttf: {l}"
                );
                assert!(
                    features.contains("ab_glyph"),
                    "plotters without ab_glyph: {l}"
                );
            }
            for banned in [
                "freetype",
                "fontconfig",
                "font-kit",
                "servo-fontconfig",
                "yeslogic-fontconfig",
            ] {
                assert!(
                    !tree
                        .lines()
                        .any(|l| l.split(' ').next().is_some_and(|n| n.contains(banned))),
                    "{banned} in the tree ({scope:?})"
                );
            }
        }
    }
}

mod properties {
    use super::*;
    use proptest::prelude::*;

    fn value() -> impl Strategy<Value = f64> {
        prop_oneof![
            4 => -1e3..1e3f64,
            1 => Just(f64::NAN),
            1 => Just(f64::INFINITY),
            1 => Just(f64::NEG_INFINITY),
            1 => Just(0.0),
            1 => -1e-12..1e-12f64,
            1 => -1e300..1e300f64,
            1 => prop_oneof![Just(f64::MAX), Just(-f64::MAX)],
        ]
    }

    fn series() -> impl Strategy<Value = Series> {
        (
            proptest::collection::vec((value(), value()), 0..40),
            prop_oneof![
                Just(SeriesStyle::Truth),
                Just(SeriesStyle::Measurement),
                Just(SeriesStyle::Estimate),
                Just(SeriesStyle::Reference),
            ],
        )
            .prop_map(|(points, style)| Series::new("s", points, style))
    }

    proptest! {
        #![proptest_config(ProptestConfig {
            // PROPTEST_CASES raises it for a long local run.
            cases: std::env::var("PROPTEST_CASES").ok().and_then(|v| v.parse().ok()).unwrap_or(24),
            failure_persistence: None,
            rng_seed: proptest::test_runner::RngSeed::Fixed(546),
            ..ProptestConfig::default()
        })]

        /// Any data gives a figure or a typed error, never a panic; a
        /// figure always has the requested size.
        #[test]
        fn any_series_draws_or_errors(s in proptest::collection::vec(series(), 0..4), map in any::<bool>()) {
            let dir = tempfile::tempdir().unwrap();
            let p = Panel { title: "t".into(), x_label: "x".into(), y_label: "y".into(), series: s };
            let size = (400, 300);
            let r = if map {
                map_figure(&dir.path().join("f"), "c", &p, size)
            } else {
                line_figure(&dir.path().join("f"), "c", &p, size)
            };
            match r {
                Ok(f) => assert_files(&f, size),
                Err(e) => prop_assert!(matches!(e, PlotError::UnplottableRange { .. }), "{}", e),
            }
        }

        /// Sweeps with arbitrary means and CIs: a figure or a typed error.
        #[test]
        fn any_sweep_draws_or_errors(
            pts in proptest::collection::vec((value(), value(), value(), value()), 0..12),
            log in any::<bool>(),
        ) {
            let dir = tempfile::tempdir().unwrap();
            let lines = [SweepLine { label: "l".into(), points: pts }];
            let axis = if log { SweepAxis::Log10 } else { SweepAxis::Linear };
            match sweep_figure(&dir.path().join("s"), "c", "x", "y", &lines, Some(("r", 0.5)), &axis, (400, 300)) {
                Ok(f) => assert_files(&f, (400, 300)),
                Err(e) => prop_assert!(matches!(
                    e,
                    PlotError::UnplottableRange { .. } | PlotError::NonPositiveLogX { .. } | PlotError::CiOutOfOrder { .. }
                ), "{}", e),
            }
        }
    }
}
