#!/usr/bin/env python3
"""Coarse version of a mesh by quadric edge-collapse decimation (pymeshlab),
optionally carrying the original surface's normals (issue 3, chart).

Used by subdiv_chart.py: the original is the truth, the decimated mesh
(about 5 % of the triangles) is what gets subdivided back.

Where a collapse puts its vertex (``--placement``):

* ``vertices`` (default): at one of the original vertices
  (``optimalplacement=False``), so every coarse vertex is a sample of the
  true surface: the set-up interpolating subdivision is made for.
* ``optimal``: at the quadric optimum, which lies off the surface (spot:
  up to 0.58 mean original edge lengths, outside on convex parts), so the
  flat facets straddle the surface and a curved patch through those
  vertices is pushed further out.
* ``projected``: the optimum moved to its closest point on the original.

The offset of the coarse vertices from the original, before projection,
is in the stats (``vertex_offset_*_over_mean_edge``).

Normals of the coarse mesh (``--normals``):

* ``transferred`` (default): every coarse *corner* (face t, vertex v) gets
  a normal of the ORIGINAL surface at v, as a coarse level of detail with
  baked normals carries it. The original's smoothing groups are its faces
  joined across edges of dihedral angle at most ``--crease-angle``. With
  ``--normal-radius R`` > 0 each group's normal is the area-weighted mean
  of its original faces within R times the mean length of v's coarse
  edges of v's closest point (the surface smoothed at the scale the coarse
  mesh samples it; a small feature such as an ear or a teat tip then does
  not dictate the normal of a vertex that stands for a patch many times
  its size). The groups are those of v's fan when v is an original vertex,
  otherwise every group within the radius holding 5 % of its area (both
  sides of a crease that v lies near). With R = 0 it is the original's
  interpolated angle-weighted corner normal at the closest point, per
  group touching it. Each corner takes the group whose normal best matches
  the coarse face's normal; at a crease (fandisk) the two sides' corners
  get the two sides' normals and v is written once per distinct normal
  (``uts subdivide`` welds by position and treats the split as a crease,
  method.md §3). A corner whose normal points against its coarse face
  keeps the face normal (counted as a fallback).
* ``coarse``: no normals in the file; ``uts subdivide`` computes them from
  the coarse facets (the chart before this option existed).

    scripts/.venv/bin/python scripts/decimate.py IN.obj OUT.ply [--ratio 0.05]
        [--placement vertices|optimal|projected] [--normals transferred|coarse]
        [--normal-radius 0.5] [--crease-angle 20]
"""
import argparse

import numpy as np
import pymeshlab as ml
import trimesh
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree


PLACEMENTS = ("vertices", "optimal", "projected")


