//! Conforming tessellation of one triangle from its three edge split counts.
//!
//! The triangle is laid flat in 2D (corner 0 at the origin, corner 1 on +x),
//! in units of the target edge length. Its boundary *ring* holds the corners
//! and the `n_k - 1` points of each side `k` at uniform parameters `i / n_k`
//! — exactly the points the shared edge gets from either side, so
//! neighbouring triangles meet without T-junctions. Interior points
//! ([`interior_points`]) are a boundary layer (one point per ring segment at
//! the apex of the equilateral triangle standing on it) and, inside it, an
//! equilateral lattice of spacing `h` (rows parallel to the longest side),
//! so interior triangles are close to equilateral with sides close to the
//! target: this is what keeps the output near the ideal count (19). A
//! constrained Delaunay triangulation (spade) with the ring's segments as
//! constraints connects them; faces whose three vertices lie on one side
//! (slivers from rounding) are discarded. Then every interior edge is
//! measured in 3D after the scheme maps it; faces with an edge longer than
//! the target get their circumcentre inserted (Chew/Ruppert refinement) for
//! [`CIRCUMCENTRE_ROUNDS`] rounds, then plain edge midpoints, which halve
//! every long edge and so terminate, up to [`MAX_FIXUP_ROUNDS`] rounds.
//!
//! A polygon with `B` boundary and `I` interior points triangulates into
//! exactly `B + 2 I - 2` triangles, which is how [`predicted_triangles`]
//! counts the output before anything is allocated (each refinement point
//! adds two more). Degenerate (zero-area) triangles, and any triangulation
//! that does not give that count, are zipped instead: a strip between the
//! longest side and the other two, without interior points.

use glam::{DVec2, DVec3};
use spade::handles::{FixedFaceHandle, InnerTag};
use spade::{ConstrainedDelaunayTriangulation, Point2, Triangulation};

use crate::point_grid::PointGrid;

/// Gap between the boundary layer and the lattice, in lattice spacings.
pub const INSET: f64 = 0.7;
/// A layer point is kept when it is at least this share of its own offset
/// away from the other two sides.
pub const LAYER_GAP: f64 = 0.6;
/// Least distance between interior points of different origins, in lattice
/// spacings.
pub const MIN_SEPARATION: f64 = 0.6;
/// Least distance between two refinement points of one round, in lattice
/// spacings.
pub const REFINE_SEPARATION: f64 = 0.7;
/// Rounds of midpoint insertion for edges the curved map stretched.
pub const MAX_FIXUP_ROUNDS: usize = 400;
/// Rounds that insert circumcentres before plain edge midpoints take over
/// (it must stay below [`MAX_FIXUP_ROUNDS`], or the terminating midpoint
/// phase never runs).
pub const CIRCUMCENTRE_ROUNDS: usize = 150;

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

