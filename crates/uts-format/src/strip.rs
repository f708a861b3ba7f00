//! Generalized triangle strips (formula (2): `T_start = {V1, V2, V3}`,
//! `T_next = {Nv}`) and their construction from edge adjacency.
//!
//! A strip starts with a base triangle `[a, b, c]` (counter-clockwise). Each
//! following triangle shares an edge with the previous one and adds one
//! vertex `v`; a one-bit strip control says which edge continues
//! ([`StripEdge`]):
//!
//! - `BC`: across edge `(b, c)`; the next triangle is `[c, b, v]`;
//! - `CA`: across edge `(c, a)`; the next triangle is `[a, c, v]`.
//!
//! Both keep the winding of the previous triangle (a consistently wound
//! neighbour traverses the shared edge the other way), so decoded triangles
//! keep the input's orientation. The shared edge is always corners 0 and 1
//! of the new triangle, and the vertex of the previous triangle opposite the
//! shared edge is `a` for `BC` and `b` for `CA` (the parallelogram
//! predictor's third point).
//!
//! [`build_strips`] is greedy: it grows a strip by alternating sides
//! (zig-zag, so strips run straight across regular regions), and starts the
//! next strip beside the previous one, so that consecutive strips share
//! vertices (the compact profile reuses them).

use uts_mesh::{Edges, Mesh};

use crate::lattice::{LatticePoint, LatticeTriangle};

/// Which edge of the previous triangle `[a, b, c]` the next triangle shares
/// (the one-bit strip control; format constant: `BC = 0`, `CA = 1`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum StripEdge {
    /// Edge `(b, c)`: next triangle `[c, b, v]`.
    BC = 0,
    /// Edge `(c, a)`: next triangle `[a, c, v]`.
    CA = 1,
}

impl StripEdge {
    /// From the control bit.
    pub fn from_bit(b: u32) -> StripEdge {
        if b & 1 == 0 {
            StripEdge::BC
        } else {
            StripEdge::CA
        }
    }
}

/// The triangle that follows `prev` across `edge` with new vertex `v`.
#[inline]
pub fn next_triangle<P: Copy>(prev: &[P; 3], edge: StripEdge, v: P) -> [P; 3] {
    match edge {
        StripEdge::BC => [prev[2], prev[1], v],
        StripEdge::CA => [prev[0], prev[2], v],
    }
}

/// The vertex of `prev` opposite the shared edge (parallelogram predictor).
#[inline]
pub fn opposite<P: Copy>(prev: &[P; 3], edge: StripEdge) -> P {
    match edge {
        StripEdge::BC => prev[0],
        StripEdge::CA => prev[1],
    }
}

/// One following triangle of a strip: the control and the new vertex.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct StripStep {
    /// Which edge of the previous triangle continues.
    pub edge: StripEdge,
    /// The new vertex, lattice units.
    pub vertex: LatticePoint,
}

/// A strip on the lattice: a base triangle and the steps that follow it.
#[derive(Clone, Debug, PartialEq, Eq, Default)]
pub struct LatticeStrip {
    /// The base triangle, counter-clockwise.
    pub base: LatticeTriangle,
    /// The following triangles.
    pub steps: Vec<StripStep>,
}

impl LatticeStrip {
    /// Number of triangles (`1 + steps`).
    pub fn len(&self) -> usize {
        1 + self.steps.len()
    }

    /// A strip always holds its base triangle.
    pub fn is_empty(&self) -> bool {
        false
    }

    /// The strip's triangles in order.
    pub fn triangles(&self) -> Vec<LatticeTriangle> {
        let mut out = Vec::with_capacity(self.len());
        let mut cur = self.base;
        out.push(cur);
        for s in &self.steps {
            cur = next_triangle(&cur, s.edge, s.vertex);
            out.push(cur);
        }
        out
    }
}

