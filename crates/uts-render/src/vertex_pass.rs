//! Stage 1 and the position pointers (5), (6) for a run of vertices in
//! structure-of-arrays form, the `paper` fast path's vertex work
//! (paper.rs): one branch-free loop that the compiler turns into SIMD code
//! (AVX-512 where the CPU has it, chosen at run time; the same loop without
//! it elsewhere), producing exactly the integers of
//! [`LatticeView::project`] and [`LatticeView::pointers`].
//!
//! Per vertex: `d = q - h` (3 subtractions), `z'`, `y'`, `e'` (9 multiplies,
//! 9 adds), one reciprocal of `2 e'` shared by both axes and the exact
//! ceiling of [`crate::transform::ceil_div_recip`] (one multiply and three
//! compares per axis). The rare vertex whose quotient exceeds `2^40` (far
//! off-screen, or almost on the eye plane) is marked and finished by the
//! integer division afterwards. Pointers are clamped to `±2^30` (see
//! paper.rs for why that changes no outcome). Arithmetic wraps so that a
//! vertex outside the scene box (marked `e = i64::MIN`, nothing else used)
//! cannot overflow.

use crate::transform::{ceil_div_int, LatticeView};

/// Most vertices one pass takes (a power of two: an index masked with
/// `MAX_VERTICES - 1` needs no bounds check).
pub const MAX_VERTICES: usize = 1024;

/// Stage-1 output of a pass: per vertex `z'`, `y'`, `e'` and the pointers.
pub struct VertexOut {
    /// `z'` (meaningless outside the scene box).
    pub z: [i64; MAX_VERTICES],
    /// `y'` (likewise).
    pub y: [i64; MAX_VERTICES],
    /// `e'`, or `i64::MIN` for a vertex outside the scene box.
    pub e: [i64; MAX_VERTICES],
    /// `N_Z`, clamped to `±2^30`; meaningless when `e' <= e_near`.
    pub nz: [i32; MAX_VERTICES],
    /// `N_Y`, clamped likewise.
    pub ny: [i32; MAX_VERTICES],
    /// Both pointers in one word for the triangle pass: `N_Z` in the low
    /// 32 bits and `N_Y` in the high ones, or [`NEAR_Y`] there when `e' <=
    /// e_near` (or the vertex is outside the scene box).
    pub nzy: [u64; MAX_VERTICES],
}

/// The high half of [`VertexOut::nzy`] for a vertex at or behind the near
/// plane (no pointer takes it: they are clamped to `±2^30`).
pub const NEAR_Y: i32 = i32::MIN;

impl Default for VertexOut {
    fn default() -> Self {
        VertexOut {
            z: [0; MAX_VERTICES],
            y: [0; MAX_VERTICES],
            e: [0; MAX_VERTICES],
            nz: [0; MAX_VERTICES],
            ny: [0; MAX_VERTICES],
            nzy: [0; MAX_VERTICES],
        }
    }
}

/// Lattice coordinates of the vertices of a pass, `[x, y, z, _]` each (16
/// bytes: one vector store per vertex; the fourth lane is not read).
pub struct VertexIn {
    /// The points.
    pub p: [[i32; 4]; MAX_VERTICES],
}

impl Default for VertexIn {
    fn default() -> Self {
        VertexIn {
            p: [[0; 4]; MAX_VERTICES],
        }
    }
}

const CLAMP: i64 = 1 << 30;
const BIG: f64 = (1u64 << 40) as f64;

