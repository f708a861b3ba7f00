#!/usr/bin/env bash
# The whole test suite: Rust (unit, property, end-to-end) and the Python
# cross-checks. Creates the pinned Python venv on first use.
#   UTS_TEST_DATA=../shared/data ./scripts/test-all.sh
set -euo pipefail
# cargo probes rustc by piping a program into `rustc -`; under some CI
# runners that child inherits a stdin carrying earlier build output, which
# rustc then tries to compile. Nothing here reads stdin, so close it.
exec </dev/null
cd "$(dirname "${BASH_SOURCE[0]}")/.."
export UTS_TEST_DATA="${UTS_TEST_DATA:-}"
echo "== Rust: cargo test --workspace --release (UTS_TEST_DATA=${UTS_TEST_DATA:-unset})"
cargo build --release --workspace --all-targets
cargo test --release --workspace
if [ -d fuzz ]; then
  echo "== fuzz targets compile (cargo check)"
  # Into the workspace's target folder, whose cached rustc probe
  # (.rustc_info.json) then serves this check too. One retry for the
  # probe failure seen once on CI (rustc compiling stray text as its
  # probe input), which no local run reproduced.
  fuzz_check() { CARGO_TARGET_DIR="$PWD/target" cargo check --quiet --manifest-path fuzz/Cargo.toml; }
  fuzz_check || { echo "fuzz check failed; retrying once"; fuzz_check; }
fi
echo "== Python cross-checks (scripts/tests)"
venv="$(./scripts/venv.sh)"
export UTS_BIN="$PWD/target/release/uts"
"$venv/bin/python" -m pytest -q scripts/tests
