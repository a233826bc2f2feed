//! Tests of the figure assembly: truth in the body frame, gain curves, captions and the files each figure kind writes.

use super::*;
use approx::assert_relative_eq;
use vdbench_types::portable;

fn truth_at(t_s: f64, x_m: f64, y_m: f64, psi_rad: f64) -> TruthSample {
    TruthSample {
        t_s,
        x_m,
        y_m,
        psi_rad,
        ..Default::default()
    }
}

fn fix(t_s: f64) -> GnssFix {
    GnssFix {
        t_s,
        x_m: f64::NAN,
        y_m: f64::NAN,
        vel_enu_mps: None,
        sigma_m: None,
    }
}

/// Hand-computed: heading 90° (north) at the first fix, the vehicle
/// moves 1 m north then 1 m east. In the frame of the first fix north is
/// body forward (+x_r) and east is body right (−y_r).
#[test]
fn truth_body_position_rotates_by_the_heading_at_the_previous_fix() {
    let h = PI / 2.0;
    let truth = [
        truth_at(0.0, 0.0, 0.0, h),
        truth_at(0.5, 0.0, 0.5, h),
        truth_at(1.0, 0.0, 1.0, 0.0), // second fix: now heading east
        truth_at(1.5, 0.5, 1.0, 0.0),
        truth_at(2.0, 1.0, 1.0, 0.0),
    ];
    let b = truth_body_positions(&truth, &[fix(0.0), fix(1.0), fix(2.0)]);
    let want = [
        [0.0, 0.0],
        [0.5, 0.0],
        [1.0, 0.0],
        // From t = 1 s the anchor heading is 0: east is body forward.
        [1.5, 0.0],
        [2.0, 0.0],
    ];
    assert_eq!(b.len(), 5);
    for ((t, got), (s, w)) in b.iter().zip(truth.iter().zip(want)) {
        assert_eq!(*t, s.t_s);
        assert_relative_eq!(got[0], w[0], epsilon = 1e-12);
        assert_relative_eq!(got[1], w[1], epsilon = 1e-12);
    }
}

/// Same path with the anchor heading held (no fix at 1 s): the east leg
/// is then measured in the north-facing frame, i.e. to the right.
#[test]
fn truth_body_position_keeps_the_anchor_between_fixes() {
    let h = PI / 2.0;
    let truth = [
        truth_at(0.0, 0.0, 0.0, h),
        truth_at(1.0, 0.0, 1.0, 0.0),
        truth_at(2.0, 1.0, 1.0, 0.0),
    ];
    let b = truth_body_positions(&truth, &[fix(0.0), fix(2.0)]);
    assert_relative_eq!(b[2].1[0], 1.0, epsilon = 1e-12);
    assert_relative_eq!(b[2].1[1], -1.0, epsilon = 1e-12);
}

/// Truth before the first fix is skipped; a fix between truth samples
/// anchors at the next sample; no fix gives nothing.
#[test]
fn truth_body_position_starts_at_the_first_fix() {
    let truth = [
        truth_at(0.0, 5.0, 0.0, 0.0),
        truth_at(1.0, 6.0, 0.0, 0.0),
        truth_at(2.0, 8.0, 0.0, 0.0),
    ];
    let b = truth_body_positions(&truth, &[fix(0.7)]);
    assert_eq!(b.len(), 2);
    assert_eq!(b[0], (1.0, [0.0, 0.0]));
    assert_relative_eq!(b[1].1[0], 2.0, epsilon = 1e-12);
    assert!(truth_body_positions(&truth, &[]).is_empty());
}

/// The origin is the first fix's measured position: with the fix 3 m
/// east and 4 m north of the true start and heading 90° (north), the
/// vehicle is 4 m behind the origin (x_r = −4) and 3 m west of it, which
/// is to the left of a north-facing body (y_r = +3).
#[test]
fn truth_body_position_starts_at_the_first_fix_position() {
    let h = PI / 2.0;
    let truth = [truth_at(0.0, 0.0, 0.0, h), truth_at(1.0, 0.0, 2.0, h)];
    let fixes = [GnssFix {
        t_s: 0.0,
        x_m: 3.0,
        y_m: 4.0,
        vel_enu_mps: None,
        sigma_m: None,
    }];
    let b = truth_body_positions(&truth, &fixes);
    assert_relative_eq!(b[0].1[0], -4.0, epsilon = 1e-12);
    assert_relative_eq!(b[0].1[1], 3.0, epsilon = 1e-12);
    assert_relative_eq!(b[1].1[0], -2.0, epsilon = 1e-12);
    assert_relative_eq!(b[1].1[1], 3.0, epsilon = 1e-12);
}

