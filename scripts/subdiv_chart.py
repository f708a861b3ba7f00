#!/usr/bin/env python3
"""Accuracy chart of the subdivision schemes (issue 3): error vs triangles
and vs time, one point per scheme and tool.

For each model the original is the truth; a coarse version (quadric
decimation to --ratio of the triangles, scripts/decimate.py, its vertices
kept on the original surface: --placement vertices, default; the quadric
optimum off the surface: optimal; that optimum projected onto the
original: projected) is subdivided
to Lmax = diag / --divisor with every uts scheme and with MeshLab's loop,
butterfly and midpoint refinement (repeated until the longest edge is at
most Lmax). uts's coarse input carries the original surface's normals
(--normals transferred, default, smoothed over --normal-radius times
the coarse edge length; MeshLab's schemes use no normals) or
none (--normals coarse: uts computes them from the coarse facets). The
two-sided Hausdorff distance to the original (pymeshlab, distance cap
lifted) is reported in units of Lmax, with the mean distance over both
sample sets beside it.

    scripts/.venv/bin/python scripts/subdiv_chart.py [--uts PATH] [--data DIR]
        [--models spot.obj fandisk.obj] [--divisor 300] [--normals transferred|coarse]
        [--placement vertices|optimal|projected ...] [--normal-radius 0.5] [--crease-angle 20]
        [--png docs/subdiv_chart.png] [--json docs/subdiv_chart.json]

With several --placement values every model is run once per placement
(one row of the chart each). The JSON also holds each row's one-sided
maxima (output -> original, original -> output) and the point where each
lies. --tools limits the rows ("uts arc" "meshlab loop"); --table JSON
prints the Markdown table of a saved run, --replot JSON redraws its PNG.
"""
import argparse
import json
import os
import subprocess
import tempfile
import time

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import pymeshlab as ml  # noqa: E402

from bench_subdiv_meshlab import longest_edge, meshlab_refine  # noqa: E402
from decimate import PLACEMENTS, decimate  # noqa: E402

SCHEMES = ["linear", "pn", "pn-aen", "phong", "arc", "loop"]
DEFAULT = "arc"  # uts's default scheme (crates/uts-subdiv/src/scheme.rs)


def hausdorff(a_path, b_path, diag):
    """Two-sided Hausdorff distance and mean distance between two meshes,
    and per direction the maximum and the point where it lies."""
    ms = ml.MeshSet()
    ms.load_new_mesh(a_path)
    ms.load_new_mesh(b_path)
    cap = ml.PureValue(diag)
    n = 200000
    sides = []
    for src, dst in [(0, 1), (1, 0)]:
        d = ms.get_hausdorff_distance(sampledmesh=src, targetmesh=dst, samplevert=True, sampleface=True,
                                      samplenum=n, maxdist=cap, savesample=True)
        smp = ms.mesh(ms.mesh_number() - 1)  # the sample points, quality = distance
        q = smp.vertex_scalar_array()
        at = smp.vertex_matrix()[int(q.argmax())].tolist() if len(q) else None
        sides.append((d, at))
    (d1, at1), (d2, at2) = sides
    n1, n2 = d1["n_samples"] or 1, d2["n_samples"] or 1
    return (max(d1["max"], d2["max"]), (d1["mean"] * n1 + d2["mean"] * n2) / (n1 + n2),
            {"out_to_truth": d1["max"], "out_to_truth_at": at1, "truth_to_out": d2["max"], "truth_to_out_at": at2})


def one_sided(lmax, sides):
    """The per-direction maxima of ``hausdorff`` in Lmax, with where they lie."""
    return {"out_to_truth_over_lmax": sides["out_to_truth"] / lmax, "out_to_truth_at": sides["out_to_truth_at"],
            "truth_to_out_over_lmax": sides["truth_to_out"] / lmax, "truth_to_out_at": sides["truth_to_out_at"]}


