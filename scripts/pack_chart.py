#!/usr/bin/env python3
"""Chart of bits per triangle against the measured maximum decoded error:
the packed UTS format (paper, compact, compact2, both compact profiles +
zstd) for M from 8 to 64 at one Lmax, beside Draco at 11 to 16 quantization
bits and meshoptimizer (16-bit), all measured in the same run on the same
subdivided mesh.

Usage:
  scripts/pack_chart.py MESH.ply --lmax METRES [--uts PATH] [--out docs/pack_bits_vs_error.png]

MESH.ply: a binary PLY from `uts subdivide` (e.g. the bunny at Lmax = 0.0005 m).
Each uts point is `uts pack` with its defaults (compact2 + zstd: format
version 3's split transport in 65535-triangle blocks).
Writes the PNG and a JSON of every point beside it (same name, .json).
"""

import argparse
import json
import os
import subprocess
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from pack_baselines import draco, meshopt, read_ply  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
M_VALUES = [8, 12, 15, 16, 25, 32, 48, 64]
DRACO_BITS = (11, 12, 13, 14, 15, 16)


def uts_point(uts, mesh, lmax, m, profile, zstd, tmp):
    cmd = [uts, "pack", mesh, "-o", tmp, "--lmax", str(lmax), "--m", str(m), "--profile", profile, "--json"]
    if zstd:
        cmd += ["--zstd", str(zstd)]
    r = json.loads(subprocess.run(cmd, check=True, capture_output=True, text=True).stdout)
    return {"m": m, "bits_per_triangle": r["bits_per_triangle"], "max_error_m": r["max_error_m"],
            "escapes": r["escapes"], "bytes": r["bytes"]}


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("mesh")
    ap.add_argument("--lmax", type=float, required=True)
    ap.add_argument("--uts", default=os.path.join(os.environ.get("CARGO_TARGET_DIR", os.path.join(ROOT, "target")),
                                                  "release", "uts"))
    ap.add_argument("--out", default=os.path.join(ROOT, "docs", "pack_bits_vs_error.png"))
    a = ap.parse_args()
    tmp = a.out + ".tmp.uts"
    series = {}
    for name, profile, z in [("uts paper", "paper", None), ("uts compact", "compact", None),
                             ("uts compact + zstd 19", "compact", 19), ("uts compact2", "compact2", None),
                             ("uts compact2 + zstd 19", "compact2", 19)]:
        series[name] = [uts_point(a.uts, a.mesh, a.lmax, m, profile, z, tmp) for m in M_VALUES]
        print(name, [(p["m"], round(p["bits_per_triangle"], 2)) for p in series[name]], flush=True)
    os.remove(tmp)
    pts, faces = read_ply(a.mesh)
    series["draco"] = [dict(draco(pts, faces, b, reps=1), bits=b) for b in DRACO_BITS]
    series["meshoptimizer"] = [meshopt(pts, faces, 16, reps=1)]
    print("draco", [(p["bits"], round(p["bits_per_triangle"], 2)) for p in series["draco"]])

    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(8, 5), dpi=120)
    styles = {"uts paper": "o-", "uts compact": "s-", "uts compact + zstd 19": "^-", "uts compact2": "v-",
              "uts compact2 + zstd 19": "P-", "draco": "D--", "meshoptimizer": "*"}
    for name, ps in series.items():
        xs = [p["max_error_m"] for p in ps]
        ys = [p["bits_per_triangle"] for p in ps]
        ax.plot(xs, ys, styles[name], label=name, markersize=7 if name != "meshoptimizer" else 12)
        for p in ps:
            tag = f"M={p['m']}" if "m" in p else (f"{p['bits']} bit" if "bits" in p else "16 bit")
            if name in ("uts paper", "uts compact2", "draco", "meshoptimizer"):
                ax.annotate(tag, (p["max_error_m"], p["bits_per_triangle"]), textcoords="offset points",
                            xytext=(4, 4), fontsize=7)
    ax.axhline(16, color="grey", lw=0.8, ls=":")
    ax.text(ax.get_xlim()[0] if False else min(p["max_error_m"] for ps in series.values() for p in ps), 16.3,
            "article's 16-bit record", fontsize=7, color="grey")
    ax.set_xscale("log")
    ax.set_xlabel("measured max decoded error per axis (m)")
    ax.set_ylabel("bits per triangle (whole file)")
    ax.set_title(f"{os.path.basename(a.mesh)}: {len(faces)} triangles, Lmax {a.lmax} m")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    os.makedirs(os.path.dirname(a.out), exist_ok=True)
    fig.savefig(a.out)
    with open(os.path.splitext(a.out)[0] + ".json", "w") as f:
        json.dump({"mesh": os.path.basename(a.mesh), "triangles": int(len(faces)), "lmax_m": a.lmax,
                   "series": series}, f, indent=1)
    print("wrote", a.out)


if __name__ == "__main__":
    main()
