//! The streaming renderer: consumes blocks of lattice triangles from any
//! decoder, culls whole blocks by their bounds and normal cone, batches the
//! rest and draws each batch on all cores (rayon) into one shared frame
//! buffer. Memory: the frame buffer (8 bytes a sample) plus one batch of at
//! most [`BATCH_TRIANGLES`] triangles — except for `reference`, which keeps
//! every triangle to build its BVH in [`StreamRenderer::finish`].
//!
//! Output does not depend on thread count or block boundaries: the frame
//! buffer keeps the minimum word per ray and counters are summed exactly.

use std::time::Instant;

use rayon::prelude::*;
use serde::Serialize;
use thiserror::Error;
use uts_format::{IndexedStrips, Lattice, LatticeTriangle};

use crate::camera::{Camera, CameraError, RayGrid};
use crate::counters::Counters;
use crate::cull::{cull_block, BlockBounds, Culled};
use crate::exact;
use crate::frame::Frame;
use crate::framebuffer::FrameBuffer;
use crate::options::{FaceCulling, Method, RenderOptions};
use crate::paper;
use crate::paper_strips;
use crate::reference::Reference;
use crate::transform::{LatticeBox, LatticeView, RangeError};

/// Triangles drawn per parallel batch.
pub const BATCH_TRIANGLES: usize = 1 << 16;
const CHUNK: usize = 2048;

/// Why a frame cannot be set up.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum RenderError {
    /// The camera is unusable.
    #[error(transparent)]
    Camera(#[from] CameraError),
    /// The scene does not fit the fixed-point frame.
    #[error(transparent)]
    Range(#[from] RangeError),
    /// The lattice step is not positive and finite.
    #[error("lattice step dl = {0} m must be positive and finite")]
    Lattice(f64),
}

/// Block and timing statistics of a frame.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct RenderStats {
    /// Blocks offered.
    pub blocks: u64,
    /// Blocks skipped because they lie outside the view.
    pub blocks_culled_view: u64,
    /// Blocks skipped because all their triangles face away.
    pub blocks_culled_facing: u64,
    /// Triangles offered (including those in culled blocks).
    pub triangles_streamed: u64,
    /// Per-outcome counts of the triangles drawn.
    pub counters: Counters,
    /// Seconds spent drawing (stages 1-4, or BVH build plus trace). For
    /// [`StreamRenderer::render_parallel`], the draw stage's share of the
    /// frame's wall time: `frame_s` times the share of the threads' busy
    /// time that went to drawing (the rest decoded).
    pub draw_s: f64,
    /// Wall seconds of [`StreamRenderer::render_parallel`] (decode and draw
    /// together, all threads); 0 for the sequential path.
    pub frame_s: f64,
    /// Thread-seconds spent drawing, summed over threads (the per-core
    /// cost: triangles per draw thread-second is the per-core rate).
    pub draw_thread_s: f64,
    /// Thread-seconds spent fetching (decoding) blocks in
    /// [`StreamRenderer::render_parallel`].
    pub decode_thread_s: f64,
    /// CPU seconds the threads of [`StreamRenderer::render_parallel`] ran
    /// (the thread CPU clock, [`uts_mesh::cpu_clock`]; 0 where there is
    /// none), summed: on a
    /// loaded machine a thread's wall time includes waiting for a core,
    /// its CPU time does not.
    pub cpu_s: f64,
    /// The drawing share of `cpu_s` (by the threads' draw and decode wall
    /// times): triangles per draw CPU-second is the per-core rate.
    pub draw_cpu_s: f64,
    /// Threads that drew.
    pub threads: u32,
    /// Seconds spent building the BVH (`reference` only).
    pub bvh_build_s: f64,
    /// Seconds spent tracing rays (`reference` only).
    pub trace_s: f64,
    /// Samples with a hit.
    pub samples_covered: u64,
    /// Fixed-point fraction bits `K` of the frame.
    pub k_bits: u32,
}

/// What the fetch closure of [`StreamRenderer::render_parallel`] did with
/// a block.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Fetched {
    /// Decoded into the thread's triangle buffer
    /// ([`FetchBuffers::triangles`]); its bounds when known (then the
    /// renderer culls by them first).
    Decoded(Option<BlockBounds>),
    /// Decoded as a vertex list and corner indices into
    /// [`FetchBuffers::strips`] (the fused paper path,
    /// [`crate::paper_strips`]), with its bounds (whose box must be the
    /// exact box of its vertices).
    Strips(BlockBounds),
    /// Not decoded: its stored bounds, which the renderer's `keep` test
    /// rejected, and its triangle count.
    Culled(BlockBounds, u64),
}

