#!/usr/bin/env python3
"""Chart of decode rate against size: every codec of one or more
`bench_pack_compare.py --json` runs (and `bench_corto.py --json` runs, which
write the same schema), one panel per mesh, M triangles per second (log
scale) against bits per triangle, with issue 4's goal drawn in: at most the
size of Draco at the error of uts (the Draco row whose maximum error is
nearest to that of `uts compact2+zstd19`) and at least 10x the decode rate
of Draco 14-bit in the same run. A codec inside the shaded corner meets
both at once.

Usage:
  scripts/pack_speed_chart.py RUN.json [RUN.json ...] [--out docs/pack_speed_vs_size.png] [--label LABEL]

RUN.json: `bench_pack_compare.py MESH ... --cpu-time --json RUN.json` (rates
per on-CPU second) or `bench_corto.py ... --json RUN.json`; rows are matched
by mesh name, and a codec seen in two files keeps the row of the first (so
give the bench_pack_compare run first: the goal comes from its Draco rows).
Of the other codecs only those matching --others are drawn. With --label, only uts rows whose codec
starts with that label (a `--codec-bench PATH=LABEL` prefix) are drawn,
besides the baselines. The `next_into` rows are left out (the iterator's
rate is the one quoted). Writes the PNG and a JSON of the plotted points
beside it (same name, .json).
"""

import argparse
import json
import os
import re

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

# The uts cases drawn, by the codec name codec_bench gives them (after the
# optional label), with their marker.
UTS_CASES = [
    ("uts paper M=25", "uts paper", "s"),
    ("uts compact M=25", "uts compact", "D"),
    ("uts compact+zstd19 M=25", "uts compact + zstd 19", "d"),
    ("uts compact2 M=25", "uts compact2", "^"),
    ("uts compact2+zstd19 M=25", "uts compact2 + zstd 19", "*"),
]
SMALL = "uts compact2+zstd19 M=25"


def load(paths):
    """Rows per mesh: {mesh: {"triangles": n, "clock": c, "rows": {codec: row}}}."""
    meshes = {}
    for p in paths:
        with open(p) as f:
            d = json.load(f)
        for run in d["runs"]:
            m = meshes.setdefault(run["mesh"], {"triangles": run.get("triangles"), "clock": d.get("clock"),
                                                "rows": {}, "lmax_m": run.get("lmax_m")})
            for r in run["rows"]:
                m["rows"].setdefault(r["codec"], r)
    return meshes


def strip_label(codec, label):
    if label:
        if not codec.startswith(label + " "):
            return None
        return codec[len(label) + 1:]
    return re.sub(r"^\S+ (?=uts )", "", codec)


