#!/usr/bin/env python3
"""Chart of image error against frame time for ``uts render``: the ``paper``
and ``exact`` methods at supersampling 1, 4 and 16, the ``reference`` ray
caster and Embree (BVH prebuilt and BVH build counted), all on the same
packed mesh and camera, measured in the same run.

Usage:
  scripts/render_chart.py PACKED.uts [--eye=X,Y,Z --look-at=X,Y,Z --up=X,Y,Z]
      [--width W --height H --fov DEG] [--repeat N] [--threads T]
      [--out docs/render_error_vs_time.png]

What is measured (nothing is assumed):
- Accuracy: one ``uts render PACKED --method M --supersample S
  --against-reference --json`` per point; the renderer compares its frame
  with the reference ray caster at the same camera and sample grid
  (``crates/uts-render/src/compare.rs``). Plotted: holes + spills as a share
  of the samples the reference covers (left panel) and the median depth
  error relative to the distance (right panel). The JSON keeps every
  accuracy field (interior holes, normal error, share within bound (11)...).
- Frame time: the renderer's own draw stage ``seconds.draw`` (stages 1-4;
  for ``reference`` BVH build plus trace), median of ``--repeat`` runs
  (the first run is the ``--against-reference`` one; its extra reference
  pass is not inside ``seconds.draw``). File reading and PNG writing are
  not counted, on either side.
- Embree: ``scripts/bench_render_embree.py`` on the same file and camera
  (embreex, float32, one core, one ray stream from one Python call), which
  reports the trace alone (prebuilt, a static scene) and the BVH build
  separately (a mesh that changes every frame). Embree and the reference
  are ray casters, the ground truth of this chart: they have no error
  against it by construction and are drawn on the chart's floor, marked
  "ray caster". Embree's covered-sample count is kept in the JSON beside
  the reference's, as a check that both trace the same rays.
- Every time is also given as a ratio against the reference and against
  Embree (prebuilt and with build) at the same supersampling, from this run.

Writes the PNG and a JSON of every point (same name, ``.json``). Exit code
0 on success, 2 on unusable input.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
SUPERSAMPLES = (1, 4, 16)
METHODS = ("paper", "exact")


def uts_bin() -> str:
    """``$UTS_BIN``, else ``$CARGO_TARGET_DIR/release/uts``, else ``target/release/uts``."""
    if os.environ.get("UTS_BIN"):
        return os.environ["UTS_BIN"]
    target = os.environ.get("CARGO_TARGET_DIR", str(ROOT / "target"))
    return str(Path(target) / "release" / "uts")


def render(uts: str, packed: str, png: str, cam: list[str], method: str, ss: int,
           against: bool, threads: int | None) -> dict:
    cmd = [uts, "render", packed, "-o", png, "--method", method, "--supersample", str(ss),
           "--json", *cam] + (["--against-reference"] if against else [])
    env = dict(os.environ)
    if threads:
        env["RAYON_NUM_THREADS"] = str(threads)
    out = subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=900)
    if out.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} failed ({out.returncode}): {out.stderr.strip()}")
    return json.loads(out.stdout.strip().splitlines()[-1])


def embree_rows(packed: str, cam: list[str], repeat: int) -> dict[int, dict]:
    """Embree figures at every supersampling, from bench_render_embree.py."""
    # The bench also times one uts method; `paper` on both cores once is the
    # cheapest, and its row is kept as a cross-check of our own timing.
    cmd = [sys.executable, str(ROOT / "scripts" / "bench_render_embree.py"), packed, *cam,
           "--supersample", ",".join(str(s) for s in SUPERSAMPLES), "--methods", "paper",
           "--threads", str(os.cpu_count() or 2), "--repeat", str(repeat), "--json"]
    env = {**os.environ, "UTS_BIN": uts_bin()}
    out = subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=1800)
    if out.returncode != 0:
        raise RuntimeError(f"bench_render_embree.py failed ({out.returncode}): {out.stderr.strip()}")
    rep = json.loads(out.stdout.strip().splitlines()[-1])
    rows = {}
    for r in rep["rows"]:
        if r["who"] == "embree":
            rows[r["supersample"]] = dict(r)
        elif r["who"] == "paper":
            rows.setdefault(r["supersample"], {})["bench_paper_frame_s"] = r["frame_s"]
    return rows


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 epilog=__doc__.split("\n\n", 1)[1],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("packed")
    ap.add_argument("--eye")
    ap.add_argument("--look-at")
    ap.add_argument("--up", default="0,1,0")
    ap.add_argument("--width", type=int, default=640)
    ap.add_argument("--height", type=int, default=480)
    ap.add_argument("--fov", type=float, default=40.0)
    ap.add_argument("--repeat", type=int, default=3, help="timing runs per point (median) [3]")
    ap.add_argument("--threads", type=int, default=None,
                    help="RAYON_NUM_THREADS for uts [default: all cores]")
    ap.add_argument("--out", default=str(ROOT / "docs" / "render_error_vs_time.png"))
    a = ap.parse_args()
    if (a.eye is None) != (a.look_at is None):
        print("render_chart: give --eye and --look-at together", file=sys.stderr)
        return 2
    if not Path(a.packed).is_file():
        print(f"render_chart: {a.packed} is not a file", file=sys.stderr)
        return 2
    if a.repeat < 1:
        print("render_chart: --repeat must be at least 1", file=sys.stderr)
        return 2
    uts = uts_bin()
    cam = ["--width", str(a.width), "--height", str(a.height), "--fov", repr(a.fov)]
    if a.eye is not None:
        # "=" form: argparse (bench_render_embree.py) would read "-0.1,..." as a flag.
        cam += [f"--eye={a.eye}", f"--look-at={a.look_at}", f"--up={a.up}"]

    t_start = time.time()
    points = []
    try:
        with tempfile.TemporaryDirectory() as tmp:
            png = str(Path(tmp) / "f.png")
            for ss in SUPERSAMPLES:
                for m in (*METHODS, "reference"):
                    first = render(uts, a.packed, png, cam, m, ss, against=(m != "reference"),
                                   threads=a.threads)
                    times = [first["seconds"]["draw"]]
                    for _ in range(a.repeat - 1):
                        times.append(render(uts, a.packed, png, cam, m, ss, False, a.threads)["seconds"]["draw"])
                    p = {"who": m, "supersample": ss, "frame_s": statistics.median(times),
                         "frame_s_runs": times, "triangles_streamed": first["triangles_streamed"],
                         "triangles_drawn": first["triangles_drawn"], "children": first["children"],
                         "capped": first["capped"], "blocks": first["blocks"],
                         "blocks_culled": first["blocks_culled"],
                         "samples_covered": first["samples_covered"],
                         "seconds": first["seconds"], "accuracy": first["accuracy"]}
                    if m == "reference":
                        p["bvh_build_s"] = first["seconds"]["bvh_build"]
                        p["trace_s"] = first["seconds"]["trace"]
                    points.append(p)
                    print(f"{m:<9} ss{ss:<2} frame {1e3 * p['frame_s']:9.1f} ms"
                          + ("" if p["accuracy"] is None else
                             f"  holes {100 * p['accuracy']['hole_share']:.4f}%"
                             f"  spills {100 * p['accuracy']['spill_share']:.4f}%"
                             f"  depth med {p['accuracy']['depth_rel_median']:.2e}"), flush=True)
                    camera = first["camera"]
            emb = embree_rows(a.packed, cam, a.repeat)
    except (RuntimeError, json.JSONDecodeError, subprocess.TimeoutExpired) as e:
        print(f"render_chart: {e}", file=sys.stderr)
        return 2

    ref_ss = {p["supersample"]: p for p in points if p["who"] == "reference"}
    for ss, e in emb.items():
        r = ref_ss[ss]
        points.append({"who": "embree", "supersample": ss, "frame_s": e["frame_s"],
                       "build_s": e["build_s"], "frame_with_build_s": e["frame_with_build_s"],
                       "rays_per_s": e["rays_per_s"], "covered_samples": e["covered_samples"],
                       "reference_covered_samples": r["samples_covered"],
                       "bench_paper_frame_s": e.get("bench_paper_frame_s")})
        print(f"embree    ss{ss:<2} frame {1e3 * e['frame_s']:9.1f} ms, build {1e3 * e['build_s']:.0f} ms, "
              f"covered {e['covered_samples']} (reference {r['samples_covered']})", flush=True)
    for p in points:
        ss = p["supersample"]
        e = emb[ss]
        p["vs_reference"] = ref_ss[ss]["frame_s"] / p["frame_s"]
        p["vs_embree_prebuilt"] = e["frame_s"] / p["frame_s"]
        p["vs_embree_with_build"] = e["frame_with_build_s"] / p["frame_s"]

    report = {
        "packed": a.packed, "width_px": a.width, "height_px": a.height, "camera": camera,
        "uts_threads": a.threads or os.cpu_count(), "embree_threads": 1, "repeat": a.repeat,
        "cpu_count": os.cpu_count(), "machine": platform.platform(),
        "load_average_at_start": os.getloadavg() if hasattr(os, "getloadavg") else None,
        "wall_s": time.time() - t_start,
        "note": "vs_* = baseline time / this time, same supersampling, same run; "
                "frame_s = seconds.draw (uts) or trace (embree)",
        "points": points,
    }
    out_json = str(Path(a.out).with_suffix(".json"))
    Path(out_json).write_text(json.dumps(report, indent=1) + "\n")
    plot(report, a.out)
    print(f"wrote {a.out} and {out_json}")
    return 0


def plot(report: dict, out: str) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    pts = report["points"]

    def error(acc: dict, key: str) -> float:
        return acc["hole_share"] + acc["spill_share"] if key == "holes_spills" else acc["depth_rel_median"]

    fig, axes = plt.subplots(1, 2, figsize=(12, 5), dpi=110)
    styles = {"paper": ("tab:red", "o"), "exact": ("tab:blue", "s"), "reference": ("black", "D"),
              "embree": ("tab:green", "^"), "embree + build": ("tab:olive", "v")}
    sizes = {1: 40, 4: 80, 16: 140}
    for ax, key, title in ((axes[0], "holes_spills", "holes + spills (share of covered samples)"),
                           (axes[1], "depth", "median depth error / distance")):
        # Ray casters (and any zero error) sit on a floor a decade below the
        # smallest positive error of the panel (log axis).
        pos = [error(p["accuracy"], key) for p in pts if p.get("accuracy") and error(p["accuracy"], key) > 0]
        floor_y = (min(pos) if pos else 1e-6) / 10
        for who in ("paper", "exact", "reference", "embree", "embree + build"):
            colour, marker = styles[who]
            xs, ys, ss_list = [], [], []
            for p in pts:
                if who == "embree + build":
                    if p["who"] != "embree":
                        continue
                    t = p["frame_with_build_s"]
                elif p["who"] != who:
                    continue
                else:
                    t = p["frame_s"]
                acc = p.get("accuracy")
                if acc:
                    y = max(error(acc, key), floor_y)
                else:
                    y = floor_y
                xs.append(t)
                ys.append(y)
                ss_list.append(p["supersample"])
            ax.scatter(xs, ys, c=colour, marker=marker, s=[sizes[s] for s in ss_list], label=who,
                       edgecolors="k", linewidths=0.5, zorder=3)
            if who in ("paper", "exact"):
                ax.plot(xs, ys, c=colour, lw=0.8, zorder=2)
            for x, y, s in zip(xs, ys, ss_list):
                ax.annotate(f"ss{s}", (x, y), textcoords="offset points", xytext=(5, 4), fontsize=7)
        ax.axhline(floor_y, color="grey", lw=0.6, ls=":")
        ax.text(0.01, floor_y, " ray caster (ground truth, 0)", transform=ax.get_yaxis_transform(),
                fontsize=7, va="bottom", color="grey")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("frame time, s (uts: seconds.draw on %d threads; Embree: 1 thread)" % report["uts_threads"])
        ax.set_title(title)
        ax.grid(True, which="both", lw=0.3)
    axes[0].legend(fontsize=8, loc="upper right")
    tri = next(p["triangles_streamed"] for p in pts if p["who"] == "paper")
    fig.suptitle(f"{Path(report['packed']).name}: {tri:,} triangles, {report['width_px']}x{report['height_px']}, "
                 f"supersampling 1/4/16 (marker size); median of {report['repeat']}, same run", fontsize=10)
    fig.tight_layout()
    fig.savefig(out)


if __name__ == "__main__":
    sys.exit(main())
