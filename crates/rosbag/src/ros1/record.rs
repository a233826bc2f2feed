//! The record layer of a ROS 1 bag (format 2.0): every record is
//! `header_len u32, header, data_len u32, data`; the header is a list of
//! fields `field_len u32, name=value` (the name ASCII, the value binary),
//! one of them `op` (1 byte), the record's kind. Chunks hold connection and
//! message records, uncompressed, bz2 or lz4 (the LZ4 frame format).
//!
//! Every length read from the file is checked against the bytes that are
//! there before anything is sliced or allocated; a chunk decompresses to at
//! most its header's `size` and at most [`CHUNK_LIMIT_BYTES`].

use std::borrow::Cow;
use std::io::Read;

/// `#ROSBAG V2.0\n`, the first 13 bytes of every bag of format 2.0.
pub const MAGIC: &[u8] = b"#ROSBAG V2.0\n";

/// Record kinds (the `op` header field).
pub mod op {
    /// A message (in a chunk).
    pub const MESSAGE_DATA: u8 = 0x02;
    /// The bag header (the first record).
    pub const BAG_HEADER: u8 = 0x03;
    /// Index data: the times and offsets of one connection's messages in
    /// the chunk before it.
    pub const INDEX_DATA: u8 = 0x04;
    /// A chunk of connection and message records.
    pub const CHUNK: u8 = 0x05;
    /// A connection: topic, type, md5sum, message definition.
    pub const CONNECTION: u8 = 0x07;
    /// Chunk info (index section): a chunk's position, time span and
    /// message count per connection.
    pub const CHUNK_INFO: u8 = 0x06;
}

/// The largest decompressed chunk \[bytes\]: rosbag writes chunks of
/// 768 KiB (`rosbag record --chunksize`, default), PyPI rosbags 1 MiB; a
/// corrupt `size` asks for at most this.
pub const CHUNK_LIMIT_BYTES: usize = 512 << 20;

/// A structural problem, with its byte offset in the text.
pub(crate) type Problem = String;

/// One record: its `op`, its header fields and its data, borrowed from
/// the buffer; `offset` is where it starts, `end` where the next one does.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Record<'a> {
    pub op: u8,
    pub offset: usize,
    pub end: usize,
    pub header: Header<'a>,
    pub data: &'a [u8],
}

/// The fields of a record header, checked well-formed when read.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Header<'a> {
    fields: &'a [u8],
    /// Where the header's fields start in the buffer (for messages).
    offset: usize,
}

fn u32_at(buf: &[u8], at: usize) -> Option<u32> {
    let b = buf.get(at..at.checked_add(4)?)?;
    Some(u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
}

/// `len u32` then `len` bytes at `at`: the bytes and the offset after them
/// (a problem names the record starting at `record`).
fn length_prefixed<'a>(
    buf: &'a [u8],
    at: usize,
    record: usize,
    what: &str,
) -> Result<(&'a [u8], usize), Problem> {
    let left = buf.len().saturating_sub(at);
    let n = u32_at(buf, at).ok_or_else(|| {
        format!("truncated record at byte {record}: {left} bytes left at byte {at}, too few for its {what} length")
    })? as usize;
    let start = at + 4;
    let end = start
        .checked_add(n)
        .filter(|&e| e <= buf.len())
        .ok_or_else(|| {
            format!(
                "truncated record at byte {record}: its {what} is {n} bytes, {} bytes are left",
                left - 4
            )
        })?;
    Ok((&buf[start..end], end))
}

/// Reads the record starting at `at` (`buf` is the file, or a chunk's
/// decompressed data).
pub(crate) fn read_record(buf: &[u8], at: usize) -> Result<Record<'_>, Problem> {
    let (fields, after_header) = length_prefixed(buf, at, at, "header")?;
    let header = Header::parse(fields, at + 4)?;
    let op = match header.get(b"op") {
        Some([op]) => *op,
        Some(v) => {
            return Err(format!(
                "record at byte {at}: its op field has {} bytes, not 1",
                v.len()
            ))
        }
        None => return Err(format!("record at byte {at}: its header has no op field")),
    };
    let (data, end) = length_prefixed(buf, after_header, at, "data")?;
    Ok(Record {
        op,
        offset: at,
        end,
        header,
        data,
    })
}

