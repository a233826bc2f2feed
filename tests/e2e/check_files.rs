//! `vdbench check` on the bundled scenarios.

use crate::common::*;

const BUNDLED: [&str; 9] = [
    "straight.toml",
    "forward_backward_forward.toml",
    "circle.toml",
    "slalom.toml",
    "figure_eight.toml",
    "stop_and_go.toml",
    "random_forcing.toml",
    "gnss_degraded.toml",
    "imu_bias.toml",
];

#[test]
fn every_bundled_scenario_is_valid() {
    for name in BUNDLED {
        let path = scenario(name);
        let r = vdbench(["check".as_ref(), path.as_os_str()]);
        let out = assert_ok(&r);
        let stem = name.trim_end_matches(".toml");
        assert!(
            out.starts_with(&format!("{}: ok: scenario \"{stem}\"", path.display())),
            "{out}"
        );
    }
    // Every file in scenarios/ is bundled and listed here (a new one must be
    // added to BUNDLED and so gets checked).
    let mut on_disk: Vec<String> = std::fs::read_dir(root().join("scenarios"))
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.path().extension().is_some_and(|x| x == "toml"))
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .collect();
    on_disk.sort();
    let mut listed: Vec<String> = BUNDLED.iter().map(|s| s.to_string()).collect();
    listed.sort();
    assert_eq!(on_disk, listed);
}

#[test]
fn the_thesis_scenarios_match_spec_section_7() {
    let r = vdbench([
        "check",
        "scenarios/straight.toml",
        "scenarios/forward_backward_forward.toml",
        "scenarios/circle.toml",
    ]);
    let out = assert_ok(&r);
    let lines: Vec<&str> = out.lines().collect();
    assert_eq!(lines.len(), 3);
    assert!(
        lines[0]
            .contains("\"straight\", 60 s, 1 forcing segment(s), GNSS 1 Hz σ 2.5 m, IMU 20 Hz;"),
        "{}",
        lines[0]
    );
    assert!(
        lines[1].contains("\"forward_backward_forward\", 45 s, 3 forcing segment(s)"),
        "{}",
        lines[1]
    );
    assert!(
        lines[2].contains("\"circle\", 60 s, 1 forcing segment(s)"),
        "{}",
        lines[2]
    );
    // The steady-state windows of SPEC §7.
    for (file, window) in [
        ("straight.toml", "steady_state_window_s = [20.0, 60.0]"),
        (
            "forward_backward_forward.toml",
            "steady_state_window_s = [8.0, 15.0]",
        ),
        ("circle.toml", "steady_state_window_s = [20.0, 60.0]"),
    ] {
        assert!(read(&scenario(file)).contains(window), "{file}");
    }
}

#[test]
fn several_files_are_checked_and_every_error_reported() {
    let dir = tempdir();
    let bad = dir.path().join("bad.toml");
    std::fs::write(&bad, "name = \"bad\"\n[vehicle]\nmass_kg = -3\n").unwrap();
    let r = vdbench([
        "check".as_ref(),
        scenario("straight.toml").as_os_str(),
        bad.as_os_str(),
        scenario("circle.toml").as_os_str(),
    ]);
    let err = assert_fails(&r, 2);
    assert!(
        err.contains(&format!("{}:3:11: vehicle.mass_kg = -3", bad.display())),
        "{err}"
    );
    assert!(err.contains("1 of 3 files are invalid"), "{err}");
    assert_eq!(
        r.stdout.lines().count(),
        2,
        "the two good files are reported ok"
    );
}

#[test]
fn check_applies_overrides_like_run() {
    let r = vdbench([
        "check",
        "scenarios/straight.toml",
        "--set",
        "gnss.rate_hz=4",
    ]);
    let out = assert_ok(&r);
    assert!(out.contains("GNSS 4 Hz"), "{out}");
    let r = vdbench([
        "check",
        "scenarios/straight.toml",
        "--set",
        "gnss.rate_hz=0",
    ]);
    let err = assert_fails(&r, 2);
    assert!(
        err.contains("scenarios/straight.toml (with gnss.rate_hz=0):"),
        "{err}"
    );
    assert!(
        err.contains("gnss.rate_hz = 0: must be > 0 and finite (Hz)"),
        "{err}"
    );
}

#[test]
fn a_sweep_file_is_recognised_by_its_content() {
    let dir = tempdir();
    let f = dir.path().join("sweep.toml");
    std::fs::write(&f, "base = \"scenarios/straight.toml\"\n").unwrap();
    let r = vdbench(["check".as_ref(), f.as_os_str()]);
    // Until the sweep command exists, check says what the file is.
    if r.code != Some(0) {
        let err = assert_fails(&r, 2);
        assert!(err.contains("sweep"), "{err}");
    }
}

/// Issue 25: `check` ends a scenario's line with the estimated cost of its
/// run, and refuses one estimated above 2048 MiB or 10 min unless
/// `--allow-large`.
#[test]
fn check_states_the_cost_and_refuses_a_large_run_unless_allowed() {
    let straight = scenario("straight.toml");
    let r = vdbench(["check".as_ref(), straight.as_os_str()]);
    let out = assert_ok(&r);
    assert!(
        out.contains("cost ≈ 10 MiB, ≈ 0.05 s on 2 cores (the floor included"),
        "{out}"
    );
    // 50,000 s at dt = 50 µs with the floor: 1e9 steps, ≈ 880 s.
    let large = [
        "--set",
        "sim.duration_s=50000",
        "--set",
        "sim.dt_s=0.00005",
        "--set",
        "estimators.run=[\"cascade\"]",
    ];
    let mut args: Vec<&std::ffi::OsStr> = vec!["check".as_ref(), straight.as_os_str()];
    args.extend(large.iter().map(std::ffi::OsStr::new));
    let e = assert_fails(&vdbench(&args), 2).to_owned();
    assert!(
        e.contains("estimated at 9 MiB and 880 s") && e.contains("--allow-large"),
        "{e}"
    );
    args.push("--allow-large".as_ref());
    let out = assert_ok(&vdbench(&args)).to_owned();
    assert!(out.contains("≈ 15 min"), "{out}");
}
