//! Vertex normals for normal-based subdivision (method.md §3), and the rule
//! that turns them into the normals each edge curve uses.
//!
//! 1. Vertices are welded by exact position first
//!    ([`uts_mesh::weld_by_position`]), so a file that stores a corner once
//!    per face (split normals) gets one vertex with several *corner
//!    normals*. Triangles with a repeated index are dropped (zero area).
//! 2. Corner normals come from the file where it has them
//!    ([`NormalSource::Auto`]); otherwise, and for file normals that are
//!    zero, not finite, or point against their face (flipped), from
//!    angle-weighted face normals (Thürmer and Wüthrich 1998) summed over
//!    each vertex's *smoothing group*: the corners joined through edges
//!    whose dihedral angle is at most the crease angle. Such fallbacks are
//!    counted.
//! 3. Edge normals ([`edge_data`]): where both sides agree on a normal at an
//!    endpoint it is used as is. Where they differ (a crease: split file
//!    normals or a dihedral above the crease angle) the crease tangent at
//!    that endpoint is `d = nA × nB`, the line where the two tangent planes
//!    meet; the edge curve must leave the endpoint along `d`, so uts uses
//!    the unit normal that lies in the plane of `d` and the chord,
//!    perpendicular to `d` (sign towards `nA + nB`). Both sides use the same
//!    pair, so the crease curve is evaluated identically from both sides,
//!    and a circular crease (a cylinder's rim) is reproduced as a circle.
//!    The curve's angle to the chord is capped at the larger of the angles
//!    the chord makes with the two sides' tangent planes, which the
//!    crease tangent of a true crease meets exactly; an ill-conditioned
//!    tangent (shallow crease, cone tip) no longer throws the curve out.

use glam::DVec3;
use rayon::prelude::*;
use uts_mesh::{weld_by_position, Edges, Mesh};

/// Where corner normals come from.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum NormalSource {
    /// The file's normals where present (default), computed ones otherwise.
    #[default]
    Auto,
    /// Always computed from the faces (angle-weighted, split at creases).
    Computed,
}

/// Counts of what the normal stage found and did.
#[derive(Clone, Debug, Default, PartialEq, Eq, serde::Serialize)]
pub struct NormalStats {
    /// True when the file's normals were used.
    pub from_file: bool,
    /// File normals that were zero or not finite (replaced by computed ones).
    pub zero_normals: usize,
    /// File normals pointing against their face (replaced by computed ones).
    pub flipped_normals: usize,
    /// Triangles with a repeated vertex index, dropped.
    pub dropped_degenerate: usize,
    /// Triangles of zero area (kept; they get no curvature of their own).
    pub zero_area_triangles: usize,
    /// Vertices whose computed normal had no non-degenerate face (given +z).
    pub orphan_normals: usize,
    /// Edges whose two sides disagree on a normal (creases and split normals).
    pub crease_edges: usize,
    /// Edges used by more than two triangles (evaluated straight).
    pub non_manifold_edges: usize,
}

/// A mesh ready for subdivision: welded, with per-corner normals and edges.
#[derive(Clone, Debug)]
pub struct Prepared {
    /// Welded mesh (positions `f32`, no attributes), degenerate-index
    /// triangles removed.
    pub mesh: Mesh,
    /// Welded positions in `f64`, metres.
    pub positions: Vec<DVec3>,
    /// Unit normal of each triangle corner.
    pub corner_normals: Vec<[DVec3; 3]>,
    /// Edge adjacency of `mesh`.
    pub edges: Edges,
    /// What was found.
    pub stats: NormalStats,
}

fn face_normal(p: &[DVec3], t: [u32; 3]) -> DVec3 {
    let [a, b, c] = t.map(|i| p[i as usize]);
    (b - a).cross(c - a)
}

fn find(p: &mut [u32], mut x: u32) -> u32 {
    while p[x as usize] != x {
        p[x as usize] = p[p[x as usize] as usize];
        x = p[x as usize];
    }
    x
}

