//! Criterion bench of the block decoder (format-spec §10) on a procedural
//! torus of 262 144 triangles, both profiles: the `BlockReader` iterator
//! (one new `DecodedBlock` per block) against `BlockReader::next_into` (one
//! reused `DecodedBlock`), throughput in triangles. Run with
//! `cargo bench -p uts-format --bench decode`.

use std::io::Cursor;

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use uts_format::pack::{pack_mesh, PackOptions};
use uts_format::{BlockReader, DecodedBlock, Profile};
use uts_mesh::procedural;

fn decode(c: &mut Criterion) {
    let mesh = procedural::torus(1.0, 0.3, 512, 256);
    let triangles = mesh.triangles.len() as u64;
    let mut g = c.benchmark_group("decode");
    g.throughput(Throughput::Elements(triangles));
    g.sample_size(20);
    for (name, profile) in [("paper", Profile::Paper), ("compact", Profile::Compact)] {
        let opts = PackOptions::new(0.015).with_profile(profile);
        let (bytes, _, _) = pack_mesh(&mesh, &opts, Vec::new()).expect("packs");
        g.bench_function(format!("{name}/iterator"), |b| {
            b.iter(|| {
                let mut n = 0usize;
                for block in BlockReader::open(Cursor::new(&bytes)).expect("opens") {
                    n += block.expect("decodes").triangles.len();
                }
                assert_eq!(n as u64, triangles);
            })
        });
        let mut block = DecodedBlock::empty();
        g.bench_function(format!("{name}/next_into"), |b| {
            b.iter(|| {
                let mut n = 0usize;
                let mut r = BlockReader::open(Cursor::new(&bytes)).expect("opens");
                while r.next_into(&mut block).expect("decodes") {
                    n += block.triangles.len();
                }
                assert_eq!(n as u64, triangles);
            })
        });
    }
    g.finish();
}

criterion_group!(benches, decode);
criterion_main!(benches);
