//! Exact rasterization of the same triangle stream: integer edge functions
//! with a top-left rule (Pineda 1988; the D3D/OpenGL fill convention).
//!
//! Each vertex is projected once to sub-sample fixed point,
//! `X = floor(256 u)`, `Y = floor(256 v)` with `u = z'/e' + W/2` (transform.rs)
//! — a function of the vertex alone, so a vertex shared by two triangles
//! lands on bit-identical coordinates in both. A sample centre
//! `(256 i + 128, 256 j + 128)` is covered when all three edge functions
//! `E = (B - A) x (P - A)` are positive, or zero on a top or left edge (top:
//! horizontal with the interior below; left: going up in image coordinates).
//! So two triangles sharing an edge cover each sample centre on it exactly
//! once: no holes and no double hits inside a closed silhouette (tested).
//!
//! Coverage is exact integer arithmetic. The depth of a covered sample is the
//! distance along its ray to the triangle's plane, in `f64`:
//! `t = |d| n.(V1 - h) / n.d`. Projections beyond a guard band of
//! `2^30 / 256` samples (a vertex nearly in the eye plane) are skipped and
//! counted (`guard_culled`).

use glam::DVec3;
use uts_format::LatticeTriangle;

use crate::counters::Counters;
use crate::framebuffer::{depth_key_f64, pack, FrameBuffer};
use crate::options::FaceCulling;
use crate::transform::{ceil_div, LatticeView, VertexFx};
use crate::triangle::prepare;

const SUB: i64 = 256;
const GUARD: i64 = 1 << 30;

#[inline(always)]
fn project(view: &LatticeView, v: &VertexFx) -> (i64, i64) {
    // 256 u = 128 (2 z' + W e') / e'
    // floor(a / e) = -ceil(-a / e), exact (transform::ceil_div).
    let x = -ceil_div(-((2 * v.z + view.width * v.e) << 7), v.e);
    let y = -ceil_div(-((2 * v.y + view.height * v.e) << 7), v.e);
    (x, y)
}

/// Rasterizes one triangle.
#[inline]
pub fn draw(
    view: &LatticeView,
    fb: &FrameBuffer,
    t: &LatticeTriangle,
    culling: FaceCulling,
    c: &mut Counters,
) {
    let Some(p) = prepare(view, t, culling, c) else {
        return;
    };
    let mut s = [
        project(view, &p.v[0]),
        project(view, &p.v[1]),
        project(view, &p.v[2]),
    ];
    if s.iter().any(|&(x, y)| x.abs() >= GUARD || y.abs() >= GUARD) {
        c.guard_culled += 1;
        return;
    }
    let area2 = (s[1].0 - s[0].0) * (s[2].1 - s[0].1) - (s[1].1 - s[0].1) * (s[2].0 - s[0].0);
    if area2 == 0 {
        c.missed += 1;
        return;
    }
    if area2 < 0 {
        s.swap(1, 2);
    }
    let xmin = s[0].0.min(s[1].0).min(s[2].0);
    let xmax = s[0].0.max(s[1].0).max(s[2].0);
    let ymin = s[0].1.min(s[1].1).min(s[2].1);
    let ymax = s[0].1.max(s[1].1).max(s[2].1);
    // Sample centres 256 i + 128 inside [min, max].
    let i0 = (xmin - 128 + SUB - 1).div_euclid(SUB).max(0);
    let i1 = (xmax - 128).div_euclid(SUB).min(view.width - 1);
    let j0 = (ymin - 128 + SUB - 1).div_euclid(SUB).max(0);
    let j1 = (ymax - 128).div_euclid(SUB).min(view.height - 1);
    if i0 > i1 || j0 > j1 {
        if xmax < 0 || ymax < 0 || xmin >= view.width * SUB || ymin >= view.height * SUB {
            c.offscreen += 1;
        } else {
            c.missed += 1;
        }
        return;
    }
    // Edge set-up: E_k(P) = (B - A) x (P - A) for edges (0,1), (1,2), (2,0).
    let px0 = i0 * SUB + 128;
    let py0 = j0 * SUB + 128;
    let mut row = [0i64; 3];
    let mut step_x = [0i64; 3];
    let mut step_y = [0i64; 3];
    for k in 0..3 {
        let a = s[k];
        let b = s[(k + 1) % 3];
        let dx = b.0 - a.0;
        let dy = b.1 - a.1;
        let top_left = (dy == 0 && dx > 0) || dy < 0;
        let bias = if top_left { 0 } else { -1 };
        row[k] = dx * (py0 - a.1) - dy * (px0 - a.0) + bias;
        step_x[k] = -dy * SUB;
        step_y[k] = dx * SUB;
    }
    // Depth: plane through V1 with normal n, in lattice units.
    let n = DVec3::new(p.n[0] as f64, p.n[1] as f64, p.n[2] as f64);
    let v1 = DVec3::new(t[0][0] as f64, t[0][1] as f64, t[0][2] as f64);
    let num = n.dot(v1 - view.eye_lsb);
    let g = &view.grid;
    let (nf, nr, nd) = (
        n.dot(g.forward) * g.focal_samples,
        n.dot(g.right),
        n.dot(g.down),
    );
    let f2 = g.focal_samples * g.focal_samples;
    let half_w = 0.5 * view.width as f64;
    let half_h = 0.5 * view.height as f64;
    let mut hit = false;
    for j in j0..=j1 {
        let mut e = row;
        let y = j as f64 + 0.5 - half_h;
        for i in i0..=i1 {
            if (e[0] | e[1] | e[2]) >= 0 {
                let x = i as f64 + 0.5 - half_w;
                let den = nf + nr * x + nd * y;
                let lambda = num / den;
                let t_lsb = lambda.abs() * (f2 + x * x + y * y).sqrt();
                let key = if t_lsb.is_finite() {
                    depth_key_f64(t_lsb)
                } else {
                    (1 << 40) - 1
                };
                fb.write_min(i as u32, j as u32, pack(key, p.code));
                c.writes += 1;
                hit = true;
            }
            for k in 0..3 {
                e[k] += step_x[k];
            }
        }
        for k in 0..3 {
            row[k] += step_y[k];
        }
    }
    if !hit {
        c.missed += 1;
    }
}

