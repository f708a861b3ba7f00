//! Edge adjacency and the topological measures built on it: boundary and
//! non-manifold edges, winding consistency, connected components, boundary
//! loops, Euler characteristic.
//!
//! Edges are undirected vertex pairs `(a, b)` with `a < b`, found by
//! bucketing the `3 T` directed half-edges by `a` (a counting sort) and
//! sorting each small bucket by `(b, half-edge)`, so building is about
//! linear in `T`, deterministic, and needs no hash map. Run [`crate::weld::weld_by_position`] first when a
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
        // Half-edges bucketed by their smaller endpoint `a` (a counting
        // sort, linear), each bucket holding `(b, half-edge id)` with
        // `b = max`, id = 3 t + k. Scattered in id order and then sorted
        // within the (small) bucket, this is exactly the order of sorting
        // all `(a, b, id)` triples.
        let lo = |tri: &[u32; 3], k: usize| tri[k].min(tri[(k + 1) % 3]);
        let n_bucket = mesh
            .triangles
            .iter()
            .flat_map(|t| t.iter())
            .max()
            .map_or(0, |&m| m as usize + 1);
        let mut start = vec![0u32; n_bucket + 1];
        for tri in &mesh.triangles {
            for k in 0..3 {
                start[lo(tri, k) as usize + 1] += 1;
            }
        }
        for i in 0..n_bucket {
            start[i + 1] += start[i];
        }
        let mut fill: Vec<u32> = start[..n_bucket].to_vec();
        let mut half: Vec<(u32, u32)> = vec![(0, 0); 3 * t_count];
        for (t, tri) in mesh.triangles.iter().enumerate() {
            for k in 0..3 {
                let a = lo(tri, k) as usize;
                let b = tri[k].max(tri[(k + 1) % 3]);
                half[fill[a] as usize] = (b, (3 * t + k) as u32);
                fill[a] += 1;
            }
        }
        drop(fill);
        let mut edges: Vec<Edge> = Vec::with_capacity(3 * t_count / 2 + 1);
        let mut tri_edges = vec![[u32::MAX; 3]; t_count];
        for a in 0..n_bucket {
            let bucket = &mut half[start[a] as usize..start[a + 1] as usize];
            bucket.sort_unstable();
            let a = a as u32;
            let mut i = 0;
            while i < bucket.len() {
                let b = bucket[i].0;
                let mut e = Edge {
                    v: [a, b],
                    face_count: 0,
                    faces: [u32::MAX; 2],
                    forward_count: 0,
                };
                let id = edges.len() as u32;
                while i < bucket.len() && bucket[i].0 == b {
                    let h = bucket[i].1 as usize;
                    let (t, k) = (h / 3, h % 3);
                    if (e.face_count as usize) < 2 {
                        e.faces[e.face_count as usize] = t as u32;
                    }
                    e.face_count += 1;
                    if mesh.triangles[t][k] == a {
                        e.forward_count += 1;
                    }
                    tri_edges[t][k] = id;
                    i += 1;
                }
                edges.push(e);
            }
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

    /// The former build: one sort of all `(min, max, half-edge)` triples.
    fn build_by_full_sort(mesh: &Mesh) -> Edges {
        let t_count = mesh.triangles.len();
        let mut half: Vec<(u32, u32, u32)> = Vec::new();
        for (t, tri) in mesh.triangles.iter().enumerate() {
            for k in 0..3 {
                let (a, b) = (tri[k], tri[(k + 1) % 3]);
                half.push((a.min(b), a.max(b), (3 * t + k) as u32));
            }
        }
        half.sort_unstable();
        let mut edges: Vec<Edge> = Vec::new();
        let mut tri_edges = vec![[u32::MAX; 3]; t_count];
        for &(a, b, h) in &half {
            if edges.last().is_none_or(|e| e.v != [a, b]) {
                edges.push(Edge {
                    v: [a, b],
                    face_count: 0,
                    faces: [u32::MAX; 2],
                    forward_count: 0,
                });
            }
            let id = edges.len() as u32 - 1;
            let e = edges.last_mut().unwrap();
            let (t, k) = (h as usize / 3, h as usize % 3);
            if e.face_count < 2 {
                e.faces[e.face_count as usize] = t as u32;
            }
            e.face_count += 1;
            if mesh.triangles[t][k] == a {
                e.forward_count += 1;
            }
            tri_edges[t][k] = id;
        }
        Edges { edges, tri_edges }
    }

    #[test]
    fn bucketed_build_matches_the_full_sort() {
        // Closed, open, non-manifold (a fin), repeated and degenerate
        // triangles, unused vertices, and an empty mesh.
        let mut fin = procedural::cube();
        fin.positions.push(glam::Vec3::new(5.0, 5.0, 5.0));
        fin.positions.push(glam::Vec3::new(6.0, 5.0, 5.0));
        let [a, b, _] = fin.triangles[0];
        let n = fin.positions.len() as u32;
        fin.triangles.push([a, b, n - 1]);
        fin.triangles.push([b, a, n - 2]);
        fin.triangles.push(fin.triangles[3]);
        fin.triangles.push([a, a, b]);
        for m in [
            procedural::icosphere(3),
            procedural::grid(7, 5, 1.0),
            fin,
            Mesh::new(vec![glam::Vec3::ZERO; 3], vec![]),
        ] {
            let (new, old) = (Edges::build(&m), build_by_full_sort(&m));
            assert_eq!(new.edges, old.edges);
            assert_eq!(new.tri_edges, old.tri_edges);
        }
    }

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
