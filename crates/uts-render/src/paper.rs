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
use crate::framebuffer::{depth_key, pack, FrameBuffer};
use crate::normal_code;
use crate::options::{FaceCulling, Subdivision};
use crate::sierpinski::{self, Vp};
use crate::transform::{t2, LatticeBox, LatticeView};
use crate::triangle::{plane_normal, prepare};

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

/// What the fast path keeps of a vertex while a strip goes on: `e'` and
/// the position pointers, clamped to `±2^30` (16 bytes). A vertex outside
/// the scene box has `e = i64::MIN` (a real `e'` is below `2^55` in size)
/// and nothing else computed; pointers of a vertex at or behind the near
/// plane are meaningless (such a triangle is dropped before they are used).
///
/// Clamping changes no outcome: a clamped vertex lies more than `2^29`
/// cells beyond the grid, so its triangle either spans two or more cells
/// (and takes the Sierpinski path, which recomputes exact pointers) or lies
/// wholly beyond that edge, offscreen both ways.
#[derive(Clone, Copy, Debug)]
struct Cached {
    e: i64,
    nz: i32,
    ny: i32,
}

const OUTSIDE: Cached = Cached {
    e: i64::MIN,
    nz: 0,
    ny: 0,
};

/// `q` inside the box, with three unsigned range compares.
#[inline(always)]
fn inside(b: &LatticeBox, q: &LatticePoint) -> bool {
    let r =
        |a: usize| (q[a].wrapping_sub(b.min[a]) as u32) <= (b.max[a].wrapping_sub(b.min[a]) as u32);
    r(0) & r(1) & r(2)
}

