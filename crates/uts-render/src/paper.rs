//! The article's renderer, stages 1-4 (method.md §6), in integer arithmetic.
//!
//! - Stage 1 (transform.rs): per vertex, `z'`, `y'`, `e'` (the signed
//!   distances to the planes `Pz`, `Py` and the eye plane, in fixed point) and
//!   the position pointers (5), (6) `N_Z = ceil(u - 1/2)`, `N_Y = ceil(v - 1/2)`
//!   with `u = dz / l + W/2`, `l = e / f` the sample size at the vertex's
//!   depth. Cell `N` spans `(N - 1/2, N + 1/2]` in samples from the left
//!   (top) edge; its borders are the ray lines `N - 1` and `N`.
//! - Stage 2: the intersection test (7): the pointers differ in both axes;
//!   then the triangle's extent contains the ray lines `min N .. max N - 1`,
//!   and the hit ray (8) is column `max N_Z - 1`, row `max N_Y - 1`.
//! - Stage 3: the hit is put at the distance of the vertex nearest the screen
//!   (smallest `e'`), (9)-(10): `t^2 = |V_m - h|^2`, integer squares only (the
//!   square root is not needed for the depth test); the normal is the plane
//!   normal (triangle.rs).
//! - Stage 4: the word `depth_key(t^2) << 24 | normal_code` goes to the ray
//!   with an atomic minimum (framebuffer.rs).
//!
//! Test (7) is a bounding-box test: a thin triangle whose box straddles a ray
//! it does not contain still writes that ray (a spill, measured by
//! compare.rs). A triangle crossing two or more ray lines in an axis is split
//! by Sierpinski subdivision (sierpinski.rs), which the renderer applies to
//! every triangle before test (7); with `max_depth = 0` only the ray of (8)
//! is written (holes, measured).

use uts_format::{LatticePoint, LatticeTriangle};

use crate::counters::Counters;
use crate::framebuffer::{depth_key_of, FrameBuffer, DEPTH_FRAC_BITS};
use crate::normal_code;
use crate::options::{FaceCulling, Subdivision};
use crate::sierpinski::{self, Vp};
use crate::transform::{LatticeBox, LatticeView, VertexFx};
use crate::triangle::{plane_normal, plane_normal_small, prepare};
use crate::triangle_pass;
use crate::vertex_pass::{self, VertexIn, VertexOut};

/// Draws one triangle with stages 1-4 (and subdivision where it is too large).
#[inline]
pub fn draw(
    view: &LatticeView,
    fb: &FrameBuffer,
    t: &LatticeTriangle,
    culling: FaceCulling,
    subdivision: Subdivision,
    c: &mut Counters,
) {
    if let Some(p) = prepare(view, t, culling, c) {
        let v = [
            Vp::new(view, p.v[0]),
            Vp::new(view, p.v[1]),
            Vp::new(view, p.v[2]),
        ];
        sierpinski::stages_2_to_4(view, fb, &v, p.code, 0, subdivision.max_depth, c);
    }
}

/// The back-face test `n . (V1 - h) >= 0` (true: facing away or edge-on),
/// in `i64` when the operands are small enough (the usual case: UTS edges
/// are a few lattice steps), else in `i128`; the same sign either way.
#[inline(always)]
fn faces_away(n: &[i64; 3], r: &[i64; 3]) -> bool {
    let nb = n[0].abs() | n[1].abs() | n[2].abs();
    let rb = r[0].abs() | r[1].abs() | r[2].abs();
    if nb < 1 << 21 && rb < 1 << 40 {
        n[0] * r[0] + n[1] * r[1] + n[2] * r[2] >= 0
    } else {
        n[0] as i128 * r[0] as i128 + n[1] as i128 * r[1] as i128 + n[2] as i128 * r[2] as i128 >= 0
    }
}

/// Draws a slice of triangles on the calling thread: the same frame-buffer
/// writes and the same counters as [`draw`] on each triangle, faster (see
/// [`draw_block`]; without a known box every per-triangle check is made).
pub fn draw_all(
    view: &LatticeView,
    fb: &FrameBuffer,
    tris: &[LatticeTriangle],
    culling: FaceCulling,
    subdivision: Subdivision,
    c: &mut Counters,
) {
    kernel::<false, false>(view, fb, tris, culling, subdivision, c);
}

