//! The fast decoder of the compact profile (format-spec §7): the same
//! bitstream as [`crate::profile_compact::decode`], accepted exactly when
//! the checked decoder accepts it, with identical triangles (the acceptance
//! rule and the bit reader are described in [`crate::fast_decode`]).
//!
//! Two loops, chosen per block by [`compact`]:
//!
//! - [`compact_narrow`] (residual width `w_resid <= 18`, so that a
//!   predicted record `1 + 1 + 3 w_resid` fits the 57 bits of one
//!   [`WordBits::peek`]; every real block): each following triangle is
//!   decoded **without a data-dependent branch** except the rare escape.
//!   From one 64-bit word it computes both readings of the record, the
//!   predicted vertex (`t0 + t1 - o + d`, the residuals `d` at bit 2) and
//!   the reused one (list index `last + [-2, -1, 1, 2][k]` or the explicit
//!   index at bit 3), and selects the vertex, the new `last`, the record
//!   length and whether the list grows by masks of the reuse and near
//!   flags. The predicted vertex is written to the list's next slot in
//!   both cases and the list length advances only for a new vertex, so the
//!   list is a preallocated slice with a cursor, not a growing `Vec`.
//!   Instead of a branch per test, two flags accumulate over the block: an
//!   index outside the vertices decoded so far, and a new vertex outside
//!   `0 ..= i32::MAX` (any bit at or above bit 31 of the `i64` value);
//!   either rejects the block at the end. The residual width is a
//!   compile-time constant for 2..=16 ([`dispatch_width`]).
//! - [`compact_wide`] (`w_resid` 19..=31, blocks of extreme geometry only):
//!   one reference at a time with branches, as before.
//!
//! Both then check the payload end and compare the exact box with the
//! stored one. Every vertex of every triangle is an entry of the block's
//! vertex list and every entry is a vertex of some triangle, so the exact
//! box of the triangles is the exact box of the list (fewer points, computed
//! by the vectorised [`exact_box_points`]).
//!
//! Neither clears the reused output or list: both are resized (a shorter
//! one grows with zeros, a longer one is cut), and every slot of the output
//! is written before the block is accepted.

use crate::block::{BlockContext, BlockStats};
use crate::fast_decode::{
    dispatch_width, exact_box_points, finish_end, mask, point, sext, shared_edge, strip_len,
    Fallback, WordBits, PEEK_BITS,
};
pub(crate) use crate::fast_decode_paper::{kernel, Kernel};
use crate::lattice::{LatticePoint, LatticeTriangle};
use crate::profile_compact::NEAR_DELTAS;

/// Widest residual [`compact_narrow`] decodes: `2 + 3 w <= PEEK_BITS`.
const NARROW_MAX_RESID: u32 = (PEEK_BITS - 2) / 3;

/// Fast decoder of a compact payload (format-spec §7) with the process's
/// kernel ([`crate::fast_decode_paper::kernel`]); `out` is resized to the
/// block's triangle count, `list` is scratch for the block's vertex list.
pub(crate) fn compact(
    ctx: &BlockContext,
    buf: &[u8],
    len_bytes: usize,
    out: &mut Vec<LatticeTriangle>,
    list: &mut Vec<LatticePoint>,
    stats: &mut BlockStats,
) -> Result<u64, Fallback> {
    compact_with(kernel(), ctx, buf, len_bytes, out, list, stats)
}

