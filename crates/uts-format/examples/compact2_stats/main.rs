//! Throwaway analysis: op and residual statistics of the compact2 traversal.
use std::io::Cursor;
use uts_format::pack::{measure_decoded_error, pack_mesh, PackOptions};
use uts_format::{BlockReader, Profile};

mod ply;

fn main() {
    let a: Vec<String> = std::env::args().collect();
    let mesh = ply::read_ply(&a[1]);
    let lmax: f64 = a[2].parse().unwrap();
    let m: f64 = a.get(3).map_or(25.0, |s| s.parse().unwrap());
    let bt: u32 = a.get(4).map_or(1024, |s| s.parse().unwrap());
    let opts = PackOptions::new(lmax)
        .with_profile(Profile::Compact2)
        .with_m(m)
        .with_block_triangles(bt);
    uts_format::profile_compact2::enable_analysis();
    let t = std::time::Instant::now();
    let (bytes, h, s) = pack_mesh(&mesh, &opts, Vec::new()).unwrap();
    let enc = t.elapsed().as_secs_f64();
    let (c, fb, bits) = uts_format::profile_compact2::take_analysis();
    let tris = BlockReader::open(Cursor::new(&bytes))
        .unwrap()
        .read_all_triangles()
        .unwrap();
    let e = measure_decoded_error(&mesh, &h.lattice, &tris).unwrap();
    let n = tris.len() as f64;
    let ops: u64 = c.ops.iter().sum();
    println!(
        "tris {} bytes {} bits/tri {:.3} payload bits/tri {:.3} enc {:.2}s err_dl {:.3}",
        tris.len(),
        bytes.len(),
        bytes.len() as f64 * 8.0 / n,
        s.payload_bits as f64 / n,
        enc,
        e.max_error_lsb
    );
    println!(
        "blocks {} fallback {} escapes {} new_vertices {} ({:.3}/tri) components {}",
        s.totals.blocks,
        fb,
        s.totals.escapes,
        s.new_vertices,
        s.new_vertices as f64 / n,
        c.components
    );
    println!(
        "ops {} per tri {:.3}: C {:.3} L {:.3} E {:.3} S {:.3} R {:.3} D {:.3}",
        ops,
        ops as f64 / n,
        c.ops[0] as f64 / ops as f64,
        c.ops[1] as f64 / ops as f64,
        c.ops[2] as f64 / ops as f64,
        c.ops[3] as f64 / ops as f64,
        c.ops[4] as f64 / ops as f64,
        c.ops[5] as f64 / ops as f64
    );
    let tot: u64 = c.resid_hist.iter().sum();
    let mut cum = 0;
    let mut line = String::new();
    for (k, &x) in c.resid_hist.iter().enumerate() {
        cum += x;
        line += &format!("{k}:{:.3} ", cum as f64 / tot as f64);
    }
    println!("resid max|c| cdf {line}");
    let _ = bits;
    println!(
        "bits/tri: base {:.3} ops {:.3} split {:.3} residual {:.3} escaped {:.3}",
        c.bits[0] as f64 / n,
        c.bits[1] as f64 / n,
        c.bits[2] as f64 / n,
        c.bits[3] as f64 / n,
        c.bits[4] as f64 / n
    );
    for j in 0..5 {
        println!("case {j}: {:?}", c.case_hist[j]);
    }
    println!("fails {:?}", uts_format::profile_compact2::take_fails());
}
