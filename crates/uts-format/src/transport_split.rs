//! The split zstd transport (format-spec §2.3, transport 2, version 3): a
//! reversible transform of the raw block stream that moves every field of
//! the compact2 traversal payloads into byte-aligned streams of one field
//! kind each (op codes, tangent residual pairs, heights, ...), each
//! compressed as its own zstd frame, so that zstd's Huffman stage sees one
//! distribution per stream instead of bit-packed fields of mixed widths
//! (the idea of Blosc's shuffle). The fixed-width blocks themselves are
//! unchanged: [`join`] rebuilds the raw block stream byte for byte, and the
//! ordinary decoder (CRC, every "must") then reads it.
//!
//! Streams, in order (each one zstd frame after the header and a table of
//! the frames' lengths):
//!
//! | stream | holds |
//! |---|---|
//! | 0 `records` | the number of block records split (`u64`), their record headers, strip payloads, a traversal flag byte per traversal block, the end record and footer |
//! | 1 `ops` | one byte per op, 0..=5 (C L E S R D) |
//! | 2 `splits` | per S op: `dir` (one byte), `steps_m2` (`u16`) |
//! | 3 `absolute` | base vertices and absolute escapes: `u16` per coordinate |
//! | 4 + c `pairs` | per vertex of context c: `zz(d1) + 15 zz(d2)` when both are below 15, else 255 |
//! | 8 + c `wide` | per 255 pair of context c: `zz(d1)`, `zz(d2)` as values (below) |
//! | 12 + c `heights` | per vertex whose own tangent class is c: `zz(dh)` as a value |
//!
//! A value is one byte `zz` when `zz < 255`, else 255 and `zz` as `u16`;
//! `zz(d) = 2d` for `d >= 0`, `-2d - 1` for `d < 0`. The context `c` of a
//! vertex's pair is the class of the previous vertex's (in file order)
//! tangent magnitude `max(|d1|, |d2|)`: 0..=1, 2..=4, 5..=8, 9 and more
//! (0 for the first vertex); a vertex's height goes to the stream of its
//! own tangent class. A vertex's residual is the residual of its frame
//! also when it was escaped with `w_escape > 0` (the join writes the
//! escape again when it does not fit the block's widths), so the escapes'
//! residuals join the distributions of the others.

use crate::bits::{padded, BitReader, BitWriter};
use crate::block::{BLOCK_HEADER_BYTES, TAG_BLOCK};
use crate::error::FormatError;
use crate::profile_compact2::{
    put_code, rank_of, KIND_V3, MAX_BASE_BITS, MAX_RESIDUAL_BITS, MAX_SPLIT_BITS, OP_BY_RANK,
};

/// Format constant: streams of the split form.
pub const STREAMS: usize = 16;
/// Format constant: bytes of the table of the streams' frame lengths.
pub const LENGTHS_BYTES: usize = 8 * STREAMS;

const RECORDS: usize = 0;
const OPS: usize = 1;
const SPLITS: usize = 2;
const ABSOLUTE: usize = 3;
const PAIRS: usize = 4;
const WIDE: usize = 8;
const HEIGHTS: usize = 12;

/// The context class of a tangent magnitude.
#[inline]
fn class(d: [i64; 3]) -> usize {
    match d[0].unsigned_abs().max(d[1].unsigned_abs()) {
        0..=1 => 0,
        2..=4 => 1,
        5..=8 => 2,
        _ => 3,
    }
}

/// The traversal flag byte: payload kept as is, in `records`.
const FLAG_RAW: u8 = 0;
/// The traversal flag byte: payload in the field streams.
const FLAG_SPLIT: u8 = 1;

/// Pair codes: both zig-zag values below this go in one byte.
const PAIR_RADIX: u64 = 15;
/// The escape byte of a pair or a value.
const ESCAPE: u8 = 255;

#[inline]
fn zz(d: i64) -> u64 {
    ((d << 1) ^ (d >> 63)) as u64
}

#[inline]
fn unzz(z: u64) -> i64 {
    (z >> 1) as i64 ^ -((z & 1) as i64)
}

