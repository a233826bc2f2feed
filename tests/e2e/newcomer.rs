//! Issue 26, what a new user hit, as regression tests of the real binary:
//! the external-estimator protocol's optional columns (`nees_vel` null and
//! exit 0 without velocity variances; the minimal header scores position),
//! `cwd` relative to the scenario file, the exit status in "stdout ended
//! before the header line", the 1 ns time tolerance; coverage in every
//! table (a 10 s withheld start); nothing lost on failure; the MCAP export
//! of late estimators; help that pastes; sweep progress in a log.

use std::path::{Path, PathBuf};

use crate::common::{assert_fails, assert_ok, read, root, run_seeded, tempdir, vdbench};
use serde_json::Value;

/// A configurable external estimator: `est.py COLUMNS [WITHHOLD_S [T_OFFSET_S]]`
/// prints the header COLUMNS and, per IMU sample, the last fix as position,
/// the IMU heading and yaw rate, u = 1, v = 0 and fixed variances; the first
/// WITHHOLD_S seconds (and samples before the first fix) are `t_s` alone.
const ESTIMATOR_PY: &str = r#"
import sys
cols = sys.argv[1].split(',')
withhold = float(sys.argv[2]) if len(sys.argv) > 2 else 0.0
offset = float(sys.argv[3]) if len(sys.argv) > 3 else 0.0
for line in sys.stdin:
    if line.strip() == 'end_header':
        break
out = [','.join(cols)]
fix = None
t0 = None
for line in sys.stdin:
    f = line.rstrip('\n').split(',')
    if f[0] == 'g':
        fix = (f[2], f[3])
    elif f[0] == 'i':
        t = float(f[1])
        if t0 is None:
            t0 = t
        if fix is None or t - t0 < withhold - 1e-9:
            out.append(f[1])
            continue
        psi = f[2] if f[2] != 'NaN' else '0.0'
        v = {'t_s': f[1] if offset == 0 else repr(t + offset), 'x_m': fix[0], 'y_m': fix[1],
             'psi_rad': psi, 'u_mps': '1.0', 'v_mps': '0.0', 'r_radps': f[3],
             'ax_mps2': f[4], 'ay_mps2': f[5], 'var_x_m2': '6.25', 'var_y_m2': '6.25',
             'cov_xy_m2': '0.0', 'var_psi_rad2': '0.01', 'var_u_m2ps2': '1.0',
             'var_v_m2ps2': '1.0', 'cov_uv_m2ps2': '0.0', 'var_r_rad2ps2': '0.01',
             'fresh_gnss': '0', 'z_v_u_mps': '1.0', 'z_v_v_mps': '0.0'}
        out.append(','.join(v[c] for c in cols))
sys.stdout.write('\n'.join(out) + '\n')
"#;

/// Every column the estimator above can print.
const ALL: &str = "t_s,x_m,y_m,psi_rad,u_mps,v_mps,r_radps,ax_mps2,ay_mps2,var_x_m2,var_y_m2,\
cov_xy_m2,var_psi_rad2,var_u_m2ps2,var_v_m2ps2,cov_uv_m2ps2,var_r_rad2ps2,fresh_gnss,\
z_v_u_mps,z_v_v_mps";

/// examples/external/cv_kf.toml (straight, 60 s, 20 Hz IMU: 1201 samples)
/// with `estimators.run = run` and the external estimator `ab` running
/// `command` (TOML array text) in `cwd`; written into `dir`.
fn scenario(dir: &Path, run: &str, command: &str, cwd: Option<&str>) -> PathBuf {
    let base = read(&root().join("examples/external/cv_kf.toml"));
    let cut = base.find("[estimators]").expect("an [estimators] table");
    let mut text = base[..cut].to_string();
    text.push_str(&format!(
        "[estimators]\nrun = {run}\n\n[estimators.external.ab]\ncommand = {command}\ntimeout_s = 60\n"
    ));
    if let Some(c) = cwd {
        text.push_str(&format!("cwd = {c:?}\n"));
    }
    let f = dir.join("ab.toml");
    std::fs::write(&f, text).unwrap();
    f
}

