//! A paper-profile block decoded straight into the form a streaming
//! renderer consumes: its vertex list and, per triangle, three indices
//! into it ([`IndexedStrips`]), instead of three lattice points per
//! triangle. Every triangle adds one vertex, its last corner (a record's
//! new vertex, or an escape's absolute vertex), listed at the triangle's
//! position, so that triangle `k`'s corner 2 is vertex `k`
//! ([`IndexedStrips::last_corner_is_triangle`]: the renderer reads those
//! corners in order); a strip's base adds its first two corners too,
//! listed after the block's triangles' vertices. The record's control bit picks the shared edge from the previous
//! triangle's indices (`[c, b, v]` for `BC`, `[a, c, v]` for `CA`,
//! [`crate::strip::next_triangle`]), so the renderer does not have to find
//! the strip structure again by comparing points.
//!
//! [`StripVisitor`] reads blocks of a raw file through the block index
//! like [`crate::IndexedReader::block_into_unless`] and accepts exactly
//! the blocks that path decodes, with the same triangles
//! (`visit_equals_the_block_decoder`, property-tested): the record header
//! is parsed and range-checked by the same function, the checksum and the
//! triangle count against the index are checked before the payload is
//! used, and the decoder makes the fast paper decoder's checks (strip
//! lengths, escapes, the padding, the exact box against the stored one).
//! It reports no errors of its own: whatever it cannot prove valid (a bad
//! header, a checksum or I/O failure, an escape with non-zero `dy`, `dz`,
//! a block of more than 65,536 vertices, a payload the fast decoder would
//! hand to the checked one) is [`Visited::Fallback`], and the caller reads
//! the block through [`crate::IndexedReader`] again, which gives the
//! triangles or the precise typed error.
//!
//! The decoder is the portable fast decoder's loop (one 64-bit load per
//! record, the component width a compile-time constant) with one vertex
//! store and one index store per record instead of a triangle's three
//! points.

use std::io::{Read, Seek};

use crate::bits::PAD_BYTES;
use crate::block::{check_record_crc, BlockContext, RecordHeader, BLOCK_HEADER_BYTES, TAG_BLOCK};
use crate::fast_decode::{dispatch_width, finish_end, point, sext, strip_len, Fallback, WordBits};
use crate::fast_decode_paper::{kernel, Kernel};
use crate::header::{Header, Profile};
use crate::index::IndexedReader;
use crate::lattice::{LatticePoint, LatticeTriangle};
use crate::normal_cone::NormalCone;
use crate::trailer::{IndexEntry, Totals};

/// Most vertices an [`IndexedStrips`] block holds (indices are `u16`).
pub const MAX_STRIP_VERTICES: usize = 1 << 16;

/// A block as a vertex list and corner indices (see the module docs).
#[derive(Clone, Debug)]
pub struct IndexedStrips {
    /// The vertices as two columns, `x | y << 32` (as `u32`s) and `z`
    /// (one 64-bit and one 32-bit gather per corner for the renderer);
    /// only the first `n_points` are this block's (the rest is reused
    /// capacity).
    xy: Vec<u64>,
    z: Vec<i32>,
    n_points: usize,
    /// Per triangle: the indices of corners 0, 1, 2 into the vertex list,
    /// and a zero; only the first `n_triangles` are this block's (the
    /// rest is reused capacity, so a block is not zero-filled first).
    corners: Vec<[u16; 4]>,
    n_triangles: usize,
    /// Whether triangle `k`'s corner 2 is vertex `k` for every `k` (the
    /// decoder's layout).
    last_corner_is_triangle: bool,
    /// The block's stored (exact) box, `[min, max]` in lattice units.
    pub bbox_lsb: [[i32; 3]; 2],
    /// The block's stored normal cone.
    pub normal_cone: NormalCone,
}

impl Default for IndexedStrips {
    fn default() -> Self {
        IndexedStrips::new()
    }
}

impl IndexedStrips {
    /// An empty block.
    pub fn new() -> IndexedStrips {
        IndexedStrips {
            xy: Vec::new(),
            z: Vec::new(),
            n_points: 0,
            corners: Vec::new(),
            n_triangles: 0,
            last_corner_is_triangle: true,
            bbox_lsb: [[0; 3]; 2],
            normal_cone: NormalCone::ALL,
        }
    }

    /// The vertex list's `x | y << 32` column (`x`, `y` as `u32`).
    pub fn xy(&self) -> &[u64] {
        &self.xy[..self.n_points]
    }

    /// The vertex list's `z` column (as long as [`IndexedStrips::xy`]).
    pub fn z(&self) -> &[i32] {
        &self.z[..self.n_points]
    }

    /// Vertex `i` of the list.
    #[inline(always)]
    pub fn point(&self, i: usize) -> LatticePoint {
        let w = self.xy()[i];
        [w as u32 as i32, (w >> 32) as u32 as i32, self.z()[i]]
    }

    /// Per triangle, the indices of its corners 0, 1, 2 into
    /// the vertex list (every index is below its length), and a
    /// zero.
    pub fn corners(&self) -> &[[u16; 4]] {
        &self.corners[..self.n_triangles]
    }

