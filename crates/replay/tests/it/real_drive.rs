//! The real drive (rtklibexplorer GNSS_IMU drive_0708), read from the shared
//! data directory — never copied into the repository. Missing data fails.
//!
//! Independent figures used below: PROVENANCE.md (≈549 s, ≈4.0 km, up to
//! 16 m/s, 2 189 of 2 197 epochs fixed); a Python pass over the raw capture
//! (1 138 rows repeat all six values of the previous row).

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use vdbench_replay::frontend::interpolate;
use vdbench_replay::geodesy::LocalTangentPlane;
use vdbench_replay::records::project;
use vdbench_replay::rtklib::{imu_times_s, read_pos, read_raw_imu, read_time_tag};
use vdbench_replay::{
    degrade_records, detect_format, load_drive, process_drive, process_drive_oracle, read_drive,
    reference_at, reference_truth, AlignParams, DegradeParams, DriveFormat, FrontEndOptions,
    GnssSource, GradeCompensation, ImuRate, ImuTimeBase, InitUsed, MountYaw, Position, RawDrive,
    ReferenceTrack, ReplayData, ReplayError,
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

/// A replay: what the estimators get, and the reference it is scored against.
struct Scored {
    data: ReplayData,
    truth: Vec<TruthSample>,
}

impl Scored {
    fn new(data: ReplayData, opts: &FrontEndOptions) -> Self {
        let truth = reference_truth(&reference(), &data, opts).expect("the .pos scores the drive");
        Self { data, truth }
    }
}

/// The log as read (absolute times, before the front end).
fn raw() -> &'static RawDrive {
    static R: OnceLock<RawDrive> = OnceLock::new();
    R.get_or_init(|| {
        read_drive(&detect_format(&data_dir()).unwrap(), ImuTimeBase::default())
            .expect("the real drive reads")
    })
}

/// The reference: an RTKLIB trio has no other, so it is the `.pos` itself.
fn reference() -> ReferenceTrack {
    raw()
        .reference_track()
        .expect("an RTK-only log scores against its track")
}

/// The default replay: GNSS as recorded, the mount yaw aligned in motion
/// from the GNSS (no reference read).
fn drive() -> &'static Scored {
    static D: OnceLock<Scored> = OnceLock::new();
    D.get_or_init(|| {
        let opts = FrontEndOptions::default();
        let (data, reference) = load_drive(&data_dir(), &opts).expect("the real drive loads");
        assert_eq!(reference.map(|r| r.file), Some(self::reference().file));
        Scored::new(data, &opts)
    })
}

fn oracle_opts() -> FrontEndOptions {
    FrontEndOptions {
        mount_yaw: MountYaw::OracleFitToReference { min_speed_mps: 2.0 },
        ..FrontEndOptions::default()
    }
}