/// The estimator script in `dir`, and the command running it from the repository root.
fn estimator(dir: &Path, args: &[&str]) -> String {
    let py = dir.join("est.py");
    std::fs::write(&py, ESTIMATOR_PY).unwrap();
    let mut parts = vec![
        "\"python3\"".to_string(),
        format!("{:?}", py.to_str().unwrap()),
    ];
    parts.extend(args.iter().map(|a| format!("{a:?}")));
    format!("[{}]", parts.join(", "))
}

fn metrics(out: &Path) -> Value {
    serde_json::from_str(&read(&out.join("metrics.json"))).expect("metrics.json parses")
}

/// `sw.toml` in `tmp`: a sweep called `name` of `runs` runs of ins-ekf and
/// ab (its reference ins-ekf) on `ab.toml`, one cell (GNSS at 1 Hz).
fn one_cell_sweep(tmp: &Path, name: &str, runs: usize) -> PathBuf {
    let sweep = tmp.join("sw.toml");
    let text = format!(
        "name = \"{name}\"\nbase = \"ab.toml\"\nestimators = [\"ins-ekf\", \"ab\"]\n\
         runs = {runs}\nseed = 1\nreference = \"ins-ekf\"\n\n[[axis]]\npath = \"gnss.rate_hz\"\nvalues = [1]\n"
    );
    std::fs::write(&sweep, text).unwrap();
    sweep
}

/// `vdbench sweep FILE --no-plots --out OUT`.
fn sweep_no_plots(file: &Path, out: &Path) -> crate::common::Run {
    vdbench([
        "sweep".as_ref(),
        file.as_os_str(),
        "--no-plots".as_ref(),
        "--out".as_ref(),
        out.as_os_str(),
    ])
}

fn run_ab(tmp: &Path, run: &str, args: &[&str], out: &str) -> (crate::common::Run, PathBuf) {
    let cmd = estimator(tmp, args);
    let f = scenario(tmp, run, &cmd, None);
    let out = tmp.join(out);
    let r = run_seeded(&f, 3, &out);
    (r, out)
}

#[test]
fn issue26_an_estimate_without_velocity_variances_scores_with_nees_vel_null() {
    let tmp = tempdir();
    let cols = ALL.replace(",var_u_m2ps2,var_v_m2ps2", "");
    let (r, out) = run_ab(tmp.path(), "[\"ab\"]", &[&cols], "o");
    assert_ok(&r);
    let m = metrics(&out);
    let ab = &m["estimators"]["ab"];
    assert!(ab["nees_vel"].is_null(), "{ab}");
    for k in ["pos_rmse_m", "vel_rmse_mps", "heading_rmse_deg", "nees_pos"] {
        assert!(ab[k].as_f64().is_some_and(f64::is_finite), "{k}: {ab}");
    }
    assert_eq!(ab["coverage"].as_f64(), Some(1.0), "{ab}");
}

#[test]
fn issue26_the_minimal_header_scores_position_and_exits_0() {
    let tmp = tempdir();
    let (r, out) = run_ab(tmp.path(), "[\"ab\"]", &["t_s,x_m,y_m"], "o");
    let stdout = assert_ok(&r).to_string();
    assert!(!stdout.contains("diverged"), "{stdout}");
    let ab = &metrics(&out)["estimators"]["ab"];
    // The position is the last 2.5 m fix held for a second: about 2.6 m.
    let pos = ab["pos_rmse_m"].as_f64().expect("pos_rmse_m");
    assert!((1.5..4.0).contains(&pos), "pos_rmse_m {pos}");
    assert!(ab["dr_rmse_m"].as_f64().is_some(), "{ab}");
    for k in [
        "vel_rmse_mps",
        "heading_rmse_deg",
        "yaw_rate_rmse_dps",
        "nees_pos",
        "nees_vel",
    ] {
        assert!(ab[k].is_null(), "{k}: {ab}");
    }
    // Every IMU sample has an estimate row: 1201 rows + the header.
    assert_eq!(read(&out.join("estimates/ab.csv")).lines().count(), 1202);
}