    /// Whether corner 2 of every triangle `k` is vertex `k` (so the
    /// renderer reads those corners in order instead of gathering them):
    /// true for the decoder's blocks, whose vertex list holds each
    /// triangle's last corner at its triangle's position and every strip
    /// base's first two corners after those.
    pub fn last_corner_is_triangle(&self) -> bool {
        self.last_corner_is_triangle
    }

    /// Triangle `k` as lattice points.
    pub fn triangle(&self, k: usize) -> LatticeTriangle {
        let [a, b, c, _] = self.corners()[k];
        [a, b, c].map(|i| self.point(i as usize))
    }

    /// A block from its vertex list and corner indices (`[ia, ib, ic, 0]`
    /// per triangle), with the exact box of the points and the cone of
    /// every direction; `None` when an index is not below the number of
    /// points, a fourth entry is not zero, or there are more than
    /// [`MAX_STRIP_VERTICES`] points. For tests and tools: the decoder
    /// ([`StripVisitor`]) fills blocks itself.
    pub fn from_parts(points: Vec<LatticePoint>, corners: Vec<[u16; 4]>) -> Option<IndexedStrips> {
        let n = points.len();
        let ok = n <= MAX_STRIP_VERTICES
            && corners
                .iter()
                .all(|c| c[3] == 0 && c[..3].iter().all(|&i| (i as usize) < n));
        if !ok {
            return None;
        }
        let (mut lo, mut hi) = ([i32::MAX; 3], [i32::MIN; 3]);
        for p in &points {
            for k in 0..3 {
                lo[k] = lo[k].min(p[k]);
                hi[k] = hi[k].max(p[k]);
            }
        }
        let last_corner_is_triangle = corners.iter().enumerate().all(|(k, c)| c[2] as usize == k);
        Some(IndexedStrips {
            last_corner_is_triangle,
            n_points: n,
            n_triangles: corners.len(),
            xy: points.iter().map(|p| xy_of(p[0], p[1])).collect(),
            z: points.iter().map(|p| p[2]).collect(),
            corners,
            bbox_lsb: [lo, hi],
            normal_cone: NormalCone::ALL,
        })
    }

    /// Every triangle as lattice points, in order.
    pub fn triangles(&self) -> Vec<LatticeTriangle> {
        (0..self.n_triangles).map(|k| self.triangle(k)).collect()
    }

    fn clear(&mut self) {
        self.n_points = 0;
        self.n_triangles = 0;
        self.last_corner_is_triangle = true;
    }
}

/// What [`StripVisitor::block_unless`] did with a block.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Visited {
    /// Decoded into the [`IndexedStrips`].
    Decoded,
    /// Its verified stored bounds were skipped: not decoded; its triangle
    /// count (the [`IndexedStrips`] gets the box and cone, no triangles).
    Culled(u64),
    /// Not proved valid here: read it through [`IndexedReader`] instead.
    Fallback,
}

/// Reads paper-profile blocks of a raw file as [`IndexedStrips`] (see the
/// module docs), through the index of an open [`IndexedReader`].
pub struct StripVisitor<R: ReadAt> {
    r: R,
    header: Header,
    index: Vec<IndexEntry>,
    totals: Totals,
    /// The record being read: header, payload, zero padding.
    payload: Vec<u8>,
    /// A bound on a block record's bytes from the header's fields (no
    /// record of a valid file is longer), so that a damaged index cannot
    /// make a read allocate more.
    max_record_bytes: u64,
}

impl<R: ReadAt> StripVisitor<R> {
    /// A visitor reading through `r` (the same file as `ir`'s, e.g. opened
    /// once more; [`ReadAt`]: positional reads, one per block), with
    /// `ir`'s header and index; `None` unless the file's profile is
    /// `paper`.
    pub fn new<Q: Read + Seek>(ir: &IndexedReader<Q>, r: R) -> Option<StripVisitor<R>> {
        let h = ir.header();
        // Per triangle at most a strip header (at most 32 bits), a base
        // triangle and a record with an escape (format-spec §6).
        let per_triangle_bits = 32 + 9 * h.n_vertex as u64 + 1 + 3 * h.paper_offset_bits as u64;
        let max_record_bytes = BLOCK_HEADER_BYTES as u64
            + (h.max_block_triangles as u64 * per_triangle_bits).div_ceil(8)
            + 8;
        (h.profile == Profile::Paper).then(|| StripVisitor {
            r,
            header: h.clone(),
            index: ir.index().to_vec(),
            totals: ir.totals(),
            payload: Vec::new(),
            max_record_bytes,
        })
    }

    /// Reads block `i`; unless `skip` (given the verified stored box and
    /// normal cone) says it is not needed, decodes it into `out`. Accepts
    /// what [`IndexedReader::block_into_unless`] accepts, or says
    /// [`Visited::Fallback`].
    pub fn block_unless(
        &mut self,
        i: u32,
        out: &mut IndexedStrips,
        skip: impl FnOnce(&[[i32; 3]; 2], &NormalCone) -> bool,
    ) -> Visited {
        match self.try_block(i, out, skip) {
            Ok(v) => v,
            Err(Fallback) => Visited::Fallback,
        }
    }

