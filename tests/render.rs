//! End-to-end tests of `uts render`.

mod support;
