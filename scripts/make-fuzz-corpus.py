#!/usr/bin/env python3
"""Writes the seed corpus of tests/fuzz/fuzz_readers.cpp into tests/fuzz/corpus/.

Each file is one selector byte followed by a mesh file: selector & 3 is the format
(0 OBJ, 1 OFF, 2 PLY, 3 STL), (selector >> 2) & 3 the Laplacian kind of the pipeline stage
(0 cotan, 1 intrinsic, 2 plain, 3 graph). ASCII '0'..'3' select OBJ..STL with cotan.
Every file stays below 2 KB. Deterministic: rerunning rewrites identical files.
Usage: scripts/make-fuzz-corpus.py [OUTDIR]
"""
import math
import os
import struct
import sys

OBJ, OFF, PLY, STL = 0, 1, 2, 3
COTAN, INTRINSIC, PLAIN, GRAPH = 0, 1, 2, 3


def sel(fmt, kind=COTAN):
    return bytes([0x30 | (kind << 2) | fmt])


# ---- meshes (outward, counter-clockwise) ------------------------------------------------
TET_V = [(1, 1, 1), (1, -1, -1), (-1, 1, -1), (-1, -1, 1)]
TET_F = [(0, 1, 2), (0, 3, 1), (0, 2, 3), (1, 3, 2)]

CUBE_V = [(x, y, z) for x in (0, 1) for y in (0, 1) for z in (0, 1)]  # index = 4x + 2y + z
CUBE_Q = [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3)]


def icosahedron():
    t = (1 + math.sqrt(5)) / 2
    v = [(-1, t, 0), (1, t, 0), (-1, -t, 0), (1, -t, 0), (0, -1, t), (0, 1, t),
         (0, -1, -t), (0, 1, -t), (t, 0, -1), (t, 0, 1), (-t, 0, -1), (-t, 0, 1)]
    f = [(0, 11, 5), (0, 5, 1), (0, 1, 7), (0, 7, 10), (0, 10, 11), (1, 5, 9), (5, 11, 4),
         (11, 10, 2), (10, 7, 6), (7, 1, 8), (3, 9, 4), (3, 4, 2), (3, 2, 6), (3, 6, 8),
         (3, 8, 9), (4, 9, 5), (2, 4, 11), (6, 2, 10), (8, 6, 7), (9, 8, 1)]
    return v, f


def torus(nu=6, nv=4, big=1.0, small=0.4):
    v, f = [], []
    for i in range(nu):
        a = 2 * math.pi * i / nu
        for j in range(nv):
            b = 2 * math.pi * j / nv
            r = big + small * math.cos(b)
            v.append((round(r * math.cos(a), 4), round(r * math.sin(a), 4), round(small * math.sin(b), 4)))
    idx = lambda i, j: (i % nu) * nv + (j % nv)
    for i in range(nu):
        for j in range(nv):
            a, b, c, d = idx(i, j), idx(i + 1, j), idx(i + 1, j + 1), idx(i, j + 1)
            f += [(a, b, c), (a, c, d)]
    return v, f


def num(x):
    return ("%.6g" % x)


# ---- writers ----------------------------------------------------------------------------
def obj(v, f, header="# eigenquad fuzz seed\n"):
    s = header + "".join("v %s %s %s\n" % tuple(map(num, p)) for p in v)
    s += "".join("f " + " ".join(str(i + 1) for i in face) + "\n" for face in f)
    return s.encode()


def off(v, f):
    s = "OFF\n%d %d 0\n" % (len(v), len(f))
    s += "".join("%s %s %s\n" % tuple(map(num, p)) for p in v)
    s += "".join("%d %s\n" % (len(face), " ".join(map(str, face))) for face in f)
    return s.encode()


def ply_header(fmt, nv, nf, vtype="float", ctype="uchar", itype="int"):
    return ("ply\nformat %s 1.0\nelement vertex %d\nproperty %s x\nproperty %s y\nproperty %s z\n"
            "element face %d\nproperty list %s %s vertex_indices\nend_header\n"
            % (fmt, nv, vtype, vtype, vtype, nf, ctype, itype)).encode()


def ply_ascii(v, f):
    body = "".join("%s %s %s\n" % tuple(map(num, p)) for p in v)
    body += "".join("%d %s\n" % (len(face), " ".join(map(str, face))) for face in f)
    return ply_header("ascii", len(v), len(f)) + body.encode()


def ply_binary(v, f, big_endian=False, vtype="float", itype="int"):
    e = ">" if big_endian else "<"
    vc = {"float": "f", "double": "d"}[vtype]
    ic = {"int": "i", "uint": "I", "short": "h", "uchar": "B"}[itype]
    name = "binary_big_endian" if big_endian else "binary_little_endian"
    out = ply_header(name, len(v), len(f), vtype, "uchar", itype)
    for p in v:
        out += struct.pack(e + vc * 3, *p)
    for face in f:
        out += struct.pack(e + "B" + ic * len(face), len(face), *face)
    return out


def normal(a, b, c):
    u = [b[i] - a[i] for i in range(3)]
    w = [c[i] - a[i] for i in range(3)]
    n = (u[1] * w[2] - u[2] * w[1], u[2] * w[0] - u[0] * w[2], u[0] * w[1] - u[1] * w[0])
    l = math.sqrt(sum(x * x for x in n)) or 1
    return tuple(x / l for x in n)