type Streams = [Vec<u8>; STREAMS];

fn put_value(s: &mut Vec<u8>, z: u64) {
    if z < ESCAPE as u64 {
        s.push(z as u8);
    } else {
        s.push(ESCAPE);
        s.extend_from_slice(&(z as u16).to_le_bytes());
    }
}

/// Appends residual `d` in context `*ctx` (the previous vertex's class),
/// which it then sets to its own.
fn put_residual(s: &mut Streams, ctx: &mut usize, d: [i64; 3]) {
    let (a, b) = (zz(d[0]), zz(d[1]));
    if a < PAIR_RADIX && b < PAIR_RADIX {
        s[PAIRS + *ctx].push((a + PAIR_RADIX * b) as u8);
    } else {
        s[PAIRS + *ctx].push(ESCAPE);
        put_value(&mut s[WIDE + *ctx], a);
        put_value(&mut s[WIDE + *ctx], b);
    }
    *ctx = class(d);
    put_value(&mut s[HEIGHTS + *ctx], zz(d[2]));
}

/// The traversal widths of a record header: `(w_split, w_base, w_tangent,
/// w_height, w_escape, version-3 code)`, or `None` outside the ranges of
/// format-spec §13.1.
fn widths(h: &[u8]) -> Option<(u32, u32, u32, u32, u32, bool)> {
    let (ws, wb, wt, wh) = (h[40] as u32, h[41] as u32, h[42] as u32, h[43] as u32);
    let we = ((h[1] >> 2) & 31) as u32;
    let ok = ws <= MAX_SPLIT_BITS
        && wb <= MAX_BASE_BITS
        && (2..=MAX_RESIDUAL_BITS).contains(&wt)
        && (2..=MAX_RESIDUAL_BITS).contains(&wh)
        && we <= MAX_RESIDUAL_BITS;
    ok.then_some((ws, wb, wt, wh, we, h[1] & KIND_V3 != 0))
}

/// Whether `d` fits signed widths `(wt, wt, wh)` without the most negative
/// code (the escape of the long class; never used by the short class).
#[inline]
fn fits(d: [i64; 3], wt: u32, wh: u32) -> bool {
    let (lt, lh) = ((1i64 << (wt - 1)) - 1, (1i64 << (wh - 1)) - 1);
    d[0].abs() <= lt && d[1].abs() <= lt && d[2].abs() <= lh
}

