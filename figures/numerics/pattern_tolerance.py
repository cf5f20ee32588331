#!/usr/bin/env python3
"""Is the Fig 8 pattern phase accurate enough? (issue 13: production settings the studies back)

figures/fig8/pattern.toml forms the steady pattern the grid's growth runs start from with ros2 at
step_tolerance 1e-3 (chemistry only, t = 5000). This reruns the grid's patterns (same scene, same
--set values as figures/fig8/grid.py, so the same random start) at a tighter tolerance and compares
the steady states cell by cell: the spots, the active cells (those analyze counts: ρ_A above its
threshold), their overlap (Jaccard |A ∩ B| / |A ∪ B|) and max |Δρ_A| / max ρ_A. One row per χ and
seed in pattern_tolerance.csv beside this script, the table in README.md between the
"pattern_tolerance" markers.

    /usr/bin/python3 figures/numerics/pattern_tolerance.py --bin build/turingvertex \\
        --grid-out RUNS/fig8_grid [--tol 1e-5] [--chi 0.001 0.01 0.1] [--seeds 3]
    /usr/bin/python3 figures/numerics/pattern_tolerance.py --tables

RUNS/fig8_grid is grid.py's --out: its pattern/ runs are the baseline (run there first if absent);
the tight runs go to RUNS/fig8_grid/pattern_tol/TOL/. Stdlib only; resumable (runs.py)."""
import argparse
import csv
import importlib.util
import json
import os
import subprocess
import sys
import tomllib

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.normpath(os.path.join(HERE, "..", ".."))
sys.path.insert(0, os.path.join(ROOT, "figures", "tools"))
import runs  # noqa: E402
from tables import write_between_markers  # noqa: E402

_spec = importlib.util.spec_from_file_location("grid", os.path.join(ROOT, "figures", "fig8", "grid.py"))
grid = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(grid)

COLUMNS = ["chi", "seed", "tol_base", "tol", "t", "cells", "spots_base", "spots", "active_base", "active",
           "jaccard", "max_dA_rel", "cpu_s_base", "cpu_s", "chemistry_steps_base", "chemistry_steps"]
BEGIN = "<!-- pattern_tolerance: begin (written by figures/numerics/pattern_tolerance.py) -->"
END = "<!-- pattern_tolerance: end -->"


def final_state(binary, folder):
    """(summary, analyze of the last checkpoint, {id: conc_A} of the last output)."""
    s = runs.summary_of(folder)
    ckpt = os.path.join(folder, s["last_checkpoint"])
    m = json.loads(subprocess.run([binary, "analyze", "--json", ckpt], check=True, capture_output=True,
                                  text=True).stdout)[0]
    index = s["last_checkpoint"].removeprefix("checkpoint_").removesuffix(".tvc")
    with open(os.path.join(folder, f"cells_{index}.csv"), newline="") as f:
        conc = {int(r["id"]): float(r["conc_A"]) for r in csv.DictReader(f)}
    return s, m, conc


def active_set(conc, m):
    """The analyze's active cells: the `active_cells` highest ρ_A (analyze thresholds ρ_A; the count it
    reports fixes the set without restating its threshold rule here)."""
    ranked = sorted(conc, key=lambda i: -conc[i])
    return set(ranked[:m["active_cells"]])


def compare(a, chi, seed):
    ga = argparse.Namespace(out=a.grid_out, cells0=2000, pattern_t_end=None, variant=None, pattern_overrides=[])
    base = grid.pattern_dir(ga, chi, seed)
    s0 = runs.run(a.bin, os.path.join(ROOT, "figures", "fig8", "pattern.toml"), base, grid.pattern_sets(ga, chi, seed))
    tight = os.path.join(a.grid_out, "pattern_tol", a.tol, f"chi{chi}_cells2000_seed{seed}")
    s1 = runs.run(a.bin, os.path.join(ROOT, "figures", "fig8", "pattern.toml"), tight,
                  grid.pattern_sets(ga, chi, seed) + [f"turing.step_tolerance={a.tol}"])
    if s0["status"] != "ok" or s1["status"] != "ok":
        return {"chi": chi, "seed": seed, "tol": a.tol, "spots": f"{s0['status']}/{s1['status']}"}
    _, m0, c0 = final_state(a.bin, base)
    _, m1, c1 = final_state(a.bin, tight)
    if set(c0) != set(c1):
        raise RuntimeError(f"{base} and {tight}: different cells")
    A, B = active_set(c0, m0), active_set(c1, m1)
    with open(os.path.join(base, "scene.toml"), "rb") as f:
        tol0 = tomllib.load(f)["turing"]["step_tolerance"]
    return {"chi": chi, "seed": seed, "tol_base": f"{tol0:g}", "tol": a.tol, "t": f"{s1['t']:g}", "cells": len(c0),
            "spots_base": m0["spots"], "spots": m1["spots"], "active_base": len(A), "active": len(B),
            "jaccard": round(len(A & B) / max(1, len(A | B)), 4),
            "max_dA_rel": f"{max(abs(c0[i] - c1[i]) for i in c0) / max(c1.values()):.3g}",
            "cpu_s_base": round(s0["cpu_s"], 1), "cpu_s": round(s1["cpu_s"], 1),
            "chemistry_steps_base": s0.get("chemistry_steps", ""), "chemistry_steps": s1.get("chemistry_steps", "")}


def table(rows):
    out = ["| χ | seed | tolerance | spots | active cells | overlap (Jaccard) | max \\|Δρ_A\\| / max ρ_A | CPU s |",
           "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        out.append(f"| {r['chi']} | {r['seed']} | {r.get('tol_base', '')} → {r['tol']} | {r['spots_base']} → "
                   f"{r['spots']} | {r['active_base']} → {r['active']} | {r['jaccard']} | {r['max_dA_rel']} | "
                   f"{r['cpu_s_base']} → {r['cpu_s']} |")
    same = sum(r["spots_base"] == r["spots"] and r["active_base"] == r["active"] and float(r["jaccard"]) == 1
               for r in rows if r.get("jaccard") not in (None, ""))
    out.append("")
    out.append(f"{same} of {len(rows)} patterns have the same spots and the same active cells at both tolerances "
               f"(t = {rows[0]['t'] if rows else '?'}, 2000-cell vesicle, γ = 1).")
    return "\n".join(out) + "\n"


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--bin", default=os.path.join(ROOT, "build", "turingvertex"))
    p.add_argument("--grid-out", default=os.path.join(ROOT, "runs", "fig8_grid"))
    p.add_argument("--tol", default="1e-5")
    p.add_argument("--chi", nargs="+", default=["0.001", "0.01", "0.1"])
    p.add_argument("--seeds", type=int, default=3)
    p.add_argument("--csv", default=os.path.join(HERE, "pattern_tolerance.csv"))
    p.add_argument("--readme", default=os.path.join(HERE, "README.md"))
    p.add_argument("--tables", action="store_true", help="no runs: the table from the CSV")
    a = p.parse_args()
    if not a.tables:
        a.bin = os.path.abspath(a.bin)
        rows = [compare(a, chi, seed) for chi in a.chi for seed in range(1, a.seeds + 1)]
        with open(a.csv, "w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=COLUMNS, extrasaction="ignore")
            w.writeheader()
            w.writerows(rows)
    with open(a.csv, newline="") as f:
        rows = list(csv.DictReader(f))
    write_between_markers(a.readme, BEGIN, END, table(rows))


if __name__ == "__main__":
    main()