/// A thread's block buffers for [`StreamRenderer::render_parallel`]'s
/// fetch, kept between blocks (their capacity is reused).
#[derive(Default)]
pub struct FetchBuffers {
    /// A block as triangles ([`Fetched::Decoded`]).
    pub triangles: Vec<LatticeTriangle>,
    /// A block as a vertex list and corner indices ([`Fetched::Strips`]).
    pub strips: IndexedStrips,
}

/// One thread's share of a parallel frame.
#[derive(Default)]
struct Tally {
    blocks: u64,
    culled_view: u64,
    culled_facing: u64,
    streamed: u64,
    counters: Counters,
    draw_s: f64,
    decode_s: f64,
    cpu_s: f64,
    draw_cpu_s: f64,
}

/// CPU seconds the calling thread has run ([`uts_mesh::cpu_clock`]); 0
/// where unavailable.
fn thread_cpu_s() -> f64 {
    uts_mesh::cpu_clock::thread_cpu_s().unwrap_or(0.0)
}

impl Tally {
    fn add(&mut self, o: &Tally) {
        self.blocks += o.blocks;
        self.culled_view += o.culled_view;
        self.culled_facing += o.culled_facing;
        self.streamed += o.streamed;
        self.counters.add(&o.counters);
        self.draw_s += o.draw_s;
        self.decode_s += o.decode_s;
        self.cpu_s += o.cpu_s;
        self.draw_cpu_s += o.draw_cpu_s;
    }
}

/// A frame in progress.
pub struct StreamRenderer {
    opts: RenderOptions,
    view: LatticeView,
    lattice: Lattice,
    fb: FrameBuffer,
    batch: Vec<LatticeTriangle>,
    /// Pieces of `batch` (start, end, the block's box if known), at most
    /// [`CHUNK`] triangles each: the parallel work items.
    pieces: Vec<(usize, usize, Option<LatticeBox>)>,
    kept: Vec<LatticeTriangle>,
    stats: RenderStats,
}

/// A finished frame and its statistics.
pub struct Rendered {
    /// Per-sample hits.
    pub frame: Frame,
    /// The ray grid the frame was made with.
    pub grid: RayGrid,
    /// Statistics.
    pub stats: RenderStats,
}

impl StreamRenderer {
    /// Sets up a frame. `scene` must hold every vertex that will be drawn
    /// (the packed file's lattice bounds); vertices outside it are rejected.
    pub fn new(
        camera: &Camera,
        lattice: &Lattice,
        scene: LatticeBox,
        opts: RenderOptions,
    ) -> Result<StreamRenderer, RenderError> {
        let finite = lattice.dl_m > 0.0
            && lattice.dl_m.is_finite()
            && lattice.origin_m.iter().all(|c| c.is_finite());
        if !finite {
            return Err(RenderError::Lattice(lattice.dl_m));
        }
        let grid = camera.ray_grid(opts.supersample.per_axis())?;
        let view = LatticeView::new(&grid, lattice, scene)?;
        let stats = RenderStats {
            k_bits: view.k_bits,
            ..RenderStats::default()
        };
        Ok(StreamRenderer {
            opts,
            fb: FrameBuffer::new(grid.width, grid.height),
            view,
            lattice: *lattice,
            batch: Vec::new(),
            pieces: Vec::new(),
            kept: Vec::new(),
            stats,
        })
    }

    /// The transformed view.
    pub fn view(&self) -> &LatticeView {
        &self.view
    }