/// Splits one traversal payload into new streams (`records`: the
/// version-3 code's short-width byte), with the pair context `*ctx`
/// (advanced on success); `None` when the payload is not one [`join`]
/// rebuilds exactly (unparseable, non-zero padding, a residual in a longer
/// class than it needs).
fn split_payload(h: &[u8], payload: &[u8], ctx: &mut usize) -> Option<Streams> {
    let (ws, wb, wt, wh, we, v3) = widths(h)?;
    let mut t: Streams = Default::default();
    let mut c = *ctx;
    let buf = padded(payload.to_vec());
    let mut r = BitReader::new(&buf, payload.len());
    let sentinel = -(1i64 << (wt - 1));
    let end_bits = payload.len() as u64 * 8;
    let (st, sh) = if v3 {
        let (st, sh) = (r.get(4).ok()?, r.get(4).ok()?);
        if !(1..=wt).contains(&st) || !(1..=wh).contains(&sh) {
            return None;
        }
        t[RECORDS].push((st | sh << 4) as u8);
        (st, sh)
    } else {
        (0, 0)
    };
    loop {
        for _ in 0..9 {
            let v = r.get(wb).ok()?;
            t[ABSOLUTE].extend_from_slice(&(v as u16).to_le_bytes());
        }
        let mut depth = 0u32;
        let mut prev = 0u8;
        loop {
            let code = r.peek32().trailing_ones().min(5);
            r.get(if code == 5 { 5 } else { code + 1 }).ok()?;
            let k = if v3 {
                OP_BY_RANK[prev as usize][code as usize]
            } else {
                code as u8
            };
            prev = k;
            t[OPS].push(k);
            match k {
                0 => {
                    if v3 && r.get(1).ok()? == 0 {
                        let d = [
                            r.get_signed(st).ok()? as i64,
                            r.get_signed(st).ok()? as i64,
                            r.get_signed(sh).ok()? as i64,
                        ];
                        if !fits(d, st, sh) {
                            return None;
                        }
                        put_residual(&mut t, &mut c, d);
                        continue;
                    }
                    let d1 = r.get_signed(wt).ok()? as i64;
                    let d2 = r.get_signed(wt).ok()? as i64;
                    let dh = r.get_signed(wh).ok()? as i64;
                    let d = [d1, d2, dh];
                    if v3 && fits(d, st, sh) {
                        return None;
                    }
                    if d1 != sentinel {
                        // The join escapes what does not fit.
                        if !fits(d, wt, wh) {
                            return None;
                        }
                        put_residual(&mut t, &mut c, d);
                        continue;
                    }
                    if d2 != 0 || dh != 0 {
                        return None;
                    }
                    if we == 0 {
                        put_residual(&mut t, &mut c, [sentinel, 0, 0]);
                        for _ in 0..3 {
                            let v = r.get(wb).ok()?;
                            t[ABSOLUTE].extend_from_slice(&(v as u16).to_le_bytes());
                        }
                    } else {
                        let e = [0; 3].map(|_| r.get_signed(we).map(|v| v as i64));
                        let e = [e[0].ok()?, e[1].ok()?, e[2].ok()?];
                        if fits(e, wt, wh) {
                            return None;
                        }
                        put_residual(&mut t, &mut c, e);
                    }
                }
                2 => {
                    if depth == 0 {
                        break;
                    }
                    depth -= 1;
                }
                3 => {
                    let dir = r.get(1).ok()?;
                    let steps = r.get(ws).ok()?;
                    t[SPLITS].push(dir as u8);
                    t[SPLITS].extend_from_slice(&(steps as u16).to_le_bytes());
                    depth += 1;
                }
                _ => {}
            }
        }
        if r.position().div_ceil(8) * 8 >= end_bits {
            break;
        }
    }
    // The join writes zero padding.
    let pos = r.position();
    if pos.div_ceil(8) * 8 != end_bits
        || (pos < end_bits && r.get((end_bits - pos) as u32) != Ok(0))
    {
        return None;
    }
    *ctx = c;
    Some(t)
}

/// The streams of a raw block stream (everything after the file header)
/// of profile 2. Any record it cannot split stays as it is in `records`,
/// so [`join`] of the result is `raw` for every input.
pub fn split(raw: &[u8]) -> Vec<Vec<u8>> {
    let mut s: Streams = Default::default();
    let mut ctx = 0usize;
    let mut at = 0usize;
    let mut records = 0u64;
    while at < raw.len() {
        let rest = &raw[at..];
        if rest[0] != TAG_BLOCK || rest.len() < BLOCK_HEADER_BYTES {
            break;
        }
        let h = &rest[..BLOCK_HEADER_BYTES];
        let n = u32::from_le_bytes(h[4..8].try_into().expect("4 bytes")) as usize;
        if rest.len() - BLOCK_HEADER_BYTES < n {
            break;
        }
        let payload = &rest[BLOCK_HEADER_BYTES..BLOCK_HEADER_BYTES + n];
        s[RECORDS].extend_from_slice(h);
        if h[1] & 3 != 0 {
            if let Some(t) = split_payload(h, payload, &mut ctx) {
                s[RECORDS].push(FLAG_SPLIT);
                for (a, b) in s.iter_mut().zip(t) {
                    a.extend_from_slice(&b);
                }
            } else {
                s[RECORDS].push(FLAG_RAW);
                s[RECORDS].extend_from_slice(payload);
            }
        } else {
            s[RECORDS].extend_from_slice(payload);
        }
        at += BLOCK_HEADER_BYTES + n;
        records += 1;
    }
    s[RECORDS].extend_from_slice(&raw[at..]);
    s[RECORDS].splice(0..0, records.to_le_bytes());
    s.into_iter().collect()
}

