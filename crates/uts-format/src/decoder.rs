//! The streaming, `Read`-based decoder (format-spec §10): reads a packed
//! file front to back from any reader (a pipe included) and yields one
//! [`DecodedBlock`] at a time.
//!
//! Memory is bounded by one block (at most `max_block_triangles` of the
//! header, itself at most 65535) plus 16 bytes per block for checking the
//! index at the end; a payload is read incrementally, so a lying length
//! field cannot make the decoder allocate more than the input provides.
//! Safe for untrusted input: every byte sequence ends in blocks and `None`,
//! or in one typed [`FormatError`] (after which the iterator ends); it never
//! panics, and it reads each byte once, so it cannot hang.
//!
//! ```no_run
//! use uts_format::BlockReader;
//! let file = std::io::BufReader::new(std::fs::File::open("bunny.uts")?);
//! let mut reader = BlockReader::open(file)?;
//! let lattice = reader.header().lattice;
//! for block in &mut reader {
//!     let block = block?;
//!     for tri in &block.triangles {
//!         let p0_m = lattice.dequantize(tri[0]);
//!         # let _ = p0_m;
//!     }
//! }
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use std::io::{ErrorKind, Read};

use crate::block::{
    decode_block, DecodedBlock, RecordHeader, BLOCK_HEADER_BYTES, TAG_BLOCK, TAG_END,
};
use crate::checksum::Crc32;
use crate::error::FormatError;
use crate::header::{Header, Transport, HEADER_BYTES};
use crate::trailer::{
    IndexEntry, Totals, END_FIXED_BYTES, FOOTER_BYTES, FOOTER_MAGIC, INDEX_ENTRY_BYTES,
};

enum Source<R: Read> {
    Raw(R),
    Zstd(Box<zstd::stream::read::Decoder<'static, std::io::BufReader<R>>>),
}

impl<R: Read> Read for Source<R> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        match self {
            Source::Raw(r) => r.read(buf),
            Source::Zstd(r) => r.read(buf),
        }
    }
}

/// Reads exactly `buf.len()` bytes or reports how many were there.
pub(crate) fn read_full<R: Read>(
    r: &mut R,
    buf: &mut [u8],
    offset: u64,
    what: &'static str,
) -> Result<(), FormatError> {
    let mut got = 0;
    while got < buf.len() {
        match r.read(&mut buf[got..]) {
            Ok(0) => {
                return Err(FormatError::Truncated {
                    offset,
                    what,
                    needed: buf.len() as u64,
                    got: got as u64,
                })
            }
            Ok(n) => got += n,
            Err(e) if e.kind() == ErrorKind::Interrupted => {}
            Err(source) => {
                return Err(FormatError::Io {
                    offset: offset + got as u64,
                    source,
                })
            }
        }
    }
    Ok(())
}

/// Reads a block record's payload incrementally (memory grows only as
/// bytes arrive).
pub(crate) fn read_payload<R: Read>(
    r: &mut R,
    len: u32,
    offset: u64,
) -> Result<Vec<u8>, FormatError> {
    let mut buf = Vec::with_capacity((len as usize).min(1 << 16));
    let got = r
        .by_ref()
        .take(len as u64)
        .read_to_end(&mut buf)
        .map_err(|source| FormatError::Io { offset, source })?;
    if got < len as usize {
        return Err(FormatError::Truncated {
            offset,
            what: "block payload",
            needed: len as u64,
            got: got as u64,
        });
    }
    Ok(buf)
}

/// Parses a block record whose tag byte was already read.
pub(crate) fn read_block_after_tag<R: Read>(
    r: &mut R,
    header: &Header,
    index: u32,
    offset: u64,
) -> Result<DecodedBlock, FormatError> {
    let mut rh = [0u8; BLOCK_HEADER_BYTES];
    rh[0] = TAG_BLOCK;
    read_full(r, &mut rh[1..], offset + 1, "block header")?;
    let parsed = RecordHeader::parse(header, &rh, index, offset)?;
    let payload = read_payload(r, parsed.payload_bytes, offset + BLOCK_HEADER_BYTES as u64)?;
    decode_block(header, &parsed, &rh, payload, index, offset)
}

/// Sequential block decoder over any reader.
pub struct BlockReader<R: Read> {
    src: Source<R>,
    header: Header,
    offset: u64,
    next_index: u32,
    decoded: Totals,
    index: Vec<IndexEntry>,
    totals: Option<Totals>,
    done: bool,
}

impl<R: Read> BlockReader<R> {
    /// Reads and checks the file header; blocks follow through the iterator.
    pub fn open(mut r: R) -> Result<BlockReader<R>, FormatError> {
        let mut hb = [0u8; HEADER_BYTES];
        read_full(&mut r, &mut hb, 0, "file header")?;
        let header = Header::from_bytes(&hb)?;
        let src = match header.transport {
            Transport::Raw => Source::Raw(r),
            Transport::Zstd => Source::Zstd(Box::new(
                zstd::stream::read::Decoder::new(r).map_err(|source| FormatError::Io {
                    offset: HEADER_BYTES as u64,
                    source,
                })?,
            )),
        };
        Ok(BlockReader {
            src,
            header,
            offset: HEADER_BYTES as u64,
            next_index: 0,
            decoded: Totals::default(),
            index: Vec::new(),
            totals: None,
            done: false,
        })
    }

    /// The file header.
    pub fn header(&self) -> &Header {
        &self.header
    }