    /// Offers one block of triangles, with its bounds if the decoder knows
    /// them (then a block outside the view or facing away is skipped whole).
    ///
    /// Precondition: `bounds`, when given, must hold every vertex of `tris`
    /// (the decoders' exact, checked block box does). The `paper` fast path
    /// uses the box to drop per-vertex range checks and to choose plain
    /// `i64` arithmetic; a box that lies is caught by a debug assertion.
    pub fn render_block(&mut self, tris: &[LatticeTriangle], bounds: Option<&BlockBounds>) {
        self.stats.blocks += 1;
        self.stats.triangles_streamed += tris.len() as u64;
        if let Some(b) = bounds {
            debug_assert!(
                bounds_hold(tris, b),
                "a vertex lies outside the block's bounds"
            );
            match cull_block(&self.view, b, self.opts.culling == FaceCulling::Back) {
                Some(Culled::View) => {
                    self.stats.blocks_culled_view += 1;
                    return;
                }
                Some(Culled::Facing) => {
                    self.stats.blocks_culled_facing += 1;
                    return;
                }
                None => {}
            }
        }
        if self.opts.method == Method::Reference {
            self.kept.extend_from_slice(tris);
            return;
        }
        let bbox = bounds.map(|b| b.bbox);
        let mut rest = tris;
        while !rest.is_empty() {
            let room = BATCH_TRIANGLES - self.batch.len();
            let take = room.min(rest.len());
            let start = self.batch.len();
            self.batch.extend_from_slice(&rest[..take]);
            let mut i = start;
            while i < start + take {
                let j = (i + CHUNK).min(start + take);
                self.pieces.push((i, j, bbox));
                i = j;
            }
            if self.batch.len() == BATCH_TRIANGLES {
                self.draw();
            }
            rest = &rest[take..];
        }
    }

    /// Draws blocks `0..count` on all threads of rayon's pool, each thread
    /// fetching (decoding) its next block itself and drawing it at once,
    /// while it is in the thread's cache: `init` makes a thread's fetch
    /// state (e.g. an open file with its own index), `fetch(state, i,
    /// bufs, keep)` puts block `i`'s triangles into `bufs.triangles` (kept
    /// per thread, so its capacity is reused) and returns
    /// [`Fetched::Decoded`] with its bounds, or its vertex list and
    /// indices into `bufs.strips` and returns [`Fetched::Strips`], or,
    /// when its stored bounds are
    /// known before decoding and `keep(bounds)` is false (the block is
    /// culled, [`crate::cull::cull_block`]), may skip the decode and return
    /// [`Fetched::Culled`]. Memory: the frame buffer
    /// plus one block per thread. The frame does not depend on the order
    /// or the thread count (atomic-minimum words, exact counter sums).
    /// Not for `reference` (which must keep every triangle; use
    /// [`StreamRenderer::render_block`]).
    pub fn render_parallel<S, E, I, F>(&mut self, count: usize, init: I, fetch: F) -> Result<(), E>
    where
        E: Send,
        I: Fn() -> Result<S, E> + Sync,
        F: Fn(
                &mut S,
                usize,
                &mut FetchBuffers,
                &dyn Fn(&BlockBounds) -> bool,
            ) -> Result<Fetched, E>
            + Sync,
    {
        assert!(
            self.opts.method != Method::Reference,
            "render_parallel draws streaming methods only"
        );
        if !self.batch.is_empty() {
            self.draw();
        }
        let t0 = Instant::now();
        let next = std::sync::atomic::AtomicUsize::new(0);
        let threads = rayon::current_num_threads().max(1);
        let this = &*self;
        let back = this.opts.culling == FaceCulling::Back;
        let keep = |b: &BlockBounds| cull_block(&this.view, b, back).is_none();
        // Blocks go to whichever thread asks next, so a thread that starts
        // late only takes fewer.
        let work = || -> Result<Tally, E> {
            let cpu0 = thread_cpu_s();
            let mut state = init()?;
            let mut t = Tally::default();
            let mut bufs = FetchBuffers::default();
            loop {
                let i = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                if i >= count {
                    break;
                }
                let t1 = Instant::now();
                let fetched = fetch(&mut state, i, &mut bufs, &keep)?;
                let t2 = Instant::now();
                match fetched {
                    Fetched::Decoded(bounds) => {
                        this.draw_here(&bufs.triangles, bounds.as_ref(), &mut t)
                    }
                    Fetched::Strips(bounds) => this.draw_strips_here(&bufs.strips, &bounds, &mut t),
                    Fetched::Culled(b, n) => this.count_culled(&b, n, &mut t),
                }
                t.decode_s += (t2 - t1).as_secs_f64();
                t.draw_s += t2.elapsed().as_secs_f64();
            }
            t.cpu_s = thread_cpu_s() - cpu0;
            let busy = t.draw_s + t.decode_s;
            t.draw_cpu_s = if busy > 0.0 {
                t.cpu_s * t.draw_s / busy
            } else {
                0.0
            };
            Ok(t)
        };
        // One worker per pool thread; the calling thread waits. (With the
        // calling thread as one of the workers and `threads - 1` pool jobs,
        // the idle pool thread spun beside the two workers on two cores:
        // median 236 against 287 M triangles/s, docs/render.md 6.F.1.)
        let parts: Vec<Result<Tally, E>> = (0..threads).into_par_iter().map(|_| work()).collect();
        let frame_s = t0.elapsed().as_secs_f64();
        let mut all = Tally::default();
        for p in parts {
            let p = p?;
            all.add(&p);
        }
        let st = &mut self.stats;
        st.blocks += all.blocks;
        st.blocks_culled_view += all.culled_view;
        st.blocks_culled_facing += all.culled_facing;
        st.triangles_streamed += all.streamed;
        st.counters.add(&all.counters);
        st.frame_s += frame_s;
        st.draw_thread_s += all.draw_s;
        st.decode_thread_s += all.decode_s;
        st.cpu_s += all.cpu_s;
        st.draw_cpu_s += all.draw_cpu_s;
        let busy = all.draw_s + all.decode_s;
        st.draw_s += if busy > 0.0 {
            frame_s * all.draw_s / busy
        } else {
            0.0
        };
        st.threads = threads as u32;
        Ok(())
    }

