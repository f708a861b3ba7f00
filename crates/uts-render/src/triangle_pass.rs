//! The per-triangle checks of the `paper` fast path for a pass of
//! triangles whose vertices went through [`crate::vertex_pass`]: one
//! branch-free loop (SIMD, AVX-512 where the CPU has it) that gives every
//! triangle its outcome in [`crate::paper::draw`]'s order — degenerate, back
//! face, near plane, larger than a cell (Sierpinski), offscreen, missed by
//! test (7), or a hit — so that only the few hits and splits are handled one
//! by one.
//!
//! Valid for a block whose vertices all lie in the scene box and whose
//! extent and distance from the eye make the integer normal fit `i32` and
//! the back-face dot product `i64`: paper.rs checks both per block (from
//! the block's box) and otherwise takes its scalar path.

use uts_format::LatticeTriangle;

use crate::framebuffer::DEPTH_FRAC_BITS;
use crate::transform::LatticeView;
use crate::vertex_pass::{VertexOut, NEAR_Y};

/// Outcome: the plane normal is zero.
pub const DEGENERATE: u8 = 1;
/// Outcome: facing away from the eye or edge-on (with back-face culling).
pub const BACK: u8 = 2;
/// Outcome: a vertex at or behind the near plane.
pub const NEAR: u8 = 3;
/// Outcome: the pointers span two or more cells (Sierpinski path).
pub const SPLIT: u8 = 4;
/// Outcome: wholly outside the ray grid.
pub const OFFSCREEN: u8 = 5;
/// Outcome: test (7) failed.
pub const MISSED: u8 = 6;
/// Outcome: a hit at ray `(max N_Z - 1, max N_Y - 1)`.
pub const HIT: u8 = 7;

/// Classifies `tris` (with their vertex indices into `v`) into `out`, adds
/// the number of each outcome to `counts` (indexed by code), and sets bit
/// `k % 64` of `hits[k / 64]` exactly for the triangles `k` that hit or
/// split (`hits` needs `ceil(n / 64)` words; they are overwritten).
#[allow(clippy::too_many_arguments)]
pub fn run(
    view: &LatticeView,
    tris: &[LatticeTriangle],
    idx: &[[u16; 4]],
    v: &VertexOut,
    cull_back: bool,
    out: &mut [u8],
    counts: &mut [u64; 8],
    hits: &mut [u64],
) {
    #[cfg(target_arch = "x86_64")]
    {
        if crate::cpu_features::has_avx512() {
            // SAFETY: the CPU has every feature `run_avx512` is compiled
            // for (F, DQ, VL, BW), checked just above.
            unsafe { run_avx512(view, tris, idx, v, cull_back, out, counts, hits) };
            return;
        }
    }
    run_any(view, tris, idx, v, cull_back, out, counts, hits);
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx512dq,avx512vl,avx512bw")]
#[allow(clippy::too_many_arguments)]
unsafe fn run_avx512(
    view: &LatticeView,
    tris: &[LatticeTriangle],
    idx: &[[u16; 4]],
    v: &VertexOut,
    cull_back: bool,
    out: &mut [u8],
    counts: &mut [u64; 8],
    hits: &mut [u64],
) {
    run_any(view, tris, idx, v, cull_back, out, counts, hits);
}

#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn run_any(
    view: &LatticeView,
    tris: &[LatticeTriangle],
    idx: &[[u16; 4]],
    v: &VertexOut,
    cull_back: bool,
    out: &mut [u8],
    counts: &mut [u64; 8],
    hits: &mut [u64],
) {
    let n = tris.len().min(idx.len());
    let tris = &tris[..n];
    let nzy = &v.nzy[..];
    classify::<false>(
        view,
        &idx[..n],
        nzy,
        |k, _| tris[k],
        |_, [ia, ib, ic]| [nzy[ia], nzy[ib], nzy[ic]],
        cull_back,
        out,
        counts,
        hits,
        &mut [],
    );
}

