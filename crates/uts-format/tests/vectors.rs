//! The test vectors of `format-spec/vectors/`: each `NAME.uts` must be
//! exactly what the encoder writes for its source mesh, and must decode to
//! exactly `NAME.json`. Changing a vector means a format version bump.
//! Vectors of older versions stay as regression vectors and never change;
//! `UTS_WRITE_VECTORS=1 cargo test -p uts-format --test vectors` writes the
//! vectors whose files are missing (new ones, after a version bump).

use std::io::Cursor;
use std::path::PathBuf;

use uts_format::pack::{pack_mesh, PackOptions};
use uts_format::{BlockReader, IndexedReader, Profile};
use uts_mesh::{procedural, Mesh};

fn dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../format-spec/vectors")
}

fn spike_grid() -> Mesh {
    let mut m = procedural::grid(4, 3, 0.01);
    m.positions[7].z = 0.2;
    m
}

/// A smaller spike: its residual needs more bits than the block's residual
/// widths but fewer than `w_base` (the escape carries an offset).
fn low_spike_grid() -> Mesh {
    let mut m = procedural::grid(8, 6, 0.01);
    m.positions[30].z = 0.03;
    m
}

/// Vectors of an older version that the current encoder no longer writes
/// (it writes compact2 as version 3): decoded and checked, not re-encoded.
const DECODE_ONLY: [&str; 4] = [
    "icosahedron_compact2",
    "icosphere_compact2",
    "escape_compact2",
    "escape_offset_compact2",
];

/// (name, source mesh, options) of every vector.
fn vectors() -> Vec<(&'static str, Mesh, PackOptions)> {
    let ico = procedural::icosahedron();
    let lmax = uts_format::pack::longest_edge_m(&ico);
    vec![
        (
            "icosahedron_paper",
            ico.clone(),
            PackOptions::new(lmax)
                .with_profile(Profile::Paper)
                .with_block_triangles(8),
        ),
        (
            "icosahedron_compact",
            ico.clone(),
            PackOptions::new(lmax)
                .with_profile(Profile::Compact)
                .with_block_triangles(8),
        ),
        (
            "icosahedron_paper_m15",
            ico,
            PackOptions::new(lmax)
                .with_profile(Profile::Paper)
                .with_m(15.0),
        ),
        (
            "escape_paper",
            spike_grid(),
            PackOptions::new(0.0142).with_profile(Profile::Paper),
        ),
        (
            "escape_compact",
            spike_grid(),
            PackOptions::new(0.0142).with_profile(Profile::Compact),
        ),
        // Version 2 (profile compact2).
        (
            "icosahedron_compact2",
            procedural::icosahedron(),
            PackOptions::new(lmax)
                .with_profile(Profile::Compact2)
                .with_block_triangles(8),
        ),
        (
            "icosphere_compact2",
            procedural::icosphere(2),
            PackOptions::new(lmax / 4.0).with_profile(Profile::Compact2),
        ),
        (
            "escape_compact2",
            spike_grid(),
            PackOptions::new(0.0142).with_profile(Profile::Compact2),
        ),
        (
            "escape_offset_compact2",
            low_spike_grid(),
            PackOptions::new(0.0142).with_profile(Profile::Compact2),
        ),
        // Version 3 (profile compact2: the version-3 traversal code; and
        // transport 2, split zstd).
        (
            "icosahedron_compact2_v3",
            procedural::icosahedron(),
            PackOptions::new(lmax)
                .with_profile(Profile::Compact2)
                .with_block_triangles(8),
        ),
        (
            "icosphere_compact2_v3",
            procedural::icosphere(2),
            PackOptions::new(lmax / 4.0).with_profile(Profile::Compact2),
        ),
        (
            "escape_compact2_v3",
            spike_grid(),
            PackOptions::new(0.0142).with_profile(Profile::Compact2),
        ),
        (
            "escape_offset_compact2_v3",
            low_spike_grid(),
            PackOptions::new(0.0142).with_profile(Profile::Compact2),
        ),
        (
            "icosphere_compact2_split",
            procedural::icosphere(2),
            PackOptions::new(lmax / 4.0)
                .with_profile(Profile::Compact2)
                .with_zstd(19),
        ),
        (
            "escape_compact2_split",
            spike_grid(),
            PackOptions::new(0.0142)
                .with_profile(Profile::Compact2)
                .with_zstd(19),
        ),
        (
            "escape_offset_compact2_split",
            low_spike_grid(),
            PackOptions::new(0.0142)
                .with_profile(Profile::Compact2)
                .with_zstd(19),
        ),
    ]
}

