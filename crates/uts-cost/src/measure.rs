//! Counted operations against the model: the software renderer's event
//! counts per stage on a real stream, priced with Table 3, beside (21a) for
//! the same `T`, `R` and supersampling, and `K_op` (22) of both against
//! (21b).
//!
//! What is counted, per block of Table 3 (from the renderer's `Counters`;
//! the datapath of the simulator reproduces every one of them exactly, which
//! is checked on each measurement):
//! - stage-1 vertices: `3 x` triangles that reached stage 1 (after whole
//!   blocks were culled, without the out-of-range ones);
//! - child vertices: the distinct vertices of each triangle's split tree,
//!   made once when stage 2 forms all children at once (the article's
//!   accounting, `V - 3` for a full tree); the renderer's depth-first
//!   recursion evaluates `3` midpoints per split (`children / 4` splits),
//!   so inner edges twice; that number is reported beside it;
//! - intersection tests (7): the leaves of the split trees. The renderer
//!   does not count them apart from the children it drops off the grid, so
//!   this one number is the datapath's;
//! - `t` (10) and writes: the renderer's `writes`.
//!
//! Why the two differ (each reported block carries its reason):
//! - (21a) splits every triangle to `S` levels, as needed at `Dmin`; the
//!   renderer splits only triangles whose pointers span two or more cells
//!   (13) and never splits back-facing, near or off-grid ones;
//! - (21a) tests `4^S` children of every triangle; the renderer tests the
//!   leaves of its adaptive trees only;
//! - (21a) computes stage 1 for all `T`; the renderer skips blocks culled
//!   whole by their bounds and normal cones;
//! - the `t` term uses `T_R`, which the model takes from the measurement
//!   (hits per sample ray) unless it is given, so it agrees by construction.

use serde::Serialize;
use uts_render::Counters;

use crate::kop::Kop;
use crate::ops::OpCounts;
use crate::proposed::{proposed, ProposedCost, ProposedParams};
use crate::saarcor::{saarcor, SaarcorCost, SaarcorParams};
use crate::simulate::{run_datapath, run_renderer, FrameSetup, SimulateError, StreamBlock};
use crate::supersample::Levels;
use crate::table3;

/// One block of Table 3, counted and modelled.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct BlockCount {
    /// Which block.
    pub block: &'static str,
    /// Events counted (vertices, child vertices, tests, hits).
    pub counted_events: f64,
    /// Their operations.
    pub counted_ops: OpCounts,
    /// Events by (21a).
    pub model_events: f64,
    /// Their operations.
    pub model_ops: OpCounts,
    /// `counted / model` operations (all kinds); `None` where the model
    /// predicts none (child vertices at `S = 0`).
    pub ratio: Option<f64>,
    /// Why they differ.
    pub why: &'static str,
}

/// A measurement at one supersampling.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Measurement {
    /// Supersampling levels `S`.
    pub levels: u32,
    /// Samples per pixel.
    pub samples_per_pixel: u64,
    /// `T`: triangles in the stream (all blocks).
    pub triangles: u64,
    /// `R`: pixels of the camera.
    pub rays: u64,
    /// Sample rays `4^S R`.
    pub sample_rays: u64,
    /// The renderer's counters.
    pub counters: Counters,
    /// True when the simulator's datapath counted exactly the same.
    pub datapath_counters_equal: bool,
    /// Edge midpoints the renderer evaluated: `3 x children / 4`.
    pub renderer_midpoints: u64,
    /// Hits per sample ray, measured.
    pub tri_per_ray_measured: f64,
    /// `T_R` the model used.
    pub tri_per_ray_model: f64,
    /// Per block.
    pub blocks: Vec<BlockCount>,
    /// All counted operations.
    pub counted_total: OpCounts,
    /// (21a) by block.
    pub model: ProposedCost,
    /// (21a) summed.
    pub model_total: OpCounts,
    /// (21b) for the same `R` and `S`.
    pub saarcor: SaarcorCost,
    /// `K_op` from the counted operations.
    pub k_op_counted: Kop,
    /// `K_op` from (21a).
    pub k_op_model: Kop,
}

