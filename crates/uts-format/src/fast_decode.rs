//! The fast payload decoders of both profiles (format-spec §6, §7): the
//! same bitstream as [`crate::profile_paper::decode`] and
//! [`crate::profile_compact::decode`], decoded word-at-a-time with the
//! per-vertex "inside the block box" checks replaced by one comparison of
//! the decoded vertices' exact box with the stored box at the end. The
//! paper decoder's kernels live in [`crate::fast_decode_paper`], the
//! compact decoder's in [`crate::fast_decode_compact`]; this file keeps the
//! helpers they share.
//!
//! Why this is the same acceptance rule: the checked decoders reject a block
//! when a vertex lies outside the stored box or when the exact box of the
//! decoded vertices differs from it; both together say "the exact box of the
//! decoded vertices equals the stored box", which is what is checked here
//! once per block after the decode loop ([`finish`]). Coordinates are
//! computed in `i64` (no overflow: inputs are `i32`, residuals at most 31
//! bits) and stored as `-1` when they do not fit `0..=i32::MAX` ([`coord`]),
//! so no value wraps into the box; the kernels that compute in `i32` say
//! why the first vertex outside the box cannot wrap into it.
//!
//! On any failure the fast decoder returns [`Fallback`] and the caller
//! decodes the block again with the checked decoder, which reports the
//! precise typed error (field, bit). The fast decoder therefore never has to
//! say *why* a block is wrong, only *that* it is not provably right; the
//! property test `fast_and_checked_decoders_agree` checks that it accepts
//! exactly what the checked decoder accepts, with identical triangles.
//!
//! Bit reading: [`WordBits::peek`] is one unaligned little-endian 64-bit
//! load at the current byte, shifted by the bit offset, so it yields at
//! least 57 valid payload bits; a whole record (paper: `1 + 3 w` bits,
//! compact: up to `2 + 3 w_resid` bits) is extracted from one word when it
//! fits. Component widths 2..=16 are compile-time constants
//! (`dispatch_width!`), so field extraction is constant shifts. The load
//! is a bounds-checked slice read (the buffer carries
//! [`crate::bits::PAD_BYTES`] of zero padding; past its end a load reads
//! 0), so a payload that runs out is decoded to garbage of bounded size
//! (the loops are bounded by `triangle_count`) and rejected by the final
//! position check. The load index is not clamped to the payload end: the
//! clamp lengthened the dependency chain from one record's position to the
//! next.

use crate::bits::PAD_BYTES;
use crate::block::BlockContext;
use crate::lattice::{LatticePoint, LatticeTriangle};
#[cfg(doc)]
use crate::strip::{next_triangle, opposite};

/// The fast path could not prove the block valid; decode it checked.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Fallback;

/// Word-at-a-time LSB-first bit reader over a padded payload.
pub(crate) struct WordBits<'a> {
    buf: &'a [u8],
    pos: u64,
    len_bytes: usize,
}

/// Most bits a single [`WordBits::peek`] is guaranteed to hold.
pub(crate) const PEEK_BITS: u32 = 57;

#[inline(always)]
pub(crate) fn mask(width: u32) -> u64 {
    (1u64 << width) - 1
}

#[inline(always)]
pub(crate) fn sext(v: u64, width: u32) -> i64 {
    let s = 64 - width;
    ((v << s) as i64) >> s
}

