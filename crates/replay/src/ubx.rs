//! u-blox UBX reader: the receiver's own NAV-PVT solution from a raw stream
//! (issue 22), e.g. a robot that logs its receiver's serial port directly.
//!
//! Hand-written, not the `ublox` crate (0.10): that crate needs rustc 1.88
//! (this workspace declares 1.80), brings chrono and a proc-macro crate, and
//! its streaming parser yields packets without their byte offset, so an error
//! or a skipped frame could not name where it is in the file. NAV-PVT is one
//! fixed 92-byte layout and UBX framing is five fields; a scanner that skips
//! every other message (RXM-RAWX, RXM-SFRBX, the NMEA text the receiver
//! interleaves) and resynchronises after a bad checksum is ~100 lines.
//!
//! ## Framing
//!
//! ```text
//! 0xB5 0x62 | class u8 | id u8 | length u16 LE | payload | CK_A CK_B
//! ```
//!
//! CK_A/CK_B is the 8-bit Fletcher checksum over class, id, length and
//! payload. A frame whose checksum fails is not skipped by its (possibly
//! corrupt) length: the scan resumes one byte after its sync word.
//!
//! ## NAV-PVT (class 0x01, id 0x07) → [`PositionRecord`]
//!
//! * **Time**: the UTC date and time of day plus `nano`, converted to GPST
//!   (GPS − UTC leap seconds, [`gps_minus_utc_s`]: 18 s since 2017-01-01) on
//!   the crate's unix-epoch-style GPST scale ([`crate::time`]), the scale
//!   [`crate::rtklib::read_pos`] stamps `.pos` epochs with. `iTOW` is only
//!   rounded to the millisecond, so it serves as a check: the whole-second
//!   difference between it and the UTC-derived time of week is added (zero
//!   unless the leap-second table is out of date; counted in
//!   [`UbxReport::leap_second_corrections`]). On the walk_0827 log the
//!   result lies 0.54–0.58 ms after the `.pos` epochs (printed to the
//!   millisecond); the ms-rounded `iTOW` alone would be 1.0 ms off.
//! * **Height**: [`HeightDatum`]; the default, [`HeightDatum::MeanSeaLevel`]
//!   (`hMSL`), is what the walk_0827 `.pos` carries in its `height(m)`
//!   column (1601.435 m = `hMSL`; `height` above the ellipsoid is 21.39 m
//!   lower there), so `.ubx` and `.pos` of one log project to the same map.
//!   (That `.pos` is in fact the receiver's NAV-PVT written out: lat/lon,
//!   `hMSL`, velocity and Q equal NAV-PVT's at all 536 epochs.)
//! * **Velocity**: `velN, velE, velD` \[mm/s\] → ENU \[m/s\] `(velE, velN, −velD)`.
//! * **σ**: u-blox calls `hAcc` the horizontal (2-D) accuracy estimate; the
//!   record's `sigma_m` is per axis, so `sigma_m = hAcc / √2` (the walk_0827
//!   `.pos` has `sdn = sde = hAcc / √2` to 1e-7 m). `vAcc` and `sAcc` (speed)
//!   are in [`NavPvtEpoch`].
//! * **Quality**: `carrSoln` (flags bits 6–7) 2 → [`FixQuality::Fix`], 1 →
//!   [`FixQuality::Float`]; otherwise `diffSoln` → [`FixQuality::Dgps`],
//!   else [`FixQuality::Single`].
//! * **Skipped** (counted in [`UbxReport`]): no `gnssFixOK` or `fixType` < 2
//!   (no fix, dead reckoning only), `fixType` 5 (time only), `invalidLlh`,
//!   date/time not valid, and epochs not later than the previous one.
//! * **Heading**: `headVeh` when `headVehValid` (flags bit 5), converted to ψ
//!   (CCW from east); NaN otherwise. `headMot` is the course, which the
//!   front end derives from the velocity itself.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use crate::geodesy::Geodetic;
use crate::records::{FixQuality, Position, PositionRecord};
use crate::time::{seconds_from_calendar, GPS_EPOCH_S, SECONDS_PER_WEEK};

/// The UBX sync word.
pub const SYNC: [u8; 2] = [0xB5, 0x62];
/// NAV-PVT class and id.
pub const NAV_PVT_CLASS_ID: (u8, u8) = (0x01, 0x07);
/// NAV-PVT payload length of protocol ≥ 15 (u-blox 8/M8, F9) \[bytes\].
pub const NAV_PVT_LEN_BYTES: usize = 92;
/// NAV-PVT payload length of protocol 14 (u-blox 7): the first 84 bytes of
/// the same layout, without `headVeh`/`magDec` \[bytes\].
pub const NAV_PVT_V14_LEN_BYTES: usize = 84;
/// How many leading bytes [`looks_like_ubx`] examines.
pub const SNIFF_LEN_BYTES: usize = 4096;
/// Sync, class, id, length and checksum around the payload \[bytes\].
const OVERHEAD_BYTES: usize = 8;
/// UBX message classes (NAV, RXM, INF, ACK, CFG, UPD, MON, AID, TIM, ESF,
/// MGA, LOG, SEC, HNR): a frame cut by the sniff window still counts if
/// its class is one of these.
const KNOWN_CLASSES: [u8; 14] = [
    0x01, 0x02, 0x04, 0x05, 0x06, 0x09, 0x0A, 0x0B, 0x0D, 0x10, 0x13, 0x21, 0x27, 0x28,
];

