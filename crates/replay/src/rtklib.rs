//! RTKLIB importers: the `.pos` solution file, the `.tag` time-tag file and the
//! raw serial IMU capture it time-stamps (the rtklibexplorer GNSS_IMU layout).
//!
//! ## The `.tag` layout (RTKLIB `stream.c`, `openfile_`/`writefile`)
//!
//! ```text
//! bytes  0..60  "TIMETAG RTKLIB <version>", NUL padded
//! bytes 60..64  u32 LE  tick_f: the host's tickget() \[ms\] when the file opened
//! bytes 64..68  u32 LE  time:   gtime_t.time of the open, GPST seconds (unix-epoch style)
//! bytes 68..76  f64 LE  sec:    gtime_t.sec, the fraction of that second
//! then records  u32 LE  tick [ms since the open], u32 (or u64) LE fpos:
//!               the capture's byte length after each write
//! ```
//!
//! RTKLIB's own comment calls this "HEADER(60)+TICK(4)+TIME(12)": the start
//! time occupies bytes 64..76 (a 4-byte `time` and an 8-byte `sec`), not a
//! 16-byte `gtime_t`. The drive's tag confirms it: 301 132 bytes = 76 + 8 ×
//! 37 632 records, and the last record's fpos (2 530 622) equals the capture's
//! size with its original CRLF line ends.

use std::path::{Path, PathBuf};

use crate::records::{FixQuality, Position, PositionRecord};
use crate::table::check_time_order;
use crate::time::{parse_calendar, seconds_from_week_tow};
use crate::{geodesy, ReplayError};

/// Standard gravity, the unit of the raw accelerometer columns [m/s² per g].
pub const STANDARD_GRAVITY_MPS2: f64 = 9.806_65;

fn io_err(path: &Path) -> impl FnOnce(std::io::Error) -> ReplayError + '_ {
    move |source| ReplayError::Io {
        file: path.to_path_buf(),
        source,
    }
}

// ---------------------------------------------------------------- .pos ----

/// Reads an RTKLIB `.pos` solution (GPST; lat/lon/height in degrees or ECEF
/// x/y/z; time as `YYYY/MM/DD HH:MM:SS.sss` or GPS week + TOW). Columns are
/// found by name in the last `%` header line before the data.
pub fn read_pos(path: &Path) -> Result<Vec<PositionRecord>, ReplayError> {
    let text = std::fs::read_to_string(path).map_err(io_err(path))?;
    parse_pos(path, &text)
}

enum PosLayout {
    /// latitude(deg), longitude(deg), height(m).
    Geodetic([usize; 3]),
    /// x-ecef(m), y-ecef(m), z-ecef(m).
    Ecef([usize; 3]),
}

struct PosColumns {
    layout: PosLayout,
    q: usize,
    sdn: Option<usize>,
    sde: Option<usize>,
    vel: [Option<usize>; 3],
}

/// The column header, if this `%` line (`rest`, after the `%`) is it: the
/// `%` line whose first word is a time system followed by column names
/// (`%  GPST  latitude(deg) …`). Only GPST matches the IMU time tag.
fn header(
    file: &Path,
    line: u64,
    rest: &str,
) -> Result<Option<(Vec<String>, PosColumns)>, ReplayError> {
    let toks: Vec<&str> = rest.split_whitespace().collect();
    let is_header = toks.len() > 2
        && toks.iter().any(|t| {
            t.starts_with("latitude(") || t.starts_with("x-ecef(") || t.starts_with("e-baseline(")
        });
    if !is_header {
        return Ok(None);
    }
    if toks[0] != "GPST" {
        return Err(ReplayError::UnsupportedPos {
            file: file.to_path_buf(),
            line,
            detail: format!(
                "time system `{}` (only GPST matches the IMU time tag)",
                toks[0]
            ),
        });
    }
    let names: Vec<String> = toks[1..].iter().map(|t| (*t).to_owned()).collect();
    let c = pos_columns(file, line, &names)?;
    Ok(Some((names, c)))
}

