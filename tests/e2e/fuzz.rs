//! Bounded mutation fuzzing (issue 11, item 8) of the shipped scenario,
//! sweep and log files through the real code paths: the `--set` override
//! and scenario loader, the streamed run, the sweep-file loader and the
//! replay log loader. Asserts no panic, no hang (a watchdog per case) and
//! "accepted ⇒ every number finite": a scenario the loader accepts runs
//! without divergence and with every core metric finite, and a log the
//! loader accepts holds only finite numbers.
//!
//! proptest draws the mutations from a fixed seed (`FUZZ_SEED`), so a CI
//! failure reproduces; the case counts keep the suite to seconds in a
//! debug build.

use std::path::{Path, PathBuf};
use std::sync::mpsc;
use std::time::Duration;

use proptest::prelude::*;
use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};
use vdbench_config::SourceDoc;
use vdbench_study::run_files::CORE_METRICS;
use vdbench_sweep::{run_streamed, NoSink};

use crate::common::{root, scenario, tempdir};

/// The seed of every mutation stream (fixed: CI failures reproduce).
const FUZZ_SEED: [u8; 32] = *b"vdbench issue 11 mutation fuzz!!";

/// Longest a single case may take before it counts as a hang.
const HANG: Duration = Duration::from_secs(60);

/// Runs `f` on a worker thread; a panic or a hang fails the test with `what`.
fn guarded<T: Send + 'static>(what: String, f: impl FnOnce() -> T + Send + 'static) -> T {
    let (tx, rx) = mpsc::channel();
    let handle = std::thread::spawn(move || {
        let _ = tx.send(f());
    });
    match rx.recv_timeout(HANG) {
        Ok(v) => {
            let _ = handle.join();
            v
        }
        Err(mpsc::RecvTimeoutError::Timeout) => panic!("hang (> {HANG:?}): {what}"),
        Err(mpsc::RecvTimeoutError::Disconnected) => panic!("panic: {what}"),
    }
}

fn runner(cases: u32) -> TestRunner {
    TestRunner::new_with_rng(
        Config {
            cases,
            failure_persistence: None,
            ..Config::default()
        },
        TestRng::from_seed(RngAlgorithm::ChaCha, &FUZZ_SEED),
    )
}

/// Values a mutation writes: the extremes the issue found, plus random
/// magnitudes over the whole f64 range and wrong types.
fn value() -> impl Strategy<Value = String> {
    prop_oneof![
        Just("0".to_string()),
        Just("-1".to_string()),
        Just("1e-300".to_string()),
        Just("1e300".to_string()),
        Just("-1e300".to_string()),
        Just("1e308".to_string()),
        Just("1e400".to_string()),
        Just("nan".to_string()),
        Just("inf".to_string()),
        Just("\"x\"".to_string()),
        Just("[]".to_string()),
        (-308i32..308, any::<bool>())
            .prop_map(|(e, neg)| format!("{}1e{e}", if neg { "-" } else { "" })),
        (-1e4f64..1e4).prop_map(|v| format!("{v:?}")),
    ]
}

/// The numeric keys written in `file` (dotted, with indices), the targets
/// of the scenario mutations.
fn numeric_keys(file: &Path) -> Vec<String> {
    let text = std::fs::read_to_string(file).expect("scenario");
    let doc: toml_edit::DocumentMut = text.parse().expect("toml");
    let mut keys = Vec::new();
    fn walk(prefix: &str, item: &toml_edit::Item, keys: &mut Vec<String>) {
        if let Some(t) = item.as_table_like() {
            for (k, v) in t.iter() {
                let p = if prefix.is_empty() {
                    k.to_string()
                } else {
                    format!("{prefix}.{k}")
                };
                walk(&p, v, keys);
            }
        } else if let Some(a) = item.as_array_of_tables() {
            for (i, t) in a.iter().enumerate() {
                for (k, v) in t.iter() {
                    walk(&format!("{prefix}[{i}].{k}"), v, keys);
                }
            }
        } else if let Some(v) = item.as_value() {
            if v.is_float() || v.is_integer() {
                keys.push(prefix.to_string());
            }
        }
    }
    walk("", doc.as_item(), &mut keys);
    keys
}

