//! The robot's own receiver log in place of a log's GNSS (`--gnss-file`,
//! read by [`super::open_log`]) and the IMU's measured noise (a Kalibr
//! `imu.yaml`, as `vdbench allan` writes it) for es-ins.

use anyhow::Result;
use std::io::Read as _;
use std::path::{Path, PathBuf};
use vdbench_replay::allan::{read_kalibr_yaml, KalibrNoise};
use vdbench_replay::{logcsv, nmea, ubx, RawDrive};

use crate::estimators::NamedEstimator;
use crate::UsageError;

/// What a receiver file holds, by its content.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum ReceiverFormat {
    Ubx,
    Nmea,
    Csv,
}

fn receiver_format(path: &Path) -> Result<ReceiverFormat> {
    let mut head = [0u8; 4096];
    let n = std::fs::File::open(path)
        .and_then(|mut f| f.read(&mut head))
        .map_err(|e| UsageError(format!("--gnss-file {}: cannot read: {e}", path.display())))?;
    let head = &head[..n];
    // A u-blox stream also carries NMEA text: UBX first.
    Ok(if ubx::looks_like_ubx(head) {
        ReceiverFormat::Ubx
    } else if nmea::looks_like_nmea(head) {
        ReceiverFormat::Nmea
    } else {
        ReceiverFormat::Csv
    })
}

/// Replaces the log's GNSS by the receiver's fixes in `file` (u-blox UBX
/// NAV-PVT, NMEA GGA/RMC/VTG/GST, or the documented `gnss.csv` columns),
/// read as recorded. The log's own track becomes the reference when it had
/// no separate one (an RTKLIB `.pos` beside a receiver's raw stream).
///
/// The receiver's times (GPST) go onto the log's clock ([`RawDrive::clock`]):
/// as they are beside a GPST log, through UTC and the first header stamp
/// for a bag recorded on a wall clock, or by the stated
/// `time_offset_s` (log time = GPST + offset), which a log on a clock
/// unrelated to GPS time (simulation time, a CSV's `t_s`) needs. A
/// `gnss.csv` receiver file is on the log's clock already (plus the
/// offset when one is stated).
pub fn replace_gnss(raw: &mut RawDrive, file: &Path, time_offset_s: Option<f64>) -> Result<()> {
    let bad = |e: String| UsageError(format!("--gnss-file {}: {e}", file.display()));
    let format = receiver_format(file)?;
    let (mut records, mut notes) = match format {
        ReceiverFormat::Ubx => {
            let log =
                ubx::read_ubx(file, &ubx::UbxOptions::default()).map_err(|e| bad(e.to_string()))?;
            let notes = log.report.notes(file);
            (log.records, notes)
        }
        ReceiverFormat::Nmea => {
            let log = nmea::read_nmea(file, &nmea::NmeaOptions::default())
                .map_err(|e| bad(e.to_string()))?;
            let notes = log.report.notes(file);
            (log.records, notes)
        }
        ReceiverFormat::Csv => {
            let r = logcsv::read_positions(file).map_err(|e| bad(e.to_string()))?;
            let note = format!("{}: {} fixes (gnss.csv columns)", file.display(), r.len());
            (r, vec![note])
        }
    };
    if records.is_empty() {
        return Err(bad("no usable fix".into()).into());
    }
    notes.push(onto_log_clock(&mut records, format, raw, time_offset_s).map_err(bad)?);
    check_overlap(&records, raw, time_offset_s.is_some()).map_err(bad)?;
    let n = records.len();
    if raw.reference.is_none() {
        raw.reference = Some(std::mem::take(&mut raw.gnss));
        raw.notes.push(
            "the log's own position track is the reference (for the scorer only)".to_string(),
        );
    }
    raw.gnss = records;
    raw.notes.extend(notes);
    raw.notes.push(format!(
        "GNSS replaced by the receiver's own fixes in {} ({n} fixes, as recorded)",
        file.display()
    ));
    Ok(())
}

