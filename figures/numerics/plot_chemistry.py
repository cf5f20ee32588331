#!/usr/bin/python3
"""Log-log plot of chemistry error against wall time (and against dt) from chemistry_error.csv.

Made by:  ./build/turingvertex study-chemistry --out figures/numerics
          python3 figures/numerics/plot_chemistry.py figures/numerics
"""
import csv
import math
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

folder = sys.argv[1] if len(sys.argv) > 1 else os.path.dirname(os.path.abspath(__file__))
rows = list(csv.DictReader(open(os.path.join(folder, "chemistry_error.csv"))))
gammas = sorted({float(r["gamma"]) for r in rows})
chis = sorted({float(r["chi"]) for r in rows})
styles = {"euler": ("C0", "o"), "imex": ("C1", "s"), "imex2": ("C2", "^")}

for xkey, xlabel, name in (("wall_s", "wall time per run [s]", "chemistry_error.png"),
                           ("dt", "dt_m", "chemistry_error_dt.png")):
    fig, axes = plt.subplots(len(chis), len(gammas), figsize=(4 * len(gammas), 3.3 * len(chis)), squeeze=False)
    for i, chi in enumerate(chis):
        for j, gamma in enumerate(gammas):
            ax = axes[i][j]
            for integ, (colour, marker) in styles.items():
                pts = [r for r in rows if float(r["gamma"]) == gamma and float(r["chi"]) == chi and r["integrator"] == integ]
                # joined in step order (wall times are single noisy runs, so not sorted by x)
                ok = [(float(r["dt"]), float(r[xkey]), max(float(r["error"]), 1e-16)) for r in pts if r["status"] == "ok"]
                ok.sort(reverse=True)
                ok = [(x, e) for _, x, e in ok]
                bad = [float(r[xkey]) for r in pts if r["status"] != "ok"]
                if ok:
                    ax.plot([p[0] for p in ok], [p[1] for p in ok], marker=marker, color=colour, label=integ)
                if bad:
                    ax.plot(bad, [1.0] * len(bad), "x", color=colour, markersize=8)
            ax.set_xscale("log")
            ax.set_yscale("log")
            T = pts[0]["T"] if pts else "?"
            ax.set_title(f"gamma = {gamma:g}, chi = {chi:g}, T = {T}")
            ax.set_xlabel(xlabel)
            ax.set_ylabel("max rel. error vs reference")
            ax.grid(True, which="both", alpha=0.3)
            if i == 0 and j == 0:
                ax.legend(title="x at 1 = blow-up", fontsize=8)
    fig.tight_layout()
    fig.savefig(os.path.join(folder, name), dpi=80)
    print("wrote", os.path.join(folder, name))
