//! Tests of `allan.rs` (a file of their own, so that neither is over ~1,000 lines).

use super::*;
use approx::assert_relative_eq;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use std::path::Path;
use vdbench_types::PortableNormal;

/// σ by the definition: means of m samples, differences m apart.
fn adev_by_definition(y: &[f64], m: usize) -> f64 {
    let means: Vec<f64> = (0..=y.len() - m)
        .map(|k| y[k..k + m].iter().sum::<f64>() / m as f64)
        .collect();
    let terms = y.len() - 2 * m + 1;
    let sum: f64 = (0..terms)
        .map(|k| portable::sq(means[k + m] - means[k]))
        .sum();
    (sum / (2.0 * terms as f64)).sqrt()
}

#[test]
fn allan_deviation_of_tiny_series_by_hand() {
    // [1, 2, 3, 4]: m = 1 differences 1, 1, 1 → σ² = 3 / (2·3) = 0.5;
    // m = 2: means 1.5 and 3.5 → σ² = 2² / (2·1) = 2; m = 3: no term.
    let s = overlapping_adev(&[1.0, 2.0, 3.0, 4.0], &[1, 2, 3]);
    assert_relative_eq!(s[0], 0.5_f64.sqrt(), epsilon = 1e-15);
    assert_relative_eq!(s[1], 2.0_f64.sqrt(), epsilon = 1e-15);
    assert!(s[2].is_nan());
    // [0, 0, 1, 0, 0]: m = 1 differences 0, 1, −1, 0 → σ² = 2/8;
    // m = 2: means 0, ½, ½, 0, differences ½, −½ → σ² = ½ / 4.
    let s = overlapping_adev(&[0.0, 0.0, 1.0, 0.0, 0.0], &[1, 2]);
    assert_relative_eq!(s[0], 0.5, epsilon = 1e-15);
    assert_relative_eq!(s[1], 0.125_f64.sqrt(), epsilon = 1e-15);
    // A constant offset changes nothing; alternating ±1 at m = 2 is 0.
    let s = overlapping_adev(&[11.0, 9.0, 11.0, 9.0, 11.0], &[1, 2]);
    assert_relative_eq!(s[0], 2.0_f64.sqrt(), epsilon = 1e-12);
    assert_relative_eq!(s[1], 0.0, epsilon = 1e-12);
    // Non-finite input and m = 0 are NaN, never a panic.
    assert!(overlapping_adev(&[1.0, f64::NAN, 2.0], &[1])[0].is_nan());
    assert!(overlapping_adev(&[], &[1])[0].is_nan());
    assert!(overlapping_adev(&[1.0, 2.0], &[0])[0].is_nan());
}

#[test]
fn cumulative_sum_matches_the_definition() {
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let y: Vec<f64> = (0..500)
        .map(|_| 9.81 + rand::Rng::sample(&mut rng, PortableNormal))
        .collect();
    let ms = cluster_sizes(y.len(), 10, 0.5);
    for (m, s) in ms.iter().zip(overlapping_adev(&y, &ms)) {
        assert_relative_eq!(s, adev_by_definition(&y, *m), max_relative = 1e-9);
    }
}

#[test]
fn cluster_sizes_are_log_spaced() {
    assert_eq!(
        cluster_sizes(1000, 10, 1.0 / 9.0),
        [1, 2, 3, 4, 5, 6, 8, 10, 13, 16, 20, 25, 32, 40, 50, 63, 79, 100]
    );
    assert_eq!(cluster_sizes(4, 10, 0.5), [1, 2]);
    assert_eq!(cluster_sizes(1, 10, 1.0 / 9.0), Vec::<usize>::new());
}

#[test]
fn sampling_gaps_and_backwards_time_are_refused() {
    let mut t: Vec<f64> = (0..100).map(|i| i as f64 * 0.01).collect();
    let s = check_sampling(&t, 5.0).unwrap();
    assert_relative_eq!(s.tau0_s, 0.01, epsilon = 1e-12);
    // A 0.06 s gap after 0.5 s: 6× the median.
    for v in t.iter_mut().skip(51) {
        *v += 0.05;
    }
    match check_sampling(&t, 5.0) {
        Err(e @ AllanError::Gap { .. }) => {
            let text = e.to_string();
            assert!(text.contains("0.0600 s after t = 0.500 s"), "{text}");
        }
        other => panic!("{other:?}"),
    }
    t[10] = t[9];
    assert!(matches!(
        check_sampling(&t, 5.0),
        Err(AllanError::NonIncreasingTime { index: 10, .. })
    ));
}

