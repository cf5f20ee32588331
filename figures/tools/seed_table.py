#!/usr/bin/python3
"""Seed table of the default scene: runs `turingvertex run default --set run.seed=S` for
S = 1..N and writes one row per seed (status, spots, max rho_A, the run's own error estimate,
CPU s) as CSV and as a markdown table.

usage: /usr/bin/python3 figures/tools/seed_table.py [--seeds 20] [--bin build/turingvertex]
                                                    [--out runs/seed_table] [--set key=value ...]
Writes OUT/seed_table.csv and OUT/seed_table.md (and prints the markdown). Stdlib only.
"""
import argparse
import csv
import json
import os
import subprocess
import sys

ROOT = os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", ".."))


def run_seed(binary, seed, out, sets):
    folder = os.path.join(out, "seed_%02d" % seed)
    cmd = [binary, "run", "default", "--set", "run.seed=%d" % seed, "--set", "output.vtu=false",
           "--set", "output.checkpoint=false", "--set", "output.adjacency=false",
           "--out", folder, "--overwrite", "--quiet"]
    for s in sets:
        cmd += ["--set", s]
    subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    row = {"seed": seed, "status": "no summary", "spots": "", "rho_A_max": "", "error_estimate": "",
           "error_relative": "", "cpu_s": "", "error": ""}
    try:
        with open(os.path.join(folder, "summary.json")) as f:
            summ = json.load(f)
    except (OSError, ValueError):
        return row
    est = summ.get("error_estimate", {})
    row.update(status=summ.get("status", "?"), cpu_s="%.2f" % summ.get("cpu_s", float("nan")),
               error_estimate="%.2g" % est["chemistry"] if est.get("chemistry") is not None else "",
               error_relative="%.2g" % est["chemistry_relative"] if est.get("chemistry_relative") is not None else "",
               error=summ.get("error", "")[:160])
    try:
        with open(os.path.join(folder, "series.csv")) as f:
            last = list(csv.DictReader(f))[-1]
        row.update(spots=last["spots"], rho_A_max="%.3g" % float(last["conc_A_max"]))
    except (OSError, IndexError, KeyError, ValueError):
        pass
    return row


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=20)
    ap.add_argument("--bin", default=os.path.join(ROOT, "build", "turingvertex"))
    ap.add_argument("--out", default=os.path.join(ROOT, "runs", "seed_table"))
    ap.add_argument("--set", action="append", default=[], help="extra --set for every run")
    a = ap.parse_args()
    os.makedirs(a.out, exist_ok=True)
    rows = []
    for s in range(1, a.seeds + 1):
        rows.append(run_seed(a.bin, s, a.out, a.set))
        print("seed %d: %s" % (s, rows[-1]["status"]), file=sys.stderr)
    keys = ["seed", "status", "spots", "rho_A_max", "error_estimate", "error_relative", "cpu_s", "error"]
    with open(os.path.join(a.out, "seed_table.csv"), "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=keys)
        w.writeheader()
        w.writerows(rows)
    md = ["| seed | status | spots | ρ_A max | error estimate (abs) | (rel) | CPU s |",
          "|---|---|---|---|---|---|---|"]
    for r in rows:
        md.append("| %s | %s | %s | %s | %s | %s | %s |" % (r["seed"], r["status"], r["spots"], r["rho_A_max"],
                                                            r["error_estimate"], r["error_relative"], r["cpu_s"]))
    ok = sum(r["status"] == "ok" for r in rows)
    md.append("")
    md.append("%d of %d ok; command: turingvertex run default --set run.seed=S (%s)" %
              (ok, len(rows), " ".join("--set " + s for s in a.set) or "no extra settings"))
    with open(os.path.join(a.out, "seed_table.md"), "w") as f:
        f.write("\n".join(md) + "\n")
    print("\n".join(md))
    return 0 if ok == len(rows) else 1


if __name__ == "__main__":
    sys.exit(main())
