//! End-to-end tests of `uts budget`.

mod support;
