//! End-to-end tests of `uts render`: files and pipes, every method, the
//! image outputs, the JSON report, accuracy against the reference, and bad
//! input.

mod support;

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

use support::{code, json, stderr, stdout, uts, uts_bin};

/// A unit icosphere (5120 triangles) written as PLY and packed.
fn sphere_files(dir: &Path) -> (PathBuf, PathBuf) {
    let mesh = uts_mesh::procedural::icosphere(4);
    let ply = dir.join("sphere.ply");
    uts_io::write_mesh(&ply, &mesh).expect("write ply");
    let packed = dir.join("sphere.uts");
    let o = uts(&[
        "pack",
        ply.to_str().unwrap(),
        "-o",
        packed.to_str().unwrap(),
        "--lmax",
        "0.08",
    ]);
    assert_eq!(code(&o), 0, "pack failed: {}", stderr(&o));
    (ply, packed)
}

/// Width, height and bit depth from a PNG's IHDR chunk.
fn png_info(p: &Path) -> (u32, u32, u8) {
    let b = std::fs::read(p).expect("png written");
    assert_eq!(
        &b[..8],
        b"\x89PNG\r\n\x1a\n",
        "{} is not a PNG",
        p.display()
    );
    let w = u32::from_be_bytes(b[16..20].try_into().unwrap());
    let h = u32::from_be_bytes(b[20..24].try_into().unwrap());
    (w, h, b[24])
}

const CAM: [&str; 12] = [
    "--eye",
    "0.4,0.3,3.2",
    "--look-at",
    "0,0,0",
    "--up",
    "0,1,0",
    "--width",
    "160",
    "--height",
    "120",
    "--fov",
    "40",
];

#[test]
fn renders_a_packed_file_with_every_output() {
    let dir = tempfile::tempdir().unwrap();
    let (_, packed) = sphere_files(dir.path());
    let out = dir.path().join("f.png");
    let depth = dir.path().join("d.png");
    let normals = dir.path().join("n.png");
    let mut args = vec![
        "render",
        packed.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--depth",
        depth.to_str().unwrap(),
        "--normals",
        normals.to_str().unwrap(),
        "--json",
    ];
    args.extend_from_slice(&CAM);
    let o = uts(&args);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let j = json(&o);
    assert_eq!(j["method"], "paper");
    assert_eq!(j["source"], "packed");
    assert_eq!(j["triangles_streamed"], 5120);
    assert!(j["blocks"].as_u64().unwrap() >= 1);
    let covered = j["pixels_covered"].as_u64().unwrap();
    // The unit sphere at 3.2 m with a 40 deg fov covers about a fifth of the frame.
    assert!(covered > 2000 && covered < 10000, "{covered}");
    assert!(j["triangles_per_second"].as_f64().unwrap() > 0.0);
    assert!(j["depth_near_m"].as_f64().unwrap() > 2.0 && j["depth_far_m"].as_f64().unwrap() < 3.4);
    assert_eq!(png_info(&out), (160, 120, 8));
    assert_eq!(png_info(&depth), (160, 120, 16));
    assert_eq!(png_info(&normals), (160, 120, 8));
}

#[test]
fn a_pipe_from_pack_renders_like_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let (ply, packed) = sphere_files(dir.path());
    let mut pack = Command::new(uts_bin())
        .args(["pack", ply.to_str().unwrap(), "-o", "-", "--lmax", "0.08"])
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let a = dir.path().join("pipe.png");
    let mut args = vec!["render", "-", "-o", a.to_str().unwrap(), "--json"];
    args.extend_from_slice(&CAM);
    let piped = Command::new(uts_bin())
        .args(&args)
        .stdin(pack.stdout.take().unwrap())
        .output()
        .unwrap();
    assert!(pack.wait().unwrap().success());
    assert_eq!(code(&piped), 0, "{}", stderr(&piped));
    let b = dir.path().join("file.png");
    let mut args = vec![
        "render",
        packed.to_str().unwrap(),
        "-o",
        b.to_str().unwrap(),
        "--json",
    ];
    args.extend_from_slice(&CAM);
    let file = uts(&args);
    assert_eq!(code(&file), 0);
    assert_eq!(
        json(&piped)["pixels_covered"],
        json(&file)["pixels_covered"]
    );
    assert_eq!(
        std::fs::read(&a).unwrap(),
        std::fs::read(&b).unwrap(),
        "same frame from a pipe and a file"
    );
}

#[test]
fn methods_agree_and_exact_has_no_interior_holes() {
    let dir = tempfile::tempdir().unwrap();
    let (_, packed) = sphere_files(dir.path());
    let mut covered = Vec::new();
    for m in ["paper", "exact", "reference"] {
        let out = dir.path().join(format!("{m}.png"));
        let mut args = vec![
            "render",
            packed.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
            "--method",
            m,
            "--json",
        ];
        args.extend_from_slice(&CAM);
        if m != "reference" {
            args.push("--against-reference");
        }
        let o = uts(&args);
        assert_eq!(code(&o), 0, "{m}: {}", stderr(&o));
        let j = json(&o);
        covered.push(j["pixels_covered"].as_u64().unwrap());
        if m == "exact" {
            assert_eq!(j["accuracy"]["interior_holes"], 0, "{j}");
        }
        if m == "paper" {
            assert!(j["accuracy"]["hole_share"].as_f64().unwrap() < 0.01, "{j}");
        }
    }
    let (lo, hi) = (covered.iter().min().unwrap(), covered.iter().max().unwrap());
    assert!((hi - lo) * 50 < *hi, "{covered:?}");
}

