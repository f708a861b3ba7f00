//! Formula (21b): operations of SaarCOR's ray-triangle search for a frame,
//!
//! ```text
//! N_SaarCOR = 2^(2 S) R T_R (n_trav N_trav + N_trans + N_inter)
//! ```
//!
//! `4^S R` sample rays, each testing `T_R` triangles (one transformation
//! and one intersection each) after `n_trav` kd-tree traversal steps per
//! tested triangle. The print shows a coefficient 4 in the bracket; this
//! reading puts it on the traversal term (`n_trav = 4`, the default), the
//! only placement for which the article's ideal case is cheaper than SaarCOR
//! already without supersampling. `docs/cost.md` gives the reasoning and the
//! effect of the alternative `n_trav = 1`.

use serde::Serialize;

use crate::error::{check_at_least, CostError};
use crate::ops::OpCounts;
use crate::supersample::Levels;
use crate::table3;

/// The default kd-tree traversal steps per tested triangle (the `4` of (21b)).
pub const DEFAULT_TRAVERSAL_PER_TRIANGLE: f64 = 4.0;

/// Inputs of (21b).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct SaarcorParams {
    /// `R`: rays without supersampling (pixels).
    pub rays: f64,
    /// `T_R`: triangles tested per ray (SaarCOR's own scene statistics).
    pub tri_per_ray: f64,
    /// `S`: supersampling levels (`4^S` rays per pixel).
    pub levels: Levels,
    /// `n_trav`: traversal steps per tested triangle (default 4).
    pub traversal_per_triangle: f64,
}

impl SaarcorParams {
    /// Checks the parameters.
    pub fn validate(&self) -> Result<(), CostError> {
        check_at_least("rays", self.rays, 1.0, "a finite count >= 1")?;
        check_at_least(
            "saarcor-tri-per-ray",
            self.tri_per_ray,
            0.0,
            "a finite average >= 0",
        )?;
        check_at_least(
            "trav-per-tri",
            self.traversal_per_triangle,
            0.0,
            "a finite average >= 0",
        )?;
        Ok(())
    }
}

/// (21b) block by block.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct SaarcorCost {
    /// Sample rays traced, `4^S R`.
    pub sample_rays: f64,
    /// Traversal steps, `4^S R T_R n_trav`.
    pub traversal_steps: f64,
    /// Their operations.
    pub traversal_ops: OpCounts,
    /// Ray-triangle tests (transformation + intersection), `4^S R T_R`.
    pub triangle_tests: f64,
    /// Transformation operations.
    pub transformation_ops: OpCounts,
    /// Intersection operations.
    pub intersection_ops: OpCounts,
}

impl SaarcorCost {
    /// `N_SaarCOR`.
    pub fn total(&self) -> OpCounts {
        self.traversal_ops + self.transformation_ops + self.intersection_ops
    }
}

/// Evaluates (21b).
pub fn saarcor(p: &SaarcorParams) -> Result<SaarcorCost, CostError> {
    p.validate()?;
    let sample_rays = p.levels.samples() as f64 * p.rays;
    let triangle_tests = sample_rays * p.tri_per_ray;
    let traversal_steps = triangle_tests * p.traversal_per_triangle;
    Ok(SaarcorCost {
        sample_rays,
        traversal_steps,
        traversal_ops: table3::SAARCOR_TRAVERSAL * traversal_steps,
        triangle_tests,
        transformation_ops: table3::SAARCOR_TRANSFORMATION * triangle_tests,
        intersection_ops: table3::SAARCOR_INTERSECTION * triangle_tests,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_ray_one_triangle_costs_four_steps_and_one_test() {
        let c = saarcor(&SaarcorParams {
            rays: 1.0,
            tri_per_ray: 1.0,
            levels: Levels::NONE,
            traversal_per_triangle: DEFAULT_TRAVERSAL_PER_TRIANGLE,
        })
        .unwrap();
        assert_eq!(c.total().total(), 4.0 * 21.0 + 18.0 + 6.0);
    }

    #[test]
    fn cost_is_proportional_to_sample_rays() {
        let at = |s| {
            saarcor(&SaarcorParams {
                rays: 1000.0,
                tri_per_ray: 7.0,
                levels: Levels::new(s).unwrap(),
                traversal_per_triangle: 4.0,
            })
            .unwrap()
            .total()
            .total()
        };
        assert_eq!(at(1), 4.0 * at(0));
        assert_eq!(at(3), 64.0 * at(0));
    }
}
