//! Stanford PLY writing: binary little-endian (default) or ASCII.
//!
//! Layout: `element vertex` with `float x y z`, then `float nx ny nz` when
//! the mesh has normals and `float s t` when it has texture coordinates;
//! `element face` with `property list uchar uint vertex_indices`, three
//! indices a face. ASCII values use Rust's shortest round-trip `f32`
//! formatting, so both encodings read back bit-identically.

use std::fmt::Write as _;

use uts_mesh::Mesh;

use crate::PlyEncoding;

/// Encodes a valid mesh as PLY.
pub(crate) fn encode(mesh: &Mesh, encoding: PlyEncoding) -> Vec<u8> {
    let mut h = String::new();
    h.push_str("ply\n");
    h.push_str(match encoding {
        PlyEncoding::BinaryLittleEndian => "format binary_little_endian 1.0\n",
        PlyEncoding::Ascii => "format ascii 1.0\n",
    });
    h.push_str("comment written by uts\n");
    let _ = writeln!(h, "element vertex {}", mesh.positions.len());
    h.push_str("property float x\nproperty float y\nproperty float z\n");
    if mesh.normals.is_some() {
        h.push_str("property float nx\nproperty float ny\nproperty float nz\n");
    }
    if mesh.uvs.is_some() {
        h.push_str("property float s\nproperty float t\n");
    }
    let _ = writeln!(h, "element face {}", mesh.triangles.len());
    h.push_str("property list uchar uint vertex_indices\nend_header\n");
    let mut out = h.into_bytes();
    let floats_per_vertex =
        3 + 3 * usize::from(mesh.normals.is_some()) + 2 * usize::from(mesh.uvs.is_some());
    let vertex = |i: usize, f: &mut dyn FnMut(f32)| {
        let p = mesh.positions[i];
        [p.x, p.y, p.z].into_iter().for_each(&mut *f);
        if let Some(n) = &mesh.normals {
            [n[i].x, n[i].y, n[i].z].into_iter().for_each(&mut *f);
        }
        if let Some(t) = &mesh.uvs {
            [t[i].x, t[i].y].into_iter().for_each(&mut *f);
        }
    };
    match encoding {
        PlyEncoding::BinaryLittleEndian => {
            out.reserve(4 * floats_per_vertex * mesh.positions.len() + 13 * mesh.triangles.len());
            for i in 0..mesh.positions.len() {
                vertex(i, &mut |x| out.extend_from_slice(&x.to_le_bytes()));
            }
            for t in &mesh.triangles {
                out.push(3);
                for &i in t {
                    out.extend_from_slice(&i.to_le_bytes());
                }
            }
        }
        PlyEncoding::Ascii => {
            let mut s = String::new();
            for i in 0..mesh.positions.len() {
                let mut first = true;
                vertex(i, &mut |x| {
                    if !first {
                        s.push(' ');
                    }
                    first = false;
                    let _ = write!(s, "{x:?}");
                });
                s.push('\n');
            }
            for t in &mesh.triangles {
                let _ = writeln!(s, "3 {} {} {}", t[0], t[1], t[2]);
            }
            out.extend_from_slice(s.as_bytes());
        }
    }
    out
}
