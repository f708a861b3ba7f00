//! Edge adjacency and the topological measures built on it: boundary and
//! non-manifold edges, winding consistency, connected components, boundary
//! loops, Euler characteristic.
//!
//! Edges are undirected vertex pairs `(a, b)` with `a < b`, found by sorting
//! the `3 T` directed half-edges, so building is `O(T log T)`, deterministic,
//! and needs no hash map. Run [`crate::weld::weld_by_position`] first when a
//! file stores shared positions more than once.

use crate::Mesh;

/// One undirected edge and the triangles that use it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Edge {
    /// Endpoints, smaller index first.
    pub v: [u32; 2],
    /// Number of triangles using this edge (1 boundary, 2 manifold, >2
    /// non-manifold).
    pub face_count: u32,
    /// The first two triangles using the edge (`u32::MAX` where absent), in
    /// increasing triangle order.
    pub faces: [u32; 2],
    /// How many of the using triangles traverse it as `v[0] → v[1]`.
    pub forward_count: u32,
}

/// Edge adjacency of a mesh.
#[derive(Clone, Debug)]
pub struct Edges {
    /// Unique edges sorted by `(v[0], v[1])`.
    pub edges: Vec<Edge>,
    /// For triangle `t`, the edge indices of its sides `(c0,c1)`, `(c1,c2)`,
    /// `(c2,c0)`.
    pub tri_edges: Vec<[u32; 3]>,
}

/// Topological summary of a mesh (see [`Edges::summary`]).
#[derive(Clone, Debug, PartialEq, Eq, serde::Serialize)]
pub struct TopologySummary {
    /// Number of unique undirected edges.
    pub edges: usize,
    /// Edges used by exactly one triangle.
    pub boundary_edges: usize,
    /// Edges used by more than two triangles.
    pub non_manifold_edges: usize,
    /// Manifold edges traversed twice in the same direction (the two
    /// triangles disagree on orientation).
    pub inconsistent_winding_edges: usize,
    /// Triangles with a repeated vertex index (zero-area by topology).
    pub degenerate_index_triangles: usize,
    /// Connected components (triangles connected through shared edges).
    pub components: usize,
    /// Closed boundary loops (only counted when every boundary vertex has
    /// exactly one outgoing boundary edge; otherwise 0 and see
    /// `boundary_loops_ambiguous`).
    pub boundary_loops: usize,
    /// True when boundary edges do not form simple loops (a vertex with
    /// several boundary edges on it).
    pub boundary_loops_ambiguous: bool,
    /// Vertices used by at least one triangle.
    pub used_vertices: usize,
    /// Euler characteristic `V - E + F` over used vertices.
    pub euler_characteristic: i64,
    /// Closed: no boundary and no non-manifold edges, no degenerate-index
    /// triangles, and at least one triangle.
    pub closed: bool,
}

impl Edges {
    /// Builds the edge adjacency of `mesh`.
    ///
    /// # Panics
    /// Never for a mesh that passes [`Mesh::validate`]; indices are not
    /// checked here.
    pub fn build(mesh: &Mesh) -> Edges {
        let t_count = mesh.triangles.len();
        // (a, b, half-edge id) with a < b; half-edge id = 3 t + k.
        let mut half: Vec<(u32, u32, u32)> = Vec::with_capacity(3 * t_count);
        for (t, tri) in mesh.triangles.iter().enumerate() {
            for k in 0..3 {
                let (a, b) = (tri[k], tri[(k + 1) % 3]);
                half.push((a.min(b), a.max(b), (3 * t + k) as u32));
            }
        }
        half.sort_unstable();
        let mut edges: Vec<Edge> = Vec::with_capacity(3 * t_count / 2 + 1);
        let mut tri_edges = vec![[u32::MAX; 3]; t_count];
        let mut i = 0;
        while i < half.len() {
            let (a, b, _) = half[i];
            let mut j = i;
            let mut e = Edge {
                v: [a, b],
                face_count: 0,
                faces: [u32::MAX; 2],
                forward_count: 0,
            };
            let id = edges.len() as u32;
            while j < half.len() && half[j].0 == a && half[j].1 == b {
                let h = half[j].2 as usize;
                let (t, k) = (h / 3, h % 3);
                if (e.face_count as usize) < 2 {
                    e.faces[e.face_count as usize] = t as u32;
                }
                e.face_count += 1;
                if mesh.triangles[t][k] == a {
                    e.forward_count += 1;
                }
                tri_edges[t][k] = id;
                j += 1;
            }
            edges.push(e);
            i = j;
        }
        Edges { edges, tri_edges }
    }

