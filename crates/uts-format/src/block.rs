//! A block (format-spec §4): the self-contained unit of the block stream.
//!
//! A block is a 48-byte record header (triangle count, payload length,
//! bounding box in lattice units, normal cone, per-block bit widths, CRC-32)
//! followed by a bit-packed payload of one or more strips. A block refers to
//! nothing outside itself except the file header's lattice, so blocks can be
//! decoded alone, in parallel, and culled by their bounds before decoding.
//! The payload layout is the profile's ([`crate::profile_paper`],
//! [`crate::profile_compact`]).

use serde::Serialize;

#[cfg(test)]
use crate::bits::padded;
use crate::bits::{bit_length, BitReader, OutOfBits, PAD_BYTES};
use crate::checksum::Crc32;
use crate::error::FormatError;
use crate::header::{Header, Profile};
use crate::lattice::{LatticePoint, LatticeTriangle};
use crate::normal_cone::{cone_of, NormalCone};
use crate::strip::LatticeStrip;
use crate::{fast_decode, fast_decode_compact2, profile_compact, profile_compact2, profile_paper};

/// Format constant: most triangles one block may hold.
pub const MAX_BLOCK_TRIANGLES: u32 = 65535;
/// Format constant: bytes of a block record header.
pub const BLOCK_HEADER_BYTES: usize = 48;
/// Format constant: tag of a block record.
pub const TAG_BLOCK: u8 = b'B';
/// Format constant: tag of the end record.
pub const TAG_END: u8 = b'E';
/// Format constant: widest explicit vertex index of the compact profile.
pub const MAX_INDEX_BITS: u32 = 18;
/// Format constant: block kind (record byte 1) of a strip payload (§6, §7).
pub const KIND_STRIPS: u8 = 0;
/// Format constant: the predictor bits of a traversal block's kind
/// (profile compact2, §13): 1 parallelogram, 2 equilateral, 3 mean
/// prediction; bits 2..=6 of the kind are `w_escape` (0..=16).
pub const KIND_PREDICTOR_MASK: u8 = 3;

/// Whether a block kind is a traversal kind (predictor bits non-zero).
#[inline]
pub(crate) fn is_traversal(kind: u8) -> bool {
    kind & KIND_PREDICTOR_MASK != 0
}

/// The per-block bit widths (block header bytes 40..44).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
pub struct BlockWidths {
    /// Width of a strip-length field (`length - 1`), 0..=16 bits.
    pub strip: u32,
    /// Compact: width of a base-vertex coordinate relative to the block's
    /// bounding-box minimum (`bit_length` of the largest box extent). Paper: 0.
    pub base: u32,
    /// Compact: width of one signed prediction-residual component, 2..=31.
    /// Paper: 0 (the header's `paper_offset_bits` applies).
    pub resid: u32,
    /// Compact: width of an explicit vertex index, 0..=18. Paper: 0.
    pub index: u32,
}

/// What a block cost and what it holds beside its triangles.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
pub struct BlockStats {
    /// Bytes of the whole record (header + payload).
    pub record_bytes: u32,
    /// Bytes of the payload.
    pub payload_bytes: u32,
    /// Bits of the payload actually used (before the final padding).
    pub payload_bits: u64,
    /// Strips in the block.
    pub strips: u32,
    /// Vertices sent (not reused) in the block.
    pub new_vertices: u32,
    /// Records that needed the escape (an absolute vertex instead of an
    /// offset that did not fit its width).
    pub escapes: u32,
    /// The block's widths.
    pub widths: BlockWidths,
    /// Record byte 1: [`KIND_STRIPS`] for a strip payload, else a traversal
    /// kind of the `compact2` profile (format-spec §13). Not serialized: the
    /// test vectors' JSON statistics predate it (`uts info` reports the
    /// kinds as block counts instead).
    #[serde(skip)]
    pub kind: u8,
}

/// One decoded block: what the renderer consumes.
///
/// Coordinates are lattice units (LSB steps): the position of a point `q` in
/// metres is `Lattice::dequantize(q)` of the file header's lattice. A vertex
/// shared by several triangles or blocks has bit-identical coordinates
/// everywhere.
#[derive(Clone, Debug, PartialEq)]
pub struct DecodedBlock {
    /// Index of the block in the file (0-based).
    pub index: u32,
    /// Bounding box of the block's vertices, lattice units, `[min, max]`
    /// inclusive; exact (the decoder checks it).
    pub bbox_lsb: [[i32; 3]; 2],
    /// Conservative cone of the block's triangle normals.
    pub normal_cone: NormalCone,
    /// The triangles, counter-clockwise, in strip order.
    pub triangles: Vec<LatticeTriangle>,
    /// Sizes, widths and escape count.
    pub stats: BlockStats,
}

