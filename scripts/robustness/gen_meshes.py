"""Writes the strange-but-valid and malformed meshes of docs/robustness.md into ROOT/in and ROOT/in2.

Usage: python gen_meshes.py [ROOT]   (default /tmp/redteam)
"""
import struct, os, math
import os, sys
ROOT = sys.argv[1] if len(sys.argv) > 1 else "/tmp/redteam"
D = os.path.join(ROOT, "in"); os.makedirs(D, exist_ok=True)
def obj(name, verts, faces, extra=""):
    with open(f"{D}/{name}.obj","w") as f:
        for v in verts: f.write("v %r %r %r\n" % tuple(v))
        f.write(extra)
        for t in faces: f.write("f " + " ".join(str(i) for i in t) + "\n")
tri = [(0,0,0),(1,0,0),(0,1,0)]
obj("zero_tris", tri, [])
obj("empty", [], [])
obj("one_tri", tri, [(1,2,3)])
obj("all_equal", [(1,1,1)]*3, [(1,2,3)])
obj("collinear", [(0,0,0),(1,0,0),(2,0,0)], [(1,2,3)])
obj("dup_tris", tri, [(1,2,3),(1,2,3),(1,2,3)])
obj("two_same_idx", tri, [(1,1,2),(1,2,3)])
obj("two_same_only", tri, [(1,1,2)])
obj("unref", tri+[(5,5,5),(7,7,7)], [(1,2,3)])
obj("oor_idx", tri, [(1,2,9)])
obj("zero_idx", tri, [(0,1,2)])
obj("neg_idx", tri, [(-3,-2,-1)])
obj("neg_oor", tri, [(-3,-2,-9)])
obj("quad", [(0,0,0),(1,0,0),(1,1,0),(0,1,0)], [(1,2,3,4)])
obj("ngon8", [(math.cos(i*math.pi/4), math.sin(i*math.pi/4),0) for i in range(8)], [tuple(range(1,9))])
obj("nonconvex", [(0,0,0),(2,0,0),(2,2,0),(1,0.5,0),(0,2,0)], [(1,2,3,4,5)])
obj("face2", tri, [(1,2)])
obj("face1", tri, [(1,)])
with open(f"{D}/nan.obj","w") as f: f.write("v nan 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
with open(f"{D}/inf.obj","w") as f: f.write("v inf 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
with open(f"{D}/ninf.obj","w") as f: f.write("v -inf 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
obj("big1e38", [(0,0,0),(1e38,0,0),(0,1e38,0)], [(1,2,3)])
obj("big3e38", [(-3e38,0,0),(3e38,0,0),(0,3e38,0)], [(1,2,3)])
obj("tiny1e-30", [(0,0,0),(1e-30,0,0),(0,1e-30,0)], [(1,2,3)])
obj("denorm", [(0,0,0),(1e-40,0,0),(0,1e-40,0)], [(1,2,3)])
obj("huge1e30", [(0,0,0),(1e30,0,0),(0,1e30,0)], [(1,2,3)])
# far from origin with tiny features
o=1e7
obj("far1e7", [(o,o,o),(o+1e-3,o,o),(o,o+1e-3,o)], [(1,2,3)])
obj("far1e7_1m", [(o,o,o),(o+1,o,o),(o,o+1,o)], [(1,2,3)])
# non-manifold: 3 triangles on one edge
obj("nonmanifold", [(0,0,0),(1,0,0),(0.5,1,0),(0.5,-1,0),(0.5,0,1)], [(1,2,3),(2,1,4),(1,2,5)])
# bowtie: two triangles sharing one vertex only
obj("bowtie", [(0,0,0),(1,1,0),(1,-1,0),(-1,1,0),(-1,-1,0)], [(1,2,3),(1,4,5)])
# inconsistent orientation
obj("flipped", [(0,0,0),(1,0,0),(0,1,0),(1,1,0)], [(1,2,3),(2,3,4)])
# many disconnected pieces
vs=[];fs=[]
for i in range(2000):
    x=(i%50)*2.0; y=(i//50)*2.0
    b=len(vs); vs += [(x,y,0),(x+1,y,0),(x,y+1,0)]; fs.append((b+1,b+2,b+3))
obj("pieces2000", vs, fs)
# long thin sliver
obj("sliver", [(0,0,0),(1000,0,0),(500,1e-6,0)], [(1,2,3)])
obj("sliver2", [(0,0,0),(1,0,0),(0.5,1e-9,0)], [(1,2,3)])
# a proper closed tetra
obj("tetra", [(0,0,0),(1,0,0),(0,1,0),(0,0,1)], [(1,3,2),(1,2,4),(2,3,4),(1,4,3)])
# sliver with needle angle near 180 and one huge
obj("mixed_scale", [(0,0,0),(1,0,0),(0,1,0),(1e6,1e6,1e6),(1e6+1e-6,1e6,1e6),(1e6,1e6+1e-6,1e6)], [(1,2,3),(4,5,6)])
# PLY cases
def ply_bin(name, verts, faces, fmt="binary_little_endian", faceprop="list uchar int vertex_indices", elemname="face"):
    e = "<" if "little" in fmt else ">"
    h = f"ply\nformat {fmt} 1.0\nelement vertex {len(verts)}\nproperty float x\nproperty float y\nproperty float z\nelement {elemname} {len(faces)}\nproperty {faceprop}\nend_header\n"
    b = h.encode()
    for v in verts: b += struct.pack(e+"3f", *v)
    for f in faces:
        if elemname=="face":
            b += struct.pack(e+"B", len(f)) + struct.pack(e+"%di"%len(f), *f)
        else:
            b += struct.pack(e+"i", len(f)) + struct.pack(e+"%di"%len(f), *f)
    open(f"{D}/{name}.ply","wb").write(b)
ply_bin("ply_le", tri, [(0,1,2)])
ply_bin("ply_be", tri, [(0,1,2)], fmt="binary_big_endian")
ply_bin("ply_neg", tri, [(0,1,-1)])
ply_bin("ply_oor", tri, [(0,1,3)])
ply_bin("ply_zero_faces", tri, [])
ply_bin("ply_face0", tri, [()])
ply_bin("ply_face2", tri, [(0,1)])
ply_bin("ply_nan", [(float('nan'),0,0),(1,0,0),(0,1,0)], [(0,1,2)])
ply_bin("ply_inf", [(float('inf'),0,0),(1,0,0),(0,1,0)], [(0,1,2)])
ply_bin("ply_strip", [(0,0,0),(1,0,0),(0,1,0),(1,1,0),(0,2,0)], [(0,1,2,3,4,-1,0,1,2)], faceprop="list int int vertex_indices", elemname="tristrips")
ply_bin("ply_strip_short", tri, [(0,1)], faceprop="list int int vertex_indices", elemname="tristrips")
ply_bin("ply_strip_allneg", tri, [(-1,-1,-1,-1)], faceprop="list int int vertex_indices", elemname="tristrips")
ply_bin("ply_strip_oor", tri, [(0,1,5)], faceprop="list int int vertex_indices", elemname="tristrips")
ply_bin("ply_strip_neg2", tri, [(0,1,-2)], faceprop="list int int vertex_indices", elemname="tristrips")
with open(f"{D}/ply_ascii.ply","w") as f:
    f.write("ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n")
with open(f"{D}/ply_ascii_nan.ply","w") as f:
    f.write("ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\nnan 0 0\n1 0 0\n0 1 0\n3 0 1 2\n")
with open(f"{D}/ply_ascii_big.ply","w") as f:
    f.write("ply\nformat ascii 1.0\nelement vertex 3\nproperty double x\nproperty double y\nproperty double z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n1e300 0 0\n1 0 0\n0 1 0\n3 0 1 2\n")
with open(f"{D}/ply_ascii_quad.ply","w") as f:
    f.write("ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n4 0 1 2 3\n")
with open(f"{D}/ply_ascii_uint_huge.ply","w") as f:
    f.write("ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar uint vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 4294967295\n")
with open(f"{D}/ply_list255.ply","w") as f:
    f.write("ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n255 " + " ".join(["0 1 2"]*85) + "\n")
# STL
def stl_bin(name, tris, n=None):
    b = b"\0"*80 + struct.pack("<I", len(tris) if n is None else n)
    for t in tris:
        b += struct.pack("<3f",0,0,0)
        for v in t: b += struct.pack("<3f",*v)
        b += b"\0\0"
    open(f"{D}/{name}.stl","wb").write(b)
stl_bin("stl_one", [tri])
stl_bin("stl_zero", [])
stl_bin("stl_nan", [[(float('nan'),0,0),(1,0,0),(0,1,0)]])
stl_bin("stl_degen", [[(1,1,1)]*3])
stl_bin("stl_count_big", [tri], n=0xFFFFFFFF)
with open(f"{D}/stl_ascii.stl","w") as f:
    f.write("solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\nendloop\nendfacet\nendsolid x\n")
with open(f"{D}/stl_ascii_empty.stl","w") as f:
    f.write("solid x\nendsolid x\n")
with open(f"{D}/stl_ascii_4v.stl","w") as f:
    f.write("solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\nvertex 1 1 0\nendloop\nendfacet\nendsolid x\n")
# glTF minimal
import json, base64
def gltf(name, verts, idx, idx_count=None, mode=None, pos_count=None):
    vb = b"".join(struct.pack("<3f",*v) for v in verts)
    ib = b"".join(struct.pack("<I",i) for i in idx)
    buf = vb+ib
    mn = [min(v[i] for v in verts) for i in range(3)] if verts else [0,0,0]
    mx = [max(v[i] for v in verts) for i in range(3)] if verts else [0,0,0]
    prim = {"attributes":{"POSITION":0},"indices":1}
    if mode is not None: prim["mode"]=mode
    doc = {"asset":{"version":"2.0"},"scenes":[{"nodes":[0]}],"scene":0,"nodes":[{"mesh":0}],
      "meshes":[{"primitives":[prim]}],
      "buffers":[{"byteLength":len(buf),"uri":"data:application/octet-stream;base64,"+base64.b64encode(buf).decode()}],
      "bufferViews":[{"buffer":0,"byteOffset":0,"byteLength":max(len(vb),1)},{"buffer":0,"byteOffset":len(vb),"byteLength":max(len(ib),1)}],
      "accessors":[{"bufferView":0,"componentType":5126,"count":len(verts) if pos_count is None else pos_count,"type":"VEC3","min":mn,"max":mx},
                   {"bufferView":1,"componentType":5125,"count":len(idx) if idx_count is None else idx_count,"type":"SCALAR"}]}
    open(f"{D}/{name}.gltf","w").write(json.dumps(doc))
gltf("gltf_one", tri, [0,1,2])
gltf("gltf_oor", tri, [0,1,7])
gltf("gltf_idx4", tri, [0,1,2,0])
gltf("gltf_strip", [(0,0,0),(1,0,0),(0,1,0),(1,1,0)], [0,1,2,3], mode=5)
gltf("gltf_fan", [(0,0,0),(1,0,0),(1,1,0),(0,1,0)], [0,1,2,3], mode=6)
gltf("gltf_points", tri, [0,1,2], mode=0)
gltf("gltf_lines", tri, [0,1,2,0], mode=1)
gltf("gltf_nan", [(float('nan'),0,0),(1,0,0),(0,1,0)], [0,1,2])
gltf("gltf_idx_overcount", tri, [0,1,2], idx_count=300000)
gltf("gltf_pos_overcount", tri, [0,1,2], pos_count=1000000)

# --- larger strange meshes (ROOT/in2) ---
D = os.path.join(ROOT, "in2"); os.makedirs(D, exist_ok=True)
import random
def obj(name, verts, faces):
    with open(f"{D}/{name}.obj","w") as f:
        f.write("".join("v %r %r %r\n" % tuple(v) for v in verts))
        f.write("".join("f %d %d %d\n" % (a+1,b+1,c+1) for a,b,c in faces))
# fan: 100k triangles around one vertex (valence 100k)
N=100000
vs=[(0,0,0)]+[(math.cos(2*math.pi*i/N), math.sin(2*math.pi*i/N), 0) for i in range(N)]
obj("fan100k", vs, [(0,1+i,1+(i+1)%N) for i in range(N)])
# book: 1000 triangles on one edge
vs=[(0,0,0),(1,0,0)]+[(0.5, math.cos(2*math.pi*i/1000), math.sin(2*math.pi*i/1000)) for i in range(1000)]
obj("book1000", vs, [(0,1,2+i) for i in range(1000)])
# random soup 20k triangles in unit cube
random.seed(1)
vs=[(random.random(),random.random(),random.random()) for _ in range(60000)]
obj("soup20k", vs, [(3*i,3*i+1,3*i+2) for i in range(20000)])
# random indices over 1000 vertices (heavily non-manifold)
vs=[(random.random(),random.random(),random.random()) for _ in range(1000)]
obj("randidx20k", vs, [tuple(random.sample(range(1000),3)) for _ in range(20000)])
# grid with alternating orientation
n=100; vs=[(i/n,j/n,0) for j in range(n+1) for i in range(n+1)]; fs=[]
for j in range(n):
    for i in range(n):
        a=j*(n+1)+i; b=a+1; c=a+n+1; d=c+1
        t1=(a,b,d); t2=(a,d,c)
        if (i+j)%2: t1=t1[::-1]; t2=t2[::-1]
        fs += [t1,t2]
obj("grid_altorient", vs, fs)
# grid duplicated exactly (every triangle twice, one reversed) - zero-volume double-sided
obj("grid_double", vs, fs+[t[::-1] for t in fs])
# many disconnected tiny pieces 50k
vs=[];fs=[]
for i in range(50000):
    x=random.random(); y=random.random(); z=random.random(); b=len(vs)
    vs+=[(x,y,z),(x+1e-4,y,z),(x,y+1e-4,z)]; fs.append((b,b+1,b+2))
obj("pieces50k_tiny", vs, fs)
# all triangles collinear (degenerate strip) 10k
vs=[(i*1e-3,0,0) for i in range(10002)]
obj("collinear10k", vs, [(i,i+1,i+2) for i in range(10000)])
# a needle: 1e-7 wide, 1 m long fan of slivers
vs=[(0,0,0)]+[(1, 1e-7*i, 0) for i in range(1001)]
obj("needles", vs, [(0,i,i+1) for i in range(1,1001)])
# mesh far from origin: 1e5 offset, 1 m size
o=1e5; n=50; vs=[(o+i/n,o+j/n,o) for j in range(n+1) for i in range(n+1)]; fs=[]
for j in range(n):
    for i in range(n):
        a=j*(n+1)+i; b=a+1; c=a+n+1; d=c+1; fs += [(a,b,d),(a,d,c)]
obj("far1e5_grid", vs, fs)
# mesh with huge extent but small features: 1e6 extent 
obj("two_far_tris", [(0,0,0),(1,0,0),(0,1,0),(1e6,0,0),(1e6+1,0,0),(1e6,1,0)], [(0,1,2),(3,4,5)])