#[test]
fn issue26_each_optional_column_left_out_nulls_its_metrics_only() {
    let tmp = tempdir();
    let cases: [(&[&str], &[&str]); 6] = [
        (&["psi_rad"], &["heading_rmse_deg"]),
        (
            &["u_mps", "v_mps"],
            &[
                "vel_rmse_mps",
                "vel_u_rmse_mps",
                "vel_v_rmse_mps",
                "vel_ss_ratio",
                "nees_vel",
            ],
        ),
        (&["r_radps"], &["yaw_rate_rmse_dps"]),
        (&["var_x_m2", "var_y_m2", "cov_xy_m2"], &["nees_pos"]),
        (&["z_v_u_mps", "z_v_v_mps"], &["pseudo_vel_rmse_mps"]),
        (
            &[
                "fresh_gnss",
                "cov_uv_m2ps2",
                "var_psi_rad2",
                "var_r_rad2ps2",
                "ax_mps2",
                "ay_mps2",
            ],
            &[],
        ),
    ];
    let all: Vec<&str> = ALL.split(',').collect();
    for (i, (left_out, nulls)) in cases.iter().enumerate() {
        let cols: Vec<&str> = all
            .iter()
            .copied()
            .filter(|c| !left_out.contains(c))
            .collect();
        let (r, out) = run_ab(tmp.path(), "[\"ab\"]", &[&cols.join(",")], &format!("o{i}"));
        assert_ok(&r);
        let ab = &metrics(&out)["estimators"]["ab"];
        for k in vdbench_sweep::METRIC_NAMES {
            let want_null = nulls.contains(&k);
            assert_eq!(
                ab[k].is_null(),
                want_null,
                "without {left_out:?}: {k} = {} (want null: {want_null})",
                ab[k]
            );
        }
    }
}

#[test]
fn issue26_a_withheld_start_shows_in_run_score_and_sweep_tables() {
    let tmp = tempdir();
    let (r, out) = run_ab(tmp.path(), "[\"ins-ekf\", \"ab\"]", &[ALL, "10"], "o");
    let stdout = assert_ok(&r).to_string();
    let m = metrics(&out);
    let ab = &m["estimators"]["ab"];
    // 10 s of the 60 s span withheld: 50/60 covered, one gap [0, 10) s.
    let cov = ab["coverage"].as_f64().expect("coverage");
    assert!((cov - 50.0 / 60.0).abs() < 1e-9, "coverage {cov}");
    assert_eq!(ab["coverage_gaps"], 1);
    let gap = &ab["coverage_gaps_s"][0];
    assert_eq!(gap[0].as_f64(), Some(0.0));
    assert!((gap[1].as_f64().unwrap() - 10.0).abs() < 1e-9, "{gap}");
    assert_eq!(m["estimators"]["ins-ekf"]["coverage"].as_f64(), Some(1.0));
    // The run table: a cover % column, and a note that coverage differs.
    let row = stdout
        .lines()
        .find(|l| l.starts_with("ab "))
        .unwrap_or_else(|| panic!("no ab row:\n{stdout}"));
    assert!(row.split_whitespace().nth(1) == Some("83.3"), "{row}");
    assert!(stdout.contains("cover %"), "{stdout}");
    assert!(
        stdout.contains("coverage differs") && stdout.contains("0.0–10.0 s"),
        "{stdout}"
    );

    // `vdbench score` on the written file counts the same gap (imu.csv is the grid).
    let r = vdbench([
        "score",
        out.join("estimates/ab.csv").to_str().unwrap(),
        "--truth",
        out.to_str().unwrap(),
        "--associate",
        "interpolate",
        "--json",
        tmp.path().join("ab.score.json").to_str().unwrap(),
    ]);
    let stdout = assert_ok(&r).to_string();
    assert!(
        stdout.contains("83.3 % (1 gap, 10.0 s uncovered"),
        "{stdout}"
    );
    let s: Value = serde_json::from_str(&read(&tmp.path().join("ab.score.json"))).unwrap();
    let sc = s["estimators"]["ab"]["coverage"].as_f64().unwrap();
    assert!((sc - cov).abs() < 1e-12, "score {sc} vs run {cov}");

    // A sweep's tables carry the coverage metric (2 runs, one cell).
    let sweep = one_cell_sweep(tmp.path(), "withheld", 2);
    let sw_out = tmp.path().join("sweep");
    assert_ok(&sweep_no_plots(&sweep, &sw_out));
    let table = read(&sw_out.join("table.csv"));
    let row = table
        .lines()
        .find(|l| l.contains(",ab,coverage,"))
        .unwrap_or_else(|| panic!("no ab coverage row:\n{table}"));
    let mean: f64 = row.split(',').nth(3).unwrap().parse().unwrap();
    assert!((mean - 50.0 / 60.0).abs() < 1e-9, "{row}");
    let md = read(&sw_out.join("table.md"));
    for part in ["**Coverage differs**", "ins-ekf 100.0 %", "ab 83.3 %"] {
        assert!(md.contains(part), "`{part}` missing:\n{md}");
    }
}

