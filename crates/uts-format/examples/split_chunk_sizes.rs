//! Sizes of the split transport (format-spec §2.3) of one packed file
//! under other chunk targets, zstd windows, and independent frames per
//! chunk, for the choices stated in the spec:
//! `cargo run --release -p uts-format --example split_chunk_sizes -- FILE.uts [LEVEL [OUT.uts TARGET]]`
//! (FILE: a compact2 file with transport 2 or 0). With OUT and TARGET it
//! also writes FILE as a conforming transport-2 file in chunks of
//! TARGET stream bytes (small targets: seeds with many chunks for the
//! fuzzer).

use uts_format::transport_split::{compress_chunks_with, split, CHUNK_TARGET_BYTES, WINDOW_LOG};
use uts_format::{Header, Transport};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let path = args
        .next()
        .ok_or("usage: split_chunk_sizes FILE.uts [LEVEL]")?;
    let level: i32 = args.next().map(|l| l.parse()).transpose()?.unwrap_or(19);
    let bytes = std::fs::read(&path)?;
    let head = uts_format::header::HEADER_BYTES;
    let header = Header::from_bytes(bytes[..head].try_into()?)?;
    let raw = match header.transport {
        Transport::ZstdSplit => uts_format::transport_split::decompress(&bytes[head..])?,
        Transport::Raw => bytes[head..].to_vec(),
        Transport::Zstd => return Err("transport 1: repack with transport 2 or 0".into()),
    };
    if let (Some(out), Some(target)) = (args.next(), args.next()) {
        let z = uts_format::transport_split::compress_chunks(&split(&raw, target.parse()?), level)?;
        let mut h = bytes[..head].to_vec();
        if header.transport == Transport::Raw {
            let mut hd = header.clone();
            hd.transport = Transport::ZstdSplit;
            hd.version = 3;
            h = hd.to_bytes().to_vec();
        }
        h.extend_from_slice(&z);
        std::fs::write(&out, &h)?;
    }
    let mut triangles = 0u64;
    for b in uts_format::BlockReader::open(std::io::Cursor::new(&bytes))? {
        triangles += b?.triangles.len() as u64;
    }
    println!(
        "{path}: {triangles} triangles, raw block stream {} bytes, zstd level {level}",
        raw.len()
    );
    println!(
        "{:>12} {:>6} {:>11} {:>7} {:>10} {:>9}",
        "target", "window", "frames", "chunks", "bytes", "bits/tri"
    );
    let mut rows = vec![(usize::MAX, 23, false)];
    for t in [CHUNK_TARGET_BYTES, 1 << 18, 1] {
        for w in [WINDOW_LOG, 23] {
            rows.push((t, w, false));
        }
        rows.push((t, WINDOW_LOG, true));
    }
    for (target, window, independent) in rows {
        let chunks = if target == usize::MAX {
            // The first draft: one chunk for the whole file.
            vec![uts_format::transport_split::Chunk {
                count: split(&raw, 1).iter().map(|c| c.count).sum(),
                streams: (0..16)
                    .map(|k| {
                        split(&raw, 1)
                            .iter()
                            .flat_map(|c| c.streams[k].clone())
                            .collect()
                    })
                    .collect(),
            }]
        } else {
            let mut c = split(&raw, target);
            // The verbatim tail (end record, footer) in one chunk, so
            // that target 1 means one chunk per record.
            while c.len() > 1 && c[c.len() - 1].count == 0 && c[c.len() - 2].count == 0 {
                let t = c.pop().expect("two chunks");
                let l = c.len() - 1;
                c[l].streams[0].extend_from_slice(&t.streams[0]);
            }
            c
        };
        let z = compress_chunks_with(&chunks, level, window, independent)?;
        let n = (head + z.len()) as u64;
        println!(
            "{:>12} {:>6} {:>11} {:>7} {:>10} {:>9.3}",
            if target == usize::MAX {
                "whole file".to_string()
            } else {
                target.to_string()
            },
            window,
            if independent { "per chunk" } else { "flushed" },
            chunks.len(),
            n,
            n as f64 * 8.0 / triangles as f64
        );
    }
    Ok(())
}