/// [`draw_all`] for a block whose vertices all lie in `bbox` (a decoded
/// block's exact box): when the box lies in the scene box the per-vertex
/// range checks are skipped, and when its extent and its distance from the
/// eye are small enough that the plane normal fits `i32` and the back-face
/// dot product `i64` (checked per block from the box: `|n_i| <= 2 ext^2 <
/// 2^31`, `3 |n| |q - h| 2^8 < 2^62`), every triangle's checks run at once
/// in SIMD ([`crate::triangle_pass`]). Same writes and counters as [`draw`]
/// either way.
pub fn draw_block(
    view: &LatticeView,
    fb: &FrameBuffer,
    tris: &[LatticeTriangle],
    bbox: &LatticeBox,
    culling: FaceCulling,
    subdivision: Subdivision,
    c: &mut Counters,
) {
    match block_class(view, bbox) {
        (true, true) => kernel::<true, true>(view, fb, tris, culling, subdivision, c),
        (true, false) => kernel::<true, false>(view, fb, tris, culling, subdivision, c),
        _ => kernel::<false, false>(view, fb, tris, culling, subdivision, c),
    }
}

/// Whether a block with vertices in `bbox` lies in the scene box
/// (`inside`), and whether its plane normals fit `i32` and its back-face
/// dot products `i64` (`small`); see [`draw_block`].
pub(crate) fn block_class(view: &LatticeView, bbox: &LatticeBox) -> (bool, bool) {
    let inside = view.scene.contains_box(bbox);
    let ext = (0..3)
        .map(|a| bbox.max[a] as i64 - bbox.min[a] as i64)
        .max()
        .unwrap_or(0);
    // |n_i| <= 2 ext^2 (a cross product of edges within the box) must fit
    // `i32`, and |n . r| <= 3 |n| |r| with |r| < (offset + 1) 2^8 `i64`.
    let n_bound = 2.0 * (ext as f64).powi(2);
    let r_bound = (view.max_offset_lsb(bbox) + 1) as f64 * (1u64 << DEPTH_FRAC_BITS) as f64;
    let small = n_bound < (1u64 << 31) as f64 && 3.0 * n_bound * r_bound < (1u64 << 62) as f64;
    (inside, small)
}

/// How `t` continues the strip of `prev`: `(bc, ca)`, `bc` when `t = [c,
/// b, _]` and `ca` when `t = [a, c, _]` for `prev = [a, b, c]` (both when
/// `prev` repeats a corner so that both hold).
#[inline(always)]
fn strip_links(prev: &LatticeTriangle, t: &LatticeTriangle) -> (bool, bool) {
    #[cfg(target_arch = "x86_64")]
    {
        strip_links_sse2(prev, t)
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        strip_links_portable(prev, t)
    }
}

/// [`strip_links`] by comparing lattice points one by one (any target).
#[inline(always)]
#[cfg_attr(target_arch = "x86_64", allow(dead_code))]
fn strip_links_portable(prev: &LatticeTriangle, t: &LatticeTriangle) -> (bool, bool) {
    (
        same(&t[0], &prev[2]) & same(&t[1], &prev[1]),
        same(&t[0], &prev[0]) & same(&t[1], &prev[2]),
    )
}

/// [`strip_links`] in SSE2 (part of every x86-64 CPU): a triangle's
/// corners 0, 1 and 2 are three 16-byte loads at bytes 0, 12 and 20 (the
/// last shuffled into place), each pair of corners compared in one
/// instruction, lanes 0-2 read by one mask.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
fn strip_links_sse2(prev: &LatticeTriangle, t: &LatticeTriangle) -> (bool, bool) {
    use std::arch::x86_64::*;
    const _: () = assert!(std::mem::size_of::<LatticeTriangle>() == 36);
    // SAFETY: every load reads 16 bytes at offset 0, 12 or 20 of a 36-byte
    // triangle (unaligned loads; SSE2 is in the x86-64 baseline).
    unsafe {
        let at = |x: &LatticeTriangle, o: usize| {
            _mm_loadu_si128((x as *const LatticeTriangle).cast::<u8>().add(o).cast())
        };
        let (t0, t1) = (at(t, 0), at(t, 12));
        let (p0, p1) = (at(prev, 0), at(prev, 12));
        // Bytes 20..36 are [z1, x2, y2, z2]; lanes 1, 2, 3 to 0, 1, 2.
        let p2 = _mm_shuffle_epi32::<0b00_11_10_01>(at(prev, 20));
        let lanes = |a: __m128i, b: __m128i| {
            _mm_movemask_ps(_mm_castsi128_ps(_mm_and_si128(a, b))) & 7 == 7
        };
        (
            lanes(_mm_cmpeq_epi32(t0, p2), _mm_cmpeq_epi32(t1, p1)),
            lanes(_mm_cmpeq_epi32(t0, p0), _mm_cmpeq_epi32(t1, p2)),
        )
    }
}

