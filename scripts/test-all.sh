#!/usr/bin/env bash
# The whole test suite: Rust (unit, property, end-to-end) and the Python
# cross-checks. Creates the pinned Python venv on first use.
#   UTS_TEST_DATA=../shared/data ./scripts/test-all.sh
set -euo pipefail
# Nothing here reads stdin.
exec </dev/null
cd "$(dirname "${BASH_SOURCE[0]}")/.."
export UTS_TEST_DATA="${UTS_TEST_DATA:-}"
echo "== Rust: cargo test --workspace --release (UTS_TEST_DATA=${UTS_TEST_DATA:-unset})"
cargo build --release --workspace --all-targets
cargo test --release --workspace
if [ -d fuzz ]; then
  echo "== fuzz targets compile (cargo check)"
  # Into the workspace's target folder, whose cached rustc probe
  # (.rustc_info.json) then serves this check too. cargo's probe feeds
  # `rustc -` from /dev/null; one CI run failed here because /dev/null had
  # become a regular file holding other programs' output (on our machine,
  # an earlier `uts pack -o /dev/null` as root had renamed a file over it;
  # the writers now write devices in place).
  CARGO_TARGET_DIR="$PWD/target" cargo check --quiet --manifest-path fuzz/Cargo.toml
fi
echo "== Python cross-checks (scripts/tests)"
venv="$(./scripts/venv.sh)"
# The binary cargo just built: under CARGO_TARGET_DIR when that is set.
target_dir="${CARGO_TARGET_DIR:-target}"
case "$target_dir" in /*) ;; *) target_dir="$PWD/$target_dir" ;; esac
export UTS_BIN="$target_dir/release/uts"
"$venv/bin/python" -m pytest -q scripts/tests