/// A problem inside a payload, before it is placed in the file.
#[derive(Debug)]
pub(crate) struct PayloadError {
    pub bit: u64,
    pub field: &'static str,
    pub value: String,
    pub expected: String,
}

impl From<OutOfBits> for PayloadError {
    fn from(e: OutOfBits) -> Self {
        PayloadError {
            bit: e.bit,
            field: "payload",
            value: "end of payload".into(),
            expected: "more bits (payload_bytes too small for triangle_count)".into(),
        }
    }
}

/// Everything a payload decoder needs from the record header.
pub(crate) struct BlockContext {
    pub triangle_count: u32,
    pub bbox: [[i32; 3]; 2],
    pub widths: BlockWidths,
}

impl BlockContext {
    /// Checks that `v` lies in the block's bounding box.
    #[inline]
    pub fn check_inside(
        &self,
        v: [i64; 3],
        bit: u64,
        field: &'static str,
    ) -> Result<LatticePoint, PayloadError> {
        for k in 0..3 {
            if v[k] < self.bbox[0][k] as i64 || v[k] > self.bbox[1][k] as i64 {
                return Err(PayloadError {
                    bit,
                    field,
                    value: format!("vertex {v:?}"),
                    expected: format!("inside the block bounding box {:?}", self.bbox),
                });
            }
        }
        Ok([v[0] as i32, v[1] as i32, v[2] as i32])
    }

    /// Reads a strip's `strip_length` field (stored as length - 1) and checks
    /// it against the `left` triangles the block still owes.
    pub fn read_strip_length(&self, r: &mut BitReader, left: usize) -> Result<usize, PayloadError> {
        let bit = r.position();
        let len = r.get(self.widths.strip)? as usize + 1;
        if len > left {
            return Err(PayloadError {
                bit,
                field: "strip_length",
                value: len.to_string(),
                expected: format!("at most the {left} triangles left in the block"),
            });
        }
        Ok(len)
    }
}

/// The parsed 48-byte record header of a block.
#[derive(Clone, Copy, Debug)]
pub(crate) struct RecordHeader {
    pub triangle_count: u32,
    pub payload_bytes: u32,
    pub bbox: [[i32; 3]; 2],
    pub axis_q: [i16; 3],
    pub cos_q: i16,
    pub widths: BlockWidths,
    pub crc: u32,
    /// Record byte 1: [`KIND_STRIPS`] or a traversal kind (§13).
    pub kind: u8,
}

fn i32_at(b: &[u8], o: usize) -> i32 {
    i32::from_le_bytes(b[o..o + 4].try_into().expect("4 bytes"))
}
fn i16_at(b: &[u8], o: usize) -> i16 {
    i16::from_le_bytes([b[o], b[o + 1]])
}

/// Upper bound on the payload bits of a block (decoders reject larger
/// `payload_bytes` before reading, so memory stays bounded by the header).
pub(crate) fn max_payload_bits(h: &Header, kind: u8, triangles: u32, w: &BlockWidths) -> u64 {
    let n = h.n_vertex as u64;
    let per = match (h.profile, is_traversal(kind)) {
        (Profile::Paper, _) => w.strip as u64 + 9 * n + 1 + 3 * h.paper_offset_bits as u64 + 3 * n,
        (_, true) => {
            // Version-3 code: a class flag per vertex and the payload's
            // first byte (short widths are at most the long ones).
            let v3 = (kind & profile_compact2::KIND_V3 != 0) as u64;
            let esc = w.base.max((kind as u32 >> 2) & 31) as u64;
            4 * (6 + w.strip as u64 + 2 * w.resid as u64 + w.index as u64 + 3 * esc + v3)
                + 9 * w.base as u64
                + 8 * v3
        }
        _ => w.strip as u64 + 1 + 3 * (4 + w.index as u64 + 3 * w.base as u64 + 3 * w.resid as u64),
    };
    triangles as u64 * per
}

