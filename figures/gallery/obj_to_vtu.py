#!/usr/bin/env python3
"""Gallery helper: OBJ tissue (one `o`/`g` per cell) -> ASCII VTU (VTK_POLYHEDRON, as tv::export_vtu
writes it) with a SYNTHETIC activator field `conc_A` for showing the colour map: a sum of Gaussian
spots at fixed pseudo-random cell centres. It is not a simulation result; it only gives the
white->red map something to show until run outputs exist.

usage: obj_to_vtu.py IN.obj OUT.vtu [--spots N] [--width W] [--seed S]
"""
import argparse
import math
import random


def read_obj(path):
    pts, cells, cur = [], [], None
    for line in open(path):
        w = line.split()
        if not w:
            continue
        if w[0] == "v":
            pts.append(tuple(map(float, w[1:4])))
        elif w[0] in ("o", "g"):
            cur = []
            cells.append(cur)
        elif w[0] == "f":
            if cur is None:
                cur = []
                cells.append(cur)
            cur.append([int(t.split("/")[0]) - 1 for t in w[1:]])
    return pts, [c for c in cells if c]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("inp")
    ap.add_argument("out")
    ap.add_argument("--spots", type=int, default=8)
    ap.add_argument("--width", type=float, default=1.2)
    ap.add_argument("--seed", type=int, default=1)
    a = ap.parse_args()
    pts, cells = read_obj(a.inp)
    centre = []
    for c in cells:
        vs = {v for f in c for v in f}
        centre.append(tuple(sum(pts[v][d] for v in vs) / len(vs) for d in range(3)))
    rng = random.Random(a.seed)
    spots = [centre[rng.randrange(len(centre))] for _ in range(a.spots)]
    conc = []
    for p in centre:
        s = sum(math.exp(-sum((p[d] - q[d]) ** 2 for d in range(3)) / (2 * a.width ** 2)) for q in spots)
        conc.append(0.2 + 1.8 * min(s, 1.0))
    # The VTU's points: every OBJ vertex (the reader welds nothing; indices are shared already).
    with open(a.out, "w") as f:
        f.write('<?xml version="1.0"?>\n<VTKFile type="UnstructuredGrid" version="1.0" byte_order="LittleEndian" '
                'header_type="UInt64">\n<UnstructuredGrid>\n')
        f.write('<Piece NumberOfPoints="%d" NumberOfCells="%d">\n' % (len(pts), len(cells)))
        f.write('<Points>\n<DataArray type="Float64" NumberOfComponents="3" format="ascii">\n')
        f.write("".join("%.17g %.17g %.17g\n" % p for p in pts))
        f.write("</DataArray>\n</Points>\n<Cells>\n")
        conn, offs, faces, foffs = [], [], [], []
        for c in cells:
            vs = sorted({v for fc in c for v in fc})
            conn += vs
            offs.append(len(conn))
            faces.append(len(c))
            for fc in c:
                faces += [len(fc)] + fc
            foffs.append(len(faces))
        for name, arr in (("connectivity", conn), ("offsets", offs)):
            f.write('<DataArray type="Int64" Name="%s" format="ascii">\n%s\n</DataArray>\n' % (name, " ".join(map(str, arr))))
        f.write('<DataArray type="UInt8" Name="types" format="ascii">\n%s\n</DataArray>\n' % " ".join(["42"] * len(cells)))
        for name, arr in (("faces", faces), ("faceoffsets", foffs)):
            f.write('<DataArray type="Int64" Name="%s" format="ascii">\n%s\n</DataArray>\n' % (name, " ".join(map(str, arr))))
        f.write("</Cells>\n<CellData>\n")
        f.write('<DataArray type="Float64" Name="conc_A" format="ascii">\n%s\n</DataArray>\n' % " ".join("%.17g" % c for c in conc))
        f.write("</CellData>\n</Piece>\n</UnstructuredGrid>\n</VTKFile>\n")


if __name__ == "__main__":
    main()
