//! Fuzz target: arbitrary bytes into the glTF and GLB reader (both entry
//! formats; the first byte chooses). A reader may return any error, but
//! must not panic (a caught third-party panic surfaces as `ParserPanicked`,
//! which counts as a finding here).
#![no_main]

use libfuzzer_sys::fuzz_target;
use uts_io::{read_mesh_from, Format, ReadErrorKind};

fuzz_target!(|data: &[u8]| {
    let Some((&choice, rest)) = data.split_first() else {
        return;
    };
    let format = if choice & 1 == 0 {
        Format::Gltf
    } else {
        Format::Glb
    };
    if let Err(e) = read_mesh_from(rest, format) {
        assert!(
            !matches!(e.kind, ReadErrorKind::ParserPanicked { .. }),
            "{e}"
        );
    }
});
