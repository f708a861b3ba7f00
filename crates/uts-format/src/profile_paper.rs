//! The `paper` profile (format-spec §6): the article's layout (formula (2))
//! made correct.
//!
//! Per strip: a strip-length field, then the base triangle as 9 absolute
//! `n_vertex`-bit coordinates (n_vertex of (16)), then one fixed-width
//! record per following triangle: the strip-control bit ([`StripEdge`]) and
//! the offset `v - t0` of the new vertex from corner 0 of the new triangle (a
//! vertex of the shared edge) as three signed `w`-bit components,
//! `w = paper_offset_bits = bit_length(M) + 1`.
//!
//! Why `w = bit_length(M) + 1` and not the article's `n_offset = ceil(log2
//! M)` (18): a component of an edge no longer than `Lmax = M dl` lies in
//! `[-M, M]` on the lattice (`round(a) - round(b)` of two reals at most `M`
//! apart is at most `M` when `M` is an integer), so it needs a sign; and the
//! most negative code `-2^(w-1)` is reserved as the escape. The record is
//! `1 + 3 w` bits: 19 bits at M = 25, 16 bits for M <= 15 (the article's
//! 16-bit record holds, but only with dl = Lmax/15, i.e. a 1.67x larger
//! decoded error bound of dl/2 = Lmax/30 instead of Lmax/50).
//!
//! Escape: `dx = -2^(w-1)`, `dy = dz = 0`, then the vertex as 3 absolute
//! `n_vertex`-bit coordinates. It is taken for every offset component
//! outside `[-(2^(w-1) - 1), 2^(w-1) - 1]`, so no vertex is ever wrong.

use crate::bits::{BitReader, BitWriter};
use crate::block::{BlockContext, BlockStats, BlockWidths, PayloadError};
use crate::header::Header;
use crate::lattice::{LatticePoint, LatticeTriangle};
use crate::strip::{next_triangle, LatticeStrip, StripEdge};

/// The record width in bits of one following triangle for a component
/// width `w`: control bit plus three signed components.
pub fn record_bits(w: u32) -> u32 {
    1 + 3 * w
}

/// The component width the paper profile uses for positioning coefficient
/// `m` (largest integer offset component `ceil(m)`): `bit_length(ceil m) + 1`.
pub fn offset_bits_for_m(m: f64) -> u32 {
    crate::bits::bit_length(m.ceil().max(1.0) as u64) + 1
}

fn put_abs(w: &mut BitWriter, v: LatticePoint, n: u32) {
    for c in v {
        w.put(c as u32, n);
    }
}

pub(crate) fn encode(
    h: &Header,
    strips: &[LatticeStrip],
    widths: &BlockWidths,
    stats: &mut BlockStats,
) -> (Vec<u8>, u64) {
    let n = h.n_vertex;
    let wo = h.paper_offset_bits;
    let lim = (1i64 << (wo - 1)) - 1;
    let sentinel = -(1i32 << (wo - 1));
    let mut w = BitWriter::new();
    for s in strips {
        w.put(s.steps.len() as u32, widths.strip);
        for v in s.base {
            put_abs(&mut w, v, n);
        }
        stats.new_vertices += 3;
        let mut cur = s.base;
        for step in &s.steps {
            w.put(step.edge as u32, 1);
            let next = next_triangle(&cur, step.edge, step.vertex);
            let t0 = next[0];
            let d = [0, 1, 2].map(|k| step.vertex[k] as i64 - t0[k] as i64);
            if d.iter().all(|c| c.abs() <= lim) {
                for c in d {
                    w.put_signed(c as i32, wo);
                }
            } else {
                w.put_signed(sentinel, wo);
                w.put(0, wo);
                w.put(0, wo);
                put_abs(&mut w, step.vertex, n);
                stats.escapes += 1;
            }
            stats.new_vertices += 1;
            cur = next;
        }
    }
    let bits = w.bit_len();
    (w.finish(), bits)
}

#[inline]
fn get_abs(r: &mut BitReader, n: u32) -> Result<[i64; 3], PayloadError> {
    Ok([r.get(n)? as i64, r.get(n)? as i64, r.get(n)? as i64])
}

pub(crate) fn decode(
    h: &Header,
    ctx: &BlockContext,
    r: &mut BitReader,
    out: &mut Vec<LatticeTriangle>,
    stats: &mut BlockStats,
) -> Result<(), PayloadError> {
    let n = h.n_vertex;
    let wo = h.paper_offset_bits;
    let sentinel = -(1i32 << (wo - 1));
    let total = ctx.triangle_count as usize;
    while out.len() < total {
        let len = ctx.read_strip_length(r, total - out.len())?;
        stats.strips += 1;
        let mut base = [[0i32; 3]; 3];
        for v in &mut base {
            let bit = r.position();
            *v = ctx.check_inside(get_abs(r, n)?, bit, "base_vertex")?;
        }
        stats.new_vertices += 3;
        out.push(base);
        let mut cur = base;
        for _ in 1..len {
            let bit = r.position();
            let edge = StripEdge::from_bit(r.get(1)?);
            let dx = r.get_signed(wo)?;
            let dy = r.get_signed(wo)?;
            let dz = r.get_signed(wo)?;
            let t0 = match edge {
                StripEdge::BC => cur[2],
                StripEdge::CA => cur[0],
            };
            let v = if dx == sentinel {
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
                ctx.check_inside(get_abs(r, n)?, bit, "escape_vertex")?
            } else {
                ctx.check_inside(
                    [
                        t0[0] as i64 + dx as i64,
                        t0[1] as i64 + dy as i64,
                        t0[2] as i64 + dz as i64,
                    ],
                    bit,
                    "offset",
                )?
            };
            stats.new_vertices += 1;
            cur = next_triangle(&cur, edge, v);
            out.push(cur);
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sixteen_bit_record_needs_m_at_most_15() {
        assert_eq!(offset_bits_for_m(25.0), 6);
        assert_eq!(record_bits(offset_bits_for_m(25.0)), 19);
        assert_eq!(record_bits(offset_bits_for_m(15.0)), 16);
        assert_eq!(record_bits(offset_bits_for_m(16.0)), 19);
        assert_eq!(offset_bits_for_m(8.0), 5);
    }
}