#[test]
fn issue26_a_failing_external_estimator_leaves_the_others_files_and_failed_csv() {
    let tmp = tempdir();
    let out = tmp.path().join("o");
    // First a good run with `ab`, then one where `ab` fails, in the same --out.
    let good = estimator(tmp.path(), &[ALL]);
    let f = scenario(
        tmp.path(),
        "[\"ins-ekf\", \"cascade\", \"ab\"]",
        &good,
        None,
    );
    assert_ok(&vdbench([
        "run",
        f.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]));
    assert!(out.join("estimates/ab.csv").exists());
    let bad = "[\"sh\", \"-c\", \"echo 'my filter exploded' >&2; exit 7\"]";
    let f = scenario(tmp.path(), "[\"ins-ekf\", \"cascade\", \"ab\"]", bad, None);
    let r = run_seeded(&f, 9, &out);
    let err = assert_fails(&r, 1);
    assert_eq!(err.matches("my filter exploded").count(), 1, "{err}");
    assert!(
        err.contains("estimator ab") && err.contains("seed 9"),
        "{err}"
    );
    for name in ["ins-ekf", "cascade"] {
        let csv = read(&out.join(format!("estimates/{name}.csv")));
        assert_eq!(csv.lines().count(), 1202, "{name}");
    }
    assert!(
        !out.join("estimates/ab.csv").exists(),
        "the earlier run's ab.csv is left"
    );
    let failed = read(&out.join("failed.csv"));
    let mut lines = failed.lines();
    assert_eq!(lines.next(), Some("estimator,seed,message"));
    let row = lines.next().unwrap_or_default();
    assert!(
        row.starts_with("ab,9,") && row.contains("exit status: 7"),
        "{failed}"
    );
    let m = metrics(&out);
    assert_eq!(m["seed"], 9);
    assert_eq!(m["failed"], serde_json::json!(["ab"]));
    assert!(m["estimators"]["ab"]["failed"]
        .as_str()
        .is_some_and(|s| s.contains("my filter exploded")));
    assert!(m["estimators"]["ins-ekf"]["pos_rmse_m"].as_f64().is_some());

    // A sweep prints the message (and the stderr tail) once.
    let sweep = one_cell_sweep(tmp.path(), "fails", 1);
    let r = sweep_no_plots(&sweep, &tmp.path().join("sw"));
    let err = assert_fails(&r, 1);
    assert_eq!(err.matches("my filter exploded").count(), 1, "{err}");
    assert_eq!(err.matches("exit status: 7").count(), 1, "{err}");
}

