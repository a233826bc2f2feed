//! Hand-made streams with known answers for `es-ins`.

use super::*;
use crate::driver::{run_streams, still_imu};
use vdbench_types::Imu3d;

const G: f64 = 9.806_65;

fn noise() -> SensorNoise {
    SensorNoise {
        gnss_sigma_m: 1.0,
        gnss_rate_hz: 1.0,
        heading_sigma_rad: 5f64.to_radians(),
        gyro_sigma_radps: 0.01,
        accel_sigma_mps2: 0.05,
        imu_rate_hz: 20.0,
    }
}

/// A 3D sample of a vehicle standing still with body → level rotation
/// `tilt` (so the accelerometer reads tiltᵀ (0, 0, g)); the levelled planar
/// channels are what a perfect front end gives: (0, 0) and r = 0.
fn still_3d(t_s: f64, tilt: &UnitQuaternion<f64>, gyro_bias: [f64; 3]) -> ImuSample {
    let f = tilt.inverse() * Vector3::new(0.0, 0.0, G);
    ImuSample {
        t_s,
        psi_rad: 0.5,
        r_radps: 0.0,
        ax_mps2: 0.0,
        ay_mps2: 0.0,
        imu3d: Some(Imu3d {
            f_mps2: f.into(),
            w_radps: gyro_bias,
        }),
    }
}

fn fixes(n: usize, at: impl Fn(f64) -> (f64, f64)) -> Vec<GnssFix> {
    (0..n)
        .map(|k| {
            let (x, y) = at(k as f64);
            GnssFix::position(k as f64, x, y)
        })
        .collect()
}

fn run(est: &mut EsIns, gnss: &[GnssFix], imu: &[ImuSample]) -> Vec<Estimate> {
    let mut out = Vec::new();
    run_streams(est, gnss, imu, &mut |e| out.push(*e)).expect("ordered streams");
    out
}

#[test]
fn tilted_mount_at_rest_initialises_level_and_stays_put() {
    // Mount rolled 3°, pitched −7° (the shared drive's is 1.8°, −6.7°).
    let tilt = UnitQuaternion::from_euler_angles(3f64.to_radians(), -7f64.to_radians(), 0.0);
    let imu: Vec<ImuSample> = (0..=400)
        .map(|k| still_3d(k as f64 * 0.05, &tilt, [0.0; 3]))
        .collect();
    let gnss = fixes(21, |_| (10.0, -5.0));
    let mut est = EsIns::new(EsInsParams::default(), noise()).expect("valid parameters");
    let out = run(&mut est, &gnss, &imu);
    // No receiver velocity on a 3D stream: the start waits for a line
    // through three fixes (1 Hz: the third at 2 s, IMU sample 40).
    assert_eq!(out.len(), imu.len() - 40);
    assert_eq!(out[0].t_s, 2.0);
    assert_eq!((out[0].u_mps, out[0].v_mps), (0.0, 0.0));
    let (roll, pitch) = est.roll_pitch_rad().unwrap();
    // Body → map is R_z(ψ) · tilt: the filter's roll and pitch are the mount's.
    assert!((roll - 3f64.to_radians()).abs() < 1e-3, "roll {roll}");
    assert!((pitch + 7f64.to_radians()).abs() < 1e-3, "pitch {pitch}");
    let last = out.last().unwrap();
    assert!((last.x_m - 10.0).abs() < 0.05 && (last.y_m + 5.0).abs() < 0.05);
    assert!(last.u_mps.abs() < 0.02 && last.v_mps.abs() < 0.02);
    assert!(
        (last.psi_rad - 0.5).abs() < 1e-6,
        "ψ initialised from the sample"
    );
}

#[test]
fn planar_stream_runs_level_and_tracks_a_constant_velocity() {
    // 2 m/s east, ψ = 0, no forces: the AHRS heading is exact, fixes exact.
    let imu: Vec<ImuSample> = (0..=600).map(|k| still_imu(k as f64 * 0.05)).collect();
    let gnss = fixes(31, |t| (2.0 * t, 0.0));
    let mut est = EsIns::new(EsInsParams::default(), noise()).expect("valid parameters");
    let out = run(&mut est, &gnss, &imu);
    let last = out.last().unwrap();
    assert!((last.u_mps - 2.0).abs() < 0.05, "u {}", last.u_mps);
    assert!((last.x_m - 60.0).abs() < 0.2, "x {}", last.x_m);
    assert_eq!(est.roll_pitch_rad().unwrap(), (0.0, 0.0));
}