/// The decoded content of a file as JSON text (one line per triangle).
fn decoded_json(bytes: &[u8]) -> String {
    let r = BlockReader::open(Cursor::new(bytes)).expect("vector opens");
    let header = serde_json::to_string(r.header()).unwrap();
    let mut s = format!("{{\n\"header\": {header},\n\"blocks\": [\n");
    let blocks: Vec<_> = r.map(|b| b.expect("vector decodes")).collect();
    for (i, b) in blocks.iter().enumerate() {
        s += &format!(
            "{{\"index\": {}, \"bbox_lsb\": {:?}, \"normal_cone\": {}, \"stats\": {},\n\"triangles\": [\n",
            b.index,
            b.bbox_lsb,
            serde_json::to_string(&b.normal_cone).unwrap(),
            serde_json::to_string(&b.stats).unwrap()
        );
        for (j, t) in b.triangles.iter().enumerate() {
            s += &format!(
                "{:?}{}\n",
                t,
                if j + 1 < b.triangles.len() { "," } else { "" }
            );
        }
        s += &format!("]}}{}\n", if i + 1 < blocks.len() { "," } else { "" });
    }
    s += "]\n}\n";
    s
}

#[test]
fn vectors_are_byte_exact_and_decode_to_their_triangles() {
    let write = std::env::var_os("UTS_WRITE_VECTORS").is_some();
    for (name, mesh, opts) in vectors() {
        let (bytes, _, _) = pack_mesh(&mesh, &opts, Vec::new()).unwrap();
        let uts = dir().join(format!("{name}.uts"));
        let json = dir().join(format!("{name}.json"));
        let reencode = !DECODE_ONLY.contains(&name);
        if write && reencode && !uts.exists() {
            std::fs::create_dir_all(dir()).unwrap();
            std::fs::write(&uts, &bytes).unwrap();
            std::fs::write(&json, decoded_json(&bytes)).unwrap();
        }
        let stored = std::fs::read(&uts).unwrap_or_else(|e| panic!("{}: {e}", uts.display()));
        if reencode {
            assert_eq!(
                stored, bytes,
                "{name}.uts differs from what the encoder writes: bump the version"
            );
        } else {
            assert_ne!(stored[4], bytes[4], "{name}: an older version");
        }
        let text = std::fs::read_to_string(&json).unwrap();
        assert_eq!(
            text,
            decoded_json(&stored),
            "{name}.json differs from the decoded vector"
        );
        // The JSON is valid and random access agrees.
        let v: serde_json::Value = serde_json::from_str(&text).unwrap();
        let n: usize = v["blocks"]
            .as_array()
            .unwrap()
            .iter()
            .map(|b| b["triangles"].as_array().unwrap().len())
            .sum();
        assert_eq!(n, mesh.triangles.len());
        if opts.transport == uts_format::Transport::Raw {
            let ir = IndexedReader::open(Cursor::new(&stored)).unwrap();
            assert_eq!(ir.totals().triangles as usize, n);
        }
    }
}

#[test]
fn vectors_reject_every_truncation_and_bit_flip() {
    for (name, _, _) in vectors() {
        let Ok(bytes) = std::fs::read(dir().join(format!("{name}.uts"))) else {
            panic!("missing vector {name}");
        };
        for n in 0..bytes.len() {
            assert!(
                BlockReader::open(Cursor::new(&bytes[..n]))
                    .and_then(|r| r.read_all_triangles())
                    .is_err(),
                "{name}: prefix {n} decoded"
            );
        }
        for bit in 0..bytes.len() * 8 {
            let mut c = bytes.clone();
            c[bit / 8] ^= 1 << (bit % 8);
            assert!(
                BlockReader::open(Cursor::new(&c))
                    .and_then(|r| r.read_all_triangles())
                    .is_err(),
                "{name}: flip of bit {bit} decoded"
            );
        }
    }
}
