//! The file header (format-spec §3): 128 bytes, little-endian, at byte 0.
//!
//! It fixes everything a block decoder needs before the first block: the
//! profile, the transport, the mesh-wide lattice (origin, LSB weight `dl`
//! of formula (17), coordinate width `n_vertex` of (16)), the edge bound
//! `Lmax` of (1) with the positioning coefficient `M`, and the view profile
//! (alpha, Dmin, screen, frame period) the file was made for, so that the
//! bit budget of (16)-(18) and (20) can be verified later.

use serde::Serialize;

use crate::checksum::crc32;
use crate::error::FormatError;
use crate::lattice::Lattice;

/// Format constant: the four magic bytes at byte 0.
pub const MAGIC: [u8; 4] = *b"UTSF";
/// Format constant: the newest version this crate writes and reads.
/// Version 2 adds profile 2 (`compact2`); a file carries the lowest
/// version that has its profile, so paper and compact files are version 1
/// and unchanged. Version 3 (profile 2) adds the version-3 traversal code
/// (block kind bit 7: context op codes, two residual width classes) and
/// transport 2 (split zstd); this crate writes compact2 files as version
/// 3 and reads versions 2 and 3.
pub const VERSION: u16 = 3;
/// Format constant: size of the file header in bytes.
pub const HEADER_BYTES: usize = 128;
/// Format constant: widest lattice coordinate, bits (`n_vertex <= 31`).
pub const MAX_N_VERTEX: u32 = 31;

/// Which record layout the blocks use.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Profile {
    /// The article's layout made correct: absolute `n_vertex`-bit base
    /// triangles, one fixed-width record per following triangle (strip
    /// control bit + a signed offset from a shared vertex).
    Paper,
    /// The project's own: vertex reuse inside a block, parallelogram
    /// prediction, per-block widths (format version 1).
    Compact,
    /// Version 2: every vertex of a block sent once through an
    /// Edgebreaker-style traversal (about two bits of connectivity per
    /// triangle), parallelogram prediction, per-block widths; blocks the
    /// traversal cannot cover fall back to the compact strip payload.
    Compact2,
}

impl Profile {
    /// The header code of the profile.
    pub fn code(self) -> u8 {
        match self {
            Profile::Paper => 0,
            Profile::Compact => 1,
            Profile::Compact2 => 2,
        }
    }

    /// The format version a file of this profile carries (the lowest that
    /// has the profile).
    pub fn version(self) -> u16 {
        match self {
            Profile::Paper | Profile::Compact => 1,
            Profile::Compact2 => 2,
        }
    }

    /// Lower-case name, as on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Profile::Paper => "paper",
            Profile::Compact => "compact",
            Profile::Compact2 => "compact2",
        }
    }
}

/// How the bytes after the header are carried.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Transport {
    /// The block stream as is: random access through the index.
    Raw,
    /// The block stream as one zstd frame (sequential decoding only).
    Zstd,
    /// Version 3, profile 2 only: the block stream with every traversal
    /// payload's fields moved into byte-aligned streams of one field kind
    /// each, compressed by zstd per stream in chunks of whole block records
    /// (sequential decoding only; the decoder holds one chunk, memory
    /// bounded whatever the file's size). See [`crate::transport_split`].
    #[serde(rename = "zstd-split")]
    ZstdSplit,
}

impl Transport {
    /// The header code of the transport.
    pub fn code(self) -> u8 {
        match self {
            Transport::Raw => 0,
            Transport::Zstd => 1,
            Transport::ZstdSplit => 2,
        }
    }

    /// Lower-case name (as `uts info` prints it).
    pub fn name(self) -> &'static str {
        match self {
            Transport::Raw => "raw",
            Transport::Zstd => "zstd",
            Transport::ZstdSplit => "zstd-split",
        }
    }
}

/// The format version this crate writes for a profile (1 for paper and
/// compact, 3 for compact2).
pub fn version_of(profile: Profile, _transport: Transport) -> u16 {
    match profile {
        Profile::Compact2 => VERSION,
        p => p.version(),
    }
}

/// The view profile a file was made for (formula (1) inputs and the
/// screen), or absent when the file was packed from an explicit `Lmax`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct ViewRecord {
    /// Allowed angular error alpha, radians.
    pub alpha_rad: f64,
    /// Smallest viewing distance Dmin, metres.
    pub dmin_m: f64,
    /// Screen width, pixels.
    pub screen_width_px: u32,
    /// Screen height, pixels.
    pub screen_height_px: u32,
    /// Frame period T_frame of (20), seconds.
    pub frame_period_s: f64,
}

