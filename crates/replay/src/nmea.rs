//! NMEA 0183 reader: GGA, RMC, VTG and GST sentences → [`PositionRecord`]s
//! (issue 23).
//!
//! Hand-written, not the `nmea` crate: 0.8 needs rustc 1.87 (this workspace
//! declares 1.80) and 0.7 brings nom, heapless, arrayvec and chrono; both
//! report a failed sentence as a nom error, without the field and its text,
//! and this reader's errors name the file, the line, the field and the value.
//! The four sentences are comma-separated lists of at most 14 fields.
//!
//! ## Sentences
//!
//! | sentence | fields used |
//! |---|---|
//! | GGA | 1 UTC time, 2–5 lat/lon, 6 quality, 7 satellites, 8 HDOP, 9 altitude (MSL), 11 geoid separation |
//! | RMC | 1 UTC time, 2 status (A/V), 7 speed over ground \[kn\], 8 course (true) \[deg\], 9 date `ddmmyy` |
//! | VTG | 1 course (true) \[deg\], 5 speed \[kn\] or 7 speed \[km/h\], 9 mode (N = invalid) |
//! | GST | 1 UTC time, 6 latitude σ \[m\], 7 longitude σ \[m\], 8 altitude σ \[m\] |
//!
//! Any talker (`GP`, `GN`, `GL`, …). Every sentence's `*hh` checksum is
//! verified: a bad or missing one skips the line and is counted in
//! [`NmeaReport`]; so are lines that are no sentence and other sentences.
//!
//! ## Epochs and time
//!
//! Consecutive sentences with the same UTC time of day form one epoch (VTG,
//! which has no time, joins the epoch of the sentence before it). The date
//! comes from the epoch's RMC, or is carried from the nearest epoch that has
//! one across a midnight rollover; [`NmeaOptions::fallback_date`] serves a log
//! without RMC. UTC becomes GPST on the crate's unix-epoch-style scale by
//! adding GPS − UTC ([`crate::ubx::gps_minus_utc_s`]: 18 s since 2017), the
//! same base as [`crate::ubx`] and [`crate::rtklib::read_pos`].
//!
//! ## Records
//!
//! An epoch becomes a record when it has a GGA with a fix: quality 1 →
//! [`FixQuality::Single`], 2 → [`FixQuality::Dgps`], 4 → [`FixQuality::Fix`]
//! (RTK fixed), 5 → [`FixQuality::Float`], 3 (PPS) and 9+ →
//! [`FixQuality::Other`]; 0 (no fix), 6 (dead reckoning), 7 (manual) and 8
//! (simulation) are skipped and counted. Height per [`HeightDatum`] (MSL by
//! default, as the rtklibexplorer `.pos`; ellipsoid = altitude + separation).
//! Velocity east/north from RMC speed and course (status A), else from VTG;
//! up is NaN, and so is all of it without a course. `sigma_m` (per axis) =
//! √((σ_lat² + σ_lon²) / 2) from GST, NaN without one (HDOP is no σ; it is in
//! [`NmeaEpoch`]).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use vdbench_types::portable;

use crate::geodesy::Geodetic;
use crate::records::{FixQuality, Position, PositionRecord};
use crate::time::days_from_civil;
use crate::ubx::{gpst_from_utc_s, HeightDatum};

/// One knot \[m/s\] (1852 m per hour).
pub const KNOT_MPS: f64 = 1852.0 / 3600.0;
/// How many leading bytes [`looks_like_nmea`] examines.
pub const SNIFF_LEN_BYTES: usize = 4096;
const DAY_MS: i64 = 86_400_000;

