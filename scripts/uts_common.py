"""Shared helpers of the uts cross-check scripts (independent of uts's code).

What lives here:
- locating the ``uts`` binary (env ``UTS_BIN``, else ``target/release/uts``
  of this checkout) and running it with ``--json``;
- loading meshes with trimesh (``process=False``, so raw counts survive), with
  a small reader of our own for PLY ``tristrips`` that trimesh cannot read;
- welding by position, done identically on every mesh that gets compared:
  exact by default (``float32`` coordinates equal, ``-0.0 == 0.0``), or with a
  distance tolerance (union of all pairs closer than ``tol`` metres);
- topology measured from the welded index arrays alone (edges, boundary and
  non-manifold edges, boundary loops, components, Euler characteristic);
- ``Report``: a list of named checks, each with its measured value, its limit
  and the tolerance that was applied, printed as one JSON object or as text,
  and turned into the exit code (0 all checks passed, 1 a check failed,
  2 bad input or usage).
"""

from __future__ import annotations

import argparse
import json
import os
import struct
import subprocess
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

REPO_ROOT = Path(__file__).resolve().parent.parent

#: Exit codes of every script (the same as uts's own).
EXIT_OK, EXIT_CHECK_FAILED, EXIT_INPUT = 0, 1, 2


class InputError(Exception):
    """A file could not be read, or a command gave unusable output (exit 2)."""


# --------------------------------------------------------------------------
# The uts binary
# --------------------------------------------------------------------------


def uts_bin() -> Path:
    """Path of the uts binary: ``$UTS_BIN``, else ``target/release/uts``."""
    env = os.environ.get("UTS_BIN")
    if env:
        return Path(env)
    return REPO_ROOT / "target" / "release" / "uts"


@dataclass
class UtsRun:
    """One finished run of uts."""

    args: list[str]
    returncode: int
    stdout: str
    stderr: str
    json: dict[str, Any] | None = None


def run_uts(args: list[str], want_json: bool = True, timeout_s: float = 600.0) -> UtsRun:
    """Runs ``uts ARGS`` (plus ``--json`` when ``want_json``) and parses stdout.

    The JSON object is the last line of stdout that parses as an object (uts
    prints exactly one); ``json`` is None when none parses.
    """
    exe = uts_bin()
    if not exe.exists():
        raise InputError(f"uts binary not found at {exe} (set UTS_BIN or build it)")
    full = [str(exe), *args] + (["--json"] if want_json and "--json" not in args else [])
    proc = subprocess.run(full, capture_output=True, text=True, timeout=timeout_s)
    parsed = None
    if want_json:
        text = proc.stdout.strip()
        try:
            obj = json.loads(text)
            parsed = obj if isinstance(obj, dict) else None
        except json.JSONDecodeError:
            for line in reversed(text.splitlines()):
                try:
                    obj = json.loads(line)
                except json.JSONDecodeError:
                    continue
                if isinstance(obj, dict):
                    parsed = obj
                    break
    return UtsRun(full, proc.returncode, proc.stdout, proc.stderr, parsed)


def uts_subcommand_ready(cmd: str, needed_flags: tuple[str, ...] = ("--json",)) -> tuple[bool, str]:
    """Whether ``uts CMD`` exists in the current build and has the flags.

    A placeholder subcommand answers ``--help`` with exit 0 but has no flags,
    so the help text is searched for every flag in ``needed_flags``. Returns
    (ready, reason-when-not).
    """
    exe = uts_bin()
    if not exe.exists():
        return False, f"uts binary not found at {exe} (build it: cargo build --release -p uts)"
    proc = subprocess.run([str(exe), cmd, "--help"], capture_output=True, text=True, timeout=60)
    if proc.returncode != 0:
        return False, f"`uts {cmd} --help` exits {proc.returncode}: subcommand missing in this build"
    missing = [f for f in needed_flags if f not in proc.stdout]
    if missing:
        return False, f"`uts {cmd}` in this build lacks {', '.join(missing)} (not implemented yet)"
    return True, ""


