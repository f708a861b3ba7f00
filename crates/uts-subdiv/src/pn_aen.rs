//! Crack-free PN triangles with adjacent edge normals (PN-AEN; McDonald and
//! Kilgard, "Crack-Free Point-Normal Triangles using Adjacent Edge
//! Normals", NVIDIA 2010).
//!
//! Each edge's two inner Bézier control points are the *average* of the PN
//! control points that the triangles on either side would build from their
//! own corner normals. Both sides therefore share one edge curve, which
//! depends only on the edge (its endpoints and the normals both sides give
//! them), and the surface cannot crack at split normals. The centre control
//! point is built from the averaged edge controls, so each patch's
//! boundary is exactly the shared edge curve. On edges with one side
//! (open boundaries) PN-AEN equals plain PN.

use glam::DVec3;

use crate::pn;

/// Averaged inner control points `[b210, b120]` of the edge `p0 → p1`, given
/// the normals each side uses at the two endpoints (`sides[s] = [n0, n1]`).
#[inline]
pub fn edge_controls(p0: DVec3, p1: DVec3, sides: &[[DVec3; 2]]) -> [DVec3; 2] {
    let mut c = [DVec3::ZERO; 2];
    for s in sides {
        let k = pn::edge_controls(p0, s[0], p1, s[1]);
        c[0] += k[0];
        c[1] += k[1];
    }
    let inv = 1.0 / sides.len().max(1) as f64;
    [c[0] * inv, c[1] * inv]
}

/// Point at `t` on the shared PN-AEN edge curve.
#[inline]
pub fn edge_point(p0: DVec3, p1: DVec3, sides: &[[DVec3; 2]], t: f64) -> DVec3 {
    pn::cubic(p0, edge_controls(p0, p1, sides), p1, t)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn equal_sides_give_plain_pn() {
        let (p0, p1) = (DVec3::ZERO, DVec3::X);
        let n0 = DVec3::new(-0.5, 0.0, 1.0).normalize();
        let n1 = DVec3::new(0.5, 0.0, 1.0).normalize();
        let a = edge_point(p0, p1, &[[n0, n1], [n0, n1]], 0.3);
        let b = pn::edge_point(p0, n0, p1, n1, 0.3);
        assert!((a - b).length() < 1e-15);
    }

    #[test]
    fn split_normals_meet_in_one_curve_between_the_two() {
        // A cylinder rim: one side sees the cap normal (+z), the other the
        // radial normal; plain PN keeps the cap side straight and bulges
        // the radial side; PN-AEN lies between, the same for both.
        let (p0, p1) = (DVec3::new(1.0, 0.0, 0.0), DVec3::new(0.0, 1.0, 0.0));
        let cap = [[DVec3::Z, DVec3::Z]];
        let side = [[DVec3::X, DVec3::Y]];
        let both = [cap[0], side[0]];
        let m_cap = pn::edge_point(p0, DVec3::Z, p1, DVec3::Z, 0.5);
        let m_side = pn::edge_point(p0, DVec3::X, p1, DVec3::Y, 0.5);
        let m = edge_point(p0, p1, &both, 0.5);
        assert!(m_side.length() > m.length() && m.length() > m_cap.length());
        assert!((edge_point(p0, p1, &cap, 0.5) - m_cap).length() < 1e-15);
    }
}