/// Errors of the NMEA reader; each names the file, and the line and field
/// where there is one.
#[non_exhaustive]
#[derive(Debug, thiserror::Error)]
pub enum NmeaError {
    /// The file could not be read.
    #[error("{file}: cannot read: {source}")]
    Io {
        /// The file.
        file: PathBuf,
        /// The operating-system error.
        source: std::io::Error,
    },
    /// A checksum-valid sentence has a field that does not parse.
    #[error("{file}:{line}: {sentence} field {field} ({name}): `{value}` is not {expected}")]
    Field {
        /// The file.
        file: PathBuf,
        /// Line (1-based).
        line: u64,
        /// The sentence type (`GGA`, `RMC`, `VTG`, `GST`).
        sentence: &'static str,
        /// Field number, 1 = the first after the address.
        field: usize,
        /// What the field holds.
        name: &'static str,
        /// The text found (empty if the field is missing).
        value: String,
        /// What was expected.
        expected: &'static str,
    },
    /// An epoch's time is not later than the previous epoch's.
    #[error("{file}:{line}: time goes backwards: {t_s} s after {previous_t_s} s")]
    TimeBackwards {
        /// The file.
        file: PathBuf,
        /// First line of the epoch.
        line: u64,
        /// This epoch's time \[s\].
        t_s: f64,
        /// The previous epoch's time \[s\].
        previous_t_s: f64,
    },
    /// No RMC gives a date and no fallback date was set.
    #[error(
        "{file}: no RMC sentence with a date among {epochs} epochs; \
         set NmeaOptions::fallback_date for a log without RMC"
    )]
    NoDate {
        /// The file.
        file: PathBuf,
        /// Epochs found.
        epochs: usize,
    },
    /// No epoch has a GGA fix.
    #[error(
        "{file}: no GGA fix in {lines} lines ({epochs} epochs: {no_gga} without GGA, \
         {no_fix} with GGA quality 0/6/7/8; {bad_checksums} bad checksums)"
    )]
    NoFix {
        /// The file.
        file: PathBuf,
        /// Lines read.
        lines: u64,
        /// Epochs found.
        epochs: usize,
        /// Epochs without GGA.
        no_gga: usize,
        /// Epochs whose GGA has no fix.
        no_fix: usize,
        /// Lines with a bad checksum.
        bad_checksums: usize,
    },
}

/// Options of [`read_nmea`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct NmeaOptions {
    /// Which height the records carry.
    pub height: HeightDatum,
    /// UTC date (year, month, day) of the first epoch, for a log without RMC.
    pub fallback_date: Option<(i64, u32, u32)>,
}

/// What an NMEA epoch carries beyond its [`PositionRecord`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NmeaEpoch {
    /// First line of the epoch (1-based).
    pub line: u64,
    /// GGA fix quality (1 single, 2 DGPS, 4 RTK fixed, 5 RTK float, …).
    pub gga_quality: u8,
    /// Satellites used (GGA); 0 if empty.
    pub num_sats: u8,
    /// HDOP (GGA); NaN if empty.
    pub hdop: f64,
    /// Altitude above mean sea level (GGA) \[m\].
    pub altitude_msl_m: f64,
    /// Geoid separation (GGA): ellipsoid − MSL \[m\]; NaN if empty.
    pub geoid_separation_m: f64,
    /// Altitude σ (GST) \[m\]; NaN without GST.
    pub sigma_up_m: f64,
    /// Speed over ground (RMC or VTG) \[m/s\]; NaN if absent.
    pub speed_mps: f64,
    /// Course over ground, clockwise from true north \[deg\]; NaN if absent.
    pub course_deg: f64,
}

/// What the reader passed over.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct NmeaReport {
    /// Lines in the file.
    pub lines: u64,
    /// Checksum-valid sentences by type (`GGA`, `RMC`, `GLL`, …).
    pub sentences_by_type: BTreeMap<String, usize>,
    /// Lines whose checksum did not match (skipped).
    pub bad_checksums: usize,
    /// First such line.
    pub first_bad_checksum_line: Option<u64>,
    /// Sentences without a `*hh` checksum (skipped).
    pub missing_checksums: usize,
    /// Non-empty lines with no `$` sentence.
    pub non_sentence_lines: usize,
    /// Epochs found (sentences grouped by time of day).
    pub epochs: usize,
    /// Epochs skipped: no GGA.
    pub skipped_no_gga: usize,
    /// Epochs skipped: GGA quality 0, 6, 7 or 8.
    pub skipped_no_fix: usize,
    /// RMC sentences with status V (their speed and course unused).
    pub rmc_void: usize,
    /// VTG sentences before any timed sentence (unused).
    pub vtg_without_epoch: usize,
    /// Midnight rollovers carried into a date.
    pub day_rollovers: usize,
}

impl NmeaReport {
    /// Human-readable notes (one line each) for a load report.
    pub fn notes(&self, file: &Path) -> Vec<String> {
        let f = file.display();
        let mut n = vec![format!(
            "{f}: {} NMEA epochs; skipped {} without GGA, {} without a fix",
            self.epochs, self.skipped_no_gga, self.skipped_no_fix
        )];
        if self.bad_checksums + self.missing_checksums > 0 {
            n.push(format!(
                "{f}: skipped {} sentences with a bad checksum (first on line {}) and {} without one",
                self.bad_checksums,
                self.first_bad_checksum_line.unwrap_or(0),
                self.missing_checksums
            ));
        }
        n
    }
}

/// NMEA epochs of a log.
#[derive(Debug, Clone, PartialEq)]
pub struct NmeaLog {
    /// One record per epoch with a GGA fix, in time order.
    pub records: Vec<PositionRecord>,
    /// Parallel to `records`.
    pub epochs: Vec<NmeaEpoch>,
    /// What was skipped.
    pub report: NmeaReport,
}

