//! Charts: small disks of neighbouring input triangles tessellated as one
//! polygon, so that the rows of split points and boundary layers that every
//! input edge costs ([`crate::tessellate`]) are paid only on chart borders.
//!
//! **Growth** ([`grow`]) is sequential and greedy over triangle order, so
//! the charts do not depend on the thread count. A chart starts at the
//! first triangle not yet in one and takes, breadth first, neighbours
//! across *smooth* edges (two faces, consistent winding, one curve, the
//! same corner normals on both sides: creases, split normals, boundary and
//! non-manifold edges are always chart borders) whose face normal lies
//! within [`CONE_RAD`] of the seed's, while the chart's area stays at most
//! [`MAX_AREA`] target lengths squared and it holds at most [`MAX_TRIS`]
//! triangles. A triangle joins only when the chart stays a disk: it shares
//! one edge with the chart and its third vertex is not yet in it, or it
//! shares two edges.
//!
//! **Flattening** ([`Domain::new`]): the chart is projected onto the plane
//! of its area-weighted mean normal, in target-length units. Every
//! projected triangle must keep its orientation (at least a quarter of its
//! true area), the boundary must be one loop that does not touch itself,
//! and the angle sum at each vertex must stay below a full turn (boundary)
//! or 1.5 turns (inside); otherwise the chart gives back the later half of
//! its triangles (every prefix of the growth order is a disk) until it
//! passes or is one triangle, before any point is placed. A locally injective map of a disk
//! with a simple boundary is injective, so every 2D point of the polygon
//! lies in exactly one projected triangle (or on an edge between two).
//!
//! **Tessellation** ([`tessellate_chart`]): the boundary ring is the
//! chart's border edges with exactly their canonical split points (so
//! charts and single triangles meet without T-junctions); inside it a
//! boundary layer (one point at the apex of the equilateral triangle on
//! each ring segment) and one equilateral lattice across the whole
//! polygon; a constrained Delaunay triangulation of them, of which only
//! the faces inside the polygon are kept; then the refinement of
//! [`crate::tessellate`] (longest mapped 3D edge first, midpoint insertion)
//! until every chord is within the target. The lattice's *core* (cells
//! whose three corners were kept and whose mapped edges are within the
//! target) is triangulated directly, cell by cell; the other points and
//! the core's border points (the *band* between the ring and the core)
//! are triangulated by `band.rs`: the ring and the core's border
//! zipped, Lawson flips to the constrained Delaunay triangulation, the
//! other band points inserted, and the refinement there. Where the core's
//! border is not one loop (a hole in the core) or a band step fails, they
//! go through spade's CDT instead, with the core's border as constraints
//! (about two thirds of a chart's points skip both on spot and the
//! bunny). A 2D point maps to 3D through
//! the projected triangle that contains it: its barycentrics there, in
//! that triangle's scheme patch (patches agree on the smooth edges between
//! them, so the surface is continuous).

use glam::{DVec2, DVec3};
use spade::{ConstrainedDelaunayTriangulation, Point2, Triangulation};

use crate::band::Band;
use crate::buckets::Buckets;
use crate::normals::Prepared;
use crate::tessellate::{refine, Tess, INSET, LAYER_GAP, MIN_SEPARATION};

/// Largest angle between a chart triangle's face normal and the seed's.
pub const CONE_RAD: f64 = 20.0 * std::f64::consts::PI / 180.0;
/// Largest chart area, in target lengths squared.
pub const MAX_AREA: f64 = 1600.0;
/// Most input triangles in one chart.
pub const MAX_TRIS: usize = 256;

const APEX: f64 = 0.866_025_403_784_438_6;

/// The charts of a mesh: chart `c` is `tris[start[c]..start[c + 1]]`, in
/// the order they were grown (a chart's first triangle is its seed).
#[derive(Clone, Debug, Default)]
pub struct Charts {
    /// Offsets into `tris`, one more than the chart count.
    pub start: Vec<u32>,
    /// Input triangles, chart by chart.
    pub tris: Vec<u32>,
    /// For each input edge: both its faces lie in one chart of several
    /// triangles (it gets no split points of its own).
    pub interior_edge: Vec<bool>,
    /// The chart of each input triangle.
    pub owner: Vec<u32>,
    /// Each chart's flattening as its growth checked it (None for single
    /// triangles, or where absent): the tessellation reuses it.
    pub domains: Vec<Option<Domain>>,
}

impl Charts {
    /// Number of charts.
    pub fn len(&self) -> usize {
        self.start.len().saturating_sub(1)
    }

    /// True when there is no chart.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The triangles of chart `c`.
    pub fn chart(&self, c: usize) -> &[u32] {
        &self.tris[self.start[c] as usize..self.start[c + 1] as usize]
    }

    /// One chart per triangle (today's per-triangle tessellation).
    pub fn singles(triangles: usize, edges: usize) -> Charts {
        Charts {
            start: (0..=triangles as u32).collect(),
            tris: (0..triangles as u32).collect(),
            interior_edge: vec![false; edges],
            owner: (0..triangles as u32).collect(),
            domains: Vec::new(),
        }
    }
}

/// Limits of chart growth.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ChartLimits {
    /// Largest angle of a face normal to the seed's, radians.
    pub cone_rad: f64,
    /// Largest chart area, target lengths squared.
    pub max_area: f64,
    /// Most triangles per chart.
    pub max_tris: usize,
}

impl Default for ChartLimits {
    fn default() -> Self {
        ChartLimits {
            cone_rad: CONE_RAD,
            max_area: MAX_AREA,
            max_tris: MAX_TRIS,
        }
    }
}

/// True when edge `e` may lie inside a chart. (An edge with two curves,
/// plain PN at split normals, has split normals, so it is never smooth:
/// the edge alone decides, without its plan.)
fn smooth_edge(prep: &Prepared, e: usize) -> bool {
    let edge = &prep.edges.edges[e];
    if !(edge.face_count == 2 && edge.forward_count == 1) {
        return false;
    }
    let data = crate::normals::edge_data(prep, e);
    !data.straight && !data.split()
}

/// The other face of edge `e` from `t` (None on boundary and non-manifold
/// edges).
fn across(prep: &Prepared, e: u32, t: u32) -> Option<u32> {
    let edge = &prep.edges.edges[e as usize];
    if edge.face_count != 2 {
        return None;
    }
    Some(if edge.faces[0] == t {
        edge.faces[1]
    } else {
        edge.faces[0]
    })
}

/// Grows the charts of `prep` (see the module doc); `target_m` is the
/// target edge length. Charts that fail the flattening checks shrink.
/// The growth needs no edge plans, so it can run beside their planning.
pub fn grow(prep: &Prepared, target_m: f64, lim: ChartLimits) -> Charts {
    use rayon::prelude::*;
    let tris = &prep.mesh.triangles;
    let nt = tris.len();
    let ne = prep.edges.edges.len();
    if !(lim.max_tris > 1 && target_m > 0.0) {
        return Charts::singles(nt, ne);
    }
    let smooth: Vec<bool> = (0..ne)
        .into_par_iter()
        .map(|e| smooth_edge(prep, e))
        .collect();
    let fnorm: Vec<DVec3> = tris
        .par_iter()
        .map(|t| {
            let [a, b, c] = t.map(|i| prep.positions[i as usize]);
            (b - a).cross(c - a)
        })
        .collect();
    let unit2 = target_m * target_m;
    let cos_cone = lim.cone_rad.cos();
    let mut owner = vec![u32::MAX; nt];
    let mut vstamp = vec![u32::MAX; prep.positions.len()];
    let mut start: Vec<u32> = Vec::with_capacity(nt / 4 + 2);
    let mut order: Vec<u32> = Vec::with_capacity(nt);
    let mut queue = std::collections::VecDeque::new();
    let mut domains: Vec<Option<Domain>> = Vec::with_capacity(nt / 4 + 2);
    for seed in 0..nt as u32 {
        if owner[seed as usize] != u32::MAX {
            continue;
        }
        let c = start.len() as u32;
        start.push(order.len() as u32);
        domains.push(None);
        owner[seed as usize] = c;
        order.push(seed);
        for v in tris[seed as usize] {
            vstamp[v as usize] = c;
        }
        let fs = fnorm[seed as usize];
        let area_s = 0.5 * fs.length() / unit2;
        let ns = fs.normalize_or_zero();
        if ns == DVec3::ZERO || area_s >= lim.max_area {
            continue;
        }
        let mut area = area_s;
        let mut count = 1usize;
        queue.clear();
        let push_nb = |t: u32, queue: &mut std::collections::VecDeque<u32>, owner: &[u32]| {
            for e in prep.edges.tri_edges[t as usize] {
                if smooth[e as usize] {
                    if let Some(u) = across(prep, e, t) {
                        if owner[u as usize] == u32::MAX {
                            queue.push_back(u);
                        }
                    }
                }
            }
        };
        push_nb(seed, &mut queue, &owner);
        while let Some(u) = queue.pop_front() {
            if count >= lim.max_tris {
                break;
            }
            let ui = u as usize;
            if owner[ui] != u32::MAX {
                continue;
            }
            let fu = fnorm[ui];
            let len = fu.length();
            if len.is_nan() || len <= 0.0 || fu.dot(ns) < cos_cone * len {
                continue;
            }
            let a_u = 0.5 * len / unit2;
            if area + a_u > lim.max_area {
                continue;
            }
            let te = prep.edges.tri_edges[ui];
            let mut shared = 0;
            let mut third = u32::MAX;
            let mut ok = true;
            for (k, &e) in te.iter().enumerate() {
                if across(prep, e, u).is_some_and(|o| owner[o as usize] == c) {
                    if !smooth[e as usize] {
                        ok = false;
                    }
                    shared += 1;
                    // The corner opposite side k.
                    third = tris[ui][(k + 2) % 3];
                }
            }
            let disk = match shared {
                1 => vstamp[third as usize] != c,
                2 => true,
                _ => false,
            };
            if !(ok && disk) {
                continue;
            }
            owner[ui] = c;
            order.push(u);
            for v in tris[ui] {
                vstamp[v as usize] = c;
            }
            area += a_u;
            count += 1;
            push_nb(u, &mut queue, &owner);
        }
        // Flattening checks; a chart that fails them gives back the later
        // half of its triangles (every prefix of the growth order is a
        // disk) until it passes or is one triangle. The rest are grown
        // again from later seeds.
        let s0 = start[c as usize] as usize;
        let mut len = order.len() - s0;
        // The domain that passes is the one the tessellation sees: the
        // chart's triangles (and so its borders) do not change after.
        while len > 1 {
            if let Some(d) = Domain::new(prep, &order[s0..s0 + len], &owner, c, target_m) {
                domains[c as usize] = Some(d);
                break;
            }
            let keep = len / 2;
            for &t in &order[s0 + keep..s0 + len] {
                owner[t as usize] = u32::MAX;
            }
            len = keep;
        }
        order.truncate(s0 + len);
    }
    start.push(order.len() as u32);
    let mut interior_edge = vec![false; ne];
    for c in 0..start.len() - 1 {
        let ch = &order[start[c] as usize..start[c + 1] as usize];
        if ch.len() < 2 {
            continue;
        }
        for &t in ch {
            for e in prep.edges.tri_edges[t as usize] {
                if across(prep, e, t).is_some_and(|o| owner[o as usize] == c as u32) {
                    interior_edge[e as usize] = true;
                }
            }
        }
    }
    Charts {
        start,
        tris: order,
        interior_edge,
        owner,
        domains,
    }
}

