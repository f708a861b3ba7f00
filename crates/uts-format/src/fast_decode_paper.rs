//! The fast decoder of the paper profile (format-spec §6): the same
//! bitstream as [`crate::profile_paper::decode`], accepted exactly when the
//! checked decoder accepts it, with identical triangles (the acceptance
//! rule and the bit reader are described in [`crate::fast_decode`]).
//!
//! Two kernels, chosen per block by [`paper`]:
//! - [`paper_portable`]: any target; one 64-bit load per record, the
//!   component width a compile-time constant, scalar `i64` arithmetic.
//! - `fast_decode_paper_avx2::paper` (x86-64 with AVX2 and BMI2, detected
//!   at run time, component widths 2..=10, i.e. records of at most 31 bits,
//!   which covers M <= 511 since `w = bit_length(M) + 1`): each vertex is
//!   one 128-bit vector `[x, y, z, _]`, a record's three offsets and its
//!   control bit are split out of one load by two per-lane variable shifts,
//!   the strip recurrence is one masked add and one blend (two blends after
//!   a strip's first escape), and the exact box is a running vector
//!   min/max.
//!
//! `UTS_DECODE_KERNEL=portable` in the environment (read once per process)
//! forces the portable kernel, to measure or test it on a machine that has
//! AVX2.

use std::sync::OnceLock;

use crate::block::{BlockContext, BlockStats};
use crate::fast_decode::{
    dispatch_width, finish, point, sext, shared_edge, strip_len, BoxAcc, Fallback, WordBits,
    PEEK_BITS,
};
use crate::lattice::{LatticePoint, LatticeTriangle};

/// Which paper kernel decodes a block.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Kernel {
    /// [`paper_portable`].
    Portable,
    /// The AVX2 kernel (only where the CPU has AVX2 and BMI2).
    #[cfg(target_arch = "x86_64")]
    Avx2,
}

/// The fastest kernel this CPU runs, unless `UTS_DECODE_KERNEL=portable`;
/// detected once per process.
pub(crate) fn kernel() -> Kernel {
    static KERNEL: OnceLock<Kernel> = OnceLock::new();
    *KERNEL.get_or_init(|| {
        if std::env::var("UTS_DECODE_KERNEL").is_ok_and(|v| v == "portable") {
            return Kernel::Portable;
        }
        #[cfg(target_arch = "x86_64")]
        if crate::fast_decode_paper_avx2::available() {
            return Kernel::Avx2;
        }
        Kernel::Portable
    })
}

/// Fast decoder of a paper payload (format-spec §6) with the process's
/// [`kernel`]; `out` is resized to the block's triangle count.
pub(crate) fn paper(
    n_vertex: u32,
    offset_bits: u32,
    ctx: &BlockContext,
    buf: &[u8],
    len_bytes: usize,
    out: &mut Vec<LatticeTriangle>,
    stats: &mut BlockStats,
) -> Result<u64, Fallback> {
    paper_with(
        kernel(),
        n_vertex,
        offset_bits,
        ctx,
        buf,
        len_bytes,
        out,
        stats,
    )
}

/// [`paper`] with a chosen kernel. `Kernel::Avx2` falls back to the
/// portable kernel for widths it does not handle; it must only be passed
/// where the CPU has AVX2 and BMI2 (what [`kernel`] returns, or a test that
/// checked `fast_decode_paper_avx2::available`).
#[allow(clippy::too_many_arguments)]
pub(crate) fn paper_with(
    kernel: Kernel,
    n_vertex: u32,
    offset_bits: u32,
    ctx: &BlockContext,
    buf: &[u8],
    len_bytes: usize,
    out: &mut Vec<LatticeTriangle>,
    stats: &mut BlockStats,
) -> Result<u64, Fallback> {
    match kernel {
        #[cfg(target_arch = "x86_64")]
        Kernel::Avx2 if offset_bits <= crate::fast_decode_paper_avx2::MAX_OFFSET_BITS => {
            assert!(crate::fast_decode_paper_avx2::available());
            // SAFETY: the CPU has AVX2 and BMI2 (asserted just above; the
            // detection result is cached by std, so this costs a load).
            unsafe {
                crate::fast_decode_paper_avx2::paper(
                    n_vertex,
                    offset_bits,
                    ctx,
                    buf,
                    len_bytes,
                    out,
                    stats,
                )
            }
        }
        _ => paper_portable(n_vertex, offset_bits, ctx, buf, len_bytes, out, stats),
    }
}

/// The portable fast decoder of a paper payload (format-spec §6): one
/// record per 64-bit load, width dispatched to a compile-time constant.
pub(crate) fn paper_portable(
    n_vertex: u32,
    offset_bits: u32,
    ctx: &BlockContext,
    buf: &[u8],
    len_bytes: usize,
    out: &mut Vec<LatticeTriangle>,
    stats: &mut BlockStats,
) -> Result<u64, Fallback> {
    if !(2..=31).contains(&offset_bits) || !(1..=31).contains(&n_vertex) {
        return Err(Fallback);
    }
    let r = WordBits::new(buf, len_bytes)?;
    dispatch_width!(
        offset_bits,
        paper_w,
        n_vertex,
        offset_bits,
        ctx,
        r,
        out,
        stats
    )
}

