#!/usr/bin/python3
"""Fig 8a as in the paper: steady patterns without growth on the ~2000-cell vesicle, gamma = 100,
over 2 cell cycles (t = 2 tau_cycle = 100), from independent random starts (docs/random.md), for
each chi and seeds 1..N. Measures the last output's spots (figures/tools/spots.py) and writes
figures/fig8/fig8a_replicates.csv (one row per run; rows of earlier invocations for other chi or
seeds are kept) and fig8a.md (per chi: mean and 95 % t-interval over seeds, and the paper's
claim "with increasing chi the spots grow and their number falls" checked between neighbouring
chi values against the intervals). Stdlib only.

usage: /usr/bin/python3 figures/fig8/fig8a.py [--chi 0.001 0.01 0.1] [--seeds 5] [--phi 10]
                                              [--bin build/turingvertex] [--out runs/fig8a] [--tables]
  --phi: turing.phi of the runs (default 10, the transcribed table's value = the scene default);
         another value is the sensitivity test of issue 13 (phi ~ 9 in the paper's text): its rows
         are kept beside the phi = 10 ones and compared with them, chi by chi, in a second table.
  --tables: no runs, rewrite fig8a.md from the committed fig8a_replicates.csv
Cost (CPU per run, this machine, fig8a_replicates.csv): chi 0.001 ~70 s, chi 0.01 ~75 s, chi 0.1 ~40 s.
"""
import argparse
import csv
import json
import os
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.normpath(os.path.join(HERE, "..", ".."))
sys.path.insert(0, os.path.join(ROOT, "figures", "tools"))
from spots import spots  # noqa: E402
from stats import interval  # noqa: E402

CSV = os.path.join(HERE, "fig8a_replicates.csv")
PHI0 = 10.0  # src/turing/params.h's default, which pattern.toml keeps
COLUMNS = ["phi", "chi", "gamma", "seed", "cells", "t", "status", "spots", "mean_spot_size", "fraction_above",
           "rho_A_max", "error_estimate", "cpu_s"]


def run_one(a, chi, seed):
    tag = "" if a.phi == PHI0 else f"_phi{a.phi:g}"
    folder = os.path.join(a.out, f"chi{chi:g}{tag}_seed{seed}")
    cmd = [a.bin, "run", os.path.join(HERE, "pattern.toml"), "--out", folder, "--overwrite", "--quiet",
           "--set", f"turing.chi={chi}", "--set", "turing.gamma=100.0", "--set", "run.t_end=100.0",
           "--set", "turing.dt=0.05", "--set", "output.every=10.0", "--set", f"run.seed={seed}",
           "--set", f"turing.phi={a.phi}", "--set", f"run.name=fig8a_chi{chi:g}{tag}_seed{seed}"]
    subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    with open(os.path.join(folder, "summary.json")) as f:
        summ = json.load(f)
    s = spots(folder)
    return {"phi": a.phi, "chi": chi, "gamma": 100.0, "seed": seed, "cells": s["cells"], "t": summ["t"], "status": summ["status"],
            "spots": s["spots"], "mean_spot_size": round(s["mean_spot_size"], 2),
            "fraction_above": round(s["fraction_above"], 4), "rho_A_max": round(s["conc_max"], 4),
            "error_estimate": round(summ.get("error_estimate", {}).get("chemistry", float("nan")), 5),
            "cpu_s": round(summ["cpu_s"], 1)}


def read_rows():
    if not os.path.exists(CSV):
        return []
    with open(CSV, newline="") as f:
        rows = list(csv.DictReader(f))
    for r in rows:  # rows written before the phi column: the default phi
        if not r.get("phi"):
            r["phi"] = PHI0
    return rows


def summarise(rows, keys=("spots", "mean_spot_size", "fraction_above", "rho_A_max", "cpu_s")):
    ok = [x for x in rows if x["status"] == "ok"]
    return ok, {k: (interval([x[k] for x in ok]) if ok else (float("nan"), float("nan"))) for k in keys}


