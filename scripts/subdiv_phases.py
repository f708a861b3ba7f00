#!/usr/bin/env python3
"""Per-phase seconds of two `uts` binaries, alternating run by run (A B A
B ...) in one loop: `uts subdivide --json` at Lmax = bbox diagonal /
DIVISOR, with RAYON_NUM_THREADS set to each of THREADS. Prints the load
average before and after, and per model and thread count the best of RUNS
of `prepare` and of prepare + plan + generate for each binary, and the
ratio old / new.

    scripts/.venv/bin/python scripts/subdiv_phases.py --old OLD_UTS --new NEW_UTS
        [--data DIR] [--models spot.obj stanford-bunny.obj] [--divisor 1000]
        [--runs 7] [--threads 2 1]
"""
import argparse
import json
import os
import subprocess
import tempfile


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--old", required=True)
    ap.add_argument("--new", required=True)
    ap.add_argument("--data", default="/work/shared/data")
    ap.add_argument("--models", nargs="+", default=["spot.obj", "stanford-bunny.obj"])
    ap.add_argument("--divisor", type=float, default=1000.0)
    ap.add_argument("--runs", type=int, default=7)
    ap.add_argument("--threads", nargs="+", type=int, default=[2, 1])
    a = ap.parse_args()
    print("load before:", os.getloadavg())
    with tempfile.TemporaryDirectory() as d:
        out = os.path.join(d, "out.ply")
        for m in a.models:
            path = os.path.join(a.data, m)
            info = json.loads(subprocess.run([a.old, "info", path, "--json"],
                                             capture_output=True, text=True,
                                             check=True).stdout)
            lmax = info["bounds"]["diagonal_m"] / a.divisor
            for t in a.threads:
                best = {}
                for _ in range(a.runs):
                    for name, uts in (("old", a.old), ("new", a.new)):
                        env = dict(os.environ, RAYON_NUM_THREADS=str(t))
                        p = subprocess.run([uts, "subdivide", path, "--lmax", repr(lmax),
                                            "-o", out, "--json"], capture_output=True,
                                           text=True, check=True, env=env)
                        s = json.loads(p.stdout)["seconds"]
                        run = (s["prepare"], s["prepare"] + s["plan"] + s["generate"])
                        b = best.get(name, (float("inf"), float("inf")))
                        best[name] = (min(b[0], run[0]), min(b[1], run[1]))
                (op, ot), (np_, nt) = best["old"], best["new"]
                print(f"{m} Lmax {lmax!r} threads {t}: prepare {op * 1e3:.1f} -> "
                      f"{np_ * 1e3:.1f} ms ({op / np_:.2f}x); prepare+plan+generate "
                      f"{ot:.3f} -> {nt:.3f} s ({ot / nt:.3f}x)")
    print("load after:", os.getloadavg())


if __name__ == "__main__":
    main()
