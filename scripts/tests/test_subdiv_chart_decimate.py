"""The coarse input of the real-mesh chart (scripts/decimate.py, issue 3):
where the decimation puts its vertices, and the normals it transfers.

A sphere (trimesh icosphere, 5120 faces) is decimated to 10 %:

- ``vertices``: every coarse vertex is one of the original's vertices;
- ``optimal``: the quadric optimum leaves some vertices off the surface;
- ``projected``: those vertices are moved back onto it;
- transferred normals (point normals and coarse-scale means) are within a
  few degrees of the sphere's radial normal, written once per vertex
  (no crease on a sphere).
"""

from __future__ import annotations

import numpy as np
import pytest
import trimesh
from scipy.spatial import cKDTree

from decimate import decimate


def read_ply(path):
    with open(path, "rb") as fh:
        head = b""
        while not head.endswith(b"end_header\n"):
            head += fh.readline()
        h = head.decode()
        nv = int(h.split("element vertex ")[1].split()[0])
        v = np.frombuffer(fh.read(nv * 24), dtype="<f4").reshape(nv, 6).astype(np.float64)
    return v[:, :3], v[:, 3:]


@pytest.fixture(scope="module")
def sphere(tmp_path_factory):
    p = tmp_path_factory.mktemp("dec") / "sphere.obj"
    m = trimesh.creation.icosphere(subdivisions=4, radius=1.0)
    m.export(p)
    return p, trimesh.load(p, force="mesh", process=True)


@pytest.mark.parametrize("placement", ["vertices", "optimal", "projected"])
def test_placement(sphere, tmp_path, placement):
    src, orig = sphere
    out = tmp_path / "c.ply"
    ntri, st = decimate(str(src), str(out), 0.1, "transferred", placement=placement)
    assert 0.05 * len(orig.faces) < ntri < 0.15 * len(orig.faces)
    pos, nrm = read_ply(out)
    d_vert = cKDTree(orig.vertices).query(pos)[0]
    radial = np.abs(np.linalg.norm(pos, axis=1) - 1.0)
    if placement == "vertices":
        assert d_vert.max() < 1e-6
        assert st["vertex_offset_max_over_mean_edge"] < 1e-6
    elif placement == "optimal":
        assert st["vertex_offset_max_over_mean_edge"] > 1e-3
        assert d_vert.max() > 1e-4
    else:
        assert st["vertex_offset_max_over_mean_edge"] > 1e-3  # measured before projection
        # on the faceted original: inside the sphere by under the chord sag
        assert radial.max() < 0.01 and d_vert.max() > 1e-4
    assert st["split_vertices"] == 0
    cos = np.sum(nrm * pos / np.linalg.norm(pos, axis=1, keepdims=True), axis=1)
    assert cos.min() > np.cos(np.radians(3.0))


def test_coarse_scale_normals(sphere, tmp_path):
    src, _ = sphere
    out = tmp_path / "c.ply"
    decimate(str(src), str(out), 0.1, "transferred", normal_radius=0.5)
    pos, nrm = read_ply(out)
    cos = np.sum(nrm * pos / np.linalg.norm(pos, axis=1, keepdims=True), axis=1)
    assert cos.min() > np.cos(np.radians(3.0))