/// Calls `f` with the points of an equilateral lattice of spacing `h` over
/// `flat` shrunk about its incentre by `d` from every side.
fn lattice_inset(flat: &Flat, h: f64, d: f64, mut f: impl FnMut(DVec2)) {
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
    if r <= d {
        return;
    }
    let s = (r - d) / r;
    let q = flat.q.map(|p| inc + (p - inc) * s);
    // An equilateral lattice with rows parallel to the longest side of the
    // inset triangle, centred on it.
    let lens = [
        (q[1] - q[0]).length(),
        (q[2] - q[1]).length(),
        (q[0] - q[2]).length(),
    ];
    let k = (0..3)
        .max_by(|&i, &j| lens[i].total_cmp(&lens[j]))
        .unwrap_or(0);
    let (b0, b1, apex) = (q[k], q[(k + 1) % 3], q[(k + 2) % 3]);
    let base = lens[k];
    let u = (b1 - b0) / base;
    let v = DVec2::new(-u.y, u.x);
    let ax = (apex - b0).dot(u);
    let height = (apex - b0).dot(v);
    if height.is_nan() || height <= 0.0 {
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

/// Calls `f` with every interior point of `flat` for edge counts `counts`
/// and spacing `h`: first the boundary layer (one point per ring segment,
/// at the apex of the equilateral triangle standing on it, dropped near the
/// other sides and where two sides' layers meet), then the lattice inside
/// it (dropped near layer points).
pub fn interior_points(flat: &Flat, counts: [u32; 3], h: f64, mut f: impl FnMut(DVec2)) {
    if is_degenerate(flat) || h.is_nan() || h <= 0.0 {
        return;
    }
    const APEX: f64 = 0.866_025_403_784_438_6;
    let q = flat.q;
    let mut dir = [DVec2::ZERO; 3];
    let mut nu = [DVec2::ZERO; 3];
    let mut sp = [0.0; 3];
    for k in 0..3 {
        let e = q[(k + 1) % 3] - q[k];
        let l = e.length();
        dir[k] = e / l;
        nu[k] = DVec2::new(-dir[k].y, dir[k].x);
        sp[k] = l / counts[k].max(1) as f64;
    }
    let dist = |p: DVec2, k: usize| (p - q[k]).dot(nu[k]);
    let layer_gap = LAYER_GAP;
    let min_sep = MIN_SEPARATION * h;
    // Layer points, per side, None where dropped.
    let mut layer: [Vec<Option<DVec2>>; 3] = Default::default();
    let mut near_corner: Vec<DVec2> = Vec::new();
    for k in 0..3 {
        let off = APEX * sp[k].min(h);
        for i in 0..counts[k] {
            let p = q[k] + dir[k] * (sp[k] * (i as f64 + 0.5)) + nu[k] * off;
            let others = (0..3)
                .filter(|&j| j != k)
                .map(|j| dist(p, j))
                .fold(f64::INFINITY, f64::min);
            let mut keep = others >= layer_gap * off;
            if keep && others < 2.0 * h {
                if near_corner.iter().any(|c| c.distance(p) < min_sep) {
                    keep = false;
                } else {
                    near_corner.push(p);
                }
            }
            layer[k].push(if keep { Some(p) } else { None });
        }
    }
    for l in &layer {
        for p in l.iter().flatten() {
            f(*p);
        }
    }
    let off_max = (0..3).map(|k| APEX * sp[k].min(h)).fold(0.0, f64::max);
    let d = off_max + INSET * h;
    lattice_inset(flat, h, d, |p| {
        for k in 0..3 {
            if dist(p, k) < d + h {
                let t = (p - q[k]).dot(dir[k]) / sp[k] - 0.5;
                let i0 = t.floor().max(0.0) as usize;
                for i in [i0, i0 + 1] {
                    if let Some(Some(lp)) = layer[k].get(i) {
                        if lp.distance(p) < min_sep {
                            return;
                        }
                    }
                }
            }
        }
        for c in &near_corner {
            if c.distance(p) < min_sep {
                return;
            }
        }
        f(p);
    });
}

/// Number of interior lattice points (see `lattice_inset`).
pub fn lattice_count(flat: &Flat, counts: [u32; 3], h: f64) -> usize {
    let mut n = 0;
    interior_points(flat, counts, h, |_| n += 1);
    n
}

/// Exact output triangle count of one triangle before any midpoint fix-up:
/// `B + 2 I - 2` (zipped triangles have `I = 0`).
pub fn predicted_triangles(flat: &Flat, counts: [u32; 3], h: f64) -> u64 {
    let b: u64 = counts.iter().map(|&c| c as u64).sum();
    let i = if is_degenerate(flat) {
        0
    } else {
        lattice_count(flat, counts, h) as u64
    };
    let lattice = b + 2 * i - 2;
    match uniform_level(counts) {
        Some(n) if !is_degenerate(flat) => n as u64 * n as u64,
        _ => lattice,
    }
}

/// The level `n` of the uniform grid when all three counts are `n >= 2`.
fn uniform_level(counts: [u32; 3]) -> Option<u32> {
    (counts[0] == counts[1] && counts[1] == counts[2] && counts[0] >= 2).then_some(counts[0])
}

/// The uniform barycentric grid of level `n` (`n^2` congruent triangles),
/// when all three counts are `n`: optimal for near-equilateral triangles.
/// Returns false (leaving `out` to be refilled) when a mapped edge is
/// longer than the target.
fn uniform_grid(
    n: u32,
    ring_p: &[DVec3],
    eval: &dyn Fn([f64; 3]) -> DVec3,
    target_m: f64,
    out: &mut Tess,
) -> bool {
    let b = 3 * n;
    let id = |i: u32, j: u32| -> u32 {
        if j == 0 {
            i
        } else if i + j == n {
            n + j
        } else if i == 0 {
            2 * n + (n - j)
        } else {
            // Interior rows j = 1..n-2 hold i = 1..n-j-1.
            let before: u32 = (1..j).map(|r| n - r - 1).sum();
            b + before + (i - 1)
        }
    };
    for j in 1..n {
        for i in 1..(n - j) {
            let bc = [
                (n - i - j) as f64 / n as f64,
                i as f64 / n as f64,
                j as f64 / n as f64,
            ];
            out.interior.push(bc);
            out.interior_p.push(eval(bc));
        }
    }
    let pos = |k: u32, out: &Tess| {
        if k < b {
            ring_p[k as usize]
        } else {
            out.interior_p[(k - b) as usize]
        }
    };
    for j in 0..n {
        for i in 0..(n - j) {
            out.triangles.push([id(i, j), id(i + 1, j), id(i, j + 1)]);
            if i + j + 1 < n {
                out.triangles
                    .push([id(i + 1, j), id(i + 1, j + 1), id(i, j + 1)]);
            }
        }
    }
    out.triangles
        .iter()
        .all(|t| (0..3).all(|k| pos(t[k], out).distance(pos(t[(k + 1) % 3], out)) <= target_m))
}

fn is_degenerate(flat: &Flat) -> bool {
    let [a, b, c] = flat.q;
    let longest = (b - a).length().max((c - b).length()).max((a - c).length());
    let a = flat.area2();
    a.is_nan() || a <= 1e-9 * longest * longest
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
    if b == 3 && !is_degenerate(flat) && lattice_count(flat, counts, h) == 0 {
        out.triangles.push([0, 1, 2]);
        return;
    }
    if let Some(n) = uniform_level(counts) {
        if !is_degenerate(flat) {
            if uniform_grid(n, ring_p, eval, target_m, out) {
                return;
            }
            out.interior.clear();
            out.interior_p.clear();
            out.triangles.clear();
        }
    }
    if is_degenerate(flat) || !delaunay(flat, counts, h, ring_p, eval, target_m, out) {
        out.interior.clear();
        out.interior_p.clear();
        out.triangles.clear();
        out.zipped = true;
        out.fixups = 0;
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
    interior_points(flat, counts, h, |p| {
        pts.push(Point2::new(p.x, p.y));
        out.interior.push(flat.bary(p));
    });
    let n0 = pts.len();
    let cons: Vec<[usize; 2]> = (0..b).map(|r| [r, (r + 1) % b]).collect();
    let mut conflict = false;
    let Ok(mut cdt) =
        ConstrainedDelaunayTriangulation::<Point2<f64>>::try_bulk_load_cdt(pts, cons, |_| {
            conflict = true
        })
    else {
        return false;
    };
    if conflict || cdt.num_vertices() != n0 {
        return false;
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
    // Each round examines only the faces that can hold a long edge: those
    // long in the previous round that still exist, and those around the
    // points inserted since (every face an insertion creates has a new point
    // as a corner, and an edge's length depends on its two corners only).
    // `long` holds the previous round's long faces and `ss` the ring
    // slivers the output drops (with their sorted corners: insertions only
    // ever remove those); `seen` stamps the faces listed this round.
    type Face = (FixedFaceHandle<InnerTag>, [u32; 3]);
    let mut long: Vec<Face> = Vec::new();
    let mut ss: Vec<Face> = Vec::new();
    let mut seen: Vec<usize> = Vec::new();
    let mut examine: Vec<Face> = Vec::new();
    let mut new_from = cdt.num_vertices();
    let sorted = |mut v: [u32; 3]| {
        v.sort_unstable();
        v
    };
    let alive = |cdt: &ConstrainedDelaunayTriangulation<Point2<f64>>, f: &Face| {
        sorted(cdt.face(f.0).vertices().map(|h| h.fix().index() as u32)) == f.1
    };
    let mut placed = PointGrid::default();
    for round in 0..=MAX_FIXUP_ROUNDS {
        examine.clear();
        if round == 0 {
            for f in cdt.inner_faces() {
                let v = f.vertices().map(|h| h.fix().index() as u32);
                if v.iter().all(|&i| (i as usize) < b) && same_side(counts, &v) {
                    ss.push((f.fix(), sorted(v)));
                    continue;
                }
                examine.push((f.fix(), v));
            }
        } else {
            for f in &long {
                if alive(&cdt, f) {
                    let v = cdt.face(f.0).vertices().map(|h| h.fix().index() as u32);
                    examine.push((f.0, v));
                }
            }
            seen.resize(cdt.num_all_faces(), usize::MAX);
            for vi in new_from..cdt.num_vertices() {
                let vh = cdt.vertex(spade::handles::FixedVertexHandle::from_index(vi));
                for e in vh.out_edges() {
                    if let Some(f) = e.face().as_inner() {
                        let fi = f.fix().index();
                        if seen[fi] != round {
                            seen[fi] = round;
                            let v = f.vertices().map(|h| h.fix().index() as u32);
                            examine.push((f.fix(), v));
                        }
                    }
                }
            }
            ss.retain(|f| alive(&cdt, f));
        }
        new_from = cdt.num_vertices();
        let interior = cdt.num_vertices() - b;
        if cdt.num_inner_faces() - ss.len() != b + 2 * interior - 2 {
            return false;
        }
        if round == MAX_FIXUP_ROUNDS {
            break;
        }
        // Refinement: each face with an edge over the target gets its
        // circumcentre inserted (Chew / Ruppert style: the new point is as
        // far as possible from the face's corners), or the midpoint of that
        // edge when the circumcentre falls outside the triangle; faces with
        // the longest edges first, skipping candidates crowding this
        // round's earlier insertions. Candidates are sorted, so the order in
        // which faces are examined does not matter (equal keys are equal
        // candidates).
        let mut cands: Vec<(f64, DVec2)> = Vec::new();
        long.clear();
        for &(fh, t) in &examine {
            let mut worst = (0.0f64, 0usize);
            for k in 0..3 {
                let (i, j) = (t[k].min(t[(k + 1) % 3]), t[k].max(t[(k + 1) % 3]));
                if (j as usize) < b && same_side(counts, &[i, j]) {
                    continue;
                }
                let l = pos3(i, out).distance(pos3(j, out));
                if l > worst.0 {
                    worst = (l, k);
                }
            }
            if worst.0 <= target_m {
                continue;
            }
            long.push((fh, sorted(t)));
            let p2 = t.map(|i| {
                let p = cdt
                    .vertex(spade::handles::FixedVertexHandle::from_index(i as usize))
                    .position();
                DVec2::new(p.x, p.y)
            });
            if round >= CIRCUMCENTRE_ROUNDS {
                // Plain midpoints of every long edge: halves them, so this
                // terminates.
                for k in 0..3 {
                    let (i, j) = (t[k], t[(k + 1) % 3]);
                    if (i.max(j) as usize) < b && same_side(counts, &[i, j]) {
                        continue;
                    }
                    if pos3(i, out).distance(pos3(j, out)) > target_m {
                        cands.push((0.0, (p2[k] + p2[(k + 1) % 3]) * 0.5));
                    }
                }
                continue;
            }
            let cc = circumcentre(p2);
            let inside = cc.map(|c| flat.bary(c).iter().all(|&x| x > 1e-3));
            let cand = match (cc, inside) {
                (Some(c), Some(true)) => c,
                _ => (p2[worst.1] + p2[(worst.1 + 1) % 3]) * 0.5,
            };
            cands.push((worst.0, cand));
        }
        if cands.is_empty() {
            break;
        }
        cands.sort_by(|x, y| {
            y.0.total_cmp(&x.0)
                .then(x.1.x.total_cmp(&y.1.x))
                .then(x.1.y.total_cmp(&y.1.y))
        });
        let sep = if round >= CIRCUMCENTRE_ROUNDS {
            0.0
        } else {
            REFINE_SEPARATION * h
        };
        // A grid hash answers the linear scan's "any placed point closer
        // than sep" exactly, without its quadratic cost.
        placed.reset(sep);
        for &(_, m) in &cands {
            if sep > 0.0 && placed.any_closer(m) {
                continue;
            }
            let before = cdt.num_vertices();
            let r = cdt.insert(Point2::new(m.x, m.y));
            if r.is_err() || cdt.num_vertices() == before {
                continue;
            }
            if sep > 0.0 {
                placed.insert(m);
            }
            let bc = flat.bary(m);
            out.interior.push(bc);
            out.interior_p.push(eval(bc));
            out.fixups += 1;
        }
    }
    out.triangles.clear();
    for f in cdt.inner_faces() {
        let v = f.vertices().map(|h| h.fix().index() as u32);
        if v.iter().all(|&i| (i as usize) < b) && same_side(counts, &v) {
            continue;
        }
        out.triangles.push(v);
    }
    true
}

fn circumcentre(p: [DVec2; 3]) -> Option<DVec2> {
    let (b, c) = (p[1] - p[0], p[2] - p[0]);
    let d = 2.0 * b.perp_dot(c);
    if d.abs() < 1e-300 {
        return None;
    }
    let (bb, cc) = (b.length_squared(), c.length_squared());
    let x = (c.y * bb - b.y * cc) / d;
    let y = (b.x * cc - c.x * bb) / d;
    Some(p[0] + DVec2::new(x, y))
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
        let s = 9.99;
        let flat = Flat {
            q: [
                DVec2::ZERO,
                DVec2::new(s, 0.0),
                DVec2::new(s / 2.0, s * 0.75f64.sqrt()),
            ],
        };
        let t = check(flat, [10, 10, 10], 0.99);
        // The ideal count (19) is 99.8 here; the lattice anchored on the
        // base ring reproduces the uniform grid of 100 triangles.
        assert_eq!(t.triangles.len(), 100);
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig::with_cases(48))]
        /// Any triangle shape and its ceiling counts: conforming ring,
        /// manifold interior, exact count, every edge within the target.
        #[test]
        fn random_triangles_conform(
            l in 0.5f64..14.0,
            cx in 0.05f64..0.95,
            cy in 0.02f64..1.2,
        ) {
            let flat = Flat { q: [DVec2::ZERO, DVec2::new(l, 0.0), DVec2::new(l * cx, l * cy)] };
            let counts = [0, 1, 2].map(|k| ((flat.q[(k + 1) % 3] - flat.q[k]).length().ceil() as u32).max(1));
            let t = check(flat, counts, 0.93);
            let ring = ring(&flat, counts);
            let pos = |i: u32| if (i as usize) < ring.len() { ring[i as usize] } else { t.interior_p[i as usize - ring.len()] };
            for tri in &t.triangles {
                for k in 0..3 {
                    let d = pos(tri[k]).distance(pos(tri[(k + 1) % 3]));
                    proptest::prop_assert!(d <= 1.0 + 1e-12 || t.zipped, "edge {d}");
                }
            }
        }
    }

    #[test]
    fn big_triangles_need_few_refinement_points() {
        let s = 59.5;
        let flat = Flat {
            q: [
                DVec2::ZERO,
                DVec2::new(s, 0.0),
                DVec2::new(s * 0.4, s * 0.8),
            ],
        };
        let counts = [0, 1, 2].map(|k| (flat.q[(k + 1) % 3] - flat.q[k]).length().ceil() as u32);
        let t = check(flat, counts, 0.93);
        let ideal = flat.area2() * 0.5 / (3f64.sqrt() / 4.0);
        eprintln!(
            "tris {} ideal {ideal} fixups {}",
            t.triangles.len(),
            t.fixups
        );
        assert!(
            (t.triangles.len() as f64) < 1.5 * ideal,
            "{} vs {ideal}",
            t.triangles.len()
        );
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
        let small = Flat {
            q: [DVec2::ZERO, DVec2::new(0.9, 0.0), DVec2::new(0.3, 1.5)],
        };
        check(small, [1, 2, 2], 0.97);
        let degenerate = Flat {
            q: [DVec2::ZERO, DVec2::new(4.0, 0.0), DVec2::new(2.0, 0.0)],
        };
        let t = check(degenerate, [4, 2, 2], 0.97);
        assert!(t.zipped);
    }
}
