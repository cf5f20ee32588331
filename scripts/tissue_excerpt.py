#!/usr/bin/python3
"""Writes a tissue excerpt for a test fixture (the text format of tests/data/sliver/*.txt, read by
read_excerpt in tests/test_reconnect_sliver.cpp): the cells of a checkpoint within RINGS vertex
rings of the given vertices, their vertices renumbered from 0 in order of first use.

usage: /usr/bin/python3 scripts/tissue_excerpt.py CHECKPOINT.tvc OUT.txt V [V ...] [--rings 2]
  ring 0: the cells holding one of the vertices V; ring k: the cells sharing a vertex with ring k-1.
  Lines: `v x y z` (%.17g), `c <cell index in the checkpoint>`, `f i j k ...` (the cell's loop,
  outward as in the checkpoint, 0-based into the v lines); `#` comments name the source."""
import argparse
import os


def read_checkpoint(path):
    """(positions, cells): cells as lists of vertex loops, in the checkpoint's order."""
    with open(path) as f:
        lines = f.read().splitlines()
    if not lines or not lines[0].startswith("turingvertex-checkpoint"):
        raise SystemExit(f"{path}: not a turingvertex checkpoint")
    i = next(k for k, line in enumerate(lines) if line.startswith("vertices "))
    nv = int(lines[i].split()[1])
    X = [tuple(float.fromhex(x) for x in lines[i + 1 + k].split()) for k in range(nv)]
    i = next(k for k, line in enumerate(lines) if line.startswith("cells "))
    cells, k = [], i + 1
    for _ in range(int(lines[i].split()[1])):
        head = lines[k].split()
        if head[0] != "cell":
            raise SystemExit(f"{path}:{k + 1}: expected a cell line")
        nf = int(head[-1])
        loops = []
        for q in range(nf):
            w = [int(x) for x in lines[k + 1 + q].split()]
            loops.append(w[2:2 + w[1]])
        cells.append(loops)
        k += 1 + nf
    return X, cells


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("checkpoint")
    ap.add_argument("out")
    ap.add_argument("vertices", type=int, nargs="+")
    ap.add_argument("--rings", type=int, default=2)
    a = ap.parse_args()
    X, cells = read_checkpoint(a.checkpoint)
    verts = set(a.vertices)
    chosen = set()
    for _ in range(a.rings + 1):
        ring = {j for j, loops in enumerate(cells) if any(v in verts for l in loops for v in l)}
        chosen |= ring
        verts = {v for j in chosen for l in cells[j] for v in l}
    ids = {}
    order = sorted(chosen)
    for j in order:
        for l in cells[j]:
            for v in l:
                ids.setdefault(v, len(ids))
    out = [f"# {os.path.basename(a.checkpoint)}: cells within {a.rings} vertex rings of vertices "
           f"{','.join(map(str, a.vertices))} (original ids in comments)",
           "# v x y z (%.17g); c <original cell index>; f loop (outward, 0-based into the v list)"]
    for v, _ in sorted(ids.items(), key=lambda kv: kv[1]):
        out.append("v " + " ".join(f"{x:.17g}" for x in X[v]) + f"  # {v}")
    for j in order:
        out.append(f"c {j}")
        out += ["f " + " ".join(str(ids[v]) for v in l) for l in cells[j]]
    with open(a.out, "w") as f:
        f.write("\n".join(out) + "\n")
    print(f"{a.out}: {len(order)} cells, {len(ids)} vertices")


if __name__ == "__main__":
    main()
