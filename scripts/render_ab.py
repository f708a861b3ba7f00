#!/usr/bin/env python3
"""Alternating A/B of ``uts render --json`` binaries on one file: the best
of N runs of the decode + draw stage (``seconds.frame``), the draw stage
(``seconds.draw``) and the decode + draw threads' CPU time (``stats.cpu_s``),
with the first binary as the baseline of the ratios.

``render_ab.py N PACKED SUPERSAMPLE THREADS BASELINE_UTS UTS [UTS ...]``

With ``THREADS`` = 1 every run is pinned to core 0 (``taskset -c 0``), the
per-core figure; otherwise ``RAYON_NUM_THREADS`` threads on any core. Runs
alternate binary by binary, so the machine's load hits every binary alike.
Prints one line per binary (input triangles per second of each time), and
under it the spread (minimum, quartiles, maximum) of its decode + draw rate
over the N runs.
"""

import json
import os
import statistics
import subprocess
import sys


def main() -> int:
    if len(sys.argv) < 7:
        print(__doc__, file=sys.stderr)
        return 2
    n, f, ss, threads = int(sys.argv[1]), sys.argv[2], sys.argv[3], sys.argv[4]
    bins = sys.argv[5:]
    res: dict[str, list] = {b: [] for b in bins}
    for _ in range(n):
        for b in bins:
            env = {**os.environ, "RAYON_NUM_THREADS": threads}
            cmd = (["taskset", "-c", "0"] if threads == "1" else []) + [
                b, "render", f, "-o", "/tmp/render_ab.png",
                "--supersample", ss, "--json"]
            d = json.loads(subprocess.run(cmd, env=env, capture_output=True, text=True, check=True).stdout)
            st = d["stats"]
            res[b].append((st["frame_s"], st["draw_s"], st["cpu_s"], d["triangles_streamed"]))
    base = None
    for b in bins:
        r = res[b]
        fr, dr, cpu, tri = min(x[0] for x in r), min(x[1] for x in r), min(x[2] for x in r), r[0][3]
        line = (f"{b} threads={threads} ss={ss} best of {n}: decode+draw {fr * 1e3:.1f} ms "
                f"({tri / fr / 1e6:.1f} M/s), draw {dr * 1e3:.1f} ms ({tri / dr / 1e6:.1f} M/s), "
                f"decode+draw CPU {cpu * 1e3:.1f} ms ({tri / cpu / 1e6:.1f} M/CPU-s)")
        if base:
            line += f"; x{base[0] / fr:.2f} decode+draw, x{base[1] / dr:.2f} draw, x{base[2] / cpu:.2f} CPU"
        else:
            base = (fr, dr, cpu)
        print(line)
        # The spread of the same runs: one frame's rate on a shared machine
        # depends on whether both cores were free for it.
        rates = sorted(tri / x[0] / 1e6 for x in r)
        q = statistics.quantiles(rates, n=4) if len(rates) > 1 else rates * 3
        print(f"    decode+draw M/s over the {n} runs: min {rates[0]:.1f}, quartiles "
              f"{q[0]:.1f} / {q[1]:.1f} (median) / {q[2]:.1f}, max {rates[-1]:.1f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
