//! `vdbench score`: scoring a run's own estimate files reproduces its
//! metrics.json (CSV: every metric to 1e-12; TUM: pos_rmse_m to 1e-9).

use crate::common::{assert_fails, assert_ok, read, scenario, tempdir, vdbench};
use serde_json::Value;
use std::path::Path;

/// Runs `vdbench score TRAJ --truth DIR --scenario straight.toml EXTRA…` and
/// returns the JSON it wrote.
fn score(traj: &Path, dir: &Path, extra: &[&str]) -> Value {
    let json = dir.join(format!(
        "{}.json",
        traj.file_name().unwrap().to_string_lossy()
    ));
    let mut args: Vec<String> = vec![
        "score".into(),
        traj.display().to_string(),
        "--truth".into(),
        dir.display().to_string(),
        "--scenario".into(),
        scenario("straight.toml").display().to_string(),
        "--json".into(),
        json.display().to_string(),
    ];
    args.extend(extra.iter().map(|s| s.to_string()));
    let out = assert_ok(&vdbench(args)).to_string();
    assert!(out.contains("pos_rmse_m"), "{out}");
    serde_json::from_str(&read(&json)).expect("json")
}

fn close(a: &Value, b: &Value, tol: f64) -> bool {
    match (a.as_f64(), b.as_f64()) {
        (Some(x), Some(y)) => (x - y).abs() <= tol * y.abs().max(1.0),
        // Nulls, and the coverage's span and gap lists (issue 26): equal.
        (None, None) => a == b,
        _ => false,
    }
}

#[test]
fn scoring_a_runs_csv_reproduces_its_metrics_and_the_tum_its_position_rmse() {
    let tmp = tempdir();
    let dir = tmp.path();
    assert_ok(&vdbench([
        "run".as_ref(),
        scenario("straight.toml").as_os_str(),
        "--seed".as_ref(),
        "2".as_ref(),
        "--estimators".as_ref(),
        "ins-ekf,cascade".as_ref(),
        "--out".as_ref(),
        dir.as_os_str(),
    ]));
    let metrics: Value = serde_json::from_str(&read(&dir.join("metrics.json"))).unwrap();
    for name in ["ins-ekf", "cascade"] {
        let want = &metrics["estimators"][name];
        let csv = dir.join(format!("estimates/{name}.csv"));
        for assoc in [&[][..], &["--associate", "interpolate"][..]] {
            let got = score(&csv, dir, assoc);
            let got = &got["estimators"][name];
            let mut finite = 0;
            for (metric, w) in want.as_object().unwrap() {
                assert!(
                    close(&got[metric], w, 1e-12),
                    "{name} {metric} {assoc:?}: score {} vs run {w}",
                    got[metric]
                );
                finite += usize::from(w.is_number());
            }
            // Position, DR, velocities, heading, yaw rate, NEES, GNSS at least.
            assert!(finite >= 10, "{name}: only {finite} metrics compared");
        }
        let tum = score(&dir.join(format!("estimates/{name}.tum")), dir, &[]);
        let (a, b) = (&tum["estimators"][name]["pos_rmse_m"], &want["pos_rmse_m"]);
        assert!(close(a, b, 1e-9), "{name} TUM pos_rmse_m {a} vs {b}");
        assert!(
            tum["estimators"][name]["vel_rmse_mps"].is_null(),
            "TUM has no velocity"
        );
        assert!(close(&tum["gnss_rmse_m"], &metrics["gnss_rmse_m"], 1e-12));
    }
    // Aligned, the position error can only shrink (least squares).
    let aligned = score(&dir.join("estimates/ins-ekf.tum"), dir, &["--align"]);
    let (al, raw) = (
        aligned["estimators"]["ins-ekf"]["pos_rmse_m"]
            .as_f64()
            .unwrap(),
        metrics["estimators"]["ins-ekf"]["pos_rmse_m"]
            .as_f64()
            .unwrap(),
    );
    assert!(al <= raw + 1e-12, "aligned {al} > raw {raw}");
    assert!(aligned["alignment"]["theta_rad"].is_number());
}

#[test]
fn a_minimal_csv_and_bad_files() {
    let tmp = tempdir();
    let dir = tmp.path();
    // Truth: a straight line at 1 m/s; the estimate is 3 m east of it.
    std::fs::write(
        dir.join("truth.csv"),
        "t_s,x_m,y_m,psi_rad,u_mps,v_mps,r_radps\n0,0,0,0,1,0,0\n1,1,0,0,1,0,0\n2,2,0,0,1,0,0\n",
    )
    .unwrap();
    let traj = dir.join("mine.csv");
    std::fs::write(&traj, "t_s,x_m,y_m\n0,3,0\n1,4,0\n2,5,0\n").unwrap();
    let json = dir.join("mine.json");
    let r = vdbench([
        "score".as_ref(),
        traj.as_os_str(),
        "--truth".as_ref(),
        dir.as_os_str(),
        "--json".as_ref(),
        json.as_os_str(),
    ]);
    assert_ok(&r);
    let v: Value = serde_json::from_str(&read(&json)).unwrap();
    assert_eq!(v["estimators"]["mine"]["pos_rmse_m"], 3.0);
    assert!(v["estimators"]["mine"]["vel_rmse_mps"].is_null());
    assert_eq!(v["n_matched"], 3);

    std::fs::write(&traj, "t_s,x_m,y_m\n0,3,0\n1,four,0\n").unwrap();
    let r = vdbench([
        "score".as_ref(),
        traj.as_os_str(),
        "--truth".as_ref(),
        dir.as_os_str(),
    ]);
    let err = assert_fails(&r, 2);
    assert!(
        err.contains("mine.csv:3: column 2 `x_m`: `four` is not a number"),
        "{err}"
    );
    std::fs::write(&traj, "time,x,y\n").unwrap();
    let r = vdbench([
        "score".as_ref(),
        traj.as_os_str(),
        "--truth".as_ref(),
        dir.as_os_str(),
    ]);
    assert!(assert_fails(&r, 2).contains("mine.csv:1: unknown column `time`"));
}