    /// The totals of the end record, once the iterator has ended without
    /// error (`None` before).
    pub fn totals(&self) -> Option<Totals> {
        self.totals
    }

    /// Byte offset of the next record (raw-equivalent file offset).
    pub fn offset(&self) -> u64 {
        self.offset
    }

    /// Decodes the whole stream into one triangle list (for tools and
    /// tests; a renderer should iterate blocks instead).
    pub fn read_all_triangles(self) -> Result<Vec<crate::LatticeTriangle>, FormatError> {
        let mut out = Vec::new();
        for b in self {
            out.extend_from_slice(&b?.triangles);
        }
        Ok(out)
    }

    fn next_record(&mut self) -> Result<Option<DecodedBlock>, FormatError> {
        let mut tag = [0u8; 1];
        read_full(&mut self.src, &mut tag, self.offset, "record tag")?;
        match tag[0] {
            TAG_BLOCK => {
                let index = self.next_index;
                let block = read_block_after_tag(&mut self.src, &self.header, index, self.offset)?;
                self.index.push(IndexEntry {
                    offset: self.offset,
                    first_triangle: self.decoded.triangles,
                });
                self.offset += block.stats.record_bytes as u64;
                self.next_index += 1;
                self.decoded.blocks += 1;
                self.decoded.triangles += block.triangles.len() as u64;
                self.decoded.escapes += block.stats.escapes as u64;
                Ok(Some(block))
            }
            TAG_END => {
                self.read_end()?;
                Ok(None)
            }
            t => Err(FormatError::BadTag {
                offset: self.offset,
                tag: t,
            }),
        }
    }

    fn read_end(&mut self) -> Result<(), FormatError> {
        let start = self.offset;
        let mut fixed = [0u8; END_FIXED_BYTES];
        fixed[0] = TAG_END;
        read_full(&mut self.src, &mut fixed[1..], start + 1, "end record")?;
        let bad =
            |at: u64, field: &'static str, value: String, expected: String| FormatError::BadField {
                structure: "end record",
                block: None,
                offset: start + at,
                field,
                value,
                expected,
            };
        if fixed[1..4] != [0, 0, 0] {
            return Err(bad(
                1,
                "reserved",
                format!("{:?}", &fixed[1..4]),
                "0".into(),
            ));
        }
        let totals = Totals {
            blocks: u32::from_le_bytes(fixed[4..8].try_into().expect("4")),
            triangles: u64::from_le_bytes(fixed[8..16].try_into().expect("8")),
            escapes: u64::from_le_bytes(fixed[16..24].try_into().expect("8")),
        };
        if totals != self.decoded {
            return Err(bad(
                4,
                "totals",
                format!("{totals:?}"),
                format!("the decoded totals {:?}", self.decoded),
            ));
        }
        let mut crc = Crc32::new();
        crc.update(&fixed);
        let mut at = start + END_FIXED_BYTES as u64;
        for (i, want) in self.index.iter().enumerate() {
            let mut e = [0u8; INDEX_ENTRY_BYTES];
            read_full(&mut self.src, &mut e, at, "index entry")?;
            crc.update(&e);
            let got = IndexEntry {
                offset: u64::from_le_bytes(e[0..8].try_into().expect("8")),
                first_triangle: u64::from_le_bytes(e[8..16].try_into().expect("8")),
            };
            if got != *want {
                return Err(bad(
                    at - start,
                    "index entry",
                    format!("block {i}: {got:?}"),
                    format!("{want:?}"),
                ));
            }
            at += INDEX_ENTRY_BYTES as u64;
        }
        let mut c = [0u8; 4];
        read_full(&mut self.src, &mut c, at, "end record checksum")?;
        let stored = u32::from_le_bytes(c);
        if stored != crc.finish() {
            return Err(FormatError::Checksum {
                what: "end record",
                block: None,
                offset: start,
                stored,
                computed: crc.finish(),
            });
        }
        at += 4;
        let mut f = [0u8; FOOTER_BYTES];
        read_full(&mut self.src, &mut f, at, "footer")?;
        let end_offset = u64::from_le_bytes(f[0..8].try_into().expect("8"));
        if end_offset != start || f[8..12] != FOOTER_MAGIC {
            return Err(bad(
                at - start,
                "footer",
                format!("offset {end_offset}, magic {:02x?}", &f[8..12]),
                format!("offset {start}, magic \"UTSE\""),
            ));
        }
        at += FOOTER_BYTES as u64;
        let mut extra = [0u8; 1];
        match self.src.read(&mut extra) {
            Ok(0) => {}
            Ok(_) => {
                return Err(FormatError::TrailingBytes {
                    offset: at,
                    count: 1,
                })
            }
            Err(source) => return Err(FormatError::Io { offset: at, source }),
        }
        self.offset = at;
        self.totals = Some(totals);
        Ok(())
    }
}

impl<R: Read> Iterator for BlockReader<R> {
    type Item = Result<DecodedBlock, FormatError>;

    fn next(&mut self) -> Option<Self::Item> {
        if self.done {
            return None;
        }
        match self.next_record() {
            Ok(Some(b)) => Some(Ok(b)),
            Ok(None) => {
                self.done = true;
                None
            }
            Err(e) => {
                self.done = true;
                Some(Err(e))
            }
        }
    }
}

impl<R: Read> std::iter::FusedIterator for BlockReader<R> {}
