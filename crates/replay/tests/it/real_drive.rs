//! The real drive (rtklibexplorer GNSS_IMU drive_0708), read from the shared
//! data directory — never copied into the repository. Missing data fails.
//!
//! Independent figures used below: PROVENANCE.md (≈549 s, ≈4.0 km, up to
//! 16 m/s, 2 189 of 2 197 epochs fixed); a Python pass over the raw capture
//! (1 138 rows repeat all six values of the previous row).

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use vdbench_replay::frontend::interpolate;
use vdbench_replay::rtklib::{imu_times_s, read_pos, read_raw_imu, read_time_tag};
use vdbench_replay::{
    degrade, detect_format, load_drive, read_drive, DegradeParams, DriveFormat, FrontEndOptions,
    GradeCompensation, ImuRate, ImuTimeBase, MountYaw, ReplayData,
};
use vdbench_types::{map_from_body, wrap_angle, ImuSample, TruthSample};

fn data_dir() -> PathBuf {
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../../shared/data/rtklibexplorer_drive_0708");
    assert!(
        p.join("gnss_1934_sf.pos").is_file() && p.join("imu_1934.csv.tag").is_file(),
        "real-drive data set missing: expected {} with gnss_1934_sf.pos, imu_1934.csv, imu_1934.csv.tag \
         and imu_1934_gpst_derived.csv (the shared data set; see its PROVENANCE.md)",
        p.display()
    );
    p
}

fn drive() -> &'static ReplayData {
    static D: OnceLock<ReplayData> = OnceLock::new();
    D.get_or_init(|| {
        load_drive(&data_dir(), &FrontEndOptions::default()).expect("the real drive loads")
    })
}

fn corr_slope(x: &[f64], y: &[f64]) -> (f64, f64) {
    let n = x.len() as f64;
    let (mx, my) = (x.iter().sum::<f64>() / n, y.iter().sum::<f64>() / n);
    let sxy: f64 = x.iter().zip(y).map(|(a, b)| (a - mx) * (b - my)).sum();
    let sxx: f64 = x.iter().map(|a| (a - mx).powi(2)).sum();
    let syy: f64 = y.iter().map(|b| (b - my).powi(2)).sum();
    (sxy / (sxx * syy).sqrt(), sxy / sxx)
}

/// (IMU sample, reference at its time) where the reference speed ≥ `min_speed`.
fn moving_pairs(d: &ReplayData, min_speed: f64) -> Vec<(ImuSample, TruthSample)> {
    d.imu
        .iter()
        .filter_map(|s| d.reference_at(s.t_s).map(|r| (*s, r)))
        .filter(|(_, r)| r.u_mps.hypot(r.v_mps) >= min_speed)
        .collect()
}

#[test]
fn detects_the_rtklib_trio() {
    let dir = data_dir();
    assert_eq!(
        detect_format(&dir).unwrap(),
        DriveFormat::RtklibTrio {
            pos: dir.join("gnss_1934_sf.pos"),
            imu: dir.join("imu_1934.csv"),
            tag: dir.join("imu_1934.csv.tag"),
        }
    );
    // A file inside the directory finds the same log.
    assert!(matches!(
        detect_format(&dir.join("gnss_1934_sf.pos")).unwrap(),
        DriveFormat::RtklibTrio { .. }
    ));
}

