//! End-to-end tests of `uts pack`.

mod support;