/// Rasterizes a slice of triangles on the calling thread.
pub fn draw_all(
    view: &LatticeView,
    fb: &FrameBuffer,
    tris: &[LatticeTriangle],
    culling: FaceCulling,
    c: &mut Counters,
) {
    for t in tris {
        draw(view, fb, t, culling, c);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::camera::Camera;
    use crate::framebuffer::EMPTY;
    use crate::transform::LatticeBox;
    use glam::DVec3;
    use proptest::prelude::*;
    use uts_format::Lattice;

    fn view() -> LatticeView {
        let cam = Camera::new(
            DVec3::new(0.1, 0.05, 3.0),
            DVec3::ZERO,
            DVec3::Y,
            40.0,
            64,
            48,
        );
        let grid = cam.ray_grid(1).unwrap();
        let scene = LatticeBox {
            min: [-2000; 3],
            max: [2000; 3],
        };
        LatticeView::new(&grid, &Lattice::new(DVec3::ZERO, 1e-3), scene).unwrap()
    }

    /// Head-on view of the plane z = 0 where two lattice steps are one
    /// sample: odd lattice coordinates are sample centres, so many edges run
    /// exactly through sample centres and the tie rule decides.
    fn head_on() -> LatticeView {
        let cam = Camera::new(
            DVec3::new(0.0, 0.0, 0.064),
            DVec3::ZERO,
            DVec3::Y,
            90.0,
            64,
            64,
        );
        let grid = cam.ray_grid(1).unwrap();
        let scene = LatticeBox {
            min: [-200; 3],
            max: [200; 3],
        };
        LatticeView::new(&grid, &Lattice::new(DVec3::ZERO, 1e-3), scene).unwrap()
    }

    fn coverage(v: &LatticeView, tris: &[LatticeTriangle]) -> (Vec<u64>, u64) {
        let fb = FrameBuffer::new(v.width as u32, v.height as u32);
        let mut c = Counters::default();
        draw_all(v, &fb, tris, FaceCulling::None, &mut c);
        (fb.words(), c.writes)
    }

    proptest! {
        /// Sierpinski children of a triangle (exact lattice midpoints) share
        /// edges; the top-left rule must cover each sample centre at most
        /// once, and their union must match the parent up to samples within
        /// rounding (1/256 sample) of its edges.
        #[test]
        fn shared_edges_cover_each_sample_once(
            p in proptest::array::uniform3(proptest::array::uniform3(-400i32..400)),
            flat in proptest::array::uniform3(proptest::array::uniform2(-30i32..30)),
            on_plane in proptest::bool::ANY,
        ) {
            let (t, v): (LatticeTriangle, LatticeView) = if on_plane {
                (flat.map(|q| [2 * q[0], 2 * q[1], 0]), head_on())
            } else {
                (p.map(|q| q.map(|c| 2 * c)), view())
            };
            let m = |a: usize, b: usize| [0, 1, 2].map(|k| (t[a][k] + t[b][k]) / 2);
            let (m01, m12, m20) = (m(0, 1), m(1, 2), m(2, 0));
            let children = [[t[0], m01, m20], [t[1], m12, m01], [t[2], m20, m12], [m01, m12, m20]];
            let (kids, kid_writes) = coverage(&v, &children);
            let (parent, _) = coverage(&v, &[t]);
            let covered = kids.iter().filter(|&&w| w != EMPTY).count() as u64;
            prop_assert_eq!(kid_writes, covered, "a sample centre was covered twice");
            let parent_covered = parent.iter().filter(|&&w| w != EMPTY).count() as u64;
            let differ = kids.iter().zip(&parent).filter(|(a, b)| (**a == EMPTY) != (**b == EMPTY)).count() as u64;
            prop_assert!(differ <= 2 + parent_covered / 50, "{differ} samples differ of {parent_covered}");
        }
    }
}
