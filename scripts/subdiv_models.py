#!/usr/bin/env python3
"""Two `uts` binaries side by side on the shared models: `uts subdivide` at
Lmax = bbox diagonal / DIVISOR, run alternately (binary A, binary B, model
by model) for ROUNDS rounds in one loop, under /usr/bin/time -v. Prints one
JSON line per run and then a markdown table (triangles, ratio to the ideal
count (19), longest edge / Lmax, charts, output triangles per second over
prepare + plan + generate, peak RSS per output triangle; seconds are the
best of the rounds).

    scripts/.venv/bin/python scripts/subdiv_models.py --old OLD_UTS --new NEW_UTS
        [--data DIR] [--divisor 1000] [--rounds 2] [--models spot.obj ...]
"""
import argparse
import json
import os
import re
import subprocess
import tempfile

MODELS = ["spot.obj", "fandisk.obj", "teapot.obj", "suzanne.obj",
          "stanford-bunny.obj", "igea.ply", "box-khronos.gltf"]


def run(uts, path, divisor):
    info = json.loads(subprocess.run([uts, "info", path, "--json"], capture_output=True,
                                     text=True, check=True).stdout)
    lmax = info["bounds"]["diagonal_m"] / divisor
    with tempfile.TemporaryDirectory() as d:
        out = os.path.join(d, "out.ply")
        p = subprocess.run(["/usr/bin/time", "-v", uts, "subdivide", path, "-o", out,
                            "--lmax", repr(lmax), "--json"], capture_output=True, text=True)
    j = json.loads(p.stdout)
    rss = int(re.search(r"Maximum resident set size \(kbytes\): (\d+)", p.stderr).group(1)) * 1024
    s, t, o = j["seconds"], j["output_triangles"], j["output"]
    return dict(model=os.path.basename(path), bin=uts, rc=p.returncode, triangles=t,
                predicted=j["predicted_triangles"], ratio=o["ratio_to_ideal"],
                longest_over_lmax=o["longest_edge_over_lmax"],
                boundary_edges=o["edges"]["boundary_edges"],
                non_manifold_edges=o["edges"]["non_manifold_edges"],
                charts=j.get("charts"), chart_triangles=j.get("chart_triangles"),
                zipped=j["zipped_triangles"], folds=j["folds"], prepare_s=s["prepare"],
                plan_s=s["plan"], generate_s=s["generate"], measure_s=s["measure"],
                rss_bytes_per_triangle=rss / t)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--old", required=True)
    ap.add_argument("--new", required=True)
    ap.add_argument("--data", default=os.environ.get("UTS_TEST_DATA", "../shared/data"))
    ap.add_argument("--divisor", type=float, default=1000.0)
    ap.add_argument("--rounds", type=int, default=2)
    ap.add_argument("--models", nargs="+", default=MODELS)
    a = ap.parse_args()
    res = {}
    for _ in range(a.rounds):
        for m in a.models:
            for b in (a.old, a.new):
                r = run(b, os.path.join(a.data, m), a.divisor)
                print(json.dumps(r), flush=True)
                res.setdefault((m, b), []).append(r)
    print("| model | triangles old → new | ratio old → new | longest / Lmax new | charts (triangles) "
          "| M tri/s old → new | generate s old → new | peak RSS B/tri old → new |")
    print("|---|---|---|---|---|---|---|---|")
    for m in a.models:
        o, n = res[(m, a.old)], res[(m, a.new)]
        g = lambda rs: min(x["prepare_s"] + x["plan_s"] + x["generate_s"] for x in rs)
        b = lambda rs, k: min(x[k] for x in rs)
        print(f"| {m} | {o[0]['triangles']:,} → {n[0]['triangles']:,} | {o[0]['ratio']:.3f} → "
              f"{n[0]['ratio']:.3f} | {n[0]['longest_over_lmax']:.5f} | {n[0]['charts']} "
              f"({n[0]['chart_triangles']}) | {o[0]['triangles'] / g(o) / 1e6:.2f} → "
              f"{n[0]['triangles'] / g(n) / 1e6:.2f} | {b(o, 'generate_s'):.2f} → "
              f"{b(n, 'generate_s'):.2f} | {b(o, 'rss_bytes_per_triangle'):.1f} → "
              f"{b(n, 'rss_bytes_per_triangle'):.1f} |")


if __name__ == "__main__":
    main()