/// A data row's GPST time from its first two fields: `YYYY/MM/DD
/// hh:mm:ss.sss` or `week tow`.
fn row_time(file: &Path, line: u64, a: &str, b: &str) -> Result<f64, ReplayError> {
    let bad = || ReplayError::NonNumeric {
        file: file.to_path_buf(),
        line,
        column: "GPST".into(),
        cell: format!("{a} {b}"),
    };
    if a.contains('/') {
        return parse_calendar(a, b).ok_or_else(bad);
    }
    let week = a.parse::<u32>().ok();
    let tow = b.parse::<f64>().ok().filter(|v| v.is_finite());
    match (week, tow) {
        (Some(w), Some(t)) => Ok(seconds_from_week_tow(w, t)),
        _ => Err(bad()),
    }
}

/// Parses `.pos` text (see [`read_pos`]); `path` only names the file in errors.
pub fn parse_pos(path: &Path, text: &str) -> Result<Vec<PositionRecord>, ReplayError> {
    let file: PathBuf = path.to_path_buf();
    let mut cols: Option<(u64, Vec<String>, PosColumns)> = None;
    let mut out = Vec::new();
    let mut prev_t = f64::NAN;
    for (i, raw) in text.lines().enumerate() {
        let line = i as u64 + 1;
        let s = raw.trim();
        if s.is_empty() {
            continue;
        }
        if let Some(rest) = s.strip_prefix('%') {
            if let Some((names, c)) = header(&file, line, rest)? {
                cols = Some((line, names, c));
            }
            continue;
        }
        let Some((_, names, c)) = &cols else {
            return Err(ReplayError::UnsupportedPos {
                file,
                line,
                detail: "data line before the `%  GPST …` column header".into(),
            });
        };
        let toks: Vec<&str> = s.split_whitespace().collect();
        if toks.len() < names.len() + 2 {
            return Err(ReplayError::MalformedRow {
                file,
                line,
                detail: format!(
                    "{} fields, the header needs {} (time takes two)",
                    toks.len(),
                    names.len() + 2
                ),
            });
        }
        let t_s = row_time(&file, line, toks[0], toks[1])?;
        check_time_order(&file, line, t_s, prev_t)?;
        prev_t = t_s;
        let vals = &toks[2..];
        let num = |idx: usize| -> Result<f64, ReplayError> {
            let cell = vals[idx];
            let v: f64 = cell.parse().map_err(|_| ReplayError::NonNumeric {
                file: file.clone(),
                line,
                column: names[idx].clone(),
                cell: cell.to_owned(),
            })?;
            if v.is_finite() {
                Ok(v)
            } else {
                Err(ReplayError::NonFinite {
                    file: file.clone(),
                    line,
                    column: names[idx].clone(),
                    value: v,
                })
            }
        };
        let opt =
            |idx: Option<usize>| -> Result<f64, ReplayError> { idx.map_or(Ok(f64::NAN), &num) };
        let position = match c.layout {
            PosLayout::Geodetic([la, lo, h]) => {
                Position::Geodetic(geodesy::Geodetic::from_degrees(num(la)?, num(lo)?, num(h)?))
            }
            PosLayout::Ecef([x, y, z]) => {
                Position::Geodetic(geodesy::geodetic_from_ecef([num(x)?, num(y)?, num(z)?]))
            }
        };
        let q = num(c.q)?;
        if q.fract() != 0.0 || !(0.0..=255.0).contains(&q) {
            return Err(ReplayError::InvalidValue {
                file,
                line,
                column: "Q".into(),
                value: q,
                allowed: "an integer 0..=255 (1 fix, 2 float, … 6 PPP)",
            });
        }
        let (sdn, sde) = (opt(c.sdn)?, opt(c.sde)?);
        out.push(PositionRecord {
            t_s,
            position,
            sigma_m: ((sdn * sdn + sde * sde) / 2.0).sqrt(),
            quality: Some(FixQuality::from_code(q as u8)),
            vel_enu_mps: [opt(c.vel[0])?, opt(c.vel[1])?, opt(c.vel[2])?],
            psi_rad: f64::NAN,
        });
    }
    if out.is_empty() {
        return Err(ReplayError::EmptyFile {
            file,
            detail: if cols.is_some() {
                "no data rows"
            } else {
                "no `%  GPST …` column header"
            },
        });
    }
    Ok(out)
}

