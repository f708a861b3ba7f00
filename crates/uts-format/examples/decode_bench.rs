//! Decode-only throughput of packed files, one thread: the command behind
//! the before/after tables of `docs/format.md` ("Measured: decode
//! throughput").
//!
//! ```text
//! cargo run --release -p uts-format --example decode_bench -- REPS FILE.uts [FILE.uts ...]
//! ```
//!
//! Each file is read into memory once, then decoded REPS times per API and
//! the best time kept. Prints one JSON object per file: triangles, bytes,
//! and per API the best seconds, triangles per second and decoded bytes per
//! second (36 bytes per lattice triangle of a `DecodedBlock`). APIs: `iter`
//! (the `BlockReader` iterator, one new `DecodedBlock` per block) and
//! `next_into` (`BlockReader::next_into`, one reused `DecodedBlock`).
//! `paper_kernel` names the paper decoder's kernel
//! (`uts_format::decoder::paper_kernel_name`; `UTS_DECODE_KERNEL=portable`
//! forces the portable one). Pin it to one core (`taskset -c 0`) for
//! comparable numbers.
//!
//! Beside the wall-clock best (`s`), each API reports `cpu_s`: the mean
//! time per run that the thread actually ran (`/proc/thread-self/schedstat`
//! read before and after all runs, Linux; `null` elsewhere; use REPS >= 20
//! so that the scheduler-tick granularity of that counter is small), which
//! excludes the time other jobs on the same core took from it, so that a
//! loaded machine still gives comparable figures.
//! For a zstd file, `zstd_only` times the transport alone (the frame
//! decompressed into a sink through `zstd::stream::read::Decoder`, as the
//! reader reads it), its rates per triangle of the file.

use std::io::Cursor;
use std::time::Instant;

use uts_format::header::{Transport, HEADER_BYTES};
use uts_format::{BlockReader, DecodedBlock};

/// Nanoseconds this thread has run on a CPU ([`uts_mesh::cpu_clock`]:
/// the thread CPU clock, which counts the running slice up to the call),
/// or `None` where there is no such clock.
fn thread_run_ns() -> Option<u64> {
    uts_mesh::cpu_clock::thread_cpu_s().map(|s| (s * 1e9).round() as u64)
}

/// Best wall time and mean on-CPU time (`None` without schedstat) of
/// `reps` runs of `f`, and its last result. The kernel updates the run
/// time at scheduler ticks and switches, so it is read once around all
/// runs (a mean), not per run.
fn best<T>(reps: usize, mut f: impl FnMut() -> T) -> (f64, Option<f64>, T) {
    let mut best_s = f64::INFINITY;
    let mut last = None;
    let c0 = thread_run_ns();
    for _ in 0..reps {
        let t = Instant::now();
        let v = f();
        best_s = best_s.min(t.elapsed().as_secs_f64());
        last = Some(v);
    }
    let cpu_s = match (c0, thread_run_ns()) {
        (Some(a), Some(b)) if b > a => Some((b - a) as f64 * 1e-9 / reps as f64),
        _ => None,
    };
    (best_s, cpu_s, last.expect("reps >= 1"))
}

fn main() {
    let a: Vec<String> = std::env::args().collect();
    if a.len() < 3 {
        eprintln!("usage: decode_bench REPS FILE.uts [FILE.uts ...]");
        std::process::exit(2);
    }
    let reps: usize = a[1].parse().expect("REPS");
    for path in &a[2..] {
        let bytes = std::fs::read(path).expect("readable file");
        let (iter_s, iter_cpu_s, n_iter) = best(reps, || {
            let mut n = 0usize;
            for b in BlockReader::open(Cursor::new(&bytes)).expect("opens") {
                n += b.expect("decodes").triangles.len();
            }
            n
        });
        let mut block = DecodedBlock::empty();
        let (into_s, into_cpu_s, n_into) = best(reps, || {
            let mut n = 0usize;
            let mut r = BlockReader::open(Cursor::new(&bytes)).expect("opens");
            while r.next_into(&mut block).expect("decodes") {
                n += block.triangles.len();
            }
            n
        });
        assert_eq!(n_iter, n_into);
        // The transport alone: a zstd file's frame (after the 128-byte
        // header) decompressed into a sink, as `BlockReader` reads it.
        let zstd_only = (bytes.get(HEADER_BYTES..).is_some()
            && BlockReader::open(Cursor::new(&bytes))
                .expect("opens")
                .header()
                .transport
                == Transport::Zstd)
            .then(|| {
                best(reps, || {
                    let mut d = zstd::stream::read::Decoder::new(&bytes[HEADER_BYTES..])
                        .expect("zstd frame");
                    std::io::copy(&mut d, &mut std::io::sink()).expect("decompresses")
                })
            });
        let t = n_into as f64;
        let api = |s: f64, cpu_s: Option<f64>| {
            let cpu = match cpu_s {
                Some(c) => format!("{c:.5}, \"cpu_tri_per_s\": {:.4e}", t / c),
                None => "null".into(),
            };
            format!(
                "{{\"s\": {s:.5}, \"tri_per_s\": {:.4e}, \"bytes_per_s\": {:.4e}, \"cpu_s\": {cpu}}}",
                t / s,
                36.0 * t / s
            )
        };
        let zstd = match zstd_only {
            Some((s, cpu_s, _)) => api(s, cpu_s),
            None => "null".into(),
        };
        println!(
            "{{\"file\": \"{path}\", \"paper_kernel\": \"{}\", \"triangles\": {n_into}, \"bytes\": {}, \"iter\": {}, \"next_into\": {}, \"zstd_only\": {zstd}}}",
            uts_format::decoder::paper_kernel_name(),
            bytes.len(),
            api(iter_s, iter_cpu_s),
            api(into_s, into_cpu_s)
        );
    }
}
