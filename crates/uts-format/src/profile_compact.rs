//! The `compact` profile (format-spec §7): vertex reuse, parallelogram
//! prediction and per-block widths on the same strips as the paper profile.
//!
//! A strip in a mesh of `T` triangles adds one vertex per triangle, so a
//! plain strip sends every vertex about twice (a closed mesh has `V ≈ T/2`).
//! Here the decoder keeps the block's vertices in a list (in order of first
//! appearance) and every vertex reference is either
//!
//! - `1 1 k:2`: reuse, near: list index `last + [-2, -1, 1, 2][k]`, where
//!   `last` is the index of the previous reused vertex (0 at block start);
//!   neighbouring strips reuse runs of consecutive vertices, so this is the
//!   common case;
//! - `1 0 i:w_index`: reuse, explicit list index `i`;
//! - `0 ...`: a new vertex, appended to the list. In a base triangle: three
//!   unsigned `w_base`-bit coordinates relative to the block's bbox minimum.
//!   In a following triangle `[t0, t1, v]` (after the control bit): three
//!   signed `w_resid`-bit residuals from the parallelogram prediction
//!   `t0 + t1 - o` (`o` the previous triangle's vertex opposite the shared
//!   edge); the residual `x = -2^(w_resid-1)` with `y = z = 0` is the escape,
//!   followed by the vertex as in a base triangle.
//!
//! The encoder picks `w_resid` per block to minimise the block's bits
//! (escapes included), so each block pays only for its own geometry.

use std::collections::HashMap;

use crate::bits::{bit_length, BitReader, BitWriter};
use crate::block::{BlockContext, BlockStats, BlockWidths, PayloadError};
use crate::lattice::{LatticePoint, LatticeTriangle};
use crate::strip::{next_triangle, opposite, LatticeStrip, StripEdge};

/// Format constant: the near-reuse deltas selected by the 2-bit code.
pub const NEAR_DELTAS: [i64; 4] = [-2, -1, 1, 2];

/// One vertex reference, as the encoder decided it.
enum VRef {
    Reuse(u32),
    Base(LatticePoint),
    Pred(LatticePoint, [i64; 3]),
}

fn prediction(cur: &LatticeTriangle, edge: StripEdge) -> [i64; 3] {
    let next0 = match edge {
        StripEdge::BC => cur[2],
        StripEdge::CA => cur[0],
    };
    let next1 = match edge {
        StripEdge::BC => cur[1],
        StripEdge::CA => cur[2],
    };
    let o = opposite(cur, edge);
    [0, 1, 2].map(|k| next0[k] as i64 + next1[k] as i64 - o[k] as i64)
}

pub(crate) fn encode(
    strips: &[LatticeStrip],
    bbox: [[i32; 3]; 2],
    widths: &mut BlockWidths,
    stats: &mut BlockStats,
) -> (Vec<u8>, u64) {
    // Pass 1: reuse decisions and residuals (independent of the widths).
    let mut table: HashMap<LatticePoint, u32> = HashMap::new();
    let mut refs: Vec<(Option<StripEdge>, VRef)> = Vec::new();
    let mut strip_starts: Vec<(usize, u32)> = Vec::new();
    let resolve =
        |v: LatticePoint, pred: Option<[i64; 3]>, table: &mut HashMap<LatticePoint, u32>| {
            if let Some(&i) = table.get(&v) {
                VRef::Reuse(i)
            } else {
                let i = table.len() as u32;
                table.insert(v, i);
                match pred {
                    None => VRef::Base(v),
                    Some(p) => VRef::Pred(v, [0, 1, 2].map(|k| v[k] as i64 - p[k])),
                }
            }
        };
    for s in strips {
        strip_starts.push((refs.len(), s.steps.len() as u32));
        for v in s.base {
            let r = resolve(v, None, &mut table);
            refs.push((None, r));
        }
        let mut cur = s.base;
        for step in &s.steps {
            let p = prediction(&cur, step.edge);
            let r = resolve(step.vertex, Some(p), &mut table);
            refs.push((Some(step.edge), r));
            cur = next_triangle(&cur, step.edge, step.vertex);
        }
    }
    let count = table.len() as u64;
    widths.index = bit_length(count.saturating_sub(1));
    let extent = (0..3)
        .map(|k| (bbox[1][k] as i64 - bbox[0][k] as i64) as u64)
        .max()
        .unwrap_or(0);
    widths.base = bit_length(extent);
    // Pass 2: the residual width with the fewest bits, escapes included.
    let mags: Vec<i64> = refs
        .iter()
        .filter_map(|(_, r)| match r {
            VRef::Pred(_, d) => Some(d.iter().map(|c| c.abs()).max().unwrap_or(0)),
            _ => None,
        })
        .collect();
    let mut best = (u64::MAX, 2u32);
    for wr in 2..=31u32 {
        let lim = (1i64 << (wr - 1)) - 1;
        let cost: u64 = mags
            .iter()
            .map(|&m| 3 * wr as u64 + if m > lim { 3 * widths.base as u64 } else { 0 })
            .sum();
        if cost < best.0 {
            best = (cost, wr);
        }
    }
    widths.resid = best.1;
    let wr = widths.resid;
    let lim = (1i64 << (wr - 1)) - 1;
    // Pass 3: write.
    let mut w = BitWriter::new();
    let mut last: i64 = 0;
    let mut starts = strip_starts.iter().peekable();
    for (i, (edge, r)) in refs.iter().enumerate() {
        if let Some(&&(at, len_m1)) = starts.peek() {
            if at == i {
                w.put(len_m1, widths.strip);
                starts.next();
            }
        }
        if let Some(e) = edge {
            w.put(*e as u32, 1);
        }
        match r {
            VRef::Reuse(idx) => {
                w.put(1, 1);
                let d = *idx as i64 - last;
                if let Some(k) = NEAR_DELTAS.iter().position(|&n| n == d) {
                    w.put(1, 1);
                    w.put(k as u32, 2);
                } else {
                    w.put(0, 1);
                    w.put(*idx, widths.index);
                }
                last = *idx as i64;
            }
            VRef::Base(v) => {
                w.put(0, 1);
                for k in 0..3 {
                    w.put((v[k] - bbox[0][k]) as u32, widths.base);
                }
                stats.new_vertices += 1;
            }
            VRef::Pred(v, d) => {
                w.put(0, 1);
                if d.iter().all(|c| c.abs() <= lim) {
                    for &c in d {
                        w.put_signed(c as i32, wr);
                    }
                } else {
                    w.put_signed(-(1i32 << (wr - 1)), wr);
                    w.put(0, wr);
                    w.put(0, wr);
                    for k in 0..3 {
                        w.put((v[k] - bbox[0][k]) as u32, widths.base);
                    }
                    stats.escapes += 1;
                }
                stats.new_vertices += 1;
            }
        }
    }
    let bits = w.bit_len();
    (w.finish(), bits)
}

