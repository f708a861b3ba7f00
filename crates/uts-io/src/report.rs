//! The measures `uts info` reports for a mesh: counts, bounds, area, edge
//! lengths, degenerate triangles and topology.
//!
//! Topology is measured on the mesh welded by exact position
//! ([`uts_mesh::weld_by_position`]): files store one position several times
//! at split normals and UV seams, and those copies are one point of the
//! surface. `vertices` is the count as stored, `welded_vertices` the count of
//! distinct positions. Edge lengths are over the welded mesh's unique
//! undirected edges, so a shared edge counts once.
//!
//! Degenerate triangles come in two kinds, counted separately:
//! - `repeated_index`: two corners are the same welded vertex (zero area by
//!   topology);
//! - `zero_area`: three distinct vertices whose area is at most
//!   [`ZERO_AREA_RELATIVE_TOLERANCE`] times the square of the longest edge
//!   (`2 A <= tol L^2`: the height is below `tol` of the longest edge, which
//!   for `f32` coordinates is indistinguishable from collinear), in `f64`.
//!
//! `closed` is [`TopologySummary::closed`] of the welded mesh: no boundary
//! edge, no non-manifold edge, no repeated-index triangle.

use serde::Serialize;
use uts_mesh::{weld_by_position, Aabb, Edges, Mesh, TopologySummary};

/// Relative tolerance of the zero-area test (see the module docs).
pub const ZERO_AREA_RELATIVE_TOLERANCE: f64 = 1e-6;

/// Minimum, mean and maximum of the unique edge lengths, metres.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct EdgeLengths {
    /// Shortest edge, metres.
    pub min_m: f64,
    /// Mean over unique edges, metres.
    pub mean_m: f64,
    /// Longest edge, metres.
    pub max_m: f64,
}

/// Degenerate triangle counts (see the module docs).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Degenerate {
    /// Triangles with a repeated welded vertex.
    pub repeated_index: usize,
    /// Triangles of distinct vertices with (near-)zero area.
    pub zero_area: usize,
    /// The relative tolerance of the zero-area test.
    pub zero_area_relative_tolerance: f64,
}

/// Bounding box with its derived sizes, metres.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Bounds {
    /// Smallest corner, metres.
    pub min_m: [f64; 3],
    /// Largest corner, metres.
    pub max_m: [f64; 3],
    /// Side lengths, metres.
    pub extent_m: [f64; 3],
    /// Length of the diagonal, metres.
    pub diagonal_m: f64,
}

/// Everything `uts info` reports about a mesh.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct MeshReport {
    /// Vertices as stored (with the file's duplicates).
    pub vertices: usize,
    /// Triangles (after triangulating polygons).
    pub triangles: usize,
    /// Distinct positions (vertices after welding by exact position).
    pub welded_vertices: usize,
    /// Whether the mesh has per-vertex normals.
    pub has_normals: bool,
    /// Whether the mesh has texture coordinates.
    pub has_uvs: bool,
    /// Bounds of the vertices that triangles use, metres.
    pub bounds: Bounds,
    /// Total area, square metres.
    pub area_m2: f64,
    /// Unique edge lengths, metres.
    pub edge_length: EdgeLengths,
    /// Unique undirected edges of the welded mesh.
    pub edges: usize,
    /// Edges used by one triangle.
    pub boundary_edges: usize,
    /// Edges used by more than two triangles.
    pub non_manifold_edges: usize,
    /// Degenerate triangles.
    pub degenerate_triangles: Degenerate,
    /// Connected components (through shared edges of the welded mesh).
    pub components: usize,
    /// No boundary, no non-manifold edge, no repeated-index triangle.
    pub closed: bool,
    /// Genus `(2 - χ) / 2` when the mesh is closed, connected and
    /// consistently oriented; `None` otherwise.
    pub genus: Option<i64>,
    /// The full topological summary of the welded mesh.
    pub topology: TopologySummary,
}

