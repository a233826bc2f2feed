//! A synthetic drive written in the documented CSV format and loaded back:
//! every front-end step against known answers.

use std::fmt::Write as _;
use std::fs;
use std::path::Path;

use approx::assert_abs_diff_eq;
use vdbench_replay::geodesy::{
    geodetic_from_ecef, normal_gravity_mps2, Geodetic, LocalTangentPlane,
};
use vdbench_replay::{
    detect_format, load_drive, process_drive_oracle, read_drive, reference_at_imu_times,
    reference_truth, AlignParams, FrontEndOptions, HeadingSource, ImuRate, MountYaw, ReplayData,
    ReplayError,
};
use vdbench_types::TruthSample;

pub(crate) const T_GNSS0: f64 = 100.0;
pub(crate) const T_IMU0: f64 = 100.5;
pub(crate) const T_END: f64 = 160.0;
pub(crate) const ROLL: f64 = 0.035; // 2.0°
pub(crate) const PITCH: f64 = -0.087; // −5.0°
pub(crate) const SCALE: f64 = 1.01;
pub(crate) const BIAS: [f64; 3] = [0.001, -0.002, 0.003];
const R_CIRCLE: f64 = 0.1;

/// Speed, acceleration, heading and yaw rate of the scripted motion at absolute t:
/// at rest until 110 s facing east, 1 m/s² straight east until 115 s (5 m/s),
/// then a left circle at 0.1 rad/s.
pub(crate) fn motion(t: f64) -> (f64, f64, f64, f64) {
    if t < 110.0 {
        (0.0, 0.0, 0.0, 0.0)
    } else if t < 115.0 {
        (t - 110.0, 1.0, 0.0, 0.0)
    } else {
        (5.0, 0.0, R_CIRCLE * (t - 115.0), R_CIRCLE)
    }
}

/// sensor = M · level with M = (R_y(pitch) R_x(roll))ᵀ.
pub(crate) fn tilt(v: [f64; 3]) -> [f64; 3] {
    let (sr, cr) = ROLL.sin_cos();
    let (sp, cp) = PITCH.sin_cos();
    // C = R_y(p) R_x(r); rows of C are columns of M.
    let c = [
        [cp, sp * sr, sp * cr],
        [0.0, cr, -sr],
        [-sp, cp * sr, cp * cr],
    ];
    [0, 1, 2].map(|j| c[0][j] * v[0] + c[1][j] * v[1] + c[2][j] * v[2])
}

pub(crate) struct Drive {
    pub(crate) dir: tempfile::TempDir,
    truth_xy: Vec<(f64, f64, f64)>,
}