def find_key(obj: dict[str, Any] | None, *candidates: str) -> Any:
    """The value of the first candidate key present in ``obj``.

    A candidate may be a dotted path (``"output.triangles"``). Returns None
    when none is present.
    """
    if not obj:
        return None
    for cand in candidates:
        cur: Any = obj
        ok = True
        for part in cand.split("."):
            if isinstance(cur, dict) and part in cur:
                cur = cur[part]
            else:
                ok = False
                break
        if ok:
            return cur
    return None


def deep_find(obj: Any, key: str) -> Any:
    """The first value stored under ``key`` anywhere in nested dicts/lists
    (breadth-first, so a top-level key wins). None when absent."""
    queue = [obj]
    while queue:
        cur = queue.pop(0)
        if isinstance(cur, dict):
            if key in cur:
                return cur[key]
            queue.extend(cur.values())
        elif isinstance(cur, list):
            queue.extend(cur)
    return None


# --------------------------------------------------------------------------
# Mesh loading
# --------------------------------------------------------------------------


def _read_ply_tristrips(path: Path) -> tuple[np.ndarray, np.ndarray] | None:
    """Reads a binary little-endian PLY whose faces are a ``tristrips`` list.

    Returns None when the file is not such a PLY. Strips restart at -1;
    the winding alternates along a strip; triangles with a repeated index
    (the degenerate joints of a strip) are dropped.
    """
    data = path.read_bytes()
    end = data.find(b"end_header")
    if not data.startswith(b"ply") or end < 0 or b"tristrips" not in data[:end]:
        return None
    header = data[:end].decode("ascii", "replace").splitlines()
    body_start = data.index(b"\n", end) + 1
    if not any(line.strip() == "format binary_little_endian 1.0" for line in header):
        raise InputError(f"{path}: tristrips are read only from binary little-endian PLY")
    sizes = {"float": 4, "float32": 4, "double": 8, "float64": 8, "int": 4, "int32": 4,
             "uint": 4, "uint32": 4, "uchar": 1, "uint8": 1, "char": 1, "int8": 1,
             "short": 2, "int16": 2, "ushort": 2, "uint16": 2}
    codes = {"float": "f", "float32": "f", "double": "d", "float64": "d", "int": "i",
             "int32": "i", "uint": "I", "uint32": "I", "uchar": "B", "uint8": "B",
             "char": "b", "int8": "b", "short": "h", "int16": "h", "ushort": "H", "uint16": "H"}
    elements: list[tuple[str, int, list[list[str]]]] = []
    for line in header:
        tok = line.split()
        if not tok:
            continue
        if tok[0] == "element":
            elements.append((tok[1], int(tok[2]), []))
        elif tok[0] == "property" and elements:
            elements[-1][2].append(tok[1:])
    off = body_start
    verts = None
    strips: list[np.ndarray] = []
    for name, count, props in elements:
        if name == "vertex":
            if any(p[0] == "list" for p in props):
                raise InputError(f"{path}: list property in vertex element")
            dtype = np.dtype([(p[1], "<" + codes[p[0]]) for p in props])
            arr = np.frombuffer(data, dtype=dtype, count=count, offset=off)
            off += dtype.itemsize * count
            verts = np.stack([arr["x"], arr["y"], arr["z"]], axis=1).astype(np.float64)
        elif name == "tristrips":
            for _ in range(count):
                for p in props:
                    if p[0] != "list":
                        raise InputError(f"{path}: unexpected tristrips property {p}")
                    cfmt, ifmt = codes[p[1]], codes[p[2]]
                    (n,) = struct.unpack_from("<" + cfmt, data, off)
                    off += sizes[p[1]]
                    idx = np.frombuffer(data, dtype="<" + ifmt, count=n, offset=off)
                    off += sizes[p[2]] * n
                    strips.append(idx.astype(np.int64))
        else:
            raise InputError(f"{path}: element {name} before the faces is not supported")
    if verts is None:
        raise InputError(f"{path}: no vertex element")
    tris = []
    for strip in strips:
        cuts = np.flatnonzero(strip < 0)
        start = 0
        for stop in list(cuts) + [len(strip)]:
            run = strip[start:stop]
            start = stop + 1
            for k in range(len(run) - 2):
                a, b, c = run[k], run[k + 1], run[k + 2]
                tri = (a, b, c) if k % 2 == 0 else (b, a, c)
                if a != b and b != c and a != c:
                    tris.append(tri)
    return verts, np.asarray(tris, dtype=np.int64).reshape(-1, 3)


