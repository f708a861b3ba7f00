//! End-to-end tests of `uts info` on mesh files.
//!
//! - The shared models (`UTS_TEST_DATA`): counts, topology and closedness
//!   against figures computed independently by
//!   `scripts/verify_shared_counts.py` (trimesh with `process=False`, exact
//!   welding with numpy, igea's strips decoded with numpy and cross-checked
//!   with pymeshlab). Conventions: `vertices` is the count as uts stores it
//!   (OBJ: one vertex per distinct `v/vt/vn` corner triple; PLY: the vertex
//!   element; glTF: the accessors), `welded_vertices` the distinct positions,
//!   and all topology is measured after exact welding. Components count
//!   triangles joined through any shared edge, non-manifold ones included
//!   (trimesh's face adjacency leaves those out: it finds 4 for suzanne).
//! - A corpus of malformed files generated here, each expecting exit code 2
//!   and a message that names the file, the line or byte, and the problem.

mod support;

use std::path::{Path, PathBuf};

use serde_json::Value;
use support::{code, stderr, stdout, uts};

/// Figures from `scripts/verify_shared_counts.py`:
/// (file, vertices, triangles, welded vertices, edges, boundary edges,
/// non-manifold edges, components, closed, Euler characteristic, area m^2).
type Expected = (
    &'static str,
    u64,
    u64,
    u64,
    u64,
    u64,
    u64,
    u64,
    bool,
    i64,
    f64,
);

const SHARED: [Expected; 7] = [
    (
        "stanford-bunny.obj",
        34834,
        69451,
        34834,
        104288,
        223,
        0,
        1,
        false,
        -3,
        0.0571287861641911,
    ),
    (
        "spot.obj",
        3225,
        5856,
        2930,
        8784,
        0,
        0,
        1,
        true,
        2,
        5.7095188048365175,
    ),
    (
        "fandisk.obj",
        6475,
        12946,
        6475,
        19419,
        0,
        0,
        1,
        true,
        2,
        60.66910741528039,
    ),
    (
        "teapot.obj",
        3644,
        6320,
        3241,
        9560,
        160,
        0,
        4,
        false,
        1,
        52.66079027380745,
    ),
    (
        "suzanne.obj",
        507,
        968,
        505,
        1472,
        42,
        1,
        3,
        false,
        1,
        12.468537518714054,
    ),
    (
        "igea.ply",
        134345,
        268686,
        134345,
        403029,
        0,
        0,
        1,
        true,
        2,
        0.02350281925383672,
    ),
    ("box-khronos.gltf", 24, 12, 8, 18, 0, 0, 1, true, 2, 6.0),
];

fn info_json(path: &Path) -> Value {
    let o = uts(&["info", path.to_str().unwrap(), "--json"]);
    assert_eq!(code(&o), 0, "{}: {}", path.display(), stderr(&o));
    serde_json::from_str(&stdout(&o)).expect("one JSON object on stdout")
}

fn check_shared(name: &str) {
    let Some(dir) = support::test_data(&format!("info_{name}")) else {
        return;
    };
    let e = SHARED.iter().find(|e| e.0 == name).unwrap();
    let j = info_json(&dir.join(name));
    let u = |k: &str| {
        j[k].as_u64()
            .unwrap_or_else(|| panic!("{name}: no {k} in {j}"))
    };
    assert_eq!(j["kind"], "mesh");
    assert_eq!(u("vertices"), e.1, "{name} vertices");
    assert_eq!(u("triangles"), e.2, "{name} triangles");
    assert_eq!(u("welded_vertices"), e.3, "{name} welded vertices");
    assert_eq!(u("edges"), e.4, "{name} edges");
    assert_eq!(u("boundary_edges"), e.5, "{name} boundary edges");
    assert_eq!(u("non_manifold_edges"), e.6, "{name} non-manifold edges");
    assert_eq!(u("components"), e.7, "{name} components");
    assert_eq!(j["closed"], e.8, "{name} closed");
    assert_eq!(j["topology"]["euler_characteristic"], e.9, "{name} Euler");
    let area = j["area_m2"].as_f64().unwrap();
    assert!(
        (area - e.10).abs() <= 1e-9 * e.10,
        "{name} area {area} vs {}",
        e.10
    );
    for k in ["min_m", "mean_m", "max_m"] {
        assert!(
            j["edge_length"][k].as_f64().unwrap() > 0.0,
            "{name} edge {k}"
        );
    }
}