/// The transport-2 bytes after the header: the table of frame lengths
/// (`u64` each), every stream of [`split`] as one zstd frame at `level`
/// (with its content checksum), then the CRC-32 of the table and the
/// frames (zstd ignores some frame-header bits, which the CRC covers).
pub fn compress(raw: &[u8], level: i32) -> std::io::Result<Vec<u8>> {
    let frames = split(raw)
        .iter()
        .map(|x| {
            let mut z = zstd::stream::write::Encoder::new(Vec::new(), level)?;
            z.include_checksum(true)?;
            std::io::Write::write_all(&mut z, x)?;
            z.finish()
        })
        .collect::<std::io::Result<Vec<Vec<u8>>>>()?;
    let mut out = Vec::new();
    for f in &frames {
        out.extend_from_slice(&(f.len() as u64).to_le_bytes());
    }
    for f in &frames {
        out.extend_from_slice(f);
    }
    let c = crate::checksum::crc32(&out);
    out.extend_from_slice(&c.to_le_bytes());
    Ok(out)
}

/// Reads the transport-2 bytes after the header from `r` (to its end) and
/// returns the raw block stream.
pub fn decompress<R: std::io::Read>(mut r: R) -> Result<Vec<u8>, FormatError> {
    use std::io::Read;
    let base = crate::header::HEADER_BYTES as u64;
    let mut table = [0u8; LENGTHS_BYTES];
    crate::decoder::read_full(&mut r, &mut table, base, "split stream lengths")?;
    let mut crc = crate::checksum::Crc32::new();
    crc.update(&table);
    let mut offset = base + LENGTHS_BYTES as u64;
    let mut streams: Vec<Vec<u8>> = Vec::with_capacity(STREAMS);
    for k in 0..STREAMS {
        let len = u64::from_le_bytes(table[8 * k..8 * k + 8].try_into().expect("8 bytes"));
        let mut frame = Vec::new();
        let io = |source| FormatError::Io { offset, source };
        (&mut r).take(len).read_to_end(&mut frame).map_err(io)?;
        if (frame.len() as u64) < len {
            return Err(FormatError::Truncated {
                offset,
                what: NAMES[k],
                needed: len,
                got: frame.len() as u64,
            });
        }
        crc.update(&frame);
        let mut x = Vec::new();
        zstd::stream::read::Decoder::new(&frame[..])
            .and_then(|mut z| z.read_to_end(&mut x))
            .map_err(io)?;
        streams.push(x);
        offset += len;
    }
    let mut stored = [0u8; 4];
    crate::decoder::read_full(&mut r, &mut stored, offset, "split transport CRC")?;
    let (stored, computed) = (u32::from_le_bytes(stored), crc.finish());
    if stored != computed {
        return Err(FormatError::Checksum {
            what: "split transport",
            block: None,
            offset,
            stored,
            computed,
        });
    }
    offset += 4;
    let mut extra = [0u8; 1];
    if r.read(&mut extra)
        .map_err(|source| FormatError::Io { offset, source })?
        != 0
    {
        return Err(FormatError::TrailingBytes { offset, count: 1 });
    }
    join(&streams, base)
}

/// Reads the streams of a split form (error offsets: the raw-equivalent
/// offset of the record being rebuilt).
struct Cursors<'a> {
    s: [&'a [u8]; STREAMS],
    at: [usize; STREAMS],
    ctx: usize,
}

const NAMES: [&str; STREAMS] = [
    "split stream records",
    "split stream ops",
    "split stream splits",
    "split stream absolute",
    "split stream pairs 0",
    "split stream pairs 1",
    "split stream pairs 2",
    "split stream pairs 3",
    "split stream wide 0",
    "split stream wide 1",
    "split stream wide 2",
    "split stream wide 3",
    "split stream heights 0",
    "split stream heights 1",
    "split stream heights 2",
    "split stream heights 3",
];

