"""The cross-checks catch deliberately broken inputs (issue 6, "Done when").

- A mesh with a T-junction given as subdivision output must fail
  ``crosscheck_subdivision.py`` (and the same mesh without it must pass, so
  the test can tell a working check from one that always fails).
- A decoded packed file with one vertex moved by 1 LSB must fail
  ``crosscheck_pack.py``; the unmodified decoding must pass.

The first variant of each needs no uts (a conforming output made by trimesh,
a lattice snapped here); the second uses uts's real outputs when the build
has the subcommands.
"""

from __future__ import annotations

import numpy as np
import pytest

import uts_common as uc
from conftest import failed_checks, require_uts, run_script, write_mesh


def add_t_junction(v: np.ndarray, f: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Splits one triangle at the midpoint of an interior edge without
    splitting the neighbour across that edge: a T-junction."""
    half = {}
    for t, tri in enumerate(f):
        for k in range(3):
            half[(int(tri[k]), int(tri[(k + 1) % 3]))] = (t, k)
    for (a, b), (t, k) in half.items():
        if (b, a) in half:
            break
    else:
        raise AssertionError("no interior edge")
    c = int(f[t][(k + 2) % 3])
    m = len(v)
    v2 = np.vstack([v, (v[a] + v[b]) / 2])
    f2 = np.vstack([np.delete(f, t, axis=0), [[a, m, c], [m, b, c]]])
    return v2, f2


def conforming_output(mesh, lmax):
    """A conforming subdivision to ``lmax`` made by trimesh (no T-junctions
    since trimesh 5), standing in for uts's output."""
    import trimesh

    v, f = uc.weld(*uc.load_mesh(mesh))
    return trimesh.remesh.subdivide_to_size(v, f, max_edge=lmax)


@pytest.mark.parametrize("name", ["icosphere", "torus"])
def test_t_junction_is_caught(procedural, tmp_path, name):
    src = procedural[name]
    lmax = 0.15
    v, f = conforming_output(src, lmax)
    good = write_mesh(tmp_path / "good.ply", v, f)
    rc, rep = run_script("crosscheck_subdivision.py", src, good, "--lmax", lmax, "--no-meshlab-refine")
    assert rc == 0, failed_checks(rep)
    bad = write_mesh(tmp_path / "tjunction.ply", *add_t_junction(v, f))
    rc, rep = run_script("crosscheck_subdivision.py", src, bad, "--lmax", lmax, "--no-meshlab-refine")
    assert rc == 1, "a T-junction passed the subdivision cross-check"
    assert "watertight_kept" in rep["failed"], rep["failed"]
    assert "meshlab_boundary_edges_zero_iff_input" in rep["failed"], rep["failed"]


def test_edge_over_lmax_is_caught(procedural):
    src = procedural["icosphere"]
    longest = uc.unique_edge_lengths(*uc.weld(*uc.load_mesh(src))).max()
    rc, rep = run_script("crosscheck_subdivision.py", src, src, "--lmax", longest * 0.999, "--no-meshlab-refine")
    assert rc == 1
    assert rep["failed"] == ["longest_edge_le_lmax"], rep["failed"]


def test_t_junction_in_uts_output_is_caught(procedural, tmp_path):
    require_uts("subdivide", "--lmax", "--json")
    src = procedural["icosphere"]
    out = tmp_path / "ico_sub.ply"
    run = uc.run_uts(["subdivide", str(src), "-o", str(out), "--lmax", "0.2"])
    assert run.returncode == 0, run.stderr
    bad = write_mesh(tmp_path / "tjunction.ply", *add_t_junction(*uc.weld(*uc.load_mesh(out))))
    rc, rep = run_script("crosscheck_subdivision.py", src, bad, "--lmax", 0.2, "--no-meshlab-refine")
    assert rc == 1 and "watertight_kept" in rep["failed"], rep["failed"]


def _snap(v: np.ndarray, dl: float) -> tuple[np.ndarray, np.ndarray]:
    """Lattice origin (the box minimum) and ``v`` snapped to step ``dl``."""
    origin = v.min(axis=0)
    return origin, origin + np.round((v - origin) / dl) * dl


def test_vertex_moved_one_lsb_is_caught_without_uts(procedural, tmp_path):
    v, f = uc.load_mesh(procedural["torus"])
    dl = 1e-3
    origin, snapped = _snap(uc.as_f32(v), dl)
    packed = tmp_path / "stand-in.uts"
    packed.write_bytes(bytes(2 * len(f)))  # only its size is read here
    org = ",".join(repr(float(c)) for c in origin)
    good = write_mesh(tmp_path / "decoded.ply", snapped, f)
    args = ("--dl", dl, f"--origin={org}")
    rc, rep = run_script("crosscheck_pack.py", procedural["torus"], packed, "--unpacked", good, *args)
    assert rc == 0, failed_checks(rep)
    moved = snapped.copy()
    moved[7, 1] += dl
    bad = write_mesh(tmp_path / "moved.ply", moved, f)
    rc, rep = run_script("crosscheck_pack.py", procedural["torus"], packed, "--unpacked", bad, *args)
    assert rc == 1
    assert {"vertex_error_le_half_lsb", "vertex_equals_quantized_source",
            "triangles_match_quantized_input"} <= set(rep["failed"]), rep["failed"]


def test_vertex_moved_one_lsb_in_uts_unpack_is_caught(procedural, tmp_path):
    require_uts("pack", "--json")
    require_uts("unpack", "-o")
    src = procedural["icosphere"]
    sub = tmp_path / "ico.ply"
    if uc.uts_subcommand_ready("subdivide", ("--lmax",))[0]:
        assert uc.run_uts(["subdivide", str(src), "-o", str(sub), "--lmax", "0.1"]).returncode == 0
    else:
        sub = src
    packed = tmp_path / "ico.uts"
    run = uc.run_uts(["pack", str(sub), "-o", str(packed), "--lmax", "0.1"])
    assert run.returncode == 0, run.stderr
    info = uc.run_uts(["info", str(packed)])
    dl = uc.deep_find(info.json, "dl_m")
    assert dl, f"uts info gave no dl_m: {info.stdout[:500]} {info.stderr[:500]}"
    decoded = tmp_path / "decoded.ply"
    assert uc.run_uts(["unpack", str(packed), "-o", str(decoded)], want_json=False).returncode == 0
    rc, rep = run_script("crosscheck_pack.py", sub, packed, "--unpacked", decoded)
    assert rc == 0, failed_checks(rep)
    v, f = uc.load_mesh(decoded)
    v = v.copy()
    v[int(f[0, 0]), 0] += dl
    bad = write_mesh(tmp_path / "moved.ply", v, f)
    rc, rep = run_script("crosscheck_pack.py", sub, packed, "--unpacked", bad)
    assert rc == 1
    assert "vertex_error_le_half_lsb" in rep["failed"], rep["failed"]


@pytest.mark.parametrize("script", ["crosscheck_subdivision.py", "crosscheck_pack.py", "crosscheck_render.py"])
def test_scripts_have_help_and_reject_missing_files(script, tmp_path):
    import subprocess
    import sys

    from conftest import SCRIPTS

    helped = subprocess.run([sys.executable, str(SCRIPTS / script), "--help"], capture_output=True, text=True)
    assert helped.returncode == 0 and "--json" in helped.stdout
    missing = str(tmp_path / "missing.ply")
    args = {"crosscheck_subdivision.py": [missing, missing, "--lmax", "0.1"],
            "crosscheck_pack.py": [missing, missing, "--dl", "0.001", "--origin=0,0,0"],
            "crosscheck_render.py": [missing, "--mesh", missing, "--eye=0,0,3", "--look-at=0,0,0"]}[script]
    rc, rep = run_script(script, *args)
    assert rc == 2 and rep["ok"] is False and "error" in rep, rep
