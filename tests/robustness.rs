//! End-to-end regression tests for the strange-but-valid inputs and odd
//! options of `docs/robustness.md`: each test failed before its fix (the
//! behaviour before is named in its comment).

mod support;

use std::path::{Path, PathBuf};

use support::{code, json, s, stderr, uts};

/// `uts render INPUT -o PNG` at 64 x 48, with `extra` flags.
fn render_small(input: &Path, png: &Path, extra: &[&str]) -> std::process::Output {
    let args = [
        "render",
        s(input),
        "-o",
        s(png),
        "--width",
        "64",
        "--height",
        "48",
    ];
    uts(&[&args[..], extra].concat())
}

/// Writes an OBJ from positions (printed with `{:?}`, so subnormals and
/// large values keep every digit) and 1-based faces.
fn obj(dir: &Path, name: &str, verts: &[[f64; 3]], faces: &[[u32; 3]]) -> PathBuf {
    let mut t = String::new();
    for v in verts {
        t += &format!("v {:?} {:?} {:?}\n", v[0], v[1], v[2]);
    }
    for f in faces {
        t += &format!("f {} {} {}\n", f[0], f[1], f[2]);
    }
    let p = dir.join(name);
    std::fs::write(&p, t).unwrap();
    p
}

/// A flat `n` x `n` grid of side `side_m` with its corner at `offset_m` on
/// every axis.
fn grid(dir: &Path, name: &str, offset_m: f64, side_m: f64, n: u32) -> PathBuf {
    let mut v = Vec::new();
    let mut f = Vec::new();
    for j in 0..=n {
        for i in 0..=n {
            let step = side_m / n as f64;
            v.push([
                offset_m + step * i as f64,
                offset_m + step * j as f64,
                offset_m,
            ]);
        }
    }
    for j in 0..n {
        for i in 0..n {
            let a = j * (n + 1) + i + 1;
            f.push([a, a + 1, a + n + 2]);
            f.push([a, a + n + 2, a + n + 1]);
        }
    }
    obj(dir, name, &v, &f)
}

const TRI: [[f64; 3]; 3] = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];

