//! The `compact2` profile's traversal payload (format-spec §13, block kinds 1..=3):
//! every vertex of a block sent once, connectivity in about two bits per
//! triangle, prediction in a local frame (two tangent residuals from a
//! parallelogram, equilateral or mean prediction, one height residual from
//! the plane of the neighbouring triangle), per-block widths.
//!
//! The block's triangles are decoded by an Edgebreaker-style traversal
//! (Rossignac 1999) over the block's patch. Holes of the patch (its
//! boundary loops, and the block's border) are closed by one *dummy* vertex
//! per loop (Rossignac's hole filling), so the traversal runs over a closed
//! surface; triangles with a dummy corner are *virtual* and are not output.
//!
//! The decoder keeps the boundary of the decoded region as cyclic *loops*
//! of nodes (a vertex and the vertex opposite the loop edge that starts at
//! the node, for the prediction), a *gate* (the loop edge `a -> b` the next
//! triangle `[b, a, v]` is attached to) and a stack of pending loops. Each
//! triangle is one *op*, a prefix code read as the number of 1 bits before
//! the first 0 (at most 5):
//!
//! | code | op | tip `v` | loop after | next gate |
//! |---|---|---|---|---|
//! | `0` | C | new vertex (residual follows) | `.. a v b ..` | `a -> v` |
//! | `10` | L | the vertex before `a` | `.. v b ..` (`a` removed) | `v -> b` |
//! | `110` | E | before `a` = after `b` (loop of 3) | closed | popped |
//! | `1110` | S | elsewhere on the loop (`dir : 1, steps - 2 : w_split`) | split in two | `a -> v`, `v -> b` pushed |
//! | `11110` | R | the vertex after `b` | `.. a v ..` (`b` removed) | `a -> v` |
//! | `11111` | D | new dummy vertex (no geometry) | `.. a v b ..` | `a -> v` |
//!
//! A component starts with an absolute base triangle and ends when E finds
//! the stack empty; a block is a sequence of components until
//! `triangle_count` real triangles are decoded.
//!
//! The encoder (`encode`) returns `None` when the block's patch is not a
//! manifold that this traversal covers (a non-manifold vertex, a handle, a
//! degenerate triangle); the block is then written as a strip payload
//! (kind 0, [`crate::profile_compact`]).

use std::collections::HashMap;

use crate::bits::{bit_length, padded, BitReader, BitWriter};
use crate::block::{BlockContext, BlockStats, BlockWidths, PayloadError};
use crate::lattice::{LatticePoint, LatticeTriangle};
use crate::strip::LatticeStrip;

/// Format constant: widest `w_split` (steps of an S op along the loop).
pub const MAX_SPLIT_BITS: u32 = 16;
/// Format constant: widest `w_base` of a traversal block (its extent is
/// below 2^15 LSB, so the predictor's products fit 64 bits).
pub const MAX_BASE_BITS: u32 = 15;
/// Format constant: widest tangent and height residual of a traversal block.
pub const MAX_RESIDUAL_BITS: u32 = 16;

/// The ops of the traversal, in code order (code `k`: `k` one bits, then a
/// zero bit unless `k = 5`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u8)]
enum Op {
    C = 0,
    L = 1,
    E = 2,
    S = 3,
    R = 4,
    D = 5,
}

/// Format constant: block kind bit 7, the version-3 traversal code (op
/// codes by rank in the previous op's context, a width-class flag per
/// vertex, the short widths in the payload's first byte).
pub const KIND_V3: u8 = 0x80;

/// Format constant (version-3 code): the op of each rank (code `k` = rank
/// `k`), per previous op of the component (C L E S R D; C before the
/// first op): ranked by measured frequency on the subdivided bunny and
/// spot (docs/format.md).
pub const OP_BY_RANK: [[u8; 6]; 6] = [
    [1, 0, 3, 5, 2, 4], // after C: L C S D E R
    [0, 1, 3, 4, 2, 5], // after L: C L S R E D
    [0, 1, 3, 4, 2, 5], // after E: C L S R E D
    [2, 1, 4, 0, 3, 5], // after S: E L R C S D
    [1, 0, 2, 4, 3, 5], // after R: L C E R S D
    [1, 0, 2, 3, 4, 5], // after D: L C E S R D
];

/// The rank of each op after each previous op (the inverse of
/// [`OP_BY_RANK`]).
pub(crate) const RANK_OF: [[u8; 6]; 6] = {
    let mut r = [[0u8; 6]; 6];
    let mut p = 0;
    while p < 6 {
        let mut k = 0;
        while k < 6 {
            r[p][OP_BY_RANK[p][k] as usize] = k as u8;
            k += 1;
        }
        p += 1;
    }
    r
};

/// The rank of `op` (0..=5) after `prev` (0..=5).
#[inline]
pub(crate) fn rank_of(prev: u8, op: u8) -> u32 {
    RANK_OF[prev as usize][op as usize] as u32
}

/// Writes code `k` (0..=5): `k` one bits, then a zero bit unless `k = 5`.
#[inline(always)]
pub(crate) fn put_code(w: &mut BitWriter, k: u32) {
    if k < 5 {
        w.put((1u32 << k) - 1, k + 1);
    } else {
        w.put(31, 5);
    }
}

/// Format constant (version-3 code): widest short residual class.
pub const MAX_SHORT_BITS: u32 = 15;

/// The decoder's coordinates of a dummy vertex (never a valid coordinate).
const DUMMY_POINT: LatticePoint = [i32::MIN; 3];

/// Marker of "no vertex" in node and vertex tables.
const NONE: u32 = u32::MAX;

/// The decoder's (and the encoder's simulation of the) boundary loops.
#[derive(Debug, Default)]
struct Loops {
    vert: Vec<u32>,
    opp: Vec<u32>,
    next: Vec<u32>,
    prev: Vec<u32>,
}

impl Loops {
    fn clear(&mut self) {
        self.vert.clear();
        self.opp.clear();
        self.next.clear();
        self.prev.clear();
    }

    fn push(&mut self, v: u32, opp: u32) -> u32 {
        self.vert.push(v);
        self.opp.push(opp);
        self.next.push(NONE);
        self.prev.push(NONE);
        (self.vert.len() - 1) as u32
    }

    #[inline]
    fn link(&mut self, a: u32, b: u32) {
        self.next[a as usize] = b;
        self.prev[b as usize] = a;
    }

    /// Starts a component's loop `v0 -> v1 -> v2`; returns the gate node
    /// (edge `v0 -> v1`).
    fn start(&mut self, v: [u32; 3]) -> u32 {
        let n0 = self.push(v[0], v[2]);
        let n1 = self.push(v[1], v[0]);
        let n2 = self.push(v[2], v[1]);
        self.link(n0, n1);
        self.link(n1, n2);
        self.link(n2, n0);
        n0
    }
}

/// Predictor of a traversal block (the block kind, record byte 1).
pub const PRED_PARALLELOGRAM: u8 = 1;
/// Equilateral apex in the gate triangle's plane.
pub const PRED_EQUILATERAL: u8 = 2;
/// The mean of the two.
pub const PRED_MEAN: u8 = 3;

