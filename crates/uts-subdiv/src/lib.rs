//! Normal-based adaptive subdivision to condition (1).
#![deny(missing_docs)]
