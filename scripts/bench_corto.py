#!/usr/bin/env python3
"""Corto (Ponchio's fast-decoding mesh codec, cnr-isti-vclab/corto) beside
Draco 13/14-bit and the uts compact2 profiles, in the same run, decode rates
per second of on-CPU time for all.

Usage:
  taskset -c 1 scripts/bench_corto.py MESH.ply --lmax METRES --corto-bench BIN
      [--m 25] [--reps 5] [--rounds 2] [--codec-bench PATH] [--json OUT.json]

MESH.ply: binary PLY from `uts subdivide`. BIN: scripts/corto_bench.cpp
compiled against a Corto checkout (not part of this repository; the build
command is at the top of corto_bench.cpp). --codec-bench: a prebuilt
`codec_bench` example binary (default: `cargo run --release -p uts-format
--example codec_bench`).

Corto rows (each one encode, then REPS decodes timed on the thread CPU
clock, best kept; decoded triangles checked against the input, see
corto_bench.cpp):
  corto q=dl            Corto as it quantizes (truncation): error < dl
  corto q=dl round      origin at the bounding box, decoded to cell middles:
                        error dl/2, the uts lattice's (dl = Lmax / M)
  corto q=dl round, heap malloc
                        the same with GLIBC_TUNABLES keeping glibc's malloc
                        off mmap and from trimming, so that the decoder's
                        large arrays (allocated in every decode) are not
                        page-faulted in afresh each time
  corto q=dl round, 65535-tri chunks
                        the same, the triangles (in file order) cut into
                        runs of 65535 (the uts compact2 + zstd block size),
                        each its own Corto stream with its own vertices, as
                        Nexus stores patches
  corto @draco13/14     q = Draco's step at 13/14 bits (largest extent /
                        (2^bits - 1)), rounded: Draco's error
Draco: pack_baselines.draco() with its clock set to time.thread_time (best of
REPS). uts: codec_bench's decode_cpu_s (mean on-CPU seconds over REPS, the
thread CPU clock), rows compact+zstd19, compact2, compact2+zstd19
(transport 2, the `uts pack` default). With --rounds N everything runs N
times in turn, alternating, and each row keeps its best round. The ratio
column is against Draco 14-bit of the same run.
"""

import argparse
import json
import os
import subprocess
import sys
import time
import types

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import pack_baselines  # noqa: E402
from bench_pack_compare import uts_cases  # noqa: E402
from pack_baselines import draco, keep_best, machine, read_ply  # noqa: E402

UTS_CASES = {"compact+zstd19": "uts compact + zstd 19", "compact2": "uts compact2",
             "compact2+zstd19": "uts compact2 + zstd 19 (transport 2)"}


# glibc malloc kept from returning large blocks to the kernel (and from
# serving them with mmap), so that a decode's big arrays are not faulted in
# afresh every time.
HEAP_TUNABLES = "glibc.malloc.mmap_threshold=1073741824:glibc.malloc.trim_threshold=4294967295"


def corto(binary, mesh, q, rnd, chunk, heap, reps, label):
    cmd = [binary, mesh, "--q", repr(q), "--reps", str(reps), "--chunk", str(chunk)] + (["--round"] if rnd else [])
    env = dict(os.environ, GLIBC_TUNABLES=HEAP_TUNABLES) if heap else None
    out = subprocess.run(cmd, check=True, capture_output=True, text=True, env=env).stdout
    r = json.loads(next(l for l in out.splitlines() if l.startswith("{")))
    if r["triangles_matched"] != r["triangles_in"] or r["vertices_unmatched"]:
        raise SystemExit(f"corto decode check failed: {r}")
    r.update(codec=label, decode_s=r["decode_cpu_s_best"], decode_tri_per_s=r["decode_cpu_tri_per_s"])
    return r


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("mesh")
    ap.add_argument("--lmax", type=float, required=True, help="Lmax of the subdivided mesh, metres")
    ap.add_argument("--m", type=float, default=25.0, help="uts lattice divisor: dl = Lmax / M")
    ap.add_argument("--corto-bench", required=True, help="the compiled scripts/corto_bench.cpp")
    ap.add_argument("--codec-bench", help="a prebuilt codec_bench binary (default: cargo run)")
    ap.add_argument("--reps", type=int, default=5)
    ap.add_argument("--rounds", type=int, default=2, help="alternating rounds; each row keeps its best")
    ap.add_argument("--json", help="write all results here")
    a = ap.parse_args()
    # pack_baselines times its decoders with time.perf_counter: on-CPU instead.
    pack_baselines.time = types.SimpleNamespace(perf_counter=time.thread_time)

    pts, faces = read_ply(a.mesh)
    dl = a.lmax / a.m
    ext = float((pts.max(axis=0) - pts.min(axis=0)).max())
    corto_runs = [(dl, False, 0, False, "corto q=dl"), (dl, True, 0, False, "corto q=dl round"),
                  (dl, True, 0, True, "corto q=dl round, heap malloc"),
                  (dl, True, 65535, False, "corto q=dl round, 65535-tri chunks")]
    corto_runs += [(ext / ((1 << b) - 1), True, 0, False, f"corto @draco{b}") for b in (13, 14)]
    best = {}

    for _ in range(a.rounds):
        for q, rnd, chunk, heap, label in corto_runs:
            keep_best(best, corto(a.corto_bench, a.mesh, q, rnd, chunk, heap, a.reps, label))
        for bits in (13, 14):
            keep_best(best, draco(pts, faces, bits, a.reps))
        for c in uts_cases(a.mesh, a.lmax, a.m, a.reps, a.codec_bench):
            if c["case"] in UTS_CASES:
                keep_best(best, {"codec": UTS_CASES[c["case"]], "bits_per_triangle": c["bits_per_triangle"], "bytes": c["bytes"],
                      "decode_s": c["decode_cpu_s"], "decode_tri_per_s": c["decode_cpu_tri_per_s"],
                      "max_error_m": c["max_error_m"]})
    order = [l for *_, l in corto_runs] + ["draco 13-bit", "draco 14-bit"] + list(UTS_CASES.values())
    rows = [best[k] for k in order if k in best]
    base = best["draco 14-bit"]["decode_tri_per_s"]
    print(f"\n{os.path.basename(a.mesh)}: {len(faces)} triangles, Lmax {a.lmax} m, dl {dl:.3e} m; "
          f"M triangles per on-CPU second, best of {a.rounds} rounds")
    print(f"{'codec':<40} {'bits/tri':>9} {'max err m':>10} {'err/dl':>7} {'M tri/CPU-s':>12} {'x draco14':>10}")
    for r in rows:
        r["decode_vs_draco14"] = r["decode_tri_per_s"] / base
        print(f"{r['codec']:<40} {r['bits_per_triangle']:>9.3f} {r['max_error_m']:>10.3e} {r['max_error_m'] / dl:>7.3f} "
              f"{r['decode_tri_per_s'] / 1e6:>12.2f} {r['decode_vs_draco14']:>10.2f}")
    print(f"\nmachine: {machine()}; load average {os.getloadavg()[0]:.2f} at the end")
    if a.json:
        # The schema of bench_pack_compare.py --json (one run), so that
        # pack_speed_chart.py reads both alike.
        run = {"mesh": os.path.basename(a.mesh), "triangles": int(len(faces)), "lmax_m": a.lmax, "m": a.m,
               "rows": rows}
        with open(a.json, "w") as f:
            json.dump({"machine": machine(), "clock": "on-CPU time", "runs": [run]}, f, indent=1)


if __name__ == "__main__":
    main()