#[test]
fn issue26_protocol_failures_say_the_exit_status_and_cwd_is_the_files_directory() {
    let tmp = tempdir();
    // No header at all: the exit status is in the message.
    let f = scenario(
        tmp.path(),
        "[\"ab\"]",
        "[\"sh\", \"-c\", \"cat > /dev/null; exit 3\"]",
        None,
    );
    let r = vdbench([
        "run",
        f.to_str().unwrap(),
        "--out",
        tmp.path().join("o").to_str().unwrap(),
    ]);
    let err = assert_fails(&r, 1);
    assert!(
        err.contains("stdout ended before the header line")
            && err.contains("exited with exit status: 3"),
        "{err}"
    );
    // cwd = "." is the scenario file's directory, wherever vdbench runs
    // (vdbench runs in the repository root here; est.py is beside ab.toml).
    std::fs::write(tmp.path().join("est.py"), ESTIMATOR_PY).unwrap();
    let f = scenario(
        tmp.path(),
        "[\"ab\"]",
        "[\"python3\", \"est.py\", \"t_s,x_m,y_m\"]",
        Some("."),
    );
    assert_ok(&vdbench([
        "run",
        f.to_str().unwrap(),
        "--out",
        tmp.path().join("o2").to_str().unwrap(),
    ]));
    // t_s within 1 ns of the sample passes; 1 µs off fails with the line.
    let (r, _) = run_ab(tmp.path(), "[\"ab\"]", &["t_s,x_m,y_m", "0", "1e-10"], "o3");
    assert_ok(&r);
    let (r, _) = run_ab(tmp.path(), "[\"ab\"]", &["t_s,x_m,y_m", "0", "1e-6"], "o4");
    let err = assert_fails(&r, 1);
    assert!(
        err.contains("stdout line 2: t_s = 0.000001 but IMU sample 1"),
        "{err}"
    );
}

/// Messages per topic of an MCAP file, and its channels' topics.
fn mcap_topics(path: &Path) -> (std::collections::BTreeMap<String, usize>, Vec<String>) {
    let bytes = std::fs::read(path).unwrap();
    let mut counts = std::collections::BTreeMap::new();
    let mut first_fix_sigma = None;
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        if m.channel.topic == "/gnss/fix" && first_fix_sigma.is_none() {
            let v: Value = serde_json::from_slice(&m.data).unwrap();
            first_fix_sigma = Some(v["sigma_m"].clone());
        }
        *counts.entry(m.channel.topic.clone()).or_insert(0) += 1;
    }
    assert_eq!(
        first_fix_sigma,
        Some(serde_json::json!(2.5)),
        "/gnss/fix sigma_m"
    );
    let summary = mcap::Summary::read(&bytes).unwrap().expect("a summary");
    let channels = summary.channels.values().map(|c| c.topic.clone()).collect();
    (counts, channels)
}

#[test]
fn issue26_the_mcap_export_scores_late_estimators_at_each_estimates_time() {
    let tmp = tempdir();
    let cmd = estimator(tmp.path(), &[ALL]);
    let f = scenario(
        tmp.path(),
        "[\"cascade\", \"ins-ekf\", \"ins-rts\", \"ab\"]",
        &cmd,
        None,
    );
    let mcap = tmp.path().join("run.mcap");
    assert_ok(&vdbench([
        "run",
        f.to_str().unwrap(),
        "--out",
        tmp.path().join("o").to_str().unwrap(),
        "--mcap",
        mcap.to_str().unwrap(),
    ]));
    let (counts, channels) = mcap_topics(&mcap);
    // 60 s at 20 Hz: 1201 estimates, each with its error against the truth
    // at its own time — also ins-rts and the external ab, which answer at
    // the end of the streams.
    for name in ["cascade", "ins-ekf", "ins-rts", "ab"] {
        let n = counts.get(&format!("/estimators/{name}/error")).copied();
        assert_eq!(n, Some(1201), "{name}: {counts:?}");
    }
    // Channels only where there is data: diagnostics for the cascade only.
    assert!(channels
        .iter()
        .any(|t| t == "/estimators/cascade/diagnostics"));
    for t in &channels {
        assert!(counts.contains_key(t), "empty channel {t}");
    }
    assert!(!channels
        .iter()
        .any(|t| t == "/estimators/ins-ekf/diagnostics"));
}

