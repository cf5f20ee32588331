#!/usr/bin/python3
"""Writes the friction solve's cell matrix S of a turingvertex OBJ (one `o cell_k` object per
cell) as triplets, for cholmod_orderings.cpp: S = W^-1 - B^T D^-1 B (src/mechanics/friction.h),
S_jj = n_j - sum_{i in j} 1/N_i, S_jk = -sum_{i in j and k} 1/N_i.
usage: cell_matrix.py TISSUE.obj OUT.txt   (first line: n nnz; then "row col value" per entry)"""
import collections
import sys

cells, cur = [], None
for line in open(sys.argv[1]):
    if line.startswith("o "):
        cur = set()
        cells.append(cur)
    elif line.startswith("f "):
        cur.update(int(t.split("/")[0]) - 1 for t in line.split()[1:])
count = collections.Counter(v for c in cells for v in c)
at = collections.defaultdict(list)
for j, c in enumerate(cells):
    for v in c:
        at[v].append(j)
S = collections.defaultdict(float)
for j, c in enumerate(cells):
    S[(j, j)] += len(c)
for v, js in at.items():
    for a in js:
        for b in js:
            S[(a, b)] -= 1.0 / count[v]
with open(sys.argv[2], "w") as out:
    out.write(f"{len(cells)} {len(S)}\n")
    for (a, b), x in S.items():
        out.write(f"{a} {b} {x!r}\n")
