#!/usr/bin/python3
"""Fig 9 plots and results.md from the CSVs make.sh wrote."""
import csv, math, sys
import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt

here, k_sin, k_grow = sys.argv[1], float(sys.argv[2]), float(sys.argv[3])
rows = list(csv.DictReader(open(f"{here}/dispersion.csv")))
k = [float(r["k"]) for r in rows]; s = [float(r["sigma"]) for r in rows]
pos = [kk for kk, ss in zip(k, s) if ss > 0]
kmax = k[max(range(len(s)), key=lambda i: s[i])]
rk = [float(r["k"]) for r in csv.DictReader(open(f"{here}/random_k.csv"))]
fig, ax = plt.subplots(1, 4, figsize=(16, 3.2))
ax[0].plot(k, s, "k-"); ax[0].axhline(0, color="grey", lw=0.5)
for kk in range(1, 12): ax[0].axvline(kk, color="grey", ls=":", lw=0.5)
ax[0].set_xlabel("k"); ax[0].set_ylabel("σ / γ"); ax[0].set_title("(a) dispersion, D_A/γ=0.01, D_I/γ=0.1")
for i, (name, title) in enumerate([("profile_random_1.csv", "(b) random start (seed 1)"),
                                   ("profile_sin4.csv", "(c) start 1 + sin 4x"),
                                   ("profile_grow.csv", "(d) sin 4x, L: 2π → 4π")], start=1):
    try:
        pr = list(csv.DictReader(open(f"{here}/{name}")))
    except FileNotFoundError:
        continue
    x = [float(r["x"]) for r in pr]
    ax[i].plot(x, [float(r["A"]) for r in pr], "r-", label="A")
    ax[i].plot(x, [float(r["I"]) for r in pr], "b-", label="I")
    ax[i].set_title(title); ax[i].set_xlabel("x")
ax[1].legend()
fig.tight_layout(); fig.savefig(f"{here}/fig9.png", dpi=80)
counts = {v: rk.count(v) for v in sorted(set(rk))}
with open(f"{here}/results.md", "w") as f:
    f.write("# Fig 9 — the 1D continuum model (Appendix B)\n\nRegenerate: `figures/fig9/make.sh` (about a minute).\n\n")
    f.write("| quantity | paper | measured |\n|---|---|---|\n")
    f.write(f"| unstable band | 4.0 ≤ k ≤ 8.5 | {min(pos):.2f} ≤ k ≤ {max(pos):.2f} (grid of 0.05) |\n")
    f.write(f"| k_max | ≈ 5.5 | {kmax:.2f} |\n")
    f.write(f"| final k from random starts (20 seeds) | 5.0 – 6.5 | {min(rk):g} – {max(rk):g}; counts {counts} |\n")
    f.write(f"| final k from 1 + sin 4x | 4 | {k_sin:g} |\n")
    f.write(f"| 1 + sin 4x, slow growth 2π → 4π | 4 waves kept (k = 2) | k = {k_grow:g} ({k_grow*2:g} waves) |\n\n")
    f.write("k is 2π × (number of activator peaks) / L, a peak being an interior maximum above the mid-range "
            "(so k takes the values 1, 2, 3, … on [0, 2π]). The paper's band edges are read off its plot; ours are "
            "the exact zeros of the linearised growth rate.\n\n![fig9](fig9.png)\n")
print(open(f"{here}/results.md").read())