#[test]
fn issue26_help_examples_paste_and_replay_help_names_its_default_estimators() {
    let subcommands: [&[&str]; 12] = [
        &[],
        &["run"],
        &["check"],
        &["sweep"],
        &["sweep", "merge"],
        &["calibrate-bias"],
        &["replay"],
        &["robustness"],
        &["score"],
        &["tune"],
        &["allan"],
        &["reproduce"],
    ];
    for sub in subcommands {
        let mut args: Vec<&str> = sub.to_vec();
        args.push("--help");
        let r = vdbench(&args);
        let help = assert_ok(&r).to_string();
        let Some(start) = help.find("Examples:") else {
            continue;
        };
        let mut continued = false;
        for line in help[start..].lines().skip(1) {
            if line.trim().is_empty() {
                break;
            }
            // Every line fits an 80-column terminal, so nothing wraps inside
            // an argument; a command goes on only after a trailing `\`.
            assert!(
                line.chars().count() <= 80,
                "{sub:?}: example line over 80 columns:\n{line}"
            );
            let is_command = line.starts_with("  vdbench ");
            let is_continuation = line.starts_with("      ") && !line.trim().starts_with('#');
            // A note is a shell comment, harmless when pasted.
            let is_note = line.trim().starts_with('#');
            assert!(
                is_command || is_continuation || is_note,
                "{sub:?}: not a command, its continuation or a # note:\n{line}"
            );
            assert_eq!(
                continued, is_continuation,
                "{sub:?}: a continuation line without a `\\` before it (or the reverse):\n{line}"
            );
            continued = line.trim_end().ends_with('\\');
        }
        assert!(!continued, "{sub:?}: the last example ends with `\\`");
    }
    // The default of `replay --estimators` is the list the code runs.
    let r = vdbench(["replay", "--help"]);
    let help = assert_ok(&r)
        .split_whitespace()
        .collect::<Vec<_>>()
        .join(" ");
    let default = vdbench_study::estimators::ESTIMATOR_NAMES.join(",");
    assert!(default.contains("es-ins"), "{default}");
    assert!(help.contains(&format!("else {default})")), "{help}");
}

