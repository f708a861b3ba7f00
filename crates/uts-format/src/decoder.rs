//! The streaming, `Read`-based decoder (format-spec §10): reads a packed
//! file front to back from any reader (a pipe included) and yields one
//! [`DecodedBlock`] at a time.
//!
//! Memory is bounded by one block (at most `max_block_triangles` of the
//! header, itself at most 65535) plus 16 bytes per block for checking the
//! index at the end (for the split transport, §2.3, plus 16 zstd windows
//! of 1 MiB and one chunk of at most 4 MiB of streams, read and rebuilt
//! one at a time); a payload is read incrementally, so a lying length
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

use crate::bits::PAD_BYTES;
use crate::block::{
    decode_block_into, DecodeScratch, DecodedBlock, RecordHeader, BLOCK_HEADER_BYTES, TAG_BLOCK,
    TAG_END,
};
use crate::checksum::Crc32;
use crate::error::FormatError;
use crate::header::{Header, Transport, HEADER_BYTES, MAGIC};
use crate::trailer::{
    IndexEntry, Totals, END_FIXED_BYTES, FOOTER_BYTES, FOOTER_MAGIC, INDEX_ENTRY_BYTES,
};

enum Source<R: Read> {
    Raw(R),
    Zstd(Box<zstd::stream::read::Decoder<'static, std::io::BufReader<R>>>),
    /// The raw block stream rebuilt chunk by chunk from the split form
    /// (§2.3).
    Split(Box<crate::transport_split::SplitReader<R>>),
}

impl<R: Read> Read for Source<R> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        match self {
            Source::Raw(r) => r.read(buf),
            Source::Zstd(r) => r.read(buf),
            Source::Split(r) => r.read(buf),
        }
    }
}

/// The typed error of a failed read: a [`FormatError`] carried inside the
/// `io::Error` (the split transport's reader reports them so) is returned
/// as it is; anything else is [`FormatError::Io`] at `offset`.
pub(crate) fn from_io(offset: u64, source: std::io::Error) -> FormatError {
    if source.get_ref().is_some_and(|e| e.is::<FormatError>()) {
        if let Some(Ok(e)) = source.into_inner().map(|e| e.downcast::<FormatError>()) {
            return *e;
        }
        return FormatError::Io {
            offset,
            source: std::io::Error::other("split transport"),
        };
    }
    FormatError::Io { offset, source }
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
            Err(source) => return Err(from_io(offset + got as u64, source)),
        }
    }
    Ok(())
}

/// Reads the 128-byte file header. A short input whose first bytes are not
/// the magic is [`FormatError::BadMagic`] (not a packed file at all, such as
/// a small mesh file), not a truncated header.
pub(crate) fn read_header_bytes<R: Read>(r: &mut R) -> Result<[u8; HEADER_BYTES], FormatError> {
    let mut hb = [0u8; HEADER_BYTES];
    match read_full(r, &mut hb, 0, "file header") {
        Ok(()) => Ok(hb),
        Err(FormatError::Truncated { got, .. })
            if got > 0 && {
                let n = (got as usize).min(MAGIC.len());
                hb[..n] != MAGIC[..n]
            } =>
        {
            Err(FormatError::BadMagic {
                found: [hb[0], hb[1], hb[2], hb[3]],
            })
        }
        Err(e) => Err(e),
    }
}

/// Reads a block record's payload incrementally into `buf` (cleared first;
/// memory grows only as bytes arrive, and a reused buffer keeps its
/// capacity).
pub(crate) fn read_payload_into<R: Read>(
    r: &mut R,
    len: u32,
    offset: u64,
    buf: &mut Vec<u8>,
) -> Result<(), FormatError> {
    buf.clear();
    if buf.capacity() < (len as usize).min(1 << 16) + PAD_BYTES {
        buf.reserve((len as usize).min(1 << 16) + PAD_BYTES);
    }
    let got = r
        .by_ref()
        .take(len as u64)
        .read_to_end(buf)
        .map_err(|source| from_io(offset, source))?;
    if got < len as usize {
        return Err(FormatError::Truncated {
            offset,
            what: "block payload",
            needed: len as u64,
            got: got as u64,
        });
    }
    Ok(())
}

