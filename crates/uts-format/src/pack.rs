//! Packing a mesh (formula (2) with the lattice of (16), (17)) and measuring
//! the result: bits per triangle and the maximum decoded error.
//!
//! Steps: validate; weld by position (adjacency needs shared vertices);
//! build the lattice (origin = bounding-box minimum, `dl = Lmax / M`,
//! `n_vertex` = bits of the largest coordinate, at least (16)); snap every
//! vertex once; build generalized strips over the welded mesh; stream them
//! through the [`Encoder`]. [`measure_decoded_error`] then decodes and
//! compares every decoded triangle with the input triangle it came from.

use std::io::Write;

use glam::DVec3;
use serde::Serialize;
use uts_mesh::{weld_by_position, Edges, Mesh};

use crate::bits::bit_length;
use crate::block::MAX_BLOCK_TRIANGLES;
use crate::encoder::{EncodeSummary, Encoder};
use crate::error::FormatError;
use crate::header::{Header, Profile, Transport, ViewRecord, MAX_N_VERTEX};
use crate::lattice::{Lattice, LatticePoint, LatticeTriangle};
use crate::partition::grow_blocks;
use crate::profile_paper::offset_bits_for_m;
use crate::strip::{build_strips, LatticeStrip};

/// Default positioning coefficient M of (17) (the article's value).
pub const DEFAULT_M: f64 = 25.0;
/// Default triangles per block.
pub const DEFAULT_BLOCK_TRIANGLES: u32 = 1024;
/// Default triangles per block of the compact2 profile (bigger blocks:
/// shorter borders, fewer vertices sent twice; measured in docs/format.md).
pub const DEFAULT_COMPACT2_BLOCK_TRIANGLES: u32 = 16384;
/// Default triangles per block of a compact2 file with zstd transport:
/// the largest block. Such files are decoded sequentially (no random
/// access, no parallel or culled decoding), so blocks only bound the
/// decoder's memory, and bigger blocks have shorter borders (fewer
/// vertices sent twice, fewer border vertices predicted along the border;
/// measured in docs/format.md).
pub const DEFAULT_COMPACT2_ZSTD_BLOCK_TRIANGLES: u32 = 65535;

/// The default block size of a profile, with or without zstd transport.
pub fn default_block_triangles(profile: Profile, zstd: bool) -> u32 {
    match (profile, zstd) {
        (Profile::Compact2, true) => DEFAULT_COMPACT2_ZSTD_BLOCK_TRIANGLES,
        (Profile::Compact2, false) => DEFAULT_COMPACT2_BLOCK_TRIANGLES,
        _ => DEFAULT_BLOCK_TRIANGLES,
    }
}

/// Default zstd level of `--zstd` when none is given.
pub const DEFAULT_ZSTD_LEVEL: i32 = 19;

/// How to pack.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub struct PackOptions {
    /// Record layout. Default: compact.
    pub profile: Profile,
    /// Edge bound Lmax of (1), metres (required; from a view profile or
    /// given).
    pub lmax_m: f64,
    /// Positioning coefficient M of (17). Default 25.
    pub m: f64,
    /// Transport. Default raw.
    pub transport: Transport,
    /// zstd level (1..=22) for zstd transport. Default 19.
    pub zstd_level: i32,
    /// Most triangles per block (1..=65535). Default 1024.
    pub max_block_triangles: u32,
    /// With zstd transport and profile compact2: write transport 2 (split
    /// zstd, format version 3) instead of 1. Default true.
    pub zstd_split: bool,
    /// The view profile to record, when the file is made for one.
    pub view: Option<ViewRecord>,
}

impl PackOptions {
    /// Defaults for a given Lmax.
    pub fn new(lmax_m: f64) -> PackOptions {
        PackOptions {
            profile: Profile::Compact,
            lmax_m,
            m: DEFAULT_M,
            transport: Transport::Raw,
            zstd_level: DEFAULT_ZSTD_LEVEL,
            max_block_triangles: DEFAULT_BLOCK_TRIANGLES,
            zstd_split: true,
            view: None,
        }
    }

    /// With a profile.
    pub fn with_profile(mut self, p: Profile) -> Self {
        self.profile = p;
        self
    }

    /// With M.
    pub fn with_m(mut self, m: f64) -> Self {
        self.m = m;
        self
    }

    /// With zstd transport at `level` (for compact2: the split zstd
    /// transport 2 unless [`PackOptions::with_zstd_split`] turns it off).
    pub fn with_zstd(mut self, level: i32) -> Self {
        self.transport = Transport::Zstd;
        self.zstd_level = level;
        self
    }

