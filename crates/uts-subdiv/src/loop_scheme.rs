//! Loop subdivision (C. Loop, "Smooth Subdivision Surfaces Based on
//! Triangles", 1987): the topology-based baseline of method.md §3.
//!
//! Every level splits each triangle into four; a new edge point is
//! `3/8 (a + b) + 1/8 (c + d)` (`c`, `d` the opposite corners), or the
//! midpoint on a boundary or non-manifold edge; an old vertex of valence
//! `k` moves to `(1 - k beta) v + beta sum(neighbours)` with Warren's
//! `beta = 3 / (8 k)` for `k > 3` and `3/16` for `k = 3`; a boundary vertex to
//! `3/4 v + 1/8 (b1 + b2)`; vertices on more than two boundary or
//! non-manifold edges stay put. Loop ignores the normals, approximates
//! (shrinks coarse meshes) and is uniform: levels are added until every edge
//! is at most Lmax, so its count is far from the ideal (19) — the point of
//! the comparison.

use std::time::Instant;

use glam::{DVec3, Vec3};
use uts_mesh::{Edges, Mesh};

use crate::adaptive::checked_target_for_m;
use crate::normals::Prepared;
use crate::{GenStats, SubdivError};

/// Most levels tried (4^16 times the input).
pub const MAX_LEVELS: u32 = 16;

fn longest_edge(pos: &[DVec3], tris: &[[u32; 3]]) -> f64 {
    tris.iter()
        .map(|t| {
            let [a, b, c] = t.map(|i| pos[i as usize]);
            a.distance(b).max(b.distance(c)).max(c.distance(a))
        })
        .fold(0.0, f64::max)
}

/// One Loop level.
pub fn loop_level(pos: &[DVec3], tris: &[[u32; 3]]) -> (Vec<DVec3>, Vec<[u32; 3]>) {
    let mesh = Mesh::new(pos.iter().map(|p| p.as_vec3()).collect(), tris.to_vec());
    let edges = Edges::build(&mesh);
    let nv = pos.len();
    let mut sum = vec![DVec3::ZERO; nv];
    let mut valence = vec![0u32; nv];
    let mut bsum = vec![DVec3::ZERO; nv];
    let mut bcount = vec![0u32; nv];
    let mut new_pos: Vec<DVec3> = Vec::with_capacity(nv + edges.edges.len());
    let mut edge_pts = Vec::with_capacity(edges.edges.len());
    for e in &edges.edges {
        let [a, b] = e.v.map(|v| v as usize);
        sum[a] += pos[b];
        sum[b] += pos[a];
        valence[a] += 1;
        valence[b] += 1;
        if e.face_count == 2 {
            let opp = |f: u32| -> DVec3 {
                let t = tris[f as usize];
                let c = t.iter().find(|&&x| x as usize != a && x as usize != b);
                pos[*c.unwrap_or(&t[0]) as usize]
            };
            edge_pts.push((pos[a] + pos[b]) * 0.375 + (opp(e.faces[0]) + opp(e.faces[1])) * 0.125);
        } else {
            bsum[a] += pos[b];
            bsum[b] += pos[a];
            bcount[a] += 1;
            bcount[b] += 1;
            edge_pts.push((pos[a] + pos[b]) * 0.5);
        }
    }
    for v in 0..nv {
        let p = pos[v];
        new_pos.push(match (bcount[v], valence[v]) {
            (0, 0) => p,
            (0, k) => {
                let beta = if k == 3 {
                    3.0 / 16.0
                } else {
                    3.0 / (8.0 * k as f64)
                };
                p * (1.0 - k as f64 * beta) + sum[v] * beta
            }
            (2, _) => p * 0.75 + bsum[v] * 0.125,
            _ => p,
        });
    }
    new_pos.extend(edge_pts);
    let mut out = Vec::with_capacity(tris.len() * 4);
    for (t, tri) in tris.iter().enumerate() {
        let m = edges.tri_edges[t].map(|e| nv as u32 + e);
        out.push([tri[0], m[0], m[2]]);
        out.push([tri[1], m[1], m[0]]);
        out.push([tri[2], m[2], m[1]]);
        out.push([m[0], m[1], m[2]]);
    }
    (new_pos, out)
}

/// Loop levels until every edge is at most Lmax.
///
/// # Errors
/// [`SubdivError::TooManyTriangles`] before a level that would pass the
/// limit.
pub fn run(
    prep: &Prepared,
    lmax_m: f64,
    max_triangles: u64,
) -> Result<(Mesh, GenStats), SubdivError> {
    let t0 = Instant::now();
    let target = checked_target_for_m(lmax_m, &prep.positions)?;
    let mut pos = prep.positions.clone();
    let mut tris = prep.mesh.triangles.clone();
    let mut levels = 0;
    while longest_edge(&pos, &tris) > target && levels < MAX_LEVELS {
        let next = tris.len() as u64 * 4;
        if next > max_triangles {
            return Err(SubdivError::TooManyTriangles {
                predicted: next,
                exact: true,
                limit: max_triangles,
                lmax_m,
            });
        }
        (pos, tris) = loop_level(&pos, &tris);
        levels += 1;
    }
    let positions: Vec<Vec3> = pos.iter().map(|p| p.as_vec3()).collect();
    let n = tris.len() as u64;
    Ok((
        Mesh::new(positions, tris),
        GenStats {
            predicted_triangles: n,
            generate_s: t0.elapsed().as_secs_f64(),
            ..GenStats::default()
        },
    ))
}

#[cfg(test)]
mod tests {
    use super::*;
    use uts_mesh::procedural;

    #[test]
    fn loop_shrinks_the_icosahedron_and_stays_closed() {
        let m = procedural::icosahedron();
        let pos: Vec<DVec3> = m.positions.iter().map(|p| p.as_dvec3()).collect();
        let (p2, t2) = loop_level(&pos, &m.triangles);
        assert_eq!(t2.len(), 80);
        let mesh = Mesh::new(p2.iter().map(|p| p.as_vec3()).collect(), t2);
        assert!(Edges::build(&mesh).summary(&mesh).closed);
        // Old vertices move inwards (approximating scheme).
        assert!(p2[0].length() < 1.0 - 1e-3);
    }
}
