//! The split zstd transport (format-spec §2.3, transport 2, version 3): a
//! reversible transform of the raw block stream that moves every field of
//! the compact2 traversal payloads into byte-aligned streams of one field
//! kind each (op codes, tangent residual pairs, heights, ...), each
//! compressed as its own zstd frame, so that zstd's Huffman stage sees one
//! distribution per stream instead of bit-packed fields of mixed widths
//! (the idea of Blosc's shuffle). The fixed-width blocks themselves are
//! unchanged: [`join`] rebuilds the raw block stream byte for byte, and the
//! ordinary decoder (CRC, every "must") then reads it; [`SplitReader`]
//! lets [`crate::BlockReader`] decode a split traversal record straight
//! from the streams instead (`fast_decode_split`, which rebuilds the
//! payload's bits only for its CRC and falls back to the join whenever it
//! cannot prove the result the same).
//!
//! The streams are cut into chunks of whole block records (format-spec
//! §2.3): each chunk holds the 16 streams' sizes and piece lengths, their
//! pieces and a CRC-32; each stream is one zstd frame through all chunks
//! (one context per stream, flushed at every chunk's end, window
//! 2^[`WINDOW_LOG`]), so [`SplitReader`] decodes from any `Read` with 16
//! windows plus one chunk of memory, and refuses a chunk whose declared
//! sizes exceed [`MAX_CHUNK_BYTES`] before reading it.
//!
//! Streams, in order:
//!
//! | stream | holds |
//! |---|---|
//! | 0 `records` | the chunk's record headers, strip payloads, a traversal flag byte per traversal block; then raw bytes verbatim (the end record and footer) |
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
/// Format constant: the most decompressed bytes of one chunk (the sum of
/// its 16 stream sizes); a decoder refuses a chunk declaring more before
/// it reads or allocates anything for it.
pub const MAX_CHUNK_BYTES: usize = 1 << 22;
/// Format constant: a piece of a stream of `size` bytes has at most
/// `2 size + MAX_PIECE_OVERHEAD` bytes.
pub const MAX_PIECE_OVERHEAD: u64 = 64;
/// Format constant: the zstd window (log2 bytes) of every stream; a
/// decoder refuses frames that declare a larger one.
pub const WINDOW_LOG: u32 = 20;
/// Encoder choice: a chunk is closed once its streams hold this many bytes.
pub const CHUNK_TARGET_BYTES: usize = 1 << 20;
/// The tag of a chunk.
const TAG_CHUNK: u8 = 1;
/// The tag of the last chunk (its pieces end the zstd frames).
const TAG_LAST: u8 = 2;

pub(crate) const RECORDS: usize = 0;
pub(crate) const OPS: usize = 1;
pub(crate) const SPLITS: usize = 2;
pub(crate) const ABSOLUTE: usize = 3;
pub(crate) const PAIRS: usize = 4;
pub(crate) const WIDE: usize = 8;
pub(crate) const HEIGHTS: usize = 12;

/// The context class of a tangent magnitude.
#[inline]
pub(crate) fn class(d: [i64; 3]) -> usize {
    match d[0].unsigned_abs().max(d[1].unsigned_abs()) {
        0..=1 => 0,
        2..=4 => 1,
        5..=8 => 2,
        _ => 3,
    }
}

/// Per pair code below `PAIR_RADIX^2`: its two tangent residuals and their
/// context class (the join's table).
pub(crate) const PAIR_CODES: [(i8, i8, u8); 225] = {
    let mut t = [(0i8, 0i8, 0u8); 225];
    let mut p = 0;
    while p < 225 {
        let (a, b) = ((p % 15) as u64, (p / 15) as u64);
        let (x, y) = (unzz(a), unzz(b));
        let m = if x.unsigned_abs() > y.unsigned_abs() {
            x.unsigned_abs()
        } else {
            y.unsigned_abs()
        };
        let class = match m {
            0..=1 => 0,
            2..=4 => 1,
            5..=8 => 2,
            _ => 3,
        };
        t[p] = (x as i8, y as i8, class);
        p += 1;
    }
    t
};

/// The traversal flag byte: payload kept as is, in `records`.
const FLAG_RAW: u8 = 0;
/// The traversal flag byte: payload in the field streams.
pub(crate) const FLAG_SPLIT: u8 = 1;

/// Pair codes: both zig-zag values below this go in one byte.
pub(crate) const PAIR_RADIX: u64 = 15;
/// The escape byte of a pair or a value.
pub(crate) const ESCAPE: u8 = 255;

#[inline]
fn zz(d: i64) -> u64 {
    ((d << 1) ^ (d >> 63)) as u64
}