/// Loads `file` with `overrides` and, if accepted and short enough for a
/// debug-build test, runs it streamed. Returns an error text if the
/// property "accepted ⇒ finite" fails.
fn scenario_case(file: PathBuf, overrides: Vec<String>) -> Result<(), String> {
    let src = SourceDoc::read(&file).map_err(|e| e.to_string())?;
    let Ok(s) = vdbench_config::load_scenario_with_overrides(&src, &overrides) else {
        return Ok(()); // refused with a message: fine
    };
    let sim = &s.sim.sim;
    let samples = sim.duration_s * s.sim.imu.rate_hz;
    let steps = sim.duration_s / sim.dt_s;
    if samples > 2_000.0 || steps > 200_000.0 {
        return Ok(()); // accepted but too long to run here (check-only)
    }
    let run = match run_streamed(&s.run_spec(), 5, &mut NoSink) {
        Ok(r) => r,
        Err(e) => return Err(format!("accepted but the run failed: {e}")),
    };
    if let Some(d) = run.diverged.first() {
        return Err(format!("accepted but diverged: {d}"));
    }
    if !run.result.gnss_rmse_m.is_finite() {
        return Err("accepted but the GNSS RMSE is not finite".into());
    }
    for (name, m) in &run.result.per_estimator {
        for k in CORE_METRICS {
            let v = m.get(k).unwrap_or(f64::NAN);
            if !v.is_finite() {
                return Err(format!("accepted but {name} {k} = {v}"));
            }
        }
    }
    Ok(())
}

#[test]
fn mutated_scenarios_are_refused_or_run_finite() {
    let files: Vec<PathBuf> = [
        "straight.toml",
        "circle.toml",
        "forward_backward_forward.toml",
        "gnss_degraded.toml",
        "imu_bias.toml",
    ]
    .iter()
    .map(|f| scenario(f))
    .collect();
    let keys: Vec<(PathBuf, String)> = files
        .iter()
        .flat_map(|f| numeric_keys(f).into_iter().map(move |k| (f.clone(), k)))
        .collect();
    assert!(keys.len() > 50, "too few mutation targets: {}", keys.len());
    let n = keys.len();
    let strategy = (0..n, value(), 0..n, value(), any::<bool>());
    runner(150)
        .run(&strategy, |(i, v, j, w, two)| {
            let (file, key) = keys[i].clone();
            // Short runs keep the suite fast; the mutation may override it.
            let mut overrides = vec!["sim.duration_s=12".to_string(), format!("{key}={v}")];
            if two && keys[j].0 == file {
                overrides.push(format!("{}={w}", keys[j].1));
            }
            let what = format!("{} {overrides:?}", file.display());
            let result = guarded(what.clone(), move || scenario_case(file, overrides));
            prop_assert!(result.is_ok(), "{what}: {}", result.unwrap_err());
            Ok(())
        })
        .unwrap();
}

/// Replaces the `k`-th number-like token of `text` with `v`.
fn replace_number(text: &str, k: usize, v: &str) -> String {
    let bytes = text.as_bytes();
    let mut out = String::with_capacity(text.len());
    let (mut i, mut seen) = (0, 0);
    while i < bytes.len() {
        let c = bytes[i] as char;
        let starts =
            c.is_ascii_digit() && (i == 0 || !(bytes[i - 1] as char).is_ascii_alphanumeric());
        if starts {
            let end = text[i..]
                .find(|c: char| !(c.is_ascii_alphanumeric() || "._+-".contains(c)))
                .map_or(text.len(), |e| i + e);
            if seen == k {
                out.push_str(v);
            } else {
                out.push_str(&text[i..end]);
            }
            seen += 1;
            i = end;
        } else {
            out.push(c);
            i += 1;
        }
    }
    out
}

