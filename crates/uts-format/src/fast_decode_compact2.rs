//! The fast decoder of `compact2` traversal blocks (format-spec §13, block
//! kinds 1..=3): the same bitstream and the same triangles, in the same
//! order, as the checked decoder [`crate::profile_compact2::decode`], with
//! the per-vertex arithmetic made cheap once the block's header has proven
//! the value ranges.
//!
//! What the header proves (checked again here, [`Fallback`] otherwise):
//! the block box's extent is below 2^15 (`w_base <= 15`), every residual
//! and escape residual is at most 16 bits, so with every decoded vertex
//! inside the box (checked per vertex, as the checked decoder does) every
//! coordinate difference is below 2^15, every normal component below 2^31,
//! the apex's cross product below 2^47 and a height numerator below 2^49;
//! no product overflows `i64`. What makes it fast:
//!
//! - no integer division on the way from one vertex to the next (the
//!   loop's critical path: each new vertex is a corner of the next gate).
//!   Every `round_div(n, d)` takes an `f64` estimate (a product with a
//!   reciprocal that does not wait for the numerator: `1 / n_h` for the
//!   height, `1.732 / |n|` for the apex's three quotients) and checks it
//!   exactly in integers ([`round_div_est`]); the check is a branch the
//!   CPU predicts, and a missed estimate takes the exact integer quotient,
//!   so the result is the checked decoder's for every input, whatever the
//!   estimate. `isqrt` of a squared normal is the `f64` length corrected
//!   against the exact square without a branch ([`isqrt_from`]);
//! - the op code is one table look-up on the next five bits, by the
//!   previous op (the version-3 ranks) ([`OP_TABLE_V3`]);
//! - the loops are one array of nodes (vertex, opposite, next, previous),
//!   read field by field, and the vertices are 16-byte points written and
//!   read whole, so that reading what the previous op just wrote forwards
//!   from its stores; both are slices with their own counters (grown when
//!   full), so stores do not make the loop reload vector headers;
//! - triangles go straight into the caller's vector (its spare capacity,
//!   at most `triangle_count`), and the exact box is checked once per
//!   block on the output ([`exact_box_points`], vectorised);
//! - the loop is compiled twice, for the x86-64 baseline and for AVX2 and
//!   BMI2 (chosen at run time as the paper kernel is).
//!
//! Any condition the checked decoder rejects (a vertex outside the box, an
//! L or R on a loop of three, an E on a longer loop, a bad split, one real
//! triangle too many, bad short widths, a non-zero escape tail, running
//! out of bits, bad padding, an inexact box) makes this decoder return
//! [`Fallback`]; the caller then reruns the checked decoder, which reports
//! the typed error. Past the payload the reader reads the buffer's zero
//! padding (or 0); every op consumes at least one bit and the position is
//! checked against the payload's end once per op, so a payload that runs
//! out ends the loop. The property tests hold this decoder to the checked
//! one, kernel by kernel, on valid and damaged blocks (`tests` below).

use crate::block::{BlockContext, BlockStats};
use crate::fast_decode::{exact_box_points, finish_end, mask, sext, Fallback, WordBits};
use crate::fast_decode_paper::Kernel;
use crate::lattice::LatticeTriangle;
use crate::profile_compact2::{
    KIND_V3, MAX_BASE_BITS, MAX_RESIDUAL_BITS, MAX_SPLIT_BITS, OP_BY_RANK, PRED_EQUILATERAL,
    PRED_PARALLELOGRAM,
};

/// The x coordinate of a dummy vertex (never a valid coordinate: the
/// checked decoder's `DUMMY_POINT`).
const DUMMY: i32 = i32::MIN;

/// One node of a boundary loop: its vertex, the vertex opposite the loop
/// edge that starts at it, and its loop neighbours.
#[derive(Clone, Copy, Debug, Default)]
struct Node {
    vert: u32,
    opp: u32,
    next: u32,
    prev: u32,
}

/// Reusable memory of the fast traversal decoder.
#[derive(Debug, Default)]
pub(crate) struct Scratch {
    pts: Vec<Point>,
    nodes: Vec<Node>,
    stack: Vec<(u32, u32)>,
}

/// The ops, by their code in the version-2 code (C L E S R D).
const OP_C: u8 = 0;
const OP_L: u8 = 1;
const OP_E: u8 = 2;
const OP_R: u8 = 4;
const OP_D: u8 = 5;

/// Ops and code lengths by the previous op (rows 0..=5; 6 and 7 unused)
/// and the next five bits: `op | length << 4` (the op code is the number
/// of 1 bits before the first 0, at most 5; `version 3`: the rank of the
/// op after the previous one, [`OP_BY_RANK`]).
const fn op_table(v3: bool) -> [[u8; 32]; 8] {
    let mut t = [[0u8; 32]; 8];
    let mut row = 0;
    while row < 8 {
        let mut b = 0;
        while b < 32 {
            let code = (b as u32).trailing_ones();
            let len = if code == 5 { 5 } else { code + 1 };
            let op = if v3 && row < 6 {
                OP_BY_RANK[row][code as usize]
            } else {
                code as u8
            };
            t[row][b] = op | (len as u8) << 4;
            b += 1;
        }
        row += 1;
    }
    t
}

/// [`op_table`] of the version-3 code.
const OP_TABLE_V3: [[u8; 32]; 8] = op_table(true);
/// [`op_table`] of the version-2 code (op = code).
const OP_TABLE_V2: [[u8; 32]; 8] = op_table(false);

type V3 = [i64; 3];

#[inline(always)]
fn sub3(x: V3, y: V3) -> V3 {
    [x[0] - y[0], x[1] - y[1], x[2] - y[2]]
}

#[inline(always)]
fn cross3(x: V3, y: V3) -> V3 {
    [
        x[1] * y[2] - x[2] * y[1],
        x[2] * y[0] - x[0] * y[2],
        x[0] * y[1] - x[1] * y[0],
    ]
}

/// A decoded vertex, padded to 16 bytes: written and read whole, so that
/// reading a vertex just written forwards from the one store.
type Point = [i32; 4];

#[inline(always)]
fn wide(p: Point) -> V3 {
    [p[0] as i64, p[1] as i64, p[2] as i64]
}

