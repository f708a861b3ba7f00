//! Curved PN triangles (Vlachos, Peters, Boyd, Mitchell, "Curved PN
//! Triangles", I3D 2001): one cubic Bézier triangle per input triangle,
//! built from its three positions and its own three vertex normals.
//!
//! Edge control points `b210 = (2 P1 + P2 - w12 N1) / 3` with
//! `w12 = (P2 - P1) · N1`; centre `b111 = E + (E - V) / 2` where `E` is the
//! mean of the six edge control points and `V` the mean of the corners.
//!
//! Plain PN evaluates each triangle with *its own* corner normals. Where a
//! vertex carries split normals (hard edges, UV seams), the two triangles
//! of an edge build two different edge curves and the surface cracks; uts
//! reproduces that faithfully (the two sides get separate vertices) so the
//! failure can be measured, and offers [`crate::Scheme::PnAen`] as the fix.

use glam::DVec3;

/// The two inner control points of the cubic edge curve from `p0` (normal
/// `n0`) to `p1` (normal `n1`): `[b210, b120]`.
#[inline]
pub fn edge_controls(p0: DVec3, n0: DVec3, p1: DVec3, n1: DVec3) -> [DVec3; 2] {
    let d = p1 - p0;
    let w01 = d.dot(n0);
    let w10 = (-d).dot(n1);
    [
        (2.0 * p0 + p1 - w01 * n0) / 3.0,
        (2.0 * p1 + p0 - w10 * n1) / 3.0,
    ]
}

/// Point at `t` on the cubic Bézier `p0, c[0], c[1], p1`.
#[inline]
pub fn cubic(p0: DVec3, c: [DVec3; 2], p1: DVec3, t: f64) -> DVec3 {
    let s = 1.0 - t;
    p0 * (s * s * s) + c[0] * (3.0 * s * s * t) + c[1] * (3.0 * s * t * t) + p1 * (t * t * t)
}

/// Point at `t` on the PN edge curve from `p0` to `p1`.
#[inline]
pub fn edge_point(p0: DVec3, n0: DVec3, p1: DVec3, n1: DVec3, t: f64) -> DVec3 {
    cubic(p0, edge_controls(p0, n0, p1, n1), p1, t)
}

/// The cubic Bézier triangle from corners and the six edge control points,
/// `e[k]` being the controls of side `k` (corner `k` → corner `k+1`).
#[inline]
pub fn patch_from_controls(p: &[DVec3; 3], e: &[[DVec3; 2]; 3], b: [f64; 3]) -> DVec3 {
    let [u, v, w] = b;
    let ee = (e[0][0] + e[0][1] + e[1][0] + e[1][1] + e[2][0] + e[2][1]) / 6.0;
    let vv = (p[0] + p[1] + p[2]) / 3.0;
    let b111 = ee + (ee - vv) * 0.5;
    // Side 0: p0 -> p1 (b210 = e[0][0], b120 = e[0][1]); side 1: p1 -> p2
    // (b021 = e[1][0], b012 = e[1][1]); side 2: p2 -> p0 (b102 = e[2][0],
    // b201 = e[2][1]).
    p[0] * (u * u * u)
        + p[1] * (v * v * v)
        + p[2] * (w * w * w)
        + e[0][0] * (3.0 * u * u * v)
        + e[0][1] * (3.0 * u * v * v)
        + e[1][0] * (3.0 * v * v * w)
        + e[1][1] * (3.0 * v * w * w)
        + e[2][0] * (3.0 * w * w * u)
        + e[2][1] * (3.0 * w * u * u)
        + b111 * (6.0 * u * v * w)
}

/// Point of the PN triangle with corners `p` and corner normals `n` at
/// barycentric `b`.
#[inline]
pub fn patch_point(p: &[DVec3; 3], n: &[DVec3; 3], b: [f64; 3]) -> DVec3 {
    let e = [
        edge_controls(p[0], n[0], p[1], n[1]),
        edge_controls(p[1], n[1], p[2], n[2]),
        edge_controls(p[2], n[2], p[0], n[0]),
    ];
    patch_from_controls(p, &e, b)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn flat_normals_keep_the_triangle_flat() {
        let p = [DVec3::ZERO, DVec3::X, DVec3::Y];
        let n = [DVec3::Z; 3];
        let q = patch_point(&p, &n, [0.2, 0.3, 0.5]);
        assert!(q.z.abs() < 1e-15);
        assert!((q - DVec3::new(0.3, 0.5, 0.0)).length() < 1e-15);
    }

    #[test]
    fn patch_boundary_is_the_edge_curve() {
        let p = [DVec3::ZERO, DVec3::X, DVec3::new(0.3, 0.9, 0.1)];
        let n = [
            DVec3::new(-0.3, -0.2, 1.0).normalize(),
            DVec3::new(0.4, 0.0, 1.0).normalize(),
            DVec3::new(0.0, 0.5, 1.0).normalize(),
        ];
        for t in [0.1, 0.5, 0.77] {
            let a = patch_point(&p, &n, [1.0 - t, t, 0.0]);
            let b = edge_point(p[0], n[0], p[1], n[1], t);
            assert!((a - b).length() < 1e-14);
        }
    }
}
