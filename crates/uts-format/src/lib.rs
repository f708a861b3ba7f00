//! The packed UTS format (method.md §4, formula (2)): one mesh-wide integer
//! lattice, self-contained blocks of strips (a base triangle, then one
//! record per following triangle: a strip-control bit and the new vertex as
//! an offset or a predicted residual), per-block widths, bounding boxes,
//! normal cones and CRC-32 checksums, an escape for offsets that do not fit,
//! an index for random access, and optional zstd transport.
//!
//! The normative description is `format-spec/README.md`; this crate is its
//! reference implementation.
//!
//! - Encode: [`pack::pack_mesh`] (mesh → file, with measures), or the
//!   streaming [`Encoder`] (strips → `Write`).
//! - Decode: the streaming [`BlockReader`] (`Read` → [`DecodedBlock`]s),
//!   or [`IndexedReader`] for random access to one block.
//! - Verify: [`verify`] computes the bit budget of (16)-(18), (20).
//!
//! Decoders are safe on untrusted input: any byte sequence ends in blocks or
//! a typed [`FormatError`] naming the block, the byte and what was expected.
#![deny(missing_docs)]
// Axis loops `for k in 0..3` index several arrays (min, max, point) at once;
// iterator forms would obscure the per-axis formulas.
#![allow(clippy::needless_range_loop)]

pub mod bits;
pub mod block;
pub mod checksum;
pub mod decoder;
pub mod encoder;
pub mod error;
mod fast_decode;
mod fast_decode_compact;
mod fast_decode_compact2;
#[cfg(target_arch = "x86_64")]
mod fast_decode_compact_avx2;
mod fast_decode_paper;
#[cfg(target_arch = "x86_64")]
mod fast_decode_paper_avx2;
mod fast_decode_split;
pub mod fast_decode_visit;
pub mod header;
pub mod index;
pub mod lattice;
pub mod mapped;
pub mod normal_cone;
pub mod pack;
pub mod partition;
pub mod profile_compact;
pub mod profile_compact2;
pub mod profile_paper;
pub mod strip;
pub mod trailer;
pub mod transport_split;
pub mod verify;

pub use block::{BlockStats, BlockWidths, DecodedBlock};
pub use decoder::BlockReader;
pub use encoder::{EncodeSummary, Encoder};
pub use error::FormatError;
pub use fast_decode_visit::{IndexedStrips, StripVisitor, Visited};
pub use header::{Header, Profile, Transport, ViewRecord};
pub use index::IndexedReader;
pub use lattice::{Lattice, LatticePoint, LatticeTriangle};
pub use mapped::MappedFile;
pub use normal_cone::NormalCone;
pub use strip::{LatticeStrip, StripEdge, StripStep};
pub use trailer::{IndexEntry, Totals};
