//! Formula (21a): operations of the proposed renderer for a whole frame,
//!
//! ```text
//! N_prop = T (3 N_vert + (V - 3) N'_vert + K N_test) + 2^(2 S) R T_R N_t
//! ```
//!
//! `T` scene triangles, each processed at stage 1 (three vertices at the
//! full per-vertex cost), subdivided to `S` Sierpinski levels (`V - 3` child
//! vertices at the bracketed cost of Table 3) and tested (7) as `K = 4^S`
//! children; `t` (10) is computed once per hit, and hits are `4^S R` sample
//! rays times `T_R` triangles met per ray. The reconstruction of the garbled
//! print and why this reading is taken is in `docs/cost.md`. As the article
//! notes, (21a) subdivides every triangle to the level needed at `Dmin`,
//! which over-counts the work of a renderer that subdivides adaptively.

use serde::Serialize;

use crate::error::{check_at_least, CostError};
use crate::ops::OpCounts;
use crate::supersample::Levels;
use crate::table3;

/// Inputs of (21a).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct ProposedParams {
    /// `T`: triangles in the scene (of the UTS, before on-the-fly subdivision).
    pub triangles: f64,
    /// `R`: projection rays without supersampling (pixels).
    pub rays: f64,
    /// `T_R`: average triangles met per ray (hits per sample ray).
    pub tri_per_ray: f64,
    /// `S`: supersampling levels.
    pub levels: Levels,
}

impl ProposedParams {
    /// Checks the parameters (finite, `T >= 0`, `R >= 1`, `T_R >= 0`).
    pub fn validate(&self) -> Result<(), CostError> {
        check_at_least("triangles", self.triangles, 0.0, "a finite count >= 0")?;
        check_at_least("rays", self.rays, 1.0, "a finite count >= 1")?;
        check_at_least(
            "tri-per-ray",
            self.tri_per_ray,
            0.0,
            "a finite average >= 0",
        )?;
        Ok(())
    }
}

/// (21a) block by block: the events of each block and their operations.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct ProposedCost {
    /// Vertices processed at stage 1, `3 T`.
    pub vertices: f64,
    /// Their operations, `3 T N_vert`.
    pub vertex_ops: OpCounts,
    /// Child vertices made by subdivision, `(V - 3) T`.
    pub child_vertices: f64,
    /// Their operations, `(V - 3) T N'_vert`.
    pub child_vertex_ops: OpCounts,
    /// Intersection tests (7), `K T`.
    pub tests: f64,
    /// Their operations, `K T N_test`.
    pub test_ops: OpCounts,
    /// Hits (`t` computed and written), `4^S R T_R`.
    pub hits: f64,
    /// Their operations, `4^S R T_R N_t`.
    pub t_ops: OpCounts,
}

impl ProposedCost {
    /// The sum of every block, `N_prop`.
    pub fn total(&self) -> OpCounts {
        self.vertex_ops + self.child_vertex_ops + self.test_ops + self.t_ops
    }
}

/// Evaluates (21a).
pub fn proposed(p: &ProposedParams) -> Result<ProposedCost, CostError> {
    p.validate()?;
    let s = p.levels.sierpinski();
    let vertices = 3.0 * p.triangles;
    let child_vertices = s.child_vertices() as f64 * p.triangles;
    let tests = s.triangles as f64 * p.triangles;
    let hits = p.levels.samples() as f64 * p.rays * p.tri_per_ray;
    Ok(ProposedCost {
        vertices,
        vertex_ops: table3::per_vertex() * vertices,
        child_vertices,
        child_vertex_ops: table3::per_child_vertex() * child_vertices,
        tests,
        test_ops: table3::INTERSECTION_TEST * tests,
        hits,
        t_ops: table3::PARAMETER_T * hits,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn p(t: f64, r: f64, tr: f64, s: u32) -> ProposedParams {
        ProposedParams {
            triangles: t,
            rays: r,
            tri_per_ray: tr,
            levels: Levels::new(s).unwrap(),
        }
    }

    #[test]
    fn one_triangle_without_supersampling_is_three_vertices_a_test_and_a_t() {
        let c = proposed(&p(1.0, 1.0, 1.0, 0)).unwrap();
        assert_eq!(c.total().total(), 3.0 * 24.0 + 4.0 + 5.0);
        assert_eq!(c.child_vertices, 0.0);
    }

    #[test]
    fn one_level_adds_three_child_vertices_and_three_tests() {
        let c0 = proposed(&p(1.0, 1.0, 0.0, 0)).unwrap();
        let c1 = proposed(&p(1.0, 1.0, 0.0, 1)).unwrap();
        assert_eq!(
            c1.total().total() - c0.total().total(),
            3.0 * 11.0 + 3.0 * 4.0
        );
    }

    #[test]
    fn bad_parameters_are_errors() {
        assert!(proposed(&p(f64::NAN, 1.0, 1.0, 0)).is_err());
        assert!(proposed(&p(1.0, 0.0, 1.0, 0)).is_err());
        assert!(proposed(&p(1.0, 1.0, -1.0, 0)).is_err());
        assert!(proposed(&p(f64::INFINITY, 1.0, 1.0, 0)).is_err());
    }
}
