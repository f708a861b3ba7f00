//! End-to-end tests of `uts pack`, `uts unpack`, `uts info IN.uts` and
//! `uts budget --verify`.

mod support;

use std::path::PathBuf;

use support::{code, json, s, stderr, stdout, uts, write_obj};

fn setup() -> (tempfile::TempDir, PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    let obj = dir.path().join("sphere.obj");
    write_obj(&obj, &uts_mesh::procedural::icosphere(4));
    (dir, obj)
}

#[test]
fn pack_info_unpack_roundtrip_both_profiles() {
    let (dir, obj) = setup();
    for profile in ["paper", "compact", "compact2"] {
        let out = dir.path().join(format!("{profile}.uts"));
        let o = uts(&[
            "pack",
            s(&obj),
            "-o",
            s(&out),
            "--lmax",
            "0.08",
            "--profile",
            profile,
            "--json",
        ]);
        assert_eq!(code(&o), 0, "{}", stderr(&o));
        let r = json(&o);
        assert_eq!(r["triangles"], 5120);
        assert_eq!(r["profile"], profile);
        assert!(r["max_error_dl"].as_f64().unwrap() <= 0.5 + 1e-3, "{r}");
        assert!(
            r["bits_per_triangle"].as_f64().unwrap()
                > r["bits_per_triangle_payload"].as_f64().unwrap()
        );
        assert_eq!(
            r["bytes"].as_u64().unwrap(),
            std::fs::metadata(&out).unwrap().len()
        );

        let o = uts(&["info", s(&out), "--json"]);
        assert_eq!(code(&o), 0, "{}", stderr(&o));
        let i = json(&o);
        assert_eq!(i["triangles"], 5120);
        assert_eq!(i["header"]["profile"], profile);
        // Strip-payload blocks: every block of the v1 profiles; in compact2
        // the closed sphere is covered by traversal blocks.
        let (sb, st) = (
            i["strip_blocks"].as_u64().unwrap(),
            i["strip_block_triangles"].as_u64().unwrap(),
        );
        if profile == "compact2" {
            assert!(st < 5120 / 10, "{i}");
        } else {
            assert_eq!((sb, st), (i["blocks"].as_u64().unwrap(), 5120), "{i}");
        }

        let ply = dir.path().join(format!("{profile}.ply"));
        let o = uts(&["unpack", s(&out), "-o", s(&ply), "--json"]);
        assert_eq!(code(&o), 0, "{}", stderr(&o));
        let u = json(&o);
        assert_eq!(u["triangles"], 5120);
        // Shared vertices decode identically: the sphere keeps its 2562 vertices.
        assert_eq!(u["vertices"], 2562);
        let o = uts(&["info", s(&ply), "--json"]);
        assert_eq!(code(&o), 0, "{}", stderr(&o));
    }
}

#[test]
fn compact_is_smaller_than_paper_and_zstd_smaller_still() {
    let (dir, obj) = setup();
    let mut bits = Vec::new();
    for extra in [
        &["--profile", "paper"][..],
        &["--profile", "compact"],
        &["--profile", "compact", "--zstd", "19"],
    ] {
        let out = dir.path().join("x.uts");
        let mut a = vec!["pack", s(&obj), "-o", s(&out), "--lmax", "0.08", "--json"];
        a.extend_from_slice(extra);
        let o = uts(&a);
        assert_eq!(code(&o), 0, "{}", stderr(&o));
        bits.push(json(&o)["bits_per_triangle"].as_f64().unwrap());
    }
    assert!(bits[1] < bits[0] && bits[2] < bits[1], "{bits:?}");
}

#[test]
fn output_is_deterministic_and_stdout_matches_the_file() {
    let (dir, obj) = setup();
    let a = dir.path().join("a.uts");
    let b = dir.path().join("b.uts");
    for p in [&a, &b] {
        assert_eq!(
            code(&uts(&["pack", s(&obj), "-o", s(p), "--lmax", "0.08"])),
            0
        );
    }
    let bytes = std::fs::read(&a).unwrap();
    assert_eq!(bytes, std::fs::read(&b).unwrap());
    let o = uts(&["pack", s(&obj), "-o", "-", "--lmax", "0.08"]);
    assert_eq!(code(&o), 0);
    assert_eq!(o.stdout, bytes, "stdout differs from the file");
}

#[test]
fn unpack_reads_stdin() {
    let (dir, obj) = setup();
    let packed = dir.path().join("a.uts");
    assert_eq!(
        code(&uts(&[
            "pack",
            s(&obj),
            "-o",
            s(&packed),
            "--lmax",
            "0.08",
            "--zstd",
            "3"
        ])),
        0
    );
    let ply = dir.path().join("a.ply");
    let o = std::process::Command::new(support::uts_bin())
        .args(["unpack", "-", "-o", s(&ply), "--json"])
        .stdin(std::fs::File::open(&packed).unwrap())
        .output()
        .unwrap();
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    assert_eq!(json(&o)["triangles"], 5120);
}

