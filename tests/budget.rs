//! End-to-end tests of `uts budget`: the article's tables, the budget of an
//! object and of a mesh file, the view-profile options, exit codes and the
//! JSON shape.

mod support;

use serde_json::Value;
use support::{code, stderr, stdout, test_data, uts};

fn json(args: &[&str]) -> Value {
    let o = uts(args);
    assert_eq!(code(&o), 0, "uts {args:?}: {}", stderr(&o));
    serde_json::from_str(&stdout(&o))
        .unwrap_or_else(|e| panic!("uts {args:?}: not one JSON object: {e}"))
}

fn f(v: &Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

#[test]
fn tables_reproduce_table_1() {
    let v = json(&["budget", "--json"]);
    assert_eq!(v["mode"], "tables");
    let rows = v["table1"]["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 6);
    let printed = ["3.3e7", "6.6e7", "1.32e8", "1.4e8", "2.11e8", "3.54e8"];
    for (row, p) in rows.iter().zip(printed) {
        let c = &row["n_t"];
        assert_eq!(c["printed"], p);
        assert_ne!(c["agreement"], "disagrees", "{row}");
        // Three significant digits: within half a unit of the third digit.
        let computed = f(&c["computed"]);
        let bus_bytes = f(&row["bus"]["bytes_per_s"]);
        assert!(rel(computed, bus_bytes * 0.033 / 2.0) < 1e-12);
        assert!(rel(computed, p.parse::<f64>().unwrap()) < 0.006, "{row}");
    }
}

#[test]
fn tables_reproduce_table_2() {
    let v = json(&["budget", "--json"]);
    let objs = v["table2"]["objects"].as_array().unwrap();
    assert_eq!(objs.len(), 2);
    for (o, name, nt, b) in [
        (&objs[0], "human", 1.1e6, 127.16),
        (&objs[1], "aircraft", 4.2e6, 485.51),
    ] {
        assert_eq!(o["name"], name);
        assert!(rel(f(&o["n_t"]["computed"]), nt) < 0.03, "{name}");
        // B_data at 4 bytes per triangle in MiB/s from the printed N_t.
        assert!(
            (f(&o["b_data_mib_per_s_chained"]["computed"]) - b).abs() < 0.005,
            "{name}"
        );
        assert_eq!(o["b_data_mib_per_s_chained"]["agreement"], "rounded");
    }
    assert_eq!(v["table2"]["bytes_per_triangle"], 4.0);
    assert_eq!(v["table2"]["megabyte_bytes"], 1_048_576.0);
    assert_eq!(v["table2"]["rays"], 786_432);
    // N_sub rows: Sierpinski levels and the flagged aircraft cell.
    let levels: Vec<u64> = objs
        .iter()
        .flat_map(|o| {
            o["rows"]
                .as_array()
                .unwrap()
                .iter()
                .map(|r| r["sierpinski_levels"].as_u64().unwrap())
        })
        .collect();
    assert_eq!(levels, [0, 1, 0, 0, 1, 0, 0]);
    let aircraft_sub4 = &objs[1]["rows"][1];
    assert_eq!(aircraft_sub4["n_t_max_chained"]["printed"], "16.4e6");
    assert_eq!(f(&aircraft_sub4["n_t_max_chained"]["computed"]), 16.8e6);
    assert_eq!(aircraft_sub4["n_t_max_chained"]["agreement"], "disagrees");
    let flagged: Vec<&str> = v["flagged"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s.as_str().unwrap())
        .collect();
    assert!(
        flagged
            .iter()
            .any(|s| s.contains("aircraft D = 20 m N_sub = 4 N_t^max (4^k x printed N_t)")),
        "{flagged:?}"
    );
    // The chained N_t^max cells of the other six rows agree.
    assert_eq!(
        flagged
            .iter()
            .filter(|s| s.contains("4^k x printed"))
            .count(),
        1
    );
}

#[test]
fn tables_show_the_article_bit_widths() {
    let v = json(&["budget", "--json"]);
    let e = &v["article_example"];
    assert_eq!(e["n_vertex_bits"], 15);
    assert_eq!(e["n_offset_bits"], 5);
    assert_eq!(e["record"]["signed_component_bits"], 6);
    assert_eq!(e["record"]["needed_bits"], 19);
    assert_eq!(e["record"]["fits_article_record"], false);
    assert!(v["article_example_verdict"]
        .as_str()
        .unwrap()
        .starts_with("No:"));
}

#[test]
fn tables_human_output_is_aligned_and_complete() {
    let o = uts(&["budget"]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let s = stdout(&o);
    for needle in [
        "Table 1",
        "FB-DIMM 566/667",
        "3.54e8",
        "truncated",
        "Table 2",
        "127.16",
        "485.51",
        "16.4e6",
        "4 bytes per triangle",
        "n_vertex = ceil(log2(l_TS / dl)) = 15",
        "= 5 (18)",
        "Flagged cells",
    ] {
        assert!(s.contains(needle), "missing {needle:?} in\n{s}");
    }
    // Aligned: Table 1's header, rule and six rows (right-aligned) have one length.
    let table1 = &s[..s.find("\nTable 2").unwrap()];
    let lens: Vec<usize> = table1.lines().skip(2).map(|l| l.chars().count()).collect();
    assert_eq!(lens.len(), 8, "{table1}");
    assert!(lens.iter().all(|&n| n == lens[0]), "{lens:?}\n{table1}");
}

#[test]
fn object_by_numbers_matches_hand_values() {
    let v = json(&[
        "budget",
        "--size-m",
        "1.8",
        "--area-m2",
        "1.8",
        "--dmin-m",
        "2",
        "--json",
    ]);
    assert_eq!(v["mode"], "object");
    let b = &v["budget"];
    assert_eq!(b["dmin_source"], "explicit");
    // Lmax = 4 tan(1/2048) = 1.9531252e-3 m; N_t = 1.8 / (0.4330127 Lmax^2) = 1.089712e6.
    assert!(rel(f(&b["lmax_m"]), 1.953_125_155e-3) < 1e-8);
    assert!(rel(f(&b["ideal_triangles"]), 1.089_712e6) < 1e-6);
    let layouts = b["layouts"].as_array().unwrap();
    let t2 = layouts
        .iter()
        .find(|l| l["layout"] == "table2_4_byte")
        .unwrap();
    assert!((f(&t2["bandwidth_mib_per_s"]) - 125.97).abs() < 0.01);
    assert_eq!(t2["buses"].as_array().unwrap().len(), 6);
    assert_eq!(v["profile"]["alpha_source"], "article");
    // The article's screen: uniform 1/1024, centre 2 atan(tan(0.375) / 768),
    // corner = angle between the rays through (510.5, 383.5) and (511.5, 383.5) px
    // at f = 384 / tan(0.375) px = 7.70816e-4 rad (computed by hand with acos).
    let ad = &v["alpha_derivations"];
    assert_eq!(f(&ad["uniform_rad"]), 1.0 / 1024.0);
    assert!(rel(f(&ad["centre_rad"]), 2.0 * (0.375f64.tan() / 768.0).atan()) < 1e-12);
    assert!(rel(f(&ad["corner_rad"]), 7.708_160e-4) < 1e-6);
}

#[test]
fn mesh_budget_of_a_unit_cube() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("cube.obj");
    let mut obj = String::new();
    for (x, y, z) in [
        (0, 0, 0),
        (1, 0, 0),
        (1, 1, 0),
        (0, 1, 0),
        (0, 0, 1),
        (1, 0, 1),
        (1, 1, 1),
        (0, 1, 1),
    ] {
        obj.push_str(&format!("v {x} {y} {z}\n"));
    }
    for q in [
        "1 4 3 2", "5 6 7 8", "1 2 6 5", "2 3 7 6", "3 4 8 7", "4 1 5 8",
    ] {
        obj.push_str(&format!("f {q}\n"));
    }
    std::fs::write(&path, obj).unwrap();
    let v = json(&["budget", path.to_str().unwrap(), "--json"]);
    assert_eq!(v["mode"], "mesh");
    let b = &v["budget"];
    let l_ts = 3f64.sqrt();
    assert!(rel(f(&b["object"]["l_ts_m"]), l_ts) < 1e-6);
    assert!(rel(f(&b["object"]["area_m2"]), 6.0) < 1e-6);
    // (15): Dmin = sqrt 3 / (2 tan 0.375); (1): Lmax = 2 Dmin tan(1/2048).
    let dmin = l_ts / (2.0 * 0.375f64.tan());
    let lmax = 2.0 * dmin * (0.5f64 / 1024.0).tan();
    assert_eq!(b["dmin_source"], "fit_to_screen");
    assert!(rel(f(&b["dmin_m"]), dmin) < 1e-6);
    assert!(rel(f(&b["lmax_m"]), lmax) < 1e-6);
    assert!(rel(f(&b["dl_m"]), lmax / 25.0) < 1e-6);
    assert_eq!(b["n_vertex_bits"], 15);
    assert_eq!(b["n_offset_bits"], 5);
    assert!(
        rel(
            f(&b["ideal_triangles"]),
            6.0 / (0.75f64.sqrt() / 2.0 * lmax * lmax)
        ) < 1e-6
    );
    assert_eq!(v["mesh"]["triangles"], 12);
    let sd = &v["subdivision"];
    assert!(rel(f(&sd["max_edge_m"]), 2f64.sqrt()) < 1e-6);
    assert_eq!(sd["is_ultimate"], false);
    assert_eq!(sd["levels"], (2f64.sqrt() / lmax).log2().ceil() as u64);
}

#[test]
fn profile_file_and_flag_overrides() {
    let dir = tempfile::tempdir().unwrap();
    let view = dir.path().join("hd.toml");
    std::fs::write(
        &view,
        "width_px = 1920\nheight_px = 1080\nfov_deg = 40\nm = 10\nframe_ms = 16.7\n",
    )
    .unwrap();
    let args = [
        "budget",
        "--size-m",
        "1",
        "--area-m2",
        "1",
        "--view",
        view.to_str().unwrap(),
        "--json",
    ];
    let v = json(&args);
    assert_eq!(v["profile"]["screen_px"], serde_json::json!([1920, 1080]));
    assert_eq!(v["profile"]["m"], 10.0);
    // The screen changed and no alpha was given: corner derivation.
    assert_eq!(v["profile"]["alpha_source"]["derived"], "corner");
    let mut with_flags = args.to_vec();
    with_flags.extend(["--m", "32", "--alpha-from", "uniform"]);
    let v = json(&with_flags);
    assert_eq!(v["profile"]["m"], 32.0);
    assert_eq!(v["profile"]["alpha_source"]["derived"], "uniform");
    assert!(rel(f(&v["profile"]["alpha_rad"]), 40f64.to_radians() / 1080.0) < 1e-12);
    assert_eq!(v["budget"]["n_offset_bits"], 5);
    assert!((f(&v["profile"]["frame_s"]) - 0.0167).abs() < 1e-12);
}

#[test]
fn bad_input_exits_2_with_a_message() {
    let dir = tempfile::tempdir().unwrap();
    let unknown = dir.path().join("unknown.toml");
    std::fs::write(&unknown, "colour = 3\n").unwrap();
    let bad_mesh = dir.path().join("bad.obj");
    std::fs::write(&bad_mesh, "v 0 0 nan\nv 1 0 0\nv 0 1 0\nf 1 2 3\n").unwrap();
    let missing = dir.path().join("missing.obj");
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (
            vec![
                "budget",
                "--size-m",
                "1",
                "--area-m2",
                "1",
                "--width",
                "1023",
            ],
            "even",
        ),
        (
            vec!["budget", "--size-m", "1", "--area-m2", "1", "--height", "0"],
            "even",
        ),
        (
            vec![
                "budget",
                "--size-m",
                "1",
                "--area-m2",
                "1",
                "--fov-deg",
                "200",
            ],
            "fov_deg",
        ),
        (
            vec![
                "budget",
                "--size-m",
                "1",
                "--area-m2",
                "1",
                "--alpha-rad",
                "-1",
            ],
            "alpha_rad",
        ),
        (
            vec!["budget", "--size-m", "1", "--area-m2", "1", "--dmin-m", "0"],
            "dmin_m",
        ),
        (
            vec!["budget", "--size-m", "1", "--area-m2", "1", "--m", "1"],
            "m = 1",
        ),
        (
            vec![
                "budget",
                "--size-m",
                "1",
                "--area-m2",
                "1",
                "--frame-ms",
                "nan",
            ],
            "frame_ms",
        ),
        (vec!["budget", "--size-m", "-1", "--area-m2", "1"], "size"),
        (
            vec![
                "budget",
                "--size-m",
                "1",
                "--area-m2",
                "1",
                "--view",
                unknown.to_str().unwrap(),
            ],
            "colour",
        ),
        (
            vec![
                "budget",
                "--size-m",
                "1",
                "--area-m2",
                "1",
                "--view",
                "/nonexistent/v.toml",
            ],
            "cannot read",
        ),
        (
            vec!["budget", "--width", "1920"],
            "view options apply to a MESH",
        ),
        (vec!["budget", missing.to_str().unwrap()], "missing.obj"),
        (vec!["budget", bad_mesh.to_str().unwrap()], "bad.obj"),
        (
            vec!["budget", "--alpha-rad", "0.001", "--alpha-from", "corner"],
            "cannot be used with",
        ),
    ];
    for (args, needle) in cases {
        let o = uts(&args);
        assert_eq!(
            code(&o),
            2,
            "uts {args:?}: stdout {} stderr {}",
            stdout(&o),
            stderr(&o)
        );
        assert!(
            stderr(&o).contains(needle),
            "uts {args:?}: {:?} not in {}",
            needle,
            stderr(&o)
        );
    }
}

#[test]
fn help_has_examples() {
    let o = uts(&["budget", "--help"]);
    assert_eq!(code(&o), 0);
    let s = stdout(&o);
    assert!(
        s.contains("Examples:") && s.contains("uts budget bunny.obj") && s.contains("--alpha-from")
    );
}

#[test]
fn shared_meshes_get_a_budget() {
    let Some(data) = test_data("shared_meshes_get_a_budget") else {
        return;
    };
    for name in ["stanford-bunny.obj", "suzanne.obj"] {
        let path = data.join(name);
        let v = json(&["budget", path.to_str().unwrap(), "--json"]);
        let b = &v["budget"];
        // Dmin fitted by (15) on the article's screen: l_TS / dl = M tan(beta/2) / tan(alpha/2)
        // = 20153.7 whatever the mesh, so 15 bits (16) and 5 bits (18).
        assert_eq!(b["n_vertex_bits"], 15, "{name}");
        assert_eq!(b["n_offset_bits"], 5, "{name}");
        let l = f(&b["object"]["l_ts_m"]);
        assert!(
            l > 0.0 && l <= f(&b["object"]["aabb_diagonal_m"]) * (1.0 + 1e-12),
            "{name}"
        );
        assert!(f(&b["ideal_triangles"]) > 0.0);
    }
}