/// The local frame of a new vertex (format-spec §13.4): the tangent
/// prediction `p`, the height axis `h` (largest component of the gate
/// triangle's normal `n`) and whether the height comes from the plane.
struct Frame {
    p: [i64; 3],
    h: usize,
    n: [i64; 3],
    a: [i64; 3],
    plane: bool,
}

/// floor(sqrt(v)).
pub(crate) fn isqrt(v: u64) -> u64 {
    if v == 0 {
        return 0;
    }
    let mut x = ((v as f64).sqrt() as u64).min(u32::MAX as u64);
    while x * x > v {
        x -= 1;
    }
    while (x + 1) * (x + 1) <= v {
        x += 1;
    }
    x
}

/// n / d rounded to nearest, halves away from zero; `d != 0`, no overflow
/// for any `n` and `d > i64::MIN`.
#[inline]
pub(crate) fn round_div(n: i64, d: i64) -> i64 {
    let (q, r) = (n / d, n % d);
    if r.unsigned_abs() >= d.unsigned_abs() - r.unsigned_abs() {
        if (n < 0) == (d < 0) {
            q + 1
        } else {
            q - 1
        }
    } else {
        q
    }
}

/// The vertices around a gate that a prediction may use (format-spec
/// §13.4): the gate `a -> b`, the opposite vertex `o` of the decoded triangle
/// on it, the loop vertex `p` before `a` with the opposite vertex `po` of
/// the loop edge `p -> a`, and the loop vertex `c` after `b` with the
/// opposite vertex `co` of the loop edge `b -> c`.
#[derive(Clone, Copy, Debug)]
struct Gate {
    a: u32,
    b: u32,
    o: u32,
    p: u32,
    po: u32,
    c: u32,
    co: u32,
}

impl Gate {
    #[inline]
    fn at(l: &Loops, g: u32) -> Gate {
        let gn = l.next[g as usize];
        let pn = l.prev[g as usize];
        Gate {
            a: l.vert[g as usize],
            b: l.vert[gn as usize],
            o: l.opp[g as usize],
            p: l.vert[pn as usize],
            po: l.opp[pn as usize],
            c: l.vert[l.next[gn as usize] as usize],
            co: l.opp[gn as usize],
        }
    }
}

/// Integer vectors of the predictor. In a traversal block every decoded
/// coordinate difference is below 2^15 (`w_base <= 15`) and every residual
/// below 2^15 (`w_tangent, w_height <= 16`), so no product below overflows.
type V3 = [i64; 3];

#[inline]
fn sub3(x: V3, y: V3) -> V3 {
    [x[0] - y[0], x[1] - y[1], x[2] - y[2]]
}

#[inline]
fn cross3(x: V3, y: V3) -> V3 {
    [
        x[1] * y[2] - x[2] * y[1],
        x[2] * y[0] - x[0] * y[2],
        x[0] * y[1] - x[1] * y[0],
    ]
}

/// The equilateral apex on edge `a -> b` on the side of `(b - a) x n`.
#[inline]
fn apex(a: V3, b: V3, n: V3) -> V3 {
    let sq = |x: i64| x.unsigned_abs() * x.unsigned_abs();
    let s = isqrt(sq(n[0]) + sq(n[1]) + sq(n[2])) as i64;
    if s == 0 {
        return [0, 1, 2].map(|k| (a[k] + b[k]).div_euclid(2));
    }
    let c = cross3(sub3(b, a), n);
    [0, 1, 2].map(|k| (a[k] + b[k] + round_div(1732 * c[k], 1000 * s)).div_euclid(2))
}

fn make_frame(p: V3, n: V3, a: V3) -> Frame {
    let mut h = 0;
    for k in 1..3 {
        if n[k].abs() > n[h].abs() {
            h = k;
        }
    }
    Frame {
        p,
        h,
        n,
        a,
        plane: n[h] != 0,
    }
}

#[inline]
fn frame(pts: &[LatticePoint], dummy: &[bool], g: Gate, lo: [i32; 3], kind: u8) -> Frame {
    let real = |i: u32| !dummy[i as usize];
    let f = |i: u32| pts[i as usize].map(|x| x as i64);
    // The normal of the decoded triangle (x, y, z) when all three are real.
    let normal = |x: u32, y: u32, z: u32| {
        (real(x) && real(y) && real(z)).then(|| cross3(sub3(f(y), f(x)), sub3(f(z), f(x))))
    };
    // The frame at real end `e`: the point mirrored from `e`'s loop
    // neighbour `q` (or `e` itself when `q` is a dummy), plane `n` or none.
    let border = |e: u32, q: u32, n: Option<[i64; 3]>| {
        let a = f(e);
        let p = if real(q) {
            let q = f(q);
            [0, 1, 2].map(|k| 2 * a[k] - q[k])
        } else {
            a
        };
        make_frame(p, n.unwrap_or([0; 3]), a)
    };
    match (real(g.a), real(g.b), real(g.o)) {
        (true, true, true) => {
            let (a, b, o) = (f(g.a), f(g.b), f(g.o));
            let n = cross3(sub3(b, a), sub3(o, a));
            let par = [0, 1, 2].map(|k| a[k] + b[k] - o[k]);
            let p = match kind {
                PRED_PARALLELOGRAM => par,
                PRED_EQUILATERAL => apex(a, b, n),
                _ => {
                    let eq = apex(a, b, n);
                    [0, 1, 2].map(|k| (par[k] + eq[k]).div_euclid(2))
                }
            };
            make_frame(p, n, a)
        }
        (true, true, false) => {
            // A border triangle: the plane of a decoded neighbour on the loop.
            let (a, b) = (f(g.a), f(g.b));
            match normal(g.p, g.a, g.po).or_else(|| normal(g.b, g.c, g.co)) {
                Some(n) => make_frame(apex(a, b, n), n, a),
                None => make_frame([0, 1, 2].map(|k| (a[k] + b[k]).div_euclid(2)), [0; 3], a),
            }
        }
        // A border vertex beside one real gate end through the dummy fan:
        // extrapolate the border from the loop vertex next to that end
        // (`p` before `a`, `c` after `b`), in the plane at that end.
        (true, false, _) => border(g.a, g.p, normal(g.p, g.a, g.po)),
        (false, true, _) => border(g.b, g.c, normal(g.b, g.c, g.co)),
        (false, false, _) => make_frame(lo.map(|c| c as i64), [0; 3], [0; 3]),
    }
}

impl Frame {
    /// The tangent axes, in order.
    #[inline]
    fn tangents(&self) -> (usize, usize) {
        ((self.h + 1) % 3, (self.h + 2) % 3)
    }

    /// The predicted height at tangent coordinates `x1`, `x2`.
    #[inline]
    fn height(&self, x1: i64, x2: i64) -> i64 {
        if !self.plane {
            return self.p[self.h];
        }
        let (t1, t2) = self.tangents();
        let n = &self.n;
        let num = n[t1] * (x1 - self.a[t1]) + n[t2] * (x2 - self.a[t2]);
        self.a[self.h] - round_div(num, n[self.h])
    }

