//! A packed file mapped into memory, read by position without a system
//! call per block.
//!
//! [`StripVisitor`](crate::StripVisitor) reads one block record per call
//! of [`ReadAt::read_exact_at`]. On a `File` that is a `pread`, a system
//! call per record; copying the records out of a mapping instead costs a
//! third of that (the bunny subdivided to 2.8 M triangles, 2,772 paper
//! records of about 3.1 KB: 1.06 ms by `pread` against 0.34 ms mapping
//! included, `cargo run --release -p uts-format --example
//! record_read_bench -- FILE.uts 20`). Threads share one mapping through
//! `&MappedFile`.
//!
//! A mapping sees what the file holds at each access: a file truncated by
//! another process while it is mapped makes the next access past the new
//! end fault (`SIGBUS`), which no read error can report. So only map files
//! that nothing rewrites in place while they are read (`uts pack` writes
//! by renaming a temporary file, which leaves a mapped old file intact).

use std::fs::File;
use std::io;

use crate::fast_decode_visit::{copy_at, ReadAt};

/// A read-only mapping of a whole file.
pub struct MappedFile {
    map: memmap2::Mmap,
}

impl MappedFile {
    /// Maps `file` read-only (an empty file maps as no bytes).
    pub fn map(file: &File) -> io::Result<MappedFile> {
        // SAFETY: the mapping is read-only and private to this process; the
        // bytes are only ever copied out (never referenced across calls), so
        // a concurrent writer can change what a read returns but not make a
        // Rust reference alias mutable memory. A truncation by another
        // process faults on access (documented above) — the hazard every
        // memory-mapped reader accepts.
        let map = unsafe { memmap2::Mmap::map(file)? };
        Ok(MappedFile { map })
    }

    /// The file's length in bytes when it was mapped.
    pub fn len(&self) -> usize {
        self.map.len()
    }

    /// Whether the file was empty.
    pub fn is_empty(&self) -> bool {
        self.map.is_empty()
    }
}

impl ReadAt for &MappedFile {
    fn read_exact_at(&mut self, buf: &mut [u8], offset: u64) -> io::Result<()> {
        copy_at(&self.map, buf, offset)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Write;

    /// Reads inside the file give its bytes; a read that ends past the
    /// end (or starts past it, or overflows) is `UnexpectedEof`, never a
    /// panic or a short read.
    #[test]
    fn reads_by_position_and_refuses_past_the_end() {
        let mut f = tempfile::tempfile().unwrap();
        let bytes: Vec<u8> = (0..1000u32).map(|i| (i * 7) as u8).collect();
        f.write_all(&bytes).unwrap();
        let m = MappedFile::map(&f).unwrap();
        assert_eq!(m.len(), 1000);
        let mut r = &m;
        let mut buf = [0u8; 10];
        r.read_exact_at(&mut buf, 990).unwrap();
        assert_eq!(&buf[..], &bytes[990..]);
        r.read_exact_at(&mut buf, 0).unwrap();
        assert_eq!(&buf[..], &bytes[..10]);
        for off in [991, 1000, 5000, u64::MAX] {
            let e = r.read_exact_at(&mut buf, off).unwrap_err();
            assert_eq!(e.kind(), io::ErrorKind::UnexpectedEof);
        }
        let mut empty = [0u8; 0];
        r.read_exact_at(&mut empty, 1000).unwrap();
    }

    #[test]
    fn an_empty_file_maps_as_no_bytes() {
        let f = tempfile::tempfile().unwrap();
        let m = MappedFile::map(&f).unwrap();
        assert!(m.is_empty());
        let mut r = &m;
        assert!(r.read_exact_at(&mut [0u8; 1], 0).is_err());
    }
}