/// One side of a chart's boundary loop: side `k` of chart triangle `lt`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Side {
    /// Index of the triangle within the chart.
    pub lt: u32,
    /// Its side (corner `k` to corner `k + 1`).
    pub k: u8,
}

/// A chart laid flat: its triangles' projected corners and its boundary
/// loop (counter-clockwise).
#[derive(Clone, Debug)]
pub struct Domain {
    /// Projected corners of each chart triangle, target-length units.
    pub q: Vec<[DVec2; 3]>,
    /// The boundary loop, in order.
    pub sides: Vec<Side>,
    /// The triangles, bucketed by their boxes.
    grid: Buckets,
}

/// True when closed segments `ab` and `cd` meet.
fn segments_meet(a: DVec2, b: DVec2, c: DVec2, d: DVec2) -> bool {
    let o = |p: DVec2, q: DVec2, r: DVec2| (q - p).perp_dot(r - p);
    let (d1, d2, d3, d4) = (o(c, d, a), o(c, d, b), o(a, b, c), o(a, b, d));
    if ((d1 > 0.0 && d2 < 0.0) || (d1 < 0.0 && d2 > 0.0))
        && ((d3 > 0.0 && d4 < 0.0) || (d3 < 0.0 && d4 > 0.0))
    {
        return true;
    }
    let on = |p: DVec2, q: DVec2, r: DVec2, s: f64| {
        s == 0.0
            && r.x >= p.x.min(q.x)
            && r.x <= p.x.max(q.x)
            && r.y >= p.y.min(q.y)
            && r.y <= p.y.max(q.y)
    };
    on(c, d, a, d1) || on(c, d, b, d2) || on(a, b, c, d3) || on(a, b, d, d4)
}