impl RecordHeader {
    /// Parses and range-checks the record header (the tag is byte 0).
    pub(crate) fn parse(
        h: &Header,
        b: &[u8; BLOCK_HEADER_BYTES],
        block: u32,
        offset: u64,
    ) -> Result<RecordHeader, FormatError> {
        let bad = |field: &'static str, at: usize, value: String, expected: String| {
            FormatError::BadField {
                structure: "block",
                block: Some(block),
                offset: offset + at as u64,
                field,
                value,
                expected,
            }
        };
        let kind = b[1];
        let kinds_ok = match h.profile {
            Profile::Compact2 => {
                kind == KIND_STRIPS
                    || (is_traversal(kind)
                        && ((kind >> 2) & 31) as u32 <= profile_compact2::MAX_RESIDUAL_BITS
                        && (kind & profile_compact2::KIND_V3 == 0 || h.version >= 3))
            }
            _ => kind == KIND_STRIPS,
        };
        if !kinds_ok {
            return Err(bad(
                "kind",
                1,
                kind.to_string(),
                "0 (strips); in profile compact2 also predictor 1..=3 + 4 w_escape (w_escape 0..=16), + 128 for the version-3 code (version 3 only)"
                    .into(),
            ));
        }
        let triangle_count = u16::from_le_bytes([b[2], b[3]]) as u32;
        if triangle_count == 0 || triangle_count > h.max_block_triangles {
            return Err(bad(
                "triangle_count",
                2,
                triangle_count.to_string(),
                format!(
                    "1..={} (the header's max_block_triangles)",
                    h.max_block_triangles
                ),
            ));
        }
        let payload_bytes = u32::from_le_bytes(b[4..8].try_into().expect("4 bytes"));
        let mut bbox = [[0i32; 3]; 2];
        for k in 0..3 {
            bbox[0][k] = i32_at(b, 8 + 4 * k);
            bbox[1][k] = i32_at(b, 20 + 4 * k);
        }
        let maxc = h.max_coordinate_lsb();
        for k in 0..3 {
            let (lo, hi) = (bbox[0][k] as i64, bbox[1][k] as i64);
            if lo < 0 || hi > maxc || lo > hi {
                return Err(bad(
                    "bbox",
                    8 + 4 * k,
                    format!("[{lo}, {hi}] on axis {k}"),
                    format!("0 <= min <= max <= {maxc} (2^n_vertex - 1)"),
                ));
            }
        }
        let axis_q = [i16_at(b, 32), i16_at(b, 34), i16_at(b, 36)];
        let cos_q = i16_at(b, 38);
        if cos_q < -32767 || (cos_q > -32767 && axis_q == [0; 3]) {
            return Err(bad(
                "normal_cone",
                32,
                format!("axis {axis_q:?} cos {cos_q}"),
                "cos in -32767..=32767, axis non-zero unless cos = -32767".into(),
            ));
        }
        let widths = BlockWidths {
            strip: b[40] as u32,
            base: b[41] as u32,
            resid: b[42] as u32,
            index: b[43] as u32,
        };
        if widths.strip > 16 {
            return Err(bad(
                "w_strip",
                40,
                widths.strip.to_string(),
                "0..=16".into(),
            ));
        }
        match h.profile {
            Profile::Paper => {
                if widths.base != 0 || widths.resid != 0 || widths.index != 0 {
                    return Err(bad(
                        "widths",
                        41,
                        format!("{widths:?}"),
                        "w_base = w_resid = w_index = 0 in the paper profile".into(),
                    ));
                }
            }
            Profile::Compact | Profile::Compact2 => {
                let extent = (0..3)
                    .map(|k| (bbox[1][k] as i64 - bbox[0][k] as i64) as u64)
                    .max()
                    .unwrap_or(0);
                let want = bit_length(extent);
                if widths.base != want {
                    return Err(bad(
                        "w_base",
                        41,
                        widths.base.to_string(),
                        format!("{want} (bit length of the largest bbox extent)"),
                    ));
                }
                if !(2..=31).contains(&widths.resid) {
                    return Err(bad(
                        "w_resid",
                        42,
                        widths.resid.to_string(),
                        "2..=31".into(),
                    ));
                }
                if is_traversal(kind) {
                    use profile_compact2::{MAX_BASE_BITS, MAX_RESIDUAL_BITS};
                    if widths.base > MAX_BASE_BITS {
                        return Err(bad(
                            "w_base",
                            41,
                            widths.base.to_string(),
                            format!("0..={MAX_BASE_BITS} in a traversal block"),
                        ));
                    }
                    for (at, w, name) in [
                        (42, widths.resid, "w_tangent"),
                        (43, widths.index, "w_height"),
                    ] {
                        if !(2..=MAX_RESIDUAL_BITS).contains(&w) {
                            return Err(bad(
                                name,
                                at,
                                w.to_string(),
                                format!("2..={MAX_RESIDUAL_BITS} in a traversal block"),
                            ));
                        }
                    }
                    if widths.strip > profile_compact2::MAX_SPLIT_BITS {
                        return Err(bad(
                            "w_split",
                            40,
                            widths.strip.to_string(),
                            format!("0..={}", profile_compact2::MAX_SPLIT_BITS),
                        ));
                    }
                } else if widths.index > MAX_INDEX_BITS {
                    return Err(bad(
                        "w_index",
                        43,
                        widths.index.to_string(),
                        format!("0..={MAX_INDEX_BITS}"),
                    ));
                }
            }
        }
        let bound = max_payload_bits(h, kind, triangle_count, &widths).div_ceil(8);
        if payload_bytes as u64 > bound || payload_bytes == 0 {
            return Err(bad(
                "payload_bytes",
                4,
                payload_bytes.to_string(),
                format!("1..={bound} for {triangle_count} triangles at these widths"),
            ));
        }
        let crc = u32::from_le_bytes(b[44..48].try_into().expect("4 bytes"));
        Ok(RecordHeader {
            triangle_count,
            payload_bytes,
            bbox,
            axis_q,
            cos_q,
            widths,
            crc,
            kind,
        })
    }
}

