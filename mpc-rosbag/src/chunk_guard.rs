//! A damaged MCAP file must be an error, not an abort. The `mcap` crate's message stream
//! (`RawMessageStream`) trusts the lengths it reads — a chunk's declared uncompressed size,
//! a record's length inside a decompressed chunk — and reserves them before reading, so one
//! flipped byte (found by `tests/fuzz_reader.rs`: claims of 10¹⁶ bytes and more) made the
//! allocation fail and the process abort. This check walks the file once when it is opened
//! with the crate's own sans-I/O reader configured to distrust it: every record and chunk
//! length bounded by [`length_limit`], and every chunk decompressed and checked against its
//! CRC before its records are read. The cost is one extra decompression per file at open.

use crate::error::BagError;
use mcap::sans_io::{LinearReadEvent, LinearReader, LinearReaderOptions};
use std::path::Path;

/// No record or chunk may be longer than this: 64 times the file (sensor data compresses far
/// less than 64×), and at least 64 MiB.
fn length_limit(file_len: usize) -> usize {
    file_len.saturating_mul(64).max(64 << 20)
}

/// Walks the MCAP file `data`; the first damaged length, CRC or record is the error.
pub(crate) fn check_lengths(path: &Path, data: &[u8]) -> Result<(), BagError> {
    let options = LinearReaderOptions::default()
        .with_skip_end_magic(true)
        .with_prevalidate_chunk_crcs(true)
        .with_record_length_limit(length_limit(data.len()));
    let mut reader = LinearReader::new_with_options(options);
    let mut rest = data;
    while let Some(event) = reader.next_event() {
        match event.map_err(|e| BagError::mcap(path, e))? {
            LinearReadEvent::ReadRequest(need) => {
                let n = need.min(rest.len());
                reader.insert(n).copy_from_slice(&rest[..n]);
                reader.notify_read(n);
                rest = &rest[n..];
            }
            LinearReadEvent::Record { .. } => {}
        }
    }
    Ok(())
}
