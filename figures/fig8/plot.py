#!/usr/bin/python3
"""Fig 8: the morphology diagram (3x3 grid of grown tissues, chi x gamma) with each panel's
measures, and Fig 8a (steady patterns without growth: spot count and size against chi, with
the chi^(1/4) length-scale prediction), from the phase-1 pattern runs.
usage: plot.py RUNS_DIR FIG_DIR   (expects FIG_DIR/grid_<job>.png renders and the analyze CSVs
RUNS_DIR/grow/<job>.analyze.csv, RUNS_DIR/pattern/<job>.analyze.csv written by make.sh)"""
import csv, math, os, sys
import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt
import matplotlib.image as mpimg

runs, fig = sys.argv[1], sys.argv[2]
CHI = ["0.001", "0.01", "0.1"]
GAMMA = ["0.01", "1", "100"]

SNAP_T = float(os.environ.get("SNAP_T", "150"))  # the diagram compares all runs at this time (3 cycles)

def last_row(path):
    rows = list(csv.DictReader(open(path)))
    return rows[-1] if rows else None

def row_at(path, t):
    """The row at time t, or the last row before it when the run stopped earlier."""
    rows = [r for r in csv.DictReader(open(path)) if float(r["t"]) <= t + 1e-9]
    return rows[-1] if rows else None

# --- the diagram ---
f, ax = plt.subplots(3, 3, figsize=(10, 10.6))
table = []
for i, g in enumerate(reversed(GAMMA)):          # gamma grows upward
    for j, c in enumerate(CHI):
        job = f"chi{c}_gamma{g}"
        a = ax[i][j]
        a.set_xticks([]); a.set_yticks([])
        png = os.path.join(fig, f"grid_{job}.png")  # rendered at SNAP_T by make.sh
        csvp = os.path.join(runs, "grow", f"{job}.analyze.csv")
        if os.path.exists(png):
            a.imshow(mpimg.imread(png))
        if os.path.exists(csvp):
            r = row_at(csvp, SNAP_T)
            label = (f"t/τ={float(r['t'])/50:.1f} cells {r['cells']}\nprotr. {r['protrusions']} (tubes {r['tubes']}, "
                     f"branched {r['branched']})\nlongest {float(r['max_length']):.1f}, undul. {float(r['undulation']):.3f}")
            a.set_xlabel(label, fontsize=7)
            table.append({"job": job, **{k: r[k] for k in r if k != "file"}})
        else:
            a.set_xlabel("not run", fontsize=8)
        if j == 0: a.set_ylabel(f"γ = {g}", fontsize=10)
        if i == 0: a.set_title(f"χ = {c}", fontsize=10)
f.suptitle(f"Fig 8: morphology after {SNAP_T / 50:g} cycles of activator-dependent growth, 2000-cell vesicle (colour: activator)", fontsize=10)
f.tight_layout()
f.savefig(os.path.join(fig, "fig8_diagram.png"), dpi=80)
if table:
    with open(os.path.join(fig, "diagram.csv"), "w", newline="") as out:
        w = csv.DictWriter(out, fieldnames=list(table[0].keys()))
        w.writeheader(); w.writerows(table)

# --- Fig 8a ---
pts = []
for c in CHI:
    p = os.path.join(runs, "pattern", f"chi{c}_gamma1.analyze.csv")
    if os.path.exists(p):
        r = last_row(p)
        pts.append((float(c), int(r["spots"]), float(r["mean_spot_size"]), int(r["cells"])))
if pts:
    f, ax = plt.subplots(1, 2, figsize=(9, 3.6))
    x = [p[0] for p in pts]
    ax[0].loglog(x, [p[1] for p in pts], "o-", label="measured")
    ax[1].loglog(x, [p[2] for p in pts], "o-", label="measured")
    # chi^(1/4) length scale: spot area ~ chi^(1/2), count ~ chi^(-1/2), anchored at chi = 0.01
    k = CHI.index("0.01") if len(pts) == 3 else 0
    ax[0].loglog(x, [pts[k][1] * (xx / pts[k][0]) ** -0.5 for xx in x], "k--", label="∝ χ^(-1/2)")
    ax[1].loglog(x, [pts[k][2] * (xx / pts[k][0]) ** 0.5 for xx in x], "k--", label="∝ χ^(1/2)")
    ax[0].set_xlabel("χ"); ax[0].set_ylabel("spots"); ax[0].legend()
    ax[1].set_xlabel("χ"); ax[1].set_ylabel("mean spot size (cells)"); ax[1].legend()
    f.suptitle(f"Fig 8a: steady patterns without growth, {pts[0][3]}-cell vesicle, γt = 5000 (any γ: γ rescales time)", fontsize=10)
    f.tight_layout()
    f.savefig(os.path.join(fig, "fig8a_scaling.png"), dpi=100)
    for (c1, n1, s1, _), (c2, n2, s2, _) in zip(pts, pts[1:]):
        print(f"chi {c1} -> {c2}: count exponent {math.log(n2 / n1) / math.log(c2 / c1):.2f} (-0.5 expected), "
              f"size exponent {math.log(s2 / s1) / math.log(c2 / c1):.2f} (0.5 expected)")
    print(pts)
