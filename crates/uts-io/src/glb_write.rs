//! GLB (binary glTF 2.0) writing: one scene, one node, one mesh with one
//! `TRIANGLES` primitive. The binary chunk holds `POSITION` (float VEC3,
//! with the `min`/`max` the specification requires), `NORMAL` and
//! `TEXCOORD_0` when the mesh has them, and `uint32` indices, each in its
//! own 4-byte-aligned buffer view. The JSON chunk is padded with spaces and
//! the binary chunk with zeros to 4-byte multiples, as the container
//! requires. GLB lengths are `u32`, so meshes over 4 GiB are refused.

use serde_json::json;
use uts_mesh::Mesh;

use crate::WriteErrorKind;

const ARRAY_BUFFER: u32 = 34962;
const ELEMENT_ARRAY_BUFFER: u32 = 34963;
const FLOAT: u32 = 5126;
const UNSIGNED_INT: u32 = 5125;

/// Encodes a valid mesh as GLB.
pub(crate) fn encode(mesh: &Mesh) -> Result<Vec<u8>, WriteErrorKind> {
    let n = mesh.positions.len();
    let mut bin: Vec<u8> = Vec::new();
    let mut views = Vec::new();
    let mut accessors = Vec::new();
    let mut attributes = serde_json::Map::new();
    let mut push_view = |bin: &mut Vec<u8>, data: &[u8], target: u32| {
        let offset = bin.len();
        bin.extend_from_slice(data);
        views.push(json!({
            "buffer": 0, "byteOffset": offset, "byteLength": data.len(), "target": target
        }));
        views.len() - 1
    };
    let floats =
        |v: &mut dyn Iterator<Item = f32>| -> Vec<u8> { v.flat_map(|x| x.to_le_bytes()).collect() };

    let mut min = [f32::INFINITY; 3];
    let mut max = [f32::NEG_INFINITY; 3];
    for p in &mesh.positions {
        for a in 0..3 {
            min[a] = min[a].min(p[a]);
            max[a] = max[a].max(p[a]);
        }
    }
    let data = floats(&mut mesh.positions.iter().flat_map(|p| p.to_array()));
    let v = push_view(&mut bin, &data, ARRAY_BUFFER);
    accessors.push(json!({
        "bufferView": v, "componentType": FLOAT, "count": n, "type": "VEC3",
        "min": min, "max": max
    }));
    attributes.insert("POSITION".into(), json!(accessors.len() - 1));
    if let Some(normals) = &mesh.normals {
        let data = floats(&mut normals.iter().flat_map(|p| p.to_array()));
        let v = push_view(&mut bin, &data, ARRAY_BUFFER);
        accessors
            .push(json!({"bufferView": v, "componentType": FLOAT, "count": n, "type": "VEC3"}));
        attributes.insert("NORMAL".into(), json!(accessors.len() - 1));
    }
    if let Some(uvs) = &mesh.uvs {
        let data = floats(&mut uvs.iter().flat_map(|p| p.to_array()));
        let v = push_view(&mut bin, &data, ARRAY_BUFFER);
        accessors
            .push(json!({"bufferView": v, "componentType": FLOAT, "count": n, "type": "VEC2"}));
        attributes.insert("TEXCOORD_0".into(), json!(accessors.len() - 1));
    }
    let data: Vec<u8> = mesh
        .triangles
        .iter()
        .flat_map(|t| t.iter().flat_map(|i| i.to_le_bytes()))
        .collect();
    let v = push_view(&mut bin, &data, ELEMENT_ARRAY_BUFFER);
    accessors.push(json!({
        "bufferView": v, "componentType": UNSIGNED_INT, "count": 3 * mesh.triangles.len(),
        "type": "SCALAR"
    }));
    let indices = accessors.len() - 1;
    let doc = json!({
        "asset": {"version": "2.0", "generator": "uts"},
        "scene": 0,
        "scenes": [{"nodes": [0]}],
        "nodes": [{"mesh": 0}],
        "meshes": [{"primitives": [{"attributes": attributes, "indices": indices, "mode": 4}]}],
        "accessors": accessors,
        "bufferViews": views,
        "buffers": [{"byteLength": bin.len()}],
    });
    let mut json_bytes = serde_json::to_vec(&doc).map_err(|e| WriteErrorKind::TooLarge {
        format: "GLB",
        message: e.to_string(),
    })?;
    while json_bytes.len() % 4 != 0 {
        json_bytes.push(b' ');
    }
    while bin.len() % 4 != 0 {
        bin.push(0);
    }
    let total = 12 + 8 + json_bytes.len() as u64 + 8 + bin.len() as u64;
    if total > u32::MAX as u64 {
        return Err(WriteErrorKind::TooLarge {
            format: "GLB",
            message: format!("{total} bytes exceed the container's 4 GiB limit"),
        });
    }
    let mut out = Vec::with_capacity(total as usize);
    out.extend_from_slice(b"glTF");
    out.extend_from_slice(&2u32.to_le_bytes());
    out.extend_from_slice(&(total as u32).to_le_bytes());
    out.extend_from_slice(&(json_bytes.len() as u32).to_le_bytes());
    out.extend_from_slice(b"JSON");
    out.extend_from_slice(&json_bytes);
    out.extend_from_slice(&(bin.len() as u32).to_le_bytes());
    out.extend_from_slice(b"BIN\0");
    out.extend_from_slice(&bin);
    Ok(out)
}
