//! What the documented CSV format accepts and refuses: BOM and quoted
//! fields read; non-finite and impossible values (psi_rad included) refused
//! with file:line:column; a reference that cannot score the replay refused
//! by the scorer ([`reference_truth`]) — the front end never reads it;
//! every estimate inside the reference scored.

use std::fmt::Write as _;
use std::fs;
use std::path::Path;

use vdbench_replay::{
    load_drive, reference_at_imu_times, reference_truth, AlignParams, FrontEndOptions, MountYaw,
    ReplayData, ReplayError,
};
use vdbench_types::TruthSample;

/// A 20 s planar log in local x/y: IMU at 50 Hz (ax, ay, r, psi), GNSS at
/// 5 Hz, standing 8 s then driving east at 2 m/s; the reference at 4 Hz
/// from `ref_from` to `ref_to` [s], off the IMU's grid by 0.07 s.
fn write(dir: &Path, ref_from: f64, ref_to: f64) {
    let x = |t: f64| if t < 8.0 { 0.0 } else { 2.0 * (t - 8.0) };
    let mut imu = String::from("t_s,ax_mps2,ay_mps2,r_radps,psi_rad\n");
    for k in 0..=1000 {
        let t = k as f64 * 0.02;
        writeln!(imu, "{t},0,0,0,0").unwrap();
    }
    let mut gnss = String::from("t_s,x_m,y_m\n");
    for k in 0..=100 {
        let t = k as f64 * 0.2;
        writeln!(gnss, "{t},{},0", x(t)).unwrap();
    }
    let mut refe = String::from("t_s,x_m,y_m\n");
    let mut t = ref_from;
    while t <= ref_to + 1e-9 {
        writeln!(refe, "{t},{},0", x(t)).unwrap();
        t += 0.25;
    }
    fs::write(dir.join("imu.csv"), imu).unwrap();
    fs::write(dir.join("gnss.csv"), gnss).unwrap();
    fs::write(dir.join("reference.csv"), refe).unwrap();
}

fn opts() -> FrontEndOptions {
    FrontEndOptions {
        // The log's IMU reads zero force throughout (it does not see the
        // start at 8 s): no mount yaw can be aligned from it.
        mount_yaw: MountYaw::Fixed(AlignParams::default()),
        ..FrontEndOptions::default()
    }
}

/// The front end's output and the reference as the scorer sees it.
fn load_scored(dir: &Path) -> Result<(ReplayData, Vec<TruthSample>), ReplayError> {
    let o = opts();
    let (data, reference) = load_drive(dir, &o)?;
    let reference = reference.expect("the log has a reference.csv");
    let truth = reference_truth(&reference, &data, &o)?;
    Ok((data, truth))
}

/// Replaces the cell of `column` on data row `row` (0-based) of `file`.
fn set_cell(dir: &Path, file: &str, row: usize, column: &str, value: &str) {
    let p = dir.join(file);
    let text = fs::read_to_string(&p).unwrap();
    let mut lines: Vec<String> = text.lines().map(str::to_owned).collect();
    let col = lines[0].split(',').position(|c| c == column).unwrap();
    let mut cells: Vec<String> = lines[row + 1].split(',').map(str::to_owned).collect();
    cells[col] = value.to_owned();
    lines[row + 1] = cells.join(",");
    fs::write(&p, lines.join("\n") + "\n").unwrap();
}

#[test]
fn every_estimate_inside_the_reference_is_scored() {
    let dir = tempfile::tempdir().unwrap();
    // The reference starts before and ends after the replay, off its grid.
    write(dir.path(), -0.18, 20.07);
    let (d, truth) = load_scored(dir.path()).unwrap();
    assert!(!d.imu.is_empty());
    assert_eq!(reference_at_imu_times(&truth, &d.imu).len(), d.imu.len());
    assert_eq!(truth.first().unwrap().t_s, 0.0);
    assert!((truth.last().unwrap().t_s - 20.0).abs() < 1e-9);
}