    /// The residual `[d_t1, d_t2, d_h]` of vertex `q`.
    fn residual(&self, q: LatticePoint) -> [i64; 3] {
        let (t1, t2) = self.tangents();
        let q = q.map(|c| c as i64);
        [
            q[t1] - self.p[t1],
            q[t2] - self.p[t2],
            q[self.h] - self.height(q[t1], q[t2]),
        ]
    }

    /// The vertex of residual `d` (unchecked coordinates).
    #[inline]
    fn vertex(&self, d: [i64; 3]) -> [i64; 3] {
        let (t1, t2) = self.tangents();
        let mut v = [0i64; 3];
        v[t1] = self.p[t1] + d[0];
        v[t2] = self.p[t2] + d[1];
        v[self.h] = self.height(v[t1], v[t2]) + d[2];
        v
    }
}

/// One op as the encoder decided it.
enum Rec {
    Base([LatticePoint; 3]),
    Op(Op),
    Split { backward: bool, steps_m2: u32 },
    Vertex { p: LatticePoint, gate: Gate },
}

/// Measures of one traversal encoding (for analysis and the block stats).
#[derive(Clone, Copy, Debug, Default)]
pub struct TraversalCounts {
    /// Ops by code: C, L, E, S, R, D.
    pub ops: [u64; 6],
    /// Components (base triangles).
    pub components: u64,
    /// Histogram of the largest residual component magnitude, 0..=31 (last
    /// bucket: 31 and more).
    pub resid_hist: [u64; 32],
    /// Analysis: residual histogram by frame case.
    pub case_hist: [[u64; 32]; 5],
    /// Payload bits by what they carry: base vertices, op codes, split
    /// steps, vertex residuals, escaped vertices.
    pub bits: [u64; 5],
}

/// Encodes a block of strips as a traversal payload, or `None` when the
/// block's patch cannot be traversed (the caller writes a strip payload).
/// Returns the payload, its bits and the counts.
pub(crate) fn encode(
    strips: &[LatticeStrip],
    bbox: [[i32; 3]; 2],
    widths: &mut BlockWidths,
    stats: &mut BlockStats,
) -> Option<(Vec<u8>, u64, TraversalCounts, u8)> {
    let r = encode_inner(strips, bbox, widths, stats);
    if !analysis_enabled() {
        return r;
    }
    ANALYSIS.with(|a| {
        let mut a = a.borrow_mut();
        match &r {
            Some((_, bits, c, _)) => {
                a.0.components += c.components;
                for k in 0..5 {
                    a.0.bits[k] += c.bits[k];
                }
                for k in 0..6 {
                    a.0.ops[k] += c.ops[k];
                }
                for k in 0..32 {
                    a.0.resid_hist[k] += c.resid_hist[k];
                    for j in 0..5 {
                        a.0.case_hist[j][k] += c.case_hist[j][k];
                    }
                }
                a.2 += bits;
            }
            None => a.1 += 1,
        }
    });
    r
}

thread_local! {
    static ANALYSIS: std::cell::RefCell<(TraversalCounts, u64, u64)> = Default::default();
}

/// Whether the encoder gathers analysis counts (residual histograms by
/// frame case, fallback reasons, per-thread totals): off unless
/// [`enable_analysis`] was called, so packing pays one relaxed load per
/// block and per fallback for them.
static ANALYZE: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

#[inline]
fn analysis_enabled() -> bool {
    ANALYZE.load(std::sync::atomic::Ordering::Relaxed)
}

/// Analysis hook: from now on (process-wide) the encoder gathers the
/// counts that [`take_analysis`] and [`take_fails`] return.
#[doc(hidden)]
pub fn enable_analysis() {
    ANALYZE.store(true, std::sync::atomic::Ordering::Relaxed);
}

/// Analysis hook: the counts of every traversal encoded on this thread
/// since the last call, the blocks that fell back, and the payload bits.
#[doc(hidden)]
pub fn take_analysis() -> (TraversalCounts, u64, u64) {
    ANALYSIS.with(|a| std::mem::take(&mut *a.borrow_mut()))
}

macro_rules! fail {
    ($n:expr) => {{
        if analysis_enabled() {
            FAILS.with(|f| f.borrow_mut()[$n] += 1);
        }
        return None;
    }};
}

/// Analysis: one logged block (predictor, `(w_tangent, w_height,
/// w_escape)`, `w_base`, index of its first op).
#[doc(hidden)]
pub type LoggedBlock = (u8, (u32, u32, u32), u32, usize);

/// Analysis: the values of every field of the traversals encoded on this
/// thread (see [`take_field_log`]).
#[doc(hidden)]
#[derive(Clone, Debug, Default)]
pub struct FieldLog {
    /// Per block: predictor, `(w_tangent, w_height, w_escape)`, `w_base`,
    /// and the index of its first op in `ops`.
    pub blocks: Vec<LoggedBlock>,
    /// Op codes 0..=5 (C L E S R D), 6 for a component's base triangle.
    pub ops: Vec<u8>,
    /// S ops: direction and steps - 2.
    pub splits: Vec<(u8, u32)>,
    /// C ops: the residual, the frame case (0: a, b, o real; 1: a, b
    /// real; 2: a only; 3: b only; 4: none) and the op index.
    pub resid: Vec<([i64; 3], u8, usize)>,
    /// Base vertices relative to the block box minimum.
    pub base: Vec<[i32; 3]>,
    /// C ops: the residual under each predictor (parallelogram,
    /// equilateral, mean).
    pub alt: Vec<[[i64; 3]; 3]>,
}

thread_local! {
    static FIELDS: std::cell::RefCell<FieldLog> = Default::default();
}

/// Analysis hook: the field values logged since the last call.
#[doc(hidden)]
pub fn take_field_log() -> FieldLog {
    FIELDS.with(|a| std::mem::take(&mut *a.borrow_mut()))
}

fn log_fields(
    recs: &[Rec],
    ds: &[[i64; 3]],
    dummy: &[bool],
    pred: u8,
    w3: (u32, u32, u32),
    wb: u32,
    lo: [i32; 3],
) {
    FIELDS.with(|f| {
        let mut f = f.borrow_mut();
        let first = f.ops.len();
        f.blocks.push((pred, w3, wb, first));
        let mut ds = ds.iter();
        for r in recs {
            match r {
                Rec::Base(vs) => {
                    f.ops.push(6);
                    for v in vs {
                        f.base.push([0, 1, 2].map(|k| v[k] - lo[k]));
                    }
                }
                Rec::Op(op) => f.ops.push(*op as u8),
                Rec::Split { backward, steps_m2 } => f.splits.push((*backward as u8, *steps_m2)),
                Rec::Vertex { gate, .. } => {
                    let d = *ds.next().expect("one residual per vertex");
                    let case = match (
                        dummy[gate.a as usize],
                        dummy[gate.b as usize],
                        dummy[gate.o as usize],
                    ) {
                        (false, false, false) => 0,
                        (false, false, true) => 1,
                        (false, true, _) => 2,
                        (true, false, _) => 3,
                        _ => 4,
                    };
                    let at = f.ops.len() - 1;
                    f.resid.push((d, case, at));
                }
            }
        }
    });
}