    fn try_block(
        &mut self,
        i: u32,
        out: &mut IndexedStrips,
        skip: impl FnOnce(&[[i32; 3]; 2], &NormalCone) -> bool,
    ) -> Result<Visited, Fallback> {
        let e = *self.index.get(i as usize).ok_or(Fallback)?;
        let next = self.index.get(i as usize + 1);
        let want = next
            .map_or(self.totals.triangles, |n| n.first_triangle)
            .checked_sub(e.first_triangle)
            .ok_or(Fallback)?;
        let head = BLOCK_HEADER_BYTES;
        // The record in one positional read when the next block's offset
        // bounds it (its payload must then fill the gap exactly), else its
        // header and then its payload.
        let span = next.map(|n| n.offset.saturating_sub(e.offset));
        let buf = &mut self.payload;
        match span {
            Some(span) if (head as u64..=self.max_record_bytes).contains(&span) => {
                buf.resize(span as usize + PAD_BYTES, 0);
                let (rec, pad) = buf.split_at_mut(span as usize);
                self.r.read_exact_at(rec, e.offset).map_err(|_| Fallback)?;
                pad.fill(0);
            }
            Some(_) => return Err(Fallback),
            None => {
                buf.resize(head, 0);
                self.r
                    .read_exact_at(&mut buf[..head], e.offset)
                    .map_err(|_| Fallback)?;
            }
        }
        let rh: [u8; BLOCK_HEADER_BYTES] = buf[..head].try_into().map_err(|_| Fallback)?;
        if rh[0] != TAG_BLOCK {
            return Err(Fallback);
        }
        let parsed = RecordHeader::parse(&self.header, &rh, i, e.offset).map_err(|_| Fallback)?;
        let len = parsed.payload_bytes as usize;
        match span {
            Some(span) if span as usize == head + len => {}
            Some(_) => return Err(Fallback),
            None => {
                if len as u64 > self.max_record_bytes {
                    return Err(Fallback);
                }
                buf.resize(head + len + PAD_BYTES, 0);
                let (rec, pad) = buf[head..].split_at_mut(len);
                self.r
                    .read_exact_at(rec, e.offset + head as u64)
                    .map_err(|_| Fallback)?;
                pad.fill(0);
            }
        }
        let payload = &buf[head..];
        check_record_crc(&parsed, &rh, &payload[..len], i, e.offset).map_err(|_| Fallback)?;
        if parsed.triangle_count as u64 != want {
            return Err(Fallback);
        }
        out.bbox_lsb = parsed.bbox;
        out.normal_cone = NormalCone::from_stored(parsed.axis_q, parsed.cos_q);
        out.clear();
        if skip(&parsed.bbox, &out.normal_cone) {
            return Ok(Visited::Culled(want));
        }
        let ctx = BlockContext {
            triangle_count: parsed.triangle_count,
            bbox: parsed.bbox,
            widths: parsed.widths,
        };
        let h = &self.header;
        decode_paper(h.n_vertex, h.paper_offset_bits, &ctx, payload, len, out)?;
        Ok(Visited::Decoded)
    }
}

/// Positional reads of a packed file for [`StripVisitor`]: one call per
/// block record, no seek.
pub trait ReadAt {
    /// Fills `buf` with the bytes at `offset`, or fails (an error, or the
    /// end of the data first).
    fn read_exact_at(&mut self, buf: &mut [u8], offset: u64) -> std::io::Result<()>;
}

impl ReadAt for std::fs::File {
    fn read_exact_at(&mut self, buf: &mut [u8], offset: u64) -> std::io::Result<()> {
        #[cfg(unix)]
        {
            std::os::unix::fs::FileExt::read_exact_at(self, buf, offset)
        }
        #[cfg(not(unix))]
        {
            use std::io::{Read, Seek};
            self.seek(SeekFrom::Start(offset))?;
            self.read_exact(buf)
        }
    }
}

impl<T: AsRef<[u8]>> ReadAt for std::io::Cursor<T> {
    fn read_exact_at(&mut self, buf: &mut [u8], offset: u64) -> std::io::Result<()> {
        copy_at(self.get_ref().as_ref(), buf, offset)
    }
}

/// [`ReadAt::read_exact_at`] of bytes in memory: fills `buf` with
/// `data[offset..]`, or `UnexpectedEof` where that runs past the end (or
/// the offset overflows).
pub(crate) fn copy_at(data: &[u8], buf: &mut [u8], offset: u64) -> std::io::Result<()> {
    let at = usize::try_from(offset).unwrap_or(usize::MAX);
    let src = at
        .checked_add(buf.len())
        .and_then(|end| data.get(at..end))
        .ok_or(std::io::ErrorKind::UnexpectedEof)?;
    buf.copy_from_slice(src);
    Ok(())
}

/// Decodes a paper payload (`buf` padded, `len_bytes` payload bytes) into
/// `out`, or [`Fallback`] when the fast paper decoder would not accept it
/// (or it has more than [`MAX_STRIP_VERTICES`] vertices; then `out` is
/// left empty).
pub(crate) fn decode_paper(
    n_vertex: u32,
    offset_bits: u32,
    ctx: &BlockContext,
    buf: &[u8],
    len_bytes: usize,
    out: &mut IndexedStrips,
) -> Result<(), Fallback> {
    if !(2..=31).contains(&offset_bits) || !(1..=31).contains(&n_vertex) {
        return Err(Fallback);
    }
    let done = match kernel() {
        #[cfg(target_arch = "x86_64")]
        Kernel::Avx2 if offset_bits <= avx2::MAX_OFFSET_BITS => {
            // SAFETY: `kernel()` answers `Avx2` only where the CPU has
            // AVX2 and BMI2 (std caches the detection).
            unsafe { avx2::decode(n_vertex, offset_bits, ctx, buf, len_bytes, out) }
        }
        _ => decode_portable(n_vertex, offset_bits, ctx, buf, len_bytes, out),
    };
    if done.is_err() {
        out.clear();
    }
    done
}

