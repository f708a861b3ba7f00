#!/usr/bin/env python3
"""Cross-checks ``uts render`` against Embree on the same mesh and camera.

``crosscheck_render.py PACKED --eye X,Y,Z --look-at X,Y,Z [--up X,Y,Z]
[--width W --height H --fov DEG] [--methods exact,paper] [--json]``

Decodes PACKED with ``uts unpack`` (or takes ``--mesh``), traces one ray per
pixel centre through it with Embree (embreex, float32, its own BVH), renders
PACKED with ``uts render --method M --depth D.png`` for every method asked,
and compares per pixel:

- coverage: holes (pixels Embree covers and the method leaves empty) and
  spills (the reverse), as a share of the pixels Embree covers; interior
  holes and spills are those whose 3 x 3 neighbourhood in Embree's mask has
  no background (holes) or no coverage (spills), i.e. away from the
  silhouette, where no sampling convention excuses them;
- depth: the distance from the eye to the hit, relative to Embree's
  (|t - t_ref| / t_ref), and in pixel footprints at that distance
  (|t - t_ref| / (t_ref * pixel angle)); median, 99th percentile and maximum
  over the pixels both cover; depth outliers are pixels off by more than
  1e-3 of the distance (or 8 depth-image steps): the method shows another
  surface there than Embree. The depth image's own quantization (stated by
  uts in its JSON) is reported beside it and added to the tolerance.

Camera conventions (``crates/uts-render/src/camera.rs``): eye, look-at and
up in mesh coordinates; ``forward = normalize(look_at - eye)``,
``right = normalize(forward x up)``, ``down = forward x right``; ray
(i, j) through ``(i + 1/2 - W/2, j + 1/2 - H/2)`` on the image plane at focal
length ``(H/2) / tan(fov/2)`` pixels, ``--fov`` the vertical field of view in
degrees.

The coverage of the shaded frame (background colour (0, 64, 128), red 0 on
no surface pixel) must equal that of the depth image. With
``--against-reference`` (on unless ``--no-uts-accuracy``) uts reports its own
holes, spills and depth error against its own ray caster; they must agree
with ours against Embree (see ``compare_uts_accuracy``).

Default limits (flags change them): ``exact`` (and ``reference``) must have no
interior holes or spills; ``exact`` also holes + spills <= 2 % of covered pixels (silhouette pixels whose
centre lies within float rounding of an edge) and median relative depth
error <= 1e-5 plus the depth image's quantization; ``paper`` is reported,
and checked only where its ``--paper-*`` limits are given.

Exit code 0 when every check passes, 1 when one fails, 2 on unusable input.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import uts_common as uc  # noqa: E402

SCRIPT = "crosscheck_render"


parse_vec = uc.parse_vec
camera_rays = uc.camera_rays


def embree_depth(v: np.ndarray, f: np.ndarray, eye, dirs: np.ndarray) -> tuple[np.ndarray, dict]:
    """Distance to the first hit per ray (inf where none), and timings."""
    from embreex import rtcore_scene as rtcs
    from embreex.mesh_construction import TriangleMesh

    t0 = time.perf_counter()
    scene = rtcs.EmbreeScene()
    TriangleMesh(scene, np.ascontiguousarray(v[f], dtype=np.float32))
    h, w, _ = dirs.shape
    origins = np.broadcast_to(eye.astype(np.float32), (h * w, 3)).copy()
    d = np.ascontiguousarray(dirs.reshape(-1, 3), dtype=np.float32)
    t1 = time.perf_counter()
    res = scene.run(origins, d, output=1)
    t2 = time.perf_counter()
    t = np.where(res["primID"] >= 0, res["tfar"].astype(np.float64), np.inf)
    return t.reshape(h, w), {"build_s": t1 - t0, "trace_s": t2 - t1, "rays": h * w}


def read_depth(path: Path, uts_json: dict | None) -> tuple[np.ndarray, float]:
    """Distance image (metres, inf = background) written by ``uts render
    --depth``, and its quantization step relative to the distance.

    See ``decode_depth_png`` for the 16-bit PNG encoding uts uses.
    """
    if path.suffix == ".npy":
        t = np.load(path).astype(np.float64)
        return np.where(np.isfinite(t) & (t > 0), t, np.inf), 1e-7
    img = uc.read_png(path)
    return decode_depth_png(img, uts_json)


def decode_depth_png(img: np.ndarray, uts_json: dict | None) -> tuple[np.ndarray, float]:
    """Decodes a 16-bit depth PNG with the range uts states in its JSON.

    Encoding: value 0 = background; 1..65535 map linearly from
    ``depth_near_m`` to ``depth_far_m`` (keys of ``uts render --json``).
    """
    if img.dtype != np.uint16:
        raise uc.InputError(f"depth PNG has {img.dtype} samples, expected 16-bit")
    g = img[..., 0].astype(np.float64)
    near = uc.deep_find(uts_json, "depth_near_m")
    far = uc.deep_find(uts_json, "depth_far_m")
    if near is None or far is None:
        raise uc.InputError("uts render --json does not state the depth range (depth_near_m, depth_far_m)")
    t = near + (g - 1) / 65534.0 * (far - near)
    step_rel = (far - near) / 65534.0 / max(near, 1e-300)
    return np.where(g > 0, t, np.inf), float(step_rel)


#: Relative depth error beyond which a pixel counts as a depth outlier (it
#: shows another surface than Embree's), at least 8 depth-image steps.
OUTLIER_REL = 1e-3


def compare(t: np.ndarray, ref: np.ndarray, pixel_angle_rad: float, step_rel: float = 0.0) -> dict:
    """Coverage and depth figures of one method against the reference."""
    from scipy.ndimage import binary_dilation, binary_erosion

    cov, rcov = np.isfinite(t), np.isfinite(ref)
    n_ref = int(rcov.sum())
    holes, spills = rcov & ~cov, cov & ~rcov
    st = np.ones((3, 3), bool)
    interior = binary_erosion(rcov, structure=st, border_value=0)
    outside = ~binary_dilation(rcov, structure=st)
    both = cov & rcov
    rel = np.abs(t[both] - ref[both]) / ref[both]
    px = rel / pixel_angle_rad
    q = (lambda a, p: float(np.percentile(a, p)) if len(a) else 0.0)
    outlier_rel = max(OUTLIER_REL, 8 * step_rel)
    outliers = int((rel > outlier_rel).sum())
    return {
        "covered_reference_px": n_ref, "covered_px": int(cov.sum()),
        "holes_px": int(holes.sum()), "spills_px": int(spills.sum()),
        "holes_share": holes.sum() / max(n_ref, 1), "spills_share": spills.sum() / max(n_ref, 1),
        "interior_holes_px": int((holes & interior).sum()), "interior_spills_px": int((spills & outside).sum()),
        "depth_rel_median": q(rel, 50), "depth_rel_p99": q(rel, 99), "depth_rel_max": float(rel.max()) if len(rel) else 0.0,
        "depth_px_median": q(px, 50), "depth_px_p99": q(px, 99),
        "depth_outlier_rel": outlier_rel, "depth_outliers_px": outliers,
        "depth_outliers_share": outliers / max(n_ref, 1),
    }


def compare_uts_accuracy(rep: uc.Report, method: str, acc: dict, fig: dict) -> None:
    """Checks the accuracy uts reports against its own reference
    (``--against-reference``) with ours against Embree.

    uts's reference and Embree may disagree on pixels whose centre lies
    within float rounding of a silhouette edge, so counts agree to
    ``max(2, 0.05 % of covered pixels)``, the median relative depth error to
    10 % of itself plus 1e-5.
    """
    slack = max(2, int(0.0005 * fig["covered_reference_px"]))
    for ours, theirs in (("covered_reference_px", "reference_covered"), ("holes_px", "holes"),
                         ("spills_px", "spills"), ("interior_holes_px", "interior_holes")):
        if theirs in acc:
            rep.check(f"{method}_uts_reported_{theirs}_agrees", abs(acc[theirs] - fig[ours]) <= slack,
                      acc[theirs], fig[ours], f"+-{slack} px (silhouette rounding)")
    if "depth_rel_median" in acc:
        lim = 0.1 * fig["depth_rel_median"] + 1e-5
        rep.check(f"{method}_uts_reported_depth_rel_median_agrees",
                  abs(acc["depth_rel_median"] - fig["depth_rel_median"]) <= lim, acc["depth_rel_median"],
                  fig["depth_rel_median"], f"+-{lim:.3g}")
    fig["uts_reported_accuracy"] = acc


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter,
                                 epilog="Example:\n  crosscheck_render.py spot.uts --eye 0,0,3 --look-at 0,0,0 "
                                        "--width 320 --height 240 --fov 40")
    ap.add_argument("packed", help="the .uts file to render")
    ap.add_argument("--mesh", help="decoded mesh for Embree (default: `uts unpack PACKED`)")
    ap.add_argument("--eye", type=parse_vec, required=True, help="centre of projection X,Y,Z (mesh coordinates)")
    ap.add_argument("--look-at", type=parse_vec, required=True, help="target point X,Y,Z")
    ap.add_argument("--up", type=parse_vec, default=parse_vec("0,1,0"), help="up vector (default 0,1,0)")
    ap.add_argument("--width", type=int, default=320, help="image width, pixels (default 320)")
    ap.add_argument("--height", type=int, default=240, help="image height, pixels (default 240)")
    ap.add_argument("--fov", type=float, default=40.0, help="vertical field of view, degrees (default 40)")
    ap.add_argument("--culling", choices=("back", "none"), default="back",
                    help="uts render face culling (default back; Embree keeps the nearest hit of either side, "
                         "the same for closed meshes seen from outside; use none for open meshes)")
    ap.add_argument("--methods", default="exact,paper", help="uts render methods to compare (default exact,paper)")
    ap.add_argument("--exact-max-edge-share", type=float, default=0.02,
                    help="exact: most holes + spills as a share of covered pixels (default 0.02)")
    ap.add_argument("--exact-max-depth-rel", type=float, default=1e-5,
                    help="exact: most median relative depth error beyond the image quantization (default 1e-5)")
    ap.add_argument("--exact-max-outlier-share", type=float, default=0.002,
                    help="exact: most share of covered pixels whose depth is off by more than 1e-3 "
                         "(another surface; default 0.002: rays grazing an occluding edge)")
    ap.add_argument("--paper-max-holes-share", type=float, help="paper: most holes share (default: report only)")
    ap.add_argument("--paper-max-spills-share", type=float, help="paper: most spills share (default: report only)")
    ap.add_argument("--paper-max-depth-px", type=float,
                    help="paper: most median depth error in pixel footprints (default: report only)")
    ap.add_argument("--no-uts-accuracy", action="store_true",
                    help="do not ask uts for its own accuracy figures (--against-reference) to compare")
    ap.add_argument("--keep", help="folder to keep the renders and decoded mesh in")
    ap.add_argument("--json", action="store_true", help="print one JSON object")
    a = ap.parse_args(argv)
    methods = [m.strip() for m in a.methods.split(",") if m.strip()]

    # A TemporaryDirectory is removed when it is collected or at exit.
    tmp = None if a.keep else tempfile.TemporaryDirectory(prefix="crosscheck_render_")
    work = Path(a.keep) if a.keep else Path(tmp.name)
    work.mkdir(parents=True, exist_ok=True)
    rep = uc.Report(SCRIPT)
    vec = (lambda x: ",".join(repr(float(c)) for c in x))
    cam = [f"--eye={vec(a.eye)}", f"--look-at={vec(a.look_at)}", f"--up={vec(a.up)}", "--width", str(a.width),
           "--height", str(a.height), "--fov", repr(float(a.fov)), "--culling", a.culling]
    try:
        if a.mesh:
            mesh_path = Path(a.mesh)
        else:
            mesh_path = work / "decoded.ply"
            un = uc.run_uts(["unpack", a.packed, "-o", str(mesh_path)], want_json=False)
            if un.returncode != 0:
                raise uc.InputError(f"uts unpack exit {un.returncode}: {un.stderr.strip()[:300]}")
        v, f = uc.load_mesh(mesh_path)
    except uc.InputError as exc:
        return uc.fail_input(SCRIPT, str(exc), a.json)

    dirs = camera_rays(a.eye, a.look_at, a.up, a.fov, a.width, a.height)
    ref, timing = embree_depth(uc.as_f32(v), f, a.eye, dirs)
    pixel_angle = np.radians(a.fov) / a.height
    rep.figures.update({"camera": {"eye": a.eye.tolist(), "look_at": a.look_at.tolist(), "up": a.up.tolist(),
                                   "width_px": a.width, "height_px": a.height, "fov_y_deg": a.fov},
                        "triangles": len(f), "embree": {**timing, "covered_px": int(np.isfinite(ref).sum())},
                        "pixel_angle_rad": pixel_angle})
    rep.check("reference_covers_something", np.isfinite(ref).any(), int(np.isfinite(ref).sum()), "> 0",
              "the camera must see the mesh")
    for m in methods:
        png, depth = work / f"{m}.png", work / f"{m}-depth.png"
        extra = [] if a.no_uts_accuracy else ["--against-reference"]
        run = uc.run_uts(["render", a.packed, "-o", str(png), "--method", m, "--depth", str(depth), *cam, *extra])
        rep.equal(f"{m}_uts_render_exit_code", run.returncode, 0)
        if run.returncode != 0:
            rep.figures[f"{m}_stderr"] = run.stderr.strip()[:500]
            continue
        try:
            t, step_rel = read_depth(depth, run.json)
        except uc.InputError as exc:
            rep.check(f"{m}_depth_image_readable", False, str(exc))
            continue
        if t.shape != ref.shape:
            rep.check(f"{m}_depth_image_size", False, list(t.shape), list(ref.shape))
            continue
        fig = compare(t, ref, pixel_angle, step_rel)
        fig["depth_image_step_rel"] = step_rel
        rep.figures[m] = fig
        try:
            rgb = uc.read_png(png)
            colour_cov = rgb[..., 0] != 0  # background (0, 64, 128): no shaded pixel has red 0
            rep.equal(f"{m}_colour_and_depth_coverage_agree", int((colour_cov != np.isfinite(t)).sum()), 0)
        except uc.InputError as exc:
            rep.check(f"{m}_frame_png_readable", False, str(exc))
        acc = uc.deep_find(run.json, "accuracy")
        if isinstance(acc, dict):
            compare_uts_accuracy(rep, m, acc, fig)
        if m in ("exact", "reference"):
            rep.equal(f"{m}_interior_holes", fig["interior_holes_px"], 0)
            rep.equal(f"{m}_interior_spills", fig["interior_spills_px"], 0)
        if m == "exact":
            share = fig["holes_share"] + fig["spills_share"]
            rep.check("exact_edge_disagreement_share", share <= a.exact_max_edge_share, share,
                      a.exact_max_edge_share, "holes + spills over covered pixels")
            rep.check("exact_depth_outliers_share", fig["depth_outliers_share"] <= a.exact_max_outlier_share,
                      fig["depth_outliers_share"], a.exact_max_outlier_share,
                      f"pixels off by more than {fig['depth_outlier_rel']:.3g} of the distance, over covered pixels")
            lim = a.exact_max_depth_rel + step_rel
            rep.check("exact_depth_rel_median", fig["depth_rel_median"] <= lim, fig["depth_rel_median"], lim,
                      f"{a.exact_max_depth_rel:g} + depth image step {step_rel:.3g}")
        elif m == "paper":
            for key, lim in (("holes_share", a.paper_max_holes_share), ("spills_share", a.paper_max_spills_share),
                             ("depth_px_median", a.paper_max_depth_px)):
                if lim is not None:
                    rep.check(f"paper_{key}", fig[key] <= lim, fig[key], lim)
    code = rep.emit(a.json)
    if tmp is not None:
        tmp.cleanup()
    return code


if __name__ == "__main__":
    sys.exit(main())
