//! Trajectory files as `vdbench score` reads them: TUM (`t x y z qx qy qz
//! qw`, `#` comments, as evo reads it; the heading is the quaternion's yaw),
//! vdbench's `estimates/<name>.csv`, or any CSV whose header names estimate
//! columns ([`EstimateColumns`]: at least `t_s,x_m,y_m`), and truth tracks
//! (a run's `truth.csv`, a truth CSV, or TUM). Left-out columns are NaN.
//! Errors name the file and line.

use std::path::{Path, PathBuf};

use vdbench_types::portable;
use vdbench_types::{Estimate, Trace, TruthSample};

use crate::EstimateColumns;

/// A trajectory or truth file that cannot be read.
#[derive(Debug, thiserror::Error)]
pub enum TrajectoryError {
    /// The file cannot be read.
    #[error("reading {}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The IO error.
        source: std::io::Error,
    },
    /// A malformed line (the user's input: exit status 2 in the CLI).
    #[error("{}:{line}: {message}", path.display())]
    Malformed {
        /// The file.
        path: PathBuf,
        /// 1-based line.
        line: usize,
        /// What is wrong, with the value.
        message: String,
    },
}

type Result<T> = std::result::Result<T, TrajectoryError>;

/// A file's content with its name, for positioned errors.
fn read(path: &Path) -> Result<String> {
    std::fs::read_to_string(path).map_err(|source| TrajectoryError::Io {
        path: path.to_path_buf(),
        source,
    })
}

fn bad(path: &Path, line: usize, msg: impl std::fmt::Display) -> TrajectoryError {
    TrajectoryError::Malformed {
        path: path.to_path_buf(),
        line,
        message: msg.to_string(),
    }
}

/// Whether `text` is a TUM file: its first data line has 8 numbers separated by blanks.
pub fn looks_like_tum(text: &str) -> bool {
    text.lines()
        .map(str::trim)
        .find(|l| !l.is_empty() && !l.starts_with('#'))
        .is_some_and(|l| {
            let f: Vec<&str> = l.split_whitespace().collect();
            f.len() == 8 && f.iter().all(|v| v.parse::<f64>().is_ok())
        })
}

/// `(t, x, y, yaw)` of every TUM pose.
pub fn parse_tum(path: &Path, text: &str) -> Result<Vec<(f64, f64, f64, f64)>> {
    let mut out = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let l = line.trim();
        if l.is_empty() || l.starts_with('#') {
            continue;
        }
        let f: Vec<&str> = l.split_whitespace().collect();
        if f.len() != 8 {
            return Err(bad(
                path,
                i + 1,
                format!(
                    "a TUM line has 8 fields `t x y z qx qy qz qw`, found {}",
                    f.len()
                ),
            ));
        }
        let mut v = [0.0f64; 8];
        for (k, s) in f.iter().enumerate() {
            v[k] = s.parse().map_err(|_| {
                bad(
                    path,
                    i + 1,
                    format!("column {}: `{s}` is not a number", k + 1),
                )
            })?;
        }
        let [t, x, y, _z, qx, qy, qz, qw] = v;
        // Yaw of the unit quaternion (ZYX convention, as evo's planar view).
        let yaw = portable::atan2(2.0 * (qw * qz + qx * qy), 1.0 - 2.0 * (qy * qy + qz * qz));
        out.push((t, x, y, yaw));
    }
    Ok(out)
}

/// The estimates of a trajectory file (TUM, vdbench's estimate CSV or a
/// minimal CSV) with their diagnostics (`z_v_*` columns), and whether it
/// said which iterations were fresh.
pub fn read_estimates(path: &Path) -> Result<(Trace, bool)> {
    let text = read(path)?;
    let tum = path.extension().is_some_and(|e| e == "tum") || looks_like_tum(&text);
    if tum {
        let poses = parse_tum(path, &text)?;
        let est = poses
            .into_iter()
            .map(|(t, x, y, psi)| {
                let mut e = Estimate::nan(t);
                (e.x_m, e.y_m, e.psi_rad) = (x, y, psi);
                e
            })
            .collect::<Vec<_>>();
        return Ok((est.into(), false));
    }
    let mut lines = text.lines().enumerate();
    let (_, header) = lines
        .next()
        .ok_or_else(|| bad(path, 1, "the file is empty"))?;
    let cols = EstimateColumns::parse(header).map_err(|e| bad(path, 1, e))?;
    let mut out = Trace::default();
    for (i, line) in lines {
        if line.trim().is_empty() {
            continue;
        }
        // NaN passes through (a diverged estimator must not look good).
        if let Some((e, d)) = cols
            .parse_row(line, false)
            .map_err(|e| bad(path, i + 1, e))?
        {
            out.push(&e, d.as_ref());
        }
    }
    Ok((out, cols.has_fresh_gnss()))
}

