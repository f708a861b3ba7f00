#!/usr/bin/env python3
"""Markdown tables of a ``bench_render_embree.py --json --baseline-bin``
report: this tree against the baseline binary and Embree, run by run from
the same run.

``render_speed_table.py REPORT.json [--stat median|best]``

Per supersampling and thread count (method ``paper``): the draw stage
(``seconds.draw``), decode + draw (``seconds.frame``) and the decode + draw
threads' CPU seconds (``stats.cpu_s``), each for this tree and for the
baseline (in parentheses) with the baseline / this-tree ratio; input
triangles per second of decode + draw wall time and per decode + draw
CPU-second; Embree's trace (BVH prebuilt, one thread) wall and CPU time and
its build; this tree's decode + draw over Embree's trace (wall, and CPU
against Embree's trace CPU); and Embree's build + trace over this tree's
decode + draw wall time. ``--stat``: the median of the runs (default, as
``bench_render_embree.py`` prints) or the best (least) run.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys


def pick(runs: list[dict], key: str, stat: str) -> float | None:
    xs = [r[key] for r in runs if r.get(key)]
    if not xs:
        return None
    return min(xs) if stat == "best" else statistics.median(xs)


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("report")
    ap.add_argument("--stat", choices=["median", "best"], default="median")
    a = ap.parse_args()
    rep = json.load(open(a.report))
    n = rep["triangles"]
    rows = rep["rows"]
    emb = {r["supersample"]: r for r in rows if r["who"] == "embree"}
    print(f"{rep['packed']}: {n:,} triangles, {rep['width']} x {rep['height']}, "
          f"{a.stat} of {rep['repeat']} runs; (b) = baseline binary, same run\n")
    print("| ss | threads | draw ms (b) | x | decode+draw ms (b) | x | decode+draw CPU ms (b) | x "
          "| M tri/s, decode+draw wall | M tri / decode+draw CPU-s | Embree trace ms (CPU) | Embree build ms "
          "| decode+draw / Embree trace, wall | CPU / Embree trace CPU | x Embree + build |")
    print("|" + "---|" * 15)
    for r in rows:
        if r["who"] != "paper":
            continue
        ss, t = r["supersample"], r["threads"]
        b = next((x for x in rows if x["who"] == "paper@baseline" and x["supersample"] == ss
                  and x["threads"] == t), None)
        e = emb[ss]
        ew = min(x["trace_s"] for x in e["runs"]) if a.stat == "best" else e["frame_s"]
        ec = min(x["trace_cpu_s"] for x in e["runs"]) if a.stat == "best" else e["trace_cpu_s"]
        eb = min(x["build_s"] for x in e["runs"]) if a.stat == "best" else e["build_s"]
        cur = {k: pick(r["runs"], k, a.stat) for k in ("draw_s", "frame_s", "frame_cpu_s")}
        old = {k: pick(b["runs"], k, a.stat) if b else None for k in cur}

        def cell(k: str) -> str:
            c, o = cur[k], old[k]
            if c is None:
                return "- | -"
            if o is None:
                return f"{1e3 * c:.1f} | -"
            return f"{1e3 * c:.1f} ({1e3 * o:.1f}) | {o / c:.2f}"

        fr, fc = cur["frame_s"], cur["frame_cpu_s"]
        print(f"| {ss} | {t} | {cell('draw_s')} | {cell('frame_s')} | {cell('frame_cpu_s')} "
              f"| {n / fr / 1e6:.1f} | {n / fc / 1e6 if fc else float('nan'):.1f} "
              f"| {1e3 * ew:.1f} ({1e3 * ec:.1f}) | {1e3 * eb:.0f} | {fr / ew:.2f} "
              f"| {fc / ec if fc else float('nan'):.2f} | {(eb + ew) / fr:.1f} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