/// [`run`] for triangles given as indices into a vertex list whose
/// coordinates are the columns `xy` (`x | y << 32`, as `u32`s: one 64-bit
/// gather for both) and `z`, and whose pointer words are `nzy` (all three
/// as long). Indices must be below `nzy.len()` for the result to mean
/// anything (larger ones read its last entry).
#[allow(clippy::too_many_arguments)]
pub fn run_indexed(
    view: &LatticeView,
    xy: &[u64],
    z: &[i32],
    idx: &[[u16; 4]],
    nzy: &[u64],
    cull_back: bool,
    out: &mut [u8],
    counts: &mut [u64; 8],
    hits: &mut [u64],
) {
    #[cfg(target_arch = "x86_64")]
    {
        if crate::cpu_features::has_avx512() {
            // SAFETY: the CPU has every feature `run_indexed_avx512` is
            // compiled for (F, DQ, VL, BW), checked just above.
            unsafe { run_indexed_avx512(view, xy, z, idx, nzy, cull_back, out, counts, hits) };
            return;
        }
    }
    run_indexed_any(view, xy, z, idx, nzy, cull_back, out, counts, hits);
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx512dq,avx512vl,avx512bw")]
#[allow(clippy::too_many_arguments)]
unsafe fn run_indexed_avx512(
    view: &LatticeView,
    xy: &[u64],
    z: &[i32],
    idx: &[[u16; 4]],
    nzy: &[u64],
    cull_back: bool,
    out: &mut [u8],
    counts: &mut [u64; 8],
    hits: &mut [u64],
) {
    run_indexed_any(view, xy, z, idx, nzy, cull_back, out, counts, hits);
}

#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn run_indexed_any(
    view: &LatticeView,
    xy: &[u64],
    z: &[i32],
    idx: &[[u16; 4]],
    nzy: &[u64],
    cull_back: bool,
    out: &mut [u8],
    counts: &mut [u64; 8],
    hits: &mut [u64],
) {
    let (xy, z) = (&xy[..nzy.len()], &z[..nzy.len()]);
    classify::<false>(
        view,
        idx,
        nzy,
        #[inline(always)]
        |_, [ia, ib, ic]| {
            let (a, b, c) = (xy[ia], xy[ib], xy[ic]);
            [
                [a as u32 as i32, (a >> 32) as u32 as i32, z[ia]],
                [b as u32 as i32, (b >> 32) as u32 as i32, z[ib]],
                [c as u32 as i32, (c >> 32) as u32 as i32, z[ic]],
            ]
        },
        |_, [ia, ib, ic]| [nzy[ia], nzy[ib], nzy[ic]],
        cull_back,
        out,
        counts,
        hits,
        &mut [],
    );
}

/// [`run_indexed`] for triangles whose corner 2 is vertex `off + k` (the
/// `k`-th triangle's), with the vertices' points given as
/// [`crate::vertex_pass::pack_rel`] words relative to `lo` (`pk`, as long
/// as `nzy`): corner 2 and its pointer word are read in order
/// (contiguous loads), corners 0 and 1 gathered, one gather for the point
/// and one for the pointer word each: 4 gathers per 8 triangles. The same
/// outcomes as [`run_indexed`] wherever `idx[k][2] == off + k` for every
/// `k` (otherwise corner 2 is still vertex `off + k`); also each
/// triangle's ray, `(max N_Z - 1) | (max N_Y - 1) << 32`, into `cr`.
/// Outcomes are written for the first `min(idx.len(), out.len(),
/// nzy.len() - off)` triangles (property-tested through paper_strips.rs).
#[allow(clippy::too_many_arguments)]
pub fn run_indexed_seq(
    view: &LatticeView,
    pk: &[u64],
    lo: [i32; 3],
    idx: &[[u16; 4]],
    nzy: &[u64],
    off: usize,
    cull_back: bool,
    out: &mut [u8],
    counts: &mut [u64; 8],
    hits: &mut [u64],
    cr: &mut [u64],
) {
    #[cfg(target_arch = "x86_64")]
    {
        if crate::cpu_features::has_avx512() {
            // SAFETY: the CPU has every feature `run_indexed_seq_avx512`
            // is compiled for (F, DQ, VL, BW), checked just above.
            unsafe {
                run_indexed_seq_avx512(
                    view, pk, lo, idx, nzy, off, cull_back, out, counts, hits, cr,
                )
            };
            return;
        }
    }
    run_indexed_seq_any(
        view, pk, lo, idx, nzy, off, cull_back, out, counts, hits, cr,
    );
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx512dq,avx512vl,avx512bw")]
#[allow(clippy::too_many_arguments)]
unsafe fn run_indexed_seq_avx512(
    view: &LatticeView,
    pk: &[u64],
    lo: [i32; 3],
    idx: &[[u16; 4]],
    nzy: &[u64],
    off: usize,
    cull_back: bool,
    out: &mut [u8],
    counts: &mut [u64; 8],
    hits: &mut [u64],
    cr: &mut [u64],
) {
    run_indexed_seq_any(
        view, pk, lo, idx, nzy, off, cull_back, out, counts, hits, cr,
    );
}

#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn run_indexed_seq_any(
    view: &LatticeView,
    pk: &[u64],
    lo: [i32; 3],
    idx: &[[u16; 4]],
    nzy: &[u64],
    off: usize,
    cull_back: bool,
    out: &mut [u8],
    counts: &mut [u64; 8],
    hits: &mut [u64],
    cr: &mut [u64],
) {
    use crate::vertex_pass::unpack_rel;
    let len = nzy.len();
    let pk = &pk[..len.min(pk.len())];
    let len = pk.len();
    let nzy = &nzy[..len];
    let off = off.min(len);
    let n = idx.len().min(out.len()).min(len - off);
    let (cpk, cp) = (&pk[off..off + n], &nzy[off..off + n]);
    classify::<true>(
        view,
        &idx[..n],
        nzy,
        #[inline(always)]
        |k, [ia, ib, _]| {
            [
                unpack_rel(pk[ia], lo),
                unpack_rel(pk[ib], lo),
                unpack_rel(cpk[k], lo),
            ]
        },
        |k, [ia, ib, _]| [nzy[ia], nzy[ib], cp[k]],
        cull_back,
        &mut out[..n],
        counts,
        hits,
        cr,
    );
}

