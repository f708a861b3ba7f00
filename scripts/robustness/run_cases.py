"""Runs every case of docs/robustness.md against one `uts` binary.

Usage: python run_cases.py UTS_BINARY [ROOT]   (ROOT default /tmp/redteam)

Generates the inputs (gen_meshes.py, then the packed files and
mutate_uts.py), runs each case under `timeout 60` and `/usr/bin/time`
(peak RSS), and writes ROOT/results.tsv: group, label, exit code, flag
(PANIC: the "internal error" message of a caught panic; TIMEOUT; RSS: over
2 GB), peak RSS in KB, seconds, arguments, first stderr line. The summary
per group (exit codes and flags) goes to stdout. Outputs go to ROOT/o.
"""

import os
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
UTS = os.path.abspath(sys.argv[1])
ROOT = os.path.abspath(sys.argv[2] if len(sys.argv) > 2 else "/tmp/redteam")
O = os.path.join(ROOT, "o")
os.makedirs(O, exist_ok=True)
os.chdir(ROOT)
RESULTS = open(os.path.join(ROOT, "results.tsv"), "w")
SUMMARY = {}


def run(group, label, args, stdin=None):
    """One case; returns the exit code."""
    t0 = time.time()
    with open(stdin, "rb") if stdin else open(os.devnull, "rb") as inp:
        p = subprocess.run(
            ["/usr/bin/time", "-f", "%M", "-o", os.path.join(ROOT, "case.time"),
             "timeout", "60", UTS] + args,
            stdin=inp, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, cwd=ROOT)
    secs = time.time() - t0
    rss = int(open(os.path.join(ROOT, "case.time")).read().split()[-1])
    err = p.stderr.decode(errors="replace")
    first = next((l for l in err.splitlines() if l.strip()), "")[:220]
    flag = "PANIC" if "internal error" in err else ("TIMEOUT" if p.returncode == 124 else "")
    if rss > 2_000_000:
        flag = (flag + " RSS").strip()
    RESULTS.write("\t".join([group, label, str(p.returncode), flag, str(rss), "%.2f" % secs,
                             " ".join(args) + (f" < {stdin}" if stdin else ""), first]) + "\n")
    RESULTS.flush()
    s = SUMMARY.setdefault(group, {})
    key = f"rc {p.returncode}" + (f" {flag}" if flag else "")
    s[key] = s.get(key, 0) + 1
    return p.returncode


def o(name):
    return os.path.join(O, name)


def py(script):
    subprocess.run([sys.executable, os.path.join(HERE, script), ROOT], check=True)


def setup(args):
    subprocess.run([UTS] + args, cwd=ROOT, check=True, stdout=subprocess.DEVNULL)


py("gen_meshes.py")
meshes = sorted(os.listdir(os.path.join(ROOT, "in")))
P3 = ["paper", "compact", "compact2"]

# A: every small mesh through info; the readable ones through subdivide,
# pack (3 profiles, raw and --zstd 19) and every packed result through
# info, budget --verify, unpack (.ply .obj .glb) and render 64 x 48.
ok = []
for f in meshes:
    n = f.replace(".", "_")
    if run("A info", f"info_{n}", ["info", f"in/{f}", "--json"]) == 0:
        ok.append((f, n))
for f, n in ok:
    run("A subdivide", f"sub_{n}", ["subdivide", f"in/{f}", "-o", o(f"sub_{n}.ply")])
    for p in P3:
        run("A pack", f"pack_{p}_{n}", ["pack", f"in/{f}", "-o", o(f"p_{p}_{n}.uts"), "--profile", p])
        run("A pack", f"packz_{p}_{n}",
            ["pack", f"in/{f}", "-o", o(f"pz_{p}_{n}.uts"), "--profile", p, "--zstd", "19"])
for f, n in ok:
    for pre in ["p", "pz"]:
        for p in P3:
            u = o(f"{pre}_{p}_{n}.uts")
            if not os.path.exists(u):
                continue
            m = f"{pre}_{p}_{n}"
            run("A packed", f"infou_{m}", ["info", u])
            run("A packed", f"verify_{m}", ["budget", "--verify", u])
            for e in ["ply", "obj", "glb"]:
                run("A packed", f"unp_{e}_{m}", ["unpack", u, "-o", o(f"u_{m}.{e}")])
            run("A packed", f"rnd_{m}", ["render", u, "-o", o(f"r_{m}.png"), "--width", "64", "--height", "48"])