/// [`compact`] with a chosen kernel. `Kernel::Avx2` runs the portable
/// loops for blocks it does not handle (`w_resid` above
/// `fast_decode_compact_avx2::MAX_RESID_BITS`, or predictions that might
/// not fit `i32`); it must only be passed where the CPU has AVX2 and BMI2
/// (what [`kernel`] returns, or a test that checked
/// `fast_decode_paper_avx2::available`).
pub(crate) fn compact_with(
    kernel: Kernel,
    ctx: &BlockContext,
    buf: &[u8],
    len_bytes: usize,
    out: &mut Vec<LatticeTriangle>,
    list: &mut Vec<LatticePoint>,
    stats: &mut BlockStats,
) -> Result<u64, Fallback> {
    let w = ctx.widths;
    if !(2..=31).contains(&w.resid) || w.base > 31 || w.index > 32 {
        return Err(Fallback);
    }
    let r = WordBits::new(buf, len_bytes)?;
    let fits = prediction_fits_i32(ctx.bbox, w.resid);
    match kernel {
        #[cfg(target_arch = "x86_64")]
        Kernel::Avx2 if fits && w.resid <= crate::fast_decode_compact_avx2::MAX_RESID_BITS => {
            assert!(crate::fast_decode_paper_avx2::available());
            // SAFETY: the CPU has AVX2 and BMI2 (asserted just above; the
            // detection result is cached by std, so this costs a load).
            unsafe { crate::fast_decode_compact_avx2::compact(ctx, r, out, list, stats) }
        }
        _ if fits && w.resid <= NARROW_MAX_RESID => {
            dispatch_width!(w.resid, compact_narrow, ctx, r, out, list, stats)
        }
        _ => compact_wide(ctx, r, out, list, stats),
    }
}

/// A vertex given by its three `w_base`-bit coordinates relative to `lo`
/// (a base vertex or the vertex after an escape), in `i64`.
#[inline(always)]
pub(crate) fn absolute_i64(r: &mut WordBits, lo: [i64; 3], wb: u32) -> [i64; 3] {
    let x = lo[0] + r.get(wb) as i64;
    let y = lo[1] + r.get(wb) as i64;
    let z = lo[2] + r.get(wb) as i64;
    [x, y, z]
}

/// A base vertex given by reference: `word` is the peeked word at its flag
/// bit `1`, then `1 k:2` (near: `last + NEAR_DELTAS[k]`) or `0 i:w_index`
/// (explicit). Consumes the reference, updates `last` and returns the
/// list slot, which must be one of the `n` vertices decoded so far.
#[inline(always)]
pub(crate) fn base_reference(
    r: &mut WordBits,
    word: u64,
    last: &mut i64,
    wi: u32,
    n: usize,
) -> Result<usize, Fallback> {
    let idx = if word & 2 != 0 {
        r.skip(4);
        *last + NEAR_DELTAS[((word >> 2) & 3) as usize]
    } else {
        r.skip(2 + wi);
        ((word >> 2) & mask(wi)) as i64
    };
    *last = idx;
    match usize::try_from(idx) {
        Ok(i) if i < n => Ok(i),
        _ => Err(Fallback),
    }
}

/// `x` if `c`, else `y`, component by component (kept in registers; a
/// select of whole arrays goes through the stack, and the 8-byte loads of
/// the triangle store after it then wait on failed store forwarding).
#[inline(always)]
fn select(c: bool, x: LatticePoint, y: LatticePoint) -> LatticePoint {
    [
        if c { x[0] } else { y[0] },
        if c { x[1] } else { y[1] },
        if c { x[2] } else { y[2] },
    ]
}

/// Whether `t0 + t1 - o + d` is exact in `i32` for every `t0, t1, o`
/// inside `bbox` and every residual `d` of `wr` bits: then, while all
/// earlier vertices are inside the box, a predicted vertex is exact, so the
/// first vertex outside the box is computed exactly and rejects the block.
pub(crate) fn prediction_fits_i32(bbox: [[i32; 3]; 2], wr: u32) -> bool {
    let r = 1i64 << (wr - 1);
    (0..3).all(|k| {
        let (lo, hi) = (bbox[0][k] as i64, bbox[1][k] as i64);
        2 * hi - lo + r <= i32::MAX as i64 && 2 * lo - hi - r >= i32::MIN as i64
    })
}

