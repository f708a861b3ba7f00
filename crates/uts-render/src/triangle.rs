//! Per-triangle set-up shared by the `paper` and `exact` methods: the scene
//! range check; the plane normal as an integer cross product of lattice
//! edges (method.md §6 stage 3: "the normal n is the triangle's plane
//! normal") and the optional back-face test `n . (V1 - h) >= 0`, both before
//! stage 1 so that faces turned away skip it; stage 1 for the three vertices
//! (transform.rs); near-plane rejection; and the normal's payload code.

use uts_format::LatticeTriangle;

use crate::counters::Counters;
use crate::normal_code;
use crate::options::FaceCulling;
use crate::transform::{LatticeView, VertexFx};

/// A triangle ready for stages 2-4.
#[derive(Clone, Copy, Debug)]
pub struct Prepared {
    /// Stage-1 values of the three vertices.
    pub v: [VertexFx; 3],
    /// Integer plane normal (counter-clockwise winding), scaled down to fit
    /// `|n_i| < 2^40`.
    pub n: [i64; 3],
    /// Octahedral code of `n` (the payload).
    pub code: u32,
}

/// The two edge vectors `q2 - q1` and `q3 - q1` of `t`, lattice units.
#[inline]
fn edges(t: &LatticeTriangle) -> ([i64; 3], [i64; 3]) {
    let d = |a: &[i32; 3], b: &[i32; 3]| [0, 1, 2].map(|k| a[k] as i64 - b[k] as i64);
    (d(&t[1], &t[0]), d(&t[2], &t[0]))
}

/// `(q2 - q1) x (q3 - q1)` in plain `i64`, unscaled. The caller guarantees
/// that the products fit (`plane_normal` does for edges below `2^19`; the
/// `paper` fast path does for triangles inside a block box it has checked).
#[inline]
pub fn plane_normal_small(t: &LatticeTriangle) -> [i64; 3] {
    let (u, w) = edges(t);
    [
        u[1] * w[2] - u[2] * w[1],
        u[2] * w[0] - u[0] * w[2],
        u[0] * w[1] - u[1] * w[0],
    ]
}

/// The integer plane normal `(q2 - q1) x (q3 - q1)`, scaled down by a power
/// of two when needed so every component is below `2^40`.
#[inline]
pub fn plane_normal(t: &LatticeTriangle) -> [i64; 3] {
    let (u, w) = edges(t);
    let small =
        (u[0].abs() | u[1].abs() | u[2].abs() | w[0].abs() | w[1].abs() | w[2].abs()) < 1 << 19;
    if small {
        plane_normal_small(t)
    } else {
        let m = |a: i64, b: i64| a as i128 * b as i128;
        let n = [
            m(u[1], w[2]) - m(u[2], w[1]),
            m(u[2], w[0]) - m(u[0], w[2]),
            m(u[0], w[1]) - m(u[1], w[0]),
        ];
        let big = n.iter().map(|x| x.unsigned_abs()).max().unwrap_or(0);
        let shift = (128 - big.leading_zeros()).saturating_sub(40);
        n.map(|x| (x >> shift) as i64)
    }
}

/// Stage 1 plus the checks; `None` (with the reason counted) when the
/// triangle is not drawn.
#[inline]
pub fn prepare(
    view: &LatticeView,
    t: &LatticeTriangle,
    culling: FaceCulling,
    c: &mut Counters,
) -> Option<Prepared> {
    if !(view.scene.contains(&t[0]) && view.scene.contains(&t[1]) && view.scene.contains(&t[2])) {
        c.out_of_range += 1;
        return None;
    }
    // The back-face test needs only the normal and `V1 - h`: it runs before
    // the stage-1 multiplies, which half of a closed mesh then skips.
    let n = plane_normal(t);
    if n == [0, 0, 0] {
        c.degenerate += 1;
        return None;
    }
    if culling == FaceCulling::Back {
        let r = view.relative(&t[0]);
        let s =
            n[0] as i128 * r[0] as i128 + n[1] as i128 * r[1] as i128 + n[2] as i128 * r[2] as i128;
        if s >= 0 {
            c.back_culled += 1;
            return None;
        }
    }
    let v = [view.vertex(&t[0]), view.vertex(&t[1]), view.vertex(&t[2])];
    if v[0].e <= view.e_near || v[1].e <= view.e_near || v[2].e <= view.e_near {
        c.near_culled += 1;
        return None;
    }
    Some(Prepared {
        v,
        n,
        code: normal_code::encode_i64(n),
    })
}
