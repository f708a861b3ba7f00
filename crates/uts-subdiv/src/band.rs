//! A chart's *band*: the annulus between its boundary ring and the border
//! of its lattice core ([`crate::chart`]), triangulated without a general
//! constrained Delaunay triangulation.
//!
//! The two loops are first *zipped* (one triangle per loop segment, each
//! step advancing on the loop whose new diagonal is shorter, among those
//! that keep the triangle counter-clockwise); every triangle positive and
//! both loops simple make the zip a valid triangulation of the annulus
//! (the covering has degree one). Lawson flips (exact `incircle`, the loop
//! segments never flipped) then make it the constrained Delaunay
//! triangulation of the loops, the other band points go in one by one
//! (located by a walk from a neighbour, then split and legalised), and the
//! refinement splits interior edges at their midpoints. The loops' edges
//! are the only constraints, so a plain triangle array with neighbour
//! links suffices: no locate for the refinement (the split edge is known)
//! and no constraint bookkeeping. Anything unexpected (a zip step with no
//! positive triangle, a point on a loop edge or outside every triangle)
//! returns failure and the caller uses the general CDT.

use glam::{DVec2, DVec3};

use crate::tessellate::Tess;
use robust::{incircle, orient2d, Coord};

const NONE: u32 = u32::MAX;

#[inline]
fn c(p: DVec2) -> Coord<f64> {
    Coord { x: p.x, y: p.y }
}

/// The triangulated band. Vertex ids index `p`; a vertex is in the
/// triangulation once `vtri` names a triangle of it.
pub(crate) struct Band {
    /// 2D positions by vertex id (including points not yet inserted).
    pub p: Vec<DVec2>,
    /// Triangles, counter-clockwise.
    pub tri: Vec<[u32; 3]>,
    /// Neighbour across edge `k` (`v[k]` → `v[k + 1]`), NONE on a loop.
    nbr: Vec<[u32; 3]>,
    /// One triangle of each vertex (NONE: not inserted).
    vtri: Vec<u32>,
    stack: Vec<(u32, u8)>,
}

impl Band {
    /// Zips `outer` (counter-clockwise, the band on its left) and `inner`
    /// (counter-clockwise around the hole, the band on its right) and
    /// makes the result Delaunay; None when a zip step fails.
    pub fn new(p: Vec<DVec2>, outer: &[u32], inner: &[u32], holes: &[&[u32]]) -> Option<Band> {
        let (nb, nm) = (outer.len(), inner.len());
        if nb < 3 || nm < 3 {
            return None;
        }
        let nv = p.len();
        let mut band = Band {
            p,
            tri: Vec::with_capacity(3 * nv),
            nbr: Vec::with_capacity(3 * nv),
            vtri: vec![NONE; nv],
            stack: Vec::new(),
        };
        let mut ears: Vec<[u32; 3]> = Vec::new();
        let (mut inner_c, mut outer_c) = (inner.to_vec(), outer.to_vec());
        let mut xs: Vec<(f64, u32)> = Vec::new();
        // For each zip triangle, the index of its edge to the next one.
        let mut next_edge: Vec<u8> = Vec::with_capacity(nb + nm);
        // A zip from a few starting points on the outer loop; where none
        // works, the loops' sharp corners are clipped first (a notch of
        // the core, a spike of the ring), then every convex corner with
        // an empty ear (an arm of the chart without core).
        for pass in 0..3 {
            if pass > 0 {
                if xs.is_empty() {
                    xs = outer
                        .iter()
                        .chain(inner)
                        .map(|&v| (band.p[v as usize].x, v))
                        .collect();
                    xs.sort_unstable_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
                }
                let min_cos = if pass == 1 { -0.5 } else { -1.0 };
                inner_c = band.clip_ears(&inner_c, false, min_cos, &xs, &mut ears);
                outer_c = band.clip_ears(&outer_c, true, min_cos, &xs, &mut ears);
            }
            let (oc, ic) = (&outer_c[..], &inner_c[..]);
            let nb = oc.len();
            if nb < 3 || ic.len() < 3 {
                return None;
            }
            // More tries (the balanced rule, other starts) in later passes.
            let tries: &[(bool, usize)] = match pass {
                0 => &[(false, 0)],
                1 => &[(false, 0), (false, nb / 2), (true, 0)],
                _ => &[
                    (false, 0),
                    (false, nb / 3),
                    (false, (2 * nb) / 3),
                    (true, 0),
                    (true, nb / 3),
                    (true, (2 * nb) / 3),
                ],
            };
            let zipped = tries
                .iter()
                .any(|&(bal, off)| band.zip(oc, ic, off, bal, &mut next_edge));
            if zipped {
                break;
            }
            if pass == 2 {
                return None;
            }
        }
        // Holes of the core (the band on the loop's right, inside it): ear
        // clipping to the last triangle.
        for h in holes {
            let mut xh: Vec<(f64, u32)> = h.iter().map(|&v| (band.p[v as usize].x, v)).collect();
            xh.sort_unstable_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
            let left = band.clip_ears(h, false, -1.0, &xh, &mut ears);
            let [a, b, d] = left[..] else {
                return None;
            };
            let t = [a, d, b];
            let q = t.map(|v| c(band.p[v as usize]));
            if orient2d(q[0], q[1], q[2]) <= 0.0 {
                return None;
            }
            ears.push(t);
        }
        let nt = band.tri.len() + ears.len();
        band.nbr = vec![[NONE; 3]; nt];
        if ears.is_empty() {
            // The zip alone: a cycle of triangles.
            for (t, &e) in next_edge.iter().enumerate().take(nt) {
                let u = (t + 1) % nt;
                band.nbr[t][e as usize] = u as u32;
                band.nbr[u][2] = t as u32;
            }
        } else {
            band.tri.extend_from_slice(&ears);
            band.link_by_sort()?;
        }
        for t in 0..nt {
            band.touch(t as u32);
        }
        band.flip_to_delaunay().then_some(())?;
        Some(band)
    }

