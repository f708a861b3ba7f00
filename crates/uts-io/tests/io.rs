//! Integration tests of uts-io: write → read roundtrips for every writable
//! format (fixed meshes and proptest meshes), glTF node transforms, every
//! truncated prefix of binary files, and a bounded random-bytes / mutation
//! smoke test of every reader (the stable-toolchain stand-in for the
//! `fuzz/` targets): no input may panic.

use std::path::Path;

use glam::{Vec2, Vec3};
use proptest::prelude::*;
use uts_io::{
    encode_mesh, read_mesh, read_mesh_from, write_mesh, write_mesh_with, Format, PlyEncoding,
    ReadErrorKind, WriteOptions,
};
use uts_mesh::{procedural, Mesh};

fn with_uvs(mut m: Mesh) -> Mesh {
    m.uvs = Some(
        m.positions
            .iter()
            .map(|p| Vec2::new(p.x * 0.5 + 0.25, p.y * 0.25))
            .collect(),
    );
    m
}

fn samples() -> Vec<Mesh> {
    vec![
        procedural::icosphere(2),
        procedural::cube(),
        procedural::cube_split_normals(),
        with_uvs(procedural::torus(1.0, 0.25, 12, 8)),
        procedural::grid(3, 2, 0.5),
    ]
}

/// Equal corner by corner: OBJ readers renumber vertices in order of first
/// use, so only what each triangle corner sees is compared.
fn same_corners(a: &Mesh, b: &Mesh, normal_tol: f32) {
    assert_eq!(a.triangles.len(), b.triangles.len());
    assert_eq!(a.normals.is_some(), b.normals.is_some());
    assert_eq!(a.uvs.is_some(), b.uvs.is_some());
    for (ta, tb) in a.triangles.iter().zip(&b.triangles) {
        for k in 0..3 {
            let (i, j) = (ta[k] as usize, tb[k] as usize);
            assert_eq!(a.positions[i], b.positions[j]);
            if let (Some(na), Some(nb)) = (&a.normals, &b.normals) {
                assert!((na[i] - nb[j]).abs().max_element() <= normal_tol);
            }
            if let (Some(ua), Some(ub)) = (&a.uvs, &b.uvs) {
                assert_eq!(ua[i], ub[j]);
            }
        }
    }
}

#[test]
fn every_writable_format_roundtrips() {
    let dir = tempfile::tempdir().unwrap();
    for (k, m) in samples().into_iter().enumerate() {
        for (name, opts) in [
            ("bin.ply", WriteOptions::default()),
            (
                "ascii.ply",
                WriteOptions::default().with_ply_encoding(PlyEncoding::Ascii),
            ),
            ("m.obj", WriteOptions::default()),
            ("m.glb", WriteOptions::default()),
        ] {
            let p = dir.path().join(format!("{k}-{name}"));
            write_mesh_with(&p, &m, &opts).unwrap();
            let back = read_mesh(&p).unwrap();
            match name {
                "m.obj" => same_corners(&m, &back, 0.0),
                // GLB normals are renormalised on reading (node transforms).
                "m.glb" => {
                    assert_eq!(back.positions, m.positions);
                    assert_eq!(back.triangles, m.triangles);
                    same_corners(&m, &back, 1e-6);
                }
                _ => assert_eq!(back, m, "{name}"),
            }
        }
    }
}

#[test]
fn writes_are_atomic_and_refuse_bad_meshes() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("m.ply");
    write_mesh(&p, &procedural::cube()).unwrap();
    let before = std::fs::read(&p).unwrap();
    let mut bad = procedural::cube();
    bad.triangles.push([0, 1, 99]);
    assert!(write_mesh(&p, &bad).is_err());
    assert_eq!(std::fs::read(&p).unwrap(), before, "old file untouched");
    assert_eq!(
        std::fs::read_dir(dir.path()).unwrap().count(),
        1,
        "no temp left"
    );
    let e = write_mesh(&dir.path().join("m.stl"), &procedural::cube()).unwrap_err();
    assert!(e.to_string().contains("not supported"), "{e}");
    let e = write_mesh(&dir.path().join("m.xyz"), &procedural::cube()).unwrap_err();
    assert!(e.to_string().contains("output format"), "{e}");
}

