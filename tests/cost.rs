//! End-to-end tests of `uts cost`: the model's values for the article's
//! parameters, the counted operations on a packed file, and the simulated
//! processor's agreement with the software renderer.

mod support;

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use serde_json::Value;
use support::{code, stderr, stdout, uts};

fn json(args: &[&str]) -> Value {
    let o = uts(args);
    assert_eq!(code(&o), 0, "uts {args:?}: {}", stderr(&o));
    serde_json::from_str(&stdout(&o)).expect("one JSON object")
}

fn scene<'a>(v: &'a Value, name: &str) -> &'a Value {
    v["scenes"]
        .as_array()
        .unwrap()
        .iter()
        .find(|s| s["scene"]["name"] == name)
        .unwrap()
}

fn totals(p: &Value) -> (f64, f64) {
    let sum = |o: &Value| {
        ["add", "mul", "div", "cmp", "shift"]
            .iter()
            .map(|k| o[*k].as_f64().unwrap())
            .sum::<f64>()
    };
    (sum(&p["proposed_total"]), sum(&p["saarcor_total"]))
}

#[test]
fn the_model_reproduces_fig2_for_the_articles_parameters() {
    let v = json(&["cost", "--json"]);
    let ideal = scene(&v, "ideal");
    let r = 786_432.0;
    // Ideal case, per ray: 3 x 24 + 4 + 5 = 81 against 4 x 21 + 18 + 6 = 108.
    let p0 = &ideal["points"][0];
    assert_eq!(totals(p0), (81.0 * r, 108.0 * r));
    assert_eq!(p0["k_op"]["all"].as_f64().unwrap(), 0.75);
    // S = 1: 72 + 3 x 11 + 4 x 4 + 4 x 5 = 141 against 4 x 108.
    assert_eq!(totals(&ideal["points"][1]), (141.0 * r, 432.0 * r));
    // office at S = 0: 4e8 (72 + 4) + R 10 x 5 against R 7 x 108.
    let office = scene(&v, "office");
    assert_eq!(
        totals(&office["points"][0]),
        (4e8 * 76.0 + r * 50.0, r * 7.0 * 108.0)
    );
    // cruiser at S = 2: 2.4e8 (72 + 12 x 11 + 16 x 4) + 16 R 10 x 5 against 16 R 15 x 108.
    let cruiser = scene(&v, "cruiser");
    assert_eq!(
        totals(&cruiser["points"][2]),
        (2.4e8 * 268.0 + 16.0 * r * 50.0, 16.0 * r * 15.0 * 108.0)
    );
    // The qualitative result of Fig. 2.
    assert_eq!(ideal["cheaper_everywhere"], true);
    for s in [ideal, office, cruiser] {
        assert_eq!(
            s["falls_with_supersampling"], true,
            "{}",
            s["scene"]["name"]
        );
    }
    for s in [office, cruiser] {
        assert_eq!(s["cheaper_everywhere"], false);
        for p in s["points"].as_array().unwrap() {
            assert!(p["k_op"]["all"].as_f64().unwrap() > 1.0);
        }
    }
}

#[test]
fn the_other_reading_of_21b_loses_the_ideal_case_at_s0() {
    let v = json(&[
        "cost",
        "--json",
        "--scene",
        "ideal",
        "--trav-per-tri",
        "1",
        "--supersample",
        "1",
    ]);
    assert_eq!(
        scene(&v, "ideal")["points"][0]["k_op"]["all"]
            .as_f64()
            .unwrap(),
        1.8
    );
}

#[test]
fn a_scene_given_by_numbers_is_used() {
    let v = json(&[
        "cost",
        "--json",
        "--triangles",
        "1000",
        "--rays",
        "100",
        "--tri-per-ray",
        "2",
        "--supersample",
        "4",
    ]);
    let p = &scene(&v, "custom")["points"][0];
    // 1000 (72 + 3 x 11 + 4 x 4) + 4 x 100 x 2 x 5 against 4 x 100 x 1 x 108.
    assert_eq!(totals(p), (1000.0 * 121.0 + 4000.0, 43200.0));
    let text = stdout(&uts(&["cost", "--scene", "office"]));
    assert!(
        text.contains("scene office") && text.contains("K_op"),
        "{text}"
    );
}