/// Encodes one block of strips (at most `max_block_triangles` triangles in
/// all, every vertex inside `0 .. 2^n_vertex`) into its record bytes.
pub fn encode_block(
    h: &Header,
    strips: &[LatticeStrip],
) -> Result<(Vec<u8>, BlockStats), FormatError> {
    let triangles: Vec<LatticeTriangle> = strips.iter().flat_map(|s| s.triangles()).collect();
    let count = triangles.len() as u32;
    if strips.is_empty() || count > h.max_block_triangles {
        return Err(FormatError::InvalidInput(format!(
            "a block needs 1..={} triangles, got {count}",
            h.max_block_triangles
        )));
    }
    let maxc = h.max_coordinate_lsb();
    let mut bbox = [[i32::MAX; 3], [i32::MIN; 3]];
    for t in &triangles {
        for v in t {
            for k in 0..3 {
                if (v[k] as i64) < 0 || v[k] as i64 > maxc {
                    return Err(FormatError::InvalidInput(format!(
                        "vertex {v:?} is outside the lattice range 0..={maxc} of n_vertex = {}",
                        h.n_vertex
                    )));
                }
                bbox[0][k] = bbox[0][k].min(v[k]);
                bbox[1][k] = bbox[1][k].max(v[k]);
            }
        }
    }
    let longest = strips.iter().map(|s| s.len()).max().unwrap_or(1) as u64;
    let mut widths = BlockWidths {
        strip: bit_length(longest - 1),
        ..BlockWidths::default()
    };
    let mut stats = BlockStats {
        strips: strips.len() as u32,
        ..BlockStats::default()
    };
    let mut kind = KIND_STRIPS;
    let (payload, bits) = match h.profile {
        Profile::Paper => profile_paper::encode(h, strips, &widths, &mut stats),
        Profile::Compact => profile_compact::encode(strips, bbox, &mut widths, &mut stats),
        Profile::Compact2 => {
            // The traversal when it covers the block and is smaller, else
            // the strip payload.
            let (mut sw, mut ss) = (widths, stats);
            let strips_payload = profile_compact::encode(strips, bbox, &mut sw, &mut ss);
            let (mut tw, mut ts) = (widths, stats);
            match profile_compact2::encode(strips, bbox, &mut tw, &mut ts) {
                Some((p, bits, _, pred))
                    if bits <= strips_payload.1
                        && bits <= max_payload_bits(h, pred, count, &tw) =>
                {
                    kind = pred;
                    (widths, stats) = (tw, ts);
                    (p, bits)
                }
                _ => {
                    (widths, stats) = (sw, ss);
                    strips_payload
                }
            }
        }
    };
    stats.widths = widths;
    stats.payload_bits = bits;
    stats.payload_bytes = payload.len() as u32;
    stats.record_bytes = (BLOCK_HEADER_BYTES + payload.len()) as u32;
    let (axis_q, cos_q) = cone_of(&triangles);
    let mut out = Vec::with_capacity(BLOCK_HEADER_BYTES + payload.len());
    out.push(TAG_BLOCK);
    out.push(kind);
    out.extend_from_slice(&(count as u16).to_le_bytes());
    out.extend_from_slice(&(payload.len() as u32).to_le_bytes());
    for corner in bbox {
        for c in corner {
            out.extend_from_slice(&c.to_le_bytes());
        }
    }
    for a in axis_q {
        out.extend_from_slice(&a.to_le_bytes());
    }
    out.extend_from_slice(&cos_q.to_le_bytes());
    out.extend_from_slice(&[
        widths.strip as u8,
        widths.base as u8,
        widths.resid as u8,
        widths.index as u8,
    ]);
    let mut crc = Crc32::new();
    crc.update(&out);
    crc.update(&payload);
    out.extend_from_slice(&crc.finish().to_le_bytes());
    out.extend_from_slice(&payload);
    Ok((out, stats))
}

