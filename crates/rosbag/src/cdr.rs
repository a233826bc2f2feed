//! A small reader and writer of OMG CDR (XCDR1, "plain" CDR) as ROS 2's
//! default middleware serialises messages into a bag.
//!
//! A serialised message starts with a 4-byte encapsulation header: bytes 0–1
//! are the representation identifier (`00 01` CDR little-endian, `00 00`
//! CDR big-endian), bytes 2–3 options (ignored). Each primitive is then
//! aligned to its own size (at most 8) *relative to the end of that header*.
//! A string is a `u32` length counting the terminating NUL, then the bytes
//! and the NUL; a sequence a `u32` count then its elements; a fixed array
//! just its elements.
//!
//! Hand-written rather than a crate: the four message types need eight
//! primitive reads, and a reader that reports *which field* and *which byte
//! offset* failed is what a user of a broken bag needs.

/// Why a CDR payload could not be read: the byte offset (counted from the
/// start of the payload, header included) and what was expected there.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct CdrError {
    /// Offset into the serialised message \[bytes\].
    pub offset: usize,
    /// What went wrong.
    pub detail: String,
}

impl std::fmt::Display for CdrError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "at byte {}: {}", self.offset, self.detail)
    }
}

/// Reads one CDR-serialised message.
#[derive(Debug, Clone)]
pub struct CdrReader<'a> {
    buf: &'a [u8],
    pos: usize,
    little_endian: bool,
}

/// The encapsulation header's length \[bytes\]; alignment counts from its end.
const HEADER_LEN: usize = 4;

impl<'a> CdrReader<'a> {
    /// Checks the encapsulation header (CDR_LE or CDR_BE; PL_CDR and XCDR2
    /// are refused with their identifier).
    pub fn new(buf: &'a [u8]) -> Result<Self, CdrError> {
        let Some(head) = buf.get(..HEADER_LEN) else {
            return Err(CdrError {
                offset: 0,
                detail: format!(
                    "{} bytes: too short for the 4-byte CDR encapsulation header",
                    buf.len()
                ),
            });
        };
        let little_endian = match (head[0], head[1]) {
            (0, 1) => true,
            (0, 0) => false,
            (a, b) => {
                return Err(CdrError {
                    offset: 0,
                    detail: format!(
                        "encapsulation {a:02x} {b:02x} is not plain CDR (00 00 big-endian, 00 01 little-endian)"
                    ),
                })
            }
        };
        Ok(Self {
            buf,
            pos: HEADER_LEN,
            little_endian,
        })
    }

    /// The current offset \[bytes\] from the start of the message.
    pub fn offset(&self) -> usize {
        self.pos
    }

    /// Bytes not read yet.
    pub fn remaining(&self) -> usize {
        self.buf.len().saturating_sub(self.pos)
    }

    fn align(&mut self, n: usize) {
        let rel = self.pos - HEADER_LEN;
        let pad = (n - rel % n) % n;
        self.pos += pad;
    }

    fn take<const N: usize>(&mut self, what: &str) -> Result<[u8; N], CdrError> {
        self.align(N);
        let end = self.pos + N;
        match self.buf.get(self.pos..end) {
            Some(b) => {
                let mut a = [0u8; N];
                a.copy_from_slice(b);
                self.pos = end;
                if self.little_endian {
                    Ok(a)
                } else {
                    a.reverse();
                    Ok(a)
                }
            }
            None => Err(CdrError {
                offset: self.pos.min(self.buf.len()),
                detail: format!(
                    "the message ends before its {what} ({} bytes, {} left)",
                    N,
                    self.remaining()
                ),
            }),
        }
    }

    /// An `int8`.
    pub fn i8(&mut self) -> Result<i8, CdrError> {
        Ok(i8::from_le_bytes(self.take::<1>("int8")?))
    }

    /// A `uint8`.
    pub fn u8(&mut self) -> Result<u8, CdrError> {
        Ok(self.take::<1>("uint8")?[0])
    }