#[test]
fn sanity_duration_path_speed_rates() {
    let d = drive();
    for n in &d.notes {
        println!("{n}");
    }
    let pos = read_pos(&data_dir().join("gnss_1934_sf.pos")).unwrap();
    assert_eq!(pos.len(), 2197);
    let rtk_span = pos[pos.len() - 1].t_s - pos[0].t_s;
    println!(
        "RTK span {rtk_span:.3} s, common span {:.3} s",
        d.report.span_s
    );
    assert!((rtk_span - 549.0).abs() < 0.5, "{rtk_span}");
    // The IMU starts 3.4 s after the RTK track and ends 3.0 s after it.
    assert!(
        d.report.span_s > 545.0 && d.report.span_s <= rtk_span,
        "{}",
        d.report.span_s
    );
    let path_m: f64 = d
        .rtk_fixes
        .windows(2)
        .map(|w| (w[1].x_m - w[0].x_m).hypot(w[1].y_m - w[0].y_m))
        .sum();
    let max_speed = d
        .reference
        .iter()
        .map(|r| r.u_mps.hypot(r.v_mps))
        .fold(0.0, f64::max);
    println!("path {path_m:.1} m, max speed {max_speed:.2} m/s");
    assert!((3900.0..4200.0).contains(&path_m), "{path_m}");
    assert!((15.5..17.0).contains(&max_speed), "{max_speed}");
    // Fix quality: all 8 float epochs lie in the common span.
    assert_eq!(d.report.gnss_fixes, 2183);
    assert_eq!(d.report.gnss_not_fixed, 2197 - 2189);
    // IMU: ~100 Hz, 1 138 repeats (2.07 %), two boundary lines.
    let r = &d.report;
    println!(
        "IMU native {:.3} Hz (mean {:.3} Hz), {} repeats, {} boundary lines",
        r.imu_native_rate_hz,
        r.imu_mean_rate_hz,
        r.imu_repeats_dropped,
        r.imu_boundary_lines_dropped
    );
    assert!((r.imu_native_rate_hz - 100.0).abs() < 0.5);
    assert!(r.imu_mean_rate_hz < r.imu_native_rate_hz && r.imu_mean_rate_hz > 97.0);
    assert_eq!(r.imu_repeats_dropped, 1138);
    assert_eq!(r.imu_boundary_lines_dropped, 2);
    assert_eq!(r.imu_rate_hz, 20.0);
    let expected = (d.report.span_s * 20.0).floor() as usize + 1;
    assert!(
        d.imu.len().abs_diff(expected) <= 2,
        "{} vs {expected}",
        d.imu.len()
    );
    assert!(d
        .imu
        .windows(2)
        .all(|w| (w[1].t_s - w[0].t_s - 0.05).abs() < 1e-9));
    // Streams start together at t0.
    assert_eq!(d.imu[0].t_s, 0.0);
    assert!(d.rtk_fixes[0].t_s >= 0.0 && d.rtk_fixes[0].t_s < 0.25);
}

#[test]
fn levelled_accelerometer_at_rest() {
    let d = drive();
    let lev = d.report.levelling.expect("the drive is levelled");
    println!(
        "static window {:?}, roll {:.3}°, pitch {:.3}°, |f| {:.4}, scale {:.5}, gyro bias {:?}",
        d.report.static_window_s,
        lev.roll_rad.to_degrees(),
        lev.pitch_rad.to_degrees(),
        lev.gravity_norm_mps2,
        d.report.accel_scale,
        d.report.gyro_bias_radps
    );
    // Python over GPST 3–8 s of the raw capture: f̄ = (1.1535, 0.3024, 9.8614) →
    // roll 1.756°, pitch −6.669°.
    assert!((lev.roll_rad.to_degrees() - 1.756).abs() < 0.1);
    assert!((lev.pitch_rad.to_degrees() + 6.669).abs() < 0.1);
    // The static start lasts until the car moves at ≈34.6 s after t0; the
    // rotation fitted on the first 5 s must level 10–30 s as well.
    let (win_a, win_b) = (10.0, 30.0);
    let still = d
        .reference
        .iter()
        .filter(|r| r.t_s >= win_a && r.t_s <= win_b);
    assert!(
        still.clone().all(|r| r.u_mps.abs() < 0.05),
        "the car is at rest in the test window"
    );
    let fmt = detect_format(&data_dir()).unwrap();
    let raw = read_drive(&fmt, ImuTimeBase::default()).unwrap();
    let rest: Vec<[f64; 3]> = raw
        .imu
        .iter()
        .filter(|s| (win_a..=win_b).contains(&(s.t_s - d.t0_s)))
        .map(|s| {
            let l = lev.apply(s.accel_mps2).map(|c| c * d.report.accel_scale);
            let h = map_from_body(d.report.mount_yaw_rad, [l[0], l[1]]);
            [h[0], h[1], l[2]]
        })
        .collect();
    let n = rest.len() as f64;
    let mean = [0, 1, 2].map(|i| rest.iter().map(|v| v[i]).sum::<f64>() / n);
    println!(
        "levelled f at rest 10–30 s: {mean:?} (g = {:.4})",
        d.report.gravity_mps2
    );
    assert!(mean[0].abs() < 0.05 && mean[1].abs() < 0.05, "{mean:?}");
    assert!((mean[2] - d.report.gravity_mps2).abs() < 0.05, "{mean:?}");
    // The estimator stream agrees.
    let s: Vec<&ImuSample> = d
        .imu
        .iter()
        .filter(|s| (win_a..=win_b).contains(&s.t_s))
        .collect();
    let ax = s.iter().map(|s| s.ax_mps2).sum::<f64>() / s.len() as f64;
    let ay = s.iter().map(|s| s.ay_mps2).sum::<f64>() / s.len() as f64;
    assert!(ax.abs() < 0.05 && ay.abs() < 0.05, "({ax}, {ay})");
    // For the record: the last stop (parking lot), a different road attitude.
    let last: Vec<&ImuSample> = d
        .imu
        .iter()
        .filter(|s| (528.0..544.0).contains(&s.t_s))
        .collect();
    println!(
        "final stop 528–544 s: ax {:.3}, ay {:.3} m/s²",
        last.iter().map(|s| s.ax_mps2).sum::<f64>() / last.len() as f64,
        last.iter().map(|s| s.ay_mps2).sum::<f64>() / last.len() as f64
    );
}