/// Welds `input` by position and gives every corner a unit normal.
///
/// `crease_angle_rad`: edges whose dihedral angle (between face normals)
/// exceeds it split the computed normals. `input` must pass
/// [`Mesh::validate`].
pub fn prepare(input: &Mesh, source: NormalSource, crease_angle_rad: f64) -> Prepared {
    let welded = weld_by_position(input);
    let mut stats = NormalStats::default();
    let mut mesh = welded.mesh;
    let mut src_tris: Vec<usize> = Vec::with_capacity(mesh.triangles.len());
    let mut kept = Vec::with_capacity(mesh.triangles.len());
    for (t, tri) in mesh.triangles.iter().enumerate() {
        if tri[0] == tri[1] || tri[1] == tri[2] || tri[2] == tri[0] {
            stats.dropped_degenerate += 1;
        } else {
            kept.push(*tri);
            src_tris.push(t);
        }
    }
    mesh.triangles = kept;
    let positions: Vec<DVec3> = mesh.positions.iter().map(|p| p.as_dvec3()).collect();
    let nt = mesh.triangles.len();
    // Unit face normals and the corner angles (the weights of step 2), one
    // triangle at a time, so in parallel and beside the edge adjacency; the
    // sums below keep their order.
    let (edges, (funit, corner_angle)) = rayon::join(
        || Edges::build(&mesh),
        || -> (Vec<DVec3>, Vec<[f64; 3]>) {
            mesh.triangles
                .par_iter()
                .map(|&t| {
                    let p = t.map(|i| positions[i as usize]);
                    let w = std::array::from_fn(|k| {
                        let (a, b) = (p[(k + 1) % 3] - p[k], p[(k + 2) % 3] - p[k]);
                        let ang = a.angle_between(b);
                        if ang.is_finite() {
                            ang
                        } else {
                            0.0
                        }
                    });
                    (face_normal(&positions, t).normalize_or_zero(), w)
                })
                .unzip()
        },
    );
    stats.zero_area_triangles = funit.iter().filter(|n| **n == DVec3::ZERO).count();

    // Smoothing groups: union corners across smooth manifold edges.
    let cos_crease = crease_angle_rad.cos();
    let mut parent: Vec<u32> = (0..3 * nt as u32).collect();
    for e in &edges.edges {
        if e.face_count != 2 || e.forward_count != 1 {
            continue;
        }
        let [f0, f1] = e.faces.map(|f| f as usize);
        let (n0, n1) = (funit[f0], funit[f1]);
        let smooth = n0 == DVec3::ZERO || n1 == DVec3::ZERO || n0.dot(n1) >= cos_crease;
        if !smooth {
            continue;
        }
        for v in e.v {
            let c0 = corner_of(&mesh.triangles[f0], v) + 3 * f0;
            let c1 = corner_of(&mesh.triangles[f1], v) + 3 * f1;
            let (r0, r1) = (find(&mut parent, c0 as u32), find(&mut parent, c1 as u32));
            if r0 != r1 {
                parent[r0.max(r1) as usize] = r0.min(r1);
            }
        }
    }
    let mut group_sum = vec![DVec3::ZERO; 3 * nt];
    for (t, (w, fu)) in corner_angle.iter().zip(&funit).enumerate() {
        for (k, &w) in w.iter().enumerate() {
            let c = 3 * t + k;
            let r = find(&mut parent, c as u32);
            // Every corner now points at its root, for the pass below.
            parent[c] = r;
            group_sum[r as usize] += *fu * w;
        }
    }
    let (computed, orphans): (Vec<[DVec3; 3]>, Vec<u8>) = funit
        .par_iter()
        .enumerate()
        .map(|(t, fu)| {
            let mut orphans = 0u8;
            let out = std::array::from_fn(|k| {
                let r = parent[3 * t + k] as usize;
                let mut n = group_sum[r].normalize_or_zero();
                if n == DVec3::ZERO {
                    n = *fu;
                }
                if n == DVec3::ZERO {
                    n = DVec3::Z;
                    orphans += 1;
                }
                n
            });
            (out, orphans)
        })
        .unzip();
    stats.orphan_normals = orphans.iter().map(|&o| o as usize).sum();

    let file_normals = match (source, &input.normals) {
        (NormalSource::Auto, Some(n)) if n.len() == input.positions.len() => Some(n),
        _ => None,
    };
    let corner_normals = match file_normals {
        None => computed,
        Some(fnrm) => {
            stats.from_file = true;
            let mut out = computed;
            for (t, &src) in src_tris.iter().enumerate() {
                let tri_in = input.triangles[src];
                for k in 0..3 {
                    let n = fnrm[tri_in[k] as usize].as_dvec3();
                    let len = n.length();
                    if !(len.is_finite() && len > 1e-12) {
                        stats.zero_normals += 1;
                        continue;
                    }
                    let n = n / len;
                    if funit[t] != DVec3::ZERO && n.dot(funit[t]) < 0.0 {
                        stats.flipped_normals += 1;
                        continue;
                    }
                    out[t][k] = n;
                }
            }
            out
        }
    };
    for e in &edges.edges {
        if e.face_count > 2 {
            stats.non_manifold_edges += 1;
        } else if e.face_count == 2 {
            let [f0, f1] = e.faces.map(|f| f as usize);
            let split = e.v.iter().any(|&v| {
                corner_normals[f0][corner_of(&mesh.triangles[f0], v)]
                    != corner_normals[f1][corner_of(&mesh.triangles[f1], v)]
            });
            if split {
                stats.crease_edges += 1;
            }
        }
    }
    Prepared {
        mesh,
        positions,
        corner_normals,
        edges,
        stats,
    }
}

