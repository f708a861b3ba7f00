//! The AVX2 kernel of the paper fast decoder (format-spec §6), x86-64 only,
//! chosen at run time by [`crate::fast_decode_paper::kernel`].
//!
//! Same acceptance rule and triangles as
//! [`crate::fast_decode_paper::paper_portable`] (the property tests in
//! `fast_decode_paper` compare all three decoders), computed differently:
//!
//! - A vertex is one 128-bit vector `[x, y, z, junk]` of `i32`. One 64-bit
//!   load holds `K` whole records (`K (1 + 3 w) <= 57`: three for `w <= 6`,
//!   two for `w <= 9`, else one; [`paper`] picks the `K` of the width). A
//!   record's low 32 bits (`1 + 3 w <= 31` bits for `w <= 10`) are broadcast to the
//!   four lanes and split by one per-lane left shift and one per-lane
//!   arithmetic right shift into `[dx, dy, dz, -e]` (the control bit as an
//!   all-ones or all-zero lane).
//! - The strip recurrence ([`crate::strip::next_triangle`]): the new
//!   triangle is `[t0, t1, t0 + d]` with `(t0, t1) = (c, b)` for `e = 0` and
//!   `(a, c)` for `e = 1`. Until a strip's first escape, `t0` is updated by
//!   one masked add (`t0 += d_prev` for `e = 0`, where `d_prev` is the last
//!   offset, since `c = t0_prev + d_prev`) and `t1` by one blend; after an
//!   escape (rare; checked per record on the scalar word), the rest of the
//!   strip uses two blends, since an escaped vertex is no offset.
//! - Coordinates wrap in `i32`. This accepts the same blocks as the `i64`
//!   checked decoder: while every earlier vertex lies inside the block box
//!   (so in `0 ..= i32::MAX`), `t0 + d` with `|d| <= 2^9` is exact or wraps to
//!   a negative value, so the first vertex outside the box is outside it in
//!   `i32` too, and the final exact-box comparison rejects the block.
//! - The exact box is a running vector min/max over the base vertices and
//!   every new vertex (lane 3 ignored).
//! - Each triangle is stored as three overlapping 16-byte stores at byte
//!   offsets 0, 12 and 24; the fourth lane of the last store lands on the
//!   first coordinate of the next triangle, which is written afterwards, or,
//!   for the block's last triangle, in one element of spare capacity that
//!   the kernel reserves. The triangles go into the output vector's
//!   reserved capacity (no zero fill), and its length is set once all of
//!   them are written.
//! - Every load is proved in bounds before the loop that makes it: a strip's
//!   header and base triangle are checked against the payload length, then
//!   all its records at once (`(len - 1) (1 + 3 w)` bits), and again after an
//!   escape; a payload too short for what it declares is rejected, as the
//!   checked decoder rejects it.

use std::arch::x86_64::*;

use crate::bits::PAD_BYTES;
use crate::block::{BlockContext, BlockStats};
use crate::fast_decode::{mask, Fallback};
use crate::lattice::LatticeTriangle;

/// Widest offset component the kernel decodes (a record of `1 + 3 w <= 31`
/// bits fits one 32-bit lane); wider ones use the portable kernel.
pub(crate) const MAX_OFFSET_BITS: u32 = 10;

/// Whether this CPU runs the kernel (AVX2 and BMI2); cached by std.
pub(crate) fn available() -> bool {
    is_x86_feature_detected!("avx2") && is_x86_feature_detected!("bmi2")
}

/// The 64 payload bits from bit `pos` on (at least 57 valid).
///
/// # Safety
/// `pos / 8 + 8 <= ` the length of the buffer `src` points into.
#[inline(always)]
unsafe fn load(src: *const u8, pos: u64) -> u64 {
    u64::from_le(src.add((pos >> 3) as usize).cast::<u64>().read_unaligned()) >> (pos & 7)
}

/// One absolute vertex of three `n`-bit coordinates at bit `pos`, as
/// `[x, y, z]` (unsigned, so in `0 ..= i32::MAX` for `n <= 31`).
///
/// # Safety
/// As [`load`], for `pos` and (when `3 n > 57`) `pos + 2 n`.
#[inline(always)]
unsafe fn absolute(src: *const u8, pos: u64, n: u32) -> [i32; 3] {
    let m = mask(n);
    if 3 * n <= 57 {
        let w = load(src, pos);
        [
            (w & m) as i32,
            ((w >> n) & m) as i32,
            ((w >> (2 * n)) & m) as i32,
        ]
    } else {
        let at = |k: u64| (load(src, pos + k * n as u64) & m) as i32;
        [at(0), at(1), at(2)]
    }
}