/// Errors of the UBX reader; each names the file, and the byte offset where
/// there is one.
#[non_exhaustive]
#[derive(Debug, thiserror::Error)]
pub enum UbxError {
    /// The file could not be read.
    #[error("{file}: cannot read: {source}")]
    Io {
        /// The file.
        file: PathBuf,
        /// The operating-system error.
        source: std::io::Error,
    },
    /// No checksum-valid NAV-PVT frame anywhere in the file.
    #[error(
        "{file}: no UBX NAV-PVT (class 0x01 id 0x07) frame in {bytes} bytes \
         ({frames} other UBX frames); enable NAV-PVT output on the receiver"
    )]
    NoNavPvt {
        /// The file.
        file: PathBuf,
        /// File size \[bytes\].
        bytes: usize,
        /// Checksum-valid UBX frames of other messages.
        frames: usize,
    },
    /// A checksum-valid NAV-PVT frame is too short for the layout.
    #[error(
        "{file}: byte {offset}: NAV-PVT payload of {len_bytes} bytes \
         (needs {NAV_PVT_V14_LEN_BYTES} or ≥ {NAV_PVT_LEN_BYTES})"
    )]
    NavPvtLength {
        /// The file.
        file: PathBuf,
        /// Offset of the frame's sync word \[bytes\].
        offset: usize,
        /// The payload length.
        len_bytes: usize,
    },
    /// NAV-PVT frames exist but none has a usable fix.
    #[error(
        "{file}: none of {nav_pvt} NAV-PVT epochs (first at byte {first_offset}) has a usable \
         fix ({no_fix} without gnssFixOK or fixType < 2, {time_only} time-only, {invalid_time} \
         without a valid date/time, {invalid_llh} with invalidLlh)"
    )]
    NoUsableEpoch {
        /// The file.
        file: PathBuf,
        /// NAV-PVT frames read.
        nav_pvt: usize,
        /// Offset of the first NAV-PVT frame \[bytes\].
        first_offset: usize,
        /// Epochs without a fix.
        no_fix: usize,
        /// Time-only epochs.
        time_only: usize,
        /// Epochs without a valid UTC date and time.
        invalid_time: usize,
        /// Epochs flagged `invalidLlh`.
        invalid_llh: usize,
    },
}

/// Which height goes into [`Geodetic::height_m`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum HeightDatum {
    /// Height above mean sea level (NAV-PVT `hMSL`, NMEA GGA altitude):
    /// what the rtklibexplorer `.pos` files carry, so the default.
    #[default]
    MeanSeaLevel,
    /// Height above the WGS-84 ellipsoid (NAV-PVT `height`, NMEA GGA
    /// altitude + geoid separation).
    Ellipsoid,
}

/// Options of [`read_ubx`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct UbxOptions {
    /// Which height the records carry.
    pub height: HeightDatum,
}

/// One checksum-valid UBX frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct UbxFrame<'a> {
    /// Offset of the sync word in the stream \[bytes\].
    pub offset: usize,
    /// Message class.
    pub class: u8,
    /// Message id.
    pub id: u8,
    /// The payload.
    pub payload: &'a [u8],
}

/// One piece of a stream, as [`FrameScanner`] yields it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Chunk<'a> {
    /// A checksum-valid UBX frame.
    Frame(UbxFrame<'a>),
    /// Bytes between frames that are no valid UBX frame: NMEA text, RTCM,
    /// noise, frames with a bad checksum.
    Other {
        /// Offset of the first byte \[bytes\].
        offset: usize,
        /// The bytes.
        bytes: &'a [u8],
    },
}

/// Splits a byte stream into UBX frames and the bytes between them.
///
/// Never panics; total over any input. After the iteration,
/// [`FrameScanner::bad_checksums`] and [`FrameScanner::truncated_tail`] tell
/// what was resynchronised over.
#[derive(Debug, Clone)]
pub struct FrameScanner<'a> {
    bytes: &'a [u8],
    pos: usize,
    bad_checksums: usize,
    first_bad_checksum: Option<usize>,
    truncated: Option<usize>,
}

enum Candidate<'a> {
    Valid(UbxFrame<'a>),
    BadChecksum,
    RunsPastEnd,
}

fn frame_at(bytes: &[u8], s: usize) -> Candidate<'_> {
    let Some(head) = bytes.get(s..s + 6) else {
        return Candidate::RunsPastEnd;
    };
    let len = usize::from(u16::from_le_bytes([head[4], head[5]]));
    let Some(body) = bytes.get(s + 2..s + 6 + len) else {
        return Candidate::RunsPastEnd;
    };
    let Some(ck) = bytes.get(s + 6 + len..s + OVERHEAD_BYTES + len) else {
        return Candidate::RunsPastEnd;
    };
    if fletcher8(body) != [ck[0], ck[1]] {
        return Candidate::BadChecksum;
    }
    Candidate::Valid(UbxFrame {
        offset: s,
        class: head[2],
        id: head[3],
        payload: &body[4..],
    })
}

/// The UBX 8-bit Fletcher checksum (CK_A, CK_B) of `bytes`.
pub fn fletcher8(bytes: &[u8]) -> [u8; 2] {
    let (mut a, mut b) = (0u8, 0u8);
    for &x in bytes {
        a = a.wrapping_add(x);
        b = b.wrapping_add(a);
    }
    [a, b]
}

fn find_sync(bytes: &[u8], from: usize) -> Option<usize> {
    let tail = bytes.get(from..)?;
    tail.windows(2).position(|w| w == SYNC).map(|k| from + k)
}

impl<'a> FrameScanner<'a> {
    /// A scanner over `bytes`.
    pub fn new(bytes: &'a [u8]) -> Self {
        Self {
            bytes,
            pos: 0,
            bad_checksums: 0,
            first_bad_checksum: None,
            truncated: None,
        }
    }

    /// Sync words passed over so far whose frame failed its checksum (or
    /// whose length ran past the end and a valid frame followed).
    pub fn bad_checksums(&self) -> usize {
        self.bad_checksums
    }

    /// Offset of the first such sync word \[bytes\].
    pub fn first_bad_checksum(&self) -> Option<usize> {
        self.first_bad_checksum
    }

