//! The special processor simulated on a real triangle stream: blocks of
//! lattice triangles (from a packed file or a quantized mesh) go through
//! the datapath (datapath.rs), which writes the frame and records each
//! triangle's work; the work drives the cycle model (pipeline.rs). The frame
//! is compared with the software renderer's `paper` frame for the same
//! stream, camera and options, and the renderer's counters with the
//! datapath's.

use serde::Serialize;
use uts_format::{Lattice, LatticeTriangle};
use uts_render::cull::{cull_block, BlockBounds, Culled};
use uts_render::framebuffer::FrameBuffer;
use uts_render::options::Method;
use uts_render::{
    Camera, Counters, Frame, LatticeBox, LatticeView, RenderError, RenderOptions, StreamRenderer,
};

use crate::datapath::Datapath;
use crate::error::CostError;
use crate::pipeline::{simulate, Hardware, PipelineReport, StreamItem};

/// One block of the stream.
#[derive(Clone, Copy, Debug)]
pub struct StreamBlock<'a> {
    /// Its triangles, in stream order.
    pub triangles: &'a [LatticeTriangle],
    /// Its bounds, when the source knows them (then a block outside the view
    /// or facing away is skipped whole, as the renderer does).
    pub bounds: Option<BlockBounds>,
    /// Bits the block occupies on the bus (its record in the file); spread
    /// evenly over its triangles.
    pub bits: f64,
}

/// Everything a simulated frame needs.
#[derive(Clone, Copy, Debug)]
pub struct FrameSetup {
    /// The camera.
    pub camera: Camera,
    /// The stream's lattice.
    pub lattice: Lattice,
    /// A box holding every vertex of the stream.
    pub scene: LatticeBox,
    /// Render options (the method is forced to `paper`).
    pub options: RenderOptions,
}