/// Stage 1 and the pointers of one vertex: 9 multiplies, one division.
#[inline(always)]
fn stage1<const INSIDE: bool>(view: &LatticeView, q: &LatticePoint) -> Cached {
    if !INSIDE && !inside(&view.scene, q) {
        return OUTSIDE;
    }
    let [z, y, e] = view.project(q);
    let (nz, ny) = if e > view.e_near {
        view.pointers_zye(z, y, e)
    } else {
        (0, 0)
    };
    const C: i64 = 1 << 30;
    Cached {
        e,
        nz: nz.clamp(-C, C) as i32,
        ny: ny.clamp(-C, C) as i32,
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
/// range checks are skipped, and when its extent is below `2^10` lattice
/// steps and its distance from the eye below `2^30` steps, the plane normal
/// and the back-face test run in `i64` without overflow checks (`|n_i| <
/// 2^21`, `|q - h| < 2^38` in the depth fixed point: each product is below
/// `2^59`). Same writes and counters as [`draw`] either way.
pub fn draw_block(
    view: &LatticeView,
    fb: &FrameBuffer,
    tris: &[LatticeTriangle],
    bbox: &LatticeBox,
    culling: FaceCulling,
    subdivision: Subdivision,
    c: &mut Counters,
) {
    let inside = view.scene.contains_box(bbox);
    let ext = (0..3)
        .map(|a| bbox.max[a] as i64 - bbox.min[a] as i64)
        .max()
        .unwrap_or(0);
    let small = ext < 1 << 10 && view.max_offset_lsb(bbox) < 1 << 30;
    match (inside, small) {
        (true, true) => kernel::<true, true>(view, fb, tris, culling, subdivision, c),
        (true, false) => kernel::<true, false>(view, fb, tris, culling, subdivision, c),
        _ => kernel::<false, false>(view, fb, tris, culling, subdivision, c),
    }
}

/// Two lattice points equal, compared as one 64-bit and one 32-bit word.
#[inline(always)]
fn same(p: &LatticePoint, q: &LatticePoint) -> bool {
    let w = |x: &LatticePoint| ((x[0] as u32 as u64) | ((x[1] as u32 as u64) << 32), x[2]);
    w(p) == w(q)
}

/// The fast path of stages 1-4 (see [`draw_block`]). `INSIDE`: every
/// vertex is known to lie in the scene box; `SMALL`: the normal and the
/// back-face dot product fit `i64`.
///
/// Each vertex's stage 1 and pointers are computed once per strip rather
/// than once per corner: in strip order (the decoder's) a triangle shares
/// two corners with its predecessor (`[c, b, v]` or `[a, c, v]`, strip.rs of
/// uts-format), recognised by comparing lattice points, so a strip costs one
/// new vertex per triangle (9 multiplies, one division). The pointers come
/// from one shared reciprocal per vertex
/// ([`crate::transform::ceil_div_recip`]). The normal's payload code is
/// encoded only for triangles that write or split. Triangles whose pointers
/// span two or more cells take the Sierpinski path ([`draw`]'s).
#[inline(always)]
fn kernel<const INSIDE: bool, const SMALL: bool>(
    view: &LatticeView,
    fb: &FrameBuffer,
    tris: &[LatticeTriangle],
    culling: FaceCulling,
    subdivision: Subdivision,
    c: &mut Counters,
) {
    let cull_back = culling == FaceCulling::Back;
    let Some(first) = tris.first() else {
        return;
    };
    let st = |q: &LatticePoint| stage1::<INSIDE>(view, q);
    // `p[i]` is always stage 1 of `prev[i]`; the first triangle matches
    // neither pattern against this start unless it is degenerate, and then
    // the values are the same.
    let mut prev: &LatticeTriangle = &[first[1], first[0], first[0]];
    let (mut p0, mut p1, mut p2) = (st(&first[1]), st(&first[0]), st(&first[0]));
    let (w, h) = (view.width as i32, view.height as i32);
    for t in tris {
        // The two strip continuations, selected without a branch (they
        // alternate unpredictably along a strip).
        let bc = same(&t[0], &prev[2]) & same(&t[1], &prev[1]);
        let ca = same(&t[0], &prev[0]) & same(&t[1], &prev[2]);
        let (a, b) = if bc | ca {
            (if bc { p2 } else { p0 }, if bc { p1 } else { p2 })
        } else {
            (st(&t[0]), st(&t[1]))
        };
        let cc = st(&t[2]);
        (p0, p1, p2) = (a, b, cc);
        prev = t;
        if !INSIDE && ((a.e == i64::MIN) | (b.e == i64::MIN) | (cc.e == i64::MIN)) {
            c.out_of_range += 1;
            continue;
        }
        let n = if SMALL {
            let u = [
                t[1][0] as i64 - t[0][0] as i64,
                t[1][1] as i64 - t[0][1] as i64,
                t[1][2] as i64 - t[0][2] as i64,
            ];
            let v = [
                t[2][0] as i64 - t[0][0] as i64,
                t[2][1] as i64 - t[0][1] as i64,
                t[2][2] as i64 - t[0][2] as i64,
            ];
            [
                u[1] * v[2] - u[2] * v[1],
                u[2] * v[0] - u[0] * v[2],
                u[0] * v[1] - u[1] * v[0],
            ]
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
        if (a.e <= view.e_near) | (b.e <= view.e_near) | (cc.e <= view.e_near) {
            c.near_culled += 1;
            continue;
        }
        let zmin = a.nz.min(b.nz).min(cc.nz);
        let zmax = a.nz.max(b.nz).max(cc.nz);
        let ymin = a.ny.min(b.ny).min(cc.ny);
        let ymax = a.ny.max(b.ny).max(cc.ny);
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
        // Test (7): pointers differ in both axes; the most common outcome
        // is checked first (it counts the same: a triangle that misses and
        // is also offscreen is counted offscreen, as in `draw`).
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
        let m = if a.e <= b.e {
            if a.e <= cc.e {
                0
            } else {
                2
            }
        } else if b.e <= cc.e {
            1
        } else {
            2
        };
        let word = pack(
            depth_key(t2(&view.relative(&t[m]))),
            normal_code::encode_i64(n),
        );
        fb.write_min(col as u32, row as u32, word);
        c.writes += 1;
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
        let mut s = seed | 1;
        let mut rnd = move || {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            s
        };
        let mut p = centre;
        let mut walk = |rnd: &mut dyn FnMut() -> u64| {
            for a in 0..3 {
                p[a] += (rnd() % (2 * step as u64 + 1)) as i32 - step;
            }
            p
        };
        let mut out = Vec::with_capacity(n);
        let mut t = [walk(&mut rnd), walk(&mut rnd), walk(&mut rnd)];
        for _ in 0..n {
            out.push(t);
            let r = rnd() % 16;
            t = if r == 0 {
                [walk(&mut rnd), walk(&mut rnd), walk(&mut rnd)]
            } else if r == 1 {
                t // a repeated triangle
            } else {
                let e = if rnd() & 1 == 0 {
                    StripEdge::BC
                } else {
                    StripEdge::CA
                };
                let v = if r == 2 { t[0] } else { walk(&mut rnd) };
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
        #![proptest_config(ProptestConfig::with_cases(48))]
        /// The fast paths write the same frame buffer and count the same
        /// outcomes as stages 1-4 triangle by triangle, for strips seen
        /// from anywhere (inside, behind, across the near plane, off
        /// screen), with small and large triangles, a scene box that cuts
        /// some vertices off, both cullings and supersampling.
        #[test]
        fn fast_paths_equal_the_per_triangle_stages(
            seed in any::<u64>(),
            eye in proptest::array::uniform3(-3.0f64..3.0),
            look in proptest::array::uniform3(-0.5f64..0.5),
            step in prop_oneof![Just(3), Just(40), Just(2000)],
            k in prop_oneof![Just(1u32), Just(2), Just(4)],
            cut in any::<bool>(),
            back in any::<bool>(),
        ) {
            let lat = Lattice::new(DVec3::ZERO, 1e-3);
            let tris = strips(seed, 3000, [0, 0, 0], step);
            let cam = Camera::new(DVec3::from(eye), DVec3::from(look), DVec3::Y, 50.0, 64, 48);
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
        }
    }
}