/// Runs stage 1 over the first `n` vertices of `q` into `out`. `INSIDE`:
/// every vertex is known to lie in the scene box (no range check).
pub fn run<const INSIDE: bool>(view: &LatticeView, q: &VertexIn, n: usize, out: &mut VertexOut) {
    let n = n.min(MAX_VERTICES);
    #[cfg(target_arch = "x86_64")]
    {
        if crate::cpu_features::has_avx512() {
            // SAFETY: the CPU has every feature `run_avx512` is compiled
            // for (F, DQ, VL, BW), checked just above.
            unsafe { run_avx512::<INSIDE>(view, q, n, out) };
            return;
        }
    }
    run_any::<INSIDE>(view, q, n, out);
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx512dq,avx512vl,avx512bw")]
unsafe fn run_avx512<const INSIDE: bool>(
    view: &LatticeView,
    q: &VertexIn,
    n: usize,
    out: &mut VertexOut,
) {
    run_any::<INSIDE>(view, q, n, out);
}

#[inline(always)]
fn run_any<const INSIDE: bool>(view: &LatticeView, q: &VertexIn, n: usize, out: &mut VertexOut) {
    let n = n.min(MAX_VERTICES);
    let qp = &q.p[..n];
    run_slices::<INSIDE>(
        view,
        n,
        #[inline(always)]
        |i| {
            let [x, y, z, _] = qp[i];
            [x, y, z]
        },
        VertexCols {
            z: &mut out.z[..n],
            y: &mut out.y[..n],
            e: &mut out.e[..n],
            nz: &mut out.nz[..n],
            ny: &mut out.ny[..n],
            nzy: &mut out.nzy[..n],
        },
    );
}

/// The output columns of one run of [`run_cols`] (each at least as long
/// as its input): the fields of [`VertexOut`], borrowed.
pub struct VertexCols<'a> {
    /// `z'`.
    pub z: &'a mut [i64],
    /// `y'`.
    pub y: &'a mut [i64],
    /// `e'`, or `i64::MIN` outside the scene box.
    pub e: &'a mut [i64],
    /// `N_Z`, clamped.
    pub nz: &'a mut [i32],
    /// `N_Y`, clamped.
    pub ny: &'a mut [i32],
    /// Both pointers and the near flag (see [`VertexOut::nzy`]).
    pub nzy: &'a mut [u64],
}

