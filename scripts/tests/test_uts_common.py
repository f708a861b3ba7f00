"""The reference side of the cross-checks: our own helpers in
``uts_common.py`` against known answers and against other libraries
(trimesh, pymeshlab, Pillow), so a wrong helper cannot hide a uts bug.
"""

from __future__ import annotations

import numpy as np
import pytest

import uts_common as uc
from conftest import shared_model


def test_topology_of_known_surfaces(procedural):
    expect = {"icosphere": (2, 0, 1, 0), "torus": (0, 0, 1, 0), "box": (2, 0, 1, 0), "hemisphere": (1, 1, 1, None)}
    for name, (euler, loops, comps, boundary) in expect.items():
        v, f = uc.weld(*uc.load_mesh(procedural[name]))
        t = uc.topology(len(v), f)
        assert (t.euler, t.boundary_loops, t.components) == (euler, loops, comps), (name, t.as_dict())
        assert t.winding_consistent, name
        if boundary == 0:
            assert t.closed and t.boundary_edges == 0, name
        else:
            assert t.boundary_edges > 0 and not t.closed, name


def test_topology_agrees_with_trimesh_and_meshlab(procedural):
    import pymeshlab
    import trimesh

    for name, path in procedural.items():
        v, f = uc.weld(*uc.load_mesh(path))
        t = uc.topology(len(v), f)
        tm = trimesh.Trimesh(v, f, process=False)
        assert t.closed == tm.is_watertight, name
        assert t.euler == tm.euler_number, name
        ms = pymeshlab.MeshSet()
        ms.add_mesh(pymeshlab.Mesh(vertex_matrix=v, face_matrix=f.astype(np.int32)))
        ml = ms.get_topological_measures()
        assert (t.boundary_edges, t.components, t.edges) == (ml["boundary_edges"],
                                                            ml["connected_components_number"],
                                                            ml["edges_number"]), name


def test_weld_exact_and_with_tolerance():
    v = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1e-9, 0, 0], [-0.0, 1, 0], [1, 1, 0]], float)
    f = np.array([[0, 1, 2], [3, 5, 4]])
    vw, fw = uc.weld(v, f)
    assert len(vw) == 5  # -0.0 == +0.0 merges 4 into 2; 1e-9 stays apart exactly
    assert fw.tolist() == [[0, 1, 2], [3, 4, 2]]
    vt, ft = uc.weld(v, f, tol_m=1e-6)
    assert len(vt) == 4 and ft.tolist() == [[0, 1, 2], [0, 3, 2]]


def test_dedupe_triangles():
    f = np.array([[0, 1, 2], [2, 1, 0], [1, 2, 3], [0, 1, 2]])
    assert uc.dedupe_triangles(f).tolist() == [[0, 1, 2], [1, 2, 3]]


def test_png_reader_matches_pillow(tmp_path):
    from PIL import Image

    rng = np.random.default_rng(7)
    gray16 = rng.integers(0, 65536, (23, 41), dtype=np.uint16)
    Image.fromarray(gray16).save(tmp_path / "g16.png")
    assert (uc.read_png(tmp_path / "g16.png")[..., 0] == gray16).all()
    # A smooth image makes the encoder pick the Sub, Up, Average and Paeth filters.
    yy, xx = np.mgrid[0:31, 0:37]
    rgb = np.stack([(xx * 7) % 256, (yy * 5) % 256, (xx * yy) % 256], axis=2).astype(np.uint8)
    Image.fromarray(rgb).save(tmp_path / "rgb.png", optimize=True)
    assert (uc.read_png(tmp_path / "rgb.png") == rgb).all()
    (tmp_path / "bad.png").write_bytes(b"not a png")
    with pytest.raises(uc.InputError):
        uc.read_png(tmp_path / "bad.png")


def test_tristrip_reader_agrees_with_meshlab():
    import pymeshlab

    path = shared_model("igea.ply")
    v, f = uc.load_mesh(path)
    ms = pymeshlab.MeshSet()
    ms.load_new_mesh(str(path))
    m = ms.current_mesh()
    assert (len(v), len(f)) == (m.vertex_number(), m.face_number())
    def rows(tris):
        t = np.sort(tris, axis=1)
        return t[np.lexsort(t.T[::-1])]

    assert (rows(f) == rows(m.face_matrix().astype(np.int64))).all()
    # Strips alternate winding; the decoded surface must be consistently oriented.
    assert uc.topology(len(v), f).winding_consistent
