//! The portable paper kernel, forced end to end with
//! `UTS_DECODE_KERNEL=portable` (its own test binary, so its own process:
//! the kernel is chosen once per process). The paper test vectors must
//! decode to their stored triangles and statistics through it too, and a
//! larger procedural mesh must decode within half an LSB of its source, as
//! through the default kernel. The unit test
//! `every_paper_kernel_agrees_with_the_checked_decoder` compares the kernels
//! with each other and with the checked decoder on random blocks.

use std::io::Cursor;
use std::path::PathBuf;

use uts_format::decoder::paper_kernel_name;
use uts_format::pack::{measure_decoded_error, pack_mesh, PackOptions};
use uts_format::{BlockReader, Profile};
use uts_mesh::procedural;

#[test]
fn the_forced_portable_kernel_decodes_the_paper_vectors_and_a_torus() {
    // The only test of this binary, so nothing decodes before this.
    std::env::set_var("UTS_DECODE_KERNEL", "portable");
    assert_eq!(paper_kernel_name(), "portable");
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../format-spec/vectors");
    for name in ["icosahedron_paper", "icosahedron_paper_m15", "escape_paper"] {
        let bytes = std::fs::read(dir.join(format!("{name}.uts"))).unwrap();
        let text = std::fs::read_to_string(dir.join(format!("{name}.json"))).unwrap();
        let want: serde_json::Value = serde_json::from_str(&text).unwrap();
        let blocks: Vec<_> = BlockReader::open(Cursor::new(&bytes))
            .unwrap()
            .map(|b| b.expect("vector decodes"))
            .collect();
        let want_blocks = want["blocks"].as_array().unwrap();
        assert_eq!(blocks.len(), want_blocks.len(), "{name}");
        for (b, w) in blocks.iter().zip(want_blocks) {
            let tris: Vec<[[i32; 3]; 3]> = serde_json::from_value(w["triangles"].clone()).unwrap();
            assert_eq!(b.triangles, tris, "{name} block {}", b.index);
            assert_eq!(
                serde_json::to_value(b.stats).unwrap(),
                w["stats"],
                "{name} block {}",
                b.index
            );
        }
    }
    let mesh = procedural::torus(1.0, 0.3, 128, 64);
    let opts = PackOptions::new(0.06).with_profile(Profile::Paper);
    let (bytes, header, _) = pack_mesh(&mesh, &opts, Vec::new()).unwrap();
    let tris = BlockReader::open(Cursor::new(&bytes))
        .unwrap()
        .read_all_triangles()
        .unwrap();
    assert_eq!(tris.len(), mesh.triangles.len());
    let err = measure_decoded_error(&mesh, &header.lattice, &tris).expect("same triangles");
    assert!(err.max_error_lsb <= 0.5 + 1e-9, "{err:?}");
}
