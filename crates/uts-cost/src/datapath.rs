//! The special processor's datapath for one UTS triangle (method.md §9,
//! the article's Fig. 3): what each pipeline stage computes, in the same
//! integer arithmetic as the software renderer's `paper` method, so that
//! the simulated frame equals the renderer's bit for bit.
//!
//! - Stage 1 (vertex processing): `uts_render::triangle::prepare`, the
//!   three vertices' `z'`, `y'`, `e'` and `q - h`; the plane normal and the
//!   vertices' squared distances for `t` (10) are computed beside it, as the
//!   article has them run in parallel with vertex processing.
//! - Stage 2 (Sierpinski subdivision, (13), (14)): *all children at once*.
//!   The hardware block evaluates the split tree level by level, with the
//!   renderer's split rule (a (child) triangle is split while its pointers
//!   span two or more cells in an axis, children wholly outside the ray grid
//!   are dropped, the depth is capped), and hands every leaf child to the
//!   child lanes together. The software renderer walks the same tree depth
//!   first; the set of leaves, and so the frame, is the same.
//! - Stages 3-5, per child lane: the intersection test (7); the hit ray (8)
//!   and the nearest vertex's `t` (9), (10); the frame-buffer write (12)
//!   with the depth test (an atomic minimum, order-independent).
//!
//! [`Datapath::process`] returns what the triangle cost ([`TriangleWork`]),
//! which drives the cycle model (pipeline.rs), and counts the events in the
//! renderer's own [`Counters`] so the two can be compared field by field.

use serde::Serialize;
use uts_format::LatticeTriangle;
use uts_render::framebuffer::{depth_key, pack, FrameBuffer};
use uts_render::options::{FaceCulling, Subdivision};
use uts_render::transform::{t2, LatticeView, VertexFx};
use uts_render::triangle::prepare;
use uts_render::Counters;

/// The work one triangle needed in each stage.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
pub struct TriangleWork {
    /// Passed stage 1 (in range, in front of the near plane, not degenerate,
    /// not back-facing); otherwise stages 2-5 had nothing to do.
    pub drawn: bool,
    /// Sierpinski levels of the deepest leaf (0: not split).
    pub levels: u8,
    /// Triangles split in stage 2 (each evaluates 3 edge midpoints, 4 children).
    pub splits: u32,
    /// Distinct child vertices of the split tree: a midpoint on an edge shared
    /// by two sibling children is made once when all children are formed at
    /// once (for a full tree of `S` levels, the article's `V - 3`), where a
    /// depth-first recursion evaluates it for each side (`3 x splits`).
    pub child_vertices: u32,
    /// Nodes of the split tree dropped as wholly outside the ray grid.
    pub dropped: u32,
    /// Leaf children handed to the child lanes (each gets test (7)).
    pub leaves: u32,
    /// Leaves that met a ray (a `t` and a frame-buffer write).
    pub hits: u32,
}

/// Reusable buffers of stage 2 (no allocation per triangle once warm).
#[derive(Default)]
pub struct Datapath {
    level: Vec<[VertexFx; 3]>,
    next: Vec<[VertexFx; 3]>,
    leaves: Vec<([VertexFx; 3], [i64; 4])>,
    midpoints: Vec<(i64, i64, i64, [i64; 3])>,
}

#[inline(always)]
fn mid(a: &VertexFx, b: &VertexFx) -> VertexFx {
    // Formula (14), the renderer's own child-vertex rule.
    a.midpoint(b)
}

impl Datapath {
    /// A datapath with empty buffers.
    pub fn new() -> Datapath {
        Datapath::default()
    }

    /// Runs one triangle through stages 1-5, writing its hits to `fb`.
    pub fn process(
        &mut self,
        view: &LatticeView,
        fb: &FrameBuffer,
        t: &LatticeTriangle,
        culling: FaceCulling,
        subdivision: Subdivision,
        c: &mut Counters,
    ) -> TriangleWork {
        let mut w = TriangleWork::default();
        // Stage 1.
        let Some(p) = prepare(view, t, culling, c) else {
            return w;
        };
        w.drawn = true;
        // Stage 2: the whole split tree, level by level.
        self.level.clear();
        self.leaves.clear();
        self.midpoints.clear();
        self.level.push(p.v);
        let mut depth = 0u8;
        while !self.level.is_empty() {
            self.next.clear();
            for v in self.level.drain(..) {
                let (z0, y0) = view.pointers(&v[0]);
                let (z1, y1) = view.pointers(&v[1]);
                let (z2, y2) = view.pointers(&v[2]);
                let zmin = z0.min(z1).min(z2);
                let zmax = z0.max(z1).max(z2);
                let ymin = y0.min(y1).min(y2);
                let ymax = y0.max(y1).max(y2);
                if zmax <= 0 || zmin >= view.width || ymax <= 0 || ymin >= view.height {
                    c.offscreen += 1;
                    w.dropped += 1;
                    continue;
                }
                if zmax - zmin >= 2 || ymax - ymin >= 2 {
                    if depth < subdivision.max_depth {
                        let m01 = mid(&v[0], &v[1]);
                        let m12 = mid(&v[1], &v[2]);
                        let m20 = mid(&v[2], &v[0]);
                        c.children += 4;
                        w.splits += 1;
                        for m in [&m01, &m12, &m20] {
                            self.midpoints.push((m.z, m.y, m.e, m.r));
                        }
                        self.next.push([v[0], m01, m20]);
                        self.next.push([v[1], m12, m01]);
                        self.next.push([v[2], m20, m12]);
                        self.next.push([m01, m12, m20]);
                        continue;
                    }
                    c.capped += 1;
                }
                w.levels = w.levels.max(depth);
                self.leaves.push((v, [zmin, zmax, ymin, ymax]));
            }
            std::mem::swap(&mut self.level, &mut self.next);
            depth += 1;
        }
        w.leaves = self.leaves.len() as u32;
        self.midpoints.sort_unstable();
        self.midpoints.dedup();
        w.child_vertices = self.midpoints.len() as u32;
        // Stages 3-5 in the child lanes.
        for (v, [zmin, zmax, ymin, ymax]) in &self.leaves {
            // Stage 3: test (7).
            if zmin == zmax || ymin == ymax {
                c.missed += 1;
                continue;
            }
            // Stage 4: hit ray (8) and the nearest vertex's t (9), (10).
            let (col, row) = (zmax - 1, ymax - 1);
            if col < 0 || col >= view.width || row < 0 || row >= view.height {
                c.offscreen += 1;
                continue;
            }
            let m = if v[0].e <= v[1].e {
                if v[0].e <= v[2].e {
                    0
                } else {
                    2
                }
            } else if v[1].e <= v[2].e {
                1
            } else {
                2
            };
            // Stage 5: write (12) with the depth test.
            fb.write_min(col as u32, row as u32, pack(depth_key(t2(&v[m].r)), p.code));
            c.writes += 1;
            w.hits += 1;
        }
        w
    }
}