/// The decoded file header.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Header {
    /// Format version (header bytes 4..6): 1 for paper and compact; 2 or 3
    /// for compact2 (3: block kinds may use the version-3 traversal code,
    /// and transport 2 is allowed). Not serialized.
    #[serde(skip)]
    pub version: u16,
    /// Record layout of the blocks.
    pub profile: Profile,
    /// Transport of the block stream.
    pub transport: Transport,
    /// The mesh-wide lattice.
    pub lattice: Lattice,
    /// Bits per lattice coordinate (16): every coordinate is in
    /// `0 .. 2^n_vertex`.
    pub n_vertex: u32,
    /// Paper profile: width of one signed offset component, bits
    /// (`bit_length(M) + 1`); 0 for compact.
    pub paper_offset_bits: u32,
    /// Most triangles a block may hold (bounds decoder memory).
    pub max_block_triangles: u32,
    /// The edge bound Lmax of (1) the file was made for, metres.
    pub lmax_m: f64,
    /// Positioning coefficient M of (17): `dl = Lmax / M`.
    pub m: f64,
    /// Object size l_TS used for (16), metres.
    pub l_ts_m: f64,
    /// The view profile, when the file was made for one.
    pub view: Option<ViewRecord>,
}

fn f64_at(b: &[u8], o: usize) -> f64 {
    f64::from_le_bytes(b[o..o + 8].try_into().expect("8 bytes"))
}
fn u32_at(b: &[u8], o: usize) -> u32 {
    u32::from_le_bytes(b[o..o + 4].try_into().expect("4 bytes"))
}

fn bad(field: &'static str, offset: usize, value: impl ToString, expected: &str) -> FormatError {
    FormatError::BadField {
        structure: "header",
        block: None,
        offset: offset as u64,
        field,
        value: value.to_string(),
        expected: expected.to_string(),
    }
}

impl Header {
    /// The 128 header bytes.
    pub fn to_bytes(&self) -> [u8; HEADER_BYTES] {
        let mut b = [0u8; HEADER_BYTES];
        b[0..4].copy_from_slice(&MAGIC);
        b[4..6].copy_from_slice(&self.version.to_le_bytes());
        b[6] = self.profile.code();
        b[7] = self.transport.code();
        b[8] = self.n_vertex as u8;
        b[9] = self.paper_offset_bits as u8;
        b[10..14].copy_from_slice(&self.max_block_triangles.to_le_bytes());
        b[14] = u8::from(self.view.is_some());
        for k in 0..3 {
            b[16 + 8 * k..24 + 8 * k].copy_from_slice(&self.lattice.origin_m[k].to_le_bytes());
        }
        b[40..48].copy_from_slice(&self.lattice.dl_m.to_le_bytes());
        b[48..56].copy_from_slice(&self.lmax_m.to_le_bytes());
        b[56..64].copy_from_slice(&self.m.to_le_bytes());
        b[64..72].copy_from_slice(&self.l_ts_m.to_le_bytes());
        if let Some(v) = &self.view {
            b[72..80].copy_from_slice(&v.alpha_rad.to_le_bytes());
            b[80..88].copy_from_slice(&v.dmin_m.to_le_bytes());
            b[88..92].copy_from_slice(&v.screen_width_px.to_le_bytes());
            b[92..96].copy_from_slice(&v.screen_height_px.to_le_bytes());
            b[96..104].copy_from_slice(&v.frame_period_s.to_le_bytes());
        }
        let c = crc32(&b[..124]);
        b[124..128].copy_from_slice(&c.to_le_bytes());
        b
    }

