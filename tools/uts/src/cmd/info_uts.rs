//! `uts info IN.uts`: the header, profile and block statistics of a packed
//! file (decoded in full, so a corrupt file is reported with its block and
//! byte).

use std::fmt::Write as _;
use std::path::Path;
use std::process::ExitCode;

use serde::Serialize;
use uts_format::block::BLOCK_HEADER_BYTES;
use uts_format::header::HEADER_BYTES;
use uts_format::{BlockReader, Header};

use crate::error::{CmdError, CmdResult};

/// Appends one formatted line to a `String` (writing to a `String` cannot fail).
macro_rules! outln {
    ($o:ident, $($t:tt)*) => {{
        let _ = writeln!($o, $($t)*);
    }};
}

/// Smallest, mean and largest of a per-block quantity.
#[derive(Serialize, Default, Clone, Copy)]
pub struct MinMeanMax {
    /// Smallest.
    pub min: f64,
    /// Mean over blocks.
    pub mean: f64,
    /// Largest.
    pub max: f64,
}

#[derive(Default)]
struct Acc {
    n: u64,
    sum: f64,
    min: f64,
    max: f64,
}

impl Acc {
    fn add(&mut self, v: f64) {
        if self.n == 0 {
            self.min = v;
            self.max = v;
        }
        self.n += 1;
        self.sum += v;
        self.min = self.min.min(v);
        self.max = self.max.max(v);
    }
    fn get(&self) -> MinMeanMax {
        MinMeanMax {
            min: self.min,
            mean: if self.n == 0 {
                0.0
            } else {
                self.sum / self.n as f64
            },
            max: self.max,
        }
    }
}

/// The report of `uts info IN.uts`.
#[derive(Serialize)]
pub struct UtsInfo {
    /// Input path.
    pub file: String,
    /// Always `uts`.
    pub kind: &'static str,
    /// The file header.
    pub header: Header,
    /// Bytes of the file as stored.
    pub file_bytes: u64,
    /// Blocks.
    pub blocks: u64,
    /// Triangles.
    pub triangles: u64,
    /// Strips.
    pub strips: u64,
    /// Vertices sent.
    pub vertices_sent: u64,
    /// Escaped records.
    pub escapes: u64,
    /// Bytes of the file header, block headers, payloads and end record
    /// (raw-equivalent sizes).
    pub bytes_file_header: u64,
    /// See `bytes_file_header`.
    pub bytes_block_headers: u64,
    /// See `bytes_file_header`.
    pub bytes_payloads: u64,
    /// See `bytes_file_header`.
    pub bytes_end_record: u64,
    /// Stored bits per triangle.
    pub bits_per_triangle: f64,
    /// Payload bits per triangle.
    pub payload_bits_per_triangle: f64,
    /// Triangles per block.
    pub triangles_per_block: MinMeanMax,
    /// Triangles per strip.
    pub triangles_per_strip: f64,
    /// Width of a strip-length field per block, bits.
    pub w_strip: MinMeanMax,
    /// Compact: base-coordinate width per block, bits.
    pub w_base: MinMeanMax,
    /// Compact: residual width per block, bits.
    pub w_resid: MinMeanMax,
    /// Compact: explicit index width per block, bits.
    pub w_index: MinMeanMax,
    /// Blocks whose normal cone allows culling (not the whole sphere).
    pub blocks_with_cone: u64,
    /// Blocks with a strip payload (kind 0): all blocks of the `paper` and
    /// `compact` profiles, and the fallback blocks of `compact2`.
    pub strip_blocks: u64,
    /// Triangles in the strip-payload blocks.
    pub strip_block_triangles: u64,
    /// Payload bits of the strip-payload blocks, per triangle of the whole
    /// file (their share of `payload_bits_per_triangle`).
    pub strip_block_payload_bits_per_triangle: f64,
}