    /// Offset of a final frame cut off by the end of the stream \[bytes\].
    pub fn truncated_tail(&self) -> Option<usize> {
        self.truncated
    }

    fn note_bad(&mut self, s: usize) {
        self.bad_checksums += 1;
        self.first_bad_checksum.get_or_insert(s);
    }
}

impl<'a> Iterator for FrameScanner<'a> {
    type Item = Chunk<'a>;

    fn next(&mut self) -> Option<Chunk<'a>> {
        let bytes = self.bytes;
        let start = self.pos;
        if start >= bytes.len() {
            return None;
        }
        let mut from = start;
        loop {
            let Some(s) = find_sync(bytes, from) else {
                self.pos = bytes.len();
                return Some(Chunk::Other {
                    offset: start,
                    bytes: &bytes[start..],
                });
            };
            match frame_at(bytes, s) {
                Candidate::Valid(frame) => {
                    // A cut-off candidate before a valid frame was noise.
                    if let Some(t) = self.truncated.take() {
                        self.note_bad(t);
                    }
                    if s > start {
                        self.pos = s;
                        return Some(Chunk::Other {
                            offset: start,
                            bytes: &bytes[start..s],
                        });
                    }
                    self.pos = s + OVERHEAD_BYTES + frame.payload.len();
                    return Some(Chunk::Frame(frame));
                }
                Candidate::BadChecksum => self.note_bad(s),
                Candidate::RunsPastEnd => {
                    if let Some(t) = self.truncated.replace(s) {
                        self.note_bad(t);
                    }
                }
            }
            from = s + 1;
        }
    }
}

/// Whether `prefix` (the first bytes of a file) looks like a UBX stream: it
/// holds a checksum-valid UBX frame within the first [`SNIFF_LEN_BYTES`], or
/// a sync word with a known UBX class whose frame runs past the window.
///
/// A u-blox log often carries NMEA text too, so format detection should ask
/// this before [`crate::nmea::looks_like_nmea`].
pub fn looks_like_ubx(prefix: &[u8]) -> bool {
    let window = &prefix[..prefix.len().min(SNIFF_LEN_BYTES)];
    let mut from = 0;
    while let Some(s) = find_sync(window, from) {
        match frame_at(window, s) {
            Candidate::Valid(_) => return true,
            Candidate::RunsPastEnd => {
                let class_known = window.get(s + 2).is_some_and(|c| KNOWN_CLASSES.contains(c));
                if class_known && window.len() == SNIFF_LEN_BYTES {
                    return true;
                }
            }
            Candidate::BadChecksum => {}
        }
        from = s + 1;
    }
    false
}

/// Reads the first [`SNIFF_LEN_BYTES`] of `path` and applies [`looks_like_ubx`].
pub fn file_looks_like_ubx(path: &Path) -> Result<bool, UbxError> {
    use std::io::Read;
    let io = |source| UbxError::Io {
        file: path.to_path_buf(),
        source,
    };
    let mut buf = Vec::with_capacity(SNIFF_LEN_BYTES);
    std::fs::File::open(path)
        .map_err(io)?
        .take(SNIFF_LEN_BYTES as u64)
        .read_to_end(&mut buf)
        .map_err(io)?;
    Ok(looks_like_ubx(&buf))
}

// ------------------------------------------------------------- NAV-PVT ----

/// The NAV-PVT fields this reader uses, in the message's own units.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct NavPvt {
    /// GPS time of week of the navigation epoch, rounded \[ms\].
    pub itow_ms: u32,
    /// UTC year.
    pub year: u16,
    /// UTC month 1..=12.
    pub month: u8,
    /// UTC day 1..=31.
    pub day: u8,
    /// UTC hour 0..=23.
    pub hour: u8,
    /// UTC minute 0..=59.
    pub minute: u8,
    /// UTC second 0..=60.
    pub second: u8,
    /// Validity flags (bit 0 validDate, bit 1 validTime, bit 2 fullyResolved).
    pub valid: u8,
    /// Time accuracy estimate \[ns\].
    pub t_acc_ns: u32,
    /// Fraction of the UTC second, −1e9..1e9 \[ns\].
    pub nano_ns: i32,
    /// 0 no fix, 1 dead reckoning only, 2 2-D, 3 3-D, 4 GNSS + DR, 5 time only.
    pub fix_type: u8,
    /// bit 0 gnssFixOK, bit 1 diffSoln, bit 5 headVehValid, bits 6–7 carrSoln.
    pub flags: u8,
    /// Satellites used.
    pub num_sv: u8,
    /// Longitude \[1e-7 deg\].
    pub lon_1e7deg: i32,
    /// Latitude \[1e-7 deg\].
    pub lat_1e7deg: i32,
    /// Height above the ellipsoid \[mm\].
    pub height_mm: i32,
    /// Height above mean sea level \[mm\].
    pub h_msl_mm: i32,
    /// Horizontal accuracy estimate \[mm\].
    pub h_acc_mm: u32,
    /// Vertical accuracy estimate \[mm\].
    pub v_acc_mm: u32,
    /// NED north velocity \[mm/s\].
    pub vel_n_mmps: i32,
    /// NED east velocity \[mm/s\].
    pub vel_e_mmps: i32,
    /// NED down velocity \[mm/s\].
    pub vel_d_mmps: i32,
    /// Speed accuracy estimate \[mm/s\].
    pub s_acc_mmps: u32,
    /// Position DOP \[0.01\].
    pub p_dop_0p01: u16,
    /// flags3 (bit 0 invalidLlh); 0 in the 84-byte layout.
    pub flags3: u8,
    /// Vehicle heading, clockwise from north \[1e-5 deg\]; 0 in the 84-byte layout.
    pub head_veh_1e5deg: i32,
}

