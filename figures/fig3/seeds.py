#!/usr/bin/python3
"""Fig 3 over several seeds: runs sheet.toml and aggregate.toml for seeds 1..N (independent random
starts, one stream per purpose: docs/random.md), measures the last output's spots with
figures/tools/spots.py and writes figures/fig3/seeds.csv (one row per run) and seeds.md (mean and
95 % t-interval over seeds per scene). Stdlib only.

usage: /usr/bin/python3 figures/fig3/seeds.py [--seeds 5] [--bin build/turingvertex] [--out runs/fig3_seeds]
"""
import argparse
import csv
import json
import math
import os
import statistics
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.normpath(os.path.join(HERE, "..", ".."))
sys.path.insert(0, os.path.join(ROOT, "figures", "tools"))
from spots import spots  # noqa: E402

# two-sided 95 % Student t quantiles for n - 1 degrees of freedom
T95 = {1: 12.71, 2: 4.30, 3: 3.18, 4: 2.78, 5: 2.57, 6: 2.45, 7: 2.36, 8: 2.31, 9: 2.26, 10: 2.23}


def interval(values):
    n = len(values)
    m = statistics.fmean(values)
    if n < 2:
        return m, float("nan")
    return m, T95.get(n - 1, 1.96) * statistics.stdev(values) / math.sqrt(n)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--seeds", type=int, default=5)
    ap.add_argument("--bin", default=os.path.join(ROOT, "build", "turingvertex"))
    ap.add_argument("--out", default=os.path.join(ROOT, "runs", "fig3_seeds"))
    a = ap.parse_args()
    rows = []
    for scene in ("sheet", "aggregate"):
        for seed in range(1, a.seeds + 1):
            folder = os.path.join(a.out, f"{scene}_seed{seed}")
            cmd = [a.bin, "run", os.path.join(HERE, scene + ".toml"), "--set", f"run.seed={seed}",
                   "--set", "output.vtu=false", "--set", "output.checkpoint=false", "--out", folder,
                   "--overwrite", "--quiet"]
            rc = subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL).returncode
            with open(os.path.join(folder, "summary.json")) as f:
                summ = json.load(f)
            s = spots(folder)
            rows.append({"scene": scene, "seed": seed, "status": summ["status"], "exit": rc,
                         "spots": s["spots"], "mean_spot_size": round(s["mean_spot_size"], 2),
                         "fraction_above": round(s["fraction_above"], 4), "rho_A_max": round(s["conc_max"], 4),
                         "error_estimate": round(summ.get("error_estimate", {}).get("chemistry", float("nan")), 5),
                         "cpu_s": round(summ["cpu_s"], 3)})
            print(scene, seed, rows[-1]["status"], rows[-1]["spots"], file=sys.stderr)
    with open(os.path.join(HERE, "seeds.csv"), "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0].keys()))
        w.writeheader()
        w.writerows(rows)
    lines = [f"Fig 3 over {a.seeds} seeds (written by `figures/fig3/seeds.py` from `seeds.csv`): mean ± 95 % "
             "t-interval half-width over seeds.", "",
             "| scene | runs ok | spots | mean spot size (cells) | fraction of cells above ρ_sw | ρ_A max | "
             "error estimate | CPU s |", "|---|---|---|---|---|---|---|---|"]
    for scene in ("sheet", "aggregate"):
        r = [x for x in rows if x["scene"] == scene]
        ok = sum(x["status"] == "ok" for x in r)
        cols = []
        for key in ("spots", "mean_spot_size", "fraction_above", "rho_A_max", "error_estimate", "cpu_s"):
            m, h = interval([float(x[key]) for x in r])
            cols.append(f"{m:.3g} ± {h:.2g}")
        spots_list = ", ".join(str(x["spots"]) for x in r)
        cols[0] += f" ({spots_list})"
        lines.append(f"| {scene} | {ok}/{len(r)} | " + " | ".join(cols) + " |")
    text = "\n".join(lines) + "\n"
    with open(os.path.join(HERE, "seeds.md"), "w") as f:
        f.write(text)
    print(text)


if __name__ == "__main__":
    main()
