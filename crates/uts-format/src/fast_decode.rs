//! The fast payload decoders of both profiles (format-spec §6, §7): the
//! same bitstream as [`crate::profile_paper::decode`] and
//! [`crate::profile_compact::decode`], decoded word-at-a-time with the
//! per-vertex "inside the block box" checks replaced by one comparison of
//! the decoded vertices' exact box with the stored box at the end.
//!
//! Why this is the same acceptance rule: the checked decoders reject a block
//! when a vertex lies outside the stored box or when the exact box of the
//! decoded vertices differs from it; both together say "the exact box of the
//! decoded vertices equals the stored box", which is what is checked here
//! once, on the new vertices only (every decoded vertex is a new vertex of
//! its block). Coordinates are computed in `i64` (no overflow: inputs are
//! `i32`, residuals at most 31 bits), so nothing wraps before the box test.
//!
//! On any failure the fast decoder returns [`Fallback`] and the caller
//! decodes the block again with the checked decoder, which reports the
//! precise typed error (field, bit). The fast decoder therefore never has to
//! say *why* a block is wrong, only *that* it is not provably right; the
//! property test `fast_and_checked_decoders_agree` checks that it accepts
//! exactly what the checked decoder accepts, with identical triangles.
//!
//! Bit reading: [`WordBits::peek`] is one unaligned little-endian 64-bit
//! load at the current byte, shifted by the bit offset, so it yields at
//! least 57 valid payload bits; a whole record (paper: `1 + 3 w` bits,
//! compact: up to `2 + 3 w_resid` bits) is extracted from one word when it
//! fits. The load index is clamped to the payload end (the buffer carries
//! [`crate::bits::PAD_BYTES`] of zero padding), so a payload that runs out
//! reads zeros, is decoded to garbage of bounded size, and is rejected by
//! the final position check.

use crate::block::{BlockContext, BlockStats};
use crate::bits::PAD_BYTES;
use crate::lattice::{LatticePoint, LatticeTriangle};
use crate::profile_compact::NEAR_DELTAS;
#[cfg(doc)]
use crate::strip::{next_triangle, opposite};

/// The fast path could not prove the block valid; decode it checked.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Fallback;

/// Word-at-a-time LSB-first bit reader over a padded payload.
struct WordBits<'a> {
    buf: &'a [u8],
    pos: u64,
    len_bytes: usize,
}

/// Most bits a single [`WordBits::peek`] is guaranteed to hold.
const PEEK_BITS: u32 = 57;

#[inline(always)]
fn mask(width: u32) -> u64 {
    (1u64 << width) - 1
}

#[inline(always)]
fn sext(v: u64, width: u32) -> i64 {
    let s = 64 - width;
    ((v << s) as i64) >> s
}

impl<'a> WordBits<'a> {
    fn new(buf: &'a [u8], len_bytes: usize) -> Result<WordBits<'a>, Fallback> {
        if buf.len() < len_bytes + PAD_BYTES {
            return Err(Fallback);
        }
        Ok(WordBits {
            buf,
            pos: 0,
            len_bytes,
        })
    }

    /// The next 64 bits from the current position (at least 57 valid).
    #[inline(always)]
    fn peek(&self) -> u64 {
        let byte = ((self.pos >> 3) as usize).min(self.len_bytes);
        let w = match self.buf.get(byte..byte + 8) {
            Some(s) => u64::from_le_bytes([s[0], s[1], s[2], s[3], s[4], s[5], s[6], s[7]]),
            None => 0,
        };
        w >> (self.pos & 7)
    }

    #[inline(always)]
    fn skip(&mut self, bits: u32) {
        self.pos += bits as u64;
    }

    /// A field of `width <= 32` bits.
    #[inline(always)]
    fn get(&mut self, width: u32) -> u64 {
        let v = self.peek() & mask(width);
        self.skip(width);
        v
    }
}

/// The triangle after `cur` across the edge of control bit `e` with new
/// vertex `v`, and its vertex opposite the shared edge, without a branch
/// on the (data-dependent) control bit: `[c, b, v]` and `a` for `BC`,
/// `[a, c, v]` and `b` for `CA` ([`next_triangle`], [`opposite`]).
#[inline(always)]
fn shared_edge(cur: &LatticeTriangle, e: u64) -> (LatticePoint, LatticePoint, LatticePoint) {
    let m = (e as i32 & 1).wrapping_neg();
    let [a, b, c] = *cur;
    let sel = |x: LatticePoint, y: LatticePoint| [0, 1, 2].map(|k| x[k] ^ ((x[k] ^ y[k]) & m));
    (sel(c, a), sel(b, c), sel(a, b))
}

/// Running exact box of the decoded vertices.
struct BoxAcc {
    lo: [i64; 3],
    hi: [i64; 3],
}

impl BoxAcc {
    fn new() -> BoxAcc {
        BoxAcc {
            lo: [i64::MAX; 3],
            hi: [i64::MIN; 3],
        }
    }

