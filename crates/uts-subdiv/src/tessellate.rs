//! Conforming tessellation of one triangle from its three edge split counts.
//!
//! The triangle is laid flat in 2D (corner 0 at the origin, corner 1 on +x),
//! in units of the target edge length. Its boundary *ring* holds the corners
//! and the `n_k - 1` points of each side `k` at uniform parameters `i / n_k`
//! — exactly the points the shared edge gets from either side, so
//! neighbouring triangles meet without T-junctions.
//!
//! Three ring points give the input triangle itself; three equal counts
//! `n` give the uniform barycentric grid (`n^2` triangles) when all its
//! mapped edges pass. Otherwise interior points ([`interior_points`]) are a
//! boundary layer (one point per ring segment at the apex of the
//! equilateral triangle standing on it) and, inside it, an equilateral
//! lattice of spacing `h` (rows parallel to the longest side). A
//! constrained Delaunay triangulation (spade) with the ring's segments as
//! constraints connects them; faces whose three vertices lie on one side
//! (slivers from rounding) are discarded. Then every edge is measured in 3D
//! after the scheme maps it, and the refinement inserts, one at a time, the
//! midpoint of the longest edge over the target (ties by vertex indices),
//! re-examining only the edges of the new point (every edge an insertion
//! creates ends there). Halving terminates; a generous cap on insertions
//! guards against pathological input.
//!
//! A polygon with `B` boundary and `I` interior points triangulates into
//! exactly `B + 2 I - 2` triangles; the refinement checks that identity at
//! the end. Degenerate (zero-area) triangles, and any triangulation that
//! fails, are zipped instead: a strip between the longest side and the
//! other two, without interior points.

use glam::{DVec2, DVec3};
use spade::{ConstrainedDelaunayTriangulation, Point2, Triangulation};

use crate::band::Band;

/// Gap between the boundary layer and the lattice, in lattice spacings.
pub const INSET: f64 = 0.7;
/// A layer point is kept when it is at least this share of its own offset
/// away from the other two sides.
pub const LAYER_GAP: f64 = 0.6;
/// Least distance between interior points of different origins, in lattice
/// spacings.
pub const MIN_SEPARATION: f64 = 0.6;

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
    /// Interpolated input normals of interior points (charts only; the
    /// single-triangle path keeps barycentrics in `interior`).
    pub interior_n: Vec<DVec3>,
    /// Triangles in local numbering: ring index `< B`, interior `B + i`.
    pub triangles: Vec<[u32; 3]>,
    /// Midpoints inserted by the fix-up.
    pub fixups: usize,
    /// The triangle was zipped (degenerate or triangulation fallback).
    pub zipped: bool,
}

impl Tess {
    pub(crate) fn reset(&mut self) {
        self.interior.clear();
        self.interior_p.clear();
        self.interior_n.clear();
        self.triangles.clear();
        self.fixups = 0;
        self.zipped = false;
    }
}

/// Ring offsets: side `k` starts at ring index `start[k]` (its corner).
#[inline]
pub fn ring_starts(counts: [u32; 3]) -> [u32; 3] {
    [0, counts[0], counts[0] + counts[1]]
}

/// Which pattern tessellated a triangle (reported in statistics).
pub type Choice = u8;
/// One triangle, the input's own (three ring points).
pub const CHOICE_SINGLE: Choice = 0;
/// The uniform barycentric grid (three equal counts).
pub const CHOICE_UNIFORM: Choice = 1;
/// The boundary layer, lattice and Delaunay refinement.
pub const CHOICE_DELAUNAY: Choice = 2;
/// The strip zip without interior points (degenerate triangles, or when
/// everything else failed).
pub const CHOICE_ZIP: Choice = 100;

/// Tessellates one triangle.
///
/// `ring_p` holds the 3D positions of the `B` ring points; `eval` maps
/// barycentric coordinates of an interior point to 3D; `target_m` is the
/// longest allowed edge (metres). Three equal counts try the uniform grid
/// first; otherwise (or when a mapped grid edge is too long) the boundary
/// layer and lattice are triangulated (constrained Delaunay) and refined
/// until every mapped edge is at most `target_m`; a degenerate triangle, or
/// one whose triangulation fails, is zipped. The result is left in `out`.
/// Returns the pattern used.
#[allow(clippy::too_many_arguments)]
pub fn tessellate(
    flat: &Flat,
    counts: [u32; 3],
    h: f64,
    ring_p: &[DVec3],
    eval: &dyn Fn([f64; 3]) -> DVec3,
    target_m: f64,
    out: &mut Tess,
) -> Choice {
    out.reset();
    let b = ring_p.len();
    debug_assert_eq!(b as u32, counts.iter().sum::<u32>());
    let degenerate = is_degenerate(flat);
    if b == 3 && !degenerate {
        out.triangles.push([0, 1, 2]);
        return CHOICE_SINGLE;
    }
    if !degenerate {
        if let Some(n) = uniform_level(counts) {
            if uniform_grid(n, ring_p, eval, target_m, out) {
                return CHOICE_UNIFORM;
            }
            out.reset();
        }
        if delaunay(flat, counts, h, ring_p, eval, target_m, out) {
            return CHOICE_DELAUNAY;
        }
    }
    out.reset();
    out.zipped = true;
    zip(counts, ring_p, out);
    CHOICE_ZIP
}

