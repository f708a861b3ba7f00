//! Mesh readers and writers for uts, and the measures `uts info` reports.
//!
//! Reading: OBJ (through `tobj`, after a line-numbered validation pass),
//! PLY (ASCII and binary, `face` and `tristrips`), STL (ASCII and binary),
//! glTF and GLB (through `gltf`, every triangle primitive of the default
//! scene with node transforms applied). Polygons with more than three
//! vertices are triangulated by [`polygon`]: a fan when convex, a
//! constrained Delaunay triangulation in the best-fit plane otherwise.
//!
//! Writing: PLY (binary little-endian by default, or ASCII), OBJ and GLB,
//! always atomically (a temporary file in the destination folder, then a
//! rename), so a failed write never leaves a half-written mesh behind.
//!
//! # Untrusted input
//! Every reader is safe on untrusted bytes: it returns a [`ReadError`]
//! naming the file and the line (text) or byte offset (binary), and never
//! allocates more than the file can back (declared counts are checked
//! against the remaining bytes first). As a last line of defence, the
//! third-party parsers run under `catch_unwind`, so a panic in them becomes
//! [`ReadErrorKind::ParserPanicked`].
#![deny(missing_docs)]

mod atomic;
mod error;
mod format;
mod glb_write;
mod gltf_read;
mod obj_read;
mod obj_write;
mod ply_header;
mod ply_read;
mod ply_write;
pub mod polygon;
pub mod report;
mod stl_read;

use std::io::Read;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::Path;

use uts_mesh::{Mesh, MeshError};

pub use atomic::write_atomically;
pub use error::{Location, ReadError, ReadErrorKind, WriteError, WriteErrorKind};
pub use format::{Format, PlyEncoding, WriteOptions};
pub use gltf_read::{MAX_NODE_DEPTH, MAX_NODE_VISITS, MAX_TRIANGLES};
pub use report::{mesh_report, MeshReport};

/// The name used in errors for in-memory input.
pub const MEMORY_SOURCE: &str = "<memory>";

/// Reads a mesh file; the format comes from the extension (`.obj`, `.ply`,
/// `.stl`, `.gltf`, `.glb`, case-insensitive), or from the content when the
/// extension names none of them.
///
/// The result has at least one triangle, finite coordinates and in-range
/// indices (it passes [`Mesh::validate`]).
pub fn read_mesh(path: &Path) -> Result<Mesh, ReadError> {
    read_mesh_detect(path).map(|(m, _)| m)
}

/// As [`read_mesh`], and tells which format the file was read as.
pub fn read_mesh_detect(path: &Path) -> Result<(Mesh, Format), ReadError> {
    let name = path.display().to_string();
    let bytes = std::fs::read(path).map_err(|e| ReadError::new(&name, ReadErrorKind::Io(e)))?;
    let format = match Format::from_extension(path) {
        Some(f) => f,
        None => Format::sniff(&bytes)
            .ok_or_else(|| ReadError::new(&name, ReadErrorKind::UnknownFormat))?,
    };
    read_guarded(&bytes, format, path.parent(), &name).map(|m| (m, format))
}

/// Reads a mesh of a known format from bytes. External glTF buffers cannot
/// be resolved here (there is no folder); use [`read_mesh`] for those.
/// Errors name the source [`MEMORY_SOURCE`].
pub fn read_mesh_from(bytes: &[u8], format: Format) -> Result<Mesh, ReadError> {
    read_guarded(bytes, format, None, MEMORY_SOURCE)
}

/// Reads a mesh of a known format from a reader (read to its end first).
pub fn read_mesh_from_reader(mut reader: impl Read, format: Format) -> Result<Mesh, ReadError> {
    let mut bytes = Vec::new();
    reader
        .read_to_end(&mut bytes)
        .map_err(|e| ReadError::new(MEMORY_SOURCE, ReadErrorKind::Io(e)))?;
    read_mesh_from(&bytes, format)
}