/// The NMEA checksum: XOR of the bytes between `$` and `*`.
pub fn nmea_checksum(body: &str) -> u8 {
    body.bytes().fold(0, |a, b| a ^ b)
}

/// `$body*hh`: a sentence with its checksum, for writing fixtures.
pub fn with_checksum(body: &str) -> String {
    format!("${body}*{:02X}", nmea_checksum(body))
}

enum Line<'a> {
    Blank,
    NotSentence,
    MissingChecksum,
    BadChecksum,
    Sentence(Vec<&'a str>),
}

fn classify(raw: &str) -> Line<'_> {
    let s = raw.trim();
    if s.is_empty() {
        return Line::Blank;
    }
    let Some(start) = s.find('$') else {
        return Line::NotSentence;
    };
    let s = &s[start + 1..];
    let Some((body, ck)) = s.rsplit_once('*') else {
        return Line::MissingChecksum;
    };
    match u8::from_str_radix(ck.trim(), 16) {
        Ok(c) if ck.trim().len() == 2 && c == nmea_checksum(body) => {
            Line::Sentence(body.split(',').collect())
        }
        _ => Line::BadChecksum,
    }
}

/// Whether `prefix` (the first bytes of a file) holds a checksum-valid NMEA
/// sentence with a five-letter address within [`SNIFF_LEN_BYTES`]. A u-blox
/// stream interleaves NMEA too: ask [`crate::ubx::looks_like_ubx`] first.
pub fn looks_like_nmea(prefix: &[u8]) -> bool {
    let window = &prefix[..prefix.len().min(SNIFF_LEN_BYTES)];
    String::from_utf8_lossy(window).lines().any(|l| {
        matches!(classify(l), Line::Sentence(f)
            if f[0].len() == 5 && f[0].bytes().all(|b| b.is_ascii_uppercase()))
    })
}

/// Reads an NMEA log (see the module docs).
pub fn read_nmea(path: &Path, options: &NmeaOptions) -> Result<NmeaLog, NmeaError> {
    let bytes = std::fs::read(path).map_err(|source| NmeaError::Io {
        file: path.to_path_buf(),
        source,
    })?;
    parse_nmea(path, &String::from_utf8_lossy(&bytes), options)
}

// ------------------------------------------------------------- fields ----

/// One sentence's fields, with what its errors need.
struct Fields<'a, 'p> {
    file: &'p Path,
    line: u64,
    sentence: &'static str,
    f: Vec<&'a str>,
}

impl Fields<'_, '_> {
    fn text(&self, k: usize) -> &str {
        self.f.get(k).copied().unwrap_or("").trim()
    }

    fn err(&self, k: usize, name: &'static str, expected: &'static str) -> NmeaError {
        NmeaError::Field {
            file: self.file.to_path_buf(),
            line: self.line,
            sentence: self.sentence,
            field: k,
            name,
            value: self.text(k).to_owned(),
            expected,
        }
    }

    /// A finite number, or `None` for an empty field.
    fn num(&self, k: usize, name: &'static str) -> Result<Option<f64>, NmeaError> {
        let t = self.text(k);
        if t.is_empty() {
            return Ok(None);
        }
        match t.parse::<f64>() {
            Ok(v) if v.is_finite() => Ok(Some(v)),
            _ => Err(self.err(k, name, "a number")),
        }
    }

    fn req(&self, k: usize, name: &'static str) -> Result<f64, NmeaError> {
        self.num(k, name)?
            .ok_or_else(|| self.err(k, name, "a number (the field is required)"))
    }

    /// `hhmmss.ss` → milliseconds of the day.
    fn time_of_day_ms(&self, k: usize) -> Result<i64, NmeaError> {
        let t = self.text(k);
        let bad = || self.err(k, "UTC time", "hhmmss[.ss]");
        let digits = t.get(..6).filter(|d| d.bytes().all(|b| b.is_ascii_digit()));
        let d = digits.ok_or_else(bad)?;
        let (h, m) = (d[..2].parse::<i64>(), d[2..4].parse::<i64>());
        let s: f64 = t[4..].parse().map_err(|_| bad())?;
        match (h, m) {
            (Ok(h), Ok(m)) if h <= 23 && m <= 59 && (0.0..61.0).contains(&s) => {
                Ok(h * 3_600_000 + m * 60_000 + (s * 1000.0).round() as i64)
            }
            _ => Err(bad()),
        }
    }