/// A strip over mesh vertex indices: oriented base triangle and steps.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct IndexStrip {
    /// Base triangle (a rotation of an input triangle).
    pub base: [u32; 3],
    /// Following triangles: control and new vertex index.
    pub steps: Vec<(StripEdge, u32)>,
    /// The input triangle index of every triangle of the strip, in order.
    pub source: Vec<u32>,
}

impl IndexStrip {
    /// Maps the strip onto the lattice through `points` (one per vertex).
    pub fn to_lattice(&self, points: &[LatticePoint]) -> LatticeStrip {
        LatticeStrip {
            base: self.base.map(|i| points[i as usize]),
            steps: self
                .steps
                .iter()
                .map(|&(edge, v)| StripStep {
                    edge,
                    vertex: points[v as usize],
                })
                .collect(),
        }
    }
}

/// The unvisited, consistently wound neighbour of triangle `t` across the
/// directed edge `u -> v` of `t`: its index and its third vertex.
fn across(
    mesh: &Mesh,
    edges: &Edges,
    visited: &[bool],
    t: usize,
    u: u32,
    v: u32,
) -> Option<(u32, u32)> {
    let tri = mesh.triangles[t];
    let k = (0..3).find(|&k| tri[k] == u && tri[(k + 1) % 3] == v)?;
    let n = edges.neighbour(t, k)? as usize;
    if visited[n] {
        return None;
    }
    let nt = mesh.triangles[n];
    if nt[0] == nt[1] || nt[1] == nt[2] || nt[2] == nt[0] {
        return None;
    }
    let j = (0..3).find(|&j| nt[j] == v && nt[(j + 1) % 3] == u)?;
    Some((n as u32, nt[(j + 2) % 3]))
}

