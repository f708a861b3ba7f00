//! Procedural meshes with known geometry, for tests, benchmarks and the demo.
//!
//! All are in metres, counter-clockwise from outside, and closed unless said
//! otherwise. Where the exact surface is known (sphere, torus) the normals are
//! the exact unit normals of that surface at each vertex, so a normal-based
//! subdivision can be measured against the true shape.

use std::collections::HashMap;

use glam::Vec3;

use crate::Mesh;

/// The regular icosahedron inscribed in the unit sphere (12 vertices,
/// 20 triangles), with exact unit sphere normals.
pub fn icosahedron() -> Mesh {
    let p = (1.0 + 5f64.sqrt()) / 2.0;
    let raw = [
        [-1.0, p, 0.0],
        [1.0, p, 0.0],
        [-1.0, -p, 0.0],
        [1.0, -p, 0.0],
        [0.0, -1.0, p],
        [0.0, 1.0, p],
        [0.0, -1.0, -p],
        [0.0, 1.0, -p],
        [p, 0.0, -1.0],
        [p, 0.0, 1.0],
        [-p, 0.0, -1.0],
        [-p, 0.0, 1.0],
    ];
    let positions: Vec<Vec3> = raw
        .iter()
        .map(|v: &[f64; 3]| {
            let n = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
            Vec3::new((v[0] / n) as f32, (v[1] / n) as f32, (v[2] / n) as f32)
        })
        .collect();
    let triangles = vec![
        [0, 11, 5],
        [0, 5, 1],
        [0, 1, 7],
        [0, 7, 10],
        [0, 10, 11],
        [1, 5, 9],
        [5, 11, 4],
        [11, 10, 2],
        [10, 7, 6],
        [7, 1, 8],
        [3, 9, 4],
        [3, 4, 2],
        [3, 2, 6],
        [3, 6, 8],
        [3, 8, 9],
        [4, 9, 5],
        [2, 4, 11],
        [6, 2, 10],
        [8, 6, 7],
        [9, 8, 1],
    ];
    sphere_normals(Mesh::new(positions, triangles))
}

fn sphere_normals(mut m: Mesh) -> Mesh {
    m.normals = Some(m.positions.iter().map(|p| p.normalize()).collect());
    m
}

