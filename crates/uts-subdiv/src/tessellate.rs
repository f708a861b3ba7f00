//! Conforming tessellation of one triangle from its three edge split counts.
//!
//! The triangle is laid flat in 2D (corner 0 at the origin, corner 1 on +x),
//! in units of the target edge length. Its boundary *ring* holds the corners
//! and the `n_k - 1` points of each side `k` at uniform parameters `i / n_k`
//! — exactly the points the shared edge gets from either side, so
//! neighbouring triangles meet without T-junctions. The inside gets the
//! points of an equilateral lattice of spacing `h` over the triangle shrunk
//! about its incentre by an inset of [`INSET`] `h` from every side (rows
//! parallel to its longest side), so interior triangles are close to
//! equilateral with sides close to the target: this is what keeps the
//! output near the ideal count (19). A constrained Delaunay triangulation
//! (spade) with the ring's segments as constraints connects them; faces
//! whose three vertices lie on one side (slivers from rounding) are
//! discarded. Then every interior edge is measured in 3D after the scheme
//! maps it; an edge longer than the target gets its 2D midpoint inserted,
//! up to [`MAX_FIXUP_ROUNDS`] rounds.
//!
//! A polygon with `B` boundary and `I` interior points triangulates into
//! exactly `B + 2 I - 2` triangles, which is how [`predicted_triangles`]
//! counts the output before anything is allocated. Degenerate (zero-area)
//! triangles, and any triangulation that does not give that count, are
//! zipped instead: a strip between the longest side and the other two,
//! without interior points.

use glam::{DVec2, DVec3};
use spade::{ConstrainedDelaunayTriangulation, Point2, Triangulation};

/// Distance of the lattice from the sides, in units of the lattice spacing.
pub const INSET: f64 = 0.75;
#[allow(missing_docs)]
pub static mut INSET_DBG: f64 = INSET;
#[allow(missing_docs)]
pub static mut SMOOTH_DBG: usize = 0;
/// Rounds of midpoint insertion for edges the curved map stretched.
pub const MAX_FIXUP_ROUNDS: usize = 8;

/// A triangle laid flat, in target-length units.
#[derive(Clone, Copy, Debug)]
pub struct Flat {
    /// Corners in 2D.
    pub q: [DVec2; 3],
}

impl Flat {
    /// Lays the 3D triangle `p` flat, scaled by `1 / unit_m`.
    pub fn new(p: &[DVec3; 3], unit_m: f64) -> Flat {
        let e0 = p[1] - p[0];
        let e2 = p[2] - p[0];
        let l0 = e0.length();
        let x = if l0 > 0.0 { e0 / l0 } else { DVec3::X };
        let px = e2.dot(x);
        let py = (e2 - x * px).length();
        Flat {
            q: [
                DVec2::ZERO,
                DVec2::new(l0 / unit_m, 0.0),
                DVec2::new(px / unit_m, py / unit_m),
            ],
        }
    }

    /// Twice the signed area.
    pub fn area2(&self) -> f64 {
        let [a, b, c] = self.q;
        (b - a).perp_dot(c - a)
    }

    /// Barycentric coordinates of a 2D point.
    pub fn bary(&self, p: DVec2) -> [f64; 3] {
        let [a, b, c] = self.q;
        let d = self.area2();
        let b1 = (p - a).perp_dot(c - a) / d;
        let b2 = (b - a).perp_dot(p - a) / d;
        [1.0 - b1 - b2, b1, b2]
    }
}

