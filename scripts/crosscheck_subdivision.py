#!/usr/bin/env python3
"""Cross-checks a subdivided mesh against its input with trimesh and MeshLab.

``crosscheck_subdivision.py INPUT OUTPUT --lmax L [--uts-json FILE] [--json]``

Measures, independently of uts's code, what ``uts subdivide`` claims about
OUTPUT (issue 6, condition (1) of method.md):

trimesh and index arithmetic (both meshes rounded to float32 as uts reads
them, then welded by position the same way, exact by default, see
``--weld-tol``):
- longest edge (straight chord) <= Lmax, tolerance
  ``Lmax * 1e-6 + 4 * 2**-24 * max|coordinate|`` (float32 storage of the
  output and float64 arithmetic here);
- watertight (every edge in exactly two triangles) and winding-consistent
  (no directed edge twice) when the input was;
- Euler characteristic V - E + F (duplicated triangles counted once: their
  refinements share edges) and number of edge-connected components
  unchanged; no non-manifold edge when the input had none;
- open inputs: the number of boundary loops unchanged, every input boundary
  vertex is an output boundary vertex, and the output boundary vertices that
  sit on input vertices are exactly the input's boundary vertices (matched by
  position within the weld tolerance, at least 1e-9 * bbox diagonal and
  4 * 2**-24 * max|coordinate|);
- no degenerate triangles: no repeated corner, area >= 1e-12 * Lmax**2.

MeshLab (pymeshlab, on the same welded arrays):
- non-manifold edges and vertices, holes (boundary loops), connected
  components and genus equal to the input's (for an input with non-manifold
  edges, whose splitting multiplies them, non-manifold counts only stay zero
  or non-zero); boundary edges zero exactly when the input's are zero;
- two-sided Hausdorff distance input <-> output, sampling vertices and faces,
  with the cap ``maxdist`` raised to 100 bbox diagonals (MeshLab's default of
  half a diagonal silently drops farther samples), reported in units of Lmax;
- the same distance for MeshLab's own midpoint, Loop and Butterfly
  refinement with threshold = Lmax, iterated until no edge exceeds Lmax (at
  most ``--meshlab-max-iter`` rounds or ``--meshlab-max-tris`` triangles), as a
  comparison row (``--no-meshlab-refine`` skips it).

With ``--uts-json`` (the object printed by ``uts subdivide --json``): the
figures uts reported must agree with the ones measured here: triangle counts
exactly, Lmax to 1e-9 relative, the longest edge to 1e-5 relative, the output
area and the ideal count (19) ``N = S / (sqrt(3)/4 Lmax**2)`` to 1e-6
relative, boundary and non-manifold edge counts exactly.

Exit code 0 when every check passes, 1 when one fails, 2 on unreadable input.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import uts_common as uc  # noqa: E402

SCRIPT = "crosscheck_subdivision"

#: Relative tolerance on the longest edge against Lmax.
LMAX_REL_TOL = 1e-6
#: Float32 rounding per coordinate, in units of max |coordinate|.
F32_EPS = 2.0**-24
#: Smallest area of a non-degenerate triangle, in units of Lmax**2.
MIN_AREA_LMAX2 = 1e-12
#: Agreement of uts's reported longest edge with ours (relative).
UTS_EDGE_REL_TOL = 1e-5
#: Agreement of uts's reported area and ideal count (19) with ours (relative;
#: float32 positions, float64 sums on both sides).
UTS_AREA_REL_TOL = 1e-6
#: Agreement of uts's reported Lmax with ours (relative).
UTS_LMAX_REL_TOL = 1e-9


def meshlab_mesh(v: np.ndarray, f: np.ndarray):
    """A pymeshlab Mesh from welded arrays."""
    import pymeshlab

    return pymeshlab.Mesh(vertex_matrix=np.ascontiguousarray(v, dtype=np.float64),
                          face_matrix=np.ascontiguousarray(f, dtype=np.int32))


def meshlab_topology(v: np.ndarray, f: np.ndarray) -> dict:
    """MeshLab's ``get_topological_measures`` of one mesh."""
    import pymeshlab

    ms = pymeshlab.MeshSet()
    ms.add_mesh(meshlab_mesh(v, f))
    return dict(ms.get_topological_measures())


