//! Bad input of every kind: exit status 2 (input) or 1 (environment), a
//! message on stderr, never a panic.

use crate::common::*;

fn check_text(text: &[u8]) -> Run {
    let dir = tempdir();
    let path = dir.path().join("input.toml");
    std::fs::write(&path, text).unwrap();
    vdbench(["check".as_ref(), path.as_os_str()])
}

#[test]
fn garbage_files_are_refused_cleanly() {
    let deep = format!("a = {}{}", "[".repeat(5000), "]".repeat(5000));
    let long = format!("name = \"{}\"", "x".repeat(1_000_000));
    let cases: Vec<(&str, Vec<u8>, &str)> = vec![
        ("empty", b"".to_vec(), "name: required key is missing"),
        (
            "binary",
            vec![0xff, 0xfe, 0x00, 0x9f, 0x92, 0x96],
            "input.toml:1:1: TOML syntax error: the file is not valid UTF-8 (byte offset 0, byte 0xff)",
        ),
        (
            "nul bytes",
            b"name = \"a\0b\"\n".to_vec(),
            "TOML syntax error",
        ),
        ("deep nesting", deep.into_bytes(), "TOML syntax error"),
        ("long name", long.into_bytes(), "name = "),
        (
            "huge float",
            b"name = \"x\"\n[vehicle]\nmass_kg = 1e999\n".to_vec(),
            "input.toml:3:11: TOML syntax error",
        ),
        (
            "huge integer",
            b"name = \"x\"\n[estimators.cascade]\nn = 99999999999\n".to_vec(),
            "estimators.cascade.n",
        ),
        (
            "negative integer",
            b"name = \"x\"\n[estimators.cascade]\nn = -2\n".to_vec(),
            "estimators.cascade.n",
        ),
        (
            "name a number",
            b"name = 1\n".to_vec(),
            "name = 1: wrong type",
        ),
        (
            "datetime",
            b"name = \"x\"\n[sim]\nduration_s = 1979-05-27T07:32:00Z\n".to_vec(),
            "input.toml:3:14: sim.duration_s = 1979-05-27T07:32:00Z: wrong type: expected a number",
        ),
        (
            "table as array",
            b"name = \"x\"\n[[vehicle]]\nmass_kg = 1\n".to_vec(),
            "input.toml:2:1: vehicle = <[[vehicle]] tables>: wrong type: \
             expected one table: write [vehicle], not [[vehicle]]",
        ),
        (
            "array as table",
            b"name = \"x\"\n[forcing]\nt_start_s = 0\n".to_vec(),
            "input.toml:2:1: forcing = <a table>: wrong type: expected an array",
        ),
        (
            "huge duration",
            b"name = \"x\"\n[sim]\nduration_s = 1e300\n".to_vec(),
            "sim.duration_s = 1e300",
        ),
    ];
    for (what, text, needle) in cases {
        let r = check_text(&text);
        let err = assert_fails(&r, 2);
        assert!(
            err.contains(needle),
            "{what}: {}",
            &err[..err.len().min(500)]
        );
    }
}

#[test]
fn bad_paths_and_arguments() {
    // A file that does not exist, and a directory.
    let r = vdbench(["check", "scenarios/nope.toml"]);
    assert!(assert_fails(&r, 2).contains("scenarios/nope.toml: cannot read the file"));
    let r = vdbench(["run", "scenarios"]);
    assert!(assert_fails(&r, 2).contains("scenarios: cannot read the file"));
    // clap usage errors exit 2.
    for args in [
        vec![],
        vec!["run"],
        vec!["check"],
        vec!["frobnicate"],
        vec!["run", "scenarios/straight.toml", "--seed", "-1"],
        vec!["run", "scenarios/straight.toml", "--seed", "abc"],
        vec!["run", "scenarios/straight.toml", "--bogus"],
    ] {
        let r = vdbench(&args);
        assert_fails(&r, 2);
    }
    let r = vdbench([
        "run",
        "scenarios/straight.toml",
        "--estimators",
        "cascade,kalman",
    ]);
    assert!(
        assert_fails(&r, 2).contains("--estimators: unknown estimator `kalman`; allowed: cascade, naive-ca, ins-ekf, ins-rts, es-ins"),
        "{}",
        r.stderr
    );
}

