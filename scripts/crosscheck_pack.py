#!/usr/bin/env python3
"""Cross-checks a packed UTS file against the mesh it was packed from.

``crosscheck_pack.py MESH PACKED [--unpacked FILE] [--pack-json FILE] [--json]``

Decodes PACKED through ``uts unpack`` (or takes an already decoded mesh with
``--unpacked``), reads the lattice (origin ``origin_m`` and LSB weight
``dl_m`` of formula (17)) from ``uts info PACKED --json`` (or ``--dl`` and
``--origin``), and checks with trimesh and numpy, independently of uts's
decoder, against MESH snapped to that lattice (the quantized input):

- same triangle count as MESH;
- every decoded vertex lies within dl/2 per axis of its source vertex (the
  nearest vertex of MESH), tolerance ``1e-6 dl + 4 * 2**-24 * max|coord|``
  for the float32 storage of the decoded file; and it equals the source
  vertex snapped to the lattice within the same float32 tolerance;
- the decoded triangles, written as triples of lattice points (rotated to a
  canonical start, orientation kept), are the same multiset as MESH's: no
  triangle lost, moved, added or flipped;
- shared vertices decode bit-identically: every corner that falls on one
  lattice point has the same float32 bits, and after exact welding the
  decoded mesh has the topology of MESH snapped to the lattice (boundary and
  non-manifold edges, components, Euler characteristic), and is watertight
  when MESH was (unless snapping itself merged vertices closer than dl,
  which is reported);
- the maximum decoded error uts pack reports (``max_error_dl``) equals ours
  to 1e-3 dl plus float32 rounding;
- bits per triangle = file size * 8 / triangles, and the figure uts reports
  (``--pack-json``, the object of ``uts pack --json``, and ``uts info``) agrees
  to 1e-6 relative (or to the rounding of the printed value); the byte
  breakdown of ``uts info`` (file header, block headers, payloads, end
  record) sums to the file size (for a zstd transport: to the raw stream
  size uts pack reports).

Exit code 0 when every check passes, 1 when one fails, 2 on unusable input.
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import uts_common as uc  # noqa: E402

SCRIPT = "crosscheck_pack"
F32_EPS = 2.0**-24
#: Relative agreement of reported bits per triangle with ours.
BPT_REL_TOL = 1e-6


def _lex_less(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Row-wise lexicographic a < b for integer arrays of shape (T, 3)."""
    less = np.zeros(len(a), dtype=bool)
    decided = np.zeros(len(a), dtype=bool)
    for k in range(a.shape[1]):
        lt, gt = a[:, k] < b[:, k], a[:, k] > b[:, k]
        less |= ~decided & lt
        decided |= lt | gt
    return less


def triangle_multiset_difference(q_a: np.ndarray, f_a: np.ndarray,
                                 q_b: np.ndarray, f_b: np.ndarray) -> tuple[int, int]:
    """(triangles of A missing from B, triangles of B not in A), comparing
    triangles as oriented triples of lattice points (as multisets)."""
    pts, inv = np.unique(np.concatenate([q_a, q_b]), axis=0, return_inverse=True)
    inv = inv.reshape(-1)
    ids_a, ids_b = inv[: len(q_a)][f_a], inv[len(q_a):][f_b]

    def canon(t: np.ndarray) -> np.ndarray:
        best = t.copy()
        for r in (1, 2):
            rot = np.roll(t, -r, axis=1)
            take = _lex_less(rot, best)
            best[take] = rot[take]
        return best

    ca, cb = canon(ids_a), canon(ids_b)
    rows, owner = np.concatenate([ca, cb]), np.r_[np.zeros(len(ca), int), np.ones(len(cb), int)]
    _, tri_inv = np.unique(rows, axis=0, return_inverse=True)
    tri_inv = tri_inv.reshape(-1)
    n = tri_inv.max() + 1 if len(tri_inv) else 0
    cnt_a = np.bincount(tri_inv[owner == 0], minlength=n)
    cnt_b = np.bincount(tri_inv[owner == 1], minlength=n)
    return int(np.clip(cnt_a - cnt_b, 0, None).sum()), int(np.clip(cnt_b - cnt_a, 0, None).sum())