/// Writes the drive with the IMU yawed by `mount_yaw_rad` on the vehicle
/// (sensor horizontal = R(−α) · body) before the tilt.
pub(crate) fn write_drive(mount_yaw_rad: f64) -> Drive {
    let origin = Geodetic::from_degrees(40.0, -105.0, 1600.0);
    let plane = LocalTangentPlane::new(origin);
    let g = normal_gravity_mps2(origin.lat_rad, origin.height_m);
    // Integrate the path at 1 ms (midpoint) and record it every 10 ms.
    let mut xy = (0.0_f64, 0.0_f64);
    let mut truth_xy = Vec::new();
    let dt = 0.001;
    let n = ((T_END + 1.0 - T_GNSS0) / dt).round() as usize;
    for k in 0..=n {
        let t = T_GNSS0 + k as f64 * dt;
        if k % 10 == 0 {
            truth_xy.push((t, xy.0, xy.1));
        }
        let (v, _, psi, _) = motion(t + dt / 2.0);
        xy.0 += v * psi.cos() * dt;
        xy.1 += v * psi.sin() * dt;
    }
    let at = |t: f64| {
        let i = ((t - T_GNSS0) / 0.01).round() as usize;
        truth_xy[i]
    };
    let geo = |x: f64, y: f64| geodetic_from_ecef(plane.ecef_from_enu([x, y, 0.0]));
    let mut gnss = String::from("t_s,lat_deg,lon_deg,height_m,sigma_m,fix_quality\n");
    let mut refe =
        String::from("# the scripted motion\nt_s,ve_mps,vn_mps,vu_mps,lat_deg,lon_deg,height_m\n");
    for k in 0..=((T_END - T_GNSS0) * 4.0) as usize {
        let t = T_GNSS0 + k as f64 * 0.25;
        let (_, x, y) = at(t);
        let p = geo(x, y);
        let (v, _, psi, _) = motion(t);
        writeln!(
            gnss,
            "{t},{:.12},{:.12},{:.6},0.01,1",
            p.lat_rad.to_degrees(),
            p.lon_rad.to_degrees(),
            p.height_m
        )
        .unwrap();
        writeln!(
            refe,
            "{t},{},{},0,{:.12},{:.12},{:.6}",
            v * psi.cos(),
            v * psi.sin(),
            p.lat_rad.to_degrees(),
            p.lon_rad.to_degrees(),
            p.height_m
        )
        .unwrap();
    }
    let mut imu = String::from("t_s,ax_mps2,ay_mps2,az_mps2,gx_radps,gy_radps,gz_radps,psi_rad\n");
    for k in 0..=((T_END + 1.0 - T_IMU0) * 100.0) as usize {
        let t = T_IMU0 + k as f64 * 0.01;
        let (v, a, psi, r) = motion(t);
        let h = vdbench_types::body_from_map(mount_yaw_rad, [a, v * r]);
        let f = tilt([h[0], h[1], g]).map(|c| c * SCALE);
        let w = tilt([0.0, 0.0, r]);
        writeln!(
            imu,
            "{t},{},{},{},{},{},{},{}",
            f[0],
            f[1],
            f[2],
            w[0] + BIAS[0],
            w[1] + BIAS[1],
            w[2] + BIAS[2],
            vdbench_types::wrap_angle(psi)
        )
        .unwrap();
    }
    let dir = tempfile::tempdir().unwrap();
    fs::write(dir.path().join("gnss.csv"), gnss).unwrap();
    fs::write(dir.path().join("reference.csv"), refe).unwrap();
    fs::write(dir.path().join("imu.csv"), imu).unwrap();
    Drive { dir, truth_xy }
}

/// The front end on the drive (no reference read) and the reference as the
/// scorer sees it.
pub(crate) fn load_scored(path: &Path, opts: &FrontEndOptions) -> (ReplayData, Vec<TruthSample>) {
    let (data, reference) = load_drive(path, opts).unwrap();
    let truth = reference_truth(&reference.expect("reference.csv"), &data, opts).unwrap();
    (data, truth)
}

/// [`process_drive_oracle`] on the drive: options named *oracle* allowed.
pub(crate) fn load_oracle(path: &Path, opts: &FrontEndOptions) -> ReplayData {
    let raw = read_drive(&detect_format(path).unwrap(), opts.imu_time_base).unwrap();
    let reference = raw.reference_track().expect("reference.csv");
    process_drive_oracle(&raw.robot_as_recorded(), &reference, opts).unwrap()
}

fn fixed_opts(heading: HeadingSource) -> FrontEndOptions {
    FrontEndOptions {
        heading,
        // Exact checks: the mount yaw is known (0) and stated; the alignment
        // only seeds the heading (aligned α tested separately below).
        mount_yaw: MountYaw::Fixed(AlignParams::default()),
        ..FrontEndOptions::default()
    }
}

fn load(path: &Path, heading: HeadingSource) -> (ReplayData, Vec<TruthSample>) {
    load_scored(path, &fixed_opts(heading))
}

/// Every sample of the front end's stream: before the estimators' start,
/// then theirs.
fn whole_stream(d: &ReplayData) -> Vec<vdbench_types::ImuSample> {
    d.imu_before_start.iter().chain(&d.imu).copied().collect()
}

