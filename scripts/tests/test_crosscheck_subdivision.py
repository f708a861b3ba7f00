"""``uts subdivide`` output checked by ``crosscheck_subdivision.py`` on
procedural meshes and on every shared model (one coarse Lmax each).

A non-manifold input may be refused by uts (issue 3 leaves the choice to it)
only when our own measure finds non-manifold edges in it; any other refusal
fails. Set ``UTS_CROSSCHECK_OUT=DIR`` to keep each report as JSON.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import pytest

import uts_common as uc
from conftest import SHARED_MODELS, failed_checks, lmax_for, require_uts, run_script, shared_model


def keep_report(tag: str, report: dict) -> None:
    out = os.environ.get("UTS_CROSSCHECK_OUT")
    if out:
        Path(out).mkdir(parents=True, exist_ok=True)
        (Path(out) / f"subdivision-{tag}.json").write_text(json.dumps(report, indent=1))


def subdivide_and_check(src: Path, lmax: float, tmp_path: Path, tag: str, refine: bool = True) -> dict:
    require_uts("subdivide", "--lmax", "--json")
    out = tmp_path / f"{tag}.ply"
    run = uc.run_uts(["subdivide", str(src), "-o", str(out), "--lmax", repr(lmax)], timeout_s=900)
    if run.returncode == 2:
        v, f = uc.weld(uc.as_f32(uc.load_mesh(src)[0]), uc.load_mesh(src)[1])
        topo = uc.topology(len(v), f)
        assert topo.non_manifold_edges > 0, f"uts refused a manifold input: {run.stderr}"
        pytest.skip(f"uts refuses the non-manifold input ({topo.non_manifold_edges} non-manifold "
                    f"edges by our count): {run.stderr.strip()[:200]}")
    assert run.returncode == 0, f"uts subdivide exit {run.returncode}: {run.stderr}"
    assert run.json is not None, f"uts subdivide --json printed no object: {run.stdout[:300]}"
    uts_json = tmp_path / f"{tag}.json"
    uts_json.write_text(json.dumps(run.json))
    args = [src, out, "--lmax", repr(lmax), "--uts-json", uts_json]
    if not refine:
        args.append("--no-meshlab-refine")
    rc, rep = run_script("crosscheck_subdivision.py", *args)
    keep_report(tag, rep)
    assert rc == 0, failed_checks(rep)
    return rep


@pytest.mark.parametrize("name,lmax", [("icosphere", 0.1), ("torus", 0.08), ("box", 0.05), ("hemisphere", 0.1)])
def test_procedural(procedural, tmp_path, name, lmax):
    rep = subdivide_and_check(procedural[name], lmax, tmp_path, name)
    assert rep["figures"]["output"]["triangles"] > rep["figures"]["input"]["triangles"]


@pytest.mark.parametrize("name", sorted(SHARED_MODELS))
def test_shared_model(tmp_path, name):
    src = shared_model(name)
    subdivide_and_check(src, lmax_for(src, SHARED_MODELS[name]), tmp_path, Path(name).stem)