def load_mesh(path: str | Path) -> tuple[np.ndarray, np.ndarray]:
    """Vertices (float64, N x 3) and triangles (int64, M x 3) of a mesh file.

    trimesh with ``process=False`` (no merging, no reordering; glTF node
    transforms applied by concatenating the scene), and our own reader for
    PLY tristrips. Raises InputError on anything unreadable or empty.
    """
    import trimesh

    path = Path(path)
    if not path.is_file():
        raise InputError(f"{path}: no such file")
    if path.suffix.lower() == ".ply":
        strips = _read_ply_tristrips(path)
        if strips is not None:
            return strips
    try:
        mesh = trimesh.load(str(path), process=False, force="mesh")
    except Exception as exc:  # trimesh raises many types on bad files
        raise InputError(f"{path}: trimesh cannot read it: {exc}") from exc
    v = np.asarray(mesh.vertices, dtype=np.float64)
    f = np.asarray(mesh.faces, dtype=np.int64).reshape(-1, 3)
    if len(f) == 0:
        raise InputError(f"{path}: no triangles")
    if not np.isfinite(v).all():
        raise InputError(f"{path}: non-finite coordinates")
    return v, f


# --------------------------------------------------------------------------
# Welding and topology
# --------------------------------------------------------------------------


def as_f32(v: np.ndarray) -> np.ndarray:
    """Positions rounded to float32 (as uts stores them), held as float64."""
    return np.asarray(v, dtype=np.float32).astype(np.float64)


def weld(v: np.ndarray, f: np.ndarray, tol_m: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """Merges vertices by position and drops unreferenced ones.

    ``tol_m == 0``: exact, on float32 coordinates (as uts welds), with -0.0
    equal to +0.0. ``tol_m > 0``: every pair closer than ``tol_m`` metres is
    merged (transitively); the merged vertex takes the first one's position.
    Triangles keep their order and corner order.
    """
    used = np.unique(f)
    vu = v[used]
    remap = np.full(len(v), -1, dtype=np.int64)
    remap[used] = np.arange(len(used))
    fu = remap[f]
    if tol_m <= 0.0:
        key = vu.astype(np.float32) + np.float32(0.0)  # -0.0 + 0.0 == +0.0
        _, first, inv = np.unique(key.view(np.uint32).reshape(-1, 3), axis=0,
                                  return_index=True, return_inverse=True)
        inv = inv.reshape(-1)
        order = np.argsort(first)
        rank = np.empty_like(order)
        rank[order] = np.arange(len(order))
        return vu[first[order]], rank[inv][fu]
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components
    from scipy.spatial import cKDTree

    pairs = cKDTree(vu).query_pairs(tol_m, output_type="ndarray")
    n = len(vu)
    graph = coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(n, n))
    _, label = connected_components(graph, directed=False)
    _, first, inv = np.unique(label, return_index=True, return_inverse=True)
    order = np.argsort(first)
    rank = np.empty_like(order)
    rank[order] = np.arange(len(order))
    return vu[first[order]], rank[inv.reshape(-1)][fu]


