//! End-to-end tests of `uts demo`: the README's main command runs every
//! stage on the built-in meshes and every step succeeds.

mod support;

use support::{code, stderr, stdout, uts};

#[test]
fn demo_runs_every_stage_and_writes_its_outputs() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("demo");
    let o = uts(&["demo", "-o", out.to_str().unwrap(), "--json"]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    let steps = v["steps"].as_array().unwrap();
    for stage in [
        "info",
        "budget",
        "subdivide",
        "pack-compact",
        "pack-paper",
        "verify",
        "unpack",
        "render-paper",
        "render-exact",
        "cost",
    ] {
        let n = steps
            .iter()
            .filter(|s| s["name"].as_str().unwrap().ends_with(stage))
            .inspect(|s| assert_eq!(s["ok"], true, "{s}"))
            .count();
        assert_eq!(n, 2, "stage {stage} should run for both meshes");
    }
    for s in steps {
        let name = s["name"].as_str().unwrap();
        if name.ends_with("subdivide") {
            let r = s["report"]["output"]["longest_edge_over_lmax"]
                .as_f64()
                .unwrap();
            assert!(r <= 1.0, "{name}: longest edge {r} Lmax");
        }
        if name.contains("render") {
            assert_eq!(s["report"]["accuracy"]["interior_holes"], 0, "{name}");
        }
    }
    for f in [
        "icosphere.ply",
        "icosphere_uts.ply",
        "icosphere.uts",
        "icosphere_paper.png",
        "creased-cube.uts",
        "creased-cube_exact.png",
        "creased-cube-6-verify.json",
    ] {
        assert!(out.join(f).is_file(), "{f} missing");
    }
}

#[test]
fn demo_help_has_examples() {
    let o = uts(&["demo", "--help"]);
    assert_eq!(code(&o), 0);
    assert!(stdout(&o).contains("Examples:"));
}