pub(crate) fn ring_point_2d(flat: &Flat, counts: [u32; 3], r: usize) -> DVec2 {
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

#[allow(clippy::too_many_arguments)]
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
    // The band's insertions cost more per point than spade's bulk load,
    // which wins where the lattice is large beside the ring.
    if n0 > b && n0 - b <= BAND_MAX_INTERIOR_PER_RING * b {
        for bc in &out.interior {
            out.interior_p.push(eval(*bc));
        }
        if delaunay_band(flat, b, &pts, ring_p, eval, target_m, out) {
            return true;
        }
        out.interior.truncate(n0 - b);
        out.interior_p.clear();
        out.triangles.clear();
        out.fixups = 0;
    }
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
    refine_sequential(flat, counts, b, ring_p, eval, target_m, &mut cdt, out)
}

/// Most interior points per ring point for which [`delaunay`] uses
/// [`Band`] (measured: box-khronos, whose large triangles hold many times
/// their ring points, is slower through the band).
const BAND_MAX_INTERIOR_PER_RING: usize = 2;

/// [`delaunay`] by [`Band`] (the triangle is convex): the star of the ring
/// from the first interior point, Lawson flips, the other interior points
/// inserted, then [`Band::refine`]. The same constrained Delaunay
/// triangulation up to co-circular ties. `pts`: the ring's and the
/// interior points' 2D positions; `out` holds the interior points'
/// barycentrics and 3D positions. False (and spade's CDT runs) when a
/// step fails.
fn delaunay_band(
    flat: &Flat,
    b: usize,
    pts: &[Point2<f64>],
    ring_p: &[DVec3],
    eval: &dyn Fn([f64; 3]) -> DVec3,
    target_m: f64,
    out: &mut Tess,
) -> bool {
    let p: Vec<DVec2> = pts.iter().map(|q| DVec2::new(q.x, q.y)).collect();
    let n0 = p.len();
    let outer: Vec<u32> = (0..b as u32).collect();
    let Some(mut band) = Band::star(p, &outer, b as u32) else {
        return false;
    };
    for v in b as u32 + 1..n0 as u32 {
        if !band.insert(v, v - 1) {
            return false;
        }
    }
    let cap = 8 * n0 + 64;
    let mut add = |m: DVec2, out: &mut Tess| {
        let bc = flat.bary(m);
        out.interior.push(bc);
        out.interior_p.push(eval(bc));
    };
    if !band.refine(b, ring_p, target_m, cap, out, &mut add) {
        return false;
    }
    let interior = band.p.len() - b;
    if band.tri.len() != b + 2 * interior - 2 {
        return false;
    }
    out.triangles.extend_from_slice(&band.tri);
    true
}

/// Greedy refinement: the longest edge over the target (by its mapped 3D
/// chord; ties by vertex indices) gets its midpoint inserted, one at a time,
/// and only the edges of the new point are examined next (every edge an
/// insertion creates ends at the new point).
#[allow(clippy::too_many_arguments)]
fn refine_sequential(
    flat: &Flat,
    counts: [u32; 3],
    b: usize,
    ring_p: &[DVec3],
    eval: &dyn Fn([f64; 3]) -> DVec3,
    target_m: f64,
    cdt: &mut ConstrainedDelaunayTriangulation<Point2<f64>>,
    out: &mut Tess,
) -> bool {
    let skip = |i: u32, j: u32| (i.max(j) as usize) < b && same_side(counts, &[i, j]);
    let mut add = |m: DVec2, out: &mut Tess| {
        let bc = flat.bary(m);
        out.interior.push(bc);
        out.interior_p.push(eval(bc));
    };
    let keep = |v: [u32; 3]| !(v.iter().all(|&i| (i as usize) < b) && same_side(counts, &v));
    refine(
        b,
        ring_p,
        target_m,
        cdt,
        &skip,
        &mut add,
        &keep,
        (0, 0),
        0,
        out,
    )
}

