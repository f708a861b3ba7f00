"""Damaged and edited .uts files for docs/robustness.md: truncations, header, block and
end-record fields changed with their CRCs recomputed, footer edits, empty and zero
files, a zstd frame of zeros. Reads ROOT/uts/base_{paper,compact,compact2,paperz,compact2z}.uts
(made by run_cases.py), writes ROOT/uts/m/*.uts.

Usage: python mutate_uts.py [ROOT]   (default /tmp/redteam)
"""
import struct, zlib, os, sys
ROOT = sys.argv[1] if len(sys.argv) > 1 else "/tmp/redteam"
D = os.path.join(ROOT, "uts", "m"); os.makedirs(D, exist_ok=True)
def w(name, b): open(f"{D}/{name}.uts","wb").write(b)
def hdr_fix(b):
    b = bytearray(b); b[124:128] = struct.pack("<I", zlib.crc32(bytes(b[:124]))); return bytes(b)
def setf(b, off, fmt, val, fix=True):
    b = bytearray(b); b[off:off+struct.calcsize(fmt)] = struct.pack("<"+fmt, val); b = bytes(b)
    return hdr_fix(b) if fix and off < 124 else b
def blk_fix(b, off):
    # record at off: 48-byte header, crc at 44 over 0..44 + payload
    b = bytearray(b); pl = struct.unpack_from("<I", b, off+4)[0]
    crc = zlib.crc32(bytes(b[off:off+44]) + bytes(b[off+48:off+48+pl]))
    b[off+44:off+48] = struct.pack("<I", crc); return bytes(b)
def end_info(b):
    end = struct.unpack_from("<Q", b, len(b)-12)[0]
    nb = struct.unpack_from("<I", b, end+4)[0]
    return end, nb
def end_fix(b):
    end, nb = end_info(b); b = bytearray(b)
    crcpos = end + 24 + 16*nb
    b[crcpos:crcpos+4] = struct.pack("<I", zlib.crc32(bytes(b[end:crcpos]))); return bytes(b)