/// Lists corner 2 of `t` as vertex `i` of `vin` (one 16-byte load,
/// shuffle and store on x86-64; lane 3 holds corner 1's z, never read).
#[inline(always)]
fn put_corner2(vin: &mut VertexIn, i: usize, t: &LatticeTriangle) {
    let slot = &mut vin.p[i & (vertex_pass::MAX_VERTICES - 1)];
    #[cfg(target_arch = "x86_64")]
    {
        use std::arch::x86_64::*;
        // SAFETY: a 16-byte load at byte 20 of a 36-byte triangle and a
        // 16-byte store into a `[i32; 4]` (unaligned forms; SSE2 is in the
        // x86-64 baseline).
        unsafe {
            let v = _mm_loadu_si128((t as *const LatticeTriangle).cast::<u8>().add(20).cast());
            _mm_storeu_si128(
                slot.as_mut_ptr().cast(),
                _mm_shuffle_epi32::<0b00_11_10_01>(v),
            );
        }
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        *slot = [t[2][0], t[2][1], t[2][2], 0];
    }
}

/// Two lattice points equal, compared as one 64-bit and one 32-bit word.
#[inline(always)]
fn same(p: &LatticePoint, q: &LatticePoint) -> bool {
    let w = |x: &LatticePoint| ((x[0] as u32 as u64) | ((x[1] as u32 as u64) << 32), x[2]);
    w(p) == w(q)
}

/// Triangles per pass of the fast path (their vertices fit one
/// [`vertex_pass`] run).
const PASS_TRIANGLES: usize = vertex_pass::MAX_VERTICES / 3;

/// The fast path's per-thread buffers (about 30 KB, in L1), kept between
/// calls so that a block costs no allocation or clearing.
struct Scratch {
    vin: VertexIn,
    vout: VertexOut,
    idx: [[u16; 4]; PASS_TRIANGLES],
    outcome: [u8; PASS_TRIANGLES],
}

thread_local! {
    static SCRATCH: std::cell::RefCell<Box<Scratch>> = std::cell::RefCell::new(Box::new(Scratch {
        vin: VertexIn::default(),
        vout: VertexOut::default(),
        idx: [[0; 4]; PASS_TRIANGLES],
        outcome: [0; PASS_TRIANGLES],
    }));
}

/// A split triangle's vertex for the Sierpinski path from the vertex
/// pass's values (the same `z'`, `y'`, `e'`); its pointers are exact unless
/// clamped, and then recomputed.
#[inline(always)]
fn split_vertex(view: &LatticeView, v: &VertexOut, i: usize, q: &LatticePoint) -> Vp {
    split_vertex_of(view, [v.z[i], v.y[i], v.e[i]], (v.nz[i], v.ny[i]), q)
}

/// [`split_vertex`] from the values themselves: `[z', y', e']` and the
/// (clamped) pointers of lattice point `q`.
#[inline(always)]
pub(crate) fn split_vertex_of(
    view: &LatticeView,
    [z, y, e]: [i64; 3],
    (nz, ny): (i32, i32),
    q: &LatticePoint,
) -> Vp {
    const C: i32 = 1 << 30;
    let fx = VertexFx {
        z,
        y,
        e,
        r: view.relative(q),
    };
    if nz.abs() < C && ny.abs() < C {
        Vp {
            v: fx,
            n: (nz as i64, ny as i64),
        }
    } else {
        Vp::new(view, fx)
    }
}

