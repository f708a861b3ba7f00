//! glTF 2.0 and GLB reading.
//!
//! The `gltf` crate parses and validates the JSON (or the GLB container)
//! and resolves buffers (embedded base64 `data:` URIs, the GLB binary
//! chunk, or files next to the `.gltf` when reading from a path). Accessor
//! data is then read here with explicit bounds checks (accessor inside its
//! buffer view, view inside its buffer), so a lying `count`, `byteOffset` or
//! `byteStride` is an error naming the accessor, never an out-of-bounds
//! read or an allocation the file cannot back. A GLB container's header and
//! chunk lengths are checked first, so a truncated GLB is reported with the
//! byte offset where data is missing.
//!
//! Geometry: every triangle primitive (modes `TRIANGLES`,
//! `TRIANGLE_STRIP`, `TRIANGLE_FAN`; points and lines are skipped) of
//! every node of the default scene, or of all scenes when the file names
//! no default, or of every mesh untransformed when there are no scenes.
//! Node transforms are composed from the root; positions are transformed
//! by the world matrix `M`, normals by the inverse-transpose of its 3x3 part
//! (then renormalised), and a mirroring transform (`det M < 0`) reverses the
//! triangles' corner order so they stay counter-clockwise. Normals and
//! `TEXCOORD_0` are kept when every primitive has them. Sparse accessors
//! and accessors without a buffer view are refused with a typed error.
//!
//! Limits: node graphs deeper than [`MAX_NODE_DEPTH`] or cyclic are refused
//! (the `gltf` crate does not check cycles); a scene that instantiates more
//! than [`MAX_TRIANGLES`] triangles or [`MAX_NODE_VISITS`] node visits is
//! refused, since instancing lets a
//! small file describe an unbounded mesh.

use std::path::Path;

use glam::{DMat3, DMat4, DVec3, Vec2, Vec3};
use gltf::accessor::{DataType, Dimensions};
use gltf::mesh::{Mode, Semantic};
use uts_mesh::Mesh;

use crate::error::{Location, ReadErrorKind};

/// Deepest node nesting accepted.
pub const MAX_NODE_DEPTH: usize = 256;
/// Most triangles one scene may instantiate (2^27).
pub const MAX_TRIANGLES: usize = 1 << 27;
/// Most node visits one scene may make (instancing through shared
/// children can make a small file describe exponentially many).
pub const MAX_NODE_VISITS: usize = 1 << 20;

fn err(message: impl Into<String>) -> ReadErrorKind {
    ReadErrorKind::Gltf {
        message: message.into(),
    }
}

/// Checks a GLB container's header and chunk lengths against the file.
fn check_glb(bytes: &[u8]) -> Result<(), ReadErrorKind> {
    let u32_at =
        |o: usize| u32::from_le_bytes([bytes[o], bytes[o + 1], bytes[o + 2], bytes[o + 3]]);
    if bytes.len() < 12 {
        return Err(ReadErrorKind::Truncated {
            at: Location::Byte(0),
            what: "the 12-byte GLB header".into(),
            needed: 12,
            available: bytes.len() as u64,
        });
    }
    let declared = u32_at(8) as u64;
    if declared > bytes.len() as u64 {
        return Err(ReadErrorKind::Truncated {
            at: Location::Byte(bytes.len() as u64),
            what: format!("the GLB container (its header declares {declared} bytes)"),
            needed: declared - bytes.len() as u64,
            available: 0,
        });
    }
    let end = declared as usize;
    let mut off = 12usize;
    let mut chunk = 0;
    while off < end {
        if end - off < 8 {
            return Err(ReadErrorKind::Truncated {
                at: Location::Byte(off as u64),
                what: format!("the header of GLB chunk {chunk}"),
                needed: 8,
                available: (end - off) as u64,
            });
        }
        let len = u32_at(off) as u64;
        let available = (end - off - 8) as u64;
        if len > available {
            return Err(ReadErrorKind::Truncated {
                at: Location::Byte(off as u64 + 8),
                what: format!("GLB chunk {chunk} (declared {len} bytes)"),
                needed: len,
                available,
            });
        }
        off += 8 + len as usize;
        chunk += 1;
    }
    if chunk == 0 {
        return Err(ReadErrorKind::Truncated {
            at: Location::Byte(12),
            what: "the GLB JSON chunk".into(),
            needed: 8,
            available: 0,
        });
    }
    Ok(())
}

/// The JSON text of a `.gltf` file or of a (length-checked) GLB's first
/// chunk.
fn json_part(bytes: &[u8]) -> &[u8] {
    if bytes.starts_with(b"glTF") && bytes.len() >= 20 {
        let len = u32::from_le_bytes([bytes[12], bytes[13], bytes[14], bytes[15]]) as usize;
        return bytes.get(20..20 + len).unwrap_or(&[]);
    }
    bytes
}

