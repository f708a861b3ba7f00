//! End-to-end tests of `uts subdivide`.

mod support;