fn read_guarded(
    bytes: &[u8],
    format: Format,
    base_dir: Option<&Path>,
    name: &str,
) -> Result<Mesh, ReadError> {
    let parser = match format {
        Format::Obj => "OBJ",
        Format::Ply => "PLY",
        Format::Stl => "STL",
        Format::Gltf | Format::Glb => "glTF",
    };
    let result = catch_unwind(AssertUnwindSafe(|| match format {
        Format::Obj => obj_read::read(bytes),
        Format::Ply => ply_read::read(bytes),
        Format::Stl => stl_read::read(bytes),
        Format::Gltf | Format::Glb => gltf_read::read(bytes, base_dir),
    }));
    let mesh = match result {
        Ok(r) => r,
        Err(panic) => Err(ReadErrorKind::ParserPanicked {
            parser,
            message: panic_message(&panic),
        }),
    }
    .and_then(|m| {
        validated(&m)?;
        Ok(m)
    });
    mesh.map_err(|kind| ReadError::new(name, kind))
}

fn panic_message(panic: &Box<dyn std::any::Any + Send>) -> String {
    if let Some(s) = panic.downcast_ref::<&str>() {
        (*s).to_string()
    } else if let Some(s) = panic.downcast_ref::<String>() {
        s.clone()
    } else {
        "unknown panic".to_string()
    }
}

/// The final check every reader's output passes.
fn validated(m: &Mesh) -> Result<(), ReadErrorKind> {
    m.validate().map_err(|e| match e {
        MeshError::Empty => ReadErrorKind::Empty,
        MeshError::IndexOutOfRange {
            index,
            vertex_count,
            ..
        } => ReadErrorKind::IndexOutOfRange {
            at: Location::Whole,
            index: index as i64,
            vertex_count: vertex_count as u64,
        },
        MeshError::NonFinite { vertex, value } => ReadErrorKind::NonFinite {
            at: Location::Whole,
            vertex: vertex as u64,
            value: value
                .into_iter()
                .find(|c| !c.is_finite())
                .unwrap_or(f32::NAN) as f64,
        },
        other => ReadErrorKind::Syntax {
            at: Location::Whole,
            message: other.to_string(),
        },
    })
}

/// Writes a mesh; the format comes from the extension (`.ply`, `.obj`,
/// `.glb`), PLY as binary little-endian. See [`write_mesh_with`].
pub fn write_mesh(path: &Path, mesh: &Mesh) -> Result<(), WriteError> {
    write_mesh_with(path, mesh, &WriteOptions::default())
}

/// Writes a mesh with options. The mesh must pass [`Mesh::validate`]. The
/// file is written to a temporary file in the same folder and renamed over
/// `path` only when complete.
pub fn write_mesh_with(path: &Path, mesh: &Mesh, options: &WriteOptions) -> Result<(), WriteError> {
    let err = |kind| WriteError {
        file: path.to_path_buf(),
        kind,
    };
    let format = Format::from_extension(path).ok_or_else(|| err(WriteErrorKind::UnknownFormat))?;
    mesh.validate()
        .map_err(|e| err(WriteErrorKind::InvalidMesh(e)))?;
    let bytes = encode_mesh(mesh, format, options).map_err(err)?;
    atomic::write_atomically(path, &bytes).map_err(|e| err(WriteErrorKind::Io(e)))
}

/// Encodes a valid mesh in memory in a writable format (`Ply`, `Obj`,
/// `Glb`).
pub fn encode_mesh(
    mesh: &Mesh,
    format: Format,
    options: &WriteOptions,
) -> Result<Vec<u8>, WriteErrorKind> {
    match format {
        Format::Ply => Ok(ply_write::encode(mesh, options.ply_encoding)),
        Format::Obj => Ok(obj_write::encode(mesh)),
        Format::Glb => glb_write::encode(mesh),
        Format::Stl => Err(WriteErrorKind::Unwritable("STL")),
        Format::Gltf => Err(WriteErrorKind::Unwritable(".gltf (use .glb)")),
    }
}