struct State<'c> {
    ctx: &'c BlockContext,
    list: Vec<LatticePoint>,
    last: i64,
}

impl State<'_> {
    /// Reads the part of a reference after its reuse flag when it is a reuse.
    #[inline]
    fn reuse(&mut self, r: &mut BitReader, bit: u64) -> Result<LatticePoint, PayloadError> {
        let idx = if r.get(1)? == 1 {
            self.last + NEAR_DELTAS[r.get(2)? as usize]
        } else {
            r.get(self.ctx.widths.index)? as i64
        };
        if idx < 0 || idx >= self.list.len() as i64 {
            return Err(PayloadError {
                bit,
                field: "vertex_index",
                value: idx.to_string(),
                expected: format!(
                    "0..{} (vertices decoded so far in the block)",
                    self.list.len()
                ),
            });
        }
        self.last = idx;
        Ok(self.list[idx as usize])
    }

    #[inline]
    fn absolute(
        &mut self,
        r: &mut BitReader,
        bit: u64,
        field: &'static str,
    ) -> Result<LatticePoint, PayloadError> {
        let wb = self.ctx.widths.base;
        let lo = self.ctx.bbox[0];
        let v = [
            lo[0] as i64 + r.get(wb)? as i64,
            lo[1] as i64 + r.get(wb)? as i64,
            lo[2] as i64 + r.get(wb)? as i64,
        ];
        let p = self.ctx.check_inside(v, bit, field)?;
        self.list.push(p);
        Ok(p)
    }
}

pub(crate) fn decode(
    ctx: &BlockContext,
    r: &mut BitReader,
    out: &mut Vec<LatticeTriangle>,
    stats: &mut BlockStats,
) -> Result<(), PayloadError> {
    let total = ctx.triangle_count as usize;
    let wr = ctx.widths.resid;
    let sentinel = -(1i32 << (wr - 1));
    let mut st = State {
        ctx,
        list: Vec::with_capacity(total + 2),
        last: 0,
    };
    while out.len() < total {
        let len = ctx.read_strip_length(r, total - out.len())?;
        stats.strips += 1;
        let mut base = [[0i32; 3]; 3];
        for v in &mut base {
            let bit = r.position();
            *v = if r.get(1)? == 1 {
                st.reuse(r, bit)?
            } else {
                stats.new_vertices += 1;
                st.absolute(r, bit, "base_vertex")?
            };
        }
        out.push(base);
        let mut cur = base;
        for _ in 1..len {
            let bit = r.position();
            let edge = StripEdge::from_bit(r.get(1)?);
            let v = if r.get(1)? == 1 {
                st.reuse(r, bit)?
            } else {
                stats.new_vertices += 1;
                let dx = r.get_signed(wr)?;
                let dy = r.get_signed(wr)?;
                let dz = r.get_signed(wr)?;
                if dx == sentinel {
                    if dy != 0 || dz != 0 {
                        return Err(PayloadError {
                            bit,
                            field: "escape",
                            value: format!("dy = {dy}, dz = {dz}"),
                            expected: "dy = dz = 0 in an escape record".into(),
                        });
                    }
                    stats.escapes += 1;
                    let bit = r.position();
                    st.absolute(r, bit, "escape_vertex")?
                } else {
                    let p = prediction(&cur, edge);
                    let q = ctx.check_inside(
                        [p[0] + dx as i64, p[1] + dy as i64, p[2] + dz as i64],
                        bit,
                        "residual",
                    )?;
                    st.list.push(q);
                    q
                }
            };
            cur = next_triangle(&cur, edge, v);
            out.push(cur);
        }
    }
    Ok(())
}