#[test]
fn bad_model_parameters_are_usage_errors() {
    for args in [
        &["cost", "--supersample", "3"][..],
        &["cost", "--rays", "-5"],
        &["cost", "--triangles", "NaN"],
        &["cost", "--max-levels", "99"],
        &["cost", "--trav-per-tri", "inf"],
    ] {
        let o = uts(args);
        assert_eq!(code(&o), 2, "{args:?}: {}", stderr(&o));
    }
    let o = uts(&["cost", "--help"]);
    assert!(stdout(&o).contains("Examples"));
}

/// An icosphere (20480 triangles) packed by `uts pack`.
fn packed_sphere(dir: &Path) -> PathBuf {
    let m = uts_mesh::procedural::icosphere(5);
    let mut obj = String::new();
    for p in &m.positions {
        let _ = writeln!(obj, "v {} {} {}", p.x, p.y, p.z);
    }
    for t in &m.triangles {
        let _ = writeln!(obj, "f {} {} {}", t[0] + 1, t[1] + 1, t[2] + 1);
    }
    let src = dir.join("sphere.obj");
    std::fs::write(&src, obj).unwrap();
    let out = dir.join("sphere.uts");
    let o = uts(&["pack", src.to_str().unwrap(), "-o", out.to_str().unwrap()]);
    assert_eq!(code(&o), 0, "pack: {}", stderr(&o));
    out
}

#[test]
fn measure_counts_the_renderers_operations_beside_the_model() {
    let dir = tempfile::tempdir().unwrap();
    let f = packed_sphere(dir.path());
    let v = json(&[
        "cost",
        "--measure",
        f.to_str().unwrap(),
        "--width",
        "64",
        "--height",
        "48",
        "--json",
    ]);
    let ms = v["measurements"].as_array().unwrap();
    assert_eq!(ms.len(), 3);
    let mut last_k = f64::INFINITY;
    for (s, m) in ms.iter().enumerate() {
        assert_eq!(m["levels"], s as u64);
        assert_eq!(m["datapath_counters_equal"], true);
        assert_eq!(m["triangles"], 20480);
        assert_eq!(m["rays"], 64 * 48);
        let b = m["blocks"].as_array().unwrap();
        let ratio = |i: usize| b[i]["ratio"].as_f64().unwrap_or(f64::NAN);
        // Stage 1 never exceeds the model's 3 T, and the t block is exact.
        assert!(ratio(0) <= 1.0 && ratio(0) > 0.0, "{:?}", b[0]);
        assert!((ratio(3) - 1.0).abs() < 1e-12);
        // The hits equal the renderer's writes.
        assert_eq!(
            b[3]["counted_events"].as_f64(),
            m["counters"]["writes"].as_f64()
        );
        // The counted vertices are 3 per triangle that reached stage 1.
        let c = &m["counters"];
        let entered = c["triangles"].as_f64().unwrap() - c["out_of_range"].as_f64().unwrap();
        assert_eq!(b[0]["counted_events"].as_f64().unwrap(), 3.0 * entered);
        let k = m["k_op_counted"]["all"].as_f64().unwrap();
        assert!(
            k < last_k,
            "counted K_op falls with supersampling: {k} after {last_k}"
        );
        last_k = k;
    }
    // Only the sphere's front half is split and tested, so at 16 samples per
    // pixel the counted work is below (21a)'s, which splits every triangle.
    let sum = |o: &Value| {
        ["add", "mul", "div", "cmp", "shift"]
            .iter()
            .map(|k| o[*k].as_f64().unwrap())
            .sum::<f64>()
    };
    let m2 = &ms[2];
    assert!(sum(&m2["counted_total"]) < sum(&m2["model_total"]));
    let text = stdout(&uts(&[
        "cost",
        "--measure",
        f.to_str().unwrap(),
        "--width",
        "32",
        "--height",
        "24",
        "--supersample",
        "4",
    ]));
    assert!(
        text.contains("intersection tests (7)") && text.contains("(21a) tests 4^S children"),
        "{text}"
    );
}

