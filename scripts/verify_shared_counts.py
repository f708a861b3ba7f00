#!/usr/bin/env python3
"""Independent figures for the shared test meshes, printed as one JSON object.

`tests/info.rs` compares `uts info --json` against the numbers this script
prints (copied into the test as constants). They are computed here without
any uts code:

- loading: trimesh (`process=False`, so nothing is merged or removed on
  load) for OBJ and glTF; igea.ply's `tristrips` element is not supported by
  trimesh, so its binary body is decoded here with numpy (strip rule: every
  odd triangle flipped, -1 restarts, triangles with a repeated index are
  stitching and dropped) and cross-checked against pymeshlab's reader.
- `vertices` as stored by uts: for OBJ, the number of distinct `v/vt/vn`
  corner triples the faces use (uts gives each distinct triple one vertex);
  for PLY the vertex element count; for glTF the accessor counts.
- welding: exact, with numpy `unique` on the float32 positions (uts welds by
  bit-identical position, -0.0 == 0.0).
- topology after welding, with trimesh: unique edges, boundary edges (used
  once), non-manifold edges (used more than twice), connected components
  through shared edges (scipy on the face-edge incidence graph, so faces
  on a non-manifold edge are connected; trimesh's manifold-only face
  adjacency is printed beside), `is_watertight`, Euler number, area.

Run: scripts/.venv/bin/python scripts/verify_shared_counts.py [DATA_DIR]
(default DATA_DIR: $UTS_TEST_DATA, else ../shared/data).
"""

import json
import os
import sys

import numpy as np
import trimesh


def obj_corner_triples(path):
    """Distinct face corner index triples (as written, absolute 1-based)."""
    nv = nt = nn = 0
    corners = set()
    faces = 0
    with open(path) as f:
        for line in f:
            w = line.split()
            if not w:
                continue
            if w[0] == "v":
                nv += 1
            elif w[0] == "vt":
                nt += 1
            elif w[0] == "vn":
                nn += 1
            elif w[0] == "f":
                faces += 1
                for c in w[1:]:
                    parts = c.split("/")
                    key = []
                    for k, p in enumerate(parts):
                        if p == "":
                            key.append(None)
                            continue
                        i = int(p)
                        if i < 0:
                            i = [nv, nt, nn][k] + 1 + i
                        key.append(i)
                    while len(key) < 3:
                        key.append(None)
                    corners.add(tuple(key))
    return len(corners), faces


def decode_igea(path):
    with open(path, "rb") as f:
        data = f.read()
    end = data.index(b"end_header\n") + len(b"end_header\n")
    header = data[:end].decode().splitlines()
    assert "format binary_little_endian 1.0" in header
    nv = int([l for l in header if l.startswith("element vertex")][0].split()[2])
    props = [l for l in header if l.startswith("property float")]
    assert len(props) == 3, "x y z only"
    verts = np.frombuffer(data, dtype="<f4", count=3 * nv, offset=end).reshape(-1, 3)
    off = end + 12 * nv
    n = int(np.frombuffer(data, dtype="<i4", count=1, offset=off)[0])
    idx = np.frombuffer(data, dtype="<i4", count=n, offset=off + 4)
    tris = []
    for strip in np.split(idx, np.where(idx == -1)[0]):
        s = strip[strip != -1]
        for k in range(len(s) - 2):
            t = (s[k], s[k + 1], s[k + 2]) if k % 2 == 0 else (s[k + 1], s[k], s[k + 2])
            if t[0] != t[1] and t[1] != t[2] and t[0] != t[2]:
                tris.append(t)
    return verts.astype(np.float64), np.array(tris, dtype=np.int64), nv


def pymeshlab_counts(path):
    try:
        import pymeshlab
    except ImportError:
        return None
    ms = pymeshlab.MeshSet()
    ms.load_new_mesh(path)
    m = ms.current_mesh()
    return {"vertices": m.vertex_number(), "faces": m.face_number()}


def topology(vertices, faces):
    v32 = np.asarray(vertices, dtype=np.float32) + np.float32(0.0)  # -0.0 -> 0.0
    uniq, inverse = np.unique(v32, axis=0, return_inverse=True)
    f = inverse.reshape(-1)[np.asarray(faces)]
    m = trimesh.Trimesh(vertices=uniq.astype(np.float64), faces=f, process=False)
    edges, counts = np.unique(m.edges_sorted, axis=0, return_counts=True)
    # Components through shared edges, non-manifold edges included (trimesh's
    # face_adjacency leaves those out, so it is reported beside).
    import scipy.sparse
    import scipy.sparse.csgraph

    _, edge_id = np.unique(m.edges_sorted, axis=0, return_inverse=True)
    nf = len(m.faces)
    face_of = np.repeat(np.arange(nf), 3)
    g = scipy.sparse.coo_matrix(
        (np.ones(len(face_of)), (face_of, nf + edge_id.reshape(-1))),
        shape=(nf + len(edges), nf + len(edges)),
    )
    _, labels = scipy.sparse.csgraph.connected_components(g, directed=False)
    components = len(np.unique(labels[:nf]))
    comps = trimesh.graph.connected_components(
        m.face_adjacency, nodes=np.arange(len(m.faces)), min_len=1
    )
    return {
        "welded_vertices": int(len(uniq)),
        "edges": int(len(edges)),
        "boundary_edges": int((counts == 1).sum()),
        "non_manifold_edges": int((counts > 2).sum()),
        "components": int(components),
        "components_trimesh_manifold_adjacency": int(len(comps)),
        "closed": bool(m.is_watertight),
        "euler_characteristic": int(m.euler_number),
        "area_m2": float(m.area),
        "bounds_min": [float(x) for x in m.bounds[0]],
        "bounds_max": [float(x) for x in m.bounds[1]],
    }


def main():
    data = sys.argv[1] if len(sys.argv) > 1 else os.environ.get("UTS_TEST_DATA", "../shared/data")
    out = {}
    for name in ["stanford-bunny.obj", "spot.obj", "fandisk.obj", "teapot.obj", "suzanne.obj"]:
        p = os.path.join(data, name)
        m = trimesh.load(p, process=False, force="mesh")
        corners, face_lines = obj_corner_triples(p)
        r = {"vertices": corners, "face_lines": face_lines, "triangles": int(len(m.faces))}
        r.update(topology(m.vertices, m.faces))
        out[name] = r
    v, t, nv = decode_igea(os.path.join(data, "igea.ply"))
    r = {"vertices": nv, "triangles": int(len(t)), "pymeshlab": pymeshlab_counts(os.path.join(data, "igea.ply"))}
    r.update(topology(v, t))
    out["igea.ply"] = r
    scene = trimesh.load(os.path.join(data, "box-khronos.gltf"), process=False)
    box = scene.to_geometry() if hasattr(scene, "to_geometry") else scene.dump(concatenate=True)
    r = {"vertices": int(len(box.vertices)), "triangles": int(len(box.faces))}
    r.update(topology(box.vertices, box.faces))
    out["box-khronos.gltf"] = r
    print(json.dumps(out, indent=1, sort_keys=True))


if __name__ == "__main__":
    main()
