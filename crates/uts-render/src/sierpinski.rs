//! Sierpinski subdivision on the fly (method.md §7, formulas (13), (14)) and
//! the per-(child-)triangle stages 2-4 of the `paper` method.
//!
//! Split criterion, the integer form of (13) `d_max > l_vm`: a triangle is
//! split at its edge midpoints into 4 children while its position pointers
//! span two or more cells in either axis (`max N - min N >= 2`), i.e. while
//! it may contain more than one ray line per axis. Child vertex values are the
//! averages of the parents' (14): `z'`, `y'`, `e'` and `q - h` of the midpoint
//! of `ViVj` are `(a + b) >> 1` (adds and shifts; the fixed-point values carry
//! enough fraction bits that the shift's rounding is far below a sample); only
//! the child's pointers need a division. Children entirely outside the ray
//! grid are dropped before they are split. At `max_depth` a triangle still
//! too large is drawn at the ray of (8) and counted as capped.

use crate::counters::Counters;
use crate::framebuffer::{depth_key_of, pack, FrameBuffer};
use crate::transform::{LatticeView, VertexFx};

/// A (child) vertex with its position pointers.
#[derive(Clone, Copy, Debug)]
pub struct Vp {
    /// Stage-1 values.
    pub v: VertexFx,
    /// Position pointers `(N_Z, N_Y)`, (5), (6).
    pub n: (i64, i64),
}

impl Vp {
    /// A vertex in front of the near plane and its pointers (one division:
    /// [`LatticeView::pointers_zye`], the same integers as
    /// [`LatticeView::pointers`]).
    #[inline(always)]
    pub fn new(view: &LatticeView, v: VertexFx) -> Vp {
        Vp {
            v,
            n: view.pointers_zye(v.z, v.y, v.e),
        }
    }
}

/// The midpoint of `ViVj` by (14): averages and shifts, then its pointers.
#[inline(always)]
fn mid(view: &LatticeView, a: &Vp, b: &Vp) -> Vp {
    Vp::new(view, a.v.midpoint(&b.v))
}

/// Stages 2-4 for one triangle (or child) given its vertices with their
/// pointers; splits recursively while it spans two or more cells and
/// `depth < max_depth`. Each split computes the pointers of its three new
/// midpoints only (6 divisions for 4 children).
#[inline]
pub fn stages_2_to_4(
    view: &LatticeView,
    fb: &FrameBuffer,
    v: &[Vp; 3],
    code: u32,
    depth: u8,
    max_depth: u8,
    c: &mut Counters,
) {
    let (z0, y0) = v[0].n;
    let (z1, y1) = v[1].n;
    let (z2, y2) = v[2].n;
    let zmin = z0.min(z1).min(z2);
    let zmax = z0.max(z1).max(z2);
    let ymin = y0.min(y1).min(y2);
    let ymax = y0.max(y1).max(y2);
    // Ray lines inside the extent: zmin ..= zmax - 1 (and the same for y).
    if zmax <= 0 || zmin >= view.width || ymax <= 0 || ymin >= view.height {
        c.offscreen += 1;
        return;
    }
    if zmax - zmin >= 2 || ymax - ymin >= 2 {
        if depth < max_depth {
            let m01 = mid(view, &v[0], &v[1]);
            let m12 = mid(view, &v[1], &v[2]);
            let m20 = mid(view, &v[2], &v[0]);
            c.children += 4;
            let d = depth + 1;
            stages_2_to_4(view, fb, &[v[0], m01, m20], code, d, max_depth, c);
            stages_2_to_4(view, fb, &[v[1], m12, m01], code, d, max_depth, c);
            stages_2_to_4(view, fb, &[v[2], m20, m12], code, d, max_depth, c);
            stages_2_to_4(view, fb, &[m01, m12, m20], code, d, max_depth, c);
            return;
        }
        c.capped += 1;
    }
    // Test (7): pointers differ in both axes.
    if zmin == zmax || ymin == ymax {
        c.missed += 1;
        return;
    }
    // Hit index (8).
    let col = zmax - 1;
    let row = ymax - 1;
    if col < 0 || col >= view.width || row < 0 || row >= view.height {
        c.offscreen += 1;
        return;
    }
    // Stage 3: the vertex nearest the screen, (9)-(10).
    let (a, b, cc) = (&v[0].v, &v[1].v, &v[2].v);
    let m = if a.e <= b.e {
        if a.e <= cc.e {
            a
        } else {
            cc
        }
    } else if b.e <= cc.e {
        b
    } else {
        cc
    };
    let word = pack(depth_key_of(&m.r), code);
    fb.write_min(col as u32, row as u32, word);
    c.writes += 1;
}