/// The integer nearest to `x` (ties to even) for `|x| < 2^51`: `x` plus
/// 1.5 * 2^52 has unit spacing there, so its bits minus those of 1.5 *
/// 2^52 are the rounded value (cheaper than a saturating `as` cast).
#[inline(always)]
fn nearest(x: f64) -> i64 {
    (x + MAGIC).to_bits() as i64 - MAGIC.to_bits() as i64
}

/// 1.5 * 2^52 (see [`nearest`]).
const MAGIC: f64 = 6_755_399_441_055_744.0;

/// `round_div(n, d)` (the checked decoder's: `n / d` rounded to nearest,
/// halves away from zero) from an estimate `q`, for `d != 0` and `|n|,
/// |d|, |q d| < 2^60`: `q` itself when it is the rounded quotient, else the
/// exact integer quotient ([`round_div_exact`]). The test is one multiply
/// and two comparisons behind a branch that the CPU predicts, so the
/// decode goes on with the estimate at once (the loop's critical path is
/// the chain from one vertex to the next).
#[inline(always)]
pub(crate) fn round_div_est(n: i64, d: i64, q: i64) -> i64 {
    let (nn, dd) = if d < 0 { (-n, -d) } else { (n, d) };
    // With e = n - q d, q is the rounded quotient iff -d <= 2e < d
    // (n >= 0) or -d < 2e <= d (n < 0), for d > 0.
    let t = 2 * (nn - q * dd);
    let s = (nn < 0) as i64;
    if (t >= dd + s) | (t < s - dd) {
        return round_div_exact(n, d);
    }
    q
}

/// The checked decoder's `round_div`, out of line (an estimate missed).
#[cold]
#[inline(never)]
fn round_div_exact(n: i64, d: i64) -> i64 {
    crate::profile_compact2::round_div(n, d)
}

/// [`round_div_est`] with the `f64` quotient as the estimate (for tests:
/// the decoder multiplies by reciprocals).
#[cfg(test)]
pub(crate) fn round_div_f64(n: i64, d: i64) -> i64 {
    round_div_est(n, d, nearest(n as f64 / d as f64))
}

/// floor(sqrt(v)) from `len`, the `f64` square root of `v` (for `v < 3 *
/// 2^62` within 2^-19 of the exact one, so the integer nearest to `len -
/// 1/2` is within one of the result), corrected against the exact square
/// in `u64` without a branch.
#[inline(always)]
pub(crate) fn isqrt_from(len: f64, v: u64) -> u64 {
    let x = nearest(len - 0.5).max(0) as u64;
    let x = x - (x * x > v) as u64;
    x + ((x + 1) * (x + 1) <= v) as u64
}

/// `round_div(1732 c_i, d)` for the three components of `c` and `d > 0`
/// from the estimates `c_i k`: [`round_div_est_pos`] of the three at once,
/// one branch for all three (any missed estimate: the three exact
/// quotients).
#[inline(always)]
fn apex_offsets(c: V3, d: i64, k: f64) -> V3 {
    let n = [1732 * c[0], 1732 * c[1], 1732 * c[2]];
    let q = [
        nearest(c[0] as f64 * k),
        nearest(c[1] as f64 * k),
        nearest(c[2] as f64 * k),
    ];
    if missed(n[0], d, q[0]) | missed(n[1], d, q[1]) | missed(n[2], d, q[2]) {
        return apex_offsets_exact(n, d);
    }
    q
}

/// The three exact quotients of [`apex_offsets`] (an estimate missed).
#[cold]
#[inline(never)]
fn apex_offsets_exact(n: V3, d: i64) -> V3 {
    n.map(|n| crate::profile_compact2::round_div(n, d))
}

/// Whether `q` is not `round_div(n, d)`, for `d > 0` (the test of
/// [`round_div_est`] without the sign change of `d`; a function, not a
/// closure: closures do not inherit the AVX2 kernel's target features).
#[inline(always)]
fn missed(n: i64, d: i64, q: i64) -> bool {
    let t = 2 * (n - q * d);
    let s = (n < 0) as i64;
    (t >= d + s) | (t < s - d)
}

/// [`round_div_est`] through [`missed`], for `d > 0` (for tests).
#[cfg(test)]
fn round_div_est_pos(n: i64, d: i64, q: i64) -> i64 {
    if missed(n, d, q) {
        return round_div_exact(n, d);
    }
    q
}

/// The squared length of a normal (components below 2^31 in magnitude:
/// exact in `u64`) and its `f64` length.
#[inline(always)]
fn norm(n: V3) -> (u64, f64) {
    let v = (n[0] * n[0]) as u64 + (n[1] * n[1]) as u64 + (n[2] * n[2]) as u64;
    let f = [n[0] as f64, n[1] as f64, n[2] as f64];
    (v, (f[0] * f[0] + f[1] * f[1] + f[2] * f[2]).sqrt())
}

/// The equilateral apex on edge `a -> b` on the side of `(b - a) x n` (the
/// checked decoder's `apex`: `(a + b + round_div(1732 c, 1000 s)) / 2`
/// with `c = (b - a) x n`, `s = isqrt(|n|^2)`), in the proven range. The
/// estimates of the three quotients are `1.732 c / |n|` (one reciprocal of
/// the `f64` length, which does not wait for the integer root).
#[inline(always)]
fn apex(a: V3, b: V3, n: V3) -> V3 {
    let (v, len) = norm(n);
    if v == 0 {
        return [(a[0] + b[0]) >> 1, (a[1] + b[1]) >> 1, (a[2] + b[2]) >> 1];
    }
    let d = 1000 * isqrt_from(len, v) as i64;
    // The estimates divide by the integer nearest to `len - 1/2` (as an
    // `f64`, at least 1): nearly always `isqrt(v)` itself, so that they
    // miss only near a tie, where dividing by `len` missed in about one
    // vertex in 15 (`d / 1000` is up to 1 below `len`).
    let s = (len - 0.5 + MAGIC) - MAGIC;
    let k = 1.732 / if s < 1.0 { 1.0 } else { s };
    let c = cross3(sub3(b, a), n);
    let q = apex_offsets(c, d, k);
    [
        (a[0] + b[0] + q[0]) >> 1,
        (a[1] + b[1] + q[1]) >> 1,
        (a[2] + b[2] + q[2]) >> 1,
    ]
}

/// A new vertex's frame: prediction `p`, plane normal `n` (zero: no plane)
/// and the point `a` the plane passes through.
#[derive(Clone, Copy)]
struct Frame {
    p: V3,
    n: V3,
    a: V3,
}

