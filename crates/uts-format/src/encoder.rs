//! The streaming, `Write`-based encoder (format-spec §2 layout).
//!
//! Strips go in one at a time ([`Encoder::write_strip`]); the encoder packs
//! them into blocks of at most `max_block_triangles` triangles (splitting a
//! strip at a block boundary: the remainder restarts with an absolute base
//! triangle in the next block), writes each block as soon as it is full, and
//! [`Encoder::finish`] writes the end record with the block index. Memory is
//! one block plus 16 bytes of index per block. Output is deterministic: the
//! same strips give the same bytes.

use std::io::Write;

use crate::block::{encode_block, BlockStats};
use crate::error::FormatError;
use crate::header::{Header, Transport, HEADER_BYTES};
use crate::strip::{next_triangle, LatticeStrip};
use crate::trailer::{end_bytes, IndexEntry, Totals};

enum Sink<W: Write> {
    Raw(W),
    Zstd(zstd::stream::write::Encoder<'static, W>),
    /// The raw block stream, held until [`Encoder::finish`] splits and
    /// compresses it (format-spec §2.3).
    Split(W, Vec<u8>, i32),
}

impl<W: Write> Sink<W> {
    fn write_all(&mut self, b: &[u8]) -> std::io::Result<()> {
        match self {
            Sink::Raw(w) => w.write_all(b),
            Sink::Zstd(w) => w.write_all(b),
            Sink::Split(_, buf, _) => {
                buf.extend_from_slice(b);
                Ok(())
            }
        }
    }
}

/// Sizes of what the encoder wrote.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
pub struct EncodeSummary {
    /// Blocks, triangles and escapes.
    pub totals: Totals,
    /// Bytes of the raw (uncompressed) file: header, blocks, end record,
    /// footer.
    pub raw_bytes: u64,
    /// Bytes of all block record headers.
    pub block_header_bytes: u64,
    /// Bits of all payloads before padding.
    pub payload_bits: u64,
    /// Bytes of all payloads.
    pub payload_bytes: u64,
    /// Strips written (after splitting at block boundaries).
    pub strips: u64,
    /// Vertices sent (not reused).
    pub new_vertices: u64,
}

/// Writes a packed file strip by strip.
pub struct Encoder<W: Write> {
    sink: Sink<W>,
    header: Header,
    pending: Vec<LatticeStrip>,
    pending_triangles: u32,
    index: Vec<IndexEntry>,
    offset: u64,
    summary: EncodeSummary,
}

fn io(offset: u64) -> impl FnOnce(std::io::Error) -> FormatError {
    move |source| FormatError::Io { offset, source }
}

impl<W: Write> Encoder<W> {
    /// Writes the header and starts the block stream. With
    /// `header.transport == Zstd` or `ZstdSplit`, `zstd_level` (1..=22)
    /// sets the compression level of the block stream; it is ignored for
    /// raw. `ZstdSplit` holds the raw block stream in memory until
    /// [`Encoder::finish`].
    pub fn new(mut w: W, header: Header, zstd_level: i32) -> Result<Encoder<W>, FormatError> {
        let hb = header.to_bytes();
        crate::header::Header::from_bytes(&hb)
            .map_err(|e| FormatError::InvalidInput(format!("invalid header: {e}")))?;
        let newest = crate::header::version_of(header.profile, header.transport);
        if header.version != newest {
            return Err(FormatError::InvalidInput(format!(
                "this encoder writes {} files as version {newest}, not {}",
                header.profile.name(),
                header.version
            )));
        }
        w.write_all(&hb).map_err(io(0))?;
        let sink = match header.transport {
            Transport::Raw => Sink::Raw(w),
            Transport::Zstd => {
                let mut z = zstd::stream::write::Encoder::new(w, zstd_level)
                    .map_err(io(HEADER_BYTES as u64))?;
                z.include_checksum(true).map_err(io(HEADER_BYTES as u64))?;
                Sink::Zstd(z)
            }
            Transport::ZstdSplit => Sink::Split(w, Vec::new(), zstd_level),
        };
        Ok(Encoder {
            sink,
            header,
            pending: Vec::new(),
            pending_triangles: 0,
            index: Vec::new(),
            offset: HEADER_BYTES as u64,
            summary: EncodeSummary::default(),
        })
    }

    /// The header being written.
    pub fn header(&self) -> &Header {
        &self.header
    }

    /// Adds a strip; full blocks are written out.
    pub fn write_strip(&mut self, strip: &LatticeStrip) -> Result<(), FormatError> {
        let cap = self.header.max_block_triangles;
        let mut rest = strip.clone();
        loop {
            let room = cap - self.pending_triangles;
            if rest.len() as u32 <= room {
                self.pending_triangles += rest.len() as u32;
                self.pending.push(rest);
                if self.pending_triangles == cap {
                    self.flush_block()?;
                }
                return Ok(());
            }
            // Split: the first `room` triangles stay, the rest restarts.
            let keep = room as usize;
            let mut cur = rest.base;
            for s in &rest.steps[..keep] {
                cur = next_triangle(&cur, s.edge, s.vertex);
            }
            let tail = LatticeStrip {
                base: cur,
                steps: rest.steps[keep..].to_vec(),
            };
            if keep > 0 {
                rest.steps.truncate(keep - 1);
                self.pending_triangles += keep as u32;
                self.pending.push(rest);
            }
            self.flush_block()?;
            rest = tail;
        }
    }

    /// Writes the pending strips as one block (no-op when none).
    pub fn flush_block(&mut self) -> Result<(), FormatError> {
        if self.pending.is_empty() {
            return Ok(());
        }
        let (bytes, stats): (Vec<u8>, BlockStats) = encode_block(&self.header, &self.pending)?;
        self.sink.write_all(&bytes).map_err(io(self.offset))?;
        self.index.push(IndexEntry {
            offset: self.offset,
            first_triangle: self.summary.totals.triangles,
        });
        let s = &mut self.summary;
        s.totals.blocks += 1;
        s.totals.triangles += self.pending_triangles as u64;
        s.totals.escapes += stats.escapes as u64;
        s.block_header_bytes += crate::block::BLOCK_HEADER_BYTES as u64;
        s.payload_bits += stats.payload_bits;
        s.payload_bytes += stats.payload_bytes as u64;
        s.strips += stats.strips as u64;
        s.new_vertices += stats.new_vertices as u64;
        self.offset += bytes.len() as u64;
        self.pending.clear();
        self.pending_triangles = 0;
        Ok(())
    }

    /// Writes the last block, the end record and the footer; returns the
    /// writer and what was written.
    pub fn finish(mut self) -> Result<(W, EncodeSummary), FormatError> {
        self.flush_block()?;
        let end = end_bytes(&self.summary.totals, &self.index, self.offset);
        self.sink.write_all(&end).map_err(io(self.offset))?;
        self.summary.raw_bytes = self.offset + end.len() as u64;
        let w = match self.sink {
            Sink::Raw(mut w) => {
                w.flush().map_err(io(self.summary.raw_bytes))?;
                w
            }
            Sink::Zstd(z) => {
                let mut w = z.finish().map_err(io(self.summary.raw_bytes))?;
                w.flush().map_err(io(self.summary.raw_bytes))?;
                w
            }
            Sink::Split(w, raw, level) => {
                let at = HEADER_BYTES as u64;
                let mut w = w;
                let form = crate::transport_split::compress(&raw, level).map_err(io(at))?;
                w.write_all(&form).map_err(io(at))?;
                w.flush().map_err(io(self.summary.raw_bytes))?;
                w
            }
        };
        Ok((w, self.summary))
    }
}
