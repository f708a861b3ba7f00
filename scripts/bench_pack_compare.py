#!/usr/bin/env python3
"""Encode/decode throughput and size of the packed UTS format (paper,
compact, compact2, both compact profiles + zstd) beside Draco and meshoptimizer decoders, in the
same run, on the same machine, one core each.

Usage:
  scripts/bench_pack_compare.py MESH.ply [MESH.ply ...] --lmax METRES [--m 25] [--reps 3] [--json OUT.json]
      [--rounds N] [--codec-bench PATH=LABEL ...]

MESH.ply: binary PLY from `uts subdivide` (e.g. the bunny at Lmax = diagonal/1000).
compact2+zstd19 rows: the split transport 2 in 65535-triangle blocks (the
`uts pack` default), then in 16384-triangle blocks, then the plain zstd
frame of transport 1.
The uts side runs `cargo run --release -p uts-format --example codec_bench`.
With --codec-bench (repeatable), prebuilt codec_bench binaries are run
instead, their rows prefixed by LABEL (e.g. an old build copied aside beside
the new one). With --rounds N, every uts binary and the Python codecs run N
times in turn (alternating, so that load changes hit all alike) and each
row keeps its best round.
With --cpu-time, every decode rate is per second of on-CPU time instead of
wall time: uts from codec_bench's `decode_cpu_s` (the mean over REPS, from
/proc/thread-self/schedstat), Draco and meshoptimizer from Python's
time.thread_time (the best of REPS), so that other jobs on a loaded
machine do not count.
Ratios are against Draco 14-bit decode measured in the same run.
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
from pack_baselines import draco, keep_best, machine, meshopt, read_ply  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def uts_cases(mesh, lmax, m, reps, binary=None):
    args = [mesh, str(lmax), str(m), str(reps)]
    if binary:
        cmd = [binary] + args
    else:
        cmd = ["cargo", "run", "--quiet", "--release", "-p", "uts-format", "--example", "codec_bench", "--"] + args
    out = subprocess.run(cmd, cwd=ROOT, check=True, capture_output=True, text=True).stdout
    return [json.loads(l) for l in out.splitlines() if l.startswith("{")]


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("meshes", nargs="+")
    ap.add_argument("--lmax", type=float, required=True, help="Lmax of the subdivided meshes, metres")
    ap.add_argument("--m", type=float, default=25.0)
    ap.add_argument("--reps", type=int, default=3)
    ap.add_argument("--json", help="write all results here")
    ap.add_argument("--rounds", type=int, default=1, help="alternating rounds; each row keeps its best")
    ap.add_argument("--codec-bench", action="append", default=[], metavar="PATH=LABEL",
                    help="a prebuilt codec_bench binary and the label of its rows (repeatable)")
    ap.add_argument("--cpu-time", action="store_true", help="decode rates per on-CPU second (see above)")
    a = ap.parse_args()
    if a.cpu_time:
        # pack_baselines times its decoders with time.perf_counter.
        pack_baselines.time = types.SimpleNamespace(perf_counter=time.thread_time)
    bins = [tuple(b.split("=", 1)) if "=" in b else (b, os.path.basename(b)) for b in a.codec_bench] or [(None, "")]
    results = {"machine": machine(), "runs": []}
    for mesh in a.meshes:
        pts, faces = read_ply(mesh)
        best = {}

        for _ in range(a.rounds):
            for binary, label in bins:
                prefix = f"{label} " if label else ""
                for c in uts_cases(mesh, a.lmax, a.m, a.reps, binary):
                    results["paper_kernel"] = c.get("paper_kernel", "?")
                    if a.cpu_time:
                        for k in ("decode", "decode_into"):
                            c[f"{k}_s"] = c[f"{k}_cpu_s"]
                            c[f"{k}_tri_per_s"] = c[f"{k}_cpu_tri_per_s"]
                        c["decode_bytes_per_s"] = c["decode_tri_per_s"] * 36.0
                    keep_best(best, {"codec": f"{prefix}uts {c['case']} M={c['m']:g}", "bits_per_triangle": c["bits_per_triangle"],
                          "bytes": c["bytes"], "decode_s": c["decode_s"], "decode_tri_per_s": c["decode_tri_per_s"],
                          "encode_tri_per_s": c["encode_tri_per_s"], "decode_bytes_per_s": c["decode_bytes_per_s"],
                          "max_error_m": c["max_error_m"]})
                    if "decode_into_tri_per_s" in c:
                        keep_best(best, {"codec": f"{prefix}uts {c['case']} M={c['m']:g} next_into",
                              "bits_per_triangle": c["bits_per_triangle"], "bytes": c["bytes"],
                              "decode_s": c["decode_into_s"], "decode_tri_per_s": c["decode_into_tri_per_s"],
                              "encode_tri_per_s": c["encode_tri_per_s"],
                              "decode_bytes_per_s": c["decode_into_tri_per_s"] * 36.0,
                              "max_error_m": c["max_error_m"]})
            for bits in (11, 12, 13, 14, 16):
                keep_best(best, draco(pts, faces, bits, a.reps))
            keep_best(best, meshopt(pts, faces, 16, a.reps))
        rows = list(best.values())
        base = next(r for r in rows if r["codec"] == "draco 14-bit")
        print(f"\n{os.path.basename(mesh)}: {len(faces)} triangles, Lmax {a.lmax} m, dl {a.lmax / a.m:.3e} m")
        print(f"{'codec':<36} {'bits/tri':>9} {'max err m':>10} {'decode Mtri/s':>14} {'GB/s out':>9} {'x draco14':>10}")
        for r in rows:
            r["decode_vs_draco14"] = r["decode_tri_per_s"] / base["decode_tri_per_s"]
            # Decoded bytes per second: uts lattice triangles (36 bytes each);
            # the indexed codecs' outputs are not comparable, so not shown.
            gbs = f"{r['decode_bytes_per_s'] / 1e9:>9.2f}" if "decode_bytes_per_s" in r else f"{'-':>9}"
            print(f"{r['codec']:<36} {r['bits_per_triangle']:>9.3f} {r['max_error_m']:>10.3e} "
                  f"{r['decode_tri_per_s'] / 1e6:>14.2f} {gbs} {r['decode_vs_draco14']:>10.2f}")
        results["runs"].append({"mesh": os.path.basename(mesh), "triangles": int(len(faces)), "lmax_m": a.lmax,
                                "m": a.m, "rows": rows})
    results["clock"] = "on-CPU time" if a.cpu_time else "wall time"
    print(f"\nmachine: {results['machine']}; uts paper decode kernel: {results.get('paper_kernel', '?')}; "
          f"rates per second of {results['clock']}")
    if a.json:
        with open(a.json, "w") as f:
            json.dump(results, f, indent=1)


if __name__ == "__main__":
    main()
