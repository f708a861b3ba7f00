//! `uts pack`: a mesh into the packed UTS format (method.md §4, formula (2)
//! with the lattice of (16), (17)), with its measures: bits per triangle
//! (with and without headers), escapes, and the maximum decoded error
//! measured by decoding the written bytes and comparing every vertex with
//! the input's.

use std::io::{Cursor, Write};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use serde::Serialize;
use uts_format::pack::{default_block_triangles, measure_decoded_error, pack_mesh, PackOptions};
use uts_format::{BlockReader, Profile, ViewRecord};
use uts_view::ObjectSize;

use crate::cmd::view_args::ViewArgs;
use crate::error::{CmdError, CmdResult};

const EXAMPLES: &str = "\
Examples:
  uts pack bunny_uts.ply -o bunny.uts                    compact profile, Lmax from the view profile
  uts pack bunny_uts.ply -o bunny.uts --lmax 0.00025     explicit Lmax (metres), M = 25
  uts pack bunny_uts.ply -o bunny.uts --profile paper --m 15 --json
  uts pack bunny_uts.ply -o bunny.uts.zst --zstd 19      zstd transport over the blocks
  uts pack mesh.ply -o - | uts render - -o out.png       stream to a renderer

Lmax: --lmax, else formula (1) of the view profile (Dmin by (15) when not
given). dl = Lmax / M (17). Offsets that do not fit their width are escaped
(counted in the report), never wrong.";

/// Record layout (`--profile`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum ProfileArg {
    /// The article's layout made correct: 1 + 3 (bit_length(M) + 1) bits per following triangle.
    Paper,
    /// Vertex reuse, parallelogram prediction, per-block widths (default).
    Compact,
    /// Format version 2: every vertex sent once by an Edgebreaker-style
    /// traversal, parallelogram prediction, per-block widths.
    Compact2,
}

/// Flags of `uts pack`.
#[derive(clap::Args)]
#[command(after_help = EXAMPLES)]
pub struct Args {
    /// Input mesh (OBJ, PLY, STL, glTF, GLB).
    #[arg(value_name = "INPUT")]
    pub input: PathBuf,
    /// Output file, or `-` for stdout (the report then goes to stderr).
    #[arg(short = 'o', long = "output", value_name = "OUT.uts")]
    pub output: PathBuf,
    /// Edge bound Lmax of (1), metres (overrides the view profile's).
    #[arg(long, value_name = "METRES")]
    pub lmax: Option<f64>,
    /// Record layout.
    #[arg(long, value_enum, default_value = "compact")]
    pub profile: ProfileArg,
    /// zstd transport over the block stream at this level (1..=22); for
    /// compact2 the split transport 2 (format version 3: the traversal
    /// fields in byte-aligned streams, one zstd frame each).
    #[arg(long, value_name = "LEVEL")]
    pub zstd: Option<i32>,
    /// Most triangles per block (1..=65535); default 1024, 16384 for
    /// compact2 (whose cost grows with the blocks' borders), 65535 for
    /// compact2 with --zstd (sequential decoding only, so blocks only
    /// bound memory).
    #[arg(long, value_name = "N")]
    pub block_triangles: Option<u32>,
    /// Print the report as one JSON object.
    #[arg(long)]
    pub json: bool,
    /// View profile (its M applies to --lmax too).
    #[command(flatten)]
    pub view: ViewArgs,
}

/// What `uts pack` reports.
#[derive(Serialize)]
pub struct PackReport {
    /// Input path.
    pub input: String,
    /// Output path (`-` for stdout).
    pub output: String,
    /// `paper`, `compact` or `compact2`.
    pub profile: &'static str,
    /// `raw` or `zstd`.
    pub transport: &'static str,
    /// Triangles packed.
    pub triangles: u64,
    /// Blocks written.
    pub blocks: u32,
    /// Strips (after splitting at block boundaries).
    pub strips: u64,
    /// Vertices sent (not reused).
    pub vertices_sent: u64,
    /// Bytes written.
    pub bytes: u64,
    /// Bytes of the raw block stream (before zstd).
    pub raw_bytes: u64,
    /// Bits per triangle, everything written included.
    pub bits_per_triangle: f64,
    /// Bits per triangle of the payloads alone (no file or block headers, no index).
    pub bits_per_triangle_payload: f64,
    /// Records that needed the escape.
    pub escapes: u64,
    /// Lmax, metres, and where it came from.
    pub lmax_m: f64,
    /// `--lmax` or `view profile (1)`.
    pub lmax_source: &'static str,
    /// Positioning coefficient M.
    pub m: f64,
    /// LSB weight dl (17), metres.
    pub dl_m: f64,
    /// Bits per lattice coordinate (16).
    pub n_vertex: u32,
    /// Measured: largest per-axis error of a decoded vertex, in dl.
    pub max_error_dl: f64,
    /// Measured: the same in metres.
    pub max_error_m: f64,
    /// Measured: largest per-axis offset along a decoded edge, LSB.
    pub max_edge_component_lsb: u32,
}

/// Prints `text` and a newline to stdout; a closed pipe (`uts ... | head`)
/// ends the output quietly instead of failing.
pub fn print_stdout(text: &str) -> Result<(), CmdError> {
    let mut out = std::io::stdout().lock();
    match writeln!(out, "{text}").and_then(|_| out.flush()) {
        Ok(()) => Ok(()),
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Ok(()),
        Err(e) => Err(CmdError::Input(format!("cannot write to stdout: {e}"))),
    }
}