#[test]
fn yaw_acceleration_is_the_central_difference() {
    let mk = |t_s: f64, r_radps: f64| TruthSample {
        t_s,
        r_radps,
        ..Default::default()
    };
    let a = truth_yaw_accel(&[mk(0.0, 0.0), mk(0.1, 0.1), mk(0.2, 0.4)]);
    // Ends one-sided: 0.1/0.1 = 1 and 0.3/0.1 = 3; middle 0.4/0.2 = 2.
    let want = [1.0, 2.0, 3.0];
    for ((_, got), w) in a.iter().zip(want) {
        assert_relative_eq!(*got, w, epsilon = 1e-12);
    }
    assert!(truth_yaw_accel(&[mk(0.0, 1.0)]).is_empty());
}

/// SPEC §3.1 worked values at 20 Hz: 10, 1, 1, 1, 1, 10, 10 for
/// Δt = 0 … 0.30 s, and the rejected region to the end of the interval.
#[test]
fn gain_curve_matches_the_worked_values() {
    let GainCurve {
        iterations: it,
        fine,
    } = gain_curve(&GainProfile::sliding_default(), 1.0, 20.0);
    assert_eq!(it.len(), 20);
    let g: Vec<f64> = it.iter().map(|p| p.1).collect();
    assert_eq!(&g[..7], &[10.0, 1.0, 1.0, 1.0, 1.0, 10.0, 10.0]);
    assert!(g[7..].iter().all(|&v| v == 10.0));
    assert_relative_eq!(it[19].0, 0.95, epsilon = 1e-15);
    assert_eq!(fine.len(), 1000);
    // Half life h1 = 0.1·0.15 s = 15 ms: G(15 ms) = 10/2 = 5.
    assert_relative_eq!(fine[15].1, 5.0, epsilon = 1e-9);
    // Scaling region: G(0.24 s) = 10·2^(−0.01/0.01) = 5.
    assert_relative_eq!(fine[240].1, 5.0, epsilon = 1e-9);
}

#[test]
fn captions_name_the_settings_and_seed() {
    let p = CascadeParams {
        beta: vdbench_estimator::cascade::Beta::new(1.35).unwrap(),
        n: 4,
        rate: IterationRate::Gnss,
        gnss_gain: GainProfile::none(),
        ..Default::default()
    };
    let c = caption("Fig 7", "straight", &p, &SensorNoise::default(), 7);
    assert_eq!(
        c,
        "Fig 7 — straight | cascade n = 4, β = 1.35, GNSS gain none (G = 1), IMU gain \
         binary (G_max 10), iterations synchronised to GNSS | GNSS 1 Hz σ 2.5 m, IMU 20 Hz \
         | seed 7"
    );
    assert_eq!(num(0.125), "0.125");
    assert_eq!(num(f64::INFINITY), "inf");
}

#[test]
fn elongated_paths_get_a_wide_map() {
    let line: Vec<TruthSample> = (0..=10)
        .map(|i| {
            truth_at(
                f64::from(i),
                10.0 * f64::from(i),
                0.5 * f64::from(i % 2),
                0.0,
            )
        })
        .collect();
    assert_eq!(map_size_for(&line), MAP_WIDE_SIZE_PX);
    let circle: Vec<TruthSample> = (0..64)
        .map(|i| {
            let a = f64::from(i) * PI / 32.0;
            truth_at(
                f64::from(i),
                10.0 * portable::cos(a),
                10.0 * portable::sin(a),
                a,
            )
        })
        .collect();
    assert_eq!(map_size_for(&circle), MAP_VIEW_SIZE_PX);
    // North–south paths and empty tracks keep the square.
    let north: Vec<TruthSample> = (0..=10)
        .map(|i| truth_at(f64::from(i), 0.0, f64::from(i), PI / 2.0))
        .collect();
    assert_eq!(map_size_for(&north), MAP_VIEW_SIZE_PX);
    assert_eq!(map_size_for(&[]), MAP_VIEW_SIZE_PX);
}

#[test]
fn png_size_reads_the_header() {
    let mut b = vec![0x89, b'P', b'N', b'G', b'\r', b'\n', 0x1a, b'\n'];
    b.extend_from_slice(&[0, 0, 0, 13]);
    b.extend_from_slice(b"IHDR");
    b.extend_from_slice(&1500u32.to_be_bytes());
    b.extend_from_slice(&1100u32.to_be_bytes());
    assert_eq!(png_size(&b), Some((1500, 1100)));
    assert_eq!(png_size(&b[..20]), None);
    assert_eq!(png_size(b"GIF89a and some more bytes.."), None);
}

