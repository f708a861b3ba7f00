//! The fast decoder of split-transport traversal blocks (format-spec §2.3,
//! §13): decodes a `compact2` traversal block straight from the split
//! transport's field streams (ops, pairs, heights, ...), without first
//! joining them into the bit-packed payload and reading that back.
//!
//! It is the fast traversal decoder's loop
//! ([`crate::fast_decode_compact2::decode_body`]) with another source of
//! fields ([`SplitFields`]): each field is read from its stream, checked
//! as the join checks it ([`crate::transport_split::join_chunk`]), and
//! written again, bit-packed exactly as the join writes it, into a buffer
//! whose CRC-32 is then checked against the record's `block_crc`
//! (format-spec §2.3 step 4: every rule of §4 to §13 applies to the
//! rebuilt bytes, CRCs included). The block is accepted only when the
//! rebuilt payload has the record's `payload_bytes`, the join would end
//! its components where the decoder ends them, the CRC matches and the
//! decode loop itself accepts; its triangles are then the triangles the
//! join and the fast (or checked) decoder give, since the loop reads the
//! same values in the same order as it would read them from the rebuilt
//! payload. Anything else returns `false` with the stream positions
//! untouched, and the caller joins the record and decodes it the ordinary
//! way, which reports the typed error. The property tests hold it to the
//! join and the ordinary decoder on valid and damaged streams
//! (`transport_split::tests`).

use crate::block::{BlockContext, BlockStats, DecodeScratch, DecodedBlock, RecordHeader};
use crate::block::{BLOCK_HEADER_BYTES, TAG_BLOCK};
use crate::fast_decode::{mask, Fallback};
use crate::fast_decode_compact2::{
    decode_body, Decoded, Fields, Scratch, RESID_ABSOLUTE, RESID_ESCAPED, RESID_FRAME,
};
use crate::fast_decode_paper::Kernel;
use crate::header::Header;
use crate::lattice::LatticeTriangle;
use crate::normal_cone::NormalCone;
use crate::profile_compact2::{KIND_V3, RANK_OF};
use crate::transport_split::{
    class, fits, unzz, ABSOLUTE, ESCAPE, FLAG_SPLIT, HEIGHTS, OPS, PAIRS, PAIR_CODES, PAIR_RADIX,
    RECORDS, SPLITS, STREAMS, WIDE,
};

/// The op code bits and length (`bits | length << 8`) of op `k` after op
/// `prev` (rows and columns 0..=5): the version-3 code writes the rank of
/// `k` after `prev` (`RANK_OF`), version 2 the op itself; a code `c` is
/// `c` one bits then a zero bit (no zero bit for `c = 5`), as
/// `profile_compact2::put_code` writes it.
const fn code_table(v3: bool) -> [[u16; 8]; 8] {
    let mut t = [[0u16; 8]; 8];
    let mut prev = 0;
    while prev < 6 {
        let mut k = 0;
        while k < 6 {
            let c = if v3 {
                RANK_OF[prev][k] as u16
            } else {
                k as u16
            };
            t[prev][k] = if c < 5 {
                ((1 << c) - 1) | (c + 1) << 8
            } else {
                31 | 5 << 8
            };
            k += 1;
        }
        prev += 1;
    }
    t
}

const CODES_V3: [[u16; 8]; 8] = code_table(true);
const CODES_V2: [[u16; 8]; 8] = code_table(false);

