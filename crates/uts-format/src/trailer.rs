//! The end record and footer (format-spec §8): totals, the block index for
//! random access, and a fixed 12-byte footer that points at the end record.
//!
//! ```text
//! end record:  'E' u8, reserved [u8; 3] = 0, block_count u32,
//!              triangle_count u64, escape_count u64,
//!              block_count x (block_offset u64, first_triangle u64),
//!              crc32 u32 (of the end record up to here)
//! footer:      end_offset u64, magic "UTSE"
//! ```

use crate::checksum::Crc32;

/// Format constant: bytes of the end record before the index entries.
pub const END_FIXED_BYTES: usize = 24;
/// Format constant: bytes of one index entry.
pub const INDEX_ENTRY_BYTES: usize = 16;
/// Format constant: bytes of the footer.
pub const FOOTER_BYTES: usize = 12;
/// Format constant: magic of the footer.
pub const FOOTER_MAGIC: [u8; 4] = *b"UTSE";

/// Where a block starts and which triangle it starts with.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
pub struct IndexEntry {
    /// Byte offset of the block record from the start of the file.
    pub offset: u64,
    /// Index of the block's first triangle in the file.
    pub first_triangle: u64,
}

/// Totals of a file, from its end record.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
pub struct Totals {
    /// Blocks in the file.
    pub blocks: u32,
    /// Triangles in the file.
    pub triangles: u64,
    /// Records that needed the escape.
    pub escapes: u64,
}

/// The bytes of the end record and footer for `totals` and `index`, the end
/// record starting at byte `end_offset` of the file.
pub fn end_bytes(totals: &Totals, index: &[IndexEntry], end_offset: u64) -> Vec<u8> {
    let mut b =
        Vec::with_capacity(END_FIXED_BYTES + INDEX_ENTRY_BYTES * index.len() + 4 + FOOTER_BYTES);
    b.extend_from_slice(&[crate::block::TAG_END, 0, 0, 0]);
    b.extend_from_slice(&totals.blocks.to_le_bytes());
    b.extend_from_slice(&totals.triangles.to_le_bytes());
    b.extend_from_slice(&totals.escapes.to_le_bytes());
    for e in index {
        b.extend_from_slice(&e.offset.to_le_bytes());
        b.extend_from_slice(&e.first_triangle.to_le_bytes());
    }
    let mut c = Crc32::new();
    c.update(&b);
    b.extend_from_slice(&c.finish().to_le_bytes());
    b.extend_from_slice(&end_offset.to_le_bytes());
    b.extend_from_slice(&FOOTER_MAGIC);
    b
}
