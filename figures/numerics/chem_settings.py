#!/usr/bin/env python3
"""Which chemistry setting for the Fig 8 growth runs? (issues 13, 14)

From one state (a 4000-cell Fig 8 pattern checkpoint, χ = 0.01), figures/fig8/grow.toml is run over a
short window at each γ with its chemistry setting replaced: ros2 at 1e-5 (grow.toml's until now) and
ros34pw2 (order-3 Rosenbrock, docs/turing.md) at 5e-5 and 1e-5, against a reference (ros34pw2 at
1e-9). Mechanics, growth and division are grow.toml's, so the tissues stay the same cell for cell;
the error is max |Δρ| over cells and both species at the window's end against the reference, and
CPU is the run's cpu_s (one thread). One row per (γ, setting) in chem_settings.csv beside this
script; the table in README.md between the "chem_settings" markers.

    /usr/bin/python3 figures/numerics/chem_settings.py --bin build/turingvertex --state CHECKPOINT --out DIR
    /usr/bin/python3 figures/numerics/chem_settings.py --tables

CHECKPOINT: e.g. checkpoint_0010.tvc of `run figures/fig8/pattern.toml --set tissue.cells=4000
--set turing.chi=0.01`. Stdlib only; resumable (runs.py)."""
import argparse
import csv
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.normpath(os.path.join(HERE, "..", ".."))
sys.path.insert(0, os.path.join(ROOT, "figures", "tools"))
import runs  # noqa: E402
from tables import write_between_markers  # noqa: E402

WINDOWS = {"0.01": 10.0, "1": 1.0, "100": 0.5}  # model time per γ: γ·t = 0.1, 1, 50
SETTINGS = [("ros2 1e-5", "ros2", "1e-5"), ("ros34pw2 5e-5", "ros34pw2", "5e-5"),
            ("ros34pw2 1e-5", "ros34pw2", "1e-5")]
REFERENCE = ("ros34pw2 1e-9", "ros34pw2", "1e-9")
COLUMNS = ["gamma", "t", "setting", "cells", "error", "error_rel", "cpu_s", "chemistry_steps", "reference"]
BEGIN = "<!-- chem_settings: begin (written by figures/numerics/chem_settings.py) -->"
END = "<!-- chem_settings: end -->"


def final_conc(folder):
    with open(os.path.join(folder, "cells_0001.csv"), newline="") as f:
        return {int(r["id"]): (float(r["conc_A"]), float(r["conc_I"])) for r in csv.DictReader(f)}


def one(a, gamma, t, setting):
    name, integrator, tol = setting
    folder = os.path.join(a.out, f"gamma{gamma}_{integrator}_{tol}")
    sets = [f"tissue.path={a.state}", "turing.chi=0.01", f"turing.gamma={gamma}", f"run.t_end={t}",
            f"output.every={t}", f"turing.integrator={integrator}", f"turing.step_tolerance={tol}"]
    s = runs.run(a.bin, os.path.join(ROOT, "figures", "fig8", "grow.toml"), folder, sets)
    if s["status"] != "ok":
        raise RuntimeError(f"{folder}: {s['status']}: {s.get('error', '')}")
    return s, final_conc(folder)


def measure(a):
    rows = []
    for gamma, t in WINDOWS.items():
        _, ref = one(a, gamma, t, REFERENCE)
        top = max(max(v) for v in ref.values())
        for setting in SETTINGS:
            s, c = one(a, gamma, t, setting)
            if set(c) != set(ref):
                raise RuntimeError(f"γ {gamma}, {setting[0]}: other cells than the reference's")
            err = max(max(abs(c[i][0] - ref[i][0]), abs(c[i][1] - ref[i][1])) for i in c)
            rows.append({"gamma": gamma, "t": f"{t:g}", "setting": setting[0], "cells": len(c),
                         "error": f"{err:.3g}", "error_rel": f"{err / top:.3g}", "cpu_s": round(s["cpu_s"], 2),
                         "chemistry_steps": s["chemistry_steps"], "reference": REFERENCE[0]})
    return rows


def table(rows):
    out = ["| γ | window t | setting | cells | max \\|Δρ\\| against the reference | relative to max ρ | CPU s | chemistry steps |",
           "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        out.append(f"| {r['gamma']} | {r['t']} | {r['setting']} | {r['cells']} | {r['error']} | {r['error_rel']} | "
                   f"{r['cpu_s']} | {r['chemistry_steps']} |")
    return "\n".join(out) + f"\n\nReference: {rows[0]['reference'] if rows else '?'}.\n"


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--bin", default=os.path.join(ROOT, "build", "turingvertex"))
    p.add_argument("--state", help="the 4000-cell pattern checkpoint")
    p.add_argument("--out", default=os.path.join(ROOT, "runs", "chem_settings"))
    p.add_argument("--csv", default=os.path.join(HERE, "chem_settings.csv"))
    p.add_argument("--readme", default=os.path.join(HERE, "README.md"))
    p.add_argument("--tables", action="store_true", help="no runs: the table from the CSV")
    a = p.parse_args()
    if not a.tables:
        if not a.state:
            p.error("--state CHECKPOINT is needed to run")
        a.bin, a.state = os.path.abspath(a.bin), os.path.abspath(a.state)
        rows = measure(a)
        with open(a.csv, "w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=COLUMNS)
            w.writeheader()
            w.writerows(rows)
    with open(a.csv, newline="") as f:
        write_between_markers(a.readme, BEGIN, END, table(list(csv.DictReader(f))))


if __name__ == "__main__":
    main()