@dataclass
class Topology:
    """Topological measures of a welded triangle mesh, from its indices."""

    vertices: int
    triangles: int
    edges: int
    boundary_edges: int
    non_manifold_edges: int
    degenerate_index_triangles: int
    components: int
    euler: int
    boundary_loops: int
    winding_consistent: bool
    boundary_vertices: np.ndarray = field(repr=False)

    @property
    def closed(self) -> bool:
        """Every edge has exactly two triangles."""
        return self.boundary_edges == 0 and self.non_manifold_edges == 0

    def as_dict(self) -> dict[str, Any]:
        """The measures as plain JSON values."""
        return {
            "vertices": self.vertices, "triangles": self.triangles, "edges": self.edges,
            "boundary_edges": self.boundary_edges, "non_manifold_edges": self.non_manifold_edges,
            "degenerate_index_triangles": self.degenerate_index_triangles,
            "components": self.components, "euler": self.euler,
            "boundary_loops": self.boundary_loops, "closed": self.closed,
            "winding_consistent": self.winding_consistent,
        }


def topology(nv: int, f: np.ndarray) -> Topology:
    """Measures the topology of triangles ``f`` over ``nv`` welded vertices.

    Components are edge-connected sets of triangles (triangles touching only
    at a vertex are separate components). Boundary loops are the connected
    components of the graph of boundary edges. Winding is consistent when no
    directed edge occurs twice.
    """
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    m = len(f)
    directed = np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]]).astype(np.int64)
    face_of = np.tile(np.arange(m), 3)
    und = np.sort(directed, axis=1)
    n = int(f.max()) + 1 if m else 1
    ukeys, inv, counts = np.unique(und[:, 0] * n + und[:, 1], return_inverse=True, return_counts=True)
    uniq = np.stack([ukeys // n, ukeys % n], axis=1)
    inv = inv.reshape(-1)
    _, dcounts = np.unique(directed[:, 0] * n + directed[:, 1], return_counts=True)
    winding_ok = bool((dcounts <= 1).all())
    boundary = uniq[counts == 1]
    # Triangle adjacency through manifold edges.
    order = np.argsort(inv, kind="stable")
    sorted_inv = inv[order]
    starts = np.flatnonzero(np.r_[True, sorted_inv[1:] != sorted_inv[:-1]])
    lens = np.diff(np.r_[starts, len(order)])
    two = starts[lens == 2]
    a, b = face_of[order[two]], face_of[order[two + 1]]
    # Non-manifold edges also connect their triangles (chain them).
    many = starts[lens > 2]
    extra_a, extra_b = [], []
    for s, ln in zip(many, lens[lens > 2]):
        faces = face_of[order[s:s + ln]]
        extra_a.extend(faces[:-1])
        extra_b.extend(faces[1:])
    ea = np.r_[a, np.asarray(extra_a, dtype=np.int64)]
    eb = np.r_[b, np.asarray(extra_b, dtype=np.int64)]
    g = coo_matrix((np.ones(len(ea)), (ea, eb)), shape=(m, m))
    ncomp, _ = connected_components(g, directed=False)
    loops = 0
    bverts = np.unique(boundary) if len(boundary) else np.zeros(0, dtype=np.int64)
    if len(boundary):
        remap = {int(x): i for i, x in enumerate(bverts)}
        r = np.vectorize(remap.__getitem__)(boundary)
        gb = coo_matrix((np.ones(len(r)), (r[:, 0], r[:, 1])), shape=(len(bverts),) * 2)
        loops, _ = connected_components(gb, directed=False)
    degenerate = int(((f[:, 0] == f[:, 1]) | (f[:, 1] == f[:, 2]) | (f[:, 0] == f[:, 2])).sum())
    used = len(np.unique(f))
    return Topology(
        vertices=used, triangles=m, edges=len(uniq), boundary_edges=int(len(boundary)),
        non_manifold_edges=int((counts > 2).sum()), degenerate_index_triangles=degenerate,
        components=int(ncomp), euler=int(used - len(uniq) + m), boundary_loops=int(loops),
        winding_consistent=winding_ok, boundary_vertices=bverts,
    )


def dedupe_triangles(f: np.ndarray) -> np.ndarray:
    """Triangles with duplicates (the same three vertices, either
    orientation) removed, first occurrence kept, order kept."""
    if len(f) == 0:
        return f
    _, first = np.unique(np.sort(f, axis=1), axis=0, return_index=True)
    return f[np.sort(first)]


def unique_edge_lengths(v: np.ndarray, f: np.ndarray) -> np.ndarray:
    """Chord length (metres) of every distinct edge."""
    e = np.sort(np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]]).astype(np.int64), axis=1)
    n = len(v)
    keys = np.unique(e[:, 0] * n + e[:, 1])
    a, b = keys // n, keys % n
    return np.linalg.norm(v[a] - v[b], axis=1)