/// [`decode_paper`] by the portable kernel (any target).
pub(crate) fn decode_portable(
    n_vertex: u32,
    offset_bits: u32,
    ctx: &BlockContext,
    buf: &[u8],
    len_bytes: usize,
    out: &mut IndexedStrips,
) -> Result<(), Fallback> {
    let r = WordBits::new(buf, len_bytes)?;
    dispatch_width!(offset_bits, decode_w, n_vertex, offset_bits, ctx, r, out)
}

/// Sizes `out` for a block of `total` triangles: room for `total` index
/// words and the most vertices it can have (three per triangle, at most
/// [`MAX_STRIP_VERTICES`]); only new entries are zero-filled (the kernels
/// write every entry of a block they accept).
fn make_room(out: &mut IndexedStrips, total: usize) {
    out.clear();
    if out.corners.len() < total {
        out.corners.resize(total, [0; 4]);
    }
    let most = (3 * total).min(MAX_STRIP_VERTICES);
    if out.xy.len() < most {
        out.xy.resize(most, 0);
        out.z.resize(most, 0);
    }
}

/// `x | y << 32` of a vertex (both as `u32`).
#[inline(always)]
fn xy_of(x: i32, y: i32) -> u64 {
    x as u32 as u64 | (y as u32 as u64) << 32
}

/// An index word as the `[ia, ib, ic, 0]` of [`IndexedStrips::corners`].
#[inline(always)]
fn corners_of(pi: u64) -> [u16; 4] {
    [pi as u16, (pi >> 16) as u16, (pi >> 32) as u16, 0]
}

#[cfg(target_arch = "x86_64")]
mod avx2 {
    //! The AVX2 kernel of [`super::decode_paper`] (x86-64 with AVX2 and
    //! BMI2, component widths 2..=10), after
    //! `fast_decode_paper_avx2`: a vertex is one 128-bit vector `[x, y, z,
    //! junk]`; a record's three offsets and its control bit are split out
    //! of one load by two per-lane shifts. Only corner 0 of the next
    //! triangle is needed to place its new vertex (`t0 = c` for `BC`, `t0
    //! = a` for `CA`: one blend), so unlike the triangle decoder no second
    //! corner is carried and an escape needs no separate loop. The same
    //! acceptance checks as the portable kernel: strip lengths, every
    //! load proved in bounds before the strip's records are read (as
    //! there), escapes with zero `dy`, `dz`, the padding, the exact box.

    use std::arch::x86_64::*;

    use super::{corners_of, make_room, IndexedStrips, MAX_STRIP_VERTICES};
    use crate::bits::PAD_BYTES;
    use crate::block::BlockContext;
    use crate::fast_decode::{mask, Fallback};

    /// Widest offset component the kernel decodes (a record of `1 + 3 w
    /// <= 31` bits fits one 32-bit lane).
    pub(super) const MAX_OFFSET_BITS: u32 = 10;

    /// The 64 payload bits from bit `pos` on (at least 57 valid).
    ///
    /// # Safety
    /// `pos / 8 + 8 <=` the length of the buffer `src` points into.
    #[inline(always)]
    unsafe fn load(src: *const u8, pos: u64) -> u64 {
        u64::from_le(src.add((pos >> 3) as usize).cast::<u64>().read_unaligned()) >> (pos & 7)
    }

    /// One absolute vertex of three `n`-bit coordinates at bit `pos`, as
    /// `[x, y, z, 0]` (unsigned, so in `0 ..= i32::MAX` for `n <= 31`).
    ///
    /// # Safety
    /// As [`load`], for `pos` and (when `3 n > 57`) `pos + 2 n`.
    #[inline(always)]
    unsafe fn absolute(src: *const u8, pos: u64, n: u32) -> __m128i {
        let m = mask(n);
        if 3 * n <= 57 {
            let w = load(src, pos);
            _mm_setr_epi32(
                (w & m) as i32,
                ((w >> n) & m) as i32,
                ((w >> (2 * n)) & m) as i32,
                0,
            )
        } else {
            let at = |k: u64| (load(src, pos + k * n as u64) & m) as i32;
            _mm_setr_epi32(at(0), at(1), at(2), 0)
        }
    }

    /// Decodes a paper payload (`buf`: `len_bytes` payload bytes and
    /// [`PAD_BYTES`] of padding) into `out`: [`decode_wo`] for the
    /// component width `wo`.
    ///
    /// # Safety
    /// The CPU must support AVX2 and BMI2.
    #[target_feature(enable = "avx2,bmi1,bmi2")]
    pub(super) unsafe fn decode(
        n: u32,
        wo: u32,
        ctx: &BlockContext,
        buf: &[u8],
        len_bytes: usize,
        out: &mut IndexedStrips,
    ) -> Result<(), Fallback> {
        match wo {
            2 => decode_wo::<2>(n, ctx, buf, len_bytes, out),
            3 => decode_wo::<3>(n, ctx, buf, len_bytes, out),
            4 => decode_wo::<4>(n, ctx, buf, len_bytes, out),
            5 => decode_wo::<5>(n, ctx, buf, len_bytes, out),
            6 => decode_wo::<6>(n, ctx, buf, len_bytes, out),
            7 => decode_wo::<7>(n, ctx, buf, len_bytes, out),
            8 => decode_wo::<8>(n, ctx, buf, len_bytes, out),
            9 => decode_wo::<9>(n, ctx, buf, len_bytes, out),
            10 => decode_wo::<10>(n, ctx, buf, len_bytes, out),
            _ => Err(Fallback),
        }
    }

