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
#[path = "ubx_tests.rs"]
mod tests;
