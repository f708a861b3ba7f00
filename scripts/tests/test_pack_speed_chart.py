"""The decode-rate-against-size chart (scripts/pack_speed_chart.py, issue 4):
the goal it draws and the codecs it says meet it.

Two synthetic `bench_pack_compare.py --json` runs of one mesh: the goal's
size is Draco's at the error nearest to that of compact2 + zstd, its rate
10x Draco 14-bit; a uts row inside both limits is reported as meeting both,
a row on the wrong side of either is not; rows of another `--codec-bench`
label and `next_into` rows are left out; a run without Draco 14-bit is an
error (no goal to draw).
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

SCRIPTS = Path(__file__).resolve().parent.parent


def row(codec, bits, rate, err):
    return {"codec": codec, "bits_per_triangle": bits, "decode_tri_per_s": rate, "max_error_m": err}


def write(path, rows):
    path.write_text(json.dumps({"clock": "on-CPU time", "runs": [
        {"mesh": "m.ply", "triangles": 1000, "lmax_m": 0.001, "rows": rows}]}))
    return path


def run(tmp_path, *files):
    out = tmp_path / "chart.png"
    r = subprocess.run([sys.executable, str(SCRIPTS / "pack_speed_chart.py"), *map(str, files),
                        "--label", "new", "--out", str(out)], capture_output=True, text=True)
    return r, out


def test_goal_and_codecs_that_meet_it(tmp_path):
    a = write(tmp_path / "a.json", [
        row("draco 13-bit", 6.0, 10e6, 1.0e-5),
        row("draco 14-bit", 7.0, 10e6, 5.0e-6),
        row("new uts compact2+zstd19 M=25", 5.5, 40e6, 1.1e-5),
        row("new uts compact+zstd19 M=25", 14.0, 150e6, 1.1e-5),
        row("new uts compact2 M=25", 5.9, 101e6, 1.1e-5),
        row("new uts compact2 M=25 next_into", 5.0, 900e6, 1.1e-5),
        row("old uts paper M=25", 1.0, 900e6, 1.1e-5),
    ])
    b = write(tmp_path / "b.json", [row("new uts compact M=25", 16.0, 200e6, 1.1e-5),
                                    row("draco 14-bit", 7.0, 1e6, 5.0e-6)])
    r, out = run(tmp_path, a, b)
    assert r.returncode == 0, r.stderr
    assert out.exists() and out.stat().st_size > 0
    summary = json.loads(out.with_suffix(".json").read_text())
    (panel,) = summary["panels"]
    # Draco 13-bit is the row at the error of compact2 + zstd; the first
    # file's Draco 14-bit row is kept.
    assert panel["goal_bits_from"] == "draco 13-bit"
    assert panel["goal_bits_per_triangle"] == 6.0
    assert panel["goal_decode_tri_per_s"] == 100e6
    meets = {p["codec"] for p in panel["points"] if p["meets_goal"]}
    assert meets == {"uts compact2"}
    assert sum(line.endswith("meets both") for line in r.stdout.splitlines()) == 1
    codecs = {p["codec"] for p in panel["points"]}
    assert "uts paper" not in codecs  # another label
    assert {"uts compact", "uts compact + zstd 19", "uts compact2 + zstd 19"} <= codecs


def test_a_run_without_draco_14_is_refused(tmp_path):
    a = write(tmp_path / "a.json", [row("new uts compact2+zstd19 M=25", 5.5, 40e6, 1.1e-5)])
    r, _ = run(tmp_path, a)
    assert r.returncode != 0
    assert "draco 14-bit" in r.stderr