#[test]
fn format_is_sniffed_when_the_extension_is_unknown() {
    let dir = tempfile::tempdir().unwrap();
    let m = procedural::icosahedron();
    for (ext, f) in [
        ("ply", Format::Ply),
        ("obj", Format::Obj),
        ("glb", Format::Glb),
    ] {
        let bytes = encode_mesh(&m, f, &WriteOptions::default()).unwrap();
        let p = dir.path().join(format!("mesh-{ext}.dat"));
        std::fs::write(&p, &bytes).unwrap();
        let (back, format) = uts_io::read_mesh_detect(&p).unwrap();
        assert_eq!(format, f);
        assert_eq!(back.triangles.len(), 20);
    }
    let p = dir.path().join("noise.dat");
    std::fs::write(&p, [0xffu8; 16]).unwrap();
    assert!(matches!(
        read_mesh(&p).unwrap_err().kind,
        ReadErrorKind::UnknownFormat
    ));
}

/// A one-triangle glTF whose node has matrix `m` (column-major), with
/// normals +z.
fn gltf_with_matrix(m: [f32; 16]) -> Vec<u8> {
    let mut bin = Vec::new();
    for p in [[0f32, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]] {
        for c in p {
            bin.extend(c.to_le_bytes());
        }
    }
    for _ in 0..3 {
        for c in [0f32, 0.0, 1.0] {
            bin.extend(c.to_le_bytes());
        }
    }
    let b64 = base64_encode(&bin);
    format!(
        r#"{{"asset":{{"version":"2.0"}},"scene":0,"scenes":[{{"nodes":[0]}}],
        "nodes":[{{"children":[1],"matrix":{m:?}}},{{"mesh":0}}],
        "meshes":[{{"primitives":[{{"attributes":{{"POSITION":0,"NORMAL":1}}}}]}}],
        "accessors":[{{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3","min":[0,0,0],"max":[1,1,0]}},
                     {{"bufferView":0,"byteOffset":36,"componentType":5126,"count":3,"type":"VEC3"}}],
        "bufferViews":[{{"buffer":0,"byteLength":72}}],
        "buffers":[{{"byteLength":72,"uri":"data:application/octet-stream;base64,{b64}"}}]}}"#
    )
    .into_bytes()
}

fn base64_encode(b: &[u8]) -> String {
    const A: &[u8] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut s = String::new();
    for c in b.chunks(3) {
        let n = (c[0] as u32) << 16
            | (*c.get(1).unwrap_or(&0) as u32) << 8
            | *c.get(2).unwrap_or(&0) as u32;
        for k in 0..4 {
            if k <= c.len() {
                s.push(A[(n >> (18 - 6 * k) & 63) as usize] as char);
            } else {
                s.push('=');
            }
        }
    }
    s
}

#[test]
fn gltf_node_transforms_apply_to_positions_normals_and_winding() {
    // Non-uniform scale (2, 1, 4) and translation (10, 0, 0).
    let m = [
        2.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 4.0, 0.0, 10.0, 0.0, 0.0, 1.0,
    ];
    let mesh = read_mesh_from(&gltf_with_matrix(m), Format::Gltf).unwrap();
    assert_eq!(mesh.positions[1], Vec3::new(12.0, 0.0, 0.0));
    assert_eq!(mesh.normals.as_ref().unwrap()[0], Vec3::Z);
    assert_eq!(mesh.triangles, vec![[0, 1, 2]]);
    // A shear in x by z: the inverse-transpose keeps the normal
    // perpendicular to the transformed triangle, which the matrix itself
    // would not.
    let shear = [
        1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0,
    ];
    let src = gltf_with_matrix(shear);
    let mesh = read_mesh_from(&src, Format::Gltf).unwrap();
    let [a, b, c] = mesh.corners(0);
    let face_normal = (b - a).cross(c - a).normalize();
    let n = mesh.normals.as_ref().unwrap()[0];
    assert!((n - face_normal).length() < 1e-6, "{n} vs {face_normal}");
    // Mirror in x: winding is reversed so the triangle still faces its normal.
    let mirror = [
        -1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0,
    ];
    let mesh = read_mesh_from(&gltf_with_matrix(mirror), Format::Gltf).unwrap();
    let [a, b, c] = mesh.corners(0);
    let face_normal = (b - a).cross(c - a).normalize();
    assert!((mesh.normals.as_ref().unwrap()[0] - face_normal).length() < 1e-6);
}

