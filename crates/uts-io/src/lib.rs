//! Mesh readers and writers.
#![deny(missing_docs)]