#[test]
fn lmax_near_the_f32_spacing_of_far_coordinates_is_refused_up_front() {
    // Before: a 1 m grid at a 1e5 m offset with --lmax 0.05 ran and failed
    // condition (1) (exit 1, longest edge 4.6 Lmax), and --lmax 0.05 on a
    // mesh reaching 1e6 m said "Lmax must be a positive, finite length".
    let dir = tempfile::tempdir().unwrap();
    let far = grid(dir.path(), "far.obj", 1e5, 1.0, 50);
    let out = dir.path().join("o.ply");
    let o = uts(&["subdivide", s(&far), "-o", s(&out), "--lmax", "0.05"]);
    assert_eq!(code(&o), 2, "{}", stderr(&o));
    let e = stderr(&o);
    assert!(e.contains("too small for f32 positions"), "{e}");
    assert!(e.contains("at least 7.15"), "{e}");
    assert!(!out.exists());
    // Above the bound the same mesh meets condition (1).
    let o = uts(&["subdivide", s(&far), "-o", s(&out), "--lmax", "0.1"]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    for lmax in ["1e-12", "1e-300"] {
        let tri = obj(dir.path(), "tri.obj", &TRI, &[[1, 2, 3]]);
        let o = uts(&["subdivide", s(&tri), "-o", s(&out), "--lmax", lmax]);
        assert_eq!(code(&o), 2);
        let e = stderr(&o);
        assert!(!e.contains("positive, finite"), "{e}");
        assert!(
            e.contains("too small for f32 positions") && e.len() < 400,
            "{e}"
        );
    }
}

#[test]
fn a_subnormal_sized_mesh_meets_condition_1() {
    // Before: a triangle of side 1e-40 m (f32 subnormals) was subdivided to
    // a longest edge of 1.0077 Lmax: exit 1.
    let dir = tempfile::tempdir().unwrap();
    let t = obj(
        dir.path(),
        "denorm.obj",
        &[[0.0, 0.0, 0.0], [1e-40, 0.0, 0.0], [0.0, 1e-40, 0.0]],
        &[[1, 2, 3]],
    );
    let out = dir.path().join("o.ply");
    let o = uts(&["subdivide", s(&t), "-o", s(&out), "--json"]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let r = json(&o);
    assert!(r["output"]["longest_edge_over_lmax"].as_f64().unwrap() <= 1.0);
}

#[test]
fn an_input_of_only_degenerate_triangles_is_named_not_the_output() {
    // Before: "OUT.ply: the mesh is not valid: the mesh is empty", blaming
    // the output file for a property of the input.
    let dir = tempfile::tempdir().unwrap();
    let t = obj(dir.path(), "degen.obj", &TRI, &[[1, 1, 2]]);
    let out = dir.path().join("o.ply");
    let o = uts(&["subdivide", s(&t), "-o", s(&out), "--lmax", "0.1"]);
    assert_eq!(code(&o), 2);
    let e = stderr(&o);
    assert!(e.contains("degenerate") && !e.contains("o.ply"), "{e}");
}

#[test]
fn a_tiny_object_renders_with_the_default_camera() {
    // Before: the default camera clamped the object's radius to 1e-9 m, so
    // a 1e-30 m object was seen from 1e21 of its sizes away and every
    // render failed ("scene spans 4.167e25 lattice steps from the eye").
    let dir = tempfile::tempdir().unwrap();
    let t = obj(
        dir.path(),
        "tiny.obj",
        &[[0.0, 0.0, 0.0], [1e-30, 0.0, 0.0], [0.0, 1e-30, 0.0]],
        &[[1, 2, 3]],
    );
    let packed = dir.path().join("tiny.uts");
    let o = uts(&["pack", s(&t), "-o", s(&packed)]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    for input in [&packed, &t] {
        let png = dir.path().join("t.png");
        let o = render_small(input, &png, &["--culling", "none", "--json"]);
        assert_eq!(code(&o), 0, "{}", stderr(&o));
        assert!(json(&o)["pixels_covered"].as_u64().unwrap() > 0);
    }
}

fn packed_tetra(dir: &Path) -> PathBuf {
    let t = obj(
        dir,
        "tetra.obj",
        &[
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, 0.0, 1.0],
        ],
        &[[1, 3, 2], [1, 2, 4], [2, 3, 4], [1, 4, 3]],
    );
    let p = dir.join("tetra.uts");
    let o = uts(&["pack", s(&t), "-o", s(&p), "--lmax", "0.1"]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    p
}

#[test]
fn render_names_a_nan_field_of_view_and_a_zero_up_vector() {
    // Before: --fov nan said "camera eye is not finite: [NaN, NaN, NaN]",
    // --up 0,0,0 "up is parallel to the view direction".
    let dir = tempfile::tempdir().unwrap();
    let p = packed_tetra(dir.path());
    let png = dir.path().join("t.png");
    let o = render_small(&p, &png, &["--fov", "nan"]);
    assert_eq!(code(&o), 2);
    assert!(stderr(&o).contains("field of view NaN"), "{}", stderr(&o));
    let o = render_small(&p, &png, &["--up", "0,0,0"]);
    assert_eq!(code(&o), 2);
    assert!(
        stderr(&o).contains("up is the zero vector"),
        "{}",
        stderr(&o)
    );
}

/// Sets a little-endian f64 header field and recomputes the header CRC.
fn with_header_f64(bytes: &[u8], offset: usize, v: f64) -> Vec<u8> {
    let mut b = bytes.to_vec();
    b[offset..offset + 8].copy_from_slice(&v.to_le_bytes());
    let crc = uts_format::checksum::crc32(&b[..124]);
    b[124..128].copy_from_slice(&crc.to_le_bytes());
    b
}

#[test]
fn unpack_names_the_input_when_its_lattice_overflows_f32() {
    // Before: "OUT.ply: the mesh is not valid: vertex 1 has a non-finite
    // coordinate", blaming the output for the header's dl = 1e308.
    let dir = tempfile::tempdir().unwrap();
    let p = packed_tetra(dir.path());
    let bad = dir.path().join("bad.uts");
    std::fs::write(
        &bad,
        with_header_f64(&std::fs::read(&p).unwrap(), 40, 1e308),
    )
    .unwrap();
    let out = dir.path().join("o.ply");
    let o = uts(&["unpack", s(&bad), "-o", s(&out)]);
    assert_eq!(code(&o), 2);
    let e = stderr(&o);
    assert!(
        e.starts_with(&format!("uts: {}:", s(&bad))) && e.contains("outside the range of f32"),
        "{e}"
    );
    // A header whose default view cannot be placed: named, with the way out.
    // A header object size far below its coordinates (l_TS = 1e-310 m at
    // a 0.5 m centre) keeps a default eye distinct from the centre.
    let small = dir.path().join("small.uts");
    std::fs::write(
        &small,
        with_header_f64(&std::fs::read(&p).unwrap(), 64, 1e-310),
    )
    .unwrap();
    let png = dir.path().join("s.png");
    let o = render_small(&small, &png, &[]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let huge = dir.path().join("huge.uts");
    std::fs::write(
        &huge,
        with_header_f64(&std::fs::read(&p).unwrap(), 64, 1e308),
    )
    .unwrap();
    let png = dir.path().join("t.png");
    let o = render_small(&huge, &png, &[]);
    assert_eq!(code(&o), 2);
    assert!(
        stderr(&o).contains("give --eye and --look-at"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn a_short_file_is_called_what_it_is() {
    // Before: a small OBJ given to unpack was "truncated input: file header
    // needs 128 bytes, only 64 remain"; an empty .uts given to info or
    // render was "cannot tell the mesh format".
    let dir = tempfile::tempdir().unwrap();
    let t = obj(dir.path(), "tri.obj", &TRI, &[[1, 2, 3]]);
    let out = dir.path().join("o.ply");
    for args in [
        vec!["unpack", s(&t), "-o", s(&out)],
        vec!["budget", "--verify", s(&t)],
    ] {
        let o = uts(&args);
        assert_eq!(code(&o), 2);
        assert!(
            stderr(&o).contains("not a UTS packed file"),
            "{}",
            stderr(&o)
        );
    }
    let empty = dir.path().join("empty.uts");
    std::fs::write(&empty, b"").unwrap();
    let png = dir.path().join("t.png");
    for args in [
        vec!["info", s(&empty)],
        vec!["render", s(&empty), "-o", s(&png)],
    ] {
        let o = uts(&args);
        assert_eq!(code(&o), 2);
        assert!(stderr(&o).contains("truncated input"), "{}", stderr(&o));
    }
}

#[test]
fn out_of_range_object_sizes_name_the_file_and_read_as_numbers() {
    // Before: "object size l_TS = 141421351715866400000000000000000000000 is
    // outside (0, 1e9] m" without the file, and "m = 1000...000" (301
    // digits) for --m 1e300.
    let dir = tempfile::tempdir().unwrap();
    let big = obj(
        dir.path(),
        "big.obj",
        &[[0.0, 0.0, 0.0], [1e38, 0.0, 0.0], [0.0, 1e38, 0.0]],
        &[[1, 2, 3]],
    );
    let out = dir.path().join("o.uts");
    let o = uts(&["pack", s(&big), "-o", s(&out)]);
    assert_eq!(code(&o), 2);
    let e = stderr(&o);
    assert!(
        e.contains(s(&big)) && e.contains("1.414213517158664e38"),
        "{e}"
    );
    let o = uts(&["budget", s(&big), "--m", "1e300"]);
    assert_eq!(code(&o), 2);
    assert!(stderr(&o).len() < 200, "{}", stderr(&o));
}

#[test]
fn cost_refuses_a_zero_direction() {
    // Before: --dir 0,0,0 was silently replaced by +z.
    let dir = tempfile::tempdir().unwrap();
    let p = packed_tetra(dir.path());
    let o = uts(&[
        "cost",
        "--measure",
        s(&p),
        "--dir",
        "0,0,0",
        "--width",
        "64",
        "--height",
        "48",
    ]);
    assert_eq!(code(&o), 2);
    assert!(stderr(&o).contains("is zero"), "{}", stderr(&o));
}

#[cfg(unix)]
#[test]
fn outputs_get_ordinary_permissions() {
    // Before: every output (pack, unpack, subdivide) was created 0600, the
    // temporary file's mode, whatever the umask.
    use std::os::unix::fs::PermissionsExt;
    let dir = tempfile::tempdir().unwrap();
    let p = packed_tetra(dir.path());
    let plain = std::fs::File::create(dir.path().join("plain")).unwrap();
    let want = plain.metadata().unwrap().permissions().mode() & 0o777;
    let out = dir.path().join("o.ply");
    let o = uts(&["unpack", s(&p), "-o", s(&out)]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    for f in [&p, &out] {
        let mode = std::fs::metadata(f).unwrap().permissions().mode() & 0o777;
        assert_eq!(mode, want, "{}: {mode:o}", f.display());
    }
}

#[test]
fn a_coordinate_beyond_f32_is_shown_as_a_number_with_the_reason() {
    // Before: "vertex 0 has a non-finite coordinate (1000...000)", the
    // 301 digits of a finite PLY double that does not fit an f32.
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("big.ply");
    std::fs::write(
        &p,
        "ply\nformat ascii 1.0\nelement vertex 3\nproperty double x\nproperty double y\n\
         property double z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n\
         1e300 0 0\n1 0 0\n0 1 0\n3 0 1 2\n",
    )
    .unwrap();
    let o = uts(&["info", s(&p)]);
    assert_eq!(code(&o), 2);
    let e = stderr(&o);
    assert!(
        e.contains("(1e300, beyond the f32 range)") && e.len() < 200,
        "{e}"
    );
}
