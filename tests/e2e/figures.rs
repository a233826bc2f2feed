//! `vdbench reproduce` and `vdbench run --plot`: every thesis figure file is
//! written, non-empty, with the expected pixel size, and without consulting
//! fontconfig or system fonts.

use crate::common::*;
use std::path::Path;
use std::process::Command;

/// Every figure `reproduce` writes and its PNG size (px). Written out here
/// rather than taken from the library, so that a changed table or size
/// fails this test.
const EXPECTED: [(&str, (u32, u32)); 23] = [
    ("fig07_straight_staircase_unmitigated", (1500, 650)),
    ("fig08_straight_staircase_synchronised", (1500, 650)),
    ("fig09_gain_profile", (1000, 700)),
    ("fig11_straight_map", (1400, 700)),
    ("fig12_straight_body", (1500, 1100)),
    ("fig13_straight_hybrid", (1300, 1100)),
    ("fig14_straight_body_gnss2hz", (1500, 1100)),
    ("fig15_straight_body_gnss4hz", (1500, 1100)),
    ("fig16_straight_body_gnss8hz", (1500, 1100)),
    ("fig17_straight_body_n4", (1500, 1100)),
    ("fig18_straight_body_n8", (1500, 1100)),
    ("fig19_straight_body_n16", (1500, 1100)),
    ("fig20_fbf_map", (1400, 700)),
    ("fig21_fbf_body", (1500, 1100)),
    ("fig22_fbf_hybrid", (1300, 1100)),
    ("fig23_fbf_body_beta135", (1500, 1100)),
    ("fig24_straight_body_beta135", (1500, 1100)),
    ("fig25_circle_map", (900, 900)),
    ("fig26_circle_body", (1500, 1100)),
    ("fig27_circle_hybrid", (1300, 1100)),
    ("fig28_circle_binary_map", (900, 900)),
    ("fig29_circle_binary_body", (1500, 1100)),
    ("fig30_circle_binary_hybrid", (1300, 1100)),
];

/// Width and height from a PNG's IHDR chunk (an oracle independent of the
/// library's own `png_size`).
fn png_dimensions(path: &Path) -> (u32, u32) {
    let b = std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    assert!(
        b.len() > 1000 && b.starts_with(b"\x89PNG\r\n\x1a\n") && &b[12..16] == b"IHDR",
        "{} is not a PNG ({} bytes)",
        path.display(),
        b.len()
    );
    let word = |i: usize| u32::from_be_bytes(b[i..i + 4].try_into().expect("4 bytes"));
    (word(16), word(20))
}

fn assert_svg(path: &Path) {
    let text = read(path);
    assert!(
        text.len() > 1000 && text.contains("<svg") && text.trim_end().ends_with("</svg>"),
        "{} is not a complete SVG ({} bytes)",
        path.display(),
        text.len()
    );
}

/// `vdbench args…` in the workspace root with fontconfig pointed at a file
/// that does not exist: the embedded font must be all the drawing needs.
fn vdbench_without_fonts(args: &[&std::ffi::OsStr]) -> Run {
    Command::new(env!("CARGO_BIN_EXE_vdbench"))
        .args(args)
        .current_dir(root())
        .env("FONTCONFIG_FILE", "/nonexistent/fonts.conf")
        .env("FONTCONFIG_PATH", "/nonexistent")
        .env("XDG_DATA_DIRS", "/nonexistent")
        .output()
        .expect("the vdbench binary runs")
        .into()
}