# B: subdivide options on a closed tetrahedron.
T = "in/tetra.obj"
for l in ["0", "-1", "nan", "NaN", "inf", "-inf", "1e-300", "1e-12", "1e-6", "1e-5", "1e300", "1e-320"]:
    run("B subdivide options", f"sublmax_{l}", ["subdivide", T, "-o", o("l.ply"), f"--lmax={l}"])
run("B subdivide options", "loop_tiny", ["subdivide", T, "-o", o("l.ply"), "--lmax", "1e-6", "--scheme", "loop"])
for src in ["nonmanifold", "bowtie", "collinear", "two_same_idx"]:
    for s in ["pn", "pn-aen", "phong", "linear", "loop"]:
        run("B subdivide options", f"scheme_{src}_{s}",
            ["subdivide", f"in/{src}.obj", "-o", o("s.ply"), "--lmax", "0.05", "--scheme", s])
for label, extra in [
    ("maxtri0", ["--lmax", "0.1", "--max-triangles", "0"]), ("maxtri1", ["--max-triangles", "1"]),
    ("crease_nan", ["--crease-angle", "nan"]), ("crease_neg", ["--crease-angle=-5"]),
    ("width0", ["--width", "0", "--height", "0"]), ("width_odd", ["--width", "3", "--height", "5"]),
    ("width_huge", ["--width", "4000000000", "--height", "4000000000"]),
    ("fov0", ["--fov-deg", "0"]), ("fov180", ["--fov-deg", "180"]), ("fov_neg", ["--fov-deg", "-30"]),
    ("alpha0", ["--alpha-rad", "0"]), ("alpha_tiny", ["--alpha-rad", "1e-9"]), ("alpha_pi", ["--alpha-rad", "3.2"]),
    ("dmin0", ["--dmin-m", "0"]), ("dmin_neg", ["--dmin-m", "-1"]), ("dmin_tiny", ["--dmin-m", "1e-6"]),
    ("fov_and_beta", ["--fov-deg", "40", "--beta-rad", "0.7"]),
    ("alpha_and_from", ["--alpha-rad", "0.001", "--alpha-from", "corner"]),
    ("lmax_and_view", ["--lmax", "0.1", "--dmin-m", "3"]),
]:
    run("B subdivide options", f"sub_{label}", ["subdivide", T, "-o", o("l.ply")] + extra)
run("B subdivide options", "nm_refuse", ["subdivide", "in/nonmanifold.obj", "-o", o("l.ply"), "--non-manifold", "refuse"])
for label, out in [("missing_dir", os.path.join(ROOT, "nope/x/l.ply")), ("ext_xyz", o("l.xyz")),
                   ("ext_stl", o("l.stl")), ("ext_gltf", o("l.gltf")), ("ext_uts", o("l.uts")), ("dir", O)]:
    run("B subdivide options", f"out_{label}", ["subdivide", T, "-o", out, "--lmax", "0.1"])
with open(T, "rb") as src, open(o("self.obj"), "wb") as dst:
    dst.write(src.read())
run("B subdivide options", "out_is_in", ["subdivide", o("self.obj"), "-o", o("self.obj"), "--lmax", "0.1"])
run("B subdivide options", "stdin", ["subdivide", "-", "-o", o("l.ply"), "--lmax", "0.1"], stdin=os.path.join(ROOT, T))
run("B subdivide options", "in_dir", ["subdivide", "in", "-o", o("l.ply"), "--lmax", "0.1"])
run("B subdivide options", "in_missing", ["subdivide", "in/none.obj", "-o", o("l.ply")])
for name, text in [("vbad", "width_px = -3\n"), ("vbad2", "bogus = 3\n"), ("vbad3", "fov_deg = 40.0\nbeta_rad = 0.5\n")]:
    open(os.path.join(ROOT, name + ".toml"), "w").write(text)
    run("B subdivide options", f"view_{name}", ["subdivide", T, "-o", o("l.ply"), "--view", name + ".toml"])
run("B subdivide options", "view_missing", ["subdivide", T, "-o", o("l.ply"), "--view", "none.toml"])

