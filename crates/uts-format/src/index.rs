//! Random access through the block index (format-spec §8): open a raw file
//! that can seek, read its footer, end record and index, then decode any
//! block alone. zstd-transported files cannot seek into the compressed
//! stream; decode them sequentially with [`crate::BlockReader`].

use std::io::{Read, Seek, SeekFrom};

use crate::block::{
    check_record_crc, DecodeScratch, DecodedBlock, RecordHeader, BLOCK_HEADER_BYTES, TAG_BLOCK,
    TAG_END,
};
use crate::checksum::Crc32;
use crate::decoder::{read_block_after_header_into, read_full, read_payload_into};
use crate::error::FormatError;
use crate::header::{Header, Transport, HEADER_BYTES};
use crate::normal_cone::NormalCone;
use crate::trailer::{
    IndexEntry, Totals, END_FIXED_BYTES, FOOTER_BYTES, FOOTER_MAGIC, INDEX_ENTRY_BYTES,
};

/// A seekable packed file with its block index loaded.
pub struct IndexedReader<R: Read + Seek> {
    r: R,
    header: Header,
    totals: Totals,
    index: Vec<IndexEntry>,
    /// Payload and vertex-list buffers kept between [`IndexedReader::block_into`]
    /// calls.
    scratch: DecodeScratch,
}

fn io(offset: u64) -> impl FnOnce(std::io::Error) -> FormatError {
    move |source| FormatError::Io { offset, source }
}