/// What the measurement compares against.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct MeasureOptions {
    /// `T_R` of the proposed approach for (21a); `None` (default) takes the
    /// measured hits per sample ray.
    pub tri_per_ray: Option<f64>,
    /// `T_R` of SaarCOR (default 1: one triangle tested per ray, its most
    /// favourable case).
    pub saarcor_tri_per_ray: f64,
    /// SaarCOR traversal steps per tested triangle (default 4).
    pub traversal_per_triangle: f64,
}

impl Default for MeasureOptions {
    fn default() -> Self {
        MeasureOptions {
            tri_per_ray: None,
            saarcor_tri_per_ray: 1.0,
            traversal_per_triangle: crate::saarcor::DEFAULT_TRAVERSAL_PER_TRIANGLE,
        }
    }
}

/// Renders the stream, counts, and compares with the model.
pub fn measure(
    setup: &FrameSetup,
    blocks: &[StreamBlock<'_>],
    opts: &MeasureOptions,
) -> Result<Measurement, SimulateError> {
    let levels = Levels::from_samples(setup.options.supersample.count() as u64)?;
    let (_, c) = run_renderer(setup, blocks)?;
    let sim = run_datapath(setup, blocks)?;
    let triangles: u64 = blocks.iter().map(|b| b.triangles.len() as u64).sum();
    let rays = setup.camera.width_px as u64 * setup.camera.height_px as u64;
    let sample_rays = rays * levels.samples();
    let measured_tr = c.writes as f64 / sample_rays as f64;
    let tr = opts.tri_per_ray.unwrap_or(measured_tr);
    let model = proposed(&ProposedParams {
        triangles: triangles as f64,
        rays: rays as f64,
        tri_per_ray: tr,
        levels,
    })?;
    let s = saarcor(&SaarcorParams {
        rays: rays as f64,
        tri_per_ray: opts.saarcor_tri_per_ray,
        levels,
        traversal_per_triangle: opts.traversal_per_triangle,
    })?;
    let vertices = 3.0 * (c.triangles - c.out_of_range) as f64;
    let child_vertices = sim.work.child_vertices as f64;
    let tests = sim.work.leaves as f64;
    let hits = c.writes as f64;
    let row = |block, ce: f64, per: OpCounts, me: f64, mo: OpCounts, why| {
        let co = per * ce;
        BlockCount {
            block,
            counted_events: ce,
            counted_ops: co,
            model_events: me,
            model_ops: mo,
            ratio: (mo.total() > 0.0).then(|| co.total() / mo.total()),
            why,
        }
    };
    let blocks_out = vec![
        row(
            "stage-1 vertices (l, N_Z, N_Y)",
            vertices,
            table3::per_vertex(),
            model.vertices,
            model.vertex_ops,
            "(21a) processes all T; the renderer skips blocks culled whole by bounds and normal cone",
        ),
        row(
            "child vertices (14)",
            child_vertices,
            table3::per_child_vertex(),
            model.child_vertices,
            model.child_vertex_ops,
            "(21a) splits every triangle S levels; the renderer splits only triangles spanning >= 2 cells (13), never culled ones",
        ),
        row(
            "intersection tests (7)",
            tests,
            table3::INTERSECTION_TEST,
            model.tests,
            model.test_ops,
            "(21a) tests 4^S children of every triangle; the renderer tests the leaves of its adaptive split trees",
        ),
        row(
            "parameter t (10), writes (12)",
            hits,
            table3::PARAMETER_T,
            model.hits,
            model.t_ops,
            if opts.tri_per_ray.is_none() {
                "T_R taken from the measurement (hits per sample ray): equal by construction"
            } else {
                "T_R given: hits = 4^S R T_R against the hits written"
            },
        ),
    ];
    let counted_total = blocks_out
        .iter()
        .fold(OpCounts::ZERO, |a, b| a + b.counted_ops);
    let model_total = model.total();
    let st = s.total();
    Ok(Measurement {
        levels: levels.get(),
        samples_per_pixel: levels.samples(),
        triangles,
        rays,
        sample_rays,
        counters: c,
        datapath_counters_equal: sim.counters == c,
        renderer_midpoints: 3 * (c.children / 4),
        tri_per_ray_measured: measured_tr,
        tri_per_ray_model: tr,
        blocks: blocks_out,
        counted_total,
        model,
        model_total,
        saarcor: s,
        k_op_counted: Kop::ratio(&counted_total, &st),
        k_op_model: Kop::ratio(&model_total, &st),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DVec3;
    use uts_render::quantize::quantize_mesh;
    use uts_render::{Camera, LatticeBox, RenderOptions, Supersample};

    /// A flat grid facing the camera whose cells are about one pixel: the
    /// article's assumptions hold, so the counts must be close to (21a).
    #[test]
    fn a_ultimate_grid_facing_the_camera_counts_what_the_model_predicts() {
        // 64 x 48 px, pixel angle 0.0112 rad: the 0.01 m cells are 0.89 px at 1 m.
        let mesh = uts_mesh::procedural::grid(56, 42, 0.01);
        let (lattice, tris) = quantize_mesh(&mesh, 1e-4).unwrap();
        let scene = LatticeBox::around(&tris).unwrap();
        let b = mesh.bounds();
        let c = b.center_m();
        let cam = Camera::new(
            DVec3::new(c.x as f64, c.y as f64, c.z as f64 + 1.0),
            DVec3::new(c.x as f64, c.y as f64, c.z as f64),
            DVec3::Y,
            2.0 * (0.5f64 * 48.0 * 0.0112).atan().to_degrees(),
            64,
            48,
        );
        let blocks = [StreamBlock {
            triangles: &tris,
            bounds: None,
            bits: 0.0,
        }];
        let setup = |ss| FrameSetup {
            camera: cam,
            lattice,
            scene,
            options: RenderOptions::default()
                .with_supersample(ss)
                .with_culling(uts_render::FaceCulling::None),
        };
        let m1 = measure(&setup(Supersample::X1), &blocks, &MeasureOptions::default()).unwrap();
        assert!(m1.datapath_counters_equal);
        // Stage 1 sees every triangle: the vertex block is exact.
        assert_eq!(m1.blocks[0].ratio, Some(1.0), "{:?}", m1.blocks[0]);
        // Sub-pixel triangles need no split at one sample per pixel.
        assert_eq!(m1.blocks[1].counted_events, 0.0);
        assert_eq!(m1.blocks[1].ratio, None);
        // Every triangle is tested once, as (21a) assumes at S = 0.
        assert_eq!(m1.blocks[2].ratio, Some(1.0), "{:?}", m1.blocks[2]);
        assert_eq!(m1.blocks[3].ratio, Some(1.0));
        // At 16 samples per pixel the adaptive splits stay below (21a)'s.
        let m16 = measure(
            &setup(Supersample::X16),
            &blocks,
            &MeasureOptions::default(),
        )
        .unwrap();
        assert!(m16.datapath_counters_equal);
        assert!(m16.blocks[1].counted_events > 0.0);
        assert!(m16.renderer_midpoints as f64 >= m16.blocks[1].counted_events);
        assert!(
            m16.blocks[1].ratio.unwrap() <= 1.0 && m16.blocks[2].ratio.unwrap() <= 1.0,
            "{:?}",
            m16.blocks
        );
        assert!(m16.counted_total.total() <= m16.model_total.total());
        // and the counted K_op falls with supersampling, as the model's does.
        assert!(m16.k_op_counted.all < m1.k_op_counted.all);
        assert!(m16.k_op_model.all < m1.k_op_model.all);
    }
}
