//! The line protocol, version [`PROTOCOL_VERSION`] (docs/PROTOCOL.md is the
//! specification; this module writes what it describes).
//!
//! vdbench → process (stdin): a header of `key=value` lines opened by
//! `vdbench-protocol 1` and closed by `end_header`, then one line per sensor
//! sample in time order: `g,t_s,x_m,y_m` for a GNSS fix and
//! `i,t_s,psi_rad,r_radps,ax_mps2,ay_mps2` for an IMU sample; end of input
//! is end of the run. Process → vdbench (stdout): one header line of
//! estimate columns ([`crate::columns`]), then one row per `i` line, in order.
//!
//! Numbers are written in shortest round-trip form (`0.1`, `2.0`, `1e-300`,
//! `NaN`; the `ryu` algorithm), so a reader that parses them as IEEE doubles
//! gets the very bits vdbench has.

use vdbench_estimator::{RunInfo, SensorNoise};
use vdbench_types::{GnssFix, ImuSample};

/// The protocol version in the first header line.
pub const PROTOCOL_VERSION: u32 = 1;

/// Columns of a `g` line after the tag.
pub const GNSS_COLUMNS: &str = "t_s,x_m,y_m";
/// Columns of an `i` line after the tag.
pub const IMU_COLUMNS: &str = "t_s,psi_rad,r_radps,ax_mps2,ay_mps2";

/// The header: protocol version, run, assumed sensor noise and rates, line
/// layouts. `scenario` has its line breaks replaced by spaces.
pub fn header(noise: &SensorNoise, run: &RunInfo) -> String {
    // The noise values use Display (`2.5`, `20`): they are never tiny.
    let seed = run
        .seed
        .map_or_else(|| "none".to_string(), |s| s.to_string());
    let scenario = run.scenario.replace(['\n', '\r'], " ");
    format!(
        "vdbench-protocol {PROTOCOL_VERSION}\n\
         scenario={scenario}\n\
         seed={seed}\n\
         gnss_sigma_m={}\n\
         gnss_rate_hz={}\n\
         heading_sigma_rad={}\n\
         gyro_sigma_radps={}\n\
         accel_sigma_mps2={}\n\
         imu_rate_hz={}\n\
         gnss_columns={GNSS_COLUMNS}\n\
         imu_columns={IMU_COLUMNS}\n\
         end_header\n",
        noise.gnss_sigma_m,
        noise.gnss_rate_hz,
        noise.heading_sigma_rad,
        noise.gyro_sigma_radps,
        noise.accel_sigma_mps2,
        noise.imu_rate_hz,
    )
}

/// Appends `x` in shortest round-trip form (`0.1`, `2.0`, `1e-300`, `NaN`, `inf`).
fn push_f64(buf: &mut Vec<u8>, fmt: &mut ryu::Buffer, x: f64) {
    buf.extend_from_slice(fmt.format(x).as_bytes());
}

/// Appends the line `tag,v0,v1,…\n` to `buf`.
fn push_line(buf: &mut Vec<u8>, tag: u8, values: &[f64]) {
    let mut fmt = ryu::Buffer::new();
    buf.push(tag);
    for &v in values {
        buf.push(b',');
        push_f64(buf, &mut fmt, v);
    }
    buf.push(b'\n');
}

/// Appends the `g` line of `fix` to `buf`.
pub fn write_gnss(buf: &mut Vec<u8>, fix: &GnssFix) {
    push_line(buf, b'g', &[fix.t_s, fix.x_m, fix.y_m]);
}

/// Appends the `i` line of `imu` to `buf` (`NaN` for an absent heading).
pub fn write_imu(buf: &mut Vec<u8>, imu: &ImuSample) {
    push_line(
        buf,
        b'i',
        &[imu.t_s, imu.psi_rad, imu.r_radps, imu.ax_mps2, imu.ay_mps2],
    );
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn header_names_version_seed_and_noise() {
        let run = RunInfo {
            scenario: "straight".into(),
            seed: Some(7),
        };
        let h = header(&SensorNoise::default(), &run);
        let lines: Vec<&str> = h.lines().collect();
        assert_eq!(lines[0], "vdbench-protocol 1");
        assert_eq!(lines[1], "scenario=straight");
        assert_eq!(lines[2], "seed=7");
        assert_eq!(lines[3], "gnss_sigma_m=2.5");
        assert_eq!(lines[8], "imu_rate_hz=20");
        assert_eq!(*lines.last().unwrap(), "end_header");
        let none = header(&SensorNoise::default(), &RunInfo::default());
        assert!(none.contains("\nseed=none\n"));
    }

    #[test]
    fn sensor_lines_round_trip_exactly() {
        let mut buf = Vec::new();
        write_gnss(&mut buf, &GnssFix::position(0.1, 1.0 / 3.0, -2.0));
        write_imu(
            &mut buf,
            &ImuSample {
                t_s: 0.05,
                psi_rad: f64::NAN,
                r_radps: 0.0,
                ax_mps2: 1e-300,
                ay_mps2: -0.5,
                imu3d: None,
            },
        );
        let text = String::from_utf8(buf).unwrap();
        assert_eq!(
            text,
            "g,0.1,0.3333333333333333,-2.0\ni,0.05,NaN,0.0,1e-300,-0.5\n"
        );
        let third: f64 = "0.3333333333333333".parse().unwrap();
        assert_eq!(third.to_bits(), (1.0f64 / 3.0).to_bits());
    }
}