/// Refuses primitives whose attributes, indices or morph targets name an
/// accessor that does not exist. `gltf-json` 1.4 indexes the accessor list
/// with the `POSITION` index before checking it (a panic, found by the
/// mutation test in `tests/io.rs`), so this runs before it. Unparsable JSON
/// is left to the `gltf` parser, which reports it.
fn check_primitive_references(json: &[u8]) -> Result<(), ReadErrorKind> {
    // Lossy: serde_json skips unknown keys without checking their UTF-8,
    // so gltf-json accepts such text; the structure must be seen here too.
    let text = String::from_utf8_lossy(json);
    let Ok(v) = serde_json::from_str::<serde_json::Value>(&text) else {
        return Ok(());
    };
    let accessors = v["accessors"].as_array().map_or(0, Vec::len) as u64;
    let meshes = v["meshes"].as_array().map(Vec::as_slice).unwrap_or(&[]);
    for (mi, m) in meshes.iter().enumerate() {
        let prims = m["primitives"].as_array().map(Vec::as_slice).unwrap_or(&[]);
        for (pi, p) in prims.iter().enumerate() {
            let mut refs: Vec<(String, &serde_json::Value)> = Vec::new();
            let mut maps: Vec<&serde_json::Value> = vec![&p["attributes"]];
            maps.extend(p["targets"].as_array().into_iter().flatten());
            for map in maps {
                if let Some(o) = map.as_object() {
                    refs.extend(o.iter().map(|(k, x)| (k.clone(), x)));
                }
            }
            refs.push(("indices".into(), &p["indices"]));
            for (name, r) in refs {
                if let Some(i) = r.as_u64() {
                    if i >= accessors {
                        return Err(err(format!(
                            "mesh {mi} primitive {pi}: `{name}` refers to accessor {i}, but there are {accessors}"
                        )));
                    }
                }
            }
        }
    }
    Ok(())
}

/// Reads a glTF or GLB file; `base_dir` resolves external buffer URIs.
pub(crate) fn read(bytes: &[u8], base_dir: Option<&Path>) -> Result<Mesh, ReadErrorKind> {
    if bytes.starts_with(b"glTF") {
        check_glb(bytes)?;
    }
    check_primitive_references(json_part(bytes))?;
    let g = gltf::Gltf::from_slice(bytes).map_err(|e| err(format!("glTF parser: {e}")))?;
    let buffers = gltf::import_buffers(&g.document, base_dir, g.blob.clone())
        .map_err(|e| err(format!("glTF buffers: {e}")))?;
    let buffers: Vec<&[u8]> = buffers.iter().map(|d| d.0.as_slice()).collect();
    let doc = &g.document;
    let mut out = Out::default();
    let roots: Vec<gltf::Node> = match doc.default_scene() {
        Some(s) => s.nodes().collect(),
        None => doc.scenes().flat_map(|s| s.nodes()).collect(),
    };
    if doc.scenes().len() == 0 {
        for mesh in doc.meshes() {
            add_mesh(&mesh, DMat4::IDENTITY, &buffers, &mut out)?;
        }
    } else {
        // Depth-first with the path's nodes, to refuse cycles.
        let mut stack: Vec<(gltf::Node, DMat4, Vec<usize>)> = roots
            .into_iter()
            .rev()
            .map(|n| (n, DMat4::IDENTITY, Vec::new()))
            .collect();
        let mut visits = 0usize;
        while let Some((node, parent, mut path)) = stack.pop() {
            visits += 1;
            if visits > MAX_NODE_VISITS {
                return Err(err(format!(
                    "the scene visits more than {MAX_NODE_VISITS} nodes"
                )));
            }
            if path.contains(&node.index()) {
                return Err(err(format!(
                    "node {} is its own ancestor (a cycle)",
                    node.index()
                )));
            }
            if path.len() >= MAX_NODE_DEPTH {
                return Err(err(format!("nodes nest deeper than {MAX_NODE_DEPTH}")));
            }
            let local =
                DMat4::from_cols_array_2d(&node.transform().matrix().map(|c| c.map(f64::from)));
            let world = parent * local;
            if let Some(mesh) = node.mesh() {
                add_mesh(&mesh, world, &buffers, &mut out)?;
            }
            path.push(node.index());
            let children: Vec<gltf::Node> = node.children().collect();
            for c in children.into_iter().rev() {
                stack.push((c, world, path.clone()));
            }
        }
    }
    if out.mesh.triangles.is_empty() {
        return Err(ReadErrorKind::Empty);
    }
    let n = out.mesh.positions.len();
    if !out.all_normals || out.normals.len() != n {
        out.mesh.normals = None;
    } else {
        out.mesh.normals = Some(out.normals);
    }
    if !out.all_uvs || out.uvs.len() != n {
        out.mesh.uvs = None;
    } else {
        out.mesh.uvs = Some(out.uvs);
    }
    Ok(out.mesh)
}