def points(mesh, label, others_re):
    rows = mesh["rows"]
    uts = {}
    for codec, r in rows.items():
        if not codec.startswith(("uts ",)) and " uts " not in codec:
            continue
        name = strip_label(codec, label)
        if name is None or name.endswith("next_into"):
            continue
        uts.setdefault(name, r)
    draco = sorted((r for c, r in rows.items() if c.startswith("draco ")),
                   key=lambda r: int(re.search(r"(\d+)-bit", r["codec"]).group(1)))
    others = [r for c, r in rows.items()
              if not c.startswith(("draco ", "uts ")) and " uts " not in c and re.search(others_re, c)]
    return uts, draco, others


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("runs", nargs="+")
    ap.add_argument("--out", default=os.path.join(ROOT, "docs", "pack_speed_vs_size.png"))
    ap.add_argument("--label", help="draw only the uts rows of this --codec-bench label")
    ap.add_argument("--others", default=r"^meshoptimizer|^corto q=dl round, heap malloc$",
                    help="regex of the other codecs' rows to draw (default: meshoptimizer, and Corto at the error "
                         "of uts, its best allocation)")
    a = ap.parse_args()
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    meshes = load(a.runs)
    fig, axes = plt.subplots(1, len(meshes), figsize=(6.2 * len(meshes), 5.2), squeeze=False)
    summary = {"runs": a.runs, "panels": []}
    for ax, (name, mesh) in zip(axes[0], meshes.items()):
        uts, draco, others = points(mesh, a.label, a.others)
        d14 = next((r for r in draco if r["codec"] == "draco 14-bit"), None)
        if d14 is None:
            raise SystemExit(f"{name}: no draco 14-bit row to take the goal from")
        small = uts.get(SMALL)
        goal_rate = 10 * d14["decode_tri_per_s"]
        panel = {"mesh": name, "triangles": mesh["triangles"], "clock": mesh["clock"],
                 "goal_decode_tri_per_s": goal_rate, "points": []}
        xs = [r["bits_per_triangle"] for r in draco]
        ys = [r["decode_tri_per_s"] / 1e6 for r in draco]
        ax.plot(xs, ys, "o-", color="tab:gray", label="Draco 11-16 bit")
        for r in draco:
            ax.annotate(re.search(r"\d+", r["codec"]).group(0), (r["bits_per_triangle"], r["decode_tri_per_s"] / 1e6),
                        textcoords="offset points", xytext=(0, -11), fontsize=7, ha="center", color="tab:gray")
            panel["points"].append({k: r[k] for k in ("codec", "bits_per_triangle", "decode_tri_per_s", "max_error_m")})
        for r in others:
            ax.plot([r["bits_per_triangle"]], [r["decode_tri_per_s"] / 1e6], "P", ms=8, label=r["codec"])
            panel["points"].append({k: r[k] for k in ("codec", "bits_per_triangle", "decode_tri_per_s", "max_error_m")})
        for key, label, marker in UTS_CASES:
            r = uts.get(key)
            if r is None:
                continue
            ax.plot([r["bits_per_triangle"]], [r["decode_tri_per_s"] / 1e6], marker, ms=9, label=label)
            p = {k: r[k] for k in ("bits_per_triangle", "decode_tri_per_s", "max_error_m")}
            p["codec"] = label
            p["x_draco14"] = r["decode_tri_per_s"] / d14["decode_tri_per_s"]
            panel["points"].append(p)
        ax.set_xscale("log")
        ax.set_yscale("log")
        all_x = [p["bits_per_triangle"] for p in panel["points"]]
        all_y = [p["decode_tri_per_s"] / 1e6 for p in panel["points"]] + [goal_rate / 1e6]
        (x0, x1), (y0, y1) = (min(all_x) / 1.3, max(all_x) * 1.3), (min(all_y) / 1.6, max(all_y) * 1.6)
        ax.set_xlim(x0, x1)
        ax.set_ylim(y0, y1)
        ax.axhline(goal_rate / 1e6, color="tab:green", ls=":", lw=1.2)
        ax.text(x1 / 1.02, goal_rate / 1e6 * 1.04, "10x Draco 14-bit", fontsize=8, color="tab:green", ha="right")
        if small is not None:
            # Draco at the error of uts: the row whose maximum error is nearest.
            dm = min(draco, key=lambda r: abs(r["max_error_m"] - small["max_error_m"]))
            gx = dm["bits_per_triangle"]
            panel["goal_bits_per_triangle"] = gx
            panel["goal_bits_from"] = dm["codec"]
            ax.axvline(gx, color="tab:green", ls="--", lw=1.2)
            ax.text(gx * 1.02, y1 / 1.05, f"size of {dm['codec']}\n(at the error of uts)", fontsize=8,
                    color="tab:green", va="top")
            ax.fill_between([x0, gx], goal_rate / 1e6, y1, color="tab:green", alpha=0.15, lw=0)
        ax.set_xlabel("bits per triangle (whole file)")
        ax.set_ylabel(f"decode, M triangles per second ({mesh['clock'] or 'wall time'})")
        tri = f"{mesh['triangles']:,} triangles" if mesh["triangles"] else ""
        ax.set_title(f"{name}: {tri}", fontsize=10)
        ax.grid(True, which="both", alpha=0.25)
        ax.legend(fontsize=7, loc="lower right")
        for q in panel["points"]:
            q["meets_goal"] = bool(q["decode_tri_per_s"] >= goal_rate
                                   and q["bits_per_triangle"] <= panel.get("goal_bits_per_triangle", 0.0))
        summary["panels"].append(panel)
    fig.suptitle("Decode rate against size, one core, same run (shaded: smaller than Draco and >= 10x its rate)",
                 fontsize=10)
    fig.tight_layout()
    fig.savefig(a.out, dpi=110)
    with open(os.path.splitext(a.out)[0] + ".json", "w") as f:
        json.dump(summary, f, indent=1)
    for p in summary["panels"]:
        print(f"{p['mesh']}: goal >= {p['goal_decode_tri_per_s'] / 1e6:.1f} M/s, "
              f"<= {p.get('goal_bits_per_triangle', float('nan')):.2f} bits/tri ({p.get('goal_bits_from', '?')})")
        for q in p["points"]:
            print(f"  {q['codec']:<28} {q['bits_per_triangle']:>7.2f} bits/tri {q['decode_tri_per_s'] / 1e6:>8.1f} M/s"
                  f"{'  meets both' if q['meets_goal'] else ''}")


if __name__ == "__main__":
    main()