#[test]
fn supersampling_and_a_camera_file() {
    let dir = tempfile::tempdir().unwrap();
    let (_, packed) = sphere_files(dir.path());
    let cam = dir.path().join("cam.toml");
    std::fs::write(
        &cam,
        "eye = [0.0, 0.0, 3.0]\nlook_at = [0.0, 0.0, 0.0]\nfov = 40.0\nwidth = 96\nheight = 64\n",
    )
    .unwrap();
    for ss in ["1", "4", "16"] {
        let out = dir.path().join(format!("ss{ss}.png"));
        let o = uts(&[
            "render",
            packed.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
            "--camera",
            cam.to_str().unwrap(),
            "--supersample",
            ss,
            "--json",
        ]);
        assert_eq!(code(&o), 0, "{}", stderr(&o));
        let j = json(&o);
        assert_eq!(j["supersample"].as_u64().unwrap().to_string(), ss);
        assert_eq!(png_info(&out), (96, 64, 8));
        if ss == "16" {
            assert!(
                j["children"].as_u64().unwrap() > 0,
                "16 samples need subdivision: {j}"
            );
        }
    }
}

#[test]
fn a_mesh_file_renders_directly() {
    let dir = tempfile::tempdir().unwrap();
    let (ply, _) = sphere_files(dir.path());
    let out = dir.path().join("m.png");
    let o = uts(&[
        "render",
        ply.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--json",
    ]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let j = json(&o);
    assert_eq!(j["source"], "mesh");
    assert!(j["pixels_covered"].as_u64().unwrap() > 1000);
}

#[test]
fn bad_input_is_an_error_not_a_panic() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("x.png");
    let junk = dir.path().join("junk.uts");
    std::fs::write(&junk, b"UTSF this is not a packed file").unwrap();
    let o = uts(&[
        "render",
        junk.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code(&o), 2, "{}", stderr(&o));
    assert!(!stderr(&o).contains("internal error"), "{}", stderr(&o));
    // Empty standard input.
    let mut child = Command::new(uts_bin())
        .args(["render", "-", "-o", out.to_str().unwrap()])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    child.stdin.take().unwrap().write_all(b"").unwrap();
    let o = child.wait_with_output().unwrap();
    assert_eq!(code(&o), 2, "{}", stderr(&o));
    let (_, packed) = sphere_files(dir.path());
    let p = packed.to_str().unwrap();
    for bad in [
        vec!["--supersample", "3"],
        vec!["--look-at", "0,0,0"],
        vec!["--eye", "0,0,0", "--look-at", "0,0,0"],
        vec!["--eye", "1,nan,0", "--look-at", "0,0,0"],
        vec!["--fov", "190"],
        vec![
            "--width",
            "16384",
            "--height",
            "16384",
            "--supersample",
            "16",
        ],
        vec!["--width", "0"],
    ] {
        let mut args = vec!["render", p, "-o", out.to_str().unwrap()];
        args.extend_from_slice(&bad);
        let o = uts(&args);
        assert_eq!(code(&o), 2, "{bad:?}: {}", stderr(&o));
    }
}

#[test]
fn help_has_examples() {
    let o = uts(&["render", "--help"]);
    assert_eq!(code(&o), 0);
    assert!(stdout(&o).contains("Examples:"));
}

#[test]
fn shared_models_render_with_exact_closed_inside_the_silhouette() {
    let Some(data) =
        support::test_data("shared_models_render_with_exact_closed_inside_the_silhouette")
    else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    for name in ["stanford-bunny.obj", "spot.obj"] {
        let mesh = data.join(name);
        let packed = dir.path().join(format!("{name}.uts"));
        let o = uts(&[
            "pack",
            mesh.to_str().unwrap(),
            "-o",
            packed.to_str().unwrap(),
        ]);
        assert_eq!(code(&o), 0, "{name}: {}", stderr(&o));
        for m in ["exact", "paper"] {
            let out = dir.path().join(format!("{name}.{m}.png"));
            let o = uts(&[
                "render",
                packed.to_str().unwrap(),
                "-o",
                out.to_str().unwrap(),
                "--method",
                m,
                "--width",
                "320",
                "--height",
                "240",
                "--against-reference",
                "--json",
            ]);
            assert_eq!(code(&o), 0, "{name} {m}: {}", stderr(&o));
            let j = json(&o);
            let acc = &j["accuracy"];
            eprintln!("{name} {m}: {acc}");
            assert!(
                acc["reference_covered"].as_u64().unwrap() > 1000,
                "{name}: {acc}"
            );
            if m == "exact" {
                assert_eq!(acc["interior_holes"], 0, "{name}: {acc}");
                assert!(acc["hole_share"].as_f64().unwrap() < 0.01, "{name}: {acc}");
            } else {
                // The shared models are far coarser than a pixel here; the
                // paper method relies on on-the-fly subdivision.
                assert!(j["children"].as_u64().unwrap() > 0, "{name}: {j}");
                assert!(
                    acc["interior_hole_share"].as_f64().unwrap() < 0.01,
                    "{name}: {acc}"
                );
            }
        }
    }
}