#[test]
fn budget_verify_reports_and_strict_fails_over_budget() {
    let (dir, obj) = setup();
    let paper = dir.path().join("paper.uts");
    let compact = dir.path().join("compact.uts");
    assert_eq!(
        code(&uts(&[
            "pack",
            s(&obj),
            "-o",
            s(&paper),
            "--lmax",
            "0.08",
            "--profile",
            "paper"
        ])),
        0
    );
    assert_eq!(
        code(&uts(&[
            "pack",
            s(&obj),
            "-o",
            s(&compact),
            "--lmax",
            "0.08"
        ])),
        0
    );
    let o = uts(&["budget", "--verify", s(&paper), "--json"]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let r = json(&o);
    assert_eq!(r["record_budget_bits"], 16);
    assert_eq!(r["triangles"], 5120);
    assert_eq!(r["buses"].as_array().unwrap().len(), 6);
    assert_eq!(
        r["within_budget"], false,
        "19-bit paper records exceed VT = 16 at M = 25"
    );
    // --strict: exit 1 over budget, 0 within.
    assert_eq!(
        code(&uts(&["budget", "--verify", s(&paper), "--strict"])),
        1
    );
    let o = uts(&["budget", "--verify", s(&compact), "--strict", "--json"]);
    assert_eq!(code(&o), 0, "{}", stdout(&o));
    // M = 15 makes the 16-bit paper record hold.
    let p15 = dir.path().join("p15.uts");
    assert_eq!(
        code(&uts(&[
            "pack",
            s(&obj),
            "-o",
            s(&p15),
            "--lmax",
            "0.08",
            "--profile",
            "paper",
            "--m",
            "15"
        ])),
        0
    );
    let r = json(&uts(&["budget", "--verify", s(&p15), "--json"]));
    assert_eq!(r["record_budget_bits"], 13, "3 ceil(log2 15) + 1");
}

#[test]
fn corrupt_input_is_exit_code_2_with_block_and_byte() {
    let (dir, obj) = setup();
    let packed = dir.path().join("a.uts");
    assert_eq!(
        code(&uts(&["pack", s(&obj), "-o", s(&packed), "--lmax", "0.08"])),
        0
    );
    let mut bytes = std::fs::read(&packed).unwrap();
    bytes[128 + 60] ^= 0x01;
    let bad = dir.path().join("bad.uts");
    std::fs::write(&bad, &bytes).unwrap();
    for args in [
        vec!["unpack", s(&bad), "-o", "x.ply"],
        vec!["info", s(&bad)],
        vec!["budget", "--verify", s(&bad)],
    ] {
        let o = uts(&args);
        assert_eq!(code(&o), 2, "{args:?}: {}", stderr(&o));
        assert!(
            stderr(&o).contains("block 0") && stderr(&o).contains("byte 128"),
            "{}",
            stderr(&o)
        );
    }
}

#[test]
fn failed_pack_leaves_existing_output_untouched() {
    let (dir, _obj) = setup();
    let out = dir.path().join("keep.uts");
    std::fs::write(&out, b"keep").unwrap();
    let bad = dir.path().join("bad.obj");
    std::fs::write(&bad, "v 0 0 0\nv 1 0 0\nf 1 2 9\n").unwrap();
    let o = uts(&["pack", s(&bad), "-o", s(&out), "--lmax", "0.1"]);
    assert_eq!(code(&o), 2, "{}", stderr(&o));
    assert_eq!(std::fs::read(&out).unwrap(), b"keep");
    let leftovers: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().contains(".tmp"))
        .collect();
    assert!(leftovers.is_empty());
}

#[test]
fn help_has_examples() {
    for cmd in ["pack", "unpack"] {
        let o = uts(&[cmd, "--help"]);
        assert_eq!(code(&o), 0);
        assert!(stdout(&o).contains("Examples:"), "{cmd}");
    }
}

#[test]
fn shared_bunny_packs_within_half_an_lsb() {
    let Some(data) = support::test_data("shared_bunny_packs_within_half_an_lsb") else {
        return;
    };
    let Some(bunny) = std::fs::read_dir(&data)
        .unwrap()
        .filter_map(|e| e.ok())
        .map(|e| e.path())
        .find(|p| {
            p.file_name()
                .unwrap()
                .to_string_lossy()
                .starts_with("bunny")
        })
    else {
        eprintln!("SKIPPED: no bunny in {}", data.display());
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("bunny.uts");
    for profile in ["paper", "compact"] {
        let o = uts(&[
            "pack",
            s(&bunny),
            "-o",
            s(&out),
            "--profile",
            profile,
            "--json",
        ]);
        assert_eq!(code(&o), 0, "{}", stderr(&o));
        let r = json(&o);
        assert!(r["max_error_dl"].as_f64().unwrap() <= 0.5 + 1e-3, "{r}");
        let o = uts(&["budget", "--verify", s(&out), "--json"]);
        assert_eq!(code(&o), 0, "{}", stderr(&o));
    }
}