def bbox_diagonal(v: np.ndarray) -> float:
    """Length of the bounding-box diagonal, metres."""
    return float(np.linalg.norm(v.max(axis=0) - v.min(axis=0)))


# --------------------------------------------------------------------------
# PNG images (a reader of our own: no dependency on how uts writes them)
# --------------------------------------------------------------------------


def read_png(path: str | Path) -> np.ndarray:
    """Pixels of a non-interlaced PNG as an integer array (H, W, channels).

    Gray, gray+alpha, RGB and RGBA at 8 or 16 bits per sample are read;
    16-bit samples are big-endian in the file and returned as uint16.
    """
    import zlib

    data = Path(path).read_bytes()
    if data[:8] != b"\x89PNG\r\n\x1a\n":
        raise InputError(f"{path}: not a PNG file")
    pos, idat, ihdr = 8, [], None
    while pos + 8 <= len(data):
        (length,) = struct.unpack(">I", data[pos:pos + 4])
        ctype = data[pos + 4:pos + 8]
        body = data[pos + 8:pos + 8 + length]
        pos += 12 + length
        if ctype == b"IHDR":
            ihdr = struct.unpack(">IIBBBBB", body)
        elif ctype == b"IDAT":
            idat.append(body)
        elif ctype == b"IEND":
            break
    if ihdr is None:
        raise InputError(f"{path}: PNG without IHDR")
    w, h, depth, color, _, _, interlace = ihdr
    channels = {0: 1, 2: 3, 4: 2, 6: 4}.get(color)
    if channels is None or depth not in (8, 16) or interlace != 0:
        raise InputError(f"{path}: PNG colour type {color}, depth {depth}, interlace {interlace} not supported")
    bpp = channels * depth // 8
    stride = w * bpp
    raw = np.frombuffer(zlib.decompress(b"".join(idat)), dtype=np.uint8)
    if len(raw) != h * (stride + 1):
        raise InputError(f"{path}: PNG data holds {len(raw)} bytes, expected {h * (stride + 1)}")
    rows = raw.reshape(h, stride + 1)
    out = np.zeros((h, stride), dtype=np.uint8)
    prev = np.zeros(stride, dtype=np.int32)
    for y in range(h):
        ftype, line = rows[y, 0], rows[y, 1:].astype(np.int32)
        if ftype == 0:
            cur = line
        elif ftype == 2:
            cur = (line + prev) & 0xFF
        else:
            cur = np.zeros(stride, dtype=np.int32)
            for x in range(stride):
                left = cur[x - bpp] if x >= bpp else 0
                up = prev[x]
                if ftype == 1:
                    pred = left
                elif ftype == 3:
                    pred = (left + up) >> 1
                elif ftype == 4:
                    ul = prev[x - bpp] if x >= bpp else 0
                    p = left + up - ul
                    pa, pb, pc = abs(p - left), abs(p - up), abs(p - ul)
                    pred = left if pa <= pb and pa <= pc else (up if pb <= pc else ul)
                else:
                    raise InputError(f"{path}: PNG filter type {ftype} unknown")
                cur[x] = (line[x] + pred) & 0xFF
        out[y] = cur
        prev = cur
    if depth == 16:
        pix = out.reshape(h, w * channels, 2).astype(np.uint16)
        img = (pix[..., 0] << 8) | pix[..., 1]
        return img.reshape(h, w, channels)
    return out.reshape(h, w, channels)


# --------------------------------------------------------------------------
# Reports
# --------------------------------------------------------------------------


