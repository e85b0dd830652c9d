//! Hand-written XCDR1 little-endian encoder and decoder, just what the message types need.
//!
//! A ROS 2 payload is a 4-byte encapsulation header followed by the CDR body:
//!
//! ```text
//! 00 01 00 00 | body …
//!  │  │  └──┴─ options (ignored when reading, 0 when writing)
//!  └──┴─────── representation identifier: CDR_LE (plain CDR, little-endian)
//! ```
//!
//! In the body every primitive is aligned to its own size (`u32`/`i32` to 4, `f64` to 8),
//! counted from the start of the body (just after the header). A string is a `u32` length that
//! includes a terminating NUL, the UTF-8 bytes, then the NUL. A sequence is a `u32` element count
//! followed by the elements; an empty sequence adds no padding (checked against the `rosbags`
//! serializer, which agrees with Fast-CDR here).
//!
//! The reader never trusts a length: every count is checked against the bytes that remain
//! before anything is allocated, so garbage input yields a [`CdrError`], never a panic or a huge
//! allocation.

use thiserror::Error;

/// The 4-byte encapsulation header of a little-endian plain-CDR (XCDR1) payload.
pub const ENCAPSULATION_HEADER: [u8; 4] = [0x00, 0x01, 0x00, 0x00];

/// Trailing bytes tolerated after the last field (writers may pad the payload to 4 or 8 bytes).
const MAX_TRAILING_PADDING: usize = 7;

/// What went wrong while encoding or decoding a CDR payload.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum CdrError {
    /// The payload is shorter than the 4-byte encapsulation header.
    #[error("payload of {len} bytes is shorter than the 4-byte encapsulation header")]
    MissingHeader {
        /// Payload length.
        len: usize,
    },
    /// The representation identifier is not CDR_LE (`00 01`).
    #[error(
        "unsupported encapsulation {found:02x?}: expected 00 01 (XCDR1 little-endian plain CDR)"
    )]
    UnsupportedEncapsulation {
        /// The first two header bytes.
        found: [u8; 2],
    },
    /// A field runs past the end of the payload.
    #[error("field `{field}` at body offset {offset} needs {needed} bytes, only {available} left")]
    Truncated {
        /// Field being read, e.g. `layout.dim[].label`.
        field: &'static str,
        /// Offset in the body (after the header).
        offset: usize,
        /// Bytes needed.
        needed: usize,
        /// Bytes remaining.
        available: usize,
    },
    /// A string is not NUL-terminated or not UTF-8.
    #[error("field `{field}` at body offset {offset}: {problem}")]
    BadString {
        /// Field being read.
        field: &'static str,
        /// Offset of the string's length prefix in the body.
        offset: usize,
        /// What is wrong.
        problem: &'static str,
    },
    /// More bytes follow the last field than padding explains.
    #[error("{extra} unexpected bytes after the last field (at most {MAX_TRAILING_PADDING} bytes of padding allowed)")]
    TrailingBytes {
        /// Number of extra bytes.
        extra: usize,
    },
    /// A sequence or string is too long for CDR's 32-bit length prefix.
    #[error("field `{field}` has {len} elements, more than a CDR length prefix can hold")]
    TooLong {
        /// Field being written.
        field: &'static str,
        /// Its length.
        len: usize,
    },
}

/// Appends a CDR payload to a caller-owned buffer.
///
/// [`CdrWriter::new`] clears the buffer and writes the encapsulation header; reusing the same
/// `Vec` for every message means encoding allocates only when a message is larger than any
/// before it.
pub struct CdrWriter<'a> {
    buf: &'a mut Vec<u8>,
    origin: usize,
}

impl<'a> CdrWriter<'a> {
    /// Clears `buf` and starts a payload in it (header written). The writers below return
    /// [`CdrError::TooLong`] for a length beyond `u32`, and allocate only when `buf` grows.
    pub fn new(buf: &'a mut Vec<u8>) -> Self {
        buf.clear();
        buf.extend_from_slice(&ENCAPSULATION_HEADER);
        Self { buf, origin: 4 }
    }

    fn align(&mut self, n: usize) {
        let pos = self.buf.len() - self.origin;
        let pad = (n - pos % n) % n;
        self.buf.resize(self.buf.len() + pad, 0);
    }

    fn length(&mut self, field: &'static str, len: usize) -> Result<(), CdrError> {
        let len = u32::try_from(len).map_err(|_| CdrError::TooLong { field, len })?;
        self.u32(len);
        Ok(())
    }

    /// Writes a `uint32`.
    pub fn u32(&mut self, v: u32) {
        self.align(4);
        self.buf.extend_from_slice(&v.to_le_bytes());
    }

    /// Writes a `uint16`.
    pub fn u16(&mut self, v: u16) {
        self.align(2);
        self.buf.extend_from_slice(&v.to_le_bytes());
    }

    /// Writes an `int32`.
    pub fn i32(&mut self, v: i32) {
        self.align(4);
        self.buf.extend_from_slice(&v.to_le_bytes());
    }