/// The fast path of stages 1-4 (see [`draw_block`]). `INSIDE`: every
/// vertex is known to lie in the scene box; `SMALL`: the normal and the
/// back-face dot product fit `i64`.
///
/// Per pass of up to [`PASS_TRIANGLES`] triangles:
/// 1. the vertex list: in strip order (the decoder's) a triangle shares two
///    corners with its predecessor (`[c, b, v]` or `[a, c, v]`, strip.rs of
///    uts-format), recognised by comparing lattice points without a
///    branch, so a strip adds one vertex per triangle;
/// 2. stage 1 and the pointers of every listed vertex at once
///    ([`vertex_pass`], SIMD);
/// 3. per triangle, the checks in [`draw`]'s order from the listed values:
///    range, degenerate and back face (the normal in `i64` when `SMALL`),
///    near plane, then test (7) and the write; the normal's payload code is
///    encoded only for triangles that write or split. Triangles whose
///    pointers span two or more cells take the Sierpinski path.
#[inline(always)]
fn kernel<const INSIDE: bool, const SMALL: bool>(
    view: &LatticeView,
    fb: &FrameBuffer,
    tris: &[LatticeTriangle],
    culling: FaceCulling,
    subdivision: Subdivision,
    c: &mut Counters,
) {
    SCRATCH.with(|s| match s.try_borrow_mut() {
        Ok(mut s) => {
            kernel_dispatch::<INSIDE, SMALL>(&mut s, view, fb, tris, culling, subdivision, c)
        }
        // Re-entered on this thread (cannot happen today): fresh buffers.
        Err(_) => {
            let mut s = Box::new(Scratch {
                vin: VertexIn::default(),
                vout: VertexOut::default(),
                idx: [[0; 4]; PASS_TRIANGLES],
                outcome: [0; PASS_TRIANGLES],
            });
            kernel_in::<INSIDE, SMALL>(&mut s, view, fb, tris, culling, subdivision, c)
        }
    })
}