/// The icosahedron split `level` times at edge midpoints, each new vertex
/// pushed onto the unit sphere: `20 * 4^level` triangles, exact normals.
pub fn icosphere(level: u32) -> Mesh {
    let mut m = icosahedron();
    for _ in 0..level {
        let mut mid: HashMap<(u32, u32), u32> = HashMap::new();
        let mut tris = Vec::with_capacity(m.triangles.len() * 4);
        let mut pos = m.positions.clone();
        let mut midpoint = |a: u32, b: u32, pos: &mut Vec<Vec3>| -> u32 {
            *mid.entry((a.min(b), a.max(b))).or_insert_with(|| {
                let p = (pos[a as usize].as_dvec3() + pos[b as usize].as_dvec3()).normalize();
                pos.push(p.as_vec3());
                (pos.len() - 1) as u32
            })
        };
        for &[a, b, c] in &m.triangles {
            let ab = midpoint(a, b, &mut pos);
            let bc = midpoint(b, c, &mut pos);
            let ca = midpoint(c, a, &mut pos);
            tris.extend_from_slice(&[[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]);
        }
        m = Mesh::new(pos, tris);
    }
    sphere_normals(m)
}

/// A latitude-longitude sphere of radius `radius_m` with `segments`
/// meridians and `rings` latitude bands (poles are single vertices), exact
/// normals. Its triangles are uneven in size (small near the poles).
///
/// # Panics
/// If `segments < 3` or `rings < 2`.
pub fn uv_sphere(radius_m: f32, segments: u32, rings: u32) -> Mesh {
    assert!(
        segments >= 3 && rings >= 2,
        "uv_sphere needs segments >= 3, rings >= 2"
    );
    let mut pos = vec![Vec3::new(0.0, 0.0, radius_m)];
    for r in 1..rings {
        let th = std::f64::consts::PI * r as f64 / rings as f64;
        for s in 0..segments {
            let ph = 2.0 * std::f64::consts::PI * s as f64 / segments as f64;
            pos.push(
                (glam::DVec3::new(th.sin() * ph.cos(), th.sin() * ph.sin(), th.cos())
                    * radius_m as f64)
                    .as_vec3(),
            );
        }
    }
    pos.push(Vec3::new(0.0, 0.0, -radius_m));
    let south = (pos.len() - 1) as u32;
    let ring = |r: u32, s: u32| 1 + (r - 1) * segments + (s % segments);
    let mut tris = Vec::new();
    for s in 0..segments {
        tris.push([0, ring(1, s), ring(1, s + 1)]);
        tris.push([south, ring(rings - 1, s + 1), ring(rings - 1, s)]);
    }
    for r in 1..rings - 1 {
        for s in 0..segments {
            let (a, b, c, d) = (
                ring(r, s),
                ring(r, s + 1),
                ring(r + 1, s),
                ring(r + 1, s + 1),
            );
            tris.push([a, c, d]);
            tris.push([a, d, b]);
        }
    }
    sphere_normals(Mesh::new(pos, tris))
}

/// A torus around the z axis: ring radius `major_m`, tube radius `minor_m`,
/// `nu` segments around the ring and `nv` around the tube; exact normals.
///
/// # Panics
/// If `nu < 3` or `nv < 3`.
pub fn torus(major_m: f32, minor_m: f32, nu: u32, nv: u32) -> Mesh {
    assert!(nu >= 3 && nv >= 3, "torus needs nu, nv >= 3");
    let tau = std::f64::consts::TAU;
    let (mut pos, mut nrm) = (Vec::new(), Vec::new());
    for i in 0..nu {
        let u = tau * i as f64 / nu as f64;
        for j in 0..nv {
            let v = tau * j as f64 / nv as f64;
            let n = glam::DVec3::new(v.cos() * u.cos(), v.cos() * u.sin(), v.sin());
            let c = glam::DVec3::new(u.cos(), u.sin(), 0.0) * major_m as f64;
            pos.push((c + n * minor_m as f64).as_vec3());
            nrm.push(n.as_vec3());
        }
    }
    let id = |i: u32, j: u32| (i % nu) * nv + (j % nv);
    let mut tris = Vec::new();
    for i in 0..nu {
        for j in 0..nv {
            let (a, b, c, d) = (id(i, j), id(i + 1, j), id(i, j + 1), id(i + 1, j + 1));
            tris.push([a, b, d]);
            tris.push([a, d, c]);
        }
    }
    let mut m = Mesh::new(pos, tris);
    m.normals = Some(nrm);
    m
}

const CUBE_CORNERS: [[f32; 3]; 8] = [
    [-1.0, -1.0, -1.0],
    [1.0, -1.0, -1.0],
    [1.0, 1.0, -1.0],
    [-1.0, 1.0, -1.0],
    [-1.0, -1.0, 1.0],
    [1.0, -1.0, 1.0],
    [1.0, 1.0, 1.0],
    [-1.0, 1.0, 1.0],
];
/// Faces of the cube as corner quads, counter-clockwise from outside, with
/// their outward normal.
const CUBE_FACES: [([u32; 4], [f32; 3]); 6] = [
    ([0, 3, 2, 1], [0.0, 0.0, -1.0]),
    ([4, 5, 6, 7], [0.0, 0.0, 1.0]),
    ([0, 1, 5, 4], [0.0, -1.0, 0.0]),
    ([2, 3, 7, 6], [0.0, 1.0, 0.0]),
    ([1, 2, 6, 5], [1.0, 0.0, 0.0]),
    ([0, 4, 7, 3], [-1.0, 0.0, 0.0]),
];

/// The cube `[-1, 1]^3` m with shared corners (8 vertices, 12 triangles),
/// no normals: every edge is a 90° crease.
pub fn cube() -> Mesh {
    let mut tris = Vec::new();
    for (q, _) in CUBE_FACES {
        tris.push([q[0], q[1], q[2]]);
        tris.push([q[0], q[2], q[3]]);
    }
    Mesh::new(CUBE_CORNERS.iter().map(|c| Vec3::from(*c)).collect(), tris)
}

/// The cube `[-1, 1]^3` m stored as a file with hard edges stores it:
/// 24 vertices, each corner repeated per face with that face's normal (split
/// normals, like the Khronos glTF box). Welding by position gives [`cube`]'s
/// topology back.
pub fn cube_split_normals() -> Mesh {
    let (mut pos, mut nrm, mut tris) = (Vec::new(), Vec::new(), Vec::new());
    for (q, n) in CUBE_FACES {
        let base = pos.len() as u32;
        for &c in &q {
            pos.push(Vec3::from(CUBE_CORNERS[c as usize]));
            nrm.push(Vec3::from(n));
        }
        tris.push([base, base + 1, base + 2]);
        tris.push([base, base + 2, base + 3]);
    }
    let mut m = Mesh::new(pos, tris);
    m.normals = Some(nrm);
    m
}

/// An open, flat `nx` x `ny` grid of squares of side `cell_m` in the z = 0
/// plane, facing +z, with +z normals (one boundary loop).
///
/// # Panics
/// If `nx` or `ny` is zero.
pub fn grid(nx: u32, ny: u32, cell_m: f32) -> Mesh {
    assert!(nx > 0 && ny > 0, "grid needs nx, ny > 0");
    let mut pos = Vec::new();
    for j in 0..=ny {
        for i in 0..=nx {
            pos.push(Vec3::new(i as f32 * cell_m, j as f32 * cell_m, 0.0));
        }
    }
    let id = |i: u32, j: u32| j * (nx + 1) + i;
    let mut tris = Vec::new();
    for j in 0..ny {
        for i in 0..nx {
            tris.push([id(i, j), id(i + 1, j), id(i + 1, j + 1)]);
            tris.push([id(i, j), id(i + 1, j + 1), id(i, j + 1)]);
        }
    }
    let n = pos.len();
    let mut m = Mesh::new(pos, tris);
    m.normals = Some(vec![Vec3::Z; n]);
    m
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sphere_vertices_lie_on_the_unit_sphere() {
        for m in [icosahedron(), icosphere(3), uv_sphere(1.0, 16, 8)] {
            m.validate().unwrap();
            for p in &m.positions {
                assert!((p.length() - 1.0).abs() < 1e-6);
            }
        }
        assert_eq!(icosphere(3).triangle_count(), 20 * 64);
    }

    #[test]
    fn triangles_face_outward() {
        for m in [
            icosphere(1),
            uv_sphere(2.0, 12, 6),
            cube(),
            cube_split_normals(),
            torus(1.0, 0.25, 16, 8),
        ] {
            let c = m.bounds().center_m();
            for t in 0..m.triangle_count() {
                let [a, b, cc] = m.corners_f64(t);
                let n = (b - a).cross(cc - a);
                let centroid = (a + b + cc) / 3.0;
                // For the torus, outward is away from the tube axis circle.
                let out = if m.triangle_count() == 2 * 16 * 8 {
                    let ring = glam::DVec3::new(centroid.x, centroid.y, 0.0).normalize();
                    centroid - ring
                } else {
                    centroid - c
                };
                assert!(n.dot(out) > 0.0, "triangle {t} faces inward");
            }
        }
    }
}