/// White noise of density `n` plus a rate random walk of density `k`
/// at `rate_hz`: y = n·√f·w + b, b += k/√f·v.
fn white_plus_walk(n: f64, k: f64, rate_hz: f64, len: usize, seed: u64) -> Vec<f64> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let (sd_white, sd_step) = (n * rate_hz.sqrt(), k / rate_hz.sqrt());
    let mut bias = 0.0;
    (0..len)
        .map(|_| {
            let w: f64 = rand::Rng::sample(&mut rng, PortableNormal);
            let v: f64 = rand::Rng::sample(&mut rng, PortableNormal);
            bias += sd_step * v;
            sd_white * w + bias
        })
        .collect()
}

#[test]
fn synthetic_imu_recovers_white_noise_and_rate_random_walk() {
    // 100 Hz for 3 h; accel N = 0.002 m/s²/√Hz, K = 0.0002 m/s³/√Hz;
    // gyro N = 3e-4 rad/s/√Hz, K = 3e-5 rad/s²/√Hz (crossover 3N/K = 30 s).
    // Seeds 1 and 2 were the first picked, not searched for: over 40 other
    // seeds K's error was 3.6 % rms, one seed in 40 beyond 10 % (fit_axis).
    let (rate_hz, len) = (100.0, 3 * 3600 * 100);
    let accel = white_plus_walk(0.002, 0.0002, rate_hz, len, 1);
    let gyro = white_plus_walk(3e-4, 3e-5, rate_hz, len, 2);
    let samples: Vec<RawImuSample> = (0..len)
        .map(|i| RawImuSample {
            t_s: i as f64 / rate_hz,
            accel_mps2: [accel[i], f64::NAN, f64::NAN],
            gyro_radps: [gyro[i], f64::NAN, f64::NAN],
            ahrs_psi_rad: f64::NAN,
            ahrs_roll_pitch_rad: [f64::NAN; 2],
        })
        .collect();
    let report = analyse(&samples, &AllanOptions::default()).unwrap();
    for (axis, n, k) in [(0, 0.002, 0.0002), (3, 3e-4, 3e-5)] {
        let noise = report.axes[axis].noise.unwrap();
        let (white, rrw) = (noise.white, noise.rate_random_walk);
        eprintln!(
            "{}: N {:.5e} ({:+.2} %, τ {}–{} s), K {:.5e} ({:+.2} %, τ {}–{} s)",
            AXIS_NAMES[axis],
            white.value,
            100.0 * (white.value / n - 1.0),
            white.tau_min_s,
            white.tau_max_s,
            rrw.value,
            100.0 * (rrw.value / k - 1.0),
            rrw.tau_min_s,
            rrw.tau_max_s
        );
        assert_eq!(white.kind, FitKind::Fitted);
        assert_eq!(rrw.kind, FitKind::Fitted);
        assert_relative_eq!(white.value, n, max_relative = 0.10);
        assert_relative_eq!(rrw.value, k, max_relative = 0.10);
    }
    assert!(report.axes[1].noise.is_none());
    let (kalibr, bounds) = report.kalibr();
    assert_eq!(bounds, [false; 4]);
    assert_relative_eq!(kalibr.update_rate_hz, 100.0, max_relative = 1e-9);
    assert_relative_eq!(
        kalibr.accelerometer_noise_density_mps2_rthz,
        report.axes[0].noise.unwrap().white.value
    );
}

#[test]
fn white_noise_alone_gives_a_bound_for_the_random_walk() {
    let y = white_plus_walk(0.01, 0.0, 100.0, 20_000, 5);
    let ms = cluster_sizes(y.len(), 10, 1.0 / 9.0);
    let tau: Vec<f64> = ms.iter().map(|&m| m as f64 * 0.01).collect();
    let noise = fit_axis(&tau, &overlapping_adev(&y, &ms), 0.15).unwrap();
    assert_eq!(noise.white.kind, FitKind::Fitted);
    assert_relative_eq!(noise.white.value, 0.01, max_relative = 0.05);
    assert_eq!(noise.rate_random_walk.kind, FitKind::UpperBound);
    // The bound is the +½ line through the curve's lowest point.
    assert!(noise.rate_random_walk.value > 0.0);
    assert!(noise.bias_instability.value >= noise.bias_instability.sigma_min);
    assert!(fit_axis(&[0.01], &[1.0], 0.15).is_none());
}