/// ORACLE: the replay before issue 22, its mount yaw fitted to the
/// reference over the whole log.
fn oracle_drive() -> &'static Scored {
    static D: OnceLock<Scored> = OnceLock::new();
    D.get_or_init(|| {
        let opts = oracle_opts();
        let data = process_drive_oracle(&raw().robot_as_recorded(), &reference(), &opts)
            .expect("the real drive loads with the oracle mount");
        Scored::new(data, &opts)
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

/// (estimators' IMU sample, reference at its time) where the reference
/// speed ≥ `min_speed`.
fn moving_pairs(d: &Scored, min_speed: f64) -> Vec<(ImuSample, TruthSample)> {
    d.data
        .imu
        .iter()
        .filter_map(|s| reference_at(&d.truth, s.t_s).map(|r| (*s, r)))
        .filter(|(_, r)| r.u_mps.hypot(r.v_mps) >= min_speed)
        .collect()
}

/// The whole front-end stream: before the estimators' start, then theirs.
fn whole_stream(d: &ReplayData) -> Vec<ImuSample> {
    d.imu_before_start.iter().chain(&d.imu).copied().collect()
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
    // Its only position source is the RTK track: that is the reference the
    // scorer reads, and the robot's GNSS as recorded.
    let raw = raw();
    assert!(raw.reference.is_none() && raw.only_source_is_rtk());
    let r = reference();
    assert_eq!(r.file, dir.join("gnss_1934_sf.pos"));
    // Debug text: the records' absent fields are NaN, unequal with ==.
    assert!(format!("{:?}", r.track) == format!("{:?}", raw.gnss));
    let robot = raw.robot_as_recorded();
    assert_eq!(robot.gnss_source, GnssSource::AsRecorded);
    assert!(format!("{:?}", robot.gnss) == format!("{:?}", raw.gnss));
}

#[test]
fn sanity_duration_path_speed_rates() {
    let Scored { data: d, truth } = drive();
    for n in &d.notes {
        println!("{n}");
    }
    assert!(
        d.notes[0].starts_with("GNSS: as recorded"),
        "{}",
        d.notes[0]
    );
    let pos = read_pos(&data_dir().join("gnss_1934_sf.pos")).unwrap();
    assert_eq!(pos.len(), 2197);
    let rtk_span = pos[pos.len() - 1].t_s - pos[0].t_s;
    println!(
        "RTK span {rtk_span:.3} s, common span {:.3} s, estimators from {:.2} s",
        d.report.span_s, d.estimates_start_s
    );
    assert!((rtk_span - 549.0).abs() < 0.5, "{rtk_span}");
    // The IMU starts 3.4 s after the RTK track and ends 3.0 s after it.
    assert!(
        d.report.span_s > 545.0 && d.report.span_s <= rtk_span,
        "{}",
        d.report.span_s
    );
    // Path and speed over the whole common span, from the reference (the
    // same .pos; the fused GNSS starts only with the estimators).
    let path_m: f64 = truth
        .windows(2)
        .map(|w| (w[1].x_m - w[0].x_m).hypot(w[1].y_m - w[0].y_m))
        .sum();
    let max_speed = truth
        .iter()
        .map(|r| r.u_mps.hypot(r.v_mps))
        .fold(0.0, f64::max);
    println!("path {path_m:.1} m, max speed {max_speed:.2} m/s");
    assert!((3900.0..4200.0).contains(&path_m), "{path_m}");
    assert!((15.5..17.0).contains(&max_speed), "{max_speed}");
    // Fix quality: 2 183 epochs in the common span, all 8 float epochs
    // among them.
    let in_span = pos
        .iter()
        .filter(|p| p.t_s >= d.t0_s - 1e-9 && p.t_s <= d.t0_s + d.report.span_s + 1e-9)
        .count();
    assert_eq!(in_span, 2183);
    assert_eq!(d.report.gnss_not_fixed, 2197 - 2189);
    // The estimators fuse those from their start on (issue 22; before, all
    // 2 183 were reported): the 4 Hz epochs after `estimates_start_s`.
    let after = pos
        .iter()
        .filter(|p| {
            p.t_s >= d.t0_s + d.estimates_start_s - 1e-9 && p.t_s <= d.t0_s + d.report.span_s + 1e-9
        })
        .count();
    println!("fused fixes {} of {in_span}", d.report.gnss_fixes);
    assert_eq!(d.report.gnss_fixes, d.gnss.len());
    assert_eq!(d.gnss.len(), after);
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
    let all = whole_stream(d);
    let expected = (d.report.span_s * 20.0).floor() as usize + 1;
    assert!(
        all.len().abs_diff(expected) <= 2,
        "{} vs {expected}",
        all.len()
    );
    assert!(all
        .windows(2)
        .all(|w| (w[1].t_s - w[0].t_s - 0.05).abs() < 1e-9));
    // The front end starts at t0; the estimators' streams start together
    // at `estimates_start_s`.
    assert_eq!(all[0].t_s, 0.0);
    let start = d.estimates_start_s;
    assert!(d.imu[0].t_s >= start && d.imu[0].t_s < start + 0.05);
    assert!(d.gnss[0].t_s >= start && d.gnss[0].t_s < start + 0.25);
}

#[test]
fn levelled_accelerometer_at_rest() {
    let Scored { data: d, truth } = drive();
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
    let still = truth.iter().filter(|r| r.t_s >= win_a && r.t_s <= win_b);
    assert!(
        still.clone().all(|r| r.u_mps.abs() < 0.05),
        "the car is at rest in the test window"
    );
    let rest: Vec<[f64; 3]> = raw()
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
    // The front end's stream agrees. The estimators start only once the
    // car moves and the alignment is done (issue 22), so 10–30 s is in the
    // stream before their start.
    assert!(d.estimates_start_s > 34.6, "{}", d.estimates_start_s);
    let s: Vec<&ImuSample> = d
        .imu_before_start
        .iter()
        .filter(|s| (win_a..=win_b).contains(&s.t_s))
        .collect();
    assert_eq!(s.len(), 401);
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

/// Correlation and slope of the IMU's (a_x, a_y, r) against the
/// reference's while moving ≥ 2 m/s.
fn axes_check(d: &Scored) -> [(f64, f64); 3] {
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
}

#[test]
fn imu_axes_against_the_rtk_track() {
    // As mounted (identity map, no yaw fitted): x reads *minus* the forward
    // acceleration, y minus the centripetal one; gyro z is CCW about up.
    let opts = FrontEndOptions {
        mount_yaw: MountYaw::Fixed(AlignParams::default()),
        ..FrontEndOptions::default()
    };
    let (fixed, _) = load_drive(&data_dir(), &opts).unwrap();
    assert_eq!(fixed.report.mount_yaw_rad, 0.0);
    let [x0, y0, r0] = axes_check(&Scored::new(fixed, &opts));
    println!("as mounted: ax {x0:?}, ay {y0:?}, r {r0:?}");
    assert!(
        x0.0 < -0.8 && y0.0 < -0.8,
        "sensor x, y point backwards and right"
    );
    assert!(
        r0.0 > 0.98 && (r0.1 - 1.0).abs() < 0.03,
        "gyro z is CCW about up: {r0:?}"
    );
    // The default aligns the mount yaw in motion from the GNSS alone:
    // ≈180° (the oracle fit says 174.38°, below), then all three agree.
    let d = drive();
    let a = d.data.report.alignment.expect("the drive aligns");
    println!(
        "aligned mount yaw {:.2}° ± {:.2}° by {:.2} s ({} epochs), refined {:?}",
        a.mount_yaw_rad.to_degrees(),
        a.mount_yaw_sigma_rad.to_degrees(),
        a.t_done_s,
        a.epochs,
        a.refined[..a.refined_len]
            .iter()
            .map(|r| (r.0, r.1.to_degrees(), r.2.to_degrees()))
            .collect::<Vec<_>>()
    );
    assert_eq!(d.data.report.mount_yaw_rad, a.mount_yaw_rad);
    let oracle = 174.38_f64.to_radians();
    let e0 = wrap_angle(a.mount_yaw_rad - oracle).to_degrees();
    let e_last = wrap_angle(a.yaw_at(f64::INFINITY) - oracle).to_degrees();
    println!("vs the oracle's 174.38°: {e0:.2}° at completion, {e_last:.2}° last refined");
    // Measured: 177.23° ± 14.98° at 88.85 s (195 epochs), +2.85° off the
    // oracle's 174.38° (a coarse alignment: its σ is 15° by design); refined
    // causally to 165.68° ± 7.49° at 170.4 s (−8.70°) and 171.82° ± 3.74°
    // at 357.9 s (−2.56°). The RTK fixes state a σ of centimetres, so the
    // speed gate is the 0.5 m/s floor, not 2 m/s: the slow epochs enter
    // too, which takes longer to complete but lands nearer (with the 2 m/s
    // gate: 162.78° at 59.60 s from 66 epochs, −11.60°).
    assert!(e0.abs() < 3.5, "{e0}");
    assert!((a.t_done_s - 88.85).abs() < 0.5, "{}", a.t_done_s);
    assert_eq!(a.refined_len, 2);
    let e1 = wrap_angle(a.refined[0].1 - oracle).to_degrees();
    assert!(e1.abs() < 9.5, "{e1}");
    assert!(e_last.abs() < 3.5, "{e_last}");
    let [x, y, r] = axes_check(d);
    println!("aligned: ax {x:?}, ay {y:?}, r {r:?}");
    for (c, k) in [x, y] {
        assert!(c > 0.8 && (0.9..1.2).contains(&k), "({c}, {k})");
    }
    assert!(r.0 > 0.98 && (r.1 - 1.0).abs() < 0.03);
}

#[test]
fn oracle_mount_yaw_fitted_to_the_reference() {
    // ORACLE (the default before issue 22): α fitted to the reference over
    // the whole log: 174.38°, and all three axes agree with the reference.
    let d = oracle_drive();
    let alpha = d.data.report.mount_yaw_rad.to_degrees();
    println!("oracle mount yaw {alpha:.3}°");
    assert!((alpha - 174.38).abs() < 0.05, "{alpha}");
    assert!(d.data.report.alignment.is_none());
    assert!(d
        .data
        .notes
        .iter()
        .any(|n| n.starts_with("ORACLE: mount yaw")));
    let [x, y, r] = axes_check(d);
    println!("oracle-fitted: ax {x:?}, ay {y:?}, r {r:?}");
    for (c, k) in [x, y] {
        assert!(c > 0.8 && (0.9..1.2).contains(&k), "({c}, {k})");
    }
    assert!(r.0 > 0.98 && (r.1 - 1.0).abs() < 0.03);
    // Without the reference the option is refused.
    assert!(matches!(
        process_drive(&raw().robot_as_recorded(), &oracle_opts()),
        Err(ReplayError::Unavailable {
            option: "mount_yaw",
            ..
        })
    ));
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
fn best_lag_ms(d: &Scored, a: f64, b: f64) -> i32 {
    // The whole front-end stream: a timing property, not an estimate.
    let all = whole_stream(&d.data);
    let t: Vec<f64> = all.iter().map(|s| s.t_s).collect();
    let r: Vec<f64> = all.iter().map(|s| s.r_radps).collect();
    let refs: Vec<&TruthSample> = d
        .truth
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
        let (d, _) = load_drive(&data_dir(), &o).unwrap();
        windows.map(|(a, b)| best_lag_ms(&Scored::new(d.clone(), &o), a, b))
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
    let r = &d.data.report;
    println!(
        "heading {:?} seeded at {:.2} s, estimators from {:.2} s",
        r.heading_used, r.heading_seed_t_s, d.data.estimates_start_s
    );
    // Seeded by the in-motion alignment once it is complete (before issue
    // 22: the first course at ≥ 3 m/s, 34–45 s); NaN before, and the
    // estimators start there.
    let a = r.alignment.expect("aligned");
    assert_eq!(r.heading_seed_t_s, a.t_done_s);
    // Measured 88.85 s (the alignment's completion, below; 59.60 s with
    // the 2 m/s speed gate before the one from the fixes' σ).
    assert!(
        (r.heading_seed_t_s - 88.85).abs() < 0.5,
        "{}",
        r.heading_seed_t_s
    );
    assert_eq!(d.data.estimates_start_s, r.heading_seed_t_s);
    assert!(d.data.imu_before_start.iter().all(|s| s.psi_rad.is_nan()));
    assert!(d.data.imu.iter().all(|s| s.psi_rad.is_finite()));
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
    // The seed: the alignment's course average, its older epochs
    // forgotten, is 0.12° off the RTK course at 88.85 s (stated σ 1.10°;
    // 2.2° off at 59.6 s before the forgetting and the later completion;
    // before issue 22 the seed was the course at the first fix ≥ 3 m/s,
    // and the bounds below were RMS < 3°, max < 6°). Then the residual
    // bias after the static mean (~0.005 °/s) plus scale error over a few
    // thousand degrees of turning drift it. Measured RMS 2.03°, max 4.90°
    // (3.75°, 6.88° from the 2.2° seed).
    println!("error at the seed {:.2}°", e[0]);
    assert!((e[0] + 0.12).abs() < 0.3, "{}", e[0]);
    assert!(rms < 2.3 && max < 5.5, "rms {rms}, max {max}");
}

#[test]
fn oracle_grade_compensation_reduces_the_forward_residual() {
    // ORACLE: the grade from the reference's vertical velocity, on the
    // default front end otherwise (mount aligned in motion).
    let res = |d: &Scored| {
        let p = moving_pairs(d, 2.0);
        (p.iter()
            .map(|(s, r)| (s.ax_mps2 - r.ax_mps2).powi(2))
            .sum::<f64>()
            / p.len() as f64)
            .sqrt()
    };
    let opts = FrontEndOptions {
        grade: GradeCompensation::OracleFromReference,
        ..FrontEndOptions::default()
    };
    let g = process_drive_oracle(&raw().robot_as_recorded(), &reference(), &opts).unwrap();
    assert!(g.notes.iter().any(|n| n.starts_with("ORACLE: grade")));
    assert_eq!(g.estimates_start_s, drive().data.estimates_start_s);
    let (plain, comp) = (res(drive()), res(&Scored::new(g, &opts)));
    // Measured 0.398 → 0.265 m/s² (the aligned mount; before issue 22 the
    // same bound held with the oracle-fitted mount).
    println!("a_x − reference RMS: {plain:.3} m/s² plain, {comp:.3} grade-compensated");
    assert!(comp < 0.75 * plain, "{comp} vs {plain}");
    // Without the reference the option is refused.
    assert!(matches!(
        process_drive(&raw().robot_as_recorded(), &opts),
        Err(ReplayError::Unavailable {
            option: "grade",
            ..
        })
    ));
}

#[test]
fn degrade_the_real_track() {
    // The RTK track made into a low-cost receiver *before* the front end
    // (issue 22): the robot's GNSS is replaced, the reference stays the RTK
    // track.
    let raw = raw();
    let p = DegradeParams::default();
    let log_start = raw.imu[0].t_s.max(raw.gnss[0].t_s);
    let a = degrade_records(&raw.gnss, &p, 11, log_start).unwrap();
    // Debug text: a degraded record has no velocity (NaN, unequal with ==).
    let text = |seed| {
        format!(
            "{:?}",
            degrade_records(&raw.gnss, &p, seed, log_start).unwrap()
        )
    };
    assert!(format!("{a:?}") == text(11), "same seed, same bits");
    assert!(format!("{a:?}") != text(12));
    // One fix per second over the whole RTK track (550, 549 s; before, the
    // front end's fixes of the common span were degraded).
    let rtk_span = raw.gnss[raw.gnss.len() - 1].t_s - raw.gnss[0].t_s;
    println!("{} degraded records over {rtk_span:.1} s", a.len());
    assert!(
        a.len().abs_diff(rtk_span.floor() as usize) <= 1,
        "{}",
        a.len()
    );
    // Error against the RTK record at the same time, in ENU at its start.
    let Position::Geodetic(origin) = raw.gnss[0].position else {
        panic!("the .pos is geodetic")
    };
    let plane = LocalTangentPlane::new(origin);
    let rtk = project(&raw.gnss, Some(&plane));
    let deg = project(&a, Some(&plane));
    let mut e = Vec::new();
    for f in &deg {
        let r = rtk
            .iter()
            .find(|r| r.t_s == f.t_s)
            .expect("degraded fixes keep RTK times");
        e.push(f.x_m - r.x_m);
        e.push(f.y_m - r.y_m);
    }
    let std = (e.iter().map(|x| x * x).sum::<f64>() / e.len() as f64).sqrt();
    println!("{} degraded fixes, error std {std:.3} m", a.len());
    // Measured 2.437 m on 1 100 draws (σ of the estimate ≈ 0.05 m).
    assert!((std - 2.5).abs() < 0.15, "{std}");
    assert!(a
        .iter()
        .all(|r| r.sigma_m == 2.5 && r.vel_enu_mps[0].is_nan()));
    // The front end on the degraded robot: it says where its GNSS comes
    // from, and the estimators fuse only those fixes.
    let robot = raw.robot_with_gnss(
        a,
        GnssSource::Degraded {
            recipe: "1 Hz, 2.5 m white".into(),
            seed: 11,
        },
    );
    let opts = FrontEndOptions::default();
    let outcome = process_drive(&robot, &opts);
    match &outcome {
        Ok(d) => println!(
            "degraded replay: alignment {:?}, start {:.2} s, {} fixes",
            d.report.alignment,
            d.estimates_start_s,
            d.gnss.len()
        ),
        Err(e) => println!("degraded replay: {e}"),
    }
    let d = outcome.unwrap();
    // 1 Hz, 2.5 m fixes still align the mount: measured −178.31° ± 14.73°
    // at 82.1 s, refined to 168.06° ± 7.35° and 171.73° ± 3.66°.
    let al = d.report.alignment.expect("the degraded GNSS aligns");
    let oracle = 174.38_f64.to_radians();
    let e0 = wrap_angle(al.mount_yaw_rad - oracle).to_degrees();
    let e_last = wrap_angle(al.yaw_at(f64::INFINITY) - oracle).to_degrees();
    println!("degraded: α off the oracle by {e0:.2}° at completion, {e_last:.2}° last refined");
    assert!(e0.abs() < 8.0, "{e0}");
    assert!(e_last.abs() < 3.5, "{e_last}");
    assert!(
        (d.estimates_start_s - 82.1).abs() < 1.0,
        "{}",
        d.estimates_start_s
    );
    assert!(d.notes[0].starts_with("GNSS: degraded"), "{}", d.notes[0]);
    assert!(matches!(
        d.gnss_source,
        GnssSource::Degraded { seed: 11, .. }
    ));
    assert!(d
        .gnss
        .iter()
        .all(|f| f.sigma_m == Some(2.5) && f.vel_enu_mps.is_none()));
    let s = Scored::new(d, &opts);
    let e: Vec<f64> = s
        .data
        .gnss
        .iter()
        .filter_map(|f| reference_at(&s.truth, f.t_s).map(|r| (f.x_m - r.x_m).hypot(f.y_m - r.y_m)))
        .collect();
    let rms = (e.iter().map(|x| x * x).sum::<f64>() / e.len() as f64).sqrt();
    println!(
        "fused fixes vs the reference: {} fixes, RMS {rms:.3} m",
        e.len()
    );
    // 2-D RMS of 2.5 m per axis: 2.5·√2 = 3.54 m; measured 3.47 m on 464.
    assert!((rms - 2.5 * 2f64.sqrt()).abs() < 0.2, "{rms}");
}

#[test]
fn max_duration_cuts_every_stream() {
    // The whole drive's alignment completes at 88.85 s (below). Cut at 88 s,
    // before that, the log cannot be aligned (measured best σ 15.10° from
    // 191 epochs, needs ≤ 15°)…
    let cut_at = |s: f64| FrontEndOptions {
        max_duration_s: Some(s),
        ..FrontEndOptions::default()
    };
    match load_drive(&data_dir(), &cut_at(88.0)) {
        Err(ReplayError::AlignmentFailed {
            epochs,
            best_sigma_deg,
            ..
        }) => {
            println!("88 s: refused, {epochs} epochs, best σ {best_sigma_deg:.2}°");
            assert_eq!(epochs, 191);
            assert!((best_sigma_deg - 15.10).abs() < 0.05, "{best_sigma_deg}");
        }
        other => panic!("{:?}", other.map(|(d, _)| d.report.alignment)),
    }
    // …and cut at 90 s it completes at 88.85 s, inside the cut, with the
    // same α as on the whole drive: nothing after 88.85 s was read
    // (causal). (With the 2 m/s speed gate it completed at 59.6 s, and the
    // cut was at 60 s.)
    let o = cut_at(90.0);
    let outcome = load_drive(&data_dir(), &o);
    match &outcome {
        Ok((d, _)) => println!("90 s: alignment {:?}", d.report.alignment),
        Err(e) => println!("90 s: {e}"),
    }
    let (d, r) = outcome.unwrap();
    let a = d.report.alignment.expect("aligned within 90 s");
    let full = drive().data.report.alignment.unwrap();
    assert_eq!(a.t_done_s, full.t_done_s);
    assert!((a.mount_yaw_rad - full.mount_yaw_rad).abs() < 1e-9);
    assert_eq!(d.estimates_start_s, drive().data.estimates_start_s);
    let truth = reference_truth(&r.unwrap(), &d, &o).unwrap();
    assert!((d.report.span_s - 90.0).abs() < 1e-9);
    assert!(d.imu.last().unwrap().t_s <= 90.0 + 1e-9);
    assert!(d.gnss.last().unwrap().t_s <= 90.0 + 1e-9);
    assert!(truth.last().unwrap().t_s <= 90.0 + 1e-9);
}

#[test]
fn receiver_velocity_sigma_and_the_3d_stream() {
    let Scored { data: d, truth } = drive();
    // The .pos carries vn, ve and sdn, sde on every epoch.
    assert!(d
        .gnss
        .iter()
        .all(|f| f.vel_enu_mps.is_some() && f.sigma_m.is_some()));
    // RTK velocity against the reference's (the same .pos): equal.
    let f = d.gnss[d.gnss.len() / 2];
    let r = reference_at(truth, f.t_s).unwrap();
    let v = f.vel_enu_mps.unwrap();
    assert!((v[0].hypot(v[1]) - r.u_mps.hypot(r.v_mps)).abs() < 1e-9);
    // imu3d: all six axes, not levelled, bias in: at rest its mean is the
    // raw specific force (|f| 9.933 m/s² before the scale) and levelling
    // it by the reported C gives the vertical. The rest 10–30 s is before
    // the estimators' start.
    let init = d.init;
    assert_eq!(init.used, InitUsed::Static);
    let rest: Vec<[f64; 3]> = d
        .imu_before_start
        .iter()
        .filter(|s| (10.0..=30.0).contains(&s.t_s))
        .map(|s| s.imu3d.expect("six axes").f_mps2)
        .collect();
    assert!(!rest.is_empty());
    assert!(d.imu.iter().all(|s| s.imu3d.is_some()));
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

/// The drive from 120 s on, its IMU decimated to 10 Hz (experiment (a) of
/// issue 10): a log that starts in motion.
fn cut_in_motion() -> RawDrive {
    let mut raw = raw().clone();
    let t_cut = drive().data.t0_s + 120.0;
    raw.imu.retain(|s| s.t_s >= t_cut);
    raw.imu = raw.imu.into_iter().step_by(10).collect();
    raw.gnss.retain(|p| p.t_s >= t_cut);
    raw
}

fn check_cut(d: &ReplayData) {
    for n in &d.notes {
        println!("{n}");
    }
    println!("init {:?}", d.init);
    assert_eq!(d.init.used, InitUsed::MovingGnss);
    assert!(
        (d.report.imu_rate_hz - 10.0).abs() < 0.5,
        "{}",
        d.report.imu_rate_hz
    );
    assert_eq!(d.report.imu_rate_hz, d.report.imu_native_rate_hz);
    assert!(d.imu.iter().all(|s| s.imu3d.is_some()));
    assert!(
        d.init.psi_rad.is_finite(),
        "moving: the course is the heading"
    );
}

#[test]
fn oracle_the_drive_cut_in_motion_at_10_hz() {
    // ORACLE mount yaw, with the default options otherwise.
    let cut = cut_in_motion();
    let d = process_drive_oracle(&cut.robot_as_recorded(), &reference(), &oracle_opts()).unwrap();
    check_cut(&d);
    // The mount yaw is the whole drive's (≈174°) within a few degrees: the
    // in-motion window lies on a ≈7 % climb (v_up 0.38 m/s at 5.6 m/s) in a right turn, so its
    // levelling (pitch −3.3° against −6.7° parked) carries the road's
    // attitude into the one constant rotation of the planar stream, and
    // that leaks into the yaw fit (measured 171.3° against 174.4°).
    let full = oracle_drive().data.report.mount_yaw_rad;
    println!(
        "oracle mount yaw: cut {:.2}°, full drive {:.2}°",
        d.report.mount_yaw_rad.to_degrees(),
        full.to_degrees()
    );
    assert!(wrap_angle(d.report.mount_yaw_rad - full).abs().to_degrees() < 5.0);
}

#[test]
fn the_drive_cut_in_motion_at_10_hz() {
    // The default options (no flag): levelling in motion and the mount yaw
    // aligned from the GNSS alone, iterated together.
    let cut = cut_in_motion();
    let d = process_drive(&cut.robot_as_recorded(), &FrontEndOptions::default()).unwrap();
    check_cut(&d);
    let a = d.report.alignment.expect("aligned in motion");
    let full = oracle_drive().data.report.mount_yaw_rad;
    let e = wrap_angle(a.mount_yaw_rad - full).to_degrees();
    println!(
        "aligned mount yaw of the cut {:.2}° ± {:.2}° by {:.2} s, vs the oracle's full-drive {:.2}°: {e:.2}°; start {:.2} s",
        a.mount_yaw_rad.to_degrees(),
        a.mount_yaw_sigma_rad.to_degrees(),
        a.t_done_s,
        full.to_degrees(),
        d.estimates_start_s
    );
    // Measured 175.54° ± 14.71° by 56.96 s (140 epochs), 1.16° off the
    // oracle's full-drive 174.38° (the oracle fit on the cut: 171.31°,
    // above). With the 2 s initialisation window before: −178.53° ± 14.90°
    // by 22.66 s, 7.09° off; the 10 s window levels differently (roll
    // 0.95°, pitch −7.05°) and the alignment reads only after it.
    assert!(e.abs() < 1.5, "{e}");
    assert!((a.t_done_s - 56.96).abs() < 0.5, "{}", a.t_done_s);
    assert_eq!(d.estimates_start_s, a.t_done_s);
}