#[test]
fn every_prefix_of_a_binary_file_is_an_error() {
    let m = procedural::icosahedron();
    for f in [Format::Ply, Format::Glb] {
        let full = encode_mesh(&m, f, &WriteOptions::default()).unwrap();
        assert!(read_mesh_from(&full, f).is_ok());
        for cut in 0..full.len() {
            let e = read_mesh_from(&full[..cut], f).unwrap_err();
            assert!(
                !matches!(e.kind, ReadErrorKind::ParserPanicked { .. }),
                "{f:?} prefix {cut}: {e}"
            );
        }
    }
}

fn valid_inputs() -> Vec<(Format, Vec<u8>)> {
    let m = with_uvs(procedural::cube_split_normals());
    let o = WriteOptions::default();
    let mut stl = vec![0u8; 80];
    stl.extend(2u32.to_le_bytes());
    for t in [
        [Vec3::ZERO, Vec3::X, Vec3::Y],
        [Vec3::X, Vec3::ONE, Vec3::Y],
    ] {
        stl.extend([0u8; 12]);
        t.iter().for_each(|p| {
            p.to_array()
                .iter()
                .for_each(|c| stl.extend(c.to_le_bytes()))
        });
        stl.extend([0u8; 2]);
    }
    let strips = b"ply\nformat binary_little_endian 1.0\nelement vertex 4\nproperty float x\n\
        property float y\nproperty float z\nelement tristrips 1\nproperty list int int vertex_indices\n\
        end_header\n"
        .to_vec();
    let mut strips = strips;
    for p in [
        [0f32, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [1.0, 1.0, 0.0],
    ] {
        p.iter().for_each(|c| strips.extend(c.to_le_bytes()));
    }
    strips.extend(6i32.to_le_bytes());
    for i in [0i32, 1, 2, 3, -1, 0] {
        strips.extend(i.to_le_bytes());
    }
    vec![
        (Format::Ply, encode_mesh(&m, Format::Ply, &o).unwrap()),
        (
            Format::Ply,
            encode_mesh(&m, Format::Ply, &o.with_ply_encoding(PlyEncoding::Ascii)).unwrap(),
        ),
        (Format::Ply, strips),
        (Format::Obj, encode_mesh(&m, Format::Obj, &o).unwrap()),
        (Format::Glb, encode_mesh(&m, Format::Glb, &o).unwrap()),
        (Format::Gltf, gltf_with_matrix([1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0])),
        (Format::Stl, stl),
        (
            Format::Stl,
            b"solid a\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\nendloop\nendfacet\nendsolid a\n".to_vec(),
        ),
    ]
}

fn assert_no_panic(bytes: &[u8], f: Format) {
    if let Err(e) = read_mesh_from(bytes, f) {
        assert!(
            !matches!(e.kind, ReadErrorKind::ParserPanicked { .. }),
            "{f:?}: a parser panicked: {e}"
        );
        assert!(e.to_string().starts_with("<memory>: "), "{e}");
    }
}

#[test]
fn valid_inputs_read() {
    for (f, b) in valid_inputs() {
        read_mesh_from(&b, f).unwrap_or_else(|e| panic!("{f:?}: {e}"));
    }
}

// 256 cases each by default; `PROPTEST_CASES=N` runs more.
proptest! {
    /// Binary PLY keeps every bit of positions, normals, uvs and indices.
    #[test]
    fn ply_binary_roundtrip_is_exact(
        pos in proptest::collection::vec(proptest::array::uniform3(proptest::num::f32::NORMAL | proptest::num::f32::ZERO | proptest::num::f32::SUBNORMAL), 3..40),
        tri_seed in proptest::collection::vec(proptest::array::uniform3(any::<u32>()), 1..60),
        normals in any::<bool>(),
        uvs in any::<bool>(),
        ascii in any::<bool>(),
    ) {
        let n = pos.len() as u32;
        let mut m = Mesh::new(
            pos.iter().map(|p| Vec3::from_array(*p)).collect(),
            tri_seed.iter().map(|t| t.map(|i| i % n)).collect(),
        );
        if normals {
            m.normals = Some(m.positions.iter().map(|p| p.normalize_or_zero()).collect());
        }
        if uvs {
            m.uvs = Some(m.positions.iter().map(|p| Vec2::new(p.x, p.z)).collect());
        }
        let enc = if ascii { PlyEncoding::Ascii } else { PlyEncoding::BinaryLittleEndian };
        let bytes = encode_mesh(&m, Format::Ply, &WriteOptions::default().with_ply_encoding(enc)).unwrap();
        let back = read_mesh_from(&bytes, Format::Ply).unwrap();
        prop_assert_eq!(back.triangles, m.triangles);
        let bits = |v: &[Vec3]| v.iter().map(|p| p.to_array().map(f32::to_bits)).collect::<Vec<_>>();
        prop_assert_eq!(bits(&back.positions), bits(&m.positions));
        prop_assert_eq!(back.normals.map(|v| bits(&v)), m.normals.map(|v| bits(&v)));
        prop_assert_eq!(back.uvs, m.uvs);
    }

    /// Random bytes never panic any reader.
    #[test]
    fn random_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..512), k in 0usize..5) {
        let f = [Format::Ply, Format::Obj, Format::Stl, Format::Gltf, Format::Glb][k];
        assert_no_panic(&bytes, f);
        // With the right magic, so the parsers get past their first check.
        let mut with_magic = match f {
            Format::Ply => b"ply\nformat binary_little_endian 1.0\n".to_vec(),
            Format::Glb => b"glTF\x02\0\0\0".to_vec(),
            Format::Obj => b"v 0 0 0\nf ".to_vec(),
            Format::Stl => b"solid x\n".to_vec(),
            Format::Gltf => b"{\"asset\":{\"version\":\"2.0\"},".to_vec(),
        };
        with_magic.extend_from_slice(&bytes);
        assert_no_panic(&with_magic, f);
    }

    /// Valid files with random byte edits, insertions and truncations never
    /// panic any reader.
    #[test]
    fn mutated_valid_files_never_panic(
        which in 0usize..8,
        edits in proptest::collection::vec((any::<prop::sample::Index>(), any::<u8>(), 0u8..3), 1..8),
        cut in any::<prop::sample::Index>(),
    ) {
        let inputs = valid_inputs();
        let (f, mut b) = inputs[which % inputs.len()].clone();
        for (at, byte, op) in edits {
            let i = at.index(b.len());
            match op {
                0 => b[i] = byte,
                1 => b.insert(i, byte),
                _ => { b.remove(i); }
            }
            if b.is_empty() { break; }
        }
        let keep = cut.index(b.len() + 1);
        assert_no_panic(&b, f);
        assert_no_panic(&b[..keep.max(b.len() / 2)], f);
    }
}