def hausdorff_two_sided(va, fa, vb, fb, samples: int) -> dict:
    """Two-sided Hausdorff distance (metres) between meshes A and B.

    Samples vertices and faces (``samples`` points per direction, but at
    least every vertex of the sampled mesh) with the distance cap lifted to
    100 diagonals.
    """
    import pymeshlab

    ms = pymeshlab.MeshSet()
    ms.add_mesh(meshlab_mesh(va, fa))
    ms.add_mesh(meshlab_mesh(vb, fb))
    diag = max(uc.bbox_diagonal(va), uc.bbox_diagonal(vb))
    cap = pymeshlab.PureValue(100.0 * diag)
    out = {}
    for name, s, t, nv in (("a_to_b", 0, 1, len(va)), ("b_to_a", 1, 0, len(vb))):
        r = ms.get_hausdorff_distance(sampledmesh=s, targetmesh=t, samplevert=True,
                                      sampleface=True, samplenum=int(max(samples, nv)),
                                      maxdist=cap)
        out[name] = {"max_m": float(r["max"]), "mean_m": float(r["mean"]),
                     "rms_m": float(r["RMS"]), "samples": int(r["n_samples"])}
    out["max_m"] = max(out["a_to_b"]["max_m"], out["b_to_a"]["max_m"])
    return out


def meshlab_refine(v, f, lmax: float, scheme: str, max_iter: int, max_tris: int) -> dict:
    """MeshLab's refinement of (v, f) with threshold Lmax until edges <= Lmax."""
    import pymeshlab

    ms = pymeshlab.MeshSet()
    ms.add_mesh(meshlab_mesh(v, f))
    filt = {"midpoint": ms.meshing_surface_subdivision_midpoint,
            "loop": ms.meshing_surface_subdivision_loop,
            "butterfly": ms.meshing_surface_subdivision_butterfly}[scheme]
    t0 = time.perf_counter()
    rounds = 0
    longest = float(uc.unique_edge_lengths(v, f).max())
    stopped = "bound reached"
    while longest > lmax:
        if rounds >= max_iter:
            stopped = f"stopped after {max_iter} rounds"
            break
        if ms.current_mesh().face_number() * 4 > max_tris:
            stopped = f"stopped: next round could exceed {max_tris} triangles"
            break
        try:
            filt(iterations=1, threshold=pymeshlab.PureValue(lmax))
        except pymeshlab.PyMeshLabException as exc:
            stopped = f"MeshLab refused: {exc}"
            break
        rounds += 1
        m = ms.current_mesh()
        longest = float(uc.unique_edge_lengths(m.vertex_matrix(), m.face_matrix()).max())
    seconds = time.perf_counter() - t0
    m = ms.current_mesh()
    return {"v": m.vertex_matrix().copy(), "f": m.face_matrix().astype(np.int64),
            "rounds": rounds, "longest_edge_m": longest, "seconds": seconds, "stopped": stopped}