impl<'a> Cursors<'a> {
    fn take(&mut self, k: usize, n: usize, offset: u64) -> Result<&'a [u8], FormatError> {
        let left = self.s[k].len() - self.at[k];
        if left < n {
            return Err(FormatError::Truncated {
                offset,
                what: NAMES[k],
                needed: n as u64,
                got: left as u64,
            });
        }
        let b = &self.s[k][self.at[k]..self.at[k] + n];
        self.at[k] += n;
        Ok(b)
    }

    fn byte(&mut self, k: usize, offset: u64) -> Result<u8, FormatError> {
        Ok(self.take(k, 1, offset)?[0])
    }

    fn u16(&mut self, k: usize, offset: u64) -> Result<u64, FormatError> {
        let b = self.take(k, 2, offset)?;
        Ok(u16::from_le_bytes([b[0], b[1]]) as u64)
    }

    fn value(&mut self, k: usize, offset: u64) -> Result<u64, FormatError> {
        match self.byte(k, offset)? {
            ESCAPE => self.u16(k, offset),
            z => Ok(z as u64),
        }
    }

    fn residual(&mut self, offset: u64) -> Result<[i64; 3], FormatError> {
        let c = self.ctx;
        let p = self.byte(PAIRS + c, offset)?;
        let (a, b) = if p == ESCAPE {
            (self.value(WIDE + c, offset)?, self.value(WIDE + c, offset)?)
        } else if (p as u64) < PAIR_RADIX * PAIR_RADIX {
            (p as u64 % PAIR_RADIX, p as u64 / PAIR_RADIX)
        } else {
            return Err(bad(offset, "pair", p, "0..=224 or 255"));
        };
        let mut d = [unzz(a), unzz(b), 0];
        self.ctx = class(d);
        d[2] = unzz(self.value(HEIGHTS + self.ctx, offset)?);
        Ok(d)
    }
}

fn bad(offset: u64, field: &'static str, value: impl ToString, expected: &str) -> FormatError {
    FormatError::BadField {
        structure: "split transport",
        block: None,
        offset,
        field,
        value: value.to_string(),
        expected: expected.to_string(),
    }
}

/// Writes signed `v` in `w` bits, or an error when it does not fit.
fn put_fitting(
    w: &mut BitWriter,
    v: i64,
    width: u32,
    offset: u64,
    field: &'static str,
) -> Result<(), FormatError> {
    let lim = 1i64 << (width - 1);
    if v < -lim || v >= lim {
        return Err(bad(
            offset,
            field,
            v,
            &format!("a signed {width}-bit value"),
        ));
    }
    w.put_signed(v as i32, width);
    Ok(())
}