impl<'a> WordBits<'a> {
    pub(crate) fn new(buf: &'a [u8], len_bytes: usize) -> Result<WordBits<'a>, Fallback> {
        if buf.len() < len_bytes + PAD_BYTES {
            return Err(Fallback);
        }
        Ok(WordBits {
            buf,
            pos: 0,
            len_bytes,
        })
    }

    /// The next 64 bits from the current position (at least 57 valid).
    #[inline(always)]
    pub(crate) fn peek(&self) -> u64 {
        self.peek_at(self.pos)
    }

    /// The 64 bits from bit `pos` on (at least 57 valid; 0 past the buffer).
    #[inline(always)]
    pub(crate) fn peek_at(&self, pos: u64) -> u64 {
        let byte = (pos >> 3) as usize;
        let w = match self.buf.get(byte..byte + 8) {
            Some(s) => u64::from_le_bytes([s[0], s[1], s[2], s[3], s[4], s[5], s[6], s[7]]),
            None => 0,
        };
        w >> (pos & 7)
    }

    /// The current bit position.
    #[inline(always)]
    pub(crate) fn position(&self) -> u64 {
        self.pos
    }

    /// Moves to bit `pos`.
    #[cfg(target_arch = "x86_64")]
    #[inline(always)]
    pub(crate) fn seek(&mut self, pos: u64) {
        self.pos = pos;
    }

    /// Bits of the payload (its padding excluded).
    #[cfg(target_arch = "x86_64")]
    #[inline(always)]
    pub(crate) fn len_bits(&self) -> u64 {
        self.len_bytes as u64 * 8
    }

    /// The buffer: the payload and at least [`PAD_BYTES`] more.
    #[cfg(target_arch = "x86_64")]
    #[inline(always)]
    pub(crate) fn buf(&self) -> &'a [u8] {
        self.buf
    }

    #[inline(always)]
    pub(crate) fn skip(&mut self, bits: u32) {
        self.pos += bits as u64;
    }

    /// A field of `width <= 32` bits.
    #[inline(always)]
    pub(crate) fn get(&mut self, width: u32) -> u64 {
        let v = self.peek() & mask(width);
        self.skip(width);
        v
    }
}

/// The triangle after `cur` across the edge of control bit `e` with new
/// vertex `v`, and its vertex opposite the shared edge, without a branch
/// on the (data-dependent) control bit: `[c, b, v]` and `a` for `BC`,
/// `[a, c, v]` and `b` for `CA` ([`next_triangle`], [`opposite`]).
#[inline(always)]
pub(crate) fn shared_edge(
    cur: &LatticeTriangle,
    e: u64,
) -> (LatticePoint, LatticePoint, LatticePoint) {
    let m = (e as i32 & 1).wrapping_neg();
    let [a, b, c] = *cur;
    let sel = |x: LatticePoint, y: LatticePoint| [0, 1, 2].map(|k| x[k] ^ ((x[k] ^ y[k]) & m));
    (sel(c, a), sel(b, c), sel(a, b))
}

/// A coordinate computed in `i64` as an `i32`: exact inside `0 ..= i32::MAX`
/// (every valid coordinate), `-1` (outside every block box) otherwise, so
/// an out-of-range value can never wrap into the box.
#[inline(always)]
fn coord(v: i64) -> i32 {
    if v as u64 > i32::MAX as u64 {
        -1
    } else {
        v as i32
    }
}

#[inline(always)]
pub(crate) fn point(v: [i64; 3]) -> LatticePoint {
    [coord(v[0]), coord(v[1]), coord(v[2])]
}

/// Running exact box of a set of vertices.
pub(crate) struct BoxAcc {
    lo: [i32; 3],
    hi: [i32; 3],
}

impl BoxAcc {
    pub(crate) fn new() -> BoxAcc {
        BoxAcc {
            lo: [i32::MAX; 3],
            hi: [i32::MIN; 3],
        }
    }

    #[inline(always)]
    pub(crate) fn add(&mut self, p: LatticePoint) -> LatticePoint {
        for k in 0..3 {
            self.lo[k] = self.lo[k].min(p[k]);
            self.hi[k] = self.hi[k].max(p[k]);
        }
        p
    }

    fn get(&self) -> [[i32; 3]; 2] {
        [self.lo, self.hi]
    }
}

/// The exact box `[min, max]` of every vertex of `tris` (empty: `[MAX, MIN]`).
pub(crate) fn exact_box(tris: &[LatticeTriangle]) -> [[i32; 3]; 2] {
    exact_box_points(tris.as_flattened())
}