#[test]
fn bad_overrides() {
    let r = vdbench(["run", "scenarios/straight.toml", "--set", "gnss.rate=2"]);
    let err = assert_fails(&r, 2);
    assert!(
        err.contains("unknown config path `gnss.rate`; did you mean `gnss.rate_hz`? valid paths under `gnss`: "),
        "{err}"
    );
    assert!(err.contains("gnss.rate_hz"), "{err}");
    let r = vdbench(["run", "scenarios/straight.toml", "--set", "gnss.rate_hz"]);
    assert!(assert_fails(&r, 2).contains("expected KEY=VALUE"));
    let r = vdbench([
        "run",
        "scenarios/straight.toml",
        "--set",
        "gnss.rate_hz=[1,",
    ]);
    assert!(assert_fails(&r, 2).contains("the value is not TOML"));
    let r = vdbench([
        "run",
        "scenarios/straight.toml",
        "--set",
        "forcing[3].fx_n=1",
    ]);
    assert!(assert_fails(&r, 2).contains("index 3 is out of range: `forcing` has 1 entries"));
    let r = vdbench([
        "run",
        "scenarios/straight.toml",
        "--set",
        "vehicle.mass_kg=\"x\"",
    ]);
    assert!(assert_fails(&r, 2).contains("vehicle.mass_kg = \"x\": wrong type: expected a number"));
    // An override that adds tables that did not exist.
    let tmp = tempdir();
    let r = vdbench([
        "run".as_ref(),
        "scenarios/circle.toml".as_ref(),
        "--set".as_ref(),
        "estimators.cascade.gnss_gain.kind=binary".as_ref(),
        "--estimators".as_ref(),
        "cascade".as_ref(),
        "--out".as_ref(),
        tmp.path().as_os_str(),
    ]);
    assert_ok(&r);
}

#[test]
fn an_unwritable_output_directory_is_an_environment_error() {
    let tmp = tempdir();
    let file = tmp.path().join("a_file");
    std::fs::write(&file, "x").unwrap();
    let out = file.join("run");
    let r = vdbench([
        "run".as_ref(),
        "scenarios/straight.toml".as_ref(),
        "--estimators".as_ref(),
        "ins-ekf".as_ref(),
        "--out".as_ref(),
        out.as_os_str(),
    ]);
    let err = assert_fails(&r, 1);
    assert!(err.contains("creating output directory"), "{err}");
}

#[test]
fn help_has_examples() {
    let r = vdbench(["--help"]);
    let out = assert_ok(&r);
    assert!(
        out.contains("Examples:") && out.contains("vdbench run scenarios/straight.toml"),
        "{out}"
    );
    let r = vdbench(["run", "--help"]);
    let out = assert_ok(&r);
    assert!(
        out.contains("--estimators") && out.contains("metrics.json"),
        "{out}"
    );
}

/// `vdbench … | head`: a reader that closes the pipe early ends the
/// command quietly (exit 0, no panic message): replay and allan, which
/// print lines on their way.
#[test]
fn a_closed_stdout_pipe_is_no_panic() {
    use std::process::{Command, Stdio};
    let dir = tempdir();
    let csv_log = root().join("tests/fixtures/rosbag/drive_0708_slice_csv");
    let out = dir.path().join("r");
    let cases: Vec<Vec<String>> = vec![
        vec![
            "replay".into(),
            csv_log.display().to_string(),
            "--out".into(),
            out.display().to_string(),
        ],
        vec![
            "allan".into(),
            csv_log.display().to_string(),
            "--out".into(),
            dir.path().join("a").display().to_string(),
        ],
    ];
    for args in cases {
        // stdout is a pipe whose read end is closed before the child writes.
        let mut child = Command::new(env!("CARGO_BIN_EXE_vdbench"))
            .args(&args)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        drop(child.stdout.take());
        let done = child.wait_with_output().unwrap();
        let stderr = String::from_utf8_lossy(&done.stderr);
        assert!(!stderr.contains("panicked"), "{args:?}:\n{stderr}");
        assert_eq!(done.status.code(), Some(0), "{args:?}:\n{stderr}");
    }
}
