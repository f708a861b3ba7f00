//! Mesh file formats: detection by extension and by content, and the
//! writer options.

use std::path::Path;

/// A mesh file format.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Format {
    /// Wavefront OBJ (text). Read with `tobj`; materials are not loaded.
    Obj,
    /// Stanford PLY: ASCII, binary little-endian or binary big-endian.
    Ply,
    /// STL: ASCII or binary (detected from the content).
    Stl,
    /// glTF 2.0 JSON (`.gltf`), with embedded or external buffers.
    Gltf,
    /// glTF 2.0 binary container (`.glb`).
    Glb,
}

impl Format {
    /// The format named by a path's extension (case-insensitive), if any.
    pub fn from_extension(path: &Path) -> Option<Format> {
        let ext = path.extension()?.to_str()?.to_ascii_lowercase();
        Some(match ext.as_str() {
            "obj" => Format::Obj,
            "ply" => Format::Ply,
            "stl" => Format::Stl,
            "gltf" => Format::Gltf,
            "glb" => Format::Glb,
            _ => return None,
        })
    }

    /// The format a file's first bytes indicate, if any: `ply\n` magic,
    /// `glTF` magic, a JSON object with an `asset` key, a binary STL whose
    /// size matches its triangle count, `solid` for ASCII STL, and OBJ
    /// statements (`v `, `f `, `o `, `g `, `#`, `mtllib`).
    pub fn sniff(bytes: &[u8]) -> Option<Format> {
        if bytes.starts_with(b"ply\n") || bytes.starts_with(b"ply\r\n") {
            return Some(Format::Ply);
        }
        if bytes.starts_with(b"glTF") {
            return Some(Format::Glb);
        }
        if bytes.len() >= 84 {
            let n = u32::from_le_bytes([bytes[80], bytes[81], bytes[82], bytes[83]]) as u64;
            if 84 + 50 * n == bytes.len() as u64 {
                return Some(Format::Stl);
            }
        }
        let head = &bytes[..bytes.len().min(4096)];
        let text = String::from_utf8_lossy(head);
        let trimmed = text.trim_start();
        if trimmed.starts_with('{') && text.contains("\"asset\"") {
            return Some(Format::Gltf);
        }
        if trimmed.starts_with("solid") {
            return Some(Format::Stl);
        }
        let obj_like = trimmed.lines().take(64).any(|l| {
            let l = l.trim_start();
            l.starts_with("v ") || l.starts_with("f ") || l.starts_with("mtllib")
        });
        if obj_like {
            return Some(Format::Obj);
        }
        None
    }

    /// A short name for messages.
    pub fn name(self) -> &'static str {
        match self {
            Format::Obj => "OBJ",
            Format::Ply => "PLY",
            Format::Stl => "STL",
            Format::Gltf => "glTF",
            Format::Glb => "GLB",
        }
    }
}

/// How PLY is encoded on writing.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum PlyEncoding {
    /// `binary_little_endian 1.0` (the default: compact and exact).
    #[default]
    BinaryLittleEndian,
    /// `ascii 1.0`, coordinates printed with the shortest text that reads
    /// back to the same `f32` (so ASCII output is exact too).
    Ascii,
}

/// Options of [`crate::write_mesh_with`].
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[non_exhaustive]
pub struct WriteOptions {
    /// PLY encoding; default [`PlyEncoding::BinaryLittleEndian`].
    pub ply_encoding: PlyEncoding,
}

impl WriteOptions {
    /// These options with PLY encoding `e`.
    pub fn with_ply_encoding(mut self, e: PlyEncoding) -> WriteOptions {
        self.ply_encoding = e;
        self
    }
}