/// Moves the receiver's times onto the log's clock; returns the note.
fn onto_log_clock(
    records: &mut [vdbench_replay::PositionRecord],
    format: ReceiverFormat,
    raw: &RawDrive,
    time_offset_s: Option<f64>,
) -> Result<String, String> {
    match (format, time_offset_s) {
        (_, Some(offset_s)) => {
            for r in records.iter_mut() {
                r.t_s += offset_s;
            }
            Ok(format!(
                "receiver times: + {offset_s} s (--gnss-time-offset) onto the log's clock, {}",
                raw.clock.describe()
            ))
        }
        (ReceiverFormat::Csv, None) => {
            Ok("receiver times: the gnss.csv's t_s, on the log's clock as written".into())
        }
        (_, None) => {
            let clock = raw.clock;
            for r in records.iter_mut() {
                r.t_s = clock.from_gpst_s(r.t_s).ok_or_else(|| {
                    format!(
                        "its times are GPST, and the log's clock is {}: state how they relate with --gnss-time-offset SECONDS (log time = GPST + SECONDS)",
                        clock.describe()
                    )
                })?;
            }
            Ok(format!(
                "receiver times: GPST onto the log's clock, {}",
                clock.describe()
            ))
        }
    }
}

/// The receiver's fixes must overlap the IMU's span, or the clocks were
/// related wrongly.
fn check_overlap(
    records: &[vdbench_replay::PositionRecord],
    raw: &RawDrive,
    offset_stated: bool,
) -> Result<(), String> {
    let span = |t: &mut dyn Iterator<Item = f64>| {
        t.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
            (a.min(x), b.max(x))
        })
    };
    let (g0, g1) = span(&mut records.iter().map(|r| r.t_s));
    let (i0, i1) = span(&mut raw.imu.iter().map(|s| s.t_s));
    if raw.imu.is_empty() || (g0 <= i1 && g1 >= i0) {
        return Ok(());
    }
    let hint = if offset_stated {
        "check --gnss-time-offset"
    } else {
        "state --gnss-time-offset SECONDS (log time = receiver time + SECONDS)"
    };
    Err(format!(
        "its fixes span {g0:.3} … {g1:.3} s on the log's clock ({}), the IMU {i0:.3} … {i1:.3} s: they do not overlap; {hint}",
        raw.clock.describe()
    ))
}

/// The IMU noise file to use: `--imu-yaml`, else an `imu.yaml` beside the log.
pub fn imu_yaml(log: &Path, flag: Option<&Path>) -> Option<PathBuf> {
    flag.map(Path::to_path_buf)
        .or_else(|| beside_log(log, "imu.yaml"))
}

pub use vdbench_replay::beside_log;

/// Sets every es-ins's white-noise densities and bias random walks from
/// the Kalibr file; returns the provenance line.
pub fn apply_imu_yaml(estimators: &mut [NamedEstimator], path: &Path) -> Result<String> {
    let k: KalibrNoise =
        read_kalibr_yaml(path).map_err(|e| UsageError(format!("--imu-yaml: {e}")))?;
    for e in estimators.iter_mut() {
        if let vdbench_estimator::EstimatorConfig::EsIns(p) = &mut e.config {
            p.accel_noise_density_mps2_per_sqrt_hz = k.accelerometer_noise_density_mps2_rthz;
            p.gyro_noise_density_radps_per_sqrt_hz = k.gyroscope_noise_density_radps_rthz;
            p.accel_bias_rw_mps2_per_sqrt_s = k.accelerometer_random_walk_mps3_rthz;
            p.gyro_bias_rw_radps_per_sqrt_s = k.gyroscope_random_walk_radps2_rthz;
        }
    }
    Ok(format!(
        "es-ins IMU noise from {}: accel {:.3e} m/s²/√Hz (bias walk {:.3e}), gyro {:.3e} rad/s/√Hz (bias walk {:.3e})",
        path.display(),
        k.accelerometer_noise_density_mps2_rthz,
        k.accelerometer_random_walk_mps3_rthz,
        k.gyroscope_noise_density_radps_rthz,
        k.gyroscope_random_walk_radps2_rthz
    ))
}