#[test]
fn imu_axes_against_the_rtk_track() {
    // As mounted (identity map, no yaw fit): x reads *minus* the forward
    // acceleration, y minus the centripetal one; gyro z is CCW about up.
    let raw_axes = load_drive(
        &data_dir(),
        &FrontEndOptions {
            mount_yaw: MountYaw::Fixed,
            ..FrontEndOptions::default()
        },
    )
    .unwrap();
    let check = |d: &ReplayData| {
        let p = moving_pairs(d, 2.0);
        let col = |f: fn(&(ImuSample, TruthSample)) -> (f64, f64)| -> (Vec<f64>, Vec<f64>) {
            p.iter().map(f).unzip()
        };
        let (rx, ix) = col(|(s, r)| (r.ax_mps2, s.ax_mps2));
        let (ry, iy) = col(|(s, r)| (r.ay_mps2, s.ay_mps2));
        let (rr, ir) = col(|(s, r)| (r.r_radps, s.r_radps));
        [
            corr_slope(&rx, &ix),
            corr_slope(&ry, &iy),
            corr_slope(&rr, &ir),
        ]
    };
    let [x0, y0, r0] = check(&raw_axes);
    println!("as mounted: ax {x0:?}, ay {y0:?}, r {r0:?}");
    assert!(
        x0.0 < -0.8 && y0.0 < -0.8,
        "sensor x, y point backwards and right"
    );
    assert!(
        r0.0 > 0.98 && (r0.1 - 1.0).abs() < 0.03,
        "gyro z is CCW about up: {r0:?}"
    );
    // The default fits the mount yaw: ≈180° (here 174°), then all three agree.
    let d = drive();
    let alpha = d.report.mount_yaw_rad;
    println!("mount yaw {:.2}°", alpha.to_degrees());
    assert!(wrap_angle(alpha - std::f64::consts::PI).abs() < 15f64.to_radians());
    let [x, y, r] = check(d);
    println!("fitted: ax {x:?}, ay {y:?}, r {r:?}");
    for (c, k) in [x, y] {
        assert!(c > 0.8 && (0.9..1.2).contains(&k), "({c}, {k})");
    }
    assert!(r.0 > 0.98 && (r.1 - 1.0).abs() < 0.03);
}

