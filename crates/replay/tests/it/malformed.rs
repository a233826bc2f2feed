//! Every malformed input gives a typed error naming the file and line — no panic.

use std::fs;
use std::path::Path;

use vdbench_replay::{load_drive, FrontEndOptions, ReplayError};

const GNSS_OK: &str = "t_s,lat_deg,lon_deg,height_m\n0,40.0,-105.0,1600\n1,40.00001,-105.0,1600\n2,40.00002,-105.0,1600\n";
const IMU_OK: &str = "t_s,ax_mps2,ay_mps2,az_mps2,gx_radps,gy_radps,gz_radps\n0,0,0,9.8,0,0,0\n0.5,0,0,9.8,0,0,0\n1,0,0,9.8,0,0,0\n";

fn write_log(dir: &Path, gnss: &str, imu: &str) {
    fs::write(dir.join("gnss.csv"), gnss).unwrap();
    fs::write(dir.join("imu.csv"), imu).unwrap();
}

fn load(gnss: &str, imu: &str) -> ReplayError {
    let dir = tempfile::tempdir().unwrap();
    write_log(dir.path(), gnss, imu);
    let opts = FrontEndOptions::default();
    let err = load_drive(dir.path(), &opts).expect_err("malformed input must fail");
    // Every message names the file.
    let msg = err.to_string();
    assert!(
        msg.contains(".csv"),
        "message does not name the file: {msg}"
    );
    err
}

fn file_name(p: &Path) -> String {
    p.file_name().unwrap().to_string_lossy().into_owned()
}