impl<'a> Header<'a> {
    /// Checks every field: its length within the header, a `=` after a
    /// non-empty ASCII name.
    pub(crate) fn parse(fields: &'a [u8], offset: usize) -> Result<Self, Problem> {
        let h = Self { fields, offset };
        let mut at = 0;
        while at < fields.len() {
            let (field, next) = length_prefixed(fields, at, 0, "header field").map_err(|_| {
                format!(
                    "record header at byte {}: a field at byte {} runs past the header's end",
                    offset,
                    offset + at
                )
            })?;
            match field.iter().position(|&b| b == b'=') {
                Some(eq) if eq > 0 && field[..eq].iter().all(|b| b.is_ascii_graphic()) => {}
                _ => {
                    return Err(format!(
                        "record header at byte {}: the field at byte {} is not name=value",
                        offset,
                        offset + at
                    ))
                }
            }
            at = next;
        }
        Ok(h)
    }

    /// Every field as (name, value), in order.
    pub(crate) fn fields(&self) -> impl Iterator<Item = (&'a [u8], &'a [u8])> + 'a {
        let buf = self.fields;
        let mut at = 0;
        std::iter::from_fn(move || {
            // Parse checked every length; a failure here ends the list.
            let (field, next) = length_prefixed(buf, at, 0, "field").ok()?;
            at = next;
            let eq = field.iter().position(|&b| b == b'=')?;
            Some((&field[..eq], &field[eq + 1..]))
        })
    }

    /// The value of the first field called `name`.
    pub(crate) fn get(&self, name: &[u8]) -> Option<&'a [u8]> {
        self.fields().find(|(n, _)| *n == name).map(|(_, v)| v)
    }

    fn required(&self, name: &str) -> Result<&'a [u8], Problem> {
        self.get(name.as_bytes()).ok_or_else(|| {
            format!(
                "record header at byte {}: no {name} field",
                self.offset.saturating_sub(4)
            )
        })
    }

    fn fixed<const N: usize>(&self, name: &str, kind: &str) -> Result<[u8; N], Problem> {
        let v = self.required(name)?;
        v.try_into().map_err(|_| {
            format!(
                "record header at byte {}: field {name} has {} bytes, a {kind} has {N}",
                self.offset.saturating_sub(4),
                v.len()
            )
        })
    }

    /// A `u32` field.
    pub(crate) fn u32(&self, name: &str) -> Result<u32, Problem> {
        Ok(u32::from_le_bytes(self.fixed::<4>(name, "uint32")?))
    }

    /// A `u64` field.
    pub(crate) fn u64(&self, name: &str) -> Result<u64, Problem> {
        Ok(u64::from_le_bytes(self.fixed::<8>(name, "uint64")?))
    }

    /// A `time` field (`secs u32, nsecs u32`) in nanoseconds.
    pub(crate) fn time_ns(&self, name: &str) -> Result<u64, Problem> {
        let b = self.fixed::<8>(name, "time")?;
        Ok(time_ns(&b))
    }

    /// A text field (UTF-8 checked).
    pub(crate) fn string(&self, name: &str) -> Result<&'a str, Problem> {
        let v = self.required(name)?;
        std::str::from_utf8(v).map_err(|_| {
            format!(
                "record header at byte {}: field {name} is not UTF-8",
                self.offset.saturating_sub(4)
            )
        })
    }
}

/// A ROS `time` (`secs u32, nsecs u32`, little-endian) in nanoseconds; no
/// overflow: 2³² s · 1e9 + 2³² < 2⁶⁴.
pub(crate) fn time_ns(b: &[u8; 8]) -> u64 {
    let secs = u64::from(u32::from_le_bytes([b[0], b[1], b[2], b[3]]));
    let nsecs = u64::from(u32::from_le_bytes([b[4], b[5], b[6], b[7]]));
    secs * 1_000_000_000 + nsecs
}

/// The bag header's fields: where the index section starts (0 while a
/// recording is open, or after a crash) and how many connections and
/// chunks the index lists.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct BagHeader {
    pub index_pos: u64,
    pub conn_count: u32,
    pub chunk_count: u32,
    /// The offset of the first record after the bag header.
    pub first_record: usize,
}