#[test]
fn time_base_reproduces_the_derived_csv() {
    let dir = data_dir();
    let tag_path = dir.join("imu_1934.csv.tag");
    let tag = read_time_tag(&tag_path).unwrap();
    assert_eq!(tag.header_text, "TIMETAG RTKLIB demo5");
    assert_eq!(tag.fpos_size_bytes, 4);
    // The last record's fpos is the capture's size with CRLF line ends
    // (the stored copy has LF: one byte less per line).
    let raw_bytes = std::fs::metadata(dir.join("imu_1934.csv")).unwrap().len();
    let log = read_raw_imu(&dir.join("imu_1934.csv")).unwrap();
    assert_eq!(
        tag.records.last().unwrap().fpos_bytes,
        raw_bytes + log.lines_total as u64
    );
    let derived = std::fs::read_to_string(dir.join("imu_1934_gpst_derived.csv")).unwrap();
    let der: Vec<Vec<f64>> = derived
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|c| c.parse().unwrap()).collect())
        .collect();
    assert_eq!(
        der.len(),
        log.rows.len(),
        "the derived CSV also drops the first and last lines"
    );
    assert!((der[0][0] - 1_752_003_261.854).abs() < 1e-6);
    let scaled = imu_times_s(
        &log.rows,
        &tag,
        ImuTimeBase::TickScaledToTagDuration,
        &tag_path,
    )
    .unwrap();
    let clock = imu_times_s(&log.rows, &tag, ImuTimeBase::TickFromTagStart, &tag_path).unwrap();
    let mut max_dt: f64 = 0.0;
    let mut max_dv: f64 = 0.0;
    for ((row, d), t) in log.rows.iter().zip(&der).zip(&scaled) {
        max_dt = max_dt.max((t - d[0]).abs());
        for k in 0..3 {
            max_dv = max_dv.max((row.accel_g[k] * 9.806_65 - d[1 + k]).abs());
            max_dv = max_dv.max((row.gyro_dps[k].to_radians() - d[4 + k]).abs());
        }
    }
    let span = (log.rows[log.rows.len() - 1].tick_ms - log.rows[0].tick_ms) as f64 / 1000.0;
    let stretch_s = tag.duration_s() - span;
    let end_gap = der[der.len() - 1][0] - clock[clock.len() - 1];
    println!(
        "scaled vs derived: max |Δt| {:.3} ms, max |Δvalue| {max_dv:.2e}; tick span {span:.3} s, \
         tag duration {:.3} s → stretch {:.1} ppm; tick clock vs derived at the end {:.1} ms",
        max_dt * 1e3,
        tag.duration_s(),
        stretch_s / span * 1e6,
        end_gap * 1e3
    );
    // The derived CSV keeps 4 decimals: 0.05 ms rounding.
    assert!(max_dt < 1e-4, "{max_dt}");
    assert!(max_dv < 1e-4, "{max_dv}");
    // The unscaled clock starts with the derived times and falls behind
    // linearly by exactly the stretch.
    assert_eq!(clock[0], scaled[0]);
    assert!(
        (end_gap - stretch_s).abs() < 1e-4,
        "{end_gap} vs {stretch_s}"
    );
}

/// The IMU-stamp lag [ms] that best aligns the gyro yaw rate with the
/// reference yaw rate over reference times in [a, b) at ≥ 3 m/s:
/// argmin over L (5 ms grid) of Σ (r_imu(t + L) − r_ref(t))².
fn best_lag_ms(d: &ReplayData, a: f64, b: f64) -> i32 {
    let t: Vec<f64> = d.imu.iter().map(|s| s.t_s).collect();
    let r: Vec<f64> = d.imu.iter().map(|s| s.r_radps).collect();
    let refs: Vec<&TruthSample> = d
        .reference
        .iter()
        .filter(|s| s.t_s >= a && s.t_s < b && s.u_mps >= 3.0)
        .collect();
    (-300..=300)
        .step_by(5)
        .map(|l| {
            let sse: f64 = refs
                .iter()
                .filter_map(|s| {
                    interpolate(&t, &r, s.t_s + f64::from(l) / 1000.0)
                        .map(|v| (v - s.r_radps).powi(2))
                })
                .sum();
            (l, sse)
        })
        .min_by(|x, y| x.1.total_cmp(&y.1))
        .map(|(l, _)| l)
        .unwrap_or(i32::MAX)
}