fn pos_columns(file: &Path, line: u64, names: &[String]) -> Result<PosColumns, ReplayError> {
    let find = |n: &str| names.iter().position(|c| c == n);
    let missing = |what: &str| ReplayError::MissingColumn {
        file: file.to_path_buf(),
        line,
        column: what.to_owned(),
        header: names.join(","),
    };
    if names.iter().any(|c| c.starts_with("latitude(d'")) {
        return Err(ReplayError::UnsupportedPos {
            file: file.to_path_buf(),
            line,
            detail: "latitude in d'\" (set RTKLIB's output to decimal degrees)".into(),
        });
    }
    let geo = (
        find("latitude(deg)"),
        find("longitude(deg)"),
        find("height(m)"),
    );
    let ecef = (find("x-ecef(m)"), find("y-ecef(m)"), find("z-ecef(m)"));
    let layout = match (geo, ecef) {
        ((Some(a), Some(b), Some(c)), _) => PosLayout::Geodetic([a, b, c]),
        (_, (Some(a), Some(b), Some(c))) => PosLayout::Ecef([a, b, c]),
        _ => {
            return Err(missing(
                "latitude(deg),longitude(deg),height(m) | x-ecef(m),y-ecef(m),z-ecef(m)",
            ))
        }
    };
    Ok(PosColumns {
        layout,
        q: find("Q").ok_or_else(|| missing("Q"))?,
        sdn: find("sdn(m)"),
        sde: find("sde(m)"),
        // RTKLIB names the ENU velocity columns vn, ve, vu (north first).
        vel: [find("ve(m/s)"), find("vn(m/s)"), find("vu(m/s)")],
    })
}

// ---------------------------------------------------------------- .tag ----

/// One `.tag` record: the capture's length when a chunk was written.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TagRecord {
    /// Host milliseconds since the file was opened.
    pub tick_ms: u32,
    /// Capture length in bytes after this chunk.
    pub fpos_bytes: u64,
}

/// A parsed RTKLIB time-tag file.
#[derive(Debug, Clone, PartialEq)]
pub struct TimeTag {
    /// The header text ("TIMETAG RTKLIB demo5").
    pub header_text: String,
    /// Host tick at the open \[ms\] (bytes 60..64).
    pub tick_at_open_ms: u32,
    /// GPST of the open, unix-epoch-style seconds (bytes 64..76).
    pub start_time_s: f64,
    /// Size of each record's fpos field (4 or 8 bytes).
    pub fpos_size_bytes: usize,
    /// The records, in file order.
    pub records: Vec<TagRecord>,
}

impl TimeTag {
    /// Host time from the open to the last record \[s\] (the tag's duration).
    pub fn duration_s(&self) -> f64 {
        self.records
            .last()
            .map_or(0.0, |r| f64::from(r.tick_ms) / 1000.0)
    }
}

/// Reads an RTKLIB `.tag` file (layout in the module docs).
pub fn read_time_tag(path: &Path) -> Result<TimeTag, ReplayError> {
    let bytes = std::fs::read(path).map_err(io_err(path))?;
    parse_time_tag(path, &bytes)
}