impl Frame {
    /// The vertex of residual `d` (the checked decoder's `Frame::vertex`):
    /// the height axis `h` is the first largest normal component.
    #[inline(always)]
    fn vertex(&self, d: V3) -> V3 {
        let (n0, n1, n2) = (self.n[0].abs(), self.n[1].abs(), self.n[2].abs());
        if n2 > n0.max(n1) {
            self.vertex_h::<0, 1, 2>(d)
        } else if n1 > n0 {
            self.vertex_h::<2, 0, 1>(d)
        } else {
            self.vertex_h::<1, 2, 0>(d)
        }
    }

    /// [`Frame::vertex`] for tangent axes `T1`, `T2` and height axis `H`.
    #[inline(always)]
    fn vertex_h<const T1: usize, const T2: usize, const H: usize>(&self, d: V3) -> V3 {
        let x1 = self.p[T1] + d[0];
        let x2 = self.p[T2] + d[1];
        let nh = self.n[H];
        let base = if nh == 0 {
            self.p[H]
        } else {
            // The reciprocal does not wait for the numerator.
            let inv = 1.0 / nh as f64;
            let num = self.n[T1] * (x1 - self.a[T1]) + self.n[T2] * (x2 - self.a[T2]);
            self.a[H] - round_div_est(num, nh, nearest(num as f64 * inv))
        };
        let mut v = [0i64; 3];
        v[T1] = x1;
        v[T2] = x2;
        v[H] = base + d[2];
        v
    }
}

/// The frame at a gate (the checked decoder's `frame`, format-spec §13.4),
/// from the gate's node `g` and the next node `gn`; `pts` holds only
/// in-box real vertices and dummies.
#[inline(always)]
fn frame(pts: &[Point], nodes: &[Node], g: u32, gn: u32, lo: [i32; 3], pred: u8) -> Frame {
    // Field by field: a whole-node load would span the previous op's
    // narrower stores to it and stall store forwarding.
    let ng = &nodes[g as usize];
    let (a, b, o) = (ng.vert, nodes[gn as usize].vert, ng.opp);
    let (pa, pb, po) = (pts[a as usize], pts[b as usize], pts[o as usize]);
    if pa[0] != DUMMY && pb[0] != DUMMY && po[0] != DUMMY {
        let (a, b, o) = (wide(pa), wide(pb), wide(po));
        let n = cross3(sub3(b, a), sub3(o, a));
        let p = if pred == PRED_PARALLELOGRAM {
            [a[0] + b[0] - o[0], a[1] + b[1] - o[1], a[2] + b[2] - o[2]]
        } else {
            let eq = apex(a, b, n);
            if pred == PRED_EQUILATERAL {
                eq
            } else {
                [
                    (a[0] + b[0] - o[0] + eq[0]) >> 1,
                    (a[1] + b[1] - o[1] + eq[1]) >> 1,
                    (a[2] + b[2] - o[2] + eq[2]) >> 1,
                ]
            }
        };
        return Frame { p, n, a };
    }
    frame_border(pts, nodes, g, gn, lo)
}

/// The frame of a gate with a dummy among its ends or its opposite vertex.
#[cold]
#[inline(never)]
fn frame_border(pts: &[Point], nodes: &[Node], g: u32, gn: u32, lo: [i32; 3]) -> Frame {
    let pt = |i: u32| pts[i as usize];
    let real = |i: u32| pts[i as usize][0] != DUMMY;
    let (ng, ngn) = (nodes[g as usize], nodes[gn as usize]);
    let pn = nodes[ng.prev as usize];
    let (a_i, b_i) = (ng.vert, ngn.vert);
    let (p_i, po_i) = (pn.vert, pn.opp);
    let (c_i, co_i) = (nodes[ngn.next as usize].vert, ngn.opp);
    let normal = |x: u32, y: u32, z: u32| {
        (real(x) && real(y) && real(z)).then(|| {
            let (x, y, z) = (wide(pt(x)), wide(pt(y)), wide(pt(z)));
            cross3(sub3(y, x), sub3(z, x))
        })
    };
    let border = |e: u32, q: u32, n: Option<V3>| {
        let a = wide(pt(e));
        let p = if real(q) {
            let q = wide(pt(q));
            [2 * a[0] - q[0], 2 * a[1] - q[1], 2 * a[2] - q[2]]
        } else {
            a
        };
        Frame {
            p,
            n: n.unwrap_or([0; 3]),
            a,
        }
    };
    match (real(a_i), real(b_i)) {
        (true, true) => {
            let (a, b) = (wide(pt(a_i)), wide(pt(b_i)));
            match normal(p_i, a_i, po_i).or_else(|| normal(b_i, c_i, co_i)) {
                Some(n) => Frame {
                    p: apex(a, b, n),
                    n,
                    a,
                },
                None => Frame {
                    p: [(a[0] + b[0]) >> 1, (a[1] + b[1]) >> 1, (a[2] + b[2]) >> 1],
                    n: [0; 3],
                    a,
                },
            }
        }
        (true, false) => border(a_i, p_i, normal(p_i, a_i, po_i)),
        (false, true) => border(b_i, c_i, normal(b_i, c_i, co_i)),
        (false, false) => Frame {
            p: [lo[0] as i64, lo[1] as i64, lo[2] as i64],
            n: [0; 3],
            a: [0; 3],
        },
    }
}

/// Grows a scratch array (doubling) and returns it whole as a slice; the
/// decode loop works on slices with their own counters, so that its stores
/// do not make it reload the vectors' pointers and lengths.
#[cold]
#[inline(never)]
fn grow<T: Copy + Default>(v: &mut Vec<T>) -> &mut [T] {
    let n = v.len();
    v.resize(2 * n + 64, T::default());
    v
}

/// A vertex's residual read from the payload: the residual of its frame.
pub(crate) const RESID_FRAME: u8 = 0;
/// An escaped vertex (`w_escape > 0`): the escape residual of its frame.
pub(crate) const RESID_ESCAPED: u8 = 1;
/// An escaped vertex (`w_escape = 0`): its absolute coordinates.
pub(crate) const RESID_ABSOLUTE: u8 = 2;