def boundary_positions_match(vin, tin, vout, tout, tol_m: float) -> dict:
    """Compares the boundary vertices of input and output by position."""
    from scipy.spatial import cKDTree

    bin_ = vin[tin.boundary_vertices]
    bout = vout[tout.boundary_vertices]
    res = {"input_boundary_vertices": len(bin_), "output_boundary_vertices": len(bout)}
    if len(bin_) == 0 or len(bout) == 0:
        res["missing_input_boundary_vertices"] = int(len(bin_)) if len(bout) == 0 else 0
        res["output_boundary_on_input_interior"] = 0
        return res
    d, _ = cKDTree(bout).query(bin_)
    res["missing_input_boundary_vertices"] = int((d > tol_m).sum())
    # Output boundary vertices that coincide with an input vertex must be
    # input boundary vertices.
    din, idx = cKDTree(vin).query(bout)
    on_input = din <= tol_m
    is_bnd = np.zeros(len(vin), dtype=bool)
    is_bnd[tin.boundary_vertices] = True
    res["output_boundary_on_input_interior"] = int((on_input & ~is_bnd[idx]).sum())
    return res


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter,
                                 epilog="Example:\n  uts subdivide spot.obj -o spot.ply --lmax 0.04 --json > s.json\n"
                                        "  crosscheck_subdivision.py spot.obj spot.ply --lmax 0.04 --uts-json s.json")
    ap.add_argument("input", help="the mesh given to uts subdivide")
    ap.add_argument("output", help="the mesh uts subdivide wrote")
    ap.add_argument("--lmax", type=float, required=True, help="the edge bound Lmax, metres")
    ap.add_argument("--uts-json", help="file holding the JSON object of `uts subdivide --json`")
    ap.add_argument("--weld-tol", type=float, default=0.0,
                    help="weld distance in metres for both meshes (default 0: exact float32 positions)")
    ap.add_argument("--samples", type=int, default=100_000,
                    help="Hausdorff samples per direction for uts's output (at least the vertex count; default 100000)")
    ap.add_argument("--comparison-samples", type=int, default=30_000,
                    help="Hausdorff samples per direction for the MeshLab rows (default 30000: Loop's shrunken "
                         "surfaces lie far from the input, which makes MeshLab's closest-point search slow)")
    ap.add_argument("--no-meshlab-refine", action="store_true",
                    help="skip MeshLab's midpoint/Loop/Butterfly comparison rows")
    ap.add_argument("--meshlab-max-iter", type=int, default=12,
                    help="most refinement rounds per MeshLab scheme (default 12)")
    ap.add_argument("--meshlab-max-tris", type=int, default=4_000_000,
                    help="no MeshLab round that could exceed this many triangles (default 4e6)")
    ap.add_argument("--max-hausdorff-lmax", type=float, default=None,
                    help="fail when the two-sided Hausdorff distance exceeds this many Lmax (default: report only)")
    ap.add_argument("--max-ratio-to-ideal", type=float, default=None,
                    help="fail when output triangles exceed this multiple of the ideal count (19) (default: report only)")
    ap.add_argument("--json", action="store_true", help="print one JSON object")
    a = ap.parse_args(argv)
    if not (a.lmax > 0 and np.isfinite(a.lmax)):
        return uc.fail_input(SCRIPT, f"--lmax must be a positive length, got {a.lmax}", a.json)

    try:
        vin_raw, fin_raw = uc.load_mesh(a.input)
        vout_raw, fout_raw = uc.load_mesh(a.output)
        uts = None
        if a.uts_json:
            uts = json.loads(Path(a.uts_json).read_text())
    except (uc.InputError, OSError, json.JSONDecodeError) as exc:
        return uc.fail_input(SCRIPT, str(exc), a.json)

    rep = uc.Report(SCRIPT)
    lmax = a.lmax
    # Both meshes as uts holds them: float32 positions (exact in float64).
    vin, fin = uc.weld(uc.as_f32(vin_raw), fin_raw, a.weld_tol)
    vout, fout = uc.weld(uc.as_f32(vout_raw), fout_raw, a.weld_tol)
    tin, tout = uc.topology(len(vin), fin), uc.topology(len(vout), fout)
    diag = uc.bbox_diagonal(vin)
    match_tol = max(a.weld_tol, 1e-9 * diag, 4 * F32_EPS * float(np.abs(vin).max()))
    rep.figures.update({"lmax_m": lmax, "input_bbox_diagonal_m": diag,
                        "weld_tol_m": a.weld_tol,
                        "input_raw": {"vertices": len(vin_raw), "triangles": len(fin_raw)},
                        "output_raw": {"vertices": len(vout_raw), "triangles": len(fout_raw)},
                        "input": tin.as_dict(), "output": tout.as_dict()})

    # ---- condition (1): the longest chord
    lengths = uc.unique_edge_lengths(vout, fout)
    longest = float(lengths.max())
    tol = lmax * LMAX_REL_TOL + 4 * F32_EPS * float(np.abs(vout).max())
    rep.check("longest_edge_le_lmax", longest <= lmax + tol, longest, lmax,
              f"+{tol:.3g} m (Lmax*{LMAX_REL_TOL:g} + 4*2^-24*max|coord|)")
    rep.figures["edges_over_lmax"] = int((lengths > lmax + tol).sum())
    rep.figures["input_longest_edge_m"] = float(uc.unique_edge_lengths(vin, fin).max())

    # ---- trimesh: watertight, winding, Euler, components
    import trimesh

    tm_in = trimesh.Trimesh(vin, fin, process=False)
    tm_out = trimesh.Trimesh(vout, fout, process=False)
    rep.figures["trimesh"] = {"input_watertight": bool(tm_in.is_watertight),
                              "output_watertight": bool(tm_out.is_watertight),
                              "input_winding_consistent": bool(tm_in.is_winding_consistent),
                              "output_winding_consistent": bool(tm_out.is_winding_consistent)}
    if tm_in.is_watertight:
        rep.check("watertight_kept", tm_out.is_watertight and tout.closed, bool(tm_out.is_watertight), True,
                  "trimesh is_watertight and every edge in exactly two triangles")
    if tin.winding_consistent:
        rep.check("winding_consistent_kept", tout.winding_consistent and bool(tm_out.is_winding_consistent),
                  tout.winding_consistent, True, "no directed edge twice; trimesh is_winding_consistent")
    # Euler characteristic of the simplicial complex: duplicated triangles
    # (suzanne has one) share the edges their refinement creates, so they
    # are counted once on both sides.
    fin_d, fout_d = uc.dedupe_triangles(fin), uc.dedupe_triangles(fout)
    rep.figures["duplicate_triangles"] = {"input": len(fin) - len(fin_d), "output": len(fout) - len(fout_d)}
    ein = tin.euler if len(fin_d) == len(fin) else uc.topology(len(vin), fin_d).euler
    eout = tout.euler if len(fout_d) == len(fout) else uc.topology(len(vout), fout_d).euler
    rep.check("euler_characteristic_unchanged", ein == eout, eout, ein, "exact; duplicated triangles counted once")
    rep.equal("components_unchanged", tout.components, tin.components)
    if tin.non_manifold_edges == 0:
        rep.equal("no_non_manifold_edges", tout.non_manifold_edges, 0)
    else:
        # Splitting a non-manifold edge makes several; only presence is kept.
        rep.check("non_manifold_edges_kept_nonzero", tout.non_manifold_edges > 0, tout.non_manifold_edges,
                  "> 0", "the input has some; splitting changes their number")

    # ---- boundaries of open inputs
    if tin.boundary_edges > 0 or tout.boundary_edges > 0:
        rep.equal("boundary_loops_unchanged", tout.boundary_loops, tin.boundary_loops)
        bm = boundary_positions_match(vin, tin, vout, tout, match_tol)
        rep.figures["boundary_match"] = bm
        rep.check("input_boundary_vertices_on_output_boundary", bm["missing_input_boundary_vertices"] == 0,
                  bm["missing_input_boundary_vertices"], 0, f"matched within {match_tol:.3g} m")
        rep.check("output_boundary_not_on_input_interior", bm["output_boundary_on_input_interior"] == 0,
                  bm["output_boundary_on_input_interior"], 0, f"matched within {match_tol:.3g} m")

    # ---- degenerate triangles
    area2 = np.linalg.norm(np.cross(vout[fout[:, 1]] - vout[fout[:, 0]], vout[fout[:, 2]] - vout[fout[:, 0]]), axis=1)
    tiny = int((0.5 * area2 < MIN_AREA_LMAX2 * lmax * lmax).sum())
    rep.check("no_degenerate_triangles", tiny == 0 and tout.degenerate_index_triangles == 0,
              tiny + tout.degenerate_index_triangles, 0, f"repeated corner or area < {MIN_AREA_LMAX2:g} Lmax^2")

    # ---- triangle count against the ideal count (19)
    area = float(0.5 * area2.sum())
    ideal = area / (np.sqrt(3.0) / 4.0 * lmax * lmax)
    rep.figures.update({"output_area_m2": area, "ideal_triangles_19": ideal, "ratio_to_ideal_19": len(fout) / ideal})
    if a.max_ratio_to_ideal is not None:
        rep.check("ratio_to_ideal_19", len(fout) / ideal <= a.max_ratio_to_ideal, len(fout) / ideal,
                  a.max_ratio_to_ideal, "output triangles / (19) N = S / (sqrt(3)/4 Lmax^2)")

    # ---- MeshLab topology
    ml_in, ml_out = meshlab_topology(vin, fin), meshlab_topology(vout, fout)
    rep.figures["meshlab_topology"] = {"input": ml_in, "output": ml_out}
    for key in ("non_two_manifold_edges", "non_two_manifold_vertices", "connected_components_number",
                "number_holes", "genus"):
        if key not in ml_in or key not in ml_out:
            rep.check(f"meshlab_reports_{key}", False, sorted(ml_out), key)
        elif key.startswith("non_two_manifold") and ml_in["non_two_manifold_edges"] > 0:
            # Splitting a non-manifold edge multiplies its edges and vertices.
            rep.check(f"meshlab_{key}_nonzero_kept", (ml_out[key] > 0) == (ml_in[key] > 0), ml_out[key],
                      "> 0" if ml_in[key] > 0 else 0, "input has non-manifold edges: only zero / non-zero is kept")
        else:
            rep.equal(f"meshlab_{key}_unchanged", ml_out[key], ml_in[key])
    if "boundary_edges" in ml_in:
        rep.check("meshlab_boundary_edges_zero_iff_input", (ml_out["boundary_edges"] == 0) == (ml_in["boundary_edges"] == 0),
                  ml_out["boundary_edges"], "0" if ml_in["boundary_edges"] == 0 else "> 0",
                  "subdivision splits boundary edges, so only zero / non-zero is kept")

    # ---- Hausdorff distance
    hd = hausdorff_two_sided(vin, fin, vout, fout, a.samples)
    hd["max_lmax"] = hd["max_m"] / lmax
    rep.figures["hausdorff_uts"] = hd
    if a.max_hausdorff_lmax is not None:
        rep.check("hausdorff_le_limit", hd["max_lmax"] <= a.max_hausdorff_lmax, hd["max_lmax"],
                  a.max_hausdorff_lmax, "two-sided, in Lmax")

    # ---- MeshLab's own refinement as comparison rows
    if not a.no_meshlab_refine:
        rows = {"uts": {"triangles": len(fout), "longest_edge_lmax": longest / lmax,
                        "hausdorff_max_lmax": hd["max_lmax"], "hausdorff_mean_lmax":
                        max(hd["a_to_b"]["mean_m"], hd["b_to_a"]["mean_m"]) / lmax}}
        for scheme in ("midpoint", "loop", "butterfly"):
            r = meshlab_refine(vin, fin, lmax, scheme, a.meshlab_max_iter, a.meshlab_max_tris)
            row = {"triangles": len(r["f"]), "rounds": r["rounds"], "stopped": r["stopped"],
                   "bound_reached": r["longest_edge_m"] <= lmax, "longest_edge_lmax": r["longest_edge_m"] / lmax,
                   "seconds": r["seconds"], "hausdorff_max_lmax": None, "hausdorff_mean_lmax": None}
            if r["rounds"] > 0 or row["bound_reached"]:
                h = hausdorff_two_sided(vin, fin, r["v"], r["f"], a.comparison_samples)
                row["hausdorff_max_lmax"] = h["max_m"] / lmax
                row["hausdorff_mean_lmax"] = max(h["a_to_b"]["mean_m"], h["b_to_a"]["mean_m"]) / lmax
            rows[f"meshlab_{scheme}"] = row
        rep.figures["comparison"] = rows

    # ---- agreement with uts's own report
    if uts is not None:
        compare_with_uts(rep, uts, lmax, longest, tin, tout, len(fin_raw), len(fout_raw), len(vout_raw), vout, fout)
    return rep.emit(a.json)


