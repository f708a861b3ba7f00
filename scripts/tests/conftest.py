"""Fixtures of the cross-check tests: the uts binary, procedural meshes made
with trimesh, the shared models from ``$UTS_TEST_DATA``, and a runner for the
scripts in ``scripts/``.

Tests that need a uts subcommand the current build lacks are skipped with the
reason (``uts CMD --help`` fails or lacks the flags the test uses).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

SCRIPTS = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(SCRIPTS))
import uts_common as uc  # noqa: E402

#: The shared models and the fraction of the bounding-box diagonal used as
#: Lmax for each: coarse, so the whole Python suite stays within minutes on
#: 2 cores, yet every model gets edges split (igea's longest edge is
#: diagonal/81, bunny's diagonal/51).
SHARED_MODELS = {
    "box-khronos.gltf": 60,
    "fandisk.obj": 60,
    "igea.ply": 100,
    "spot.obj": 60,
    "stanford-bunny.obj": 60,
    "suzanne.obj": 60,
    "teapot.obj": 60,
}


def shared_dir() -> Path | None:
    """The shared models folder, or None when ``UTS_TEST_DATA`` is unset."""
    d = os.environ.get("UTS_TEST_DATA", "")
    return Path(d) if d and Path(d).is_dir() else None


def shared_model(name: str) -> Path:
    """Path of a shared model; skips the test when the folder is not set."""
    d = shared_dir()
    if d is None:
        pytest.skip("UTS_TEST_DATA is not set to the shared meshes folder")
    p = d / name
    if not p.is_file():
        pytest.skip(f"{name} is not in {d}")
    return p


def require_uts(cmd: str, *flags: str) -> None:
    """Skips the test unless ``uts CMD`` exists with ``flags`` in this build."""
    ok, why = uc.uts_subcommand_ready(cmd, tuple(flags))
    if not ok:
        pytest.skip(why)


def run_script(name: str, *args: str, timeout_s: float = 900) -> tuple[int, dict]:
    """Runs ``scripts/NAME ARGS --json``; returns (exit code, JSON object)."""
    proc = subprocess.run([sys.executable, str(SCRIPTS / name), *map(str, args), "--json"],
                          capture_output=True, text=True, timeout=timeout_s)
    try:
        obj = json.loads(proc.stdout.strip().splitlines()[-1])
    except (json.JSONDecodeError, IndexError):
        raise AssertionError(f"{name} printed no JSON (exit {proc.returncode}):\n"
                             f"stdout: {proc.stdout[-2000:]}\nstderr: {proc.stderr[-2000:]}")
    return proc.returncode, obj


def failed_checks(report: dict) -> list[dict]:
    """The failed checks of a script report, for assertion messages."""
    return [c for c in report.get("checks", []) if not c["ok"]]


def lmax_for(path: Path, divisor: float) -> float:
    """Lmax = bounding-box diagonal / divisor, as uts reads the mesh (float32)."""
    v, _ = uc.load_mesh(path)
    return uc.bbox_diagonal(uc.as_f32(v)) / divisor


def write_mesh(path: Path, v: np.ndarray, f: np.ndarray) -> Path:
    """Writes an indexed mesh with trimesh (no processing)."""
    import trimesh

    trimesh.Trimesh(np.asarray(v, float), np.asarray(f, int), process=False).export(str(path))
    return path


@pytest.fixture(scope="session")
def procedural(tmp_path_factory) -> dict[str, Path]:
    """Small procedural meshes (PLY): icosphere, torus, box, open hemisphere."""
    import trimesh

    d = tmp_path_factory.mktemp("procedural")
    ico = trimesh.creation.icosphere(subdivisions=1, radius=1.0)
    torus = trimesh.creation.torus(major_radius=1.0, minor_radius=0.35, major_sections=16, minor_sections=8)
    box = trimesh.creation.box(extents=(1.0, 0.6, 0.4))
    ico2 = trimesh.creation.icosphere(subdivisions=2, radius=1.0)
    keep = ico2.triangles_center[:, 2] > 0.05
    hemi = trimesh.Trimesh(ico2.vertices, ico2.faces[keep], process=False)
    hemi.remove_unreferenced_vertices()
    out = {}
    for name, m in (("icosphere", ico), ("torus", torus), ("box", box), ("hemisphere", hemi)):
        out[name] = write_mesh(d / f"{name}.ply", m.vertices, m.faces)
    return out
