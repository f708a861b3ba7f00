//! Typed errors of the packed format: every error from untrusted bytes says
//! where (block index and byte offset in the block stream) and what was
//! expected, so a corrupt file can be diagnosed without a hex editor.
//!
//! Byte offsets count from the first byte of the file for raw transport, and
//! from the first byte of the file *as if it were raw* (header + decompressed
//! block stream) for zstd transport.

use thiserror::Error;

/// Why a packed file could not be read or written.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum FormatError {
    /// The underlying reader or writer failed.
    #[error("I/O error at byte {offset}: {source}")]
    Io {
        /// Byte offset where the operation failed.
        offset: u64,
        /// The I/O error.
        #[source]
        source: std::io::Error,
    },
    /// The input ended inside a structure.
    #[error("truncated input: {what} at byte {offset} needs {needed} bytes, only {got} remain (was the file cut short?)")]
    Truncated {
        /// Byte offset where the structure starts.
        offset: u64,
        /// The structure being read.
        what: &'static str,
        /// Bytes the structure needs.
        needed: u64,
        /// Bytes that were available.
        got: u64,
    },
    /// The first four bytes are not the format's magic.
    #[error(
        "not a UTS packed file: magic {found:02x?} at byte 0, expected \"UTSF\" (55 54 53 46)"
    )]
    BadMagic {
        /// The four bytes found.
        found: [u8; 4],
    },
    /// The file was written by a format version this decoder does not read.
    #[error("unsupported format version {found}; this decoder reads version {supported}")]
    UnsupportedVersion {
        /// Version in the file.
        found: u16,
        /// Version this crate reads and writes.
        supported: u16,
    },
    /// A checksum does not match: the bytes were changed after writing.
    #[error("{what} at byte {offset}{}: CRC-32 mismatch, stored {stored:08x}, computed {computed:08x} (the file is corrupt)", block_suffix(*.block))]
    Checksum {
        /// `header`, `block` or `trailer`.
        what: &'static str,
        /// Block index, for block checksums.
        block: Option<u32>,
        /// Byte offset of the checksummed structure.
        offset: u64,
        /// Stored value.
        stored: u32,
        /// Value computed from the bytes read.
        computed: u32,
    },
    /// A field holds a value outside its valid range (see format-spec).
    #[error("{structure}{} at byte {offset}: field `{field}` is {value}, expected {expected}", block_suffix(*.block))]
    BadField {
        /// `header`, `block`, `payload` or `trailer`.
        structure: &'static str,
        /// Block index, when inside a block.
        block: Option<u32>,
        /// Byte offset of the field (for payload fields: of the payload byte
        /// holding the field's first bit).
        offset: u64,
        /// Field name as in format-spec.
        field: &'static str,
        /// The value found.
        value: String,
        /// What the spec allows.
        expected: String,
    },
    /// A record tag is neither a block nor the end record.
    #[error("unknown record tag {tag:#04x} at byte {offset}, expected 0x42 'B' (block) or 0x45 'E' (end)")]
    BadTag {
        /// Byte offset of the tag.
        offset: u64,
        /// The tag found.
        tag: u8,
    },
    /// Bytes follow the end of the file structure.
    #[error("{count} unexpected bytes after the footer at byte {offset}")]
    TrailingBytes {
        /// Offset of the first extra byte.
        offset: u64,
        /// How many extra bytes (at least).
        count: u64,
    },
    /// A chunk of the split transport (format-spec §2.3) is inconsistent
    /// or exceeds a bound.
    #[error("split transport chunk {chunk} at byte {offset} (of the file), {stream}: {found}, expected {expected}")]
    SplitChunk {
        /// Chunk index, from 0.
        chunk: u64,
        /// File offset of the chunk's tag.
        offset: u64,
        /// The stream or field concerned.
        stream: &'static str,
        /// What the chunk holds.
        found: String,
        /// What the spec allows.
        expected: String,
    },
    /// Random access was requested on a file that cannot provide it.
    #[error("random access is not possible: {0}")]
    NoRandomAccess(&'static str),
    /// The encoder was given input it cannot represent.
    #[error("cannot encode: {0}")]
    InvalidInput(String),
}

fn block_suffix(b: Option<u32>) -> String {
    b.map(|b| format!(" (block {b})")).unwrap_or_default()
}

impl FormatError {
    /// Block index the error is about, if any.
    pub fn block(&self) -> Option<u32> {
        match self {
            FormatError::Checksum { block, .. } | FormatError::BadField { block, .. } => *block,
            _ => None,
        }
    }

    /// Byte offset the error is about, if any.
    pub fn offset(&self) -> Option<u64> {
        match self {
            FormatError::Io { offset, .. }
            | FormatError::Truncated { offset, .. }
            | FormatError::Checksum { offset, .. }
            | FormatError::BadField { offset, .. }
            | FormatError::BadTag { offset, .. }
            | FormatError::TrailingBytes { offset, .. }
            | FormatError::SplitChunk { offset, .. } => Some(*offset),
            FormatError::BadMagic { .. } | FormatError::UnsupportedVersion { .. } => Some(0),
            _ => None,
        }
    }
}
