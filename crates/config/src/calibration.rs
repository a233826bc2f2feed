//! The robot's calibration file (`calibration.toml` beside a replay log,
//! or `--calibration FILE`): read and checked here, in the file layer; the
//! log flags of `vdbench replay` and `tune --replay` take the mount and the
//! IMU noise file it states where their own flags leave them out.

use std::path::{Path, PathBuf};

use vdbench_types::UsageError;

/// The name of the calibration file `vdbench replay` reads beside a log.
pub const CALIBRATION_FILE: &str = "calibration.toml";

/// A robot's calibration as its user states it (`calibration.toml` beside
/// the log, or `--calibration FILE`); every key optional, a flag given on
/// the command line wins. The IMU's lever arm is not a key: no estimator
/// here models one, so stating it would change nothing.
#[derive(Debug, Clone, Default, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Calibration {
    /// The IMU's orientation on the vehicle, roll, pitch, yaw [°]
    /// (`--imu-mount-rpy-deg`).
    pub imu_mount_rpy_deg: Option<[f64; 3]>,
    /// A Kalibr `imu.yaml` with the IMU's noise (`--imu-yaml`), relative to
    /// the calibration file.
    pub imu_noise: Option<PathBuf>,
}

/// The calibration file to read: `--calibration`, else `calibration.toml`
/// beside the log; None when neither exists.
pub fn calibration(
    log: &Path,
    flag: Option<&Path>,
) -> Result<Option<(PathBuf, Calibration)>, UsageError> {
    let Some(path) = flag
        .map(Path::to_path_buf)
        .or_else(|| vdbench_replay::beside_log(log, CALIBRATION_FILE))
    else {
        return Ok(None);
    };
    let text = std::fs::read_to_string(&path)
        .map_err(|e| UsageError(format!("{}: cannot read: {e}", path.display())))?;
    let mut c: Calibration =
        toml::from_str(&text).map_err(|e| UsageError(format!("{}: {e}", path.display())))?;
    if let Some(rpy) = c.imu_mount_rpy_deg {
        if let Some(v) = rpy.iter().find(|v| !(v.is_finite() && v.abs() <= 360.0)) {
            return Err(UsageError(format!(
                "{}: imu_mount_rpy_deg: {v} is not an angle in [−360, 360]°",
                path.display()
            )));
        }
    }
    if let Some(n) = c.imu_noise.take() {
        let base = path.parent().unwrap_or_else(|| Path::new("."));
        c.imu_noise = Some(if n.is_absolute() { n } else { base.join(n) });
    }
    Ok(Some((path, c)))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn calibration_keys_and_errors() {
        let dir = tempfile::tempdir().unwrap();
        let f = dir.path().join(CALIBRATION_FILE);
        std::fs::write(
            &f,
            "imu_mount_rpy_deg = [0.0, 0.0, 180.0]\nimu_noise = \"imu.yaml\"\n",
        )
        .unwrap();
        let (p, c) = calibration(dir.path(), None).unwrap().unwrap();
        assert_eq!(p, f);
        assert_eq!(c.imu_mount_rpy_deg, Some([0.0, 0.0, 180.0]));
        assert_eq!(c.imu_noise, Some(dir.path().join("imu.yaml")));
        std::fs::write(&f, "lever_arm_m = [0.1, 0.0, 0.0]\n").unwrap();
        let e = calibration(dir.path(), None).unwrap_err().to_string();
        assert!(
            e.contains("calibration.toml") && e.contains("lever_arm_m"),
            "{e}"
        );
        assert!(e.contains("line 1"), "{e}");
        std::fs::write(&f, "imu_mount_rpy_deg = [0.0, 0.0, 1e9]\n").unwrap();
        let e = calibration(dir.path(), None).unwrap_err().to_string();
        assert!(
            e.contains("imu_mount_rpy_deg") && e.contains("1000000000"),
            "{e}"
        );
        let empty = tempfile::tempdir().unwrap();
        assert!(calibration(empty.path(), None).unwrap().is_none());
    }
}