/// Distance from `p` to segment `ab`.
#[inline]
fn segment_distance(p: DVec2, a: DVec2, b: DVec2) -> f64 {
    let ab = b - a;
    let l2 = ab.length_squared();
    let t = if l2 > 0.0 {
        ((p - a).dot(ab) / l2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    p.distance(a + ab * t)
}

impl Domain {
    /// Lays chart `c` (triangles `tris`, `owner` giving each triangle's
    /// chart) flat in units of `unit_m`; None when a check of the module
    /// doc fails.
    pub fn new(
        prep: &Prepared,
        tris: &[u32],
        owner: &[u32],
        c: u32,
        unit_m: f64,
    ) -> Option<Domain> {
        let mesh = &prep.mesh.triangles;
        let pos = |v: u32| prep.positions[v as usize];
        let mut nsum = DVec3::ZERO;
        for &t in tris {
            let [a, b, c] = mesh[t as usize].map(pos);
            nsum += (b - a).cross(c - a);
        }
        let n = nsum.normalize_or_zero();
        if n == DVec3::ZERO {
            return None;
        }
        let (mut ux, mut uy) = n.any_orthonormal_pair();
        if ux.cross(uy).dot(n) < 0.0 {
            std::mem::swap(&mut ux, &mut uy);
        }
        let o = pos(mesh[tris[0] as usize][0]);
        let flat = |p: DVec3| {
            let d = p - o;
            DVec2::new(d.dot(ux) / unit_m, d.dot(uy) / unit_m)
        };
        let mut q = Vec::with_capacity(tris.len());
        for &t in tris {
            let p = mesh[t as usize].map(pos);
            let f = p.map(flat);
            let a2 = (f[1] - f[0]).perp_dot(f[2] - f[0]);
            let true2 = (p[1] - p[0]).cross(p[2] - p[0]).length() / (unit_m * unit_m);
            if !(a2 > 0.25 * true2 && true2 > 0.0) {
                return None;
            }
            q.push(f);
        }
        // Boundary half-edges (from vertex, to vertex, side).
        let mut half: Vec<(u32, u32, Side)> = Vec::new();
        for (lt, &t) in tris.iter().enumerate() {
            let tri = mesh[t as usize];
            for (k, &e) in prep.edges.tri_edges[t as usize].iter().enumerate() {
                if across(prep, e, t).is_some_and(|u| owner[u as usize] == c) {
                    continue;
                }
                half.push((
                    tri[k],
                    tri[(k + 1) % 3],
                    Side {
                        lt: lt as u32,
                        k: k as u8,
                    },
                ));
            }
        }
        half.sort_unstable_by_key(|h| h.0);
        if half.windows(2).any(|w| w[0].0 == w[1].0) {
            return None;
        }
        let mut sides = Vec::with_capacity(half.len());
        let mut corners = Vec::with_capacity(half.len());
        let first = half.iter().position(|h| h.2.lt == 0).unwrap_or(0);
        let mut at = first;
        for _ in 0..half.len() {
            let (from, to, s) = half[at];
            sides.push(s);
            corners.push(q[s.lt as usize][s.k as usize]);
            match half.binary_search_by_key(&to, |h| h.0) {
                Ok(next) => at = next,
                Err(_) => return None,
            }
            if at == first {
                break;
            }
            let _ = from;
        }
        if at != first || sides.len() != half.len() || sides.len() < 3 {
            return None;
        }
        // A simple boundary: no two non-adjacent sides meet, no spike.
        let m = corners.len();
        for i in 0..m {
            let (a, b) = (corners[i], corners[(i + 1) % m]);
            let c0 = corners[(i + m - 1) % m];
            let (din, dout) = (a - c0, b - a);
            if din.perp_dot(dout) == 0.0 && din.dot(dout) < 0.0 {
                return None;
            }
            for j in i + 2..m {
                if i == 0 && j == m - 1 {
                    continue;
                }
                if segments_meet(a, b, corners[j], corners[(j + 1) % m]) {
                    return None;
                }
            }
        }
        // Angle sums below a full turn on the boundary, 1.5 turns inside.
        let mut ang: Vec<(u32, f64)> = Vec::with_capacity(3 * tris.len());
        for (lt, &t) in tris.iter().enumerate() {
            let f = q[lt];
            for k in 0..3 {
                let (a, b) = (f[(k + 1) % 3] - f[k], f[(k + 2) % 3] - f[k]);
                ang.push((mesh[t as usize][k], a.angle_to(b).abs()));
            }
        }
        ang.sort_unstable_by_key(|a| a.0);
        let tau = std::f64::consts::TAU;
        let mut i = 0;
        while i < ang.len() {
            let v = ang[i].0;
            let mut s = 0.0;
            while i < ang.len() && ang[i].0 == v {
                s += ang[i].1;
                i += 1;
            }
            let on_boundary = half.binary_search_by_key(&v, |h| h.0).is_ok();
            if (on_boundary && s >= tau - 1e-9) || s >= 1.5 * tau {
                return None;
            }
        }
        let boxes: Vec<(DVec2, DVec2)> = q
            .iter()
            .map(|f| (f[0].min(f[1]).min(f[2]), f[0].max(f[1]).max(f[2])))
            .collect();
        let (lo, hi) = boxes
            .iter()
            .fold((DVec2::INFINITY, DVec2::NEG_INFINITY), |(l, h), b| {
                (l.min(b.0), h.max(b.1))
            });
        let mean = (q
            .iter()
            .map(|f| (f[1] - f[0]).perp_dot(f[2] - f[0]))
            .sum::<f64>()
            / q.len() as f64)
            .max(0.0)
            .sqrt();
        let grid = Buckets::new(lo, hi, mean, 4 * q.len(), &boxes);
        Some(Domain { q, sides, grid })
    }

    /// Barycentrics of `p` in chart triangle `lt`, and the least of them.
    #[inline]
    fn bary(&self, lt: usize, p: DVec2) -> ([f64; 3], f64) {
        let [a, b, c] = self.q[lt];
        let d = (b - a).perp_dot(c - a);
        let b1 = (p - a).perp_dot(c - a) / d;
        let b2 = (b - a).perp_dot(p - a) / d;
        let bc = [1.0 - b1 - b2, b1, b2];
        (bc, bc[0].min(bc[1]).min(bc[2]))
    }

    /// True when `p` lies inside a chart triangle by more than `eps` in
    /// barycentric terms.
    pub fn inside(&self, p: DVec2, eps: f64) -> bool {
        self.grid
            .at(p)
            .iter()
            .any(|&lt| self.bary(lt as usize, p).1 > eps)
    }

    /// The chart triangle whose projection contains `p` (or, outside all,
    /// comes nearest in barycentric terms): its index, clamped
    /// barycentrics, and the least raw barycentric (negative outside).
    pub fn locate(&self, p: DVec2) -> (usize, [f64; 3], f64) {
        self.locate_near(p, &std::cell::Cell::new(usize::MAX))
    }

    /// [`Domain::locate`], trying the triangle in `last` first (the one the
    /// previous query found; consecutive queries are mostly neighbours) and
    /// storing the answer there. A point on an edge between two triangles
    /// may get either (their patches agree there); the answer depends only
    /// on the order of the queries, which is fixed.
    pub fn locate_near(&self, p: DVec2, last: &std::cell::Cell<usize>) -> (usize, [f64; 3], f64) {
        let h = last.get();
        if h < self.q.len() {
            let (bc, m) = self.bary(h, p);
            if m >= 0.0 {
                return (h, bc, m);
            }
        }
        let r = self.locate_search(p);
        last.set(r.0);
        r
    }

    fn locate_search(&self, p: DVec2) -> (usize, [f64; 3], f64) {
        let mut best = (0usize, [1.0, 0.0, 0.0], f64::NEG_INFINITY);
        for &lt in self.grid.at(p) {
            let (bc, m) = self.bary(lt as usize, p);
            if m > best.2 {
                best = (lt as usize, bc, m);
                if m >= 0.0 {
                    break;
                }
            }
        }
        if best.2 < 0.0 {
            for lt in 0..self.q.len() {
                let (bc, m) = self.bary(lt, p);
                if m > best.2 {
                    best = (lt, bc, m);
                    if m >= 0.0 {
                        break;
                    }
                }
            }
        }
        let (lt, bc, m) = best;
        let c = bc.map(|x| x.max(0.0));
        let s = c[0] + c[1] + c[2];
        let c = if s > 0.0 {
            c.map(|x| x / s)
        } else {
            [1.0, 0.0, 0.0]
        };
        (lt, c, m)
    }
}

/// The ring of a chart in 2D: `side_start[s]` is the ring index of side
/// `s`'s first corner (one more entry, the ring length, at the end).
pub struct Ring2 {
    /// Ring points, in order.
    pub p: Vec<DVec2>,
    /// First ring index of each side, then the ring length.
    pub side_start: Vec<u32>,
}

impl Ring2 {
    /// The ring of `dom` for the split counts of its sides.
    pub fn new(dom: &Domain, counts: &[u32]) -> Ring2 {
        let mut p = Vec::with_capacity(counts.iter().sum::<u32>() as usize);
        let mut side_start = Vec::with_capacity(counts.len() + 1);
        for (s, &n) in dom.sides.iter().zip(counts) {
            side_start.push(p.len() as u32);
            let f = dom.q[s.lt as usize];
            let (a, b) = (f[s.k as usize], f[(s.k as usize + 1) % 3]);
            for i in 0..n {
                p.push(a + (b - a) * (i as f64 / n as f64));
            }
        }
        side_start.push(p.len() as u32);
        // A corner between two (nearly) collinear sides is moved inwards
        // by a hair, so that it is a clear reflex corner: otherwise the
        // chord past it may be taken as inside, and its midpoint falls on
        // the corner itself.
        let nr = p.len();
        for &r in &side_start[..side_start.len() - 1] {
            let r = r as usize;
            let (a, c, b) = (p[(r + nr - 1) % nr], p[r], p[(r + 1) % nr]);
            let (din, dout) = (c - a, b - c);
            let l = din.length() * dout.length();
            if din.perp_dot(dout).abs() <= 1e-6 * l && din.dot(dout) > 0.0 {
                let d = (din.normalize_or_zero() + dout.normalize_or_zero()).normalize_or_zero();
                let m = din.length().min(dout.length());
                p[r] = c + DVec2::new(-d.y, d.x) * (1e-5 * m);
            }
        }
        Ring2 { p, side_start }
    }

    fn len(&self) -> usize {
        self.p.len()
    }

    /// The side ring index `r` starts or lies on (a corner also ends the
    /// side before).
    fn side_of(&self, r: u32) -> usize {
        self.side_start.partition_point(|&s| s <= r) - 1
    }

    /// True when ring indices `i < j` lie on one side.
    fn same_side(&self, i: u32, j: u32) -> bool {
        let (si, sj) = (self.side_of(i), self.side_of(j));
        let last = self.side_start.len() - 2;
        si == sj || (j == self.side_start[sj] && sj == si + 1) || (i == 0 && sj == last)
    }

    /// True when the chord from ring point `i` to ring point `j` (not a
    /// ring segment) runs into the polygon at `i`.
    fn chord_inside(&self, i: u32, j: u32) -> bool {
        let b = self.len();
        let i = i as usize;
        let cur = self.p[i];
        let din = cur - self.p[(i + b - 1) % b];
        let dout = self.p[(i + 1) % b] - cur;
        let w = self.p[j as usize] - cur;
        let (l, r) = (dout.perp_dot(w) > 0.0, din.perp_dot(w) > 0.0);
        if din.perp_dot(dout) >= 0.0 {
            l && r
        } else {
            l || r
        }
    }

    /// True when a CDT face of ring points only lies inside the polygon and
    /// is not a sliver along one side.
    fn face_inside(&self, v: [u32; 3]) -> bool {
        let b = self.len() as u32;
        let consecutive = |x: u32, y: u32| (x + 1) % b == y || (y + 1) % b == x;
        for k in 0..3 {
            let (x, y) = (v[k], v[(k + 1) % 3]);
            if !consecutive(x, y) {
                if self.same_side(x.min(y), x.max(y)) {
                    return false;
                }
                return self.chord_inside(x, y);
            }
        }
        false
    }
}

/// Calls `f` with the interior points of a chart polygon (ring `ring`,
/// lattice spacing `h`, `inside` true strictly inside the chart): the
/// boundary layer (one point per ring segment at the apex of the
/// equilateral triangle standing on it, dropped near other sides and where
/// layers meet), then an equilateral lattice (rows along the longest side)
/// kept clear of every side and of the layer points.
pub fn interior_points(
    ring: &Ring2,
    h: f64,
    inside: &dyn Fn(DVec2) -> bool,
    mut f: impl FnMut(DVec2),
) {
    interior_points_tagged(ring, h, inside, |p, _| f(p));
}

/// The frame of a chart's equilateral lattice: point `(i, j)` lies at
/// `o + u (shift(j) + i h) + v (yf + j dy)`, `shift(j)` = `xs`, plus
/// `h / 2` on odd rows.
#[derive(Clone, Copy, Debug)]
pub struct LatticeFrame {
    o: DVec2,
    u: DVec2,
    v: DVec2,
    h: f64,
    dy: f64,
    yf: f64,
    xs: f64,
}

impl LatticeFrame {
    #[inline]
    fn shift(&self, j: i64) -> f64 {
        self.xs
            + if j.rem_euclid(2) == 1 {
                0.5 * self.h
            } else {
                0.0
            }
    }

    /// The lattice cell (three corners, counter-clockwise) that contains
    /// `p` (on a lattice line: either side's).
    fn cell_at(&self, p: DVec2) -> [(i64, i64); 3] {
        let d = p - self.o;
        let (x, y) = (d.dot(self.u), d.dot(self.v));
        let yr = (y - self.yf) / self.dy;
        let j = yr.floor();
        let t = yr - j;
        let j = j as i64;
        let even = j.rem_euclid(2) == 0;
        let delta = if even { 0.5 * self.h } else { -0.5 * self.h };
        let xr = (x - self.shift(j) - t * delta) / self.h;
        let i = xr.floor();
        let f = xr - i;
        let i = i as i64;
        if even {
            if f + t < 1.0 {
                [(i, j), (i + 1, j), (i, j + 1)]
            } else {
                [(i + 1, j), (i + 1, j + 1), (i, j + 1)]
            }
        } else if f > t {
            [(i, j), (i + 1, j), (i + 1, j + 1)]
        } else {
            [(i, j), (i + 1, j + 1), (i, j + 1)]
        }
    }
}

/// The six lattice neighbours of `(i, j)`, counter-clockwise from `+u`.
#[inline]
fn lattice_neighbours(i: i64, j: i64) -> [(i64, i64); 6] {
    let o = if j.rem_euclid(2) == 0 { -1 } else { 0 };
    [
        (i + 1, j),
        (i + o + 1, j + 1),
        (i + o, j + 1),
        (i - 1, j),
        (i + o, j - 1),
        (i + o + 1, j - 1),
    ]
}

/// [`interior_points`], with each lattice point's `(i, j)` in the frame
/// it returns (`None` for the boundary layer's points).
pub fn interior_points_tagged(
    ring: &Ring2,
    h: f64,
    inside: &dyn Fn(DVec2) -> bool,
    mut f: impl FnMut(DVec2, Option<(i64, i64)>),
) -> Option<LatticeFrame> {
    let ns = ring.side_start.len() - 1;
    let b = ring.len();
    if h.is_nan() || h <= 0.0 || ns < 3 {
        return None;
    }
    struct S {
        a: DVec2,
        b: DVec2,
        dir: DVec2,
        nu: DVec2,
        sp: f64,
        n: u32,
        off: f64,
    }
    let sides: Vec<S> = (0..ns)
        .map(|s| {
            let (i0, i1) = (ring.side_start[s] as usize, ring.side_start[s + 1] as usize);
            let (a, c) = (ring.p[i0], ring.p[i1 % b]);
            let e = c - a;
            let l = e.length();
            let dir = if l > 0.0 { e / l } else { DVec2::X };
            let n = (i1 - i0) as u32;
            let sp = l / n.max(1) as f64;
            S {
                a,
                b: c,
                dir,
                nu: DVec2::new(-dir.y, dir.x),
                sp,
                n,
                off: APEX * sp.min(h),
            }
        })
        .collect();
    let min_sep = MIN_SEPARATION * h;
    let min_sep2 = min_sep * min_sep;
    // Sides bucketed by their boxes grown by the largest query radius
    // (every threshold below is under 3 h): a side not listed at a point
    // is farther than that.
    let reach = 3.0 * h;
    let (lo, hi) = ring
        .p
        .iter()
        .fold((DVec2::INFINITY, DVec2::NEG_INFINITY), |(l, u), p| {
            (l.min(*p), u.max(*p))
        });
    let (lo, hi) = (lo - DVec2::splat(reach), hi + DVec2::splat(reach));
    let side_boxes: Vec<(DVec2, DVec2)> = sides
        .iter()
        .map(|s| {
            (
                s.a.min(s.b) - DVec2::splat(reach),
                s.a.max(s.b) + DVec2::splat(reach),
            )
        })
        .collect();
    let cells = (b * 4).max(16);
    let near_sides = Buckets::new(lo, hi, reach, cells, &side_boxes);
    let mut layer: Vec<DVec2> = Vec::with_capacity(b);
    let mut near_corner: Vec<DVec2> = Vec::new();
    for (k, s) in sides.iter().enumerate() {
        for i in 0..s.n {
            let p = s.a + s.dir * (s.sp * (i as f64 + 0.5)) + s.nu * s.off;
            let others = near_sides
                .at(p)
                .iter()
                .filter(|&&j| j as usize != k)
                .map(|&j| segment_distance(p, sides[j as usize].a, sides[j as usize].b))
                .fold(f64::INFINITY, f64::min);
            let mut keep = others >= LAYER_GAP * s.off && inside(p);
            if keep && others < 2.0 * h {
                if near_corner.iter().any(|c| c.distance_squared(p) < min_sep2) {
                    keep = false;
                } else {
                    near_corner.push(p);
                }
            }
            if keep {
                layer.push(p);
                f(p, None);
            }
        }
    }
    // The lattice, rows parallel to the longest side.
    let kl = (0..ns)
        .max_by(|&i, &j| {
            (sides[i].sp * sides[i].n as f64).total_cmp(&(sides[j].sp * sides[j].n as f64))
        })
        .unwrap_or(0);
    let (o, u, v) = (sides[kl].a, sides[kl].dir, sides[kl].nu);
    let base = sides[kl].sp * sides[kl].n as f64;
    let (mut x0, mut x1, mut y0, mut y1) = (
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    );
    for p in &ring.p {
        let d = *p - o;
        let (x, y) = (d.dot(u), d.dot(v));
        x0 = x0.min(x);
        x1 = x1.max(x);
        y0 = y0.min(y);
        y1 = y1.max(y);
    }
    let dy = APEX * h;
    let yf = sides[kl].off + INSET * h;
    let xs = 0.5 * (base - (base / h).floor() * h);
    let j0 = ((y0 - yf) / dy).floor() as i64;
    let j1 = ((y1 - yf) / dy).ceil() as i64;
    let clear: Vec<f64> = sides.iter().map(|s| s.off + INSET * h).collect();
    let layer_boxes: Vec<(DVec2, DVec2)> = layer
        .iter()
        .map(|p| (*p - DVec2::splat(min_sep), *p + DVec2::splat(min_sep)))
        .collect();
    let near_layer = Buckets::new(lo, hi, reach, cells, &layer_boxes);
    for j in j0..=j1 {
        let y = yf + j as f64 * dy;
        let shift = xs + if j.rem_euclid(2) == 1 { 0.5 * h } else { 0.0 };
        let i0 = ((x0 - shift) / h).floor() as i64;
        let i1 = ((x1 - shift) / h).ceil() as i64;
        'pt: for i in i0..=i1 {
            let p = o + u * (shift + i as f64 * h) + v * y;
            let mut near = false;
            for &j in near_sides.at(p) {
                let (s, c) = (&sides[j as usize], clear[j as usize]);
                let d = segment_distance(p, s.a, s.b);
                if d < c {
                    continue 'pt;
                }
                near |= d < c + h;
            }
            if near
                && near_layer
                    .at(p)
                    .iter()
                    .any(|&l| layer[l as usize].distance_squared(p) < min_sep2)
            {
                continue;
            }
            if !inside(p) {
                continue;
            }
            f(p, Some((i, j)));
        }
    }
    Some(LatticeFrame {
        o,
        u,
        v,
        h,
        dy,
        yf,
        xs,
    })
}

/// Tessellates a chart (see the module doc) into `out`: ring `ring` (2D)
/// with 3D points `ring_p`, lattice spacing `h`; `map(p)` gives a 2D
/// point's 3D position and interpolated input normal. Returns false when
/// the triangulation or the refinement fails (the caller then falls back).
///
/// The lattice's *core* (its cells whose three corners were all kept) is
/// triangulated directly, cell by cell; only the points outside it and on
/// its border go through the CDT, with the core's border edges as
/// constraints (faces of the CDT inside the core are dropped, and its
/// edges there are never refined). That is the same triangulation the CDT
/// of all points would give where the lattice cells are Delaunay, at a
/// fraction of the insertions. Where a core edge's mapped chord is over
/// the target (the lattice would need refinement inside), every point
/// goes through the CDT instead.
pub fn tessellate_chart(
    dom: &Domain,
    ring: &Ring2,
    ring_p: &[DVec3],
    h: f64,
    map: &dyn Fn(DVec2) -> (DVec3, DVec3),
    target_m: f64,
    out: &mut Tess,
) -> bool {
    out.reset();
    let b = ring.len();
    let inside = |p: DVec2| dom.inside(p, 1e-9);
    let mut p2: Vec<DVec2> = Vec::with_capacity(2 * b + 16);
    let mut tag: Vec<Option<(i64, i64)>> = Vec::with_capacity(2 * b + 16);
    let frame = interior_points_tagged(ring, h, &inside, |p, t| {
        p2.push(p);
        tag.push(t);
    });
    let mut x3: Vec<(DVec3, DVec3)> = Vec::with_capacity(p2.len());
    x3.extend(p2.iter().map(|&p| map(p)));
    if let Some(core) = frame.and_then(|fr| Core::new(fr, &tag, &x3, target_m)) {
        if core.interior_count > 0 {
            if tessellate_with_core(ring, ring_p, &p2, &tag, &x3, &core, map, target_m, out) {
                return true;
            }
            out.reset();
        }
    }
    // Every point through the CDT.
    let mut pts: Vec<Point2<f64>> = Vec::with_capacity(b + p2.len());
    pts.extend(ring.p.iter().map(|p| Point2::new(p.x, p.y)));
    pts.extend(p2.iter().map(|p| Point2::new(p.x, p.y)));
    for &(x, n) in &x3 {
        out.interior_p.push(x);
        out.interior_n.push(n);
    }
    let n0 = pts.len();
    // Incremental insertion in this order, then the ring's constraints:
    // spade's constrained bulk load inserts the vertices it skips (outside
    // the growing hull, as a non-convex ring has) in hash-set order, which
    // changes the triangulation of co-circular points from run to run.
    use spade::handles::FixedVertexHandle as V;
    // Room for the refinement's points too (no regrowth of spade's lists).
    let nv = n0 + n0 / 2 + 16;
    let mut cdt =
        ConstrainedDelaunayTriangulation::<Point2<f64>>::with_capacity(nv, 3 * nv, 2 * nv);
    for p in pts {
        if cdt.insert(p).is_err() {
            return false;
        }
    }
    if cdt.num_vertices() != n0 {
        return false;
    }
    for r in 0..b {
        let (x, y) = (V::from_index(r), V::from_index((r + 1) % b));
        if cdt.try_add_constraint(x, y).len() != 1 {
            return false;
        }
    }
    let bu = b as u32;
    let skip = |i: u32, j: u32| j < bu && (ring.same_side(i, j) || !ring.chord_inside(i, j));
    let mut add = |m: DVec2, out: &mut Tess| {
        let (x, n) = map(m);
        out.interior_p.push(x);
        out.interior_n.push(n);
    };
    let keep = |v: [u32; 3]| v.iter().any(|&i| i >= bu) || ring.face_inside(v);
    refine(
        b,
        ring_p,
        target_m,
        &mut cdt,
        &skip,
        &mut add,
        &keep,
        (0, 0),
        0,
        out,
    )
}

/// The kept lattice points of a chart indexed by `(i, j)`, and its core:
/// the cells whose three corners are all kept and whose three mapped
/// edges are within the target.
struct Core {
    frame: LatticeFrame,
    i0: i64,
    j0: i64,
    w: i64,
    ht: i64,
    /// Interior point number (emission order) at each `(i, j)`, or MAX.
    at: Vec<u32>,
    /// Per interior point: its lattice neighbours (MAX: none).
    nb: Vec<[u32; 6]>,
    /// Per interior point: bit `d` set when the edge to neighbour `d`
    /// (`d` < 3) exists and its mapped chord is within the target.
    ok: Vec<u8>,
    /// Per interior point: all six cells around it are core cells (so it
    /// is not in the CDT).
    interior: Vec<bool>,
    /// Per interior point: bit `d` set when the cell between its
    /// neighbours `d` and `d + 1` is a core cell.
    mask: Vec<u8>,
    interior_count: usize,
    /// Core cells, corners as interior point numbers, counter-clockwise.
    cells: Vec<[u32; 3]>,
}

impl Core {
    /// None when the lattice has too few points or its index box is much
    /// larger than its points.
    fn new(
        frame: LatticeFrame,
        tag: &[Option<(i64, i64)>],
        x3: &[(DVec3, DVec3)],
        target_m: f64,
    ) -> Option<Core> {
        let (mut i0, mut i1, mut j0, mut j1) = (i64::MAX, i64::MIN, i64::MAX, i64::MIN);
        let mut n_lat = 0usize;
        for &(i, j) in tag.iter().flatten() {
            i0 = i0.min(i);
            i1 = i1.max(i);
            j0 = j0.min(j);
            j1 = j1.max(j);
            n_lat += 1;
        }
        if n_lat < 7 {
            return None;
        }
        let (w, ht) = (i1 - i0 + 1, j1 - j0 + 1);
        if w * ht > 16 * n_lat as i64 + 4096 {
            return None;
        }
        let mut at = vec![u32::MAX; (w * ht) as usize];
        for (k, t) in tag.iter().enumerate() {
            if let Some((i, j)) = *t {
                at[((j - j0) * w + (i - i0)) as usize] = k as u32;
            }
        }
        let n = tag.len();
        let mut core = Core {
            frame,
            i0,
            j0,
            w,
            ht,
            at,
            nb: vec![[u32::MAX; 6]; n],
            ok: vec![0; n],
            interior: vec![false; n],
            mask: vec![0; n],
            interior_count: 0,
            cells: Vec::new(),
        };
        for (k, t) in tag.iter().enumerate() {
            let Some((i, j)) = *t else { continue };
            let nb = lattice_neighbours(i, j).map(|(a, c)| core.get(a, c).unwrap_or(u32::MAX));
            let p = x3[k].0;
            let mut ok = 0u8;
            for (d, &m) in nb.iter().enumerate().take(3) {
                if m != u32::MAX && p.distance(x3[m as usize].0) <= target_m {
                    ok |= 1 << d;
                }
            }
            core.nb[k] = nb;
            core.ok[k] = ok;
        }
        // Each point's cell above its +u edge (bit 0) and below it (bit 1);
        // the six cells around a point are these of it and its neighbours.
        let mut ud = vec![0u8; n];
        for (k, t) in tag.iter().enumerate() {
            if t.is_some() {
                ud[k] =
                    core.cell_core(k as u32, 0) as u8 | (core.cell_core(k as u32, 5) as u8) << 1;
            }
        }
        let bit = |m: u32, b: u8| m != u32::MAX && ud[m as usize] & b != 0;
        for (k, t) in tag.iter().enumerate() {
            if t.is_none() {
                continue;
            }
            let nb = core.nb[k];
            let kk = k as u32;
            let around = [
                bit(kk, 1),
                bit(nb[2], 2),
                bit(nb[3], 1),
                bit(nb[3], 2),
                bit(nb[4], 1),
                bit(kk, 2),
            ];
            core.mask[k] = around
                .iter()
                .enumerate()
                .fold(0u8, |m, (d, &c)| m | ((c as u8) << d));
            let all = around.iter().all(|&c| c);
            core.interior[k] = all;
            core.interior_count += all as usize;
            let nb = core.nb[k];
            // The cell above edge (i, j)-(i+1, j) and the one below it.
            if around[0] {
                core.cells.push([k as u32, nb[0], nb[1]]);
            }
            if around[5] {
                core.cells.push([k as u32, nb[5], nb[0]]);
            }
        }
        Some(core)
    }

    #[inline]
    fn get(&self, i: i64, j: i64) -> Option<u32> {
        let (a, c) = (i - self.i0, j - self.j0);
        if a < 0 || c < 0 || a >= self.w || c >= self.ht {
            return None;
        }
        let k = self.at[(c * self.w + a) as usize];
        (k != u32::MAX).then_some(k)
    }

    /// The edge from lattice point `k` to its neighbour in direction `d`
    /// (0..6) exists and is within the target.
    #[inline]
    fn edge_ok(&self, k: u32, d: usize) -> bool {
        if d < 3 {
            self.ok[k as usize] & (1 << d) != 0
        } else {
            let m = self.nb[k as usize][d];
            m != u32::MAX && self.ok[m as usize] & (1 << (d - 3)) != 0
        }
    }

    /// True when the cell between lattice point `k`'s neighbours `d` and
    /// `d + 1` is a core cell.
    #[inline]
    fn cell_core(&self, k: u32, d: usize) -> bool {
        let e = (d + 1) % 6;
        let a = self.nb[k as usize][d];
        a != u32::MAX
            && self.nb[k as usize][e] != u32::MAX
            && self.edge_ok(k, d)
            && self.edge_ok(k, e)
            && self.edge_ok(a, (d + 2) % 6)
    }

    /// True when the cell containing `p` is a core cell.
    fn core_at(&self, p: DVec2) -> bool {
        let c = self.frame.cell_at(p);
        let Some(k) = self.get(c[0].0, c[0].1) else {
            return false;
        };
        // The cell's corners 1 and 2 are consecutive neighbours of its
        // corner 0 (counter-clockwise).
        let nb = self.nb[k as usize];
        let (Some(x), Some(y)) = (self.get(c[1].0, c[1].1), self.get(c[2].0, c[2].1)) else {
            return false;
        };
        (0..6).any(|d| nb[d] == x && nb[(d + 1) % 6] == y && self.cell_core(k, d))
    }

    /// For lattice points `a`, `c`: whether their edge borders a core cell
    /// on either side; None when they are not neighbours.
    fn core_edge(&self, a: u32, c: u32) -> Option<bool> {
        let d = self.nb[a as usize].iter().position(|&x| x == c)?;
        Some(self.cell_core(a, d) || self.cell_core(a, (d + 5) % 6))
    }
}

/// Jitter of the interior points given to the CDT, in lattice spacings.
/// Any four lattice points on an isosceles trapezoid are co-circular (and
/// so are two ring points and the two layer points between them), so the
/// CDT of the lattice's border points (around the core, where no point
/// lies inside) fell to the exact `incircle` test again and again; a
/// deterministic jitter this small leaves the fast test decisive. The
/// points keep their exact 3D positions; only the refinement midpoints
/// next to jittered points move by as much.
const JITTER: f64 = 1e-7;

/// A deterministic offset in `[-1, 1]^2` for lattice point `(i, j)`.
fn jitter(i: i64, j: i64) -> DVec2 {
    let mut z = (i as u64).wrapping_mul(0x9e37_79b9_7f4a_7c15)
        ^ (j as u64).wrapping_mul(0xc2b2_ae3d_27d4_eb4f);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^= z >> 31;
    let u = |x: u64| (x & 0xffff_ffff) as f64 / 2_147_483_647.5 - 1.0;
    DVec2::new(u(z), u(z >> 32))
}

/// [`tessellate_chart`] with the lattice core triangulated directly (see
/// its doc). Returns false when the CDT or the refinement fails.
#[allow(clippy::too_many_arguments)]
fn tessellate_with_core(
    ring: &Ring2,
    ring_p: &[DVec3],
    p2: &[DVec2],
    tag: &[Option<(i64, i64)>],
    x3: &[(DVec3, DVec3)],
    core: &Core,
    map: &dyn Fn(DVec2) -> (DVec3, DVec3),
    target_m: f64,
    out: &mut Tess,
) -> bool {
    use spade::handles::FixedVertexHandle as V;
    let b = ring.len();
    let bu = b as u32;
    // CDT vertex `b + s` is interior point `sp[s]`; `local[k]` is the CDT
    // vertex of interior point `k` (MAX: core interior).
    let mut sp: Vec<u32> = Vec::with_capacity(p2.len() - core.interior_count);
    let mut local = vec![u32::MAX; p2.len()];
    for (k, l) in local.iter_mut().enumerate() {
        if !core.interior[k] {
            *l = bu + sp.len() as u32;
            sp.push(k as u32);
        }
    }
    if tessellate_band(
        ring, ring_p, p2, tag, x3, core, map, target_m, &sp, &mut local, out,
    ) {
        return true;
    }
    out.reset();
    for (k, l) in local.iter_mut().enumerate() {
        if core.interior[k] {
            *l = u32::MAX;
        }
    }
    // Three helper vertices far outside first (CDT vertices 0..3), so that
    // no point is inserted outside the hull: the ring's collinear points,
    // inserted one by one outside it, sent most of their `incircle` tests
    // to the exact fallback. Faces at the helpers are outside the ring and
    // never kept; inside the ring (constrained) the triangulation is the
    // same.
    const FIRST: u32 = 3;
    let (lo, hi) = ring
        .p
        .iter()
        .fold((DVec2::INFINITY, DVec2::NEG_INFINITY), |(l, u), p| {
            (l.min(*p), u.max(*p))
        });
    let (c, r) = ((lo + hi) * 0.5, (hi - lo).max_element() + 1.0);
    let nv = (FIRST as usize + b + sp.len()) * 2;
    let mut cdt =
        ConstrainedDelaunayTriangulation::<Point2<f64>>::with_capacity(nv, 3 * nv, 2 * nv);
    for d in [
        DVec2::new(0.0, 8.0),
        DVec2::new(-6.928, -4.0),
        DVec2::new(6.928, -4.0),
    ] {
        let p = c + d * r;
        if cdt.insert(Point2::new(p.x, p.y)).is_err() {
            return false;
        }
    }
    for p in &ring.p {
        if cdt.insert(Point2::new(p.x, p.y)).is_err() {
            return false;
        }
    }
    let h = core.frame.h;
    for &k in &sp {
        let mut p = p2[k as usize];
        let (i, j) = tag[k as usize].unwrap_or((k as i64, 1 << 40));
        p += jitter(i, j) * (JITTER * h);
        if cdt.insert(Point2::new(p.x, p.y)).is_err() {
            return false;
        }
        let (x, n) = x3[k as usize];
        out.interior_p.push(x);
        out.interior_n.push(n);
    }
    if cdt.num_vertices() != FIRST as usize + b + sp.len() {
        return false;
    }
    let vid = |i: u32| V::from_index((i + FIRST) as usize);
    for r in 0..bu {
        if cdt.try_add_constraint(vid(r), vid((r + 1) % bu)).len() != 1 {
            return false;
        }
    }
    // The core's border: edges with a core cell on exactly one side.
    for (k, t) in tag.iter().enumerate() {
        if t.is_none() || core.interior[k] {
            continue;
        }
        for d in 0..3 {
            let m = core.nb[k][d];
            if m == u32::MAX {
                continue;
            }
            let left = core.cell_core(k as u32, d);
            let right = core.cell_core(k as u32, (d + 5) % 6);
            if left != right {
                let (x, y) = (local[k], local[m as usize]);
                if x == u32::MAX || y == u32::MAX {
                    return false;
                }
                if cdt.try_add_constraint(vid(x), vid(y)).len() != 1 {
                    return false;
                }
            }
        }
    }
    let n_sp = sp.len() as u32;
    let lattice_of = |v: u32| -> Option<(u32, (i64, i64))> {
        if v < bu || v >= bu + n_sp {
            return None;
        }
        let k = sp[(v - bu) as usize];
        tag[k as usize].map(|t| (k, t))
    };
    let skip = |i: u32, j: u32| {
        if j < bu {
            return ring.same_side(i, j) || !ring.chord_inside(i, j);
        }
        let (Some((ki, _)), Some((kj, _))) = (lattice_of(i), lattice_of(j)) else {
            return false;
        };
        match core.core_edge(ki, kj) {
            Some(e) => e,
            None => core.core_at((p2[ki as usize] + p2[kj as usize]) * 0.5),
        }
    };
    let mut add = |m: DVec2, out: &mut Tess| {
        let (x, n) = map(m);
        out.interior_p.push(x);
        out.interior_n.push(n);
    };
    let keep = |v: [u32; 3]| {
        let l = v.map(lattice_of);
        if let [Some(a), Some(c), Some(d)] = l {
            let m = (p2[a.0 as usize] + p2[c.0 as usize] + p2[d.0 as usize]) / 3.0;
            return !core.core_at(m);
        }
        v.iter().any(|&i| i >= bu) || ring.face_inside(v)
    };
    if !refine(
        b,
        ring_p,
        target_m,
        &mut cdt,
        &skip,
        &mut add,
        &keep,
        (core.interior_count, core.cells.len()),
        FIRST,
        out,
    ) {
        return false;
    }
    append_core(b, x3, core, &[], &mut local, out);
    true
}

/// The core's inner points after the band's (and its refinement's), then
/// its cells.
///
/// `gone` (empty, or one flag per interior point) marks the points of
/// core components that went to the band: their cells are left out.
fn append_core(
    b: usize,
    x3: &[(DVec3, DVec3)],
    core: &Core,
    gone: &[bool],
    local: &mut [u32],
    out: &mut Tess,
) {
    let gone_at = |k: usize| gone.get(k).copied().unwrap_or(false);
    for (k, l) in local.iter_mut().enumerate() {
        if core.interior[k] && !gone_at(k) {
            *l = (b + out.interior_p.len()) as u32;
            let (x, n) = x3[k];
            out.interior_p.push(x);
            out.interior_n.push(n);
        }
    }
    out.triangles.extend(
        core.cells
            .iter()
            .filter(|c| !gone_at(c[0] as usize))
            .map(|c| c.map(|k| local[k as usize])),
    );
}

/// [`tessellate_with_core`]'s band (the points outside the core and on
/// its border) triangulated by [`Band`]: the ring and the core's border
/// zipped, the other points inserted, then the refinement of
/// [`crate::tessellate::refine`] (longest mapped chord first, ties by
/// vertex ids). The same constrained Delaunay triangulation as the CDT
/// path up to co-circular ties. False (and the CDT path runs) when the
/// core's border is not one simple loop or a [`Band`] step fails.
#[allow(clippy::too_many_arguments)]
fn tessellate_band(
    ring: &Ring2,
    ring_p: &[DVec3],
    p2: &[DVec2],
    tag: &[Option<(i64, i64)>],
    x3: &[(DVec3, DVec3)],
    core: &Core,
    map: &dyn Fn(DVec2) -> (DVec3, DVec3),
    target_m: f64,
    sp: &[u32],
    local: &mut [u32],
    out: &mut Tess,
) -> bool {
    let b = ring.len();
    let bu = b as u32;
    let h = core.frame.h;
    let mut pos: Vec<DVec2> = Vec::with_capacity(b + 2 * sp.len() + 16);
    pos.extend_from_slice(&ring.p);
    // The core's border, counter-clockwise around the core (an edge with
    // a core cell on its left only), traced as the band's boundary: at a
    // point where the core touches itself (two border edges out), the
    // edge out after the band's fan around it, so the loop visits it
    // twice without crossing itself.
    let core_cell = |k: u32, c: usize| core.mask[k as usize] & (1 << (c % 6)) != 0;
    let mut n_out = 0usize;
    let mut first = (u32::MAX, 0usize);
    for (s, &k) in sp.iter().enumerate() {
        let mut p = p2[k as usize];
        let t = tag[k as usize];
        let (i, j) = t.unwrap_or((k as i64, 1 << 40));
        p += jitter(i, j) * (JITTER * h);
        pos.push(p);
        if t.is_none() {
            continue;
        }
        for d in 0..6 {
            if core_cell(k, d) && !core_cell(k, d + 5) {
                n_out += 1;
                if first.0 == u32::MAX {
                    first = (s as u32, d);
                }
            }
        }
    }
    if n_out < 3 {
        return false;
    }
    // Every loop; `seen[s]` bit `f`: border edge `f` out of `sp[s]` traced.
    let mut seen = vec![0u8; sp.len()];
    let mut loops: Vec<Vec<u32>> = Vec::new();
    let mut traced = 0usize;
    let mut start = first;
    loop {
        let mut lp: Vec<u32> = Vec::new();
        let (mut s, mut f) = start;
        loop {
            let k = sp[s as usize];
            lp.push(bu + s);
            seen[s as usize] |= 1 << f;
            traced += 1;
            let w = core.nb[k as usize][f];
            let lw = local[w as usize];
            if lw == u32::MAX || traced > n_out {
                return false;
            }
            // At w, the edge back to k has direction f + 3 and the band's
            // cell on its left; the band's fan runs counter-clockwise from
            // there to the first core cell, whose first edge is the next
            // border edge.
            let mut c = f + 3;
            let mut steps = 0;
            while !core_cell(w, c) {
                c += 1;
                steps += 1;
                if steps > 6 {
                    return false;
                }
            }
            s = lw - bu;
            f = c % 6;
            if (s, f) == start {
                break;
            }
        }
        loops.push(lp);
        if traced == n_out {
            break;
        }
        // The next untraced border edge.
        let mut next = None;
        'find: for (s, &k) in sp.iter().enumerate() {
            if tag[k as usize].is_none() {
                continue;
            }
            for d in 0..6 {
                if core_cell(k, d) && !core_cell(k, d + 5) && seen[s] & (1 << d) == 0 {
                    next = Some((s as u32, d));
                    break 'find;
                }
            }
        }
        match next {
            Some(st) => start = st,
            None => return false,
        }
    }
    // Several loops: the core's components other than the one with the
    // largest loop go to the band (their points inserted like the
    // others); a hole in the core (a clockwise loop) is not handled.
    let area = |lp: &[u32]| -> f64 {
        let n = lp.len();
        (0..n)
            .map(|a| pos[lp[a] as usize].perp_dot(pos[lp[(a + 1) % n] as usize]))
            .sum::<f64>()
    };
    let mut main = 0;
    let mut best = f64::NEG_INFINITY;
    let mut hole = vec![false; loops.len()];
    for (li, lp) in loops.iter().enumerate() {
        let a = area(lp);
        if a == 0.0 || a.is_nan() {
            return false;
        }
        hole[li] = a < 0.0;
        if a > best {
            best = a;
            main = li;
        }
    }
    if hole[main] {
        return false;
    }
    // Interior points of the demoted components, band vertices after sp.
    let mut demoted: Vec<u32> = Vec::new();
    let mut gone = vec![false; if loops.len() > 1 { p2.len() } else { 0 }];
    if loops.len() > 1 {
        let mut queue: Vec<u32> = Vec::new();
        for (li, lp) in loops.iter().enumerate() {
            if li == main || hole[li] {
                continue;
            }
            for &v in lp {
                let k = sp[(v - bu) as usize];
                if !gone[k as usize] {
                    gone[k as usize] = true;
                    queue.push(k);
                }
            }
        }
        while let Some(k) = queue.pop() {
            let m = core.mask[k as usize];
            for d in 0..6 {
                // Edge d borders cells d and d - 1.
                if m & (1 << d) != 0 || m & (1 << ((d + 5) % 6)) != 0 {
                    let w = core.nb[k as usize][d];
                    if w != u32::MAX && !gone[w as usize] {
                        gone[w as usize] = true;
                        queue.push(w);
                    }
                }
            }
        }
        for k in 0..p2.len() {
            if gone[k] && core.interior[k] {
                local[k] = bu + (sp.len() + demoted.len()) as u32;
                demoted.push(k as u32);
                let (i, j) = tag[k].unwrap_or((k as i64, 1 << 40));
                pos.push(p2[k] + jitter(i, j) * (JITTER * h));
            }
        }
    }
    let inner = &loops[main];
    let outer: Vec<u32> = (0..bu).collect();
    // Holes of the main component (a clockwise loop whose points did not
    // go to the band with a demoted component): triangulated by ears.
    let holes: Vec<&[u32]> = loops
        .iter()
        .enumerate()
        .filter(|&(li, lp)| {
            hole[li]
                && !lp
                    .iter()
                    .any(|&v| gone.get(sp[(v - bu) as usize] as usize) == Some(&true))
        })
        .map(|(_, lp)| &lp[..])
        .collect();
    let Some(mut band) = Band::new(pos, &outer, inner, &holes) else {
        return false;
    };
    let mut last = u32::MAX;
    for (s, &k) in sp.iter().chain(demoted.iter()).enumerate() {
        let (x, n) = x3[k as usize];
        out.interior_p.push(x);
        out.interior_n.push(n);
        let v = bu + s as u32;
        if band.has(v) {
            continue;
        }
        let mut near = last;
        if tag[k as usize].is_some() {
            for &m in &core.nb[k as usize] {
                if m != u32::MAX {
                    let lm = local[m as usize];
                    if lm != u32::MAX && band.has(lm) {
                        near = lm;
                        break;
                    }
                }
            }
        }
        if !band.insert(v, near) {
            return false;
        }
        last = v;
    }
    let cap = 8 * (3 + b + sp.len() + core.interior_count) + 64;
    let mut add = |m: DVec2, out: &mut Tess| {
        let (x, n) = map(m);
        out.interior_p.push(x);
        out.interior_n.push(n);
    };
    if !band.refine(b, ring_p, target_m, cap, out, &mut add) {
        return false;
    }
    let kept_cells = if gone.is_empty() {
        core.cells.len()
    } else {
        core.cells.iter().filter(|c| !gone[c[0] as usize]).count()
    };
    let interior = band.p.len() - b + core.interior_count - demoted.len();
    if band.tri.len() + kept_cells != b + 2 * interior - 2 {
        return false;
    }
    out.triangles.extend_from_slice(&band.tri);
    append_core(b, x3, core, &gone, local, out);
    true
}