    /// Whether zstd transport of a compact2 file is the split transport 2
    /// (default) or the plain zstd frame of transport 1.
    pub fn with_zstd_split(mut self, split: bool) -> Self {
        self.zstd_split = split;
        self
    }

    /// The transport written: [`PackOptions::transport`], with zstd of a
    /// compact2 file the split transport when `zstd_split` is set.
    pub fn effective_transport(&self) -> Transport {
        match (self.transport, self.profile) {
            (Transport::Zstd, Profile::Compact2) if self.zstd_split => Transport::ZstdSplit,
            (t, _) => t,
        }
    }

    /// With a block size.
    pub fn with_block_triangles(mut self, n: u32) -> Self {
        self.max_block_triangles = n;
        self
    }

    /// With a view profile record.
    pub fn with_view(mut self, v: ViewRecord) -> Self {
        self.view = Some(v);
        self
    }
}

/// The longest edge of a mesh, metres (a default Lmax that every mesh
/// satisfies).
pub fn longest_edge_m(mesh: &Mesh) -> f64 {
    let mut best = 0.0f64;
    for t in 0..mesh.triangles.len() {
        let c = mesh.corners_f64(t);
        for k in 0..3 {
            best = best.max((c[k] - c[(k + 1) % 3]).length());
        }
    }
    best
}

/// The lattice of a mesh: origin at the bounding-box minimum, `dl = Lmax /
/// M` (17), and `n_vertex` (the bits of the largest snapped coordinate;
/// formula (16) with `l_TS` = the largest box side gives the same or one
/// less). Returns `(lattice, n_vertex, l_ts_m)`.
pub fn lattice_for(mesh: &Mesh, lmax_m: f64, m: f64) -> Result<(Lattice, u32, f64), FormatError> {
    if !(lmax_m.is_finite() && lmax_m > 0.0) {
        return Err(FormatError::InvalidInput(format!(
            "Lmax must be a finite length > 0 m, got {lmax_m}"
        )));
    }
    if !(m.is_finite() && (1.0..=65536.0).contains(&m)) {
        return Err(FormatError::InvalidInput(format!(
            "M must be in 1..=65536, got {m}"
        )));
    }
    let b = mesh.bounds();
    if b.is_empty() {
        return Err(FormatError::InvalidInput(
            "the mesh has no triangles".into(),
        ));
    }
    let dl_m = lmax_m / m;
    let lattice = Lattice::new(DVec3::from(b.min), dl_m);
    let l_ts_m = b.largest_side_m().max(dl_m);
    let max_q = (b.extent_m() / dl_m).max_element().round();
    let n_vertex = bit_length(max_q as u64).max(1);
    if max_q >= (1u64 << MAX_N_VERTEX) as f64 {
        return Err(FormatError::InvalidInput(format!(
            "the object spans {max_q} LSB steps of dl = {dl_m} m; at most 2^31 - 1 fit (raise Lmax or lower M)"
        )));
    }
    Ok((lattice, n_vertex, l_ts_m))
}

