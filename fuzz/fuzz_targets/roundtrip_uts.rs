//! Fuzz target: encode → decode roundtrip of the packed format. The bytes
//! become a small mesh (vertices from 16-bit coordinates, triangles from
//! index bytes) and options (profile, M, block size); the decoded triangles
//! must be the input snapped to the lattice, within dl/2.
#![no_main]

use glam::Vec3;
use libfuzzer_sys::fuzz_target;
use uts_format::pack::{measure_decoded_error, pack_mesh, PackOptions};
use uts_format::{BlockReader, Profile};
use uts_mesh::Mesh;

fuzz_target!(|data: &[u8]| {
    if data.len() < 4 + 6 * 3 + 3 {
        return;
    }
    let (opts, rest) = data.split_at(4);
    let nv = (opts[0] as usize % 32) + 3;
    let need = nv * 6;
    if rest.len() < need + 3 {
        return;
    }
    let (vb, tb) = rest.split_at(need);
    let positions: Vec<Vec3> = vb
        .chunks_exact(6)
        .map(|c| {
            let f = |i: usize| i16::from_le_bytes([c[i], c[i + 1]]) as f32 / 64.0;
            Vec3::new(f(0), f(2), f(4))
        })
        .collect();
    let triangles: Vec<[u32; 3]> = tb
        .chunks_exact(3)
        .map(|c| {
            [
                c[0] as u32 % nv as u32,
                c[1] as u32 % nv as u32,
                c[2] as u32 % nv as u32,
            ]
        })
        .collect();
    if triangles.is_empty() {
        return;
    }
    let mesh = Mesh::new(positions, triangles);
    let profile = match opts[1] % 3 {
        0 => Profile::Paper,
        1 => Profile::Compact,
        _ => Profile::Compact2,
    };
    let m = 2.0 + (opts[2] % 63) as f64;
    let lmax = 0.5 + opts[3] as f64;
    let mut o = PackOptions::new(lmax)
        .with_profile(profile)
        .with_m(m)
        .with_block_triangles(1 + (opts[1] as u32 >> 1));
    if opts[0] & 0x80 != 0 {
        o = o.with_zstd(1);
    }
    let (bytes, header, _) = pack_mesh(&mesh, &o, Vec::new()).expect("a valid mesh packs");
    let tris = BlockReader::open(std::io::Cursor::new(&bytes))
        .and_then(|r| r.read_all_triangles())
        .expect("what the encoder writes decodes");
    let rep =
        measure_decoded_error(&mesh, &header.lattice, &tris).expect("decoded = snapped input");
    assert!(
        rep.max_error_lsb <= 0.5 + 1e-3,
        "error {} LSB",
        rep.max_error_lsb
    );
});