thread_local! {
    static FAILS: std::cell::RefCell<[u64; 16]> = Default::default();
}

/// Analysis hook: why traversals fell back.
#[doc(hidden)]
pub fn take_fails() -> [u64; 16] {
    FAILS.with(|a| std::mem::take(&mut *a.borrow_mut()))
}

fn encode_inner(
    strips: &[LatticeStrip],
    bbox: [[i32; 3]; 2],
    widths: &mut BlockWidths,
    stats: &mut BlockStats,
) -> Option<(Vec<u8>, u64, TraversalCounts, u8)> {
    let tris: Vec<LatticeTriangle> = strips.iter().flat_map(|s| s.triangles()).collect();
    // Local vertices by lattice point, in order of first appearance.
    let mut id: HashMap<LatticePoint, u32> = HashMap::with_capacity(tris.len());
    let mut pts: Vec<LatticePoint> = Vec::new();
    let mut tv: Vec<[u32; 3]> = Vec::with_capacity(tris.len() * 2);
    for t in &tris {
        let v = t.map(|p| {
            *id.entry(p).or_insert_with(|| {
                pts.push(p);
                (pts.len() - 1) as u32
            })
        });
        if v[0] == v[1] || v[1] == v[2] || v[2] == v[0] {
            fail!(1);
        }
        tv.push(v);
    }
    let real_tris = tv.len();
    // Directed edges; each at most once.
    let mut edge: HashMap<(u32, u32), u32> = HashMap::with_capacity(tv.len() * 4);
    for (t, v) in tv.iter().enumerate() {
        for k in 0..3 {
            if edge.insert((v[k], v[(k + 1) % 3]), t as u32).is_some() {
                fail!(2);
            }
        }
    }
    // A vertex where the patch touches itself (several fans of triangles
    // around it) becomes one local vertex per fan, each sent on its own.
    if split_fans(&mut tv, &mut pts, &edge) {
        edge.clear();
        for (t, v) in tv.iter().enumerate() {
            for k in 0..3 {
                if edge.insert((v[k], v[(k + 1) % 3]), t as u32).is_some() {
                    fail!(13);
                }
            }
        }
    }
    let real_vertices = pts.len();
    // Boundary edges u -> v (no twin); one outgoing per vertex.
    let mut out_b: HashMap<u32, u32> = HashMap::new();
    for v in &tv {
        for k in 0..3 {
            let (a, b) = (v[k], v[(k + 1) % 3]);
            if !edge.contains_key(&(b, a)) && out_b.insert(a, b).is_some() {
                fail!(3);
            }
        }
    }
    // One dummy per boundary loop, virtual triangles [v, u, d].
    let mut dummy = vec![false; real_vertices];
    let mut keys: Vec<u32> = out_b.keys().copied().collect();
    keys.sort_unstable();
    let mut done_b: HashMap<u32, bool> = HashMap::new();
    for &start in &keys {
        if done_b.contains_key(&start) {
            continue;
        }
        let d = pts.len() as u32;
        pts.push([0; 3]);
        dummy.push(true);
        let mut u = start;
        loop {
            done_b.insert(u, true);
            let v = *out_b.get(&u)?;
            let t = tv.len() as u32;
            tv.push([v, u, d]);
            for (x, y) in [(v, u), (u, d), (d, v)] {
                if edge.insert((x, y), t).is_some() {
                    fail!(4);
                }
            }
            u = v;
            if u == start {
                break;
            }
            if done_b.contains_key(&u) {
                fail!(5);
            }
        }
    }
    // Traversal.
    let mut visited = vec![false; tv.len()];
    let mut seen = vec![false; pts.len()];
    let mut loops = Loops::default();
    let mut recs: Vec<Rec> = Vec::with_capacity(tv.len() * 2);
    let mut counts = TraversalCounts::default();
    let mut stack: Vec<(u32, u32)> = Vec::new();
    let mut visited_count = 0usize;
    let lo = bbox[0];
    for t0 in 0..real_tris {
        if visited[t0] {
            continue;
        }
        let v = tv[t0];
        if v.iter().any(|&x| seen[x as usize]) {
            fail!(6);
        }
        visited[t0] = true;
        visited_count += 1;
        for &x in &v {
            seen[x as usize] = true;
        }
        counts.components += 1;
        recs.push(Rec::Base(v.map(|x| pts[x as usize])));
        let mut g = loops.start(v);
        let mut len = 3u32;
        loop {
            let gn = loops.next[g as usize];
            let a = loops.vert[g as usize];
            let b = loops.vert[gn as usize];
            let t = match edge.get(&(b, a)) {
                Some(&t) => t as usize,
                None => fail!(12),
            };
            if visited[t] {
                fail!(7);
            }
            visited[t] = true;
            visited_count += 1;
            let tt = tv[t];
            let k = (0..3).find(|&k| tt[k] == b && tt[(k + 1) % 3] == a)?;
            let x = tt[(k + 2) % 3];
            let pn = loops.prev[g as usize];
            let nn = loops.next[gn as usize];
            if !seen[x as usize] {
                seen[x as usize] = true;
                let op = if dummy[x as usize] { Op::D } else { Op::C };
                recs.push(Rec::Op(op));
                counts.ops[op as usize] += 1;
                if op == Op::C {
                    let gate = Gate::at(&loops, g);
                    let q = pts[x as usize];
                    recs.push(Rec::Vertex { p: q, gate });
                }
                if op == Op::C && analysis_enabled() {
                    let gate = Gate::at(&loops, g);
                    let q = pts[x as usize];
                    let f = frame(&pts, &dummy, gate, lo, PRED_EQUILATERAL);
                    let d = f.residual(q);
                    let m = d.iter().map(|c| c.unsigned_abs()).max().unwrap_or(0);
                    counts.resid_hist[m.min(31) as usize] += 1;
                    let case = match (
                        dummy[gate.a as usize],
                        dummy[gate.b as usize],
                        dummy[gate.o as usize],
                    ) {
                        (false, false, false) => 0,
                        (false, false, true) => 1,
                        (false, true, _) => 2,
                        (true, false, _) => 3,
                        _ => 4,
                    };
                    counts.case_hist[case][m.min(31) as usize] += 1;
                }
                let n = loops.push(x, a);
                loops.opp[g as usize] = b;
                loops.link(g, n);
                loops.link(n, gn);
                len += 1;
            } else if len == 3 && loops.vert[pn as usize] == x {
                recs.push(Rec::Op(Op::E));
                counts.ops[Op::E as usize] += 1;
                match stack.pop() {
                    Some((ng, nl)) => {
                        g = ng;
                        len = nl;
                    }
                    None => break,
                }
            } else if loops.vert[nn as usize] == x {
                recs.push(Rec::Op(Op::R));
                counts.ops[Op::R as usize] += 1;
                loops.opp[g as usize] = b;
                loops.link(g, nn);
                len -= 1;
            } else if loops.vert[pn as usize] == x {
                recs.push(Rec::Op(Op::L));
                counts.ops[Op::L as usize] += 1;
                loops.opp[pn as usize] = a;
                loops.link(pn, gn);
                g = pn;
                len -= 1;
            } else {
                // S: find x on the current loop, n_k with n_0 = b.
                let mut s = nn;
                let mut kk = 1u32;
                while loops.vert[s as usize] != x {
                    s = loops.next[s as usize];
                    kk += 1;
                    if s == g {
                        fail!(8); // on another loop: a handle
                    }
                }
                let j = len - 1 - kk;
                let backward = j < kk;
                let steps = if backward { j } else { kk };
                recs.push(Rec::Op(Op::S));
                recs.push(Rec::Split {
                    backward,
                    steps_m2: steps - 2,
                });
                counts.ops[Op::S as usize] += 1;
                let sp = loops.prev[s as usize];
                let v2 = loops.push(x, a);
                loops.link(v2, gn);
                loops.link(sp, v2);
                loops.opp[g as usize] = b;
                loops.link(g, s);
                stack.push((v2, kk + 1));
                len -= kk;
            }
        }
        loops.clear();
    }
    if visited_count != tv.len() {
        fail!(9);
    }
    // Widths.
    let extent = (0..3)
        .map(|k| (bbox[1][k] as i64 - bbox[0][k] as i64) as u64)
        .max()
        .unwrap_or(0);
    widths.base = bit_length(extent);
    if widths.base > MAX_BASE_BITS {
        fail!(14);
    }
    widths.index = 0;
    widths.strip = recs
        .iter()
        .filter_map(|r| match r {
            Rec::Split { steps_m2, .. } => Some(bit_length(*steps_m2 as u64)),
            _ => None,
        })
        .max()
        .unwrap_or(0);
    if widths.strip > MAX_SPLIT_BITS {
        fail!(10);
    }
    // The predictor, tangent and height widths with the fewest bits.
    type Choice = (u64, u8, (u32, u32, u32, u32, u32), Vec<[i64; 3]>);
    let mut best: Option<Choice> = None;
    for kind in [PRED_PARALLELOGRAM, PRED_EQUILATERAL, PRED_MEAN] {
        let ds: Vec<[i64; 3]> = recs
            .iter()
            .filter_map(|r| match r {
                Rec::Vertex { p, gate } => Some(frame(&pts, &dummy, *gate, lo, kind).residual(*p)),
                _ => None,
            })
            .collect();
        let (cost, w5) = best_widths_v3(&ds, widths.base);
        if best.as_ref().is_none_or(|b| cost < b.0) {
            best = Some((cost, kind, w5, ds));
        }
    }
    let (_, pred, (st, sh, wt, wh, we), ds) = best?;
    if analysis_enabled() {
        log_fields(&recs, &ds, &dummy, pred, (wt, wh, we), widths.base, lo);
        let alt: Vec<[[i64; 3]; 3]> = recs
            .iter()
            .filter_map(|r| match r {
                Rec::Vertex { p, gate } => Some(
                    [PRED_PARALLELOGRAM, PRED_EQUILATERAL, PRED_MEAN]
                        .map(|k| frame(&pts, &dummy, *gate, lo, k).residual(*p)),
                ),
                _ => None,
            })
            .collect();
        FIELDS.with(|f| f.borrow_mut().alt.extend(alt));
    }
    let kind = pred | (we as u8) << 2 | KIND_V3;
    widths.resid = wt;
    widths.index = wh;
    let mut ds = ds.into_iter();
    let lim_t = (1i64 << (wt - 1)) - 1;
    let lim_h = (1i64 << (wh - 1)) - 1;
    let (sl_t, sl_h) = ((1i64 << (st - 1)) - 1, (1i64 << (sh - 1)) - 1);
    let mut w = BitWriter::new();
    w.put(st, 4);
    w.put(sh, 4);
    counts.bits[3] += 8;
    let mut prev = Op::C as u8;
    for r in &recs {
        let before = w.bit_len();
        let cat = match r {
            Rec::Base(_) => 0,
            Rec::Op(_) => 1,
            Rec::Split { .. } => 2,
            Rec::Vertex { .. } => 3,
        };
        let escapes_before = stats.escapes;
        match r {
            Rec::Base(vs) => {
                for v in vs {
                    for k in 0..3 {
                        w.put((v[k] - lo[k]) as u32, widths.base);
                    }
                }
                stats.new_vertices += 3;
                prev = Op::C as u8;
            }
            Rec::Op(op) => {
                put_code(&mut w, rank_of(prev, *op as u8));
                prev = *op as u8;
            }
            Rec::Split { backward, steps_m2 } => {
                w.put(*backward as u32, 1);
                w.put(*steps_m2, widths.strip);
            }
            Rec::Vertex { p, .. } => {
                stats.new_vertices += 1;
                let d = ds.next()?;
                let short = d[0].abs() <= sl_t && d[1].abs() <= sl_t && d[2].abs() <= sl_h;
                w.put(!short as u32, 1);
                if short {
                    w.put_signed(d[0] as i32, st);
                    w.put_signed(d[1] as i32, st);
                    w.put_signed(d[2] as i32, sh);
                } else if d[0].abs() <= lim_t && d[1].abs() <= lim_t && d[2].abs() <= lim_h {
                    w.put_signed(d[0] as i32, wt);
                    w.put_signed(d[1] as i32, wt);
                    w.put_signed(d[2] as i32, wh);
                } else {
                    w.put_signed(-(1i32 << (wt - 1)), wt);
                    w.put(0, wt);
                    w.put(0, wh);
                    if we > 0 {
                        for &c in &d {
                            w.put_signed(c as i32, we);
                        }
                    } else {
                        for k in 0..3 {
                            w.put((p[k] - lo[k]) as u32, widths.base);
                        }
                    }
                    stats.escapes += 1;
                }
            }
        }
        let cat = if stats.escapes > escapes_before {
            4
        } else {
            cat
        };
        counts.bits[cat] += w.bit_len() - before;
    }
    stats.strips = counts.components as u32;
    let bits = w.bit_len();
    let bytes = w.finish();
    // Self-check: the payload must decode to the block's triangles (as a
    // multiset of rotations); otherwise the caller falls back to strips.
    let ctx = BlockContext {
        triangle_count: real_tris as u32,
        bbox,
        widths: *widths,
    };
    let buf = padded(bytes.clone());
    let mut r = BitReader::new(&buf, bytes.len());
    let mut out = Vec::new();
    let mut st = BlockStats::default();
    let mut scratch = Scratch::default();
    decode(&ctx, kind, &mut r, &mut out, &mut st, &mut scratch).ok()?;
    if r.position() != bits || !same_triangles(&tris, &out) {
        fail!(11);
    }
    Some((bytes, bits, counts, kind))
}