    /// Clips the sharp corners of loop `inner` (the band on its left when
    /// `left_side`, else on its right) that point into the band (angle
    /// with a cosine over `min_cos`, no loop vertex (`xs`: all, by x) in the ear):
    /// each ear goes to `ears` (counter-clockwise) and its tip leaves the
    /// loop. Returns the loop left.
    fn clip_ears(
        &self,
        inner: &[u32],
        left_side: bool,
        min_cos: f64,
        xs: &[(f64, u32)],
        ears: &mut Vec<[u32; 3]>,
    ) -> Vec<u32> {
        let m = inner.len();
        let mut prev: Vec<u32> = (0..m as u32)
            .map(|i| (i + m as u32 - 1) % m as u32)
            .collect();
        let mut next: Vec<u32> = (0..m as u32).map(|i| (i + 1) % m as u32).collect();
        let mut alive = vec![true; m];
        let mut left = m;
        let pos = |x: u32| self.p[inner[x as usize] as usize];
        let sharp = |a: u32, b: u32, d: u32| {
            let (pa, pb, pc) = (pos(a), pos(b), pos(d));
            let o = orient2d(c(pa), c(pb), c(pc));
            (pa - pb).dot(pc - pb) > min_cos * (pa - pb).length() * (pc - pb).length()
                && if left_side { o > 0.0 } else { o < 0.0 }
        };
        let mut work: Vec<u32> = (0..m as u32)
            .filter(|&b| sharp(prev[b as usize], b, next[b as usize]))
            .collect();
        while let Some(b) = work.pop() {
            if !alive[b as usize] || left <= 3 {
                continue;
            }
            let (a, cc) = (prev[b as usize], next[b as usize]);
            if !sharp(a, b, cc) {
                continue;
            }
            let ids = if left_side {
                [inner[a as usize], inner[b as usize], inner[cc as usize]]
            } else {
                [inner[a as usize], inner[cc as usize], inner[b as usize]]
            };
            let tri = ids.map(|v| self.p[v as usize]);
            let lo = tri[0].min(tri[1]).min(tri[2]);
            let hi = tri[0].max(tri[1]).max(tri[2]);
            let inside = |v: u32| {
                if ids.contains(&v) {
                    return false;
                }
                let q = self.p[v as usize];
                if q.y < lo.y || q.y > hi.y {
                    return false;
                }
                (0..3).all(|k| orient2d(c(tri[k]), c(tri[(k + 1) % 3]), c(q)) >= 0.0)
            };
            let from = xs.partition_point(|e| e.0 < lo.x);
            let blocked = xs[from..]
                .iter()
                .take_while(|e| e.0 <= hi.x)
                .any(|e| inside(e.1));
            if blocked {
                continue;
            }
            ears.push(ids);
            alive[b as usize] = false;
            left -= 1;
            next[a as usize] = cc;
            prev[cc as usize] = a;
            work.push(a);
            work.push(cc);
        }
        let Some(start) = (0..m).find(|&x| alive[x]) else {
            return Vec::new();
        };
        let mut out = Vec::with_capacity(left);
        let mut x = start as u32;
        loop {
            out.push(inner[x as usize]);
            x = next[x as usize];
            if x as usize == start || out.len() > left {
                break;
            }
        }
        out
    }