/// An edge `(i, j)` of chord length `.0` in a refinement's queue: the
/// longest first, ties by the smaller vertex ids (a deterministic order).
#[derive(PartialEq)]
pub(crate) struct Long(pub(crate) f64, pub(crate) u32, pub(crate) u32);
impl Eq for Long {}
impl PartialOrd for Long {
    fn partial_cmp(&self, o: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(o))
    }
}
impl Ord for Long {
    fn cmp(&self, o: &Self) -> std::cmp::Ordering {
        self.0
            .total_cmp(&o.0)
            .then(o.1.cmp(&self.1))
            .then(o.2.cmp(&self.2))
    }
}

/// The refinement of [`refine_sequential`] for any ring of `b` points
/// (indices `< b`, 3D positions `ring_p`) and the interior points already
/// in `out.interior_p` (CDT vertex `b + i`). `skip(i, j)` (with `i < j`)
/// exempts an edge (a ring segment, or an edge outside the domain); `add`
/// appends a new point's data to `out` from its 2D position; `keep` says
/// which faces are output. `extra` = (points, triangles) the caller adds
/// outside the CDT (a chart's lattice core), counted in the identity.
/// The CDT's first `first` vertices are helpers outside everything (no
/// part of the output; the ring is CDT vertex `first..first + b`).
/// Returns false when a cap or the count identity `B + 2 I - 2` fails.
#[allow(clippy::too_many_arguments)]
pub(crate) fn refine(
    b: usize,
    ring_p: &[DVec3],
    target_m: f64,
    cdt: &mut ConstrainedDelaunayTriangulation<Point2<f64>>,
    skip: &dyn Fn(u32, u32) -> bool,
    add: &mut dyn FnMut(DVec2, &mut Tess),
    keep: &dyn Fn([u32; 3]) -> bool,
    extra: (usize, usize),
    first: u32,
    out: &mut Tess,
) -> bool {
    use spade::handles::FixedVertexHandle as V;
    use std::collections::BinaryHeap;
    let pos3 = |i: u32, out: &Tess| -> DVec3 {
        let i = i as usize;
        if i < b {
            ring_p[i]
        } else {
            out.interior_p[i - b]
        }
    };
    let mut heap = BinaryHeap::new();
    let vid = |i: u32| V::from_index((i + first) as usize);
    for e in cdt.undirected_edges() {
        let [x, y] = e.vertices().map(|v| v.fix().index() as u32);
        if x < first || y < first {
            continue;
        }
        let (x, y) = (x - first, y - first);
        let (i, j) = (x.min(y), x.max(y));
        if skip(i, j) {
            continue;
        }
        let l = pos3(i, out).distance(pos3(j, out));
        if l > target_m {
            heap.push(Long(l, i, j));
        }
    }
    let cap = 8 * (cdt.num_vertices() + extra.0) + 64;
    while let Some(Long(_, i, j)) = heap.pop() {
        if cdt.get_edge_from_neighbors(vid(i), vid(j)).is_none() {
            continue;
        }
        if out.fixups >= cap {
            return false;
        }
        let pi = cdt.vertex(vid(i)).position();
        let pj = cdt.vertex(vid(j)).position();
        let m = DVec2::new(0.5 * (pi.x + pj.x), 0.5 * (pi.y + pj.y));
        let before = cdt.num_vertices();
        // The midpoint lies on edge i-j: locating from i takes a step or
        // two, where the last-inserted vertex may be across the domain.
        let Ok(vh) = cdt.insert_with_hint(Point2::new(m.x, m.y), vid(i)) else {
            return false;
        };
        if cdt.num_vertices() == before {
            return false;
        }
        add(m, out);
        out.fixups += 1;
        let v = vh.index() as u32 - first;
        let pv = pos3(v, out);
        for e in cdt.vertex(vh).out_edges() {
            let w = e.to().fix().index() as u32;
            if w < first {
                continue;
            }
            let w = w - first;
            let l = pv.distance(pos3(w, out));
            if l > target_m && !skip(v.min(w), v.max(w)) {
                heap.push(Long(l, v.min(w), v.max(w)));
            }
        }
    }
    out.triangles.clear();
    for f in cdt.inner_faces() {
        let v = f.vertices().map(|h| h.fix().index() as u32);
        if v.iter().any(|&i| i < first) {
            continue;
        }
        let v = v.map(|i| i - first);
        if !keep(v) {
            continue;
        }
        out.triangles.push(v);
    }
    let interior = cdt.num_vertices() - first as usize - b + extra.0;
    out.triangles.len() + extra.1 == b + 2 * interior - 2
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
        // Any triangulation of the ring and the interior points: B + 2 I - 2.
        if !t.zipped {
            assert_eq!(t.triangles.len(), b as usize + 2 * t.interior.len() - 2);
        }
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