/// Rows of a CSV with a header, as the values of the `wanted` columns
/// (NaN for a wanted column the file lacks; `required` ones must exist).
pub fn read_columns(path: &Path, wanted: &[&str], required: usize) -> Result<Vec<Vec<f64>>> {
    let text = read(path)?;
    let mut lines = text.lines().enumerate();
    let (_, header) = lines
        .next()
        .ok_or_else(|| bad(path, 1, "the file is empty"))?;
    let names: Vec<&str> = header.split(',').map(str::trim).collect();
    let idx: Vec<Option<usize>> = wanted
        .iter()
        .map(|w| names.iter().position(|n| n == w))
        .collect();
    for (w, i) in wanted.iter().zip(&idx).take(required) {
        if i.is_none() {
            return Err(bad(path, 1, format!("the header lacks the column `{w}`")));
        }
    }
    let mut rows = Vec::new();
    for (n, line) in lines {
        if line.trim().is_empty() {
            continue;
        }
        let f: Vec<&str> = line.split(',').map(str::trim).collect();
        if f.len() != names.len() {
            return Err(bad(
                path,
                n + 1,
                format!("{} fields, the header has {}", f.len(), names.len()),
            ));
        }
        let mut row = Vec::with_capacity(wanted.len());
        for (w, i) in wanted.iter().zip(&idx) {
            row.push(match i {
                None => f64::NAN,
                Some(i) => f[*i].parse().map_err(|_| {
                    bad(
                        path,
                        n + 1,
                        format!("column {} `{w}`: `{}` is not a number", i + 1, f[*i]),
                    )
                })?,
            });
        }
        rows.push(row);
    }
    Ok(rows)
}

/// The truth track of `path` (a run or replay output directory, a truth CSV
/// or a TUM file) and the default GNSS file beside it (`gnss.csv` of a
/// directory).
pub fn read_truth(path: &Path) -> Result<(Vec<TruthSample>, Option<PathBuf>)> {
    let (file, gnss) = if path.is_dir() {
        let g = path.join("gnss.csv");
        (path.join("truth.csv"), g.exists().then_some(g))
    } else {
        (path.to_path_buf(), None)
    };
    let text = read(&file)?;
    if file.extension().is_some_and(|e| e == "tum") || looks_like_tum(&text) {
        let truth = parse_tum(&file, &text)?
            .into_iter()
            .map(|(t_s, x_m, y_m, psi_rad)| {
                let n = f64::NAN;
                TruthSample {
                    t_s,
                    x_m,
                    y_m,
                    psi_rad,
                    u_mps: n,
                    v_mps: n,
                    r_radps: n,
                    ax_mps2: n,
                    ay_mps2: n,
                }
            })
            .collect();
        return Ok((truth, gnss));
    }
    let cols = [
        "t_s", "x_m", "y_m", "psi_rad", "u_mps", "v_mps", "r_radps", "ax_mps2", "ay_mps2",
    ];
    let rows = read_columns(&file, &cols, 3)?;
    let truth = rows
        .into_iter()
        .map(|r| TruthSample {
            t_s: r[0],
            x_m: r[1],
            y_m: r[2],
            psi_rad: r[3],
            u_mps: r[4],
            v_mps: r[5],
            r_radps: r[6],
            ax_mps2: r[7],
            ay_mps2: r[8],
        })
        .collect();
    Ok((truth, gnss))
}

/// The GNSS fixes of a run's or replay's `gnss.csv` (`t_s,x_m,y_m`), as
/// position-only fixes: what `vdbench score` derives fresh iterations from.
pub fn read_gnss_positions(path: &Path) -> Result<Vec<vdbench_types::GnssFix>> {
    Ok(read_columns(path, &["t_s", "x_m", "y_m"], 3)?
        .into_iter()
        .map(|r| vdbench_types::GnssFix::position(r[0], r[1], r[2]))
        .collect())
}

/// The IMU sample times of a run or replay directory (its `imu.csv`: every
/// sample asked for an estimate), the grid coverage is judged on; `None`
/// when `dir` is not a directory or has no `imu.csv`.
pub fn imu_times(dir: &Path) -> Result<Option<Vec<f64>>> {
    let imu_csv = dir.join("imu.csv");
    if !(dir.is_dir() && imu_csv.exists()) {
        return Ok(None);
    }
    Ok(Some(
        read_columns(&imu_csv, &["t_s"], 1)?
            .into_iter()
            .map(|r| r[0])
            .collect(),
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tum_detection_and_yaw() {
        assert!(looks_like_tum("# t x y z qx qy qz qw\n0 1 2 0 0 0 0 1\n"));
        assert!(!looks_like_tum("t_s,x_m,y_m\n0,1,2\n"));
        let half = std::f64::consts::FRAC_PI_4; // ψ = 90°: qz = qw = sin 45°
        let text = format!(
            "0.5 1 2 0 0 0 {} {}\n",
            portable::sin(half),
            portable::cos(half)
        );
        let p = parse_tum(Path::new("a.tum"), &text).unwrap();
        assert_eq!(p.len(), 1);
        assert!((p[0].3 - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
        let e = parse_tum(Path::new("a.tum"), "0 1 2 3\n").unwrap_err();
        assert!(
            e.to_string().contains("a.tum:1: a TUM line has 8 fields"),
            "{e}"
        );
    }
}