/// [`kernel_in`] compiled for AVX-512 (with BMI and LZCNT, which every
/// AVX-512 CPU has) where the CPU has it, so that the scalar parts around
/// the SIMD passes get the wider instruction set too; the generic build
/// elsewhere. Same results either way.
#[inline(always)]
fn kernel_dispatch<const INSIDE: bool, const SMALL: bool>(
    s: &mut Scratch,
    view: &LatticeView,
    fb: &FrameBuffer,
    tris: &[LatticeTriangle],
    culling: FaceCulling,
    subdivision: Subdivision,
    c: &mut Counters,
) {
    #[cfg(target_arch = "x86_64")]
    {
        if crate::cpu_features::has_avx512_bmi() {
            // SAFETY: the CPU has every feature `kernel_avx512` is compiled
            // for, checked just above.
            unsafe { kernel_avx512::<INSIDE, SMALL>(s, view, fb, tris, culling, subdivision, c) };
            return;
        }
    }
    kernel_in::<INSIDE, SMALL>(s, view, fb, tris, culling, subdivision, c)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx512dq,avx512vl,avx512bw,bmi1,bmi2,lzcnt,popcnt")]
unsafe fn kernel_avx512<const INSIDE: bool, const SMALL: bool>(
    s: &mut Scratch,
    view: &LatticeView,
    fb: &FrameBuffer,
    tris: &[LatticeTriangle],
    culling: FaceCulling,
    subdivision: Subdivision,
    c: &mut Counters,
) {
    kernel_in::<INSIDE, SMALL>(s, view, fb, tris, culling, subdivision, c)
}

#[inline(always)]
fn kernel_in<const INSIDE: bool, const SMALL: bool>(
    s: &mut Scratch,
    view: &LatticeView,
    fb: &FrameBuffer,
    tris: &[LatticeTriangle],
    culling: FaceCulling,
    subdivision: Subdivision,
    c: &mut Counters,
) {
    let cull_back = culling == FaceCulling::Back;
    let (w, h) = (view.width as i32, view.height as i32);
    let Scratch {
        vin,
        vout,
        idx,
        outcome,
    } = s;
    for pass in tris.chunks(PASS_TRIANGLES) {
        // 1. The vertex list.
        let nv = vertex_list(pass, vin, idx);
        // 2. Stage 1 and the pointers of the listed vertices.
        vertex_pass::run::<INSIDE>(view, vin, nv, vout);
        if INSIDE && SMALL {
            // 3. Every triangle's outcome at once, then the hits and splits.
            let len = pass.len();
            let mut counts = [0u64; 8];
            let mut hits = [0u64; PASS_TRIANGLES.div_ceil(64)];
            triangle_pass::run(
                view,
                pass,
                &idx[..len],
                vout,
                cull_back,
                &mut outcome[..len],
                &mut counts,
                &mut hits,
            );
            let o = &outcome[..len];
            c.degenerate += counts[triangle_pass::DEGENERATE as usize];
            c.back_culled += counts[triangle_pass::BACK as usize];
            c.near_culled += counts[triangle_pass::NEAR as usize];
            c.offscreen += counts[triangle_pass::OFFSCREEN as usize];
            c.missed += counts[triangle_pass::MISSED as usize];
            // The hits and splits, by the pass's bit mask.
            for (ci, &word) in hits.iter().enumerate() {
                let mut bits = word;
                while bits != 0 {
                    let k = ci * 64 + bits.trailing_zeros() as usize;
                    bits &= bits - 1;
                    let t = &pass[k];
                    if o[k] == triangle_pass::SPLIT {
                        let code = normal_code::encode_i64(plane_normal(t));
                        let [ia, ib, ic, _] = idx[k];
                        let v = [
                            split_vertex(view, vout, ia as usize, &t[0]),
                            split_vertex(view, vout, ib as usize, &t[1]),
                            split_vertex(view, vout, ic as usize, &t[2]),
                        ];
                        sierpinski::stages_2_to_4(view, fb, &v, code, 0, subdivision.max_depth, c);
                        continue;
                    }
                    let [ia, ib, ic, _] =
                        idx[k].map(|i| i as usize & (vertex_pass::MAX_VERTICES - 1));
                    let (ea, eb, ec) = (vout.e[ia], vout.e[ib], vout.e[ic]);
                    let col = vout.nz[ia].max(vout.nz[ib]).max(vout.nz[ic]) - 1;
                    let row = vout.ny[ia].max(vout.ny[ib]).max(vout.ny[ic]) - 1;
                    let m = nearest_corner(ea, eb, ec);
                    let key = depth_key_of(&view.relative(&t[m]));
                    fb.write_min_lazy(col as u32, row as u32, key, || {
                        normal_code::encode_i64(plane_normal(t))
                    });
                    c.writes += 1;
                }
            }
            continue;
        }
        // 3. Per triangle.
        for (k, t) in pass.iter().enumerate() {
            let [ia, ib, ic, _] = idx[k].map(|i| i as usize);
            let (ea, eb, ec) = (vout.e[ia], vout.e[ib], vout.e[ic]);
            if !INSIDE && ((ea == i64::MIN) | (eb == i64::MIN) | (ec == i64::MIN)) {
                c.out_of_range += 1;
                continue;
            }
            let n = if SMALL {
                plane_normal_small(t)
            } else {
                plane_normal(t)
            };
            if (n[0] | n[1] | n[2]) == 0 {
                c.degenerate += 1;
                continue;
            }
            if cull_back {
                let r = view.relative(&t[0]);
                let away = if SMALL {
                    n[0] * r[0] + n[1] * r[1] + n[2] * r[2] >= 0
                } else {
                    faces_away(&n, &r)
                };
                if away {
                    c.back_culled += 1;
                    continue;
                }
            }
            if (ea <= view.e_near) | (eb <= view.e_near) | (ec <= view.e_near) {
                c.near_culled += 1;
                continue;
            }
            let (za, zb, zc) = (vout.nz[ia], vout.nz[ib], vout.nz[ic]);
            let (ya, yb, yc) = (vout.ny[ia], vout.ny[ib], vout.ny[ic]);
            let zmin = za.min(zb).min(zc);
            let zmax = za.max(zb).max(zc);
            let ymin = ya.min(yb).min(yc);
            let ymax = ya.max(yb).max(yc);
            if (zmax - zmin >= 2) | (ymax - ymin >= 2) {
                // Larger than a cell: the Sierpinski path, from exact values.
                let v = [
                    Vp::new(view, view.vertex(&t[0])),
                    Vp::new(view, view.vertex(&t[1])),
                    Vp::new(view, view.vertex(&t[2])),
                ];
                let code = normal_code::encode_i64(n);
                sierpinski::stages_2_to_4(view, fb, &v, code, 0, subdivision.max_depth, c);
                continue;
            }
            // Test (7): pointers differ in both axes; the most common
            // outcome is checked first (it counts the same: a triangle that
            // misses and is also offscreen is counted offscreen, as in `draw`).
            if (zmin == zmax) | (ymin == ymax) {
                if (zmax <= 0) | (zmin >= w) | (ymax <= 0) | (ymin >= h) {
                    c.offscreen += 1;
                } else {
                    c.missed += 1;
                }
                continue;
            }
            // Hit index (8); the extent spans exactly one ray line per axis.
            let col = zmax - 1;
            let row = ymax - 1;
            if (col < 0) | (col >= w) | (row < 0) | (row >= h) {
                c.offscreen += 1;
                continue;
            }
            // Stage 3: the vertex nearest the screen (the same tie rule as
            // sierpinski.rs), (9)-(10).
            let m = nearest_corner(ea, eb, ec);
            let key = depth_key_of(&view.relative(&t[m]));
            fb.write_min_lazy(col as u32, row as u32, key, || normal_code::encode_i64(n));
            c.writes += 1;
        }
    }
}

/// Step 1 of the fast path: lists the vertices of `pass` (at most
/// [`PASS_TRIANGLES`] triangles) in `vin` and their indices in `idx`;
/// returns the number listed. In strip order (the decoder's) a triangle
/// shares two corners with its predecessor (`[c, b, v]` or `[a, c, v]`,
/// strip.rs of uts-format), recognised by comparing lattice points, and
/// then adds one vertex; any other triangle adds its three corners. The
/// rare restart is the branch, so a continuing triangle costs one vertex's
/// stores and one index store.
#[inline(always)]
fn vertex_list(
    pass: &[LatticeTriangle],
    vin: &mut VertexIn,
    idx: &mut [[u16; 4]; PASS_TRIANGLES],
) -> usize {
    let n = pass.len().min(PASS_TRIANGLES);
    if n == 0 {
        return 0;
    }
    let put = |vin: &mut VertexIn, i: usize, q: &LatticePoint| {
        vin.p[i & (vertex_pass::MAX_VERTICES - 1)] = [q[0], q[1], q[2], 0];
    };
    let t = &pass[0];
    put(vin, 0, &t[0]);
    put(vin, 1, &t[1]);
    put(vin, 2, &t[2]);
    let mut pi = [0u16, 1, 2, 0];
    idx[0] = pi;
    let mut nv = 3usize;
    for k in 1..n {
        let (prev, t) = (&pass[k - 1], &pass[k]);
        let (bc, ca) = strip_links(prev, t);
        if bc | ca {
            let (ia, ib) = if bc { (pi[2], pi[1]) } else { (pi[0], pi[2]) };
            pi = [ia, ib, nv as u16, 0];
            put_corner2(vin, nv, t);
            nv += 1;
        } else {
            put(vin, nv, &t[0]);
            put(vin, nv + 1, &t[1]);
            put(vin, nv + 2, &t[2]);
            pi = [nv as u16, nv as u16 + 1, nv as u16 + 2, 0];
            nv += 3;
        }
        idx[k] = pi;
    }
    nv
}

/// Stage 3's vertex nearest the screen (smallest `e`), with the tie rule of
/// `sierpinski.rs`: the first of equal values, corner 2 before corner 1.
#[inline(always)]
pub(crate) fn nearest_corner(ea: i64, eb: i64, ec: i64) -> usize {
    if ea <= eb {
        if ea <= ec {
            0
        } else {
            2
        }
    } else if eb <= ec {
        1
    } else {
        2
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::camera::Camera;
    use glam::DVec3;
    use proptest::prelude::*;
    use uts_format::strip::{next_triangle, StripEdge};
    use uts_format::Lattice;

    /// Strips as the decoder emits them: a random walk of new vertices
    /// around `centre`, each step `[c, b, v]` or `[a, c, v]`, restarted now
    /// and then (and sometimes degenerate or repeated).
    fn strips(seed: u64, n: usize, centre: [i32; 3], step: i32) -> Vec<LatticeTriangle> {
        let mut w = crate::test_walk::Walk::new(seed, centre, step);
        let mut out = Vec::with_capacity(n);
        let mut t = [w.next_point(), w.next_point(), w.next_point()];
        for _ in 0..n {
            out.push(t);
            let r = w.rnd() % 16;
            t = if r == 0 {
                [w.next_point(), w.next_point(), w.next_point()]
            } else if r == 1 {
                t // a repeated triangle
            } else {
                let e = if w.rnd() & 1 == 0 {
                    StripEdge::BC
                } else {
                    StripEdge::CA
                };
                let v = if r == 2 { t[0] } else { w.next_point() };
                next_triangle(&t, e, v)
            };
        }
        out
    }

    fn run(
        view: &LatticeView,
        tris: &[LatticeTriangle],
        culling: FaceCulling,
        sub: Subdivision,
        how: u8,
    ) -> (Vec<u64>, Counters) {
        let fb = FrameBuffer::new(view.width as u32, view.height as u32);
        let mut c = Counters::default();
        match how {
            0 => tris
                .iter()
                .for_each(|t| draw(view, &fb, t, culling, sub, &mut c)),
            1 => draw_all(view, &fb, tris, culling, sub, &mut c),
            _ => {
                let b = LatticeBox::around(tris).unwrap();
                draw_block(view, &fb, tris, &b, culling, sub, &mut c)
            }
        }
        (fb.words(), c)
    }

    proptest! {
        /// Both forms of the strip test agree, on triangles that share
        /// corners (equal in some coordinates only, too) with their
        /// predecessor.
        #[test]
        fn strip_links_agree(v in proptest::collection::vec(proptest::array::uniform3(0i32..3), 6), pick in proptest::collection::vec(0usize..6, 6)) {
            let p = |i: usize| v[pick[i]];
            let prev = [p(0), p(1), p(2)];
            let t = [p(3), p(4), p(5)];
            prop_assert_eq!(strip_links(&prev, &t), strip_links_portable(&prev, &t));
            let want = (t[0] == prev[2] && t[1] == prev[1], t[0] == prev[0] && t[1] == prev[2]);
            prop_assert_eq!(strip_links_portable(&prev, &t), want);
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(48))]
        /// The fast paths write the same frame buffer and count the same
        /// outcomes as stages 1-4 triangle by triangle, for strips seen
        /// from anywhere (inside, behind, across the near plane, off
        /// screen), with small and large triangles, a scene box that cuts
        /// some vertices off, both cullings, supersampling and even and odd
        /// frame sizes.
        #[test]
        fn fast_paths_equal_the_per_triangle_stages(
            seed in any::<u64>(),
            eye in proptest::array::uniform3(-3.0f64..3.0),
            look in proptest::array::uniform3(-0.5f64..0.5),
            step in prop_oneof![Just(3), Just(40), Just(2000)],
            k in prop_oneof![Just(1u32), Just(2), Just(4)],
            cut in any::<bool>(),
            back in any::<bool>(),
            odd in (0u32..2, 0u32..2),
            snap in any::<bool>(),
        ) {
            // Snapped: an axis-aligned view from a lattice point, where
            // many pointer quotients are exact integers (the vertex pass's
            // exact fallback).
            let (eye, look) = if snap {
                ([0.0, 0.0, eye[2].abs().max(0.5).round()], [0.0; 3])
            } else {
                (eye, look)
            };
            let lat = Lattice::new(DVec3::ZERO, 1e-3);
            let tris = strips(seed, 3000, [0, 0, 0], step);
            // Even and odd sizes: the vertex pass moves `(W - 1) >> 1` out of
            // the ceiling.
            let cam = Camera::new(DVec3::from(eye), DVec3::from(look), DVec3::Y, 50.0, 64 - odd.0, 48 - odd.1);
            let Ok(grid) = cam.ray_grid(k) else { return Ok(()) };
            let mut scene = LatticeBox::around(&tris).unwrap();
            if cut {
                scene.max[0] = (scene.min[0] + scene.max[0]) / 2;
            }
            let Ok(view) = LatticeView::new(&grid, &lat, scene) else { return Ok(()) };
            let culling = if back { FaceCulling::Back } else { FaceCulling::None };
            let sub = Subdivision { max_depth: 3 };
            let want = run(&view, &tris, culling, sub, 0);
            prop_assert_eq!(&run(&view, &tris, culling, sub, 1), &want);
            prop_assert_eq!(&run(&view, &tris, culling, sub, 2), &want);
            // The portable build of the same paths (the generic code that
            // CPUs without AVX-512 run).
            crate::cpu_features::force_portable(true);
            let portable = (run(&view, &tris, culling, sub, 1), run(&view, &tris, culling, sub, 2));
            crate::cpu_features::force_portable(false);
            prop_assert_eq!(&portable.0, &want);
            prop_assert_eq!(&portable.1, &want);
        }
    }
}