# C: pack options on the subdivided tetrahedron.
setup(["subdivide", T, "-o", o("tetra_s.ply"), "--lmax", "0.02"])
S = o("tetra_s.ply")
for p in P3:
    for m in ["0", "1", "2", "-1", "nan", "inf", "1e9", "1e15", "65535", "0.5", "3.7", "100000"]:
        run("C pack options", f"m_{p}_{m}", ["pack", S, "-o", o("m.uts"), "--profile", p, f"--m={m}"])
    for z in ["0", "1", "22", "23", "99", "-5"]:
        run("C pack options", f"zstd_{p}_{z}", ["pack", S, "-o", o("z.uts"), "--profile", p, f"--zstd={z}"])
    for bt in ["0", "1", "2", "3", "65535", "65536", "4294967295"]:
        run("C pack options", f"bt_{p}_{bt}", ["pack", S, "-o", o("b.uts"), "--profile", p, f"--block-triangles={bt}"])
        run("C pack options", f"btz_{p}_{bt}",
            ["pack", S, "-o", o("b.uts"), "--profile", p, f"--block-triangles={bt}", "--zstd", "19"])
    for l in ["0", "-1", "nan", "inf", "1e-12", "1e-9", "1e-6", "1e-3", "1e3", "1e9", "1e30"]:
        run("C pack options", f"lmax_{p}_{l}", ["pack", S, "-o", o("l.uts"), "--profile", p, f"--lmax={l}"])
run("C pack options", "stdout", ["pack", S, "-o", "-"])
run("C pack options", "stdin", ["pack", "-", "-o", o("x.uts")], stdin=S)
run("C pack options", "out_missing_dir", ["pack", S, "-o", os.path.join(ROOT, "nope/x.uts")])
with open(S, "rb") as src, open(o("selfp.ply"), "wb") as dst:
    dst.write(src.read())
run("C pack options", "out_is_in", ["pack", o("selfp.ply"), "-o", o("selfp.ply")])
run("C pack options", "in_dir", ["pack", "in", "-o", o("x.uts")])

# D: render options.
setup(["pack", S, "-o", o("t.uts")])
setup(["pack", S, "-o", o("tz.uts"), "--zstd", "19", "--profile", "compact2"])
U = o("t.uts")
R = ["render", U, "-o", o("r.png")]
WH = ["--width", "64", "--height", "48"]
for w, h in [("0", "48"), ("64", "0"), ("1", "1"), ("3", "5"), ("65536", "2"), ("100000", "100000"),
             ("65536", "65536"), ("2", "2")]:
    run("D render options", f"size_{w}x{h}", R + ["--width", w, "--height", h])
for f in ["0", "-10", "180", "179.9", "1e-9", "nan", "inf", "360"]:
    run("D render options", f"fov_{f}", R + WH + [f"--fov={f}"])
for label, extra in [
    ("eye_eq_look", ["--eye", "0,0,0", "--look-at", "0,0,0"]),
    ("up_parallel", ["--eye", "0,5,0", "--look-at", "0,0,0", "--up", "0,1,0"]),
    ("up_zero", ["--up", "0,0,0"]),
    ("eye_inside", ["--eye", "0.2,0.2,0.2", "--look-at", "1,1,1", "--culling", "none"]),
    ("eye_1e12", ["--eye", "1e12,0,0", "--look-at", "0,0,0"]),
    ("eye_1e300", ["--eye", "1e300,0,0", "--look-at", "0,0,0"]),
    ("eye_nan", ["--eye", "nan,0,0", "--look-at", "0,0,0"]),
    ("eye_2d", ["--eye", "1,2", "--look-at", "0,0,0"]),
    ("look_only", ["--look-at", "0,0,0"]), ("eye_only", ["--eye", "3,3,3"]),
]:
    run("D render options", label, R + WH + extra)
for n in ["0", "-1", "1e-30", "1e30", "nan", "1000"]:
    run("D render options", f"near_{n}", R + WH + [f"--near={n}"])
for s in ["0", "2", "4", "16", "64"]:
    run("D render options", f"ss_{s}", R + WH + ["--supersample", s])
for d in ["0", "16", "17", "255"]:
    run("D render options", f"depth_{d}", R + WH + ["--max-depth", d])