/// Gives every fan of corners around a vertex (corners joined across the
/// vertex's interior edges) its own vertex id; returns whether any vertex
/// was split.
fn split_fans(
    tv: &mut [[u32; 3]],
    pts: &mut Vec<LatticePoint>,
    edge: &HashMap<(u32, u32), u32>,
) -> bool {
    fn find(p: &mut [u32], mut x: u32) -> u32 {
        while p[x as usize] != x {
            let g = p[p[x as usize] as usize];
            p[x as usize] = g;
            x = g;
        }
        x
    }
    let mut parent: Vec<u32> = (0..tv.len() as u32 * 3).collect();
    for t in 0..tv.len() {
        for k in 0..3 {
            let (v, w) = (tv[t][k], tv[t][(k + 1) % 3]);
            if let Some(&t2) = edge.get(&(w, v)) {
                if let Some(k2) = (0..3).find(|&j| tv[t2 as usize][j] == v) {
                    let a = find(&mut parent, (3 * t + k) as u32);
                    let b = find(&mut parent, 3 * t2 + k2 as u32);
                    if a != b {
                        parent[a.max(b) as usize] = a.min(b);
                    }
                }
            }
        }
    }
    let mut owner: HashMap<u32, u32> = HashMap::new();
    let mut root_of_vertex: HashMap<u32, u32> = HashMap::new();
    let mut split = false;
    for t in 0..tv.len() {
        for k in 0..3 {
            let v = tv[t][k];
            let r = find(&mut parent, (3 * t + k) as u32);
            let first = *root_of_vertex.entry(v).or_insert(r);
            if first == r {
                continue;
            }
            let id = *owner.entry(r).or_insert_with(|| {
                pts.push(pts[v as usize]);
                (pts.len() - 1) as u32
            });
            tv[t][k] = id;
            split = true;
        }
    }
    split
}