/// Parses `.tag` bytes; `path` only names the file in errors.
pub fn parse_time_tag(path: &Path, bytes: &[u8]) -> Result<TimeTag, ReplayError> {
    const HEADER: usize = 64;
    const BODY: usize = HEADER + 12;
    let bad = |detail: String| ReplayError::BadTimeTag {
        file: path.to_path_buf(),
        detail,
    };
    if bytes.len() < BODY {
        return Err(bad(format!(
            "{} bytes, the header needs {BODY}",
            bytes.len()
        )));
    }
    if !bytes.starts_with(b"TIMETAG RTKLIB") {
        return Err(bad("does not start with `TIMETAG RTKLIB`".into()));
    }
    let u32_at =
        |o: usize| u32::from_le_bytes([bytes[o], bytes[o + 1], bytes[o + 2], bytes[o + 3]]);
    let text_end = bytes[..60].iter().position(|&b| b == 0).unwrap_or(60);
    let header_text = String::from_utf8_lossy(&bytes[..text_end]).into_owned();
    let tick_at_open_ms = u32_at(60);
    let time = u32_at(64);
    let mut sec_b = [0u8; 8];
    sec_b.copy_from_slice(&bytes[68..76]);
    let sec = f64::from_le_bytes(sec_b);
    if !(0.0..1.0).contains(&sec) {
        return Err(bad(format!("start-time fraction {sec} is not in [0, 1)")));
    }
    let body = &bytes[BODY..];
    let decode = |fpos_size: usize| -> Option<Vec<TagRecord>> {
        let rec = 4 + fpos_size;
        if body.len() % rec != 0 {
            return None;
        }
        let mut out = Vec::with_capacity(body.len() / rec);
        let mut prev = TagRecord {
            tick_ms: 0,
            fpos_bytes: 0,
        };
        for c in body.chunks_exact(rec) {
            let tick_ms = u32::from_le_bytes([c[0], c[1], c[2], c[3]]);
            let fpos_bytes = if fpos_size == 4 {
                u64::from(u32::from_le_bytes([c[4], c[5], c[6], c[7]]))
            } else {
                let mut b = [0u8; 8];
                b.copy_from_slice(&c[4..12]);
                u64::from_le_bytes(b)
            };
            let r = TagRecord {
                tick_ms,
                fpos_bytes,
            };
            // Both fields only grow: a wrong record size breaks that at once.
            if r.tick_ms < prev.tick_ms || r.fpos_bytes < prev.fpos_bytes {
                return None;
            }
            prev = r;
            out.push(r);
        }
        Some(out)
    };
    let (fpos_size_bytes, records) = if let Some(r) = decode(4) {
        (4, r)
    } else if let Some(r) = decode(8) {
        (8, r)
    } else {
        return Err(bad(format!(
            "{} body bytes are neither monotonic 8-byte nor 12-byte (tick, fpos) records",
            body.len()
        )));
    };
    Ok(TimeTag {
        header_text,
        tick_at_open_ms,
        start_time_s: f64::from(time) + sec,
        fpos_size_bytes,
        records,
    })
}

// ------------------------------------------------------------ raw IMU ----

/// One row of the raw IMU capture: ax, ay, az \[g\], gx, gy, gz [deg/s], tick \[ms\].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RawImuRow {
    /// Line in the capture (1-based).
    pub line: u64,
    /// Specific force (x, y, z) \[g\].
    pub accel_g: [f64; 3],
    /// Angular rate (x, y, z) [deg/s].
    pub gyro_dps: [f64; 3],
    /// IMU tick [ms since power-up].
    pub tick_ms: u64,
}

/// The rows of a raw IMU capture.
#[derive(Debug, Clone, PartialEq)]
pub struct RawImuLog {
    /// The parsed rows, in file order (repeats still in).
    pub rows: Vec<RawImuRow>,
    /// Non-empty lines in the file.
    pub lines_total: usize,
    /// Boundary lines not parsed (the first and the last: a serial capture
    /// can open and close mid-record, so neither is trusted).
    pub boundary_lines_dropped: usize,
}

const RAW_COLUMNS: [&str; 7] = [
    "ax_g", "ay_g", "az_g", "gx_dps", "gy_dps", "gz_dps", "tick_ms",
];

/// Reads a raw IMU capture: headerless CSV lines `ax,ay,az,gx,gy,gz,tick`.
pub fn read_raw_imu(path: &Path) -> Result<RawImuLog, ReplayError> {
    let bytes = std::fs::read(path).map_err(io_err(path))?;
    parse_raw_imu(path, &bytes)
}