for m in ["paper", "exact", "reference"]:
    run("D render options", f"method_{m}",
        R + WH + ["--method", m, "--against-reference", "--depth", o("d.png"), "--normals", o("n.png")])
    run("D render options", f"methodz_{m}", ["render", o("tz.uts"), "-o", o("r.png")] + WH + ["--method", m, "--against-reference"])
run("D render options", "stdin", ["render", "-", "-o", o("r.png")] + WH, stdin=U)
run("D render options", "stdin_mesh", ["render", "-", "-o", o("r.png")] + WH, stdin=os.path.join(ROOT, T))
run("D render options", "stdin_reference", ["render", "-", "-o", o("r.png"), "--against-reference"] + WH, stdin=U)
run("D render options", "stdin_empty", ["render", "-", "-o", o("r.png")] + WH)
run("D render options", "out_missing_dir", ["render", U, "-o", os.path.join(ROOT, "nope/r.png")] + WH)
with open(U, "rb") as src, open(o("tcopy.uts"), "wb") as dst:
    dst.write(src.read())
run("D render options", "out_is_in", ["render", o("tcopy.uts"), "-o", o("tcopy.uts")] + WH)
run("D render options", "depth_is_out", R + ["--depth", o("r.png")] + WH)
for name, text in [("cam1", "eye=[1,1]\n"), ("cam2", "width = 0\n"), ("cam3", "fov = -3.0\n"),
                   ("cam4", "eye=[0,0,0]\nlook_at=[0,0,0]\n"), ("cam5", "zoom = 3\n")]:
    open(os.path.join(ROOT, name + ".toml"), "w").write(text)
    run("D render options", f"camera_{name}", R + ["--camera", name + ".toml"])

# E: packed files damaged and edited (CRCs recomputed), through 8 commands.
os.makedirs(os.path.join(ROOT, "uts"), exist_ok=True)
for name, extra in [("paper", ["--profile", "paper"]), ("compact", ["--profile", "compact"]),
                    ("compact2", ["--profile", "compact2"]), ("paperz", ["--profile", "paper", "--zstd", "19"]),
                    ("compact2z", ["--profile", "compact2", "--zstd", "19"])]:
    setup(["pack", S, "-o", os.path.join(ROOT, "uts", f"base_{name}.uts"), "--block-triangles", "512"] + extra)
py("mutate_uts.py")
corpus = sorted(os.listdir(os.path.join(ROOT, "uts", "m")))
for f in corpus:
    u = os.path.join(ROOT, "uts", "m", f)
    n = f[:-4]
    run("E packed files", f"{n}_info", ["info", u])
    run("E packed files", f"{n}_verify", ["budget", "--verify", u])
    run("E packed files", f"{n}_unpack", ["unpack", u, "-o", o("mu.ply")])
    run("E packed files", f"{n}_unpack_stdin", ["unpack", "-", "-o", o("mu.obj")], stdin=u)
    run("E packed files", f"{n}_render", ["render", u, "-o", o("mr.png")] + WH)
    run("E packed files", f"{n}_render_stdin", ["render", "-", "-o", o("mr.png")] + WH, stdin=u)
    run("E packed files", f"{n}_measure", ["cost", "--measure", u] + WH)
    run("E packed files", f"{n}_simulate", ["cost", "--simulate", u, "--no-table2"] + WH)

# F: the wrong kind of file for a command.
B = os.path.join(ROOT, "uts", "base_compact.uts")
for label, args in [
    ("subdivide_uts", ["subdivide", B, "-o", o("x.ply"), "--lmax", "0.1"]),
    ("pack_uts", ["pack", B, "-o", o("x.uts")]), ("budget_uts", ["budget", B]),
    ("unpack_obj", ["unpack", T, "-o", o("x.ply")]), ("verify_obj", ["budget", "--verify", T]),
    ("measure_obj", ["cost", "--measure", T]), ("simulate_obj", ["cost", "--simulate", T, "--no-table2"]),
    ("unpack_out_stl", ["unpack", B, "-o", o("x.stl")]),
    ("unpack_out_missing_dir", ["unpack", B, "-o", os.path.join(ROOT, "nope/x.ply")]),
]:
    run("F wrong kind", label, args)
