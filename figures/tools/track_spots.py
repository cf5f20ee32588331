#!/usr/bin/python3
"""Fig 7's mechanism: activator domains (spots) tracked between the outputs of a run, and their
speed over the tissue. Stdlib only.

At each output (cells_NNNN.csv, adjacency_NNNN.csv; times from series.csv, whose rows are the
outputs in order) the spots are the connected groups of cells with rho_A > threshold (as
figures/tools/spots.py); a spot's centroid is the mean of its cells' centroids (cx, cy, cz).
Between consecutive outputs k -> k+1 spots are matched one to one, nearest centroids first, within
a gate (default: half the median distance from a spot at k to its nearest other spot at k, so a
spot is never matched to its neighbour's place; --gate sets it in model lengths). For a matched
pair:
  - raw speed = |c(k+1) - c(k)| / dt: the centroid's motion in space, which includes the tissue's
    own growth and movement;
  - speed over the tissue = |c(k+1) - c'(k+1)| / dt, where c'(k+1) is the centroid at k+1 of the
    cells that formed the spot at k (and of their daughters born in between: cells whose parent
    was one of them): the domain's motion relative to the cells, zero for a spot carried along by
    a growing tissue, the paper's "activator domains move on the tissue".
Spots unmatched at k (vanished or moved beyond the gate) and at k+1 (appeared) are counted.

usage: track_spots.py RUN_DIR [--threshold 0.5] [--gate L] [--species A]   prints JSON
"""
import argparse
import csv
import glob
import json
import math
import os
import statistics


def read_times(run):
    with open(os.path.join(run, "series.csv"), newline="") as f:
        return [float(r["t"]) for r in csv.DictReader(f)]


def read_output(run, n, species="A"):
    """{id: (parent, (x, y, z), conc)} and the adjacency {id: [ids]} of output n."""
    cells = {}
    with open(os.path.join(run, f"cells_{n:04d}.csv"), newline="") as f:
        for r in csv.DictReader(f):
            cells[int(r["id"])] = (int(r["parent"]), (float(r["cx"]), float(r["cy"]), float(r["cz"])),
                                   float(r[f"conc_{species}"]))
    nb = {i: [] for i in cells}
    with open(os.path.join(run, f"adjacency_{n:04d}.csv"), newline="") as f:
        for r in csv.DictReader(f):
            a, b = int(r["cell_a"]), int(r["cell_b"])
            nb[a].append(b)
            nb[b].append(a)
    return cells, nb


def find_spots(cells, nb, threshold):
    """Connected sets (lists of ids) of cells with concentration > threshold."""
    seen, out = set(), []
    for i in cells:
        if i in seen or cells[i][2] <= threshold:
            continue
        stack, members = [i], []
        seen.add(i)
        while stack:
            k = stack.pop()
            members.append(k)
            for m in nb[k]:
                if m not in seen and cells[m][2] > threshold:
                    seen.add(m)
                    stack.append(m)
        out.append(sorted(members))
    return out


def centroid(cells, ids):
    pts = [cells[i][1] for i in ids]
    return tuple(sum(p[d] for p in pts) / len(pts) for d in range(3))


def match(ca, cb, gate):
    """One-to-one pairs (i, j, distance) of centroids ca[i], cb[j], nearest first, within the gate."""
    cand = sorted((math.dist(p, q), i, j) for i, p in enumerate(ca) for j, q in enumerate(cb))
    used_a, used_b, pairs = set(), set(), []
    for d, i, j in cand:
        if d > gate:
            break
        if i in used_a or j in used_b:
            continue
        used_a.add(i)
        used_b.add(j)
        pairs.append((i, j, d))
    return pairs


def default_gate(ca):
    """Half the median nearest-neighbour distance between the spots' centroids (inf for < 2 spots)."""
    if len(ca) < 2:
        return math.inf
    nn = [min(math.dist(p, q) for j, q in enumerate(ca) if j != i) for i, p in enumerate(ca)]
    return 0.5 * statistics.median(nn)


def track(run, threshold=0.5, gate=None, species="A"):
    times = read_times(run)
    outputs = sorted(int(os.path.basename(p)[6:10]) for p in glob.glob(os.path.join(run, "cells_[0-9]*.csv")))
    steps, speeds_t, speeds_r = [], [], []
    prev = None
    spots_total = matched_total = 0
    for n in outputs:
        cells, nb = read_output(run, n, species)
        sp = find_spots(cells, nb, threshold)
        cur = (n, cells, sp, [centroid(cells, s) for s in sp])
        if prev is not None:
            n0, cells0, sp0, c0 = prev
            dt = times[n] - times[n0]
            g = gate if gate is not None else default_gate(c0)
            pairs = match(c0, cur[3], g) if dt > 0 else []
            st, sr, detail = [], [], []
            for i, j, d in pairs:
                members = set(sp0[i])
                carried = [k for k, (parent, _, _) in cells.items() if k in members or parent in members]
                sr.append(d / dt)
                v = math.dist(cur[3][j], centroid(cells, carried)) / dt if carried else None
                if v is not None:
                    st.append(v)
                detail.append({"from": c0[i], "to": cur[3][j], "cells": len(sp[j]), "speed_raw": d / dt,
                               "speed_tissue": v})
            steps.append({"from": n0, "to": n, "dt": dt, "spots_from": len(sp0), "spots_to": len(sp),
                          "matched": len(pairs), "vanished": len(sp0) - len(pairs), "appeared": len(sp) - len(pairs),
                          "gate": g if math.isfinite(g) else None,
                          "speed_tissue_median": statistics.median(st) if st else None,
                          "speed_raw_median": statistics.median(sr) if sr else None, "pairs": detail})
            speeds_t += st
            speeds_r += sr
            spots_total += len(sp0)
            matched_total += len(pairs)
        prev = cur
    return {"run": run, "outputs": len(outputs), "pairs": len(speeds_r),
            "speed_tissue_median": statistics.median(speeds_t) if speeds_t else None,
            "speed_tissue_mean": statistics.fmean(speeds_t) if speeds_t else None,
            "speed_raw_median": statistics.median(speeds_r) if speeds_r else None,
            "matched_fraction": matched_total / spots_total if spots_total else 0.0, "steps": steps}


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("run")
    ap.add_argument("--threshold", type=float, default=0.5)
    ap.add_argument("--gate", type=float, default=None)
    ap.add_argument("--species", default="A")
    a = ap.parse_args()
    print(json.dumps(track(a.run, a.threshold, a.gate, a.species), indent=1))


if __name__ == "__main__":
    main()