    /// The zip from outer vertex `off` and its nearest inner vertex, into
    /// `tri` (cleared) and `next_edge`; false when a step has no
    /// counter-clockwise triangle. Where both are, the one whose
    /// circumcircle leaves out the other's new vertex (the Delaunay merge
    /// rule).
    fn zip(
        &mut self,
        outer: &[u32],
        inner: &[u32],
        off: usize,
        balanced: bool,
        next_edge: &mut Vec<u8>,
    ) -> bool {
        let (nb, nm) = (outer.len(), inner.len());
        self.tri.clear();
        next_edge.clear();
        let o0 = self.p[outer[off] as usize];
        let s = (0..nm)
            .min_by(|&a, &b| {
                o0.distance_squared(self.p[inner[a] as usize])
                    .total_cmp(&o0.distance_squared(self.p[inner[b] as usize]))
            })
            .unwrap_or(0);
        // Arc length along each loop from its start, as a share of the
        // loop's length: the zip advances on the loop that lags.
        let frac = |lp: &[u32], st: usize, out: &mut Vec<f64>| {
            out.clear();
            let n = lp.len();
            let mut acc = 0.0;
            out.push(0.0);
            for k in 0..n {
                let (a, b) = (lp[(st + k) % n], lp[(st + k + 1) % n]);
                acc += self.p[a as usize].distance(self.p[b as usize]);
                out.push(acc);
            }
            let inv = if acc > 0.0 { 1.0 / acc } else { 0.0 };
            for x in out.iter_mut() {
                *x *= inv;
            }
        };
        let (mut fo, mut fi) = (Vec::with_capacity(nb + 1), Vec::with_capacity(nm + 1));
        frac(outer, off, &mut fo);
        frac(inner, s, &mut fi);
        let (mut ci, mut cj) = (0usize, 0usize);
        while ci < nb || cj < nm {
            let o = outer[(off + ci) % nb];
            let i = inner[(s + cj) % nm];
            let on = outer[(off + ci + 1) % nb];
            let inn = inner[(s + cj + 1) % nm];
            let pos = |v: u32| c(self.p[v as usize]);
            let a_ok = ci < nb && orient2d(pos(o), pos(on), pos(i)) > 0.0;
            let b_ok = cj < nm && orient2d(pos(o), pos(inn), pos(i)) > 0.0;
            let take_a = match (a_ok, b_ok) {
                (true, true) => {
                    if balanced {
                        fo[ci + 1] - fi[cj] <= fi[cj + 1] - fo[ci]
                    } else {
                        incircle(pos(o), pos(on), pos(i), pos(inn)) <= 0.0
                    }
                }
                (true, false) => true,
                (false, true) => false,
                (false, false) => return false,
            };
            if take_a {
                self.tri.push([o, on, i]);
                next_edge.push(1);
                ci += 1;
            } else {
                self.tri.push([o, inn, i]);
                next_edge.push(0);
                cj += 1;
            }
        }
        true
    }

    /// The star of `outer` (counter-clockwise, convex where it matters)
    /// from vertex `centre` inside it, made Delaunay; None when a star
    /// triangle is not counter-clockwise.
    pub fn star(p: Vec<DVec2>, outer: &[u32], centre: u32) -> Option<Band> {
        let nb = outer.len();
        if nb < 3 {
            return None;
        }
        let nv = p.len();
        let mut band = Band {
            p,
            tri: Vec::with_capacity(3 * nv),
            nbr: vec![[NONE; 3]; nb],
            vtri: vec![NONE; nv],
            stack: Vec::new(),
        };
        let pc = c(band.p[centre as usize]);
        for i in 0..nb {
            let (o, on) = (outer[i], outer[(i + 1) % nb]);
            if orient2d(c(band.p[o as usize]), c(band.p[on as usize]), pc) <= 0.0 {
                return None;
            }
            band.tri.push([o, on, centre]);
        }
        for t in 0..nb {
            let u = (t + 1) % nb;
            band.nbr[t][1] = u as u32;
            band.nbr[u][2] = t as u32;
        }
        for t in 0..nb {
            band.touch(t as u32);
        }
        band.flip_to_delaunay().then_some(band)
    }