/// Rebuilds one traversal payload of `n` bytes from the field streams.
fn join_payload(h: &[u8], n: usize, c: &mut Cursors, offset: u64) -> Result<Vec<u8>, FormatError> {
    let Some((ws, wb, wt, wh, we, v3)) = widths(h) else {
        return Err(bad(
            offset,
            "widths",
            format!("{:?}", &h[40..44]),
            "the traversal widths of format-spec §13.1",
        ));
    };
    let end_bits = n as u64 * 8;
    let sentinel = -(1i64 << (wt - 1));
    let mut w = BitWriter::new();
    let (st, sh) = if v3 {
        let b = c.byte(RECORDS, offset)? as u32;
        let (st, sh) = (b & 15, b >> 4);
        if !(1..=wt).contains(&st) || !(1..=wh).contains(&sh) {
            return Err(bad(
                offset,
                "short_widths",
                b,
                "1..=w_tangent, 1..=w_height",
            ));
        }
        w.put(st, 4);
        w.put(sh, 4);
        (st, sh)
    } else {
        (0, 0)
    };
    let absolute = |w: &mut BitWriter, c: &mut Cursors| -> Result<(), FormatError> {
        let v = c.u16(ABSOLUTE, offset)?;
        if v >> wb != 0 {
            return Err(bad(offset, "absolute", v, &format!("a {wb}-bit value")));
        }
        w.put(v as u32, wb);
        Ok(())
    };
    loop {
        for _ in 0..9 {
            absolute(&mut w, c)?;
        }
        let mut depth = 0u32;
        let mut prev = 0u8;
        loop {
            if w.bit_len() > end_bits {
                return Err(bad(
                    offset,
                    "ops",
                    "more bits",
                    &format!("a payload of {n} bytes (payload_bytes)"),
                ));
            }
            let k = c.byte(OPS, offset)?;
            if k > 5 {
                return Err(bad(offset, "op", k, "0..=5"));
            }
            put_code(&mut w, if v3 { rank_of(prev, k) } else { k as u32 });
            prev = k;
            match k {
                0 => {
                    let d = c.residual(offset)?;
                    if v3 && fits(d, st, sh) {
                        w.put(0, 1);
                        w.put_signed(d[0] as i32, st);
                        w.put_signed(d[1] as i32, st);
                        w.put_signed(d[2] as i32, sh);
                        continue;
                    }
                    if v3 {
                        w.put(1, 1);
                    }
                    if d[0] == sentinel && d[1] == 0 && d[2] == 0 && we == 0 {
                        w.put_signed(sentinel as i32, wt);
                        w.put(0, wt + wh);
                        for _ in 0..3 {
                            absolute(&mut w, c)?;
                        }
                    } else if fits(d, wt, wh) {
                        w.put_signed(d[0] as i32, wt);
                        w.put_signed(d[1] as i32, wt);
                        w.put_signed(d[2] as i32, wh);
                    } else if we > 0 {
                        w.put_signed(sentinel as i32, wt);
                        w.put(0, wt + wh);
                        for v in d {
                            put_fitting(&mut w, v, we, offset, "escape_residual")?;
                        }
                    } else {
                        return Err(bad(
                            offset,
                            "residual",
                            format!("{d:?}"),
                            "a residual within w_tangent, w_height (w_escape = 0)",
                        ));
                    }
                }
                2 => {
                    if depth == 0 {
                        break;
                    }
                    depth -= 1;
                }
                3 => {
                    let dir = c.byte(SPLITS, offset)?;
                    let steps = c.u16(SPLITS, offset)?;
                    if dir > 1 || steps >> ws != 0 {
                        return Err(bad(
                            offset,
                            "split",
                            format!("{dir} {steps}"),
                            &format!("dir 0 or 1, steps in {ws} bits"),
                        ));
                    }
                    w.put(dir as u32, 1);
                    w.put(steps as u32, ws);
                    depth += 1;
                }
                _ => {}
            }
        }
        if w.bit_len().div_ceil(8) * 8 >= end_bits {
            break;
        }
    }
    let bytes = w.finish();
    if bytes.len() != n {
        return Err(bad(
            offset,
            "ops",
            format!("{} bytes", bytes.len()),
            &format!("{n} bytes (payload_bytes)"),
        ));
    }
    Ok(bytes)
}