/// Measures a mesh that passes [`Mesh::validate`].
///
/// # Panics
/// If an index is out of range (call [`Mesh::validate`] first; every
/// reader of this crate returns only valid meshes).
pub fn mesh_report(mesh: &Mesh) -> MeshReport {
    let welded = weld_by_position(mesh).mesh;
    let edges = Edges::build(&welded);
    let topology = edges.summary(&welded);
    let (mut min, mut max, mut sum) = (f64::INFINITY, 0.0f64, 0.0f64);
    for e in &edges.edges {
        let [a, b] = e.v.map(|i| welded.positions[i as usize].as_dvec3());
        let l = (b - a).length();
        min = min.min(l);
        max = max.max(l);
        sum += l;
    }
    let n_edges = edges.edges.len();
    let edge_length = EdgeLengths {
        min_m: if n_edges == 0 { 0.0 } else { min },
        mean_m: if n_edges == 0 {
            0.0
        } else {
            sum / n_edges as f64
        },
        max_m: max,
    };
    let mut zero_area = 0;
    for (t, tri) in welded.triangles.iter().enumerate() {
        if tri[0] == tri[1] || tri[1] == tri[2] || tri[2] == tri[0] {
            continue;
        }
        let [a, b, c] = welded.corners_f64(t);
        let longest2 = (b - a)
            .length_squared()
            .max((c - b).length_squared())
            .max((a - c).length_squared());
        let twice_area = (b - a).cross(c - a).length();
        if twice_area <= ZERO_AREA_RELATIVE_TOLERANCE * longest2 {
            zero_area += 1;
        }
    }
    let b: Aabb = mesh.bounds();
    let genus =
        (topology.closed && topology.components == 1 && topology.inconsistent_winding_edges == 0)
            .then(|| (2 - topology.euler_characteristic) / 2);
    MeshReport {
        vertices: mesh.positions.len(),
        triangles: mesh.triangles.len(),
        welded_vertices: welded.positions.len(),
        has_normals: mesh.normals.is_some(),
        has_uvs: mesh.uvs.is_some(),
        bounds: Bounds {
            min_m: b.min,
            max_m: b.max,
            extent_m: b.extent_m().to_array(),
            diagonal_m: b.diagonal_m(),
        },
        area_m2: mesh.area_m2(),
        edge_length,
        edges: topology.edges,
        boundary_edges: topology.boundary_edges,
        non_manifold_edges: topology.non_manifold_edges,
        degenerate_triangles: Degenerate {
            repeated_index: topology.degenerate_index_triangles,
            zero_area,
            zero_area_relative_tolerance: ZERO_AREA_RELATIVE_TOLERANCE,
        },
        components: topology.components,
        closed: topology.closed,
        genus,
        topology,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;
    use uts_mesh::procedural;

    #[test]
    fn split_normal_cube_is_closed_after_welding() {
        let m = procedural::cube_split_normals();
        let r = mesh_report(&m);
        assert!(r.closed, "{r:?}");
        assert_eq!(r.welded_vertices, 8);
        assert_eq!(r.triangles, 12);
        assert_eq!(r.genus, Some(0));
        assert_eq!(r.edges, 18);
        assert!((r.area_m2 - 6.0 * r.bounds.extent_m[0].powi(2)).abs() < 1e-9);
    }

    #[test]
    fn torus_has_genus_one_and_grid_is_open() {
        let t = procedural::torus(1.0, 0.3, 24, 12);
        assert_eq!(mesh_report(&t).genus, Some(1));
        let g = procedural::grid(4, 3, 1.0);
        let r = mesh_report(&g);
        assert!(!r.closed);
        assert_eq!(r.boundary_edges, 14);
        assert_eq!(r.genus, None);
    }

    #[test]
    fn degenerate_triangles_are_counted_by_kind() {
        let m = Mesh::new(
            vec![
                Vec3::ZERO,
                Vec3::X,
                Vec3::Y,
                Vec3::new(2.0, 0.0, 0.0),
                Vec3::ZERO,
            ],
            // a good one, a collinear one, one whose corners 0 and 4 weld.
            vec![[0, 1, 2], [0, 1, 3], [0, 4, 2]],
        );
        let r = mesh_report(&m);
        assert_eq!(r.degenerate_triangles.zero_area, 1);
        assert_eq!(r.degenerate_triangles.repeated_index, 1);
        assert_eq!(r.welded_vertices, 4);
        assert_eq!(r.edge_length.max_m, 2.0);
    }
}
