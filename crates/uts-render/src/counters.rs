//! What a frame's triangle stream did: counts per outcome, summed over
//! threads (each thread counts locally, so sums are exact and deterministic).

use serde::Serialize;

/// Per-outcome triangle counts of one frame.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
pub struct Counters {
    /// Triangles that entered the renderer (after block culling).
    pub triangles: u64,
    /// Triangles with a vertex outside the declared scene box (not drawn).
    pub out_of_range: u64,
    /// Triangles with a vertex at or behind the near plane (not drawn).
    pub near_culled: u64,
    /// Triangles facing away from the eye or edge-on (when culling backs).
    pub back_culled: u64,
    /// Triangles (or children) entirely outside the ray grid.
    pub offscreen: u64,
    /// Triangles (or children) that met no ray: test (7) failed, or no
    /// sample centre inside for `exact`.
    pub missed: u64,
    /// Degenerate (zero-area) triangles.
    pub degenerate: u64,
    /// Triangles whose projection left the exact rasterizer's guard band.
    pub guard_culled: u64,
    /// Children made by Sierpinski subdivision (13), (14).
    pub children: u64,
    /// Triangles (or children) still larger than a sample at the depth cap.
    pub capped: u64,
    /// Frame-buffer writes attempted (a hit found for a ray).
    pub writes: u64,
}

impl Counters {
    /// Adds another thread's counts.
    pub fn add(&mut self, o: &Counters) {
        self.triangles += o.triangles;
        self.out_of_range += o.out_of_range;
        self.near_culled += o.near_culled;
        self.back_culled += o.back_culled;
        self.offscreen += o.offscreen;
        self.missed += o.missed;
        self.degenerate += o.degenerate;
        self.guard_culled += o.guard_culled;
        self.children += o.children;
        self.capped += o.capped;
        self.writes += o.writes;
    }
}