def lattice_from_info(info: dict | None) -> tuple[float | None, np.ndarray | None]:
    """(dl_m, origin_m) from ``uts info PACKED --json``, wherever nested."""
    dl = uc.deep_find(info, "dl_m")
    origin = uc.deep_find(info, "origin_m")
    return (float(dl) if dl is not None else None,
            np.asarray(origin, dtype=np.float64) if origin is not None else None)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter,
                                 epilog="Example:\n  uts pack spot.ply -o spot.uts --json > p.json\n"
                                        "  crosscheck_pack.py spot.ply spot.uts --pack-json p.json")
    ap.add_argument("mesh", help="the mesh given to uts pack")
    ap.add_argument("packed", help="the .uts file uts pack wrote")
    ap.add_argument("--unpacked", help="an already decoded mesh to check instead of running `uts unpack`")
    ap.add_argument("--pack-json", help="file holding the JSON object of `uts pack --json`")
    ap.add_argument("--dl", type=float, help="LSB weight in metres (default: from `uts info PACKED --json`)")
    ap.add_argument("--origin", help="lattice origin X,Y,Z in metres (default: from `uts info`)")
    ap.add_argument("--json", action="store_true", help="print one JSON object")
    a = ap.parse_args(argv)

    packed = Path(a.packed)
    if not packed.is_file():
        return uc.fail_input(SCRIPT, f"{packed}: no such file", a.json)
    rep = uc.Report(SCRIPT)
    tmpdir = tempfile.TemporaryDirectory(prefix="crosscheck_pack_")
    try:
        try:
            info_run = uc.run_uts(["info", str(packed)])
            info = info_run.json if info_run.returncode == 0 else None
            info_note = f"exit {info_run.returncode}: {info_run.stderr.strip()[:200]}"
        except uc.InputError as exc:
            info, info_note = None, str(exc)
        dl, origin = lattice_from_info(info)
        if a.dl is not None:
            dl = a.dl
        if a.origin is not None:
            origin = np.asarray([float(x) for x in a.origin.split(",")], dtype=np.float64)
        if dl is None or origin is None or origin.shape != (3,) or not dl > 0:
            return uc.fail_input(SCRIPT, f"no lattice (dl_m, origin_m) from `uts info {packed} --json` "
                                 f"({info_note}); give --dl and --origin", a.json)
        if a.unpacked:
            decoded_path = Path(a.unpacked)
        else:
            decoded_path = Path(tmpdir.name) / "unpacked.ply"
            un = uc.run_uts(["unpack", str(packed), "-o", str(decoded_path)], want_json=False)
            rep.equal("uts_unpack_exit_code", un.returncode, 0)
            if un.returncode != 0:
                rep.figures["uts_unpack_stderr"] = un.stderr.strip()[:500]
                return rep.emit(a.json)
        vin_raw, fin_raw = uc.load_mesh(a.mesh)
        vdec_raw, fdec_raw = uc.load_mesh(decoded_path)
        pack_json = json.loads(Path(a.pack_json).read_text()) if a.pack_json else None
    except (uc.InputError, OSError, json.JSONDecodeError, ValueError) as exc:
        return uc.fail_input(SCRIPT, str(exc), a.json)

    from scipy.spatial import cKDTree

    vin_raw = uc.as_f32(vin_raw)
    vdec_raw = uc.as_f32(vdec_raw)
    rep.figures.update({"dl_m": dl, "origin_m": origin.tolist(), "file_bytes": packed.stat().st_size,
                        "input": {"vertices": len(vin_raw), "triangles": len(fin_raw)},
                        "decoded": {"vertices": len(vdec_raw), "triangles": len(fdec_raw)}})

    # ---- triangle count
    rep.equal("triangle_count_equal", len(fdec_raw), len(fin_raw))

    # ---- per-vertex error against the source, and against the quantized source
    used_dec = np.unique(fdec_raw)
    vd = vdec_raw[used_dec]
    vin_used = vin_raw[np.unique(fin_raw)]
    # Chebyshev (per-axis) nearest source vertex: the bound is per axis.
    dist, idx = cKDTree(vin_used).query(vd, p=np.inf)
    src = vin_used[idx]
    err = np.abs(vd - src)
    f32_tol = 4 * F32_EPS * float(max(np.abs(vd).max(), np.abs(vin_used).max()))
    tol = 1e-6 * dl + f32_tol
    max_err_dl = float(err.max() / dl)
    rep.check("vertex_error_le_half_lsb", float(err.max()) <= dl / 2 + tol, max_err_dl, 0.5,
              f"per axis, in dl; +{tol:.3g} m (1e-6 dl + float32 rounding)")
    rep.figures["vertices_over_half_lsb"] = int((err > dl / 2 + tol).any(axis=1).sum())
    reported_err = uc.deep_find(pack_json, "max_error_dl") if pack_json else None
    if reported_err is not None:
        lim = 1e-3 + tol / dl
        rep.check("pack_json_max_error_dl_agrees", abs(reported_err - max_err_dl) <= lim, reported_err, max_err_dl,
                  f"+-{lim:.3g} dl (float32 decoded file)")
    q_src = np.round((src - origin) / dl)
    snapped = origin + q_src * dl
    dq = np.abs(vd - snapped)
    rep.check("vertex_equals_quantized_source", float(dq.max()) <= tol, float(dq.max() / dl), 0.0,
              f"in dl; +{tol:.3g} m float32 rounding")

    # ---- the triangles, as lattice triples
    q_in = np.round((vin_raw - origin) / dl).astype(np.int64)
    q_dec = np.round((vdec_raw - origin) / dl).astype(np.int64)
    missing, extra = triangle_multiset_difference(q_in, fin_raw, q_dec, fdec_raw)
    rep.check("triangles_match_quantized_input", missing == 0 and extra == 0,
              {"missing": missing, "extra": extra}, {"missing": 0, "extra": 0},
              "oriented lattice-point triples, as multisets")

    # ---- shared vertices bit-identical
    keys = q_dec[used_dec]
    bits = vd.astype(np.float32).view(np.uint32).reshape(-1, 3)
    order = np.lexsort(keys.T[::-1])
    ks, bs = keys[order], bits[order]
    same_key = (ks[1:] == ks[:-1]).all(axis=1)
    differ = same_key & (bs[1:] != bs[:-1]).any(axis=1)
    rep.check("shared_vertices_bit_identical", not differ.any(), int(differ.sum()), 0,
              "corners on one lattice point with different float32 bits")
    vi, fi = uc.weld(vin_raw, fin_raw)
    vw, fw = uc.weld(vdec_raw, fdec_raw)
    # The input as packed: snapped to the lattice, then welded exactly.
    vq, fq = uc.weld(uc.as_f32(origin + q_in * dl), fin_raw)
    t_in, t_q, t_dec = uc.topology(len(vi), fi), uc.topology(len(vq), fq), uc.topology(len(vw), fw)
    rep.figures["topology"] = {"input": t_in.as_dict(), "quantized_input": t_q.as_dict(), "decoded": t_dec.as_dict()}
    # Snapping can merge vertices closer than dl (a triangle with a repeated
    # lattice point), which opens the surface before any encoding: the
    # watertight promise is for the quantized input.
    qt = q_in[fin_raw]
    collapsed = int(((qt[:, 0] == qt[:, 1]).all(1) | (qt[:, 1] == qt[:, 2]).all(1) | (qt[:, 0] == qt[:, 2]).all(1)).sum())
    rep.figures["triangles_collapsed_by_snapping"] = collapsed
    if t_in.closed and t_q.closed:
        import trimesh

        wt = bool(trimesh.Trimesh(vw, fw, process=False).is_watertight)
        rep.check("decoded_watertight", wt and t_dec.closed, wt, True,
                  "input and quantized input watertight; trimesh is_watertight")
    elif t_in.closed:
        rep.figures["watertight_note"] = (f"input watertight, but snapping to dl collapses {collapsed} triangles: "
                                          "compared with the quantized input's topology instead")
    for key in ("boundary_edges", "non_manifold_edges", "components", "euler"):
        rep.equal(f"decoded_{key}_equal_quantized_input", getattr(t_dec, key), getattr(t_q, key))

    # ---- bits per triangle
    size = packed.stat().st_size
    bpt = size * 8 / max(len(fdec_raw), 1)
    rep.figures["bits_per_triangle"] = bpt
    for source, obj in (("pack_json", pack_json), ("info_json", info)):
        val = uc.deep_find(obj, "bits_per_triangle") if obj else None
        if val is None:
            continue
        rounding = 0.5 * 10.0 ** (-_decimals(val))
        rep.check(f"{source}_bits_per_triangle_agree", abs(val - bpt) <= max(BPT_REL_TOL * bpt, rounding),
                  val, bpt, f"relative {BPT_REL_TOL:g} or the printed rounding")
        bytes_rep = uc.deep_find(obj, "bytes") or uc.deep_find(obj, "file_bytes")
        if isinstance(bytes_rep, int):
            rep.equal(f"{source}_bytes_agree", bytes_rep, size)
    parts = {k: uc.deep_find(info, k) for k in ("bytes_file_header", "bytes_block_headers", "bytes_payloads",
                                                "bytes_end_record")} if info else {}
    if parts and all(isinstance(x, int) for x in parts.values()):
        rep.figures["info_byte_breakdown"] = parts
        transport = uc.deep_find(info, "transport")
        if transport in (None, "raw"):
            rep.equal("info_byte_breakdown_sums_to_file_size", sum(parts.values()), size)
        else:
            # The breakdown is of the block stream before the transport layer.
            raw = uc.deep_find(pack_json, "raw_bytes") if pack_json else None
            rep.figures["transport"] = transport
            if isinstance(raw, int):
                rep.equal("info_byte_breakdown_sums_to_raw_stream", sum(parts.values()), raw)
    tmpdir.cleanup()
    return rep.emit(a.json)


def _decimals(x: float) -> int:
    """Decimal places in the shortest printed form of x (at most 15)."""
    s = repr(float(x))
    if "e" in s or "." not in s:
        return 15
    return min(len(s.split(".")[1]), 15)


if __name__ == "__main__":
    sys.exit(main())
