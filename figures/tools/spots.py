#!/usr/bin/python3
"""Spot statistics of a run folder's last output: spots are connected components (on the
cell adjacency graph) of cells whose activator concentration exceeds a threshold (rho_sw = 0.5).
usage: spots.py RUN_DIR [--threshold 0.5] [--index N]   prints JSON"""
import csv, glob, json, os, sys

def last_index(run):
    files = sorted(glob.glob(os.path.join(run, "cells_*.csv")))
    if not files:
        sys.exit(f"{run}: no cells_NNNN.csv")
    return int(files[-1][-8:-4])

def spots(run, index=None, threshold=0.5, species="A"):
    n = last_index(run) if index is None else index
    with open(os.path.join(run, f"cells_{n:04d}.csv")) as f:
        rows = list(csv.DictReader(f))
    conc = {int(r["id"]): float(r[f"conc_{species}"]) for r in rows}
    nb = {i: [] for i in conc}
    with open(os.path.join(run, f"adjacency_{n:04d}.csv")) as f:
        for r in csv.DictReader(f):
            a, b = int(r["cell_a"]), int(r["cell_b"])
            nb[a].append(b)
            nb[b].append(a)
    seen, sizes = set(), []
    for i in conc:
        if i in seen or conc[i] <= threshold:
            continue
        stack, size = [i], 0
        seen.add(i)
        while stack:
            k = stack.pop()
            size += 1
            for m in nb[k]:
                if m not in seen and conc[m] > threshold:
                    seen.add(m)
                    stack.append(m)
        sizes.append(size)
    sizes.sort(reverse=True)
    vals = sorted(conc.values())
    return {"output": n, "cells": len(conc), "spots": len(sizes), "spot_sizes": sizes,
            "mean_spot_size": (sum(sizes) / len(sizes)) if sizes else 0.0,
            "fraction_above": sum(sizes) / len(conc), "conc_min": vals[0], "conc_max": vals[-1]}

if __name__ == "__main__":
    args = sys.argv[1:]
    thr = 0.5
    idx = None
    if "--threshold" in args:
        i = args.index("--threshold"); thr = float(args[i + 1]); del args[i:i + 2]
    if "--index" in args:
        i = args.index("--index"); idx = int(args[i + 1]); del args[i:i + 2]
    print(json.dumps(spots(args[0], idx, thr)))