def decimate(src, dst, ratio, normals="coarse", truth=None, crease_angle_deg=60.0, plain_dst=None,
             placement="vertices", normal_radius=0.0):
    """Decimate ``src`` to ``ratio`` of its triangles and save to ``dst``
    (and, without normals and welded, to ``plain_dst`` when given).

    ``placement`` says where a collapsed edge's vertex goes (see the module
    doc): ``vertices`` (an original vertex), ``optimal`` (the quadric
    optimum, off the surface) or ``projected`` (the optimum moved to its
    closest point on the original).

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
        optimalplacement=placement != "vertices",
        planarquadric=True,
        qualitythr=0.3,
    )
    ms.meshing_remove_unreferenced_vertices()
    if placement not in PLACEMENTS:
        raise ValueError(f"placement must be one of {PLACEMENTS}, got {placement!r}")
    m = ms.current_mesh()
    orig = trimesh.load(truth or src, force="mesh", process=True)
    tree = cKDTree(orig.triangles_center)
    h = float(orig.edges_unique_length.mean())
    v0 = m.vertex_matrix().astype(np.float64)
    off = np.linalg.norm(closest_points(orig, tree, v0) - v0, axis=1) / h
    stats = {"normals": normals, "placement": placement,
             "vertex_offset_max_over_mean_edge": float(off.max()),
             "vertex_offset_mean_over_mean_edge": float(off.mean())}
    if placement == "projected":
        # build the new mesh before the old MeshSet (which owns m) goes
        proj = ml.Mesh(vertex_matrix=closest_points(orig, tree, v0), face_matrix=m.face_matrix().copy())
        ms = ml.MeshSet()
        ms.add_mesh(proj)
        m = ms.current_mesh()
    if plain_dst:
        ms.save_current_mesh(plain_dst, save_vertex_normal=False)
    if normals == "coarse":
        ms.save_current_mesh(dst, save_vertex_normal=False)
    elif normals == "transferred":
        v = m.vertex_matrix().astype(np.float64)
        f = m.face_matrix().astype(np.int64)
        pos, nrm, tri, st = transfer_normals(v, f, truth or src, crease_angle_deg, normal_radius)
        write_ply(dst, pos, nrm, tri)
        stats.update(st)
    else:
        raise ValueError(f"normals must be coarse or transferred, got {normals!r}")
    return m.face_number(), stats


def corner_normals(mesh, crease_angle_deg):
    """Angle-weighted corner normals of ``mesh`` per smoothing group, as
    ``uts subdivide`` computes them (normals.rs): corners of a vertex are
    joined across edges whose dihedral angle is at most the crease angle.

    Returns (normals (F, 3, 3), group label of every corner (F, 3)).
    """
    f = mesh.faces
    nf = len(f)
    adj = mesh.face_adjacency
    smooth = mesh.face_adjacency_angles <= np.radians(crease_angle_deg)
    rows, cols = [], []
    for (f0, f1), (a, b) in zip(adj[smooth], mesh.face_adjacency_edges[smooth]):
        for vv in (a, b):
            rows.append(3 * f0 + int(np.flatnonzero(f[f0] == vv)[0]))
            cols.append(3 * f1 + int(np.flatnonzero(f[f1] == vv)[0]))
    graph = coo_matrix((np.ones(len(rows)), (rows, cols)), shape=(3 * nf,) * 2)
    _, lab = connected_components(graph, directed=False)
    ang = mesh.face_angles.reshape(-1)
    sums = np.zeros((lab.max() + 1, 3))
    np.add.at(sums, lab, np.repeat(mesh.face_normals, 3, axis=0) * ang[:, None])
    n = sums[lab]
    n /= np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-300)
    return n.reshape(nf, 3, 3), lab.reshape(nf, 3)


def transfer_normals(v, f, truth_path, crease_angle_deg, radius=0.0):
    """Per-corner normals of the coarse mesh (v, f) from the original surface.

    ``radius`` > 0: the normal of each smoothing group is the area-weighted
    mean over its original faces within ``radius`` times the mean length of
    the vertex's coarse edges (the original smoothed at the coarse scale);
    0: the original's interpolated corner normal at the closest point.

    Returns split positions, their normals, the re-indexed triangles and
    counts (split vertices, fallbacks).
    """
    orig = trimesh.load(truth_path, force="mesh", process=True)
    orig.merge_vertices(merge_tex=True, merge_norm=True)  # UV seams are not creases
    cn, lab = corner_normals(orig, crease_angle_deg)
    tree = cKDTree(orig.triangles_center)
    h = float(orig.edges_unique_length.mean())
    eps = 1e-6 * h
    closest, cand, dist = closest_points(orig, tree, v, all_candidates=True)
    e1 = v[f[:, 1]] - v[f[:, 0]]
    e2 = v[f[:, 2]] - v[f[:, 0]]
    cf = np.cross(e1, e2)
    cf /= np.maximum(np.linalg.norm(cf, axis=1, keepdims=True), 1e-300)
    pos, nrm = [], []
    tri = np.empty_like(f)
    fallbacks = 0
    split = 0
    if radius > 0:
        el = np.linalg.norm(v[f] - v[np.roll(f, -1, axis=1)], axis=2).reshape(-1)
        esum = np.bincount(f.reshape(-1), weights=el, minlength=len(v)) + \
            np.bincount(np.roll(f, -1, axis=1).reshape(-1), weights=el, minlength=len(v))
        ecnt = np.bincount(f.reshape(-1), minlength=len(v)) * 2.0
        rad = radius * esum / np.maximum(ecnt, 1)
        adj = orig.face_adjacency[orig.face_adjacency_angles <= np.radians(crease_angle_deg)]
        sgraph = coo_matrix((np.ones(len(adj)), (adj[:, 0], adj[:, 1])), shape=(len(orig.faces),) * 2).tocsr()
        area = orig.area_faces
        fn = orig.face_normals
        on_vertex = cKDTree(orig.vertices).query(v)[0] <= eps
    for vi in range(len(v)):
        if radius > 0:
            touch = cand[vi][dist[vi] <= dist[vi].min() + eps]
            near = np.union1d(np.array(tree.query_ball_point(closest[vi], rad[vi]), dtype=np.int64), touch)
            ncomp, cl = connected_components(sgraph[near][:, near], directed=False)
            # the smoothing groups at the vertex: where it is an original
            # vertex, those of its fan; elsewhere (optimal or projected
            # placement), every group within the radius holding 5 % of its
            # area, so that both sides of a crease it lies near are there
            if on_vertex[vi]:
                comps = sorted({int(cl[np.searchsorted(near, t)]) for t in touch})
            else:
                comps = range(ncomp)
            groups = []
            for c in comps:
                g = near[cl == c]
                n = (fn[g] * area[g, None]).sum(axis=0)
                groups.append((area[g].sum(), n / max(np.linalg.norm(n), 1e-300)))
            total = sum(a for a, _ in groups)
            groups = [n for a, n in groups if a >= 0.05 * total]
        else:
            groups = point_normals(orig, cn, lab, cand[vi], dist[vi], closest[vi], eps)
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
             "input_vertex_offset_max_over_mean_edge": float(off.max())}
    return pos, np.array(nrm), tri, stats


def point_normals(orig, cn, lab, cand, dist, cp, eps):
    """The original's normal at ``cp`` in each smoothing group that touches
    it: the interpolated corner normals of the faces at distance
    ``dist.min() + eps`` (a vertex's fan, an edge's two faces or one face)."""
    touch = cand[dist <= dist.min() + eps]
    groups = {}
    for t in touch:
        b = trimesh.triangles.points_to_barycentric(orig.triangles[[t]], cp[None, :])[0]
        b = np.clip(b, 0.0, None)
        b /= b.sum()
        key = tuple(sorted(int(x) for x in lab[t][b > 1e-6]))
        if key not in groups:
            n = (cn[t] * b[:, None]).sum(axis=0)
            groups[key] = n / np.linalg.norm(n)
    # keys that differ only by a vanishing barycentric weight give the same normal
    out = []
    for n in groups.values():
        if all(n @ m < np.cos(np.radians(0.5)) for m in out):
            out.append(n)
    return out


def closest_points(orig, tree, pts, k=32, all_candidates=False):
    """Closest points of ``pts`` on ``orig``, among the triangles of the k
    nearest face centroids (exact unless a face further than the k-th
    centroid is closer, which needs faces much larger than their neighbours).
    With ``all_candidates`` also the candidate faces and their distances."""
    _, cand = tree.query(pts, k=min(k, len(orig.faces)))
    tris = orig.triangles[cand.reshape(-1)]
    cp = trimesh.triangles.closest_point(tris, np.repeat(pts, cand.shape[1], axis=0))
    cp = cp.reshape(len(pts), cand.shape[1], 3)
    d = np.linalg.norm(cp - pts[:, None, :], axis=2)
    best = cp[np.arange(len(pts)), d.argmin(axis=1)]
    return (best, cand, d) if all_candidates else best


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
    ap.add_argument("--crease-angle", type=float, default=20.0,
                    help="degrees: the original's smoothing groups (default 20)")
    ap.add_argument("--normal-radius", type=float, default=0.5,
                    help="mean the normals over this many coarse edge lengths (0: point normals; default 0.5)")
    ap.add_argument("--placement", choices=PLACEMENTS, default="vertices",
                    help="where a collapse puts its vertex: vertices (an original vertex, default), "
                         "optimal (quadric optimum, off the surface), projected (optimum moved onto the original)")
    a = ap.parse_args()
    n, st = decimate(a.input, a.output, a.ratio, a.normals, crease_angle_deg=a.crease_angle,
                     placement=a.placement, normal_radius=a.normal_radius)
    print(f"{a.output}: {n} triangles, {st}")


if __name__ == "__main__":
    main()