for p in P3:
    for e in ["ply", "obj", "glb"]:
        run("F wrong kind", f"roundtrip_{p}_{e}", ["unpack", os.path.join(ROOT, "uts", f"base_{p}.uts"), "-o", o(f"rt_{p}.{e}")])
        run("F wrong kind", f"roundtrip_info_{p}_{e}", ["info", o(f"rt_{p}.{e}")])

# G: budget and cost options.
for f, n in ok:
    run("G budget cost", f"budget_{n}", ["budget", f"in/{f}"])
for label, args in [
    ("budget", ["budget"]), ("strict_alone", ["budget", "--strict"]),
    ("verify_missing", ["budget", "--verify", "none.uts"]),
    ("verify_strict_paper", ["budget", "--verify", os.path.join(ROOT, "uts", "base_paper.uts"), "--strict"]),
    ("mesh_and_verify", ["budget", T, "--verify", B]), ("tables_m0", ["budget", "--m", "0"]),
    ("m1", ["budget", T, "--m", "1"]), ("m1e300", ["budget", T, "--m", "1e300"]),
    ("dmin_1e9", ["budget", T, "--dmin-m", "1e9"]), ("dmin_2e9", ["budget", T, "--dmin-m", "2e9"]),
    ("cost_all", ["cost", "--scene", "all"]), ("cost_ideal", ["cost", "--scene", "ideal"]),
    ("cost_cruiser", ["cost", "--scene", "cruiser"]), ("cost_office", ["cost", "--scene", "office"]),
    ("triangles0", ["cost", "--triangles", "0"]), ("triangles1e300", ["cost", "--triangles", "1e300"]),
    ("rays0", ["cost", "--rays", "0"]), ("ss3", ["cost", "--supersample", "3"]),
    ("ss4^15", ["cost", "--supersample", "1073741824"]), ("levels60", ["cost", "--max-levels", "60"]),
    ("measure_16384", ["cost", "--measure", B, "--width", "16384", "--height", "16384"]),
    ("units0", ["cost", "--simulate", B, "--units", "0", "--no-table2"] + WH),
    ("lanes0", ["cost", "--simulate", B, "--lanes", "0", "--no-table2"] + WH),
    ("lanes_max", ["cost", "--simulate", B, "--lanes", "4294967295", "--no-table2"] + WH),
    ("bus0", ["cost", "--simulate", B, "--bus-bits-per-clock", "0", "--no-table2"] + WH),
    ("clock0", ["cost", "--simulate", B, "--clock-mhz", "0", "--no-table2"] + WH),
    ("simulate_table2", ["cost", "--simulate", B] + WH),
    ("distance0", ["cost", "--measure", B, "--distance-m", "0"] + WH),
    ("dir0", ["cost", "--measure", B, "--dir", "0,0,0"] + WH),
    ("trav_neg", ["cost", "--trav-per-tri", "-1"]), ("tri_per_ray_nan", ["cost", "--tri-per-ray", "nan"]),
    ("measure_and_simulate", ["cost", "--measure", B, "--simulate", B] + WH),
]:
    run("G budget cost", label, args)

# H: larger strange meshes (ROOT/in2) through every stage.
for f in sorted(os.listdir(os.path.join(ROOT, "in2"))):
    n = f[:-4]
    src = f"in2/{f}"
    run("H large strange meshes", f"info_{n}", ["info", src])
    run("H large strange meshes", f"sub_{n}", ["subdivide", src, "-o", o(f"s2_{n}.ply"), "--lmax", "0.05"])
    for p in P3:
        run("H large strange meshes", f"pack_{p}_{n}", ["pack", src, "-o", o(f"p2_{p}_{n}.uts"), "--profile", p])
        run("H large strange meshes", f"packz_{p}_{n}",
            ["pack", src, "-o", o(f"p2z_{p}_{n}.uts"), "--profile", p, "--zstd", "19"])
    if os.path.exists(o(f"s2_{n}.ply")):
        run("H large strange meshes", f"pack_subdivided_{n}",
            ["pack", o(f"s2_{n}.ply"), "-o", o(f"ps2_{n}.uts"), "--profile", "compact2"])
    run("H large strange meshes", f"render_{n}", ["render", o(f"p2_compact2_{n}.uts"), "-o", o("r.png")] + WH)
    run("H large strange meshes", f"unpack_{n}", ["unpack", o(f"p2z_compact2_{n}.uts"), "-o", o("u.glb")])