/// Calls `f` with every interior lattice point of `flat` for spacing `h`.
pub fn lattice(flat: &Flat, h: f64, mut f: impl FnMut(DVec2)) {
    let [a, b, c] = flat.q;
    let la = (c - b).length();
    let lb = (a - c).length();
    let lc = (b - a).length();
    let per = la + lb + lc;
    let area2 = flat.area2();
    if !(per > 0.0 && area2 > 0.0 && h > 0.0) {
        return;
    }
    let r = area2 / per;
    let inc = (a * la + b * lb + c * lc) / per;
    let d = unsafe { INSET_DBG } * h;
    if r <= d {
        if r > 0.5 * h {
            f(inc);
        }
        return;
    }
    let s = (r - d) / r;
    let q = flat.q.map(|p| inc + (p - inc) * s);
    // An equilateral lattice with rows parallel to the longest side of the
    // inset triangle, centred on it.
    let lens = [(q[1] - q[0]).length(), (q[2] - q[1]).length(), (q[0] - q[2]).length()];
    let k = (0..3).max_by(|&i, &j| lens[i].total_cmp(&lens[j])).unwrap_or(0);
    let (b0, b1, apex) = (q[k], q[(k + 1) % 3], q[(k + 2) % 3]);
    let base = lens[k];
    let u = (b1 - b0) / base;
    let v = DVec2::new(-u.y, u.x);
    let ax = (apex - b0).dot(u);
    let height = (apex - b0).dot(v);
    if !(height > 0.0) {
        return;
    }
    let dy = 0.866_025_403_784_438_6 * h;
    let rows = (height / dy).floor() as i64 + 1;
    let y0 = 0.5 * (height - (rows - 1) as f64 * dy);
    let x0 = 0.5 * (base - (base / h).floor() * h);
    let eps = 1e-9 * h;
    for j in 0..rows {
        let y = y0 + j as f64 * dy;
        let f_row = y / height;
        let xl = ax * f_row - eps;
        let xr = base + (ax - base) * f_row + eps;
        let shift = x0 + if j % 2 == 1 { 0.5 * h } else { 0.0 };
        let i0 = ((xl - shift) / h).ceil() as i64;
        let i1 = ((xr - shift) / h).floor() as i64;
        if i1 < i0 {
            if j == rows - 1 && xr - xl > -2.0 * eps {
                // Keep the apex row when it holds no lattice column.
                f(b0 + u * (0.5 * (xl + xr)) + v * y);
            }
            continue;
        }
        for i in i0..=i1 {
            f(b0 + u * (shift + i as f64 * h) + v * y);
        }
    }
}

/// Number of interior lattice points (see [`lattice`]).
pub fn lattice_count(flat: &Flat, h: f64) -> usize {
    let mut n = 0;
    lattice(flat, h, |_| n += 1);
    n
}

/// Exact output triangle count of one triangle before any midpoint fix-up:
/// `B + 2 I - 2` (zipped triangles have `I = 0`).
pub fn predicted_triangles(flat: &Flat, counts: [u32; 3], h: f64) -> u64 {
    let b: u64 = counts.iter().map(|&c| c as u64).sum();
    let i = if is_degenerate(flat) { 0 } else { lattice_count(flat, h) as u64 };
    b + 2 * i - 2
}

fn is_degenerate(flat: &Flat) -> bool {
    let [a, b, c] = flat.q;
    let longest = (b - a).length().max((c - b).length()).max((a - c).length());
    !(flat.area2() > 1e-9 * longest * longest)
}

/// Reusable output of [`tessellate`].
#[derive(Default, Debug)]
pub struct Tess {
    /// Barycentric coordinates of interior points, in order.
    pub interior: Vec<[f64; 3]>,
    /// 3D positions of interior points.
    pub interior_p: Vec<DVec3>,
    /// Triangles in local numbering: ring index `< B`, interior `B + i`.
    pub triangles: Vec<[u32; 3]>,
    /// Midpoints inserted by the fix-up.
    pub fixups: usize,
    /// The triangle was zipped (degenerate or triangulation fallback).
    pub zipped: bool,
}

/// Ring offsets: side `k` starts at ring index `start[k]` (its corner).
#[inline]
pub fn ring_starts(counts: [u32; 3]) -> [u32; 3] {
    [0, counts[0], counts[0] + counts[1]]
}

/// Tessellates one triangle.
///
/// `ring_p` holds the 3D positions of the `B` ring points; `eval` maps
/// barycentric coordinates of an interior point to 3D; `target_m` is the
/// longest allowed edge (metres). The result is in `out`.
pub fn tessellate(
    flat: &Flat,
    counts: [u32; 3],
    h: f64,
    ring_p: &[DVec3],
    eval: &dyn Fn([f64; 3]) -> DVec3,
    target_m: f64,
    out: &mut Tess,
) {
    out.interior.clear();
    out.interior_p.clear();
    out.triangles.clear();
    out.fixups = 0;
    out.zipped = false;
    let b = ring_p.len();
    debug_assert_eq!(b as u32, counts.iter().sum::<u32>());
    if b == 3 && !is_degenerate(flat) && lattice_count(flat, h) == 0 {
        out.triangles.push([0, 1, 2]);
        return;
    }
    if is_degenerate(flat) || !delaunay(flat, counts, h, ring_p, eval, target_m, out) {
        out.interior.clear();
        out.interior_p.clear();
        out.triangles.clear();
        out.zipped = true;
        zip(counts, ring_p, out);
    }
}