    #[inline(always)]
    fn add(&mut self, v: [i64; 3]) -> LatticePoint {
        for k in 0..3 {
            self.lo[k] = self.lo[k].min(v[k]);
            self.hi[k] = self.hi[k].max(v[k]);
        }
        [v[0] as i32, v[1] as i32, v[2] as i32]
    }

    fn equals(&self, bbox: &[[i32; 3]; 2]) -> bool {
        (0..3).all(|k| self.lo[k] == bbox[0][k] as i64 && self.hi[k] == bbox[1][k] as i64)
    }
}

/// Checks the end of the payload: fewer than 8 bits left, all zero, then the
/// box; returns the payload bits used.
fn finish(r: &WordBits, bx: &BoxAcc, ctx: &BlockContext) -> Result<u64, Fallback> {
    let len_bits = r.len_bytes as u64 * 8;
    if r.pos > len_bits {
        return Err(Fallback);
    }
    let rest = len_bits - r.pos;
    if rest >= 8 || r.peek() & mask(rest as u32) != 0 || !bx.equals(&ctx.bbox) {
        return Err(Fallback);
    }
    Ok(r.pos)
}

/// Reads `len - 1` of a strip header and checks it against what is left.
#[inline(always)]
fn strip_len(r: &mut WordBits, ctx: &BlockContext, left: usize) -> Result<usize, Fallback> {
    let len = r.get(ctx.widths.strip) as usize + 1;
    if len > left {
        return Err(Fallback);
    }
    Ok(len)
}

/// Fast decoder of a paper payload (format-spec §6); `out` is cleared.
pub(crate) fn paper(
    n_vertex: u32,
    offset_bits: u32,
    ctx: &BlockContext,
    buf: &[u8],
    len_bytes: usize,
    out: &mut Vec<LatticeTriangle>,
    stats: &mut BlockStats,
) -> Result<u64, Fallback> {
    let mut r = WordBits::new(buf, len_bytes)?;
    let total = ctx.triangle_count as usize;
    out.clear();
    out.reserve(total);
    let wo = offset_bits;
    let rec = 1 + 3 * wo;
    if wo == 0 || wo > 31 || n_vertex == 0 || n_vertex > 31 {
        return Err(Fallback);
    }
    let sentinel = -(1i64 << (wo - 1));
    let mut bx = BoxAcc::new();
    let abs = |r: &mut WordBits| -> [i64; 3] {
        [
            r.get(n_vertex) as i64,
            r.get(n_vertex) as i64,
            r.get(n_vertex) as i64,
        ]
    };
    while out.len() < total {
        let len = strip_len(&mut r, ctx, total - out.len())?;
        stats.strips += 1;
        let base = [
            bx.add(abs(&mut r)),
            bx.add(abs(&mut r)),
            bx.add(abs(&mut r)),
        ];
        stats.new_vertices += 3;
        out.push(base);
        let mut cur = base;
        for _ in 1..len {
            let (edge, d) = if rec <= PEEK_BITS {
                let w = r.peek();
                r.skip(rec);
                (
                    w & 1,
                    [
                        sext(w >> 1, wo),
                        sext(w >> (1 + wo), wo),
                        sext(w >> (1 + 2 * wo), wo),
                    ],
                )
            } else {
                let e = r.get(1);
                (e, [0; 3].map(|_: i64| sext(r.get(wo), wo)))
            };
            let (t0, t1, _) = shared_edge(&cur, edge);
            let v = if d[0] == sentinel {
                if d[1] != 0 || d[2] != 0 {
                    return Err(Fallback);
                }
                stats.escapes += 1;
                bx.add(abs(&mut r))
            } else {
                bx.add([
                    t0[0] as i64 + d[0],
                    t0[1] as i64 + d[1],
                    t0[2] as i64 + d[2],
                ])
            };
            stats.new_vertices += 1;
            cur = [t0, t1, v];
            out.push(cur);
        }
    }
    finish(&r, &bx, ctx)
}

/// Fast decoder of a compact payload (format-spec §7); `out` is cleared,
/// `list` is scratch for the block's vertex list.
pub(crate) fn compact(
    ctx: &BlockContext,
    buf: &[u8],
    len_bytes: usize,
    out: &mut Vec<LatticeTriangle>,
    list: &mut Vec<LatticePoint>,
    stats: &mut BlockStats,
) -> Result<u64, Fallback> {
    let mut r = WordBits::new(buf, len_bytes)?;
    let total = ctx.triangle_count as usize;
    out.clear();
    out.reserve(total);
    list.clear();
    list.reserve(total + 2);
    let w = ctx.widths;
    let (wr, wb, wi) = (w.resid, w.base, w.index);
    if !(2..=31).contains(&wr) || wb > 32 || wi > 32 {
        return Err(Fallback);
    }
    let sentinel = -(1i64 << (wr - 1));
    let lo = ctx.bbox[0].map(|c| c as i64);
    let pred_rec = 2 + 3 * wr;
    let mut bx = BoxAcc::new();
    let mut last: i64 = 0;
    // The vertex after a reuse flag of 1 (near or explicit index).
    let reuse = |r: &mut WordBits, last: &mut i64, list: &[LatticePoint]| {
        let w = r.peek();
        let idx = if w & 1 == 1 {
            r.skip(3);
            *last + NEAR_DELTAS[((w >> 1) & 3) as usize]
        } else {
            r.skip(1 + wi);
            ((w >> 1) & mask(wi)) as i64
        };
        *last = idx;
        usize::try_from(idx)
            .ok()
            .and_then(|i| list.get(i).copied())
            .ok_or(Fallback)
    };
    let absolute = |r: &mut WordBits, bx: &mut BoxAcc, list: &mut Vec<LatticePoint>| {
        let p = bx.add([
            lo[0] + r.get(wb) as i64,
            lo[1] + r.get(wb) as i64,
            lo[2] + r.get(wb) as i64,
        ]);
        list.push(p);
        p
    };
    while out.len() < total {
        let len = strip_len(&mut r, ctx, total - out.len())?;
        stats.strips += 1;
        let mut base = [[0i32; 3]; 3];
        for v in &mut base {
            *v = if r.get(1) == 1 {
                reuse(&mut r, &mut last, list)?
            } else {
                stats.new_vertices += 1;
                absolute(&mut r, &mut bx, list)
            };
        }
        out.push(base);
        let mut cur = base;
        for _ in 1..len {
            let word = r.peek();
            let (next0, next1, o) = shared_edge(&cur, word);
            let v = if (word >> 1) & 1 == 1 {
                r.skip(2);
                reuse(&mut r, &mut last, list)?
            } else {
                stats.new_vertices += 1;
                let d = if pred_rec <= PEEK_BITS {
                    r.skip(pred_rec);
                    [
                        sext(word >> 2, wr),
                        sext(word >> (2 + wr), wr),
                        sext(word >> (2 + 2 * wr), wr),
                    ]
                } else {
                    r.skip(2);
                    [0; 3].map(|_: i64| sext(r.get(wr), wr))
                };
                if d[0] == sentinel {
                    if d[1] != 0 || d[2] != 0 {
                        return Err(Fallback);
                    }
                    stats.escapes += 1;
                    absolute(&mut r, &mut bx, list)
                } else {
                    let q = bx.add([0, 1, 2].map(|k| {
                        next0[k] as i64 + next1[k] as i64 - o[k] as i64 + d[k]
                    }));
                    list.push(q);
                    q
                }
            };
            cur = [next0, next1, v];
            out.push(cur);
        }
    }
    finish(&r, &bx, ctx)
}