#[test]
fn reproduce_writes_every_thesis_figure_at_its_size_without_system_fonts() {
    let dir = tempdir();
    let r = vdbench_without_fonts(&[
        "reproduce".as_ref(),
        "--part".as_ref(),
        "figures".as_ref(),
        "--out".as_ref(),
        dir.path().as_os_str(),
    ]);
    assert_ok(&r);
    let figures = dir.path().join("figures");
    for (stem, size) in EXPECTED {
        let png = figures.join(format!("{stem}.png"));
        assert_eq!(png_dimensions(&png), size, "{stem}");
        assert_svg(&figures.join(format!("{stem}.svg")));
    }
    // Exactly these files: nothing extra, no temporary leftovers.
    let mut names: Vec<String> = std::fs::read_dir(&figures)
        .expect("figures dir")
        .map(|e| e.expect("entry").file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    let mut want: Vec<String> = EXPECTED
        .iter()
        .flat_map(|(s, _)| [format!("{s}.png"), format!("{s}.svg")])
        .collect();
    want.sort();
    assert_eq!(names, want);
    // One progress line per figure on stderr, in order.
    let progress: Vec<&str> = r
        .stderr
        .lines()
        .filter(|l| l.contains("/23] fig"))
        .collect();
    assert_eq!(progress.len(), 23, "stderr:\n{}", r.stderr);
    for (line, (stem, _)) in progress.iter().zip(EXPECTED) {
        assert!(line.contains(stem), "{line} should name {stem}");
    }
    assert!(
        r.stdout.contains("wrote 23 figures (46 files)"),
        "{}",
        r.stdout
    );
}

#[test]
fn reproduce_is_deterministic_and_only_selects_figures() {
    let (a, b) = (tempdir(), tempdir());
    for d in [&a, &b] {
        let r = vdbench([
            "reproduce".as_ref(),
            "--only".as_ref(),
            "9,26".as_ref(),
            "--seed".as_ref(),
            "3".as_ref(),
            "--out".as_ref(),
            d.path().as_os_str(),
        ]);
        assert_ok(&r);
        assert!(r.stdout.contains("wrote 2 figures"), "{}", r.stdout);
    }
    for stem in ["fig09_gain_profile", "fig26_circle_body"] {
        for ext in ["png", "svg"] {
            let f = format!("figures/{stem}.{ext}");
            let (x, y) = (
                std::fs::read(a.path().join(&f)).expect("first run"),
                std::fs::read(b.path().join(&f)).expect("second run"),
            );
            assert!(x == y, "{f} differs between two runs with the same seed");
        }
    }
    let n = std::fs::read_dir(a.path().join("figures"))
        .expect("dir")
        .count();
    assert_eq!(n, 4, "--only 9,26 writes two figures");
    // The caption names the seed (SVG text is searchable).
    let svg = read(&a.path().join("figures/fig26_circle_body.svg"));
    assert!(
        svg.contains("seed 3") && svg.contains("β = 1.35"),
        "caption missing"
    );
}

#[test]
fn reproduce_rejects_an_unknown_figure_number() {
    let dir = tempdir();
    let r = vdbench([
        "reproduce".as_ref(),
        "--only".as_ref(),
        "12,10".as_ref(),
        "--out".as_ref(),
        dir.path().as_os_str(),
    ]);
    let err = assert_fails(&r, 2);
    assert!(err.contains("no reproducible thesis figure 10"), "{err}");
    assert!(!dir.path().join("figures").exists(), "nothing is written");
}

#[test]
fn reproduce_refuses_only_with_the_sweeps_part() {
    let dir = tempdir();
    let r = vdbench([
        "reproduce".as_ref(),
        "--part".as_ref(),
        "sweeps".as_ref(),
        "--only".as_ref(),
        "12".as_ref(),
        "--out".as_ref(),
        dir.path().as_os_str(),
    ]);
    let err = assert_fails(&r, 2);
    assert!(
        err.contains("--only") && err.contains("--part sweeps"),
        "{err}"
    );
}

#[test]
fn run_plot_draws_the_three_figures_of_the_run() {
    let dir = tempdir();
    let r = vdbench_without_fonts(&[
        "run".as_ref(),
        scenario("circle.toml").as_os_str(),
        "--estimators".as_ref(),
        "cascade,ins-ekf".as_ref(),
        "--plot".as_ref(),
        "--out".as_ref(),
        dir.path().as_os_str(),
    ]);
    assert_ok(&r);
    let figs = dir.path().join("figures");
    for (stem, size) in [
        ("map", (900, 900)),
        ("body_states", (1500, 1100)),
        ("hybrid_states", (1300, 1100)),
    ] {
        assert_eq!(
            png_dimensions(&figs.join(format!("{stem}.png"))),
            size,
            "{stem}"
        );
        assert_svg(&figs.join(format!("{stem}.svg")));
    }
}

#[test]
fn run_plot_without_the_cascade_is_an_error_naming_it() {
    let dir = tempdir();
    let r = vdbench([
        "run".as_ref(),
        scenario("straight.toml").as_os_str(),
        "--estimators".as_ref(),
        "ins-ekf".as_ref(),
        "--plot".as_ref(),
        "--out".as_ref(),
        dir.path().as_os_str(),
    ]);
    let err = assert_fails(&r, 2);
    assert!(err.contains("--plot") && err.contains("cascade"), "{err}");
}