/// Why a simulation cannot run.
#[derive(Debug, thiserror::Error)]
pub enum SimulateError {
    /// The frame cannot be set up (camera, range, lattice).
    #[error(transparent)]
    Render(#[from] RenderError),
    /// A hardware parameter is unusable.
    #[error(transparent)]
    Cost(#[from] CostError),
}

/// Summary of the stream's work.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct WorkSummary {
    /// Triangles offered.
    pub triangles: u64,
    /// Triangles in blocks culled whole (not streamed to the processor).
    pub triangles_in_culled_blocks: u64,
    /// Triangles through stage 1 that went on to stage 2.
    pub drawn: u64,
    /// Splits in stage 2 (3 midpoint evaluations each).
    pub splits: u64,
    /// Distinct child vertices made (see `TriangleWork::child_vertices`).
    pub child_vertices: u64,
    /// Leaf children tested.
    pub leaves: u64,
    /// Hits written.
    pub hits: u64,
    /// Deepest Sierpinski level used.
    pub max_levels: u8,
    /// Triangles by leaf count: 0, 1, 2-4, 5-16, 17-64, more.
    pub leaves_histogram: [u64; 6],
    /// Average bits per streamed triangle on the bus.
    pub bits_per_triangle: f64,
}

/// A simulated frame.
pub struct Simulated {
    /// Per-triangle work, in stream order (blocks culled whole left out).
    pub items: Vec<StreamItem>,
    /// The datapath's event counts, in the renderer's terms.
    pub counters: Counters,
    /// Work summary.
    pub work: WorkSummary,
    /// The frame written by the datapath.
    pub frame: Frame,
}

/// Runs the datapath over a stream.
pub fn run_datapath(
    setup: &FrameSetup,
    blocks: &[StreamBlock<'_>],
) -> Result<Simulated, SimulateError> {
    let opts = setup.options.with_method(Method::Paper);
    let grid = setup
        .camera
        .ray_grid(opts.supersample.per_axis())
        .map_err(RenderError::from)?;
    let view = LatticeView::new(&grid, &setup.lattice, setup.scene).map_err(RenderError::from)?;
    let fb = FrameBuffer::new(grid.width, grid.height);
    let mut dp = Datapath::new();
    let mut c = Counters::default();
    let mut items = Vec::new();
    let mut work = WorkSummary::default();
    let mut bits = 0.0;
    for b in blocks {
        work.triangles += b.triangles.len() as u64;
        if let Some(bounds) = &b.bounds {
            if let Some(Culled::View | Culled::Facing) =
                cull_block(&view, bounds, opts.culling == uts_render::FaceCulling::Back)
            {
                work.triangles_in_culled_blocks += b.triangles.len() as u64;
                continue;
            }
        }
        let per = if b.triangles.is_empty() {
            0.0
        } else {
            b.bits / b.triangles.len() as f64
        };
        for t in b.triangles {
            c.triangles += 1;
            let w = dp.process(&view, &fb, t, opts.culling, opts.subdivision, &mut c);
            work.drawn += w.drawn as u64;
            work.splits += w.splits as u64;
            work.child_vertices += w.child_vertices as u64;
            work.leaves += w.leaves as u64;
            work.hits += w.hits as u64;
            work.max_levels = work.max_levels.max(w.levels);
            let bin = match w.leaves {
                0 => 0,
                1 => 1,
                2..=4 => 2,
                5..=16 => 3,
                17..=64 => 4,
                _ => 5,
            };
            work.leaves_histogram[bin] += 1;
            bits += per;
            items.push(StreamItem {
                record_bits: per,
                work: w,
            });
        }
    }
    work.bits_per_triangle = if items.is_empty() {
        0.0
    } else {
        bits / items.len() as f64
    };
    let frame = Frame::from_words(
        grid.width,
        grid.height,
        grid.k,
        &fb.words(),
        setup.lattice.dl_m,
    );
    Ok(Simulated {
        items,
        counters: c,
        work,
        frame,
    })
}

/// The software renderer's `paper` frame and counters for the same stream.
pub fn run_renderer(
    setup: &FrameSetup,
    blocks: &[StreamBlock<'_>],
) -> Result<(Frame, Counters), SimulateError> {
    let opts = setup.options.with_method(Method::Paper);
    let mut r = StreamRenderer::new(&setup.camera, &setup.lattice, setup.scene, opts)?;
    for b in blocks {
        r.render_block(b.triangles, b.bounds.as_ref());
    }
    let out = r.finish();
    Ok((out.frame, out.stats.counters))
}

/// How the simulated frame compares with the renderer's.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Agreement {
    /// Samples in the frame.
    pub samples: u64,
    /// Samples where both frames hold the same hit (or both none).
    pub samples_equal: u64,
    /// Samples covered by the simulated frame.
    pub covered: u64,
    /// True when every sample is equal.
    pub frames_equal: bool,
    /// True when every counter (children, writes, misses, culls) is equal.
    pub counters_equal: bool,
}

/// Compares two frames and two sets of counters.
pub fn agreement(sim: &Frame, sim_c: &Counters, rend: &Frame, rend_c: &Counters) -> Agreement {
    let samples_equal = sim
        .hits
        .iter()
        .zip(&rend.hits)
        .filter(|(a, b)| a == b)
        .count() as u64;
    let samples = sim.hits.len() as u64;
    Agreement {
        samples,
        samples_equal,
        covered: sim.covered() as u64,
        frames_equal: sim.hits.len() == rend.hits.len() && samples_equal == samples,
        counters_equal: sim_c == rend_c,
    }
}

/// A whole simulated frame: datapath, cycles, and (optionally) the check
/// against the renderer.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SimulationReport {
    /// The hardware simulated.
    pub hardware: Hardware,
    /// Samples per pixel.
    pub samples_per_pixel: u32,
    /// Work of the stream.
    pub work: WorkSummary,
    /// The cycle model's result.
    pub pipeline: PipelineReport,
    /// The datapath's counters.
    pub counters: Counters,
    /// The comparison with the software renderer, when it was run.
    pub agreement: Option<Agreement>,
}

/// Simulates a frame; with `check`, also renders it in software and compares.
pub fn simulate_frame(
    setup: &FrameSetup,
    blocks: &[StreamBlock<'_>],
    hw: &Hardware,
    check: bool,
) -> Result<(SimulationReport, Simulated), SimulateError> {
    let sim = run_datapath(setup, blocks)?;
    let pipeline = simulate(&sim.items, hw)?;
    let agreement = if check {
        let (f, c) = run_renderer(setup, blocks)?;
        Some(agreement(&sim.frame, &sim.counters, &f, &c))
    } else {
        None
    };
    Ok((
        SimulationReport {
            hardware: *hw,
            samples_per_pixel: setup.options.supersample.count(),
            work: sim.work,
            pipeline,
            counters: sim.counters,
            agreement,
        },
        sim,
    ))
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DVec3;
    use uts_render::quantize::quantize_mesh;
    use uts_render::{FaceCulling, Supersample};

    fn setup(
        ss: Supersample,
        culling: FaceCulling,
        w: u32,
        h: u32,
    ) -> (FrameSetup, Vec<LatticeTriangle>) {
        let mesh = uts_mesh::procedural::icosphere(3);
        let (lattice, tris) = quantize_mesh(&mesh, 1e-3).unwrap();
        let scene = LatticeBox::around(&tris).unwrap();
        let camera = Camera::new(DVec3::new(0.3, 0.2, 3.5), DVec3::ZERO, DVec3::Y, 40.0, w, h);
        let options = RenderOptions::default()
            .with_supersample(ss)
            .with_culling(culling);
        (
            FrameSetup {
                camera,
                lattice,
                scene,
                options,
            },
            tris,
        )
    }

    #[test]
    fn simulated_frame_equals_the_renderers_frame() {
        for ss in [Supersample::X1, Supersample::X4, Supersample::X16] {
            for culling in [FaceCulling::Back, FaceCulling::None] {
                let (s, tris) = setup(ss, culling, 48, 36);
                // Two blocks, the second with bounds, to exercise culling too.
                let (a, b) = tris.split_at(tris.len() / 2);
                let bounds = BlockBounds {
                    bbox: LatticeBox::around(b).unwrap(),
                    cone: None,
                };
                let blocks = [
                    StreamBlock {
                        triangles: a,
                        bounds: None,
                        bits: 16.0 * a.len() as f64,
                    },
                    StreamBlock {
                        triangles: b,
                        bounds: Some(bounds),
                        bits: 16.0 * b.len() as f64,
                    },
                ];
                let (r, sim) = simulate_frame(&s, &blocks, &Hardware::default(), true).unwrap();
                let ag = r.agreement.unwrap();
                assert!(ag.frames_equal, "{ss:?} {culling:?}: {ag:?}");
                assert!(ag.counters_equal, "{ss:?} {culling:?}: {:?}", r.counters);
                assert!(ag.covered > 100, "{ag:?}");
                assert_eq!(sim.items.len() as u64, r.pipeline.triangles);
                assert_eq!(r.work.hits, r.counters.writes);
                assert_eq!(4 * r.work.splits, r.counters.children);
                assert!(r.work.child_vertices <= 3 * r.work.splits);
                if ss == Supersample::X16 {
                    assert!(r.work.max_levels >= 1, "{:?}", r.work);
                }
            }
        }
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig::with_cases(24))]
        /// Any view of the sphere: the simulated frame and counters equal the renderer's.
        #[test]
        fn frames_agree_from_any_view(
            az in 0.0f64..std::f64::consts::TAU, el in -1.4f64..1.4, dist in 1.3f64..6.0, ss in 0usize..3, back in proptest::bool::ANY,
        ) {
            let ss = [Supersample::X1, Supersample::X4, Supersample::X16][ss];
            let culling = if back { FaceCulling::Back } else { FaceCulling::None };
            let (mut s, tris) = setup(ss, culling, 24, 18);
            s.camera.eye_m = [dist * el.cos() * az.cos(), dist * el.sin(), dist * el.cos() * az.sin()];
            let blocks = [StreamBlock { triangles: &tris, bounds: None, bits: 0.0 }];
            let sim = run_datapath(&s, &blocks).unwrap();
            let (f, c) = run_renderer(&s, &blocks).unwrap();
            let ag = agreement(&sim.frame, &sim.counters, &f, &c);
            proptest::prop_assert!(ag.frames_equal && ag.counters_equal, "{:?}", ag);
        }
    }

    #[test]
    fn a_changed_datapath_would_be_caught() {
        // The check is not vacuous: a frame from another camera differs.
        let (s, tris) = setup(Supersample::X1, FaceCulling::Back, 48, 36);
        let blocks = [StreamBlock {
            triangles: &tris,
            bounds: None,
            bits: 0.0,
        }];
        let sim = run_datapath(&s, &blocks).unwrap();
        let mut moved = s;
        moved.camera.eye_m[0] += 0.01;
        let (f, c) = run_renderer(&moved, &blocks).unwrap();
        let ag = agreement(&sim.frame, &sim.counters, &f, &c);
        assert!(!ag.frames_equal);
    }
}