#[test]
fn synthetic_drive_end_to_end() {
    let d = write_drive(0.0);
    // 2.9 m/s: the course-difference speed at 113.0 s is 3.0 up to rounding.
    let (data, reference) = load(
        d.dir.path(),
        HeadingSource::GyroSeededFromGnssCourse { min_speed_mps: 2.9 },
    );
    for n in &data.notes {
        println!("{n}");
    }
    println!(
        "estimators start at {:.3} s, alignment {:?}",
        data.estimates_start_s, data.report.alignment
    );
    assert!(
        data.notes[0].starts_with("GNSS: as recorded"),
        "{}",
        data.notes[0]
    );
    // Common start: the IMU starts later than the GNSS.
    assert_abs_diff_eq!(data.t0_s, T_IMU0, epsilon = 1e-12);
    assert_abs_diff_eq!(data.report.span_s, T_END - T_IMU0, epsilon = 1e-9);
    // Levelling, bias and scale recovered exactly (noise-free static start).
    let lev = data.report.levelling.expect("levelled");
    assert_abs_diff_eq!(lev.roll_rad, ROLL, epsilon = 1e-9);
    assert_abs_diff_eq!(lev.pitch_rad, PITCH, epsilon = 1e-9);
    assert_abs_diff_eq!(data.report.accel_scale, 1.0 / SCALE, epsilon = 1e-9);
    for (got, want) in data.report.gyro_bias_radps.iter().zip(BIAS) {
        assert_abs_diff_eq!(*got, want, epsilon = 1e-12);
    }
    // 100 Hz → 20 Hz on the k/20 grid from t0 (the whole front-end stream;
    // the estimators get it from their start on).
    assert_abs_diff_eq!(data.report.imu_native_rate_hz, 100.0, epsilon = 1e-6);
    assert_eq!(data.report.imu_rate_hz, 20.0);
    let all = whole_stream(&data);
    for (k, s) in all.iter().enumerate() {
        assert_abs_diff_eq!(s.t_s, k as f64 / 20.0, epsilon = 1e-9);
    }
    assert_eq!(all.len(), ((T_END - T_IMU0) * 20.0) as usize + 1);
    assert!(data
        .imu_before_start
        .iter()
        .all(|s| s.t_s < data.estimates_start_s));
    assert!(data.imu[0].t_s >= data.estimates_start_s);
    assert!(data.imu[0].t_s < data.estimates_start_s + 0.05);
    // Levelled body readings in each phase (bins fully inside a phase).
    for s in &all {
        let t = s.t_s + T_IMU0;
        let (_, a, _, r) = motion(t);
        let inside = |a: f64, b: f64| t > a + 0.03 && t < b - 0.03;
        if inside(T_IMU0, 110.0) || inside(110.0, 115.0) {
            assert_abs_diff_eq!(s.ax_mps2, a, epsilon = 1e-9);
            assert_abs_diff_eq!(s.ay_mps2, 0.0, epsilon = 1e-9);
            assert_abs_diff_eq!(s.r_radps, 0.0, epsilon = 1e-12);
        }
        if inside(115.0, T_END) {
            assert_abs_diff_eq!(s.ax_mps2, 0.0, epsilon = 1e-9);
            assert_abs_diff_eq!(s.ay_mps2, 5.0 * r, epsilon = 1e-9);
            assert_abs_diff_eq!(s.r_radps, R_CIRCLE, epsilon = 1e-12);
        }
    }
    // Heading: the gyro, seeded by the in-motion alignment (the mount is
    // stated, so the alignment only finds the heading from the GNSS course
    // of its epochs) when it completes: NaN before, the estimators start
    // there. (Before issue 22 the seed was the first fix ≥ 2.9 m/s, 113.0 s.)
    assert_eq!(
        data.report.heading_used,
        HeadingSource::GyroSeededFromGnssCourse { min_speed_mps: 2.9 }
    );
    let a = data
        .report
        .alignment
        .expect("the drive moves enough to align");
    assert_eq!(data.report.mount_yaw_rad, 0.0, "fixed: no yaw fitted");
    assert_eq!(data.report.heading_seed_t_s, a.t_done_s);
    assert_eq!(data.estimates_start_s, a.t_done_s);
    // Measured: complete at 119.75 s, 10 epochs (the minimum) from 111.5 s,
    // the first fix the alignment may read: the speed gate is now 3σ of
    // the window's speed (floor 0.5 m/s) for fixes with a σ, so the 1.5 m/s
    // epoch there enters (with the 2 m/s gate before: 120.25 s from 112 s).
    assert_abs_diff_eq!(
        data.report.heading_seed_t_s + T_IMU0,
        119.75,
        epsilon = 1e-9
    );
    assert_eq!(a.epochs, 10);
    assert!(data.imu_before_start.iter().all(|s| s.psi_rad.is_nan()));
    // The seed is the alignment's course average, v²-weighted over its
    // epochs, each course a line fit over ±3 s of fixes (likely biased
    // where a window spans the turn into the circle at 115 s), its older
    // epochs forgotten. Measured: 0.66° off on this noise-free drive (0.93°
    // with the epochs from 112 s, before the speed gate from the fixes' σ;
    // before issue 22 the seed, the course at 113.0 s, was exact to 1e-3
    // rad); the gyro then carries that offset unchanged.
    let e: Vec<f64> = data
        .imu
        .iter()
        .map(|s| vdbench_types::wrap_angle(s.psi_rad - motion(s.t_s + T_IMU0).2))
        .collect();
    println!("heading error at the seed {:.4}°", e[0].to_degrees());
    assert_abs_diff_eq!(e[0].to_degrees(), 0.59, epsilon = 0.02);
    let (last, rest) = e.split_last().unwrap();
    for x in rest {
        assert_abs_diff_eq!(*x, e[0], epsilon = 1e-9);
    }
    // The last bin, cut by the span's end, averages one native sample
    // less: 0.01 s · 0.1 rad/s = 1 mrad.
    assert_abs_diff_eq!(*last, e[0] - 1e-3, epsilon = 1e-6);
    // Reference: positions from lat/lon back to ENU at the first fix (mm),
    // u = speed, v = 0, r from heading differences.
    assert_eq!(reference.len(), 239);
    for s in &reference {
        let t = s.t_s + T_IMU0;
        let (_, x, y) = d.truth_xy[((t - T_GNSS0) / 0.01).round() as usize];
        assert_abs_diff_eq!(s.x_m, x, epsilon = 1e-3);
        assert_abs_diff_eq!(s.y_m, y, epsilon = 1e-3);
        let (v, _, psi, r) = motion(t);
        assert_abs_diff_eq!(s.u_mps, v, epsilon = 1e-9);
        assert_abs_diff_eq!(s.v_mps, 0.0, epsilon = 1e-9);
        if t > 115.3 && t < T_END - 0.3 {
            assert_abs_diff_eq!(s.psi_rad, vdbench_types::wrap_angle(psi), epsilon = 1e-9);
            assert_abs_diff_eq!(s.r_radps, r, epsilon = 1e-9);
        }
        if t < 110.0 {
            // Held before motion at the first moving heading (east).
            assert_abs_diff_eq!(s.psi_rad, 0.0, epsilon = 1e-12);
        }
    }
    // The fused GNSS: the 4 Hz fixes from the estimators' start on, at the
    // same (relative) times as the reference samples.
    let after: Vec<&TruthSample> = reference
        .iter()
        .filter(|r| r.t_s >= data.estimates_start_s)
        .collect();
    assert_eq!(data.gnss.len(), after.len());
    assert_eq!(data.report.gnss_fixes, data.gnss.len());
    for (f, r) in data.gnss.iter().zip(&after) {
        assert_abs_diff_eq!(f.t_s, r.t_s, epsilon = 1e-9);
        assert_abs_diff_eq!(f.x_m, r.x_m, epsilon = 1e-6);
    }
    assert!(data.gnss[0].t_s >= data.estimates_start_s);
    assert!(data.gnss[0].t_s < data.estimates_start_s + 0.25);
    assert_eq!(
        reference_at_imu_times(&reference, &data.imu).len(),
        data.imu.len()
    );
    assert!(
        data.notes
            .iter()
            .any(|n| n.contains("levelled: roll 2.005°")),
        "{:?}",
        data.notes
    );
}