/// The fields of a traversal payload in the order the decode loop reads
/// them ([`decode_body`]): from the bit-packed payload ([`PayloadBits`]) or
/// from the split transport's field streams
/// ([`crate::fast_decode_split::SplitFields`]). Every method is inlined
/// into the loop; [`Fallback`] ends the decode (the checked decoder then
/// decides).
pub(crate) trait Fields {
    /// Reads what precedes the first component (the version-3 code's
    /// short widths).
    fn start(&mut self) -> Result<(), Fallback>;
    /// Whether the payload's end was passed (checked before every op).
    fn over(&self) -> bool;
    /// The next op (C L E S R D as 0..=5), after op `prev`.
    fn op(&mut self, prev: u8) -> Result<u8, Fallback>;
    /// An absolute vertex (`lo` plus three `w_base`-bit offsets).
    fn absolute(&mut self) -> Result<V3, Fallback>;
    /// A C op's vertex: a residual and its kind ([`RESID_FRAME`],
    /// [`RESID_ESCAPED`]) or absolute coordinates ([`RESID_ABSOLUTE`]).
    fn residual(&mut self) -> Result<(V3, u8), Fallback>;
    /// An S op's direction (backward) and steps (the field plus 2).
    fn split(&mut self) -> Result<(bool, u32), Fallback>;
    /// A component ended; `done`: the block has all its triangles.
    fn component_end(&mut self, done: bool) -> Result<(), Fallback>;
    /// The payload bits used, once the last component ended.
    fn finish(&mut self) -> Result<u64, Fallback>;
}

/// [`Fields`] of a bit-packed payload (padded).
pub(crate) struct PayloadBits<'a> {
    r: WordBits<'a>,
    len_bits: u64,
    table: &'static [[u8; 32]; 8],
    lo: [i32; 3],
    v3: bool,
    sentinel: i64,
    wb: u32,
    we: u32,
    ws: u32,
    wt: u32,
    wh: u32,
    st: u32,
    sh: u32,
}

impl<'a> PayloadBits<'a> {
    /// The reader of payload `buf` (padded; `len` payload bytes) of a
    /// block of `kind` with the widths of `ctx` (in their header ranges).
    #[inline(always)]
    pub(crate) fn new(
        ctx: &BlockContext,
        kind: u8,
        buf: &'a [u8],
        len: usize,
    ) -> Result<PayloadBits<'a>, Fallback> {
        let w = ctx.widths;
        let v3 = kind & KIND_V3 != 0;
        let wt = w.resid.clamp(1, 63);
        Ok(PayloadBits {
            r: WordBits::new(buf, len)?,
            len_bits: len as u64 * 8,
            table: if v3 { &OP_TABLE_V3 } else { &OP_TABLE_V2 },
            lo: ctx.bbox[0],
            v3,
            sentinel: -(1i64 << (wt - 1)),
            wb: w.base,
            we: ((kind >> 2) & 31) as u32,
            ws: w.strip,
            wt: w.resid,
            wh: w.index,
            st: w.resid,
            sh: w.index,
        })
    }
}

impl Fields for PayloadBits<'_> {
    #[inline(always)]
    fn start(&mut self) -> Result<(), Fallback> {
        if self.v3 {
            let b = self.r.get(8);
            let (st, sh) = ((b & 15) as u32, (b >> 4) as u32);
            if !(1..=self.wt).contains(&st) || !(1..=self.wh).contains(&sh) {
                return Err(Fallback);
            }
            (self.st, self.sh) = (st, sh);
        }
        Ok(())
    }

    #[inline(always)]
    fn over(&self) -> bool {
        self.r.position() > self.len_bits
    }

    #[inline(always)]
    fn op(&mut self, prev: u8) -> Result<u8, Fallback> {
        let e = self.table[(prev & 7) as usize][(self.r.peek() & 31) as usize];
        self.r.skip((e >> 4) as u32);
        Ok(e & 15)
    }

    #[inline(always)]
    fn absolute(&mut self) -> Result<V3, Fallback> {
        let (wd, wb, lo) = (self.r.peek(), self.wb, self.lo);
        self.r.skip(3 * wb);
        Ok([
            lo[0] as i64 + (wd & mask(wb)) as i64,
            lo[1] as i64 + ((wd >> wb) & mask(wb)) as i64,
            lo[2] as i64 + ((wd >> (2 * wb)) & mask(wb)) as i64,
        ])
    }

    #[inline(always)]
    fn residual(&mut self) -> Result<(V3, u8), Fallback> {
        let wd = self.r.peek();
        let v3 = self.v3;
        let short = v3 && wd & 1 == 0;
        let wd = wd >> v3 as u32;
        let (t, hh) = if short {
            (self.st, self.sh)
        } else {
            (self.wt, self.wh)
        };
        // Two's complement fields of t, t and hh bits (the left shift
        // drops the bits above each field).
        let dx = ((wd << (64 - t)) as i64) >> (64 - t);
        let dy = ((wd << (64 - 2 * t)) as i64) >> (64 - t);
        let dz = ((wd << (64 - 2 * t - hh)) as i64) >> (64 - hh);
        self.r.skip(v3 as u32 + 2 * t + hh);
        if dx == self.sentinel && !short {
            if dy != 0 || dz != 0 {
                return Err(Fallback);
            }
            let we = self.we;
            if we == 0 {
                return Ok((self.absolute()?, RESID_ABSOLUTE));
            }
            let wd = self.r.peek();
            self.r.skip(3 * we);
            let e = [
                sext(wd & mask(we), we),
                sext((wd >> we) & mask(we), we),
                sext((wd >> (2 * we)) & mask(we), we),
            ];
            return Ok((e, RESID_ESCAPED));
        }
        Ok(([dx, dy, dz], RESID_FRAME))
    }

    #[inline(always)]
    fn split(&mut self) -> Result<(bool, u32), Fallback> {
        let wd = self.r.peek();
        self.r.skip(1 + self.ws);
        Ok((wd & 1 == 1, ((wd >> 1) & mask(self.ws)) as u32 + 2))
    }

    #[inline(always)]
    fn component_end(&mut self, _done: bool) -> Result<(), Fallback> {
        Ok(())
    }

    #[inline(always)]
    fn finish(&mut self) -> Result<u64, Fallback> {
        finish_end(&self.r)
    }
}