/// [`compact`] for `w_resid <= NARROW_MAX_RESID` where
/// [`prediction_fits_i32`], with the residual width
/// `WR` known at compile time (0: the block's `w_resid`).
#[inline(never)]
fn compact_narrow<const WR: u32>(
    ctx: &BlockContext,
    mut r: WordBits,
    out: &mut Vec<LatticeTriangle>,
    list: &mut Vec<LatticePoint>,
    stats: &mut BlockStats,
) -> Result<u64, Fallback> {
    let total = ctx.triangle_count as usize;
    let w = ctx.widths;
    let wr = if WR == 0 { w.resid } else { WR };
    out.resize(total, [[0; 3]; 3]);
    // A strip of `L` triangles adds at most `L + 2` vertices, so a block at
    // most `3 total`.
    list.resize(3 * total + 1, [0; 3]);
    let list = &mut list[..];
    let (wb, wi) = (w.base, w.index);
    let sentinel = mask(wr) & !(mask(wr) >> 1);
    let lo = ctx.bbox[0].map(|c| c as i64);
    let pred_rec = 2 + 3 * wr;
    let expl_rec = 3 + wi;
    let mut last: i64 = 0;
    let mut n = 0usize;
    let (mut done, mut escapes) = (0usize, 0u32);
    while done < total {
        let len = strip_len(&mut r, ctx, total - done)?;
        stats.strips += 1;
        let mut base = [[0i32; 3]; 3];
        for v in &mut base {
            let word = r.peek();
            *v = if word & 1 == 1 {
                list[base_reference(&mut r, word, &mut last, wi, n)?]
            } else {
                r.skip(1);
                let p = point(absolute_i64(&mut r, lo, wb));
                list[n] = p;
                n += 1;
                p
            };
        }
        let dst = &mut out[done..done + len];
        done += len;
        dst[0] = base;
        let mut cur = base;
        for slot in dst[1..].iter_mut() {
            let word = r.peek();
            let [a, b, c] = cur;
            let ca = word & 1 == 1;
            // `[c, b, v]`, opposite `a` across BC; `[a, c, v]`, opposite `b` across CA.
            let next0 = select(ca, a, c);
            let next1 = select(ca, c, b);
            let v = if (word >> 1) & 1 == 1 {
                // Reuse: `1 k:2` near, `0 i:w_index` explicit.
                let near = (word >> 2) & 1 == 1;
                let k = ((word >> 3) & 3) as usize;
                let idx = if near {
                    last + NEAR_DELTAS[k]
                } else {
                    ((word >> 3) & mask(wi)) as i64
                };
                r.skip(if near { 5 } else { expl_rec });
                last = idx;
                if idx as u64 >= n as u64 {
                    return Err(Fallback);
                }
                list[idx as usize]
            } else if (word >> 2) & mask(wr) == sentinel {
                // Escape: `dy = dz = 0`, then the vertex as a base vertex.
                if (word >> (2 + wr)) & mask(2 * wr) != 0 {
                    return Err(Fallback);
                }
                r.skip(pred_rec);
                let p = point(absolute_i64(&mut r, lo, wb));
                list[n] = p;
                n += 1;
                escapes += 1;
                p
            } else {
                r.skip(pred_rec);
                let o = select(ca, b, a);
                let d = [
                    sext(word >> 2, wr) as i32,
                    sext(word >> (2 + wr), wr) as i32,
                    sext(word >> (2 + 2 * wr), wr) as i32,
                ];
                let p = [0, 1, 2].map(|k| {
                    next0[k]
                        .wrapping_add(next1[k])
                        .wrapping_sub(o[k])
                        .wrapping_add(d[k])
                });
                list[n] = p;
                n += 1;
                p
            };
            cur = [next0, next1, v];
            *slot = cur;
        }
    }
    stats.new_vertices += n as u32;
    stats.escapes += escapes;
    let bits = finish_end(&r)?;
    if exact_box_points(&list[..n]) != ctx.bbox {
        return Err(Fallback);
    }
    Ok(bits)
}