/// The fallback of a chart whose triangulation failed: a fan of the ring
/// from ring point 0 (`B - 2` triangles; conforming, but its edges are not
/// bounded).
pub fn fan(b: usize, out: &mut Tess) {
    out.reset();
    out.zipped = true;
    for r in 1..b.saturating_sub(1) as u32 {
        out.triangles.push([0, r, r + 1]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn segments_meet_detects_crossing_and_touching() {
        let p = |x: f64, y: f64| DVec2::new(x, y);
        assert!(segments_meet(p(0., 0.), p(2., 2.), p(0., 2.), p(2., 0.)));
        assert!(segments_meet(p(0., 0.), p(2., 0.), p(1., 0.), p(1., 3.)));
        assert!(!segments_meet(p(0., 0.), p(1., 0.), p(2., 0.), p(3., 1.)));
    }

    #[test]
    fn cell_at_finds_the_lattice_cell_around_a_point() {
        let u = DVec2::new(0.6, 0.8);
        let fr = LatticeFrame {
            o: DVec2::new(0.3, -0.2),
            u,
            v: DVec2::new(-u.y, u.x),
            h: 0.9,
            dy: APEX * 0.9,
            yf: 0.17,
            xs: 0.05,
        };
        let at = |(i, j): (i64, i64)| {
            fr.o + fr.u * (fr.shift(j) + i as f64 * fr.h) + fr.v * (fr.yf + j as f64 * fr.dy)
        };
        let mut s = 7u64;
        for _ in 0..2000 {
            s = s.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1);
            let x = ((s >> 33) as f64 / (1u64 << 31) as f64 - 0.5) * 20.0;
            s = s.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1);
            let y = ((s >> 33) as f64 / (1u64 << 31) as f64 - 0.5) * 20.0;
            let p = DVec2::new(x, y);
            let c = fr.cell_at(p).map(at);
            // Counter-clockwise, equilateral, and containing p.
            let a2 = (c[1] - c[0]).perp_dot(c[2] - c[0]);
            assert!((a2 - 2.0 * 0.25 * 3f64.sqrt() * 0.81).abs() < 1e-9, "{a2}");
            for k in 0..3 {
                let (a, b) = (c[k], c[(k + 1) % 3]);
                assert!((b - a).perp_dot(p - a) >= -1e-9, "{p:?} outside {c:?}");
            }
        }
        // Each cell's corners 1 and 2 are consecutive neighbours of corner 0.
        for (i, j) in [(0, 0), (3, 1), (-2, -1), (5, -4)] {
            let nb = lattice_neighbours(i, j);
            for d in 0..6 {
                let (a, b) = (at(nb[d]), at(nb[(d + 1) % 6]));
                assert!((a - at((i, j))).length() - 0.9 < 1e-9);
                assert!((a.distance(b) - 0.9).abs() < 1e-9);
            }
        }
    }

    #[test]
    fn ring_sides_and_chords_of_a_square() {
        // Two triangles of a unit square (4 x 4 target lengths), counts 4.
        let dom = Domain {
            q: vec![
                [DVec2::ZERO, DVec2::new(4.0, 0.0), DVec2::new(4.0, 4.0)],
                [DVec2::ZERO, DVec2::new(4.0, 4.0), DVec2::new(0.0, 4.0)],
            ],
            sides: vec![
                Side { lt: 0, k: 0 },
                Side { lt: 0, k: 1 },
                Side { lt: 1, k: 1 },
                Side { lt: 1, k: 2 },
            ],
            grid: Buckets::new(
                DVec2::ZERO,
                DVec2::splat(4.0),
                1.0,
                8,
                &[
                    (DVec2::ZERO, DVec2::splat(4.0)),
                    (DVec2::ZERO, DVec2::splat(4.0)),
                ],
            ),
        };
        let ring = Ring2::new(&dom, &[4, 4, 4, 4]);
        assert_eq!(ring.len(), 16);
        assert!(ring.same_side(0, 4));
        assert!(ring.same_side(0, 15));
        assert!(!ring.same_side(3, 5));
        assert!(ring.chord_inside(2, 6));
        assert!(ring.chord_inside(6, 2));
        let mut n = 0;
        interior_points(&ring, 0.99, &|p| dom.inside(p, 1e-9), |p| {
            assert!(p.x > 0.0 && p.x < 4.0 && p.y > 0.0 && p.y < 4.0);
            n += 1;
        });
        assert!(n > 4, "{n}");
    }
}