impl NavPvt {
    /// Decodes a NAV-PVT payload (≥ 84 bytes); `None` if shorter.
    pub fn decode(p: &[u8]) -> Option<Self> {
        if p.len() < NAV_PVT_V14_LEN_BYTES {
            return None;
        }
        let u4 = |o: usize| u32::from_le_bytes([p[o], p[o + 1], p[o + 2], p[o + 3]]);
        let i4 = |o: usize| i32::from_le_bytes([p[o], p[o + 1], p[o + 2], p[o + 3]]);
        let long = p.len() >= NAV_PVT_LEN_BYTES;
        Some(Self {
            itow_ms: u4(0),
            year: u16::from_le_bytes([p[4], p[5]]),
            month: p[6],
            day: p[7],
            hour: p[8],
            minute: p[9],
            second: p[10],
            valid: p[11],
            t_acc_ns: u4(12),
            nano_ns: i4(16),
            fix_type: p[20],
            flags: p[21],
            num_sv: p[23],
            lon_1e7deg: i4(24),
            lat_1e7deg: i4(28),
            height_mm: i4(32),
            h_msl_mm: i4(36),
            h_acc_mm: u4(40),
            v_acc_mm: u4(44),
            vel_n_mmps: i4(48),
            vel_e_mmps: i4(52),
            vel_d_mmps: i4(56),
            s_acc_mmps: u4(68),
            p_dop_0p01: u16::from_le_bytes([p[76], p[77]]),
            flags3: if long { p[78] } else { 0 },
            head_veh_1e5deg: if long { i4(84) } else { 0 },
        })
    }

    /// `gnssFixOK`.
    pub fn gnss_fix_ok(&self) -> bool {
        self.flags & 0x01 != 0
    }

    /// `carrSoln`: 0 none, 1 float, 2 fixed.
    pub fn carr_soln(&self) -> u8 {
        self.flags >> 6
    }

    /// GPST on the crate's unix-epoch-style scale \[s\] from the UTC date,
    /// time and `nano`, with the whole-second `iTOW` check; `None` without
    /// validDate and validTime or with fields out of range. The second
    /// value is the whole-second correction that `iTOW` asked for \[s\].
    pub fn gpst_s(&self) -> Option<(f64, f64)> {
        let in_range = self.valid & 0x03 == 0x03
            && (1..=12).contains(&self.month)
            && (1..=31).contains(&self.day)
            && self.hour <= 23
            && self.minute <= 59
            && self.second <= 60
            && self.nano_ns.unsigned_abs() <= 1_000_000_000;
        if !in_range {
            return None;
        }
        let utc_s = seconds_from_calendar(
            i64::from(self.year),
            u32::from(self.month),
            u32::from(self.day),
            u32::from(self.hour),
            u32::from(self.minute),
            f64::from(self.second),
        ) + f64::from(self.nano_ns) * 1e-9;
        let gpst_s = utc_s + gps_minus_utc_s(utc_s);
        let tow_s = (gpst_s - GPS_EPOCH_S).rem_euclid(SECONDS_PER_WEEK);
        let mut d_s = f64::from(self.itow_ms) / 1000.0 - tow_s;
        if d_s > SECONDS_PER_WEEK / 2.0 {
            d_s -= SECONDS_PER_WEEK;
        } else if d_s < -SECONDS_PER_WEEK / 2.0 {
            d_s += SECONDS_PER_WEEK;
        }
        let whole_s = d_s.round();
        Some((gpst_s + whole_s, whole_s))
    }
}

// -------------------------------------------------------- leap seconds ----

/// GPS − UTC and UTC → GPST live with the time scale ([`crate::time`]).
pub use crate::time::{gps_minus_utc_s, gpst_from_utc_s};

// --------------------------------------------------------------- reader ----

/// What a NAV-PVT epoch carries beyond its [`PositionRecord`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NavPvtEpoch {
    /// Offset of the frame's sync word \[bytes\].
    pub offset: usize,
    /// `iTOW` \[ms\].
    pub itow_ms: u32,
    /// `fixType`.
    pub fix_type: u8,
    /// `carrSoln`: 0 none, 1 float, 2 fixed.
    pub carr_soln: u8,
    /// Satellites used.
    pub num_sv: u8,
    /// Height above the ellipsoid \[m\].
    pub height_ellipsoid_m: f64,
    /// Height above mean sea level \[m\].
    pub height_msl_m: f64,
    /// Vertical 1-σ accuracy (`vAcc`) \[m\].
    pub sigma_up_m: f64,
    /// Speed 1-σ accuracy (`sAcc`) \[m/s\].
    pub sigma_speed_mps: f64,
    /// Time accuracy (`tAcc`) \[s\].
    pub sigma_time_s: f64,
    /// Position DOP.
    pub p_dop: f64,
}

/// What the reader passed over.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct UbxReport {
    /// File size \[bytes\].
    pub bytes: usize,
    /// Checksum-valid UBX frames, by (class, id).
    pub frames_by_class_id: BTreeMap<(u8, u8), usize>,
    /// Bytes outside valid frames (NMEA text, noise).
    pub non_ubx_bytes: usize,
    /// Sync words resynchronised over (see [`FrameScanner::bad_checksums`]).
    pub bad_checksums: usize,
    /// Offset of the first of them \[bytes\].
    pub first_bad_checksum: Option<usize>,
    /// Offset of a frame cut off by the end of the file \[bytes\].
    pub truncated_tail: Option<usize>,
    /// NAV-PVT frames read.
    pub nav_pvt: usize,
    /// Epochs skipped: no `gnssFixOK`, or `fixType` < 2.
    pub skipped_no_fix: usize,
    /// Epochs skipped: `fixType` 5 (time only).
    pub skipped_time_only: usize,
    /// Epochs skipped: no valid UTC date and time.
    pub skipped_invalid_time: usize,
    /// Epochs skipped: `invalidLlh`.
    pub skipped_invalid_llh: usize,
    /// Epochs skipped: not later than the previous epoch.
    pub skipped_not_increasing: usize,
    /// Epochs whose time `iTOW` moved by whole seconds (an out-of-date
    /// leap-second table).
    pub leap_second_corrections: usize,
}