fn still(t_s: f64, wobble: f64) -> RawImuSample {
    RawImuSample {
        t_s,
        accel_mps2: [wobble, 0.0, 9.8],
        gyro_radps: [0.0, 0.0, 0.1 * wobble],
        ahrs_psi_rad: f64::NAN,
        ahrs_roll_pitch_rad: [f64::NAN; 2],
    }
}

#[test]
fn longest_static_run_picks_the_longest_quiet_stretch() {
    // Quiet 0–20 s, shaking 20–30 s, quiet 30–70 s, shaking after.
    let samples: Vec<RawImuSample> = (0..8000)
        .map(|i| {
            let t = i as f64 * 0.01;
            let shaking = (20.0..30.0).contains(&t) || t >= 70.0;
            let sign = if i % 2 == 0 { 1.0 } else { -1.0 };
            still(t, if shaking { sign } else { 0.01 * sign })
        })
        .collect();
    let (a, b) = longest_static_run(&samples, &StaticDetect::default(), |_, _| f64::NAN)
        .expect("a static run");
    let (t_a, t_b) = (samples[a].t_s, samples[b - 1].t_s);
    assert!((29.9..=30.6).contains(&t_a), "{t_a}");
    assert!((69.0..=70.0).contains(&t_b), "{t_b}");
    // A GNSS that sees it move after 40 s leaves the first stretch.
    let (a, _) = longest_static_run(&samples, &StaticDetect::default(), |_, t1| {
        if t1 > 40.0 {
            3.0
        } else {
            0.0
        }
    })
    .unwrap();
    assert!(samples[a].t_s < 1.0);
    assert!(longest_static_run(&[], &StaticDetect::default(), |_, _| 0.0).is_none());
}

#[test]
fn kalibr_yaml_round_trips_and_errors_name_line_and_key() {
    let noise = KalibrNoise {
        accelerometer_noise_density_mps2_rthz: 2.0e-3,
        accelerometer_random_walk_mps3_rthz: 2.0e-4,
        gyroscope_noise_density_radps_rthz: 3.0e-4,
        gyroscope_random_walk_radps2_rthz: 3.0e-5,
        update_rate_hz: 100.0,
    };
    let text = format_kalibr_yaml(&noise, [false, true, false, false], &["from a test".into()]);
    assert!(text.starts_with("# from a test\n"), "{text}");
    assert!(
        text.contains("accelerometer_random_walk: 2.000000e-4  # [m/s^3/sqrt(Hz)], upper bound")
    );
    let path = Path::new("imu.yaml");
    assert_eq!(parse_kalibr_yaml(path, &text).unwrap(), noise);
    // Kalibr's own files carry other keys; quoted values parse.
    let kalibr = "rostopic: /imu0\naccelerometer_noise_density: \"0.01\"\n\
                  accelerometer_random_walk: 0.0002\ngyroscope_noise_density: 1.0e-3\n\
                  gyroscope_random_walk: 4.0e-6\nupdate_rate: 200.0\n";
    let parsed = parse_kalibr_yaml(path, kalibr).unwrap();
    assert_eq!(parsed.accelerometer_noise_density_mps2_rthz, 0.01);
    assert_eq!(parsed.update_rate_hz, 200.0);
    let bad = kalibr.replace("1.0e-3", "fast");
    let e = parse_kalibr_yaml(path, &bad).unwrap_err().to_string();
    assert_eq!(
        e,
        "imu.yaml:4: `gyroscope_noise_density`: `fast` is not a number"
    );
    let bad = kalibr.replace("200.0", "0");
    let e = parse_kalibr_yaml(path, &bad).unwrap_err().to_string();
    assert_eq!(e, "imu.yaml:6: `update_rate`: 0 must be finite and > 0");
    let bad = kalibr.replace("0.0002", "-1");
    let e = parse_kalibr_yaml(path, &bad).unwrap_err().to_string();
    assert!(
        e.starts_with("imu.yaml:3: `accelerometer_random_walk`"),
        "{e}"
    );
    let bad = format!("{kalibr}update_rate: 100\n");
    let e = parse_kalibr_yaml(path, &bad).unwrap_err().to_string();
    assert_eq!(e, "imu.yaml:7: `update_rate`: appears twice");
    let e = parse_kalibr_yaml(path, "rostopic: /imu0\n")
        .unwrap_err()
        .to_string();
    assert_eq!(e, "imu.yaml: missing key `accelerometer_noise_density`");
    let e = read_kalibr_yaml(Path::new("/nonexistent/imu.yaml")).unwrap_err();
    assert!(
        e.to_string()
            .starts_with("/nonexistent/imu.yaml: cannot read"),
        "{e}"
    );
}