#[test]
fn heading_sources_and_duration_cut() {
    let d = write_drive(0.0);
    let (ahrs, _) = load(d.dir.path(), HeadingSource::Ahrs);
    assert_eq!(ahrs.report.heading_used, HeadingSource::Ahrs);
    let oracle = |heading| load_oracle(d.dir.path(), &fixed_opts(heading));
    let refh = oracle(HeadingSource::OracleReference {
        noise_sigma_rad: 0.0,
        seed: 1,
    });
    // Without the reference, the oracle heading is refused, naming the option.
    let raw = read_drive(&detect_format(d.dir.path()).unwrap(), Default::default()).unwrap();
    let err = vdbench_replay::process_drive(
        &raw.robot_as_recorded(),
        &fixed_opts(HeadingSource::OracleReference {
            noise_sigma_rad: 0.0,
            seed: 1,
        }),
    )
    .unwrap_err();
    assert!(
        matches!(
            err,
            ReplayError::Unavailable {
                option: "heading",
                ..
            }
        ),
        "{err}"
    );
    assert!(refh.notes.iter().any(|n| n.contains("ORACLE")));
    let (none, _) = load(d.dir.path(), HeadingSource::None);
    assert!(none.imu.iter().all(|s| s.psi_rad.is_nan()));
    // The heading source does not move the estimators' start.
    assert_eq!(ahrs.imu.len(), refh.imu.len());
    assert_eq!(ahrs.estimates_start_s, refh.estimates_start_s);
    for (a, r) in ahrs.imu.iter().zip(&refh.imu) {
        let (_, _, psi, _) = motion(a.t_s + T_IMU0);
        assert_abs_diff_eq!(
            vdbench_types::wrap_angle(a.psi_rad - psi),
            0.0,
            epsilon = 1e-3
        );
        assert_abs_diff_eq!(
            vdbench_types::wrap_angle(r.psi_rad - psi),
            0.0,
            epsilon = 2e-3
        );
    }
    // Noisy reference heading: deterministic per seed, std ≈ σ.
    let noisy = |seed| {
        oracle(HeadingSource::OracleReference {
            noise_sigma_rad: 0.1,
            seed,
        })
    };
    let (n1, n2, n3) = (noisy(5), noisy(5), noisy(6));
    assert_eq!(n1.imu, n2.imu);
    assert_ne!(n1.imu, n3.imu);
    let e: Vec<f64> = n1
        .imu
        .iter()
        .zip(&refh.imu)
        .map(|(a, b)| vdbench_types::wrap_angle(a.psi_rad - b.psi_rad))
        .collect();
    let std = (e.iter().map(|x| x * x).sum::<f64>() / e.len() as f64).sqrt();
    assert!((std - 0.1).abs() < 0.01, "{std}");
    // Native rate and a duration cut. The first 20 s (to 120.5 s) hold
    // only the straight acceleration after the initialisation: a constant
    // acceleration has no excitation about its mean, so the default
    // alignment does not even fit the yaw (best σ infinite) and refuses
    // (measured 13 epochs, from 111.5 s with the speed gate from the fixes'
    // σ; before it, 11 epochs, best σ 32.9°); with the mount stated it runs.
    let opts = FrontEndOptions {
        imu_rate: ImuRate::Native,
        max_duration_s: Some(20.0),
        ..FrontEndOptions::default()
    };
    match load_drive(d.dir.path(), &opts) {
        Err(ReplayError::AlignmentFailed {
            epochs,
            best_sigma_deg,
            ..
        }) => {
            assert_eq!(epochs, 13);
            assert!(best_sigma_deg.is_infinite(), "{best_sigma_deg}");
        }
        other => panic!("{:?}", other.map(|(d, _)| d.report.alignment)),
    }
    let opts = FrontEndOptions {
        mount_yaw: MountYaw::Fixed(AlignParams::default()),
        ..opts
    };
    let (cut, reference) = load_scored(d.dir.path(), &opts);
    assert_abs_diff_eq!(cut.report.span_s, 20.0, epsilon = 1e-9);
    assert_eq!(whole_stream(&cut).len(), 2001);
    assert!(cut.imu.last().unwrap().t_s <= 20.0 + 1e-9);
    assert!(cut.gnss.last().unwrap().t_s <= 20.0 + 1e-9);
    assert!(reference.last().unwrap().t_s <= 20.0 + 1e-9);
}

