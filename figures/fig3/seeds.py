#!/usr/bin/python3
"""Fig 3 over several seeds: runs sheet.toml and aggregate.toml for seeds 1..N (independent random
starts, one stream per purpose: docs/random.md), and aggregate.toml with 1000 cells (Fig 3b asks
for spots inside the aggregate: 200 cells are ~1.5 spot diameters across), measures the last
output's spots with figures/tools/spots.py and where the active cells sit with `turingvertex
analyze` (interior share for aggregates, rim share for the sheet, each beside its all-cells
baseline), and writes figures/fig3/seeds.csv (one row per run) and seeds.md (mean and 95 %
t-interval over seeds per scene). Stdlib only.

It also writes the claims table (the paper's statements, measured, with a verdict by the rules in
claims() below) into results.md between its "claims" markers.

usage: /usr/bin/python3 figures/fig3/seeds.py [--seeds 5] [--bin build/turingvertex] [--out runs/fig3_seeds]
       /usr/bin/python3 figures/fig3/seeds.py --tables   (rewrite seeds.md and results.md from seeds.csv)
"""
import argparse
import csv
import json
import os
import statistics
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.normpath(os.path.join(HERE, "..", ".."))
sys.path.insert(0, os.path.join(ROOT, "figures", "tools"))
from spots import spots  # noqa: E402
from stats import fmt  # noqa: E402
from tables import write_between_markers  # noqa: E402