    /// `ddmm.mmmm` (`dddmm.mmmm` for longitude) and a hemisphere letter →
    /// signed degrees; `None` when both fields are empty.
    fn angle_deg(&self, k: usize, lon: bool) -> Result<Option<f64>, NmeaError> {
        let (name, max_deg, neg) = if lon {
            ("longitude", 180.0, "W")
        } else {
            ("latitude", 90.0, "S")
        };
        let t = self.text(k);
        if t.is_empty() && self.text(k + 1).is_empty() {
            return Ok(None);
        }
        let v: f64 = t
            .parse()
            .ok()
            .filter(|v: &f64| v.is_finite() && *v >= 0.0)
            .ok_or_else(|| self.err(k, name, "(d)ddmm.mmmm"))?;
        let deg = (v / 100.0).trunc();
        let min = v - deg * 100.0;
        let out = deg + min / 60.0;
        if min >= 60.0 || out > max_deg {
            return Err(self.err(k, name, "(d)ddmm.mmmm with minutes < 60 in range"));
        }
        match self.text(k + 1) {
            "N" | "E" => Ok(Some(out)),
            h if h == neg => Ok(Some(-out)),
            _ => Err(self.err(k + 1, "hemisphere", if lon { "E or W" } else { "N or S" })),
        }
    }
}

// ---------------------------------------------------------- sentences ----

#[derive(Debug, Clone, Copy)]
struct Gga {
    quality: u8,
    lat_deg: f64,
    lon_deg: f64,
    num_sats: u8,
    hdop: f64,
    alt_m: f64,
    sep_m: f64,
}

#[derive(Debug, Clone, Copy, Default)]
struct Motion {
    speed_mps: Option<f64>,
    course_deg: Option<f64>,
}

#[derive(Debug, Clone, Copy)]
struct Gst {
    lat_m: f64,
    lon_m: f64,
    alt_m: f64,
}

fn parse_gga(f: &Fields) -> Result<Option<Gga>, NmeaError> {
    let q = f.text(6);
    let quality = q
        .parse::<u8>()
        .map_err(|_| f.err(6, "fix quality", "an integer 0..=255"))?;
    if matches!(quality, 0 | 6 | 7 | 8) {
        return Ok(None);
    }
    let lat_deg = f.angle_deg(2, false)?;
    let lon_deg = f.angle_deg(4, true)?;
    let (Some(lat_deg), Some(lon_deg)) = (lat_deg, lon_deg) else {
        return Err(f.err(2, "latitude", "a position (quality says fix)"));
    };
    let num_sats = match f.text(7) {
        "" => 0,
        t => t
            .parse::<u8>()
            .map_err(|_| f.err(7, "satellites", "an integer"))?,
    };
    Ok(Some(Gga {
        quality,
        lat_deg,
        lon_deg,
        num_sats,
        hdop: f.num(8, "HDOP")?.unwrap_or(f64::NAN),
        alt_m: f.req(9, "altitude")?,
        sep_m: f.num(11, "geoid separation")?.unwrap_or(f64::NAN),
    }))
}

/// RMC → (date as days since 1970 if present, motion if status A).
fn parse_rmc(f: &Fields) -> Result<(Option<i64>, Option<Motion>), NmeaError> {
    let date = match f.text(9) {
        "" => None,
        d => {
            let bad = || f.err(9, "date", "ddmmyy");
            let n = |r: std::ops::Range<usize>| d.get(r).and_then(|x| x.parse::<u32>().ok());
            let (Some(dd), Some(mm), Some(yy), 6) = (n(0..2), n(2..4), n(4..6), d.len()) else {
                return Err(bad());
            };
            if !(1..=12).contains(&mm) || !(1..=31).contains(&dd) {
                return Err(bad());
            }
            let year = if yy < 80 { 2000 + yy } else { 1900 + yy };
            Some(days_from_civil(i64::from(year), mm, dd))
        }
    };
    let motion = match f.text(2) {
        "A" => Some(Motion {
            speed_mps: f.num(7, "speed over ground [kn]")?.map(|v| v * KNOT_MPS),
            course_deg: f.num(8, "course over ground [deg]")?,
        }),
        "V" => None,
        _ => return Err(f.err(2, "status", "A or V")),
    };
    Ok((date, motion))
}

fn parse_vtg(f: &Fields) -> Result<Option<Motion>, NmeaError> {
    if f.text(9) == "N" {
        return Ok(None);
    }
    let knots = f.num(5, "speed [kn]")?.map(|v| v * KNOT_MPS);
    let kmh = f.num(7, "speed [km/h]")?.map(|v| v / 3.6);
    Ok(Some(Motion {
        speed_mps: knots.or(kmh),
        course_deg: f.num(1, "course (true) [deg]")?,
    }))
}

