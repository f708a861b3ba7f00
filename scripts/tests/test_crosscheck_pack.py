"""``uts pack`` / ``uts unpack`` checked by ``crosscheck_pack.py``: every
profile on procedural meshes (subdivided first when the build has
``uts subdivide``) and on every shared model as it is (long edges take the
escape path), one Lmax each; and the zstd transport once.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import pytest

import uts_common as uc
from conftest import SHARED_MODELS, failed_checks, lmax_for, require_uts, run_script, shared_model

PROFILES = ("paper", "compact", "compact2")


def pack_and_check(mesh: Path, lmax: float, profile: str, tmp_path: Path, extra: tuple[str, ...] = ()) -> dict:
    require_uts("pack", "--json", "--profile")
    require_uts("unpack", "-o")
    require_uts("info", "--json")
    packed = tmp_path / f"{mesh.stem}-{profile}.uts"
    run = uc.run_uts(["pack", str(mesh), "-o", str(packed), "--lmax", repr(lmax), "--profile", profile, *extra])
    assert run.returncode == 0, f"uts pack exit {run.returncode}: {run.stderr}"
    assert run.json is not None, f"uts pack --json printed no object: {run.stdout[:300]}"
    pj = tmp_path / "pack.json"
    pj.write_text(json.dumps(run.json))
    rc, rep = run_script("crosscheck_pack.py", mesh, packed, "--pack-json", pj)
    out = os.environ.get("UTS_CROSSCHECK_OUT")
    if out:
        Path(out).mkdir(parents=True, exist_ok=True)
        (Path(out) / f"pack-{packed.stem}{''.join('-' + e.strip('-') for e in extra)}.json").write_text(json.dumps(rep, indent=1))
    assert rc == 0, failed_checks(rep)
    return rep


@pytest.mark.parametrize("profile", PROFILES)
@pytest.mark.parametrize("name,lmax", [("icosphere", 0.1), ("torus", 0.08), ("hemisphere", 0.1)])
def test_procedural(procedural, tmp_path, name, lmax, profile):
    mesh = procedural[name]
    if uc.uts_subcommand_ready("subdivide", ("--lmax",))[0]:
        sub = tmp_path / f"{name}-sub.ply"
        run = uc.run_uts(["subdivide", str(mesh), "-o", str(sub), "--lmax", repr(lmax)], want_json=False)
        assert run.returncode == 0, run.stderr
        mesh = sub
    rep = pack_and_check(mesh, lmax, profile, tmp_path)
    assert rep["figures"]["bits_per_triangle"] > 0


@pytest.mark.parametrize("profile", PROFILES)
@pytest.mark.parametrize("name", sorted(SHARED_MODELS))
def test_shared_model(tmp_path, name, profile):
    src = shared_model(name)
    pack_and_check(src, lmax_for(src, SHARED_MODELS[name]), profile, tmp_path)


def test_zstd_transport(procedural, tmp_path):
    require_uts("pack", "--zstd")
    rep = pack_and_check(procedural["torus"], 0.08, "compact", tmp_path, ("--zstd", "3"))
    assert rep["figures"].get("transport") == "zstd"