    /// Records a chunk of the record loop reads without moving its bit
    /// position: `CHUNK` records of `1 + 3 w` bits span exactly `1 + 3 w`
    /// bytes, so record `j`'s byte and shift from the chunk's first bit
    /// are constants.
    const CHUNK: usize = 8;

    /// [`decode`] with the component width `WO` (2..=10) a constant. Per
    /// strip, while at least [`CHUNK`] records are left, the next
    /// `CHUNK` are read as if none were an escape (one load at a constant
    /// byte offset and one shift each); at the first escape the chunk
    /// stops there and that record takes the general step. The index
    /// word is `pk ^ ((pi ^ pk) & keep)` with `pk = [k - 1, k - 1, k, 0]`
    /// (one add a record) and `keep` the kept field of the previous word
    /// (`ib` for `BC`, `ia` for `CA`), stored as one 8-byte word.
    ///
    /// # Safety
    /// The CPU must support AVX2 and BMI2.
    #[target_feature(enable = "avx2,bmi1,bmi2")]
    unsafe fn decode_wo<const WO: u32>(
        n: u32,
        ctx: &BlockContext,
        buf: &[u8],
        len_bytes: usize,
        out: &mut IndexedStrips,
    ) -> Result<(), Fallback> {
        if !(2..=MAX_OFFSET_BITS).contains(&WO)
            || !(1..=31).contains(&n)
            || ctx.widths.strip > 16
            || buf.len() < len_bytes + PAD_BYTES
        {
            return Err(Fallback);
        }
        let total = ctx.triangle_count as usize;
        make_room(out, total);
        let (xy, zs, corners) = (&mut out.xy[..], &mut out.z[..], &mut out.corners[..]);
        let src = buf.as_ptr();
        let len_bits = len_bytes as u64 * 8;
        let rec = 1 + 3 * WO as u64;
        let abs_bits = 3 * n as u64;
        let w_strip = ctx.widths.strip;
        let head_bits = w_strip as u64 + 3 * abs_bits;
        // [dx, dy, dz, -e] = sra(sll(record, SHL), SRA), lane by lane.
        let shl = _mm_setr_epi32(
            (31 - WO) as i32,
            (31 - 2 * WO) as i32,
            (31 - 3 * WO) as i32,
            31,
        );
        let sra = _mm_setr_epi32((32 - WO) as i32, (32 - WO) as i32, (32 - WO) as i32, 31);
        let dx_field = mask(WO) << 1;
        let dx_escape = 1u64 << WO;
        let dyz_fields = mask(2 * WO) << (1 + WO);
        // `pk` of triangle `k + 1` from that of triangle `k`.
        const PK_STEP: u64 = 1 | 1 << 16 | 1 << 32;
        let mut lo = _mm_set1_epi32(i32::MAX);
        let mut hi = _mm_set1_epi32(i32::MIN);
        // Lanes 0 and 1 of a vertex as one 64-bit word (`x | y << 32`),
        // lane 2 as `z`.
        let split = |v: __m128i| (_mm_cvtsi128_si64(v) as u64, _mm_extract_epi32::<2>(v));
        let xy_p = xy.as_mut_ptr();
        let z_p = zs.as_mut_ptr();
        let corners_p = corners.as_mut_ptr().cast::<u64>();
        // Triangle `k`'s last corner is vertex `k`; strip bases' first two
        // corners follow the `total` of those, from `sb` on.
        let (mut pos, mut done, mut sb) = (0u64, 0usize, total);
        while done < total {
            if pos + head_bits > len_bits {
                return Err(Fallback);
            }
            // SAFETY (the loads of the header and base): `pos + head_bits
            // <= len_bits`, so every 8 bytes read end at most at
            // `len_bytes + PAD_BYTES <= buf.len()`.
            let len = (load(src, pos) & mask(w_strip)) as usize + 1;
            pos += w_strip as u64;
            if len > total - done || sb + 2 > MAX_STRIP_VERTICES.min(xy.len()) {
                return Err(Fallback);
            }
            let a = absolute(src, pos, n);
            let b = absolute(src, pos + abs_bits, n);
            let c = absolute(src, pos + 2 * abs_bits, n);
            pos += 3 * abs_bits;
            lo = _mm_min_epi32(lo, _mm_min_epi32(a, _mm_min_epi32(b, c)));
            hi = _mm_max_epi32(hi, _mm_max_epi32(a, _mm_max_epi32(b, c)));
            // `done < total < sb + 2 <= xy.len()`, checked above.
            (xy[sb], zs[sb]) = split(a);
            (xy[sb + 1], zs[sb + 1]) = split(b);
            (xy[done], zs[done]) = split(c);
            let mut pi = sb as u64 | ((sb as u64 + 1) << 16) | ((done as u64) << 32);
            corners[done] = corners_of(pi);
            sb += 2;
            // The bit after the strip's last record, without escapes.
            let mut records_end = pos + (len as u64 - 1) * rec;
            if records_end > len_bits {
                return Err(Fallback);
            }
            // The previous triangle's corner 0 and its last corner less
            // that (wrapping, as the sums are): the next corner 0 is `t0 +
            // d` for BC, `t0` for CA, so one add a record carries it.
            let mut t0 = a;
            let mut d = _mm_sub_epi32(c, a);
            // `[k - 1, k - 1, k, 0]` of the next triangle `k`.
            let mut pk = (done as u64) * (1 | 1 << 16) + ((done as u64 + 1) << 32);
            let end = done + len;
            // One record that is not an escape, word `w`, for triangle
            // `k`: its vertex and index word.
            macro_rules! plain {
                ($w:expr, $k:expr) => {{
                    let w: u64 = $w;
                    let k: usize = $k;
                    let f = _mm_srav_epi32(_mm_sllv_epi32(_mm_set1_epi32(w as i32), shl), sra);
                    let e = _mm_shuffle_epi32::<0xFF>(f);
                    // Corner 0 of the new triangle: `c = t0 + d` for BC,
                    // `t0` (the last corner 0) for CA.
                    t0 = _mm_add_epi32(t0, _mm_andnot_si128(e, d));
                    d = f;
                    let c = _mm_add_epi32(t0, f);
                    lo = _mm_min_epi32(lo, c);
                    hi = _mm_max_epi32(hi, c);
                    let (cxy, cz) = split(c);
                    let keep = 0xFFFF_0000u64 >> ((w << 4) & 16);
                    pi = pk ^ ((pi ^ pk) & keep);
                    pk += PK_STEP;
                    // SAFETY: `done < k < end <= total`, and `total` is at
                    // most the length of `corners` (`make_room`) and below
                    // that of `xy` and `zs` (`total < sb <= xy.len()`,
                    // checked above; `zs` is as long as `xy`).
                    xy_p.add(k).write(cxy);
                    z_p.add(k).write(cz);
                    corners_p.add(k).write_unaligned(pi.to_le());
                }};
            }
            let mut k = done + 1;
            while k < end {
                if end - k >= CHUNK {
                    // SAFETY: the `CHUNK` records from `pos` on end at
                    // most at `records_end <= len_bits`; record `j`'s load
                    // starts at or before its byte, so it ends within the
                    // padding, and its shift `pos % 8 + j rec % 8 <= 14`
                    // leaves at least 50 bits, more than the record's 31.
                    let p8 = src.add((pos >> 3) as usize);
                    let s0 = pos & 7;
                    let mut j = 0usize;
                    while j < CHUNK {
                        let at = j * rec as usize;
                        let w = u64::from_le(p8.add(at >> 3).cast::<u64>().read_unaligned())
                            >> (s0 + (at & 7) as u64);
                        if w & dx_field == dx_escape {
                            break;
                        }
                        plain!(w, k + j);
                        j += 1;
                    }
                    k += j;
                    pos += j as u64 * rec;
                    if j == CHUNK {
                        continue;
                    }
                }
                // SAFETY: `pos < records_end <= len_bits` (`records_end`
                // grows by the absolute vertex of each escape, checked).
                let w = load(src, pos);
                pos += rec;
                if w & dx_field == dx_escape {
                    if w & dyz_fields != 0 {
                        return Err(Fallback);
                    }
                    records_end += abs_bits;
                    if records_end > len_bits {
                        return Err(Fallback);
                    }
                    let e = _mm_shuffle_epi32::<0xFF>(_mm_srav_epi32(
                        _mm_sllv_epi32(_mm_set1_epi32(w as i32), shl),
                        sra,
                    ));
                    t0 = _mm_add_epi32(t0, _mm_andnot_si128(e, d));
                    // SAFETY: `pos + abs_bits <= records_end <= len_bits`.
                    let c = absolute(src, pos, n);
                    d = _mm_sub_epi32(c, t0);
                    pos += abs_bits;
                    lo = _mm_min_epi32(lo, c);
                    hi = _mm_max_epi32(hi, c);
                    let (cxy, cz) = split(c);
                    let keep = 0xFFFF_0000u64 >> ((w << 4) & 16);
                    pi = pk ^ ((pi ^ pk) & keep);
                    pk += PK_STEP;
                    // SAFETY: as in `plain!`.
                    xy_p.add(k).write(cxy);
                    z_p.add(k).write(cz);
                    corners_p.add(k).write_unaligned(pi.to_le());
                } else {
                    plain!(w, k);
                }
                k += 1;
            }
            done += len;
        }
        // Padding: fewer than 8 bits left, all zero.
        let rest = len_bits.checked_sub(pos).ok_or(Fallback)?;
        // SAFETY: `pos <= len_bits`, so the load ends within the padding.
        if rest >= 8 || load(src, pos) & mask(rest as u32) != 0 {
            return Err(Fallback);
        }
        let mut bb = [[0i32; 4]; 2];
        // SAFETY: two 16-byte stores into `[i32; 4]`s.
        _mm_storeu_si128(bb[0].as_mut_ptr().cast(), lo);
        _mm_storeu_si128(bb[1].as_mut_ptr().cast(), hi);
        if [bb[0][0], bb[0][1], bb[0][2]] != ctx.bbox[0]
            || [bb[1][0], bb[1][1], bb[1][2]] != ctx.bbox[1]
        {
            return Err(Fallback);
        }
        out.n_points = sb;
        out.n_triangles = total;
        out.last_corner_is_triangle = true;
        Ok(())
    }
}