    /// A `uint16`.
    pub fn u16(&mut self) -> Result<u16, CdrError> {
        Ok(u16::from_le_bytes(self.take::<2>("uint16")?))
    }

    /// An `int32`.
    pub fn i32(&mut self) -> Result<i32, CdrError> {
        Ok(i32::from_le_bytes(self.take::<4>("int32")?))
    }

    /// A `uint32`.
    pub fn u32(&mut self) -> Result<u32, CdrError> {
        Ok(u32::from_le_bytes(self.take::<4>("uint32")?))
    }

    /// A `float64`.
    pub fn f64(&mut self) -> Result<f64, CdrError> {
        Ok(f64::from_le_bytes(self.take::<8>("float64")?))
    }

    /// A fixed array `float64[N]`.
    pub fn f64_array<const N: usize>(&mut self) -> Result<[f64; N], CdrError> {
        let mut out = [0.0; N];
        for v in &mut out {
            *v = self.f64()?;
        }
        Ok(out)
    }

    /// A `string` (UTF-8 checked; the NUL terminator required).
    pub fn string(&mut self) -> Result<String, CdrError> {
        let at = self.offset();
        let len = self.u32()? as usize;
        if len == 0 {
            // Some writers emit an empty string as length 0 (no NUL).
            return Ok(String::new());
        }
        let start = self.pos;
        let Some(bytes) = start
            .checked_add(len)
            .and_then(|end| self.buf.get(start..end))
        else {
            return Err(CdrError {
                offset: at,
                detail: format!(
                    "a string of {len} bytes, but only {} bytes are left",
                    self.remaining()
                ),
            });
        };
        let (text, nul) = bytes.split_at(len - 1);
        if nul != [0] {
            return Err(CdrError {
                offset: at,
                detail: "a string without its NUL terminator".into(),
            });
        }
        let s = std::str::from_utf8(text).map_err(|e| CdrError {
            offset: start + e.valid_up_to(),
            detail: "a string that is not UTF-8".into(),
        })?;
        self.pos = start + len;
        Ok(s.to_owned())
    }
}

/// Writes one CDR little-endian message (the bench, the tests and the bad-bag
/// fixtures make bags with it; `vdbench` itself never writes CDR).
#[derive(Debug, Clone, Default)]
pub struct CdrWriter {
    buf: Vec<u8>,
}

impl CdrWriter {
    /// A message with the CDR_LE encapsulation header.
    pub fn new() -> Self {
        Self {
            buf: vec![0, 1, 0, 0],
        }
    }

    fn align(&mut self, n: usize) {
        while (self.buf.len() - HEADER_LEN) % n != 0 {
            self.buf.push(0);
        }
    }

    /// An `int8`.
    pub fn i8(&mut self, v: i8) -> &mut Self {
        self.buf.extend(v.to_le_bytes());
        self
    }

    /// A `uint8`.
    pub fn u8(&mut self, v: u8) -> &mut Self {
        self.buf.push(v);
        self
    }

    /// A `uint16`.
    pub fn u16(&mut self, v: u16) -> &mut Self {
        self.align(2);
        self.buf.extend(v.to_le_bytes());
        self
    }

    /// An `int32`.
    pub fn i32(&mut self, v: i32) -> &mut Self {
        self.align(4);
        self.buf.extend(v.to_le_bytes());
        self
    }

    /// A `uint32`.
    pub fn u32(&mut self, v: u32) -> &mut Self {
        self.align(4);
        self.buf.extend(v.to_le_bytes());
        self
    }

    /// A `float64`.
    pub fn f64(&mut self, v: f64) -> &mut Self {
        self.align(8);
        self.buf.extend(v.to_le_bytes());
        self
    }

    /// Several `float64`s (a fixed array, or consecutive fields).
    pub fn f64s(&mut self, v: &[f64]) -> &mut Self {
        for &x in v {
            self.f64(x);
        }
        self
    }