#[test]
fn oracle_mount_yaw_is_fitted_from_the_reference() {
    // ORACLE (the default before issue 22): mounted 150° round (like the real
    // drive's ≈174°), the fit to the reference over the whole log recovers it
    // to within the error of the reference's 4 Hz central-difference
    // accelerations.
    for yaw_deg in [0.0_f64, 150.0] {
        let d = write_drive(yaw_deg.to_radians());
        let o = FrontEndOptions {
            mount_yaw: MountYaw::OracleFitToReference { min_speed_mps: 2.0 },
            ..FrontEndOptions::default()
        };
        let data = load_oracle(d.dir.path(), &o);
        let got = data.report.mount_yaw_rad.to_degrees();
        println!("mount yaw {yaw_deg}° → fitted to the reference {got:.4}°");
        assert!(
            vdbench_types::wrap_angle((got - yaw_deg).to_radians()).abs() < 0.05_f64.to_radians()
        );
        assert!(data
            .notes
            .iter()
            .any(|n| n.starts_with("ORACLE: mount yaw")));
        for s in &data.imu {
            let t = s.t_s + T_IMU0;
            if t > 115.1 && t < T_END - 0.1 {
                assert_abs_diff_eq!(s.ay_mps2, 5.0 * R_CIRCLE, epsilon = 1e-3);
                assert_abs_diff_eq!(s.ax_mps2, 0.0, epsilon = 1e-3);
            }
        }
        // The oracle option is refused without the reference.
        let raw = read_drive(&detect_format(d.dir.path()).unwrap(), o.imu_time_base).unwrap();
        assert!(matches!(
            vdbench_replay::process_drive(&raw.robot_as_recorded(), &o),
            Err(ReplayError::Unavailable {
                option: "mount_yaw",
                ..
            })
        ));
    }
}

