//! `uts info FILE [--json]`: what a mesh file holds (counts, bounds, area,
//! edge lengths, degenerate triangles, topology), measured by
//! `uts_io::mesh_report`, or a packed `.uts` file's header and blocks
//! (`info_uts`). This file only parses flags, dispatches and prints.

use std::fmt::Write as _;
use std::path::PathBuf;
use std::process::ExitCode;

use serde::Serialize;
use uts_io::{Format, MeshReport};

use crate::error::{CmdError, CmdResult};

const EXAMPLES: &str = "\
Examples:
  uts info bunny.obj               counts, bounds, area, edge lengths, topology
  uts info igea.ply --json         the same as one JSON object
  uts info box.gltf                glTF/GLB: every triangle primitive of the default scene
  uts info bunny.uts               a packed file: header, profile, blocks

Mesh formats: .obj .ply (ASCII, binary, tristrips) .stl (ASCII, binary) .gltf .glb;
without a known extension the format is sniffed from the content.
Topology is measured after welding vertices with identical positions.
Exit code 2 when the file cannot be read (the message names the line or byte).";

/// Flags of `uts info`.
#[derive(clap::Args)]
#[command(after_help = EXAMPLES)]
pub struct Args {
    /// Mesh file (.obj, .ply, .stl, .gltf, .glb) or packed .uts file.
    pub file: PathBuf,
    /// Print one JSON object to stdout instead of text.
    #[arg(long)]
    pub json: bool,
}

/// The JSON object of `uts info MESH --json`.
#[derive(Serialize)]
struct MeshInfo<'a> {
    file: String,
    /// Always `mesh` (packed files say `uts`).
    kind: &'static str,
    format: &'static str,
    #[serde(flatten)]
    report: &'a MeshReport,
}

/// Runs `uts info`.
pub fn run(args: Args) -> CmdResult {
    // Dispatch by content: packed files (magic bytes) have their own report.
    if crate::cmd::info_uts::is_uts(&args.file) {
        return crate::cmd::info_uts::run(&args.file, args.json);
    }
    match run_mesh(&args) {
        // A `.uts` file that is not a mesh either (empty, or cut short
        // before its magic): the packed reader's error says what is wrong,
        // where "cannot tell the mesh format" would not.
        Err(_) if crate::cmd::info_uts::has_uts_extension(&args.file) => {
            crate::cmd::info_uts::run(&args.file, args.json)
        }
        r => r,
    }
}

fn run_mesh(args: &Args) -> CmdResult {
    let (mesh, format) = uts_io::read_mesh_detect(&args.file).map_err(CmdError::input)?;
    let report = uts_io::mesh_report(&mesh);
    let info = MeshInfo {
        file: args.file.display().to_string(),
        kind: "mesh",
        format: format.name(),
        report: &report,
    };
    let text = if args.json {
        let mut s = serde_json::to_string_pretty(&info).map_err(CmdError::input)?;
        s.push('\n');
        s
    } else {
        text(&info, format)
    };
    emit(&text)
}

/// Writes to stdout; a closed pipe (`uts info x | head`) is not an error.
fn emit(text: &str) -> CmdResult {
    use std::io::Write;
    match std::io::stdout().lock().write_all(text.as_bytes()) {
        Err(e) if e.kind() != std::io::ErrorKind::BrokenPipe => {
            Err(CmdError::Input(format!("cannot write to stdout: {e}")))
        }
        _ => Ok(ExitCode::SUCCESS),
    }
}

fn text(i: &MeshInfo, format: Format) -> String {
    let mut out = String::new();
    let r = i.report;
    let attrs = match (r.has_normals, r.has_uvs) {
        (true, true) => "normals and texture coordinates",
        (true, false) => "normals",
        (false, true) => "texture coordinates",
        (false, false) => "no normals or texture coordinates",
    };
    let _ = writeln!(out, "{}: {} mesh, {attrs}", i.file, format.name());
    let _ = writeln!(
        out,
        "  {} vertices ({} distinct positions), {} triangles, {} edges",
        r.vertices, r.welded_vertices, r.triangles, r.edges
    );
    let b = &r.bounds;
    let _ = writeln!(
        out,
        "  bounds: min [{:.6}, {:.6}, {:.6}] m, max [{:.6}, {:.6}, {:.6}] m, diagonal {:.6} m",
        b.min_m[0], b.min_m[1], b.min_m[2], b.max_m[0], b.max_m[1], b.max_m[2], b.diagonal_m
    );
    let _ = writeln!(out, "  area: {:.6e} m^2", r.area_m2);
    let _ = writeln!(
        out,
        "  edge length: min {:.6e} m, mean {:.6e} m, max {:.6e} m",
        r.edge_length.min_m, r.edge_length.mean_m, r.edge_length.max_m
    );
    let d = &r.degenerate_triangles;
    let _ = writeln!(
        out,
        "  degenerate triangles: {} with a repeated vertex, {} of zero area (height < {:e} x longest edge)",
        d.repeated_index, d.zero_area, d.zero_area_relative_tolerance
    );
    let t = &r.topology;
    let _ = writeln!(
        out,
        "  topology: {} boundary edges ({} loops), {} non-manifold edges, {} inconsistently wound edges",
        r.boundary_edges, t.boundary_loops, r.non_manifold_edges, t.inconsistent_winding_edges
    );
    let genus = r.genus.map(|g| format!(", genus {g}")).unwrap_or_default();
    let _ = writeln!(
        out,
        "  {} connected component(s), Euler characteristic {}, {}{genus}",
        r.components,
        t.euler_characteristic,
        if r.closed { "closed" } else { "open" }
    );
    out
}