    /// Parses and validates the 128 header bytes (every "must" of
    /// format-spec §3).
    pub fn from_bytes(b: &[u8; HEADER_BYTES]) -> Result<Header, FormatError> {
        let magic: [u8; 4] = b[0..4].try_into().expect("4 bytes");
        if magic != MAGIC {
            return Err(FormatError::BadMagic { found: magic });
        }
        let version = u16::from_le_bytes([b[4], b[5]]);
        if version == 0 || version > VERSION {
            return Err(FormatError::UnsupportedVersion {
                found: version,
                supported: VERSION,
            });
        }
        let stored = u32_at(b, 124);
        let computed = crc32(&b[..124]);
        if stored != computed {
            return Err(FormatError::Checksum {
                what: "header",
                block: None,
                offset: 0,
                stored,
                computed,
            });
        }
        let profile = match b[6] {
            0 => Profile::Paper,
            1 => Profile::Compact,
            2 => Profile::Compact2,
            p => {
                return Err(bad(
                    "profile",
                    6,
                    p,
                    "0 (paper), 1 (compact) or 2 (compact2)",
                ))
            }
        };
        let transport = match b[7] {
            0 => Transport::Raw,
            1 => Transport::Zstd,
            2 if profile == Profile::Compact2 => Transport::ZstdSplit,
            t => {
                return Err(bad(
                    "transport",
                    7,
                    t,
                    "0 (raw), 1 (zstd), or 2 (split zstd) for profile 2",
                ))
            }
        };
        let version_ok = match (profile, transport) {
            (Profile::Compact2, Transport::ZstdSplit) => version == 3,
            (Profile::Compact2, _) => version == 2 || version == 3,
            (p, _) => version == p.version(),
        };
        if !version_ok {
            return Err(bad(
                "version",
                4,
                version,
                "1 for profiles 0 and 1; 2 or 3 for profile 2 (3 with transport 2)",
            ));
        }
        let n_vertex = b[8] as u32;
        if !(1..=MAX_N_VERTEX).contains(&n_vertex) {
            return Err(bad("n_vertex", 8, n_vertex, "1..=31"));
        }
        let paper_offset_bits = b[9] as u32;
        match profile {
            Profile::Paper if !(2..=16).contains(&paper_offset_bits) => {
                return Err(bad(
                    "paper_offset_bits",
                    9,
                    paper_offset_bits,
                    "2..=16 for the paper profile",
                ))
            }
            Profile::Compact | Profile::Compact2 if paper_offset_bits != 0 => {
                return Err(bad(
                    "paper_offset_bits",
                    9,
                    paper_offset_bits,
                    "0 for the compact profiles",
                ))
            }
            _ => {}
        }
        let max_block_triangles = u32_at(b, 10);
        if !(1..=crate::block::MAX_BLOCK_TRIANGLES).contains(&max_block_triangles) {
            return Err(bad(
                "max_block_triangles",
                10,
                max_block_triangles,
                "1..=65535",
            ));
        }
        let has_view = match b[14] {
            0 => false,
            1 => true,
            f => return Err(bad("has_view", 14, f, "0 or 1")),
        };
        for (i, &x) in b[15..16].iter().chain(&b[104..124]).enumerate() {
            if x != 0 {
                let off = if i == 0 { 15 } else { 103 + i };
                return Err(bad("reserved", off, x, "0"));
            }
        }
        let origin_m = [f64_at(b, 16), f64_at(b, 24), f64_at(b, 32)];
        for (k, o) in origin_m.iter().enumerate() {
            if !o.is_finite() {
                return Err(bad("origin_m", 16 + 8 * k, o, "a finite number"));
            }
        }
        let positive = |field, off| {
            let v = f64_at(b, off);
            if v.is_finite() && v > 0.0 {
                Ok(v)
            } else {
                // Scientific where plain would print hundreds of digits
                // (a negative 1e300).
                let shown = if v.is_finite() && v != 0.0 && !(1e-4..1e9).contains(&v.abs()) {
                    format!("{v:e}")
                } else {
                    v.to_string()
                };
                Err(bad(field, off, shown, "a finite number > 0"))
            }
        };
        let dl_m = positive("dl_m", 40)?;
        let lmax_m = positive("lmax_m", 48)?;
        let m = positive("m", 56)?;
        let l_ts_m = positive("l_ts_m", 64)?;
        let view = if has_view {
            let screen_width_px = u32_at(b, 88);
            let screen_height_px = u32_at(b, 92);
            if screen_width_px == 0 || screen_height_px == 0 {
                return Err(bad(
                    "screen",
                    88,
                    format!("{screen_width_px}x{screen_height_px}"),
                    "both > 0",
                ));
            }
            Some(ViewRecord {
                alpha_rad: positive("alpha_rad", 72)?,
                dmin_m: positive("dmin_m", 80)?,
                screen_width_px,
                screen_height_px,
                frame_period_s: positive("frame_period_s", 96)?,
            })
        } else {
            if b[72..104].iter().any(|&x| x != 0) {
                return Err(bad("view", 72, "non-zero", "all zero when has_view is 0"));
            }
            None
        };
        Ok(Header {
            version,
            profile,
            transport,
            lattice: Lattice { origin_m, dl_m },
            n_vertex,
            paper_offset_bits,
            max_block_triangles,
            lmax_m,
            m,
            l_ts_m,
            view,
        })
    }