/// The version-3 widths with the fewest bits: short `(s_tangent,
/// s_height)` (flag 0) and long `(w_tangent, w_height)` (flag 1, escapes
/// beyond), with `s_tangent <= w_tangent`, `s_height <= w_height`; returns
/// `(bits, (s_tangent, s_height, w_tangent, w_height, w_escape))`, the
/// bits counting the payload's first byte and the flags.
fn best_widths_v3(ds: &[[i64; 3]], w_base: u32) -> (u64, (u32, u32, u32, u32, u32)) {
    // c[a][b]: vertices whose tangent / height magnitudes fit widths a / b
    // (bit_length(m) < width).
    const N: usize = 34;
    let mut c = vec![[0u64; N]; N];
    let mut widest = 0u64;
    for d in ds {
        let t = bit_length(d[0].unsigned_abs().max(d[1].unsigned_abs())).min(32) as usize;
        let h = bit_length(d[2].unsigned_abs()).min(32) as usize;
        c[t + 1][h + 1] += 1;
        widest = widest.max(d.iter().map(|c| c.unsigned_abs()).max().unwrap_or(0));
    }
    for a in 0..N {
        for b in 0..N {
            let left = if a > 0 { c[a - 1][b] } else { 0 };
            let up = if b > 0 { c[a][b - 1] } else { 0 };
            let diag = if a > 0 && b > 0 { c[a - 1][b - 1] } else { 0 };
            c[a][b] += left + up - diag;
        }
    }
    let need = bit_length(widest) + 1;
    let we = if need < w_base && need <= MAX_RESIDUAL_BITS {
        need
    } else {
        0
    };
    let esc_bits = 3 * if we > 0 { we } else { w_base } as u64;
    let n = ds.len() as u64;
    let mut best = (u64::MAX, (1, 1, 2, 2, we));
    for wt in 2..=MAX_RESIDUAL_BITS {
        for wh in 2..=MAX_RESIDUAL_BITS {
            let long = c[wt as usize][wh as usize];
            for st in 1..=wt.min(MAX_SHORT_BITS) {
                for sh in 1..=wh.min(MAX_SHORT_BITS) {
                    let short = c[st as usize][sh as usize];
                    let cost = 8
                        + n
                        + short * (2 * st + sh) as u64
                        + (n - short) * (2 * wt + wh) as u64
                        + (n - long) * esc_bits;
                    if cost < best.0 {
                        best = (cost, (st, sh, wt, wh, we));
                    }
                }
            }
        }
    }
    best
}

fn rot_min(t: LatticeTriangle) -> LatticeTriangle {
    let r = [0usize, 1, 2].map(|r| [t[r], t[(r + 1) % 3], t[(r + 2) % 3]]);
    *r.iter().min().expect("three rotations")
}

fn same_triangles(a: &[LatticeTriangle], b: &[LatticeTriangle]) -> bool {
    if a.len() != b.len() {
        return false;
    }
    let mut x: Vec<_> = a.iter().map(|&t| rot_min(t)).collect();
    let mut y: Vec<_> = b.iter().map(|&t| rot_min(t)).collect();
    x.sort_unstable();
    y.sort_unstable();
    x == y
}

/// Reusable decoder memory (vertices, dummy flags, loops, stack).
#[derive(Debug, Default)]
pub(crate) struct Scratch {
    pts: Vec<LatticePoint>,
    dummy: Vec<bool>,
    loops: Loops,
    stack: Vec<(u32, u32)>,
}

fn err(bit: u64, field: &'static str, value: String, expected: &str) -> PayloadError {
    PayloadError {
        bit,
        field,
        value,
        expected: expected.to_string(),
    }
}

