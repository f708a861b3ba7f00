#!/usr/bin/env python3
"""Coarse version of a mesh by quadric edge-collapse decimation (pymeshlab).

Used by subdiv_chart.py: the original is the truth, the decimated mesh
(about 5 % of the triangles) is what gets subdivided back.

    scripts/.venv/bin/python scripts/decimate.py IN.obj OUT.ply [--ratio 0.05]
"""
import argparse

import pymeshlab as ml


def decimate(src, dst, ratio):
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
    ms.save_current_mesh(dst, save_vertex_normal=False)
    return ms.current_mesh().face_number()


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("input")
    ap.add_argument("output")
    ap.add_argument("--ratio", type=float, default=0.05, help="share of triangles kept (default 0.05)")
    a = ap.parse_args()
    n = decimate(a.input, a.output, a.ratio)
    print(f"{a.output}: {n} triangles")


if __name__ == "__main__":
    main()