    /// Writes a `float64`.
    pub fn f64(&mut self, v: f64) {
        self.align(8);
        self.buf.extend_from_slice(&v.to_le_bytes());
    }

    /// Writes a `string` (length including NUL, bytes, NUL).
    pub fn string(&mut self, field: &'static str, s: &str) -> Result<(), CdrError> {
        self.length(field, s.len() + 1)?;
        self.buf.extend_from_slice(s.as_bytes());
        self.buf.push(0);
        Ok(())
    }

    /// Writes the element count of a sequence; the caller then writes the elements.
    pub fn sequence_len(&mut self, field: &'static str, len: usize) -> Result<(), CdrError> {
        self.length(field, len)
    }

    /// Writes a `float64[]`.
    pub fn f64_sequence(&mut self, field: &'static str, values: &[f64]) -> Result<(), CdrError> {
        self.length(field, values.len())?;
        if !values.is_empty() {
            self.align(8);
            self.buf.reserve(values.len() * 8);
            for v in values {
                self.buf.extend_from_slice(&v.to_le_bytes());
            }
        }
        Ok(())
    }

    /// Writes a `string[]`.
    pub fn string_sequence(
        &mut self,
        field: &'static str,
        values: &[String],
    ) -> Result<(), CdrError> {
        self.length(field, values.len())?;
        for s in values {
            self.string(field, s)?;
        }
        Ok(())
    }
}

/// Reads a CDR payload with bounds checks on every access.
pub struct CdrReader<'a> {
    body: &'a [u8],
    pos: usize,
}

impl<'a> CdrReader<'a> {
    /// Checks the encapsulation header and positions the reader at the start of the body.
    ///
    /// # Errors
    ///
    /// [`CdrError::MissingHeader`] under 4 bytes; [`CdrError::UnsupportedEncapsulation`] unless
    /// the first two bytes are `00 01`. Every reader below returns [`CdrError::Truncated`]
    /// naming `field` when the bytes left do not hold the value.
    pub fn new(payload: &'a [u8]) -> Result<Self, CdrError> {
        if payload.len() < 4 {
            return Err(CdrError::MissingHeader { len: payload.len() });
        }
        if payload[0] != 0x00 || payload[1] != 0x01 {
            return Err(CdrError::UnsupportedEncapsulation {
                found: [payload[0], payload[1]],
            });
        }
        Ok(Self {
            body: &payload[4..],
            pos: 0,
        })
    }

    /// Bytes left after the current position.
    pub fn remaining(&self) -> usize {
        self.body.len() - self.pos
    }

