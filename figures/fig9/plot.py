#!/usr/bin/python3
"""Fig 9 plots and results.md from the CSVs make.sh wrote (usage: plot.py FOLDER; the final k of the
two sin 4x runs from FOLDER/sin_k.csv). Each claim of the paper with a rule and its verdict: reproduced
when the rule holds (in every seed, for the random starts), partly in some, not in none."""
import csv, math, sys
import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt

here = sys.argv[1]
sin_k = {r["run"]: float(r["k"]) for r in csv.DictReader(open(f"{here}/sin_k.csv"))}
k_sin, k_grow = sin_k["sin4"], sin_k["grow"]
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
    f.write("# Fig 9 — the 1D continuum model (Appendix B)\n\nRegenerate: `figures/fig9/make.sh` (~10 s CPU).\n\n")
    # The paper's numbers are read off its Fig 9 plot (axis ticks at integer k): an edge or a maximum
    # is reproduced within half a tick, 0.5.
    def within(x, ref, tol=0.5):
        return abs(x - ref) <= tol

    def verdict(k, n):
        return "reproduced" if k == n else "not" if k == 0 else "partly"
    in_range = sum(5.0 <= x <= 6.5 for x in rk)
    claims = [
        ("unstable band", "4.0 ≤ k ≤ 8.5", f"{min(pos):.2f} ≤ k ≤ {max(pos):.2f} (grid of 0.05)", "1 (exact)",
         "both edges within 0.5 of the paper's", verdict(within(min(pos), 4.0) + within(max(pos), 8.5), 2)),
        ("k_max", "≈ 5.5", f"{kmax:.2f}", "1 (exact)", "within 0.5 of 5.5", verdict(within(kmax, 5.5), 1)),
        (f"final k from random starts ({len(rk)} seeds)", "5.0 – 6.5", f"{min(rk):g} – {max(rk):g}; counts {counts}",
         str(len(rk)), "k in 5.0 … 6.5 in every seed", f"{verdict(in_range, len(rk))} ({in_range}/{len(rk)})"),
        ("final k from 1 + sin 4x", "4", f"{k_sin:g}", "1 (deterministic)", "k = 4", verdict(k_sin == 4, 1)),
        ("1 + sin 4x, slow growth 2π → 4π", "4 waves kept (k = 2)", f"k = {k_grow:g} ({k_grow*2:g} waves)",
         "1 (deterministic)", "k = 2", verdict(k_grow == 2, 1)),
    ]
    f.write("<!-- claims: written by figures/fig9/plot.py -->\n")
    f.write("| claim (paper) | paper | measured | seeds | rule | verdict |\n|---|---|---|---|---|---|\n")
    for c in claims:
        f.write("| " + " | ".join(c) + " |\n")
    f.write("<!-- end of claims -->\n\n")
    f.write("k is 2π × (number of activator peaks) / L, a peak being an interior maximum above the mid-range "
            "(so k takes the values 1, 2, 3, … on [0, 2π]). The paper's band edges are read off its plot; ours are "
            "the exact zeros of the linearised growth rate.\n\n![fig9](fig9.png)\n")
print(open(f"{here}/results.md").read())
sys.path.insert(0, f"{here}/../tools")
import verdicts  # noqa: E402  (the per-figure verdict table follows the claims)
verdicts.write(f"{here}/..")