#[cfg(test)]
mod mesh_tests {
    use super::*;
    use crate::normals::{edge_data, prepare, NormalSource};
    use crate::{subdivide, Scheme, SubdivOptions};
    use glam::Vec3;
    use uts_mesh::{procedural, Edges, Mesh};

    /// A small deterministic generator (the tests' only randomness).
    fn lcg(state: &mut u64) -> f32 {
        *state = state
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        ((*state >> 40) as f32) / (1u64 << 24) as f32
    }

    /// Subdivides with and without charts; checks the invariants of both
    /// and returns (ratio with charts, ratio without, chart triangles).
    fn run(m: &Mesh, lmax: f64) -> (f64, f64, u64) {
        let si = Edges::build(m).summary(m);
        let mut ratios = [0.0; 2];
        let mut in_charts = 0;
        for (i, lim) in [
            ChartLimits::default(),
            ChartLimits {
                max_tris: 1,
                ..ChartLimits::default()
            },
        ]
        .into_iter()
        .enumerate()
        {
            let opts = SubdivOptions::new(lmax)
                .with_scheme(Scheme::Arc)
                .with_chart_limits(lim);
            let r = subdivide(m, &opts, None).unwrap();
            let out = &r.mesh;
            let so = Edges::build(out).summary(out);
            assert!(r.report.output.longest_edge_m <= lmax, "chord over Lmax");
            assert_eq!(r.report.predicted_triangles, r.report.output_triangles);
            assert_eq!(r.report.zipped_triangles, 0);
            assert_eq!(so.non_manifold_edges, 0);
            assert_eq!(so.boundary_edges == 0, si.boundary_edges == 0);
            assert_eq!(so.boundary_loops, si.boundary_loops);
            assert_eq!(so.components, si.components);
            // Every vertex is used (no stray edge points inside charts).
            let mut used = vec![false; out.positions.len()];
            for t in &out.triangles {
                for &v in t {
                    used[v as usize] = true;
                }
            }
            let unused: Vec<usize> = (0..used.len()).filter(|&v| !used[v]).collect();
            assert!(
                unused.is_empty(),
                "pass {i}: {} unreferenced output vertices of {} (input {}), first {:?}",
                unused.len(),
                used.len(),
                m.positions.len(),
                &unused[..unused.len().min(8)]
            );
            ratios[i] = r.report.output.ratio_to_ideal;
            if i == 0 {
                in_charts = r.report.chart_triangles;
            }
        }
        (ratios[0], ratios[1], in_charts)
    }

