#!/usr/bin/python3
"""Writes a periodic 3D Voronoi tissue in TVM's `sample.topo` format (for scripts/bench_tvm.sh).

TVM (github.com/ZhangTao-SJTU/tvm) only runs bulk tissues in a periodic box and generates them
with pyvoro, which Debian does not package. This script builds the same kind of tissue with
scipy's Qhull instead: N = L^3 uniform random seeds in [0, L)^3 (unit mean cell volume), their
periodic images within `margin` of the box, the Voronoi diagram of all of them, and of each
seed's cell its faces; vertices are identified modulo the box (rounded to 1e-6, as TVM's own
script does), edges by their two vertices, faces by their edge set.

Usage: tvm_topo.py L SEED OUT.topo
"""
import sys

import numpy as np
from scipy.spatial import Voronoi


def periodic_voronoi(L, seed, margin=2.5):
    rng = np.random.default_rng(seed)
    pts = rng.uniform(0.0, L, size=(L**3, 3))
    shifts = np.array([[i, j, k] for i in (-1, 0, 1) for j in (-1, 0, 1) for k in (-1, 0, 1)], dtype=float) * L
    images, owner = [pts], [np.arange(len(pts))]
    for s in shifts:
        if not s.any():
            continue
        q = pts + s
        keep = np.all((q > -margin) & (q < L + margin), axis=1)
        images.append(q[keep])
        owner.append(np.nonzero(keep)[0])
    allp = np.vstack(images)
    return pts, allp, Voronoi(allp)


def ordered_loop(vor, ridge, a, b):
    """The ridge's vertices in loop order around the axis a -> b (Qhull does not promise an order)."""
    P = vor.vertices[ridge]
    c = P.mean(axis=0)
    n = b - a
    n /= np.linalg.norm(n)
    u = P[0] - c
    u -= n * (u @ n)
    u /= np.linalg.norm(u)
    w = np.cross(n, u)
    ang = np.arctan2((P - c) @ w, (P - c) @ u)
    return [ridge[i] for i in np.argsort(ang)]


def build(L, seed):
    pts, allp, vor = periodic_voronoi(L, seed)
    n = len(pts)
    vkey, vpos = {}, []
    def vertex(i):
        p = np.mod(vor.vertices[i], L)
        key = tuple(int(round(x * 1e6)) % (L * 1000000) for x in p)
        if key not in vkey:
            vkey[key] = len(vpos)
            vpos.append(p)
        return vkey[key]
    ekey, edges, fkey, faces = {}, [], {}, []
    cells = [[] for _ in range(n)]
    for (a, b), ridge in zip(vor.ridge_points, vor.ridge_vertices):
        if a >= n and b >= n:
            continue
        if -1 in ridge:
            raise SystemExit("tvm_topo: an unbounded Voronoi cell next to a seed; increase the margin")
        # each face seen from the seed with the lower index among those in the box
        loop = [vertex(i) for i in ordered_loop(vor, ridge, allp[a], allp[b])]
        eids = []
        for k in range(len(loop)):
            e = (min(loop[k], loop[(k + 1) % len(loop)]), max(loop[k], loop[(k + 1) % len(loop)]))
            if e not in ekey:
                ekey[e] = len(edges)
                edges.append(e)
            eids.append(ekey[e])
        fk = tuple(sorted(eids))
        if fk not in fkey:
            fkey[fk] = len(faces)
            faces.append(eids)
        for s in (a, b):
            if s < n and fkey[fk] not in cells[s]:
                cells[s].append(fkey[fk])
    return vpos, edges, faces, cells


def main():
    if len(sys.argv) != 4:
        raise SystemExit(__doc__)
    L, seed, out = int(sys.argv[1]), int(sys.argv[2]), sys.argv[3]
    vpos, edges, faces, cells = build(L, seed)
    nf = [0] * len(faces)
    for c in cells:
        for f in c:
            nf[f] += 1
    if any(k != 2 for k in nf):
        raise SystemExit("tvm_topo: a face does not have two cells (the periodic identification failed)")
    with open(out, "w") as f:
        f.write(f"vertices {len(vpos)}\n")
        for i, p in enumerate(vpos):
            f.write(f"{i} {p[0]:.9e} {p[1]:.9e} {p[2]:.9e}\n")
        f.write(f"edges {len(edges)}\n")
        for i, (a, b) in enumerate(edges):
            f.write(f"{i} {a} {b}\n")
        f.write(f"polygons {len(faces)}\n")
        for i, e in enumerate(faces):
            f.write(f"{i} " + " ".join(map(str, e)) + "\n")
        f.write(f"cells {len(cells)}\n")
        for i, c in enumerate(cells):
            f.write(f"{i} " + " ".join(map(str, c)) + "\n")
    print(f"{out}: {len(cells)} cells, {len(faces)} faces, {len(edges)} edges, {len(vpos)} vertices")


if __name__ == "__main__":
    main()