#[test]
fn issue26_a_sweep_writing_to_a_log_shows_progress_while_it_runs() {
    use std::process::{Command, Stdio};
    use std::time::{Duration, Instant};
    let tmp = tempdir();
    let sweep = tmp.path().join("sw.toml");
    std::fs::write(
        &sweep,
        format!(
            "name = \"progress\"\nbase = {:?}\nestimators = [\"cascade\", \"ins-ekf\"]\n\
             runs = 40\nseed = 1\nreference = \"ins-ekf\"\n\n[[axis]]\npath = \"gnss.rate_hz\"\n\
             values = [1, 2, 4]\n",
            root().join("scenarios/straight.toml").display().to_string()
        ),
    )
    .unwrap();
    let log = tmp.path().join("log");
    let mut child = Command::new(env!("CARGO_BIN_EXE_vdbench"))
        .args([
            "sweep",
            sweep.to_str().unwrap(),
            "--no-plots",
            "--jobs",
            "1",
        ])
        .args(["--out", tmp.path().join("o").to_str().unwrap()])
        .env("VDBENCH_PROGRESS_EVERY_S", "0.2")
        .stdout(Stdio::null())
        .stderr(std::fs::File::create(&log).unwrap())
        .spawn()
        .expect("spawn vdbench");
    let start = Instant::now();
    let mut seen_while_running = None;
    loop {
        let text = std::fs::read_to_string(&log).unwrap_or_default();
        let running = child.try_wait().unwrap().is_none();
        if let Some(line) = text.lines().find(|l| l.contains(" runs, cells ")) {
            if running {
                seen_while_running = Some(line.to_string());
            }
            break;
        }
        if !running || start.elapsed() > Duration::from_secs(300) {
            break;
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    let status = child.wait().unwrap();
    let text = read(&log);
    assert!(status.success(), "{text}");
    let line =
        seen_while_running.unwrap_or_else(|| panic!("no progress line while running:\n{text}"));
    // "sweep progress: 12/120 runs, cells 0/3, 25.3 runs/s, ETA 4 s"
    assert!(
        line.contains("/120 runs, cells ") && line.contains("runs/s, ETA "),
        "{line}"
    );
    assert!(text.contains("120/120 runs, cells 3/3, done in"), "{text}");
    assert!(
        !text.contains('\r'),
        "no terminal control in a log:\n{text:?}"
    );
}

const DRIVE: &str = "../shared/data/rtklibexplorer_drive_0708";

fn replay_ab(tmp: &Path, command: &str, out: &str) -> (crate::common::Run, PathBuf) {
    let f = scenario(tmp, "[\"ins-ekf\", \"ab\"]", command, None);
    let out = tmp.join(out);
    let r = vdbench([
        "replay",
        DRIVE,
        "--config",
        f.to_str().unwrap(),
        "--estimators",
        "ins-ekf,ab",
        "--max-duration",
        "150",
        "--out",
        out.to_str().unwrap(),
    ]);
    (r, out)
}

#[test]
fn issue26_replay_shows_a_withheld_start_and_keeps_the_others_on_failure() {
    let tmp = tempdir();
    let cmd = estimator(tmp.path(), &[ALL, "10"]);
    let (r, out) = replay_ab(tmp.path(), &cmd, "o");
    let stdout = assert_ok(&r).to_string();
    let m = metrics(&out);
    let ekf = &m["estimators"]["ins-ekf"];
    let ab = &m["estimators"]["ab"];
    let (c_ekf, c_ab) = (
        ekf["coverage"].as_f64().unwrap(),
        ab["coverage"].as_f64().unwrap(),
    );
    // ab withholds 10 s more than ins-ekf, whose gap is the front end's
    // alignment before the estimators start.
    let (u_ekf, u_ab) = (
        ekf["coverage_uncovered_s"].as_f64().unwrap(),
        ab["coverage_uncovered_s"].as_f64().unwrap(),
    );
    // (ins-ekf's first sample has no estimate: 9.95 s more, not 10.)
    assert!((u_ab - u_ekf - 10.0).abs() < 0.1, "{u_ekf} s vs {u_ab} s");
    assert!(c_ab < c_ekf && c_ekf <= 1.0, "{c_ekf} vs {c_ab}");
    let row = stdout
        .lines()
        .find(|l| l.starts_with("ab "))
        .unwrap_or_else(|| panic!("no ab row:\n{stdout}"));
    let shown: f64 = row.split_whitespace().nth(1).unwrap().parse().unwrap();
    assert!(
        shown < 100.0 && (shown - 100.0 * c_ab).abs() < 0.11,
        "{row}"
    );
    assert!(stdout.contains("coverage differs"), "{stdout}");

    // The external estimator fails: ins-ekf's files are written, ab is marked.
    let bad = "[\"sh\", \"-c\", \"echo 'my filter exploded' >&2; exit 7\"]";
    let (r, out) = replay_ab(tmp.path(), bad, "o");
    let err = assert_fails(&r, 1);
    assert_eq!(err.matches("my filter exploded").count(), 1, "{err}");
    assert!(read(&out.join("estimates/ins-ekf.csv")).lines().count() > 1000);
    assert!(!out.join("estimates/ab.csv").exists());
    let failed = read(&out.join("failed.csv"));
    assert!(
        failed
            .lines()
            .nth(1)
            .is_some_and(|l| l.starts_with("ab,1,")),
        "{failed}"
    );
    let m = metrics(&out);
    assert_eq!(m["failed"], serde_json::json!(["ab"]));
    assert!(m["estimators"]["ins-ekf"]["pos_rmse_m"].as_f64().is_some());
}
