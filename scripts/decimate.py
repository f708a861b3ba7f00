#!/usr/bin/env python3
"""Coarse version of a mesh by quadric edge-collapse decimation (pymeshlab),
optionally carrying the original surface's normals (issue 3, chart).

Used by subdiv_chart.py: the original is the truth, the decimated mesh
(about 5 % of the triangles) is what gets subdivided back.

Normals of the coarse mesh (``--normals``):

* ``transferred`` (default): every coarse *corner* (face t, vertex v) gets
  the normal of the ORIGINAL surface near v, as a coarse level of detail
  with baked normals carries it: v's closest point on the original
  (trimesh ``proximity.closest_point``) is found, the original faces whose
  centroid lies within 2 mean original edge lengths of it are gathered, those whose normal is within
  the crease angle of the coarse face t's normal are kept, and their
  area-weighted mean is the corner's normal. On a smooth region every
  corner of v keeps the same faces, so v gets one normal; at a crease
  (fandisk) the faces of each side are kept apart, so the corners of the
  two sides get the two sides' true normals and v is written once per
  distinct normal (``uts subdivide`` welds by position and treats the
  split as a crease, method.md §3). A corner with no face passing falls
  back to the face normal of the nearest original face.
* ``coarse``: no normals in the file; ``uts subdivide`` computes them from
  the coarse facets (the chart before this option existed).

    scripts/.venv/bin/python scripts/decimate.py IN.obj OUT.ply [--ratio 0.05]
        [--normals transferred|coarse] [--crease-angle 60]
"""
import argparse

import numpy as np
import pymeshlab as ml
import trimesh
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree


def decimate(src, dst, ratio, normals="coarse", truth=None, crease_angle_deg=60.0, plain_dst=None):
    """Decimate ``src`` to ``ratio`` of its triangles and save to ``dst``
    (and, without normals and welded, to ``plain_dst`` when given).

    With ``normals="transferred"`` the output is a binary PLY whose vertex
    normals come from ``truth`` (default: ``src``), see the module doc.
    Returns (triangles, stats dict).
    """
    ms = ml.MeshSet()
    ms.load_new_mesh(src)
    ms.meshing_merge_close_vertices()
    ms.meshing_decimation_quadric_edge_collapse(
        targetperc=ratio,
        preserveboundary=True,
        preservenormal=True,
        preservetopology=True,
        optimalplacement=True,
        planarquadric=True,
        qualitythr=0.3,
    )
    ms.meshing_remove_unreferenced_vertices()
    m = ms.current_mesh()
    stats = {"normals": normals}
    if plain_dst:
        ms.save_current_mesh(plain_dst, save_vertex_normal=False)
    if normals == "coarse":
        ms.save_current_mesh(dst, save_vertex_normal=False)
    elif normals == "transferred":
        v = m.vertex_matrix().astype(np.float64)
        f = m.face_matrix().astype(np.int64)
        pos, nrm, tri, st = transfer_normals(v, f, truth or src, crease_angle_deg)
        write_ply(dst, pos, nrm, tri)
        stats.update(st)
    else:
        raise ValueError(f"normals must be coarse or transferred, got {normals!r}")
    return m.face_number(), stats