/// [`decode_paper`] with the component width `WO` known at compile time
/// (0: use `wo_run`).
#[inline(never)]
fn decode_w<const WO: u32>(
    n_vertex: u32,
    wo_run: u32,
    ctx: &BlockContext,
    mut r: WordBits,
    out: &mut IndexedStrips,
) -> Result<(), Fallback> {
    let wo = if WO == 0 { wo_run } else { WO };
    let total = ctx.triangle_count as usize;
    make_room(out, total);
    let (xy, zs, corners) = (&mut out.xy[..], &mut out.z[..], &mut out.corners[..]);
    let rec = 1 + 3 * wo;
    let sentinel = -(1i64 << (wo - 1));
    let abs = |r: &mut WordBits| -> LatticePoint {
        point([
            r.get(n_vertex) as i64,
            r.get(n_vertex) as i64,
            r.get(n_vertex) as i64,
        ])
    };
    let (mut lo, mut hi) = ([i32::MAX; 3], [i32::MIN; 3]);
    let mut add = |p: LatticePoint| {
        for k in 0..3 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    };
    // Triangle `k`'s last corner is vertex `k`; strip bases' first two
    // corners follow the `total` of those, from `sb` on.
    let (mut done, mut sb) = (0usize, total);
    while done < total {
        let len = strip_len(&mut r, ctx, total - done)?;
        // The strip's base adds two vertices after the `total`.
        if sb + 2 > MAX_STRIP_VERTICES.min(xy.len()) {
            return Err(Fallback);
        }
        let base = [abs(&mut r), abs(&mut r), abs(&mut r)];
        for (&j, p) in [sb, sb + 1, done].iter().zip(&base) {
            add(*p);
            (xy[j], zs[j]) = (xy_of(p[0], p[1]), p[2]);
        }
        let mut pi = [sb as u16, sb as u16 + 1, done as u16];
        sb += 2;
        corners[done] = [pi[0], pi[1], pi[2], 0];
        // Corner 0 of the next triangle is `c` (edge BC) or `a` (CA), so
        // only the current triangle's points are needed.
        let mut cur = base;
        for (slot, nv) in corners[done + 1..done + len].iter_mut().zip(done + 1..) {
            let (edge, d) = if rec <= crate::fast_decode::PEEK_BITS {
                let w = r.peek();
                r.skip(rec);
                (
                    w & 1,
                    [
                        sext(w >> 1, wo),
                        sext(w >> (1 + wo), wo),
                        sext(w >> (1 + 2 * wo), wo),
                    ],
                )
            } else {
                let e = r.get(1);
                (e, [0; 3].map(|_: i64| sext(r.get(wo), wo)))
            };
            let [a, b, c] = cur;
            let (t0, t1, i0, i1) = if edge == 0 {
                (c, b, pi[2], pi[1])
            } else {
                (a, c, pi[0], pi[2])
            };
            let v = if d[0] == sentinel {
                if d[1] != 0 || d[2] != 0 {
                    return Err(Fallback);
                }
                abs(&mut r)
            } else {
                point([0, 1, 2].map(|k| t0[k] as i64 + d[k]))
            };
            add(v);
            (xy[nv], zs[nv]) = (xy_of(v[0], v[1]), v[2]);
            pi = [i0, i1, nv as u16];
            *slot = [pi[0], pi[1], pi[2], 0];
            cur = [t0, t1, v];
        }
        done += len;
    }
    finish_end(&r)?;
    if [lo, hi] != ctx.bbox {
        return Err(Fallback);
    }
    out.n_points = sb;
    out.n_triangles = total;
    out.last_corner_is_triangle = true;
    Ok(())
}