#[test]
fn missing_column_names_file_header_line_and_column() {
    let imu = IMU_OK.replace("ay_mps2,", "");
    let imu: String = imu
        .lines()
        .enumerate()
        .map(|(i, l)| {
            if i == 0 {
                format!("{l}\n")
            } else {
                // Drop the second value so the rows still match the header.
                let mut f: Vec<&str> = l.split(',').collect();
                f.remove(2);
                format!("{}\n", f.join(","))
            }
        })
        .collect();
    match load(GNSS_OK, &imu) {
        ReplayError::MissingColumn {
            file, line, column, ..
        } => {
            assert_eq!(file_name(&file), "imu.csv");
            assert_eq!(line, 1);
            assert_eq!(column, "ay_mps2");
        }
        other => panic!("{other:?}"),
    }
    // No position columns at all: the alternatives are named.
    match load("t_s,foo\n0,1\n", IMU_OK) {
        ReplayError::MissingColumn { file, column, .. } => {
            assert_eq!(file_name(&file), "gnss.csv");
            assert_eq!(column, "lat_deg,lon_deg | x_m,y_m");
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn non_numeric_cell() {
    let gnss = GNSS_OK.replace("40.00001", "4O.00001");
    let err = load(&gnss, IMU_OK);
    assert!(err.to_string().contains("gnss.csv:3:"), "{err}");
    match err {
        ReplayError::NonNumeric {
            line, column, cell, ..
        } => {
            assert_eq!(
                (line, column.as_str(), cell.as_str()),
                (3, "lat_deg", "4O.00001")
            );
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn time_going_backwards() {
    let imu = IMU_OK.replace("\n1,0,0", "\n0.25,0,0");
    match load(GNSS_OK, &imu) {
        ReplayError::TimeBackwards {
            file,
            line,
            t_s,
            previous_t_s,
        } => {
            assert_eq!(file_name(&file), "imu.csv");
            assert_eq!((line, t_s, previous_t_s), (4, 0.25, 0.5));
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn empty_files() {
    for gnss in ["", "\n\n", "# only a comment\n", "t_s,lat_deg,lon_deg\n"] {
        match load(gnss, IMU_OK) {
            ReplayError::EmptyFile { file, .. } => assert_eq!(file_name(&file), "gnss.csv"),
            other => panic!("{gnss:?}: {other:?}"),
        }
    }
}

#[test]
fn nan_time_and_nan_value() {
    let imu = IMU_OK.replace("\n0.5,0,0", "\nNaN,0,0");
    match load(GNSS_OK, &imu) {
        ReplayError::NonFinite {
            file,
            line,
            column,
            value,
        } => {
            assert_eq!(file_name(&file), "imu.csv");
            assert_eq!((line, column.as_str()), (3, "t_s"));
            assert!(value.is_nan());
        }
        other => panic!("{other:?}"),
    }
    let imu = IMU_OK.replace("\n1,0,0,9.8", "\n1,0,0,inf");
    assert!(matches!(
        load(GNSS_OK, &imu),
        ReplayError::NonFinite { line: 4, ref column, .. } if column == "az_mps2"
    ));
}

#[test]
fn latitude_out_of_range() {
    let gnss = GNSS_OK.replace("\n1,40.00001", "\n1,140.00001");
    assert!(matches!(
        load(&gnss, IMU_OK),
        ReplayError::InvalidValue { line: 3, ref column, .. } if column == "lat_deg"
    ));
}

#[test]
fn wrong_field_count() {
    let gnss = GNSS_OK.replace("\n1,40.00001,-105.0,1600", "\n1,40.00001,-105.0");
    assert!(matches!(
        load(&gnss, IMU_OK),
        ReplayError::MalformedRow { line: 3, .. }
    ));
}

#[test]
fn no_log_in_directory() {
    let dir = tempfile::tempdir().unwrap();
    fs::write(dir.path().join("notes.txt"), "hello").unwrap();
    match load_drive(dir.path(), &FrontEndOptions::default()) {
        Err(ReplayError::UnknownFormat { .. }) => {}
        other => panic!("{other:?}"),
    }
    let missing = dir.path().join("nope");
    assert!(matches!(
        load_drive(&missing, &FrontEndOptions::default()),
        Err(ReplayError::Io { .. })
    ));
}

/// A small RTKLIB trio; `edit` breaks one file.
fn rtklib_trio(dir: &Path, pos: &str, imu: &str, tag: &[u8]) {
    fs::write(dir.join("sol.pos"), pos).unwrap();
    fs::write(dir.join("imu.csv"), imu).unwrap();
    fs::write(dir.join("imu.csv.tag"), tag).unwrap();
}

fn tag(records: &[(u32, u32)]) -> Vec<u8> {
    let mut b = vec![0u8; 64];
    b[..20].copy_from_slice(b"TIMETAG RTKLIB demo5");
    b.extend_from_slice(&1_752_003_261u32.to_le_bytes());
    b.extend_from_slice(&0.854f64.to_le_bytes());
    for (t, f) in records {
        b.extend_from_slice(&t.to_le_bytes());
        b.extend_from_slice(&f.to_le_bytes());
    }
    b
}

const POS: &str = "%  GPST latitude(deg) longitude(deg) height(m) Q ns vn(m/s) ve(m/s) vu(m/s)\n\
2025/07/08 19:34:21.999 40.0966268 -105.1474483 1601.474 1 21 0 0 0\n\
2025/07/08 19:34:22.249 40.0966268 -105.1474483 1601.474 1 21 0 0 0\n";
const RAW: &str = "0.1,0,1,0,0,0,100\n0.1,0,1,0,0,0,110\n0.2,0,1,0,0,0,120\n0.3,0,1,0,0,0,130\n";

fn load_trio(pos: &str, imu: &str, tag_bytes: &[u8]) -> ReplayError {
    let dir = tempfile::tempdir().unwrap();
    rtklib_trio(dir.path(), pos, imu, tag_bytes);
    let opts = FrontEndOptions {
        level: vdbench_replay::LevelMode::None,
        gyro_bias: vdbench_replay::GyroBias::None,
        accel_scale: vdbench_replay::AccelScale::None,
        ..FrontEndOptions::default()
    };
    load_drive(dir.path(), &opts).expect_err("malformed input must fail")
}

#[test]
fn rtklib_trio_errors() {
    let good_tag = tag(&[(10, 20), (50, 80)]);
    match load_trio(&POS.replace(" Q ns", " ns"), RAW, &good_tag) {
        ReplayError::MissingColumn {
            file, line, column, ..
        } => {
            assert_eq!(
                (file_name(&file).as_str(), line, column.as_str()),
                ("sol.pos", 1, "Q")
            );
        }
        other => panic!("{other:?}"),
    }
    match load_trio(POS, &RAW.replace("0.2,0,1", "0.2,zz,1"), &good_tag) {
        ReplayError::NonNumeric {
            file, line, column, ..
        } => {
            assert_eq!(
                (file_name(&file).as_str(), line, column.as_str()),
                ("imu.csv", 3, "ay_g")
            );
        }
        other => panic!("{other:?}"),
    }
    match load_trio(POS, RAW, &good_tag[..70]) {
        ReplayError::BadTimeTag { file, .. } => assert_eq!(file_name(&file), "imu.csv.tag"),
        other => panic!("{other:?}"),
    }
    let pos_back = POS.replace("22.249", "21.249");
    let err = load_trio(&pos_back, RAW, &good_tag);
    assert!(err.to_string().contains("sol.pos:3:"), "{err}");
    assert!(matches!(err, ReplayError::TimeBackwards { line: 3, .. }));
}

#[test]
fn rtklib_trio_empty_capture() {
    let good_tag = tag(&[(10, 20), (50, 80)]);
    match load_trio(POS, "", &good_tag) {
        ReplayError::EmptyFile { file, .. } => assert_eq!(file_name(&file), "imu.csv"),
        other => panic!("{other}"),
    }
}

#[test]
fn invalid_options_are_named() {
    let dir = tempfile::tempdir().unwrap();
    write_log(dir.path(), GNSS_OK, IMU_OK);
    let opts = FrontEndOptions {
        imu_rate: vdbench_replay::ImuRate::BlockAverage { rate_hz: -1.0 },
        ..FrontEndOptions::default()
    };
    match load_drive(dir.path(), &opts) {
        Err(ReplayError::InvalidParameter { field, .. }) => assert_eq!(field, "imu_rate"),
        other => panic!("{other:?}"),
    }
    let opts = FrontEndOptions {
        max_duration_s: Some(f64::NAN),
        ..FrontEndOptions::default()
    };
    assert!(matches!(
        load_drive(dir.path(), &opts),
        Err(ReplayError::InvalidParameter { .. })
    ));
}
