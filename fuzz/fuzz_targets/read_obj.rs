//! Fuzz target: arbitrary bytes into the Obj reader. A reader may return
//! any error, but must not panic (a caught third-party panic surfaces as
//! `ParserPanicked`, which counts as a finding here).
#![no_main]

use libfuzzer_sys::fuzz_target;
use uts_io::{read_mesh_from, Format, ReadErrorKind};

fuzz_target!(|data: &[u8]| {
    if let Err(e) = read_mesh_from(data, Format::Obj) {
        assert!(
            !matches!(e.kind, ReadErrorKind::ParserPanicked { .. }),
            "{e}"
        );
    }
});
