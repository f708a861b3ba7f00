//! End-to-end tests of `uts cost`.

mod support;