/// Which corner (0, 1, 2) of `tri` is vertex `v`.
///
/// # Panics
/// If `v` is not a corner of `tri`.
#[inline]
pub fn corner_of(tri: &[u32; 3], v: u32) -> usize {
    tri.iter()
        .position(|&x| x == v)
        .expect("vertex of triangle")
}

/// The normal an edge curve uses at an endpoint where the two sides give
/// `na` and `nb`; `chord` is the edge vector away from that endpoint.
pub fn crease_normal(na: DVec3, nb: DVec3, chord: DVec3) -> DVec3 {
    if na == nb {
        return na;
    }
    let sum = na + nb;
    let d = na.cross(nb);
    let dl = d.length();
    if dl < 1e-9 {
        // Nearly equal (or opposite) normals: their mean.
        return sum.normalize_or(na);
    }
    let d = d / dl;
    let c = chord.normalize_or_zero();
    let m = c - d * c.dot(d);
    let ml = m.length();
    let n = if ml < 1e-9 {
        // The chord runs along the crease: a straight crease, any normal
        // perpendicular to it gives a straight edge.
        let s = sum - d * sum.dot(d);
        s.normalize_or(na)
    } else {
        m / ml
    };
    let n = if n.dot(sum) < 0.0 { -n } else { n };
    cap_chord_angle(n, c, na.dot(c).abs().max(nb.dot(c).abs()))
}

/// `n` turned about the chord direction `c` (unit) so that `|c·n|` is at
/// most `s_max`: the edge curve then leaves the endpoint no steeper than
/// either side's own tangent plane lets it. The crease tangent `nA × nB`
/// is ill-conditioned where the two sides are nearly parallel (a shallow
/// crease with slightly wrong normals: its direction error is the normals'
/// error over the sine of the dihedral angle) or where many creases meet
/// at a point (a cone tip), and there it would tilt the curve far more
/// than either side's normal does. On a circular rim the crease normal
/// already meets the bound with equality, so the rim stays a circle.
fn cap_chord_angle(n: DVec3, c: DVec3, s_max: f64) -> DVec3 {
    let s = n.dot(c);
    if s.abs() <= s_max || c == DVec3::ZERO {
        return n;
    }
    let u = (n - c * s).normalize_or_zero();
    if u == DVec3::ZERO {
        return n;
    }
    let s_new = s_max.min(1.0).copysign(s);
    c * s_new + u * (1.0 - s_new * s_new).max(0.0).sqrt()
}