#[inline]
pub(crate) const fn unzz(z: u64) -> i64 {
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
pub(crate) fn fits(d: [i64; 3], wt: u32, wh: u32) -> bool {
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

/// One chunk of the split form: `count` whole block records (then, in
/// `records`, verbatim raw bytes) as 16 streams.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Chunk {
    /// Block records split in this chunk.
    pub count: u32,
    /// The chunk's part of each stream, [`STREAMS`] of them.
    pub streams: Vec<Vec<u8>>,
}

impl Chunk {
    fn new(count: u32, s: Streams) -> Chunk {
        Chunk {
            count,
            streams: s.into_iter().collect(),
        }
    }

    /// Decompressed bytes of the chunk (the sum of its streams' sizes).
    pub fn size(&self) -> usize {
        self.streams.iter().map(Vec::len).sum()
    }
}

fn streams_len(s: &Streams) -> usize {
    s.iter().map(Vec::len).sum()
}

/// The chunks of a raw block stream (everything after the file header)
/// of profile 2: whole block records, a chunk closed once its streams
/// hold `target_bytes` (clamped to 1..=[`MAX_CHUNK_BYTES`]) and never
/// above [`MAX_CHUNK_BYTES`]; the bytes after the last record (end record,
/// footer, or anything unparseable) verbatim in `records`, at most
/// `target_bytes` per chunk. Any record it cannot split stays as it is in
/// `records`, so [`join`] of the result is `raw` for every input.
pub fn split(raw: &[u8], target_bytes: usize) -> Vec<Chunk> {
    let target = target_bytes.clamp(1, MAX_CHUNK_BYTES);
    let mut chunks = Vec::new();
    let mut cur: Streams = Default::default();
    let (mut count, mut size) = (0u32, 0usize);
    let mut ctx = 0usize;
    let mut at = 0usize;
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
        let mut rec: Streams = Default::default();
        rec[RECORDS].extend_from_slice(h);
        let mut c = ctx;
        if h[1] & 3 != 0 {
            match split_payload(h, payload, &mut c) {
                Some(t) if streams_len(&t) + BLOCK_HEADER_BYTES < MAX_CHUNK_BYTES => {
                    rec[RECORDS].push(FLAG_SPLIT);
                    for (a, b) in rec.iter_mut().zip(t) {
                        a.extend_from_slice(&b);
                    }
                }
                _ => {
                    c = ctx;
                    rec[RECORDS].push(FLAG_RAW);
                    rec[RECORDS].extend_from_slice(payload);
                }
            }
        } else {
            rec[RECORDS].extend_from_slice(payload);
        }
        let len = streams_len(&rec);
        if len > MAX_CHUNK_BYTES {
            // Too large for one chunk even raw: verbatim from here.
            break;
        }
        if size + len > MAX_CHUNK_BYTES {
            chunks.push(Chunk::new(count, std::mem::take(&mut cur)));
            (count, size) = (0, 0);
        }
        for (a, b) in cur.iter_mut().zip(rec) {
            a.extend_from_slice(&b);
        }
        ctx = c;
        count += 1;
        size += len;
        at += BLOCK_HEADER_BYTES + n;
        if size >= target {
            chunks.push(Chunk::new(count, std::mem::take(&mut cur)));
            (count, size) = (0, 0);
        }
    }
    let mut rest = &raw[at..];
    while !rest.is_empty() {
        let m = rest.len().min(target - size);
        cur[RECORDS].extend_from_slice(&rest[..m]);
        rest = &rest[m..];
        size += m;
        if size >= target {
            chunks.push(Chunk::new(count, std::mem::take(&mut cur)));
            (count, size) = (0, 0);
        }
    }
    if size > 0 || count > 0 || chunks.is_empty() {
        chunks.push(Chunk::new(count, cur));
    }
    chunks
}

fn put_varint(out: &mut Vec<u8>, mut v: u64) {
    while v >= 0x80 {
        out.push(v as u8 | 0x80);
        v >>= 7;
    }
    out.push(v as u8);
}

/// The largest piece a chunk may declare for a stream of `size` bytes.
pub fn max_piece_bytes(size: u64) -> u64 {
    2 * size + MAX_PIECE_OVERHEAD
}

/// The transport-2 bytes after the header: the chunks of [`split`] (at
/// [`CHUNK_TARGET_BYTES`]), each stream compressed by one zstd context
/// at `level` (window 2^[`WINDOW_LOG`], content checksum) that is flushed
/// at every chunk's end and ends its frame with the last chunk.
pub fn compress(raw: &[u8], level: i32) -> std::io::Result<Vec<u8>> {
    compress_chunks(&split(raw, CHUNK_TARGET_BYTES), level)
}

/// [`compress`] of given chunks (non-empty; each of at most
/// [`MAX_CHUNK_BYTES`]).
pub fn compress_chunks(chunks: &[Chunk], level: i32) -> std::io::Result<Vec<u8>> {
    compress_chunks_with(chunks, level, WINDOW_LOG, false)
}