#[test]
fn shared_bunny() {
    check_shared("stanford-bunny.obj");
}
#[test]
fn shared_spot() {
    check_shared("spot.obj");
}
#[test]
fn shared_fandisk() {
    check_shared("fandisk.obj");
}
#[test]
fn shared_teapot() {
    check_shared("teapot.obj");
}
#[test]
fn shared_suzanne() {
    check_shared("suzanne.obj");
}
#[test]
fn shared_igea_tristrips() {
    check_shared("igea.ply");
}
#[test]
fn shared_box_gltf_with_node_matrix() {
    check_shared("box-khronos.gltf");
    let Some(dir) = support::test_data("info_box_bounds") else {
        return;
    };
    let j = info_json(&dir.join("box-khronos.gltf"));
    assert_eq!(j["bounds"]["min_m"], serde_json::json!([-0.5, -0.5, -0.5]));
    assert_eq!(j["has_normals"], true);
}

#[test]
fn text_output_names_the_measures() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("cube.ply");
    uts_io::write_mesh(&p, &uts_mesh::procedural::cube_split_normals()).unwrap();
    let o = uts(&["info", p.to_str().unwrap()]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let s = stdout(&o);
    for needle in [
        "PLY mesh",
        "24 vertices (8 distinct positions), 12 triangles, 18 edges",
        "area: 2.4",
        "0 boundary edges",
        "closed, genus 0",
    ] {
        assert!(s.contains(needle), "missing `{needle}` in:\n{s}");
    }
    let o = uts(&["info", "--help"]);
    assert!(stdout(&o).contains("Examples:"));
}

// ---------------------------------------------------------------------------
// Malformed inputs.

fn write(dir: &Path, name: &str, bytes: &[u8]) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, bytes).unwrap();
    p
}

/// Runs `uts info` on `path`, expecting exit code 2 and every needle in
/// the message, which must start with the file's name.
fn rejects(path: &Path, needles: &[&str]) {
    let o = uts(&["info", path.to_str().unwrap()]);
    let err = stderr(&o);
    assert_eq!(code(&o), 2, "{}: exit {} {err}", path.display(), code(&o));
    assert!(!err.contains("internal error"), "a panic: {err}");
    assert!(
        err.contains(&format!("uts: {}: ", path.display())),
        "names the file: {err}"
    );
    for n in needles {
        assert!(
            err.contains(n),
            "{}: missing `{n}` in: {err}",
            path.display()
        );
    }
}

const TRI_OBJ: &str = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";

fn ply_head(format: &str, vertices: u64, faces: u64) -> String {
    format!(
        "ply\nformat {format} 1.0\nelement vertex {vertices}\nproperty float x\nproperty float y\n\
         property float z\nelement face {faces}\nproperty list uchar int vertex_indices\nend_header\n"
    )
}

fn binary_ply(indices: [i32; 3]) -> Vec<u8> {
    let mut b = ply_head("binary_little_endian", 3, 1).into_bytes();
    for c in [0f32, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0] {
        b.extend(c.to_le_bytes());
    }
    b.push(3);
    for i in indices {
        b.extend(i.to_le_bytes());
    }
    b
}