struct Out {
    mesh: Mesh,
    normals: Vec<Vec3>,
    uvs: Vec<Vec2>,
    all_normals: bool,
    all_uvs: bool,
}

impl Default for Out {
    fn default() -> Self {
        Out {
            mesh: Mesh::default(),
            normals: Vec::new(),
            uvs: Vec::new(),
            all_normals: true,
            all_uvs: true,
        }
    }
}

fn add_mesh(
    mesh: &gltf::Mesh,
    world: DMat4,
    buffers: &[&[u8]],
    out: &mut Out,
) -> Result<(), ReadErrorKind> {
    let normal_matrix = DMat3::from_mat4(world).inverse().transpose();
    let flip = DMat3::from_mat4(world).determinant() < 0.0;
    for prim in mesh.primitives() {
        let path = format!("mesh {} primitive {}", mesh.index(), prim.index());
        let mode = prim.mode();
        if !matches!(
            mode,
            Mode::Triangles | Mode::TriangleStrip | Mode::TriangleFan
        ) {
            continue;
        }
        let pos_acc = prim
            .get(&Semantic::Positions)
            .ok_or_else(|| err(format!("{path}: has no POSITION attribute")))?;
        let positions = read_floats(&pos_acc, 3, buffers, &path)?;
        let vcount = positions.len() / 3;
        let indices: Vec<u32> = match prim.indices() {
            Some(acc) => read_indices(&acc, buffers, &path)?,
            None => (0..vcount as u32).collect(),
        };
        if let Some(&bad) = indices.iter().find(|&&i| i as usize >= vcount) {
            return Err(err(format!(
                "{path}: vertex index {bad} is out of range: the primitive has {vcount} vertices"
            )));
        }
        let mut tris: Vec<[u32; 3]> = Vec::new();
        match mode {
            Mode::Triangles => tris.extend(indices.chunks_exact(3).map(|c| [c[0], c[1], c[2]])),
            Mode::TriangleStrip => {
                for (k, w) in indices.windows(3).enumerate() {
                    tris.push(if k % 2 == 0 {
                        [w[0], w[1], w[2]]
                    } else {
                        [w[1], w[0], w[2]]
                    });
                }
            }
            _ => {
                for k in 1..indices.len().saturating_sub(1) {
                    tris.push([indices[0], indices[k], indices[k + 1]]);
                }
            }
        }
        if out.mesh.triangles.len() + tris.len() > MAX_TRIANGLES
            || out.mesh.positions.len() + vcount > u32::MAX as usize
        {
            return Err(err(format!(
                "the scene instantiates more than {MAX_TRIANGLES} triangles"
            )));
        }
        let base = out.mesh.positions.len() as u32;
        for (v, c) in positions.chunks_exact(3).enumerate() {
            let p = world.transform_point3(DVec3::new(c[0] as f64, c[1] as f64, c[2] as f64));
            let p = p.as_vec3();
            if !p.is_finite() {
                return Err(err(format!(
                    "{path} (accessor {}): vertex {v} has a non-finite coordinate",
                    pos_acc.index()
                )));
            }
            out.mesh.positions.push(p);
        }
        out.mesh.triangles.extend(tris.into_iter().map(|t| {
            let t = t.map(|i| i + base);
            if flip {
                [t[0], t[2], t[1]]
            } else {
                t
            }
        }));
        match prim.get(&Semantic::Normals) {
            Some(acc) if out.all_normals => {
                let n = read_floats(&acc, 3, buffers, &path)?;
                if n.len() != positions.len() {
                    return Err(err(format!(
                        "{path}: NORMAL count differs from POSITION count"
                    )));
                }
                out.normals.extend(n.chunks_exact(3).map(|c| {
                    let v = normal_matrix * DVec3::new(c[0] as f64, c[1] as f64, c[2] as f64);
                    v.normalize_or_zero().as_vec3()
                }));
            }
            _ => out.all_normals = false,
        }
        match prim.get(&Semantic::TexCoords(0)) {
            Some(acc) if out.all_uvs => {
                let t = read_floats(&acc, 2, buffers, &path)?;
                if t.len() / 2 != vcount {
                    return Err(err(format!(
                        "{path}: TEXCOORD_0 count differs from POSITION count"
                    )));
                }
                out.uvs
                    .extend(t.chunks_exact(2).map(|c| Vec2::new(c[0], c[1])));
            }
            _ => out.all_uvs = false,
        }
    }
    Ok(())
}

