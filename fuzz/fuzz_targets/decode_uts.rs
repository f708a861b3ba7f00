//! Fuzz target: any bytes given to the packed-format decoders (sequential
//! and random access) end in blocks or a typed error, never a panic, a hang
//! or an allocation the input cannot back.
#![no_main]

use std::io::Cursor;

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(reader) = uts_format::BlockReader::open(Cursor::new(data)) {
        for block in reader {
            if block.is_err() {
                break;
            }
        }
    }
    if let Ok(mut r) = uts_format::IndexedReader::open(Cursor::new(data)) {
        let n = r.totals().blocks.min(64);
        for i in 0..n {
            let _ = r.block(i);
        }
    }
});
