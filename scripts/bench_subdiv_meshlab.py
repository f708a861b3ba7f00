#!/usr/bin/env python3
"""Speed and memory of `uts subdivide` beside pymeshlab's midpoint refinement
to the same bound, timed in the same run on the same machine.

For each model, Lmax = bounding-box diagonal / 1000 (issue 3). uts runs as a
subprocess under /usr/bin/time -v (peak RSS), --uts-runs times (default 3;
its time is prepare + plan + generate from --json, the best run is the one
compared, every run is listed; several binaries alternate run by run and
are each compared with the same MeshLab run); MeshLab's midpoint filter splits edges
longer than Lmax, repeated until the longest edge is below it (run once:
only its filter calls are timed).

    scripts/.venv/bin/python scripts/bench_subdiv_meshlab.py [--uts PATH [PATH ...]] [--data DIR]
        [--models stanford-bunny.obj spot.obj] [--divisor 1000] [--uts-runs 3]
        [--out docs/subdiv_bench.json]
"""
import argparse
import json
import os
import re
import subprocess
import tempfile
import time

import numpy as np
import pymeshlab as ml


def longest_edge(m):
    v, f = m.vertex_matrix(), m.face_matrix()
    e = np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]])
    return float(np.linalg.norm(v[e[:, 0]] - v[e[:, 1]], axis=1).max())


def meshlab_refine(path, lmax, filt="meshing_surface_subdivision_midpoint", max_iter=12, **kw):
    ms = ml.MeshSet()
    ms.load_new_mesh(path)
    ms.meshing_merge_close_vertices()
    # Only the filter calls are timed: the longest-edge check between them
    # (numpy, over every edge) decides when to stop, which a user who knows
    # the iteration count would not pay, so it is not counted against MeshLab.
    dt = 0.0
    it = 0
    while longest_edge(ms.current_mesh()) > lmax and it < max_iter:
        t = time.perf_counter()
        getattr(ms, filt)(iterations=1, threshold=ml.PureValue(lmax), **kw)
        dt += time.perf_counter() - t
        it += 1
    return ms, dt, it


def run_uts(uts, path, out, lmax, scheme="arc"):
    cmd = ["/usr/bin/time", "-v", uts, "subdivide", path, "-o", out, "--lmax", repr(lmax), "--scheme", scheme, "--json"]
    t = time.perf_counter()
    p = subprocess.run(cmd, capture_output=True, text=True, check=True)
    wall = time.perf_counter() - t
    rss_kb = int(re.search(r"Maximum resident set size \(kbytes\): (\d+)", p.stderr).group(1))
    return json.loads(p.stdout), wall, rss_kb


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--uts", nargs="+", default=["target/release/uts"],
                    help="one or more uts binaries (several: run alternately, each against the same MeshLab run)")
    ap.add_argument("--data", default=os.environ.get("UTS_TEST_DATA", "../shared/data"))
    ap.add_argument("--models", nargs="+", default=["stanford-bunny.obj", "spot.obj"])
    ap.add_argument("--divisor", type=float, default=1000.0)
    ap.add_argument("--uts-runs", type=int, default=3, help="uts runs per model and binary; the best is compared")
    ap.add_argument("--out", default="docs/subdiv_bench.json")
    a = ap.parse_args()
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for name in a.models:
            path = os.path.join(a.data, name)
            ms = ml.MeshSet()
            ms.load_new_mesh(path)
            bb = ms.current_mesh().bounding_box()
            lmax = bb.diagonal() / a.divisor
            # The binaries alternate run by run (A B A B ...), so that the
            # load of this shared machine falls on all of them alike.
            runs = {u: [] for u in a.uts}
            for _ in range(max(1, a.uts_runs)):
                for u in a.uts:
                    j, wall, rss = run_uts(u, path, os.path.join(tmp, "o.ply"), lmax)
                    sub_s = j["seconds"]["prepare"] + j["seconds"]["plan"] + j["seconds"]["generate"]
                    runs[u].append((sub_s, j, wall, rss))
            mls, ml_s, it = meshlab_refine(path, lmax)
            m = mls.current_mesh()
            for u in a.uts:
                uts_runs_s = [r[0] for r in runs[u]]
                sub_s, j, wall, _ = min(runs[u], key=lambda r: r[0])
                rss = max(r[3] for r in runs[u])
                row = {
                    "model": name,
                    "uts": u,
                    "lmax_m": lmax,
                    "uts_triangles": j["output_triangles"],
                    "uts_ratio_to_ideal": j["output"]["ratio_to_ideal"],
                    "uts_longest_over_lmax": j["output"]["longest_edge_over_lmax"],
                    "uts_subdivide_s": sub_s,
                    "uts_subdivide_runs_s": uts_runs_s,
                    "uts_generate_s": j["seconds"]["generate"],
                    "uts_wall_s": wall,
                    "uts_tri_per_s": j["output_triangles"] / sub_s,
                    "uts_peak_rss_bytes": rss * 1024,
                    "uts_peak_rss_bytes_per_triangle": rss * 1024 / j["output_triangles"],
                    "meshlab_triangles": m.face_number(),
                    "meshlab_iterations": it,
                    "meshlab_longest_over_lmax": longest_edge(m) / lmax,
                    "meshlab_s": ml_s,
                    "meshlab_tri_per_s": m.face_number() / ml_s,
                }
                row["speedup"] = row["uts_tri_per_s"] / row["meshlab_tri_per_s"]
                # The same ratio for the slowest uts run (how much the load moved it).
                row["speedup_worst_uts_run"] = (j["output_triangles"] / max(uts_runs_s)) / row["meshlab_tri_per_s"]
                print(json.dumps(row), flush=True)
                rows.append(row)
    with open(a.out, "w") as f:
        json.dump(
            {
                "machine": os.uname().nodename + f", {os.cpu_count()} cpus",
                "load_average_at_end": os.getloadavg(),
                "uts": a.uts,
                "uts_runs": a.uts_runs,
                "rows": rows,
            },
            f,
            indent=1,
        )


if __name__ == "__main__":
    main()
