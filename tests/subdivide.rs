//! End-to-end tests of `uts subdivide`: the output invariants of issue 3 on
//! every shared model (modest Lmax, to keep the suite fast) and the failure
//! cases, through the command line.

mod support;

use support::{code, json, stderr, stdout, test_data, uts, write_obj};
use uts_mesh::{weld_by_position, Edges, Mesh};

fn topology(m: &Mesh) -> uts_mesh::TopologySummary {
    let w = weld_by_position(m).mesh;
    Edges::build(&w).summary(&w)
}

#[test]
fn help_has_examples() {
    let o = uts(&["subdivide", "--help"]);
    assert_eq!(code(&o), 0);
    assert!(stdout(&o).contains("Examples:"));
    assert!(stdout(&o).contains("--scheme"));
}

#[test]
fn procedural_torus_closed_in_closed_out_and_deterministic() {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("torus.obj");
    write_obj(&input, &uts_mesh::procedural::torus(1.0, 0.3, 16, 8));
    let a = dir.path().join("a.ply");
    let b = dir.path().join("b.ply");
    let o = uts(&[
        "subdivide",
        input.to_str().unwrap(),
        "-o",
        a.to_str().unwrap(),
        "--lmax",
        "0.02",
        "--json",
    ]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let j = json(&o);
    assert!(j["output"]["longest_edge_over_lmax"].as_f64().unwrap() <= 1.0);
    assert_eq!(j["output"]["edges"]["boundary_edges"], 0);
    assert_eq!(j["output"]["edges"]["non_manifold_edges"], 0);
    assert_eq!(j["scheme"], "arc");
    // Same bytes with one thread.
    let o = std::process::Command::new(support::uts_bin())
        .env("RAYON_NUM_THREADS", "1")
        .args([
            "subdivide",
            input.to_str().unwrap(),
            "-o",
            b.to_str().unwrap(),
            "--lmax",
            "0.02",
        ])
        .output()
        .unwrap();
    assert_eq!(code(&o), 0);
    assert_eq!(std::fs::read(&a).unwrap(), std::fs::read(&b).unwrap());
    let m = uts_io::read_mesh(&a).unwrap();
    let s = topology(&m);
    assert!(s.closed && s.euler_characteristic == 0, "{s:?}");
}

#[test]
fn charted_model_is_deterministic_across_runs_and_threads() {
    // The bunny's small triangles are tessellated in charts (several input
    // triangles as one polygon); its bytes must not depend on the run or
    // the thread count.
    let Some(data) = test_data("charted_model_is_deterministic_across_runs_and_threads") else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let input = data.join("stanford-bunny.obj");
    let mut outs = Vec::new();
    for (i, threads) in ["1", "2", "2"].iter().enumerate() {
        let out = dir.path().join(format!("b{i}.ply"));
        let o = std::process::Command::new(support::uts_bin())
            .env("RAYON_NUM_THREADS", threads)
            .args([
                "subdivide",
                input.to_str().unwrap(),
                "-o",
                out.to_str().unwrap(),
                "--lmax",
                "0.001",
                "--json",
            ])
            .output()
            .unwrap();
        assert_eq!(code(&o), 0, "{}", stderr(&o));
        let j = json(&o);
        assert!(j["charts"].as_u64().unwrap() > 100, "{}", j["charts"]);
        outs.push(std::fs::read(&out).unwrap());
    }
    assert!(outs[0] == outs[1] && outs[1] == outs[2]);
}

#[test]
fn over_the_triangle_limit_is_refused_up_front() {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("ico.obj");
    write_obj(&input, &uts_mesh::procedural::icosahedron());
    let out = dir.path().join("o.ply");
    let o = uts(&[
        "subdivide",
        input.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--lmax",
        "0.00001",
        "--max-triangles",
        "1000000",
    ]);
    assert_eq!(code(&o), 2);
    assert!(
        stderr(&o).contains("would produce at least"),
        "{}",
        stderr(&o)
    );
    assert!(!out.exists());
    let o = uts(&[
        "subdivide",
        input.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--lmax",
        "-1",
    ]);
    assert_eq!(code(&o), 2);
    let o = uts(&[
        "subdivide",
        input.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--lmax",
        "0.1",
        "--scheme",
        "butterfly",
    ]);
    assert_eq!(code(&o), 2);
}

#[test]
fn lmax_from_the_view_profile() {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("ico.obj");
    write_obj(&input, &uts_mesh::procedural::icosahedron());
    let out = dir.path().join("o.ply");
    let o = uts(&[
        "subdivide",
        input.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--dmin-m",
        "20",
        "--alpha-rad",
        "0.001",
        "--json",
    ]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let j = json(&o);
    let l = j["lmax_m"].as_f64().unwrap();
    assert!((l - 2.0 * 20.0 * (0.0005f64).tan()).abs() < 1e-12, "{l}");
    assert_eq!(j["lmax_source"]["from"], "view");
}

#[test]
fn scene_copies_what_is_fine_and_subdivides_the_rest() {
    let dir = tempfile::tempdir().unwrap();
    write_obj(
        &dir.path().join("ico.obj"),
        &uts_mesh::procedural::icosahedron(),
    );
    let scene = dir.path().join("scene.toml");
    std::fs::write(
        &scene,
        r#"
[view]
alpha_rad = 0.001
[[object]]
name = "near"
mesh = "ico.obj"
output = "out/near.ply"
nearest_m = 50.0
[[object]]
name = "far"
mesh = "ico.obj"
output = "out/far.ply"
position = [0.0, 0.0, 0.0]
camera_path = [[5000.0, 0.0, 0.0], [3000.0, 0.0, 0.0]]
"#,
    )
    .unwrap();
    let o = uts(&["subdivide", "--scene", scene.to_str().unwrap(), "--json"]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let j = json(&o);
    assert_eq!(j["objects"][0]["action"], "subdivided");
    assert_eq!(j["objects"][1]["action"], "copied");
    let far = uts_io::read_mesh(&dir.path().join("out/far.ply")).unwrap();
    assert_eq!(far.triangle_count(), 20);
    let near = uts_io::read_mesh(&dir.path().join("out/near.ply")).unwrap();
    assert!(near.triangle_count() > 20);
}

/// Lmax for the shared-model tests: bounding-box diagonal / 1000, the
/// issue's bound (about 2-4 million output triangles, a few seconds each in
/// release mode); diag / 250 in debug builds to stay fast.
fn modest_lmax(m: &Mesh) -> f64 {
    let d = if cfg!(debug_assertions) {
        250.0
    } else {
        1000.0
    };
    m.bounds().diagonal_m() / d
}

#[test]
fn every_shared_model_satisfies_the_invariants() {
    let Some(data) = test_data("every_shared_model_satisfies_the_invariants") else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    for name in [
        "spot.obj",
        "fandisk.obj",
        "teapot.obj",
        "suzanne.obj",
        "stanford-bunny.obj",
        "igea.ply",
        "box-khronos.gltf",
    ] {
        let input = data.join(name);
        let m = uts_io::read_mesh(&input).unwrap();
        // The box's 12 triangles are each about 600 Lmax wide at diag/1000,
        // which holds but takes about a minute (docs/subdivision.md); the
        // suite uses diag/100 and `very_large_triangles_still_meet_lmax`
        // covers large triangles.
        let lmax = if name.starts_with("box") {
            m.bounds().diagonal_m() / 100.0
        } else {
            modest_lmax(&m)
        };
        let before = topology(&m);
        let out = dir.path().join(format!("{name}.ply"));
        let o = uts(&[
            "subdivide",
            input.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
            "--lmax",
            &lmax.to_string(),
            "--json",
        ]);
        assert_eq!(code(&o), 0, "{name}: {}", stderr(&o));
        let j = json(&o);
        let out_mesh = uts_io::read_mesh(&out).unwrap();
        // Every edge chord <= Lmax, measured here on the file read back.
        let longest = out_mesh
            .triangles
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|i| out_mesh.positions[i as usize].as_dvec3());
                a.distance(b).max(b.distance(c)).max(c.distance(a))
            })
            .fold(0.0, f64::max);
        assert!(
            longest <= lmax,
            "{name}: longest edge {longest} > Lmax {lmax}"
        );
        // Conforming: closed stays closed, open keeps its boundary loops.
        let after = topology(&out_mesh);
        assert_eq!(
            after.non_manifold_edges > 0,
            before.non_manifold_edges > 0,
            "{name}"
        );
        if before.closed {
            assert!(after.closed, "{name}: {after:?}");
        } else {
            assert_eq!(after.boundary_loops, before.boundary_loops, "{name}");
            assert_eq!(after.components, before.components, "{name}");
        }
        // The count checked against the limit is the exact output count.
        assert_eq!(
            j["predicted_triangles"].as_u64(),
            j["output_triangles"].as_u64(),
            "{name}"
        );
        // Adaptive: the measured ratio to the ideal count (19). The issue's
        // goal is 1.5; what this implementation reaches is in
        // docs/subdivision.md (1.33-2.05 at diag/1000); 2.2 is the bound held
        // there (the coarser debug-mode Lmax pays more for rounding counts up).
        let ratio = j["output"]["ratio_to_ideal"].as_f64().unwrap();
        let bound = if cfg!(debug_assertions) { 2.5 } else { 2.2 };
        eprintln!(
            "{name}: Lmax {lmax:.3e} ratio to ideal {ratio:.3}, longest/Lmax {:.4}",
            longest / lmax
        );
        assert!(ratio < bound, "{name}: ratio {ratio}");
    }
}