/// Parses a block record whose tag byte was already read, into a reused
/// block with reused scratch memory.
pub(crate) fn read_block_after_tag_into<R: Read>(
    r: &mut R,
    header: &Header,
    index: u32,
    offset: u64,
    scratch: &mut DecodeScratch,
    out: &mut DecodedBlock,
) -> Result<(), FormatError> {
    let mut rh = [0u8; BLOCK_HEADER_BYTES];
    rh[0] = TAG_BLOCK;
    read_full(r, &mut rh[1..], offset + 1, "block header")?;
    read_block_after_header_into(r, header, &rh, index, offset, scratch, out)
}

/// Parses a block record whose header (`rh`, tag byte included) was
/// already read: reads the payload and decodes it into `out`.
pub(crate) fn read_block_after_header_into<R: Read>(
    r: &mut R,
    header: &Header,
    rh: &[u8; BLOCK_HEADER_BYTES],
    index: u32,
    offset: u64,
    scratch: &mut DecodeScratch,
    out: &mut DecodedBlock,
) -> Result<(), FormatError> {
    let parsed = RecordHeader::parse(header, rh, index, offset)?;
    read_payload_into(
        r,
        parsed.payload_bytes,
        offset + BLOCK_HEADER_BYTES as u64,
        &mut scratch.payload,
    )?;
    decode_block_into(header, &parsed, rh, scratch, index, offset, out)
}

/// Which kernel decodes paper payloads in this process: `"avx2"` (x86-64
/// with AVX2 and BMI2, detected at run time, for component widths up to
/// 10 bits; wider ones use the portable kernel) or `"portable"` (any other
/// CPU, or `UTS_DECODE_KERNEL=portable` in the environment). Both decode
/// the same triangles and accept the same files; for benchmark reports.
/// Compact payloads follow the same choice (their AVX2 kernel takes
/// residual widths up to 10 bits).
pub fn paper_kernel_name() -> &'static str {
    match crate::fast_decode_paper::kernel() {
        crate::fast_decode_paper::Kernel::Portable => "portable",
        #[cfg(target_arch = "x86_64")]
        crate::fast_decode_paper::Kernel::Avx2 => "avx2",
    }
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
    scratch: DecodeScratch,
}

