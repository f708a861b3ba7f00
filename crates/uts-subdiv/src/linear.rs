//! Linear (flat) evaluation: the midpoint / Sierpinski baseline.
//!
//! New points lie on the input's flat triangles: an edge point is the linear
//! interpolation of the edge's endpoints, an interior point the barycentric
//! combination of the corners. This is what recursive midpoint (Sierpinski)
//! subdivision of method.md §7 produces, so it keeps the facets of the input
//! exactly and serves as the baseline every normal-based scheme must beat.

use glam::DVec3;

/// Point at parameter `t` in `[0, 1]` on the segment `p0 → p1`.
#[inline]
pub fn edge_point(p0: DVec3, p1: DVec3, t: f64) -> DVec3 {
    p0 + (p1 - p0) * t
}

/// Point of the flat triangle `p` at barycentric coordinates `b`.
#[inline]
pub fn patch_point(p: &[DVec3; 3], b: [f64; 3]) -> DVec3 {
    p[0] * b[0] + p[1] * b[1] + p[2] * b[2]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn corners_and_edges_are_reproduced() {
        let p = [DVec3::ZERO, DVec3::X, DVec3::Y];
        assert_eq!(patch_point(&p, [1.0, 0.0, 0.0]), p[0]);
        assert_eq!(patch_point(&p, [0.0, 0.5, 0.5]), DVec3::new(0.5, 0.5, 0.0));
        assert_eq!(edge_point(p[1], p[2], 0.5), DVec3::new(0.5, 0.5, 0.0));
    }
}