#[test]
fn tick_clock_keeps_a_constant_lag_to_the_gnss() {
    let windows = [(40.0, 200.0), (200.0, 330.0), (330.0, 530.0)];
    let lags = |base| {
        let o = FrontEndOptions {
            imu_time_base: base,
            imu_rate: ImuRate::Native,
            ..FrontEndOptions::default()
        };
        let d = load_drive(&data_dir(), &o).unwrap();
        windows.map(|(a, b)| best_lag_ms(&d, a, b))
    };
    let clock = lags(ImuTimeBase::TickFromTagStart);
    let scaled = lags(ImuTimeBase::TickScaledToTagDuration);
    println!(
        "gyro-vs-course lag [ms] per window {windows:?}: tick clock {clock:?}, scaled {scaled:?}"
    );
    // Tick clock: no lag to speak of, and none that grows.
    assert!(clock.iter().all(|l| l.abs() <= 30), "{clock:?}");
    assert!(
        clock.iter().max().unwrap() - clock.iter().min().unwrap() <= 40,
        "{clock:?}"
    );
    // Scaled: the lag grows by the stretch between the window centres.
    let tag = read_time_tag(&data_dir().join("imu_1934.csv.tag")).unwrap();
    let log = read_raw_imu(&data_dir().join("imu_1934.csv")).unwrap();
    let span = (log.rows[log.rows.len() - 1].tick_ms - log.rows[0].tick_ms) as f64 / 1000.0;
    let ppm = (tag.duration_s() - span) / span;
    let predicted_ms = ppm * (430.0 - 120.0) * 1000.0;
    let drift = f64::from(scaled[2] - scaled[0]);
    println!("scaled drift {drift} ms, predicted {predicted_ms:.1} ms");
    assert!(
        (drift - predicted_ms).abs() < 40.0,
        "{drift} vs {predicted_ms}"
    );
}

#[test]
fn gyro_heading_tracks_the_course() {
    let d = drive();
    println!(
        "heading {:?} seeded at {:.2} s",
        d.report.heading_used, d.report.heading_seed_t_s
    );
    assert!(d.report.heading_seed_t_s > 34.0 && d.report.heading_seed_t_s < 45.0);
    let e: Vec<f64> = moving_pairs(d, 3.0)
        .iter()
        .map(|(s, r)| wrap_angle(s.psi_rad - r.psi_rad).to_degrees())
        .collect();
    let rms = (e.iter().map(|x| x * x).sum::<f64>() / e.len() as f64).sqrt();
    let max = e.iter().fold(0.0_f64, |m, x| m.max(x.abs()));
    println!(
        "gyro heading vs RTK course over {} samples ≥ 3 m/s: RMS {rms:.2}°, max {max:.2}°",
        e.len()
    );
    // Residual bias after the static mean (~0.005 °/s) plus scale error over
    // a few thousand degrees of turning: a few degrees, not tens.
    assert!(rms < 3.0 && max < 6.0, "rms {rms}, max {max}");
}

#[test]
fn grade_compensation_reduces_the_forward_residual() {
    let res = |d: &ReplayData| {
        let p = moving_pairs(d, 2.0);
        (p.iter()
            .map(|(s, r)| (s.ax_mps2 - r.ax_mps2).powi(2))
            .sum::<f64>()
            / p.len() as f64)
            .sqrt()
    };
    let g = load_drive(
        &data_dir(),
        &FrontEndOptions {
            grade: GradeCompensation::OracleFromReference,
            ..FrontEndOptions::default()
        },
    )
    .unwrap();
    let (plain, comp) = (res(drive()), res(&g));
    println!("a_x − reference RMS: {plain:.3} m/s² plain, {comp:.3} grade-compensated");
    assert!(comp < 0.75 * plain, "{comp} vs {plain}");
}

#[test]
fn degrade_the_real_track() {
    let d = drive();
    let p = DegradeParams::default();
    let a = degrade(&d.rtk_fixes, &p, 11).unwrap();
    assert_eq!(a, degrade(&d.rtk_fixes, &p, 11).unwrap());
    // One fix per second over the common span.
    assert!(
        a.len().abs_diff(d.report.span_s.floor() as usize) <= 1,
        "{}",
        a.len()
    );
    let mut e = Vec::new();
    for f in &a {
        let r = d
            .rtk_fixes
            .iter()
            .find(|r| r.t_s == f.t_s)
            .expect("degraded fixes keep RTK times");
        e.push(f.x_m - r.x_m);
        e.push(f.y_m - r.y_m);
    }
    let std = (e.iter().map(|x| x * x).sum::<f64>() / e.len() as f64).sqrt();
    println!("{} degraded fixes, error std {std:.3} m", a.len());
    assert!((std - 2.5).abs() < 0.2, "{std}");
}

#[test]
fn max_duration_cuts_every_stream() {
    let o = FrontEndOptions {
        max_duration_s: Some(60.0),
        ..FrontEndOptions::default()
    };
    let d = load_drive(&data_dir(), &o).unwrap();
    assert!((d.report.span_s - 60.0).abs() < 1e-9);
    assert!(d.imu.last().unwrap().t_s <= 60.0 + 1e-9);
    assert!(d.rtk_fixes.last().unwrap().t_s <= 60.0 + 1e-9);
    assert!(d.reference.last().unwrap().t_s <= 60.0 + 1e-9);
}