/// Decodes a paper payload (`buf`: the payload of `len_bytes` bytes and
/// [`PAD_BYTES`] of padding) into `out` (resized to the block's triangle
/// count), or [`Fallback`] when the block is not provably valid.
///
/// # Safety
/// The CPU must support AVX2 and BMI2 ([`available`]).
#[target_feature(enable = "avx2,bmi1,bmi2")]
pub(crate) unsafe fn paper(
    n: u32,
    wo: u32,
    ctx: &BlockContext,
    buf: &[u8],
    len_bytes: usize,
    out: &mut Vec<LatticeTriangle>,
    stats: &mut BlockStats,
) -> Result<u64, Fallback> {
    // Records per 64-bit load (57 valid bits): 3 for w <= 6, 2 for w <= 9.
    match 1 + 3 * wo {
        0..=19 => paper_k::<3>(n, wo, ctx, buf, len_bytes, out, stats),
        20..=28 => paper_k::<2>(n, wo, ctx, buf, len_bytes, out, stats),
        _ => paper_k::<1>(n, wo, ctx, buf, len_bytes, out, stats),
    }
}

/// [`paper`] reading `K` records per load.
///
/// # Safety
/// As [`paper`]; `K (1 + 3 wo) <= 57`.
#[target_feature(enable = "avx2,bmi1,bmi2")]
unsafe fn paper_k<const K: u32>(
    n: u32,
    wo: u32,
    ctx: &BlockContext,
    buf: &[u8],
    len_bytes: usize,
    out: &mut Vec<LatticeTriangle>,
    stats: &mut BlockStats,
) -> Result<u64, Fallback> {
    if !(2..=MAX_OFFSET_BITS).contains(&wo)
        || !(1..=31).contains(&n)
        || ctx.widths.strip > 16
        || buf.len() < len_bytes + PAD_BYTES
    {
        return Err(Fallback);
    }
    let total = ctx.triangle_count as usize;
    // Written through a raw pointer; the length is set once every triangle
    // has been written. One element of spare capacity takes the last
    // store's overhang.
    out.clear();
    out.reserve(total + 1);
    let dst0 = out.as_mut_ptr().cast::<u8>();
    let src = buf.as_ptr();
    let len_bits = len_bytes as u64 * 8;
    let rec = 1 + 3 * wo as u64;
    let abs_bits = 3 * n as u64;
    let w_strip = ctx.widths.strip;
    let head_bits = w_strip as u64 + 3 * abs_bits;
    // [dx, dy, dz, -e] = sra(sll(record, SHL), SRA), lane by lane.
    let shl = _mm_setr_epi32(
        (31 - wo) as i32,
        (31 - 2 * wo) as i32,
        (31 - 3 * wo) as i32,
        31,
    );
    let sra = _mm_setr_epi32((32 - wo) as i32, (32 - wo) as i32, (32 - wo) as i32, 31);
    // The escape code in the dx field of a record, and its dy, dz fields.
    let dx_field = mask(wo) << 1;
    let dx_escape = 1u64 << wo;
    let dyz_fields = mask(2 * wo) << (1 + wo);
    let vec = |p: [i32; 3]| _mm_setr_epi32(p[0], p[1], p[2], 0);
    let mut lo = _mm_set1_epi32(i32::MAX);
    let mut hi = _mm_set1_epi32(i32::MIN);
    let (mut pos, mut done, mut strips, mut escapes) = (0u64, 0usize, 0u32, 0u32);
    while done < total {
        if pos + head_bits > len_bits {
            return Err(Fallback);
        }
        // SAFETY (the loads of the header and base): `pos + head_bits <=
        // len_bits`, so every 8 bytes read end at most at `len_bytes +
        // PAD_BYTES <= buf.len()`.
        let len = (load(src, pos) & mask(w_strip)) as usize + 1;
        pos += w_strip as u64;
        if len > total - done {
            return Err(Fallback);
        }
        let a = vec(absolute(src, pos, n));
        let b = vec(absolute(src, pos + abs_bits, n));
        let mut c = vec(absolute(src, pos + 2 * abs_bits, n));
        pos += 3 * abs_bits;
        lo = _mm_min_epi32(lo, _mm_min_epi32(a, _mm_min_epi32(b, c)));
        hi = _mm_max_epi32(hi, _mm_max_epi32(a, _mm_max_epi32(b, c)));
        // SAFETY (every store of the strip): triangles `done .. done + len`
        // of the `total + 1` reserved (`done + len <= total`), three 16-byte
        // stores at byte 0, 12 and 24 of a triangle, so the last one ends 4
        // bytes into the next element.
        let mut p = dst0.add(36 * done);
        _mm_storeu_si128(p.cast(), a);
        _mm_storeu_si128(p.add(12).cast(), b);
        _mm_storeu_si128(p.add(24).cast(), c);
        p = p.add(36);
        let end = dst0.add(36 * (done + len));
        // The bit after the strip's last record, without escapes.
        let mut records_end = pos + (len as u64 - 1) * rec;
        if records_end > len_bits {
            return Err(Fallback);
        }
        // Records up to the first escape (usually all of them). Here `t0`
        // of the next triangle is `t0 + d` of this one for e = 0 (its new
        // vertex) and `t0` for e = 1: one masked add instead of a blend
        // (`dprev`: the last offset, first `c - a`).
        let (mut t0, mut t1, mut dprev) = (a, b, _mm_sub_epi32(c, a));
        'fast: while p < end {
            // SAFETY: `pos < records_end <= len_bits` (checked above).
            // One load holds `K` whole records (`K (1 + 3 w) <= 57`).
            let mut w = load(src, pos);
            for _ in 0..K {
                if p >= end || w & dx_field == dx_escape {
                    break 'fast;
                }
                pos += rec;
                let f = _mm_srav_epi32(_mm_sllv_epi32(_mm_set1_epi32(w as i32), shl), sra);
                let e = _mm_shuffle_epi32::<0xFF>(f);
                t0 = _mm_add_epi32(t0, _mm_andnot_si128(e, dprev));
                t1 = _mm_blendv_epi8(t1, c, e);
                c = _mm_add_epi32(t0, f);
                dprev = f;
                lo = _mm_min_epi32(lo, c);
                hi = _mm_max_epi32(hi, c);
                _mm_storeu_si128(p.cast(), t0);
                _mm_storeu_si128(p.add(12).cast(), t1);
                _mm_storeu_si128(p.add(24).cast(), c);
                p = p.add(36);
                w >>= rec;
            }
        }
        // Rare: an escape; the rest of the strip record by record, with
        // blends (an escape vertex is no offset from `t0`).
        let (mut a, mut b) = (t0, t1);
        while p < end {
            // SAFETY: `pos < records_end <= len_bits` (`records_end` grows
            // by the absolute vertex of each escape, checked).
            let w = load(src, pos);
            pos += rec;
            let f = _mm_srav_epi32(_mm_sllv_epi32(_mm_set1_epi32(w as i32), shl), sra);
            let e = _mm_shuffle_epi32::<0xFF>(f);
            let t0 = _mm_blendv_epi8(c, a, e);
            let t1 = _mm_blendv_epi8(b, c, e);
            let mut v = _mm_add_epi32(t0, f);
            if w & dx_field == dx_escape {
                if w & dyz_fields != 0 {
                    return Err(Fallback);
                }
                records_end += abs_bits;
                if records_end > len_bits {
                    return Err(Fallback);
                }
                // SAFETY: `pos + abs_bits <= records_end <= len_bits`.
                v = vec(absolute(src, pos, n));
                pos += abs_bits;
                escapes += 1;
            }
            lo = _mm_min_epi32(lo, v);
            hi = _mm_max_epi32(hi, v);
            _mm_storeu_si128(p.cast(), t0);
            _mm_storeu_si128(p.add(12).cast(), t1);
            _mm_storeu_si128(p.add(24).cast(), v);
            (a, b, c) = (t0, t1, v);
            p = p.add(36);
        }
        done += len;
        strips += 1;
    }
    // Padding: fewer than 8 bits left, all zero (`pos <= len_bits` holds
    // here; checked once more for free).
    let rest = len_bits.checked_sub(pos).ok_or(Fallback)?;
    if rest >= 8 || load(src, pos) & mask(rest as u32) != 0 {
        return Err(Fallback);
    }
    let mut bb = [[0i32; 4]; 2];
    _mm_storeu_si128(bb[0].as_mut_ptr().cast(), lo);
    _mm_storeu_si128(bb[1].as_mut_ptr().cast(), hi);
    if [bb[0][0], bb[0][1], bb[0][2]] != ctx.bbox[0]
        || [bb[1][0], bb[1][1], bb[1][2]] != ctx.bbox[1]
    {
        return Err(Fallback);
    }
    // SAFETY: every triangle `0 .. total` was written (the strips cover
    // them, `done == total`), and the capacity is at least `total + 1`.
    out.set_len(total);
    stats.strips += strips;
    stats.new_vertices += 2 * strips + total as u32;
    stats.escapes += escapes;
    Ok(pos)
}