    /// Lawson flips of every interior edge to the constrained Delaunay
    /// triangulation; false when a (generous) flip budget runs out.
    fn flip_to_delaunay(&mut self) -> bool {
        let nt = self.tri.len();
        for t in 0..nt as u32 {
            for k in 0..3u8 {
                let n = self.nbr[t as usize][k as usize];
                if n != NONE && n > t {
                    self.stack.push((t, k));
                }
            }
        }
        let mut budget = 64 * nt + 1024;
        while let Some((t, k)) = self.stack.pop() {
            if budget == 0 {
                self.stack.clear();
                return false;
            }
            budget -= 1;
            if let Some((t, u)) = self.flip_if_illegal(t, k as usize) {
                self.stack.extend([(t, 0), (t, 2), (u, 0), (u, 1)]);
            }
        }
        true
    }

    /// The refinement of [`crate::tessellate`]: the longest interior edge
    /// whose mapped chord is over `target_m` (ties by vertex ids) gets its
    /// midpoint, one at a time, and only the new point's edges are
    /// measured next. Vertex `i < b` lies at `ring_p[i]` in 3D, the others
    /// at `out.interior_p[i - b]`; `add` appends a new point's data to
    /// `out` from its 2D position. False when more than `cap` points go
    /// in, a split fails, or an edge is left over the target.
    pub fn refine(
        &mut self,
        b: usize,
        ring_p: &[DVec3],
        target_m: f64,
        cap: usize,
        out: &mut Tess,
        add: &mut dyn FnMut(DVec2, &mut Tess),
    ) -> bool {
        use crate::tessellate::Long;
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
        self.interior_edges(|x, y| {
            let (i, j) = (x.min(y), x.max(y));
            let l = pos3(i, out).distance(pos3(j, out));
            if l > target_m {
                heap.push(Long(l, i, j));
            }
        });
        while let Some(Long(_, i, j)) = heap.pop() {
            let (v, m) = match self.split_edge(i, j) {
                Err(()) => return false,
                Ok(None) => continue,
                Ok(Some(vm)) => vm,
            };
            out.fixups += 1;
            if out.fixups > cap {
                return false;
            }
            add(m, out);
            let x = pos3(v, out);
            self.neighbours(v, |w| {
                let l = x.distance(pos3(w, out));
                if l > target_m {
                    heap.push(Long(l, v.min(w), v.max(w)));
                }
            });
        }
        // Every edge within the target (the heap saw every edge it made;
        // this guards the vertices with two fans).
        let mut long = false;
        self.interior_edges(|x, y| long |= pos3(x, out).distance(pos3(y, out)) > target_m);
        !long
    }

    /// Neighbour links from the triangles' vertex pairs (each interior
    /// edge in exactly two triangles); None when a pair is in more.
    fn link_by_sort(&mut self) -> Option<()> {
        let nt = self.tri.len();
        // Half-edges bucketed by their lower vertex (a counting sort),
        // then paired by the upper one within each bucket.
        let nv = self.p.len();
        let mut start = vec![0u32; nv + 1];
        for v in &self.tri {
            for k in 0..3 {
                start[v[k].min(v[(k + 1) % 3]) as usize + 1] += 1;
            }
        }
        for x in 0..nv {
            start[x + 1] += start[x];
        }
        let mut fill = start.clone();
        let mut half = vec![(0u32, 0u32); 3 * nt];
        for (t, v) in self.tri.iter().enumerate() {
            for k in 0..3 {
                let (a, b) = (v[k], v[(k + 1) % 3]);
                let slot = &mut fill[a.min(b) as usize];
                half[*slot as usize] = (a.max(b), (t as u32) << 2 | k as u32);
                *slot += 1;
            }
        }
        for x in 0..nv {
            let bucket = &half[start[x] as usize..start[x + 1] as usize];
            for (e, &(hi, id)) in bucket.iter().enumerate() {
                let mut same = bucket
                    .iter()
                    .enumerate()
                    .filter(|&(f, h)| f != e && h.0 == hi);
                let Some((_, &(_, other))) = same.next() else {
                    continue;
                };
                if same.next().is_some() {
                    return None;
                }
                self.nbr[(id >> 2) as usize][(id & 3) as usize] = other >> 2;
            }
        }
        Some(())
    }

    #[inline]
    fn touch(&mut self, t: u32) {
        for v in self.tri[t as usize] {
            self.vtri[v as usize] = t;
        }
    }

    /// True when vertex `v` is in the triangulation.
    #[inline]
    pub fn has(&self, v: u32) -> bool {
        self.vtri[v as usize] != NONE
    }