fn parse_gst(f: &Fields) -> Result<Gst, NmeaError> {
    let sigma = |k, name| -> Result<f64, NmeaError> {
        match f.num(k, name)? {
            Some(v) if v < 0.0 => Err(f.err(k, name, "a non-negative σ")),
            v => Ok(v.unwrap_or(f64::NAN)),
        }
    };
    Ok(Gst {
        lat_m: sigma(6, "latitude σ [m]")?,
        lon_m: sigma(7, "longitude σ [m]")?,
        alt_m: sigma(8, "altitude σ [m]")?,
    })
}

// ------------------------------------------------------------- epochs ----

#[derive(Debug, Clone, Default)]
struct Epoch {
    line: u64,
    tod_ms: i64,
    day: Option<i64>,
    gga: Option<Gga>,
    gga_no_fix: bool,
    motion: Option<Motion>,
    gst: Option<Gst>,
}

fn sentence_type(addr: &str) -> Option<&'static str> {
    let kind = addr.get(2..).filter(|_| addr.len() == 5)?;
    ["GGA", "RMC", "VTG", "GST"]
        .into_iter()
        .find(|k| *k == kind)
}

/// Groups the checksum-valid sentences of `text` into epochs by time of day.
fn collect_epochs(
    path: &Path,
    text: &str,
    report: &mut NmeaReport,
) -> Result<Vec<Epoch>, NmeaError> {
    let mut epochs: Vec<Epoch> = Vec::new();
    for (i, raw) in text.lines().enumerate() {
        let line = i as u64 + 1;
        report.lines = line;
        let fields = match classify(raw) {
            Line::Blank => continue,
            Line::NotSentence => {
                report.non_sentence_lines += 1;
                continue;
            }
            Line::MissingChecksum => {
                report.missing_checksums += 1;
                continue;
            }
            Line::BadChecksum => {
                report.bad_checksums += 1;
                report.first_bad_checksum_line.get_or_insert(line);
                continue;
            }
            Line::Sentence(f) => f,
        };
        let addr = fields[0];
        let kind_name = addr.get(2..).unwrap_or(addr).to_owned();
        *report.sentences_by_type.entry(kind_name).or_default() += 1;
        let Some(sentence) = sentence_type(addr) else {
            continue;
        };
        let f = Fields {
            file: path,
            line,
            sentence,
            f: fields,
        };
        if sentence == "VTG" {
            match epochs.last_mut() {
                Some(e) => e.motion = e.motion.or(parse_vtg(&f)?),
                None => report.vtg_without_epoch += 1,
            }
            continue;
        }
        let tod_ms = f.time_of_day_ms(1)?;
        if epochs.last().map_or(true, |e| e.tod_ms != tod_ms) {
            epochs.push(Epoch {
                line,
                tod_ms,
                ..Epoch::default()
            });
        }
        let Some(e) = epochs.last_mut() else {
            continue;
        };
        match sentence {
            "GGA" if e.gga.is_none() => match parse_gga(&f)? {
                Some(g) => e.gga = Some(g),
                None => e.gga_no_fix = true,
            },
            "RMC" => {
                let (day, motion) = parse_rmc(&f)?;
                e.day = e.day.or(day);
                if motion.is_none() {
                    report.rmc_void += 1;
                }
                // RMC's motion wins over a VTG of the same epoch.
                e.motion = motion.or(e.motion);
            }
            "GST" => e.gst = Some(parse_gst(&f)?),
            _ => {}
        }
    }
    report.epochs = epochs.len();
    Ok(epochs)
}

/// Fills every epoch's day from the nearest dated one, counting midnight
/// rollovers (a time of day that drops by more than 12 h).
fn assign_days(
    path: &Path,
    epochs: &mut [Epoch],
    fallback_day: Option<i64>,
    report: &mut NmeaReport,
) -> Result<(), NmeaError> {
    let Some(first) = epochs.iter().position(|e| e.day.is_some()) else {
        let Some(d0) = fallback_day else {
            return Err(NmeaError::NoDate {
                file: path.to_path_buf(),
                epochs: epochs.len(),
            });
        };
        if let Some(e) = epochs.first_mut() {
            e.day = Some(d0);
        }
        return assign_days(path, epochs, None, report);
    };
    // Backwards from the first dated epoch.
    for i in (0..first).rev() {
        let (next_day, next_tod) = (epochs[i + 1].day.unwrap_or(0), epochs[i + 1].tod_ms);
        let back = epochs[i].tod_ms > next_tod + DAY_MS / 2;
        epochs[i].day = Some(next_day - i64::from(back));
    }
    for i in first + 1..epochs.len() {
        let (prev_day, prev_tod) = (epochs[i - 1].day.unwrap_or(0), epochs[i - 1].tod_ms);
        if epochs[i].day.is_none() {
            let rolled = epochs[i].tod_ms + DAY_MS / 2 < prev_tod;
            report.day_rollovers += usize::from(rolled);
            epochs[i].day = Some(prev_day + i64::from(rolled));
        }
    }
    Ok(())
}