def run_model(a, tmp, name, truth, diag, lmax, pl, rows, coarse_info):
    """Decimate ``name`` with placement ``pl``, subdivide with every scheme
    and tool, append one row each."""
    coarse = os.path.join(tmp, f"{name}.{pl}.coarse.ply")  # welded, no normals: MeshLab's input
    uts_in = os.path.join(tmp, f"{name}.{pl}.coarse-{a.normals}.ply")  # uts's input
    ntri, st = decimate(truth, uts_in, a.ratio, a.normals, crease_angle_deg=a.crease_angle,
                        plain_dst=coarse, placement=pl, normal_radius=a.normal_radius)
    coarse_info[f"{name} {pl}"] = {"triangles": ntri, **st}
    print(name, json.dumps(coarse_info[f"{name} {pl}"]), flush=True)
    for s in SCHEMES:
        if a.tools and "uts " + s not in a.tools:
            continue
        out = os.path.join(tmp, f"{name}.{pl}.{s}.ply")
        t = time.perf_counter()
        p = subprocess.run(
            [a.uts, "subdivide", uts_in, "-o", out, "--lmax", repr(lmax), "--scheme", s,
             "--crease-angle", repr(a.crease_angle), "--json"],
            capture_output=True, text=True, check=True)
        wall = time.perf_counter() - t
        j = json.loads(p.stdout)
        h, hm, sides = hausdorff(out, truth, diag)
        rows.append({"model": name, "placement": pl, "tool": "uts " + s, "triangles": j["output_triangles"],
                     "seconds": wall, "hausdorff_over_lmax": h / lmax, "mean_over_lmax": hm / lmax,
                     **one_sided(lmax, sides)})
        print(json.dumps(rows[-1]), flush=True)
    for tool, filt, kw in [("meshlab midpoint", "meshing_surface_subdivision_midpoint", {}),
                           ("meshlab loop", "meshing_surface_subdivision_loop", {}),
                           ("meshlab butterfly", "meshing_surface_subdivision_butterfly", {})]:
        if a.tools and tool not in a.tools:
            continue
        mls, dt, it = meshlab_refine(coarse, lmax, filt, **kw)
        out = os.path.join(tmp, f"{name}.{pl}.{tool.replace(' ', '_')}.ply")
        mls.save_current_mesh(out, save_vertex_normal=False)
        h, hm, sides = hausdorff(out, truth, diag)
        rows.append({"model": name, "placement": pl, "tool": tool, "triangles": mls.current_mesh().face_number(),
                     "seconds": dt, "hausdorff_over_lmax": h / lmax, "mean_over_lmax": hm / lmax,
                     "longest_over_lmax": longest_edge(mls.current_mesh()) / lmax, **one_sided(lmax, sides)})
        print(json.dumps(rows[-1]), flush=True)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--uts", default="target/release/uts")
    ap.add_argument("--data", default=os.environ.get("UTS_TEST_DATA", "../shared/data"))
    ap.add_argument("--models", nargs="+", default=["spot.obj", "fandisk.obj", "stanford-bunny.obj"])
    ap.add_argument("--ratio", type=float, default=0.05)
    ap.add_argument("--divisor", type=float, default=300.0)
    ap.add_argument("--normals", choices=["transferred", "coarse"], default="transferred",
                    help="normals of uts's coarse input: transferred from the original (default) or "
                         "none, computed by uts from the coarse facets (the old chart); see decimate.py")
    ap.add_argument("--placement", nargs="+", choices=PLACEMENTS, default=["vertices"],
                    help="where the decimation puts its vertices (decimate.py); several: one chart row each")
    ap.add_argument("--normal-radius", type=float, default=0.5,
                    help="transferred normals: mean over the original within this many coarse edge "
                         "lengths (0: the original's point normal); default 0.5")
    ap.add_argument("--crease-angle", type=float, default=20.0,
                    help="degrees: the original's smoothing groups for the normal transfer, and uts "
                         "--crease-angle (default 20)")
    ap.add_argument("--png", default="docs/subdiv_chart.png")
    ap.add_argument("--json", default="docs/subdiv_chart.json")
    ap.add_argument("--tools", nargs="+", metavar="TOOL",
                    help='only these rows, named as in the chart ("uts arc", "meshlab loop"); default all')
    ap.add_argument("--replot", metavar="JSON", help="only draw --png from a JSON this script wrote")
    ap.add_argument("--table", metavar="JSON", help="only print the Markdown table of a JSON this script wrote")
    a = ap.parse_args()
    if a.table:
        with open(a.table) as f:
            print(table(json.load(f)["rows"]))
        return
    if a.replot:
        with open(a.replot) as f:
            d = json.load(f)
        plot(d["rows"], a.png, f"coarse {d['ratio']:.0%} (quadric), {d['normals']} normals "
                               f"(radius {d.get('normal_radius', 0):g} coarse edges, crease "
                               f"{d['crease_angle_deg']:g}°), Lmax = diag/{d['divisor']:g}; "
                               f"default scheme: {DEFAULT}")
        return
    rows = []
    coarse_info = {}
    with tempfile.TemporaryDirectory() as tmp:
        for name in a.models:
            truth = os.path.join(a.data, name)
            ms = ml.MeshSet()
            ms.load_new_mesh(truth)
            diag = ms.current_mesh().bounding_box().diagonal()
            lmax = diag / a.divisor
            for pl in a.placement:
                run_model(a, tmp, name, truth, diag, lmax, pl, rows, coarse_info)
    with open(a.json, "w") as f:
        json.dump({"divisor": a.divisor, "ratio": a.ratio, "normals": a.normals, "placement": a.placement,
                   "normal_radius": a.normal_radius,
                   "crease_angle_deg": a.crease_angle, "coarse": coarse_info, "rows": rows}, f, indent=1)
    plot(rows, a.png, f"coarse {a.ratio:.0%} (quadric), {a.normals} normals "
                      f"(radius {a.normal_radius:g} coarse edges, crease {a.crease_angle:g}°), "
                      f"Lmax = diag/{a.divisor:g}; default scheme: {DEFAULT}")