/// [`compact`] for residual widths above [`NARROW_MAX_RESID`]: one
/// reference at a time, the residuals read field by field.
#[inline(never)]
fn compact_wide(
    ctx: &BlockContext,
    mut r: WordBits,
    out: &mut Vec<LatticeTriangle>,
    list: &mut Vec<LatticePoint>,
    stats: &mut BlockStats,
) -> Result<u64, Fallback> {
    let total = ctx.triangle_count as usize;
    out.resize(total, [[0; 3]; 3]);
    list.clear();
    list.reserve(3 * total);
    let w = ctx.widths;
    let (wr, wb, wi) = (w.resid, w.base, w.index);
    let sentinel = -(1i64 << (wr - 1));
    let lo = ctx.bbox[0].map(|c| c as i64);
    let mut last: i64 = 0;
    // The vertex after a reuse flag of 1 (near or explicit index).
    let reuse = |r: &mut WordBits, last: &mut i64, list: &[LatticePoint]| {
        let w = r.peek();
        let idx = if w & 1 == 1 {
            r.skip(3);
            *last + NEAR_DELTAS[((w >> 1) & 3) as usize]
        } else {
            r.skip(1 + wi);
            ((w >> 1) & mask(wi)) as i64
        };
        *last = idx;
        usize::try_from(idx)
            .ok()
            .and_then(|i| list.get(i).copied())
            .ok_or(Fallback)
    };
    let absolute = |r: &mut WordBits, list: &mut Vec<LatticePoint>| {
        let p = point(absolute_i64(r, lo, wb));
        list.push(p);
        p
    };
    let (mut done, mut escapes) = (0usize, 0u32);
    while done < total {
        let len = strip_len(&mut r, ctx, total - done)?;
        stats.strips += 1;
        let mut base = [[0i32; 3]; 3];
        for v in &mut base {
            *v = if r.get(1) == 1 {
                reuse(&mut r, &mut last, list)?
            } else {
                absolute(&mut r, list)
            };
        }
        let dst = &mut out[done..done + len];
        done += len;
        dst[0] = base;
        let mut cur = base;
        for slot in dst[1..].iter_mut() {
            let word = r.peek();
            let (next0, next1, o) = shared_edge(&cur, word);
            r.skip(2);
            let v = if (word >> 1) & 1 == 1 {
                reuse(&mut r, &mut last, list)?
            } else {
                let d = [0; 3].map(|_: i64| sext(r.get(wr), wr));
                if d[0] == sentinel {
                    if d[1] != 0 || d[2] != 0 {
                        return Err(Fallback);
                    }
                    escapes += 1;
                    absolute(&mut r, list)
                } else {
                    let q = point(
                        [0, 1, 2].map(|k| next0[k] as i64 + next1[k] as i64 - o[k] as i64 + d[k]),
                    );
                    list.push(q);
                    q
                }
            };
            cur = [next0, next1, v];
            *slot = cur;
        }
    }
    stats.new_vertices += list.len() as u32;
    stats.escapes += escapes;
    let bits = finish_end(&r)?;
    if exact_box_points(list) != ctx.bbox {
        return Err(Fallback);
    }
    Ok(bits)
}

#[cfg(test)]
mod tests {
    use proptest::prelude::*;

    use super::{compact_wide, compact_with};
    use crate::bits::padded;
    use crate::block::{damaged_block, decode_both, BlockStats, Damaged, BLOCK_HEADER_BYTES};
    use crate::fast_decode::WordBits;
    use crate::header::{test_header, Header, Profile};
    use crate::strip::{next_triangle, LatticeStrip, StripEdge, StripStep};

    fn header(n_vertex: u32) -> Header {
        test_header(Profile::Compact, 1, n_vertex, 0, 4096)
    }

    /// Per strip: a seed of the base triangle and (control, offset) steps.
    type Spec = Vec<(u32, Vec<(bool, [i32; 3])>)>;

