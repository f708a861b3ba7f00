//! Per-triangle set-up shared by the `paper` and `exact` methods: the scene
//! range check, stage 1 for the three vertices (transform.rs), near-plane
//! rejection, the plane normal as an integer cross product of lattice edges
//! (method.md §6 stage 3: "the normal n is the triangle's plane normal"), the
//! optional back-face test `n . (V1 - h) >= 0`, and the normal's payload code.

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

/// The integer plane normal `(q2 - q1) x (q3 - q1)`, scaled down by a power
/// of two when needed so every component is below `2^40`.
#[inline]
pub fn plane_normal(t: &LatticeTriangle) -> [i64; 3] {
    let d = |a: usize, b: usize| [0, 1, 2].map(|k| t[b][k] as i64 - t[a][k] as i64);
    let (u, w) = (d(0, 1), d(0, 2));
    let small = u.iter().chain(w.iter()).all(|x| x.abs() < 1 << 19);
    if small {
        [
            u[1] * w[2] - u[2] * w[1],
            u[2] * w[0] - u[0] * w[2],
            u[0] * w[1] - u[1] * w[0],
        ]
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
    let v = [view.vertex(&t[0]), view.vertex(&t[1]), view.vertex(&t[2])];
    if v[0].e <= view.e_near || v[1].e <= view.e_near || v[2].e <= view.e_near {
        c.near_culled += 1;
        return None;
    }
    let n = plane_normal(t);
    if n == [0, 0, 0] {
        c.degenerate += 1;
        return None;
    }
    if culling == FaceCulling::Back {
        let r = &v[0].r;
        let s =
            n[0] as i128 * r[0] as i128 + n[1] as i128 * r[1] as i128 + n[2] as i128 * r[2] as i128;
        if s >= 0 {
            c.back_culled += 1;
            return None;
        }
    }
    Some(Prepared {
        v,
        n,
        code: normal_code::encode_i64(n),
    })
}