/// The body of [`run`] and [`run_indexed`]: triangle `k`'s corners are
/// `tri(k, [ia, ib, ic])` (its indices, each at most `nzy.len() - 1`).
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn classify<const CR: bool>(
    view: &LatticeView,
    idx: &[[u16; 4]],
    nzy: &[u64],
    tri: impl Fn(usize, [usize; 3]) -> LatticeTriangle,
    ptrs: impl Fn(usize, [usize; 3]) -> [u64; 3],
    cull_back: bool,
    out: &mut [u8],
    counts: &mut [u64; 8],
    hits: &mut [u64],
    cr: &mut [u64],
) {
    let n = idx.len().min(out.len());
    let Some(last) = nzy.len().checked_sub(1) else {
        hits.iter_mut().for_each(|w| *w = 0);
        return;
    };
    // With `CR`, every triangle's pointer-word maximum less one (a hit's
    // ray, `col | row << 32`) into `cr`.
    let cr = if CR { &mut cr[..n] } else { cr };
    let (w, h) = (view.width as i32, view.height as i32);
    let hi = view.h_i;
    let hf = view.h_frac_fx;
    for k in 0..n {
        let [ia, ib, ic, _] = idx[k].map(|i| (i as usize).min(last));
        let t = &tri(k, [ia, ib, ic]);
        // Both pointers and the near flag in one word per corner.
        let [pa, pb, pc] = ptrs(k, [ia, ib, ic]);
        let (za, zb, zc) = (pa as u32 as i32, pb as u32 as i32, pc as u32 as i32);
        let (ya, yb, yc) = ((pa >> 32) as i32, (pb >> 32) as i32, (pc >> 32) as i32);
        let u = [
            t[1][0].wrapping_sub(t[0][0]),
            t[1][1].wrapping_sub(t[0][1]),
            t[1][2].wrapping_sub(t[0][2]),
        ];
        let s = [
            t[2][0].wrapping_sub(t[0][0]),
            t[2][1].wrapping_sub(t[0][1]),
            t[2][2].wrapping_sub(t[0][2]),
        ];
        let m = |a: i32, b: i32| a.wrapping_mul(b);
        let n0 = m(u[1], s[2]).wrapping_sub(m(u[2], s[1]));
        let n1 = m(u[2], s[0]).wrapping_sub(m(u[0], s[2]));
        let n2 = m(u[0], s[1]).wrapping_sub(m(u[1], s[0]));
        let r = |a: usize| ((t[0][a] as i64).wrapping_sub(hi[a]) << DEPTH_FRAC_BITS) - hf[a];
        let dot = (n0 as i64)
            .wrapping_mul(r(0))
            .wrapping_add((n1 as i64).wrapping_mul(r(1)))
            .wrapping_add((n2 as i64).wrapping_mul(r(2)));
        let degenerate = (n0 | n1 | n2) == 0;
        let away = cull_back & (dot >= 0);
        let near = (ya == NEAR_Y) | (yb == NEAR_Y) | (yc == NEAR_Y);
        let zmin = za.min(zb).min(zc);
        let zmax = za.max(zb).max(zc);
        let ymin = ya.min(yb).min(yc);
        let ymax = ya.max(yb).max(yc);
        let split = (zmax - zmin >= 2) | (ymax - ymin >= 2);
        let fail7 = (zmin == zmax) | (ymin == ymax);
        let off = (zmax <= 0) | (zmin >= w) | (ymax <= 0) | (ymin >= h);
        let col_off = (zmax < 1) | (zmax > w) | (ymax < 1) | (ymax > h);
        let o7 = if fail7 {
            if off {
                OFFSCREEN
            } else {
                MISSED
            }
        } else if col_off {
            OFFSCREEN
        } else {
            HIT
        };
        let o = if degenerate {
            DEGENERATE
        } else if away {
            BACK
        } else if near {
            NEAR
        } else if split {
            SPLIT
        } else {
            o7
        };
        out[k] = o;
        if CR {
            cr[k] =
                (zmax.wrapping_sub(1) as u32 as u64) | ((ymax.wrapping_sub(1) as u32 as u64) << 32);
        }
    }
    // The counts and the hit mask in the same (SIMD-compiled) function:
    // byte compares, eight or 64 outcomes at a time.
    let out = &out[..n];
    for code in [DEGENERATE, BACK, NEAR, SPLIT, OFFSCREEN, MISSED, HIT] {
        counts[code as usize] += out.iter().filter(|&&x| x == code).count() as u64;
    }
    for (chunk, word) in out.chunks(64).zip(hits.iter_mut()) {
        let mut bits = 0u64;
        for (j, &x) in chunk.iter().enumerate() {
            bits |= (((x == HIT) | (x == SPLIT)) as u64) << j;
        }
        *word = bits;
    }
}