def _plain(x: Any) -> Any:
    if isinstance(x, (np.integer,)):
        return int(x)
    if isinstance(x, (np.floating,)):
        return float(x)
    if isinstance(x, np.bool_):
        return bool(x)
    if isinstance(x, np.ndarray):
        return x.tolist()
    if isinstance(x, dict):
        return {k: _plain(val) for k, val in x.items()}
    if isinstance(x, (list, tuple)):
        return [_plain(val) for val in x]
    return x


@dataclass
class Check:
    """One check: what was measured, against what, with which tolerance."""

    name: str
    ok: bool
    value: Any
    limit: Any = None
    tolerance: str = ""


class Report:
    """Checks and figures of one script run, printed as JSON or text."""

    def __init__(self, script: str) -> None:
        self.script = script
        self.checks: list[Check] = []
        self.figures: dict[str, Any] = {}

    def check(self, name: str, ok: bool, value: Any, limit: Any = None, tolerance: str = "") -> bool:
        """Records a check and returns whether it passed."""
        self.checks.append(Check(name, bool(ok), _plain(value), _plain(limit), tolerance))
        return bool(ok)

    def equal(self, name: str, value: Any, expected: Any) -> bool:
        """Records an exact-equality check."""
        return self.check(name, value == expected, value, expected, "exact")

    @property
    def failed(self) -> list[Check]:
        """The checks that failed."""
        return [c for c in self.checks if not c.ok]

    def as_dict(self) -> dict[str, Any]:
        """The whole report as one JSON-ready object."""
        return {
            "script": self.script,
            "ok": not self.failed,
            "failed": [c.name for c in self.failed],
            "checks": [c.__dict__ for c in self.checks],
            "figures": _plain(self.figures),
        }

    def emit(self, as_json: bool) -> int:
        """Prints the report and returns the exit code (0 or 1)."""
        if as_json:
            print(json.dumps(self.as_dict(), indent=None, sort_keys=False))
        else:
            for c in self.checks:
                mark = "ok  " if c.ok else "FAIL"
                lim = "" if c.limit is None else f" (limit {c.limit}{'; ' + c.tolerance if c.tolerance else ''})"
                print(f"{mark} {c.name}: {c.value}{lim}")
            for k, val in self.figures.items():
                print(f"     {k}: {json.dumps(_plain(val))}")
            print(f"{self.script}: {'all checks passed' if not self.failed else str(len(self.failed)) + ' check(s) failed'}")
        return EXIT_OK if not self.failed else EXIT_CHECK_FAILED


def fail_input(script: str, message: str, as_json: bool) -> int:
    """Reports unusable input and returns exit code 2."""
    if as_json:
        print(json.dumps({"script": script, "ok": False, "error": message}))
    else:
        print(f"{script}: error: {message}", file=sys.stderr)
    return EXIT_INPUT


# --- camera conventions of crates/uts-render/src/camera.rs, shared by the render scripts

def parse_vec(text: str) -> np.ndarray:
    vals = [float(x) for x in text.split(",")]
    if len(vals) != 3 or not all(np.isfinite(vals)):
        raise argparse.ArgumentTypeError(f"expected X,Y,Z, got {text!r}")
    return np.asarray(vals, dtype=np.float64)


def camera_rays(eye, look_at, up, fov_deg: float, width: int, height: int) -> np.ndarray:
    """Unit ray directions (H, W, 3) through pixel centres (camera.rs)."""
    forward = look_at - eye
    forward /= np.linalg.norm(forward)
    right = np.cross(forward, up)
    right /= np.linalg.norm(right)
    down = np.cross(forward, right)
    focal = (height / 2) / np.tan(np.radians(fov_deg) / 2)
    x = np.arange(width) + 0.5 - width / 2
    y = np.arange(height) + 0.5 - height / 2
    d = forward[None, None, :] * focal + right[None, None, :] * x[None, :, None] + down[None, None, :] * y[:, None, None]
    return d / np.linalg.norm(d, axis=2, keepdims=True)