#[test]
fn fandisk_creases_are_shared_curves() {
    let Some(data) = test_data("fandisk_creases_are_shared_curves") else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("f.ply");
    let o = uts(&[
        "subdivide",
        data.join("fandisk.obj").to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--lmax",
        "0.05",
        "--crease-angle",
        "40",
        "--json",
    ]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let j = json(&o);
    assert!(j["normals"]["crease_edges"].as_u64().unwrap() > 100);
    assert_eq!(j["output"]["edges"]["boundary_edges"], 0);
    assert_eq!(j["cracked_edges"], 0);
    // Plain PN builds two curves on every crease edge: it cracks.
    let o = uts(&[
        "subdivide",
        data.join("fandisk.obj").to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--lmax",
        "0.05",
        "--crease-angle",
        "40",
        "--scheme",
        "pn",
        "--json",
    ]);
    let j = json(&o);
    assert!(j["cracked_edges"].as_u64().unwrap() > 100);
    let m = uts_io::read_mesh(&out).unwrap();
    assert!(
        topology(&m).boundary_edges > 0,
        "plain PN should crack at creases"
    );
}

#[test]
fn khronos_box_split_normals_do_not_crack() {
    let Some(data) = test_data("khronos_box_split_normals_do_not_crack") else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    for scheme in ["pn", "pn-aen", "arc"] {
        let out = dir.path().join(format!("{scheme}.ply"));
        let o = uts(&[
            "subdivide",
            data.join("box-khronos.gltf").to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
            "--lmax",
            "0.1",
            "--scheme",
            scheme,
            "--json",
        ]);
        assert_eq!(code(&o), 0, "{}", stderr(&o));
        let j = json(&o);
        assert_eq!(j["normals"]["crease_edges"], 12);
        let m = uts_io::read_mesh(&out).unwrap();
        // The box's split normals are perpendicular to every edge, so even
        // plain PN builds straight edges: closed in every case.
        assert!(topology(&m).closed, "{scheme}");
    }
}

/// Regression: triangles about 180 Lmax wide (the demo's creased cube) kept
/// edges up to 1.049 Lmax while the terminating midpoint phase of the
/// refinement could not start (its round limit equalled the total).
#[test]
fn very_large_triangles_still_meet_lmax() {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("cube.ply");
    uts_io::write_mesh(&input, &uts_mesh::procedural::cube_split_normals()).unwrap();
    let out = dir.path().join("o.ply");
    let o = uts(&[
        "subdivide",
        input.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--lmax",
        "0.010874197489641068",
        "--json",
    ]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    let r = v["output"]["longest_edge_over_lmax"].as_f64().unwrap();
    assert!(r <= 1.0, "longest edge {r} Lmax");
    let m = uts_io::read_mesh(&out).unwrap();
    assert!(topology(&m).closed);
}