/// A short real run (simulator + cascade + ins-ekf) drawn as every
/// figure kind: each writes a PNG of the documented size and an SVG.
#[test]
fn every_figure_kind_writes_png_and_svg_of_the_documented_size() {
    use vdbench_estimator::driver::run_streams_diagnosed;
    use vdbench_estimator::ins_ekf::InsEkfParams;
    use vdbench_estimator::EstimatorConfig;
    let scenario = vdbench_sim::SimScenario {
        sim: vdbench_sim::SimSettings {
            dt_s: 0.001,
            duration_s: 8.0,
        },
        ..Default::default()
    };
    let sim = vdbench_sim::simulate(&scenario, 3).expect("valid scenario");
    let noise = vdbench_sweep::pipeline::noise_of(&scenario);
    let configs = [
        EstimatorConfig::Cascade(CascadeParams::default()),
        EstimatorConfig::InsEkf(InsEkfParams::default()),
    ];
    let estimates: Vec<(String, Trace)> = configs
        .iter()
        .map(|c| {
            let mut e = c.try_build(&noise).expect("valid parameters");
            let mut out = Trace::default();
            run_streams_diagnosed(e.as_mut(), &sim.gnss, &sim.imu, &mut |x, d| out.push(x, d))
                .expect("sorted streams");
            (c.name().to_string(), out)
        })
        .collect();
    let cap = caption(
        "test",
        "straight (8 s)",
        &CascadeParams::default(),
        &noise,
        3,
    );
    let run = RunView {
        truth: &sim.truth,
        gnss: &sim.gnss,
        imu: &sim.imu,
        estimates: &estimates,
        caption: &cap,
    };
    let dir = tempfile::tempdir().expect("tempdir");
    let d = dir.path();
    let checks = [
        (map_view(&d.join("map"), &run), map_size_for(&sim.truth)),
        (body_states(&d.join("body"), &run), BODY_SIZE_PX),
        (hybrid_states(&d.join("hybrid"), &run), HYBRID_SIZE_PX),
        (
            staircase(&d.join("stairs"), &run, (2.0, 6.0)),
            STAIRCASE_SIZE_PX,
        ),
        (
            gain_profile(
                &d.join("gain"),
                &cap,
                &GainProfile::sliding_default(),
                1.0,
                20.0,
            ),
            GAIN_SIZE_PX,
        ),
    ];
    for (files, size) in checks {
        let files = files.expect("figure drawn");
        let png = std::fs::read(&files.png).expect("png written");
        assert_eq!(png_size(&png), Some(size), "{:?}", files.png);
        let svg = std::fs::read_to_string(&files.svg).expect("svg written");
        assert!(svg.contains("<svg") && svg.len() > 1000, "{:?}", files.svg);
    }
    assert_eq!(run_figures(&d.join("run"), &run).expect("drawn").len(), 3);
}

#[test]
fn missing_inputs_are_typed_errors() {
    let dir = tempfile::tempdir().expect("tempdir");
    let only_ekf = vec![("ins-ekf".to_string(), Trace::from(vec![Estimate::nan(0.0)]))];
    let run = RunView {
        truth: &[],
        gnss: &[],
        imu: &[],
        estimates: &only_ekf,
        caption: "",
    };
    match map_view(&dir.path().join("m"), &run) {
        Err(FigureError::MissingEstimator { needed, available }) => {
            assert_eq!(needed, "cascade");
            assert_eq!(available, vec!["ins-ekf".to_string()]);
        }
        other => panic!("expected MissingEstimator, got {other:?}"),
    }
    let no_diag = vec![("cascade".to_string(), Trace::from(vec![Estimate::nan(0.0)]))];
    let run = RunView {
        estimates: &no_diag,
        ..run
    };
    assert!(matches!(
        body_states(&dir.path().join("b"), &run),
        Err(FigureError::NoDiagnostics { .. })
    ));
    let empty = vec![("cascade".to_string(), Trace::default())];
    let run = RunView {
        estimates: &empty,
        ..run
    };
    assert!(matches!(
        hybrid_states(&dir.path().join("h"), &run),
        Err(FigureError::NoEstimates { .. })
    ));
    assert!(matches!(
        staircase(&dir.path().join("s"), &run, (3.0, 3.0)),
        Err(FigureError::InvalidWindow { .. })
    ));
    assert!(matches!(
        gain_profile(
            &dir.path().join("g"),
            "",
            &GainProfile::sliding_default(),
            0.0,
            20.0
        ),
        Err(FigureError::InvalidRate {
            field: "gnss_period_s",
            ..
        })
    ));
    assert!(matches!(
        gain_profile(&dir.path().join("g"), "", &GainProfile::sliding_default(), 1e4, 20.0),
        Err(FigureError::TooManyGainPoints { points }) if points == 1e7
    ));
    // Nothing was written for a refused figure.
    assert_eq!(std::fs::read_dir(dir.path()).expect("dir").count(), 0);
}