#[test]
fn an_outlier_is_gated_and_a_sustained_jump_resets() {
    let imu: Vec<ImuSample> = (0..=1200).map(|k| still_imu(k as f64 * 0.05)).collect();
    // Standing at the origin; a 30 m outlier at 20 s; from 40 s on the
    // fixes (truly) say 100 m east.
    let gnss = fixes(61, |t| {
        if t == 20.0 {
            (30.0, 0.0)
        } else if t >= 40.0 {
            (100.0, 0.0)
        } else {
            (0.0, 0.0)
        }
    });
    let mut est = EsIns::new(EsInsParams::default(), noise()).expect("valid parameters");
    let out = run(&mut est, &gnss, &imu);
    let at = |t: f64| out.iter().find(|e| (e.t_s - t).abs() < 1e-9).unwrap();
    assert!(
        at(20.5).x_m.abs() < 0.5,
        "outlier moved x to {}",
        at(20.5).x_m
    );
    assert_eq!(est.position_resets(), 1);
    assert!((at(60.0).x_m - 100.0).abs() < 1.0, "x {}", at(60.0).x_m);
    // Rejected: the outlier and the fixes until the reset (40..=45 s).
    assert!(est.rejected_fixes() >= 4, "{}", est.rejected_fixes());
}

#[test]
fn zero_velocity_updates_learn_the_gyro_bias_at_a_stop() {
    let tilt = UnitQuaternion::identity();
    let bias = [0.002, -0.003, 0.004];
    let mut s: Vec<ImuSample> = (0..=600)
        .map(|k| still_3d(k as f64 * 0.05, &tilt, bias))
        .collect();
    // The front end removed nothing (r = 0 while the gyro reads the bias).
    for x in &mut s {
        x.r_radps = 0.0;
    }
    let gnss = fixes(31, |_| (0.0, 0.0));
    let params = EsInsParams::default().wheeled();
    let mut est = EsIns::new(params, noise()).expect("valid parameters");
    let out = run(&mut est, &gnss, &s);
    let (_, bg) = est.biases().unwrap();
    for i in 0..3 {
        assert!(
            (bg[i] - bias[i]).abs() < 5e-4,
            "b_g[{i}] {} vs {}",
            bg[i],
            bias[i]
        );
    }
    let last = out.last().unwrap();
    assert!(
        last.vel_cov[0][0].sqrt() < 0.05,
        "σ_u {}",
        last.vel_cov[0][0].sqrt()
    );
}

#[test]
fn nhc_removes_sideways_velocity_a_fix_cannot_see() {
    // Driving east at 5 m/s with the heading known; velocity starts wrong
    // sideways (1 m/s north) and the fixes are far apart in noise.
    let imu: Vec<ImuSample> = (0..=100)
        .map(|k| ImuSample {
            t_s: k as f64 * 0.05,
            psi_rad: 0.0,
            r_radps: 0.0,
            ax_mps2: 0.0,
            ay_mps2: 0.0,
            imu3d: Some(Imu3d {
                f_mps2: [0.0, 0.0, G],
                w_radps: [0.0; 3],
            }),
        })
        .collect();
    let gnss = vec![GnssFix {
        vel_enu_mps: Some([5.0, 1.0]),
        ..GnssFix::position(0.0, 0.0, 0.0)
    }];
    let mut free = EsIns::new(EsInsParams::default(), noise()).expect("valid parameters");
    let mut wheeled = EsIns::new(
        EsInsParams {
            nhc: true,
            ..EsInsParams::default()
        },
        noise(),
    )
    .expect("valid parameters");
    let v_free = run(&mut free, &gnss, &imu).last().unwrap().v_mps;
    let v_nhc = run(&mut wheeled, &gnss, &imu).last().unwrap().v_mps;
    assert!((v_free - 1.0).abs() < 1e-6, "free keeps the sway: {v_free}");
    assert!(v_nhc.abs() < 0.1, "NHC removes it: {v_nhc}");
}