w("empty", b""); w("zeros128", bytes(128)); w("zeros1m", bytes(1<<20)); w("magic_only", b"UTSF")
for prof in ["paper","compact","compact2"]:
    B = open(f"{ROOT}/uts/base_{prof}.uts","rb").read()
    n = len(B); end, nb = end_info(B)
    for cut in [4, 64, 127, 128, 129, 176, 200, end//2, end, end+10, n-12, n-8, n-1]:
        w(f"{prof}_trunc{cut}", B[:cut])
    w(f"{prof}_trail1", B + b"\0"); w(f"{prof}_trailutse", B + B[-12:])
    w(f"{prof}_hdronly", B[:128])
    # header edits with CRC recomputed
    for v in [0,1,2,3,4,0xFFFF]: w(f"{prof}_ver{v}", setf(B,4,"H",v))
    for p in [0,1,2,3,255]: w(f"{prof}_prof{p}", setf(B,6,"B",p))
    for t in [1,2,3,255]: w(f"{prof}_transp{t}", setf(B,7,"B",t))
    for nv in [0,1,2,30,31,32,64,255]: w(f"{prof}_nvert{nv}", setf(B,8,"B",nv))
    for pw in [0,1,2,16,17,255]: w(f"{prof}_pow{pw}", setf(B,9,"B",pw))
    for mb in [0,1,100,65535,65536,0xFFFFFFFF]: w(f"{prof}_maxbt{mb}", setf(B,10,"I",mb))
    for hv in [0,1,2]: w(f"{prof}_hasview{hv}", setf(B,14,"B",hv))
    w(f"{prof}_res15", setf(B,15,"B",1)); w(f"{prof}_res104", setf(B,104,"B",1))
    for nm,val in [("nan",float('nan')),("inf",float('inf')),("big",1e308),("neg",-1e300),("tiny",1e-310)]:
        w(f"{prof}_origin_{nm}", setf(B,16,"d",val))
        for off,f in [(40,"dl"),(48,"lmax"),(56,"m"),(64,"lts"),(72,"alpha"),(80,"dmin"),(96,"frame")]:
            w(f"{prof}_{f}_{nm}", setf(B,off,"d",val))
    for off,f in [(40,"dl"),(48,"lmax"),(56,"m"),(64,"lts")]:
        w(f"{prof}_{f}_zero", setf(B,off,"d",0.0)); w(f"{prof}_{f}_m1", setf(B,off,"d",-1.0))
    w(f"{prof}_dl_x1000", setf(B,40,"d",struct.unpack_from("<d",B,40)[0]*1000))
    w(f"{prof}_dl_div1000", setf(B,40,"d",struct.unpack_from("<d",B,40)[0]/1000))
    w(f"{prof}_scrw0", setf(B,88,"I",0)); w(f"{prof}_scrw_big", setf(B,88,"I",0xFFFFFFFF))
    w(f"{prof}_hdrcrc_bad", setf(B,124,"I",0, fix=False))
    # first block header edits with block CRC recomputed
    o=128
    def bset(off, fmt, val):
        b = bytearray(B); b[o+off:o+off+struct.calcsize(fmt)] = struct.pack("<"+fmt, val); return blk_fix(bytes(b), o)
    for tc in [0,1,65535]: w(f"{prof}_btc{tc}", bset(2,"H",tc))
    for pb in [0,1,0x7FFFFFFF,0xFFFFFFFF]: w(f"{prof}_bpl{pb}", bset(4,"I",pb))
    for k in [1,3,0x80,0xFF]: w(f"{prof}_bkind{k}", bset(1,"B",k))
    w(f"{prof}_btag", bset(0,"B",0x45))
    w(f"{prof}_bbmin_neg", bset(8,"i",-1)); w(f"{prof}_bbmax_huge", bset(20,"i",0x7FFFFFFF)); w(f"{prof}_bbmin_gt", bset(8,"i",0x7FFFFFF0))
    w(f"{prof}_cone_zero", bset(32,"6s",bytes(6)))
    w(f"{prof}_cone_cos_big", bset(38,"h",-32768))
    for fo,fn in [(40,"wstrip"),(41,"wbase"),(42,"wresid"),(43,"windex")]:
        for val in [0,1,16,17,31,32,255]: w(f"{prof}_{fn}{val}", bset(fo,"B",val))
    # payload bit flips with CRC recomputed
    pl = struct.unpack_from("<I",B,o+4)[0]
    for i,pos in enumerate([0,1,pl//2,pl-1]):
        b = bytearray(B); b[o+48+pos] ^= 0xFF; w(f"{prof}_payflip{i}", blk_fix(bytes(b), o))
        b = bytearray(B); b[o+48+pos] ^= 0x01; w(f"{prof}_payflipb{i}", blk_fix(bytes(b), o))
    # end record edits
    def eset(off, fmt, val, fix=True):
        b = bytearray(B); b[end+off:end+off+struct.calcsize(fmt)] = struct.pack("<"+fmt, val); b=bytes(b)
        return end_fix(b) if fix else b
    for bc in [0, nb-1, nb+1, 0xFFFFFFFF]: w(f"{prof}_ebc{bc}", eset(4,"I",bc))
    for tc in [0, 1, 2**63, 2**64-1]: w(f"{prof}_etc{tc}", eset(8,"Q",tc))
    w(f"{prof}_eesc", eset(16,"Q",12345))
    w(f"{prof}_eoff0_0", eset(24,"Q",0)); w(f"{prof}_eoff0_huge", eset(24,"Q",2**63))
    if nb>1:
        w(f"{prof}_eoff1_dec", eset(40,"Q",128)); w(f"{prof}_eoff1_huge", eset(40,"Q",2**64-1))
        w(f"{prof}_efirst1", eset(48,"Q",2**62))
    w(f"{prof}_eres", eset(1,"B",1))
    w(f"{prof}_ecrc_bad", eset(24+16*nb,"I",0,fix=False))
    for eo in [0, 128, end-1, end+1, n, 2**63, 2**64-1]:
        b = bytearray(B); b[n-12:n-4] = struct.pack("<Q", eo); w(f"{prof}_foot{eo}", bytes(b))
    b = bytearray(B); b[n-4:] = b"XXXX"; w(f"{prof}_footmagic", bytes(b))
    # block count huge with index consistent-looking: claim nb huge but no index
    # swap two blocks
    if nb>1:
        o1 = struct.unpack_from("<Q",B,end+24+16)[0]
        o2 = struct.unpack_from("<Q",B,end+24+32)[0] if nb>2 else end
        w(f"{prof}_dupblock", B[:o2] + B[o1:o2] + B[o2:])  # block repeated, index unchanged
        w(f"{prof}_dropblock", B[:o1] + B[o2:])
# zstd: header edits and truncations, and decompressed-content edits
import subprocess
for prof in ["paperz","compact2z"]:
    B = open(f"{ROOT}/uts/base_{prof}.uts","rb").read(); n=len(B)
    for cut in [128, 132, n//2, n-1]: w(f"{prof}_trunc{cut}", B[:cut])
    for t in [0,1,2,3]: w(f"{prof}_transp{t}", setf(B,7,"B",t))
    for v in [1,2,3]: w(f"{prof}_ver{v}", setf(B,4,"H",v))
    w(f"{prof}_trail1", B+b"\0")
    b = bytearray(B); b[n//2] ^= 0xFF; w(f"{prof}_flip", bytes(b))
    b = bytearray(B); b[140] ^= 0xFF; w(f"{prof}_flip140", bytes(b))
# zstd frame declaring a huge content size (zstd bomb of zeros)
B = open(ROOT + "/uts/base_compact.uts","rb").read()
h = setf(B[:128],7,"B",1)
bomb = subprocess.run(["zstd","-19","-c","--no-check"], input=bytes(1<<27), capture_output=True).stdout
w("zstd_bomb_zeros", h+bomb)
# a valid block stream compressed with the zstd transport but with 1 GB of zeros appended
