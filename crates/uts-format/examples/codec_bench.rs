//! Encode/decode throughput of the packed format, one core, for the paper
//! compact and compact2 profiles and both compact profiles over zstd: the reproducible command
//! behind `scripts/bench_pack_compare.py`.
//!
//! ```text
//! cargo run --release -p uts-format --example codec_bench -- MESH.ply LMAX_M [M] [REPS]
//! ```
//!
//! `MESH.ply` must be binary little-endian with `float x y z` vertices and
//! `list uchar uint|int` faces (what `uts subdivide` writes). Prints one JSON
//! object per line: triangles, bytes, bits per triangle, encode and decode
//! seconds (best of REPS), triangles per second, decoded bytes per second
//! (36 bytes per decoded lattice triangle), measured max error. Decode is
//! timed twice per repetition: through the `BlockReader` iterator (one new
//! `DecodedBlock` per block) and through `BlockReader::next_into` (one
//! reused `DecodedBlock`), REPS times each; `decode_cpu_s` and
//! `decode_into_cpu_s` are the mean on-CPU seconds per decode of each
//! (the thread CPU clock read around the REPS runs; -1 where there is
//! none), which exclude what other jobs on the same core took.

use std::io::Cursor;
use std::time::Instant;

use uts_format::pack::{
    measure_decoded_error, pack_mesh, PackOptions, DEFAULT_COMPACT2_BLOCK_TRIANGLES,
    DEFAULT_COMPACT2_ZSTD_BLOCK_TRIANGLES,
};
use uts_format::{BlockReader, DecodedBlock, Profile};

// The minimal binary-PLY reader shared with `compact2_stats` (uts-format
// does not depend on uts-io).
#[path = "compact2_stats/ply.rs"]
mod ply;
use ply::read_ply;

/// Nanoseconds this thread has run on a CPU ([`uts_mesh::cpu_clock`]:
/// the thread CPU clock, which counts the running slice up to the call),
/// or `None` where there is no such clock.
fn thread_run_ns() -> Option<u64> {
    uts_mesh::cpu_clock::thread_cpu_s().map(|s| (s * 1e9).round() as u64)
}

fn main() {
    let a: Vec<String> = std::env::args().collect();
    if a.len() < 3 {
        eprintln!("usage: codec_bench MESH.ply LMAX_M [M] [REPS]");
        std::process::exit(2);
    }
    let mesh = read_ply(&a[1]);
    let lmax: f64 = a[2].parse().expect("LMAX_M");
    let m: f64 = a.get(3).map_or(25.0, |s| s.parse().expect("M"));
    let reps: usize = a.get(4).map_or(3, |s| s.parse().expect("REPS"));
    let cases = [
        (
            "paper",
            PackOptions::new(lmax)
                .with_profile(Profile::Paper)
                .with_m(m),
        ),
        (
            "compact",
            PackOptions::new(lmax)
                .with_profile(Profile::Compact)
                .with_m(m),
        ),
        (
            "compact+zstd19",
            PackOptions::new(lmax)
                .with_profile(Profile::Compact)
                .with_m(m)
                .with_zstd(19),
        ),
        (
            "compact2",
            PackOptions::new(lmax)
                .with_profile(Profile::Compact2)
                .with_m(m)
                .with_block_triangles(DEFAULT_COMPACT2_BLOCK_TRIANGLES),
        ),
        (
            "compact2+zstd19",
            PackOptions::new(lmax)
                .with_profile(Profile::Compact2)
                .with_m(m)
                .with_block_triangles(DEFAULT_COMPACT2_ZSTD_BLOCK_TRIANGLES)
                .with_zstd(19),
        ),
        (
            "compact2+zstd19 (16384-triangle blocks)",
            PackOptions::new(lmax)
                .with_profile(Profile::Compact2)
                .with_m(m)
                .with_block_triangles(DEFAULT_COMPACT2_BLOCK_TRIANGLES)
                .with_zstd(19),
        ),
        (
            "compact2+zstd19 (transport 1)",
            PackOptions::new(lmax)
                .with_profile(Profile::Compact2)
                .with_m(m)
                .with_block_triangles(DEFAULT_COMPACT2_BLOCK_TRIANGLES)
                .with_zstd(19)
                .with_zstd_split(false),
        ),
    ];
    for (name, opts) in cases {
        let mut enc_s = f64::INFINITY;
        let mut bytes = Vec::new();
        let mut header = None;
        for _ in 0..reps.min(2) {
            let t = Instant::now();
            let (b, h, _) = pack_mesh(&mesh, &opts, Vec::new()).expect("packs");
            enc_s = enc_s.min(t.elapsed().as_secs_f64());
            bytes = b;
            header = Some(h);
        }
        let mut dec_s = f64::INFINITY;
        let mut into_s = f64::INFINITY;
        let mut count = 0usize;
        let mut block = DecodedBlock::empty();
        let c0 = thread_run_ns();
        for _ in 0..reps {
            let t = Instant::now();
            let mut n = 0usize;
            for b in BlockReader::open(Cursor::new(&bytes)).expect("opens") {
                n += b.expect("decodes").triangles.len();
            }
            dec_s = dec_s.min(t.elapsed().as_secs_f64());
            count = n;
        }
        let c1 = thread_run_ns();
        for _ in 0..reps {
            let t = Instant::now();
            let mut n = 0usize;
            let mut r = BlockReader::open(Cursor::new(&bytes)).expect("opens");
            while r.next_into(&mut block).expect("decodes") {
                n += block.triangles.len();
            }
            into_s = into_s.min(t.elapsed().as_secs_f64());
            assert_eq!(n, count);
        }
        let c2 = thread_run_ns();
        // Mean on-CPU seconds per decode, or a negative value without
        // schedstat.
        let cpu = |a: Option<u64>, b: Option<u64>| match (a, b) {
            (Some(a), Some(b)) if b > a => (b - a) as f64 * 1e-9 / reps as f64,
            _ => -1.0,
        };
        let (dec_cpu_s, into_cpu_s) = (cpu(c0, c1), cpu(c1, c2));
        let tris = BlockReader::open(Cursor::new(&bytes))
            .unwrap()
            .read_all_triangles()
            .unwrap();
        let err =
            measure_decoded_error(&mesh, &header.expect("packed").lattice, &tris).expect("exact");
        let t = count as f64;
        println!(
            "{{\"case\": \"{name}\", \"paper_kernel\": \"{}\", \"m\": {m}, \"lmax_m\": {lmax}, \"triangles\": {count}, \"bytes\": {}, \"bits_per_triangle\": {:.4}, \"encode_s\": {:.4}, \"decode_s\": {:.4}, \"encode_tri_per_s\": {:.4e}, \"decode_tri_per_s\": {:.4e}, \"decode_bytes_per_s\": {:.4e}, \"decode_into_s\": {:.4}, \"decode_into_tri_per_s\": {:.4e}, \"decode_cpu_s\": {:.5}, \"decode_cpu_tri_per_s\": {:.4e}, \"decode_into_cpu_s\": {:.5}, \"decode_into_cpu_tri_per_s\": {:.4e}, \"max_error_m\": {:.6e}, \"max_error_dl\": {:.4}}}",
            uts_format::decoder::paper_kernel_name(),
            bytes.len(),
            bytes.len() as f64 * 8.0 / t,
            enc_s,
            dec_s,
            t / enc_s,
            t / dec_s,
            t * 36.0 / dec_s,
            into_s,
            t / into_s,
            dec_cpu_s,
            t / dec_cpu_s,
            into_cpu_s,
            t / into_cpu_s,
            err.max_error_m,
            err.max_error_lsb
        );
    }
}