/// Decodes a traversal payload (`buf` padded, `len` payload bytes) into
/// `out` (cleared first); returns the payload bits used, or [`Fallback`]
/// (with `out` empty) when the checked decoder must decide.
pub(crate) fn decode(
    ctx: &BlockContext,
    kind: u8,
    buf: &[u8],
    len: usize,
    out: &mut Vec<LatticeTriangle>,
    sc: &mut Scratch,
    stats: &mut BlockStats,
) -> Result<u64, Fallback> {
    decode_with(
        crate::fast_decode_paper::kernel(),
        ctx,
        kind,
        buf,
        len,
        out,
        sc,
        stats,
    )
}

/// [`decode`] with the given kernel: the decode loop compiled for the
/// x86-64 baseline, or for AVX2 and BMI2 (three-operand shifts and
/// floating point, a vectorised exact box), chosen as the paper kernel is
/// (the CPU, and `UTS_DECODE_KERNEL=portable`).
#[allow(clippy::too_many_arguments)]
pub(crate) fn decode_with(
    k: Kernel,
    ctx: &BlockContext,
    kind: u8,
    buf: &[u8],
    len: usize,
    out: &mut Vec<LatticeTriangle>,
    sc: &mut Scratch,
    stats: &mut BlockStats,
) -> Result<u64, Fallback> {
    let r = match k {
        Kernel::Portable => decode_portable(ctx, kind, buf, len, out, sc),
        #[cfg(target_arch = "x86_64")]
        Kernel::Avx2 => {
            assert!(crate::fast_decode_paper_avx2::available());
            // SAFETY: the CPU has AVX2, BMI1 and BMI2 (checked above).
            unsafe { decode_avx2(ctx, kind, buf, len, out, sc) }
        }
    };
    match r {
        Ok((bits, counts)) => {
            stats.strips += counts[0];
            stats.new_vertices += counts[1];
            stats.escapes += counts[2];
            Ok(bits)
        }
        Err(e) => {
            out.clear();
            Err(e)
        }
    }
}

/// Payload bits used and the counts of components, vertices sent and
/// escapes.
pub(crate) type Decoded = (u64, [u32; 3]);

/// [`decode_body`] for the x86-64 baseline.
#[inline(never)]
fn decode_portable(
    ctx: &BlockContext,
    kind: u8,
    buf: &[u8],
    len: usize,
    out: &mut Vec<LatticeTriangle>,
    sc: &mut Scratch,
) -> Result<Decoded, Fallback> {
    let src = PayloadBits::new(ctx, kind, buf, len)?;
    decode_body(ctx, kind, src, out, sc).map(|(d, _)| d)
}

/// [`decode_body`] compiled for AVX2 and BMI2.
///
/// # Safety
/// The CPU must support AVX2, BMI1 and BMI2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,bmi1,bmi2")]
unsafe fn decode_avx2(
    ctx: &BlockContext,
    kind: u8,
    buf: &[u8],
    len: usize,
    out: &mut Vec<LatticeTriangle>,
    sc: &mut Scratch,
) -> Result<Decoded, Fallback> {
    let src = PayloadBits::new(ctx, kind, buf, len)?;
    decode_body(ctx, kind, src, out, sc).map(|(d, _)| d)
}

