//! Fuzz target: the fused paper decoder (`StripVisitor`, the vertex list
//! and corner indices the renderer draws from) on any bytes as a file never
//! panics or hangs, and it is a differential of the indexed reader: a block
//! it decodes has exactly the triangles, box and cone `IndexedReader`
//! decodes for it, a block it culls is one `IndexedReader` accepts with the
//! same triangle count, and every corner index points into the vertex list.
//! It may fall back on a block `IndexedReader` accepts (that is its
//! contract), never accept one `IndexedReader` rejects.
#![no_main]

use std::io::Cursor;

use libfuzzer_sys::fuzz_target;
use uts_format::{IndexedReader, IndexedStrips, StripVisitor, Visited};

fuzz_target!(|data: &[u8]| {
    let Ok(mut ir) = IndexedReader::open(Cursor::new(data)) else {
        return;
    };
    let Some(mut v) = StripVisitor::new(&ir, Cursor::new(data)) else {
        return;
    };
    let n = (ir.index().len() as u32).min(64);
    // One output reused across blocks, as the renderer does.
    let mut out = IndexedStrips::new();
    for i in 0..n {
        // Blocks alternately decoded and culled, plus every block decoded
        // once more after a cull (the cull leaves `out` emptied).
        for cull in [i % 2 == 1, false] {
            match v.block_unless(i, &mut out, |_, _| cull) {
                Visited::Fallback => {}
                Visited::Decoded => {
                    assert!(!cull);
                    let b = ir
                        .block(i)
                        .expect("the visitor decoded a block the indexed reader rejects");
                    let n_points = out.xy().len();
                    assert_eq!(n_points, out.z().len());
                    assert!(out
                        .corners()
                        .iter()
                        .all(|c| c[3] == 0 && c[..3].iter().all(|&k| (k as usize) < n_points)));
                    assert_eq!(out.triangles(), b.triangles, "block {i}");
                    assert_eq!(out.bbox_lsb, b.bbox_lsb, "block {i}");
                    assert_eq!(out.normal_cone, b.normal_cone, "block {i}");
                }
                Visited::Culled(count) => {
                    assert!(cull);
                    assert!(out.corners().is_empty());
                    let mut b = uts_format::DecodedBlock::empty();
                    let decoded = ir
                        .block_into_unless(i, &mut b, |_, _| true)
                        .expect("the visitor culled a block the indexed reader rejects");
                    assert!(!decoded);
                    assert_eq!(Some(count), ir.block_triangles(i), "block {i}");
                    assert_eq!(out.bbox_lsb, b.bbox_lsb, "block {i}");
                    assert_eq!(out.normal_cone, b.normal_cone, "block {i}");
                }
            }
        }
    }
});
