#!/usr/bin/env bash
# The core's clock, estimated from a chain of dependent adds (one per cycle
# on x86-64), for turning rates into cycles per item on a VM without cycle
# counters (docs/format.md, "The decode floor of the traversal bitstream").
#
# Usage: scripts/clock_ghz.sh [CORE]   (default core 1; needs cc)
set -euo pipefail
core="${1:-1}"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
cat > "$work/clk.c" <<'C'
#include <stdio.h>
#include <time.h>
int main(void) {
    struct timespec a, b;
    unsigned long x = 1;
    const long n = 2000000000L;
    clock_gettime(CLOCK_MONOTONIC, &a);
    for (long i = 0; i < n; i++)
        __asm__ volatile("add $1, %0\n\tadd $1, %0\n\tadd $1, %0\n\tadd $1, %0" : "+r"(x));
    clock_gettime(CLOCK_MONOTONIC, &b);
    double s = (b.tv_sec - a.tv_sec) + (b.tv_nsec - a.tv_nsec) * 1e-9;
    printf("%.2f GHz (4 dependent adds per iteration, %ld iterations, check %lu)\n", 4.0 * n / s / 1e9, n, x);
    return 0;
}
C
cc -O2 -o "$work/clk" "$work/clk.c"
taskset -c "$core" "$work/clk"