#[test]
fn mount_yaw_is_aligned_in_motion_without_the_reference() {
    // The default: the in-motion coarse alignment from the GNSS alone finds
    // the same mounts, causally (the estimators start when it is complete).
    for yaw_deg in [0.0_f64, 150.0] {
        let d = write_drive(yaw_deg.to_radians());
        let (data, _) = load_scored(d.dir.path(), &FrontEndOptions::default());
        let a = data.report.alignment.expect("aligned");
        let got = a.mount_yaw_rad.to_degrees();
        let err = vdbench_types::wrap_angle((got - yaw_deg).to_radians()).to_degrees();
        println!(
            "mount yaw {yaw_deg}° → aligned {got:.4}° ± {:.4}° by {:.2} s ({} epochs), refined {:?}; start {:.2} s",
            a.mount_yaw_sigma_rad.to_degrees(),
            a.t_done_s,
            a.epochs,
            &a.refined[..a.refined_len],
            data.estimates_start_s
        );
        assert_eq!(data.report.mount_yaw_rad, a.mount_yaw_rad);
        assert_eq!(data.estimates_start_s, a.t_done_s);
        // Measured: 7.63° off at completion (σ 14.67°, 24.25 s, 30 epochs:
        // a coarse alignment, to decide the quadrant), refined causally
        // twice while the drive still speeds up and turns, to 1.59° (σ
        // 7.28°) at 30.5 s and 0.55° (σ 3.64°) at 55.0 s; the steady circle
        // after 115 s adds no excitation about the mean, so no third.
        assert!(
            err.abs() < 8.0 && err.abs() < a.mount_yaw_sigma_rad.to_degrees(),
            "{err}"
        );
        assert_abs_diff_eq!(a.t_done_s, 24.25, epsilon = 1e-9);
        assert_eq!(a.refined_len, 2);
        let last = a.refined[a.refined_len - 1];
        let err_last = vdbench_types::wrap_angle(last.1 - yaw_deg.to_radians()).to_degrees();
        assert!(
            (err_last.abs() - 0.55).abs() < 0.05 && err_last.abs() < last.2.to_degrees(),
            "{err_last}"
        );
        // On the circle the stream is turned by the α in force at each time
        // (completion, then each refinement): a_x is off by |a|·sin δα of
        // that α (0.5 m/s² · sin 7.63° = 0.066, · sin 1.59° = 0.014, · sin
        // 0.55° = 0.0048 m/s²).
        let mut max: Vec<(f64, f64)> = Vec::new();
        for s in &data.imu {
            let t = s.t_s + T_IMU0;
            if t > 115.1 && t < T_END - 0.1 {
                let alpha = a.yaw_at(s.t_s);
                let e = vdbench_types::wrap_angle(alpha - yaw_deg.to_radians());
                match max.iter_mut().find(|m| m.0 == e) {
                    Some(m) => m.1 = m.1.max(s.ax_mps2.abs()),
                    None => max.push((e, s.ax_mps2.abs())),
                }
            }
        }
        println!("per α in force: (error [rad], max |a_x| [m/s²]) {max:?}");
        assert_eq!(max.len(), 3, "{max:?}");
        for (e, m) in &max {
            let want = 0.5 * e.sin().abs();
            assert!((m - want).abs() < 0.15 * want, "{max:?}");
        }
    }
}

