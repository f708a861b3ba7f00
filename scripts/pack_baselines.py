"""Baseline codecs for the packed-format comparisons: Draco (DracoPy) and
meshoptimizer (its vertex + index codecs over 16-bit quantized positions).

Each function takes float32 positions (V x 3, metres) and uint32 triangles
(T x 3), encodes, decodes `reps` times (best time kept, one core) and
returns a dict with bits per triangle, decode seconds, decode triangles per
second and the measured maximum per-axis error in metres (each decoded
vertex against its nearest input vertex; Draco may reorder vertices).
"""

import os
import platform
import time

import numpy as np
from scipy.spatial import cKDTree


def read_ply(path):
    """Binary little-endian PLY as written by `uts subdivide` / `uts unpack`."""
    with open(path, "rb") as f:
        data = f.read()
    end = data.index(b"end_header\n") + len(b"end_header\n")
    head = data[:end].decode("ascii")
    nv = int(head.split("element vertex ")[1].split()[0])
    nf = int(head.split("element face ")[1].split()[0])
    v = np.frombuffer(data, dtype="<f4", count=3 * nv, offset=end).reshape(nv, 3)
    rec = np.dtype([("n", "u1"), ("i", "<u4", 3)])
    faces = np.frombuffer(data, dtype=rec, count=nf, offset=end + 12 * nv)
    assert (faces["n"] == 3).all()
    return v.astype(np.float32), faces["i"].astype(np.uint32)


def per_axis_error(points, decoded):
    tree = cKDTree(points)
    _, idx = tree.query(decoded, k=1)
    return float(np.abs(decoded.astype(np.float64) - points[idx].astype(np.float64)).max())


def keep_best(best, row):
    """Keeps in `best` (codec -> row) the row with the highest decode rate
    of each codec (the rounds of the benchmark scripts)."""
    if row["codec"] not in best or row["decode_tri_per_s"] > best[row["codec"]]["decode_tri_per_s"]:
        best[row["codec"]] = row


def machine():
    """The machine line of the benchmark scripts' reports."""
    return f"{platform.node()} {platform.processor() or platform.machine()}, {os.cpu_count()} cpus"


def draco(points, faces, bits, reps=3, level=7):
    import DracoPy

    buf = DracoPy.encode(points, faces, quantization_bits=bits, compression_level=level)
    best = float("inf")
    for _ in range(reps):
        t = time.perf_counter()
        m = DracoPy.decode(buf)
        best = min(best, time.perf_counter() - t)
    dec = np.asarray(m.points, dtype=np.float32)
    t_count = len(faces)
    return {
        "codec": f"draco {bits}-bit",
        "bits_per_triangle": len(buf) * 8 / t_count,
        "bytes": len(buf),
        "decode_s": best,
        "decode_tri_per_s": t_count / best,
        "max_error_m": per_axis_error(points, dec),
    }


def meshopt(points, faces, bits=16, reps=3):
    import meshoptimizer as mo

    lo = points.min(axis=0).astype(np.float64)
    ext = float((points.max(axis=0) - lo).max())
    scale = ((1 << bits) - 1) / ext
    q = np.zeros((len(points), 4), dtype=np.uint16)
    q[:, :3] = np.round((points - lo) * scale).astype(np.uint16)
    idx = faces.reshape(-1).astype(np.uint32)
    opt = np.zeros_like(idx)
    mo.optimize_vertex_cache(opt, idx, len(idx), len(points))
    vb = mo.encode_vertex_buffer(q, len(q), 8)
    ib = mo.encode_index_buffer(opt, len(opt), len(points))
    best = float("inf")
    for _ in range(reps):
        t = time.perf_counter()
        # Decoded as float32 pairs (the uint16 dtype path of this binding
        # corrupts the heap), then viewed as the four uint16 per vertex.
        dv = mo.decode_vertex_buffer(len(q), 8, vb)
        di = mo.decode_index_buffer(len(opt), 4, ib)
        best = min(best, time.perf_counter() - t)
    dv = np.ascontiguousarray(dv).view(np.uint16).reshape(-1, 4)[:, :3].astype(np.float64) / scale + lo
    # The index codec may rotate a triangle's corners; compare canonically.
    def canon(t):
        t = t.reshape(-1, 3)
        r = np.argmin(t, axis=1)
        return np.stack([t[np.arange(len(t)), (r + k) % 3] for k in range(3)], axis=1)
    assert np.array_equal(canon(np.asarray(di).astype(np.uint32)), canon(opt))
    t_count = len(faces)
    return {
        "codec": f"meshoptimizer {bits}-bit",
        "bits_per_triangle": (len(vb) + len(ib)) * 8 / t_count,
        "bytes": len(vb) + len(ib),
        "decode_s": best,
        "decode_tri_per_s": t_count / best,
        "max_error_m": per_axis_error(points, dv.astype(np.float32)),
    }