/// The raw block stream of the streams of [`split`] (its inverse); any
/// inconsistency is a typed error. `base` is the raw offset of the first
/// byte (the header's length), for error offsets.
pub fn join(streams: &[Vec<u8>], base: u64) -> Result<Vec<u8>, FormatError> {
    if streams.len() != STREAMS {
        return Err(bad(base, "streams", streams.len(), &format!("{STREAMS}")));
    }
    let mut s: [&[u8]; STREAMS] = [&[]; STREAMS];
    for k in 0..STREAMS {
        s[k] = &streams[k];
    }
    let mut c = Cursors {
        s,
        at: [0; STREAMS],
        ctx: 0,
    };
    let mut raw = Vec::new();
    let count = c.take(RECORDS, 8, base)?;
    let count = u64::from_le_bytes(count.try_into().expect("8 bytes"));
    for _ in 0..count {
        let offset = base + raw.len() as u64;
        let h = c.take(RECORDS, BLOCK_HEADER_BYTES, offset)?;
        let n = u32::from_le_bytes(h[4..8].try_into().expect("4 bytes")) as usize;
        raw.extend_from_slice(h);
        if h[1] & 3 != 0 {
            match c.byte(RECORDS, offset)? {
                FLAG_SPLIT => {
                    let p = join_payload(h, n, &mut c, offset)?;
                    raw.extend_from_slice(&p);
                }
                FLAG_RAW => raw.extend_from_slice(c.take(RECORDS, n, offset)?),
                f => return Err(bad(offset, "traversal_flag", f, "0 (raw) or 1 (split)")),
            }
        } else {
            raw.extend_from_slice(c.take(RECORDS, n, offset)?);
        }
    }
    raw.extend_from_slice(&c.s[RECORDS][c.at[RECORDS]..]);
    c.at[RECORDS] = c.s[RECORDS].len();
    for k in 1..STREAMS {
        if c.at[k] != c.s[k].len() {
            return Err(bad(
                base + raw.len() as u64,
                NAMES[k],
                format!("{} bytes left", c.s[k].len() - c.at[k]),
                "every stream read to its end",
            ));
        }
    }
    Ok(raw)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::header::Profile;
    use crate::pack::{pack_mesh, PackOptions};
    use proptest::prelude::*;
    use uts_mesh::procedural;

    fn raw_stream(m: &uts_mesh::Mesh, lmax: f64, block: u32) -> Vec<u8> {
        let opts = PackOptions::new(lmax)
            .with_profile(Profile::Compact2)
            .with_block_triangles(block);
        let (bytes, _, _) = pack_mesh(m, &opts, Vec::new()).unwrap();
        bytes[crate::header::HEADER_BYTES..].to_vec()
    }

    #[test]
    fn join_inverts_split_and_moves_every_traversal_payload() {
        let mut spike = procedural::grid(8, 6, 0.01);
        spike.positions[30].z = 0.03;
        for (m, lmax, block) in [
            (procedural::icosphere(4), 0.03, 700),
            (procedural::grid(40, 30, 0.01), 0.02, 500),
            (spike, 0.0142, 4096),
        ] {
            let raw = raw_stream(&m, lmax, block);
            let streams = split(&raw);
            assert_eq!(join(&streams, 128).unwrap(), raw);
            // Every traversal payload went into the field streams: the
            // records stream is the raw stream less those payloads, plus
            // one flag byte per traversal block (and its short widths in
            // the version-3 code) and the record count.
            let (mut at, mut moved, mut traversals) = (0, 0, 0);
            while raw[at] == TAG_BLOCK {
                let n = u32::from_le_bytes(raw[at + 4..at + 8].try_into().unwrap()) as usize;
                if raw[at + 1] & 3 != 0 {
                    moved += n;
                    // The flag byte, and the short-width byte.
                    traversals += 1 + (raw[at + 1] & KIND_V3 != 0) as usize;
                }
                at += BLOCK_HEADER_BYTES + n;
            }
            assert!(traversals > 0);
            assert_eq!(streams[RECORDS].len(), raw.len() - moved + traversals + 8);
            let z = compress(&raw, 3).unwrap();
            assert_eq!(decompress(&z[..]).unwrap(), raw);
            assert!(decompress(&z[..z.len() - 1]).is_err());
        }
    }

    #[test]
    fn zigzag_roundtrips() {
        for d in -40000i64..40000 {
            assert_eq!(unzz(zz(d)), d);
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(300))]

        /// Any bytes, split, join back to themselves; any bytes as a
        /// stream (all in one stream, or spread over all) end in a raw
        /// stream or a typed error.
        #[test]
        fn arbitrary_streams_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..400), k in 0usize..STREAMS) {
            let streams = split(&bytes);
            prop_assert_eq!(join(&streams, 128).unwrap(), bytes.clone());
            let mut one = vec![Vec::new(); STREAMS];
            one[k] = bytes.clone();
            let _ = join(&one, 128);
            let spread: Vec<Vec<u8>> = (0..STREAMS).map(|j| bytes.iter().skip(j).step_by(STREAMS).copied().collect()).collect();
            let _ = join(&spread, 128);
        }

        /// Flipping bits of valid streams never panics.
        #[test]
        fn flipped_streams_never_panic(flips in proptest::collection::vec((0usize..STREAMS, any::<usize>()), 1..4)) {
            let raw = raw_stream(&procedural::icosphere(2), 0.1, 60);
            let mut streams = split(&raw);
            for (k, f) in flips {
                let n = streams[k].len() * 8;
                if n > 0 {
                    streams[k][(f % n) / 8] ^= 1 << (f % 8);
                }
            }
            let _ = join(&streams, 128);
        }
    }
}