fn record_from_epoch(
    path: &Path,
    e: &Epoch,
    g: &Gga,
    height: HeightDatum,
) -> Result<(PositionRecord, NmeaEpoch), NmeaError> {
    let utc_s = (e.day.unwrap_or(0) * DAY_MS + e.tod_ms) as f64 / 1000.0;
    let height_m = match height {
        HeightDatum::MeanSeaLevel => g.alt_m,
        HeightDatum::Ellipsoid if g.sep_m.is_finite() => g.alt_m + g.sep_m,
        HeightDatum::Ellipsoid => {
            return Err(NmeaError::Field {
                file: path.to_path_buf(),
                line: e.line,
                sentence: "GGA",
                field: 11,
                name: "geoid separation",
                value: String::new(),
                expected: "a number (needed for HeightDatum::Ellipsoid)",
            })
        }
    };
    let m = e.motion.unwrap_or_default();
    let speed_mps = m.speed_mps.unwrap_or(f64::NAN);
    let course_deg = m.course_deg.unwrap_or(f64::NAN);
    let (s, c) = portable::sin_cos(course_deg.to_radians());
    let sigma_m = e.gst.map_or(f64::NAN, |s| {
        ((s.lat_m * s.lat_m + s.lon_m * s.lon_m) / 2.0).sqrt()
    });
    let quality = match g.quality {
        1 => FixQuality::Single,
        2 => FixQuality::Dgps,
        4 => FixQuality::Fix,
        5 => FixQuality::Float,
        q => FixQuality::Other(q),
    };
    let record = PositionRecord {
        t_s: gpst_from_utc_s(utc_s),
        position: Position::Geodetic(Geodetic::from_degrees(g.lat_deg, g.lon_deg, height_m)),
        sigma_m,
        quality: Some(quality),
        vel_enu_mps: [speed_mps * s, speed_mps * c, f64::NAN],
        psi_rad: f64::NAN,
    };
    let epoch = NmeaEpoch {
        line: e.line,
        gga_quality: g.quality,
        num_sats: g.num_sats,
        hdop: g.hdop,
        altitude_msl_m: g.alt_m,
        geoid_separation_m: g.sep_m,
        sigma_up_m: e.gst.map_or(f64::NAN, |s| s.alt_m),
        speed_mps,
        course_deg,
    };
    Ok((record, epoch))
}