#[test]
fn reading_a_missing_file_names_it() {
    let e = read_mesh(Path::new("/nonexistent/dir/m.ply")).unwrap_err();
    assert!(e.to_string().contains("/nonexistent/dir/m.ply"), "{e}");
    assert!(matches!(e.kind, ReadErrorKind::Io(_)));
}

/// Found by `mutated_valid_files_never_panic`: a GLB whose `accessors` key
/// is mangled and which has a non-UTF-8 byte in an ignored key made
/// gltf-json 1.4 index an empty accessor list (a panic). It must be a
/// typed error.
#[test]
fn regression_gltf_json_position_accessor_out_of_range() {
    let inputs = valid_inputs();
    let (f, mut b) = inputs[4].clone();
    let json = String::from_utf8_lossy(&b).to_string();
    let at = |needle: &str| json.find(needle).unwrap();
    let (a, t) = (at("\"accessors\""), at("\"type\""));
    b.remove(a + 1); // "ccessors"
    b[t] = 0x80; // invalid UTF-8 inside an ignored key
    b.insert(t + 1, b' '); // keep the chunk length
    let e = read_mesh_from(&b, f).unwrap_err();
    assert!(
        e.to_string()
            .contains("refers to accessor 1, but there are 0"),
        "{e}"
    );
}
