"""``uts info --json`` against independent counts (trimesh, our own PLY strip
reader, index arithmetic) for every shared model and procedural mesh.

Compared: triangle count, vertex count (the file's positions or the welded
count, whichever uts reports as ``vertices``; the welded/used count exactly
where uts reports it), boundary and non-manifold edges, components, Euler
characteristic, closedness and boundary loops (where uts finds them
unambiguous) after exact welding by position.
"""

from __future__ import annotations

import re

import pytest

import uts_common as uc
from conftest import SHARED_MODELS, require_uts, shared_model


def file_position_count(path) -> int | None:
    """Positions stored in the file, counted without trimesh (OBJ ``v``
    lines, PLY header), or None for other formats."""
    if path.suffix == ".obj":
        with open(path, "rb") as fh:
            return sum(1 for line in fh if line.startswith(b"v "))
    if path.suffix == ".ply":
        head = path.read_bytes()[:4096].decode("ascii", "replace")
        m = re.search(r"element vertex (\d+)", head)
        return int(m.group(1)) if m else None
    return None


def first(obj, *keys):
    for k in keys:
        val = uc.deep_find(obj, k)
        if val is not None:
            return val
    return None


def compare_info(path):
    require_uts("info", "--json")
    run = uc.run_uts(["info", str(path)])
    assert run.returncode == 0, f"uts info {path.name} exit {run.returncode}: {run.stderr}"
    j = run.json
    assert j is not None, f"uts info printed no JSON object: {run.stdout[:300]}"
    v, f = uc.load_mesh(path)
    vw, fw = uc.weld(uc.as_f32(v), f)
    topo = uc.topology(len(vw), fw)
    problems = []
    tris = first(j, "triangles", "triangle_count")
    if tris != len(f):
        problems.append(f"triangles: uts {tris}, independent {len(f)}")
    verts = first(j, "vertices", "vertex_count")
    allowed = {len(v), topo.vertices, file_position_count(path)}
    if verts not in allowed:
        problems.append(f"vertices: uts {verts}, independent one of {sorted(x for x in allowed if x)}")
    used = first(j, "used_vertices", "welded_vertices")
    if used is not None and used != topo.vertices:
        problems.append(f"used/welded vertices: uts {used}, independent {topo.vertices}")
    for ours, keys in ((topo.boundary_edges, ("boundary_edges",)),
                       (topo.non_manifold_edges, ("non_manifold_edges",)),
                       (topo.components, ("components", "connected_components")),
                       (topo.euler, ("euler_characteristic", "euler")),
                       (topo.closed, ("closed", "is_closed"))):
        val = first(j, *keys)
        if val is None:
            problems.append(f"{keys[0]}: missing from uts info --json (keys: {sorted(j)})")
        elif val != ours:
            problems.append(f"{keys[0]}: uts {val}, independent {ours}")
    loops = first(j, "boundary_loops")
    if loops is not None and not first(j, "boundary_loops_ambiguous") and loops != topo.boundary_loops:
        problems.append(f"boundary_loops: uts {loops}, independent {topo.boundary_loops}")
    assert not problems, f"{path.name}: " + "; ".join(problems)


@pytest.mark.parametrize("name", sorted(SHARED_MODELS))
def test_shared_model_counts(name):
    compare_info(shared_model(name))


@pytest.mark.parametrize("name", ["icosphere", "torus", "box", "hemisphere"])
def test_procedural_counts(procedural, name):
    compare_info(procedural[name])


def test_independent_counts_match_the_data_readme():
    """Our own reading agrees with the counts the data README states (so the
    reference side of the comparison is itself checked)."""
    expected = {"stanford-bunny.obj": (34834, 69451), "spot.obj": (None, 5856),
                "fandisk.obj": (None, 12946), "teapot.obj": (None, 6320),
                "igea.ply": (134345, None), "box-khronos.gltf": (24, 12)}
    for name, (nv, nt) in expected.items():
        v, f = uc.load_mesh(shared_model(name))
        if nv is not None:
            assert len(v) == nv, (name, len(v))
        if nt is not None:
            assert len(f) == nt, (name, len(f))