/// Checks the magic and reads the bag header record.
pub(crate) fn read_bag_header(buf: &[u8]) -> Result<BagHeader, Problem> {
    if !buf.starts_with(MAGIC) {
        let n = buf.len().min(MAGIC.len());
        return Err(format!(
            "it starts with {:?}, not the ROS 1 bag magic \"#ROSBAG V2.0\\n\"{}",
            String::from_utf8_lossy(&buf[..n]),
            if buf.starts_with(b"#ROSBAG V1") {
                " (format 1.2 bags are not read; `rosbag fix` converts them)"
            } else {
                ""
            }
        ));
    }
    let r = read_record(buf, MAGIC.len())?;
    if r.op != op::BAG_HEADER {
        return Err(format!(
            "the first record (byte {}) has op 0x{:02x}, not the bag header's 0x03",
            r.offset, r.op
        ));
    }
    Ok(BagHeader {
        index_pos: r.header.u64("index_pos")?,
        conn_count: r.header.u32("conn_count")?,
        chunk_count: r.header.u32("chunk_count")?,
        first_record: r.end,
    })
}

/// A chunk's records, decompressed: `data` is the chunk record's data,
/// `compression` and `size` (the uncompressed size) from its header.
pub(crate) fn chunk_data<'a>(r: &Record<'a>) -> Result<Cow<'a, [u8]>, Problem> {
    let at = r.offset;
    let compression = r.header.string("compression")?;
    let size = r.header.u32("size")? as usize;
    if size > CHUNK_LIMIT_BYTES {
        return Err(format!(
            "chunk at byte {at}: its size field says {size} bytes, more than the {CHUNK_LIMIT_BYTES} vdbench reads"
        ));
    }
    let out = match compression {
        "none" => Cow::Borrowed(r.data),
        "bz2" => Cow::Owned(
            inflate(bzip2::read::BzDecoder::new(r.data), size, r.data.len())
                .map_err(|e| format!("bz2 chunk at byte {at} does not decompress: {e}"))?,
        ),
        "lz4" => {
            let dec = lz4::Decoder::new(r.data)
                .map_err(|e| format!("lz4 chunk at byte {at} does not decompress: {e}"))?;
            Cow::Owned(
                inflate(dec, size, r.data.len())
                    .map_err(|e| format!("lz4 chunk at byte {at} does not decompress: {e}"))?,
            )
        }
        other => {
            return Err(format!(
            "chunk at byte {at}: unknown compression {other:?} (ROS 1 bags use none, bz2 or lz4)"
        ))
        }
    };
    if out.len() != size {
        return Err(format!(
            "chunk at byte {at} ({compression}) holds {} bytes{}, its size field says {size}",
            out.len(),
            if out.len() > size { " or more" } else { "" }
        ));
    }
    Ok(out)
}

