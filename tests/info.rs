//! End-to-end tests of `uts info`.

mod support;
