//! The measures every subdivision is paired with (house style: every
//! transform has a measure): the longest output edge against Lmax, the
//! triangle count against the ideal count (19) of method.md,
//! `N_t = S / ((sqrt 3 / 4) Lmax^2)` for the output's area `S`, and
//! boundary / non-manifold edge counts before and after.
//!
//! Edge counts use a lean sort of packed 64-bit edge keys (24 bytes per
//! triangle) rather than full adjacency, so measuring a large output stays
//! inside the memory budget of the subdivision itself.

use rayon::prelude::*;
use serde::Serialize;
use uts_mesh::{Edges, Mesh};

use crate::{NormalStats, Scheme};

/// Boundary and non-manifold edge counts of a mesh.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
pub struct EdgeCounts {
    /// Unique undirected edges.
    pub edges: u64,
    /// Edges used by one triangle.
    pub boundary_edges: u64,
    /// Edges used by more than two triangles.
    pub non_manifold_edges: u64,
}

/// Counts unique, boundary and non-manifold edges.
///
/// Edges are sorted as packed 64-bit keys, in [`EDGE_PASSES`] passes over
/// disjoint ranges of their lower vertex index on large meshes, so the
/// keys held at once take about `24 / EDGE_PASSES` bytes per triangle.
pub fn edge_counts(mesh: &Mesh) -> EdgeCounts {
    let passes = if mesh.triangles.len() > 1 << 20 {
        EDGE_PASSES
    } else {
        1
    };
    edge_counts_in(mesh, passes)
}

/// The counts of [`edge_counts`] from a mesh's edge adjacency.
pub fn edge_counts_of(edges: &Edges) -> EdgeCounts {
    let mut c = EdgeCounts {
        edges: edges.edges.len() as u64,
        ..EdgeCounts::default()
    };
    for e in &edges.edges {
        match e.face_count {
            1 => c.boundary_edges += 1,
            2 => {}
            _ => c.non_manifold_edges += 1,
        }
    }
    c
}

fn edge_counts_in(mesh: &Mesh, passes: u64) -> EdgeCounts {
    let nv = mesh.positions.len() as u64;
    let mut c = EdgeCounts::default();
    for pass in 0..passes {
        let lo = nv * pass / passes;
        let hi = nv * (pass + 1) / passes;
        let in_pass = |m: u64| m >= lo && (m < hi || pass + 1 == passes);
        let key = |t: &[u32; 3], k: usize| {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            ((a.min(b) as u64) << 32) | a.max(b) as u64
        };
        // Counted first, so the keys are held once, at their exact size.
        let n: usize = mesh
            .triangles
            .par_iter()
            .map(|t| (0..3).filter(|&k| in_pass(key(t, k) >> 32)).count())
            .sum();
        let mut keys: Vec<u64> = Vec::with_capacity(n);
        for t in &mesh.triangles {
            for k in 0..3 {
                let e = key(t, k);
                if in_pass(e >> 32) {
                    keys.push(e);
                }
            }
        }
        keys.par_sort_unstable();
        let mut i = 0;
        while i < keys.len() {
            let mut j = i + 1;
            while j < keys.len() && keys[j] == keys[i] {
                j += 1;
            }
            c.edges += 1;
            match j - i {
                1 => c.boundary_edges += 1,
                2 => {}
                _ => c.non_manifold_edges += 1,
            }
            i = j;
        }
    }
    c
}

/// Passes of [`edge_counts`] on meshes over a million triangles.
pub const EDGE_PASSES: u64 = 8;

/// The ideal triangle count (19) for area `area_m2` at `lmax_m`
/// ([`uts_view::ideal_triangle_count`]).
pub fn ideal_triangle_count(area_m2: f64, lmax_m: f64) -> f64 {
    uts_view::ideal_triangle_count(area_m2, lmax_m)
}

/// Measures of one mesh against Lmax.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct Measures {
    /// Longest edge chord, metres (from the stored `f32` positions).
    pub longest_edge_m: f64,
    /// Longest edge over Lmax (at most 1 for a UTS).
    pub longest_edge_over_lmax: f64,
    /// Surface area, square metres.
    pub area_m2: f64,
    /// The ideal count (19) for that area.
    pub ideal_triangles: f64,
    /// Triangles over the ideal count.
    pub ratio_to_ideal: f64,
    /// Edge counts.
    pub edges: EdgeCounts,
}

/// Triangles per chunk of [`measure`]'s sums.
const MEASURE_CHUNK: usize = 1 << 14;