def transfer_normals(v, f, truth_path, crease_angle_deg):
    """Per-corner normals of the coarse mesh (v, f) from the original surface.

    Returns split positions, their normals, the re-indexed triangles and
    counts (split vertices, fallbacks).
    """
    orig = trimesh.load(truth_path, force="mesh", process=True)
    orig.merge_vertices(merge_tex=True, merge_norm=True)  # UV seams are not creases
    fn = orig.face_normals
    area = orig.area_faces
    cen = orig.triangles_center
    tree = cKDTree(cen)
    h = float(orig.edges_unique_length.mean())
    closest = closest_points(orig, tree, v)
    cos_thr = np.cos(np.radians(crease_angle_deg))
    e1 = v[f[:, 1]] - v[f[:, 0]]
    e2 = v[f[:, 2]] - v[f[:, 0]]
    cf = np.cross(e1, e2)
    cf /= np.maximum(np.linalg.norm(cf, axis=1, keepdims=True), 1e-300)
    near = [np.array(sorted(tree.query_ball_point(closest[i], 2.0 * h)), dtype=np.int64)
            for i in range(len(v))]
    nearest_face = tree.query(closest)[1]
    # smooth adjacency of the original: faces joined across edges whose
    # dihedral angle is at most the crease angle
    adj = orig.face_adjacency[orig.face_adjacency_angles <= np.radians(crease_angle_deg)]
    graph = coo_matrix((np.ones(len(adj)), (adj[:, 0], adj[:, 1])), shape=(len(fn),) * 2).tocsr()
    pos, nrm = [], []
    tri = np.empty_like(f)
    fallbacks = 0
    split = 0
    for vi in range(len(v)):
        cand = near[vi]
        if len(cand) == 0:
            cand = np.array([nearest_face[vi]])
            fallbacks += 1
        ncomp, lab = connected_components(graph[cand][:, cand], directed=False)
        groups = []
        for c in range(ncomp):
            g = cand[lab == c]
            n = (fn[g] * area[g, None]).sum(axis=0)
            ln = np.linalg.norm(n)
            groups.append((area[g].sum(), n / ln if ln > 0 else fn[g[0]]))
        # groups too small to be a side of a crease (under 5 % of the area) are noise
        total = sum(a for a, _ in groups)
        groups = [gn for a, gn in groups if a >= 0.05 * total] or [groups[0][1]]
        out = {}
        corners = np.argwhere(f == vi)
        for t, k in corners:
            gi = int(np.argmax([gn @ cf[t] for gn in groups]))
            n = groups[gi]
            if n @ cf[t] <= 0:
                gi, n = -1 - t, cf[t]
                fallbacks += 1
            if gi not in out:
                out[gi] = len(pos)
                pos.append(v[vi])
                nrm.append(n)
            tri[t, k] = out[gi]
        split += len(out) > 1
    pos = np.array(pos)
    off = np.linalg.norm(closest - v, axis=1) / h
    stats = {"coarse_vertices": int(len(v)), "written_vertices": int(len(pos)),
             "split_vertices": split, "fallback_corners": fallbacks,
             "vertex_offset_max_over_mean_edge": float(off.max()),
             "vertex_offset_mean_over_mean_edge": float(off.mean())}
    return pos, np.array(nrm), tri, stats


def closest_points(orig, tree, pts, k=32):
    """Closest points of ``pts`` on ``orig``, among the triangles of the k
    nearest face centroids (exact unless a face further than the k-th
    centroid is closer, which needs faces much larger than their neighbours)."""
    _, cand = tree.query(pts, k=min(k, len(orig.faces)))
    tris = orig.triangles[cand.reshape(-1)]
    cp = trimesh.triangles.closest_point(tris, np.repeat(pts, cand.shape[1], axis=0))
    cp = cp.reshape(len(pts), cand.shape[1], 3)
    d = np.linalg.norm(cp - pts[:, None, :], axis=2)
    return cp[np.arange(len(pts)), d.argmin(axis=1)]


def write_ply(path, pos, nrm, tri):
    """Binary little-endian PLY with float x y z nx ny nz and int faces."""
    vert = np.empty(len(pos), dtype=[("p", "<f4", 3), ("n", "<f4", 3)])
    vert["p"] = pos
    vert["n"] = nrm
    face = np.empty(len(tri), dtype=[("c", "u1"), ("i", "<i4", 3)])
    face["c"] = 3
    face["i"] = tri
    head = ("ply\nformat binary_little_endian 1.0\n"
            f"element vertex {len(pos)}\nproperty float x\nproperty float y\nproperty float z\n"
            "property float nx\nproperty float ny\nproperty float nz\n"
            f"element face {len(tri)}\nproperty list uchar int vertex_indices\nend_header\n")
    with open(path, "wb") as fh:
        fh.write(head.encode("ascii"))
        fh.write(vert.tobytes())
        fh.write(face.tobytes())


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("input")
    ap.add_argument("output")
    ap.add_argument("--ratio", type=float, default=0.05, help="share of triangles kept (default 0.05)")
    ap.add_argument("--normals", choices=["transferred", "coarse"], default="transferred",
                    help="transferred: the original surface's normals (default); coarse: none in the file")
    ap.add_argument("--crease-angle", type=float, default=60.0,
                    help="degrees; original faces further than this from the coarse face are not averaged (default 60)")
    a = ap.parse_args()
    n, st = decimate(a.input, a.output, a.ratio, a.normals, crease_angle_deg=a.crease_angle)
    print(f"{a.output}: {n} triangles, {st}")


if __name__ == "__main__":
    main()