/// Parses a raw IMU capture (see [`read_raw_imu`]); `path` names the file in errors.
pub fn parse_raw_imu(path: &Path, bytes: &[u8]) -> Result<RawImuLog, ReplayError> {
    let file = path.to_path_buf();
    let text = String::from_utf8_lossy(bytes);
    let lines: Vec<(u64, &str)> = text
        .split('\n')
        .enumerate()
        .map(|(i, l)| (i as u64 + 1, l.trim()))
        .filter(|(_, l)| !l.is_empty())
        .collect();
    if lines.len() < 3 {
        return Err(ReplayError::EmptyFile {
            file,
            detail: "fewer than 3 lines (the first and last are boundary lines)",
        });
    }
    let mut rows = Vec::with_capacity(lines.len() - 2);
    let mut prev_tick: Option<u64> = None;
    for &(line, l) in &lines[1..lines.len() - 1] {
        let cells: Vec<&str> = l.split(',').map(str::trim).collect();
        if cells.len() != 7 {
            return Err(ReplayError::MalformedRow {
                file,
                line,
                detail: format!(
                    "{} fields, expected 7 (ax,ay,az [g], gx,gy,gz [deg/s], tick [ms])",
                    cells.len()
                ),
            });
        }
        let mut v = [0.0; 7];
        for (k, cell) in cells.iter().enumerate() {
            let x: f64 = cell.parse().map_err(|_| ReplayError::NonNumeric {
                file: file.clone(),
                line,
                column: RAW_COLUMNS[k].into(),
                cell: (*cell).to_owned(),
            })?;
            if !x.is_finite() {
                return Err(ReplayError::NonFinite {
                    file,
                    line,
                    column: RAW_COLUMNS[k].into(),
                    value: x,
                });
            }
            v[k] = x;
        }
        if v[6] < 0.0 || v[6].fract() != 0.0 || v[6] > 9.0e15 {
            return Err(ReplayError::InvalidValue {
                file,
                line,
                column: "tick_ms".into(),
                value: v[6],
                allowed: "a non-negative integer millisecond count",
            });
        }
        let tick_ms = v[6] as u64;
        if let Some(p) = prev_tick {
            if tick_ms < p {
                return Err(ReplayError::TimeBackwards {
                    file,
                    line,
                    t_s: tick_ms as f64 / 1000.0,
                    previous_t_s: p as f64 / 1000.0,
                });
            }
        }
        prev_tick = Some(tick_ms);
        rows.push(RawImuRow {
            line,
            accel_g: [v[0], v[1], v[2]],
            gyro_dps: [v[3], v[4], v[5]],
            tick_ms,
        });
    }
    Ok(RawImuLog {
        rows,
        lines_total: lines.len(),
        boundary_lines_dropped: 2,
    })
}

/// How IMU ticks become GPST seconds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ImuTimeBase {
    /// t = tag start + (tick − first tick) / 1000: the IMU's own millisecond
    /// clock, anchored at the tag's open time. Default: the tag's receive
    /// records show the IMU clock keeps host time to ~14 ppm, and against the
    /// GNSS course rate this base keeps a constant lag over the whole drive.
    #[default]
    TickFromTagStart,
    /// t = tag start + (tick − first tick) × tag duration / (last tick − first
    /// tick): stretches the tick span onto the tag's duration. This is the rule
    /// behind `imu_1934_gpst_derived.csv` (reproduced to 0.05 ms); on the drive
    /// it stretches time by 292 ppm (0.160 s at the end), and the gyro-vs-course
    /// lag then grows by ~70–90 ms over the drive.
    TickScaledToTagDuration,
}