/// The decode loop: the checked decoder's, op by op, reading its fields
/// from `src` (the bit-packed payload, or the split transport's streams),
/// which it returns (by value, so that the loop keeps its state in
/// registers).
#[inline(always)]
pub(crate) fn decode_body<S: Fields>(
    ctx: &BlockContext,
    kind: u8,
    mut src: S,
    out: &mut Vec<LatticeTriangle>,
    sc: &mut Scratch,
) -> Result<(Decoded, S), Fallback> {
    let total = ctx.triangle_count as usize;
    let w = ctx.widths;
    let (wb, wt, wh, ws) = (w.base, w.resid, w.index, w.strip);
    let (pred, we, v3) = (kind & 3, ((kind >> 2) & 31) as u32, kind & KIND_V3 != 0);
    let [lo, hi] = ctx.bbox;
    // The ranges the arithmetic below relies on (the header checks them).
    if pred == 0
        || wb > MAX_BASE_BITS
        || !(2..=MAX_RESIDUAL_BITS).contains(&wt)
        || !(2..=MAX_RESIDUAL_BITS).contains(&wh)
        || ws > MAX_SPLIT_BITS
        || we > MAX_RESIDUAL_BITS
        || (0..3).any(|k| hi[k] < lo[k] || hi[k] as i64 - lo[k] as i64 >= 1 << MAX_BASE_BITS)
    {
        return Err(Fallback);
    }
    let ext = [
        (hi[0] as i64 - lo[0] as i64) as u64,
        (hi[1] as i64 - lo[1] as i64) as u64,
        (hi[2] as i64 - lo[2] as i64) as u64,
    ];
    let _ = (wt, wh, ws, we, v3);
    src.start()?;
    out.clear();
    out.reserve(total);
    let spare = &mut out.spare_capacity_mut()[..total];
    let mut nout = 0usize;
    sc.stack.clear();
    let pts_v = &mut sc.pts;
    let nodes_v = &mut sc.nodes;
    let stack = &mut sc.stack;
    if pts_v.len() < total / 2 + 64 {
        pts_v.resize(total / 2 + 64, [0; 4]);
    }
    if nodes_v.len() < 64 {
        nodes_v.resize(64, Node::default());
    }
    let mut pts: &mut [Point] = pts_v;
    let mut nodes: &mut [Node] = nodes_v;
    let mut np = 0usize;
    let mut components = 0u32;
    let mut new_vertices = 0u32;
    let mut escapes = 0u32;
    // A real vertex (computed in `i64`) at index `np`; outside the box:
    // the checked decoder's error.
    macro_rules! real {
        ($v:expr) => {{
            let v: V3 = $v;
            if ((v[0] - lo[0] as i64) as u64 > ext[0])
                | ((v[1] - lo[1] as i64) as u64 > ext[1])
                | ((v[2] - lo[2] as i64) as u64 > ext[2])
            {
                return Err(Fallback);
            }
            if np == pts.len() {
                pts = grow(pts_v);
            }
            pts[np] = [v[0] as i32, v[1] as i32, v[2] as i32, 0];
            np += 1;
            (np - 1) as u32
        }};
    }
    // A node at index `nn`.
    macro_rules! node {
        ($nn:ident, $node:expr) => {{
            if $nn == nodes.len() {
                nodes = grow(nodes_v);
            }
            nodes[$nn] = $node;
            $nn += 1;
            ($nn - 1) as u32
        }};
    }
    // Triangle `[b, a, x]` unless it has a dummy corner; a real triangle
    // past `triangle_count`: the checked decoder's error.
    macro_rules! emit {
        ($t:expr) => {{
            let t: [u32; 3] = $t;
            let (p, q, u) = (pts[t[0] as usize], pts[t[1] as usize], pts[t[2] as usize]);
            let tri = [[p[0], p[1], p[2]], [q[0], q[1], q[2]], [u[0], u[1], u[2]]];
            if tri[0][0] != DUMMY && tri[1][0] != DUMMY && tri[2][0] != DUMMY {
                match spare.get_mut(nout) {
                    Some(slot) => {
                        slot.write(tri);
                    }
                    None => return Err(Fallback),
                }
                nout += 1;
            }
        }};
    }
    while nout < total {
        components += 1;
        let i0 = real!(src.absolute()?);
        let i1 = real!(src.absolute()?);
        let i2 = real!(src.absolute()?);
        new_vertices += 3;
        emit!([i0, i1, i2]);
        // The component's loop v0 -> v1 -> v2 (nodes 0, 1, 2), gate v0 -> v1.
        let mut nn = 0usize;
        node!(
            nn,
            Node {
                vert: i0,
                opp: i2,
                next: 1,
                prev: 2,
            }
        );
        node!(
            nn,
            Node {
                vert: i1,
                opp: i0,
                next: 2,
                prev: 0,
            }
        );
        node!(
            nn,
            Node {
                vert: i2,
                opp: i1,
                next: 0,
                prev: 1,
            }
        );
        let mut g = 0u32;
        let mut loop_len = 3u32;
        let mut prev = 0u8;
        loop {
            if src.over() {
                return Err(Fallback);
            }
            let op = src.op(prev)?;
            prev = op;
            // Field by field (see `frame`).
            let a = nodes[g as usize].vert;
            let gn = nodes[g as usize].next;
            let b = nodes[gn as usize].vert;
            let x = match op {
                OP_C | OP_D => {
                    let x = if op == OP_C {
                        let (d, tag) = src.residual()?;
                        let v = if tag == RESID_ABSOLUTE {
                            escapes += 1;
                            d
                        } else {
                            escapes += (tag == RESID_ESCAPED) as u32;
                            frame(pts, nodes, g, gn, lo, pred).vertex(d)
                        };
                        new_vertices += 1;
                        real!(v)
                    } else {
                        if np == pts.len() {
                            pts = grow(pts_v);
                        }
                        pts[np] = [DUMMY; 4];
                        np += 1;
                        (np - 1) as u32
                    };
                    let n = node!(
                        nn,
                        Node {
                            vert: x,
                            opp: a,
                            next: gn,
                            prev: g,
                        }
                    );
                    nodes[g as usize].opp = b;
                    nodes[g as usize].next = n;
                    nodes[gn as usize].prev = n;
                    loop_len += 1;
                    x
                }
                OP_L | OP_R if loop_len == 3 => return Err(Fallback),
                OP_R => {
                    let nx = nodes[gn as usize].next;
                    let x = nodes[nx as usize].vert;
                    nodes[g as usize].opp = b;
                    nodes[g as usize].next = nx;
                    nodes[nx as usize].prev = g;
                    loop_len -= 1;
                    x
                }
                OP_L => {
                    let pn = nodes[g as usize].prev;
                    let x = nodes[pn as usize].vert;
                    nodes[pn as usize].opp = a;
                    nodes[pn as usize].next = gn;
                    nodes[gn as usize].prev = pn;
                    g = pn;
                    loop_len -= 1;
                    x
                }
                OP_E => {
                    if loop_len != 3 {
                        return Err(Fallback);
                    }
                    let x = nodes[nodes[g as usize].prev as usize].vert;
                    emit!([b, a, x]);
                    match stack.pop() {
                        Some((sg, sl)) => {
                            g = sg;
                            loop_len = sl;
                            continue;
                        }
                        None => break,
                    }
                }
                _ => {
                    let (backward, steps) = src.split()?;
                    let half = (loop_len - 1) / 2;
                    if loop_len < 5 || steps > half || (backward && 2 * steps == loop_len - 1) {
                        return Err(Fallback);
                    }
                    let (s, kk) = if backward {
                        let mut s = g;
                        for _ in 0..steps {
                            s = nodes[s as usize].prev;
                        }
                        (s, loop_len - 1 - steps)
                    } else {
                        let mut s = gn;
                        for _ in 0..steps {
                            s = nodes[s as usize].next;
                        }
                        (s, steps)
                    };
                    let x = nodes[s as usize].vert;
                    let sp = nodes[s as usize].prev;
                    let v2 = node!(
                        nn,
                        Node {
                            vert: x,
                            opp: a,
                            next: gn,
                            prev: sp,
                        }
                    );
                    nodes[gn as usize].prev = v2;
                    nodes[sp as usize].next = v2;
                    nodes[g as usize].opp = b;
                    nodes[g as usize].next = s;
                    nodes[s as usize].prev = g;
                    stack.push((v2, kk + 1));
                    loop_len -= kk;
                    x
                }
            };
            emit!([b, a, x]);
        }
        src.component_end(nout >= total)?;
    }
    let bits = src.finish()?;
    // SAFETY: `emit!` wrote the first `nout` elements of the spare capacity
    // (`nout <= total <= capacity`).
    unsafe { out.set_len(nout) };
    // The stored box must be the exact box of the output triangles.
    if exact_box_points(out.as_flattened()) != ctx.bbox {
        return Err(Fallback);
    }
    Ok(((bits, [components, new_vertices, escapes]), src))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bits::padded;
    use crate::block::{damaged_block, decode_both_kind, Damaged, BLOCK_HEADER_BYTES};
    use crate::header::{test_header, Header, Profile};
    use crate::lattice::Lattice;
    use crate::profile_compact2::{isqrt, round_div};
    use crate::strip::{build_strips, LatticeStrip};
    use proptest::prelude::*;
    use uts_mesh::{procedural, Edges};

    fn header(version: u16) -> Header {
        test_header(Profile::Compact2, version, 31, 0, 4096)
    }

    /// The strips of one block of a jittered procedural surface (grid,
    /// icosphere or torus) quantized on a lattice of step `dl`: traversal
    /// blocks with every predictor, escapes where the step is fine, borders.
    fn block(
        shape: u8,
        size: u32,
        dl: f64,
        jitter: &[(f32, f32, f32)],
        max: usize,
    ) -> Vec<LatticeStrip> {
        let mut m = match shape % 3 {
            0 => procedural::grid(size + 1, size / 2 + 1, 0.1),
            1 => procedural::icosphere(size.min(4)),
            _ => procedural::torus(1.0, 0.4, size + 3, size / 2 + 3),
        };
        if !jitter.is_empty() {
            for (i, p) in m.positions.iter_mut().enumerate() {
                let j = jitter[i % jitter.len()];
                *p += glam::Vec3::new(j.0, j.1, j.2) * 0.03;
            }
        }
        let lat = Lattice::new(glam::DVec3::splat(-2.0), dl);
        let pts: Vec<_> = m.positions.iter().map(|&p| lat.quantize(p)).collect();
        let e = Edges::build(&m);
        let mut out = Vec::new();
        let mut n = 0;
        for s in build_strips(&m, &e, max) {
            let s = s.to_lattice(&pts);
            if n + s.len() > max {
                break;
            }
            n += s.len();
            out.push(s);
        }
        out
    }

    use crate::fast_decode_paper::tests::kernels;

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(1500))]

        /// The fast traversal decoder accepts exactly what the checked
        /// decoder accepts, with the same triangles in the same order and
        /// the same statistics: blocks of grids, spheres and tori at
        /// several lattice steps (parallelogram, equilateral and mean
        /// predictors, short and long residuals, escapes), format versions
        /// 2 and 3, bit flips in the box and widths or the payload, a byte
        /// appended, the payload cut short, into a dirty reused output.
        #[test]
        fn fast_traversal_decoder_agrees_with_the_checked_decoder(
            shape in any::<u8>(),
            size in 2u32..24,
            dl_log in 0u32..10,
            jitter in proptest::collection::vec((-1f32..1.0, -1f32..1.0, -1f32..1.0), 0..40),
            max in 8usize..1500,
            v3 in any::<bool>(),
            flips in proptest::collection::vec(any::<u32>(), 0..4),
            extra in proptest::option::weighted(0.1, any::<u8>()),
            cut in proptest::option::weighted(0.1, 1usize..4),
            dirty in 0usize..300,
        ) {
            let h = header(3);
            let dl = 0.05 / (1u64 << dl_log) as f64;
            let s = block(shape, size, dl, &jitter, max);
            prop_assume!(!s.is_empty());
            let (mut rec, ctx) = match damaged_block(&h, &s, &flips, 36, extra, cut) {
                Damaged::HeaderRefused => return Ok(()),
                Damaged::LengthChanged => return Err(TestCaseError::reject("payload length changed")),
                Damaged::Block(rec, ctx) => (rec, ctx),
            };
            let kind = rec[1];
            prop_assume!(crate::block::is_traversal(kind));
            if !v3 {
                // The version-2 code of the same block is another payload;
                // decoding the version-3 payload as version 2 is a damaged
                // block of its own.
                rec[1] &= !KIND_V3;
            }
            let kind = rec[1];
            let payload = &rec[BLOCK_HEADER_BYTES..];
            let h = header(if v3 { 3 } else { 2 });
            let (checked, fast) = decode_both_kind(&h, kind, &ctx, payload);
            if v3 && flips.is_empty() && extra.is_none() && cut.is_none() {
                prop_assert!(checked.is_some(), "an encoded block decodes");
            }
            prop_assert_eq!(&checked, &fast);
            // Every kernel, into a dirty output, with a scratch reused from
            // another block.
            let buf = padded(payload.to_vec());
            for k in kernels() {
                let mut tris = vec![[[7; 3]; 3]; dirty];
                let mut sc = Scratch::default();
                let mut stats = BlockStats::default();
                let other = &s[..s.len() / 2];
                if let Damaged::Block(o, octx) = damaged_block(&h, other, &[], 36, None, None) {
                    let ob = padded(o[BLOCK_HEADER_BYTES..].to_vec());
                    let _ = decode_with(k, &octx, o[1], &ob, ob.len() - 8, &mut tris, &mut sc, &mut stats);
                }
                let _ = decode_with(k, &ctx, kind, &buf, payload.len(), &mut tris, &mut sc, &mut stats);
                let mut stats = fast.as_ref().map(|f| f.1).unwrap_or_default();
                stats.strips = 0;
                stats.new_vertices = 0;
                stats.escapes = 0;
                let again = decode_with(k, &ctx, kind, &buf, payload.len(), &mut tris, &mut sc, &mut stats)
                    .ok()
                    .map(|bits| {
                        stats.payload_bits = bits;
                        (tris, stats)
                    });
                prop_assert_eq!(&checked, &again, "kernel {:?}", k);
            }
        }

        /// Any payload, kind, widths and box (in their header ranges) end in
        /// triangles or [`Fallback`] on every kernel, never a panic (in a
        /// debug build: no arithmetic overflow either) or an endless loop,
        /// and what is accepted is what the checked decoder gives.
        #[test]
        fn arbitrary_payloads_never_panic(
            bytes in proptest::collection::vec(any::<u8>(), 0..300),
            wb in 0u32..=15, wr in 2u32..=16, wh in 2u32..=16, ws in 0u32..=16, count in 1u32..200,
            pred in 1u8..=3, we in 0u8..=16, v3 in any::<bool>(), lo in any::<[i32; 3]>(),
        ) {
            let kind = pred | we << 2 | if v3 { KIND_V3 } else { 0 };
            let top = (1i64 << wb) - 1;
            let lo = lo.map(|c| (c as i64).clamp(i32::MIN as i64, i32::MAX as i64 - top) as i32);
            let ctx = BlockContext {
                triangle_count: count,
                bbox: [lo, lo.map(|c| (c as i64 + top) as i32)],
                widths: crate::block::BlockWidths { strip: ws, base: wb, resid: wr, index: wh },
            };
            let h = header(3);
            let (checked, _) = decode_both_kind(&h, kind, &ctx, &bytes);
            let buf = padded(bytes.clone());
            for k in kernels() {
                let mut tris = Vec::new();
                let mut stats = BlockStats {
                    widths: ctx.widths,
                    payload_bytes: bytes.len() as u32,
                    record_bytes: (BLOCK_HEADER_BYTES + bytes.len()) as u32,
                    ..BlockStats::default()
                };
                let got = decode_with(k, &ctx, kind, &buf, bytes.len(), &mut tris, &mut Scratch::default(), &mut stats)
                    .ok()
                    .map(|bits| {
                        stats.payload_bits = bits;
                        (tris, stats)
                    });
                if got.is_some() {
                    prop_assert_eq!(&checked, &got, "kernel {:?}", k);
                }
            }
        }

        /// The `f64` rounded division equals the checked decoder's integer
        /// one in the range the decoder uses it (and beyond).
        #[test]
        fn round_div_f64_equals_round_div(n in -(1i64 << 58)..(1i64 << 58), d in -(1i64 << 44)..(1i64 << 44), small in any::<bool>()) {
            prop_assume!(d != 0);
            // Quotients below 2^50: scale the numerator down when needed.
            let n = if small { n % (d.abs().saturating_mul(1 << 20)).max(1) } else { n };
            prop_assume!((n / d).unsigned_abs() < 1 << 49);
            prop_assert_eq!(round_div_f64(n, d), round_div(n, d));
            // Ties and their neighbours: n = (2k + 1) d / 2 + {-1, 0, 1} for even d.
            let d2 = 2 * (d % (1 << 30)).max(1);
            let k = n % (1 << 18);
            for e in -1..=1 {
                let t = (2 * k + 1) * (d2 / 2) + e;
                prop_assert_eq!(round_div_f64(t, d2), round_div(t, d2));
                prop_assert_eq!(round_div_f64(-t, d2), round_div(-t, d2));
                prop_assert_eq!(round_div_f64(t, -d2), round_div(t, -d2));
            }
        }

        /// Any estimate within a few units of the result (and the apex's
        /// estimate `1.732 c / |n|`) gives the checked decoder's rounded
        /// quotient: `|c| < 2^47`, `s < 2^32` as in an apex.
        #[test]
        fn round_div_est_equals_round_div(c in -(1i64 << 47)..(1i64 << 47), s in 1i64..(1i64 << 32), e in -3i64..=3) {
            let n = 1732 * c;
            let d = 1000 * s;
            let exact = round_div(n, d);
            prop_assert_eq!(round_div_est(n, d, exact + e), exact);
            prop_assert_eq!(round_div_est_pos(n, d, exact + e), exact);
            prop_assert_eq!(round_div_est_pos(-n, d, -exact + e), round_div(-n, d));
            prop_assert_eq!(round_div_est(-n, d, -exact + e), round_div(-n, d));
            prop_assert_eq!(round_div_est(n, -d, -exact + e), round_div(n, -d));
            let len = s as f64 + 0.5;
            prop_assert_eq!(round_div_est(n, d, nearest(c as f64 * (1.732 / len))), exact);
            // The three apex quotients at once, whatever the estimate.
            let cs = [c, -c / 3, c / 7 + e];
            let want = cs.map(|c| round_div(1732 * c, d));
            for k in [1.732 / len, 1.732 / s as f64, 1.732 / (len + e as f64 * 0.7 + 4.0)] {
                prop_assert_eq!(apex_offsets(cs, d, k), want);
            }
        }

        /// The `f64` vector length equals the checked decoder's integer
        /// square root of the squared length, for components below 2^31,
        /// at and around squares.
        #[test]
        fn isqrt_norm_equals_isqrt(n in [-(1i64 << 31) + 1..(1i64 << 31), -(1i64 << 31) + 1..(1i64 << 31), -(1i64 << 31) + 1..(1i64 << 31)], x in 0i64..(1i64 << 31), e in -3i64..=3) {
            let sq = |n: [i64; 3]| n.iter().map(|&c| (c * c) as u64).sum::<u64>();
            let isqrt_norm = |n: [i64; 3]| {
                let (v, len) = norm(n);
                isqrt_from(len, v)
            };
            prop_assert_eq!(isqrt_norm(n), isqrt(sq(n)));
            // Near perfect squares: (x, 0, 0), and (x, e, 0) just beside.
            for m in [[x, 0, 0], [x, e, 0], [x, x, e], [e, x, 1]] {
                prop_assert_eq!(isqrt_norm(m), isqrt(sq(m)));
            }
        }
    }

    #[test]
    fn round_div_and_isqrt_edges() {
        for n in -40i64..=40 {
            for d in [-7i64, -4, -2, -1, 1, 2, 3, 4, 8, 1000] {
                assert_eq!(round_div_f64(n, d), round_div(n, d), "{n} / {d}");
                assert_eq!(round_div_est(n, d, n / d), round_div(n, d));
            }
        }
        for big in [(1i64 << 49) - 1, -(1i64 << 49) + 1, (1i64 << 49) + 1] {
            for d in [1i64, 2, 3, (1 << 31) - 1, -(1 << 31)] {
                assert_eq!(round_div_f64(big, d), round_div(big, d));
            }
        }
        let m = (1i64 << 31) - 1;
        for n in [
            [0, 0, 0],
            [1, 0, 0],
            [m, m, m],
            [-m, m, -m],
            [m, 0, 0],
            [3, 4, 0],
            [m, 1, 0],
            [m, m, 0],
        ] {
            let sq: u64 = n.iter().map(|&c: &i64| (c * c) as u64).sum();
            let (v, len) = norm(n);
            assert_eq!(v, sq);
            assert_eq!(isqrt_from(len, v), isqrt(sq), "{n:?}");
        }
        for x in [-1.6, -1.5, -0.5, 0.49, 0.5, 1.5, 2.5, 1e15 + 0.5] {
            assert!((nearest(x) as f64 - x).abs() <= 0.5, "{x}");
        }
    }

    #[test]
    fn op_tables_match_the_code() {
        for (v3, t) in [(true, &OP_TABLE_V3), (false, &OP_TABLE_V2)] {
            for row in 0..6 {
                for bits in 0u32..32 {
                    let e = t[row][bits as usize];
                    let code = bits.trailing_ones().min(5);
                    assert_eq!((e >> 4) as u32, if code == 5 { 5 } else { code + 1 });
                    let op = if v3 {
                        OP_BY_RANK[row][code as usize]
                    } else {
                        code as u8
                    };
                    assert_eq!(e & 15, op);
                }
            }
        }
    }
}
