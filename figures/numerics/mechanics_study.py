#!/usr/bin/python3
"""Error against run time of the mechanics integrators and friction solvers (issue 3).

Runs (unless --plot-only) and plots:
  turingvertex study mechanics -o figures/numerics/mechanics_study.csv
  turingvertex study mechanics --kv 1000 --euler-dt 0.0004,0.0002,0.0001 --iterative-dt 0.0002 \
      -o figures/numerics/mechanics_study_kv1000.csv
CSV columns: method,dt_or_tol,error,wall_s,steps,cpu_s (error: max vertex distance at t = 5 to the
reference run, rk-direct at tolerance 1e-11; 'nan' = stopped by the blow-up detection).
Writes mechanics_study.png (one panel per CSV) next to this script.
"""
import argparse
import csv
import math
import os
import subprocess

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

HERE = os.path.dirname(os.path.abspath(__file__))
STUDIES = [
    ("mechanics_study.csv", "k_v = 10 (paper)", []),
    ("mechanics_study_kv1000.csv", "k_v = 1000 (stiff)",
     ["--kv", "1000", "--euler-dt", "0.0004,0.0002,0.0001", "--iterative-dt", "0.0002"]),
]
STYLE = {"euler-direct": ("o-", "explicit Euler, direct"),
         "euler-iterative": ("s--", "explicit Euler, iterative (E_th 1e-5, paper)"),
         "rk-direct": ("^-", "Bogacki-Shampine 3(2), direct"),
         "implicit-direct": ("D-", "linearly implicit Euler, direct")}


def read(path):
    rows = []
    with open(path) as f:
        for r in csv.DictReader(f):
            # CPU time when present: the machine is shared, and wall time then measures the neighbours.
            t = float(r.get("cpu_s") or r["wall_s"])
            rows.append((r["method"], float(r["dt_or_tol"]), float(r["error"]), t, int(r["steps"])))
    return rows


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--binary", default=os.path.join(HERE, "..", "..", "build", "turingvertex"))
    ap.add_argument("--plot-only", action="store_true")
    a = ap.parse_args()
    if not a.plot_only:
        for name, _, extra in STUDIES:
            subprocess.run([a.binary, "study", "mechanics", "-o", os.path.join(HERE, name)] + extra, check=True)
    present = [(n, t) for n, t, _ in STUDIES if os.path.exists(os.path.join(HERE, n))]
    fig, axes = plt.subplots(1, len(present), figsize=(6.2 * len(present), 4.8), squeeze=False)
    for ax, (name, title) in zip(axes[0], present):
        rows = read(os.path.join(HERE, name))
        for method, (fmt, label) in STYLE.items():
            pts = sorted((w, e, x) for m, x, e, w, _ in rows if m == method and not math.isnan(e) and e > 0)
            failed = [x for m, x, e, _, _ in rows if m == method and math.isnan(e)]
            if failed:
                label += " (stopped at " + ", ".join("%g" % x for x in failed) + ")"
            if pts:
                ax.loglog([p[0] for p in pts], [p[1] for p in pts], fmt, label=label)
                for w, e, x in pts:
                    ax.annotate("%g" % x, (w, e), fontsize=6, xytext=(3, 3), textcoords="offset points")
            elif failed:
                ax.plot([], [], fmt, label=label)
        ax.set_xlabel("run time [s, CPU] (200-cell vesicle, t = 0 to 5, one core)")
        ax.set_ylabel("max vertex error at t = 5")
        ax.set_title(title)
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7)
    fig.tight_layout()
    out = os.path.join(HERE, "mechanics_study.png")
    fig.savefig(out, dpi=110)
    print("wrote", out)


if __name__ == "__main__":
    main()