fn ring_point_2d(flat: &Flat, counts: [u32; 3], r: usize) -> DVec2 {
    let st = ring_starts(counts);
    let k = if r >= st[2] as usize {
        2
    } else if r >= st[1] as usize {
        1
    } else {
        0
    };
    let i = r - st[k] as usize;
    let (a, c) = (flat.q[k], flat.q[(k + 1) % 3]);
    a + (c - a) * (i as f64 / counts[k] as f64)
}

/// True when ring index `r` lies on side `k` (corners belong to two sides).
#[inline]
fn on_side(counts: [u32; 3], r: u32, k: usize) -> bool {
    let st = ring_starts(counts);
    let end = st[k] + counts[k];
    if k == 2 {
        r >= st[2] || r == 0
    } else {
        r >= st[k] && r <= end
    }
}

fn same_side(counts: [u32; 3], v: &[u32]) -> bool {
    (0..3).any(|k| v.iter().all(|&r| on_side(counts, r, k)))
}

fn delaunay(
    flat: &Flat,
    counts: [u32; 3],
    h: f64,
    ring_p: &[DVec3],
    eval: &dyn Fn([f64; 3]) -> DVec3,
    target_m: f64,
    out: &mut Tess,
) -> bool {
    let b = ring_p.len();
    let mut pts: Vec<Point2<f64>> = Vec::with_capacity(b + 16);
    for r in 0..b {
        let p = ring_point_2d(flat, counts, r);
        pts.push(Point2::new(p.x, p.y));
    }
    lattice(flat, h, |p| {
        pts.push(Point2::new(p.x, p.y));
        out.interior.push(flat.bary(p));
    });
    let n0 = pts.len();
    let cons: Vec<[usize; 2]> = (0..b).map(|r| [r, (r + 1) % b]).collect();
    let mut conflict = false;
    let Ok(mut cdt) = ConstrainedDelaunayTriangulation::<Point2<f64>>::try_bulk_load_cdt(
        pts, cons, |_| conflict = true,
    ) else {
        return false;
    };
    if conflict || cdt.num_vertices() != n0 {
        return false;
    }
    // Laplacian smoothing of the interior points evens out the layer
    // between the lattice and the ring.
    for _ in 0..unsafe { SMOOTH_DBG } {
        let mut moved: Vec<Point2<f64>> = Vec::with_capacity(n0);
        for v in cdt.vertices() {
            let i = v.fix().index();
            if i < b {
                moved.push(v.position());
                continue;
            }
            let (mut sx, mut sy, mut c) = (0.0, 0.0, 0.0);
            for e in v.out_edges() {
                let p = e.to().position();
                sx += p.x;
                sy += p.y;
                c += 1.0;
            }
            moved.push(if c > 0.0 { Point2::new(sx / c, sy / c) } else { v.position() });
        }
        let cons: Vec<[usize; 2]> = (0..b).map(|r| [r, (r + 1) % b]).collect();
        let Ok(c2) = ConstrainedDelaunayTriangulation::<Point2<f64>>::try_bulk_load_cdt(
            moved.clone(), cons, |_| conflict = true,
        ) else {
            return false;
        };
        if conflict || c2.num_vertices() != n0 {
            return false;
        }
        cdt = c2;
        for (i, p) in moved[b..].iter().enumerate() {
            out.interior[i] = flat.bary(DVec2::new(p.x, p.y));
        }
    }
    for bc in &out.interior {
        out.interior_p.push(eval(*bc));
    }
    let pos3 = |i: u32, out: &Tess| -> DVec3 {
        let i = i as usize;
        if i < b {
            ring_p[i]
        } else {
            out.interior_p[i - b]
        }
    };
    let mut long: Vec<(u32, u32)> = Vec::new();
    for round in 0..=MAX_FIXUP_ROUNDS {
        out.triangles.clear();
        for f in cdt.inner_faces() {
            let v = f.vertices().map(|h| h.fix().index() as u32);
            if v.iter().all(|&i| (i as usize) < b) && same_side(counts, &v) {
                continue;
            }
            out.triangles.push(v);
        }
        let interior = cdt.num_vertices() - b;
        if out.triangles.len() != b + 2 * interior - 2 {
            return false;
        }
        if round == MAX_FIXUP_ROUNDS {
            break;
        }
        long.clear();
        for t in &out.triangles {
            for k in 0..3 {
                let (i, j) = (t[k].min(t[(k + 1) % 3]), t[k].max(t[(k + 1) % 3]));
                if (j as usize) < b && same_side(counts, &[i, j]) {
                    continue;
                }
                if pos3(i, out).distance(pos3(j, out)) > target_m {
                    long.push((i, j));
                }
            }
        }
        if long.is_empty() {
            break;
        }
        long.sort_unstable();
        long.dedup();
        for &(i, j) in &long {
            let pi = cdt.vertex(spade::handles::FixedVertexHandle::from_index(i as usize)).position();
            let pj = cdt.vertex(spade::handles::FixedVertexHandle::from_index(j as usize)).position();
            let m = DVec2::new((pi.x + pj.x) * 0.5, (pi.y + pj.y) * 0.5);
            let before = cdt.num_vertices();
            if cdt.insert(Point2::new(m.x, m.y)).is_err() || cdt.num_vertices() == before {
                continue;
            }
            let bc = flat.bary(m);
            out.interior.push(bc);
            out.interior_p.push(eval(bc));
            out.fixups += 1;
        }
    }
    true
}

