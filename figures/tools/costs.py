#!/usr/bin/python3
"""Cost table of the figure runs: one markdown row per run folder below the given roots, from
its summary.json (cells, steps, chemistry steps, CPU s, wall s, peak memory) and series.csv
(cells at the start). usage: costs.py RUN_ROOT... (e.g. runs/fig4 runs/fig8)"""
import csv, glob, json, os, sys

print("| run | cells (start → end) | model time | coupling steps | chemistry steps | CPU s | wall s | peak MB |")
print("|---|---|---|---|---|---|---|---|")
for root in sys.argv[1:]:
    for s in sorted(glob.glob(os.path.join(root, "**", "summary.json"), recursive=True)):
        d = os.path.dirname(s)
        j = json.load(open(s))
        if j.get("status") != "ok":
            continue
        try:
            rows = list(csv.DictReader(open(os.path.join(d, "series.csv"))))
            c0 = rows[0]["cells"]
        except (OSError, IndexError, KeyError):
            c0 = "?"
        peak = j.get("peak_rss_mb")
        print(f"| {os.path.relpath(d)} | {c0} → {j['cells']} | {j['t']:g} | {j['steps']} | {j.get('chemistry_steps', '')} | "
              f"{j.get('cpu_s', float('nan')):.0f} | {j['wall_s']:.0f} | {'' if peak is None else f'{peak:.0f}'} |")