#[test]
fn mutated_sweep_files_load_or_refuse_without_panic() {
    let dir = root().join("scenarios").join("sweeps");
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .expect("sweeps")
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    files.sort();
    let texts: Vec<(PathBuf, String)> = files
        .iter()
        .map(|f| (f.clone(), std::fs::read_to_string(f).expect("read")))
        .collect();
    let n = texts.len();
    runner(150)
        .run(&(0..n, 0usize..60, value()), |(f, k, v)| {
            let (path, text) = texts[f].clone();
            let mutated = replace_number(&text, k, &v);
            let what = format!("{} number {k} := {v}", path.display());
            let dir = dir.clone();
            guarded(what, move || {
                if let Ok(src) = SourceDoc::parse(&mutated, &path.display().to_string()) {
                    let _ = vdbench_config::sweepfile::load_sweep_source(
                        &src,
                        &dir,
                        "fuzz",
                        &Default::default(),
                    );
                }
            });
            Ok(())
        })
        .unwrap();
}

const GNSS_LOG: &str = "t_s,lat_deg,lon_deg,height_m\n0,40.0,-105.0,1600\n1,40.00001,-105.0,1600\n\
2,40.00002,-105.00001,1600\n3,40.00003,-105.00002,1600\n";
const IMU_LOG: &str = "t_s,ax_mps2,ay_mps2,az_mps2,gx_radps,gy_radps,gz_radps\n\
0,0,0,9.8,0,0,0\n0.5,0.1,0,9.8,0,0,0.01\n1,0,0,9.8,0,0,0\n1.5,0,0.1,9.8,0,0,0\n\
2,0,0,9.8,0,0,0\n2.5,0,0,9.8,0,0,0\n3,0,0,9.8,0,0,0\n";

#[test]
fn mutated_logs_load_or_refuse_without_panic() {
    let scratch = tempdir();
    let base = scratch.path().to_path_buf();
    let case = std::sync::atomic::AtomicU32::new(0);
    runner(120)
        .run(&(any::<bool>(), 0usize..50, value()), |(gnss, k, v)| {
            let n = case.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
            let dir = base.join(format!("log{n}"));
            std::fs::create_dir_all(&dir).unwrap();
            let (g, i) = if gnss {
                (replace_number(GNSS_LOG, k, &v), IMU_LOG.to_string())
            } else {
                (GNSS_LOG.to_string(), replace_number(IMU_LOG, k, &v))
            };
            std::fs::write(dir.join("gnss.csv"), g).unwrap();
            std::fs::write(dir.join("imu.csv"), i).unwrap();
            let what = format!("{} := {v} (number {k})", if gnss { "gnss" } else { "imu" });
            let finite = guarded(what.clone(), move || {
                match vdbench_replay::load_drive(&dir, &vdbench_replay::FrontEndOptions::default())
                {
                    Err(_) => true,
                    Ok((d, _)) => {
                        let imu_ok = d.imu.iter().all(|s| {
                            [s.t_s, s.psi_rad, s.r_radps, s.ax_mps2, s.ay_mps2]
                                .iter()
                                .all(|v| v.is_finite() || v.is_nan())
                        });
                        let gnss_ok = d
                            .gnss
                            .iter()
                            .all(|f| [f.t_s, f.x_m, f.y_m].iter().all(|v| v.is_finite()));
                        imu_ok && gnss_ok
                    }
                }
            });
            prop_assert!(finite, "{what}: a log with infinite values was accepted");
            Ok(())
        })
        .unwrap();
}

