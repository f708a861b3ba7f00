//! Phong tessellation (Boubekeur and Alexa, "Phong Tessellation", SIGGRAPH
//! Asia 2008), shape factor `alpha = 3/4`.
//!
//! The linear point `p* = sum b_i P_i` is projected onto each corner's
//! tangent plane, `pi_i(q) = q - ((q - P_i) · N_i) N_i`, and the projections
//! are blended with the same barycentric weights:
//! `P = (1 - alpha) p* + alpha sum b_i pi_i(p*)`. On an edge only its two
//! endpoints contribute, so the edge curve depends on the edge alone. The
//! surface is quadratic and C0 across edges.

use glam::DVec3;

/// The shape factor used by uts (the paper's recommended 3/4).
pub const SHAPE_FACTOR: f64 = 0.75;

#[inline]
fn project(q: DVec3, p: DVec3, n: DVec3) -> DVec3 {
    q - n * (q - p).dot(n)
}

/// Point at `t` on the Phong edge curve from `p0` (normal `n0`) to `p1`.
#[inline]
pub fn edge_point(p0: DVec3, n0: DVec3, p1: DVec3, n1: DVec3, t: f64) -> DVec3 {
    let q = p0 * (1.0 - t) + p1 * t;
    let proj = project(q, p0, n0) * (1.0 - t) + project(q, p1, n1) * t;
    q * (1.0 - SHAPE_FACTOR) + proj * SHAPE_FACTOR
}

/// Point of the Phong triangle at barycentric `b`.
#[inline]
pub fn patch_point(p: &[DVec3; 3], n: &[DVec3; 3], b: [f64; 3]) -> DVec3 {
    let q = p[0] * b[0] + p[1] * b[1] + p[2] * b[2];
    let proj = project(q, p[0], n[0]) * b[0]
        + project(q, p[1], n[1]) * b[1]
        + project(q, p[2], n[2]) * b[2];
    q * (1.0 - SHAPE_FACTOR) + proj * SHAPE_FACTOR
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn edge_of_patch_is_edge_curve_and_flat_stays_flat() {
        let p = [DVec3::ZERO, DVec3::X, DVec3::new(0.2, 1.0, 0.0)];
        let n = [
            DVec3::new(-0.3, 0.0, 1.0).normalize(),
            DVec3::new(0.3, 0.1, 1.0).normalize(),
            DVec3::Z,
        ];
        let a = patch_point(&p, &n, [0.0, 0.4, 0.6]);
        let b = edge_point(p[1], n[1], p[2], n[2], 0.6);
        assert!((a - b).length() < 1e-15);
        let flat = patch_point(&p, &[DVec3::Z; 3], [0.2, 0.3, 0.5]);
        assert!(flat.z.abs() < 1e-15);
    }
}
