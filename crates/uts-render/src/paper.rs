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

use uts_format::LatticeTriangle;

use crate::counters::Counters;
use crate::framebuffer::FrameBuffer;
use crate::options::{FaceCulling, Subdivision};
use crate::sierpinski::{self, Vp};
use crate::transform::LatticeView;
use crate::triangle::prepare;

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

/// Draws a slice of triangles on the calling thread.
pub fn draw_all(
    view: &LatticeView,
    fb: &FrameBuffer,
    tris: &[LatticeTriangle],
    culling: FaceCulling,
    subdivision: Subdivision,
    c: &mut Counters,
) {
    for t in tris {
        draw(view, fb, t, culling, subdivision, c);
    }
}
