//! The article's Table 3: operations per block for the proposed renderer (per
//! vertex of a UTS triangle, and per vertex of a Sierpinski child, the values
//! in brackets) and per ray step for SaarCOR; and the vertex and triangle
//! counts of Sierpinski subdivision used by (21a).
//!
//! Proposed approach (integer arithmetic):
//!
//! | block | add | mul | div | cmp | shift |
//! |---|---|---|---|---|---|
//! | pixel size `l_vi` (`l_vk`) | 3 (1) | 3 (0) | 0 (0) | 0 (0) | 2 (2) |
//! | row index `N_Zvi` | 4 (2) | 3 (0) | 1 (1) | 0 (0) | 0 (1) |
//! | column index `N_Yvi` | 4 (2) | 3 (0) | 1 (1) | 0 (0) | 0 (1) |
//! | intersection test (7), per triangle | 0 | 0 | 0 | 4 | 0 |
//! | parameter `t` (10), per hit | 2 | 3 | 0 | 0 | 0 |
//!
//! SaarCOR (floating point), per ray and triangle step:
//! traversal 4 add, 4 mul, 13 cmp; transformation 9 add, 9 mul;
//! intersection 3 add, 2 mul, 1 div.

use serde::Serialize;

use crate::ops::OpCounts;

/// Pixel size `l_vi` of a vertex of a UTS triangle.
pub const PIXEL_SIZE: OpCounts = OpCounts::new(3.0, 3.0, 0.0, 0.0, 2.0);
/// Row index (position pointer) `N_Zvi` (5).
pub const ROW_INDEX: OpCounts = OpCounts::new(4.0, 3.0, 1.0, 0.0, 0.0);
/// Column index (position pointer) `N_Yvi` (6).
pub const COLUMN_INDEX: OpCounts = OpCounts::new(4.0, 3.0, 1.0, 0.0, 0.0);
/// Pixel size `l_vk` of a child vertex, the average (14) of its parents'.
pub const CHILD_PIXEL_SIZE: OpCounts = OpCounts::new(1.0, 0.0, 0.0, 0.0, 2.0);
/// Row index of a child vertex.
pub const CHILD_ROW_INDEX: OpCounts = OpCounts::new(2.0, 0.0, 1.0, 0.0, 1.0);
/// Column index of a child vertex.
pub const CHILD_COLUMN_INDEX: OpCounts = OpCounts::new(2.0, 0.0, 1.0, 0.0, 1.0);
/// Intersection test (7), once per (child) triangle: four comparisons.
pub const INTERSECTION_TEST: OpCounts = OpCounts::new(0.0, 0.0, 0.0, 4.0, 0.0);
/// Parameter `t` (10) of a hit.
pub const PARAMETER_T: OpCounts = OpCounts::new(2.0, 3.0, 0.0, 0.0, 0.0);

/// SaarCOR traversal, one kd-tree step.
pub const SAARCOR_TRAVERSAL: OpCounts = OpCounts::new(4.0, 4.0, 0.0, 13.0, 0.0);
/// SaarCOR transformation of the ray into a triangle's unit space.
pub const SAARCOR_TRANSFORMATION: OpCounts = OpCounts::new(9.0, 9.0, 0.0, 0.0, 0.0);
/// SaarCOR intersection in unit-triangle space.
pub const SAARCOR_INTERSECTION: OpCounts = OpCounts::new(3.0, 2.0, 1.0, 0.0, 0.0);

/// `N_vert`: one vertex of a UTS triangle (row 1 of Table 3): 11 add, 9 mul,
/// 2 div, 2 shift = 24 operations.
pub fn per_vertex() -> OpCounts {
    PIXEL_SIZE + ROW_INDEX + COLUMN_INDEX
}

/// `N'_vert`: one vertex of a Sierpinski child (the bracketed values):
/// 5 add, 2 div, 4 shift = 11 operations.
pub fn per_child_vertex() -> OpCounts {
    CHILD_PIXEL_SIZE + CHILD_ROW_INDEX + CHILD_COLUMN_INDEX
}

/// Sierpinski subdivision of one triangle to `levels` levels: the article's
/// `V = 0.5 (2^S + 2)(2^S + 1)` vertices and `K = 4^S` triangles.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub struct Sierpinski {
    /// Levels `S`.
    pub levels: u32,
    /// Vertices `V` after `S` levels, the three originals included.
    pub vertices: u64,
    /// Triangles `K = 4^S`.
    pub triangles: u64,
}

impl Sierpinski {
    /// Largest number of levels the counts are defined for (`4^S` fits `u64`
    /// with room; more levels than this have no physical meaning here).
    pub const MAX_LEVELS: u32 = 24;

    /// Counts after `levels` levels, `None` above [`Sierpinski::MAX_LEVELS`].
    pub fn new(levels: u32) -> Option<Sierpinski> {
        if levels > Self::MAX_LEVELS {
            return None;
        }
        let n = 1u64 << levels; // segments per edge, 2^S
        Some(Sierpinski {
            levels,
            vertices: (n + 2) * (n + 1) / 2,
            triangles: n * n,
        })
    }

    /// Vertices made by subdivision: `V - 3`.
    pub fn child_vertices(&self) -> u64 {
        self.vertices - 3
    }

    /// Edge-midpoint evaluations when the subdivision is a recursion that
    /// splits every triangle on its own (as a depth-first software renderer
    /// does): 3 per split, `4^S - 1` in all; inner edges are evaluated by both
    /// triangles sharing them, so this exceeds `V - 3` for `S >= 2`.
    pub fn midpoints_recursive(&self) -> u64 {
        self.triangles - 1
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn per_vertex_sums_match_table_3() {
        assert_eq!(per_vertex(), OpCounts::new(11.0, 9.0, 2.0, 0.0, 2.0));
        assert_eq!(per_vertex().total(), 24.0);
        assert_eq!(per_child_vertex(), OpCounts::new(5.0, 0.0, 2.0, 0.0, 4.0));
        assert_eq!(per_child_vertex().total(), 11.0);
        assert_eq!(
            (SAARCOR_TRAVERSAL + SAARCOR_TRANSFORMATION + SAARCOR_INTERSECTION).total(),
            45.0
        );
    }

    #[test]
    fn sierpinski_counts_match_a_triangular_grid() {
        // Level S: a triangular grid with n = 2^S segments per edge has
        // (n+1)(n+2)/2 vertices and n^2 triangles.
        let expect = [
            (0, 3, 1),
            (1, 6, 4),
            (2, 15, 16),
            (3, 45, 64),
            (4, 153, 256),
        ];
        for (s, v, k) in expect {
            let c = Sierpinski::new(s).unwrap();
            assert_eq!((c.vertices, c.triangles), (v, k), "level {s}");
        }
        assert!(Sierpinski::new(Sierpinski::MAX_LEVELS + 1).is_none());
        // Euler on the subdivided disc: V - E + F = 1 with E = (3F + 3n) / 2.
        for s in 0..12 {
            let c = Sierpinski::new(s).unwrap();
            let n = 1u64 << s;
            let e = (3 * c.triangles + 3 * n) / 2;
            assert_eq!(c.vertices + c.triangles, e + 1);
            assert!(c.midpoints_recursive() >= c.child_vertices());
        }
    }
}