    /// Counts a block that [`StreamRenderer::render_parallel`]'s fetch
    /// culled by its bounds without decoding it (`n` triangles): the same
    /// counts as [`StreamRenderer::draw_here`] culling it.
    fn count_culled(&self, b: &BlockBounds, n: u64, t: &mut Tally) {
        t.blocks += 1;
        t.streamed += n;
        match cull_block(&self.view, b, self.opts.culling == FaceCulling::Back) {
            Some(Culled::View) => t.culled_view += 1,
            Some(Culled::Facing) => t.culled_facing += 1,
            // A fetch that skips a block `keep` accepted breaks the
            // contract; it is counted as culled by the view.
            None => {
                debug_assert!(false, "a fetch skipped a block that is not culled");
                t.culled_view += 1
            }
        }
    }

    /// [`StreamRenderer::draw_here`] for a block given as a vertex list
    /// and corner indices: `paper` draws it by [`paper_strips::draw_strips`],
    /// `exact` from its triangles.
    fn draw_strips_here(&self, s: &IndexedStrips, b: &BlockBounds, t: &mut Tally) {
        if self.opts.method != Method::Paper {
            return self.draw_here(&s.triangles(), Some(b), t);
        }
        let n = s.corners().len() as u64;
        t.blocks += 1;
        t.streamed += n;
        debug_assert!(
            bounds_hold(&s.triangles(), b),
            "a vertex lies outside the block's bounds"
        );
        match cull_block(&self.view, b, self.opts.culling == FaceCulling::Back) {
            Some(Culled::View) => t.culled_view += 1,
            Some(Culled::Facing) => t.culled_facing += 1,
            None => {
                let (view, fb, opts) = (&self.view, &self.fb, self.opts);
                let c = &mut t.counters;
                c.triangles += n;
                paper_strips::draw_strips(view, fb, s, opts.culling, opts.subdivision, c);
            }
        }
    }

    /// Culls and draws one block on the calling thread (shared frame buffer).
    fn draw_here(&self, tris: &[LatticeTriangle], bounds: Option<&BlockBounds>, t: &mut Tally) {
        t.blocks += 1;
        t.streamed += tris.len() as u64;
        if let Some(b) = bounds {
            debug_assert!(
                bounds_hold(tris, b),
                "a vertex lies outside the block's bounds"
            );
            match cull_block(&self.view, b, self.opts.culling == FaceCulling::Back) {
                Some(Culled::View) => {
                    t.culled_view += 1;
                    return;
                }
                Some(Culled::Facing) => {
                    t.culled_facing += 1;
                    return;
                }
                None => {}
            }
        }
        let (view, fb, opts) = (&self.view, &self.fb, self.opts);
        let c = &mut t.counters;
        c.triangles += tris.len() as u64;
        match (opts.method, bounds) {
            (Method::Paper, Some(b)) => {
                paper::draw_block(view, fb, tris, &b.bbox, opts.culling, opts.subdivision, c)
            }
            (Method::Paper, None) => {
                paper::draw_all(view, fb, tris, opts.culling, opts.subdivision, c)
            }
            (Method::Exact, _) => exact::draw_all(view, fb, tris, opts.culling, c),
            (Method::Reference, _) => unreachable!("the reference keeps its triangles"),
        }
    }