fn binary_stl(n_declared: u32, corners: &[[f32; 3]]) -> Vec<u8> {
    let mut b = vec![b' '; 80];
    b.extend(n_declared.to_le_bytes());
    for t in corners.chunks(3) {
        b.extend([0u8; 12]);
        for p in t {
            p.iter().for_each(|c| b.extend(c.to_le_bytes()));
        }
        b.extend([0u8; 2]);
    }
    b
}

#[test]
fn malformed_text_files_name_the_line() {
    let d = tempfile::tempdir().unwrap();
    let d = d.path();
    rejects(
        &write(d, "nan.obj", b"v 0 0 0\nv nan 1 0\nv 0 1 0\nf 1 2 3\n"),
        &["line 2: vertex 1 has a non-finite coordinate (NaN)"],
    );
    rejects(
        &write(d, "inf.obj", b"v 0 0 0\nv 1 0 0\nv 0 inf 0\nf 1 2 3\n"),
        &["line 3: vertex 2 has a non-finite coordinate (inf)"],
    );
    rejects(
        &write(d, "word.obj", b"v 0 0 0\nv 1 one 0\nv 0 1 0\nf 1 2 3\n"),
        &["line 2: `one` is not a number (expected a vertex coordinate)"],
    );
    rejects(
        &write(d, "range.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n"),
        &["line 4: vertex index 9 is out of range: there are 3 vertices"],
    );
    rejects(
        &write(d, "empty.obj", b"# only vertices\nv 0 0 0\nv 1 0 0\n"),
        &["holds no triangles"],
    );
    let ascii = format!("{}0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n", ply_head("ascii", 3, 1));
    rejects(
        &write(
            d,
            "nan.ply",
            ascii.replace("1 0 0\n", "1 NaN 0\n").as_bytes(),
        ),
        &["line 11: vertex 1 has a non-finite coordinate (NaN)"],
    );
    rejects(
        &write(
            d,
            "word.ply",
            ascii.replace("1 0 0\n", "1 0 zero\n").as_bytes(),
        ),
        &["line 11: `zero` is not a number"],
    );
    rejects(
        &write(
            d,
            "range.ply",
            ascii.replace("3 0 1 2", "3 0 1 5").as_bytes(),
        ),
        &["line 13: vertex index 5 is out of range: there are 3 vertices"],
    );
    rejects(
        &write(
            d,
            "short.ply",
            ascii.replace("3 0 1 2\n", "3 0 1\n").as_bytes(),
        ),
        &["the file ends before"],
    );
    let stl = "solid a\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\n\
               endloop\nendfacet\nendsolid a\n";
    rejects(
        &write(
            d,
            "word.stl",
            stl.replace("vertex 1 0 0", "vertex 1 O 0").as_bytes(),
        ),
        &["line 5: `O` is not a number"],
    );
    rejects(
        &write(
            d,
            "nan.stl",
            stl.replace("vertex 0 1 0", "vertex 0 1 nan").as_bytes(),
        ),
        &["line 6: vertex 2 has a non-finite coordinate"],
    );
}

#[test]
fn malformed_ply_headers_are_typed_errors() {
    let d = tempfile::tempdir().unwrap();
    let d = d.path();
    let head = ply_head("ascii", 3, 1).replace("property float z", "property float128 z");
    rejects(
        &write(d, "type.ply", format!("{head}0 0 0\n").as_bytes()),
        &["line 6: unknown PLY property type `float128`"],
    );
    let head = ply_head("binary_middle_endian", 3, 1);
    rejects(
        &write(d, "format.ply", head.as_bytes()),
        &["line 2: unknown PLY format `binary_middle_endian`"],
    );
    let head = ply_head("ascii", 3, 1).replace("property float y\n", "");
    rejects(
        &write(
            d,
            "noy.ply",
            format!("{head}0 0\n1 0\n0 1\n3 0 1 2\n").as_bytes(),
        ),
        &["needs properties x, y and z"],
    );
    rejects(&write(d, "empty.ply", b""), &["line 1", "end_header"]);
    // Ten to the twelfth vertices in a file of about 200 bytes: refused from
    // the header, before anything is allocated.
    let mut huge = ply_head("binary_little_endian", 1_000_000_000_000, 1).into_bytes();
    huge.extend([0u8; 40]);
    rejects(
        &write(d, "huge.ply", &huge),
        &[
            "line 3: the header declares 1000000000000 `vertex` elements",
            "only 40 bytes after the header",
        ],
    );
}