/// Decodes a traversal payload (format-spec §13) into `out`, checking every
/// "must" but the final padding and exact box (the caller's).
pub(crate) fn decode(
    ctx: &BlockContext,
    kind: u8,
    r: &mut BitReader,
    out: &mut Vec<LatticeTriangle>,
    stats: &mut BlockStats,
    sc: &mut Scratch,
) -> Result<(), PayloadError> {
    let total = ctx.triangle_count as usize;
    let w = ctx.widths;
    let (wb, wt, wh, ws) = (w.base, w.resid, w.index, w.strip);
    let (pred, we, v3) = (kind & 3, ((kind >> 2) & 31) as u32, kind & KIND_V3 != 0);
    let sentinel = -(1i32 << (wt - 1));
    let lo = ctx.bbox[0];
    sc.pts.clear();
    sc.dummy.clear();
    sc.stack.clear();
    out.reserve(total);
    let absolute = |r: &mut BitReader, field: &'static str| -> Result<LatticePoint, PayloadError> {
        let bit = r.position();
        let v = [
            lo[0] as i64 + r.get(wb)? as i64,
            lo[1] as i64 + r.get(wb)? as i64,
            lo[2] as i64 + r.get(wb)? as i64,
        ];
        ctx.check_inside(v, bit, field)
    };
    // Version-3 code: the short widths (payload byte 0).
    let (st, sh) = if v3 {
        let bit = r.position();
        let (st, sh) = (r.get(4)?, r.get(4)?);
        if !(1..=wt).contains(&st) || !(1..=wh).contains(&sh) {
            return Err(err(
                bit,
                "short_widths",
                format!("{st} {sh}"),
                "1..=w_tangent and 1..=w_height",
            ));
        }
        (st, sh)
    } else {
        (0, 0)
    };
    while out.len() < total {
        stats.strips += 1;
        sc.loops.clear();
        let base0 = sc.pts.len() as u32;
        for _ in 0..3 {
            let p = absolute(r, "base_vertex")?;
            sc.pts.push(p);
            sc.dummy.push(false);
        }
        stats.new_vertices += 3;
        out.push([
            sc.pts[base0 as usize],
            sc.pts[base0 as usize + 1],
            sc.pts[base0 as usize + 2],
        ]);
        let loops = &mut sc.loops;
        let mut g = loops.start([base0, base0 + 1, base0 + 2]);
        let mut len = 3u32;
        let mut prev = Op::C as u8;
        loop {
            let bit = r.position();
            // The op code: the number of 1 bits before the first 0, at most
            // 5; in the version-3 code the rank of the op after `prev`.
            let code = r.peek32().trailing_ones().min(5);
            r.get(if code == 5 { 5 } else { code + 1 })?;
            let k = if v3 {
                OP_BY_RANK[prev as usize][code as usize] as u32
            } else {
                code
            };
            prev = k as u8;
            let gn = loops.next[g as usize];
            let a = loops.vert[g as usize];
            let b = loops.vert[gn as usize];
            let pn = loops.prev[g as usize];
            let nn = loops.next[gn as usize];
            let x = match k {
                0 | 5 => {
                    let x = sc.pts.len() as u32;
                    if k == 0 {
                        let short = v3 && r.get(1)? == 0;
                        let vbit = r.position();
                        let (dx, dy, dz) = if short {
                            (r.get_signed(st)?, r.get_signed(st)?, r.get_signed(sh)?)
                        } else {
                            (r.get_signed(wt)?, r.get_signed(wt)?, r.get_signed(wh)?)
                        };
                        let p = if dx == sentinel && !short {
                            if dy != 0 || dz != 0 {
                                return Err(err(
                                    vbit,
                                    "escape",
                                    format!("dy = {dy}, dz = {dz}"),
                                    "dy = dz = 0 in an escape record",
                                ));
                            }
                            stats.escapes += 1;
                            if we == 0 {
                                absolute(r, "escape_vertex")?
                            } else {
                                let ebit = r.position();
                                let e = [
                                    r.get_signed(we)? as i64,
                                    r.get_signed(we)? as i64,
                                    r.get_signed(we)? as i64,
                                ];
                                let f = frame(&sc.pts, &sc.dummy, Gate::at(loops, g), lo, pred);
                                ctx.check_inside(f.vertex(e), ebit, "escape_residual")?
                            }
                        } else {
                            let f = frame(&sc.pts, &sc.dummy, Gate::at(loops, g), lo, pred);
                            ctx.check_inside(
                                f.vertex([dx as i64, dy as i64, dz as i64]),
                                vbit,
                                "residual",
                            )?
                        };
                        sc.pts.push(p);
                        sc.dummy.push(false);
                        stats.new_vertices += 1;
                    } else {
                        sc.pts.push(DUMMY_POINT);
                        sc.dummy.push(true);
                    }
                    let n = loops.push(x, a);
                    loops.opp[g as usize] = b;
                    loops.link(g, n);
                    loops.link(n, gn);
                    len += 1;
                    x
                }
                1 | 4 if len == 3 => {
                    return Err(err(
                        bit,
                        "op",
                        if k == 4 { "R" } else { "L" }.into(),
                        "C, E, S or D on a loop of 3 vertices",
                    ))
                }
                4 => {
                    let x = loops.vert[nn as usize];
                    loops.opp[g as usize] = b;
                    loops.link(g, nn);
                    len -= 1;
                    x
                }
                1 => {
                    let x = loops.vert[pn as usize];
                    loops.opp[pn as usize] = a;
                    loops.link(pn, gn);
                    g = pn;
                    len -= 1;
                    x
                }
                2 => {
                    if len != 3 {
                        return Err(err(
                            bit,
                            "op",
                            format!("E on a loop of {len} vertices"),
                            "E only on a loop of 3 vertices",
                        ));
                    }
                    let x = loops.vert[pn as usize];
                    emit(out, &sc.pts, [b, a, x], total, bit)?;
                    match sc.stack.pop() {
                        Some((ng, nl)) => {
                            g = ng;
                            len = nl;
                            continue;
                        }
                        None => break,
                    }
                }
                _ => {
                    let sbit = r.position();
                    let backward = r.get(1)? == 1;
                    let steps = r.get(ws)? + 2;
                    // n_k with n_0 = b: forward k = steps, backward k = len - 1 - steps.
                    let half = (len - 1) / 2;
                    if len < 5 || steps > half || (backward && 2 * steps == len - 1) {
                        return Err(err(
                            sbit,
                            "split_steps",
                            format!("{} {steps}", if backward { "backward" } else { "forward" }),
                            "2..=(len - 1) / 2 steps the shorter way round the loop (backward: strictly shorter)",
                        ));
                    }
                    let (s, kk) = if backward {
                        let mut s = g;
                        for _ in 0..steps {
                            s = loops.prev[s as usize];
                        }
                        (s, len - 1 - steps)
                    } else {
                        let mut s = gn;
                        for _ in 0..steps {
                            s = loops.next[s as usize];
                        }
                        (s, steps)
                    };
                    let x = loops.vert[s as usize];
                    let sp = loops.prev[s as usize];
                    let v2 = loops.push(x, a);
                    loops.link(v2, gn);
                    loops.link(sp, v2);
                    loops.opp[g as usize] = b;
                    loops.link(g, s);
                    sc.stack.push((v2, kk + 1));
                    len -= kk;
                    x
                }
            };
            emit(out, &sc.pts, [b, a, x], total, bit)?;
        }
    }
    Ok(())
}