    /// Strips of random walks on the region `origin + (0 .. span)^3`
    /// (wrapped, so that vertices repeat and are reused).
    fn strips(spec: &Spec, origin: i64, span: i64) -> Vec<LatticeStrip> {
        let wrap = |v: i64| (origin + (v - origin).rem_euclid(span)) as i32;
        spec.iter()
            .map(|(seed, steps)| {
                let s = *seed as i64;
                let a = [
                    wrap(origin + s),
                    wrap(origin + s / 7),
                    wrap(origin + s / 49),
                ];
                let b = [wrap(a[0] as i64 + 1), a[1], a[2]];
                let c = [a[0], wrap(a[1] as i64 + 1), wrap(a[2] as i64 + 1)];
                let mut cur = [a, b, c];
                let steps = steps
                    .iter()
                    .map(|&(e, d)| {
                        let edge = if e { StripEdge::CA } else { StripEdge::BC };
                        let t0 = cur[0];
                        let vertex = [0, 1, 2].map(|k| wrap(t0[k] as i64 + d[k] as i64));
                        cur = next_triangle(&cur, edge, vertex);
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

    use crate::fast_decode_paper::tests::kernels;

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(3000))]
        /// Every compact kernel (the AVX2 one where the CPU has it, the
        /// portable narrow loop, and the wide loop called directly)
        /// accepts exactly what the checked decoder accepts, with the same
        /// triangles and statistics: vertices that repeat (reuse, near and
        /// explicit), residuals from a few bits to beyond the narrow and
        /// AVX2 limits (`spread`), coordinates near the top of the lattice
        /// (predictions that might not fit `i32`: the wide loop), bit flips
        /// in the record header's box and widths or in the payload, a byte
        /// appended, the payload cut short, a dirty reused output.
        #[test]
        fn every_compact_kernel_agrees_with_the_checked_decoder(
            span_log in 2u32..22,
            high in any::<bool>(),
            spread_log in 1u32..22,
            spec in proptest::collection::vec(
                (any::<u32>(), proptest::collection::vec(
                    (any::<bool>(), [any::<i32>(), any::<i32>(), any::<i32>()]), 0..120)),
                1..6),
            flips in proptest::collection::vec(any::<u32>(), 0..4),
            extra in proptest::option::weighted(0.1, any::<u8>()),
            cut in proptest::option::weighted(0.1, 1usize..4),
        ) {
            let n_vertex = 31;
            let span = 1i64 << span_log;
            let origin = if high { (1i64 << 31) - span } else { 0 };
            let spread = 1i32 << spread_log;
            let spec: Spec = spec
                .into_iter()
                .map(|(s, st)| (s, st.into_iter().map(|(e, d)| (e, d.map(|c| c % spread))).collect()))
                .collect();
            let h = header(n_vertex);
            let s = strips(&spec, origin, span);
            // Bits flipped in the header or payload, a trailing byte (zero or
            // not) after the padding, a payload cut short: each must be refused.
            let (rec, ctx) = match damaged_block(&h, &s, &flips, 36, extra, cut) {
                Damaged::HeaderRefused => return Ok(()),
                Damaged::LengthChanged => return Err(TestCaseError::reject("payload length changed")),
                Damaged::Block(rec, ctx) => (rec, ctx),
            };
            let payload = &rec[BLOCK_HEADER_BYTES..];
            let (checked, _) = decode_both(&h, &ctx, payload);
            if flips.is_empty() && extra.is_none() && cut.is_none() {
                prop_assert!(checked.is_some(), "an encoded block decodes");
            }
            let buf = padded(payload.to_vec());
            let stats0 = BlockStats {
                widths: ctx.widths,
                payload_bytes: payload.len() as u32,
                record_bytes: (BLOCK_HEADER_BYTES + payload.len()) as u32,
                ..BlockStats::default()
            };
            let dirty = spec[0].0 as usize % 300;
            for k in kernels() {
                // A reused, dirty output and list of other sizes, as in a
                // streaming loop.
                let mut tris = vec![[[7; 3]; 3]; dirty];
                let mut list = vec![[9; 3]; dirty / 2];
                let mut stats = stats0;
                let got = compact_with(k, &ctx, &buf, payload.len(), &mut tris, &mut list, &mut stats)
                    .ok()
                    .map(|bits| {
                        stats.payload_bits = bits;
                        (tris, stats)
                    });
                prop_assert_eq!(&checked, &got, "kernel {:?}", k);
            }
            let w = ctx.widths;
            if (2..=31).contains(&w.resid) && w.base <= 31 && w.index <= 32 {
                let mut tris = vec![[[7; 3]; 3]; dirty];
                let mut list = Vec::new();
                let mut stats = stats0;
                let r = WordBits::new(&buf, payload.len()).expect("padded");
                let got = compact_wide(&ctx, r, &mut tris, &mut list, &mut stats)
                    .ok()
                    .map(|bits| {
                        stats.payload_bits = bits;
                        (tris, stats)
                    });
                prop_assert_eq!(&checked, &got, "wide loop");
            }
        }
    }
}