/// [`compress_chunks`] with another zstd window (log2 bytes) or with an
/// independent frame per piece (`independent`): for measuring the
/// choices of format-spec §2.3; only `window_log <= WINDOW_LOG` without
/// `independent` writes a conforming file.
pub fn compress_chunks_with(
    chunks: &[Chunk],
    level: i32,
    window_log: u32,
    independent: bool,
) -> std::io::Result<Vec<u8>> {
    use std::io::Write;
    let last = chunks.len().saturating_sub(1);
    let mut pieces = vec![vec![Vec::new(); STREAMS]; chunks.len()];
    let context = || -> std::io::Result<zstd::stream::write::Encoder<'static, Vec<u8>>> {
        let mut z = zstd::stream::write::Encoder::new(Vec::new(), level)?;
        z.include_checksum(true)?;
        z.window_log(window_log)?;
        Ok(z)
    };
    // One context at a time: the streams are independent.
    for k in 0..STREAMS {
        let mut z = context()?;
        for (i, c) in chunks.iter().enumerate() {
            z.write_all(&c.streams[k])?;
            if i < last {
                if independent {
                    pieces[i][k] = std::mem::replace(&mut z, context()?).finish()?;
                } else {
                    z.flush()?;
                    pieces[i][k] = std::mem::take(z.get_mut());
                }
            }
        }
        pieces[last][k] = z.finish()?;
    }
    let mut out = Vec::new();
    for (i, (c, p)) in chunks.iter().zip(&pieces).enumerate() {
        let start = out.len();
        out.push(if i == last { TAG_LAST } else { TAG_CHUNK });
        put_varint(&mut out, c.count as u64);
        for s in &c.streams {
            put_varint(&mut out, s.len() as u64);
        }
        for (s, x) in c.streams.iter().zip(p) {
            let conforming = window_log <= WINDOW_LOG && !independent;
            if conforming
                && (c.size() > MAX_CHUNK_BYTES || x.len() as u64 > max_piece_bytes(s.len() as u64))
            {
                return Err(std::io::Error::other(format!(
                    "split chunk {i} exceeds the bounds of format-spec §2.3"
                )));
            }
            put_varint(&mut out, x.len() as u64);
        }
        for x in p {
            out.extend_from_slice(x);
        }
        let crc = crate::checksum::crc32(&out[start..]);
        out.extend_from_slice(&crc.to_le_bytes());
    }
    Ok(out)
}

/// Reads the transport-2 bytes after the header from `r` (to its end) and
/// returns the raw block stream (for tools and tests; [`SplitReader`]
/// reads it with bounded memory).
pub fn decompress<R: std::io::Read>(r: R) -> Result<Vec<u8>, FormatError> {
    let mut s = SplitReader::new(r)?;
    let mut raw = Vec::new();
    while s.fill(false)? {
        raw.extend_from_slice(&s.raw[s.pos..]);
        s.pos = s.raw.len();
    }
    Ok(raw)
}

/// The streaming reader of transport 2: reads one chunk at a time from
/// `r` and yields the raw block stream through [`std::io::Read`] (errors
/// are [`FormatError`]s inside the `io::Error`). Memory: 16 zstd windows
/// of 2^[`WINDOW_LOG`] bytes plus one chunk (its pieces, streams and
/// rebuilt raw bytes), whatever the file's size.
///
/// A chunk is joined one record at a time, as it is read (its records in
/// order, then its verbatim tail and the check that every stream was read
/// to its end), so that [`crate::BlockReader`] can decode a split
/// traversal record straight from the streams instead
/// (`SplitReader::next_block_direct`); a join error is reported when
/// the reader reaches its record.
pub struct SplitReader<R: std::io::Read> {
    r: R,
    /// File offset of the next byte of `r`.
    offset: u64,
    /// Index of the next chunk.
    chunk: u64,
    dec: Vec<zstd::stream::raw::Decoder<'static>>,
    pieces: Vec<u8>,
    streams: Vec<Vec<u8>>,
    raw: Vec<u8>,
    pos: usize,
    /// Raw offset of the next byte to join.
    raw_offset: u64,
    ctx: usize,
    /// The read positions in the chunk's streams.
    at: [usize; STREAMS],
    /// Records of the chunk not yet joined.
    left: u32,
    /// The chunk's tail (verbatim bytes, the end-of-streams check) is
    /// still to be joined.
    tail: bool,
    /// The chunk is the last one.
    last: bool,
    /// The last chunk was read (or an error occurred).
    done: bool,
}

fn chunk_error(
    chunk: u64,
    offset: u64,
    stream: &'static str,
    found: impl ToString,
    expected: impl ToString,
) -> FormatError {
    FormatError::SplitChunk {
        chunk,
        offset,
        stream,
        found: found.to_string(),
        expected: expected.to_string(),
    }
}

/// Decompresses `piece` into exactly `out.len()` bytes; returns whether
/// the frame ended.
fn inflate(
    d: &mut zstd::stream::raw::Decoder<'static>,
    piece: &[u8],
    out: &mut [u8],
) -> Result<bool, String> {
    use zstd::stream::raw::{InBuffer, Operation, OutBuffer};
    if piece.is_empty() {
        // No call: zstd counts calls without progress and fails after a
        // few (a stream can be empty in many chunks in a row).
        return if out.is_empty() {
            Ok(false)
        } else {
            Err("0 bytes".into())
        };
    }
    let mut input = InBuffer::around(piece);
    let mut produced = 0usize;
    let mut ended;
    loop {
        let before = (input.pos(), produced);
        if produced < out.len() {
            let mut o = OutBuffer::around(&mut out[produced..]);
            ended = d.run(&mut input, &mut o).map_err(|e| e.to_string())? == 0;
            produced += o.pos();
        } else {
            let mut one = [0u8; 1];
            let mut o = OutBuffer::around(&mut one[..]);
            ended = d.run(&mut input, &mut o).map_err(|e| e.to_string())? == 0;
            if o.pos() > 0 {
                return Err(format!("more than {} bytes", out.len()));
            }
        }
        if (input.pos(), produced) == before || (ended && input.pos() == piece.len()) {
            break;
        }
        if ended {
            return Err("bytes after the end of the zstd frame".into());
        }
    }
    if input.pos() < piece.len() {
        return Err(format!("{} piece bytes left", piece.len() - input.pos()));
    }
    if produced < out.len() {
        return Err(format!("{produced} bytes"));
    }
    Ok(ended)
}

