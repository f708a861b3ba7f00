//! The packed UTS format (method.md §4, formula (2)).
#![deny(missing_docs)]

pub mod lattice;

pub use lattice::{Lattice, LatticePoint, LatticeTriangle};