    fn take(&mut self, field: &'static str, n: usize, align: usize) -> Result<&'a [u8], CdrError> {
        let pad = (align - self.pos % align) % align;
        let available = self.remaining();
        if pad + n > available {
            return Err(CdrError::Truncated {
                field,
                offset: self.pos,
                needed: pad + n,
                available,
            });
        }
        let start = self.pos + pad;
        self.pos = start + n;
        Ok(&self.body[start..start + n])
    }

    /// Reads a `uint16`.
    pub fn u16(&mut self, field: &'static str) -> Result<u16, CdrError> {
        let b = self.take(field, 2, 2)?;
        Ok(u16::from_le_bytes([b[0], b[1]]))
    }

    /// Reads a `uint32`.
    pub fn u32(&mut self, field: &'static str) -> Result<u32, CdrError> {
        let b = self.take(field, 4, 4)?;
        Ok(u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
    }

    /// Reads an `int32`.
    pub fn i32(&mut self, field: &'static str) -> Result<i32, CdrError> {
        let b = self.take(field, 4, 4)?;
        Ok(i32::from_le_bytes([b[0], b[1], b[2], b[3]]))
    }

    /// Reads a `float64`.
    pub fn f64(&mut self, field: &'static str) -> Result<f64, CdrError> {
        let b = self.take(field, 8, 8)?;
        let mut a = [0u8; 8];
        a.copy_from_slice(b);
        Ok(f64::from_le_bytes(a))
    }

    /// Reads a `string` into `out` (cleared first, its allocation reused); a length of 0 reads
    /// as the empty string.
    ///
    /// # Errors
    ///
    /// [`CdrError::Truncated`], or [`CdrError::BadString`] (offset of the length prefix) when
    /// the last byte is not NUL or the text is not UTF-8.
    pub fn string_into(&mut self, field: &'static str, out: &mut String) -> Result<(), CdrError> {
        let offset = self.pos;
        let len = self.u32(field)? as usize;
        out.clear();
        // Some writers encode the empty string with length 0 instead of a lone NUL.
        if len == 0 {
            return Ok(());
        }
        let bytes = self.take(field, len, 1)?;
        let (text, nul) = bytes.split_at(len - 1);
        if nul != [0] {
            return Err(CdrError::BadString {
                field,
                offset,
                problem: "not NUL-terminated",
            });
        }
        let text = std::str::from_utf8(text).map_err(|_| CdrError::BadString {
            field,
            offset,
            problem: "not valid UTF-8",
        })?;
        out.push_str(text);
        Ok(())
    }

    /// Reads a sequence's element count, checking that `count × min_element_size` bytes remain
    /// (so a garbage count cannot trigger a huge allocation).
    pub fn sequence_len(
        &mut self,
        field: &'static str,
        min_element_size: usize,
    ) -> Result<usize, CdrError> {
        let offset = self.pos;
        let count = self.u32(field)? as usize;
        let needed = count.saturating_mul(min_element_size);
        if needed > self.remaining() {
            return Err(CdrError::Truncated {
                field,
                offset,
                needed,
                available: self.remaining(),
            });
        }
        Ok(count)
    }

    /// Reads a `float64[]` into `out` (cleared first, its allocation reused).
    pub fn f64_sequence_into(
        &mut self,
        field: &'static str,
        out: &mut Vec<f64>,
    ) -> Result<(), CdrError> {
        let count = self.sequence_len(field, 8)?;
        out.clear();
        if count == 0 {
            return Ok(());
        }
        let bytes = self.take(field, count * 8, 8)?;
        out.extend(bytes.chunks_exact(8).map(|c| {
            let mut a = [0u8; 8];
            a.copy_from_slice(c);
            f64::from_le_bytes(a)
        }));
        Ok(())
    }

    /// Reads a sequence of structs into `out` (truncated or extended with defaults to the count,
    /// the elements already there reused), each with `read`; `min_element_size` bounds the
    /// count by the bytes left (see [`sequence_len`](Self::sequence_len)), so it must be
    /// non-zero for a garbage count to be refused before `out` grows.
    pub fn sequence_into<T: Default>(
        &mut self,
        field: &'static str,
        min_element_size: usize,
        out: &mut Vec<T>,
        mut read: impl FnMut(&mut Self, &mut T) -> Result<(), CdrError>,
    ) -> Result<(), CdrError> {
        let count = self.sequence_len(field, min_element_size)?;
        out.truncate(count);
        out.resize_with(count, T::default);
        for item in out.iter_mut() {
            read(self, item)?;
        }
        Ok(())
    }

    /// Reads a `string[]` into `out`, reusing the strings already there.
    pub fn string_sequence_into(
        &mut self,
        field: &'static str,
        out: &mut Vec<String>,
    ) -> Result<(), CdrError> {
        // Each string takes at least its 4-byte length prefix.
        let count = self.sequence_len(field, 4)?;
        out.truncate(count);
        for i in 0..count {
            if i == out.len() {
                out.push(String::new());
            }
            self.string_into(field, &mut out[i])?;
        }
        Ok(())
    }

    /// Checks that at most 7 bytes of padding follow the last field, else
    /// [`CdrError::TrailingBytes`].
    pub fn finish(self) -> Result<(), CdrError> {
        let extra = self.remaining();
        if extra > MAX_TRAILING_PADDING {
            return Err(CdrError::TrailingBytes { extra });
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn alignment_is_counted_from_the_body() {
        let mut buf = Vec::new();
        let mut w = CdrWriter::new(&mut buf);
        w.u32(7);
        w.f64(1.5);
        assert_eq!(buf.len(), 4 + 4 + 4 + 8, "u32 then padding to 8 then f64");
        let mut r = CdrReader::new(&buf).unwrap();
        assert_eq!(r.u32("a").unwrap(), 7);
        assert_eq!(r.f64("b").unwrap(), 1.5);
        r.finish().unwrap();
    }

    #[test]
    fn empty_sequence_adds_no_padding() {
        let mut buf = Vec::new();
        let mut w = CdrWriter::new(&mut buf);
        w.f64_sequence("a", &[]).unwrap();
        w.u32(1);
        assert_eq!(buf.len(), 12);
    }

    #[test]
    fn huge_count_is_rejected_before_allocating() {
        let mut payload = ENCAPSULATION_HEADER.to_vec();
        payload.extend_from_slice(&u32::MAX.to_le_bytes());
        let mut r = CdrReader::new(&payload).unwrap();
        let mut v = Vec::new();
        let err = r.f64_sequence_into("data", &mut v).unwrap_err();
        assert!(
            matches!(err, CdrError::Truncated { field: "data", .. }),
            "{err}"
        );
    }

    #[test]
    fn big_endian_is_refused() {
        let err = CdrReader::new(&[0, 0, 0, 0]).err().unwrap();
        assert!(err.to_string().contains("expected 00 01"), "{err}");
    }

    #[test]
    fn string_must_be_nul_terminated() {
        let mut payload = ENCAPSULATION_HEADER.to_vec();
        payload.extend_from_slice(&2u32.to_le_bytes());
        payload.extend_from_slice(b"ab");
        let mut s = String::new();
        let err = CdrReader::new(&payload)
            .unwrap()
            .string_into("frame_id", &mut s)
            .unwrap_err();
        assert!(err.to_string().contains("NUL"), "{err}");
    }
}