impl<R: std::io::Read> SplitReader<R> {
    /// A reader of the transport-2 bytes that follow the header.
    pub fn new(r: R) -> Result<SplitReader<R>, FormatError> {
        let offset = crate::header::HEADER_BYTES as u64;
        let io = |source| FormatError::Io { offset, source };
        let dec = (0..STREAMS)
            .map(|_| {
                let mut d = zstd::stream::raw::Decoder::new()?;
                d.set_parameter(zstd::zstd_safe::DParameter::WindowLogMax(WINDOW_LOG))?;
                Ok(d)
            })
            .collect::<std::io::Result<Vec<_>>>()
            .map_err(io)?;
        Ok(SplitReader {
            r,
            offset,
            chunk: 0,
            dec,
            pieces: Vec::new(),
            streams: vec![Vec::new(); STREAMS],
            raw: Vec::new(),
            pos: 0,
            raw_offset: offset,
            ctx: 0,
            at: [0; STREAMS],
            left: 0,
            tail: false,
            last: false,
            done: false,
        })
    }

    fn byte(
        &mut self,
        crc: &mut crate::checksum::Crc32,
        what: &'static str,
    ) -> Result<u8, FormatError> {
        let mut b = [0u8; 1];
        crate::decoder::read_full(&mut self.r, &mut b, self.offset, what)?;
        self.offset += 1;
        crc.update(&b);
        Ok(b[0])
    }

    fn varint(
        &mut self,
        crc: &mut crate::checksum::Crc32,
        start: u64,
        what: &'static str,
    ) -> Result<u64, FormatError> {
        let mut v = 0u64;
        for i in 0..5 {
            let b = self.byte(crc, what)?;
            v |= ((b & 0x7f) as u64) << (7 * i);
            if b & 0x80 == 0 {
                if v >> 32 != 0 {
                    break;
                }
                return Ok(v);
            }
        }
        Err(chunk_error(
            self.chunk,
            start,
            what,
            "a longer varint",
            "a varint below 2^32 (at most 5 bytes)",
        ))
    }

    /// Reads, checks and decompresses the next chunk into `self.streams`
    /// (joined by [`SplitReader::fill`]); `false` after the last one.
    fn next_chunk(&mut self) -> Result<bool, FormatError> {
        use std::io::Read;
        if self.done {
            return Ok(false);
        }
        self.done = true;
        let start = self.offset;
        let k_chunk = self.chunk;
        let mut crc = crate::checksum::Crc32::new();
        let tag = self.byte(&mut crc, "split chunk tag")?;
        if tag != TAG_CHUNK && tag != TAG_LAST {
            return Err(chunk_error(
                k_chunk,
                start,
                "tag",
                tag,
                "1 (a chunk) or 2 (the last chunk)",
            ));
        }
        let count = self.varint(&mut crc, start, "split chunk count")?;
        let mut sizes = [0u64; STREAMS];
        let mut lengths = [0u64; STREAMS];
        for s in sizes.iter_mut() {
            *s = self.varint(&mut crc, start, "split chunk size")?;
        }
        let total: u64 = sizes.iter().sum();
        if total > MAX_CHUNK_BYTES as u64 {
            return Err(chunk_error(
                k_chunk,
                start,
                "all streams",
                format!("{total} decompressed bytes"),
                format!("at most {MAX_CHUNK_BYTES} (MAX_CHUNK_BYTES)"),
            ));
        }
        for k in 0..STREAMS {
            lengths[k] = self.varint(&mut crc, start, "split chunk length")?;
            if lengths[k] > max_piece_bytes(sizes[k]) {
                return Err(chunk_error(
                    k_chunk,
                    start,
                    NAMES[k],
                    format!("a piece of {} bytes", lengths[k]),
                    format!("at most 2 x {} + {MAX_PIECE_OVERHEAD} bytes", sizes[k]),
                ));
            }
        }
        // Bounded by the checks above: at most 2 MAX_CHUNK_BYTES + 16 x 64.
        let piece_bytes: u64 = lengths.iter().sum();
        self.pieces.clear();
        let at = self.offset;
        let got = (&mut self.r)
            .take(piece_bytes)
            .read_to_end(&mut self.pieces)
            .map_err(|source| crate::decoder::from_io(at, source))?;
        if (got as u64) < piece_bytes {
            return Err(FormatError::Truncated {
                offset: at,
                what: "split chunk pieces",
                needed: piece_bytes,
                got: got as u64,
            });
        }
        self.offset += piece_bytes;
        crc.update(&self.pieces);
        let mut stored = [0u8; 4];
        crate::decoder::read_full(&mut self.r, &mut stored, self.offset, "split chunk CRC")?;
        self.offset += 4;
        let (stored, computed) = (u32::from_le_bytes(stored), crc.finish());
        if stored != computed {
            return Err(FormatError::Checksum {
                what: "split transport chunk",
                block: None,
                offset: start,
                stored,
                computed,
            });
        }
        let last = tag == TAG_LAST;
        let mut p = 0usize;
        for k in 0..STREAMS {
            let piece = &self.pieces[p..p + lengths[k] as usize];
            p += lengths[k] as usize;
            let s = &mut self.streams[k];
            s.clear();
            s.resize(sizes[k] as usize, 0);
            let ended = inflate(&mut self.dec[k], piece, s).map_err(|found| {
                chunk_error(
                    k_chunk,
                    start,
                    NAMES[k],
                    found,
                    format!("a zstd piece of {} bytes", sizes[k]),
                )
            })?;
            if ended != last {
                return Err(chunk_error(
                    k_chunk,
                    start,
                    NAMES[k],
                    if ended {
                        "the end of the zstd frame"
                    } else {
                        "an unfinished zstd frame"
                    },
                    if last {
                        "the frame's end in the last chunk"
                    } else {
                        "the frame's end in the last chunk only"
                    },
                ));
            }
        }
        if count > u32::MAX as u64 {
            return Err(chunk_error(k_chunk, start, "count", count, "below 2^32"));
        }
        self.raw.clear();
        self.pos = 0;
        self.at = [0; STREAMS];
        self.left = count as u32;
        self.tail = true;
        self.last = last;
        self.chunk += 1;
        self.done = last;
        Ok(true)
    }