/// [`run`] over a vertex list of any length given as the columns `xy`
/// (`x | y << 32`, as `u32`s) and `z` (as long), into borrowed columns (the
/// `paper` path over a block's whole vertex list, paper_strips.rs).
pub fn run_cols<const INSIDE: bool>(
    view: &LatticeView,
    xy: &[u64],
    z: &[i32],
    out: VertexCols<'_>,
) {
    #[cfg(target_arch = "x86_64")]
    {
        if crate::cpu_features::has_avx512() {
            // SAFETY: the CPU has every feature `run_cols_avx512` is
            // compiled for (F, DQ, VL, BW), checked just above.
            unsafe { run_cols_avx512::<INSIDE>(view, xy, z, out) };
            return;
        }
    }
    run_cols_any::<INSIDE>(view, xy, z, out);
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx512dq,avx512vl,avx512bw")]
unsafe fn run_cols_avx512<const INSIDE: bool>(
    view: &LatticeView,
    xy: &[u64],
    z: &[i32],
    out: VertexCols<'_>,
) {
    run_cols_any::<INSIDE>(view, xy, z, out);
}

#[inline(always)]
fn run_cols_any<const INSIDE: bool>(
    view: &LatticeView,
    xy: &[u64],
    z: &[i32],
    out: VertexCols<'_>,
) {
    let n = xy.len().min(z.len());
    let (xy, z) = (&xy[..n], &z[..n]);
    run_slices::<INSIDE>(
        view,
        n,
        #[inline(always)]
        |i| [xy[i] as u32 as i32, (xy[i] >> 32) as u32 as i32, z[i]],
        out,
    );
}

/// Stage 1 and the pointers of vertices `0..n` (`point(i)`: vertex `i`'s
/// lattice point) into `out`.
#[inline(always)]
fn run_slices<const INSIDE: bool>(
    view: &LatticeView,
    n: usize,
    point: impl Fn(usize) -> [i32; 3],
    out: VertexCols<'_>,
) {
    let c = view;
    let (w1, h1, e_near) = (view.width - 1, view.height - 1, view.e_near);
    // All-ones when `W - 1` (`H - 1`) is odd, and its half.
    let (wodd, hodd) = (-(w1 & 1), -(h1 & 1));
    let (whalf, hhalf) = (w1 >> 1, h1 >> 1);
    let s = &view.scene;
    let (x0, y0, z0) = (s.min[0], s.min[1], s.min[2]);
    let (xs, ys, zs) = (
        s.max[0].wrapping_sub(x0) as u32,
        s.max[1].wrapping_sub(y0) as u32,
        s.max[2].wrapping_sub(z0) as u32,
    );
    let mut any_big = false;
    let (oz, oy) = (&mut out.z[..n], &mut out.y[..n]);
    let (oe, onz, ony) = (&mut out.e[..n], &mut out.nz[..n], &mut out.ny[..n]);
    let onzy = &mut out.nzy[..n];
    // Two loops, so that each keeps its values in registers and more
    // iterations overlap: stage 1, then the pointers.
    for i in 0..n {
        let [px, py, pz] = point(i);
        let d0 = (px as i64).wrapping_sub(c.h_i[0]);
        let d1 = (py as i64).wrapping_sub(c.h_i[1]);
        let d2 = (pz as i64).wrapping_sub(c.h_i[2]);
        let dot = |a: &[i64; 3], b: i64| {
            a[0].wrapping_mul(d0)
                .wrapping_add(a[1].wrapping_mul(d1))
                .wrapping_add(a[2].wrapping_mul(d2))
                .wrapping_add(b)
        };
        let ok = INSIDE
            || (((px.wrapping_sub(x0) as u32) <= xs)
                & ((py.wrapping_sub(y0) as u32) <= ys)
                & ((pz.wrapping_sub(z0) as u32) <= zs));
        oz[i] = dot(&c.a_z, c.b_z);
        oy[i] = dot(&c.a_y, c.b_y);
        // Inside the scene box `|e'| < 2^56`, so `i64::MIN` marks the rest.
        let e = dot(&c.a_e, c.b_e);
        oe[i] = if ok { e } else { i64::MIN };
    }
    for i in 0..n {
        let (z, y, e) = (oz[i], oy[i], oe[i]);
        let es = e.max(1);
        let e2 = es.wrapping_mul(2);
        let inv = 1.0 / e2 as f64;
        // `ceil((2 z' + (W - 1) e') / 2 e') = ceil((2 z' + ((W - 1) & 1) e')
        // / 2 e') + (W - 1) >> 1`: an integer moves out of the ceiling, so
        // no multiply by `W - 1` (likewise for `H - 1`).
        let az = z.wrapping_mul(2).wrapping_add(es & wodd);
        let ay = y.wrapping_mul(2).wrapping_add(es & hodd);
        let (nz, bz) = ceil_fast(az, e2, inv);
        let (ny, by) = ceil_fast(ay, e2, inv);
        let (nz, ny) = (nz.wrapping_add(whalf), ny.wrapping_add(hhalf));
        // In front of the near plane (and inside the box: `i64::MIN` is not).
        let front = e > e_near;
        any_big |= (bz | by) & front;
        let (nz, ny) = (
            nz.clamp(-CLAMP, CLAMP) as i32,
            ny.clamp(-CLAMP, CLAMP) as i32,
        );
        onz[i] = nz;
        ony[i] = ny;
        let y = if front { ny } else { NEAR_Y };
        onzy[i] = (nz as u32 as u64) | ((y as u32 as u64) << 32);
    }
    if any_big {
        // The rare vertices far off-screen: the exact integer division.
        for i in 0..n {
            let e = oe[i];
            if e == i64::MIN || e <= e_near {
                continue;
            }
            let [z, y, _] = view.project(&point(i));
            let e2 = 2 * e;
            let nz = ceil_div_int(2 * z + w1 * e, e2).clamp(-CLAMP, CLAMP) as i32;
            let ny = ceil_div_int(2 * y + h1 * e, e2).clamp(-CLAMP, CLAMP) as i32;
            onz[i] = nz;
            ony[i] = ny;
            onzy[i] = (nz as u32 as u64) | ((ny as u32 as u64) << 32);
        }
    }
}

/// [`crate::transform::ceil_div_recip`] without its branch: the result
/// (exact when the flag is false) and whether the estimate exceeded `2^40`.
#[inline(always)]
fn ceil_fast(a: i64, b: i64, inv: f64) -> (i64, bool) {
    const MAGIC: f64 = 6_755_399_441_055_744.0; // 1.5 * 2^52
    let x = a as f64 * inv;
    let big = x.abs() > BIG;
    let xc = if big { 0.0 } else { x };
    let q = ((xc + MAGIC).to_bits() as i64).wrapping_sub(MAGIC.to_bits() as i64);
    let r = a.wrapping_sub(q.wrapping_mul(b));
    (
        q + (r > 0) as i64 + (r > b) as i64 - (r <= b.wrapping_neg()) as i64,
        big,
    )
}

/// A lattice point relative to a block's box minimum `lo` in one word:
/// `x - lo_x | (y - lo_y) << 16 | (z - lo_z) << 32`, each offset in 16
/// bits (a block whose normals fit `i32` spans less than `2^15` lattice
/// steps per axis, paper.rs); [`unpack_rel`] gives the point back.
#[inline(always)]
pub fn pack_rel(p: [i32; 3], lo: [i32; 3]) -> u64 {
    let r = |a: usize| (p[a].wrapping_sub(lo[a]) as u32 & 0xffff) as u64;
    r(0) | (r(1) << 16) | (r(2) << 32)
}

/// The point of a [`pack_rel`] word, `lo` added back.
#[inline(always)]
pub fn unpack_rel(w: u64, lo: [i32; 3]) -> [i32; 3] {
    [
        ((w & 0xffff) as i32).wrapping_add(lo[0]),
        (((w >> 16) & 0xffff) as i32).wrapping_add(lo[1]),
        (((w >> 32) & 0xffff) as i32).wrapping_add(lo[2]),
    ]
}

/// Vertices per chunk of [`run_lean`] (their `z'`, `y'` and separate
/// pointers wait on the stack).
const LEAN_CHUNK: usize = 256;

/// [`run_cols`] (vertices inside the scene box) writing only `e'` and the
/// pointer words, the columns the `paper` path reads in the decoder's
/// layout (paper_strips.rs): `z'`, `y'` and the separate pointers of each
/// chunk of `LEAN_CHUNK` (256) vertices stay on the stack, so that a block's
/// columns stay in L1. The same integers as [`run_cols`] (property-tested).
/// Also each point relative to `lo` in one word ([`pack_rel`]) into `pk`.
pub fn run_lean(
    view: &LatticeView,
    xy: &[u64],
    z: &[i32],
    lo: [i32; 3],
    e: &mut [i64],
    nzy: &mut [u64],
    pk: &mut [u64],
) {
    #[cfg(target_arch = "x86_64")]
    {
        if crate::cpu_features::has_avx512() {
            // SAFETY: the CPU has every feature `run_lean_avx512` is
            // compiled for (F, DQ, VL, BW), checked just above.
            unsafe { run_lean_avx512(view, xy, z, lo, e, nzy, pk) };
            return;
        }
    }
    run_lean_any(view, xy, z, lo, e, nzy, pk);
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx512dq,avx512vl,avx512bw")]
unsafe fn run_lean_avx512(
    view: &LatticeView,
    xy: &[u64],
    z: &[i32],
    lo: [i32; 3],
    e: &mut [i64],
    nzy: &mut [u64],
    pk: &mut [u64],
) {
    run_lean_any(view, xy, z, lo, e, nzy, pk);
}

#[inline(always)]
fn run_lean_any(
    view: &LatticeView,
    xy: &[u64],
    z: &[i32],
    lo: [i32; 3],
    e: &mut [i64],
    nzy: &mut [u64],
    pk: &mut [u64],
) {
    let n = xy
        .len()
        .min(z.len())
        .min(e.len())
        .min(nzy.len())
        .min(pk.len());
    {
        let (xy, z, pk) = (&xy[..n], &z[..n], &mut pk[..n]);
        for i in 0..n {
            pk[i] = pack_rel([xy[i] as u32 as i32, (xy[i] >> 32) as u32 as i32, z[i]], lo);
        }
    }
    let mut sz = [0i64; LEAN_CHUNK];
    let mut sy = [0i64; LEAN_CHUNK];
    let mut snz = [0i32; LEAN_CHUNK];
    let mut sny = [0i32; LEAN_CHUNK];
    for i0 in (0..n).step_by(LEAN_CHUNK) {
        let m = LEAN_CHUNK.min(n - i0);
        let (cxy, cz) = (&xy[i0..i0 + m], &z[i0..i0 + m]);
        run_slices::<true>(
            view,
            m,
            #[inline(always)]
            |i| [cxy[i] as u32 as i32, (cxy[i] >> 32) as u32 as i32, cz[i]],
            VertexCols {
                z: &mut sz[..m],
                y: &mut sy[..m],
                e: &mut e[i0..i0 + m],
                nz: &mut snz[..m],
                ny: &mut sny[..m],
                nzy: &mut nzy[i0..i0 + m],
            },
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::camera::Camera;
    use crate::transform::LatticeBox;
    use glam::DVec3;
    use proptest::prelude::*;
    use uts_format::Lattice;

    proptest! {
        /// The lean pass gives the same `e'` and pointer words as the full
        /// one, for vertex lists longer than its chunks, near and far from
        /// the eye, in the AVX-512 and the portable builds.
        #[test]
        fn lean_columns_equal_the_full_columns(
            pts in proptest::collection::vec(proptest::array::uniform3(-5000i32..5001), 1..700),
            eye in proptest::array::uniform3(-8.0f64..8.0),
            k in prop_oneof![Just(1u32), Just(4)],
        ) {
            let lat = Lattice::new(DVec3::ZERO, 1e-3);
            let cam = Camera::new(DVec3::from(eye), DVec3::ZERO, DVec3::Y, 50.0, 64, 47);
            let Ok(grid) = cam.ray_grid(k) else { return Ok(()) };
            let scene = LatticeBox { min: [-5000; 3], max: [5000; 3] };
            let Ok(view) = LatticeView::new(&grid, &lat, scene) else { return Ok(()) };
            let xy: Vec<u64> = pts.iter().map(|p| (p[0] as u32 as u64) | ((p[1] as u32 as u64) << 32)).collect();
            let z: Vec<i32> = pts.iter().map(|p| p[2]).collect();
            let n = pts.len();
            for portable in [false, true] {
                crate::cpu_features::force_portable(portable);
                let (mut fz, mut fy, mut fe) = (vec![0; n], vec![0; n], vec![0; n]);
                let (mut fnz, mut fny, mut fnzy) = (vec![0; n], vec![0; n], vec![0; n]);
                run_cols::<true>(&view, &xy, &z, VertexCols {
                    z: &mut fz, y: &mut fy, e: &mut fe, nz: &mut fnz, ny: &mut fny, nzy: &mut fnzy,
                });
                let (mut le, mut lnzy, mut lpk) = (vec![0; n], vec![0; n], vec![0; n]);
                let lo = [-5000; 3];
                run_lean(&view, &xy, &z, lo, &mut le, &mut lnzy, &mut lpk);
                crate::cpu_features::force_portable(false);
                prop_assert_eq!(&le, &fe);
                prop_assert_eq!(&lnzy, &fnzy);
                let back: Vec<[i32; 3]> = lpk.iter().map(|&w| unpack_rel(w, lo)).collect();
                prop_assert_eq!(&back, &pts);
            }
        }
    }
}