#[test]
fn a_reference_that_cannot_score_the_replay_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    // One row.
    write(dir.path(), 5.0, 5.0);
    // The front end runs without reading the reference (issue 22) …
    let (data, _) = load_drive(dir.path(), &opts()).unwrap();
    assert!(!data.imu.is_empty());
    // … the scorer refuses it.
    let err = load_scored(dir.path()).unwrap_err();
    let msg = err.to_string();
    println!("{msg}");
    assert!(
        matches!(err, ReplayError::ReferenceCoverage { percent, .. } if percent == 0.0),
        "{msg}"
    );
    assert!(
        msg.contains("reference.csv") && msg.contains("0.000–20.000 s"),
        "{msg}"
    );
    // Half the span: both spans named.
    write(dir.path(), 0.0, 10.0);
    let msg = load_scored(dir.path()).unwrap_err().to_string();
    assert!(
        msg.contains("0.000–10.000 s") && msg.contains("50.0 %"),
        "{msg}"
    );
    // 95 % is enough.
    write(dir.path(), 0.0, 19.0);
    load_scored(dir.path()).unwrap();
}

#[test]
fn non_finite_and_impossible_values_are_refused_with_file_line_column() {
    for (file, column, value) in [
        ("imu.csv", "psi_rad", "nan"),
        ("imu.csv", "psi_rad", "inf"),
        ("imu.csv", "psi_rad", "1e308"),
        ("imu.csv", "ax_mps2", "-1e308"),
        ("reference.csv", "x_m", "NaN"),
        ("gnss.csv", "y_m", "1e30"),
    ] {
        let dir = tempfile::tempdir().unwrap();
        write(dir.path(), 0.0, 20.0);
        set_cell(dir.path(), file, 1, column, value);
        let err = load_drive(dir.path(), &opts()).unwrap_err();
        let msg = err.to_string();
        // Data row 1 is line 3 (the header is line 1).
        assert!(
            msg.contains(&format!("{file}:3: column `{column}`")),
            "{file} {column}={value}: {msg}"
        );
        assert!(
            matches!(
                err,
                ReplayError::NonFinite { line: 3, .. } | ReplayError::InvalidValue { line: 3, .. }
            ),
            "{msg}"
        );
    }
    // psi_rad in reference.csv too.
    let dir = tempfile::tempdir().unwrap();
    write(dir.path(), 0.0, 20.0);
    let p = dir.path().join("reference.csv");
    let text = fs::read_to_string(&p)
        .unwrap()
        .replace("t_s,x_m,y_m", "t_s,x_m,y_m,psi_rad");
    let text: String = text
        .lines()
        .enumerate()
        .map(|(i, l)| match i {
            0 => format!("{l}\n"),
            2 => format!("{l},inf\n"),
            _ => format!("{l},0\n"),
        })
        .collect();
    fs::write(&p, text).unwrap();
    let msg = load_drive(dir.path(), &opts()).unwrap_err().to_string();
    assert!(msg.contains("reference.csv:3: column `psi_rad`"), "{msg}");
}

#[test]
fn a_bom_and_quoted_fields_are_read() {
    let dir = tempfile::tempdir().unwrap();
    write(dir.path(), 0.0, 20.0);
    let plain = load_scored(dir.path()).unwrap();
    for name in ["imu.csv", "gnss.csv", "reference.csv"] {
        let p = dir.path().join(name);
        let text = fs::read_to_string(&p).unwrap();
        // Quote every field, as spreadsheets export, and prepend a BOM.
        let quoted: String = text
            .lines()
            .map(|l| {
                let q: Vec<String> = l.split(',').map(|c| format!("\"{c}\"")).collect();
                q.join(",") + "\r\n"
            })
            .collect();
        fs::write(&p, format!("\u{feff}{quoted}")).unwrap();
    }
    let quoted = load_scored(dir.path()).unwrap();
    // Debug text: NaN headings compare unequal with ==.
    let text = |(d, truth): &(ReplayData, Vec<TruthSample>)| {
        format!(
            "{:?} {:?} {:?} {:?}",
            d.imu, d.imu_before_start, d.gnss, truth
        )
    };
    assert!(
        text(&plain) == text(&quoted),
        "the quoted log reads differently"
    );
}