def compare_with_uts(rep: uc.Report, uts: dict, lmax: float, longest: float, tin: uc.Topology,
                     tout: uc.Topology, raw_in_tris: int, raw_out_tris: int, raw_out_verts: int,
                     vout: np.ndarray, fout: np.ndarray) -> None:
    """Checks uts subdivide's JSON figures against the measured ones."""
    f = uc.find_key
    reported = {}
    val = f(uts, "input_triangles", "input.triangles", "triangles_in")
    if val is not None:
        reported["input_triangles"] = val
        rep.check("uts_input_triangles_agree", val in (raw_in_tris, tin.triangles), val, raw_in_tris, "exact")
    val = f(uts, "output_triangles", "output.triangles", "triangles_out")
    if val is not None:
        reported["output_triangles"] = val
        rep.check("uts_output_triangles_agree", val in (raw_out_tris, tout.triangles), val, raw_out_tris, "exact")
    val = f(uts, "lmax_m", "lmax", "Lmax_m")
    if val is not None:
        reported["lmax_m"] = val
        rep.check("uts_lmax_agrees", abs(val - lmax) <= UTS_LMAX_REL_TOL * lmax, val, lmax,
                  f"relative {UTS_LMAX_REL_TOL:g}")
    val = f(uts, "longest_edge_m", "max_edge_m", "output.longest_edge_m", "output.max_edge_m", "longest_output_edge_m")
    if val is not None:
        reported["longest_edge_m"] = val
        rep.check("uts_longest_edge_agrees", abs(val - longest) <= UTS_EDGE_REL_TOL * longest, val, longest,
                  f"relative {UTS_EDGE_REL_TOL:g} (float32 output)")
    val = f(uts, "output_vertices", "output.vertices")
    if val is not None:
        reported["output_vertices"] = val
        rep.check("uts_output_vertices_agree", val in (tout.vertices, raw_out_verts), val, tout.vertices,
                  "exact (welded or as written)")
    area = float(0.5 * np.linalg.norm(np.cross(vout[fout[:, 1]] - vout[fout[:, 0]],
                                               vout[fout[:, 2]] - vout[fout[:, 0]]), axis=1).sum())
    val = f(uts, "output.area_m2", "output_area_m2")
    if val is not None:
        reported["output_area_m2"] = val
        rep.check("uts_output_area_agrees", abs(val - area) <= UTS_AREA_REL_TOL * area, val, area,
                  f"relative {UTS_AREA_REL_TOL:g}")
    ideal = area / (np.sqrt(3.0) / 4.0 * lmax * lmax)
    val = f(uts, "output.ideal_triangles", "ideal_triangles")
    if val is not None:
        reported["ideal_triangles"] = val
        rep.check("uts_ideal_count_19_agrees", abs(val - ideal) <= UTS_AREA_REL_TOL * ideal, val, ideal,
                  f"(19) N = S / (sqrt(3)/4 Lmax^2) from our area; relative {UTS_AREA_REL_TOL:g}")
    for side, topo in (("input", tin), ("output", tout)):
        for what, ours in (("boundary_edges", topo.boundary_edges), ("non_manifold_edges", topo.non_manifold_edges)):
            alt = "before" if side == "input" else "after"
            val = f(uts, f"{side}_edges.{what}", f"{side}.edges.{what}", f"{side}.{what}", f"{side}_{what}",
                    f"{what}_{alt}", f"{what}.{alt}")
            if val is not None:
                reported[f"{side}_{what}"] = val
                rep.check(f"uts_{side}_{what}_agree", val == ours, val, ours, "exact, after exact welding")
    rep.figures["uts_reported"] = reported
    rep.check("uts_json_has_figures", len(reported) >= 3, sorted(reported), ">= 3 known keys",
              "triangle counts, Lmax, longest edge, boundary/non-manifold edges")


if __name__ == "__main__":
    sys.exit(main())