    /// After an error: nothing more to read.
    fn fail(&mut self, e: FormatError) -> FormatError {
        self.done = true;
        self.left = 0;
        self.tail = false;
        self.raw.clear();
        self.pos = 0;
        e
    }

    /// Makes `self.raw[self.pos..]` non-empty (the next record joined, or
    /// the chunk's tail, or the next chunk read); `false` at the end.
    /// With `at_record`, stops instead before joining a record (then
    /// `self.raw[self.pos..]` is empty and `self.left > 0`).
    fn fill(&mut self, at_record: bool) -> Result<bool, FormatError> {
        while self.pos == self.raw.len() {
            self.raw.clear();
            self.pos = 0;
            if self.left > 0 {
                if at_record {
                    return Ok(true);
                }
                let mut c = Cursors::new(&self.streams, self.at, self.ctx);
                let r = join_record(&mut c, self.raw_offset, &mut self.raw);
                (self.at, self.ctx) = (c.at, c.ctx);
                r.map_err(|e| self.fail(e))?;
                self.left -= 1;
            } else if self.tail {
                self.tail = false;
                let mut c = Cursors::new(&self.streams, self.at, self.ctx);
                let r = join_tail(&mut c, self.raw_offset, &mut self.raw);
                (self.at, self.ctx) = (c.at, c.ctx);
                r.map_err(|e| self.fail(e))?;
                if self.last {
                    let mut extra = [0u8; 1];
                    let at = self.offset;
                    let got = self
                        .r
                        .read(&mut extra)
                        .map_err(|source| crate::decoder::from_io(at, source))
                        .map_err(|e| self.fail(e))?;
                    if got != 0 {
                        return Err(self.fail(FormatError::TrailingBytes {
                            offset: at,
                            count: 1,
                        }));
                    }
                }
            } else if !self.next_chunk().map_err(|e| self.fail(e))? {
                return Ok(false);
            }
            self.raw_offset += self.raw.len() as u64;
        }
        Ok(true)
    }

    /// Decodes the next block record into `out` straight from the split
    /// streams ([`crate::fast_decode_split`]) when the raw stream is at a
    /// split traversal record that decodes so (`index`, `offset`: the
    /// block's index and raw offset); `false` otherwise, with nothing
    /// consumed: the record (or whatever comes next) is then read through
    /// [`std::io::Read`], joined, and decoded the ordinary way. Errors:
    /// those of reading the next chunk, as the `Read` path reports them.
    pub(crate) fn next_block_direct(
        &mut self,
        h: &crate::header::Header,
        index: u32,
        offset: u64,
        scratch: &mut crate::block::DecodeScratch,
        out: &mut crate::block::DecodedBlock,
    ) -> Result<bool, FormatError> {
        loop {
            if self.pos < self.raw.len() {
                return Ok(false);
            }
            if self.left > 0 {
                break;
            }
            if self.tail && self.at[RECORDS] < self.streams[RECORDS].len() {
                // Verbatim bytes: through `Read`.
                return Ok(false);
            }
            // An empty tail (its checks) or the next chunk, up to its
            // first record.
            if !self.fill(true)? {
                return Ok(false);
            }
        }
        if offset != self.raw_offset {
            return Ok(false);
        }
        let k = crate::fast_decode_paper::kernel();
        if !crate::fast_decode_split::decode_record(
            k,
            h,
            &self.streams,
            &mut self.at,
            &mut self.ctx,
            index,
            offset,
            scratch,
            out,
        ) {
            return Ok(false);
        }
        self.left -= 1;
        self.raw_offset += out.stats.record_bytes as u64;
        Ok(true)
    }
}