/// Reads and summarises a packed file.
pub fn summarize(path: &Path) -> Result<UtsInfo, CmdError> {
    let name = path.display().to_string();
    let file_bytes = std::fs::metadata(path)
        .map_err(|e| CmdError::Input(format!("cannot read {name}: {e}")))?
        .len();
    let f = std::fs::File::open(path)
        .map_err(|e| CmdError::Input(format!("cannot open {name}: {e}")))?;
    let mut reader = BlockReader::open(std::io::BufReader::new(f))
        .map_err(|e| CmdError::Input(format!("{name}: {e}")))?;
    let header = reader.header().clone();
    let (mut tpb, mut ws, mut wb, mut wr, mut wi) = (
        Acc::default(),
        Acc::default(),
        Acc::default(),
        Acc::default(),
        Acc::default(),
    );
    let (
        mut strips,
        mut sent,
        mut esc,
        mut payload,
        mut payload_bits,
        mut cones,
        mut blocks,
        mut tris,
    ) = (0u64, 0u64, 0u64, 0u64, 0u64, 0u64, 0u64, 0u64);
    let (mut strip_blocks, mut strip_tris, mut strip_bits) = (0u64, 0u64, 0u64);
    let mut last_end = HEADER_BYTES as u64;
    for b in &mut reader {
        let b = b.map_err(|e| CmdError::Input(format!("{name}: {e}")))?;
        blocks += 1;
        tris += b.triangles.len() as u64;
        tpb.add(b.triangles.len() as f64);
        ws.add(b.stats.widths.strip as f64);
        wb.add(b.stats.widths.base as f64);
        wr.add(b.stats.widths.resid as f64);
        wi.add(b.stats.widths.index as f64);
        strips += b.stats.strips as u64;
        sent += b.stats.new_vertices as u64;
        esc += b.stats.escapes as u64;
        payload += b.stats.payload_bytes as u64;
        payload_bits += b.stats.payload_bits;
        cones += u64::from(!b.normal_cone.is_all());
        last_end += b.stats.record_bytes as u64;
        if b.stats.kind == uts_format::block::KIND_STRIPS {
            strip_blocks += 1;
            strip_tris += b.triangles.len() as u64;
            strip_bits += b.stats.payload_bits;
        }
    }
    let raw_end = reader.offset();
    let t = tris.max(1) as f64;
    Ok(UtsInfo {
        file: name,
        kind: "uts",
        header,
        file_bytes,
        blocks,
        triangles: tris,
        strips,
        vertices_sent: sent,
        escapes: esc,
        bytes_file_header: HEADER_BYTES as u64,
        bytes_block_headers: blocks * BLOCK_HEADER_BYTES as u64,
        bytes_payloads: payload,
        bytes_end_record: raw_end - last_end,
        bits_per_triangle: file_bytes as f64 * 8.0 / t,
        payload_bits_per_triangle: payload_bits as f64 / t,
        triangles_per_block: tpb.get(),
        triangles_per_strip: tris as f64 / strips.max(1) as f64,
        w_strip: ws.get(),
        w_base: wb.get(),
        w_resid: wr.get(),
        w_index: wi.get(),
        blocks_with_cone: cones,
        strip_blocks,
        strip_block_triangles: strip_tris,
        strip_block_payload_bits_per_triangle: strip_bits as f64 / t,
    })
}

/// True when the file starts with the packed format's magic.
pub fn is_uts(path: &Path) -> bool {
    use std::io::Read;
    let mut m = [0u8; 4];
    std::fs::File::open(path)
        .and_then(|mut f| f.read_exact(&mut m))
        .is_ok()
        && m == uts_format::header::MAGIC
}

/// Whether the file name ends in `.uts` (any case).
pub fn has_uts_extension(path: &Path) -> bool {
    path.extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("uts"))
}

/// Runs `uts info` on a packed file.
pub fn run(path: &Path, json: bool) -> CmdResult {
    let i = summarize(path)?;
    let mut o = String::new();
    if json {
        outln!(
            o,
            "{}",
            serde_json::to_string_pretty(&i).map_err(CmdError::input)?
        );
    } else {
        let h = &i.header;
        outln!(
            o,
            "{}: packed UTS, {} profile, {} transport",
            i.file,
            h.profile.name(),
            h.transport.name()
        );
        outln!(
            o,
            "  lattice: origin {:?} m, dl {:.6e} m, n_vertex {}, Lmax {:.6e} m, M {}",
            h.lattice.origin_m,
            h.lattice.dl_m,
            h.n_vertex,
            h.lmax_m,
            h.m
        );
        match &h.view {
            Some(v) => outln!(
                o,
                "  view profile: alpha {:.6e} rad, Dmin {} m, screen {}x{}, frame {} s",
                v.alpha_rad,
                v.dmin_m,
                v.screen_width_px,
                v.screen_height_px,
                v.frame_period_s
            ),
            None => outln!(o, "  view profile: none (packed from an explicit Lmax)"),
        }
        outln!(o,
            "  {} triangles in {} blocks ({:.0} per block, {:.1} per strip), {} vertices sent, {} escapes",
            i.triangles, i.blocks, i.triangles_per_block.mean, i.triangles_per_strip, i.vertices_sent, i.escapes
        );
        outln!(o,
            "  {} bytes: {:.3} bits/triangle ({:.3} in payloads); headers {} + {} B, payloads {} B, end record {} B",
            i.file_bytes, i.bits_per_triangle, i.payload_bits_per_triangle, i.bytes_file_header, i.bytes_block_headers, i.bytes_payloads, i.bytes_end_record
        );
        outln!(o,
            "  widths (mean/max): strip {:.1}/{}, base {:.1}/{}, resid {:.1}/{}, index {:.1}/{}; {} of {} blocks cullable by their normal cone",
            i.w_strip.mean, i.w_strip.max, i.w_base.mean, i.w_base.max, i.w_resid.mean, i.w_resid.max, i.w_index.mean, i.w_index.max, i.blocks_with_cone, i.blocks
        );
        outln!(o,
            "  strip-payload blocks: {} of {} ({} triangles, {:.2} payload bits per triangle of the file)",
            i.strip_blocks, i.blocks, i.strip_block_triangles, i.strip_block_payload_bits_per_triangle
        );
    }
    crate::cmd::pack::print_stdout(o.trim_end_matches('\n'))?;
    Ok(ExitCode::SUCCESS)
}