impl UbxReport {
    /// Human-readable notes (one line each) for a load report.
    pub fn notes(&self, file: &Path) -> Vec<String> {
        let f = file.display();
        let mut n = vec![format!(
            "{f}: {} NAV-PVT epochs; skipped {} without fix, {} time-only, {} without valid \
             time, {} invalidLlh, {} not increasing",
            self.nav_pvt,
            self.skipped_no_fix,
            self.skipped_time_only,
            self.skipped_invalid_time,
            self.skipped_invalid_llh,
            self.skipped_not_increasing
        )];
        if self.bad_checksums > 0 {
            n.push(format!(
                "{f}: resynchronised over {} bad UBX checksums (first at byte {})",
                self.bad_checksums,
                self.first_bad_checksum.unwrap_or(0)
            ));
        }
        if let Some(o) = self.truncated_tail {
            n.push(format!(
                "{f}: last UBX frame (byte {o}) cut off by the end of the file"
            ));
        }
        if self.leap_second_corrections > 0 {
            n.push(format!(
                "{f}: {} epochs moved by whole seconds to agree with iTOW (leap-second table out of date?)",
                self.leap_second_corrections
            ));
        }
        n
    }
}

/// NAV-PVT epochs of a UBX stream.
#[derive(Debug, Clone, PartialEq)]
pub struct UbxLog {
    /// One record per usable epoch, in time order.
    pub records: Vec<PositionRecord>,
    /// Parallel to `records`: what NAV-PVT adds.
    pub epochs: Vec<NavPvtEpoch>,
    /// What was skipped.
    pub report: UbxReport,
}

/// Reads a UBX stream's NAV-PVT epochs (see the module docs).
pub fn read_ubx(path: &Path, options: &UbxOptions) -> Result<UbxLog, UbxError> {
    let bytes = std::fs::read(path).map_err(|source| UbxError::Io {
        file: path.to_path_buf(),
        source,
    })?;
    parse_ubx(path, &bytes, options)
}

enum Skip {
    NoFix,
    TimeOnly,
    InvalidTime,
    InvalidLlh,
}

fn epoch_from_pvt(
    p: &NavPvt,
    offset: usize,
    height: HeightDatum,
) -> Result<(PositionRecord, NavPvtEpoch, f64), Skip> {
    if p.fix_type == 5 {
        return Err(Skip::TimeOnly);
    }
    if !p.gnss_fix_ok() || p.fix_type < 2 {
        return Err(Skip::NoFix);
    }
    if p.flags3 & 0x01 != 0 {
        return Err(Skip::InvalidLlh);
    }
    let (t_s, leap_fix_s) = p.gpst_s().ok_or(Skip::InvalidTime)?;
    let height_ellipsoid_m = f64::from(p.height_mm) / 1000.0;
    let height_msl_m = f64::from(p.h_msl_mm) / 1000.0;
    let geo = Geodetic::from_degrees(
        f64::from(p.lat_1e7deg) * 1e-7,
        f64::from(p.lon_1e7deg) * 1e-7,
        match height {
            HeightDatum::MeanSeaLevel => height_msl_m,
            HeightDatum::Ellipsoid => height_ellipsoid_m,
        },
    );
    let quality = match p.carr_soln() {
        2 => FixQuality::Fix,
        1 => FixQuality::Float,
        _ if p.flags & 0x02 != 0 => FixQuality::Dgps,
        _ => FixQuality::Single,
    };
    let psi_rad = if p.flags & 0x20 != 0 {
        // Clockwise from north → counter-clockwise from east.
        let cw_deg = f64::from(p.head_veh_1e5deg) * 1e-5;
        vdbench_types::wrap_angle((90.0 - cw_deg).to_radians())
    } else {
        f64::NAN
    };
    let record = PositionRecord {
        t_s,
        position: Position::Geodetic(geo),
        sigma_m: f64::from(p.h_acc_mm) / 1000.0 / std::f64::consts::SQRT_2,
        quality: Some(quality),
        vel_enu_mps: [
            f64::from(p.vel_e_mmps) / 1000.0,
            f64::from(p.vel_n_mmps) / 1000.0,
            -f64::from(p.vel_d_mmps) / 1000.0,
        ],
        psi_rad,
    };
    let epoch = NavPvtEpoch {
        offset,
        itow_ms: p.itow_ms,
        fix_type: p.fix_type,
        carr_soln: p.carr_soln(),
        num_sv: p.num_sv,
        height_ellipsoid_m,
        height_msl_m,
        sigma_up_m: f64::from(p.v_acc_mm) / 1000.0,
        sigma_speed_mps: f64::from(p.s_acc_mmps) / 1000.0,
        sigma_time_s: f64::from(p.t_acc_ns) * 1e-9,
        p_dop: f64::from(p.p_dop_0p01) * 0.01,
    };
    Ok((record, epoch, leap_fix_s))
}

