#!/usr/bin/env python3
"""Chart of K_op (formula (22)) against the supersampling degree S, for the
article's Fig. 2 scenes (model) and for a real packed file (model and counted
operations of the renderer), written to docs/cost_kop.png.

Every number comes from `uts cost --json` (model) and
`uts cost --measure FILE --json` (counted); this script only plots.

    scripts/.venv/bin/python scripts/cost_chart.py --uts target/release/uts \
        --input FILE.uts [--measure-arg=--width --measure-arg=256 ...] \
        --out docs/cost_kop.png
"""
import argparse
import json
import subprocess
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def run_json(cmd):
    out = subprocess.run(cmd, check=True, capture_output=True, text=True).stdout
    return json.loads(out)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--uts", required=True, help="path of the uts binary")
    ap.add_argument("--input", help="packed .uts file for the measured curve")
    ap.add_argument("--measure-arg", action="append", default=[], help="extra flag for `uts cost --measure` (repeat)")
    ap.add_argument("--max-levels", type=int, default=4)
    ap.add_argument("--out", default="docs/cost_kop.png")
    a = ap.parse_args()

    model = run_json([a.uts, "cost", "--json", "--max-levels", str(a.max_levels)])
    fig, axes = plt.subplots(1, 2 if a.input else 1, figsize=(11 if a.input else 6, 4.2), squeeze=False)
    ax = axes[0][0]
    for sc in model["scenes"]:
        s = [p["levels"] for p in sc["points"]]
        k = [p["k_op"]["all"] for p in sc["points"]]
        ax.plot(s, k, marker="o", label=f'{sc["scene"]["name"]} (T = {sc["scene"]["triangles"]:.3g})')
        print(sc["scene"]["name"], " ".join(f"S={x}:{y:.4f}" for x, y in zip(s, k)))
    ax.axhline(1.0, color="grey", lw=0.8, ls="--")
    ax.set_yscale("log")
    ax.set_xlabel("supersampling degree S (4^S samples per pixel)")
    ax.set_ylabel("K_op = N_proposed / N_SaarCOR  (22)")
    ax.set_title("Fig. 2 scenes, model (21a)/(21b)")
    ax.set_xticks(range(a.max_levels + 1))
    ax.legend(fontsize=8)
    ax.grid(True, which="both", alpha=0.3)

    if a.input:
        meas = run_json([a.uts, "cost", "--measure", a.input, "--json", *a.measure_arg])
        ms = meas["measurements"]
        s = [m["levels"] for m in ms]
        counted = [m["k_op_counted"]["all"] for m in ms]
        modelled = [m["k_op_model"]["all"] for m in ms]
        ax2 = axes[0][1]
        ax2.plot(s, modelled, marker="s", label="model (21a) for the same T, R, S")
        ax2.plot(s, counted, marker="o", label="counted by the renderer")
        ax2.axhline(1.0, color="grey", lw=0.8, ls="--")
        ax2.set_yscale("log")
        cam = meas["camera"]
        ax2.set_title(f'{meas["file"].split("/")[-1]}: T = {meas["stream"]["triangles"]}, '
                      f'{cam["width_px"]}x{cam["height_px"]} px')
        ax2.set_xlabel("supersampling degree S")
        ax2.set_ylabel("K_op against (21b), %g tested triangle(s) per ray" % meas["options"]["saarcor_tri_per_ray"])
        ax2.set_xticks(s)
        ax2.legend(fontsize=8)
        ax2.grid(True, which="both", alpha=0.3)
        for x, c, m in zip(s, counted, modelled):
            print(f"measured S={x}: counted K_op {c:.4f}, model K_op {m:.4f}")
    fig.tight_layout()
    fig.savefig(a.out, dpi=110)
    print("wrote", a.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