impl<R: std::io::Read> std::io::Read for SplitReader<R> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        if !self.fill(false).map_err(std::io::Error::other)? {
            return Ok(0);
        }
        let n = buf.len().min(self.raw.len() - self.pos);
        buf[..n].copy_from_slice(&self.raw[self.pos..self.pos + n]);
        self.pos += n;
        Ok(n)
    }
}

/// Reads the streams of a split form (error offsets: the raw-equivalent
/// offset of the record being rebuilt).
pub(crate) struct Cursors<'a> {
    s: [&'a [u8]; STREAMS],
    pub(crate) at: [usize; STREAMS],
    pub(crate) ctx: usize,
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
    pub(crate) fn new(streams: &'a [Vec<u8>], at: [usize; STREAMS], ctx: usize) -> Cursors<'a> {
        let mut s: [&[u8]; STREAMS] = [&[]; STREAMS];
        for (d, v) in s.iter_mut().zip(streams) {
            *d = v;
        }
        Cursors { s, at, ctx }
    }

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

    #[inline]
    fn byte(&mut self, k: usize, offset: u64) -> Result<u8, FormatError> {
        match self.s[k].get(self.at[k]) {
            Some(&b) => {
                self.at[k] += 1;
                Ok(b)
            }
            None => Err(self.take(k, 1, offset).expect_err("at the end")),
        }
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
        let mut d = if (p as u64) < PAIR_RADIX * PAIR_RADIX {
            // One look-up: the pair's two values and their class.
            let (x, y, class) = PAIR_CODES[p as usize];
            self.ctx = class as usize;
            [x as i64, y as i64, 0]
        } else if p == ESCAPE {
            let (a, b) = (self.value(WIDE + c, offset)?, self.value(WIDE + c, offset)?);
            let d = [unzz(a), unzz(b), 0];
            self.ctx = class(d);
            d
        } else {
            return Err(bad(offset, "pair", p, "0..=224 or 255"));
        };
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
                        // The flag 0 and the two tangents (1 + 2 st <= 31
                        // bits) in one field, then the height.
                        let m = (1u32 << st) - 1;
                        w.put(
                            ((d[0] as u32 & m) << 1) | ((d[1] as u32 & m) << (1 + st)),
                            1 + 2 * st,
                        );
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

/// Appends the raw bytes of one chunk (`count` records, then the rest of
/// `records` verbatim) to `raw`; the pair context `*ctx` carries over
/// from the chunk before. `base` is the raw offset of the chunk's first
/// byte, for error offsets. Every stream must be read to its end.
pub fn join_chunk(
    count: u32,
    streams: &[Vec<u8>],
    base: u64,
    ctx: &mut usize,
    raw: &mut Vec<u8>,
) -> Result<(), FormatError> {
    if streams.len() != STREAMS {
        return Err(bad(base, "streams", streams.len(), &format!("{STREAMS}")));
    }
    let mut c = Cursors::new(streams, [0; STREAMS], *ctx);
    let first = raw.len();
    for _ in 0..count {
        join_record(&mut c, base + (raw.len() - first) as u64, raw)?;
    }
    join_tail(&mut c, base + (raw.len() - first) as u64, raw)?;
    *ctx = c.ctx;
    Ok(())
}

/// Appends the raw bytes of the next record of a chunk (at raw offset
/// `offset`) to `raw`.
pub(crate) fn join_record(
    c: &mut Cursors,
    offset: u64,
    raw: &mut Vec<u8>,
) -> Result<(), FormatError> {
    let h = c.take(RECORDS, BLOCK_HEADER_BYTES, offset)?;
    if h[0] != TAG_BLOCK {
        return Err(bad(offset, "tag", h[0], "0x42 'B' (a block record)"));
    }
    let n = u32::from_le_bytes(h[4..8].try_into().expect("4 bytes")) as usize;
    raw.extend_from_slice(h);
    if h[1] & 3 != 0 {
        match c.byte(RECORDS, offset)? {
            FLAG_SPLIT => {
                let p = join_payload(h, n, c, offset)?;
                raw.extend_from_slice(&p);
            }
            FLAG_RAW => raw.extend_from_slice(c.take(RECORDS, n, offset)?),
            f => return Err(bad(offset, "traversal_flag", f, "0 (raw) or 1 (split)")),
        }
    } else {
        raw.extend_from_slice(c.take(RECORDS, n, offset)?);
    }
    Ok(())
}

/// Appends the rest of `records` (verbatim, at raw offset `offset`) to
/// `raw`, then checks that every stream of the chunk was read to its end.
fn join_tail(c: &mut Cursors, offset: u64, raw: &mut Vec<u8>) -> Result<(), FormatError> {
    let first = raw.len();
    raw.extend_from_slice(&c.s[RECORDS][c.at[RECORDS]..]);
    c.at[RECORDS] = c.s[RECORDS].len();
    for k in 1..STREAMS {
        if c.at[k] != c.s[k].len() {
            return Err(bad(
                offset + (raw.len() - first) as u64,
                NAMES[k],
                format!("{} bytes left", c.s[k].len() - c.at[k]),
                "every stream of the chunk read to its end",
            ));
        }
    }
    Ok(())
}

/// The raw block stream of the chunks of [`split`] (its inverse); any
/// inconsistency is a typed error. `base` is the raw offset of the first
/// byte (the header's length), for error offsets.
pub fn join(chunks: &[Chunk], base: u64) -> Result<Vec<u8>, FormatError> {
    let mut raw = Vec::new();
    let mut ctx = 0;
    for c in chunks {
        join_chunk(
            c.count,
            &c.streams,
            base + raw.len() as u64,
            &mut ctx,
            &mut raw,
        )?;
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
            let chunks = split(&raw, CHUNK_TARGET_BYTES);
            assert_eq!(chunks.len(), 1);
            assert_eq!(join(&chunks, 128).unwrap(), raw);
            // Every traversal payload went into the field streams: the
            // records stream is the raw stream less those payloads, plus
            // one flag byte per traversal block (and its short widths in
            // the version-3 code).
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
            assert_eq!(
                chunks[0].streams[RECORDS].len(),
                raw.len() - moved + traversals
            );
            let z = compress(&raw, 3).unwrap();
            assert_eq!(decompress(&z[..]).unwrap(), raw);
            assert!(decompress(&z[..z.len() - 1]).is_err());
        }
    }

    /// Chunks hold whole records, respect the target (a chunk closes at
    /// the first record that reaches it), and the chunked form decodes to
    /// the raw stream however small the chunks.
    #[test]
    fn several_chunks_roundtrip_with_whole_records() {
        let raw = raw_stream(&procedural::icosphere(4), 0.03, 300);
        let whole = compress(&raw, 3).unwrap();
        for target in [1, 100, 700, 3000] {
            let chunks = split(&raw, target);
            assert!(chunks.len() > 3, "target {target}: {} chunks", chunks.len());
            let records: u32 = chunks.iter().map(|c| c.count).sum();
            let mut at = 0;
            let mut n = 0;
            while raw[at] == TAG_BLOCK {
                at += BLOCK_HEADER_BYTES
                    + u32::from_le_bytes(raw[at + 4..at + 8].try_into().unwrap()) as usize;
                n += 1;
            }
            assert_eq!(records, n);
            for c in &chunks[..chunks.len() - 1] {
                assert!(c.size() >= target.min(MAX_CHUNK_BYTES));
            }
            assert_eq!(join(&chunks, 128).unwrap(), raw);
            let z = compress_chunks(&chunks, 3).unwrap();
            assert_eq!(decompress(&z[..]).unwrap(), raw);
            if target == 1 {
                // Per record, the flushed contexts cost little over one chunk.
                assert!(z.len() > whole.len());
            }
        }
    }

    /// A chunk declaring more than MAX_CHUNK_BYTES is refused from its
    /// header alone: the error comes with no piece byte present, so the
    /// decoder never read or allocated for it.
    #[test]
    fn oversized_chunk_is_refused_before_reading_it() {
        let mut z = vec![TAG_LAST, 0];
        put_varint(&mut z, MAX_CHUNK_BYTES as u64 + 1);
        z.extend_from_slice(&[0; STREAMS - 1]);
        match decompress(&z[..]) {
            Err(FormatError::SplitChunk {
                chunk: 0,
                stream: "all streams",
                ref expected,
                ..
            }) => assert!(expected.contains(&MAX_CHUNK_BYTES.to_string())),
            other => panic!("{other:?}"),
        }
        // A piece longer than its size allows, likewise.
        let mut z = vec![TAG_LAST, 0];
        z.extend_from_slice(&[0; STREAMS]);
        put_varint(&mut z, 1 << 30);
        match decompress(&z[..]) {
            Err(FormatError::SplitChunk {
                stream: "split stream records",
                ..
            }) => {}
            other => panic!("{other:?}"),
        }
        // Within the bounds, a piece that decompresses to more than its
        // declared size is a typed error naming the stream.
        let raw = raw_stream(&procedural::icosphere(2), 0.1, 60);
        let mut chunks = split(&raw, CHUNK_TARGET_BYTES);
        chunks[0].streams[OPS].push(0);
        let mut z = compress_chunks(&chunks, 3).unwrap();
        // Declare one op byte less: rewrite the size varint of `ops`.
        let mut at = 2;
        while z[at] & 0x80 != 0 {
            at += 1;
        }
        at += 1;
        let mut v = 0u64;
        let mut sh = 0;
        let start = at;
        loop {
            v |= ((z[at] & 0x7f) as u64) << sh;
            sh += 7;
            at += 1;
            if z[at - 1] & 0x80 == 0 {
                break;
            }
        }
        let mut new = Vec::new();
        put_varint(&mut new, v - 1);
        if new.len() == at - start {
            z[start..at].copy_from_slice(&new);
            // Fix the chunk CRC so the size check is what fails.
            let end = z.len() - 4;
            let crc = crate::checksum::crc32(&z[..end]);
            z[end..].copy_from_slice(&crc.to_le_bytes());
            match decompress(&z[..]) {
                Err(FormatError::SplitChunk {
                    stream: "split stream ops",
                    ref found,
                    ..
                }) => assert!(found.contains("more than"), "{found}"),
                other => panic!("{other:?}"),
            }
        }
    }

    #[test]
    fn every_prefix_and_bit_flip_of_a_chunked_form_is_a_typed_error() {
        let raw = raw_stream(&procedural::icosphere(2), 0.1, 60);
        let z = compress_chunks(&split(&raw, 200), 19).unwrap();
        assert_eq!(decompress(&z[..]).unwrap(), raw);
        for n in 0..z.len() {
            assert!(decompress(&z[..n]).is_err(), "prefix {n}");
        }
        for bit in 0..z.len() * 8 {
            let mut c = z.clone();
            c[bit / 8] ^= 1 << (bit % 8);
            assert!(decompress(&c[..]).is_err(), "bit {bit}");
        }
    }

    /// A reader that hands out one byte per call, as a slow pipe may.
    struct Trickle<'a>(&'a [u8]);

    impl std::io::Read for Trickle<'_> {
        fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
            if self.0.is_empty() || buf.is_empty() {
                return Ok(0);
            }
            buf[0] = self.0[0];
            self.0 = &self.0[1..];
            Ok(1)
        }
    }

    /// The block decoder reads a file of many chunks from a pipe-like
    /// reader and yields the triangles of the raw file.
    #[test]
    fn block_reader_decodes_many_chunks_from_a_trickle() {
        let opts = PackOptions::new(0.03)
            .with_profile(Profile::Compact2)
            .with_block_triangles(200);
        let m = procedural::icosphere(4);
        let (file, _, _) = pack_mesh(&m, &opts, Vec::new()).unwrap();
        let head = crate::header::HEADER_BYTES;
        let mut h = crate::header::Header::from_bytes(file[..head].try_into().unwrap()).unwrap();
        h.transport = crate::header::Transport::ZstdSplit;
        h.version = 3;
        let chunks = split(&file[head..], 500);
        assert!(chunks.len() > 5);
        let mut z = h.to_bytes().to_vec();
        z.extend_from_slice(&compress_chunks(&chunks, 3).unwrap());
        let want = crate::BlockReader::open(&file[..])
            .unwrap()
            .read_all_triangles()
            .unwrap();
        let got = crate::BlockReader::open(Trickle(&z))
            .unwrap()
            .read_all_triangles()
            .unwrap();
        assert_eq!(got, want);
        assert_eq!(got.len(), m.triangles.len());
        // A chunk cut short ends in a typed error, not a partial success.
        let cut = crate::BlockReader::open(Trickle(&z[..z.len() - 10]))
            .unwrap()
            .read_all_triangles();
        assert!(matches!(cut, Err(FormatError::Truncated { .. })), "{cut:?}");
    }

    #[test]
    fn zigzag_roundtrips() {
        for d in -40000i64..40000 {
            assert_eq!(unzz(zz(d)), d);
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(300))]

        /// Any bytes, split at any target, join back to themselves and
        /// roundtrip through the compressed form; any bytes as a stream
        /// (all in one stream, or spread over all) end in a raw stream or
        /// a typed error.
        #[test]
        fn arbitrary_streams_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..400), k in 0usize..STREAMS, target in 1usize..500) {
            let chunks = split(&bytes, target);
            prop_assert_eq!(join(&chunks, 128).unwrap(), bytes.clone());
            let z = compress_chunks(&chunks, 1).unwrap();
            prop_assert_eq!(decompress(&z[..]).unwrap(), bytes.clone());
            let mut one = vec![Vec::new(); STREAMS];
            one[k] = bytes.clone();
            let _ = join(&[Chunk { count: 3, streams: one }], 128);
            let spread: Vec<Vec<u8>> = (0..STREAMS).map(|j| bytes.iter().skip(j).step_by(STREAMS).copied().collect()).collect();
            let _ = join(&[Chunk { count: 1, streams: spread }], 128);
            let _ = decompress(&bytes[..]);
        }

        /// Several chunks of a real stream roundtrip at any target.
        #[test]
        fn chunked_roundtrip(target in 1usize..5000, block in 20u32..400) {
            let raw = raw_stream(&procedural::icosphere(3), 0.06, block);
            let chunks = split(&raw, target);
            let z = compress_chunks(&chunks, 1).unwrap();
            prop_assert_eq!(decompress(&z[..]).unwrap(), raw);
        }

        /// Flipping bits of valid streams never panics.
        #[test]
        fn flipped_streams_never_panic(flips in proptest::collection::vec((0usize..STREAMS, any::<usize>()), 1..4)) {
            let raw = raw_stream(&procedural::icosphere(2), 0.1, 60);
            let mut chunks = split(&raw, CHUNK_TARGET_BYTES);
            for (k, f) in flips {
                let n = chunks[0].streams[k].len() * 8;
                if n > 0 {
                    chunks[0].streams[k][(f % n) / 8] ^= 1 << (f % 8);
                }
            }
            let _ = join(&chunks, 128);
        }
    }
}