    /// A `string` with its NUL terminator.
    pub fn string(&mut self, s: &str) -> &mut Self {
        let len = u32::try_from(s.len() + 1).unwrap_or(u32::MAX);
        self.u32(len);
        self.buf.extend(s.as_bytes());
        self.buf.push(0);
        self
    }

    /// The serialised bytes.
    pub fn into_bytes(self) -> Vec<u8> {
        self.buf
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn little_endian_with_alignment_after_the_header() {
        // header, i32 sec = 5 (offset 4), u32 ns = 7, string "ab" (len 3),
        // 1 pad byte to an 8-aligned (relative) f64 = 1.5.
        let mut b = vec![0, 1, 0, 0];
        b.extend(5i32.to_le_bytes());
        b.extend(7u32.to_le_bytes());
        b.extend(3u32.to_le_bytes());
        b.extend(b"ab\0");
        // relative offset now 4+4+4+3 = 15 → pad 1 to 16.
        b.push(0xEE);
        b.extend(1.5f64.to_le_bytes());
        let mut r = CdrReader::new(&b).unwrap();
        assert_eq!(r.i32().unwrap(), 5);
        assert_eq!(r.u32().unwrap(), 7);
        assert_eq!(r.string().unwrap(), "ab");
        assert_eq!(r.f64().unwrap(), 1.5);
        assert_eq!(r.remaining(), 0);
    }

    #[test]
    fn big_endian_reads_the_same_values() {
        let mut b = vec![0, 0, 0, 0];
        b.push(0xFF); // i8 = -1
        b.push(0); // pad to 2
        b.extend(300u16.to_be_bytes());
        b.extend([0; 4]); // pad to 8 (relative 4 → 8)
        b.extend((-2.25f64).to_be_bytes());
        let mut r = CdrReader::new(&b).unwrap();
        assert_eq!(r.i8().unwrap(), -1);
        assert_eq!(r.u16().unwrap(), 300);
        assert_eq!(r.f64().unwrap(), -2.25);
    }

    #[test]
    fn the_writer_round_trips() {
        let mut w = CdrWriter::new();
        w.i32(-3)
            .u32(9)
            .string("imu_link")
            .i8(-1)
            .u16(2)
            .f64s(&[0.5, 2.0]);
        let b = w.into_bytes();
        let mut r = CdrReader::new(&b).unwrap();
        assert_eq!(r.i32().unwrap(), -3);
        assert_eq!(r.u32().unwrap(), 9);
        assert_eq!(r.string().unwrap(), "imu_link");
        assert_eq!(r.i8().unwrap(), -1);
        assert_eq!(r.u16().unwrap(), 2);
        assert_eq!(r.f64_array::<2>().unwrap(), [0.5, 2.0]);
    }

    #[test]
    fn short_and_foreign_payloads_are_errors_with_offsets() {
        assert_eq!(CdrReader::new(&[0, 1]).unwrap_err().offset, 0);
        let e = CdrReader::new(&[0, 3, 0, 0]).unwrap_err();
        assert!(e.detail.contains("00 03"), "{e}");
        let mut r = CdrReader::new(&[0, 1, 0, 0, 1, 2]).unwrap();
        let e = r.f64().unwrap_err();
        assert_eq!(e.offset, 4);
        assert!(e.detail.contains("float64"), "{e}");
        // A string length past the end.
        let mut b = vec![0, 1, 0, 0];
        b.extend(100u32.to_le_bytes());
        b.extend(b"abc\0");
        let e = CdrReader::new(&b).unwrap().string().unwrap_err();
        assert!(e.detail.contains("100 bytes"), "{e}");
        // No NUL.
        let mut b = vec![0, 1, 0, 0];
        b.extend(2u32.to_le_bytes());
        b.extend(b"ab");
        let e = CdrReader::new(&b).unwrap().string().unwrap_err();
        assert!(e.detail.contains("NUL"), "{e}");
        // A huge length does not overflow.
        let mut b = vec![0, 1, 0, 0];
        b.extend(u32::MAX.to_le_bytes());
        assert!(CdrReader::new(&b).unwrap().string().is_err());
    }
}
