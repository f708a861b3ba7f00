//! End-to-end tests of `uts demo`.

mod support;