def write_tables(all_rows):
    rows = [r for r in all_rows if float(r["phi"]) == PHI0]
    chis = sorted({float(r["chi"]) for r in rows})
    lines = ["Fig 8a (written by `figures/fig8/fig8a.py` from `fig8a_replicates.csv`): no growth, γ = 100, "
             "t = 100 (2 cell cycles), ~2000-cell vesicle, independent random starts; mean ± 95 % t-interval "
             "half-width over seeds.", "",
             "| χ | runs ok | spots | mean spot size (cells) | fraction above ρ_sw | ρ_A max | CPU s per run |",
             "|---|---|---|---|---|---|---|"]
    stats = {}
    for chi in chis:
        r = [x for x in rows if float(x["chi"]) == chi]
        ok = [x for x in r if x["status"] == "ok"]
        cols = []
        for key in ("spots", "mean_spot_size", "fraction_above", "rho_A_max", "cpu_s"):
            m, h = interval([x[key] for x in ok]) if ok else (float("nan"), float("nan"))
            cols.append(f"{m:.3g} ± {h:.2g}")
            stats[(chi, key)] = (m, h)
        cols[0] += " (" + ", ".join(str(x["spots"]) for x in ok) + ")"
        lines.append(f"| {chi:g} | {len(ok)}/{len(r)} | " + " | ".join(cols) + " |")
    lines += ["", "| claim (paper, Fig 8a) | between | measured | verdict |", "|---|---|---|---|"]
    for lo, hi in zip(chis, chis[1:]):
        (n1, h1), (n2, h2) = stats[(lo, "spots")], stats[(hi, "spots")]
        (s1, k1), (s2, k2) = stats[(lo, "mean_spot_size")], stats[(hi, "mean_spot_size")]
        fewer = n2 + h2 < n1 - h1
        larger = s2 - k2 > s1 + k1
        v = "reproduced" if fewer and larger else ("partly" if fewer or larger else "not")
        lines.append(f"| with increasing χ the spots grow and their number falls | χ {lo:g} → {hi:g} | spots "
                     f"{n1:.3g} ± {h1:.2g} → {n2:.3g} ± {h2:.2g}; size {s1:.3g} ± {k1:.2g} → {s2:.3g} ± {k2:.2g} "
                     f"| {v} (intervals {'apart' if fewer and larger else 'overlap in ' + ('size' if fewer else 'count' if larger else 'both')}) |")
    if len(chis) < 2:
        lines.append("| with increasing χ the spots grow and their number falls | — | only one χ run so far | not yet judged |")
    others = sorted({float(r["phi"]) for r in all_rows} - {PHI0})
    if others:
        lines += ["", f"Sensitivity to φ (issue 13: the transcribed table's φ = {PHI0:g} against φ ≈ 9 in the paper's "
                  "text), same χ, seeds and everything else; a measure changes when the two intervals are apart.", "",
                  "| χ | φ | runs ok | spots | mean spot size (cells) | fraction above ρ_sw | changed (intervals apart) |",
                  "|---|---|---|---|---|---|---|"]
        for phi in others:
            for chi in sorted({float(r["chi"]) for r in all_rows if float(r["phi"]) == phi}):
                base = [r for r in rows if float(r["chi"]) == chi]
                var = [r for r in all_rows if float(r["phi"]) == phi and float(r["chi"]) == chi]
                ok0, s0 = summarise(base)
                ok1, s1 = summarise(var)
                changed = [k.replace("_", " ") for k in ("spots", "mean_spot_size", "fraction_above")
                           if ok0 and ok1 and abs(s1[k][0] - s0[k][0]) > s0[k][1] + s1[k][1]]
                for p_, ok, st, r in ((PHI0, ok0, s0, base), (phi, ok1, s1, var)):
                    c = [f"{st[k][0]:.3g} ± {st[k][1]:.2g}" for k in ("spots", "mean_spot_size", "fraction_above")]
                    c[0] += " (" + ", ".join(str(x["spots"]) for x in ok) + ")"
                    last = ("; ".join(changed) or "none") if p_ == phi else ""
                    lines.append(f"| {chi:g} | {p_:g} | {len(ok)}/{len(r)} | " + " | ".join(c) + f" | {last} |")
    text = "\n".join(lines) + "\n"
    with open(os.path.join(HERE, "fig8a.md"), "w") as f:
        f.write(text)
    print(text)
    import verdicts  # figures/tools: the per-figure verdict table follows the claims
    verdicts.write(os.path.dirname(HERE))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--chi", type=float, nargs="+", default=[0.001, 0.01, 0.1])
    ap.add_argument("--seeds", type=int, default=5)
    ap.add_argument("--phi", type=float, default=PHI0)
    ap.add_argument("--bin", default=os.path.join(ROOT, "build", "turingvertex"))
    ap.add_argument("--out", default=os.path.join(ROOT, "runs", "fig8a"))
    ap.add_argument("--tables", action="store_true")
    a = ap.parse_args()
    rows = read_rows()
    if not a.tables:
        for chi in a.chi:
            for seed in range(1, a.seeds + 1):
                new = run_one(a, chi, seed)
                rows = [r for r in rows if not (float(r["phi"]) == a.phi and float(r["chi"]) == chi
                                                and int(r["seed"]) == seed)] + [new]
                rows.sort(key=lambda r: (float(r["phi"]) != PHI0, float(r["phi"]), float(r["chi"]), int(r["seed"])))
                with open(CSV, "w", newline="") as f:
                    w = csv.DictWriter(f, fieldnames=COLUMNS)
                    w.writeheader()
                    w.writerows(rows)
                print(f"chi {chi:g} seed {seed}: {new['status']}, {new['spots']} spots, {new['cpu_s']} s CPU",
                      file=sys.stderr)
    write_tables(rows)


if __name__ == "__main__":
    main()
