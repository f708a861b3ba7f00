//! The AVX2 kernel of the compact fast decoder (format-spec §7), x86-64
//! only, chosen at run time by [`crate::fast_decode_compact::compact`]
//! (the same CPU test and `UTS_DECODE_KERNEL` switch as the paper kernel,
//! [`crate::fast_decode_paper::kernel`]).
//!
//! Same acceptance rule and triangles as the portable
//! [`crate::fast_decode_compact`] loops (the property test there compares
//! every kernel with the checked decoder), computed differently:
//!
//! - A vertex is one 128-bit vector `[x, y, z, junk]` of `i32`. A following
//!   triangle's record (`e`, the reuse flag, then the residuals or the
//!   reuse code) is one 64-bit load; its low 32 bits are broadcast to the
//!   four lanes and split by one per-lane left and one per-lane arithmetic
//!   right shift into `[dx, dy, dz, -e]` (residual widths `w_resid <= 10`,
//!   so `2 + 3 w_resid <= 32` bits), and by two immediate shifts into the
//!   reuse flag as an all-ones or all-zero mask.
//! - The strip recurrence is three blends on `-e` (`t0`, `t1` and the
//!   opposite vertex `o`), the prediction `t0 + t1 - o + d` three adds, and
//!   the new vertex one blend between the prediction and the vertex loaded
//!   from the list at the reuse index, so that no branch depends on the
//!   data except the rare escape. The scalar side selects the reuse index
//!   (near or explicit), the record length, `last` and the list length.
//!   A reuse index outside the vertices decoded so far rejects the block
//!   (the index is masked by the reuse flag before the one compare, so the
//!   branch is never taken on valid data).
//! - The predicted vertex is stored at the list's next slot for every
//!   record; the list length advances only for a new vertex. List slots
//!   are 16 bytes apart (one store per slot, so that reusing a vertex
//!   stored a few records earlier is forwarded from the store rather than
//!   waiting for two overlapping ones), in the same scratch vector of
//!   12-byte points, resized to hold one slot more than a block can fill.
//! - Coordinates wrap in `i32` only where
//!   [`crate::fast_decode_compact::prediction_fits_i32`] shows they cannot
//!   (checked per block before this kernel is called): while every earlier
//!   vertex lies inside the block box, a prediction is exact, so the first
//!   vertex outside the box stays outside it and the exact-box comparison
//!   rejects the block, as the `i64` checked decoder does. Base and escape
//!   vertices are computed in `i64` and stored as `-1` when outside
//!   `0 ..= i32::MAX`.
//! - The exact box is a running vector min/max over every vertex placed
//!   (lane 3 ignored).
//! - Each triangle is stored as three overlapping 16-byte stores at byte
//!   offsets 0, 12 and 24 into the output vector's reserved capacity (one
//!   spare element takes the last overhang), and the length is set once
//!   every triangle is written, as in the paper kernel.
//! - A strip's records are read by raw loads when the strip cannot reach
//!   the payload end even if every record were the longest possible (an
//!   escape, or an explicit index): `(len - 1) max_rec` bits, checked once
//!   per strip. Other strips (the last few of a block, or a payload that
//!   runs out) use bounds-checked loads ([`WordBits::peek_at`]), which read
//!   zeros past the buffer, so a payload that runs out is rejected by the
//!   final position check.

use std::arch::x86_64::*;

use crate::block::{BlockContext, BlockStats};
use crate::fast_decode::{mask, point, strip_len, Fallback, WordBits};
use crate::fast_decode_compact::{absolute_i64, base_reference};
use crate::lattice::{LatticePoint, LatticeTriangle};
use crate::profile_compact::NEAR_DELTAS;

/// The near-reuse flag of an entry of the record-code table.
const CODE_NEAR: u64 = 1 << 9;

/// Widest residual the kernel decodes (`2 + 3 w <= 32`, one 32-bit lane).
pub(crate) const MAX_RESID_BITS: u32 = 10;

/// The 64 payload bits from bit `pos` on (at least 57 valid).
///
/// # Safety
/// `pos / 8 + 8 <= ` the length of the buffer `src` points into.
#[inline(always)]
unsafe fn load(src: *const u8, pos: u64) -> u64 {
    u64::from_le(src.add((pos >> 3) as usize).cast::<u64>().read_unaligned()) >> (pos & 7)
}

#[inline(always)]
unsafe fn vec(p: LatticePoint) -> __m128i {
    _mm_setr_epi32(p[0], p[1], p[2], 0)
}