impl<R: Read + Seek> IndexedReader<R> {
    /// Reads the header, the footer, the end record and the index. The
    /// index allocation is checked against the file length first.
    pub fn open(mut r: R) -> Result<IndexedReader<R>, FormatError> {
        let hb = crate::decoder::read_header_bytes(&mut r)?;
        let header = Header::from_bytes(&hb)?;
        if header.transport != Transport::Raw {
            return Err(FormatError::NoRandomAccess(
                "the block stream is zstd-compressed; decode it sequentially",
            ));
        }
        let len = r.seek(SeekFrom::End(0)).map_err(io(0))?;
        let min = (HEADER_BYTES + END_FIXED_BYTES + 4 + FOOTER_BYTES) as u64;
        if len < min {
            return Err(FormatError::Truncated {
                offset: 0,
                what: "file with end record and footer",
                needed: min,
                got: len,
            });
        }
        let foot_at = len - FOOTER_BYTES as u64;
        r.seek(SeekFrom::Start(foot_at)).map_err(io(foot_at))?;
        let mut f = [0u8; FOOTER_BYTES];
        read_full(&mut r, &mut f, foot_at, "footer")?;
        let end_at = u64::from_le_bytes(f[0..8].try_into().expect("8"));
        let bad = |offset: u64, field: &'static str, value: String, expected: String| {
            FormatError::BadField {
                structure: "end record",
                block: None,
                offset,
                field,
                value,
                expected,
            }
        };
        if f[8..12] != FOOTER_MAGIC {
            return Err(bad(
                foot_at + 8,
                "footer magic",
                format!("{:02x?}", &f[8..12]),
                "\"UTSE\"".into(),
            ));
        }
        let room = foot_at.saturating_sub(end_at);
        if end_at < HEADER_BYTES as u64 || room < (END_FIXED_BYTES + 4) as u64 {
            return Err(bad(
                foot_at,
                "end_offset",
                end_at.to_string(),
                format!("{HEADER_BYTES}..={}", foot_at - 28),
            ));
        }
        r.seek(SeekFrom::Start(end_at)).map_err(io(end_at))?;
        let mut fixed = [0u8; END_FIXED_BYTES];
        read_full(&mut r, &mut fixed, end_at, "end record")?;
        if fixed[0] != TAG_END || fixed[1..4] != [0, 0, 0] {
            return Err(bad(
                end_at,
                "tag",
                format!("{:02x?}", &fixed[0..4]),
                "45 00 00 00".into(),
            ));
        }
        let totals = Totals {
            blocks: u32::from_le_bytes(fixed[4..8].try_into().expect("4")),
            triangles: u64::from_le_bytes(fixed[8..16].try_into().expect("8")),
            escapes: u64::from_le_bytes(fixed[16..24].try_into().expect("8")),
        };
        let want_room =
            (END_FIXED_BYTES + 4) as u64 + totals.blocks as u64 * INDEX_ENTRY_BYTES as u64;
        if room != want_room {
            return Err(bad(
                end_at + 4,
                "block_count",
                totals.blocks.to_string(),
                format!("a count whose index fills the {room} bytes before the footer"),
            ));
        }
        let mut crc = Crc32::new();
        crc.update(&fixed);
        let mut index = Vec::with_capacity(totals.blocks as usize);
        let mut at = end_at + END_FIXED_BYTES as u64;
        let mut prev: Option<IndexEntry> = None;
        for _ in 0..totals.blocks {
            let mut e = [0u8; INDEX_ENTRY_BYTES];
            read_full(&mut r, &mut e, at, "index entry")?;
            crc.update(&e);
            let entry = IndexEntry {
                offset: u64::from_le_bytes(e[0..8].try_into().expect("8")),
                first_triangle: u64::from_le_bytes(e[8..16].try_into().expect("8")),
            };
            let ok = match prev {
                None => entry.offset == HEADER_BYTES as u64 && entry.first_triangle == 0,
                Some(p) => {
                    entry.offset > p.offset
                        && entry.offset < end_at
                        && entry.first_triangle > p.first_triangle
                        && entry.first_triangle < totals.triangles
                }
            };
            if !ok {
                return Err(bad(
                    at,
                    "index entry",
                    format!("{entry:?}"),
                    "increasing offsets and first triangles inside the file".into(),
                ));
            }
            index.push(entry);
            prev = Some(entry);
            at += INDEX_ENTRY_BYTES as u64;
        }
        let mut c = [0u8; 4];
        read_full(&mut r, &mut c, at, "end record checksum")?;
        let stored = u32::from_le_bytes(c);
        if stored != crc.finish() {
            return Err(FormatError::Checksum {
                what: "end record",
                block: None,
                offset: end_at,
                stored,
                computed: crc.finish(),
            });
        }
        Ok(IndexedReader {
            r,
            header,
            totals,
            index,
            scratch: DecodeScratch::default(),
        })
    }

    /// The same reader over `f(r)`, the index kept: e.g. open through a
    /// `BufReader` (the index is read entry by entry), then decode blocks
    /// through the bare file (`map_reader(BufReader::into_inner)`), which
    /// [`IndexedReader::block_into`] reads with two `read` calls of
    /// exactly the record's bytes instead of copying through a buffer.
    pub fn map_reader<R2: Read + Seek>(self, f: impl FnOnce(R) -> R2) -> IndexedReader<R2> {
        IndexedReader {
            r: f(self.r),
            header: self.header,
            totals: self.totals,
            index: self.index,
            scratch: self.scratch,
        }
    }

    /// The file header.
    pub fn header(&self) -> &Header {
        &self.header
    }

    /// Totals from the end record.
    pub fn totals(&self) -> Totals {
        self.totals
    }

    /// The block index.
    pub fn index(&self) -> &[IndexEntry] {
        &self.index
    }

    /// Decodes block `i` alone (a fresh block; see
    /// [`IndexedReader::block_into`] to reuse one).
    pub fn block(&mut self, i: u32) -> Result<DecodedBlock, FormatError> {
        let mut b = DecodedBlock::empty();
        self.block_into(i, &mut b)?;
        Ok(b)
    }

    /// Decodes block `i` into `out`, reusing `out`'s triangle buffer and
    /// the reader's payload buffers: once they have grown to the largest
    /// block, decoding allocates nothing. Same checks and errors as
    /// [`IndexedReader::block`]; on an error `out`'s content is
    /// unspecified.
    pub fn block_into(&mut self, i: u32, out: &mut DecodedBlock) -> Result<(), FormatError> {
        let (e, rh) = self.record_header(i)?;
        read_block_after_header_into(
            &mut self.r,
            &self.header,
            &rh,
            i,
            e.offset,
            &mut self.scratch,
            out,
        )?;
        self.check_count(i, e, out.triangles.len() as u64)
    }

    /// Seeks to block `i`'s record and reads its tag and record header in
    /// one read; the payload then follows in one more: with an unbuffered
    /// file, two `read` calls of exactly the record's bytes (see
    /// [`IndexedReader::map_reader`]).
    fn record_header(
        &mut self,
        i: u32,
    ) -> Result<(IndexEntry, [u8; BLOCK_HEADER_BYTES]), FormatError> {
        let e = *self.index.get(i as usize).ok_or_else(|| {
            FormatError::InvalidInput(format!(
                "block {i} requested, the file has {}",
                self.index.len()
            ))
        })?;
        self.r
            .seek(SeekFrom::Start(e.offset))
            .map_err(io(e.offset))?;
        let mut rh = [0u8; BLOCK_HEADER_BYTES];
        read_full(&mut self.r, &mut rh, e.offset, "block header")?;
        if rh[0] != TAG_BLOCK {
            return Err(FormatError::BadTag {
                offset: e.offset,
                tag: rh[0],
            });
        }
        Ok((e, rh))
    }

    /// The triangle count of block `i` against the index.
    fn check_count(&self, i: u32, e: IndexEntry, got: u64) -> Result<(), FormatError> {
        let want = self.block_triangles(i).unwrap_or(0);
        if got != want {
            return Err(FormatError::BadField {
                structure: "block",
                block: Some(i),
                offset: e.offset + 2,
                field: "triangle_count",
                value: got.to_string(),
                expected: format!("{want} (from the index)"),
            });
        }
        Ok(())
    }

    /// [`IndexedReader::block_into`], unless `skip` (given the block's
    /// stored box, `[min, max]` in lattice units, and normal cone) says the
    /// block is not needed: then its record is still read and its header
    /// and checksum checked (so the decision rests on verified bytes), but
    /// the payload is not decoded, and `out` gets the index, box and cone
    /// and no triangles. Returns whether the block was decoded
    /// ([`IndexedReader::block_triangles`] gives a skipped block's count).
    pub fn block_into_unless(
        &mut self,
        i: u32,
        out: &mut DecodedBlock,
        skip: impl FnOnce(&[[i32; 3]; 2], &NormalCone) -> bool,
    ) -> Result<bool, FormatError> {
        let (e, rh) = self.record_header(i)?;
        let parsed = RecordHeader::parse(&self.header, &rh, i, e.offset)?;
        let cone = NormalCone::from_stored(parsed.axis_q, parsed.cos_q);
        if !skip(&parsed.bbox, &cone) {
            read_block_after_header_into(
                &mut self.r,
                &self.header,
                &rh,
                i,
                e.offset,
                &mut self.scratch,
                out,
            )?;
            self.check_count(i, e, out.triangles.len() as u64)?;
            return Ok(true);
        }
        read_payload_into(
            &mut self.r,
            parsed.payload_bytes,
            e.offset + BLOCK_HEADER_BYTES as u64,
            &mut self.scratch.payload,
        )?;
        check_record_crc(&parsed, &rh, &self.scratch.payload, i, e.offset)?;
        self.check_count(i, e, parsed.triangle_count as u64)?;
        out.index = i;
        out.bbox_lsb = parsed.bbox;
        out.normal_cone = cone;
        out.triangles.clear();
        Ok(false)
    }

    /// Triangles in block `i`, from the index (`None` past the last block).
    pub fn block_triangles(&self, i: u32) -> Option<u64> {
        let e = self.index.get(i as usize)?;
        Some(
            self.index
                .get(i as usize + 1)
                .map_or(self.totals.triangles, |n| n.first_triangle)
                - e.first_triangle,
        )
    }
}