    /// Sets the back link of `x` that pointed to `old` to `new`.
    #[inline]
    fn relink(&mut self, x: u32, old: u32, new: u32) {
        if x == NONE {
            return;
        }
        let n = &mut self.nbr[x as usize];
        for e in n.iter_mut() {
            if *e == old {
                *e = new;
                return;
            }
        }
    }

    /// Flips edge `k` of `t` when the vertex across it lies inside `t`'s
    /// circumcircle; returns the two new triangles, `[a, d, c]` and
    /// `[d, b, c]` (`t` = `[a, b, c]` rotated so that the edge is `a b`).
    fn flip_if_illegal(&mut self, t: u32, k: usize) -> Option<(u32, u32)> {
        let u = self.nbr[t as usize][k];
        if u == NONE {
            return None;
        }
        let tv = self.tri[t as usize];
        let (a, b, cc) = (tv[k], tv[(k + 1) % 3], tv[(k + 2) % 3]);
        let uv = self.tri[u as usize];
        let m = (0..3).find(|&m| uv[m] == b && uv[(m + 1) % 3] == a)?;
        let d = uv[(m + 2) % 3];
        let pos = |v: u32| c(self.p[v as usize]);
        if incircle(pos(a), pos(b), pos(cc), pos(d)) <= 0.0 {
            return None;
        }
        let tn = self.nbr[t as usize];
        let un = self.nbr[u as usize];
        let (n_bc, n_ca) = (tn[(k + 1) % 3], tn[(k + 2) % 3]);
        let (n_ad, n_db) = (un[(m + 1) % 3], un[(m + 2) % 3]);
        self.tri[t as usize] = [a, d, cc];
        self.nbr[t as usize] = [n_ad, u, n_ca];
        self.tri[u as usize] = [d, b, cc];
        self.nbr[u as usize] = [n_db, n_bc, t];
        self.relink(n_ad, u, t);
        self.relink(n_bc, t, u);
        self.touch(t);
        self.touch(u);
        Some((t, u))
    }

    /// Legalises the edges on the stack (each opposite a new vertex at
    /// index 2 of its triangle).
    fn legalise(&mut self) {
        while let Some((t, k)) = self.stack.pop() {
            if let Some((t, u)) = self.flip_if_illegal(t, k as usize) {
                self.stack.push((t, 0));
                self.stack.push((u, 0));
            }
        }
    }