#[test]
fn the_simulated_processor_draws_the_renderers_image() {
    let dir = tempfile::tempdir().unwrap();
    let f = packed_sphere(dir.path());
    for ss in ["1", "4", "16"] {
        let v = json(&[
            "cost",
            "--simulate",
            f.to_str().unwrap(),
            "--width",
            "64",
            "--height",
            "48",
            "--supersample",
            ss,
            "--lanes",
            "4",
            "--json",
        ]);
        let a = &v["frame"]["agreement"];
        assert_eq!(a["frames_equal"], true, "{ss}: {a}");
        assert_eq!(a["counters_equal"], true, "{ss}: {a}");
        assert!(a["covered"].as_u64().unwrap() > 500);
        let p = &v["frame"]["pipeline"];
        assert_eq!(
            p["triangles"].as_u64().unwrap()
                + v["frame"]["work"]["triangles_in_culled_blocks"]
                    .as_u64()
                    .unwrap(),
            20480
        );
        assert!(p["clocks_per_triangle_per_unit"].as_f64().unwrap() >= 1.0);
        let rows = v["table2"].as_array().unwrap();
        assert_eq!(rows.len(), 7);
        for r in rows {
            let n_t = r["target"]["n_t"].as_f64().unwrap();
            let c = r["clocks_per_triangle"].as_f64().unwrap();
            let clock = r["clock_hz_needed"].as_f64().unwrap();
            assert!((clock - n_t * c * 30.0).abs() <= 1e-6 * clock, "{r}");
            assert!(r["units_needed"].as_u64().unwrap() as f64 >= clock / 90e6);
            assert_eq!(
                r["bus_bytes_per_s_4_byte"].as_f64().unwrap(),
                n_t * 4.0 * 30.0
            );
        }
    }
    // A narrow bus slows the same stream down.
    let wide = json(&[
        "cost",
        "--simulate",
        f.to_str().unwrap(),
        "--width",
        "32",
        "--height",
        "24",
        "--no-table2",
        "--json",
    ]);
    let narrow = json(&[
        "cost",
        "--simulate",
        f.to_str().unwrap(),
        "--width",
        "32",
        "--height",
        "24",
        "--no-table2",
        "--bus-bits-per-clock",
        "4",
        "--json",
    ]);
    let cpt = |v: &Value| {
        v["frame"]["pipeline"]["clocks_per_triangle_per_unit"]
            .as_f64()
            .unwrap()
    };
    assert!(
        cpt(&narrow) > 2.0 * cpt(&wide),
        "{} vs {}",
        cpt(&narrow),
        cpt(&wide)
    );
    assert!(
        narrow["frame"]["pipeline"]["bus_stall_clocks"]
            .as_u64()
            .unwrap()
            > 0
    );
}

#[test]
fn damaged_or_missing_files_are_input_errors() {
    let dir = tempfile::tempdir().unwrap();
    let f = packed_sphere(dir.path());
    let bytes = std::fs::read(&f).unwrap();
    let cut = dir.path().join("cut.uts");
    std::fs::write(&cut, &bytes[..bytes.len() / 2]).unwrap();
    for mode in ["--measure", "--simulate"] {
        let o = uts(&[
            "cost",
            mode,
            cut.to_str().unwrap(),
            "--width",
            "16",
            "--height",
            "12",
        ]);
        assert_eq!(code(&o), 2, "{mode}: {}", stderr(&o));
        let o = uts(&["cost", mode, "/nonexistent/x.uts"]);
        assert_eq!(code(&o), 2);
    }
    let o = uts(&["cost", "--simulate", f.to_str().unwrap(), "--lanes", "0"]);
    assert_eq!(code(&o), 2, "{}", stderr(&o));
    let o = uts(&[
        "cost",
        "--measure",
        f.to_str().unwrap(),
        "--supersample",
        "64",
    ]);
    assert_eq!(code(&o), 2);
}
