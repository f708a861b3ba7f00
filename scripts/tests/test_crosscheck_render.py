"""``uts render`` checked by ``crosscheck_render.py`` against Embree.

The reference side is checked first without uts: Embree through our camera
rays on a finely tessellated sphere agrees with the analytic ray-sphere
distance. Then meshes subdivided and packed for the view (Lmax from (1) at
the nearest distance, alpha = one pixel) are rendered with ``exact`` and
``paper`` and compared.
"""

from __future__ import annotations

import json
import math
import os
from pathlib import Path

import numpy as np
import pytest

import crosscheck_render as cr
import uts_common as uc
from conftest import failed_checks, require_uts, run_script, shared_model, write_mesh

WIDTH, HEIGHT, FOV_DEG = 256, 192, 40.0
#: Regression limits for ``paper`` on meshes packed for the view (measured
#: here: no holes, spills 0.5-0.9 % of covered pixels at 256 x 192, median
#: depth error 0.2-0.3 pixel footprints).
PAPER_MAX_HOLES, PAPER_MAX_SPILLS, PAPER_MAX_DEPTH_PX = 0.001, 0.02, 0.5


def test_embree_reference_matches_analytic_sphere():
    import trimesh

    sphere = trimesh.creation.icosphere(subdivisions=6, radius=1.0)
    eye, look = np.array([0.3, -0.2, 4.0]), np.zeros(3)
    dirs = cr.camera_rays(eye, look, np.array([0.0, 1.0, 0.0]), FOV_DEG, WIDTH, HEIGHT)
    t, _ = cr.embree_depth(sphere.vertices, sphere.faces, eye, dirs)
    # Analytic: |eye + t d| = 1.
    b = dirs @ eye
    disc = b * b - (eye @ eye - 1.0)
    t_true = np.where(disc >= 0, -b - np.sqrt(np.maximum(disc, 0)), np.inf)
    inside = np.isfinite(t_true) & (disc > 0.05)  # away from the silhouette
    assert np.isfinite(t[inside]).all()
    rel = np.abs(t[inside] - t_true[inside]) / t_true[inside]
    # The polyhedron lies inside the sphere by at most the sagitta of its
    # edges (about 0.03 rad edges: 1.2e-4 of the radius).
    assert rel.max() < 5e-4, rel.max()
    outside = ~np.isfinite(t_true)
    assert not np.isfinite(t[outside]).any()
    # Image orientation: rows grow downwards, so the upper half (row 0) looks
    # along +y of the mesh.
    assert (dirs[0, :, 1] > 0).all() and (dirs[-1, :, 1] < 0).all()


def view_for(v: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
    """Eye, target and Lmax: the object fills about 80 % of the image
    height; Lmax by (1) at the nearest distance with alpha = one pixel."""
    lo, hi = v.min(axis=0), v.max(axis=0)
    centre, radius = (lo + hi) / 2, np.linalg.norm(hi - lo) / 2
    dist = radius / math.tan(math.radians(FOV_DEG) / 2) / 0.8
    eye = centre + np.array([0.35, 0.25, 1.0]) / np.linalg.norm([0.35, 0.25, 1.0]) * dist
    alpha = math.radians(FOV_DEG) / HEIGHT
    lmax = 2 * (dist - radius) * math.tan(alpha / 2)
    return eye, centre, lmax


def render_check(src: Path, tmp_path: Path, tag: str) -> dict:
    require_uts("subdivide", "--lmax")
    require_uts("pack", "--json")
    require_uts("unpack", "-o")
    require_uts("render", "--method", "--depth", "--json")
    v, _ = uc.load_mesh(src)
    eye, look, lmax = view_for(uc.as_f32(v))
    lmax = float(lmax)
    sub, packed = tmp_path / f"{tag}.ply", tmp_path / f"{tag}.uts"
    run = uc.run_uts(["subdivide", str(src), "-o", str(sub), "--lmax", repr(lmax)], want_json=False, timeout_s=900)
    assert run.returncode == 0, run.stderr
    run = uc.run_uts(["pack", str(sub), "-o", str(packed), "--lmax", repr(lmax)])
    assert run.returncode == 0, run.stderr
    vec = (lambda x: ",".join(repr(float(c)) for c in x))
    rc, rep = run_script("crosscheck_render.py", packed, f"--eye={vec(eye)}", f"--look-at={vec(look)}",
                         "--up=0,1,0", "--width", WIDTH, "--height", HEIGHT, "--fov", FOV_DEG,
                         "--paper-max-holes-share", PAPER_MAX_HOLES, "--paper-max-spills-share", PAPER_MAX_SPILLS,
                         "--paper-max-depth-px", PAPER_MAX_DEPTH_PX)
    out = os.environ.get("UTS_CROSSCHECK_OUT")
    if out:
        Path(out).mkdir(parents=True, exist_ok=True)
        (Path(out) / f"render-{tag}.json").write_text(json.dumps(rep, indent=1))
    assert rc == 0, failed_checks(rep)
    return rep


@pytest.mark.parametrize("name", ["icosphere", "torus"])
def test_procedural(procedural, tmp_path, name):
    rep = render_check(procedural[name], tmp_path, name)
    assert rep["figures"]["exact"]["covered_px"] > 1000


@pytest.mark.parametrize("name", ["spot.obj", "stanford-bunny.obj"])
def test_shared_model(tmp_path, name):
    render_check(shared_model(name), tmp_path, Path(name).stem)


def test_reference_with_a_hole_is_caught(procedural, tmp_path):
    """Embree given the decoded mesh minus the patch facing the camera (it
    sees the far inside through the hole) and then minus the far patch too
    (it sees nothing there): uts's renders of the full file must be caught
    as depth outliers, then as interior spills."""
    require_uts("pack", "--json")
    require_uts("unpack", "-o")
    require_uts("render", "--method", "--depth", "--json")
    src = procedural["icosphere"]
    packed, decoded = tmp_path / "ico.uts", tmp_path / "decoded.ply"
    assert uc.run_uts(["pack", str(src), "-o", str(packed), "--lmax", "0.7"]).returncode == 0
    assert uc.run_uts(["unpack", str(packed), "-o", str(decoded)], want_json=False).returncode == 0
    v, f = uc.load_mesh(decoded)
    c = uc.as_f32(v)[f].mean(axis=1)
    facing = c[:, 2] / np.linalg.norm(c, axis=1) > 0.8  # the triangles nearest the camera
    assert facing.any()
    holed = write_mesh(tmp_path / "holed.ply", v, f[~facing])
    cam = ("--eye=0,0,4", "--look-at=0,0,0", "--up=0,1,0", "--width", 128, "--height", 96)
    rc, rep = run_script("crosscheck_render.py", packed, "--mesh", decoded, *cam, "--methods", "exact")
    assert rc == 0, failed_checks(rep)
    rc, rep = run_script("crosscheck_render.py", packed, "--mesh", holed, *cam, "--methods", "exact",
                         "--no-uts-accuracy")
    assert rc == 1 and "exact_depth_outliers_share" in rep["failed"], rep["failed"]
    far = c[:, 2] / np.linalg.norm(c, axis=1) < -0.8
    through = write_mesh(tmp_path / "through.ply", v, f[~facing & ~far])
    rc, rep = run_script("crosscheck_render.py", packed, "--mesh", through, *cam, "--methods", "exact",
                         "--no-uts-accuracy")
    assert rc == 1 and "exact_interior_spills" in rep["failed"], rep["failed"]