    /// The triangle across side `k` of triangle `t`, if exactly one exists.
    pub fn neighbour(&self, t: usize, k: usize) -> Option<u32> {
        let e = &self.edges[self.tri_edges[t][k] as usize];
        if e.face_count != 2 {
            return None;
        }
        Some(if e.faces[0] as usize == t {
            e.faces[1]
        } else {
            e.faces[0]
        })
    }

    /// Triangles grouped into connected components (through shared edges);
    /// returns the component id of each triangle and the component count.
    /// Ids follow the lowest triangle index of each component.
    pub fn components(&self, mesh: &Mesh) -> (Vec<u32>, usize) {
        let n = mesh.triangles.len();
        let mut parent: Vec<u32> = (0..n as u32).collect();
        fn find(p: &mut [u32], mut x: u32) -> u32 {
            while p[x as usize] != x {
                p[x as usize] = p[p[x as usize] as usize];
                x = p[x as usize];
            }
            x
        }
        // Triangles sharing an edge, including non-manifold fans: join every
        // triangle of an edge with its first triangle.
        for (t, te) in self.tri_edges.iter().enumerate() {
            for &e in te {
                let f0 = self.edges[e as usize].faces[0];
                let (ra, rb) = (find(&mut parent, t as u32), find(&mut parent, f0));
                if ra != rb {
                    let (lo, hi) = (ra.min(rb), ra.max(rb));
                    parent[hi as usize] = lo;
                }
            }
        }
        let mut id = vec![u32::MAX; n];
        let mut label = vec![u32::MAX; n];
        let mut count = 0u32;
        for (t, slot) in id.iter_mut().enumerate() {
            let r = find(&mut parent, t as u32) as usize;
            if label[r] == u32::MAX {
                label[r] = count;
                count += 1;
            }
            *slot = label[r];
        }
        (id, count as usize)
    }

    /// Boundary loops as vertex cycles (each in the direction its triangles
    /// traverse it), or `None` when the boundary is not a set of simple
    /// loops. Loops are listed by their smallest starting edge, so the
    /// result is deterministic.
    pub fn boundary_loops(&self, mesh: &Mesh) -> Option<Vec<Vec<u32>>> {
        // Directed boundary edges a -> b as triangles traverse them.
        let mut next: Vec<(u32, u32)> = Vec::new();
        for (t, te) in self.tri_edges.iter().enumerate() {
            for (k, &e) in te.iter().enumerate() {
                if self.edges[e as usize].face_count == 1 {
                    let tri = mesh.triangles[t];
                    next.push((tri[k], tri[(k + 1) % 3]));
                }
            }
        }
        next.sort_unstable();
        if next.windows(2).any(|w| w[0].0 == w[1].0) {
            return None;
        }
        let mut used = vec![false; next.len()];
        let mut loops = Vec::new();
        for start in 0..next.len() {
            if used[start] {
                continue;
            }
            let mut cycle = Vec::new();
            let mut cur = start;
            loop {
                used[cur] = true;
                cycle.push(next[cur].0);
                let to = next[cur].1;
                match next.binary_search_by_key(&to, |&(a, _)| a) {
                    Ok(n) if !used[n] => cur = n,
                    Ok(n) if n == start => break,
                    _ => return None,
                }
            }
            loops.push(cycle);
        }
        Some(loops)
    }