/// Measures `mesh` against `lmax_m` (the same bits for any thread count).
pub fn measure(mesh: &Mesh, lmax_m: f64) -> Measures {
    // Fixed chunks, each summed in order, and the chunk sums added in
    // order: the same area bits for any thread count (a rayon `reduce`
    // groups the additions by scheduling).
    let parts: Vec<(f64, f64)> = mesh
        .triangles
        .par_chunks(MEASURE_CHUNK)
        .map(|ts| {
            ts.iter().fold((0.0f64, 0.0f64), |(l0, s0), t| {
                let [a, b, c] = t.map(|i| mesh.positions[i as usize].as_dvec3());
                let l = a.distance(b).max(b.distance(c)).max(c.distance(a));
                (l0.max(l), s0 + 0.5 * (b - a).cross(c - a).length())
            })
        })
        .collect();
    let (longest, area) = parts
        .iter()
        .fold((0.0f64, 0.0f64), |x, y| (x.0.max(y.0), x.1 + y.1));
    let ideal = ideal_triangle_count(area, lmax_m);
    Measures {
        longest_edge_m: longest,
        longest_edge_over_lmax: longest / lmax_m,
        area_m2: area,
        ideal_triangles: ideal,
        ratio_to_ideal: if ideal > 0.0 {
            mesh.triangles.len() as f64 / ideal
        } else {
            0.0
        },
        edges: edge_counts(mesh),
    }
}

/// Seconds spent per phase.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct Phases {
    /// Welding and normals.
    pub prepare: f64,
    /// Edge counts and the exact prediction.
    pub plan: f64,
    /// Generating the output.
    pub generate: f64,
    /// Measuring the output.
    pub measure: f64,
}

/// Everything [`crate::subdivide`] did and measured.
#[derive(Clone, Debug, Serialize)]
pub struct SubdivReport {
    /// The scheme.
    pub scheme: Scheme,
    /// Lmax, metres.
    pub lmax_m: f64,
    /// Input triangles (as read, before welding).
    pub input_triangles: u64,
    /// Edge counts of the welded input.
    pub input_edges: EdgeCounts,
    /// The exact output count, checked against the limit before the
    /// output mesh is built.
    pub predicted_triangles: u64,
    /// Output triangles.
    pub output_triangles: u64,
    /// Output vertices.
    pub output_vertices: u64,
    /// Measures of the output.
    pub output: Measures,
    /// Output triangles folded against their parent's normal.
    pub folds: u64,
    /// Midpoints inserted to keep stretched interior edges below Lmax.
    pub fixup_points: u64,
    /// Input triangles tessellated by the strip fallback (degenerate ones).
    pub zipped_triangles: u64,
    /// Edges given two curves (plain PN at split normals: cracks).
    pub cracked_edges: u64,
    /// Charts of more than one input triangle (tessellated as one polygon).
    pub charts: u64,
    /// Input triangles in those charts.
    pub chart_triangles: u64,
    /// What the normal stage found.
    pub normals: NormalStats,
    /// Seconds per phase.
    pub seconds: Phases,
}

#[cfg(test)]
mod tests {
    use super::*;
    use uts_mesh::procedural;

    #[test]
    fn counts_from_the_adjacency_match_the_key_sort() {
        let mut m = procedural::grid(6, 4, 1.0);
        let t0 = m.triangles[0];
        m.triangles.push(t0);
        m.triangles.push([t0[1], t0[0], t0[2]]);
        for m in [procedural::icosphere(2), procedural::cube(), m] {
            assert_eq!(edge_counts_of(&Edges::build(&m)), edge_counts(&m));
        }
    }

    #[test]
    fn measure_gives_the_same_bits_for_any_thread_count() {
        // More than one chunk, uneven triangles, so the order of the sums matters.
        let m = procedural::torus(1.0, 0.3, 400, 90);
        assert!(m.triangles.len() > 2 * MEASURE_CHUNK);
        let on = |n: usize| {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(n)
                .build()
                .unwrap();
            let r = pool.install(|| measure(&m, 0.1));
            (r.area_m2.to_bits(), r.longest_edge_m.to_bits())
        };
        let one = on(1);
        for n in [2, 3, 5] {
            assert_eq!(on(n), one);
        }
    }

    #[test]
    fn ideal_count_of_an_equilateral_triangle_is_one() {
        let l = 0.5;
        assert!((ideal_triangle_count(3f64.sqrt() / 4.0 * l * l, l) - 1.0).abs() < 1e-12);
    }

    #[test]
    fn edge_counts_see_boundary_and_fins() {
        let g = procedural::grid(2, 2, 1.0);
        let c = edge_counts(&g);
        assert_eq!(c.boundary_edges, 8);
        assert_eq!(c.edges, 16);
        let mut f = procedural::icosahedron();
        let [a, b, _] = f.triangles[0];
        f.positions.push(glam::Vec3::splat(3.0));
        f.triangles.push([a, b, 12]);
        let c = edge_counts(&f);
        assert_eq!((c.non_manifold_edges, c.boundary_edges), (1, 2));
        // The passes over vertex ranges count the same.
        for m in [&g, &f, &procedural::torus(1.0, 0.3, 9, 5)] {
            let one = edge_counts_in(m, 1);
            for passes in [2, 3, 7] {
                assert_eq!(edge_counts_in(m, passes), one);
            }
        }
    }
}
