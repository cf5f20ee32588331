#!/usr/bin/python3
"""Fig 5: thick (chi = 0.1, gamma = 1) against thin (chi = 0.01, gamma = 100) protrusions at equal
growth time: median protrusion diameter and length, and the thick/thin diameter ratio (the paper
expects ~1.8, docs/model.md §4). Median over all protrusions (tubes and not yet tubes alike: at 3 cycles
few have length >= diameter). usage: measure.py BINARY RUNS_DIR OUT.json"""
import json, os, statistics, subprocess, sys

tv, runs, out = sys.argv[1], sys.argv[2], sys.argv[3]
JOBS = {"thin": "chi0.01_gamma100", "thick": "chi0.1_gamma1"}
res = {}
for n in ("0015", "0030"):
    row = {}
    for kind, job in JOBS.items():
        cp = os.path.join(runs, job, f"checkpoint_{n}.tvc")
        if not os.path.exists(cp):
            continue
        d = json.loads(subprocess.check_output([tv, "analyze", "--json", cp]))[0]
        ps = d["protrusions"]
        row[kind] = {"t": d["t"], "cells": d["cells"], "protrusions": len(ps),
                     "median_diameter": statistics.median(p["diameter"] for p in ps) if ps else 0,
                     "median_length": statistics.median(p["length"] for p in ps) if ps else 0,
                     "max_length": d["max_length"], "tubes": sum(p["aspect"] >= 1 for p in ps)}
    if "thin" in row and "thick" in row and row["thin"]["median_diameter"] > 0:
        row["diameter_ratio_thick_over_thin"] = row["thick"]["median_diameter"] / row["thin"]["median_diameter"]
    res[f"cycles_{int(n) * 10 // 50}"] = row
json.dump(res, open(out, "w"), indent=1)
print(json.dumps(res, indent=1))