/// Covers every triangle of `mesh` exactly once with generalized strips,
/// deterministically, grouped into blocks of `block_triangles` (strips never
/// cross a block boundary). Each block is grown breadth-first from one seed
/// so that it is a compact patch: its vertices are shared by many of its
/// triangles (the compact profile sends each of them once) and its bounding
/// box and normal cone are tight. `edges` must be `Edges::build(mesh)` of a
/// mesh that passes `Mesh::validate` (welded, so that neighbours are found).
pub fn build_strips(mesh: &Mesh, edges: &Edges, block_triangles: usize) -> Vec<IndexStrip> {
    let t_count = mesh.triangles.len();
    let cap = block_triangles.max(1);
    // Strips about as long as the block is wide keep the block compact.
    let max_strip = ((2 * cap) as f64).sqrt().ceil() as usize + 1;
    let mut visited = vec![false; t_count];
    let mut strips: Vec<IndexStrip> = Vec::new();
    let mut scan = 0usize;
    // Breadth-first candidates inside the current block, and candidates
    // for the next block's seed (neighbours of earlier blocks).
    let mut queue: std::collections::VecDeque<u32> = std::collections::VecDeque::new();
    let mut frontier: Vec<u32> = Vec::new();
    let mut in_block = 0usize;
    loop {
        if in_block >= cap {
            in_block = 0;
            frontier.extend(queue.drain(..));
        }
        let mut seed = None;
        while let Some(t) = queue.pop_front() {
            if !visited[t as usize] {
                seed = Some(t as usize);
                break;
            }
        }
        if seed.is_none() {
            while let Some(t) = frontier.pop() {
                if !visited[t as usize] {
                    seed = Some(t as usize);
                    break;
                }
            }
        }
        let seed = match seed {
            Some(s) => s,
            None => {
                while scan < t_count && visited[scan] {
                    scan += 1;
                }
                if scan == t_count {
                    break;
                }
                scan
            }
        };
        visited[seed] = true;
        let tri = mesh.triangles[seed];
        let degenerate = tri[0] == tri[1] || tri[1] == tri[2] || tri[2] == tri[0];
        // Rotate the base so that the first continuation is across (b, c).
        let mut base = tri;
        if !degenerate {
            for r in 0..3 {
                let rot = [tri[r], tri[(r + 1) % 3], tri[(r + 2) % 3]];
                if across(mesh, edges, &visited, seed, rot[1], rot[2]).is_some() {
                    base = rot;
                    break;
                }
            }
        }
        let mut strip = IndexStrip {
            base,
            steps: Vec::new(),
            source: vec![seed as u32],
        };
        if !degenerate {
            let mut cur = base;
            let mut cur_t = seed;
            let mut last = StripEdge::CA;
            while in_block + strip.source.len() < cap && strip.source.len() < max_strip {
                let order = match last {
                    StripEdge::CA => [StripEdge::BC, StripEdge::CA],
                    StripEdge::BC => [StripEdge::CA, StripEdge::BC],
                };
                // Candidates in alternation order, ranked by how many ways
                // they go on: one way (the strip hugs the covered region, so
                // blocks grow compact) before two, before none (a dead end).
                let mut pick: Option<(StripEdge, u32, u32, u8)> = None;
                for e in order {
                    let (u, v) = match e {
                        StripEdge::BC => (cur[1], cur[2]),
                        StripEdge::CA => (cur[2], cur[0]),
                    };
                    if let Some((n, x)) = across(mesh, edges, &visited, cur_t, u, v) {
                        let nt = next_triangle(&cur, e, x);
                        visited[n as usize] = true;
                        let ways = across(mesh, edges, &visited, n as usize, nt[1], nt[2]).is_some()
                            as u8
                            + across(mesh, edges, &visited, n as usize, nt[2], nt[0]).is_some()
                                as u8;
                        visited[n as usize] = false;
                        let rank = [2u8, 0, 1][ways as usize];
                        if pick.is_none_or(|p| rank < p.3) {
                            pick = Some((e, n, x, rank));
                        }
                    }
                }
                let stepped = pick.is_some();
                if let Some((e, n, x, _)) = pick {
                    visited[n as usize] = true;
                    cur = next_triangle(&cur, e, x);
                    cur_t = n as usize;
                    strip.steps.push((e, x));
                    strip.source.push(n);
                    last = e;
                }
                if !stepped {
                    break;
                }
            }
        }
        // Breadth-first: the strip's unvisited neighbours seed later strips.
        for &t in &strip.source {
            for k in 0..3 {
                if let Some(n) = edges.neighbour(t as usize, k) {
                    if !visited[n as usize] {
                        queue.push_back(n);
                    }
                }
            }
        }
        in_block += strip.source.len();
        strips.push(strip);
    }
    strips
}

#[cfg(test)]
mod tests {
    use super::*;
    use uts_mesh::procedural;

    fn canonical(t: [u32; 3]) -> [u32; 3] {
        let r = (0..3).min_by_key(|&r| t[r]).unwrap();
        [t[r], t[(r + 1) % 3], t[(r + 2) % 3]]
    }

    #[test]
    fn strips_cover_every_triangle_once_with_its_winding() {
        for m in [
            procedural::icosphere(3),
            procedural::torus(1.0, 0.3, 20, 9),
            procedural::grid(7, 5, 1.0),
        ] {
            let e = Edges::build(&m);
            let strips = build_strips(&m, &e, 50);
            let mut got: Vec<[u32; 3]> = Vec::new();
            for s in &strips {
                let mut cur = s.base;
                got.push(canonical(cur));
                for &(edge, v) in &s.steps {
                    cur = next_triangle(&cur, edge, v);
                    got.push(canonical(cur));
                }
                for (i, &src) in s.source.iter().enumerate() {
                    assert_eq!(
                        got[got.len() - s.source.len() + i],
                        canonical(m.triangles[src as usize])
                    );
                }
            }
            let mut want: Vec<[u32; 3]> = m.triangles.iter().map(|&t| canonical(t)).collect();
            got.sort_unstable();
            want.sort_unstable();
            assert_eq!(got, want);
            let mean = m.triangles.len() as f64 / strips.len() as f64;
            assert!(mean > 4.0, "strips too short: {mean} triangles on average");
        }
    }
}