/// [`Fields`] of a traversal payload held in the split streams: reads each
/// field from its stream and writes it again, bit-packed as the join
/// writes it, into `buf`.
pub(crate) struct SplitFields<'a, 'b> {
    /// What is left of the ops stream (its own field, so that the loop
    /// keeps it in registers).
    ops: &'a [u8],
    /// What is left of every other stream.
    s: [&'a [u8]; STREAMS],
    /// The pair context (the previous vertex's tangent class).
    ctx: usize,
    buf: &'b mut [u8],
    /// Whole bytes written to `buf`.
    pos: usize,
    /// Bits not yet counted in `pos` (fewer than 8 between calls); the
    /// bytes from `pos` on hold them, then zeros.
    acc: u64,
    nb: u32,
    /// A C op's code (bits, length), written with its residual (one
    /// store instead of two).
    pend: u64,
    pend_len: u32,
    /// The payload's bits (`8 payload_bytes`).
    end_bits: u64,
    codes: &'static [[u16; 8]; 8],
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

impl<'a, 'b> SplitFields<'a, 'b> {
    /// Appends the low `w <= 56` bits of `v` (the bits above are zero).
    #[inline(always)]
    fn put(&mut self, v: u64, w: u32) {
        self.acc |= v << self.nb;
        self.nb += w;
        // One 8-byte store of everything not yet whole bytes, then the
        // position advances by the whole bytes (fewer than 64 bits held,
        // so at most 7). A store past the buffer is left out: the payload
        // is then longer than `payload_bytes` and refused at the end.
        if let Some(d) = self.buf.get_mut(self.pos..self.pos + 8) {
            d.copy_from_slice(&self.acc.to_le_bytes());
        }
        let k = self.nb >> 3;
        self.pos += k as usize;
        self.acc >>= 8 * k;
        self.nb &= 7;
    }

    /// [`SplitFields::put`] of the pending C op code, then `v`
    /// (`pend_len + w <= 56`).
    #[inline(always)]
    fn put_after_code(&mut self, v: u64, w: u32) {
        self.put(self.pend | v << self.pend_len, self.pend_len + w);
    }

    /// Bits written so far.
    #[inline(always)]
    fn bit_len(&self) -> u64 {
        self.pos as u64 * 8 + self.nb as u64
    }

    #[inline(always)]
    fn byte(&mut self, k: usize) -> Result<u8, Fallback> {
        let (&b, rest) = self.s[k].split_first().ok_or(Fallback)?;
        self.s[k] = rest;
        Ok(b)
    }

    #[inline(always)]
    fn u16(&mut self, k: usize) -> Result<u64, Fallback> {
        let s = self.s[k];
        if s.len() < 2 {
            return Err(Fallback);
        }
        self.s[k] = &s[2..];
        Ok(u16::from_le_bytes([s[0], s[1]]) as u64)
    }

    /// A value (one byte below 255, else 255 and a `u16`).
    #[inline(always)]
    fn value(&mut self, k: usize) -> Result<u64, Fallback> {
        match self.byte(k)? {
            ESCAPE => self.u16(k),
            z => Ok(z as u64),
        }
    }

    /// A `w_base`-bit offset from the absolute stream, written.
    #[inline(always)]
    fn offset(&mut self) -> Result<u64, Fallback> {
        let v = self.u16(ABSOLUTE)?;
        if v >> self.wb != 0 {
            return Err(Fallback);
        }
        Ok(v)
    }
}

impl Fields for SplitFields<'_, '_> {
    #[inline(always)]
    fn start(&mut self) -> Result<(), Fallback> {
        if self.v3 {
            let b = self.byte(RECORDS)? as u32;
            let (st, sh) = (b & 15, b >> 4);
            if !(1..=self.wt).contains(&st) || !(1..=self.wh).contains(&sh) {
                return Err(Fallback);
            }
            (self.st, self.sh) = (st, sh);
            self.put(b as u64, 8);
        }
        Ok(())
    }

    #[inline(always)]
    fn over(&self) -> bool {
        self.bit_len() > self.end_bits
    }

    #[inline(always)]
    fn op(&mut self, prev: u8) -> Result<u8, Fallback> {
        let (&k, rest) = self.ops.split_first().ok_or(Fallback)?;
        self.ops = rest;
        if k > 5 {
            return Err(Fallback);
        }
        let c = self.codes[(prev & 7) as usize][k as usize];
        let (bits, len) = ((c & 255) as u64, (c >> 8) as u32);
        if k == 0 {
            // Written by `residual`, which comes next.
            (self.pend, self.pend_len) = (bits, len);
        } else {
            self.put(bits, len);
        }
        Ok(k)
    }

    #[inline(always)]
    fn absolute(&mut self) -> Result<V3, Fallback> {
        let (x, y, z) = (self.offset()?, self.offset()?, self.offset()?);
        let wb = self.wb;
        self.put(x | y << wb | z << (2 * wb), 3 * wb);
        let lo = self.lo;
        Ok([
            lo[0] as i64 + x as i64,
            lo[1] as i64 + y as i64,
            lo[2] as i64 + z as i64,
        ])
    }

    #[inline(always)]
    fn residual(&mut self) -> Result<(V3, u8), Fallback> {
        // The residual (`transport_split::Cursors::residual`).
        let c = self.ctx;
        let p = self.byte(PAIRS + c)?;
        let mut d = if (p as u64) < PAIR_RADIX * PAIR_RADIX {
            let (x, y, class) = PAIR_CODES[p as usize];
            self.ctx = class as usize;
            [x as i64, y as i64, 0]
        } else if p == ESCAPE {
            let (a, b) = (self.value(WIDE + c)?, self.value(WIDE + c)?);
            let d = [unzz(a), unzz(b), 0];
            self.ctx = class(d);
            d
        } else {
            return Err(Fallback);
        };
        d[2] = unzz(self.value(HEIGHTS + self.ctx)?);
        // Written as the join writes it (`transport_split::join_payload`).
        let (st, sh, wt, wh) = (self.st, self.sh, self.wt, self.wh);
        if self.v3 && fits(d, st, sh) {
            // Flag 0, the two tangents and the height.
            let f = ((d[0] as u64 & mask(st)) << 1)
                | ((d[1] as u64 & mask(st)) << (1 + st))
                | ((d[2] as u64 & mask(sh)) << (1 + 2 * st));
            self.put_after_code(f, 1 + 2 * st + sh);
            return Ok((d, RESID_FRAME));
        }
        let flag = self.v3 as u32;
        if fits(d, wt, wh) {
            let f = flag as u64
                | ((d[0] as u64 & mask(wt)) << flag)
                | ((d[1] as u64 & mask(wt)) << (flag + wt))
                | ((d[2] as u64 & mask(wh)) << (flag + 2 * wt));
            self.put_after_code(f, flag + 2 * wt + wh);
            return Ok((d, RESID_FRAME));
        }
        // The escape: the sentinel, zero tangent and height.
        let sentinel = self.sentinel;
        let esc = flag as u64 | ((sentinel as u64 & mask(wt)) << flag);
        if d == [sentinel, 0, 0] && self.we == 0 {
            self.put_after_code(esc, flag + 2 * wt + wh);
            return Ok((self.absolute()?, RESID_ABSOLUTE));
        }
        let we = self.we;
        if we == 0 {
            return Err(Fallback);
        }
        let lim = 1i64 << (we - 1);
        if d.iter().any(|&v| v < -lim || v >= lim) {
            return Err(Fallback);
        }
        self.put_after_code(esc, flag + 2 * wt + wh);
        let e = (d[0] as u64 & mask(we))
            | ((d[1] as u64 & mask(we)) << we)
            | ((d[2] as u64 & mask(we)) << (2 * we));
        self.put(e, 3 * we);
        Ok((d, RESID_ESCAPED))
    }

    #[inline(always)]
    fn split(&mut self) -> Result<(bool, u32), Fallback> {
        let dir = self.byte(SPLITS)?;
        let steps = self.u16(SPLITS)?;
        if dir > 1 || steps >> self.ws != 0 {
            return Err(Fallback);
        }
        self.put(dir as u64 | steps << 1, 1 + self.ws);
        Ok((dir == 1, steps as u32 + 2))
    }

    #[inline(always)]
    fn component_end(&mut self, done: bool) -> Result<(), Fallback> {
        // The join ends the payload after the first component that
        // brings it to its last byte.
        if (self.bit_len().div_ceil(8) * 8 >= self.end_bits) != done {
            return Err(Fallback);
        }
        Ok(())
    }

    #[inline(always)]
    fn finish(&mut self) -> Result<u64, Fallback> {
        let bits = self.bit_len();
        if bits.div_ceil(8) != self.end_bits / 8 {
            return Err(Fallback);
        }
        Ok(bits)
    }
}

type V3 = [i64; 3];

/// [`decode_body`] of split fields for the x86-64 baseline.
#[inline(never)]
fn decode_portable<'a, 'b>(
    ctx: &BlockContext,
    kind: u8,
    src: SplitFields<'a, 'b>,
    out: &mut Vec<LatticeTriangle>,
    sc: &mut Scratch,
) -> Result<(Decoded, SplitFields<'a, 'b>), Fallback> {
    decode_body(ctx, kind, src, out, sc)
}

/// [`decode_body`] of split fields compiled for AVX2 and BMI2.
///
/// # Safety
/// The CPU must support AVX2, BMI1 and BMI2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,bmi1,bmi2")]
unsafe fn decode_avx2<'a, 'b>(
    ctx: &BlockContext,
    kind: u8,
    src: SplitFields<'a, 'b>,
    out: &mut Vec<LatticeTriangle>,
    sc: &mut Scratch,
) -> Result<(Decoded, SplitFields<'a, 'b>), Fallback> {
    decode_body(ctx, kind, src, out, sc)
}

/// Decodes the block record at `at[RECORDS]` of a chunk's `streams` (the
/// pair context `*ctx`) straight from the streams into `out`, with kernel
/// `k`, when it is a split traversal record that decodes (see the module
/// documentation): then advances `at` and `*ctx` past it and returns
/// `true`. Otherwise returns `false` with `at` and `*ctx` untouched (and
/// `out` unspecified); the caller joins the record and decodes it the
/// ordinary way. `index` and `offset`: the block's index and raw offset.
#[allow(clippy::too_many_arguments)]
pub(crate) fn decode_record(
    k: Kernel,
    h: &Header,
    streams: &[Vec<u8>],
    at: &mut [usize; STREAMS],
    ctx: &mut usize,
    index: u32,
    offset: u64,
    scratch: &mut DecodeScratch,
    out: &mut DecodedBlock,
) -> bool {
    let Some(rec) = streams[RECORDS].get(at[RECORDS]..at[RECORDS] + BLOCK_HEADER_BYTES + 1) else {
        return false;
    };
    let rh_bytes: &[u8; BLOCK_HEADER_BYTES] = rec[..BLOCK_HEADER_BYTES].try_into().expect("48");
    if rh_bytes[0] != TAG_BLOCK || !crate::block::is_traversal(rh_bytes[1]) || rec[48] != FLAG_SPLIT
    {
        return false;
    }
    let Ok(rh) = RecordHeader::parse(h, rh_bytes, index, offset) else {
        return false;
    };
    let n = rh.payload_bytes as usize;
    let w = rh.widths;
    let bctx = BlockContext {
        triangle_count: rh.triangle_count,
        bbox: rh.bbox,
        widths: w,
    };
    let kind = rh.kind;
    let v3 = kind & KIND_V3 != 0;
    let mut s: [&[u8]; STREAMS] = [&[]; STREAMS];
    for ((d, v), &i) in s.iter_mut().zip(streams).zip(at.iter()) {
        *d = v.get(i..).unwrap_or(&[]);
    }
    s[RECORDS] = &s[RECORDS][BLOCK_HEADER_BYTES + 1..];
    let ops = std::mem::take(&mut s[OPS]);
    // The rebuilt payload, with room for the stores past its end.
    let buf = &mut scratch.payload;
    buf.clear();
    buf.resize(n + 64, 0);
    let src = SplitFields {
        ops,
        s,
        ctx: *ctx,
        buf,
        pos: 0,
        acc: 0,
        nb: 0,
        pend: 0,
        pend_len: 0,
        end_bits: n as u64 * 8,
        codes: if v3 { &CODES_V3 } else { &CODES_V2 },
        lo: rh.bbox[0],
        v3,
        sentinel: -(1i64 << (w.resid.clamp(1, 63) - 1)),
        wb: w.base,
        we: ((kind >> 2) & 31) as u32,
        ws: w.strip,
        wt: w.resid,
        wh: w.index,
        st: w.resid,
        sh: w.index,
    };
    let sc = &mut scratch.fast_traversal;
    let r = match k {
        Kernel::Portable => decode_portable(&bctx, kind, src, &mut out.triangles, sc),
        #[cfg(target_arch = "x86_64")]
        Kernel::Avx2 => {
            assert!(crate::fast_decode_paper_avx2::available());
            // SAFETY: the CPU has AVX2, BMI1 and BMI2 (checked above).
            unsafe { decode_avx2(&bctx, kind, src, &mut out.triangles, sc) }
        }
    };
    let Ok(((bits, counts), src)) = r else {
        out.triangles.clear();
        return false;
    };
    let mut new_at = [0; STREAMS];
    for (k, a) in new_at.iter_mut().enumerate() {
        let left = if k == OPS { src.ops } else { src.s[k] };
        *a = streams[k].len() - left.len();
    }
    let new_ctx = src.ctx;
    let payload = &scratch.payload[..n];
    if crate::block::check_record_crc(&rh, rh_bytes, payload, index, offset).is_err() {
        out.triangles.clear();
        return false;
    }
    *at = new_at;
    *ctx = new_ctx;
    out.index = index;
    out.bbox_lsb = rh.bbox;
    out.normal_cone = NormalCone::from_stored(rh.axis_q, rh.cos_q);
    out.stats = BlockStats {
        record_bytes: (BLOCK_HEADER_BYTES + n) as u32,
        payload_bytes: n as u32,
        payload_bits: bits,
        strips: counts[0],
        new_vertices: counts[1],
        escapes: counts[2],
        widths: w,
        kind,
    };
    true
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fast_decode_paper::tests::kernels;
    use crate::header::{Profile, Transport, HEADER_BYTES};
    use crate::pack::{pack_mesh, PackOptions};
    use crate::transport_split::{compress_chunks, decompress, join_record, split, Chunk, Cursors};
    use proptest::prelude::*;
    use uts_mesh::procedural;

    /// A compact2 file in transport 2 of a jittered procedural surface
    /// (grid: borders; icosphere; torus: splits) at `lmax_m`, in blocks of
    /// `block` triangles: its header and its raw block stream.
    fn packed(
        shape: u8,
        size: u32,
        jitter: &[(f32, f32, f32)],
        lmax_m: f64,
        block: u32,
    ) -> (Header, Vec<u8>) {
        let mut m = match shape % 3 {
            0 => procedural::grid(size + 2, size / 2 + 2, 0.1),
            1 => procedural::icosphere(size.min(5)),
            _ => procedural::torus(1.0, 0.4, size + 3, size / 2 + 3),
        };
        if !jitter.is_empty() {
            for (i, p) in m.positions.iter_mut().enumerate() {
                let j = jitter[i % jitter.len()];
                *p += glam::Vec3::new(j.0, j.1, j.2) * 0.03;
            }
        }
        let opts = PackOptions::new(lmax_m)
            .with_profile(Profile::Compact2)
            .with_block_triangles(block)
            .with_zstd(1);
        let (file, _, _) = pack_mesh(&m, &opts, Vec::new()).unwrap();
        let h = Header::from_bytes(file[..HEADER_BYTES].try_into().unwrap()).unwrap();
        assert_eq!(h.transport, Transport::ZstdSplit);
        let raw = decompress(&file[HEADER_BYTES..]).unwrap();
        (h, raw)
    }

    /// Record by record through the chunks: the direct decoder (every
    /// kernel) accepts a record only when the join and the ordinary decoder
    /// accept it, with the same block, stream positions and pair context;
    /// on `valid` streams it accepts every split traversal record. With
    /// `fix_crc`, each record's `block_crc` is first made to match its
    /// joined payload, so that damage reaches the decoders.
    fn records_agree(
        h: &Header,
        chunks: &[Chunk],
        fix_crc: bool,
        valid: bool,
    ) -> Result<u32, TestCaseError> {
        let (mut ctx, mut index, mut offset) = (0usize, 0u32, HEADER_BYTES as u64);
        let mut direct_blocks = 0;
        let mut sc = DecodeScratch::default();
        let mut sc_ref = DecodeScratch::default();
        for chunk in chunks {
            let mut streams = chunk.streams.clone();
            let mut at = [0usize; STREAMS];
            for _ in 0..chunk.count {
                let r = at[RECORDS];
                if fix_crc {
                    let mut c = Cursors::new(&streams, at, ctx);
                    let mut raw = Vec::new();
                    if join_record(&mut c, offset, &mut raw).is_ok() {
                        let mut crc = crate::checksum::Crc32::new();
                        crc.update(&raw[..44]);
                        crc.update(&raw[BLOCK_HEADER_BYTES..]);
                        streams[RECORDS][r + 44..r + 48]
                            .copy_from_slice(&crc.finish().to_le_bytes());
                    }
                }
                let rec = &streams[RECORDS];
                let is_split = rec
                    .get(r + 1)
                    .is_some_and(|&k| crate::block::is_traversal(k))
                    && rec.get(r + BLOCK_HEADER_BYTES) == Some(&FLAG_SPLIT);
                let mut c = Cursors::new(&streams, at, ctx);
                let mut raw = Vec::new();
                let joined = join_record(&mut c, offset, &mut raw);
                let mut want = DecodedBlock::empty();
                let reference = joined.is_ok()
                    && crate::decoder::read_block_after_tag_into(
                        &mut &raw[1..],
                        h,
                        index,
                        offset,
                        &mut sc_ref,
                        &mut want,
                    )
                    .is_ok();
                for k in kernels() {
                    let (mut a2, mut c2) = (at, ctx);
                    let mut got = DecodedBlock::empty();
                    got.triangles = vec![[[7; 3]; 3]; 5];
                    let ok = decode_record(
                        k, h, &streams, &mut a2, &mut c2, index, offset, &mut sc, &mut got,
                    );
                    if ok {
                        prop_assert!(
                            reference,
                            "direct accepts what the join and decoder refuse (kernel {:?})",
                            k
                        );
                        prop_assert_eq!(&got, &want, "kernel {:?}", k);
                        prop_assert_eq!(a2, c.at);
                        prop_assert_eq!(c2, c.ctx);
                    } else {
                        prop_assert_eq!((a2, c2), (at, ctx), "untouched on refusal");
                        prop_assert!(
                            !(valid && is_split),
                            "a valid split record decodes directly (kernel {:?})",
                            k
                        );
                    }
                    direct_blocks += ok as u32;
                }
                if !reference {
                    return Ok(direct_blocks);
                }
                (at, ctx) = (c.at, c.ctx);
                offset += raw.len() as u64;
                index += 1;
            }
        }
        Ok(direct_blocks)
    }

    /// The raw-transport file of a header and a raw block stream.
    fn rawfile(h: &Header, raw: &[u8]) -> Vec<u8> {
        let mut hr = h.clone();
        hr.transport = Transport::Raw;
        let mut f = hr.to_bytes().to_vec();
        f.extend_from_slice(raw);
        f
    }

    /// The blocks (and the end: `Ok` or the error's text) of a file
    /// through [`crate::BlockReader`].
    fn read_blocks(file: &[u8]) -> (Vec<DecodedBlock>, Result<(), String>) {
        let mut r = match crate::BlockReader::open(file) {
            Ok(r) => r,
            Err(e) => return (Vec::new(), Err(e.to_string())),
        };
        let mut blocks = Vec::new();
        loop {
            let mut b = DecodedBlock::empty();
            match r.next_into(&mut b) {
                Ok(true) => blocks.push(b),
                Ok(false) => return (blocks, Ok(())),
                Err(e) => return (blocks, Err(e.to_string())),
            }
        }
    }

    #[test]
    fn direct_decoder_takes_every_split_record_of_packed_meshes() {
        for (shape, size, lmax, block) in [
            (0u8, 60u32, 0.01, 700u32),
            (1, 4, 0.02, 1000),
            (2, 40, 0.01, 300),
            (1, 5, 0.002, 8000),
        ] {
            let (h, raw) = packed(
                shape,
                size,
                &[(0.3, -0.2, 0.5), (-0.7, 0.1, 0.0)],
                lmax,
                block,
            );
            let chunks = split(&raw, 3000);
            let n = records_agree(&h, &chunks, false, true).unwrap();
            assert!(n > 0, "shape {shape}: no block decoded directly");
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(400))]

        /// The direct decoder against the join and the ordinary decoder on
        /// packed meshes (borders, splits, escapes at fine lattice steps,
        /// every predictor), in chunks of any size, with bytes of any
        /// stream changed (with the record CRCs made to match, or not), a
        /// byte dropped; and whole files of such streams through
        /// `BlockReader`: the same blocks and the same end as the raw
        /// stream the join gives, and an error wherever the join fails.
        #[test]
        fn direct_decoder_agrees_with_join_and_decoder(
            shape in any::<u8>(),
            size in 2u32..24,
            jitter in proptest::collection::vec((-1f32..1.0, -1f32..1.0, -1f32..1.0), 0..30),
            lmax_log in 0u32..6,
            block in 16u32..2000,
            target in 50usize..6000,
            flips in proptest::collection::vec((0usize..STREAMS, any::<usize>(), 1u8..=255), 0..3),
            drop in proptest::option::weighted(0.1, (0usize..STREAMS, any::<usize>())),
            fix_crc in any::<bool>(),
        ) {
            let lmax = 0.05 / (1u64 << lmax_log) as f64;
            let (h, raw) = packed(shape, size, &jitter, lmax, block);
            let mut chunks = split(&raw, target);
            let valid = flips.is_empty() && drop.is_none();
            let nc = chunks.len();
            for &(k, at, x) in &flips {
                let s = &mut chunks[at % nc].streams[k];
                if !s.is_empty() {
                    let i = (at / nc) % s.len();
                    s[i] ^= x;
                }
            }
            if let Some((k, at)) = drop {
                let s = &mut chunks[at % nc].streams[k];
                if !s.is_empty() {
                    let i = at % s.len();
                    s.remove(i);
                }
            }
            records_agree(&h, &chunks, fix_crc, valid)?;
            // The whole file.
            let mut file = h.to_bytes().to_vec();
            file.extend_from_slice(&compress_chunks(&chunks, 1).unwrap());
            let (got, end) = read_blocks(&file);
            match decompress(&file[HEADER_BYTES..]) {
                Ok(joined) => {
                    // The same bytes in the raw transport.
                    let (want, want_end) = read_blocks(&rawfile(&h, &joined));
                    prop_assert_eq!(&got, &want);
                    prop_assert_eq!(end.is_ok(), want_end.is_ok(), "{:?} {:?}", end, want_end);
                    if valid {
                        prop_assert!(end.is_ok());
                    }
                }
                Err(_) => prop_assert!(end.is_err(), "the join fails, the reader must too"),
            }
        }
    }
}
