//! Wavefront OBJ writing: `v`, optional `vt` and `vn`, and `f` lines with
//! 1-based indices (`v/vt/vn` triples share one index per vertex, since a
//! [`Mesh`] has one index for all attributes). Coordinates are printed with
//! Rust's shortest round-trip `f32` formatting, so reading the file back
//! gives bit-identical positions.

use std::fmt::Write;

use uts_mesh::Mesh;

/// Encodes a valid mesh as OBJ text.
pub(crate) fn encode(mesh: &Mesh) -> Vec<u8> {
    let mut s = String::with_capacity(40 * mesh.positions.len() + 24 * mesh.triangles.len());
    s.push_str("# written by uts\n");
    let _ = writeln!(
        s,
        "# {} vertices, {} triangles",
        mesh.positions.len(),
        mesh.triangles.len()
    );
    for p in &mesh.positions {
        let _ = writeln!(s, "v {:?} {:?} {:?}", p.x, p.y, p.z);
    }
    if let Some(uvs) = &mesh.uvs {
        for t in uvs {
            let _ = writeln!(s, "vt {:?} {:?}", t.x, t.y);
        }
    }
    if let Some(ns) = &mesh.normals {
        for n in ns {
            let _ = writeln!(s, "vn {:?} {:?} {:?}", n.x, n.y, n.z);
        }
    }
    let (has_t, has_n) = (mesh.uvs.is_some(), mesh.normals.is_some());
    for t in &mesh.triangles {
        s.push('f');
        for &i in t {
            let i = i + 1;
            let _ = match (has_t, has_n) {
                (false, false) => write!(s, " {i}"),
                (true, false) => write!(s, " {i}/{i}"),
                (false, true) => write!(s, " {i}//{i}"),
                (true, true) => write!(s, " {i}/{i}/{i}"),
            };
        }
        s.push('\n');
    }
    s.into_bytes()
}