impl<R: Read> BlockReader<R> {
    /// Reads and checks the file header; blocks follow through the iterator.
    pub fn open(mut r: R) -> Result<BlockReader<R>, FormatError> {
        let hb = read_header_bytes(&mut r)?;
        let header = Header::from_bytes(&hb)?;
        let src = match header.transport {
            Transport::Raw => Source::Raw(r),
            Transport::Zstd => Source::Zstd(Box::new(
                zstd::stream::read::Decoder::new(r).map_err(|source| FormatError::Io {
                    offset: HEADER_BYTES as u64,
                    source,
                })?,
            )),
            Transport::ZstdSplit => {
                Source::Split(Box::new(crate::transport_split::SplitReader::new(r)?))
            }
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
            scratch: DecodeScratch::default(),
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
    pub fn read_all_triangles(mut self) -> Result<Vec<crate::LatticeTriangle>, FormatError> {
        let mut out = Vec::new();
        let mut block = DecodedBlock::empty();
        while self.next_into(&mut block)? {
            out.extend_from_slice(&block.triangles);
        }
        Ok(out)
    }

    /// Decodes the next block into `block`, reusing its triangle buffer
    /// (and this reader's payload and vertex-list buffers), so that a loop
    /// over a whole file allocates nothing once the buffers have grown to
    /// one block. Returns `Ok(true)` when `block` holds the next block,
    /// `Ok(false)` at the (checked) end of the file, and the same typed
    /// errors as the iterator; after an error or the end, it keeps returning
    /// `Ok(false)`. On `Ok(false)` or an error, `block`'s content is
    /// unspecified. Mixing it with the iterator is allowed.
    ///
    /// ```no_run
    /// use uts_format::{BlockReader, DecodedBlock};
    /// let file = std::io::BufReader::new(std::fs::File::open("bunny.uts")?);
    /// let mut reader = BlockReader::open(file)?;
    /// let mut block = DecodedBlock::empty();
    /// let mut triangles = 0;
    /// while reader.next_into(&mut block)? {
    ///     triangles += block.triangles.len();
    /// }
    /// # let _ = triangles;
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn next_into(&mut self, block: &mut DecodedBlock) -> Result<bool, FormatError> {
        if self.done {
            return Ok(false);
        }
        match self.next_record_into(block) {
            Ok(true) => Ok(true),
            Ok(false) => {
                self.done = true;
                Ok(false)
            }
            Err(e) => {
                self.done = true;
                Err(e)
            }
        }
    }

    fn next_record_into(&mut self, block: &mut DecodedBlock) -> Result<bool, FormatError> {
        if let Source::Split(s) = &mut self.src {
            // A split traversal record straight from the streams.
            if s.next_block_direct(
                &self.header,
                self.next_index,
                self.offset,
                &mut self.scratch,
                block,
            )? {
                self.record_decoded(block);
                return Ok(true);
            }
        }
        let mut tag = [0u8; 1];
        read_full(&mut self.src, &mut tag, self.offset, "record tag")?;
        match tag[0] {
            TAG_BLOCK => {
                let index = self.next_index;
                read_block_after_tag_into(
                    &mut self.src,
                    &self.header,
                    index,
                    self.offset,
                    &mut self.scratch,
                    block,
                )?;
                self.record_decoded(block);
                Ok(true)
            }
            TAG_END => {
                self.read_end()?;
                Ok(false)
            }
            t => Err(FormatError::BadTag {
                offset: self.offset,
                tag: t,
            }),
        }
    }

    /// The bookkeeping of a decoded block (its index entry, the totals).
    fn record_decoded(&mut self, block: &DecodedBlock) {
        self.index.push(IndexEntry {
            offset: self.offset,
            first_triangle: self.decoded.triangles,
        });
        self.offset += block.stats.record_bytes as u64;
        self.next_index += 1;
        self.decoded.blocks += 1;
        self.decoded.triangles += block.triangles.len() as u64;
        self.decoded.escapes += block.stats.escapes as u64;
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
            Err(source) => return Err(from_io(at, source)),
        }
        self.offset = at;
        self.totals = Some(totals);
        Ok(())
    }
}

impl<R: Read> Iterator for BlockReader<R> {
    type Item = Result<DecodedBlock, FormatError>;

    fn next(&mut self) -> Option<Self::Item> {
        let mut block = DecodedBlock::empty();
        match self.next_into(&mut block) {
            Ok(true) => Some(Ok(block)),
            Ok(false) => None,
            Err(e) => Some(Err(e)),
        }
    }
}

impl<R: Read> std::iter::FusedIterator for BlockReader<R> {}

#[cfg(test)]
mod header_read_tests {
    use super::*;

    #[test]
    fn a_short_input_without_the_magic_is_not_a_truncated_header() {
        // A 60-byte OBJ was "truncated input: file header needs 128 bytes".
        let obj = b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";
        assert!(matches!(
            read_header_bytes(&mut &obj[..]),
            Err(FormatError::BadMagic { found }) if found == *b"v 0 "
        ));
        assert!(matches!(
            read_header_bytes(&mut &b"x"[..]),
            Err(FormatError::BadMagic { .. })
        ));
        // A valid prefix cut short, and an empty input, stay truncated.
        for cut in [&b""[..], &b"UT"[..], &b"UTSF\x03\x00"[..]] {
            assert!(matches!(
                read_header_bytes(&mut &cut[..]),
                Err(FormatError::Truncated { .. })
            ));
        }
    }
}