/// Reusable memory of a block decoder: the padded payload and the compact
/// profile's vertex list. Kept across blocks by [`crate::BlockReader`], so
/// steady-state decoding allocates nothing.
#[derive(Debug, Default)]
pub(crate) struct DecodeScratch {
    /// The payload followed by [`crate::bits::PAD_BYTES`] zero bytes.
    pub payload: Vec<u8>,
    /// The compact profile's vertex list.
    pub list: Vec<LatticePoint>,
    /// The traversal decoder's vertices and loops.
    pub traversal: profile_compact2::Scratch,
    /// The fast traversal decoder's vertices and loops.
    pub fast_traversal: fast_decode_compact2::Scratch,
}

impl DecodedBlock {
    /// An empty block (index 0, no triangles), to be filled by
    /// [`crate::BlockReader::next_into`].
    pub fn empty() -> DecodedBlock {
        DecodedBlock {
            index: 0,
            bbox_lsb: [[0; 3]; 2],
            normal_cone: NormalCone::ALL,
            triangles: Vec::new(),
            stats: BlockStats::default(),
        }
    }
}

impl Default for DecodedBlock {
    fn default() -> Self {
        DecodedBlock::empty()
    }
}

/// The record's checksum (its header's first 44 bytes and its payload)
/// against the stored one.
pub(crate) fn check_record_crc(
    rh: &RecordHeader,
    record_header: &[u8; BLOCK_HEADER_BYTES],
    payload: &[u8],
    index: u32,
    offset: u64,
) -> Result<(), FormatError> {
    let mut crc = Crc32::new();
    crc.update(&record_header[..44]);
    crc.update(payload);
    let computed = crc.finish();
    if computed != rh.crc {
        return Err(FormatError::Checksum {
            what: "block",
            block: Some(index),
            offset,
            stored: rh.crc,
            computed,
        });
    }
    Ok(())
}