/// A header promising 600 MB of vertices in a small file, read under a
/// 300 MB address-space limit: reserving the declared size would abort
/// the process (exit 134), the size check exits with 2.
#[cfg(target_os = "linux")]
#[test]
fn declared_counts_are_not_allocated() {
    let d = tempfile::tempdir().unwrap();
    let mut b = ply_head("binary_little_endian", 50_000_000, 0).into_bytes();
    b.extend(vec![0u8; 4096]);
    let p = write(d.path(), "big.ply", &b);
    let o = std::process::Command::new("sh")
        .arg("-c")
        .arg("ulimit -v 300000 && exec \"$0\" info \"$1\"")
        .arg(support::uts_bin())
        .arg(&p)
        .output()
        .unwrap();
    assert_eq!(code(&o), 2, "{}", stderr(&o));
    assert!(
        stderr(&o).contains("declares 50000000 `vertex` elements"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn malformed_binary_files_name_the_byte() {
    let d = tempfile::tempdir().unwrap();
    let d = d.path();
    let ok = binary_ply([0, 1, 2]);
    let head_len = ok.len() - 36 - 13;
    rejects(
        &write(d, "range_bin.ply", &binary_ply([0, 1, 7])),
        &[&format!(
            "byte {}: vertex index 7 is out of range",
            head_len + 36
        )],
    );
    rejects(
        &write(d, "negative_bin.ply", &binary_ply([0, -1, 2])),
        &["vertex index -1 is out of range"],
    );
    rejects(
        &write(d, "truncated_bin.ply", &ok[..ok.len() - 6]),
        &[&format!("byte {}: the file is truncated", ok.len() - 8)],
    );
    rejects(
        &write(d, "truncated_vertices.ply", &ok[..head_len + 20]),
        &["line 3: the header declares 3 `vertex` elements, which need at least 36 bytes"],
    );
    let mut nan = ok.clone();
    nan[head_len + 16..head_len + 20].copy_from_slice(&f32::NAN.to_le_bytes());
    rejects(
        &write(d, "nan_bin.ply", &nan),
        &[&format!(
            "byte {}: vertex 1 has a non-finite coordinate",
            head_len + 12
        )],
    );
    let tri = [[0f32, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
    let stl = binary_stl(3, &[tri, tri].concat());
    rejects(
        &write(d, "truncated.stl", &stl),
        &["byte 184: the file is truncated: reading triangle 3 of the 3 the header declares"],
    );
    rejects(
        &write(d, "zero.stl", &binary_stl(0, &[])),
        &["holds no triangles"],
    );
    let mut nan_stl = binary_stl(1, &tri);
    nan_stl[84 + 12 + 12..84 + 12 + 16].copy_from_slice(&f32::INFINITY.to_le_bytes());
    rejects(
        &write(d, "nan.stl", &nan_stl),
        &["byte 108: vertex 1 has a non-finite coordinate (inf)"],
    );
    let glb = uts_io::encode_mesh(
        &uts_mesh::procedural::icosahedron(),
        uts_io::Format::Glb,
        &uts_io::WriteOptions::default(),
    )
    .unwrap();
    rejects(
        &write(d, "truncated.glb", &glb[..glb.len() - 100]),
        &["the file is truncated", "GLB container"],
    );
    rejects(
        &write(d, "tiny.glb", &glb[..7]),
        &["byte 0: the file is truncated", "12-byte GLB header"],
    );
}

fn gltf_doc(accessors: &str, extra_nodes: &str) -> String {
    // One triangle: 3 float VEC3 positions (36 bytes), 3 u16 indices.
    let b64 = "AAAAAAAAAAAAAAAAAACAPwAAAAAAAAAAAAAAAAAAgD8AAAAAAAABAAIAAAA=";
    format!(
        r#"{{"asset":{{"version":"2.0"}},"scene":0,"scenes":[{{"nodes":[0]}}],
        "nodes":[{{"mesh":0{extra_nodes}}}],
        "meshes":[{{"primitives":[{{"attributes":{{"POSITION":0}},"indices":1}}]}}],
        "accessors":[{accessors}],
        "bufferViews":[{{"buffer":0,"byteLength":36}},{{"buffer":0,"byteOffset":36,"byteLength":6}}],
        "buffers":[{{"byteLength":44,"uri":"data:application/octet-stream;base64,{b64}"}}]}}"#
    )
}

const POS: &str =
    r#"{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3","min":[0,0,0],"max":[1,1,0]}"#;
const IDX: &str = r#"{"bufferView":1,"componentType":5123,"count":3,"type":"SCALAR"}"#;

#[test]
fn malformed_gltf_names_the_element() {
    let d = tempfile::tempdir().unwrap();
    let d = d.path();
    let ok = write(
        d,
        "ok.gltf",
        gltf_doc(&format!("{POS},{IDX}"), "").as_bytes(),
    );
    assert_eq!(info_json(&ok)["triangles"], 1);
    let lying = POS.replace("\"count\":3", "\"count\":4000000");
    rejects(
        &write(
            d,
            "count.gltf",
            gltf_doc(&format!("{lying},{IDX}"), "").as_bytes(),
        ),
        &["mesh 0 primitive 0 accessor 0", "do not fit bufferView 0"],
    );
    let b64_bad_index = "AAAAAAAAAAAAAAAAAACAPwAAAAAAAAAAAAAAAAAAgD8AAAAAAAABAAkAAAA=";
    let doc = gltf_doc(&format!("{POS},{IDX}"), "").replace(
        "AAAAAAAAAAAAAAAAAACAPwAAAAAAAAAAAAAAAAAAgD8AAAAAAAABAAIAAAA=",
        b64_bad_index,
    );
    rejects(
        &write(d, "index.gltf", doc.as_bytes()),
        &["mesh 0 primitive 0: vertex index 9 is out of range: the primitive has 3 vertices"],
    );
    rejects(
        &write(
            d,
            "cycle.gltf",
            gltf_doc(&format!("{POS},{IDX}"), r#","children":[0]"#).as_bytes(),
        ),
        &["node 0 is its own ancestor"],
    );
    rejects(&write(d, "broken.gltf", b"{\"asset\": "), &["glTF parser"]);
}

#[test]
fn other_bad_inputs_exit_with_2() {
    let d = tempfile::tempdir().unwrap();
    let d = d.path();
    rejects(
        &write(d, "noise.bin", &[0x9cu8; 64]),
        &["cannot tell the mesh format"],
    );
    rejects(&d.join("missing.obj"), &["cannot read the file"]);
    rejects(
        &write(d, "latin1.obj", b"v 0 0 0\n# caf\xe9\n"),
        &["line 2: the text is not valid UTF-8"],
    );
}

/// tobj panics on some malformed MTL statements (`Kd 1 0`); uts never loads
/// materials, so the OBJ's geometry is read and nothing crashes.
#[test]
fn malformed_mtl_cannot_crash_the_obj_reader() {
    let d = tempfile::tempdir().unwrap();
    let d = d.path();
    write(d, "bad.mtl", b"newmtl red\nKd 1 0\nNs\nmap_Kd\n");
    let p = write(
        d,
        "with_mtl.obj",
        format!("mtllib bad.mtl\nusemtl red\n{TRI_OBJ}").as_bytes(),
    );
    let j = info_json(&p);
    assert_eq!(j["triangles"], 1);
}