/// [`paper_portable`] with the component width `WO` known at compile time (0: use
/// `wo_run`).
#[inline(never)]
fn paper_w<const WO: u32>(
    n_vertex: u32,
    wo_run: u32,
    ctx: &BlockContext,
    mut r: WordBits,
    out: &mut Vec<LatticeTriangle>,
    stats: &mut BlockStats,
) -> Result<u64, Fallback> {
    let wo = if WO == 0 { wo_run } else { WO };
    let total = ctx.triangle_count as usize;
    // Every element is overwritten below; only new ones are zero-filled.
    out.resize(total, [[0; 3]; 3]);
    let rec = 1 + 3 * wo;
    let sentinel = -(1i64 << (wo - 1));
    let abs = |r: &mut WordBits| -> LatticePoint {
        point([
            r.get(n_vertex) as i64,
            r.get(n_vertex) as i64,
            r.get(n_vertex) as i64,
        ])
    };
    let mut bases = BoxAcc::new();
    let (mut done, mut escapes) = (0usize, 0u32);
    while done < total {
        let len = strip_len(&mut r, ctx, total - done)?;
        stats.strips += 1;
        let base = [abs(&mut r), abs(&mut r), abs(&mut r)];
        bases.add(base[0]);
        bases.add(base[1]);
        let dst = &mut out[done..done + len];
        done += len;
        dst[0] = base;
        let mut cur = base;
        for slot in dst[1..].iter_mut() {
            let (edge, d) = if rec <= PEEK_BITS {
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
            let (t0, t1, _) = shared_edge(&cur, edge);
            let v = if d[0] == sentinel {
                if d[1] != 0 || d[2] != 0 {
                    return Err(Fallback);
                }
                escapes += 1;
                abs(&mut r)
            } else {
                point([0, 1, 2].map(|k| t0[k] as i64 + d[k]))
            };
            cur = [t0, t1, v];
            *slot = cur;
        }
    }
    stats.new_vertices += 2 * stats.strips + total as u32;
    stats.escapes += escapes;
    finish(&r, out, bases, ctx)
}

#[cfg(test)]
pub(crate) mod tests {
    use proptest::prelude::*;

    use super::{paper_with, Kernel};
    use crate::bits::padded;
    use crate::block::{damaged_block, decode_both, BlockStats, Damaged, BLOCK_HEADER_BYTES};
    use crate::header::{test_header, Header, Profile};
    use crate::strip::{next_triangle, LatticeStrip, StripEdge, StripStep};

    /// A paper-profile header (shared with the fused decoder's tests).
    pub(crate) fn header(n_vertex: u32, offset_bits: u32) -> Header {
        test_header(Profile::Paper, 1, n_vertex, offset_bits, 4096)
    }

    /// Per strip: a seed of the base triangle and (control, offset) steps.
    pub(crate) type Spec = Vec<(u32, Vec<(bool, [i32; 3])>)>;

    /// Strips of random walks in `0 .. 2^n_vertex` (clamped, so offsets
    /// near the border change and some exceed the width: escapes).
    pub(crate) fn strips(spec: &Spec, n_vertex: u32) -> Vec<LatticeStrip> {
        let top = (1i64 << n_vertex) - 1;
        let clamp = |v: i64| v.clamp(0, top) as i32;
        spec.iter()
            .map(|(seed, steps)| {
                let s = *seed as i64;
                let a = [
                    clamp(s & top),
                    clamp((s >> 7) & top),
                    clamp((s >> 14) & top),
                ];
                let b = [clamp(a[0] as i64 + 1), a[1], a[2]];
                let c = [a[0], clamp(a[1] as i64 + 1), clamp(a[2] as i64 + 1)];
                let mut cur = [a, b, c];
                let steps = steps
                    .iter()
                    .map(|&(e, d)| {
                        let edge = if e { StripEdge::CA } else { StripEdge::BC };
                        let t0 = match edge {
                            StripEdge::BC => cur[2],
                            StripEdge::CA => cur[0],
                        };
                        let vertex = [0, 1, 2].map(|k| clamp(t0[k] as i64 + d[k] as i64));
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

    /// The kernels this machine can run (shared by every decoder's
    /// agreement tests).
    pub(crate) fn kernels() -> Vec<Kernel> {
        #[allow(unused_mut)]
        let mut k = vec![Kernel::Portable];
        #[cfg(target_arch = "x86_64")]
        if crate::fast_decode_paper_avx2::available() {
            k.push(Kernel::Avx2);
        }
        k
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(3000))]
        /// Every paper kernel (the portable one, and the AVX2 one where the
        /// CPU has it) accepts exactly the payloads the checked decoder
        /// accepts, with the same triangles and statistics, for component
        /// widths 2..=12 (both sides of the AVX2 kernel's limit of 10),
        /// coordinate widths 1..=31, strips up to 200 triangles, on encoded
        /// blocks and on the same blocks with bits flipped in the record
        /// header's box or anywhere in the payload, with a byte appended or
        /// with the payload cut short.
        #[test]
        fn every_paper_kernel_agrees_with_the_checked_decoder(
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
            // Scale the offsets so that most fit the width and some escape.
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
            if flips.is_empty() && extra.is_none() && cut.is_none() {
                prop_assert!(checked.is_some(), "an encoded block decodes");
            }
            let buf = padded(payload.to_vec());
            for k in kernels() {
                // A reused, dirty output buffer of another size, as in a
                // streaming loop.
                let mut tris = vec![[[7; 3]; 3]; spec[0].0 as usize % 300];
                let mut stats = BlockStats {
                    widths: ctx.widths,
                    payload_bytes: payload.len() as u32,
                    record_bytes: (BLOCK_HEADER_BYTES + payload.len()) as u32,
                    ..BlockStats::default()
                };
                let got = paper_with(k, n_vertex, offset_bits, &ctx, &buf, payload.len(), &mut tris, &mut stats)
                    .ok()
                    .map(|bits| {
                        stats.payload_bits = bits;
                        (tris, stats)
                    });
                prop_assert_eq!(&checked, &got, "kernel {:?}", k);
            }
        }
    }
}