/// The [`crate::EdgeData`] of edge `e` of a prepared mesh.
pub fn edge_data(prep: &Prepared, e: usize) -> crate::EdgeData {
    let edge = &prep.edges.edges[e];
    let [a, b] = edge.v;
    let p = [prep.positions[a as usize], prep.positions[b as usize]];
    let side = |f: u32| -> [DVec3; 2] {
        let tri = &prep.mesh.triangles[f as usize];
        let cn = &prep.corner_normals[f as usize];
        [cn[corner_of(tri, a)], cn[corner_of(tri, b)]]
    };
    let s0 = side(edge.faces[0]);
    let (s1, sides) = if edge.face_count >= 2 {
        (side(edge.faces[1]), 2)
    } else {
        (s0, 1)
    };
    let n = [
        crease_normal(s0[0], s1[0], p[1] - p[0]),
        crease_normal(s0[1], s1[1], p[0] - p[1]),
    ];
    crate::EdgeData {
        p,
        n,
        side_n: [s0, s1],
        sides,
        straight: edge.face_count > 2,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use uts_mesh::procedural;

    #[test]
    fn cube_corners_get_three_normals_and_all_edges_are_creases() {
        let p = prepare(&procedural::cube(), NormalSource::Auto, 30f64.to_radians());
        assert_eq!(p.stats.crease_edges, 12);
        for (t, tri) in p.mesh.triangles.iter().enumerate() {
            let f = face_normal(&p.positions, *tri).normalize();
            for n in p.corner_normals[t] {
                // Each corner's group is its cube face (two triangles).
                assert!((n - f).length() < 1e-12);
            }
        }
        let smooth = prepare(&procedural::cube(), NormalSource::Auto, 100f64.to_radians());
        assert_eq!(smooth.stats.crease_edges, 0);
    }

    #[test]
    fn split_file_normals_weld_into_creases() {
        let p = prepare(
            &procedural::cube_split_normals(),
            NormalSource::Auto,
            180f64.to_radians(),
        );
        assert!(p.stats.from_file);
        assert_eq!(p.mesh.positions.len(), 8);
        assert_eq!(p.stats.crease_edges, 12);
    }

    #[test]
    fn flipped_and_zero_file_normals_fall_back() {
        let mut m = procedural::icosahedron();
        let n = m.normals.as_mut().unwrap();
        n[0] = -n[0];
        n[1] = glam::Vec3::ZERO;
        let p = prepare(&m, NormalSource::Auto, 180f64.to_radians());
        assert_eq!(p.stats.flipped_normals, 5);
        assert_eq!(p.stats.zero_normals, 5);
        for cn in &p.corner_normals {
            for n in cn {
                assert!((n.length() - 1.0).abs() < 1e-12);
            }
        }
    }

    #[test]
    fn crease_normal_reproduces_a_circular_rim() {
        // Rim of a unit cylinder between the cap (+z) and the side (radial).
        let a = DVec3::X;
        let b = DVec3::new(0.6f64.cos(), 0.6f64.sin(), 0.0);
        let na = crease_normal(DVec3::Z, DVec3::X, b - a);
        let nb = crease_normal(DVec3::Z, b, a - b);
        assert!((na - DVec3::X).length() < 1e-12);
        assert!((nb - b).length() < 1e-12);
    }

    #[test]
    fn shallow_crease_with_noisy_normals_stays_nearly_straight() {
        // A straight crease along x of dihedral 10°, each side's normal off
        // by 0.01 rad along x: the chord lies within 0.01 rad of both
        // tangent planes, but nA × nB is about 0.06 rad off the chord.
        let tilt = |a: f64, e: f64| DVec3::new(e, a.sin(), a.cos()).normalize();
        let (na, nb) = (
            tilt(-5f64.to_radians(), 0.01),
            tilt(5f64.to_radians(), -0.01),
        );
        let d = na.cross(nb).normalize();
        assert!(
            d.dot(DVec3::X).abs() < 0.999,
            "the raw crease tangent is off the chord"
        );
        let n = crease_normal(na, nb, DVec3::X);
        assert!(n.dot(DVec3::X).abs() <= 0.01 + 1e-12, "{n:?}");
        assert!((n.length() - 1.0).abs() < 1e-12);
    }

    proptest::proptest! {
        #[test]
        fn crease_curve_is_no_steeper_than_either_side(
            a in proptest::array::uniform3(-1.0f64..1.0),
            b in proptest::array::uniform3(-1.0f64..1.0),
            c in proptest::array::uniform3(-1.0f64..1.0),
        ) {
            let (na, nb, ch) = (DVec3::from(a), DVec3::from(b), DVec3::from(c));
            proptest::prop_assume!(na.length() > 0.1 && nb.length() > 0.1 && ch.length() > 0.1);
            let (na, nb) = (na.normalize(), nb.normalize());
            proptest::prop_assume!((na + nb).length() > 0.1);
            let n = crease_normal(na, nb, ch);
            let cu = ch.normalize();
            let bound = na.dot(cu).abs().max(nb.dot(cu).abs());
            proptest::prop_assert!((n.length() - 1.0).abs() < 1e-9);
            proptest::prop_assert!(n.dot(cu).abs() <= bound + 1e-9, "{} > {}", n.dot(cu), bound);
        }
    }
}