#[cfg(test)]
mod tests {
    use proptest::prelude::*;

    use super::{decode_paper, decode_portable, IndexedStrips, StripVisitor, Visited};
    use crate::fast_decode_paper::Kernel;

    use crate::bits::padded;
    use crate::block::{damaged_block, decode_both, Damaged, BLOCK_HEADER_BYTES};
    use crate::fast_decode_paper::tests::kernels;
    use crate::header::Profile;

    use crate::fast_decode_paper::tests::{header, strips, Spec};

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(2000))]
        /// The indexed decoder accepts exactly the payloads the checked
        /// decoder accepts, and its vertex list and indices give the same
        /// triangles, for component widths 2..=12, coordinate widths
        /// 1..=31, on encoded blocks and on the same blocks with bits
        /// flipped, a byte appended or the payload cut short.
        #[test]
        fn indexed_decoder_agrees_with_the_checked_decoder(
            n_vertex in 1u32..=31,
            offset_bits in 2u32..=12,
            spread in 1i32..600,
            spec in proptest::collection::vec(
                (any::<u32>(), proptest::collection::vec(
                    (any::<bool>(), [-600i32..600, -600i32..600, -600i32..600]), 0..200)),
                1..6),
            flips in proptest::collection::vec(any::<u32>(), 0..4),
            extra in proptest::option::weighted(0.2, prop_oneof![Just(0u8), any::<u8>()]),
            cut in proptest::option::weighted(0.2, 1usize..4),
        ) {
            let h = header(n_vertex, offset_bits);
            let spec: Spec = spec
                .into_iter()
                .map(|(s, st)| (s, st.into_iter().map(|(e, d)| (e, d.map(|c| c % spread))).collect()))
                .collect();
            let s = strips(&spec, n_vertex);
            // Bits flipped in the header or payload, a trailing byte (zero or
            // not) after the padding, a payload cut short: each must be refused.
            let (rec, ctx) = match damaged_block(&h, &s, &flips, 24, extra, cut) {
                Damaged::HeaderRefused => return Ok(()),
                Damaged::LengthChanged => return Err(TestCaseError::reject("payload length changed")),
                Damaged::Block(rec, ctx) => (rec, ctx),
            };
            let payload = &rec[BLOCK_HEADER_BYTES..];
            let (checked, _) = decode_both(&h, &ctx, payload);
            let buf = padded(payload.to_vec());
            // A reused output of another block.
            let mut out = IndexedStrips::new();
            out.xy = vec![7; spec[0].0 as usize % 300];
            out.z = vec![7; spec[0].0 as usize % 300];
            out.corners = vec![[1; 4]; spec[0].0 as usize % 200];
            let want = checked.map(|(t, _)| t);
            for k in kernels() {
                #[cfg(target_arch = "x86_64")]
                if k == Kernel::Avx2 && offset_bits > super::avx2::MAX_OFFSET_BITS {
                    continue;
                }
                let done = match k {
                    #[cfg(target_arch = "x86_64")]
                    Kernel::Avx2 => unsafe {
                        // SAFETY: `kernels()` lists it only where the CPU
                        // has AVX2 and BMI2.
                        super::avx2::decode(n_vertex, offset_bits, &ctx, &buf, payload.len(), &mut out)
                    },
                    Kernel::Portable => {
                        decode_portable(n_vertex, offset_bits, &ctx, &buf, payload.len(), &mut out)
                    }
                };
                let got = done.ok().map(|()| out.triangles());
                prop_assert_eq!(&want, &got, "kernel {:?}", k);
                // Every index points into the vertex list.
                let n = out.xy().len();
                prop_assert_eq!(n, out.z().len());
                prop_assert!(got.is_none() || out.corners().iter().all(|c| c[..3].iter().all(|&i| (i as usize) < n) && c[3] == 0));
                // The layout the renderer reads in order: triangle `k`'s
                // corner 2 is vertex `k`.
                prop_assert!(got.is_none() || (out.last_corner_is_triangle()
                    && out.corners().iter().enumerate().all(|(k, c)| c[2] as usize == k)));
            }
            // The dispatching entry point.
            let got = decode_paper(n_vertex, offset_bits, &ctx, &buf, payload.len(), &mut out)
                .ok()
                .map(|()| out.triangles());
            prop_assert_eq!(&want, &got);
        }
    }

    /// On a packed file, the visitor gives every block's triangles as the
    /// indexed reader decodes them, culls what `skip` rejects, and falls
    /// back (never accepts) for a damaged block.
    #[test]
    fn visit_equals_the_block_decoder() {
        use crate::pack::{pack_mesh, PackOptions};
        use std::io::Cursor;
        // A grid with a spike: some offsets take the escape.
        let mut mesh = uts_mesh::procedural::grid(40, 30, 0.01);
        mesh.positions[500].z = 3.0;
        let opts = PackOptions::new(0.0142)
            .with_profile(Profile::Paper)
            .with_block_triangles(300);
        let (bytes, _, _) = pack_mesh(&mesh, &opts, Vec::new()).expect("packs");
        let ir = crate::IndexedReader::open(Cursor::new(bytes.clone())).expect("opens");
        let mut ir = ir;
        let mut v = StripVisitor::new(&ir, Cursor::new(bytes.clone())).expect("paper");
        let blocks = ir.index().len() as u32;
        assert!(blocks > 1);
        let mut out = IndexedStrips::new();
        for i in 0..blocks {
            let b = ir.block(i).expect("decodes");
            assert_eq!(v.block_unless(i, &mut out, |_, _| false), Visited::Decoded);
            assert_eq!(out.triangles(), b.triangles);
            assert_eq!(out.bbox_lsb, b.bbox_lsb);
            assert_eq!(out.normal_cone, b.normal_cone);
            assert_eq!(
                v.block_unless(i, &mut out, |_, _| true),
                Visited::Culled(b.triangles.len() as u64)
            );
            assert!(out.corners().is_empty());
        }
        // A flipped payload byte: the checksum fails, so the visitor falls
        // back (and the indexed reader reports the error).
        let at = ir.index()[1].offset as usize + BLOCK_HEADER_BYTES + 3;
        let mut bad = bytes;
        bad[at] ^= 0x10;
        let mut v = StripVisitor::new(&ir, Cursor::new(bad.clone())).expect("paper");
        assert_eq!(v.block_unless(1, &mut out, |_, _| false), Visited::Fallback);
        assert_eq!(v.block_unless(1, &mut out, |_, _| true), Visited::Fallback);
        let mut bad_ir = crate::IndexedReader::open(Cursor::new(bad)).expect("opens");
        assert!(bad_ir.block(1).is_err());
        assert!(ir.block(1).is_ok());
    }
}