# I: scene files, GLB containers, big-endian triangle strips.
sc = os.path.join(ROOT, "sc")
os.makedirs(sc, exist_ok=True)
with open(os.path.join(ROOT, T), "rb") as src, open(os.path.join(sc, "tetra.obj"), "wb") as dst:
    dst.write(src.read())
VIEW = '[view]\nalpha_rad = 0.001\nnear_m = 0.05\n[[object]]\nname = "t"\n'
for name, body in [
    ("ok", 'mesh = "tetra.obj"\noutput = "out/t.ply"\nnearest_m = 2.0\n'),
    ("nearest0", 'mesh = "tetra.obj"\noutput = "out/t.ply"\nnearest_m = 0.0\n'),
    ("nearest_neg", 'mesh = "tetra.obj"\noutput = "out/t.ply"\nnearest_m = -1.0\n'),
    ("no_distance", 'mesh = "tetra.obj"\noutput = "out/t.ply"\n'),
    ("missing_mesh", 'mesh = "missing.obj"\noutput = "out/t.ply"\nnearest_m = 2.0\n'),
    ("empty_path", 'mesh = "tetra.obj"\noutput = "out/t.ply"\ncamera_path = []\n'),
    ("far_position", 'mesh = "tetra.obj"\noutput = "out/a.ply"\nposition = [1e300, 0, 0]\ncamera_path = [[0, 0, 0]]\n'),
]:
    open(os.path.join(sc, name + ".toml"), "w").write(VIEW + body)
    run("I scenes glb strips", f"scene_{name}", ["subdivide", "--scene", f"sc/{name}.toml"])
open(os.path.join(sc, "no_objects.toml"), "w").write("[view]\nalpha_rad = 0.001\n")
run("I scenes glb strips", "scene_no_objects", ["subdivide", "--scene", "sc/no_objects.toml"])
run("I scenes glb strips", "scene_is_dir", ["subdivide", "--scene", "sc"])
setup(["subdivide", T, "-o", o("t.glb"), "--lmax", "0.2"])
g = open(o("t.glb"), "rb").read()
open(o("glb_trunc.glb"), "wb").write(g[: len(g) // 2])
open(o("glb_len.glb"), "wb").write(g[:8] + (2**31).to_bytes(4, "little") + g[12:])
open(o("glb_chunk_len.glb"), "wb").write(g[:12] + (2**31 - 1).to_bytes(4, "little") + g[16:])
for name in ["t", "glb_trunc", "glb_len", "glb_chunk_len"]:
    run("I scenes glb strips", f"glb_info_{name}", ["info", o(f"{name}.glb")])
run("I scenes glb strips", "glb_pack", ["pack", o("t.glb"), "-o", o("t_glb.uts"), "--profile", "compact2", "--zstd", "19"])
import struct
head = ("ply\nformat binary_big_endian 1.0\nelement vertex 5\nproperty float x\nproperty float y\n"
        "property float z\nelement tristrips 1\nproperty list int int vertex_indices\nend_header\n").encode()
verts = b"".join(struct.pack(">3f", *v) for v in [(0, 0, 0), (1, 0, 0), (0, 1, 0), (1, 1, 0), (0, 2, 0)])
idx = [0, 1, 2, 3, 4, -1, 4, 3, 2]
for name, tail in [("strip_be", struct.pack(">i", len(idx)) + struct.pack(f">{len(idx)}i", *idx)),
                   ("strip_be_hugelist", struct.pack(">i", 2**31 - 1)),
                   ("strip_be_neglist", struct.pack(">i", -5))]:
    open(o(name + ".ply"), "wb").write(head + verts + tail)
    run("I scenes glb strips", f"{name}_info", ["info", o(name + ".ply")])
    run("I scenes glb strips", f"{name}_subdivide", ["subdivide", o(name + ".ply"), "-o", o("x.ply"), "--lmax", "0.1"])
run("I scenes glb strips", "demo", ["demo", "-o", o("demo")])
run("I scenes glb strips", "demo_onto_file", ["demo", "-o", os.path.join(ROOT, T)])

RESULTS.close()
for g in sorted(SUMMARY):
    print(g + ": " + ", ".join(f"{k}: {v}" for k, v in sorted(SUMMARY[g].items())))
