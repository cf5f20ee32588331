#!/usr/bin/python3
"""The default scene's own error estimate against its true error and its CPU time.

Runs `turingvertex run default` (seed 1, tissue.order = "input") with turing.step_tolerance = 1e-3 ... 1e-6 and a tight
reference (1e-9), and compares each run's final concentrations (cells_NNNN.csv, conc_A and conc_I,
max over cells and species) with the reference's. Writes figures/default/error_vs_cpu.csv and
error_vs_cpu.md: tolerance, the run's error_estimate (summary.json), the true error, their ratio,
CPU s. Stdlib only.

usage: /usr/bin/python3 figures/default/error_vs_cpu.py [--bin build/turingvertex] [--out runs/default_error]
"""
import argparse
import csv
import glob
import json
import os
import subprocess

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.normpath(os.path.join(HERE, "..", ".."))


def run(binary, out, tol):
    folder = os.path.join(out, "tol_%g" % tol)
    # tissue.order = "input": the builder's numbering before 2026-12-25, which the committed table was
    # made with (the default since numbers the sheet spatially: a different, equally random start)
    cmd = [binary, "run", "default", "--set", 'tissue.order="input"', "--set", "turing.step_tolerance=%r" % tol,
           "--set", "output.vtu=false",
           "--set", "output.checkpoint=false", "--set", "output.adjacency=false", "--out", folder, "--overwrite",
           "--quiet"]
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    with open(os.path.join(folder, "summary.json")) as f:
        summ = json.load(f)
    last = sorted(glob.glob(os.path.join(folder, "cells_*.csv")))[-1]
    with open(last) as f:
        conc = {int(r["id"]): (float(r["conc_A"]), float(r["conc_I"])) for r in csv.DictReader(f)}
    return summ, conc


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--bin", default=os.path.join(ROOT, "build", "turingvertex"))
    ap.add_argument("--out", default=os.path.join(ROOT, "runs", "default_error"))
    a = ap.parse_args()
    ref_summ, ref = run(a.bin, a.out, 1e-9)
    rows = []
    for tol in (1e-3, 1e-4, 1e-5, 1e-6):
        summ, conc = run(a.bin, a.out, tol)
        true = max(abs(conc[i][k] - ref[i][k]) for i in ref for k in (0, 1))
        est = summ["error_estimate"]["chemistry"]
        rows.append({"step_tolerance": tol, "status": summ["status"], "error_estimate": est, "true_error": true,
                     "estimate_over_true": est / true if true > 0 else float("inf"), "cpu_s": summ["cpu_s"],
                     "chemistry_steps": summ["chemistry_steps"]})
    with open(os.path.join(HERE, "error_vs_cpu.csv"), "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0].keys()))
        w.writeheader()
        w.writerows(rows)
    lines = ["The default scene (seed 1, t = 100): the run's own error estimate against the true error "
             "(max over cells and species of |ρ − ρ_ref| at t = 100, reference step_tolerance 1e-9, "
             f"{ref_summ['cpu_s']:.2f} s CPU). Written by `figures/default/error_vs_cpu.py`.", "",
             "| step_tolerance | status | error estimate | true error | estimate / true | chemistry steps | CPU s |",
             "|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['step_tolerance']:g} | {r['status']} | {r['error_estimate']:.3g} | {r['true_error']:.3g} | "
                     f"{r['estimate_over_true']:.3g} | {r['chemistry_steps']} | {r['cpu_s']:.2f} |")
    text = "\n".join(lines) + "\n"
    with open(os.path.join(HERE, "error_vs_cpu.md"), "w") as f:
        f.write(text)
    print(text)


if __name__ == "__main__":
    main()