/// Decodes a block from its 48 record-header bytes and its payload into a
/// reused block, checking the CRC and every "must" of format-spec §4-§7.
/// `scratch.payload` holds the payload (exactly `payload_bytes` long; it is
/// padded here). Tries the
/// fast decoder ([`crate::fast_decode`]) and, when it cannot prove the
/// block valid, the checked decoder, whose typed error is returned.
pub(crate) fn decode_block_into(
    h: &Header,
    rh: &RecordHeader,
    record_header: &[u8; BLOCK_HEADER_BYTES],
    scratch: &mut DecodeScratch,
    index: u32,
    offset: u64,
    out: &mut DecodedBlock,
) -> Result<(), FormatError> {
    let len = scratch.payload.len();
    check_record_crc(rh, record_header, &scratch.payload, index, offset)?;
    scratch.payload.extend_from_slice(&[0u8; PAD_BYTES]);
    let ctx = BlockContext {
        triangle_count: rh.triangle_count,
        bbox: rh.bbox,
        widths: rh.widths,
    };
    let mut stats = BlockStats {
        widths: rh.widths,
        payload_bytes: len as u32,
        record_bytes: (BLOCK_HEADER_BYTES + len) as u32,
        ..BlockStats::default()
    };
    let fast = match (h.profile, rh.kind) {
        (Profile::Paper, _) => fast_decode::paper(
            h.n_vertex,
            h.paper_offset_bits,
            &ctx,
            &scratch.payload,
            len,
            &mut out.triangles,
            &mut stats,
        ),
        (_, k) if is_traversal(k) => fast_decode_compact2::decode(
            &ctx,
            k,
            &scratch.payload,
            len,
            &mut out.triangles,
            &mut scratch.fast_traversal,
            &mut stats,
        ),
        _ => fast_decode::compact(
            &ctx,
            &scratch.payload,
            len,
            &mut out.triangles,
            &mut scratch.list,
            &mut stats,
        ),
    };
    match fast {
        Ok(bits) => stats.payload_bits = bits,
        Err(_) => {
            out.triangles.clear();
            stats = checked_payload(
                h,
                rh.kind,
                &ctx,
                &scratch.payload,
                len,
                index,
                offset,
                out,
                &mut scratch.traversal,
            )?;
        }
    }
    out.index = index;
    out.bbox_lsb = rh.bbox;
    out.normal_cone = NormalCone::from_stored(rh.axis_q, rh.cos_q);
    out.stats = stats;
    out.stats.kind = rh.kind;
    Ok(())
}

/// The checked decoder of one payload (`buf` padded, `len` payload bytes):
/// every "must" tested where it applies, with the failing field and bit.
#[allow(clippy::too_many_arguments)]
fn checked_payload(
    h: &Header,
    kind: u8,
    ctx: &BlockContext,
    buf: &[u8],
    len: usize,
    index: u32,
    offset: u64,
    out: &mut DecodedBlock,
    traversal: &mut profile_compact2::Scratch,
) -> Result<BlockStats, FormatError> {
    let mut r = BitReader::new(buf, len);
    let triangles = &mut out.triangles;
    let mut stats = BlockStats {
        widths: ctx.widths,
        payload_bytes: len as u32,
        record_bytes: (BLOCK_HEADER_BYTES + len) as u32,
        ..BlockStats::default()
    };
    let payload_offset = offset + BLOCK_HEADER_BYTES as u64;
    let place = |e: PayloadError| FormatError::BadField {
        structure: "payload",
        block: Some(index),
        offset: payload_offset + e.bit / 8,
        field: e.field,
        value: e.value,
        expected: format!("{} (payload bit {})", e.expected, e.bit),
    };
    match (h.profile, kind) {
        (Profile::Paper, _) => profile_paper::decode(h, ctx, &mut r, triangles, &mut stats),
        (_, k) if is_traversal(k) => {
            profile_compact2::decode(ctx, kind, &mut r, triangles, &mut stats, traversal)
        }
        _ => profile_compact::decode(ctx, &mut r, triangles, &mut stats),
    }
    .map_err(place)?;
    stats.payload_bits = r.position();
    // Padding: fewer than 8 bits left, all zero.
    let rest = r.remaining();
    let pad_bit = r.position();
    if rest >= 8
        || r.get(rest as u32)
            .map_err(PayloadError::from)
            .map_err(place)?
            != 0
    {
        return Err(place(PayloadError {
            bit: pad_bit,
            field: "padding",
            value: format!("{rest} bits left, or non-zero"),
            expected: "fewer than 8 zero bits after the last triangle".into(),
        }));
    }
    // The stored box must be exact.
    let bb = fast_decode::exact_box(triangles);
    if bb != ctx.bbox {
        return Err(FormatError::BadField {
            structure: "block",
            block: Some(index),
            offset: offset + 8,
            field: "bbox",
            value: format!("{:?}", ctx.bbox),
            expected: format!("the exact box of the decoded vertices {bb:?}"),
        });
    }
    Ok(stats)
}

/// A decoded payload (triangles and stats), or `None` on rejection.
#[cfg(test)]
pub(crate) type Decoded = Option<(Vec<LatticeTriangle>, BlockStats)>;

