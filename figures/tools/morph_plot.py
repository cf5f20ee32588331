#!/usr/bin/python3
"""Morphology over time for grown runs: reads the CSVs of `turingvertex analyze RUN_DIR`
(one per run) and plots protrusion count, longest protrusion and mean tube diameter against
t / tau_cycle. usage: morph_plot.py OUT.png TITLE LABEL=analyze.csv [LABEL=analyze.csv ...]"""
import csv, sys
import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt

out, title, pairs = sys.argv[1], sys.argv[2], sys.argv[3:]
fig, ax = plt.subplots(1, 5, figsize=(18, 3.6))
for pair in pairs:
    label, path = pair.split("=", 1)
    rows = list(csv.DictReader(open(path)))
    t = [float(r["t"]) / 50.0 for r in rows]
    ax[0].plot(t, [int(r["cells"]) for r in rows], "-o", ms=3, label=label)
    ax[1].plot(t, [int(r["protrusions"]) for r in rows], "-o", ms=3, label=label)
    ax[2].plot(t, [float(r["max_length"]) for r in rows], "-o", ms=3, label=label)
    ax[3].plot(t, [float(r["undulation"]) for r in rows], "-o", ms=3, label=label)
    ax[4].plot(t, [int(r["branched"]) for r in rows], "-o", ms=3, label=label)
    ax[4].plot(t, [int(r["tubes"]) for r in rows], "--", label=label + " tubes (aspect ≥ 1)")
for a, yl in zip(ax, ["cells", "protrusions (height > 1)", "longest protrusion (length units)", "undulation (RMS r / mean r)", "branched protrusions (solid), tubes (dashed)"]):
    a.set_xlabel("t / τ_cycle (from the start of growth)")
    a.set_ylabel(yl)
    a.legend(fontsize=8)
fig.suptitle(title, fontsize=10)
fig.tight_layout()
fig.savefig(out, dpi=100)
