//! Throwaway analysis: op and residual statistics of the compact2 traversal.
#![allow(clippy::needless_range_loop, clippy::type_complexity)]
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
    fields(&uts_format::profile_compact2::take_field_log(), n, &bytes);
}

/// Order-0 entropy (bits) of a sequence of symbols.
fn entropy<T: std::hash::Hash + Eq + Copy>(xs: impl Iterator<Item = T>) -> (f64, u64) {
    let mut h: std::collections::HashMap<T, u64> = Default::default();
    let mut n = 0u64;
    for x in xs {
        *h.entry(x).or_default() += 1;
        n += 1;
    }
    let bits: f64 = h
        .values()
        .map(|&c| -(c as f64) * (c as f64 / n as f64).log2())
        .sum();
    (bits, n)
}

fn zstd_bits(b: &[u8]) -> f64 {
    zstd::bulk::compress(b, 19).unwrap().len() as f64 * 8.0
}

fn fields(f: &uts_format::profile_compact2::FieldLog, n: f64, file: &[u8]) {
    let ops: Vec<u8> = f.ops.iter().copied().filter(|&o| o != 6).collect();
    let fixed_ops: f64 = ops
        .iter()
        .map(|&o| if o < 5 { o as f64 + 1.0 } else { 5.0 })
        .sum();
    let (h0, _) = entropy(ops.iter().copied());
    let (hp, _) = entropy(ops.chunks(2).map(|c| (c[0], c.get(1).copied())));
    let (h3, _) = entropy(
        ops.chunks(3)
            .map(|c| (c[0], c.get(1).copied(), c.get(2).copied())),
    );
    let (hj2, _) = entropy(ops.windows(2).map(|c| (c[0], c[1])));
    let (hj1, _) = entropy(ops.iter().copied());
    let (hj3, _) = entropy(ops.windows(3).map(|c| (c[0], c[1], c[2])));
    println!(
        "ops: fixed {:.3} order0 {:.3} pairs {:.3} triples {:.3} order1 {:.3} order2 {:.3} zstd(bytes) {:.3} bits/tri",
        fixed_ops / n,
        h0 / n,
        hp / n,
        h3 / n,
        (hj2 - hj1) / n,
        (hj3 - hj2) / n,
        zstd_bits(&ops) / n
    );
    let (hs, _) = entropy(f.splits.iter().copied());
    println!("splits {} order0 {:.3} bits/tri", f.splits.len(), hs / n);
    // Residuals: pooled over the file, and per block.
    let comp = |k: usize| f.resid.iter().map(move |r| r.0[k]);
    let (e1, _) = entropy(comp(0));
    let (e2, _) = entropy(comp(1));
    let (eh, _) = entropy(comp(2));
    let (ej, _) = entropy(f.resid.iter().map(|r| r.0));
    let (et, _) = entropy(comp(0).chain(comp(1)));
    println!(
        "resid {} vertices: order0 t1 {:.3} t2 {:.3} (pooled t {:.3}) h {:.3} joint {:.3} bits/vertex; sum {:.3} bits/tri",
        f.resid.len(),
        e1 / f.resid.len() as f64,
        e2 / f.resid.len() as f64,
        et / 2.0 / f.resid.len() as f64,
        eh / f.resid.len() as f64,
        ej / f.resid.len() as f64,
        (e1 + e2 + eh) / n
    );
    for case in 0..5u8 {
        let rs: Vec<[i64; 3]> = f
            .resid
            .iter()
            .filter(|r| r.1 == case)
            .map(|r| r.0)
            .collect();
        if rs.is_empty() {
            continue;
        }
        let (a, _) = entropy(rs.iter().map(|d| d[0]));
        let (b, _) = entropy(rs.iter().map(|d| d[1]));
        let (c, _) = entropy(rs.iter().map(|d| d[2]));
        let mut mags: Vec<i64> = rs.iter().map(|d| d[0].abs().max(d[1].abs())).collect();
        mags.sort_unstable();
        let mut hm: Vec<i64> = rs.iter().map(|d| d[2].abs()).collect();
        hm.sort_unstable();
        println!(
            "  case {case}: {} vertices, order0 {:.2} + {:.2} + {:.2} bits; tangent |max| median {} p90 {} p99 {}; height |.| median {} p90 {} p99 {}; {:.3} bits/tri",
            rs.len(),
            a / rs.len() as f64,
            b / rs.len() as f64,
            c / rs.len() as f64,
            mags[mags.len() / 2],
            mags[mags.len() * 9 / 10],
            mags[mags.len() * 99 / 100],
            hm[hm.len() / 2],
            hm[hm.len() * 9 / 10],
            hm[hm.len() * 99 / 100],
            (a + b + c) / n
        );
    }
    // Per-block residual entropy (what per-block tables could reach).
    let mut per_block = 0.0;
    let mut start = 0;
    for (i, b) in f.blocks.iter().enumerate() {
        let end_op = f.blocks.get(i + 1).map_or(usize::MAX, |x| x.3);
        let stop = f.resid[start..]
            .iter()
            .position(|r| r.2 >= end_op)
            .map_or(f.resid.len(), |p| start + p);
        let rs = &f.resid[start..stop];
        for k in 0..3 {
            per_block += entropy(rs.iter().map(|r| r.0[k])).0;
        }
        let _ = b;
        start = stop;
    }
    println!("resid per-block order0 sum {:.3} bits/tri", per_block / n);
    // Byte streams and zstd 19.
    let zz = |x: i64| ((x << 1) ^ (x >> 63)) as u64;
    let mut t_bytes = Vec::new();
    let mut h_bytes = Vec::new();
    for r in &f.resid {
        for k in 0..2 {
            let z = zz(r.0[k]);
            if z < 255 {
                t_bytes.push(z as u8);
            } else {
                t_bytes.push(255);
                t_bytes.extend_from_slice(&(z as u16).to_le_bytes());
            }
        }
        let z = zz(r.0[2]);
        if z < 255 {
            h_bytes.push(z as u8);
        } else {
            h_bytes.push(255);
            h_bytes.extend_from_slice(&(z as u16).to_le_bytes());
        }
    }
    let mut s_bytes = Vec::new();
    for s in &f.splits {
        s_bytes.push(s.0);
        s_bytes.extend_from_slice(&(s.1 as u16).to_le_bytes());
    }
    let mut b_bytes = Vec::new();
    for b in &f.base {
        for c in b {
            b_bytes.extend_from_slice(&(*c as u16).to_le_bytes());
        }
    }
    let (zt, zh, zs, zb, zo) = (
        zstd_bits(&t_bytes),
        zstd_bits(&h_bytes),
        zstd_bits(&s_bytes),
        zstd_bits(&b_bytes),
        zstd_bits(&ops),
    );
    {
        let nv = f.resid.len() as f64;
        let tm = |r: &([i64; 3], u8, usize)| r.0[0].abs().max(r.0[1].abs());
        let bucket = |m: i64| match m {
            0..=1 => 0u8,
            2..=4 => 1,
            5..=8 => 2,
            _ => 3,
        };
        let (jt, _) = entropy(f.resid.iter().map(|r| (r.0[0], r.0[1])));
        let (jtc, _) = entropy(
            f.resid
                .windows(2)
                .map(|w| (bucket(tm(&w[0])), w[1].0[0], w[1].0[1])),
        );
        let (c1, _) = entropy(f.resid.windows(2).map(|w| bucket(tm(&w[0]))));
        let (jhc, _) = entropy(f.resid.iter().map(|r| (bucket(tm(r)), r.0[2])));
        let (c2, _) = entropy(f.resid.iter().map(|r| bucket(tm(r))));
        let (eh, _) = entropy(f.resid.iter().map(|r| r.0[2]));
        println!(
            "ctx: H(t1,t2) {:.3} H(t1,t2 | prev bucket) {:.3}  H(h) {:.3} H(h | own t bucket) {:.3} bits/vertex",
            jt / nv, (jtc - c1) / nv, eh / nv, (jhc - c2) / nv
        );
    }
    {
        // Fixed-width cost per block: one width class vs one per class
        // (cases 0, 1: interior; 2, 3: border walk).
        let bl = |x: u64| 64 - x.leading_zeros() as u64;
        let cost = |ds: &[[i64; 3]], wb: u32| -> u64 {
            if ds.is_empty() {
                return 0;
            }
            let widest = ds
                .iter()
                .flat_map(|d| d.iter().map(|c| c.unsigned_abs()))
                .max()
                .unwrap();
            let need = bl(widest) + 1;
            let esc = 3 * if need < wb as u64 { need } else { wb as u64 };
            let mut best = u64::MAX;
            for wt in 2..=16u64 {
                for wh in 2..=16u64 {
                    let lt = (1i64 << (wt - 1)) - 1;
                    let lh = (1i64 << (wh - 1)) - 1;
                    let e = ds
                        .iter()
                        .filter(|d| d[0].abs() > lt || d[1].abs() > lt || d[2].abs() > lh)
                        .count() as u64;
                    best = best.min((2 * wt + wh) * ds.len() as u64 + e * esc);
                }
            }
            best
        };
        let (mut one, mut two) = (0u64, 0u64);
        let mut start = 0;
        for i in 0..f.blocks.len() {
            let end_op = f.blocks.get(i + 1).map_or(f.ops.len(), |x| x.3);
            let stop = f.resid[start..]
                .iter()
                .position(|r| r.2 >= end_op)
                .map_or(f.resid.len(), |p| start + p);
            let rs = &f.resid[start..stop];
            let wb = f.blocks[i].2;
            let all: Vec<[i64; 3]> = rs.iter().map(|r| r.0).collect();
            let a: Vec<[i64; 3]> = rs.iter().filter(|r| r.1 < 2).map(|r| r.0).collect();
            let b: Vec<[i64; 3]> = rs.iter().filter(|r| r.1 >= 2).map(|r| r.0).collect();
            one += cost(&all, wb);
            two += cost(&a, wb) + cost(&b, wb) + 15;
            start = stop;
        }
        println!(
            "fixed residual+escape bits/tri: one class {:.3}, two classes {:.3}",
            one as f64 / n,
            two as f64 / n
        );
    }
    {
        // Predictor choices: per block (as encoded), per vertex oracle,
        // backward-adaptive (the predictor that was better for the
        // previous vertex of the block), entropy of (t1, t2) + h.
        let mut hist_blocks = [0u32; 4];
        for b in &f.blocks {
            hist_blocks[b.0 as usize] += 1;
        }
        println!("block predictors (par, eq, mean): {:?}", &hist_blocks[1..]);
        let cost = |d: &[i64; 3]| d[0].abs().max(d[1].abs()) * 2 + d[2].abs();
        let ent = |v: &Vec<[i64; 3]>| {
            let (a, _) = entropy(v.iter().map(|d| (d[0], d[1])));
            let (b, _) = entropy(v.iter().map(|d| d[2]));
            (a + b) / n
        };
        let fixed: Vec<[i64; 3]> = f.resid.iter().map(|r| r.0).collect();
        for k in 0..3 {
            let v: Vec<[i64; 3]> = f.alt.iter().map(|a| a[k]).collect();
            println!("  all-{k}: {:.3} bits/tri", ent(&v));
        }
        let oracle: Vec<[i64; 3]> = f
            .alt
            .iter()
            .map(|a| *a.iter().min_by_key(|d| cost(d)).unwrap())
            .collect();
        let mut back = Vec::new();
        let mut last = 1usize;
        for a in &f.alt {
            back.push(a[last]);
            last = (0..3).min_by_key(|&k| cost(&a[k])).unwrap();
        }
        let mut back2 = Vec::new();
        let mut last = 1usize;
        for a in &f.alt {
            back2.push(a[last]);
            last = if cost(&a[0]) < cost(&a[1]) { 0 } else { 1 };
        }
        println!(
            "predictor choice, entropy (t1,t2)+h: per block {:.3}, oracle per vertex {:.3}, backward (3) {:.3}, backward (par/eq) {:.3} bits/tri",
            ent(&fixed), ent(&oracle), ent(&back), ent(&back2)
        );
    }
    {
        // Two-level residual code per block: a flag bit, then short
        // (wt1, wh1) or long (wt2, wh2) widths; escapes beyond long.
        let bl = |x: u64| 64 - x.leading_zeros();
        let mut one = 0u64;
        let mut two = 0u64;
        let mut start = 0;
        for i in 0..f.blocks.len() {
            let end_op = f.blocks.get(i + 1).map_or(f.ops.len(), |x| x.3);
            let stop = f.resid[start..]
                .iter()
                .position(|r| r.2 >= end_op)
                .map_or(f.resid.len(), |p| start + p);
            let rs = &f.resid[start..stop];
            start = stop;
            let wb = f.blocks[i].2 as u64;
            // hist[t][h]: bits needed (bit_length of magnitude; fits w when < w).
            let mut hist = vec![[0u64; 18]; 18];
            let mut widest = 0;
            for r in rs {
                let t = bl(r.0[0].unsigned_abs().max(r.0[1].unsigned_abs())).min(17) as usize;
                let h = bl(r.0[2].unsigned_abs()).min(17) as usize;
                hist[t][h] += 1;
                widest = widest.max(t.max(h));
            }
            let need = widest as u64 + 1;
            let esc = 3 * if need < wb { need } else { wb };
            let fits = |t: usize, h: usize, wt: u64, wh: u64| (t as u64) < wt && (h as u64) < wh;
            let mut b1 = u64::MAX;
            for wt in 2..=16u64 {
                for wh in 2..=16u64 {
                    let mut c = 0;
                    for t in 0..18 {
                        for h in 0..18 {
                            let k = hist[t][h];
                            if k == 0 {
                                continue;
                            }
                            c += (2 * wt + wh) * k + if fits(t, h, wt, wh) { 0 } else { esc * k };
                        }
                    }
                    b1 = b1.min(c);
                }
            }
            let mut b2 = u64::MAX;
            for wt1 in 1..=8u64 {
                for wh1 in 1..=6u64 {
                    for wt2 in wt1..=16u64 {
                        for wh2 in wh1..=16u64 {
                            if wt2 < 2 || wh2 < 2 {
                                continue;
                            }
                            let mut c = 10;
                            for t in 0..18 {
                                for h in 0..18 {
                                    let k = hist[t][h];
                                    if k == 0 {
                                        continue;
                                    }
                                    c += k + if fits(t, h, wt1, wh1) {
                                        (2 * wt1 + wh1) * k
                                    } else if fits(t, h, wt2, wh2) {
                                        (2 * wt2 + wh2) * k
                                    } else {
                                        (2 * wt2 + wh2 + esc) * k
                                    };
                                }
                            }
                            b2 = b2.min(c);
                        }
                    }
                }
            }
            one += b1;
            two += b2;
        }
        println!(
            "residual+escape fixed bits/tri: one width {:.3}, two-level (flag bit) {:.3}",
            one as f64 / n,
            two as f64 / n
        );
        // Op codes: one prefix code per context (previous op), Huffman.
        fn huff(counts: &[u64]) -> u64 {
            let mut h: std::collections::BinaryHeap<std::cmp::Reverse<u64>> = counts
                .iter()
                .filter(|&&c| c > 0)
                .map(|&c| std::cmp::Reverse(c))
                .collect();
            if h.len() == 1 {
                return counts.iter().sum();
            }
            let mut total = 0;
            while h.len() > 1 {
                let a = h.pop().unwrap().0;
                let b = h.pop().unwrap().0;
                total += a + b;
                h.push(std::cmp::Reverse(a + b));
            }
            total
        }
        let ops: Vec<u8> = f.ops.iter().copied().filter(|&o| o != 6).collect();
        let mut c1 = vec![[0u64; 6]; 6];
        let mut c2 = vec![[0u64; 6]; 36];
        for w in ops.windows(3) {
            c1[w[1] as usize][w[2] as usize] += 1;
            c2[w[0] as usize * 6 + w[1] as usize][w[2] as usize] += 1;
        }
        let mut c0 = [0u64; 6];
        for &o in &ops {
            c0[o as usize] += 1;
        }
        for (k, c) in c1.iter().enumerate() {
            let mut order: Vec<usize> = (0..6).collect();
            order.sort_by_key(|&j| std::cmp::Reverse(c[j]));
            let cost: u64 = order
                .iter()
                .enumerate()
                .map(|(r, &j)| c[j] * if r < 5 { r as u64 + 1 } else { 5 })
                .sum();
            println!("  after {k}: counts {c:?} rank order {order:?} unary cost {cost}");
        }
        println!("ops prefix codes bits/tri: order0 Huffman {:.3}, per previous op {:.3}, per previous two {:.3}; counts after C {:?} after L {:?}",
            huff(&c0) as f64 / n, c1.iter().map(|c| huff(c)).sum::<u64>() as f64 / n, c2.iter().map(|c| huff(c)).sum::<u64>() as f64 / n, c1[0], c1[1]);
    }
    // Per block, streams interleaved block by block; with and without a
    // joint tangent byte (both |d| <= 7: one byte, else 255 and two).
    for joint in [false, true] {
        let mut all = Vec::new();
        let mut whole: [Vec<u8>; 4] = Default::default();
        let mut start = 0;
        for i in 0..f.blocks.len() {
            let first_op = f.blocks[i].3;
            let end_op = f.blocks.get(i + 1).map_or(f.ops.len(), |x| x.3);
            let stop = f.resid[start..]
                .iter()
                .position(|r| r.2 >= end_op)
                .map_or(f.resid.len(), |p| start + p);
            let mut st: [Vec<u8>; 4] = Default::default();
            st[0].extend(f.ops[first_op..end_op].iter().copied());
            for r in &f.resid[start..stop] {
                let (a, b) = (zz(r.0[0]), zz(r.0[1]));
                if joint && a < 15 && b < 15 {
                    st[1].push((a + 15 * b) as u8);
                } else if joint {
                    st[1].push(255);
                    for z in [a, b] {
                        if z < 255 {
                            st[2].push(z as u8)
                        } else {
                            st[2].push(255);
                            st[2].extend_from_slice(&(z as u16).to_le_bytes());
                        }
                    }
                } else {
                    for z in [a, b] {
                        if z < 255 {
                            st[1].push(z as u8)
                        } else {
                            st[1].push(255);
                            st[1].extend_from_slice(&(z as u16).to_le_bytes());
                        }
                    }
                }
                let z = zz(r.0[2]);
                if z < 255 {
                    st[3].push(z as u8)
                } else {
                    st[3].push(255);
                    st[3].extend_from_slice(&(z as u16).to_le_bytes());
                }
            }
            start = stop;
            for k in 0..4 {
                all.extend_from_slice(&st[k]);
                whole[k].extend_from_slice(&st[k]);
            }
        }
        let w: Vec<f64> = whole.iter().map(|x| zstd_bits(x) / n).collect();
        println!(
            "joint {joint}: per-block interleaved zstd19 {:.3} bits/tri; whole-file streams ops {:.3} t {:.3} t-escaped {:.3} h {:.3} sum {:.3}",
            zstd_bits(&all) / n, w[0], w[1], w[2], w[3], w.iter().sum::<f64>()
        );
    }
    println!(
        "zstd19 byte streams: ops {:.3} tangent {:.3} height {:.3} splits {:.3} base {:.3} total {:.3} bits/tri; zstd19 of the file {:.3}",
        zo / n,
        zt / n,
        zh / n,
        zs / n,
        zb / n,
        (zo + zt + zh + zs + zb) / n,
        zstd_bits(file) / n
    );
}
