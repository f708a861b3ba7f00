//! Streaming renderer for packed UTS.
#![deny(missing_docs)]
