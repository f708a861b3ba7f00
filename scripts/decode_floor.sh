#!/usr/bin/env bash
# The decode floor of the compact2 traversal bitstream: how fast the fast
# split-transport decoder (crates/uts-format/src/fast_decode_split.rs) runs
# when parts of its work are taken out, so that what is left bounds any
# decoder of the same bitstream on this core.
#
# Usage:
#   scripts/decode_floor.sh [--reps N] [--rounds R] [--callgrind] FILE.uts [FILE.uts ...]
#
# FILE.uts: `uts pack ... --profile compact2 --zstd 19` files (transport 2).
# Builds decode_bench four times from a scratch worktree of HEAD with
# scripts/decode_floor.patch applied, each with other compile-time switches:
#   full      the decoder as it is (the patch changes nothing without switches)
#   no-geom   every predicted vertex is its gate vertex (no frame, no apex,
#             no division or square root) and the exact box is not checked
#   +no-crc   also no bit-packed rebuild of the payload and no block CRC
#   +no-emit  also no triangle written (the output holds the right count)
# The outputs of the last three are wrong on purpose: they are measurements,
# not decoders. The patch was made against the decoder of commit fb26197
# (unchanged since); if a later change to fast_decode_compact2.rs or
# fast_decode_split.rs makes `git apply` refuse it, the script stops there
# and the patch must be redone by hand. Each variant runs `decode_bench REPS FILE` pinned to core 1,
# the four alternating, R rounds; the table keeps each one's best
# iterator rate (M triangles per on-CPU second, thread CPU clock). With
# --callgrind, each variant also decodes each file once under valgrind's
# callgrind (`decode_bench 1`: one iterator and one `next_into` decode) and
# the whole run's instructions per decoded triangle are printed.
set -euo pipefail
reps=20
rounds=3
callgrind=0
while [[ $# -gt 0 ]]; do
  case "$1" in
    --reps) reps="$2"; shift 2 ;;
    --rounds) rounds="$2"; shift 2 ;;
    --callgrind) callgrind=1; shift ;;
    -h|--help) sed -n '2,/^set -euo/p' "$0" | sed '$d'; exit 0 ;;
    *) break ;;
  esac
done
[[ $# -ge 1 ]] || { echo "usage: $0 [--reps N] [--rounds R] FILE.uts ..." >&2; exit 2; }
root="$(cd "$(dirname "$0")/.." && pwd)"
work="$(mktemp -d)"
trap 'git -C "$root" worktree remove --force "$work/src" >/dev/null 2>&1 || true; rm -rf "$work"' EXIT
git -C "$root" worktree add -q --detach "$work/src" HEAD
git -C "$work/src" apply "$root/scripts/decode_floor.patch"
target="${CARGO_TARGET_DIR:-$root/target}/decode_floor"
declare -A envs=([full]="" [no-geom]="EXP_NO_GEOM=1" [+no-crc]="EXP_NO_GEOM=1 EXP_NO_CRC=1"
                 [+no-emit]="EXP_NO_GEOM=1 EXP_NO_CRC=1 EXP_NO_EMIT=1")
order=(full no-geom +no-crc +no-emit)
for v in "${order[@]}"; do
  (cd "$work/src" && env ${envs[$v]} CARGO_TARGET_DIR="$target" \
     cargo build --quiet --release -p uts-format --example decode_bench < /dev/null)
  cp "$target/release/examples/decode_bench" "$work/db-$v"
done
for f in "$@"; do
  f="$(cd "$(dirname "$f")" && pwd)/$(basename "$f")"
  declare -A best=()
  for ((r = 0; r < rounds; r++)); do
    for v in "${order[@]}"; do
      rate=$(taskset -c 1 "$work/db-$v" "$reps" "$f" | python3 -c \
        'import json,sys; print(json.loads(sys.stdin.read())["iter"]["cpu_tri_per_s"] / 1e6)')
      if [[ -z "${best[$v]:-}" ]] || python3 -c "import sys; sys.exit(not $rate > ${best[$v]})"; then
        best[$v]=$rate
      fi
    done
  done
  echo "$(basename "$f") (load $(cut -d' ' -f1-3 /proc/loadavg)):"
  for v in "${order[@]}"; do
    printf '  %-9s %7.1f M triangles per CPU-second  (%.2fx full)\n' "$v" "${best[$v]}" \
      "$(python3 -c "print(${best[$v]} / ${best[full]})")"
  done
  if [[ $callgrind == 1 ]]; then
    for v in "${order[@]}"; do
      tri=$("$work/db-$v" 1 "$f" | python3 -c 'import json,sys; print(json.loads(sys.stdin.read())["triangles"])')
      ir=$(valgrind --tool=callgrind --callgrind-out-file="$work/cg.out" "$work/db-$v" 1 "$f" 2>&1 >/dev/null |
           sed -n 's/.*Collected : \([0-9]*\).*/\1/p')
      printf '  %-9s %7.0f instructions per triangle (callgrind, whole run)\n' "$v" \
        "$(python3 -c "print($ir / (2 * $tri))")"
    done
  fi
  unset best
done