# (label, scene file, extra --set): the paper's two tissues, and a bigger aggregate for Fig 3b
SCENES = [("sheet", "sheet", []), ("aggregate", "aggregate", []),
          ("aggregate_1000", "aggregate", ["tissue.cells=1000", "run.name=fig3b_aggregate_1000"])]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--seeds", type=int, default=5)
    ap.add_argument("--bin", default=os.path.join(ROOT, "build", "turingvertex"))
    ap.add_argument("--out", default=os.path.join(ROOT, "runs", "fig3_seeds"))
    ap.add_argument("--tables", action="store_true", help="no runs: tables from the committed seeds.csv")
    a = ap.parse_args()
    if a.tables:
        with open(os.path.join(HERE, "seeds.csv"), newline="") as f:
            write_tables(list(csv.DictReader(f)))
        return
    rows = []
    for scene, toml, extra in SCENES:
        for seed in range(1, a.seeds + 1):
            folder = os.path.join(a.out, f"{scene}_seed{seed}")
            cmd = [a.bin, "run", os.path.join(HERE, toml + ".toml"), "--set", f"run.seed={seed}",
                   "--set", "output.vtu=false", "--out", folder, "--overwrite", "--quiet"]
            for kv in extra:
                cmd += ["--set", kv]
            rc = subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL).returncode
            with open(os.path.join(folder, "summary.json")) as f:
                summ = json.load(f)
            s = spots(folder)
            last = sorted(f for f in os.listdir(folder) if f.startswith("checkpoint_"))[-1]
            an = json.loads(subprocess.run([a.bin, "analyze", "--json", os.path.join(folder, last)],
                                           capture_output=True, text=True, check=True).stdout)[0]
            rows.append({"scene": scene, "seed": seed, "status": summ["status"], "exit": rc,
                         "cells": an["cells"], "spots": s["spots"], "mean_spot_size": round(s["mean_spot_size"], 2),
                         "fraction_above": round(s["fraction_above"], 4), "rho_A_max": round(s["conc_max"], 4),
                         "active_interior_share": an["active_interior_share"],
                         "interior_share_all": an["interior_share_all"],
                         "active_rim_share": an["active_rim_share"], "rim_share_all": an["rim_share_all"],
                         "error_estimate": round(summ.get("error_estimate", {}).get("chemistry", float("nan")), 5),
                         "cpu_s": round(summ["cpu_s"], 3)})
            print(scene, seed, rows[-1]["status"], rows[-1]["spots"], file=sys.stderr)
    with open(os.path.join(HERE, "seeds.csv"), "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0].keys()))
        w.writeheader()
        w.writerows(rows)
    write_tables(rows)


def write_tables(rows):
    n_seeds = len({int(x["seed"]) for x in rows})
    lines = [f"Fig 3 over {n_seeds} seeds (written by `figures/fig3/seeds.py` from `seeds.csv`): mean ± 95 % "
             "t-interval half-width over seeds. Active cells: ρ_A > ρ_sw = 0.5; interior: no face on the "
             "tissue surface; rim: a lateral surface face (the sheet's edge); \"all\": the same share over all "
             "cells (where spots placed at random would sit).", "",
             "| scene | cells | runs ok | spots | mean spot size (cells) | fraction of cells above ρ_sw | ρ_A max | "
             "active cells interior (all cells) | active cells on the rim (all cells) | error estimate | CPU s |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    for scene, _, _ in SCENES:
        r = [x for x in rows if x["scene"] == scene]
        ok = sum(x["status"] == "ok" for x in r)
        spots_list = ", ".join(str(x["spots"]) for x in r)
        cols = [fmt([x["spots"] for x in r]) + f" ({spots_list})"]
        cols += [fmt([x[k] for x in r]) for k in ("mean_spot_size", "fraction_above", "rho_A_max")]
        cols.append(f"{fmt([x['active_interior_share'] for x in r])} ({fmt([x['interior_share_all'] for x in r])})")
        cols.append(f"{fmt([x['active_rim_share'] for x in r])} ({fmt([x['rim_share_all'] for x in r])})")
        cols += [fmt([x[k] for x in r]) for k in ("error_estimate", "cpu_s")]
        lines.append(f"| {scene} | {r[0]['cells']} | {ok}/{len(r)} | " + " | ".join(cols) + " |")
    text = "\n".join(lines) + "\n"
    with open(os.path.join(HERE, "seeds.md"), "w") as f:
        f.write(text)
    print(text)
    table = claims(rows)
    write_between_markers(os.path.join(HERE, "results.md"), "<!-- claims: written by figures/fig3/seeds.py -->",
                          "<!-- end of claims -->", table)
    print(table)
    import verdicts  # figures/tools (on sys.path): the per-figure verdict table follows the claims
    verdicts.write(os.path.dirname(HERE))


def claims(rows):
    """The paper's Fig 3 statements against the runs. Verdict rules (stated, not tuned per run):
    a pattern claim is 'reproduced' when every seed ran ok and shows it, 'partly' when some do."""
    def of(scene, key):
        return [float(x[key]) for x in rows if x["scene"] == scene and x[key] not in (None, "")]

    def ok(scene):
        r = [x for x in rows if x["scene"] == scene]
        return sum(x["status"] == "ok" for x in r), len(r)

    out = ["| claim (paper) | measured (mean ± 95 % interval over seeds) | seeds | verdict | why |",
           "|---|---|---|---|---|"]
    sheet = of("sheet", "spots")
    n_ok, n = ok("sheet")
    v = "reproduced" if n_ok == n and min(sheet) >= 2 else ("partly" if max(sheet) >= 2 else "not")
    out.append(f"| Fig 3a: a ~200-cell sheet (χ = 0.1) forms in-plane activator spots | {fmt(sheet)} spots "
               f"({', '.join(str(int(x)) for x in sheet)}), {fmt(of('sheet', 'mean_spot_size'))} cells each | "
               f"{n_ok}/{n} | {v} | spots (≥ 2) in {sum(x >= 2 for x in sheet)} of {n} seeds; how many the "
               "paper shows is not known (its images only) |")
    rim, rim_all = of("sheet", "active_rim_share"), of("sheet", "rim_share_all")
    v = "reproduced" if max(rim) <= 1.5 * statistics.fmean(rim_all) else "not"
    out.append(f"| (audit) the sheet's spots are not pinned to its rim | active cells on the rim {fmt(rim)} against "
               f"{fmt(rim_all)} of all cells | {n_ok}/{n} | {v} | no seed has more than 1.5× the all-cells share "
               "of its active cells on the rim |" if v == "reproduced" else
               f"| (audit) the sheet's spots are not pinned to its rim | {fmt(rim)} vs {fmt(rim_all)} | {n_ok}/{n} | {v} "
               "| some seed has > 1.5× the all-cells share on the rim |")
    for scene, label in (("aggregate", "~200 cells, as the paper"), ("aggregate_1000", "1000 cells")):
        sp, ins, ins_all = of(scene, "spots"), of(scene, "active_interior_share"), of(scene, "interior_share_all")
        n_ok, n = ok(scene)
        inside = [i >= 0.5 * a for i, a in zip(ins, ins_all)]
        good = [s >= 2 and i for s, i in zip(sp, inside)]
        v = "reproduced" if n_ok == n and all(good) else ("partly" if any(x >= 1 for x in sp) else "not")
        out.append(f"| Fig 3b: a compacted aggregate (χ = 0.05) forms 3D spots inside it ({label}) | {fmt(sp)} spots "
                   f"({', '.join(str(int(x)) for x in sp)}); interior share of active cells {fmt(ins)} against "
                   f"{fmt(ins_all)} of all cells | {n_ok}/{n} | {v} | rule: ≥ 2 spots and at least half the all-cells "
                   f"interior share in every seed; met in {sum(good)} of {n} |")
    return "\n".join(out) + "\n"


if __name__ == "__main__":
    main()