/// Reads at most `size + 1` bytes (one more shows a chunk longer than its
/// header says) without reserving more than the input could plausibly give
/// up front: a corrupt `size` costs no allocation.
fn inflate(r: impl Read, size: usize, compressed: usize) -> std::io::Result<Vec<u8>> {
    let mut out = Vec::with_capacity(size.min(compressed.saturating_mul(8).max(4096)));
    r.take(size as u64 + 1).read_to_end(&mut out)?;
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `len u32, name=value` for each field, then the header length before.
    pub(crate) fn record(fields: &[(&str, &[u8])], data: &[u8]) -> Vec<u8> {
        let mut h = Vec::new();
        for (name, value) in fields {
            h.extend(((name.len() + 1 + value.len()) as u32).to_le_bytes());
            h.extend(name.as_bytes());
            h.push(b'=');
            h.extend(*value);
        }
        let mut r = (h.len() as u32).to_le_bytes().to_vec();
        r.extend(h);
        r.extend((data.len() as u32).to_le_bytes());
        r.extend(data);
        r
    }

    #[test]
    fn a_record_header_field_by_field() {
        // conn = 7, time = 1300000000 s + 5 ns, op = 0x02, then 3 data bytes.
        let mut time = 1_300_000_000u32.to_le_bytes().to_vec();
        time.extend(5u32.to_le_bytes());
        let b = record(
            &[("op", &[2]), ("conn", &7u32.to_le_bytes()), ("time", &time)],
            b"abc",
        );
        // op field: length 4 ("op=" + 1 byte) at byte 4.
        assert_eq!(u32::from_le_bytes(b[4..8].try_into().unwrap()), 4);
        assert_eq!(&b[8..12], b"op=\x02");
        let r = read_record(&b, 0).unwrap();
        assert_eq!(r.op, op::MESSAGE_DATA);
        assert_eq!(r.header.u32("conn").unwrap(), 7);
        assert_eq!(r.header.time_ns("time").unwrap(), 1_300_000_000_000_000_005);
        assert_eq!(r.data, b"abc");
        assert_eq!(r.end, b.len());
        let names: Vec<&[u8]> = r.header.fields().map(|(n, _)| n).collect();
        assert_eq!(names, [&b"op"[..], b"conn", b"time"]);
        // A field of the wrong width, a missing field: named.
        let e = r.header.u64("conn").unwrap_err();
        assert!(e.contains("field conn has 4 bytes, a uint64 has 8"), "{e}");
        let e = r.header.u32("topic").unwrap_err();
        assert!(e.contains("no topic field"), "{e}");
    }

    #[test]
    fn truncated_and_malformed_records_are_problems_with_offsets() {
        let b = record(&[("op", &[2]), ("conn", &[0; 4])], b"abcdef");
        for cut in 0..b.len() {
            let e = read_record(&b[..cut], 0).unwrap_err();
            assert!(e.contains("truncated record at byte 0"), "cut {cut}: {e}");
        }
        // A header length of 4 GiB asks for nothing.
        let mut huge = b.clone();
        huge[..4].copy_from_slice(&u32::MAX.to_le_bytes());
        assert!(read_record(&huge, 0)
            .unwrap_err()
            .contains("4294967295 bytes"));
        // A field without '='.
        let mut bad = b.clone();
        bad[10] = b'x'; // "op=" → "opx"
        let e = read_record(&bad, 0).unwrap_err();
        assert!(e.contains("not name=value"), "{e}");
        // No op.
        let e = read_record(&record(&[("conn", &[0; 4])], b""), 0).unwrap_err();
        assert!(e.contains("no op field"), "{e}");
    }

    #[test]
    fn the_bag_header_and_its_magic() {
        let mut b = MAGIC.to_vec();
        b.extend(record(
            &[
                ("op", &[3]),
                ("index_pos", &4117u64.to_le_bytes()),
                ("conn_count", &2u32.to_le_bytes()),
                ("chunk_count", &1u32.to_le_bytes()),
            ],
            &[b' '; 20],
        ));
        let h = read_bag_header(&b).unwrap();
        assert_eq!((h.index_pos, h.conn_count, h.chunk_count), (4117, 2, 1));
        assert_eq!(h.first_record, b.len());
        let e = read_bag_header(b"#ROSBAG V1.2\n").unwrap_err();
        assert!(e.contains("format 1.2"), "{e}");
        let e = read_bag_header(b"\x89HDF").unwrap_err();
        assert!(e.contains("not the ROS 1 bag magic"), "{e}");
    }

    #[test]
    fn chunks_decompress_within_their_size() {
        let payload = b"0123456789".repeat(50);
        let chunk = |compression: &str, size: usize, data: &[u8]| {
            record(
                &[
                    ("op", &[5]),
                    ("compression", compression.as_bytes()),
                    ("size", &(size as u32).to_le_bytes()),
                ],
                data,
            )
        };
        let b = chunk("none", payload.len(), &payload);
        let r = read_record(&b, 0).unwrap();
        assert_eq!(&*chunk_data(&r).unwrap(), &payload[..]);
        let mut bz = Vec::new();
        bzip2::read::BzEncoder::new(&payload[..], bzip2::Compression::best())
            .read_to_end(&mut bz)
            .unwrap();
        let b = chunk("bz2", payload.len(), &bz);
        assert_eq!(
            &*chunk_data(&read_record(&b, 0).unwrap()).unwrap(),
            &payload[..]
        );
        // A size smaller than the data: refused, not truncated silently.
        let b = chunk("bz2", 100, &bz);
        let e = chunk_data(&read_record(&b, 0).unwrap()).unwrap_err();
        assert!(
            e.contains("holds 101 bytes or more, its size field says 100"),
            "{e}"
        );
        // Corrupt bz2, unknown compression, a size over the limit.
        let mut bad = bz.clone();
        bad[20] ^= 0xFF;
        let b = chunk("bz2", payload.len(), &bad);
        let e = chunk_data(&read_record(&b, 0).unwrap()).unwrap_err();
        assert!(e.contains("bz2 chunk at byte 0"), "{e}");
        let b = chunk("zstd", 10, &bz);
        let e = chunk_data(&read_record(&b, 0).unwrap()).unwrap_err();
        assert!(e.contains("unknown compression \"zstd\""), "{e}");
        let b = chunk("lz4", u32::MAX as usize, &bz);
        let e = chunk_data(&read_record(&b, 0).unwrap()).unwrap_err();
        assert!(e.contains("more than the 536870912"), "{e}");
    }
}