def table(rows):
    """Markdown table: one row per tool, per (model, placement) the output
    triangles, H/Lmax and mean/Lmax (H/Lmax only beyond three of them);
    the best H of each column in bold."""
    cols = list(dict.fromkeys((r["model"], r["placement"]) for r in rows))
    tools = list(dict.fromkeys(r["tool"] for r in rows))
    by = {(r["model"], r["placement"], r["tool"]): r for r in rows}
    best = {c: min(by[c + (t,)]["hausdorff_over_lmax"] for t in tools if c + (t,) in by) for c in cols}
    full = len(cols) <= 3
    head = "| tool | " + " | ".join(f"{m} ({pl}): triangles | H/Lmax | mean/Lmax" if full else f"{m} ({pl}): H/Lmax"
                                    for m, pl in cols) + " |"
    out = [head, "|---" * (1 + (3 if full else 1) * len(cols)) + "|"]
    for t in tools:
        cells = [t + (" (default)" if t == "uts " + DEFAULT else "")]
        for c in cols:
            r = by.get(c + (t,))
            if r is None:
                cells += ["", "", ""] if full else [""]
                continue
            h = f"{r['hausdorff_over_lmax']:.2f}"
            h = f"**{h}**" if r["hausdorff_over_lmax"] == best[c] else h
            cells += [f"{r['triangles']:,}", h, f"{r['mean_over_lmax']:.3f}"] if full else [h]
        out.append("| " + " | ".join(cells) + " |")
    return "\n".join(out)


def plot(rows, png, subtitle):
    """Error vs triangles and vs time, one row of panels per (model,
    placement); one colour and marker per tool, named in the legend."""
    panels = sorted({(r["model"], r["placement"]) for r in rows})
    tools = list(dict.fromkeys(r["tool"] for r in rows))
    style = {}
    for i, t in enumerate(tools):
        default = t == "uts " + DEFAULT
        style[t] = {"color": f"C{i % 10}", "s": 160 if default else 40, "zorder": 4 if default else 3,
                    "marker": "*" if default else ("o" if t.startswith("uts") else "s"),
                    "label": t + (" (default)" if default else "")}
    fig, axes = plt.subplots(len(panels), 2, figsize=(11, 3.4 * len(panels) + 0.9), squeeze=False)
    for mi, (m, pl) in enumerate(panels):
        for ci, key in enumerate(["triangles", "seconds"]):
            ax = axes[mi][ci]
            for r in rows:
                if r["model"] == m and r["placement"] == pl:
                    ax.scatter(r[key], r["hausdorff_over_lmax"], **style[r["tool"]])
            ax.set_xscale("log")
            ax.set_yscale("log")
            ax.grid(True, which="both", alpha=0.3)
            ax.set_xlabel("output triangles" if key == "triangles" else "seconds (wall, 2 shared cores)")
            ax.set_ylabel("two-sided Hausdorff / Lmax")
            ax.set_title(f"{m}, {pl} placement", fontsize=9)
    handles, labels = axes[0][0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="upper center", ncol=5, fontsize=8, bbox_to_anchor=(0.5, 1.0 - 0.1 / len(panels)))
    fig.suptitle(subtitle, fontsize=9, y=0.998)
    fig.tight_layout(rect=(0, 0, 1, 1.0 - 0.75 / (3.4 * len(panels) + 0.9)))
    fig.savefig(png, dpi=110)
    print("wrote", png)

if __name__ == "__main__":
    main()