    /// The triangle holding `q` (and the edge it lies on, if any), by a
    /// walk from `t`, else by a scan.
    fn locate(&self, q: DVec2, mut t: u32) -> Option<(u32, Option<usize>)> {
        let qc = c(q);
        let pos = |v: u32| c(self.p[v as usize]);
        let limit = 4 * self.tri.len() + 16;
        'walk: for step in 0..limit {
            if t == NONE {
                break;
            }
            let v = self.tri[t as usize];
            let mut zero = None;
            let mut zeros = 0;
            let mut blocked = false;
            for e in 0..3 {
                let k = (e + step) % 3;
                let o = orient2d(pos(v[k]), pos(v[(k + 1) % 3]), qc);
                if o < 0.0 {
                    // Across a loop edge there is nothing: another edge
                    // that faces the point, if any.
                    let n = self.nbr[t as usize][k];
                    if n != NONE {
                        t = n;
                        continue 'walk;
                    }
                    blocked = true;
                }
                if o == 0.0 {
                    zero = Some(k);
                    zeros += 1;
                }
            }
            if blocked {
                break;
            }
            return (zeros < 2).then_some((t, zero));
        }
        // The walk left the band (across the hole or a concave corner).
        for (t, v) in self.tri.iter().enumerate() {
            let o = [0, 1, 2].map(|k| orient2d(pos(v[k]), pos(v[(k + 1) % 3]), qc));
            if o.iter().all(|&x| x >= 0.0) {
                let zeros = o.iter().filter(|&&x| x == 0.0).count();
                if zeros >= 2 {
                    return None;
                }
                return Some((t as u32, o.iter().position(|&x| x == 0.0)));
            }
        }
        None
    }

    /// Inserts vertex `v` (its position already in `p`), walking from a
    /// triangle of vertex `near` (or the last triangle); false when it
    /// lies on a loop edge or outside the band.
    pub fn insert(&mut self, v: u32, near: u32) -> bool {
        let start = if near != NONE && self.has(near) {
            self.vtri[near as usize]
        } else {
            (self.tri.len() - 1) as u32
        };
        let q = self.p[v as usize];
        let Some((t, on)) = self.locate(q, start) else {
            return false;
        };
        if let Some(k) = on {
            return self.split(t, k, v);
        }
        let [a, b, cc] = self.tri[t as usize];
        let [n_ab, n_bc, n_ca] = self.nbr[t as usize];
        let n1 = self.tri.len() as u32;
        let n2 = n1 + 1;
        self.tri[t as usize] = [a, b, v];
        self.nbr[t as usize] = [n_ab, n1, n2];
        self.tri.push([b, cc, v]);
        self.nbr.push([n_bc, n2, t]);
        self.tri.push([cc, a, v]);
        self.nbr.push([n_ca, t, n1]);
        self.relink(n_bc, t, n1);
        self.relink(n_ca, t, n2);
        self.touch(t);
        self.touch(n1);
        self.touch(n2);
        self.stack.extend([(t, 0), (n1, 0), (n2, 0)]);
        self.legalise();
        true
    }

    /// Splits interior edge `k` of `t` at vertex `v` (on it) and
    /// legalises; false on a loop edge.
    fn split(&mut self, t: u32, k: usize, v: u32) -> bool {
        let u = self.nbr[t as usize][k];
        if u == NONE {
            return false;
        }
        let tv = self.tri[t as usize];
        let (a, b, cc) = (tv[k], tv[(k + 1) % 3], tv[(k + 2) % 3]);
        let uv = self.tri[u as usize];
        let Some(m) = (0..3).find(|&m| uv[m] == b && uv[(m + 1) % 3] == a) else {
            return false;
        };
        let d = uv[(m + 2) % 3];
        let tn = self.nbr[t as usize];
        let un = self.nbr[u as usize];
        let (n_bc, n_ca) = (tn[(k + 1) % 3], tn[(k + 2) % 3]);
        let (n_ad, n_db) = (un[(m + 1) % 3], un[(m + 2) % 3]);
        let (t1, t3) = (t, u);
        let t2 = self.tri.len() as u32;
        let t4 = t2 + 1;
        self.tri[t1 as usize] = [cc, a, v];
        self.nbr[t1 as usize] = [n_ca, t3, t2];
        self.tri[t3 as usize] = [a, d, v];
        self.nbr[t3 as usize] = [n_ad, t4, t1];
        self.tri.push([b, cc, v]);
        self.nbr.push([n_bc, t1, t4]);
        self.tri.push([d, b, v]);
        self.nbr.push([n_db, t2, t3]);
        self.relink(n_bc, t, t2);
        self.relink(n_db, u, t4);
        for x in [t1, t2, t3, t4] {
            self.touch(x);
        }
        self.stack.extend([(t1, 0), (t2, 0), (t3, 0), (t4, 0)]);
        self.legalise();
        true
    }

    /// The triangle and edge index of edge `i` → `j` or `j` → `i` (looked
    /// for around both ends: a vertex where the core touches itself has
    /// two fans, of which [`Band::around`] sees one).
    fn find_edge(&self, i: u32, j: u32) -> Option<(u32, usize)> {
        let mut found = None;
        for (x, y) in [(i, j), (j, i)] {
            self.around(x, |t, k, w| {
                if w == y {
                    found = Some((t, k));
                    false
                } else {
                    true
                }
            });
            if found.is_some() {
                break;
            }
        }
        found
    }

    /// Calls `f(t, k, w)` for the vertices `w` joined to `v` (edge `k` of
    /// triangle `t` joins them), until it returns false.
    fn around(&self, v: u32, mut f: impl FnMut(u32, usize, u32) -> bool) {
        let t0 = self.vtri[v as usize];
        if t0 == NONE {
            return;
        }
        // Counter-clockwise: from t's edge v → x to the triangle across
        // the edge before v.
        let mut t = t0;
        loop {
            let tv = self.tri[t as usize];
            let p = (0..3).position(|x| tv[x] == v).unwrap_or(0);
            if !f(t, p, tv[(p + 1) % 3]) {
                return;
            }
            let n = self.nbr[t as usize][(p + 2) % 3];
            if n == NONE {
                // A loop vertex: the last neighbour, then the other way.
                if !f(t, (p + 2) % 3, tv[(p + 2) % 3]) {
                    return;
                }
                break;
            }
            t = n;
            if t == t0 {
                return;
            }
        }
        let mut t = t0;
        loop {
            let tv = self.tri[t as usize];
            let p = (0..3).position(|x| tv[x] == v).unwrap_or(0);
            let n = self.nbr[t as usize][p];
            if n == NONE {
                return;
            }
            t = n;
            let tv = self.tri[t as usize];
            let p = (0..3).position(|x| tv[x] == v).unwrap_or(0);
            if !f(t, (p + 2) % 3, tv[(p + 2) % 3]) {
                return;
            }
        }
    }

    /// Calls `f(i, j)` once for each interior (flippable) edge.
    pub fn interior_edges(&self, mut f: impl FnMut(u32, u32)) {
        for (t, v) in self.tri.iter().enumerate() {
            for k in 0..3 {
                let u = self.nbr[t][k];
                if u != NONE && (u as usize) > t {
                    f(v[k], v[(k + 1) % 3]);
                }
            }
        }
    }

    /// Calls `f(w)` for each vertex joined to `v`.
    pub fn neighbours(&self, v: u32, mut f: impl FnMut(u32)) {
        self.around(v, |_, _, w| {
            f(w);
            true
        });
    }

    /// Splits the interior edge `i`–`j` at its midpoint, the new vertex
    /// `p.len()`: Ok(None) when the edge is gone, Err on failure.
    #[allow(clippy::result_unit_err)]
    pub fn split_edge(&mut self, i: u32, j: u32) -> Result<Option<(u32, DVec2)>, ()> {
        let Some((t, k)) = self.find_edge(i, j) else {
            return Ok(None);
        };
        let (pi, pj) = (self.p[i as usize], self.p[j as usize]);
        let m = DVec2::new(0.5 * (pi.x + pj.x), 0.5 * (pi.y + pj.y));
        let v = self.p.len() as u32;
        self.p.push(m);
        self.vtri.push(NONE);
        // The midpoint is on the edge only up to rounding: split where it
        // is exactly on it, else insert it in the triangle holding it.
        let tv = self.tri[t as usize];
        let pos = |x: u32| c(self.p[x as usize]);
        let on = orient2d(pos(tv[k]), pos(tv[(k + 1) % 3]), c(m)) == 0.0;
        let ok = if on {
            self.split(t, k, v)
        } else {
            self.insert(v, i)
        };
        if ok {
            Ok(Some((v, m)))
        } else {
            Err(())
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Points along a closed polyline, `per` points per unit length.
    fn polyline(corners: &[(f64, f64)], per: f64) -> Vec<DVec2> {
        let mut out = Vec::new();
        for k in 0..corners.len() {
            let a = DVec2::new(corners[k].0, corners[k].1);
            let (bx, by) = corners[(k + 1) % corners.len()];
            let b = DVec2::new(bx, by);
            let n = ((b - a).length() * per).ceil().max(1.0) as usize;
            for i in 0..n {
                out.push(a + (b - a) * (i as f64 / n as f64));
            }
        }
        out
    }

    fn shoelace(p: &[DVec2]) -> f64 {
        (0..p.len())
            .map(|i| p[i].perp_dot(p[(i + 1) % p.len()]))
            .sum::<f64>()
            * 0.5
    }

    /// A hole of the core (clockwise, an L shape) is clipped into ears
    /// beside the zip of the ring and the core's outer border.
    #[test]
    fn core_holes_are_triangulated_by_ears() {
        let outer_p = polyline(&[(0.0, 0.0), (12.0, 0.0), (12.0, 12.0), (0.0, 12.0)], 1.0);
        let inner_p = polyline(&[(2.0, 2.0), (10.0, 2.0), (10.0, 10.0), (2.0, 10.0)], 1.0);
        // Clockwise: the hole's region on the loop's right.
        let hole_p = polyline(
            &[
                (4.0, 4.0),
                (4.0, 8.0),
                (5.0, 8.0),
                (5.0, 5.0),
                (8.0, 5.0),
                (8.0, 4.0),
            ],
            2.0,
        );
        let (ao, ai, ah) = (shoelace(&outer_p), shoelace(&inner_p), shoelace(&hole_p));
        assert!(ah < 0.0);
        let mut p = outer_p.clone();
        p.extend_from_slice(&inner_p);
        let n0 = p.len() as u32;
        p.extend_from_slice(&hole_p);
        let outer: Vec<u32> = (0..outer_p.len() as u32).collect();
        let inner: Vec<u32> = (outer_p.len() as u32..n0).collect();
        let hole: Vec<u32> = (n0..p.len() as u32).collect();
        let band = Band::new(p, &outer, &inner, &[&hole]).expect("band with a hole");
        let mut area = 0.0;
        for t in &band.tri {
            let [a, b, c] = t.map(|v| band.p[v as usize]);
            let a2 = (b - a).perp_dot(c - a);
            assert!(a2 > 0.0);
            area += 0.5 * a2;
        }
        assert!((area - (ao - ai - ah)).abs() < 1e-9, "{area}");
        assert_eq!(band.tri.len(), outer.len() + inner.len() + hole.len() - 2);
    }

    /// A ring with a narrow spike around a core with a deep slit: the
    /// zip alone fails, the clipped ears make it valid.
    #[test]
    fn spikes_and_slits_are_clipped_into_a_valid_band() {
        let outer_p = polyline(
            &[
                (0.0, 0.0),
                (12.0, 0.0),
                (12.0, 12.0),
                (6.5, 12.0),
                (6.0, 20.0),
                (5.5, 12.0),
                (0.0, 12.0),
            ],
            1.0,
        );
        let inner_p = polyline(
            &[
                (2.0, 2.0),
                (10.0, 2.0),
                (10.0, 10.0),
                (6.3, 10.0),
                (6.3, 3.0),
                (5.7, 3.0),
                (5.7, 10.0),
                (2.0, 10.0),
            ],
            1.3,
        );
        let (ao, ai) = (shoelace(&outer_p), shoelace(&inner_p));
        let mut p = outer_p.clone();
        p.extend_from_slice(&inner_p);
        let outer: Vec<u32> = (0..outer_p.len() as u32).collect();
        let inner: Vec<u32> = (outer_p.len() as u32..p.len() as u32).collect();
        let band = Band::new(p, &outer, &inner, &[]).expect("clipped zip");
        let mut area = 0.0;
        for t in &band.tri {
            let [a, b, c] = t.map(|v| band.p[v as usize]);
            let a2 = (b - a).perp_dot(c - a);
            assert!(a2 > 0.0);
            area += 0.5 * a2;
        }
        assert!((area - (ao - ai)).abs() < 1e-9, "{area} vs {}", ao - ai);
        assert_eq!(band.tri.len(), outer.len() + inner.len());
    }

    /// A square ring around a square hole, points inside, refined.
    #[test]
    fn annulus_zip_insert_and_split_stay_valid() {
        let mut p = Vec::new();
        let n = 8;
        // Outer: square of side 8, counter-clockwise, n points a side.
        for s in 0..4 {
            for i in 0..n {
                let t = i as f64;
                p.push(match s {
                    0 => DVec2::new(t, 0.0),
                    1 => DVec2::new(8.0, t),
                    2 => DVec2::new(8.0 - t, 8.0),
                    _ => DVec2::new(0.0, 8.0 - t),
                });
            }
        }
        let outer: Vec<u32> = (0..p.len() as u32).collect();
        let b0 = p.len() as u32;
        for s in 0..4 {
            for i in 0..2 {
                let t = 3.0 + i as f64;
                p.push(match s {
                    0 => DVec2::new(t, 3.0),
                    1 => DVec2::new(5.0, t),
                    2 => DVec2::new(8.0 - t, 5.0),
                    _ => DVec2::new(3.0, 8.0 - t),
                });
            }
        }
        let inner: Vec<u32> = (b0..p.len() as u32).collect();
        let extra = [
            DVec2::new(1.5, 1.6),
            DVec2::new(6.4, 1.3),
            DVec2::new(1.2, 6.7),
        ];
        let first = p.len() as u32;
        p.extend(extra);
        let mut band = Band::new(p, &outer, &inner, &[]).expect("zip");
        for v in first..first + 3 {
            assert!(band.insert(v, NONE));
        }
        let mut edges = Vec::new();
        band.interior_edges(|i, j| edges.push((i, j)));
        for &(i, j) in edges.iter().take(5) {
            band.split_edge(i, j).expect("split");
        }
        let area: f64 = band
            .tri
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|v| band.p[v as usize]);
                let a2 = (b - a).perp_dot(c - a);
                assert!(a2 > 0.0);
                0.5 * a2
            })
            .sum();
        assert!((area - (64.0 - 4.0)).abs() < 1e-9, "{area}");
        let interior = band.p.len() - outer.len() - inner.len();
        assert_eq!(band.tri.len(), outer.len() + inner.len() + 2 * interior);
        // Delaunay: no interior edge is illegal.
        for t in 0..band.tri.len() as u32 {
            for k in 0..3 {
                assert!(band.flip_if_illegal(t, k).is_none());
            }
        }
    }
}