/// Test helper: flips one bit per entry of `flips` in the encoded block
/// `rec`. When there are three flips or more, the first lands in record
/// bytes `8 .. 8 + header_span` (the box and widths); the others land in the
/// payload.
#[cfg(test)]
pub(crate) fn flip_record_bits(rec: &mut [u8], flips: &[u32], header_span: usize) {
    let n = flips.len();
    for (i, f) in flips.iter().enumerate() {
        let at = if i == 0 && n >= 3 {
            8 * 8 + (*f as usize % (header_span * 8))
        } else {
            BLOCK_HEADER_BYTES * 8 + (*f as usize % ((rec.len() - BLOCK_HEADER_BYTES) * 8))
        };
        rec[at / 8] ^= 1 << (at % 8);
    }
}

/// What [`damaged_block`] made of an encoded block.
#[cfg(test)]
pub(crate) enum Damaged {
    /// The flipped record header no longer parses (nothing to compare).
    HeaderRefused,
    /// The parsed header names another payload length (not a useful case).
    LengthChanged,
    /// The damaged record and the context its header gives.
    Block(Vec<u8>, BlockContext),
}

/// Test helper for the decoders' agreement property tests: encodes
/// `strips` as one block, flips bits as [`flip_record_bits`] does, parses
/// the record header, then appends `extra` (a trailing byte after the
/// padding, which a decoder must refuse) and cuts `cut` bytes off the end
/// (a payload cut short, which it must refuse too; at least one payload
/// byte is kept).
#[cfg(test)]
pub(crate) fn damaged_block(
    h: &Header,
    strips: &[LatticeStrip],
    flips: &[u32],
    header_span: usize,
    extra: Option<u8>,
    cut: Option<usize>,
) -> Damaged {
    let (mut rec, _) = encode_block(h, strips).expect("encodes");
    flip_record_bits(&mut rec, flips, header_span);
    let head: [u8; BLOCK_HEADER_BYTES] = rec[..BLOCK_HEADER_BYTES].try_into().unwrap();
    let Ok(rh) = RecordHeader::parse(h, &head, 0, 0) else {
        return Damaged::HeaderRefused;
    };
    if rec.len() - BLOCK_HEADER_BYTES != rh.payload_bytes as usize {
        return Damaged::LengthChanged;
    }
    rec.extend(extra);
    if let Some(k) = cut {
        rec.truncate((rec.len() - k).max(BLOCK_HEADER_BYTES + 1));
    }
    let ctx = BlockContext {
        triangle_count: rh.triangle_count,
        bbox: rh.bbox,
        widths: rh.widths,
    };
    Damaged::Block(rec, ctx)
}

/// Test hook: decodes one payload with the checked decoder and with the
/// fast decoder and returns both results, for the agreement property tests.
#[cfg(test)]
pub(crate) fn decode_both(h: &Header, ctx: &BlockContext, payload: &[u8]) -> (Decoded, Decoded) {
    decode_both_kind(h, KIND_STRIPS, ctx, payload)
}

/// [`decode_both`] for a block of kind `kind` (record byte 1): a traversal
/// kind goes to the traversal decoders.
#[cfg(test)]
pub(crate) fn decode_both_kind(
    h: &Header,
    kind: u8,
    ctx: &BlockContext,
    payload: &[u8],
) -> (Decoded, Decoded) {
    let len = payload.len();
    let buf = padded(payload.to_vec());
    let mut out = DecodedBlock::empty();
    let checked = checked_payload(
        h,
        kind,
        ctx,
        &buf,
        len,
        0,
        0,
        &mut out,
        &mut Default::default(),
    )
    .ok()
    .map(|s| (out.triangles.clone(), s));
    let mut tris = Vec::new();
    let mut list = Vec::new();
    let mut stats = BlockStats {
        widths: ctx.widths,
        payload_bytes: len as u32,
        record_bytes: (BLOCK_HEADER_BYTES + len) as u32,
        ..BlockStats::default()
    };
    let fast = match h.profile {
        _ if is_traversal(kind) => fast_decode_compact2::decode(
            ctx,
            kind,
            &buf,
            len,
            &mut tris,
            &mut Default::default(),
            &mut stats,
        ),
        Profile::Paper => fast_decode::paper(
            h.n_vertex,
            h.paper_offset_bits,
            ctx,
            &buf,
            len,
            &mut tris,
            &mut stats,
        ),
        _ => fast_decode::compact(ctx, &buf, len, &mut tris, &mut list, &mut stats),
    }
    .ok()
    .map(|bits| {
        stats.payload_bits = bits;
        (tris, stats)
    });
    (checked, fast)
}