/// Strip triangulation of the ring without interior points: `B - 2`
/// triangles between the side with the most points and the rest.
fn zip(counts: [u32; 3], ring_p: &[DVec3], out: &mut Tess) {
    let b = ring_p.len() as u32;
    let st = ring_starts(counts);
    let k = (0..3).max_by_key(|&k| (counts[k], 3 - k)).unwrap_or(0);
    let m = counts[k];
    let a_at = |i: u32| (st[k] + i) % b;
    // The other chain, from corner k backwards around the ring.
    let kk = b - m;
    let c_at = |j: u32| (st[k] + b - j) % b;
    let (mut i, mut j) = (0u32, 0u32);
    let d = |x: u32, y: u32| ring_p[x as usize].distance_squared(ring_p[y as usize]);
    while i < m || j < kk {
        let adv_a = if i == m {
            false
        } else if j == kk {
            true
        } else {
            d(a_at(i + 1), c_at(j)) <= d(a_at(i), c_at(j + 1))
        };
        let t = if adv_a {
            let t = [a_at(i), a_at(i + 1), c_at(j)];
            i += 1;
            t
        } else {
            let t = [a_at(i), c_at(j + 1), c_at(j)];
            j += 1;
            t
        };
        if t[0] != t[1] && t[1] != t[2] && t[2] != t[0] {
            out.triangles.push(t);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ring(flat: &Flat, counts: [u32; 3]) -> Vec<DVec3> {
        let b: u32 = counts.iter().sum();
        (0..b as usize)
            .map(|r| {
                let p = ring_point_2d(flat, counts, r);
                DVec3::new(p.x, p.y, 0.0)
            })
            .collect()
    }

    fn check(flat: Flat, counts: [u32; 3], h: f64) -> Tess {
        let ring_p = ring(&flat, counts);
        let f2 = flat;
        let eval = move |bc: [f64; 3]| {
            let p = f2.q[0] * bc[0] + f2.q[1] * bc[1] + f2.q[2] * bc[2];
            DVec3::new(p.x, p.y, 0.0)
        };
        let mut t = Tess::default();
        tessellate(&flat, counts, h, &ring_p, &eval, 1.0, &mut t);
        let b = ring_p.len() as u32;
        let pred = predicted_triangles(&flat, counts, h);
        assert_eq!(t.triangles.len() as u64, pred + 2 * t.fixups as u64);
        // Every ring segment is used exactly once, every interior edge twice.
        let mut edges = std::collections::HashMap::new();
        for tri in &t.triangles {
            for k in 0..3 {
                let (i, j) = (tri[k], tri[(k + 1) % 3]);
                *edges.entry((i.min(j), i.max(j))).or_insert(0) += 1;
            }
        }
        for (&(i, j), &c) in &edges {
            let seg = j == i + 1 || (i == 0 && j == b - 1);
            if seg && i < b && j < b {
                assert_eq!(c, 1, "ring segment {i}-{j}");
            } else {
                assert_eq!(c, 2, "interior edge {i}-{j}");
            }
        }
        t
    }

    #[test]
    fn equilateral_triangle_is_near_ideal() {
        let s = 10.0;
        let flat = Flat {
            q: [DVec2::ZERO, DVec2::new(s, 0.0), DVec2::new(s / 2.0, s * 0.75f64.sqrt())],
        };
        let t = check(flat, [10, 10, 10], 0.97);
        // Ideal: area / (sqrt(3)/4) = 100 triangles of unit side.
        assert!(t.triangles.len() <= 150, "{}", t.triangles.len());
    }

    #[test]
    fn needles_and_uneven_counts_conform() {
        let flat = Flat {
            q: [DVec2::ZERO, DVec2::new(20.0, 0.0), DVec2::new(3.0, 0.2)],
        };
        check(flat, [20, 17, 4], 0.97);
        let flat = Flat {
            q: [DVec2::ZERO, DVec2::new(7.0, 0.0), DVec2::new(2.0, 5.0)],
        };
        check(flat, [7, 6, 3], 0.97);
        check(flat, [1, 2, 1], 0.97);
        let degenerate = Flat {
            q: [DVec2::ZERO, DVec2::new(4.0, 0.0), DVec2::new(2.0, 0.0)],
        };
        let t = check(degenerate, [4, 2, 2], 0.97);
        assert!(t.zipped);
    }
}
#[cfg(test)]
mod debug_tests {
    use super::*;
    #[test]
    fn dbg_scan() {
        let mut rng = 12345u64;
        let mut rnd = || { rng ^= rng << 13; rng ^= rng >> 7; rng ^= rng << 17; (rng % 1_000_000) as f64 / 1e6 };
        let mut tris = Vec::new();
        for _ in 0..300 {
            let s = 2.0 + 12.0 * rnd();
            let a = DVec2::new(0.0, 0.0);
            let b = DVec2::new(s, 0.0);
            let c = DVec2::new(s * (0.2 + 0.6 * rnd()), s * (0.3 + 0.7 * rnd()));
            tris.push(Flat { q: [a, b, c] });
        }
        for hf in [0.97, 0.93, 0.9, 0.85] {
            for (inset, sm) in [(0.5, 0), (0.6, 0), (0.5, 2), (0.6, 2), (0.7, 2), (0.6, 4), (0.8, 4)] {
                unsafe { INSET_DBG = inset; SMOOTH_DBG = sm; }
                let (mut tot, mut ideal, mut fx) = (0usize, 0.0, 0usize);
                for flat in &tris {
                    let counts = [0, 1, 2].map(|k| ((flat.q[(k + 1) % 3] - flat.q[k]).length().ceil() as u32).max(1));
                    let b: u32 = counts.iter().sum();
                    let ring_p: Vec<DVec3> = (0..b as usize).map(|r| { let p = ring_point_2d(flat, counts, r); DVec3::new(p.x, p.y, 0.0)}).collect();
                    let f2 = *flat;
                    let eval = move |bc: [f64; 3]| {
                        let p = f2.q[0] * bc[0] + f2.q[1] * bc[1] + f2.q[2] * bc[2];
                        DVec3::new(p.x, p.y, 0.0)
                    };
                    let mut t = Tess::default();
                    tessellate(flat, counts, hf, &ring_p, &eval, 1.0, &mut t);
                    tot += t.triangles.len();
                    fx += t.fixups;
                    ideal += flat.area2() * 0.5 / (3f64.sqrt() / 4.0);
                }
                eprintln!("h {hf} inset {inset} smooth {sm}: ratio {:.3} fixups/tri {:.2}", tot as f64 / ideal, fx as f64 / tris.len() as f64);
            }
        }
        panic!();
    }
}