    /// Largest valid lattice coordinate, `2^n_vertex - 1`.
    pub fn max_coordinate_lsb(&self) -> i64 {
        (1i64 << self.n_vertex) - 1
    }
}

/// A raw-transport header on the 1 mm test lattice for the decoders'
/// tests (Lmax 25 mm, M = 25, no view record).
#[cfg(test)]
pub(crate) fn test_header(
    profile: Profile,
    version: u16,
    n_vertex: u32,
    paper_offset_bits: u32,
    max_block_triangles: u32,
) -> Header {
    Header {
        version,
        profile,
        transport: Transport::Raw,
        lattice: crate::lattice::Lattice {
            origin_m: [0.0; 3],
            dl_m: 1e-3,
        },
        n_vertex,
        paper_offset_bits,
        max_block_triangles,
        lmax_m: 0.025,
        m: 25.0,
        l_ts_m: 1.0,
        view: None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    pub(crate) fn sample() -> Header {
        Header {
            version: 1,
            profile: Profile::Paper,
            transport: Transport::Raw,
            lattice: Lattice {
                origin_m: [-1.0, 0.5, 2.0],
                dl_m: 1e-3,
            },
            n_vertex: 12,
            paper_offset_bits: 6,
            max_block_triangles: 1024,
            lmax_m: 0.025,
            m: 25.0,
            l_ts_m: 3.0,
            view: Some(ViewRecord {
                alpha_rad: 1.0 / 1024.0,
                dmin_m: 2.0,
                screen_width_px: 1024,
                screen_height_px: 768,
                frame_period_s: 0.033,
            }),
        }
    }

    #[test]
    fn roundtrip() {
        let h = sample();
        assert_eq!(Header::from_bytes(&h.to_bytes()).unwrap(), h);
        let mut h2 = h.clone();
        h2.view = None;
        h2.profile = Profile::Compact;
        h2.paper_offset_bits = 0;
        assert_eq!(Header::from_bytes(&h2.to_bytes()).unwrap(), h2);
    }

    #[test]
    fn versions_follow_profile_and_transport() {
        let mut h = sample();
        h.profile = Profile::Compact2;
        h.paper_offset_bits = 0;
        for (version, transport, ok) in [
            (2, Transport::Raw, true),
            (2, Transport::Zstd, true),
            (2, Transport::ZstdSplit, false),
            (3, Transport::Raw, true),
            (3, Transport::ZstdSplit, true),
            (1, Transport::Raw, false),
        ] {
            h.version = version;
            h.transport = transport;
            assert_eq!(
                Header::from_bytes(&h.to_bytes()).is_ok(),
                ok,
                "{version} {transport:?}"
            );
        }
        let mut p = sample();
        p.transport = Transport::ZstdSplit;
        assert!(Header::from_bytes(&p.to_bytes()).is_err());
        p.transport = Transport::Raw;
        p.version = 3;
        assert!(Header::from_bytes(&p.to_bytes()).is_err());
    }

    #[test]
    fn an_out_of_range_float_field_is_shown_briefly() {
        // A dl of -1e300 (CRC recomputed) was shown with all 301 digits.
        let mut h = sample();
        h.lattice.dl_m = -1e300;
        let e = Header::from_bytes(&h.to_bytes()).unwrap_err().to_string();
        assert!(e.contains("`dl_m` is -1e300,") && e.len() < 200, "{e}");
    }

    #[test]
    fn every_bit_flip_is_caught() {
        let b = sample().to_bytes();
        for bit in 0..HEADER_BYTES * 8 {
            let mut c = b;
            c[bit / 8] ^= 1 << (bit % 8);
            assert!(
                Header::from_bytes(&c).is_err(),
                "flip of bit {bit} not caught"
            );
        }
    }
}