/// Maps `rows`' ticks to GPST seconds with `base` and the tag's start time
/// (the first row is at the tag's start; `rows` as [`read_raw_imu`] gives them).
pub fn imu_times_s(
    rows: &[RawImuRow],
    tag: &TimeTag,
    base: ImuTimeBase,
    tag_file: &Path,
) -> Result<Vec<f64>, ReplayError> {
    let (Some(first), Some(last)) = (rows.first(), rows.last()) else {
        return Ok(Vec::new());
    };
    let scale = match base {
        ImuTimeBase::TickFromTagStart => 1.0,
        ImuTimeBase::TickScaledToTagDuration => {
            let span_ms = last.tick_ms as f64 - first.tick_ms as f64;
            let dur_ms = tag.duration_s() * 1000.0;
            if span_ms <= 0.0 || dur_ms <= 0.0 {
                return Err(ReplayError::BadTimeTag {
                    file: tag_file.to_path_buf(),
                    detail: format!(
                        "cannot scale: tick span {span_ms} ms, tag duration {dur_ms} ms"
                    ),
                });
            }
            dur_ms / span_ms
        }
    };
    Ok(rows
        .iter()
        .map(|r| tag.start_time_s + (r.tick_ms as f64 - first.tick_ms as f64) * scale / 1000.0)
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tag_bytes(time: u32, sec: f64, recs: &[(u32, u32)]) -> Vec<u8> {
        let mut b = vec![0u8; 64];
        b[..20].copy_from_slice(b"TIMETAG RTKLIB demo5");
        b[60..64].copy_from_slice(&1234u32.to_le_bytes());
        b.extend_from_slice(&time.to_le_bytes());
        b.extend_from_slice(&sec.to_le_bytes());
        for (t, f) in recs {
            b.extend_from_slice(&t.to_le_bytes());
            b.extend_from_slice(&f.to_le_bytes());
        }
        b
    }

    #[test]
    fn tag_header_and_records() {
        let b = tag_bytes(
            1_752_003_261,
            0.854,
            &[(131, 37), (146, 99), (548_731, 2_530_622)],
        );
        let t = parse_time_tag(Path::new("x.tag"), &b).unwrap();
        assert_eq!(t.header_text, "TIMETAG RTKLIB demo5");
        assert_eq!(t.tick_at_open_ms, 1234);
        assert!((t.start_time_s - 1_752_003_261.854).abs() < 1e-6);
        assert_eq!(t.fpos_size_bytes, 4);
        assert_eq!(t.records.len(), 3);
        assert_eq!(t.records[2].fpos_bytes, 2_530_622);
        assert!((t.duration_s() - 548.731).abs() < 1e-12);
    }

    #[test]
    fn tag_errors_are_typed() {
        let short = parse_time_tag(Path::new("x.tag"), &[0u8; 10]);
        assert!(matches!(short, Err(ReplayError::BadTimeTag { .. })));
        let mut b = tag_bytes(1, 0.5, &[(1, 1)]);
        b[0] = b'X';
        assert!(matches!(
            parse_time_tag(Path::new("x.tag"), &b),
            Err(ReplayError::BadTimeTag { .. })
        ));
        // Ticks going backwards under both record sizes.
        let b = tag_bytes(1, 0.5, &[(10, 1), (5, 2), (4, 3)]);
        assert!(matches!(
            parse_time_tag(Path::new("x.tag"), &b),
            Err(ReplayError::BadTimeTag { .. })
        ));
    }

    fn row(tick: u64, a: f64) -> RawImuRow {
        RawImuRow {
            line: tick,
            accel_g: [a, 0.0, 1.0],
            gyro_dps: [0.0, 0.0, a],
            tick_ms: tick,
        }
    }

    #[test]
    fn time_bases_by_hand() {
        let tag = parse_time_tag(
            Path::new("x.tag"),
            &tag_bytes(1000, 0.25, &[(100, 10), (2_100, 20)]),
        )
        .unwrap();
        let rows = [row(5_000, 0.0), row(6_000, 0.1), row(7_000, 0.2)];
        let p = Path::new("x.tag");
        let a = imu_times_s(&rows, &tag, ImuTimeBase::TickFromTagStart, p).unwrap();
        assert_eq!(a, [1000.25, 1001.25, 1002.25]);
        // Tick span 2 s onto a tag duration of 2.1 s: scale 1.05.
        let b = imu_times_s(&rows, &tag, ImuTimeBase::TickScaledToTagDuration, p).unwrap();
        assert!((b[1] - 1001.3).abs() < 1e-9 && (b[2] - 1002.35).abs() < 1e-9);
    }

    #[test]
    fn raw_imu_boundary_lines_and_errors() {
        let ok = b"0.1,0,1,0,0,0,10\n0.2,0,1,0,0,0,20\r\n0.3,0,1,0,0,0,30\n0.4,0,1\n";
        let log = parse_raw_imu(Path::new("imu.csv"), ok).unwrap();
        // First and (partial) last lines are boundary lines, never parsed.
        assert_eq!(log.rows.len(), 2);
        assert_eq!(log.rows[0].line, 2);
        assert_eq!(log.rows[1].tick_ms, 30);
        let bad = b"0,0,1,0,0,0,10\n0.2,x,1,0,0,0,20\n0.3,0,1,0,0,0,30\n0,0,1,0,0,0,40\n";
        match parse_raw_imu(Path::new("imu.csv"), bad) {
            Err(ReplayError::NonNumeric { line, column, .. }) => {
                assert_eq!((line, column.as_str()), (2, "ay_g"));
            }
            other => panic!("{other:?}"),
        }
        let back = b"0,0,1,0,0,0,10\n0.2,0,1,0,0,0,20\n0.3,0,1,0,0,0,15\n0,0,1,0,0,0,40\n";
        assert!(matches!(
            parse_raw_imu(Path::new("imu.csv"), back),
            Err(ReplayError::TimeBackwards { line: 3, .. })
        ));
    }

    const POS_HEAD: &str = "% program   : RTKLIB\n%  GPST                  latitude(deg) longitude(deg)  height(m)   Q  ns   sdn(m)   sde(m)   sdu(m)  sdne(m)  sdeu(m)  sdun(m) age(s)  ratio  vn(m/s) ve(m/s) vu(m/s)\n";

    #[test]
    fn pos_columns_by_name() {
        let text = format!(
            "{POS_HEAD}2025/07/08 19:34:18.499 40.0966268 -105.1474483 1601.474 1 21 0.03 0.04 0.01 0 0 0 0 0 1.5 -2.0 0.1\n\
             2374 243258.749 40.0966268 -105.1474483 1601.476 2 21 0.03 0.04 0.01 0 0 0 0 0 0.5 0.25 0.0\n"
        );
        let r = parse_pos(Path::new("a.pos"), &text).unwrap();
        assert_eq!(r.len(), 2);
        assert!((r[0].t_s - 1_752_003_258.499).abs() < 1e-6);
        // Week 2374, TOW 243258.749 = Tue 19:34:18.749.
        assert!((r[1].t_s - 1_752_003_258.749).abs() < 1e-6);
        assert_eq!(r[0].vel_enu_mps, [-2.0, 1.5, 0.1]);
        assert!((r[0].sigma_m - ((0.03f64 * 0.03 + 0.04 * 0.04) / 2.0).sqrt()).abs() < 1e-12);
        assert_eq!(r[1].quality, Some(FixQuality::Float));
    }

    #[test]
    fn pos_errors() {
        let p = Path::new("a.pos");
        let missing_q =
            "%  GPST latitude(deg) longitude(deg) height(m) ns\n2025/07/08 19:34:18.499 1 2 3 4\n";
        assert!(matches!(
            parse_pos(p, missing_q),
            Err(ReplayError::MissingColumn { line: 1, .. })
        ));
        let utc = "%  UTC latitude(deg) longitude(deg) height(m) Q\n";
        assert!(matches!(
            parse_pos(p, utc),
            Err(ReplayError::UnsupportedPos { line: 1, .. })
        ));
        let back = format!(
            "{POS_HEAD}2025/07/08 19:34:18.499 40 -105 1601 1 21 0 0 0 0 0 0 0 0 0 0 0\n\
             2025/07/08 19:34:18.249 40 -105 1601 1 21 0 0 0 0 0 0 0 0 0 0 0\n"
        );
        assert!(matches!(
            parse_pos(p, &back),
            Err(ReplayError::TimeBackwards { line: 4, .. })
        ));
        let short = format!("{POS_HEAD}2025/07/08 19:34:18.499 40 -105\n");
        assert!(matches!(
            parse_pos(p, &short),
            Err(ReplayError::MalformedRow { line: 3, .. })
        ));
        let nonnum =
            format!("{POS_HEAD}2025/07/08 19:34:18.499 40 abc 1601 1 21 0 0 0 0 0 0 0 0 0 0 0\n");
        match parse_pos(p, &nonnum) {
            Err(ReplayError::NonNumeric {
                line, column, cell, ..
            }) => {
                assert_eq!(
                    (line, column.as_str(), cell.as_str()),
                    (3, "longitude(deg)", "abc")
                );
            }
            other => panic!("{other:?}"),
        }
        assert!(matches!(
            parse_pos(p, POS_HEAD),
            Err(ReplayError::EmptyFile { .. })
        ));
        assert!(matches!(
            parse_pos(p, ""),
            Err(ReplayError::EmptyFile { .. })
        ));
    }
}