/// Encodes `mesh` into `w` with `opts`; returns the writer, the header and
/// the encoder's summary.
pub fn pack_mesh<W: Write>(
    mesh: &Mesh,
    opts: &PackOptions,
    w: W,
) -> Result<(W, Header, EncodeSummary), FormatError> {
    mesh.validate()
        .map_err(|e| FormatError::InvalidInput(e.to_string()))?;
    if !(1..=MAX_BLOCK_TRIANGLES).contains(&opts.max_block_triangles) {
        return Err(FormatError::InvalidInput(format!(
            "block size must be 1..={MAX_BLOCK_TRIANGLES} triangles, got {}",
            opts.max_block_triangles
        )));
    }
    let (lattice, n_vertex, l_ts_m) = lattice_for(mesh, opts.lmax_m, opts.m)?;
    let transport = opts.effective_transport();
    if transport == Transport::ZstdSplit && opts.profile != Profile::Compact2 {
        return Err(FormatError::InvalidInput(
            "the split zstd transport is for profile compact2 only".into(),
        ));
    }
    let header = Header {
        version: crate::header::version_of(opts.profile, transport),
        profile: opts.profile,
        transport,
        lattice,
        n_vertex,
        paper_offset_bits: match opts.profile {
            Profile::Paper => offset_bits_for_m(opts.m).min(16),
            Profile::Compact | Profile::Compact2 => 0,
        },
        max_block_triangles: opts.max_block_triangles,
        lmax_m: opts.lmax_m,
        m: opts.m,
        l_ts_m,
        view: opts.view,
    };
    let welded = weld_by_position(mesh).mesh;
    let points: Vec<LatticePoint> = welded
        .positions
        .iter()
        .map(|&p| lattice.quantize(p))
        .collect();
    let edges = Edges::build(&welded);
    let mut enc = Encoder::new(w, header.clone(), opts.zstd_level)?;
    if opts.profile == Profile::Compact2 {
        // Connected breadth-first blocks; the traversal ignores strips, so
        // each triangle goes in as a one-triangle strip. A triangle with two
        // corners on one lattice point has no place in the traversal (its
        // vertices are lattice points): those go, after all blocks, into
        // strip blocks of their own, so the patch around them still
        // traverses.
        let mut degenerate: Vec<LatticeStrip> = Vec::new();
        for block in grow_blocks(&welded, &edges, opts.max_block_triangles as usize) {
            for t in block {
                let tri = welded.triangles[t as usize];
                let strip = LatticeStrip {
                    base: tri.map(|v| points[v as usize]),
                    steps: Vec::new(),
                };
                let [p, q, r] = strip.base;
                if p == q || q == r || r == p {
                    degenerate.push(strip);
                } else {
                    enc.write_strip(&strip)?;
                }
            }
            enc.flush_block()?;
        }
        for strip in &degenerate {
            enc.write_strip(strip)?;
        }
    } else {
        let strips = build_strips(&welded, &edges, opts.max_block_triangles as usize);
        for s in &strips {
            enc.write_strip(&s.to_lattice(&points))?;
        }
    }
    let (w, summary) = enc.finish()?;
    Ok((w, header, summary))
}

/// The decoded error of a packed mesh, measured.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct ErrorReport {
    /// Largest per-axis distance between a decoded vertex and the input
    /// vertex it stands for, metres.
    pub max_error_m: f64,
    /// The same in LSB steps (units of dl); at most 0.5 up to `f32` input
    /// rounding.
    pub max_error_lsb: f64,
    /// Largest per-axis lattice offset along any decoded edge, LSB steps.
    pub max_edge_component_lsb: u32,
    /// Decoded triangles compared.
    pub triangles: u64,
}

fn canonical(t: LatticeTriangle) -> (LatticeTriangle, usize) {
    let rots = [0usize, 1, 2].map(|r| [t[r], t[(r + 1) % 3], t[(r + 2) % 3]]);
    let r = (0..3).min_by_key(|&r| rots[r]).expect("three rotations");
    (rots[r], r)
}

/// Decodes nothing itself: compares `decoded` (all triangles of a file, any
/// order) with `mesh` snapped to `lattice`. Every decoded triangle must be
/// an input triangle snapped, with the same winding (as a multiset);
/// otherwise an error says which. Returns the measured error.
pub fn measure_decoded_error(
    mesh: &Mesh,
    lattice: &Lattice,
    decoded: &[LatticeTriangle],
) -> Result<ErrorReport, String> {
    if decoded.len() != mesh.triangles.len() {
        return Err(format!(
            "decoded {} triangles, the mesh has {}",
            decoded.len(),
            mesh.triangles.len()
        ));
    }
    let mut want: Vec<(LatticeTriangle, u32, u8)> = (0..mesh.triangles.len())
        .map(|t| {
            let q = mesh.corners(t).map(|p| lattice.quantize(p));
            let (k, r) = canonical(q);
            (k, t as u32, r as u8)
        })
        .collect();
    want.sort_unstable();
    let mut got: Vec<LatticeTriangle> = decoded.iter().map(|&t| canonical(t).0).collect();
    got.sort_unstable();
    let mut max_err = 0.0f64;
    let mut max_edge = 0u32;
    for (i, (g, (w, t, r))) in got.iter().zip(&want).enumerate() {
        if g != w {
            return Err(format!(
                "sorted decoded triangle {i} is {g:?}, the snapped input has {w:?}"
            ));
        }
        let c = mesh.corners(*t as usize);
        for k in 0..3 {
            let p = c[(k + *r as usize) % 3].as_dvec3();
            let e = (lattice.dequantize(g[k]) - p).abs().max_element();
            max_err = max_err.max(e);
            let n = g[(k + 1) % 3];
            for a in 0..3 {
                max_edge = max_edge.max((n[a] as i64 - g[k][a] as i64).unsigned_abs() as u32);
            }
        }
    }
    Ok(ErrorReport {
        max_error_m: max_err,
        max_error_lsb: max_err / lattice.dl_m,
        max_edge_component_lsb: max_edge,
        triangles: decoded.len() as u64,
    })
}