/// Writes `bytes` to `path` atomically (temporary file in the same folder,
/// then rename; in place for a device such as `/dev/null`), or to stdout
/// for `-`.
pub fn write_output(path: &Path, bytes: &[u8]) -> Result<(), CmdError> {
    if path.as_os_str() == "-" {
        let mut out = std::io::stdout().lock();
        return out
            .write_all(bytes)
            .and_then(|_| out.flush())
            .map_err(|e| CmdError::Input(format!("cannot write to stdout: {e}")));
    }
    uts_io::write_atomically(path, bytes)
        .map_err(|e| CmdError::Input(format!("cannot write {}: {e}", path.display())))
}

/// Runs `uts pack`.
pub fn run(args: Args) -> CmdResult {
    let mesh = uts_io::read_mesh(&args.input).map_err(CmdError::input)?;
    mesh.validate()
        .map_err(|e| CmdError::Input(format!("{}: {e}", args.input.display())))?;
    let points: Vec<[f64; 3]> = mesh
        .positions
        .iter()
        .map(|p| p.as_dvec3().to_array())
        .collect();
    let size = ObjectSize::from_points(&points, mesh.area_m2())
        .ok_or_else(|| CmdError::Input(format!("{}: no finite vertex", args.input.display())))?;
    let profile = args.view.resolve_for(&args.input, size.l_ts_m)?;
    let (lmax_m, lmax_source, view) = match args.lmax {
        Some(l) => (l, "--lmax", None),
        None => {
            let dmin_m = profile.dmin_or_fit_m(size.l_ts_m);
            let lmax = uts_view::formulas::lmax_m(dmin_m, profile.alpha_rad);
            let rec = ViewRecord {
                alpha_rad: profile.alpha_rad,
                dmin_m,
                screen_width_px: profile.screen_px[0],
                screen_height_px: profile.screen_px[1],
                frame_period_s: profile.frame_s,
            };
            (lmax, "view profile (1)", Some(rec))
        }
    };
    let p = match args.profile {
        ProfileArg::Paper => Profile::Paper,
        ProfileArg::Compact => Profile::Compact,
        ProfileArg::Compact2 => Profile::Compact2,
    };
    let mut opts = PackOptions::new(lmax_m)
        .with_profile(p)
        .with_m(profile.m)
        .with_block_triangles(
            args.block_triangles
                .unwrap_or(default_block_triangles(p, args.zstd.is_some())),
        );
    if let Some(level) = args.zstd {
        if !(1..=22).contains(&level) {
            return Err(CmdError::Input(format!(
                "--zstd level must be 1..=22, got {level}"
            )));
        }
        opts = opts.with_zstd(level);
    }
    if let Some(v) = view {
        opts = opts.with_view(v);
    }
    let (bytes, header, summary) = pack_mesh(&mesh, &opts, Vec::new()).map_err(CmdError::input)?;
    // Measure by decoding what will be written.
    let tris = BlockReader::open(Cursor::new(&bytes))
        .and_then(|r| r.read_all_triangles())
        .map_err(|e| CmdError::CheckFailed(format!("the packed bytes do not decode: {e}")))?;
    let err = measure_decoded_error(&mesh, &header.lattice, &tris).map_err(|e| {
        CmdError::CheckFailed(format!(
            "decoded triangles differ from the snapped input: {e}"
        ))
    })?;
    write_output(&args.output, &bytes)?;
    let t = summary.totals.triangles.max(1) as f64;
    let report = PackReport {
        input: args.input.display().to_string(),
        output: args.output.display().to_string(),
        profile: header.profile.name(),
        transport: header.transport.name(),
        triangles: summary.totals.triangles,
        blocks: summary.totals.blocks,
        strips: summary.strips,
        vertices_sent: summary.new_vertices,
        bytes: bytes.len() as u64,
        raw_bytes: summary.raw_bytes,
        bits_per_triangle: bytes.len() as f64 * 8.0 / t,
        bits_per_triangle_payload: summary.payload_bits as f64 / t,
        escapes: summary.totals.escapes,
        lmax_m,
        lmax_source,
        m: header.m,
        dl_m: header.lattice.dl_m,
        n_vertex: header.n_vertex,
        max_error_dl: err.max_error_lsb,
        max_error_m: err.max_error_m,
        max_edge_component_lsb: err.max_edge_component_lsb,
    };
    let text = if args.json {
        serde_json::to_string_pretty(&report).map_err(CmdError::input)?
    } else {
        format!(
            "packed {} triangles into {} ({} profile, {} transport)\n  {} blocks, {} strips, {} vertices sent\n  {} bytes = {:.3} bits/triangle ({:.3} in payloads, no headers)\n  escapes {}\n  Lmax {:.6e} m ({}), M {}, dl {:.6e} m, n_vertex {}\n  measured max decoded error {:.4} dl = {:.3e} m (bound 0.5 dl)",
            report.triangles,
            report.output,
            report.profile,
            report.transport,
            report.blocks,
            report.strips,
            report.vertices_sent,
            report.bytes,
            report.bits_per_triangle,
            report.bits_per_triangle_payload,
            report.escapes,
            report.lmax_m,
            report.lmax_source,
            report.m,
            report.dl_m,
            report.n_vertex,
            report.max_error_dl,
            report.max_error_m
        )
    };
    if args.output.as_os_str() == "-" {
        eprintln!("{text}");
    } else {
        print_stdout(&text)?;
    }
    Ok(ExitCode::SUCCESS)
}