/// Decodes a compact payload with `w_resid <= MAX_RESID_BITS` whose
/// predictions fit `i32` into `out` (resized to the block's triangle
/// count), or [`Fallback`] when the block is not provably valid.
///
/// # Safety
/// The CPU must support AVX2 and BMI2
/// ([`crate::fast_decode_paper_avx2::available`]).
#[target_feature(enable = "avx2,bmi1,bmi2")]
pub(crate) unsafe fn compact(
    ctx: &BlockContext,
    mut r: WordBits,
    out: &mut Vec<LatticeTriangle>,
    list: &mut Vec<LatticePoint>,
    stats: &mut BlockStats,
) -> Result<u64, Fallback> {
    let w = ctx.widths;
    let (wr, wb, wi) = (w.resid, w.base, w.index);
    if !(2..=MAX_RESID_BITS).contains(&wr) {
        return Err(Fallback);
    }
    let total = ctx.triangle_count as usize;
    // Written through a raw pointer; the length is set once every triangle
    // has been written. One element of spare capacity takes the last
    // store's overhang.
    out.clear();
    out.reserve(total + 1);
    let dst0 = out.as_mut_ptr().cast::<u8>();
    // A strip of `L` triangles adds at most `L + 2` vertices, so a block at
    // most `3 total`; list slot `i` is the 16 bytes at byte `16 i` of the
    // list's memory (one store per slot, so a reuse load is forwarded from
    // a recent store), so the list holds `16 (3 total + 1)` bytes.
    list.resize((16 * (3 * total + 1)).div_ceil(12), [0; 3]);
    let lp = list.as_mut_ptr().cast::<u8>();
    let lo_box = ctx.bbox[0].map(|c| c as i64);
    // [dx, dy, dz, -e] = sra(sll(record, SHL), SRA), lane by lane.
    let shl = _mm_setr_epi32(
        (30 - wr) as i32,
        (30 - 2 * wr) as i32,
        (30 - 3 * wr) as i32,
        31,
    );
    let sra = _mm_setr_epi32((32 - wr) as i32, (32 - wr) as i32, (32 - wr) as i32, 31);
    let esc_field = (mask(wr) << 2) | 2;
    let esc_code = 1u64 << (wr + 1);
    let pred_rec = 2 + 3 * wr;
    let expl_rec = 3 + wi;
    // The longest record: a prediction with an escape, or an explicit
    // reuse index.
    let max_rec = (pred_rec + 3 * wb).max(expl_rec) as u64;
    let src = r.buf().as_ptr();
    let len_bits = r.len_bits();
    // Per 4-bit code `reuse | near << 1 | k << 2` after the control bit:
    // the record's length in bits 0..8, 1 in bit 8 for a new vertex,
    // `CODE_NEAR` for a near reuse, and the near delta in bits 32..64.
    let code: [u64; 16] = std::array::from_fn(|i| {
        if i & 1 == 0 {
            pred_rec as u64 | 1 << 8
        } else if i & 2 == 0 {
            expl_rec as u64
        } else {
            5 | CODE_NEAR | (NEAR_DELTAS[i >> 2] as u64) << 32
        }
    });
    let mut lo = _mm_set1_epi32(i32::MAX);
    let mut hi = _mm_set1_epi32(i32::MIN);
    let mut last: i64 = 0;
    let mut n = 0usize;
    let (mut done, mut escapes) = (0usize, 0u32);
    let absolute = |r: &mut WordBits| point(absolute_i64(r, lo_box, wb));
    while done < total {
        let len = strip_len(&mut r, ctx, total - done)?;
        stats.strips += 1;
        let mut base = [_mm_setzero_si128(); 3];
        for v in &mut base {
            let word = r.peek();
            *v = if word & 1 == 1 {
                let i = base_reference(&mut r, word, &mut last, wi, n)?;
                // SAFETY: `i < n <= 3 total` (checked by `base_reference`),
                // a slot of the list.
                _mm_loadu_si128(lp.add(16 * i).cast())
            } else {
                r.skip(1);
                let p = vec(absolute(&mut r));
                // SAFETY: `n < 3 total` before a vertex is added.
                _mm_storeu_si128(lp.add(16 * n).cast(), p);
                n += 1;
                p
            };
            lo = _mm_min_epi32(lo, *v);
            hi = _mm_max_epi32(hi, *v);
        }
        let [a, b, mut c] = base;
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
        done += len;
        let (mut a, mut b) = (a, b);
        // The strip's records with loads through `$ld` (bit position to
        // 64 bits); `pos` is the reader's position, kept in a register.
        let mut pos = r.position();
        macro_rules! records {
            ($ld:expr) => {
                while p < end {
                    let word = $ld(pos);
                    let reuse = word & 2 != 0;
                    let x = _mm_set1_epi32(word as i32);
                    let f = _mm_srav_epi32(_mm_sllv_epi32(x, shl), sra);
                    let e = _mm_shuffle_epi32::<0xFF>(f);
                    let t0 = _mm_blendv_epi8(c, a, e);
                    let t1 = _mm_blendv_epi8(b, c, e);
                    // Reuse flag 0 and dx the escape code, in one test.
                    let v = if word & esc_field == esc_code {
                        // Escape: `dy = dz = 0`, then the vertex as a base
                        // vertex.
                        if (word >> (2 + wr)) & mask(2 * wr) != 0 {
                            return Err(Fallback);
                        }
                        pos += pred_rec as u64;
                        let mut q = [0i64; 3];
                        for (k, c) in q.iter_mut().enumerate() {
                            *c = lo_box[k] + ($ld(pos) & mask(wb)) as i64;
                            pos += wb as u64;
                        }
                        let v = vec(point(q));
                        // SAFETY: as for a base vertex.
                        _mm_storeu_si128(lp.add(16 * n).cast(), v);
                        n += 1;
                        escapes += 1;
                        v
                    } else {
                        let o = _mm_blendv_epi8(a, b, e);
                        let pred = _mm_add_epi32(_mm_sub_epi32(_mm_add_epi32(t0, t1), o), f);
                        // Both reuse readings, then a select (no branch);
                        // the record's length, list growth, near flag and
                        // near delta from one table entry (`CODE`).
                        let t = code[((word >> 1) & 15) as usize];
                        let near_idx = last + (t as i64 >> 32);
                        let expl_idx = ((word >> 3) & mask(wi)) as i64;
                        let idx = if t & CODE_NEAR != 0 {
                            near_idx
                        } else {
                            expl_idx
                        };
                        // The index to load: `idx` for a reuse record, 0 (a
                        // decoded vertex: `n >= 1` here, since a block's
                        // first vertex cannot be a reuse) for a new vertex.
                        // An index outside the list rejects the block; one
                        // compare, so a branch that is never taken on valid
                        // data (testing the garbage `idx` of a new-vertex
                        // record would be random).
                        let ri = (idx as u64) & ((word >> 1) & 1).wrapping_neg();
                        if ri >= n as u64 {
                            return Err(Fallback);
                        }
                        // SAFETY: `ri < n <= 3 total`, a slot of the list.
                        let old = _mm_loadu_si128(lp.add(16 * ri as usize).cast());
                        let m = _mm_srai_epi32::<31>(_mm_slli_epi32::<30>(x));
                        let v = _mm_blendv_epi8(pred, old, m);
                        // SAFETY: `n < 3 total` before a vertex is added.
                        _mm_storeu_si128(lp.add(16 * n).cast(), pred);
                        n += ((t >> 8) & 1) as usize;
                        last = if reuse { idx } else { last };
                        pos += t & 0xff;
                        v
                    };
                    lo = _mm_min_epi32(lo, v);
                    hi = _mm_max_epi32(hi, v);
                    _mm_storeu_si128(p.cast(), t0);
                    _mm_storeu_si128(p.add(12).cast(), t1);
                    _mm_storeu_si128(p.add(24).cast(), v);
                    (a, b, c) = (t0, t1, v);
                    p = p.add(36);
                }
            };
        }
        if pos + (len as u64 - 1) * max_rec <= len_bits {
            // SAFETY (every load of the strip): record `k` (from 0) starts
            // at most at `pos + k max_rec` and its escape fields end at most
            // at `pos + (k + 1) max_rec <= len_bits`, so every 8-byte load
            // starts at a byte `<= len_bytes` and ends inside the buffer
            // (`len_bytes + PAD_BYTES <= buf.len()`).
            records!(|q: u64| load(src, q));
        } else {
            // Near the end of the payload (or past it): checked loads.
            records!(|q: u64| r.peek_at(q));
        }
        r.seek(pos);
    }
    let bits = crate::fast_decode::finish_end(&r)?;
    let mut bb = [[0i32; 4]; 2];
    _mm_storeu_si128(bb[0].as_mut_ptr().cast(), lo);
    _mm_storeu_si128(bb[1].as_mut_ptr().cast(), hi);
    let found = [
        [bb[0][0], bb[0][1], bb[0][2]],
        [bb[1][0], bb[1][1], bb[1][2]],
    ];
    if found != ctx.bbox {
        return Err(Fallback);
    }
    // SAFETY: every triangle `0 .. total` was written (the strips cover
    // them, `done == total`), and the capacity is at least `total + 1`.
    out.set_len(total);
    stats.new_vertices += n as u32;
    stats.escapes += escapes;
    Ok(bits)
}