    fn draw(&mut self) {
        let t0 = Instant::now();
        let (view, fb, opts) = (&self.view, &self.fb, self.opts);
        let tris = &self.batch;
        let c = self
            .pieces
            .par_iter()
            .map(|&(i, j, bbox)| {
                let mut c = Counters::default();
                let chunk = &tris[i..j];
                match (opts.method, bbox) {
                    (Method::Paper, Some(b)) => paper::draw_block(
                        view,
                        fb,
                        chunk,
                        &b,
                        opts.culling,
                        opts.subdivision,
                        &mut c,
                    ),
                    (Method::Paper, None) => {
                        paper::draw_all(view, fb, chunk, opts.culling, opts.subdivision, &mut c)
                    }
                    (Method::Exact, _) => exact::draw_all(view, fb, chunk, opts.culling, &mut c),
                    (Method::Reference, _) => unreachable!("the reference keeps its triangles"),
                }
                c.triangles = chunk.len() as u64;
                c
            })
            .reduce(Counters::default, |mut a, b| {
                a.add(&b);
                a
            });
        self.stats.counters.add(&c);
        self.batch.clear();
        self.pieces.clear();
        let s = t0.elapsed().as_secs_f64();
        self.stats.draw_s += s;
        self.stats.threads = rayon::current_num_threads() as u32;
    }

    /// Draws what is left and decodes the frame.
    pub fn finish(self) -> Rendered {
        let dl_m = self.lattice.dl_m;
        let g = self.view.grid;
        let (words, mut stats) = self.finish_words();
        let frame = Frame::from_words(g.width, g.height, g.k, &words, dl_m);
        stats.samples_covered = frame.covered() as u64;
        Rendered {
            frame,
            grid: g,
            stats,
        }
    }

    /// Draws what is left and returns the raw frame-buffer words (row-major,
    /// see framebuffer.rs) without decoding them; `samples_covered` is counted.
    pub fn finish_words(mut self) -> (Vec<u64>, RenderStats) {
        let words = if self.opts.method == Method::Reference {
            let t0 = Instant::now();
            let kept: Vec<LatticeTriangle> = self
                .kept
                .iter()
                .filter(|t| t.iter().all(|q| self.view.scene.contains(q)))
                .copied()
                .collect();
            self.stats.counters.triangles = self.kept.len() as u64;
            self.stats.counters.out_of_range = (self.kept.len() - kept.len()) as u64;
            let r = Reference::build(&kept);
            self.stats.bvh_build_s = t0.elapsed().as_secs_f64();
            let t1 = Instant::now();
            let near_lsb = self.view.grid.near_m / self.lattice.dl_m;
            let w = r.trace(
                &self.view.grid,
                self.view.eye_lsb,
                near_lsb,
                self.opts.culling,
            );
            self.stats.trace_s = t1.elapsed().as_secs_f64();
            self.stats.draw_s = t0.elapsed().as_secs_f64();
            w
        } else {
            if !self.batch.is_empty() {
                self.draw();
            }
            self.fb.words()
        };
        self.stats.samples_covered = words
            .iter()
            .filter(|&&w| w != crate::framebuffer::EMPTY)
            .count() as u64;
        (words, self.stats)
    }
}

/// Renders a whole triangle slice as one block (convenience for tests,
/// benches and in-memory meshes).
pub fn render_triangles(
    camera: &Camera,
    lattice: &Lattice,
    tris: &[LatticeTriangle],
    opts: RenderOptions,
) -> Result<Rendered, RenderError> {
    let scene = LatticeBox::around(tris).unwrap_or(LatticeBox {
        min: [0; 3],
        max: [0; 3],
    });
    let mut r = StreamRenderer::new(camera, lattice, scene, opts)?;
    r.render_block(tris, None);
    Ok(r.finish())
}

/// True when every vertex of `tris` lies in `b`'s box: the precondition of
/// [`StreamRenderer::render_block`] (checked in debug builds).
fn bounds_hold(tris: &[LatticeTriangle], b: &BlockBounds) -> bool {
    tris.iter()
        .flatten()
        .all(|p| (0..3).all(|k| b.bbox.min[k] <= p[k] && p[k] <= b.bbox.max[k]))
}
