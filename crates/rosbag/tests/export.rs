// std math is fine in tests: only production code must give the same bits
// on every machine (issue 14, clippy.toml).
#![allow(clippy::disallowed_methods)]
//! The --mcap export reads back with the `mcap` crate: the channels, their
//! schemas, message counts and a few values.

use std::collections::BTreeMap;
use std::io::Cursor;

use vdbench_rosbag::export::{schema_name, Export, ExportFile};
use vdbench_types::{CascadeDiagnostics, Estimate, GnssFix, ImuSample, TruthSample};

fn truth(t_s: f64) -> TruthSample {
    TruthSample {
        t_s,
        x_m: t_s,
        y_m: 2.0,
        psi_rad: 0.5,
        u_mps: 1.0,
        ..TruthSample::default()
    }
}

fn estimate(t_s: f64) -> Estimate {
    Estimate {
        x_m: t_s + 0.3,
        y_m: 2.4,
        psi_rad: 0.5,
        u_mps: 1.1,
        v_mps: 0.0,
        r_radps: 0.0,
        pos_cov: [[0.25, 0.0], [0.0, 1.0]],
        vel_cov: [[0.01, 0.0], [0.0, 0.04]],
        psi_var: 1e-4,
        r_var: 1e-6,
        fresh_gnss: true,
        ..Estimate::nan(t_s)
    }
}

const DIAGNOSTICS: CascadeDiagnostics = CascadeDiagnostics {
    v_fd_mps: [1.0, 0.0],
    v_tr_mps: [1.2, 0.0],
    z_v_mps: [1.1, 0.0],
    var_v: 0.01,
    gain_gnss: 2.0,
    gain_imu: 0.5,
    body_pos_m: [0.0; 2],
    body_state: [0.0; 9],
    body_var: [f64::NAN; 9],
};

fn write(ex: &mut Export<Cursor<Vec<u8>>>) {
    for k in 0..50 {
        let t = f64::from(k) * 0.1;
        ex.truth(&truth(t)).unwrap();
        ex.imu(&ImuSample {
            t_s: t,
            psi_rad: f64::NAN,
            r_radps: 0.1,
            ax_mps2: 0.2,
            ay_mps2: 0.0,
            imu3d: None,
        })
        .unwrap();
        if k % 10 == 0 {
            ex.gnss(&GnssFix::position(t, t, 2.0)).unwrap();
        }
        ex.estimate(0, &estimate(t), Some(&DIAGNOSTICS)).unwrap();
        ex.estimate(1, &estimate(t), None).unwrap();
    }
}

#[test]
fn the_export_reads_back_with_counts_schemas_and_values() {
    let names = vec!["cascade".to_string(), "ins-ekf".to_string()];
    let mut ex = Export::new(Cursor::new(Vec::new()), &names, 100.0).unwrap();
    write(&mut ex);
    assert_eq!(ex.count("/imu"), 50);
    assert_eq!(ex.count("/estimators/ins-ekf/diagnostics"), 0);
    assert_eq!(ex.count("/estimators/cascade/diagnostics"), 50);
    assert_eq!(ex.count("/no/such/topic"), 0);
    let bytes = ex.finish().unwrap().into_inner();
    let mut counts: BTreeMap<String, usize> = BTreeMap::new();
    let mut schemas: BTreeMap<String, String> = BTreeMap::new();
    let mut last: BTreeMap<String, serde_json::Value> = BTreeMap::new();
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        let topic = m.channel.topic.clone();
        assert_eq!(m.channel.message_encoding, "json");
        let s = m.channel.schema.as_ref().unwrap();
        assert_eq!(s.encoding, "jsonschema");
        schemas.insert(topic.clone(), s.name.clone());
        *counts.entry(topic.clone()).or_insert(0) += 1;
        let v: serde_json::Value = serde_json::from_slice(&m.data).unwrap();
        if topic == "/truth/pose" && m.sequence == 1 {
            assert_eq!(m.log_time, 100_000_000_000, "t0 + 0 s");
            assert_eq!(v["timestamp"]["sec"], 100);
        }
        last.insert(topic, v);
    }
    let c = |t: &str| counts.get(t).copied().unwrap_or(0);
    for t in [
        "/truth/pose",
        "/truth/state",
        "/imu",
        "/estimators/cascade/pose",
        "/estimators/ins-ekf/state",
    ] {
        assert_eq!(c(t), 50, "{t}");
    }
    assert_eq!((c("/gnss/fix"), c("/gnss/pose")), (5, 5));
    assert_eq!(c("/estimators/cascade/diagnostics"), 50);
    assert_eq!(
        c("/estimators/ins-ekf/diagnostics"),
        0,
        "no cascade diagnostics"
    );
    assert_eq!(c("/estimators/ins-ekf/error"), 50);
    assert_eq!(schemas["/truth/pose"], schema_name::POSE_IN_FRAME);
    assert_eq!(
        schemas["/estimators/cascade/covariance"],
        schema_name::COVARIANCE
    );
    // Values of the last sample (t = 4.9 s).
    let e = &last["/estimators/cascade/error"];
    assert!(
        (e["pos_m"].as_f64().unwrap() - 0.5).abs() < 1e-12,
        "hypot(0.3, 0.4) {e}"
    );
    // NEES = 0.3²/0.25 + 0.4²/1 = 0.36 + 0.16.
    assert!(
        (e["nees_pos"].as_f64().unwrap() - 0.52).abs() < 1e-12,
        "{e}"
    );
    let cov = &last["/estimators/cascade/covariance"];
    assert_eq!(cov["sigma_x_m"], 0.5);
    assert_eq!(cov["sigma_u_mps"], 0.1);
    let d = &last["/estimators/cascade/diagnostics"];
    assert_eq!(d["gain_gnss"], 2.0);
    assert!(d["body_var"][0].is_null(), "NaN is written as null");
    let p = &last["/estimators/cascade/pose"]["pose"];
    assert!((p["orientation"]["z"].as_f64().unwrap() - 0.25f64.sin()).abs() < 1e-15);
    assert_eq!(p["position"]["y"], 2.4);
    assert!(last["/imu"]["psi_rad"].is_null());
}

#[test]
fn an_export_file_is_renamed_into_place_only_when_committed() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("run.mcap");
    let names = vec!["cascade".to_string()];
    {
        let mut f = ExportFile::create(&path, &names, 0.0).unwrap();
        f.with(|e| e.truth(&truth(0.0)));
        // dropped without commit
    }
    assert!(!path.exists());
    assert_eq!(
        std::fs::read_dir(dir.path()).unwrap().count(),
        0,
        "temp file removed"
    );
    let mut f = ExportFile::create(&path, &names, 0.0).unwrap();
    f.with(|e| e.truth(&truth(0.0)));
    f.with(|e| e.estimate(0, &estimate(0.0), Some(&DIAGNOSTICS)));
    assert_eq!(f.commit().unwrap(), path);
    let bytes = std::fs::read(&path).unwrap();
    let n = mcap::MessageStream::new(&bytes).unwrap().count();
    assert_eq!(
        n,
        2 + 5,
        "truth pose + state; estimate pose, state, covariance, error, diagnostics"
    );
    let e = ExportFile::create(&dir.path().join("no/such/dir.mcap"), &names, 0.0)
        .err()
        .unwrap();
    assert!(e.to_string().contains("no/such/dir.mcap"), "{e}");
}