def stl_ascii(v, f):
    s = "solid seed\n"
    for face in f:
        p = [v[i] for i in face]
        s += " facet normal %s %s %s\n  outer loop\n" % tuple(map(num, normal(*p)))
        s += "".join("   vertex %s %s %s\n" % tuple(map(num, q)) for q in p)
        s += "  endloop\n endfacet\n"
    return (s + "endsolid seed\n").encode()


def stl_binary(v, f, count=None):
    out = b"eigenquad fuzz seed".ljust(80, b" ")
    out += struct.pack("<I", len(f) if count is None else count)
    for face in f:
        p = [v[i] for i in face]
        out += struct.pack("<3f", *normal(*p))
        for q in p:
            out += struct.pack("<3f", *q)
        out += b"\0\0"
    return out


def main():
    outdir = sys.argv[1] if len(sys.argv) > 1 else os.path.join(os.path.dirname(__file__), "..", "tests", "fuzz", "corpus")
    os.makedirs(outdir, exist_ok=True)
    ico_v, ico_f = icosahedron()
    tor_v, tor_f = torus()
    seeds = {
        # valid
        "tet.obj": sel(OBJ) + obj(TET_V, TET_F),
        "tet.off": sel(OFF) + off(TET_V, TET_F),
        "tet_ascii.ply": sel(PLY) + ply_ascii(TET_V, TET_F),
        "tet_le.ply": sel(PLY) + ply_binary(TET_V, TET_F),
        "tet_be_double_uchar.ply": sel(PLY) + ply_binary(TET_V, TET_F, True, "double", "uchar"),
        "tet_ascii.stl": sel(STL) + stl_ascii(TET_V, TET_F),
        "tet_binary.stl": sel(STL) + stl_binary(TET_V, TET_F),
        "tet_intrinsic.off": sel(OFF, INTRINSIC) + off(TET_V, TET_F),
        "tet_plain.obj": sel(OBJ, PLAIN) + obj(TET_V, TET_F),
        "tet_graph.ply": sel(PLY, GRAPH) + ply_binary(TET_V, TET_F),
        "icosahedron.off": sel(OFF) + off(ico_v, ico_f),
        "icosahedron_intrinsic.off": sel(OFF, INTRINSIC) + off(ico_v, ico_f),
        "cube_quads.obj": sel(OBJ) + obj(CUBE_V, CUBE_Q),
        "cube_quads_slashes.obj": sel(OBJ, GRAPH) + (
            b"o cube\nvt 0 0\nvn 0 0 1\n" + obj(CUBE_V, [], header="")
            + b"".join(b"f " + b" ".join(b"%d/1/1" % (i + 1) for i in q) + b"\n" for q in CUBE_Q[:3])
            + b"".join(b"f " + b" ".join(b"%d//1" % (i - 8) for i in q) + b"\n" for q in CUBE_Q[3:])),
        "torus_le.ply": sel(PLY) + ply_binary(tor_v, tor_f, False, "float", "short"),
        "torus.off": sel(OFF, PLAIN) + off(tor_v, tor_f),
        # broken
        "empty.obj": sel(OBJ),
        "open_tet.off": sel(OFF) + off(TET_V, TET_F[:3]),
        "truncated.off": sel(OFF) + off(TET_V, TET_F)[:40],
        "bad_index.obj": sel(OBJ) + obj(TET_V, TET_F) + b"f 1 2 9\n",
        "nan.obj": sel(OBJ) + b"v 0 0 0\nv 1 0 nan\nv 0 1 0\nf 1 2 3\n",
        "huge_count.off": sel(OFF) + b"OFF\n2000000000 1 0\n0 0 0\n",
        "huge_list.ply": sel(PLY) + ply_header("binary_little_endian", 3, 1, "float", "uint", "int")
        + struct.pack("<9f", 0, 0, 0, 1, 0, 0, 0, 1, 0) + struct.pack("<I3i", 0xFFFFFFFF, 0, 1, 2),
        "truncated_le.ply": sel(PLY) + ply_binary(TET_V, TET_F)[:-7],
        "wrong_count.stl": sel(STL) + stl_binary(TET_V, TET_F, count=1000),
        "bowtie.off": sel(OFF) + off([(0, 0, 0), (1, 0, 0), (0, 1, 0), (-1, 0, 0), (0, -1, 0)],
                                     [(0, 1, 2), (0, 3, 4)]),
        "degenerate_tet.off": sel(OFF) + off([(0, 0, 0), (1, 0, 0), (2, 0, 0), (3, 0, 0)], TET_F),
        "huge_coords.obj": sel(OBJ) + obj([(1e308, 1e308, 1e308), (-1e308, 1e308, -1e308),
                                           (1e308, -1e308, -1e308), (-1e308, -1e308, 1e308)], TET_F),
    }
    for name, data in seeds.items():
        assert len(data) < 2048, (name, len(data))
        with open(os.path.join(outdir, name), "wb") as fh:
            fh.write(data)
    print("wrote %d seeds to %s" % (len(seeds), os.path.normpath(outdir)))


if __name__ == "__main__":
    main()