/// The case kinds that found the floor's abort (issue 25), through the real
/// binary with every built-in estimator: thousands to 100,000 forcing
/// pieces, the shortest run the checks accept and a long one, a GNSS outage
/// over all but two fixes. Each exits 0 with the floor computed and every
/// metric finite or null (never an abort); an outage over the whole run is
/// refused up front (exit 2, naming the key).
#[test]
fn many_forcing_pieces_extreme_durations_and_full_outages_run_with_the_floor() {
    let base = std::fs::read_to_string(scenario("straight.toml")).unwrap();
    let i = base.find("\n[[forcing]]\n").unwrap() + 1;
    let j = base.find("\n[initial]").unwrap() + 1;
    let pieces = |n: usize, duration_s: f64| -> String {
        let seg: String = (0..n)
            .map(|k| {
                format!(
                    "[[forcing]]\nt_start_s = {:?}\nt_end_s = {:?}\nfx_n = 20.0\n",
                    duration_s * k as f64 / n as f64,
                    duration_s * (k + 1) as f64 / n as f64
                )
            })
            .collect();
        format!("{}{seg}\n{}", &base[..i], &base[j..])
    };
    let tmp = tempdir();
    let cases: Vec<(&str, String, Vec<&str>)> = vec![
        ("2,000 pieces", pieces(2_000, 60.0), vec![]),
        ("100,000 pieces", pieces(100_000, 60.0), vec![]),
        (
            "the shortest run the checks accept (one GNSS period)",
            pieces(1, 1.0),
            vec![
                "--set",
                "sim.duration_s=1",
                "--set",
                "metrics.steady_state_window_s=[0,1]",
            ],
        ),
        (
            "1,000 s",
            pieces(3, 1000.0),
            vec!["--set", "sim.duration_s=1000"],
        ),
        (
            "an outage over all but the first two fixes",
            format!(
                "{}\n[[gnss.outages]]\nt_start_s = 1.5\nt_end_s = 61.0\n",
                pieces(10, 60.0)
            ),
            vec![],
        ),
    ];
    // An outage over the whole run is refused up front, naming the key.
    let whole = tmp.path().join("whole_outage.toml");
    std::fs::write(
        &whole,
        format!(
            "{}\n[[gnss.outages]]\nt_start_s = 0.0\nt_end_s = 61.0\n",
            pieces(10, 60.0)
        ),
    )
    .unwrap();
    let r = crate::common::vdbench([
        "run".as_ref(),
        whole.as_os_str(),
        "--out".as_ref(),
        tmp.path().join("whole").as_os_str(),
    ]);
    let e = crate::common::assert_fails(&r, 2);
    assert!(
        e.contains("gnss.outages[0].t_end_s") && e.contains("at least 2 GNSS fixes"),
        "{e}"
    );
    for (k, (what, text, extra)) in cases.into_iter().enumerate() {
        let file = tmp.path().join(format!("case_{k}.toml"));
        std::fs::write(&file, text).unwrap();
        let out = tmp.path().join(format!("out_{k}"));
        let mut args: Vec<std::ffi::OsString> = vec![
            "run".into(),
            file.clone().into(),
            "--estimators".into(),
            vdbench_study::estimators::ESTIMATOR_NAMES.join(",").into(),
            "--out".into(),
            out.clone().into(),
        ];
        args.extend(extra.iter().map(Into::into));
        let r = crate::common::vdbench(args);
        assert_eq!(r.code, Some(0), "{what}: {}", r.stderr);
        let m: serde_json::Value =
            serde_json::from_str(&crate::common::read(&out.join("metrics.json"))).unwrap();
        assert!(m["crb"].get("skipped").is_none(), "{what}: {}", m["crb"]);
        for (name, metrics) in m["estimators"].as_object().unwrap() {
            for (key, v) in metrics.as_object().unwrap() {
                assert!(
                    v.is_null() || v.as_f64().is_some_and(f64::is_finite) || !v.is_number(),
                    "{what}: {name}.{key} = {v}"
                );
            }
        }
    }
}