/// The exact box `[min, max]` of `points` (empty: `[MAX, MIN]`), in a form
/// the compiler vectorises: the coordinates as one flat `i32` slice, four
/// points (twelve coordinates, three per axis phase) per step. Inlined, so
/// that a kernel compiled for AVX2 vectorises it with AVX2.
#[inline(always)]
pub(crate) fn exact_box_points(points: &[LatticePoint]) -> [[i32; 3]; 2] {
    let flat: &[i32] = points.as_flattened();
    let mut lo = [i32::MAX; 12];
    let mut hi = [i32::MIN; 12];
    let mut chunks = flat.chunks_exact(12);
    for c in &mut chunks {
        for j in 0..12 {
            lo[j] = lo[j].min(c[j]);
            hi[j] = hi[j].max(c[j]);
        }
    }
    for (j, &c) in chunks.remainder().iter().enumerate() {
        lo[j] = lo[j].min(c);
        hi[j] = hi[j].max(c);
    }
    let mut bb = [[i32::MAX; 3], [i32::MIN; 3]];
    for j in 0..12 {
        bb[0][j % 3] = bb[0][j % 3].min(lo[j]);
        bb[1][j % 3] = bb[1][j % 3].max(hi[j]);
    }
    bb
}

/// Checks the end of the payload: fewer than 8 bits left, all zero;
/// returns the payload bits used.
pub(crate) fn finish_end(r: &WordBits) -> Result<u64, Fallback> {
    let len_bits = r.len_bytes as u64 * 8;
    if r.pos > len_bits {
        return Err(Fallback);
    }
    let rest = len_bits - r.pos;
    if rest >= 8 || r.peek() & mask(rest as u32) != 0 {
        return Err(Fallback);
    }
    Ok(r.pos)
}

/// [`finish_end`], then the exact box of the decoded triangles (`bases`:
/// the box of corners 0 and 1 of every strip's base triangle; every other
/// vertex is corner 2 of some triangle); returns the payload bits used.
pub(crate) fn finish(
    r: &WordBits,
    out: &[LatticeTriangle],
    mut bases: BoxAcc,
    ctx: &BlockContext,
) -> Result<u64, Fallback> {
    let bits = finish_end(r)?;
    for t in out {
        bases.add(t[2]);
    }
    if bases.get() != ctx.bbox {
        return Err(Fallback);
    }
    Ok(bits)
}

/// Reads `len - 1` of a strip header and checks it against what is left.
#[inline(always)]
pub(crate) fn strip_len(
    r: &mut WordBits,
    ctx: &BlockContext,
    left: usize,
) -> Result<usize, Fallback> {
    let len = r.get(ctx.widths.strip) as usize + 1;
    if len > left {
        return Err(Fallback);
    }
    Ok(len)
}

/// Calls `$f::<W>` with the const width `W = $w` for the common widths
/// 2..=16 (constant shifts and masks), `$f::<0>` (run-time width) otherwise.
macro_rules! dispatch_width {
    ($w:expr, $f:ident, $($arg:expr),*) => {
        match $w {
            2 => $f::<2>($($arg),*),
            3 => $f::<3>($($arg),*),
            4 => $f::<4>($($arg),*),
            5 => $f::<5>($($arg),*),
            6 => $f::<6>($($arg),*),
            7 => $f::<7>($($arg),*),
            8 => $f::<8>($($arg),*),
            9 => $f::<9>($($arg),*),
            10 => $f::<10>($($arg),*),
            11 => $f::<11>($($arg),*),
            12 => $f::<12>($($arg),*),
            13 => $f::<13>($($arg),*),
            14 => $f::<14>($($arg),*),
            15 => $f::<15>($($arg),*),
            16 => $f::<16>($($arg),*),
            _ => $f::<0>($($arg),*),
        }
    };
}
pub(crate) use dispatch_width;

pub(crate) use crate::fast_decode_paper::paper;