    /// A flat grid of uneven (jittered) triangles about 3 Lmax wide, eight
    /// jitters: charts cover it, every output conforms within Lmax, and the
    /// count comes near the lattice's. Measured 1.26-1.52, median 1.41
    /// (1.88-1.90 without charts): the lattice itself gives 1.02; the rest
    /// is the refinement where it meets the chart borders (staircases of
    /// grid edges) and the boundary, which depends on the lattice's phase
    /// along them.
    #[test]
    fn uneven_flat_grid_tessellates_near_the_lattice() {
        let mut ratios = Vec::new();
        for seed in 1..=8u64 {
            let mut m = procedural::grid(16, 16, 1.0);
            let mut s = seed.wrapping_mul(0x9e37_79b9_7f4a_7c15);
            for p in m.positions.iter_mut() {
                if p.x > 0.0 && p.x < 16.0 && p.y > 0.0 && p.y < 16.0 {
                    p.x += 0.4 * (lcg(&mut s) - 0.5);
                    p.y += 0.4 * (lcg(&mut s) - 0.5);
                }
            }
            let (with, without, in_charts) = run(&m, 0.33);
            assert!(
                in_charts as usize >= m.triangles.len() * 9 / 10,
                "{in_charts}"
            );
            assert!(with < 1.7, "ratio {with} (without charts {without})");
            assert!(with < without - 0.2, "ratio {with} against {without}");
            ratios.push(with);
        }
        ratios.sort_by(f64::total_cmp);
        eprintln!("flat grid ratios with charts: {ratios:?}");
        assert!(ratios[4] < 1.5, "median ratio {} ({ratios:?})", ratios[4]);
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig::with_cases(4))]
        /// A sphere of very uneven triangles (jittered icosphere vertices,
        /// exact normals): closed in, closed out, near the lattice.
        #[test]
        fn uneven_sphere_tessellates_near_the_lattice(seed in 1u64..u64::MAX) {
            let mut m = procedural::icosphere(3);
            let mut s = seed;
            for p in m.positions.iter_mut() {
                let d = Vec3::new(lcg(&mut s) - 0.5, lcg(&mut s) - 0.5, lcg(&mut s) - 0.5);
                *p = (*p + d * 0.08).normalize();
            }
            m.normals = Some(m.positions.clone());
            let (with, without, in_charts) = run(&m, 0.05);
            proptest::prop_assert!(in_charts as usize >= m.triangles.len() / 2, "{in_charts}");
            // Measured about 1.59 (1.81 without charts): the 20° cone
            // keeps charts to about 350 ideal triangles on this sphere.
            proptest::prop_assert!(with < 1.7, "ratio {with} (without charts {without})");
            proptest::prop_assert!(with < without - 0.15, "ratio {with} against {without}");
        }
    }

    /// A cube whose faces are `n` x `n` grids (two triangles per square),
    /// outward, without normals (computed: its edges are creases).
    fn gridded_cube(n: u32) -> Mesh {
        let mut pos = Vec::new();
        let mut tris = Vec::new();
        for a in 0..3 {
            for sgn in [-1.0f32, 1.0] {
                let base = pos.len() as u32;
                for j in 0..=n {
                    for i in 0..=n {
                        let mut p = [0.0f32; 3];
                        p[a] = sgn;
                        p[(a + 1) % 3] = -1.0 + 2.0 * i as f32 / n as f32;
                        p[(a + 2) % 3] = -1.0 + 2.0 * j as f32 / n as f32;
                        pos.push(Vec3::from(p));
                    }
                }
                let id = |i: u32, j: u32| base + j * (n + 1) + i;
                for j in 0..n {
                    for i in 0..n {
                        let (q0, q1, q2, q3) =
                            (id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1));
                        if sgn > 0.0 {
                            tris.push([q0, q1, q2]);
                            tris.push([q0, q2, q3]);
                        } else {
                            tris.push([q0, q2, q1]);
                            tris.push([q0, q3, q2]);
                        }
                    }
                }
            }
        }
        Mesh::new(pos, tris)
    }

    #[test]
    fn a_chart_never_crosses_a_crease() {
        let m = gridded_cube(6);
        let prep = prepare(&m, NormalSource::Auto, 40f64.to_radians());
        assert_eq!(prep.stats.crease_edges, 12 * 6);
        let target = 0.1;
        // A cone wide enough to reach over the 90° creases if they were
        // not borders.
        let lim = ChartLimits {
            cone_rad: 100f64.to_radians(),
            ..ChartLimits::default()
        };
        let charts = grow(&prep, target, lim);
        let mut multi = 0;
        for c in 0..charts.len() {
            let ch = charts.chart(c);
            multi += (ch.len() > 1) as usize;
            let normal = |t: u32| {
                let [a, b, c] = prep.mesh.triangles[t as usize].map(|i| prep.positions[i as usize]);
                (b - a).cross(c - a).normalize()
            };
            let n0 = normal(ch[0]);
            for &t in ch {
                assert!(normal(t).dot(n0) > 1.0 - 1e-9, "chart {c} crosses a crease");
            }
        }
        assert!(multi >= 6, "{multi} charts of several triangles");
        for (e, &inside) in charts.interior_edge.iter().enumerate() {
            let d = edge_data(&prep, e);
            assert!(!(inside && d.split()), "crease edge {e} inside a chart");
        }
        // And the subdivision is closed and within Lmax.
        let opts = SubdivOptions::new(0.1).with_crease_angle_rad(40f64.to_radians());
        let r = subdivide(&m, &opts, None).unwrap();
        assert!(r.report.charts >= 6);
        assert!(r.report.output.longest_edge_m <= 0.1);
        assert_eq!(r.report.output.edges.boundary_edges, 0);
        assert_eq!(r.report.output.edges.non_manifold_edges, 0);
    }
}