/// Parses a UBX stream held in memory (see [`read_ubx`]); `path` only names
/// the file in errors and notes. Never panics.
pub fn parse_ubx(path: &Path, bytes: &[u8], options: &UbxOptions) -> Result<UbxLog, UbxError> {
    let mut report = UbxReport {
        bytes: bytes.len(),
        ..UbxReport::default()
    };
    let (mut records, mut epochs) = (Vec::new(), Vec::new());
    let mut first_pvt: Option<usize> = None;
    let mut scanner = FrameScanner::new(bytes);
    for chunk in scanner.by_ref() {
        let f = match chunk {
            Chunk::Other { bytes, .. } => {
                report.non_ubx_bytes += bytes.len();
                continue;
            }
            Chunk::Frame(f) => f,
        };
        *report
            .frames_by_class_id
            .entry((f.class, f.id))
            .or_default() += 1;
        if (f.class, f.id) != NAV_PVT_CLASS_ID {
            continue;
        }
        report.nav_pvt += 1;
        first_pvt.get_or_insert(f.offset);
        let pvt = NavPvt::decode(f.payload).ok_or_else(|| UbxError::NavPvtLength {
            file: path.to_path_buf(),
            offset: f.offset,
            len_bytes: f.payload.len(),
        })?;
        match epoch_from_pvt(&pvt, f.offset, options.height) {
            Ok((rec, ep, leap_fix_s)) => {
                if records
                    .last()
                    .is_some_and(|p: &PositionRecord| rec.t_s <= p.t_s)
                {
                    report.skipped_not_increasing += 1;
                    continue;
                }
                if leap_fix_s != 0.0 {
                    report.leap_second_corrections += 1;
                }
                records.push(rec);
                epochs.push(ep);
            }
            Err(Skip::NoFix) => report.skipped_no_fix += 1,
            Err(Skip::TimeOnly) => report.skipped_time_only += 1,
            Err(Skip::InvalidTime) => report.skipped_invalid_time += 1,
            Err(Skip::InvalidLlh) => report.skipped_invalid_llh += 1,
        }
    }
    report.bad_checksums = scanner.bad_checksums();
    report.first_bad_checksum = scanner.first_bad_checksum();
    report.truncated_tail = scanner.truncated_tail();
    let Some(first_offset) = first_pvt else {
        return Err(UbxError::NoNavPvt {
            file: path.to_path_buf(),
            bytes: bytes.len(),
            frames: report.frames_by_class_id.values().sum(),
        });
    };
    if records.is_empty() {
        return Err(UbxError::NoUsableEpoch {
            file: path.to_path_buf(),
            nav_pvt: report.nav_pvt,
            first_offset,
            no_fix: report.skipped_no_fix,
            time_only: report.skipped_time_only,
            invalid_time: report.skipped_invalid_time,
            invalid_llh: report.skipped_invalid_llh,
        });
    }
    Ok(UbxLog {
        records,
        epochs,
        report,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::time::parse_calendar;
    use proptest::prelude::*;

    /// A UBX frame around `payload`.
    pub(crate) fn frame(class: u8, id: u8, payload: &[u8]) -> Vec<u8> {
        let mut f = vec![0xB5, 0x62, class, id];
        f.extend_from_slice(&(payload.len() as u16).to_le_bytes());
        f.extend_from_slice(payload);
        let ck = fletcher8(&f[2..]);
        f.extend_from_slice(&ck);
        f
    }

    /// The first epoch of the walk_0827 log (byte 2328 of gnss_1730.ubx).
    fn walk_pvt() -> NavPvt {
        NavPvt {
            itow_ms: 408_639_750,
            year: 2025,
            month: 8,
            day: 28,
            hour: 17,
            minute: 30,
            second: 21,
            valid: 0x37,
            t_acc_ns: 21,
            nano_ns: 749_542_955,
            fix_type: 3,
            flags: 0x83,
            num_sv: 25,
            lon_1e7deg: -1_051_471_665,
            lat_1e7deg: 400_966_916,
            height_mm: 1_580_048,
            h_msl_mm: 1_601_435,
            h_acc_mm: 14,
            v_acc_mm: 10,
            vel_n_mmps: 1,
            vel_e_mmps: -2,
            vel_d_mmps: -27,
            s_acc_mmps: 70,
            p_dop_0p01: 123,
            flags3: 0,
            head_veh_1e5deg: 0,
        }
    }

    fn encode(p: &NavPvt) -> Vec<u8> {
        let mut b = vec![0u8; NAV_PVT_LEN_BYTES];
        let mut put = |o: usize, v: &[u8]| b[o..o + v.len()].copy_from_slice(v);
        put(0, &p.itow_ms.to_le_bytes());
        put(4, &p.year.to_le_bytes());
        put(6, &[p.month, p.day, p.hour, p.minute, p.second, p.valid]);
        put(12, &p.t_acc_ns.to_le_bytes());
        put(16, &p.nano_ns.to_le_bytes());
        put(20, &[p.fix_type, p.flags, 0, p.num_sv]);
        put(24, &p.lon_1e7deg.to_le_bytes());
        put(28, &p.lat_1e7deg.to_le_bytes());
        put(32, &p.height_mm.to_le_bytes());
        put(36, &p.h_msl_mm.to_le_bytes());
        put(40, &p.h_acc_mm.to_le_bytes());
        put(44, &p.v_acc_mm.to_le_bytes());
        put(48, &p.vel_n_mmps.to_le_bytes());
        put(52, &p.vel_e_mmps.to_le_bytes());
        put(56, &p.vel_d_mmps.to_le_bytes());
        put(68, &p.s_acc_mmps.to_le_bytes());
        put(76, &p.p_dop_0p01.to_le_bytes());
        put(78, &[p.flags3]);
        put(84, &p.head_veh_1e5deg.to_le_bytes());
        b
    }

    fn pvt_frame(p: &NavPvt) -> Vec<u8> {
        frame(0x01, 0x07, &encode(p))
    }

    /// `p` advanced by `k` quarter seconds (UTC fields, nano and iTOW).
    fn later(p: &NavPvt, k: u32) -> NavPvt {
        let mut q = *p;
        let ns = i64::from(p.nano_ns) + i64::from(k) * 250_000_000;
        q.second = p.second + (ns / 1_000_000_000) as u8;
        q.nano_ns = (ns % 1_000_000_000) as i32;
        q.itow_ms = p.itow_ms + 250 * k;
        q
    }

    #[test]
    fn fletcher_by_hand() {
        // MON-VER poll: B5 62 0A 04 00 00 | 0E 34 (u-blox interface manual).
        // a: 0A, 0E, 0E, 0E; b: 0A, 18, 26, 34.
        assert_eq!(fletcher8(&[0x0A, 0x04, 0x00, 0x00]), [0x0E, 0x34]);
        assert_eq!(
            frame(0x0A, 0x04, &[]),
            [0xB5, 0x62, 0x0A, 0x04, 0, 0, 0x0E, 0x34]
        );
    }

    #[test]
    fn scanner_skips_text_resyncs_and_notes_the_cut_tail() {
        let mut s = b"$GNGGA,junk*00\r\n".to_vec();
        let a = frame(0x02, 0x15, &[1, 2, 3]);
        let mut bad = frame(0x02, 0x13, &[9; 5]);
        *bad.last_mut().unwrap() ^= 0xFF;
        let b = frame(0x01, 0x07, &[7; 4]);
        let text_len = s.len();
        s.extend_from_slice(&a);
        s.extend_from_slice(&bad);
        s.extend_from_slice(&b);
        let tail_at = s.len();
        s.extend_from_slice(&frame(0x02, 0x15, &[0; 40])[..20]);
        let mut sc = FrameScanner::new(&s);
        let chunks: Vec<Chunk> = sc.by_ref().collect();
        assert_eq!(chunks.len(), 5, "{chunks:?}");
        assert!(matches!(chunks[0], Chunk::Other { offset: 0, bytes } if bytes.len() == text_len));
        assert!(
            matches!(chunks[1], Chunk::Frame(f) if f.offset == text_len && f.payload == [1, 2, 3])
        );
        let bad_at = text_len + a.len();
        assert!(
            matches!(chunks[2], Chunk::Other { offset, bytes } if offset == bad_at && bytes.len() == bad.len())
        );
        assert!(matches!(chunks[3], Chunk::Frame(f) if (f.class, f.id) == (1, 7)));
        assert!(matches!(chunks[4], Chunk::Other { offset, .. } if offset == tail_at));
        assert_eq!(sc.bad_checksums(), 1);
        assert_eq!(sc.first_bad_checksum(), Some(bad_at));
        assert_eq!(sc.truncated_tail(), Some(tail_at));
    }

    #[test]
    fn walk_epoch_converts() {
        let p = walk_pvt();
        assert_eq!(NavPvt::decode(&encode(&p)), Some(p));
        let (r, e, fix) = epoch_from_pvt(&p, 2328, HeightDatum::MeanSeaLevel)
            .ok()
            .unwrap();
        // UTC 17:30:21.749542955 + 18 s = GPST 17:30:39.749542955.
        let want = parse_calendar("2025/08/28", "17:30:39.749542955").unwrap();
        assert!((r.t_s - want).abs() < 1e-6, "{} vs {want}", r.t_s);
        assert_eq!(fix, 0.0);
        let Position::Geodetic(g) = r.position else {
            panic!("geodetic")
        };
        assert!((g.lat_rad.to_degrees() - 40.096_691_6).abs() < 1e-12);
        assert!((g.lon_rad.to_degrees() + 105.147_166_5).abs() < 1e-12);
        assert_eq!(g.height_m, 1601.435);
        assert_eq!(r.quality, Some(FixQuality::Fix));
        assert_eq!(r.vel_enu_mps, [-0.002, 0.001, 0.027]);
        assert!((r.sigma_m - 0.014 / 2f64.sqrt()).abs() < 1e-15);
        assert!(r.psi_rad.is_nan());
        assert_eq!(
            (e.sigma_up_m, e.sigma_speed_mps, e.carr_soln),
            (0.01, 0.07, 2)
        );
        assert!((e.p_dop - 1.23).abs() < 1e-12);
        let (r, ..) = epoch_from_pvt(&p, 0, HeightDatum::Ellipsoid).ok().unwrap();
        assert!(matches!(r.position, Position::Geodetic(g) if g.height_m == 1580.048));
    }

    #[test]
    fn quality_heading_and_skips() {
        let q = |flags: u8, fix_type: u8| {
            let p = NavPvt {
                flags,
                fix_type,
                ..walk_pvt()
            };
            epoch_from_pvt(&p, 0, HeightDatum::default()).map(|(r, ..)| r.quality.unwrap())
        };
        assert!(matches!(q(0x43, 3), Ok(FixQuality::Float)));
        assert!(matches!(q(0x03, 3), Ok(FixQuality::Dgps)));
        assert!(matches!(q(0x01, 2), Ok(FixQuality::Single)));
        assert!(matches!(q(0x01, 4), Ok(FixQuality::Single)));
        assert!(matches!(q(0x82, 3), Err(Skip::NoFix)));
        assert!(matches!(q(0x01, 1), Err(Skip::NoFix)));
        assert!(matches!(q(0x01, 5), Err(Skip::TimeOnly)));
        let bad_time = NavPvt {
            valid: 0x01,
            ..walk_pvt()
        };
        assert!(matches!(
            epoch_from_pvt(&bad_time, 0, HeightDatum::default()),
            Err(Skip::InvalidTime)
        ));
        let llh = NavPvt {
            flags3: 1,
            ..walk_pvt()
        };
        assert!(matches!(
            epoch_from_pvt(&llh, 0, HeightDatum::default()),
            Err(Skip::InvalidLlh)
        ));
        // headVeh 30° clockwise from north = ψ 60° CCW from east.
        let hv = NavPvt {
            flags: 0x83 | 0x20,
            head_veh_1e5deg: 3_000_000,
            ..walk_pvt()
        };
        let (r, ..) = epoch_from_pvt(&hv, 0, HeightDatum::default()).ok().unwrap();
        assert!((r.psi_rad - 60f64.to_radians()).abs() < 1e-12);
    }

    #[test]
    fn leap_seconds() {
        let at = |y, m, d| (crate::time::days_from_civil(y, m, d) * 86_400) as f64;
        assert_eq!(gps_minus_utc_s(at(1980, 1, 6)), 0.0);
        assert_eq!(gps_minus_utc_s(at(2016, 12, 31)), 17.0);
        assert_eq!(gps_minus_utc_s(at(2017, 1, 1)), 18.0);
        assert_eq!(gps_minus_utc_s(at(2025, 8, 28)), 18.0);
        assert_eq!(gpst_from_utc_s(at(2009, 1, 1)), at(2009, 1, 1) + 15.0);
        // iTOW one second later than UTC + 18 s: a leap second the table lacks.
        let p = NavPvt {
            itow_ms: walk_pvt().itow_ms + 1000,
            ..walk_pvt()
        };
        let (t, fix) = p.gpst_s().unwrap();
        assert_eq!(fix, 1.0);
        assert!((t - walk_pvt().gpst_s().unwrap().0 - 1.0).abs() < 1e-9);
    }

    #[test]
    fn parse_stream_counts_and_errors() {
        let path = Path::new("robot.ubx");
        let p0 = walk_pvt();
        let mut s = frame(0x02, 0x15, &[0; 16]);
        s.extend(pvt_frame(&p0));
        s.extend(pvt_frame(&NavPvt {
            flags: 0,
            ..later(&p0, 1)
        }));
        s.extend(pvt_frame(&p0)); // a repeat: not increasing
        s.extend(pvt_frame(&later(&p0, 2)));
        s.extend_from_slice(&pvt_frame(&later(&p0, 3))[..50]);
        let log = parse_ubx(path, &s, &UbxOptions::default()).unwrap();
        assert_eq!(log.records.len(), 2);
        assert!((log.records[1].t_s - log.records[0].t_s - 0.5).abs() < 1e-6);
        assert_eq!(log.epochs[0].offset, 24);
        let r = &log.report;
        assert_eq!(
            (r.nav_pvt, r.skipped_no_fix, r.skipped_not_increasing),
            (4, 1, 1)
        );
        assert_eq!(r.frames_by_class_id[&(2, 0x15)], 1);
        assert_eq!(r.truncated_tail, Some(s.len() - 50));
        assert_eq!(log.report.notes(path).len(), 2);

        let none = frame(0x02, 0x15, &[0; 16]);
        let e = parse_ubx(path, &none, &UbxOptions::default()).unwrap_err();
        assert!(matches!(e, UbxError::NoNavPvt { frames: 1, .. }));
        assert!(
            e.to_string().starts_with("robot.ubx: no UBX NAV-PVT"),
            "{e}"
        );
        let mut short = none.clone();
        short.extend(frame(0x01, 0x07, &[0; 40]));
        let e = parse_ubx(path, &short, &UbxOptions::default()).unwrap_err();
        assert!(matches!(
            e,
            UbxError::NavPvtLength {
                offset: 24,
                len_bytes: 40,
                ..
            }
        ));
        assert!(e.to_string().contains("byte 24"), "{e}");
        let nofix = pvt_frame(&NavPvt { fix_type: 0, ..p0 });
        let e = parse_ubx(path, &nofix, &UbxOptions::default()).unwrap_err();
        assert!(
            matches!(
                e,
                UbxError::NoUsableEpoch {
                    nav_pvt: 1,
                    no_fix: 1,
                    ..
                }
            ),
            "{e}"
        );
    }

    #[test]
    fn sniffing() {
        let mut s = b"$GNTXT,01,01,02,u-blox*00\r\n".to_vec();
        assert!(!looks_like_ubx(&s));
        s.extend(pvt_frame(&walk_pvt()));
        assert!(looks_like_ubx(&s));
        assert!(!looks_like_ubx(&[0xB5, 0x62, 0x01]));
        assert!(!looks_like_ubx(&[0u8; 10_000]));
        // A RAWX frame cut by the window still counts.
        let mut big = vec![0u8; 100];
        big.extend(frame(0x02, 0x15, &[0; 8000]));
        assert!(looks_like_ubx(&big[..SNIFF_LEN_BYTES]));
    }

    proptest! {
        #![proptest_config(ProptestConfig {
            cases: 256,
            rng_seed: proptest::test_runner::RngSeed::Fixed(22),
            ..ProptestConfig::default()
        })]

        #[test]
        fn random_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..2048)) {
            let _ = parse_ubx(Path::new("r.ubx"), &bytes, &UbxOptions::default());
            let _ = looks_like_ubx(&bytes);
            let n: usize = FrameScanner::new(&bytes).map(|c| match c {
                Chunk::Frame(f) => f.payload.len() + OVERHEAD_BYTES,
                Chunk::Other { bytes, .. } => bytes.len(),
            }).sum();
            // The chunks tile the input.
            prop_assert_eq!(n, bytes.len());
        }

        #[test]
        fn mutated_frames_never_panic(
            edits in proptest::collection::vec((any::<usize>(), any::<u8>()), 0..12),
            cut in any::<usize>(),
        ) {
            let p0 = walk_pvt();
            let mut s = Vec::new();
            for k in 0..4 {
                s.extend(pvt_frame(&later(&p0, k)));
                s.extend_from_slice(b"$GNGGA,1*00\r\n");
            }
            for (at, v) in edits {
                let i = at % s.len();
                s[i] = v;
            }
            s.truncate(cut % (s.len() + 1));
            if let Ok(log) = parse_ubx(Path::new("m.ubx"), &s, &UbxOptions::default()) {
                prop_assert_eq!(log.records.len(), log.epochs.len());
                prop_assert!(log.records.windows(2).all(|w| w[1].t_s > w[0].t_s));
            }
        }
    }
}
