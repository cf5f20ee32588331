#!/usr/bin/python3
"""Fig 4 plot and table: spot counts over time for gamma = 0.01, 1, 100 in (a) constant growth to
4.6 cycles, (b) then arrested, (c) re-randomised at 4.6 cycles then arrested.
usage: plot.py RUNS_DIR FIG_DIR   (writes FIG_DIR/fig4_spots.png and FIG_DIR/spots.csv)"""
import csv, os, sys
import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt

runs, fig = sys.argv[1], sys.argv[2]
TAU, T46 = 50.0, 230.0
GAMMAS = ["0.01", "1", "100"]

def series(path):
    with open(os.path.join(path, "series.csv")) as f:
        return list(csv.DictReader(f))

fig_, axes = plt.subplots(1, 2, figsize=(11, 4))
rows = []
for g, col in zip(GAMMAS, ["tab:blue", "tab:green", "tab:red"]):
    a = series(os.path.join(runs, f"a_g{g}"))
    ta = [float(r["t"]) / TAU for r in a]
    axes[0].plot(ta, [int(r["spots"]) for r in a], "-o", ms=3, color=col, label=f"γ = {g} (a)")
    contrast = [float(r["conc_A_max"]) - float(r["conc_A_min"]) for r in a]
    axes[1].plot(ta, contrast, "-", color=col, label=f"γ = {g}")
    res = {"gamma": g, "cells_4.6": a[-1]["cells"]}
    for c in (0, 1, 2, 3, 4):
        r = min(a, key=lambda r: abs(float(r["t"]) - c * TAU))
        res[f"spots_{c}cyc"] = r["spots"]
    res["spots_4.6cyc"] = a[-1]["spots"]
    res["contrast_0"] = f"{contrast[0]:.3g}"
    res["contrast_4.6"] = f"{contrast[-1]:.3g}"
    for v, style in (("b", "--"), ("c", ":")):
        p = os.path.join(runs, f"{v}_g{g}")
        if not os.path.exists(os.path.join(p, "series.csv")):
            continue
        s = series(p)
        tb = [(T46 + float(r["t"])) / TAU for r in s]
        axes[0].plot(tb, [int(r["spots"]) for r in s], style, color=col, label=f"γ = {g} ({v})")
        cb = [float(r["conc_A_max"]) - float(r["conc_A_min"]) for r in s]
        axes[1].plot(tb, cb, style, color=col)
        res[f"spots_{v}_6.6cyc"] = s[-1]["spots"]
        res[f"contrast_{v}_6.6"] = f"{cb[-1]:.3g}"
    rows.append(res)
axes[0].set_xlabel("t / τ_cycle"); axes[0].set_ylabel("spots (ρ_A > ρ_sw = 0.5)")
axes[0].axvline(4.6, color="grey", lw=0.5); axes[0].legend(fontsize=7, ncol=3)
axes[1].set_xlabel("t / τ_cycle"); axes[1].set_ylabel("activator contrast max ρ_A − min ρ_A")
axes[1].set_yscale("log"); axes[1].axvline(4.6, color="grey", lw=0.5); axes[1].legend(fontsize=8)
fig_.suptitle("Fig 4: 200-cell vesicle, constant growth, χ = 0.1 (solid: a; dashed: b arrested; dotted: c re-randomised)", fontsize=9)
fig_.tight_layout()
fig_.savefig(os.path.join(fig, "fig4_spots.png"), dpi=110)
keys = sorted({k for r in rows for k in r}, key=lambda k: (k != "gamma", k))
with open(os.path.join(fig, "spots.csv"), "w", newline="") as f:
    w = csv.DictWriter(f, fieldnames=keys)
    w.writeheader()
    w.writerows(rows)
for r in rows:
    print(r)