pub(crate) use crate::fast_decode_compact::compact;

#[cfg(test)]
mod tests {
    use proptest::prelude::*;

    use crate::block::{
        decode_both, encode_block, flip_record_bits, BlockContext, RecordHeader, BLOCK_HEADER_BYTES,
    };
    use crate::header::{test_header, Header, Profile, Transport};
    use crate::strip::{LatticeStrip, StripEdge, StripStep};

    fn header(profile: Profile, n_vertex: u32, offset_bits: u32) -> Header {
        let offset_bits = match profile {
            Profile::Paper => offset_bits,
            Profile::Compact | Profile::Compact2 => 0,
        };
        let version = crate::header::version_of(profile, Transport::Raw);
        test_header(profile, version, n_vertex, offset_bits, 1024)
    }

    /// Strips of a random walk on a small lattice region (so vertices
    /// repeat, exercising reuse) with occasional long jumps (escapes).
    /// Per strip: a seed of the base triangle, and (control, offset) steps.
    type Spec = Vec<(u32, Vec<(bool, [i32; 3])>)>;

    fn strips(spec: &Spec, span: i32) -> Vec<LatticeStrip> {
        let clamp = |v: i32| v.rem_euclid(span);
        spec.iter()
            .map(|(seed, steps)| {
                let s = *seed as i32;
                let a = [clamp(s), clamp(s / 7), clamp(s / 49)];
                let b = [clamp(a[0] + 1), a[1], a[2]];
                let c = [a[0], clamp(a[1] + 1), clamp(a[2] + 1)];
                let mut cur = [a, b, c];
                let steps = steps
                    .iter()
                    .map(|&(e, d)| {
                        let edge = if e { StripEdge::CA } else { StripEdge::BC };
                        let t0 = cur[0];
                        let vertex = [0, 1, 2].map(|k| clamp(t0[k] + d[k]));
                        cur = crate::strip::next_triangle(&cur, edge, vertex);
                        StripStep { edge, vertex }
                    })
                    .collect();
                LatticeStrip {
                    base: [a, b, c],
                    steps,
                }
            })
            .collect()
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(3000))]
        /// The fast decoder accepts exactly the payloads the checked
        /// decoder accepts, with the same triangles and statistics, on
        /// encoded blocks and on the same blocks with bits flipped
        /// anywhere in the record header's box/widths or the payload.
        #[test]
        fn fast_and_checked_decoders_agree(
            compact in any::<bool>(),
            span_log in 2u32..12,
            spec in proptest::collection::vec(
                (any::<u32>(), proptest::collection::vec(
                    (any::<bool>(), [-40i32..40, -40i32..40, -40i32..40]), 0..40)),
                1..6),
            flips in proptest::collection::vec(any::<u32>(), 0..4),
        ) {
            let span = 1i32 << span_log;
            let profile = if compact { Profile::Compact } else { Profile::Paper };
            let h = header(profile, span_log, 6);
            let s = strips(&spec, span);
            let (mut rec, _) = encode_block(&h, &s).expect("encodes");
            // The first flip may hit the box and widths (bytes 8..44).
            flip_record_bits(&mut rec, &flips, 36);
            let head: [u8; BLOCK_HEADER_BYTES] = rec[..BLOCK_HEADER_BYTES].try_into().unwrap();
            let Ok(rh) = RecordHeader::parse(&h, &head, 0, 0) else {
                return Ok(());
            };
            let payload = &rec[BLOCK_HEADER_BYTES..];
            prop_assume!(payload.len() == rh.payload_bytes as usize);
            let ctx = BlockContext {
                triangle_count: rh.triangle_count,
                bbox: rh.bbox,
                widths: rh.widths,
            };
            let (checked, fast) = decode_both(&h, &ctx, payload);
            if flips.is_empty() {
                prop_assert!(checked.is_some(), "an encoded block decodes");
            }
            prop_assert_eq!(checked, fast);
        }
    }
}