/// The bytes of an accessor's elements: `(data, stride, element size)`,
/// after checking that every element lies inside its view and buffer.
fn accessor_bytes<'b>(
    acc: &gltf::Accessor,
    buffers: &[&'b [u8]],
    path: &str,
) -> Result<(&'b [u8], usize), ReadErrorKind> {
    let who = format!("{path} accessor {}", acc.index());
    if acc.sparse().is_some() {
        return Err(err(format!("{who}: sparse accessors are not supported")));
    }
    let view = acc.view().ok_or_else(|| {
        err(format!(
            "{who}: an accessor without a bufferView is not supported"
        ))
    })?;
    let buf = buffers.get(view.buffer().index()).ok_or_else(|| {
        err(format!(
            "{who}: buffer {} is missing",
            view.buffer().index()
        ))
    })?;
    let view_end = view
        .offset()
        .checked_add(view.length())
        .filter(|&e| e <= buf.len())
        .ok_or_else(|| {
            err(format!(
                "{who}: bufferView {} (bytes {}..+{}) lies outside buffer {} of {} bytes",
                view.index(),
                view.offset(),
                view.length(),
                view.buffer().index(),
                buf.len()
            ))
        })?;
    let view_bytes = &buf[view.offset()..view_end];
    let elem = acc.size();
    let stride = view.stride().unwrap_or(elem);
    if stride < elem {
        return Err(err(format!(
            "{who}: byteStride {stride} is smaller than an element ({elem} bytes)"
        )));
    }
    let count = acc.count();
    if count == 0 {
        return Ok((&[], stride));
    }
    let end = (count - 1)
        .checked_mul(stride)
        .and_then(|x| x.checked_add(elem))
        .and_then(|x| x.checked_add(acc.offset()));
    match end {
        Some(end) if end <= view_bytes.len() => Ok((&view_bytes[acc.offset()..end], stride)),
        _ => Err(err(format!(
            "{who}: {count} elements of {elem} bytes (stride {stride}) from byte {} do not fit bufferView {} of {} bytes",
            acc.offset(),
            view.index(),
            view_bytes.len()
        ))),
    }
}

fn component(dt: DataType, normalized: bool, b: &[u8]) -> f32 {
    match dt {
        DataType::I8 => {
            let v = b[0] as i8 as f32;
            if normalized {
                (v / 127.0).max(-1.0)
            } else {
                v
            }
        }
        DataType::U8 => {
            let v = b[0] as f32;
            if normalized {
                v / 255.0
            } else {
                v
            }
        }
        DataType::I16 => {
            let v = i16::from_le_bytes([b[0], b[1]]) as f32;
            if normalized {
                (v / 32767.0).max(-1.0)
            } else {
                v
            }
        }
        DataType::U16 => {
            let v = u16::from_le_bytes([b[0], b[1]]) as f32;
            if normalized {
                v / 65535.0
            } else {
                v
            }
        }
        DataType::U32 => u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f32,
        DataType::F32 => f32::from_le_bytes([b[0], b[1], b[2], b[3]]),
    }
}

/// Reads a VEC`dims` accessor as flat `f32`.
fn read_floats(
    acc: &gltf::Accessor,
    dims: usize,
    buffers: &[&[u8]],
    path: &str,
) -> Result<Vec<f32>, ReadErrorKind> {
    let want = match dims {
        2 => Dimensions::Vec2,
        _ => Dimensions::Vec3,
    };
    if acc.dimensions() != want {
        return Err(err(format!(
            "{path} accessor {}: expected {want:?}, found {:?}",
            acc.index(),
            acc.dimensions()
        )));
    }
    let (data, stride) = accessor_bytes(acc, buffers, path)?;
    let dt = acc.data_type();
    let cs = dt.size();
    let count = acc.count();
    let mut out = Vec::with_capacity(count * dims);
    for e in 0..count {
        for c in 0..dims {
            let o = e * stride + c * cs;
            out.push(component(dt, acc.normalized(), &data[o..o + cs]));
        }
    }
    Ok(out)
}

fn read_indices(
    acc: &gltf::Accessor,
    buffers: &[&[u8]],
    path: &str,
) -> Result<Vec<u32>, ReadErrorKind> {
    let dt = acc.data_type();
    if acc.dimensions() != Dimensions::Scalar
        || !matches!(dt, DataType::U8 | DataType::U16 | DataType::U32)
    {
        return Err(err(format!(
            "{path} accessor {}: indices must be unsigned byte, short or int scalars",
            acc.index()
        )));
    }
    let (data, stride) = accessor_bytes(acc, buffers, path)?;
    let cs = dt.size();
    Ok((0..acc.count())
        .map(|e| {
            let b = &data[e * stride..e * stride + cs];
            match dt {
                DataType::U8 => b[0] as u32,
                DataType::U16 => u16::from_le_bytes([b[0], b[1]]) as u32,
                _ => u32::from_le_bytes([b[0], b[1], b[2], b[3]]),
            }
        })
        .collect())
}
