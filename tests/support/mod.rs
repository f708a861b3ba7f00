//! Helpers shared by the end-to-end tests in `tests/`.
#![allow(dead_code)]

use std::path::PathBuf;
use std::process::{Command, Output};

/// Path of the `uts` binary built for these tests.
pub fn uts_bin() -> PathBuf {
    PathBuf::from(env!("CARGO_BIN_EXE_uts"))
}

/// A path as a `uts` argument (the tests' paths are UTF-8).
pub fn s(p: &std::path::Path) -> &str {
    p.to_str().unwrap()
}

/// Runs `uts` with the given arguments and returns its output.
pub fn uts(args: &[&str]) -> Output {
    Command::new(uts_bin())
        .args(args)
        .output()
        .expect("the uts binary runs")
}

/// The shared test meshes folder from `UTS_TEST_DATA`, or `None` with a
/// printed reason (the calling test then returns early, reported as skipped).
pub fn test_data(test: &str) -> Option<PathBuf> {
    match std::env::var_os("UTS_TEST_DATA") {
        Some(d) if !d.is_empty() && PathBuf::from(&d).is_dir() => Some(PathBuf::from(d)),
        _ => {
            eprintln!("SKIPPED {test}: UTS_TEST_DATA is not set to the shared meshes folder");
            None
        }
    }
}

/// Exit code of a finished process (-1 when killed by a signal).
pub fn code(o: &Output) -> i32 {
    o.status.code().unwrap_or(-1)
}

/// Stdout as text.
pub fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// Stderr as text.
pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Parses a command's stdout as one JSON object, panicking with both
/// streams when it is not JSON.
pub fn json(o: &Output) -> serde_json::Value {
    serde_json::from_str(&stdout(o))
        .unwrap_or_else(|e| panic!("not JSON ({e}): {}\n{}", stdout(o), stderr(o)))
}

/// Writes a mesh as a minimal OBJ (positions and faces only), without going
/// through the writers under test.
pub fn write_obj(path: &std::path::Path, m: &uts_mesh::Mesh) {
    let mut s = String::new();
    for p in &m.positions {
        s += &format!("v {} {} {}\n", p.x, p.y, p.z);
    }
    for t in &m.triangles {
        s += &format!("f {} {} {}\n", t[0] + 1, t[1] + 1, t[2] + 1);
    }
    std::fs::write(path, s).unwrap();
}