#[test]
fn receiver_velocity_sigma_and_the_3d_stream() {
    let d = drive();
    // The .pos carries vn, ve and sdn, sde on every epoch.
    assert!(d
        .rtk_fixes
        .iter()
        .all(|f| f.vel_enu_mps.is_some() && f.sigma_m.is_some()));
    // RTK velocity against the reference's (the same .pos): equal.
    let f = d.rtk_fixes[d.rtk_fixes.len() / 2];
    let r = d.reference_at(f.t_s).unwrap();
    let v = f.vel_enu_mps.unwrap();
    assert!((v[0].hypot(v[1]) - r.u_mps.hypot(r.v_mps)).abs() < 1e-9);
    // imu3d: all six axes, not levelled, bias in: at rest its mean is the
    // raw specific force (|f| 9.933 m/s² before the scale) and levelling
    // it by the reported C gives the vertical.
    let init = d.init;
    assert_eq!(init.used, vdbench_replay::InitUsed::Static);
    let rest: Vec<[f64; 3]> = d
        .imu
        .iter()
        .filter(|s| (10.0..=30.0).contains(&s.t_s))
        .map(|s| s.imu3d.expect("six axes").f_mps2)
        .collect();
    let n = rest.len() as f64;
    let mean = [0, 1, 2].map(|i| rest.iter().map(|v| v[i]).sum::<f64>() / n);
    let norm = (mean[0].powi(2) + mean[1].powi(2) + mean[2].powi(2)).sqrt();
    println!("imu3d f at rest 10–30 s: {mean:?}, |f| {norm:.4}, init {init:?}");
    assert!((norm * d.report.accel_scale - d.report.gravity_mps2).abs() < 0.05);
    let lev = d.report.levelling.unwrap();
    let l = lev.apply(mean);
    assert!(l[0].abs() < 0.05 && l[1].abs() < 0.05, "{l:?}");
    assert!((init.roll_rad - lev.roll_rad).abs() < 1e-12);
    assert!((init.pitch_rad - lev.pitch_rad).abs() < 1e-12);
}

#[test]
fn the_drive_cut_in_motion_at_10_hz() {
    // Experiment (a) of issue 10: the drive from 120 s on, its IMU decimated
    // to 10 Hz, with the default options (no flag).
    let fmt = detect_format(&data_dir()).unwrap();
    let mut raw = read_drive(&fmt, ImuTimeBase::default()).unwrap();
    let t_cut = drive().t0_s + 120.0;
    raw.imu.retain(|s| s.t_s >= t_cut);
    raw.imu = raw.imu.into_iter().step_by(10).collect();
    raw.gnss.retain(|p| p.t_s >= t_cut);
    let d = vdbench_replay::process_drive(raw, &FrontEndOptions::default()).unwrap();
    for n in &d.notes {
        println!("{n}");
    }
    println!("init {:?}", d.init);
    assert_eq!(d.init.used, vdbench_replay::InitUsed::MovingGnss);
    assert!(
        (d.report.imu_rate_hz - 10.0).abs() < 0.5,
        "{}",
        d.report.imu_rate_hz
    );
    assert_eq!(d.report.imu_rate_hz, d.report.imu_native_rate_hz);
    // The mount yaw is the whole drive's (≈174°) within a few degrees: the
    // in-motion window lies on a ≈7 % climb (v_up 0.38 m/s at 5.6 m/s) in a right turn, so its
    // levelling (pitch −3.3° against −6.7° parked) carries the road's
    // attitude into the one constant rotation of the planar stream, and
    // that leaks into the yaw fit (measured 171.3° against 174.4°).
    let full = drive().report.mount_yaw_rad;
    println!(
        "mount yaw: cut {:.2}°, full drive {:.2}°",
        d.report.mount_yaw_rad.to_degrees(),
        full.to_degrees()
    );
    assert!(wrap_angle(d.report.mount_yaw_rad - full).abs().to_degrees() < 5.0);
    assert!(d.imu.iter().all(|s| s.imu3d.is_some()));
    assert!(
        d.init.psi_rad.is_finite(),
        "moving: the course is the heading"
    );
}
