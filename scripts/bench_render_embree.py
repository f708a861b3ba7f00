#!/usr/bin/env python3
"""Frame time of ``uts render`` (paper, exact, reference) beside Embree on
the same mesh and camera, in the same run.

``bench_render_embree.py PACKED [--eye X,Y,Z --look-at X,Y,Z] [--width W
--height H --fov DEG] [--supersample 1,4,16] [--threads 1,2] [--repeat N]
[--json]``

- Embree (embreex, float32, one ray stream from one Python call) traces the
  primary rays of the same camera (``crates/uts-render/src/camera.rs``
  conventions) through the decoded mesh (``uts unpack PACKED``). Its BVH is
  built at the first intersection call, so it is timed separately: one ray
  commits the scene (build), then every ray is traced (trace). "prebuilt" is
  the trace alone (a static scene); "with build" adds the build (a mesh that
  changes every frame).
- uts: ``uts render PACKED --method M --supersample S --json`` with
  ``RAYON_NUM_THREADS`` set to each thread count; the frame time is the
  renderer's own draw stage (``seconds.draw``: stages 1-4, or for
  ``reference`` the BVH build plus trace), so file reading and PNG writing
  are not counted on either side.
- Every figure is the median of ``--repeat`` runs; triangles per second are
  input triangles over the frame time; ratios are against Embree's
  prebuilt and with-build times at the same supersampling.
- CPU time, less sensitive to a loaded machine than wall time: for uts the
  whole process's user + system time (``cpu_s``: reading, decoding,
  drawing, shading, PNG) and, where the binary reports it, the draw
  stage's CPU seconds (``stats.draw_cpu_s``; triangles per draw
  CPU-second is the per-core rate) and the decode + draw threads' CPU
  seconds (``stats.cpu_s``: ``frame_cpu_s``, ``triangles_per_frame_cpu_s``);
  for Embree the Python process's CPU
  time around the trace (``trace_cpu_s``) and the build.
- ``--baseline-bin OLD_UTS``: every uts run is repeated with that binary,
  alternating run by run, so before/after figures come from the same run
  (rows ``who`` = ``METHOD@baseline``).

Exit code 0 on success, 2 on unusable input.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import uts_common as uc  # noqa: E402


parse_vec = uc.parse_vec


def rays(eye, look_at, up, fov_deg: float, w: int, h: int) -> np.ndarray:
    """Unit directions through the sample centres (camera.rs), flattened, float32."""
    return uc.camera_rays(eye, look_at, up, fov_deg, w, h).reshape(-1, 3).astype(np.float32)


def embree(tris: np.ndarray, eye: np.ndarray, dirs: np.ndarray) -> dict:
    from embreex import rtcore_scene as rtcs
    from embreex.mesh_construction import TriangleMesh

    c0 = time.process_time()
    t0 = time.perf_counter()
    scene = rtcs.EmbreeScene()
    TriangleMesh(scene, tris)
    one = np.ascontiguousarray(dirs[:1])
    scene.run(eye[None].astype(np.float32), one, output=1)  # commits: builds the BVH
    t1 = time.perf_counter()
    origins = np.broadcast_to(eye.astype(np.float32), dirs.shape).copy()
    c1 = time.process_time()
    t1b = time.perf_counter()
    res = scene.run(origins, dirs, output=1)
    t2 = time.perf_counter()
    c2 = time.process_time()
    return {"build_s": t1 - t0, "trace_s": t2 - t1b, "build_cpu_s": c1 - c0, "trace_cpu_s": c2 - c1,
            "covered": int((res["primID"] >= 0).sum())}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("packed")
    ap.add_argument("--eye", type=parse_vec)
    ap.add_argument("--look-at", type=parse_vec)
    ap.add_argument("--up", type=parse_vec, default=parse_vec("0,1,0"))
    ap.add_argument("--width", type=int, default=1024)
    ap.add_argument("--height", type=int, default=768)
    ap.add_argument("--fov", type=float, default=40.0)
    ap.add_argument("--supersample", default="1,4,16")
    ap.add_argument("--threads", default=f"1,{os.cpu_count() or 2}")
    ap.add_argument("--methods", default="paper,exact,reference")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--baseline-bin", help="another uts binary to run alternately (before/after)")
    a = ap.parse_args()
    if (a.eye is None) != (a.look_at is None):
        print("bench_render_embree: give --eye and --look-at together", file=sys.stderr)
        return 2
    sss = [int(s) for s in a.supersample.split(",")]
    threads = [int(t) for t in a.threads.split(",")]
    with tempfile.TemporaryDirectory() as tmp:
        decoded = Path(tmp) / "decoded.ply"
        run = uc.run_uts(["unpack", a.packed, "-o", str(decoded)], want_json=False)
        if run.returncode != 0:
            print(f"bench_render_embree: uts unpack failed: {run.stderr}", file=sys.stderr)
            return 2
        v, f = uc.load_mesh(decoded)
        tris = np.ascontiguousarray(uc.as_f32(v)[f], dtype=np.float32)
        n_tris = len(f)
        # uts's camera (default or given) as it reports it.
        cam_args = ["--width", str(a.width), "--height", str(a.height), "--fov", repr(a.fov)]
        if a.eye is not None:
            cam_args += ["--eye", ",".join(repr(float(x)) for x in a.eye), "--look-at", ",".join(repr(float(x)) for x in a.look_at),
                         "--up", ",".join(repr(float(x)) for x in a.up)]
        png = str(Path(tmp) / "f.png")
        probe = uc.run_uts(["render", a.packed, "-o", png, "--json", *cam_args])
        if probe.returncode != 0 or probe.json is None:
            print(f"bench_render_embree: uts render failed: {probe.stderr}", file=sys.stderr)
            return 2
        cam = probe.json["camera"]
        eye, look, up = (np.asarray(cam[k], dtype=np.float64) for k in ("eye_m", "look_at_m", "up"))
        rows = []
        for ss in sss:
            k = {1: 1, 4: 2, 16: 4}[ss]
            dirs = rays(eye, look, up, a.fov, a.width * k, a.height * k)
            e = [embree(tris, eye, dirs) for _ in range(a.repeat)]
            e_build = statistics.median(x["build_s"] for x in e)
            e_trace = statistics.median(x["trace_s"] for x in e)
            rows.append({"who": "embree", "threads": 1, "supersample": ss, "frame_s": e_trace,
                         "build_s": e_build, "frame_with_build_s": e_build + e_trace,
                         "trace_cpu_s": statistics.median(x["trace_cpu_s"] for x in e),
                         "build_cpu_s": statistics.median(x["build_cpu_s"] for x in e),
                         "rays_per_s": len(dirs) / e_trace, "covered_samples": e[0]["covered"],
                         "runs": e})
            bins = [("", str(uc.uts_bin()))]
            if a.baseline_bin:
                bins.append(("@baseline", a.baseline_bin))
            for m in a.methods.split(","):
                for t in threads:
                    env = {**os.environ, "RAYON_NUM_THREADS": str(t)}
                    runs = {tag: [] for tag, _ in bins}
                    for _ in range(a.repeat):
                        for tag, b in bins:
                            cmd = [b, "render", a.packed, "-o", png, "--method", m,
                                   "--supersample", str(ss), "--json", *cam_args]
                            r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
                            out = subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=600)
                            r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
                            if out.returncode != 0:
                                print(f"bench_render_embree: {' '.join(cmd)}: {out.stderr}", file=sys.stderr)
                                return 2
                            j = json.loads(out.stdout)
                            sec, st = j["seconds"], j.get("stats", {})
                            runs[tag].append({
                                "draw_s": sec["draw"],
                                "frame_s": sec.get("frame", sec["draw"] + sec.get("decode", 0.0)),
                                "decode_s": sec.get("decode", 0.0),
                                "cpu_s": (r1.ru_utime - r0.ru_utime) + (r1.ru_stime - r0.ru_stime),
                                "draw_cpu_s": st.get("draw_cpu_s") or None,
                                "frame_cpu_s": st.get("cpu_s") or None,
                                "children": j.get("children", 0),
                                "samples_covered": j.get("samples_covered", 0)})
                    for tag, _ in bins:
                        rs = runs[tag]
                        ft = statistics.median(x["draw_s"] for x in rs)
                        full = statistics.median(x["frame_s"] for x in rs)
                        cpu = statistics.median(x["cpu_s"] for x in rs)
                        dc = [x["draw_cpu_s"] for x in rs if x["draw_cpu_s"]]
                        dcpu = statistics.median(dc) if dc else None
                        fc = [x["frame_cpu_s"] for x in rs if x["frame_cpu_s"]]
                        fcpu = statistics.median(fc) if fc else None
                        rows.append({"who": m + tag, "threads": t, "supersample": ss, "frame_s": ft,
                                     "decode_and_draw_s": full, "cpu_s": cpu, "draw_cpu_s": dcpu,
                                     "triangles_per_s": n_tris / ft,
                                     "triangles_per_s_decode_and_draw": n_tris / full,
                                     "triangles_per_cpu_s": n_tris / cpu,
                                     "triangles_per_draw_cpu_s": n_tris / dcpu if dcpu else None,
                                     "frame_cpu_s": fcpu,
                                     "triangles_per_frame_cpu_s": n_tris / fcpu if fcpu else None,
                                     "vs_embree_prebuilt": e_trace / ft,
                                     "vs_embree_with_build": (e_build + e_trace) / ft,
                                     "runs": rs})
    report = {"packed": a.packed, "triangles": n_tris, "width": a.width, "height": a.height,
              "camera": cam, "cpu_count": os.cpu_count(), "repeat": a.repeat, "rows": rows}
    if a.json:
        print(json.dumps(report))
    else:
        print(f"{a.packed}: {n_tris} triangles, {a.width}x{a.height}, median of {a.repeat}")
        print(f"{'who':<16} {'thr':>3} {'ss':>3} {'frame ms':>10} {'M tri/s':>9} {'x Embree':>9} "
              f"{'x Embree+build':>15} {'dec+draw ms':>12} {'CPU ms':>8} {'draw CPU ms':>12} {'M tri/draw-CPU-s':>17}")
        for r in rows:
            if r["who"] == "embree":
                print(f"{'embree':<16} {1:>3} {r['supersample']:>3} {1e3 * r['frame_s']:>10.1f} "
                      f"{'':>9} {'1.00':>9} {'build ' + format(1e3 * r['build_s'], '.0f') + ' ms':>15} "
                      f"{'':>12} {1e3 * r['trace_cpu_s']:>8.1f}")
            else:
                dc = r["draw_cpu_s"]
                print(f"{r['who']:<16} {r['threads']:>3} {r['supersample']:>3} {1e3 * r['frame_s']:>10.1f} "
                      f"{r['triangles_per_s'] / 1e6:>9.1f} {r['vs_embree_prebuilt']:>9.2f} {r['vs_embree_with_build']:>15.2f} "
                      f"{1e3 * r['decode_and_draw_s']:>12.1f} {1e3 * r['cpu_s']:>8.1f} "
                      f"{format(1e3 * dc, '.1f') if dc else '-':>12} "
                      f"{format(r['triangles_per_draw_cpu_s'] / 1e6, '.1f') if dc else '-':>17}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
