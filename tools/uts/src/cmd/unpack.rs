//! `uts unpack`: decode a packed UTS file (or stdin) back into a mesh file.
//! Vertices are welded by exact lattice point (shared vertices decode
//! bit-identically, so the result has the input's topology) and placed at
//! `origin + dl * q` metres.

use std::fmt::Write as _;
use std::io::Read;
use std::path::PathBuf;
use std::process::ExitCode;

use glam::Vec3;
use serde::Serialize;
use uts_format::BlockReader;
use uts_mesh::Mesh;

use crate::error::{CmdError, CmdResult};

/// Appends one formatted line to a `String` (writing to a `String` cannot fail).
macro_rules! outln {
    ($o:ident, $($t:tt)*) => {{
        let _ = writeln!($o, $($t)*);
    }};
}

const EXAMPLES: &str = "\
Examples:
  uts unpack bunny.uts -o bunny_decoded.ply
  uts unpack bunny.uts -o bunny_decoded.glb --json
  uts pack mesh.ply -o - | uts unpack - -o decoded.obj";

/// Flags of `uts unpack`.
#[derive(clap::Args)]
#[command(after_help = EXAMPLES)]
pub struct Args {
    /// Packed file, or `-` for stdin.
    #[arg(value_name = "IN.uts")]
    pub input: PathBuf,
    /// Output mesh (.ply, .obj or .glb), written atomically.
    #[arg(short = 'o', long = "output", value_name = "OUT")]
    pub output: PathBuf,
    /// Print the report as one JSON object.
    #[arg(long)]
    pub json: bool,
}

#[derive(Serialize)]
struct UnpackReport {
    input: String,
    output: String,
    profile: &'static str,
    blocks: u32,
    triangles: u64,
    vertices: usize,
    escapes: u64,
}

/// Opens a packed input: a file, or stdin for `-`.
pub fn open_input(path: &std::path::Path) -> Result<Box<dyn Read>, CmdError> {
    if path.as_os_str() == "-" {
        Ok(Box::new(std::io::BufReader::new(std::io::stdin())))
    } else {
        let f = std::fs::File::open(path)
            .map_err(|e| CmdError::Input(format!("cannot open {}: {e}", path.display())))?;
        Ok(Box::new(std::io::BufReader::new(f)))
    }
}

/// Runs `uts unpack`.
pub fn run(args: Args) -> CmdResult {
    let name = args.input.display().to_string();
    let reader = BlockReader::open(open_input(&args.input)?)
        .map_err(|e| CmdError::Input(format!("{name}: {e}")))?;
    let header = reader.header().clone();
    let mut tris = Vec::new();
    let mut blocks = 0u32;
    let mut escapes = 0u64;
    for b in reader {
        let b = b.map_err(|e| CmdError::Input(format!("{name}: {e}")))?;
        blocks += 1;
        escapes += b.stats.escapes as u64;
        tris.extend_from_slice(&b.triangles);
    }
    let mut pts: Vec<[i32; 3]> = tris.iter().flatten().copied().collect();
    pts.sort_unstable();
    pts.dedup();
    let id = |p: &[i32; 3]| pts.binary_search(p).expect("every corner is listed") as u32;
    let triangles: Vec<[u32; 3]> = tris
        .iter()
        .map(|t| [id(&t[0]), id(&t[1]), id(&t[2])])
        .collect();
    let positions: Vec<Vec3> = pts
        .iter()
        .map(|&q| header.lattice.dequantize(q).as_vec3())
        .collect();
    // The header's origin and dl are each finite, but together they can
    // place a lattice point beyond the f32 range of a mesh file: that is
    // the input's fault, so it is named (the writer would blame the output).
    if let Some((q, _)) = pts.iter().zip(&positions).find(|(_, p)| !p.is_finite()) {
        return Err(CmdError::Input(format!(
            "{name}: lattice point {q:?} decodes to {:?} m, outside the range of f32 mesh \
             coordinates (header origin_m {:?}, dl_m {:e})",
            header.lattice.dequantize(*q).to_array(),
            header.lattice.origin_m,
            header.lattice.dl_m
        )));
    }
    let mesh = Mesh::new(positions, triangles);
    uts_io::write_mesh(&args.output, &mesh).map_err(CmdError::input)?;
    let r = UnpackReport {
        input: name,
        output: args.output.display().to_string(),
        profile: header.profile.name(),
        blocks,
        triangles: tris.len() as u64,
        vertices: mesh.positions.len(),
        escapes,
    };
    let mut o = String::new();
    if args.json {
        outln!(
            o,
            "{}",
            serde_json::to_string_pretty(&r).map_err(CmdError::input)?
        );
    } else {
        outln!(
            o,
            "unpacked {} triangles, {} vertices ({} blocks, {} profile) into {}",
            r.triangles,
            r.vertices,
            r.blocks,
            r.profile,
            r.output
        );
    }
    crate::cmd::pack::print_stdout(o.trim_end_matches('\n'))?;
    Ok(ExitCode::SUCCESS)
}