#[test]
fn imu3d_gnss_velocity_and_the_initialisation() {
    // The IMU's vehicle axes, not levelled: with a fixed mount yaw of 0 the
    // 3D reading is the logged one (tilt, scale and gyro bias all still in),
    // block-averaged like the planar stream; levelling it by the reported
    // C, scaling and de-biasing gives the planar stream back.
    let d = write_drive(0.0);
    let (data, _) = load(d.dir.path(), HeadingSource::None);
    let g = normal_gravity_mps2(40f64.to_radians(), 1600.0);
    let lev = data.report.levelling.expect("levelled");
    for s in &whole_stream(&data) {
        let t = s.t_s + T_IMU0;
        let m = s.imu3d.expect("all six axes logged");
        let (v, a, _, r) = motion(t);
        let inside = |a: f64, b: f64| t > a + 0.03 && t < b - 0.03;
        if inside(T_IMU0, 110.0) || inside(115.0, T_END) {
            let f = tilt([a, v * r, g]).map(|c| c * SCALE);
            let w = tilt([0.0, 0.0, r]);
            for i in 0..3 {
                assert_abs_diff_eq!(m.f_mps2[i], f[i], epsilon = 1e-6);
                assert_abs_diff_eq!(m.w_radps[i], w[i] + BIAS[i], epsilon = 1e-12);
            }
        }
        let l = lev.apply(m.f_mps2);
        assert_abs_diff_eq!(l[0] * data.report.accel_scale, s.ax_mps2, epsilon = 1e-9);
        assert_abs_diff_eq!(l[1] * data.report.accel_scale, s.ay_mps2, epsilon = 1e-9);
    }
    // gnss.csv has σ but no velocity.
    assert!(!data.gnss.is_empty());
    assert!(data.gnss.iter().all(|f| f.sigma_m == Some(0.01)));
    assert!(data.gnss.iter().all(|f| f.vel_enu_mps.is_none()));
    // The initialisation: static, the window's tilt, the bias in imu3d axes.
    let init = data.init;
    assert_eq!(init.used, vdbench_replay::InitUsed::Static);
    assert_abs_diff_eq!(init.roll_rad, ROLL, epsilon = 1e-9);
    assert_abs_diff_eq!(init.pitch_rad, PITCH, epsilon = 1e-9);
    for (got, want) in init.gyro_bias_radps.iter().zip(BIAS) {
        assert_abs_diff_eq!(*got, want, epsilon = 1e-12);
    }
    assert!(init.psi_rad.is_nan(), "standing: no course");
    assert_abs_diff_eq!(
        init.vel_enu_mps[0].hypot(init.vel_enu_mps[1]),
        0.0,
        epsilon = 1e-6
    );
}
