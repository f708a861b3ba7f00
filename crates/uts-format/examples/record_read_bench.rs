//! What reading a packed file's block records costs, by `pread` against
//! copying them out of a [`MappedFile`] (the two sources of the renderer's
//! fused paper path).
//!
//! `cargo run --release -p uts-format --example record_read_bench -- FILE.uts [REPS]`
//!
//! Reads every block record once per run, in file order, into one reused
//! buffer, as the renderer's visitor does (one call per record), REPS
//! times (default 10) each way alternately, and prints the best run of
//! each in milliseconds (the mapping's run includes mapping the file).
//! The file should be in the page cache (run it twice): this measures
//! system calls and copies, not the disk.

use std::fs::File;
use std::io::BufReader;
use std::time::Instant;

use uts_format::fast_decode_visit::ReadAt;
use uts_format::{IndexedReader, MappedFile};

fn main() {
    let a: Vec<String> = std::env::args().collect();
    let Some(path) = a.get(1) else {
        eprintln!("usage: record_read_bench FILE.uts [REPS]");
        std::process::exit(2);
    };
    let reps: usize = a.get(2).and_then(|s| s.parse().ok()).unwrap_or(10);
    let open = |p: &str| {
        File::open(p).unwrap_or_else(|e| {
            eprintln!("cannot open {p}: {e}");
            std::process::exit(2)
        })
    };
    let ir = IndexedReader::open(BufReader::new(open(path))).unwrap_or_else(|e| {
        eprintln!("{path}: {e}");
        std::process::exit(2)
    });
    let len = open(path).metadata().map(|m| m.len()).unwrap_or(0);
    // Record i spans [offset i, offset i+1); the last one ends at the index,
    // which this bench does not know, so it is left out.
    let spans: Vec<(u64, usize)> = ir
        .index()
        .windows(2)
        .map(|w| (w[0].offset, (w[1].offset - w[0].offset) as usize))
        .filter(|&(o, n)| o + n as u64 <= len)
        .collect();
    let bytes: usize = spans.iter().map(|s| s.1).sum();
    let mut buf = vec![0u8; spans.iter().map(|s| s.1).max().unwrap_or(0)];
    let run = |r: &mut dyn ReadAt, buf: &mut [u8]| -> u64 {
        let mut sum = 0u64;
        for &(o, n) in &spans {
            r.read_exact_at(&mut buf[..n], o).expect("record read");
            sum = sum.wrapping_add(buf[n - 1] as u64);
        }
        sum
    };
    let (mut best_pread, mut best_map) = (f64::INFINITY, f64::INFINITY);
    let mut check = (0, 0);
    for _ in 0..reps {
        let mut f = open(path);
        let t = Instant::now();
        check.0 = run(&mut f, &mut buf);
        best_pread = best_pread.min(t.elapsed().as_secs_f64());
        let t = Instant::now();
        let m = MappedFile::map(&open(path)).expect("map");
        check.1 = run(&mut &m, &mut buf);
        best_map = best_map.min(t.elapsed().as_secs_f64());
    }
    assert_eq!(check.0, check.1, "both sources read the same bytes");
    println!(
        "{path}: {} records, {bytes} bytes, best of {reps}: pread {:.3} ms ({:.2} us a record), mapping {:.3} ms ({:.2} us a record), x{:.2}",
        spans.len(),
        best_pread * 1e3,
        best_pread * 1e6 / spans.len().max(1) as f64,
        best_map * 1e3,
        best_map * 1e6 / spans.len().max(1) as f64,
        best_pread / best_map
    );
}