/// Parses NMEA text (see [`read_nmea`]); `path` only names the file in
/// errors and notes. Never panics.
pub fn parse_nmea(path: &Path, text: &str, options: &NmeaOptions) -> Result<NmeaLog, NmeaError> {
    let mut report = NmeaReport::default();
    let mut epochs = collect_epochs(path, text, &mut report)?;
    let fallback_day = options
        .fallback_date
        .map(|(y, m, d)| days_from_civil(y, m, d));
    if !epochs.is_empty() {
        assign_days(path, &mut epochs, fallback_day, &mut report)?;
    }
    let (mut records, mut out) = (Vec::new(), Vec::new());
    for e in &epochs {
        let Some(g) = &e.gga else {
            if e.gga_no_fix {
                report.skipped_no_fix += 1;
            } else {
                report.skipped_no_gga += 1;
            }
            continue;
        };
        let (rec, ep) = record_from_epoch(path, e, g, options.height)?;
        if let Some(prev) = records.last().map(|p: &PositionRecord| p.t_s) {
            if rec.t_s <= prev {
                return Err(NmeaError::TimeBackwards {
                    file: path.to_path_buf(),
                    line: e.line,
                    t_s: rec.t_s,
                    previous_t_s: prev,
                });
            }
        }
        records.push(rec);
        out.push(ep);
    }
    if records.is_empty() {
        return Err(NmeaError::NoFix {
            file: path.to_path_buf(),
            lines: report.lines,
            epochs: report.epochs,
            no_gga: report.skipped_no_gga,
            no_fix: report.skipped_no_fix,
            bad_checksums: report.bad_checksums,
        });
    }
    Ok(NmeaLog {
        records,
        epochs: out,
        report,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::time::parse_calendar;
    use proptest::prelude::*;

    const P: &str = "robot.nmea";

    fn parse(text: &str) -> Result<NmeaLog, NmeaError> {
        parse_nmea(Path::new(P), text, &NmeaOptions::default())
    }

    #[test]
    fn checksum_by_hand() {
        // 'A' 0x41 ^ 'B' 0x42 = 0x03.
        assert_eq!(nmea_checksum("AB"), 0x03);
        assert_eq!(with_checksum("AB"), "$AB*03");
        // Real sentences: the walk_0827 receiver's, and Wikipedia's GGA example.
        let rmc = "GNRMC,173021.75,A,4005.8014957,N,10508.8299894,W,0.005,,280825,,,R,V";
        assert_eq!(nmea_checksum(rmc), 0x15);
        let gga = "GPGGA,092750.000,5321.6802,N,00630.3372,W,1,8,1.03,61.7,M,55.2,M,,";
        assert_eq!(nmea_checksum(gga), 0x76);
    }

    /// Three epochs around midnight with GGA, RMC, VTG, GST, plus noise.
    fn fixture() -> String {
        let s = |b: &str| with_checksum(b) + "\r\n";
        let mut t = String::new();
        t += &s("GNGGA,235959.75,4005.8014957,N,10508.8299894,W,4,12,0.62,1601.435,M,-21.387,M,0.8,0000");
        t += &s("GNRMC,235959.75,A,4005.8014957,N,10508.8299894,W,1.944,90.0,311224,,,R,V");
        t += &s("GNGST,235959.75,0.02,0.03,0.02,10.0,0.030,0.040,0.050");
        t += "$GNGLL,garbled*00\r\n"; // bad checksum
        t += "binary junk\r\n";
        t += &s("GNTXT,01,01,02,hello");
        // After midnight: no RMC, so the date rolls over from 31 Dec.
        t += &s("GPGGA,000000.00,4005.8014957,N,10508.8299894,W,5,12,0.62,1601.5,M,-21.387,M,,");
        t += &s("GPVTG,180.0,T,,M,0.0,N,3.6,K,D");
        t += &s("GNGGA,000000.25,,,,,0,0,,,M,,M,,");
        t
    }

    #[test]
    fn fixture_round_trip() {
        let log = parse(&fixture()).unwrap();
        let r = &log.report;
        assert_eq!(log.records.len(), 2);
        assert_eq!((r.epochs, r.skipped_no_fix, r.skipped_no_gga), (3, 1, 0));
        assert_eq!((r.bad_checksums, r.first_bad_checksum_line), (1, Some(4)));
        assert_eq!((r.non_sentence_lines, r.day_rollovers), (1, 1));
        assert_eq!(r.sentences_by_type["TXT"], 1);
        let a = &log.records[0];
        // UTC 2024-12-31 23:59:59.75 + 18 s.
        let want = parse_calendar("2025/01/01", "00:00:17.75").unwrap();
        assert!((a.t_s - want).abs() < 1e-6, "{} vs {want}", a.t_s);
        assert!((log.records[1].t_s - a.t_s - 0.25).abs() < 1e-6);
        let Position::Geodetic(g) = a.position else {
            panic!("geodetic")
        };
        assert!((g.lat_rad.to_degrees() - (40.0 + 5.801_495_7 / 60.0)).abs() < 1e-12);
        assert!((g.lon_rad.to_degrees() + (105.0 + 8.829_989_4 / 60.0)).abs() < 1e-12);
        assert_eq!(g.height_m, 1601.435);
        assert_eq!(a.quality, Some(FixQuality::Fix));
        // 1.944 kn at 90° (due east) = 1.000 08 m/s east.
        assert!((a.vel_enu_mps[0] - 1.944 * KNOT_MPS).abs() < 1e-12);
        assert!(a.vel_enu_mps[1].abs() < 1e-12 && a.vel_enu_mps[2].is_nan());
        assert!((a.sigma_m - ((0.03f64 * 0.03 + 0.04 * 0.04) / 2.0).sqrt()).abs() < 1e-15);
        let e = &log.epochs[0];
        assert_eq!((e.line, e.gga_quality, e.num_sats), (1, 4, 12));
        assert!((e.hdop - 0.62).abs() < 1e-12 && (e.sigma_up_m - 0.05).abs() < 1e-12);
        // The VTG epoch: 3.6 km/h (knots field 0.0 wins: it is present) due south.
        let b = &log.records[1];
        assert_eq!(b.quality, Some(FixQuality::Float));
        assert!(b.vel_enu_mps[1].abs() < 1e-12 && b.sigma_m.is_nan());
        let ell = parse_nmea(
            Path::new(P),
            &fixture(),
            &NmeaOptions {
                height: HeightDatum::Ellipsoid,
                ..NmeaOptions::default()
            },
        )
        .unwrap();
        assert!(
            matches!(ell.records[0].position, Position::Geodetic(g) if (g.height_m - 1580.048).abs() < 1e-9)
        );
        assert_eq!(log.report.notes(Path::new(P)).len(), 2);
    }

    #[test]
    fn errors_name_line_field_and_value() {
        let bad = format!(
            "{}\r\n{}\r\n",
            with_checksum("GNRMC,120000.00,A,,,,,,,280825,,,A"),
            with_checksum("GNGGA,120000.00,40x5.8,N,10508.8,W,1,8,1.0,10.0,M,0.0,M,,")
        );
        let e = parse(&bad).unwrap_err();
        match &e {
            NmeaError::Field {
                line,
                sentence,
                field,
                value,
                ..
            } => assert_eq!(
                (*line, *sentence, *field, value.as_str()),
                (2, "GGA", 2, "40x5.8")
            ),
            other => panic!("{other:?}"),
        }
        assert_eq!(
            e.to_string(),
            "robot.nmea:2: GGA field 2 (latitude): `40x5.8` is not (d)ddmm.mmmm"
        );
        let hemi = with_checksum("GNGGA,120000.00,4005.8,Q,10508.8,W,1,8,1.0,10.0,M,0.0,M,,");
        assert!(matches!(
            parse(&hemi),
            Err(NmeaError::Field { field: 3, .. })
        ));
        let date = with_checksum("GNRMC,120000.00,A,,,,,,,281325,,,A");
        assert!(matches!(
            parse(&date),
            Err(NmeaError::Field { field: 9, .. })
        ));
        let time = with_checksum("GNGGA,126000.00,4005.8,N,10508.8,W,1,8,1.0,10.0,M,0.0,M,,");
        assert!(matches!(
            parse(&time),
            Err(NmeaError::Field { field: 1, .. })
        ));
    }

    #[test]
    fn date_fallback_and_time_order() {
        let gga = |t: &str| {
            with_checksum(&format!(
                "GPGGA,{t},4005.8,N,10508.8,W,1,8,1.0,10.0,M,0.0,M,,"
            )) + "\n"
        };
        let text = gga("120000.00") + &gga("120001.00");
        assert!(matches!(
            parse(&text),
            Err(NmeaError::NoDate { epochs: 2, .. })
        ));
        let opts = NmeaOptions {
            fallback_date: Some((2025, 8, 28)),
            ..NmeaOptions::default()
        };
        let log = parse_nmea(Path::new(P), &text, &opts).unwrap();
        let want = parse_calendar("2025/08/28", "12:00:18").unwrap();
        assert!((log.records[0].t_s - want).abs() < 1e-6);
        let back = gga("120001.00") + &gga("120000.00");
        assert!(matches!(
            parse_nmea(Path::new(P), &back, &opts),
            Err(NmeaError::TimeBackwards { line: 2, .. })
        ));
        assert!(matches!(
            parse("hello\n"),
            Err(NmeaError::NoFix { lines: 1, .. })
        ));
        assert!(matches!(parse(""), Err(NmeaError::NoFix { .. })));
    }

    #[test]
    fn sniffing() {
        assert!(looks_like_nmea(fixture().as_bytes()));
        assert!(!looks_like_nmea(b"t_s,lat_deg,lon_deg\n1,2,3\n"));
        assert!(!looks_like_nmea(b"$GNGGA,1*00\n"));
    }

    proptest! {
        #![proptest_config(ProptestConfig {
            cases: 256,
            rng_seed: proptest::test_runner::RngSeed::Fixed(23),
            ..ProptestConfig::default()
        })]

        #[test]
        fn random_text_never_panics(bytes in proptest::collection::vec(any::<u8>(), 0..1024)) {
            let _ = parse(&String::from_utf8_lossy(&bytes));
            let _ = looks_like_nmea(&bytes);
        }

        #[test]
        fn mutated_sentences_never_panic(
            edits in proptest::collection::vec((any::<usize>(), any::<char>()), 0..6),
            reseal in any::<bool>(),
        ) {
            // Edit fields of valid sentences, then (optionally) re-checksum
            // them so the field parsers, not the checksum, see the damage.
            let mut lines: Vec<String> = fixture().lines().map(str::to_owned).collect();
            for (at, ch) in edits {
                let l = &mut lines[at % 9];
                let mut chars: Vec<char> = l.chars().collect();
                let i = (at / 9) % chars.len().max(1);
                if let Some(c) = chars.get_mut(i) {
                    *c = ch;
                }
                *l = chars.into_iter().collect();
                if reseal {
                    if let Some(body) = l.strip_prefix('$').and_then(|b| b.rsplit_once('*')) {
                        *l = with_checksum(body.0);
                    }
                }
            }
            if let Ok(log) = parse(&lines.join("\n")) {
                prop_assert_eq!(log.records.len(), log.epochs.len());
            }
        }
    }
}