#[inline]
fn emit(
    out: &mut Vec<LatticeTriangle>,
    pts: &[LatticePoint],
    t: [u32; 3],
    total: usize,
    bit: u64,
) -> Result<(), PayloadError> {
    let tri = t.map(|i| pts[i as usize]);
    if tri[0][0] == DUMMY_POINT[0] || tri[1][0] == DUMMY_POINT[0] || tri[2][0] == DUMMY_POINT[0] {
        return Ok(());
    }
    if out.len() >= total {
        return Err(err(
            bit,
            "op",
            "a real triangle".into(),
            "no more than triangle_count real triangles",
        ));
    }
    out.push(tri);
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::header::Profile;
    use crate::pack::{pack_mesh, PackOptions};
    use crate::strip::{build_strips, StripEdge, StripStep};
    use proptest::prelude::*;
    use uts_mesh::{procedural, Edges};

    fn decode_bytes(
        ctx: &BlockContext,
        kind: u8,
        bytes: &[u8],
    ) -> Result<Vec<LatticeTriangle>, PayloadError> {
        let buf = padded(bytes.to_vec());
        let mut r = BitReader::new(&buf, bytes.len());
        let mut out = Vec::new();
        let mut st = BlockStats::default();
        decode(
            ctx,
            kind,
            &mut r,
            &mut out,
            &mut st,
            &mut Scratch::default(),
        )?;
        Ok(out)
    }

    /// The traversal payloads of an icosphere's blocks, with their contexts.
    fn sample_blocks() -> Vec<(BlockContext, u8, Vec<u8>, Vec<LatticeTriangle>)> {
        let m = procedural::icosphere(2);
        let lat = crate::Lattice::new(glam::DVec3::splat(-1.1), 0.01);
        let pts: Vec<LatticePoint> = m.positions.iter().map(|&p| lat.quantize(p)).collect();
        let e = Edges::build(&m);
        let strips: Vec<LatticeStrip> = build_strips(&m, &e, 60)
            .iter()
            .map(|s| s.to_lattice(&pts))
            .collect();
        let mut out = Vec::new();
        let mut at = 0;
        while at < strips.len() {
            let mut n = 0;
            let mut end = at;
            while end < strips.len() && n + strips[end].len() <= 60 {
                n += strips[end].len();
                end += 1;
            }
            let block = &strips[at..end.max(at + 1)];
            at = end.max(at + 1);
            let tris: Vec<LatticeTriangle> = block.iter().flat_map(|s| s.triangles()).collect();
            let bbox = crate::fast_decode::exact_box(&tris);
            let mut w = BlockWidths::default();
            let mut st = BlockStats::default();
            let (p, _, _, kind) =
                encode(block, bbox, &mut w, &mut st).expect("icosphere patches traverse");
            let ctx = BlockContext {
                triangle_count: tris.len() as u32,
                bbox,
                widths: w,
            };
            out.push((ctx, kind, p, tris));
        }
        out
    }

    #[test]
    fn op_ranks_are_a_permutation_per_context() {
        for p in 0..6u8 {
            let mut seen = [false; 6];
            for k in 0..6 {
                let op = OP_BY_RANK[p as usize][k];
                assert!(!seen[op as usize]);
                seen[op as usize] = true;
                assert_eq!(rank_of(p, op), k as u32);
            }
        }
    }

    #[test]
    fn traversal_roundtrips_the_blocks_triangles() {
        for (ctx, kind, p, tris) in sample_blocks() {
            let got = decode_bytes(&ctx, kind, &p).expect("decodes");
            assert!(same_triangles(&tris, &got));
        }
    }

    #[test]
    fn a_patch_with_a_pinch_vertex_still_traverses() {
        // Two triangles sharing only a vertex: one fan each.
        let p = |x: i32, y: i32| [x, y, 0];
        let strips = vec![
            LatticeStrip {
                base: [p(0, 0), p(4, 0), p(2, 2)],
                steps: vec![],
            },
            LatticeStrip {
                base: [p(2, 2), p(4, 4), p(0, 4)],
                steps: vec![StripStep {
                    edge: StripEdge::BC,
                    vertex: p(2, 6),
                }],
            },
        ];
        let tris: Vec<LatticeTriangle> = strips.iter().flat_map(|s| s.triangles()).collect();
        let bbox = crate::fast_decode::exact_box(&tris);
        let mut w = BlockWidths::default();
        let mut st = BlockStats::default();
        let (bytes, _, c, kind) = encode(&strips, bbox, &mut w, &mut st).expect("traverses");
        assert_eq!(c.components, 2);
        let ctx = BlockContext {
            triangle_count: 3,
            bbox,
            widths: w,
        };
        assert!(same_triangles(
            &tris,
            &decode_bytes(&ctx, kind, &bytes).unwrap()
        ));
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(2000))]

        /// Any payload, kind and widths (in their header ranges) end in
        /// triangles or an error, never a panic or an endless loop.
        #[test]
        fn arbitrary_payloads_never_panic(
            bytes in proptest::collection::vec(any::<u8>(), 0..300),
            wb in 0u32..=15, wr in 2u32..=16, wh in 2u32..=16, ws in 0u32..=16, count in 1u32..200,
            pred in 1u8..=3, we in 0u8..=16,
        ) {
            let kind = pred | we << 2;
            let ctx = BlockContext {
                triangle_count: count,
                bbox: [[0; 3], [(1 << wb) - 1; 3]],
                widths: BlockWidths { strip: ws, base: wb, resid: wr, index: wh },
            };
            let _ = decode_bytes(&ctx, kind, &bytes);
        }

        /// Bit flips of valid payloads (with the CRC bypassed) end in
        /// triangles or an error, never a panic.
        #[test]
        fn flipped_payloads_never_panic(block in 0usize..8, flips in proptest::collection::vec(any::<usize>(), 1..4)) {
            let blocks = sample_blocks();
            let (ctx, kind, p, _) = &blocks[block % blocks.len()];
            let mut p = p.clone();
            for f in flips {
                let n = p.len() * 8;
                p[(f % n) / 8] ^= 1 << (f % 8);
            }
            let _ = decode_bytes(ctx, *kind, &p);
        }
    }

    #[test]
    fn a_triangle_snapped_to_a_segment_leaves_its_block_traversable() {
        // A 20 x 20 grid, 10 LSB per cell; one vertex moved 0.125 LSB from
        // its neighbour, so the two triangles on their edge snap to
        // segments. The traversal covers the rest of the block; those two
        // go to a strip block of their own, and the file decodes to the
        // snapped input.
        let dl = 0.0008f32;
        let mut m = procedural::grid(20, 20, 10.0 * dl);
        let moved = 10 * 21 + 10;
        m.positions[moved] = m.positions[moved + 1] - glam::Vec3::new(dl / 8.0, 0.0, 0.0);
        let opts = PackOptions::new(25.0 * dl as f64).with_profile(Profile::Compact2);
        enable_analysis();
        let _ = take_analysis();
        let (bytes, h, s) = pack_mesh(&m, &opts, Vec::new()).unwrap();
        let (c, fell_back, _) = take_analysis();
        assert_eq!((s.totals.blocks, fell_back), (2, 1));
        assert!(c.components >= 1);
        let tris = crate::BlockReader::open(std::io::Cursor::new(&bytes))
            .unwrap()
            .read_all_triangles()
            .unwrap();
        let e = crate::pack::measure_decoded_error(&m, &h.lattice, &tris).unwrap();
        assert!(e.max_error_lsb <= 0.5 + 1e-3, "{e:?}");
    }

    #[test]
    fn traversal_is_smaller_than_strips_and_every_block_traverses() {
        for m in [procedural::grid(60, 60, 0.01), procedural::icosphere(5)] {
            let size = |p: Profile| {
                let opts = PackOptions::new(0.02)
                    .with_profile(p)
                    .with_block_triangles(4096);
                pack_mesh(&m, &opts, Vec::new()).unwrap().0.len()
            };
            let strips = size(Profile::Compact);
            enable_analysis();
            let _ = take_analysis();
            let traversal = size(Profile::Compact2);
            let (c, fell_back, _) = take_analysis();
            assert_eq!(fell_back, 0);
            assert!(c.components >= 1);
            assert!(
                traversal < strips,
                "compact2 {traversal} B, compact {strips} B"
            );
        }
    }
}