    /// Counts and flags of the mesh's topology.
    pub fn summary(&self, mesh: &Mesh) -> TopologySummary {
        let boundary_edges = self.edges.iter().filter(|e| e.face_count == 1).count();
        let non_manifold_edges = self.edges.iter().filter(|e| e.face_count > 2).count();
        let inconsistent_winding_edges = self
            .edges
            .iter()
            .filter(|e| e.face_count == 2 && e.forward_count != 1)
            .count();
        let degenerate_index_triangles = mesh
            .triangles
            .iter()
            .filter(|t| t[0] == t[1] || t[1] == t[2] || t[2] == t[0])
            .count();
        let mut used = vec![false; mesh.positions.len()];
        for t in &mesh.triangles {
            for &i in t {
                if let Some(u) = used.get_mut(i as usize) {
                    *u = true;
                }
            }
        }
        let used_vertices = used.iter().filter(|&&u| u).count();
        let (_, components) = self.components(mesh);
        let loops = self.boundary_loops(mesh);
        TopologySummary {
            edges: self.edges.len(),
            boundary_edges,
            non_manifold_edges,
            inconsistent_winding_edges,
            degenerate_index_triangles,
            components,
            boundary_loops: loops.as_ref().map_or(0, Vec::len),
            boundary_loops_ambiguous: loops.is_none(),
            used_vertices,
            euler_characteristic: used_vertices as i64 - self.edges.len() as i64
                + mesh.triangles.len() as i64,
            closed: !mesh.triangles.is_empty()
                && boundary_edges == 0
                && non_manifold_edges == 0
                && degenerate_index_triangles == 0,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::procedural;

    #[test]
    fn closed_solids_have_euler_two_and_no_boundary() {
        for m in [
            procedural::icosahedron(),
            procedural::icosphere(2),
            procedural::cube(),
        ] {
            let e = Edges::build(&m);
            let s = e.summary(&m);
            assert!(s.closed, "{s:?}");
            assert_eq!(s.euler_characteristic, 2);
            assert_eq!(s.inconsistent_winding_edges, 0);
            assert_eq!(s.components, 1);
        }
    }

    #[test]
    fn torus_has_euler_zero() {
        let m = procedural::torus(1.0, 0.3, 24, 12);
        let s = Edges::build(&m).summary(&m);
        assert!(s.closed);
        assert_eq!(s.euler_characteristic, 0);
    }

    #[test]
    fn open_grid_has_one_boundary_loop_of_its_perimeter() {
        let m = procedural::grid(4, 3, 1.0);
        let e = Edges::build(&m);
        let s = e.summary(&m);
        assert!(!s.closed);
        assert_eq!(s.boundary_edges, 2 * (4 + 3));
        let loops = e.boundary_loops(&m).unwrap();
        assert_eq!(loops.len(), 1);
        assert_eq!(loops[0].len(), 14);
    }

    #[test]
    fn fin_makes_a_non_manifold_edge_and_two_components_count() {
        let mut m = procedural::icosahedron();
        let [a, b, _] = m.triangles[0];
        m.positions.push(glam::Vec3::new(5.0, 5.0, 5.0));
        let v = (m.positions.len() - 1) as u32;
        m.triangles.push([a, b, v]);
        let s = Edges::build(&m).summary(&m);
        assert_eq!(s.non_manifold_edges, 1);
        assert!(!s.closed);
        let mut two = procedural::icosahedron();
        let n = two.positions.len() as u32;
        let other = procedural::icosahedron();
        two.positions
            .extend(other.positions.iter().map(|p| *p + glam::Vec3::X * 3.0));
        two.triangles
            .extend(other.triangles.iter().map(|t| t.map(|i| i + n)));
        assert_eq!(Edges::build(&two).summary(&two).components, 2);
    }
}
